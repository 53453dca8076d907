//! Traces through a BSP's clip hulls: the way Quake engines collide, for a level read from
//! another compiler's BSP (which has no brushes to trace against).
//!
//! A Quake BSP holds, for the world and every brush model, three trees of planes whose leaves
//! are only contents: hull 0 (the visible tree, for points), hull 1 (the brushes pushed out by
//! the player's 32×32×56 box) and hull 2 (by a 64×64×88 box). A box is traced as a point
//! through the hull made for its size, the point being the box's position relative to the hull's
//! own box (`mins` to the hull's `(-16, -16, -24)`): Quake's rule, hull 0 below 3 units wide,
//! hull 1 up to 32, hull 2 beyond. So a box of another height (our crouched player) is traced as
//! the hull's height: a BSP knows no other.
//!
//! The walk splits the move at each plane it crosses, near side first, and stops where an open
//! part meets a solid one, backed off [`HULL_EPSILON`] (1/32 unit, the engines' `DIST_EPSILON`)
//! toward the start. Sky is solid in hull 0 here, as it blocks our own brush traces (Quake lets a
//! point through it and leaves the rest to the game's code).

use glam::DVec3;

use super::trace::{BoxShape, Trace, Tracer};
use crate::bspfile::{contents, HULL_BOXES};
use crate::geom::Aabb;
pub use crate::level::hulls::{ClipHulls, HullModel};

/// How far short of a solid a hull trace stops (Quake's `DIST_EPSILON`).
pub const HULL_EPSILON: f64 = 1.0 / 32.0;

/// The hull for a box: its index and the offset from the box's position to the hull's point.
#[must_use]
pub fn hull_for(shape: &BoxShape) -> (usize, DVec3) {
    let width = shape.maxs.x - shape.mins.x;
    let h = if width < 3.0 {
        0
    } else if width <= 32.0 {
        1
    } else {
        2
    };
    (h, shape.mins - DVec3::from(HULL_BOXES[h].0))
}

fn blocks(c: i32) -> bool {
    c == contents::SOLID || c == contents::SKY
}

/// Traces through [`ClipHulls`] (see the module).
pub struct HullTracer<'a> {
    pub hulls: &'a ClipHulls,
}

/// One hull's trace: what the recursion found so far.
struct Walk<'a> {
    hulls: &'a ClipHulls,
    head: i32,
    fraction: f64,
    end: DVec3,
    normal: DVec3,
    start_solid: bool,
    all_solid: bool,
}

impl Walk<'_> {
    /// The part `p1`–`p2` (fractions `f1`–`f2` of the whole move) of the move through node `num`;
    /// false once the move has been stopped.
    fn check(&mut self, num: i32, f1: f64, f2: f64, p1: DVec3, p2: DVec3) -> bool {
        if num < 0 {
            if blocks(num) {
                self.start_solid = true;
            } else {
                self.all_solid = false;
            }
            return true;
        }
        let node = self.hulls.nodes[num as usize];
        let plane = &self.hulls.planes[node.plane as usize];
        let (t1, t2) = (plane.distance(p1), plane.distance(p2));
        if t1 >= 0.0 && t2 >= 0.0 {
            return self.check(node.children[0], f1, f2, p1, p2);
        }
        if t1 < 0.0 && t2 < 0.0 {
            return self.check(node.children[1], f1, f2, p1, p2);
        }
        // Crossing the plane: to the point just short of it on the near side, then beyond.
        let near = usize::from(t1 < 0.0);
        let frac = if t1 < 0.0 { (t1 + HULL_EPSILON) / (t1 - t2) } else { (t1 - HULL_EPSILON) / (t1 - t2) };
        let mut frac = frac.clamp(0.0, 1.0);
        let mut mid_f = f1 + (f2 - f1) * frac;
        let mut mid = p1 + (p2 - p1) * frac;
        if !self.check(node.children[near], f1, mid_f, p1, mid) {
            return false;
        }
        if !blocks(self.hulls.contents(node.children[near ^ 1], mid)) {
            return self.check(node.children[near ^ 1], mid_f, f2, mid, p2);
        }
        if self.all_solid {
            return false; // never left solid
        }
        // The far side is solid: the move stops here, facing the mover.
        self.normal = if near == 0 { plane.normal } else { -plane.normal };
        // The backed-off point can still be in solid where planes meet at a sharp angle: step
        // back toward the start until it is not (as the engines do).
        while blocks(self.hulls.contents(self.head, mid)) {
            frac -= 0.1;
            if frac < 0.0 {
                self.fraction = mid_f;
                self.end = mid;
                return false;
            }
            mid_f = f1 + (f2 - f1) * frac;
            mid = p1 + (p2 - p1) * frac;
        }
        self.fraction = mid_f;
        self.end = mid;
        false
    }
}

impl Tracer for HullTracer<'_> {
    fn trace(&mut self, start: DVec3, end: DVec3, shape: &BoxShape) -> Trace {
        let (h, offset) = hull_for(shape);
        let mut best =
            Trace { fraction: 1.0, end, normal: DVec3::ZERO, start_solid: false, all_solid: false, brush: None };
        let reach = Aabb::new(start.min(end) + shape.mins, start.max(end) + shape.maxs);
        for m in &self.hulls.models {
            if m.bounds.min.cmpgt(reach.max + DVec3::ONE).any() || m.bounds.max.cmplt(reach.min - DVec3::ONE).any() {
                continue;
            }
            let (p1, p2) = (start + offset - m.origin, end + offset - m.origin);
            let mut w = Walk {
                hulls: self.hulls,
                head: m.heads[h],
                fraction: 1.0,
                end: p2,
                normal: DVec3::ZERO,
                start_solid: false,
                all_solid: true,
            };
            w.check(m.heads[h], 0.0, 1.0, p1, p2);
            if w.all_solid {
                w.start_solid = true;
                w.fraction = 0.0;
            }
            best.start_solid |= w.start_solid;
            best.all_solid |= w.all_solid;
            if w.fraction < best.fraction {
                best.fraction = w.fraction;
                best.normal = w.normal;
            }
        }
        best.end = if best.fraction >= 1.0 { end } else { start + (end - start) * best.fraction };
        best
    }
}
