//! The brush models' pass: every drawn model's faces through the depth buffer, after the world
//! and before the objects, the same in every rasterizing method (the ray cast meets them itself,
//! by the same rule: a model's pixel is written where it is strictly nearer than what is there,
//! the first face in level order keeping a tie). Model faces are one-sided whatever the culling
//! switches say (a brush's back faces are inside it), and frustum-culled by their model's box.

use super::faces::{draw_face, Frame};
use super::framebuffer::Framebuffer;
use super::options::FrameStats;
use super::raster::RasterScratch;
use super::walk::ALL_PLANES;
use super::writers::{with_sink_flags, DepthSink};

/// Draw the level's drawn models into `fb`.
pub(crate) fn draw(frame: &Frame, raster: &mut RasterScratch, fb: &mut Framebuffer, stats: &mut FrameStats) {
    with_sink_flags!(frame.options, depth_tested, frame, raster, fb, stats);
}

fn depth_tested<const IDS: bool, const COUNT: bool>(
    frame: &Frame,
    raster: &mut RasterScratch,
    fb: &mut Framebuffer,
    stats: &mut FrameStats,
) {
    let mut sink = DepthSink::<IDS, COUNT>::new(fb);
    for fi in faces(frame) {
        if draw_face(raster, frame, fi, &mut sink, stats) {
            stats.faces_drawn += 1;
        }
    }
    stats.pixels_written += sink.pixels;
}

/// The model faces this frame may draw, in level order: of a drawn model whose box is in the
/// frustum, facing the eye.
pub(crate) fn faces<'a>(frame: &'a Frame<'_>) -> impl Iterator<Item = usize> + 'a {
    let (level, view) = (&frame.scene.level, frame.view);
    level
        .models
        .iter()
        .filter(move |m| m.drawn && m.face_count > 0 && view.cull_box(&m.bounds, ALL_PLANES).is_some())
        .flat_map(|m| m.first_face as usize..(m.first_face + m.face_count) as usize)
        .filter(move |&fi| level.planes[level.faces[fi].plane as usize].distance(view.origin) > 0.0)
}
