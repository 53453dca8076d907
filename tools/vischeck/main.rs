//! vischeck: headless rendering and visibility checks. `vischeck render` draws one frame of a
//! level (or a map source, compiled in memory) with a chosen method and writes a PNG.

#[path = "../common.rs"]
mod common;
mod compare;

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{anyhow, Context, Result};
use clap::{Parser, Subcommand};
use sightline::compile::CompileOptions;
use sightline::render::{
    Cull, DepthFormat, DepthRange, Framebuffer, Method, PainterKey, RenderOptions, Renderer, Scene,
};

#[derive(Parser)]
#[command(name = "vischeck", version, about = "sightline headless renderer and visibility checks")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render one frame to a PNG.
    Render {
        /// A compiled level (.lvl) or a map source (.ron, or a WAD with --map).
        level: PathBuf,
        /// The map to use from a WAD (E1M1, MAP01, ...).
        #[arg(long)]
        map: Option<String>,
        /// X,Y,Z,YAW,PITCH in map units and degrees, or `start`.
        #[arg(long, default_value = "start", allow_hyphen_values = true)]
        camera: String,
        /// Horizontal field of view, degrees.
        #[arg(long, default_value_t = 90.0)]
        fov: f64,
        #[arg(long, default_value = "640x480")]
        size: String,
        /// zbuffer | front-to-back | raycast | painter | bsp-painter
        #[arg(long, default_value = "front-to-back")]
        method: String,
        /// The painter's sort key: far | centroid | near.
        #[arg(long, default_value = "far")]
        painter_key: String,
        /// Culling stages: comma list of frustum,backface,pvs, or `all`, or `none`.
        #[arg(long, default_value = "all")]
        cull: String,
        /// The z-buffer's depth format: inv-w (1/z f32, default) | f32 | d24 | d16 | rev-f32.
        #[arg(long, default_value = "inv-w")]
        depth: String,
        /// Near and far planes of the depth formats: `fit` (to the level and view) or NEAR,FAR.
        #[arg(long, default_value = "fit")]
        depth_range: String,
        /// Near clip distance (map units).
        #[arg(long, default_value_t = 0.5)]
        near: f64,
        /// Draw the things (Doom things, Quake point entities) as boxes through the depth buffer.
        #[arg(long)]
        objects: bool,
        /// Props' LOD: the largest projected deviation allowed, pixels (0 = full detail; -1 = no
        /// props).
        #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
        lod_tau: f32,
        /// Shade props by their LOD level instead of by light.
        #[arg(long)]
        lod_tint: bool,
        /// Debug view: none | overdraw (heat map of writes per pixel) | cells (a colour per leaf).
        #[arg(long, default_value = "none")]
        view: String,
        #[arg(short, long)]
        output: PathBuf,
        /// Print the frame statistics as one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Render every camera with every method and culling configuration, compare each image
    /// with `raycast`, and report per configuration: median and p95 frame time, pixel error
    /// rate, overdraw, faces drawn.
    Compare {
        #[command(flatten)]
        args: CompareArgs,
        /// Print the results as one JSON object.
        #[arg(long)]
        json: bool,
        /// Also write the results as CSV.
        #[arg(long)]
        csv: Option<PathBuf>,
    },
    /// The speed-vs-accuracy chart of `compare` (SVG or PNG by the extension).
    Chart {
        #[command(flatten)]
        args: CompareArgs,
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Hold a level's PVS to ground truth: seeded random rays (every leaf a ray enters must be
    /// in the PVS of the ray's origin) and the tightness at sampled cameras (faces a sphere of
    /// rays sees, over faces the PVS admits). Map sources are compiled with `--vis`.
    Pvs {
        level: PathBuf,
        #[arg(long)]
        map: Option<String>,
        /// The PVS to compute for a map source: fast or full (a .lvl keeps its own).
        #[arg(long, default_value = "full")]
        vis: String,
        #[arg(long, default_value_t = 10_000)]
        rays: usize,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Cameras for the tightness measure (0: skip it).
        #[arg(long, default_value_t = 32)]
        cameras: usize,
        #[arg(long)]
        json: bool,
    },
}

#[derive(clap::Args)]
struct CompareArgs {
    /// A compiled level (.lvl) or a map source (.ron, .map, or a WAD with --map).
    level: PathBuf,
    #[arg(long)]
    map: Option<String>,
    /// N seeded random cameras in open space, or a camera path (.ron, see docs/visibility.md).
    #[arg(long, default_value = "16")]
    cameras: String,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[arg(long, default_value = "640x400")]
    size: String,
    /// Timed renders per camera and configuration (the fastest is kept).
    #[arg(long, default_value_t = 3)]
    repeats: usize,
    /// Also compare props' LOD at these τ (pixels), e.g. 0,0.5,1,2,4,8: front-to-back with all
    /// culling, each against full detail (τ = 0).
    #[arg(long, value_delimiter = ',')]
    lod_tau: Vec<f32>,
}

fn run_compare(a: &CompareArgs) -> Result<(String, (usize, usize), Vec<compare::Row>)> {
    let (w, h) = common::parse_size(&a.size)?;
    let (lvl, _) = common::load_level(&a.level, a.map.as_deref(), &CompileOptions::default())?;
    let cams = match a.cameras.parse::<usize>() {
        Ok(n) => {
            let c = sightline::render::cameras::random_cameras(&lvl, n, a.seed);
            if c.len() < n {
                return Err(anyhow!("{}: could place only {} of {n} cameras", a.level.display(), c.len()));
            }
            c
        }
        Err(_) => {
            let p = PathBuf::from(&a.cameras);
            let text = std::fs::read_to_string(&p).with_context(|| format!("reading camera path {}", p.display()))?;
            sightline::render::cameras::CameraPath::parse(&text).map_err(|e| anyhow!("{}:{e}", p.display()))?.cameras()
        }
    };
    let name = match &a.map {
        Some(m) => format!("{} {m}", a.level.display()),
        None => a.level.display().to_string(),
    };
    let scene = Scene::new(lvl);
    let progress = common::Progress::new("compare");
    let total = cams.len();
    if a.lod_tau.iter().any(|t| !(t.is_finite() && *t >= 0.0)) {
        return Err(anyhow!("--lod-tau values must be non-negative pixels"));
    }
    let rows = compare::run(&scene, &cams, w, h, a.repeats, &a.lod_tau, |done| progress.update(done, total));
    progress.finish();
    Ok((name, (w, h), rows))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    common::run("vischeck", || match cli.command {
        Command::Compare { args, json, csv } => {
            let (name, (w, h), rows) = run_compare(&args)?;
            if let Some(p) = &csv {
                sightline::level::io::write_atomic(p, compare::csv(&rows).as_bytes())?;
            }
            if json {
                println!(
                    "{}",
                    serde_json::json!({ "level": name, "size": [w, h], "cameras": rows[0].frames, "reference": "raycast", "configurations": rows })
                );
            } else {
                println!("{name}: {} cameras at {w}x{h}, errors against raycast", rows[0].frames);
                print!("{}", compare::table(&rows));
            }
            Ok(())
        }
        Command::Chart { args, output } => {
            let (name, (w, h), rows) = run_compare(&args)?;
            let short = args.level.file_name().map_or_else(|| name.clone(), |f| f.to_string_lossy().into_owned());
            let short = match &args.map {
                Some(m) => format!("{short} {m}"),
                None => short,
            };
            let title = format!("{short}: speed vs accuracy ({} cameras, {w}x{h})", rows[0].frames);
            compare::speed_accuracy_chart(&title, &rows).save(&output, 1000, 640)?;
            println!("wrote {}", output.display());
            Ok(())
        }
        Command::Render {
            level,
            map,
            camera,
            fov,
            size,
            method,
            painter_key,
            cull,
            depth,
            depth_range,
            near,
            objects,
            lod_tau,
            lod_tint,
            view,
            output,
            json,
        } => {
            let depth = DepthFormat::parse(&depth).ok_or_else(|| {
                anyhow!(
                    "unknown depth format {depth:?} (choose from: {})",
                    DepthFormat::ALL.map(|d| d.name()).join(", ")
                )
            })?;
            let depth_range = parse_depth_range(&depth_range)?;
            if !(near.is_finite() && near > 0.0) {
                return Err(anyhow!("--near {near} must be a positive distance"));
            }
            let method = Method::parse(&method).ok_or_else(|| {
                anyhow!("unknown method {method:?} (choose from: {})", Method::ALL.map(|m| m.name()).join(", "))
            })?;
            let painter_key = PainterKey::parse(&painter_key)
                .ok_or_else(|| anyhow!("unknown painter key {painter_key:?} (far, centroid, near)"))?;
            let cull = parse_cull(&cull)?;
            let (w, h) = common::parse_size(&size)?;
            let (lvl, _) = common::load_level(&level, map.as_deref(), &CompileOptions::default())?;
            let cam = common::parse_camera(&camera, &lvl, fov)?;
            let scene = Scene::new(lvl);
            let mut fb = Framebuffer::new(w, h);
            if !["none", "overdraw", "cells"].contains(&view.as_str()) {
                return Err(anyhow!("unknown view {view:?} (none, overdraw, cells)"));
            }
            let options = RenderOptions {
                method,
                cull,
                painter_key,
                depth,
                depth_range,
                near,
                objects,
                lod_tau,
                lod_tint,
                count_writes: view == "overdraw",
                ..RenderOptions::default()
            };
            let stats = Renderer::new().render(&scene, &cam, &options, &mut fb);
            match view.as_str() {
                "overdraw" => sightline::render::debug::overdraw_heat(&mut fb),
                "cells" => sightline::render::debug::cell_view(&scene, &mut fb),
                _ => {}
            }
            fb.save_png(&output).with_context(|| format!("writing {}", output.display()))?;
            if json {
                println!("{}", serde_json::to_string(&stats)?);
            } else {
                println!(
                    "{}: {} {}x{} in {:.2} ms: {} faces drawn, {} pixels written, {} nodes visited",
                    output.display(),
                    stats.method,
                    w,
                    h,
                    stats.time_ms,
                    stats.faces_drawn,
                    stats.pixels_written,
                    stats.nodes_visited
                );
            }
            Ok(())
        }
        Command::Pvs { level, map, vis, rays, seed, cameras, json } => {
            let mode = sightline::vis::VisMode::parse(&vis).ok_or_else(|| anyhow!("--vis {vis:?}: fast or full"))?;
            let options = CompileOptions { vis: mode, ..CompileOptions::default() };
            let (lvl, _) = common::load_level(&level, map.as_deref(), &options)?;
            let Some(pvs) = &lvl.pvs else {
                return Err(anyhow!("{}: the level has no PVS (compiled with --vis none)", level.display()));
            };
            let mode = pvs.mode.name();
            let check = sightline::vis::check::check_rays(&lvl, rays, seed);
            let tight = (cameras > 0).then(|| sightline::vis::check::tightness(&lvl, cameras, seed, 256, 128));
            if json {
                println!(
                    "{}",
                    serde_json::json!({ "level": level.display().to_string(), "mode": mode, "clusters": lvl.cluster_count(), "rays": check, "tightness": tight })
                );
            } else {
                println!(
                    "{} ({mode} PVS, {} clusters): {} rays entered {} leaves, {} misses",
                    level.display(),
                    lvl.cluster_count(),
                    check.rays,
                    check.leaves_entered,
                    check.misses
                );
                for m in &check.examples {
                    println!(
                        "  miss: from {:?} dir {:?}: cluster {} -> leaf {} (cluster {})",
                        m.origin, m.dir, m.from, m.leaf, m.to
                    );
                }
                if let Some(t) = tight {
                    println!(
                        "  tightness: {:.3} ({:.0} faces seen of {:.0} admitted, {} cameras x {} rays)",
                        t.ratio, t.mean_faces_seen, t.mean_faces_admitted, t.cameras, t.rays_per_camera
                    );
                }
            }
            if check.misses > 0 {
                return Err(anyhow!("the PVS is not conservative: {} misses", check.misses));
            }
            Ok(())
        }
    })
}

fn parse_depth_range(s: &str) -> Result<DepthRange> {
    if s == "fit" {
        return Ok(DepthRange::Fitted);
    }
    let (n, f) = s.split_once(',').ok_or_else(|| anyhow!("--depth-range {s:?}: `fit` or NEAR,FAR"))?;
    let near: f64 = n.trim().parse().with_context(|| format!("bad near in {s:?}"))?;
    let far: f64 = f.trim().parse().with_context(|| format!("bad far in {s:?}"))?;
    if !(near > 0.0 && far > near && far.is_finite()) {
        return Err(anyhow!("--depth-range {s:?}: need 0 < near < far"));
    }
    Ok(DepthRange::Given { near, far })
}

fn parse_cull(s: &str) -> Result<Cull> {
    Cull::parse(s).map_err(|e| anyhow!(e))
}
