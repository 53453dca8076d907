//! The visibility methods, one file each. Every method is entered once per frame with the
//! leaves the frame admits already decided ([`super::visible`]); the tree methods share one
//! walk ([`super::walk`]), the rasterizers share the per-face steps ([`super::faces`]) and differ
//! in their order and span writer ([`super::writers`]).

pub(crate) mod bsp_painter;
pub(crate) mod front_to_back;
pub(crate) mod painter;
pub mod raycast;
pub(crate) mod zbuffer;

use super::raster::{Coverage, RasterScratch};
use crate::level::ChildRef;

/// Buffers the methods reuse between frames. One per renderer.
#[derive(Default)]
pub(crate) struct Scratch {
    pub raster: RasterScratch,
    pub coverage: Coverage,
    /// Front-to-back's wall columns (see `texture::ColumnCache`).
    pub columns: crate::render::texel::ColumnCache,
    /// The painter's sort list.
    pub sort: Vec<(f64, u32)>,
    /// The BSP walk's stack.
    pub walk: Vec<(ChildRef, u8)>,
}
