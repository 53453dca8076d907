//! A level prepared for rendering: per-face colour ramps and bounds, the things' and props'
//! ramps, computed once when the level is loaded.

use super::options::PROP_BANDS;
use super::shade::{build_ramp, RAMP_LEN};
use super::texture::Skin;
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
        let prop_boxes = level.props.iter().map(|p| p.world_box(&level.meshes[p.mesh as usize])).collect();
        let skin = level.surfaces.as_ref().map(|s| Skin::new(&level, s));
        Self { level, thing_ramps, prop_ramps, tint_ramps, prop_boxes, face_ramp, ramps, face_bounds, skin }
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
