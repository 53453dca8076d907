//! Convex polygons in 3D: splitting and clipping by planes with canonical intersections, so
//! polygons that share an edge split it at bit-identical points.

use glam::DVec3;

use super::{classify, Aabb, Plane, Side, PLANE_EPSILON};

/// Twice the area vector of a planar polygon's points (normal times twice the area).
#[must_use]
pub fn area_vector(points: &[DVec3]) -> DVec3 {
    let mut sum = DVec3::ZERO;
    if points.len() < 3 {
        return sum;
    }
    let o = points[0];
    for i in 1..points.len() - 1 {
        sum += (points[i] - o).cross(points[i + 1] - o);
    }
    sum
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
        area_vector(&self.points)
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
        // Distances on the stack for the usual small polygon (this is the compiler's hottest
        // loop: every brush split splits every side).
        let mut buf = [0.0f64; 32];
        let mut heap = Vec::new();
        let dists: &mut [f64] = if n <= buf.len() {
            &mut buf[..n]
        } else {
            heap.resize(n, 0.0);
            &mut heap
        };
        let (mut any_front, mut any_back) = (false, false);
        for (d, &p) in dists.iter_mut().zip(&self.points) {
            *d = plane.distance(p);
            match classify(*d) {
                Side::Front => any_front = true,
                Side::Back => any_back = true,
                _ => {}
            }
        }
        if !any_back {
            return (Some(self.clone()), None);
        }
        if !any_front {
            return (None, Some(self.clone()));
        }
        let side = |i: usize| classify(dists[i]);
        let mut front = Vec::with_capacity(n + 2);
        let mut back = Vec::with_capacity(n + 2);
        for i in 0..n {
            let p = self.points[i];
            let here = side(i);
            match here {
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
            let next = side(j);
            if next == Side::On || next == here {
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

    /// [`Self::split`], moving the winding to its side when the plane does not cross it (no
    /// copy: brush splits send most sides whole to one part).
    #[must_use]
    pub fn split_owned(self, plane: &Plane) -> (Option<Winding>, Option<Winding>) {
        match self.classify(plane) {
            Side::Front | Side::On => (Some(self), None),
            Side::Back => (None, Some(self)),
            Side::Spanning => self.split(plane),
        }
    }

    /// Keep the part in front of the plane (points within the epsilon are kept); the winding is
    /// moved, not copied, when the plane leaves it whole.
    #[must_use]
    pub fn clip_front(self, plane: &Plane) -> Option<Winding> {
        match self.classify(plane) {
            Side::Front | Side::On => Some(self),
            Side::Back => None,
            Side::Spanning => self.split(plane).0,
        }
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
