//! How a `.map` is read and filled, held to ericw-tools' qbsp rules: what qbsp honours and this
//! compiler does not is named in a warning, a map without `info_player_start` compiles with a
//! warning, and open space no entity can reach is filled as qbsp fills it.

use std::path::Path;

use sightline::compile::{compile, CompileOptions};
use sightline::glam::DVec3;
use sightline::source::Source;
use sightline::vis::VisMode;

use super::brushmaps::{cuboid, ROOM_SLABS};
use super::models::{compile_text, room};

fn warnings_of(text: &str) -> Vec<String> {
    let (_, w) = sightline::source::quake::parse(text, Path::new("keys.map")).unwrap();
    w.iter().map(ToString::to_string).collect()
}

#[test]
fn entities_and_keys_qbsp_honours_and_we_do_not_are_named() {
    let plain = warnings_of(&room(""));
    assert!(plain.is_empty(), "{plain:?}");
    let cases = [
        (
            "{\n\"classname\" \"misc_external_map\"\n\"_external_map\" \"x.map\"\n\"origin\" \"0 0 0\"\n}\n",
            "misc_external_map",
        ),
        ("{\n\"classname\" \"func_illusionary_visblocker\"\n}\n", "func_illusionary_visblocker"),
        ("{\n\"classname\" \"func_detail_illusionary\"\n\"_mirrorinside\" \"1\"\n}\n", "_mirrorinside"),
        ("{\n\"classname\" \"func_wall\"\n\"_noclipfaces\" \"1\"\n}\n", "_noclipfaces"),
        ("{\n\"classname\" \"func_wall\"\n\"_hulls\" \"6\"\n}\n", "_hulls"),
    ];
    for (entity, name) in cases {
        let w = warnings_of(&room(entity));
        assert!(
            w.iter().any(|m| m.contains(name) && m.contains("not honoured") && m.contains("entity 2")),
            "{name}: {w:?}"
        );
    }
    // A key set to 0 asks for nothing.
    assert!(warnings_of(&room("{\n\"classname\" \"func_wall\"\n\"_mirrorinside\" \"0\"\n}\n")).is_empty());
}

#[test]
fn a_map_without_info_player_start_compiles_with_a_warning() {
    let text = room("").replace("info_player_start", "light");
    let (m, w) = sightline::source::quake::parse(&text, Path::new("nostart.map")).unwrap();
    let messages: Vec<String> = w.iter().map(ToString::to_string).collect();
    assert!(
        messages.iter().any(|m| m.contains("no info_player_start") && m.contains("entity 1 (light)")),
        "{messages:?}"
    );
    let options = CompileOptions { vis: VisMode::Fast, ..CompileOptions::default() };
    let (level, _) = compile(&Source::Map3D(m), Path::new("nostart.map"), &options, w).unwrap();
    // The view starts at the light, at eye height above its origin.
    let eye = level.player_start.eye;
    assert!((eye.x + 40.0).abs() < 1e-9 && (eye.y + 40.0).abs() < 1e-9 && eye.z > 24.0, "{eye:?}");
    assert!(level.leaves[level.point_leaf(eye) as usize].contents.is_open());
}

#[test]
fn a_sealed_room_no_entity_can_reach_is_filled() {
    let one = compile_text(&room("")).unwrap();
    // The same room and a second one beside it, sealed, with no entity in it.
    let mut text = room("");
    let mut second = String::from("{\n\"classname\" \"func_group\"\n");
    for (min, max) in ROOM_SLABS {
        second.push_str(&cuboid([min[0] + 400, min[1], min[2]], [max[0] + 400, max[1], max[2]], "WALL"));
    }
    second.push_str("}\n");
    text.push_str(&second);
    let two = compile_text(&text).unwrap();
    assert_eq!(two.faces.len(), one.faces.len(), "the unreachable room's faces were built");
    let inside = DVec3::new(400.0, 0.0, 64.0);
    assert!(!two.leaves[two.point_leaf(inside) as usize].contents.is_open(), "the unreachable room is open");
    // With a light in it, the second room is kept.
    let lit = compile_text(&format!("{text}{{\n\"classname\" \"light\"\n\"origin\" \"400 0 64\"\n}}\n")).unwrap();
    assert!(lit.faces.len() > one.faces.len());
    assert!(lit.leaves[lit.point_leaf(inside) as usize].contents.is_open());
}

#[test]
fn a_model_not_spawned_at_normal_skill_is_neither_drawn_nor_solid_and_fence_faces_are_left_out() {
    let slab = cuboid([0, -64, 0], [8, 64, 96], "DOOR");
    // Spawnflags 512: not in skill 1 (Quake's default), as the engine removes it on load.
    let level =
        compile_text(&room(&format!("{{\n\"classname\" \"func_wall\"\n\"spawnflags\" \"512\"\n{slab}}}\n"))).unwrap();
    let m = &level.models[0];
    assert!(!m.drawn && !m.solid, "drawn {} solid {}", m.drawn, m.solid);
    let level =
        compile_text(&room(&format!("{{\n\"classname\" \"func_wall\"\n\"spawnflags\" \"256\"\n{slab}}}\n"))).unwrap();
    assert!(level.models[0].drawn && level.models[0].solid, "spawnflags 256 (not easy) spawns at normal skill");
    // A fence (`{`) texture is not drawn on a brush model yet, and the compile says so.
    let text =
        room(&format!("{{\n\"classname\" \"func_illusionary\"\n{}}}\n", cuboid([0, -64, 0], [8, 64, 96], "{GRATE")));
    let (m, w) = sightline::source::quake::parse(&text, Path::new("fence.map")).unwrap();
    let options = CompileOptions { vis: VisMode::Fast, ..CompileOptions::default() };
    let (level, report) = compile(&Source::Map3D(m), Path::new("fence.map"), &options, w).unwrap();
    assert_eq!(level.models[0].face_count, 0);
    let messages: Vec<String> = report.warning_list.iter().map(ToString::to_string).collect();
    assert!(messages.iter().any(|m| m.contains("6 brush-model face(s)") && m.contains("alpha-masked")), "{messages:?}");
}

#[test]
fn the_void_beyond_a_sky_brush_is_solid_and_only_the_sky_brush_is_sky() {
    // The room with a sky brush for a ceiling.
    let mut text = String::from("{\n\"classname\" \"worldspawn\"\n");
    for (i, (min, max)) in ROOM_SLABS.into_iter().enumerate() {
        text.push_str(&cuboid(min, max, if i == 1 { "SKY1" } else { "WALL" }));
    }
    text.push_str("}\n{\n\"classname\" \"info_player_start\"\n\"origin\" \"-40 -40 24\"\n}\n");
    let level = compile_text(&text).unwrap();
    let at = |p: DVec3| level.leaves[level.point_leaf(p) as usize].contents;
    use sightline::level::Contents;
    assert_eq!(at(DVec3::new(0.0, 0.0, 64.0)), Contents::Empty, "the room");
    assert_eq!(at(DVec3::new(0.0, 0.0, 136.0)), Contents::Sky, "inside the sky brush");
    for p in [DVec3::new(0.0, 0.0, 400.0), DVec3::new(0.0, 0.0, 150.0), DVec3::new(300.0, 0.0, 64.0)] {
        assert_eq!(at(p), Contents::Solid, "the void at {p}");
    }
}

#[test]
fn func_detail_does_not_seal_and_func_detail_wall_does() {
    // The room with its east wall moved into a detail entity.
    let with_wall = |class: &str| {
        let mut text = String::from("{\n\"classname\" \"worldspawn\"\n");
        for (i, (min, max)) in ROOM_SLABS.into_iter().enumerate() {
            if i != 3 {
                text.push_str(&cuboid(min, max, "WALL"));
            }
        }
        text.push_str("}\n{\n\"classname\" \"info_player_start\"\n\"origin\" \"-40 -40 24\"\n}\n");
        let (min, max) = ROOM_SLABS[3];
        text.push_str(&format!("{{\n\"classname\" \"{class}\"\n{}}}\n", cuboid(min, max, "WALL")));
        compile_text(&text)
    };
    match with_wall("func_detail") {
        Err(sightline::compile::CompileError::Leak(leak)) => assert_eq!(leak.classname, "info_player_start"),
        other => panic!("func_detail sealed the map: {:?}", other.map(|l| l.leaves.len())),
    }
    let level = with_wall("func_detail_wall").expect("func_detail_wall seals, as in ericw-tools");
    assert!(level.models.is_empty(), "detail is part of the world, not a model");
}

#[test]
fn quake_2s_detail_contents_flag_is_detail_and_does_not_seal() {
    // The room with its east wall's sides carrying Quake 2's contents, flags and value.
    let with_contents = |contents: u32| {
        let mut text = String::from("{\n\"classname\" \"worldspawn\"\n");
        for (i, (min, max)) in ROOM_SLABS.into_iter().enumerate() {
            let brush = cuboid(min, max, "WALL");
            if i == 3 {
                text.push_str(&brush.replace("WALL 0 0 0 1 1", &format!("WALL 0 0 0 1 1 {contents} 0 0")));
            } else {
                text.push_str(&brush);
            }
        }
        text.push_str("}\n{\n\"classname\" \"info_player_start\"\n\"origin\" \"-40 -40 24\"\n}\n");
        compile_text(&text)
    };
    // CONTENTS_SOLID (1): an ordinary wall.
    with_contents(1).expect("a solid Quake 2 brush seals");
    // CONTENTS_DETAIL (0x8000000) | CONTENTS_SOLID: func_detail, which does not seal.
    match with_contents(0x0800_0001) {
        Err(sightline::compile::CompileError::Leak(leak)) => assert_eq!(leak.classname, "info_player_start"),
        other => panic!("the detail flag was dropped: {:?}", other.map(|l| l.leaves.len())),
    }
}

#[test]
fn a_liquid_does_not_split_the_clusters() {
    let pool = cuboid([-64, -64, 0], [64, 64, 32], "*WATER1");
    let level = compile_text(&room(&format!("{{\n\"classname\" \"func_group\"\n{pool}}}\n"))).unwrap();
    let leaf = |p: DVec3| &level.leaves[level.point_leaf(p) as usize];
    let (water, air) = (leaf(DVec3::new(0.0, 0.0, 16.0)), leaf(DVec3::new(0.0, 0.0, 64.0)));
    use sightline::level::Contents;
    assert_eq!((water.contents, air.contents), (Contents::Water, Contents::Empty));
    assert_eq!(water.cluster, air.cluster, "the water's surface split the room's cluster");
    assert_eq!(level.cluster_count(), 1);
}

#[test]
fn of_two_brushes_with_a_side_on_one_plane_the_later_gives_the_face() {
    // A thin brush whose top lies on the floor's top, after the floor brush and before it.
    let thin = cuboid([-80, -80, -8], [80, 80, 0], "LATER");
    let floor_material = |text: &str| {
        let level = compile_text(text).unwrap();
        super::brushmaps::face_along(&level, DVec3::new(8.0, 8.0, 64.0), DVec3::NEG_Z).map(|(m, _)| m)
    };
    let world = |before: &str, after: &str| {
        let mut text = format!("{{\n\"classname\" \"worldspawn\"\n{before}");
        for (min, max) in ROOM_SLABS {
            text.push_str(&cuboid(min, max, "WALL"));
        }
        text + after + "}\n{\n\"classname\" \"info_player_start\"\n\"origin\" \"-40 -40 24\"\n}\n"
    };
    assert_eq!(floor_material(&world("", &thin)).as_deref(), Some("LATER"));
    let first = world(&thin, "");
    assert_eq!(floor_material(&first).as_deref(), Some("WALL"));
}

#[test]
fn a_side_without_its_texture_numbers_is_named_in_the_mappers_terms() {
    let text = room("").replacen("WALL 0 0 0 1 1\n", "WALL 0 0\n", 1);
    let w = warnings_of(&text);
    assert!(
        w.iter().any(|m| m.contains("texture offset, rotation and scale of WALL are missing") && m.contains("side 0")),
        "{w:?}"
    );
    // A number past the coordinate limit is an error at its line and column, not a warning.
    let text = room("").replacen("WALL 0 0 0 1 1\n", "WALL 0 0 0 1e12 1\n", 1);
    let e = sightline::source::quake::parse(&text, Path::new("keys.map")).unwrap_err().to_string();
    assert!(e.contains("keys.map:4:") && e.contains("texture offset, rotation or scale 1e12 of WALL"), "{e}");
}
