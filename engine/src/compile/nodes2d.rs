//! (Why this file is long: the node builder is one algorithm — partition candidates, their cost,
//! the split — sharing one work-seg representation; its tests sit with it.)
//!
//! Stage: the 2D node builder. Lines become segs; partitions are chosen by a cost that weighs
//! splits against balance; segs are split at exact (f64) intersections; the leaves are convex
//! sets of segs (subsectors). Entry point: [`build_nodes`].

use std::collections::HashMap;
use std::time::Instant;

use glam::DVec2;

use crate::geom::grid::VertexGrid;
use crate::geom::{classify, Line2, Side, PLANE_EPSILON};
use crate::source::Map2D;

/// How partitions are chosen. Among the partitions whose larger side holds at most
/// `max_side_ratio` of the segs (balance as a constraint, which bounds the depth), the one with
/// the lowest `splits·split_weight + |front − back|·balance_weight` wins (the weights trade
/// splits against balance within the constraint).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeOptions {
    pub split_weight: f64,
    pub balance_weight: f64,
    /// The balance constraint; 0 (or ≥ 1) turns it off, leaving the plain weighted cost.
    pub max_side_ratio: f64,
    /// Also try axis-aligned partitions through integer vertex coordinates (not along any seg):
    /// they divide clusters (pillars, alcoves) along a gap at little cost, and vanilla nodes can
    /// store them exactly.
    pub vertex_lines: bool,
    /// On large seg sets, at most this many diagonal candidate lines are tried (evenly spaced
    /// through the set); axis-aligned lines are always all tried.
    pub max_candidates: usize,
}

impl Default for NodeOptions {
    /// Measured on Freedoom against zdbsp and the shipped nodes: `docs/nodes-benchmark.md`.
    fn default() -> Self {
        Self { split_weight: 100.0, balance_weight: 0.1, max_side_ratio: 0.9, vertex_lines: true, max_candidates: 64 }
    }
}

/// A piece of a linedef side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Seg {
    pub start: u32,
    pub end: u32,
    pub line: u32,
    /// 0 = the linedef's front side, 1 = its back side.
    pub side: u8,
    /// Sector this seg faces (on its right).
    pub sector: u32,
    /// Sector on the other side, for a two-sided line.
    pub back_sector: Option<u32>,
    /// Distance along the linedef side from its start to this seg's start.
    pub offset: f64,
}

/// A child of a node: another node or a subsector.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PartitionChild {
    Node(u32),
    Subsector(u32),
}

/// A partition: `children[0]` is the front (right of `line.dir`), `children[1]` the back.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PartitionNode {
    pub line: Line2,
    pub children: [PartitionChild; 2],
}

/// A convex set of segs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Subsector {
    pub first_seg: u32,
    pub seg_count: u32,
    pub sector: u32,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct NodeStats {
    pub nodes: usize,
    pub subsectors: usize,
    pub segs: usize,
    pub splits: usize,
    pub depth_max: usize,
    pub depth_avg: f64,
    pub time_ms: f64,
}

/// The 2D BSP: vertices (the map's, then split points), segs grouped by subsector, nodes with
/// the root last (as Doom stores them), subsectors.
#[derive(Clone, Debug, Default)]
pub struct PartitionTree {
    pub vertices: Vec<DVec2>,
    pub segs: Vec<Seg>,
    pub nodes: Vec<PartitionNode>,
    pub subsectors: Vec<Subsector>,
    pub root: Option<PartitionChild>,
    pub stats: NodeStats,
}

impl PartitionTree {
    /// Depth of every subsector (root = depth 1 for a one-node tree's leaves).
    #[must_use]
    pub fn subsector_depths(&self) -> Vec<usize> {
        let mut depths = vec![0; self.subsectors.len()];
        let mut stack = Vec::new();
        if let Some(root) = self.root {
            stack.push((root, 0usize));
        }
        while let Some((c, d)) = stack.pop() {
            match c {
                PartitionChild::Subsector(s) => depths[s as usize] = d,
                PartitionChild::Node(n) => {
                    for ch in self.nodes[n as usize].children {
                        stack.push((ch, d + 1));
                    }
                }
            }
        }
        depths
    }
}

/// Build the 2D BSP of a validated map.
#[must_use]
pub fn build_nodes(map: &Map2D, options: &NodeOptions) -> PartitionTree {
    let t0 = Instant::now();
    let mut b = Builder {
        map,
        options: *options,
        vertices: map.vertices.iter().map(|&(x, y)| DVec2::new(x, y)).collect(),
        out_segs: Vec::new(),
        nodes: Vec::new(),
        subsectors: Vec::new(),
        splits: 0,
        grid: VertexGrid::new(64.0),
        extents: Extents::default(),
    };
    for (i, v) in b.vertices.iter().enumerate() {
        b.grid.insert(*v, i as u32);
    }
    // Vertices at the same position (Doom maps have them) become one, so edges match by index.
    let mut first_at: HashMap<(u64, u64), u32> = HashMap::new();
    let canon: Vec<u32> = map
        .vertices
        .iter()
        .enumerate()
        .map(|(i, &(x, y))| *first_at.entry((x.to_bits(), y.to_bits())).or_insert(i as u32))
        .collect();
    let mut segs = Vec::with_capacity(map.lines.len() * 2);
    for (i, l) in map.lines.iter().enumerate() {
        let (v1, v2) = (canon[l.v1 as usize], canon[l.v2 as usize]);
        segs.push(WorkSeg {
            seg: Seg {
                start: v1,
                end: v2,
                line: i as u32,
                side: 0,
                sector: l.front.sector,
                back_sector: l.back.as_ref().map(|s| s.sector),
                offset: 0.0,
            },
            a: map.vertex(l.v1),
            b: map.vertex(l.v2),
        });
        if let Some(back) = &l.back {
            segs.push(WorkSeg {
                seg: Seg {
                    start: v2,
                    end: v1,
                    line: i as u32,
                    side: 1,
                    sector: back.sector,
                    back_sector: Some(l.front.sector),
                    offset: 0.0,
                },
                a: map.vertex(l.v2),
                b: map.vertex(l.v1),
            });
        }
    }
    let root = b.build(segs);
    let mut bsp = PartitionTree {
        vertices: b.vertices,
        segs: b.out_segs,
        nodes: b.nodes,
        subsectors: b.subsectors,
        root: Some(root),
        stats: NodeStats::default(),
    };
    let depths = bsp.subsector_depths();
    bsp.stats = NodeStats {
        nodes: bsp.nodes.len(),
        subsectors: bsp.subsectors.len(),
        segs: bsp.segs.len(),
        splits: b.splits,
        depth_max: depths.iter().copied().max().unwrap_or(0),
        depth_avg: if depths.is_empty() { 0.0 } else { depths.iter().sum::<usize>() as f64 / depths.len() as f64 },
        time_ms: t0.elapsed().as_secs_f64() * 1e3,
    };
    bsp
}

/// A seg being partitioned, with its endpoints inline.
#[derive(Clone, Copy, Debug)]
struct WorkSeg {
    seg: Seg,
    a: DVec2,
    b: DVec2,
}

struct Builder<'a> {
    map: &'a Map2D,
    options: NodeOptions,
    vertices: Vec<DVec2>,
    out_segs: Vec<Seg>,
    nodes: Vec<PartitionNode>,
    subsectors: Vec<Subsector>,
    splits: usize,
    /// Every vertex by position, so a split point that coincides with an existing vertex (both
    /// sides of a linedef, or two linedefs meeting on the partition) reuses it.
    grid: VertexGrid,
    extents: Extents,
}

/// How a seg lies relative to a candidate partition.
#[derive(Clone, Copy, PartialEq, Eq)]
enum SegSide {
    Front,
    Back,
    Split,
}

/// A candidate partition as a normalised line equation: `distance(p) = n·p − c`, positive in
/// front (on the right of the linedef's direction).
#[derive(Clone, Copy)]
struct Part {
    line: Line2,
    n: DVec2,
    c: f64,
}

impl Part {
    fn new(line: Line2) -> Part {
        let n = line.normal();
        Part { line, n, c: n.dot(line.point) }
    }

    #[inline]
    fn side(&self, a: DVec2, b: DVec2) -> SegSide {
        let da = classify(self.n.dot(a) - self.c);
        let db = classify(self.n.dot(b) - self.c);
        match (da, db) {
            // Collinear: same direction goes front, opposite goes back.
            (Side::On, Side::On) => {
                if (b - a).dot(self.line.dir) > 0.0 {
                    SegSide::Front
                } else {
                    SegSide::Back
                }
            }
            (Side::Front, Side::Back) | (Side::Back, Side::Front) => SegSide::Split,
            (Side::Back, _) | (_, Side::Back) => SegSide::Back,
            _ => SegSide::Front,
        }
    }
}

/// Per-node sorted extents of the segs, for O(log n) evaluation of axis-aligned candidates:
/// against `x = x0` a seg's side depends only on its x range. Buffers are reused across nodes.
#[derive(Default)]
struct Extents {
    min: [Vec<f64>; 2],
    max: [Vec<f64>; 2],
    /// Distinct integer endpoint coordinates per axis (vertex-line candidates), each with the
    /// lowest index of a seg ending there (the candidate's tie-break key).
    coords: [Vec<(f64, u32)>; 2],
    /// Axis-aligned seg lines: (axis, coordinate bits, seg index, same-direction?).
    lines: Vec<(u8, u64, u32, bool)>,
    diagonal: Vec<u32>,
}

impl Extents {
    fn fill(&mut self, segs: &[WorkSeg]) {
        for axis in 0..2 {
            self.min[axis].clear();
            self.max[axis].clear();
            for ws in segs {
                let (u, v) = (ws.a[axis], ws.b[axis]);
                self.min[axis].push(u.min(v));
                self.max[axis].push(u.max(v));
            }
            self.min[axis].sort_unstable_by(f64::total_cmp);
            self.max[axis].sort_unstable_by(f64::total_cmp);
            let c = &mut self.coords[axis];
            c.clear();
            for (i, ws) in segs.iter().enumerate() {
                for v in [ws.a[axis], ws.b[axis]] {
                    if v.fract() == 0.0 {
                        c.push((v, i as u32));
                    }
                }
            }
            c.sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
            c.dedup_by(|later, first| later.0 == first.0);
        }
    }

    /// (entirely at or below `v`, entirely at or above `v`) counts along `axis`, within the epsilon.
    fn counts(&self, axis: usize, v: f64) -> (usize, usize) {
        let below = self.max[axis].partition_point(|&m| m - v <= PLANE_EPSILON);
        let above = self.min[axis].len() - self.min[axis].partition_point(|&m| m - v < -PLANE_EPSILON);
        (below, above)
    }
}

/// The counts a partition produces.
#[derive(Clone, Copy, Default)]
struct Tally {
    front: usize,
    back: usize,
    splits: usize,
}

impl Builder<'_> {
    fn p(&self, v: u32) -> DVec2 {
        self.vertices[v as usize]
    }

    /// Cost of a partition (lower is better), or `None` if it leaves a side empty. Within the
    /// balance constraint: `splits·split_weight + |front − back|·balance_weight`; a partition
    /// outside it ranks after every one inside, most balanced first.
    fn cost_of(&self, t: Tally, n: usize) -> Option<f64> {
        if t.front == 0 || t.back == 0 {
            return None;
        }
        let o = &self.options;
        let cost = t.splits as f64 * o.split_weight + (t.front as f64 - t.back as f64).abs() * o.balance_weight;
        let larger = t.front.max(t.back) as f64;
        if o.max_side_ratio > 0.0 && larger > o.max_side_ratio * n as f64 {
            return Some(1e12 + larger * 1e3 + cost);
        }
        Some(cost)
    }

    /// Exact tally by classifying every seg; stops early once the splits alone exceed `limit`.
    fn tally(&self, part: &Part, segs: &[WorkSeg], limit: f64) -> Option<Tally> {
        let mut t = Tally::default();
        let w = self.options.split_weight;
        for ws in segs {
            match part.side(ws.a, ws.b) {
                SegSide::Front => t.front += 1,
                SegSide::Back => t.back += 1,
                SegSide::Split => {
                    t.splits += 1;
                    t.front += 1;
                    t.back += 1;
                    if t.splits as f64 * w > limit {
                        return None;
                    }
                }
            }
        }
        Some(t)
    }

    /// Choose the partition line, or `None` if the set is convex.
    ///
    /// Every distinct seg line is a candidate. Axis-aligned ones (most of a Doom map) are
    /// evaluated from sorted extents in O(log n) each; diagonal ones by classifying every seg,
    /// sampled evenly down to `max_candidates` on large sets. If no candidate divides the set, a
    /// full exact scan decides whether it really is convex. Only a set known not to be convex
    /// is also offered axis-aligned lines through its integer vertex coordinates.
    fn choose(&self, segs: &[WorkSeg], ext: &mut Extents) -> Option<Line2> {
        let n = segs.len();
        // Equal costs are decided by a key that moving, turning or scaling the map does not
        // change (the lowest index of a seg on the candidate line), not by the order candidates
        // are met in, which follows their axis and coordinate: so a map compiles to the same
        // tree wherever it lies (the suite's invariance property test).
        let mut best: Option<(f64, Line2, u64)> = None;
        let consider = |cost: Option<f64>, line: Line2, key: u64, best: &mut Option<(f64, Line2, u64)>| {
            if let Some(c) = cost {
                if best.is_none_or(|b| c < b.0 || (c == b.0 && key < b.2)) {
                    *best = Some((c, line, key));
                }
            }
        };
        let fast = n > 8;
        if fast {
            ext.fill(segs);
            ext.lines.clear();
            ext.diagonal.clear();
            for (i, ws) in segs.iter().enumerate() {
                let dir = self.line_dir(&ws.seg);
                if dir.x == 0.0 || dir.y == 0.0 {
                    let ax = usize::from(dir.x != 0.0);
                    // Same direction as the +axis orientation? (vertical: +y, horizontal: +x)
                    let positive = if ax == 0 { dir.y > 0.0 } else { dir.x > 0.0 };
                    ext.lines.push((ax as u8, ws.a[ax].to_bits(), i as u32, positive));
                } else {
                    ext.diagonal.push(i as u32);
                }
            }
            // One candidate per diagonal linedef: the first of its segs in the set.
            ext.diagonal.sort_unstable_by_key(|&i| (segs[i as usize].seg.line, i));
            ext.diagonal.dedup_by_key(|i| segs[*i as usize].seg.line);
            ext.diagonal.sort_unstable();
            ext.lines.sort_unstable_by_key(|l| (l.0, l.1, l.2));
            // (binary_search below relies on this order)
            let mut k = 0;
            while k < ext.lines.len() {
                let (ax, bits) = (ext.lines[k].0 as usize, ext.lines[k].1);
                let mut end = k;
                let (mut pos, mut neg) = (0usize, 0usize);
                while end < ext.lines.len() && ext.lines[end].0 as usize == ax && ext.lines[end].1 == bits {
                    if ext.lines[end].3 {
                        pos += 1;
                    } else {
                        neg += 1;
                    }
                    end += 1;
                }
                let first = &segs[ext.lines[k].2 as usize];
                let line = self.line_of(&first.seg);
                let line_positive = ext.lines[k].3;
                let (same, opposite) = if line_positive { (pos, neg) } else { (neg, pos) };
                let (below, above) = ext.counts(ax, f64::from_bits(bits));
                let on = same + opposite;
                let (less, greater) = (below.saturating_sub(on), above.saturating_sub(on));
                let splits = n.saturating_sub(less + greater + on);
                // The front is where n·p − c > 0: "greater" along the axis when the normal's
                // component is positive (a vertical line running +y, a horizontal one running −x).
                let normal_positive = line.normal()[ax] > 0.0;
                let (f, b) = if normal_positive { (greater, less) } else { (less, greater) };
                let t = Tally { front: f + same + splits, back: b + opposite + splits, splits };
                consider(self.cost_of(t, n), line, u64::from(ext.lines[k].2), &mut best);
                k = end;
            }
            let cap = self.options.max_candidates.max(1);
            let step = ext.diagonal.len().div_ceil(cap).max(1);
            for &i in ext.diagonal.iter().step_by(step) {
                let line = self.line_of(&segs[i as usize].seg);
                let limit = best.map_or(f64::INFINITY, |b| b.0);
                let t = self.tally(&Part::new(line), segs, limit);
                consider(t.and_then(|t| self.cost_of(t, n)), line, u64::from(i), &mut best);
            }
        }
        if best.is_none() {
            let mut tried: Vec<u32> = Vec::new();
            for (i, ws) in segs.iter().enumerate() {
                if tried.contains(&ws.seg.line) {
                    continue;
                }
                tried.push(ws.seg.line);
                let line = self.line_of(&ws.seg);
                let limit = best.map_or(f64::INFINITY, |b| b.0);
                let t = self.tally(&Part::new(line), segs, limit);
                consider(t.and_then(|t| self.cost_of(t, n)), line, i as u64, &mut best);
            }
        }
        if best.is_some() && self.options.vertex_lines {
            // Axis-aligned lines through integer vertex coordinates that no seg lies on: they can
            // divide clusters (pillars, alcoves) along a gap at little cost.
            if !fast {
                ext.fill(segs);
            }
            for ax in 0..2 {
                for &(v, first_seg) in &ext.coords[ax] {
                    if fast && ext.lines.binary_search_by_key(&(ax as u8, v.to_bits()), |l| (l.0, l.1)).is_ok() {
                        continue; // a seg lies on this line: it was a seg-line candidate
                    }
                    let (below, above) = ext.counts(ax, v);
                    let splits = n.saturating_sub(below + above);
                    let line = if ax == 0 {
                        Line2::new(DVec2::new(v, 0.0), DVec2::new(0.0, 1.0))
                    } else {
                        Line2::new(DVec2::new(0.0, v), DVec2::new(1.0, 0.0))
                    };
                    // +y vertical: front is greater x; +x horizontal: front is smaller y.
                    let (f, b) = if ax == 0 { (above, below) } else { (below, above) };
                    let t = if fast {
                        Tally { front: f + splits, back: b + splits, splits }
                    } else {
                        let limit = best.map_or(f64::INFINITY, |b| b.0);
                        match self.tally(&Part::new(line), segs, limit) {
                            Some(t) => t,
                            None => continue,
                        }
                    };
                    // After every seg line on ties (their keys are seg indices).
                    consider(self.cost_of(t, n), line, (1 << 32) + u64::from(first_seg), &mut best);
                }
            }
        }
        best.map(|b| b.1)
    }

    /// Direction of a seg's linedef line, oriented like the seg.
    fn line_dir(&self, s: &Seg) -> DVec2 {
        let l = &self.map.lines[s.line as usize];
        let d = self.map.vertex(l.v2) - self.map.vertex(l.v1);
        if s.side == 0 {
            d
        } else {
            -d
        }
    }

    /// The full linedef line of a seg (exact original vertices), oriented like the seg.
    fn line_of(&self, s: &Seg) -> Line2 {
        let l = &self.map.lines[s.line as usize];
        let (a, b) = (self.map.vertex(l.v1), self.map.vertex(l.v2));
        if s.side == 0 {
            Line2::through(a, b)
        } else {
            Line2::through(b, a)
        }
    }

    fn split_vertex(&mut self, s: &Seg, part: &Line2) -> u32 {
        // Intersect the partition with the linedef's own line, from its exact original vertices.
        let l = &self.map.lines[s.line as usize];
        let (a, b) = (self.map.vertex(l.v1), self.map.vertex(l.v2));
        let p = part.intersect_segment(a, b).unwrap_or((self.p(s.start) + self.p(s.end)) * 0.5);
        if let Some(v) = self.grid.find(p, &self.vertices) {
            return v;
        }
        let v = self.vertices.len() as u32;
        self.vertices.push(p);
        self.grid.insert(p, v);
        v
    }

    fn build(&mut self, segs: Vec<WorkSeg>) -> PartitionChild {
        let mut ext = std::mem::take(&mut self.extents);
        let chosen = self.choose(&segs, &mut ext);
        self.extents = ext;
        let Some(line) = chosen else {
            return self.make_subsector(segs);
        };
        let part = Part::new(line);
        let mut front = Vec::with_capacity(segs.len() / 2 + 1);
        let mut back = Vec::with_capacity(segs.len() / 2 + 1);
        for ws in segs {
            match part.side(ws.a, ws.b) {
                SegSide::Front => front.push(ws),
                SegSide::Back => back.push(ws),
                SegSide::Split => {
                    let s = ws.seg;
                    let v = self.split_vertex(&s, &line);
                    let pv = self.p(v);
                    let len = (pv - ws.a).length();
                    let first = WorkSeg { seg: Seg { end: v, ..s }, a: ws.a, b: pv };
                    let second = WorkSeg { seg: Seg { start: v, offset: s.offset + len, ..s }, a: pv, b: ws.b };
                    self.splits += 1;
                    let start_front = classify(part.n.dot(ws.a) - part.c) == Side::Front;
                    let (f, bk) = if start_front { (first, second) } else { (second, first) };
                    front.push(f);
                    back.push(bk);
                }
            }
        }
        let line = part.line;
        // Reserve this node's slot after its children, so the root ends up last (Doom order).
        let f = self.build(front);
        let b = self.build(back);
        let idx = self.nodes.len() as u32;
        self.nodes.push(PartitionNode { line, children: [f, b] });
        PartitionChild::Node(idx)
    }

    fn make_subsector(&mut self, segs: Vec<WorkSeg>) -> PartitionChild {
        let first = self.out_segs.len() as u32;
        // Order segs around the subsector (clockwise, by angle about the centroid) so that
        // consumers see a boundary walk, as Doom's subsectors do.
        let mut c = DVec2::ZERO;
        for ws in &segs {
            c += self.p(ws.seg.start) + self.p(ws.seg.end);
        }
        c /= (segs.len() * 2) as f64;
        let mut keyed: Vec<(f64, Seg)> = segs
            .iter()
            .map(|ws| {
                let m = (self.p(ws.seg.start) + self.p(ws.seg.end)) * 0.5 - c;
                (-m.y.atan2(m.x), ws.seg)
            })
            .collect();
        keyed.sort_by(|a, b| a.0.total_cmp(&b.0));
        let sector = keyed.first().map_or(0, |k| k.1.sector);
        for (_, s) in keyed {
            self.out_segs.push(s);
        }
        let idx = self.subsectors.len() as u32;
        self.subsectors.push(Subsector { first_seg: first, seg_count: segs.len() as u32, sector });
        PartitionChild::Subsector(idx)
    }
}

/// True if every seg lies on or in front of every other seg's line (the convexity a leaf needs).
#[must_use]
pub fn segs_convex(vertices: &[DVec2], segs: &[Seg]) -> bool {
    segs.iter().all(|a| {
        let la = Line2::through(vertices[a.start as usize], vertices[a.end as usize]);
        segs.iter().all(|b| {
            let pa = vertices[b.start as usize];
            let pb = vertices[b.end as usize];
            let da = la.distance(pa);
            let db = la.distance(pb);
            let collinear_opposite =
                da.abs() <= PLANE_EPSILON && db.abs() <= PLANE_EPSILON && la.dir.dot(pb - pa) < 0.0;
            da >= -PLANE_EPSILON && db >= -PLANE_EPSILON && !collinear_opposite
        })
    })
}
