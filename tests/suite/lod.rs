//! Level of detail (the core so far): chains of strictly fewer triangles, stored deviations that
//! bound a denser independent measurement, selection monotone in distance with hysteresis at a
//! threshold, and bad OBJ files refused with the file and line.

use std::path::Path;

use sightline::glam::Vec3;
use sightline::lod::{assets, build_chain, deviation, obj, select, ChainOptions, Mesh, Surface};
use sightline::render::PropShading;

use super::helpers::scratch;

fn assets() -> Vec<(&'static str, Mesh)> {
    vec![
        ("sphere", assets::sphere(32.0, 48, 64)),
        ("column", assets::fluted_column(16.0, 160.0, 20, 40, 120)),
        ("rock", assets::rock(64.0, 160, 160, 7)),
        ("terrain", assets::terrain(96, 2048.0, 96.0)),
    ]
}

#[test]
fn chains_shrink_strictly_and_their_stored_deviation_bounds_a_denser_measurement() {
    for (name, mesh) in assets() {
        let chain = build_chain(&mesh, &ChainOptions::default());
        assert!(chain.levels.len() >= 4, "{name}: only {} levels", chain.levels.len());
        assert_eq!(chain.levels[0].triangles(), mesh.triangles());
        assert_eq!(chain.levels[0].deviation, 0.0);
        for w in chain.levels.windows(2) {
            assert!(w[1].triangles() < w[0].triangles(), "{name}: triangle counts do not strictly decrease");
            assert!(w[1].deviation >= w[0].deviation, "{name}: deviation shrinks as the level coarsens");
        }
        let full = Surface::new(&mesh);
        let mut line = format!("{name}:");
        for (k, level) in chain.levels.iter().enumerate().skip(1) {
            let m = chain.level_mesh(k);
            // An independent sampling (more points than the build's, another seed).
            let (measured, _) = deviation(&full, &Surface::new(&m), 40_000, 1234 + k as u64);
            assert!(
                measured <= level.deviation,
                "{name} level {k}: measured deviation {measured} exceeds the stored {}",
                level.deviation
            );
            line += &format!(" {}t/{:.3}", level.triangles(), level.deviation);
        }
        println!("{line}");
    }
}

#[test]
fn selection_is_monotone_in_distance_and_does_not_flicker_at_a_threshold() {
    let chain = build_chain(&assets::rock(64.0, 160, 160, 7), &ChainOptions::default());
    let focal = 480.0; // 960 pixels wide, 90° field of view
    let mut last = 0;
    let mut switch_at = None;
    for step in 0..400 {
        let d = 10.0 * 1.03f32.powi(step);
        let k = select(&chain, 1.0, d, focal, 1.0, None);
        assert!(k >= last, "level {k} at distance {d} is finer than {last} nearer");
        if k > last && switch_at.is_none() && last == 0 {
            switch_at = Some(d);
        }
        last = k;
    }
    assert_eq!(last, chain.levels.len() - 1, "far away the coarsest level is chosen");
    // Hover around the first switch: distance wobbling by ±2 % changes the level at most once.
    let d0 = switch_at.expect("a switch happened");
    let mut prev = select(&chain, 1.0, d0 * 0.97, focal, 1.0, None);
    let mut changes = 0;
    for i in 0..200 {
        let d = d0 * (1.0 + 0.02 * (i as f32 * 0.7).sin());
        let k = select(&chain, 1.0, d, focal, 1.0, Some(prev));
        changes += usize::from(k != prev);
        prev = k;
    }
    assert!(changes <= 1, "the level flickered {changes} times hovering at a threshold");
    // And the hysteresis never keeps a level too coarse for τ.
    for d in [d0 * 0.5, d0, d0 * 2.0] {
        let k = select(&chain, 1.0, d, focal, 1.0, Some(chain.levels.len() - 1));
        assert!(sightline::lod::projected_error(chain.levels[k].deviation, 1.0, d, focal) <= 1.0);
    }
}

#[test]
fn bad_obj_files_name_the_file_and_line() {
    let dir = scratch("obj");
    let missing = dir.join("missing.obj");
    let e = obj::load(&missing).unwrap_err().to_string();
    assert!(e.contains("missing.obj") && e.contains("cannot read"), "{e}");
    let cases = [
        ("bad-index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", ":4:", "out of range"),
        ("nan.obj", "v 0 0 0\nv nan 0 0\n", ":2:", "not finite"),
        ("word.obj", "v 0 0 0\nv 1 zero 0\n", ":2:", "not a number"),
        ("short-face.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n", ":3:", "at least 3"),
        ("no-faces.obj", "v 0 0 0\n", "no-faces.obj", "no faces"),
    ];
    for (file, text, at, what) in cases {
        let p = dir.join(file);
        std::fs::write(&p, text).unwrap();
        let e = obj::load(&p).unwrap_err().to_string();
        assert!(e.contains(file) && e.contains(at) && e.contains(what), "{file}: {e}");
    }
    // A good file reads back what was written, fanning polygons into triangles.
    let p = dir.join("quad.obj");
    std::fs::write(&p, "# a quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1 -1/1\n").unwrap();
    let m = obj::load(&p).unwrap();
    assert_eq!(m.triangles(), 2);
    assert_eq!(m.positions[2], Vec3::new(1.0, 1.0, 0.0));
    let again = obj::parse(&obj::to_obj(&m, "round trip"), Path::new("x.obj")).unwrap();
    assert_eq!(again, m);
}

use sightline_mapgen::gen3d;

/// The LOD issue's targets that do not depend on timing, at the benchmark's size along the
/// showcase path (frame times are the benchmark's, `cargo bench --bench lod`): at τ = 1 no frame
/// shows another surface or a visibly different colour on more than 0.5 % of its pixels, props
/// draw at least 5× fewer triangles than at full detail, and no single level switch changes more
/// than 0.1 % of the pixels. τ = 0 is full detail exactly; more τ, fewer triangles.
#[test]
fn the_showcase_meets_the_lod_targets_along_its_path() {
    use sightline::render::cameras::CameraPath;
    use sightline::render::Scene;
    let root = super::helpers::root();
    let committed = std::fs::read_to_string(root.join("maps/paths/lod-showcase.ron")).unwrap();
    assert_eq!(committed, gen3d::path_to_ron(&gen3d::lod_showcase_path(), "the camera path of lod-showcase.ron"));
    let (level, report) = super::helpers::compile(&root.join("maps/lod-showcase.ron"));
    let chains = |n: usize| level.meshes.iter().filter(|m| m.levels[0].triangles() == n).count();
    assert_eq!(chains(51_200), 1, "one chain per model: the rock");
    assert_eq!(
        level.props.len(),
        16 + 6 + 4 + 64 + 14 + 2,
        "columns, rocks, spheres, terrain tiles, arches, vault and pipe"
    );
    assert!(report.stages_ms.contains_key("lod"));
    let cams = CameraPath::parse(&committed).unwrap().cameras();
    assert!(level.light_grid.is_some(), "the showcase is lit: its props by the light grid");
    // The LOD targets were set with props lit by the fixed directional light (normals alone):
    // held there, with the light grid left out.
    let fixed = Scene::new(sightline::level::Level { light_grid: None, ..level.clone() });
    let m = measure_path(&fixed, &cams, PropShading::Gouraud, true);
    assert!(m.worst_cov <= 0.005, "a frame shows another surface on {:.3} % of its pixels", m.worst_cov * 100.0);
    assert!(m.worst_col <= 0.005, "a frame differs in colour on {:.3} % of its pixels", m.worst_col * 100.0);
    assert!(
        m.drawn[1] * 5 <= m.drawn[0],
        "τ 1 draws {} triangles, full detail {}: not 5× fewer",
        m.drawn[1],
        m.drawn[0]
    );
    assert!(m.switches > 20, "only {} level switches along a path from near to far", m.switches);
    assert!(m.worst_pop <= 0.001, "a level switch changed {:.3} % of the pixels", m.worst_pop * 100.0);
    assert!(m.drawn[2] < m.drawn[1] && m.submitted[2] < m.submitted[1], "τ 4 does not draw fewer triangles than τ 1");
    // Lit by the level's light grid, in each shading. Selection does not know the light (it
    // bounds shape and normals): light that varies across a coarse triangle (a shadow's edge on
    // the terrain, a lamp near a column) is what the colour error measures; docs/lod.md gives
    // these numbers (worst colour 9.4 % flat, 6.6 % Gouraud, 6.2 % Phong; worst switch 2.3 %,
    // 0.92 %, 0.47 %), and these bounds hold them with a margin.
    let fixed_drawn = m.drawn[1];
    let lit = Scene::new(level);
    for (shading, colour_bound, pop_bound) in
        [(PropShading::Flat, 0.12, 0.03), (PropShading::Gouraud, 0.08, 0.012), (PropShading::Phong, 0.08, 0.008)]
    {
        let m = measure_path(&lit, &cams, shading, false);
        assert!(m.worst_cov <= 0.005, "{}: coverage error {:.3} %", shading.name(), m.worst_cov * 100.0);
        assert_eq!(m.drawn[0], fixed_drawn, "{}: selection changed with the light", shading.name());
        assert!(
            m.worst_col <= colour_bound && m.worst_pop <= pop_bound,
            "{}: worst colour error {:.3} % (bound {:.1} %), worst switch {:.3} % (bound {:.1} %)",
            shading.name(),
            m.worst_col * 100.0,
            colour_bound * 100.0,
            m.worst_pop * 100.0,
            pop_bound * 100.0
        );
    }
}

struct PathMeasures {
    drawn: [u64; 3],
    submitted: [u64; 3],
    worst_cov: f64,
    worst_col: f64,
    worst_pop: f64,
    switches: usize,
}

/// The showcase's path at τ 1, and with `all_taus` also at τ 0 (which must be full detail) and
/// 4, props shaded by `shading`: τ 1's worst errors against full detail and its switches.
fn measure_path(
    scene: &sightline::render::Scene,
    cams: &[sightline::render::Camera],
    shading: PropShading,
    all_taus: bool,
) -> PathMeasures {
    use sightline::render::lod_path::{shaded_options, LodRun};
    use sightline::render::{Framebuffer, Renderer};
    let (w, h) = (640, 400);
    let mut full = Framebuffer::new(w, h);
    let mut r0 = Renderer::new();
    let taus: &[f32] = if all_taus { &[0.0, 1.0, 4.0] } else { &[1.0] };
    let mut runs: Vec<LodRun> = taus.iter().map(|&t| LodRun::shaded(t, shading, w, h)).collect();
    let mut m =
        PathMeasures { drawn: [0; 3], submitted: [0; 3], worst_cov: 0.0, worst_col: 0.0, worst_pop: 0.0, switches: 0 };
    for cam in cams {
        r0.render(scene, cam, &shaded_options(0.0, shading), &mut full);
        for (k, run) in runs.iter_mut().enumerate() {
            let f = run.frame(scene, cam, &full, 1);
            m.drawn[k] += f.stats.triangles_drawn;
            m.submitted[k] += f.stats.triangles_submitted;
            if run.tau == 0.0 {
                assert_eq!(f.error.exact, 0.0, "τ 0 must be full detail");
                assert!(f.switches.is_empty());
            }
            if run.tau == 1.0 {
                m.worst_cov = m.worst_cov.max(f.error.coverage);
                m.worst_col = m.worst_col.max(f.error.colour);
                m.switches += f.switches.len();
                for (_, d) in &f.switches {
                    m.worst_pop = m.worst_pop.max(d.coverage).max(d.colour);
                }
            }
        }
    }
    let k1 = taus.iter().position(|&t| t == 1.0).unwrap_or(0);
    println!(
        "{} τ 1 along {} frames: worst coverage error {:.3} %, worst colour error {:.3} %, {} triangles drawn \
         ({} submitted), {} switches, worst {:.3} %",
        shading.name(),
        cams.len(),
        m.worst_cov * 100.0,
        m.worst_col * 100.0,
        m.drawn[k1],
        m.submitted[k1],
        m.switches,
        m.worst_pop * 100.0
    );
    m
}

#[test]
fn a_prop_with_a_missing_or_bad_model_is_refused_with_the_entity_and_file() {
    let dir = scratch("props");
    // The box room with a prop added.
    let room = std::fs::read_to_string(super::helpers::root().join("maps/box.ron")).unwrap();
    let map = |model: &str| {
        room.replacen(
            "entities: [",
            &format!("entities: [\n        Entity(classname: \"prop\", origin: (256, 192, 0), keys: {{\"model\": \"{model}\"}}),"),
            1,
        )
    };
    std::fs::write(dir.join("bad.obj"), "v 0 0 0\nv 1 0 0\nf 1 2 3\n").unwrap();
    for (model, want) in
        [("nothere.obj", "nothere.obj: cannot read"), ("bad.obj", "bad.obj:3: vertex index 3 is out of range")]
    {
        let p = dir.join("m.ron");
        std::fs::write(&p, map(model)).unwrap();
        let e = crate::helpers::compile_file(&p, &Default::default()).unwrap_err().to_string();
        assert!(e.contains("(prop)") && e.contains(want), "{model}: {e}");
        assert!(e.contains("m.ron:") && e.contains("entities[0]"), "{model}: no line or element in {e}");
    }
}

/// Height of the first front (upward) triangle of `tris` over `(x, y)`.
fn height_over(tris: &[[Vec3; 3]], x: f32, y: f32) -> Option<f32> {
    tris.iter().find_map(|&[a, b, c]| {
        let det = (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
        if det <= 0.0 {
            return None;
        }
        let u = ((x - a.x) * (c.y - a.y) - (c.x - a.x) * (y - a.y)) / det;
        let v = ((b.x - a.x) * (y - a.y) - (x - a.x) * (b.y - a.y)) / det;
        (u >= -1e-5 && v >= -1e-5 && u + v <= 1.0 + 1e-5).then_some(a.z + u * (b.z - a.z) + v * (c.z - a.z))
    })
}

/// Where a ray first meets a triangle from its front (the renderer culls back faces).
fn first_front_hit(tris: &[[Vec3; 3]], o: Vec3, d: Vec3) -> Option<f32> {
    let mut best: Option<f32> = None;
    for &[a, b, c] in tris {
        let (e1, e2) = (b - a, c - a);
        if e1.cross(e2).dot(d) >= 0.0 {
            continue;
        }
        let p = d.cross(e2);
        let det = e1.dot(p);
        let t0 = o - a;
        let u = t0.dot(p) / det;
        let q = t0.cross(e1);
        let v = d.dot(q) / det;
        let t = e2.dot(q) / det;
        if u >= -1e-4 && v >= -1e-4 && u + v <= 1.0 + 1e-4 && t > 0.0 && best.is_none_or(|b| t < b) {
            best = Some(t);
        }
    }
    best
}

#[test]
fn terrain_tiles_store_their_exact_deviation_and_skirts_close_every_crack() {
    use sightline::lod::terrain::{tiles, Heightfield};
    let (n, tile) = (64usize, 16usize);
    let hf = Heightfield::hills(n, 1024.0, 80.0);
    let chains = tiles(&hf, tile, None).unwrap();
    assert_eq!(chains.len(), (n / tile) * (n / tile));
    let tops = (tile + 1) * (tile + 1);
    let triangles = |chain: &sightline::lod::LodChain, k: usize, skirts: bool| -> Vec<[Vec3; 3]> {
        chain.levels[k]
            .indices
            .chunks_exact(3)
            .filter(|t| skirts || t.iter().all(|&i| (i as usize) < tops))
            .map(|t| [t[0], t[1], t[2]].map(|i| chain.positions[i as usize]))
            .collect()
    };
    let full: Vec<[Vec3; 3]> = {
        let m = hf.mesh();
        (0..m.triangles()).map(|t| m.triangle(t)).collect()
    };
    let mut rng = sightline::rng::Rng::new(42);
    for (ti, chain) in chains.iter().enumerate() {
        assert_eq!(chain.levels.len(), 5, "steps 1, 2, 4, 8, 16");
        for w in chain.levels.windows(2) {
            assert!(w[1].triangles() < w[0].triangles() && w[1].deviation >= w[0].deviation);
        }
        let (x0, y0) = ((ti % (n / tile) * tile) as f32 * hf.spacing, (ti / (n / tile) * tile) as f32 * hf.spacing);
        let span = tile as f32 * hf.spacing;
        for k in 1..chain.levels.len() {
            let level = triangles(chain, k, false);
            let mut worst = 0.0f32;
            for _ in 0..400 {
                let (x, y) = (x0 + rng.unit() as f32 * span, y0 + rng.unit() as f32 * span);
                let (a, b) = (height_over(&level, x, y).unwrap(), height_over(&full, x, y).unwrap());
                worst = worst.max((a - b).abs());
            }
            let stored = chain.levels[k].deviation;
            assert!(worst <= stored + 1e-3, "tile {ti} level {k}: height off by {worst}, stored {stored}");
        }
    }
    // Every tile at a random level: rays from above (grazing ones too) aimed at points on the
    // seams must meet the terrain's front; without the skirts some slip through the cracks (the check has teeth).
    let per = n / tile;
    let pick: Vec<usize> = (0..chains.len()).map(|_| (rng.unit() * 5.0) as usize % 5).collect();
    let soup = |skirts: bool| -> Vec<[Vec3; 3]> {
        chains.iter().zip(&pick).flat_map(|(c, &k)| triangles(c, k, skirts)).collect()
    };
    let (with, without) = (soup(true), soup(false));
    let (mut missed_with, mut missed_without) = (0, 0);
    let rays = 3000;
    for r in 0..rays {
        let seam = (1 + r % (per - 1)) as f32 * tile as f32 * hf.spacing;
        let along = (rng.unit() as f32 * 0.96 + 0.02) * n as f32 * hf.spacing;
        let (x, y) = if r % 2 == 0 { (seam, along) } else { (along, seam) };
        // Aim between the two tiles' edges there: inside the crack, if there is one.
        let tile_of = |x: f32, y: f32| {
            let t = tile as f32 * hf.spacing;
            ((y / t) as usize).min(per - 1) * per + ((x / t) as usize).min(per - 1)
        };
        let (a, b) = if r % 2 == 0 {
            (tile_of(x - 1.0, y), tile_of(x + 1.0, y))
        } else {
            (tile_of(x, y - 1.0), tile_of(x, y + 1.0))
        };
        let edge = |t: usize| height_over(&triangles(&chains[t], pick[t], false), x, y).unwrap();
        let target = Vec3::new(x, y, (edge(a) + edge(b)) * 0.5);
        // From above every hill, inside the terrain's square.
        let size = n as f32 * hf.spacing;
        let o = Vec3::new(rng.unit() as f32 * size, rng.unit() as f32 * size, 150.0 + rng.unit() as f32 * 100.0);
        let reach = (target - o).length();
        let d = (target - o) / reach;
        // Something must be met before the ray reaches the target (a little past it: rounding).
        let blocked = |soup: &[[Vec3; 3]]| first_front_hit(soup, o, d).is_some_and(|t| t <= reach + 1e-2);
        missed_with += usize::from(!blocked(&with));
        missed_without += usize::from(!blocked(&without));
    }
    println!("seam rays: {missed_with} of {rays} miss with skirts, {missed_without} without");
    assert_eq!(missed_with, 0, "rays slip through a crack between tiles despite the skirts");
    assert!(missed_without > 0, "no crack without skirts: the check cannot fail");
}

#[test]
fn patches_tessellate_watertight_and_their_stored_deviation_bounds_a_denser_measurement() {
    use sightline::glam::DVec3;
    use sightline::lod::patch::{chain, Grid, SEGMENTS};
    // Two pieces side by side (5 × 3 control points), a saddle-ish surface.
    let points: Vec<DVec3> = (0..3)
        .flat_map(|r| {
            (0..5).map(move |c| DVec3::new(c as f64 * 64.0, r as f64 * 64.0, ((c * 37 + r * 53) % 7) as f64 * 24.0))
        })
        .collect();
    let grid = Grid { width: 5, height: 3, points: &points };
    // The corners are interpolated; the shared edge is the same from both pieces.
    assert!((grid.eval(0, 0, 0.0, 0.0).0 - points[0]).length() < 1e-9);
    assert!((grid.eval(1, 0, 1.0, 1.0).0 - points[14]).length() < 1e-9);
    for i in 0..=10 {
        let v = f64::from(i) / 10.0;
        assert!((grid.eval(0, 0, 1.0, v).0 - grid.eval(1, 0, 0.0, v).0).length() < 1e-9);
    }
    let c = chain(&grid, 8_000);
    assert_eq!(c.levels.len(), SEGMENTS.len());
    for w in c.levels.windows(2) {
        assert!(w[1].triangles() < w[0].triangles() && w[1].deviation >= w[0].deviation);
    }
    // Against level 0's front side, denser and with another seed.
    let front = |k: usize| {
        let l = &c.levels[k];
        Mesh { positions: c.positions.clone(), indices: l.indices[..l.indices.len() / 2].to_vec() }
    };
    let full = front(0);
    let full_s = Surface::new(&full);
    for k in 1..c.levels.len() {
        let m = front(k);
        let (measured, _) = deviation(&full_s, &Surface::new(&m), 40_000, 77 + k as u64);
        assert!(measured <= c.levels[k].deviation, "level {k}: measured {measured} > stored {}", c.levels[k].deviation);
    }
    // Both sides: every triangle has its reverse on vertices with the opposite normal.
    let l0 = &c.levels[0].indices;
    let half = l0.len() / 2;
    for (f, b) in l0[..half].chunks_exact(3).zip(l0[half..].chunks_exact(3)) {
        assert_eq!(c.positions[f[0] as usize], c.positions[b[0] as usize]);
        assert_eq!(c.positions[f[1] as usize], c.positions[b[2] as usize]);
        assert_eq!(c.normals[f[0] as usize], -c.normals[b[0] as usize]);
    }
}

#[test]
fn bad_patches_and_terrain_are_refused_with_their_location() {
    let dir = scratch("patches");
    let room = std::fs::read_to_string(super::helpers::root().join("maps/box.ron")).unwrap();
    let with = |extra: &str, entity: &str| {
        let m = room.replacen("entities: [", &format!("entities: [\n        {entity}"), 1);
        m.replacen("brushes: [", &format!("patches: [\n        {extra}\n    ],\n    brushes: ["), 1)
    };
    let p = |w: usize, h: usize, n: usize| {
        let pts: Vec<String> = (0..n).map(|i| format!("({}, 100, 50)", 100 + i)).collect();
        format!("Patch(width: {w}, height: {h}, points: [{}]),", pts.join(", "))
    };
    let cases = [
        (with(&p(4, 3, 12), ""), "patches[0]: syntax error: a patch is 4x3 control points"),
        (with(&p(3, 3, 8), ""), "patches[0]: syntax error: a 3x3 patch needs 9 control points, it has 8"),
        (with(&p(3, 3, 9).replace("(100, 100, 50)", "(1e12, 100, 50)"), ""), "patches[0]: coordinate 1000000000000"),
        (with("", "Entity(classname: \"terrain\", origin: (32, 32, 8), keys: {\"heightmap\": \"gen:hills:40\", \"tile\": \"16\"}),"), "(terrain): tile size 16"),
        (with("", "Entity(classname: \"terrain\", origin: (32, 32, 8), keys: {\"heightmap\": \"nothere.png\"}),"), "nothere.png"),
        (with("", "Entity(classname: \"terrain\", origin: (32, 32, 8), keys: {\"heightmap\": \"wide.png\", \"tile\": \"4\"}),"), "wide.png: heightmap is 9x5"),
    ];
    image::ImageBuffer::<image::Luma<u16>, _>::from_fn(9, 5, |x, y| image::Luma([(x * 1000 + y * 300) as u16]))
        .save(dir.join("wide.png"))
        .unwrap();
    for (text, want) in &cases {
        let path = dir.join("m.ron");
        std::fs::write(&path, text).unwrap();
        let e = crate::helpers::compile_file(&path, &Default::default()).unwrap_err().to_string();
        assert!(e.contains(want), "expected {want:?} in {e:?}");
        // The patch's or the entity's line in the map.
        assert!(
            e.split("m.ron:").nth(1).is_some_and(|t| t.starts_with(|c: char| c.is_ascii_digit())),
            "no line in {e:?}"
        );
    }
    // A good 17 × 17 16-bit heightmap in tiles of 8: 4 tiles, the highest white at `height`.
    image::ImageBuffer::<image::Luma<u16>, _>::from_fn(17, 17, |x, y| image::Luma([((x * y) * 200) as u16]))
        .save(dir.join("hill.png"))
        .unwrap();
    let good = with(
        &p(3, 3, 9),
        "Entity(classname: \"terrain\", origin: (32, 32, 0), keys: {\"heightmap\": \"hill.png\", \"size\": \"256\", \"height\": \"65.535\", \"tile\": \"8\"}),",
    );
    let path = dir.join("good.ron");
    std::fs::write(&path, good).unwrap();
    let (level, _) = crate::helpers::compile_file(&path, &Default::default()).unwrap();
    assert_eq!(level.props.len(), 4 + 1, "four tiles and the patch");
    let top = level.meshes.iter().take(4).flat_map(|m| m.positions.iter()).map(|p| p.z).fold(0.0f32, f32::max);
    assert!((top - 16.0 * 16.0 * 200.0 / 1000.0).abs() < 1e-3, "highest point {top}");
    // The PROP section reads back as written, and a cut anywhere is refused without a panic.
    let bytes = sightline::level::io::to_bytes(&level);
    let back = sightline::level::io::from_bytes(&bytes).unwrap();
    assert_eq!(back.meshes, level.meshes);
    assert_eq!(back.props, level.props);
    let mut rng = sightline::rng::Rng::new(5);
    for _ in 0..300 {
        let cut = (rng.unit() * bytes.len() as f64) as usize;
        assert!(sightline::level::io::from_bytes(&bytes[..cut]).is_err(), "a level cut to {cut} bytes loaded");
    }
}

/// Props live in the leaves they touch: on a real map with a PVS (Quake's E1M1, the fast PVS),
/// spheres placed in random open leaves are culled by the camera cluster's PVS on some frames,
/// and every frame is pixel-identical with and without that culling (it only drops props no
/// ray can see).
#[test]
fn props_are_culled_by_the_pvs_of_the_leaves_they_touch_without_changing_a_pixel() {
    use sightline::glam::DVec3;
    use sightline::render::cameras::{random_cameras, OpenLeaves};
    use sightline::render::{Cull, Framebuffer, Method, RenderOptions, Renderer, Scene};
    use sightline::source::Source;
    let Some(maps) = super::brushmaps::shared_maps() else { return };
    let path = maps.iter().find(|p| p.ends_with("id_e1m1.map")).expect("id_e1m1.map");
    let (source, warnings) = sightline::source::load(path, None, &Default::default()).unwrap();
    let opts = sightline::compile::CompileOptions::default();
    let (plain, _) = sightline::compile::compile(&source, path, &opts, warnings.clone()).unwrap();
    let Source::Map3D(mut map) = source else { panic!("not a brush map") };
    let open = OpenLeaves::new(&plain);
    let mut rng = sightline::rng::Rng::new(11);
    let mut placed = 0;
    while placed < 40 {
        let leaf = open.pick(&mut rng);
        let b = &plain.leaves[leaf as usize].bounds;
        let c = (b.min + b.max) * 0.5;
        if plain.point_leaf(c) != leaf {
            continue;
        }
        map.entities.push(sightline::source::map3d::Entity {
            classname: "prop".into(),
            origin: Some(c - DVec3::new(0.0, 0.0, 8.0)),
            keys: [("model".to_string(), "gen:sphere".to_string()), ("scale".to_string(), "0.25".to_string())]
                .into_iter()
                .collect(),
            ..Default::default()
        });
        placed += 1;
    }
    let (level, _) = sightline::compile::compile(&Source::Map3D(map), path, &opts, warnings).unwrap();
    assert_eq!(level.props.len(), 40);
    assert!(level.props.iter().all(|p| p.cluster_count > 0), "a prop in open space has no cluster");
    let scene = Scene::new(level);
    let cams = random_cameras(&scene.level, 60, 3);
    let (mut a, mut b) = (Framebuffer::new(320, 200), Framebuffer::new(320, 200));
    let mut r = Renderer::new();
    let (mut culled, mut drawn) = (0, 0);
    for (i, cam) in cams.iter().enumerate() {
        let with = RenderOptions {
            method: Method::FrontToBack,
            cull: Cull::ALL,
            write_ids: true,
            prop_ids: true,
            lod_tau: 0.0,
            ..RenderOptions::default()
        };
        let s = r.render(&scene, cam, &with, &mut a);
        r.render(&scene, cam, &RenderOptions { cull: Cull { pvs: false, ..Cull::ALL }, ..with }, &mut b);
        culled += s.props_culled_pvs;
        drawn += s.props_drawn;
        let d = a.diff(&b);
        assert_eq!((d.coverage, d.exact), (0.0, 0.0), "camera {i}: PVS culling of props changed the frame");
    }
    println!("{} cameras: {culled} props culled by the PVS, {drawn} drawn", cams.len());
    assert!(culled > 0, "the PVS never culled a prop: the check cannot fail");
}
