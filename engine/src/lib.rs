//! sightline: a BSP/portal level compiler and software renderer.
//!
//! - [`source`]: map formats (native 2D RON maps), parsed and validated with locations.
//! - [`compile`]: the compiler stages (node builder, subsectors, extrusion, T-junctions).
//! - [`level`]: the compiled level and its file format.
//! - [`render`]: camera, rasterizer, visibility methods, the ray-cast reference.
//! - [`vis`]: the potentially-visible set (portal flood and portal flow), on any level.
//! - [`geom`]: planes, windings, the epsilon policy; also the world conventions
//!   (right-handed, Z up, map units, yaw 0 = +X counterclockwise).
//!
//! The engine has no window, command line or process exit: every failure is a typed error.

pub use glam;

pub mod collide;
pub mod compile;
pub mod diag;
pub mod geom;
pub mod level;
pub mod lod;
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
    #[error("image: {0}")]
    Image(String),
}

/// Load a level from a compiled `.lvl` file, or compile a map source (a RON map, or map `map`
/// of a WAD) in memory.
pub fn load_level(
    path: &Path,
    map: Option<&str>,
    options: &compile::CompileOptions,
) -> Result<(level::Level, Option<compile::CompileReport>), Error> {
    let is_level = std::fs::File::open(path)
        .and_then(|mut f| {
            use std::io::Read;
            let mut magic = [0u8; 4];
            f.read_exact(&mut magic).map(|()| &magic == level::io::MAGIC)
        })
        .unwrap_or(false);
    if is_level || path.extension().is_some_and(|e| e == "lvl") {
        return Ok((level::io::load(path)?, None));
    }
    let (source, warnings) = source::load_map_with(path, map, options.doors)?;
    let (level, report) = compile::compile(&source, path, options, warnings)?;
    Ok((level, Some(report)))
}
