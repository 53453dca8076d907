//! The compiler: a driver that reads like the algorithm, and one module per stage, each with
//! one entry point returning its own statistics and time.
//!
//! 2D: [`nodes2d::build_nodes`] → [`subsectors::build_subsectors`] → [`extrude::extrude`] →
//! [`tjunc::fix_tjunctions`] → [`Level`].

pub mod collision;
pub mod extrude;
pub mod nodes2d;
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
}

/// Compile a validated source into a level.
pub fn compile(
    source: &Source,
    file: &Path,
    options: &CompileOptions,
    mut warnings: Vec<Warning>,
) -> Result<(Level, CompileReport), CompileError> {
    match source {
        Source::Map2D(map) => compile_2d(map, file, options, &mut warnings).map(|(level, mut report)| {
            report.warnings = warnings.len();
            report.warning_list = warnings;
            (level, report)
        }),
    }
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
    let level = lb.finish();
    level.validate().map_err(|e| CompileError::Failed {
        file: file.display().to_string(),
        message: format!("internal error: the compiled level is inconsistent: {e}"),
    })?;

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
    pub player_start: PlayerStart,
    pub root: ChildRef,
    pub build: BuildStats,
    pub brushes: Vec<crate::level::Brush>,
    pub brush_planes: Vec<Plane>,
    pub leaf_brushes: Vec<u32>,
    pub(crate) pending_portals: Vec<(u32, u32, u32, Vec<u32>)>,
    plane_ids: HashMap<[u64; 4], u32>,
    vertex_ids: HashMap<(u32, u64), u32>,
    material_ids: HashMap<String, u32>,
    colour_overrides: HashMap<String, [u8; 3]>,
}

impl LevelBuilder {
    #[must_use]
    pub fn new(name: String, family: Family) -> Self {
        let solid = Leaf {
            contents: Contents::Solid,
            first_face: 0,
            face_count: 0,
            first_portal: 0,
            portal_count: 0,
            bounds: Aabb::EMPTY,
            sector: u32::MAX,
            first_brush: 0,
            brush_count: 0,
        };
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
            player_start: PlayerStart { eye: DVec3::ZERO, yaw: 0.0 },
            root: ChildRef::SOLID,
            build: BuildStats::default(),
            brushes: Vec::new(),
            brush_planes: Vec::new(),
            leaf_brushes: Vec::new(),
            pending_portals: Vec::new(),
            plane_ids: HashMap::new(),
            vertex_ids: HashMap::new(),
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

    /// The finished level.
    #[must_use]
    pub fn finish(self) -> Level {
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
            player_start: self.player_start,
            root: self.root,
            bounds,
            build: self.build,
            brushes: self.brushes,
            brush_planes: self.brush_planes,
            leaf_brushes: self.leaf_brushes,
        }
    }
}

/// Read and compile any supported input in memory (a convenience for tools and tests).
pub fn compile_file(path: &Path, options: &CompileOptions) -> Result<(Level, CompileReport), crate::Error> {
    let (source, warnings) = crate::source::load_file(path)?;
    Ok(compile(&source, path, options, warnings)?)
}
