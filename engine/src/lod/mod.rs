//! Level of detail for mesh props: OBJ meshes, chains of simplified levels built offline with
//! each level's measured geometric deviation, and the run-time choice of a level by projected
//! screen-space error with hysteresis.
//!
//! - [`obj`]: the OBJ reader (positions and faces; errors name the file and line).
//! - [`assets`]: the generated test meshes we own (sphere, fluted column, noise rock, terrain).
//! - [`build_chain`]: quadric-error simplification (meshoptimizer, through the `meshopt` crate)
//!   into levels of strictly fewer triangles, each with its deviation from the full mesh
//!   measured by sampling both surfaces ([`deviation`]) and stored as an upper bound.
//! - [`select`]: the coarsest level whose deviation, projected at the object's distance, is at
//!   most τ pixels, with hysteresis so a level does not flicker at a threshold.
//!
//! Props use it from the compiler (`prop` entities), the level file (`PROP`) and the renderer
//! (the props pass after the world); see docs/lod.md for what is still missing.

pub mod assets;
pub mod obj;
pub mod patch;
pub mod terrain;

use glam::Vec3;

/// An indexed triangle mesh.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    pub positions: Vec<Vec3>,
    /// Three indices per triangle.
    pub indices: Vec<u32>,
}

impl Mesh {
    #[must_use]
    pub fn triangles(&self) -> usize {
        self.indices.len() / 3
    }

    /// The corners of triangle `t`.
    #[must_use]
    pub fn triangle(&self, t: usize) -> [Vec3; 3] {
        let i = &self.indices[t * 3..t * 3 + 3];
        [self.positions[i[0] as usize], self.positions[i[1] as usize], self.positions[i[2] as usize]]
    }

    /// (min, max) corners.
    #[must_use]
    pub fn bounds(&self) -> (Vec3, Vec3) {
        bounds(&self.positions)
    }
}

/// (min, max) corners of a point set.
#[must_use]
pub fn bounds(points: &[Vec3]) -> (Vec3, Vec3) {
    points
        .iter()
        .fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(lo, hi), &p| (lo.min(p), hi.max(p)))
}

/// One level of a chain: its triangles (indices into the chain's shared positions) and its
/// deviation from the full mesh in mesh units, an upper bound of the sampled Hausdorff distance.
#[derive(Clone, Debug, PartialEq)]
pub struct LodLevel {
    pub indices: Vec<u32>,
    pub deviation: f32,
}

impl LodLevel {
    #[must_use]
    pub fn triangles(&self) -> usize {
        self.indices.len() / 3
    }
}

/// A mesh and its levels, finest (the mesh itself, deviation 0) first.
#[derive(Clone, Debug, PartialEq)]
pub struct LodChain {
    pub positions: Vec<Vec3>,
    /// Unit vertex normals (or zero), one per position, shared by every level: a coarser level
    /// is lit by the full surface's normals, so its shading changes little where its shape does.
    pub normals: Vec<Vec3>,
    pub levels: Vec<LodLevel>,
}

impl LodChain {
    /// A chain whose normals are its full-detail level's [`vertex_normals`].
    #[must_use]
    pub fn with_normals(positions: Vec<Vec3>, levels: Vec<LodLevel>) -> Self {
        let normals = levels
            .first()
            .map_or_else(|| vec![Vec3::ZERO; positions.len()], |full| vertex_normals(&positions, &full.indices));
        Self { positions, normals, levels }
    }

    #[must_use]
    pub fn level_mesh(&self, k: usize) -> Mesh {
        Mesh { positions: self.positions.clone(), indices: self.levels[k].indices.clone() }
    }
}

/// Options of [`build_chain`].
#[derive(Clone, Copy, Debug)]
pub struct ChainOptions {
    /// Each level aims at this fraction of the previous level's triangles.
    pub ratio: f32,
    /// Stop below this many triangles.
    pub min_triangles: usize,
    /// Sample points per triangle-area unit for the deviation measure, as a total budget.
    pub samples: usize,
    /// Weight of the vertex normals in the simplifier's error (0: shape only).
    pub normal_weight: f32,
}

impl Default for ChainOptions {
    fn default() -> Self {
        Self { ratio: 0.5, min_triangles: 32, samples: 30_000, normal_weight: NORMAL_WEIGHT }
    }
}

/// The default [`ChainOptions::normal_weight`] (see docs/lod.md for how it was chosen).
pub const NORMAL_WEIGHT: f32 = 0.5;

/// Build the LOD chain of `mesh`: level 0 is the mesh; each next level has strictly fewer
/// triangles (levels the simplifier cannot shrink end the chain). Deviations are measured both
/// ways against the full mesh with `samples` points plus every vertex of both, and stored with
/// a margin for what sampling can miss; the tests hold the stored value to a denser,
/// independently seeded measurement.
#[must_use]
pub fn build_chain(mesh: &Mesh, opts: &ChainOptions) -> LodChain {
    let bytes: Vec<u8> = mesh.positions.iter().flat_map(|p| p.to_array()).flat_map(f32::to_le_bytes).collect();
    let mut levels = vec![LodLevel { indices: mesh.indices.clone(), deviation: 0.0 }];
    let full = Surface::new(mesh);
    // The full mesh's vertex normals as attributes: the simplifier then keeps the vertices the
    // shading needs (a bump's normals), not only its shape, since every level is lit by them.
    let normals = vertex_normals(&mesh.positions, &mesh.indices);
    let attributes: Vec<f32> = normals.iter().flat_map(|n| n.to_array()).collect();
    let locks = vec![false; mesh.positions.len()];
    let Ok(adapter) = meshopt::VertexDataAdapter::new(&bytes, 12, 0) else {
        return LodChain::with_normals(mesh.positions.clone(), levels);
    };
    loop {
        let prev = levels.last().expect("level 0");
        let tris = prev.triangles();
        if tris <= opts.min_triangles {
            break;
        }
        let target = ((tris as f32 * opts.ratio) as usize).max(opts.min_triangles / 2).max(1) * 3;
        // No error limit (1.0 = the whole mesh extent): the triangle target decides.
        // Every level from the full mesh, not from the level before: errors do not pile up.
        let indices = meshopt::simplify_with_attributes_and_locks(
            &mesh.indices,
            &adapter,
            &attributes,
            &[opts.normal_weight; 3],
            12,
            &locks,
            target,
            1.0,
            meshopt::SimplifyOptions::None,
            None,
        );
        if indices.is_empty() || indices.len() / 3 >= tris {
            break;
        }
        let level_mesh = Mesh { positions: mesh.positions.clone(), indices };
        let level_surface = Surface::new(&level_mesh);
        let (measured, spacing) = deviation(&full, &level_surface, opts.samples, 0x5EED);
        let shading = shading_deviation(&full, &level_surface, &normals, opts.samples / 2, 0x5EED ^ 7);
        let bound = stored_bound(measured, spacing, prev.deviation).max(shading);
        levels.push(LodLevel { indices: level_mesh.indices, deviation: bound });
    }
    LodChain::with_normals(mesh.positions.clone(), levels)
}

/// The deviation stored for a level measured at `measured` with samples `spacing` apart:
/// sampling misses the true maximum by a little, so it is stored with a margin (15 % and a tenth
/// of the sample spacing), and never below the previous level's bound (a chain's error must not
/// shrink as it coarsens, or selection would not be monotone in distance).
#[must_use]
pub fn stored_bound(measured: f32, spacing: f32, previous: f32) -> f32 {
    (measured * 1.05 + spacing * 0.05).max(previous)
}

/// Vertex normals of a triangle list: the area-weighted sum of the normals of the triangles
/// around each vertex, normalised (zero for unused vertices). A chain's are its full-detail
/// level's, shared by every level, so every level is lit by the full mesh's normals.
#[must_use]
pub fn vertex_normals(positions: &[Vec3], indices: &[u32]) -> Vec<Vec3> {
    let mut n = vec![Vec3::ZERO; positions.len()];
    for t in indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| positions[i as usize]);
        let face = (b - a).cross(c - a);
        for &i in t {
            n[i as usize] += face;
        }
    }
    n.iter().map(|v| v.normalize_or_zero()).collect()
}

/// A mesh with a uniform grid over its triangles, for nearest-point queries.
pub struct Surface<'a> {
    mesh: &'a Mesh,
    lo: Vec3,
    cell: f32,
    dims: [usize; 3],
    cells: Vec<Vec<u32>>,
}

impl<'a> Surface<'a> {
    #[must_use]
    pub fn new(mesh: &'a Mesh) -> Self {
        let (lo, hi) = mesh.bounds();
        let size = (hi - lo).max(Vec3::splat(1e-3));
        // About two triangles per cell on average.
        let n = (mesh.triangles().max(1) as f32 / 2.0).cbrt().clamp(1.0, 96.0);
        let cell = size.max_element() / n;
        let dims = [
            ((size.x / cell).ceil() as usize).max(1),
            ((size.y / cell).ceil() as usize).max(1),
            ((size.z / cell).ceil() as usize).max(1),
        ];
        let mut cells = vec![Vec::new(); dims[0] * dims[1] * dims[2]];
        let idx = |p: Vec3, d: usize| (((p[d] - lo[d]) / cell) as usize).min(dims[d] - 1);
        for t in 0..mesh.triangles() {
            let [a, b, c] = mesh.triangle(t);
            let (tlo, thi) = (a.min(b).min(c), a.max(b).max(c));
            for z in idx(tlo, 2)..=idx(thi, 2) {
                for y in idx(tlo, 1)..=idx(thi, 1) {
                    for x in idx(tlo, 0)..=idx(thi, 0) {
                        cells[(z * dims[1] + y) * dims[0] + x].push(t as u32);
                    }
                }
            }
        }
        Self { mesh, lo, cell, dims, cells }
    }

    /// Distance from `p` to the nearest point of the surface.
    #[must_use]
    pub fn distance(&self, p: Vec3) -> f32 {
        self.nearest(p).0
    }

    /// The distance from `p` to the surface and the triangle holding the nearest point.
    #[must_use]
    pub fn nearest(&self, p: Vec3) -> (f32, u32) {
        let c = |d: usize| (((p[d] - self.lo[d]) / self.cell).floor() as i64).clamp(0, self.dims[d] as i64 - 1);
        let (cx, cy, cz) = (c(0), c(1), c(2));
        let mut best = f32::INFINITY;
        let mut best_t = 0u32;
        let max_ring = self.dims.iter().copied().max().unwrap_or(1) as i64;
        for r in 0..=max_ring {
            // Every point of ring r's cells is at least (r − 1)·cell away from p.
            if best.is_finite() && best <= (r - 1).max(0) as f32 * self.cell {
                break;
            }
            for z in (cz - r).max(0)..=(cz + r).min(self.dims[2] as i64 - 1) {
                for y in (cy - r).max(0)..=(cy + r).min(self.dims[1] as i64 - 1) {
                    for x in (cx - r).max(0)..=(cx + r).min(self.dims[0] as i64 - 1) {
                        if (x - cx).abs().max((y - cy).abs()).max((z - cz).abs()) != r {
                            continue;
                        }
                        let cell = &self.cells[((z as usize) * self.dims[1] + y as usize) * self.dims[0] + x as usize];
                        for &t in cell {
                            let [a, b, cc] = self.mesh.triangle(t as usize);
                            let d = point_triangle_distance(p, a, b, cc);
                            // Ties to the lower index: the same answer in any cell order.
                            if d < best || (d == best && t < best_t) {
                                (best, best_t) = (d, t);
                            }
                        }
                    }
                }
            }
        }
        (best, best_t)
    }

    /// `n` points on the surface, area-weighted, from a seeded generator, after every vertex the
    /// triangles use; and the mean spacing of the area samples.
    #[must_use]
    pub fn sample(&self, n: usize, seed: u64) -> (Vec<Vec3>, f32) {
        let mut used = vec![false; self.mesh.positions.len()];
        for &i in &self.mesh.indices {
            used[i as usize] = true;
        }
        let mut out = Vec::with_capacity(n + self.mesh.positions.len());
        out.extend(self.mesh.positions.iter().zip(&used).filter(|(_, &u)| u).map(|(&p, _)| p));
        let (area, spacing) = self.area_samples(n, seed);
        out.extend(area.iter().map(|&(t, s, r)| {
            let [a, b, c] = self.mesh.triangle(t as usize);
            a + (b - a) * s + (c - a) * r
        }));
        (out, spacing)
    }

    /// `n` area-weighted points as (triangle, s, r): the point `a + (b−a)·s + (c−a)·r`; and the
    /// mean spacing of the points on the surface (0 for a surface of no area).
    #[must_use]
    pub fn area_samples(&self, n: usize, seed: u64) -> (Vec<(u32, f32, f32)>, f32) {
        let mut rng = crate::rng::Rng::new(seed);
        let areas: Vec<f32> = (0..self.mesh.triangles())
            .map(|t| {
                let [a, b, c] = self.mesh.triangle(t);
                (b - a).cross(c - a).length() * 0.5
            })
            .collect();
        let total: f32 = areas.iter().sum();
        if total <= 0.0 {
            return (Vec::new(), 0.0);
        }
        let mut acc = 0.0;
        let cdf: Vec<f32> = areas
            .iter()
            .map(|a| {
                acc += a;
                acc / total
            })
            .collect();
        let out = (0..n)
            .map(|_| {
                let u = rng.unit() as f32;
                let t = cdf.partition_point(|&c| c < u).min(cdf.len() - 1);
                let (mut s, mut r) = (rng.unit() as f32, rng.unit() as f32);
                if s + r > 1.0 {
                    (s, r) = (1.0 - s, 1.0 - r);
                }
                (t as u32, s, r)
            })
            .collect();
        (out, (total / n.max(1) as f32).sqrt())
    }
}

/// The shading deviation of a level: the largest, over `samples` points of the full surface,
/// of `|n_full − n_level| · ℓ / 2`, where the normals are the shared vertex normals interpolated
/// at the point and at its nearest point on the level, and `ℓ` is the width of the level's
/// triangle there (its smallest height: a long thin triangle interpolates its normals across,
/// not along). A normal off by `Δ` across a triangle `ℓ` wide shades like a bump of height about
/// `Δ·ℓ/2`: this puts the light a coarser level loses (a column's flutes, a rock's
/// small bumps, whose shape may move far less than a pixel) on the same scale as the geometric
/// deviation, so selection keeps a level while its shading still shows.
#[must_use]
pub fn shading_deviation(full: &Surface<'_>, level: &Surface<'_>, normals: &[Vec3], samples: usize, seed: u64) -> f32 {
    let normal_at = |m: &Mesh, t: u32, q: Vec3| {
        let i = &m.indices[t as usize * 3..t as usize * 3 + 3];
        let [a, b, c] = [i[0], i[1], i[2]].map(|k| m.positions[k as usize]);
        let (w0, w1, w2) = barycentric(q, a, b, c);
        (normals[i[0] as usize] * w0 + normals[i[1] as usize] * w1 + normals[i[2] as usize] * w2).normalize_or_zero()
    };
    let (pts, _) = full.area_samples(samples, seed);
    use rayon::prelude::*;
    pts.par_iter()
        .map(|&(t, s, r)| {
            let [a, b, c] = full.mesh.triangle(t as usize);
            let p = a + (b - a) * s + (c - a) * r;
            let n_full = normal_at(full.mesh, t, p);
            let (_, lt) = level.nearest(p);
            let [la, lb, lc] = level.mesh.triangle(lt as usize);
            let q = closest_point_on_triangle(p, la, lb, lc);
            let longest = (lb - la).length().max((lc - lb).length()).max((la - lc).length());
            let ell = (lb - la).cross(lc - la).length() / longest.max(f32::MIN_POSITIVE);
            (n_full - normal_at(level.mesh, lt, q)).length() * ell
        })
        .reduce(|| 0.0f32, f32::max)
}

/// Barycentric weights of `p` (on the triangle's plane) in triangle `abc`.
fn barycentric(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> (f32, f32, f32) {
    let (v0, v1, v2) = (b - a, c - a, p - a);
    let (d00, d01, d11, d20, d21) = (v0.dot(v0), v0.dot(v1), v1.dot(v1), v2.dot(v0), v2.dot(v1));
    let den = d00 * d11 - d01 * d01;
    if den.abs() <= f32::MIN_POSITIVE {
        return (1.0, 0.0, 0.0);
    }
    let v = (d11 * d20 - d01 * d21) / den;
    let w = (d00 * d21 - d01 * d20) / den;
    (1.0 - v - w, v, w)
}

/// The sampled two-sided Hausdorff distance between two surfaces: the largest distance from a
/// sample of either to the other. Returns it and the sample spacing (the measure's resolution).
#[must_use]
pub fn deviation(a: &Surface<'_>, b: &Surface<'_>, samples: usize, seed: u64) -> (f32, f32) {
    let (pa, sa) = a.sample(samples / 2, seed);
    let (pb, sb) = b.sample(samples / 2, seed ^ 0x9E37_79B9);
    use rayon::prelude::*;
    // The maximum does not depend on the order: the same on any number of threads.
    let ab = pa.par_iter().map(|&p| b.distance(p)).reduce(|| 0.0f32, f32::max);
    let ba = pb.par_iter().map(|&p| a.distance(p)).reduce(|| 0.0f32, f32::max);
    (ab.max(ba), sa.max(sb))
}

/// Distance from `p` to triangle `abc`.
#[must_use]
pub fn point_triangle_distance(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> f32 {
    (p - closest_point_on_triangle(p, a, b, c)).length()
}

/// The point of triangle `abc` nearest `p` (Ericson's closest-point regions).
#[must_use]
pub fn closest_point_on_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return a + ab * v;
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return a + ac * w;
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return b + (c - b) * w;
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    a + ab * v + ac * w
}

/// Projected error in pixels of a deviation `dev` (mesh units × `scale`) at `distance`, for a
/// view whose focal length is `focal` pixels (`width / 2 / tan(hfov / 2)`).
#[must_use]
pub fn projected_error(dev: f32, scale: f32, distance: f32, focal: f32) -> f32 {
    dev * scale * focal / distance.max(1e-3)
}

/// Hysteresis band: a coarser level is taken only once its error is below `τ · HYSTERESIS`;
/// a finer one as soon as the current level's error exceeds τ.
pub const HYSTERESIS: f32 = 0.8;

/// The level to draw: the coarsest whose projected error is ≤ τ pixels. With `previous`, keep
/// it unless it has become too coarse (error > τ) or a coarser level is clearly good enough
/// (error ≤ τ·[`HYSTERESIS`]), so a camera hovering at a threshold does not make it flicker.
#[must_use]
pub fn select(chain: &LodChain, scale: f32, distance: f32, focal: f32, tau: f32, previous: Option<usize>) -> usize {
    let err = |k: usize| projected_error(chain.levels[k].deviation, scale, distance, focal);
    let coarsest = |limit: f32| (0..chain.levels.len()).rev().find(|&k| err(k) <= limit).unwrap_or(0);
    match previous {
        None => coarsest(tau),
        Some(p) if p >= chain.levels.len() => coarsest(tau),
        Some(p) => {
            if err(p) > tau {
                coarsest(tau)
            } else {
                coarsest(tau * HYSTERESIS).max(p)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_triangle_distance_matches_the_regions() {
        let (a, b, c) = (Vec3::ZERO, Vec3::X, Vec3::Y);
        assert!((point_triangle_distance(Vec3::new(0.2, 0.2, 1.0), a, b, c) - 1.0).abs() < 1e-6);
        assert!((point_triangle_distance(Vec3::new(-1.0, -1.0, 0.0), a, b, c) - 2f32.sqrt()).abs() < 1e-6);
        assert!((point_triangle_distance(Vec3::new(0.5, -1.0, 0.0), a, b, c) - 1.0).abs() < 1e-6);
        assert!((point_triangle_distance(Vec3::new(1.0, 1.0, 0.0), a, b, c) - 0.5f32.sqrt()).abs() < 1e-6);
    }
}
