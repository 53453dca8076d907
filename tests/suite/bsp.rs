//! Quake BSP files read (issue 31 §2): ericw-tools' own BSPs of the shared maps, read by
//! `mapc info`, hold the lump counts, visibility size and average visible leaves that their
//! compiler's logs print; a broken BSP is refused with the lump and record named, never a panic.

use std::path::{Path, PathBuf};

use super::brushmaps::shared_maps;
use super::helpers::{run, scratch};

/// ericw-tools' BSPs beside the shared maps (`../ericw-bsp`), or `None` when the shared maps
/// are skipped (loudly, by `shared_maps`).
fn ericw_bsps() -> Option<Vec<PathBuf>> {
    let maps = shared_maps()?;
    let dir = maps[0].parent().and_then(Path::parent).map(|d| d.join("ericw-bsp")).unwrap();
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e} (ericw-tools' BSPs sit beside the shared maps)", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "bsp"))
        .collect();
    v.sort();
    assert_eq!(v.len(), 11, "{}: expected ericw-tools' 11 BSPs", dir.display());
    Some(v)
}

fn info_json(path: &Path) -> serde_json::Value {
    let out = run("mapc", &["info", "--json", path.to_str().unwrap()]);
    assert!(out.status.success(), "{}: {}", path.display(), String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The table qbsp prints after writing (`count   lump name    byte size`): name → count.
fn log_table(log: &str) -> Vec<(String, u64)> {
    let mut lines = log.lines().skip_while(|l| !l.starts_with("count   lump name")).skip(1);
    let mut out = Vec::new();
    for l in lines.by_ref() {
        let w: Vec<&str> = l.split_whitespace().collect();
        if w.len() != 3 {
            break;
        }
        out.push((w[1].to_string(), w[0].parse().unwrap()));
    }
    out
}

fn log_number(log: &str, prefix: &str) -> u64 {
    let l = log.lines().find(|l| l.starts_with(prefix)).unwrap_or_else(|| panic!("no {prefix:?} line"));
    l[prefix.len()..].split_whitespace().next().unwrap().parse().unwrap()
}

#[test]
fn ericw_tools_bsps_read_with_the_counts_their_logs_print() {
    let Some(bsps) = ericw_bsps() else { return };
    for bsp in &bsps {
        let name = bsp.file_stem().unwrap().to_string_lossy().into_owned();
        let log = std::fs::read_to_string(bsp.with_extension("log")).unwrap();
        let v = info_json(bsp);
        assert_eq!(v["format"], "bsp29", "{name}");
        let count = |lump: &str| -> u64 {
            v["lumps"].as_array().unwrap().iter().find(|l| l["lump"] == lump).unwrap()["count"].as_u64().unwrap()
        };
        let table = log_table(&log);
        assert!(table.len() >= 12, "{name}: qbsp's table has {} rows", table.len());
        for (log_name, n) in &table {
            let ours = match log_name.as_str() {
                "texinfos" => "texinfo",
                // Written before vis and light filled them, and light rewrites the entities.
                "lightdata" | "visdata" | "entdata" => continue,
                other => other,
            };
            assert_eq!(count(ours), *n, "{name}: {ours}");
        }
        assert_eq!(count("visibility"), log_number(&log, "visdatasize:"), "{name}: visibility bytes");
        // vis prints the mean rounded down; ours is the same mean over the decompressed rows.
        let mean = v["average_leafs_visible"].as_f64().unwrap();
        assert_eq!(mean.floor() as u64, log_number(&log, "average leafs visible:"), "{name}: {mean}");
        assert_eq!(v["vis_rows"], v["visleafs"], "{name}: every world leaf has a row");
        assert!(v["entities"].as_u64().unwrap() > 0 && v["entity_classes"]["worldspawn"] == 1, "{name}");
        // `.lit` files sit beside the maps with coloured light.
        assert_eq!(v["lit_file"].is_string(), bsp.with_extension("lit").is_file(), "{name}");
    }
    // lq_e4m4 passes vanilla Quake's limits (a limit-removing map) and BSP29 still holds it:
    // its clip node children are read unsigned, as quakespasm reads them.
    let e4m4 = info_json(bsps.iter().find(|p| p.ends_with("lq_e4m4.bsp")).unwrap());
    let over: Vec<&str> = e4m4["over_vanilla"].as_array().unwrap().iter().map(|x| x.as_str().unwrap()).collect();
    assert_eq!(over, ["texinfo", "clipnodes", "leafs"]);
    assert_eq!(e4m4["over_bsp29"].as_array().unwrap().len(), 0);
}

/// Bytes of a small real BSP with one field changed.
fn patched(bytes: &[u8], at: usize, value: &[u8]) -> Vec<u8> {
    let mut b = bytes.to_vec();
    b[at..at + value.len()].copy_from_slice(value);
    b
}

#[test]
fn broken_bsps_are_refused_with_the_lump_named() {
    let Some(bsps) = ericw_bsps() else { return };
    let good = std::fs::read(bsps.iter().find(|p| p.ends_with("lq_start.bsp")).unwrap()).unwrap();
    let lump = |i: usize| -> (usize, usize) {
        let at = 4 + 8 * i;
        let w = |o: usize| u32::from_le_bytes(good[o..o + 4].try_into().unwrap()) as usize;
        (w(at), w(at + 4))
    };
    let (faces_at, _) = lump(7);
    let (edges_len_at, planes_len) = (4 + 8 * 12 + 4, lump(1).1);
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("truncated", good[..100].to_vec(), "shorter than the 124-byte header"),
        ("cut", good[..good.len() / 2].to_vec(), "outside the file"),
        ("version", patched(&good, 0, &30u32.to_le_bytes()), "version 0x0000001e"),
        ("funny", patched(&good, edges_len_at, &(lump(12).1 as u32 - 1).to_le_bytes()), "funny lump size: edges"),
        // Face 0's plane number (a short) past the planes.
        ("index", patched(&good, faces_at, &((planes_len / 20) as i16).to_le_bytes()), "face 0: plane"),
        ("empty", Vec::new(), "shorter than the 124-byte header"),
        // Clip node 0 (the world's hull 1 head) made its own front child: a trace would never end.
        ("loop", patched(&good, lump(9).0 + 4, &0i16.to_le_bytes()), "clipnode 0: is its own descendant"),
    ];
    let dir = scratch("broken-bsps");
    for (name, bytes, want) in cases {
        let path = dir.join(format!("{name}.bsp"));
        std::fs::write(&path, &bytes).unwrap();
        // `mapc info` reads the lumps; the hulls are walked when the BSP becomes a level.
        let png = dir.join(format!("{name}.png"));
        let out = if name == "loop" {
            run("vischeck", &["render", path.to_str().unwrap(), "-o", png.to_str().unwrap()])
        } else {
            run("mapc", &["info", path.to_str().unwrap()])
        };
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{name}: {err}");
        assert!(!png.exists(), "{name}: an image was written");
        assert!(err.contains(want) && err.contains(&path.display().to_string()), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
}

/// Random damage to a real BSP (bytes anywhere, lump offsets and lengths) is an error or a BSP
/// whose every face and visibility row can be walked: never a panic.
#[test]
fn damaged_bsps_never_panic_the_reader() {
    let Some(bsps) = ericw_bsps() else { return };
    let good = std::fs::read(bsps.iter().find(|p| p.ends_with("lq_start.bsp")).unwrap()).unwrap();
    let mut s = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s
    };
    let (mut refused, mut read) = (0, 0);
    for round in 0..1000 {
        let mut b = good.clone();
        for _ in 0..1 + next() % 4 {
            // Half the damage lands in the header, where it moves whole lumps.
            let at = if round % 2 == 0 { (next() % 124) as usize } else { (next() as usize) % b.len() };
            b[at] = next() as u8;
        }
        match sightline::bspfile::read(&b) {
            Err(_) => refused += 1,
            Ok(bsp) => {
                read += 1;
                for f in &bsp.faces {
                    assert!(bsp.face_vertices(f).all(|v| (v as usize) < bsp.vertexes.len()));
                }
                for leaf in 0..bsp.leafs.len() {
                    let _ = bsp.pvs_row(leaf);
                }
                // And the level made of it is a valid level or an error.
                let _ = sightline::compile::from_bsp::level_from_bsp(&bsp, Path::new("damaged.bsp"));
            }
        }
    }
    assert!(refused > 100 && read > 100, "{refused} refused, {read} read");
}

/// ericw-tools' BSPs are levels: their PVS holds by our rays (0 misses) on every map, and on
/// three of them every exact method draws what the ray cast sees, portal culling (portals made
/// from their tree) included. The error allowed is the ties: pixel centres exactly on an edge two
/// faces of different colours share, which the ray cast and the fill rule give to different
/// faces (a few pixels of id e1m1's random cameras; 204 at its start view, where the eye sits on
/// integer coordinates and 45° edges pass through pixel centres).
#[test]
fn ericw_tools_bsps_are_levels_whose_pvs_holds_and_whose_exact_methods_agree() {
    let Some(bsps) = ericw_bsps() else { return };
    for bsp in &bsps {
        let out = run("vischeck", &["pvs", bsp.to_str().unwrap(), "--rays", "4000", "--cameras", "0", "--json"]);
        assert!(out.status.success(), "{}: {}", bsp.display(), String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["rays"]["misses"], 0, "{}", bsp.display());
        assert!(v["rays"]["leaves_entered"].as_u64().unwrap() > 4000, "{}: {v}", bsp.display());
        assert!(v["clusters"].as_u64().unwrap() > 100, "{}: {v}", bsp.display());
    }
    for name in ["id_e1m1", "id_dm3", "lq_start"] {
        let bsp = bsps.iter().find(|p| p.file_stem().is_some_and(|s| s == name)).unwrap();
        let out = run("vischeck", &["compare", bsp.to_str().unwrap(), "--cameras", "4", "--repeats", "1", "--json"]);
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let mut exact = 0;
        for r in v["configurations"].as_array().unwrap() {
            let m = r["method"].as_str().unwrap();
            // The z-buffer's exact depth is inverse w; the other methods store none.
            let exact_depth = r["depth"].is_null() || r["depth"] == "inv-w";
            if !["zbuffer", "front-to-back", "bsp-painter"].contains(&m) || !exact_depth || !r["lod_tau"].is_null() {
                continue;
            }
            exact += 1;
            let (mean, max) = (r["error_rate"].as_f64().unwrap(), r["error_rate_max"].as_f64().unwrap());
            assert!(
                mean <= 1e-4 && max <= 1e-3,
                "{name} {}: {:.4} % mean, {:.4} % worst frame",
                r["label"],
                mean * 100.0,
                max * 100.0
            );
            assert!(r["faces_drawn"].as_f64().unwrap() > 10.0, "{name} {}: drew nothing", r["label"]);
            if r["cull"].as_str().unwrap().contains("portals") {
                assert!(r["culled_portals"].as_f64().unwrap() > 0.0, "{name} {}: portals culled nothing", r["label"]);
            }
        }
        assert_eq!(exact, 15, "{name}: three exact methods under five cullings");
    }
}

/// `walk` takes a BSP: it opens at the map's player start, inside the map, and stands on its
/// floor, colliding through the BSP's clip hulls (ericw-tools' BSP has no brushes of ours).
#[test]
fn walk_opens_a_bsp_at_its_start_and_stands_on_its_clip_hulls() {
    let Some(bsps) = ericw_bsps() else { return };
    let bsp = bsps.iter().find(|p| p.ends_with("lq_start.bsp")).unwrap();
    let out = run("walk", &[bsp.to_str().unwrap(), "--headless", "--frames", "30", "--size", "320x200"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(!err.contains("noclip is on"), "{err}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!((v["inside_map"].as_bool(), v["noclip"].as_bool()), (Some(true), Some(false)), "{v}");
    // lq_start's info_player_start is at (-1152 -672 8): the eye 22 above it, where it stays
    // (standing on the floor 24 below the origin, as Quake's player does).
    let eye: Vec<f64> = v["eye"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert!((eye[0] + 1152.0).abs() < 1e-6 && (eye[1] + 672.0).abs() < 1e-6, "{eye:?}");
    assert!((eye[2] - 30.0).abs() < 0.5, "the player did not stay on the floor: eye {eye:?}");
}

/// `mapc vis X.bsp -o OUT.lvl` runs our full vis on another compiler's tree (portals made from
/// it): the PVS holds by the rays and admits no more leaves than ericw-tools' own vis on the
/// same leaves. Without `-o` it refuses (a BSP is never replaced by a level).
#[test]
fn our_vis_on_ericw_tools_trees_is_conservative_and_at_least_as_tight() {
    let Some(bsps) = ericw_bsps() else { return };
    let dir = scratch("ours-on-their-tree");
    for name in ["lq_start", "id_dm3"] {
        let bsp = bsps.iter().find(|p| p.file_stem().is_some_and(|s| s == name)).unwrap();
        let out_lvl = dir.join(format!("{name}.lvl"));
        let out = run("mapc", &["vis", bsp.to_str().unwrap(), "-o", out_lvl.to_str().unwrap(), "--json"]);
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
        let ours: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let ours_visible = ours["vis"]["mean_visible"].as_f64().unwrap();
        let theirs = info_json(bsp)["average_leafs_visible"].as_f64().unwrap();
        assert!(ours_visible <= theirs, "{name}: ours {ours_visible:.1} leaves visible, theirs {theirs:.1}");
        assert!(ours["vis"]["portals"].as_u64().unwrap() > 100, "{name}: {}", ours["vis"]);
        let check = run("vischeck", &["pvs", out_lvl.to_str().unwrap(), "--cameras", "0", "--json"]);
        assert!(check.status.success(), "{name}: {}", String::from_utf8_lossy(&check.stderr));
        let v: serde_json::Value = serde_json::from_slice(&check.stdout).unwrap();
        assert_eq!(v["rays"]["misses"], 0, "{name}: {v}");
    }
    let bsp = bsps.iter().find(|p| p.ends_with("lq_start.bsp")).unwrap();
    let out = run("mapc", &["vis", bsp.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("-o OUT.lvl"));
}

/// Our BSP read back renders as our level does (issue 31 §2): the LibreQuake maps written with
/// `--subdivide 0` (faces whole) and read back — textures, texture axes, lightmaps and the .lit
/// — give the level's pixels at seeded cameras in every look, to 0.05 % (pixels on shared edges
/// drawn by the other face: the read-back faces are cut per leaf, so an edge pixel's tie can
/// fall the other way). With qbsp's subdivision
/// (the default) each piece of a split face picks its own mip level from its own nearest point
/// (as Quake's software renderer picks one per surface), so textures differ on split faces; the
/// share is measured and bounded here, not hidden.
#[test]
fn our_bsp_read_back_renders_as_our_level() {
    use sightline::compile::to_bsp::{level_to_bsp, ExportOptions};
    use sightline::render::cameras::random_cameras;
    use sightline::render::{Framebuffer, RenderOptions, Renderer, Scene, Shading};
    let Some(maps) = shared_maps() else { return };
    let textures = maps[0].parent().unwrap().parent().unwrap().join("textures");
    let import = sightline::source::ImportOptions { wad_paths: vec![textures.clone()], ..Default::default() };
    let dir = scratch("bsp-round-trip");
    let mut report = Vec::new();
    let mut failures = Vec::new();
    // The LibreQuake maps whose textures are all in the shared WADs (lq_start's sky is not: the
    // level draws a missing sky as its flat colour, the BSP carries a placeholder picture).
    for name in ["lq_e0m1", "lq_lqdm13"] {
        let path = maps.iter().find(|m| m.file_stem().unwrap() == name).unwrap();
        let (source, warnings) = sightline::source::load(path, None, &import).unwrap();
        let options = sightline::compile::CompileOptions {
            vis: sightline::vis::VisMode::Fast,
            light: sightline::compile::light::LightOptions {
                mode: sightline::compile::light::LightMode::Fast,
                ..sightline::compile::light::LightOptions::NONE
            },
            ..Default::default()
        };
        let (level, _) = sightline::compile::compile(&source, path, &options, warnings).unwrap();
        let cams = random_cameras(&level, 6, 31);
        assert!(cams.len() >= 4, "{name}: {} cameras", cams.len());
        for (label, subdivide, limit) in [("whole", None, 0.0005), ("subdivided", Some(240.0), 0.10)] {
            let export = level_to_bsp(&level, &ExportOptions { subdivide }).unwrap();
            let bsp_path = dir.join(format!("{name}-{label}.bsp"));
            std::fs::write(
                &bsp_path,
                sightline::bspfile::write(&export.bsp, sightline::bspfile::Version::Bsp29).unwrap(),
            )
            .unwrap();
            if let Some(lit) = &export.lit {
                std::fs::write(bsp_path.with_extension("lit"), lit).unwrap();
            }
            let (back, _) =
                sightline::load_level(&bsp_path, None, &import, &Default::default(), &sightline::compile::Quiet)
                    .unwrap();
            assert!(back.lightmaps.is_some() && back.surfaces.is_some(), "{name}: no light or textures read back");
            let (a, b) = (Scene::new(level.clone()), Scene::new(back));
            let mut r = Renderer::new();
            let (mut fa, mut fb) = (Framebuffer::new(320, 240), Framebuffer::new(320, 240));
            for shading in [Shading::Textured, Shading::Lightmap, Shading::Fullbright] {
                let o = RenderOptions { shading, ..RenderOptions::default() };
                let (mut diff, mut total) = (0usize, 0usize);
                for (ci, cam) in cams.iter().enumerate() {
                    r.render(&a, cam, &o, &mut fa);
                    r.render(&b, cam, &o, &mut fb);
                    if std::env::var_os("SIGHTLINE_DEBUG_RT").is_some() {
                        let p = dir.join(format!("{name}-{label}-{shading:?}-{ci}"));
                        fa.save_png(&p.with_extension("lvl.png"), sightline::atomic::WritePolicy::default()).unwrap();
                        fb.save_png(&p.with_extension("bsp.png"), sightline::atomic::WritePolicy::default()).unwrap();
                    }
                    diff += fa.color.iter().zip(&fb.color).filter(|(x, y)| x != y).count();
                    total += fa.color.len();
                }
                let share = diff as f64 / total as f64;
                report.push(format!("{name} {label} {shading:?}: {:.4} %", share * 100.0));
                if share > limit {
                    failures.push(format!("{name} {label} {shading:?}: {:.4} % of pixels differ", share * 100.0));
                }
            }
        }
    }
    eprintln!("our BSP read back against our level:\n  {}", report.join("\n  "));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// `mapc build -o X.bsp` and its flags (issue 31 §1): the format from the extension or
/// `--format`, `--subdivide N|0`, the `bsp` object of `--json`, and what is refused.
#[test]
fn mapc_build_writes_bsp29_and_bsp2_with_its_flags() {
    let Some(maps) = shared_maps() else { return };
    let map = maps.iter().find(|m| m.ends_with("lq_start.map")).unwrap();
    let map = map.to_str().unwrap();
    let dir = scratch("mapc-bsp-flags");
    let out_path = |n: &str| dir.join(n).to_str().unwrap().to_string();
    let build = |extra: &[&str]| {
        let mut args = vec!["build", map, "--vis", "fast", "--light", "none", "--json"];
        args.extend_from_slice(extra);
        run("mapc", &args)
    };
    let json = |o: &std::process::Output| -> serde_json::Value {
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    // By extension: BSP29, subdivided at 240.
    let a = json(&build(&["-o", &out_path("a.bsp")]));
    assert_eq!(a["bsp"]["format"], "bsp29");
    assert!(a["bsp"]["subdivided_faces"].as_u64().unwrap() > 0);
    assert!(a["bsp"]["faces"].as_u64() > a["bsp"]["level_faces"].as_u64());
    assert!(a["bsp"]["clipnodes_hull1"].as_u64().unwrap() > 0 && a["bsp"]["clipnodes_hull2"].as_u64().unwrap() > 0);
    assert_eq!(info_json(&dir.join("a.bsp"))["format"], "bsp29");
    // --subdivide 0: faces whole; --format bsp2 whatever the extension.
    let b = json(&build(&["-o", &out_path("b.bsp"), "--subdivide", "0"]));
    assert_eq!(b["bsp"]["subdivided_faces"], 0);
    assert_eq!(b["bsp"]["faces"], b["bsp"]["level_faces"]);
    let c = json(&build(&["-o", &out_path("c.map.out"), "--format", "bsp2"]));
    assert_eq!(c["bsp"]["format"], "bsp2");
    assert_eq!(info_json(&dir.join("c.map.out"))["format"], "bsp2");
    // The same map either way: the lump counts agree.
    assert_eq!(a["bsp"]["lumps"], info_counts(&dir.join("a.bsp")));
    // --format lvl writes a level even to a .bsp name; bad values are refused with the reason.
    let d = json(&build(&["-o", &out_path("d.bsp"), "--format", "lvl"]));
    assert!(d["bsp"].is_null());
    assert!(!sightline::bspfile::is_bsp(&dir.join("d.bsp")));
    for (args, want) in [
        (vec!["--subdivide", "8", "-o", "e.bsp"], "16 to 240"),
        (vec!["--subdivide", "300", "-o", "e.bsp"], "300"),
        (vec!["--format", "bsp3", "-o", "e.bsp"], "bsp3"),
    ] {
        let mut full: Vec<String> = vec!["build".into(), map.into()];
        full.extend(args.iter().map(|s| if s.ends_with(".bsp") { out_path(s) } else { (*s).to_string() }));
        let refs: Vec<&str> = full.iter().map(String::as_str).collect();
        let o = run("mapc", &refs);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(want), "{args:?}: {err}");
        assert!(!dir.join("e.bsp").exists(), "{args:?}: wrote a file");
    }
}

/// `mapc info --json`'s counts as `{lump: count}`, the shape of `mapc build --json`'s `bsp.lumps`.
fn info_counts(path: &Path) -> serde_json::Value {
    let v = info_json(path);
    let mut m = serde_json::Map::new();
    for l in v["lumps"].as_array().unwrap() {
        m.insert(l["lump"].as_str().unwrap().to_string(), l["count"].clone());
    }
    serde_json::Value::Object(m)
}

/// A BSP read back collides through its clip hulls (it has no brushes) as our level does
/// through its brushes: seeded moves of the player's box (hull 1) and of a shambler's (hull 2)
/// on our BSP of each map, held to the same moves on our level. Both stop 1/32 unit short of
/// what they hit, so the ends must agree within 1/32 unit (plus rounding) along the surface's
/// normal, and both start in solid or neither. Where they may differ is where hull 1's bevels
/// cut a corner a brush's box test also cuts, by rounding: at most 2 moves of 400 (none did
/// when this was written: 3,200 of 3,200 agree).
#[test]
fn a_bsps_clip_hulls_collide_as_our_brushes_do() {
    use sightline::collide::{BoxShape, BspTracer, LevelTracer, Tracer};
    use sightline::compile::to_bsp::{level_to_bsp, ExportOptions};
    use sightline::glam::DVec3;
    let Some(maps) = shared_maps() else { return };
    let import = sightline::source::ImportOptions::default();
    let dir = scratch("bsp-hulls");
    let mut report = Vec::new();
    let mut failures = Vec::new();
    for name in ["lq_start", "id_e1m1", "id_dm3", "lq_e0m1"] {
        let path = maps.iter().find(|m| m.file_stem().unwrap() == name).unwrap();
        let (source, warnings) = sightline::source::load(path, None, &import).unwrap();
        let options = sightline::compile::CompileOptions {
            vis: sightline::vis::VisMode::Fast,
            light: sightline::compile::light::LightOptions::NONE,
            ..Default::default()
        };
        let (level, _) = sightline::compile::compile(&source, path, &options, warnings).unwrap();
        let export = level_to_bsp(&level, &ExportOptions::default()).unwrap();
        let bsp_path = dir.join(format!("{name}.bsp"));
        let version = export.bsp.version;
        std::fs::write(&bsp_path, sightline::bspfile::write(&export.bsp, version).unwrap()).unwrap();
        let (back, _) =
            sightline::load_level(&bsp_path, None, &import, &Default::default(), &sightline::compile::Quiet).unwrap();
        assert!(back.brushes.is_empty() && back.clip_hulls.is_some(), "{name}: read back with brushes or no hulls");
        let mut ours = BspTracer::new(&level);
        let mut theirs = LevelTracer::new(&back);
        assert!(matches!(theirs, LevelTracer::Hulls(_)), "{name}: the BSP does not collide through its hulls");
        let mut seed = 0x4855_4c4c_u64 ^ name.len() as u64;
        let mut next = move || {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let b = level.bounds;
        let boxes = [
            ("hull 1", BoxShape::new(DVec3::new(-16.0, -16.0, -24.0), DVec3::new(16.0, 16.0, 32.0))),
            ("hull 2", BoxShape::new(DVec3::new(-32.0, -32.0, -24.0), DVec3::new(32.0, 32.0, 64.0))),
        ];
        for (label, shape) in boxes {
            let (mut agree, mut moves, mut worst) = (0usize, 0usize, Vec::new());
            let mut tries = 0;
            while moves < 400 && tries < 200_000 {
                tries += 1;
                let p = DVec3::new(
                    b.min.x + (b.max.x - b.min.x) * next(),
                    b.min.y + (b.max.y - b.min.y) * next(),
                    b.min.z + (b.max.z - b.min.z) * next(),
                );
                if !level.leaves[level.point_leaf(p) as usize].contents.is_open() {
                    continue;
                }
                // Half the moves straight down (landing on floors), half anywhere.
                let q = if moves % 2 == 0 {
                    p - DVec3::Z * 256.0
                } else {
                    let d = DVec3::new(next() - 0.5, next() - 0.5, next() - 0.5).normalize_or_zero();
                    p + d * (64.0 + 960.0 * next())
                };
                let (a, t) = (ours.trace(p, q, &shape), theirs.trace(p, q, &shape));
                if a.start_solid && t.start_solid {
                    continue; // both inside a wall: nothing to compare
                }
                moves += 1;
                let ok = if a.start_solid != t.start_solid {
                    false
                } else if a.fraction >= 1.0 || t.fraction >= 1.0 {
                    // Both get there, or the one that stops does so within rounding of the end.
                    (a.fraction >= 1.0) == (t.fraction >= 1.0) || a.end.distance(t.end) <= 1.0 / 16.0
                } else {
                    let n = if a.normal == DVec3::ZERO { t.normal } else { a.normal };
                    (a.end - t.end).dot(n).abs() <= 1.0 / 32.0 + 0.01
                };
                if ok {
                    agree += 1;
                } else if worst.len() < 4 {
                    worst.push(format!("{p} -> {q}: brushes {a:?}, hulls {t:?}"));
                }
            }
            report.push(format!("{name} {label}: {agree}/{moves}"));
            if moves < 400 || agree + 2 < moves {
                failures.push(format!("{name} {label}: {agree}/{moves} moves agree: {worst:?}"));
            }
        }
    }
    eprintln!("clip hulls against our brushes (moves that agree):\n  {}", report.join("\n  "));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
