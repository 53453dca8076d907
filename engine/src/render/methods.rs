//! The rasterizing visibility methods: their traversals (which faces, in what order, culled how)
//! and their span writers. Each method is entered once per frame; the span writers are generic
//! over what they record, so the per-pixel loops contain no mode tests.

use super::camera::View;
use super::raster::{FaceShade, SpanSink};
use super::shade::ramp_index;
use super::{FrameStats, Framebuffer, RenderOptions, Renderer, Scene};
use crate::level::ChildRef;

/// All frustum planes still to test.
const ALL_PLANES: u8 = 0b1_1111;

/// Depth-tested span writer.
struct DepthSink<'a, const IDS: bool, const COUNT: bool> {
    color: &'a mut [u32],
    depth: &'a mut [f32],
    ids: &'a mut [u32],
    writes: &'a mut [u16],
    width: usize,
    pixels: u64,
}

impl<const IDS: bool, const COUNT: bool> SpanSink for DepthSink<'_, IDS, COUNT> {
    #[inline]
    fn span(&mut self, y: usize, x0: usize, x1: usize, face: &FaceShade<'_>) {
        let row = face.row(y);
        let base = y * self.width;
        let color = &mut self.color[base + x0..base + x1];
        let depth = &mut self.depth[base + x0..base + x1];
        let mut xc = x0 as f32 + 0.5;
        let mut written = 0u64;
        for (k, (c, d)) in color.iter_mut().zip(depth.iter_mut()).enumerate() {
            let w = row + face.a * xc;
            xc += 1.0;
            if w > *d {
                *d = w;
                *c = face.ramp[ramp_index(w)];
                if IDS {
                    self.ids[base + x0 + k] = face.id;
                }
                if COUNT {
                    self.writes[base + x0 + k] += 1;
                }
                written += 1;
            }
        }
        self.pixels += written;
    }
}

/// Coverage-tested span writer: writes only pixels nothing has covered yet.
struct CoverSink<'a, const IDS: bool, const COUNT: bool> {
    color: &'a mut [u32],
    depth: &'a mut [f32],
    ids: &'a mut [u32],
    writes: &'a mut [u16],
    coverage: &'a mut super::raster::Coverage,
    width: usize,
    pixels: u64,
}

impl<const IDS: bool, const COUNT: bool> SpanSink for CoverSink<'_, IDS, COUNT> {
    #[inline]
    fn span(&mut self, y: usize, x0: usize, x1: usize, face: &FaceShade<'_>) {
        let row = face.row(y);
        let base = y * self.width;
        let (color, depth, ids, writes) = (&mut *self.color, &mut *self.depth, &mut *self.ids, &mut *self.writes);
        let mut pixels = 0u64;
        self.coverage.fill(y, x0 as u32, x1 as u32, |a, b| {
            let (a, b) = (a as usize, b as usize);
            let mut xc = a as f32 + 0.5;
            for i in base + a..base + b {
                let w = row + face.a * xc;
                xc += 1.0;
                depth[i] = w;
                color[i] = face.ramp[ramp_index(w)];
                if IDS {
                    ids[i] = face.id;
                }
                if COUNT {
                    writes[i] += 1;
                }
            }
            pixels += (b - a) as u64;
        });
        self.pixels += pixels;
    }
}

/// Set up the shading of face `fi` for this view, or `None` if the eye lies in its plane.
#[inline]
pub(crate) fn face_shade<'s>(scene: &'s Scene, view: &View, fi: usize) -> Option<FaceShade<'s>> {
    let face = &scene.level.faces[fi];
    let (a, b, c) = view.inverse_depth_gradient(&scene.level.planes[face.plane as usize])?;
    Some(FaceShade { a: a as f32, b: b as f32, c: c as f32, ramp: scene.ramp(fi), id: fi as u32 + 1 })
}

/// Draw one face through a sink; true if it produced any span.
#[inline]
fn draw_face<S: SpanSink>(
    r: &mut Renderer,
    scene: &Scene,
    view: &View,
    fi: usize,
    sink: &mut S,
    stats: &mut FrameStats,
) -> bool {
    let Some(shade) = face_shade(scene, view, fi) else { return false };
    let face = &scene.level.faces[fi];
    let spans = r.raster.draw(view, scene.level.face_points(face), &shade, sink);
    stats.spans += spans as u64;
    spans > 0
}

/// Back-face and frustum tests shared by the traversals. True if the face should be drawn.
#[inline]
fn face_visible(
    scene: &Scene,
    view: &View,
    options: &RenderOptions,
    fi: usize,
    mask: u8,
    stats: &mut FrameStats,
) -> bool {
    stats.faces_considered += 1;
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

macro_rules! with_sink_flags {
    ($options:expr, $f:ident, $($args:expr),*) => {
        match ($options.write_ids, $options.count_writes) {
            (true, true) => $f::<true, true>($($args),*),
            (true, false) => $f::<true, false>($($args),*),
            (false, true) => $f::<false, true>($($args),*),
            (false, false) => $f::<false, false>($($args),*),
        }
    };
}

/// Z-buffer: every face in level order, depth-tested per pixel.
pub(crate) fn zbuffer(
    r: &mut Renderer,
    scene: &Scene,
    view: &View,
    options: &RenderOptions,
    fb: &mut Framebuffer,
    stats: &mut FrameStats,
) {
    with_sink_flags!(options, zbuffer_impl, r, scene, view, options, fb, stats);
    stats.pixels_covered = fb.depth.iter().filter(|&&d| d > 0.0).count() as u64;
}

fn zbuffer_impl<const IDS: bool, const COUNT: bool>(
    r: &mut Renderer,
    scene: &Scene,
    view: &View,
    options: &RenderOptions,
    fb: &mut Framebuffer,
    stats: &mut FrameStats,
) {
    let mut sink = DepthSink::<IDS, COUNT> {
        color: &mut fb.color,
        depth: &mut fb.depth,
        ids: &mut fb.ids,
        writes: &mut fb.writes,
        width: fb.width,
        pixels: 0,
    };
    for fi in 0..scene.level.faces.len() {
        if face_visible(scene, view, options, fi, ALL_PLANES, stats) && draw_face(r, scene, view, fi, &mut sink, stats)
        {
            stats.faces_drawn += 1;
        }
    }
    stats.pixels_written = sink.pixels;
}

/// Front-to-back: walk the BSP nearest child first, draw each leaf's faces through the coverage
/// buffer, stop once the screen is full.
pub(crate) fn front_to_back(
    r: &mut Renderer,
    scene: &Scene,
    view: &View,
    options: &RenderOptions,
    fb: &mut Framebuffer,
    stats: &mut FrameStats,
) {
    with_sink_flags!(options, front_to_back_impl, r, scene, view, options, fb, stats);
    stats.pixels_covered = stats.pixels_written;
}

fn front_to_back_impl<const IDS: bool, const COUNT: bool>(
    r: &mut Renderer,
    scene: &Scene,
    view: &View,
    options: &RenderOptions,
    fb: &mut Framebuffer,
    stats: &mut FrameStats,
) {
    let mut coverage = std::mem::take(&mut r.coverage);
    coverage.reset(fb.width, fb.height);
    let mut sink = CoverSink::<IDS, COUNT> {
        color: &mut fb.color,
        depth: &mut fb.depth,
        ids: &mut fb.ids,
        writes: &mut fb.writes,
        coverage: &mut coverage,
        width: fb.width,
        pixels: 0,
    };
    let level = &scene.level;
    let mask0 = if options.cull.frustum { ALL_PLANES } else { 0 };
    let mut stack: Vec<(ChildRef, u8)> = vec![(level.root, mask0)];
    while let Some((c, mut mask)) = stack.pop() {
        if sink.coverage.is_full() {
            break;
        }
        if c.is_leaf() {
            let l = &level.leaves[c.index() as usize];
            if l.face_count == 0 {
                continue;
            }
            stats.leaves_visited += 1;
            for fi in l.first_face as usize..(l.first_face + l.face_count) as usize {
                if face_visible(scene, view, options, fi, mask, stats)
                    && draw_face(r, scene, view, fi, &mut sink, stats)
                {
                    stats.faces_drawn += 1;
                }
            }
            continue;
        }
        let node = &level.nodes[c.index() as usize];
        stats.nodes_visited += 1;
        if mask != 0 {
            match view.cull_box(&node.bounds, mask) {
                None => {
                    stats.nodes_culled_frustum += 1;
                    continue;
                }
                Some(m) => mask = m,
            }
        } else if node.bounds.is_empty() {
            continue;
        }
        let behind = level.planes[node.plane as usize].distance(view.origin) < 0.0;
        let near = usize::from(behind);
        // Stack: push the far child first so the near one is walked first.
        stack.push((node.children[near ^ 1], mask));
        stack.push((node.children[near], mask));
    }
    stats.pixels_written = sink.pixels;
    r.coverage = coverage;
}
