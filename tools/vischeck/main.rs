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
