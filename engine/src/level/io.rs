//! The compiled level file (`.lvl`): little-endian binary, versioned, checksummed, written
//! atomically. Loading checks the magic, version, checksum, every length and every index, and
//! returns a typed error; it never panics on a truncated or corrupted file.
//!
//! Layout: `"SLVL"`, version `u32`, section count `u32`, FNV-1a 64 checksum of everything after
//! the header `u64`; then a directory of `(tag [u8; 4], offset u64, length u64)` and the sections.
//! Format reference: `docs/level-format.md`.

use std::io::Write;
use std::path::{Path, PathBuf};

use glam::DVec3;

use super::{
    Brush, BuildStats, ChildRef, Contents, Face, FaceKind, Family, Leaf, Level, Material, MaterialFlags, Node,
    PlayerStart, Portal, Thing,
};
use crate::geom::{Aabb, Plane};

pub const MAGIC: &[u8; 4] = b"SLVL";
pub const VERSION: u32 = 4;
const HEADER_LEN: usize = 20;

/// Why a level file could not be loaded (or saved).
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

#[derive(Default)]
struct Out {
    buf: Vec<u8>,
}

impl Out {
    fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    fn u16(&mut self, v: u16) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    fn vec3f(&mut self, v: glam::Vec3) {
        for c in v.to_array() {
            self.buf.extend_from_slice(&c.to_le_bytes());
        }
    }
    fn vec3(&mut self, v: DVec3) {
        self.f64(v.x);
        self.f64(v.y);
        self.f64(v.z);
    }
    fn aabb(&mut self, b: &Aabb) {
        self.vec3(b.min);
        self.vec3(b.max);
    }
    fn str(&mut self, s: &str) {
        let b = s.as_bytes();
        let n = b.len().min(u16::MAX as usize);
        self.u16(n as u16);
        self.buf.extend_from_slice(&b[..n]);
    }
}

/// Serialise a level to bytes (deterministic: the same level gives the same bytes).
#[must_use]
pub fn to_bytes(level: &Level) -> Vec<u8> {
    let mut sections: Vec<([u8; 4], Vec<u8>)> = Vec::new();
    let mut o = Out::default();
    o.str(&level.name);
    o.u8(level.family as u8);
    o.vec3(level.player_start.eye);
    o.f64(level.player_start.yaw);
    o.u32(level.root.0);
    o.aabb(&level.bounds);
    let stats = ron::to_string(&level.build).unwrap_or_default();
    o.u32(stats.len() as u32);
    o.buf.extend_from_slice(stats.as_bytes());
    sections.push((*b"META", std::mem::take(&mut o.buf)));

    o.u32(level.vertices.len() as u32);
    for v in &level.vertices {
        o.vec3(*v);
    }
    sections.push((*b"VERT", std::mem::take(&mut o.buf)));

    o.u32(level.planes.len() as u32);
    for p in &level.planes {
        o.vec3(p.normal);
        o.f64(p.dist);
    }
    sections.push((*b"PLAN", std::mem::take(&mut o.buf)));

    o.u32(level.nodes.len() as u32);
    for n in &level.nodes {
        o.u32(n.plane);
        o.u32(n.children[0].0);
        o.u32(n.children[1].0);
        o.aabb(&n.bounds);
    }
    sections.push((*b"NODE", std::mem::take(&mut o.buf)));

    o.u32(level.leaves.len() as u32);
    for l in &level.leaves {
        o.u8(l.contents as u8);
        o.u32(l.first_face);
        o.u32(l.face_count);
        o.u32(l.first_portal);
        o.u32(l.portal_count);
        o.u32(l.sector);
        o.u32(l.cluster);
        o.aabb(&l.bounds);
    }
    sections.push((*b"LEAF", std::mem::take(&mut o.buf)));

    o.u32(level.faces.len() as u32);
    for f in &level.faces {
        o.u32(f.plane);
        o.u32(f.first_vertex);
        o.u32(f.vertex_count);
        o.u32(f.material);
        o.u8(f.light);
        o.u8(f.kind as u8);
        o.u32(f.leaf);
    }
    sections.push((*b"FACE", std::mem::take(&mut o.buf)));

    for (tag, list) in
        [(*b"FVTX", &level.face_vertices), (*b"PVTX", &level.portal_vertices), (*b"LPRT", &level.leaf_portals)]
    {
        o.u32(list.len() as u32);
        for &v in list {
            o.u32(v);
        }
        sections.push((tag, std::mem::take(&mut o.buf)));
    }

    o.u32(level.portals.len() as u32);
    for p in &level.portals {
        o.u32(p.leaves[0]);
        o.u32(p.leaves[1]);
        o.u32(p.plane);
        o.u32(p.first_vertex);
        o.u32(p.vertex_count);
    }
    sections.push((*b"PORT", std::mem::take(&mut o.buf)));

    o.u32(level.materials.len() as u32);
    for m in &level.materials {
        o.str(&m.name);
        o.buf.extend_from_slice(&m.colour);
        o.u8(m.flags.0);
    }
    sections.push((*b"MATS", std::mem::take(&mut o.buf)));

    o.u32(level.brushes.len() as u32);
    for b in &level.brushes {
        o.u32(b.first_plane);
        o.u32(b.plane_count);
        o.u8(b.contents as u8);
        o.aabb(&b.bounds);
    }
    sections.push((*b"BRSH", std::mem::take(&mut o.buf)));

    o.u32(level.brush_planes.len() as u32);
    for p in &level.brush_planes {
        o.vec3(p.normal);
        o.f64(p.dist);
    }
    sections.push((*b"BPLN", std::mem::take(&mut o.buf)));

    o.u32(level.leaves.len() as u32);
    for l in &level.leaves {
        o.u32(l.first_brush);
        o.u32(l.brush_count);
    }
    for &b in &level.leaf_brushes {
        o.u32(b);
    }
    sections.push((*b"LBRS", std::mem::take(&mut o.buf)));

    o.u32(level.things.len() as u32);
    for t in &level.things {
        o.u8(t.kind);
        o.vec3(t.position);
        o.f64(t.angle);
        o.f64(t.radius);
        o.f64(t.height);
        o.u16(t.doom_type);
    }
    sections.push((*b"THNG", std::mem::take(&mut o.buf)));

    if let Some(pvs) = &level.pvs {
        o.u8(pvs.mode as u8);
        o.u32(pvs.clusters);
        o.u32(pvs.offsets.len() as u32);
        for &x in &pvs.offsets {
            o.u32(x);
        }
        o.u32(pvs.data.len() as u32);
        o.buf.extend_from_slice(&pvs.data);
        sections.push((*b"PVS_", std::mem::take(&mut o.buf)));
    }

    // Props and their LOD chains (optional: only levels with props have the section).
    if !level.meshes.is_empty() || !level.props.is_empty() {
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
        o.u32(level.prop_clusters.len() as u32);
        for &c in &level.prop_clusters {
            o.u32(c);
        }
        sections.push((*b"PROP", std::mem::take(&mut o.buf)));
    }

    // Directory, then payloads; the checksum covers everything after the header.
    let dir_len = sections.len() * 20;
    let mut body = Vec::new();
    let mut offset = (HEADER_LEN + dir_len) as u64;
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

/// Write `bytes` to `path` atomically: a temporary file in the same directory, synced, then
/// renamed over the target. On any failure the target is untouched and the temporary removed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), LoadError> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().map_or_else(|| "level".into(), |n| n.to_string_lossy().into_owned());
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let io = |source| LoadError::Io { path: path.to_path_buf(), source };
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}

/// Save a level atomically.
pub fn save(level: &Level, path: &Path) -> Result<(), LoadError> {
    write_atomic(path, &to_bytes(level))
}

// ---------------------------------------------------------------------------------------------
// Reading

struct In<'a> {
    data: &'a [u8],
    pos: usize,
    base: usize,
    section: &'static str,
}

impl<'a> In<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], LoadError> {
        if self.data.len() - self.pos < n {
            return Err(LoadError::Truncated {
                section: self.section.to_string(),
                offset: self.base + self.pos,
                need: n,
                have: self.data.len() - self.pos,
            });
        }
        let s = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    fn u8(&mut self) -> Result<u8, LoadError> {
        Ok(self.take(1)?[0])
    }
    fn u16(&mut self) -> Result<u16, LoadError> {
        Ok(u16::from_le_bytes(self.take(2)?.try_into().unwrap_or_default()))
    }
    fn u32(&mut self) -> Result<u32, LoadError> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().unwrap_or_default()))
    }
    fn u64(&mut self) -> Result<u64, LoadError> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap_or_default()))
    }
    fn f64(&mut self) -> Result<f64, LoadError> {
        let v = f64::from_le_bytes(self.take(8)?.try_into().unwrap_or_default());
        self.finite(v)
    }
    /// `v` if it is finite, else the error naming the section.
    fn finite<T: Copy + Into<f64>>(&self, v: T) -> Result<T, LoadError> {
        if !v.into().is_finite() {
            return Err(LoadError::BadValue {
                what: "value in section",
                index: self.pos,
                reason: format!("{} is not finite", self.section),
            });
        }
        Ok(v)
    }
    fn vec3(&mut self) -> Result<DVec3, LoadError> {
        Ok(DVec3::new(self.f64()?, self.f64()?, self.f64()?))
    }
    fn f32(&mut self) -> Result<f32, LoadError> {
        let v = f32::from_le_bytes(self.take(4)?.try_into().unwrap_or_default());
        self.finite(v)
    }
    fn vec3f(&mut self) -> Result<glam::Vec3, LoadError> {
        Ok(glam::Vec3::new(self.f32()?, self.f32()?, self.f32()?))
    }
    fn aabb(&mut self) -> Result<Aabb, LoadError> {
        // Empty boxes store infinities; keep them representable.
        let mut v = [0.0f64; 6];
        for x in &mut v {
            *x = f64::from_le_bytes(self.take(8)?.try_into().unwrap_or_default());
            if x.is_nan() {
                return Err(LoadError::BadValue {
                    what: "bounds in section",
                    index: self.pos,
                    reason: self.section.to_string(),
                });
            }
        }
        Ok(Aabb::new(DVec3::new(v[0], v[1], v[2]), DVec3::new(v[3], v[4], v[5])))
    }
    fn str(&mut self) -> Result<String, LoadError> {
        let n = self.u16()? as usize;
        let b = self.take(n)?;
        String::from_utf8(b.to_vec()).map_err(|_| LoadError::BadValue {
            what: "string in section",
            index: self.pos,
            reason: format!("{} holds invalid UTF-8", self.section),
        })
    }
    /// A record count, checked against the bytes left so a corrupted count cannot allocate wildly.
    fn count(&mut self, record: usize) -> Result<usize, LoadError> {
        let n = self.u32()? as usize;
        let left = self.data.len() - self.pos;
        if n.saturating_mul(record) > left {
            return Err(LoadError::BadCount {
                section: self.section.to_string(),
                count: n as u64,
                length: left as u64,
            });
        }
        Ok(n)
    }
}

/// Parse and validate a level from bytes.
pub fn from_bytes(data: &[u8]) -> Result<Level, LoadError> {
    let mut h = In { data, pos: 0, base: 0, section: "header" };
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
    let mut dir: Vec<([u8; 4], usize, usize)> = Vec::new();
    if count > 64 {
        return Err(LoadError::BadCount { section: "directory".into(), count: count as u64, length: 64 });
    }
    for _ in 0..count {
        let tag: [u8; 4] = h.take(4)?.try_into().unwrap_or_default();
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
    let section = |tag: &'static str| -> Result<In<'_>, LoadError> {
        let &(_, off, len) =
            dir.iter().find(|d| &d.0 == tag.as_bytes()).ok_or_else(|| LoadError::MissingSection(tag.to_string()))?;
        Ok(In { data: &data[off..off + len], pos: 0, base: off, section: tag })
    };

    let mut m = section("META")?;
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
    let n = m.count(1)?;
    let text = std::str::from_utf8(m.take(n)?).map_err(|_| LoadError::BadValue {
        what: "build statistics",
        index: 0,
        reason: "invalid UTF-8".into(),
    })?;
    let build: BuildStats = ron::from_str(text).map_err(|e| LoadError::BadValue {
        what: "build statistics",
        index: 0,
        reason: e.to_string(),
    })?;

    let mut s = section("VERT")?;
    let n = s.count(24)?;
    let vertices = (0..n).map(|_| s.vec3()).collect::<Result<Vec<_>, _>>()?;

    let mut s = section("PLAN")?;
    let n = s.count(32)?;
    let planes = (0..n).map(|_| Ok(Plane::new(s.vec3()?, s.f64()?))).collect::<Result<Vec<_>, LoadError>>()?;

    let mut s = section("NODE")?;
    let n = s.count(60)?;
    let nodes = (0..n)
        .map(|_| Ok(Node { plane: s.u32()?, children: [ChildRef(s.u32()?), ChildRef(s.u32()?)], bounds: s.aabb()? }))
        .collect::<Result<Vec<_>, LoadError>>()?;

    let mut s = section("LEAF")?;
    let n = s.count(73)?;
    let leaves = (0..n)
        .map(|i| {
            let c = s.u8()?;
            let contents = Contents::from_u8(c).ok_or_else(|| LoadError::BadValue {
                what: "leaf",
                index: i,
                reason: format!("unknown contents {c}"),
            })?;
            Ok(Leaf {
                contents,
                first_face: s.u32()?,
                face_count: s.u32()?,
                first_portal: s.u32()?,
                portal_count: s.u32()?,
                sector: s.u32()?,
                cluster: s.u32()?,
                bounds: s.aabb()?,
                first_brush: 0,
                brush_count: 0,
            })
        })
        .collect::<Result<Vec<_>, LoadError>>()?;
    let mut leaves = leaves;

    let mut s = section("FACE")?;
    let n = s.count(22)?;
    let faces = (0..n)
        .map(|i| {
            let plane = s.u32()?;
            let first_vertex = s.u32()?;
            let vertex_count = s.u32()?;
            let material = s.u32()?;
            let light = s.u8()?;
            let k = s.u8()?;
            let kind = FaceKind::from_u8(k).ok_or_else(|| LoadError::BadValue {
                what: "face",
                index: i,
                reason: format!("unknown kind {k}"),
            })?;
            Ok(Face { plane, first_vertex, vertex_count, material, light, kind, leaf: s.u32()? })
        })
        .collect::<Result<Vec<_>, LoadError>>()?;

    let list = |tag: &'static str| -> Result<Vec<u32>, LoadError> {
        let mut s = section(tag)?;
        let n = s.count(4)?;
        (0..n).map(|_| s.u32()).collect()
    };
    let face_vertices = list("FVTX")?;
    let portal_vertices = list("PVTX")?;
    let leaf_portals = list("LPRT")?;

    let mut s = section("PORT")?;
    let n = s.count(20)?;
    let portals = (0..n)
        .map(|_| {
            Ok(Portal { leaves: [s.u32()?, s.u32()?], plane: s.u32()?, first_vertex: s.u32()?, vertex_count: s.u32()? })
        })
        .collect::<Result<Vec<_>, LoadError>>()?;

    let mut s = section("MATS")?;
    let n = s.count(6)?;
    let materials = (0..n)
        .map(|_| {
            let name = s.str()?;
            let c = s.take(3)?;
            Ok(Material { name, colour: [c[0], c[1], c[2]], flags: MaterialFlags(s.u8()?) })
        })
        .collect::<Result<Vec<_>, LoadError>>()?;

    let mut s = section("THNG")?;
    let n = s.count(51)?;
    let things = (0..n)
        .map(|_| {
            Ok(Thing {
                kind: s.u8()?,
                position: s.vec3()?,
                angle: s.f64()?,
                radius: s.f64()?,
                height: s.f64()?,
                doom_type: s.u16()?,
            })
        })
        .collect::<Result<Vec<_>, LoadError>>()?;

    let mut s = section("BRSH")?;
    let n = s.count(57)?;
    let brushes = (0..n)
        .map(|i| {
            let first_plane = s.u32()?;
            let plane_count = s.u32()?;
            let c = s.u8()?;
            let contents = Contents::from_u8(c).ok_or_else(|| LoadError::BadValue {
                what: "brush",
                index: i,
                reason: format!("unknown contents {c}"),
            })?;
            Ok(Brush { first_plane, plane_count, contents, bounds: s.aabb()? })
        })
        .collect::<Result<Vec<_>, LoadError>>()?;
    let mut s = section("BPLN")?;
    let n = s.count(32)?;
    let brush_planes = (0..n).map(|_| Ok(Plane::new(s.vec3()?, s.f64()?))).collect::<Result<Vec<_>, LoadError>>()?;
    let mut s = section("LBRS")?;
    let n = s.count(8)?;
    if n != leaves.len() {
        return Err(LoadError::BadCount { section: "LBRS".into(), count: n as u64, length: leaves.len() as u64 });
    }
    for l in &mut leaves {
        l.first_brush = s.u32()?;
        l.brush_count = s.u32()?;
    }
    if (s.data.len() - s.pos) % 4 != 0 {
        return Err(LoadError::BadCount { section: "LBRS".into(), count: (s.data.len() - s.pos) as u64, length: 4 });
    }
    let rest = (s.data.len() - s.pos) / 4;
    let leaf_brushes = (0..rest).map(|_| s.u32()).collect::<Result<Vec<_>, _>>()?;

    // The PVS is optional: a level compiled with `--vis none` has none.
    let pvs = if dir.iter().any(|d| &d.0 == b"PVS_") {
        let mut s = section("PVS_")?;
        let mode = s.u8()?;
        let mode = crate::vis::VisMode::from_u8(mode).ok_or_else(|| LoadError::BadValue {
            what: "PVS",
            index: 0,
            reason: format!("unknown vis mode {mode}"),
        })?;
        let clusters = s.u32()?;
        let n = s.count(4)?;
        let offsets = (0..n).map(|_| s.u32()).collect::<Result<Vec<_>, _>>()?;
        let n = s.count(1)?;
        let data = s.take(n)?.to_vec();
        Some(crate::vis::Pvs { mode, clusters, offsets, data })
    } else {
        None
    };

    // Props are optional too.
    let (meshes, props, prop_clusters) = if dir.iter().any(|d| &d.0 == b"PROP") {
        let mut s = section("PROP")?;
        let n = s.count(8)?;
        let mut meshes = Vec::with_capacity(n);
        for _ in 0..n {
            let nv = s.count(24)?;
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
            let nl = s.count(12)?;
            let mut levels = Vec::with_capacity(nl);
            for _ in 0..nl {
                let deviation = s.f64()? as f32;
                let ni = s.count(if narrow { 2 } else { 4 })?;
                let indices =
                    (0..ni)
                        .map(|_| if narrow { s.u16().map(u32::from) } else { s.u32() })
                        .collect::<Result<Vec<_>, _>>()?;
                levels.push(crate::lod::LodLevel { indices, deviation });
            }
            meshes.push(crate::lod::LodChain { positions, normals, levels });
        }
        let n = s.count(44)?;
        let props = (0..n)
            .map(|_| {
                Ok(crate::level::Prop {
                    mesh: s.u32()?,
                    origin: s.vec3()?,
                    scale: s.f64()?,
                    yaw: s.f64()?,
                    first_cluster: s.u32()?,
                    cluster_count: s.u32()?,
                })
            })
            .collect::<Result<Vec<_>, LoadError>>()?;
        let n = s.count(4)?;
        let clusters = (0..n).map(|_| s.u32()).collect::<Result<Vec<_>, _>>()?;
        (meshes, props, clusters)
    } else {
        (Vec::new(), Vec::new(), Vec::new())
    };

    let level = Level {
        meshes,
        props,
        prop_clusters,
        pvs,
        brushes,
        brush_planes,
        leaf_brushes,
        name,
        family,
        vertices,
        planes,
        nodes,
        leaves,
        faces,
        face_vertices,
        portals,
        portal_vertices,
        leaf_portals,
        materials,
        things,
        player_start: PlayerStart { eye, yaw },
        root,
        bounds,
        build,
    };
    validate(&level)?;
    Ok(level)
}

/// Load and validate a level file. Errors name the file.
pub fn load(path: &Path) -> Result<Level, LoadError> {
    let data = std::fs::read(path).map_err(|source| LoadError::Io { path: path.to_path_buf(), source })?;
    from_bytes(&data).map_err(|e| LoadError::InFile { path: path.to_path_buf(), error: Box::new(e) })
}

fn check(what: &'static str, index: usize, field: &'static str, value: u64, limit: u64) -> Result<(), LoadError> {
    if value >= limit {
        return Err(LoadError::BadIndex { what, index, field, value, limit });
    }
    Ok(())
}

fn check_range(
    what: &'static str,
    index: usize,
    field: &'static str,
    first: u32,
    count: u32,
    len: usize,
) -> Result<(), LoadError> {
    let end = u64::from(first) + u64::from(count);
    if end > len as u64 {
        return Err(LoadError::BadIndex { what, index, field, value: end, limit: len as u64 + 1 });
    }
    Ok(())
}

/// Check every invariant documented on [`Level`].
pub fn validate(level: &Level) -> Result<(), LoadError> {
    // Props: every index in range, every level a whole number of triangles, sane sizes.
    for (mi, m) in level.meshes.iter().enumerate() {
        if m.levels.is_empty() {
            return Err(LoadError::BadValue { what: "mesh", index: mi, reason: "has no levels".into() });
        }
        if m.normals.len() != m.positions.len()
            || m.positions.iter().any(|p| !p.is_finite())
            || m.normals.iter().any(|n| !(n.is_finite() && n.length() <= 1.001))
        {
            return Err(LoadError::BadValue {
                what: "mesh",
                index: mi,
                reason: "positions or normals missing or not finite".into(),
            });
        }
        for (k, l) in m.levels.iter().enumerate() {
            if l.indices.len() % 3 != 0 || !(l.deviation.is_finite() && l.deviation >= 0.0) {
                return Err(LoadError::BadValue {
                    what: "mesh level",
                    index: k,
                    reason: format!("mesh {mi}: bad triangle list or deviation"),
                });
            }
            for &i in &l.indices {
                check("mesh level", k, "vertex", u64::from(i), m.positions.len() as u64)?;
            }
        }
    }
    let clusters = level.cluster_count() as u64;
    for (i, &c) in level.prop_clusters.iter().enumerate() {
        check("prop cluster", i, "cluster", u64::from(c), clusters)?;
    }
    for (pi, p) in level.props.iter().enumerate() {
        check("prop", pi, "mesh", u64::from(p.mesh), level.meshes.len() as u64)?;
        check_range("prop", pi, "clusters", p.first_cluster, p.cluster_count, level.prop_clusters.len())?;
        if !(p.scale > 0.0 && p.scale < 1e4) {
            return Err(LoadError::BadValue {
                what: "prop",
                index: pi,
                reason: format!("scale {} out of range", p.scale),
            });
        }
    }
    let nv = level.vertices.len() as u64;
    let np = level.planes.len() as u64;
    let nn = level.nodes.len() as u64;
    let nl = level.leaves.len() as u64;
    let nf = level.faces.len();
    let bad = |what, index, reason: &str| Err(LoadError::BadValue { what, index, reason: reason.to_string() });

    for (i, p) in level.planes.iter().enumerate() {
        if (p.normal.length() - 1.0).abs() > 1e-6 {
            return bad("plane", i, "normal is not unit length");
        }
    }
    if level.leaves.first().is_none_or(|l| l.contents != Contents::Solid || l.face_count != 0 || l.portal_count != 0) {
        return bad("leaf", 0, "leaf 0 must be the shared solid leaf, without faces or portals");
    }
    let check_child = |what, index: usize, c: ChildRef, parent: Option<u64>| -> Result<(), LoadError> {
        if c.is_leaf() {
            check(what, index, "leaf child", u64::from(c.index()), nl)
        } else {
            check(what, index, "node child", u64::from(c.index()), nn)?;
            if let Some(p) = parent {
                if u64::from(c.index()) <= p {
                    return Err(LoadError::BadValue {
                        what,
                        index,
                        reason: format!(
                            "child node {} does not follow its parent (nodes must be in pre-order)",
                            c.index()
                        ),
                    });
                }
            }
            Ok(())
        }
    };
    if nn == 0 && !level.root.is_leaf() {
        return bad("root", 0, "root names a node but there are none");
    }
    check_child("root", 0, level.root, None)?;
    if !level.root.is_leaf() && level.root.index() != 0 {
        return bad("root", 0, "the root node must be node 0");
    }
    for (i, n) in level.nodes.iter().enumerate() {
        check("node", i, "plane", u64::from(n.plane), np)?;
        for c in n.children {
            check_child("node", i, c, Some(i as u64))?;
        }
    }
    for (i, l) in level.leaves.iter().enumerate() {
        if !l.contents.is_open() && l.contents != Contents::Sky && (l.face_count != 0 || l.portal_count != 0) {
            return bad("leaf", i, "a solid leaf has faces or portals");
        }
        check_range("leaf", i, "faces", l.first_face, l.face_count, nf)?;
        check_range("leaf", i, "portals", l.first_portal, l.portal_count, level.leaf_portals.len())?;
        for f in &level.faces[l.first_face as usize..(l.first_face + l.face_count) as usize] {
            if f.leaf as usize != i {
                return bad("leaf", i, "lists a face that belongs to another leaf");
            }
        }
    }
    for (i, f) in level.faces.iter().enumerate() {
        check("face", i, "plane", u64::from(f.plane), np)?;
        check("face", i, "material", u64::from(f.material), level.materials.len() as u64)?;
        check("face", i, "leaf", u64::from(f.leaf), nl)?;
        if f.leaf == 0
            || !level.leaves[f.leaf as usize].contents.is_open()
                && level.leaves[f.leaf as usize].contents != Contents::Sky
        {
            return bad("face", i, "belongs to a solid leaf");
        }
        let l = &level.leaves[f.leaf as usize];
        if (i as u32) < l.first_face || (i as u32) >= l.first_face + l.face_count {
            return bad("face", i, "is not in its leaf's face range");
        }
        if f.vertex_count < 3 {
            return bad("face", i, "has fewer than 3 vertices");
        }
        check_range("face", i, "vertices", f.first_vertex, f.vertex_count, level.face_vertices.len())?;
    }
    for (i, &v) in level.face_vertices.iter().enumerate() {
        check("face vertex", i, "vertex", u64::from(v), nv)?;
    }
    for (i, &v) in level.portal_vertices.iter().enumerate() {
        check("portal vertex", i, "vertex", u64::from(v), nv)?;
    }
    for (i, p) in level.portals.iter().enumerate() {
        check("portal", i, "plane", u64::from(p.plane), np)?;
        for l in p.leaves {
            check("portal", i, "leaf", u64::from(l), nl)?;
            if !level.leaves[l as usize].contents.is_open() {
                return bad("portal", i, "opens into a solid leaf");
            }
            if !level.leaf_portal_ids(l).contains(&(i as u32)) {
                return bad("portal", i, "is not listed by one of its leaves");
            }
        }
        if p.leaves[0] == p.leaves[1] {
            return bad("portal", i, "joins a leaf to itself");
        }
        if p.vertex_count < 3 {
            return bad("portal", i, "has fewer than 3 vertices");
        }
        check_range("portal", i, "vertices", p.first_vertex, p.vertex_count, level.portal_vertices.len())?;
    }
    for (i, &p) in level.leaf_portals.iter().enumerate() {
        check("leaf portal", i, "portal", u64::from(p), level.portals.len() as u64)?;
    }
    for (i, l) in level.leaves.iter().enumerate() {
        check_range("leaf", i, "brushes", l.first_brush, l.brush_count, level.leaf_brushes.len())?;
    }
    for (i, &b) in level.leaf_brushes.iter().enumerate() {
        check("leaf brush", i, "brush", u64::from(b), level.brushes.len() as u64)?;
    }
    for (i, b) in level.brushes.iter().enumerate() {
        check_range("brush", i, "planes", b.first_plane, b.plane_count, level.brush_planes.len())?;
        if b.plane_count < 4 {
            return bad("brush", i, "has fewer than 4 planes");
        }
    }
    for (i, p) in level.brush_planes.iter().enumerate() {
        if (p.normal.length() - 1.0).abs() > 1e-6 {
            return bad("brush plane", i, "normal is not unit length");
        }
    }
    if let Some(pvs) = &level.pvs {
        let clusters = crate::vis::cluster_count(level);
        if pvs.clusters as usize != clusters {
            return Err(LoadError::BadValue {
                what: "PVS",
                index: 0,
                reason: format!("has {} clusters, the leaves have {clusters}", pvs.clusters),
            });
        }
        pvs.check().map_err(|reason| LoadError::BadValue { what: "PVS", index: 0, reason })?;
    }
    Ok(())
}
