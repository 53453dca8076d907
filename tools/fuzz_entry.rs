//! One entry per parser, for the fuzz targets (`fuzz/`, run with `cargo fuzz`) and for the suite,
//! which replays every committed corpus file through the same entry on each CI run. An entry feeds
//! raw bytes to a parser the way the tools do (text decoded as the loader decodes it) and ignores
//! the `Result`: a parser may refuse anything, but must never panic, hang or exhaust memory.

use std::path::Path;

/// The targets, by the name of their `fuzz/fuzz_targets/NAME.rs` and corpus folder.
pub const TARGETS: [&str; 8] = ["ron2d", "ron3d", "quake_map", "wad", "level", "obj", "walk_script", "camera_path"];

/// Feed `data` to target `name`'s parser. Unknown names are a programming error.
pub fn run(name: &str, data: &[u8]) {
    let path = Path::new("fuzz-input");
    let text = || std::str::from_utf8(data).ok().map(|t| t.strip_prefix('\u{feff}').unwrap_or(t));
    match name {
        // Both RON formats go through the one entry that picks the format by its first word, as
        // `mapc` does; the two targets differ in their seeds.
        "ron2d" | "ron3d" => {
            if let Some(t) = text() {
                let _ = sightline::source::parse_ron(t, path);
            }
        }
        "quake_map" => {
            let t: String = data.iter().map(|&b| b as char).collect();
            let _ = sightline::source::quake::parse(&t, path);
        }
        "wad" => {
            if let Ok(wad) = sightline::source::wad::Wad::from_bytes(data.to_vec(), path) {
                for m in wad.map_names() {
                    if let Ok(map) = wad.read_map(&m) {
                        let _ = sightline::source::wad::import::import(&wad, &map);
                    }
                }
            }
        }
        "level" => {
            let _ = sightline::level::io::from_bytes(data);
        }
        "obj" => {
            if let Some(t) = text() {
                let _ = sightline::lod::obj::parse(t, path);
            }
        }
        "walk_script" => {
            if let Some(t) = text() {
                let _ = crate::walk_script::WalkScript::parse(t, path);
            }
        }
        "camera_path" => {
            if let Some(t) = text() {
                let _ = sightline::render::cameras::CameraPath::parse(t);
            }
        }
        other => panic!("unknown fuzz target {other}"),
    }
}
