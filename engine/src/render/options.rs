//! What a frame is asked for (method, culling, depth format, LOD) and what it reports.

use serde::Serialize;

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

/// How faces are coloured.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize)]
pub enum Shading {
    /// Textures and the level's light (Doom's `COLORMAP` light for WAD maps); faces without a
    /// texture in their material's colour.
    #[default]
    Textured,
    /// Every face one colour (its texture's average), dimmed with distance: the debug look.
    Flat,
    /// Baked light alone (each lightmapped face's luxels on mid grey); faces without a lightmap
    /// as `textured`.
    Lightmap,
    /// Textures at full brightness, no light at all.
    Fullbright,
}

impl Shading {
    pub const ALL: [Shading; 4] = [Shading::Textured, Shading::Flat, Shading::Lightmap, Shading::Fullbright];

    /// Is anything drawn from the level's textures and light (everything but `flat`)?
    #[must_use]
    pub fn textured(self) -> bool {
        self != Shading::Flat
    }

    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Shading::Textured => "textured",
            Shading::Flat => "flat",
            Shading::Lightmap => "lightmap",
            Shading::Fullbright => "fullbright",
        }
    }

    #[must_use]
    pub fn parse(s: &str) -> Option<Shading> {
        Shading::ALL.into_iter().find(|m| m.name() == s)
    }
}

/// How props, patches and terrain are shaded (the seeds' three): one light per triangle, light
/// computed at the vertices and interpolated (Gouraud), or normals interpolated and light
/// computed per pixel (Phong).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize)]
pub enum PropShading {
    Flat,
    #[default]
    Gouraud,
    Phong,
}

impl PropShading {
    pub const ALL: [PropShading; 3] = [PropShading::Flat, PropShading::Gouraud, PropShading::Phong];

    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            PropShading::Flat => "flat",
            PropShading::Gouraud => "gouraud",
            PropShading::Phong => "phong",
        }
    }

    #[must_use]
    pub fn parse(s: &str) -> Option<PropShading> {
        PropShading::ALL.into_iter().find(|m| m.name() == s)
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

/// A culling list named a stage that does not exist.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown culling stage {0:?} (frustum, backface, pvs, portals, all or none)")]
pub struct UnknownCullStage(pub String);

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
    pub fn parse(s: &str) -> Result<Cull, UnknownCullStage> {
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
                other => return Err(UnknownCullStage(other.to_string())),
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
    /// Textured and lit, or flat colours.
    pub shading: Shading,
    /// Leave monsters out of the objects pass (as a game started with `-nomonsters` would).
    pub no_monsters: bool,
    /// Draw things as sprites after the world (textured shading, levels that have sprites, and
    /// `objects` off).
    pub sprites: bool,
    /// Lightmaps may brighten a texture up to twice (Quake's overbright: luxel 255 is 2×); off,
    /// light above 128 shows the texture as drawn.
    pub overbright: bool,
    /// Lightmapped faces drawn from lit surfaces, light sampled at texel centres (Quake's
    /// surface cache, the default); off, the lightmap is sampled at every pixel's centre instead
    /// (slower: for measuring what the cache changes).
    pub surface_cache: bool,
    /// How props, patches and terrain are shaded.
    pub prop_shading: PropShading,
    /// Seconds of game time, for what moves with it (Quake's sky layers and liquids); 0 in
    /// still renders, so a still frame is a function of the view alone.
    pub time: f64,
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
            shading: Shading::Textured,
            no_monsters: false,
            sprites: true,
            overbright: true,
            surface_cache: true,
            prop_shading: PropShading::Gouraud,
            time: 0.0,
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
    /// Screen columns of textured faces drawn by columns (walls seen level: one `1/w`, texture
    /// column and light row per column, see `texture::ColumnCache`): front-to-back, the
    /// z-buffer (its `inverse-w` depth) and the painters.
    pub wall_columns: u64,
    /// Writes per covered pixel.
    pub overdraw: f64,
    /// Lit surfaces (lightmapped faces, see `surfcache`) built this frame, their texels, and
    /// the bytes the renderer's surface cache holds after it.
    pub surfaces_built: u64,
    pub surface_texels_built: u64,
    pub surface_cache_bytes: u64,
    pub camera_leaf: u32,
    pub time_ms: f64,
}

/// The id a prop writes (with its index in the low bits) when [`RenderOptions::prop_ids`] is on.
pub const PROP_ID: u32 = 0x8000_0000;

/// Light bands of the props' shading: few enough that a coarser level's slightly different
/// interpolated light seldom crosses a band, enough to show a mesh's shape.
pub const PROP_BANDS: usize = 32;

/// Light bands of props lit by the level's light grid, over light levels 0 to 256 (twice the
/// colour as drawn): each band as wide as one of [`PROP_BANDS`] over its range.
pub const LIT_PROP_BANDS: usize = 96;
