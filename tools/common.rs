//! Shared by the tool binaries: loading any input, parsing camera and size arguments, and
//! turning errors into one-line messages and exit codes.

#![allow(dead_code)]

use std::path::Path;
use std::process::ExitCode;

use anyhow::{anyhow, bail, Context, Result};
use sightline::compile::{CompileOptions, CompileReport};
use sightline::level::Level;
use sightline::render::Camera;

/// Run a tool's body; print errors as `tool: message` (with causes) and exit 1.
pub fn run(tool: &str, body: impl FnOnce() -> Result<()>) -> ExitCode {
    match body() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let mut msg = format!("{tool}: error: {e}");
            for cause in e.chain().skip(1) {
                let c = cause.to_string();
                if !msg.contains(&c) {
                    msg.push_str(&format!(": {c}"));
                }
            }
            eprintln!("{msg}");
            ExitCode::FAILURE
        }
    }
}

/// A level from a `.lvl` file or a map source (RON, or `map` of a WAD) compiled in memory.
pub fn load_level(path: &Path, map: Option<&str>, options: &CompileOptions) -> Result<(Level, Option<CompileReport>)> {
    let (level, report) = sightline::load_level(path, map, options)?;
    if let Some(r) = &report {
        for w in &r.warning_list {
            eprintln!("{w}");
        }
    }
    Ok((level, report))
}

/// `WxH`, e.g. `640x480`.
pub fn parse_size(s: &str) -> Result<(usize, usize)> {
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(|| anyhow!("size {s:?} is not WIDTHxHEIGHT"))?;
    let w: usize = w.trim().parse().with_context(|| format!("bad width in {s:?}"))?;
    let h: usize = h.trim().parse().with_context(|| format!("bad height in {s:?}"))?;
    if w == 0 || h == 0 || w > 16384 || h > 16384 {
        bail!("size {w}x{h} is outside 1x1 .. 16384x16384");
    }
    Ok((w, h))
}

/// `X,Y,Z,YAW,PITCH` (degrees), or `start` for the level's player start.
pub fn parse_camera(s: &str, level: &Level, fov: f64) -> Result<Camera> {
    if s == "start" {
        let ps = level.player_start;
        return Ok(Camera { position: ps.eye, yaw: ps.yaw, pitch: 0.0, hfov: fov });
    }
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>().with_context(|| format!("bad number {p:?} in camera {s:?}")))
        .collect::<Result<_>>()?;
    if v.len() != 5 {
        bail!("camera {s:?} must be X,Y,Z,YAW,PITCH (5 numbers) or `start`");
    }
    if v.iter().any(|x| !x.is_finite()) {
        bail!("camera {s:?} has a non-finite number");
    }
    Ok(Camera { position: sightline::glam::DVec3::new(v[0], v[1], v[2]), yaw: v[3], pitch: v[4], hfov: fov })
}

/// Progress of a long stage on stderr: a bar on a terminal, a plain line every 10% otherwise
/// (logs and CI). Safe to update from worker threads.
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
    label: String,
    last_decile: std::sync::atomic::AtomicUsize,
    start: std::time::Instant,
}

impl Progress {
    pub fn new(label: &str) -> Self {
        use std::io::IsTerminal;
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::new(0);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{prefix:>10} [{bar:40}] {pos}/{len} {elapsed_precise} eta {eta}",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            b.set_prefix(label.to_string());
            b
        });
        Self { bar, label: label.to_string(), last_decile: 0.into(), start: std::time::Instant::now() }
    }

    pub fn update(&self, done: usize, total: usize) {
        if let Some(b) = &self.bar {
            b.set_length(total as u64);
            b.set_position(done as u64);
            return;
        }
        let decile = if total == 0 { 10 } else { done * 10 / total };
        let prev = self.last_decile.fetch_max(decile, std::sync::atomic::Ordering::Relaxed);
        if decile > prev {
            eprintln!(
                "{}: {:>3}% ({done}/{total}) {:.1} s",
                self.label,
                decile * 10,
                self.start.elapsed().as_secs_f64()
            );
        }
    }

    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
