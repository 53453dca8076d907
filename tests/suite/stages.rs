//! The level keeps its source's entities, and `mapc vis` / `mapc light` rerun one stage on a
//! level (as ericw-tools' vis and light rerun theirs on a BSP) with the bytes of the one-step
//! build.

use std::path::Path;

use super::brushmaps::shared_maps;
use super::helpers::{freedoom, run, scratch};

fn mapc(args: &[&str]) -> String {
    let out = run("mapc", args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "mapc {args:?} failed: {err}");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn bytes(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Build, then vis, then light, against the one-step build: the same bytes. Relighting and
/// revising the finished level change nothing.
fn stages_give_the_build(dir: &Path, input: &str, extra: &[&str], light_flags: Option<&[&str]>) {
    let path = |n: &str| dir.join(n).to_str().unwrap().to_string();
    let (full, bare, vised, lit) = (path("full.lvl"), path("bare.lvl"), path("vised.lvl"), path("lit.lvl"));
    let with = |mut v: Vec<&'static str>, out: &str| -> Vec<String> {
        let mut a: Vec<String> = vec!["build".into(), input.into()];
        a.extend(extra.iter().map(|s| s.to_string()));
        a.extend(v.drain(..).map(String::from));
        a.extend(["-o".to_string(), out.to_string()]);
        a
    };
    let light = light_flags.is_some();
    let light_flags: Vec<&str> = light_flags.unwrap_or(&[]).to_vec();
    let mut args = with(vec![], &full);
    args.extend(light_flags.iter().map(|s| s.to_string()));
    mapc(&args.iter().map(String::as_str).collect::<Vec<_>>());
    let args = with(vec!["--vis", "none", "--light", "none"], &bare);
    mapc(&args.iter().map(String::as_str).collect::<Vec<_>>());
    let report = mapc(&["vis", &bare, "-o", &vised, "--json"]);
    let v: serde_json::Value = serde_json::from_str(&report).unwrap();
    assert_eq!(v["stage"], "vis", "{v}");
    assert!(v["vis"]["clusters"].as_u64().unwrap() > 0, "{v}");
    let last = if light {
        mapc(&[&["light", vised.as_str(), "-o", lit.as_str()][..], &light_flags].concat());
        &lit
    } else {
        &vised
    };
    assert!(
        bytes(Path::new(&full)) == bytes(Path::new(last)),
        "{input}: build, vis, light differ from the one-step build"
    );
    // In place, as vis and light rewrite a BSP: the same bytes again.
    std::fs::copy(&full, &lit).unwrap();
    mapc(&["vis", &lit]);
    if light {
        mapc(&[&["light", lit.as_str()][..], &light_flags].concat());
    }
    assert!(bytes(Path::new(&full)) == bytes(Path::new(&lit)), "{input}: revis/relight in place changed the level");
}

#[test]
fn mapc_vis_and_light_on_a_level_write_the_bytes_of_the_one_step_build() {
    let dir = scratch("stages-quake");
    let Some(maps) = shared_maps() else { return };
    let start = maps.iter().find(|p| p.ends_with("lq_start.map")).expect("lq_start");
    let textures = start.parent().unwrap().parent().unwrap().join("textures");
    let textures = textures.to_str().unwrap().to_string();
    stages_give_the_build(&dir, start.to_str().unwrap(), &["--wad-path", &textures], Some(&["--bounce"]));
    // A 2D level: its PVS reruns too (its light is its sectors').
    let dir = scratch("stages-doom");
    let wad = freedoom("freedoom2");
    stages_give_the_build(&dir, wad.to_str().unwrap(), &["--map", "MAP01"], None);
}

#[test]
fn a_level_that_lacks_what_a_stage_needs_is_refused_saying_what_to_rebuild() {
    let dir = scratch("stages-refused");
    let wad = freedoom("freedoom2");
    let lvl = dir.join("map01.lvl");
    let l = lvl.to_str().unwrap();
    mapc(&["build", wad.to_str().unwrap(), "--map", "MAP01", "--vis", "fast", "-o", l]);
    let before = bytes(&lvl);
    let out = run("mapc", &["light", l]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("a 2D (Doom) level is lit by its sectors' light"), "{err}");
    let out = run("mapc", &["vis", l, "--vis", "none"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("--vis fast or full"), "{err}");
    let out = run("mapc", &["vis", l, "-o", dir.join("nodir/x.lvl").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(bytes(&lvl) == before, "a refused stage changed the level");
}

#[test]
fn the_level_keeps_its_entities_and_mapc_info_lists_them() {
    let dir = scratch("stages-entities");
    // A brush map: its entities as the source has them, in its order.
    let Some(maps) = shared_maps() else { return };
    let start = maps.iter().find(|p| p.ends_with("lq_start.map")).expect("lq_start");
    let (source, _) = sightline::source::load(start, None, &Default::default()).unwrap();
    let sightline::source::Source::Map3D(map) = &source else { panic!("a brush map") };
    let lvl = dir.join("start.lvl");
    let l = lvl.to_str().unwrap();
    mapc(&["build", start.to_str().unwrap(), "--vis", "fast", "--light", "none", "-o", l]);
    let level = sightline::level::io::load(&lvl).unwrap();
    assert_eq!(level.entities, map.entities, "the level's entities are not the map's");
    assert_eq!(level.entities[0].classname, "worldspawn");
    let info: serde_json::Value = serde_json::from_str(&mapc(&["info", l, "--json"])).unwrap();
    assert_eq!(info["entities"].as_u64().unwrap() as usize, map.entities.len(), "{info}");
    let lights = map.entities.iter().filter(|e| e.classname == "light").count();
    assert!(lights > 0);
    assert_eq!(info["entity_classes"]["light"].as_u64().unwrap() as usize, lights, "{info}");
    // A Doom map: its things, its special lines and its tagged sectors, with the WAD's indices.
    let wad = freedoom("freedoom2");
    let w = sightline::source::wad::Wad::open(&wad).unwrap();
    let dm = w.read_map("MAP01").unwrap();
    let lvl = dir.join("map01.lvl");
    let l = lvl.to_str().unwrap();
    mapc(&["build", wad.to_str().unwrap(), "--map", "MAP01", "--vis", "fast", "-o", l]);
    let level = sightline::level::io::load(&lvl).unwrap();
    let count = |c: &str| level.entities.iter().filter(|e| e.classname == c).count();
    assert_eq!(count("doom_thing"), dm.things.len());
    assert_eq!(count("doom_line"), dm.linedefs.iter().filter(|l| l.special != 0).count());
    assert_eq!(count("doom_sector"), dm.sectors.iter().filter(|s| s.tag != 0 || s.special != 0).count());
    let first = dm.linedefs.iter().position(|l| l.special != 0).unwrap();
    let e = level.entities.iter().find(|e| e.classname == "doom_line").unwrap();
    assert_eq!(e.key("linedef"), Some(first.to_string().as_str()));
    assert_eq!(e.key("special"), Some(dm.linedefs[first].special.to_string().as_str()));
    assert!(e.location.to_string().contains("MAP01 linedef"), "{}", e.location);
}
