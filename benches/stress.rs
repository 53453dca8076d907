//! Where each visibility method starts to fail: the stress scenes of `maps/stress/` with their
//! parameter swept, each frame compared with the ray-cast reference.
//!
//!     cargo bench --bench stress -- [--out DIR] [--size WxH]
//!
//! Writes `DIR/stress.md` (the tables) and one SVG chart per sweep (default DIR:
//! `target/bench/stress`, so a run never rewrites the tracked docs unasked; the docs' copy is
//! `--out docs/stress`):
//! - depth precision: z-buffer error vs the near/far ratio, per depth format, in the corridor;
//! - painter's cycles: painter error (each sort key) vs the number of cycles;
//! - coordinate magnitude: error of every exact method vs the offset of a small room;
//! - slivers: error and BSP size vs the number of near-parallel wedges.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use sightline_mapgen::gen3d;
use sightline_tools::chart;

use sightline::compile::{compile, CompileOptions};
use sightline::level::Level;
use sightline::render::cameras::CameraPath;
use sightline::render::{
    Camera, Cull, DepthFormat, DepthRange, Framebuffer, Method, PainterKey, RenderOptions, Renderer, Scene,
};
use sightline::source::map3d::RonMap3D;
use sightline::source::Source;

fn level_of(map: &RonMap3D, name: &str) -> Level {
    try_level(map, name).unwrap_or_else(|e| panic!("{e}"))
}

fn try_level(map: &RonMap3D, name: &str) -> Result<Level, String> {
    let text = map.to_ron();
    let path = PathBuf::from(format!("{name}.ron"));
    let (source, warnings) = sightline::source::parse_ron(&text, &path).map_err(|e| format!("{name}: {e}"))?;
    let Source::Map3D(_) = &source else { return Err(format!("{name}: not a brush map")) };
    compile(&source, &path, &CompileOptions::default(), warnings).map(|r| r.0).map_err(|e| format!("{name}: {e}"))
}

/// Mean fraction of pixels whose visible face differs from the ray cast's, over the cameras.
fn error_rate(scene: &Scene, cams: &[Camera], opts: &RenderOptions, w: usize, h: usize) -> f64 {
    let mut r = Renderer::new();
    let (mut a, mut b) = (Framebuffer::new(w, h), Framebuffer::new(w, h));
    let reference =
        RenderOptions { method: Method::Raycast, cull: Cull::NONE, near: opts.near, ..RenderOptions::default() };
    let mut sum = 0.0;
    for cam in cams {
        r.render(scene, cam, &reference, &mut a);
        r.render(scene, cam, opts, &mut b);
        sum += a.ids.iter().zip(&b.ids).filter(|(x, y)| x != y).count() as f64 / (w * h) as f64;
    }
    sum / cams.len().max(1) as f64
}

struct Sweep {
    title: String,
    x_label: String,
    log_x: bool,
    xs: Vec<f64>,
    /// (series name, error % per x)
    series: Vec<(String, Vec<f64>)>,
}

impl Sweep {
    fn table(&self) -> String {
        let mut s = format!("### {}\n\n| {} |", self.title, self.x_label);
        for (n, _) in &self.series {
            let _ = write!(s, " {n} |");
        }
        s.push_str("\n|---:|");
        for _ in &self.series {
            s.push_str("---:|");
        }
        s.push('\n');
        for (i, x) in self.xs.iter().enumerate() {
            let _ = write!(s, "| {x} |");
            for (_, v) in &self.series {
                let _ = write!(s, " {:.4} |", v[i]);
            }
            s.push('\n');
        }
        s
    }

    fn chart(&self, path: &Path) {
        let c = chart::Chart {
            title: self.title.clone(),
            x_label: self.x_label.clone(),
            y_label: "pixels differing from raycast (%)".into(),
            log_x: self.log_x,
            log_y: false,
            series: self
                .series
                .iter()
                .enumerate()
                .map(|(k, (name, ys))| chart::Series {
                    name: name.clone(),
                    colour: chart::colour(k),
                    points: self
                        .xs
                        .iter()
                        .zip(ys)
                        .map(|(&x, &y)| chart::Point { x, y, label: String::new() })
                        .collect(),
                    line: true,
                    labels: false,
                })
                .collect(),
        };
        c.save(path, 900, 560, sightline::atomic::WritePolicy::program(false)).unwrap_or_else(|e| panic!("{e}"));
    }
}

fn main() {
    let mut out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/bench/stress");
    let (mut w, mut h) = (320usize, 200usize);
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => out = PathBuf::from(it.next().expect("--out DIR")),
            "--size" => {
                let s = it.next().expect("--size WxH");
                let (a, b) = s.split_once('x').expect("WxH");
                (w, h) = (a.parse().unwrap(), b.parse().unwrap());
            }
            "--bench" => {}
            other => panic!("unknown argument {other}"),
        }
    }
    std::fs::create_dir_all(&out).unwrap();
    let stress = gen3d::stress();
    let path_of = |name: &str| -> CameraPath { stress.iter().find(|s| s.0 == name).unwrap().2.clone() };
    let mut sweeps = Vec::new();

    // 1. Depth precision in the corridor: near from 1 down to 1e-5, far fitted (~16k).
    eprintln!("depth precision ...");
    let scene = Scene::new(level_of(&gen3d::corridor(16384.0), "corridor"));
    let cams = path_of("corridor").cameras();
    let nears = [1.0, 0.1, 0.01, 0.001, 0.0001, 0.00001];
    let mut series = Vec::new();
    for fmt in DepthFormat::ALL {
        let ys = nears
            .iter()
            .map(|&near| {
                let o = RenderOptions {
                    method: Method::ZBuffer,
                    depth: fmt,
                    depth_range: DepthRange::Fitted,
                    near,
                    ..RenderOptions::default()
                };
                error_rate(&scene, &cams, &o, w, h) * 100.0
            })
            .collect();
        series.push((format!("zbuffer {}", fmt.name()), ys));
    }
    let far = 16384.0f64;
    sweeps.push(Sweep {
        title: "Depth precision: z-buffer error vs far/near (corridor, 16k long)".into(),
        x_label: "far / near".into(),
        log_x: true,
        xs: nears.iter().map(|n| (far / n).round()).collect(),
        series,
    });

    // 2. Painter's cycles.
    eprintln!("painter's cycles ...");
    let counts = [1usize, 2, 4, 9, 16, 25];
    let mut series: Vec<(String, Vec<f64>)> =
        PainterKey::ALL.iter().map(|k| (format!("painter-{}", k.name()), Vec::new())).collect();
    series.push(("bsp-painter".into(), Vec::new()));
    for &n in &counts {
        let scene = Scene::new(level_of(&gen3d::painter_cycles(n), "cycles"));
        // High above the middle, looking nearly straight down, so every cycle is in view.
        let cams: Vec<Camera> = (0..8)
            .map(|i| {
                let a = i as f64 * 45.0;
                let p = sightline::glam::DVec3::new(
                    512.0 + 30.0 * a.to_radians().cos(),
                    512.0 + 30.0 * a.to_radians().sin(),
                    490.0,
                );
                Camera { position: p, yaw: a, pitch: -85.0, hfov: 100.0 }
            })
            .collect();
        for (k, key) in PainterKey::ALL.iter().enumerate() {
            let o = RenderOptions { method: Method::Painter, painter_key: *key, ..RenderOptions::default() };
            series[k].1.push(error_rate(&scene, &cams, &o, w, h) * 100.0);
        }
        let o = RenderOptions { method: Method::BspPainter, ..RenderOptions::default() };
        series[3].1.push(error_rate(&scene, &cams, &o, w, h) * 100.0);
    }
    sweeps.push(Sweep {
        title: "Painter's error vs number of cycles (three bars each, seen from straight above)".into(),
        x_label: "cycles".into(),
        log_x: false,
        xs: counts.iter().map(|&c| c as f64).collect(),
        series,
    });

    // 3. Coordinate magnitude.
    eprintln!("coordinate magnitude ...");
    let offsets = [0.0, 1e3, 1e4, 1e5, 1e6, 1e7, 3e7];
    let methods = [Method::ZBuffer, Method::FrontToBack, Method::BspPainter];
    let mut series: Vec<(String, Vec<f64>)> = methods.iter().map(|m| (m.name().to_string(), Vec::new())).collect();
    let mut refused = Vec::new();
    for &o in &offsets {
        let level = match try_level(&gen3d::offset_room(o), "far") {
            Ok(l) => l,
            Err(e) => {
                // The compiler's world limit (brushes must stay within ±5e7): counted as 100 %.
                eprintln!("offset {o}: {e}");
                refused.push(o);
                for s in &mut series {
                    s.1.push(100.0);
                }
                continue;
            }
        };
        let scene = Scene::new(level);
        let cams: Vec<Camera> = (0..12)
            .map(|i| {
                let a = i as f64 / 12.0 * std::f64::consts::TAU;
                let p = sightline::glam::DVec3::new(o + 256.0 + a.cos() * 120.0, o + 192.0 + a.sin() * 120.0, o + 96.0);
                Camera { position: p, yaw: (a.to_degrees() + 180.0) % 360.0, pitch: -15.0, hfov: 90.0 }
            })
            .collect();
        for (k, m) in methods.iter().enumerate() {
            let opts = RenderOptions { method: *m, cull: Cull::ALL, ..RenderOptions::default() };
            series[k].1.push(error_rate(&scene, &cams, &opts, w, h) * 100.0);
        }
    }
    sweeps.push(Sweep {
        title: format!("Cracks vs coordinate magnitude (a small room offset along every axis; refused: {refused:?})"),
        x_label: "offset (map units)".into(),
        log_x: true,
        xs: offsets.iter().map(|&o| o.max(1.0)).collect(),
        series,
    });

    // 4. Slivers.
    eprintln!("slivers ...");
    let counts = [4usize, 8, 16, 24, 48];
    let mut series: Vec<(String, Vec<f64>)> =
        vec![("front-to-back".into(), Vec::new()), ("zbuffer".into(), Vec::new()), ("painter-far".into(), Vec::new())];
    let mut leaves = Vec::new();
    for &n in &counts {
        let level = level_of(&gen3d::slivers(n), "slivers");
        leaves.push(level.leaves.len());
        let scene = Scene::new(level);
        let cams = path_of("slivers").cameras();
        for (k, m) in [Method::FrontToBack, Method::ZBuffer, Method::Painter].iter().enumerate() {
            let opts = RenderOptions { method: *m, ..RenderOptions::default() };
            series[k].1.push(error_rate(&scene, &cams, &opts, w, h) * 100.0);
        }
    }
    sweeps.push(Sweep {
        title: format!("Slivers: error vs number of near-parallel wedges (leaves: {leaves:?})"),
        x_label: "wedges".into(),
        log_x: false,
        xs: counts.iter().map(|&c| c as f64).collect(),
        series,
    });

    let mut md = format!(
        "# Stress sweeps\n\n`cargo bench --bench stress` at {w}x{h}; each value is the mean over the camera path of the \
         percentage of pixels whose visible face differs from the ray cast's.\n\n"
    );
    let names = ["depth-precision", "painter-cycles", "coordinate-magnitude", "slivers"];
    for (s, name) in sweeps.iter().zip(names) {
        md.push_str(&s.table());
        let _ = writeln!(md, "\n![{}]({name}.svg)\n", s.title);
        s.chart(&out.join(format!("{name}.svg")));
    }
    std::fs::write(out.join("stress.md"), md).unwrap();
    eprintln!("wrote {}", out.join("stress.md").display());
}
