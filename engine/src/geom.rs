//! Geometry shared by every stage: planes, the one epsilon policy, convex windings, bounds.
//!
//! World convention (stated once for the whole engine): right-handed, **Z up**, map units
//! (a Doom unit and a Quake unit are both 1.0). Yaw 0 looks along +X and grows counterclockwise
//! seen from above; pitch grows upward.

use glam::{DVec2, DVec3};

/// The one epsilon policy: a point within this distance (map units) of a plane or line is *on* it.
///
/// 1/65536 is Doom's fixed-point resolution, far coarser than the f64 rounding of any split point
/// we compute (~1e-11 at |x| = 32768) and far finer than anything an author can draw, so exact
/// intersection points always classify as "on" and distinct features never merge. Where it fails
/// (features closer than this, coordinates beyond ~1e9) is exercised by the stress maps.
pub const PLANE_EPSILON: f64 = 1.0 / 65536.0;

/// Which side of a plane (or 2D line) a point or shape lies on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    Front,
    Back,
    On,
    /// Only for shapes: parts on both sides.
    Spanning,
}

/// Classify a signed distance with the epsilon policy.
#[inline]
#[must_use]
pub fn classify(distance: f64) -> Side {
    if distance > PLANE_EPSILON {
        Side::Front
    } else if distance < -PLANE_EPSILON {
        Side::Back
    } else {
        Side::On
    }
}

/// A plane `normal · p = dist` with a unit normal; "front" is where the normal points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    pub normal: DVec3,
    pub dist: f64,
}

impl Plane {
    #[must_use]
    pub fn new(normal: DVec3, dist: f64) -> Self {
        Self { normal, dist }
    }

    /// The plane through `point` with (not necessarily unit) `normal`; `None` if the normal is zero.
    #[must_use]
    pub fn from_point_normal(point: DVec3, normal: DVec3) -> Option<Self> {
        let n = normal.try_normalize()?;
        Some(Self { normal: n, dist: n.dot(point) })
    }

    /// The plane through three points, front side where `(b - a) × (c - a)` points.
    #[must_use]
    pub fn from_points(a: DVec3, b: DVec3, c: DVec3) -> Option<Self> {
        Self::from_point_normal(a, (b - a).cross(c - a))
    }

    /// Signed distance of a point (positive in front).
    #[inline]
    #[must_use]
    pub fn distance(&self, p: DVec3) -> f64 {
        self.normal.dot(p) - self.dist
    }

    #[must_use]
    pub fn flipped(&self) -> Self {
        Self { normal: -self.normal, dist: -self.dist }
    }

    /// Index of the dominant normal axis (0 = x, 1 = y, 2 = z).
    #[must_use]
    pub fn major_axis(&self) -> usize {
        let a = self.normal.abs();
        if a.x >= a.y && a.x >= a.z {
            0
        } else if a.y >= a.z {
            1
        } else {
            2
        }
    }

    /// True if the normal lies along one axis.
    #[must_use]
    pub fn is_axial(&self) -> bool {
        let a = self.normal.abs();
        (a.x == 1.0) || (a.y == 1.0) || (a.z == 1.0)
    }
}

/// Axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: DVec3,
    pub max: DVec3,
}

impl Aabb {
    /// The empty box: `extend` with any point gives that point.
    pub const EMPTY: Aabb = Aabb { min: DVec3::splat(f64::INFINITY), max: DVec3::splat(f64::NEG_INFINITY) };

    #[must_use]
    pub fn new(min: DVec3, max: DVec3) -> Self {
        Self { min, max }
    }

    #[must_use]
    pub fn from_points(points: impl IntoIterator<Item = DVec3>) -> Self {
        let mut b = Self::EMPTY;
        for p in points {
            b.extend(p);
        }
        b
    }

    pub fn extend(&mut self, p: DVec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    #[must_use]
    pub fn union(&self, other: &Aabb) -> Aabb {
        Aabb { min: self.min.min(other.min), max: self.max.max(other.max) }
    }

    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x || self.min.y > self.max.y || self.min.z > self.max.z
    }

    #[must_use]
    pub fn contains(&self, p: DVec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    #[must_use]
    pub fn center(&self) -> DVec3 {
        (self.min + self.max) * 0.5
    }

    #[must_use]
    pub fn size(&self) -> DVec3 {
        self.max - self.min
    }

    /// Grow by `amount` on every side.
    #[must_use]
    pub fn expanded(&self, amount: f64) -> Aabb {
        Aabb { min: self.min - DVec3::splat(amount), max: self.max + DVec3::splat(amount) }
    }
}

/// A convex polygon in 3D, vertices in order (counterclockwise seen from the front of its plane).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Winding {
    pub points: Vec<DVec3>,
}

impl Winding {
    #[must_use]
    pub fn new(points: Vec<DVec3>) -> Self {
        Self { points }
    }

    /// A square of half-size `extent` lying on `plane`, facing the plane's front.
    #[must_use]
    pub fn base_for_plane(plane: &Plane, extent: f64) -> Self {
        let n = plane.normal;
        // Pick the world axis least aligned with the normal as "up" for the square.
        let up = match plane.major_axis() {
            2 => DVec3::X,
            _ => DVec3::Z,
        };
        let up = (up - n * up.dot(n)).normalize();
        let right = n.cross(up);
        let origin = n * plane.dist;
        let u = up * extent;
        let r = right * extent;
        Self { points: vec![origin - r + u, origin + r + u, origin + r - u, origin - r - u] }
    }

    #[must_use]
    pub fn len(&self) -> usize {
        self.points.len()
    }

    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.points.len() < 3
    }

    /// Twice the area vector (normal times twice the area).
    #[must_use]
    pub fn area_vector(&self) -> DVec3 {
        let mut sum = DVec3::ZERO;
        if self.points.len() < 3 {
            return sum;
        }
        let o = self.points[0];
        for i in 1..self.points.len() - 1 {
            sum += (self.points[i] - o).cross(self.points[i + 1] - o);
        }
        sum
    }

    #[must_use]
    pub fn area(&self) -> f64 {
        self.area_vector().length() * 0.5
    }

    #[must_use]
    pub fn center(&self) -> DVec3 {
        if self.points.is_empty() {
            return DVec3::ZERO;
        }
        self.points.iter().copied().sum::<DVec3>() / self.points.len() as f64
    }

    #[must_use]
    pub fn bounds(&self) -> Aabb {
        Aabb::from_points(self.points.iter().copied())
    }

    /// Where the winding lies relative to a plane.
    #[must_use]
    pub fn classify(&self, plane: &Plane) -> Side {
        let (mut front, mut back) = (false, false);
        for &p in &self.points {
            match classify(plane.distance(p)) {
                Side::Front => front = true,
                Side::Back => back = true,
                _ => {}
            }
        }
        match (front, back) {
            (true, true) => Side::Spanning,
            (true, false) => Side::Front,
            (false, true) => Side::Back,
            (false, false) => Side::On,
        }
    }

    /// Split by a plane into the parts in front and behind. Points within the epsilon go to both.
    /// A part with fewer than three points is `None`.
    #[must_use]
    pub fn split(&self, plane: &Plane) -> (Option<Winding>, Option<Winding>) {
        let n = self.points.len();
        let dists: Vec<f64> = self.points.iter().map(|&p| plane.distance(p)).collect();
        let sides: Vec<Side> = dists.iter().map(|&d| classify(d)).collect();
        if !sides.contains(&Side::Back) {
            return (Some(self.clone()), None);
        }
        if !sides.contains(&Side::Front) {
            return (None, Some(self.clone()));
        }
        let mut front = Vec::with_capacity(n + 2);
        let mut back = Vec::with_capacity(n + 2);
        for i in 0..n {
            let p = self.points[i];
            match sides[i] {
                Side::On => {
                    front.push(p);
                    back.push(p);
                    continue;
                }
                Side::Front => front.push(p),
                Side::Back => back.push(p),
                Side::Spanning => unreachable!(),
            }
            let j = (i + 1) % n;
            let next = sides[j];
            if next == Side::On || next == sides[i] {
                continue;
            }
            let mid = intersect_canonical(p, self.points[j], dists[i], dists[j], plane);
            front.push(mid);
            back.push(mid);
        }
        let f = (front.len() >= 3).then(|| Winding::new(front));
        let b = (back.len() >= 3).then(|| Winding::new(back));
        (f, b)
    }

    /// Keep the part in front of the plane (points within the epsilon are kept).
    #[must_use]
    pub fn clip_front(&self, plane: &Plane) -> Option<Winding> {
        self.split(plane).0
    }

    /// The same polygon facing the other way.
    #[must_use]
    pub fn reversed(&self) -> Winding {
        let mut p = self.points.clone();
        p.reverse();
        Winding::new(p)
    }

    /// Drop consecutive points closer than the epsilon.
    pub fn remove_duplicates(&mut self) {
        let mut out: Vec<DVec3> = Vec::with_capacity(self.points.len());
        for &p in &self.points {
            if out.last().is_none_or(|q| q.distance(p) > PLANE_EPSILON) {
                out.push(p);
            }
        }
        while out.len() > 1 && out[0].distance(*out.last().unwrap()) <= PLANE_EPSILON {
            out.pop();
        }
        self.points = out;
    }
}

/// The point where segment `a`–`b` crosses `plane`, computed from the endpoints in a canonical
/// order so that two polygons sharing the edge (in opposite directions) get bit-identical points.
#[must_use]
pub fn intersect_canonical(a: DVec3, b: DVec3, da: f64, db: f64, _plane: &Plane) -> DVec3 {
    let (p, q, dp, dq) = if lex_less(a, b) { (a, b, da, db) } else { (b, a, db, da) };
    let t = dp / (dp - dq);
    p + (q - p) * t
}

/// Lexicographic order on points, used to make computations independent of edge direction.
#[inline]
#[must_use]
pub fn lex_less(a: DVec3, b: DVec3) -> bool {
    (a.x, a.y, a.z) < (b.x, b.y, b.z)
}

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn winding_split_preserves_area() {
        let plane = Plane::new(DVec3::Z, 0.0);
        let w = Winding::base_for_plane(&plane, 10.0);
        assert!((w.area() - 400.0).abs() < 1e-9);
        assert!(w.area_vector().normalize().abs_diff_eq(DVec3::Z, 1e-12));
        let cut = Plane::new(DVec3::X, 3.0);
        let (f, b) = w.split(&cut);
        let (f, b) = (f.unwrap(), b.unwrap());
        assert!((f.area() + b.area() - 400.0).abs() < 1e-9);
        assert!((f.area() - 7.0 * 20.0).abs() < 1e-9);
    }

    #[test]
    fn canonical_intersection_is_direction_independent() {
        let plane = Plane::new(DVec3::new(0.3, 0.5, 0.81).normalize(), 0.123);
        let a = DVec3::new(-1.7, 2.9, -3.3);
        let b = DVec3::new(4.1, -0.2, 5.5);
        let p = intersect_canonical(a, b, plane.distance(a), plane.distance(b), &plane);
        let q = intersect_canonical(b, a, plane.distance(b), plane.distance(a), &plane);
        assert_eq!(p, q);
    }

    #[test]
    fn epsilon_policy_classifies_exact_intersections_as_on() {
        // An intersection point computed in f64 far from the origin still classifies as on.
        let line = Line2::through(DVec2::new(30000.0, -29999.0), DVec2::new(-31000.0, 32001.0));
        let p = line.intersect_segment(DVec2::new(-32000.0, 1.0), DVec2::new(32000.0, 7.0)).unwrap();
        assert_eq!(classify(line.distance(p)), Side::On);
        // Two features 1/1000 apart are distinct.
        assert_eq!(classify(line.distance(p + line.normal() * 1e-3)), Side::Front);
    }

    #[test]
    fn polygon_clip_front_is_right_side() {
        let sq = Polygon2::rect(DVec2::new(0.0, 0.0), DVec2::new(10.0, 10.0));
        // Line along +y through x=4: right side is +x.
        let l = Line2::new(DVec2::new(4.0, 0.0), DVec2::new(0.0, 1.0));
        let r = sq.clip_front(&l);
        assert!((r.signed_area() - 60.0).abs() < 1e-9);
        let lft = sq.clip_back(&l);
        assert!((lft.signed_area() - 40.0).abs() < 1e-9);
    }
}
