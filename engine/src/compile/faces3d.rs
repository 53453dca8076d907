//! Stage: faces from portals. Wherever an open leaf (empty or liquid) touches a closed one
//! (solid, sky, or outside), the portal between them is a face on the open side, carrying the
//! material of the brush side lying on it — the watertight skin of the map, with every hidden
//! face (inside other brushes, against outside) gone by construction. Liquid surfaces are faces
//! on both sides (seen from the air and from within). `skip` sides make no face. Entry point:
//! [`make_faces`].

use std::time::Instant;

use super::brushes::Brush;
use super::bsp3d::Tree;
use super::portals3d::{PortalSide, Portals};
use crate::geom::{Plane, Winding};
use crate::level::Contents;

/// A face to add to the level: in `leaf` (tree index), facing into it.
pub(crate) struct NewFace {
    pub(crate) leaf: u32,
    pub(crate) plane: Plane,
    pub(crate) winding: Winding,
    pub(crate) material: u32,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct FaceStats {
    pub(crate) faces: usize,
    pub(crate) skipped: usize,
    pub(crate) time_ms: f64,
}

/// Open leaves rank by how much they hide: 0 empty, 1 water, 2 slime, 3 lava; closed leaves are `None`.
fn open_rank(c: Contents) -> Option<u8> {
    match c {
        Contents::Empty => Some(0),
        Contents::Water => Some(1),
        Contents::Slime => Some(2),
        Contents::Lava => Some(3),
        _ => None,
    }
}

/// The material and visibility of the brush side on plane `want` (pointing out of the brush)
/// among the brushes `list` (in map order), preferring a brush whose bounds hold `at` (the
/// portal's centre): a solid leaf of the rebuilt tree may hold several brushes with sides on one
/// plane (two rooms' ceilings), and the face takes the side it lies on. Where two brushes' sides
/// both hold it, the later brush's side gives the face, as in qbsp's clipping order (a face
/// exactly on a plane stays inside unless a later brush overdraws it).
fn side_material(brushes: &[Brush], list: &[u32], want: u32, at: glam::DVec3) -> Option<(u32, bool)> {
    let side = |b: u32| {
        brushes[b as usize].sides.iter().find(|s| s.original && s.plane == want).map(|s| (s.material, s.visible))
    };
    list.iter()
        .rev()
        .filter(|&&b| brushes[b as usize].bounds.expanded(0.01).contains(at))
        .find_map(|&b| side(b))
        .or_else(|| list.iter().rev().find_map(|&b| side(b)))
}

/// The brush sides that border open space: `(brush, plane)` for every brush side lying on a
/// portal between an open leaf and a more closed one (skip sides included: they still bound the
/// open space), and the sides of sky brushes against the void.
#[must_use]
pub(crate) fn exposed_sides(
    tree: &Tree,
    portals: &Portals,
    brushes: &[Brush],
    contents: &[Contents],
) -> std::collections::HashSet<(u32, u32)> {
    let mut out = std::collections::HashSet::new();
    let mut mark = |list: &[u32], want: u32| {
        for &b in list {
            if brushes[b as usize].sides.iter().any(|s| s.original && s.plane == want) {
                out.insert((b, want));
            }
        }
    };
    // Filled by the outside flood: solid with no brush in it.
    let is_void = |l: u32| contents[l as usize] == Contents::Solid && tree.leaves[l as usize].brushes.is_empty();
    for p in &portals.portals {
        let [PortalSide::Leaf(a), PortalSide::Leaf(b)] = p.sides else { continue };
        if p.plane_id == u32::MAX {
            continue;
        }
        for (k, (x, y)) in [(a, b), (b, a)].into_iter().enumerate() {
            let into_x = if k == 0 { p.plane_id } else { p.plane_id ^ 1 };
            // A sky brush's side against the void bounds the sky too: kept for the rebuild, so
            // that the void beyond the sky stays solid (as qbsp: only a sky brush's inside is sky).
            if contents[x as usize] == Contents::Sky && is_void(y) {
                mark(&tree.leaves[x as usize].brushes, into_x ^ 1);
                continue;
            }
            let Some(rx) = open_rank(contents[x as usize]) else { continue };
            match open_rank(contents[y as usize]) {
                None => mark(&tree.leaves[y as usize].brushes, into_x),
                Some(ry) if ry > rx => mark(&tree.leaves[y as usize].brushes, into_x),
                Some(ry) if ry < rx => mark(&tree.leaves[x as usize].brushes, into_x ^ 1),
                Some(_) => {}
            }
        }
    }
    out
}

/// Faces of every portal between an open leaf and a more closed one. `contents[l]` is each tree
/// leaf's contents after the outside fill.
#[must_use]
pub(crate) fn make_faces(
    tree: &Tree,
    portals: &Portals,
    brushes: &[Brush],
    contents: &[Contents],
) -> (Vec<NewFace>, FaceStats) {
    let t0 = Instant::now();
    let mut out = Vec::new();
    let mut stats = FaceStats::default();
    for p in &portals.portals {
        let [PortalSide::Leaf(a), PortalSide::Leaf(b)] = p.sides else { continue };
        if p.plane_id == u32::MAX {
            continue;
        }
        for (k, (x, y)) in [(a, b), (b, a)].into_iter().enumerate() {
            let (cx, cy) = (contents[x as usize], contents[y as usize]);
            let Some(rx) = open_rank(cx) else { continue };
            // The plane facing into x; the side of a brush in y seen from x points the same way.
            let into_x = if k == 0 { p.plane_id } else { p.plane_id ^ 1 };
            let at = p.winding.center();
            let found = match open_rank(cy) {
                None => side_material(brushes, &tree.leaves[y as usize].brushes, into_x, at),
                Some(ry) if ry > rx => side_material(brushes, &tree.leaves[y as usize].brushes, into_x, at),
                // From inside a liquid, its surface: the liquid brush's own side, which points out
                // of x into y.
                Some(ry) if ry < rx => side_material(brushes, &tree.leaves[x as usize].brushes, into_x ^ 1, at),
                Some(_) => continue,
            };
            let (material, visible) = match found {
                Some(m) => m,
                None => {
                    // No side lies on the portal (a rounding sliver): take any side of the brush.
                    let list = if open_rank(cy).is_none_or(|ry| ry > rx) {
                        &tree.leaves[y as usize].brushes
                    } else {
                        &tree.leaves[x as usize].brushes
                    };
                    match list.first().and_then(|&bi| brushes[bi as usize].sides.iter().find(|s| s.visible)) {
                        Some(s) => (s.material, true),
                        None => continue,
                    }
                }
            };
            if !visible {
                stats.skipped += 1;
                continue;
            }
            let (plane, winding) =
                if k == 0 { (p.plane, p.winding.clone()) } else { (p.plane.flipped(), p.winding.reversed()) };
            out.push(NewFace { leaf: x, plane, winding, material });
        }
    }
    stats.faces = out.len();
    stats.time_ms = t0.elapsed().as_secs_f64() * 1e3;
    (out, stats)
}
