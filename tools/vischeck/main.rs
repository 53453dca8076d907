//! vischeck: headless rendering and visibility checks. `vischeck render` draws one frame of a
//! level (or a map source, compiled in memory) with a chosen method and writes a PNG.

#[path = "../common.rs"]
mod common;

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{anyhow, Context, Result};
use clap::{Parser, Subcommand};
use sightline::compile::CompileOptions;
use sightline::render::{Cull, Framebuffer, Method, RenderOptions, Renderer, Scene};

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
        /// zbuffer | front-to-back | raycast
        #[arg(long, default_value = "front-to-back")]
        method: String,
        /// Culling stages: comma list of frustum,backface, or `none`.
        #[arg(long, default_value = "frustum,backface")]
        cull: String,
        #[arg(short, long)]
        output: PathBuf,
        /// Print the frame statistics as one JSON object.
        #[arg(long)]
        json: bool,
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

fn main() -> ExitCode {
    let cli = Cli::parse();
    common::run("vischeck", || match cli.command {
        Command::Render { level, map, camera, fov, size, method, cull, output, json } => {
            let method = Method::parse(&method).ok_or_else(|| {
                anyhow!("unknown method {method:?} (choose from: {})", Method::ALL.map(|m| m.name()).join(", "))
            })?;
            let cull = parse_cull(&cull)?;
            let (w, h) = common::parse_size(&size)?;
            let (lvl, _) = common::load_level(&level, map.as_deref(), &CompileOptions::default())?;
            let cam = common::parse_camera(&camera, &lvl, fov)?;
            let scene = Scene::new(lvl);
            let mut fb = Framebuffer::new(w, h);
            let options = RenderOptions { method, cull, ..RenderOptions::default() };
            let stats = Renderer::new().render(&scene, &cam, &options, &mut fb);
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
                println!("{}", serde_json::json!({ "level": level.display().to_string(), "mode": mode, "clusters": lvl.cluster_count(), "rays": check, "tightness": tight }));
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
                    println!("  miss: from {:?} dir {:?}: cluster {} -> leaf {} (cluster {})", m.origin, m.dir, m.from, m.leaf, m.to);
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

fn parse_cull(s: &str) -> Result<Cull> {
    let mut c = Cull { frustum: false, backface: false };
    if s == "none" {
        return Ok(c);
    }
    for part in s.split(',') {
        match part.trim() {
            "frustum" => c.frustum = true,
            "backface" => c.backface = true,
            "" => {}
            other => return Err(anyhow!("unknown culling stage {other:?} (frustum, backface, or none)")),
        }
    }
    Ok(c)
}
