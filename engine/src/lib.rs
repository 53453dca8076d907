//! sightline: a BSP/portal level compiler and software renderer.
//!
//! The data flows one way (`docs/architecture.md` draws it):
//! - [`source`]: map formats — native RON maps (2D floor plans and 3D brush maps), Doom WADs,
//!   Quake `.map` files — parsed and validated, every error with its file, line and element.
//! - [`compile`]: the compiler's stages. 2D: node builder → subsectors → extrusion to prism
//!   cells. 3D: brushes → BSP → portals → outside flood (leak check) → faces. Both: T-junctions,
//!   collision brushes, LOD chains, then the PVS. Also the vanilla WAD export of our nodes.
//! - [`vis`]: the potentially-visible set (portal flood and portal flow) over any level, and
//!   the checks that hold it to rays.
//! - [`level`]: the compiled level (one format for 2D and 3D maps), its file format, the tree
//!   queries (point, box, ray) and seeded sampling every layer above uses.
//! - [`render`]: camera, visible-leaf decision, the five visibility methods over one BSP walk and
//!   one rasterizer, dynamic objects and LOD props.
//! - [`collide`]: swept-box traces through the level's brushes and player movement.
//! - [`lod`]: meshes, patches and terrain with their LOD chains and selection.
//! - [`geom`] (planes, windings, 2D lines and polygons, the epsilon policy and the world
//!   conventions: right-handed, Z up, map units, yaw 0 = +X counterclockwise), [`atomic`]
//!   (output files written whole or not at all), [`diag`], [`bits`], [`rng`], [`materials`]
//!   (what a material name means: sky, liquid, its colour; below both `source` and `compile`).
//!
//! The engine has no window, command line or process exit: every failure is a typed error.

pub use glam;

pub mod atomic;
pub mod bits;
pub mod bspfile;
pub mod collide;
pub mod compile;
pub mod diag;
pub mod geom;
pub mod input;
pub mod level;
pub mod lod;
pub mod materials;
pub mod render;
pub mod rng;
pub mod source;
pub mod vis;

use std::path::Path;

/// Any engine failure, for callers that do not care which stage failed.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Source(#[from] source::SourceError),
    #[error(transparent)]
    Compile(#[from] compile::CompileError),
    #[error(transparent)]
    Level(#[from] level::io::LoadError),
    #[error(transparent)]
    Bsp(#[from] bspfile::BspError),
    #[error(transparent)]
    Write(#[from] atomic::WriteError),
    #[error("image: {0}")]
    Image(String),
}

/// Load a level, the one way in: a compiled `.lvl` file, or a map source (a RON map, a `.map`,
/// or map `map` of a WAD) compiled in memory, telling `observer` what the compile reports
/// ([`compile::Quiet`] for nothing).
pub fn load_level(
    path: &Path,
    map: Option<&str>,
    import: &source::ImportOptions,
    options: &compile::CompileOptions,
    observer: &dyn compile::CompileObserver,
) -> Result<(level::Level, Option<compile::CompileReport>), Error> {
    let is_level = input::magic::<4>(path).is_some_and(|m| &m == level::io::MAGIC);
    if is_level || path.extension().is_some_and(|e| e == "lvl") {
        return Ok((level::io::load(path)?, None));
    }
    // A Quake BSP (by its first bytes or its name): read, not compiled.
    if bspfile::is_bsp(path) || path.extension().is_some_and(|e| e.eq_ignore_ascii_case("bsp")) {
        let bsp = bspfile::load(path)?;
        let level = compile::from_bsp::level_from_bsp_with(&bsp, path, &import.wad_paths)
            .map_err(|e| level::io::LoadError::InFile { path: path.to_path_buf(), error: Box::new(e) })?;
        return Ok((level, None));
    }
    let (source, warnings) = source::load(path, map, import)?;
    let (level, report) = compile::compile_with(&source, path, options, warnings, observer)?;
    Ok((level, Some(report)))
}
