//! `walk` as a person uses it, under a virtual X display: it starts, shows the map, and the
//! camera moves when `w` is held (driven with xdotool, screenshots taken with ImageMagick).

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use super::helpers::{bin, require_program, scratch};

/// A private Xvfb server, killed on drop.
pub struct Display {
    server: Child,
    pub name: String,
}

impl Display {
    pub fn start() -> Display {
        let xvfb = require_program("Xvfb", "xvfb");
        for n in 90..140 {
            if Path::new(&format!("/tmp/.X{n}-lock")).exists() {
                continue;
            }
            let name = format!(":{n}");
            let Ok(mut server) = Command::new(&xvfb)
                .args([&name, "-screen", "0", "1024x768x24", "-nolisten", "tcp"])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
            else {
                continue;
            };
            let t0 = Instant::now();
            while t0.elapsed() < Duration::from_secs(10) {
                if Path::new(&format!("/tmp/.X11-unix/X{n}")).exists() {
                    return Display { server, name };
                }
                if server.try_wait().ok().flatten().is_some() {
                    break;
                }
                std::thread::sleep(Duration::from_millis(50));
            }
            let _ = server.kill();
        }
        panic!("could not start Xvfb on any display :90..:139");
    }
}

impl Drop for Display {
    fn drop(&mut self) {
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
}

#[test]
fn holding_w_moves_the_camera() {
    let xdotool = require_program("xdotool", "xdotool");
    let import = require_program("import", "imagemagick");
    let display = Display::start();
    let dir = scratch("walk-keys");
    let mut walk = Command::new(bin("walk"))
        .args(["--frames", "100000", "--fps-cap", "60"])
        .env("DISPLAY", &display.name)
        .env_remove("WAYLAND_DISPLAY")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start walk");
    let xdo =
        |args: &[&str]| Command::new(&xdotool).args(args).env("DISPLAY", &display.name).output().expect("run xdotool");
    let search = xdo(&["search", "--sync", "--onlyvisible", "--name", "sightline walk"]);
    let id = String::from_utf8_lossy(&search.stdout).lines().next().unwrap_or_default().trim().to_string();
    assert!(!id.is_empty(), "walk's window did not appear");
    // Without a window manager, focus the window explicitly before sending keys.
    xdo(&["windowfocus", "--sync", &id]);
    std::thread::sleep(Duration::from_millis(500));
    let snap = |name: &str| {
        let p = dir.join(name);
        let out = Command::new(&import)
            .args(["-window", &id, p.to_str().unwrap()])
            .env("DISPLAY", &display.name)
            .output()
            .expect("run import");
        assert!(out.status.success(), "import failed: {}", String::from_utf8_lossy(&out.stderr));
        p
    };
    let before = snap("before.png");
    xdo(&["keydown", "--window", &id, "w"]);
    std::thread::sleep(Duration::from_millis(1000));
    xdo(&["keyup", "--window", &id, "w"]);
    std::thread::sleep(Duration::from_millis(300));
    let after = snap("after.png");
    let _ = walk.kill();
    let _ = walk.wait();
    assert!(distinct_colours(&before) > 20, "the first screenshot looks blank");
    let a = image::open(&before).unwrap().to_rgb8();
    let b = image::open(&after).unwrap().to_rgb8();
    // Ignore the HUD line (it shows the fps, which changes anyway).
    let differing =
        a.enumerate_pixels().filter(|(_, y, _)| *y >= 20).filter(|(x, y, p)| b.get_pixel(*x, *y) != *p).count();
    assert!(differing > 1000, "holding w changed only {differing} pixels below the HUD");
}
