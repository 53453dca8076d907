//! The visibility regression suite: fixed cameras in every map we own (our maps, the stress
//! scenes with their camera paths), every Freedoom map and every shared Quake map. Per frame,
//! the exact methods must match the ray cast pixel for pixel except documented ties (0.01 % of
//! the pixels), and the ray cast's visible-face set must equal the stored golden
//! (`tests/golden/*.ron`). Goldens are written only when `SIGHTLINE_BLESS=1` says so; a
//! missing golden fails the test.

use std::path::{Path, PathBuf};

use sightline::compile::{compile, CompileOptions};
use sightline::level::Level;
use sightline::render::cameras::{random_cameras, CameraPath};
use sightline::render::golden::{self, Golden};
use sightline::render::{Camera, Scene};
use sightline::source::Source;

use super::helpers::{compile as compile_path, root};

const SIZE: (usize, usize) = (160, 100);

fn blessing() -> bool {
    std::env::var_os("SIGHTLINE_BLESS").is_some_and(|v| v == "1")
}

/// One golden: check the level against it, or (blessing) write it from `cams`.
fn run(
    name: &str,
    level: Level,
    cams: impl FnOnce(&Level) -> Vec<Camera>,
    keep_ids: bool,
    totals: &mut (usize, usize, Vec<String>),
) {
    let file = root().join("tests/golden").join(format!("{name}.ron"));
    let scene_level = level;
    if blessing() {
        let cams = cams(&scene_level);
        assert!(!cams.is_empty(), "{name}: no cameras");
        let scene = Scene::new(scene_level);
        let g = golden::make(&scene, name, &cams, SIZE.0, SIZE.1, keep_ids);
        std::fs::create_dir_all(file.parent().unwrap()).unwrap();
        std::fs::write(&file, g.to_ron()).unwrap();
        eprintln!("blessed {}", file.display());
        return;
    }
    let text = std::fs::read_to_string(&file).unwrap_or_else(|_| {
        panic!("{}: no golden; look at the frames, then bless: SIGHTLINE_BLESS=1 cargo test --release --test suite regression", file.display())
    });
    let g = Golden::parse(&text).unwrap_or_else(|e| panic!("{}:{e}", file.display()));
    let rep = golden::check(&Scene::new(scene_level), &g);
    totals.0 += rep.frames;
    totals.1 = totals.1.max(rep.worst_tie_pixels);
    totals.2.extend(rep.failures);
}

fn finish(what: &str, totals: (usize, usize, Vec<String>)) {
    let (frames, worst, failures) = totals;
    println!(
        "{what}: checked {frames} frames; worst frame {worst} pixels off the ray cast (budget {})",
        golden::tie_budget(SIZE.0, SIZE.1)
    );
    assert!(failures.is_empty(), "{} failure(s):\n{}", failures.len(), failures.join("\n"));
    assert!(blessing() || frames > 0, "{what}: no frames checked");
}

#[test]
fn our_maps_and_stress_scenes_match_the_ray_cast_and_their_goldens() {
    let mut totals = (0, 0, Vec::new());
    for path in super::helpers::map_files() {
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        let (level, _) = compile_path(&path);
        run(&format!("maps-{stem}"), level, |l| random_cameras(l, 8, 31), true, &mut totals);
    }
    let stress = root().join("maps/stress");
    let mut names: Vec<PathBuf> = std::fs::read_dir(&stress)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().ends_with(".ron") && !p.to_string_lossy().ends_with(".path.ron"))
        .collect();
    names.sort();
    assert!(names.len() >= 7, "expected the seven stress scenes, found {names:?}");
    for path in names {
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        let (level, _) = compile_path(&path);
        let cam_file = stress.join(format!("{stem}.path.ron"));
        let text = std::fs::read_to_string(&cam_file).unwrap_or_else(|e| panic!("{}: {e}", cam_file.display()));
        let cams = CameraPath::parse(&text).unwrap_or_else(|e| panic!("{}:{e}", cam_file.display())).cameras();
        run(&format!("stress-{stem}"), level, |_| cams, true, &mut totals);
    }
    finish("our maps and stress scenes", totals);
}

#[test]
fn freedoom_maps_match_the_ray_cast_and_their_goldens() {
    let mut totals = (0, 0, Vec::new());
    // The portal flood's PVS: the goldens hold visible faces, which no PVS changes, and the full
    // pass on all 68 maps would add a minute (every_freedoom_maps_full_pvs_is_conservative runs it).
    let fast = CompileOptions { vis: sightline::vis::VisMode::Fast, ..CompileOptions::default() };
    for (which, name, path, map, warnings) in super::helpers::freedoom_maps() {
        let (level, _) = compile(&Source::Map2D(map), &path, &fast, warnings).unwrap();
        run(&format!("{which}-{name}"), level, |l| random_cameras(l, 3, 41), false, &mut totals);
    }
    finish("Freedoom", totals);
}

#[test]
fn shared_quake_maps_match_the_ray_cast_and_their_goldens() {
    let Some(maps) = super::brushmaps::shared_maps() else {
        println!("shared Quake maps: SKIPPED (0 frames checked)");
        return;
    };
    let mut totals = (0, 0, Vec::new());
    for path in &maps {
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        // The goldens hold visible faces, which baked light does not change: no light stage.
        let unlit =
            CompileOptions { light: sightline::compile::light::LightOptions::NONE, ..CompileOptions::default() };
        let (level, _) = crate::helpers::compile_file(Path::new(path), &unlit).unwrap();
        run(&format!("quake-{stem}"), level, |l| random_cameras(l, 3, 51), false, &mut totals);
    }
    finish("shared Quake maps", totals);
}
