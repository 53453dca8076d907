//! Why this file is long: it is the one pixel function of every textured face kind (Doom walls
//! and flats, both skies, liquids) with the per-frame set-up that feeds it; the span writers and
//! the ray cast call these row functions, and keeping them together keeps them identical.
//!
//! Textured, lit pixels. The colour of a textured pixel is a pure function of (face, pixel
//! centre): `u·w`, `v·w` and `w` are affine in the screen and evaluated in f32 in one fixed
//! order (`(c + b·yc) + a·xc`) by every method, then `u = (u·w)/w` exactly per pixel — perspective
//! correct, and the same bits in the rasterizers and the ray caster. Light is Doom's: a light
//! row of `COLORMAP` from the sector light and the pixel's `w` (walls by scale, flats by
//! distance, the fake contrast on axis-aligned walls), then `palette[colormap[row][texel]]`.
//! The sky is the map's sky texture mapped to the screen as vanilla maps it (a column per
//! angle, 1024 per turn; rows from the screen row), at full brightness.

use super::camera::View;
use super::faces::Frame;
use super::options::Shading;
use super::shade::{pack, ramp_index, RAMP_LEN};
use super::surfcache::{Surface, MAX_SURFACE_TEXELS, MIPS};
use crate::level::surfaces::{LightModel, Surfaces, TexInfo};
use crate::level::{FaceKind, Level, MaterialFlags};

/// Entries of a light table (vanilla's `MAXLIGHTZ`; wall tables, 48 long, are padded).
const LIGHT_TABLE: usize = 128;
/// Colour rows a light table names: every table's entries are below this (vanilla's
/// `NUMCOLORMAPS`; see `Skin::new`), and a skin's colour table holds at least this many rows.
const LIGHT_ROWS: usize = 32;
/// A light row premultiplied by 256 ([`TexRow::light_row`]) is within this mask.
const LROW_MASK: u32 = (LIGHT_ROWS as u32 - 1) << 8;
/// Vanilla's light levels (sector light >> 4).
const LIGHT_LEVELS: usize = 16;
/// Vanilla's `MAXLIGHTSCALE`.
const MAX_LIGHT_SCALE: usize = 48;
/// Where walls sample `v` in a pixel (see [`TexShade`]).
const WALL_V_SHIFT: f32 = -0.5;
const U_SHIFT: f32 = -0.5;
/// Sky texture columns per full turn (vanilla: angle >> 22).
const SKY_COLUMNS: f64 = 1024.0;

/// How one face is painted, decided at load.
#[derive(Clone, Copy, Debug)]
enum FacePaint {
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
    lut: Vec<u32>,
    /// Light tables: walls then flats, [`LIGHT_LEVELS`] each, a light row per index.
    tables: Vec<[u8; LIGHT_TABLE]>,
    faces: Vec<FacePaint>,
    /// Textures as (offset into `pixels`, width, height, column mask, column wrap): Doom's
    /// columns wrap at the largest power of two not above the width (vanilla's mask), Quake's
    /// at the width itself (a 96-wide trim repeats every 96 texels).
    textures: Vec<(usize, u32, u32, u32, u32)>,
    pixels: Vec<u8>,
    sky: Option<u32>,
    /// Per face, its lightmap (when it has one and a texture to light).
    lightmaps: Vec<Option<LmFace>>,
    /// Every face's luxels, `0x00RRGGBB`, each face's followed by `width + 1` of padding.
    luxels: Vec<u32>,
    /// This skin's number among those built (the surface cache's key).
    id: u64,
    /// Per thing (as `Surfaces::thing_sprites`), how far its sprite's top edge reaches in any
    /// rotation (see [`Skin::thing_reach`]).
    thing_reach: Vec<ThingReach>,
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
struct LmFace {
    offset: usize,
    width: u32,
    height: u32,
    s: [f32; 4],
    t: [f32; 4],
    /// The face's extents in mip-0 texture space: `[u_min, u_max, v_min, v_max]`.
    extents: [f64; 4],
    /// Luxel coordinates as affine functions of texture coordinates on the face's plane,
    /// `ls = a·u + b·v + c`, `lt = d·u + e·v + f`, or `None` when the texture axes do not span
    /// the plane (such a face is lit per pixel, not from a surface).
    from_texture: Option<[f64; 6]>,
    /// Its texture animates: lit per pixel (a surface would hold one frame).
    animated: bool,
}

/// The light table of no light at all (row 0 everywhere): `fullbright` shading and lightmapped
/// faces, whose light comes from the lightmap.
const FULLBRIGHT: u16 = 2 * LIGHT_LEVELS as u16;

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
                let k = 1.0 / crate::compile::light::LUXEL as f32;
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
            textures.push((pixels.len(), u32::from(t.width), u32::from(t.height), mask, wrap));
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

    /// The shade of `texture` with screen gradients `u`, `v`, light table `light`, light scales
    /// `(kw, kz)`, row shift `v_shift` and the screen's centre pixel `centre` (see [`TexShade`]).
    fn tex_shade(
        &self,
        texture: u32,
        (u, v): ([f32; 3], [f32; 3]),
        light: u16,
        (kw, kz): (f32, f32),
        v_shift: f32,
        centre: (i32, i32),
    ) -> TexShade<'_> {
        let (off, w, h, mask, wrap) = self.textures[texture as usize];
        TexShade {
            u,
            v,
            pixels: &self.pixels[off..off + (w * h) as usize],
            width: w,
            height: h as f32,
            inv_height: 1.0 / h as f32,
            hmax: h as i32 - 1,
            hmod: fastmod_multiplier(h),
            mask,
            wrap: wrap as f32,
            inv_wrap: 1.0 / wrap as f32,
            wmax: wrap as i32 - 1,
            masked_columns: wrap == mask + 1,
            shifts_rows: shifts_rows(w, h, mask),
            light: &self.tables[usize::from(light)],
            kw,
            kz,
            lut: &self.lut,
            v_shift,
            centre,
        }
        .checked()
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

    /// How face `fi` is painted in this view, given its `w` gradient `(a, b, c)`.
    pub fn paint<'s>(&'s self, frame: &Frame<'s>, surf: &Surfaces, fi: usize, (a, b, c): (f64, f64, f64)) -> Paint<'s> {
        let (view, time) = (frame.view, frame.options.time);
        let bounds = frame.scene.face_bounds(fi);
        match self.faces[fi] {
            FacePaint::Ramp => Paint::Ramp,
            FacePaint::QuakeSky => {
                let Some(sky) = self.sky else { return Paint::Ramp };
                let (off, w, h, _, _) = self.textures[sky as usize];
                if w < 256 || h < 128 {
                    return Paint::Ramp;
                }
                let f = view.focal;
                let v3 = |d: glam::DVec3| [d.x as f32, d.y as f32, d.z as f32];
                // The ray through (x, y): forward + right·(x − cx)/f − up·(y − cy)/f.
                Paint::QuakeSky(QuakeSkyShade {
                    pixels: &self.pixels[off..off + (w * h) as usize],
                    width: w,
                    base: v3(view.forward - view.right * (view.cx / f) + view.up * (view.cy / f)),
                    dx: v3(view.right / f),
                    dy: v3(-view.up / f),
                    time: time as f32,
                    lut: &self.lut[..256],
                })
            }
            FacePaint::Warp { texture } => {
                let ti = &surf.texinfo[fi];
                let (_, _, h, _, wrap) = self.textures[texture as usize];
                let u = screen_axis(view, &ti.s, 1.0, f64::from(wrap), (a, b, c));
                let v = screen_axis(view, &ti.t, 1.0, f64::from(h), (a, b, c));
                Paint::Warp(self.tex_shade(
                    texture,
                    (u, v),
                    0,
                    (0.0, 0.0),
                    (time as f32).rem_euclid(std::f32::consts::TAU * 8.0),
                    (view.cx.floor() as i32, view.cy.floor() as i32),
                ))
            }
            FacePaint::Sky => {
                let Some(sky) = self.sky else { return Paint::Ramp };
                let sky_cols = frame.sky_cols.get_or_init(|| {
                    let mut cols = Vec::with_capacity(view.width);
                    self.sky_columns(view, &mut cols);
                    cols
                });
                if sky_cols.len() != view.width {
                    return Paint::Ramp;
                }
                let (off, w, h, mask, _) = self.textures[sky as usize];
                // Vanilla: texture row = 100 + (y − centre)·(200 / height) at 320x200.
                let scale = 200.0 / view.height as f64;
                Paint::Sky(SkyShade {
                    pixels: &self.pixels[off..off + (w * h) as usize],
                    width: w,
                    height: h as i32,
                    mask,
                    cols: sky_cols,
                    row0: (100.0 - view.cy * scale) as f32,
                    row_step: scale as f32,
                    lut: &self.lut[..256],
                })
            }
            FacePaint::Texture { texture, light, wall, mips, texel_scale, lightmap } => {
                let ti = &surf.texinfo[fi];
                // The mip level: texels per pixel at the face's nearest point, as a power of two.
                let mip = if mips > 1 {
                    let o = view.origin;
                    let d = (bounds.min - o).max(o - bounds.max).max(glam::DVec3::ZERO).length().max(1.0);
                    let tpp = f64::from(texel_scale) * d / view.focal;
                    (tpp.max(1.0).log2().floor() as u8).min(mips - 1)
                } else {
                    0
                };
                // Animated textures and flats: vanilla's 8 tics (of 35 a second) a frame.
                let texture = match surf.anims.get(texture as usize) {
                    Some(&(k, n)) if n > 1 && time > 0.0 => {
                        let frame = ((time * 35.0 / 8.0) as u64 % u64::from(n)) as u32;
                        texture - u32::from(k) + (u32::from(k) + frame) % u32::from(n)
                    }
                    _ => texture,
                };
                let texture = texture + u32::from(mip);
                let k = 1.0 / f64::from(1u32 << mip);
                let (_, _, h, _, wrap) = self.textures[texture as usize];
                let u = screen_axis(view, &ti.s, k, f64::from(wrap), (a, b, c));
                let v = screen_axis(view, &ti.t, k, f64::from(h), (a, b, c));
                // Walls: vanilla's scale index `(centrex·16)/z` for a 320-wide screen; flats: z/16.
                let shading = frame.options.shading;
                let v_shift = if wall { WALL_V_SHIFT } else { 0.0 };
                let centre = (view.cx.floor() as i32, view.cy.floor() as i32);
                if let (true, Some(lm)) = (lightmap && shading != Shading::Fullbright, &self.lightmaps[fi]) {
                    let (grey, cap) = (shading == Shading::Lightmap, if frame.options.overbright { 255 } else { 128 });
                    if let Some(p) = self.surface_paint(frame, fi, lm, (texture, mip), v_shift, (a, b, c), (grey, cap))
                    {
                        return p;
                    }
                    let tex = self.tex_shade(texture, (u, v), FULLBRIGHT, (0.0, 0.0), v_shift, centre);
                    return Paint::Lit(LitShade {
                        tex,
                        lu: screen_axis_unreduced(view, &lm.s, (a, b, c)),
                        lv: screen_axis_unreduced(view, &lm.t, (a, b, c)),
                        luxels: &self.luxels[lm.offset..lm.offset + (lm.width * lm.height + lm.width + 1) as usize],
                        lw: lm.width,
                        lh: lm.height,
                        cap,
                        grey,
                    });
                }
                if shading == Shading::Fullbright {
                    return Paint::Texture(self.tex_shade(texture, (u, v), FULLBRIGHT, (0.0, 0.0), v_shift, centre));
                }
                let (kw, kz) = if wall {
                    ((16.0 * view.focal * 320.0 / view.width as f64) as f32, 0.0)
                } else {
                    (0.0, 1.0 / 16.0)
                };
                Paint::Texture(self.tex_shade(texture, (u, v), light, (kw, kz), v_shift, centre))
            }
        }
    }
}

impl Skin {
    /// Face `fi` drawn from its surface at `mip` (built into the frame's cache if missing), or
    /// `None` when it is not drawn from a surface (too large, animated, degenerate axes).
    #[allow(clippy::too_many_arguments)]
    fn surface_paint<'s>(
        &'s self,
        frame: &Frame<'s>,
        fi: usize,
        lm: &LmFace,
        (texture, mip): (u32, u8),
        v_shift: f32,
        abc: (f64, f64, f64),
        look: (bool, u32),
    ) -> Option<Paint<'s>> {
        let from_texture = lm.from_texture?;
        if lm.animated || usize::from(mip) >= MIPS || !frame.options.surface_cache {
            return None;
        }
        let k = 1.0 / f64::from(1u32 << mip);
        let e = &lm.extents;
        let (u0, v0) = ((e[0] * k).floor() as i64 - 1, (e[2] * k).floor() as i64 - 1);
        let (w, h) = ((e[1] * k).ceil() as i64 + 1 - u0, (e[3] * k).ceil() as i64 + 1 - v0);
        if w <= 0 || h <= 0 || (w as u64) * (h as u64) > MAX_SURFACE_TEXELS {
            return None;
        }
        let surface = frame.surfaces.get(fi, usize::from(mip), || {
            // The look chosen once per surface: the texel loop has no branch on it.
            let rect = (u0, v0, w as u32, h as u32);
            let masked = {
                let t = self.textures[texture as usize];
                t.4 == t.3 + 1
            };
            match (look, masked) {
                ((true, cap), true) => self.build_surface::<true, true>(lm, &from_texture, texture, k, rect, cap),
                ((false, cap), true) => self.build_surface::<false, true>(lm, &from_texture, texture, k, rect, cap),
                ((true, cap), false) => self.build_surface::<true, false>(lm, &from_texture, texture, k, rect, cap),
                ((false, cap), false) => self.build_surface::<false, false>(lm, &from_texture, texture, k, rect, cap),
            }
        })?;
        let ti = &frame.scene.level.surfaces.as_ref()?.texinfo[fi];
        let view = frame.view;
        let gradient = |a: &[f32; 4], o: i64| {
            let sv = glam::DVec3::new(f64::from(a[0]), f64::from(a[1]), f64::from(a[2])) * k;
            axis_gradient(view, sv, sv.dot(view.origin) + f64::from(a[3]) * k - o as f64, abc)
        };
        Some(Paint::Surface(SurfShade {
            u: gradient(&ti.s, u0),
            v: gradient(&ti.t, v0),
            pixels: &surface.pixels,
            width: surface.width,
            wmax: surface.width as i32 - 1,
            hmax: surface.height as i32 - 1,
            v_shift,
        }))
    }

    /// The surface of a face: texel `(u0 + i, v0 + j)` of `texture` (a mip level `k` = 2⁻ᵐⁱᵖ;
    /// `GREY`: mid grey instead, the lightmap look) times the lightmap at that texel's centre,
    /// capped at `cap`, for `i < w`, `j < h`. `MASKED`: columns wrap by the texture's mask (else
    /// by a remainder of its wrap width; chosen once per surface).
    fn build_surface<const GREY: bool, const MASKED: bool>(
        &self,
        lm: &LmFace,
        from_texture: &[f64; 6],
        texture: u32,
        k: f64,
        (u0, v0, w, h): (i64, i64, u32, u32),
        cap: u32,
    ) -> Surface {
        let (off, tw, th, mask, wrap) = self.textures[texture as usize];
        let tex = &self.pixels[off..off + (tw * th) as usize];
        let column =
            |ut: i64| if MASKED { (ut as u32 & mask) as usize } else { ut.rem_euclid(i64::from(wrap)) as usize };
        let luxels = &self.luxels[lm.offset..lm.offset + (lm.width * lm.height + lm.width + 1) as usize];
        let (lxmax, lymax) = ((lm.width as i32 - 1) * 256, (lm.height as i32 - 1) * 256);
        let [a, b, c, d, e, f] = *from_texture;
        let lw = lm.width as usize;
        // Luxel coordinates step along a row in fixed point, 2⁻²⁴ luxel (256ths: `>> 16`).
        let fixed = |x: f64| (x * 16_777_216.0).round() as i64;
        let (sx, sy) = (fixed(a / k), fixed(d / k));
        let mut blended = vec![0u32; lw + 1];
        let mut pixels = Vec::with_capacity((w * h) as usize);
        for j in 0..i64::from(h) {
            let vt = v0 + j;
            let trow = &tex[(vt.rem_euclid(i64::from(th)) as u32 * tw) as usize..][..tw as usize];
            // The first texel centre in mip-0 texture units, and its luxel coordinates.
            let (uc, vc) = ((u0 as f64 + 0.5) / k, (vt as f64 + 0.5) / k);
            let (mut ax, mut ay) = (fixed(a * uc + b * vc + c), fixed(d * uc + e * vc + f));
            let texel = |ut: i64| if GREY { 0x0080_8080 } else { self.lut[usize::from(trow[column(ut)])] };
            if sy == 0 {
                // The whole row at one `ly`: each luxel column's vertical blend once.
                let ly = (ay >> 16).clamp(0, i64::from(lymax)) as usize;
                let (at, fy) = ((ly >> 8) * lw, (ly & 255) as u32);
                for (x, v) in blended.iter_mut().enumerate() {
                    *v = lerp_rgb(luxels[at + x], luxels[at + lw + x], fy);
                }
                for i in 0..i64::from(w) {
                    let lx = (ax >> 16).clamp(0, i64::from(lxmax)) as usize;
                    ax += sx;
                    let light = lerp_rgb(blended[lx >> 8], blended[(lx >> 8) + 1], (lx & 255) as u32);
                    pixels.push(modulate(texel(u0 + i), light, cap));
                }
            } else {
                for i in 0..i64::from(w) {
                    let lx = (ax >> 16).clamp(0, i64::from(lxmax)) as i32;
                    let ly = (ay >> 16).clamp(0, i64::from(lymax)) as i32;
                    (ax, ay) = (ax + sx, ay + sy);
                    pixels.push(lit_texel(texel(u0 + i), luxels, lw, lx, ly, cap));
                }
            }
        }
        Surface { pixels: pixels.into_boxed_slice(), width: w, height: h }
    }
}

/// The screen gradient `[a, b, c]` of `t·w` for an axis whose values stay small (a lightmap's:
/// luxels across one face), without the period reduction of [`screen_axis`].
fn screen_axis_unreduced(view: &View, axis: &[f32; 4], abc: (f64, f64, f64)) -> [f32; 3] {
    let sv = glam::DVec3::new(f64::from(axis[0]), f64::from(axis[1]), f64::from(axis[2]));
    axis_gradient(view, sv, sv.dot(view.origin) + f64::from(axis[3]), abc)
}

/// The screen gradient of `t·w` for `t = sv·p + k`, given `k0 = t` at the eye.
fn axis_gradient(view: &View, sv: glam::DVec3, k0: f64, (a, b, c): (f64, f64, f64)) -> [f32; 3] {
    let (r, u, fw) = (sv.dot(view.right) / view.focal, sv.dot(view.up) / view.focal, sv.dot(view.forward));
    [(k0 * a + r) as f32, (k0 * b - u) as f32, (k0 * c + fw - r * view.cx + u * view.cy) as f32]
}

/// The screen gradient `[a, b, c]` of `t·w` for texture axis `axis` (`t = k·(axis·p + axis₃)`),
/// its constant reduced by whole periods so it stays small in f32.
pub(crate) fn screen_axis(view: &View, axis: &[f32; 4], k: f64, period: f64, abc: (f64, f64, f64)) -> [f32; 3] {
    let sv = glam::DVec3::new(f64::from(axis[0]), f64::from(axis[1]), f64::from(axis[2])) * k;
    axis_gradient(view, sv, (sv.dot(view.origin) + f64::from(axis[3]) * k).rem_euclid(period), abc)
}

/// How a face's pixels get their colour (chosen per face, per frame).
#[derive(Clone, Copy, Debug)]
pub enum Paint<'a> {
    /// The face's ramp by `w` (flat colour with distance light).
    Ramp,
    Texture(TexShade<'a>),
    Sky(SkyShade<'a>),
    QuakeSky(QuakeSkyShade<'a>),
    /// A liquid: the texture warped (`v_shift` holds the time).
    Warp(TexShade<'a>),
    /// A texture lit by its face's lightmap, per pixel.
    Lit(LitShade<'a>),
    /// A lightmapped face drawn from its cached surface.
    Surface(SurfShade<'a>),
}

/// A face drawn from its surface (see [`super::surfcache`]): `u·w`, `v·w` affine in the screen as
/// a texture's, in the surface's own texels (`0..width`, `0..height`; clamped at its edges).
#[derive(Clone, Copy, Debug)]
pub struct SurfShade<'a> {
    u: [f32; 3],
    v: [f32; 3],
    pixels: &'a [u32],
    width: u32,
    wmax: i32,
    hmax: i32,
    v_shift: f32,
}

/// One row of a surface; `CONST_W` as [`TexRow`]'s.
#[derive(Clone, Copy)]
pub struct SurfRow<'a, const CONST_W: bool> {
    au: f32,
    av: f32,
    urow: f32,
    vrow: f32,
    pixels: &'a [u32],
    width: u32,
    wmax: i32,
    hmax: i32,
    inv: f32,
}

impl<'a> SurfShade<'a> {
    #[inline(always)]
    pub fn row<const CONST_W: bool>(&'a self, y: usize, w_row: f32) -> SurfRow<'a, CONST_W> {
        let yc = y as f32 + 0.5;
        SurfRow {
            au: self.u[0],
            av: self.v[0],
            urow: self.u[2] + self.u[1] * yc + self.u[0] * U_SHIFT,
            vrow: self.v[2] + self.v[1] * (yc + self.v_shift) + self.v[0] * U_SHIFT,
            pixels: self.pixels,
            width: self.width,
            wmax: self.wmax,
            hmax: self.hmax,
            inv: if CONST_W { 1.0 / w_row } else { 0.0 },
        }
    }
}

impl<const CONST_W: bool> RowColour for SurfRow<'_, CONST_W> {
    const CONST_W: bool = CONST_W;
    #[inline(always)]
    fn colour(&self, _x: usize, xc: f32, w: f32) -> u32 {
        let inv = if CONST_W { self.inv } else { 1.0 / w };
        let col = fast_floor((self.urow + self.au * xc) * inv).clamp(0, self.wmax) as u32;
        let row = fast_floor((self.vrow + self.av * xc) * inv).clamp(0, self.hmax) as u32;
        self.pixels[(row * self.width + col) as usize]
    }
}

/// A lightmapped face: its texture at full brightness times the lightmap sampled bilinearly at
/// the pixel (`ls·w`, `lt·w` affine in the screen like `u·w`, so exact per pixel as well).
#[derive(Clone, Copy, Debug)]
pub struct LitShade<'a> {
    tex: TexShade<'a>,
    lu: [f32; 3],
    lv: [f32; 3],
    luxels: &'a [u32],
    lw: u32,
    lh: u32,
    /// Light per channel is capped here (255: overbright to 2×; 128: never above the texture).
    cap: u32,
    /// Lightmap only: the texture replaced by mid grey.
    grey: bool,
}

#[derive(Clone, Copy)]
pub struct LitRow<'a, const WRAP: u8, const GREY: bool> {
    tex: TexRow<'a, WRAP, false>,
    /// `256·ls·w` and `256·lt·w` at the row's start and their steps along it (powers of two
    /// scale exactly, so `floor` of their quotient is the luxel coordinate in 256ths).
    lurow: f32,
    lvrow: f32,
    lua: f32,
    lva: f32,
    luxels: &'a [u32],
    lw: u32,
    /// The largest luxel coordinates in 256ths: `(width − 1)·256`, `(height − 1)·256`.
    lxmax: i32,
    lymax: i32,
    cap: u32,
}

impl<'a> LitShade<'a> {
    #[inline(always)]
    #[must_use]
    pub fn wrap(&self) -> u8 {
        self.tex.wrap()
    }

    /// Lightmap only (the texture replaced by mid grey)? Chosen once per face, as a row type.
    #[inline(always)]
    #[must_use]
    pub fn grey(&self) -> bool {
        self.grey
    }

    #[inline(always)]
    pub fn row<const WRAP: u8, const GREY: bool>(&'a self, y: usize) -> LitRow<'a, WRAP, GREY> {
        let yc = y as f32 + 0.5;
        LitRow {
            tex: self.tex.row::<WRAP, false, false>(y, 0.0),
            lurow: (self.lu[2] + self.lu[1] * yc) * 256.0,
            lvrow: (self.lv[2] + self.lv[1] * yc) * 256.0,
            lua: self.lu[0] * 256.0,
            lva: self.lv[0] * 256.0,
            luxels: self.luxels,
            lw: self.lw,
            lxmax: (self.lw as i32 - 1) * 256,
            lymax: (self.lh as i32 - 1) * 256,
            cap: self.cap,
        }
    }
}

/// `a + (b − a)·f/256` on the three channels of `0x00RRGGBB` at once (f in 0..=256).
#[inline(always)]
fn lerp_rgb(a: u32, b: u32, f: u32) -> u32 {
    let g = 256 - f;
    let rb = (((a & 0x00FF_00FF) * g + (b & 0x00FF_00FF) * f) >> 8) & 0x00FF_00FF;
    let gg = (((a & 0x0000_FF00) * g + (b & 0x0000_FF00) * f) >> 8) & 0x0000_FF00;
    rb | gg
}

impl<const WRAP: u8, const GREY: bool> RowColour for LitRow<'_, WRAP, GREY> {
    /// The texel times the face's lightmap, bilinear at the pixel: the luxel coordinates in
    /// 256ths, clamped to the map (an edge luxel then has weight 256, its neighbour 0: the
    /// lightmap is padded so that neighbour exists).
    #[inline(always)]
    fn colour(&self, _x: usize, xc: f32, w: f32) -> u32 {
        let inv = 1.0 / w;
        let texel = if GREY { 0x0080_8080 } else { self.tex.lut[usize::from(self.tex.texel(xc, inv))] };
        let lx = fast_floor((self.lurow + self.lua * xc) * inv).clamp(0, self.lxmax);
        let ly = fast_floor((self.lvrow + self.lva * xc) * inv).clamp(0, self.lymax);
        lit_texel(texel, self.luxels, self.lw as usize, lx, ly, self.cap)
    }
}

/// `texel` times the light of `luxels` (a face's, `lw` wide, padded) bilinear at luxel
/// coordinates `(lx, ly)` in 256ths (clamped to the map).
#[inline(always)]
fn lit_texel(texel: u32, luxels: &[u32], lw: usize, lx: i32, ly: i32, cap: u32) -> u32 {
    let (fx, fy) = ((lx & 255) as u32, (ly & 255) as u32);
    let at = (ly >> 8) as usize * lw + (lx >> 8) as usize;
    let l = &luxels[at..at + lw + 2];
    // Down the two columns first, then across: a surface row of constant `ly` does the first
    // step once per luxel column (`build_surface`), with the same bits.
    let left = lerp_rgb(l[0], l[lw], fy);
    let right = lerp_rgb(l[1], l[lw + 1], fy);
    modulate(texel, lerp_rgb(left, right, fx), cap)
}

/// `texel` times `light` per channel, the light capped at `cap` (128 = the texture as drawn,
/// 255 = up to twice it).
#[inline(always)]
fn modulate(texel: u32, light: u32, cap: u32) -> u32 {
    let channel = |shift: u32| {
        let t = (texel >> shift) & 0xFF;
        let l = ((light >> shift) & 0xFF).min(cap);
        ((t * l) >> 7).min(255) << shift
    };
    channel(16) | channel(8) | channel(0)
}

#[derive(Clone, Copy, Debug)]
pub struct QuakeSkyShade<'a> {
    /// The 256x128 sky: the left half the front layer (index 0 transparent), the right the back.
    pixels: &'a [u8],
    width: u32,
    base: [f32; 3],
    dx: [f32; 3],
    dy: [f32; 3],
    time: f32,
    lut: &'a [u32],
}

#[derive(Clone, Copy)]
pub struct QuakeSkyRow<'a> {
    s: &'a QuakeSkyShade<'a>,
    d: [f32; 3],
}

impl<'a> QuakeSkyShade<'a> {
    #[inline(always)]
    pub fn row(&'a self, y: usize) -> QuakeSkyRow<'a> {
        let yc = y as f32 + 0.5;
        let d = [self.base[0] + self.dy[0] * yc, self.base[1] + self.dy[1] * yc, self.base[2] + self.dy[2] * yc];
        QuakeSkyRow { s: self, d }
    }
}

impl RowColour for QuakeSkyRow<'_> {
    /// Quake's sky: the view direction with z stretched 3×, scaled to 6·63 units; the layers
    /// at `(speed·t + x, speed·t + y)` texels, the front at 16 and the back at 8 texels a second.
    #[inline(always)]
    fn colour(&self, _x: usize, xc: f32, _w: f32) -> u32 {
        let s = self.s;
        let dx = self.d[0] + s.dx[0] * xc;
        let dy = self.d[1] + s.dx[1] * xc;
        let dz = (self.d[2] + s.dx[2] * xc) * 3.0;
        let len = 378.0 / (dx * dx + dy * dy + dz * dz).sqrt();
        let (px, py) = (dx * len, dy * len);
        let front =
            |speed: f32| ((floor_i(speed * s.time + px) & 127) as u32, (floor_i(speed * s.time + py) & 127) as u32);
        let (fx, fy) = front(16.0);
        let f = s.pixels[(fy * s.width + fx) as usize];
        if f != 0 {
            return s.lut[usize::from(f)];
        }
        let (bx, by) = front(8.0);
        s.lut[usize::from(s.pixels[(by * s.width + 128 + bx) as usize])]
    }
}

/// Quake's `turbsin`: 8·sin over 256 steps of a turn.
fn turb(a: f32) -> f32 {
    8.0 * (a * (std::f32::consts::TAU / 256.0)).sin()
}

#[derive(Clone, Copy)]
pub struct WarpRow<'a> {
    t: &'a TexShade<'a>,
    urow: f32,
    vrow: f32,
}

impl<'a> TexShade<'a> {
    /// The row of a warped (liquid) face.
    #[inline(always)]
    pub fn warp_row(&'a self, y: usize) -> WarpRow<'a> {
        let yc = y as f32 + 0.5;
        WarpRow { t: self, urow: self.u[2] + self.u[1] * yc, vrow: self.v[2] + self.v[1] * yc }
    }
}

impl RowColour for WarpRow<'_> {
    /// Quake's turbulence: `s + turbsin((t/8 + time)·256/2π)`, `t + turbsin((s/8 + time)·…)`.
    #[inline(always)]
    fn colour(&self, _x: usize, xc: f32, w: f32) -> u32 {
        let t = self.t;
        let inv = 1.0 / w;
        let u = (self.urow + t.u[0] * xc) * inv;
        let v = (self.vrow + t.v[0] * xc) * inv;
        let time = t.v_shift;
        let k = 256.0 / std::f32::consts::TAU;
        let (u2, v2) = (u + turb((v * 0.125 + time) * k), v + turb((u * 0.125 + time) * k));
        // Columns by a remainder of the wrap: for a power-of-two wrap every step is exact, so
        // this is `floor(u2) & mask`; a 96-wide liquid repeats every 96 texels.
        let col = floor_i(u2 - t.wrap * floor_i(u2 * t.inv_wrap) as f32).clamp(0, t.wmax) as u32;
        let vr = v2 - t.height * floor_i(v2 * t.inv_height) as f32;
        let row = (vr as i32).clamp(0, t.hmax) as u32;
        t.lut[usize::from(t.pixels[(row * t.width + col) as usize])]
    }
}

/// `floor(x)` as an integer without a libm call (baseline x86-64 has no `roundss`).
#[inline(always)]
pub(crate) fn floor_i(x: f32) -> i32 {
    let t = x as i32;
    t - i32::from(x < t as f32)
}

#[derive(Clone, Copy, Debug)]
pub struct TexShade<'a> {
    /// `u·w = (u[2] + u[1]·yc) + u[0]·xc`; likewise `v`.
    u: [f32; 3],
    v: [f32; 3],
    pixels: &'a [u8],
    width: u32,
    height: f32,
    inv_height: f32,
    hmax: i32,
    /// [`fastmod`]'s multiplier for the height.
    hmod: u64,
    mask: u32,
    /// The column wrap (see `Skin::textures`), its inverse and less one; `masked_columns`: it
    /// is `mask + 1` (columns by mask).
    wrap: f32,
    inv_wrap: f32,
    wmax: i32,
    masked_columns: bool,
    /// See [`TexShade::shifts_rows`] (once per face, not per span).
    shifts_rows: bool,
    light: &'a [u8; LIGHT_TABLE],
    kw: f32,
    kz: f32,
    lut: &'a [u32],
    /// Rows at which `v` is sampled, relative to the pixel centre: walls at the pixel's top
    /// edge (−0.5), as vanilla steps its columns from `(y − centre)`; flats at the centre.
    v_shift: f32,
    /// The screen's centre column and row (the view's `cx` and `cy`, rounded down), where a
    /// floor row's fixed point `u` and `v` and a wall column's `v` are anchored (see
    /// [`TexRow::floor_uv`] and [`TexRow::column_v`]).
    centre: (i32, i32),
}

#[derive(Clone, Copy, Debug)]
pub struct SkyShade<'a> {
    pixels: &'a [u8],
    width: u32,
    height: i32,
    mask: u32,
    cols: &'a [i32],
    row0: f32,
    row_step: f32,
    lut: &'a [u32],
}

/// A colour per pixel of one row, for a span writer's inner loop.
pub trait RowColour: Copy {
    /// The face's `w` is the same at every pixel of the row (its `a` is zero).
    const CONST_W: bool = false;

    /// The inverse depth of pixel `x` (centre `xc`) of a row whose `w` is `row + a·xc`: that,
    /// unless the paint holds the value already (`row + 0·xc` is `row`; a column cache holds
    /// its columns' `w`, the same bits).
    #[inline(always)]
    fn w(&self, _x: usize, xc: f32, row: f32, a: f32) -> f32 {
        if Self::CONST_W {
            row
        } else {
            row + a * xc
        }
    }
    /// The colour of pixel `x` (centre `xc = x + 0.5`) whose inverse depth is `w`.
    fn colour(&self, x: usize, xc: f32, w: f32) -> u32;
}

/// The ramp of a flat-coloured face.
#[derive(Clone, Copy)]
pub struct RampRow<'a>(pub &'a [u32; RAMP_LEN]);

impl RowColour for RampRow<'_> {
    #[inline(always)]
    fn colour(&self, _x: usize, _xc: f32, w: f32) -> u32 {
        self.0[ramp_index(w)]
    }
}

/// `floor(x)` for `|x| < 2²²` by the float-magic rounding of `x − ½` (ties to even: an exact
/// integer may land one below, the same in every method); outside that range an arbitrary
/// integer, which every caller masks or clamps. No saturating conversion in the inner loop.
#[inline(always)]
fn fast_floor(x: f32) -> i32 {
    ((x - 0.5 + 12_582_912.0).to_bits() as i32).wrapping_sub(0x4B40_0000)
}

/// One row of a textured face. `WRAP`: [`WRAP_MASKS`] (columns and rows by mask),
/// [`WRAP_ROWS`] (columns by mask, rows by a remainder: a height that is not a power of two)
/// or [`WRAP_BOTH`] (both by remainders: a Quake width that is not a power of two). `CONST_W`:
/// the face's `w` does not change along the row (its `a` is zero — floors and ceilings seen
/// level — so `1/w` and the light row are computed once; the same values as per pixel, since
/// every pixel's `w` is then the row's); with [`WRAP_MASKS`], `u` and `v` are then fixed point
/// and linear in `x` ([`TexRow::floor_uv`]), as Doom draws its flats. `COLS`: a wall seen level
/// ([`FaceShade::column_texture`](super::raster::FaceShade::column_texture)), whose `v` is fixed
/// point and linear in `y` down each column ([`TexRow::column_v`]), as Doom draws its walls.
/// Either way the value of a pixel is a pure function of (face, pixel), the same in every
/// method; the fixed point is what lets a span writer step it.
#[derive(Clone, Copy)]
pub struct TexRow<'a, const WRAP: u8, const CONST_W: bool, const COLS: bool = false> {
    au: f32,
    av: f32,
    urow: f32,
    vrow: f32,
    mask: u32,
    vmask: u32,
    height: f32,
    inv_height: f32,
    hmax: i32,
    hmod: u64,
    wrap: f32,
    inv_wrap: f32,
    wmax: i32,
    width: u32,
    kw: f32,
    kz: f32,
    pixels: &'a [u8],
    light: &'a [u8; LIGHT_TABLE],
    lut: &'a [u32],
    /// With `CONST_W`: `1/w` of the row and its light row (premultiplied by 256).
    inv: f32,
    lrow: u32,
    /// With `CONST_W` and [`WRAP_MASKS`]: `u` and `v` at `x = 0` and their steps, 16.16 fixed
    /// point modulo 2³² (the masks keep at most 16 integer bits).
    fu: (u32, u32),
    fv: (u32, u32),
    /// With [`WRAP_SHIFT`]: `fv` (`CONST_W`) and `vmask` shifted left by `log2(width)` (modulo
    /// 2³², which keeps every bit the mask keeps: the texture has at most 2¹⁶ texels).
    fv_shifted: (u32, u32),
    vmask_shifted: u32,
    /// With `COLS`: `v·w` at the centre row less its `x` term, its gradient down the screen
    /// (f64: the column setup is once a column), the centre row and this row.
    vmid: f64,
    vdown: f64,
    centre: i64,
    y: u64,
}

impl<'a> TexShade<'a> {
    /// This shade, its texels and colour table checked to hold every index its rows compute
    /// (see [`TexRow::texel_at`] and [`TexRow::lit`], which read them without a check per
    /// pixel): `(hmax + 1)·width` texels, the column mask and wrap within the width, and
    /// [`LIGHT_ROWS`] colour rows. A handful of comparisons once per face.
    #[must_use]
    fn checked(self) -> Self {
        let texels = u64::from(self.hmax.max(0) as u32 + 1) * u64::from(self.width);
        assert!(
            self.hmax >= 0
                && self.wmax >= 0
                && texels <= self.pixels.len() as u64
                && self.pixels.len() <= u32::MAX as usize
                && self.mask < self.width
                && (self.wmax as u32) < self.width
                && self.lut.len() >= LIGHT_ROWS * 256
                && self.hmod == fastmod_multiplier(self.hmax as u32 + 1),
            "a texture shade out of its texels' bounds"
        );
        self
    }

    /// Its width is a power of two, the column mask's, and it has at most 2¹⁶ texels: with
    /// [`WRAP_MASKS`], rows of one `w` take [`WRAP_SHIFT`].
    #[inline(always)]
    #[must_use]
    pub fn shifts_rows(&self) -> bool {
        self.shifts_rows
    }

    /// What the colour of a wall pixel of row `y` needs besides its column (the same values
    /// as [`TexRow::column_texels`] of that row).
    #[inline(always)]
    fn column_texels<const WRAP: u8>(&'a self, y: usize) -> ColumnTexels<'a, WRAP> {
        ColumnTexels::new(self, y as u64)
    }

    /// The identity of the texels, as [`ColumnCache`] keys its columns (the same for every row
    /// of this shade).
    #[inline(always)]
    fn texels_key<const WRAP: u8>(&self) -> TexelsKey {
        (self.pixels.as_ptr() as usize, self.pixels.len(), self.width, self.mask, self.wmax, WRAP)
    }

    /// `hmax` shifted left by `log2(width)`: [`WRAP_SHIFT`]'s row mask in place in the index.
    #[inline(always)]
    fn vmask_shifted(&self) -> u32 {
        (self.hmax as u32) << self.width.trailing_zeros()
    }

    /// How the texture wraps ([`TexRow`]'s `WRAP`), chosen once per face.
    #[inline(always)]
    #[must_use]
    pub fn wrap(&self) -> u8 {
        match (self.masked_columns, (self.hmax + 1) & self.hmax == 0) {
            (true, true) => WRAP_MASKS,
            (true, false) => WRAP_ROWS,
            (false, _) => WRAP_BOTH,
        }
    }

    #[inline(always)]
    pub fn row<const WRAP: u8, const CONST_W: bool, const COLS: bool>(
        &'a self,
        y: usize,
        w_row: f32,
    ) -> TexRow<'a, WRAP, CONST_W, COLS> {
        let yc = y as f32 + 0.5;
        let urow = self.u[2] + self.u[1] * yc + self.u[0] * U_SHIFT;
        let vrow = self.v[2] + self.v[1] * (yc + self.v_shift) + self.v[0] * U_SHIFT;
        let (inv, lrow) = if CONST_W {
            let inv = 1.0 / w_row;
            (inv, (u32::from(self.light[light_index(w_row * self.kw + inv * self.kz)]) << 8) & LROW_MASK)
        } else {
            (0.0, 0)
        };
        let (fu, fv) = if CONST_W && masks(WRAP) {
            let inv = f64::from(inv);
            // The value at the centre column and the step, both rounded down, so that the
            // error grows from the middle of the screen; `x = 0` is `centre` steps before it.
            let cx = i64::from(self.centre.0);
            let line = |row: f32, step: f32| {
                let (row, step) = (f64::from(row), f64::from(step));
                let mid = fixed((row + step * (cx as f64 + 0.5)) * inv);
                let step = fixed(step * inv);
                ((mid - cx * step) as u32, step as u32)
            };
            (line(urow, self.u[0]), line(vrow, self.v[0]))
        } else {
            ((0, 0), (0, 0))
        };
        let (fv_shifted, vmask_shifted) = if WRAP == WRAP_SHIFT {
            let k = self.width.trailing_zeros();
            ((fv.0 << k, fv.1 << k), self.vmask_shifted())
        } else {
            ((0, 0), 0)
        };
        let (vmid, vdown) = if COLS {
            let v1 = f64::from(self.v[1]);
            let yc = f64::from(self.centre.1) + 0.5 + f64::from(self.v_shift);
            (f64::from(self.v[2]) + v1 * yc + f64::from(self.v[0] * U_SHIFT), v1)
        } else {
            (0.0, 0.0)
        };
        TexRow {
            au: self.u[0],
            av: self.v[0],
            urow,
            vrow,
            mask: self.mask,
            vmask: self.hmax as u32,
            height: self.height,
            inv_height: self.inv_height,
            hmax: self.hmax,
            hmod: self.hmod,
            wrap: self.wrap,
            inv_wrap: self.inv_wrap,
            wmax: self.wmax,
            width: self.width,
            kw: self.kw,
            kz: self.kz,
            pixels: self.pixels,
            light: self.light,
            lut: self.lut,
            inv,
            lrow,
            fu,
            fv,
            fv_shifted,
            vmask_shifted,
            vmid,
            vdown,
            centre: i64::from(self.centre.1),
            y: y as u64,
        }
    }
}

/// The light table index of `x` (`w·kw + z·kz`), clamped to the table.
#[inline(always)]
fn light_index(x: f32) -> usize {
    fast_floor(x).clamp(0, LIGHT_TABLE as i32 - 1) as usize
}

/// [`TexRow`] wrap modes.
pub const WRAP_MASKS: u8 = 0;
pub const WRAP_ROWS: u8 = 1;
pub const WRAP_BOTH: u8 = 2;
/// [`WRAP_MASKS`] with a width that is a power of two ([`TexShade::shifts_rows`]): a texture
/// row starts at `row << log2(width)`, so a floor's `v` is stepped already shifted there
/// ([`TexRow::floor_uv`]) and a wall column's `v` is held so ([`TexRow::column_v`]) — the same
/// texels, a multiply less a pixel.
pub const WRAP_SHIFT: u8 = 3;

/// A `width`×`height` texture whose column mask is `mask` may take [`WRAP_SHIFT`]: its width
/// is a power of two, the mask's, and it has at most 2¹⁶ texels.
fn shifts_rows(width: u32, height: u32, mask: u32) -> bool {
    width == mask.wrapping_add(1) && width.is_power_of_two() && u64::from(width) * u64::from(height) <= 1 << 16
}

/// Columns and rows by masks ([`WRAP_MASKS`] or [`WRAP_SHIFT`]).
#[inline(always)]
const fn masks(wrap: u8) -> bool {
    wrap == WRAP_MASKS || wrap == WRAP_SHIFT
}

/// `x` in 16.16 fixed point, rounded down (saturating far outside any texture).
#[inline(always)]
fn fixed(x: f64) -> i64 {
    let t = x * 65536.0;
    let i = t as i64;
    i - i64::from(i as f64 > t)
}

/// [`fastmod`]'s multiplier for divisor `h` (`h ≥ 1`).
#[must_use]
fn fastmod_multiplier(h: u32) -> u64 {
    (u64::MAX / u64::from(h.max(1))).wrapping_add(1)
}

/// `n mod h` for every 32-bit `n`, given `m = fastmod_multiplier(h)` (Lemire, Kaser and Kurz,
/// "Faster remainder by direct computation", 2019): two multiplies instead of a divide.
#[inline(always)]
fn fastmod(n: u32, m: u64, h: u32) -> u32 {
    ((u128::from(m.wrapping_mul(u64::from(n))) * u128::from(h)) >> 64) as u32
}

/// Rows a frame may have for [`TexRow::column_v`]'s bias to keep `v` non-negative.
const MAX_ROWS: i64 = 1 << 13;

/// A wall column's `v` (see [`TexRow::column_v`]): `v` in 16.16 fixed point at row `y` is
/// `top + y·down`, `top` biased by whole texture heights so that it stays non-negative.
#[derive(Clone, Copy, Default)]
pub struct ColumnV {
    top: u64,
    down: i64,
}

impl<const WRAP: u8, const CONST_W: bool, const COLS: bool> TexRow<'_, WRAP, CONST_W, COLS> {
    /// The texture column at pixel centre `xc` of the row, given `1/w` there.
    #[inline(always)]
    fn column(&self, xc: f32, inv: f32) -> u32 {
        let u = (self.urow + self.au * xc) * inv;
        if WRAP == WRAP_BOTH {
            let ur = u - self.wrap * fast_floor(u * self.inv_wrap) as f32;
            fast_floor(ur).clamp(0, self.wmax) as u32
        } else {
            (fast_floor(u) as u32) & self.mask
        }
    }

    /// The texture row at pixel centre `xc` of the row, given `1/w` there.
    #[inline(always)]
    fn texture_row(&self, xc: f32, inv: f32) -> u32 {
        let v = (self.vrow + self.av * xc) * inv;
        if masks(WRAP) {
            (fast_floor(v) as u32) & self.vmask
        } else {
            let vr = v - self.height * fast_floor(v * self.inv_height) as f32;
            fast_floor(vr).clamp(0, self.hmax) as u32
        }
    }

    /// The texel (palette index) at pixel centre `xc` of the row, given `1/w` there.
    #[inline(always)]
    fn texel(&self, xc: f32, inv: f32) -> u8 {
        let (col, row) = (self.column(xc, inv), self.texture_row(xc, inv));
        // SAFETY: `column` masks by `mask` or clamps to `wmax`, `texture_row` masks by `vmask`
        // (`hmax`) or clamps to `hmax`.
        unsafe { self.texel_at(row, col) }
    }

    /// The texel at row `row` and column `col` of the texture.
    ///
    /// # Safety
    /// `row ≤ hmax` and `col < width` (every caller's masks or clamps give that): then the index
    /// is below `(hmax + 1)·width`, which [`TexShade::checked`] holds within the texels.
    #[inline(always)]
    unsafe fn texel_at(&self, row: u32, col: u32) -> u8 {
        let i = (row * self.width + col) as usize;
        debug_assert!(row <= self.hmax as u32 && col < self.width && i < self.pixels.len());
        // SAFETY: the caller's bounds, above.
        unsafe { *self.pixels.get_unchecked(i) }
    }

    /// The colour of `texel` at light row `lrow` (premultiplied by 256, as [`Self::light_row`]
    /// gives it: within [`LROW_MASK`]).
    ///
    /// # Safety
    /// `lrow` is within [`LROW_MASK`]: then the index is below `LIGHT_ROWS·256`, which
    /// [`TexShade::checked`] holds within the colour table.
    #[inline(always)]
    unsafe fn lit(&self, lrow: u32, texel: u8) -> u32 {
        let i = (lrow | u32::from(texel)) as usize;
        debug_assert!(lrow & !LROW_MASK == 0 && i < self.lut.len());
        // SAFETY: the caller's bound, above.
        unsafe { *self.lut.get_unchecked(i) }
    }

    /// The light row (premultiplied by 256) of a pixel whose `w` and `1/w` are given.
    #[inline(always)]
    fn light_row(&self, w: f32, inv: f32) -> u32 {
        (u32::from(self.light[light_index(w * self.kw + inv * self.kz)]) << 8) & LROW_MASK
    }

    /// A floor's texel at pixel `x` of the row (`CONST_W`, [`WRAP_MASKS`]): Doom's span, `u`
    /// and `v` fixed point and linear in `x`, so a writer may step them.
    #[inline(always)]
    fn floor_uv(&self, x: usize) -> u8 {
        let u = self.fu.0.wrapping_add((x as u32).wrapping_mul(self.fu.1)) >> 16;
        if WRAP == WRAP_SHIFT {
            // Bits 16.. of `v << k` are those of `v` moved up by `k = log2(width)`: the texture
            // row times the width (`shifts_rows`: the row's bits and `k` fit in 16 bits).
            let v = self.fv_shifted.0.wrapping_add((x as u32).wrapping_mul(self.fv_shifted.1)) >> 16;
            let i = (v & self.vmask_shifted) | (u & self.mask);
            debug_assert!(self.width.is_power_of_two() && i < self.width * (self.hmax as u32 + 1));
            // SAFETY: `i` is `row·2^k + col` with `row ≤ hmax` and `col ≤ mask < width`, and
            // `2^k ≤ width` (`k` is the width's trailing zeros), so `i < (hmax + 1)·width`,
            // within the texels (`TexShade::checked`).
            return unsafe { *self.pixels.get_unchecked(i as usize) };
        }
        let v = self.fv.0.wrapping_add((x as u32).wrapping_mul(self.fv.1)) >> 16;
        // SAFETY: `vmask` is `hmax`, and `mask < width` (`TexShade::checked`).
        unsafe { self.texel_at(v & self.vmask, u & self.mask) }
    }

    /// A wall column's `v` (`COLS`): Doom's `texturemid + (y − centre)·iscale` — `v` at the
    /// column's pixel centres is linear in `y` with the slope `v[1]/w`; the value at the
    /// centre row (rounded) and the slope (truncated, as vanilla's `iscale`) in fixed point,
    /// so the value at a pixel is `top + y·down`, `top = mid − centre·down` exactly in integers,
    /// the same whichever way a method walks, and off vanilla's by the same amount.
    #[inline(always)]
    fn column_v(&self, xc: f32, inv: f32) -> ColumnV {
        let inv = f64::from(inv);
        let mid = fixed((self.vmid + f64::from(self.av) * f64::from(xc)) * inv + 0.5 / 65536.0);
        let down = fixed(self.vdown * inv).clamp(-(1 << 40), 1 << 40);
        let top = mid - self.centre * down;
        let period = i64::from(self.hmax + 1) << 16;
        // Whole periods so that `top + y·down` stays ≥ 0 for the rows a frame has. A height
        // that is a power of two makes the period one: masks instead of two 64-bit divides
        // (the same values, two's complement).
        let lift = -down * MAX_ROWS + period - 1;
        let (top, bias) = if masks(WRAP) {
            (top & (period - 1), if down < 0 { lift & !(period - 1) } else { 0 })
        } else {
            (top.rem_euclid(period), if down < 0 { lift / period * period } else { 0 })
        };
        if WRAP == WRAP_SHIFT {
            // Shifted into the texel index's row bits (`column_texel`): modulo 2⁶⁴ the bits
            // 16 + k .. 16 + k + log2(height) of `(top + y·down) << k` are those the mask keeps.
            let k = self.width.trailing_zeros();
            return ColumnV { top: ((top + bias) as u64) << k, down: down.wrapping_shl(k) };
        }
        ColumnV { top: (top + bias) as u64, down }
    }

    /// The colour at this row of a column the cache holds.
    #[inline(always)]
    fn column_colour(&self, e: &ColumnTexel) -> u32 {
        self.column_texels().colour(e)
    }

    /// What the colour of a column the cache holds needs of this row.
    #[inline(always)]
    fn column_texels(&self) -> ColumnTexels<'_, WRAP> {
        ColumnTexels {
            pixels: self.pixels,
            lut: self.lut,
            width: self.width,
            vmask: self.vmask,
            vmask_shifted: self.vmask_shifted,
            hmax: self.hmax,
            hmod: self.hmod,
            y: self.y,
        }
    }

    /// The texel index at this row of column value `c` in texture column `col` (see
    /// [`ColumnTexels::texel`]).
    #[inline(always)]
    fn column_texel(&self, c: ColumnV, col: u32) -> u32 {
        self.column_texels().texel(c, col)
    }

    /// The texture row of column value `c` at this row.
    #[cfg(test)]
    fn column_row(&self, c: ColumnV) -> u32 {
        self.column_texels().row(c)
    }

    /// The identity of this row's texels, as [`ColumnCache`] keys its columns.
    #[inline(always)]
    fn texels_key(&self) -> TexelsKey {
        (self.pixels.as_ptr() as usize, self.pixels.len(), self.width, self.mask, self.wmax, WRAP)
    }
}

/// Where a texture's texels start, their length, its width, column mask and column wrap less
/// one, and a [`TexRow`]'s wrap mode (which [`ColumnV`] a column holds).
type TexelsKey = (usize, usize, u32, u32, i32, u8);

/// What the colour of a wall pixel needs of its row besides its column ([`ColumnTexel`]): the
/// texels, the colour rows, how the texture wraps and the row — a few words, set up once a
/// span without the rest of a [`TexRow`].
#[derive(Clone, Copy)]
struct ColumnTexels<'a, const WRAP: u8> {
    pixels: &'a [u8],
    lut: &'a [u32],
    width: u32,
    vmask: u32,
    vmask_shifted: u32,
    hmax: i32,
    hmod: u64,
    y: u64,
}

impl<'a, const WRAP: u8> ColumnTexels<'a, WRAP> {
    /// What the colour of a wall pixel of row `y` of shade `t` needs besides its column.
    #[inline(always)]
    fn new(t: &TexShade<'a>, y: u64) -> Self {
        ColumnTexels {
            pixels: t.pixels,
            lut: t.lut,
            width: t.width,
            vmask: t.hmax as u32,
            vmask_shifted: if WRAP == WRAP_SHIFT { t.vmask_shifted() } else { 0 },
            hmax: t.hmax,
            hmod: t.hmod,
            y,
        }
    }

    /// The colour of column `e` at this row.
    #[inline(always)]
    fn colour(&self, e: &ColumnTexel) -> u32 {
        let texel = self.pixels[self.texel(e.v, e.col) as usize];
        self.lut[e.lrow as usize | usize::from(texel)]
    }

    /// [`Self::colour`] without its two bounds checks.
    ///
    /// # Safety
    /// `e` is a column that a [`TexRow::column`] and [`TexRow::light_row`] of these texels
    /// computed (its column within the width, its light row within [`LROW_MASK`]), and these
    /// are a [`TexShade::checked`] shade's.
    #[inline(always)]
    unsafe fn colour_unchecked(&self, e: &ColumnTexel) -> u32 {
        let i = self.texel(e.v, e.col) as usize;
        let lrow = e.lrow as usize;
        debug_assert!(i < self.pixels.len() && lrow & !(LROW_MASK as usize) == 0);
        // SAFETY: `texel` is below `(hmax + 1)·width` for a column within the width (see
        // there), within the texels (`TexShade::checked`); with the light row within
        // `LROW_MASK`, the colour index is below `LIGHT_ROWS·256`, within the colour rows.
        unsafe { *self.lut.get_unchecked(lrow | usize::from(*self.pixels.get_unchecked(i))) }
    }

    /// The texel index at this row of column value `c` in texture column `col`: its row times
    /// the width plus `col`. The row is masked by `vmask` (`hmax`) or reduced modulo
    /// `hmax + 1`; with [`WRAP_SHIFT`], `c` is shifted left by `k = log2(width)` already (see
    /// [`TexRow::column_v`]) and its row bits masked in place, `row·2^k ≤ hmax·width`.
    #[inline(always)]
    fn texel(&self, c: ColumnV, col: u32) -> u32 {
        if WRAP == WRAP_SHIFT {
            let n = c.top.wrapping_add((self.y as i64).wrapping_mul(c.down) as u64) >> 16;
            (n as u32 & self.vmask_shifted) | col
        } else {
            self.row(c) * self.width + col
        }
    }

    /// The texture row of column value `c` at this row (not [`WRAP_SHIFT`]).
    #[inline(always)]
    fn row(&self, c: ColumnV) -> u32 {
        let n = (c.top.wrapping_add((self.y as i64).wrapping_mul(c.down) as u64) >> 16) as u32;
        if masks(WRAP) {
            n & self.vmask
        } else {
            fastmod(n, self.hmod, self.hmax as u32 + 1)
        }
    }
}

/// What the pixels of one screen column of a face share when neither `w` nor `u` changes down
/// the column — a vertical face seen level, its `u` axis horizontal (the face's `b` and `u·w`'s
/// row gradient are zero) — as Doom draws its walls: the texture column, the light row and
/// `v`'s line down the column, computed once per column by the per-pixel path's own functions,
/// so the same values.
#[derive(Clone, Copy, Default)]
pub struct ColumnTexel {
    v: ColumnV,
    col: u32,
    lrow: u32,
    /// The column's `w` (the face's `b` is zero, so every row's `row + a·xc` is this).
    w: f32,
}

/// The columns of the face being drawn (see [`ColumnTexel`]), filled as its spans reach them.
/// A column is valid while its stamp is the current one; a new face or frame takes a new stamp.
#[derive(Default)]
pub struct ColumnCache {
    entries: Vec<ColumnTexel>,
    stamps: Vec<u32>,
    stamp: u32,
    face: u32,
    /// The texels the valid columns were computed for.
    texels: TexelsKey,
    /// Columns `span.0..span.1` are all valid for the current face.
    span: (usize, usize),
    /// Columns computed (for the statistics and the tests that the path is taken).
    pub computed: u64,
}

impl ColumnCache {
    /// A new frame `width` pixels wide: nothing is valid.
    pub fn begin_frame(&mut self, width: usize) {
        self.entries.resize(width, ColumnTexel::default());
        self.stamps.resize(width, 0);
        self.face = 0;
        self.span = (0, 0);
        self.computed = 0;
        self.next_stamp();
    }

    fn next_stamp(&mut self) {
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.stamps.fill(0);
            self.stamp = 1;
        }
    }

    /// Make columns `x0..x1` valid for face `id` (a [`FaceShade::id`]) painted by `row`, one of
    /// its rows, whose `w` at the row start is `w_row` and gradient along the row `a`.
    #[inline]
    pub fn fill<const WRAP: u8>(
        &mut self,
        id: u32,
        row: &TexRow<'_, WRAP, false, true>,
        w_row: f32,
        a: f32,
        x0: usize,
        x1: usize,
    ) {
        if !self.select(id, row.texels_key(), x0, x1) {
            self.compute(row, w_row, a, x0, x1);
        }
    }

    /// Take face `id` painted with texels `texels` (a new stamp when either changes: a column
    /// valid now was computed for these texels, what `draw`'s unchecked reads rely on); true
    /// if columns `x0..x1` are all valid already.
    #[inline(always)]
    fn select(&mut self, id: u32, texels: TexelsKey, x0: usize, x1: usize) -> bool {
        if id != self.face || texels != self.texels {
            (self.face, self.texels) = (id, texels);
            self.next_stamp();
            self.span = (0, 0);
        }
        let (lo, hi) = self.span;
        lo <= x0 && x1 <= hi
    }

    /// Compute the columns of `x0..x1` not valid yet from `row` (see [`Self::fill`]).
    #[inline]
    fn compute<const WRAP: u8>(
        &mut self,
        row: &TexRow<'_, WRAP, false, true>,
        w_row: f32,
        a: f32,
        x0: usize,
        x1: usize,
    ) {
        let (lo, hi) = self.span;
        let stamp = self.stamp;
        for x in x0..x1 {
            if self.stamps[x] != stamp {
                self.stamps[x] = stamp;
                let xc = x as f32 + 0.5;
                let w = w_row + a * xc;
                let inv = 1.0 / w;
                self.entries[x] =
                    ColumnTexel { v: row.column_v(xc, inv), col: row.column(xc, inv), lrow: row.light_row(w, inv), w };
                self.computed += 1;
            }
        }
        // Keep the widest run of valid columns known, so most runs skip the stamp test.
        self.span = if x0 <= hi && lo <= x1 && lo < hi {
            (lo.min(x0), hi.max(x1))
        } else if x1 - x0 > hi - lo {
            (x0, x1)
        } else {
            (lo, hi)
        };
    }

    /// Make columns `a..b` valid for face `id` painted by `t` at row `y` as [`Self::fill`]
    /// does (the row built only when a column is missing), then write those pixels from them:
    /// `color` and `depth` are the pixels' slices (`b − a` long) and get what [`ColumnRow`]
    /// gives and the columns' `w`. The slices and the columns are zipped, and the texel and
    /// colour reads unchecked, so the loop carries no index to check.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn draw<const WRAP: u8>(
        &mut self,
        id: u32,
        (t, y): (&TexShade<'_>, usize),
        (w_row, a_w): (f32, f32),
        (a, b): (usize, usize),
        color: &mut [u32],
        depth: &mut [f32],
    ) {
        if !self.select(id, t.texels_key::<WRAP>(), a, b) {
            self.compute(&t.row::<WRAP, false, true>(y, w_row), w_row, a_w, a, b);
        }
        let texels = t.column_texels::<WRAP>(y);
        for ((c, d), e) in color.iter_mut().zip(depth.iter_mut()).zip(&self.entries[a..b]) {
            *d = e.w;
            // SAFETY: columns `a..b` are valid for these texels (`select` keys them by the
            // texels as well as the face): each is a `TexRow::column`'s and `light_row`'s
            // value for them, and `t` is a checked shade (`TexShade::checked`).
            *c = unsafe { texels.colour_unchecked(e) };
        }
    }

    /// The row colour of `row` reading this cache's columns.
    #[inline(always)]
    #[must_use]
    pub fn row<'a, const WRAP: u8>(&'a self, row: TexRow<'a, WRAP, false, true>) -> ColumnRow<'a, WRAP> {
        ColumnRow { row, cols: &self.entries }
    }
}

/// One row of a face drawn by columns (see [`ColumnTexel`]): per pixel only `v`'s row.
#[derive(Clone, Copy)]
pub struct ColumnRow<'a, const WRAP: u8> {
    row: TexRow<'a, WRAP, false, true>,
    cols: &'a [ColumnTexel],
}

impl<const WRAP: u8> RowColour for ColumnRow<'_, WRAP> {
    #[inline(always)]
    fn w(&self, x: usize, _xc: f32, _row: f32, _a: f32) -> f32 {
        self.cols[x].w
    }

    #[inline(always)]
    fn colour(&self, x: usize, _xc: f32, _w: f32) -> u32 {
        self.row.column_colour(&self.cols[x])
    }
}

impl TexShade<'_> {
    /// True if `u·w` does not change down the screen (see [`ColumnTexel`]).
    #[inline(always)]
    #[must_use]
    pub fn columns_constant(&self) -> bool {
        self.u[1] == 0.0
    }
}

impl<const WRAP: u8, const CONST_W: bool, const COLS: bool> RowColour for TexRow<'_, WRAP, CONST_W, COLS> {
    const CONST_W: bool = CONST_W;
    #[inline(always)]
    fn colour(&self, x: usize, xc: f32, w: f32) -> u32 {
        let inv = if CONST_W { self.inv } else { 1.0 / w };
        let texel = if COLS {
            self.pixels[self.column_texel(self.column_v(xc, inv), self.column(xc, inv)) as usize]
        } else if CONST_W && masks(WRAP) {
            self.floor_uv(x)
        } else {
            self.texel(xc, inv)
        };
        let lrow = if CONST_W { self.lrow } else { self.light_row(w, inv) };
        // SAFETY: `light_row` masks by `LROW_MASK` (`lrow` is its value for a row of one `w`).
        unsafe { self.lit(lrow, texel) }
    }
}

/// One row of the sky: the shade's slices and mask by value (held in registers by a span
/// writer's loop, not reloaded through a reference after every store).
#[derive(Clone, Copy)]
pub struct SkyRow<'a> {
    pixels: &'a [u8],
    cols: &'a [i32],
    lut: &'a [u32],
    mask: u32,
    base: u32,
}

impl<'a> SkyShade<'a> {
    #[inline(always)]
    pub fn row(&'a self, y: usize) -> SkyRow<'a> {
        let r = floor_i(self.row0 + self.row_step * (y as f32 + 0.5)).rem_euclid(self.height.max(1));
        SkyRow { pixels: self.pixels, cols: self.cols, lut: self.lut, mask: self.mask, base: r as u32 * self.width }
    }
}

impl RowColour for SkyRow<'_> {
    #[inline(always)]
    fn colour(&self, x: usize, _xc: f32, _w: f32) -> u32 {
        let col = (self.cols[x] as u32) & self.mask;
        self.lut[usize::from(self.pixels[(self.base + col) as usize])]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 64x64 texture seen as a wall: `u·w` constant down the screen (`u[1] = 0`), a light
    /// table by scale, 32 light rows.
    fn wall_shade<'a>(pixels: &'a [u8], light: &'a [u8; LIGHT_TABLE], lut: &'a [u32]) -> TexShade<'a> {
        TexShade {
            u: [0.37, 0.0, 3.1],
            v: [0.011, 0.29, -1.7],
            pixels,
            width: 64,
            height: 64.0,
            inv_height: 1.0 / 64.0,
            hmax: 63,
            hmod: fastmod_multiplier(64),
            mask: 63,
            wrap: 64.0,
            inv_wrap: 1.0 / 64.0,
            wmax: 63,
            masked_columns: true,
            shifts_rows: shifts_rows(64, 64, 63),
            light,
            kw: 4000.0,
            kz: 0.0,
            lut,
            v_shift: WALL_V_SHIFT,
            centre: (160, 100),
        }
        .checked()
    }

    #[test]
    fn the_column_cache_gives_the_per_pixel_colours_and_computes_each_column_once() {
        let pixels: Vec<u8> = (0..64 * 64).map(|i| (i * 7 % 251) as u8).collect();
        let mut light = [0u8; LIGHT_TABLE];
        for (i, l) in light.iter_mut().enumerate() {
            *l = (i / 4) as u8;
        }
        let lut: Vec<u32> = (0..32 * 256).map(|i| (i as u32).wrapping_mul(2_654_435_761)).collect();
        let t = wall_shade(&pixels, &light, &lut);
        assert!(t.columns_constant());
        let (a, w_row) = (-0.000_13f32, 0.09f32);
        let mut cache = ColumnCache::default();
        cache.begin_frame(320);
        // Two disjoint runs, then rows that overlap both and the gap between.
        for (y, x0, x1) in [(10, 20, 60), (11, 200, 260), (12, 40, 230), (15, 255, 262), (13, 10, 300), (14, 10, 300)] {
            let row = t.row::<WRAP_MASKS, false, true>(y, w_row);
            let (mut colours, mut depths) = (vec![0u32; x1 - x0], vec![0f32; x1 - x0]);
            cache.draw::<WRAP_MASKS>(7, (&t, y), (w_row, a), (x0, x1), &mut colours, &mut depths);
            let col_row = cache.row(row);
            for x in x0..x1 {
                let xc = x as f32 + 0.5;
                let w = w_row + a * xc;
                assert_eq!(col_row.colour(x, xc, w), row.colour(x, xc, w), "row {y} column {x}");
                assert_eq!((colours[x - x0], depths[x - x0]), (row.colour(x, xc, w), w), "written, row {y} column {x}");
            }
        }
        assert_eq!(cache.computed, 290, "each of columns 10..300 computed once");
        // Columns shifted into the texel index (a power-of-two width) give the same colours.
        assert!(t.shifts_rows());
        let mut shifted = ColumnCache::default();
        shifted.begin_frame(320);
        for (y, x0, x1) in [(10, 20, 60), (12, 40, 230), (399, 0, 320), (0, 5, 300)] {
            let (mut colours, mut depths) = (vec![0u32; x1 - x0], vec![0f32; x1 - x0]);
            shifted.draw::<WRAP_SHIFT>(7, (&t, y), (w_row, a), (x0, x1), &mut colours, &mut depths);
            let row = t.row::<WRAP_MASKS, false, true>(y, w_row);
            for x in x0..x1 {
                let xc = x as f32 + 0.5;
                assert_eq!(colours[x - x0], row.colour(x, xc, w_row + a * xc), "shifted, row {y} column {x}");
            }
        }
        // Another face takes a new stamp; so does a new frame, and a stamp that wraps around.
        let row = t.row::<WRAP_MASKS, false, true>(0, w_row);
        cache.fill(8, &row, w_row, a, 0, 5);
        assert_eq!(cache.computed, 295);
        // Columns 10..300 still hold face 7's stamp, 2; after the wrap the next face's stamp is
        // 2 again, so only clearing the stamps keeps them from passing as valid.
        cache.stamp = u32::MAX;
        cache.begin_frame(320);
        cache.fill(8, &row, w_row, a, 10, 15);
        cache.fill(8, &row, w_row, a, 10, 15);
        assert_eq!((cache.computed, cache.stamp), (5, 2));
    }

    /// The columns are keyed by the texels too: one face id painted with another texture (a
    /// narrower one here) computes its columns again, so the unchecked reads of `draw` only
    /// ever see columns computed for the texels they read.
    #[test]
    fn the_column_cache_recomputes_columns_for_other_texels() {
        let wide: Vec<u8> = (0..64 * 64).map(|i| (i % 251) as u8).collect();
        let narrow: Vec<u8> = (0..16 * 64).map(|i| (i % 13) as u8).collect();
        let light = [3u8; LIGHT_TABLE];
        let lut: Vec<u32> = (0..LIGHT_ROWS as u32 * 256).collect();
        let t = wall_shade(&wide, &light, &lut);
        let u = TexShade { pixels: &narrow, width: 16, mask: 15, wrap: 16.0, inv_wrap: 1.0 / 16.0, wmax: 15, ..t }
            .checked();
        let (a, w_row) = (-0.000_13f32, 0.09f32);
        let mut cache = ColumnCache::default();
        cache.begin_frame(320);
        let (mut colours, mut depths) = (vec![0u32; 100], vec![0f32; 100]);
        cache.draw::<WRAP_MASKS>(5, (&t, 20), (w_row, a), (100, 200), &mut colours, &mut depths);
        assert_eq!(cache.computed, 100);
        cache.draw::<WRAP_MASKS>(5, (&u, 20), (w_row, a), (100, 200), &mut colours, &mut depths);
        let row = u.row::<WRAP_MASKS, false, true>(20, w_row);
        assert_eq!(cache.computed, 200, "the same face with other texels");
        for (k, &c) in colours.iter().enumerate() {
            let xc = (100 + k) as f32 + 0.5;
            assert_eq!(c, row.colour(100 + k, xc, w_row + a * xc), "column {}", 100 + k);
        }
    }

    /// A shade whose texels or colour rows are fewer than its rows may index is refused.
    #[test]
    #[should_panic(expected = "out of its texels' bounds")]
    fn a_shade_beyond_its_texels_is_refused() {
        let pixels = vec![0u8; 64 * 63];
        let (light, lut) = ([0u8; LIGHT_TABLE], vec![0u32; LIGHT_ROWS * 256]);
        let _ = wall_shade(&pixels, &light, &lut);
    }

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

    #[test]
    fn fastmod_is_the_remainder_and_fixed_rounds_down() {
        for h in (1..=300u32).chain([1 << 15, 65_535, 65_536]) {
            let m = fastmod_multiplier(h);
            for n in (0..2000u32).chain([u32::MAX, u32::MAX - 1, 1 << 31, 123_456_789]) {
                assert_eq!(fastmod(n, m, h), n % h, "{n} mod {h}");
            }
        }
        for (x, f) in [(1.0, 65_536), (-1.0, -65_536), (-1e-9, -1), (0.5 / 65_536.0, 0), (-2.75, -180_224)] {
            assert_eq!(fixed(x), f, "{x}");
        }
    }

    /// The fixed point `u` and `v` of floors and of wall columns are within a small, bounded
    /// distance of the exact (f64) value: they pick the exact texel except where that value lies
    /// within the bound of a texel edge.
    #[test]
    fn fixed_point_texels_are_the_exact_ones_away_from_texel_edges() {
        // Texels numbered by (row, column), so a texel read back names its row and column.
        let pixels: Vec<u8> = (0..64 * 64).map(|i| ((i / 64) * 4 % 64 + (i % 64) / 16) as u8).collect();
        let light = [0u8; LIGHT_TABLE];
        let lut: Vec<u32> = (0..LIGHT_ROWS as u32 * 256).collect();
        let mut t = wall_shade(&pixels, &light, &lut);
        let near_edge = |x: f64, tol: f64| (x - x.round()).abs() < tol;
        let (mut checked, mut near) = (0, 0);
        // A wall column: v down the column against (vrow(y) + av·xc)/w in f64.
        let (a, w_row) = (-0.000_13f32, 0.09f32);
        for y in [0usize, 37, 99, 100, 101, 160, 199, 399] {
            let row = t.row::<WRAP_MASKS, false, true>(y, w_row);
            for x in (0..320).step_by(7) {
                let xc = x as f32 + 0.5;
                let w = w_row + a * xc;
                let inv = 1.0 / w;
                let vrow = f64::from(t.v[2]) + f64::from(t.v[1]) * (y as f64 + 0.5 + f64::from(t.v_shift));
                let v = (vrow + f64::from(t.v[0]) * (f64::from(xc) + f64::from(U_SHIFT))) * f64::from(inv);
                let got = row.column_row(row.column_v(xc, inv));
                checked += 1;
                // |error| ≤ ½ + |y − centre| units of 2⁻¹⁶ (the rounded mid, the floored slope).
                if near_edge(v, (1.0 + (y as f64 - 100.0).abs()) / 65_536.0) {
                    near += 1;
                    continue;
                }
                assert_eq!(got, (v.floor() as i64).rem_euclid(64) as u32, "wall row {y} column {x}: v = {v}");
            }
        }
        // A floor row: u and v along the row against (urow + au·xc)/w in f64.
        t.u = [0.0031, 0.0007, -0.9];
        t.v = [-0.0017, 0.0011, 2.3];
        t.v_shift = 0.0;
        for y in [120usize, 150, 199] {
            let w_row = 0.002 + 0.0001 * y as f32;
            let row = t.row::<WRAP_MASKS, true, false>(y, w_row);
            assert!(t.shifts_rows());
            let shifted = t.row::<WRAP_SHIFT, true, false>(y, w_row);
            let inv = f64::from(1.0 / w_row);
            let yc = y as f64 + 0.5;
            for x in 0..320 {
                let xc = x as f64 + 0.5 + f64::from(U_SHIFT);
                let u = (f64::from(t.u[2]) + f64::from(t.u[1]) * yc + f64::from(t.u[0]) * xc) * inv;
                let v = (f64::from(t.v[2]) + f64::from(t.v[1]) * yc + f64::from(t.v[0]) * xc) * inv;
                checked += 1;
                // Rows shifted into place read the same texel as rows multiplied there.
                assert_eq!(shifted.floor_uv(x), row.floor_uv(x), "shifted, floor row {y} pixel {x}");
                let tol = (2.0 + (x as f64 - 160.0).abs()) / 65_536.0;
                if near_edge(u, tol) || near_edge(v, tol) {
                    near += 1;
                    continue;
                }
                let (col, r) = ((u.floor() as i64).rem_euclid(64), (v.floor() as i64).rem_euclid(64));
                assert_eq!(i64::from(row.floor_uv(x)), r * 4 % 64 + col / 16, "floor row {y} pixel {x}");
            }
        }
        assert!(near * 50 < checked, "{near} of {checked} pixels near a texel edge: the test checks too little");
    }

    #[test]
    fn floor_is_exact_without_libm() {
        for x in [-2.5f32, -2.0, -0.5, 0.0, 0.25, 1.0, 7.999, -1e-7] {
            assert_eq!(floor_i(x), x.floor() as i32, "{x}");
        }
    }
}
