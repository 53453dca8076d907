//! Why this file is long: every brush-map rule has its inline reproducer here, beside the shared
//! helpers that build and query them (rooms, cuboids, leaf contents, rays, start-view cracks);
//! splitting it would spread those helpers across modules that all need them.
//!
//! 3D brush maps end to end: one inline `.map` per repair or refusal rule, our RON brush maps and
//! the shared Quake maps compiled and checked by queries on the output (leaf contents at points,
//! the face a ray meets), leaks with their pointfile, and the PVS held to random rays.

use std::path::{Path, PathBuf};

use sightline::compile::{compile, CompileError, CompileOptions};

use crate::helpers::compile_file;
use sightline::diag::Warning;
use sightline::glam::DVec3;
use sightline::level::query::Ray;
use sightline::level::surfaces::TexInfo;
use sightline::level::{Contents, Level};
use sightline::render::cameras::random_cameras;
use sightline::render::{Cull, Framebuffer, Method, RenderOptions, Renderer, Scene};
use sightline::source::{load, Source};
use sightline::vis::VisMode;

use super::helpers::{root, run, scratch};

use sightline_mapgen::gen3d;

/// The shared Quake maps (`../shared/quake3d/maps`, or `SIGHTLINE_QUAKE_MAPS`). Missing maps
/// fail the test with instructions, unless `SIGHTLINE_SKIP_QUAKE_MAPS=1` says to skip them: then
/// the skip is printed and counted by the caller.
pub(super) fn shared_maps() -> Option<Vec<PathBuf>> {
    // A folder named by the variable must be there: a typo must not fall back to another copy.
    if let Some(dir) = std::env::var_os("SIGHTLINE_QUAKE_MAPS") {
        let dir = PathBuf::from(dir);
        assert!(
            dir.join("SHA256SUMS").is_file(),
            "SIGHTLINE_QUAKE_MAPS={} is not the shared maps folder (it has no SHA256SUMS)",
            dir.display()
        );
    }
    let candidates: Vec<PathBuf> = std::env::var_os("SIGHTLINE_QUAKE_MAPS")
        .map(PathBuf::from)
        .into_iter()
        .chain(root().ancestors().skip(1).take(3).map(|a| a.join("shared/quake3d/maps")))
        .collect();
    for dir in &candidates {
        if dir.join("SHA256SUMS").is_file() {
            let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
                .expect("readable")
                .map(|e| e.expect("entry").path())
                .filter(|p| p.extension().is_some_and(|e| e == "map"))
                .collect();
            v.sort();
            assert_eq!(v.len(), 12, "{}: expected the 12 shared maps", dir.display());
            return Some(v);
        }
    }
    if std::env::var_os("SIGHTLINE_SKIP_QUAKE_MAPS").is_some_and(|v| v == "1") {
        eprintln!("SKIPPED: the shared Quake maps are not here (looked in {candidates:?})");
        return None;
    }
    panic!(
        "the shared Quake maps are missing (looked in {candidates:?}): set SIGHTLINE_QUAKE_MAPS to the folder, \
         or SIGHTLINE_SKIP_QUAKE_MAPS=1 to skip these checks"
    );
}

/// Compile options for tests of the tree and the PVS: no light stage (the light tests and the
/// textured-map test bake light; the rest would only pay for it).
fn opts(vis: VisMode) -> CompileOptions {
    CompileOptions { vis, light: unlit(), ..CompileOptions::default() }
}

fn unlit() -> sightline::compile::light::LightOptions {
    sightline::compile::light::LightOptions::NONE
}

/// Compile `.map` text held in memory.
fn compile_text(text: &str, name: &str) -> Result<(Level, Vec<String>), CompileError> {
    let path = Path::new(name);
    let (m, w) = sightline::source::quake::parse(text, path).unwrap_or_else(|e| panic!("{name}: {e}"));
    let (level, report) = compile(&Source::Map3D(m), path, &opts(VisMode::Fast), w)?;
    Ok((level, report.warning_list.iter().map(ToString::to_string).collect()))
}

/// A box room (inside -64..64 × -64..64 × 0..128, walls 16 thick) in Quake's standard format;
/// `extra` brushes are added to the world.
/// The six slabs of the test room: floor, ceiling and four walls (128 high inside).
pub(crate) const ROOM_SLABS: [([i32; 3], [i32; 3]); 6] = [
    ([-80, -80, -16], [80, 80, 0]),
    ([-80, -80, 128], [80, 80, 144]),
    ([-80, -80, 0], [-64, 80, 128]),
    ([64, -80, 0], [80, 80, 128]),
    ([-64, -80, 0], [64, -64, 128]),
    ([-64, 64, 0], [64, 80, 128]),
];

fn room(extra: &str) -> String {
    let mut s = String::from("{\n\"classname\" \"worldspawn\"\n");
    for (min, max) in ROOM_SLABS {
        s.push_str(&cuboid(min, max, "WALL"));
    }
    s.push_str(extra);
    s.push_str("}\n{\n\"classname\" \"info_player_start\"\n\"origin\" \"0 0 24\"\n}\n");
    s
}

/// An axis-aligned brush in Quake's standard format: three points per side, ordered so that
/// `(a − b) × (c − b)` points out of the brush (clockwise seen from outside).
pub(super) fn cuboid(min: [i32; 3], max: [i32; 3], tex: &str) -> String {
    let [x0, y0, z0] = min;
    let [x1, y1, z1] = max;
    let side = |a: [i32; 3], b: [i32; 3], c: [i32; 3]| {
        format!(
            "( {} {} {} ) ( {} {} {} ) ( {} {} {} ) {tex} 0 0 0 1 1\n",
            a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2]
        )
    };
    let mut s = String::from("{\n");
    s += &side([x0, y0, z0], [x0, y0 + 1, z0], [x0, y0, z0 + 1]); // west
    s += &side([x0, y0, z0], [x0, y0, z0 + 1], [x0 + 1, y0, z0]); // south
    s += &side([x0, y0, z0], [x0 + 1, y0, z0], [x0, y0 + 1, z0]); // bottom
    s += &side([x1, y1, z1], [x1, y1 + 1, z1], [x1 + 1, y1, z1]); // top
    s += &side([x1, y1, z1], [x1 + 1, y1, z1], [x1, y1, z1 + 1]); // north
    s += &side([x1, y1, z1], [x1, y1, z1 + 1], [x1, y1 + 1, z1]); // east
    s + "}\n"
}

/// The contents of the leaf at a point.
fn contents_at(level: &Level, p: DVec3) -> Contents {
    level.leaves[level.point_leaf(p) as usize].contents
}

/// The material name of the first face a ray from `o` along `dir` meets, and the distance.
pub(super) fn face_along(level: &Level, o: DVec3, dir: DVec3) -> Option<(String, f64)> {
    let mut stack = Vec::new();
    level
        .first_hit(&Ray::segment(o, dir, 1e6), &mut stack)
        .map(|(f, t)| (level.materials[level.faces[f as usize].material as usize].name.clone(), t))
}

#[test]
fn a_box_room_in_quake_format_compiles_and_answers_queries() {
    let (level, warnings) = compile_text(&room(""), "room.map").unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(contents_at(&level, DVec3::new(0.0, 0.0, 64.0)), Contents::Empty);
    assert_eq!(contents_at(&level, DVec3::new(-72.0, 0.0, 64.0)), Contents::Solid, "inside the west wall");
    assert_eq!(contents_at(&level, DVec3::new(500.0, 0.0, 64.0)), Contents::Solid, "the outside is filled");
    let (m, t) = face_along(&level, DVec3::new(0.0, 0.0, 64.0), DVec3::NEG_Z).expect("a floor below");
    assert_eq!((m.as_str(), t), ("WALL", 64.0));
    let (_, t) = face_along(&level, DVec3::new(0.0, 0.0, 64.0), DVec3::X).expect("a wall east");
    assert_eq!(t, 64.0);
    // Six walls seen from inside and nothing else: the skin is watertight and has no hidden faces.
    let area: f64 =
        level.faces.iter().map(|f| sightline::geom::Winding::new(level.face_points(f).collect()).area()).sum();
    assert!((area - (2.0 * 128.0 * 128.0 + 4.0 * 128.0 * 128.0)).abs() < 1e-6, "skin area {area}");
}

#[test]
fn duplicate_planes_are_dropped_with_a_warning() {
    let mut block = cuboid([-16, -16, 0], [16, 16, 32], "BLOCK");
    let first_side = block.lines().nth(1).unwrap().to_string();
    block = block.replacen(&first_side, &format!("{first_side}\n{first_side}"), 1);
    let (level, warnings) = compile_text(&room(&block), "dup.map").unwrap();
    assert!(warnings.iter().any(|w| w.contains("repeats an earlier plane")), "{warnings:?}");
    assert!(warnings.iter().all(|w| w.starts_with("dup.map:")), "warnings name the file: {warnings:?}");
    assert_eq!(contents_at(&level, DVec3::new(0.0, 0.0, 16.0)), Contents::Solid, "the block is kept");
}

#[test]
fn degenerate_sides_and_brushes_are_refused_clearly() {
    // A side whose three points are collinear: dropped, and the brush (now 5 sides) stays open.
    let block = cuboid([-16, -16, 0], [16, 16, 32], "BLOCK");
    let first_side = block.lines().nth(1).unwrap().to_string();
    let bad = block.replacen(&first_side, "( 0 0 0 ) ( 1 1 1 ) ( 2 2 2 ) BLOCK 0 0 0 1 1", 1);
    let (level, warnings) = compile_text(&room(&bad), "degenerate.map").unwrap();
    assert!(warnings.iter().any(|w| w.contains("degenerate side")), "{warnings:?}");
    assert_eq!(contents_at(&level, DVec3::new(0.0, 0.0, 16.0)), Contents::Empty, "an unclosed brush is dropped");
    // Fewer than four planes.
    let three: String = block.lines().take(4).chain(["}"]).map(|l| format!("{l}\n")).collect();
    let (_, warnings) = compile_text(&room(&three), "three.map").unwrap();
    assert!(warnings.iter().any(|w| w.contains("fewer than the 4")), "{warnings:?}");
    // An empty solid: x <= -16 and x >= 16 at once.
    let empty = cuboid([16, -16, 0], [-16, 16, 32], "BLOCK");
    let (_, warnings) = compile_text(&room(&empty), "empty.map").unwrap();
    assert!(warnings.iter().any(|w| w.contains("no volume") || w.contains("empty")), "{warnings:?}");
    // Errors carry line:column and the entity and brush.
    let text = room(&block).replacen("BLOCK 0 0 0 1 1", "BLOCK 0 0 zero 1 1", 1);
    let e = sightline::source::quake::parse(&text, Path::new("bad.map")).unwrap_err().to_string();
    assert!(e.starts_with("bad.map:") && e.contains("entity 0 brush 6"), "{e}");
}

#[test]
fn valve_220_maps_give_the_same_level_as_the_standard_format() {
    let std_text = room(&cuboid([-16, -16, 0], [16, 16, 32], "BLOCK"));
    let valve = std_text.replace(" 0 0 0 1 1", " [ 1 0 0 0 ] [ 0 -1 0 0 ] 0 1 1").replacen(
        "\"classname\" \"worldspawn\"",
        "\"classname\" \"worldspawn\"\n\"mapversion\" \"220\"",
        1,
    );
    let (a, _) = compile_text(&std_text, "std.map").unwrap();
    let (b, _) = compile_text(&valve, "valve.map").unwrap();
    assert_eq!(a.faces.len(), b.faces.len());
    assert_eq!(a.vertices, b.vertices);
    // A Valve 220 axis without its brackets is an error with a position.
    let broken = valve.replacen("[ 1 0 0 0 ]", "1 0 0 0 ]", 1);
    assert!(sightline::source::quake::parse(&broken, Path::new("v.map")).is_err());
}

/// The room with a hole in its east wall: the wall brush is replaced by two with a gap.
fn leaking_room() -> String {
    room("").replacen(
        &cuboid([64, -80, 0], [80, 80, 128], "WALL"),
        &(cuboid([64, -80, 0], [80, -8, 128], "WALL") + &cuboid([64, 8, 0], [80, 80, 128], "WALL")),
        1,
    )
}

#[test]
fn a_leak_stops_the_compile_with_its_coordinates_and_a_pointfile() {
    let text = leaking_room();
    assert!(text.matches("WALL").count() > room("").matches("WALL").count(), "the hole was cut");
    match compile_text(&text, "leak.map") {
        Err(CompileError::Leak(leak)) => {
            let sightline::compile::LeakError { classname, origin, opening, pointfile, .. } = *leak;
            assert_eq!(classname, "info_player_start");
            assert_eq!(origin, DVec3::new(0.0, 0.0, 24.0));
            assert!(opening.x >= 60.0 && opening.y.abs() <= 8.0, "the opening {opening} is at the hole");
            let pts: Vec<DVec3> = pointfile
                .lines()
                .map(|l| {
                    let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
                    DVec3::new(v[0], v[1], v[2])
                })
                .collect();
            assert!(pts.len() >= 2);
            let inside = |p: DVec3| p.x.abs() < 64.0 && p.y.abs() < 64.0 && p.z > 0.0 && p.z < 128.0;
            assert!(inside(pts[0]), "first point {} is inside", pts[0]);
            let last = *pts.last().unwrap();
            assert!(
                last.x > 80.0 || last.y.abs() > 80.0 || last.z > 144.0 || last.z < -16.0,
                "last point {last} is outside"
            );
        }
        Err(e) => panic!("expected a leak, got {e}"),
        Ok(_) => panic!("the leaking room compiled"),
    }
    // mapc: non-zero exit, the message names the coordinates, NAME.pts written, no level.
    let dir = scratch("leak");
    let map = dir.join("leak.map");
    std::fs::write(&map, &text).unwrap();
    let out = run("mapc", &["build", map.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("leak") && err.contains("(0, 0, 24)"), "{err}");
    assert!(dir.join("leak.pts").is_file(), "no pointfile: {err}");
    assert!(!dir.join("leak.lvl").exists(), "a level was written for a leaking map");
    // --allow-leak goes on, as qbsp does: a warning, the pointfile, and a level walk can show.
    std::fs::remove_file(dir.join("leak.pts")).unwrap();
    let out = run("mapc", &["build", map.to_str().unwrap(), "--allow-leak", "--vis", "fast"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("warning") && err.contains("leak"), "{err}");
    assert!(dir.join("leak.pts").is_file() && dir.join("leak.lvl").is_file(), "{err}");
    let shot = dir.join("leak.png");
    let lvl = dir.join("leak.lvl");
    let out =
        run("walk", &["--headless", "--frames", "2", "--screenshot", shot.to_str().unwrap(), lvl.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("leak.pts"), "walk did not pick up the pointfile");
}

#[test]
fn our_brush_maps_compile_and_answer_queries() {
    for (file, map) in gen3d::all() {
        let path = root().join("maps").join(file);
        let committed = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            committed,
            map.to_ron(),
            "{file} differs from tools/mapgen/src/gen3d.rs: run `cargo run --example gen-maps`"
        );
    }
    for (name, map, path) in gen3d::stress() {
        let dir = root().join("maps/stress");
        let committed = std::fs::read_to_string(dir.join(format!("{name}.ron"))).unwrap();
        assert_eq!(
            committed,
            map.to_ron(),
            "stress/{name}.ron differs from tools/mapgen/src/gen3d.rs: run `cargo run --example gen-maps`"
        );
        let committed = std::fs::read_to_string(dir.join(format!("{name}.path.ron"))).unwrap();
        let generated = gen3d::path_to_ron(&path, &format!("the camera path of {name}.ron"));
        assert_eq!(committed, generated, "stress/{name}.path.ron differs from tools/mapgen/src/gen3d.rs");
        sightline::render::cameras::CameraPath::parse(&committed)
            .unwrap_or_else(|e| panic!("stress/{name}.path.ron:{e}"));
    }
    let c = |name: &str| compile_file(&root().join("maps").join(name), &opts(VisMode::Full)).unwrap().0;
    let b = c("box.ron");
    assert_eq!(contents_at(&b, DVec3::new(256.0, 192.0, 100.0)), Contents::Empty);
    assert_eq!(contents_at(&b, DVec3::new(32.0, 352.0, 24.0)), Contents::Solid, "the block given as points");
    assert_eq!(contents_at(&b, DVec3::new(500.0, 150.0, 2.0)), Contents::Solid, "the ramp given as planes");
    assert_eq!(face_along(&b, DVec3::new(256.0, 192.0, 100.0), DVec3::Z).unwrap(), ("CEILING".into(), 92.0));

    let r = c("rooms.ron");
    // The doorways join the three rooms: each room's ray east meets the next room's far wall.
    let (m, t) = face_along(&r, DVec3::new(64.0, 192.0, 48.0), DVec3::X).unwrap();
    assert_eq!((m.as_str(), t), ("STONE", 1184.0 - 64.0), "a line of sight through both doorways");
    assert_eq!(contents_at(&r, DVec3::new(392.0, 100.0, 48.0)), Contents::Solid, "the wall beside the door");

    // mapc --prt: the cluster graph as a Quake portal file.
    let dir = scratch("prt");
    let out = run(
        "mapc",
        &[
            "build",
            root().join("maps/rooms.ron").to_str().unwrap(),
            "-o",
            dir.join("rooms.lvl").to_str().unwrap(),
            "--prt",
        ],
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let prt = std::fs::read_to_string(dir.join("rooms.prt")).expect("rooms.prt written");
    let mut lines = prt.lines();
    assert_eq!(lines.next(), Some("PRT1"));
    let clusters: u32 = lines.next().unwrap().parse().unwrap();
    let portals: usize = lines.next().unwrap().parse().unwrap();
    assert_eq!(clusters, r.cluster_count() as u32);
    assert!(portals >= 2, "the three rooms are joined by at least two portals, got {portals}");
    assert_eq!(lines.clone().count(), portals);
    for l in lines {
        let f: Vec<&str> = l.split_whitespace().collect();
        let n: usize = f[0].parse().unwrap();
        assert!(n >= 3 && f[1].parse::<u32>().unwrap() < clusters && f[2].parse::<u32>().unwrap() < clusters, "{l}");
        assert_eq!(l.matches('(').count(), n, "{l}");
    }

    let h = c("hall.ron");
    assert_eq!(contents_at(&h, DVec3::new(768.0, 224.0, -50.0)), Contents::Water, "the pool");
    assert_eq!(contents_at(&h, DVec3::new(256.0, 192.0, 100.0)), Contents::Solid, "a pillar");
    assert_eq!(contents_at(&h, DVec3::new(512.0, 384.0, 300.0)), Contents::Empty, "the skylight shaft");
    let (m, _) = face_along(&h, DVec3::new(512.0, 384.0, 100.0), DVec3::Z).unwrap();
    assert_eq!(m, "SKY1", "the sky above the skylight");
    let (m, _) = face_along(&h, DVec3::new(768.0, 224.0, 100.0), DVec3::NEG_Z).unwrap();
    assert_eq!(m, "*WATER1", "the water surface");
    let (m, t) = face_along(&h, DVec3::new(900.0, 544.0, 100.0), DVec3::X).unwrap();
    assert_eq!(
        (m.as_str(), t),
        ("MARBLE", 1024.0 + 16.0 + 320.0 - 900.0),
        "through the window to the side room's far wall"
    );
    // The clip brush blocks movement but is never drawn.
    assert!(h.faces.iter().all(|f| h.materials[f.material as usize].name != "CLIP"), "clip faces are not drawn");
    assert!(h.brushes.iter().any(|b| b.contents == Contents::Clip));
    // The detail table does not split the vis tree: the hall around it is one cluster.
    let around = [DVec3::new(140.0, 320.0, 60.0), DVec3::new(310.0, 320.0, 60.0), DVec3::new(224.0, 330.0, 60.0)];
    let clusters: Vec<u32> = around.iter().map(|&p| h.leaves[h.point_leaf(p) as usize].cluster).collect();
    assert!(clusters.windows(2).all(|w| w[0] == w[1]), "clusters around the table: {clusters:?}");
}

/// The checks every compiled brush map passes.
fn check_level(level: &Level, name: &str) {
    level.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
    let start = level.player_start.eye;
    assert!(contents_at(level, start).is_open(), "{name}: the player start is not in open space");
    // Something to stand on below the start (Quake's origin is 24 above the feet).
    let (_, t) = face_along(level, start, DVec3::NEG_Z).unwrap_or_else(|| panic!("{name}: nothing below the start"));
    assert!(t < 4096.0, "{name}: the floor is {t} below the start");
    // No open leaf outside the map: a ray in (nearly) every axis direction from the start meets
    // a face. (Tilted a little: starts are often aligned with a wall, and a ray along its plane
    // grazes the wall.)
    let tilt = DVec3::new(0.0123, 0.0171, 0.0077);
    for d in [DVec3::X, DVec3::NEG_X, DVec3::Y, DVec3::NEG_Y, DVec3::Z] {
        let d = (d + tilt).normalize();
        assert!(face_along(level, start, d).is_some(), "{name}: a ray along {d} escapes");
    }
    let check = sightline::vis::check::check_rays(level, 10_000, 7);
    assert!(check.leaves_entered > 10_000, "{name}: the rays entered only {} leaves", check.leaves_entered);
    assert_eq!(check.misses, 0, "{name}: the PVS is not conservative: {:?}", check.examples);
    // The exact methods agree on seeded cameras (3D levels render through the same code as 2D):
    // the z-buffer with no culling and front-to-back with every stage (PVS, portals) on.
    let cams = random_cameras(level, 12, 77);
    assert!(cams.len() >= 6, "{name}: only {} cameras placed", cams.len());
    let scene = Scene::new(level.clone());
    let mut r = Renderer::new();
    let (w, h) = (200, 150);
    let (mut zb, mut fb) = (Framebuffer::new(w, h), Framebuffer::new(w, h));
    for (c, cam) in cams.iter().enumerate() {
        r.render(
            &scene,
            cam,
            &RenderOptions { method: Method::ZBuffer, cull: Cull::BACKFACE_ONLY, ..RenderOptions::default() },
            &mut zb,
        );
        r.render(
            &scene,
            cam,
            &RenderOptions { method: Method::FrontToBack, cull: Cull::ALL, ..RenderOptions::default() },
            &mut fb,
        );
        let diff = zb.color.iter().zip(&fb.color).filter(|(a, b)| a != b).count();
        assert_eq!(diff, 0, "{name} camera {c} {cam:?}: {diff} pixels differ between zbuffer and front-to-back");
        assert!(zb.ids == fb.ids, "{name} camera {c}: visible faces differ");
    }
}

#[test]
fn the_shared_quake_maps_compile_and_answer_queries() {
    let Some(maps) = shared_maps() else { return };
    let mut checked = 0;
    for path in &maps {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let (level, report) = compile_file(path, &opts(VisMode::Fast)).unwrap_or_else(|e| panic!("{name}: {e}"));
        check_level(&level, &name);
        assert!(report.first_build_leaves >= report.leaves, "{name}: the rebuild made more leaves");
        let cracks = start_view_cracks(level);
        assert!(cracks.is_empty(), "{name}: the ray cast sees through {} crack pixel(s) at {cracks:?}", cracks.len());
        checked += 1;
    }
    println!("checked {checked} shared maps");
}

/// Pixels of the player-start view (640x480) where the ray cast sees through a crack: a face
/// more than 1 % farther than the z-buffer's, with nearer surface on both sides of the pixel
/// (left and right, or above and below). A pixel centre exactly on a silhouette edge is a tie
/// the two methods may break differently (docs/visibility.md), and has the far surface on one
/// side; a ray slipping between two faces that share an edge has the near ones on both.
fn start_view_cracks(level: Level) -> Vec<(usize, usize)> {
    let ps = level.player_start;
    let cam = sightline::render::Camera::new(ps.eye, ps.yaw, 0.0);
    let scene = Scene::new(level);
    let mut r = Renderer::new();
    let (mut rc, mut zb) = (Framebuffer::new(640, 480), Framebuffer::new(640, 480));
    let no_sprites = |method| RenderOptions { method, sprites: false, ..RenderOptions::default() };
    r.render(&scene, &cam, &no_sprites(Method::Raycast), &mut rc);
    r.render(&scene, &cam, &no_sprites(Method::ZBuffer), &mut zb);
    let nearer = |i: usize, j: usize| rc.depth[j] > rc.depth[i] * 1.01;
    let (w, h) = (640, 480);
    let mut cracks = Vec::new();
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let i = y * w + x;
            let farther = zb.depth[i] > 0.0 && rc.depth[i] < zb.depth[i] * 0.99;
            if farther && ((nearer(i, i - 1) && nearer(i, i + 1)) || (nearer(i, i - w) && nearer(i, i + w))) {
                cracks.push((x, y));
            }
        }
    }
    cracks
}

#[test]
fn q1_mountain_seals_and_leaks_once_a_terrain_brush_is_gone() {
    // ericw-tools' qbsp reports a leak on q1_mountain (its own test of the map is marked
    // may_fail). Exactly, the map is sealed: the terrain's top surface is a watertight
    // triangulation (every interior edge shared by two triangles, all vertices on integers) meeting
    // the sky box's walls above their bottom. We compile it; take one terrain brush away and
    // the hole must be reported as a leak.
    let Some(maps) = shared_maps() else { return };
    let path = maps.iter().find(|p| p.ends_with("ew_q1_mountain.map")).expect("q1_mountain");
    let (Source::Map3D(mut map), w) = load(path, None, &Default::default()).unwrap() else { panic!("not a brush map") };
    compile(&Source::Map3D(map.clone()), path, &opts(VisMode::None), w.clone()).expect("q1_mountain seals");
    let terrain = map.brushes.iter().position(|b| b.entity == 2).expect("a terrain brush");
    map.brushes.remove(terrain);
    match compile(&Source::Map3D(map), path, &opts(VisMode::None), w) {
        Err(CompileError::Leak(leak)) => {
            let sightline::compile::LeakError { classname, pointfile, .. } = *leak;
            assert_eq!(classname, "info_player_start");
            assert!(pointfile.lines().count() >= 2);
        }
        Err(e) => panic!("expected a leak, got {e}"),
        Ok(_) => panic!("q1_mountain without terrain brush {terrain} does not leak"),
    }
}

#[test]
fn full_vis_is_conservative_tighter_than_fast_and_deterministic() {
    let mut paths: Vec<PathBuf> =
        ["box.ron", "rooms.ron", "hall.ron"].iter().map(|f| root().join("maps").join(f)).collect();
    let shared = shared_maps();
    if let Some(maps) = &shared {
        paths.extend(
            maps.iter()
                .filter(|p| {
                    ["id_end.map", "id_dm3.map", "lq_start.map", "ew_qbspfeatures.map"].iter().any(|n| p.ends_with(n))
                })
                .cloned(),
        );
    }
    for path in &paths {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let (full, r) = compile_file(path, &opts(VisMode::Full)).unwrap_or_else(|e| panic!("{name}: {e}"));
        let v = r.vis.expect("vis ran");
        assert!(v.mean_visible <= v.mean_visible_fast + 1e-9, "{name}: full sees more than fast");
        check_level(&full, &name);
        // The same bytes on one thread as on two.
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let (again, _) = one.install(|| compile_file(path, &opts(VisMode::Full))).unwrap();
        assert_eq!(full.pvs, again.pvs, "{name}: the PVS depends on the thread count");
    }
    println!("checked {} maps (shared maps {})", paths.len(), if shared.is_some() { "included" } else { "SKIPPED" });
}

/// The put-off jobs' second runs are split into tasks that run in parallel and, within a step
/// budget, share one step count. lq_lqdm13 within 8 million steps (the default 5 million are spent
/// before the second runs; the whole flow takes about 13 million) puts jobs off, runs them again
/// and caps some: its PVS must be the same on one thread as on two (the split, its batches and the
/// capping do not depend on the schedule), and conservative.
#[test]
fn split_second_runs_are_deterministic_and_conservative_within_a_budget() {
    let Some(maps) = shared_maps() else { return };
    let path = maps.iter().find(|p| p.ends_with("lq_lqdm13.map")).expect("lq_lqdm13.map among the shared maps");
    let opts = CompileOptions { vis_budget: sightline::vis::Budget::steps(8_000_000), ..opts(VisMode::Full) };
    let (two, r) = compile_file(path, &opts).unwrap();
    let v = r.vis.expect("vis ran");
    assert!(v.portals_put_off > 0, "no job was put off: the split is not tested");
    assert!(
        v.portals_capped > 0 && v.portals_unflowed == 0,
        "no second run was capped: the shared count is not tested"
    );
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let (again, r1) = one.install(|| compile_file(path, &opts)).unwrap();
    assert_eq!(two.pvs, again.pvs, "lqdm13: the PVS depends on the thread count");
    assert_eq!(v.flow_steps, r1.vis.unwrap().flow_steps, "lqdm13: the step count depends on the thread count");
    let check = sightline::vis::check::check_rays(&two, 20_000, 13);
    assert_eq!(check.misses, 0, "lqdm13: the PVS is not conservative: {:?}", check.examples);
}

#[test]
fn a_brush_takes_its_first_sides_contents_so_one_trigger_side_does_not_open_the_sky() {
    // The ceiling as sky with one side textured `trigger` (as on original Quake maps): id's qbsp
    // reads the contents from the first side, so it still seals. It used to be dropped as a
    // trigger brush, and the room leaked.
    let sky = cuboid([-80, -80, 128], [80, 80, 144], "sky4");
    let mut lines: Vec<String> = sky.lines().map(str::to_string).collect();
    lines[4] = lines[4].replace("sky4", "trigger");
    let text = room("").replacen(&cuboid([-80, -80, 128], [80, 80, 144], "WALL"), &(lines.join("\n") + "\n"), 1);
    assert!(text.contains("trigger") && text.contains("sky4"));
    let (level, warnings) = compile_text(&text, "sky-trigger.map").expect("the room is sealed");
    assert_eq!(contents_at(&level, DVec3::new(0.0, 0.0, 136.0)), Contents::Sky, "the ceiling brush is sky");
    assert!(warnings.iter().any(|w| w.contains("mixed contents")), "no warning about the mixed brush: {warnings:?}");
}

#[test]
fn an_entity_on_a_walls_outer_face_is_in_solid_not_in_the_void() {
    // An item exactly on the east wall's outer face (x = 80): on the plane, so in the brush, as
    // id's qbsp places it, and ignored by the leak check: no leak. One buried in the wall is
    // warned about; one on the surface (like an item on a floor) is not.
    let text = room("") + "{\n\"classname\" \"item_health\"\n\"origin\" \"80 0 64\"\n}\n";
    let (_, warnings) = compile_text(&text, "outer-face.map").expect("no leak");
    assert!(warnings.is_empty(), "{warnings:?}");
    let text = room("") + "{\n\"classname\" \"item_armor1\"\n\"origin\" \"72 0 64\"\n}\n";
    let (_, warnings) = compile_text(&text, "buried.map").expect("no leak");
    assert!(warnings.iter().any(|w| w.contains("item_armor1 is inside a solid brush")), "{warnings:?}");
}

#[test]
fn a_nan_or_infinite_angle_is_refused_where_it_is_read() {
    for bad in ["nan", "inf", "-inf", "1e300"] {
        let text = room("").replace("\"origin\" \"0 0 24\"", &format!("\"origin\" \"0 0 24\"\n\"angle\" \"{bad}\""));
        let e = sightline::source::quake::parse(&text, Path::new("angle.map")).unwrap_err().to_string();
        assert!(e.contains("angle.map:") && e.contains("bad angle"), "{bad}: {e}");
    }
}

/// The LibreQuake maps drawn with their WAD2 textures (the shared `textures` folder beside the
/// maps, given as a `--wad-path`): most faces textured, the missing names counted in one warning
/// and drawn as checkerboards, and the exact methods still agreeing pixel for pixel.
#[test]
fn libre_quake_maps_take_their_wad2_textures_and_exact_methods_still_agree() {
    let Some(maps) = shared_maps() else { return };
    let textures = maps[0].parent().unwrap().parent().unwrap().join("textures");
    assert!(textures.join("palette.lmp").is_file(), "{}: no palette.lmp", textures.display());
    let import = sightline::source::ImportOptions { wad_paths: vec![textures.clone()], ..Default::default() };
    let mut checked = 0;
    for path in maps.iter().filter(|p| p.file_name().unwrap().to_string_lossy().starts_with("lq_")) {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let (source, warnings) = sightline::source::load(path, None, &import).unwrap();
        let missing: Vec<&Warning> = warnings.iter().filter(|w| w.message.contains("checkerboards")).collect();
        assert!(missing.len() <= 1, "{name}: the missing textures are one warning, not {}", missing.len());
        let lit = CompileOptions { vis: VisMode::Fast, ..CompileOptions::default() };
        let (level, _) = compile(&source, path, &lit, warnings).unwrap();
        let surf = level.surfaces.as_ref().unwrap_or_else(|| panic!("{name}: no textures"));
        let lm = level.lightmaps.as_ref().unwrap_or_else(|| panic!("{name}: no lightmaps"));
        let lit_faces = lm.faces.iter().filter(|f| f.offset != u32::MAX).count();
        assert!(
            lit_faces * 10 > level.faces.len() * 7,
            "{name}: only {lit_faces} of {} faces lightmapped",
            level.faces.len()
        );
        let textured = surf.texinfo.iter().filter(|t| t.texture != TexInfo::NONE).count();
        assert!(
            textured * 10 > level.faces.len() * 8,
            "{name}: only {textured} of {} faces textured",
            level.faces.len()
        );
        assert!(surf.mips.contains(&4), "{name}: no texture has its four mip levels");
        let cams = random_cameras(&level, 6, 99);
        let scene = Scene::new(level);
        let mut r = Renderer::new();
        let (mut rc, mut zb) = (Framebuffer::new(160, 100), Framebuffer::new(160, 100));
        for cam in &cams {
            r.render(&scene, cam, &RenderOptions { method: Method::Raycast, ..RenderOptions::default() }, &mut rc);
            r.render(&scene, cam, &RenderOptions { method: Method::ZBuffer, ..RenderOptions::default() }, &mut zb);
            // Pixels where both show the same face must have the same colour (ties between faces
            // are the documented exception of the regression suite).
            let differ = (0..rc.color.len()).filter(|&i| rc.ids[i] == zb.ids[i] && rc.color[i] != zb.color[i]).count();
            assert_eq!(differ, 0, "{name} {cam:?}: {differ} pixels of the same face differ in colour");
        }
        surfaces_draw_what_they_drew_from_an_empty_cache(&name, &scene, &cams);
        checked += 1;
    }
    assert!(checked >= 3, "only {checked} LibreQuake maps");
}

/// Lightmapped faces are drawn from lit surfaces cached by the renderer: a frame must not depend
/// on what the cache held before (an empty cache, one warmed by other views and looks), a repeat
/// builds nothing, and sampling the light per pixel instead moves little of the light.
fn surfaces_draw_what_they_drew_from_an_empty_cache(name: &str, scene: &Scene, cams: &[sightline::render::Camera]) {
    use sightline::render::Shading;
    let o = RenderOptions { method: Method::FrontToBack, cull: Cull::ALL, ..RenderOptions::default() };
    let mut warm = Renderer::new();
    let (mut a, mut b) = (Framebuffer::new(320, 200), Framebuffer::new(320, 200));
    for cam in cams.iter().rev() {
        warm.render(scene, cam, &o, &mut a);
        let grey = RenderOptions { shading: Shading::Lightmap, overbright: false, ..o };
        warm.render(scene, cam, &grey, &mut a);
    }
    let mut built = 0;
    for cam in cams {
        let fresh = Renderer::new().render(scene, cam, &o, &mut a);
        built += fresh.surfaces_built;
        warm.render(scene, cam, &o, &mut b);
        assert!(a.color == b.color, "{name} {cam:?}: the frame depends on what the surface cache held");
        let again = warm.render(scene, cam, &o, &mut b);
        assert_eq!(again.surfaces_built, 0, "{name} {cam:?}: a repeated frame rebuilt surfaces");
        // The light alone, from surfaces (texel centres) and per pixel.
        let grey = RenderOptions { shading: Shading::Lightmap, ..o };
        warm.render(scene, cam, &grey, &mut a);
        warm.render(scene, cam, &RenderOptions { surface_cache: false, ..grey }, &mut b);
        let apart = (a.color.iter().zip(&b.color))
            .filter(|(p, q)| [16, 8, 0].iter().any(|s| ((**p >> s) & 0xFF).abs_diff((**q >> s) & 0xFF) > 8))
            .count();
        // Only across hard shadow edges, where the light falls steeply within a luxel: a texel
        // centre (a mip-3 texel is half a luxel) is not the pixel's centre. 1.7 % at worst seen.
        assert!(apart * 100 <= a.color.len() * 3, "{name} {cam:?}: {apart} pixels' light moved by more than 8");
    }
    assert!(built > 0, "{name}: no surface was built");
}

/// `vischeck render --light-per-pixel`: the lightmap sampled per pixel, not from surfaces.
#[test]
fn vischeck_renders_lightmaps_per_pixel_on_request() {
    let Some(maps) = shared_maps() else { return };
    let Some(start) = maps.iter().find(|p| p.file_stem().is_some_and(|s| s == "lq_start")) else {
        panic!("no lq_start.map among the shared maps")
    };
    let textures = start.parent().unwrap().parent().unwrap().join("textures");
    let dir = scratch("light-per-pixel");
    let lvl = dir.join("start.lvl");
    let out = run(
        "mapc",
        &["build", start.to_str().unwrap(), "--wad-path", textures.to_str().unwrap(), "--vis", "fast", "-o"]
            .into_iter()
            .chain([lvl.to_str().unwrap()])
            .collect::<Vec<_>>(),
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mut frames = Vec::new();
    for extra in [&[][..], &["--light-per-pixel"][..]] {
        let png = dir.join(format!("{}.png", frames.len()));
        let mut args = vec!["render", lvl.to_str().unwrap(), "--light", "lightmap", "-o", png.to_str().unwrap()];
        args.extend_from_slice(extra);
        let out = run("vischeck", &args);
        assert!(out.status.success(), "{extra:?}: {}", String::from_utf8_lossy(&out.stderr));
        frames.push(image::open(&png).unwrap().to_rgb8());
    }
    let (a, b) = (&frames[0], &frames[1]);
    let differ = a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count();
    let apart = a.pixels().zip(b.pixels()).filter(|(p, q)| (0..3).any(|c| p[c].abs_diff(q[c]) > 8)).count();
    assert!(differ > 0, "--light-per-pixel drew the surfaces' frame");
    assert!(apart * 100 <= a.pixels().len(), "{apart} pixels' light moved by more than 8");
}

/// A WAD2 with one 16x16 miptex "ONE" (palette index 7 at mip 0, 8, 9, 10 below).
fn one_texture_wad2() -> Vec<u8> {
    let mut lump = Vec::new();
    let mut name = [0u8; 16];
    name[..3].copy_from_slice(b"ONE");
    lump.extend_from_slice(&name);
    lump.extend_from_slice(&16u32.to_le_bytes());
    lump.extend_from_slice(&16u32.to_le_bytes());
    let mut off = 40u32;
    for m in 0..4 {
        lump.extend_from_slice(&off.to_le_bytes());
        off += (16 >> m) * (16 >> m);
    }
    for m in 0..4u32 {
        lump.extend(std::iter::repeat_n(7 + m as u8, ((16 >> m) * (16 >> m)) as usize));
    }
    let mut wad = b"WAD2".to_vec();
    wad.extend_from_slice(&1u32.to_le_bytes());
    wad.extend_from_slice(&((12 + lump.len()) as u32).to_le_bytes());
    wad.extend_from_slice(&lump);
    wad.extend_from_slice(&12u32.to_le_bytes());
    wad.extend_from_slice(&(lump.len() as u32).to_le_bytes());
    wad.extend_from_slice(&(lump.len() as u32).to_le_bytes());
    wad.extend_from_slice(&[0x44, 0, 0, 0]);
    wad.extend_from_slice(&name);
    wad
}

/// A native RON 3D map names its texture WADs with a worldspawn `wad` key, as a Quake map does.
#[test]
fn a_ron_3d_map_takes_its_textures_from_the_wads_its_worldspawn_names() {
    let dir = super::helpers::scratch("ron-wad");
    std::fs::write(dir.join("one.wad"), one_texture_wad2()).unwrap();
    let palette: Vec<u8> = (0..768).map(|i| (i % 256) as u8).collect();
    std::fs::write(dir.join("palette.lmp"), palette).unwrap();
    let mut brushes = String::new();
    for (min, max) in ROOM_SLABS {
        brushes += &format!(
            "Brush(cuboid: Cuboid(min: ({}, {}, {}), max: ({}, {}, {}), material: \"ONE\")),\n",
            min[0], min[1], min[2], max[0], max[1], max[2]
        );
    }
    let text = format!(
        "Map3D(\n    version: 1,\n    name: \"ron-wad\",\n    brushes: [\n{brushes}    ],\n    entities: [\n        \
         (classname: \"worldspawn\", keys: {{\"wad\": \"gfx/one.wad\", \"light\": \"40\"}}),\n        \
         (classname: \"info_player_start\", origin: Some((0, 0, 24))),\n        \
         (classname: \"light\", origin: Some((0, 0, 96)), keys: {{\"light\": \"300\"}}),\n    ],\n)\n"
    );
    let path = dir.join("room.ron");
    std::fs::write(&path, &text).unwrap();
    let (source, warnings) =
        sightline::source::load(&path, None, &Default::default()).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert!(warnings.iter().all(|w| !w.message.contains("checkerboards")), "{warnings:?}");
    let lit = CompileOptions { vis: VisMode::Fast, ..CompileOptions::default() };
    let (level, _) = compile(&source, &path, &lit, warnings).unwrap();
    let surf = level.surfaces.as_ref().expect("textured from one.wad");
    let one = surf.textures.iter().position(|t| t.name == "ONE").expect("ONE is loaded") as u32;
    let textured = surf.texinfo.iter().filter(|t| t.texture == one).count();
    assert_eq!(textured, level.faces.len(), "every face takes ONE");
    assert!(level.lightmaps.is_some(), "lit");
    // Drawn textured and lit: one texel colour (palette index 7 is (21, 22, 23)) in many lights.
    let cam =
        sightline::render::Camera { position: DVec3::new(-56.0, -56.0, 100.0), yaw: 45.0, pitch: -35.0, hfov: 90.0 };
    let scene = Scene::new(level);
    let mut fb = Framebuffer::new(160, 100);
    Renderer::new().render(&scene, &cam, &RenderOptions::default(), &mut fb);
    let colours: std::collections::BTreeSet<u32> = fb.color.iter().copied().collect();
    assert!(colours.len() > 3, "the lightmap does not vary the picture: {colours:x?}");
    let unlit = RenderOptions { shading: sightline::render::Shading::Fullbright, ..RenderOptions::default() };
    Renderer::new().render(&scene, &cam, &unlit, &mut fb);
    let flat: std::collections::BTreeSet<u32> = fb.color.iter().copied().collect();
    assert_eq!(flat.len(), 1, "full bright, the one texel colour: {flat:x?}");
}

#[test]
fn a_missing_texture_wad_and_texture_are_named_and_counted() {
    let dir = super::helpers::scratch("wad2-missing");
    let wad = one_texture_wad2();
    std::fs::write(dir.join("one.wad"), &wad).unwrap();
    let palette: Vec<u8> = (0..768).map(|i| (i % 256) as u8).collect();
    std::fs::write(dir.join("palette.lmp"), palette).unwrap();
    let text = room("")
        .replace("\"classname\" \"worldspawn\"", "\"classname\" \"worldspawn\"\n\"wad\" \"gfx/one.wad;gone.wad\"");
    // The floor slab (the first brush, six sides) in ONE, the rest in WALL, which no WAD has.
    let text = text.replacen("WALL", "ONE", 6);
    let path = dir.join("room.map");
    std::fs::write(&path, text).unwrap();
    let (source, warnings) = sightline::source::load(&path, None, &Default::default()).unwrap();
    let msgs: Vec<&str> = warnings.iter().map(|w| w.message.as_str()).collect();
    assert!(msgs.iter().any(|m| m.contains("gone.wad")), "the missing WAD is not named: {msgs:?}");
    assert_eq!(msgs.iter().filter(|m| m.contains("checkerboards")).count(), 1, "{msgs:?}");
    let (level, _) = compile(&source, &path, &opts(VisMode::Fast), warnings).unwrap();
    let surf = level.surfaces.expect("textured");
    let one = surf.textures.iter().position(|t| t.name == "ONE").expect("ONE is loaded");
    assert_eq!(surf.mips[one], 4);
    assert!(surf.textures[one].pixels.iter().all(|&p| p == 7), "mip 0 is the lump's first level");
    assert!(
        surf.textures
            .iter()
            .any(|t| t.name == "WALL" && t.pixels.iter().collect::<std::collections::BTreeSet<_>>().len() == 2),
        "WALL is a two-colour checkerboard"
    );
}
