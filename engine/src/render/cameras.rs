//! Seeded random cameras in a level's empty space, for tests and comparisons.

use glam::DVec3;

use super::Camera;
pub use crate::level::sample::{clear_of_solid, OpenLeaves, CLEARANCE};
use crate::level::Level;

/// `n` cameras at random points of open leaves (chosen by volume), each at least
/// [`CLEARANCE`] from solid space along every axis and diagonal, with random yaw and a pitch
/// in ±30°. The same level and seed always give the same cameras.
#[must_use]
pub fn random_cameras(level: &Level, n: usize, seed: u64) -> Vec<Camera> {
    cameras(crate::level::sample::random_viewpoints(level, n, seed))
}

/// Cameras at viewpoints, a 90° field of view.
fn cameras(v: Vec<crate::level::sample::Viewpoint>) -> Vec<Camera> {
    v.into_iter().map(|v| Camera { position: v.position, yaw: v.yaw, pitch: v.pitch, hfov: 90.0 }).collect()
}

/// `n` cameras where a Doom player's eyes are (see [`crate::level::sample::player_viewpoints`]):
/// eye height above a floor, random yaw, level. Like for like with a Doom engine's frames.
#[must_use]
pub fn player_cameras(level: &Level, n: usize, seed: u64) -> Vec<Camera> {
    cameras(crate::level::sample::player_viewpoints(level, n, seed))
}

/// One frame of a camera path.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
pub struct PathFrame {
    pub position: (f64, f64, f64),
    /// Degrees; 0 looks along +X, counterclockwise.
    pub yaw: f64,
    #[serde(default)]
    pub pitch: f64,
}

/// A camera path (`maps/paths/*.ron`): the frames a comparison or a regression test renders.
#[derive(Clone, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(rename = "CameraPath")]
pub struct CameraPath {
    /// Horizontal field of view, degrees.
    #[serde(default = "default_fov")]
    pub fov: f64,
    pub frames: Vec<PathFrame>,
}

fn default_fov() -> f64 {
    90.0
}

impl CameraPath {
    /// Parse a path; errors carry ron's line:column. Every frame must be finite.
    pub fn parse(text: &str) -> Result<CameraPath, String> {
        let p: CameraPath =
            ron::from_str(text).map_err(|e| format!("{}:{}: {}", e.span.start.line, e.span.start.col, e.code))?;
        if p.frames.is_empty() {
            return Err("the path has no frames".into());
        }
        if !(1.0..=179.0).contains(&p.fov) {
            return Err(format!("fov {} is outside 1..179 degrees", p.fov));
        }
        for (i, f) in p.frames.iter().enumerate() {
            let (x, y, z) = f.position;
            for (name, v) in [("x", x), ("y", y), ("z", z), ("yaw", f.yaw), ("pitch", f.pitch)] {
                if !v.is_finite() {
                    return Err(format!("frame {i}: {name} is {v}; it must be a finite number"));
                }
                if v.abs() >= 1e9 {
                    return Err(format!("frame {i}: {name} {v} is beyond the ±10^9 a level can hold"));
                }
            }
        }
        Ok(p)
    }

    #[must_use]
    pub fn cameras(&self) -> Vec<Camera> {
        self.frames
            .iter()
            .map(|f| Camera {
                position: DVec3::new(f.position.0, f.position.1, f.position.2),
                yaw: f.yaw,
                pitch: f.pitch.clamp(-89.0, 89.0),
                hfov: self.fov,
            })
            .collect()
    }
}
