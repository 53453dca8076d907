//! Quake compile benchmark: the mapper's whole compile, `mapc build MAP.map -o MAP.bsp` (BSP,
//! clip hulls, full vis, full light, the BSP29 written), on every shared map, through the real
//! `mapc`, against the totals in ericw-tools' own logs (`../shared/quake3d/ericw-bsp/NAME.log`).
//!
//!     cargo bench --bench quake -- [--maps DIR] [--only a,b] [--runs N] [--out FILE.md]
//!
//! Per map: our wall time (the median of `--runs`, default 1) and its stages as `mapc --json`
//! reports them (the BSP stage: brushes, both tree builds, portals, outside fills; the hulls;
//! vis; light), the hulls against the BSP stage (issue 31: they must not double it), and
//! ericw-tools' qbsp, vis and light seconds read from their logs. Their logs come from another
//! run on another day (a shared 2-core machine, PROVENANCE.md), so the ratio is indicative; the
//! like-for-like ratio of the vis stages, measured side by side, is `cargo bench --bench vis`'s.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

mod common;
use common::maps_dir;

struct Args {
    maps: Option<PathBuf>,
    only: Vec<String>,
    runs: usize,
    out: Option<PathBuf>,
}

fn args() -> Args {
    let mut a = Args { maps: None, only: Vec::new(), runs: 1, out: None };
    let mut it = std::env::args().skip(1);
    while let Some(s) = it.next() {
        match s.as_str() {
            "--maps" => a.maps = it.next().map(PathBuf::from),
            "--only" => a.only = it.next().unwrap_or_default().split(',').map(str::to_string).collect(),
            "--runs" => a.runs = it.next().and_then(|t| t.parse().ok()).filter(|&n| n > 0).expect("--runs N"),
            "--out" => a.out = it.next().map(PathBuf::from),
            "--bench" => {}
            other => panic!("unknown argument {other}"),
        }
    }
    a
}

/// ericw-tools' elapsed seconds from a log holding qbsp's, vis's and light's output in turn:
/// their "N seconds elapsed" / "Ns elapsed" lines, in that order.
fn ericw_seconds(log: &Path) -> Option<[f64; 3]> {
    let text = std::fs::read_to_string(log).ok()?;
    let secs: Vec<f64> = text
        .lines()
        .filter(|l| l.trim_end().ends_with("elapsed"))
        .filter_map(|l| l.split_whitespace().next()?.trim_end_matches('s').parse().ok())
        .collect();
    (secs.len() == 3).then(|| [secs[0], secs[1], secs[2]])
}

/// One compile of ours: wall seconds and the JSON report.
fn compile(mapc: &str, map: &Path, out: &Path, textures: &Path) -> (f64, serde_json::Value) {
    let t0 = Instant::now();
    let o = Command::new(mapc)
        .arg("build")
        .arg(map)
        .arg("-o")
        .arg(out)
        .arg("--wad-path")
        .arg(textures)
        .args(["--force", "--json"])
        .output()
        .expect("run mapc");
    let wall = t0.elapsed().as_secs_f64();
    assert!(o.status.success(), "mapc build {}: {}", map.display(), String::from_utf8_lossy(&o.stderr));
    (wall, serde_json::from_slice(&o.stdout).expect("mapc --json"))
}

fn main() {
    let a = args();
    let dir = maps_dir(a.maps.clone());
    let shared = dir.parent().expect("maps folder has a parent");
    let (textures, ericw) = (shared.join("textures"), shared.join("ericw-bsp"));
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "map"))
        .filter(|p| a.only.is_empty() || a.only.iter().any(|o| p.file_stem().unwrap().to_string_lossy() == *o))
        .collect();
    paths.sort();
    let mapc = env!("CARGO_BIN_EXE_mapc");
    let scratch = std::env::temp_dir().join(format!("sightline-quake-bench-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).unwrap();
    let mut rows = String::new();
    let (mut ours_total, mut theirs_total) = (0.0, 0.0);
    let mut e1m1 = None;
    for p in &paths {
        let name = p.file_stem().unwrap().to_string_lossy().to_string();
        let out = scratch.join(format!("{name}.bsp"));
        let mut runs: Vec<(f64, serde_json::Value)> = (0..a.runs).map(|_| compile(mapc, p, &out, &textures)).collect();
        runs.sort_by(|x, y| x.0.total_cmp(&y.0));
        let (wall, json) = runs.swap_remove(runs.len() / 2);
        let stage = |k: &str| json["stages_ms"][k].as_f64().unwrap_or(0.0);
        let bsp_ms: f64 = ["brushes", "bsp", "portals", "outside", "rebuild bsp", "rebuild portals", "rebuild outside"]
            .iter()
            .map(|k| stage(k))
            .sum();
        let hulls_ms = json["bsp"]["hulls_ms"].as_f64().unwrap_or(0.0);
        let (vis_s, light_s) = (stage("vis") / 1e3, stage("light") / 1e3);
        let theirs = ericw_seconds(&ericw.join(format!("{name}.log")));
        let cell = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{v:.2}"));
        let their_sum = theirs.map(|t| t.iter().sum::<f64>());
        if let Some(t) = their_sum {
            ours_total += wall;
            theirs_total += t;
        }
        if name == "id_e1m1" {
            e1m1 = Some((wall, bsp_ms, hulls_ms));
        }
        let _ = writeln!(
            rows,
            "| {name} | {} | {bsp_ms:.0} | {hulls_ms:.0} | {:.1}× | {vis_s:.2} | {light_s:.2} | {wall:.2} | {} | {} | {} | {} | {} |",
            json["brushes"],
            hulls_ms / bsp_ms.max(1e-9),
            cell(theirs.map(|t| t[0])),
            cell(theirs.map(|t| t[1])),
            cell(theirs.map(|t| t[2])),
            cell(their_sum),
            their_sum.map_or("–".to_string(), |t| format!("{:.2}×", wall / t)),
        );
        eprintln!(
            "{name}: {wall:.2} s (BSP {bsp_ms:.0} ms, hulls {hulls_ms:.0} ms, vis {vis_s:.2} s, light {light_s:.2} s)"
        );
    }
    let _ = std::fs::remove_dir_all(&scratch);
    let mut md = String::from("# Quake compile benchmark\n\n");
    let _ = writeln!(
        md,
        "`cargo bench --bench quake -- --out docs/quake-compile-benchmark.md`: `mapc build MAP.map -o MAP.bsp --wad-path \
         textures` (BSP, hulls 1 and 2, full vis, full light, BSP29 written) on {} map(s) from `{}`, {} run(s) each \
         (median), against ericw-tools' qbsp, vis and light seconds from their logs in `ericw-bsp/`.\n",
        paths.len(),
        dir.display(),
        a.runs
    );
    md.push_str(
        "| map | brushes | BSP stage ms | hulls ms | hulls / BSP | vis s | light s | ours s | ericw qbsp s | ericw vis s | \
         ericw light s | ericw s | ours / ericw |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    md.push_str(&rows);
    let _ = writeln!(
        md,
        "\nTotals over the maps ericw-tools compiled: ours {ours_total:.1} s, ericw-tools {theirs_total:.1} s ({:.2}×).\n",
        ours_total / theirs_total.max(1e-9)
    );
    if let Some((wall, bsp, hulls)) = e1m1 {
        let _ = writeln!(
            md,
            "Targets (issue 31 §5), id_e1m1: the whole compile {wall:.2} s (≤ 3 s on 2 cores: {}); the hulls {hulls:.0} ms \
             against the BSP stage's {bsp:.0} ms (must not double it: {}).\n",
            if wall <= 3.0 { "met" } else { "not met" },
            if hulls <= bsp { "met" } else { "not met" }
        );
    }
    md.push_str(
        "*BSP stage*: brushes, the first and the rebuilt tree, their portals and outside fills (qbsp's CSG, BSP and \
         outside fill). *hulls*: clip hulls 1 and 2 of the world and hulls 0–2 of every brush model, each hull's \
         tree built in parallel (qbsp builds them one after another). *ours s*: wall time of the whole `mapc` run, \
         reading the map and writing the BSP included. ericw-tools' seconds are their own logs' (another run, \
         another day, a loaded machine: PROVENANCE.md), so *ours / ericw* is indicative only; the vis stages \
         measured side by side are in docs/vis-benchmark.md.\n",
    );
    match &a.out {
        Some(path) => {
            std::fs::write(path, &md).unwrap();
            eprintln!("wrote {}", path.display());
        }
        None => print!("{md}"),
    }
}
