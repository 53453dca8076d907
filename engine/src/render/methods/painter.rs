//! Painter's algorithm: the faces that survive culling, sorted far to near by their key, drawn
//! overwriting. No BSP: wrong wherever the key misorders two overlapping faces (and on cycles).

use super::super::faces::{covered_pixels, draw_face, face_visible, Frame};
use super::super::framebuffer::Framebuffer;
use super::super::options::{FrameStats, PainterKey};
use super::super::walk::ALL_PLANES;
use super::super::writers::{with_sink_flags, OverSink};
use super::Scratch;

pub(crate) fn render(frame: &Frame, scratch: &mut Scratch, fb: &mut Framebuffer, stats: &mut FrameStats) {
    with_sink_flags!(frame.options, sorted, frame, scratch, fb, stats);
    stats.pixels_covered = covered_pixels(fb);
}

fn sorted<const IDS: bool, const COUNT: bool>(
    frame: &Frame,
    scratch: &mut Scratch,
    fb: &mut Framebuffer,
    stats: &mut FrameStats,
) {
    let (level, view) = (&frame.scene.level, frame.view);
    let mut sort = std::mem::take(&mut scratch.sort);
    sort.clear();
    for fi in 0..level.world_faces() {
        if !frame.filter.admits(level, level.faces[fi].leaf as usize, stats, 1) {
            continue;
        }
        if !face_visible(frame, fi, ALL_PLANES, stats) {
            continue;
        }
        let zs = level.face_points(&level.faces[fi]).map(|p| (p - view.origin).dot(view.forward));
        let key = match frame.options.painter_key {
            PainterKey::Farthest => zs.fold(f64::NEG_INFINITY, f64::max),
            PainterKey::Nearest => zs.fold(f64::INFINITY, f64::min),
            PainterKey::Centroid => {
                let (sum, n) = zs.fold((0.0, 0usize), |(s, n), z| (s + z, n + 1));
                sum / n.max(1) as f64
            }
        };
        sort.push((key, fi as u32));
    }
    // Far first; equal keys in face order, so frames are deterministic.
    sort.sort_unstable_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let mut sink = OverSink::<IDS, COUNT>::new(fb);
    for &(_, fi) in &sort {
        if draw_face(&mut scratch.raster, frame, fi as usize, &mut sink, stats) {
            stats.faces_drawn += 1;
        }
    }
    stats.pixels_written = sink.pixels;
    stats.wall_columns = sink.columns_computed();
    scratch.sort = sort;
}
