//! Stage `level`: write the brush BSP into the level (as ericw-tools' `writebsp`): clusters
//! numbered densely over the open leaves, every tree leaf as a level leaf (leaf `i + 1` is tree
//! leaf `i`; leaf 0 stays the spare solid leaf) with its bounds from its portals, the faces
//! grouped by leaf, the portals between open leaves, and the nodes (already in pre-order) with
//! their bounds computed bottom-up. Entry point: [`emit`].

use std::collections::HashMap;

use super::bsp3d::{Tree, TreeChild};
use super::faces3d::NewFace;
use super::portals3d::{PortalSide, Portals};
use super::LevelBuilder;
use crate::compile::brushes::PlaneSet;
use crate::geom::Aabb;
use crate::level::{ChildRef, Contents, FaceKind, Leaf, Node, Portal};

/// The light every brush face gets until the light stage exists.
const BRUSH_FACE_LIGHT: u8 = 200;

/// What [`emit`] wrote.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct EmitStats {
    pub(crate) clusters: usize,
    pub(crate) faces: usize,
    /// Faces dropped because welding left them fewer than three vertices.
    pub(crate) faces_degenerate: usize,
    pub(crate) portals: usize,
}

/// Write `tree` (with each leaf's final `contents`), its `portals` and `faces` into `lb`.
pub(crate) fn emit(
    tree: &Tree,
    portals: &Portals,
    mut faces: Vec<NewFace>,
    contents: &[Contents],
    planes: &PlaneSet,
    lb: &mut LevelBuilder,
) -> EmitStats {
    let mut stats = EmitStats::default();
    // Clusters numbered densely over the open leaves, in tree order (the PVS rows are bit sets).
    let mut cluster_ids: HashMap<u32, u32> = HashMap::new();
    let dense: Vec<u32> = tree
        .leaves
        .iter()
        .zip(contents)
        .map(|(l, c)| {
            if c.is_open() {
                let next = cluster_ids.len() as u32;
                *cluster_ids.entry(l.cluster).or_insert(next)
            } else {
                u32::MAX
            }
        })
        .collect();
    stats.clusters = cluster_ids.len();
    for i in 0..tree.leaves.len() {
        let mut bounds = Aabb::EMPTY;
        if contents[i].is_open() {
            for &pid in &portals.leaf_portals[i] {
                for &p in &portals.portals[pid as usize].winding.points {
                    bounds.extend(p);
                }
            }
        }
        lb.leaves.push(Leaf { contents: contents[i], bounds, cluster: dense[i], ..Leaf::solid() });
    }
    emit_faces(&mut faces, lb, &mut stats);
    emit_portals(portals, contents, lb, &mut stats);
    emit_nodes(tree, planes, lb);
    stats
}

/// Faces grouped by leaf, welded to shared vertices (repeats dropped).
fn emit_faces(faces: &mut [NewFace], lb: &mut LevelBuilder, stats: &mut EmitStats) {
    faces.sort_by_key(|f| f.leaf);
    let mut k = 0;
    while k < faces.len() {
        let leaf = faces[k].leaf;
        let first = lb.faces.len() as u32;
        while k < faces.len() && faces[k].leaf == leaf {
            let f = &faces[k];
            let verts: Vec<u32> = f.winding.points.iter().map(|&p| lb.vertex3(p)).collect();
            let mut dedup: Vec<u32> = Vec::with_capacity(verts.len());
            for v in verts {
                if dedup.last() != Some(&v) {
                    dedup.push(v);
                }
            }
            while dedup.len() > 1 && dedup.first() == dedup.last() {
                dedup.pop();
            }
            if dedup.len() >= 3 {
                let plane = lb.plane(f.plane);
                lb.push_face(plane, &dedup, f.material, BRUSH_FACE_LIGHT, FaceKind::Brush, leaf + 1);
                stats.faces += 1;
            } else {
                stats.faces_degenerate += 1;
            }
            k += 1;
        }
        let l = &mut lb.leaves[leaf as usize + 1];
        l.first_face = first;
        l.face_count = lb.faces.len() as u32 - first;
    }
}

/// The portals between open leaves, and each leaf's list of them.
fn emit_portals(portals: &Portals, contents: &[Contents], lb: &mut LevelBuilder, stats: &mut EmitStats) {
    for p in &portals.portals {
        let [PortalSide::Leaf(a), PortalSide::Leaf(b)] = p.sides else { continue };
        if !contents[a as usize].is_open() || !contents[b as usize].is_open() {
            continue;
        }
        let verts: Vec<u32> = p.winding.points.iter().map(|&q| lb.vertex3(q)).collect();
        let plane = lb.plane(p.plane);
        let first = lb.portal_vertices.len() as u32;
        lb.portal_vertices.extend_from_slice(&verts);
        lb.portals.push(Portal {
            leaves: [a + 1, b + 1],
            plane,
            first_vertex: first,
            vertex_count: verts.len() as u32,
        });
        stats.portals += 1;
    }
    super::builder::list_leaf_portals(&lb.portals, &mut lb.leaves, &mut lb.leaf_portals);
}

/// The level child of a tree child (leaves shift by one past the spare solid leaf).
#[must_use]
pub(crate) fn level_child(c: TreeChild) -> ChildRef {
    match c {
        TreeChild::Node(n) => ChildRef::node(n),
        TreeChild::Leaf(l) => ChildRef::leaf(l + 1),
    }
}

/// Nodes: the tree is already in pre-order; bounds bottom-up.
fn emit_nodes(tree: &Tree, planes: &PlaneSet, lb: &mut LevelBuilder) {
    for n in &tree.nodes {
        let plane = lb.plane(*planes.get(n.plane));
        lb.nodes.push(Node { plane, children: n.children.map(level_child), bounds: Aabb::EMPTY });
    }
    for i in (0..lb.nodes.len()).rev() {
        let mut b = Aabb::EMPTY;
        for c in lb.nodes[i].children {
            b = b.union(&if c.is_leaf() {
                lb.leaves[c.index() as usize].bounds
            } else {
                lb.nodes[c.index() as usize].bounds
            });
        }
        lb.nodes[i].bounds = b;
    }
    lb.root = level_child(tree.root);
}
