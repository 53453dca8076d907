//! Bad input: every file of the malformed corpus gives a non-zero exit, a message with its
//! location, no panic and no output; a compiled level cut or corrupted anywhere fails to load
//! with a typed error.

use std::path::Path;

use super::helpers::{compile, root, run, scratch};

/// (file under tests/malformed, a fragment the message must contain).
const CORPUS: &[(&str, &str)] = &[
    ("syntax.ron", "syntax.ron:4:23: syntax error"),
    ("unknown-version.ron", "unknown-version.ron:2:5: version: unsupported format version 7"),
    ("dangling-vertex.ron", "dangling-vertex.ron:9:9: lines[2]: vertex index 9 does not exist"),
    ("dangling-sector.ron", "dangling-sector.ron:8:9: lines[1]: front side names sector 3"),
    ("zero-length.ron", "zero-length.ron:10:9: lines[3]: zero-length line"),
    ("same-sector-same-facing.ron", "same-sector-same-facing.ron:11:9: lines[4]: two-sided line has sector 0 on both sides, but both sides face the same way"),
    ("not-closed.ron", "not-closed.ron:5:15: sectors[0]: sector does not close at vertex 2"),
    ("no-player-start.ron", "no-player-start.ron:12:5: things: the map has no player start"),
    ("player-outside.ron", "player-outside.ron:12:14: things[0]: the player start (400, 128) is outside"),
    ("floor-above-ceiling.ron", "floor-above-ceiling.ron:5:15: sectors[0]: floor height 200 is above ceiling"),
    ("absurd-coordinate.ron", "absurd-coordinate.ron:4:34: vertices[2]: coordinate 1000000000000 is not a finite number"),
    ("unknown-field.ron", "unknown-field.ron:5:16: syntax error: Unexpected field named `florr`"),
    ("wrong-format.ron", "wrong-format.ron:1:1: unknown map format"),
    ("side-faces-away.ron", "side-faces-away.ron:7:9: lines[0]: the front side faces away from its sector 0"),
    ("not-text.ron", "not-text.ron: syntax error: not UTF-8"),
];

const LEVELS: &[(&str, &str)] = &[
    ("truncated.lvl", "truncated.lvl: truncated: section FACE"),
    ("corrupted.lvl", "corrupted.lvl: corrupted: checksum"),
    ("bad-magic.lvl", "bad-magic.lvl: not a sightline level"),
    ("future-version.lvl", "future-version.lvl: unsupported level version 99"),
];

fn assert_clean_failure(what: &str, out: &std::process::Output, fragment: &str, outputs: &[&Path]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{what}: expected exit 1, got {:?}; stderr: {err}", out.status);
    assert!(!err.contains("panicked"), "{what} panicked: {err}");
    assert!(err.contains(fragment), "{what}: message {err:?} lacks {fragment:?}");
    assert_eq!(err.trim().lines().count(), 1, "{what}: expected one line, got {err:?}");
    for o in outputs {
        assert!(!o.exists(), "{what}: left an output file {}", o.display());
    }
}

#[test]
fn malformed_maps_fail_with_their_location_and_write_nothing() {
    assert!(CORPUS.len() + LEVELS.len() >= 12);
    let dir = scratch("malformed-maps");
    for (file, fragment) in CORPUS {
        let input = root().join("tests/malformed").join(file);
        let output = dir.join("out.lvl");
        let out = run("mapc", &["build", input.to_str().unwrap(), "-o", output.to_str().unwrap()]);
        assert_clean_failure(&format!("mapc build {file}"), &out, fragment, &[&output]);
        let png = dir.join("out.png");
        let out = run("vischeck", &["render", input.to_str().unwrap(), "-o", png.to_str().unwrap()]);
        assert_clean_failure(&format!("vischeck render {file}"), &out, fragment, &[&png]);
    }
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0, "temporary files left behind");
}

#[test]
fn malformed_levels_fail_with_a_typed_error_and_write_nothing() {
    let dir = scratch("malformed-levels");
    for (file, fragment) in LEVELS {
        let input = root().join("tests/malformed").join(file);
        let out = run("mapc", &["info", input.to_str().unwrap()]);
        assert_clean_failure(&format!("mapc info {file}"), &out, fragment, &[]);
        let png = dir.join("out.png");
        let out = run("vischeck", &["render", input.to_str().unwrap(), "-o", png.to_str().unwrap()]);
        assert_clean_failure(&format!("vischeck render {file}"), &out, fragment, &[&png]);
    }
}

#[test]
fn every_truncation_and_every_byte_flip_of_a_level_is_refused_without_panic() {
    let (level, _) = compile(&root().join("maps/pillars.ron"));
    let bytes = sightline::level::io::to_bytes(&level);
    for len in 0..bytes.len() {
        assert!(sightline::level::io::from_bytes(&bytes[..len]).is_err(), "a level cut to {len} bytes loaded");
    }
    for i in 0..bytes.len() {
        let mut b = bytes.clone();
        b[i] ^= 0x41;
        assert!(sightline::level::io::from_bytes(&b).is_err(), "a level with byte {i} flipped loaded");
    }
}

#[test]
fn a_failed_build_keeps_an_existing_output_intact() {
    let dir = scratch("keep-output");
    let output = dir.join("room.lvl");
    let out = run("mapc", &["build", "maps/room.ron", "-o", output.to_str().unwrap()]);
    assert!(out.status.success());
    let before = std::fs::read(&output).unwrap();
    let bad = root().join("tests/malformed/not-closed.ron");
    let out = run("mapc", &["build", bad.to_str().unwrap(), "-o", output.to_str().unwrap()]);
    assert!(!out.status.success());
    assert_eq!(std::fs::read(&output).unwrap(), before, "the old output was damaged");
}
