//! What the benchmarks share: where the shared Quake maps are.

use std::path::PathBuf;

/// The shared Quake maps: `--maps DIR`, `SIGHTLINE_QUAKE_MAPS`, or `shared/quake3d/maps` beside
/// one of the working folder's ancestors (the folder must hold their `SHA256SUMS`).
pub fn maps_dir(given: Option<PathBuf>) -> PathBuf {
    let candidates: Vec<PathBuf> = given
        .into_iter()
        .chain(std::env::var_os("SIGHTLINE_QUAKE_MAPS").map(PathBuf::from))
        .chain(std::env::current_dir().unwrap().ancestors().skip(1).take(3).map(|a| a.join("shared/quake3d/maps")))
        .collect();
    candidates
        .iter()
        .find(|d| d.join("SHA256SUMS").is_file())
        .cloned()
        .unwrap_or_else(|| panic!("no shared Quake maps in {candidates:?}: pass --maps DIR"))
}
