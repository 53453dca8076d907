//! Level of detail (the core so far): chains of strictly fewer triangles, stored deviations that
//! bound a denser independent measurement, selection monotone in distance with hysteresis at a
//! threshold, and bad OBJ files refused with the file and line.

use std::path::Path;

use sightline::glam::Vec3;
use sightline::lod::{assets, build_chain, deviation, obj, select, ChainOptions, Mesh, Surface};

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

#[path = "../../maps/gen3d.rs"]
#[allow(dead_code)]
mod gen3d;

#[test]
fn the_showcase_draws_fewer_triangles_as_tau_grows_and_full_detail_at_tau_zero() {
    use sightline::render::cameras::CameraPath;
    use sightline::render::{Framebuffer, RenderOptions, Renderer, Scene};
    let root = super::helpers::root();
    let committed = std::fs::read_to_string(root.join("maps/paths/lod-showcase.ron")).unwrap();
    assert_eq!(committed, gen3d::path_to_ron(&gen3d::lod_showcase_path(), "the camera path of lod-showcase.ron"));
    let (level, report) = super::helpers::compile(&root.join("maps/lod-showcase.ron"));
    assert_eq!(level.props.len(), 26, "16 columns, the terrain, 5 rocks, 4 spheres");
    assert_eq!(level.meshes.len(), 4, "one chain per model");
    assert!(report.stages_ms.contains_key("lod"));
    let cams = CameraPath::parse(&committed).unwrap().cameras();
    let scene = Scene::new(level);
    let (w, h) = (320, 200);
    let mut full = Framebuffer::new(w, h);
    let mut fb = Framebuffer::new(w, h);
    let mut last_tris = u64::MAX;
    for tau in [0.0f32, 1.0, 4.0] {
        let (mut r0, mut r) = (Renderer::new(), Renderer::new());
        let (mut tris, mut err) = (0u64, 0.0f64);
        for cam in &cams {
            r0.render(&scene, cam, &RenderOptions { lod_tau: 0.0, ..RenderOptions::default() }, &mut full);
            let s = r.render(&scene, cam, &RenderOptions { lod_tau: tau, ..RenderOptions::default() }, &mut fb);
            tris += s.triangles_submitted;
            err += full.color.iter().zip(&fb.color).filter(|(a, b)| a != b).count() as f64 / (w * h) as f64;
        }
        if tau == 0.0 {
            assert_eq!(err, 0.0, "tau 0 must be full detail");
        }
        assert!(tris < last_tris || tau == 0.0, "tau {tau}: {tris} triangles, not fewer than {last_tris}");
        println!(
            "tau {tau}: {tris} triangles submitted over {} frames, mean pixel error vs full detail {:.3} %",
            cams.len(),
            err / cams.len() as f64 * 100.0
        );
        last_tris = tris;
    }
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
        let e = sightline::compile::compile_file(&p, &Default::default()).unwrap_err().to_string();
        assert!(e.contains("(prop)") && e.contains(want), "{model}: {e}");
    }
}
