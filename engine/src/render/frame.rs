//! The frame: what every pass of one frame reads (the scene, the view, the options, the leaves
//! admitted, the per-frame sky columns and the surface cache). Its own module so that the
//! passes and the pixel functions can all read it without importing each other.

use super::camera::View;
use super::options::RenderOptions;
use super::scene::Scene;
use super::surfcache::{SurfaceCache, SurfaceLook};
use super::visible::LeafFilter;

/// What every pass of a frame reads: the scene, the view, the options and the leaves admitted.
pub(crate) struct Frame<'a> {
    pub scene: &'a Scene,
    pub view: &'a View,
    pub options: &'a RenderOptions,
    pub filter: &'a LeafFilter,
    /// The sky's texture column per screen column (empty: no sky), computed when a sky face
    /// is first painted this frame (a view that shows no sky computes none).
    pub sky_cols: &'a std::cell::OnceCell<Vec<i32>>,
    /// Lightmapped faces' lit surfaces, built as they are first drawn.
    pub surfaces: &'a SurfaceCache,
    /// The lit surfaces' look this frame (derived from the options once).
    pub look: SurfaceLook,
}
