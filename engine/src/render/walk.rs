//! The one BSP walk every tree method shares (Quake's `R_RecursiveWorldNode`, Doom's
//! `R_RenderBSPNode`): descend from the root, frustum-cull each node's bounds with a plane mask
//! that narrows as boxes fall wholly inside planes, visit the children in the order asked for
//! (the eye's side first, or last), and hand each admitted leaf to the method. The method may
//! stop the walk or prune a subtree (front-to-back's occlusion test).

use super::camera::View;
use super::frame::Frame;
use super::options::FrameStats;
use crate::geom::Aabb;
use crate::level::{ChildRef, Level, Node};

/// All frustum planes still to test.
pub(crate) const ALL_PLANES: u8 = 0b1_1111;

/// Which child of every node is visited first.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Order {
    /// The child on the eye's side first: nearer leaves before farther ones.
    FrontToBack,
    /// The far child first: farther leaves before nearer ones (the BSP painter's order).
    BackToFront,
}

/// What a method does with the walk.
pub(crate) trait LeafVisitor {
    /// Stop the walk now (front-to-back: the screen is full).
    fn done(&self) -> bool {
        false
    }
    /// Skip the subtree of a node whose bounds cannot show (counted by the visitor).
    fn prune(&mut self, _view: &View, _bounds: &Aabb, _stats: &mut FrameStats) -> bool {
        false
    }
    /// Draw admitted leaf `leaf`, its faces still straddling the frustum planes in `mask`.
    fn leaf(&mut self, leaf: usize, mask: u8, stats: &mut FrameStats);
}

/// Walk the level's tree in `order`, frustum-culling when the frame asks for it, visiting every
/// leaf with faces that the frame's filter admits.
pub(crate) fn walk<V: LeafVisitor>(
    frame: &Frame,
    order: Order,
    stack: &mut Vec<(ChildRef, u8)>,
    stats: &mut FrameStats,
    visitor: &mut V,
) {
    let (level, view, filter) = (&frame.scene.level, frame.view, frame.filter);
    stack.clear();
    stack.push((level.root, if frame.options.cull.frustum { ALL_PLANES } else { 0 }));
    while let Some((c, mask)) = stack.pop() {
        if visitor.done() {
            break;
        }
        if c.is_leaf() {
            let li = c.index() as usize;
            let l = &level.leaves[li];
            if l.face_count == 0 || !filter.admits(level, li, stats, u64::from(l.face_count)) {
                continue;
            }
            stats.leaves_visited += 1;
            visitor.leaf(li, mask, stats);
            continue;
        }
        let node = &level.nodes[c.index() as usize];
        let Some((mask, near)) = enter_node(level, view, node, mask, stats) else { continue };
        if visitor.prune(view, &node.bounds, stats) {
            continue;
        }
        // A stack: the child pushed last is walked first.
        let (first, second) = match order {
            Order::FrontToBack => (near, near ^ 1),
            Order::BackToFront => (near ^ 1, near),
        };
        stack.push((node.children[second], mask));
        stack.push((node.children[first], mask));
    }
}

/// Enter a node: count it, frustum-test its bounds (narrowing the plane mask: the subtree of a
/// box wholly inside a plane skips that plane), skip empty ones. `None` if the subtree is culled,
/// else the mask for it and the index of the child on the eye's side.
#[inline]
fn enter_node(level: &Level, view: &View, node: &Node, mask: u8, stats: &mut FrameStats) -> Option<(u8, usize)> {
    stats.nodes_visited += 1;
    let mask = if mask != 0 {
        match view.cull_box(&node.bounds, mask) {
            None => {
                stats.nodes_culled_frustum += 1;
                return None;
            }
            Some(m) => m,
        }
    } else if node.bounds.is_empty() {
        return None;
    } else {
        0
    };
    let behind = level.planes[node.plane as usize].distance(view.origin) < 0.0;
    Some((mask, usize::from(behind)))
}
