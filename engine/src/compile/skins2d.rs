//! Texture coordinates of a floor plan's faces, as vanilla Doom places them: flats world-aligned
//! (`u = x`, `v = −y`), walls from the side's start vertex along the line plus the sidedef's x
//! offset, and vertically from the pegging reference (the ceiling, the floor, or the back
//! sector's ceiling or floor by the unpegged flags) plus the y offset. Used by `extrude`.

use std::collections::HashMap;
use std::sync::Arc;

use glam::DVec2;

use crate::level::surfaces::{LightModel, MaskedWall, Palette, Sprite, Surfaces, TexInfo, Texture, ThingSprite};
use crate::source::wad::textures::WadArt;

/// The textures a level uses, collected as faces name them, and the faces' texinfo.
pub(crate) struct Skins {
    art: Arc<WadArt>,
    textures: Vec<Texture>,
    walls: HashMap<String, u32>,
    flats: HashMap<String, u32>,
    pub texinfo: Vec<TexInfo>,
    sprites: Vec<Sprite>,
    sprite_ids: HashMap<String, u32>,
    /// Per texture: its frame in its animation and the animation's length (1: still).
    anims: Vec<(u8, u8)>,
    masked: Vec<MaskedWall>,
    thing_sprites: Vec<ThingSprite>,
}

/// Which wall part a face is, with what its vertical reference needs.
#[derive(Clone, Copy)]
pub(crate) enum Part {
    /// A one-sided wall: front floor and ceiling.
    Middle { floor: f64, ceiling: f64 },
    /// Above an opening: front ceiling, back ceiling.
    Upper { ceiling: f64, back_ceiling: f64 },
    /// Below an opening: front ceiling, back floor.
    Lower { ceiling: f64, back_floor: f64 },
}

impl Skins {
    pub fn new(art: Arc<WadArt>) -> Self {
        Self {
            art,
            textures: Vec::new(),
            walls: HashMap::new(),
            flats: HashMap::new(),
            texinfo: Vec::new(),
            sprites: Vec::new(),
            sprite_ids: HashMap::new(),
            thing_sprites: Vec::new(),
            anims: Vec::new(),
            masked: Vec::new(),
        }
    }

    fn wall_id(&mut self, name: &str) -> Option<u32> {
        let art = self.art.clone();
        Self::id(&mut self.textures, &mut self.anims, &mut self.walls, &art.walls, &art.wall_anims, name)
    }

    fn flat_id(&mut self, name: &str) -> Option<u32> {
        let art = self.art.clone();
        Self::id(&mut self.textures, &mut self.anims, &mut self.flats, &art.flats, &art.flat_anims, name)
    }

    /// The index of picture `name`, adding it (with every frame of its animation, in order, so
    /// the frames are consecutive textures) on first use.
    fn id(
        textures: &mut Vec<Texture>,
        anims: &mut Vec<(u8, u8)>,
        ids: &mut HashMap<String, u32>,
        pictures: &std::collections::BTreeMap<String, Texture>,
        sequences: &[Vec<String>],
        name: &str,
    ) -> Option<u32> {
        let key = name.to_ascii_uppercase();
        if let Some(&i) = ids.get(&key) {
            return Some(i);
        }
        pictures.get(&key)?;
        let seq = sequences.iter().find(|s| s.contains(&key));
        let frames: Vec<String> = seq.cloned().unwrap_or_else(|| vec![key.clone()]);
        for (k, f) in frames.iter().enumerate() {
            if ids.contains_key(f) {
                continue;
            }
            ids.insert(f.clone(), textures.len() as u32);
            textures.push(pictures[f].clone());
            anims.push((k as u8, frames.len() as u8));
        }
        ids.get(&key).copied()
    }

    /// A floor or ceiling of flat `name` (the sky for `F_SKY1`).
    pub fn flat(&mut self, name: &str) {
        let texture =
            if crate::compile::is_sky_name(name) { self.sky_id() } else { self.flat_id(name).unwrap_or(TexInfo::NONE) };
        self.texinfo.push(TexInfo { s: [1.0, 0.0, 0.0, 0.0], t: [0.0, -1.0, 0.0, 0.0], texture });
    }

    fn sky_id(&mut self) -> u32 {
        match self.art.sky.clone() {
            Some(s) => self.wall_id(&s).unwrap_or(TexInfo::NONE),
            None => TexInfo::NONE,
        }
    }

    /// A face with no texture (a miniseg closed with a wall).
    pub fn none(&mut self) {
        self.texinfo.push(TexInfo::UNTEXTURED);
    }

    /// A sky wall (the upper part between two sky ceilings).
    pub fn sky(&mut self) {
        let texture = self.sky_id();
        self.texinfo.push(TexInfo { texture, ..TexInfo::UNTEXTURED });
    }

    /// A wall of texture `name` on the side that runs from `start` in direction `dir` (unit),
    /// with the sidedef's offsets and the line's pegging.
    #[allow(clippy::too_many_arguments)]
    pub fn wall(
        &mut self,
        name: &str,
        start: DVec2,
        dir: DVec2,
        offsets: (f64, f64),
        pegging: (bool, bool),
        part: Part,
    ) {
        let Some(texture) = self.wall_id(name) else {
            self.none();
            return;
        };
        let height = f64::from(self.textures[texture as usize].height);
        let (upper_unpegged, lower_unpegged) = pegging;
        let top = match part {
            Part::Middle { floor, ceiling } => {
                if lower_unpegged {
                    floor + height
                } else {
                    ceiling
                }
            }
            Part::Upper { ceiling, back_ceiling } => {
                if upper_unpegged {
                    ceiling
                } else {
                    back_ceiling + height
                }
            }
            Part::Lower { ceiling, back_floor } => {
                if lower_unpegged {
                    ceiling
                } else {
                    back_floor
                }
            }
        };
        // Keep the constant terms small (exact in f32) by whole texture repeats.
        let width = f64::from(self.textures[texture as usize].column_mask() + 1);
        let s0 = (offsets.0 - dir.dot(start)).rem_euclid(width);
        let t0 = (top + offsets.1).rem_euclid(height);
        self.texinfo.push(TexInfo {
            s: [dir.x as f32, dir.y as f32, 0.0, s0 as f32],
            t: [0.0, 0.0, -1.0, t0 as f32],
            texture,
        });
    }

    /// How a thing of `doom_type` standing where the sector has `light`, `floor` and `ceiling`
    /// is drawn.
    pub fn thing(&mut self, doom_type: u16, light: u8, floor: f64, ceiling: f64) {
        let Some((rot, fullbright, hanging)) = self.art.things.get(&doom_type) else {
            self.thing_sprites.push(ThingSprite::NONE);
            return;
        };
        let mut rotations = [(TexInfo::NONE, false); 8];
        for (r, (lump, mirrored)) in rotations.iter_mut().zip(rot) {
            let id = match self.sprite_ids.get(lump) {
                Some(&i) => i,
                None => {
                    let i = self.sprites.len() as u32;
                    self.sprites.push(self.art.sprites[lump].clone());
                    self.sprite_ids.insert(lump.clone(), i);
                    i
                }
            };
            *r = (id, *mirrored);
        }
        self.thing_sprites.push(ThingSprite {
            rotations,
            light,
            fullbright: *fullbright,
            hanging: *hanging,
            floor: floor as f32,
            ceiling: ceiling as f32,
        });
    }

    /// The middle textures of `map`'s two-sided lines, drawn masked: each side's picture on a
    /// quad over the opening, placed as vanilla places it (from the lower ceiling down, or from
    /// the higher floor up when lower-unpegged, plus the y offset) and not tiled vertically.
    pub fn masked_walls(&mut self, map: &crate::source::Map2D) {
        for l in &map.lines {
            let Some(back) = &l.back else { continue };
            for (sd, other, v_start, v_end) in [(&l.front, back, l.v1, l.v2), (back, &l.front, l.v2, l.v1)] {
                let name = sd.middle.to_ascii_uppercase();
                let Some(pic) = self.art.masked.get(&name) else { continue };
                let (s, o) = (&map.sectors[sd.sector as usize], &map.sectors[other.sector as usize]);
                let (floor, ceil) = (s.floor.max(o.floor), s.ceiling.min(o.ceiling));
                let h = f64::from(pic.height);
                let top = if l.lower_unpegged { floor + h } else { ceil } + sd.y_offset;
                let (z0, z1) = (floor.max(top - h), ceil.min(top));
                if z1 - z0 <= 1e-6 {
                    continue;
                }
                let (a, b) = (map.vertices[v_start as usize], map.vertices[v_end as usize]);
                let (a, b) = (DVec2::new(a.0, a.1), DVec2::new(b.0, b.1));
                let dir = (b - a).normalize_or_zero();
                let id = match self.sprite_ids.get(&format!("masked:{name}")) {
                    Some(&i) => i,
                    None => {
                        let i = self.sprites.len() as u32;
                        self.sprites.push(pic.clone());
                        self.sprite_ids.insert(format!("masked:{name}"), i);
                        i
                    }
                };
                let width = f64::from(pic.width.max(1));
                let mut light = i32::from(s.light >> 4);
                if a.y == b.y {
                    light -= 1;
                } else if a.x == b.x {
                    light += 1;
                }
                self.masked.push(MaskedWall {
                    a: [a.x as f32, a.y as f32],
                    b: [b.x as f32, b.y as f32],
                    z0: z0 as f32,
                    z1: z1 as f32,
                    texinfo: TexInfo {
                        s: [dir.x as f32, dir.y as f32, 0.0, (sd.x_offset - dir.dot(a)).rem_euclid(width) as f32],
                        t: [0.0, 0.0, -1.0, top as f32],
                        texture: id,
                    },
                    light: light.clamp(0, 15) as u8,
                });
            }
        }
    }

    /// The level's surfaces.
    pub fn finish(self) -> Surfaces {
        let sky = self.walls.get(self.art.sky.as_deref().unwrap_or("")).copied().unwrap_or(TexInfo::NONE);
        Surfaces {
            light: LightModel::Doom,
            palette: Palette { rgb: self.art.palette.clone(), colormap: self.art.colormap.clone() },
            textures: self.textures,
            texinfo: self.texinfo,
            sky,
            sprites: self.sprites,
            thing_sprites: self.thing_sprites,
            mips: Vec::new(),
            anims: if self.anims.iter().any(|a| a.1 > 1) { self.anims } else { Vec::new() },
            masked: self.masked,
            // A 2D map's faces without a picture keep no texture (TexInfo::NONE): `mapc info`
            // finds those from the faces.
            missing: Vec::new(),
        }
    }
}
