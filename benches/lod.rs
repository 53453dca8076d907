//! Level of detail along the showcase's camera path, every τ side by side in one run.
//!
//!     cargo bench --bench lod -- [--out DIR] [--size WxH] [--repeats N] [--map M --path P]
//!
//! For each τ ∈ {0 (full detail), 0.5, 1, 2, 4, 8} and every frame of the path (interleaved
//! per frame, so every τ shares the machine's state): triangles submitted and drawn, the mean
//! LOD level, the frame time (fastest of `--repeats`), the pixel error against the full-detail
//! frame, the world's faces against the ray cast (props write no face ids, so the world under
//! them is checked too), and **popping**: at each frame where some prop changes level, the
//! pixels each switch changes alone (the frame drawn with the previous frame's levels, and with
//! only that prop's level changed), and all of the frame's switches together.
//!
//! Writes `DIR/lod-benchmark.md` and two charts: `lod-tradeoff.svg` (triangles drawn vs pixel
//! error, frame time in the labels) and `lod-popping.svg` (pixels changed at each switch along
//! the path, per switch, per τ). Default DIR: `target/bench/lod` (a run never rewrites the
//! tracked docs unasked; the docs' copy is `--out docs/lod`).

use std::fmt::Write as _;
use std::path::PathBuf;

use sightline_tools::chart;

use sightline::atomic::WritePolicy;
use sightline::render::cameras::CameraPath;
use sightline::render::framebuffer::{FrameDiff, COLOUR_TOLERANCE};
use sightline::render::lod_path::{self, LodRun};
use sightline::render::{Cull, Framebuffer, Method, RenderOptions, Renderer, Scene};

const TAUS: [f32; 6] = [0.0, 0.5, 1.0, 2.0, 4.0, 8.0];

#[derive(Default, Clone)]
struct Acc {
    submitted: u64,
    drawn: u64,
    level_sum: u64,
    props: u64,
    times: Vec<f64>,
    err: Vec<FrameDiff>,
    /// (frame, pixels changed) at each frame where a level switched, all its switches at once.
    pops: Vec<(usize, FrameDiff)>,
    /// (frame, pixels changed) by each switch alone.
    switch_pops: Vec<(usize, FrameDiff)>,
    switches: u64,
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| a != "--bench").collect();
    let opt = |name: &str| args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).cloned();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let out = opt("--out").map_or_else(|| root.join("target/bench/lod"), PathBuf::from);
    let (w, h) = opt("--size")
        .and_then(|s| s.split_once('x').and_then(|(a, b)| Some((a.parse().ok()?, b.parse().ok()?))))
        .unwrap_or((640usize, 400usize));
    let repeats: usize = opt("--repeats").and_then(|s| s.parse().ok()).unwrap_or(3);
    let map = opt("--map").map_or_else(|| root.join("maps/lod-showcase.ron"), PathBuf::from);
    let path = opt("--path").map_or_else(|| root.join("maps/paths/lod-showcase.ron"), PathBuf::from);

    let t0 = std::time::Instant::now();
    let (source, warnings) = sightline::source::load(&map, None, &Default::default()).unwrap_or_else(|e| panic!("{e}"));
    let (level, _) =
        sightline::compile::compile(&source, &map, &sightline::compile::CompileOptions::default(), warnings)
            .unwrap_or_else(|e| panic!("{e}"));
    let compile_s = t0.elapsed().as_secs_f64();
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let cam_path = CameraPath::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let cams = cam_path.cameras();
    let scene = Scene::new(level);
    eprintln!(
        "{}: {} props, {} chains, compiled in {compile_s:.1} s; {} frames at {w}x{h}",
        map.display(),
        scene.level.props.len(),
        scene.level.meshes.len(),
        cams.len()
    );

    let mut runs: Vec<LodRun> = TAUS.iter().map(|&t| LodRun::new(t, w, h)).collect();
    let mut acc = vec![Acc::default(); TAUS.len()];
    let (mut full, mut reference, mut world) = (Framebuffer::new(w, h), Framebuffer::new(w, h), Framebuffer::new(w, h));
    let mut ray = Renderer::new();
    let mut world_err_full = Vec::new();
    for (fi, cam) in cams.iter().enumerate() {
        // The world against the ray cast (props are not ray cast; without prop ids the ids are
        // the world faces under the props too). Not timed.
        let ro = RenderOptions { method: Method::Raycast, cull: Cull::NONE, lod_tau: -1.0, ..RenderOptions::default() };
        ray.render(&scene, cam, &ro, &mut reference);
        ray.render(&scene, cam, &RenderOptions { prop_ids: false, ..lod_path::options(0.0) }, &mut world);
        world_err_full
            .push(world.ids.iter().zip(&reference.ids).filter(|(x, y)| x != y).count() as f64 / (w * h) as f64);
        ray.render(&scene, cam, &lod_path::options(0.0), &mut full);
        for (k, run) in runs.iter_mut().enumerate() {
            let f = run.frame(&scene, cam, &full, repeats);
            let a = &mut acc[k];
            a.switches += f.switches.len() as u64;
            a.switch_pops.extend(f.switches.iter().map(|&(_, d)| (fi, d)));
            if let Some(d) = f.frame_pop {
                a.pops.push((fi, d));
            }
            a.submitted += f.stats.triangles_submitted;
            a.drawn += f.stats.triangles_drawn;
            a.level_sum += f.stats.lod_level_sum;
            a.props += f.stats.props_drawn;
            a.times.push(f.stats.time_ms);
            a.err.push(f.error);
        }
        eprint!("\rframe {}/{}", fi + 1, cams.len());
    }
    eprintln!();

    let n = cams.len().max(1) as f64;
    let median = |v: &[f64]| {
        let mut s = v.to_vec();
        s.sort_by(f64::total_cmp);
        s.get(s.len() / 2).copied().unwrap_or(0.0)
    };
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let maxf = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    let base = &acc[0];
    let mut md = String::new();
    let _ = writeln!(md, "# LOD benchmark (generated by `cargo bench --bench lod`)\n");
    let _ = writeln!(
        md,
        "Map `{}`, path `{}` ({} frames), {w}x{h}, front-to-back with every culling stage, fastest of {repeats} \
         per frame, every τ interleaved per frame in one run.\n",
        map.strip_prefix(&root).unwrap_or(&map).display(),
        path.strip_prefix(&root).unwrap_or(&path).display(),
        cams.len()
    );
    let _ = writeln!(
        md,
        "Errors against the full-detail frame: **coverage** (a different surface, world face or prop, is \
         visible: what the geometric deviation τ bounds), **colour** (some channel differs by more than \
         {COLOUR_TOLERANCE}/255) and **exact** (any colour difference, down to one light band). Popping: the \
         same measures between the frame drawn with the previous frame's levels and with one prop's new level \
         (per switch), or with all the frame's new levels (per frame).\n"
    );
    let _ = writeln!(md, "| τ (px) | triangles submitted | triangles drawn | drawn vs full | mean level | mean frame | vs full | coverage mean / worst | colour mean / worst | exact mean | switches | worst switch coverage / colour | worst frame of switches coverage / colour |");
    let _ = writeln!(md, "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let pct = |v: f64| format!("{:.3} %", v * 100.0);
    let stat = |a: &Acc, f: fn(&FrameDiff) -> f64| {
        let v: Vec<f64> = a.err.iter().map(f).collect();
        (mean(&v), maxf(&v))
    };
    let pop = |a: &Acc, f: fn(&FrameDiff) -> f64| a.pops.iter().map(|p| f(&p.1)).fold(0.0, f64::max);
    let spop = |a: &Acc, f: fn(&FrameDiff) -> f64| a.switch_pops.iter().map(|p| f(&p.1)).fold(0.0, f64::max);
    for (k, a) in acc.iter().enumerate() {
        let (cm, cx) = stat(a, |d| d.coverage);
        let (om, ox) = stat(a, |d| d.colour);
        let (em, _) = stat(a, |d| d.exact);
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.2}× | {:.2} | {:.2} ms | {:.2}× faster | {} / {} | {} / {} | {} | {} | {} / {} | {} / {} |",
            TAUS[k],
            a.submitted,
            a.drawn,
            base.drawn as f64 / a.drawn.max(1) as f64,
            a.level_sum as f64 / a.props.max(1) as f64,
            mean(&a.times),
            mean(&base.times) / mean(&a.times).max(1e-9),
            pct(cm),
            pct(cx),
            pct(om),
            pct(ox),
            pct(em),
            a.switches,
            pct(spop(a, |d| d.coverage)),
            pct(spop(a, |d| d.colour)),
            pct(pop(a, |d| d.coverage)),
            pct(pop(a, |d| d.colour)),
        );
    }
    let _ = writeln!(
        md,
        "\nMedian frame: full detail {:.2} ms, τ = 1 {:.2} ms. World faces of the full-detail frame that \
         differ from the ray cast: mean {:.4} %, worst {:.4} %.\n",
        median(&base.times),
        median(&acc[2].times),
        mean(&world_err_full) * 100.0,
        maxf(&world_err_full) * 100.0,
    );
    let a1 = &acc[2];
    let _ = writeln!(
        md,
        "Targets at τ = 1 (the LOD issue): error ≤ 0.5 % per frame, triangles drawn ≥ 5× fewer, frame time ≥ 3× \
         lower, no switch changing more than 0.1 % of the pixels. Here: coverage error worst frame {}, colour \
         error worst frame {} (mean {}), exact mean {}; drawn {:.2}× fewer; frame time {:.2}× lower; worst switch \
         {} coverage, {} colour (worst frame of several switches {} / {}).",
        pct(stat(a1, |d| d.coverage).1),
        pct(stat(a1, |d| d.colour).1),
        pct(stat(a1, |d| d.colour).0),
        pct(stat(a1, |d| d.exact).0),
        base.drawn as f64 / a1.drawn.max(1) as f64,
        mean(&base.times) / mean(&a1.times).max(1e-9),
        pct(spop(a1, |d| d.coverage)),
        pct(spop(a1, |d| d.colour)),
        pct(pop(a1, |d| d.coverage)),
        pct(pop(a1, |d| d.colour)),
    );

    std::fs::create_dir_all(&out).expect("output directory");
    std::fs::write(out.join("lod-benchmark.md"), &md).expect("write table");
    let tradeoff = chart::Chart {
        title: format!("LOD along the showcase path ({w}x{h}): triangles drawn vs pixel error"),
        x_label: "triangles drawn per frame".into(),
        y_label: format!("mean pixels differing from full detail (colour: by > {COLOUR_TOLERANCE}/255) (%)"),
        log_x: true,
        log_y: false,
        series: vec![
            chart::Series {
                name: "colour error (label: τ px, mean frame ms)".into(),
                colour: chart::colour(0),
                points: acc
                    .iter()
                    .enumerate()
                    .map(|(k, a)| chart::Point {
                        x: a.drawn as f64 / n,
                        y: stat(a, |d| d.colour).0 * 100.0,
                        label: format!("τ{} {:.1}ms", TAUS[k], mean(&a.times)),
                    })
                    .collect(),
                line: true,
                labels: true,
            },
            chart::Series {
                name: "coverage error (another surface visible)".into(),
                colour: chart::colour(1),
                points: acc
                    .iter()
                    .map(|a| chart::Point {
                        x: a.drawn as f64 / n,
                        y: stat(a, |d| d.coverage).0 * 100.0,
                        label: String::new(),
                    })
                    .collect(),
                line: true,
                labels: false,
            },
        ],
    };
    tradeoff.save(&out.join("lod-tradeoff.svg"), 800, 500, WritePolicy::program(false)).expect("chart");
    let popping = chart::Chart {
        title: format!("Popping along the showcase path ({w}x{h}): pixels changed at each LOD switch"),
        x_label: "frame".into(),
        y_label: format!("pixels changed by > {COLOUR_TOLERANCE}/255 at the switch (%)"),
        log_x: false,
        log_y: false,
        series: acc
            .iter()
            .enumerate()
            .skip(1)
            .map(|(k, a)| chart::Series {
                name: format!("τ = {}", TAUS[k]),
                colour: chart::colour(k),
                points: a
                    .switch_pops
                    .iter()
                    .map(|&(f, p)| chart::Point { x: f as f64, y: p.colour * 100.0, label: String::new() })
                    .collect(),
                line: false,
                labels: false,
            })
            .chain(std::iter::once(chart::Series {
                name: "target at τ = 1: 0.1 %".into(),
                colour: [120, 120, 120],
                points: [0.0, cams.len() as f64]
                    .iter()
                    .map(|&x| chart::Point { x, y: 0.1, label: String::new() })
                    .collect(),
                line: true,
                labels: false,
            }))
            .collect(),
    };
    popping.save(&out.join("lod-popping.svg"), 800, 500, WritePolicy::program(false)).expect("chart");
    print!("{md}");
    eprintln!("wrote {}", out.display());
}
