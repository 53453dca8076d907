//! Stage: convex subsector polygons and their minisegs. Each leaf's region (the map bounds cut
//! by the partitions above it) is cut by its segs' lines; the result is the subsector's convex
//! floor polygon. Its edges that are not segs lie on partition lines: those are the minisegs, as
//! GL node builders emit them. Polygon vertices are welded to the shared vertex pool and every
//! vertex lying on another polygon's edge is inserted into it, so neighbouring polygons share
//! exact edges (no T-junctions). Entry point: [`build_subsectors`].

use crate::geom::grid::VertexGrid;
use std::time::Instant;

use glam::DVec2;

use super::nodes2d::{PartitionChild, PartitionTree};
use crate::geom::{Line2, Polygon2, PLANE_EPSILON};

/// What an edge of a subsector polygon is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EdgeKind {
    /// Part (or all) of this seg.
    Seg(u32),
    /// A closing edge along a partition line.
    Miniseg,
}

/// A subsector's convex floor polygon, clockwise (interior on the right of every edge, like
/// segs). `edges[i]` runs from `vertices[i]` to `vertices[(i + 1) % n]`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SubsectorPolygon {
    pub vertices: Vec<u32>,
    pub edges: Vec<EdgeKind>,
    /// The leaf's whole region (map bounds cut by the partitions), counterclockwise.
    pub region: Polygon2,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct SubsectorStats {
    pub polygons: usize,
    pub minisegs: usize,
    pub degenerate: usize,
    /// Segs not found on their subsector's boundary (should be zero on a valid map).
    pub segs_lost: usize,
    pub tjunctions_fixed: usize,
    pub time_ms: f64,
}

/// Compute every subsector's polygon. Appends new vertices to `bsp.vertices`.
pub fn build_subsectors(bsp: &mut PartitionTree) -> (Vec<SubsectorPolygon>, SubsectorStats) {
    let t0 = Instant::now();
    let mut stats = SubsectorStats::default();
    let mut polys = vec![SubsectorPolygon::default(); bsp.subsectors.len()];

    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for v in &bsp.vertices {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    let margin = 64.0;
    let world = Polygon2::rect(lo - margin, hi + margin);
    let mut grid = VertexGrid::new(64.0);
    for (i, v) in bsp.vertices.iter().enumerate() {
        grid.insert(*v, i as u32);
    }

    let mut stack: Vec<(PartitionChild, Polygon2)> = Vec::new();
    if let Some(root) = bsp.root {
        stack.push((root, world));
    }
    while let Some((child, region)) = stack.pop() {
        match child {
            PartitionChild::Node(n) => {
                let node = bsp.nodes[n as usize];
                stack.push((node.children[1], region.clip_back(&node.line)));
                stack.push((node.children[0], region.clip_front(&node.line)));
            }
            PartitionChild::Subsector(s) => {
                let ss = bsp.subsectors[s as usize];
                let segs = &bsp.segs[ss.first_seg as usize..(ss.first_seg + ss.seg_count) as usize];
                let mut poly = region.clone();
                for seg in segs {
                    let line = Line2::through(bsp.vertices[seg.start as usize], bsp.vertices[seg.end as usize]);
                    poly = poly.clip_front(&line);
                }
                poly.simplify();
                if poly.is_degenerate() {
                    stats.degenerate += 1;
                    polys[s as usize] = SubsectorPolygon { region, ..Default::default() };
                    continue;
                }
                // Weld to existing vertices: this subsector's seg endpoints first, then the pool.
                let mut idx: Vec<u32> = Vec::with_capacity(poly.points.len());
                for &p in poly.points.iter().rev() {
                    let own = segs
                        .iter()
                        .flat_map(|sg| [sg.start, sg.end])
                        .find(|&v| bsp.vertices[v as usize].distance(p) <= PLANE_EPSILON);
                    let v = own.or_else(|| grid.find(p, &bsp.vertices)).unwrap_or_else(|| {
                        let v = bsp.vertices.len() as u32;
                        bsp.vertices.push(p);
                        grid.insert(p, v);
                        v
                    });
                    if idx.last() != Some(&v) {
                        idx.push(v);
                    }
                }
                if idx.len() > 1 && idx.first() == idx.last() {
                    idx.pop();
                }
                polys[s as usize] = SubsectorPolygon { vertices: idx, edges: Vec::new(), region };
            }
        }
    }

    // Insert every polygon vertex and seg endpoint that lies on a polygon's edge (T-junctions,
    // and collinear seg ends the clipping had no reason to keep).
    let mut used = VertexGrid::new(64.0);
    let mut seen = vec![false; bsp.vertices.len()];
    let seg_ends = bsp.segs.iter().flat_map(|s| [s.start, s.end]);
    for v in polys.iter().flat_map(|p| p.vertices.iter().copied()).chain(seg_ends) {
        if !std::mem::replace(&mut seen[v as usize], true) {
            used.insert(bsp.vertices[v as usize], v);
        }
    }
    for p in &mut polys {
        let n = p.vertices.len();
        if n < 3 {
            continue;
        }
        let mut out = Vec::with_capacity(n);
        for i in 0..n {
            let a = p.vertices[i];
            let b = p.vertices[(i + 1) % n];
            out.push(a);
            let on = used.on_segment(a, b, &bsp.vertices);
            stats.tjunctions_fixed += on.len();
            out.extend(on);
        }
        p.vertices = out;
    }

    // Classify each edge: a seg of this subsector that contains it, or a miniseg.
    for (s, p) in polys.iter_mut().enumerate() {
        let n = p.vertices.len();
        if n < 3 {
            continue;
        }
        stats.polygons += 1;
        let ss = bsp.subsectors[s];
        let segs = ss.first_seg..ss.first_seg + ss.seg_count;
        let mut covered = vec![0.0f64; ss.seg_count as usize];
        p.edges = (0..n)
            .map(|i| {
                let a = bsp.vertices[p.vertices[i] as usize];
                let b = bsp.vertices[p.vertices[(i + 1) % n] as usize];
                for si in segs.clone() {
                    let seg = &bsp.segs[si as usize];
                    let (sa, sb) = (bsp.vertices[seg.start as usize], bsp.vertices[seg.end as usize]);
                    if segment_contains(sa, sb, a, b) {
                        covered[(si - ss.first_seg) as usize] += a.distance(b);
                        return EdgeKind::Seg(si);
                    }
                }
                stats.minisegs += 1;
                EdgeKind::Miniseg
            })
            .collect();
        for (k, si) in segs.enumerate() {
            let seg = &bsp.segs[si as usize];
            let len = bsp.vertices[seg.start as usize].distance(bsp.vertices[seg.end as usize]);
            if (covered[k] - len).abs() > 1e-6 * len.max(1.0) {
                stats.segs_lost += 1;
            }
        }
    }
    stats.time_ms = t0.elapsed().as_secs_f64() * 1e3;
    (polys, stats)
}

/// True if the directed segment `a`–`b` lies within `sa`–`sb`, in the same direction.
fn segment_contains(sa: DVec2, sb: DVec2, a: DVec2, b: DVec2) -> bool {
    let line = Line2::through(sa, sb);
    if line.distance(a).abs() > PLANE_EPSILON || line.distance(b).abs() > PLANE_EPSILON {
        return false;
    }
    let d = sb - sa;
    if d.dot(b - a) <= 0.0 {
        return false;
    }
    let len2 = d.length_squared();
    let ta = (a - sa).dot(d) / len2;
    let tb = (b - sa).dot(d) / len2;
    let tol = PLANE_EPSILON / len2.sqrt();
    ta >= -tol && tb <= 1.0 + tol
}
