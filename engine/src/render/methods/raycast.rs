//! The reference method: one ray per pixel centre, traced through the BSP leaf by leaf in f64
//! (object precision). The first face a ray meets is the visible one; its colour comes from the
//! same shading function the rasterizers use, so exact methods can be compared pixel for pixel.

use super::super::faces::{face_shade, Frame};
use super::super::framebuffer::Framebuffer;
use super::super::options::FrameStats;
use glam::DVec3;

use super::super::raster::FaceShade;
use crate::level::query::Ray;
use crate::level::Level;

/// Render by casting one ray per pixel centre.
pub(crate) fn render(frame: &Frame, fb: &mut Framebuffer, stats: &mut FrameStats) {
    let (scene, view, options) = (frame.scene, frame.view, frame.options);
    let level = &scene.level;
    let mut stack = Vec::with_capacity(64);
    let mut shades: Vec<Option<Option<super::super::raster::FaceShade<'_>>>> = vec![None; level.faces.len()];
    let mut covered = 0u64;
    let reach = (level.bounds.center() - view.origin).length() + level.bounds.size().length();
    let t_max = if reach.is_finite() { reach * 2.0 + 1.0 } else { 1.0e12 };
    // The model faces this frame may draw (as the models pass picks them), with their shades.
    let model_faces: Vec<(ModelFace, FaceShade<'_>)> = super::super::models::faces(frame)
        .filter_map(|fi| Some((ModelFace::new(level, fi), face_shade(frame, fi)?)))
        .collect();
    for y in 0..fb.height {
        for x in 0..fb.width {
            let dir = view.ray_direction(x as f64 + 0.5, y as f64 + 0.5);
            let ray = Ray { origin: view.origin, dir, t_min: 0.0, t_max, forward: view.forward, near: options.near };
            let world = level.first_hit(&ray, &mut stack).and_then(|(fi, _)| {
                let shade = (*shades[fi as usize].get_or_insert_with(|| face_shade(frame, fi as usize)))?;
                Some((shade, shade.w_at(x, y)))
            });
            // The models, as the rasterizers' pass draws them: a face the ray passes through
            // (in front of the near plane) replaces what is there where strictly nearer.
            let mut best = world;
            for (m, shade) in &model_faces {
                if !m.contains(view.origin, dir, options.near, view.forward) {
                    continue;
                }
                let w = shade.w_at(x, y);
                if best.is_none_or(|(_, bw)| w > bw) {
                    best = Some((*shade, w));
                }
            }
            let Some((shade, w)) = best else { continue };
            let i = y * fb.width + x;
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
    stats.faces_drawn = shades.iter().filter(|s| matches!(s, Some(Some(_)))).count() as u64 + model_faces.len() as u64;
}

/// A model face for the ray cast: its plane and its edges' inward planes (object precision).
struct ModelFace {
    normal: DVec3,
    dist: f64,
    /// Per edge: a point on it and the inward direction across it, in the face's plane.
    edges: Vec<(DVec3, DVec3)>,
}

impl ModelFace {
    fn new(level: &Level, fi: usize) -> Self {
        let f = &level.faces[fi];
        let plane = level.planes[f.plane as usize];
        let pts: Vec<DVec3> = level.face_points(f).collect();
        let edges = (0..pts.len())
            .map(|k| {
                let (a, b) = (pts[k], pts[(k + 1) % pts.len()]);
                // Counterclockwise seen from the front: the inside is to the left of a -> b.
                (a, plane.normal.cross(b - a))
            })
            .collect();
        ModelFace { normal: plane.normal, dist: plane.dist, edges }
    }

    /// Does the ray from `origin` along `dir` meet the face in front of the near plane?
    fn contains(&self, origin: DVec3, dir: DVec3, near: f64, forward: DVec3) -> bool {
        let denom = self.normal.dot(dir);
        if denom >= 0.0 {
            return false;
        }
        let t = (self.dist - self.normal.dot(origin)) / denom;
        // Behind the eye, or NaN from a degenerate plane: no hit.
        if t.is_nan() || t <= 0.0 {
            return false;
        }
        let p = origin + dir * t;
        if (p - origin).dot(forward) < near {
            return false;
        }
        self.edges.iter().all(|&(a, inward)| (p - a).dot(inward) >= 0.0)
    }
}
