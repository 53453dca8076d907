//! The props pass: mesh props, patches and terrain tiles, each at the LOD level
//! [`crate::lod::select`] picks, drawn triangle by triangle through the depth buffer with their
//! vertex light interpolated perspective-correctly.

use glam::DVec3;

use super::camera::View;
use super::faces::Frame;
use super::framebuffer::Framebuffer;
use super::options::{FrameStats, RenderOptions, PROP_ID};
use super::raster::{FaceShade, RasterScratch};
use super::walk::ALL_PLANES;
use super::writers::{with_sink_flags, LitSink};

/// What the props pass keeps between frames.
#[derive(Default)]
pub(crate) struct PropScratch {
    pub raster: RasterScratch,
    /// The LOD level each prop was drawn at last frame (for hysteresis; `u32::MAX` = none).
    pub lod_previous: Vec<u32>,
    /// Props' transformed vertices, reused.
    pub vertices: Vec<DVec3>,
    /// Props' vertex light, reused.
    pub light: Vec<f32>,
}

/// Mesh props: each at the LOD level [`crate::lod::select`] picks for its distance (with
/// hysteresis from the last frame), transformed and drawn triangle by triangle through the depth
/// buffer, like the objects. Frustum-culled by bounding sphere; back faces culled.
pub(crate) fn draw(frame: &Frame, scratch: &mut PropScratch, fb: &mut Framebuffer, stats: &mut FrameStats) {
    // Props write ids only when asked for theirs (else the world face under them stays).
    let flags = RenderOptions { write_ids: frame.options.write_ids && frame.options.prop_ids, ..*frame.options };
    with_sink_flags!(flags, lit, frame, scratch, fb, stats);
}

fn lit<const IDS: bool, const COUNT: bool>(
    frame: &Frame,
    r: &mut PropScratch,
    fb: &mut Framebuffer,
    stats: &mut FrameStats,
) {
    let (scene, view, options) = (frame.scene, frame.view, frame.options);
    let level = &scene.level;
    if r.lod_previous.len() != level.props.len() {
        r.lod_previous = vec![u32::MAX; level.props.len()];
    }
    let bands = if options.lod_tint { scene.tint_ramps() } else { scene.prop_ramps() };
    let mut sink = LitSink::<IDS, COUNT>::new(fb, bands);
    let light = DVec3::new(0.4, 0.3, 0.866).normalize();
    let mut verts = std::mem::take(&mut r.vertices);
    let mut lit = std::mem::take(&mut r.light);
    for (pi, p) in level.props.iter().enumerate() {
        let chain = &level.meshes[p.mesh as usize];
        let (sin, cos) = p.yaw.to_radians().sin_cos();
        let place = |v: glam::Vec3| -> DVec3 {
            let q = v.as_dvec3() * p.scale;
            p.origin + DVec3::new(q.x * cos - q.y * sin, q.x * sin + q.y * cos, q.z)
        };
        let b = scene.prop_box(pi);
        if view.cull_box(b, ALL_PLANES).is_none() {
            stats.props_culled += 1;
            continue;
        }
        if frame.filter.pvs_on() {
            let cl = &level.prop_clusters[p.first_cluster as usize..(p.first_cluster + p.cluster_count) as usize];
            if !cl.is_empty() && !cl.iter().any(|&c| frame.filter.cluster_admitted(c)) {
                stats.props_culled_pvs += 1;
                continue;
            }
        }
        // The distance to the prop's box in the world: no point of the prop is nearer, so the
        // projected deviation is still an upper bound, and tighter than a bounding sphere's for
        // long or flat props (columns, terrain tiles).
        let distance = (view.origin.clamp(b.min, b.max) - view.origin).length().max(view.near);
        let previous = r.lod_previous[pi];
        let k = if options.lod_tau == 0.0 {
            0
        } else if options.lod_hold && previous != u32::MAX {
            previous as usize
        } else {
            crate::lod::select(
                chain,
                p.scale as f32,
                distance as f32,
                view.focal as f32,
                options.lod_tau,
                (previous != u32::MAX).then_some(previous as usize),
            )
        };
        r.lod_previous[pi] = k as u32;
        stats.props_drawn += 1;
        stats.lod_level_sum += k as u64;
        let lv = &chain.levels[k];
        verts.clear();
        verts.extend(chain.positions.iter().map(|&v| place(v)));
        // The light in the prop's own frame (yaw undone), so normals need no transform.
        let l = DVec3::new(light.x * cos + light.y * sin, -light.x * sin + light.y * cos, light.z).as_vec3();
        lit.clear();
        if options.lod_tint {
            lit.resize(chain.positions.len(), (k.min(bands.len() - 1) as f32 + 0.5) / bands.len() as f32);
        } else {
            lit.extend(chain.normals.iter().map(|n| n.dot(l) * 0.5 + 0.5));
        }
        for t in lv.indices.chunks_exact(3) {
            stats.triangles_submitted += 1;
            let (a, b, c) = (verts[t[0] as usize], verts[t[1] as usize], verts[t[2] as usize]);
            let n = (b - a).cross(c - a);
            if n.dot(view.origin - a) <= 0.0 {
                continue;
            }
            let Some(plane) = crate::geom::Plane::from_point_normal(a, n) else { continue };
            let Some((ga, gb, gc)) = view.inverse_depth_gradient(&plane) else { continue };
            let [i0, i1, i2] = [t[0], t[1], t[2]].map(|i| f64::from(lit[i as usize]));
            sink.light = light_gradient(view, [a, b, c], n, [i0, i1, i2], (ga, gb, gc));
            let id = PROP_ID | pi as u32;
            let fs = FaceShade {
                a: ga as f32,
                b: gb as f32,
                c: gc as f32,
                ramp: &bands[0],
                id,
                paint: super::texture::Paint::Ramp,
            };
            let spans = r.raster.draw(view, [a, b, c].into_iter(), &fs, &mut sink);
            stats.spans += spans as u64;
            stats.triangles_drawn += u64::from(spans > 0);
        }
    }
    stats.pixels_written += sink.pixels;
    r.vertices = verts;
    r.light = lit;
}

/// The screen-space gradient of `light · w` over a triangle (`w` = inverse depth, whose gradient
/// is `wg`), so that the light at pixel centre `(xc, yc)` is `(ia·xc + ib·yc + ic) / w`:
/// light interpolated across the triangle in the world, perspective-correct. The light is affine
/// on the triangle's plane, `l(P) = l0 + g·(P − a)`; on the pixel's ray `P = eye + d/w` with
/// `d = forward + (xc − cx)/f · right − (yc − cy)/f · up`, so `l·w = (l0 + g·(eye − a))·w + g·d`,
/// affine in the pixel. No projected vertex is needed: triangles crossing the near plane work.
pub(crate) fn light_gradient(
    view: &View,
    [a, b, c]: [glam::DVec3; 3],
    n: glam::DVec3,
    l: [f64; 3],
    wg: (f64, f64, f64),
) -> [f32; 3] {
    let (e1, e2) = (b - a, c - a);
    let nn = n.length_squared();
    let g = (e2.cross(n) * (l[1] - l[0]) + n.cross(e1) * (l[2] - l[0])) / nn;
    let k = l[0] + g.dot(view.origin - a);
    let f = view.focal;
    let (gr, gu, gf) = (g.dot(view.right), g.dot(view.up), g.dot(view.forward));
    [
        (k * wg.0 + gr / f) as f32,
        (k * wg.1 - gu / f) as f32,
        (k * wg.2 + gf - gr * view.cx / f + gu * view.cy / f) as f32,
    ]
}
