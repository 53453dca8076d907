//! The reference method: one ray per pixel centre, traced through the BSP leaf by leaf in f64
//! (object precision). The first face a ray meets is the visible one; its colour comes from the
//! same shading function the rasterizers use, so exact methods can be compared pixel for pixel.

use super::super::faces::{face_shade, Frame};
use super::super::framebuffer::Framebuffer;
use super::super::options::FrameStats;
use crate::level::query::Ray;

/// Render by casting one ray per pixel centre.
pub(crate) fn render(frame: &Frame, fb: &mut Framebuffer, stats: &mut FrameStats) {
    let (scene, view, options) = (frame.scene, frame.view, frame.options);
    let level = &scene.level;
    let mut stack = Vec::with_capacity(64);
    let mut shades: Vec<Option<Option<super::super::raster::FaceShade<'_>>>> = vec![None; level.faces.len()];
    let mut covered = 0u64;
    let reach = (level.bounds.center() - view.origin).length() + level.bounds.size().length();
    let t_max = if reach.is_finite() { reach * 2.0 + 1.0 } else { 1.0e12 };
    for y in 0..fb.height {
        for x in 0..fb.width {
            let dir = view.ray_direction(x as f64 + 0.5, y as f64 + 0.5);
            let ray = Ray { origin: view.origin, dir, t_min: 0.0, t_max, forward: view.forward, near: options.near };
            let Some((fi, _t)) = level.first_hit(&ray, &mut stack) else {
                continue;
            };
            let shade = *shades[fi as usize].get_or_insert_with(|| face_shade(frame, fi as usize));
            let Some(shade) = shade else { continue };
            let i = y * fb.width + x;
            let w = shade.w_at(x, y);
            fb.depth[i] = w;
            fb.color[i] = shade.colour_at(x, y);
            fb.ids[i] = shade.id;
            if options.count_writes {
                fb.writes[i] += 1;
            }
            covered += 1;
        }
    }
    stats.pixels_written = covered;
    stats.pixels_covered = covered;
    stats.faces_drawn = shades.iter().filter(|s| matches!(s, Some(Some(_)))).count() as u64;
}
