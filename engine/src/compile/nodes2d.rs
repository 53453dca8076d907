//! Stage: the 2D node builder. Lines become segs; partitions are chosen by a cost that weighs
//! splits against balance; segs are split at exact (f64) intersections; the leaves are convex
//! sets of segs (subsectors). Entry point: [`build_nodes`].

use std::collections::HashMap;
use std::time::Instant;

use glam::DVec2;

use crate::geom::{classify, Line2, Side, PLANE_EPSILON};
use crate::source::Map2D;

/// Weights of the partition cost `splits * split_weight + |front - back| * balance_weight`,
/// minus a bonus for axis-aligned partitions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeOptions {
    pub split_weight: f64,
    pub balance_weight: f64,
    /// Subtracted from the cost of a horizontal or vertical partition, per seg in the set.
    pub axis_bonus: f64,
    /// Seg sets larger than this are partitioned by the best of a sample of candidate lines
    /// (evenly spaced through the set) instead of every line.
    pub max_candidates: usize,
}

impl Default for NodeOptions {
    fn default() -> Self {
        Self { split_weight: 8.0, balance_weight: 1.0, axis_bonus: 0.0, max_candidates: 64 }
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
pub enum Child2 {
    Node(u32),
    Subsector(u32),
}

/// A partition: `children[0]` is the front (right of `line.dir`), `children[1]` the back.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Node2 {
    pub line: Line2,
    pub children: [Child2; 2],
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
pub struct Bsp2 {
    pub vertices: Vec<DVec2>,
    pub segs: Vec<Seg>,
    pub nodes: Vec<Node2>,
    pub subsectors: Vec<Subsector>,
    pub root: Option<Child2>,
    pub stats: NodeStats,
}

impl Bsp2 {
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
                Child2::Subsector(s) => depths[s as usize] = d,
                Child2::Node(n) => {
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
pub fn build_nodes(map: &Map2D, options: &NodeOptions) -> Bsp2 {
    let t0 = Instant::now();
    let mut b = Builder {
        map,
        options: *options,
        vertices: map.vertices.iter().map(|&(x, y)| DVec2::new(x, y)).collect(),
        out_segs: Vec::new(),
        nodes: Vec::new(),
        subsectors: Vec::new(),
        splits: 0,
        split_vertices: HashMap::new(),
        partition_id: 0,
    };
    let mut segs = Vec::with_capacity(map.lines.len() * 2);
    for (i, l) in map.lines.iter().enumerate() {
        segs.push(WorkSeg {
            seg: Seg {
                start: l.v1,
                end: l.v2,
                line: i as u32,
                side: 0,
                sector: l.front.sector,
                back_sector: l.back.as_ref().map(|s| s.sector),
                offset: 0.0,
            },
        });
        if let Some(back) = &l.back {
            segs.push(WorkSeg {
                seg: Seg {
                    start: l.v2,
                    end: l.v1,
                    line: i as u32,
                    side: 1,
                    sector: back.sector,
                    back_sector: Some(l.front.sector),
                    offset: 0.0,
                },
            });
        }
    }
    let root = b.build(segs);
    let mut bsp = Bsp2 {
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

#[derive(Clone, Copy, Debug)]
struct WorkSeg {
    seg: Seg,
}

struct Builder<'a> {
    map: &'a Map2D,
    options: NodeOptions,
    vertices: Vec<DVec2>,
    out_segs: Vec<Seg>,
    nodes: Vec<Node2>,
    subsectors: Vec<Subsector>,
    splits: usize,
    /// (linedef, partition) → the split vertex, so both sides of a linedef split by the same
    /// partition share one vertex.
    split_vertices: HashMap<(u32, u32), u32>,
    partition_id: u32,
}

/// How a seg lies relative to a candidate partition.
#[derive(Clone, Copy, PartialEq, Eq)]
enum SegSide {
    Front,
    Back,
    Split,
}

impl Builder<'_> {
    fn p(&self, v: u32) -> DVec2 {
        self.vertices[v as usize]
    }

    fn side_of(&self, part: &Line2, s: &Seg) -> SegSide {
        let a = classify(part.distance(self.p(s.start)));
        let b = classify(part.distance(self.p(s.end)));
        match (a, b) {
            (Side::On, Side::On) => {
                // Collinear: same direction goes front, opposite goes back.
                let d = self.p(s.end) - self.p(s.start);
                if d.dot(part.dir) > 0.0 {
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

    /// Cost of partitioning `segs` by `part`, or `None` if it leaves one side empty.
    fn cost(&self, part: &Line2, segs: &[WorkSeg], best: f64) -> Option<f64> {
        let (mut front, mut back, mut splits) = (0usize, 0usize, 0usize);
        let o = &self.options;
        let axial = part.dir.x == 0.0 || part.dir.y == 0.0;
        let bonus = if axial { o.axis_bonus * segs.len() as f64 } else { 0.0 };
        for ws in segs {
            match self.side_of(part, &ws.seg) {
                SegSide::Front => front += 1,
                SegSide::Back => back += 1,
                SegSide::Split => {
                    splits += 1;
                    front += 1;
                    back += 1;
                    if splits as f64 * o.split_weight - bonus > best {
                        return None;
                    }
                }
            }
        }
        if front == 0 || back == 0 {
            return None;
        }
        Some(splits as f64 * o.split_weight + (front as f64 - back as f64).abs() * o.balance_weight - bonus)
    }

    /// Choose the partition line, or `None` if the set is convex.
    fn choose(&self, segs: &[WorkSeg]) -> Option<Line2> {
        let n = segs.len();
        let mut best: Option<(f64, Line2)> = None;
        let mut tried_lines: Vec<u32> = Vec::new();
        let k = self.options.max_candidates;
        if k > 0 && n > k {
            for j in 0..k {
                self.consider(segs, j * n / k, &mut tried_lines, &mut best);
            }
            if let Some(b) = best {
                return Some(b.1);
            }
            tried_lines.clear();
        }
        for i in 0..n {
            self.consider(segs, i, &mut tried_lines, &mut best);
        }
        best.map(|b| b.1)
    }

    fn consider(&self, segs: &[WorkSeg], i: usize, tried_lines: &mut Vec<u32>, best: &mut Option<(f64, Line2)>) {
        let s = &segs[i].seg;
        if tried_lines.contains(&s.line) {
            return;
        }
        tried_lines.push(s.line);
        let part = self.line_of(s);
        let limit = best.map_or(f64::INFINITY, |b| b.0);
        if let Some(c) = self.cost(&part, segs, limit) {
            if best.is_none_or(|b| c < b.0) {
                *best = Some((c, part));
            }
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
        let key = (s.line, self.partition_id);
        if let Some(&v) = self.split_vertices.get(&key) {
            return v;
        }
        // Intersect the partition with the linedef's own line, from its exact original vertices.
        let l = &self.map.lines[s.line as usize];
        let (a, b) = (self.map.vertex(l.v1), self.map.vertex(l.v2));
        let p = part.intersect_segment(a, b).unwrap_or((self.p(s.start) + self.p(s.end)) * 0.5);
        let v = self.vertices.len() as u32;
        self.vertices.push(p);
        self.split_vertices.insert(key, v);
        v
    }

    fn build(&mut self, segs: Vec<WorkSeg>) -> Child2 {
        let Some(part) = self.choose(&segs) else {
            return self.make_subsector(segs);
        };
        self.partition_id += 1;
        let mut front = Vec::with_capacity(segs.len() / 2 + 1);
        let mut back = Vec::with_capacity(segs.len() / 2 + 1);
        for ws in segs {
            match self.side_of(&part, &ws.seg) {
                SegSide::Front => front.push(ws),
                SegSide::Back => back.push(ws),
                SegSide::Split => {
                    let s = ws.seg;
                    let v = self.split_vertex(&s, &part);
                    let len = (self.p(v) - self.p(s.start)).length();
                    let first = Seg { end: v, ..s };
                    let second = Seg { start: v, offset: s.offset + len, ..s };
                    self.splits += 1;
                    let start_front = classify(part.distance(self.p(s.start))) == Side::Front;
                    let (f, bk) = if start_front { (first, second) } else { (second, first) };
                    front.push(WorkSeg { seg: f });
                    back.push(WorkSeg { seg: bk });
                }
            }
        }
        // Reserve this node's slot after its children, so the root ends up last (Doom order).
        let f = self.build(front);
        let b = self.build(back);
        let idx = self.nodes.len() as u32;
        self.nodes.push(Node2 { line: part, children: [f, b] });
        Child2::Node(idx)
    }

    fn make_subsector(&mut self, segs: Vec<WorkSeg>) -> Child2 {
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
        Child2::Subsector(idx)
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
