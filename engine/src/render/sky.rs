//! The skies' pixels: Doom's (the sky texture mapped to the screen as vanilla maps it, a column
//! per angle) and Quake's (two scrolling layers by view direction), as `d_sky.c`.

use super::fixed::floor_i;
use super::rows::RowColour;

#[derive(Clone, Copy, Debug)]
pub struct QuakeSkyShade<'a> {
    /// The 256x128 sky: the left half the front layer (index 0 transparent), the right the back.
    pub(super) pixels: &'a [u8],
    pub(super) width: u32,
    pub(super) base: [f32; 3],
    pub(super) dx: [f32; 3],
    pub(super) dy: [f32; 3],
    pub(super) time: f32,
    pub(super) lut: &'a [u32],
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

#[derive(Clone, Copy, Debug)]
pub struct SkyShade<'a> {
    pub(super) pixels: &'a [u8],
    pub(super) width: u32,
    pub(super) height: i32,
    pub(super) mask: u32,
    pub(super) cols: &'a [i32],
    pub(super) row0: f32,
    pub(super) row_step: f32,
    pub(super) lut: &'a [u32],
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
