//! A level prepared for rendering: per-face colour ramps and bounds, the things' and props'
//! ramps, computed once when the level is loaded.

use super::options::{LIT_PROP_BANDS, PROP_BANDS};
use super::shade::{build_ramp, pack, RAMP_LEN};
use super::skin::Skin;
use crate::geom::Aabb;
use crate::level::{FaceKind, Level, MaterialFlags, ThingKind};

/// A level prepared for rendering: the colour ramp of every face and face bounds.
pub struct Scene {
    pub level: Level,
    /// The colour ramp of each thing's box (by kind).
    thing_ramps: Vec<[u32; RAMP_LEN]>,
    /// Props: [`PROP_BANDS`] ramps of one stone colour, darker to brighter by how the surface
    /// turns to the light (the band is chosen per pixel from the interpolated vertex light).
    prop_ramps: Vec<[u32; RAMP_LEN]>,
    /// Props tinted by LOD level (`lod_tint`): level 0 red, then orange, yellow, green, cyan,
    /// blue, violet, and magenta for level 7 and coarser.
    tint_ramps: Vec<[u32; RAMP_LEN]>,
    /// Props lit by the level's light grid: [`LIT_PROP_BANDS`] ramps over light levels 0–256,
    /// with overbright (up to twice the colour) and without (capped at the colour as drawn).
    lit_prop_ramps: [Vec<[u32; RAMP_LEN]>; 2],
    /// The light each prop's vertices receive, in the prop's own frame.
    prop_light: Vec<PropLight>,
    /// Each prop's box in the world.
    prop_boxes: Vec<Aabb>,
    face_ramp: Vec<u32>,
    ramps: Vec<[u32; RAMP_LEN]>,
    face_bounds: Vec<Aabb>,
    /// Textures and light tables, for levels that have them.
    skin: Option<Skin>,
}

impl Scene {
    #[must_use]
    pub fn new(level: Level) -> Self {
        let mut ramps: Vec<[u32; RAMP_LEN]> = Vec::new();
        let mut ramp_ids: std::collections::HashMap<(u32, u8, u8), u32> = std::collections::HashMap::new();
        let mut face_ramp = Vec::with_capacity(level.faces.len());
        let mut face_bounds = Vec::with_capacity(level.faces.len());
        for f in &level.faces {
            let m = &level.materials[f.material as usize];
            let n = level.planes[f.plane as usize].normal;
            // Doom's "fake contrast": walls facing east-west a little darker, north-south brighter.
            let contrast = match f.kind {
                FaceKind::Floor | FaceKind::Ceiling => 1u8,
                _ if n.z.abs() > 0.7 => 1,
                _ if n.x.abs() > 0.95 => 0,
                _ if n.y.abs() > 0.95 => 2,
                _ => 1,
            };
            let sky = m.flags.has(MaterialFlags::SKY);
            let key = (f.material, if sky { 255 } else { f.light }, contrast);
            let id = *ramp_ids.entry(key).or_insert_with(|| {
                ramps.push(build_ramp(m.colour, f.light, [0.9, 1.0, 1.1][contrast as usize], sky));
                (ramps.len() - 1) as u32
            });
            face_ramp.push(id);
            face_bounds.push(Aabb::from_points(level.face_points(f)));
        }
        // Things: a colour per kind (monsters red, items yellow, decorations grey, lights white).
        let thing_ramps = level
            .things
            .iter()
            .map(|t| {
                let colour = match t.kind {
                    ThingKind::Monster => [200, 60, 50],
                    ThingKind::Item => [220, 200, 60],
                    ThingKind::Light => [240, 240, 230],
                    _ => [150, 150, 160],
                };
                build_ramp(colour, 200, 1.0, false)
            })
            .collect();
        let prop_ramps = (0..PROP_BANDS)
            .map(|k| build_ramp([170, 160, 140], 220, 0.55 + 0.63 * k as f64 / (PROP_BANDS - 1) as f64, false))
            .collect();
        let tint_ramps = [
            [230, 60, 50],
            [240, 150, 40],
            [230, 220, 60],
            [80, 200, 80],
            [60, 200, 210],
            [70, 110, 230],
            [150, 80, 220],
            [220, 70, 200],
        ]
        .iter()
        .map(|&c| build_ramp(c, 230, 1.0, false))
        .collect();
        let prop_boxes: Vec<Aabb> = level.props.iter().map(|p| p.world_box(&level.meshes[p.mesh as usize])).collect();
        let skin = level.surfaces.as_ref().map(|s| Skin::new(&level, s));
        let lit_prop_ramps = [true, false].map(|overbright| {
            (0..LIT_PROP_BANDS)
                .map(|k| {
                    let b = 2.0 * (k as f64 + 0.5) / LIT_PROP_BANDS as f64;
                    let b = if overbright { b } else { b.min(1.0) };
                    [pack([170u8, 160, 140].map(|v| (f64::from(v) * b).round().clamp(0.0, 255.0) as u8)); RAMP_LEN]
                })
                .collect()
        });
        let prop_light = level.props.iter().zip(&prop_boxes).map(|(p, b)| PropLight::new(&level, p, b)).collect();
        Self {
            level,
            thing_ramps,
            prop_ramps,
            tint_ramps,
            lit_prop_ramps,
            prop_light,
            prop_boxes,
            face_ramp,
            ramps,
            face_bounds,
            skin,
        }
    }

    #[must_use]
    pub(crate) fn ramp(&self, face: usize) -> &[u32; RAMP_LEN] {
        &self.ramps[self.face_ramp[face] as usize]
    }

    #[must_use]
    pub(crate) fn skin(&self) -> Option<&Skin> {
        self.skin.as_ref()
    }

    #[must_use]
    pub(crate) fn prop_ramps(&self) -> &[[u32; RAMP_LEN]] {
        &self.prop_ramps
    }

    #[must_use]
    pub(crate) fn prop_box(&self, prop: usize) -> &Aabb {
        &self.prop_boxes[prop]
    }

    /// The ramps of props lit by the light grid (overbright or not).
    #[must_use]
    pub(crate) fn lit_prop_ramps(&self, overbright: bool) -> &[[u32; RAMP_LEN]] {
        &self.lit_prop_ramps[usize::from(!overbright)]
    }

    #[must_use]
    pub(crate) fn prop_light(&self, prop: usize) -> &PropLight {
        &self.prop_light[prop]
    }

    #[must_use]
    pub(crate) fn tint_ramps(&self) -> &[[u32; RAMP_LEN]] {
        &self.tint_ramps
    }

    #[must_use]
    pub(crate) fn thing_ramp(&self, thing: usize) -> &[u32; RAMP_LEN] {
        &self.thing_ramps[thing]
    }

    #[must_use]
    pub(crate) fn face_bounds(&self, face: usize) -> &Aabb {
        &self.face_bounds[face]
    }
}

/// The light a prop's vertices receive, in the prop's own frame (yaw undone, so its normals need
/// no transform): per vertex `[ambient, Dx, Dy, Dz]` with the light at a vertex of unit normal
/// `n` being `ambient + max(floor, n · D)`, in units of 256 light levels (1: twice the colour).
pub(crate) enum PropLight {
    /// No light grid: the fixed directional light of levels without one, `0.5 + 0.5·n·l` (no
    /// floor), the same at every vertex.
    Fixed([f32; 4]),
    /// Sampled from the level's light grid at each vertex (Lambert: floor 0).
    Grid(Vec<[f32; 4]>),
}

/// The fixed light's direction, for levels without a light grid.
pub(crate) const FIXED_LIGHT: glam::DVec3 = glam::DVec3::new(0.4, 0.3, 0.866);

impl PropLight {
    fn new(level: &Level, p: &crate::level::Prop, b: &Aabb) -> PropLight {
        let (sin, cos) = p.yaw.to_radians().sin_cos();
        let to_local = |d: glam::DVec3| glam::DVec3::new(d.x * cos + d.y * sin, -d.x * sin + d.y * cos, d.z);
        let Some(grid) = &level.light_grid else {
            let l = to_local(FIXED_LIGHT.normalize()).as_vec3() * 0.5;
            return PropLight::Fixed([0.5, l.x, l.y, l.z]);
        };
        let chain = &level.meshes[p.mesh as usize];
        let centre = grid.sample(((b.min + b.max) * 0.5).as_vec3()).unwrap_or_default();
        PropLight::Grid(
            chain
                .positions
                .iter()
                .map(|&v| {
                    let q = v.as_dvec3() * p.scale;
                    let w = p.origin + glam::DVec3::new(q.x * cos - q.y * sin, q.x * sin + q.y * cos, q.z);
                    let g = grid.sample(w.as_vec3()).unwrap_or(centre);
                    let d = to_local(g.directed.as_dvec3()).as_vec3() / 256.0;
                    [g.ambient / 256.0, d.x, d.y, d.z]
                })
                .collect(),
        )
    }

    /// Vertex `i`'s `[ambient, D]`.
    #[inline]
    pub(crate) fn at(&self, i: usize) -> [f32; 4] {
        match self {
            PropLight::Fixed(l) => *l,
            PropLight::Grid(v) => v[i],
        }
    }
}
