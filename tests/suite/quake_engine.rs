//! (Why this file is long: the two engine tests share one harness — the game folder's bytes, the
//! QuakeC build, the probes and our answers to them — which no other module uses.)
//!
//! A real Quake engine loads our BSPs (issue 31 §3): every shared map compiled by
//! `mapc build MAP.map -o MAP.bsp` is loaded by Debian's quakespasm as a dedicated server, which
//! must exit 0 with no error; a QuakeC probe compiled by fteqcc from the project's own source
//! (`tests/quake/qc`) prints the engine's answers — `pointcontents` at seeded points, `traceline`
//! fractions and hull-1 drops (`droptofloor`, which moves the player's box by clip hull 1;
//! vanilla QuakeC has no `tracebox`) — and they are held to our own level's answers for the same
//! map. A BSP with a broken lump makes the engine fail, so the test can.
//!
//! The game directory is the smallest the engine accepts, made here from the project's own
//! bytes: `gfx/pop.lmp` (the 16×16 picture the engine compares to decide that it may read loose
//! files), an empty WAD2 `gfx.wad`, `quake.rc`, a one-triangle `progs/player.mdl` and
//! `progs.dat`.

use std::path::{Path, PathBuf};
use std::process::Command;

use sightline::collide::trace::{BoxShape, BspTracer, Tracer};
use sightline::compile::CompileOptions;
use sightline::glam::DVec3;
use sightline::level::{Contents, Level};

use super::brushmaps::shared_maps;
use super::helpers::{compile_file, require_program, root, run, scratch};

/// The picture in `gfx/pop.lmp` (16×16 palette indices, rows top down) the engine checks byte
/// for byte before it runs as the registered game (which reads loose files and `-game` folders).
const POP: [&str; 16] = [
    "00000000000000000000000000000000",
    "00000000660000000000000066000000",
    "00000066000000000000000000670000",
    "00006665000000000000000000656600",
    "00636561000000000000000000616563",
    "00646561000000000000000000616564",
    "00646564000064696969640000646564",
    "00636568620000646864000062686563",
    "00006567696300646764006369676500",
    "0000626667696a6867686a6967666200",
    "00000062656666666666666665620000",
    "00000000006263646664636200000000",
    "00000000000000626662000000000000",
    "00000000000000616661000000000000",
    "00000000000000006500000000000000",
    "00000000000000006400000000000000",
];

/// Pixels of `gfx/pop.lmp`.
fn pop_lmp() -> Vec<u8> {
    POP.iter().flat_map(|row| (0..16).map(move |i| u8::from_str_radix(&row[2 * i..2 * i + 2], 16).unwrap())).collect()
}

/// An alias model with one 8×8 skin, three vertices, one triangle and one frame: what
/// `precache_model` needs to load.
fn player_mdl() -> Vec<u8> {
    let mut v: Vec<u8> = Vec::new();
    let f = |v: &mut Vec<u8>, x: f32| v.extend_from_slice(&x.to_le_bytes());
    let i = |v: &mut Vec<u8>, x: i32| v.extend_from_slice(&x.to_le_bytes());
    v.extend_from_slice(b"IDPO");
    i(&mut v, 6);
    for x in [1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 10.0, 0.0, 0.0, 0.0] {
        f(&mut v, x); // scale, origin, radius, eye position
    }
    for x in [1, 8, 8, 3, 1, 1, 0, 0] {
        i(&mut v, x); // skins, skin width, height, vertices, triangles, frames, sync, flags
    }
    f(&mut v, 1.0); // size
    i(&mut v, 0); // a single skin
    v.extend_from_slice(&[0u8; 64]);
    for st in [[0, 0, 0], [0, 4, 0], [0, 0, 4]] {
        for x in st {
            i(&mut v, x);
        }
    }
    for x in [1, 0, 1, 2] {
        i(&mut v, x); // front-facing triangle 0 1 2
    }
    i(&mut v, 0); // a single frame
    v.extend_from_slice(&[0, 0, 0, 0, 8, 8, 8, 0]);
    let mut name = [0u8; 16];
    name[..6].copy_from_slice(b"frame1");
    v.extend_from_slice(&name);
    v.extend_from_slice(&[0, 0, 0, 0, 8, 0, 0, 0, 0, 8, 0, 0]);
    v
}

/// The game folder `dir/id1`, without progs.dat.
fn game_dir(dir: &Path) -> PathBuf {
    let id1 = dir.join("id1");
    for sub in ["gfx", "maps", "progs"] {
        std::fs::create_dir_all(id1.join(sub)).unwrap();
    }
    std::fs::write(id1.join("gfx/pop.lmp"), pop_lmp()).unwrap();
    let mut wad = b"WAD2".to_vec();
    wad.extend_from_slice(&0i32.to_le_bytes());
    wad.extend_from_slice(&12i32.to_le_bytes());
    std::fs::write(id1.join("gfx.wad"), wad).unwrap();
    // The settings in autoexec.cfg, not on the command line: quakespasm keeps only the first
    // 256 characters of it for `stuffcmds`, and a long -basedir would cut `+map NAME` off. A
    // dedicated server runs autoexec.cfg then the command line; the client runs quake.rc.
    // Single-player rules at skill 1: the entities our level keeps.
    std::fs::write(id1.join("autoexec.cfg"), "developer 1\ndeathmatch 0\ncoop 0\nskill 1\n").unwrap();
    std::fs::write(id1.join("quake.rc"), "exec autoexec.cfg\nstuffcmds\n").unwrap();
    std::fs::write(id1.join("progs/player.mdl"), player_mdl()).unwrap();
    id1
}

/// Compile `defs.qc`, `world.qc` and the generated `game.qc` into `id1/progs.dat`.
fn compile_progs(id1: &Path, generated: &str) {
    let fteqcc = require_program("fteqcc", "fteqcc");
    let src = id1.join("qc");
    std::fs::create_dir_all(&src).unwrap();
    for f in ["defs.qc", "world.qc"] {
        std::fs::copy(root().join("tests/quake/qc").join(f), src.join(f)).unwrap();
    }
    std::fs::write(src.join("game.qc"), generated).unwrap();
    std::fs::write(src.join("progs.src"), "../progs.dat\ndefs.qc\nworld.qc\ngame.qc\n").unwrap();
    let out = Command::new(fteqcc).current_dir(&src).output().expect("run fteqcc");
    assert!(
        out.status.success() && id1.join("progs.dat").is_file(),
        "fteqcc failed:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Run the dedicated server on `map` (quake.rc sets single-player rules at skill 1).
fn quakespasm(dir: &Path, map: &str) -> (bool, String) {
    let qs = require_program("quakespasm", "quakespasm");
    let out = Command::new("timeout")
        .arg("300")
        .arg(qs)
        .args(["-dedicated", "-basedir"])
        .arg(dir)
        .args(["+map", map])
        .output()
        .expect("run quakespasm");
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    (out.status.success(), text)
}

/// game.qc's switch for the dedicated probes (world.qc runs them and quits on the first frame).
const HEADLESS: &str = "float() rendering = { return 0; };\n";

/// `mapc build MAP -o BSP --vis fast` with `extra` flags: the CLI a mapper runs (fast vis: the
/// tests probe and draw geometry and light, not the PVS's tightness).
fn build_bsp(map: &Path, bsp: &Path, extra: &[&str]) {
    let mut args = vec!["build", map.to_str().unwrap(), "-o", bsp.to_str().unwrap(), "--vis", "fast"];
    args.extend_from_slice(extra);
    let out = run("mapc", &args);
    assert!(out.status.success(), "{}: {}", map.display(), String::from_utf8_lossy(&out.stderr));
}

/// A tiny seeded generator (the probes must be the same every run).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    /// A coordinate in `lo..hi` on a 1/64 grid offset by 1/128 (exact in the engine's floats and
    /// never on an integer plane).
    fn coord(&mut self, lo: f64, hi: f64) -> f64 {
        ((lo + (hi - lo) * self.next()) * 64.0).floor() / 64.0 + 1.0 / 128.0
    }
    fn point(&mut self, level: &Level) -> DVec3 {
        let b = level.bounds;
        DVec3::new(self.coord(b.min.x, b.max.x), self.coord(b.min.y, b.max.y), self.coord(b.min.z, b.max.z))
    }
}

fn qc_vec(p: DVec3) -> String {
    format!("'{} {} {}'", p.x, p.y, p.z)
}

fn quake_contents(c: Contents) -> i32 {
    match c {
        Contents::Empty => -1,
        Contents::Solid | Contents::Clip => -2,
        Contents::Water => -3,
        Contents::Slime => -4,
        Contents::Lava => -5,
        Contents::Sky => -6,
    }
}

const HULL1: (DVec3, DVec3) = (DVec3::new(-16.0, -16.0, -24.0), DVec3::new(16.0, 16.0, 32.0));

/// What we expect the engine to print, probe by probe.
enum Expect {
    Contents(i32),
    /// Start, end, our fraction.
    Line(DVec3, DVec3, f64),
    /// Start, our landing height (`None`: no floor within 256 units).
    Drop(DVec3, Option<f64>),
}

/// The probes for one map (QuakeC calls) and our answers.
fn probes(level: &Level) -> (String, Vec<Expect>) {
    let mut rng = Lcg(0x5157_4a5e);
    let mut tracer = BspTracer::new(level);
    let mut qc = String::from("void() probes = {\n");
    let mut expect = Vec::new();
    let open = |p: DVec3| level.leaves[level.point_leaf(p) as usize].contents == Contents::Empty;
    while expect.len() < 300 {
        let p = rng.point(level);
        qc.push_str(&format!("    probe_contents({}, {});\n", expect.len(), qc_vec(p)));
        expect.push(Expect::Contents(quake_contents(level.leaves[level.point_leaf(p) as usize].contents)));
    }
    let mut tries = 0;
    while expect.len() < 500 && tries < 100_000 {
        tries += 1;
        let a = rng.point(level);
        if !open(a) {
            continue;
        }
        let dir = DVec3::new(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5).normalize_or_zero();
        let len = 64.0 + 960.0 * rng.next();
        let b = a + dir * len;
        let b = DVec3::new((b.x * 64.0).floor() / 64.0, (b.y * 64.0).floor() / 64.0, (b.z * 64.0).floor() / 64.0);
        qc.push_str(&format!("    probe_line({}, {}, {});\n", expect.len(), qc_vec(a), qc_vec(b)));
        expect.push(Expect::Line(a, b, point_trace(level, a, b)));
    }
    let shape = BoxShape::new(HULL1.0, HULL1.1);
    while expect.len() < 600 && tries < 200_000 {
        tries += 1;
        let p = rng.point(level);
        if !open(p) {
            continue;
        }
        let t = tracer.trace(p, p - DVec3::Z * 256.0, &shape);
        if t.start_solid {
            continue;
        }
        qc.push_str(&format!("    probe_drop({}, {});\n", expect.len(), qc_vec(p)));
        expect.push(Expect::Drop(p, (t.fraction < 1.0).then_some(t.end.z)));
    }
    qc.push_str("};\n");
    (qc, expect)
}

/// A spawn function for every class the BSP's entities name: brush models solid (or drawn and
/// not solid, or removed for triggers) where the map puts them, as our level has them; point
/// entities removed. Over several BSPs of one map, one function a class.
fn spawn_functions(bsps: &[&Path]) -> String {
    let mut classes: std::collections::BTreeMap<String, bool> = std::collections::BTreeMap::new();
    for bsp in bsps {
        let b = sightline::bspfile::load(bsp).unwrap();
        for e in &sightline::bspfile::parse_entities(&b.entities).unwrap() {
            let Some(c) = e.get("classname") else { continue };
            let model = e.get("model").is_some_and(|m| m.starts_with('*'));
            *classes.entry(c.to_string()).or_default() |= model;
        }
    }
    let mut qc = String::new();
    for (c, model) in classes {
        let ident = c.chars().all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
            && c.chars().next().is_some_and(|ch| ch.is_ascii_alphabetic() || ch == '_');
        // worldspawn and info_player_start are world.qc's.
        if c == "worldspawn" || c == "info_player_start" || !ident {
            continue;
        }
        let body = if !model || c.starts_with("trigger_") {
            "remove(self);"
        } else if c == "func_illusionary" {
            "drawn_model();"
        } else {
            "solid_model();"
        };
        qc.push_str(&format!("void() {c} = {{ {body} }};\n"));
    }
    qc
}

/// A point's trace as Quake's hull 0 means it: through open, liquid and sky leaves of the
/// world's tree until a solid leaf, and into the solid brush models' brushes (not clip brushes:
/// they stop boxes, not points).
fn point_trace(level: &Level, a: DVec3, b: DVec3) -> f64 {
    fn walk(level: &Level, c: sightline::level::ChildRef, a: DVec3, b: DVec3, ta: f64, tb: f64) -> Option<f64> {
        if c.is_leaf() {
            return matches!(level.leaves[c.index() as usize].contents, Contents::Solid).then_some(ta);
        }
        let n = &level.nodes[c.index() as usize];
        let p = &level.planes[n.plane as usize];
        let (da, db) = (p.distance(a), p.distance(b));
        let [front, back] = n.children;
        if da >= 0.0 && db >= 0.0 {
            return walk(level, front, a, b, ta, tb);
        }
        if da < 0.0 && db < 0.0 {
            return walk(level, back, a, b, ta, tb);
        }
        let f = da / (da - db);
        let (m, tm) = (a + (b - a) * f, ta + (tb - ta) * f);
        let (near, far) = if da >= 0.0 { (front, back) } else { (back, front) };
        walk(level, near, a, m, ta, tm).or_else(|| walk(level, far, m, b, tm, tb))
    }
    let mut best = walk(level, level.root, a, b, 0.0, 1.0).unwrap_or(1.0);
    for m in &level.models {
        if !m.solid {
            continue;
        }
        for k in m.first_brush..m.first_brush + m.brush_count {
            if level.brushes[k as usize].contents == Contents::Clip {
                continue;
            }
            let t = sightline::collide::trace::trace_brush(level, k, a, b, &BoxShape::POINT);
            if t.fraction < best {
                best = t.fraction;
            }
        }
    }
    best
}

/// How the engine's printed answers compare with ours.
#[derive(Default, Debug)]
struct Agreement {
    contents: (usize, usize),
    lines: (usize, usize),
    drops: (usize, usize),
    /// Lines the engine called start-solid from a start both call open (and then stopped
    /// nowhere): its hull check's 1/32 back-off, which tests a point short of a node's plane in
    /// the subtree beyond it, can land in a neighbouring solid leaf.
    engine_start_solid: usize,
    worst: Vec<String>,
}

fn compare(log: &str, expect: &[Expect]) -> Agreement {
    let mut a = Agreement::default();
    let mut seen = vec![false; expect.len()];
    for line in log.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        if w.len() < 3 || !matches!(w[0], "P" | "T" | "D") {
            continue;
        }
        let Ok(i) = w[1].parse::<usize>() else { continue };
        let Some(e) = expect.get(i) else { continue };
        seen[i] = true;
        let num = |k: usize| w.get(k).and_then(|s| s.parse::<f64>().ok()).unwrap_or(f64::NAN);
        match (w[0], e) {
            ("P", Expect::Contents(c)) => {
                a.contents.1 += 1;
                if num(2) as i32 == *c {
                    a.contents.0 += 1;
                } else if a.worst.len() < 8 {
                    a.worst.push(format!("probe {i}: engine contents {} ours {c}", w[2]));
                }
            }
            ("T", Expect::Line(from, to, ours)) => {
                let theirs = num(2) / 1_048_576.0;
                let n = DVec3::new(num(4), num(5), num(6)) / 1000.0;
                let d = *to - *from;
                // Both reach the end, or both stop within 1/32 unit (along the surface's normal)
                // of each other: Quake backs a hit off by 1/32 along the normal.
                if num(3) == 1.0 {
                    a.engine_start_solid += 1;
                    continue;
                }
                a.lines.1 += 1;
                let ok = if theirs >= 1.0 || *ours >= 1.0 {
                    (theirs >= 1.0) == (*ours >= 1.0)
                } else {
                    let gap = d * (theirs - ours);
                    gap.dot(n.normalize_or_zero()).abs() <= 1.0 / 32.0 + 0.01
                };
                if ok {
                    a.lines.0 += 1;
                } else if a.worst.len() < 8 {
                    a.worst.push(format!(
                        "probe {i}: line {from} -> {to}: engine fraction {theirs:.5} (normal {n}) ours {ours:.5}"
                    ));
                }
            }
            ("D", Expect::Drop(p, ours)) => {
                a.drops.1 += 1;
                let theirs = (num(2) == 1.0).then(|| num(3) / 64.0);
                let ok = match (theirs, ours) {
                    (Some(t), Some(o)) => (t - o).abs() <= 1.0 / 32.0 + 1.0 / 64.0 + 0.01,
                    (None, None) => true,
                    _ => false,
                };
                if ok {
                    a.drops.0 += 1;
                } else if a.worst.len() < 8 {
                    a.worst.push(format!("probe {i}: hull-1 drop from {p}: engine {theirs:?} ours {ours:?}"));
                }
            }
            _ => {}
        }
    }
    let missing = seen.iter().filter(|s| !**s).count();
    if missing > 0 {
        a.worst.push(format!("{missing} probes printed nothing"));
    }
    a
}

/// Lines of the engine's output that speak of a problem with the map.
fn complaints(log: &str) -> Vec<&str> {
    log.lines()
        .filter(|l| {
            let l = l.to_ascii_lowercase();
            ["error", "funny lump", "bad surface", "exceeds", "too many", "bad node", "missing frame", "not 16 aligned"]
                .iter()
                .any(|k| l.contains(k))
                || l.starts_with("warning")
        })
        .collect()
}

#[test]
fn quakespasm_loads_every_shared_map_we_compile_and_agrees_on_contents_and_traces() {
    let Some(maps) = shared_maps() else { return };
    let dir = scratch("quakespasm-headless");
    let id1 = game_dir(&dir);
    let mut report = Vec::new();
    let mut failures = Vec::new();
    for map in &maps {
        let name = map.file_stem().unwrap().to_string_lossy().into_owned();
        let bsp = id1.join("maps").join(format!("{name}.bsp"));
        // Fast light: the geometry is what is probed.
        build_bsp(map, &bsp, &["--light", "fast", "--allow-leak"]);
        // Our level of the same map (light and PVS do not change its solids).
        let options = CompileOptions {
            vis: sightline::level::pvs::VisMode::Fast,
            light: sightline::compile::light::LightOptions::NONE,
            allow_leak: true,
            ..CompileOptions::default()
        };
        let (level, _) = compile_file(map, &options).unwrap();
        let (probe_qc, expect) = probes(&level);
        let _ = std::fs::remove_file(id1.join("progs.dat"));
        compile_progs(&id1, &format!("{}\n{probe_qc}\n{HEADLESS}", spawn_functions(&[&bsp])));
        let (ok, log) = quakespasm(&dir, &name);
        std::fs::write(dir.join(format!("{name}.log")), &log).unwrap();
        let bad = complaints(&log);
        if !ok || !log.contains("PROBES END") || !bad.is_empty() {
            failures.push(format!(
                "{name}: engine exit ok={ok}, complaints {bad:?} (log: {})",
                dir.join(format!("{name}.log")).display()
            ));
            continue;
        }
        let a = compare(&log, &expect);
        report.push(format!(
            "{name}: contents {}/{}, lines {}/{} (+{} the engine calls start-solid), hull-1 drops {}/{}",
            a.contents.0, a.contents.1, a.lines.0, a.lines.1, a.engine_start_solid, a.drops.0, a.drops.1
        ));
        let total = a.contents.1 + a.lines.1 + a.drops.1 + a.engine_start_solid;
        let agree = a.contents.0 + a.lines.0 + a.drops.0;
        // Every probe answered; all agree but the engine's own start-solid misfires, which stay
        // rare (at most 2 of the 200 lines).
        if total != expect.len() || agree + a.engine_start_solid < total || a.engine_start_solid > 2 {
            failures.push(format!("{name}: {agree}/{total} probes agree; {:?}", a.worst));
        }
    }
    eprintln!("quakespasm against our level:\n  {}", report.join("\n  "));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The engine's checks can fail: a faces lump one byte short is refused ("funny lump size"), and
/// the test harness sees the failure.
#[test]
fn quakespasm_refuses_a_bsp_with_a_broken_lump() {
    let Some(maps) = shared_maps() else { return };
    let map = maps.iter().find(|m| m.ends_with("lq_start.map")).unwrap();
    let dir = scratch("quakespasm-broken");
    let id1 = game_dir(&dir);
    let bsp = id1.join("maps/broken.bsp");
    build_bsp(map, &bsp, &["--light", "none"]);
    compile_progs(&id1, &format!("{}\nvoid() probes = {{}};\n{HEADLESS}", spawn_functions(&[&bsp])));
    let (ok, log) = quakespasm(&dir, "broken");
    assert!(ok && log.contains("PROBES END"), "the intact BSP loads:\n{log}");
    let mut data = std::fs::read(&bsp).unwrap();
    // The faces lump's length (lump 7) one byte short of whole records.
    let at = 4 + 8 * 7 + 4;
    let len = u32::from_le_bytes(data[at..at + 4].try_into().unwrap());
    data[at..at + 4].copy_from_slice(&(len - 1).to_le_bytes());
    std::fs::write(&bsp, &data).unwrap();
    let (ok, log) = quakespasm(&dir, "broken");
    assert!(!ok, "quakespasm accepted a BSP with a broken faces lump:\n{log}");
    assert!(log.to_ascii_lowercase().contains("funny lump size"), "{log}");
}

/// The client's extra files: `gfx.wad` with a blank `conchars`, Quake's palette (read from the
/// shared textures folder, never copied into the project), a colormap and a blank console
/// background. quakespasm takes the other HUD pictures as missing (it says so, and draws none).
fn client_files(id1: &Path, palette: &Path) {
    let mut wad = b"WAD2".to_vec();
    let conchars = vec![0u8; 128 * 128];
    wad.extend_from_slice(&1i32.to_le_bytes());
    wad.extend_from_slice(&((12 + conchars.len()) as i32).to_le_bytes());
    wad.extend_from_slice(&conchars);
    for x in [12i32, conchars.len() as i32, conchars.len() as i32] {
        wad.extend_from_slice(&x.to_le_bytes());
    }
    wad.extend_from_slice(&[0x44, 0, 0, 0]); // type 'D', no compression, padding
    let mut name = [0u8; 16];
    name[..8].copy_from_slice(b"conchars");
    wad.extend_from_slice(&name);
    std::fs::write(id1.join("gfx.wad"), wad).unwrap();
    std::fs::copy(palette, id1.join("gfx/palette.lmp")).unwrap();
    let mut colormap: Vec<u8> = (0..64).flat_map(|_| 0..=255u8).collect();
    colormap.push(32);
    std::fs::write(id1.join("gfx/colormap.lmp"), colormap).unwrap();
    let mut conback = Vec::new();
    conback.extend_from_slice(&320i32.to_le_bytes());
    conback.extend_from_slice(&200i32.to_le_bytes());
    conback.resize(8 + 320 * 200, 0);
    std::fs::write(id1.join("gfx/conback.lmp"), conback).unwrap();
    // Nearest texels, no status bar, crosshair, view model or notify lines.
    let cfg = "developer 1\ndeathmatch 0\ncoop 0\nskill 1\ngl_texturemode GL_NEAREST_MIPMAP_NEAREST\nviewsize 120\n\
               crosshair 0\nr_drawviewmodel 0\ncon_notifytime 0\n";
    std::fs::write(id1.join("autoexec.cfg"), cfg).unwrap();
}

/// Share of the pixels that are not sky (where `flat`, our flat look, is not the sky colour)
/// whose largest channel differs by at most 24; and the sky's share of the frame.
fn agreement(a: &image::RgbImage, b: &image::RgbImage, flat: &image::RgbImage) -> (f64, f64) {
    let sky = sightline::materials::SKY_COLOUR;
    let (mut same, mut counted) = (0usize, 0usize);
    for ((p, q), f) in a.pixels().zip(b.pixels()).zip(flat.pixels()) {
        if f.0 == sky {
            continue;
        }
        counted += 1;
        same += usize::from((0..3).all(|k| p.0[k].abs_diff(q.0[k]) <= 24));
    }
    let all = f64::from(a.width() * a.height());
    (same as f64 / counted.max(1) as f64, 1.0 - counted as f64 / all)
}

/// A client screenshot and whether the engine exited by itself.
struct Shot {
    path: PathBuf,
    exited: bool,
}

/// The client's screenshot of `maps/MAP.bsp`'s start view (world.qc takes it and quits).
///
/// The engine runs under its own timeout inside xvfb-run, so that it is the one killed: its
/// client sometimes hangs (on the way out after its screenshot, or, on a loaded machine, while it
/// starts: in a futex, with Mesa's threads). A hang after the screenshot is the caller's to count;
/// a run with no screenshot is tried again, three times at most, and counted in `start_hangs`.
fn client_shot<'a>(
    qs: &Path,
    dir: &Path,
    id1: &Path,
    map: &str,
    label: &'a str,
    start_hangs: &mut Vec<&'a str>,
) -> Shot {
    let mut attempt = 0;
    loop {
        attempt += 1;
        let run_qs = Command::new("timeout")
            .arg("150")
            .args(["xvfb-run", "-a", "-s", "-screen 0 1024x768x24", "timeout", "-k", "5", "60"])
            .arg(qs)
            .arg("-basedir")
            .arg(dir)
            .args(["-window", "-width", "640", "-height", "480", "-nosound", "+map", map])
            .output()
            .expect("run quakespasm under xvfb-run");
        let log = format!("{}{}", String::from_utf8_lossy(&run_qs.stdout), String::from_utf8_lossy(&run_qs.stderr));
        std::fs::write(dir.join(format!("{map}.log")), &log).unwrap();
        // The engine names its screenshot (spasmNNNN.png, the first free number) and writes it
        // in its user folder (~/.quakespasm/id1, from the password database) or the game folder.
        let file = log.lines().find_map(|l| l.strip_prefix("Wrote ")).map(str::trim).unwrap_or("");
        let user_home = Command::new("sh").args(["-c", "getent passwd $(id -u) | cut -d: -f6"]).output().ok();
        let user_home = user_home.map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string()).unwrap_or_default();
        let shot = [PathBuf::from(&user_home).join(".quakespasm/id1").join(file), id1.join(file)]
            .into_iter()
            .find(|p| !file.is_empty() && p.is_file());
        match shot {
            Some(path) => {
                // Moved out of the engine's folder, so the next run's number is free again.
                let kept = dir.join(format!("{map}-quakespasm.png"));
                std::fs::rename(&path, &kept).or_else(|_| std::fs::copy(&path, &kept).map(|_| ())).unwrap();
                let _ = std::fs::remove_file(&path);
                return Shot { path: kept, exited: run_qs.status.success() };
            }
            None if attempt < 3 => start_hangs.push(label),
            None => panic!("{map}: no screenshot in {attempt} runs (last exit {:?}):\n{log}", run_qs.status),
        }
    }
}

/// The engine's client draws the start view of our BSP (under Xvfb, Mesa's software GL) as
/// `vischeck render --camera start` draws it: nearest texels, no HUD, crosshair or view model,
/// the player standing at `info_player_start` with the eye 22 units above its origin (the
/// engine's view height, and our start camera's), 640x480, a 90° horizontal field of view.
/// The share of pixels whose largest channel differs by at most 24 is held per map (none below
/// 0.60, the median at least 0.85). The sky is left out: quakespasm draws Quake's two scrolling
/// cloud layers, we draw the sky texture projected once (the share left out is reported).
/// What is left is GL's light filtering and the engines' warped-liquid animations.
#[test]
fn quakespasm_draws_our_bsp_as_we_do() {
    let Some(maps) = shared_maps() else { return };
    require_program("xvfb-run", "xvfb");
    let textures = maps[0].parent().unwrap().parent().unwrap().join("textures");
    let dir = scratch("quakespasm-rendered");
    let id1 = game_dir(&dir);
    client_files(&id1, &textures.join("palette.lmp"));
    let qs = require_program("quakespasm", "quakespasm");
    let mut scores: Vec<(f64, String)> = Vec::new();
    let mut exit_hangs: Vec<&str> = Vec::new();
    let mut start_hangs: Vec<&str> = Vec::new();
    for name in ["lq_start", "lq_e0m1", "lq_lqdm13", "lq_e1m5", "id_e1m1", "id_dm3"] {
        let map = maps.iter().find(|m| m.file_stem().unwrap() == name).unwrap();
        let bsp = id1.join("maps").join(format!("{name}.bsp"));
        let t = textures.to_str().unwrap();
        build_bsp(map, &bsp, &["--light", "fast", "--wad-path", t]);
        let _ = std::fs::remove_file(id1.join("progs.dat"));
        compile_progs(
            &id1,
            &format!("{}\nvoid() probes = {{}};\nfloat() rendering = {{ return 1; }};\n", spawn_functions(&[&bsp])),
        );
        let Shot { path: shot, exited } = client_shot(&qs, &dir, &id1, name, name, &mut start_hangs);
        if !exited {
            exit_hangs.push(name);
        }
        let theirs = image::open(&shot).unwrap().to_rgb8();
        let ours_path = dir.join(format!("{name}-ours.png"));
        let out = run(
            "vischeck",
            &[
                "render",
                bsp.to_str().unwrap(),
                "--wad-path",
                t,
                "--camera",
                "start",
                "--size",
                "640x480",
                "-o",
                ours_path.to_str().unwrap(),
            ],
        );
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
        let ours = image::open(&ours_path).unwrap().to_rgb8();
        assert_eq!(theirs.dimensions(), ours.dimensions(), "{name}");
        let flat_path = dir.join(format!("{name}-flat.png"));
        let out = run(
            "vischeck",
            &[
                "render",
                bsp.to_str().unwrap(),
                "--light",
                "flat",
                "--camera",
                "start",
                "--size",
                "640x480",
                "-o",
                flat_path.to_str().unwrap(),
            ],
        );
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
        let flat = image::open(&flat_path).unwrap().to_rgb8();
        let (score, sky) = agreement(&theirs, &ours, &flat);
        scores.push((score, format!("{name}: {score:.3} ({:.0} % sky left out)", sky * 100.0)));
    }
    scores.sort_by(|a, b| a.0.total_cmp(&b.0));
    let table: Vec<String> = scores.iter().map(|(_, n)| n.clone()).collect();
    eprintln!("quakespasm against vischeck render (share within 24 levels):\n  {}", table.join("\n  "));
    eprintln!("engine runs killed after their screenshot (hung on the way out): {exit_hangs:?}");
    eprintln!("engine runs killed with no screenshot and tried again: {start_hangs:?}");
    let median = scores[scores.len() / 2].0;
    assert!(scores[0].0 >= 0.60, "the worst map agrees on {:.3} of its pixels: {table:?}", scores[0].0);
    assert!(median >= 0.85, "median agreement {median:.3}: {table:?}");
}

/// Mean of the largest channel over the pixels that are not sky (as [`agreement`] counts them).
fn brightness(a: &image::RgbImage, flat: &image::RgbImage) -> f64 {
    let sky = sightline::materials::SKY_COLOUR;
    let (mut sum, mut n) = (0.0, 0usize);
    for (p, f) in a.pixels().zip(flat.pixels()) {
        if f.0 != sky {
            sum += f64::from(*p.0.iter().max().unwrap());
            n += 1;
        }
    }
    sum / n.max(1) as f64
}

/// Pearson correlation of the largest channel over the pixels that are not sky: 1 where the
/// two pictures' light rises and falls together whatever its scale (a lightmap in the wrong
/// place or a face left dark pulls it down).
fn correlation(a: &image::RgbImage, b: &image::RgbImage, flat: &image::RgbImage) -> f64 {
    let sky = sightline::materials::SKY_COLOUR;
    let pairs: Vec<(f64, f64)> = a
        .pixels()
        .zip(b.pixels())
        .zip(flat.pixels())
        .filter(|(_, f)| f.0 != sky)
        .map(|((p, q), _)| (f64::from(*p.0.iter().max().unwrap()), f64::from(*q.0.iter().max().unwrap())))
        .collect();
    let n = pairs.len().max(1) as f64;
    let (ma, mb) = (pairs.iter().map(|p| p.0).sum::<f64>() / n, pairs.iter().map(|p| p.1).sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in &pairs {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt().max(1e-9)
}

/// Our light against the reference light tool's, both drawn by the engine (issue 31 §3):
/// ericw-tools' BSP of a shared map (its own qbsp, vis and light, with its `.lit`) and ours
/// (`mapc build --light full`), the same start view in quakespasm's client drawing lightmaps
/// only, compared as the share of pixels whose largest channel differs by at most 24 and as the
/// correlation of the two pictures (sky left out, as above). One engine with one setting draws
/// both, so what differs is the light (and where the two compilers cut faces, which moves only
/// where the light is sampled). Reported per map in docs/quake-engines.md; held on the maps lit
/// by point lights alone.
#[test]
fn quakespasm_draws_ericw_tools_light_and_ours_alike() {
    let Some(maps) = shared_maps() else { return };
    require_program("xvfb-run", "xvfb");
    let shared = maps[0].parent().unwrap().parent().unwrap();
    let (textures, ericw) = (shared.join("textures"), shared.join("ericw-bsp"));
    let dir = scratch("quakespasm-ericw-light");
    let id1 = game_dir(&dir);
    client_files(&id1, &textures.join("palette.lmp"));
    // ericw-tools' BSPs carry no texture pixels (their `wad` keys name folders that do not
    // exist: PROVENANCE.md), so both are drawn as the engine's lightmaps alone (quakespasm's
    // `r_lightmap 1`): white walls in the light each compiler baked.
    let mut cfg = std::fs::read_to_string(id1.join("autoexec.cfg")).unwrap();
    cfg.push_str("r_lightmap 1\n");
    std::fs::write(id1.join("autoexec.cfg"), cfg).unwrap();
    let qs = require_program("quakespasm", "quakespasm");
    let mut rows: Vec<(&str, f64, f64, String)> = Vec::new();
    let mut start_hangs: Vec<&str> = Vec::new();
    let t = textures.to_str().unwrap();
    for name in ["lq_start", "lq_e0m1", "lq_lqdm13", "lq_e1m5", "id_e1m1", "id_dm3"] {
        let map = maps.iter().find(|m| m.file_stem().unwrap() == name).unwrap();
        let ours = id1.join("maps").join(format!("{name}.bsp"));
        build_bsp(map, &ours, &["--light", "full", "--wad-path", t]);
        let theirs = id1.join("maps").join(format!("{name}_ericw.bsp"));
        std::fs::copy(ericw.join(format!("{name}.bsp")), &theirs).unwrap();
        let lit = ericw.join(format!("{name}.lit"));
        if lit.is_file() {
            std::fs::copy(&lit, theirs.with_extension("lit")).unwrap();
        }
        let _ = std::fs::remove_file(id1.join("progs.dat"));
        compile_progs(
            &id1,
            &format!(
                "{}\nvoid() probes = {{}};\nfloat() rendering = {{ return 1; }};\n",
                spawn_functions(&[&ours, &theirs])
            ),
        );
        let a = client_shot(&qs, &dir, &id1, name, name, &mut start_hangs);
        let b = client_shot(&qs, &dir, &id1, &format!("{name}_ericw"), name, &mut start_hangs);
        let (a, b) = (image::open(&a.path).unwrap().to_rgb8(), image::open(&b.path).unwrap().to_rgb8());
        let flat_path = dir.join(format!("{name}-flat.png"));
        let out = run(
            "vischeck",
            &["render", ours.to_str().unwrap(), "--light", "flat", "--camera", "start", "--size", "640x480", "-o"]
                .into_iter()
                .chain([flat_path.to_str().unwrap()])
                .collect::<Vec<_>>(),
        );
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
        let flat = image::open(&flat_path).unwrap().to_rgb8();
        let (score, sky) = agreement(&a, &b, &flat);
        let (ba, bb) = (brightness(&a, &flat), brightness(&b, &flat));
        let r = correlation(&a, &b, &flat);
        rows.push((
            name,
            score,
            r,
            format!(
                "{name}: within 24 {score:.3}, correlation {r:.3}, mean level ours {ba:.1} ericw-tools {bb:.1} \
                 ({:.0} % sky left out)",
                sky * 100.0
            ),
        ));
    }
    let table: Vec<&str> = rows.iter().map(|r| r.3.as_str()).collect();
    eprintln!("quakespasm: our light against ericw-tools' (lightmaps only):\n  {}", table.join("\n  "));
    eprintln!("engine runs killed with no screenshot and tried again: {start_hangs:?}");
    // The maps lit by point lights alone are held to what they measured (0.94–0.96 within 24,
    // correlation 0.90–0.91 on the id maps, 0.84 and 0.92 on lq_e1m5): a light stage that moved
    // or scaled its light (before `_range` 0.5 was applied ours was twice as bright, 0.15–0.49
    // within 24) falls below. The sun- and dome-lit LibreQuake maps are measured, not held: their
    // differences are named in docs/quake-engines.md.
    for (name, within, r, row) in &rows {
        if ["id_e1m1", "id_dm3", "lq_e1m5"].contains(name) {
            assert!(*within >= 0.80 && *r >= 0.85, "{row}");
        }
    }
}
