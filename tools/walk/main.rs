//! walk: the walkthrough window. With no argument it opens the embedded default map.
//! Controls: mouse look, WASD move, Space/C up and down, Shift run, 1–3 method, F12 screenshot,
//! Esc quits.

#[path = "../common.rs"]
mod common;

mod app;

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{anyhow, bail, Result};
use clap::Parser;
use sightline::compile::CompileOptions;
use sightline::level::Level;
use sightline::render::{Camera, Framebuffer, Method, RenderOptions, Renderer, Scene};

/// The map `walk` opens when given none (built into the binary).
const DEFAULT_MAP: &str = include_str!("../../maps/courtyard.ron");
const DEFAULT_MAP_NAME: &str = "maps/courtyard.ron (embedded)";

#[derive(Parser)]
#[command(name = "walk", version, about = "sightline walkthrough window")]
struct Cli {
    /// A compiled level (.lvl) or a map source; default: the embedded courtyard map.
    input: Option<PathBuf>,
    /// The map to use from a WAD (E1M1, MAP01, ...).
    #[arg(long)]
    map: Option<String>,
    /// Run this many frames, then exit (with --screenshot, save the last one).
    #[arg(long)]
    frames: Option<u64>,
    /// Where --frames saves the last frame (PNG).
    #[arg(long)]
    screenshot: Option<PathBuf>,
    /// zbuffer | front-to-back | raycast
    #[arg(long, default_value = "front-to-back")]
    method: String,
    /// Initial window size.
    #[arg(long, default_value = "960x600")]
    size: String,
    /// Horizontal field of view, degrees.
    #[arg(long, default_value_t = 90.0)]
    fov: f64,
    /// Frame rate cap (frames per second); 0 = the display's refresh rate, or 120 if unknown.
    #[arg(long, default_value_t = 0.0)]
    fps_cap: f64,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    common::run("walk", || {
        let method = Method::parse(&cli.method).ok_or_else(|| {
            anyhow!("unknown method {:?} (choose from: {})", cli.method, Method::ALL.map(|m| m.name()).join(", "))
        })?;
        let size = common::parse_size(&cli.size)?;
        let (level, name) = load(&cli)?;
        let camera =
            Camera { position: level.player_start.eye, yaw: level.player_start.yaw, pitch: 0.0, hfov: cli.fov };
        let scene = Scene::new(level);
        let options = RenderOptions { method, ..RenderOptions::default() };

        if std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none() {
            no_display_fallback(&scene, &camera, &name);
            bail!("no display: neither DISPLAY nor WAYLAND_DISPLAY is set, so no window can open (try `xvfb-run cargo run --release` for a virtual one)");
        }
        app::run(app::Config {
            scene,
            camera,
            options,
            title: format!("sightline walk — {name}"),
            size,
            frames: cli.frames,
            screenshot: cli.screenshot.clone(),
            fps_cap: cli.fps_cap,
        })
    })
}

fn load(cli: &Cli) -> Result<(Level, String)> {
    let options = CompileOptions::default();
    match &cli.input {
        Some(path) => {
            let (level, _) = common::load_level(path, cli.map.as_deref(), &options)?;
            let name = match &cli.map {
                Some(m) => format!("{} {m}", path.display()),
                None => path.display().to_string(),
            };
            Ok((level, name))
        }
        None => {
            let path = std::path::Path::new(DEFAULT_MAP_NAME);
            let (source, warnings) = sightline::source::load_ron(DEFAULT_MAP, path)?;
            let (level, _) = sightline::compile::compile(&source, path, &options, warnings)?;
            Ok((level, DEFAULT_MAP_NAME.to_string()))
        }
    }
}

/// Without a display, show the start view in the terminal (24-bit colour half blocks) so the
/// user sees the map and knows the engine works.
fn no_display_fallback(scene: &Scene, camera: &Camera, name: &str) {
    if !std::io::stderr().is_terminal() {
        return;
    }
    let (w, h) = (80, 44);
    let mut fb = Framebuffer::new(w, h);
    let stats = Renderer::new().render(scene, camera, &RenderOptions::default(), &mut fb);
    let mut out = String::new();
    for y in (0..h).step_by(2) {
        for x in 0..w {
            let [r0, g0, b0] = sightline::render::shade::unpack(fb.color[y * w + x]);
            let [r1, g1, b1] = sightline::render::shade::unpack(fb.color[(y + 1) * w + x]);
            out.push_str(&format!("\x1b[38;2;{r0};{g0};{b0}m\x1b[48;2;{r1};{g1};{b1}m\u{2580}"));
        }
        out.push_str("\x1b[0m\n");
    }
    eprint!("{out}");
    eprintln!(
        "walk: headless view of {name} from the player start ({} faces, {:.2} ms); `vischeck render` writes full-size PNGs",
        stats.faces_drawn, stats.time_ms
    );
}
