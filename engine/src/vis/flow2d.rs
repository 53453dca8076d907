//! Full vis of a 2D level in the plane. A Doom level is a floor plan: its leaves are prisms and
//! every portal between them is a vertical rectangle, so a line of sight through a chain of
//! portals projects to a line in the plan through the portals' footprints, which are segments.
//! The flow of [`super::flow`] run on those segments is conservative for the 3D level (a 3D line
//! through the portals projects into the 2D beam) and far cheaper: a winding is two points, a
//! separating plane is a line through an endpoint of each segment, and every clip is a cut of
//! an interval. (Heights are not used: a step that closes a portal from floor to ceiling has no
//! portal at all, so the plan already holds it.)
//!
//! Steps, as in 3D, through source `S` → pass `P` → target `T`: `T` is cut to the front of `S`
//! and `P` and to the wedge of lines through `S` and `P`; `S` is cut to the back of `T` and to
//! the wedge of lines through `T` and `P`; a cluster whose bounds lie outside the wedge is
//! dropped from the frame's might, and a frame that can reach nothing new is left.

use glam::DVec2;

use super::waves::{self, Budget, FlowResult, JobResult, Ticks};
use super::{BitSet, Graph, FOLLOW_EPSILON, VIS_EPSILON};

/// A line `n · p = d` in the plan; front is where `n` points.
#[derive(Clone, Copy, Debug)]
struct Line {
    n: DVec2,
    d: f64,
}

impl Line {
    #[inline]
    fn distance(&self, p: DVec2) -> f64 {
        self.n.dot(p) - self.d
    }

    #[inline]
    fn flipped(self) -> Line {
        Line { n: -self.n, d: -self.d }
    }

    /// The line through `a` and `b` (`None` if they coincide), either orientation.
    fn through(a: DVec2, b: DVec2) -> Option<Line> {
        let t = b - a;
        let len = t.length();
        if len < 1e-12 {
            return None;
        }
        let n = DVec2::new(-t.y, t.x) / len;
        Some(Line { n, d: n.dot(a) })
    }
}

const NO_LINE: Line = Line { n: DVec2::ZERO, d: 0.0 };

/// A portal's footprint: the segment `a`–`b` on its line (whose normal faces into the cluster
/// the portal leads to).
#[derive(Clone, Copy, Debug)]
struct Seg {
    a: DVec2,
    b: DVec2,
    line: Line,
}

/// The plan view of the cluster graph, when every portal is vertical (else `None`).
struct Plan {
    segs: Vec<Seg>,
    /// Each cluster's bounds in the plan: (min, max).
    bounds: Vec<(DVec2, DVec2)>,
}

impl Plan {
    fn of(graph: &Graph) -> Option<Plan> {
        let mut segs = Vec::with_capacity(graph.portals.len());
        for p in &graph.portals {
            let n3 = p.plane.normal;
            if n3.z.abs() > 1e-9 {
                return None;
            }
            let n = DVec2::new(n3.x, n3.y).normalize_or_zero();
            if n == DVec2::ZERO {
                return None;
            }
            let t = DVec2::new(-n.y, n.x);
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            let (mut a, mut b) = (DVec2::ZERO, DVec2::ZERO);
            for q in &p.points {
                let q = DVec2::new(q.x, q.y);
                let s = t.dot(q);
                if s < lo {
                    lo = s;
                    a = q;
                }
                if s > hi {
                    hi = s;
                    b = q;
                }
            }
            if hi - lo < 1e-9 {
                return None;
            }
            // The line through the footprint, facing into `to`: from the 3D plane.
            let d = p.plane.dist / DVec2::new(n3.x, n3.y).length();
            segs.push(Seg { a, b, line: Line { n, d } });
        }
        let bounds =
            graph.bounds.iter().map(|b| (DVec2::new(b.min.x, b.min.y), DVec2::new(b.max.x, b.max.y))).collect();
        Some(Plan { segs, bounds })
    }
}

/// `[a, b]` cut to the front of `line` (keeping what lies within [`VIS_EPSILON`] behind), or
/// `None` if nothing is left.
#[inline]
fn cut(a: DVec2, b: DVec2, line: &Line) -> Option<(DVec2, DVec2)> {
    let (da, db) = (line.distance(a) + VIS_EPSILON, line.distance(b) + VIS_EPSILON);
    match (da >= 0.0, db >= 0.0) {
        (true, true) => Some((a, b)),
        (false, false) => None,
        (true, false) => Some((a, a + (b - a) * (da / (da - db)))),
        (false, true) => Some((a + (b - a) * (da / (da - db)), b)),
    }
}

/// Whether some point of `[a, b]` lies strictly in front of `line`.
#[inline]
fn partly_front(a: DVec2, b: DVec2, line: &Line) -> bool {
    line.distance(a) > FOLLOW_EPSILON || line.distance(b) > FOLLOW_EPSILON
}

/// The separating lines of segments `s` and `p`: each through an endpoint of one and an endpoint
/// of the other, with the two segments' other endpoints on opposite sides; oriented so `p`'s
/// side is in front (every line through both segments stays there beyond `p`). At most two.
fn separators(s: (DVec2, DVec2), p: (DVec2, DVec2), out: &mut [Line; 2]) -> usize {
    let mut k = 0;
    for (si, so) in [(s.0, s.1), (s.1, s.0)] {
        for (pi, po) in [(p.0, p.1), (p.1, p.0)] {
            let Some(l) = Line::through(si, pi) else { continue };
            let (ds, dp) = (l.distance(so), l.distance(po));
            // The other endpoints on opposite sides (or one on the line).
            if ds * dp > 0.0 || (ds.abs() <= FOLLOW_EPSILON && dp.abs() <= FOLLOW_EPSILON) {
                continue;
            }
            let l = if dp < -FOLLOW_EPSILON || (dp.abs() <= FOLLOW_EPSILON && ds > 0.0) { l.flipped() } else { l };
            if k < 2 {
                out[k] = l;
                k += 1;
            }
        }
    }
    k
}

/// One step through target portal `q` from a frame with `source` and `pass`: the target cut to
/// the front of the source and the pass and to the wedge of the source and the pass, the source
/// cut to the back of the target and to the wedge of the target and the pass; `None` when
/// either vanishes.
#[inline]
fn step(
    source: (DVec2, DVec2),
    pass: Option<((DVec2, DVec2), Line)>,
    frame_seps: &[Line],
    source_line: &Line,
    q: &Seg,
) -> Option<((DVec2, DVec2), (DVec2, DVec2))> {
    if !partly_front(q.a, q.b, source_line) {
        return None;
    }
    let target = cut(q.a, q.b, source_line)?;
    let Some((pass, pass_line)) = pass else {
        // Leaving the source's own cluster: the target is the first pass.
        return Some((source, target));
    };
    if !partly_front(target.0, target.1, &pass_line) {
        return None;
    }
    let mut target = cut(target.0, target.1, &pass_line)?;
    let back = q.line.flipped();
    if !partly_front(source.0, source.1, &back) {
        return None;
    }
    let cut_source = cut(source.0, source.1, &back)?;
    let mut seps = [Line { n: DVec2::ZERO, d: 0.0 }; 2];
    // The frame's separators when the target's line left the source whole (the same values in,
    // the same lines out).
    let source_seps = if cut_source == source {
        frame_seps
    } else {
        let n = separators(cut_source, pass, &mut seps);
        &seps[..n]
    };
    for l in source_seps {
        target = cut(target.0, target.1, l)?;
    }
    let mut source = cut_source;
    // Lines run both ways: the source keeps what sees the target through the pass.
    let n = separators(target, pass, &mut seps);
    for l in &seps[..n] {
        source = cut(source.0, source.1, l)?;
    }
    Some((source, target))
}

/// Whether box `(lo, hi)` lies wholly behind `line` by more than the vis epsilon.
#[inline]
fn box_behind(lo: DVec2, hi: DVec2, line: &Line) -> bool {
    let far = DVec2::new(if line.n.x >= 0.0 { hi.x } else { lo.x }, if line.n.y >= 0.0 { hi.y } else { lo.y });
    line.distance(far) < -VIS_EPSILON
}

/// Full vis of every portal of a planar graph within `budget`, or `None` if the graph has a
/// portal that is not vertical (then the 3D flow runs).
pub(crate) fn full(graph: &Graph, might: &[BitSet], budget: Budget, tick: Ticks) -> Option<FlowResult> {
    let plan = Plan::of(graph)?;
    // No passages (Quake 3's bound per pair of portals, which the 3D flow builds): in the plan
    // they cost more than they save (freedoom2 MAP12 unbudgeted: vis 1.70 s with them, 1.39 s
    // without; 5 % more flow steps; `--all` 6.3 → 5.1 s), and they tightened nothing that
    // shows (mean visible clusters 260.651 → 260.652 on MAP12).
    let ctx = Ctx { graph, plan: &plan, might };
    Some(waves::run(might, budget, tick, |w: &mut Walker, done, p, cap, seed| w.portal(&ctx, done, p, cap, seed)))
}

struct Ctx<'a> {
    graph: &'a Graph,
    plan: &'a Plan,
    might: &'a [BitSet],
}

#[derive(Clone)]
struct Frame {
    might: BitSet,
    source: (DVec2, DVec2),
    /// The pass (the part of the portal this frame was entered through that can be seen) and
    /// its line; `None` in the source's own cluster.
    pass: Option<((DVec2, DVec2), Line)>,
    /// The separating lines of the source and the pass (set by `beam_may_see_new`).
    seps: [Line; 2],
    nseps: usize,
}

#[derive(Default)]
struct Walker {
    frames: Vec<Frame>,
    unseen: Vec<u32>,
    steps: u64,
    cap: u64,
    capped: bool,
    /// The cluster the source portal leaves.
    origin: u32,
}

impl Walker {
    /// The flow from portal `p`, `seed` (if any) seen already.
    fn portal(&mut self, ctx: &Ctx, done: &[Option<BitSet>], p: u32, cap: u64, seed: Option<&BitSet>) -> JobResult {
        self.steps = 0;
        self.cap = cap;
        self.capped = false;
        let s = ctx.plan.segs[p as usize];
        let mut vis = seed.cloned().unwrap_or_else(|| BitSet::new(ctx.graph.clusters));
        self.origin = ctx.graph.portals[p as usize].from;
        let first = Frame {
            might: ctx.might[p as usize].clone(),
            source: (s.a, s.b),
            pass: None,
            seps: [NO_LINE; 2],
            nseps: 0,
        };
        if self.frames.is_empty() {
            self.frames.push(first);
        } else {
            self.frames[0] = first;
        }
        self.flow(ctx, done, s.line, ctx.graph.portals[p as usize].to, 0, &mut vis);
        JobResult { vis, steps: self.steps, capped: self.capped }
    }

    fn flow(
        &mut self,
        ctx: &Ctx,
        done: &[Option<BitSet>],
        source_line: Line,
        cluster: u32,
        depth: usize,
        vis: &mut BitSet,
    ) {
        let graph = ctx.graph;
        if self.steps >= self.cap {
            self.capped = true;
            return;
        }
        self.steps += 1;
        vis.insert(cluster as usize);
        if !self.beam_may_see_new(ctx, &source_line, depth, vis) {
            return;
        }
        for &q in &graph.leaving[cluster as usize] {
            let qp = &graph.portals[q as usize];
            let to = qp.to as usize;
            let cur = &self.frames[depth];
            if !cur.might.contains(to) || !super::reverse_sees(done, q, self.origin) {
                continue;
            }
            // Geometry first (a few products in the plan), the sets after (a word per 64
            // clusters).
            let seg = &ctx.plan.segs[q as usize];
            let Some((source, target)) = step(cur.source, cur.pass, &cur.seps[..cur.nseps], &source_line, seg) else {
                continue;
            };
            let q_might = done[q as usize].as_ref().unwrap_or(&ctx.might[q as usize]);
            let mut next_might = match self.frames.get_mut(depth + 1) {
                Some(f) if f.might.len() == graph.clusters => std::mem::replace(&mut f.might, BitSet::new(0)),
                _ => BitSet::new(graph.clusters),
            };
            next_might.assign_and(&self.frames[depth].might, q_might);
            if vis.contains(to) && !next_might.has_outside(vis) {
                self.put_back(depth, next_might);
                continue;
            }
            let next = Frame {
                might: next_might,
                source,
                pass: Some((target, ctx.plan.segs[q as usize].line)),
                seps: [NO_LINE; 2],
                nseps: 0,
            };
            if self.frames.len() > depth + 1 {
                self.frames[depth + 1] = next;
            } else {
                self.frames.push(next);
            }
            self.flow(ctx, done, source_line, qp.to, depth + 1, vis);
        }
    }

    /// Keep a frame's might buffer for reuse when the step it was made for is abandoned.
    fn put_back(&mut self, depth: usize, might: BitSet) {
        if self.frames.len() > depth + 1 {
            self.frames[depth + 1].might = might;
        }
    }

    /// As in 3D: drop from the frame's might the unseen clusters whose bounds lie wholly outside
    /// the wedge of lines through its source and pass (behind the source, the pass or a
    /// separating line); false when no unseen cluster is left.
    fn beam_may_see_new(&mut self, ctx: &Ctx, source_line: &Line, depth: usize, vis: &BitSet) -> bool {
        let f = &mut self.frames[depth];
        let Some((pass, pass_line)) = f.pass else { return true };
        self.unseen.clear();
        f.might.outside_into(vis, &mut self.unseen);
        if self.unseen.is_empty() {
            return false;
        }
        let mut seps = [NO_LINE; 2];
        let ns = separators(f.source, pass, &mut seps);
        (f.seps, f.nseps) = (seps, ns);
        let mut any = false;
        for &c in &self.unseen {
            let (lo, hi) = ctx.plan.bounds[c as usize];
            let outside = !(lo.x <= hi.x && lo.y <= hi.y)
                || box_behind(lo, hi, source_line)
                || box_behind(lo, hi, &pass_line)
                || seps[..ns].iter().any(|l| box_behind(lo, hi, l));
            if outside {
                f.might.remove(c as usize);
            } else {
                any = true;
            }
        }
        any
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wedge_of_two_parallel_segments_keeps_what_lines_through_both_reach() {
        // S at x = 0 and P at x = 1, both y in [-1, 1]: beyond P the wedge widens by 2 per unit.
        let s = (DVec2::new(0.0, -1.0), DVec2::new(0.0, 1.0));
        let p = (DVec2::new(1.0, -1.0), DVec2::new(1.0, 1.0));
        let mut seps = [Line { n: DVec2::ZERO, d: 0.0 }; 2];
        let n = separators(s, p, &mut seps);
        assert_eq!(n, 2);
        let inside = |q: DVec2| seps[..n].iter().all(|l| l.distance(q) >= -1e-9);
        assert!(inside(DVec2::new(2.0, 2.9)) && inside(DVec2::new(2.0, -2.9)) && inside(DVec2::new(5.0, 0.0)));
        assert!(!inside(DVec2::new(2.0, 3.1)) && !inside(DVec2::new(2.0, -3.1)));
    }

    #[test]
    fn cutting_a_segment_keeps_its_front_part() {
        let l = Line { n: DVec2::X, d: 1.0 };
        let (a, b) = cut(DVec2::new(0.0, 0.0), DVec2::new(4.0, 0.0), &l).unwrap();
        assert!((a.x - (1.0 - VIS_EPSILON)).abs() < 1e-12 && b.x == 4.0);
        assert!(cut(DVec2::new(0.0, 0.0), DVec2::new(0.5, 0.0), &l).is_none());
    }
}
