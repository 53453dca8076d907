//! The sprites pass: things drawn as their game draws them — a picture facing the viewer at the
//! thing's depth, the rotation chosen by the angle between the viewer and the thing's facing,
//! transparent where the picture has no post, lit by the sector it stands in (by scale, as
//! Doom lights sprites; full bright frames at full light). Merged through the depth buffer the
//! world leaves, like the objects pass, so every world method clips sprites identically.

use glam::DVec3;

use super::faces::Frame;
use super::framebuffer::Framebuffer;
use super::options::FrameStats;
use crate::level::surfaces::{Surfaces, TexInfo};
use crate::level::ThingKind;

/// Draw every thing that has a sprite, far to near.
pub(crate) fn draw(frame: &Frame, order: &mut Vec<(f64, usize)>, fb: &mut Framebuffer, stats: &mut FrameStats) {
    let (scene, view, options) = (frame.scene, frame.view, frame.options);
    let (Some(skin), Some(surf)) = (scene.skin(), scene.level.surfaces.as_ref()) else { return };
    if surf.thing_sprites.is_empty() {
        return;
    }
    order.clear();
    for (ti, (t, ts)) in scene.level.things.iter().zip(&surf.thing_sprites).enumerate() {
        if t.kind == ThingKind::PlayerStart
            || ts.rotations[0].0 == TexInfo::NONE
            || (t.kind == ThingKind::Monster && options.no_monsters)
        {
            continue;
        }
        let z = view.to_view(t.position).z;
        if z > options.near.max(1.0) {
            order.push((z, ti));
        }
    }
    // Far to near; ties by thing index, so the order is a function of the view alone.
    order.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    for &(_, ti) in order.iter() {
        stats.pixels_written += one(frame, surf, skin, ti, fb);
    }
}

/// Draw thing `ti`'s sprite; returns the pixels written.
fn one(frame: &Frame, surf: &Surfaces, skin: &super::texture::Skin, ti: usize, fb: &mut Framebuffer) -> u64 {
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
    let mut written = 0;
    for y in y_begin..y_end {
        let row = (((y as f64 + 0.5 - sy0) * inv) as usize).min(h - 1);
        let base = y * fw;
        for x in x_begin..x_end {
            let i = base + x;
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            if !(wz > fb.depth[i]) {
                continue;
            }
            let mut col = (((x as f64 + 0.5 - sx0) * inv) as usize).min(w - 1);
            if flip {
                col = w - 1 - col;
            }
            let k = row * w + col;
            if sp.mask[k] == 0 {
                continue;
            }
            fb.color[i] = lut[usize::from(sp.pixels[k])];
            fb.depth[i] = wz;
            if frame.options.count_writes {
                fb.writes[i] += 1;
            }
            written += 1;
        }
    }
    written
}
