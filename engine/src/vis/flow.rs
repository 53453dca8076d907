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

use std::sync::atomic::{AtomicU64, Ordering};

use glam::DVec3;
use rayon::prelude::*;

use super::clip::{behind, clip, clip_planes, clip_separators, separators, Clipped};
use super::waves::{self, Budget, FlowResult, JobResult, Ticks};
use super::{BitSet, Graph, VIS_EPSILON};
use crate::geom::Plane;

/// Full vis of every portal: the clusters visible through it, within `budget`.
pub(crate) fn full(graph: &Graph, might: &[BitSet], budget: Budget, tick: Ticks) -> FlowResult {
    let passages = if super::passages_affordable(graph, might, budget) {
        passages(graph, might, &|p| (tick.done)(waves::passage_weight(might[p].count(), false)))
    } else {
        (tick.done)(might.iter().map(|m| waves::passage_weight(m.count(), false)).sum());
        Passages::none(graph)
    };
    let ctx = Ctx { graph, might, passages: &passages };
    waves::run(might, budget, tick, |w: &mut Walker, done, p, cap, seed| match seed {
        Some(seed) => w.portal_split(&ctx, done, p, cap, seed),
        None => w.portal(&ctx, done, p, cap),
    })
}

/// For every pair of consecutive portals `p` (into a cluster) and `q` (out of it): the clusters
/// a line through both can reach, found by flooding from `q` through every portal that meets
/// the region beyond `q` bounded by their separating planes (Quake 3's "passages"). A line
/// through `p` and `q` crosses only portals in that region, so the set bounds any flow that
/// steps through `p` then `q`: the flow intersects its *might* with it at every step.
/// (The plan flow of [`super::flow2d`] does without: there they cost more than they save.)
struct Passages {
    /// Pair `(p, k-th portal leaving p.to)` is `sets[start[p] + k]`.
    start: Vec<u32>,
    sets: Vec<BitSet>,
}

impl Passages {
    /// No passages (too costly for the budget): every lookup answers "no bound".
    fn none(graph: &Graph) -> Passages {
        Passages { start: Vec::new(), sets: vec![BitSet::full(graph.clusters)] }
    }

    fn get(&self, p: u32, k: usize) -> &BitSet {
        match self.start.get(p as usize) {
            Some(&s) => &self.sets[s as usize + k],
            None => &self.sets[0],
        }
    }
}

fn passages(graph: &Graph, might: &[BitSet], tick: &(dyn Fn(usize) + Sync)) -> Passages {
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
                tick(p);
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

/// Whether step 3 (clipping the source by the separators of target and pass) runs. Off: on id's
/// e1m1 it saves 3 % of the steps at 1.8× the time (lqdm13: a third of the steps, 0.8× the time).
const SHRINK_SOURCE: bool = false;

/// A branch of a split flow: the frame it starts from and the cluster it enters.
struct Task {
    frame: Frame,
    cluster: u32,
}

impl Task {
    /// The whole flow from portal `p`: its source's frame, entering the cluster `p` leads to.
    fn root(ctx: &Ctx, p: u32) -> Task {
        let src = &ctx.graph.portals[p as usize];
        let frame = Frame {
            might: Some(ctx.might[p as usize].clone()),
            source: src.points.clone(),
            prev: p,
            ..Frame::default()
        };
        Task { frame, cluster: src.to }
    }
}

/// How deep below its frame a split flow's first walk goes before it records tasks.
const SPLIT_DEPTH: usize = 3;

/// Steps a task of a split flow takes between looks at the shared count.
const FLUSH_STEPS: u64 = 1024;

/// One thread's scratch: a frame per recursion depth, reused.
#[derive(Default)]
struct Walker<'s> {
    /// The depth at which a split flow's first walk records its frames as tasks (`None`: not
    /// splitting), and the tasks recorded.
    split_at: Option<usize>,
    tasks: Vec<Task>,
    /// A split flow's tasks' steps, summed, and the cap on the sum.
    shared: Option<(&'s AtomicU64, u64)>,
    frames: Vec<Frame>,
    /// Steps this portal may take, and whether it ran out.
    cap: u64,
    capped: bool,
    /// Clusters a frame might still see that the flow has not reached yet.
    unseen: Vec<u32>,
    tmp: Vec<DVec3>,
    target: Vec<DVec3>,
    steps: u64,
    /// The cluster the source portal leaves.
    origin: u32,
}

impl Walker<'_> {
    /// [`Walker::portal`] on both threads, for the put-off jobs' second runs (`seed`: what the
    /// first run reached before it was put off; those clusters are seen, so the flow is pruned by
    /// them from the start). See [`Walker::split`].
    fn portal_split(&mut self, ctx: &Ctx, done: &[Option<BitSet>], p: u32, cap: u64, seed: &BitSet) -> JobResult {
        let src = &ctx.graph.portals[p as usize];
        let root = Task::root(ctx, p);
        let spent = AtomicU64::new(0);
        let mut w = Walker { shared: (cap != u64::MAX).then_some((&spent, cap)), ..Walker::default() };
        let mut out = w.split(ctx, done, src, &root, seed);
        if out.steps > cap {
            // Capped (exactly when the whole split flow would take more than `cap`): it counts as
            // `cap` steps, as a capped walk does, however far its tasks got before they stopped.
            out.capped = true;
        }
        if out.capped {
            out.steps = cap;
        }
        out
    }

    /// The flow from task `t` (`seed` seen already) as tasks run in parallel. A first walk to
    /// [`SPLIT_DEPTH`] records the frames it would go on from; those tasks run in batches of 1,
    /// 2, 4, ... in their walk order, each batch pruned by everything seen before it (a flow is
    /// pruned by what it has seen, so splitting one is worth it only so). Each task is a flow of its
    /// own and the batches are fixed, so the union is conservative and the same whatever the
    /// schedule or thread count; the steps are summed, and with a cap (the shared count) the job
    /// is capped exactly when the sum would pass it.
    fn split(
        &mut self,
        ctx: &Ctx,
        done: &[Option<BitSet>],
        src: &super::VisPortal,
        t: &Task,
        seed: &BitSet,
    ) -> JobResult {
        self.split_at = Some(SPLIT_DEPTH);
        self.tasks.clear();
        let mut out = self.task(ctx, done, src, t, seed, u64::MAX);
        self.split_at = None;
        let tasks = std::mem::take(&mut self.tasks);
        let shared = self.shared;
        let (mut start, mut batch) = (0, 1);
        while start < tasks.len() && !out.capped {
            let end = (start + batch).min(tasks.len());
            let seen = out.vis.clone();
            let results: Vec<JobResult> = tasks[start..end]
                .par_iter()
                .map_init(|| Walker { shared, ..Walker::default() }, |w, t| w.task(ctx, done, src, t, &seen, u64::MAX))
                .collect();
            for r in results {
                out.steps = out.steps.saturating_add(r.steps);
                out.capped |= r.capped;
                out.vis.union_with(&r.vis);
            }
            start = end;
            batch *= 2;
        }
        out
    }

    /// A flow from portal `src` that starts at task `t`'s frame, `seed` seen already, at most `cap` steps.
    fn task(
        &mut self,
        ctx: &Ctx,
        done: &[Option<BitSet>],
        src: &super::VisPortal,
        t: &Task,
        seed: &BitSet,
        cap: u64,
    ) -> JobResult {
        self.steps = 0;
        self.cap = cap;
        self.capped = false;
        self.origin = src.from;
        if self.frames.is_empty() {
            self.frames.push(Frame::default());
        }
        let f = &mut self.frames[0];
        f.might = t.frame.might.clone();
        f.source.clear();
        f.source.extend_from_slice(&t.frame.source);
        f.pass.clear();
        f.pass.extend_from_slice(&t.frame.pass);
        f.pass_plane = t.frame.pass_plane;
        f.prev = t.frame.prev;
        f.seps_ready = false;
        let mut vis = seed.clone();
        self.flow(ctx, done, src.plane, t.cluster, 0, &mut vis);
        JobResult { vis, steps: self.steps, capped: self.capped }
    }

    /// The flow from portal `p`, at most `cap` steps.
    fn portal(&mut self, ctx: &Ctx, done: &[Option<BitSet>], p: u32, cap: u64) -> JobResult {
        let src = &ctx.graph.portals[p as usize];
        self.task(ctx, done, src, &Task::root(ctx, p), &BitSet::new(ctx.graph.clusters), cap)
    }

    fn flow(
        &mut self,
        ctx: &Ctx,
        done: &[Option<BitSet>],
        source_plane: Plane,
        cluster: u32,
        depth: usize,
        vis: &mut BitSet,
    ) {
        let graph = ctx.graph;
        if Some(depth) == self.split_at {
            let f = &self.frames[depth];
            let frame = Frame {
                might: f.might.clone(),
                source: f.source.clone(),
                pass: f.pass.clone(),
                pass_plane: f.pass_plane,
                prev: f.prev,
                ..Frame::default()
            };
            self.tasks.push(Task { frame, cluster });
            return;
        }
        if self.steps >= self.cap {
            self.capped = true;
            return;
        }
        self.steps += 1;
        if self.steps % FLUSH_STEPS == 0 {
            if let Some((spent, cap)) = self.shared {
                // The other tasks' steps count too: stop once the sum passes the cap.
                if spent.fetch_add(FLUSH_STEPS, Ordering::Relaxed) + FLUSH_STEPS > cap {
                    self.cap = self.steps;
                }
            }
        }
        vis.insert(cluster as usize);
        if self.frames.len() <= depth + 1 {
            self.frames.push(Frame::default());
        }
        if !self.beam_may_see_new(ctx, &source_plane, depth, vis) {
            return;
        }
        for (k, &q) in graph.leaving[cluster as usize].iter().enumerate() {
            let qp = &graph.portals[q as usize];
            let (cur, next) = self.frames.split_at_mut(depth + 1);
            let cur = &mut cur[depth];
            let cur_might = cur.might.as_ref().expect("frame might");
            if !cur_might.contains(qp.to as usize) || !super::reverse_sees(done, q, self.origin) {
                continue;
            }
            // Cheap rejections first: the target wholly behind the source.
            if source_plane.distance(qp.centre) < -qp.radius {
                continue;
            }
            // What could be seen beyond q at best.
            let q_might = done[q as usize].as_ref().unwrap_or(&ctx.might[q as usize]);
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
            } else {
                match clip(&qp.points, &source_plane, true, &mut self.target) {
                    Clipped::Gone => continue,
                    Clipped::Whole => {
                        self.target.clear();
                        self.target.extend_from_slice(&qp.points);
                    }
                    Clipped::Cut => {}
                }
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
                self.flow(ctx, done, source_plane, qp.to, depth + 1, vis);
                continue;
            };
            if pass_plane.distance(qp.centre) <= qp.radius {
                match clip(&self.target, &pass_plane, true, &mut self.tmp) {
                    Clipped::Gone => continue,
                    Clipped::Whole => {}
                    Clipped::Cut => std::mem::swap(&mut self.target, &mut self.tmp),
                }
            }
            // The source must be partly behind the target.
            let back = qp.plane.flipped();
            match clip(&cur.source, &back, true, &mut nf.source) {
                Clipped::Gone => continue,
                Clipped::Whole => {
                    nf.source.clear();
                    nf.source.extend_from_slice(&cur.source);
                }
                Clipped::Cut => {}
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
            self.flow(ctx, done, source_plane, qp.to, depth + 1, vis);
        }
    }
}

impl Walker<'_> {
    /// Whether the beam of frame `depth` (the lines through its source and pass) can still reach
    /// a cluster the flow has not seen. Clusters its might holds but whose bounds lie wholly
    /// behind the source's plane, the pass's plane or a separating plane of the two are out of
    /// the beam: they are dropped from the frame's might, and when none is left nothing beyond
    /// this cluster can add to the result, so the walk backs out. (Every line through the source
    /// and the pass stays in front of those planes beyond the pass; see the module docs.) This
    /// is what keeps open maps from exploring every one of the many portal paths that can still
    /// reach the few clusters the loose might admits but no line reaches.
    fn beam_may_see_new(&mut self, ctx: &Ctx, source_plane: &Plane, depth: usize, vis: &BitSet) -> bool {
        let f = &mut self.frames[depth];
        let Some(pass_plane) = f.pass_plane else { return true };
        let Some(might) = f.might.as_mut() else { return true };
        self.unseen.clear();
        might.outside_into(vis, &mut self.unseen);
        if self.unseen.is_empty() {
            // Nothing new is possible, but the clusters it passes may still be needed by no one:
            // back out.
            return false;
        }
        if !f.seps_ready {
            f.seps.clear();
            separators(&f.source, &f.pass, true, &mut f.seps);
            separators(&f.pass, &f.source, false, &mut f.seps);
            f.seps_ready = true;
        }
        let mut any = false;
        let graph = ctx.graph;
        // A portal is out of the beam when it lies wholly behind one of the beam's planes: its
        // bounding sphere, or where the sphere straddles the plane, its points.
        let out_of_beam = |ep: &super::VisPortal| {
            let behind_portal = |pl: &Plane| {
                let d = pl.distance(ep.centre);
                d < -ep.radius - VIS_EPSILON
                    || (d < ep.radius && ep.points.iter().all(|&p| pl.distance(p) < -VIS_EPSILON))
            };
            behind_portal(source_plane) || behind_portal(&pass_plane) || f.seps.iter().any(behind_portal)
        };
        for &c in &self.unseen {
            let b = &graph.bounds[c as usize];
            // A cluster is entered through one of its portals: it is out of the beam when its
            // box is, or when every portal into it is.
            let outside = b.is_empty()
                || behind(b, source_plane)
                || behind(b, &pass_plane)
                || f.seps.iter().any(|pl| behind(b, pl))
                || graph.entering[c as usize].iter().all(|&e| {
                    let ep = &graph.portals[e as usize];
                    out_of_beam(ep)
                });
            if outside {
                might.remove(c as usize);
            } else {
                any = true;
            }
        }
        any
    }
}
