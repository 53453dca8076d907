//! The hostile-input corpus (`tests/hostile/`) and the attacks on inputs and outputs that need no
//! file of their own: every reproducer of the hostile-input issue, replayed through the real
//! tools with a deadline (a hang or an explosion is a failure, not a slow test), and checked for
//! the outcome it must have.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use super::helpers::{bin, freedoom, root, run, scratch};

/// Reproducers took 20 s to over 10 minutes before their fixes; each must now end well inside this
/// (a deadline for hangs and blow-ups on a loaded CI machine, not a speed claim).
const DEADLINE: Duration = Duration::from_secs(60);

/// (file under tests/hostile, None = compiles, Some(fragment) = refused with this message).
const CORPUS: &[(&str, Option<&str>)] = &[
    ("tjunc-triangle.ron", None),
    ("tjunc-room-1e9.ron", None),
    ("tjunc-floor-1e9.ron", None),
    ("tjunc-diagonal-brush.ron", None),
    ("vis-concentric-30.ron", None),
    ("vis-concentric-60.ron", None),
    ("vis-star-1000.ron", None),
    ("lod-500-patches.ron", None),
    ("bom.ron", None),
    ("scaled-0.001.ron", None),
    ("angle-nan-3d.ron", Some("angle-nan-3d.ron:39:9: entities[0]: coordinate NaN is not a finite number")),
    (
        "terrain-2048-tile-2.ron",
        Some("1048576 tiles and about 25165824 vertices; a scene may have at most 16384 tiles"),
    ),
];

/// Run a tool, killing it at the deadline; the output, or a failure naming what hung.
fn run_bounded(name: &str, args: &[&str]) -> Output {
    let mut child = Command::new(bin(name))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot run {name}: {e}"));
    let t0 = Instant::now();
    loop {
        if child.try_wait().expect("wait").is_some() {
            return child.wait_with_output().expect("output");
        }
        if t0.elapsed() > DEADLINE {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{name} {args:?} did not finish within {DEADLINE:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A refusal: exit 1, one line naming the problem, no panic.
fn assert_refused(what: &str, out: &Output, fragment: &str) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(1), "{what}: expected exit 1, got {:?}; stderr: {err}", out.status);
    assert!(!err.contains("panicked"), "{what} panicked: {err}");
    assert!(err.contains(fragment), "{what}: message {err:?} lacks {fragment:?}");
}

#[test]
fn every_hostile_reproducer_ends_in_time_with_its_outcome() {
    let listed: Vec<&str> = CORPUS.iter().map(|(f, _)| *f).collect();
    let mut files: Vec<String> = std::fs::read_dir(root().join("tests/hostile"))
        .expect("tests/hostile")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    for f in &files {
        assert!(listed.contains(&f.as_str()), "tests/hostile/{f} is not in the corpus table: give it an outcome");
    }
    let dir = scratch("hostile-corpus");
    for (file, outcome) in CORPUS {
        let input = root().join("tests/hostile").join(file);
        let output = dir.join("out.lvl");
        let _ = std::fs::remove_file(&output);
        let out = run_bounded("mapc", &["build", input.to_str().unwrap(), "-o", output.to_str().unwrap()]);
        match outcome {
            None => {
                assert!(out.status.success(), "{file}: {}", stderr(&out));
                assert!(output.is_file(), "{file}: no level written");
            }
            Some(fragment) => {
                assert_refused(file, &out, fragment);
                assert!(!output.exists(), "{file}: a refused build wrote {}", output.display());
            }
        }
    }
}

#[test]
fn fifos_devices_and_directories_are_refused_as_inputs_without_blocking() {
    let dir = scratch("hostile-inputs");
    let fifo = dir.join("map.ron");
    let made = Command::new("mkfifo").arg(&fifo).status().expect("mkfifo");
    assert!(made.success());
    let fifo = fifo.to_str().unwrap();
    let out = dir.join("out.lvl");
    let o = out.to_str().unwrap();
    for (what, args, fragment) in [
        ("a FIFO map", vec!["build", fifo, "-o", o], "is a FIFO"),
        ("/dev/zero as a map", vec!["build", "/dev/zero", "-o", o], "is a character device"),
        ("a directory as a map", vec!["build", "/", "-o", o], "is a directory"),
    ] {
        assert_refused(what, &run_bounded("mapc", &args), fragment);
    }
    assert_refused("mapc info /dev/zero", &run_bounded("mapc", &["info", "/dev/zero"]), "is a character device");
    assert_refused("a FIFO level", &run_bounded("mapc", &["info", fifo]), "is a FIFO");
    assert_refused(
        "a FIFO walk script",
        &run_bounded("walk", &["--headless", "--frames", "1", "--script", fifo]),
        "is a FIFO",
    );
    assert!(!out.exists());
}

#[test]
fn numbers_that_are_not_numbers_are_refused_where_they_are_read() {
    let dir = scratch("hostile-numbers");
    let script = dir.join("turn.ron");
    std::fs::write(&script, "WalkScript(duration: 1.0, events: [(at: 0.5, do: Turn(yaw: NaN, pitch: 0.0))])").unwrap();
    let out = run_bounded("walk", &["--headless", "--script", script.to_str().unwrap()]);
    assert_refused("Turn(yaw: NaN)", &out, "events[0]: Turn(yaw: NaN");
    let path = dir.join("far.path.ron");
    std::fs::write(&path, "CameraPath(frames: [PathFrame(position: (1e9, 0, 0), yaw: 0, pitch: 0)])").unwrap();
    let room = root().join("maps/room.ron");
    let out = run_bounded("vischeck", &["compare", room.to_str().unwrap(), "--cameras", path.to_str().unwrap()]);
    assert_refused("a camera path at 10^9", &out, "frame 0: x 1000000000 is beyond");
    let out = run_bounded("walk", &["--headless", "--frames", "1", "--fps-cap", "NaN"]);
    assert_refused("--fps-cap NaN", &out, "--fps-cap NaN");
}

#[test]
fn an_output_in_a_missing_folder_is_refused_before_the_work_naming_the_folder() {
    let dir = scratch("hostile-nodir");
    let missing = dir.join("nodir");
    let lvl = missing.join("x.lvl");
    let png = missing.join("x.png");
    let hall = root().join("maps/hall.ron");
    let (hall, lvl, png) = (hall.to_str().unwrap(), lvl.to_str().unwrap(), png.to_str().unwrap());
    let folder = missing.to_str().unwrap();
    for (what, tool, args) in [
        ("mapc build -o nodir/x.lvl", "mapc", vec!["build", hall, "-o", lvl]),
        ("vischeck render -o nodir/x.png", "vischeck", vec!["render", hall, "-o", png]),
        ("walk --screenshot nodir/x.png", "walk", vec!["--headless", "--frames", "1", "--screenshot", png]),
    ] {
        let t0 = Instant::now();
        let out = run_bounded(tool, &args);
        assert_refused(what, &out, &format!("a folder that does not exist: {folder}"));
        // Before the work: no compile ran (no statistics printed).
        assert!(out.stdout.is_empty(), "{what}: printed {}", String::from_utf8_lossy(&out.stdout));
        assert!(t0.elapsed() < DEADLINE);
    }
    assert!(!missing.exists());
}

/// The bytes of a file, for "unchanged" checks.
fn bytes(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn an_output_that_is_an_input_or_a_foreign_file_is_refused_and_left_intact() {
    let dir = scratch("hostile-outputs");
    let room = dir.join("room.ron");
    std::fs::copy(root().join("maps/room.ron"), &room).unwrap();
    let source = bytes(&room);
    let r = room.to_str().unwrap();
    // The source named as its own output.
    assert_refused("build room.ron -o room.ron", &run("mapc", &["build", r, "-o", r]), "an input of this run");
    // A hard link is the same file under another name: identity, not names.
    let alias = dir.join("alias.lvl");
    std::fs::hard_link(&room, &alias).unwrap();
    let out = run("mapc", &["build", r, "-o", alias.to_str().unwrap(), "--force"]);
    assert_refused("build room.ron -o (a hard link to it) --force", &out, "an input of this run");
    // A RON map named .lvl, built without -o (its default output is itself).
    let x = dir.join("x.lvl");
    std::fs::copy(&room, &x).unwrap();
    let out = run("mapc", &["build", x.to_str().unwrap()]);
    assert_refused("build x.lvl (a RON map)", &out, "refusing to write over");
    assert_eq!(bytes(&x), source);
    // A level replaced by a PNG of itself.
    let lvl = dir.join("room.lvl");
    assert!(run("mapc", &["build", r, "-o", lvl.to_str().unwrap()]).status.success());
    let level = bytes(&lvl);
    let l = lvl.to_str().unwrap();
    assert_refused("render L.lvl -o L.lvl", &run("vischeck", &["render", l, "-o", l]), "refusing to write over");
    assert_eq!(bytes(&lvl), level);
    // A foreign file needs --force; our own kind does not.
    let notes = dir.join("notes.lvl");
    std::fs::write(&notes, "my notes").unwrap();
    let n = notes.to_str().unwrap();
    assert_refused("build -o notes (foreign)", &run("mapc", &["build", r, "-o", n]), "pass --force");
    assert_eq!(bytes(&notes), b"my notes");
    assert!(run("mapc", &["build", r, "-o", n, "--force"]).status.success());
    assert!(run("mapc", &["build", r, "-o", l]).status.success(), "rebuilding over our own level");
    assert_eq!(bytes(&room), source, "the source changed");
}

#[test]
fn symlinks_are_written_through_devices_in_place_and_stale_temporaries_removed() {
    let dir = scratch("hostile-links");
    let room = root().join("maps/room.ron");
    let r = room.to_str().unwrap();
    let real = dir.join("real.lvl");
    assert!(run("mapc", &["build", r, "-o", real.to_str().unwrap()]).status.success());
    let link = dir.join("link.lvl");
    std::os::unix::fs::symlink("real.lvl", &link).unwrap();
    std::fs::write(dir.join(".real.lvl.tmp4999999"), b"half a level").unwrap();
    assert!(run("mapc", &["build", r, "-o", link.to_str().unwrap()]).status.success());
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink(), "the link was replaced by a file");
    assert!(!dir.join(".real.lvl.tmp4999999").exists(), "a dead writer's temporary was left");
    let out = run("mapc", &["build", r, "-o", "/dev/null"]);
    assert!(out.status.success(), "{}", stderr(&out));
    use std::os::unix::fs::FileTypeExt;
    assert!(std::fs::metadata("/dev/null").unwrap().file_type().is_char_device(), "/dev/null was replaced");
    let names: Vec<PathBuf> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    assert_eq!(names.len(), 2, "{names:?}");
}

#[test]
fn a_closed_pipe_ends_the_tools_quietly() {
    let room = root().join("maps/room.ron");
    let out = Command::new("sh")
        .arg("-c")
        .arg(format!("'{}' build '{}' -o /dev/null --json | true", bin("mapc").display(), room.display()))
        .output()
        .expect("sh");
    let err = stderr(&out);
    assert!(!err.contains("panicked"), "mapc panicked on a closed pipe: {err}");
}

/// The offset and size of the first lump called `name` in a WAD.
fn lump(wad: &[u8], name: &str) -> (usize, usize) {
    let word = |o: usize| i32::from_le_bytes(wad[o..o + 4].try_into().unwrap()) as usize;
    let (count, dir) = (word(4), word(8));
    (0..count)
        .map(|i| dir + 16 * i)
        .find(|&e| wad[e + 8..e + 16].split(|&b| b == 0).next() == Some(name.as_bytes()))
        .map(|e| (word(e), word(e + 4)))
        .unwrap_or_else(|| panic!("no {name} lump"))
}

#[test]
fn wads_an_engine_would_refuse_are_refused_with_their_reason() {
    let dir = scratch("hostile-wads");
    let wad = dir.join("e1m1.wad");
    let w = wad.to_str().unwrap();
    let fd = freedoom("freedoom1");
    let out = run("mapc", &["export-wad", fd.to_str().unwrap(), "--map", "E1M1", "-o", w]);
    assert!(out.status.success(), "{}", stderr(&out));
    let original = bytes(&wad);
    // The WAD as its own output: same kind, so only identity can refuse it.
    let out = run("mapc", &["export-wad", w, "--map", "E1M1", "-o", w]);
    assert_refused("export-wad in.wad -o in.wad", &out, "an input of this run");
    assert_eq!(bytes(&wad), original);
    // numlumps = -1.
    let mut bad = original.clone();
    bad[4..8].copy_from_slice(&(-1i32).to_le_bytes());
    let b = dir.join("negative.wad");
    std::fs::write(&b, &bad).unwrap();
    let out = run("mapc", &["build", b.to_str().unwrap(), "--map", "E1M1", "-o", dir.join("n.lvl").to_str().unwrap()]);
    assert_refused("numlumps -1", &out, "numlumps -1");
    // Every player 1 start moved far outside the map.
    let mut moved = original.clone();
    let (things, size) = lump(&moved, "THINGS");
    for t in (things..things + size).step_by(10) {
        if u16::from_le_bytes([moved[t + 6], moved[t + 7]]) == 1 {
            moved[t..t + 4].copy_from_slice(&[0x00, 0x80, 0x00, 0x80]);
        }
    }
    let m = dir.join("outside.wad");
    std::fs::write(&m, &moved).unwrap();
    let out = run("mapc", &["build", m.to_str().unwrap(), "--map", "E1M1", "-o", dir.join("o.lvl").to_str().unwrap()]);
    assert_refused("a start outside every sector", &out, "is outside every sector");
}

#[test]
fn a_doom_map_with_two_player_starts_begins_at_the_last_as_doom_does() {
    // freedoom2 MAP20 has two player 1 starts; vanilla spawns the player at each in turn, so the
    // player is left at the last one (the first becomes a voodoo doll).
    let fd = freedoom("freedoom2");
    let wad = sightline::source::wad::Wad::open(&fd).unwrap();
    let raw = wad.read_map("MAP20").unwrap();
    let starts: Vec<(i16, i16)> = raw.things.iter().filter(|t| t.kind == 1).map(|t| (t.x, t.y)).collect();
    assert!(starts.len() >= 2, "MAP20 has {} player 1 starts", starts.len());
    let (source, warnings) = sightline::source::load(&fd, Some("MAP20"), &Default::default()).unwrap();
    let sightline::source::Source::Map2D(map) = source else { panic!("a WAD map is 2D") };
    let start = map.player_start().unwrap();
    let last = starts.last().unwrap();
    assert_eq!((start.x, start.y), (f64::from(last.0), f64::from(last.1)));
    assert!(warnings.iter().any(|w| w.message.contains("voodoo")), "no warning about the extra starts");
}

#[test]
fn a_pvs_check_that_tests_nothing_fails() {
    // A level whose leaf bounds are all infinite: no ray origin can be sampled in any open leaf,
    // so no ray enters a leaf. `vischeck pvs` once reported "0 misses" and exit 0 for it.
    let dir = scratch("pvs-nothing");
    let (mut level, _) =
        crate::helpers::compile_file(&root().join("maps/sectors.ron"), &sightline::compile::CompileOptions::default())
            .unwrap();
    let good = dir.join("good.lvl");
    sightline::level::io::save(&level, &good, Default::default()).unwrap();
    let out = run("vischeck", &["pvs", good.to_str().unwrap(), "--rays", "2000"]);
    assert!(out.status.success(), "the check fails on a good level: {}", stderr(&out));
    for leaf in &mut level.leaves {
        leaf.bounds = sightline::geom::Aabb {
            min: sightline::glam::DVec3::splat(f64::NEG_INFINITY),
            max: sightline::glam::DVec3::splat(f64::INFINITY),
        };
    }
    let check = sightline::vis::check::check_rays(&level, 2000, 1);
    assert_eq!(check.leaves_entered, 0, "rays were sampled in infinite leaves");
    let bad = dir.join("unbounded.lvl");
    sightline::level::io::save(&level, &bad, Default::default()).unwrap();
    let out = run("vischeck", &["pvs", bad.to_str().unwrap(), "--rays", "2000"]);
    assert_refused("vischeck pvs on unbounded leaves", &out, "the check tested nothing");
    // Zero rays test nothing too.
    assert_refused(
        "vischeck pvs --rays 0",
        &run("vischeck", &["pvs", good.to_str().unwrap(), "--rays", "0"]),
        "tested nothing",
    );
}
