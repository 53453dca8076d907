//! `mapc info`: a compiled level's statistics, one key per line or as JSON (the keys are the
//! public interface scripts read).

use std::path::Path;

use anyhow::Result;
use serde_json::json;

/// What a level's surfaces hold: textures found, and the material names its faces use that
/// have no picture (sky and no-texture names aside).
struct TextureStats {
    textures: usize,
    bytes: usize,
    sprites: usize,
    textured_faces: usize,
    missing: Vec<String>,
}

fn texture_stats(level: &sightline::level::Level) -> TextureStats {
    use sightline::level::surfaces::TexInfo;
    use sightline::level::MaterialFlags;
    let Some(s) = &level.surfaces else {
        return TextureStats { textures: 0, bytes: 0, sprites: 0, textured_faces: 0, missing: Vec::new() };
    };
    let mut missing: std::collections::BTreeSet<String> = s.missing.iter().cloned().collect();
    let mut textured = 0;
    for (f, ti) in level.faces.iter().zip(&s.texinfo) {
        let m = &level.materials[f.material as usize];
        if ti.texture != TexInfo::NONE {
            textured += 1;
        } else if !m.flags.has(MaterialFlags::SKY) && m.name != "-" && !m.name.is_empty() {
            missing.insert(m.name.clone());
        }
    }
    TextureStats {
        textures: s.textures.len(),
        bytes: s.textures.iter().map(|t| t.pixels.len()).sum::<usize>()
            + s.sprites.iter().map(|t| 2 * t.pixels.len()).sum::<usize>(),
        sprites: s.sprites.len(),
        textured_faces: textured,
        missing: missing.into_iter().collect(),
    }
}

/// `mapc info LEVEL [--json]`.
pub(crate) fn info(path: &Path, json: bool) -> Result<()> {
    let t0 = std::time::Instant::now();
    let level = sightline::level::io::load(path)?;
    let load_ms = t0.elapsed().as_secs_f64() * 1e3;
    let b = &level.build;
    let (depth_max, depth_avg) = level.depth();
    let ps = level.player_start;
    let tex = texture_stats(&level);
    let v = json!({
        "level": path.display().to_string(),
        "name": level.name,
        "source": b.source,
        "family": format!("{:?}", level.family),
        "nodes": b.tree_nodes,
        "leaves": b.tree_leaves,
        "segs": b.segs,
        "splits": b.splits,
        "depth_max": b.depth_max,
        "depth_avg": b.depth_avg,
        "minisegs": b.minisegs,
        "level_nodes": level.nodes.len(),
        "level_leaves": level.leaves.len(),
        "level_depth_max": depth_max,
        "level_depth_avg": depth_avg,
        "open_leaves": level.open_leaves(),
        "faces": level.faces.len(),
        "portals": level.portals.len(),
        "vertices": level.vertices.len(),
        "materials": level.materials.len(),
        "things": level.things.len(),
        "entities": level.entities.len(),
        "entity_classes": sightline::level::entities::classes(&level.entities),
        "models": level.models.iter().map(|m| json!({
            "entity": m.entity,
            "classname": level.entities.get(m.entity as usize).map_or("", |e| e.classname.as_str()),
            "faces": m.face_count,
            "brushes": m.brush_count,
            "drawn": m.drawn,
            "solid": m.solid,
            "bounds": [[m.bounds.min.x, m.bounds.min.y, m.bounds.min.z], [m.bounds.max.x, m.bounds.max.y, m.bounds.max.z]],
            "origin": [m.origin.x, m.origin.y, m.origin.z],
        })).collect::<Vec<_>>(),
        "textures": tex.textures,
        "texture_bytes": tex.bytes,
        "sprites": tex.sprites,
        "textured_faces": tex.textured_faces,
        "textures_missing": tex.missing,
        "lightmap_texels": level.lightmaps.as_ref().map_or(0, sightline::level::lightmap::Lightmaps::luxels),
        "lightmap_bytes": level.lightmaps.as_ref().map_or(0, |l| l.data.len()),
        "lightmap_rgb": level.lightmaps.as_ref().is_some_and(|l| l.faces.iter().any(|f| f.rgb)),
        "light_grid_corners": level.light_grid.as_ref().map_or(0, sightline::level::lightgrid::LightGrid::corners),
        "light_grid_bytes": level.light_grid.as_ref().map_or(0, sightline::level::lightgrid::LightGrid::bytes),
        "bounds": [[level.bounds.min.x, level.bounds.min.y, level.bounds.min.z], [level.bounds.max.x, level.bounds.max.y, level.bounds.max.z]],
        "player_start": [ps.eye.x, ps.eye.y, ps.eye.z, ps.yaw],
        // How long loading and validating the file took (a level does not record its build
        // time: its bytes would then differ from run to run). `time_ms` is the same figure under
        // its first name, kept for scripts.
        "load_ms": load_ms,
        "time_ms": load_ms,
    });
    if json {
        println!("{v}");
    } else {
        println!("{} ({})", path.display(), level.name);
        for (k, val) in v.as_object().into_iter().flatten() {
            match (k.as_str(), val) {
                ("level" | "name" | "time_ms", _) => {}
                // One line per model (a Quake map has dozens).
                ("models", serde_json::Value::Array(models)) => {
                    println!("  {k:<16} {}", models.len());
                    for (i, m) in models.iter().enumerate() {
                        println!("    *{:<13} {m}", i + 1);
                    }
                }
                _ => println!("  {k:<16} {val}"),
            }
        }
    }
    Ok(())
}

/// `mapc info X.bsp [--json]`: a Quake BSP's lumps, each count against what BSP29, vanilla
/// Quake and BSP2 allow, and what its entities, visibility and lighting hold.
pub(crate) fn bsp_info(path: &Path, json: bool) -> Result<()> {
    use sightline::bspfile::{self, contents, LUMP_NAMES};
    let t0 = std::time::Instant::now();
    let bsp = bspfile::load(path)?;
    let load_ms = t0.elapsed().as_secs_f64() * 1e3;
    let entities = bspfile::parse_entities(&bsp.entities).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let limits = bspfile::limits();
    let counts = bsp.counts();
    let lumps: Vec<_> = (0..15)
        .map(|i| {
            json!({
                "lump": LUMP_NAMES[i],
                "count": counts[i],
                "bytes": bsp.lumps[i].length,
                "bsp29_limit": limits.bsp29[i],
                "vanilla_limit": limits.vanilla[i],
                "bsp2_limit": limits.bsp2[i],
            })
        })
        .collect();
    // Which limits the file passes, by name, so a mapper sees why a map needs BSP2.
    let over = |table: &[Option<u64>; 15]| -> Vec<&str> {
        (0..15).filter(|&i| table[i].is_some_and(|l| counts[i] as u64 > l)).map(|i| LUMP_NAMES[i]).collect()
    };
    let mut leaf_contents = std::collections::BTreeMap::<&str, usize>::new();
    for l in &bsp.leafs {
        *leaf_contents.entry(contents::name(l.contents).unwrap_or("?")).or_default() += 1;
    }
    // Visibility as ericw-tools' vis reports it: the average number of leaves each leaf's row
    // marks visible, over the world's leaves that have a row.
    let visleafs = bsp.models[0].visleafs as usize;
    let (mut rows, mut visible) = (0usize, 0usize);
    for leaf in 1..=visleafs.min(bsp.leafs.len().saturating_sub(1)) {
        if let Some(row) = bsp.pvs_row(leaf) {
            rows += 1;
            visible += row.iter().map(|b| b.count_ones() as usize).sum::<usize>();
        }
    }
    let lit = path.with_extension("lit");
    let textures_with_pixels = bsp.textures.iter().flatten().filter(|t| t.mips.is_some()).count();
    let mut classes = std::collections::BTreeMap::<&str, usize>::new();
    for e in &entities {
        *classes.entry(e.classname()).or_default() += 1;
    }
    let v = json!({
        "bsp": path.display().to_string(),
        "format": bsp.version.name(),
        "lumps": lumps,
        "over_bsp29": over(&limits.bsp29),
        "over_vanilla": over(&limits.vanilla),
        "over_bsp2": over(&limits.bsp2),
        "models": bsp.models.len(),
        "entities": entities.len(),
        "entity_classes": classes,
        "leaf_contents": leaf_contents,
        "visleafs": visleafs,
        "vis_rows": rows,
        "average_leafs_visible": if rows == 0 { 0.0 } else { visible as f64 / rows as f64 },
        "textures_with_pixels": textures_with_pixels,
        "lit_file": lit.is_file().then(|| lit.display().to_string()),
        "load_ms": load_ms,
    });
    if json {
        println!("{v}");
        return Ok(());
    }
    println!("{} ({})", path.display(), bsp.version.name());
    println!(
        "  {:<13} {:>10} {:>10} {:>12} {:>12} {:>12}",
        "lump", "count", "bytes", "bsp29 limit", "vanilla", "bsp2 limit"
    );
    let show = |l: Option<u64>| l.map_or_else(|| "-".to_string(), |l| l.to_string());
    for i in 0..15 {
        let mark = if limits.bsp29[i].is_some_and(|l| counts[i] as u64 > l) { "  over BSP29" } else { "" };
        println!(
            "  {:<13} {:>10} {:>10} {:>12} {:>12} {:>12}{mark}",
            LUMP_NAMES[i],
            counts[i],
            bsp.lumps[i].length,
            show(limits.bsp29[i]),
            show(limits.vanilla[i]),
            show(limits.bsp2[i])
        );
    }
    println!("  (entities, visibility, lighting: bytes; textures: directory entries)");
    for (k, val) in v.as_object().into_iter().flatten() {
        if !matches!(k.as_str(), "bsp" | "format" | "lumps") {
            println!("  {k:<22} {val}");
        }
    }
    Ok(())
}
