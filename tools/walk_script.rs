//! Walk scripts (`walk --script FILE.ron`): timed events in simulation time, so a replay gives
//! the same result at any frame rate, with or without a window. Format: `docs/walk-script.md`.
//! Here the format and its checks (the fuzz targets and the suite reach them); `walk` plays it.

use std::path::Path;

use anyhow::{bail, Context, Result};
use serde::Deserialize;

use sightline::render::Method;

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
pub enum Control {
    Forward,
    Back,
    Left,
    Right,
    Jump,
    Crouch,
    Run,
    /// The Left / Right arrows and Page Up / Page Down.
    TurnLeft,
    TurnRight,
    LookUp,
    LookDown,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
pub enum Action {
    Press(Control),
    Release(Control),
    /// Turn by degrees (yaw left-positive, pitch up-positive).
    Turn {
        yaw: f64,
        pitch: f64,
    },
    Noclip,
    /// `zbuffer`, `front-to-back` or `raycast`.
    Method(String),
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Event {
    /// Seconds of simulation time.
    pub at: f64,
    #[serde(rename = "do")]
    pub action: Action,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WalkScript {
    /// Simulation ticks per second.
    #[serde(default = "default_tick_rate")]
    pub tick_rate: f64,
    /// Seconds of simulation; the run ends after it.
    pub duration: f64,
    pub events: Vec<Event>,
}

fn default_tick_rate() -> f64 {
    120.0
}

impl WalkScript {
    pub fn load(path: &Path) -> Result<WalkScript> {
        let text = sightline::input::read_text(path, sightline::input::Kind::Script)
            .with_context(|| format!("reading {}", path.display()))?;
        Self::parse(&text, path)
    }

    /// Parse and check script text (`path` names it in errors).
    pub fn parse(text: &str, path: &Path) -> Result<WalkScript> {
        let s: WalkScript = ron::Options::default().from_str(text).map_err(|e| {
            anyhow::anyhow!("{}:{}:{}: {}", path.display(), e.span.start.line, e.span.start.col, e.code)
        })?;
        if !(s.tick_rate.is_finite() && (10.0..=1000.0).contains(&s.tick_rate)) {
            bail!("{}: tick_rate {} must be between 10 and 1000", path.display(), s.tick_rate);
        }
        if !(s.duration.is_finite() && s.duration >= 0.0 && s.duration <= 3600.0) {
            bail!("{}: duration {} must be between 0 and 3600 seconds", path.display(), s.duration);
        }
        for (i, e) in s.events.iter().enumerate() {
            if !e.at.is_finite() || e.at < 0.0 {
                bail!("{}: events[{i}]: time {} is not a non-negative number", path.display(), e.at);
            }
            match &e.action {
                Action::Method(m) if Method::parse(m.as_str()).is_none() => {
                    bail!("{}: events[{i}]: unknown method {m:?}", path.display());
                }
                Action::Turn { yaw, pitch } if ![yaw, pitch].iter().all(|v| v.is_finite() && v.abs() <= 1.0e6) => {
                    bail!(
                        "{}: events[{i}]: Turn(yaw: {yaw}, pitch: {pitch}) must be finite degrees (at most 10^6)",
                        path.display()
                    );
                }
                _ => {}
            }
        }
        Ok(s)
    }

    /// Total ticks the script runs for.
    #[must_use]
    pub fn ticks(&self) -> u64 {
        (self.duration * self.tick_rate).round() as u64
    }
}
