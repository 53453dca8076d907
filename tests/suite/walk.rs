//! `walk` as a person uses it, under a virtual X display: it starts, shows the map, and the
//! camera moves when `w` is held (driven with xdotool, screenshots taken with ImageMagick).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use super::helpers::{bin, require_program, root, scratch};

/// A private Xvfb server, killed on drop.
pub struct Display {
    server: Child,
    pub name: String,
}

impl Display {
    pub fn start() -> Display {
        Self::start_sized("1024x768x24")
    }

    /// A display whose root window is `screen` (`WxHxDEPTH`).
    pub fn start_sized(screen: &str) -> Display {
        use std::sync::atomic::{AtomicU32, Ordering};
        // Tests run in parallel threads: hand out display numbers from one counter so two tests
        // never race for the same free number.
        static NEXT: AtomicU32 = AtomicU32::new(90);
        let xvfb = require_program("Xvfb", "xvfb");
        for _ in 0..50 {
            let n = NEXT.fetch_add(1, Ordering::SeqCst);
            let lock = format!("/tmp/.X{n}-lock");
            if let Ok(text) = std::fs::read_to_string(&lock) {
                // A lock left by a server that is gone (killed before it could clean up) is
                // stale: take the number back rather than run out of numbers.
                let alive = text.trim().parse::<u32>().is_ok_and(|pid| Path::new(&format!("/proc/{pid}")).exists());
                if alive {
                    continue;
                }
                let _ = std::fs::remove_file(&lock);
                let _ = std::fs::remove_file(format!("/tmp/.X11-unix/X{n}"));
            }
            let name = format!(":{n}");
            let Ok(mut server) = Command::new(&xvfb)
                .args([&name, "-screen", "0", screen, "-nolisten", "tcp"])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
            else {
                continue;
            };
            let t0 = Instant::now();
            while t0.elapsed() < Duration::from_secs(10) {
                if Path::new(&format!("/tmp/.X11-unix/X{n}")).exists() {
                    // Ours only if our server is still running once the socket is there.
                    std::thread::sleep(Duration::from_millis(100));
                    if server.try_wait().ok().flatten().is_none() {
                        return Display { server, name };
                    }
                    break;
                }
                if server.try_wait().ok().flatten().is_some() {
                    break;
                }
                std::thread::sleep(Duration::from_millis(50));
            }
            let _ = server.kill();
        }
        panic!("could not start Xvfb on a free display");
    }
}

impl Drop for Display {
    fn drop(&mut self) {
        // SIGTERM first, so the server removes its lock and socket; SIGKILL if it lingers.
        // SAFETY: kill(2) on the pid of a child we spawned and have not yet reaped.
        #[allow(unsafe_code)]
        unsafe {
            libc::kill(self.server.id() as libc::pid_t, libc::SIGTERM);
        }
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(2) {
            if self.server.try_wait().ok().flatten().is_some() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.server.kill();
        let _ = self.server.wait();
    }
}

/// Number of distinct colours in a PNG (a blank or failed frame has one or two).
fn distinct_colours(path: &Path) -> usize {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgb8();
    let mut set: Vec<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    set.sort_unstable();
    set.dedup();
    set.len()
}

#[test]
fn walk_renders_frames_and_saves_a_screenshot() {
    let display = Display::start();
    let dir = scratch("walk-frames");
    let shot = dir.join("shot.png");
    let out = Command::new(bin("walk"))
        .args(["--frames", "60", "--screenshot", shot.to_str().unwrap()])
        .env("DISPLAY", &display.name)
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("run walk");
    assert!(out.status.success(), "walk failed: {}", String::from_utf8_lossy(&out.stderr));
    let colours = distinct_colours(&shot);
    assert!(colours > 20, "the screenshot looks blank ({colours} colours)");
}

#[test]
fn walk_without_a_display_says_so_and_fails() {
    let out = Command::new(bin("walk")).env_remove("DISPLAY").env_remove("WAYLAND_DISPLAY").output().expect("run walk");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("no display"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    // The hint keeps what the user asked for: the same level and flags under xvfb-run.
    let room = root().join("maps/room.ron");
    let out = Command::new(bin("walk"))
        .args([room.to_str().unwrap(), "--light", "flat"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("run walk");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    let hint = format!("xvfb-run {} {} --light flat", bin("walk").display(), room.display());
    assert!(err.contains(&hint), "the hint does not repeat the command ({hint}): {err}");
}

/// The pixels below the HUD line (it shows the fps, which changes anyway) that differ.
fn differing_below_hud(a: &Path, b: &Path) -> usize {
    let a = image::open(a).unwrap().to_rgb8();
    let b = image::open(b).unwrap().to_rgb8();
    a.enumerate_pixels().filter(|(_, y, _)| *y >= 20).filter(|(x, y, p)| b.get_pixel(*x, *y) != *p).count()
}

/// A walk window under its own Xvfb, driven by xdotool and photographed by ImageMagick.
struct Window {
    walk: std::process::Child,
    id: String,
    xdotool: PathBuf,
    import: PathBuf,
    display: Display,
    dir: PathBuf,
    shots: std::cell::Cell<usize>,
}

impl Window {
    fn open(name: &str, args: &[&str]) -> Window {
        let xdotool = require_program("xdotool", "xdotool");
        let import = require_program("import", "imagemagick");
        let display = Display::start();
        let dir = scratch(name);
        let walk = Command::new(bin("walk"))
            .args(["--frames", "100000", "--fps-cap", "60"])
            .args(args)
            .env("DISPLAY", &display.name)
            .env_remove("WAYLAND_DISPLAY")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("start walk");
        let mut w = Window { walk, id: String::new(), xdotool, import, display, dir, shots: std::cell::Cell::new(0) };
        let search = w.xdo(&["search", "--sync", "--onlyvisible", "--name", "sightline walk"]);
        w.id = String::from_utf8_lossy(&search.stdout).lines().next().unwrap_or_default().trim().to_string();
        assert!(!w.id.is_empty(), "walk's window did not appear");
        // Without a window manager, focus the window explicitly before sending keys.
        w.xdo(&["windowfocus", "--sync", &w.id.clone()]);
        std::thread::sleep(Duration::from_millis(500));
        w
    }

    fn xdo(&self, args: &[&str]) -> std::process::Output {
        Command::new(&self.xdotool).args(args).env("DISPLAY", &self.display.name).output().expect("run xdotool")
    }

    fn snap(&self) -> PathBuf {
        self.shots.set(self.shots.get() + 1);
        let p = self.dir.join(format!("shot-{}.png", self.shots.get()));
        let out = Command::new(&self.import)
            .args(["-window", &self.id, p.to_str().unwrap()])
            .env("DISPLAY", &self.display.name)
            .output()
            .expect("run import");
        assert!(out.status.success(), "import failed: {}", String::from_utf8_lossy(&out.stderr));
        p
    }

    /// Press each key in turn; the keys after which the frame (below the HUD) did not change.
    fn dead_keys(&self, keys: &[&str], before: &mut PathBuf) -> Vec<String> {
        let mut dead = Vec::new();
        for key in keys {
            self.xdo(&["key", "--window", &self.id, key]);
            std::thread::sleep(Duration::from_millis(400));
            let after = self.snap();
            let n = differing_below_hud(before, &after);
            if n < 1000 {
                dead.push(format!("{key} ({n} pixels)"));
            }
            *before = after;
        }
        dead
    }
}

impl Drop for Window {
    fn drop(&mut self) {
        let _ = self.walk.kill();
        let _ = self.walk.wait();
    }
}

#[test]
fn every_movement_key_and_the_mouse_change_the_view() {
    let w = Window::open("walk-keys", &[]);
    let (id, xdo, snap) = (w.id.clone(), |a: &[&str]| w.xdo(a), || w.snap());
    let first = snap();
    assert!(distinct_colours(&first) > 20, "the first screenshot looks blank");
    let mut dead = Vec::new();
    // The mouse: click to capture, then move it relative to where it is.
    xdo(&["mousemove", "--window", &id, "480", "300"]);
    // A real (XTest) click: `click --window` sends a synthetic event, which input extensions ignore.
    xdo(&["click", "1"]);
    std::thread::sleep(Duration::from_millis(300));
    let mut before = snap();
    for (dx, what) in [("6", "mouse right"), ("-6", "mouse left")] {
        for _ in 0..10 {
            xdo(&["mousemove_relative", "--", dx, "0"]);
            std::thread::sleep(Duration::from_millis(30));
        }
        std::thread::sleep(Duration::from_millis(300));
        let after = snap();
        let n = differing_below_hud(&before, &after);
        if n < 1000 {
            dead.push(format!("{what} ({n} pixels)"));
        }
        before = after;
    }
    // Every key the README's table lists for moving and looking, held in turn; each must change
    // the view (a handler that maps only some of them is what broke before). The mouse goes first:
    // after walking, the view may face a plain wall that turning a little leaves unchanged. Each
    // key is followed by its opposite, so the view stays near the start.
    for key in ["w", "s", "Up", "Down", "Left", "Right", "Prior", "Next", "a", "d"] {
        xdo(&["keydown", "--window", &id, key]);
        std::thread::sleep(Duration::from_millis(600));
        xdo(&["keyup", "--window", &id, key]);
        std::thread::sleep(Duration::from_millis(300));
        let after = snap();
        let n = differing_below_hud(&before, &after);
        if n < 1000 {
            dead.push(format!("{key} ({n} pixels)"));
        }
        before = after;
    }
    // The look keys: T through full bright and flat colours (a level without lightmaps skips
    // the lightmap look), F11 a gamma step; each must change the frame.
    dead.extend(w.dead_keys(&["t", "t", "F11"], &mut before));
    assert!(dead.is_empty(), "these inputs did not change the view: {}", dead.join(", "));
}

#[test]
fn the_look_keys_cycle_a_lit_brush_maps_four_looks_and_overbright() {
    // A LibreQuake map with its textures, baked light and the fast PVS.
    let Some(maps) = super::brushmaps::shared_maps() else { return };
    let map = maps.iter().find(|p| p.ends_with("lq_start.map")).expect("lq_start.map among the shared maps");
    let textures = map.parent().unwrap().parent().unwrap().join("textures");
    let dir = scratch("walk-lit");
    let lvl = dir.join("start.lvl");
    let out = super::helpers::run(
        "mapc",
        &[
            "build",
            map.to_str().unwrap(),
            "--wad-path",
            textures.to_str().unwrap(),
            "--vis",
            "fast",
            "-o",
            lvl.to_str().unwrap(),
        ],
    );
    assert!(out.status.success(), "mapc: {}", String::from_utf8_lossy(&out.stderr));
    let w = Window::open("walk-lit-keys", &[lvl.to_str().unwrap()]);
    let mut before = w.snap();
    assert!(distinct_colours(&before) > 20, "the first screenshot looks blank");
    // T: lightmap, full bright, flat, textured again; B: overbright off.
    let dead = w.dead_keys(&["t", "t", "t", "t", "b"], &mut before);
    assert!(dead.is_empty(), "these keys did not change the view: {}", dead.join(", "));
}

fn run_walk(display: &Display, args: &[&str], cwd: &Path) -> std::process::Output {
    Command::new(bin("walk"))
        .args(args)
        .current_dir(cwd)
        .env("DISPLAY", &display.name)
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("run walk")
}

fn summary(out: &std::process::Output) -> serde_json::Value {
    assert!(out.status.success(), "walk failed: {}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text.lines().last().unwrap_or_else(|| panic!("walk printed nothing: {text}"));
    serde_json::from_str(line).unwrap_or_else(|e| panic!("not JSON ({e}): {line}"))
}

#[test]
fn scripted_walks_replay_identically_in_a_window_and_headless() {
    let display = Display::start();
    let dir = scratch("walk-script");
    let script = super::helpers::root().join("maps/scripts/courtyard-tour.ron");
    let s = script.to_str().unwrap();
    let a = summary(&run_walk(&display, &["--script", s, "--fps-cap", "200"], &dir));
    let b = summary(&run_walk(&display, &["--script", s, "--fps-cap", "90"], &dir));
    for key in ["position", "leaf", "frames", "mean_frame_ms"] {
        assert!(a.get(key).is_some(), "summary lacks {key}: {a}");
    }
    assert_eq!(a["position"], b["position"], "two windowed replays at different frame rates differ");
    assert_eq!(a["ticks"], serde_json::json!(720));
    let h = summary(&run_walk(&display, &["--headless", "--script", s, "--size", "320x200"], &dir));
    assert_eq!(a["position"], h["position"], "the headless replay differs from the windowed one");
    let start = [1088.0, 1536.0];
    let p = a["position"].as_array().unwrap();
    let moved = ((p[0].as_f64().unwrap() - start[0]).powi(2) + (p[1].as_f64().unwrap() - start[1]).powi(2)).sqrt();
    assert!(moved > 200.0, "the script barely moved the player ({moved})");
}

#[test]
fn f12_writes_a_screenshot() {
    let xdotool = require_program("xdotool", "xdotool");
    let display = Display::start();
    let dir = scratch("walk-f12");
    let mut walk = Command::new(bin("walk"))
        .args(["--frames", "100000", "--fps-cap", "60"])
        .current_dir(&dir)
        .env("DISPLAY", &display.name)
        .env_remove("WAYLAND_DISPLAY")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start walk");
    let xdo =
        |args: &[&str]| Command::new(&xdotool).args(args).env("DISPLAY", &display.name).output().expect("xdotool");
    let search = xdo(&["search", "--sync", "--onlyvisible", "--name", "sightline walk"]);
    let id = String::from_utf8_lossy(&search.stdout).lines().next().unwrap_or_default().trim().to_string();
    assert!(!id.is_empty(), "walk's window did not appear");
    xdo(&["windowfocus", "--sync", &id]);
    std::thread::sleep(Duration::from_millis(300));
    xdo(&["key", "--window", &id, "F12"]);
    let shot = dir.join("walk-001.png");
    let t0 = Instant::now();
    while !shot.exists() && t0.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(100));
    }
    let _ = walk.kill();
    let _ = walk.wait();
    assert!(shot.exists(), "F12 wrote no screenshot");
    assert!(distinct_colours(&shot) > 20, "the F12 screenshot looks blank");
}

#[test]
fn noclip_off_in_the_void_returns_to_where_the_player_last_walked() {
    // Fly out through the courtyard's walls into the void, then turn noclip off: the player must
    // not float there (nothing to stand on, nothing to fall to) but be back inside, on the ground.
    let dir = scratch("walk-void");
    let script = dir.join("void.ron");
    std::fs::write(
        &script,
        "WalkScript(duration: 10.0, events: [(at: 0.0, do: Press(Run)), (at: 0.0, do: Press(Forward)), \
         (at: 8.0, do: Release(Forward)), (at: 8.0, do: Noclip)])",
    )
    .unwrap();
    let out = super::helpers::run(
        "walk",
        &["--headless", "--noclip", "--size", "160x100", "--script", script.to_str().unwrap()],
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s = summary(&out);
    assert_eq!(s["noclip"], false);
    assert_eq!(s["inside_map"], true, "{s}");
    assert_eq!(s["on_ground"], true, "{s}");
}

#[test]
fn the_hud_fps_is_measured_in_headless_runs_too() {
    let out = super::helpers::run("walk", &["--headless", "--frames", "20", "--size", "160x100"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let fps = summary(&out)["fps"].as_f64().expect("fps");
    assert!(fps > 0.0, "fps {fps}");
}

#[test]
fn the_prop_shading_key_cycles_flat_gouraud_and_phong_on_a_lit_prop() {
    // A room with a big sphere prop in front of the player and a light beside it: props are
    // lit by the light grid. `]` coarsens the LOD first, so the three shadings differ widely.
    use super::brushmaps::cuboid;
    let mut brushes = String::new();
    brushes += &cuboid([-528, -528, -16], [528, 528, 0], "FLOOR");
    brushes += &cuboid([-528, -528, 512], [528, 528, 528], "CEIL");
    brushes += &cuboid([-528, -528, 0], [-512, 528, 512], "WALL");
    brushes += &cuboid([512, -528, 0], [528, 528, 512], "WALL");
    brushes += &cuboid([-512, -528, 0], [512, -512, 512], "WALL");
    brushes += &cuboid([-512, 512, 0], [512, 528, 512], "WALL");
    let map = format!(
        "{{\n\"classname\" \"worldspawn\"\n\"light\" \"20\"\n{brushes}}}\n\
         {{\n\"classname\" \"info_player_start\"\n\"origin\" \"-400 0 24\"\n\"angle\" \"0\"\n}}\n\
         {{\n\"classname\" \"light\"\n\"origin\" \"0 300 200\"\n\"light\" \"400\"\n}}\n\
         {{\n\"classname\" \"prop\"\n\"origin\" \"0 0 140\"\n\"model\" \"gen:sphere\"\n\"scale\" \"4\"\n}}\n"
    );
    let dir = scratch("walk-props");
    let src = dir.join("sphere.map");
    std::fs::write(&src, map).unwrap();
    let lvl = dir.join("sphere.lvl");
    let out =
        super::helpers::run("mapc", &["build", src.to_str().unwrap(), "--vis", "fast", "-o", lvl.to_str().unwrap()]);
    assert!(out.status.success(), "mapc: {}", String::from_utf8_lossy(&out.stderr));
    let built: sightline::level::Level = sightline::level::io::load(&lvl).unwrap();
    assert!(built.light_grid.is_some(), "the test level has no light grid");
    let w = Window::open("walk-prop-shading", &[lvl.to_str().unwrap()]);
    for _ in 0..4 {
        w.xdo(&["key", "--window", &w.id, "bracketright"]);
    }
    std::thread::sleep(Duration::from_millis(400));
    let mut before = w.snap();
    // G: Phong, flat, Gouraud again.
    let dead = w.dead_keys(&["g", "g", "g"], &mut before);
    assert!(dead.is_empty(), "these keys did not change the view: {}", dead.join(", "));
}
