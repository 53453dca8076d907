//! `mapc build WAD --all`: every map of a WAD, two at a time, written and reported in the
//! WAD's order.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use sightline::compile::{CompileOptions, CompileReport};
use sightline::source::{self, ImportOptions, Source};
use sightline_tools::progress::Progress;

use super::{write_compiled, Emit};

pub(super) fn build_all(
    input: &Path,
    output: Option<PathBuf>,
    emit: Emit,
    import: &ImportOptions,
    options: &CompileOptions,
) -> Result<()> {
    if !source::is_wad(input) {
        bail!("{}: --all needs a WAD file", input.display());
    }
    let wad = source::wad::Wad::open(input)?;
    let maps = wad.map_names();
    if maps.is_empty() {
        bail!("{}: the WAD has no maps", input.display());
    }
    let dir = output.unwrap_or_else(|| input.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let stem = input.file_stem().map_or_else(|| "map".into(), |s| s.to_string_lossy().into_owned());
    let t0 = std::time::Instant::now();
    // Two maps at a time (one with `-t 1`): a map's stages before and after vis run on one
    // thread, so a second map fills the other core; vis of both shares the pool. Results are
    // written and reported in the WAD's order, each map's warnings with it.
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
    let workers = options.threads.unwrap_or(cores).min(cores).clamp(1, 2).min(maps.len());
    let next = std::sync::atomic::AtomicUsize::new(0);
    let stop = std::sync::atomic::AtomicBool::new(false);
    let (tx, rx) = std::sync::mpsc::channel::<(usize, Result<Compiled>)>();
    std::thread::scope(|scope| -> Result<()> {
        for _ in 0..workers {
            let tx = tx.clone();
            let (wad, maps, next, stop) = (&wad, &maps, &next, &stop);
            scope.spawn(move || loop {
                use std::sync::atomic::Ordering::Relaxed;
                let k = next.fetch_add(1, Relaxed);
                if k >= maps.len() || stop.load(Relaxed) {
                    break;
                }
                let result = compile_map(input, wad, &maps[k], import, options, workers > 1);
                if tx.send((k, result)).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        let mut pending = std::collections::BTreeMap::new();
        let mut k = 0;
        for (i, result) in rx {
            pending.insert(i, result);
            while let Some(result) = pending.remove(&k) {
                let name = &maps[k];
                if emit.json {
                    eprintln!("[{}/{}] {name}", k + 1, maps.len());
                }
                let out = dir.join(format!("{stem}-{name}.lvl"));
                let written = result.and_then(|c| {
                    for w in &c.warnings {
                        eprintln!("{w}");
                    }
                    write_compiled(input, name, c.result, &out, emit)
                });
                if let Err(e) = written {
                    stop.store(true, std::sync::atomic::Ordering::Relaxed);
                    return Err(e.context(format!("map {name}")));
                }
                k += 1;
            }
        }
        Ok(())
    })?;
    if !emit.json {
        println!("{} maps in {:.1} s", maps.len(), t0.elapsed().as_secs_f64());
    }
    Ok(())
}

/// One map of `--all`, compiled on a worker: the result and the warnings to print with it.
struct Compiled {
    result: Result<(sightline::level::Level, CompileReport), sightline::compile::CompileError>,
    warnings: Vec<String>,
}

/// A worker's view of one map's compile: warnings kept for the report (maps finish out of
/// order), progress as plain lines naming the map when another map compiles beside it (two
/// bars would draw over each other).
struct MapObserver {
    progress: Progress,
    warnings: std::sync::Mutex<Vec<String>>,
}

impl sightline::compile::CompileObserver for MapObserver {
    fn progress(&self, _stage: &str, done: usize, total: usize) {
        self.progress.update(done, total);
    }

    fn warning(&self, warning: &sightline::diag::Warning) {
        if let Ok(mut w) = self.warnings.lock() {
            w.push(warning.to_string());
        }
    }
}

fn compile_map(
    input: &Path,
    wad: &source::wad::Wad,
    name: &str,
    import: &ImportOptions,
    options: &CompileOptions,
    beside_another: bool,
) -> Result<Compiled> {
    let dm = wad.read_map(name).with_context(|| format!("map {name}"))?;
    let (m, warnings) =
        source::wad::import::import_with(wad, &dm, import.doors).with_context(|| format!("map {name}"))?;
    let label = format!("vis {} {name}", options.vis.name());
    let progress = if beside_another { Progress::lines(&label) } else { Progress::new(&label) };
    let observer = MapObserver { progress, warnings: std::sync::Mutex::new(Vec::new()) };
    let result = sightline::compile::compile_with(&Source::Map2D(m), input, options, warnings, &observer);
    observer.progress.finish();
    Ok(Compiled { result, warnings: observer.warnings.into_inner().unwrap_or_default() })
}
