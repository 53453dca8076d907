//! The native 2D map format (RON): vertices, lines with one or two sides, sectors, things.
//! Format reference: `docs/map2d-format.md`.

use std::collections::BTreeMap;
use std::path::Path;

use glam::DVec2;
use serde::{Deserialize, Serialize};

use super::ron_locate::RonIndex;
use super::{Invalid, SourceError};
use crate::diag::{Location, Warning};
use crate::geom::{cross2, Line2};

/// The only 2D format version this build reads.
pub const MAP2D_VERSION: u32 = 1;

/// Coordinates beyond this magnitude are refused: f64 keeps 1/65536 precision well past it, but
/// nothing an author draws is that large, and it keeps products of coordinates finite.
pub const MAX_COORDINATE: f64 = 1.0e9;

/// A 2D map: floor plan of lines and sectors, like Doom's.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Map2D {
    pub version: u32,
    #[serde(default)]
    pub name: String,
    /// `(x, y)` in map units.
    pub vertices: Vec<(f64, f64)>,
    pub sectors: Vec<Sector>,
    pub lines: Vec<Linedef>,
    #[serde(default)]
    pub things: Vec<Thing>,
    /// Optional colours for material names; others get a colour derived from the name.
    #[serde(default)]
    pub materials: BTreeMap<String, MaterialColour>,
    /// Texture sources, in order: Doom WADs and folders of PNG pictures, each found as written
    /// from the map's folder, then by file name there and in the `--wad-path` folders (see
    /// `source::texdir`). Empty: procedural pictures.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub textures: Vec<String>,
    /// Pictures for the material names (a WAD's textures, flats, palette and light tables), when
    /// the source has them; not part of the RON format.
    #[serde(skip)]
    pub art: Option<std::sync::Arc<crate::source::art::WadArt>>,
    /// The entities a game runs the map by (a WAD map's things, special lines and tagged
    /// sectors, see `level::entities`); not part of the RON format, whose things become
    /// entities at compile time.
    #[serde(skip)]
    pub entities: Vec<crate::level::entities::Entity>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialColour {
    pub r: u8,
    pub g: u8,
    pub b: u8,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sector {
    pub floor: f64,
    pub ceiling: f64,
    /// 0 (black) to 255 (full bright), as in Doom.
    #[serde(default = "default_light")]
    pub light: u8,
    #[serde(default = "default_flat")]
    pub floor_material: String,
    #[serde(default = "default_flat")]
    pub ceiling_material: String,
}

fn default_light() -> u8 {
    160
}

fn default_flat() -> String {
    "FLAT".to_string()
}

/// A line from `v1` to `v2`. Its **front side is on the right** of `v1 → v2`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Linedef {
    pub v1: u32,
    pub v2: u32,
    pub front: Sidedef,
    /// Present for a two-sided line (a window, a step, an opening).
    #[serde(default)]
    pub back: Option<Sidedef>,
    /// Doom's "upper unpegged": the upper texture hangs from the ceiling (else it rests on the
    /// back sector's ceiling), and a one-sided wall's texture starts at the ceiling.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub upper_unpegged: bool,
    /// Doom's "lower unpegged": the lower texture starts at the front ceiling's height and a
    /// one-sided wall's texture rests on the floor.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub lower_unpegged: bool,
}

/// One side of a line: the sector it faces and the materials of its wall parts.
/// An empty material name (or `-`) means "no wall part there".
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sidedef {
    pub sector: u32,
    #[serde(default)]
    pub upper: String,
    #[serde(default)]
    pub middle: String,
    #[serde(default)]
    pub lower: String,
    /// Texture offset along the line, in texels (Doom's sidedef x offset).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub x_offset: f64,
    /// Texture offset downwards, in texels (Doom's sidedef y offset).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub y_offset: f64,
}

#[allow(clippy::trivially_copy_pass_by_ref)]
fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

pub use crate::level::ThingKind;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Thing {
    pub kind: ThingKind,
    pub x: f64,
    pub y: f64,
    /// Degrees, 0 = +X (east), counterclockwise.
    #[serde(default)]
    pub angle: f64,
    /// Doom editor number, when imported from a WAD.
    #[serde(default)]
    pub doom_type: Option<u16>,
    /// Size of the thing as a dynamic object.
    #[serde(default = "default_radius")]
    pub radius: f64,
    #[serde(default = "default_height")]
    pub height: f64,
}

fn default_radius() -> f64 {
    16.0
}

fn default_height() -> f64 {
    56.0
}

impl Map2D {
    #[must_use]
    pub fn vertex(&self, i: u32) -> DVec2 {
        let (x, y) = self.vertices[i as usize];
        DVec2::new(x, y)
    }

    /// The first player start.
    #[must_use]
    /// The player start: the last one, as Doom spawns the player at each player 1 start in turn
    /// and the earlier bodies are left behind as "voodoo dolls".
    pub fn player_start(&self) -> Option<&Thing> {
        self.things.iter().rfind(|t| t.kind == ThingKind::PlayerStart)
    }

    /// Parse RON text; `path` names the file in errors.
    pub fn from_ron(text: &str, path: &Path) -> Result<(Map2D, Vec<Warning>), SourceError> {
        let options = ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
        let map: Map2D = options.from_str(text).map_err(|e| SourceError::syntax(path, &e))?;
        let index = RonIndex::scan(text);
        let locate = |field: &str, i: Option<usize>| match i {
            Some(i) => {
                let mut loc = Location::file(path).element(format!("{field}[{i}]"));
                loc.line_col = index.element(field, i);
                loc
            }
            None => {
                let mut loc = Location::file(path).element(field.to_string());
                loc.line_col = index.field(field);
                loc
            }
        };
        let warnings = map.validate(&locate)?;
        Ok((map, warnings))
    }

    /// Check every rule of the format. `locate(field, index)` gives the place of an element.
    pub fn validate(&self, locate_any: &dyn Fn(&str, Option<usize>) -> Location) -> Result<Vec<Warning>, SourceError> {
        let locate = |field: &str, i: usize| locate_any(field, Some(i));
        let err = |loc: Location, kind: Invalid| Err(SourceError::Invalid { location: Box::new(loc), kind });
        let warnings = Vec::new();
        if self.version != MAP2D_VERSION {
            return err(
                locate_any("version", None),
                Invalid::UnsupportedVersion { found: self.version, supported: MAP2D_VERSION },
            );
        }
        if self.lines.is_empty() || self.sectors.is_empty() {
            return err(locate_any(if self.lines.is_empty() { "lines" } else { "sectors" }, None), Invalid::Empty);
        }
        for (i, &(x, y)) in self.vertices.iter().enumerate() {
            for v in [x, y] {
                if !v.is_finite() || v.abs() > MAX_COORDINATE {
                    return err(locate("vertices", i), Invalid::BadCoordinate { value: v, limit: MAX_COORDINATE });
                }
            }
        }
        for (i, s) in self.sectors.iter().enumerate() {
            for v in [s.floor, s.ceiling] {
                if !v.is_finite() || v.abs() > MAX_COORDINATE {
                    return err(locate("sectors", i), Invalid::BadCoordinate { value: v, limit: MAX_COORDINATE });
                }
            }
            if s.floor > s.ceiling {
                return err(locate("sectors", i), Invalid::FloorAboveCeiling { floor: s.floor, ceiling: s.ceiling });
            }
        }
        let nv = self.vertices.len();
        let ns = self.sectors.len();
        for (i, l) in self.lines.iter().enumerate() {
            for v in [l.v1, l.v2] {
                if v as usize >= nv {
                    return err(locate("lines", i), Invalid::DanglingVertex { vertex: v, count: nv });
                }
            }
            for (side, sd) in [("front", Some(&l.front)), ("back", l.back.as_ref())] {
                if let Some(sd) = sd {
                    if sd.sector as usize >= ns {
                        return err(locate("lines", i), Invalid::DanglingSector { side, sector: sd.sector, count: ns });
                    }
                }
            }
            if self.vertex(l.v1) == self.vertex(l.v2) {
                return err(locate("lines", i), Invalid::ZeroLength { v1: l.v1, v2: l.v2 });
            }
        }
        for (i, t) in self.things.iter().enumerate() {
            for v in [t.x, t.y, t.angle] {
                if !v.is_finite() || v.abs() > MAX_COORDINATE {
                    return err(locate("things", i), Invalid::BadCoordinate { value: v, limit: MAX_COORDINATE });
                }
            }
        }

        // Closure: each sector's boundary, oriented with the sector on the right, must form loops.
        let boundaries = self.sector_boundaries();
        for (s, edges) in boundaries.iter().enumerate() {
            if edges.is_empty() {
                return err(locate("sectors", s), Invalid::SectorUnused);
            }
            // Per vertex: (edges leaving, edges arriving, lines).
            let mut balance: BTreeMap<u32, (u32, u32, Vec<usize>)> = BTreeMap::new();
            for e in edges {
                let a = balance.entry(e.from).or_default();
                a.0 += 1;
                a.2.push(e.line);
                let b = balance.entry(e.to).or_default();
                b.1 += 1;
                b.2.push(e.line);
            }
            if let Some((&vertex, (leaving, arriving, lines))) = balance.iter().find(|(_, b)| b.0 != b.1) {
                let mut lines = lines.clone();
                lines.sort_unstable();
                lines.dedup();
                let (x, y) = self.vertices[vertex as usize];
                return err(
                    locate("sectors", s),
                    Invalid::SectorNotClosed { vertex, x, y, leaving: *leaving, arriving: *arriving, lines },
                );
            }
        }

        // Facing: the point just off each side must lie inside the sector that side names. "Just
        // off" follows the map's scale: at most 1/16 unit, a quarter of the line, and a quarter of
        // the map's shortest line (a map drawn at 1/1000 scale has sectors 1/1000 as thin).
        let shortest = self
            .lines
            .iter()
            .map(|l| (self.vertex(l.v2) - self.vertex(l.v1)).length())
            .fold(f64::INFINITY, f64::min)
            .max(64.0 * crate::geom::epsilon::PLANE_EPSILON);
        for (i, l) in self.lines.iter().enumerate() {
            let a = self.vertex(l.v1);
            let b = self.vertex(l.v2);
            let mid = (a + b) * 0.5;
            let right = Line2::through(a, b).normal();
            let probe = ((b - a).length() * 0.25).min(1.0 / 16.0).min(shortest * 0.25);
            let front_inside = point_in_boundary(mid + right * probe, &boundaries[l.front.sector as usize], self);
            match &l.back {
                None => {
                    if !front_inside {
                        return err(
                            locate("lines", i),
                            Invalid::SideFacesAway { side: "front", sector: l.front.sector },
                        );
                    }
                }
                Some(back) => {
                    let back_inside = point_in_boundary(mid - right * probe, &boundaries[back.sector as usize], self);
                    if back.sector == l.front.sector && !(front_inside && back_inside) {
                        return err(locate("lines", i), Invalid::SameSectorSameFacing { sector: back.sector });
                    }
                    if !front_inside {
                        return err(
                            locate("lines", i),
                            Invalid::SideFacesAway { side: "front", sector: l.front.sector },
                        );
                    }
                    if !back_inside {
                        return err(locate("lines", i), Invalid::SideFacesAway { side: "back", sector: back.sector });
                    }
                }
            }
        }

        // The player must start inside the map.
        let Some((ti, start)) = self.things.iter().enumerate().rfind(|(_, t)| t.kind == ThingKind::PlayerStart) else {
            return err(locate_any("things", None), Invalid::NoPlayerStart);
        };
        if self.sector_at(DVec2::new(start.x, start.y)).is_none() {
            return err(locate("things", ti), Invalid::PlayerStartOutside { x: start.x, y: start.y });
        }
        Ok(warnings)
    }

    /// Every sector's boundary edges, oriented so the sector lies on their right.
    #[must_use]
    pub fn sector_boundaries(&self) -> Vec<Vec<BoundaryEdge>> {
        let mut out = vec![Vec::new(); self.sectors.len()];
        for (i, l) in self.lines.iter().enumerate() {
            out[l.front.sector as usize].push(BoundaryEdge { from: l.v1, to: l.v2, line: i });
            if let Some(b) = &l.back {
                out[b.sector as usize].push(BoundaryEdge { from: l.v2, to: l.v1, line: i });
            }
        }
        out
    }

    /// The sector containing a point (the innermost one when sectors nest), by winding number.
    #[must_use]
    pub fn sector_at(&self, p: DVec2) -> Option<usize> {
        let boundaries = self.sector_boundaries();
        let mut best: Option<(usize, f64)> = None;
        for (s, edges) in boundaries.iter().enumerate() {
            if point_in_boundary(p, edges, self) {
                // Innermost: the one whose boundary comes closest to the point.
                let d = edges
                    .iter()
                    .map(|e| segment_distance(p, self.vertex(e.from), self.vertex(e.to)))
                    .fold(f64::INFINITY, f64::min);
                if best.is_none_or(|(_, bd)| d < bd) {
                    best = Some((s, d));
                }
            }
        }
        best.map(|(s, _)| s)
    }
}

/// An edge of a sector's boundary (the sector on its right).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BoundaryEdge {
    pub from: u32,
    pub to: u32,
    pub line: usize,
}

/// Non-zero winding test of `p` against a sector boundary oriented clockwise (interior on the right).
fn point_in_boundary(p: DVec2, edges: &[BoundaryEdge], map: &Map2D) -> bool {
    let mut winding = 0i32;
    for e in edges {
        let a = map.vertex(e.from);
        let b = map.vertex(e.to);
        if a.y <= p.y {
            if b.y > p.y && cross2(b - a, p - a) > 0.0 {
                winding += 1;
            }
        } else if b.y <= p.y && cross2(b - a, p - a) < 0.0 {
            winding -= 1;
        }
    }
    winding != 0
}

fn segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
    (a + ab * t).distance(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(extra: &str) -> String {
        format!(
            r#"Map2D(
    version: 1,
    vertices: [(0, 0), (0, 256), (256, 256), (256, 0)],
    sectors: [(floor: 0, ceiling: 128)],
    lines: [
        (v1: 0, v2: 1, front: (sector: 0, middle: "W")),
        (v1: 1, v2: 2, front: (sector: 0, middle: "W")),
        (v1: 2, v2: 3, front: (sector: 0, middle: "W")),
        (v1: 3, v2: 0, front: (sector: 0, middle: "W")),
        {extra}
    ],
    things: [(kind: PlayerStart, x: 128, y: 128, angle: 90)],
)"#
        )
    }

    fn parse(text: &str) -> Result<Map2D, SourceError> {
        Map2D::from_ron(text, Path::new("t.ron")).map(|(m, _)| m)
    }

    #[test]
    fn parses_a_square_room_with_integers_for_floats() {
        let m = parse(&square("")).unwrap();
        assert_eq!(m.lines.len(), 4);
        assert_eq!(m.sector_at(DVec2::new(10.0, 10.0)), Some(0));
        assert_eq!(m.sector_at(DVec2::new(-10.0, 10.0)), None);
    }

    #[test]
    fn self_referencing_interior_line_is_accepted_and_exterior_one_refused() {
        parse(&square(r#"(v1: 0, v2: 2, front: (sector: 0), back: (sector: 0)),"#)).unwrap();
        let text = square(r#"(v1: 0, v2: 2, front: (sector: 0), back: (sector: 0)),"#)
            .replace(
                "(0, 0), (0, 256), (256, 256), (256, 0)",
                "(0, 0), (0, 256), (256, 256), (256, 0), (300, 0), (300, 50)",
            )
            .replace("v1: 0, v2: 2, front: (sector: 0), back", "v1: 4, v2: 5, front: (sector: 0), back");
        let e = parse(&text).unwrap_err();
        assert!(matches!(e, SourceError::Invalid { kind: Invalid::SameSectorSameFacing { .. }, .. }), "{e}");
        let msg = e.to_string();
        assert!(msg.contains("t.ron:10:9: lines[4]"), "{msg}");
    }

    #[test]
    fn reversed_wall_is_reported_as_not_closed() {
        let text = square("").replace("(v1: 2, v2: 3,", "(v1: 3, v2: 2,");
        let e = parse(&text).unwrap_err();
        assert!(matches!(e, SourceError::Invalid { kind: Invalid::SectorNotClosed { .. }, .. }), "{e}");
    }
}
