//! Stage: collision brushes, with the axial and edge bevel planes that make box sweeps exact at
//! edges and corners. The trace in [`crate::collide`] reads both kinds the same way.
//! - 2D maps ([`build_2d`]): solid space is tiled exactly by the convex regions of the solid
//!   leaves, so each solid leaf's region (the world box split down the tree) becomes a brush.
//! - Brush maps ([`build_3d`]): the map's own solid, sky and clip brushes, each listed in every
//!   leaf it reaches.

use std::time::Instant;

use glam::DVec3;

use super::brushes::{Brush as MapBrush, PlaneSet};
use super::bsp3d::{Tree, TreeChild};
use super::LevelBuilder;
use crate::geom::{Aabb, Plane, Side, Winding, PLANE_EPSILON};
use crate::level::{Brush, ChildRef, Contents};
use crate::source::map3d::BrushContents;

#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct CollisionStats {
    pub(crate) brushes: usize,
    pub(crate) planes: usize,
    pub(crate) bevels: usize,
    pub(crate) time_ms: f64,
}

/// A convex polytope as its faces: each plane's normal points out of the polytope.
#[derive(Clone, Debug, Default)]
pub(crate) struct Polytope {
    pub(crate) faces: Vec<(Plane, Winding)>,
}

impl Polytope {
    /// The box `b` as a polytope.
    #[must_use]
    pub(crate) fn from_box(b: &Aabb) -> Polytope {
        let mut faces = Vec::with_capacity(6);
        for axis in 0..3 {
            for (sign, d) in [(1.0, b.max[axis]), (-1.0, -b.min[axis])] {
                let mut n = DVec3::ZERO;
                n[axis] = sign;
                faces.push(Plane::new(n, d));
            }
        }
        let mut p = Polytope { faces: Vec::new() };
        let extent = b.size().max_element() * 2.0 + 1.0;
        for plane in &faces {
            if let Some(w) = face_winding(plane, &faces, extent, b.center()) {
                p.faces.push((*plane, w));
            }
        }
        p
    }

    #[must_use]
    pub(crate) fn is_empty(&self) -> bool {
        self.faces.len() < 4
    }

    #[must_use]
    pub(crate) fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for (_, w) in &self.faces {
            for &p in &w.points {
                b.extend(p);
            }
        }
        b
    }

    /// The parts in front of and behind `plane` (either may be empty).
    #[must_use]
    pub(crate) fn split(&self, plane: &Plane) -> (Polytope, Polytope) {
        let (mut any_front, mut any_back) = (false, false);
        for (_, w) in &self.faces {
            match w.classify(plane) {
                Side::Front => any_front = true,
                Side::Back => any_back = true,
                Side::Spanning => {
                    any_front = true;
                    any_back = true;
                }
                Side::On => {}
            }
        }
        if !any_back {
            return (self.clone(), Polytope::default());
        }
        if !any_front {
            return (Polytope::default(), self.clone());
        }
        let (mut front, mut back) = (Polytope::default(), Polytope::default());
        for (p, w) in &self.faces {
            let (f, b) = w.split(plane);
            if let Some(f) = f {
                front.faces.push((*p, f));
            }
            if let Some(b) = b {
                back.faces.push((*p, b));
            }
        }
        // The cap on the splitting plane: its base winding clipped to inside every face.
        let bounds = self.bounds();
        let extent = bounds.size().max_element() * 2.0 + 1.0;
        let planes: Vec<Plane> = self.faces.iter().map(|(p, _)| *p).collect();
        if let Some(cap) = face_winding(plane, &planes, extent, bounds.center()) {
            front.faces.push((plane.flipped(), cap.reversed()));
            back.faces.push((*plane, cap));
        }
        (front, back)
    }
}

/// The face a polytope bounded by `planes` has on `plane`: a large square on it, clipped to the
/// inside (back side) of every other plane.
pub(crate) fn face_winding(plane: &Plane, planes: &[Plane], extent: f64, centre: DVec3) -> Option<Winding> {
    // Centre the base square near the polytope so that its size stays reasonable.
    let mut w = Winding::base_for_plane(plane, extent);
    let offset = centre - plane.normal * plane.distance(centre) - plane.normal * plane.dist;
    for p in &mut w.points {
        *p += offset;
    }
    for other in planes {
        if (other.normal - plane.normal).length() < 1e-12 && (other.dist - plane.dist).abs() < PLANE_EPSILON {
            continue;
        }
        w = w.clip_front(&other.flipped())?;
    }
    (w.area() > PLANE_EPSILON).then_some(w)
}

/// The planes of a brush for polytope `poly`: its faces plus axial and edge bevels.
#[must_use]
pub(crate) fn brush_planes(poly: &Polytope) -> (Vec<Plane>, usize) {
    let mut planes: Vec<Plane> = poly.faces.iter().map(|(p, _)| *p).collect();
    let has = |planes: &[Plane], n: DVec3, d: f64| {
        planes.iter().any(|p| (p.normal - n).length() < 1e-9 && (p.dist - d).abs() < PLANE_EPSILON)
    };
    let faces = planes.len();
    let b = poly.bounds();
    for axis in 0..3 {
        for (sign, d) in [(1.0, b.max[axis]), (-1.0, -b.min[axis])] {
            let mut n = DVec3::ZERO;
            n[axis] = sign;
            if !planes.iter().any(|p| (p.normal - n).length() < 1e-9) {
                planes.push(Plane::new(n, d));
            }
        }
    }
    // Edge bevels: planes through an edge, perpendicular to an axis, with the whole brush behind.
    let verts: Vec<DVec3> = poly.faces.iter().flat_map(|(_, w)| w.points.iter().copied()).collect();
    for (_, w) in &poly.faces {
        let n = w.points.len();
        for i in 0..n {
            let (a, c) = (w.points[i], w.points[(i + 1) % n]);
            let Some(e) = (c - a).try_normalize() else { continue };
            for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
                for s in [1.0, -1.0] {
                    let Some(normal) = e.cross(axis * s).try_normalize() else { continue };
                    let d = normal.dot(a);
                    if has(&planes, normal, d) {
                        continue;
                    }
                    if verts.iter().all(|v| normal.dot(*v) - d <= PLANE_EPSILON * 4.0) {
                        planes.push(Plane::new(normal, d));
                    }
                }
            }
        }
    }
    let bevels = planes.len() - faces;
    (planes, bevels)
}

/// Give every solid leaf of the tree a brush: its region, split down from the world box.
pub(crate) fn build_2d(lb: &mut LevelBuilder) -> CollisionStats {
    let t0 = Instant::now();
    let mut stats = CollisionStats::default();
    let mut world = Aabb::EMPTY;
    for l in &lb.leaves {
        if l.contents.is_open() {
            world = world.union(&l.bounds);
        }
    }
    if world.is_empty() {
        return stats;
    }
    let world = world.expanded(64.0);
    let mut stack: Vec<(ChildRef, Polytope)> = vec![(lb.root, Polytope::from_box(&world))];
    let mut leaf_brush: Vec<Option<u32>> = vec![None; lb.leaves.len()];
    while let Some((child, poly)) = stack.pop() {
        if poly.is_empty() {
            continue;
        }
        if child.is_leaf() {
            let li = child.index() as usize;
            if lb.leaves[li].contents.is_open() || leaf_brush[li].is_some() {
                continue;
            }
            let (planes, bevels) = brush_planes(&poly);
            let first = lb.brush_planes.len() as u32;
            lb.brush_planes.extend_from_slice(&planes);
            let bi = lb.brushes.len() as u32;
            lb.brushes.push(Brush {
                first_plane: first,
                plane_count: planes.len() as u32,
                contents: Contents::Solid,
                bounds: poly.bounds(),
            });
            leaf_brush[li] = Some(bi);
            stats.bevels += bevels;
            continue;
        }
        let node = lb.nodes[child.index() as usize];
        let plane = lb.planes[node.plane as usize];
        let (front, back) = poly.split(&plane);
        stack.push((node.children[1], back));
        stack.push((node.children[0], front));
    }
    // Leaf → brush lists, in leaf order.
    for (li, b) in leaf_brush.iter().enumerate() {
        let leaf = &mut lb.leaves[li];
        leaf.first_brush = lb.leaf_brushes.len() as u32;
        leaf.brush_count = u32::from(b.is_some());
        if let Some(b) = b {
            lb.leaf_brushes.push(*b);
        }
    }
    stats.brushes = lb.brushes.len();
    stats.planes = lb.brush_planes.len();
    stats.time_ms = t0.elapsed().as_secs_f64() * 1e3;
    stats
}

/// Brush maps: the map's own brushes that stop movement (solid, sky, clip; liquids do not),
/// with bevels, each listed in every leaf of the tree it reaches.
pub(crate) fn build_3d(brushes: &[MapBrush], planes: &PlaneSet, tree: &Tree, lb: &mut LevelBuilder) -> CollisionStats {
    let mut stats = CollisionStats::default();
    let mut leaf_lists: Vec<Vec<u32>> = vec![Vec::new(); lb.leaves.len()];
    for b in brushes {
        if b.contents.is_liquid() {
            continue;
        }
        let poly = Polytope { faces: b.sides.iter().map(|s| (*planes.get(s.plane), s.winding.clone())).collect() };
        let (bp, bevels) = brush_planes(&poly);
        stats.bevels += bevels;
        let id = lb.brushes.len() as u32;
        let first = lb.brush_planes.len() as u32;
        lb.brush_planes.extend_from_slice(&bp);
        let contents = match b.contents {
            BrushContents::Clip => Contents::Clip,
            BrushContents::Sky => Contents::Sky,
            _ => Contents::Solid,
        };
        lb.brushes.push(Brush { first_plane: first, plane_count: bp.len() as u32, contents, bounds: b.bounds });
        let mut stack = vec![tree.root];
        while let Some(child) = stack.pop() {
            match child {
                TreeChild::Leaf(l) => leaf_lists[l as usize + 1].push(id),
                TreeChild::Node(n) => {
                    let node = &tree.nodes[n as usize];
                    match b.side_of(planes.get(node.plane)) {
                        Side::Front | Side::On => stack.push(node.children[0]),
                        Side::Back => stack.push(node.children[1]),
                        Side::Spanning => {
                            stack.push(node.children[0]);
                            stack.push(node.children[1]);
                        }
                    }
                }
            }
        }
    }
    for (i, list) in leaf_lists.into_iter().enumerate() {
        let l = &mut lb.leaves[i];
        l.first_brush = lb.leaf_brushes.len() as u32;
        l.brush_count = list.len() as u32;
        lb.leaf_brushes.extend(list);
    }
    stats.brushes = lb.brushes.len();
    stats.planes = lb.brush_planes.len();
    stats
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitting_a_box_gives_two_boxes_with_caps() {
        let b = Aabb::new(DVec3::ZERO, DVec3::new(10.0, 20.0, 30.0));
        let p = Polytope::from_box(&b);
        assert_eq!(p.faces.len(), 6);
        let (f, k) = p.split(&Plane::new(DVec3::X, 4.0));
        assert_eq!(f.faces.len(), 6);
        assert_eq!(k.faces.len(), 6);
        assert!((f.bounds().min.x - 4.0).abs() < 1e-9 && (k.bounds().max.x - 4.0).abs() < 1e-9);
        let (planes, bevels) = brush_planes(&f);
        assert_eq!(planes.len(), 6, "a box needs no bevels");
        assert_eq!(bevels, 0);
    }

    #[test]
    fn a_wedge_gets_bevels() {
        let b = Aabb::new(DVec3::ZERO, DVec3::splat(10.0));
        let p = Polytope::from_box(&b);
        let diag = Plane::from_point_normal(DVec3::new(5.0, 5.0, 0.0), DVec3::new(1.0, 1.0, 0.0)).unwrap();
        let (_, wedge) = p.split(&diag);
        let (planes, bevels) = brush_planes(&wedge);
        assert!(bevels > 0, "the wedge's bounding planes are bevels");
        assert!(planes.len() >= 5);
    }
}
