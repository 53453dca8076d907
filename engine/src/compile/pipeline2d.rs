//! The 2D driver: a floor plan becomes the common level. One line per stage.

use std::path::Path;

use super::{collision, extrude, nodes2d, subsectors, tjunc, CompileError, CompileOptions, CompileReport};
use crate::diag::{Location, Warning};
use crate::level::{BuildStats, Level};
use crate::source::Map2D;

/// Node builder → subsectors → extrusion to prism cells → T-junctions → collision brushes.
pub(super) fn compile(
    map: &Map2D,
    file: &Path,
    options: &CompileOptions,
    warnings: &mut Vec<Warning>,
) -> Result<(Level, CompileReport), CompileError> {
    let mut report = CompileReport::default();
    let mut tree = report.stage("nodes", || nodes2d::build_nodes(map, &options.nodes));
    let (polygons, sub) = report.stage("subsectors", || subsectors::build_subsectors(&mut tree));
    if sub.segs_lost > 0 {
        warnings.push(Warning {
            location: Location::file(file),
            message: format!(
                "{} seg(s) are not on their subsector's boundary (overlapping or crossing lines?)",
                sub.segs_lost
            ),
        });
    }
    let (mut lb, ext) =
        report.stage("extrude", || extrude::extrude(map, &tree, &polygons, options.clusters, file, warnings));
    let tj = report.stage("tjunctions", || tjunc::fix_tjunctions(&mut lb));
    let col = report.stage("collision", || collision::build_2d(&mut lb));

    let s = &tree.stats;
    let tjunctions_fixed = sub.tjunctions_fixed + tj.inserted;
    lb.build = BuildStats {
        source: file.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
        segs: s.segs as u64,
        splits: s.splits as u64,
        tree_nodes: s.nodes as u64,
        tree_leaves: s.subsectors as u64,
        minisegs: sub.minisegs as u64,
        depth_max: s.depth_max as u64,
        depth_avg: s.depth_avg,
        tjunctions_fixed: tjunctions_fixed as u64,
    };
    let level = lb.finish_checked(file)?;

    report.nodes = s.nodes;
    report.leaves = s.subsectors;
    report.segs = s.segs;
    report.splits = s.splits;
    report.depth_max = s.depth_max;
    report.depth_avg = s.depth_avg;
    report.minisegs = sub.minisegs;
    report.fill_level_counts(&level);
    report.brushes = col.brushes;
    report.tjunctions_fixed = tjunctions_fixed;
    report.segs_lost = sub.segs_lost;
    report.unmatched_edges = ext.unmatched_edges;
    report.degenerate_subsectors = sub.degenerate;
    Ok((level, report))
}
