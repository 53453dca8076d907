//! The compiler: a driver that reads like the algorithm, and one module per stage, each with
//! one entry point returning its own statistics and time.
//!
//! 2D: [`nodes2d::build_nodes`] → [`subsectors::build_subsectors`] → [`extrude::extrude`] →
//! [`tjunc::fix_tjunctions`] → [`Level`].

pub mod brushes;
pub mod bsp3d;
pub mod collision;
pub mod detail;
pub mod extrude;
pub mod faces3d;
pub mod nodes2d;
pub mod outside;
pub mod portals3d;
pub mod subsectors;
pub mod tjunc;

use std::collections::{BTreeMap, HashMap};
use std::path::Path;
use std::time::Instant;

use glam::{DVec2, DVec3};
use serde::Serialize;

use crate::diag::Warning;
use crate::geom::{Aabb, Plane};
use crate::level::{
    BuildStats, ChildRef, Contents, Face, FaceKind, Family, Leaf, Level, Material, MaterialFlags, Node, PlayerStart,
    Portal, Thing,
};
use crate::source::{Map2D, Source};
pub use nodes2d::NodeOptions;

#[derive(Clone, Debug, Default)]
pub struct CompileOptions {
    pub nodes: NodeOptions,
    /// How a WAD's doors are drawn when its map is read.
    pub doors: crate::source::wad::import::Doors,
    /// The PVS to compute at the end of the compile (in the current rayon pool).
    pub vis: crate::vis::VisMode,
    /// Go on past a leak (warn, keep the pointfile in the report, fill nothing outside), as
    /// Quake's qbsp does without `-leaktest`: the level is then viewable with its leak drawn.
    pub allow_leak: bool,
}

/// Everything a compile reports: per-stage statistics, the level's counts, warnings.
#[derive(Clone, Debug, Default, Serialize)]
pub struct CompileReport {
    /// Partition-tree nodes made by the node builder (the 2D tree for a 2D map).
    pub nodes: usize,
    /// Leaves of that tree (subsectors for a 2D map).
    pub leaves: usize,
    pub segs: usize,
    pub splits: usize,
    pub depth_max: usize,
    pub depth_avg: f64,
    pub minisegs: usize,
    /// Leaves of the first (all-sides) build of a brush map; `leaves` is the final build.
    pub first_build_leaves: usize,
    /// With `allow_leak`, the pointfile of the leak the compile went past.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub leak_pointfile: Option<String>,
    /// The compiled level's full 3D tree and contents.
    pub level_nodes: usize,
    pub level_leaves: usize,
    pub level_depth_max: usize,
    pub faces: usize,
    pub portals: usize,
    pub vertices: usize,
    pub tjunctions_fixed: usize,
    /// Collision brushes (one per solid region for 2D maps).
    pub brushes: usize,
    /// Segs not found on their subsector's boundary (0 on a sound map).
    pub segs_lost: usize,
    /// Minisegs and two-sided segs with no neighbouring leaf across them (0 on a closed map).
    pub unmatched_edges: usize,
    /// Subsectors whose polygon came out empty.
    pub degenerate_subsectors: usize,
    pub warnings: usize,
    /// The PVS stage, when one ran.
    pub vis: Option<crate::vis::VisStats>,
    /// Detail geometry with LOD chains (mesh props, patches, terrain tiles), when there is any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lod: Option<detail::LodStats>,
    /// Wall-clock time of each stage and of the whole compile, milliseconds.
    pub stages_ms: BTreeMap<String, f64>,
    pub time_ms: f64,
    #[serde(skip)]
    pub warning_list: Vec<Warning>,
}

/// Why a compile failed.
#[derive(Debug, thiserror::Error)]
pub enum CompileError {
    #[error("{file}: {message}")]
    Failed { file: String, message: String },
    /// The map is open to the void. `pointfile` is the path out (`NAME.pts` text).
    #[error("{file}: leak: {classname} (entity {entity}) at ({:.0}, {:.0}, {:.0}) reaches the void; the map opens near ({:.0}, {:.0}, {:.0})", origin.x, origin.y, origin.z, opening.x, opening.y, opening.z)]
    Leak { file: String, entity: usize, classname: String, origin: DVec3, opening: DVec3, pointfile: String },
}

/// Compile a validated source into a level.
pub fn compile(
    source: &Source,
    file: &Path,
    options: &CompileOptions,
    mut warnings: Vec<Warning>,
) -> Result<(Level, CompileReport), CompileError> {
    let (mut level, mut report) = match source {
        Source::Map2D(map) => compile_2d(map, file, options, &mut warnings)?,
        Source::Map3D(map) => compile_3d(map, file, options, &mut warnings)?,
    };
    // Props live in the leaves they touch: their clusters, for PVS culling.
    level.assign_prop_clusters();
    report.warnings = warnings.len();
    report.warning_list = warnings;
    if options.vis != crate::vis::VisMode::None {
        run_vis(&mut level, &mut report, options.vis, &|_, _| {});
    }
    Ok((level, report))
}

/// The PVS stage: compute the level's PVS and record its statistics in the report.
pub fn run_vis(
    level: &mut Level,
    report: &mut CompileReport,
    mode: crate::vis::VisMode,
    progress: crate::vis::Progress,
) {
    let (pvs, stats) = crate::vis::compute(level, mode, progress);
    level.pvs = Some(pvs);
    report.stages_ms.insert("vis".into(), stats.time_ms);
    report.time_ms += stats.time_ms;
    report.vis = Some(stats);
}

fn compile_2d(
    map: &Map2D,
    file: &Path,
    options: &CompileOptions,
    warnings: &mut Vec<Warning>,
) -> Result<(Level, CompileReport), CompileError> {
    let t0 = Instant::now();
    let mut report = CompileReport::default();

    let mut bsp = nodes2d::build_nodes(map, &options.nodes);
    report.stages_ms.insert("nodes".into(), bsp.stats.time_ms);

    let (polys, sstats) = subsectors::build_subsectors(&mut bsp);
    report.stages_ms.insert("subsectors".into(), sstats.time_ms);
    if sstats.segs_lost > 0 {
        warnings.push(Warning {
            location: crate::diag::Location::file(file),
            message: format!(
                "{} seg(s) are not on their subsector's boundary (overlapping or crossing lines?)",
                sstats.segs_lost
            ),
        });
    }

    let (mut lb, estats) = extrude::extrude(map, &bsp, &polys, file, warnings);
    report.stages_ms.insert("extrude".into(), estats.time_ms);

    let tstats = tjunc::fix_tjunctions(&mut lb);
    report.stages_ms.insert("tjunctions".into(), tstats.time_ms);

    let cstats = collision::build_collision(&mut lb);
    report.stages_ms.insert("collision".into(), cstats.time_ms);
    report.brushes = cstats.brushes;

    let s = &bsp.stats;
    lb.build = BuildStats {
        source: file.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
        segs: s.segs as u64,
        splits: s.splits as u64,
        subsectors: s.subsectors as u64,
        minisegs: sstats.minisegs as u64,
        nodes_2d: s.nodes as u64,
        depth_max: s.depth_max as u64,
        depth_avg: s.depth_avg,
        tjunctions_fixed: (sstats.tjunctions_fixed + tstats.inserted) as u64,
    };
    let level = finish_checked(lb, file)?;

    report.nodes = s.nodes;
    report.leaves = s.subsectors;
    report.segs = s.segs;
    report.splits = s.splits;
    report.depth_max = s.depth_max;
    report.depth_avg = s.depth_avg;
    report.minisegs = sstats.minisegs;
    fill_level_counts(&mut report, &level);
    report.tjunctions_fixed = (sstats.tjunctions_fixed + tstats.inserted) as usize;
    report.segs_lost = sstats.segs_lost;
    report.unmatched_edges = estats.unmatched_edges;
    report.degenerate_subsectors = sstats.degenerate;
    report.time_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok((level, report))
}

fn fill_level_counts(report: &mut CompileReport, level: &Level) {
    report.level_nodes = level.nodes.len();
    report.level_leaves = level.leaves.len();
    report.level_depth_max = level.depth().0;
    report.faces = level.faces.len();
    report.portals = level.portals.len();
    report.vertices = level.vertices.len();
}

/// True for material names that mean "sky" (Doom's `F_SKY1`, Quake's `sky*`).
#[must_use]
pub fn is_sky_name(name: &str) -> bool {
    let u = name.to_ascii_uppercase();
    u.starts_with("F_SKY") || u.starts_with("SKY")
}

fn is_liquid_name(name: &str) -> bool {
    let u = name.to_ascii_uppercase();
    ["NUKAGE", "FWATER", "LAVA", "BLOOD", "SLIME", "WATER", "*"].iter().any(|k| u.starts_with(k) || u.contains("WATER"))
}

/// A stable, pleasant colour for a material name (FNV-1a hash → hue).
#[must_use]
pub fn colour_for_name(name: &str) -> [u8; 3] {
    let mut h: u32 = 0x811c_9dc5;
    for b in name.to_ascii_uppercase().bytes() {
        h ^= u32::from(b);
        h = h.wrapping_mul(0x0100_0193);
    }
    // Muted, mostly earthy hues: what a level's stone, metal and wood would average to.
    let hue = (h % 360) as f64;
    let sat = 0.10 + f64::from((h >> 9) % 28) / 100.0;
    let val = 0.50 + f64::from((h >> 15) % 32) / 100.0;
    hsv(hue, sat, val)
}

fn hsv(h: f64, s: f64, v: f64) -> [u8; 3] {
    let c = v * s;
    let x = c * (1.0 - ((h / 60.0) % 2.0 - 1.0).abs());
    let m = v - c;
    let (r, g, b) = match (h / 60.0) as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    [((r + m) * 255.0) as u8, ((g + m) * 255.0) as u8, ((b + m) * 255.0) as u8]
}

/// Accumulates a level's arrays while stages run, deduplicating planes, vertices and materials.
pub struct LevelBuilder {
    pub name: String,
    pub family: Family,
    pub vertices: Vec<DVec3>,
    pub planes: Vec<Plane>,
    pub nodes: Vec<Node>,
    pub leaves: Vec<Leaf>,
    pub faces: Vec<Face>,
    pub face_vertices: Vec<u32>,
    pub portals: Vec<Portal>,
    pub portal_vertices: Vec<u32>,
    pub leaf_portals: Vec<u32>,
    pub materials: Vec<Material>,
    pub things: Vec<Thing>,
    pub props: Vec<crate::level::Prop>,
    pub meshes: Vec<crate::lod::LodChain>,
    pub player_start: PlayerStart,
    pub root: ChildRef,
    pub build: BuildStats,
    pub brushes: Vec<crate::level::Brush>,
    pub brush_planes: Vec<Plane>,
    pub leaf_brushes: Vec<u32>,
    pub(crate) pending_portals: Vec<(u32, u32, u32, Vec<u32>)>,
    plane_ids: HashMap<[u64; 4], u32>,
    vertex_ids: HashMap<(u32, u64), u32>,
    vertex_grid: HashMap<(i64, i64, i64), Vec<u32>>,
    material_ids: HashMap<String, u32>,
    colour_overrides: HashMap<String, [u8; 3]>,
}

impl LevelBuilder {
    #[must_use]
    pub fn new(name: String, family: Family) -> Self {
        let solid = Leaf::solid();
        Self {
            name,
            family,
            vertices: Vec::new(),
            planes: Vec::new(),
            nodes: Vec::new(),
            leaves: vec![solid],
            faces: Vec::new(),
            face_vertices: Vec::new(),
            portals: Vec::new(),
            portal_vertices: Vec::new(),
            leaf_portals: Vec::new(),
            materials: Vec::new(),
            things: Vec::new(),
            props: Vec::new(),
            meshes: Vec::new(),
            player_start: PlayerStart { eye: DVec3::ZERO, yaw: 0.0 },
            root: ChildRef::SOLID,
            build: BuildStats::default(),
            brushes: Vec::new(),
            brush_planes: Vec::new(),
            leaf_brushes: Vec::new(),
            pending_portals: Vec::new(),
            plane_ids: HashMap::new(),
            vertex_ids: HashMap::new(),
            vertex_grid: HashMap::new(),
            material_ids: HashMap::new(),
            colour_overrides: HashMap::new(),
        }
    }

    pub fn set_material_colour(&mut self, name: &str, colour: [u8; 3]) {
        self.colour_overrides.insert(name.to_ascii_uppercase(), colour);
    }

    /// The index of a plane, adding it if new (exact match).
    pub fn plane(&mut self, p: Plane) -> u32 {
        // Normalise -0.0 so equal planes hash equally.
        let z = |v: f64| if v == 0.0 { 0.0f64 } else { v };
        let key = [z(p.normal.x).to_bits(), z(p.normal.y).to_bits(), z(p.normal.z).to_bits(), z(p.dist).to_bits()];
        if let Some(&i) = self.plane_ids.get(&key) {
            return i;
        }
        let i = self.planes.len() as u32;
        self.planes.push(Plane::new(DVec3::new(z(p.normal.x), z(p.normal.y), z(p.normal.z)), z(p.dist)));
        self.plane_ids.insert(key, i);
        i
    }

    /// The 3D vertex above 2D vertex `v` (at `p`) at height `z`, shared exactly between faces.
    pub fn vertex_at(&mut self, v: u32, p: DVec2, z: f64) -> u32 {
        let key = (v, z.to_bits());
        if let Some(&i) = self.vertex_ids.get(&key) {
            return i;
        }
        let i = self.vertices.len() as u32;
        self.vertices.push(DVec3::new(p.x, p.y, z));
        self.vertex_ids.insert(key, i);
        i
    }

    /// A vertex at `p`, shared with any earlier one within the epsilon.
    pub fn vertex3(&mut self, p: DVec3) -> u32 {
        let key = |q: DVec3| ((q.x * 8.0).floor() as i64, (q.y * 8.0).floor() as i64, (q.z * 8.0).floor() as i64);
        let (lo, hi) =
            (key(p - DVec3::splat(crate::geom::PLANE_EPSILON)), key(p + DVec3::splat(crate::geom::PLANE_EPSILON)));
        for x in lo.0..=hi.0 {
            for y in lo.1..=hi.1 {
                for z in lo.2..=hi.2 {
                    if let Some(list) = self.vertex_grid.get(&(x, y, z)) {
                        for &v in list {
                            if self.vertices[v as usize].distance(p) <= crate::geom::PLANE_EPSILON {
                                return v;
                            }
                        }
                    }
                }
            }
        }
        let i = self.vertices.len() as u32;
        self.vertices.push(p);
        self.vertex_grid.entry(key(p)).or_default().push(i);
        i
    }

    pub fn material(&mut self, name: &str) -> u32 {
        let key = name.to_ascii_uppercase();
        if let Some(&i) = self.material_ids.get(&key) {
            return i;
        }
        let mut flags = 0;
        if is_sky_name(&key) {
            flags |= MaterialFlags::SKY;
        }
        if is_liquid_name(&key) {
            flags |= MaterialFlags::LIQUID;
        }
        let colour = self.colour_overrides.get(&key).copied().unwrap_or_else(|| {
            if flags & MaterialFlags::SKY != 0 {
                [110, 150, 210]
            } else {
                colour_for_name(&key)
            }
        });
        let i = self.materials.len() as u32;
        self.materials.push(Material { name: key.clone(), colour, flags: MaterialFlags(flags) });
        self.material_ids.insert(key, i);
        i
    }

    pub fn push_face(&mut self, plane: u32, verts: &[u32], material: u32, light: u8, kind: FaceKind, leaf: u32) {
        let first = self.face_vertices.len() as u32;
        self.face_vertices.extend_from_slice(verts);
        self.faces.push(Face {
            plane,
            first_vertex: first,
            vertex_count: verts.len() as u32,
            material,
            light,
            kind,
            leaf,
        });
    }

    /// The finished level. Open leaves without a cluster get one each.
    #[must_use]
    pub fn finish(mut self) -> Level {
        if self.leaves.iter().all(|l| l.cluster == u32::MAX) {
            let mut next = 0;
            for l in &mut self.leaves {
                if l.contents.is_open() {
                    l.cluster = next;
                    next += 1;
                }
            }
        }
        let mut bounds = Aabb::EMPTY;
        for l in &self.leaves[1..] {
            bounds = bounds.union(&l.bounds);
        }
        Level {
            name: self.name,
            family: self.family,
            vertices: self.vertices,
            planes: self.planes,
            nodes: self.nodes,
            leaves: self.leaves,
            faces: self.faces,
            face_vertices: self.face_vertices,
            portals: self.portals,
            portal_vertices: self.portal_vertices,
            leaf_portals: self.leaf_portals,
            materials: self.materials,
            things: self.things,
            props: self.props,
            prop_clusters: Vec::new(),
            meshes: self.meshes,
            player_start: self.player_start,
            root: self.root,
            bounds,
            build: self.build,
            brushes: self.brushes,
            brush_planes: self.brush_planes,
            leaf_brushes: self.leaf_brushes,
            pvs: None,
        }
    }
}

/// Finish the level and check it as loading would: a failure here is a compiler bug, said so.
fn finish_checked(lb: LevelBuilder, file: &Path) -> Result<Level, CompileError> {
    let level = lb.finish();
    level.validate().map_err(|e| CompileError::Failed {
        file: file.display().to_string(),
        message: format!("internal error: the compiled level is inconsistent: {e}"),
    })?;
    Ok(level)
}

/// Read and compile any supported input in memory (a convenience for tools and tests).
pub fn compile_file(path: &Path, options: &CompileOptions) -> Result<(Level, CompileReport), crate::Error> {
    let (source, warnings) = crate::source::load_file(path)?;
    Ok(compile(&source, path, options, warnings)?)
}

/// The 3D pipeline: brush windings → brush BSP → portals → outside flood (leak check) → faces
/// from portals → T-junctions → collision brushes → level.
fn compile_3d(
    map: &crate::source::map3d::Map3D,
    file: &Path,
    options: &CompileOptions,
    warnings: &mut Vec<Warning>,
) -> Result<(Level, CompileReport), CompileError> {
    use crate::level::Brush;
    use crate::source::map3d::BrushContents;
    let _ = options;
    let t0 = Instant::now();
    let mut report = CompileReport::default();
    let mut lb = LevelBuilder::new(map.name.clone(), Family::Quake);
    for (name, &c) in &map.colours {
        lb.set_material_colour(name, c);
    }
    let mut planes = brushes::PlaneSet::default();

    let (brushes, bstats) = brushes::make_brushes(map, &mut planes, &mut lb, warnings);
    report.stages_ms.insert("brushes".into(), bstats.time_ms);
    if brushes.iter().all(|b| b.contents == BrushContents::Clip || b.contents.is_liquid()) {
        return Err(CompileError::Failed {
            file: file.display().to_string(),
            message: "the map has no solid brushes".into(),
        });
    }
    let (tree, tstats) = bsp3d::build_tree(&brushes, &planes);
    report.stages_ms.insert("bsp".into(), tstats.time_ms);
    let (portals, pstats) = portals3d::make_portals(&tree, &planes);
    report.stages_ms.insert("portals".into(), pstats.time_ms);
    let (flood, ostats) = outside::flood(&tree, &planes, &portals, map);
    report.stages_ms.insert("outside".into(), ostats.time_ms);
    let outside = match flood {
        Ok(o) => o,
        Err(leak) if options.allow_leak => {
            warnings.push(Warning {
                location: crate::diag::Location::file(file).element(format!("entity {}", leak.entity)),
                message: format!(
                    "leak: {} at ({:.0}, {:.0}, {:.0}) reaches the void near ({:.0}, {:.0}, {:.0}); nothing is filled outside",
                    leak.classname, leak.origin.x, leak.origin.y, leak.origin.z, leak.opening.x, leak.opening.y, leak.opening.z
                ),
            });
            report.leak_pointfile = Some(outside::pointfile(&leak));
            vec![false; tree.leaves.len()]
        }
        Err(leak) => {
            return Err(CompileError::Leak {
                file: file.display().to_string(),
                entity: leak.entity,
                classname: leak.classname.clone(),
                origin: leak.origin,
                opening: leak.opening,
                pointfile: outside::pointfile(&leak),
            })
        }
    };
    let contents: Vec<Contents> =
        tree.leaves.iter().zip(&outside).map(|(l, &o)| if o { Contents::Solid } else { l.contents }).collect();
    // The second build: exposed sides only (see bsp3d's docs).
    let t_second = Instant::now();
    let exposed = faces3d::exposed_sides(&tree, &portals, &brushes, &contents);
    let mut brushes = brushes;
    for b in &mut brushes {
        let id = b.original;
        for s in &mut b.sides {
            s.exposed = s.original && exposed.contains(&(id, s.plane));
        }
    }
    let first_leaves = tree.leaves.len();
    let (tree, tstats) = bsp3d::build_tree(&brushes, &planes);
    let (portals, _) = portals3d::make_portals(&tree, &planes);
    let (flood, _) = outside::flood(&tree, &planes, &portals, map);
    let flood = if report.leak_pointfile.is_some() { Ok(vec![false; tree.leaves.len()]) } else { flood };
    let outside = flood.map_err(|leak| CompileError::Failed {
        file: file.display().to_string(),
        message: format!(
            "internal error: the rebuilt tree leaks at ({:.0}, {:.0}, {:.0}) where the first did not",
            leak.opening.x, leak.opening.y, leak.opening.z
        ),
    })?;
    let contents: Vec<Contents> =
        tree.leaves.iter().zip(&outside).map(|(l, &o)| if o { Contents::Solid } else { l.contents }).collect();
    report.stages_ms.insert("rebuild".into(), t_second.elapsed().as_secs_f64() * 1e3);
    report.first_build_leaves = first_leaves;
    let (mut faces, fstats) = faces3d::make_faces(&tree, &portals, &brushes, &contents);
    report.stages_ms.insert("faces".into(), fstats.time_ms);

    // Clusters numbered densely over the open leaves, in tree order (the PVS rows are bit sets).
    let mut cluster_ids: std::collections::HashMap<u32, u32> = std::collections::HashMap::new();
    let dense: Vec<u32> = tree
        .leaves
        .iter()
        .zip(&contents)
        .map(|(l, c)| {
            if c.is_open() {
                let next = cluster_ids.len() as u32;
                *cluster_ids.entry(l.cluster).or_insert(next)
            } else {
                u32::MAX
            }
        })
        .collect();
    // Leaves: level leaf i + 1 is tree leaf i (leaf 0 stays the spare solid leaf).
    let t_level = Instant::now();
    for i in 0..tree.leaves.len() {
        let mut bounds = Aabb::EMPTY;
        if contents[i].is_open() {
            for &pid in &portals.leaf_portals[i] {
                for &p in &portals.portals[pid as usize].winding.points {
                    bounds.extend(p);
                }
            }
        }
        lb.leaves.push(Leaf {
            contents: contents[i],
            first_face: 0,
            face_count: 0,
            first_portal: 0,
            portal_count: 0,
            bounds,
            sector: u32::MAX,
            first_brush: 0,
            brush_count: 0,
            cluster: dense[i],
        });
    }
    faces.sort_by_key(|f| f.leaf);
    let mut k = 0;
    while k < faces.len() {
        let leaf = faces[k].leaf;
        let first = lb.faces.len() as u32;
        while k < faces.len() && faces[k].leaf == leaf {
            let f = &faces[k];
            let verts: Vec<u32> = f.winding.points.iter().map(|&p| lb.vertex3(p)).collect();
            let mut dedup: Vec<u32> = Vec::with_capacity(verts.len());
            for v in verts {
                if dedup.last() != Some(&v) {
                    dedup.push(v);
                }
            }
            while dedup.len() > 1 && dedup.first() == dedup.last() {
                dedup.pop();
            }
            if dedup.len() >= 3 {
                let plane = lb.plane(f.plane);
                lb.push_face(plane, &dedup, f.material, 200, FaceKind::Brush, leaf + 1);
            }
            k += 1;
        }
        let l = &mut lb.leaves[leaf as usize + 1];
        l.first_face = first;
        l.face_count = lb.faces.len() as u32 - first;
    }
    // Portals between open leaves.
    let mut per_leaf: Vec<Vec<u32>> = vec![Vec::new(); lb.leaves.len()];
    for p in &portals.portals {
        let [portals3d::Elem::Leaf(a), portals3d::Elem::Leaf(b)] = p.sides else { continue };
        if !contents[a as usize].is_open() || !contents[b as usize].is_open() {
            continue;
        }
        let verts: Vec<u32> = p.winding.points.iter().map(|&q| lb.vertex3(q)).collect();
        let plane = lb.plane(p.plane);
        let first = lb.portal_vertices.len() as u32;
        lb.portal_vertices.extend_from_slice(&verts);
        let id = lb.portals.len() as u32;
        lb.portals.push(Portal {
            leaves: [a + 1, b + 1],
            plane,
            first_vertex: first,
            vertex_count: verts.len() as u32,
        });
        per_leaf[a as usize + 1].push(id);
        per_leaf[b as usize + 1].push(id);
    }
    for (leaf, list) in per_leaf.into_iter().enumerate() {
        let l = &mut lb.leaves[leaf];
        l.first_portal = lb.leaf_portals.len() as u32;
        l.portal_count = list.len() as u32;
        lb.leaf_portals.extend(list);
    }
    // Nodes: the tree is already in pre-order; bounds bottom-up.
    let child = |c: bsp3d::TChild| match c {
        bsp3d::TChild::Node(n) => ChildRef::node(n),
        bsp3d::TChild::Leaf(l) => ChildRef::leaf(l + 1),
    };
    for n in &tree.nodes {
        let plane = lb.plane(*planes.get(n.plane));
        lb.nodes.push(Node { plane, children: n.children.map(child), bounds: Aabb::EMPTY });
    }
    for i in (0..lb.nodes.len()).rev() {
        let mut b = Aabb::EMPTY;
        for c in lb.nodes[i].children {
            b = b.union(&if c.is_leaf() {
                lb.leaves[c.index() as usize].bounds
            } else {
                lb.nodes[c.index() as usize].bounds
            });
        }
        lb.nodes[i].bounds = b;
    }
    lb.root = child(tree.root);
    report.stages_ms.insert("level".into(), t_level.elapsed().as_secs_f64() * 1e3);

    let tstats2 = tjunc::fix_tjunctions(&mut lb);
    report.stages_ms.insert("tjunctions".into(), tstats2.time_ms);

    // Collision: the map's own brushes (solid, sky, clip), in every leaf they reach.
    let t_col = Instant::now();
    let mut leaf_lists: Vec<Vec<u32>> = vec![Vec::new(); lb.leaves.len()];
    for b in &brushes {
        if b.contents.is_liquid() {
            continue;
        }
        let poly =
            collision::Polytope { faces: b.sides.iter().map(|s| (*planes.get(s.plane), s.winding.clone())).collect() };
        let (bp, _) = collision::brush_planes(&poly);
        let id = lb.brushes.len() as u32;
        let first = lb.brush_planes.len() as u32;
        lb.brush_planes.extend_from_slice(&bp);
        let c = match b.contents {
            BrushContents::Clip => Contents::Clip,
            BrushContents::Sky => Contents::Sky,
            _ => Contents::Solid,
        };
        lb.brushes.push(Brush { first_plane: first, plane_count: bp.len() as u32, contents: c, bounds: b.bounds });
        let mut stack = vec![tree.root];
        while let Some(ch) = stack.pop() {
            match ch {
                bsp3d::TChild::Leaf(l) => leaf_lists[l as usize + 1].push(id),
                bsp3d::TChild::Node(n) => {
                    let node = &tree.nodes[n as usize];
                    match b.side_of(planes.get(node.plane)) {
                        crate::geom::Side::Front | crate::geom::Side::On => stack.push(node.children[0]),
                        crate::geom::Side::Back => stack.push(node.children[1]),
                        crate::geom::Side::Spanning => {
                            stack.push(node.children[0]);
                            stack.push(node.children[1]);
                        }
                    }
                }
            }
        }
    }
    for (i, list) in leaf_lists.into_iter().enumerate() {
        let l = &mut lb.leaves[i];
        l.first_brush = lb.leaf_brushes.len() as u32;
        l.brush_count = list.len() as u32;
        lb.leaf_brushes.extend(list);
    }
    report.stages_ms.insert("collision".into(), t_col.elapsed().as_secs_f64() * 1e3);

    // Detail geometry (mesh props, terrain tiles, patches): LOD chains, never in the BSP.
    let t_detail = Instant::now();
    if let Some(stats) = detail::build(map, file, &mut lb.meshes, &mut lb.props)? {
        report.lod = Some(stats);
        report.stages_ms.insert("lod".into(), t_detail.elapsed().as_secs_f64() * 1e3);
    }

    // Entities: point entities become things; the player's eye is 22 above a Quake origin.
    for e in map.entities.iter().skip(1) {
        if e.classname == "prop" || e.classname == "terrain" {
            continue;
        }
        let Some(o) = e.origin else { continue };
        let c = e.classname.as_str();
        let kind = if c.starts_with("info_player") {
            crate::source::map2d::ThingKind::PlayerStart
        } else if c.starts_with("monster_") {
            crate::source::map2d::ThingKind::Monster
        } else if c.starts_with("item_") || c.starts_with("weapon_") {
            crate::source::map2d::ThingKind::Item
        } else if c.starts_with("light") {
            crate::source::map2d::ThingKind::Light
        } else {
            crate::source::map2d::ThingKind::Decoration
        };
        lb.things.push(Thing {
            kind: kind as u8,
            position: o - DVec3::Z * 24.0,
            angle: e.angle,
            radius: 16.0,
            height: 56.0,
            doom_type: 0,
        });
    }
    if let Some(ps) = map.player_start() {
        let o = ps.origin.unwrap_or_default();
        lb.player_start = PlayerStart { eye: o + DVec3::Z * 22.0, yaw: ps.angle };
    }
    lb.build = BuildStats {
        source: file.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
        splits: tstats.brush_splits as u64,
        subsectors: tstats.leaves as u64,
        nodes_2d: tstats.nodes as u64,
        depth_max: tstats.depth_max as u64,
        depth_avg: tstats.depth_avg,
        tjunctions_fixed: tstats2.inserted as u64,
        ..BuildStats::default()
    };
    let level = finish_checked(lb, file)?;
    report.nodes = tstats.nodes;
    report.leaves = tstats.leaves;
    report.splits = tstats.brush_splits;
    report.depth_max = tstats.depth_max;
    report.depth_avg = tstats.depth_avg;
    report.brushes = level.brushes.len();
    fill_level_counts(&mut report, &level);
    report.tjunctions_fixed = tstats2.inserted;
    report.time_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok((level, report))
}
