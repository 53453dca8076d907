//! Renderer speed: the targets, measured side by side in one run.
//!
//!     cargo bench --bench render -- [--maps N] [--cameras N] [--out FILE.md]
//!     cargo bench --bench render -- --profile textured|flat [--maps N] [--passes N] [--size WxH]
//!         (one configuration on the players' views, 20 passes at 640x400 unless told, for
//!         `perf record`; ms a frame, no table)
//!
//! 1. Freedoom at 640x400: `front-to-back` with frustum + back-face + PVS culling, median frame
//!    time per map over seeded cameras, textured and lit (the default) and flat, same cameras;
//!    anchor: crispy-doom's render-only cost at 640x400, measured in this run by
//!    `../shared/tools/doom_render_anchor.py` (`SIGHTLINE_ANCHOR=PATH` points elsewhere; without
//!    crispy-doom the table says so).
//! 2. 1920x1080: the same, against the machine's own depth-tested span fill for the same pixel
//!    count (a tight loop writing colour and depth with a depth test, measured in this run), and
//!    textured against a textured span fill (per pixel: a divide, two products, the texel and
//!    its light row, as the renderer's textured writer does).
//! 3. The largest Freedoom map: `front-to-back` + culling against `zbuffer` with no culling.
//!
//! Every configuration renders the same cameras interleaved, so they share the machine's state.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use sightline::compile::{compile, CompileOptions};
use sightline::level::sample::EYE_HEIGHT;
use sightline::level::Level;
use sightline::render::cameras::{player_cameras, random_cameras};
use sightline::render::{Camera, Cull, Framebuffer, Method, RenderOptions, Renderer, Scene, Shading};
use sightline::source::wad::import::import;
use sightline::source::wad::Wad;
use sightline::source::Source;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        0.0
    } else {
        v[v.len() / 2]
    }
}

/// Best of `reps` renders per camera, then the median over cameras (ms).
fn frame_ms(scene: &Scene, cams: &[Camera], opts: &RenderOptions, w: usize, h: usize, reps: usize) -> f64 {
    let mut r = Renderer::new();
    let mut fb = Framebuffer::new(w, h);
    let times = cams
        .iter()
        .map(|cam| {
            (0..reps)
                .map(|_| {
                    let t = Instant::now();
                    r.render(scene, cam, opts, &mut fb);
                    t.elapsed().as_secs_f64() * 1e3
                })
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    median(times)
}

/// The depth-tested span fill kernel: `rows` spans of `w` pixels, interpolating 1/z, testing and
/// writing colour and depth (what the rasterizer's inner loop does, without setup). Returns
/// the best time in ms over `reps` fills of a `w`×`h` screen.
fn span_fill_ms(w: usize, h: usize, reps: usize) -> f64 {
    let mut color = vec![0u32; w * h];
    let mut depth = vec![0f32; w * h];
    let mut best = f64::INFINITY;
    for rep in 0..reps {
        depth.fill(0.0);
        let t = Instant::now();
        for y in 0..h {
            let row = &mut depth[y * w..(y + 1) * w];
            let crow = &mut color[y * w..(y + 1) * w];
            let (a, mut wv) = (1e-6f32, 0.01f32 + y as f32 * 1e-6 + rep as f32 * 1e-9);
            for (d, c) in row.iter_mut().zip(crow.iter_mut()) {
                if wv > *d {
                    *d = wv;
                    *c = (wv.to_bits() >> 8) | 0x0040_4040;
                }
                wv += a;
            }
        }
        best = best.min(t.elapsed().as_secs_f64() * 1e3);
        std::hint::black_box((&color, &depth));
    }
    best
}

/// The textured span fill kernel: per pixel, interpolate `w`, `u·w`, `v·w`, test depth, divide,
/// fetch a 64x64 texel and look its colour up in a light row (a light index from `w`), as the
/// renderer's textured writer does without set-up. Best ms over `reps` fills.
fn textured_fill_ms(w: usize, h: usize, reps: usize) -> f64 {
    let tex: Vec<u8> = (0..64 * 64).map(|i| ((i * 7919) % 251) as u8).collect();
    let lut: Vec<u32> = (0..32 * 256).map(|i| (i as u32).wrapping_mul(2_654_435_761) >> 8).collect();
    let rows: Vec<u8> = (0..128).map(|j| (j / 4) as u8).collect();
    let mut color = vec![0u32; w * h];
    let mut depth = vec![0f32; w * h];
    let mut best = f64::INFINITY;
    for rep in 0..reps {
        depth.fill(0.0);
        let t = Instant::now();
        for y in 0..h {
            let (a, row) = (1e-6f32, 0.01f32 + y as f32 * 1e-6 + rep as f32 * 1e-9);
            let (au, urow, av, vrow) = (0.003f32, 0.2 + y as f32 * 1e-4, 1e-5f32, 0.5 + y as f32 * 3e-3);
            let mut xc = 0.5f32;
            for x in 0..w {
                let i = y * w + x;
                let wv = row + a * xc;
                let (uw, vw) = (urow + au * xc, vrow + av * xc);
                xc += 1.0;
                if wv > depth[i] {
                    depth[i] = wv;
                    let inv = 1.0 / wv;
                    let (u, v) = ((uw * inv) as i32 as u32 & 63, (vw * inv) as i32 as u32 & 63);
                    let li = ((inv * 0.0625) as usize).min(127);
                    color[i] = lut[(usize::from(rows[li]) << 8) | usize::from(tex[(v * 64 + u) as usize])];
                }
            }
        }
        best = best.min(t.elapsed().as_secs_f64() * 1e3);
        std::hint::black_box((&color, &depth));
    }
    best
}

/// crispy-doom's render-only ms per frame at 640x400, measured now (`None` if it cannot be).
fn crispy_anchor() -> Option<f64> {
    let script = std::env::var_os("SIGHTLINE_ANCHOR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/tools/doom_render_anchor.py"));
    if !script.is_file() {
        eprintln!("anchor: {} not found; the anchor is not measured", script.display());
        return None;
    }
    eprintln!("anchor: crispy-doom at 640x400 (a few minutes) ...");
    let out = std::process::Command::new("python3")
        .arg(&script)
        .args(["--engine", "crispy-hi", "--json"])
        .stderr(std::process::Stdio::inherit())
        .output()
        .ok()?;
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text.lines().rev().find(|l| l.trim_start().starts_with('{'))?;
    let v: serde_json::Value = serde_json::from_str(line).ok()?;
    v.get("render_ms").and_then(serde_json::Value::as_f64)
}

fn freedoom_levels(max_maps: usize) -> Vec<(String, Level)> {
    let mut out = Vec::new();
    for which in ["freedoom1", "freedoom2"] {
        let path = PathBuf::from(format!("/usr/share/games/doom/{which}.wad"));
        let wad = Wad::open(&path).unwrap_or_else(|e| panic!("{e} (apt-get install freedoom)"));
        for name in wad.map_names().into_iter().take(max_maps) {
            let dm = wad.read_map(&name).unwrap();
            let (map, warnings) = import(&wad, &dm).unwrap();
            let (level, _) = compile(&Source::Map2D(map), &path, &CompileOptions::default(), warnings).unwrap();
            out.push((format!("{which} {name}"), level));
        }
    }
    out
}

fn main() {
    let (mut max_maps, mut ncams, mut out) = (usize::MAX, 12usize, None::<PathBuf>);
    let (mut profile, mut passes, mut pw, mut ph) = (None::<String>, 20usize, 640usize, 400usize);
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--maps" => max_maps = it.next().and_then(|s| s.parse().ok()).expect("--maps N"),
            "--cameras" => ncams = it.next().and_then(|s| s.parse().ok()).expect("--cameras N"),
            "--out" => out = it.next().map(PathBuf::from),
            "--profile" => profile = it.next(),
            "--passes" => passes = it.next().and_then(|s| s.parse().ok()).expect("--passes N"),
            "--size" => {
                let v = it.next().expect("--size WxH");
                let (a, b) = v.split_once('x').expect("--size WxH");
                (pw, ph) = (a.parse().expect("--size WxH"), b.parse().expect("--size WxH"));
            }
            "--bench" => {}
            other => panic!("unknown argument {other}"),
        }
    }
    eprintln!("compiling Freedoom maps ...");
    let levels = freedoom_levels(max_maps);
    let culled = RenderOptions {
        method: Method::FrontToBack,
        cull: Cull { portals: false, ..Cull::ALL },
        write_ids: false,
        ..RenderOptions::default()
    };
    let portals = RenderOptions { cull: Cull::ALL, ..culled };
    let zb_none =
        RenderOptions { method: Method::ZBuffer, cull: Cull::NONE, write_ids: false, ..RenderOptions::default() };
    let flat = RenderOptions { shading: Shading::Flat, ..culled };
    if let Some(what) = profile {
        // For perf: only one configuration, on the players' views, many times; no table.
        let opts = match what.as_str() {
            "textured" => culled,
            "flat" => flat,
            other => panic!("--profile textured|flat, not {other}"),
        };
        let t = Instant::now();
        let (mut frames, mut world, mut objects) = (0usize, 0.0, 0.0);
        let (mut spans, mut pixels, mut faces) = (0u64, 0u64, 0u64);
        for (_, level) in &levels {
            let scene = Scene::new(level.clone());
            let eyes = player_cameras(level, ncams, 5);
            let (mut r, mut fb) = (Renderer::new(), Framebuffer::new(pw, ph));
            for _ in 0..passes {
                for cam in &eyes {
                    let st = r.render(&scene, cam, &opts, &mut fb);
                    (world, objects) = (world + st.world_ms, objects + st.objects_ms);
                    (spans, pixels, faces) = (spans + st.spans, pixels + st.pixels_written, faces + st.faces_drawn);
                    frames += 1;
                }
            }
        }
        let n = frames as f64;
        eprintln!(
            "{what}: {frames} frames, {:.3} ms a frame (world {:.3}, sprites and objects {:.3}); a frame: {:.0} faces drawn, {:.0} spans, {:.0} pixels",
            t.elapsed().as_secs_f64() * 1e3 / n,
            world / n,
            objects / n,
            faces as f64 / n,
            spans as f64 / n,
            pixels as f64 / n
        );
        return;
    }
    let anchor = crispy_anchor();
    let mut md = String::from("# Renderer speed\n\n");
    let _ = writeln!(md, "`cargo bench --bench render` — {} Freedoom maps, {ncams} seeded cameras each, best of 3 renders per camera, median over cameras; one thread.\n", levels.len());

    // 1. 640x400 on every map.
    eprintln!("640x400 ...");
    let (w, h) = (640, 400);
    let mut rows = Vec::new();
    let mut largest: Option<(usize, &str, &Level)> = None;
    for (name, level) in &levels {
        let cams = random_cameras(level, ncams, 5);
        let scene = Scene::new(level.clone());
        let a = frame_ms(&scene, &cams, &culled, w, h, 3);
        let b = frame_ms(&scene, &cams, &portals, w, h, 3);
        let f = frame_ms(&scene, &cams, &flat, w, h, 3);
        let eyes = player_cameras(level, ncams, 5);
        let pa = frame_ms(&scene, &eyes, &culled, w, h, 3);
        let pf = frame_ms(&scene, &eyes, &flat, w, h, 3);
        rows.push((name.clone(), level.faces.len(), a, b, f, pa, pf));
        if largest.is_none_or(|l| level.faces.len() > l.0) {
            largest = Some((level.faces.len(), name, level));
        }
    }
    let med_all = median(rows.iter().map(|r| r.2).collect());
    let med_portals = median(rows.iter().map(|r| r.3).collect());
    let med_flat = median(rows.iter().map(|r| r.4).collect());
    let med_eye = median(rows.iter().map(|r| r.5).collect());
    let med_eye_flat = median(rows.iter().map(|r| r.6).collect());
    let _ = writeln!(md, "## 640x400, front-to-back + frustum + back-face + PVS, textured and lit\n");
    let anchor_text = match anchor {
        Some(ms) => format!(
            "Anchor, measured in this run: crispy-doom's render-only cost at 640x400 (textured, lit columns), {ms:.3} ms a frame: ours is **{:.2}×** it \
             on the seeded cameras and **{:.2}×** it on the players' views.",
            med_all / ms,
            med_eye / ms
        ),
        None => "Anchor: NOT MEASURED in this run (crispy-doom or the anchor script is missing; see the bench's docs).".to_string(),
    };
    let _ = writeln!(
        md,
        "Median over maps of the per-map median frame time: **{med_all:.3} ms** ({:.0} frames/s); with portal culling as well: {med_portals:.3} ms. \
         The same cameras flat (one colour per face, `--light flat`): {med_flat:.3} ms, so textures and light cost {:.2}× the flat fill.\n\n\
         The seeded cameras float anywhere in open space with a pitch in ±30°; a Doom engine draws a player's view: {EYE_HEIGHT} units above a floor, level. \
         The same number of such views per map (`cameras::player_cameras`, the like-for-like comparison with crispy-doom's demo frames): \
         textured and lit **{med_eye:.3} ms**, flat {med_eye_flat:.3} ms ({:.2}×).\n\n{anchor_text}\n",
        1e3 / med_all,
        med_all / med_flat,
        med_eye / med_eye_flat
    );
    let _ = writeln!(
        md,
        "| map | faces | textured F+B+PVS ms | F+B+PVS+portals ms | flat F+B+PVS ms | players' views textured ms | players' views flat ms |\n|---|---:|---:|---:|---:|---:|---:|"
    );
    for (n, f, a, b, fl, pa, pf) in &rows {
        let _ = writeln!(md, "| {n} | {f} | {a:.3} | {b:.3} | {fl:.3} | {pa:.3} | {pf:.3} |");
    }

    // 2. 1920x1080 against the span fill kernel.
    eprintln!("1920x1080 ...");
    let (w, h) = (1920, 1080);
    let fill = span_fill_ms(w, h, 20);
    let mut big = Vec::new();
    for (_, level) in levels.iter().step_by((levels.len() / 8).max(1)) {
        let cams = random_cameras(level, ncams.min(6), 9);
        let scene = Scene::new(level.clone());
        big.push(frame_ms(&scene, &cams, &culled, w, h, 2));
    }
    let fill2 = span_fill_ms(w, h, 20).min(fill);
    let tfill = textured_fill_ms(w, h, 20);
    let big_med = median(big);
    let _ = writeln!(
        md,
        "\n## 1920x1080\n\nDepth-tested span fill of the whole screen: {fill2:.3} ms ({:.2} Gpixel/s). front-to-back + culling, median over {} maps: \
         {big_med:.3} ms = {:.2}× the fill. Textured span fill of the same pixels: {tfill:.3} ms; the textured renderer is **{:.2}×** it (target ≤ 2×).\n",
        (w * h) as f64 / fill2 / 1e6,
        levels.iter().step_by((levels.len() / 8).max(1)).count(),
        big_med / fill2,
        big_med / tfill
    );

    // 3. The largest map: culling vs none.
    if let Some((faces, name, level)) = largest {
        eprintln!("largest map {name} ...");
        let cams = random_cameras(level, ncams, 13);
        let scene = Scene::new(level.clone());
        let (w, h) = (640, 400);
        let mut f2b = Vec::new();
        let mut zb = Vec::new();
        for cam in &cams {
            f2b.push(frame_ms(&scene, std::slice::from_ref(cam), &culled, w, h, 3));
            zb.push(frame_ms(&scene, std::slice::from_ref(cam), &zb_none, w, h, 3));
        }
        let (a, b) = (median(f2b), median(zb));
        let _ = writeln!(
            md,
            "## The largest map ({name}, {faces} faces), 640x400\n\nzbuffer without culling {b:.3} ms; front-to-back + frustum + back-face + PVS {a:.3} ms: **{:.1}× faster** (target ≥ 10×).\n",
            b / a
        );
    }
    match out {
        Some(p) => {
            std::fs::write(&p, &md).unwrap();
            eprintln!("wrote {}", p.display());
        }
        None => print!("{md}"),
    }
}
