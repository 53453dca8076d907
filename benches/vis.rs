//! PVS benchmark: the shared Quake maps through BSP + portals, then the fast and the full PVS,
//! one table with ericw-tools' figures (quoted from the 3D-levels issue) as the anchor.
//!
//!     cargo bench --bench vis -- [--maps DIR] [--only a,b] [--quick] [--threads N] [--out FILE.md]
//!
//! Per map: brushes; BSP + portals time (the whole compile without vis: brushes, both tree
//! builds, portals, outside fill, faces, collision); fast and full PVS time; clusters; one-way
//! portals; mean visible clusters (fast, full); tightness (faces a ray-cast sphere sees / faces the
//! PVS admits, mean over seeded cameras — a figure any PVS can be given); compressed PVS bytes.
//! ericw-tools is not packaged, so its times are quoted, not re-measured: ratios against them
//! compare runs on different days, and say so. `--quick` leaves out lqdm13 and lq_e4m4 (about
//! half a minute of full vis each here) and the Doom rows: freedoom2 MAP12's unbudgeted PVS and
//! `mapc build freedoom2.wad --all`, timed through the real `mapc` against the targets.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use sightline::compile::{compile, run_vis, CompileOptions};
use sightline::source::{load, Source};
use sightline::vis::check::{check_rays, tightness};
use sightline::vis::{Budget, VisMode};

/// ericw-tools on the machine, 2 threads: (map, brushes, qbsp s, vis full s).
/// (map, brushes, qbsp seconds, vis seconds (low, high)).
type Anchor = (&'static str, &'static str, Option<f64>, Option<(f64, f64)>);
const ANCHORS: [Anchor; 5] = [
    ("id_e1m1", "1,257", Some(2.40), Some((3.95, 3.95))),
    ("id_e3m5", "2,012", Some(4.29), Some((8.67, 8.67))),
    ("lq_lqdm13", "246", None, Some((21.0, 21.0))),
    ("lq_e4m4", "3,977", Some(19.2), Some((213.0, 312.0))),
    ("ew_retrojam1_ericw", "", None, Some((45.0, 45.0))),
];

mod common;
use common::maps_dir;

struct Args {
    maps: Option<PathBuf>,
    only: Vec<String>,
    quick: bool,
    threads: usize,
    out: Option<PathBuf>,
}

fn args() -> Args {
    let mut a = Args { maps: None, only: Vec::new(), quick: false, threads: 2, out: None };
    let mut it = std::env::args().skip(1);
    while let Some(s) = it.next() {
        match s.as_str() {
            "--maps" => a.maps = it.next().map(PathBuf::from),
            "--only" => a.only = it.next().unwrap_or_default().split(',').map(str::to_string).collect(),
            "--quick" => a.quick = true,
            "--threads" => a.threads = it.next().and_then(|t| t.parse().ok()).expect("--threads N"),
            "--out" => a.out = it.next().map(PathBuf::from),
            "--bench" => {}
            other => panic!("unknown argument {other}"),
        }
    }
    a
}

fn main() {
    let a = args();
    let dir = maps_dir(a.maps.clone());
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "map"))
        .collect();
    paths.sort();
    let stem = |p: &PathBuf| p.file_stem().unwrap().to_string_lossy().into_owned();
    paths.retain(|p| a.only.is_empty() || a.only.iter().any(|o| stem(p).contains(o.as_str())));
    if a.quick {
        paths.retain(|p| !["lq_lqdm13", "lq_e4m4"].contains(&stem(p).as_str()));
    }
    let pool = rayon::ThreadPoolBuilder::new().num_threads(a.threads).build().unwrap();
    let mut table = String::new();
    let _ = writeln!(
        table,
        "| map | brushes | BSP+portals ms | qbsp s (anchor) | ratio | vis fast s | vis full s | ericw vis s (anchor) | ratio | clusters | portals | visible fast | visible full | tightness fast | tightness full | PVS bytes |"
    );
    let _ = writeln!(table, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let (mut sum_bsp, mut sum_qbsp, mut sum_vis, mut sum_ericw) = (0.0, 0.0, 0.0, 0.0);
    // ericw-tools' own BSPs of the same maps, beside them: their PVS and ours held to the same
    // rays and measured by the same cameras, in this run.
    let ericw_dir = dir.parent().map(|d| d.join("ericw-bsp"));
    let mut ericw_table = String::new();
    let _ = writeln!(
        ericw_table,
        "| map | their leaves | their visible | their misses | their tightness | our vis on their tree s | our visible | our misses | our tightness | ours / theirs | our level's tightness | ours / theirs |"
    );
    let _ = writeln!(ericw_table, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for path in &paths {
        let name = stem(path);
        eprintln!("{name} ...");
        let (source, warnings) = load(path, None, &Default::default()).unwrap_or_else(|e| panic!("{e}"));
        let brushes = match &source {
            Source::Map3D(m) => m.brushes.len(),
            Source::Map2D(_) => 0,
        };
        // No light stage: the BSP + portals column is the compile qbsp does, not light's.
        let opts = CompileOptions {
            vis: VisMode::None,
            light: sightline::compile::light::LightOptions::NONE,
            ..CompileOptions::default()
        };
        let t = Instant::now();
        let (level, mut report) =
            pool.install(|| compile(&source, path, &opts, warnings)).unwrap_or_else(|e| panic!("{e}"));
        let bsp_ms = t.elapsed().as_secs_f64() * 1e3;
        let mut fast = level.clone();
        let mut full = level;
        let t = Instant::now();
        pool.install(|| run_vis(&mut fast, &mut report, VisMode::Fast, Budget::UNLIMITED, &|_, _| {}));
        let fast_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        pool.install(|| run_vis(&mut full, &mut report, VisMode::Full, Budget::UNLIMITED, &|_, _| {}));
        let full_s = t.elapsed().as_secs_f64();
        let v = report.vis.clone().unwrap();
        let tf = tightness(&fast, 8, 11, 64, 32);
        let tt = tightness(&full, 8, 11, 64, 32);
        let anchor = ANCHORS.iter().find(|x| x.0 == name);
        let qbsp = anchor.and_then(|x| x.2);
        let ericw = anchor.and_then(|x| x.3);
        let fmt_ratio = |ours: f64, theirs: Option<f64>| theirs.map_or("–".into(), |t| format!("{:.2}×", ours / t));
        let ericw_txt =
            ericw.map_or("–".into(), |(lo, hi)| if lo == hi { format!("{lo}") } else { format!("{lo}–{hi}") });
        let ericw_ratio = ericw.map_or("–".into(), |(lo, hi)| {
            if lo == hi {
                format!("{:.2}×", full_s / lo)
            } else {
                format!("{:.2}–{:.2}×", full_s / hi, full_s / lo)
            }
        });
        if let Some(q) = qbsp {
            sum_bsp += bsp_ms / 1e3;
            sum_qbsp += q;
        }
        if let Some((lo, hi)) = ericw {
            sum_vis += full_s;
            sum_ericw += (lo + hi) / 2.0;
        }
        let _ = writeln!(
            table,
            "| {name} | {brushes} | {bsp_ms:.0} | {} | {} | {fast_s:.2} | {full_s:.2} | {ericw_txt} | {ericw_ratio} | {} | {} | {:.1} | {:.1} | {:.3} | {:.3} | {} |",
            qbsp.map_or("–".into(), |q| format!("{q}")),
            fmt_ratio(bsp_ms / 1e3, qbsp),
            v.clusters,
            v.portals,
            v.mean_visible_fast,
            v.mean_visible,
            tf.ratio,
            tt.ratio,
            v.compressed_bytes
        );
        eprintln!(
            "{name}: bsp {bsp_ms:.0} ms, fast {fast_s:.2} s, full {full_s:.2} s, tightness {:.3} / {:.3}",
            tf.ratio, tt.ratio
        );
        let theirs = ericw_dir.as_ref().map(|d| d.join(format!("{name}.bsp"))).filter(|p| p.is_file());
        if let Some(bsp) = theirs {
            let (theirs, _) = sightline::load_level(
                &bsp,
                None,
                &Default::default(),
                &CompileOptions::default(),
                &sightline::compile::Quiet,
            )
            .unwrap_or_else(|e| panic!("{e}"));
            // Our full vis on their tree (their leaves and faces, the portals made from it):
            // the same faces on both sides, so tightness compares face for face.
            let mut ours = theirs.clone();
            let mut r = sightline::compile::CompileReport::default();
            let t = Instant::now();
            pool.install(|| run_vis(&mut ours, &mut r, VisMode::Full, Budget::UNLIMITED, &|_, _| {}));
            let ours_s = t.elapsed().as_secs_f64();
            let mean_visible = |l: &sightline::level::Level| {
                let p = l.pvs.as_ref().unwrap();
                let n = p.clusters.max(1);
                (0..p.clusters).map(|c| p.row(c).count()).sum::<usize>() as f64 / f64::from(n)
            };
            let (rt, ro) = (check_rays(&theirs, 10_000, 1), check_rays(&ours, 10_000, 1));
            let (te, to) = (tightness(&theirs, 8, 11, 64, 32), tightness(&ours, 8, 11, 64, 32));
            let _ = writeln!(
                ericw_table,
                "| {name} | {} | {:.1} | {} | {:.3} | {ours_s:.2} | {:.1} | {} | {:.3} | {:.2} | {:.3} | {:.2} |",
                sightline::level::pvs::cluster_count(&theirs),
                mean_visible(&theirs),
                rt.misses,
                te.ratio,
                mean_visible(&ours),
                ro.misses,
                to.ratio,
                to.ratio / te.ratio,
                tt.ratio,
                tt.ratio / te.ratio
            );
        }
    }
    let mut doc = String::new();
    let _ = writeln!(doc, "# PVS benchmark\n");
    let _ = writeln!(
        doc,
        "`cargo bench --bench vis -- {}` on {} thread(s), {} map(s) from `{}`.\n",
        std::env::args().skip(1).filter(|s| s != "--bench").collect::<Vec<_>>().join(" "),
        a.threads,
        paths.len(),
        dir.display()
    );
    doc.push_str(&table);
    let _ = writeln!(
        doc,
        "\nTotals over the maps with an anchor: BSP+portals {sum_bsp:.2} s vs qbsp {sum_qbsp:.2} s ({:.2}×); \
         full vis {sum_vis:.1} s vs ericw vis {sum_ericw:.1} s ({:.2}×, ranges at their midpoint).\n",
        if sum_qbsp > 0.0 { sum_bsp / sum_qbsp } else { 0.0 },
        if sum_ericw > 0.0 { sum_vis / sum_ericw } else { 0.0 }
    );
    doc.push_str(
        "Anchors: ericw-tools qbsp + vis with 2 threads, as quoted in the 3D-levels issue (not packaged, so not \
         re-run here: the ratios compare different runs). Our BSP+portals column is the whole compile without vis \
         (qbsp's figure likewise includes its CSG, faces and outside fill, but also writes a .bsp with lighting-ready \
         faces). *visible*: mean clusters in a cluster's PVS. *tightness*: at 8 seeded cameras, the faces a \
         64×32 sphere of rays sees over the faces of the leaves the PVS admits (1.0 = perfect; ray sampling \
         misses tiny faces, so it slightly understates). Clusters differ from qbsp's leaves (our rebuilt tree \
         has fewer, larger leaves), so cluster counts do not compare across compilers; tightness does.\n",
    );
    if ericw_table.lines().count() > 2 {
        let _ = writeln!(doc, "\n## Our PVS against ericw-tools' on its own BSPs\n");
        doc.push_str(&ericw_table);
        doc.push_str(
            "\nericw-tools 2.0.0-alpha9's BSPs of the same maps (`../shared/quake3d/ericw-bsp/`, read as levels: their \
             tree, leaves and visdata as they are), checked in this run by the same check as ours: 10,000 seeded rays \
             (`vischeck pvs`: a leaf a ray enters that the PVS excludes is a miss) and the tightness above at the same \
             8 seeded cameras. *our vis on their tree*: our full vis (`mapc vis NAME.bsp -o OUT.lvl`) over the portals \
             made from their tree, so both PVSs cover the same leaves and faces and *visible* (mean leaves in a leaf's \
             PVS) and tightness compare like for like (their vis time is in the folder's PROVENANCE.md, another run). \
             *our level's tightness*: our own compile's PVS, measured on our own faces (theirs are split by their \
             leaves, ours by our tree), so that ratio is not face for face.\n",
        );
    }
    doc.push_str(&doom_section(a.quick));
    match &a.out {
        Some(p) => {
            std::fs::write(p, &doc).unwrap();
            eprintln!("wrote {}", p.display());
        }
        None => print!("{doc}"),
    }
}

/// The Doom targets, through the real `mapc` (the README's commands): freedoom2 MAP12's full PVS
/// unbudgeted (≤ 2 s) and the whole WAD with the default settings (≤ 15 s), 2 cores.
fn doom_section(quick: bool) -> String {
    let dir = std::env::var_os("SIGHTLINE_FREEDOOM_DIR")
        .map_or_else(|| PathBuf::from("/usr/share/games/doom"), PathBuf::from);
    let wad = dir.join("freedoom2.wad");
    let mut out = String::from("\n## Doom (freedoom2, through `mapc`)\n\n");
    if quick || !wad.is_file() {
        let why = if quick { "--quick" } else { "freedoom2.wad not found (apt-get install freedoom)" };
        eprintln!("Doom rows: SKIPPED ({why})");
        let _ = writeln!(out, "SKIPPED: {why}.");
        return out;
    }
    let mapc = env!("CARGO_BIN_EXE_mapc");
    let scratch = std::env::temp_dir().join(format!("sightline-vis-bench-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&scratch);
    std::fs::create_dir_all(&scratch).unwrap();
    let run = |args: &[&str]| {
        let t = Instant::now();
        let o = std::process::Command::new(mapc).args(args).output().expect("run mapc");
        assert!(o.status.success(), "mapc {args:?}: {}", String::from_utf8_lossy(&o.stderr));
        (t.elapsed().as_secs_f64(), String::from_utf8_lossy(&o.stdout).into_owned())
    };
    let w = wad.to_str().unwrap();
    let m12 = scratch.join("map12.lvl");
    let (_, json) = run(&["build", w, "--map", "MAP12", "--vis-budget", "0", "--json", "-o", m12.to_str().unwrap()]);
    let v: serde_json::Value = serde_json::from_str(json.trim()).expect("mapc --json");
    let vis_s = v["vis"]["time_ms"].as_f64().unwrap_or(f64::NAN) / 1e3;
    let all = scratch.join("all");
    let (all_s, _) = run(&["build", w, "--all", "-o", all.to_str().unwrap()]);
    let _ = std::fs::remove_dir_all(&scratch);
    let verdict = |x: f64, target: f64| if x <= target { "met" } else { "not met" };
    let _ = writeln!(out, "| run | command | time | target |");
    let _ = writeln!(out, "|---|---|---:|---|");
    let _ = writeln!(
        out,
        "| MAP12 full PVS | `mapc build freedoom2.wad --map MAP12 --vis-budget 0` | vis {vis_s:.2} s | ≤ 2 s: {} |",
        verdict(vis_s, 2.0)
    );
    let _ = writeln!(
        out,
        "| every map, default settings | `mapc build freedoom2.wad --all -o DIR` | {all_s:.2} s | ≤ 15 s: {} |",
        verdict(all_s, 15.0)
    );
    eprintln!("Doom: MAP12 vis {vis_s:.2} s, --all {all_s:.2} s");
    out
}
