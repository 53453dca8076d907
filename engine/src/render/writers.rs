//! The span writers: how a method's spans become pixels. Each is generic over what it records
//! (face ids, write counts) and, for the depth formats, over the key it compares, so the choice
//! is made once per frame ([`with_sink_flags!`], [`with_key_sink!`]) and the inner loops hold no
//! mode test. The pixel's colour is the face's ramp at its inverse depth, the same function in
//! every method (see [`super::shade`]).

use super::framebuffer::Framebuffer;
use super::raster::{with_row_colour, Coverage, FaceShade, SpanSink};
use super::rows::RowColour;
use super::shade::{ramp_index, RAMP_LEN};
use super::texel::{ColumnCache, TexShade, WRAP_BOTH, WRAP_MASKS, WRAP_ROWS, WRAP_SHIFT};

/// Call `$f::<IDS, COUNT>` with the options' id and write-count flags as constants.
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
pub(crate) use with_sink_flags;

/// Call `$f::<_, IDS, COUNT>($enc, ...)` with a depth key encoding and the flags as constants.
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
pub(crate) use with_key_sink;

/// The span writer of the z-buffer (`TEST`: write where nearer than the depth buffer) and of
/// the painters (`!TEST`: overwrite). Both record depth; ids and write counts when asked.
pub(crate) struct PixelSink<'a, const TEST: bool, const IDS: bool, const COUNT: bool> {
    color: &'a mut [u32],
    depth: &'a mut [f32],
    ids: &'a mut [u32],
    writes: &'a mut [u16],
    width: usize,
    /// Walls seen level, by columns as [`CoverSink`] draws them.
    columns: ColumnCache,
    /// Pixels written so far.
    pub pixels: u64,
}

/// Depth-tested span writer.
pub(crate) type DepthSink<'a, const IDS: bool, const COUNT: bool> = PixelSink<'a, true, IDS, COUNT>;
/// Overwriting span writer (the painters): every span pixel is written, nearer or not.
pub(crate) type OverSink<'a, const IDS: bool, const COUNT: bool> = PixelSink<'a, false, IDS, COUNT>;

impl<'a, const TEST: bool, const IDS: bool, const COUNT: bool> PixelSink<'a, TEST, IDS, COUNT> {
    pub fn new(fb: &'a mut Framebuffer) -> Self {
        let mut columns = ColumnCache::default();
        columns.begin_frame(fb.width);
        Self {
            color: &mut fb.color,
            depth: &mut fb.depth,
            ids: &mut fb.ids,
            writes: &mut fb.writes,
            width: fb.width,
            columns,
            pixels: 0,
        }
    }
}

/// A span writer's `span`: a face drawn by columns (see [`FaceShade::column_texture`]) through
/// the writer's `span_columns` for the texture's wrap, every other face through `span_with` and
/// its row colour. One choice for every writer that has both, so they draw the same faces alike.
macro_rules! span_columns_or_rows {
    ($sink:ident, $y:ident, $x0:ident, $x1:ident, $face:ident) => {{
        if let Some(t) = $face.column_texture() {
            match t.wrap() {
                WRAP_MASKS if t.shifts_rows() => $sink.span_columns::<WRAP_SHIFT>($y, $x0, $x1, $face, t),
                WRAP_MASKS => $sink.span_columns::<WRAP_MASKS>($y, $x0, $x1, $face, t),
                WRAP_ROWS => $sink.span_columns::<WRAP_ROWS>($y, $x0, $x1, $face, t),
                _ => $sink.span_columns::<WRAP_BOTH>($y, $x0, $x1, $face, t),
            }
            return;
        }
        with_row_colour!($face, $y, |paint| $sink.span_with($y, $x0, $x1, $face, &paint));
    }};
}

impl<const TEST: bool, const IDS: bool, const COUNT: bool> SpanSink for PixelSink<'_, TEST, IDS, COUNT> {
    #[inline]
    fn span(&mut self, y: usize, x0: usize, x1: usize, face: &FaceShade<'_>) {
        // The same choice as front-to-back's, so the methods differ only in what they draw.
        span_columns_or_rows!(self, y, x0, x1, face);
    }
}

impl<const TEST: bool, const IDS: bool, const COUNT: bool> PixelSink<'_, TEST, IDS, COUNT> {
    /// A span of a face drawn by columns (see [`CoverSink`]): every column of the span made
    /// valid, hidden or not (a divide a column at most), then the span written reading them.
    #[inline(always)]
    fn span_columns<const WRAP: u8>(&mut self, y: usize, x0: usize, x1: usize, face: &FaceShade<'_>, t: &TexShade<'_>) {
        let row = face.row(y);
        let tex_row = t.row::<WRAP, false, true>(y, row);
        let mut columns = std::mem::take(&mut self.columns);
        columns.fill(face.id, &tex_row, row, face.a, x0, x1);
        self.span_with(y, x0, x1, face, &columns.row(tex_row));
        self.columns = columns;
    }

    /// Columns the column cache computed this frame.
    pub fn columns_computed(&self) -> u64 {
        self.columns.computed
    }

    #[inline(always)]
    fn span_with<P: RowColour>(&mut self, y: usize, x0: usize, x1: usize, face: &FaceShade<'_>, paint: &P) {
        // A local copy: its fields stay in registers rather than being reloaded past the writes.
        let paint = *paint;
        let row = face.row(y);
        let base = y * self.width;
        let color = &mut self.color[base + x0..base + x1];
        let depth = &mut self.depth[base + x0..base + x1];
        let mut xc = x0 as f32 + 0.5;
        let mut written = 0u64;
        for (k, (c, d)) in color.iter_mut().zip(depth.iter_mut()).enumerate() {
            let w = paint.w(x0 + k, xc, row, face.a);
            let xk = xc;
            xc += 1.0;
            // TEST is a constant: the overwriting writer has no test in its loop. (Written as
            // `!(w > d)` so a NaN never passes.)
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            if TEST && !(w > *d) {
                continue;
            }
            *d = w;
            *c = paint.colour(x0 + k, xk, w);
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
pub(crate) trait DepthKey: Copy {
    fn key(self, w: f32) -> u32;
}

/// Standard `z = a − b·w` in f32; smaller z nearer, so the key inverts the (positive) bits.
#[derive(Clone, Copy)]
pub(crate) struct StdF32 {
    pub a: f32,
    pub b: f32,
}
impl DepthKey for StdF32 {
    #[inline]
    fn key(self, w: f32) -> u32 {
        !(self.a - self.b * w).clamp(0.0, 1.0).to_bits()
    }
}

/// Standard `z` quantised to an integer of `scale + 1` levels.
#[derive(Clone, Copy)]
pub(crate) struct StdInt {
    pub a: f32,
    pub b: f32,
    pub scale: f32,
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
pub(crate) struct RevF32 {
    pub c: f32,
    pub d: f32,
}
impl DepthKey for RevF32 {
    #[inline]
    fn key(self, w: f32) -> u32 {
        (self.c * w - self.d).max(0.0).to_bits()
    }
}

/// Depth-tested span writer over a depth format's keys.
pub(crate) struct KeySink<'a, K: DepthKey, const IDS: bool, const COUNT: bool> {
    enc: K,
    color: &'a mut [u32],
    depth: &'a mut [f32],
    zkeys: &'a mut [u32],
    ids: &'a mut [u32],
    writes: &'a mut [u16],
    width: usize,
    pub pixels: u64,
}

impl<'a, K: DepthKey, const IDS: bool, const COUNT: bool> KeySink<'a, K, IDS, COUNT> {
    pub fn new(enc: K, fb: &'a mut Framebuffer) -> Self {
        Self {
            enc,
            color: &mut fb.color,
            depth: &mut fb.depth,
            zkeys: &mut fb.zkeys,
            ids: &mut fb.ids,
            writes: &mut fb.writes,
            width: fb.width,
            pixels: 0,
        }
    }
}

impl<K: DepthKey, const IDS: bool, const COUNT: bool> SpanSink for KeySink<'_, K, IDS, COUNT> {
    #[inline]
    fn span(&mut self, y: usize, x0: usize, x1: usize, face: &FaceShade<'_>) {
        with_row_colour!(face, y, |paint| self.span_with(y, x0, x1, face, &paint));
    }
}

impl<K: DepthKey, const IDS: bool, const COUNT: bool> KeySink<'_, K, IDS, COUNT> {
    #[inline(always)]
    fn span_with<P: RowColour>(&mut self, y: usize, x0: usize, x1: usize, face: &FaceShade<'_>, paint: &P) {
        // A local copy: its fields stay in registers rather than being reloaded past the writes.
        let paint = *paint;
        let row = face.row(y);
        let base = y * self.width;
        let mut xc = x0 as f32 + 0.5;
        let mut written = 0u64;
        for i in base + x0..base + x1 {
            let w = row + face.a * xc;
            let xk = xc;
            xc += 1.0;
            let k = self.enc.key(w);
            if k > self.zkeys[i] {
                self.zkeys[i] = k;
                self.depth[i] = w;
                self.color[i] = paint.colour(i - base, xk, w);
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

/// Coverage-tested span writer: writes only pixels nothing has covered yet. A textured face
/// whose columns share `1/w`, the texture column and the light row (walls seen level, see
/// [`FaceShade::column_texture`]) is drawn from a column cache: the same values,
/// one divide a column instead of one a pixel.
pub(crate) struct CoverSink<'a, const IDS: bool, const COUNT: bool> {
    color: &'a mut [u32],
    depth: &'a mut [f32],
    ids: &'a mut [u32],
    writes: &'a mut [u16],
    pub coverage: &'a mut Coverage,
    columns: &'a mut ColumnCache,
    width: usize,
    pub pixels: u64,
}

impl<'a, const IDS: bool, const COUNT: bool> CoverSink<'a, IDS, COUNT> {
    pub fn new(fb: &'a mut Framebuffer, coverage: &'a mut Coverage, columns: &'a mut ColumnCache) -> Self {
        columns.begin_frame(fb.width);
        Self {
            color: &mut fb.color,
            depth: &mut fb.depth,
            ids: &mut fb.ids,
            writes: &mut fb.writes,
            coverage,
            columns,
            width: fb.width,
            pixels: 0,
        }
    }

    /// Columns the column cache computed this frame.
    pub fn columns_computed(&self) -> u64 {
        self.columns.computed
    }
}

impl<const IDS: bool, const COUNT: bool> SpanSink for CoverSink<'_, IDS, COUNT> {
    #[inline]
    fn span(&mut self, y: usize, x0: usize, x1: usize, face: &FaceShade<'_>) {
        span_columns_or_rows!(self, y, x0, x1, face);
    }
}

/// Write pixels `a..b` of a row starting at `base`: `w` from each pixel's own centre (exact in
/// f32, the same value the incremental form gives), the colour from `paint`; slices drop the
/// bounds checks.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn write_run<P: RowColour, const IDS: bool, const COUNT: bool>(
    (color, depth, ids, writes): Buffers<'_>,
    base: usize,
    (a, b): (usize, usize),
    row: f32,
    face: &FaceShade<'_>,
    paint: &P,
) {
    // A local copy: its fields stay in registers rather than being reloaded past the writes.
    let paint = *paint;
    let mut xc = a as f32 + 0.5;
    for (k, (d, c)) in depth[base + a..base + b].iter_mut().zip(&mut color[base + a..base + b]).enumerate() {
        let w = paint.w(a + k, xc, row, face.a);
        let xk = xc;
        xc += 1.0;
        *d = w;
        *c = paint.colour(a + k, xk, w);
    }
    mark_run::<IDS, COUNT>(ids, writes, base + a..base + b, face.id);
}

/// Give pixels `run` face `id` (`IDS`) and count a write to each (`COUNT`).
#[inline(always)]
fn mark_run<const IDS: bool, const COUNT: bool>(
    ids: &mut [u32],
    writes: &mut [u16],
    run: std::ops::Range<usize>,
    id: u32,
) {
    if IDS {
        ids[run.clone()].fill(id);
    }
    if COUNT {
        for v in &mut writes[run] {
            *v += 1;
        }
    }
}

impl<const IDS: bool, const COUNT: bool> CoverSink<'_, IDS, COUNT> {
    #[inline(always)]
    fn span_with<P: RowColour>(&mut self, y: usize, x0: usize, x1: usize, face: &FaceShade<'_>, paint: &P) {
        // (`write_run` takes the local copy that keeps the paint's fields in registers.)
        let row = face.row(y);
        self.uncovered_runs(y, x0, x1, |bufs, base, run, _| {
            write_run::<_, IDS, COUNT>(bufs, base, run, row, face, paint)
        });
    }

    /// A span of a face drawn by columns: the columns each uncovered run reaches are computed
    /// (once for the face), then the run is written reading them.
    #[inline(always)]
    fn span_columns<const WRAP: u8>(&mut self, y: usize, x0: usize, x1: usize, face: &FaceShade<'_>, t: &TexShade<'_>) {
        let row = face.row(y);
        self.uncovered_runs(y, x0, x1, |(color, depth, ids, writes), base, (a, b), columns| {
            let run = base + a..base + b;
            let (color, depth) = (&mut color[run.clone()], &mut depth[run.clone()]);
            columns.draw::<WRAP>(face.id, (t, y), (row, face.a), (a, b), color, depth);
            mark_run::<IDS, COUNT>(ids, writes, run, face.id);
        });
    }

    /// Mark `x0..x1` of row `y` covered and call `run(buffers, row start, (a, b), columns)` for
    /// each part of it nothing covered before; count the pixels.
    #[inline(always)]
    fn uncovered_runs(
        &mut self,
        y: usize,
        x0: usize,
        x1: usize,
        mut run: impl FnMut(Buffers<'_>, usize, (usize, usize), &mut ColumnCache),
    ) {
        let base = y * self.width;
        let bufs = (&mut *self.color, &mut *self.depth, &mut *self.ids, &mut *self.writes);
        let columns = &mut *self.columns;
        let mut pixels = 0u64;
        self.coverage.fill(y, x0 as u32, x1 as u32, |a, b| {
            let (a, b) = (a as usize, b as usize);
            run((&mut *bufs.0, &mut *bufs.1, &mut *bufs.2, &mut *bufs.3), base, (a, b), &mut *columns);
            pixels += (b - a) as u64;
        });
        self.pixels += pixels;
    }
}

/// A writer's colour, depth, id and write-count buffers.
type Buffers<'b> = (&'b mut [u32], &'b mut [f32], &'b mut [u32], &'b mut [u16]);

/// The props' span writer: depth-tested like the objects' (no ids), its colour from the light
/// band the interpolated vertex light falls in (the `light` gradient of the triangle being
/// drawn, see [`light_gradient`]) and the depth-cued ramp of that band. `IDS`: write the prop's
/// id (see [`RenderOptions::prop_ids`]).
pub(crate) struct LitSink<'a, const IDS: bool, const COUNT: bool> {
    color: &'a mut [u32],
    ids: &'a mut [u32],
    depth: &'a mut [f32],
    writes: &'a mut [u16],
    width: usize,
    pub pixels: u64,
    bands: &'a [[u32; RAMP_LEN]],
    /// The light gradient of the triangle being drawn (see `props::light_gradient`).
    pub light: [f32; 3],
}

impl<'a, const IDS: bool, const COUNT: bool> LitSink<'a, IDS, COUNT> {
    pub fn new(fb: &'a mut Framebuffer, bands: &'a [[u32; RAMP_LEN]]) -> Self {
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
            // Never passes a NaN.
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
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

/// The span writer of Phong-shaded props: the normal `N`, the ambient light `a` and the directed
/// light vector `D` are interpolated perspective-correctly (each as `q·w`, affine on the screen),
/// and the light `a + max(floor, N̂ · D)` is computed per pixel. The `1/w` of `N` cancels in its
/// normalisation, so a pixel costs one square root and one division more than [`LitSink`].
pub(crate) struct PhongSink<'a, const IDS: bool, const COUNT: bool> {
    color: &'a mut [u32],
    ids: &'a mut [u32],
    depth: &'a mut [f32],
    writes: &'a mut [u16],
    width: usize,
    pub pixels: u64,
    bands: &'a [[u32; RAMP_LEN]],
    /// Screen gradients of `a·w`, `N·w` (x, y, z) and `D·w` (x, y, z) over the triangle.
    pub grads: [[f32; 3]; 7],
    /// The least the directed term may add (0: Lambert; −∞: none, the fixed light's wrap).
    pub floor: f32,
}

impl<'a, const IDS: bool, const COUNT: bool> PhongSink<'a, IDS, COUNT> {
    pub fn new(fb: &'a mut Framebuffer, bands: &'a [[u32; RAMP_LEN]], floor: f32) -> Self {
        Self {
            color: &mut fb.color,
            ids: &mut fb.ids,
            depth: &mut fb.depth,
            writes: &mut fb.writes,
            width: fb.width,
            pixels: 0,
            bands,
            grads: [[0.0; 3]; 7],
            floor,
        }
    }
}

impl<const IDS: bool, const COUNT: bool> SpanSink for PhongSink<'_, IDS, COUNT> {
    #[inline]
    fn span(&mut self, y: usize, x0: usize, x1: usize, face: &FaceShade<'_>) {
        let row = face.row(y);
        let yc = y as f32 + 0.5;
        let r = self.grads.map(|g| g[2] + g[1] * yc);
        let dx = self.grads.map(|g| g[0]);
        let base = y * self.width;
        let top = (self.bands.len() - 1) as f32;
        let color = &mut self.color[base + x0..base + x1];
        let depth = &mut self.depth[base + x0..base + x1];
        let mut xc = x0 as f32 + 0.5;
        let mut written = 0u64;
        for (k, (c, d)) in color.iter_mut().zip(depth.iter_mut()).enumerate() {
            let w = row + face.a * xc;
            let q: [f32; 7] = std::array::from_fn(|i| r[i] + dx[i] * xc);
            xc += 1.0;
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            if !(w > *d) {
                continue;
            }
            *d = w;
            let n2 = q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
            let dot = (q[1] * q[4] + q[2] * q[5] + q[3] * q[6]) / n2.sqrt();
            let lw = q[0] + dot.max(self.floor * w);
            // A NaN (a zero normal) casts to band 0.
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
