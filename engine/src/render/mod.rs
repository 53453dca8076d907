//! The software renderer. "What is visible" (each method's traversal and its culling) stays
//! apart from "how pixels are written" ([`raster`]: clipping and scan conversion; `writers`:
//! the span writers and depth encodings), joined by the narrow [`raster::SpanSink`] interface.
//! The method, the culling switches and what the writers record are chosen once per frame; the
//! inner loops are monomorphised per choice, so no per-pixel branch looks at a mode.
//!
//! A frame ([`Renderer::render`], stage by stage as `../shared/DESIGN.md` draws it):
//! 1. the view and the camera's leaf;
//! 2. the leaves that may be drawn: PVS row and portal flood, decided once (`visible`);
//! 3. the method: the z-buffer and painter's over every face, the tree methods over one BSP walk
//!    (`walk`) in their order, the ray cast per pixel (`methods`), each face back-face and
//!    frustum tested, clipped, projected and scan-converted into the method's writer;
//! 4. the brush models (`models`), things as boxes (`objects`) and LOD props (`props`) through
//!    the depth buffer.
//!
//! Where things go: a new method is a file in `methods/` with a `render` entry and a line in
//! [`Renderer::render`]; a new way of writing pixels is a writer in `writers`; a new pass after
//! the world is a module beside `objects` and `props`.

pub mod camera;
pub mod cameras;
pub mod debug;
mod faces;
mod fixed;
mod frame;
pub mod framebuffer;
pub mod golden;
mod lit;
pub mod lod_path;
mod methods;
mod models;
mod objects;
mod options;
pub mod overlay;
mod paint;
mod portals;
mod props;
pub mod raster;
mod rows;
mod scene;
pub mod shade;
mod skin;
mod sky;
mod sprites;
mod surfcache;
mod texel;
mod visible;
mod walk;
mod writers;

use std::time::Instant;

pub use camera::{Camera, View};
pub use framebuffer::Framebuffer;
pub use methods::raycast;
pub use options::{
    Cull, DepthFormat, DepthRange, FrameStats, Method, PainterKey, PropShading, RenderOptions, Shading,
    UnknownCullStage, PROP_BANDS, PROP_ID,
};
pub use scene::Scene;

use frame::Frame;

/// Reusable per-frame buffers. One per thread that renders.
#[derive(Default)]
pub struct Renderer {
    methods: methods::Scratch,
    filter: visible::LeafFilter,
    props: props::PropScratch,
    /// The sky texture's column for each screen column, this frame (once a sky face asks).
    sky_cols: std::cell::OnceCell<Vec<i32>>,
    /// The sprites' drawing order, this frame.
    sprite_order: Vec<(f64, usize)>,
    /// A sprite's picture column per screen column.
    sprite_cols: Vec<usize>,
    /// A masked wall's columns, when seen level.
    masked_cols: Vec<sprites::MaskedColumn>,
    /// Lit surfaces of lightmapped faces, kept across frames (Quake's surface cache).
    surfaces: surfcache::SurfaceCache,
}

impl Renderer {
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// The LOD level each prop was drawn at in the last frame (`u32::MAX`: not drawn yet).
    #[must_use]
    pub fn lod_levels(&self) -> &[u32] {
        &self.props.lod_previous
    }

    /// Set the level each prop was "drawn at last frame": with [`RenderOptions::lod_hold`] the
    /// next frame draws exactly these (one switch at a time, for the popping measure).
    pub fn set_lod_levels(&mut self, levels: &[u32]) {
        self.props.lod_previous.clear();
        self.props.lod_previous.extend_from_slice(levels);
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
        // 1. The view and the camera's leaf.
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
        // 2. The leaves this frame may draw.
        self.filter.decide(&scene.level, &view, options, &mut stats);
        self.sky_cols = std::cell::OnceCell::new();
        let look = surfcache::SurfaceLook::of(options);
        if let Some(skin) = scene.skin().filter(|_| options.shading.textured()) {
            self.surfaces.begin(skin.id(), scene.level.faces.len(), look);
        }
        let frame = Frame {
            scene,
            view: &view,
            options,
            filter: &self.filter,
            sky_cols: &self.sky_cols,
            surfaces: &self.surfaces,
            look,
        };
        // 3. The world, by the chosen method.
        let scratch = &mut self.methods;
        match options.method {
            Method::ZBuffer => methods::zbuffer::render(&frame, scratch, fb, &mut stats),
            Method::FrontToBack => methods::front_to_back::render(&frame, scratch, fb, &mut stats),
            Method::Raycast => methods::raycast::render(&frame, fb, &mut stats),
            Method::Painter => methods::painter::render(&frame, scratch, fb, &mut stats),
            Method::BspPainter => methods::bsp_painter::render(&frame, scratch, fb, &mut stats),
        }
        // The brush models through the depth buffer (the ray cast met them itself).
        if options.method != Method::Raycast && !scene.level.models.is_empty() {
            models::draw(&frame, &mut self.props.raster, fb, &mut stats);
        }
        stats.world_ms = t0.elapsed().as_secs_f64() * 1e3;
        let cache = self.surfaces.stats();
        (stats.surfaces_built, stats.surface_texels_built, stats.surface_cache_bytes) =
            (cache.built, cache.texels_built, cache.bytes as u64);
        // 4. Dynamic objects and props through the depth buffer.
        let props = options.lod_tau >= 0.0 && !scene.level.props.is_empty();
        let sprites = options.sprites && options.shading.textured() && scene.skin().is_some();
        if options.objects || props || sprites {
            let t = Instant::now();
            if options.objects {
                objects::draw(&frame, &mut self.props.raster, fb, &mut stats);
            }
            if sprites {
                // Masked middle textures, and the things' sprites unless they are drawn as boxes.
                sprites::draw(
                    &frame,
                    &mut self.sprite_order,
                    &mut self.sprite_cols,
                    &mut self.masked_cols,
                    &mut self.props.raster,
                    fb,
                    &mut stats,
                );
            }
            if props {
                props::draw(&frame, &mut self.props, fb, &mut stats);
            }
            stats.objects_ms = t.elapsed().as_secs_f64() * 1e3;
        }
        stats.overdraw =
            if stats.pixels_covered == 0 { 0.0 } else { stats.pixels_written as f64 / stats.pixels_covered as f64 };
        stats.time_ms = t0.elapsed().as_secs_f64() * 1e3;
        stats
    }
}
