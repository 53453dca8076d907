//! The accuracy of the Doom look against the real engine: Chocolate Doom's player-start view of
//! a Freedoom map (captured from its window under Xvfb after the screen melt) against ours at the
//! same camera and 320x200, doors as drawn, monsters left out on both sides. The metric is the
//! issue's: the fraction of pixels whose largest RGB channel difference is at most 24, the
//! player's weapon sprite (x 96–223, y ≥ 112) left out. `docs/doom-look.md` has the table of all
//! 32 freedoom2 maps; the flat look scored 0.38–0.77 on it, so the threshold here can fail.

use std::process::{Command, Stdio};
use std::time::Duration;

use sightline::compile::{compile, CompileOptions};
use sightline::render::{Camera, Framebuffer, RenderOptions, Renderer, Scene};
use sightline::source::wad::import::{import_with, Doors};
use sightline::source::wad::Wad;
use sightline::source::Source;
use sightline::vis::VisMode;

use super::helpers::{freedoom, require_program, scratch};
use super::walk::Display;

/// The fraction of matching pixels outside the weapon sprite.
fn matching(a: &image::RgbImage, b: &image::RgbImage) -> f64 {
    let (mut n, mut m) = (0u64, 0u64);
    for (x, y, p) in a.enumerate_pixels() {
        if (96..224).contains(&x) && y >= 112 {
            continue;
        }
        let q = b.get_pixel(x, y);
        n += 1;
        if (0..3).all(|c| p[c].abs_diff(q[c]) <= 24) {
            m += 1;
        }
    }
    m as f64 / n as f64
}

/// Our start view of `map` (doors as drawn, no monsters), 320x200.
fn ours(wad: &Wad, path: &std::path::Path, map: &str) -> image::RgbImage {
    let dm = wad.read_map(map).unwrap();
    let (m, warnings) = import_with(wad, &dm, Doors::AsDrawn).unwrap();
    let options = CompileOptions { vis: VisMode::Fast, ..CompileOptions::default() };
    let (level, _) = compile(&Source::Map2D(m), path, &options, warnings).unwrap();
    let ps = level.player_start;
    let scene = Scene::new(level);
    let cam = Camera { position: ps.eye, yaw: ps.yaw, pitch: 0.0, hfov: 90.0 };
    let mut fb = Framebuffer::new(320, 200);
    Renderer::new().render(&scene, &cam, &RenderOptions { no_monsters: true, ..RenderOptions::default() }, &mut fb);
    image::RgbImage::from_fn(320, 200, |x, y| {
        let c = fb.color[(y * 320 + x) as usize];
        image::Rgb([(c >> 16) as u8, (c >> 8) as u8, c as u8])
    })
}

/// Chocolate Doom's start view of map `warp` (e.g. 1 for MAP01), 320x200.
fn chocolate(wad: &std::path::Path, warp: u32, dir: &std::path::Path) -> image::RgbImage {
    let choco = require_program("chocolate-doom", "chocolate-doom");
    let import = require_program("import", "imagemagick");
    std::fs::write(dir.join("default.cfg"), "screenblocks 11\ndetaillevel 0\nshow_messages 0\nusegamma 0\n").unwrap();
    std::fs::write(
        dir.join("chocolate-doom.cfg"),
        "fullscreen 0\naspect_ratio_correct 0\nwindow_width 320\nwindow_height 200\ninteger_scaling 0\n",
    )
    .unwrap();
    let display = Display::start_sized("320x200x24");
    let mut child = Command::new(&choco)
        .arg("-iwad")
        .arg(wad)
        .args(["-warp", &warp.to_string(), "-nomonsters", "-nosound", "-nomusic", "-nograbmouse", "-window", "-nogui"])
        .arg("-config")
        .arg(dir.join("default.cfg"))
        .arg("-extraconfig")
        .arg(dir.join("chocolate-doom.cfg"))
        .env("DISPLAY", &display.name)
        .env("SDL_AUDIODRIVER", "dummy")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start chocolate-doom");
    // The screen melt takes about 3 s.
    std::thread::sleep(Duration::from_secs(4));
    let shot = dir.join(format!("choco-{warp}.png"));
    let out = Command::new(&import).args(["-window", "root"]).arg(&shot).env("DISPLAY", &display.name).output();
    let _ = child.kill();
    let _ = child.wait();
    assert!(out.is_ok_and(|o| o.status.success()), "could not capture Chocolate Doom's window");
    image::open(&shot).unwrap().to_rgb8()
}

#[test]
fn freedoom_start_views_match_chocolate_doom() {
    let path = freedoom("freedoom2");
    let wad = Wad::open(&path).unwrap();
    let dir = scratch("chocolate-compare");
    let mut scores = Vec::new();
    // The four lowest-scoring maps of docs/doom-look.md's table, and MAP01.
    for (map, warp) in [("MAP01", 1), ("MAP04", 4), ("MAP09", 9), ("MAP10", 10), ("MAP21", 21)] {
        let theirs = chocolate(&path, warp, &dir);
        assert_eq!(theirs.dimensions(), (320, 200), "{map}: Chocolate Doom's capture is not 320x200");
        let mine = ours(&wad, &path, map);
        let _ = mine.save(dir.join(format!("ours-{warp}.png")));
        scores.push((map, matching(&theirs, &mine)));
    }
    println!("start views against Chocolate Doom: {scores:?}");
    for (map, s) in &scores {
        assert!(
            *s >= 0.90,
            "{map}: only {s:.3} of the pixels match Chocolate Doom's start view (see {})",
            dir.display()
        );
    }
}

#[test]
fn animated_flats_and_textures_change_with_time_and_nothing_else_does() {
    use sightline::level::surfaces::TexInfo;
    let path = freedoom("freedoom2");
    let wad = Wad::open(&path).unwrap();
    let mut checked = 0;
    for map in ["MAP01", "MAP02", "MAP03", "MAP04", "MAP05"] {
        let dm = wad.read_map(map).unwrap();
        let (m, warnings) = sightline::source::wad::import::import(&wad, &dm).unwrap();
        let options = CompileOptions { vis: VisMode::Fast, ..CompileOptions::default() };
        let (level, _) = compile(&Source::Map2D(m), &path, &options, warnings).unwrap();
        let surf = level.surfaces.as_ref().unwrap();
        if surf.anims.is_empty() {
            continue;
        }
        // Frames of one animation are consecutive and the same size.
        for (i, &(k, n)) in surf.anims.iter().enumerate() {
            let first = i - usize::from(k);
            assert!(first + usize::from(n) <= surf.textures.len());
            assert_eq!(surf.anims[first].0, 0, "{map}: texture {i}'s animation does not start at frame 0");
        }
        let animated: Vec<bool> =
            surf.texinfo.iter().map(|t| t.texture != TexInfo::NONE && surf.anims[t.texture as usize].1 > 1).collect();
        let cams = sightline::render::cameras::random_cameras(&level, 30, 3);
        let scene = Scene::new(level);
        let mut r = Renderer::new();
        let (mut a, mut b) = (Framebuffer::new(160, 100), Framebuffer::new(160, 100));
        let mut changed = 0;
        for cam in &cams {
            r.render(&scene, cam, &RenderOptions { sprites: false, ..RenderOptions::default() }, &mut a);
            let later = RenderOptions { sprites: false, time: 8.0 / 35.0 + 0.01, ..RenderOptions::default() };
            r.render(&scene, cam, &later, &mut b);
            for i in 0..a.color.len() {
                if a.color[i] != b.color[i] {
                    let face = a.ids[i].checked_sub(1).expect("a changed pixel shows a face") as usize;
                    assert!(animated[face], "{map}: face {face} changed with time but is not animated");
                    changed += 1;
                }
            }
        }
        assert!(changed > 0, "{map}: nothing animated in 30 views");
        checked += 1;
        break;
    }
    assert_eq!(checked, 1, "no map of MAP01-MAP05 has an animated flat or texture");
}
