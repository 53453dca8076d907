//! The light grid: light in the open space of a level, for what has no lightmap (props, Bézier
//! patches, terrain), as Quake III keeps one. Every cell corner of a regular grid over the level
//! (64 × 64 × 128 units, coarser on large levels) holds the light arriving there from the map's
//! lights, split in two: an **ambient** part that comes from everywhere and a **directed** part
//! with the direction it comes from. A surface with normal `n` at that point receives
//! `ambient + directed · max(0, n · dir)` (Lambert). Written by the light stage
//! (`compile::light::grid`), sampled trilinearly by the renderer at each vertex.
//!
//! Values are Quake's light levels (128: the surface's colour as drawn). Corners inside solid are
//! marked and left out of the interpolation, as Quake III leaves its in-wall samples out.

use glam::Vec3;

/// One grid corner: ambient and directed light (RGB light levels), the direction toward the
/// light as latitude/longitude bytes (Quake III's packing), and whether the corner is open.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct GridCell {
    pub ambient: [u8; 3],
    pub directed: [u8; 3],
    /// Angle from +z, 0–255 for 0–180°.
    pub lat: u8,
    /// Angle around z from +x, 0–255 for 0–360°.
    pub lon: u8,
    /// Inside solid: no light is known here (left out of the interpolation).
    pub solid: bool,
}

impl GridCell {
    pub const SOLID: GridCell = GridCell { ambient: [0; 3], directed: [0; 3], lat: 0, lon: 0, solid: true };

    /// The unit direction toward the light.
    #[must_use]
    pub fn dir(&self) -> Vec3 {
        let lat = f32::from(self.lat) * (std::f32::consts::PI / 255.0);
        let lon = f32::from(self.lon) * (std::f32::consts::TAU / 256.0);
        Vec3::new(lat.sin() * lon.cos(), lat.sin() * lon.sin(), lat.cos())
    }

    /// Pack a unit direction into latitude/longitude bytes.
    #[must_use]
    pub fn pack_dir(d: Vec3) -> (u8, u8) {
        let lat = d.z.clamp(-1.0, 1.0).acos() * (255.0 / std::f32::consts::PI);
        let lon = d.y.atan2(d.x).rem_euclid(std::f32::consts::TAU) * (256.0 / std::f32::consts::TAU);
        (lat.round().clamp(0.0, 255.0) as u8, (lon.round() as u32 % 256) as u8)
    }
}

/// Most corners a grid may have (about 9 MB): larger levels get coarser cells.
pub const MAX_GRID_CELLS: usize = 1 << 20;
/// Quake III's cell size.
pub const GRID_CELL: [f32; 3] = [64.0, 64.0, 128.0];

/// The level's light grid.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct LightGrid {
    /// World position of corner `(0, 0, 0)`.
    pub origin: Vec3,
    /// Distance between corners on each axis.
    pub cell: Vec3,
    /// Corners on each axis (each at least 1).
    pub dims: [u32; 3],
    /// `x` fastest, then `y`, then `z`.
    pub cells: Vec<GridCell>,
}

/// Grey light at a point: `ambient + max(0, n · directed)` for a unit normal `n` (light levels).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct GreyLight {
    pub ambient: f32,
    /// The direction toward the light, scaled by the directed light level.
    pub directed: Vec3,
}

impl LightGrid {
    /// Corners in the grid.
    #[must_use]
    pub fn corners(&self) -> usize {
        self.dims.iter().map(|&d| d as usize).product()
    }

    /// The world position of corner `(i, j, k)`.
    #[must_use]
    pub fn corner(&self, i: u32, j: u32, k: u32) -> Vec3 {
        self.origin + self.cell * Vec3::new(i as f32, j as f32, k as f32)
    }

    /// The grey light at `p`: trilinear over the eight corners around it, open corners only
    /// (weights renormalised), clamped to the grid. `None` when all eight are in solid.
    #[must_use]
    pub fn sample(&self, p: Vec3) -> Option<GreyLight> {
        let g = ((p - self.origin) / self.cell).max(Vec3::ZERO);
        let mut base = [0u32; 3];
        let mut frac = [0f32; 3];
        for a in 0..3 {
            let top = self.dims[a].saturating_sub(1);
            let f = g[a].floor();
            base[a] = (f as u32).min(top);
            frac[a] = if base[a] >= top { 0.0 } else { g[a] - f };
        }
        // As Quake III: the directed light and its direction are interpolated apart (the
        // direction renormalised), so directions that differ between corners do not cancel light.
        let (mut ambient, mut directed, mut dir, mut weight) = (0.0f32, 0.0f32, Vec3::ZERO, 0.0f32);
        for corner in 0..8u32 {
            let mut w = 1.0;
            let mut at = [0u32; 3];
            for a in 0..3 {
                let up = (corner >> a) & 1 == 1;
                w *= if up { frac[a] } else { 1.0 - frac[a] };
                at[a] = (base[a] + u32::from(up)).min(self.dims[a] - 1);
            }
            if w <= 0.0 {
                continue;
            }
            let idx =
                (at[2] as usize * self.dims[1] as usize + at[1] as usize) * self.dims[0] as usize + at[0] as usize;
            let c = &self.cells[idx];
            if c.solid {
                continue;
            }
            let grey = |v: [u8; 3]| (f32::from(v[0]) + f32::from(v[1]) + f32::from(v[2])) / 3.0;
            ambient += w * grey(c.ambient);
            let d = grey(c.directed);
            directed += w * d;
            dir += w * d * c.dir();
            weight += w;
        }
        if weight <= 0.0 {
            return None;
        }
        let (ambient, directed) = (ambient / weight, directed / weight);
        let dir = dir.normalize_or_zero();
        // With no net direction the directed light shines from everywhere: ambient.
        Some(if dir == Vec3::ZERO {
            GreyLight { ambient: ambient + directed, directed: Vec3::ZERO }
        } else {
            GreyLight { ambient, directed: dir * directed }
        })
    }

    /// Bytes the grid takes in memory and on disk (9 a corner).
    #[must_use]
    pub fn bytes(&self) -> usize {
        self.cells.len() * 9
    }

    /// Whole and finite, with one cell per corner and no more than [`MAX_GRID_CELLS`].
    pub fn check(&self) -> Result<(), String> {
        if !(self.origin.is_finite() && self.cell.is_finite() && self.cell.min_element() > 0.0) {
            return Err(format!("origin {:?} and cell {:?} must be finite, cells positive", self.origin, self.cell));
        }
        let n = self.dims.iter().try_fold(1usize, |acc, &d| if d == 0 { None } else { acc.checked_mul(d as usize) });
        match n {
            Some(n) if n <= MAX_GRID_CELLS && n == self.cells.len() => Ok(()),
            _ => Err(format!(
                "{:?} corners (at most {MAX_GRID_CELLS}, at least 1 a side) with {} cells",
                self.dims,
                self.cells.len()
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directions_pack_within_a_byte_step() {
        for d in [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::Z, Vec3::new(0.3, -0.8, 0.52).normalize()] {
            let (lat, lon) = GridCell::pack_dir(d);
            let back = GridCell { lat, lon, ..GridCell::default() }.dir();
            assert!(back.dot(d) > 0.999, "{d:?} -> {back:?}");
        }
    }

    #[test]
    fn sampling_interpolates_and_skips_solid_corners() {
        let lit = |a: u8| GridCell { ambient: [a; 3], ..GridCell::default() };
        let mut grid =
            LightGrid { origin: Vec3::ZERO, cell: Vec3::splat(10.0), dims: [2, 1, 1], cells: vec![lit(0), lit(100)] };
        assert_eq!(grid.sample(Vec3::new(2.5, 0.0, 0.0)).unwrap().ambient, 25.0);
        assert_eq!(grid.sample(Vec3::new(-50.0, 9.0, 9.0)).unwrap().ambient, 0.0);
        assert_eq!(grid.sample(Vec3::new(50.0, 0.0, 0.0)).unwrap().ambient, 100.0);
        grid.cells[0] = GridCell::SOLID;
        assert_eq!(grid.sample(Vec3::new(2.5, 0.0, 0.0)).unwrap().ambient, 100.0);
        grid.cells[1] = GridCell::SOLID;
        assert!(grid.sample(Vec3::new(2.5, 0.0, 0.0)).is_none());
        assert!(grid.check().is_ok());
        grid.dims = [3, 1, 1];
        assert!(grid.check().is_err());
    }
}
