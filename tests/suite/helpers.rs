//! Paths, tool invocation and level loading shared by the suite.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use sightline::compile::{CompileOptions, CompileReport};
use sightline::glam::DVec3;
use sightline::level::Level;

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every map source directly under `maps/` (camera paths and stress scenes live in subfolders).
pub fn map_files() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("maps"))
        .expect("maps/ exists")
        .map(|e| e.expect("readable dir entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    v.sort();
    assert!(v.len() >= 4, "expected at least four maps in maps/, found {v:?}");
    v
}

/// A map compiled with the default options, once per suite run: many tests compile every
/// shipped map (the LOD showcase alone takes seconds), so they share one compile each and get
/// their own copy. A test of the compile itself (determinism) uses [`compile_fresh`].
pub fn compile(path: &Path) -> (Level, CompileReport) {
    type Cell = std::sync::Arc<std::sync::OnceLock<(Level, CompileReport)>>;
    static CACHE: std::sync::OnceLock<std::sync::Mutex<std::collections::HashMap<PathBuf, Cell>>> =
        std::sync::OnceLock::new();
    let cell = {
        let mut map = CACHE.get_or_init(Default::default).lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        map.entry(path.to_path_buf()).or_default().clone()
    };
    cell.get_or_init(|| compile_fresh(path)).clone()
}

/// A map source file read with the default import options and compiled in memory.
pub fn compile_file(path: &Path, options: &CompileOptions) -> Result<(Level, CompileReport), sightline::Error> {
    let (source, warnings) = sightline::source::load(path, None, &Default::default())?;
    Ok(sightline::compile::compile(&source, path, options, warnings)?)
}

/// A map compiled now, with the default options.
pub fn compile_fresh(path: &Path) -> (Level, CompileReport) {
    compile_file(path, &CompileOptions::default())
        .unwrap_or_else(|e| panic!("{} does not compile: {e}", path.display()))
}

pub fn bin(name: &str) -> PathBuf {
    match name {
        "mapc" => PathBuf::from(env!("CARGO_BIN_EXE_mapc")),
        "vischeck" => PathBuf::from(env!("CARGO_BIN_EXE_vischeck")),
        "walk" => PathBuf::from(env!("CARGO_BIN_EXE_walk")),
        _ => panic!("unknown tool {name}"),
    }
}

pub fn run(name: &str, args: &[&str]) -> Output {
    Command::new(bin(name)).args(args).output().unwrap_or_else(|e| panic!("cannot run {name}: {e}"))
}

/// A fresh scratch directory under the target dir.
pub fn scratch(name: &str) -> PathBuf {
    let d = root().join("target").join("test-scratch").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("create scratch dir");
    d
}

/// Look up a program on PATH; a missing one fails the test loudly (CI installs them).
pub fn require_program(name: &str, package: &str) -> PathBuf {
    let path = std::env::var_os("PATH").unwrap_or_default();
    // Debian installs games (chocolate-doom) in /usr/games, often not on PATH.
    for dir in std::env::split_paths(&path).chain([PathBuf::from("/usr/games")]) {
        let p = dir.join(name);
        if p.is_file() {
            return p;
        }
    }
    panic!("this test needs `{name}` (Debian package `{package}`; .ci/run installs it): apt-get install {package}");
}

const EPS: f64 = 1e-6;

/// Every vertex of a leaf's faces and portals lies on or in front of every one of its faces'
/// planes (and on the right side of its portals' planes): the cell is convex.
pub fn assert_leaves_convex(level: &Level, name: &str) {
    for (li, leaf) in level.leaves.iter().enumerate().filter(|(_, l)| l.contents.is_open()) {
        let mut points: Vec<DVec3> = level.leaf_faces(li as u32).iter().flat_map(|f| level.face_points(f)).collect();
        for &p in level.leaf_portal_ids(li as u32) {
            points.extend(level.portal_points(&level.portals[p as usize]));
        }
        assert!(leaf.face_count > 0, "{name}: leaf {li} has no faces");
        for f in level.leaf_faces(li as u32) {
            let plane = level.planes[f.plane as usize];
            for &p in &points {
                assert!(plane.distance(p) >= -EPS, "{name}: leaf {li} is not convex: {p} is behind a face plane");
            }
            // The face is planar and convex, wound counterclockwise seen from the front.
            let pts: Vec<DVec3> = level.face_points(f).collect();
            for (k, &p) in pts.iter().enumerate() {
                assert!(plane.distance(p).abs() <= EPS, "{name}: face of leaf {li} is not planar");
                let a = pts[(k + 1) % pts.len()] - p;
                let b = pts[(k + 2) % pts.len()] - pts[(k + 1) % pts.len()];
                assert!(a.cross(b).dot(plane.normal) >= -EPS, "{name}: face of leaf {li} is not convex");
            }
        }
        for &p in level.leaf_portal_ids(li as u32) {
            let portal = &level.portals[p as usize];
            let mut plane = level.planes[portal.plane as usize];
            if portal.leaves[1] == li as u32 {
                plane = plane.flipped();
            }
            for &q in &points {
                assert!(plane.distance(q) >= -EPS, "{name}: portal {p} cuts leaf {li}");
            }
        }
    }
}

/// Freedoom's IWADs (Debian package `freedoom`); a missing one fails loudly.
pub fn freedoom(which: &str) -> PathBuf {
    let dir = std::env::var_os("SIGHTLINE_FREEDOOM_DIR")
        .map_or_else(|| PathBuf::from("/usr/share/games/doom"), PathBuf::from);
    let p = dir.join(format!("{which}.wad"));
    assert!(
        p.is_file(),
        "{} is missing: install Freedoom (apt-get install freedoom; .ci/run does) or set SIGHTLINE_FREEDOOM_DIR",
        p.display()
    );
    p
}

/// Every map of both Freedoom IWADs, imported: (IWAD name, map name, the WAD's path, the map, its
/// import warnings), in directory order.
pub fn freedoom_maps() -> Vec<(&'static str, String, PathBuf, sightline::source::Map2D, Vec<sightline::diag::Warning>)>
{
    let mut out = Vec::new();
    for which in ["freedoom1", "freedoom2"] {
        let path = freedoom(which);
        let wad = sightline::source::wad::Wad::open(&path).unwrap();
        for name in wad.map_names() {
            let dm = wad.read_map(&name).unwrap();
            let (map, warnings) = sightline::source::wad::import::import(&wad, &dm).unwrap();
            out.push((which, name, path.clone(), map, warnings));
        }
    }
    out
}
