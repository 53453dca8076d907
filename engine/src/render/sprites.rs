//! The sprites pass: things drawn as their game draws them — a picture facing the viewer at the
//! thing's depth, the rotation chosen by the angle between the viewer and the thing's facing,
//! transparent where the picture has no post, lit by the sector it stands in (by scale, as
//! Doom lights sprites; full bright frames at full light). Merged through the depth buffer the
//! world leaves, like the objects pass, so every world method clips sprites identically.

use glam::DVec3;

use super::faces::Frame;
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
    // keys are unique, so an unstable sort gives the same order; by integer keys (the bits
    // of `total_cmp`'s order), it compares without branches to mispredict.
    order.sort_unstable_by_key(|&(z, i)| {
        let k = z.to_bits() as i64;
        (std::cmp::Reverse(k ^ (((k >> 63) as u64) >> 1) as i64), i)
    });
    for &(_, ti) in order.iter() {
        stats.pixels_written += if ti & MASKED != 0 {
            masked(frame, surf, skin, ti & !MASKED, raster, fb)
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
    skin: &super::texture::Skin,
    mi: usize,
    raster: &mut RasterScratch,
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
    let u = super::texture::screen_axis(view, &m.texinfo.s, 1.0, f64::from(mask_w + 1), g);
    let v = super::texture::screen_axis(view, &m.texinfo.t, 1.0, f64::INFINITY, g);
    let (light, lut) = skin.wall_light(m.light);
    let mut sink = MaskedSink {
        color: &mut fb.color,
        depth: &mut fb.depth,
        width: fb.width,
        u,
        v,
        pic: sp,
        mask_w,
        light,
        lut,
        kw: (16.0 * view.focal * 320.0 / view.width as f64) as f32,
        written: 0,
    };
    let pts = [DVec3::new(a.x, a.y, z0), DVec3::new(b.x, b.y, z0), DVec3::new(b.x, b.y, z1), DVec3::new(a.x, a.y, z1)];
    let shade = FaceShade {
        a: g.0 as f32,
        b: g.1 as f32,
        c: g.2 as f32,
        ramp: frame.scene.ramp(0),
        id: 0,
        paint: super::texture::Paint::Ramp,
    };
    raster.draw(view, pts.iter().copied(), &shade, &mut sink);
    sink.written
}

/// The masked walls' span writer: depth-tested, transparent where the picture has no post,
/// rows outside the picture left alone (not tiled), light by scale as Doom's walls.
struct MaskedSink<'a> {
    color: &'a mut [u32],
    depth: &'a mut [f32],
    width: usize,
    u: [f32; 3],
    v: [f32; 3],
    pic: &'a crate::level::surfaces::Sprite,
    mask_w: u32,
    light: &'a [u8; 128],
    lut: &'a [u32],
    kw: f32,
    written: u64,
}

impl SpanSink for MaskedSink<'_> {
    fn span(&mut self, y: usize, x0: usize, x1: usize, face: &FaceShade<'_>) {
        let yc = y as f32 + 0.5;
        let row = face.row(y);
        let (urow, vrow) = (self.u[2] + self.u[1] * yc, self.v[2] + self.v[1] * yc);
        let (pw, ph) = (usize::from(self.pic.width), i32::from(self.pic.height));
        let mut xc = x0 as f32 + 0.5;
        let run = y * self.width + x0..y * self.width + x1;
        for (d, c) in self.depth[run.clone()].iter_mut().zip(&mut self.color[run]) {
            let w = row + face.a * xc;
            let (uw, vw) = (urow + self.u[0] * xc, vrow + self.v[0] * xc);
            xc += 1.0;
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            if !(w > *d) {
                continue;
            }
            let inv = 1.0 / w;
            let r = super::texture::floor_i(vw * inv);
            if r < 0 || r >= ph {
                continue;
            }
            let col = (super::texture::floor_i(uw * inv) as u32 & self.mask_w) as usize;
            let k = r as usize * pw + col.min(pw - 1);
            if self.pic.mask[k] == 0 {
                continue;
            }
            let li = ((w * self.kw) as i32).clamp(0, 127) as usize;
            *c = self.lut[(usize::from(self.light[li]) << 8) | usize::from(self.pic.pixels[k])];
            *d = w;
            self.written += 1;
        }
    }
}

/// True if thing `ti`'s sprite, in whichever rotation, lies wholly left or right of the screen
/// (`None`: not known). Its screen rectangle's columns are the projection of a level segment
/// across the view at the picture's top edge, within `ThingReach::side` of the thing and at a
/// height in `ThingReach::top`: if a box around those is outside a side plane of the frustum
/// (a pixel outside the screen), so is the rectangle, and it has no pixel to draw. Only the side
/// planes: the rectangle's rows are not a projection of the box when the view is pitched.
fn beside_the_view(view: &super::View, skin: &super::texture::Skin, ti: usize, at: DVec3) -> Option<bool> {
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
    skin: &super::texture::Skin,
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
