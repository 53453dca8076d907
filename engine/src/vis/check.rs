//! Holding a PVS to ground truth: seeded random rays (conservativeness) and ray-cast spheres
//! (tightness).

use glam::DVec3;
use serde::Serialize;

use crate::level::query::Ray;
use crate::level::Level;
use crate::rng::Rng;

/// One PVS miss: a ray from `origin` in cluster `from` reached `leaf` in cluster `to`, which the
/// PVS marks invisible.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Miss {
    pub origin: [f64; 3],
    pub dir: [f64; 3],
    pub from: u32,
    pub to: u32,
    pub leaf: u32,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct RayCheck {
    pub rays: usize,
    /// Leaves entered by all rays (before they hit a face or solid).
    pub leaves_entered: usize,
    pub misses: usize,
    /// The first few misses.
    pub examples: Vec<Miss>,
}

/// Cast `rays` seeded random rays from random points in open leaves; every open leaf a ray
/// enters before it hits a face or solid must be in the PVS of the origin's cluster.
#[must_use]
pub fn check_rays(level: &Level, rays: usize, seed: u64) -> RayCheck {
    let mut out = RayCheck { rays, ..RayCheck::default() };
    let Some(pvs) = &level.pvs else { return out };
    let origins = crate::level::sample::random_points(level, rays.div_ceil(4).max(1), seed);
    if origins.is_empty() {
        return out;
    }
    let mut rng = Rng::new(seed ^ 0x9e37_79b9_7f4a_7c15);
    let mut stack = Vec::new();
    let mut leaves = Vec::new();
    let mut row = Vec::new();
    let span = level.bounds.size().length() * 2.0 + 1.0;
    for i in 0..rays {
        let origin = origins[i % origins.len()];
        let dir = random_direction(&mut rng);
        let from_leaf = level.point_leaf(origin);
        let from = level.leaves[from_leaf as usize].cluster;
        if from == u32::MAX {
            continue;
        }
        // Stop at the first face hit (2D levels have floors and walls inside their leaves).
        let t_hit = level.first_hit(&Ray::segment(origin, dir, span), &mut stack).map_or(span, |h| h.1);
        level.leaves_along(origin, dir, t_hit, &mut leaves);
        pvs.row_into(from, &mut row);
        for &l in &leaves {
            out.leaves_entered += 1;
            let to = level.leaves[l as usize].cluster;
            if to == u32::MAX || row.get(to as usize / 8).is_some_and(|b| b >> (to % 8) & 1 != 0) {
                continue;
            }
            out.misses += 1;
            if out.examples.len() < 8 {
                out.examples.push(Miss { origin: origin.to_array(), dir: dir.to_array(), from, to, leaf: l });
            }
        }
    }
    out
}

fn random_direction(rng: &mut Rng) -> DVec3 {
    loop {
        let v = DVec3::new(rng.unit() * 2.0 - 1.0, rng.unit() * 2.0 - 1.0, rng.unit() * 2.0 - 1.0);
        let l = v.length_squared();
        if l > 1e-6 && l <= 1.0 {
            return v / l.sqrt();
        }
    }
}

/// Tightness at sampled camera points: the faces a dense sphere of rays actually hits, over the
/// faces of the leaves whose clusters the PVS admits. 1.0 would be a perfect PVS; ray sampling
/// misses tiny faces, so the figure slightly understates tightness (the same way for every PVS).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Tightness {
    pub cameras: usize,
    pub rays_per_camera: usize,
    pub mean_faces_admitted: f64,
    pub mean_faces_seen: f64,
    /// Mean over cameras of seen / admitted.
    pub ratio: f64,
}

/// Measure [`Tightness`] of the level's PVS (or of no PVS: every face admitted) at `cameras`
/// seeded points with a `w`×`h` latitude-longitude sphere of rays each.
#[must_use]
pub fn tightness(level: &Level, cameras: usize, seed: u64, w: usize, h: usize) -> Tightness {
    let cams = crate::level::sample::random_viewpoints(level, cameras, seed);
    let mut t = Tightness { cameras: cams.len(), rays_per_camera: w * h, ..Tightness::default() };
    let mut stack = Vec::new();
    let span = level.bounds.size().length() * 2.0 + 1.0;
    let mut seen = vec![false; level.faces.len()];
    for cam in &cams {
        let o = cam.position;
        seen.fill(false);
        let mut n_seen = 0usize;
        for j in 0..h {
            // Equal-area rows: z uniform in (-1, 1).
            let z = 1.0 - 2.0 * (j as f64 + 0.5) / h as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            for i in 0..w {
                let a = std::f64::consts::TAU * (i as f64 + 0.5) / w as f64;
                let dir = DVec3::new(r * a.cos(), r * a.sin(), z);
                if let Some((f, _)) = level.first_hit(&Ray::segment(o, dir, span), &mut stack) {
                    if !seen[f as usize] {
                        seen[f as usize] = true;
                        n_seen += 1;
                    }
                }
            }
        }
        let from = level.leaves[level.point_leaf(o) as usize].cluster;
        let row = level.pvs.as_ref().filter(|_| from != u32::MAX).map(|p| p.row(from));
        let admitted: usize = level
            .leaves
            .iter()
            .filter(|l| {
                l.contents.is_open()
                    && row.as_ref().is_none_or(|r| l.cluster != u32::MAX && r.contains(l.cluster as usize))
            })
            .map(|l| l.face_count as usize)
            .sum();
        t.mean_faces_admitted += admitted as f64;
        t.mean_faces_seen += n_seen as f64;
        t.ratio += if admitted == 0 { 1.0 } else { n_seen as f64 / admitted as f64 };
    }
    let n = cams.len().max(1) as f64;
    t.mean_faces_admitted /= n;
    t.mean_faces_seen /= n;
    t.ratio /= n;
    t
}
