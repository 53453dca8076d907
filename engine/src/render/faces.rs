//! The per-face steps every rasterizing method shares: back-face and frustum tests, the face's
//! shading set-up, clipping and scan conversion through a span writer, and the occlusion test
//! of front-to-back.

use super::camera::View;
pub(crate) use super::frame::Frame;
use super::framebuffer::Framebuffer;
use super::options::FrameStats;
use super::paint::Paint;
use super::raster::{Coverage, FaceShade, RasterScratch, SpanSink};
use crate::geom::Aabb;

/// Pixels some face covers (depth set), for the methods that may write a pixel more than once.
pub(crate) fn covered_pixels(fb: &Framebuffer) -> u64 {
    fb.depth.iter().filter(|&&d| d > 0.0).count() as u64
}

/// Set up the shading of face `fi` for this view, or `None` if the eye lies in its plane.
#[inline]
pub(crate) fn face_shade<'s>(frame: &Frame<'s>, fi: usize) -> Option<FaceShade<'s>> {
    let (scene, view) = (frame.scene, frame.view);
    let face = &scene.level.faces[fi];
    let g = view.inverse_depth_gradient(&scene.level.planes[face.plane as usize])?;
    let paint = match (scene.skin(), &scene.level.surfaces) {
        (Some(skin), Some(surf)) if frame.options.shading.textured() => skin.paint(frame, surf, fi, g),
        _ => Paint::Ramp,
    };
    Some(FaceShade { a: g.0 as f32, b: g.1 as f32, c: g.2 as f32, ramp: scene.ramp(fi), id: fi as u32 + 1, paint })
}

/// Draw one face through a sink; true if it produced any span.
#[inline]
pub(crate) fn draw_face<S: SpanSink>(
    raster: &mut RasterScratch,
    frame: &Frame,
    fi: usize,
    sink: &mut S,
    stats: &mut FrameStats,
) -> bool {
    let Some(shade) = face_shade(frame, fi) else { return false };
    let level = &frame.scene.level;
    let spans = raster.draw(frame.view, level.face_points(&level.faces[fi]), &shade, sink);
    stats.spans += spans as u64;
    spans > 0
}

/// Back-face and frustum tests shared by the traversals. True if the face should be drawn.
#[inline]
pub(crate) fn face_visible(frame: &Frame, fi: usize, mask: u8, stats: &mut FrameStats) -> bool {
    stats.faces_considered += 1;
    let (scene, view, options) = (frame.scene, frame.view, frame.options);
    let face = &scene.level.faces[fi];
    if options.cull.backface && scene.level.planes[face.plane as usize].distance(view.origin) <= 0.0 {
        stats.faces_culled_backface += 1;
        return false;
    }
    if options.cull.frustum && mask != 0 && view.cull_box(scene.face_bounds(fi), mask).is_none() {
        stats.faces_culled_frustum += 1;
        return false;
    }
    true
}

/// Is the screen rectangle of `b` (seen from outside it, wholly in front of the near plane)
/// already covered? Conservative: false whenever the box cannot be projected.
#[inline]
pub(crate) fn occluded(view: &View, b: &Aabb, coverage: &Coverage) -> bool {
    if b.contains(view.origin) {
        return false;
    }
    let (mut x0, mut y0, mut x1, mut y1) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for i in 0..8 {
        let c = glam::DVec3::new(
            if i & 1 == 0 { b.min.x } else { b.max.x },
            if i & 2 == 0 { b.min.y } else { b.max.y },
            if i & 4 == 0 { b.min.z } else { b.max.z },
        );
        let v = view.to_view(c);
        if v.z < view.near {
            return false;
        }
        let (sx, sy) = view.project(v);
        x0 = x0.min(sx);
        y0 = y0.min(sy);
        x1 = x1.max(sx);
        y1 = y1.max(sy);
    }
    // Whole pixels whose centres the box could reach, one pixel of margin.
    let (w, h) = (view.width as f64, view.height as f64);
    let (px0, px1) = ((x0 - 1.0).max(0.0), (x1 + 1.0).min(w));
    let (py0, py1) = ((y0 - 1.0).max(0.0), (y1 + 1.0).min(h));
    if !(px0 < px1 && py0 < py1) {
        return true; // off screen entirely (the frustum test usually catches this first)
    }
    let (ix0, ix1) = (px0 as u32, px1.ceil() as u32);
    (py0 as usize..(py1.ceil() as usize).min(view.height)).all(|y| coverage.covered(y, ix0, ix1))
}
