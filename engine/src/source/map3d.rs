//! 3D brush maps: the common model (convex brushes as planes, a material per side, contents,
//! detail; entities with their key/values) and the native RON format (`Map3D`). Quake `.map`
//! files are read into the same model by [`super::quake`]. Format reference: `docs/map3d-format.md`.

use std::collections::BTreeMap;
use std::path::Path;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::ron_locate::RonIndex;
use super::{Invalid, SourceError};
use crate::diag::{Location, Warning};
use crate::geom::Plane;

pub const MAP3D_VERSION: u32 = 1;
/// Coordinates beyond this are refused (as for 2D maps).
pub const MAX_COORDINATE: f64 = 1.0e9;

/// What a brush is made of.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum BrushContents {
    #[default]
    Solid,
    /// Solid and drawn as sky.
    Sky,
    /// Non-solid volumes.
    Water,
    Slime,
    Lava,
    /// Blocks movement, not drawn.
    Clip,
}

impl BrushContents {
    /// The name used in messages.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            BrushContents::Solid => "solid",
            BrushContents::Sky => "sky",
            BrushContents::Water => "water",
            BrushContents::Slime => "slime",
            BrushContents::Lava => "lava",
            BrushContents::Clip => "clip",
        }
    }

    #[must_use]
    pub fn is_liquid(self) -> bool {
        matches!(self, BrushContents::Water | BrushContents::Slime | BrushContents::Lava)
    }
}

/// One side of a brush: its plane (normal pointing out of the brush) and material.
#[derive(Clone, Debug, PartialEq)]
pub struct SideDef {
    pub plane: Plane,
    pub material: String,
    /// False for `skip`-like sides that are never drawn.
    pub visible: bool,
    /// The texture's axes on this side (`None`: Quake's default for the plane).
    pub axes: Option<TexAxes>,
}

/// Texture axes of a brush side, in texels: `u = s·p + s[3]`, `v = t·p + t[3]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TexAxes {
    pub s: [f64; 4],
    pub t: [f64; 4],
}

/// qbsp's `baseaxis`: per axis-aligned orientation, the normal and the texture's s and t axes.
const BASE_AXES: [[[f64; 3]; 3]; 6] = [
    [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]],
    [[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]],
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]],
    [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]],
    [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]],
    [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]],
];

impl TexAxes {
    /// The standard format's `xoff yoff rotation xscale yscale` on a side of `normal`, as qbsp
    /// turns them into texture vectors (`TextureAxisFromPlane`, then the rotation).
    #[must_use]
    pub fn standard(normal: DVec3, shift: [f64; 2], rotation: f64, scale: [f64; 2]) -> TexAxes {
        let mut best = 0;
        let mut best_dot = 0.0;
        for (i, b) in BASE_AXES.iter().enumerate() {
            let d = normal.dot(DVec3::from(b[0]));
            if d > best_dot {
                best_dot = d;
                best = i;
            }
        }
        let mut vecs = [BASE_AXES[best][1], BASE_AXES[best][2]];
        // The right angles exactly, as qbsp special-cases them.
        let (sinv, cosv) = if rotation == 0.0 {
            (0.0, 1.0)
        } else if rotation == 90.0 {
            (1.0, 0.0)
        } else if rotation == 180.0 {
            (0.0, -1.0)
        } else if rotation == 270.0 {
            (-1.0, 0.0)
        } else {
            rotation.to_radians().sin_cos()
        };
        let sv = vecs[0].iter().position(|&c| c != 0.0).unwrap_or(0);
        let tv = vecs[1].iter().position(|&c| c != 0.0).unwrap_or(0);
        for v in &mut vecs {
            let (a, b) = (v[sv], v[tv]);
            v[sv] = cosv * a - sinv * b;
            v[tv] = sinv * a + cosv * b;
        }
        let sc = |k: f64| if k == 0.0 || !k.is_finite() { 1.0 } else { k };
        let (sx, sy) = (sc(scale[0]), sc(scale[1]));
        TexAxes {
            s: [vecs[0][0] / sx, vecs[0][1] / sx, vecs[0][2] / sx, shift[0]],
            t: [vecs[1][0] / sy, vecs[1][1] / sy, vecs[1][2] / sy, shift[1]],
        }
    }

    /// Valve 220's `[ux uy uz uoff] [vx vy vz voff] rotation xscale yscale`.
    #[must_use]
    pub fn valve(u: [f64; 4], v: [f64; 4], scale: [f64; 2]) -> TexAxes {
        let sc = |k: f64| if k == 0.0 || !k.is_finite() { 1.0 } else { k };
        let (sx, sy) = (sc(scale[0]), sc(scale[1]));
        TexAxes { s: [u[0] / sx, u[1] / sx, u[2] / sx, u[3]], t: [v[0] / sy, v[1] / sy, v[2] / sy, v[3]] }
    }
}

/// A convex brush: the intersection of the back sides of its side planes.
#[derive(Clone, Debug, PartialEq)]
pub struct BrushDef {
    pub sides: Vec<SideDef>,
    pub contents: BrushContents,
    /// Detail brushes do not split the visibility (cluster) tree.
    pub detail: bool,
    /// Solid and sky brushes that seal the map against the void (structural brushes do;
    /// `func_detail` does not, as in ericw-tools, nor do brush models).
    pub seals: bool,
    /// A brush model's brush (a brush entity's that is not part of the world: doors, triggers,
    /// `func_wall`, …), built as a model of its own rather than into the world's tree.
    pub model: bool,
    /// Entity the brush came from (0 = the world).
    pub entity: usize,
    /// Where it was defined.
    pub location: Location,
}

/// An entity (the level keeps them as the source has them: `level::entities`).
pub use crate::level::entities::Entity;

/// A curved patch: a grid of `width` × `height` control points (both odd, at least 3), read as
/// biquadratic Bézier pieces sharing their edge rows, as Quake III's curves. Detail geometry:
/// never in the BSP, not solid; drawn from both sides through the depth buffer at a
/// tessellation level chosen by screen-space error (`lod::patch`).
#[derive(Clone, Debug, PartialEq)]
pub struct PatchDef {
    pub width: usize,
    pub height: usize,
    /// Row-major: `points[row * width + column]`.
    pub points: Vec<DVec3>,
    pub material: String,
    pub location: Location,
}

/// A brush map of any source format.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Map3D {
    pub name: String,
    pub brushes: Vec<BrushDef>,
    /// Curved patches (the native format only).
    pub patches: Vec<PatchDef>,
    pub entities: Vec<Entity>,
    /// Colours given to material names (others get one derived from the name).
    pub colours: BTreeMap<String, [u8; 3]>,
    /// The textures the map's `wad` key names, when they were found (see `source::wad2`).
    pub art: Option<std::sync::Arc<crate::source::art::QuakeArt>>,
}

/// The bounds of the volume behind every side's plane (None when it is empty).
pub(crate) fn polytope_bounds(sides: &[SideDef]) -> Option<crate::geom::Aabb> {
    let mut bounds = crate::geom::Aabb::EMPTY;
    for (i, s) in sides.iter().enumerate() {
        let mut w = Some(crate::geom::Winding::base_for_plane(&s.plane, 1.0e6));
        for (j, o) in sides.iter().enumerate() {
            if i != j {
                w = w.and_then(|w| w.split(&o.plane).1);
            }
        }
        if let Some(w) = w {
            bounds = bounds.union(&w.bounds());
        }
    }
    (!bounds.is_empty()).then_some(bounds)
}

impl Map3D {
    /// The first `info_player_start` (or, failing that, a deathmatch start).
    #[must_use]
    pub fn player_start(&self) -> Option<&Entity> {
        self.entities
            .iter()
            .find(|e| e.classname == "info_player_start" && e.origin.is_some())
            .or_else(|| self.entities.iter().find(|e| e.classname.starts_with("info_player") && e.origin.is_some()))
    }
}

// --- The native RON format ---------------------------------------------------------------------

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, rename = "Map3D")]
pub struct RonMap3D {
    pub version: u32,
    #[serde(default)]
    pub name: String,
    /// Colours for material names, `"NAME": (r, g, b)`; other names get a colour from their name.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub materials: BTreeMap<String, (u8, u8, u8)>,
    pub brushes: Vec<RonBrush>,
    /// Curved patches (biquadratic Bézier control grids).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub patches: Vec<RonPatch>,
    #[serde(default)]
    pub entities: Vec<RonEntity>,
}

/// `Patch(width: 3, height: 3, points: [(x, y, z), …], material: "NAME")`: `width` × `height`
/// control points, row-major, both odd and at least 3 (see [`PatchDef`]).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, rename = "Patch")]
pub struct RonPatch {
    pub width: usize,
    pub height: usize,
    pub points: Vec<(f64, f64, f64)>,
    #[serde(default)]
    pub material: String,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, rename = "Brush")]
pub struct RonBrush {
    #[serde(default, skip_serializing_if = "is_solid")]
    pub contents: BrushContents,
    #[serde(default, skip_serializing_if = "is_false")]
    pub detail: bool,
    /// Whether the brush seals the map (default: yes).
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub seals: bool,
    /// An axis-aligned box; `sides` may add more planes (or give them all).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cuboid: Option<RonCuboid>,
    /// Planes or point triples.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sides: Vec<RonSide>,
}

fn is_solid(c: &BrushContents) -> bool {
    *c == BrushContents::Solid
}
fn is_false(b: &bool) -> bool {
    !*b
}
fn is_true(b: &bool) -> bool {
    *b
}

#[derive(Clone, Debug, Deserialize, Serialize)]
pub enum RonSide {
    /// `normal · p = dist`, normal pointing out of the brush.
    Plane { normal: (f64, f64, f64), dist: f64, material: String },
    /// Three points on the plane, clockwise seen from outside the brush (Quake's order): the
    /// normal is `(a − b) × (c − b)`.
    Points { a: (f64, f64, f64), b: (f64, f64, f64), c: (f64, f64, f64), material: String },
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, rename = "Cuboid")]
pub struct RonCuboid {
    pub min: (f64, f64, f64),
    pub max: (f64, f64, f64),
    pub material: String,
    /// Materials of the top (+Z) and bottom (−Z) faces, if they differ.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub top: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bottom: Option<String>,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, rename = "Entity")]
pub struct RonEntity {
    pub classname: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<(f64, f64, f64)>,
    #[serde(default, skip_serializing_if = "is_zero")]
    pub angle: f64,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub keys: BTreeMap<String, String>,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

fn yes() -> bool {
    true
}

fn v3(t: (f64, f64, f64)) -> DVec3 {
    DVec3::new(t.0, t.1, t.2)
}

/// The plane through three points, normal by Quake's rule: `(a − b) × (c − b)`.
#[must_use]
pub fn plane_from_points(a: DVec3, b: DVec3, c: DVec3) -> Option<Plane> {
    let n = (a - b).cross(c - b);
    let n = n.try_normalize()?;
    Some(snap_plane(Plane::new(n, n.dot(b))))
}

/// Snap nearly axial normals to exact axes and near-integer distances to integers, so the same
/// plane written by different brushes compares equal.
#[must_use]
pub fn snap_plane(p: Plane) -> Plane {
    let mut n = p.normal;
    for axis in 0..3 {
        if (n[axis].abs() - 1.0).abs() < 1e-9 {
            n = DVec3::ZERO;
            n[axis] = p.normal[axis].signum();
            break;
        }
    }
    let n = n.normalize();
    let mut d = if n == p.normal { p.dist } else { n.dot(p.normal * p.dist) };
    if (d - d.round()).abs() < 1e-6 {
        d = d.round();
    }
    Plane::new(n, d)
}

/// Is a material name a special one, and what does it mean?
#[must_use]
pub fn material_role(name: &str) -> MaterialRole {
    let n = name.to_ascii_lowercase();
    if n == "clip" {
        MaterialRole::Clip
    } else if n == "skip" || n.starts_with("hint") || n == "origin" || n == "trigger" {
        MaterialRole::Invisible
    } else if n.starts_with("sky") {
        MaterialRole::Sky
    } else if n.starts_with('*') {
        if n.contains("lava") {
            MaterialRole::Liquid(BrushContents::Lava)
        } else if n.contains("slime") {
            MaterialRole::Liquid(BrushContents::Slime)
        } else {
            MaterialRole::Liquid(BrushContents::Water)
        }
    } else {
        MaterialRole::Normal
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MaterialRole {
    Normal,
    Invisible,
    Clip,
    Sky,
    Liquid(BrushContents),
}

impl RonMap3D {
    /// Convert to the common model. `locate(i)` gives the place of `brushes[i]`.
    pub fn into_map(self, path: &Path, index: &RonIndex) -> Result<(Map3D, Vec<Warning>), SourceError> {
        let locate = |field: &str, i: usize| {
            let mut loc = Location::file(path).element(format!("{field}[{i}]"));
            loc.line_col = index.element(field, i);
            loc
        };
        let err = |loc: Location, kind: Invalid| Err(SourceError::Invalid { location: Box::new(loc), kind });
        if self.version != MAP3D_VERSION {
            let mut loc = Location::file(path).element("version");
            loc.line_col = index.field("version");
            return err(loc, Invalid::UnsupportedVersion { found: self.version, supported: MAP3D_VERSION });
        }
        let finite = |v: f64| v.is_finite() && v.abs() <= MAX_COORDINATE;
        let mut brushes = Vec::with_capacity(self.brushes.len());
        for (i, b) in self.brushes.into_iter().enumerate() {
            let loc = locate("brushes", i);
            let mut sides = Vec::new();
            if let Some(c) = &b.cuboid {
                for v in [c.min.0, c.min.1, c.min.2, c.max.0, c.max.1, c.max.2] {
                    if !finite(v) {
                        return err(loc, Invalid::BadCoordinate { value: v, limit: MAX_COORDINATE });
                    }
                }
                let (lo, hi) = (v3(c.min), v3(c.max));
                for axis in 0..3 {
                    for (sign, d) in [(1.0, hi[axis]), (-1.0, -lo[axis])] {
                        let mut n = DVec3::ZERO;
                        n[axis] = sign;
                        let material = match (axis, sign > 0.0) {
                            (2, true) => c.top.clone().unwrap_or_else(|| c.material.clone()),
                            (2, false) => c.bottom.clone().unwrap_or_else(|| c.material.clone()),
                            _ => c.material.clone(),
                        };
                        let visible = material_role(&material) != MaterialRole::Invisible;
                        sides.push(SideDef { plane: Plane::new(n, d), material, visible, axes: None });
                    }
                }
            }
            for (k, s) in b.sides.iter().enumerate() {
                let (plane, material) = match s {
                    RonSide::Plane { normal, dist, material } => {
                        for v in [normal.0, normal.1, normal.2, *dist] {
                            if !finite(v) {
                                return err(loc, Invalid::BadCoordinate { value: v, limit: MAX_COORDINATE });
                            }
                        }
                        let n = v3(*normal);
                        let Some(u) = n.try_normalize() else {
                            return err(
                                loc.clone().element(format!("brushes[{i}].sides[{k}]")),
                                Invalid::Syntax("the side's normal is zero".into()),
                            );
                        };
                        (snap_plane(Plane::new(u, *dist / n.length())), material.clone())
                    }
                    RonSide::Points { a, b, c, material } => {
                        for v in [a.0, a.1, a.2, b.0, b.1, b.2, c.0, c.1, c.2] {
                            if !finite(v) {
                                return err(loc, Invalid::BadCoordinate { value: v, limit: MAX_COORDINATE });
                            }
                        }
                        match plane_from_points(v3(*a), v3(*b), v3(*c)) {
                            Some(p) => (p, material.clone()),
                            None => {
                                // Degenerate (collinear points): dropped by the brush check with a warning.
                                (Plane::new(DVec3::ZERO, 0.0), material.clone())
                            }
                        }
                    }
                };
                let visible = material_role(&material) != MaterialRole::Invisible;
                sides.push(SideDef { plane, material, visible, axes: None });
            }
            brushes.push(BrushDef {
                sides,
                contents: b.contents,
                detail: b.detail,
                seals: b.seals,
                model: false,
                entity: 0,
                location: loc,
            });
        }
        let mut patches = Vec::with_capacity(self.patches.len());
        for (i, p) in self.patches.into_iter().enumerate() {
            let loc = locate("patches", i);
            let odd = |n: usize| n >= 3 && n % 2 == 1 && n <= 65;
            if !odd(p.width) || !odd(p.height) {
                return err(
                    loc,
                    Invalid::Syntax(format!(
                        "a patch is {}x{} control points; each side must be odd, 3 to 65",
                        p.width, p.height
                    )),
                );
            }
            if p.points.len() != p.width * p.height {
                return err(
                    loc,
                    Invalid::Syntax(format!(
                        "a {}x{} patch needs {} control points, it has {}",
                        p.width,
                        p.height,
                        p.width * p.height,
                        p.points.len()
                    )),
                );
            }
            for q in &p.points {
                for v in [q.0, q.1, q.2] {
                    if !finite(v) {
                        return err(loc, Invalid::BadCoordinate { value: v, limit: MAX_COORDINATE });
                    }
                }
            }
            patches.push(PatchDef {
                width: p.width,
                height: p.height,
                points: p.points.into_iter().map(v3).collect(),
                material: p.material,
                location: loc,
            });
        }
        let mut entities = Vec::with_capacity(self.entities.len() + 1);
        entities.push(Entity { classname: "worldspawn".into(), location: Location::file(path), ..Entity::default() });
        for (i, e) in self.entities.into_iter().enumerate() {
            if let Some(o) = e.origin {
                for v in [o.0, o.1, o.2] {
                    if !finite(v) {
                        return err(locate("entities", i), Invalid::BadCoordinate { value: v, limit: MAX_COORDINATE });
                    }
                }
            }
            if !(e.angle.is_finite() && e.angle.abs() <= MAX_COORDINATE) {
                return err(locate("entities", i), Invalid::BadCoordinate { value: e.angle, limit: MAX_COORDINATE });
            }
            if e.classname == "worldspawn" {
                // The map's own keys (minimum light, sun): merged into the one worldspawn, which
                // always comes first, as in a Quake `.map`.
                entities[0].keys.extend(e.keys);
                entities[0].location = locate("entities", i);
                continue;
            }
            entities.push(Entity {
                classname: e.classname,
                origin: e.origin.map(v3),
                angle: e.angle,
                keys: e.keys,
                location: locate("entities", i),
            });
        }
        let colours = self.materials.iter().map(|(k, &(r, g, b))| (k.clone(), [r, g, b])).collect();
        let map = Map3D { name: self.name, brushes, patches, entities, colours, art: None };
        if map.player_start().is_none() {
            let mut loc = Location::file(path).element("entities");
            loc.line_col = index.field("entities");
            return err(loc, Invalid::NoPlayerStartEntity);
        }
        Ok((map, Vec::new()))
    }
}

impl RonMap3D {
    /// The map as RON text, as the generator writes it (`from_ron` reads it back).
    #[must_use]
    pub fn to_ron(&self) -> String {
        let cfg = ron::ser::PrettyConfig::new()
            .depth_limit(2)
            .separate_tuple_members(false)
            .enumerate_arrays(false)
            .struct_names(true)
            .extensions(ron::extensions::Extensions::IMPLICIT_SOME);
        let body = ron::ser::to_string_pretty(self, cfg).unwrap_or_default();
        format!(
            "// Generated by tools/mapgen/src/gen3d.rs (`cargo run --example gen-maps`); format: docs/map3d-format.md.\n{body}\n"
        )
    }
}

/// Parse a native 3D map.
pub fn from_ron(text: &str, path: &Path) -> Result<(Map3D, Vec<Warning>), SourceError> {
    let options = ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    let m: RonMap3D = options.from_str(text).map_err(|e| SourceError::syntax(path, &e))?;
    let index = RonIndex::scan(text);
    m.into_map(path, &index)
}

#[cfg(test)]
mod tex_axes_tests {
    use super::*;

    #[test]
    fn standard_axes_follow_qbsps_base_axes_rotation_and_scale() {
        // A floor: s along +x, t along −y.
        let a = TexAxes::standard(DVec3::Z, [8.0, 4.0], 0.0, [1.0, 1.0]);
        assert_eq!(a.s, [1.0, 0.0, 0.0, 8.0]);
        assert_eq!(a.t, [0.0, -1.0, 0.0, 4.0]);
        // A wall facing +x: s along +y, t down.
        let a = TexAxes::standard(DVec3::X, [0.0, 0.0], 0.0, [2.0, 0.5]);
        assert_eq!(a.s, [0.0, 0.5, 0.0, 0.0]);
        assert_eq!(a.t, [0.0, 0.0, -2.0, 0.0]);
        // 90° on a floor turns s onto +y.
        let a = TexAxes::standard(DVec3::Z, [0.0, 0.0], 90.0, [1.0, 1.0]);
        assert_eq!(&a.s[..3], &[0.0, 1.0, 0.0]);
        // Valve 220: the axes as written, divided by the scales.
        let v = TexAxes::valve([1.0, 0.0, 0.0, 3.0], [0.0, 0.0, -1.0, 5.0], [0.5, 2.0]);
        assert_eq!(v.s, [2.0, 0.0, 0.0, 3.0]);
        assert_eq!(v.t, [0.0, 0.0, -0.5, 5.0]);
    }
}
