//! `vischeck compare` and `vischeck chart`: every method and culling configuration rendered
//! from the same cameras in the same run, each image compared with the ray-cast reference.

use serde::Serialize;
use sightline::render::lod_path::{self, LodRun};
use sightline::render::{
    Camera, Cull, DepthFormat, Framebuffer, Method, PainterKey, PropShading, RenderOptions, Renderer, Scene,
};

use sightline_tools::chart;

/// One configuration: a method, its culling stages, and (for the painter) its sort key.
#[derive(Clone, Debug)]
pub struct Config {
    pub method: Method,
    pub cull: Cull,
    pub key: PainterKey,
    pub depth: DepthFormat,
    /// A LOD configuration: props at this τ, its error measured against full detail (τ = 0).
    pub lod: Option<f32>,
    /// How props are shaded (LOD rows are measured against full detail shaded alike).
    pub shading: PropShading,
}

impl Config {
    #[must_use]
    pub fn label(&self) -> String {
        if let Some(t) = self.lod {
            let shading = match self.shading {
                PropShading::Gouraud => String::new(),
                s => format!(" {}", s.name()),
            };
            return format!("lod tau {t}{shading} ({} [{}])", self.method.name(), self.cull.name());
        }
        let m = match self.method {
            Method::Painter => format!("painter-{}", self.key.name()),
            Method::ZBuffer if self.depth != DepthFormat::InverseW => format!("zbuffer-{}", self.depth.name()),
            m => m.name().to_string(),
        };
        format!("{m} [{}]", self.cull.name())
    }
}

/// The configurations compared: each rasterizing method with no culling, frustum + back-face,
/// then + PVS, + portals, and all four; the painter with each sort key.
#[must_use]
pub fn configs() -> Vec<Config> {
    let fb = Cull { frustum: true, backface: true, pvs: false, portals: false };
    let culls = [Cull::NONE, fb, Cull { pvs: true, ..fb }, Cull { portals: true, ..fb }, Cull::ALL];
    let mut v = Vec::new();
    for method in [Method::ZBuffer, Method::FrontToBack, Method::BspPainter, Method::Painter] {
        let keys: &[PainterKey] = if method == Method::Painter { &PainterKey::ALL } else { &[PainterKey::Farthest] };
        for &key in keys {
            for cull in culls {
                v.push(Config {
                    method,
                    cull,
                    key,
                    depth: DepthFormat::InverseW,
                    lod: None,
                    shading: PropShading::Gouraud,
                });
            }
        }
    }
    // The z-buffer's stored depth formats (near/far fitted to the level and view).
    for depth in [DepthFormat::F32, DepthFormat::D24, DepthFormat::D16, DepthFormat::ReversedF32] {
        v.push(Config {
            method: Method::ZBuffer,
            cull: fb,
            key: PainterKey::Farthest,
            depth,
            lod: None,
            shading: PropShading::Gouraud,
        });
    }
    v
}

/// What one configuration measured over the cameras.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub label: String,
    pub method: &'static str,
    pub cull: String,
    pub painter_key: Option<&'static str>,
    pub depth: Option<&'static str>,
    /// LOD rows: the τ, and their error is against full detail (τ = 0), not the ray cast.
    pub lod_tau: Option<f32>,
    /// LOD rows: how props were shaded (`flat`, `gouraud`, `phong`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub prop_shading: Option<&'static str>,
    /// Props' triangles submitted per frame.
    pub triangles: f64,
    pub frames: usize,
    pub median_ms: f64,
    pub p95_ms: f64,
    /// Mean over frames of the fraction of pixels whose visible face differs from `raycast`'s.
    /// LOD rows: pixels whose colour differs from full detail by more than the tolerance
    /// (`sightline::render::framebuffer::COLOUR_TOLERANCE`).
    pub error_rate: f64,
    pub error_rate_max: f64,
    /// Frames with any differing pixel.
    pub frames_with_errors: usize,
    /// Mean writes per covered pixel.
    pub overdraw: f64,
    pub faces_drawn: f64,
    pub pixels_written: f64,
    pub nodes_visited: f64,
    pub faces_culled_backface: f64,
    pub faces_culled_frustum: f64,
    /// Faces ruled out by the PVS and by portal culling (per frame).
    pub culled_pvs: f64,
    pub culled_portals: f64,
    /// LOD rows: mean and worst fraction of pixels showing another surface (face or prop) than
    /// at full detail, mean fraction with any colour difference, props' triangles drawn per
    /// frame, level switches along the cameras, and the most pixels one switch changed alone
    /// (by coverage and by colour). Meaningful along a camera path (`--path`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lod: Option<LodMeasures>,
}

/// See [`Row::lod`].
#[derive(Clone, Debug, Default, Serialize)]
pub struct LodMeasures {
    pub coverage_error: f64,
    pub coverage_error_max: f64,
    pub exact_error: f64,
    pub triangles_drawn: f64,
    pub switches: usize,
    pub popping_coverage_max: f64,
    pub popping_colour_max: f64,
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

#[derive(Default)]
struct Acc {
    times: Vec<f64>,
    err: Vec<f64>,
    overdraw: f64,
    faces: f64,
    pixels: f64,
    nodes: f64,
    back: f64,
    frus: f64,
    pvs: f64,
    portals: f64,
    tris: f64,
    lod: LodMeasures,
}

/// Render every camera with the reference and every configuration (`repeats` timed runs each,
/// the fastest kept), interleaved per camera so all configurations share the machine's state.
#[allow(clippy::too_many_arguments)] // the compare's settings, each a CLI flag
pub fn run(
    scene: &Scene,
    cams: &[Camera],
    w: usize,
    h: usize,
    repeats: usize,
    lod_taus: &[f32],
    shadings: &[PropShading],
    mut progress: impl FnMut(usize),
) -> (Vec<Row>, Vec<ShadingDiff>) {
    let mut cfgs = configs();
    for &shading in shadings {
        for &t in lod_taus {
            cfgs.push(Config {
                method: Method::FrontToBack,
                cull: Cull::ALL,
                key: PainterKey::Farthest,
                depth: DepthFormat::InverseW,
                lod: Some(t),
                shading,
            });
        }
    }
    // Full detail in each shading: the LOD rows' references, and the shadings compared.
    let mut full: Vec<Framebuffer> = shadings.iter().map(|_| Framebuffer::new(w, h)).collect();
    let mut pairs: Vec<ShadingDiff> = Vec::new();
    for (i, &a) in shadings.iter().enumerate() {
        for &b in &shadings[i + 1..] {
            pairs.push(ShadingDiff { a: a.name(), b: b.name(), ..ShadingDiff::default() });
        }
    }
    let mut r = Renderer::new();
    // Each LOD configuration follows the cameras with its own renderer: its levels (and their
    // hysteresis) carry from one camera to the next, as along a walk.
    let mut runs: Vec<Option<LodRun>> =
        cfgs.iter().map(|c| c.lod.map(|t| LodRun::shaded(t, c.shading, w, h))).collect();
    let mut reference = Framebuffer::new(w, h);
    let mut fb = Framebuffer::new(w, h);
    let mut acc: Vec<Acc> = (0..=cfgs.len()).map(|_| Acc::default()).collect();
    let pixels = (w * h) as f64;
    for (ci, cam) in cams.iter().enumerate() {
        let ref_opts = RenderOptions { method: Method::Raycast, cull: Cull::NONE, ..RenderOptions::default() };
        let s = r.render(scene, cam, &ref_opts, &mut reference);
        let a = &mut acc[0];
        a.times.push(s.time_ms);
        a.err.push(0.0);
        a.faces += s.faces_drawn as f64;
        a.pixels += s.pixels_written as f64;
        a.overdraw += s.overdraw;
        let needed = !lod_taus.is_empty() || shadings.len() > 1;
        for (fb, &shading) in full.iter_mut().zip(shadings).filter(|_| needed) {
            r.render(scene, cam, &lod_path::shaded_options(0.0, shading), fb);
        }
        let mut pair = 0;
        for i in 0..shadings.len() {
            for j in i + 1..shadings.len() {
                let d = full[i].diff(&full[j]);
                let p = &mut pairs[pair];
                p.colour += d.colour / cams.len() as f64;
                p.colour_max = p.colour_max.max(d.colour);
                p.exact += d.exact / cams.len() as f64;
                p.exact_max = p.exact_max.max(d.exact);
                pair += 1;
            }
        }
        for (k, c) in cfgs.iter().enumerate() {
            if let Some(run) = runs[k].as_mut() {
                let si = shadings.iter().position(|&s| s == c.shading).unwrap_or(0);
                let f = run.frame(scene, cam, &full[si], repeats);
                let a = &mut acc[k + 1];
                a.tris += f.stats.triangles_submitted as f64;
                a.times.push(f.stats.time_ms);
                a.err.push(f.error.colour);
                a.lod.coverage_error += f.error.coverage;
                a.lod.coverage_error_max = a.lod.coverage_error_max.max(f.error.coverage);
                a.lod.exact_error += f.error.exact;
                a.lod.triangles_drawn += f.stats.triangles_drawn as f64;
                a.lod.switches += f.switches.len();
                for (_, d) in &f.switches {
                    a.lod.popping_coverage_max = a.lod.popping_coverage_max.max(d.coverage);
                    a.lod.popping_colour_max = a.lod.popping_colour_max.max(d.colour);
                }
                a.faces += f.stats.faces_drawn as f64;
                a.pixels += f.stats.pixels_written as f64;
                a.nodes += f.stats.nodes_visited as f64;
                continue;
            }
            let opts = RenderOptions {
                method: c.method,
                cull: c.cull,
                painter_key: c.key,
                depth: c.depth,
                lod_tau: c.lod.unwrap_or(RenderOptions::default().lod_tau),
                count_writes: false,
                ..RenderOptions::default()
            };
            let mut best = f64::INFINITY;
            let mut stats = None;
            for _ in 0..repeats.max(1) {
                let s = r.render(scene, cam, &opts, &mut fb);
                best = best.min(s.time_ms);
                stats = Some(s);
            }
            let s = stats.expect("rendered");
            // Overdraw from one more, counted, frame (counting costs time, so not timed).
            let counted = r.render(scene, cam, &RenderOptions { count_writes: true, ..opts }, &mut fb);
            let diff = fb.ids.iter().zip(&reference.ids).filter(|(a, b)| a != b).count();
            let a = &mut acc[k + 1];
            a.tris += s.triangles_submitted as f64;
            a.times.push(best);
            a.err.push(diff as f64 / pixels);
            a.overdraw += counted.overdraw;
            a.faces += s.faces_drawn as f64;
            a.pixels += s.pixels_written as f64;
            a.nodes += s.nodes_visited as f64;
            a.back += s.faces_culled_backface as f64;
            a.frus += s.faces_culled_frustum as f64 + s.nodes_culled_frustum as f64;
            a.pvs += s.faces_culled_pvs as f64;
            a.portals += s.faces_culled_portals as f64;
        }
        progress(ci + 1);
    }
    let n = cams.len().max(1) as f64;
    let labels =
        std::iter::once(("raycast [reference]".to_string(), Method::Raycast, Cull::NONE, None, None, None, None))
            .chain(cfgs.iter().map(|c| {
                (
                    c.label(),
                    c.method,
                    c.cull,
                    (c.method == Method::Painter).then(|| c.key.name()),
                    (c.method == Method::ZBuffer).then(|| c.depth.name()),
                    c.lod,
                    c.lod.map(|_| c.shading.name()),
                )
            }));
    let rows = labels
        .zip(acc)
        .map(|((label, method, cull, key, depth, lod_tau, prop_shading), mut a)| {
            a.times.sort_by(f64::total_cmp);
            Row {
                label,
                method: method.name(),
                cull: cull.name(),
                painter_key: key,
                depth,
                lod_tau,
                prop_shading,
                triangles: a.tris / n,
                frames: cams.len(),
                median_ms: quantile(&a.times, 0.5),
                p95_ms: quantile(&a.times, 0.95),
                error_rate: a.err.iter().sum::<f64>() / n,
                error_rate_max: a.err.iter().copied().fold(0.0, f64::max),
                frames_with_errors: a.err.iter().filter(|&&e| e > 0.0).count(),
                overdraw: a.overdraw / n,
                faces_drawn: a.faces / n,
                pixels_written: a.pixels / n,
                nodes_visited: a.nodes / n,
                faces_culled_backface: a.back / n,
                faces_culled_frustum: a.frus / n,
                culled_pvs: a.pvs / n,
                culled_portals: a.portals / n,
                lod: lod_tau.map(|_| LodMeasures {
                    coverage_error: a.lod.coverage_error / n,
                    exact_error: a.lod.exact_error / n,
                    triangles_drawn: a.lod.triangles_drawn / n,
                    ..a.lod.clone()
                }),
            }
        })
        .collect();
    (rows, pairs)
}

/// Two prop shadings at full detail, from the same cameras: the mean and worst fraction of
/// pixels whose colour differs by more than the tolerance, and at all.
#[derive(Clone, Debug, Default, Serialize)]
pub struct ShadingDiff {
    pub a: &'static str,
    pub b: &'static str,
    pub colour: f64,
    pub colour_max: f64,
    pub exact: f64,
    pub exact_max: f64,
}

/// The rows as CSV (a header line, then one line per configuration).
#[must_use]
pub fn csv(rows: &[Row]) -> String {
    let mut s = String::from(
        "label,method,cull,painter_key,depth,lod_tau,triangles,frames,median_ms,p95_ms,error_rate,error_rate_max,frames_with_errors,overdraw,faces_drawn,pixels_written,nodes_visited,faces_culled_backface,faces_culled_frustum,culled_pvs,culled_portals,lod_coverage_error,lod_coverage_error_max,lod_exact_error,lod_triangles_drawn,lod_switches,lod_popping_coverage_max,lod_popping_colour_max\n",
    );
    for r in rows {
        s.push_str(&format!(
            "\"{}\",{},\"{}\",{},{},{},{:.0},{},{:.4},{:.4},{:.6},{:.6},{},{:.3},{:.1},{:.0},{:.1},{:.1},{:.1},{:.1},{:.1},{}\n",
            r.label,
            r.method,
            r.cull,
            r.painter_key.unwrap_or(""),
            r.depth.unwrap_or(""),
            r.lod_tau.map_or(String::new(), |t| t.to_string()),
            r.triangles,
            r.frames,
            r.median_ms,
            r.p95_ms,
            r.error_rate,
            r.error_rate_max,
            r.frames_with_errors,
            r.overdraw,
            r.faces_drawn,
            r.pixels_written,
            r.nodes_visited,
            r.faces_culled_backface,
            r.faces_culled_frustum,
            r.culled_pvs,
            r.culled_portals,
            r.lod.as_ref().map_or_else(
                || ",,,,,,".to_string(),
                |l| format!(
                    "{:.6},{:.6},{:.6},{:.0},{},{:.6},{:.6}",
                    l.coverage_error,
                    l.coverage_error_max,
                    l.exact_error,
                    l.triangles_drawn,
                    l.switches,
                    l.popping_coverage_max,
                    l.popping_colour_max
                )
            )
        ));
    }
    s
}

/// A readable table for the terminal.
#[must_use]
pub fn table(rows: &[Row]) -> String {
    let mut s = format!(
        "{:<50} {:>9} {:>9} {:>9} {:>9} {:>8} {:>8}\n",
        "configuration", "median ms", "p95 ms", "error %", "max err %", "overdraw", "faces"
    );
    for r in rows {
        s.push_str(&format!(
            "{:<50} {:>9.3} {:>9.3} {:>9.4} {:>9.4} {:>8.2} {:>8.0}\n",
            r.label,
            r.median_ms,
            r.p95_ms,
            r.error_rate * 100.0,
            r.error_rate_max * 100.0,
            r.overdraw,
            r.faces_drawn
        ));
    }
    s
}

/// The speed-vs-accuracy chart: median frame time (log) against the pixel error rate, one
/// point per configuration, one series per method, the Pareto front drawn.
#[must_use]
pub fn speed_accuracy_chart(title: &str, rows: &[Row]) -> chart::Chart {
    let mut series: Vec<chart::Series> = Vec::new();
    let mut all = Vec::new();
    for r in rows {
        let name = match (r.painter_key, r.depth) {
            _ if r.lod_tau.is_some() => "LOD (error vs full detail)".to_string(),
            (Some(k), _) => format!("painter-{k}"),
            (None, Some(d)) if d != "inv-w" => format!("zbuffer-{d}"),
            _ => r.method.to_string(),
        };
        // Short culling labels: 0 = none, F = frustum, B = back-face, P = PVS, R = portals.
        let short = match r.cull.as_str() {
            "none" => "0".to_string(),
            c => c
                .split(',')
                .map(|s| if s == "portals" { "R".to_string() } else { s[..1].to_ascii_uppercase() })
                .collect::<String>(),
        };
        let short = r.lod_tau.map_or(short, |t| format!("t{t}"));
        let p = chart::Point { x: r.median_ms.max(1e-4), y: r.error_rate * 100.0, label: short };
        all.push(chart::Point { label: r.label.clone(), ..p.clone() });
        match series.iter_mut().find(|s| s.name == name) {
            Some(s) => s.points.push(p),
            None => {
                let colour = chart::colour(series.len());
                series.push(chart::Series { name, colour, points: vec![p], line: false, labels: true });
            }
        }
    }
    let front = chart::pareto_front(&all);
    series.push(chart::Series {
        name: "Pareto front".into(),
        colour: [40, 40, 40],
        points: front.into_iter().map(|p| chart::Point { label: String::new(), ..p }).collect(),
        line: true,
        labels: false,
    });
    chart::Chart {
        title: title.to_string(),
        x_label: "median frame time (ms, log scale); culling: 0 none, F frustum, B back-face, P PVS, R portals".into(),
        y_label: "pixels differing from raycast (%)".into(),
        log_x: true,
        log_y: false,
        series,
    }
}
