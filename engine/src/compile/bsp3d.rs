//! Stage: the brush BSP. Space is split by planes of the brushes' own sides until no side is
//! left untested; every leaf is then either empty or entirely inside the brushes listed in it
//! (which is how overlapping brushes are resolved: no separate CSG pass is needed). Partitions
//! are chosen by `splits·8 + |front − back|`, axial planes preferred; structural sides come first,
//! and a structural region with nothing left to split becomes a *cluster* (the unit the PVS
//! works in), then detail sides split it further. Entry point: [`build_tree`].
//!
//! The tree is built twice (as Quake 2's qbsp does). The first build uses every side; its
//! portals find the outside and the sides that border open space (*exposed* sides). The second
//! build partitions by exposed sides only: hidden sides (against the void, or buried in other
//! brushes) no longer cut open space into slivers, so there are far fewer leaves and portals
//! for vis to walk. It stays exact: in a region no untested exposed side crosses, no boundary
//! between open space and a brush can lie inside (such a boundary lies on an exposed side), so
//! the region is all open or all closed.

use std::time::Instant;

use super::brushes::{Brush, PlaneSet};
use crate::geom::{Aabb, Side, PLANE_EPSILON};
use crate::level::Contents;
use crate::source::map3d::BrushContents;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum TreeChild {
    Node(u32),
    Leaf(u32),
}

#[derive(Clone, Copy, Debug)]
pub(crate) struct TreeNode {
    pub(crate) plane: u32,
    /// `[front, back]`.
    pub(crate) children: [TreeChild; 2],
}

#[derive(Clone, Debug)]
pub(crate) struct TreeLeaf {
    pub(crate) contents: Contents,
    /// The map brushes filling this leaf.
    pub(crate) brushes: Vec<u32>,
    pub(crate) cluster: u32,
    /// Filled by a sealing solid or sky brush (a leak cannot pass).
    pub(crate) sealing: bool,
}

pub(crate) struct Tree {
    pub(crate) nodes: Vec<TreeNode>,
    pub(crate) leaves: Vec<TreeLeaf>,
    pub(crate) root: TreeChild,
    pub(crate) clusters: u32,
    pub(crate) bounds: Aabb,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct BspStats {
    pub(crate) nodes: usize,
    pub(crate) leaves: usize,
    pub(crate) clusters: usize,
    pub(crate) brush_splits: usize,
    pub(crate) depth_max: usize,
    pub(crate) depth_avg: f64,
    pub(crate) time_ms: f64,
}

/// Contents priority: what fills a leaf that several brushes overlap.
fn rank(c: BrushContents) -> u8 {
    match c {
        BrushContents::Solid => 5,
        BrushContents::Sky => 4,
        BrushContents::Lava => 3,
        BrushContents::Slime => 2,
        BrushContents::Water => 1,
        BrushContents::Clip => 0,
    }
}

fn leaf_contents(c: Option<BrushContents>) -> Contents {
    match c {
        None | Some(BrushContents::Clip) => Contents::Empty,
        Some(BrushContents::Solid) => Contents::Solid,
        Some(BrushContents::Sky) => Contents::Sky,
        Some(BrushContents::Water) => Contents::Water,
        Some(BrushContents::Slime) => Contents::Slime,
        Some(BrushContents::Lava) => Contents::Lava,
    }
}

struct Builder<'a> {
    planes: &'a PlaneSet,
    nodes: Vec<TreeNode>,
    leaves: Vec<TreeLeaf>,
    clusters: u32,
    splits: usize,
}

impl Builder<'_> {
    /// The best partition among the untested sides (structural brushes only if `structural`).
    fn choose(&self, brushes: &[Brush], structural: bool) -> Option<u32> {
        let n = brushes.len();
        let mut cands: Vec<u32> = Vec::new();
        for b in brushes {
            if structural && b.detail {
                continue;
            }
            for s in &b.sides {
                if !s.tested && s.exposed {
                    cands.push(s.plane & !1);
                }
            }
        }
        if cands.is_empty() {
            return None;
        }
        cands.sort_unstable();
        cands.dedup();
        // Sorted extents per axis, for axial candidates.
        let mut mins: [Vec<f64>; 3] = Default::default();
        let mut maxs: [Vec<f64>; 3] = Default::default();
        for axis in 0..3 {
            mins[axis] = brushes.iter().map(|b| b.bounds.min[axis]).collect();
            maxs[axis] = brushes.iter().map(|b| b.bounds.max[axis]).collect();
            mins[axis].sort_unstable_by(f64::total_cmp);
            maxs[axis].sort_unstable_by(f64::total_cmp);
        }
        let mut best: Option<(f64, u32)> = None;
        let mut diagonal = Vec::new();
        for &id in &cands {
            let p = self.planes.get(id);
            if !p.is_axial() {
                diagonal.push(id);
                continue;
            }
            let axis = p.major_axis();
            let v = p.dist * p.normal[axis];
            let below = maxs[axis].partition_point(|&m| m - v <= PLANE_EPSILON);
            let above = n - mins[axis].partition_point(|&m| m - v < -PLANE_EPSILON);
            let splits = n.saturating_sub(below + above);
            let (f, b) = (above + splits, below + splits);
            if f == splits && b == splits && splits == 0 {
                continue;
            }
            let cost = splits as f64 * 8.0 + (f as f64 - b as f64).abs();
            if best.is_none_or(|x| cost < x.0) {
                best = Some((cost, id));
            }
        }
        if best.is_none() || diagonal.len() < 32 {
            // Diagonal planes: classify every brush (sampled on large sets); they pay a premium.
            let step = diagonal.len().div_ceil(32).max(1);
            for &id in diagonal.iter().step_by(step) {
                let p = self.planes.get(id);
                let (mut f, mut b, mut s) = (0usize, 0usize, 0usize);
                for br in brushes {
                    match br.side_of(p) {
                        Side::Front | Side::On => f += 1,
                        Side::Back => b += 1,
                        Side::Spanning => {
                            s += 1;
                            f += 1;
                            b += 1;
                        }
                    }
                }
                let cost = s as f64 * 8.0 + (f as f64 - b as f64).abs() + n as f64 * 0.5 + 16.0;
                if best.is_none_or(|x| cost < x.0) {
                    best = Some((cost, id));
                }
            }
        }
        // Fall back to any untested side (its brushes are on one side: it only marks them tested).
        best.map(|b| b.1).or(Some(cands[0]))
    }

    fn build(&mut self, brushes: Vec<Brush>, cluster: Option<u32>) -> TreeChild {
        let (cluster, structural) = match cluster {
            Some(c) => (c, false),
            None => match self.choose(&brushes, true) {
                Some(_) => (u32::MAX, true),
                None => {
                    let c = self.clusters;
                    self.clusters += 1;
                    (c, false)
                }
            },
        };
        let Some(id) = self.choose(&brushes, structural) else {
            return self.leaf(&brushes, cluster);
        };
        let plane = *self.planes.get(id);
        let mut front = Vec::with_capacity(brushes.len() / 2 + 1);
        let mut back = Vec::with_capacity(brushes.len() / 2 + 1);
        for b in brushes {
            match b.side_of(&plane) {
                Side::Front | Side::On => front.push(b),
                Side::Back => back.push(b),
                Side::Spanning => {
                    self.splits += 1;
                    let (f, k) = b.split(self.planes, id);
                    if let Some(f) = f {
                        front.push(f);
                    }
                    if let Some(k) = k {
                        back.push(k);
                    }
                }
            }
        }
        for list in [&mut front, &mut back] {
            for b in list.iter_mut() {
                for s in &mut b.sides {
                    if s.plane & !1 == id & !1 {
                        s.tested = true;
                    }
                }
            }
        }
        let idx = self.nodes.len() as u32;
        self.nodes.push(TreeNode { plane: id, children: [TreeChild::Leaf(0); 2] });
        let next = if structural { None } else { Some(cluster) };
        let f = self.build(front, next);
        let b = self.build(back, next);
        self.nodes[idx as usize].children = [f, b];
        TreeChild::Node(idx)
    }

    fn leaf(&mut self, brushes: &[Brush], cluster: u32) -> TreeChild {
        let mut top: Option<BrushContents> = None;
        let mut sealing = false;
        let mut list: Vec<u32> = Vec::new();
        for b in brushes {
            if top.is_none_or(|t| rank(b.contents) > rank(t)) {
                top = Some(b.contents);
            }
            sealing |= b.seals && matches!(b.contents, BrushContents::Solid | BrushContents::Sky);
            list.push(b.original);
        }
        list.sort_unstable();
        list.dedup();
        let idx = self.leaves.len() as u32;
        self.leaves.push(TreeLeaf { contents: leaf_contents(top), brushes: list, cluster, sealing });
        TreeChild::Leaf(idx)
    }
}

/// Build the tree of the visual brushes (clip brushes are for collision only).
#[must_use]
pub(crate) fn build_tree(brushes: &[Brush], planes: &PlaneSet) -> (Tree, BspStats) {
    let t0 = Instant::now();
    let visual: Vec<Brush> = brushes.iter().filter(|b| b.contents != BrushContents::Clip).cloned().collect();
    let mut bounds = Aabb::EMPTY;
    for b in &visual {
        bounds = bounds.union(&b.bounds);
    }
    let mut bld = Builder { planes, nodes: Vec::new(), leaves: Vec::new(), clusters: 0, splits: 0 };
    let root = bld.build(visual, None);
    let tree = Tree { nodes: bld.nodes, leaves: bld.leaves, root, clusters: bld.clusters, bounds };
    let (depth_max, depth_avg) = tree.depth();
    let stats = BspStats {
        nodes: tree.nodes.len(),
        leaves: tree.leaves.len(),
        clusters: tree.clusters as usize,
        brush_splits: bld.splits,
        depth_max,
        depth_avg,
        time_ms: t0.elapsed().as_secs_f64() * 1e3,
    };
    (tree, stats)
}

impl Tree {
    /// (max, average) depth of the leaves.
    #[must_use]
    pub(crate) fn depth(&self) -> (usize, f64) {
        let mut stack = vec![(self.root, 0usize)];
        let (mut max, mut sum, mut n) = (0, 0, 0);
        while let Some((c, d)) = stack.pop() {
            match c {
                TreeChild::Leaf(_) => {
                    max = max.max(d);
                    sum += d;
                    n += 1;
                }
                TreeChild::Node(i) => {
                    for ch in self.nodes[i as usize].children {
                        stack.push((ch, d + 1));
                    }
                }
            }
        }
        (max, if n == 0 { 0.0 } else { sum as f64 / f64::from(n) })
    }

    /// The leaf containing a point; a point on a plane is on its back side (inside the brush
    /// whose side it is), as id's qbsp places entities.
    #[must_use]
    pub(crate) fn point_leaf(&self, planes: &PlaneSet, p: glam::DVec3) -> u32 {
        self.point_leaf_on_plane(planes, p, true)
    }

    /// [`Self::point_leaf`] with a point on a plane sent to its back (`back`) or front side.
    #[must_use]
    pub(crate) fn point_leaf_on_plane(&self, planes: &PlaneSet, p: glam::DVec3, back: bool) -> u32 {
        let mut c = self.root;
        loop {
            match c {
                TreeChild::Leaf(l) => return l,
                TreeChild::Node(i) => {
                    let n = &self.nodes[i as usize];
                    let d = planes.get(n.plane).distance(p);
                    c = n.children[usize::from(d < 0.0 || (back && d == 0.0))];
                }
            }
        }
    }
}
