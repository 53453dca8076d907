//! Command lines into engine options, in one place (ripgrep's two layers: the flags as clap
//! parses them here, then the options the engine takes): typed value parsers for sizes,
//! cameras, culling stages and the engine's named enums; argument groups shared by the tools;
//! loading any input; and turning errors into one-line messages and exit codes.

use std::path::Path;
use std::process::ExitCode;

use anyhow::{anyhow, bail, Context, Result};
use clap::builder::{PossibleValuesParser, TypedValueParser};
use sightline::compile::light::{LightMode, LightOptions};
use sightline::compile::{CompileObserver, CompileOptions, CompileReport, NodeOptions};
use sightline::level::Level;
use sightline::render::{Camera, Cull, Method, PropShading, RenderOptions, Shading};
use sightline::source::wad::import::Doors;
use sightline::source::{ImportOptions, SourceError};
use sightline::vis::VisMode;

/// Run a tool's body; print errors as `tool: error: message` (with causes) and exit 1.
pub fn run(tool: &str, body: impl FnOnce() -> Result<()>) -> ExitCode {
    // A closed stdout (`| head`) ends the process as it does any Unix filter, instead of a panic.
    // SAFETY: setting a signal's disposition to the default before any thread is started.
    #[allow(unsafe_code)]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    match body() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let mut msg = format!("{tool}: error: {e}");
            for cause in e.chain().skip(1) {
                let c = cause.to_string();
                if !msg.contains(&c) {
                    msg.push_str(&format!(": {c}"));
                }
            }
            eprintln!("{msg}");
            ExitCode::FAILURE
        }
    }
}

/// The compile `walk` and `vischeck render`/`compare` run on a map source they are given to
/// look at: the portal flood's PVS (`VisMode::Fast`, under a second on every shipped map) rather
/// than the default full pass, because the look does not depend on it (the PVS culls no pixel an
/// exact method draws) and the window should open at once. `mapc build` makes the full one.
#[must_use]
pub fn viewing_compile() -> sightline::compile::CompileOptions {
    sightline::compile::CompileOptions { vis: VisMode::Fast, ..Default::default() }
}

/// A level from a `.lvl` file or a map source (RON, `.map`, or `map` of a WAD) compiled in
/// memory; the compile's warnings go to stderr.
pub fn load_level(
    path: &Path,
    map: Option<&str>,
    import: &ImportOptions,
    options: &CompileOptions,
) -> Result<(Level, Option<CompileReport>)> {
    struct Warnings;
    impl CompileObserver for Warnings {
        fn warning(&self, w: &sightline::diag::Warning) {
            eprintln!("{w}");
        }
    }
    sightline::load_level(path, map, import, options, &Warnings).map_err(|e| match e {
        sightline::Error::Source(e @ SourceError::WadNeedsMap { .. }) => anyhow!("{e}; use --map NAME"),
        e => e.into(),
    })
}

/// A frame size, `WIDTHxHEIGHT`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Size {
    pub width: usize,
    pub height: usize,
}

/// The largest frame side accepted.
pub const MAX_SIZE: usize = 16384;

/// `--size`: `WxH`, e.g. `640x480`, each side 1 to [`MAX_SIZE`].
pub fn parse_size(s: &str) -> Result<Size, String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(|| format!("size {s:?} is not WIDTHxHEIGHT"))?;
    let w: usize = w.trim().parse().map_err(|_| format!("bad width in {s:?}"))?;
    let h: usize = h.trim().parse().map_err(|_| format!("bad height in {s:?}"))?;
    if w == 0 || h == 0 || w > MAX_SIZE || h > MAX_SIZE {
        return Err(format!("size {w}x{h} is outside 1x1 .. {MAX_SIZE}x{MAX_SIZE}"));
    }
    Ok(Size { width: w, height: h })
}

/// `--fov`: a horizontal field of view in degrees, 1 to 179.
pub fn parse_fov(s: &str) -> Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|_| format!("{s:?} is not a number"))?;
    if !(v.is_finite() && (1.0..=179.0).contains(&v)) {
        return Err(format!("{s} is outside 1 .. 179 degrees"));
    }
    Ok(v)
}

/// `--lod-tau`: pixels of projected error props may have (0 = full detail); negative turns
/// props off.
pub fn parse_lod_tau(s: &str) -> Result<f32, String> {
    let v: f32 = s.trim().parse().map_err(|_| format!("{s:?} is not a number"))?;
    if !v.is_finite() || v > 1.0e6 {
        return Err(format!("{s} is not a number of pixels (0 = full detail, negative = no props)"));
    }
    Ok(v)
}

/// `--cull`: a comma list of stages (`frustum`, `backface`, `pvs`, `portals`), `all` or `none`.
pub fn parse_cull(s: &str) -> Result<Cull, String> {
    Cull::parse(s).map_err(|e| e.to_string())
}

/// A value parser for one of an engine enum's names (`all` its values, `name` their names): the
/// help lists every name, and the value arrives typed.
pub fn named<T: Copy + Send + Sync + 'static>(
    all: &'static [T],
    name: fn(T) -> &'static str,
) -> impl TypedValueParser<Value = T> {
    PossibleValuesParser::new(all.iter().map(|&v| name(v)))
        .map(move |s| all.iter().copied().find(|&v| name(v) == s).unwrap_or(all[0]))
}

/// `X,Y,Z,YAW,PITCH` (map units, degrees), or `start` for the level's player start.
pub fn parse_camera(s: &str, level: &Level, fov: f64) -> Result<Camera> {
    if s == "start" {
        let ps = level.player_start;
        return Ok(Camera { position: ps.eye, yaw: ps.yaw, pitch: 0.0, hfov: fov });
    }
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>().with_context(|| format!("bad number {p:?} in camera {s:?}")))
        .collect::<Result<_>>()?;
    if v.len() != 5 {
        bail!("camera {s:?} must be X,Y,Z,YAW,PITCH (5 numbers) or `start`");
    }
    if v.iter().any(|x| !x.is_finite()) {
        bail!("camera {s:?} has a non-finite number");
    }
    Ok(Camera { position: sightline::glam::DVec3::new(v[0], v[1], v[2]), yaw: v[3], pitch: v[4], hfov: fov })
}

/// More worker threads than this many per core only add overhead (and memory).
const THREADS_PER_CORE: usize = 4;

/// `--threads N`: the count to use, at most [`THREADS_PER_CORE`] per available core (a larger
/// request is lowered, and said so); `None` = one per core.
#[must_use]
pub fn threads(tool: &str, requested: Option<usize>) -> Option<usize> {
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
    let cap = cores * THREADS_PER_CORE;
    requested.map(|n| {
        if n > cap {
            eprintln!("{tool}: note: --threads {n} lowered to {cap} ({THREADS_PER_CORE} per core on {cores} cores)");
        }
        n.clamp(1, cap)
    })
}

/// `--threads` (`-t`; also `--jobs`, `-j`): worker threads; the output does not depend on it.
#[derive(clap::Args, Clone, Copy, Debug, Default)]
pub struct ThreadArgs {
    /// Worker threads (default: one per core; at most 4 per core). The output does not depend on it.
    #[arg(short = 't', long = "threads", visible_alias = "jobs", short_alias = 'j', value_parser = clap::value_parser!(u64).range(1..))]
    pub threads: Option<u64>,
}

impl ThreadArgs {
    #[must_use]
    pub fn count(self, tool: &str) -> Option<usize> {
        threads(tool, self.threads.map(|n| usize::try_from(n).unwrap_or(usize::MAX)))
    }
}

/// How a source is read (`ImportOptions`).
#[derive(clap::Args, Clone, Debug, Default)]
pub struct ImportArgs {
    /// Draw a WAD's doors shut, as in the map, instead of open.
    #[arg(long)]
    pub closed_doors: bool,
    /// A folder where a map's texture sources are looked for, by file name, after the map's own
    /// folder: a Quake or 3D map's WAD2 files and PNG folders (worldspawn `wad`) and
    /// `palette.lmp`, a 2D map's Doom WADs and PNG folders (`textures`). Repeatable.
    #[arg(long = "wad-path", value_name = "DIR")]
    pub wad_paths: Vec<std::path::PathBuf>,
}

impl ImportArgs {
    #[must_use]
    pub fn options(&self) -> ImportOptions {
        ImportOptions {
            doors: if self.closed_doors { Doors::AsDrawn } else { Doors::Open },
            wad_paths: self.wad_paths.clone(),
        }
    }
}

/// The node builder's options (`mapc build` and `mapc export-wad`).
#[derive(clap::Args, Clone, Copy, Debug)]
pub struct NodeArgs {
    /// Node builder: cost of one seg split.
    #[arg(long, default_value_t = NodeOptions::default().split_weight)]
    pub split_weight: f64,
    /// Node builder: cost of one seg of imbalance between the two sides.
    #[arg(long, default_value_t = NodeOptions::default().balance_weight)]
    pub balance_weight: f64,
    /// Node builder: diagonal candidate partitions tried per node on large seg sets.
    #[arg(long, default_value_t = NodeOptions::default().max_candidates)]
    pub candidates: usize,
    /// Node builder: largest share of a node's segs either side may hold (0 = no constraint).
    #[arg(long, default_value_t = NodeOptions::default().max_side_ratio)]
    pub max_side_ratio: f64,
    /// Node builder: do not try partitions through vertices that no seg lies on.
    #[arg(long)]
    pub no_vertex_lines: bool,
}

impl NodeArgs {
    #[must_use]
    pub fn options(self) -> NodeOptions {
        NodeOptions {
            split_weight: self.split_weight,
            balance_weight: self.balance_weight,
            max_candidates: self.candidates,
            max_side_ratio: self.max_side_ratio,
            vertex_lines: !self.no_vertex_lines,
        }
    }
}

/// The light stage's options (`mapc build` and `mapc light`).
#[derive(clap::Args, Clone, Copy, Debug)]
pub struct LightArgs {
    /// Brush maps' light stage: `full` (point lights, sun and sky dome with shadows, and
    /// --extra/--extra4; about a second on id e1m1 on 2 cores), `fast` (no sky dome, one
    /// sample a luxel) or `none` (faces lit by orientation). Doom maps keep sector light.
    #[arg(long, default_value = "full", value_parser = named(&LightMode::ALL, LightMode::name))]
    pub light: LightMode,
    /// Light: 2x2 samples a luxel, averaged (smoother shadows, 4x the work).
    #[arg(long, conflicts_with = "extra4")]
    pub extra: bool,
    /// Light: 4x4 samples a luxel (16x the work).
    #[arg(long)]
    pub extra4: bool,
    /// One bounce of indirect light: every lit face gives back its light times its colour
    /// (radiosity's first gather, as ericw-tools' -bounce; id e1m1 4 s, lq_e1m5 21 s on 2 cores).
    #[arg(long)]
    pub bounce: bool,
}

impl LightArgs {
    #[must_use]
    pub fn options(self) -> LightOptions {
        LightOptions {
            mode: self.light,
            extra: if self.extra4 {
                4
            } else if self.extra {
                2
            } else {
                1
            },
            bounce: self.bounce,
        }
    }
}

/// The PVS's options (`mapc build` and `mapc vis`).
#[derive(clap::Args, Clone, Copy, Debug)]
pub struct VisArgs {
    /// The PVS: `full` (portal flow, tight; within --vis-budget: seconds on every Freedoom
    /// map (freedoom2's 32 in about 5 s on 2 cores) and on most Quake maps, up to half a
    /// minute on the largest with --vis-budget 0), `fast` (portal flood: loose, well under a
    /// second) or `none` (`mapc build` only). The default, full, is the engine's
    /// (`VisMode::default`): the PVS a finished level ships with, as Quake's vis without
    /// `-fast`; its cost is bounded by --vis-budget.
    #[arg(long, default_value = VisMode::default().name(), value_parser = named(&VisMode::ALL, VisMode::name))]
    pub vis: VisMode,
    /// The full PVS's work budget in flow steps (about 2-15 million a second on a core); a
    /// level that needs more keeps the portal flood's (looser) rows for the portals left,
    /// and says so. 0 = no limit.
    #[arg(long, default_value_t = sightline::compile::DEFAULT_VIS_BUDGET)]
    pub vis_budget: u64,
}

/// `--force`, on every tool that writes files.
#[derive(clap::Args, Clone, Copy, Debug, Default)]
pub struct ForceArgs {
    /// Replace existing output files that are not outputs of the same kind (never an input of the
    /// run, a directory or a block device).
    #[arg(long, global = true)]
    pub force: bool,
}

impl ForceArgs {
    /// The program's write policy (see `sightline::atomic`): never over an input of the run,
    /// over foreign files only with `--force`.
    #[must_use]
    pub fn policy(self) -> sightline::atomic::WritePolicy {
        sightline::atomic::WritePolicy::program(self.force)
    }
}

/// How a frame looks, shared by `vischeck render` and `walk` (walk's keys change them while
/// walking: 1-5, T, B, G).
#[derive(clap::Args, Clone, Copy, Debug)]
pub struct LookArgs {
    /// The visibility method.
    #[arg(long, default_value = "front-to-back", value_parser = named(&Method::ALL, Method::name))]
    pub method: Method,
    /// How faces are coloured: `textured` (textures and the level's light), `lightmap` (baked
    /// light alone, on mid grey), `fullbright` (textures, no light) or `flat` (one colour per
    /// face, dimmed with distance: the debug look).
    #[arg(long, default_value = "textured", value_parser = named(&Shading::ALL, Shading::name))]
    pub light: Shading,
    /// Lightmaps never brighten a texture beyond its own colours (Quake's overbright off).
    #[arg(long)]
    pub no_overbright: bool,
    /// How props, patches and terrain are shaded: `flat` (one light per triangle), `gouraud`
    /// (light at the vertices, interpolated) or `phong` (normals interpolated, light per pixel).
    #[arg(long, default_value = "gouraud", value_parser = named(&PropShading::ALL, PropShading::name))]
    pub prop_shading: PropShading,
}

impl LookArgs {
    /// These choices over `base`.
    #[must_use]
    pub fn apply(self, base: RenderOptions) -> RenderOptions {
        RenderOptions {
            method: self.method,
            shading: self.light,
            overbright: !self.no_overbright,
            prop_shading: self.prop_shading,
            ..base
        }
    }
}
