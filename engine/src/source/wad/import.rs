//! Import a Doom map into the native 2D model. Doom's data has real-world defects; what can be
//! repaired is repaired with a warning naming the linedef or sector, the rest is refused.
//!
//! Repairs: a linedef with no front (right) side but a back side is flipped; one with neither is
//! dropped; zero-length linedefs and exact duplicates are dropped. Tolerated with a warning:
//! sectors whose boundary does not close (Doom draws them anyway). Refused: no player 1 start.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use super::textures::{average_colours, load_art, sky_texture_name};
use super::{DoomMap, Wad, WadError, WadErrorKind, NO_SIDE};
use crate::diag::{Location, Warning};
use crate::level::entities::Entity;
use crate::source::map2d::{Linedef, Map2D, MaterialColour, Sector, Sidedef, Thing, ThingKind, MAP2D_VERSION};

/// Kind and size (radius, height) of a Doom thing type.
#[must_use]
pub fn thing_class(doom_type: u16) -> (ThingKind, f64, f64) {
    match doom_type {
        1 => (ThingKind::PlayerStart, 16.0, 56.0),
        2..=4 | 11 => (ThingKind::Other, 16.0, 56.0),
        7 => (ThingKind::Monster, 128.0, 100.0),
        16 => (ThingKind::Monster, 40.0, 110.0),
        67 => (ThingKind::Monster, 48.0, 64.0),
        68 => (ThingKind::Monster, 64.0, 64.0),
        69 | 3003 => (ThingKind::Monster, 24.0, 64.0),
        58 | 3002 => (ThingKind::Monster, 30.0, 56.0),
        71 | 3005 => (ThingKind::Monster, 31.0, 56.0),
        3006 => (ThingKind::Monster, 16.0, 56.0),
        9 | 64 | 65 | 66 | 84 | 3001 | 3004 | 72 | 88 | 89 => (ThingKind::Monster, 20.0, 56.0),
        34 | 35 | 44..=47 | 55..=57 | 70 | 85 | 86 | 2028 => (ThingKind::Light, 16.0, 48.0),
        5 | 6 | 8 | 13 | 17 | 38..=40 | 82 | 83 | 2001..=2027 | 2029..=2034 | 2036..=2049 => {
            (ThingKind::Item, 20.0, 16.0)
        }
        _ => (ThingKind::Decoration, 16.0, 48.0),
    }
}

/// Linedef flags: the upper texture is not pegged to the back ceiling.
const ML_DONTPEGTOP: u16 = 8;
/// Linedef flags: the lower texture is not pegged to the back floor.
const ML_DONTPEGBOTTOM: u16 = 16;

/// How doors are imported.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Doors {
    /// Open, as a player opens them (the ceiling at the lowest neighbouring ceiling − 4): our
    /// levels are static, and shut doors would wall off most of a map.
    #[default]
    Open,
    /// As drawn (shut doors are solid).
    AsDrawn,
}

/// Doom linedef specials that open a door: on the door's own line (its back sector is the door)...
const MANUAL_DOORS: [i16; 10] = [1, 26, 27, 28, 31, 32, 33, 34, 117, 118];
/// ...and by tag (every sector with the line's tag).
const TAGGED_DOORS: [i16; 22] =
    [2, 4, 29, 46, 61, 63, 86, 90, 99, 103, 105, 108, 109, 111, 112, 114, 115, 133, 134, 135, 136, 137];

/// Convert a map read from `wad` into a [`Map2D`], with the repairs it needed as warnings.
/// Material colours are the average colours of the WAD's textures and flats where it has them.
/// Doors are drawn open.
pub fn import(wad: &Wad, map: &DoomMap) -> Result<(Map2D, Vec<Warning>), WadError> {
    import_with(wad, map, Doors::Open)
}

/// [`import`] with a choice of how doors are drawn.
pub fn import_with(wad: &Wad, map: &DoomMap, doors: Doors) -> Result<(Map2D, Vec<Warning>), WadError> {
    let (mut m, _, mut warnings) = import_geometry(wad, map)?;
    if doors == Doors::Open {
        let opened = open_doors(map, &mut m);
        if opened > 0 {
            warnings.push(Warning {
                location: Location::file(&wad.path).element(map.name.clone()),
                message: format!(
                    "{opened} door sector(s) drawn open (static geometry; pass --closed-doors to keep them shut as the map draws them)"
                ),
            });
        }
    }
    let mut names: BTreeSet<String> = BTreeSet::new();
    for l in &m.lines {
        for s in std::iter::once(&l.front).chain(l.back.as_ref()) {
            for n in [&s.upper, &s.middle, &s.lower] {
                if !n.is_empty() && n != "-" {
                    names.insert(n.clone());
                }
            }
        }
    }
    for s in &m.sectors {
        names.insert(s.floor_material.clone());
        names.insert(s.ceiling_material.clone());
    }
    m.materials =
        average_colours(wad, &names).into_iter().map(|(k, [r, g, b])| (k, MaterialColour { r, g, b })).collect();
    let types: BTreeSet<u16> = m.things.iter().filter_map(|t| t.doom_type).collect();
    let masked: BTreeSet<String> = m
        .lines
        .iter()
        .filter(|l| l.back.is_some())
        .flat_map(|l| std::iter::once(&l.front).chain(&l.back))
        .map(|s| s.middle.to_ascii_uppercase())
        .filter(|n| !n.is_empty() && n != "-")
        .collect();
    m.art = load_art(wad, &names, &sky_texture_name(&map.name), &types, &masked).map(std::sync::Arc::new);
    Ok((m, warnings))
}

/// A map's geometry, each line's origin (its linedef, flipped or not), and the warnings.
pub type Geometry = (Map2D, Vec<(u32, bool)>, Vec<Warning>);

/// The geometry of the import alone (no colours), with each line's origin: the WAD linedef it
/// came from and whether it was flipped.
pub fn import_geometry(wad: &Wad, map: &DoomMap) -> Result<Geometry, WadError> {
    let file = wad.path.as_path();
    let mut warnings = Vec::new();
    let warn = |warnings: &mut Vec<Warning>, element: String, message: String| {
        warnings.push(Warning { location: Location::file(file).element(format!("{} {element}", map.name)), message });
    };
    let vertices: Vec<(f64, f64)> = map.vertexes.iter().map(|&(x, y)| (f64::from(x), f64::from(y))).collect();
    let side = |i: u16| {
        let s = &map.sidedefs[i as usize];
        Sidedef {
            sector: u32::from(s.sector),
            upper: s.upper.clone(),
            middle: s.middle.clone(),
            lower: s.lower.clone(),
            x_offset: f64::from(s.x_offset),
            y_offset: f64::from(s.y_offset),
        }
    };
    let mut lines = Vec::with_capacity(map.linedefs.len());
    let mut origin = Vec::with_capacity(map.linedefs.len());
    let mut seen: BTreeSet<(u16, u16)> = BTreeSet::new();
    let (mut flipped, mut dropped) = (0usize, 0usize);
    for (i, l) in map.linedefs.iter().enumerate() {
        let (mut v1, mut v2, mut right, mut left) = (l.v1, l.v2, l.right, l.left);
        let flip = right == NO_SIDE;
        if right == NO_SIDE {
            if left == NO_SIDE {
                warn(&mut warnings, format!("linedef {i}"), "has no sidedefs; dropped".into());
                dropped += 1;
                continue;
            }
            std::mem::swap(&mut v1, &mut v2);
            std::mem::swap(&mut right, &mut left);
            flipped += 1;
            if flipped <= 10 {
                warn(&mut warnings, format!("linedef {i}"), "has a back side but no front side; flipped it".into());
            }
        }
        if vertices[v1 as usize] == vertices[v2 as usize] {
            warn(
                &mut warnings,
                format!("linedef {i}"),
                format!("zero length (vertices {v1} and {v2} coincide); dropped"),
            );
            dropped += 1;
            continue;
        }
        if !seen.insert((v1.min(v2), v1.max(v2))) {
            warn(
                &mut warnings,
                format!("linedef {i}"),
                format!("duplicates an earlier linedef between vertices {v1} and {v2}; dropped"),
            );
            dropped += 1;
            continue;
        }
        origin.push((i as u32, flip));
        lines.push(Linedef {
            v1: u32::from(v1),
            v2: u32::from(v2),
            front: side(right),
            back: (left != NO_SIDE).then(|| side(left)),
            upper_unpegged: l.flags & ML_DONTPEGTOP != 0,
            lower_unpegged: l.flags & ML_DONTPEGBOTTOM != 0,
        });
    }
    if flipped > 10 {
        warn(&mut warnings, "linedefs".into(), format!("{flipped} linedefs in all were flipped"));
    }

    let sectors: Vec<Sector> = map
        .sectors
        .iter()
        .map(|s| Sector {
            floor: f64::from(s.floor),
            ceiling: f64::from(s.ceiling.max(s.floor)),
            light: s.light.clamp(0, 255) as u8,
            floor_material: s.floor_flat.clone(),
            ceiling_material: s.ceiling_flat.clone(),
        })
        .collect();
    for (i, s) in map.sectors.iter().enumerate() {
        if s.ceiling < s.floor {
            warn(
                &mut warnings,
                format!("sector {i}"),
                format!("ceiling {} below floor {}; raised to the floor", s.ceiling, s.floor),
            );
        }
    }

    let things: Vec<Thing> = map
        .things
        .iter()
        .map(|t| {
            let (kind, radius, height) = thing_class(t.kind);
            Thing {
                kind,
                x: f64::from(t.x),
                y: f64::from(t.y),
                angle: f64::from(t.angle),
                doom_type: Some(t.kind),
                radius,
                height,
            }
        })
        .collect();
    let starts: Vec<usize> = (0..things.len()).filter(|&i| things[i].kind == ThingKind::PlayerStart).collect();
    let Some(&start) = starts.last() else {
        return Err(WadError {
            file: file.to_path_buf(),
            kind: WadErrorKind::Invalid { map: map.name.clone(), message: "no player 1 start (thing type 1)".into() },
        });
    };
    if starts.len() > 1 {
        warn(
            &mut warnings,
            format!("things[{start}]"),
            format!(
                "{} player 1 starts (things {}); the player starts at the last, as in Doom (the others are voodoo dolls)",
                starts.len(),
                starts.iter().map(ToString::to_string).collect::<Vec<_>>().join(", ")
            ),
        );
    }

    let m = Map2D {
        version: MAP2D_VERSION,
        name: map.name.clone(),
        vertices,
        sectors,
        lines,
        things,
        materials: BTreeMap::new(),
        textures: Vec::new(),
        art: None,
        entities: doom_entities(map, file),
    };

    let (sx, sy) = (m.things[start].x, m.things[start].y);
    if m.sector_at(glam::DVec2::new(sx, sy)).is_none() {
        return Err(WadError {
            file: file.to_path_buf(),
            kind: WadErrorKind::Invalid {
                map: map.name.clone(),
                message: format!("the player 1 start (things[{start}] at {sx}, {sy}) is outside every sector"),
            },
        });
    }

    // Doom tolerates sectors that do not close; say which, once.
    let open: Vec<usize> = m
        .sector_boundaries()
        .iter()
        .enumerate()
        .filter(|(_, edges)| {
            let mut bal: BTreeMap<u32, i32> = BTreeMap::new();
            for e in edges.iter() {
                *bal.entry(e.from).or_default() += 1;
                *bal.entry(e.to).or_default() -= 1;
            }
            bal.values().any(|&b| b != 0)
        })
        .map(|(i, _)| i)
        .collect();
    if !open.is_empty() {
        let list: Vec<String> = open.iter().take(12).map(ToString::to_string).collect();
        warn(
            &mut warnings,
            "sectors".into(),
            format!(
                "{} sector(s) do not close ({}{}); compiled as drawn",
                open.len(),
                list.join(", "),
                if open.len() > 12 { ", ..." } else { "" }
            ),
        );
    }
    let _ = dropped;
    Ok((m, origin, warnings))
}

/// What a game runs a Doom map by, as entities (see `level::entities`), with the WAD's own
/// indices: every thing (`doom_thing`), every line with a special (`doom_line`) and every sector
/// with a tag or a special (`doom_sector`).
fn doom_entities(map: &DoomMap, file: &Path) -> Vec<Entity> {
    let at = |what: String| Location::file(file).element(format!("{} {what}", map.name));
    let kv = |pairs: Vec<(&str, String)>| pairs.into_iter().map(|(k, v)| (k.to_string(), v)).collect::<Vec<_>>();
    let mut out = Vec::new();
    for (i, t) in map.things.iter().enumerate() {
        let keys = kv(vec![
            ("thing", i.to_string()),
            ("type", t.kind.to_string()),
            ("x", t.x.to_string()),
            ("y", t.y.to_string()),
            ("angle", t.angle.to_string()),
            ("flags", t.flags.to_string()),
        ]);
        let mut e = Entity::with_keys("doom_thing", keys, at(format!("thing {i}")));
        e.origin = Some(glam::DVec3::new(f64::from(t.x), f64::from(t.y), 0.0));
        e.angle = f64::from(t.angle);
        out.push(e);
    }
    let side_sector = |s: u16| -> String {
        map.sidedefs.get(usize::from(s)).map_or_else(|| "-1".to_string(), |d| d.sector.to_string())
    };
    for (i, l) in map.linedefs.iter().enumerate().filter(|(_, l)| l.special != 0) {
        let keys = kv(vec![
            ("linedef", i.to_string()),
            ("special", l.special.to_string()),
            ("tag", l.tag.to_string()),
            ("flags", l.flags.to_string()),
            ("v1", l.v1.to_string()),
            ("v2", l.v2.to_string()),
            ("front_sector", side_sector(l.right)),
            ("back_sector", if l.left == NO_SIDE { "-1".to_string() } else { side_sector(l.left) }),
        ]);
        out.push(Entity::with_keys("doom_line", keys, at(format!("linedef {i}"))));
    }
    for (i, s) in map.sectors.iter().enumerate().filter(|(_, s)| s.tag != 0 || s.special != 0) {
        let keys = kv(vec![
            ("sector", i.to_string()),
            ("tag", s.tag.to_string()),
            ("special", s.special.to_string()),
            ("floor", s.floor.to_string()),
            ("ceiling", s.ceiling.to_string()),
            ("light", s.light.to_string()),
        ]);
        out.push(Entity::with_keys("doom_sector", keys, at(format!("sector {i}"))));
    }
    out
}

/// Raise every shut door's ceiling to 4 below the lowest ceiling around it; returns how many.
fn open_doors(map: &DoomMap, m: &mut Map2D) -> usize {
    let mut door = vec![false; m.sectors.len()];
    for l in &map.linedefs {
        if MANUAL_DOORS.contains(&l.special) && l.left != NO_SIDE {
            door[map.sidedefs[l.left as usize].sector as usize] = true;
        }
        if TAGGED_DOORS.contains(&l.special) && l.tag != 0 {
            for (i, s) in map.sectors.iter().enumerate() {
                if s.tag == l.tag {
                    door[i] = true;
                }
            }
        }
    }
    // Neighbours through two-sided lines.
    let mut lowest = vec![f64::INFINITY; m.sectors.len()];
    for l in &m.lines {
        if let Some(b) = &l.back {
            let (f, k) = (l.front.sector as usize, b.sector as usize);
            lowest[f] = lowest[f].min(m.sectors[k].ceiling);
            lowest[k] = lowest[k].min(m.sectors[f].ceiling);
        }
    }
    let mut opened = 0;
    for (i, s) in m.sectors.iter_mut().enumerate() {
        if door[i] && s.ceiling - s.floor < 8.0 && lowest[i].is_finite() && lowest[i] - 4.0 > s.floor {
            s.ceiling = lowest[i] - 4.0;
            opened += 1;
        }
    }
    opened
}

/// Read and import one map of a WAD file.
pub fn load_wad_map(path: &Path, map: &str) -> Result<(Map2D, Vec<Warning>), WadError> {
    let wad = Wad::open(path)?;
    let dm = wad.read_map(map)?;
    import(&wad, &dm)
}
