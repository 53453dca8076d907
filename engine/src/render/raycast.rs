//! The reference method: one ray per pixel centre, traced through the BSP leaf by leaf in f64
//! (object precision). The first face a ray meets is the visible one; its colour comes from the
//! same shading function the rasterizers use, so exact methods can be compared pixel for pixel.

use glam::DVec3;

use super::camera::View;
use super::methods::face_shade;
use super::{FrameStats, Framebuffer, RenderOptions, Scene};
use crate::level::{ChildRef, Level};

/// The first face hit along `origin + t·dir` for `t` in `[t_min, t_max]`, front faces only,
/// ignoring hits whose distance along `forward` is below `near`. Returns `(face, t)`.
#[must_use]
pub fn first_hit(
    level: &Level,
    origin: DVec3,
    dir: DVec3,
    t_min: f64,
    t_max: f64,
    forward: DVec3,
    near: f64,
    stack: &mut Vec<(ChildRef, f64, f64)>,
) -> Option<(u32, f64)> {
    stack.clear();
    stack.push((level.root, t_min, t_max));
    let axial = dir.dot(forward);
    while let Some((c, t0, t1)) = stack.pop() {
        if c.is_leaf() {
            let leaf = &level.leaves[c.index() as usize];
            if c.index() == 0 || !leaf.contents.is_open() {
                return None;
            }
            let mut best: Option<(u32, f64)> = None;
            let tol = 1e-9 * (1.0 + t1.abs());
            for fi in leaf.first_face..leaf.first_face + leaf.face_count {
                let face = &level.faces[fi as usize];
                let plane = &level.planes[face.plane as usize];
                let dn = plane.normal.dot(dir);
                if dn >= 0.0 {
                    continue;
                }
                let t = (plane.dist - plane.normal.dot(origin)) / dn;
                if t < t0 - tol || t > t1 + tol || t * axial < near {
                    continue;
                }
                if best.is_some_and(|b| b.1 <= t) {
                    continue;
                }
                let p = origin + dir * t;
                if point_in_face(level, face, plane.normal, p) {
                    best = Some((fi, t));
                }
            }
            if best.is_some() {
                return best;
            }
            continue;
        }
        level.push_ray_children(c.index(), origin, dir, t0, t1, stack);
    }
    None
}

/// True if `p` (on the face's plane) lies inside the convex face or on its boundary.
fn point_in_face(level: &Level, face: &crate::level::Face, normal: DVec3, p: DVec3) -> bool {
    let verts = &level.face_vertices[face.first_vertex as usize..(face.first_vertex + face.vertex_count) as usize];
    let n = verts.len();
    for i in 0..n {
        let a = level.vertices[verts[i] as usize];
        let b = level.vertices[verts[(i + 1) % n] as usize];
        if (b - a).cross(p - a).dot(normal) < 0.0 {
            return false;
        }
    }
    true
}

/// Render by casting one ray per pixel centre.
pub(crate) fn render(
    scene: &Scene,
    view: &View,
    options: &RenderOptions,
    fb: &mut Framebuffer,
    stats: &mut FrameStats,
) {
    let level = &scene.level;
    let mut stack = Vec::with_capacity(64);
    let mut shades: Vec<Option<Option<super::raster::FaceShade<'_>>>> = vec![None; level.faces.len()];
    let mut covered = 0u64;
    let reach = (level.bounds.center() - view.origin).length() + level.bounds.size().length();
    let t_max = if reach.is_finite() { reach * 2.0 + 1.0 } else { 1.0e12 };
    for y in 0..fb.height {
        for x in 0..fb.width {
            let dir = view.ray_direction(x as f64 + 0.5, y as f64 + 0.5);
            let Some((fi, _t)) = first_hit(level, view.origin, dir, 0.0, t_max, view.forward, options.near, &mut stack)
            else {
                continue;
            };
            let shade = *shades[fi as usize].get_or_insert_with(|| face_shade(scene, view, fi as usize));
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
