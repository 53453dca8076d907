//! Curved patches: biquadratic Bézier control grids (Quake III's curves) tessellated offline at
//! [`SEGMENTS`] segments per piece, each level's deviation from the finest measured as a mesh
//! chain's is ([`super::deviation`], stored with the same margin).
//!
//! A grid of `w` × `h` control points (both odd) holds `(w−1)/2` × `(h−1)/2` pieces of 3 × 3
//! points, neighbours sharing an edge row; each piece is
//! `B(u, v) = Σ b_r(v) b_c(u) P[r][c]` with `b = ((1−t)², 2t(1−t), t²)`. Pieces meet exactly
//! (an edge depends only on its shared row), so every level is watertight. Patches are drawn
//! from both sides: every level holds the front triangles and the same triangles wound the
//! other way on vertices with reversed normals.

use glam::{DVec3, Vec3};

use super::{LodChain, LodLevel, Mesh, Surface};

/// Segments per piece and side, finest (level 0) first.
pub const SEGMENTS: [usize; 5] = [16, 8, 4, 2, 1];

/// A control grid (validated by the map reader: odd sides ≥ 3, `width·height` points).
#[derive(Clone, Copy, Debug)]
pub struct Grid<'a> {
    pub width: usize,
    pub height: usize,
    pub points: &'a [DVec3],
}

impl Grid<'_> {
    fn pieces(&self) -> (usize, usize) {
        ((self.width - 1) / 2, (self.height - 1) / 2)
    }

    /// Position and partial derivatives at piece `(pi, pj)`, local `(u, v)` in [0, 1].
    #[must_use]
    pub fn eval(&self, pi: usize, pj: usize, u: f64, v: f64) -> (DVec3, DVec3, DVec3) {
        let b = |t: f64| [(1.0 - t) * (1.0 - t), 2.0 * t * (1.0 - t), t * t];
        let db = |t: f64| [-2.0 * (1.0 - t), 2.0 - 4.0 * t, 2.0 * t];
        let (bu, bv, du, dv) = (b(u), b(v), db(u), db(v));
        let (mut p, mut pu, mut pv) = (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO);
        for r in 0..3 {
            for c in 0..3 {
                let q = self.points[(2 * pj + r) * self.width + 2 * pi + c];
                p += q * (bv[r] * bu[c]);
                pu += q * (bv[r] * du[c]);
                pv += q * (dv[r] * bu[c]);
            }
        }
        (p, pu, pv)
    }

    /// The surface at `segments` per piece: `(positions, normals, front triangles)`, the
    /// vertices a grid of `(pieces·segments + 1)` columns, rows after rows.
    #[must_use]
    pub fn tessellate(&self, segments: usize, origin: DVec3) -> (Vec<Vec3>, Vec<Vec3>, Vec<u32>) {
        let (nx, ny) = self.pieces();
        let (cols, rows) = (nx * segments + 1, ny * segments + 1);
        let mut pos = Vec::with_capacity(cols * rows);
        let mut nor = Vec::with_capacity(cols * rows);
        for b in 0..rows {
            let pj = (b / segments).min(ny - 1);
            let v = (b - pj * segments) as f64 / segments as f64;
            for a in 0..cols {
                let pi = (a / segments).min(nx - 1);
                let u = (a - pi * segments) as f64 / segments as f64;
                let (p, du, dv) = self.eval(pi, pj, u, v);
                pos.push((p - origin).as_vec3());
                nor.push(du.cross(dv).normalize_or_zero().as_vec3());
            }
        }
        let mut idx = Vec::with_capacity((cols - 1) * (rows - 1) * 6);
        for b in 0..rows - 1 {
            for a in 0..cols - 1 {
                let v00 = (b * cols + a) as u32;
                let (v10, v01) = (v00 + 1, v00 + cols as u32);
                idx.extend([v00, v10, v01 + 1, v00, v01 + 1, v01]);
            }
        }
        (pos, nor, idx)
    }

    /// Lowest corner of the control points' box: the patch's origin in the level.
    #[must_use]
    pub fn origin(&self) -> DVec3 {
        self.points.iter().fold(DVec3::splat(f64::INFINITY), |a, &p| a.min(p))
    }
}

/// The patch's chain: one level per [`SEGMENTS`] entry, two-sided, positions relative to
/// [`Grid::origin`]; deviations measured against level 0 (front sides) with `samples` points.
#[must_use]
pub fn chain(grid: &Grid<'_>, samples: usize) -> LodChain {
    let origin = grid.origin();
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut levels: Vec<LodLevel> = Vec::new();
    let mut finest: Option<Mesh> = None;
    for &s in &SEGMENTS {
        let (pos, nor, front) = grid.tessellate(s, origin);
        let base = positions.len() as u32;
        let n = pos.len() as u32;
        // Front vertices, then the same with reversed normals for the back side.
        positions.extend(pos.iter().copied());
        positions.extend(pos.iter().copied());
        normals.extend(nor.iter().copied());
        normals.extend(nor.iter().map(|v| -*v));
        let mut indices: Vec<u32> = front.iter().map(|i| i + base).collect();
        indices.extend(front.chunks_exact(3).flat_map(|t| [t[0] + base + n, t[2] + base + n, t[1] + base + n]));
        let mesh = Mesh { positions: pos, indices: front };
        let deviation = match &finest {
            None => 0.0,
            Some(full) => {
                let (measured, spacing) = super::deviation(&Surface::new(full), &Surface::new(&mesh), samples, 0x5EED);
                super::stored_bound(measured, spacing, levels.last().map_or(0.0, |l| l.deviation))
            }
        };
        if finest.is_none() {
            finest = Some(mesh);
        }
        levels.push(LodLevel { indices, deviation });
    }
    LodChain { positions, normals, levels }
}
