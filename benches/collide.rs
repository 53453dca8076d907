//! Trace benchmark: the BSP tracer against the brute-force reference on the same seeded sweeps.
//!
//!     cargo bench --bench collide -- [LEVEL[:MAP] ...] [--rounds N] [--out FILE.md]
//!
//! Default levels: our maps, Freedoom's largest (freedoom2 MAP12), and the shared Quake maps
//! when they compile. Two workloads: player-sized moves of one tick (up to 16 units, as
//! movement makes) and long sweeps (up to 512 units). Rounds interleave the two tracers;
//! medians are reported with the ratio.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use sightline::collide::trace::{BoxShape, BruteForceTracer, BspTracer, Tracer};
use sightline::glam::DVec3;
use sightline::level::Level;
use sightline::rng::Rng;

fn sweeps(level: &Level, n: usize, max_len: f64, seed: u64) -> Vec<(DVec3, DVec3)> {
    let mut rng = Rng::new(seed);
    let cams = sightline::render::cameras::random_cameras(level, n, seed);
    cams.iter()
        .map(|c| {
            let dir = DVec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-0.3, 0.3)).normalize_or_zero();
            let start = c.position - DVec3::Z * 30.0;
            (start, start + dir * rng.range(0.0, max_len))
        })
        .collect()
}

fn time_us(t: &mut dyn Tracer, work: &[(DVec3, DVec3)], shape: &BoxShape) -> f64 {
    let t0 = Instant::now();
    let mut acc = 0.0;
    for (a, b) in work {
        acc += t.trace(*a, *b, shape).fraction;
    }
    std::hint::black_box(acc);
    t0.elapsed().as_secs_f64() * 1e6 / work.len() as f64
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| a != "--bench").collect();
    let (mut rounds, mut out, mut inputs) = (5usize, None::<PathBuf>, Vec::<String>::new());
    let mut it = args.into_iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--rounds" => rounds = it.next().and_then(|v| v.parse().ok()).expect("--rounds N"),
            "--out" => out = it.next().map(PathBuf::from),
            _ => inputs.push(a),
        }
    }
    if inputs.is_empty() {
        let root = env!("CARGO_MANIFEST_DIR");
        for m in ["room", "pillars", "sectors", "courtyard"] {
            inputs.push(format!("{root}/maps/{m}.ron"));
        }
        inputs.push("/usr/share/games/doom/freedoom2.wad:MAP12".into());
        for q in ["lq_e4m4", "id_e1m1"] {
            let p = format!("{root}/../shared/quake3d/maps/{q}.map");
            if std::path::Path::new(&p).exists() {
                inputs.push(p);
            }
        }
    }
    let shape = BoxShape::new(DVec3::new(-16.0, -16.0, 0.0), DVec3::new(16.0, 16.0, 56.0));
    let mut doc = String::from("# Trace benchmark\n\nProduced by `cargo bench --bench collide`. Player box 32×32×56; per-trace means, median of interleaved rounds.\n\n| level | brushes | workload | BSP µs | brute force µs | ratio (brute / BSP) | brushes tested per BSP trace |\n|---|---:|---|---:|---:|---:|---:|\n");
    for input in &inputs {
        let (path, map) = match input.rsplit_once(':') {
            Some((p, m)) if p.ends_with(".wad") => (PathBuf::from(p), Some(m.to_string())),
            _ => (PathBuf::from(input), None),
        };
        let level = match sightline::load_level(
            &path,
            map.as_deref(),
            &Default::default(),
            &Default::default(),
            &sightline::compile::Quiet,
        ) {
            Ok((l, _)) => l,
            Err(e) => {
                eprintln!("skipping {input}: {e}");
                continue;
            }
        };
        let name = path.file_name().map_or_else(String::new, |f| f.to_string_lossy().into_owned())
            + &map.map(|m| format!(" {m}")).unwrap_or_default();
        for (label, len, n) in [("one tick (≤ 16 units)", 16.0, 20_000), ("long (≤ 512 units)", 512.0, 5_000)] {
            let work = sweeps(&level, n, len, 11);
            let (mut b, mut f) = (Vec::new(), Vec::new());
            let mut bsp = BspTracer::new(&level);
            let mut brute = BruteForceTracer { level: &level };
            let mut tested = 0usize;
            for _ in 0..rounds {
                b.push(time_us(&mut bsp, &work, &shape));
                f.push(time_us(&mut brute, &work, &shape));
            }
            for (a, z) in &work {
                bsp.trace(*a, *z, &shape);
                tested += bsp.brushes_tested;
            }
            let (mb, mf) = (median(&mut b), median(&mut f));
            let _ = writeln!(
                doc,
                "| {name} | {} | {label} | {mb:.2} | {mf:.2} | {:.1}× | {:.1} |",
                level.brushes.len(),
                mf / mb,
                tested as f64 / work.len() as f64
            );
            eprintln!("{name} {label}: bsp {mb:.2} us, brute {mf:.1} us");
        }
    }
    match out {
        Some(p) => std::fs::write(&p, &doc).expect("write the table"),
        None => print!("{doc}"),
    }
}
