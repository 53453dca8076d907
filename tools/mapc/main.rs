//! (Why this file is long: it is every `mapc` subcommand's argument list and its report, the
//! CLI surface in one place; the work itself is the engine's.)
//!
//! mapc: the map compiler. `mapc build MAP` compiles a map source (a native `.ron` map, or maps
//! of a Doom WAD) into `.lvl` files; `mapc info LEVEL` prints a compiled level's statistics.

mod all;
mod info;
use all::build_all;
use info::info;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Result};
use clap::{Parser, Subcommand};
use serde_json::json;
use sightline::atomic::WritePolicy;
use sightline::compile::export_wad::Reject;
use sightline::compile::{CompileOptions, CompileReport, NodeOptions, PlanClusters};
use sightline::source::{self, Source};
use sightline::vis::VisMode;
use sightline_tools::cli::{self, ImportArgs, LightArgs, NodeArgs, ThreadArgs, VisArgs};
use sightline_tools::progress::Progress;

#[derive(Parser)]
#[command(name = "mapc", version, about = "sightline map compiler: map source -> BSP/portal level (.lvl)")]
struct Cli {
    #[command(subcommand)]
    command: Command,
    #[command(flatten)]
    force: cli::ForceArgs,
}

#[derive(Subcommand)]
enum Command {
    /// Compile a map source (native .ron, or a WAD with --map or --all) into level files.
    Build(BuildArgs),
    /// Rebuild a WAD's nodes with our node builder and write them in vanilla format (NODES, SEGS,
    /// SSECTORS, VERTEXES) with a REJECT built from our full PVS (the map's BLOCKMAP is kept),
    /// for real Doom engines.
    ExportWad {
        input: PathBuf,
        #[arg(short, long)]
        output: PathBuf,
        /// One map (E1M1, MAP01, ...); default: every map.
        #[arg(long)]
        map: Option<String>,
        /// Every map (the default when --map is not given).
        #[arg(long, conflicts_with = "map")]
        all: bool,
        /// One JSON object per map on stdout.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        threads: ThreadArgs,
        /// Keep the map's own REJECT lump instead of building one from our full PVS.
        #[arg(long)]
        keep_reject: bool,
        #[command(flatten)]
        nodes: NodeArgs,
    },
    /// Recompute a level's PVS from its portals (as ericw-tools' vis does for a BSP): the bytes
    /// `mapc build` with the same options writes. The level's light is kept. Given a Quake BSP
    /// (needs -o), our PVS on that BSP's own tree, written as a level.
    Vis {
        level: PathBuf,
        /// Output level; default: LEVEL itself, replaced atomically (a BSP is never replaced).
        #[arg(short, long)]
        output: Option<PathBuf>,
        #[command(flatten)]
        vis: VisArgs,
        #[command(flatten)]
        threads: ThreadArgs,
        /// Print the statistics as one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Relight a brush level from the lights among its entities (as ericw-tools' light does for
    /// a BSP): the bytes `mapc build` with the same options writes.
    Light {
        level: PathBuf,
        /// Output level; default: LEVEL itself, replaced atomically.
        #[arg(short, long)]
        output: Option<PathBuf>,
        #[command(flatten)]
        light: LightArgs,
        #[command(flatten)]
        threads: ThreadArgs,
        /// Print the statistics as one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Print the statistics of a compiled level, or of a Quake BSP (BSP29, 2PSB or BSP2: each
    /// lump's count against the BSP29, vanilla Quake and BSP2 limits).
    Info {
        /// A `.lvl` level or a Quake `.bsp` (told apart by the file's first bytes).
        level: PathBuf,
        #[arg(long)]
        json: bool,
    },
}

/// `mapc build`'s arguments.
#[derive(clap::Args)]
struct BuildArgs {
    input: PathBuf,
    /// Output file; with --all, the output folder. Default: INPUT with the extension .lvl
    /// (for a WAD map: INPUT-MAP.lvl next to the WAD).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// The map to compile from a WAD (E1M1, MAP01, ...).
    #[arg(long)]
    map: Option<String>,
    /// Compile every map of a WAD (two at a time; written and reported in the WAD's order).
    #[arg(long, conflicts_with = "map")]
    all: bool,
    /// Print the statistics as JSON: one object per map, one per line.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    import: ImportArgs,
    #[command(flatten)]
    vis: VisArgs,
    /// A Doom map's PVS clusters: `convex` (neighbouring leaves merged while convex in the
    /// plan: freedoom2's 32 maps in about 5 s on 2 cores) or `leaves` (one a leaf: about 10%
    /// tighter, 2-9x the vis time). Brush maps' clusters come from their structural brushes.
    #[arg(long, default_value = "convex", value_parser = cli::named(&PlanClusters::ALL, PlanClusters::name))]
    vis_clusters: PlanClusters,
    #[command(flatten)]
    threads: ThreadArgs,
    /// Also write the cluster graph as a Quake portal file, OUTPUT with the extension .prt.
    #[arg(long)]
    prt: bool,
    /// On a leak, warn, write NAME.pts and go on (nothing is filled outside, so the level is
    /// bigger and its PVS looser): view the leak with `walk LEVEL` (it finds NAME.pts).
    #[arg(long)]
    allow_leak: bool,
    #[command(flatten)]
    nodes: NodeArgs,
    #[command(flatten)]
    light: LightArgs,
    /// What to write: `lvl` (our level), `bsp29` (Quake's BSP, every engine), `bsp2` (the
    /// limit-removing BSP); default: from OUTPUT's extension (`.bsp`: BSP29, or BSP2 when a BSP29
    /// limit is passed, naming it; anything else: lvl).
    #[arg(long, value_parser = ["lvl", "bsp29", "bsp2"])]
    format: Option<String>,
    /// BSP output: split faces whose texture extents pass N texels (qbsp's -subdivide; 16 to
    /// 240, as software engines refuse lightmaps over 256 texels), or 0 to never split (GL
    /// engines such as quakespasm take faces up to 2,000 texels).
    #[arg(long, default_value_t = 240, value_parser = clap::value_parser!(u32).range(0..=240))]
    subdivide: u32,
}

impl BuildArgs {
    /// The compile these flags ask for.
    fn options(&self) -> CompileOptions {
        CompileOptions {
            nodes: self.nodes.options(),
            vis: self.vis.vis,
            vis_budget: sightline::vis::Budget::steps(self.vis.vis_budget),
            allow_leak: self.allow_leak,
            threads: self.threads.count("mapc"),
            light: self.light.options(),
            clusters: self.vis_clusters,
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let policy = cli.force.policy();
    cli::run("mapc", || match cli.command {
        Command::Build(b) => {
            let options = b.options();
            let import = b.import.options();
            let emit = Emit { json: b.json, prt: b.prt, policy, format: OutFormat::Lvl, subdivide: None };
            if b.all {
                if b.format.as_deref().is_some_and(|f| f != "lvl") {
                    bail!("--all writes levels (.lvl); a Quake BSP is written one map at a time: mapc build MAP.map -o MAP.bsp");
                }
                build_all(&b.input, b.output, emit, &import, &options)
            } else {
                let output = b.output.clone().unwrap_or_else(|| default_output(&b.input, b.map.as_deref()));
                sightline::atomic::check_destination(&output)?;
                if (1..16).contains(&b.subdivide) {
                    bail!(
                        "--subdivide {}: faces are split at luxel lines, 16 texels apart: use 16 to 240, or 0 for none",
                        b.subdivide
                    );
                }
                let emit = Emit {
                    format: OutFormat::choose(b.format.as_deref(), &output),
                    subdivide: (b.subdivide > 0).then_some(f64::from(b.subdivide)),
                    ..emit
                };
                let (source, warnings) = source::load(&b.input, b.map.as_deref(), &import).map_err(map_hint)?;
                build_one(&b.input, &source, warnings, &output, emit, &options)
            }
        }
        Command::ExportWad { input, output, map, all, json, threads, keep_reject, nodes } => {
            // --all and no --map mean the same: every map.
            let map = if all { None } else { map };
            let reject = if keep_reject { Reject::Keep } else { Reject::FromPvs };
            let emit = Emit { json, prt: false, policy, format: OutFormat::Lvl, subdivide: None };
            export_wad(&input, &output, map.as_deref(), emit, threads.count("mapc"), &nodes.options(), reject)
        }
        Command::Vis { level, output, vis, threads, json } => {
            if vis.vis == VisMode::None {
                bail!("mapc vis computes a PVS: --vis fast or full (a level without one: `mapc build --vis none`)");
            }
            let options = CompileOptions {
                vis: vis.vis,
                vis_budget: sightline::vis::Budget::steps(vis.vis_budget),
                threads: threads.count("mapc"),
                ..CompileOptions::default()
            };
            restage(
                &level,
                output.as_deref(),
                Emit { json, prt: false, policy, format: OutFormat::Lvl, subdivide: None },
                Stage::Vis(&options),
            )
        }
        Command::Light { level, output, light, threads, json } => restage(
            &level,
            output.as_deref(),
            Emit { json, prt: false, policy, format: OutFormat::Lvl, subdivide: None },
            Stage::Light(&light.options(), threads.count("mapc")),
        ),
        Command::Info { level, json } => {
            // A `.bsp` name or a BSP's first bytes: a broken BSP gets the BSP reader's message.
            if sightline::bspfile::is_bsp(&level) || level.extension().is_some_and(|e| e.eq_ignore_ascii_case("bsp")) {
                info::bsp_info(&level, json)
            } else {
                info(&level, json)
            }
        }
    })
}

/// A WAD needs a map named: say how, on the command line.
fn map_hint(e: source::SourceError) -> anyhow::Error {
    match e {
        e @ source::SourceError::WadNeedsMap { .. } => anyhow::anyhow!("{e}; use --map NAME or --all"),
        e => e.into(),
    }
}

fn default_output(input: &Path, map: Option<&str>) -> PathBuf {
    match map {
        Some(m) => {
            let stem = input.file_stem().map_or_else(|| "map".into(), |s| s.to_string_lossy().into_owned());
            input.with_file_name(format!("{stem}-{}.lvl", m.to_ascii_uppercase()))
        }
        None => input.with_extension("lvl"),
    }
}

/// What a command writes besides its main output, and how it may write.
#[derive(Clone, Copy, Debug)]
struct Emit {
    /// The report as JSON on stdout.
    json: bool,
    /// The portal file next to the level (`--prt`).
    prt: bool,
    /// `--force` and the input guard.
    policy: WritePolicy,
    /// The main output's format.
    format: OutFormat,
    /// A BSP's face subdivision (`--subdivide`; `None`: none).
    subdivide: Option<f64>,
}

/// `mapc build --format`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum OutFormat {
    Lvl,
    /// BSP29 unless a limit is passed (then BSP2, said).
    BspAuto,
    Bsp29,
    Bsp2,
}

impl OutFormat {
    fn choose(flag: Option<&str>, output: &Path) -> Self {
        match flag {
            Some("bsp29") => OutFormat::Bsp29,
            Some("bsp2") => OutFormat::Bsp2,
            Some(_) => OutFormat::Lvl,
            None if output.extension().is_some_and(|e| e.eq_ignore_ascii_case("bsp")) => OutFormat::BspAuto,
            None => OutFormat::Lvl,
        }
    }
}

fn build_one(
    input: &Path,
    source: &Source,
    warnings: Vec<sightline::diag::Warning>,
    output: &Path,
    emit: Emit,
    options: &CompileOptions,
) -> Result<()> {
    let progress = Progress::new(&format!("vis {}", options.vis.name()));
    let compiled = sightline::compile::compile_with(source, input, options, warnings, &progress);
    progress.finish();
    write_compiled(input, source.name(), compiled, output, emit)
}

/// A stage rerun on a compiled level.
enum Stage<'a> {
    Vis(&'a CompileOptions),
    Light(&'a sightline::compile::light::LightOptions, Option<usize>),
}

/// `mapc vis` and `mapc light`: load LEVEL, rerun the stage as `mapc build` runs it, write the
/// level (LEVEL itself unless `-o` names another file) and report the stage. A level that lacks
/// what the stage needs is refused with what to rebuild.
fn restage(path: &Path, output: Option<&Path>, emit: Emit, stage: Stage<'_>) -> Result<()> {
    let Emit { json, policy, .. } = emit;
    use sightline::level::Family;
    // A Quake BSP is read as a level (its own tree, leaves and faces): `mapc vis` then computes
    // our PVS on another compiler's tree. The result is a level, never written over the BSP.
    let is_bsp = sightline::bspfile::is_bsp(path) || path.extension().is_some_and(|e| e.eq_ignore_ascii_case("bsp"));
    if is_bsp {
        if !matches!(stage, Stage::Vis(_)) {
            bail!(
                "{}: `mapc light` on a BSP is not supported yet (its textures and lightmaps are not read)",
                path.display()
            );
        }
        if output.is_none() {
            bail!("{}: `mapc vis` on a BSP writes a level: name it with -o OUT.lvl", path.display());
        }
    }
    let out = output.unwrap_or(path);
    sightline::atomic::check_destination(out)?;
    let mut level = if is_bsp {
        let options = CompileOptions::default();
        sightline::load_level(path, None, &Default::default(), &options, &sightline::compile::Quiet)?.0
    } else {
        sightline::level::io::load(path)?
    };
    let mut report = CompileReport::default();
    let t0 = std::time::Instant::now();
    struct Warnings;
    impl sightline::compile::CompileObserver for Warnings {
        fn warning(&self, w: &sightline::diag::Warning) {
            eprintln!("{w}");
        }
    }
    let what = match stage {
        Stage::Vis(options) => {
            if level.portals.is_empty() {
                bail!(
                    "{}: the level has no portals to compute a PVS from (one cluster sees only itself); rebuild it from its source with `mapc build`",
                    path.display()
                );
            }
            let progress = Progress::new(&format!("vis {}", options.vis.name()));
            sightline::compile::run_vis_stage(&mut level, &mut report, options, path, &progress);
            progress.finish();
            "vis"
        }
        Stage::Light(options, threads) => {
            if level.family == Family::Doom {
                bail!(
                    "{}: a 2D (Doom) level is lit by its sectors' light, which it keeps; `mapc light` bakes a brush map's lights",
                    path.display()
                );
            }
            if level.entities.is_empty() {
                bail!(
                    "{}: the level keeps no entities to read lights from; rebuild it from its source with `mapc build`",
                    path.display()
                );
            }
            if level.surfaces.is_none() && options.mode != sightline::compile::light::LightMode::None {
                bail!(
                    "{}: the level has no texture axes to lay lightmaps on; rebuild it from its source with `mapc build`",
                    path.display()
                );
            }
            sightline::compile::run_light(&mut level, &mut report, options, threads, path, &Warnings)?;
            "light"
        }
    };
    report.time_ms = t0.elapsed().as_secs_f64() * 1e3;
    report.fill_level_counts(&level);
    if output.is_none() {
        // The user named LEVEL as what to revis or relight: it is replaced whole.
        sightline::level::io::save(&level, out, policy.in_place())?;
    } else {
        sightline::level::io::save(&level, out, policy)?;
    }
    if json {
        let mut v = serde_json::to_value(&report)?;
        v["input"] = json!(path.display().to_string());
        v["output"] = json!(out.display().to_string());
        v["stage"] = json!(what);
        v["warning_messages"] = json!(report.warning_list.iter().map(ToString::to_string).collect::<Vec<_>>());
        println!("{v}");
    } else {
        println!("{} [{what}] -> {}", path.display(), out.display());
        print_stage_lines(&report);
        println!("  time          {:.1} ms", report.time_ms);
        if report.warnings > 0 {
            println!("  {} warning(s)", report.warnings);
        }
    }
    Ok(())
}

/// Write a compiled level (or, for a leak, its pointfile) and report it.
fn write_compiled(
    input: &Path,
    name: &str,
    compiled: Result<(sightline::level::Level, CompileReport), sightline::compile::CompileError>,
    output: &Path,
    emit: Emit,
) -> Result<()> {
    let Emit { json, prt, policy, format, subdivide } = emit;
    let (level, report) = match compiled {
        Ok(r) => r,
        Err(sightline::compile::CompileError::Leak(leak)) => {
            // As Quake tools do: write the path from the entity to the void for the editor (and
            // `walk --pointfile`), and no level.
            let pts = output.with_extension("pts");
            sightline::atomic::write(&pts, leak.pointfile.as_bytes(), policy)?;
            bail!("{leak}; leak path written to {} (no level written)", pts.display());
        }
        Err(e) => return Err(e.into()),
    };
    if let Some(pointfile) = &report.leak_pointfile {
        let pts = output.with_extension("pts");
        sightline::atomic::write(&pts, pointfile.as_bytes(), policy)?;
        eprintln!("mapc: warning: the map leaks; leak path written to {}", pts.display());
    }
    let bsp_report = if format == OutFormat::Lvl {
        sightline::level::io::save(&level, output, policy)?;
        None
    } else {
        Some(write_bsp(&level, output, format, subdivide, policy)?)
    };
    if prt {
        let path = output.with_extension("prt");
        sightline::atomic::write(&path, sightline::vis::portal_file(&level).as_bytes(), policy)?;
    }
    if json {
        let mut v = serde_json::to_value(&report)?;
        v["input"] = json!(input.display().to_string());
        v["map"] = json!(name);
        v["output"] = json!(output.display().to_string());
        v["warning_messages"] = json!(report.warning_list.iter().map(ToString::to_string).collect::<Vec<_>>());
        if let Some(b) = &bsp_report {
            v["bsp"] = b.json();
        }
        println!("{v}");
    } else {
        print_report(input, name, output, &report);
        if let Some(b) = &bsp_report {
            b.print();
        }
    }
    Ok(())
}

fn print_report(input: &Path, name: &str, output: &Path, r: &CompileReport) {
    println!("{} [{name}] -> {}", input.display(), output.display());
    // A brush map's tree splits brushes, not segs: no segs column for it.
    let segs = if r.segs > 0 { format!("{:>8} segs ", r.segs) } else { format!("{:>14}", "") };
    println!(
        "  node builder  {:>8} nodes {:>8} leaves {segs}{:>6} splits  depth max {} avg {:.2}",
        r.nodes, r.leaves, r.splits, r.depth_max, r.depth_avg
    );
    println!(
        "  level         {:>8} nodes {:>8} leaves {:>8} faces {:>6} portals  {} vertices, {} T-junctions fixed",
        r.level_nodes, r.level_leaves, r.faces, r.portals, r.vertices, r.tjunctions_fixed
    );
    if let Some(l) = &r.lod {
        println!(
            "  lod           {:>8} props  {:>8} chains {:>8} levels  {} mesh props, {} patches, {} terrain tiles; {} triangles at full detail, {} coarsest; {:.1} MB",
            l.props,
            l.chains,
            l.levels,
            l.mesh_props,
            l.patches,
            l.terrain_tiles,
            l.triangles_full,
            l.triangles_coarsest,
            l.bytes as f64 / 1e6
        );
    }
    print_stage_lines(r);
    let stages: Vec<String> = r.stages_ms.iter().map(|(k, v)| format!("{k} {v:.1}")).collect();
    println!("  time          {:.1} ms ({})", r.time_ms, stages.join(", "));
    if r.warnings > 0 {
        println!("  {} warning(s)", r.warnings);
    }
}

/// The report's PVS, light and light grid lines (a build's, and `mapc vis`/`mapc light`'s).
fn print_stage_lines(r: &CompileReport) {
    if let Some(v) = &r.vis {
        println!(
            "  vis {:<9} {:>8} clusters {:>7} portals  visible per cluster {:.1} (flood {:.1}), {} bytes ({} raw), {} threads",
            v.mode,
            v.clusters,
            v.portals,
            v.mean_visible,
            v.mean_visible_fast,
            v.compressed_bytes,
            v.uncompressed_bytes,
            v.threads
        );
    }
    if let Some(l) = &r.light {
        println!(
            "  light {:<7} {:>8} lights   {:>7} faces    {} luxels ({} samples, {}), {} shadow rays, {} sky rays ({} dome directions){}, {:.0} ms",
            l.mode,
            l.lights,
            l.faces_lit,
            l.luxels,
            l.samples,
            if l.rgb { "RGB" } else { "grey" },
            l.shadow_rays,
            l.sky_rays,
            l.dome_rays,
            if l.bounce_emitters > 0 {
                format!(", bounce {} emitters ({}x{} luxels) {} rays", l.bounce_emitters, l.bounce_block, l.bounce_block, l.bounce_rays)
            } else {
                String::new()
            },
            l.time_ms
        );
    }
    if let Some(g) = &r.light_grid {
        println!(
            "  light grid    {:>8} corners  {:>7} open     {}x{}x{} of {}x{}x{} units, {} shadow rays, {} sky rays, {} bytes, {:.0} ms",
            g.corners,
            g.open_corners,
            g.dims[0],
            g.dims[1],
            g.dims[2],
            g.cell[0],
            g.cell[1],
            g.cell[2],
            g.shadow_rays,
            g.sky_rays,
            g.bytes,
            g.time_ms
        );
    }
}

fn export_wad(
    input: &Path,
    output: &Path,
    map: Option<&str>,
    emit: Emit,
    threads: Option<usize>,
    options: &NodeOptions,
    reject: Reject,
) -> Result<()> {
    let json = emit.json;
    use rayon::prelude::*;
    use sightline::compile::export_wad::{export_map_with, write_pwad};
    let t0 = std::time::Instant::now();
    sightline::atomic::check_destination(output)?;
    let wad = source::wad::Wad::open(input)?;
    let maps = match map {
        Some(m) => vec![m.to_ascii_uppercase()],
        None => wad.map_names(),
    };
    if maps.is_empty() {
        bail!("{}: the WAD has no maps", input.display());
    }
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads.unwrap_or(0)).build()?;
    let results: Vec<_> = pool.install(|| {
        maps.par_iter()
            .map(|name| wad.read_map(name).and_then(|dm| export_map_with(&wad, &dm, options, reject)))
            .collect()
    });
    let mut lumps = Vec::new();
    let mut worst: f64 = 0.0;
    for r in results {
        let e = r?;
        for w in &e.warnings {
            eprintln!("{w}");
        }
        let s = &e.stats;
        worst = worst.max(s.worst_rounding);
        if json {
            println!("{}", serde_json::to_string(s)?);
        } else {
            println!(
                "{:<6} {:>6} segs {:>5} splits {:>5} subsectors {:>5} nodes  depth max {:>2} avg {:>5.2}  worst rounding {:.3}  REJECT {} pairs (the map's {}){}",
                s.map,
                s.segs,
                s.splits,
                s.subsectors,
                s.nodes,
                s.depth_max,
                s.depth_avg,
                s.worst_rounding,
                s.reject_pairs,
                s.reject_shipped_pairs,
                if s.zero_length_segs > 0 { format!(" ({} segs rounded to zero length)", s.zero_length_segs) } else { String::new() }
            );
        }
        lumps.extend(e.lumps);
    }
    write_pwad(output, &lumps, emit.policy)?;
    if !json {
        println!(
            "{} -> {}: {} map(s) in {:.0} ms; worst split-vertex rounding {:.3} units",
            input.display(),
            output.display(),
            maps.len(),
            t0.elapsed().as_secs_f64() * 1e3,
            worst
        );
    }
    Ok(())
}

/// What `mapc build -o X.bsp` wrote.
struct BspReport {
    version: sightline::bspfile::Version,
    /// Why BSP2 was chosen (the BSP29 limit passed).
    promoted: Option<String>,
    counts: [usize; 15],
    stats: sightline::compile::to_bsp::ExportStats,
    lit: Option<PathBuf>,
    bytes: usize,
}

impl BspReport {
    fn json(&self) -> serde_json::Value {
        let lumps: serde_json::Map<String, serde_json::Value> =
            sightline::bspfile::LUMP_NAMES.iter().zip(self.counts).map(|(n, c)| ((*n).to_string(), json!(c))).collect();
        json!({
            "format": self.version.name(),
            "promoted_to_bsp2": self.promoted,
            "bytes": self.bytes,
            "lumps": lumps,
            "level_faces": self.stats.level_faces,
            "faces": self.stats.faces,
            "subdivided_faces": self.stats.subdivided,
            "off_node_faces": self.stats.off_node_faces,
            "placeholder_textures": self.stats.placeholders,
            "clipnodes_hull1": self.stats.clipnodes[0],
            "clipnodes_hull2": self.stats.clipnodes[1],
            "hulls_ms": self.stats.hull_ms,
            "lit_file": self.lit.as_ref().map(|p| p.display().to_string()),
        })
    }

    fn print(&self) {
        let c = &self.counts;
        use sightline::bspfile::lump;
        println!(
            "  {}: {} bytes, {} faces ({} level faces, {} subdivided), {} nodes, {} leafs, {} clipnodes (hull 1 {}, hull 2 {}, {:.0} ms), {} models, {} textures{}",
            self.version.name(),
            self.bytes,
            c[lump::FACES],
            self.stats.level_faces,
            self.stats.subdivided,
            c[lump::NODES],
            c[lump::LEAFS],
            c[lump::CLIPNODES],
            self.stats.clipnodes[0],
            self.stats.clipnodes[1],
            self.stats.hull_ms,
            c[lump::MODELS],
            c[lump::TEXTURES],
            self.lit.as_ref().map_or_else(String::new, |p| format!(", light colour in {}", p.display())),
        );
        if let Some(why) = &self.promoted {
            eprintln!("mapc: {why}");
        }
        if !self.stats.placeholders.is_empty() {
            eprintln!(
                "mapc: warning: {} texture(s) not found, written as placeholders: {}",
                self.stats.placeholders.len(),
                self.stats.placeholders.join(", ")
            );
        }
    }
}

/// Write `level` as a Quake BSP (and its `.lit` when the light is coloured).
fn write_bsp(
    level: &sightline::level::Level,
    output: &Path,
    format: OutFormat,
    subdivide: Option<f64>,
    policy: WritePolicy,
) -> Result<BspReport> {
    use sightline::bspfile::Version;
    let options = sightline::compile::to_bsp::ExportOptions { subdivide };
    let export = sightline::compile::to_bsp::level_to_bsp(level, &options)
        .map_err(|e| anyhow::anyhow!("{}: {e}", output.display()))?;
    // Past vanilla's 32,767 clip nodes only FitzQuake's descendants read BSP29's children (as
    // unsigned), and even they warn: such a map is BSP2's.
    let clip = export.bsp.clipnodes.len();
    let overflow = sightline::bspfile::bsp29_overflow(&export.bsp).or((clip > 32_767 && format == OutFormat::BspAuto)
        .then_some(("clipnodes (vanilla's signed children)", clip as u64, 32_767)));
    let (version, promoted) = match (format, overflow) {
        (OutFormat::Bsp2, _) => (Version::Bsp2, None),
        (OutFormat::Bsp29, Some((lump, n, limit))) => bail!(
            "{}: {lump} holds {n}, more than BSP29's {limit}: write BSP2 (--format bsp2, or leave --format out)",
            output.display()
        ),
        (_, Some((lump, n, limit))) => (
            Version::Bsp2,
            Some(format!("{lump} holds {n}, more than BSP29's {limit}: written as BSP2 (quakespasm, FTE, ironwail and other modern engines load it)")),
        ),
        _ => (Version::Bsp29, None),
    };
    let bytes =
        sightline::bspfile::write(&export.bsp, version).map_err(|e| anyhow::anyhow!("{}: {e}", output.display()))?;
    let lit = export.lit.as_ref().map(|_| output.with_extension("lit"));
    sightline::atomic::write(output, &bytes, policy)?;
    if let (Some(path), Some(data)) = (&lit, &export.lit) {
        sightline::atomic::write(path, data, policy)?;
    }
    Ok(BspReport { version, promoted, counts: export.bsp.counts(), stats: export.stats, lit, bytes: bytes.len() })
}
