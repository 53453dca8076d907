//! Every map in `maps/` compiles into a sound level: convex leaves, every seg in exactly one
//! leaf, subsectors tiling the sectors exactly, portals that pair up; compiles are deterministic;
//! the generated maps match their generator.

use sightline::compile::nodes2d::build_nodes;
use sightline::compile::subsectors::{build_subsectors, EdgeKind};
use sightline::compile::NodeOptions;
use sightline::source::{load, Source};

use super::helpers::{assert_leaves_convex, compile, map_files, root, run, scratch};

use sightline_mapgen::gen2d as gen;

const EPS: f64 = 1e-6;
#[test]
fn every_map_compiles_into_sound_levels() {
    for path in map_files() {
        let name = path.display().to_string();
        let (level, report) = compile(&path);
        assert_eq!(report.warnings, 0, "{name}: {:?}", report.warning_list);
        assert_eq!(report.segs_lost, 0, "{name}: segs lost");
        assert_eq!(report.unmatched_edges, 0, "{name}: edges without a neighbour");
        assert_eq!(report.degenerate_subsectors, 0, "{name}: degenerate subsectors");
        assert!(report.nodes + 1 == report.leaves, "{name}: a binary tree has one more leaf than nodes");
        assert!(report.depth_max >= 1 || report.leaves == 1, "{name}");
        let open = level.leaves.iter().filter(|l| l.contents.is_open()).count();
        assert!(report.portals > 0 || open <= 1, "{name}: no portals between its {open} open leaves");
        level.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_leaves_convex(&level, &name);
        let start = level.player_start.eye;
        assert!(level.leaves[level.point_leaf(start) as usize].contents.is_open(), "{name}: player start in solid");
        // The stored PVS is never bigger than its rows (stored raw when coding does not pay).
        if let Some(pvs) = &level.pvs {
            let stored = pvs.data.len() + 4 * pvs.offsets.len();
            let raw = pvs.row_bytes() * pvs.clusters as usize;
            assert!(stored <= raw, "{name}: PVS stored in {stored} bytes, {raw} raw");
        }
    }
}

/// Sum of a sector boundary's signed area (clockwise boundaries, so negated).
fn sector_areas(map: &sightline::source::Map2D) -> f64 {
    map.sector_boundaries()
        .iter()
        .map(|edges| {
            -edges
                .iter()
                .map(|e| {
                    let (a, b) = (map.vertex(e.from), map.vertex(e.to));
                    a.x * b.y - b.x * a.y
                })
                .sum::<f64>()
                * 0.5
        })
        .sum()
}

#[test]
fn subsectors_are_convex_and_tile_the_sectors_exactly() {
    let mut checked = 0;
    for path in map_files() {
        let name = path.display().to_string();
        let (source, _) = load(&path, None, &Default::default()).unwrap_or_else(|e| panic!("{e}"));
        // Subsectors are the 2D node builder's output; brush maps have none.
        let Source::Map2D(map) = source else { continue };
        checked += 1;
        let mut bsp = build_nodes(&map, &NodeOptions::default());
        let (polys, stats) = build_subsectors(&mut bsp);
        assert_eq!(stats.segs_lost, 0, "{name}");
        // Every seg is in exactly one subsector, and appears as exactly one stretch of boundary.
        let mut owner = vec![usize::MAX; bsp.segs.len()];
        for (s, ss) in bsp.subsectors.iter().enumerate() {
            for i in ss.first_seg..ss.first_seg + ss.seg_count {
                assert_eq!(owner[i as usize], usize::MAX, "{name}: seg {i} in two subsectors");
                owner[i as usize] = s;
            }
            for e in &polys[s].edges {
                if let EdgeKind::Seg(i) = e {
                    assert_eq!(owner[*i as usize], s, "{name}: subsector {s} has a boundary on another's seg");
                }
            }
        }
        assert!(owner.iter().all(|&o| o != usize::MAX), "{name}: a seg is in no subsector");
        // Polygons convex (clockwise) and together exactly as large as the sectors.
        let mut area = 0.0;
        for (s, p) in polys.iter().enumerate() {
            let pts: Vec<_> = p.vertices.iter().map(|&v| bsp.vertices[v as usize]).collect();
            let n = pts.len();
            assert!(n >= 3, "{name}: subsector {s} has no polygon");
            for k in 0..n {
                let (a, b, c) = (pts[k], pts[(k + 1) % n], pts[(k + 2) % n]);
                let turn = (b - a).perp_dot(c - b);
                assert!(turn <= EPS, "{name}: subsector {s} is not convex (turn {turn})");
            }
            area -= (0..n).map(|k| pts[k].perp_dot(pts[(k + 1) % n])).sum::<f64>() * 0.5;
        }
        let expect = sector_areas(&map);
        assert!((area - expect).abs() <= 1e-6 * expect, "{name}: subsectors cover {area}, sectors {expect}");
    }
    assert!(checked >= 4, "only {checked} 2D maps checked");
}

#[test]
fn compiling_twice_gives_identical_bytes() {
    let dir = scratch("determinism");
    for path in map_files() {
        let (a, _) = super::helpers::compile_fresh(&path);
        let (b, _) = super::helpers::compile_fresh(&path);
        assert_eq!(sightline::level::io::to_bytes(&a), sightline::level::io::to_bytes(&b), "{}", path.display());
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        let (o1, o2) = (dir.join(format!("{stem}-1.lvl")), dir.join(format!("{stem}-2.lvl")));
        for o in [&o1, &o2] {
            let out = run("mapc", &["build", path.to_str().unwrap(), "-o", o.to_str().unwrap()]);
            assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        }
        assert_eq!(std::fs::read(&o1).unwrap(), std::fs::read(&o2).unwrap(), "{}: mapc output differs", path.display());
    }
}

#[test]
fn saved_levels_load_back_identically() {
    for path in map_files() {
        let (level, _) = compile(&path);
        let bytes = sightline::level::io::to_bytes(&level);
        let back = sightline::level::io::from_bytes(&bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(back, level, "{}", path.display());
    }
}

#[test]
fn generated_maps_match_their_generator() {
    for (file, map) in gen::all() {
        let path = root().join("maps").join(file);
        let committed = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(
            committed,
            map.to_ron(),
            "{file} differs from tools/mapgen/src/gen2d.rs: run `cargo run --example gen-maps`"
        );
    }
}

#[test]
fn mapc_json_has_the_documented_keys() {
    let dir = scratch("mapc-json");
    let out_path = dir.join("courtyard.lvl");
    let out = run("mapc", &["build", "maps/courtyard.ron", "-o", out_path.to_str().unwrap(), "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    for key in ["nodes", "leaves", "segs", "splits", "depth_max", "depth_avg", "time_ms"] {
        assert!(v.get(key).is_some_and(|x| x.is_number()), "build --json lacks {key}: {v}");
    }
    let out = run("mapc", &["info", out_path.to_str().unwrap(), "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let i: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    for key in
        ["nodes", "leaves", "segs", "splits", "depth_max", "depth_avg", "time_ms", "load_ms", "bounds", "player_start"]
    {
        assert!(i.get(key).is_some(), "info --json lacks {key}: {i}");
    }
    for key in ["nodes", "leaves", "segs", "splits", "depth_max"] {
        assert_eq!(i[key], v[key], "info and build disagree on {key}");
    }
    let ps = i["player_start"].as_array().expect("array");
    assert_eq!(ps.len(), 4);
    assert_eq!(ps[2].as_f64(), Some(41.0), "eye height above a floor at 0");
}

#[test]
fn the_level_format_doc_states_the_record_sizes_the_code_uses() {
    let doc = std::fs::read_to_string(root().join("docs/level-format.md")).unwrap();
    let version = format!("version {}", sightline::level::io::VERSION);
    assert!(doc.lines().next().unwrap().contains(&version), "docs/level-format.md's title does not say {version}");
    for (tag, size) in sightline::level::io::records::RECORD_SIZES {
        let row = doc
            .lines()
            .find(|l| l.starts_with(&format!("| `{tag}` |")))
            .unwrap_or_else(|| panic!("docs/level-format.md has no row for section {tag}"));
        let stated = row.trim_end_matches('|').rsplit('|').next().unwrap().trim();
        let stated = stated.trim_start_matches("≥ ");
        assert_eq!(stated, size.to_string(), "docs/level-format.md: section {tag} says {stated}, the code uses {size}");
    }
}
