//! A Quake BSP's clip hulls, kept with a level read from one (see [`crate::collide::hull`] for
//! the traces through them): for the world and every solid brush model, three trees of planes
//! whose leaves are contents — hull 0 for points, hull 1 for the player's 32×32×56 box, hull 2
//! for a 64×64×88 one.

use glam::DVec3;

use crate::bspfile::ClipNode;
use crate::geom::{Aabb, Plane};

/// The world's or a brush model's three hulls.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HullModel {
    /// Head of hulls 0, 1 and 2: a node, or contents when the hull is one leaf.
    pub heads: [i32; 3],
    /// Where the model is placed (its entity's `origin`); the hulls are in its own frame.
    pub origin: DVec3,
    /// Its bounds where it is placed (a sweep that cannot reach them skips the model).
    pub bounds: Aabb,
}

/// Every hull of a BSP (the world first, then each solid brush model).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ClipHulls {
    pub planes: Vec<Plane>,
    /// The file's clip nodes, then hull 0's nodes (children: a node, or Quake's contents codes,
    /// `bspfile::contents`).
    pub nodes: Vec<ClipNode>,
    pub models: Vec<HullModel>,
}

impl ClipHulls {
    /// The contents at `p` (in the model's own frame) of the hull whose head is `head`.
    #[must_use]
    pub fn contents(&self, head: i32, p: DVec3) -> i32 {
        let mut num = head;
        while num >= 0 {
            let node = &self.nodes[num as usize];
            num = node.children[usize::from(self.planes[node.plane as usize].distance(p) < 0.0)];
        }
        num
    }
}
