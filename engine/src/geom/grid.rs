//! A uniform grid of 2D vertex indices, for welding vertices and finding the vertices that lie
//! on a segment (T-junctions) without comparing every pair.

use std::collections::HashMap;

use glam::DVec2;

use super::{Line2, PLANE_EPSILON};

/// A uniform grid of vertex indices for welding and on-edge queries.
pub(crate) struct VertexGrid {
    cell: f64,
    cells: HashMap<(i64, i64), Vec<u32>>,
}

impl VertexGrid {
    pub(crate) fn new(cell: f64) -> Self {
        Self { cell, cells: HashMap::new() }
    }

    fn key(&self, p: DVec2) -> (i64, i64) {
        ((p.x / self.cell).floor() as i64, (p.y / self.cell).floor() as i64)
    }

    pub(crate) fn insert(&mut self, p: DVec2, v: u32) {
        let k = self.key(p);
        self.cells.entry(k).or_default().push(v);
    }

    /// The lowest-numbered vertex within the epsilon of `p`.
    pub(crate) fn find(&self, p: DVec2, vertices: &[DVec2]) -> Option<u32> {
        let lo = self.key(p - PLANE_EPSILON);
        let hi = self.key(p + PLANE_EPSILON);
        let mut best: Option<u32> = None;
        for x in lo.0..=hi.0 {
            for y in lo.1..=hi.1 {
                if let Some(c) = self.cells.get(&(x, y)) {
                    for &v in c {
                        if vertices[v as usize].distance(p) <= PLANE_EPSILON && best.is_none_or(|b| v < b) {
                            best = Some(v);
                        }
                    }
                }
            }
        }
        best
    }

    /// Vertices strictly inside segment `a`–`b` (within the epsilon of it), ordered from `a`.
    pub(crate) fn on_segment(&self, a: u32, b: u32, vertices: &[DVec2]) -> Vec<u32> {
        let (pa, pb) = (vertices[a as usize], vertices[b as usize]);
        let lo = self.key(pa.min(pb) - PLANE_EPSILON);
        let hi = self.key(pa.max(pb) + PLANE_EPSILON);
        let d = pb - pa;
        let len2 = d.length_squared();
        if len2 == 0.0 {
            return Vec::new();
        }
        let line = Line2::through(pa, pb);
        let mut found: Vec<(f64, u32)> = Vec::new();
        for_each_in_box2(&self.cells, lo, hi, |c| {
            for &v in c {
                if v == a || v == b {
                    continue;
                }
                let p = vertices[v as usize];
                if p.distance(pa) <= PLANE_EPSILON || p.distance(pb) <= PLANE_EPSILON {
                    continue;
                }
                let t = (p - pa).dot(d) / len2;
                if t > 0.0 && t < 1.0 && line.distance(p).abs() <= PLANE_EPSILON {
                    found.push((t, v));
                }
            }
        });
        found.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        // One vertex per position: the lowest index of any that coincide.
        let mut out: Vec<u32> = Vec::with_capacity(found.len());
        for (_, v) in found {
            match out.last() {
                Some(&last) if vertices[last as usize].distance(vertices[v as usize]) <= PLANE_EPSILON => {}
                _ => out.push(v),
            }
        }
        out
    }
}

/// Call `visit` with the vertex list of every occupied cell in the box of cells `lo..=hi`: by
/// enumerating the box when it has no more cells than the grid has occupied ones, else by
/// scanning the occupied cells. The work is proportional to what the box can hold, never to
/// its empty area (a 10^9-unit edge crosses 10^7 empty cells). Visiting order is unspecified.
pub(crate) fn for_each_in_box2(
    cells: &HashMap<(i64, i64), Vec<u32>>,
    lo: (i64, i64),
    hi: (i64, i64),
    mut visit: impl FnMut(&[u32]),
) {
    let span = |a: i64, b: i64| (b.saturating_sub(a) as u64).saturating_add(1);
    if span(lo.0, hi.0).saturating_mul(span(lo.1, hi.1)) <= cells.len() as u64 {
        for x in lo.0..=hi.0 {
            for y in lo.1..=hi.1 {
                if let Some(c) = cells.get(&(x, y)) {
                    visit(c);
                }
            }
        }
    } else {
        for (k, c) in cells {
            if (lo.0..=hi.0).contains(&k.0) && (lo.1..=hi.1).contains(&k.1) {
                visit(c);
            }
        }
    }
}

/// [`for_each_in_box2`] in 3D.
pub(crate) fn for_each_in_box3(
    cells: &HashMap<(i64, i64, i64), Vec<u32>>,
    lo: (i64, i64, i64),
    hi: (i64, i64, i64),
    mut visit: impl FnMut(&[u32]),
) {
    let span = |a: i64, b: i64| (b.saturating_sub(a) as u64).saturating_add(1);
    let volume = span(lo.0, hi.0).saturating_mul(span(lo.1, hi.1)).saturating_mul(span(lo.2, hi.2));
    if volume <= cells.len() as u64 {
        for x in lo.0..=hi.0 {
            for y in lo.1..=hi.1 {
                for z in lo.2..=hi.2 {
                    if let Some(c) = cells.get(&(x, y, z)) {
                        visit(c);
                    }
                }
            }
        }
    } else {
        for (k, c) in cells {
            if (lo.0..=hi.0).contains(&k.0) && (lo.1..=hi.1).contains(&k.1) && (lo.2..=hi.2).contains(&k.2) {
                visit(c);
            }
        }
    }
}
