//! How pixels are written: polygon clipping in view space, projection, and watertight scan
//! conversion of convex polygons into spans; plus the coverage buffer of the front-to-back method.
//!
//! Watertightness: every computation on an edge is a function of that edge's two endpoints taken
//! in a canonical order (lexicographic in view space for clipping, top-to-bottom for edge walking),
//! so two polygons sharing an edge compute bit-identical values. Pixel centres sit at `i + 0.5`;
//! the fill rule is top-left (a centre exactly on a left or top edge is inside, on a right or
//! bottom edge outside), so a shared edge's pixels go to exactly one of its polygons.

use glam::DVec3;

use super::camera::View;
use super::paint::Paint;
use super::rows::RowColour;
use super::shade::RAMP_LEN;

/// What a span writer needs to know about the face being drawn.
#[derive(Clone, Copy, Debug)]
pub struct FaceShade<'a> {
    /// Inverse depth `w = (c + b·yc) + a·xc` at pixel centre `(xc, yc)`, evaluated in f32 in
    /// exactly that order by every method.
    pub a: f32,
    pub b: f32,
    pub c: f32,
    pub ramp: &'a [u32; RAMP_LEN],
    /// Face index + 1 (0 = no face).
    pub id: u32,
    /// Textured, sky, or the ramp.
    pub paint: Paint<'a>,
}

/// Run `$body` with `$row` bound to the [`RowColour`] of `$face` at row `$y`: the paint is
/// chosen once per span, and each arm is its own monomorphised loop.
macro_rules! with_row_colour {
    ($face:expr, $y:expr, |$row:ident| $body:expr) => {
        match &$face.paint {
            $crate::render::paint::Paint::Ramp => {
                let $row = $crate::render::rows::RampRow($face.ramp);
                $body
            }
            $crate::render::paint::Paint::Texture(t) => {
                let w_row = $face.row($y);
                match (t.wrap(), $face.a == 0.0, $face.column_texture().is_some()) {
                    ($crate::render::texel::WRAP_MASKS, true, _) if t.shifts_rows() => {
                        let $row = t.row::<{ $crate::render::texel::WRAP_SHIFT }, true, false>($y, w_row);
                        $body
                    }
                    ($crate::render::texel::WRAP_MASKS, true, _) => {
                        let $row = t.row::<{ $crate::render::texel::WRAP_MASKS }, true, false>($y, w_row);
                        $body
                    }
                    ($crate::render::texel::WRAP_MASKS, false, true) => {
                        let $row = t.row::<{ $crate::render::texel::WRAP_MASKS }, false, true>($y, w_row);
                        $body
                    }
                    ($crate::render::texel::WRAP_MASKS, false, false) => {
                        let $row = t.row::<{ $crate::render::texel::WRAP_MASKS }, false, false>($y, w_row);
                        $body
                    }
                    ($crate::render::texel::WRAP_ROWS, true, _) => {
                        let $row = t.row::<{ $crate::render::texel::WRAP_ROWS }, true, false>($y, w_row);
                        $body
                    }
                    ($crate::render::texel::WRAP_ROWS, false, true) => {
                        let $row = t.row::<{ $crate::render::texel::WRAP_ROWS }, false, true>($y, w_row);
                        $body
                    }
                    ($crate::render::texel::WRAP_ROWS, false, false) => {
                        let $row = t.row::<{ $crate::render::texel::WRAP_ROWS }, false, false>($y, w_row);
                        $body
                    }
                    ($crate::render::texel::WRAP_BOTH, true, _) => {
                        let $row = t.row::<{ $crate::render::texel::WRAP_BOTH }, true, false>($y, w_row);
                        $body
                    }
                    ($crate::render::texel::WRAP_BOTH, false, true) => {
                        let $row = t.row::<{ $crate::render::texel::WRAP_BOTH }, false, true>($y, w_row);
                        $body
                    }
                    _ => {
                        let $row = t.row::<{ $crate::render::texel::WRAP_BOTH }, false, false>($y, w_row);
                        $body
                    }
                }
            }
            $crate::render::paint::Paint::Sky(s) => {
                let $row = s.row($y);
                $body
            }
            $crate::render::paint::Paint::QuakeSky(s) => {
                let $row = s.row($y);
                $body
            }
            $crate::render::paint::Paint::Warp(t) => {
                let $row = t.warp_row($y);
                $body
            }
            $crate::render::paint::Paint::Surface(s) => {
                let w_row = $face.row($y);
                if $face.a == 0.0 {
                    let $row = s.row::<true>($y, w_row);
                    $body
                } else {
                    let $row = s.row::<false>($y, w_row);
                    $body
                }
            }
            $crate::render::paint::Paint::Lit(t) => match (t.wrap(), t.grey()) {
                ($crate::render::texel::WRAP_MASKS, false) => {
                    let $row = t.row::<{ $crate::render::texel::WRAP_MASKS }, false>($y);
                    $body
                }
                ($crate::render::texel::WRAP_MASKS, true) => {
                    let $row = t.row::<{ $crate::render::texel::WRAP_MASKS }, true>($y);
                    $body
                }
                ($crate::render::texel::WRAP_ROWS, false) => {
                    let $row = t.row::<{ $crate::render::texel::WRAP_ROWS }, false>($y);
                    $body
                }
                ($crate::render::texel::WRAP_ROWS, true) => {
                    let $row = t.row::<{ $crate::render::texel::WRAP_ROWS }, true>($y);
                    $body
                }
                ($crate::render::texel::WRAP_BOTH, false) => {
                    let $row = t.row::<{ $crate::render::texel::WRAP_BOTH }, false>($y);
                    $body
                }
                _ => {
                    let $row = t.row::<{ $crate::render::texel::WRAP_BOTH }, true>($y);
                    $body
                }
            },
        }
    };
}
pub(crate) use with_row_colour;

impl<'a> FaceShade<'a> {
    /// The texture of a face whose screen columns share `1/w`, the texture column and the light
    /// row (a wall seen level, see [`ColumnCache`](super::texel::ColumnCache)), which the span
    /// writers draw by columns; `None` for every other face.
    #[inline(always)]
    #[must_use]
    pub fn column_texture(&self) -> Option<&super::texel::TexShade<'a>> {
        match &self.paint {
            Paint::Texture(t) if self.b == 0.0 && self.a != 0.0 && t.columns_constant() => Some(t),
            _ => None,
        }
    }

    /// `w` at the start of row `y` (before adding `a·xc`).
    #[inline(always)]
    #[must_use]
    pub fn row(&self, y: usize) -> f32 {
        self.c + self.b * (y as f32 + 0.5)
    }

    /// Inverse depth at the centre of pixel `(x, y)`.
    #[inline(always)]
    #[must_use]
    pub fn w_at(&self, x: usize, y: usize) -> f32 {
        self.row(y) + self.a * (x as f32 + 0.5)
    }

    /// The colour of pixel `(x, y)` of this face.
    #[inline(always)]
    #[must_use]
    pub fn colour_at(&self, x: usize, y: usize) -> u32 {
        let w = self.w_at(x, y);
        with_row_colour!(self, y, |row| row.colour(x, x as f32 + 0.5, w))
    }
}

/// Receives the spans of a polygon: pixels `x0..x1` of row `y`.
pub trait SpanSink {
    fn span(&mut self, y: usize, x0: usize, x1: usize, face: &FaceShade<'_>);
}

/// Reusable buffers for clipping and scan conversion.
#[derive(Default)]
pub struct RasterScratch {
    a: Vec<DVec3>,
    b: Vec<DVec3>,
    screen: Vec<(f64, f64)>,
    left: Vec<f64>,
    right: Vec<f64>,
    spans: Vec<(u32, u32)>,
}

/// A clip plane in view space: keep `n·v + k >= 0`.
#[derive(Clone, Copy)]
struct ViewPlane {
    n: DVec3,
    k: f64,
}

impl ViewPlane {
    #[inline]
    fn eval(&self, v: DVec3) -> f64 {
        self.n.dot(v) + self.k
    }
}

#[inline]
fn lex_less(a: DVec3, b: DVec3) -> bool {
    (a.x, a.y, a.z) < (b.x, b.y, b.z)
}

/// Clip a view-space polygon against one plane (Sutherland–Hodgman), canonical intersections.
fn clip_one(input: &[DVec3], out: &mut Vec<DVec3>, plane: ViewPlane) {
    out.clear();
    let n = input.len();
    for i in 0..n {
        let p = input[i];
        let q = input[(i + 1) % n];
        let dp = plane.eval(p);
        let dq = plane.eval(q);
        if dp >= 0.0 {
            out.push(p);
        }
        if (dp >= 0.0) != (dq >= 0.0) {
            let (s, e, ds, de) = if lex_less(p, q) { (p, q, dp, dq) } else { (q, p, dq, dp) };
            let t = ds / (ds - de);
            out.push(s + (e - s) * t);
        }
    }
}

impl RasterScratch {
    /// Transform, clip (near plane and a guard band one screen-size wide around the screen) and
    /// project a world polygon. Returns the screen polygon, or `None` if nothing is left.
    pub fn clip_project(&mut self, view: &View, points: impl Iterator<Item = DVec3>) -> Option<&[(f64, f64)]> {
        self.a.clear();
        self.a.extend(points.map(|p| view.to_view(p)));
        let guard = view.width.max(view.height) as f64;
        let gx = (view.cx + guard) / view.focal;
        let gy = (view.cy + guard) / view.focal;
        let planes = [
            ViewPlane { n: DVec3::Z, k: -view.near },
            ViewPlane { n: DVec3::new(1.0, 0.0, gx), k: 0.0 },
            ViewPlane { n: DVec3::new(-1.0, 0.0, gx), k: 0.0 },
            ViewPlane { n: DVec3::new(0.0, 1.0, gy), k: 0.0 },
            ViewPlane { n: DVec3::new(0.0, -1.0, gy), k: 0.0 },
        ];
        for plane in planes {
            if self.a.iter().all(|&v| plane.eval(v) >= 0.0) {
                continue;
            }
            clip_one(&self.a, &mut self.b, plane);
            std::mem::swap(&mut self.a, &mut self.b);
            if self.a.len() < 3 {
                return None;
            }
        }
        self.screen.clear();
        self.screen.extend(self.a.iter().map(|&v| view.project(v)));
        Some(&self.screen)
    }

    /// Clip and project, then scan-convert into `sink`. Returns the number of spans emitted.
    pub fn draw<S: SpanSink>(
        &mut self,
        view: &View,
        points: impl Iterator<Item = DVec3>,
        face: &FaceShade<'_>,
        sink: &mut S,
    ) -> usize {
        if self.clip_project(view, points).is_none() {
            return 0;
        }
        let screen = std::mem::take(&mut self.screen);
        let edges = (&mut self.left, &mut self.right, &mut self.spans);
        let n = scan_convex(&screen, view.width, view.height, edges, |y, x0, x1| {
            sink.span(y, x0, x1, face);
        });
        self.screen = screen;
        n
    }
}

/// `x.ceil()` without the libm call baseline x86-64 makes for it (no SSE4.1 `roundsd`); exact
/// for |x| < 2^63, and every caller clamps to the screen afterwards.
#[inline]
fn fast_ceil(x: f64) -> f64 {
    let t = x as i64 as f64;
    if t < x {
        t + 1.0
    } else {
        t
    }
}

/// `x.ceil().clamp(0.0, w)` as an index, for `x` not NaN and `w` a whole number of pixels
/// below 2³¹: clamped first (the same, as 0 and `w` are whole and the ceiling is monotone),
/// so the truncation is of a small non-negative number — one 32-bit conversion each way,
/// not the 64-bit saturating ones `as usize` makes on baseline x86-64.
#[inline(always)]
fn ceil_on_screen(x: f64, w: f64) -> usize {
    let v = x.max(0.0).min(w);
    let t = v as i32;
    (t + i32::from(f64::from(t) < v)) as usize
}

/// Scan-convert a convex screen polygon (either winding) with the top-left rule, calling
/// `emit(y, x0, x1)` for each non-empty row span clipped to the screen. Returns the span count.
/// The third argument holds scratch buffers: the left and right edges' crossings of each
/// row, and the rows' pixel spans.
pub fn scan_convex(
    pts: &[(f64, f64)],
    width: usize,
    height: usize,
    (left, right, spans): (&mut Vec<f64>, &mut Vec<f64>, &mut Vec<(u32, u32)>),
    mut emit: impl FnMut(usize, usize, usize),
) -> usize {
    let n = pts.len();
    if n < 3 {
        return 0;
    }
    let mut area2 = 0.0;
    let (mut ymin, mut ymax) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..n {
        let (x0, y0) = pts[i];
        let (x1, y1) = pts[(i + 1) % n];
        area2 += x0 * y1 - x1 * y0;
        ymin = ymin.min(y0);
        ymax = ymax.max(y0);
    }
    if area2 == 0.0 || !area2.is_finite() {
        return 0;
    }
    let row0 = (fast_ceil(ymin - 0.5).max(0.0)) as usize;
    let row1 = (fast_ceil(ymax - 0.5).min(height as f64)).max(0.0) as usize;
    if row0 >= row1 {
        return 0;
    }
    let rows = row1 - row0;
    // Rows no edge reaches (only possible for a degenerate polygon) stay empty.
    left.clear();
    left.resize(rows, f64::INFINITY);
    right.clear();
    right.resize(rows, f64::NEG_INFINITY);
    // With y down, area2 > 0 means visually clockwise: edges going down are right edges.
    let down_is_right = area2 > 0.0;
    for i in 0..n {
        let p = pts[i];
        let q = pts[(i + 1) % n];
        if p.1 == q.1 {
            continue;
        }
        let going_down = q.1 > p.1;
        let (top, bot) = if going_down { (p, q) } else { (q, p) };
        let j0 = (fast_ceil(top.1 - 0.5).max(row0 as f64)) as usize;
        let j1 = (fast_ceil(bot.1 - 0.5).min(row1 as f64)).max(0.0) as usize;
        if j0 >= j1 {
            continue;
        }
        let slope = (bot.0 - top.0) / (bot.1 - top.1);
        let target = if going_down == down_is_right { &mut *right } else { &mut *left };
        for (k, x) in target[j0 - row0..j1 - row0].iter_mut().enumerate() {
            // Row centres from a 32-bit integer (rows fit): one conversion, the same value.
            let yc = f64::from((j0 + k) as i32) + 0.5;
            *x = top.0 + (yc - top.1) * slope;
        }
    }
    // Every row's pixel span first, in a loop of its own (the conversions of many rows
    // overlap), then the spans to `emit`.
    let w = width as f64;
    spans.clear();
    spans.extend(left.iter().zip(right.iter()).map(|(&xl, &xr)| {
        // Rows no edge reached hold infinities; a NaN edge must not emit a span either.
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        if !(xl < xr) {
            return (0, 0);
        }
        (ceil_on_screen(xl - 0.5, w) as u32, ceil_on_screen(xr - 0.5, w) as u32)
    }));
    let mut n = 0;
    for (r, &(x0, x1)) in spans.iter().enumerate() {
        if x0 < x1 {
            emit(row0 + r, x0 as usize, x1 as usize);
            n += 1;
        }
    }
    n
}

/// Per-row sorted lists of covered pixel intervals, for the front-to-back method: a span writes
/// only where nothing nearer has been drawn, so each pixel is written once.
#[derive(Default)]
pub struct Coverage {
    rows: Vec<Vec<(u32, u32)>>,
    width: u32,
    full_rows: usize,
}

impl Coverage {
    pub fn reset(&mut self, width: usize, height: usize) {
        self.rows.resize_with(height, Vec::new);
        self.rows.truncate(height);
        for r in &mut self.rows {
            r.clear();
        }
        self.width = width as u32;
        self.full_rows = 0;
    }

    /// Call `gap(y, x0, x1)` for every run of row pixels nothing covered.
    pub fn for_each_gap(&self, mut gap: impl FnMut(usize, usize, usize)) {
        for (y, row) in self.rows.iter().enumerate() {
            let mut x = 0u32;
            for &(a, b) in row {
                if a > x {
                    gap(y, x as usize, a as usize);
                }
                x = x.max(b);
            }
            if x < self.width {
                gap(y, x as usize, self.width as usize);
            }
        }
    }

    /// True once every pixel is covered.
    #[inline]
    #[must_use]
    pub fn is_full(&self) -> bool {
        self.full_rows == self.rows.len()
    }

    /// True if every pixel of `x0..x1` in row `y` is covered.
    #[inline]
    #[must_use]
    pub fn covered(&self, y: usize, x0: u32, x1: u32) -> bool {
        let v = &self.rows[y];
        let i = v.partition_point(|iv| iv.1 <= x0);
        i < v.len() && v[i].0 <= x0 && v[i].1 >= x1
    }

    /// Mark `x0..x1` of row `y` covered, calling `draw(a, b)` for each part that was not.
    #[inline]
    pub fn fill(&mut self, y: usize, x0: u32, x1: u32, mut draw: impl FnMut(u32, u32)) {
        let v = &mut self.rows[y];
        // First interval that ends at or after x0 (touching intervals merge).
        let i = v.partition_point(|iv| iv.1 < x0);
        if i < v.len() && v[i].0 <= x0 && v[i].1 >= x1 {
            return;
        }
        let mut cur = x0;
        let (mut lo, mut hi) = (x0, x1);
        let mut j = i;
        while j < v.len() && v[j].0 <= x1 {
            if v[j].0 > cur {
                draw(cur, v[j].0);
            }
            cur = cur.max(v[j].1);
            lo = lo.min(v[j].0);
            hi = hi.max(v[j].1);
            j += 1;
        }
        if cur < x1 {
            draw(cur, x1);
        }
        if j == i + 1 {
            v[i] = (lo, hi);
        } else if j == i {
            v.insert(i, (lo, hi));
        } else {
            v[i] = (lo, hi);
            v.drain(i + 1..j);
        }
        if v.len() == 1 && v[0] == (0, self.width) {
            self.full_rows += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn coverage_of(pts: &[(f64, f64)], w: usize, h: usize, grid: &mut [u8]) {
        let (mut l, mut r) = (Vec::new(), Vec::new());
        scan_convex(pts, w, h, (&mut l, &mut r, &mut Vec::new()), |y, x0, x1| {
            for x in x0..x1 {
                grid[y * w + x] += 1;
            }
        });
    }

    #[test]
    fn shared_edges_neither_crack_nor_double_draw() {
        // A fan of triangles around an interior point, with awkward coordinates, tiles a quad.
        let (w, h) = (64, 48);
        let c = (31.37, 22.91);
        let ring = [(3.3, 2.7), (40.5, 0.5), (61.9, 20.0), (50.1, 47.2), (10.25, 44.75), (0.2, 25.5)];
        let mut grid = vec![0u8; w * h];
        for i in 0..ring.len() {
            let tri = [c, ring[i], ring[(i + 1) % ring.len()]];
            coverage_of(&tri, w, h, &mut grid);
        }
        let mut whole = vec![0u8; w * h];
        coverage_of(&ring, w, h, &mut whole);
        assert!(grid.iter().all(|&g| g <= 1), "a pixel was drawn twice");
        assert_eq!(grid, whole, "the fan does not cover exactly what the whole polygon covers");
    }

    #[test]
    fn pixel_centres_on_edges_follow_the_top_left_rule() {
        let (w, h) = (8, 8);
        let mut grid = vec![0u8; w * h];
        // Square whose edges pass exactly through pixel centres: x from 1.5 to 4.5, y from 1.5 to 4.5.
        coverage_of(&[(1.5, 1.5), (4.5, 1.5), (4.5, 4.5), (1.5, 4.5)], w, h, &mut grid);
        let inside: Vec<(usize, usize)> =
            (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).filter(|&(x, y)| grid[y * w + x] == 1).collect();
        // Left and top centres included, right and bottom excluded: columns 1..4, rows 1..4.
        let expect: Vec<(usize, usize)> = (1..4).flat_map(|y| (1..4).map(move |x| (x, y))).collect();
        assert_eq!(inside, expect);
    }

    #[test]
    fn coverage_draws_each_pixel_once() {
        let mut c = Coverage::default();
        c.reset(100, 1);
        let mut drawn = [0u8; 100];
        for &(a, b) in &[(10, 20), (15, 30), (0, 5), (40, 50), (5, 40), (0, 100)] {
            c.fill(0, a, b, |x0, x1| {
                for d in &mut drawn[x0 as usize..x1 as usize] {
                    *d += 1;
                }
            });
        }
        assert!(drawn.iter().all(|&d| d == 1));
        assert!(c.is_full());
    }
}
