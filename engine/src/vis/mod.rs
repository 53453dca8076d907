//! The potentially-visible set (PVS): for every visibility cluster, which clusters a line of
//! sight from anywhere inside it can reach. It works on the common level (clusters and the portal
//! polygons between them), so 2D and 3D maps get their PVS from the same code.
//!
//! Two modes, both **conservative** (a cluster a ray from inside the source cluster can reach is
//! never dropped):
//! - [`VisMode::Fast`]: the portal flood of Quake's "base vis". From each portal, flood through
//!   every portal that lies (partly) in front of it and has the source (partly) behind it.
//! - [`VisMode::Full`]: portal flow. Lines of sight through a portal sequence source → pass →
//!   target are bounded by the *separating planes* of each pair (planes through an edge of one
//!   polygon and a vertex of the other with the two on opposite sides: the anti-penumbra), so
//!   each step clips the target to them, and the source to the planes of the pass and target.
//!
//! Epsilon policy: every clip keeps what lies within [`VIS_EPSILON`] of the kept side, so
//! rounding widens the PVS, never narrows it.
//!
//! Determinism: each portal's flow is independent; full vis prunes with the results of portals
//! finished in *earlier waves* only (portals are sorted by how much they might see and cut into
//! fixed waves), so the bytes are the same whatever the thread count. Entry point: [`compute`].

pub mod check;
mod clip;
mod flow;
mod flow2d;
mod waves;

pub use waves::Budget;

use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use glam::DVec3;
use rayon::prelude::*;
use serde::Serialize;

pub use crate::level::pvs::{cluster_count, BitSet, Pvs, VisMode};

use crate::geom::{Aabb, Plane};
use crate::level::Level;

pub use crate::geom::epsilon::{FOLLOW_EPSILON, VIS_EPSILON};

/// A one-way portal between clusters: its polygon, and its plane facing into `to`.
#[derive(Clone, Debug)]
pub struct VisPortal {
    pub points: Vec<DVec3>,
    pub plane: Plane,
    pub from: u32,
    pub to: u32,
    pub centre: DVec3,
    pub radius: f64,
}

/// The cluster graph vis works on.
#[derive(Clone, Debug, Default)]
pub struct Graph {
    pub clusters: usize,
    pub portals: Vec<VisPortal>,
    /// Portals leaving each cluster.
    pub leaving: Vec<Vec<u32>>,
    /// Portals entering each cluster.
    pub entering: Vec<Vec<u32>>,
    /// Each cluster's bounds (the union of its leaves'): the flow drops a cluster from a beam
    /// whose bounding planes it lies wholly behind.
    pub bounds: Vec<Aabb>,
}

impl Graph {
    /// The same portal in the other direction (portals are stored in pairs, see
    /// [`Graph::from_level`]).
    #[inline]
    #[must_use]
    pub fn reverse(q: u32) -> u32 {
        q ^ 1
    }

    /// The cluster graph of a level: every level portal between two clusters, in both directions.
    /// Portals inside a cluster are ignored (a cluster is convex: it sees all of itself).
    #[must_use]
    pub fn from_level(level: &Level) -> Self {
        let clusters = cluster_count(level);
        // Detail leaves cut the face two clusters share into fragments; a path per fragment would
        // multiply the flow's work. Two clusters are convex and share one face at most, so the
        // fragments are gathered per cluster pair and replaced by their convex hull: the
        // structural portal, as Quake 2's vis sees it (detail never blocks vis).
        let mut groups: std::collections::BTreeMap<(u32, u32), (Plane, Vec<DVec3>)> = std::collections::BTreeMap::new();
        for p in &level.portals {
            let (a, b) = (level.leaves[p.leaves[0] as usize].cluster, level.leaves[p.leaves[1] as usize].cluster);
            if a == b || a == u32::MAX || b == u32::MAX {
                continue;
            }
            // Key with the plane facing into the key's first cluster.
            let plane = level.planes[p.plane as usize];
            let (key, plane) = if a < b { ((a, b), plane) } else { ((b, a), plane.flipped()) };
            let g = groups.entry(key).or_insert_with(|| (plane, Vec::new()));
            g.1.extend(level.portal_points(p));
        }
        let mut portals = Vec::new();
        let mut leaving = vec![Vec::new(); clusters];
        let mut entering = vec![Vec::new(); clusters];
        for ((a, b), (plane, pts)) in groups {
            let pts = convex_hull_on_plane(&plane, &pts);
            if pts.len() < 3 {
                continue;
            }
            let centre = pts.iter().copied().sum::<DVec3>() / pts.len() as f64;
            let radius = pts.iter().map(|q| q.distance(centre)).fold(0.0, f64::max);
            // `plane` faces into `a`: that direction goes from b into a. The two directions are
            // stored side by side, at 2k and 2k + 1 (`Graph::reverse`).
            let mut rev = pts.clone();
            rev.reverse();
            for (points, plane, from, to) in [(pts, plane, b, a), (rev, plane.flipped(), a, b)] {
                leaving[from as usize].push(portals.len() as u32);
                entering[to as usize].push(portals.len() as u32);
                portals.push(VisPortal { points, plane, from, to, centre, radius });
            }
        }
        let mut bounds = vec![Aabb::EMPTY; clusters];
        for l in &level.leaves {
            if l.cluster != u32::MAX {
                bounds[l.cluster as usize] = bounds[l.cluster as usize].union(&l.bounds);
            }
        }
        Self { clusters, portals, leaving, entering, bounds }
    }
}

/// Whether a line from cluster `origin` may pass portal `q`, as far as `q`'s reverse knows.
/// Lines run both ways: a line from `origin` through `q` is, reversed, a line through `q`'s
/// reverse that reaches `origin`. A finished reverse's set (its flow, or its might if it was
/// capped) is conservative, so when it lacks `origin` no such line exists and a flow from
/// `origin` need not step through `q`; a reverse not finished yet answers yes.
#[inline]
pub(crate) fn reverse_sees(done: &[Option<BitSet>], q: u32, origin: u32) -> bool {
    done[Graph::reverse(q) as usize].as_ref().is_none_or(|back| back.contains(origin as usize))
}

/// The convex hull of points lying on `plane`, counterclockwise seen from its front, as a subset
/// of the input points (no vertex is moved; collinear vertices are dropped).
fn convex_hull_on_plane(plane: &Plane, pts: &[DVec3]) -> Vec<DVec3> {
    let n = plane.normal;
    let u = n.any_orthonormal_vector();
    let v = n.cross(u);
    let mut idx: Vec<(f64, f64, usize)> = pts.iter().enumerate().map(|(i, p)| (p.dot(u), p.dot(v), i)).collect();
    idx.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    idx.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9);
    if idx.len() < 3 {
        return Vec::new();
    }
    let cross = |o: (f64, f64, usize), a: (f64, f64, usize), b: (f64, f64, usize)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(f64, f64, usize)> = Vec::with_capacity(idx.len() * 2);
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(f64, f64, usize)>> =
            if pass == 0 { Box::new(idx.iter()) } else { Box::new(idx.iter().rev()) };
        for &p in iter {
            while hull.len() >= start + 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 1e-9 {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    // (u, v, n) is right-handed, so counterclockwise in (u, v) is counterclockwise seen from the front.
    hull.into_iter().map(|h| pts[h.2]).collect()
}

/// What a vis run did.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct VisStats {
    pub mode: &'static str,
    pub clusters: usize,
    /// One-way portals between clusters.
    pub portals: usize,
    /// Mean clusters visible per cluster after the flood (`fast`) and after the flow (`full`).
    pub mean_visible_fast: f64,
    pub mean_visible: f64,
    /// Recursive flow steps (full vis).
    pub flow_steps: u64,
    /// The flow's step budget (`u64::MAX`: none), and what it cost: portals whose flow hit the
    /// per-portal cap, portals not flowed because the total was spent. Their rows are the
    /// portal flood's (conservative, looser).
    pub budget_steps: u64,
    pub portals_capped: usize,
    pub portals_unflowed: usize,
    /// Portals whose flow was put off to the end (over `waves::DEFER_STEPS` in its wave) and run
    /// again there, split in parallel tasks (3D).
    pub portals_put_off: usize,
    /// Whether the flow ran in the plan (2D levels) or in 3D.
    pub planar: bool,
    pub compressed_bytes: usize,
    pub uncompressed_bytes: usize,
    pub time_ms: f64,
    pub threads: usize,
}

impl VisStats {
    /// The warning to give when the budget cut the flow short, if it did.
    #[must_use]
    pub fn budget_warning(&self) -> Option<String> {
        (self.portals_capped + self.portals_unflowed > 0).then(|| {
            format!(
                "vis full: the flow reached its budget of {} steps; {} of {} portals ({} over the per-portal cap, {} not flowed) keep the portal flood's set (conservative, looser: mean {:.1} clusters visible, the flood's {:.1}); raise it with --vis-budget STEPS (0 = no limit)",
                self.budget_steps,
                self.portals_capped + self.portals_unflowed,
                self.portals,
                self.portals_capped,
                self.portals_unflowed,
                self.mean_visible,
                self.mean_visible_fast
            )
        })
    }
}

/// Progress of a long run: `(done, total)` work units, called from worker threads.
pub type Progress<'a> = &'a (dyn Fn(usize, usize) + Sync);

/// Compute the PVS of a level in the current rayon pool, the flow within `budget`. `progress`
/// sees work done (each portal's flood, passages and flow, weighted by how much it might see:
/// [`waves::weight`]).
#[must_use]
pub fn compute(level: &Level, mode: VisMode, budget: Budget, progress: Progress) -> (Pvs, VisStats) {
    let t0 = Instant::now();
    let mut graph = Graph::from_level(level);
    let nc = graph.clusters;
    let mut stats = VisStats {
        mode: mode.name(),
        clusters: nc,
        portals: graph.portals.len(),
        threads: rayon::current_num_threads(),
        ..VisStats::default()
    };
    let rows: Vec<BitSet> = if mode == VisMode::None {
        (0..nc).map(|_| BitSet::full(nc)).collect()
    } else {
        let plan = PlanFlood::of(&graph);
        let planar = plan.is_some();
        // The flood's work is known portal by portal as it is done: until then, half the
        // clusters each.
        let total = AtomicUsize::new(graph.portals.len() * waves::flood_weight(nc / 2, planar));
        let done = AtomicUsize::new(0);
        let tick = |units: usize| {
            let d = done.fetch_add(units, Ordering::Relaxed) + units;
            progress(d, total.load(Ordering::Relaxed));
        };
        let might: Vec<BitSet> = (0..graph.portals.len())
            .into_par_iter()
            .map(|p| {
                let r = match &plan {
                    Some(plan) => plan.flood(&graph, p as u32),
                    None => flood(&graph, p as u32),
                };
                tick(waves::flood_weight(r.count(), planar));
                r
            })
            .collect();
        total.store(done.load(Ordering::Relaxed), Ordering::Relaxed);
        if mode == VisMode::Full {
            // The passages and the flow, weighted by what each portal might see.
            let work = might.iter().map(|m| waves::weight(m.count()) + waves::passage_weight(m.count(), planar)).sum();
            total.fetch_add(work, Ordering::Relaxed);
        }
        // Each cluster's way out through the portals that may show the most first: largest
        // `area × might`. The flow's result does not depend on the order (a path is pruned only
        // when it can add nothing new), but what it finds early prunes the rest (lq_lqdm13:
        // 54.0 M flow steps in portal order, 35.8 M by area alone, 29.8 M with the might; the
        // other shared maps within 1 % of area alone). Set here, before the passages index it.
        let score: Vec<f64> = graph
            .portals
            .iter()
            .zip(&might)
            .map(|(p, m)| 0.5 * crate::geom::area_vector(&p.points).length() * m.count() as f64)
            .collect();
        for l in &mut graph.leaving {
            l.sort_by(|&x, &y| score[y as usize].total_cmp(&score[x as usize]).then(x.cmp(&y)));
        }
        let fast_rows = cluster_rows(&graph, &might);
        stats.mean_visible_fast = mean_count(&fast_rows);
        if mode == VisMode::Fast {
            fast_rows
        } else {
            // 2D levels (every portal vertical) run the flow in the plan.
            let more = |units: usize| {
                total.fetch_add(units, Ordering::Relaxed);
            };
            let ticks = waves::Ticks { done: &tick, more: &more };
            let flow = match flow2d::full(&graph, &might, budget, ticks) {
                Some(f) => {
                    stats.planar = true;
                    f
                }
                None => flow::full(&graph, &might, budget, ticks),
            };
            stats.flow_steps = flow.steps;
            stats.budget_steps = budget.total;
            stats.portals_capped = flow.capped;
            stats.portals_unflowed = flow.unflowed;
            stats.portals_put_off = flow.put_off;
            cluster_rows(&graph, &flow.vis)
        }
    };
    stats.mean_visible = mean_count(&rows);
    let pvs = Pvs::from_rows(mode, &rows);
    stats.compressed_bytes = pvs.data.len() + pvs.offsets.len() * 4;
    stats.uncompressed_bytes = pvs.row_bytes() * nc;
    stats.time_ms = t0.elapsed().as_secs_f64() * 1e3;
    (pvs, stats)
}

fn mean_count(rows: &[BitSet]) -> f64 {
    if rows.is_empty() {
        0.0
    } else {
        rows.iter().map(BitSet::count).sum::<usize>() as f64 / rows.len() as f64
    }
}

/// A cluster sees itself, its neighbours and whatever its portals see.
fn cluster_rows(graph: &Graph, portal_vis: &[BitSet]) -> Vec<BitSet> {
    (0..graph.clusters)
        .into_par_iter()
        .map(|c| {
            let mut row = BitSet::new(graph.clusters);
            row.insert(c);
            for &p in &graph.leaving[c] {
                row.insert(graph.portals[p as usize].to as usize);
                row.union_with(&portal_vis[p as usize]);
            }
            row
        })
        .collect()
}

/// An upper bound of the passages' work: for every pair of consecutive portals, the clusters
/// the second might see (each pair's flood visits at most those).
#[must_use]
pub(crate) fn passage_work(graph: &Graph, might: &[BitSet]) -> u64 {
    graph
        .portals
        .iter()
        .map(|p| graph.leaving[p.to as usize].iter().map(|&q| might[q as usize].count() as u64).sum::<u64>())
        .sum()
}

/// How many units of [`passage_work`] one flow step of budget buys: the passages are skipped
/// (the flow runs without them) when their bound exceeds this many times the budget. A unit
/// costs 30-60 ns, a step about a microsecond.
const PASSAGE_WORK_PER_STEP: u64 = 8;

/// Whether the passages fit the budget (always without a budget).
#[must_use]
pub(crate) fn passages_affordable(graph: &Graph, might: &[BitSet], budget: Budget) -> bool {
    budget.total == u64::MAX || passage_work(graph, might) <= budget.total.saturating_mul(PASSAGE_WORK_PER_STEP)
}

/// Can a line of sight pass through portal `p` and then portal `q`? Some of `q` must lie in
/// front of `p`'s plane and some of `p` behind `q`'s plane.
#[must_use]
pub fn may_follow(p: &VisPortal, q: &VisPortal) -> bool {
    q.points.iter().any(|&x| p.plane.distance(x) > FOLLOW_EPSILON)
        && p.points.iter().any(|&x| q.plane.distance(x) < -FOLLOW_EPSILON)
}

/// Base vis: the clusters reachable from portal `p` through portals that may follow it.
fn flood(graph: &Graph, p: u32) -> BitSet {
    let src = &graph.portals[p as usize];
    let mut seen = BitSet::new(graph.clusters);
    let mut stack = vec![src.to];
    seen.insert(src.to as usize);
    while let Some(c) = stack.pop() {
        for &q in &graph.leaving[c as usize] {
            let qp = &graph.portals[q as usize];
            if seen.contains(qp.to as usize) {
                continue;
            }
            if may_follow(src, qp) {
                seen.insert(qp.to as usize);
                stack.push(qp.to);
            }
        }
    }
    seen
}

/// Base vis of a floor plan, laid out for the flood: when every portal's plane is vertical
/// (normal `z` exactly 0) and its corners stand on two points of the plan, a plane test against
/// a portal only needs those two points — the `z` term of the dot product is exactly zero, so
/// the distances are the same values [`may_follow`] computes — and the portals leaving each
/// cluster are stored together, each with its plane and its two points (one cache line), so a
/// flood over thousands of clusters reads memory in order. Freedoom 2's MAP12 (27,144 portals):
/// the flood was most of a default compile's vis.
struct PlanFlood {
    /// Edges of cluster `c`: `edges[start[c]..start[c + 1]]`.
    start: Vec<u32>,
    edges: Vec<PlanEdge>,
    /// Each portal's own edge, by portal index.
    of_portal: Vec<u32>,
}

#[derive(Clone, Copy)]
struct PlanEdge {
    to: u32,
    n: glam::DVec2,
    d: f64,
    a: glam::DVec2,
    b: glam::DVec2,
}

impl PlanEdge {
    /// Some of `other`'s points in front of this plane by more than `eps` (`front`), or behind
    /// it by more than `-eps`: the two halves of [`may_follow`].
    #[inline]
    fn reaches(&self, other: &PlanEdge, eps: f64, front: bool) -> bool {
        let d = |q: glam::DVec2| (self.n.x * q.x + self.n.y * q.y) - self.d;
        if front {
            d(other.a) > eps || d(other.b) > eps
        } else {
            d(other.a) < eps || d(other.b) < eps
        }
    }
}

impl PlanFlood {
    fn of(graph: &Graph) -> Option<PlanFlood> {
        let mut edge_of = Vec::with_capacity(graph.portals.len());
        for p in &graph.portals {
            if p.plane.normal.z != 0.0 {
                return None;
            }
            let mut xy: Vec<glam::DVec2> = Vec::with_capacity(2);
            for q in &p.points {
                let q = glam::DVec2::new(q.x, q.y);
                if !xy.contains(&q) {
                    xy.push(q);
                }
            }
            let [a, b] = xy[..] else { return None };
            let n = glam::DVec2::new(p.plane.normal.x, p.plane.normal.y);
            edge_of.push(PlanEdge { to: p.to, n, d: p.plane.dist, a, b });
        }
        let mut start = Vec::with_capacity(graph.clusters + 1);
        let mut edges = Vec::with_capacity(graph.portals.len());
        let mut of_portal = vec![0u32; graph.portals.len()];
        for leaving in &graph.leaving {
            start.push(edges.len() as u32);
            for &q in leaving {
                of_portal[q as usize] = edges.len() as u32;
                edges.push(edge_of[q as usize]);
            }
        }
        start.push(edges.len() as u32);
        Some(PlanFlood { start, edges, of_portal })
    }

    /// [`flood`] from portal `p`: the same set.
    fn flood(&self, graph: &Graph, p: u32) -> BitSet {
        let src = self.edges[self.of_portal[p as usize] as usize];
        let mut seen = BitSet::new(graph.clusters);
        let mut stack = vec![src.to];
        seen.insert(src.to as usize);
        while let Some(c) = stack.pop() {
            let (lo, hi) = (self.start[c as usize] as usize, self.start[c as usize + 1] as usize);
            for q in &self.edges[lo..hi] {
                if seen.contains(q.to as usize) {
                    continue;
                }
                if src.reaches(q, FOLLOW_EPSILON, true) && q.reaches(&src, -FOLLOW_EPSILON, false) {
                    seen.insert(q.to as usize);
                    stack.push(q.to);
                }
            }
        }
        seen
    }
}

/// The cluster graph as a Quake portal file (`PRT1`: clusters, portals, then one line per
/// portal — point count, the two clusters, the polygon), for tools that read `.prt` files.
/// Each pair of clusters appears once; the polygon's normal faces the second cluster.
#[must_use]
pub fn portal_file(level: &Level) -> String {
    let g = Graph::from_level(level);
    let once: Vec<&VisPortal> = g.portals.iter().filter(|p| p.from < p.to).collect();
    let mut s = format!("PRT1\n{}\n{}\n", g.clusters, once.len());
    for p in once {
        s.push_str(&format!("{} {} {}", p.points.len(), p.from, p.to));
        for q in &p.points {
            s.push_str(&format!(" ({} {} {} )", q.x, q.y, q.z));
        }
        s.push('\n');
    }
    s
}
