//! The sprites pass: things drawn as their game draws them — a picture facing the viewer at the
//! thing's depth, the rotation chosen by the angle between the viewer and the thing's facing,
//! transparent where the picture has no post, lit by the sector it stands in (by scale, as
//! Doom lights sprites; full bright frames at full light). Merged through the depth buffer the
//! world leaves, like the objects pass, so every world method clips sprites identically.

use glam::DVec3;

use super::frame::Frame;
use super::framebuffer::Framebuffer;
use super::options::FrameStats;
use super::raster::{FaceShade, RasterScratch, SpanSink};
use crate::level::surfaces::{Surfaces, TexInfo};
use crate::level::ThingKind;

/// Masked walls in the drawing order are marked with this bit.
const MASKED: usize = 1 << 63;

/// Draw every thing that has a sprite and every masked middle texture, far to near.
pub(crate) fn draw(
    frame: &Frame,
    order: &mut Vec<(f64, usize)>,
    cols: &mut Vec<usize>,
    masked_cols: &mut Vec<MaskedColumn>,
    raster: &mut RasterScratch,
    fb: &mut Framebuffer,
    stats: &mut FrameStats,
) {
    let (scene, view, options) = (frame.scene, frame.view, frame.options);
    let (Some(skin), Some(surf)) = (scene.skin(), scene.level.surfaces.as_ref()) else { return };
    order.clear();
    for (mi, m) in surf.masked.iter().enumerate() {
        // Seen from behind, or outside the frustum (its planes lie a pixel outside the
        // screen): no pixel to draw, nothing to sort.
        let (plane, bounds) = masked_wall(m);
        if plane.distance(view.origin) <= 0.0 || view.cull_box(&bounds, 0b1_1111).is_none() {
            continue;
        }
        let mid = DVec3::new(
            f64::from(m.a[0] + m.b[0]) * 0.5,
            f64::from(m.a[1] + m.b[1]) * 0.5,
            f64::from(m.z0 + m.z1) * 0.5,
        );
        order.push((view.to_view(mid).z, mi | MASKED));
    }
    let things = if options.objects { &[][..] } else { &surf.thing_sprites[..] };
    for (ti, (t, ts)) in scene.level.things.iter().zip(things).enumerate() {
        if t.kind == ThingKind::PlayerStart
            || ts.rotations[0].0 == TexInfo::NONE
            || (t.kind == ThingKind::Monster && options.no_monsters)
            || picked_up_at_start(&scene.level, t)
        {
            continue;
        }
        let z = view.to_view(t.position).z;
        if z > options.near.max(1.0) && beside_the_view(view, skin, ti, t.position) != Some(true) {
            order.push((z, ti));
        }
    }
    // Far to near; ties by thing index, so the order is a function of the view alone. The
    // keys (the bits of `total_cmp`'s order, and the index) are unique, so an unstable sort
    // gives the same order as a stable one.
    order.sort_unstable_by_key(|&(z, i)| {
        let k = z.to_bits() as i64;
        (std::cmp::Reverse(k ^ (((k >> 63) as u64) >> 1) as i64), i)
    });
    for &(_, ti) in order.iter() {
        stats.pixels_written += if ti & MASKED != 0 {
            masked(frame, surf, skin, ti & !MASKED, raster, masked_cols, fb)
        } else {
            one(frame, surf, skin, ti, cols, fb)
        };
    }
}

/// A masked wall's plane (facing its front) and bounds.
fn masked_wall(m: &crate::level::surfaces::MaskedWall) -> (crate::geom::Plane, crate::geom::Aabb) {
    let (a, b) = (
        glam::DVec2::new(f64::from(m.a[0]), f64::from(m.a[1])),
        glam::DVec2::new(f64::from(m.b[0]), f64::from(m.b[1])),
    );
    let (z0, z1) = (f64::from(m.z0), f64::from(m.z1));
    let bounds = crate::geom::Aabb::new(
        DVec3::new(a.x.min(b.x), a.y.min(b.y), z0.min(z1)),
        DVec3::new(a.x.max(b.x), a.y.max(b.y), z0.max(z1)),
    );
    (crate::geom::Line2::through(a, b).plane(), bounds)
}

/// Draw masked wall `mi` (seen from its front, in the frustum) through the depth buffer.
fn masked(
    frame: &Frame,
    surf: &Surfaces,
    skin: &super::skin::Skin,
    mi: usize,
    raster: &mut RasterScratch,
    columns: &mut Vec<MaskedColumn>,
    fb: &mut Framebuffer,
) -> u64 {
    let view = frame.view;
    let m = &surf.masked[mi];
    let (plane, _) = masked_wall(m);
    let (a, b) = (
        glam::DVec2::new(f64::from(m.a[0]), f64::from(m.a[1])),
        glam::DVec2::new(f64::from(m.b[0]), f64::from(m.b[1])),
    );
    let (z0, z1) = (f64::from(m.z0), f64::from(m.z1));
    let Some(g) = view.inverse_depth_gradient(&plane) else { return 0 };
    let sp = &surf.sprites[m.texinfo.texture as usize];
    let wrap = u32::from(sp.width.max(1));
    let mask_w = (1u32 << (31 - wrap.leading_zeros())) - 1;
    let u = super::paint::screen_axis(view, &m.texinfo.s, 1.0, f64::from(mask_w + 1), g);
    let v = super::paint::screen_axis(view, &m.texinfo.t, 1.0, f64::INFINITY, g);
    let (light, lut) = skin.wall_light(m.light);
    columns.resize(fb.width, MaskedColumn::default());
    let mut sink = MaskedSink {
        color: &mut fb.color,
        depth: &mut fb.depth,
        // A wall seen level with its `u` axis level: `w` and `u` are the same down each column.
        columns: (g.1 == 0.0 && u[1] == 0.0).then_some(columns),
        valid: (0, 0),
        width: fb.width,
        pic: MaskedPic {
            u,
            v,
            pic: sp,
            mask_w,
            light,
            lut,
            kw: (16.0 * view.focal * 320.0 / view.width as f64) as f32,
        },
        written: 0,
    };
    let pts = [DVec3::new(a.x, a.y, z0), DVec3::new(b.x, b.y, z0), DVec3::new(b.x, b.y, z1), DVec3::new(a.x, a.y, z1)];
    let shade = FaceShade {
        a: g.0 as f32,
        b: g.1 as f32,
        c: g.2 as f32,
        ramp: frame.scene.ramp(0),
        id: 0,
        paint: super::paint::Paint::Ramp,
    };
    raster.draw(view, pts.iter().copied(), &shade, &mut sink);
    sink.written
}

/// The masked walls' span writer: depth-tested, transparent where the picture has no post,
/// rows outside the picture left alone (not tiled), light by scale as Doom's walls.
struct MaskedSink<'a> {
    color: &'a mut [u32],
    depth: &'a mut [f32],
    /// With the wall seen level (its `b` and `u·w`'s row gradient zero), what each column's
    /// pixels share, computed once per column by the per-pixel path's own expressions (the
    /// same values); columns `valid.0..valid.1` are filled.
    columns: Option<&'a mut Vec<MaskedColumn>>,
    valid: (usize, usize),
    width: usize,
    pic: MaskedPic<'a>,
    written: u64,
}

/// A masked wall's picture and how it maps to the screen.
#[derive(Clone, Copy)]
struct MaskedPic<'a> {
    u: [f32; 3],
    v: [f32; 3],
    pic: &'a crate::level::surfaces::Sprite,
    mask_w: u32,
    light: &'a [u8; 128],
    lut: &'a [u32],
    kw: f32,
}

/// A masked wall's screen column seen level: its `w`, `1/w`, picture column and light row.
#[derive(Clone, Copy, Default)]
pub(crate) struct MaskedColumn {
    w: f32,
    inv: f32,
    col: u32,
    lrow: u32,
}

impl MaskedPic<'_> {
    /// The light row (premultiplied by 256) of a pixel whose inverse depth is `w`.
    #[inline(always)]
    fn light_row(&self, w: f32) -> usize {
        usize::from(self.light[((w * self.kw) as i32).clamp(0, 127) as usize]) << 8
    }

    /// The picture column of a pixel whose `u·w` is `uw`, given `1/w`.
    #[inline(always)]
    fn column(&self, uw: f32, inv: f32) -> usize {
        let col = (super::fixed::floor_i(uw * inv) as u32 & self.mask_w) as usize;
        col.min(usize::from(self.pic.width) - 1)
    }
}

impl MaskedSink<'_> {
    /// Make columns `x0..x1` valid, `row` being a row's `w` before its `a·xc` and `urow` its
    /// `u·w` likewise (the same at every row of a wall seen level).
    fn fill_columns(&mut self, (x0, x1): (usize, usize), row: f32, a: f32, urow: f32) {
        let (lo, hi) = self.valid;
        let parts = if lo >= hi || x1 < lo || x0 > hi { [(x0, x1), (0, 0)] } else { [(x0, lo), (hi, x1)] };
        self.valid = if lo >= hi || x1 < lo || x0 > hi { (x0, x1) } else { (lo.min(x0), hi.max(x1)) };
        let (Some(columns), pic) = (self.columns.as_deref_mut(), self.pic) else { return };
        for (p0, p1) in parts.into_iter().filter(|(p0, p1)| p0 < p1) {
            for (k, e) in columns[p0..p1].iter_mut().enumerate() {
                let xc = (p0 + k) as f32 + 0.5;
                let w = row + a * xc;
                let inv = 1.0 / w;
                let (col, lrow) = (pic.column(urow + pic.u[0] * xc, inv) as u32, pic.light_row(w) as u32);
                *e = MaskedColumn { w, inv, col, lrow };
            }
        }
    }
}

impl MaskedPic<'_> {
    /// The pixel at row `r` of picture column `col`, lit by light row `lrow`, if it shows.
    #[inline(always)]
    fn texel(&self, r: i32, col: usize, lrow: usize) -> Option<u32> {
        if r < 0 || r >= i32::from(self.pic.height) {
            return None;
        }
        let k = r as usize * usize::from(self.pic.width) + col;
        (self.pic.mask[k] != 0).then(|| self.lut[lrow | usize::from(self.pic.pixels[k])])
    }
}

impl SpanSink for MaskedSink<'_> {
    fn span(&mut self, y: usize, x0: usize, x1: usize, face: &FaceShade<'_>) {
        let (yc, pic) = (y as f32 + 0.5, self.pic);
        let row = face.row(y);
        let (urow, vrow) = (pic.u[2] + pic.u[1] * yc, pic.v[2] + pic.v[1] * yc);
        let run = y * self.width + x0..y * self.width + x1;
        if self.columns.is_some() {
            self.fill_columns((x0, x1), row, face.a, urow);
            let columns = self.columns.as_deref().expect("columns");
            let mut xc = x0 as f32 + 0.5;
            let mut written = 0;
            for (e, (d, c)) in columns[x0..x1].iter().zip(self.depth[run.clone()].iter_mut().zip(&mut self.color[run]))
            {
                let vw = vrow + pic.v[0] * xc;
                xc += 1.0;
                #[allow(clippy::neg_cmp_op_on_partial_ord)]
                if !(e.w > *d) {
                    continue;
                }
                let r = super::fixed::floor_i(vw * e.inv);
                if let Some(colour) = pic.texel(r, e.col as usize, e.lrow as usize) {
                    (*c, *d) = (colour, e.w);
                    written += 1;
                }
            }
            self.written += written;
            return;
        }
        let mut xc = x0 as f32 + 0.5;
        let mut written = 0;
        for (d, c) in self.depth[run.clone()].iter_mut().zip(&mut self.color[run]) {
            let w = row + face.a * xc;
            let (uw, vw) = (urow + pic.u[0] * xc, vrow + pic.v[0] * xc);
            xc += 1.0;
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            if !(w > *d) {
                continue;
            }
            let inv = 1.0 / w;
            let r = super::fixed::floor_i(vw * inv);
            if let Some(colour) = pic.texel(r, pic.column(uw, inv), pic.light_row(w)) {
                (*c, *d) = (colour, w);
                written += 1;
            }
        }
        self.written += written;
    }
}

/// True if thing `ti`'s sprite, in whichever rotation, lies wholly left or right of the screen
/// (`None`: not known). Its screen rectangle's columns are the projection of a level segment
/// across the view at the picture's top edge, within `ThingReach::side` of the thing and at a
/// height in `ThingReach::top`: if a box around those is outside a side plane of the frustum
/// (a pixel outside the screen), so is the rectangle, and it has no pixel to draw. Only the side
/// planes: the rectangle's rows are not a projection of the box when the view is pitched.
fn beside_the_view(view: &super::View, skin: &super::skin::Skin, ti: usize, at: DVec3) -> Option<bool> {
    let r = skin.thing_reach(ti)?;
    let b = crate::geom::Aabb::new(
        DVec3::new(at.x - r.side, at.y - r.side, r.top.0),
        DVec3::new(at.x + r.side, at.y + r.side, r.top.1),
    );
    Some(view.cull_box(&b, 0b0011).is_none())
}

/// An item the player touches where it starts is picked up on the first tic (Doom's
/// `P_TouchSpecialThing`: the boxes, the player's radius 16, overlap), so it is not drawn.
fn picked_up_at_start(level: &crate::level::Level, t: &crate::level::Thing) -> bool {
    let p = level.player_start.eye;
    let reach = t.radius + 16.0;
    t.kind == ThingKind::Item && (t.position.x - p.x).abs() < reach && (t.position.y - p.y).abs() < reach
}

/// Draw thing `ti`'s sprite; returns the pixels written.
fn one(
    frame: &Frame,
    surf: &Surfaces,
    skin: &super::skin::Skin,
    ti: usize,
    cols: &mut Vec<usize>,
    fb: &mut Framebuffer,
) -> u64 {
    let view = frame.view;
    let t = &frame.scene.level.things[ti];
    let ts = &surf.thing_sprites[ti];
    // Vanilla: rot = (angle to the thing − thing angle + 202.5°) / 45°.
    let to = t.position - view.origin;
    let a = to.y.atan2(to.x).to_degrees();
    let rot = (((a - t.angle + 202.5).rem_euclid(360.0)) / 45.0) as usize & 7;
    let (si, flip) = ts.rotations[rot];
    let sp = &surf.sprites[si as usize];
    let top = if ts.hanging { f64::from(ts.ceiling) } else { f64::from(ts.floor) + f64::from(sp.top) };
    let v = view.to_view(DVec3::new(t.position.x, t.position.y, top));
    if v.z <= frame.options.near {
        return 0;
    }
    let scale = view.focal / v.z;
    let sx0 = view.cx + (v.x - f64::from(sp.left)) * scale;
    let sy0 = view.cy - v.y * scale;
    let (w, h) = (usize::from(sp.width), usize::from(sp.height));
    let (fw, fh) = (fb.width, fb.height);
    // Pixels whose centres fall inside the picture's screen rectangle.
    let first = |s0: f64| ((s0 - 0.5).ceil()).max(0.0);
    let x_begin = first(sx0) as usize;
    let x_end = (((sx0 + w as f64 * scale) - 0.5).ceil().max(0.0) as usize).min(fw);
    let y_begin = first(sy0) as usize;
    let y_end = (((sy0 + h as f64 * scale) - 0.5).ceil().max(0.0) as usize).min(fh);
    if x_begin >= x_end || y_begin >= y_end {
        return 0;
    }
    let wz = (1.0 / v.z) as f32;
    let lut = skin.sprite_colours(ts.light, ts.fullbright, scale * 320.0 / fw as f64);
    let inv = 1.0 / scale;
    // The picture's column under each screen column, once per sprite.
    cols.clear();
    cols.extend((x_begin..x_end).map(|x| {
        let col = (((x as f64 + 0.5 - sx0) * inv) as usize).min(w - 1);
        if flip {
            w - 1 - col
        } else {
            col
        }
    }));
    let count = frame.options.count_writes;
    let mut written = 0;
    for y in y_begin..y_end {
        let row = (((y as f64 + 0.5 - sy0) * inv) as usize).min(h - 1);
        let (mask, pixels) = (&sp.mask[row * w..][..w], &sp.pixels[row * w..][..w]);
        let run = y * fw + x_begin..y * fw + x_end;
        // The row's depth, colour and picture columns zipped: no pixel index to compute or check.
        let pixels_out = fb.depth[run.clone()].iter_mut().zip(&mut fb.color[run.clone()]).zip(cols.iter());
        for (k, ((d, c), &col)) in pixels_out.enumerate() {
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            if !(wz > *d) || mask[col] == 0 {
                continue;
            }
            *c = lut[usize::from(pixels[col])];
            *d = wz;
            if count {
                fb.writes[run.start + k] += 1;
            }
            written += 1;
        }
    }
    written
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::paint::Paint;
    use crate::render::shade::RAMP_LEN;

    /// A wall seen level drawn from its cached columns gives the per-pixel path's pixels:
    /// the same colours and depths, the same pixels left alone (transparent, outside the
    /// picture's rows, behind the depth there).
    #[test]
    fn masked_columns_draw_what_the_per_pixel_path_draws() {
        let (w, h) = (97usize, 61usize);
        let (pw, ph) = (24u16, 40u16);
        let n = usize::from(pw) * usize::from(ph);
        let pic = crate::level::surfaces::Sprite {
            name: "GRATE".into(),
            width: pw,
            height: ph,
            left: 0,
            top: 0,
            pixels: (0..n).map(|i| (i * 37 % 251) as u8).collect(),
            mask: (0..n).map(|i| u8::from(i % 7 != 3 && i % 11 != 5)).collect(),
        };
        let light: [u8; 128] = std::array::from_fn(|i| (31 - i / 4) as u8);
        let lut: Vec<u32> = (0..32 * 256).map(|i: u32| i.wrapping_mul(2_654_435_761)).collect();
        // A wall receding to the right: `w` falls along x, the same down each column; `u·w`
        // likewise; `v·w` rises down the screen so some rows fall outside the picture.
        let shade = FaceShade { a: -2.3e-5, b: 0.0, c: 0.004, ramp: &[0; RAMP_LEN], id: 0, paint: Paint::Ramp };
        let pic_map = MaskedPic {
            u: [0.0031, 0.0, -0.02],
            v: [-1.1e-4, 0.0021, -0.03],
            pic: &pic,
            mask_w: 15,
            light: &light,
            lut: &lut,
            kw: 900.0,
        };
        // A depth buffer with a nearer block in the middle.
        let depth0: Vec<f32> =
            (0..w * h).map(|i| if (30..50).contains(&(i % w)) && i / w > 20 { 0.01 } else { 1e-4 }).collect();
        let mut columns = vec![MaskedColumn::default(); w];
        let mut out = Vec::new();
        for cached in [false, true] {
            let (mut color, mut depth) = (vec![7u32; w * h], depth0.clone());
            let mut sink = MaskedSink {
                color: &mut color,
                depth: &mut depth,
                columns: cached.then_some(&mut columns),
                valid: (0, 0),
                width: w,
                pic: pic_map,
                written: 0,
            };
            // Spans that start and end in different places, as a clipped polygon's rows do.
            for y in 0..h {
                let (x0, x1) = (y % 9, w - (y * 5) % 13);
                sink.span(y, x0, x1, &shade);
            }
            let written = sink.written;
            out.push((color, depth, written));
        }
        assert!(out[0].2 > 500 && out[0].2 < (w * h) as u64 / 2, "{} pixels: the case is not a test", out[0].2);
        assert_eq!(out[0].2, out[1].2, "pixels written");
        assert!(out[0].0 == out[1].0, "colours differ");
        assert!(out[0].1 == out[1].1, "depths differ");
    }
}
