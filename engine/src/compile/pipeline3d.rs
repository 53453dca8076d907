//! The brush-map driver, one line per stage, as ericw-tools' `ProcessEntity` reads: the world's
//! brushes → BSP → portals → outside flood (leak check) → the rebuild from exposed sides → faces
//! → the level's arrays → T-junctions → collision → the brush models → textures → detail
//! geometry → entities.

use std::path::Path;

use super::{
    brushes, bsp3d, collision, detail, emit3d, entities, faces3d, models, outside, portals3d, skins3d, tjunc,
    CompileError, CompileOptions, CompileReport, LevelBuilder,
};
use crate::diag::{Location, Warning};
use crate::level::{BuildStats, Contents, Family, Level};
use crate::source::map3d::{BrushContents, Map3D};

pub(super) fn compile(
    map: &Map3D,
    file: &Path,
    options: &CompileOptions,
    warnings: &mut Vec<Warning>,
) -> Result<(Level, CompileReport), CompileError> {
    let mut report = CompileReport::default();
    let mut lb = LevelBuilder::new(map.name.clone(), Family::Quake);
    for (name, &c) in &map.colours {
        lb.set_material_colour(name, c);
    }
    let mut planes = brushes::PlaneSet::default();

    // The world is built without the brush models (see `models`), which follow it.
    let world = Map3D { brushes: map.brushes.iter().filter(|b| !b.model).cloned().collect(), ..map.clone() };
    let (mut brushes, _) = report.stage("brushes", || brushes::make_brushes(&world, &mut planes, &mut lb, warnings));
    if brushes.iter().all(|b| b.contents == BrushContents::Clip || b.contents.is_liquid()) {
        return Err(CompileError::NoSolidBrushes { file: file.to_path_buf() });
    }
    let (tree, _) = report.stage("bsp", || bsp3d::build_tree(&brushes, &planes));
    let (portals, first_portals) = report.stage("portals", || portals3d::make_portals(&tree, &planes));
    let (flood, _) = report.stage("outside", || outside::flood(&tree, &planes, &portals, &world));
    let outside = match flood {
        Ok(o) => o,
        Err(leak) if options.allow_leak => {
            warnings.push(leak_warning(file, &leak));
            report.leak_pointfile = Some(outside::pointfile(&leak));
            vec![false; tree.leaves.len()]
        }
        Err(leak) => return Err(leak_error(file, &leak)),
    };
    for i in outside::entities_in_solid(&tree, &planes, &world) {
        let e = &map.entities[i];
        warnings.push(crate::diag::Warning {
            location: e.location.clone(),
            message: format!("{} is inside a solid brush; it takes no part in the leak check", e.classname),
        });
    }
    report.first_build_leaves = tree.leaves.len();
    report.first_build_portals = first_portals.portals;

    // The second build: exposed sides only (see bsp3d's docs).
    let contents = final_contents(&tree, &outside);
    let exposed = faces3d::exposed_sides(&tree, &portals, &brushes, &contents);
    for b in &mut brushes {
        let id = b.original;
        for s in &mut b.sides {
            s.exposed = s.original && exposed.contains(&(id, s.plane));
        }
    }
    let (tree, tree_stats) = report.stage("rebuild bsp", || bsp3d::build_tree(&brushes, &planes));
    let (portals, _) = report.stage("rebuild portals", || portals3d::make_portals(&tree, &planes));
    let (flood, _) = report.stage("rebuild outside", || outside::flood(&tree, &planes, &portals, &world));
    let outside = if report.leak_pointfile.is_some() {
        vec![false; tree.leaves.len()]
    } else {
        flood.map_err(|leak| CompileError::Internal {
            file: file.to_path_buf(),
            message: format!(
                "the rebuilt tree leaks at ({:.0}, {:.0}, {:.0}) where the first did not",
                leak.opening.x, leak.opening.y, leak.opening.z
            ),
        })?
    };
    let contents = final_contents(&tree, &outside);

    let (faces, _) = report.stage("faces", || faces3d::make_faces(&tree, &portals, &brushes, &contents));
    report.stage("level", || emit3d::emit(&tree, &portals, faces, &contents, &planes, &mut lb));
    let tj = report.stage("tjunctions", || tjunc::fix_tjunctions(&mut lb));
    report.stage("collision", || collision::build_3d(&brushes, &planes, &tree, &mut lb));
    let model_stats = report.stage("models", || models::build(map, &mut planes, &mut lb, warnings));
    if model_stats.fence_faces > 0 {
        warnings.push(Warning {
            location: crate::diag::Location::file(file),
            message: format!(
                "{} brush-model face(s) with an alpha-masked (`{{`) texture not drawn: fence textures on brush faces are not supported yet",
                model_stats.fence_faces
            ),
        });
    }
    if model_stats.models == 0 {
        report.stages_ms.remove("models");
    }
    report.stage("textures", || skins3d::build(map, &mut lb));
    let lod = report.stage("lod", || detail::build(map, file, &mut lb.meshes, &mut lb.props))?;
    if lod.is_none() {
        report.stages_ms.remove("lod");
    }
    report.lod = lod;
    report.stage("entities", || entities::place(map, &mut lb));

    lb.build = BuildStats {
        source: file.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
        splits: tree_stats.brush_splits as u64,
        tree_nodes: tree_stats.nodes as u64,
        tree_leaves: tree_stats.leaves as u64,
        depth_max: tree_stats.depth_max as u64,
        depth_avg: tree_stats.depth_avg,
        tjunctions_fixed: tj.inserted as u64,
        ..BuildStats::default()
    };
    let level = lb.finish_checked(file)?;
    report.nodes = tree_stats.nodes;
    report.leaves = tree_stats.leaves;
    report.splits = tree_stats.brush_splits;
    report.depth_max = tree_stats.depth_max;
    report.depth_avg = tree_stats.depth_avg;
    report.brushes = level.brushes.len();
    report.fill_level_counts(&level);
    report.tjunctions_fixed = tj.inserted;
    Ok((level, report))
}

/// Each tree leaf's contents once the outside is filled.
fn final_contents(tree: &bsp3d::Tree, outside: &[bool]) -> Vec<Contents> {
    tree.leaves.iter().zip(outside).map(|(l, &o)| if o { Contents::Solid } else { l.contents }).collect()
}

fn leak_warning(file: &Path, leak: &outside::Leak) -> Warning {
    Warning {
        location: Location::file(file).element(format!("entity {}", leak.entity)),
        message: format!(
            "leak: {} at ({:.0}, {:.0}, {:.0}) reaches the void near ({:.0}, {:.0}, {:.0}); nothing is filled outside",
            leak.classname, leak.origin.x, leak.origin.y, leak.origin.z, leak.opening.x, leak.opening.y, leak.opening.z
        ),
    }
}

fn leak_error(file: &Path, leak: &outside::Leak) -> CompileError {
    CompileError::Leak(Box::new(super::LeakError {
        file: file.display().to_string(),
        entity: leak.entity,
        classname: leak.classname.clone(),
        origin: leak.origin,
        opening: leak.opening,
        pointfile: outside::pointfile(leak),
    }))
}
