//! 2D geometry of floor plans: lines with Doom's right-hand front, convex polygons and their
//! clipping (the node builder's and the subsector stage's tools).

use glam::{DVec2, DVec3};

use super::{classify, Plane, Side, PLANE_EPSILON};

/// 2D cross product (z of the 3D cross).
#[inline]
#[must_use]
pub fn cross2(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// A 2D line through `point` along `dir`. Its **front is the right-hand side** of `dir`
/// (the Doom convention: a linedef's front side is on its right).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line2 {
    pub point: DVec2,
    pub dir: DVec2,
}

impl Line2 {
    #[must_use]
    pub fn new(point: DVec2, dir: DVec2) -> Self {
        Self { point, dir }
    }

    #[must_use]
    pub fn through(a: DVec2, b: DVec2) -> Self {
        Self { point: a, dir: b - a }
    }

    /// Signed distance: positive on the right (front) side.
    #[inline]
    #[must_use]
    pub fn distance(&self, p: DVec2) -> f64 {
        cross2(p - self.point, self.dir) / self.dir.length()
    }

    /// The unit normal pointing to the front (right) side.
    #[must_use]
    pub fn normal(&self) -> DVec2 {
        DVec2::new(self.dir.y, -self.dir.x).normalize()
    }

    /// The vertical plane through this line, front on the right.
    #[must_use]
    pub fn plane(&self) -> Plane {
        let n = self.normal();
        Plane::new(DVec3::new(n.x, n.y, 0.0), n.dot(self.point))
    }

    /// Parameter `t` along the line (point + t·dir) where segment `a`–`b` crosses it.
    /// `None` when the segment is parallel.
    #[must_use]
    pub fn intersect_segment(&self, a: DVec2, b: DVec2) -> Option<DVec2> {
        let da = cross2(a - self.point, self.dir);
        let db = cross2(b - self.point, self.dir);
        let denom = da - db;
        if denom == 0.0 {
            return None;
        }
        let t = da / denom;
        Some(a + (b - a) * t)
    }
}

/// A convex polygon in 2D, counterclockwise.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Polygon2 {
    pub points: Vec<DVec2>,
}

impl Polygon2 {
    #[must_use]
    pub fn rect(min: DVec2, max: DVec2) -> Self {
        Self { points: vec![min, DVec2::new(max.x, min.y), max, DVec2::new(min.x, max.y)] }
    }

    /// The convex hull of `points` (Andrew's monotone chain), counterclockwise, collinear points
    /// dropped; fewer than three points when they are all on a line.
    #[must_use]
    pub fn hull(mut points: Vec<DVec2>) -> Self {
        points.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
        points.dedup();
        if points.len() < 3 {
            return Self { points };
        }
        let mut h: Vec<DVec2> = Vec::with_capacity(points.len() + 1);
        // The lower chain left to right, then the upper one back; each drops its last point (the
        // other's first).
        for upper in [false, true] {
            let start = h.len();
            for k in 0..points.len() {
                let p = points[if upper { points.len() - 1 - k } else { k }];
                while h.len() >= start + 2 && cross2(h[h.len() - 1] - h[h.len() - 2], p - h[h.len() - 2]) <= 0.0 {
                    h.pop();
                }
                h.push(p);
            }
            h.pop();
        }
        Self { points: h }
    }

    /// Signed area (positive when counterclockwise).
    #[must_use]
    pub fn signed_area(&self) -> f64 {
        let n = self.points.len();
        let mut s = 0.0;
        for i in 0..n {
            s += cross2(self.points[i], self.points[(i + 1) % n]);
        }
        s * 0.5
    }

    /// Keep the part on the front (right) side of `line`, points within the epsilon kept.
    #[must_use]
    pub fn clip_front(&self, line: &Line2) -> Polygon2 {
        let n = self.points.len();
        if n == 0 {
            return self.clone();
        }
        let d: Vec<f64> = self.points.iter().map(|&p| line.distance(p)).collect();
        let s: Vec<Side> = d.iter().map(|&x| classify(x)).collect();
        if !s.contains(&Side::Back) {
            return self.clone();
        }
        let mut out = Vec::with_capacity(n + 1);
        for i in 0..n {
            let j = (i + 1) % n;
            if s[i] != Side::Back {
                out.push(self.points[i]);
            }
            let crosses = (s[i] == Side::Front && s[j] == Side::Back) || (s[i] == Side::Back && s[j] == Side::Front);
            if crosses {
                let (a, b, da, db) = if (self.points[i].x, self.points[i].y) < (self.points[j].x, self.points[j].y) {
                    (self.points[i], self.points[j], d[i], d[j])
                } else {
                    (self.points[j], self.points[i], d[j], d[i])
                };
                out.push(a + (b - a) * (da / (da - db)));
            }
        }
        Polygon2 { points: out }
    }

    /// Keep the part on the back (left) side of `line`.
    #[must_use]
    pub fn clip_back(&self, line: &Line2) -> Polygon2 {
        self.clip_front(&Line2::new(line.point, -line.dir))
    }

    /// Drop consecutive duplicates and collinear points (within the epsilon).
    pub fn simplify(&mut self) {
        let mut pts: Vec<DVec2> = Vec::with_capacity(self.points.len());
        for &p in &self.points {
            if pts.last().is_none_or(|q: &DVec2| q.distance(p) > PLANE_EPSILON) {
                pts.push(p);
            }
        }
        while pts.len() > 1 && pts[0].distance(*pts.last().unwrap()) <= PLANE_EPSILON {
            pts.pop();
        }
        // Remove points lying on the segment between their neighbours.
        let mut changed = true;
        while changed && pts.len() >= 3 {
            changed = false;
            let n = pts.len();
            for i in 0..n {
                let a = pts[(i + n - 1) % n];
                let b = pts[i];
                let c = pts[(i + 1) % n];
                if Line2::through(a, c).distance(b).abs() <= PLANE_EPSILON && (c - a).length() > 0.0 {
                    pts.remove(i);
                    changed = true;
                    break;
                }
            }
        }
        self.points = pts;
    }

    #[must_use]
    pub fn is_degenerate(&self) -> bool {
        self.points.len() < 3 || self.signed_area().abs() <= PLANE_EPSILON
    }

    /// True if `p` is inside or within the epsilon of the boundary (polygon counterclockwise).
    #[must_use]
    pub fn contains(&self, p: DVec2) -> bool {
        let n = self.points.len();
        (0..n).all(|i| {
            let a = self.points[i];
            let b = self.points[(i + 1) % n];
            // Counterclockwise: interior on the left, i.e. distance to line a→b is negative.
            Line2::through(a, b).distance(p) <= PLANE_EPSILON
        })
    }
}
