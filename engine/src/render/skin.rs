//! Textures prepared for drawing, once a level is loaded ([`Skin::new`]): the colour of every
//! palette index at every light row, Doom's light tables (vanilla's `zlight` and `scalelight`),
//! how each face is painted, every texture's texels and every lightmap's luxels. What a face
//! looks like in one frame is chosen in `paint`; the pixels are written by the rows of `rows`,
//! `sky` and `texel`.

use super::camera::View;
use super::shade::pack;
use crate::level::surfaces::{LightModel, Surfaces, TexInfo};
use crate::level::{FaceKind, Level, MaterialFlags};

/// Entries of a light table (vanilla's `MAXLIGHTZ`; wall tables, 48 long, are padded).
pub(super) const LIGHT_TABLE: usize = 128;
/// Colour rows a light table names: every table's entries are below this (vanilla's
/// `NUMCOLORMAPS`; see `Skin::new`), and a skin's colour table holds at least this many rows.
pub(super) const LIGHT_ROWS: usize = 32;
/// A light row premultiplied by 256 ([`TexRow::light_row`]) is within this mask.
pub(super) const LROW_MASK: u32 = (LIGHT_ROWS as u32 - 1) << 8;
/// Vanilla's light levels (sector light >> 4).
const LIGHT_LEVELS: usize = 16;
/// Vanilla's `MAXLIGHTSCALE`.
const MAX_LIGHT_SCALE: usize = 48;
/// Where walls sample `v` in a pixel (see [`TexShade`]).
pub(super) const WALL_V_SHIFT: f32 = -0.5;
pub(super) const U_SHIFT: f32 = -0.5;
/// Sky texture columns per full turn (vanilla: angle >> 22).
const SKY_COLUMNS: f64 = 1024.0;

/// How one face is painted, decided at load.
#[derive(Clone, Copy, Debug)]
pub(super) enum FacePaint {
    Ramp,
    Texture {
        texture: u32,
        light: u16,
        wall: bool,
        mips: u8,
        texel_scale: f32,
        /// The face has a baked lightmap (Skin::lightmaps).
        lightmap: bool,
    },
    /// Doom's sky (vanilla's screen mapping).
    Sky,
    /// Quake's sky: two layers by view direction, scrolling with time.
    QuakeSky,
    /// A Quake liquid: its texture warped with time, full bright.
    Warp {
        texture: u32,
    },
}

/// A level's textures prepared for drawing: colours per light row, light tables, each face's paint.
pub(crate) struct Skin {
    /// `lut[row * 256 + index]`: the colour of palette index `index` at light row `row`.
    pub(super) lut: Vec<u32>,
    /// Light tables: walls then flats, [`LIGHT_LEVELS`] each, a light row per index.
    pub(super) tables: Vec<[u8; LIGHT_TABLE]>,
    pub(super) faces: Vec<FacePaint>,
    /// Where each texture's texels are in `pixels`, and how its columns wrap.
    pub(super) textures: Vec<TexEntry>,
    pub(super) pixels: Vec<u8>,
    pub(super) sky: Option<u32>,
    /// Per face, its lightmap (when it has one and a texture to light).
    pub(super) lightmaps: Vec<Option<LmFace>>,
    /// Every face's luxels, `0x00RRGGBB`, each face's followed by `width + 1` of padding.
    pub(super) luxels: Vec<u32>,
    /// This skin's number among those built (the surface cache's key).
    id: u64,
    /// Per thing (as `Surfaces::thing_sprites`), how far its sprite's top edge reaches in any
    /// rotation (see [`Skin::thing_reach`]).
    thing_reach: Vec<ThingReach>,
}

/// A texture of a [`Skin`]: where its texels start in [`Skin::pixels`], its size, and how its
/// columns wrap: Doom's at the largest power of two not above the width (vanilla's mask, and
/// `wrap == mask + 1`), Quake's at the width itself (a 96-wide trim repeats every 96 texels).
#[derive(Clone, Copy, Debug)]
pub(super) struct TexEntry {
    pub offset: usize,
    pub width: u32,
    pub height: u32,
    pub mask: u32,
    pub wrap: u32,
}

impl TexEntry {
    /// Its columns wrap by the mask (the wrap is the mask's period).
    #[must_use]
    pub fn masked_columns(self) -> bool {
        self.wrap == self.mask + 1
    }

    /// Its texels, row by row.
    #[must_use]
    pub fn texels(self, pixels: &[u8]) -> &[u8] {
        &pixels[self.offset..self.offset + (self.width * self.height) as usize]
    }
}

/// How far a thing's sprite reaches: every rotation's picture spans at most `side` map units
/// either side of the thing across the view, its top edge at a height in `top`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ThingReach {
    pub side: f64,
    pub top: (f64, f64),
}

/// A face's lightmap prepared for drawing: where its luxels are and its axes in luxels
/// (`ls = s[0..3]·P + s[3]`, luxel `(0, 0)` at `ls = lt = 0`).
#[derive(Clone, Copy, Debug)]
pub(super) struct LmFace {
    pub offset: usize,
    pub width: u32,
    pub height: u32,
    pub s: [f32; 4],
    pub t: [f32; 4],
    /// The face's extents in mip-0 texture space: `[u_min, u_max, v_min, v_max]`.
    pub extents: [f64; 4],
    /// Luxel coordinates as affine functions of texture coordinates on the face's plane,
    /// `ls = a·u + b·v + c`, `lt = d·u + e·v + f`, or `None` when the texture axes do not span
    /// the plane (such a face is lit per pixel, not from a surface).
    pub from_texture: Option<[f64; 6]>,
    /// Its texture animates: lit per pixel (a surface would hold one frame).
    pub animated: bool,
}

/// The light table of no light at all (row 0 everywhere): `fullbright` shading and lightmapped
/// faces, whose light comes from the lightmap.
pub(super) const FULLBRIGHT: u16 = 2 * LIGHT_LEVELS as u16;

/// A texture coordinate (mip 0) of world point `p` along texture axis `axis`.
fn tex_coord(axis: &[f32; 4], p: glam::DVec3) -> f64 {
    f64::from(axis[0]) * p.x + f64::from(axis[1]) * p.y + f64::from(axis[2]) * p.z + f64::from(axis[3])
}

/// The luxel coordinates `(ls, lt)` of the point of plane `n·p = dist` at texture coordinates
/// `(u, v)`, as affine functions of `(u, v)` (see [`LmFace::from_texture`]).
fn luxels_from_texture(ti: &TexInfo, n: glam::DVec3, dist: f64, s: &[f32; 4], t: &[f32; 4]) -> Option<[f64; 6]> {
    let row = |a: &[f32; 4]| glam::DVec3::new(f64::from(a[0]), f64::from(a[1]), f64::from(a[2]));
    let m = glam::DMat3::from_cols(row(&ti.s), row(&ti.t), n).transpose();
    if m.determinant().abs() < 1e-9 {
        return None;
    }
    let inv = m.inverse();
    // The point at (u, v): inv·(u − s₃, v − t₃, dist).
    let at = |u: f64, v: f64| inv * glam::DVec3::new(u - f64::from(ti.s[3]), v - f64::from(ti.t[3]), dist);
    let (p0, pu, pv) = (at(0.0, 0.0), at(1.0, 0.0), at(0.0, 1.0));
    let l = |a: &[f32; 4], p: glam::DVec3| tex_coord(a, p);
    let (s0, t0) = (l(s, p0), l(t, p0));
    Some([l(s, pu) - s0, l(s, pv) - s0, s0, l(t, pu) - t0, l(t, pv) - t0, t0])
}

/// Skins built so far, for telling levels apart in a renderer's surface cache.
static SKINS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

/// vanilla's `zlight`/`scalelight` start: `((LIGHTLEVELS − 1 − i)·2)·NUMCOLORMAPS/LIGHTLEVELS`.
fn start_map(level: usize) -> i32 {
    ((LIGHT_LEVELS - 1 - level) as i32 * 2) * 32 / LIGHT_LEVELS as i32
}

/// vanilla's `scalelight[level][j]` (320 columns, full view width).
fn wall_row(level: usize, j: usize) -> u8 {
    (start_map(level) - j as i32 / 2).clamp(0, 31) as u8
}

/// vanilla's `zlight[level][j]`.
fn flat_row(level: usize, j: usize) -> u8 {
    // FixedDiv(160 << 16, (j + 1) << 20) >> 12
    let scale = (((160i64 << 16) << 16) / ((j as i64 + 1) << 20)) >> 12;
    (start_map(level) - (scale / 2) as i32).clamp(0, 31) as u8
}

impl Skin {
    pub fn new(level: &Level, surf: &Surfaces) -> Self {
        let rows = surf.palette.rows().max(1);
        let mut lut = Vec::with_capacity(rows * 256);
        for r in 0..rows {
            for i in 0..256 {
                let idx =
                    if surf.palette.colormap.is_empty() { i } else { surf.palette.colormap[r * 256 + i] as usize };
                lut.push(pack(surf.palette.rgb[idx]));
            }
        }
        // Every row a light table may name exists (a palette of fewer rows repeats its last).
        while lut.len() < LIGHT_ROWS * 256 {
            lut.push(lut[lut.len() - 256]);
        }
        let mut tables = Vec::with_capacity(2 * LIGHT_LEVELS);
        for l in 0..LIGHT_LEVELS {
            let mut t = [0u8; LIGHT_TABLE];
            for (j, e) in t.iter_mut().enumerate() {
                *e = wall_row(l, j.min(MAX_LIGHT_SCALE - 1));
            }
            tables.push(t);
        }
        for l in 0..LIGHT_LEVELS {
            let mut t = [0u8; LIGHT_TABLE];
            for (j, e) in t.iter_mut().enumerate() {
                *e = flat_row(l, j);
            }
            tables.push(t);
        }
        tables.push([0u8; LIGHT_TABLE]);
        let lit = matches!(surf.light, LightModel::Doom | LightModel::Orientation) && rows >= 32;
        let orientation = surf.light == LightModel::Orientation;
        let faces = level
            .faces
            .iter()
            .zip(&surf.texinfo)
            .map(|(f, ti)| {
                let m = &level.materials[f.material as usize];
                if m.flags.has(MaterialFlags::SKY) {
                    return match (surf.sky != TexInfo::NONE, surf.light) {
                        (false, _) => FacePaint::Ramp,
                        (true, LightModel::Orientation) => FacePaint::QuakeSky,
                        (true, _) => FacePaint::Sky,
                    };
                }
                if m.flags.has(MaterialFlags::LIQUID)
                    && surf.light == LightModel::Orientation
                    && ti.texture != TexInfo::NONE
                {
                    return FacePaint::Warp { texture: ti.texture };
                }
                if ti.texture == TexInfo::NONE || !lit {
                    return FacePaint::Ramp;
                }
                let mips = surf.mips.get(ti.texture as usize).copied().unwrap_or(1).max(1);
                let texel_scale = (ti.s[0] * ti.s[0] + ti.s[1] * ti.s[1] + ti.s[2] * ti.s[2]).sqrt();
                let n = level.planes[f.plane as usize].normal;
                if orientation {
                    // As the flat look: up and down faces as lit, x-facing darker, y-facing brighter.
                    let l = i32::from(f.light >> 4)
                        + if n.z.abs() > 0.7 {
                            0
                        } else if n.x.abs() > 0.95 {
                            -1
                        } else {
                            i32::from(n.y.abs() > 0.95)
                        };
                    let l = l.clamp(0, LIGHT_LEVELS as i32 - 1) as u16;
                    return FacePaint::Texture {
                        texture: ti.texture,
                        light: LIGHT_LEVELS as u16 + l,
                        wall: false,
                        mips,
                        texel_scale,
                        lightmap: false,
                    };
                }
                let wall = !matches!(f.kind, FaceKind::Floor | FaceKind::Ceiling);
                let mut l = i32::from(f.light >> 4);
                if wall {
                    // Fake contrast: walls along x (v1.y == v2.y) a level darker, along y brighter.
                    if n.y.abs() == 1.0 {
                        l -= 1;
                    } else if n.x.abs() == 1.0 {
                        l += 1;
                    }
                }
                let l = l.clamp(0, LIGHT_LEVELS as i32 - 1) as u16;
                FacePaint::Texture {
                    texture: ti.texture,
                    light: if wall { l } else { LIGHT_LEVELS as u16 + l },
                    wall,
                    mips,
                    texel_scale,
                    lightmap: false,
                }
            })
            .collect::<Vec<FacePaint>>();
        let mut faces = faces;
        let (mut lightmaps, mut luxels) = (vec![None; faces.len()], Vec::new());
        if let Some(lm) = &level.lightmaps {
            for (fi, (paint, fl)) in faces.iter_mut().zip(&lm.faces).enumerate() {
                let FacePaint::Texture { lightmap, .. } = paint else { continue };
                if fl.offset == crate::level::lightmap::FaceLightmap::NONE {
                    continue;
                }
                let (w, h) = (u32::from(fl.width), u32::from(fl.height));
                let offset = luxels.len();
                for j in 0..h as usize {
                    for i in 0..w as usize {
                        let [r, g, b] = lm.luxel(fi, i, j).unwrap_or([0; 3]);
                        luxels.push(pack([r, g, b]));
                    }
                }
                // Padding: the bilinear read past the last luxel (weight 0, see `LitRow`).
                luxels.extend(std::iter::repeat_n(0, w as usize + 1));
                let k = 1.0 / crate::level::lightmap::LUXEL as f32;
                let axis = |a: &[f32; 4], o: i32| [a[0] * k, a[1] * k, a[2] * k, a[3] * k - o as f32];
                let (s, t) = (axis(&fl.s, fl.s0), axis(&fl.t, fl.t0));
                let face = &level.faces[fi];
                let ti = &surf.texinfo[fi];
                let mut extents = [f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY];
                for p in level.face_points(face) {
                    let (u, v) = (tex_coord(&ti.s, p), tex_coord(&ti.t, p));
                    extents = [extents[0].min(u), extents[1].max(u), extents[2].min(v), extents[3].max(v)];
                }
                let plane = &level.planes[face.plane as usize];
                let animated = surf.anims.get(ti.texture as usize).is_some_and(|&(_, n)| n > 1);
                lightmaps[fi] = Some(LmFace {
                    offset,
                    width: w,
                    height: h,
                    s,
                    t,
                    extents,
                    from_texture: luxels_from_texture(ti, plane.normal, plane.dist, &s, &t),
                    animated,
                });
                *lightmap = true;
            }
        }
        let mut pixels = Vec::new();
        let mut textures = Vec::with_capacity(surf.textures.len());
        for t in &surf.textures {
            let mask = t.column_mask();
            let wrap = if level.family == crate::level::Family::Doom { mask + 1 } else { u32::from(t.width.max(1)) };
            textures.push(TexEntry {
                offset: pixels.len(),
                width: u32::from(t.width),
                height: u32::from(t.height),
                mask,
                wrap,
            });
            pixels.extend_from_slice(&t.pixels);
        }
        let sky = (surf.sky != TexInfo::NONE).then_some(surf.sky);
        let id = SKINS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let thing_reach = surf
            .thing_sprites
            .iter()
            .map(|ts| {
                let (mut side, mut top) = (0.0f64, (f64::INFINITY, f64::NEG_INFINITY));
                for &(si, _) in &ts.rotations {
                    let Some(sp) = surf.sprites.get(si as usize) else { continue };
                    let (left, width) = (f64::from(sp.left), f64::from(sp.width));
                    side = side.max(left.abs()).max((width - left).abs());
                    let t = if ts.hanging { f64::from(ts.ceiling) } else { f64::from(ts.floor) + f64::from(sp.top) };
                    top = (top.0.min(t), top.1.max(t));
                }
                ThingReach { side, top }
            })
            .collect();
        Self { lut, tables, faces, textures, pixels, sky, lightmaps, luxels, id, thing_reach }
    }

    /// This skin's number (see [`super::surfcache::SurfaceCache`]).
    pub fn id(&self) -> u64 {
        self.id
    }

    /// The colours (by palette index) of a sprite at `scale` (screen pixels per texel, for a
    /// 320-wide screen) in a sector of `light`: Doom's `spritelights`, or full bright.
    pub fn sprite_colours(&self, light: u8, fullbright: bool, scale: f64) -> &[u32] {
        let row = if fullbright || self.lut.len() < 32 * 256 {
            0
        } else {
            // vanilla: xscale >> LIGHTSCALESHIFT, xscale = projection / z in 16.16.
            let index = ((scale * 16.0) as usize).min(MAX_LIGHT_SCALE - 1);
            usize::from(self.tables[usize::from(light >> 4)][index])
        };
        &self.lut[row * 256..row * 256 + 256]
    }

    /// How far thing `ti`'s sprite reaches (see [`ThingReach`]); `None` without a sprite.
    pub fn thing_reach(&self, ti: usize) -> Option<ThingReach> {
        self.thing_reach.get(ti).copied().filter(|r| r.top.0 <= r.top.1)
    }

    /// The light table of Doom wall light level `level` (0–15), indexed by scale (see
    /// [`TexShade`]), and the colour rows it indexes (`lut[row·256 + index]`).
    pub fn wall_light(&self, level: u8) -> (&[u8; LIGHT_TABLE], &[u32]) {
        (&self.tables[usize::from(level.min(15))], &self.lut)
    }

    /// The sky's texture columns of each screen column for this view (empty without sky).
    pub fn sky_columns(&self, view: &View, out: &mut Vec<i32>) {
        out.clear();
        if self.sky.is_none() {
            return;
        }
        for x in 0..view.width {
            // vanilla takes the column's angle at its left edge (`xtoviewangle[x]`).
            let d = view.forward + view.right * ((x as f64 - view.cx) / view.focal);
            let turns = d.y.atan2(d.x) / std::f64::consts::TAU;
            out.push((turns * SKY_COLUMNS).floor() as i64 as i32);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn light_tables_are_vanillas() {
        // Light level 15 (sector light 240+): full light near, a little darker far.
        assert_eq!(flat_row(15, 0), 0);
        assert_eq!(wall_row(15, 0), 0);
        // Level 0: startmap 60, always the darkest row but near.
        assert_eq!(wall_row(0, 0), 31);
        assert_eq!(wall_row(8, 0), 28);
        assert_eq!(wall_row(8, 47), 5);
        // zlight: FixedDiv(160 << 16, (j + 1) << 20) >> 12 = 160 / (j + 1), halved.
        assert_eq!(flat_row(8, 0), 0);
        assert_eq!(flat_row(8, 9), 28 - 8);
        assert_eq!(flat_row(8, 127), 28);
        for l in 0..LIGHT_LEVELS {
            for j in 1..LIGHT_TABLE {
                assert!(flat_row(l, j) >= flat_row(l, j - 1), "farther is never brighter");
            }
        }
    }
}
