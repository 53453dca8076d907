//! The exact methods against each other and against the ray-cast reference, over seeded random
//! cameras in every map: z-buffer and front-to-back give identical images, front-to-back writes
//! each covered pixel exactly once, and both match the ray cast except documented ties.

use sightline::render::cameras::random_cameras;
use sightline::render::{Cull, Framebuffer, Method, RenderOptions, Renderer, Scene};

use super::helpers::{compile, map_files};

const CAMERAS: usize = 50;

fn options(method: Method, count_writes: bool) -> RenderOptions {
    RenderOptions { method, count_writes, ..RenderOptions::default() }
}

#[test]
fn zbuffer_and_front_to_back_are_identical_and_front_to_back_writes_once() {
    let (w, h) = (320, 200);
    let mut frames = 0;
    let mut objects_drawn = 0;
    for (k, path) in map_files().into_iter().enumerate() {
        let name = path.display().to_string();
        let (level, _) = compile(&path);
        let cams = random_cameras(&level, CAMERAS, 1000 + k as u64);
        assert_eq!(cams.len(), CAMERAS, "{name}: could not place {CAMERAS} cameras");
        let scene = Scene::new(level);
        let mut r = Renderer::new();
        let (mut zb, mut fb) = (Framebuffer::new(w, h), Framebuffer::new(w, h));
        for (c, cam) in cams.iter().enumerate() {
            // The reference: the z-buffer with no culling but back-face culling (faces are
            // one-sided; without it a liquid surface's two back-to-back faces z-fight). Every
            // exact method with every culling stage on (frustum, PVS, portals) must match it.
            let zs = r.render(
                &scene,
                cam,
                &RenderOptions { cull: Cull::BACKFACE_ONLY, lod_tau: -1.0, ..options(Method::ZBuffer, false) },
                &mut zb,
            );
            // Objects (things as boxes) merge through every method's depth buffer alike.
            let with_objects = |m| RenderOptions { objects: true, cull: Cull::ALL, ..options(m, false) };
            let mut ob = Framebuffer::new(w, h);
            let os = r.render(&scene, cam, &with_objects(Method::ZBuffer), &mut ob);
            for m in [Method::FrontToBack, Method::BspPainter] {
                r.render(&scene, cam, &with_objects(m), &mut fb);
                let diff = ob.color.iter().zip(&fb.color).filter(|(a, b)| a != b).count();
                assert_eq!(
                    diff,
                    0,
                    "{name} camera {c}: with objects, {} differs from zbuffer in {diff} pixels",
                    m.name()
                );
            }
            objects_drawn += os.objects_drawn;
            for m in [Method::BspPainter, Method::ZBuffer] {
                r.render(&scene, cam, &RenderOptions { cull: Cull::ALL, ..options(m, false) }, &mut fb);
                let diff = zb.ids.iter().zip(&fb.ids).filter(|(a, b)| a != b).count();
                assert_eq!(
                    diff,
                    0,
                    "{name} camera {c} {cam:?}: {} with all culling sees other faces at {diff} pixels",
                    m.name()
                );
            }
            let fs = r.render(
                &scene,
                cam,
                // Props off here: they are drawn over the world through the depth buffer, so
                // their pixels are written twice by design.
                &RenderOptions { cull: Cull::ALL, lod_tau: -1.0, ..options(Method::FrontToBack, true) },
                &mut fb,
            );
            let diff = zb.color.iter().zip(&fb.color).filter(|(a, b)| a != b).count();
            assert_eq!(diff, 0, "{name} camera {c} {cam:?}: {diff} pixels differ between zbuffer and front-to-back");
            assert!(zb.ids == fb.ids, "{name} camera {c}: visible faces differ");
            for (i, (&wr, &id)) in fb.writes.iter().zip(&fb.ids).enumerate() {
                assert_eq!(wr, u16::from(id != 0), "{name} camera {c}: pixel {i} written {wr} times");
            }
            assert!(
                fs.pixels_covered > (w * h) as u64 * 9 / 10,
                "{name} camera {c}: only {} pixels covered",
                fs.pixels_covered
            );
            assert_eq!(zs.pixels_covered, fs.pixels_covered);
            frames += 1;
        }
    }
    println!("checked {frames} frames ({objects_drawn} objects drawn)");
    assert!(objects_drawn > 0, "no camera saw an object: the object check tested nothing");
}

#[test]
fn rasterizers_match_the_ray_cast_reference() {
    // Ties: a pixel centre within rounding of an edge may go to either face. Allowed: 0.01%.
    let (w, h) = (160, 100);
    let mut frames = 0;
    let mut worst = 0usize;
    for (k, path) in map_files().into_iter().enumerate() {
        let name = path.display().to_string();
        let (level, _) = compile(&path);
        let cams = random_cameras(&level, 20, 2000 + k as u64);
        let scene = Scene::new(level);
        let mut r = Renderer::new();
        let (mut rc, mut fb) = (Framebuffer::new(w, h), Framebuffer::new(w, h));
        for (c, cam) in cams.iter().enumerate() {
            r.render(&scene, cam, &options(Method::Raycast, false), &mut rc);
            r.render(&scene, cam, &options(Method::FrontToBack, false), &mut fb);
            let diff = rc.ids.iter().zip(&fb.ids).filter(|(a, b)| a != b).count();
            worst = worst.max(diff);
            assert!(diff * 10_000 <= w * h, "{name} camera {c} {cam:?}: {diff} pixels differ from the ray cast");
            frames += 1;
        }
    }
    println!("checked {frames} frames against the ray cast; worst frame: {worst} differing pixels");
}

#[test]
fn vischeck_compare_and_chart_report_every_configuration() {
    use super::helpers::{root, run, scratch};
    let dir = scratch("compare");
    let map = root().join("maps/stress/cycle.ron");
    let path = root().join("maps/stress/cycle.path.ron");
    let csv = dir.join("cycle.csv");
    // The same scene, cameras and size for compare and chart.
    let vischeck = |cmd: &str, extra: &[&str]| {
        let mut args = vec![
            cmd,
            map.to_str().unwrap(),
            "--cameras",
            path.to_str().unwrap(),
            "--size",
            "160x100",
            "--repeats",
            "1",
        ];
        args.extend_from_slice(extra);
        run("vischeck", &args)
    };
    let out = vischeck("compare", &["--json", "--csv", csv.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let rows = v["configurations"].as_array().expect("configurations");
    assert_eq!(v["cameras"], 12);
    let err = |label: &str| {
        rows.iter().find(|r| r["label"] == label).unwrap_or_else(|| panic!("no row {label}"))["error_rate"]
            .as_f64()
            .unwrap()
    };
    for exact in ["zbuffer [frustum,backface]", "front-to-back [frustum,backface,pvs,portals]", "bsp-painter [none]"] {
        assert_eq!(err(exact), 0.0, "{exact} is exact");
    }
    assert!(
        rows.iter().any(|r| r["method"] == "painter" && r["error_rate"].as_f64().unwrap() > 0.0),
        "the painter's cycle breaks no painter"
    );
    for key in ["median_ms", "p95_ms", "overdraw", "faces_drawn"] {
        assert!(rows.iter().all(|r| r[key].is_number()), "{key} missing");
    }
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), rows.len() + 1, "a CSV line per configuration and a header");
    let svg = dir.join("cycle.svg");
    let out = vischeck("chart", &["-o", svg.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let svg = std::fs::read_to_string(svg).unwrap();
    assert!(svg.starts_with("<svg") || svg.contains("<svg"), "not an SVG");
    assert!(svg.contains("Pareto front") && svg.contains("painter-far"), "chart lacks its series");
    // LOD configurations on the showcase: τ 0 is full detail, τ 4 submits fewer triangles.
    let lod = root().join("maps/lod-showcase.ron");
    let out = run(
        "vischeck",
        &[
            "compare",
            lod.to_str().unwrap(),
            "--cameras",
            "4",
            "--size",
            "160x100",
            "--repeats",
            "1",
            "--lod-tau",
            "0,4",
            "--json",
        ],
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v["configurations"].as_array().unwrap();
    let lod_row = |t: f64| rows.iter().find(|r| r["lod_tau"].as_f64() == Some(t)).expect("a LOD row");
    assert_eq!(lod_row(0.0)["error_rate"].as_f64(), Some(0.0));
    assert!(lod_row(4.0)["triangles"].as_f64().unwrap() < lod_row(0.0)["triangles"].as_f64().unwrap());
    let lod4 = &lod_row(4.0)["lod"];
    for key in ["coverage_error", "coverage_error_max", "exact_error", "triangles_drawn", "popping_coverage_max"] {
        assert!(lod4[key].is_number(), "LOD measure {key} missing");
    }
    assert_eq!(lod_row(0.0)["lod"]["switches"].as_u64(), Some(0), "full detail never switches");
}
