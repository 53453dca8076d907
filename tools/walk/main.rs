//! walk: the walkthrough. With no argument it opens the embedded default map. Collision is on;
//! F1 lists the controls (also in the README). `--script` replays timed inputs; `--headless`
//! runs without a window and prints a JSON summary.

mod app;
mod game;
mod script;

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{anyhow, bail, Context, Result};
use clap::Parser;
use sightline::compile::CompileOptions;
use sightline::level::Level;
use sightline::render::{Camera, Framebuffer, RenderOptions, Renderer, Scene};
use sightline_tools::cli::{self, ImportArgs, Size};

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
    /// Run this many frames (headless: ticks), then exit (with --screenshot, save the last one).
    #[arg(long)]
    frames: Option<u64>,
    /// Where to save the last frame (PNG).
    #[arg(long)]
    screenshot: Option<PathBuf>,
    /// Replay timed inputs from a RON file (docs/walk-script.md); prints a JSON summary at the end.
    #[arg(long)]
    script: Option<PathBuf>,
    /// No window: simulate and render offscreen, then print one JSON line.
    #[arg(long)]
    headless: bool,
    /// Window (or headless frame) size, WIDTHxHEIGHT.
    #[arg(long, default_value = "960x600", value_parser = cli::parse_size)]
    size: Size,
    /// Horizontal field of view, degrees (1 to 179).
    #[arg(long, default_value = "90", value_parser = cli::parse_fov)]
    fov: f64,
    /// Gamma correction level, 0 (none) to 4 (brightest), as Doom's F11 (which cycles it here too).
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u8).range(0..=4))]
    gamma: u8,
    #[command(flatten)]
    look: cli::LookArgs,
    /// Frame rate cap (frames per second); 0 = the display's refresh rate, or 120 if unknown.
    #[arg(long, default_value_t = 0.0)]
    fps_cap: f64,
    /// Simulation ticks per second (a script's own tick_rate wins).
    #[arg(long, default_value_t = 120.0)]
    tick_rate: f64,
    /// Start with noclip (fly through walls).
    #[arg(long)]
    noclip: bool,
    #[command(flatten)]
    import: ImportArgs,
    /// A leak's pointfile to draw (F7). Default: INPUT.pts when it exists, or the leak found
    /// when compiling a leaking map in memory.
    #[arg(long)]
    pointfile: Option<PathBuf>,
    #[command(flatten)]
    force: cli::ForceArgs,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    cli::run("walk", || {
        if !(cli.fps_cap.is_finite() && (0.0..=10_000.0).contains(&cli.fps_cap)) {
            bail!("--fps-cap {} must be between 0 (the display's rate) and 10000", cli.fps_cap);
        }
        let size = (cli.size.width, cli.size.height);
        if !(cli.tick_rate.is_finite() && (10.0..=1000.0).contains(&cli.tick_rate)) {
            bail!("--tick-rate {} must be between 10 and 1000", cli.tick_rate);
        }
        if let Some(shot) = &cli.screenshot {
            sightline::atomic::check_destination(shot)?;
        }
        let script = cli.script.as_deref().map(script::WalkScript::load).transpose()?;
        let (level, name, leak) = load(&cli)?;
        // Things are drawn as sprites where the level has them, else as boxes (O toggles boxes).
        let sprites = level.surfaces.as_ref().is_some_and(|s| !s.sprites.is_empty());
        let options = cli.look.apply(RenderOptions { objects: !sprites, ..RenderOptions::default() });
        // A level with nothing to collide with (neither brushes nor a BSP's clip hulls) would
        // drop the player through the floor: fly instead, and say why.
        let no_collision = !sightline::collide::LevelTracer::has_collision(&level) && !level.faces.is_empty();
        if no_collision && !cli.noclip {
            eprintln!("walk: {name} has no collision brushes or clip hulls: noclip is on");
        }
        let scene = Scene::new(level);
        let tick_rate = script.as_ref().map_or(cli.tick_rate, |s| s.tick_rate);
        let mut game = game::Game::new(scene, options, cli.fov, tick_rate, cli.noclip || no_collision);
        game.gamma = cli.gamma;
        game.pointfile = pointfile(&cli, leak)?;
        game.show_pointfile = game.pointfile.is_some();

        if cli.headless {
            return headless(game, script, &cli, size);
        }
        if std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none() {
            no_display_fallback(&game.scene, &game.camera(1.0), &name);
            bail!(
                "no display: neither DISPLAY nor WAYLAND_DISPLAY is set, so no window can open (try `{}` for a virtual one, or --headless)",
                virtual_display_hint()
            );
        }
        app::run(app::Config {
            game,
            script,
            title: format!("sightline walk — {name}"),
            size,
            frames: cli.frames,
            screenshot: cli.screenshot.clone(),
            fps_cap: cli.fps_cap,
            policy: cli.force.policy(),
        })
    })
}

/// The command that runs this one under a virtual display: `xvfb-run` and the same arguments
/// (`cargo run --release` when run through cargo with none, as the README says).
fn virtual_display_hint() -> String {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.is_empty() && std::env::var_os("CARGO").is_some() {
        return "xvfb-run cargo run --release".to_string();
    }
    let exe = std::env::args().next().unwrap_or_else(|| "walk".to_string());
    let quote = |a: &str| {
        if !a.is_empty() && a.chars().all(|c| c.is_ascii_alphanumeric() || "-_./,:=+@%".contains(c)) {
            a.to_string()
        } else {
            format!("'{}'", a.replace('\'', "'\\''"))
        }
    };
    std::iter::once(exe).chain(args).map(|a| quote(&a)).fold("xvfb-run".to_string(), |s, a| s + " " + &a)
}

/// The level, its display name, and the pointfile of a leak the in-memory compile went past.
fn load(cli: &Cli) -> Result<(Level, String, Option<String>)> {
    // A leaking map is still shown, with its leak path drawn, as in Quake's engines.
    let options = CompileOptions { allow_leak: true, ..cli::viewing_compile() };
    match &cli.input {
        Some(path) => {
            let (level, report) = cli::load_level(path, cli.map.as_deref(), &cli.import.options(), &options)?;
            let name = match &cli.map {
                Some(m) => format!("{} {m}", path.display()),
                None => path.display().to_string(),
            };
            Ok((level, name, report.and_then(|r| r.leak_pointfile)))
        }
        None => {
            let path = std::path::Path::new(DEFAULT_MAP_NAME);
            let (source, warnings) = sightline::source::parse_ron(DEFAULT_MAP, path)?;
            let (level, _) = sightline::compile::compile(&source, path, &options, warnings)?;
            Ok((level, DEFAULT_MAP_NAME.to_string(), None))
        }
    }
}

/// `--pointfile`, else INPUT.pts next to the input, else the in-memory compile's leak.
fn pointfile(cli: &Cli, leak: Option<String>) -> Result<Option<Vec<sightline::glam::DVec3>>> {
    let path = cli.pointfile.clone().or_else(|| {
        let p = cli.input.as_ref()?.with_extension("pts");
        (cli.map.is_none() && p.is_file()).then_some(p)
    });
    let (text, from) = match (path, leak) {
        (Some(p), _) => {
            let text = sightline::input::read_text(&p, sightline::input::Kind::Script)
                .with_context(|| format!("reading {}", p.display()))?;
            (text, p.display().to_string())
        }
        (None, Some(text)) => (text, "the compile".to_string()),
        (None, None) => return Ok(None),
    };
    let points = sightline::compile::outside::parse_pointfile(&text).map_err(|e| anyhow!("{from}: {e}"))?;
    eprintln!("walk: leak path from {from} ({} points; F7 toggles it)", points.len());
    Ok(Some(points))
}

/// Simulate without a window: each tick is simulated and rendered offscreen; the summary goes to stdout.
fn headless(mut game: game::Game, script: Option<script::WalkScript>, cli: &Cli, size: (usize, usize)) -> Result<()> {
    let ticks = match (&script, cli.frames) {
        (Some(s), _) => s.ticks(),
        (None, Some(n)) => n,
        (None, None) => bail!("--headless needs --script FILE or --frames N"),
    };
    let mut player = script.map(script::Player::new);
    let mut fb = Framebuffer::new(size.0, size.1);
    let mut frames = 0u64;
    for _ in 0..ticks {
        if let Some(p) = &mut player {
            p.apply(&mut game);
        }
        game.tick();
        game.frame_done(std::time::Instant::now());
        game.render(&mut fb, 1.0);
        frames += 1;
    }
    if let Some(path) = &cli.screenshot {
        fb.save_png(path, cli.force.policy()).with_context(|| format!("saving {}", path.display()))?;
    }
    println!("{}", game.summary(frames));
    Ok(())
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
