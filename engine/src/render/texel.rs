//! (Why this file is long: it is the one module with unchecked reads — every texel and colour
//! read of the textured rows, the wall column cache and the liquids — so that each `unsafe` is
//! next to the check once per face that proves it; `STYLE.md`'s rule.)
//!
//! Textured rows under Doom's light: a texture's shade for one face ([`TexShade`]), its rows
//! ([`TexRow`]: masks, remainders, fixed-point flats and wall columns), the wall column cache
//! ([`ColumnCache`]) and the warped rows of liquids.

#![allow(unsafe_code)]

use super::fixed::{fast_floor, fastmod, fastmod_multiplier, fixed, floor_i, turb};
use super::rows::RowColour;
use super::skin::{TexEntry, LIGHT_ROWS, LIGHT_TABLE, LROW_MASK, U_SHIFT};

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

#[derive(Clone, Copy)]
pub struct WarpRow<'a> {
    t: &'a TexShade<'a>,
    urow: f32,
    vrow: f32,
}

impl<'a> TexShade<'a> {
    /// True if `u·w` does not change down the screen (see [`ColumnTexel`]).
    #[inline(always)]
    #[must_use]
    pub fn columns_constant(&self) -> bool {
        self.u[1] == 0.0
    }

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
    /// The shade of a texture (`entry`, its `texels`) with screen gradients `u`, `v`, the light
    /// table and colour rows `(light, lut)`, light scales `(kw, kz)`, row shift `v_shift` and the
    /// screen's centre pixel `centre`; checked once to hold every index its rows read unchecked.
    #[must_use]
    pub(super) fn new(
        entry: TexEntry,
        texels: &'a [u8],
        (light, lut): (&'a [u8; LIGHT_TABLE], &'a [u32]),
        (u, v): ([f32; 3], [f32; 3]),
        (kw, kz): (f32, f32),
        v_shift: f32,
        centre: (i32, i32),
    ) -> Self {
        let (w, h, mask, wrap) = (entry.width, entry.height, entry.mask, entry.wrap);
        TexShade {
            u,
            v,
            pixels: texels,
            width: w,
            height: h as f32,
            inv_height: 1.0 / h as f32,
            hmax: h as i32 - 1,
            hmod: fastmod_multiplier(h),
            mask,
            wrap: wrap as f32,
            inv_wrap: 1.0 / wrap as f32,
            wmax: wrap as i32 - 1,
            masked_columns: entry.masked_columns(),
            shifts_rows: shifts_rows(w, h, mask),
            light,
            kw,
            kz,
            lut,
            v_shift,
            centre,
        }
        .checked()
    }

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

    /// The colour at full light of the texel at pixel centre `xc` of the row, given `1/w`
    /// there (a lightmapped row's texture, whose light comes from its lightmap).
    #[inline(always)]
    pub(super) fn texel_colour(&self, xc: f32, inv: f32) -> u32 {
        self.lut[usize::from(self.texel(xc, inv))]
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

#[cfg(test)]
mod tests;
