//! mapc: the map compiler. `mapc build MAP` compiles a map source into a `.lvl`;
//! `mapc info LEVEL` prints a compiled level's statistics.

#[path = "../common.rs"]
mod common;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use serde_json::json;
use sightline::compile::{CompileOptions, NodeOptions};

#[derive(Parser)]
#[command(name = "mapc", version, about = "sightline map compiler: map source -> BSP/portal level (.lvl)")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Compile a map source (native .ron) into a level file.
    Build {
        input: PathBuf,
        /// Output file (default: INPUT with the extension .lvl).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Print the statistics as one JSON object on stdout.
        #[arg(long)]
        json: bool,
        /// Node builder: cost of one seg split.
        #[arg(long, default_value_t = NodeOptions::default().split_weight)]
        split_weight: f64,
        /// Node builder: cost of one seg of imbalance between the two sides.
        #[arg(long, default_value_t = NodeOptions::default().balance_weight)]
        balance_weight: f64,
        /// Node builder: candidate partitions tried per node on large seg sets.
        #[arg(long, default_value_t = NodeOptions::default().max_candidates)]
        candidates: usize,
    },
    /// Print the statistics of a compiled level.
    Info {
        level: PathBuf,
        #[arg(long)]
        json: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    common::run("mapc", || match cli.command {
        Command::Build { input, output, json, split_weight, balance_weight, candidates } => {
            let nodes =
                NodeOptions { split_weight, balance_weight, max_candidates: candidates, ..NodeOptions::default() };
            build(&input, output, json, &CompileOptions { nodes })
        }
        Command::Info { level, json } => info(&level, json),
    })
}

fn build(input: &Path, output: Option<PathBuf>, json: bool, options: &CompileOptions) -> Result<()> {
    let output = output.unwrap_or_else(|| input.with_extension("lvl"));
    let (source, warnings) = sightline::source::load_file(input)?;
    let (level, report) = sightline::compile::compile(&source, input, options, warnings)?;
    for w in &report.warning_list {
        eprintln!("{w}");
    }
    sightline::level::io::save(&level, &output).with_context(|| format!("writing {}", output.display()))?;
    if json {
        let mut v = serde_json::to_value(&report)?;
        v["input"] = json!(input.display().to_string());
        v["output"] = json!(output.display().to_string());
        v["warning_messages"] = json!(report.warning_list.iter().map(ToString::to_string).collect::<Vec<_>>());
        println!("{v}");
    } else {
        println!("{} -> {}", input.display(), output.display());
        println!(
            "  node builder  {:>8} nodes {:>8} leaves {:>8} segs {:>6} splits  depth max {} avg {:.2}",
            report.nodes, report.leaves, report.segs, report.splits, report.depth_max, report.depth_avg
        );
        println!(
            "  level         {:>8} nodes {:>8} leaves {:>8} faces {:>6} portals  {} vertices, {} T-junctions fixed",
            report.level_nodes,
            report.level_leaves,
            report.faces,
            report.portals,
            report.vertices,
            report.tjunctions_fixed
        );
        let stages: Vec<String> = report.stages_ms.iter().map(|(k, v)| format!("{k} {v:.1}")).collect();
        println!("  time          {:.1} ms ({})", report.time_ms, stages.join(", "));
        if report.warnings > 0 {
            println!("  {} warning(s)", report.warnings);
        }
    }
    Ok(())
}

fn info(path: &Path, json: bool) -> Result<()> {
    let t0 = std::time::Instant::now();
    let level = sightline::level::io::load(path)?;
    let time_ms = t0.elapsed().as_secs_f64() * 1e3;
    let b = &level.build;
    let (depth_max, depth_avg) = level.depth();
    let ps = level.player_start;
    let v = json!({
        "level": path.display().to_string(),
        "name": level.name,
        "source": b.source,
        "family": format!("{:?}", level.family),
        "nodes": b.nodes_2d,
        "leaves": b.subsectors,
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
        "bounds": [[level.bounds.min.x, level.bounds.min.y, level.bounds.min.z], [level.bounds.max.x, level.bounds.max.y, level.bounds.max.z]],
        "player_start": [ps.eye.x, ps.eye.y, ps.eye.z, ps.yaw],
        "time_ms": time_ms,
    });
    if json {
        println!("{v}");
    } else {
        println!("{} ({})", path.display(), level.name);
        for (k, val) in v.as_object().into_iter().flatten() {
            if k != "level" && k != "name" {
                println!("  {k:<16} {val}");
            }
        }
    }
    Ok(())
}
