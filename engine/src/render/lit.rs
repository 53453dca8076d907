//! Lightmapped pixels: faces drawn from their cached surfaces (texture × light per texel) and,
//! with `--light-per-pixel`, a texture times its face's lightmap sampled bilinearly per pixel.

use super::fixed::fast_floor;
use super::rows::RowColour;
use super::skin::U_SHIFT;
use super::texel::{TexRow, TexShade};

/// A face drawn from its surface (see [`super::surfcache`]): `u·w`, `v·w` affine in the screen as
/// a texture's, in the surface's own texels (`0..width`, `0..height`; clamped at its edges).
#[derive(Clone, Copy, Debug)]
pub struct SurfShade<'a> {
    pub(super) u: [f32; 3],
    pub(super) v: [f32; 3],
    pub(super) pixels: &'a [u32],
    pub(super) width: u32,
    pub(super) wmax: i32,
    pub(super) hmax: i32,
    pub(super) v_shift: f32,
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
    pub(super) tex: TexShade<'a>,
    pub(super) lu: [f32; 3],
    pub(super) lv: [f32; 3],
    pub(super) luxels: &'a [u32],
    pub(super) lw: u32,
    pub(super) lh: u32,
    /// Light per channel is capped here (255: overbright to 2×; 128: never above the texture).
    pub(super) cap: u32,
    /// Lightmap only: the texture replaced by mid grey.
    pub(super) grey: bool,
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
pub(super) fn lerp_rgb(a: u32, b: u32, f: u32) -> u32 {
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
        let texel = if GREY { 0x0080_8080 } else { self.tex.texel_colour(xc, inv) };
        let lx = fast_floor((self.lurow + self.lua * xc) * inv).clamp(0, self.lxmax);
        let ly = fast_floor((self.lvrow + self.lva * xc) * inv).clamp(0, self.lymax);
        lit_texel(texel, self.luxels, self.lw as usize, lx, ly, self.cap)
    }
}

/// `texel` times the light of `luxels` (a face's, `lw` wide, padded) bilinear at luxel
/// coordinates `(lx, ly)` in 256ths (clamped to the map).
#[inline(always)]
pub(super) fn lit_texel(texel: u32, luxels: &[u32], lw: usize, lx: i32, ly: i32, cap: u32) -> u32 {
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
pub(super) fn modulate(texel: u32, light: u32, cap: u32) -> u32 {
    let channel = |shift: u32| {
        let t = (texel >> shift) & 0xFF;
        let l = ((light >> shift) & 0xFF).min(cap);
        ((t * l) >> 7).min(255) << shift
    };
    channel(16) | channel(8) | channel(0)
}
