//! Z-buffer: every face in level order (no tree), depth-tested per pixel in the chosen depth
//! format. Exact while the depth format has the precision; see `docs/visibility.md`.

use super::super::camera::View;
use super::super::faces::{covered_pixels, draw_face, face_visible, Frame};
use super::super::framebuffer::Framebuffer;
use super::super::options::{DepthFormat, DepthRange, FrameStats, RenderOptions};
use super::super::raster::SpanSink;
use super::super::walk::ALL_PLANES;
use super::super::writers::{with_key_sink, with_sink_flags, DepthKey, DepthSink, KeySink, RevF32, StdF32, StdInt};
use super::Scratch;
use crate::level::Level;

pub(crate) fn render(frame: &Frame, scratch: &mut Scratch, fb: &mut Framebuffer, stats: &mut FrameStats) {
    let options = frame.options;
    if options.depth == DepthFormat::InverseW {
        with_sink_flags!(options, inverse_w, frame, scratch, fb, stats);
    } else {
        let (n, f) = depth_planes(&frame.scene.level, frame.view, options);
        stats.depth_near = n;
        stats.depth_far = f;
        fb.zkeys.clear();
        fb.zkeys.resize(fb.width * fb.height, 0);
        // z = f/(f−n)·(1 − n·w): a = f/(f−n), b = a·n.
        let a = f / (f - n);
        let std = (a as f32, (a * n) as f32);
        match options.depth {
            DepthFormat::F32 => {
                with_key_sink!(options, keyed, StdF32 { a: std.0, b: std.1 }, frame, scratch, fb, stats)
            }
            DepthFormat::D24 => {
                let enc = StdInt { a: std.0, b: std.1, scale: ((1u32 << 24) - 1) as f32 };
                with_key_sink!(options, keyed, enc, frame, scratch, fb, stats)
            }
            DepthFormat::D16 => {
                let enc = StdInt { a: std.0, b: std.1, scale: 65535.0 };
                with_key_sink!(options, keyed, enc, frame, scratch, fb, stats)
            }
            DepthFormat::ReversedF32 | DepthFormat::InverseW => {
                let enc = RevF32 { c: (n * f / (f - n)) as f32, d: (n / (f - n)) as f32 };
                with_key_sink!(options, keyed, enc, frame, scratch, fb, stats)
            }
        }
    }
    stats.pixels_covered = covered_pixels(fb);
}

fn inverse_w<const IDS: bool, const COUNT: bool>(
    frame: &Frame,
    scratch: &mut Scratch,
    fb: &mut Framebuffer,
    stats: &mut FrameStats,
) {
    let mut sink = DepthSink::<IDS, COUNT>::new(fb);
    faces(frame, scratch, &mut sink, stats);
    stats.pixels_written = sink.pixels;
    stats.wall_columns = sink.columns_computed();
}

fn keyed<K: DepthKey, const IDS: bool, const COUNT: bool>(
    enc: K,
    frame: &Frame,
    scratch: &mut Scratch,
    fb: &mut Framebuffer,
    stats: &mut FrameStats,
) {
    let mut sink = KeySink::<K, IDS, COUNT>::new(enc, fb);
    faces(frame, scratch, &mut sink, stats);
    stats.pixels_written = sink.pixels;
}

/// The traversal: every face in level order, whatever the sink.
fn faces<S: SpanSink>(frame: &Frame, scratch: &mut Scratch, sink: &mut S, stats: &mut FrameStats) {
    let level = &frame.scene.level;
    for fi in 0..level.world_faces() {
        if !frame.filter.admits(level, level.faces[fi].leaf as usize, stats, 1) {
            continue;
        }
        if face_visible(frame, fi, ALL_PLANES, stats) && draw_face(&mut scratch.raster, frame, fi, sink, stats) {
            stats.faces_drawn += 1;
        }
    }
}

/// The near and far planes for the quantised formats: given, or fitted to the level and the
/// view (near = the clip distance, far = the farthest corner of the level's bounds along the
/// view axis: no more range than the scene needs).
fn depth_planes(level: &Level, view: &View, options: &RenderOptions) -> (f64, f64) {
    match options.depth_range {
        DepthRange::Given { near, far } => (near, far.max(near * (1.0 + 1e-6))),
        DepthRange::Fitted => {
            let b = &level.bounds;
            let mut far = view.near * 2.0;
            for i in 0..8 {
                let c = glam::DVec3::new(
                    if i & 1 == 0 { b.min.x } else { b.max.x },
                    if i & 2 == 0 { b.min.y } else { b.max.y },
                    if i & 4 == 0 { b.min.z } else { b.max.z },
                );
                far = far.max((c - view.origin).dot(view.forward));
            }
            (view.near, far * 1.001)
        }
    }
}
