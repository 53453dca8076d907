//! The software renderer. "What is visible" (the traversal of each visibility method and its
//! culling) stays apart from "how pixels are written" ([`raster`]: clipping, scan conversion,
//! span writers), joined by the narrow [`raster::SpanSink`] interface. The method, the culling
//! switches and what the span writers record are chosen once per frame; the inner loops are
//! monomorphised per choice, so no per-pixel branch looks at a mode.
//!
//! A frame: set up the view → the method's traversal picks faces (back-face and frustum culling,
//! counted) → each face is clipped (near plane, guard band), projected and scan-converted → the
//! span writer resolves visibility (depth test, or coverage for front-to-back).

pub mod camera;
pub mod cameras;
pub mod debug;
pub mod framebuffer;
pub mod golden;
pub mod lod_path;
mod methods;
pub mod overlay;
mod portals;
pub mod raster;
pub mod raycast;
pub mod shade;

use std::time::Instant;

use serde::Serialize;

pub use camera::{Camera, View};
pub use framebuffer::Framebuffer;

use crate::geom::Aabb;
use crate::level::{FaceKind, Level, MaterialFlags};
use shade::{build_ramp, RAMP_LEN};

/// A visibility method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum Method {
    /// Any order, per-pixel depth test.
    ZBuffer,
    /// BSP front-to-back with a coverage buffer: each pixel written once.
    FrontToBack,
    /// One ray per pixel centre through the BSP, in object precision: the reference.
    Raycast,
    /// Depth sort of the faces without the BSP (key: [`PainterKey`]), drawn far to near,
    /// overwriting. Approximate: wrong where the key misorders faces (and on cycles).
    Painter,
    /// BSP back-to-front, overwriting: exact for static geometry, with overdraw.
    BspPainter,
}

impl Method {
    pub const ALL: [Method; 5] =
        [Method::ZBuffer, Method::FrontToBack, Method::Raycast, Method::Painter, Method::BspPainter];

    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Method::ZBuffer => "zbuffer",
            Method::FrontToBack => "front-to-back",
            Method::Raycast => "raycast",
            Method::Painter => "painter",
            Method::BspPainter => "bsp-painter",
        }
    }

    #[must_use]
    pub fn parse(s: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.name() == s)
    }
}

/// How the z-buffer stores depth. The default keeps the interpolated inverse depth `1/z` as
/// f32 (exact enough that the z-buffer matches the ray cast); the others store what hardware
/// depth buffers store, between a near and a far plane, to show where each runs out of
/// precision.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize)]
pub enum DepthFormat {
    /// `1/z` as f32 (larger nearer): no far plane, precision relative to distance.
    #[default]
    InverseW,
    /// Standard `z = f/(f−n)·(1 − n/z)` in [0, 1] as f32 (smaller nearer).
    F32,
    /// The same `z` as a 24-bit integer.
    D24,
    /// The same `z` as a 16-bit integer.
    D16,
    /// Reversed-Z f32: `1 − z`, computed directly as `n·f/(f−n)/z − n/(f−n)` (larger nearer).
    ReversedF32,
}

impl DepthFormat {
    pub const ALL: [DepthFormat; 5] =
        [DepthFormat::InverseW, DepthFormat::F32, DepthFormat::D24, DepthFormat::D16, DepthFormat::ReversedF32];

    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            DepthFormat::InverseW => "inv-w",
            DepthFormat::F32 => "f32",
            DepthFormat::D24 => "d24",
            DepthFormat::D16 => "d16",
            DepthFormat::ReversedF32 => "rev-f32",
        }
    }

    #[must_use]
    pub fn parse(s: &str) -> Option<DepthFormat> {
        DepthFormat::ALL.into_iter().find(|k| k.name() == s)
    }
}

/// The near and far planes of the depth formats: given, or fitted to the level and the view
/// (near = the clip distance, far = the farthest corner of the level's bounds along the view
/// axis: no more range than the scene needs, so no precision is spent beyond it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub enum DepthRange {
    #[default]
    Fitted,
    Given {
        near: f64,
        far: f64,
    },
}

/// The depth a painter's sort orders faces by (view-space distance along the view axis).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize)]
pub enum PainterKey {
    /// The face's farthest vertex (the classic choice: far faces first).
    #[default]
    Farthest,
    /// The mean of its vertices.
    Centroid,
    /// Its nearest vertex.
    Nearest,
}

impl PainterKey {
    pub const ALL: [PainterKey; 3] = [PainterKey::Farthest, PainterKey::Centroid, PainterKey::Nearest];

    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            PainterKey::Farthest => "far",
            PainterKey::Centroid => "centroid",
            PainterKey::Nearest => "near",
        }
    }

    #[must_use]
    pub fn parse(s: &str) -> Option<PainterKey> {
        PainterKey::ALL.into_iter().find(|k| k.name() == s)
    }
}

/// Culling switches.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub struct Cull {
    pub frustum: bool,
    pub backface: bool,
    /// Skip leaves whose cluster is not in the PVS of the camera's cluster (when the level has
    /// a PVS and the camera is in an open leaf).
    pub pvs: bool,
    /// Portal culling: flood from the camera's leaf through the portals, narrowing a screen
    /// rectangle at each; leaves not reached are skipped. Needs no precomputed PVS.
    pub portals: bool,
}

impl Default for Cull {
    fn default() -> Self {
        Self { frustum: true, backface: true, pvs: true, portals: false }
    }
}

impl Cull {
    pub const NONE: Cull = Cull { frustum: false, backface: false, pvs: false, portals: false };
    pub const ALL: Cull = Cull { frustum: true, backface: true, pvs: true, portals: true };
    /// Faces are one-sided: the reference for the culling stages keeps back-face culling (it
    /// changes the image only at liquid surfaces, whose two back-to-back faces z-fight without it).
    pub const BACKFACE_ONLY: Cull = Cull { frustum: false, backface: true, pvs: false, portals: false };

    /// `frustum,backface,pvs,portals` (the stages on), or `none`.
    #[must_use]
    pub fn name(self) -> String {
        let v: Vec<&str> =
            [(self.frustum, "frustum"), (self.backface, "backface"), (self.pvs, "pvs"), (self.portals, "portals")]
                .into_iter()
                .filter_map(|(on, n)| on.then_some(n))
                .collect();
        if v.is_empty() {
            "none".into()
        } else {
            v.join(",")
        }
    }

    /// Parse a comma list of stages (`frustum`, `backface`, `pvs`, `portals`), `none` or `all`.
    pub fn parse(s: &str) -> Result<Cull, String> {
        let mut c = Cull::NONE;
        match s.trim() {
            "none" => return Ok(c),
            "all" => return Ok(Cull::ALL),
            _ => {}
        }
        for part in s.split(',') {
            match part.trim() {
                "frustum" => c.frustum = true,
                "backface" => c.backface = true,
                "pvs" => c.pvs = true,
                "portals" => c.portals = true,
                "" => {}
                other => {
                    return Err(format!(
                        "unknown culling stage {other:?} (frustum, backface, pvs, portals, all or none)"
                    ))
                }
            }
        }
        Ok(c)
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    pub method: Method,
    pub cull: Cull,
    /// Near clip distance (map units).
    pub near: f64,
    /// Record the visible face of each pixel in [`Framebuffer::ids`].
    pub write_ids: bool,
    /// Count writes per pixel in [`Framebuffer::writes`] (overdraw).
    pub count_writes: bool,
    /// The sort key of [`Method::Painter`].
    pub painter_key: PainterKey,
    /// The z-buffer's depth format and range.
    pub depth: DepthFormat,
    pub depth_range: DepthRange,
    /// Draw the level's things (Doom things, Quake point entities) as boxes, merged through the
    /// depth buffer after the world, whatever the world's method.
    pub objects: bool,
    /// Mesh props are drawn (through the depth buffer) at the coarsest LOD level whose
    /// projected deviation is at most this many pixels; 0 = always full detail. Negative: props
    /// off.
    pub lod_tau: f32,
    /// Tint props by their LOD level (level 0 red, 1 orange, 2 yellow, 3 green, 4 cyan, 5 blue,
    /// 6 violet, 7 and coarser magenta), to see the choice.
    pub lod_tint: bool,
    /// Props write [`PROP_ID`]` | prop index` into the ids where they are visible (with
    /// `write_ids`), so the coverage of props can be compared like the world's faces. Off by
    /// default: the ids then keep the world face under a prop, which the ray cast (world only)
    /// is compared against.
    pub prop_ids: bool,
    /// Keep every prop at the level it was drawn at last frame (no selection): with the frame
    /// before's levels, a frame shows what a level switch changes (the popping measure).
    pub lod_hold: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            method: Method::FrontToBack,
            cull: Cull::default(),
            near: 0.5,
            write_ids: true,
            count_writes: false,
            painter_key: PainterKey::Farthest,
            depth: DepthFormat::InverseW,
            depth_range: DepthRange::Fitted,
            objects: false,
            lod_tau: 1.0,
            lod_tint: false,
            lod_hold: false,
            prop_ids: false,
        }
    }
}

/// What one frame did.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct FrameStats {
    pub method: &'static str,
    pub width: usize,
    pub height: usize,
    pub nodes_visited: u64,
    pub nodes_culled_frustum: u64,
    /// Front-to-back: subtrees skipped because their screen rectangle was already covered.
    pub nodes_culled_occlusion: u64,
    pub faces_culled_occlusion: u64,
    pub leaves_visited: u64,
    pub faces_considered: u64,
    pub faces_culled_backface: u64,
    pub faces_culled_frustum: u64,
    /// Leaves (BSP methods) or faces (the others) skipped because the PVS rules them out.
    pub leaves_culled_pvs: u64,
    pub faces_culled_pvs: u64,
    /// Portal culling: portals tested, leaves reached, and what it ruled out.
    pub portals_tested: u64,
    pub leaves_reached_portals: u64,
    pub leaves_culled_portals: u64,
    pub faces_culled_portals: u64,
    /// Time per stage: the portal flood (inside the world pass), the world pass (set-up,
    /// traversal, culling and spans of the method), and the objects pass.
    pub portal_ms: f64,
    pub world_ms: f64,
    pub objects_ms: f64,
    /// Props: drawn, culled by the frustum, triangles of the chosen levels submitted and drawn
    /// (after back-face culling), and the sum of the chosen level numbers (mean = sum / drawn).
    pub props_drawn: u64,
    pub props_culled: u64,
    /// Props whose clusters are all outside the camera's PVS (with PVS culling on).
    pub props_culled_pvs: u64,
    pub triangles_submitted: u64,
    pub triangles_drawn: u64,
    pub lod_level_sum: u64,
    /// Dynamic objects (things) drawn and culled by the frustum.
    pub objects_drawn: u64,
    pub objects_culled: u64,
    /// The depth planes the z-buffer used (quantised formats only).
    pub depth_near: f64,
    pub depth_far: f64,
    pub faces_drawn: u64,
    pub spans: u64,
    pub pixels_written: u64,
    pub pixels_covered: u64,
    /// Writes per covered pixel.
    pub overdraw: f64,
    pub camera_leaf: u32,
    pub time_ms: f64,
}

/// The id a prop writes (with its index in the low bits) when [`RenderOptions::prop_ids`] is on.
pub const PROP_ID: u32 = 0x8000_0000;

/// Light bands of the props' shading: few enough that a coarser level's slightly different
/// interpolated light seldom crosses a band, enough to show a mesh's shape.
pub const PROP_BANDS: usize = 32;

/// A level prepared for rendering: the colour ramp of every face and face bounds.
pub struct Scene {
    pub level: Level,
    /// The colour ramp of each thing's box (by kind).
    thing_ramps: Vec<[u32; RAMP_LEN]>,
    /// Props: [`PROP_BANDS`] ramps of one stone colour, darker to brighter by how the surface
    /// turns to the light (the band is chosen per pixel from the interpolated vertex light).
    prop_ramps: Vec<[u32; RAMP_LEN]>,
    /// Props tinted by LOD level (`lod_tint`): level 0 red, then orange, yellow, green, cyan,
    /// blue, violet, and magenta for level 7 and coarser.
    tint_ramps: Vec<[u32; RAMP_LEN]>,
    /// Each prop's box in the world.
    prop_boxes: Vec<Aabb>,
    face_ramp: Vec<u32>,
    ramps: Vec<[u32; RAMP_LEN]>,
    face_bounds: Vec<Aabb>,
}

impl Scene {
    #[must_use]
    pub fn new(level: Level) -> Self {
        let mut ramps: Vec<[u32; RAMP_LEN]> = Vec::new();
        let mut ramp_ids: std::collections::HashMap<(u32, u8, u8), u32> = std::collections::HashMap::new();
        let mut face_ramp = Vec::with_capacity(level.faces.len());
        let mut face_bounds = Vec::with_capacity(level.faces.len());
        for f in &level.faces {
            let m = &level.materials[f.material as usize];
            let n = level.planes[f.plane as usize].normal;
            // Doom's "fake contrast": walls facing east-west a little darker, north-south brighter.
            let contrast = match f.kind {
                FaceKind::Floor | FaceKind::Ceiling => 1u8,
                _ if n.z.abs() > 0.7 => 1,
                _ if n.x.abs() > 0.95 => 0,
                _ if n.y.abs() > 0.95 => 2,
                _ => 1,
            };
            let sky = m.flags.has(MaterialFlags::SKY);
            let key = (f.material, if sky { 255 } else { f.light }, contrast);
            let id = *ramp_ids.entry(key).or_insert_with(|| {
                ramps.push(build_ramp(m.colour, f.light, [0.9, 1.0, 1.1][contrast as usize], sky));
                (ramps.len() - 1) as u32
            });
            face_ramp.push(id);
            face_bounds.push(Aabb::from_points(level.face_points(f)));
        }
        // Things: a colour per kind (monsters red, items yellow, decorations grey, lights white).
        let thing_ramps = level
            .things
            .iter()
            .map(|t| {
                let colour = match t.kind {
                    1 => [200, 60, 50],
                    2 => [220, 200, 60],
                    4 => [240, 240, 230],
                    _ => [150, 150, 160],
                };
                build_ramp(colour, 200, 1.0, false)
            })
            .collect();
        let prop_ramps = (0..PROP_BANDS)
            .map(|k| build_ramp([170, 160, 140], 220, 0.55 + 0.63 * k as f64 / (PROP_BANDS - 1) as f64, false))
            .collect();
        let tint_ramps = [
            [230, 60, 50],
            [240, 150, 40],
            [230, 220, 60],
            [80, 200, 80],
            [60, 200, 210],
            [70, 110, 230],
            [150, 80, 220],
            [220, 70, 200],
        ]
        .iter()
        .map(|&c| build_ramp(c, 230, 1.0, false))
        .collect();
        let prop_boxes = level.props.iter().map(|p| p.world_box(&level.meshes[p.mesh as usize])).collect();
        Self { level, thing_ramps, prop_ramps, tint_ramps, prop_boxes, face_ramp, ramps, face_bounds }
    }

    #[must_use]
    pub(crate) fn ramp(&self, face: usize) -> &[u32; RAMP_LEN] {
        &self.ramps[self.face_ramp[face] as usize]
    }

    #[must_use]
    pub(crate) fn prop_ramps(&self) -> &[[u32; RAMP_LEN]] {
        &self.prop_ramps
    }

    #[must_use]
    pub(crate) fn prop_box(&self, prop: usize) -> &Aabb {
        &self.prop_boxes[prop]
    }

    #[must_use]
    pub(crate) fn tint_ramps(&self) -> &[[u32; RAMP_LEN]] {
        &self.tint_ramps
    }

    #[must_use]
    pub(crate) fn thing_ramp(&self, thing: usize) -> &[u32; RAMP_LEN] {
        &self.thing_ramps[thing]
    }

    #[must_use]
    pub(crate) fn face_bounds(&self, face: usize) -> &Aabb {
        &self.face_bounds[face]
    }
}

/// Reusable per-frame buffers. One per thread that renders.
#[derive(Default)]
pub struct Renderer {
    raster: raster::RasterScratch,
    coverage: raster::Coverage,
    /// The painter's sort list, kept between frames.
    sort: Vec<(f64, u32)>,
    /// The camera cluster's decompressed PVS row.
    pvs_row: Vec<u8>,
    /// The LOD level each prop was drawn at last frame (for hysteresis; `u32::MAX` = none).
    pub lod_previous: Vec<u32>,
    /// Props' transformed vertices, reused.
    prop_vertices: Vec<glam::DVec3>,
    /// Props' vertex light, reused.
    prop_light: Vec<f32>,
    /// Portal culling: per-leaf screen rectangles and the flood's stack.
    portal_rects: Vec<[i32; 4]>,
    portal_stack: Vec<(u32, [i32; 4])>,
}

impl Renderer {
    /// The LOD level each prop was drawn at in the last frame (`u32::MAX`: not drawn yet).
    #[must_use]
    pub fn lod_levels(&self) -> &[u32] {
        &self.lod_previous
    }

    /// Set the level each prop was "drawn at last frame": with [`RenderOptions::lod_hold`] the
    /// next frame draws exactly these (one switch at a time, for the popping measure).
    pub fn set_lod_levels(&mut self, levels: &[u32]) {
        self.lod_previous.clear();
        self.lod_previous.extend_from_slice(levels);
    }

    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Render one frame into `fb` (resized to the view) and return its statistics.
    pub fn render(
        &mut self,
        scene: &Scene,
        camera: &Camera,
        options: &RenderOptions,
        fb: &mut Framebuffer,
    ) -> FrameStats {
        let t0 = Instant::now();
        let view = View::new(camera, fb.width, fb.height, options.near);
        if options.method == Method::FrontToBack {
            fb.clear_except_covered(options.write_ids, options.count_writes);
        } else {
            fb.clear(options.count_writes);
        }
        let mut stats = FrameStats {
            method: options.method.name(),
            width: fb.width,
            height: fb.height,
            camera_leaf: scene.level.point_leaf(camera.position),
            ..FrameStats::default()
        };
        match options.method {
            Method::ZBuffer => methods::zbuffer(self, scene, &view, options, fb, &mut stats),
            Method::FrontToBack => methods::front_to_back(self, scene, &view, options, fb, &mut stats),
            Method::Raycast => raycast::render(scene, &view, options, fb, &mut stats),
            Method::Painter => methods::painter(self, scene, &view, options, fb, &mut stats),
            Method::BspPainter => methods::bsp_painter(self, scene, &view, options, fb, &mut stats),
        }
        stats.world_ms = t0.elapsed().as_secs_f64() * 1e3;
        if options.objects || (options.lod_tau >= 0.0 && !scene.level.props.is_empty()) {
            let t = Instant::now();
            if options.objects {
                methods::objects(self, scene, &view, options, fb, &mut stats);
            }
            if options.lod_tau >= 0.0 {
                methods::props(self, scene, &view, options, fb, &mut stats);
            }
            stats.objects_ms = t.elapsed().as_secs_f64() * 1e3;
        }
        stats.overdraw =
            if stats.pixels_covered == 0 { 0.0 } else { stats.pixels_written as f64 / stats.pixels_covered as f64 };
        stats.time_ms = t0.elapsed().as_secs_f64() * 1e3;
        stats
    }
}
