//! Real maps: every Freedoom map imports and compiles into a sound level whose exact methods
//! agree; malformed WADs give typed errors; exported vanilla nodes read back intact and a real
//! Doom engine (chocolate-doom) plays every Freedoom demo to its end on them.

use std::process::{Command, Stdio};

use sightline::compile::export_wad::{export_map_with, write_pwad, Reject};
use sightline::compile::{compile, CompileOptions, NodeOptions};
use sightline::render::cameras::{player_cameras, random_cameras};
use sightline::render::{Cull, Framebuffer, Method, RenderOptions, Renderer, Scene};
use sightline::source::wad::{import::import, Wad, WadErrorKind};
use sightline::source::Source;

use super::helpers::{assert_leaves_convex, freedoom, require_program, scratch};
use super::walk::Display;

#[test]
fn every_freedoom_map_compiles_soundly_and_its_exact_methods_agree() {
    let (w, h) = (320, 200);
    let (mut frames, mut wall_columns) = (0, 0);
    for which in ["freedoom1", "freedoom2"] {
        let path = freedoom(which);
        let wad = Wad::open(&path).unwrap();
        let names = wad.map_names();
        assert!(names.len() >= 32, "{which}: only {} maps", names.len());
        for (k, name) in names.iter().enumerate() {
            let tag = format!("{which} {name}");
            let dm = wad.read_map(name).unwrap_or_else(|e| panic!("{tag}: {e}"));
            let (map, warnings) = import(&wad, &dm).unwrap_or_else(|e| panic!("{tag}: {e}"));
            // The portal flood's PVS: the full one on every map is the test below's.
            let fast = CompileOptions { vis: sightline::vis::VisMode::Fast, ..CompileOptions::default() };
            let (level, report) =
                compile(&Source::Map2D(map), &path, &fast, warnings).unwrap_or_else(|e| panic!("{tag}: {e}"));
            assert_eq!(report.segs_lost, 0, "{tag}: segs lost");
            assert_eq!(report.unmatched_edges, 0, "{tag}: edges without a neighbour");
            level.validate().unwrap_or_else(|e| panic!("{tag}: {e}"));
            assert_leaves_convex(&level, &tag);
            let start = level.player_start.eye;
            assert!(level.leaves[level.point_leaf(start) as usize].contents.is_open(), "{tag}: start in solid");
            let mut cams = random_cameras(&level, 20, 7000 + k as u64);
            assert_eq!(cams.len(), 20, "{tag}: could not place 20 cameras");
            // Players' views too: level, so front-to-back draws the walls by columns.
            let eyes = player_cameras(&level, 4, 9000 + k as u64);
            assert_eq!(eyes.len(), 4, "{tag}: could not place 4 players' views");
            cams.extend(eyes);
            let scene = Scene::new(level);
            let mut r = Renderer::new();
            let (mut zb, mut fb) = (Framebuffer::new(w, h), Framebuffer::new(w, h));
            for (c, cam) in cams.iter().enumerate() {
                let reference =
                    RenderOptions { method: Method::ZBuffer, cull: Cull::BACKFACE_ONLY, ..RenderOptions::default() };
                r.render(&scene, cam, &reference, &mut zb);
                // Every culling stage on (the fast PVS, and portal culling).
                let opts = RenderOptions { method: Method::FrontToBack, cull: Cull::ALL, ..RenderOptions::default() };
                wall_columns += r.render(&scene, cam, &opts, &mut fb).wall_columns;
                let diff = zb.color.iter().zip(&fb.color).filter(|(a, b)| a != b).count();
                assert_eq!(diff, 0, "{tag} camera {c} {cam:?}: zbuffer and front-to-back differ in {diff} pixels");
                // The world alone writes each pixel once (sprites are drawn over it afterwards).
                let once = RenderOptions { count_writes: true, sprites: false, ..opts };
                r.render(&scene, cam, &once, &mut fb);
                assert!(fb.writes.iter().all(|&n| n <= 1), "{tag} camera {c}: a pixel written twice");
                frames += 1;
            }
        }
    }
    println!("checked {frames} frames of Freedoom maps; {wall_columns} wall columns drawn by columns");
    // The players' views are level: their walls must have taken the column path checked here.
    assert!(wall_columns > 100_000, "only {wall_columns} wall columns drawn by columns");
}

/// Level views draw walls by columns in front-to-back, the z-buffer and the BSP painter (one
/// `1/w`, texture column and light row a column); the ray cast computes every pixel on its own. Where both see the same face the
/// colour must be the same bits; where they see different faces (documented edge ties) the
/// pixels stay within the tie budget.
#[test]
fn players_views_drawn_by_columns_match_the_ray_cast_pixel_for_pixel() {
    let (w, h) = (320, 200);
    let path = freedoom("freedoom2");
    let wad = Wad::open(&path).unwrap();
    let (mut frames, mut compared, mut columns) = (0usize, 0usize, 0u64);
    for name in ["MAP01", "MAP07", "MAP12", "MAP18", "MAP25", "MAP30"] {
        let dm = wad.read_map(name).unwrap();
        let (map, warnings) = import(&wad, &dm).unwrap();
        let (level, _) = compile(&Source::Map2D(map), &path, &CompileOptions::default(), warnings).unwrap();
        let eyes = player_cameras(&level, 3, 77);
        assert_eq!(eyes.len(), 3, "{name}: could not place 3 players' views");
        let scene = Scene::new(level);
        let mut r = Renderer::new();
        let (mut rc, mut fb) = (Framebuffer::new(w, h), Framebuffer::new(w, h));
        for (c, cam) in eyes.iter().enumerate() {
            let ray = RenderOptions { method: Method::Raycast, cull: Cull::BACKFACE_ONLY, ..RenderOptions::default() };
            r.render(&scene, cam, &ray, &mut rc);
            for (m, cull) in [
                (Method::FrontToBack, Cull::ALL),
                (Method::ZBuffer, Cull::BACKFACE_ONLY),
                (Method::BspPainter, Cull::ALL),
            ] {
                let o = RenderOptions { method: m, cull, ..RenderOptions::default() };
                let st = r.render(&scene, cam, &o, &mut fb);
                let m = m.name();
                assert!(st.wall_columns > 0, "{name} view {c} {m}: no wall drawn by columns");
                columns += st.wall_columns;
                let ties = rc.ids.iter().zip(&fb.ids).filter(|(a, b)| a != b).count();
                let budget = sightline::render::golden::tie_budget(w, h);
                assert!(ties <= budget, "{name} view {c} {m}: {ties} pixels see another face");
                let same_face = || (0..w * h).filter(|&i| rc.ids[i] == fb.ids[i] && rc.ids[i] != 0);
                let differ = same_face().filter(|&i| rc.color[i] != fb.color[i]).count();
                assert_eq!(differ, 0, "{name} view {c} {m} {cam:?}: {differ} pixels of the same face differ in colour");
                compared += same_face().count();
            }
            frames += 1;
        }
    }
    println!("{frames} players' views, {compared} pixels compared with the ray cast, {columns} wall columns");
}

/// A minimal vanilla WAD around one of our maps' geometry, for the malformed corpus.
fn tiny_wad(lumps: &[(&str, Vec<u8>)]) -> Vec<u8> {
    let mut data = b"PWAD".to_vec();
    data.extend_from_slice(&(lumps.len() as i32).to_le_bytes());
    data.extend_from_slice(&0i32.to_le_bytes());
    let mut dir = Vec::new();
    for (name, bytes) in lumps {
        dir.extend_from_slice(&(data.len() as i32).to_le_bytes());
        dir.extend_from_slice(&(bytes.len() as i32).to_le_bytes());
        let mut n = [0u8; 8];
        n[..name.len()].copy_from_slice(name.as_bytes());
        dir.extend_from_slice(&n);
        data.extend_from_slice(bytes);
    }
    let off = data.len() as i32;
    data[8..12].copy_from_slice(&off.to_le_bytes());
    data.extend_from_slice(&dir);
    data
}

/// The lumps of a square room: 4 vertices, 4 one-sided linedefs, 4 sidedefs, 1 sector, 1 start.
fn room_lumps() -> Vec<(&'static str, Vec<u8>)> {
    let i16s = |v: &[i16]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    let mut sides = Vec::new();
    for _ in 0..4 {
        sides.extend(i16s(&[0, 0]));
        sides.extend(b"-\0\0\0\0\0\0\0-\0\0\0\0\0\0\0STARTAN3");
        sides.extend(i16s(&[0]));
    }
    let mut sector = i16s(&[0, 128]);
    sector.extend(b"FLOOR4_8CEIL3_5\0");
    sector.extend(i16s(&[160, 0, 0]));
    vec![
        ("MAP01", Vec::new()),
        ("THINGS", i16s(&[128, 128, 90, 1, 7])),
        ("LINEDEFS", i16s(&[0, 1, 1, 0, 0, 0, -1, 1, 2, 1, 0, 0, 1, -1, 2, 3, 1, 0, 0, 2, -1, 3, 0, 1, 0, 0, 3, -1])),
        ("SIDEDEFS", sides),
        ("VERTEXES", i16s(&[0, 0, 0, 256, 256, 256, 256, 0])),
        ("SECTORS", sector),
    ]
}

#[test]
fn malformed_wads_give_typed_errors() {
    let dir = scratch("malformed-wads");
    let good = tiny_wad(&room_lumps());
    let path = dir.join("room.wad");
    std::fs::write(&path, &good).unwrap();
    let wad = Wad::open(&path).expect("the tiny room WAD is valid");
    let (map, _) = import(&wad, &wad.read_map("MAP01").unwrap()).unwrap();
    assert_eq!(map.lines.len(), 4);

    type Lumps = Vec<(&'static str, Vec<u8>)>;
    type Case<'a> = (&'a str, Vec<u8>, fn(&WadErrorKind) -> bool);
    let with = |f: &dyn Fn(&mut Lumps)| {
        let mut l = room_lumps();
        f(&mut l);
        tiny_wad(&l)
    };
    let mut cases: Vec<Case> = vec![
        ("truncated header", good[..7].to_vec(), |k| matches!(k, WadErrorKind::Truncated { what: "header", .. })),
        ("truncated directory", good[..good.len() - 10].to_vec(), |k| {
            matches!(k, WadErrorKind::Truncated { what: "directory", .. })
        }),
        ("not a WAD", b"ZWAD\x01\x00\x00\x00\x0c\x00\x00\x00".to_vec(), |k| matches!(k, WadErrorKind::NotAWad { .. })),
        ("bad vertex index", with(&|l| l[2].1[2] = 9), |k| {
            matches!(k, WadErrorKind::BadIndex { lump: "LINEDEFS", record: 0, field: "v2", value: 9, .. })
        }),
        ("bad sidedef index", with(&|l| l[2].1[10] = 7), |k| {
            matches!(k, WadErrorKind::BadIndex { lump: "LINEDEFS", record: 0, field: "right sidedef", .. })
        }),
        ("bad sector index", with(&|l| l[3].1[28] = 5), |k| {
            matches!(k, WadErrorKind::BadIndex { lump: "SIDEDEFS", record: 0, field: "sector", .. })
        }),
        ("wrong record size", with(&|l| l[4].1.push(0)), |k| {
            matches!(k, WadErrorKind::RecordSize { lump: "VERTEXES", .. })
        }),
        (
            "missing lump",
            with(&|l| {
                l.remove(5);
            }),
            |k| matches!(k, WadErrorKind::MissingLump { lump: "SECTORS", .. }),
        ),
        ("Hexen map", with(&|l| l.push(("BEHAVIOR", vec![0; 16]))), |k| matches!(k, WadErrorKind::Hexen { .. })),
        ("UDMF map", tiny_wad(&[("MAP01", Vec::new()), ("TEXTMAP", b"namespace=\"doom\";".to_vec())]), |k| {
            matches!(k, WadErrorKind::Udmf { .. })
        }),
        ("no such map", good.clone(), |k| matches!(k, WadErrorKind::MapNotFound { .. })),
    ];
    // A lump past the end of the file: point the last directory entry's offset beyond it.
    let mut past = good.clone();
    let n = past.len();
    past[n - 16..n - 12].copy_from_slice(&(n as i32 + 100).to_le_bytes());
    cases.push(("lump past end of file", past, |k| matches!(k, WadErrorKind::LumpOutsideFile { .. })));
    for (what, bytes, expect) in cases {
        let p = dir.join("bad.wad");
        std::fs::write(&p, &bytes).unwrap();
        let map = if what == "no such map" { "MAP07" } else { "MAP01" };
        let result = Wad::open(&p).and_then(|w| w.read_map(map).map(|_| ()));
        let e = result.expect_err(what);
        assert!(expect(&e.kind), "{what}: unexpected error {e}");
        assert!(e.to_string().contains("bad.wad"), "{what}: {e} does not name the file");
        // And through the tool: one line, exit 1, nothing written.
        let out_path = dir.join("out.lvl");
        let out = Command::new(super::helpers::bin("mapc"))
            .args(["build", p.to_str().unwrap(), "--map", map, "-o", out_path.to_str().unwrap()])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{what}: {err}");
        assert!(!err.contains("panicked") && err.trim().lines().count() == 1, "{what}: {err}");
        assert!(!out_path.exists(), "{what}: wrote an output");
    }
}

/// Demo length in tics, from the lump: a 13-byte header, 4 bytes per tic, an end marker.
fn demo_tics(wad: &Wad, demo: &str) -> usize {
    let i = wad.find(demo).unwrap_or_else(|| panic!("no {demo}"));
    (wad.lump_data(i).len() - 14) / 4
}

#[test]
fn exported_vanilla_nodes_read_back_and_chocolate_doom_plays_every_demo() {
    let choco = require_program("chocolate-doom", "chocolate-doom");
    let dir = scratch("vanilla-export");
    let display = Display::start();
    let mut runs = Vec::new();
    for which in ["freedoom1", "freedoom2"] {
        let path = freedoom(which);
        let wad = Wad::open(&path).unwrap();
        let mut lumps = Vec::new();
        let mut worst: f64 = 0.0;
        for name in wad.map_names() {
            let dm = wad.read_map(&name).unwrap();
            let e = export_map_with(&wad, &dm, &NodeOptions::default(), Reject::FromPvs)
                .unwrap_or_else(|e| panic!("{which} {name}: {e}"));
            worst = worst.max(e.stats.worst_rounding);
            lumps.extend(e.lumps.clone());
            // Round trip through our own reader.
            let p = dir.join(format!("{which}-{name}.wad"));
            write_pwad(&p, &e.lumps, Default::default()).unwrap();
            let back = Wad::open(&p).unwrap().read_map(&name).unwrap();
            let nodes =
                back.shipped.as_ref().unwrap_or_else(|| panic!("{which} {name}: exported nodes do not read back"));
            assert_eq!(nodes.segs.len(), e.stats.segs, "{which} {name}");
            assert_eq!(nodes.subsectors.len(), e.stats.subsectors, "{which} {name}");
            assert_eq!(nodes.nodes.len(), e.stats.nodes, "{which} {name}");
            assert_eq!(nodes.splits(), e.stats.splits, "{which} {name}: splits");
            assert_eq!(nodes.depth().0, e.stats.depth_max, "{which} {name}: depth");
            assert_eq!(back.vertexes.len(), e.stats.vertices, "{which} {name}");
            assert_eq!(&back.linedefs, &dm.linedefs, "{which} {name}: linedefs changed");
            assert_eq!(&back.blockmap, &dm.blockmap, "{which} {name}: blockmap not kept");
            // Our REJECT: one bit per sector pair, and no sector rejecting itself.
            let n = dm.sectors.len();
            assert_eq!(back.reject.len(), (n * n).div_ceil(8), "{which} {name}: REJECT size");
            assert!((0..n).all(|i| back.reject[(i * n + i) / 8] >> ((i * n + i) % 8) & 1 == 0), "{which} {name}");
            assert!(e.stats.reject_pairs > 0 || n < 2, "{which} {name}: a REJECT that rejects nothing");
        }
        assert!(
            worst <= std::f64::consts::FRAC_1_SQRT_2 + 1e-9,
            "{which}: rounding {worst} exceeds half a unit per axis"
        );
        let out = dir.join(format!("{which}-nodes.wad"));
        write_pwad(&out, &lumps, Default::default()).unwrap();
        for d in 1..=4 {
            let demo = format!("DEMO{d}");
            runs.push((which, path.clone(), out.clone(), demo_tics(&wad, &demo), d));
        }
    }
    // Two demos at a time (CI has two cores).
    let home = dir.join("home");
    std::fs::create_dir_all(&home).unwrap();
    for pair in runs.chunks(2) {
        let children: Vec<_> = pair
            .iter()
            .map(|(which, iwad, pwad, tics, d)| {
                let child = Command::new(&choco)
                    .args(["-iwad", iwad.to_str().unwrap(), "-file", pwad.to_str().unwrap()])
                    .args(["-timedemo", &format!("demo{d}"), "-nosound", "-nogui", "-nomusic"])
                    .env("DISPLAY", &display.name)
                    .env("HOME", &home)
                    .env("SDL_AUDIODRIVER", "dummy")
                    .stdout(Stdio::piped())
                    .stderr(Stdio::piped())
                    .spawn()
                    .expect("start chocolate-doom");
                (which, d, tics, child)
            })
            .collect();
        for (which, d, tics, child) in children {
            let out = child.wait_with_output().expect("chocolate-doom ran");
            let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
            let line = text.lines().find(|l| l.starts_with("timed ")).unwrap_or_else(|| {
                panic!("{which} demo{d}: chocolate-doom did not finish the demo on our nodes:\n{text}")
            });
            let played: usize = line.split_whitespace().nth(1).and_then(|n| n.parse().ok()).unwrap_or(0);
            assert_eq!(played, *tics, "{which} demo{d}: played {played} of {tics} tics ({line})");
            println!("{which} demo{d}: {line}");
        }
    }
}

/// Every Freedoom map gets its full PVS within the default budget, and random rays hold it
/// conservative (the 2D flow in the plan for these levels).
#[test]
fn every_freedoom_maps_full_pvs_is_conservative_within_the_default_budget() {
    use rayon::prelude::*;
    let t0 = std::time::Instant::now();
    let jobs: Vec<_> = super::helpers::freedoom_maps()
        .into_iter()
        .map(|(which, name, path, map, warnings)| (format!("{which} {name}"), path, map, warnings))
        .collect();
    let options = CompileOptions { vis: sightline::vis::VisMode::Full, ..CompileOptions::default() };
    let results: Vec<(String, usize, usize, u64)> = jobs
        .into_par_iter()
        .map(|(label, path, map, warnings)| {
            let (level, report) = compile(&Source::Map2D(map), &path, &options, warnings).unwrap();
            let vis = report.vis.as_ref().unwrap();
            assert!(vis.planar, "{label}: the 2D flow did not run");
            let check = sightline::vis::check::check_rays(&level, 3000, 11);
            assert!(check.leaves_entered > 3000, "{label}: the rays tested nothing");
            (label, check.misses, vis.portals_capped + vis.portals_unflowed, vis.flow_steps)
        })
        .collect();
    let misses: Vec<_> = results.iter().filter(|r| r.1 > 0).collect();
    assert!(misses.is_empty(), "PVS misses: {misses:?}");
    let capped: Vec<_> = results.iter().filter(|r| r.2 > 0).map(|r| r.0.as_str()).collect();
    println!(
        "{} Freedoom maps, full PVS, 0 misses in {:.1} s; {} steps; budget reached on {} ({})",
        results.len(),
        t0.elapsed().as_secs_f64(),
        results.iter().map(|r| r.3).sum::<u64>(),
        capped.len(),
        capped.join(" ")
    );
}

/// `--vis-clusters convex` (the default) merges a Doom map's leaves into clusters that are convex
/// in the plan: fewer clusters than leaves, each cluster's floors filling their convex hull, and
/// the PVS still conservative under random rays; `--vis-clusters leaves` keeps one a leaf.
#[test]
fn a_doom_maps_convex_clusters_are_convex_fewer_than_its_leaves_and_conservative() {
    use sightline::compile::PlanClusters;
    use sightline::level::FaceKind;
    let wad = freedoom("freedoom2");
    let dir = scratch("vis-clusters");
    let mut counts = Vec::new();
    for (mode, clusters) in [("convex", PlanClusters::Convex), ("leaves", PlanClusters::Leaves)] {
        let out = dir.join(format!("{mode}.lvl"));
        let r = super::helpers::run(
            "mapc",
            &["build", wad.to_str().unwrap(), "--map", "MAP01", "--vis-clusters", mode, "-o", out.to_str().unwrap()],
        );
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        let level = sightline::level::io::load(&out).unwrap();
        let open = level.leaves.iter().filter(|l| l.contents.is_open()).count();
        let nc = level.cluster_count();
        // The CLI's level is the library's with the same option.
        let (map, warnings) = {
            let w = Wad::open(&wad).unwrap();
            import(&w, &w.read_map("MAP01").unwrap()).unwrap()
        };
        let options = CompileOptions { clusters, ..CompileOptions::default() };
        let (lib, _) = compile(&Source::Map2D(map), &wad, &options, warnings).unwrap();
        assert_eq!(lib.cluster_count(), nc, "{mode}: the CLI and the library disagree");
        // Every cluster's floor polygons fill their hull: the cluster is convex in the plan.
        let mut pts: Vec<Vec<sightline::glam::DVec2>> = vec![Vec::new(); nc];
        let mut area = vec![0.0f64; nc];
        for (i, l) in level.leaves.iter().enumerate() {
            if !l.contents.is_open() {
                continue;
            }
            let c = l.cluster as usize;
            assert!(c < nc, "{mode}: open leaf {i} has no cluster");
            for f in level.leaf_faces(i as u32).iter().filter(|f| f.kind == FaceKind::Floor) {
                let q: Vec<sightline::glam::DVec2> = level.face_points(f).map(|p| p.truncate()).collect();
                area[c] += polygon_area(&q).abs();
                pts[c].extend(q);
            }
        }
        for c in 0..nc {
            let hull = hull_area(&pts[c]);
            assert!(
                hull <= area[c] * (1.0 + 1e-6) + 1e-6,
                "{mode}: cluster {c} is not convex: hull {hull}, floors {}",
                area[c]
            );
        }
        let check = sightline::vis::check::check_rays(&level, 20_000, 5);
        assert_eq!(check.misses, 0, "{mode}: PVS misses");
        assert!(check.leaves_entered > 20_000, "{mode}: the rays tested nothing");
        counts.push((mode, open, nc));
    }
    let (convex, leaves) = (counts[0], counts[1]);
    assert_eq!(leaves.2, leaves.1, "leaves: one cluster per open leaf");
    assert!(convex.2 * 10 < leaves.2 * 7, "convex clusters {} not well under the {} leaves", convex.2, leaves.2);
    println!("MAP01 clusters: convex {}, leaves {} (open leaves {})", convex.2, leaves.2, leaves.1);
}

fn polygon_area(p: &[sightline::glam::DVec2]) -> f64 {
    (0..p.len()).map(|i| p[i].perp_dot(p[(i + 1) % p.len()])).sum::<f64>() * 0.5
}

/// The area of the convex hull of `pts` (gift wrapping is enough for a test).
fn hull_area(pts: &[sightline::glam::DVec2]) -> f64 {
    let mut p: Vec<sightline::glam::DVec2> = pts.to_vec();
    p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    p.dedup();
    if p.len() < 3 {
        return 0.0;
    }
    let mut hull = vec![p[0]];
    loop {
        let cur = *hull.last().unwrap();
        let mut next = if p[0] == cur { p[1] } else { p[0] };
        for &q in &p {
            let t = (next - cur).perp_dot(q - cur);
            if t < 0.0 || (t == 0.0 && q.distance(cur) > next.distance(cur)) {
                next = q;
            }
        }
        if next == hull[0] || hull.len() > p.len() {
            break;
        }
        hull.push(next);
    }
    polygon_area(&hull).abs()
}

/// `mapc build WAD --all` (a README command): every map written and reported in the WAD's
/// order, two maps compiling at a time, each level byte for byte what `--map` alone writes and
/// what one thread writes.
#[test]
fn mapc_build_all_writes_every_map_in_order_and_the_same_bytes_as_one_map() {
    let wad = freedoom("freedoom2");
    let dir = scratch("build-all");
    let run = |out: &str, extra: &[&str]| {
        let mut args = vec!["build", wad.to_str().unwrap(), "--all", "--vis", "fast", "--json", "-o", out];
        args.extend_from_slice(extra);
        let r = super::helpers::run("mapc", &args);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        r
    };
    let (two, one) = (dir.join("two"), dir.join("one"));
    let r = run(two.to_str().unwrap(), &[]);
    let maps: Vec<String> = String::from_utf8_lossy(&r.stdout)
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap()["map"].as_str().unwrap().to_string())
        .collect();
    let want: Vec<String> = (1..=32).map(|n| format!("MAP{n:02}")).collect();
    assert_eq!(maps, want, "one report per map, in the WAD's order");
    // Each map's warnings come with it: MAP12's open doors before MAP13's report starts.
    let err = String::from_utf8_lossy(&r.stderr);
    let (w12, h13) = (err.find("MAP12: warning").unwrap(), err.find("[13/32] MAP13").unwrap());
    assert!(w12 < h13, "MAP12's warning printed after MAP13 began:\n{err}");
    run(one.to_str().unwrap(), &["-t", "1"]);
    for name in ["MAP01", "MAP12", "MAP32"] {
        let file = format!("freedoom2-{name}.lvl");
        let a = std::fs::read(two.join(&file)).unwrap();
        assert_eq!(a, std::fs::read(one.join(&file)).unwrap(), "{name}: two workers and one thread differ");
        let single = dir.join(&file);
        let r = super::helpers::run(
            "mapc",
            &["build", wad.to_str().unwrap(), "--map", name, "--vis", "fast", "-o", single.to_str().unwrap()],
        );
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        assert_eq!(a, std::fs::read(&single).unwrap(), "{name}: --all and --map differ");
    }
    assert_eq!(std::fs::read_dir(&two).unwrap().count(), 32);
}
