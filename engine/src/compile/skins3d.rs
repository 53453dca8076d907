//! Stage: the textures of a brush map's faces. Each face takes the texture axes of the brush
//! side it was cut from (found by material and plane; Quake's default axes for the plane when no
//! side matches, as qbsp gives a side without axes), the texture's mip levels from the map's
//! WAD2 files, and a light table built from the palette (32 rows darkening to black, the
//! palette's full-bright colours kept). Until the light stage exists, faces are lit by their
//! orientation ([`LightModel::Orientation`]).

use std::collections::HashMap;

use glam::DVec3;

use super::LevelBuilder;
use crate::level::surfaces::{LightModel, Palette, Surfaces, TexInfo, Texture};
use crate::level::MaterialFlags;
use crate::source::map3d::{Map3D, TexAxes};

/// Quake's full-bright palette entries (never darkened).
const FULLBRIGHT_FROM: usize = 224;

#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct SkinStats {
    pub textured_faces: usize,
    pub textures: usize,
    pub missing: usize,
}

/// A plane's normal and distance, rounded.
type PlaneKey = (i64, i64, i64, i64);

/// Quantised plane key: the side a face lies on has the same plane to within rounding.
fn plane_key(n: DVec3, d: f64) -> PlaneKey {
    let q = |v: f64| (v * 1.0e4).round() as i64;
    (q(n.x), q(n.y), q(n.z), (d * 1.0e2).round() as i64)
}

/// A palette's light rows: row `r` is each colour at `1 − r/32` brightness, matched to the
/// nearest palette colour; full-bright entries stay themselves.
fn light_rows(palette: &[[u8; 3]]) -> Vec<u8> {
    crate::source::procedural::light_rows_keeping(palette, FULLBRIGHT_FROM, true)
}

/// Give every face of `lb` its texture and axes from `map`'s art (nothing when it has none).
pub(crate) fn build(map: &Map3D, lb: &mut LevelBuilder) -> SkinStats {
    let Some(art) = map.art.as_ref() else { return SkinStats::default() };
    let mut axes: HashMap<(String, PlaneKey), TexAxes> = HashMap::new();
    for b in &map.brushes {
        for s in &b.sides {
            // The later brush's side gives a face on a shared plane (qbsp's order), and so its axes.
            if let Some(a) = s.axes {
                axes.insert((s.material.to_ascii_uppercase(), plane_key(s.plane.normal, s.plane.dist)), a);
            }
        }
    }
    let mut textures: Vec<Texture> = Vec::new();
    let mut mips: Vec<u8> = Vec::new();
    let mut ids: HashMap<String, u32> = HashMap::new();
    let mut texinfo = Vec::with_capacity(lb.faces.len());
    let mut stats = SkinStats::default();
    let mut sky: Option<u32> = None;
    for f in &lb.faces {
        let m = &lb.materials[f.material as usize];
        let name = m.name.to_ascii_uppercase();
        let Some(levels) = art.textures.get(&name) else {
            texinfo.push(TexInfo::UNTEXTURED);
            continue;
        };
        let is_sky = m.flags.has(MaterialFlags::SKY);
        let id = *ids.entry(name.clone()).or_insert_with(|| {
            let i = textures.len() as u32;
            for (k, t) in levels.iter().enumerate() {
                textures.push(t.clone());
                mips.push((levels.len() - k) as u8);
            }
            i
        });
        if is_sky {
            sky.get_or_insert(id);
        }
        let p = &lb.planes[f.plane as usize];
        let a = axes
            .get(&(name, plane_key(p.normal, p.dist)))
            .copied()
            .unwrap_or_else(|| TexAxes::standard(p.normal, [0.0, 0.0], 0.0, [1.0, 1.0]));
        let f32s = |v: [f64; 4]| v.map(|x| x as f32);
        texinfo.push(TexInfo { s: f32s(a.s), t: f32s(a.t), texture: id });
        stats.textured_faces += 1;
    }
    stats.textures = ids.len();
    stats.missing = art.missing.len();
    lb.surfaces = Some(Surfaces {
        light: LightModel::Orientation,
        palette: Palette { rgb: art.palette.clone(), colormap: light_rows(&art.palette) },
        textures,
        texinfo,
        sky: sky.unwrap_or(TexInfo::NONE),
        sprites: Vec::new(),
        thing_sprites: Vec::new(),
        mips,
        anims: Vec::new(),
        masked: Vec::new(),
        missing: art.missing.iter().cloned().collect(),
    });
    stats
}
