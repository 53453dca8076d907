//! The 3D flow's polygon geometry: clipping a winding to a plane (or to the front of several),
//! and the separating planes of two windings (the planes that bound every line through both).
//! Every clip keeps what lies within [`VIS_EPSILON`] of the kept side.

use glam::DVec3;

use super::{FOLLOW_EPSILON, VIS_EPSILON};
use crate::geom::Plane;

/// Whether box `b` lies wholly behind `plane` (by more than the vis epsilon).
#[inline]
pub(super) fn behind(b: &crate::geom::Aabb, plane: &Plane) -> bool {
    let n = plane.normal;
    let far = DVec3::new(
        if n.x >= 0.0 { b.max.x } else { b.min.x },
        if n.y >= 0.0 { b.max.y } else { b.min.y },
        if n.z >= 0.0 { b.max.z } else { b.min.z },
    );
    plane.distance(far) < -VIS_EPSILON
}

/// What [`clip`] left of a polygon.
pub(super) enum Clipped {
    /// Less than a polygon (or, when asked, nothing more than [`FOLLOW_EPSILON`] in front).
    Gone,
    /// All of it (`out` untouched).
    Whole,
    /// A part, in `out`.
    Cut,
}

/// Polygons up to this many points keep their distances on the stack.
const STACK_POINTS: usize = 32;

/// The part of `input` in front of `plane`, keeping points up to [`VIS_EPSILON`] behind; with
/// `ahead`, [`Clipped::Gone`] unless some point lies more than [`FOLLOW_EPSILON`] in front. Each
/// point's distance is computed once, and a polygon wholly kept is not copied.
#[inline]
pub(super) fn clip(input: &[DVec3], plane: &Plane, ahead: bool, out: &mut Vec<DVec3>) -> Clipped {
    let n = input.len();
    let mut stack = [0.0f64; STACK_POINTS];
    let mut heap = Vec::new();
    let d: &mut [f64] = if n <= STACK_POINTS {
        &mut stack[..n]
    } else {
        heap.resize(n, 0.0);
        &mut heap
    };
    let (mut any_ahead, mut all_in) = (false, true);
    for (dk, &x) in d.iter_mut().zip(input) {
        let raw = plane.distance(x);
        any_ahead |= raw > FOLLOW_EPSILON;
        *dk = raw + VIS_EPSILON;
        all_in &= *dk >= 0.0;
    }
    if (ahead && !any_ahead) || n < 3 {
        return Clipped::Gone;
    }
    if all_in {
        return Clipped::Whole;
    }
    out.clear();
    let mut prev = d[n - 1];
    for i in 0..n {
        let j = if i == 0 { n - 1 } else { i - 1 };
        let di = d[i];
        if (prev >= 0.0) != (di >= 0.0) {
            let t = prev / (prev - di);
            out.push(input[j] + (input[i] - input[j]) * t);
        }
        if di >= 0.0 {
            out.push(input[i]);
        }
        prev = di;
    }
    if out.len() >= 3 {
        Clipped::Cut
    } else {
        Clipped::Gone
    }
}

/// Clip `w` in place (through `tmp`): false if less than a polygon is left.
pub(super) fn clip_in_place(w: &mut Vec<DVec3>, plane: &Plane, tmp: &mut Vec<DVec3>) -> bool {
    match clip(w, plane, false, tmp) {
        Clipped::Gone => false,
        Clipped::Whole => true,
        Clipped::Cut => {
            std::mem::swap(w, tmp);
            true
        }
    }
}

/// Clip `w` (inside the sphere `centre`, `radius`) to the front of every plane.
pub(super) fn clip_planes(
    planes: &[Plane],
    centre: DVec3,
    radius: f64,
    w: &mut Vec<DVec3>,
    tmp: &mut Vec<DVec3>,
) -> bool {
    for pl in planes {
        let d = pl.distance(centre);
        if d >= radius {
            continue;
        }
        if d < -radius - VIS_EPSILON {
            return false;
        }
        if !clip_in_place(w, pl, tmp) {
            return false;
        }
    }
    true
}

/// The separating planes through an edge of `edges` and a vertex of `verts`, oriented so the
/// kept side (`verts`' side if `keep_verts_side`, else `edges'`) is in front.
pub(super) fn separators(edges: &[DVec3], verts: &[DVec3], keep_verts_side: bool, out: &mut Vec<Plane>) {
    let n = edges.len();
    for i in 0..n {
        let a = edges[i];
        let e = edges[(i + 1) % n] - a;
        // Through one edge of a convex polygon at most one plane separates it from another
        // convex polygon (unless vertices of `verts` are coplanar with it: then any is as good).
        for &v in verts {
            if let Some(pl) = separator(edges, verts, a, e, v) {
                out.push(if keep_verts_side { pl } else { pl.flipped() });
                break;
            }
        }
    }
}

/// The plane through edge `a`, `a + e` of `edges` and vertex `v` of `verts`, with `edges` behind
/// and `verts` in front, if it separates them. The side tests run on the unnormalised normal
/// (scaled epsilon), so the square root is paid only for the plane that is kept.
#[inline]
fn separator(edges: &[DVec3], verts: &[DVec3], a: DVec3, e: DVec3, v: DVec3) -> Option<Plane> {
    let nrm = e.cross(v - a);
    let len2 = nrm.length_squared();
    let floor = 1e-9 * (1.0 + e.length_squared());
    if len2 < floor * floor {
        return None;
    }
    let len = len2.sqrt();
    let eps = FOLLOW_EPSILON * len;
    let side = edges.iter().map(|&x| nrm.dot(x - a)).find(|s| s.abs() > eps)?;
    let sign = if side > 0.0 { -1.0 } else { 1.0 };
    let mut any_front = false;
    for &x in verts {
        let s = sign * nrm.dot(x - a);
        if s < -eps {
            return None;
        }
        any_front |= s > eps;
    }
    any_front.then(|| {
        let n = nrm * (sign / len);
        Plane::new(n, n.dot(a))
    })
}

/// Clip `target` by the separating planes through an edge of `edges` and a vertex of `verts`
/// (planes with `edges` on one side and `verts` on the other). `keep_verts_side` keeps the side
/// `verts` is on; otherwise the side of `edges`. False if nothing is left.
pub(super) fn clip_separators(
    edges: &[DVec3],
    verts: &[DVec3],
    keep_verts_side: bool,
    target: &mut Vec<DVec3>,
    tmp: &mut Vec<DVec3>,
) -> bool {
    let mut planes = Vec::new();
    separators(edges, verts, keep_verts_side, &mut planes);
    planes.iter().all(|pl| clip_in_place(target, pl, tmp))
}
