//! Light benchmark: the light stage on the shared Quake maps, against the machine's own ray-cast
//! rate through the same BSP (ericw-tools' `light` needs Embree, which is not packaged here in a
//! usable version, so the anchor is measured in the same run).
//!
//!     cargo bench --bench light -- [--maps DIR] [--only a,b] [--threads N] [--out FILE.md] [--draw-only]
//!
//! Per map: the level is compiled once without light (fast PVS: the light stage culls lights by
//! the PVS, and a looser PVS only makes it do more); then `--light full` and `--light full
//! --extra4` are timed on `--threads` workers (default 2), and the renderer's reference ray
//! (`Level::first_hit`, faces tested) is timed on one thread from random open points in random
//! directions. Reported: luxels and samples a second, rays (shadow and sky) a second per thread,
//! and that rate over the single-thread ray-cast rate.
//!
//! Then drawing: each map compiled again with its textures (`--wad-path` the maps' sibling
//! `textures` folder) and `--light full`, 24 random cameras at 640x400, front-to-back with every
//! culling stage, textured and lit against the same textures unlit (`fullbright`), interleaved
//! per camera, fastest of 3 each; the per-map median frame of each and their ratio.
//! `--draw-only` skips the light-stage timings (for profiling the drawing).

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use sightline::compile::light::{bake, LightMode, LightOptions, LightStats};
use sightline::compile::{compile, CompileOptions};
use sightline::level::query::Ray;
use sightline::level::Level;
use sightline::source::{load, Source};
use sightline::vis::VisMode;

struct Args {
    maps: PathBuf,
    only: Vec<String>,
    threads: usize,
    out: Option<PathBuf>,
    draw_only: bool,
}

fn args() -> Args {
    let default =
        std::env::var_os("SIGHTLINE_QUAKE_MAPS").map_or_else(|| PathBuf::from("../shared/quake3d/maps"), PathBuf::from);
    let mut a = Args { maps: default, only: Vec::new(), threads: 2, out: None, draw_only: false };
    let mut it = std::env::args().skip(1);
    while let Some(s) = it.next() {
        match s.as_str() {
            "--maps" => a.maps = it.next().map(PathBuf::from).expect("--maps DIR"),
            "--only" => a.only = it.next().unwrap_or_default().split(',').map(str::to_string).collect(),
            "--threads" => a.threads = it.next().and_then(|t| t.parse().ok()).expect("--threads N"),
            "--out" => a.out = it.next().map(PathBuf::from),
            "--draw-only" => a.draw_only = true,
            "--bench" => {}
            other => panic!("unknown argument {other}"),
        }
    }
    a
}

/// Rays a second on one thread through `level` (first hit, faces tested), over `n` rays.
fn raycast_rate(level: &Level, n: usize) -> f64 {
    let origins = sightline::level::sample::random_points(level, 256, 7);
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let dirs: Vec<_> = (0..n)
        .map(|_| loop {
            let d = sightline::glam::DVec3::new(next(), next(), next());
            if d.length_squared() > 1e-3 && d.length_squared() <= 1.0 {
                break d.normalize();
            }
        })
        .collect();
    let span = level.bounds.size().length() * 2.0 + 1.0;
    let mut stack = Vec::new();
    let t0 = Instant::now();
    let mut hits = 0usize;
    for (i, d) in dirs.iter().enumerate() {
        hits += usize::from(level.first_hit(&Ray::segment(origins[i % origins.len()], *d, span), &mut stack).is_some());
    }
    let s = t0.elapsed().as_secs_f64();
    assert!(hits > 0);
    n as f64 / s
}

/// The light stage's statistics and wall time, or `None` when the map is over the sample budget.
fn run(level: &Level, path: &std::path::Path, extra: u8, threads: usize) -> Option<(LightStats, f64)> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let options = LightOptions { mode: LightMode::Full, extra, bounce: false };
    let t0 = Instant::now();
    let (_, stats) = pool.install(|| bake(level, &options, &mut Vec::new(), path))?;
    Some((stats, t0.elapsed().as_secs_f64()))
}

/// The drawing costs of one map (median frames over its cameras, ms) and what drawing lit
/// surfaces changes against lighting every pixel.
struct DrawCost {
    /// Textured and lit from the surface cache, warm.
    lit: f64,
    /// Textured, full bright.
    unlit: f64,
    /// The first lit frame of a fresh renderer.
    cold: f64,
    /// Lit with the lightmap sampled per pixel (`surface_cache` off).
    per_pixel: f64,
    /// Pixels (surface vs per pixel) whose largest channel difference is over 8, and the mean
    /// absolute channel difference: textured and lit, and in the lightmap look (light alone).
    over8: [f64; 2],
    mean_diff: [f64; 2],
}

/// Median frames (ms) textured and lit (warm surface cache), textured unlit, the first lit
/// frame of a fresh renderer, and lit per pixel, over random cameras; or `None` when the map's
/// textures are not there.
fn render_cost(path: &std::path::Path, maps: &std::path::Path) -> Option<DrawCost> {
    use sightline::render::{Cull, Framebuffer, Method, RenderOptions, Renderer, Scene, Shading};
    let import = sightline::source::ImportOptions { wad_paths: vec![maps.join("../textures")], ..Default::default() };
    let (source, warnings) = sightline::source::load(path, None, &import).ok()?;
    let options = CompileOptions { vis: VisMode::Fast, ..CompileOptions::default() };
    let (level, _) = compile(&source, path, &options, warnings).ok()?;
    if level.surfaces.is_none() || level.lightmaps.is_none() {
        return None;
    }
    let cams = sightline::render::cameras::random_cameras(&level, 24, 1);
    let scene = Scene::new(level);
    let mut r = Renderer::new();
    let (mut fb, mut per) = (Framebuffer::new(640, 400), Framebuffer::new(640, 400));
    let (mut lit, mut unlit, mut cold, mut per_pixel) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut over8, mut diff, mut pixels) = ([0u64; 2], [0u64; 2], [0u64; 2]);
    let base = RenderOptions { method: Method::FrontToBack, cull: Cull::ALL, ..RenderOptions::default() };
    for cam in &cams {
        // The first lit frame of a fresh renderer: every surface it shows built in it.
        let o = RenderOptions { shading: Shading::Textured, ..base };
        cold.push(Renderer::new().render(&scene, cam, &o, &mut fb).time_ms);
        let looks = [
            (Shading::Textured, true, &mut lit),
            (Shading::Fullbright, true, &mut unlit),
            (Shading::Textured, false, &mut per_pixel),
        ];
        for (shading, surface_cache, out) in looks {
            let o = RenderOptions { shading, surface_cache, ..base };
            let target = if surface_cache { &mut fb } else { &mut per };
            let best = (0..3).map(|_| r.render(&scene, cam, &o, target).time_ms).fold(f64::INFINITY, f64::min);
            out.push(best);
        }
        r.render(&scene, cam, &RenderOptions { shading: Shading::Textured, ..base }, &mut fb);
        let mut compare = |fb: &Framebuffer, per: &Framebuffer, k: usize| {
            for (&a, &b) in fb.color.iter().zip(&per.color) {
                let d = [16, 8, 0].map(|s| ((a >> s) & 0xFF).abs_diff((b >> s) & 0xFF));
                over8[k] += u64::from(d.iter().any(|&d| d > 8));
                diff[k] += u64::from(d[0] + d[1] + d[2]);
                pixels[k] += 1;
            }
        };
        compare(&fb, &per, 0);
        // The light alone (the lightmap look): the texels out of the picture.
        for (target, surface_cache) in [(&mut fb, true), (&mut per, false)] {
            r.render(&scene, cam, &RenderOptions { shading: Shading::Lightmap, surface_cache, ..base }, target);
        }
        compare(&fb, &per, 1);
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    Some(DrawCost {
        lit: median(&mut lit),
        unlit: median(&mut unlit),
        cold: median(&mut cold),
        per_pixel: median(&mut per_pixel),
        over8: [0, 1].map(|k| over8[k] as f64 / pixels[k] as f64),
        mean_diff: [0, 1].map(|k| diff[k] as f64 / (3 * pixels[k]) as f64),
    })
}

impl DrawCost {
    /// The table's cells after the map's name, formatted once for the table and the log.
    fn cells(&self) -> [String; 10] {
        [
            format!("{:.3}", self.lit),
            format!("{:.3}", self.unlit),
            format!("{:.2}", self.lit / self.unlit),
            format!("{:.3}", self.cold),
            format!("{:.3}", self.per_pixel),
            format!("{:.2}", self.per_pixel / self.unlit),
            format!("{:.2} %", self.over8[0] * 100.0),
            format!("{:.2}", self.mean_diff[0]),
            format!("{:.3} %", self.over8[1] * 100.0),
            format!("{:.2}", self.mean_diff[1]),
        ]
    }
}

fn print_cost(name: &str, r: &DrawCost) {
    println!("{name} drawing (the table's columns): {}", r.cells().join(" | "));
}

fn main() {
    let a = args();
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&a.maps)
        .unwrap_or_else(|e| panic!("{}: {e} (set SIGHTLINE_QUAKE_MAPS or --maps)", a.maps.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "map"))
        .filter(|p| a.only.is_empty() || a.only.iter().any(|o| p.file_stem().unwrap().to_string_lossy() == *o))
        .collect();
    paths.sort();
    let mut table = String::new();
    writeln!(
        table,
        "| map | faces lit | luxels | full s | luxels/s | rays | rays/s/thread | extra4 s | samples/s | extra4 rays/s/thread | ray cast/s (1 thread) | full rays ÷ ray cast | extra4 rays ÷ ray cast |"
    )
    .unwrap();
    writeln!(table, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|").unwrap();
    let (mut total_full, mut total_x4) = (0.0, 0.0);
    let mut render_rows = Vec::new();
    for path in &paths {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let (source, warnings) = load(path, None, &Default::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
        if !matches!(source, Source::Map3D(_)) {
            continue;
        }
        if a.draw_only {
            if let Some(r) = render_cost(path, &a.maps) {
                print_cost(&name, &r);
                render_rows.push((name, r));
            }
            continue;
        }
        let unlit = CompileOptions {
            vis: VisMode::Fast,
            light: LightOptions { mode: LightMode::None, extra: 1, bounce: false },
            ..CompileOptions::default()
        };
        let (level, _) = compile(&source, path, &unlit, warnings).unwrap_or_else(|e| panic!("{name}: {e}"));
        let rate = raycast_rate(&level, 200_000);
        let (full, tf) = run(&level, path, 1, a.threads).expect("one sample a luxel is within the budget");
        let x4 = run(&level, path, 4, a.threads);
        total_full += tf;
        let per_thread = |s: &LightStats, t: f64| (s.shadow_rays + s.sky_rays) as f64 / t / a.threads as f64;
        let (x4_s, x4_samples, x4_rays, x4_ratio) = match &x4 {
            Some((x, t4)) => {
                total_x4 += t4;
                (
                    format!("{t4:.2}"),
                    format!("{:.0}", x.samples as f64 / t4),
                    format!("{:.0}", per_thread(x, *t4)),
                    format!("{:.2}", per_thread(x, *t4) / rate),
                )
            }
            None => ("over budget".into(), "—".into(), "—".into(), "—".into()),
        };
        let row = format!(
            "| {name} | {} | {} | {tf:.2} | {:.0} | {} | {:.0} | {x4_s} | {x4_samples} | {x4_rays} | {rate:.0} | {:.2} | {x4_ratio} |",
            full.faces_lit,
            full.luxels,
            full.luxels as f64 / tf,
            full.shadow_rays + full.sky_rays,
            per_thread(&full, tf),
            per_thread(&full, tf) / rate,
        );
        println!("{row}");
        table.push_str(&row);
        table.push('\n');
        if let Some(r) = render_cost(path, &a.maps) {
            print_cost(&name, &r);
            render_rows.push((name, r));
        }
    }
    let mut render = String::from(
        "\n## Drawing with lightmaps (640x400, front-to-back + all culling, 24 random cameras, fastest of 3)\n\n\
         Lightmapped faces are drawn from lit surfaces (Quake's surface cache, kept by the renderer across frames, \
         the light sampled at texel centres): the timed frames find them built. *First frame* is the first lit frame \
         of a fresh renderer at each camera, which builds every surface it shows; *per pixel* samples the lightmap at \
         every pixel instead (`RenderOptions::surface_cache` off, `vischeck render --light-per-pixel`), and the last \
         columns say how much the two pictures differ: pixels with a channel more than 8 apart and the mean channel \
         difference (of 255), textured and in the lightmap look (the light alone). Textured, most of the difference is \
         which texel a pixel centre lands on where a texture is minified (the two paths compute the same texture \
         coordinate from different origins, rounding apart at texel edges); the light itself moves little.\n\n\
         | map | textured + lightmap ms | textured only (fullbright) ms | ratio | first frame, empty cache ms | per pixel ms | per pixel ÷ textured | textured: pixels > 8 apart | mean difference | light alone: pixels > 8 apart | mean difference |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let mut ratios = Vec::new();
    for (name, r) in &render_rows {
        writeln!(render, "| {name} | {} |", r.cells().join(" | ")).unwrap();
        ratios.push(r.lit / r.unlit);
    }
    ratios.sort_by(f64::total_cmp);
    if !ratios.is_empty() {
        writeln!(
            render,
            "\nMedian ratio {:.2}, worst {:.2} (target: at most 1.3). Maps whose texture WADs are not shared (the id maps name `gfx/base.wad`) are drawn untextured and left out.",
            ratios[ratios.len() / 2],
            ratios[ratios.len() - 1]
        )
        .unwrap();
    }
    println!("{render}");
    let summary = format!(
        "\n{} maps, {} threads: `--light full` {total_full:.1} s in all, `--extra4` {total_x4:.1} s.\n",
        paths.len(),
        a.threads
    );
    println!("{summary}");
    if a.draw_only && a.out.is_some() {
        println!("--draw-only: the light-stage table is not measured, so --out is not written");
    }
    if let Some(out) = a.out.filter(|_| !a.draw_only) {
        let doc = format!(
            "# Light benchmark\n\nGenerated by `cargo bench --bench light -- --out {}` ({} threads; the level compiled with the fast PVS first, untimed). \
             Rays are shadow rays (segment tests through the tree) plus sky rays (first-hit tests toward the sun and the dome); \
             the ray-cast rate is the renderer's reference ray (`Level::first_hit`) from random open points, one thread, the same BSP, the same run.\n\n{table}{summary}{render}",
            out.display(),
            a.threads
        );
        std::fs::write(&out, doc).unwrap();
    }
}
