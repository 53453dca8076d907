//! The rasterizing visibility methods: their traversals (which faces, in what order, culled how)
//! and their span writers. Each method is entered once per frame; the span writers are generic
//! over what they record, so the per-pixel loops contain no mode tests.

use super::camera::View;
use super::raster::{FaceShade, SpanSink};
use super::shade::{ramp_index, RAMP_LEN};
use super::{DepthFormat, DepthRange, FrameStats, Framebuffer, PainterKey, RenderOptions, Renderer, Scene};
use crate::level::ChildRef;

/// Which leaves this frame may draw: the PVS row of the camera's cluster and/or the leaves the
/// portal flood reached. Off stages admit everything (also with no PVS in the level, or the
/// camera in solid).
struct PvsRow {
    row: Vec<u8>,
    on: bool,
    /// Per leaf, the screen rectangle it was reached with (`x0 >= x1`: not reached).
    rects: Vec<[i32; 4]>,
    portals_on: bool,
}

impl PvsRow {
    fn new(r: &mut Renderer, scene: &Scene, view: &View, options: &RenderOptions, stats: &mut FrameStats) -> PvsRow {
        let mut row = std::mem::take(&mut r.pvs_row);
        let level = &scene.level;
        let leaf = level.point_leaf(view.origin) as usize;
        let on = options.cull.pvs
            && level.pvs.as_ref().is_some_and(|pvs| {
                let c = level.leaves[leaf].cluster;
                c != u32::MAX && pvs.row_into(c, &mut row)
            });
        let mut rects = std::mem::take(&mut r.portal_rects);
        let portals_on = options.cull.portals && level.leaves[leaf].contents.is_open() && {
            let t = std::time::Instant::now();
            super::portals::flood(level, view, leaf, &mut rects, &mut r.portal_stack, stats);
            stats.portal_ms = t.elapsed().as_secs_f64() * 1e3;
            true
        };
        PvsRow { row, on, rects, portals_on }
    }

    /// Is leaf `leaf` admitted? Counts what each stage rules out.
    #[inline]
    fn admits(&self, scene: &Scene, leaf: usize, stats: &mut FrameStats, faces: u64) -> bool {
        if self.on {
            let c = scene.level.leaves[leaf].cluster as usize;
            if !(c != u32::MAX as usize && self.row.get(c >> 3).is_some_and(|b| b >> (c & 7) & 1 != 0)) {
                stats.leaves_culled_pvs += 1;
                stats.faces_culled_pvs += faces;
                return false;
            }
        }
        if self.portals_on {
            let r = self.rects[leaf];
            if r[0] >= r[2] || r[1] >= r[3] {
                stats.leaves_culled_portals += 1;
                stats.faces_culled_portals += faces;
                return false;
            }
        }
        true
    }

    fn give_back(self, r: &mut Renderer) {
        r.pvs_row = self.row;
        r.portal_rects = self.rects;
    }
}

/// Pixels some face covers (depth set), for the methods that may write a pixel more than once.
fn covered_pixels(fb: &Framebuffer) -> u64 {
    fb.depth.iter().filter(|&&d| d > 0.0).count() as u64
}

/// All frustum planes still to test.
const ALL_PLANES: u8 = 0b1_1111;

/// The span writer of the z-buffer (`TEST`: write where nearer than the depth buffer) and of
/// the painters (`!TEST`: overwrite). Both record depth; ids and write counts when asked.
struct PixelSink<'a, const TEST: bool, const IDS: bool, const COUNT: bool> {
    color: &'a mut [u32],
    depth: &'a mut [f32],
    ids: &'a mut [u32],
    writes: &'a mut [u16],
    width: usize,
    pixels: u64,
}

/// Depth-tested span writer.
type DepthSink<'a, const IDS: bool, const COUNT: bool> = PixelSink<'a, true, IDS, COUNT>;
/// Overwriting span writer (the painters): every span pixel is written, nearer or not.
type OverSink<'a, const IDS: bool, const COUNT: bool> = PixelSink<'a, false, IDS, COUNT>;

impl<'a, const TEST: bool, const IDS: bool, const COUNT: bool> PixelSink<'a, TEST, IDS, COUNT> {
    fn new(fb: &'a mut Framebuffer) -> Self {
        Self {
            color: &mut fb.color,
            depth: &mut fb.depth,
            ids: &mut fb.ids,
            writes: &mut fb.writes,
            width: fb.width,
            pixels: 0,
        }
    }
}

impl<const TEST: bool, const IDS: bool, const COUNT: bool> SpanSink for PixelSink<'_, TEST, IDS, COUNT> {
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
            // TEST is a constant: the overwriting writer has no test in its loop.
            if TEST && !(w > *d) {
                continue;
            }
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
        self.pixels += written;
    }
}

/// How a depth format turns the interpolated inverse depth `w` into a key (larger = nearer).
trait DepthKey: Copy {
    fn key(self, w: f32) -> u32;
}

/// Standard `z = a − b·w` in f32; smaller z nearer, so the key inverts the (positive) bits.
#[derive(Clone, Copy)]
struct StdF32 {
    a: f32,
    b: f32,
}
impl DepthKey for StdF32 {
    #[inline]
    fn key(self, w: f32) -> u32 {
        !(self.a - self.b * w).clamp(0.0, 1.0).to_bits()
    }
}

/// Standard `z` quantised to an integer of `scale + 1` levels.
#[derive(Clone, Copy)]
struct StdInt {
    a: f32,
    b: f32,
    scale: f32,
}
impl DepthKey for StdInt {
    #[inline]
    fn key(self, w: f32) -> u32 {
        let z = (self.a - self.b * w).clamp(0.0, 1.0);
        // +0.5 and truncate: `round()` is a libm call on baseline x86-64.
        self.scale as u32 - (z * self.scale + 0.5) as u32
    }
}

/// Reversed `1 − z = c·w − d`, larger nearer.
#[derive(Clone, Copy)]
struct RevF32 {
    c: f32,
    d: f32,
}
impl DepthKey for RevF32 {
    #[inline]
    fn key(self, w: f32) -> u32 {
        (self.c * w - self.d).max(0.0).to_bits()
    }
}

/// Depth-tested span writer over a depth format's keys.
struct KeySink<'a, K: DepthKey, const IDS: bool, const COUNT: bool> {
    enc: K,
    color: &'a mut [u32],
    depth: &'a mut [f32],
    zkeys: &'a mut [u32],
    ids: &'a mut [u32],
    writes: &'a mut [u16],
    width: usize,
    pixels: u64,
}

impl<K: DepthKey, const IDS: bool, const COUNT: bool> SpanSink for KeySink<'_, K, IDS, COUNT> {
    #[inline]
    fn span(&mut self, y: usize, x0: usize, x1: usize, face: &FaceShade<'_>) {
        let row = face.row(y);
        let base = y * self.width;
        let mut xc = x0 as f32 + 0.5;
        let mut written = 0u64;
        for i in base + x0..base + x1 {
            let w = row + face.a * xc;
            xc += 1.0;
            let k = self.enc.key(w);
            if k > self.zkeys[i] {
                self.zkeys[i] = k;
                self.depth[i] = w;
                self.color[i] = face.ramp[ramp_index(w)];
                if IDS {
                    self.ids[i] = face.id;
                }
                if COUNT {
                    self.writes[i] += 1;
                }
                written += 1;
            }
        }
        self.pixels += written;
    }
}

/// The near and far planes for the quantised formats.
fn depth_planes(scene: &Scene, view: &View, options: &RenderOptions) -> (f64, f64) {
    match options.depth_range {
        DepthRange::Given { near, far } => (near, far.max(near * (1.0 + 1e-6))),
        DepthRange::Fitted => {
            let b = &scene.level.bounds;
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
            // w from each pixel's own centre (exact in f32, the same value the incremental
            // form gives), so no add chains from pixel to pixel; slices drop the bounds checks.
            let ramp = face.ramp;
            let mut xc = a as f32 + 0.5;
            for (d, c) in depth[base + a..base + b].iter_mut().zip(&mut color[base + a..base + b]) {
                let w = row + face.a * xc;
                xc += 1.0;
                *d = w;
                *c = ramp[ramp_index(w)];
            }
            if IDS {
                ids[base + a..base + b].fill(face.id);
            }
            if COUNT {
                for v in &mut writes[base + a..base + b] {
                    *v += 1;
                }
            }
            pixels += (b - a) as u64;
        });
        self.pixels += pixels;
    }
}

/// Enter a node of a BSP walk: count it, frustum-test its bounds (narrowing the plane mask,
/// the subtree of a box wholly inside a plane skips that plane), skip empty ones. `None` if the
/// subtree is culled, else the mask for it and the index of the child on the eye's side.
#[inline]
fn enter_node(
    level: &crate::level::Level,
    view: &View,
    node: &crate::level::Node,
    mask: u8,
    stats: &mut FrameStats,
) -> Option<(u8, usize)> {
    stats.nodes_visited += 1;
    let mask = if mask != 0 {
        match view.cull_box(&node.bounds, mask) {
            None => {
                stats.nodes_culled_frustum += 1;
                return None;
            }
            Some(m) => m,
        }
    } else if node.bounds.is_empty() {
        return None;
    } else {
        0
    };
    let behind = level.planes[node.plane as usize].distance(view.origin) < 0.0;
    Some((mask, usize::from(behind)))
}

/// Is the screen rectangle of `b` (seen from outside it, wholly in front of the near plane)
/// already covered? Conservative: false whenever the box cannot be projected.
#[inline]
fn occluded(view: &View, b: &crate::geom::Aabb, coverage: &super::raster::Coverage) -> bool {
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

macro_rules! with_key_sink {
    ($options:expr, $f:ident, $enc:expr, $($args:expr),*) => {
        match ($options.write_ids, $options.count_writes) {
            (true, true) => $f::<_, true, true>($enc, $($args),*),
            (true, false) => $f::<_, true, false>($enc, $($args),*),
            (false, true) => $f::<_, false, true>($enc, $($args),*),
            (false, false) => $f::<_, false, false>($enc, $($args),*),
        }
    };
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

/// Z-buffer: every face in level order, depth-tested per pixel in the chosen depth format.
pub(crate) fn zbuffer(
    r: &mut Renderer,
    scene: &Scene,
    view: &View,
    options: &RenderOptions,
    fb: &mut Framebuffer,
    stats: &mut FrameStats,
) {
    if options.depth == DepthFormat::InverseW {
        with_sink_flags!(options, zbuffer_impl, r, scene, view, options, fb, stats);
    } else {
        let (n, f) = depth_planes(scene, view, options);
        stats.depth_near = n;
        stats.depth_far = f;
        fb.zkeys.clear();
        fb.zkeys.resize(fb.width * fb.height, 0);
        // z = f/(f−n)·(1 − n·w): a = f/(f−n), b = a·n.
        let a = f / (f - n);
        let std = (a as f32, (a * n) as f32);
        match options.depth {
            DepthFormat::F32 => {
                with_key_sink!(options, zbuffer_keys, StdF32 { a: std.0, b: std.1 }, r, scene, view, options, fb, stats)
            }
            DepthFormat::D24 => with_key_sink!(
                options,
                zbuffer_keys,
                StdInt { a: std.0, b: std.1, scale: ((1u32 << 24) - 1) as f32 },
                r,
                scene,
                view,
                options,
                fb,
                stats
            ),
            DepthFormat::D16 => with_key_sink!(
                options,
                zbuffer_keys,
                StdInt { a: std.0, b: std.1, scale: 65535.0 },
                r,
                scene,
                view,
                options,
                fb,
                stats
            ),
            DepthFormat::ReversedF32 | DepthFormat::InverseW => with_key_sink!(
                options,
                zbuffer_keys,
                RevF32 { c: (n * f / (f - n)) as f32, d: (n / (f - n)) as f32 },
                r,
                scene,
                view,
                options,
                fb,
                stats
            ),
        }
    }
    stats.pixels_covered = covered_pixels(fb);
}

fn zbuffer_impl<const IDS: bool, const COUNT: bool>(
    r: &mut Renderer,
    scene: &Scene,
    view: &View,
    options: &RenderOptions,
    fb: &mut Framebuffer,
    stats: &mut FrameStats,
) {
    let mut sink = DepthSink::<IDS, COUNT>::new(fb);
    zbuffer_faces(r, scene, view, options, &mut sink, stats);
    stats.pixels_written = sink.pixels;
}

#[allow(clippy::too_many_arguments)]
fn zbuffer_keys<K: DepthKey, const IDS: bool, const COUNT: bool>(
    enc: K,
    r: &mut Renderer,
    scene: &Scene,
    view: &View,
    options: &RenderOptions,
    fb: &mut Framebuffer,
    stats: &mut FrameStats,
) {
    let mut sink = KeySink::<K, IDS, COUNT> {
        enc,
        color: &mut fb.color,
        depth: &mut fb.depth,
        zkeys: &mut fb.zkeys,
        ids: &mut fb.ids,
        writes: &mut fb.writes,
        width: fb.width,
        pixels: 0,
    };
    zbuffer_faces(r, scene, view, options, &mut sink, stats);
    stats.pixels_written = sink.pixels;
}

/// The z-buffer's traversal: every face in level order, whatever the sink.
fn zbuffer_faces<S: SpanSink>(
    r: &mut Renderer,
    scene: &Scene,
    view: &View,
    options: &RenderOptions,
    sink: &mut S,
    stats: &mut FrameStats,
) {
    let pvs = PvsRow::new(r, scene, view, options, stats);
    for fi in 0..scene.level.faces.len() {
        if !pvs.admits(scene, scene.level.faces[fi].leaf as usize, stats, 1) {
            continue;
        }
        if face_visible(scene, view, options, fi, ALL_PLANES, stats) && draw_face(r, scene, view, fi, sink, stats) {
            stats.faces_drawn += 1;
        }
    }
    pvs.give_back(r);
}

/// Painter's algorithm: the faces that survive culling, sorted far to near by their key, drawn
/// overwriting. No BSP: wrong wherever the key misorders two overlapping faces.
pub(crate) fn painter(
    r: &mut Renderer,
    scene: &Scene,
    view: &View,
    options: &RenderOptions,
    fb: &mut Framebuffer,
    stats: &mut FrameStats,
) {
    with_sink_flags!(options, painter_impl, r, scene, view, options, fb, stats);
    stats.pixels_covered = covered_pixels(fb);
}

fn painter_impl<const IDS: bool, const COUNT: bool>(
    r: &mut Renderer,
    scene: &Scene,
    view: &View,
    options: &RenderOptions,
    fb: &mut Framebuffer,
    stats: &mut FrameStats,
) {
    let pvs = PvsRow::new(r, scene, view, options, stats);
    let level = &scene.level;
    let mut sort = std::mem::take(&mut r.sort);
    sort.clear();
    for fi in 0..level.faces.len() {
        if !pvs.admits(scene, level.faces[fi].leaf as usize, stats, 1) {
            continue;
        }
        if !face_visible(scene, view, options, fi, ALL_PLANES, stats) {
            continue;
        }
        let zs = level.face_points(&level.faces[fi]).map(|p| (p - view.origin).dot(view.forward));
        let key = match options.painter_key {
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
        if draw_face(r, scene, view, fi as usize, &mut sink, stats) {
            stats.faces_drawn += 1;
        }
    }
    stats.pixels_written = sink.pixels;
    r.sort = sort;
    pvs.give_back(r);
}

/// BSP back-to-front: the far child of every node first, each leaf's faces overwriting what is
/// behind. Within a (convex) leaf, faces whose plane faces the eye lie behind the ones that do
/// not, so those go first: exact with or without back-face culling.
pub(crate) fn bsp_painter(
    r: &mut Renderer,
    scene: &Scene,
    view: &View,
    options: &RenderOptions,
    fb: &mut Framebuffer,
    stats: &mut FrameStats,
) {
    with_sink_flags!(options, bsp_painter_impl, r, scene, view, options, fb, stats);
    stats.pixels_covered = covered_pixels(fb);
}

fn bsp_painter_impl<const IDS: bool, const COUNT: bool>(
    r: &mut Renderer,
    scene: &Scene,
    view: &View,
    options: &RenderOptions,
    fb: &mut Framebuffer,
    stats: &mut FrameStats,
) {
    let pvs = PvsRow::new(r, scene, view, options, stats);
    let mut sink = OverSink::<IDS, COUNT>::new(fb);
    let level = &scene.level;
    let mask0 = if options.cull.frustum { ALL_PLANES } else { 0 };
    let mut stack: Vec<(ChildRef, u8)> = vec![(level.root, mask0)];
    while let Some((c, mask)) = stack.pop() {
        if c.is_leaf() {
            let li = c.index() as usize;
            let l = &level.leaves[li];
            if l.face_count == 0 {
                continue;
            }
            if !pvs.admits(scene, li, stats, u64::from(l.face_count)) {
                continue;
            }
            stats.leaves_visited += 1;
            let faces = l.first_face as usize..(l.first_face + l.face_count) as usize;
            for facing in [true, false] {
                for fi in faces.clone() {
                    let d = level.planes[level.faces[fi].plane as usize].distance(view.origin);
                    if (d > 0.0) == facing
                        && face_visible(scene, view, options, fi, mask, stats)
                        && draw_face(r, scene, view, fi, &mut sink, stats)
                    {
                        stats.faces_drawn += 1;
                    }
                }
            }
            continue;
        }
        let node = &level.nodes[c.index() as usize];
        let Some((mask, near)) = enter_node(level, view, node, mask, stats) else { continue };
        // Stack: push the near child first so the far one is walked first.
        stack.push((node.children[near], mask));
        stack.push((node.children[near ^ 1], mask));
    }
    stats.pixels_written = sink.pixels;
    pvs.give_back(r);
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
    let pvs = PvsRow::new(r, scene, view, options, stats);
    let level = &scene.level;
    let mask0 = if options.cull.frustum { ALL_PLANES } else { 0 };
    let mut stack: Vec<(ChildRef, u8)> = vec![(level.root, mask0)];
    while let Some((c, mask)) = stack.pop() {
        if sink.coverage.is_full() {
            break;
        }
        if c.is_leaf() {
            let li = c.index() as usize;
            let l = &level.leaves[li];
            if l.face_count == 0 {
                continue;
            }
            if !pvs.admits(scene, li, stats, u64::from(l.face_count)) {
                continue;
            }
            stats.leaves_visited += 1;
            for fi in l.first_face as usize..(l.first_face + l.face_count) as usize {
                if !face_visible(scene, view, options, fi, mask, stats) {
                    continue;
                }
                // A face whose screen rectangle is already covered cannot show (BSP order).
                if occluded(view, scene.face_bounds(fi), sink.coverage) {
                    stats.faces_culled_occlusion += 1;
                    continue;
                }
                if draw_face(r, scene, view, fi, &mut sink, stats) {
                    stats.faces_drawn += 1;
                }
            }
            continue;
        }
        let node = &level.nodes[c.index() as usize];
        let Some((mask, near)) = enter_node(level, view, node, mask, stats) else { continue };
        // Occlusion: everything drawn so far is nearer than this subtree (BSP order), so if the
        // screen rectangle of its bounds is already covered, nothing in it can show.
        if occluded(view, &node.bounds, sink.coverage) {
            stats.nodes_culled_occlusion += 1;
            continue;
        }
        // Stack: push the far child first so the near one is walked first.
        stack.push((node.children[near ^ 1], mask));
        stack.push((node.children[near], mask));
    }
    stats.pixels_written = sink.pixels;
    // The pixels nothing covered get the background (the frame was not cleared up front).
    if !coverage.is_full() {
        let w = fb.width;
        coverage.for_each_gap(|y, x0, x1| {
            fb.color[y * w + x0..y * w + x1].fill(super::framebuffer::BACKGROUND);
            fb.depth[y * w + x0..y * w + x1].fill(0.0);
        });
    }
    r.coverage = coverage;
    pvs.give_back(r);
}

/// The depth-tested writer the passes after the world use (objects, props): no ids, so the ids
/// keep the world face underneath.
fn overlay_sink<const COUNT: bool>(fb: &mut Framebuffer) -> DepthSink<'_, false, COUNT> {
    DepthSink::new(fb)
}

/// Dynamic objects: each thing (but the player start) as a box of its radius and height, drawn
/// after the world through the depth buffer every world method leaves (1/z of the visible
/// surface), as BSP engines merge their sprites and models. Frustum- and back-face culled; the
/// ids keep the world face underneath.
pub(crate) fn objects(
    r: &mut Renderer,
    scene: &Scene,
    view: &View,
    options: &RenderOptions,
    fb: &mut Framebuffer,
    stats: &mut FrameStats,
) {
    if options.count_writes {
        objects_impl::<true>(r, scene, view, fb, stats);
    } else {
        objects_impl::<false>(r, scene, view, fb, stats);
    }
}

fn objects_impl<const COUNT: bool>(
    r: &mut Renderer,
    scene: &Scene,
    view: &View,
    fb: &mut Framebuffer,
    stats: &mut FrameStats,
) {
    use glam::DVec3;
    let mut sink = overlay_sink::<COUNT>(fb);
    for (ti, t) in scene.level.things.iter().enumerate() {
        // The player start, things of no size, and Quake's light entities (invisible in Quake;
        // Doom's light things are lamps and are drawn).
        if t.kind == 0
            || !(t.radius > 0.0 && t.height > 0.0)
            || (t.kind == 4 && scene.level.family == crate::level::Family::Quake)
        {
            continue;
        }
        let lo = t.position - DVec3::new(t.radius, t.radius, 0.0);
        let hi = t.position + DVec3::new(t.radius, t.radius, t.height);
        let b = crate::geom::Aabb { min: lo, max: hi };
        if b.contains(view.origin) || view.cull_box(&b, ALL_PLANES).is_none() {
            stats.objects_culled += 1;
            continue;
        }
        stats.objects_drawn += 1;
        let ramp = scene.thing_ramp(ti);
        // Six quads, outward normals.
        let c = |x: usize, y: usize, z: usize| {
            DVec3::new(
                if x == 0 { lo.x } else { hi.x },
                if y == 0 { lo.y } else { hi.y },
                if z == 0 { lo.z } else { hi.z },
            )
        };
        let quads: [([DVec3; 4], DVec3); 6] = [
            ([c(0, 0, 0), c(0, 1, 0), c(0, 1, 1), c(0, 0, 1)], DVec3::NEG_X),
            ([c(1, 0, 0), c(1, 0, 1), c(1, 1, 1), c(1, 1, 0)], DVec3::X),
            ([c(0, 0, 0), c(0, 0, 1), c(1, 0, 1), c(1, 0, 0)], DVec3::NEG_Y),
            ([c(0, 1, 0), c(1, 1, 0), c(1, 1, 1), c(0, 1, 1)], DVec3::Y),
            ([c(0, 0, 0), c(1, 0, 0), c(1, 1, 0), c(0, 1, 0)], DVec3::NEG_Z),
            ([c(0, 0, 1), c(0, 1, 1), c(1, 1, 1), c(1, 0, 1)], DVec3::Z),
        ];
        for (pts, n) in quads {
            let Some(plane) = crate::geom::Plane::from_point_normal(pts[0], n) else { continue };
            if plane.distance(view.origin) <= 0.0 {
                continue;
            }
            let Some((a, b, cc)) = view.inverse_depth_gradient(&plane) else { continue };
            let shade = FaceShade { a: a as f32, b: b as f32, c: cc as f32, ramp, id: 0 };
            stats.spans += r.raster.draw(view, pts.iter().copied(), &shade, &mut sink) as u64;
        }
    }
    stats.pixels_written += sink.pixels;
}

/// Mesh props: each at the LOD level [`crate::lod::select`] picks for its distance (with
/// hysteresis from the last frame), transformed and drawn triangle by triangle through the depth
/// buffer, like the objects. Frustum-culled by bounding sphere; back faces culled.
pub(crate) fn props(
    r: &mut Renderer,
    scene: &Scene,
    view: &View,
    options: &RenderOptions,
    fb: &mut Framebuffer,
    stats: &mut FrameStats,
) {
    // Props write ids only when asked for theirs (else the world face under them stays).
    let flags = RenderOptions { write_ids: options.write_ids && options.prop_ids, ..*options };
    with_sink_flags!(flags, props_impl, r, scene, view, options, fb, stats);
}

fn props_impl<const IDS: bool, const COUNT: bool>(
    r: &mut Renderer,
    scene: &Scene,
    view: &View,
    options: &RenderOptions,
    fb: &mut Framebuffer,
    stats: &mut FrameStats,
) {
    use glam::DVec3;
    let level = &scene.level;
    if r.lod_previous.len() != level.props.len() {
        r.lod_previous = vec![u32::MAX; level.props.len()];
    }
    let bands = if options.lod_tint { scene.tint_ramps() } else { scene.prop_ramps() };
    let mut sink = LitSink::<IDS, COUNT>::new(fb, bands);
    let light = DVec3::new(0.4, 0.3, 0.866).normalize();
    let mut verts = std::mem::take(&mut r.prop_vertices);
    let mut lit = std::mem::take(&mut r.prop_light);
    // The camera cluster's PVS row, when PVS culling is on and there is one.
    let pvs_row = level.pvs.as_ref().filter(|_| options.cull.pvs).and_then(|pvs| {
        let c = level.leaves[level.point_leaf(view.origin) as usize].cluster;
        (c != u32::MAX).then(|| pvs.row(c))
    });
    for (pi, p) in level.props.iter().enumerate() {
        let chain = &level.meshes[p.mesh as usize];
        let (sin, cos) = p.yaw.to_radians().sin_cos();
        let place = |v: glam::Vec3| -> DVec3 {
            let q = v.as_dvec3() * p.scale;
            p.origin + DVec3::new(q.x * cos - q.y * sin, q.x * sin + q.y * cos, q.z)
        };
        let b = scene.prop_box(pi);
        if view.cull_box(b, ALL_PLANES).is_none() {
            stats.props_culled += 1;
            continue;
        }
        if let Some(row) = &pvs_row {
            let cl = &level.prop_clusters[p.first_cluster as usize..(p.first_cluster + p.cluster_count) as usize];
            if !cl.is_empty() && !cl.iter().any(|&c| row.contains(c as usize)) {
                stats.props_culled_pvs += 1;
                continue;
            }
        }
        // The distance to the prop's box in the world: no point of the prop is nearer, so the
        // projected deviation is still an upper bound, and tighter than a bounding sphere's for
        // long or flat props (columns, terrain tiles).
        let distance = (view.origin.clamp(b.min, b.max) - view.origin).length().max(view.near);
        let previous = r.lod_previous[pi];
        let k = if options.lod_tau == 0.0 {
            0
        } else if options.lod_hold && previous != u32::MAX {
            previous as usize
        } else {
            crate::lod::select(
                chain,
                p.scale as f32,
                distance as f32,
                view.focal as f32,
                options.lod_tau,
                (previous != u32::MAX).then_some(previous as usize),
            )
        };
        r.lod_previous[pi] = k as u32;
        stats.props_drawn += 1;
        stats.lod_level_sum += k as u64;
        let lv = &chain.levels[k];
        verts.clear();
        verts.extend(chain.positions.iter().map(|&v| place(v)));
        // The light in the prop's own frame (yaw undone), so normals need no transform.
        let l = DVec3::new(light.x * cos + light.y * sin, -light.x * sin + light.y * cos, light.z).as_vec3();
        lit.clear();
        if options.lod_tint {
            lit.resize(chain.positions.len(), (k.min(bands.len() - 1) as f32 + 0.5) / bands.len() as f32);
        } else {
            lit.extend(chain.normals.iter().map(|n| n.dot(l) * 0.5 + 0.5));
        }
        for t in lv.indices.chunks_exact(3) {
            stats.triangles_submitted += 1;
            let (a, b, c) = (verts[t[0] as usize], verts[t[1] as usize], verts[t[2] as usize]);
            let n = (b - a).cross(c - a);
            if n.dot(view.origin - a) <= 0.0 {
                continue;
            }
            let Some(plane) = crate::geom::Plane::from_point_normal(a, n) else { continue };
            let Some((ga, gb, gc)) = view.inverse_depth_gradient(&plane) else { continue };
            let [i0, i1, i2] = [t[0], t[1], t[2]].map(|i| f64::from(lit[i as usize]));
            sink.light = light_gradient(view, [a, b, c], n, [i0, i1, i2], (ga, gb, gc));
            let id = super::PROP_ID | pi as u32;
            let fs = FaceShade { a: ga as f32, b: gb as f32, c: gc as f32, ramp: &bands[0], id };
            let spans = r.raster.draw(view, [a, b, c].into_iter(), &fs, &mut sink);
            stats.spans += spans as u64;
            stats.triangles_drawn += u64::from(spans > 0);
        }
    }
    stats.pixels_written += sink.pixels;
    r.prop_vertices = verts;
    r.prop_light = lit;
}

/// The screen-space gradient of `light · w` over a triangle (`w` = inverse depth, whose gradient
/// is `wg`), so that the light at pixel centre `(xc, yc)` is `(ia·xc + ib·yc + ic) / w`:
/// light interpolated across the triangle in the world, perspective-correct. The light is affine
/// on the triangle's plane, `l(P) = l0 + g·(P − a)`; on the pixel's ray `P = eye + d/w` with
/// `d = forward + (xc − cx)/f · right − (yc − cy)/f · up`, so `l·w = (l0 + g·(eye − a))·w + g·d`,
/// affine in the pixel. No projected vertex is needed: triangles crossing the near plane work.
fn light_gradient(
    view: &View,
    [a, b, c]: [glam::DVec3; 3],
    n: glam::DVec3,
    l: [f64; 3],
    wg: (f64, f64, f64),
) -> [f32; 3] {
    let (e1, e2) = (b - a, c - a);
    let nn = n.length_squared();
    let g = (e2.cross(n) * (l[1] - l[0]) + n.cross(e1) * (l[2] - l[0])) / nn;
    let k = l[0] + g.dot(view.origin - a);
    let f = view.focal;
    let (gr, gu, gf) = (g.dot(view.right), g.dot(view.up), g.dot(view.forward));
    [
        (k * wg.0 + gr / f) as f32,
        (k * wg.1 - gu / f) as f32,
        (k * wg.2 + gf - gr * view.cx / f + gu * view.cy / f) as f32,
    ]
}

/// The props' span writer: depth-tested like the objects' (no ids), its colour from the light
/// band the interpolated vertex light falls in (the `light` gradient of the triangle being
/// drawn, see [`light_gradient`]) and the depth-cued ramp of that band. `IDS`: write the prop's
/// id (see [`RenderOptions::prop_ids`]).
struct LitSink<'a, const IDS: bool, const COUNT: bool> {
    color: &'a mut [u32],
    ids: &'a mut [u32],
    depth: &'a mut [f32],
    writes: &'a mut [u16],
    width: usize,
    pixels: u64,
    bands: &'a [[u32; RAMP_LEN]],
    light: [f32; 3],
}

impl<'a, const IDS: bool, const COUNT: bool> LitSink<'a, IDS, COUNT> {
    fn new(fb: &'a mut Framebuffer, bands: &'a [[u32; RAMP_LEN]]) -> Self {
        Self {
            color: &mut fb.color,
            ids: &mut fb.ids,
            depth: &mut fb.depth,
            writes: &mut fb.writes,
            width: fb.width,
            pixels: 0,
            bands,
            light: [0.0; 3],
        }
    }
}

impl<const IDS: bool, const COUNT: bool> SpanSink for LitSink<'_, IDS, COUNT> {
    #[inline]
    fn span(&mut self, y: usize, x0: usize, x1: usize, face: &FaceShade<'_>) {
        let row = face.row(y);
        let [la, lb, lc] = self.light;
        let lrow = lc + lb * (y as f32 + 0.5);
        let base = y * self.width;
        let top = (self.bands.len() - 1) as f32;
        let color = &mut self.color[base + x0..base + x1];
        let depth = &mut self.depth[base + x0..base + x1];
        let mut xc = x0 as f32 + 0.5;
        let mut written = 0u64;
        for (k, (c, d)) in color.iter_mut().zip(depth.iter_mut()).enumerate() {
            let w = row + face.a * xc;
            let lw = lrow + la * xc;
            xc += 1.0;
            if !(w > *d) {
                continue;
            }
            *d = w;
            let band = ((lw / w) * (top + 1.0)).clamp(0.0, top) as usize;
            *c = self.bands[band][ramp_index(w)];
            if IDS {
                self.ids[base + x0 + k] = face.id;
            }
            if COUNT {
                self.writes[base + x0 + k] += 1;
            }
            written += 1;
        }
        self.pixels += written;
    }
}
