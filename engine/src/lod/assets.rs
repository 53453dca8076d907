//! Generated test meshes we own: a finely tessellated sphere, a fluted column, a noise-displaced
//! rock (≥ 50,000 triangles at the default detail) and a heightfield terrain patch. Seeded and
//! deterministic.

use glam::Vec3;

use super::Mesh;

/// The generated meshes a map can name as `model: "gen:NAME"`: `gen:sphere` (r 32),
/// `gen:column` (r 16, h 160, 20 flutes), `gen:rock` (r 64, 51,200 triangles), `gen:terrain`
/// (2048 square, 96 high hills).
#[must_use]
pub fn by_name(name: &str) -> Option<Mesh> {
    match name {
        "gen:sphere" => Some(sphere(32.0, 48, 64)),
        "gen:column" => Some(fluted_column(16.0, 160.0, 20, 40, 120)),
        "gen:rock" => Some(rock(64.0, 160, 160, 7)),
        "gen:terrain" => Some(terrain(96, 2048.0, 96.0)),
        _ => None,
    }
}

/// A UV sphere of `radius` with `rings` × `segments` quads (poles as fans).
#[must_use]
pub fn sphere(radius: f32, rings: usize, segments: usize) -> Mesh {
    let mut m = Mesh::default();
    for r in 0..=rings {
        let th = std::f32::consts::PI * r as f32 / rings as f32;
        for s in 0..segments {
            let ph = std::f32::consts::TAU * s as f32 / segments as f32;
            m.positions.push(Vec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()) * radius);
        }
    }
    grid_indices(&mut m, rings, segments, true);
    m
}

/// A column: `flutes` rounded grooves around a shaft of `radius` and `height`, `rows` rings up.
#[must_use]
pub fn fluted_column(radius: f32, height: f32, flutes: usize, rows: usize, segments: usize) -> Mesh {
    let mut m = Mesh::default();
    for r in 0..=rows {
        let z = height * r as f32 / rows as f32;
        for s in 0..segments {
            let ph = std::f32::consts::TAU * s as f32 / segments as f32;
            let groove = 1.0 - 0.06 * (0.5 + 0.5 * (ph * flutes as f32).cos());
            m.positions.push(Vec3::new(ph.cos() * radius * groove, ph.sin() * radius * groove, z));
        }
    }
    grid_indices(&mut m, rows, segments, true);
    m
}

/// A rock: a sphere displaced by seeded value noise. `rings` 160 × `segments` 160 gives
/// 50,880 triangles.
#[must_use]
pub fn rock(radius: f32, rings: usize, segments: usize, seed: u64) -> Mesh {
    let mut m = sphere(1.0, rings, segments);
    let mut rng = crate::rng::Rng::new(seed);
    // A sum of random plane waves: smooth, seeded, no lattice needed.
    let waves: Vec<(Vec3, f32, f32)> = (0..24)
        .map(|k| {
            let d = Vec3::new(rng.range(-1.0, 1.0) as f32, rng.range(-1.0, 1.0) as f32, rng.range(-1.0, 1.0) as f32)
                .normalize_or_zero();
            // Up to about 7 waves per radius: the finest bumps span some 8 of the mesh's rings, so
            // the full mesh resolves them (finer noise would alias in the mesh itself).
            let freq = 1.0 + k as f32 * 0.25;
            (d * freq, rng.range(0.0, std::f64::consts::TAU) as f32, 0.18 / freq)
        })
        .collect();
    for p in &mut m.positions {
        let n: f32 = waves.iter().map(|&(d, phase, amp)| (d.dot(*p) * 3.0 + phase).sin() * amp).sum();
        *p = *p * radius * (1.0 + n);
    }
    m
}

/// A heightfield `n` × `n` quads over `size` × `size`, rolling hills up to `amplitude`.
#[must_use]
pub fn terrain(n: usize, size: f32, amplitude: f32) -> Mesh {
    let mut m = Mesh::default();
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (size * i as f32 / n as f32, size * j as f32 / n as f32);
            let (u, v) = (x / size * std::f32::consts::TAU, y / size * std::f32::consts::TAU);
            let z = amplitude
                * (0.5 * (u * 1.3).sin() * (v * 0.7).cos() + 0.3 * (u * 3.1 + v * 2.3).sin() + 0.2 * (v * 5.0).cos());
            m.positions.push(Vec3::new(x, y, z));
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = (j * (n + 1) + i) as u32;
            let b = a + 1;
            let c = a + (n + 1) as u32;
            let d = c + 1;
            m.indices.extend([a, b, d, a, d, c]);
        }
    }
    m
}

/// Triangles of a `rows` × `segments` ring grid (positions row-major, `segments` per row,
/// wrapping around); rows 0 and `rows` collapse to points when `poles`.
fn grid_indices(m: &mut Mesh, rows: usize, segments: usize, wrap: bool) {
    let at = |r: usize, s: usize| (r * segments + s % segments) as u32;
    for r in 0..rows {
        for s in 0..segments {
            if !wrap && s + 1 == segments {
                continue;
            }
            let (a, b, c, d) = (at(r, s), at(r, s + 1), at(r + 1, s), at(r + 1, s + 1));
            m.indices.extend([a, c, d, a, d, b]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rock_has_at_least_50000_triangles() {
        assert!(rock(64.0, 160, 160, 7).triangles() >= 50_000);
    }
}
