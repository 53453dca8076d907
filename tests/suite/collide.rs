//! Collision: the BSP trace agrees with the brute-force reference; a player moved by random
//! inputs never ends up in solid or outside the map; scripted walks behave as a player expects.

use sightline::collide::movement::{MoveInput, Player, PlayerConfig};
use sightline::collide::trace::{trace_brush, BoxShape, BruteForceTracer, BspTracer, Tracer};
use sightline::glam::DVec3;
use sightline::level::Level;
use sightline::rng::Rng;

use super::helpers::{compile, freedoom, map_files, root};

/// A random point in an open leaf.
fn random_open_point(level: &Level, rng: &mut Rng) -> DVec3 {
    let open: Vec<usize> = (0..level.leaves.len()).filter(|&i| level.leaves[i].contents.is_open()).collect();
    loop {
        let l = open[rng.below(open.len())];
        let b = level.leaves[l].bounds;
        let p = DVec3::new(rng.range(b.min.x, b.max.x), rng.range(b.min.y, b.max.y), rng.range(b.min.z, b.max.z));
        if level.point_leaf(p) as usize == l {
            return p;
        }
    }
}

/// `n` seeded random box sweeps; BSP and brute force must give the same fraction (1e-4), the
/// same normal (or, at a tie between brushes, one of the tied brushes' normals) and solidity.
fn check_agreement(level: &Level, name: &str, n: usize, seed: u64) {
    check_agreement_len(level, name, n, seed, 600.0);
}

/// As [`check_agreement`], sweeps up to `max_len` long (open maps need longer ones to hit).
fn check_agreement_len(level: &Level, name: &str, n: usize, seed: u64, max_len: f64) {
    let mut rng = Rng::new(seed);
    let mut bsp = BspTracer::new(level);
    let mut brute = BruteForceTracer { level };
    let (mut hits, mut tested) = (0usize, 0usize);
    for i in 0..n {
        let start = random_open_point(level, &mut rng);
        let dir = DVec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-0.5, 0.5));
        let end = start + dir * rng.range(0.0, max_len);
        let half = rng.range(0.0, 24.0);
        let shape = BoxShape::new(
            DVec3::new(-half, -half, -rng.range(0.0, 30.0)),
            DVec3::new(half, half, rng.range(0.0, 30.0)),
        );
        let a = bsp.trace(start, end, &shape);
        tested += bsp.brushes_tested;
        let b = brute.trace(start, end, &shape);
        let ctx = || format!("{name} sweep {i}: {start} -> {end}, box {shape:?}\n  bsp   {a:?}\n  brute {b:?}");
        assert_eq!(a.start_solid, b.start_solid, "{}", ctx());
        assert_eq!(a.all_solid, b.all_solid, "{}", ctx());
        assert!((a.fraction - b.fraction).abs() <= 1e-4, "{}", ctx());
        if a.fraction < 1.0 && !a.start_solid {
            hits += 1;
            if (a.normal - b.normal).length() > 1e-9 {
                // A tie: the BSP's brush must be hit at the same fraction with its normal.
                let br = a.brush.expect("a hit names its brush");
                let own = trace_brush(level, br, start, end, &shape);
                assert!(
                    (own.fraction - b.fraction).abs() <= 1e-9 && (own.normal - a.normal).length() <= 1e-9,
                    "{}",
                    ctx()
                );
            }
        }
    }
    assert!(hits > n / 5, "{name}: only {hits} of {n} sweeps hit anything; the test is too easy");
    println!("{name}: {n} sweeps agree ({hits} hits, {:.1} brushes tested per BSP trace)", tested as f64 / n as f64);
}

#[test]
fn bsp_traces_agree_with_brute_force_on_our_maps() {
    for (k, path) in map_files().into_iter().enumerate() {
        let (level, _) = compile(&path);
        assert!(!level.brushes.is_empty(), "{}: no collision brushes", path.display());
        // Sweeps up to a quarter of the map's diagonal (at least 600): big open rooms like the
        // LOD showcase need long ones to hit anything.
        let len = (level.bounds.size().length() * 0.25).max(600.0);
        check_agreement_len(&level, &path.display().to_string(), 10_000, 40 + k as u64, len);
    }
}

#[test]
fn bsp_traces_agree_with_brute_force_on_freedoom() {
    for which in ["freedoom1", "freedoom2"] {
        let path = freedoom(which);
        let wad = sightline::source::wad::Wad::open(&path).unwrap();
        for (k, name) in wad.map_names().iter().enumerate() {
            let (level, _) = sightline::load_level(
                &path,
                Some(name),
                &Default::default(),
                &Default::default(),
                &sightline::compile::Quiet,
            )
            .unwrap();
            check_agreement(&level, &format!("{which} {name}"), 10_000, 900 + k as u64);
        }
    }
}

const TICK: f64 = 1.0 / 120.0;
/// Standing players rest within twice the trace's surface epsilon (1/32) of the floor.
const FLOOR_EPS: f64 = 0.07;

/// A player at the level's start, on the floor.
fn start_player(level: &Level, tracer: &mut BspTracer<'_>) -> (Player, PlayerConfig) {
    let cfg = PlayerConfig::for_family(level.family);
    let ps = level.player_start;
    let (p, moved) = Player::spawn(tracer, &cfg, ps.eye - DVec3::Z * cfg.eye_height, ps.yaw);
    assert!(moved < 0.1, "the start was inside solid (moved {moved})");
    (p, cfg)
}

/// Is the box at `p` inside solid (by more than rounding) or is its body outside the map?
fn in_solid_or_outside(level: &Level, tracer: &mut BspTracer<'_>, p: DVec3, shape: &BoxShape) -> Option<String> {
    // Shrink the box a hair: touching a surface (the trace stops 1/32 short) is not "inside".
    let shrunk = BoxShape::new(shape.mins + DVec3::splat(1e-3), shape.maxs - DVec3::splat(1e-3));
    if tracer.position_in_solid(p, &shrunk) {
        return Some("inside solid".into());
    }
    let centre = p + (shape.mins + shape.maxs) * 0.5;
    if !level.leaves[level.point_leaf(centre) as usize].contents.is_open() {
        return Some("outside the map's empty space".into());
    }
    None
}

fn escape_test(level: &Level, name: &str, steps: usize, seed: u64) {
    let mut rng = Rng::new(seed);
    let mut tracer = BspTracer::new(level);
    let (mut player, cfg) = start_player(level, &mut tracer);
    let mut input = MoveInput::default();
    let mut moved = 0.0;
    for step in 0..steps {
        if step % 30 == 0 {
            input = MoveInput {
                forward: rng.range(-1.0, 1.0),
                side: rng.range(-1.0, 1.0),
                up: rng.unit() < 0.15,
                down: rng.unit() < 0.1,
                run: rng.unit() < 0.5,
                speed_scale: if rng.unit() < 0.2 { 10.0 } else { 1.0 },
            };
            player.yaw = rng.range(0.0, 360.0);
        }
        let before = player.position;
        player.tick(&mut tracer, &cfg, &input, TICK);
        moved += player.position.distance(before);
        let shape = cfg.shape(player.crouched);
        if let Some(why) = in_solid_or_outside(level, &mut tracer, player.position, &shape) {
            panic!(
                "{name}: step {step}: the player ended {why} at {} (from {before}, input {input:?})",
                player.position
            );
        }
    }
    assert!(moved > 1000.0, "{name}: the player barely moved ({moved} units)");
    println!("{name}: {steps} random steps, {moved:.0} units walked, never in solid");
}

#[test]
fn random_movement_never_ends_in_solid_or_outside_the_map() {
    for (k, path) in map_files().into_iter().enumerate() {
        let (level, _) = compile(&path);
        escape_test(&level, &path.display().to_string(), 100_000, 70 + k as u64);
    }
    // Freedoom: a map from each WAD, the same number of steps.
    for (which, map) in [("freedoom1", "E1M1"), ("freedoom2", "MAP01")] {
        let (level, _) = sightline::load_level(
            &freedoom(which),
            Some(map),
            &Default::default(),
            &Default::default(),
            &sightline::compile::Quiet,
        )
        .unwrap();
        escape_test(&level, &format!("{which} {map}"), 100_000, 5);
    }
}

/// Run `input` for `seconds` from `start` facing `yaw` in maps/sectors.ron; the positions per tick.
fn walk_in_sectors(start: DVec3, yaw: f64, input: MoveInput, seconds: f64) -> (Vec<Player>, PlayerConfig) {
    let (level, _) = compile(&root().join("maps/sectors.ron"));
    let cfg = PlayerConfig::for_family(level.family);
    let mut tracer = BspTracer::new(&level);
    let (mut p, _) = Player::spawn(&mut tracer, &cfg, start, yaw);
    let mut out = Vec::new();
    for _ in 0..(seconds / TICK) as usize {
        p.tick(&mut tracer, &cfg, &input, TICK);
        out.push(p);
    }
    (out, cfg)
}

fn forward() -> MoveInput {
    MoveInput { forward: 1.0, speed_scale: 1.0, ..MoveInput::default() }
}

#[test]
fn walking_into_a_wall_stops_at_it() {
    // Room A spans x 0..512; its west wall is at x = 0.
    let (path, cfg) = walk_in_sectors(DVec3::new(256.0, 100.0, 0.0), 180.0, forward(), 3.0);
    let end = path.last().unwrap().position;
    assert!(
        (end.x - cfg.half_width).abs() < 0.1,
        "stopped at x = {} (wall at 0, half width {})",
        end.x,
        cfg.half_width
    );
    assert!(path.iter().all(|p| p.position.x >= cfg.half_width - 1e-6), "went into the wall");
    assert!((end.y - 100.0).abs() < 1e-6 && end.z.abs() < FLOOR_EPS, "drifted: {end}");
}

#[test]
fn walking_diagonally_into_a_corner_slides_in_and_stays_put() {
    // Towards the south-west corner of room A at 30° off the wall: it slides along, then stops.
    let (path, cfg) = walk_in_sectors(DVec3::new(300.0, 200.0, 0.0), 210.0, forward(), 4.0);
    let end = path.last().unwrap().position;
    assert!((end.x - cfg.half_width).abs() < 0.1 && (end.y - cfg.half_width).abs() < 0.1, "not in the corner: {end}");
    // No jitter: over the last second the position does not change.
    let last: Vec<DVec3> = path[path.len() - 120..].iter().map(|p| p.position).collect();
    assert!(last.iter().all(|p| p.distance(end) < 1e-6), "jitters in the corner");
}

#[test]
fn stairs_are_climbed_and_a_too_high_ledge_is_not() {
    // East from room A up four 16-unit steps into room B (floor 64).
    let (path, _) = walk_in_sectors(DVec3::new(400.0, 256.0, 0.0), 0.0, forward(), 3.0);
    let end = path.last().unwrap();
    assert!(end.position.x > 800.0, "did not get up the stairs: {}", end.position);
    assert!(
        (end.position.z - 64.0).abs() < FLOOR_EPS && end.on_ground,
        "not standing on room B's floor: {}",
        end.position
    );
    // In room B the platform (x 928..1120) rises 48: the player stops at its edge.
    let (path, cfg) = walk_in_sectors(DVec3::new(800.0, 256.0, 64.0), 0.0, forward(), 3.0);
    let end = path.last().unwrap().position;
    assert!(
        (end.x - (928.0 - cfg.half_width)).abs() < 0.1 && (end.z - 64.0).abs() < FLOOR_EPS,
        "climbed the 48-unit ledge: {end}"
    );
}

#[test]
fn openings_let_the_player_through_only_if_it_fits() {
    // The door-height opening (x 448..496, ceiling 72) from room A into room C.
    let (path, _) = walk_in_sectors(DVec3::new(472.0, 400.0, 0.0), 90.0, forward(), 2.0);
    assert!(path.last().unwrap().position.y > 600.0, "did not pass the door: {}", path.last().unwrap().position);
    // The slit 24 wide (x 1040..1064) from room B: the player (32 wide) stays in B.
    let (path, cfg) = walk_in_sectors(DVec3::new(1052.0, 400.0, 64.0), 90.0, forward(), 2.0);
    let end = path.last().unwrap().position;
    assert!(end.y <= 512.0 - cfg.half_width + 0.1, "squeezed through the 24-unit slit: {end}");
    // The opening 40 high (y 864..928) from room C: the player (56 high) stays in C.
    let (path, cfg) = walk_in_sectors(DVec3::new(400.0, 896.0, 0.0), 0.0, forward(), 2.0);
    let end = path.last().unwrap().position;
    assert!(end.x <= 512.0 - cfg.half_width + 0.1, "walked through a 40-unit opening: {end}");
    // ...but crouched (36 high) it fits.
    let crouch = MoveInput { down: true, ..forward() };
    let (path, _) = walk_in_sectors(DVec3::new(400.0, 896.0, 0.0), 0.0, crouch, 3.0);
    assert!(path.last().unwrap().position.x > 530.0, "could not crawl through: {}", path.last().unwrap().position);
}

#[test]
fn falling_lands_on_the_floor() {
    let (path, _) = walk_in_sectors(DVec3::new(256.0, 256.0, 100.0), 0.0, MoveInput::default(), 2.0);
    let end = path.last().unwrap();
    assert!(end.on_ground && end.position.z.abs() < FLOOR_EPS, "did not land: {}", end.position);
    assert!(path.iter().all(|p| p.position.z >= -1e-6), "fell through the floor");
}

#[test]
fn bsp_traces_agree_and_players_stay_inside_on_the_shared_quake_maps() {
    let Some(maps) = super::brushmaps::shared_maps() else {
        println!("shared Quake maps: SKIPPED (0 maps checked)");
        return;
    };
    let opts = sightline::compile::CompileOptions {
        vis: sightline::vis::VisMode::None,
        light: sightline::compile::light::LightOptions::NONE,
        ..Default::default()
    };
    for (k, path) in maps.iter().enumerate() {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let (level, _) = crate::helpers::compile_file(path, &opts).unwrap_or_else(|e| panic!("{name}: {e}"));
        let len = (level.bounds.size().length() * 0.25).max(600.0);
        check_agreement_len(&level, &name, 10_000, 300 + k as u64, len);
        // Random movement: the big open maps too (q1_mountain's terrain, lqdm13's sky).
        escape_test(&level, &name, 100_000, 400 + k as u64);
    }
    println!("checked {} shared Quake maps", maps.len());
}
