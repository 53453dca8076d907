//! Stage: portals — the polygons where leaves touch, for every leaf of the tree. Top-down: the
//! world box's six sides are the first portals (between the tree and *outside*); each node's
//! plane, clipped to its region by the portals already around it, becomes a portal between its
//! children, and the portals around the node are split between them. Entry point: [`make_portals`].

use std::time::Instant;

use super::brushes::{centred_base, PlaneSet};
use super::bsp3d::{Tree, TreeChild};
use crate::geom::{Aabb, Plane, Winding, PLANE_EPSILON};

/// One side of a portal: a tree node, a leaf, or the outside.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum PortalSide {
    Node(u32),
    Leaf(u32),
    Outside,
}

impl From<TreeChild> for PortalSide {
    fn from(c: TreeChild) -> PortalSide {
        match c {
            TreeChild::Node(n) => PortalSide::Node(n),
            TreeChild::Leaf(l) => PortalSide::Leaf(l),
        }
    }
}

/// A portal: `sides[0]` is in front of `plane`, `sides[1]` behind.
#[derive(Clone, Debug)]
pub(crate) struct TreePortal {
    pub(crate) plane: Plane,
    /// The node plane it lies on (`u32::MAX` for the world box's sides).
    pub(crate) plane_id: u32,
    pub(crate) winding: Winding,
    pub(crate) sides: [PortalSide; 2],
}

pub(crate) struct Portals {
    pub(crate) portals: Vec<TreePortal>,
    /// Portal ids touching each leaf.
    pub(crate) leaf_portals: Vec<Vec<u32>>,
    /// The world box the head portals bound (the brushes' bounds with a margin).
    pub(crate) world: Aabb,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct PortalStats {
    pub(crate) portals: usize,
    pub(crate) time_ms: f64,
}

struct Work<'a> {
    tree: &'a Tree,
    planes: &'a PlaneSet,
    portals: Vec<Option<TreePortal>>,
    node_portals: Vec<Vec<u32>>,
    leaf_portals: Vec<Vec<u32>>,
}

impl Work<'_> {
    fn list(&mut self, e: PortalSide) -> Option<&mut Vec<u32>> {
        match e {
            PortalSide::Node(n) => Some(&mut self.node_portals[n as usize]),
            PortalSide::Leaf(l) => Some(&mut self.leaf_portals[l as usize]),
            PortalSide::Outside => None,
        }
    }

    fn add(&mut self, p: TreePortal) -> u32 {
        let id = self.portals.len() as u32;
        for e in p.sides {
            if let Some(l) = self.list(e) {
                l.push(id);
            }
        }
        self.portals.push(Some(p));
        id
    }

    fn remove(&mut self, id: u32) -> TreePortal {
        let p = self.portals[id as usize].take().expect("live portal");
        for e in p.sides {
            if let Some(l) = self.list(e) {
                l.retain(|&x| x != id);
            }
        }
        p
    }

    fn walk(&mut self, child: TreeChild, region_extent: f64) {
        let TreeChild::Node(n) = child else { return };
        let node = self.tree.nodes[n as usize];
        let plane = *self.planes.get(node.plane);
        let me = PortalSide::Node(n);
        // The node's own portal: its plane clipped by the portals around it.
        let around = self.node_portals[n as usize].clone();
        let centre = self.region_centre(&around);
        let mut w = Some(centred_base(&plane, region_extent, centre));
        for &pid in &around {
            let Some(ww) = w else { break };
            let p = self.portals[pid as usize].as_ref().expect("live");
            // Keep the part on this node's side of that portal.
            let keep = if p.sides[0] == me { p.plane } else { p.plane.flipped() };
            w = ww.clip_front(&keep);
        }
        let [front, back] = node.children.map(PortalSide::from);
        // Split the surrounding portals between the children.
        for pid in around {
            let p = self.remove(pid);
            let at = usize::from(p.sides[1] == me);
            let (f, b) = p.winding.split(&plane);
            let put = |w: Winding, child: PortalSide| {
                let mut q = p.clone();
                q.winding = w;
                q.sides[at] = child;
                q
            };
            match (f, b) {
                (Some(f), Some(b)) => {
                    if f.area() > PLANE_EPSILON {
                        self.add(put(f, front));
                    }
                    if b.area() > PLANE_EPSILON {
                        self.add(put(b, back));
                    }
                }
                (Some(f), None) => {
                    self.add(put(f, front));
                }
                (None, Some(b)) => {
                    self.add(put(b, back));
                }
                (None, None) => {}
            }
        }
        if let Some(w) = w.filter(|w| w.area() > PLANE_EPSILON) {
            self.add(TreePortal { plane, plane_id: node.plane, winding: w, sides: [front, back] });
        }
        self.walk(node.children[0], region_extent);
        self.walk(node.children[1], region_extent);
    }

    fn region_centre(&self, around: &[u32]) -> glam::DVec3 {
        let mut b = Aabb::EMPTY;
        for &pid in around {
            if let Some(p) = &self.portals[pid as usize] {
                for &q in &p.winding.points {
                    b.extend(q);
                }
            }
        }
        if b.is_empty() {
            self.tree.bounds.center()
        } else {
            b.center()
        }
    }
}

/// Portals of every leaf, and the world box.
#[must_use]
pub(crate) fn make_portals(tree: &Tree, planes: &PlaneSet) -> (Portals, PortalStats) {
    let t0 = Instant::now();
    let world = tree.bounds.expanded(64.0);
    let mut w = Work {
        tree,
        planes,
        portals: Vec::new(),
        node_portals: vec![Vec::new(); tree.nodes.len()],
        leaf_portals: vec![Vec::new(); tree.leaves.len()],
    };
    let root: PortalSide = tree.root.into();
    let extent = world.size().max_element() * 2.0;
    // Head portals: the six sides of the world box, facing in.
    for axis in 0..3 {
        for (sign, d) in [(1.0, -world.min[axis]), (-1.0, world.max[axis])] {
            let mut n = glam::DVec3::ZERO;
            n[axis] = sign;
            let plane = Plane::new(n, -d);
            let mut win = Some(centred_base(&plane, extent, world.center()));
            for a2 in 0..3 {
                if a2 == axis {
                    continue;
                }
                for (s2, d2) in [(1.0, world.min[a2]), (-1.0, -world.max[a2])] {
                    let mut n2 = glam::DVec3::ZERO;
                    n2[a2] = s2;
                    if let Some(x) = win {
                        win = x.clip_front(&Plane::new(n2, d2));
                    }
                }
            }
            if let Some(win) = win {
                // Front (inside the box) is the tree; behind is outside.
                w.add(TreePortal { plane, plane_id: u32::MAX, winding: win, sides: [root, PortalSide::Outside] });
            }
        }
    }
    w.walk(tree.root, extent);
    let mut portals = Vec::new();
    let mut leaf_portals = vec![Vec::new(); tree.leaves.len()];
    for p in w.portals.into_iter().flatten() {
        let id = portals.len() as u32;
        for e in p.sides {
            if let PortalSide::Leaf(l) = e {
                leaf_portals[l as usize].push(id);
            }
        }
        portals.push(p);
    }
    let stats = PortalStats { portals: portals.len(), time_ms: t0.elapsed().as_secs_f64() * 1e3 };
    (Portals { portals, leaf_portals, world }, stats)
}
