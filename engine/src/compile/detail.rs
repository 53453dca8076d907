//! Stage `lod`: detail geometry with LOD chains — mesh props (`prop` entities), terrain tiles
//! (`terrain` entities) and Bézier patches. None of it splits the BSP; each object is a
//! [`Prop`] with its chain (see `engine::lod` and docs/lod.md). Bad entities stop the compile
//! naming the entity's line.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use super::CompileError;
use crate::level::Prop;
use crate::lod::LodChain;
use crate::source::map3d::{Entity, Map3D};

/// Deviation samples a scene's patches share (the most one patch gets, the least).
const PATCH_SAMPLE_BUDGET: usize = 400_000;
const PATCH_SAMPLES_MAX: usize = 8_000;
const PATCH_SAMPLES_MIN: usize = 500;

/// The most terrain tiles (one chain each) and terrain vertices (at full detail) a scene may
/// generate: a 2048-quad heightmap in tiles of 32 is 4,096 tiles and 4.3 million vertices.
pub const MAX_TERRAIN_TILES: usize = 16_384;
pub const MAX_TERRAIN_VERTICES: usize = 8_000_000;

/// What the LOD stage built (`mapc build --json` key `lod`).
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct LodStats {
    /// Placed objects: mesh props, patches and terrain tiles.
    pub props: usize,
    pub mesh_props: usize,
    pub patches: usize,
    pub terrain_tiles: usize,
    /// Chains built (one per distinct model, per patch, per tile) and their levels.
    pub chains: usize,
    pub levels: usize,
    /// Triangles of every placed object at full detail, and at each one's coarsest level.
    pub triangles_full: usize,
    pub triangles_coarsest: usize,
    /// Bytes of the PROP section's chains (positions, normals, levels).
    pub bytes: usize,
}

/// Build the chains and place the objects of `map`; `None` when it has no detail geometry.
pub fn build(
    map: &Map3D,
    file: &Path,
    meshes: &mut Vec<LodChain>,
    props: &mut Vec<Prop>,
) -> Result<Option<LodStats>, CompileError> {
    let dir = file.parent().unwrap_or(Path::new("."));
    // Props: `prop` entities with a `model` (an OBJ file next to the map, or `gen:NAME` for a
    // generated mesh) get their LOD chain built here, once per model.
    let mut chains: BTreeMap<String, u32> = BTreeMap::new();
    for (ei, e) in map.entities.iter().enumerate().filter(|(_, e)| e.classname == "prop") {
        let fail = |message: String| entity_error(file, e, ei, message);
        let Some(o) = e.origin else { return Err(fail("no origin".into())) };
        let model = e.keys.get("model").ok_or_else(|| fail("no \"model\" key".into()))?;
        let scale = number_key(e, "scale", 1.0, |s| s > 0.0 && s < 1e4, "a positive number").map_err(fail)?;
        let mesh = match chains.get(model) {
            Some(&m) => m,
            None => {
                let mesh = match crate::lod::assets::by_name(model) {
                    Some(m) => m,
                    None => crate::lod::obj::load(&dir.join(model)).map_err(|e| fail(e.to_string()))?,
                };
                meshes.push(crate::lod::build_chain(&mesh, &crate::lod::ChainOptions::default()));
                let id = (meshes.len() - 1) as u32;
                chains.insert(model.clone(), id);
                id
            }
        };
        props.push(Prop::new(mesh, o, scale, e.angle));
    }
    let mesh_props = props.len();
    // Terrain: `terrain` entities (a heightmap, `gen:hills` or a greyscale PNG next to the map)
    // become one prop per tile, each with its own chain and skirts (lod::terrain).
    for (ei, e) in map.entities.iter().enumerate().filter(|(_, e)| e.classname == "terrain") {
        let fail = |message: String| entity_error(file, e, ei, message);
        let Some(o) = e.origin else { return Err(fail("no origin".into())) };
        let in_range = |key: &str, default: f64, lo: f64, hi: f64| {
            number_key(e, key, default, |s| s >= lo && s <= hi, &format!("a number in {lo}..{hi}")).map_err(fail)
        };
        let size = in_range("size", 2048.0, 1.0, 1e6)? as f32;
        let height = in_range("height", 256.0, 0.0, 1e6)? as f32;
        let tile = in_range("tile", 32.0, 2.0, 1024.0)? as usize;
        let base = match e.keys.get("base") {
            None => None,
            Some(_) => Some(in_range("base", 0.0, -1e6, 1e6)? as f32),
        };
        let name = e.keys.get("heightmap").ok_or_else(|| fail("no \"heightmap\" key".into()))?;
        let hf = if let Some(n) = name.strip_prefix("gen:hills") {
            let n: usize = if n.is_empty() {
                256
            } else {
                n.trim_start_matches(':').parse().map_err(|_| fail(format!("bad generated heightmap {name:?}")))?
            };
            if !(2..=crate::lod::terrain::MAX_QUADS).contains(&n) {
                return Err(fail(format!(
                    "generated heightmap of {n} quads: 2 to {} a side",
                    crate::lod::terrain::MAX_QUADS
                )));
            }
            crate::lod::terrain::Heightfield::hills(n, size, height)
        } else {
            crate::lod::terrain::Heightfield::from_png(&dir.join(name), size, height).map_err(fail)?
        };
        // Budget what the entity makes before making it: tiles, and the vertices of every level
        // of every tile (a tile of `t` quads: (t+1)² at full detail, a third more over its
        // coarser levels, and its skirts).
        let quads = hf.n;
        let tiles = quads.div_ceil(tile).pow(2);
        let vertices = tiles * (4 * (tile + 1).pow(2) / 3 + 4 * (tile + 1));
        if tiles > MAX_TERRAIN_TILES || vertices > MAX_TERRAIN_VERTICES {
            return Err(fail(format!(
                "{quads}x{quads} quads in tiles of {tile} make {tiles} tiles and about {vertices} vertices; a scene may have at most {MAX_TERRAIN_TILES} tiles and {MAX_TERRAIN_VERTICES} vertices (use a larger \"tile\" or a smaller heightmap)"
            )));
        }
        for chain in crate::lod::terrain::tiles(&hf, tile, base).map_err(fail)? {
            meshes.push(chain);
            props.push(Prop::new((meshes.len() - 1) as u32, o, 1.0, 0.0));
        }
    }
    // Patches: a chain of tessellations per distinct shape (patches that are translations of one
    // another share it), placed at each patch's lowest control point corner; the chains are built
    // in parallel, in order.
    let mut shapes: BTreeMap<Vec<u64>, u32> = BTreeMap::new();
    let mut distinct: Vec<usize> = Vec::new();
    let mut shape_of = Vec::with_capacity(map.patches.len());
    for (k, p) in map.patches.iter().enumerate() {
        let grid = crate::lod::patch::Grid { width: p.width, height: p.height, points: &p.points };
        let o = grid.origin();
        let mut key = vec![p.width as u64, p.height as u64];
        key.extend(p.points.iter().flat_map(|&q| (q - o).to_array()).map(f64::to_bits));
        let next = distinct.len() as u32;
        let id = *shapes.entry(key).or_insert(next);
        if id == next {
            distinct.push(k);
        }
        shape_of.push(id);
    }
    // Deviations are sampled (with a margin for the spacing, so fewer samples only store a
    // larger, still safe, bound): a scene shares one sample budget among its distinct patches.
    let samples = (PATCH_SAMPLE_BUDGET / distinct.len().max(1)).clamp(PATCH_SAMPLES_MIN, PATCH_SAMPLES_MAX);
    let chains: Vec<LodChain> = {
        use rayon::prelude::*;
        distinct
            .par_iter()
            .map(|&k| {
                let p = &map.patches[k];
                crate::lod::patch::chain(
                    &crate::lod::patch::Grid { width: p.width, height: p.height, points: &p.points },
                    samples,
                )
            })
            .collect()
    };
    let first_chain = meshes.len() as u32;
    meshes.extend(chains);
    for (p, &id) in map.patches.iter().zip(&shape_of) {
        let grid = crate::lod::patch::Grid { width: p.width, height: p.height, points: &p.points };
        props.push(Prop::new(first_chain + id, grid.origin(), 1.0, 0.0));
    }
    if props.is_empty() {
        return Ok(None);
    }
    let chain_of = |p: &Prop| &meshes[p.mesh as usize];
    Ok(Some(LodStats {
        props: props.len(),
        mesh_props,
        patches: map.patches.len(),
        terrain_tiles: props.len() - mesh_props - map.patches.len(),
        chains: meshes.len(),
        levels: meshes.iter().map(|m| m.levels.len()).sum(),
        triangles_full: props.iter().map(|p| chain_of(p).levels[0].triangles()).sum(),
        triangles_coarsest: props.iter().map(|p| chain_of(p).levels.last().map_or(0, |l| l.triangles())).sum(),
        bytes: meshes
            .iter()
            .map(|m| {
                let index = if m.positions.len() <= 65_536 { 2 } else { 4 };
                m.positions.len() * 24 + m.levels.iter().map(|l| 12 + l.indices.len() * index).sum::<usize>()
            })
            .sum(),
    }))
}

/// An entity key read as a number `ok` accepts, or `default` when the key is absent; else
/// "`key` "value" is not `what`".
fn number_key(e: &Entity, key: &str, default: f64, ok: impl Fn(f64) -> bool, what: &str) -> Result<f64, String> {
    match e.keys.get(key) {
        None => Ok(default),
        Some(v) => {
            v.parse().ok().filter(|s: &f64| s.is_finite() && ok(*s)).ok_or_else(|| format!("{key} {v:?} is not {what}"))
        }
    }
}

/// The error of entity `index` (`e.classname` in brackets), at its line and element when the
/// reader knew them, else the file and the entity's index.
fn entity_error(file: &Path, e: &Entity, index: usize, message: String) -> CompileError {
    let location = if e.location.line_col.is_some() {
        e.location.clone()
    } else {
        crate::diag::Location::file(file).element(format!("entity {index}"))
    };
    CompileError::Entity { location: Box::new(location), classname: e.classname.clone(), message }
}
