//! Seeded random points and viewpoints in a level's open space, for the PVS checks, the
//! renderer's comparisons and the tests. The same level and seed always give the same samples.

use glam::DVec3;

use super::Level;
use crate::rng::Rng;

/// A sampled eye: where, and which way (degrees; yaw 0 = +X counterclockwise, pitch up).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Viewpoint {
    pub position: DVec3,
    pub yaw: f64,
    pub pitch: f64,
}

/// How far every camera keeps from solid space (so the near plane never cuts a wall).
pub const CLEARANCE: f64 = 8.0;

/// The open leaves of a level (but the spare leaf 0) with their bounding-box volumes, to pick
/// from in proportion to volume.
pub struct OpenLeaves {
    leaves: Vec<(u32, f64)>,
    total: f64,
}

impl OpenLeaves {
    #[must_use]
    pub fn new(level: &Level) -> Self {
        let leaves: Vec<(u32, f64)> = level
            .leaves
            .iter()
            .enumerate()
            .filter(|(i, l)| *i != 0 && l.contents.is_open() && !l.bounds.is_empty())
            .map(|(i, l)| {
                let s = l.bounds.size();
                (i as u32, (s.x * s.y * s.z).max(0.0))
            })
            .filter(|&(_, v)| v > 0.0)
            .collect();
        let total = leaves.iter().map(|x| x.1).sum();
        Self { leaves, total }
    }

    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.leaves.is_empty() || self.total <= 0.0
    }

    /// A leaf chosen with probability proportional to its volume (not empty: see `is_empty`).
    pub fn pick(&self, rng: &mut Rng) -> u32 {
        let mut pick = rng.unit() * self.total;
        for &(i, v) in &self.leaves {
            if pick < v {
                return i;
            }
            pick -= v;
        }
        self.leaves[self.leaves.len() - 1].0
    }
}

/// `n` viewpoints at random points of open leaves (chosen by volume), each at least
/// [`CLEARANCE`] from solid space along every axis and diagonal, with random yaw and a pitch
/// in ±30°. The same level and seed always give the same cameras.
#[must_use]
pub fn random_viewpoints(level: &Level, n: usize, seed: u64) -> Vec<Viewpoint> {
    sample_viewpoints(level, n, seed, |rng, leaf, b| {
        let p = DVec3::new(rng.range(b.min.x, b.max.x), rng.range(b.min.y, b.max.y), rng.range(b.min.z, b.max.z));
        if level.point_leaf(p) != leaf || !clear_of_solid(level, p, CLEARANCE) {
            return None;
        }
        Some(Viewpoint { position: p, yaw: rng.range(0.0, 360.0), pitch: rng.range(-30.0, 30.0) })
    })
}

/// Doom's eye height above the floor (`VIEWHEIGHT`, 41 map units).
pub const EYE_HEIGHT: f64 = 41.0;

/// `n` viewpoints as a Doom player sees: at a random point of an open leaf's floor (leaves
/// chosen by volume), [`EYE_HEIGHT`] above it (at most 4 under the ceiling, as Doom clamps), at
/// least [`CLEARANCE`] from solid space, random yaw and level (pitch 0). For levels built from a
/// floor plan, whose open leaves span floor to ceiling; elsewhere "the floor" is the bottom of
/// the leaf's box and points that land outside it are skipped. The same level and seed always
/// give the same viewpoints.
#[must_use]
pub fn player_viewpoints(level: &Level, n: usize, seed: u64) -> Vec<Viewpoint> {
    sample_viewpoints(level, n, seed, |rng, leaf, b| {
        let z = (b.min.z + EYE_HEIGHT).min(b.max.z - 4.0);
        let p = DVec3::new(rng.range(b.min.x, b.max.x), rng.range(b.min.y, b.max.y), z);
        let yaw = rng.range(0.0, 360.0);
        if z <= b.min.z || level.point_leaf(p) != leaf || !clear_of_solid(level, p, CLEARANCE) {
            return None;
        }
        Some(Viewpoint { position: p, yaw, pitch: 0.0 })
    })
}

/// Up to `n` viewpoints, `place(rng, leaf, bounds)` trying one in an open leaf picked by volume
/// (`None`: try again), at most 2000 tries a viewpoint.
fn sample_viewpoints(
    level: &Level,
    n: usize,
    seed: u64,
    mut place: impl FnMut(&mut Rng, u32, &crate::geom::Aabb) -> Option<Viewpoint>,
) -> Vec<Viewpoint> {
    let mut rng = Rng::new(seed);
    let open = OpenLeaves::new(level);
    let mut out = Vec::with_capacity(n);
    if open.is_empty() {
        return out;
    }
    let mut attempts = 0usize;
    while out.len() < n && attempts < n * 2000 {
        attempts += 1;
        let leaf = open.pick(&mut rng);
        if let Some(v) = place(&mut rng, leaf, &level.leaves[leaf as usize].bounds) {
            out.push(v);
        }
    }
    out
}

/// True if the 26 points at distance `r` around `p` (box corners, edge and face centres) are all
/// in open leaves.
#[must_use]
pub fn clear_of_solid(level: &Level, p: DVec3, r: f64) -> bool {
    for dx in [-r, 0.0, r] {
        for dy in [-r, 0.0, r] {
            for dz in [-r, 0.0, r] {
                let q = p + DVec3::new(dx, dy, dz);
                if !level.leaves[level.point_leaf(q) as usize].contents.is_open() {
                    return false;
                }
            }
        }
    }
    true
}

/// `n` seeded random points of open leaves (leaves chosen by volume, points uniform in the leaf),
/// right up to the walls.
#[must_use]
pub fn random_points(level: &Level, n: usize, seed: u64) -> Vec<DVec3> {
    let mut rng = Rng::new(seed);
    let open = OpenLeaves::new(level);
    let mut out = Vec::with_capacity(n);
    if open.is_empty() {
        return out;
    }
    let mut attempts = 0usize;
    while out.len() < n && attempts < n * 1000 {
        attempts += 1;
        let leaf = open.pick(&mut rng);
        let b = level.leaves[leaf as usize].bounds;
        let p = DVec3::new(rng.range(b.min.x, b.max.x), rng.range(b.min.y, b.max.y), rng.range(b.min.z, b.max.z));
        if level.point_leaf(p) == leaf {
            out.push(p);
        }
    }
    out
}
