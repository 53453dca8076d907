//! The compiler: a driver per map kind that reads like the algorithm, one module per stage
//! (each with one entry point returning its own statistics), and the shared pieces (the level
//! under construction, materials, entities).
//!
//! - 2D ([`pipeline2d`]): [`nodes2d::build_nodes`] → [`subsectors::build_subsectors`] →
//!   [`extrude::extrude`] → [`tjunc::fix_tjunctions`] → [`collision::build_2d`].
//! - 3D ([`pipeline3d`]): [`brushes::make_brushes`] → [`bsp3d::build_tree`] →
//!   [`portals3d::make_portals`] → [`outside::flood`] → the rebuild from exposed sides →
//!   [`faces3d::make_faces`] → [`emit3d::emit`] → T-junctions → [`collision::build_3d`] →
//!   [`detail::build`] → [`entities::place`].
//! - Both: props placed in their clusters, then the PVS ([`crate::vis::compute`]).
//!
//! A new stage is a module here with one entry point, called from the drivers through
//! [`CompileReport::stage`], which times it under its name (`stages_ms` in the JSON report).

mod brushes;
mod bsp3d;
mod builder;
mod collision;
mod detail;
mod emit3d;
mod entities;
pub mod export_wad;
mod extrude;
mod faces3d;
pub mod from_bsp;
pub mod light;
mod models;
pub mod nodes2d;
pub mod outside;
mod pipeline2d;
mod pipeline3d;
mod portals3d;
mod skins2d;
mod skins3d;
pub mod subsectors;
mod tjunc;
pub mod to_bsp;

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use glam::DVec3;
use serde::Serialize;

pub use crate::materials::{colour_for_name, is_sky_name};
pub use builder::LevelBuilder;
pub use detail::LodStats;
pub use nodes2d::NodeOptions;

use crate::diag::{Location, Warning};
use crate::level::Level;
use crate::source::Source;

#[derive(Clone, Debug)]
pub struct CompileOptions {
    pub nodes: NodeOptions,
    /// The PVS to compute at the end of the compile.
    pub vis: crate::vis::VisMode,
    /// The full PVS's work budget (flow steps; see [`crate::vis::Budget`]).
    pub vis_budget: crate::vis::Budget,
    /// Go on past a leak (warn, keep the pointfile in the report, fill nothing outside), as
    /// Quake's qbsp does without `-leaktest`: the level is then viewable with its leak drawn.
    pub allow_leak: bool,
    /// Worker threads for the parallel stages (the PVS); `None`: the current rayon pool. The
    /// output does not depend on it.
    pub threads: Option<usize>,
    /// The light stage (brush maps only; 2D levels keep their sector light).
    pub light: light::LightOptions,
    /// How a 2D level's leaves become PVS clusters.
    pub clusters: PlanClusters,
}

/// How a 2D level's open leaves are grouped into the clusters its PVS is computed for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PlanClusters {
    /// Neighbouring leaves merged while their union stays convex in the plan: the BSP's
    /// partitions cut rooms into many leaves, and the flow's work grows with the square of the
    /// clusters (freedoom2 MAP12: 6,504 leaves, 2,906 clusters), at some tightness.
    #[default]
    Convex,
    /// One cluster per open leaf: the tightest PVS, the most work.
    Leaves,
}

impl PlanClusters {
    pub const ALL: [PlanClusters; 2] = [PlanClusters::Convex, PlanClusters::Leaves];

    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            PlanClusters::Convex => "convex",
            PlanClusters::Leaves => "leaves",
        }
    }
}

/// The default full-vis budget, in flow steps: a few seconds of flow on a core; a level that
/// needs more keeps the portal flood's rows for the rest and says so.
pub const DEFAULT_VIS_BUDGET: u64 = 5_000_000;

impl Default for CompileOptions {
    fn default() -> Self {
        Self {
            nodes: NodeOptions::default(),
            vis: crate::vis::VisMode::default(),
            vis_budget: crate::vis::Budget::steps(DEFAULT_VIS_BUDGET),
            allow_leak: false,
            threads: None,
            light: light::LightOptions::default(),
            clusters: PlanClusters::default(),
        }
    }
}

/// What a compile tells its caller while it runs: progress of long stages and the warnings.
/// Called from worker threads.
pub trait CompileObserver: Sync {
    /// `done` of `total` work units of `stage` are finished.
    fn progress(&self, _stage: &str, _done: usize, _total: usize) {}
    /// A stage noticed something and repaired or ignored it.
    fn warning(&self, _warning: &Warning) {}
}

/// An observer that ignores everything.
pub struct Quiet;
impl CompileObserver for Quiet {}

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
    /// Portals of the first build of a brush map (`portals` counts the final level's).
    pub first_build_portals: usize,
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
    /// The light stage's statistics (brush maps compiled with `--light fast|full`).
    pub light: Option<light::LightStats>,
    /// The light grid's statistics (brush maps with props, patches or terrain, and lights).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub light_grid: Option<light::grid::GridStats>,
    /// Detail geometry with LOD chains (mesh props, patches, terrain tiles), when there is any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lod: Option<detail::LodStats>,
    /// Wall-clock time of each stage and of the whole compile, milliseconds.
    pub stages_ms: BTreeMap<String, f64>,
    pub time_ms: f64,
    #[serde(skip)]
    pub warning_list: Vec<Warning>,
}

impl CompileReport {
    /// Run one stage, recording its wall-clock time under `name`.
    pub fn stage<T>(&mut self, name: &str, run: impl FnOnce() -> T) -> T {
        let t = Instant::now();
        let out = run();
        self.stages_ms.insert(name.to_string(), t.elapsed().as_secs_f64() * 1e3);
        out
    }

    /// Record the level's own counts (nodes, leaves, faces, portals, vertices).
    pub fn fill_level_counts(&mut self, level: &Level) {
        self.level_nodes = level.nodes.len();
        self.level_leaves = level.leaves.len();
        self.level_depth_max = level.depth().0;
        self.faces = level.faces.len();
        self.portals = level.portals.len();
        self.vertices = level.vertices.len();
    }
}

/// Why a compile failed.
#[derive(Debug, thiserror::Error)]
pub enum CompileError {
    /// The map has nothing to build a world from.
    #[error("{}: the map has no solid brushes", file.display())]
    NoSolidBrushes { file: std::path::PathBuf },
    /// An entity of a brush map is unusable (bad model, patch or heightmap).
    #[error("{location}: ({classname}): {message}")]
    Entity { location: Box<Location>, classname: String, message: String },
    /// The compiler broke one of its own invariants (a bug: please report it with the map).
    #[error("{}: internal error: {message}", file.display())]
    Internal { file: std::path::PathBuf, message: String },
    /// The map is open to the void.
    #[error(transparent)]
    Leak(Box<LeakError>),
}

/// A map open to the void: which entity reaches it, where it opens, and the path out.
#[derive(Debug, thiserror::Error)]
#[error("{file}: leak: {classname} (entity {entity}) at ({:.0}, {:.0}, {:.0}) reaches the void; the map opens near ({:.0}, {:.0}, {:.0})", origin.x, origin.y, origin.z, opening.x, opening.y, opening.z)]
pub struct LeakError {
    pub file: String,
    pub entity: usize,
    pub classname: String,
    pub origin: DVec3,
    pub opening: DVec3,
    /// The path from the entity to the void, as a pointfile (`NAME.pts` text).
    pub pointfile: String,
}

/// Compile a validated source into a level.
pub fn compile(
    source: &Source,
    file: &Path,
    options: &CompileOptions,
    warnings: Vec<Warning>,
) -> Result<(Level, CompileReport), CompileError> {
    compile_with(source, file, options, warnings, &Quiet)
}

/// [`compile`], telling `observer` the warnings (when the stages before the PVS are done) and
/// the PVS's progress.
pub fn compile_with(
    source: &Source,
    file: &Path,
    options: &CompileOptions,
    mut warnings: Vec<Warning>,
    observer: &dyn CompileObserver,
) -> Result<(Level, CompileReport), CompileError> {
    let t0 = Instant::now();
    let (mut level, mut report) = match source {
        Source::Map2D(map) => pipeline2d::compile(map, file, options, &mut warnings)?,
        Source::Map3D(map) => pipeline3d::compile(map, file, options, &mut warnings)?,
    };
    // Props live in the leaves they touch: their clusters, for PVS culling.
    level.assign_prop_clusters();
    for w in &warnings {
        observer.warning(w);
    }
    report.warnings = warnings.len();
    report.warning_list = warnings;
    report.time_ms = t0.elapsed().as_secs_f64() * 1e3;
    if options.vis != crate::vis::VisMode::None {
        run_vis_stage(&mut level, &mut report, options, file, observer);
    }
    if matches!(source, Source::Map3D(_)) {
        run_light(&mut level, &mut report, &options.light, options.threads, file, observer)?;
    }
    Ok((level, report))
}

/// The PVS stage as a compile runs it: `options.vis` within `options.vis_budget` on
/// `options.threads`, its progress told to `observer` and a budget warning recorded. The same
/// for a level just compiled and for one loaded from a file (`mapc vis`).
pub fn run_vis_stage(
    level: &mut Level,
    report: &mut CompileReport,
    options: &CompileOptions,
    file: &Path,
    observer: &dyn CompileObserver,
) {
    let progress = |done, total| observer.progress("vis", done, total);
    in_pool(options.threads, || run_vis(level, report, options.vis, options.vis_budget, &progress));
    if let Some(message) = report.vis.as_ref().and_then(crate::vis::VisStats::budget_warning) {
        let w = Warning { location: Location::file(file), message };
        observer.warning(&w);
        report.warnings += 1;
        report.warning_list.push(w);
    }
}

/// The light stage: bake a brush level's lightmaps and light grid from the lights among its
/// entities, replacing any it had (`--light none` removes them), with the warnings told to
/// `observer` and recorded in `report`. The same for a level just compiled and for one loaded
/// from a file (`mapc light`): the bytes depend only on the level and the options.
pub fn run_light(
    level: &mut Level,
    report: &mut CompileReport,
    options: &light::LightOptions,
    threads: Option<usize>,
    file: &Path,
    observer: &dyn CompileObserver,
) -> Result<(), CompileError> {
    level.lightmaps = None;
    level.light_grid = None;
    let mut light_warnings = Vec::new();
    let baked = in_pool(threads, || light::bake(level, options, &mut light_warnings, file));
    for w in light_warnings {
        observer.warning(&w);
        report.warnings += 1;
        report.warning_list.push(w);
    }
    if let Some((lightmaps, stats)) = baked {
        level.lightmaps = Some(lightmaps);
        loadable(level, file, "lightmaps")?;
        report.stages_ms.insert("light".into(), stats.time_ms);
        report.time_ms += stats.time_ms;
        report.light = Some(stats);
    }
    if let Some((grid, stats)) = in_pool(threads, || light::grid::bake(level, options)) {
        level.light_grid = Some(grid);
        loadable(level, file, "a light grid")?;
        report.stages_ms.insert("light grid".into(), stats.time_ms);
        report.time_ms += stats.time_ms;
        report.light_grid = Some(stats);
    }
    Ok(())
}

/// The light stage's output must be what the loader accepts: an internal error if not.
fn loadable(level: &Level, file: &Path, what: &str) -> Result<(), CompileError> {
    level.validate().map_err(|e| CompileError::Internal {
        file: file.to_path_buf(),
        message: format!("the light stage wrote {what} the loader refuses: {e}"),
    })
}

/// Run `work` in a pool of `threads` workers, or in the current pool when `None` (or when the
/// pool cannot be made: the output does not depend on the thread count).
fn in_pool<T: Send>(threads: Option<usize>, work: impl FnOnce() -> T + Send) -> T {
    match threads.map(|n| rayon::ThreadPoolBuilder::new().num_threads(n).build()) {
        Some(Ok(pool)) => pool.install(work),
        _ => work(),
    }
}

/// The PVS stage: compute the level's PVS and record its statistics in the report.
pub fn run_vis(
    level: &mut Level,
    report: &mut CompileReport,
    mode: crate::vis::VisMode,
    budget: crate::vis::Budget,
    progress: crate::vis::Progress,
) {
    let (pvs, stats) = crate::vis::compute(level, mode, budget, progress);
    level.pvs = Some(pvs);
    report.stages_ms.insert("vis".into(), stats.time_ms);
    report.time_ms += stats.time_ms;
    report.vis = Some(stats);
}
