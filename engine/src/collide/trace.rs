//! Swept-box traces against a level's collision brushes.
//!
//! A box (half-extents about a centre offset) moves from `start` to `end`; the result is the
//! fraction of the move it can make before touching a blocking brush (stopping
//! [`SURFACE_EPSILON`] short of it), the normal of the plane it hit, and whether it started (or
//! stayed) in solid. Two implementations share one box-vs-brush routine and one interface:
//! [`BspTracer`] walks the BSP and tests only the brushes of the leaves the sweep touches (and
//! the brush models' brushes, which are in no leaf, by their bounds);
//! [`BruteForceTracer`] tests every brush (the reference).

use glam::DVec3;

use crate::level::{Brush, ChildRef, Contents, Level};

pub use crate::geom::epsilon::SURFACE_EPSILON;

/// A box relative to the moving point: `mins`..`maxs`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxShape {
    pub mins: DVec3,
    pub maxs: DVec3,
}

impl BoxShape {
    pub const POINT: BoxShape = BoxShape { mins: DVec3::ZERO, maxs: DVec3::ZERO };

    #[must_use]
    pub fn new(mins: DVec3, maxs: DVec3) -> Self {
        Self { mins, maxs }
    }

    fn centre(&self) -> DVec3 {
        (self.mins + self.maxs) * 0.5
    }

    fn extents(&self) -> DVec3 {
        (self.maxs - self.mins) * 0.5
    }
}

/// What a trace found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trace {
    /// 0..=1: how much of the move was made.
    pub fraction: f64,
    /// Where the moving point ended.
    pub end: DVec3,
    /// Normal of the plane hit (zero if nothing was hit).
    pub normal: DVec3,
    /// The box started inside a blocking brush.
    pub start_solid: bool,
    /// The box was inside a blocking brush for the whole move.
    pub all_solid: bool,
    /// The brush hit, if any.
    pub brush: Option<u32>,
}

impl Trace {
    fn clear(start: DVec3, end: DVec3) -> Trace {
        let _ = start;
        Trace { fraction: 1.0, end, normal: DVec3::ZERO, start_solid: false, all_solid: false, brush: None }
    }

    #[must_use]
    pub fn hit(&self) -> bool {
        self.fraction < 1.0 || self.start_solid
    }
}

/// The interface both tracers implement.
pub trait Tracer {
    /// Sweep `shape` from `start` to `end`.
    fn trace(&mut self, start: DVec3, end: DVec3, shape: &BoxShape) -> Trace;

    /// A point (ray) trace.
    fn trace_point(&mut self, start: DVec3, end: DVec3) -> Trace {
        self.trace(start, end, &BoxShape::POINT)
    }

    /// Is `shape` at `p` inside a blocking brush?
    fn position_in_solid(&mut self, p: DVec3, shape: &BoxShape) -> bool {
        self.trace(p, p, shape).start_solid
    }
}

/// Sweep state shared by the per-brush test.
struct Sweep {
    start: DVec3,
    end: DVec3,
    extents: DVec3,
    trace: Trace,
}

impl Sweep {
    fn new(start: DVec3, end: DVec3, shape: &BoxShape) -> Sweep {
        let c = shape.centre();
        Sweep { start: start + c, end: end + c, extents: shape.extents(), trace: Trace::clear(start, end) }
    }

    /// Clip the sweep against one brush.
    fn brush(&mut self, level: &Level, index: u32, brush: &Brush) {
        if !brush.contents.blocks_movement() {
            return;
        }
        let mut enter = -1.0f64;
        let mut leave = 1.0f64;
        let mut normal = DVec3::ZERO;
        let (mut start_out, mut end_out) = (false, false);
        for p in level.brush_plane_list(brush) {
            let n = p.normal;
            // Push the plane out by the box's extent along its normal.
            let dist = p.dist + n.x.abs() * self.extents.x + n.y.abs() * self.extents.y + n.z.abs() * self.extents.z;
            let d1 = n.dot(self.start) - dist;
            let d2 = n.dot(self.end) - dist;
            if d2 > 0.0 {
                end_out = true;
            }
            if d1 > 0.0 {
                start_out = true;
            }
            // Entirely in front of this face: the sweep misses the brush.
            if d1 > 0.0 && (d2 >= SURFACE_EPSILON || d2 >= d1) {
                return;
            }
            if d1 <= 0.0 && d2 <= 0.0 {
                continue;
            }
            if d1 > d2 {
                let f = ((d1 - SURFACE_EPSILON) / (d1 - d2)).max(0.0);
                if f > enter {
                    enter = f;
                    normal = n;
                }
            } else {
                let f = ((d1 + SURFACE_EPSILON) / (d1 - d2)).min(1.0);
                if f < leave {
                    leave = f;
                }
            }
        }
        if !start_out {
            self.trace.start_solid = true;
            self.trace.brush.get_or_insert(index);
            if !end_out {
                self.trace.all_solid = true;
                self.trace.fraction = 0.0;
            }
            return;
        }
        if enter < leave && enter > -1.0 && enter < self.trace.fraction {
            self.trace.fraction = enter.max(0.0);
            self.trace.normal = normal;
            self.trace.brush = Some(index);
        }
    }

    fn finish(mut self, start: DVec3, end: DVec3) -> Trace {
        self.trace.end = if self.trace.fraction >= 1.0 { end } else { start + (end - start) * self.trace.fraction };
        self.trace
    }
}

/// The reference: every brush.
pub struct BruteForceTracer<'a> {
    pub level: &'a Level,
}

impl Tracer for BruteForceTracer<'_> {
    fn trace(&mut self, start: DVec3, end: DVec3, shape: &BoxShape) -> Trace {
        let mut s = Sweep::new(start, end, shape);
        let reach = sweep_bounds(start, end, shape);
        for (i, b) in self.level.brushes.iter().enumerate() {
            // The swept box's bounds cannot touch this brush: nothing to clip.
            if b.bounds.min.cmpgt(reach.1).any() || b.bounds.max.cmplt(reach.0).any() {
                continue;
            }
            s.brush(self.level, i as u32, b);
        }
        s.finish(start, end)
    }
}

/// Bounds of everything a sweep can touch (with the surface epsilon to spare).
fn sweep_bounds(start: DVec3, end: DVec3, shape: &BoxShape) -> (DVec3, DVec3) {
    let pad = DVec3::splat(SURFACE_EPSILON * 2.0);
    (start.min(end) + shape.mins - pad, start.max(end) + shape.maxs + pad)
}

/// Sweep `shape` against one brush alone.
#[must_use]
pub fn trace_brush(level: &Level, brush: u32, start: DVec3, end: DVec3, shape: &BoxShape) -> Trace {
    let mut s = Sweep::new(start, end, shape);
    s.brush(level, brush, &level.brushes[brush as usize]);
    s.finish(start, end)
}

/// The fast path: walk the BSP with the swept box, test the brushes of the leaves it touches.
pub struct BspTracer<'a> {
    pub level: &'a Level,
    /// Per-brush stamp so a brush listed by several leaves is tested once per trace.
    checked: Vec<u32>,
    stamp: u32,
    /// Brush tests made by the last trace (for statistics and benchmarks).
    pub brushes_tested: usize,
}

impl<'a> BspTracer<'a> {
    #[must_use]
    pub fn new(level: &'a Level) -> Self {
        Self { level, checked: vec![0; level.brushes.len()], stamp: 0, brushes_tested: 0 }
    }

    fn leaf(&mut self, s: &mut Sweep, leaf: u32) {
        let level = self.level;
        for &b in level.leaf_brush_ids(leaf) {
            if self.checked[b as usize] == self.stamp {
                continue;
            }
            self.checked[b as usize] = self.stamp;
            self.brushes_tested += 1;
            s.brush(level, b, &level.brushes[b as usize]);
            if s.trace.all_solid {
                return;
            }
        }
    }

    /// Recursive walk over the part `p1`–`p2` of the sweep. There is no pruning by the best hit
    /// so far: the surface epsilon backs hits off along the brush's own normal, so a brush beyond
    /// a part's start can still be hit marginally earlier. The part ranges are conservative, and
    /// so the trace is exact.
    fn walk(&mut self, s: &mut Sweep, child: ChildRef, p1: DVec3, p2: DVec3) {
        if child.is_leaf() {
            self.leaf(s, child.index());
            return;
        }
        let node = &self.level.nodes[child.index() as usize];
        let plane = &self.level.planes[node.plane as usize];
        let n = plane.normal;
        let offset = n.x.abs() * s.extents.x + n.y.abs() * s.extents.y + n.z.abs() * s.extents.z;
        let t1 = plane.distance(p1);
        let t2 = plane.distance(p2);
        let [front, back] = node.children;
        if t1 >= offset + SURFACE_EPSILON && t2 >= offset + SURFACE_EPSILON {
            return self.walk(s, front, p1, p2);
        }
        if t1 < -offset - SURFACE_EPSILON && t2 < -offset - SURFACE_EPSILON {
            return self.walk(s, back, p1, p2);
        }
        // The sweep straddles the plane: each side gets the part of the sweep where the box can
        // touch it (the box reaches behind the plane while d < offset, in front while d > -offset).
        let reach = offset + SURFACE_EPSILON;
        let (near, far, frac_near, frac_far) = if t1 < t2 {
            // Distance grows: the back side first, until d passes +reach; the front from −reach.
            let inv = 1.0 / (t2 - t1);
            (back, front, (reach - t1) * inv, (-reach - t1) * inv)
        } else if t1 > t2 {
            let inv = 1.0 / (t1 - t2);
            (front, back, (t1 + reach) * inv, (t1 - reach) * inv)
        } else {
            (front, back, 1.0, 0.0)
        };
        let frac_near = frac_near.clamp(0.0, 1.0);
        let frac_far = frac_far.clamp(0.0, 1.0);
        self.walk(s, near, p1, p1 + (p2 - p1) * frac_near);
        self.walk(s, far, p1 + (p2 - p1) * frac_far, p2);
    }
}

impl Tracer for BspTracer<'_> {
    fn trace(&mut self, start: DVec3, end: DVec3, shape: &BoxShape) -> Trace {
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.checked.fill(0);
            self.stamp = 1;
        }
        self.brushes_tested = 0;
        let mut s = Sweep::new(start, end, shape);
        let (a, b) = (s.start, s.end);
        self.walk(&mut s, self.level.root, a, b);
        // The brush models' brushes are in no leaf: each is tested where the sweep can reach it.
        let level = self.level;
        let reach = sweep_bounds(start, end, shape);
        for i in level.world_brushes()..level.brushes.len() {
            let brush = &level.brushes[i];
            if brush.bounds.min.cmpgt(reach.1).any() || brush.bounds.max.cmplt(reach.0).any() {
                continue;
            }
            self.brushes_tested += 1;
            s.brush(level, i as u32, brush);
        }
        s.finish(start, end)
    }
}

/// The contents at a point (the leaf's), e.g. to tell water from air.
#[must_use]
pub fn point_contents(level: &Level, p: DVec3) -> Contents {
    level.leaves[level.point_leaf(p) as usize].contents
}
