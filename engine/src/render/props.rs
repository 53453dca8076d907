//! The props pass: mesh props, patches and terrain tiles, each at the LOD level
//! [`crate::lod::select`] picks, drawn triangle by triangle through the depth buffer with their
//! vertex light interpolated perspective-correctly.

use glam::DVec3;

use super::camera::View;
use super::frame::Frame;
use super::framebuffer::Framebuffer;
use super::options::PropShading;
use super::options::{FrameStats, RenderOptions, PROP_ID};
use super::raster::{FaceShade, RasterScratch, SpanSink};
use super::scene::PropLight;
use super::shade::RAMP_LEN;
use super::walk::ALL_PLANES;
use super::writers::{with_sink_flags, LitSink, PhongSink};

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
    // The bands: tinted by LOD level, lit by the grid, or lit by the fixed light.
    let bands = if options.lod_tint {
        scene.tint_ramps()
    } else if level.light_grid.is_some() {
        scene.lit_prop_ramps(options.overbright)
    } else {
        scene.prop_ramps()
    };
    let floor = if level.light_grid.is_some() { 0.0 } else { f32::NEG_INFINITY };
    // The writer is chosen once per frame: Phong has its own (the light per pixel); flat,
    // Gouraud and the LOD tint interpolate one light value.
    if options.prop_shading == PropShading::Phong && !options.lod_tint {
        let mut sink = PhongSink::<IDS, COUNT>::new(fb, bands, floor);
        each_triangle(frame, r, stats, bands, &mut sink, |sink, t| {
            let v = t.vertices.map(|i| (t.light.at(i as usize), t.normals[i as usize]));
            for j in 0..7 {
                let q = v.map(|(l, n)| {
                    f64::from(if j == 0 {
                        l[0]
                    } else if j < 4 {
                        n[j - 1]
                    } else {
                        l[j - 3]
                    })
                });
                sink.grads[j] = light_gradient(view, t.points, t.normal, q, t.wg);
            }
        });
        stats.pixels_written += sink.pixels;
    } else {
        let mut sink = LitSink::<IDS, COUNT>::new(fb, bands);
        let flat = options.prop_shading == PropShading::Flat && !options.lod_tint;
        each_triangle(frame, r, stats, bands, &mut sink, |sink, t| {
            let l = if flat {
                // The light of the triangle's own normal, from its vertices' mean light.
                let n = (t.normal / t.normal.length()).as_vec3();
                let (sin, cos) = (t.sin as f32, t.cos as f32);
                let n = glam::Vec3::new(n.x * cos + n.y * sin, -n.x * sin + n.y * cos, n.z);
                let v = t.vertices.map(|i| t.light.at(i as usize));
                let mean: [f32; 4] = std::array::from_fn(|j| (v[0][j] + v[1][j] + v[2][j]) / 3.0);
                [f64::from(vertex_light(mean, n, floor)); 3]
            } else {
                t.vertices.map(|i| f64::from(t.lit[i as usize]))
            };
            sink.light = light_gradient(view, t.points, t.normal, l, t.wg);
        });
        stats.pixels_written += sink.pixels;
    }
}

/// What a triangle's shading needs.
struct Tri<'a> {
    vertices: [u32; 3],
    points: [DVec3; 3],
    /// Unnormalised, in the world.
    normal: DVec3,
    /// The inverse-depth gradient.
    wg: (f64, f64, f64),
    light: &'a PropLight,
    normals: &'a [glam::Vec3],
    /// Per vertex light (Gouraud and the LOD tint; empty otherwise).
    lit: &'a [f32],
    /// The prop's yaw.
    sin: f64,
    cos: f64,
}

/// Every front-facing triangle of every prop in view, at the LOD level chosen for it, drawn
/// through `sink` after `shade` has set the sink up for it.
fn each_triangle<S: SpanSink>(
    frame: &Frame,
    r: &mut PropScratch,
    stats: &mut FrameStats,
    bands: &[[u32; RAMP_LEN]],
    sink: &mut S,
    mut shade: impl FnMut(&mut S, &Tri<'_>),
) {
    let (scene, view, options) = (frame.scene, frame.view, frame.options);
    let level = &scene.level;
    if r.lod_previous.len() != level.props.len() {
        r.lod_previous = vec![u32::MAX; level.props.len()];
    }
    let floor = if level.light_grid.is_some() { 0.0 } else { f32::NEG_INFINITY };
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
        let light = scene.prop_light(pi);
        lit.clear();
        if options.lod_tint {
            lit.resize(chain.positions.len(), (k.min(bands.len() - 1) as f32 + 0.5) / bands.len() as f32);
        } else if options.prop_shading == PropShading::Gouraud {
            lit.extend(chain.normals.iter().enumerate().map(|(i, n)| vertex_light(light.at(i), *n, floor)));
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
            let tri = Tri {
                vertices: [t[0], t[1], t[2]],
                points: [a, b, c],
                normal: n,
                wg: (ga, gb, gc),
                light,
                normals: &chain.normals,
                lit: &lit,
                sin,
                cos,
            };
            shade(sink, &tri);
            let fs = FaceShade {
                a: ga as f32,
                b: gb as f32,
                c: gc as f32,
                ramp: &bands[0],
                id: PROP_ID | pi as u32,
                paint: super::paint::Paint::Ramp,
            };
            let spans = r.raster.draw(view, [a, b, c].into_iter(), &fs, sink);
            stats.spans += spans as u64;
            stats.triangles_drawn += u64::from(spans > 0);
        }
    }
    r.vertices = verts;
    r.light = lit;
}

/// The light at a vertex of unit normal `n` receiving `[ambient, D]`: `ambient + max(floor, n·D)`.
#[inline]
fn vertex_light(l: [f32; 4], n: glam::Vec3, floor: f32) -> f32 {
    l[0] + n.dot(glam::Vec3::new(l[1], l[2], l[3])).max(floor)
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
