//! `--bounce`: one bounce of indirect light (radiosity's first gather, as ericw-tools' `-bounce`).
//! After the direct light, every lit face becomes emitters: its luxels in blocks (4 × 4 luxels,
//! 64 texture units; larger blocks on large maps, so the work stays under [`MAX_BOUNCE_WORK`]),
//! each block a small diffuse patch at its luxels' mean position with its share of the face's
//! area, giving back the light it received (above the minimum light, which is a floor, not
//! light) times the face's colour (its material's, the texture average): `E = ρ · L`. Every luxel then gathers from the emitters in front of it, facing it
//! and in its face's PVS: `E · A · cos θₑ · cos θᵣ / (π · max(d², A))`, with a shadow ray for
//! each emitter whose light would show (at least [`BOUNCE_GATE`]). Faces gather in parallel,
//! each a pure function of the direct light: the bytes do not depend on the thread count.

use glam::DVec3;
use rayon::prelude::*;

use super::{Ctx, Layout, Stacks, LUXEL, SAMPLE_OFFSET};

/// Light (levels) below which an emitter is not worth a shadow ray.
pub const BOUNCE_GATE: f64 = 0.25;
/// Emitter tests (luxels × the emitters that can reach their face) a bounce may make.
pub const MAX_BOUNCE_WORK: u64 = 400_000_000;

struct Emitter {
    pos: DVec3,
    normal: DVec3,
    area: f64,
    /// Light given back, per channel (light levels).
    light: [f64; 3],
    /// Beyond it the emitter gives less than the gate.
    range: f64,
    cluster: u32,
}

/// What the bounce did.
#[derive(Clone, Copy, Debug, Default)]
pub struct BounceStats {
    pub emitters: usize,
    /// Luxels per emitter block side.
    pub block: usize,
    pub rays: u64,
}

/// The world point of luxel `(i, j)` of a face's layout, in the open (`None`: in solid).
fn luxel_point(ctx: &Ctx<'_>, l: &Layout, i: usize, j: usize) -> Option<DVec3> {
    let s = LUXEL * (f64::from(l.fl.s0) + i as f64);
    let t = LUXEL * (f64::from(l.fl.t0) + j as f64);
    let on_plane = l.to_world * (DVec3::new(s, t, 0.0) + l.rhs_base);
    ctx.open_point(on_plane + l.normal * SAMPLE_OFFSET, l.centre)
}

/// Add one bounce to the direct light in `baked` (each layout's luxel bytes, 1 or 3 a luxel).
/// `None` when even the coarsest blocks would exceed the work budget.
pub(super) fn bounce(ctx: &Ctx<'_>, layouts: &[Layout], baked: &mut [Vec<u8>], rgb: bool) -> Option<BounceStats> {
    let level = ctx.level;
    let channels = if rgb { 3 } else { 1 };
    let pvs_rows: Option<Vec<crate::bits::BitSet>> =
        level.pvs.as_ref().map(|pvs| (0..level.cluster_count() as u32).map(|c| pvs.row(c)).collect());
    let cluster_of = |l: &Layout| level.leaves.get(level.faces[l.face].leaf as usize).map_or(u32::MAX, |f| f.cluster);
    for block in [4usize, 8, 16, 32] {
        let emitters = emitters(ctx, layouts, baked, rgb, block, &cluster_of);
        // Which emitters each face can receive from: in front of it, facing it, in reach, in
        // its PVS.
        let lists: Vec<Vec<u32>> = layouts
            .par_iter()
            .map(|l| {
                let plane = level.planes[level.faces[l.face].plane as usize];
                let radius =
                    level.face_points(&level.faces[l.face]).map(|p| (p - l.centre).length()).fold(0.0, f64::max);
                let cluster = cluster_of(l);
                emitters
                    .iter()
                    .enumerate()
                    .filter(|(_, e)| {
                        plane.distance(e.pos) > SAMPLE_OFFSET + 1.0
                            && e.normal.dot(l.centre - e.pos) > -radius
                            && (e.pos - l.centre).length() - radius <= e.range
                            && match (&pvs_rows, cluster, e.cluster) {
                                (Some(rows), c, ec) if c != u32::MAX && ec != u32::MAX => {
                                    rows[c as usize].contains(ec as usize)
                                }
                                _ => true,
                            }
                    })
                    .map(|(i, _)| i as u32)
                    .collect()
            })
            .collect();
        let work: u64 = layouts
            .iter()
            .zip(&lists)
            .map(|(l, e)| u64::from(l.fl.width) * u64::from(l.fl.height) * e.len() as u64)
            .sum();
        if work > MAX_BOUNCE_WORK {
            continue;
        }
        let gathered: Vec<(Vec<u8>, u64)> = layouts
            .par_iter()
            .zip(baked.par_iter())
            .zip(lists.par_iter())
            .map_init(Stacks::default, |stacks, ((l, bytes), list)| {
                let (w, h) = (usize::from(l.fl.width), usize::from(l.fl.height));
                let mut out = bytes.clone();
                let mut rays = 0u64;
                for j in 0..h {
                    for i in 0..w {
                        let Some(p) = luxel_point(ctx, l, i, j) else { continue };
                        let mut sum = [0.0f64; 3];
                        for &ei in list {
                            let e = &emitters[ei as usize];
                            let d = e.pos - p;
                            let d2 = d.length_squared();
                            let dist = d2.sqrt();
                            if dist == 0.0 {
                                continue;
                            }
                            let cos_r = l.normal.dot(d) / dist;
                            let cos_e = -e.normal.dot(d) / dist;
                            if cos_r <= 0.0 || cos_e <= 0.0 {
                                continue;
                            }
                            let k = e.area * cos_e * cos_r / (std::f64::consts::PI * d2.max(e.area));
                            if k * e.light.iter().copied().fold(0.0, f64::max) < BOUNCE_GATE {
                                continue;
                            }
                            rays += 1;
                            if !level.segment_open(p, e.pos, &mut stacks.segment) {
                                continue;
                            }
                            for (s, l) in sum.iter_mut().zip(e.light) {
                                *s += k * l;
                            }
                        }
                        let at = (j * w + i) * channels;
                        for c in 0..channels {
                            let v = f64::from(out[at + c]) + if rgb { sum[c] } else { sum[0] };
                            out[at + c] = v.round().clamp(0.0, 255.0) as u8;
                        }
                    }
                }
                (out, rays)
            })
            .collect();
        let mut stats = BounceStats { emitters: emitters.len(), block, rays: 0 };
        for (b, (out, rays)) in baked.iter_mut().zip(gathered) {
            *b = out;
            stats.rays += rays;
        }
        return Some(stats);
    }
    None
}

/// Every lit face's luxels in `block` × `block` blocks, each an emitter.
fn emitters(
    ctx: &Ctx<'_>,
    layouts: &[Layout],
    baked: &[Vec<u8>],
    rgb: bool,
    block: usize,
    cluster_of: &(dyn Fn(&Layout) -> u32 + Sync),
) -> Vec<Emitter> {
    let level = ctx.level;
    let per_face: Vec<Vec<Emitter>> = layouts
        .par_iter()
        .zip(baked.par_iter())
        .map(|(l, bytes)| {
            let face = &level.faces[l.face];
            let m = &level.materials[face.material as usize];
            let albedo = m.colour.map(|c| f64::from(c) / 255.0);
            // Grey lightmaps bounce grey light: the colour's luminance.
            let albedo = if rgb { albedo } else { [0.299 * albedo[0] + 0.587 * albedo[1] + 0.114 * albedo[2]; 3] };
            let pts: Vec<DVec3> = level.face_points(face).collect();
            let area = (1..pts.len().saturating_sub(1))
                .map(|k| (pts[k] - pts[0]).cross(pts[k + 1] - pts[0]).length() / 2.0)
                .sum::<f64>();
            let (w, h) = (usize::from(l.fl.width), usize::from(l.fl.height));
            let channels = if rgb { 3 } else { 1 };
            let cluster = cluster_of(l);
            let floor = ctx.lights.min_colour.map(|c| c * ctx.lights.minlight);
            let mut out = Vec::new();
            let mut open_total = 0usize;
            let mut blocks = Vec::new();
            for bj in (0..h).step_by(block) {
                for bi in (0..w).step_by(block) {
                    let (mut pos, mut light, mut n) = (DVec3::ZERO, [0.0f64; 3], 0usize);
                    for j in bj..(bj + block).min(h) {
                        for i in bi..(bi + block).min(w) {
                            let Some(p) = luxel_point(ctx, l, i, j) else { continue };
                            let at = (j * w + i) * channels;
                            // The minimum light is a floor, not light: it does not bounce.
                            for c in 0..3 {
                                let v = f64::from(bytes[at + if rgb { c } else { 0 }]);
                                light[c] += (v - floor[c]).max(0.0);
                            }
                            pos += p;
                            n += 1;
                        }
                    }
                    if n > 0 {
                        open_total += n;
                        blocks.push((pos / n as f64, light.map(|v| v / n as f64), n));
                    }
                }
            }
            for (pos, light, n) in blocks {
                let a = area * n as f64 / open_total.max(1) as f64;
                let e = [0, 1, 2].map(|c| light[c] * albedo[c]);
                let peak = e.iter().copied().fold(0.0, f64::max);
                if peak * a <= 0.0 {
                    continue;
                }
                // E·A/(π·d²) ≥ gate ⇔ d ≤ √(E·A/(π·gate)).
                let range = (peak * a / (std::f64::consts::PI * BOUNCE_GATE)).sqrt();
                out.push(Emitter { pos, normal: l.normal, area: a, light: e, range, cluster });
            }
            out
        })
        .collect();
    per_face.into_iter().flatten().collect()
}
