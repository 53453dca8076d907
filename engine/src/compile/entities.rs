//! The level keeps a brush map's entities as they are; its point entities also become the
//! level's things, and the player start its eye:
//! `info_player*` starts, `monster_*`, `item_*`/`weapon_*`, `light*`, anything else a
//! decoration. Detail entities (`prop`, `terrain`) are built by [`super::detail`] instead.
//! Entry point: [`place`].

use glam::DVec3;

use super::LevelBuilder;
use crate::level::{PlayerStart, Thing, ThingKind};
use crate::source::map3d::Map3D;

/// A Quake entity's origin is the middle of its 32×32×56 box: its feet are this far below.
const ORIGIN_ABOVE_FEET: f64 = 24.0;
/// The eye is this far above a player start's origin.
const EYE_ABOVE_ORIGIN: f64 = 22.0;

/// What a classname means.
#[must_use]
pub(crate) fn kind_of(classname: &str) -> ThingKind {
    if classname.starts_with("info_player") {
        ThingKind::PlayerStart
    } else if classname.starts_with("monster_") {
        ThingKind::Monster
    } else if classname.starts_with("item_") || classname.starts_with("weapon_") {
        ThingKind::Item
    } else if classname.starts_with("light") {
        ThingKind::Light
    } else {
        ThingKind::Decoration
    }
}

/// Add the point entities as things and set the player start. Returns the things added.
pub(crate) fn place(map: &Map3D, lb: &mut LevelBuilder) -> usize {
    lb.entities = map.entities.clone();
    let before = lb.things.len();
    for e in map.entities.iter().skip(1) {
        if e.classname == "prop" || e.classname == "terrain" {
            continue;
        }
        let Some(o) = e.origin else { continue };
        lb.things.push(Thing {
            kind: kind_of(&e.classname),
            position: o - DVec3::Z * ORIGIN_ABOVE_FEET,
            angle: e.angle,
            radius: 16.0,
            height: 56.0,
            doom_type: 0,
        });
    }
    // No info_player_start (a `.map` may lack one; its parse warned): the first point entity,
    // else the middle of the brushes.
    let start = map.player_start().or_else(|| map.entities.iter().skip(1).find(|e| e.origin.is_some()));
    if let Some(ps) = start {
        let o = ps.origin.unwrap_or_default();
        lb.player_start = PlayerStart { eye: o + DVec3::Z * EYE_ABOVE_ORIGIN, yaw: ps.angle };
    } else {
        let b = map.brushes.iter().filter_map(|brush| crate::source::map3d::polytope_bounds(&brush.sides));
        let b = b.fold(crate::geom::Aabb::EMPTY, |a, b| a.union(&b));
        lb.player_start = PlayerStart { eye: if b.is_empty() { DVec3::ZERO } else { b.center() }, yaw: 0.0 };
    }
    lb.things.len() - before
}
