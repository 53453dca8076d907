//! The light stage held to its formulas and to the rules of shadows: a one-light room against
//! ericw-tools' falloff formulas (every luxel of the floor within 1 %), a pillar's shadow at the
//! minimum light, a sealed room without lights at the minimum light everywhere, no light through
//! a 1-unit wall, and sunlight only on faces that see a sky face. Then the bytes: the same for 1
//! and 2 threads.

use sightline::compile::{compile, CompileOptions};
use sightline::glam::DVec3;
use sightline::level::lightmap::FaceLightmap;
use sightline::level::Level;
use sightline::source::Source;
use sightline::vis::VisMode;

use super::brushmaps::cuboid;

/// A closed box room, inside `min..max`, walls 16 thick; `top` textures the ceiling brush.
fn room_at(min: [i32; 3], max: [i32; 3], top: &str) -> String {
    let [x0, y0, z0] = min;
    let [x1, y1, z1] = max;
    let mut s = String::new();
    s += &cuboid([x0 - 16, y0 - 16, z0 - 16], [x1 + 16, y1 + 16, z0], "FLOOR");
    s += &cuboid([x0 - 16, y0 - 16, z1], [x1 + 16, y1 + 16, z1 + 16], top);
    s += &cuboid([x0 - 16, y0 - 16, z0], [x0, y1 + 16, z1], "WALL");
    s += &cuboid([x1, y0 - 16, z0], [x1 + 16, y1 + 16, z1], "WALL");
    s += &cuboid([x0, y0 - 16, z0], [x1, y0, z1], "WALL");
    s += &cuboid([x0, y1, z0], [x1, y1 + 16, z1], "WALL");
    s
}

/// A map: worldspawn with `world_keys` and `brushes`, a player start and `entities`.
fn map(world_keys: &str, brushes: &str, entities: &str) -> String {
    format!(
        "{{\n\"classname\" \"worldspawn\"\n{world_keys}{brushes}}}\n{{\n\"classname\" \"info_player_start\"\n\"origin\" \"0 0 24\"\n}}\n{entities}"
    )
}

fn light(origin: [f64; 3], keys: &str) -> String {
    format!("{{\n\"classname\" \"light\"\n\"origin\" \"{} {} {}\"\n{keys}}}\n", origin[0], origin[1], origin[2])
}

/// A point entity that only marks space as reachable (a sealed room without one is filled).
fn info_null(origin: [f64; 3]) -> String {
    format!("{{\n\"classname\" \"info_null\"\n\"origin\" \"{} {} {}\"\n}}\n", origin[0], origin[1], origin[2])
}

fn bake_with(text: &str, threads: Option<usize>) -> Level {
    bake_options(text, threads, false)
}

fn bake_options(text: &str, threads: Option<usize>, bounce: bool) -> Level {
    let path = std::path::Path::new("light-test.map");
    let (m, w) = sightline::source::quake::parse(text, path).unwrap_or_else(|e| panic!("{e}"));
    let light = sightline::compile::light::LightOptions { bounce, ..Default::default() };
    let options = CompileOptions { vis: VisMode::Fast, threads, light, ..CompileOptions::default() };
    let (level, _) = compile(&Source::Map3D(m), path, &options, w).unwrap_or_else(|e| panic!("{e}"));
    assert!(level.lightmaps.is_some(), "no lightmaps");
    level
}

fn bake(text: &str) -> Level {
    bake_with(text, None)
}

/// The luxel nearest `p` on the face through `p` facing `normal` (grey: its first channel).
fn luxel_at(level: &Level, p: DVec3, normal: DVec3) -> u8 {
    let lm = level.lightmaps.as_ref().unwrap();
    for (fi, f) in level.faces.iter().enumerate() {
        let pl = level.planes[f.plane as usize];
        if pl.normal.dot(normal) < 0.999 || pl.distance(p).abs() > 0.01 {
            continue;
        }
        let pts: Vec<DVec3> = level.face_points(f).collect();
        let inside = (0..pts.len()).all(|i| {
            let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
            (b - a).cross(p - a).dot(pl.normal) >= -1e-9
        });
        let fl = lm.faces[fi];
        if !inside || fl.offset == FaceLightmap::NONE {
            continue;
        }
        let axis =
            |a: &[f32; 4]| f64::from(a[0]) * p.x + f64::from(a[1]) * p.y + f64::from(a[2]) * p.z + f64::from(a[3]);
        let i = (axis(&fl.s) / 16.0 - f64::from(fl.s0)).round() as usize;
        let j = (axis(&fl.t) / 16.0 - f64::from(fl.t0)).round() as usize;
        return lm.luxel(fi, i, j).unwrap_or_else(|| panic!("no luxel ({i}, {j}) on face {fi}"))[0];
    }
    panic!("no lightmapped face through {p} facing {normal}");
}

#[test]
fn a_lights_falloff_matches_its_formula_on_every_floor_luxel() {
    // One light 64 above the floor of a 256-wide room, each of ericw-tools' falloffs in turn.
    for (delay, value, formula) in [
        (0, 250.0, (|l: f64, d: f64| (l - d).max(0.0)) as fn(f64, f64) -> f64),
        (1, 100.0, |l, d| l / (d / 128.0)),
        (2, 40.0, |l, d| l / (d / 128.0).powi(2)),
        (3, 120.0, |l, _| l),
        (5, 200.0, |l, d| l / ((d + 128.0) / 128.0).powi(2)),
    ] {
        let text = map(
            "",
            &room_at([-128, -128, 0], [128, 128, 128], "CEIL"),
            &light([0.0, 0.0, 64.0], &format!("\"light\" \"{value}\"\n\"delay\" \"{delay}\"\n")),
        );
        let level = bake(&text);
        let mut checked = 0;
        for x in (-112..=112).step_by(16) {
            for y in (-112..=112).step_by(16) {
                // Luxels are sampled 1 unit in front of their face; Quake's angle scale 0.5 and
                // its `_range` 0.5 (the value halved before it is clamped, as id's light does).
                let p = DVec3::new(f64::from(x), f64::from(y), 1.0);
                let to = DVec3::new(0.0, 0.0, 64.0) - p;
                let d = to.length();
                let cos = to.z / d;
                let want = (0.5 * formula(value, d) * (0.5 + 0.5 * cos)).min(255.0);
                let got = f64::from(luxel_at(&level, DVec3::new(p.x, p.y, 0.0), DVec3::Z));
                assert!(
                    (got - want).abs() <= (want * 0.01).max(0.5),
                    "delay {delay}: the luxel at ({x}, {y}) is {got}, the formula says {want:.2}"
                );
                checked += 1;
            }
        }
        assert_eq!(checked, 225);
    }
    // `_range 1` doubles it (without moving where it fades out).
    let room = room_at([-128, -128, 0], [128, 128, 128], "CEIL");
    let under = |world: &str| {
        let level = bake(&map(world, &room, &light([0.0, 0.0, 64.0], "\"light\" \"200\"\n")));
        luxel_at(&level, DVec3::ZERO, DVec3::Z)
    };
    let (half, whole) = (under(""), under("\"_range\" \"1\"\n"));
    assert!(
        whole.abs_diff(137) <= 1 && half.abs_diff(69) <= 1,
        "a light of 200 at 63 units gives 137 levels with `_range 1` and half that by default: {whole}, {half}"
    );
}

#[test]
fn a_pillar_leaves_a_shadow_at_minlight_and_light_does_not_pass_a_1_unit_wall() {
    let mut brushes = room_at([-128, -128, 0], [128, 128, 128], "CEIL");
    brushes += &cuboid([-8, -8, 0], [8, 8, 128], "PILLAR");
    let text = map("\"light\" \"10\"\n", &brushes, &light([-80.0, 0.0, 64.0], "\"light\" \"400\"\n"));
    let level = bake(&text);
    // The east wall behind the pillar, seen from the light: in shadow, at minlight.
    for y in [-16, 0, 16] {
        for z in [48, 64, 80] {
            let v = luxel_at(&level, DVec3::new(128.0, f64::from(y), f64::from(z)), DVec3::NEG_X);
            assert_eq!(v, 10, "the shadowed luxel at (128, {y}, {z}) is {v}, not the minlight");
        }
    }
    // Beside the shadow the same wall is lit.
    let v = luxel_at(&level, DVec3::new(128.0, 96.0, 64.0), DVec3::NEG_X);
    assert!(v > 60, "the lit luxel at (128, 96, 64) is only {v}");

    // A 1-unit wall splits a room; a bright light 8 units from its west side.
    let mut brushes = room_at([-128, -128, 0], [128, 128, 128], "CEIL");
    brushes += &cuboid([0, -128, 0], [1, 128, 128], "THIN");
    // An entity in the east half, or the fill removes it as space no entity reaches (as qbsp's).
    let entities = light([-8.0, 0.0, 64.0], "\"light\" \"300\"\n\"delay\" \"3\"\n") + &info_null([64.0, 0.0, 64.0]);
    let text = map("", &brushes, &entities);
    let level = bake(&text);
    let lm = level.lightmaps.as_ref().unwrap();
    let mut east = 0;
    for (fi, f) in level.faces.iter().enumerate() {
        if level.face_points(f).any(|p| p.x < 1.0) || lm.faces[fi].offset == FaceLightmap::NONE {
            continue;
        }
        let fl = lm.faces[fi];
        for j in 0..usize::from(fl.height) {
            for i in 0..usize::from(fl.width) {
                assert_eq!(lm.luxel(fi, i, j), Some([0; 3]), "light leaks through the wall to face {fi}");
                east += 1;
            }
        }
    }
    assert!(east > 100, "only {east} luxels east of the wall");
    assert!(luxel_at(&level, DVec3::new(0.0, 0.0, 64.0), DVec3::NEG_X) >= 140, "the lit side of the wall is dark");
}

#[test]
fn a_sealed_room_without_lights_is_at_minlight_everywhere() {
    let text = map("\"light\" \"23\"\n", &room_at([-128, -128, 0], [128, 128, 128], "CEIL"), "");
    let level = bake(&text);
    let lm = level.lightmaps.as_ref().unwrap();
    assert!(lm.luxels() > 100);
    assert!(lm.data.iter().all(|&b| b == 23), "a luxel is not at minlight 23");
}

#[test]
fn sunlight_reaches_only_faces_that_see_the_sky() {
    // Two rooms, the sun straight down: one open to the sky, one sealed beside it.
    let mut brushes = room_at([-128, -128, 0], [128, 128, 128], "SKY1");
    brushes += &room_at([512, -128, 0], [768, 128, 128], "CEIL");
    let text = map("\"_sunlight\" \"150\"\n", &brushes, &info_null([640.0, 0.0, 64.0]));
    let level = bake(&text);
    let under_sky = luxel_at(&level, DVec3::new(0.0, 0.0, 0.0), DVec3::Z);
    // Half the sunlight: the value is scaled by `_range` (0.5) as a light's is.
    assert_eq!(under_sky, 75, "the floor under the sky gets {under_sky}, not half the sunlight");
    let sealed = luxel_at(&level, DVec3::new(640.0, 0.0, 0.0), DVec3::Z);
    assert_eq!(sealed, 0, "the sealed room's floor gets {sealed} of sunlight");
    // Walls face sideways: the sun (straight down) does not light them.
    let wall = luxel_at(&level, DVec3::new(-128.0, 0.0, 64.0), DVec3::X);
    assert_eq!(wall, 0, "a wall gets {wall} of a sun straight down");
}

#[test]
fn lightmaps_are_the_same_bytes_for_any_thread_count() {
    let mut brushes = room_at([-128, -128, 0], [128, 128, 128], "SKY1");
    brushes += &cuboid([-8, -8, 0], [8, 8, 96], "PILLAR");
    let lights =
        light([-80.0, 0.0, 64.0], "\"_color\" \"255 128 0\"\n") + &light([80.0, 40.0, 64.0], "\"delay\" \"2\"\n");
    let text = map("\"_sunlight\" \"100\"\n\"_sunlight2\" \"50\"\n\"light\" \"5\"\n", &brushes, &lights);
    let one = bake_with(&text, Some(1));
    let two = bake_with(&text, Some(2));
    let (a, b) = (one.lightmaps.unwrap(), two.lightmaps.unwrap());
    assert!(a.faces.iter().any(|f| f.rgb), "a coloured light makes an RGB lightmap");
    assert_eq!(a, b, "the lightmaps differ between 1 and 2 threads");
}

/// Two sealed rooms side by side, each with a sphere prop; a light beside the first sphere (+x),
/// no light in the second. Minimum light 10.
fn two_spheres() -> Level {
    let mut brushes = room_at([-256, -256, 0], [256, 256, 256], "CEIL");
    brushes += &room_at([400, -256, 0], [912, 256, 256], "CEIL");
    let sphere = |x: f64| {
        format!("{{\n\"classname\" \"prop\"\n\"origin\" \"{x} 0 64\"\n\"model\" \"gen:sphere\"\n\"scale\" \"2\"\n}}\n")
    };
    let entities = light([200.0, 0.0, 64.0], "\"light\" \"300\"\n") + &sphere(0.0) + &sphere(656.0);
    bake(&map("\"light\" \"10\"\n", &brushes, &entities))
}

#[test]
fn the_light_grid_holds_the_light_arriving_at_props_split_into_ambient_and_directed() {
    let level = two_spheres();
    let grid = level.light_grid.as_ref().expect("a level with props and lights has a light grid");
    assert!(grid.check().is_ok());
    // Between the sphere and the light: light from +x, about the light's value there (linear
    // falloff: (300 − d) · 0.5, the default `_range`) on a surface facing it, the minimum light
    // around.
    for x in [80.0f32, 120.0] {
        let p = sightline::glam::Vec3::new(x, 0.0, 64.0);
        let g = grid.sample(p).expect("open corners");
        let along = g.directed.normalize().dot(sightline::glam::Vec3::X);
        assert!(along > 0.95, "at x {x} the light comes from {:?}", g.directed);
        let want = 0.5 * (300.0 - (200.0 - x));
        let got = g.ambient + g.directed.length();
        assert!((got - want).abs() <= want * 0.25, "at x {x}: {got} light levels, the light gives {want}");
    }
    // The sealed room: minimum light, nothing directed.
    let g = grid.sample(sightline::glam::Vec3::new(656.0, 100.0, 64.0)).unwrap();
    assert!((g.ambient - 10.0).abs() <= 1.0 && g.directed.length() < 0.5, "the dark room gets {g:?}");
    // The section reads back as written; a grid whose corners do not match its size is refused.
    let back = sightline::level::io::from_bytes(&sightline::level::io::to_bytes(&level)).unwrap();
    assert_eq!(back.light_grid.as_ref(), Some(grid));
    let mut bad = back;
    bad.light_grid.as_mut().unwrap().dims[0] += 1;
    let e = bad.validate().unwrap_err().to_string();
    assert!(e.contains("light grid"), "{e}");
}

#[test]
fn props_are_lit_by_the_level_in_every_prop_shading() {
    use sightline::render::{Camera, Framebuffer, PropShading, RenderOptions, Renderer, Scene, PROP_ID};
    let scene = Scene::new(two_spheres());
    let mut r = Renderer::new();
    let mut fb = Framebuffer::new(320, 200);
    // The mean brightness of prop `prop`'s pixels left and right of their middle, and how many
    // colours they take.
    let halves = |fb: &Framebuffer, prop: u32| {
        let px: Vec<(usize, u32)> = (0..fb.width * fb.height)
            .filter(|&i| fb.ids[i] == PROP_ID | prop)
            .map(|i| (i % fb.width, fb.color[i]))
            .collect();
        assert!(px.len() > 2000, "prop {prop} covers only {} pixels", px.len());
        let mid = px.iter().map(|p| p.0).sum::<usize>() / px.len();
        let grey = |c: u32| f64::from((c >> 16) & 255) + f64::from((c >> 8) & 255) + f64::from(c & 255);
        let mean = |left: bool| {
            let v: Vec<f64> = px.iter().filter(|p| (p.0 < mid) == left).map(|p| grey(p.1)).collect();
            v.iter().sum::<f64>() / v.len() as f64
        };
        let mut colours: Vec<u32> = px.iter().map(|p| p.1).collect();
        colours.sort_unstable();
        colours.dedup();
        (mean(true), mean(false), colours.len())
    };
    let mut frames = Vec::new();
    for shading in PropShading::ALL {
        let o = RenderOptions { prop_shading: shading, prop_ids: true, lod_tau: 0.0, ..RenderOptions::default() };
        // Looking +y at the lit sphere: the light is to the right.
        r.render(&scene, &Camera::new(sightline::glam::DVec3::new(0.0, -180.0, 64.0), 90.0, 0.0), &o, &mut fb);
        let (left, right, colours) = halves(&fb, 0);
        assert!(
            right > left * 1.5,
            "{}: the side facing the light is not brighter ({left:.0} vs {right:.0})",
            shading.name()
        );
        assert!(colours > 8, "{}: the lit sphere shows {colours} colours", shading.name());
        frames.push(fb.color.clone());
        // The dark room's sphere: minimum light only, one colour all over.
        r.render(&scene, &Camera::new(sightline::glam::DVec3::new(656.0, -180.0, 64.0), 90.0, 0.0), &o, &mut fb);
        let (left, right, colours) = halves(&fb, 1);
        assert_eq!(colours, 1, "{}: the sphere in the dark room is not evenly lit", shading.name());
        assert!(left == right && left < 3.0 * 30.0, "{}: the dark sphere is {left:.0} bright", shading.name());
    }
    // The three shadings differ, and Gouraud is nearer Phong than flat is.
    let differ = |a: &[u32], b: &[u32]| a.iter().zip(b).filter(|(x, y)| x != y).count();
    let (flat_phong, gouraud_phong) = (differ(&frames[0], &frames[2]), differ(&frames[1], &frames[2]));
    assert!(
        gouraud_phong > 0 && gouraud_phong < flat_phong,
        "flat/phong {flat_phong}, gouraud/phong {gouraud_phong} pixels"
    );
}

#[test]
fn one_bounce_lights_the_shadow_from_the_lit_faces_and_nothing_beyond_walls() {
    // The pillar room again, and a sealed dark room beside it.
    let mut brushes = room_at([-128, -128, 0], [128, 128, 128], "CEIL");
    brushes += &cuboid([-8, -8, 0], [8, 8, 128], "PILLAR");
    brushes += &room_at([400, -128, 0], [656, 128, 128], "CEIL");
    let entities = light([-80.0, 0.0, 64.0], "\"light\" \"400\"\n") + &info_null([528.0, 0.0, 64.0]);
    let text = map("\"light\" \"10\"\n", &brushes, &entities);
    let direct = bake_options(&text, None, false);
    let bounced = bake_options(&text, Some(2), true);
    // The shadow behind the pillar is at minlight without the bounce; with it, light comes back
    // from the lit floor, ceiling and walls.
    let shadow = DVec3::new(128.0, 0.0, 64.0);
    let (d, b) = (luxel_at(&direct, shadow, DVec3::NEG_X), luxel_at(&bounced, shadow, DVec3::NEG_X));
    assert_eq!(d, 10);
    assert!(b >= 14, "the bounce brings only {b} into the shadow (direct {d})");
    // It adds, never takes, and gives back less than it received: no luxel gains more than the
    // brightest direct luxel times the materials' colour (at most 1).
    let (ld, lb) = (direct.lightmaps.as_ref().unwrap(), bounced.lightmaps.as_ref().unwrap());
    assert_eq!(ld.faces.len(), lb.faces.len());
    let peak = ld.data.iter().copied().max().unwrap();
    for (x, y) in ld.data.iter().zip(&lb.data) {
        assert!(y >= x && y - x <= peak, "a luxel went from {x} to {y}");
    }
    // The sealed room beside is still at minlight everywhere.
    for p in [DVec3::new(528.0, 0.0, 0.0), DVec3::new(528.0, 0.0, 128.0)] {
        let n = if p.z == 0.0 { DVec3::Z } else { DVec3::NEG_Z };
        assert_eq!(luxel_at(&bounced, p, n), 10, "the bounce reached the sealed room at {p}");
    }
    // The same bytes on one thread.
    let one = bake_options(&text, Some(1), true);
    assert_eq!(one.lightmaps, bounced.lightmaps, "the bounce depends on the thread count");
}
