//! Heightfield terrain split into tiles, each with its own LOD chain, chosen independently at
//! run time like any prop; skirts close the cracks between neighbours at different levels.
//!
//! A tile of `t` × `t` quads has levels of grid step 1, 2, 4 … t (every level's vertices are
//! vertices of the full grid and every coarse edge runs along full-grid edges and diagonals, so
//! the vertical difference of two levels is largest at a full-grid vertex: the deviation stored
//! is that maximum, exact, and it bounds the Hausdorff distance). Along each edge it shares with
//! another tile, every level hangs a skirt: a strip facing away from the tile, from the level's
//! edge down by its own deviation plus the largest deviation any tile has. Where a neighbour's
//! edge is lower the crack between them is at most the two levels' deviations, so the skirt of
//! the higher tile fills it (from the lower side only the higher tile's skirt can be seen, and it
//! faces that way). Normals come from the whole heightfield, so lighting is continuous across
//! tiles.

use glam::Vec3;

use super::{LodChain, LodLevel};

/// The largest heightfield, quads a side (4.2 M vertices: some 200 MB of chains).
pub const MAX_QUADS: usize = 2048;

/// Heights on a square grid of `n` × `n` quads, `spacing` apart, row-major (`j·(n+1) + i`).
#[derive(Clone, Debug, PartialEq)]
pub struct Heightfield {
    pub n: usize,
    pub spacing: f32,
    pub heights: Vec<f32>,
}

impl Heightfield {
    /// The generated rolling hills (seeded by nothing: a sum of sines), `n` quads over `size`,
    /// up to `amplitude` above and below zero.
    #[must_use]
    pub fn hills(n: usize, size: f32, amplitude: f32) -> Self {
        let mut heights = Vec::with_capacity((n + 1) * (n + 1));
        for j in 0..=n {
            for i in 0..=n {
                let (u, v) = (i as f32 / n as f32 * std::f32::consts::TAU, j as f32 / n as f32 * std::f32::consts::TAU);
                heights.push(
                    amplitude
                        * (0.5 * (u * 1.3).sin() * (v * 0.7).cos()
                            + 0.3 * (u * 3.1 + v * 2.3).sin()
                            + 0.2 * (v * 5.0).cos()),
                );
            }
        }
        Self { n, spacing: size / n as f32, heights }
    }

    /// A greyscale PNG heightmap (8 or 16 bit; colour images are converted to luminance): its
    /// `w` × `w` pixels are the grid's vertices, black 0 and white `height`, over `size`.
    pub fn from_png(path: &std::path::Path, size: f32, height: f32) -> Result<Self, String> {
        let bytes =
            crate::input::read(path, crate::input::Kind::Heightmap).map_err(|e| format!("{}: {e}", path.display()))?;
        let reader = image::ImageReader::new(std::io::Cursor::new(&bytes))
            .with_guessed_format()
            .map_err(|e| format!("{}: {e}", path.display()))?;
        // Check the declared size before decoding: a small file can declare a huge image.
        let (w, h) = image::ImageReader::new(std::io::Cursor::new(&bytes))
            .with_guessed_format()
            .and_then(|r| r.into_dimensions().map_err(std::io::Error::other))
            .map_err(|e| format!("{}: {e}", path.display()))?;
        if w != h || w < 3 || w as usize > MAX_QUADS + 1 {
            return Err(format!(
                "{}: heightmap is {w}x{h}; it must be square, 3 to {} pixels a side",
                path.display(),
                MAX_QUADS + 1
            ));
        }
        let img = reader.decode().map_err(|e| format!("{}: {e}", path.display()))?.to_luma16();
        let (w, h) = img.dimensions();
        if w != h || w < 3 || w as usize > MAX_QUADS + 1 {
            return Err(format!(
                "{}: heightmap is {w}x{h}; it must be square, 3 to {} pixels a side",
                path.display(),
                MAX_QUADS + 1
            ));
        }
        let n = (w - 1) as usize;
        let heights = img.pixels().map(|p| f32::from(p.0[0]) / 65535.0 * height).collect();
        Ok(Self { n, spacing: size / n as f32, heights })
    }

    #[must_use]
    pub fn at(&self, i: usize, j: usize) -> f32 {
        self.heights[j * (self.n + 1) + i]
    }

    /// The unit normal at a vertex from central differences (one-sided at the border).
    #[must_use]
    pub fn normal(&self, i: usize, j: usize) -> Vec3 {
        let (i0, i1) = (i.saturating_sub(1), (i + 1).min(self.n));
        let (j0, j1) = (j.saturating_sub(1), (j + 1).min(self.n));
        let dx = (self.at(i1, j) - self.at(i0, j)) / ((i1 - i0) as f32 * self.spacing);
        let dy = (self.at(i, j1) - self.at(i, j0)) / ((j1 - j0) as f32 * self.spacing);
        Vec3::new(-dx, -dy, 1.0).normalize()
    }

    /// The whole grid as one mesh (the full-detail surface the tiles are measured against).
    #[must_use]
    pub fn mesh(&self) -> super::Mesh {
        let n = self.n;
        let mut m = super::Mesh::default();
        for j in 0..=n {
            for i in 0..=n {
                m.positions.push(Vec3::new(i as f32 * self.spacing, j as f32 * self.spacing, self.at(i, j)));
            }
        }
        for j in 0..n {
            for i in 0..n {
                let a = (j * (n + 1) + i) as u32;
                let (b, c) = (a + 1, a + (n + 1) as u32);
                m.indices.extend([a, b, c + 1, a, c + 1, c]);
            }
        }
        m
    }
}

/// Split `hf` into tiles of `tile` × `tile` quads (`tile` a power of two ≥ 2 dividing `n`):
/// one chain per tile, in rows from the grid's origin, positions in the heightfield's frame.
/// With `base`, the terrain's outer border also hangs a wall down to that height at every level
/// (a plateau standing on a floor rather than a sheet whose edge shows its underside).
pub fn tiles(hf: &Heightfield, tile: usize, base: Option<f32>) -> Result<Vec<LodChain>, String> {
    if tile < 2 || !tile.is_power_of_two() || hf.n % tile != 0 {
        return Err(format!(
            "tile size {tile} must be a power of two of at least 2 dividing the heightmap's {} quads",
            hf.n
        ));
    }
    let per_side = hf.n / tile;
    // The levels' deviations first: every skirt needs the largest of them.
    let steps: Vec<usize> = std::iter::successors(Some(1usize), |s| (s * 2 <= tile).then_some(s * 2)).collect();
    let mut devs = Vec::with_capacity(per_side * per_side);
    for ty in 0..per_side {
        for tx in 0..per_side {
            let mut d = Vec::with_capacity(steps.len());
            let mut worst = 0.0f32;
            for &s in &steps {
                worst = worst.max(level_deviation(hf, tx * tile, ty * tile, tile, s));
                d.push(worst);
            }
            devs.push(d);
        }
    }
    let reach = devs.iter().filter_map(|d| d.last()).copied().fold(0.0f32, f32::max);
    let mut chains = Vec::with_capacity(devs.len());
    for ty in 0..per_side {
        for tx in 0..per_side {
            let (i0, j0) = (tx * tile, ty * tile);
            let mut positions = Vec::new();
            let mut normals = Vec::new();
            for j in j0..=j0 + tile {
                for i in i0..=i0 + tile {
                    positions.push(Vec3::new(i as f32 * hf.spacing, j as f32 * hf.spacing, hf.at(i, j)));
                    normals.push(hf.normal(i, j));
                }
            }
            let at = |i: usize, j: usize| ((j - j0) * (tile + 1) + (i - i0)) as u32;
            // Interior edges: (shares an edge, the edge's vertices in order, outward direction).
            type Edge = (bool, Vec<(usize, usize)>, Vec3);
            let edges: [Edge; 4] = [
                (ty > 0, (i0..=i0 + tile).map(|i| (i, j0)).collect(), Vec3::NEG_Y),
                (ty + 1 < per_side, (i0..=i0 + tile).map(|i| (i, j0 + tile)).collect(), Vec3::Y),
                (tx > 0, (j0..=j0 + tile).map(|j| (i0, j)).collect(), Vec3::NEG_X),
                (tx + 1 < per_side, (j0..=j0 + tile).map(|j| (i0 + tile, j)).collect(), Vec3::X),
            ];
            let d = &devs[ty * per_side + tx];
            let mut levels = Vec::with_capacity(steps.len());
            for (k, &s) in steps.iter().enumerate() {
                let mut indices = Vec::new();
                for j in (j0..j0 + tile).step_by(s) {
                    for i in (i0..i0 + tile).step_by(s) {
                        let (a, b, c, dd) = (at(i, j), at(i + s, j), at(i, j + s), at(i + s, j + s));
                        indices.extend([a, b, dd, a, dd, c]);
                    }
                }
                let depth = d[k] + reach + hf.spacing * 0.01;
                for (shared, verts, out) in &edges {
                    if !shared && base.is_none() {
                        continue;
                    }
                    let tops: Vec<(usize, usize)> = verts.iter().copied().step_by(s).collect();
                    // Skirts keep the surface's normal (they are seen only through cracks); the
                    // border wall is lit as a wall facing out.
                    let bottom = |p: &mut Vec<Vec3>, nr: &mut Vec<Vec3>, (i, j): (usize, usize)| {
                        let z = match (*shared, base) {
                            (true, _) | (false, None) => hf.at(i, j) - depth,
                            (false, Some(b)) => b.min(hf.at(i, j)),
                        };
                        p.push(Vec3::new(i as f32 * hf.spacing, j as f32 * hf.spacing, z));
                        nr.push(if *shared { hf.normal(i, j) } else { *out });
                        (p.len() - 1) as u32
                    };
                    // The border wall's top needs the wall's normal too: its own copies.
                    let top = |p: &mut Vec<Vec3>, nr: &mut Vec<Vec3>, (i, j): (usize, usize)| {
                        if *shared {
                            return at(i, j);
                        }
                        p.push(Vec3::new(i as f32 * hf.spacing, j as f32 * hf.spacing, hf.at(i, j)));
                        nr.push(*out);
                        (p.len() - 1) as u32
                    };
                    for w in tops.windows(2) {
                        let t0 = top(&mut positions, &mut normals, w[0]);
                        let t1 = top(&mut positions, &mut normals, w[1]);
                        let b0 = bottom(&mut positions, &mut normals, w[0]);
                        let b1 = bottom(&mut positions, &mut normals, w[1]);
                        // Wind each triangle to face away from the tile.
                        for tri in [[t0, b0, b1], [t0, b1, t1]] {
                            let [p, q, r] = tri.map(|v| positions[v as usize]);
                            if (q - p).cross(r - p).dot(*out) >= 0.0 {
                                indices.extend(tri);
                            } else {
                                indices.extend([tri[0], tri[2], tri[1]]);
                            }
                        }
                    }
                }
                levels.push(LodLevel { indices, deviation: d[k] });
            }
            chains.push(LodChain { positions, normals, levels });
        }
    }
    Ok(chains)
}

/// The largest vertical distance between the full grid and the level of step `s` over the tile
/// at grid `(i0, j0)` of `tile` quads: at the full grid's vertices (see the module notes).
fn level_deviation(hf: &Heightfield, i0: usize, j0: usize, tile: usize, s: usize) -> f32 {
    let mut worst = 0.0f32;
    for j in j0..=j0 + tile {
        for i in i0..=i0 + tile {
            worst = worst.max((hf.at(i, j) - coarse_height(hf, i0, j0, tile, s, i, j)).abs());
        }
    }
    worst
}

/// Height of the step-`s` triangulation at full-grid vertex `(i, j)` (diagonals from the cell's
/// lower-left corner to its upper-right, as the full grid's).
#[must_use]
pub fn coarse_height(hf: &Heightfield, i0: usize, j0: usize, tile: usize, s: usize, i: usize, j: usize) -> f32 {
    // The coarse cell holding (i, j); the last row and column belong to the cell before them.
    let ci = (((i - i0) / s) * s).min(tile - s) + i0;
    let cj = (((j - j0) / s) * s).min(tile - s) + j0;
    let (u, v) = ((i - ci) as f32 / s as f32, (j - cj) as f32 / s as f32);
    let (a, b, c, d) = (hf.at(ci, cj), hf.at(ci + s, cj), hf.at(ci, cj + s), hf.at(ci + s, cj + s));
    if v <= u {
        a + u * (b - a) + v * (d - b)
    } else {
        a + v * (c - a) + u * (d - c)
    }
}
