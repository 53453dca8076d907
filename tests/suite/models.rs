//! Brush models: a brush entity's brushes are a model of its own, out of the world's tree,
//! drawn by every exact method where the map places it exactly as the ray cast meets it, solid
//! for collision, never sealing the world; a trigger is a model neither drawn nor solid, an
//! illusionary one drawn and not solid.

use std::path::Path;

use sightline::collide::trace::{BoxShape, BruteForceTracer, BspTracer, Tracer};
use sightline::compile::{compile, CompileError, CompileOptions};
use sightline::glam::DVec3;
use sightline::level::Level;
use sightline::render::{Camera, Framebuffer, Method, RenderOptions, Renderer, Scene};
use sightline::source::Source;
use sightline::vis::VisMode;

use super::brushmaps::{cuboid, ROOM_SLABS};

/// The test room (inside -64..64 × -64..64 × 0..128) with `extra` entities after the world.
pub(super) fn room(extra: &str) -> String {
    let mut s = String::from("{\n\"classname\" \"worldspawn\"\n");
    for (min, max) in ROOM_SLABS {
        s.push_str(&cuboid(min, max, "WALL"));
    }
    s.push_str("}\n{\n\"classname\" \"info_player_start\"\n\"origin\" \"-40 -40 24\"\n}\n");
    s.push_str(extra);
    s
}

/// A door across the middle of the room (a slab at x 0..8, y -64..64, z 0..96) and a trigger in
/// one corner.
fn door_and_trigger() -> String {
    room(&format!(
        "{{\n\"classname\" \"func_door\"\n\"angle\" \"90\"\n{}}}\n{{\n\"classname\" \"trigger_once\"\n{}}}\n",
        cuboid([0, -64, 0], [8, 64, 96], "DOOR"),
        cuboid([32, 32, 0], [64, 64, 64], "TRIGGER")
    ))
}

pub(super) fn compile_text(text: &str) -> Result<Level, CompileError> {
    let path = Path::new("models.map");
    let (m, w) = sightline::source::quake::parse(text, path).unwrap();
    let options = CompileOptions { vis: VisMode::Fast, ..CompileOptions::default() };
    compile(&Source::Map3D(m), path, &options, w).map(|(l, _)| l)
}

#[test]
fn a_brush_entity_is_a_model_of_its_own_and_a_trigger_is_neither_drawn_nor_solid() {
    let level = compile_text(&door_and_trigger()).unwrap();
    let bare = compile_text(&room("")).unwrap();
    assert_eq!(level.models.len(), 2, "{:?}", level.models);
    let (door, trigger) = (&level.models[0], &level.models[1]);
    assert_eq!(level.entities[door.entity as usize].classname, "func_door");
    assert!(door.drawn && door.solid);
    assert_eq!((door.face_count, door.brush_count), (6, 1), "the door's six sides and its one brush");
    assert_eq!(level.entities[trigger.entity as usize].classname, "trigger_once");
    assert!(!trigger.drawn && !trigger.solid);
    assert_eq!((trigger.face_count, trigger.brush_count), (0, 0));
    // The world is the room's alone: the door neither splits nor removes any of its faces.
    assert_eq!(level.world_faces(), bare.faces.len());
    assert_eq!(level.leaves.len(), bare.leaves.len());
    assert_eq!(level.faces.len(), bare.faces.len() + 6);
    let b = door.bounds;
    assert!(
        (b.min - DVec3::new(0.0, -64.0, 0.0)).length() < 1e-6 && (b.max - DVec3::new(8.0, 64.0, 96.0)).length() < 1e-6
    );
    // Saved and loaded, the same level.
    let back = sightline::level::io::from_bytes(&sightline::level::io::to_bytes(&level)).unwrap();
    assert_eq!(back, level);
}

#[test]
fn every_exact_method_draws_the_model_as_the_ray_cast_meets_it() {
    let scene = Scene::new(compile_text(&door_and_trigger()).unwrap());
    let (w, h) = (160, 100);
    let mut r = Renderer::new();
    let mut checked_door_pixels = 0;
    // From the start side, looking at the door head-on, obliquely, from below its top edge and
    // over it, and from the far side.
    for (x, y, z, yaw, pitch) in [
        (-40.0, -40.0, 46.0, 0.0, 0.0),
        (-50.0, 30.0, 46.0, -30.0, 0.0),
        (-20.0, 0.0, 100.0, 0.0, -30.0),
        (-60.0, -50.0, 120.0, 20.0, -20.0),
        (40.0, 0.0, 46.0, 180.0, 5.0),
    ] {
        let cam = Camera { position: DVec3::new(x, y, z), yaw, pitch, hfov: 90.0 };
        let mut reference = Framebuffer::new(w, h);
        let options = |method| RenderOptions { method, write_ids: true, ..RenderOptions::default() };
        r.render(&scene, &cam, &options(Method::Raycast), &mut reference);
        let door_faces = scene.level.models[0].first_face + 1..=scene.level.models[0].first_face + 6;
        let door_pixels = reference.ids.iter().filter(|id| door_faces.contains(id)).count();
        checked_door_pixels += door_pixels;
        for m in [Method::ZBuffer, Method::FrontToBack, Method::BspPainter] {
            let mut fb = Framebuffer::new(w, h);
            r.render(&scene, &cam, &options(m), &mut fb);
            let diff = fb.color.iter().zip(&reference.color).filter(|(a, b)| a != b).count();
            let ids = fb.ids.iter().zip(&reference.ids).filter(|(a, b)| a != b).count();
            assert!(
                diff == 0 && ids == 0,
                "camera {cam:?}: {} differs from the ray cast in {diff} colours, {ids} faces",
                m.name()
            );
        }
    }
    assert!(checked_door_pixels > 2000, "the cameras saw too little of the door ({checked_door_pixels} pixels)");
}

#[test]
fn a_model_stops_movement_and_a_trigger_does_not() {
    let level = compile_text(&door_and_trigger()).unwrap();
    let shape = BoxShape::new(DVec3::new(-16.0, -16.0, -24.0), DVec3::new(16.0, 16.0, 32.0));
    let through_door = (DVec3::new(-40.0, 0.0, 25.0), DVec3::new(40.0, 0.0, 25.0));
    let into_trigger = (DVec3::new(28.0, 28.0, 25.0), DVec3::new(44.0, 44.0, 25.0));
    for (name, tracer) in [
        ("bsp", &mut BspTracer::new(&level) as &mut dyn Tracer),
        ("brute force", &mut BruteForceTracer { level: &level }),
    ] {
        let t = tracer.trace(through_door.0, through_door.1, &shape);
        assert!(t.hit(), "{name}: walked through the door");
        assert!(
            (t.end.x - -16.0).abs() < 0.1,
            "{name}: stopped at x {} instead of the door's face less the box",
            t.end.x
        );
        let t = tracer.trace(into_trigger.0, into_trigger.1, &shape);
        assert!(!t.hit(), "{name}: the trigger stopped the move at {:?}", t.end);
    }
}

#[test]
fn a_model_does_not_seal_the_world() {
    // The room with its east wall replaced by a door: the world leaks through the doorway.
    let mut text = String::from("{\n\"classname\" \"worldspawn\"\n");
    for (i, (min, max)) in ROOM_SLABS.into_iter().enumerate() {
        if i != 3 {
            text.push_str(&cuboid(min, max, "WALL"));
        }
    }
    text.push_str("}\n{\n\"classname\" \"info_player_start\"\n\"origin\" \"-40 -40 24\"\n}\n");
    text.push_str(&format!("{{\n\"classname\" \"func_door\"\n{}}}\n", cuboid([64, -80, 0], [80, 80, 128], "DOOR")));
    match compile_text(&text) {
        Err(CompileError::Leak(leak)) => assert_eq!(leak.classname, "info_player_start"),
        other => panic!("a door sealed the map: {:?}", other.map(|l| l.models.len())),
    }
}

#[test]
fn an_origin_brush_sets_the_model_origin_and_is_not_drawn() {
    let text = room(&format!(
        "{{\n\"classname\" \"func_door\"\n{}{}}}\n",
        cuboid([0, -64, 0], [8, 64, 96], "DOOR"),
        cuboid([0, 48, 80], [16, 64, 96], "ORIGIN")
    ));
    let level = compile_text(&text).unwrap();
    let door = &level.models[0];
    assert_eq!(door.origin, DVec3::new(8.0, 56.0, 88.0), "the origin brush's centre");
    assert_eq!(level.entities[door.entity as usize].keys.get("origin").map(String::as_str), Some("8 56 88"));
    assert_eq!((door.face_count, door.brush_count), (6, 1), "the origin brush is neither a face nor a brush");
}

#[test]
fn an_illusionary_entity_is_drawn_and_not_solid() {
    for class in ["func_illusionary", "func_detail_illusionary", "func_illusionary_visblocker"] {
        let text = room(&format!("{{\n\"classname\" \"{class}\"\n{}}}\n", cuboid([0, -64, 0], [8, 64, 96], "GRATE")));
        let level = compile_text(&text).unwrap();
        let m = &level.models[0];
        assert!(m.drawn && !m.solid, "{class}: drawn {} solid {}", m.drawn, m.solid);
        assert_eq!((m.face_count, m.brush_count), (6, 0), "{class}: its six sides, no collision brush");
        let shape = BoxShape::new(DVec3::new(-16.0, -16.0, -24.0), DVec3::new(16.0, 16.0, 32.0));
        let t = BspTracer::new(&level).trace(DVec3::new(-40.0, 0.0, 25.0), DVec3::new(40.0, 0.0, 25.0), &shape);
        assert!(!t.hit(), "{class}: stopped the move at {:?}", t.end);
        // Drawn by the exact methods as the ray cast meets it.
        let scene = Scene::new(level);
        let cam = Camera::new(DVec3::new(-40.0, 0.0, 46.0), 0.0, 0.0);
        let mut r = Renderer::new();
        let (mut reference, mut fb) = (Framebuffer::new(160, 100), Framebuffer::new(160, 100));
        r.render(&scene, &cam, &RenderOptions { method: Method::Raycast, ..RenderOptions::default() }, &mut reference);
        let grate = scene.level.models[0].first_face + 1..=scene.level.models[0].first_face + 6;
        let mut ids = Framebuffer::new(160, 100);
        let with_ids = RenderOptions { method: Method::Raycast, write_ids: true, ..RenderOptions::default() };
        r.render(&scene, &cam, &with_ids, &mut ids);
        assert!(ids.ids.iter().filter(|id| grate.contains(id)).count() > 2000, "{class}: not drawn");
        for method in [Method::ZBuffer, Method::FrontToBack, Method::BspPainter] {
            r.render(&scene, &cam, &RenderOptions { method, ..RenderOptions::default() }, &mut fb);
            let diff = reference.color.iter().zip(&fb.color).filter(|(a, b)| a != b).count();
            assert_eq!(diff, 0, "{class}: {} differs from the ray cast in {diff} pixels", method.name());
        }
    }
}
