//! Stage: brush models. Every brush entity that is not part of the world (`func_door`,
//! `func_plat`, `func_button`, `func_wall`, `trigger_*`, …: the brushes `BrushDef::model` marks) becomes
//! a model of its own, as Quake's `models` lump holds one past the world: its faces are its
//! brushes' visible sides (never split or clipped by the world, which was built without them),
//! its collision brushes are its brushes with bevels, and its origin is its `origin` key (set by
//! the reader from an `origin` brush's centre when the entity has one, as qbsp does).
//! Triggers are models that are neither drawn nor solid; illusionary ones (`func_illusionary`,
//! `func_detail_illusionary`, `func_illusionary_visblocker`) are drawn and not solid. Entry
//! point: [`build`].

use glam::DVec3;

use super::brushes::{self, PlaneSet};
use super::collision::{brush_planes, Polytope};
use super::LevelBuilder;
use crate::diag::Warning;
use crate::geom::{area_vector, Aabb};
use crate::level::{Brush, Contents, Face, FaceKind, Model};
use crate::source::map3d::{BrushContents, Map3D};

/// The light a model's face gets until the light stage (as a world brush face's).
const MODEL_FACE_LIGHT: u8 = 160;

#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct ModelStats {
    pub models: usize,
    pub faces: usize,
    pub brushes: usize,
    /// Faces with an alpha-masked (`{`) texture, left out.
    pub fence_faces: usize,
}

/// Quake's spawnflag for "not in skill 1" (`SPAWNFLAG_NOT_MEDIUM`).
const NOT_IN_NORMAL_SKILL: u32 = 512;

/// Is this a brush entity Quake draws but does not collide with?
fn is_illusionary(classname: &str) -> bool {
    matches!(classname, "func_illusionary" | "func_detail_illusionary" | "func_illusionary_visblocker")
}

/// Whether a brush entity's model is `(drawn, solid)`, from its class and `spawnflags` key (the
/// one rule for a compiled map and a read BSP). Not spawned in a normal-skill single-player game
/// (Quake's default, skill 1): neither, as the engine removes it when the map loads; a trigger:
/// neither; illusionary: drawn, not solid.
pub(crate) fn presence(classname: &str, spawnflags: Option<&str>) -> (bool, bool) {
    let flags = spawnflags.and_then(|s| s.trim().parse::<f64>().ok()).map_or(0, |f| f as u32);
    let drawn = flags & NOT_IN_NORMAL_SKILL == 0 && !classname.starts_with("trigger_");
    (drawn, drawn && !is_illusionary(classname))
}

/// Append every brush entity's model to `lb`: faces after the world's, collision brushes after
/// the world's. Call once the world's faces and brushes are all in `lb`.
pub(crate) fn build(
    map: &Map3D,
    planes: &mut PlaneSet,
    lb: &mut LevelBuilder,
    warnings: &mut Vec<Warning>,
) -> ModelStats {
    let mut stats = ModelStats::default();
    let mut entities: Vec<usize> = map.brushes.iter().filter(|b| b.model).map(|b| b.entity).collect();
    entities.sort_unstable();
    entities.dedup();
    for e in entities {
        let entity = &map.entities[e];
        let (drawn, solid) = presence(&entity.classname, entity.keys.get("spawnflags").map(String::as_str));
        let own = Map3D {
            brushes: map.brushes.iter().filter(|b| b.entity == e && b.model).cloned().collect(),
            ..Map3D::default()
        };
        let (brushes, _) = brushes::make_brushes(&own, planes, lb, warnings);
        let (first_face, first_brush) = (lb.faces.len() as u32, lb.brushes.len() as u32);
        let mut bounds = Aabb::EMPTY;
        for b in &brushes {
            bounds = bounds.union(&b.bounds);
            if drawn {
                for s in b.sides.iter().filter(|s| s.visible) {
                    // Alpha-masked (fence) textures are not drawn on brush faces yet: a `{`
                    // face drawn opaque would hide what its transparent texels show.
                    if lb.materials[s.material as usize].name.starts_with('{') {
                        stats.fence_faces += 1;
                        continue;
                    }
                    let plane = *planes.get(s.plane);
                    let mut points = s.winding.points.clone();
                    // Counterclockwise seen from the front, as every face of a level.
                    if area_vector(&points).dot(plane.normal) < 0.0 {
                        points.reverse();
                    }
                    let mut verts: Vec<u32> = Vec::with_capacity(points.len());
                    for p in points {
                        let v = lb.vertex3(p);
                        if verts.last() != Some(&v) {
                            verts.push(v);
                        }
                    }
                    while verts.len() > 1 && verts.first() == verts.last() {
                        verts.pop();
                    }
                    if verts.len() < 3 {
                        continue;
                    }
                    let plane = lb.plane(plane);
                    lb.push_face(plane, &verts, s.material, MODEL_FACE_LIGHT, FaceKind::Brush, Face::MODEL_LEAF);
                }
            }
            let contents = match b.contents {
                BrushContents::Clip => Contents::Clip,
                BrushContents::Sky => Contents::Sky,
                BrushContents::Solid => Contents::Solid,
                _ => continue,
            };
            if !solid {
                continue;
            }
            let poly = Polytope { faces: b.sides.iter().map(|s| (*planes.get(s.plane), s.winding.clone())).collect() };
            let (bp, _) = brush_planes(&poly);
            let first = lb.brush_planes.len() as u32;
            lb.brush_planes.extend_from_slice(&bp);
            lb.brushes.push(Brush { first_plane: first, plane_count: bp.len() as u32, contents, bounds: b.bounds });
        }
        let (face_count, brush_count) = (lb.faces.len() as u32 - first_face, lb.brushes.len() as u32 - first_brush);
        let origin = entity.origin.unwrap_or(DVec3::ZERO);
        lb.models.push(Model {
            entity: e as u32,
            first_face,
            face_count,
            first_brush,
            brush_count,
            bounds,
            origin,
            drawn,
            solid,
        });
        stats.models += 1;
        stats.faces += face_count as usize;
        stats.brushes += brush_count as usize;
    }
    stats
}
