//! The software renderer. "What is visible" (the traversal of each visibility method and its
//! culling) stays apart from "how pixels are written" ([`raster`]: clipping, scan conversion,
//! span writers), joined by the narrow [`raster::SpanSink`] interface. The method, the culling
//! switches and what the span writers record are chosen once per frame; the inner loops are
//! monomorphised per choice, so no per-pixel branch looks at a mode.
//!
//! A frame: set up the view → the method's traversal picks faces (back-face and frustum culling,
//! counted) → each face is clipped (near plane, guard band), projected and scan-converted → the
//! span writer resolves visibility (depth test, or coverage for front-to-back).

pub mod camera;
pub mod cameras;
pub mod debug;
pub mod framebuffer;
mod methods;
pub mod overlay;
pub mod raster;
pub mod raycast;
pub mod shade;

use std::time::Instant;

use serde::Serialize;

pub use camera::{Camera, View};
pub use framebuffer::Framebuffer;

use crate::geom::Aabb;
use crate::level::{FaceKind, Level, MaterialFlags};
use shade::{build_ramp, RAMP_LEN};

/// A visibility method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum Method {
    /// Any order, per-pixel depth test.
    ZBuffer,
    /// BSP front-to-back with a coverage buffer: each pixel written once.
    FrontToBack,
    /// One ray per pixel centre through the BSP, in object precision: the reference.
    Raycast,
}

impl Method {
    pub const ALL: [Method; 3] = [Method::ZBuffer, Method::FrontToBack, Method::Raycast];

    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Method::ZBuffer => "zbuffer",
            Method::FrontToBack => "front-to-back",
            Method::Raycast => "raycast",
        }
    }

    #[must_use]
    pub fn parse(s: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.name() == s)
    }
}

/// Culling switches.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Cull {
    pub frustum: bool,
    pub backface: bool,
}

impl Default for Cull {
    fn default() -> Self {
        Self { frustum: true, backface: true }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    pub method: Method,
    pub cull: Cull,
    /// Near clip distance (map units).
    pub near: f64,
    /// Record the visible face of each pixel in [`Framebuffer::ids`].
    pub write_ids: bool,
    /// Count writes per pixel in [`Framebuffer::writes`] (overdraw).
    pub count_writes: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self { method: Method::FrontToBack, cull: Cull::default(), near: 0.5, write_ids: true, count_writes: false }
    }
}

/// What one frame did.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct FrameStats {
    pub method: &'static str,
    pub width: usize,
    pub height: usize,
    pub nodes_visited: u64,
    pub nodes_culled_frustum: u64,
    pub leaves_visited: u64,
    pub faces_considered: u64,
    pub faces_culled_backface: u64,
    pub faces_culled_frustum: u64,
    pub faces_drawn: u64,
    pub spans: u64,
    pub pixels_written: u64,
    pub pixels_covered: u64,
    /// Writes per covered pixel.
    pub overdraw: f64,
    pub camera_leaf: u32,
    pub time_ms: f64,
}

/// A level prepared for rendering: the colour ramp of every face and face bounds.
pub struct Scene {
    pub level: Level,
    face_ramp: Vec<u32>,
    ramps: Vec<[u32; RAMP_LEN]>,
    face_bounds: Vec<Aabb>,
}

impl Scene {
    #[must_use]
    pub fn new(level: Level) -> Self {
        let mut ramps: Vec<[u32; RAMP_LEN]> = Vec::new();
        let mut ramp_ids: std::collections::HashMap<(u32, u8, u8), u32> = std::collections::HashMap::new();
        let mut face_ramp = Vec::with_capacity(level.faces.len());
        let mut face_bounds = Vec::with_capacity(level.faces.len());
        for f in &level.faces {
            let m = &level.materials[f.material as usize];
            let n = level.planes[f.plane as usize].normal;
            // Doom's "fake contrast": walls facing east-west a little darker, north-south brighter.
            let contrast = match f.kind {
                FaceKind::Floor | FaceKind::Ceiling => 1u8,
                _ if n.z.abs() > 0.7 => 1,
                _ if n.x.abs() > 0.95 => 0,
                _ if n.y.abs() > 0.95 => 2,
                _ => 1,
            };
            let sky = m.flags.has(MaterialFlags::SKY);
            let key = (f.material, if sky { 255 } else { f.light }, contrast);
            let id = *ramp_ids.entry(key).or_insert_with(|| {
                ramps.push(build_ramp(m.colour, f.light, [0.9, 1.0, 1.1][contrast as usize], sky));
                (ramps.len() - 1) as u32
            });
            face_ramp.push(id);
            face_bounds.push(Aabb::from_points(level.face_points(f)));
        }
        Self { level, face_ramp, ramps, face_bounds }
    }

    #[must_use]
    pub(crate) fn ramp(&self, face: usize) -> &[u32; RAMP_LEN] {
        &self.ramps[self.face_ramp[face] as usize]
    }

    #[must_use]
    pub(crate) fn face_bounds(&self, face: usize) -> &Aabb {
        &self.face_bounds[face]
    }
}

/// Reusable per-frame buffers. One per thread that renders.
#[derive(Default)]
pub struct Renderer {
    raster: raster::RasterScratch,
    coverage: raster::Coverage,
}

impl Renderer {
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Render one frame into `fb` (resized to the view) and return its statistics.
    pub fn render(
        &mut self,
        scene: &Scene,
        camera: &Camera,
        options: &RenderOptions,
        fb: &mut Framebuffer,
    ) -> FrameStats {
        let t0 = Instant::now();
        let view = View::new(camera, fb.width, fb.height, options.near);
        fb.clear(options.count_writes);
        let mut stats = FrameStats {
            method: options.method.name(),
            width: fb.width,
            height: fb.height,
            camera_leaf: scene.level.point_leaf(camera.position),
            ..FrameStats::default()
        };
        match options.method {
            Method::ZBuffer => methods::zbuffer(self, scene, &view, options, fb, &mut stats),
            Method::FrontToBack => methods::front_to_back(self, scene, &view, options, fb, &mut stats),
            Method::Raycast => raycast::render(scene, &view, options, fb, &mut stats),
        }
        stats.overdraw =
            if stats.pixels_covered == 0 { 0.0 } else { stats.pixels_written as f64 / stats.pixels_covered as f64 };
        stats.time_ms = t0.elapsed().as_secs_f64() * 1e3;
        stats
    }
}
