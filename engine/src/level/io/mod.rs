//! Why this file is long: it holds the writer and the reader of every section that is not a
//! plain record list (META, PVS, props, textures, lightmaps) side by side, so a format change is
//! made and reviewed in one place; the list sections live in `records.rs`.
//!
//! The compiled level file (`.lvl`): little-endian binary, versioned, checksummed, written
//! atomically. Loading checks the magic, version, checksum, every length and every index, and
//! returns a typed error; it never panics on a truncated or corrupted file.
//!
//! Layout: `"SLVL"`, version `u32`, section count `u32`, FNV-1a 64 checksum of everything after
//! the header `u64`; then a directory of `(tag [u8; 4], offset u64, length u64)` and the sections.
//! List sections are [`records`]; `META`, `PVS_` and `PROP` are written and read here.
//! Format reference: `docs/level-format.md`.

mod bytes;
pub mod records;

use std::path::{Path, PathBuf};

use bytes::{Reader, Writer};
use records::{read_list, write_list, LeafBrushes};

use super::entities::Entity;
use super::lightgrid::{GridCell, LightGrid, MAX_GRID_CELLS};
use super::lightmap::{FaceLightmap, Lightmaps};
use super::pvs::{Pvs, VisMode};
use super::surfaces::{LightModel, MaskedWall, Palette, Sprite, Surfaces, TexInfo, Texture, ThingSprite};
use super::{BuildStats, ChildRef, Family, Level, Model, PlayerStart, Prop};
use crate::lod::{LodChain, LodLevel};

pub const MAGIC: &[u8; 4] = b"SLVL";
/// 5: the build statistics in `META` are binary fields (were RON text); 6: the optional `TEXS`
/// section (textures, palette, texinfo); 7: `TEXS` ends with the missing textures' names, and
/// the optional `ENTS` and `MODL` sections hold the source's entities and the brush models.
pub const VERSION: u32 = 7;
const HEADER_LEN: usize = 20;
/// Bytes of one directory entry: tag, offset, length.
const DIRECTORY_ENTRY: usize = 20;
/// More sections than any level has; a larger count is corruption.
const MAX_SECTIONS: usize = 64;

/// Why a level file could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: {error}", path.display())]
    InFile { path: PathBuf, error: Box<LoadError> },
    #[error("not a sightline level (bad magic bytes)")]
    BadMagic,
    #[error("unsupported level version {found} (this build reads version {supported})")]
    UnsupportedVersion { found: u32, supported: u32 },
    #[error("truncated: section {section} needs {need} bytes at offset {offset}, but only {have} remain")]
    Truncated { section: String, offset: usize, need: usize, have: usize },
    #[error("corrupted: checksum {found:016x} does not match the stored {expected:016x}")]
    Checksum { expected: u64, found: u64 },
    #[error("missing section {0}")]
    MissingSection(String),
    #[error("section {section}: {count} records do not fit in its {length} bytes")]
    BadCount { section: String, count: u64, length: u64 },
    #[error("{what} {index}: {field} {value} is out of range (limit {limit})")]
    BadIndex { what: &'static str, index: usize, field: &'static str, value: u64, limit: u64 },
    #[error("{what} {index}: {reason}")]
    BadValue { what: &'static str, index: usize, reason: String },
}

fn fnv1a(data: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in data {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

// ---------------------------------------------------------------------------------------------
// Writing

/// Serialise a level to bytes (deterministic: the same level gives the same bytes).
#[must_use]
pub fn to_bytes(level: &Level) -> Vec<u8> {
    let mut sections: Vec<([u8; 4], Vec<u8>)> = Vec::new();
    let mut o = Writer::default();
    write_meta(&mut o, level);
    sections.push((*b"META", o.take()));
    write_list(&mut o, &level.vertices);
    sections.push((*b"VERT", o.take()));
    write_list(&mut o, &level.planes);
    sections.push((*b"PLAN", o.take()));
    write_list(&mut o, &level.nodes);
    sections.push((*b"NODE", o.take()));
    write_list(&mut o, &level.leaves);
    sections.push((*b"LEAF", o.take()));
    write_list(&mut o, &level.faces);
    sections.push((*b"FACE", o.take()));
    write_list(&mut o, &level.face_vertices);
    sections.push((*b"FVTX", o.take()));
    write_list(&mut o, &level.portal_vertices);
    sections.push((*b"PVTX", o.take()));
    write_list(&mut o, &level.leaf_portals);
    sections.push((*b"LPRT", o.take()));
    write_list(&mut o, &level.portals);
    sections.push((*b"PORT", o.take()));
    write_list(&mut o, &level.materials);
    sections.push((*b"MATS", o.take()));
    write_list(&mut o, &level.brushes);
    sections.push((*b"BRSH", o.take()));
    write_list(&mut o, &level.brush_planes);
    sections.push((*b"BPLN", o.take()));
    LeafBrushes::write(&mut o, &level.leaves, &level.leaf_brushes);
    sections.push((*b"LBRS", o.take()));
    write_list(&mut o, &level.things);
    sections.push((*b"THNG", o.take()));
    if let Some(pvs) = &level.pvs {
        write_pvs(&mut o, pvs);
        sections.push((*b"PVS_", o.take()));
    }
    // Props and their LOD chains (optional: only levels with props have the section).
    if !level.meshes.is_empty() || !level.props.is_empty() {
        write_props(&mut o, level);
        sections.push((*b"PROP", o.take()));
    }
    if let Some(surf) = &level.surfaces {
        write_surfaces(&mut o, surf);
        sections.push((*b"TEXS", o.take()));
    }
    if let Some(lm) = &level.lightmaps {
        write_lightmaps(&mut o, lm);
        sections.push((*b"LMAP", o.take()));
    }
    if let Some(grid) = &level.light_grid {
        write_light_grid(&mut o, grid);
        sections.push((*b"LGRD", o.take()));
    }
    if !level.entities.is_empty() {
        write_entities(&mut o, &level.entities);
        sections.push((*b"ENTS", o.take()));
    }
    if !level.models.is_empty() {
        write_models(&mut o, &level.models);
        sections.push((*b"MODL", o.take()));
    }

    // Directory, then payloads; the checksum covers everything after the header.
    let mut body = Vec::new();
    let mut offset = (HEADER_LEN + sections.len() * DIRECTORY_ENTRY) as u64;
    for (tag, data) in &sections {
        body.extend_from_slice(tag);
        body.extend_from_slice(&offset.to_le_bytes());
        body.extend_from_slice(&(data.len() as u64).to_le_bytes());
        offset += data.len() as u64;
    }
    for (_, data) in &sections {
        body.extend_from_slice(data);
    }
    let mut out = Vec::with_capacity(HEADER_LEN + body.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&(sections.len() as u32).to_le_bytes());
    out.extend_from_slice(&fnv1a(&body).to_le_bytes());
    out.extend_from_slice(&body);
    out
}

fn write_meta(o: &mut Writer, level: &Level) {
    o.str(&level.name);
    o.u8(level.family as u8);
    o.vec3(level.player_start.eye);
    o.f64(level.player_start.yaw);
    o.u32(level.root.0);
    o.aabb(&level.bounds);
    let b = &level.build;
    o.str(&b.source);
    for v in [b.segs, b.splits, b.tree_nodes, b.tree_leaves, b.minisegs, b.depth_max] {
        o.u64(v);
    }
    o.f64(b.depth_avg);
    o.u64(b.tjunctions_fixed);
}

fn write_pvs(o: &mut Writer, pvs: &Pvs) {
    o.u8(pvs.mode as u8);
    o.u32(pvs.clusters);
    write_list(o, &pvs.offsets);
    o.u32(pvs.data.len() as u32);
    o.bytes(&pvs.data);
}

fn write_props(o: &mut Writer, level: &Level) {
    // Positions and normals as the f32 they are in memory; indices as u16 when the chain has
    // few enough vertices (most props, every tile), else u32.
    o.u32(level.meshes.len() as u32);
    for m in &level.meshes {
        o.u32(m.positions.len() as u32);
        for (p, n) in m.positions.iter().zip(&m.normals) {
            o.vec3f(*p);
            o.vec3f(*n);
        }
        let narrow = m.positions.len() <= usize::from(u16::MAX) + 1;
        o.u8(u8::from(narrow));
        o.u32(m.levels.len() as u32);
        for l in &m.levels {
            o.f64(f64::from(l.deviation));
            o.u32(l.indices.len() as u32);
            for &i in &l.indices {
                if narrow {
                    o.u16(i as u16);
                } else {
                    o.u32(i);
                }
            }
        }
    }
    o.u32(level.props.len() as u32);
    for p in &level.props {
        o.u32(p.mesh);
        o.vec3(p.origin);
        o.f64(p.scale);
        o.f64(p.yaw);
        o.u32(p.first_cluster);
        o.u32(p.cluster_count);
    }
    write_list(o, &level.prop_clusters);
}

fn write_surfaces(o: &mut Writer, surf: &Surfaces) {
    o.u8(surf.light as u8);
    for c in &surf.palette.rgb {
        o.bytes(c);
    }
    o.u32(surf.palette.rows() as u32);
    o.bytes(&surf.palette.colormap);
    o.u32(surf.sky);
    o.u32(surf.textures.len() as u32);
    for t in &surf.textures {
        o.str(&t.name);
        o.u16(t.width);
        o.u16(t.height);
        o.bytes(&t.pixels);
    }
    o.u32(surf.texinfo.len() as u32);
    for ti in &surf.texinfo {
        for v in ti.s.iter().chain(&ti.t) {
            o.bytes(&v.to_le_bytes());
        }
        o.u32(ti.texture);
    }
    o.u32(surf.sprites.len() as u32);
    for sp in &surf.sprites {
        o.str(&sp.name);
        o.u16(sp.width);
        o.u16(sp.height);
        o.u16(sp.left as u16);
        o.u16(sp.top as u16);
        o.bytes(&sp.pixels);
        o.bytes(&sp.mask);
    }
    o.u32(surf.thing_sprites.len() as u32);
    for ts in &surf.thing_sprites {
        for (s, m) in ts.rotations {
            o.u32(s);
            o.u8(u8::from(m));
        }
        o.u8(ts.light);
        o.u8(u8::from(ts.fullbright) | (u8::from(ts.hanging) << 1));
        o.bytes(&ts.floor.to_le_bytes());
        o.bytes(&ts.ceiling.to_le_bytes());
    }
    o.u32(surf.mips.len() as u32);
    o.bytes(&surf.mips);
    o.u32(surf.anims.len() as u32);
    for &(k, n) in &surf.anims {
        o.u8(k);
        o.u8(n);
    }
    o.u32(surf.masked.len() as u32);
    for m in &surf.masked {
        for v in m.a.iter().chain(&m.b).chain([&m.z0, &m.z1]).chain(&m.texinfo.s).chain(&m.texinfo.t) {
            o.bytes(&v.to_le_bytes());
        }
        o.u32(m.texinfo.texture);
        o.u8(m.light);
    }
    o.u32(surf.missing.len() as u32);
    for n in &surf.missing {
        o.str(n);
    }
}

/// The `LMAP` section's own format version (the section is optional: a reader that predates it
/// loads the level unlit).
const LMAP_VERSION: u8 = 1;

fn write_lightmaps(o: &mut Writer, lm: &Lightmaps) {
    o.u8(LMAP_VERSION);
    o.u32(lm.faces.len() as u32);
    for f in &lm.faces {
        o.u32(f.offset);
        o.u16(f.width);
        o.u16(f.height);
        for v in f.s.iter().chain(&f.t) {
            o.bytes(&v.to_le_bytes());
        }
        o.u32(f.s0 as u32);
        o.u32(f.t0 as u32);
        o.u8(u8::from(f.rgb));
    }
    o.u32(lm.data.len() as u32);
    o.bytes(&lm.data);
}

fn read_lightmaps(r: &mut Reader<'_>) -> Result<Lightmaps, LoadError> {
    let version = r.u8()?;
    if version != LMAP_VERSION {
        return Err(LoadError::BadValue {
            what: "lightmaps",
            index: 0,
            reason: format!("section version {version}, this build reads {LMAP_VERSION}"),
        });
    }
    let n = r.count(49)?;
    let mut faces = Vec::with_capacity(n);
    for _ in 0..n {
        let (offset, width, height) = (r.u32()?, r.u16()?, r.u16()?);
        let mut v = [0f32; 8];
        for x in &mut v {
            *x = r.f32()?;
        }
        let (s0, t0) = (r.u32()? as i32, r.u32()? as i32);
        let rgb = r.u8()? != 0;
        faces.push(FaceLightmap {
            offset,
            width,
            height,
            s: [v[0], v[1], v[2], v[3]],
            t: [v[4], v[5], v[6], v[7]],
            s0,
            t0,
            rgb,
        });
    }
    let n = r.count(1)?;
    let data = r.take(n)?.to_vec();
    Ok(Lightmaps { faces, data })
}

/// The `LGRD` section's own format version (optional, like `LMAP`).
const LGRD_VERSION: u8 = 1;

fn write_light_grid(o: &mut Writer, g: &LightGrid) {
    o.u8(LGRD_VERSION);
    for v in g.origin.to_array().iter().chain(&g.cell.to_array()) {
        o.bytes(&v.to_le_bytes());
    }
    for d in g.dims {
        o.u32(d);
    }
    for c in &g.cells {
        o.bytes(&c.ambient);
        o.bytes(&c.directed);
        o.bytes(&[c.lat, c.lon, u8::from(c.solid)]);
    }
}

fn read_light_grid(r: &mut Reader<'_>) -> Result<LightGrid, LoadError> {
    let version = r.u8()?;
    if version != LGRD_VERSION {
        return Err(LoadError::BadValue {
            what: "light grid",
            index: 0,
            reason: format!("section version {version}, this build reads {LGRD_VERSION}"),
        });
    }
    let mut v = [0f32; 6];
    for x in &mut v {
        *x = r.f32()?;
    }
    let dims = [r.u32()?, r.u32()?, r.u32()?];
    let n = dims.iter().try_fold(1usize, |a, &d| a.checked_mul(d as usize)).filter(|&n| n <= MAX_GRID_CELLS);
    let Some(n) = n else {
        return Err(LoadError::BadValue {
            what: "light grid",
            index: 0,
            reason: format!("{dims:?} corners (at most {MAX_GRID_CELLS})"),
        });
    };
    let raw = r.take(n.saturating_mul(9))?;
    let cells = raw
        .chunks_exact(9)
        .map(|c| GridCell {
            ambient: [c[0], c[1], c[2]],
            directed: [c[3], c[4], c[5]],
            lat: c[6],
            lon: c[7],
            solid: c[8] != 0,
        })
        .collect();
    Ok(LightGrid { origin: glam::Vec3::new(v[0], v[1], v[2]), cell: glam::Vec3::new(v[3], v[4], v[5]), dims, cells })
}

fn write_entities(o: &mut Writer, entities: &[Entity]) {
    o.u32(entities.len() as u32);
    for e in entities {
        o.str(&e.classname);
        o.u8(u8::from(e.origin.is_some()));
        o.vec3(e.origin.unwrap_or_default());
        o.f64(e.angle);
        o.u32(e.keys.len() as u32);
        for (k, v) in &e.keys {
            o.str(k);
            o.str(v);
        }
        o.str(&e.location.file.to_string_lossy());
        let (line, col) = e.location.line_col.unwrap_or((0, 0));
        o.u32(line as u32);
        o.u32(col as u32);
        o.str(e.location.element.as_deref().unwrap_or(""));
    }
}

fn read_entities(r: &mut Reader<'_>) -> Result<Vec<Entity>, LoadError> {
    // Least bytes of one entity: the empty strings, the flags and numbers.
    const ENTITY: usize = 2 + 1 + 24 + 8 + 4 + 2 + 8 + 2;
    let n = r.count(ENTITY)?;
    let mut out = Vec::with_capacity(n);
    for index in 0..n {
        let classname = r.str()?;
        let has_origin = r.u8()?;
        let origin = r.vec3()?;
        let angle = r.f64()?;
        if has_origin > 1 || !origin.is_finite() || !angle.is_finite() {
            return Err(LoadError::BadValue {
                what: "entity",
                index,
                reason: "its origin flag, origin or angle is not a finite value".into(),
            });
        }
        let k = r.count(4)?;
        let mut keys = std::collections::BTreeMap::new();
        for _ in 0..k {
            let key = r.str()?;
            keys.insert(key, r.str()?);
        }
        let file = r.str()?;
        let (line, col) = (r.u32()? as usize, r.u32()? as usize);
        let element = r.str()?;
        let location = crate::diag::Location {
            file: PathBuf::from(file),
            line_col: (line > 0).then_some((line, col)),
            element: (!element.is_empty()).then_some(element),
        };
        out.push(Entity { classname, origin: (has_origin == 1).then_some(origin), angle, keys, location });
    }
    Ok(out)
}

/// Bytes of one `MODL` record.
const MODEL_RECORD: usize = 4 * 5 + 48 + 24 + 1;

fn write_models(o: &mut Writer, models: &[Model]) {
    o.u32(models.len() as u32);
    for m in models {
        for v in [m.entity, m.first_face, m.face_count, m.first_brush, m.brush_count] {
            o.u32(v);
        }
        o.aabb(&m.bounds);
        o.vec3(m.origin);
        o.u8(u8::from(m.drawn) | u8::from(m.solid) << 1);
    }
}

fn read_models(r: &mut Reader<'_>) -> Result<Vec<Model>, LoadError> {
    let n = r.count(MODEL_RECORD)?;
    (0..n)
        .map(|_| {
            let [entity, first_face, face_count, first_brush, brush_count] =
                [r.u32()?, r.u32()?, r.u32()?, r.u32()?, r.u32()?];
            let bounds = r.aabb()?;
            let origin = r.vec3()?;
            let flags = r.u8()?;
            Ok(Model {
                entity,
                first_face,
                face_count,
                first_brush,
                brush_count,
                bounds,
                origin,
                drawn: flags & 1 != 0,
                solid: flags & 2 != 0,
            })
        })
        .collect()
}

/// Save a level atomically, as `policy` allows.
pub fn save(level: &Level, path: &Path, policy: crate::atomic::WritePolicy) -> Result<(), crate::atomic::WriteError> {
    crate::atomic::write(path, &to_bytes(level), policy)
}

// ---------------------------------------------------------------------------------------------
// Reading

/// Parse and validate a level from bytes.
pub fn from_bytes(data: &[u8]) -> Result<Level, LoadError> {
    let mut h = Reader::new(data, 0, "header");
    if h.take(4).map_err(|_| LoadError::BadMagic)? != MAGIC {
        return Err(LoadError::BadMagic);
    }
    let version = h.u32()?;
    if version != VERSION {
        return Err(LoadError::UnsupportedVersion { found: version, supported: VERSION });
    }
    let count = h.u32()? as usize;
    let checksum = h.u64()?;
    // The directory first, so a short file reports what is missing rather than a bad checksum.
    h.section = "directory";
    if count > MAX_SECTIONS {
        return Err(LoadError::BadCount {
            section: "directory".into(),
            count: count as u64,
            length: MAX_SECTIONS as u64,
        });
    }
    let mut dir: Vec<([u8; 4], usize, usize)> = Vec::new();
    for _ in 0..count {
        let mut tag = [0u8; 4];
        tag.copy_from_slice(h.take(4)?);
        let off = h.u64()?;
        let len = h.u64()?;
        if off.checked_add(len).is_none_or(|end| end > data.len() as u64) {
            return Err(LoadError::Truncated {
                section: String::from_utf8_lossy(&tag).into_owned(),
                offset: off as usize,
                need: len as usize,
                have: data.len().saturating_sub(off as usize),
            });
        }
        dir.push((tag, off as usize, len as usize));
    }
    let found = fnv1a(&data[HEADER_LEN..]);
    if found != checksum {
        return Err(LoadError::Checksum { expected: checksum, found });
    }
    let has = |tag: &[u8; 4]| dir.iter().any(|d| &d.0 == tag);
    let section = |tag: &'static str| -> Result<Reader<'_>, LoadError> {
        let &(_, off, len) =
            dir.iter().find(|d| d.0 == tag.as_bytes()).ok_or_else(|| LoadError::MissingSection(tag.to_string()))?;
        Ok(Reader::new(&data[off..off + len], off, tag))
    };

    let mut level = read_meta(&mut section("META")?)?;
    level.vertices = read_list(&mut section("VERT")?)?;
    level.planes = read_list(&mut section("PLAN")?)?;
    level.nodes = read_list(&mut section("NODE")?)?;
    level.leaves = read_list(&mut section("LEAF")?)?;
    level.faces = read_list(&mut section("FACE")?)?;
    level.face_vertices = read_list(&mut section("FVTX")?)?;
    level.portal_vertices = read_list(&mut section("PVTX")?)?;
    level.leaf_portals = read_list(&mut section("LPRT")?)?;
    level.portals = read_list(&mut section("PORT")?)?;
    level.materials = read_list(&mut section("MATS")?)?;
    level.things = read_list(&mut section("THNG")?)?;
    level.brushes = read_list(&mut section("BRSH")?)?;
    level.brush_planes = read_list(&mut section("BPLN")?)?;
    level.leaf_brushes = LeafBrushes::read(&mut section("LBRS")?, &mut level.leaves)?;
    // The PVS is optional (a level compiled with `--vis none` has none), and so are props.
    if has(b"PVS_") {
        level.pvs = Some(read_pvs(&mut section("PVS_")?)?);
    }
    if has(b"PROP") {
        read_props(&mut section("PROP")?, &mut level)?;
    }
    if has(b"TEXS") {
        level.surfaces = Some(read_surfaces(&mut section("TEXS")?)?);
    }
    if has(b"LMAP") {
        level.lightmaps = Some(read_lightmaps(&mut section("LMAP")?)?);
    }
    if has(b"LGRD") {
        level.light_grid = Some(read_light_grid(&mut section("LGRD")?)?);
    }
    if has(b"ENTS") {
        level.entities = read_entities(&mut section("ENTS")?)?;
    }
    if has(b"MODL") {
        level.models = read_models(&mut section("MODL")?)?;
    }
    level.validate()?;
    Ok(level)
}

fn read_meta(m: &mut Reader<'_>) -> Result<Level, LoadError> {
    let name = m.str()?;
    let family = match m.u8()? {
        0 => Family::Doom,
        1 => Family::Quake,
        v => return Err(LoadError::BadValue { what: "header", index: 0, reason: format!("unknown map family {v}") }),
    };
    let eye = m.vec3()?;
    let yaw = m.f64()?;
    let root = ChildRef(m.u32()?);
    let bounds = m.aabb()?;
    let source = m.str()?;
    let mut counts = [0u64; 6];
    for c in &mut counts {
        *c = m.u64()?;
    }
    let [segs, splits, tree_nodes, tree_leaves, minisegs, depth_max] = counts;
    let depth_avg = m.f64()?;
    let tjunctions_fixed = m.u64()?;
    let build =
        BuildStats { source, segs, splits, tree_nodes, tree_leaves, minisegs, depth_max, depth_avg, tjunctions_fixed };
    let mut level = Level::empty(name, family);
    level.player_start = PlayerStart { eye, yaw };
    level.root = root;
    level.bounds = bounds;
    level.build = build;
    Ok(level)
}

fn read_surfaces(r: &mut Reader<'_>) -> Result<Surfaces, LoadError> {
    let light = match r.u8()? {
        0 => LightModel::None,
        1 => LightModel::Doom,
        2 => LightModel::Orientation,
        k => {
            return Err(LoadError::BadValue { what: "surfaces", index: 0, reason: format!("unknown light model {k}") })
        }
    };
    let rgb = r.take(768)?.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    let rows = r.count(256)?;
    let colormap = r.take(rows * 256)?.to_vec();
    let sky = r.u32()?;
    let n = r.count(6)?;
    let mut textures = Vec::with_capacity(n);
    for _ in 0..n {
        let name = r.str()?;
        let (width, height) = (r.u16()?, r.u16()?);
        let pixels = r.take(usize::from(width) * usize::from(height))?.to_vec();
        textures.push(Texture { name, width, height, pixels });
    }
    let n = r.count(36)?;
    let mut texinfo = Vec::with_capacity(n);
    for _ in 0..n {
        let mut v = [0f32; 8];
        for x in &mut v {
            *x = r.f32()?;
        }
        texinfo.push(TexInfo { s: [v[0], v[1], v[2], v[3]], t: [v[4], v[5], v[6], v[7]], texture: r.u32()? });
    }
    let n = r.count(14)?;
    let mut sprites = Vec::with_capacity(n);
    for _ in 0..n {
        let name = r.str()?;
        let (width, height) = (r.u16()?, r.u16()?);
        let (left, top) = (r.u16()? as i16, r.u16()? as i16);
        let size = usize::from(width) * usize::from(height);
        let pixels = r.take(size)?.to_vec();
        let mask = r.take(size)?.to_vec();
        sprites.push(Sprite { name, width, height, left, top, pixels, mask });
    }
    let n = r.count(50)?;
    let mut thing_sprites = Vec::with_capacity(n);
    for _ in 0..n {
        let mut rotations = [(0u32, false); 8];
        for rot in &mut rotations {
            *rot = (r.u32()?, r.u8()? != 0);
        }
        let light = r.u8()?;
        let flags = r.u8()?;
        let (floor, ceiling) = (r.f32()?, r.f32()?);
        thing_sprites.push(ThingSprite {
            rotations,
            light,
            fullbright: flags & 1 != 0,
            hanging: flags & 2 != 0,
            floor,
            ceiling,
        });
    }
    let n = r.count(1)?;
    let mips = r.take(n)?.to_vec();
    let n = r.count(2)?;
    let anims = r.take(2 * n)?.chunks(2).map(|c| (c[0], c[1])).collect();
    let n = r.count(61)?;
    let mut masked = Vec::with_capacity(n);
    for _ in 0..n {
        let mut v = [0f32; 14];
        for x in &mut v {
            *x = r.f32()?;
        }
        let texinfo = TexInfo { s: [v[6], v[7], v[8], v[9]], t: [v[10], v[11], v[12], v[13]], texture: r.u32()? };
        masked.push(MaskedWall { a: [v[0], v[1]], b: [v[2], v[3]], z0: v[4], z1: v[5], texinfo, light: r.u8()? });
    }
    let n = r.count(2)?;
    let missing = (0..n).map(|_| r.str()).collect::<Result<Vec<_>, _>>()?;
    Ok(Surfaces {
        light,
        palette: Palette { rgb, colormap },
        textures,
        texinfo,
        sky,
        sprites,
        thing_sprites,
        mips,
        anims,
        masked,
        missing,
    })
}

fn read_pvs(s: &mut Reader<'_>) -> Result<Pvs, LoadError> {
    let mode = s.u8()?;
    let mode = VisMode::from_u8(mode).ok_or_else(|| LoadError::BadValue {
        what: "PVS",
        index: 0,
        reason: format!("unknown vis mode {mode}"),
    })?;
    let clusters = s.u32()?;
    let offsets = read_list(s)?;
    let n = s.count(1)?;
    let data = s.take(n)?.to_vec();
    Ok(Pvs { mode, clusters, offsets, data })
}

fn read_props(s: &mut Reader<'_>, level: &mut Level) -> Result<(), LoadError> {
    // Least bytes of one chain, one vertex (position and normal), one level, one prop.
    const CHAIN: usize = 8;
    const VERTEX: usize = 24;
    const LEVEL: usize = 12;
    const PROP: usize = 44;
    let n = s.count(CHAIN)?;
    let mut meshes = Vec::with_capacity(n);
    for _ in 0..n {
        let nv = s.count(VERTEX)?;
        let mut positions = Vec::with_capacity(nv);
        let mut normals = Vec::with_capacity(nv);
        for _ in 0..nv {
            positions.push(s.vec3f()?);
            normals.push(s.vec3f()?);
        }
        let narrow = match s.u8()? {
            0 => false,
            1 => true,
            v => {
                return Err(LoadError::BadValue {
                    what: "mesh index width",
                    index: meshes.len(),
                    reason: format!("flag {v} is neither 0 nor 1"),
                })
            }
        };
        let nl = s.count(LEVEL)?;
        let mut levels = Vec::with_capacity(nl);
        for _ in 0..nl {
            let deviation = s.f64()? as f32;
            let ni = s.count(if narrow { 2 } else { 4 })?;
            let indices = (0..ni)
                .map(|_| if narrow { s.u16().map(u32::from) } else { s.u32() })
                .collect::<Result<Vec<_>, _>>()?;
            levels.push(LodLevel { indices, deviation });
        }
        meshes.push(LodChain { positions, normals, levels });
    }
    let n = s.count(PROP)?;
    let props = (0..n)
        .map(|_| {
            Ok(Prop {
                mesh: s.u32()?,
                origin: s.vec3()?,
                scale: s.f64()?,
                yaw: s.f64()?,
                first_cluster: s.u32()?,
                cluster_count: s.u32()?,
            })
        })
        .collect::<Result<Vec<_>, LoadError>>()?;
    level.meshes = meshes;
    level.props = props;
    level.prop_clusters = read_list(s)?;
    Ok(())
}

/// Load and validate a level file. Errors name the file.
pub fn load(path: &Path) -> Result<Level, LoadError> {
    let data = crate::input::read(path, crate::input::Kind::Level)
        .map_err(|source| LoadError::Io { path: path.to_path_buf(), source })?;
    from_bytes(&data).map_err(|e| LoadError::InFile { path: path.to_path_buf(), error: Box::new(e) })
}
