//! The light grid (level section `LGRD`): the map's lights sampled at the corners of a regular
//! grid over the level, for props, patches and terrain, which have no lightmap (Quake III's light
//! grid). Each corner sums the point lights it sees (a shadow ray each, as the lightmaps' luxels),
//! the sun when the corner sees sky toward it, and the sky dome; the sum is split into the part
//! that has one direction (`|Σ vᵢ·dᵢ|`, with that direction) and the rest, ambient, plus minlight.
//! A single light is then all directed light, and a corner between two equal lights facing each
//! other all ambient. Corners are lit in parallel, each a pure function of the level and the
//! lights: the bytes do not depend on the thread count.

use glam::{DVec3, Vec3};
use rayon::prelude::*;
use serde::Serialize;

use super::lights::{self, Falloff, Lights, GATE};
use super::{dome_dirs, Ctx, LightMode, LightOptions, Stacks};
use crate::diag::Warning;
use crate::level::lightgrid::{GridCell, LightGrid, GRID_CELL, MAX_GRID_CELLS};
use crate::level::Level;

/// Shadow and sky rays a grid may cast in all; past it the cells grow (the grid gets coarser)
/// rather than the compile getting longer.
pub const MAX_GRID_RAYS: u64 = 16_000_000;
/// Directions of the sky dome a grid corner tests.
const GRID_DOME_RAYS: usize = 16;

/// What building the grid did.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct GridStats {
    pub corners: usize,
    pub open_corners: usize,
    pub cell: [f32; 3],
    pub dims: [u32; 3],
    pub shadow_rays: u64,
    pub sky_rays: u64,
    pub bytes: usize,
    pub time_ms: f64,
}

/// Build the light grid for a level that has props, patches or terrain and at least one light.
/// `None` when the mode is `none`, the level has nothing the grid lights, or the map has no light.
pub fn bake(level: &Level, options: &LightOptions) -> Option<(LightGrid, GridStats)> {
    if options.mode == LightMode::None || level.props.is_empty() {
        return None;
    }
    let t0 = std::time::Instant::now();
    // The light stage has already warned about these lights: read them quietly.
    let lights = lights::read(&level.entities, &mut Vec::<Warning>::new());
    if !lights.any() {
        return None;
    }
    let points = lights
        .points
        .iter()
        .filter(|p| {
            let leaf = level.point_leaf(p.origin);
            leaf != 0 && level.leaves[leaf as usize].contents.is_open()
        })
        .copied()
        .collect();
    let lights = Lights { points, ..lights };
    // Over the props' boxes (the grid lights nothing else), one corner past each side.
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for p in &level.props {
        let b = p.world_box(&level.meshes[p.mesh as usize]);
        lo = lo.min(b.min);
        hi = hi.max(b.max);
    }
    lo = lo.max(level.bounds.min);
    hi = hi.min(level.bounds.max).max(lo);
    let per_corner = (lights.points.len() + 1 + if lights.dome.is_some() { GRID_DOME_RAYS } else { 0 }) as u64;
    let mut cell = Vec3::from_array(GRID_CELL).as_dvec3();
    let dims_for = |cell: DVec3| -> [u32; 3] {
        let n = ((hi - lo) / cell).floor() + DVec3::splat(3.0);
        [n.x.min(1e7) as u32, n.y.min(1e7) as u32, n.z.min(1e7) as u32]
    };
    loop {
        let d = dims_for(cell);
        let n = d.iter().map(|&x| x as u64).product::<u64>();
        if n <= MAX_GRID_CELLS as u64 && n.saturating_mul(per_corner) <= MAX_GRID_RAYS {
            break;
        }
        // Coarsen the axis with the most corners.
        let a = (0..3).max_by_key(|&a| d[a]).unwrap_or(0);
        cell[a] *= 2.0;
    }
    let dims = dims_for(cell);
    let origin = (lo / cell).floor() * cell - cell;
    let ctx = Ctx {
        level,
        lights: &lights,
        extra: 1,
        dome: if options.mode == LightMode::Full && lights.dome.is_some() {
            dome_dirs(GRID_DOME_RAYS)
        } else {
            Vec::new()
        },
        span: level.bounds.size().length() * 2.0 + 1.0,
    };
    let (nx, ny) = (dims[0] as usize, dims[1] as usize);
    let total = nx * ny * dims[2] as usize;
    let lit: Vec<(GridCell, u64, u64)> = (0..total)
        .into_par_iter()
        .map_init(Stacks::default, |stacks, i| {
            let (x, y, z) = (i % nx, (i / nx) % ny, i / (nx * ny));
            let p = origin + cell * DVec3::new(x as f64, y as f64, z as f64);
            ctx.corner(p, stacks)
        })
        .collect();
    let mut stats =
        GridStats { corners: total, cell: cell.as_vec3().to_array(), dims, bytes: total * 9, ..GridStats::default() };
    let mut cells = Vec::with_capacity(total);
    for (c, sr, kr) in lit {
        stats.open_corners += usize::from(!c.solid);
        stats.shadow_rays += sr;
        stats.sky_rays += kr;
        cells.push(c);
    }
    stats.time_ms = t0.elapsed().as_secs_f64() * 1e3;
    Some((LightGrid { origin: origin.as_vec3(), cell: cell.as_vec3(), dims, cells }, stats))
}

impl Ctx<'_> {
    /// One grid corner: its light split into ambient and directed, and the rays cast.
    fn corner(&self, p: DVec3, stacks: &mut Stacks) -> (GridCell, u64, u64) {
        let leaf = self.level.point_leaf(p);
        if leaf == 0 || !self.level.leaves[leaf as usize].contents.is_open() {
            return (GridCell::SOLID, 0, 0);
        }
        let Stacks { segment, rays } = stacks;
        let (mut sr, mut kr) = (0u64, 0u64);
        // Light with a direction: its colour sum and its grey vector sum.
        let mut total = [0.0f64; 3];
        let mut vector = DVec3::ZERO;
        let mut grey_sum = 0.0;
        let mut ambient = self.lights.min_colour.map(|c| c * self.lights.minlight);
        let mut add = |v: f64, colour: [f64; 3], dir: DVec3| {
            for c in 0..3 {
                total[c] += v * colour[c];
            }
            let g = v * (colour[0] + colour[1] + colour[2]) / 3.0;
            vector += dir * g;
            grey_sum += g;
        };
        for light in &self.lights.points {
            let to = light.origin - p;
            let d = to.length();
            if d > light.range || d == 0.0 {
                continue;
            }
            let dir = to / d;
            let Some(cone) = light.cone(dir) else { continue };
            let v = light.value_at(d) * cone;
            if v.abs() < GATE {
                continue;
            }
            sr += 1;
            if !self.level.segment_open(p, light.origin, segment) {
                continue;
            }
            if light.falloff == Falloff::LocalMin {
                for (a, c) in ambient.iter_mut().zip(light.colour) {
                    *a = a.max(v * c);
                }
            } else {
                add(v, light.colour, dir);
            }
        }
        if let Some(sun) = self.lights.sun {
            kr += 1;
            if self.sees_sky(p, -sun.dir, rays) {
                add(sun.light, sun.colour, -sun.dir);
            }
        }
        if let Some((dome, colour)) = self.lights.dome {
            // The dome lights from every direction: ambient, by the share of the sky it sees.
            let each = dome / self.dome.len().max(1) as f64;
            for &d in &self.dome {
                kr += 1;
                if self.sees_sky(p, d, rays) {
                    for c in 0..3 {
                        ambient[c] += each * colour[c];
                    }
                }
            }
        }
        // The coherent share of the light is directed; the rest is ambient.
        let coherent = if grey_sum > 0.0 { (vector.length() / grey_sum).min(1.0) } else { 0.0 };
        let byte = |v: f64| v.round().clamp(0.0, 255.0) as u8;
        let (lat, lon) = if coherent > 0.0 { GridCell::pack_dir(vector.normalize().as_vec3()) } else { (0, 0) };
        let cell = GridCell {
            ambient: [0, 1, 2].map(|c| byte(ambient[c] + total[c] * (1.0 - coherent))),
            directed: [0, 1, 2].map(|c| byte(total[c] * coherent)),
            lat,
            lon,
            solid: false,
        };
        (cell, sr, kr)
    }
}
