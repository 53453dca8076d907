//! Stage: light, the third of Quake's compile tools (after the BSP and vis stages). Bakes a
//! lightmap per face from the map's light entities and worldspawn's minimum light, sun and sky
//! dome, with shadows by rays through the level's tree (sunlight only through sky), into the
//! level's `LMAP` section.
//!
//! Luxels lie every 16 texture units over each face's texture-space extents from the face's own
//! texinfo, as Quake lays them out, so lightmaps are texture-aligned; each is sampled 1 unit in
//! front of the face (a sample in solid is moved toward the face's centre until it is open, as
//! the Quake tools nudge theirs). Faces are lit in parallel, each a pure function of the level and
//! the lights, so the bytes do not depend on the thread count.

mod bounce;
pub mod grid;
pub mod lights;

use glam::{DMat3, DVec3};
use rayon::prelude::*;
use serde::Serialize;

use crate::diag::{Location, Warning};
use crate::level::lightmap::{FaceLightmap, Lightmaps, MAX_LIGHTMAP_SIDE};
use crate::level::surfaces::TexInfo;
use crate::level::{Level, MaterialFlags};
use crate::source::map3d::TexAxes;
use lights::{Falloff, Lights, PointLight, GATE};

/// Texture units a luxel covers (the stored format's, defined with it).
pub use crate::level::lightmap::LUXEL;
/// How far in front of its face a luxel is sampled.
const SAMPLE_OFFSET: f64 = 1.0;
/// Directions of the `_sunlight2` dome, at most.
pub const DOME_RAYS: usize = 64;
/// Dome rays (samples × directions) a compile may cast; a larger map gets fewer directions (at
/// least [`MIN_DOME_RAYS`]), so an open outdoor map's dome costs seconds, not minutes.
pub const MAX_DOME_WORK: u64 = 12_000_000;
pub const MIN_DOME_RAYS: usize = 8;
/// Most samples (luxels × supersamples) a compile may light; beyond it the level is left unlit
/// with the numbers, so no map holds a default compile hostage.
pub const MAX_SAMPLES: u64 = 24_000_000;

/// How much light to bake (`mapc build --light`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum LightMode {
    /// No lightmaps (faces lit by orientation).
    None,
    /// Point lights, minimum light and the sun, with shadows, one sample a luxel; no sky dome.
    Fast,
    /// Everything `fast` does, the sky dome, and the `--extra` supersampling.
    Full,
}

impl LightMode {
    pub const ALL: [LightMode; 3] = [LightMode::None, LightMode::Fast, LightMode::Full];

    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            LightMode::None => "none",
            LightMode::Fast => "fast",
            LightMode::Full => "full",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LightOptions {
    pub mode: LightMode,
    /// Samples per luxel side: 1, 2 (`--extra`) or 4 (`--extra4`); `full` only.
    pub extra: u8,
    /// One bounce of indirect light (`--bounce`).
    pub bounce: bool,
}

impl LightOptions {
    /// No light stage.
    pub const NONE: LightOptions = LightOptions { mode: LightMode::None, extra: 1, bounce: false };
}

impl Default for LightOptions {
    fn default() -> Self {
        Self { mode: LightMode::Full, extra: 1, bounce: false }
    }
}

/// What the light stage did.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct LightStats {
    pub mode: String,
    pub lights: usize,
    pub faces_lit: usize,
    pub luxels: usize,
    pub samples: u64,
    pub shadow_rays: u64,
    pub sky_rays: u64,
    /// Directions of the sky dome (0: no `_sunlight2`).
    pub dome_rays: usize,
    pub rgb: bool,
    pub bytes: usize,
    /// `--bounce`: emitters, luxels per emitter block side, and the bounce's shadow rays.
    pub bounce_emitters: usize,
    pub bounce_block: usize,
    pub bounce_rays: u64,
    pub time_ms: f64,
}

/// One face's luxel grid before lighting.
struct Layout {
    face: usize,
    fl: FaceLightmap,
    normal: DVec3,
    /// Texture coordinates (s, t) to the world point on the plane.
    to_world: DMat3,
    rhs_base: DVec3,
    centre: DVec3,
    /// The point lights that can reach the face (in front, in range, in its PVS).
    lights: Vec<u32>,
}

/// Bake the level's lightmaps from the lights among its entities (the source's, which the level
/// keeps: so a level relights without its source). `None` when the mode is `none` or the work
/// exceeds [`MAX_SAMPLES`] (then a warning says so with the numbers).
pub fn bake(
    level: &Level,
    options: &LightOptions,
    warnings: &mut Vec<Warning>,
    file: &std::path::Path,
) -> Option<(Lightmaps, LightStats)> {
    if options.mode == LightMode::None {
        return None;
    }
    let t0 = std::time::Instant::now();
    let lights = lights::read(&level.entities, warnings);
    if !lights.any() {
        // No light entity, minimum light, sun or dome: Quake's light would bake a black level;
        // left unlit, it is drawn as it is without the stage.
        return None;
    }
    let extra = if options.mode == LightMode::Full { usize::from(options.extra.clamp(1, 4)) } else { 1 };
    // Lights inside solid light nothing: say so, and drop them.
    let mut light_clusters = Vec::with_capacity(lights.points.len());
    let mut points = Vec::with_capacity(lights.points.len());
    for p in &lights.points {
        let leaf = level.point_leaf(p.origin);
        let l = &level.leaves[leaf as usize];
        if leaf == 0 || !l.contents.is_open() {
            warnings.push(Warning {
                location: level.entities[p.entity].location.clone(),
                message: format!(
                    "entity {} ({}) at ({:.0}, {:.0}, {:.0}) is inside a solid brush: it lights nothing",
                    p.entity, level.entities[p.entity].classname, p.origin.x, p.origin.y, p.origin.z
                ),
            });
            continue;
        }
        light_clusters.push(l.cluster);
        points.push(*p);
    }
    let lights = Lights { points, ..lights };
    let pvs_rows: Option<Vec<crate::bits::BitSet>> =
        level.pvs.as_ref().map(|pvs| (0..level.cluster_count() as u32).map(|c| pvs.row(c)).collect());
    let mut layouts = Vec::new();
    let mut faces = vec![FaceLightmap::UNLIT; level.faces.len()];
    let mut too_big = 0usize;
    for (fi, face) in level.faces.iter().enumerate() {
        let m = &level.materials[face.material as usize];
        if m.flags.has(MaterialFlags::SKY) || m.flags.has(MaterialFlags::LIQUID) {
            continue;
        }
        let plane = level.planes[face.plane as usize];
        let axes = level
            .surfaces
            .as_ref()
            .and_then(|s| s.texinfo.get(fi))
            .filter(|ti| ti.texture != TexInfo::NONE)
            .map(|ti| TexAxes { s: ti.s.map(f64::from), t: ti.t.map(f64::from) })
            .unwrap_or_else(|| TexAxes::standard(plane.normal, [0.0, 0.0], 0.0, [1.0, 1.0]));
        let sv = DVec3::new(axes.s[0], axes.s[1], axes.s[2]);
        let tv = DVec3::new(axes.t[0], axes.t[1], axes.t[2]);
        let m3 = DMat3::from_cols(sv, tv, plane.normal).transpose();
        if m3.determinant().abs() < 1e-9 {
            continue;
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        let mut centre = DVec3::ZERO;
        let n = level.face_points(face).len().max(1);
        for p in level.face_points(face) {
            let st = [sv.dot(p) + axes.s[3], tv.dot(p) + axes.t[3]];
            for k in 0..2 {
                lo[k] = lo[k].min(st[k]);
                hi[k] = hi[k].max(st[k]);
            }
            centre += p;
        }
        centre /= n as f64;
        let s0 = (lo[0] / LUXEL).floor();
        let t0 = (lo[1] / LUXEL).floor();
        let w = ((hi[0] / LUXEL).ceil() - s0 + 1.0).max(2.0);
        let h = ((hi[1] / LUXEL).ceil() - t0 + 1.0).max(2.0);
        if !(w <= f64::from(MAX_LIGHTMAP_SIDE) && h <= f64::from(MAX_LIGHTMAP_SIDE)) {
            too_big += 1;
            continue;
        }
        let f32s = |v: [f64; 4]| v.map(|x| x as f32);
        let fl = FaceLightmap {
            offset: 0,
            width: w as u16,
            height: h as u16,
            s: f32s(axes.s),
            t: f32s(axes.t),
            s0: s0 as i32,
            t0: t0 as i32,
            rgb: false,
        };
        // The lights that can reach this face.
        let radius = level.face_points(face).map(|p| (p - centre).length()).fold(0.0, f64::max);
        let cluster = level.leaves.get(face.leaf as usize).map_or(u32::MAX, |l| l.cluster);
        let lit: Vec<u32> = lights
            .points
            .iter()
            .enumerate()
            .filter(|(i, p)| {
                plane.distance(p.origin) > 0.0
                    && (p.origin - centre).length() - radius <= p.range
                    && match (&pvs_rows, cluster, light_clusters[*i]) {
                        (Some(rows), c, lc) if c != u32::MAX && lc != u32::MAX => {
                            rows[c as usize].contains(lc as usize)
                        }
                        _ => true,
                    }
            })
            .map(|(i, _)| i as u32)
            .collect();
        layouts.push(Layout {
            face: fi,
            fl,
            normal: plane.normal,
            to_world: m3.inverse(),
            rhs_base: DVec3::new(-axes.s[3], -axes.t[3], plane.dist),
            centre: centre + plane.normal * SAMPLE_OFFSET,
            lights: lit,
        });
    }
    if too_big > 0 {
        warnings.push(Warning {
            location: Location::file(file),
            message: format!("light: {too_big} face(s) span more than {MAX_LIGHTMAP_SIDE} luxels and are left unlit"),
        });
    }
    let luxels: u64 = layouts.iter().map(|l| u64::from(l.fl.width) * u64::from(l.fl.height)).sum();
    let samples = luxels * (extra * extra) as u64;
    if samples > MAX_SAMPLES {
        warnings.push(Warning {
            location: Location::file(file),
            message: format!(
                "light: {samples} samples ({luxels} luxels × {}) exceed the budget of {MAX_SAMPLES}; the level is left unlit{}",
                extra * extra,
                if extra > 1 { " (try without --extra/--extra4)" } else { "" }
            ),
        });
        return None;
    }
    let rgb = lights.coloured();
    let ctx = Ctx {
        level,
        lights: &lights,
        extra,
        dome: if options.mode == LightMode::Full && lights.dome.is_some() {
            dome_dirs((MAX_DOME_WORK / samples.max(1)).clamp(MIN_DOME_RAYS as u64, DOME_RAYS as u64) as usize)
        } else {
            Vec::new()
        },
        span: level.bounds.size().length() * 2.0 + 1.0,
    };
    let baked: Vec<(Vec<u8>, u64, u64)> = layouts.par_iter().map(|l| ctx.face(l, rgb)).collect();
    let (mut bytes, rays): (Vec<Vec<u8>>, Vec<(u64, u64)>) = baked.into_iter().map(|(b, s, k)| (b, (s, k))).unzip();
    let bounced = if options.bounce {
        let b = bounce::bounce(&ctx, &layouts, &mut bytes, rgb);
        if b.is_none() {
            warnings.push(Warning {
                location: Location::file(file),
                message: format!(
                    "light: --bounce would test more than {} emitter pairs even in 32x32-luxel blocks; left out",
                    bounce::MAX_BOUNCE_WORK
                ),
            });
        }
        b.unwrap_or_default()
    } else {
        bounce::BounceStats::default()
    };
    let mut data = Vec::new();
    let (mut shadow_rays, mut sky_rays) = (0, 0);
    for (l, (bytes, (sr, kr))) in layouts.iter().zip(bytes.into_iter().zip(rays)) {
        let mut fl = l.fl;
        fl.offset = data.len() as u32;
        fl.rgb = rgb;
        data.extend_from_slice(&bytes);
        faces[l.face] = fl;
        shadow_rays += sr;
        sky_rays += kr;
    }
    let stats = LightStats {
        mode: options.mode.name().to_string(),
        lights: lights.points.len(),
        faces_lit: layouts.len(),
        luxels: luxels as usize,
        samples,
        shadow_rays,
        sky_rays,
        dome_rays: ctx.dome.len(),
        rgb,
        bytes: data.len(),
        bounce_emitters: bounced.emitters,
        bounce_block: bounced.block,
        bounce_rays: bounced.rays,
        time_ms: t0.elapsed().as_secs_f64() * 1e3,
    };
    Some((Lightmaps { faces, data }, stats))
}

/// Directions toward the sky for the dome: a Fibonacci spiral over the upper hemisphere.
fn dome_dirs(n: usize) -> Vec<DVec3> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let a = golden * i as f64;
            DVec3::new(r * a.cos(), r * a.sin(), z)
        })
        .collect()
}

/// The ray stacks one worker reuses.
#[derive(Default)]
struct Stacks {
    segment: Vec<(crate::level::ChildRef, f64, f64)>,
    rays: crate::level::query::RayStack,
}

struct Ctx<'a> {
    level: &'a Level,
    lights: &'a Lights,
    extra: usize,
    dome: Vec<DVec3>,
    span: f64,
}

impl Ctx<'_> {
    /// A face's luxel bytes, and the shadow and sky rays cast for them.
    fn face(&self, l: &Layout, rgb: bool) -> (Vec<u8>, u64, u64) {
        let (w, h) = (usize::from(l.fl.width), usize::from(l.fl.height));
        let mut out = Vec::with_capacity(w * h * if rgb { 3 } else { 1 });
        let mut stacks = Stacks::default();
        let (mut shadow_rays, mut sky_rays) = (0u64, 0u64);
        let k = self.extra;
        for j in 0..h {
            for i in 0..w {
                let mut sum = [0.0f64; 3];
                let mut floor = [0.0f64; 3];
                let mut taken = 0usize;
                for sj in 0..k {
                    for si in 0..k {
                        let off = |q: usize| ((q as f64 + 0.5) / k as f64 - 0.5) * LUXEL;
                        let s = LUXEL * (f64::from(l.fl.s0) + i as f64) + if k > 1 { off(si) } else { 0.0 };
                        let t = LUXEL * (f64::from(l.fl.t0) + j as f64) + if k > 1 { off(sj) } else { 0.0 };
                        let on_plane = l.to_world * (DVec3::new(s, t, 0.0) + l.rhs_base);
                        let Some(p) = self.open_point(on_plane + l.normal * SAMPLE_OFFSET, l.centre) else { continue };
                        let (v, f, sr, kr) = self.sample(p, l.normal, &l.lights, &mut stacks);
                        shadow_rays += sr;
                        sky_rays += kr;
                        for c in 0..3 {
                            sum[c] += v[c];
                            floor[c] = floor[c].max(f[c]);
                        }
                        taken += 1;
                    }
                }
                let mut v = [0.0; 3];
                for c in 0..3 {
                    let avg = if taken > 0 { sum[c] / taken as f64 } else { 0.0 };
                    v[c] = avg.max(floor[c]).max(self.lights.minlight * self.lights.min_colour[c]).clamp(0.0, 255.0);
                }
                if rgb {
                    out.extend(v.map(|x| x.round() as u8));
                } else {
                    out.push(v[0].round() as u8);
                }
            }
        }
        (out, shadow_rays, sky_rays)
    }

    /// Is the first face the ray from `p` along `dir` meets a sky face? (Sunlight enters only
    /// through sky: a brush map's sky leaves merge into the solid outside when the tree is
    /// rebuilt from its exposed sides, so the test is on the faces, as the renderer sees them.)
    fn sees_sky(&self, p: DVec3, dir: DVec3, rays: &mut crate::level::query::RayStack) -> bool {
        let hit = self.level.first_hit(&crate::level::query::Ray::segment(p, dir, self.span), rays);
        hit.is_some_and(|(f, _)| {
            let m = self.level.faces[f as usize].material;
            self.level.materials[m as usize].flags.has(MaterialFlags::SKY)
        })
    }

    /// `p` if it is in an open leaf, else the first open point on the way to `centre`.
    fn open_point(&self, p: DVec3, centre: DVec3) -> Option<DVec3> {
        let open = |q: DVec3| {
            let leaf = self.level.point_leaf(q);
            leaf != 0 && self.level.leaves[leaf as usize].contents.is_open()
        };
        if open(p) {
            return Some(p);
        }
        (1..=4).map(|k| p + (centre - p) * (f64::from(k) / 4.0)).find(|&q| open(q))
    }

    /// Light arriving at `p` on a face with normal `n`: the sum, the local-minlight floor, and
    /// the shadow and sky rays cast.
    fn sample(&self, p: DVec3, n: DVec3, lit: &[u32], stacks: &mut Stacks) -> ([f64; 3], [f64; 3], u64, u64) {
        let Stacks { segment: stack, rays } = stacks;
        let mut sum = [0.0; 3];
        let mut floor = [0.0; 3];
        let (mut sr, mut kr) = (0, 0);
        for &li in lit {
            let light: &PointLight = &self.lights.points[li as usize];
            let to = light.origin - p;
            let d = to.length();
            if d > light.range || d == 0.0 {
                continue;
            }
            let dir = to / d;
            let cos = n.dot(dir);
            if cos <= 0.0 {
                continue;
            }
            let Some(cone) = light.cone(dir) else { continue };
            let mut v = light.value_at(d) * cone;
            if light.falloff != Falloff::LocalMin {
                v *= (1.0 - light.anglescale) + light.anglescale * cos;
            }
            if v.abs() < GATE {
                continue;
            }
            sr += 1;
            if !self.level.segment_open(p, light.origin, stack) {
                continue;
            }
            for c in 0..3 {
                if light.falloff == Falloff::LocalMin {
                    floor[c] = f64::max(floor[c], v * light.colour[c]);
                } else {
                    sum[c] += v * light.colour[c];
                }
            }
        }
        let a = self.lights.anglescale;
        if let Some(sun) = self.lights.sun {
            let toward = -sun.dir;
            let cos = n.dot(toward);
            if cos > 0.0 {
                kr += 1;
                if self.sees_sky(p, toward, rays) {
                    let v = sun.light * ((1.0 - a) + a * cos);
                    for (s, c) in sum.iter_mut().zip(sun.colour) {
                        *s += v * c;
                    }
                }
            }
        }
        if let Some((dome, colour)) = self.lights.dome {
            let each = dome / self.dome.len().max(1) as f64;
            for &d in &self.dome {
                let cos = n.dot(d);
                if cos <= 0.0 {
                    continue;
                }
                kr += 1;
                if self.sees_sky(p, d, rays) {
                    let v = each * ((1.0 - a) + a * cos);
                    for (s, c) in sum.iter_mut().zip(colour) {
                        *s += v * c;
                    }
                }
            }
        }
        (sum, floor, sr, kr)
    }
}
