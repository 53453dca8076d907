//! Questions asked of a level's tree: which leaf holds a point, which leaves a box touches,
//! which leaves a ray passes and which face it meets first. The renderer's reference, the PVS
//! checks and the compiler all ask them, so they live with the level, below all of them.

use glam::DVec3;

use super::{ChildRef, Face, Level};

/// A ray query: the segment `origin + t·dir`, `t` in `[t_min, t_max]`, of which hits whose
/// distance along `forward` is below `near` are ignored (the renderer's near plane; pass
/// `f64::NEG_INFINITY` for none).
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub origin: DVec3,
    pub dir: DVec3,
    pub t_min: f64,
    pub t_max: f64,
    pub forward: DVec3,
    pub near: f64,
}

impl Ray {
    /// The segment from `origin` along `dir` up to `t_max`, no near plane.
    #[must_use]
    pub fn segment(origin: DVec3, dir: DVec3, t_max: f64) -> Self {
        Self { origin, dir, t_min: 0.0, t_max, forward: dir, near: f64::NEG_INFINITY }
    }
}

/// The stack a ray descent reuses between calls: a subtree, the segment's range in it, and
/// whether the segment only grazes it (comes within rounding distance of it).
pub type RayStack = Vec<(ChildRef, f64, f64, bool)>;

impl Level {
    /// One step of a ray's walk down the tree: push the children of `node` that the segment
    /// `origin + t·dir`, `t` in `[t0, t1]`, crosses, the nearer last (so it is popped first).
    pub fn push_ray_children(
        &self,
        node: u32,
        origin: DVec3,
        dir: DVec3,
        t0: f64,
        t1: f64,
        stack: &mut Vec<(ChildRef, f64, f64)>,
    ) {
        let node = &self.nodes[node as usize];
        let plane = &self.planes[node.plane as usize];
        let s = plane.distance(origin);
        let dn = plane.normal.dot(dir);
        let (d0, d1) = (s + dn * t0, s + dn * t1);
        let [front, back] = node.children;
        if d0 >= 0.0 && d1 >= 0.0 {
            stack.push((front, t0, t1));
        } else if d0 < 0.0 && d1 < 0.0 {
            stack.push((back, t0, t1));
        } else {
            let tm = (-s / dn).clamp(t0, t1);
            let (near, far) = if d0 >= 0.0 { (front, back) } else { (back, front) };
            stack.push((far, tm, t1));
            stack.push((near, t0, tm));
        }
    }

    /// The leaf containing a point (points on a plane go to its front).
    #[must_use]
    pub fn point_leaf(&self, p: DVec3) -> u32 {
        let mut c = self.root;
        while !c.is_leaf() {
            let n = &self.nodes[c.index() as usize];
            let d = self.planes[n.plane as usize].distance(p);
            c = n.children[usize::from(d < 0.0)];
        }
        c.index()
    }

    /// The open leaves a box touches (descending the tree on the side or sides it lies on).
    #[must_use]
    pub fn box_leaves(&self, b: &crate::geom::Aabb) -> Vec<u32> {
        let mut out = Vec::new();
        let mut stack = vec![self.root];
        while let Some(c) = stack.pop() {
            if c.is_leaf() {
                if self.leaves[c.index() as usize].contents.is_open() {
                    out.push(c.index());
                }
                continue;
            }
            let n = &self.nodes[c.index() as usize];
            let pl = &self.planes[n.plane as usize];
            // The box's corners farthest along and against the normal.
            let pick = |toward: bool| {
                DVec3::new(
                    if (pl.normal.x >= 0.0) == toward { b.max.x } else { b.min.x },
                    if (pl.normal.y >= 0.0) == toward { b.max.y } else { b.min.y },
                    if (pl.normal.z >= 0.0) == toward { b.max.z } else { b.min.z },
                )
            };
            if pl.distance(pick(true)) >= 0.0 {
                stack.push(n.children[0]);
            }
            if pl.distance(pick(false)) < 0.0 {
                stack.push(n.children[1]);
            }
        }
        out
    }

    /// The first face hit along `origin + t·dir` for `t` in `[t_min, t_max]`, front faces only,
    /// ignoring hits whose distance along `forward` is below `near`. Returns `(face, t)`.
    ///
    /// Watertight: the descent also enters a node's other side wherever the segment passes
    /// within a rounding tolerance of its plane, so a sliver leaf thinner than the arithmetic's
    /// noise (two brushes' nearly equal planes) still offers its faces; the nearest hit over all
    /// leaves entered wins, and only a solid leaf the segment truly enters ends the search.
    /// Every candidate is a real ray–face intersection (the edge test is exact at shared edges,
    /// see `ray_in_face`), so visiting more leaves can only find what a thinner descent missed.
    #[must_use]
    pub fn first_hit(&self, ray: &Ray, stack: &mut RayStack) -> Option<(u32, f64)> {
        let level = self;
        let Ray { origin, dir, t_min, t_max, forward, near } = *ray;
        stack.clear();
        stack.push((level.root, t_min, t_max, false));
        let axial = dir.dot(forward);
        let mut best: Option<(u32, f64)> = None;
        // The segment ends where it truly enters solid (or where the best hit lies).
        let mut stop = t_max;
        while let Some((c, t0, t1, grazing)) = stack.pop() {
            if t0 > stop + 1e-9 * (1.0 + stop.abs()) {
                continue;
            }
            if !c.is_leaf() {
                level.push_ray_children_tolerant(c.index(), origin, dir, (t0, t1, grazing), stack);
                continue;
            }
            let leaf = &level.leaves[c.index() as usize];
            if c.index() == 0 || !leaf.contents.is_open() {
                if !grazing {
                    stop = stop.min(t0);
                }
                continue;
            }
            let tol = 1e-9 * (1.0 + t1.abs());
            for fi in leaf.first_face..leaf.first_face + leaf.face_count {
                let face = &level.faces[fi as usize];
                let plane = &level.planes[face.plane as usize];
                let dn = plane.normal.dot(dir);
                if dn >= 0.0 {
                    continue;
                }
                let t = (plane.dist - plane.normal.dot(origin)) / dn;
                if t < t0 - tol || t > t1 + tol || t * axial < near {
                    continue;
                }
                if best.is_some_and(|b| b.1 <= t) {
                    continue;
                }
                if ray_in_face(level, face, origin, dir) {
                    best = Some((fi, t));
                }
            }
            if let Some((_, t)) = best {
                stop = stop.min(t);
            }
        }
        best.filter(|&(_, t)| t <= stop + 1e-9 * (1.0 + stop.abs()))
    }

    /// `push_ray_children` with a tolerance: a side the segment only comes within rounding
    /// distance of is pushed too, marked grazing (its solid leaves do not stop the ray); at a
    /// crossing each half also gets the other's first or last stretch of that length, grazing,
    /// so only the true entry into a side can end the ray.
    /// Everything below a grazing subtree is grazing.
    fn push_ray_children_tolerant(
        &self,
        node: u32,
        origin: DVec3,
        dir: DVec3,
        (t0, t1, grazing): (f64, f64, bool),
        stack: &mut RayStack,
    ) {
        let node = &self.nodes[node as usize];
        let plane = &self.planes[node.plane as usize];
        let eps = 1e-9 * (1.0 + plane.dist.abs() + plane.normal.dot(origin).abs());
        let s = plane.distance(origin);
        let dn = plane.normal.dot(dir);
        let (d0, d1) = (s + dn * t0, s + dn * t1);
        let [front, back] = node.children;
        if d0 >= 0.0 && d1 >= 0.0 {
            if d0.min(d1) < eps {
                stack.push((back, t0, t1, true));
            }
            stack.push((front, t0, t1, grazing));
        } else if d0 < 0.0 && d1 < 0.0 {
            if d0.max(d1) > -eps {
                stack.push((front, t0, t1, true));
            }
            stack.push((back, t0, t1, grazing));
        } else {
            let tm = (-s / dn).clamp(t0, t1);
            let slack = eps / dn.abs();
            let (near, far) = if d0 >= 0.0 { (front, back) } else { (back, front) };
            stack.push((far, tm, t1, grazing));
            if slack > 0.0 {
                stack.push((far, (tm - slack).max(t0), tm, true));
            }
            if slack > 0.0 {
                stack.push((near, tm, (tm + slack).min(t1), true));
            }
            stack.push((near, t0, tm, grazing));
        }
    }

    /// Does the segment from `a` to `b` stay in open leaves (no solid, sky or clip leaf on the
    /// way)? The light stage's shadow test.
    pub fn segment_open(&self, a: DVec3, b: DVec3, stack: &mut Vec<(ChildRef, f64, f64)>) -> bool {
        stack.clear();
        stack.push((self.root, 0.0, 1.0));
        let dir = b - a;
        while let Some((c, t0, t1)) = stack.pop() {
            if c.is_leaf() {
                if c.index() == 0 || !self.leaves[c.index() as usize].contents.is_open() {
                    return false;
                }
                continue;
            }
            self.push_ray_children(c.index(), a, dir, t0, t1, stack);
        }
        true
    }

    /// The open leaves a ray from `origin` along `dir` passes through, in order, up to `t_max` or
    /// the first solid leaf. Leaves are pushed to `out` (cleared first).
    pub fn leaves_along(&self, origin: DVec3, dir: DVec3, t_max: f64, out: &mut Vec<u32>) {
        let level = self;
        out.clear();
        let mut stack: Vec<(ChildRef, f64, f64)> = vec![(level.root, 0.0, t_max)];
        while let Some((c, t0, t1)) = stack.pop() {
            if c.is_leaf() {
                if !level.leaves[c.index() as usize].contents.is_open() {
                    return;
                }
                out.push(c.index());
                continue;
            }
            level.push_ray_children(c.index(), origin, dir, t0, t1, &mut stack);
        }
    }
}

/// True if the ray from `origin` along `dir` meets the convex face (front side) inside or on its
/// boundary. Each edge `a→b` is tested by the sign of `((a−o)×(b−o))·dir`, which does not depend
/// on where the ray meets the plane: the neighbour across a shared edge computes the same three
/// products with `a` and `b` swapped, and IEEE arithmetic negates a cross product exactly under
/// that swap, so a ray is inside at least one of the two faces (both on a tie). Testing the hit
/// point instead, computed on each face's own plane, let rays through convex edges.
fn ray_in_face(level: &Level, face: &Face, origin: DVec3, dir: DVec3) -> bool {
    let verts = &level.face_vertices[face.first_vertex as usize..(face.first_vertex + face.vertex_count) as usize];
    let Some(&last) = verts.last() else { return false };
    let mut a = level.vertices[last as usize] - origin;
    for &vi in verts {
        let b = level.vertices[vi as usize] - origin;
        if a.cross(b).dot(dir) > 0.0 {
            return false;
        }
        a = b;
    }
    true
}
