//! Stage: remove T-junctions. Wherever a vertex of one face lies inside an edge of another, the
//! vertex is inserted into that edge. Neighbouring faces then share exact edges, so the
//! rasterizer's fill rule (which is exact for shared edges) leaves no cracks. Entry point:
//! [`fix_tjunctions`].

use std::collections::HashMap;
use std::time::Instant;

use glam::DVec3;

use super::LevelBuilder;
use crate::geom::grid::for_each_in_box3;
use crate::geom::PLANE_EPSILON;

#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct TjuncStats {
    pub(crate) inserted: usize,
    pub(crate) time_ms: f64,
}

/// Insert every face vertex lying strictly inside another face's edge into that edge.
pub(crate) fn fix_tjunctions(lb: &mut LevelBuilder) -> TjuncStats {
    let t0 = Instant::now();
    let cell = 64.0;
    let key = |p: DVec3| ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64, (p.z / cell).floor() as i64);
    let mut grid: HashMap<(i64, i64, i64), Vec<u32>> = HashMap::new();
    let mut used = vec![false; lb.vertices.len()];
    for &v in &lb.face_vertices {
        if !std::mem::replace(&mut used[v as usize], true) {
            grid.entry(key(lb.vertices[v as usize])).or_default().push(v);
        }
    }
    let mut inserted = 0usize;
    let mut new_fv = Vec::with_capacity(lb.face_vertices.len() + lb.face_vertices.len() / 4);
    let mut found: Vec<(f64, u32)> = Vec::new();
    for f in &mut lb.faces {
        let verts = &lb.face_vertices[f.first_vertex as usize..(f.first_vertex + f.vertex_count) as usize];
        let first = new_fv.len() as u32;
        let n = verts.len();
        for i in 0..n {
            let (a, b) = (verts[i], verts[(i + 1) % n]);
            new_fv.push(a);
            let (pa, pb) = (lb.vertices[a as usize], lb.vertices[b as usize]);
            let d = pb - pa;
            let len2 = d.length_squared();
            if len2 == 0.0 {
                continue;
            }
            let lo = key(pa.min(pb) - DVec3::splat(PLANE_EPSILON));
            let hi = key(pa.max(pb) + DVec3::splat(PLANE_EPSILON));
            found.clear();
            for_each_in_box3(&grid, lo, hi, |c| {
                for &v in c {
                    if v == a || v == b {
                        continue;
                    }
                    let p = lb.vertices[v as usize];
                    let t = (p - pa).dot(d) / len2;
                    if t <= 0.0 || t >= 1.0 {
                        continue;
                    }
                    let off = (pa + d * t).distance(p);
                    if off <= PLANE_EPSILON && p.distance(pa) > PLANE_EPSILON && p.distance(pb) > PLANE_EPSILON {
                        found.push((t, v));
                    }
                }
            });
            found.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
            let mut last: Option<DVec3> = None;
            for &(_, v) in &found {
                let p = lb.vertices[v as usize];
                if last.is_some_and(|q| q.distance(p) <= PLANE_EPSILON) {
                    continue;
                }
                last = Some(p);
                new_fv.push(v);
                inserted += 1;
            }
        }
        f.first_vertex = first;
        f.vertex_count = new_fv.len() as u32 - first;
    }
    lb.face_vertices = new_fv;
    TjuncStats { inserted, time_ms: t0.elapsed().as_secs_f64() * 1e3 }
}
