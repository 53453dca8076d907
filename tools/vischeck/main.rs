//! vischeck: headless rendering and visibility checks. `vischeck render` draws one frame of a
//! level (or a map source, compiled in memory) with a chosen method and writes a PNG.

mod compare;

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{anyhow, Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use sightline::compile::CompileOptions;
use sightline::render::{
    Cull, DepthFormat, DepthRange, Framebuffer, PainterKey, PropShading, RenderOptions, Renderer, Scene,
};
use sightline::vis::VisMode;
use sightline_tools::cli::{self, ImportArgs, Size};
use sightline_tools::progress::Progress;

#[derive(Parser)]
#[command(name = "vischeck", version, about = "sightline headless renderer and visibility checks")]
struct Cli {
    #[command(subcommand)]
    command: Command,
    #[command(flatten)]
    force: cli::ForceArgs,
}

#[derive(Subcommand)]
enum Command {
    /// Render one frame to a PNG.
    Render {
        /// A compiled level (.lvl) or a map source (.ron, .map, or a WAD with --map).
        level: PathBuf,
        /// The map to use from a WAD (E1M1, MAP01, ...).
        #[arg(long)]
        map: Option<String>,
        #[command(flatten)]
        import: ImportArgs,
        /// X,Y,Z,YAW,PITCH in map units and degrees, or `start`.
        #[arg(long, default_value = "start", allow_hyphen_values = true)]
        camera: String,
        /// Horizontal field of view, degrees (1 to 179).
        #[arg(long, default_value = "90", value_parser = cli::parse_fov)]
        fov: f64,
        /// Frame size, WIDTHxHEIGHT.
        #[arg(long, default_value = "640x480", value_parser = cli::parse_size)]
        size: Size,
        #[command(flatten)]
        render: RenderArgs,
        /// Debug view of the frame.
        #[arg(long, value_enum, default_value_t = DebugView::None)]
        view: DebugView,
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
        /// The PVS to compute for a map source: fast or full (a .lvl keeps its own). The
        /// default is the engine's, full (the PVS a finished level ships with).
        #[arg(long, default_value = VisMode::default().name(), value_parser = cli::named(&[VisMode::Fast, VisMode::Full], VisMode::name))]
        vis: VisMode,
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

/// How a frame is drawn (`RenderOptions`).
#[derive(clap::Args)]
struct RenderArgs {
    #[command(flatten)]
    look: cli::LookArgs,
    /// The painter's sort key.
    #[arg(long, default_value = "far", value_parser = cli::named(&PainterKey::ALL, PainterKey::name))]
    painter_key: PainterKey,
    /// Culling stages: a comma list of frustum, backface, pvs, portals; or `all`, or `none`.
    #[arg(long, default_value = "all", value_parser = cli::parse_cull)]
    cull: Cull,
    /// The z-buffer's depth format (inv-w: 1/z as f32).
    #[arg(long, default_value = "inv-w", value_parser = cli::named(&DepthFormat::ALL, DepthFormat::name))]
    depth: DepthFormat,
    /// Near and far planes of the depth formats: `fit` (to the level and view) or NEAR,FAR.
    #[arg(long, default_value = "fit", value_parser = parse_depth_range)]
    depth_range: DepthRange,
    /// Near clip distance (map units).
    #[arg(long, default_value_t = 0.5, value_parser = parse_near)]
    near: f64,
    /// Draw the things (Doom things, Quake point entities) as boxes through the depth buffer.
    #[arg(long)]
    objects: bool,
    /// Props' LOD: the largest projected deviation allowed, pixels (0 = full detail; negative =
    /// no props).
    #[arg(long, default_value = "1", allow_hyphen_values = true, value_parser = cli::parse_lod_tau)]
    lod_tau: f32,
    /// Shade props by their LOD level instead of by light.
    #[arg(long)]
    lod_tint: bool,
    /// Sample lightmaps at every pixel instead of drawing lit surfaces (the surface cache, whose
    /// light is sampled at texel centres): slower, for comparing the two.
    #[arg(long)]
    light_per_pixel: bool,
    /// Leave monsters out (as Doom's `-nomonsters`), for comparisons with a real engine.
    #[arg(long)]
    no_monsters: bool,
}

impl RenderArgs {
    fn options(&self, view: DebugView) -> RenderOptions {
        self.look.apply(RenderOptions {
            cull: self.cull,
            painter_key: self.painter_key,
            depth: self.depth,
            depth_range: self.depth_range,
            near: self.near,
            objects: self.objects,
            lod_tau: self.lod_tau,
            lod_tint: self.lod_tint,
            surface_cache: !self.light_per_pixel,
            no_monsters: self.no_monsters,
            count_writes: view == DebugView::Overdraw,
            ..RenderOptions::default()
        })
    }
}

/// `vischeck render --view`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum DebugView {
    /// The frame as rendered.
    None,
    /// A heat map of writes per pixel.
    Overdraw,
    /// A colour per leaf.
    Cells,
}

#[derive(clap::Args)]
struct CompareArgs {
    /// A compiled level (.lvl) or a map source (.ron, .map, or a WAD with --map).
    level: PathBuf,
    #[arg(long)]
    map: Option<String>,
    #[command(flatten)]
    import: ImportArgs,
    /// N seeded random cameras in open space, or a camera path (.ron, see docs/visibility.md).
    #[arg(long, default_value = "16")]
    cameras: String,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Frame size, WIDTHxHEIGHT.
    #[arg(long, default_value = "640x400", value_parser = cli::parse_size)]
    size: Size,
    /// Timed renders per camera and configuration (the fastest is kept).
    #[arg(long, default_value_t = 3)]
    repeats: usize,
    /// Also compare props' LOD at these τ (pixels), e.g. 0,0.5,1,2,4,8: front-to-back with all
    /// culling, each against full detail (τ = 0).
    #[arg(long, value_delimiter = ',', value_parser = cli::parse_lod_tau)]
    lod_tau: Vec<f32>,
    /// Prop shadings to compare at full detail (pixel differences between each pair, key
    /// `prop_shading`), and to run the `--lod-tau` rows in: a comma list of flat, gouraud, phong.
    #[arg(long, value_delimiter = ',', default_value = "gouraud", value_parser = cli::named(&PropShading::ALL, PropShading::name))]
    prop_shading: Vec<PropShading>,
}

type Compared = (String, (usize, usize), Vec<compare::Row>, Vec<compare::ShadingDiff>);

fn run_compare(a: &CompareArgs) -> Result<Compared> {
    let (w, h) = (a.size.width, a.size.height);
    let (lvl, _) = cli::load_level(&a.level, a.map.as_deref(), &a.import.options(), &cli::viewing_compile())?;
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
            let text = sightline::input::read_text(&p, sightline::input::Kind::Script)
                .with_context(|| format!("reading camera path {}", p.display()))?;
            sightline::render::cameras::CameraPath::parse(&text).map_err(|e| anyhow!("{}:{e}", p.display()))?.cameras()
        }
    };
    let name = match &a.map {
        Some(m) => format!("{} {m}", a.level.display()),
        None => a.level.display().to_string(),
    };
    if lvl.portals.is_empty() {
        eprintln!("note: {name} has no portals: the rows with portals are not portal culled");
    }
    let scene = Scene::new(lvl);
    let progress = Progress::new("compare");
    let total = cams.len();
    if a.lod_tau.iter().any(|t| !(t.is_finite() && *t >= 0.0)) {
        return Err(anyhow!("--lod-tau values must be non-negative pixels"));
    }
    let mut shadings = a.prop_shading.clone();
    shadings.dedup();
    let (rows, shading) =
        compare::run(&scene, &cams, w, h, a.repeats, &a.lod_tau, &shadings, |done| progress.update(done, total));
    progress.finish();
    Ok((name, (w, h), rows, shading))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let policy = cli.force.policy();
    cli::run("vischeck", || match cli.command {
        Command::Compare { args, json, csv } => {
            let (name, (w, h), rows, shading) = run_compare(&args)?;
            if let Some(p) = &csv {
                sightline::atomic::write(p, compare::csv(&rows).as_bytes(), policy)?;
            }
            if json {
                println!(
                    "{}",
                    serde_json::json!({ "level": name, "size": [w, h], "cameras": rows[0].frames, "reference": "raycast", "configurations": rows, "prop_shading": shading })
                );
            } else {
                println!("{name}: {} cameras at {w}x{h}, errors against raycast", rows[0].frames);
                print!("{}", compare::table(&rows));
                for d in &shading {
                    println!(
                        "props {} vs {} at full detail: colour differs on {:.3} % of the pixels (worst frame {:.3} %), at all on {:.3} % (worst {:.3} %)",
                        d.a,
                        d.b,
                        d.colour * 100.0,
                        d.colour_max * 100.0,
                        d.exact * 100.0,
                        d.exact_max * 100.0
                    );
                }
            }
            Ok(())
        }
        Command::Chart { args, output } => {
            let (name, (w, h), rows, _) = run_compare(&args)?;
            let short = args.level.file_name().map_or_else(|| name.clone(), |f| f.to_string_lossy().into_owned());
            let short = match &args.map {
                Some(m) => format!("{short} {m}"),
                None => short,
            };
            let title = format!("{short}: speed vs accuracy ({} cameras, {w}x{h})", rows[0].frames);
            compare::speed_accuracy_chart(&title, &rows).save(&output, 1000, 640, policy)?;
            println!("wrote {}", output.display());
            Ok(())
        }
        Command::Render { level, map, import, camera, fov, size, render, view, output, json } => {
            let (w, h) = (size.width, size.height);
            sightline::atomic::check_destination(&output)?;
            let (lvl, _) = cli::load_level(&level, map.as_deref(), &import.options(), &cli::viewing_compile())?;
            let cam = cli::parse_camera(&camera, &lvl, fov)?;
            let scene = Scene::new(lvl);
            let mut fb = Framebuffer::new(w, h);
            let stats = Renderer::new().render(&scene, &cam, &render.options(view), &mut fb);
            match view {
                DebugView::Overdraw => sightline::render::debug::overdraw_heat(&mut fb),
                DebugView::Cells => sightline::render::debug::cell_view(&scene, &mut fb),
                DebugView::None => {}
            }
            fb.save_png(&output, policy).with_context(|| format!("writing {}", output.display()))?;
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
            let options = CompileOptions { vis, ..CompileOptions::default() };
            let (lvl, _) = cli::load_level(&level, map.as_deref(), &Default::default(), &options)?;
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
            if check.leaves_entered == 0 {
                return Err(anyhow!(
                    "{}: the check tested nothing: {} rays entered no leaf (no ray could be cast through the level's open leaves)",
                    level.display(),
                    check.rays
                ));
            }
            Ok(())
        }
    })
}

/// `--depth-range`: `fit`, or `NEAR,FAR` with 0 < near < far.
fn parse_depth_range(s: &str) -> Result<DepthRange, String> {
    if s == "fit" {
        return Ok(DepthRange::Fitted);
    }
    let (n, f) = s.split_once(',').ok_or_else(|| format!("{s:?}: `fit` or NEAR,FAR"))?;
    let near: f64 = n.trim().parse().map_err(|_| format!("bad near in {s:?}"))?;
    let far: f64 = f.trim().parse().map_err(|_| format!("bad far in {s:?}"))?;
    if !(near > 0.0 && far > near && far.is_finite()) {
        return Err(format!("{s:?}: need 0 < near < far"));
    }
    Ok(DepthRange::Given { near, far })
}

/// `--near`: a positive finite distance.
fn parse_near(s: &str) -> Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|_| format!("{s:?} is not a number"))?;
    if !(v.is_finite() && v > 0.0) {
        return Err(format!("{s} must be a positive distance"));
    }
    Ok(v)
}
