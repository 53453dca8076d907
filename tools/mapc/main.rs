//! mapc: the map compiler. `mapc build MAP` compiles a map source (a native `.ron` map, or maps
//! of a Doom WAD) into `.lvl` files; `mapc info LEVEL` prints a compiled level's statistics.

mod all;
use all::build_all;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Result};
use clap::{Parser, Subcommand};
use serde_json::json;
use sightline::compile::export_wad::Reject;
use sightline::compile::light::{LightMode, LightOptions};
use sightline::compile::{CompileOptions, CompileReport, NodeOptions, PlanClusters};
use sightline::source::{self, Source};
use sightline::vis::VisMode;
use sightline_tools::cli::{self, ImportArgs, NodeArgs, ThreadArgs};
use sightline_tools::progress::Progress;

#[derive(Parser)]
#[command(name = "mapc", version, about = "sightline map compiler: map source -> BSP/portal level (.lvl)")]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Replace existing output files that are not outputs of the same kind (never an input of the
    /// run, a directory or a block device).
    #[arg(long, global = true)]
    force: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Compile a map source (native .ron, or a WAD with --map or --all) into level files.
    Build {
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
        /// The PVS: `full` (portal flow, tight; within --vis-budget: seconds on every Freedoom
        /// map (freedoom2's 32 in about 5 s on 2 cores) and on most Quake maps, up to half a
        /// minute on the largest with --vis-budget 0), `fast` (portal flood: loose, well under a
        /// second) or `none`.
        #[arg(long, default_value = "full", value_parser = cli::named(&VisMode::ALL, VisMode::name))]
        vis: VisMode,
        /// The full PVS's work budget in flow steps (about 2-15 million a second on a core); a
        /// level that needs more keeps the portal flood's (looser) rows for the portals left,
        /// and says so. 0 = no limit.
        #[arg(long, default_value_t = sightline::compile::DEFAULT_VIS_BUDGET)]
        vis_budget: u64,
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
        /// Brush maps' light stage: `full` (point lights, sun and sky dome with shadows, and
        /// --extra/--extra4; about a second on id e1m1 on 2 cores), `fast` (no sky dome, one
        /// sample a luxel) or `none` (faces lit by orientation). Doom maps keep sector light.
        #[arg(long, default_value = "full", value_parser = cli::named(&LightMode::ALL, LightMode::name))]
        light: LightMode,
        /// Light: 2x2 samples a luxel, averaged (smoother shadows, 4x the work).
        #[arg(long, conflicts_with = "extra4")]
        extra: bool,
        /// Light: 4x4 samples a luxel (16x the work).
        #[arg(long)]
        extra4: bool,
        /// One bounce of indirect light: every lit face gives back its light times its colour
        /// (radiosity's first gather, as ericw-tools' -bounce; id e1m1 4 s, lq_e1m5 21 s on 2 cores).
        #[arg(long)]
        bounce: bool,
    },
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
    /// Print the statistics of a compiled level.
    Info {
        level: PathBuf,
        #[arg(long)]
        json: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    sightline::atomic::set_force(cli.force);
    cli::run("mapc", || match cli.command {
        Command::Build {
            input,
            output,
            map,
            all,
            json,
            import,
            vis,
            vis_budget,
            vis_clusters,
            threads,
            prt,
            allow_leak,
            nodes,
            light,
            extra,
            extra4,
            bounce,
        } => {
            let threads = threads.count("mapc");
            let vis_budget = sightline::vis::Budget::steps(vis_budget);
            let light = LightOptions {
                mode: light,
                extra: if extra4 {
                    4
                } else if extra {
                    2
                } else {
                    1
                },
                bounce,
            };
            let options = CompileOptions {
                nodes: nodes.options(),
                vis,
                vis_budget,
                allow_leak,
                threads,
                light,
                clusters: vis_clusters,
            };
            let import = import.options();
            if all {
                build_all(&input, output, json, prt, &import, &options)
            } else {
                let output = output.unwrap_or_else(|| default_output(&input, map.as_deref()));
                let (source, warnings) = source::load_map_with(&input, map.as_deref(), &import).map_err(map_hint)?;
                build_one(&input, &source, warnings, &output, json, prt, &options)
            }
        }
        Command::ExportWad { input, output, map, all, json, threads, keep_reject, nodes } => {
            // --all and no --map mean the same: every map.
            let map = if all { None } else { map };
            let reject = if keep_reject { Reject::Keep } else { Reject::FromPvs };
            export_wad(&input, &output, map.as_deref(), json, threads.count("mapc"), &nodes.options(), reject)
        }
        Command::Info { level, json } => info(&level, json),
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

fn build_one(
    input: &Path,
    source: &Source,
    warnings: Vec<sightline::diag::Warning>,
    output: &Path,
    json: bool,
    prt: bool,
    options: &CompileOptions,
) -> Result<()> {
    let progress = Progress::new(&format!("vis {}", options.vis.name()));
    let compiled = sightline::compile::compile_with(source, input, options, warnings, &progress);
    progress.finish();
    write_compiled(input, source.name(), compiled, output, json, prt)
}

/// Write a compiled level (or, for a leak, its pointfile) and report it.
fn write_compiled(
    input: &Path,
    name: &str,
    compiled: Result<(sightline::level::Level, CompileReport), sightline::compile::CompileError>,
    output: &Path,
    json: bool,
    prt: bool,
) -> Result<()> {
    let (level, report) = match compiled {
        Ok(r) => r,
        Err(sightline::compile::CompileError::Leak(leak)) => {
            // As Quake tools do: write the path from the entity to the void for the editor (and
            // `walk --pointfile`), and no level.
            let pts = output.with_extension("pts");
            sightline::atomic::write(&pts, leak.pointfile.as_bytes())?;
            bail!("{leak}; leak path written to {} (no level written)", pts.display());
        }
        Err(e) => return Err(e.into()),
    };
    if let Some(pointfile) = &report.leak_pointfile {
        let pts = output.with_extension("pts");
        sightline::atomic::write(&pts, pointfile.as_bytes())?;
        eprintln!("mapc: warning: the map leaks; leak path written to {}", pts.display());
    }
    sightline::level::io::save(&level, output)?;
    if prt {
        let path = output.with_extension("prt");
        sightline::atomic::write(&path, sightline::vis::portal_file(&level).as_bytes())?;
    }
    if json {
        let mut v = serde_json::to_value(&report)?;
        v["input"] = json!(input.display().to_string());
        v["map"] = json!(name);
        v["output"] = json!(output.display().to_string());
        v["warning_messages"] = json!(report.warning_list.iter().map(ToString::to_string).collect::<Vec<_>>());
        println!("{v}");
    } else {
        print_report(input, name, output, &report);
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
    let stages: Vec<String> = r.stages_ms.iter().map(|(k, v)| format!("{k} {v:.1}")).collect();
    println!("  time          {:.1} ms ({})", r.time_ms, stages.join(", "));
    if r.warnings > 0 {
        println!("  {} warning(s)", r.warnings);
    }
}

fn export_wad(
    input: &Path,
    output: &Path,
    map: Option<&str>,
    json: bool,
    threads: Option<usize>,
    options: &NodeOptions,
    reject: Reject,
) -> Result<()> {
    use rayon::prelude::*;
    use sightline::compile::export_wad::{export_map_with, write_pwad};
    let t0 = std::time::Instant::now();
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
    write_pwad(output, &lumps)?;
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

/// What a level's surfaces hold: textures found, and the material names its faces use that
/// have no picture (sky and no-texture names aside).
struct TextureStats {
    textures: usize,
    bytes: usize,
    sprites: usize,
    textured_faces: usize,
    missing: Vec<String>,
}

fn texture_stats(level: &sightline::level::Level) -> TextureStats {
    use sightline::level::surfaces::TexInfo;
    use sightline::level::MaterialFlags;
    let Some(s) = &level.surfaces else {
        return TextureStats { textures: 0, bytes: 0, sprites: 0, textured_faces: 0, missing: Vec::new() };
    };
    let mut missing = std::collections::BTreeSet::new();
    let mut textured = 0;
    for (f, ti) in level.faces.iter().zip(&s.texinfo) {
        let m = &level.materials[f.material as usize];
        if ti.texture != TexInfo::NONE {
            textured += 1;
        } else if !m.flags.has(MaterialFlags::SKY) && m.name != "-" && !m.name.is_empty() {
            missing.insert(m.name.clone());
        }
    }
    TextureStats {
        textures: s.textures.len(),
        bytes: s.textures.iter().map(|t| t.pixels.len()).sum::<usize>()
            + s.sprites.iter().map(|t| 2 * t.pixels.len()).sum::<usize>(),
        sprites: s.sprites.len(),
        textured_faces: textured,
        missing: missing.into_iter().collect(),
    }
}

fn info(path: &Path, json: bool) -> Result<()> {
    let t0 = std::time::Instant::now();
    let level = sightline::level::io::load(path)?;
    let load_ms = t0.elapsed().as_secs_f64() * 1e3;
    let b = &level.build;
    let (depth_max, depth_avg) = level.depth();
    let ps = level.player_start;
    let tex = texture_stats(&level);
    let v = json!({
        "level": path.display().to_string(),
        "name": level.name,
        "source": b.source,
        "family": format!("{:?}", level.family),
        "nodes": b.tree_nodes,
        "leaves": b.tree_leaves,
        "segs": b.segs,
        "splits": b.splits,
        "depth_max": b.depth_max,
        "depth_avg": b.depth_avg,
        "minisegs": b.minisegs,
        "level_nodes": level.nodes.len(),
        "level_leaves": level.leaves.len(),
        "level_depth_max": depth_max,
        "level_depth_avg": depth_avg,
        "open_leaves": level.open_leaves(),
        "faces": level.faces.len(),
        "portals": level.portals.len(),
        "vertices": level.vertices.len(),
        "materials": level.materials.len(),
        "things": level.things.len(),
        "textures": tex.textures,
        "texture_bytes": tex.bytes,
        "sprites": tex.sprites,
        "textured_faces": tex.textured_faces,
        "textures_missing": tex.missing,
        "lightmap_texels": level.lightmaps.as_ref().map_or(0, sightline::level::lightmap::Lightmaps::luxels),
        "lightmap_bytes": level.lightmaps.as_ref().map_or(0, |l| l.data.len()),
        "lightmap_rgb": level.lightmaps.as_ref().is_some_and(|l| l.faces.iter().any(|f| f.rgb)),
        "light_grid_corners": level.light_grid.as_ref().map_or(0, sightline::level::lightgrid::LightGrid::corners),
        "light_grid_bytes": level.light_grid.as_ref().map_or(0, sightline::level::lightgrid::LightGrid::bytes),
        "bounds": [[level.bounds.min.x, level.bounds.min.y, level.bounds.min.z], [level.bounds.max.x, level.bounds.max.y, level.bounds.max.z]],
        "player_start": [ps.eye.x, ps.eye.y, ps.eye.z, ps.yaw],
        // How long loading and validating the file took (a level does not record its build
        // time: its bytes would then differ from run to run). `time_ms` is the same figure under
        // its first name, kept for scripts.
        "load_ms": load_ms,
        "time_ms": load_ms,
    });
    if json {
        println!("{v}");
    } else {
        println!("{} ({})", path.display(), level.name);
        for (k, val) in v.as_object().into_iter().flatten() {
            if k != "level" && k != "name" && k != "time_ms" {
                println!("  {k:<16} {val}");
            }
        }
    }
    Ok(())
}
