//! Geometry shared by every stage: planes, the one epsilon policy, convex windings, bounds.
//!
//! World convention (stated once for the whole engine): right-handed, **Z up**, map units
//! (a Doom unit and a Quake unit are both 1.0). Yaw 0 looks along +X and grows counterclockwise
//! seen from above; pitch grows upward.

use glam::DVec3;

pub mod epsilon;
mod flat;
pub(crate) mod grid;
mod winding;

pub use flat::{cross2, Line2, Polygon2};
pub use winding::{area_vector, intersect_canonical, lex_less, Winding};

pub use epsilon::PLANE_EPSILON;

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

#[cfg(test)]
mod tests {
    use glam::DVec2;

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

    #[test]
    fn the_hull_keeps_the_corners_counterclockwise_and_drops_the_rest() {
        let v = |x: f64, y: f64| DVec2::new(x, y);
        // A square's corners, a point on an edge, one inside and a duplicate.
        let h = Polygon2::hull(vec![
            v(5.0, 5.0),
            v(10.0, 10.0),
            v(0.0, 0.0),
            v(5.0, 0.0),
            v(10.0, 0.0),
            v(0.0, 10.0),
            v(0.0, 0.0),
        ]);
        assert_eq!(h.points, vec![v(0.0, 0.0), v(10.0, 0.0), v(10.0, 10.0), v(0.0, 10.0)]);
        assert!((h.signed_area() - 100.0).abs() < 1e-12);
        assert!(Polygon2::hull(vec![v(0.0, 0.0), v(1.0, 1.0), v(2.0, 2.0)]).points.len() < 3);
    }
}
