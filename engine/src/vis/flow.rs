//! Full vis: recursive portal flow with separating-plane clipping.
//!
//! From a source portal `S` (into cluster `B`), walk cluster to cluster. Stepping out of a
//! cluster through portal `T` with the previous portal `P` (the *pass*):
//! 1. `T` must lie partly in front of `S` and `P`; `S` is clipped to the back of `T`;
//! 2. `T` is clipped to the separating planes of `S` and `P` (both ways round): every line
//!    through `S` and `P` stays on `P`'s side of each of them beyond `P`;
//! 3. `S` is clipped the same way by the separators of `T` and `P` (lines run both ways);
//! 4. what is left of `T` becomes the next pass, `T`'s cluster is visible.
//!
//! The walk is pruned by *might*: the clusters the base-vis flood allows from every portal on
//! the path (or, for portals finished in an earlier wave, their full result).

use glam::DVec3;
use rayon::prelude::*;

use super::{BitSet, Graph, FOLLOW_EPSILON, VIS_EPSILON};
use crate::geom::Plane;

/// Number of waves the portals are cut into (see the module docs of [`super`]).
const WAVES: usize = 64;

/// Full vis of every portal: the clusters visible through it. Returns the sets and the number of
/// flow steps taken.
pub(crate) fn full(graph: &Graph, might: &[BitSet], tick: &(dyn Fn() + Sync)) -> (Vec<BitSet>, u64) {
    let n = graph.portals.len();
    let passages = passages(graph, might, tick);
    let mut order: Vec<u32> = (0..n as u32).collect();
    order.sort_by_key(|&p| (might[p as usize].count(), p));
    let mut done: Vec<Option<BitSet>> = vec![None; n];
    let mut steps = 0u64;
    let wave = n.div_ceil(WAVES).max(1);
    for chunk in order.chunks(wave) {
        let ctx = Ctx { graph, might, done: &done, passages: &passages };
        let results: Vec<(BitSet, u64)> = chunk
            .par_iter()
            .map_init(Walker::default, |w, &p| {
                let r = w.portal(&ctx, p);
                tick();
                r
            })
            .collect();
        for (&p, (vis, s)) in chunk.iter().zip(results) {
            done[p as usize] = Some(vis);
            steps += s;
        }
    }
    (done.into_iter().map(|v| v.unwrap_or_else(|| BitSet::new(graph.clusters))).collect(), steps)
}

/// For every pair of consecutive portals `p` (into a cluster) and `q` (out of it): the clusters
/// a line through both can reach, found by flooding from `q` through every portal that meets
/// the region beyond `q` bounded by their separating planes (Quake 3's "passages"). A line
/// through `p` and `q` crosses only portals in that region, so the set bounds any flow that
/// steps through `p` then `q`: the flow intersects its *might* with it at every step.
pub(crate) struct Passages {
    /// Pair `(p, k-th portal leaving p.to)` is `sets[start[p] + k]`.
    start: Vec<u32>,
    sets: Vec<BitSet>,
}

impl Passages {
    fn get(&self, p: u32, k: usize) -> &BitSet {
        &self.sets[self.start[p as usize] as usize + k]
    }
}

fn passages(graph: &Graph, might: &[BitSet], tick: &(dyn Fn() + Sync)) -> Passages {
    let mut start = Vec::with_capacity(graph.portals.len());
    let mut total = 0u32;
    for p in &graph.portals {
        start.push(total);
        total += graph.leaving[p.to as usize].len() as u32;
    }
    let sets: Vec<Vec<BitSet>> = (0..graph.portals.len())
        .into_par_iter()
        .map_init(
            || (Vec::new(), Vec::new(), Vec::new(), Vec::new()),
            |(planes, w, tmp, stack): &mut (Vec<Plane>, Vec<DVec3>, Vec<DVec3>, Vec<u32>), p| {
                let pp = &graph.portals[p];
                let out: Vec<BitSet> = graph.leaving[pp.to as usize]
                    .iter()
                    .map(|&q| {
                        let qp = &graph.portals[q as usize];
                        let mut seen = BitSet::new(graph.clusters);
                        if !super::may_follow(pp, qp) {
                            return seen;
                        }
                        planes.clear();
                        planes.push(pp.plane);
                        planes.push(qp.plane);
                        separators(&pp.points, &qp.points, true, planes);
                        separators(&qp.points, &pp.points, false, planes);
                        let allowed = &might[q as usize];
                        seen.insert(qp.to as usize);
                        stack.clear();
                        stack.push(qp.to);
                        while let Some(c) = stack.pop() {
                            for &r in &graph.leaving[c as usize] {
                                let rp = &graph.portals[r as usize];
                                let to = rp.to as usize;
                                if seen.contains(to) || !allowed.contains(to) {
                                    continue;
                                }
                                w.clear();
                                w.extend_from_slice(&rp.points);
                                if clip_planes(planes, rp.centre, rp.radius, w, tmp) {
                                    seen.insert(to);
                                    stack.push(rp.to);
                                }
                            }
                        }
                        seen
                    })
                    .collect();
                tick();
                out
            },
        )
        .collect();
    Passages { start, sets: sets.into_iter().flatten().collect() }
}

/// What every flow reads.
struct Ctx<'a> {
    graph: &'a Graph,
    might: &'a [BitSet],
    done: &'a [Option<BitSet>],
    passages: &'a Passages,
}

#[derive(Default)]
struct Frame {
    might: Option<BitSet>,
    source: Vec<DVec3>,
    pass: Vec<DVec3>,
    pass_plane: Option<Plane>,
    /// The portal the flow entered this frame's cluster through.
    prev: u32,
    /// The separating planes of `source` and `pass` (kept side in front), computed on first use
    /// and shared by every target leaving this frame's cluster. The source a target sees is this
    /// frame's source clipped behind the target: a subset, so these planes bound it too.
    seps: Vec<Plane>,
    seps_ready: bool,
}

/// Whether step 3 (clipping the source by the separators of target and pass) runs.
const SHRINK_SOURCE: bool = false;

/// One thread's scratch: a frame per recursion depth, reused.
#[derive(Default)]
struct Walker {
    frames: Vec<Frame>,
    tmp: Vec<DVec3>,
    target: Vec<DVec3>,
    steps: u64,
}

impl Walker {
    fn portal(&mut self, ctx: &Ctx, p: u32) -> (BitSet, u64) {
        self.steps = 0;
        let src = &ctx.graph.portals[p as usize];
        let mut vis = BitSet::new(ctx.graph.clusters);
        if self.frames.is_empty() {
            self.frames.push(Frame::default());
        }
        let f = &mut self.frames[0];
        f.might = Some(ctx.might[p as usize].clone());
        f.source.clear();
        f.source.extend_from_slice(&src.points);
        f.pass.clear();
        f.pass_plane = None;
        f.prev = p;
        f.seps_ready = false;
        self.flow(ctx, src.plane, src.to, 0, &mut vis);
        (vis, self.steps)
    }

    fn flow(&mut self, ctx: &Ctx, source_plane: Plane, cluster: u32, depth: usize, vis: &mut BitSet) {
        let graph = ctx.graph;
        self.steps += 1;
        vis.insert(cluster as usize);
        if self.frames.len() <= depth + 1 {
            self.frames.push(Frame::default());
        }
        for (k, &q) in graph.leaving[cluster as usize].iter().enumerate() {
            let qp = &graph.portals[q as usize];
            let (cur, next) = self.frames.split_at_mut(depth + 1);
            let cur = &mut cur[depth];
            let cur_might = cur.might.as_ref().expect("frame might");
            if !cur_might.contains(qp.to as usize) {
                continue;
            }
            // Cheap rejections first: the target wholly behind the source.
            if source_plane.distance(qp.centre) < -qp.radius {
                continue;
            }
            // What could be seen beyond q at best.
            let q_might = ctx.done[q as usize].as_ref().unwrap_or(&ctx.might[q as usize]);
            let passage = ctx.passages.get(cur.prev, k);
            if !passage.contains(qp.to as usize) {
                continue;
            }
            let nf = &mut next[0];
            let nm = nf.might.get_or_insert_with(|| BitSet::new(graph.clusters));
            nm.assign_and3(cur_might, q_might, passage);
            if vis.contains(qp.to as usize) && !nm.has_outside(vis) {
                continue;
            }
            // The target must be partly in front of the source (and of the pass).
            let ds = source_plane.distance(qp.centre);
            if ds > qp.radius {
                // Wholly in front: nothing to clip.
                self.target.clear();
                self.target.extend_from_slice(&qp.points);
            } else if !qp.points.iter().any(|&x| source_plane.distance(x) > FOLLOW_EPSILON)
                || !clip_front(&qp.points, &source_plane, &mut self.target)
            {
                continue;
            }
            let Some(pass_plane) = cur.pass_plane else {
                // Leaving the source's own cluster: the target is the first pass.
                nf.source.clear();
                nf.source.extend_from_slice(&cur.source);
                nf.pass.clear();
                nf.pass.extend_from_slice(&self.target);
                nf.pass_plane = Some(qp.plane);
                nf.prev = q;
                nf.seps_ready = false;
                self.flow(ctx, source_plane, qp.to, depth + 1, vis);
                continue;
            };
            if pass_plane.distance(qp.centre) <= qp.radius
                && (!self.target.iter().any(|&x| pass_plane.distance(x) > FOLLOW_EPSILON)
                    || !clip_in_place(&mut self.target, &pass_plane, &mut self.tmp))
            {
                continue;
            }
            // The source must be partly behind the target.
            let back = qp.plane.flipped();
            if !cur.source.iter().any(|&x| back.distance(x) > FOLLOW_EPSILON) {
                continue;
            }
            if !clip_front(&cur.source, &back, &mut nf.source) {
                continue;
            }
            if !cur.seps_ready {
                cur.seps.clear();
                separators(&cur.source, &cur.pass, true, &mut cur.seps);
                separators(&cur.pass, &cur.source, false, &mut cur.seps);
                cur.seps_ready = true;
            }
            if !clip_planes(&cur.seps, qp.centre, qp.radius, &mut self.target, &mut self.tmp) {
                continue;
            }
            let target = std::mem::take(&mut self.target);
            if SHRINK_SOURCE {
                // Lines run both ways: the source keeps only what can see the target through the pass.
                let ok = clip_separators(&target, &cur.pass, true, &mut nf.source, &mut self.tmp)
                    && clip_separators(&cur.pass, &target, false, &mut nf.source, &mut self.tmp);
                if !ok {
                    self.target = target;
                    continue;
                }
            }
            nf.pass.clear();
            nf.pass.extend_from_slice(&target);
            self.target = target;
            nf.pass_plane = Some(qp.plane);
            nf.prev = q;
            nf.seps_ready = false;
            self.flow(ctx, source_plane, qp.to, depth + 1, vis);
        }
    }
}

/// `out` = the part of `input` in front of `plane`, keeping points up to [`VIS_EPSILON`] behind.
/// False if less than a polygon is left.
fn clip_front(input: &[DVec3], plane: &Plane, out: &mut Vec<DVec3>) -> bool {
    out.clear();
    let n = input.len();
    let dist = |i: usize| plane.distance(input[i]) + VIS_EPSILON;
    let mut prev = dist(n - 1);
    let mut all_in = true;
    for i in 0..n {
        let j = if i == 0 { n - 1 } else { i - 1 };
        let di = dist(i);
        if (prev >= 0.0) != (di >= 0.0) {
            let t = prev / (prev - di);
            out.push(input[j] + (input[i] - input[j]) * t);
        }
        if di >= 0.0 {
            out.push(input[i]);
        } else {
            all_in = false;
        }
        prev = di;
    }
    if all_in {
        out.clear();
        out.extend_from_slice(input);
    }
    out.len() >= 3
}

/// Clip `w` in place (through `tmp`).
fn clip_in_place(w: &mut Vec<DVec3>, plane: &Plane, tmp: &mut Vec<DVec3>) -> bool {
    let ok = clip_front(w, plane, tmp);
    std::mem::swap(w, tmp);
    ok
}

/// Clip `w` (inside the sphere `centre`, `radius`) to the front of every plane.
fn clip_planes(planes: &[Plane], centre: DVec3, radius: f64, w: &mut Vec<DVec3>, tmp: &mut Vec<DVec3>) -> bool {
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
fn separators(edges: &[DVec3], verts: &[DVec3], keep_verts_side: bool, out: &mut Vec<Plane>) {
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
/// and `verts` in front, if it separates them.
#[inline]
fn separator(edges: &[DVec3], verts: &[DVec3], a: DVec3, e: DVec3, v: DVec3) -> Option<Plane> {
    let nrm = e.cross(v - a);
    let len = nrm.length();
    if len < 1e-9 * (1.0 + e.length_squared()) {
        return None;
    }
    let mut nrm = nrm / len;
    let mut d = nrm.dot(a);
    let side = edges.iter().map(|&x| nrm.dot(x) - d).find(|s| s.abs() > FOLLOW_EPSILON)?;
    if side > 0.0 {
        nrm = -nrm;
        d = -d;
    }
    let mut any_front = false;
    for &x in verts {
        let s = nrm.dot(x) - d;
        if s < -FOLLOW_EPSILON {
            return None;
        }
        any_front |= s > FOLLOW_EPSILON;
    }
    any_front.then(|| Plane::new(nrm, d))
}

/// Clip `target` by the separating planes through an edge of `edges` and a vertex of `verts`
/// (planes with `edges` on one side and `verts` on the other). `keep_verts_side` keeps the side
/// `verts` is on; otherwise the side of `edges`. False if nothing is left.
fn clip_separators(
    edges: &[DVec3],
    verts: &[DVec3],
    keep_verts_side: bool,
    target: &mut Vec<DVec3>,
    tmp: &mut Vec<DVec3>,
) -> bool {
    let n = edges.len();
    for i in 0..n {
        let a = edges[i];
        let e = edges[(i + 1) % n] - a;
        for &v in verts {
            if let Some(pl) = separator(edges, verts, a, e, v) {
                let pl = if keep_verts_side { pl } else { pl.flipped() };
                if !clip_in_place(target, &pl, tmp) {
                    return false;
                }
            }
        }
    }
    true
}
