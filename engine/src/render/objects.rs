//! The objects pass: dynamic things drawn as boxes after the world, through the depth buffer.

use glam::DVec3;

use super::frame::Frame;
use super::framebuffer::Framebuffer;
use super::options::FrameStats;
use super::raster::{FaceShade, RasterScratch};
use super::walk::ALL_PLANES;
use super::writers::DepthSink;
use crate::level::ThingKind;

/// Dynamic objects: each thing (but the player start) as a box of its radius and height, drawn
/// after the world through the depth buffer every world method leaves (1/z of the visible
/// surface), as BSP engines merge their sprites and models. Frustum- and back-face culled; the
/// ids keep the world face underneath.
pub(crate) fn draw(frame: &Frame, raster: &mut RasterScratch, fb: &mut Framebuffer, stats: &mut FrameStats) {
    if frame.options.count_writes {
        boxes::<true>(frame, raster, fb, stats);
    } else {
        boxes::<false>(frame, raster, fb, stats);
    }
}

fn boxes<const COUNT: bool>(frame: &Frame, raster: &mut RasterScratch, fb: &mut Framebuffer, stats: &mut FrameStats) {
    let (scene, view) = (frame.scene, frame.view);
    // No ids: the ids keep the world face underneath.
    let mut sink = DepthSink::<false, COUNT>::new(fb);
    for (ti, t) in scene.level.things.iter().enumerate() {
        // The player start, things of no size, and Quake's light entities (invisible in Quake;
        // Doom's light things are lamps and are drawn).
        if t.kind == ThingKind::PlayerStart
            || !(t.radius > 0.0 && t.height > 0.0)
            || (t.kind == ThingKind::Light && scene.level.family == crate::level::Family::Quake)
            || (t.kind == ThingKind::Monster && frame.options.no_monsters)
        {
            continue;
        }
        let lo = t.position - DVec3::new(t.radius, t.radius, 0.0);
        let hi = t.position + DVec3::new(t.radius, t.radius, t.height);
        let b = crate::geom::Aabb { min: lo, max: hi };
        if b.contains(view.origin) || view.cull_box(&b, ALL_PLANES).is_none() {
            stats.objects_culled += 1;
            continue;
        }
        stats.objects_drawn += 1;
        let ramp = scene.thing_ramp(ti);
        // Six quads, outward normals.
        let c = |x: usize, y: usize, z: usize| {
            DVec3::new(
                if x == 0 { lo.x } else { hi.x },
                if y == 0 { lo.y } else { hi.y },
                if z == 0 { lo.z } else { hi.z },
            )
        };
        let quads: [([DVec3; 4], DVec3); 6] = [
            ([c(0, 0, 0), c(0, 1, 0), c(0, 1, 1), c(0, 0, 1)], DVec3::NEG_X),
            ([c(1, 0, 0), c(1, 0, 1), c(1, 1, 1), c(1, 1, 0)], DVec3::X),
            ([c(0, 0, 0), c(0, 0, 1), c(1, 0, 1), c(1, 0, 0)], DVec3::NEG_Y),
            ([c(0, 1, 0), c(1, 1, 0), c(1, 1, 1), c(0, 1, 1)], DVec3::Y),
            ([c(0, 0, 0), c(1, 0, 0), c(1, 1, 0), c(0, 1, 0)], DVec3::NEG_Z),
            ([c(0, 0, 1), c(0, 1, 1), c(1, 1, 1), c(1, 0, 1)], DVec3::Z),
        ];
        for (pts, n) in quads {
            let Some(plane) = crate::geom::Plane::from_point_normal(pts[0], n) else { continue };
            if plane.distance(view.origin) <= 0.0 {
                continue;
            }
            let Some((a, b, cc)) = view.inverse_depth_gradient(&plane) else { continue };
            let shade =
                FaceShade { a: a as f32, b: b as f32, c: cc as f32, ramp, id: 0, paint: super::paint::Paint::Ramp };
            stats.spans += raster.draw(view, pts.iter().copied(), &shade, &mut sink) as u64;
        }
    }
    stats.pixels_written += sink.pixels;
}
