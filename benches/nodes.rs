//! Node-builder benchmark: our builder, zdbsp and glbsp on the same WADs, one table.
//!
//!     cargo bench --bench nodes -- [WAD ...] [--rounds N] [--out FILE.md] [--sweep] [--charts DIR] [--install]
//!
//! Default WADs: Freedoom's two IWADs. For each WAD:
//! - whole-WAD runs of each tool as a process (`mapc export-wad -j1`, `zdbsp`, `glbsp -n`),
//!   interleaved over `--rounds` rounds; wall and child CPU time, medians, ratio to zdbsp;
//! - per map: node-building time (ours measured in-process; zdbsp's own per-map report), and
//!   segs, splits, subsectors, max/avg depth read back from every tool's output WAD (and from
//!   the nodes the WAD shipped with);
//! - with `--sweep`: our builder over a grid of options, the Pareto front of splits vs depth.
//!
//! zdbsp and glbsp are Debian packages; `--install` runs `apt-get install zdbsp glbsp` if missing.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

use sightline_tools::chart;

use sightline::compile::export_wad::export_map;
use sightline::compile::NodeOptions;
use sightline::source::wad::{ShippedNodes, Wad};

#[derive(Clone, Copy, Default)]
struct Quality {
    segs: usize,
    splits: usize,
    subsectors: usize,
    depth_max: usize,
    depth_avg: f64,
}

fn quality(n: &ShippedNodes) -> Quality {
    let (depth_max, depth_avg) = n.depth();
    Quality { segs: n.segs.len(), splits: n.splits(), subsectors: n.subsectors.len(), depth_max, depth_avg }
}

/// Quality of every map of a WAD's nodes, by map name.
fn wad_quality(path: &Path) -> BTreeMap<String, Quality> {
    let wad = Wad::open(path).unwrap_or_else(|e| panic!("{e}"));
    wad.map_names()
        .into_iter()
        .filter_map(|m| {
            let dm = wad.read_map(&m).ok()?;
            Some((m, quality(dm.shipped.as_ref()?)))
        })
        .collect()
}

fn child_cpu() -> f64 {
    // SAFETY: getrusage only writes into the struct we pass.
    #[allow(unsafe_code)]
    unsafe {
        let mut u: libc::rusage = std::mem::zeroed();
        libc::getrusage(libc::RUSAGE_CHILDREN, &mut u);
        let t = |tv: libc::timeval| tv.tv_sec as f64 + tv.tv_usec as f64 * 1e-6;
        t(u.ru_utime) + t(u.ru_stime)
    }
}

/// Run a command; (wall seconds, child CPU seconds, stdout).
fn timed(cmd: &mut Command) -> (f64, f64, String) {
    let cpu0 = child_cpu();
    let t0 = Instant::now();
    let out = cmd.stderr(Stdio::null()).output().unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
    let wall = t0.elapsed().as_secs_f64();
    assert!(out.status.success(), "{cmd:?} failed");
    (wall, child_cpu() - cpu0, String::from_utf8_lossy(&out.stdout).into_owned())
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        f64::NAN
    } else {
        v[v.len() / 2]
    }
}

fn have(tool: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {tool}")])
        .stdout(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// zdbsp's per-map report: "----MAP01----" then "   0.012 seconds.".
fn zdbsp_map_times(stdout: &str) -> BTreeMap<String, f64> {
    let mut out = BTreeMap::new();
    let mut current: Option<String> = None;
    for line in stdout.lines() {
        let l = line.trim();
        if let Some(name) = l.strip_prefix("----").and_then(|s| s.strip_suffix("----")) {
            current = Some(name.to_string());
        } else if let (Some(name), Some(secs)) = (&current, l.strip_suffix(" seconds.")) {
            if let Ok(s) = secs.trim().parse::<f64>() {
                out.insert(name.clone(), s);
            }
            current = None;
        }
    }
    out
}

struct WadResult {
    name: String,
    table: String,
    summary: String,
    chart: Option<chart::Chart>,
}

fn bench_wad(wad_path: &Path, rounds: usize, scratch: &Path, sweep: bool) -> WadResult {
    let stem = wad_path.file_stem().unwrap().to_string_lossy().into_owned();
    let mapc = PathBuf::from(env!("CARGO_BIN_EXE_mapc"));
    let ours_out = scratch.join(format!("{stem}-ours.wad"));
    let z_out = scratch.join(format!("{stem}-zdbsp.wad"));
    let g_out = scratch.join(format!("{stem}-glbsp.wad"));
    let (mut ow, mut oc, mut zw, mut zc, mut gw, mut gc) = (vec![], vec![], vec![], vec![], vec![], vec![]);
    let mut z_times: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    let has_glbsp = have("glbsp");
    for round in 0..rounds {
        eprintln!("  {stem}: round {}/{rounds}", round + 1);
        // Interleaved: each round runs every tool once, in turn.
        let (w, c, _) =
            timed(Command::new(&mapc).args(["export-wad", "-j1", "--json"]).arg(wad_path).arg("-o").arg(&ours_out));
        ow.push(w);
        oc.push(c);
        let (w, c, text) = timed(Command::new("zdbsp").arg("-o").arg(&z_out).arg(wad_path));
        zw.push(w);
        zc.push(c);
        for (m, t) in zdbsp_map_times(&text) {
            z_times.entry(m).or_default().push(t);
        }
        if has_glbsp {
            let (w, c, _) = timed(Command::new("glbsp").args(["-q", "-xp", "-n"]).arg(wad_path).arg("-o").arg(&g_out));
            gw.push(w);
            gc.push(c);
        }
    }
    // Our per-map node-building time, in process (same rounds, median).
    let wad = Wad::open(wad_path).unwrap();
    let names = wad.map_names();
    let mut our_times: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for _ in 0..rounds {
        for m in &names {
            let dm = wad.read_map(m).unwrap();
            let t0 = Instant::now();
            let e = export_map(&wad, &dm, &NodeOptions::default()).unwrap();
            our_times.entry(m.clone()).or_default().push(t0.elapsed().as_secs_f64());
            std::hint::black_box(e);
        }
    }
    let ours = wad_quality(&ours_out);
    let zq = wad_quality(&z_out);
    let gq = if has_glbsp { wad_quality(&g_out) } else { BTreeMap::new() };
    let shipped = wad_quality(wad_path);

    let mut t = String::new();
    let _ = writeln!(t, "| map | ours ms | zdbsp ms | time ratio | ours segs / splits / ss / depth max, avg | zdbsp segs / splits / ss / depth | glbsp segs / splits / ss / depth | shipped splits / depth |");
    let _ = writeln!(t, "|---|---:|---:|---:|---|---|---|---|");
    let fmt = |q: Option<&Quality>| match q {
        Some(q) => format!("{} / {} / {} / {}, {:.1}", q.segs, q.splits, q.subsectors, q.depth_max, q.depth_avg),
        None => "—".into(),
    };
    let (mut sum_o, mut sum_z) = (0.0, 0.0);
    let mut tot: BTreeMap<&str, (usize, usize, usize, usize, usize)> = BTreeMap::new();
    for m in &names {
        let to = median(our_times.get_mut(m).map_or(&mut [][..], |v| &mut v[..])) * 1e3;
        let tz = median(z_times.get_mut(m).map_or(&mut [][..], |v| &mut v[..])) * 1e3;
        sum_o += to;
        sum_z += tz;
        let _ = writeln!(
            t,
            "| {m} | {to:.1} | {tz:.0} | {:.2} | {} | {} | {} | {} |",
            to / tz,
            fmt(ours.get(m)),
            fmt(zq.get(m)),
            fmt(gq.get(m)),
            shipped.get(m).map_or("—".into(), |q| format!("{} / {}", q.splits, q.depth_max)),
        );
        for (tool, q) in
            [("ours", ours.get(m)), ("zdbsp", zq.get(m)), ("glbsp", gq.get(m)), ("shipped", shipped.get(m))]
        {
            if let Some(q) = q {
                let e = tot.entry(tool).or_default();
                e.0 += q.segs;
                e.1 += q.splits;
                e.2 += q.subsectors;
                e.3 += q.depth_max;
                e.4 += 1;
            }
        }
    }
    let row = |tool: &str| {
        tot.get(tool).map_or("—".to_string(), |e| {
            format!("{} / {} / {} / mean max {:.2}", e.0, e.1, e.2, e.3 as f64 / e.4.max(1) as f64)
        })
    };
    let _ = writeln!(
        t,
        "| **total** | {sum_o:.0} | {sum_z:.0} | {:.2} | {} | {} | {} | {} |",
        sum_o / sum_z,
        row("ours"),
        row("zdbsp"),
        row("glbsp"),
        tot.get("shipped").map_or("—".into(), |e| format!(
            "{} / mean max {:.2}",
            e.1,
            e.3 as f64 / e.4.max(1) as f64
        )),
    );

    let (mow, moc, mzw, mzc) = (median(&mut ow), median(&mut oc), median(&mut zw), median(&mut zc));
    let (mgw, mgc) = (median(&mut gw), median(&mut gc));
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| whole WAD, one process | wall s (median of {rounds}) | CPU s | wall ratio to zdbsp | CPU ratio to zdbsp |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|");
    let _ = writeln!(s, "| ours (`mapc export-wad -j1`) | {mow:.3} | {moc:.3} | {:.2} | {:.2} |", mow / mzw, moc / mzc);
    let _ = writeln!(s, "| zdbsp | {mzw:.3} | {mzc:.3} | 1.00 | 1.00 |");
    if has_glbsp {
        let _ = writeln!(
            s,
            "| glbsp `-n` (also builds GL nodes) | {mgw:.3} | {mgc:.3} | {:.2} | {:.2} |",
            mgw / mzw,
            mgc / mzc
        );
    }
    let o = tot.get("ours").copied().unwrap_or_default();
    let z = tot.get("zdbsp").copied().unwrap_or_default();
    let sh = tot.get("shipped").copied().unwrap_or_default();
    let mean = |e: (usize, usize, usize, usize, usize)| e.3 as f64 / e.4.max(1) as f64;
    let _ = writeln!(
        s,
        "\nDominance check: time {} (CPU {:.2}× zdbsp), splits {} ({} vs shipped {}), mean max depth {} ({:.2} vs zdbsp {:.2}).",
        if moc <= mzc { "✔" } else { "✘" },
        moc / mzc,
        if o.1 <= sh.1 { "✔" } else { "✘" },
        o.1,
        sh.1,
        if mean(o) <= mean(z) { "✔" } else { "✘" },
        mean(o),
        mean(z)
    );
    let mut chart = None;
    if sweep {
        let rows = sweep_rows(&wad, &names);
        s.push_str(&sweep_table(&rows));
        let pt = |x: usize, y: f64, label: String| chart::Point { x: x as f64, y, label };
        let mut c = chart::Chart {
            title: format!("{stem}: node builders, splits vs depth"),
            x_label: "total splits".into(),
            y_label: "mean of per-map max depth".into(),
            ..chart::Chart::default()
        };
        for (k, vl) in [true, false].into_iter().enumerate() {
            c.series.push(chart::Series {
                name: format!("ours, {}", if vl { "vertex lines" } else { "seg lines only" }),
                colour: chart::colour(k),
                points: rows
                    .iter()
                    .filter(|r| r.0.vertex_lines == vl)
                    .map(|r| pt(r.1, r.2, format!("r{} w{}", r.0.max_side_ratio, r.0.split_weight)))
                    .collect(),
                line: false,
                labels: false,
            });
        }
        let all: Vec<chart::Point> = rows.iter().map(|r| pt(r.1, r.2, String::new())).collect();
        c.series.push(chart::Series {
            name: "Pareto front (ours)".into(),
            colour: [60, 60, 60],
            points: chart::pareto_front(&all),
            line: true,
            labels: false,
        });
        let d = NodeOptions::default();
        if let Some(r) = rows.iter().find(|r| r.0 == d) {
            c.series.push(chart::Series {
                name: "ours (default)".into(),
                colour: chart::colour(2),
                points: vec![pt(r.1, r.2, "default".into())],
                line: false,
                labels: true,
            });
        }
        c.series.push(chart::Series {
            name: "zdbsp".into(),
            colour: chart::colour(3),
            points: vec![pt(z.1, mean(z), "zdbsp".into())],
            line: false,
            labels: true,
        });
        c.series.push(chart::Series {
            name: "shipped".into(),
            colour: chart::colour(4),
            points: vec![pt(sh.1, mean(sh), "shipped".into())],
            line: false,
            labels: true,
        });
        if let Some(g) = tot.get("glbsp").copied() {
            c.series.push(chart::Series {
                name: "glbsp".into(),
                colour: chart::colour(5),
                points: vec![pt(g.1, mean(g), "glbsp".into())],
                line: false,
                labels: true,
            });
        }
        chart = Some(c);
    }
    WadResult { name: stem, table: t, summary: s, chart }
}

type SweepRow = (NodeOptions, usize, f64, f64);

/// Our builder over a grid of options: (options, total splits, mean max depth, node time ms).
fn sweep_rows(wad: &Wad, names: &[String]) -> Vec<SweepRow> {
    let maps: Vec<_> = names
        .iter()
        .map(|m| {
            let dm = wad.read_map(m).unwrap();
            sightline::source::wad::import::import_geometry(wad, &dm).unwrap().0
        })
        .collect();
    let mut rows = Vec::new();
    for vertex_lines in [true, false] {
        for ratio in [0.0, 0.7, 0.8, 0.85, 0.9, 0.95] {
            for (sw, bw) in [(100.0, 0.1), (8.0, 1.0), (2.0, 1.0)] {
                let o = NodeOptions {
                    split_weight: sw,
                    balance_weight: bw,
                    max_side_ratio: ratio,
                    vertex_lines,
                    ..NodeOptions::default()
                };
                let t0 = Instant::now();
                let (mut splits, mut depth) = (0usize, 0usize);
                for m in &maps {
                    let b = sightline::compile::nodes2d::build_nodes(m, &o);
                    splits += b.stats.splits;
                    depth += b.stats.depth_max;
                }
                rows.push((o, splits, depth as f64 / maps.len() as f64, t0.elapsed().as_secs_f64() * 1e3));
            }
        }
    }
    rows
}

fn sweep_table(rows: &[SweepRow]) -> String {
    let dominated =
        |a: &(NodeOptions, usize, f64, f64)| rows.iter().any(|b| b.1 <= a.1 && b.2 <= a.2 && (b.1 < a.1 || b.2 < a.2));
    let mut s = String::from("\nOption sweep (our builder; `ratio` 0 = no balance constraint):\n\n| vertex lines | ratio | split weight | balance weight | splits | mean max depth | node time ms | Pareto |\n|---|---:|---:|---:|---:|---:|---:|---|\n");
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {:.2} | {:.0} | {} |",
            r.0.vertex_lines,
            r.0.max_side_ratio,
            r.0.split_weight,
            r.0.balance_weight,
            r.1,
            r.2,
            r.3,
            if dominated(r) { "" } else { "front" }
        );
    }
    s
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| a != "--bench").collect();
    let mut wads = Vec::new();
    let (mut rounds, mut out, mut sweep, mut install) = (5usize, None::<PathBuf>, false, false);
    let mut chart_dir: Option<PathBuf> = None;
    let mut it = args.into_iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--rounds" => rounds = it.next().and_then(|v| v.parse().ok()).expect("--rounds N"),
            "--out" => out = it.next().map(PathBuf::from),
            "--sweep" => sweep = true,
            "--install" => install = true,
            "--charts" => chart_dir = it.next().map(PathBuf::from),
            _ => wads.push(PathBuf::from(a)),
        }
    }
    if wads.is_empty() {
        wads = ["freedoom1", "freedoom2"]
            .iter()
            .map(|w| PathBuf::from(format!("/usr/share/games/doom/{w}.wad")))
            .collect();
    }
    if install && (!have("zdbsp") || !have("glbsp")) {
        let ok = Command::new("apt-get")
            .args(["install", "-y", "-qq", "zdbsp", "glbsp"])
            .status()
            .is_ok_and(|s| s.success());
        assert!(ok, "apt-get install zdbsp glbsp failed");
    }
    assert!(have("zdbsp"), "zdbsp is not installed: apt-get install zdbsp (or pass --install)");
    let scratch = std::env::temp_dir().join(format!("sightline-nodebench-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).unwrap();
    let mut doc = String::from("# Node-builder benchmark\n\n");
    let _ = writeln!(
        doc,
        "Produced by `cargo bench --bench nodes{}` on {} ({} cores). Times: per-map columns are node building \
         alone (ours measured in process, zdbsp as it reports itself); the whole-WAD table times each tool as one \
         process reading the WAD, building every map and writing its output. Quality columns are read back from \
         each tool's output WAD by our reader.\n",
        if sweep { " -- --sweep" } else { "" },
        std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|c| c.lines().find(|l| l.starts_with("model name")).map(|l| l
                .split(':')
                .nth(1)
                .unwrap_or("")
                .trim()
                .to_string()))
            .unwrap_or_else(|| "this machine".into()),
        std::thread::available_parallelism().map_or(1, std::num::NonZero::get)
    );
    for w in &wads {
        assert!(w.is_file(), "{} is missing (apt-get install freedoom)", w.display());
        eprintln!("benchmarking {}", w.display());
        let r = bench_wad(w, rounds, &scratch, sweep);
        let _ = writeln!(doc, "## {}\n\n{}\n{}", r.name, r.summary, r.table);
        if let (Some(c), Some(dir)) = (&r.chart, &chart_dir) {
            for ext in ["svg", "png"] {
                let p = dir.join(format!("nodes-pareto-{}.{ext}", r.name));
                c.save(&p, 900, 560, sightline::atomic::WritePolicy::program(false))
                    .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
                eprintln!("wrote {}", p.display());
            }
            let _ = writeln!(doc, "![{0} Pareto chart](nodes-pareto-{0}.svg)\n", r.name);
        }
    }
    let _ = std::fs::remove_dir_all(&scratch);
    match out {
        Some(p) => {
            std::fs::write(&p, &doc).unwrap();
            eprintln!("wrote {}", p.display());
        }
        None => print!("{doc}"),
    }
}
