//! Quake `.map` files, standard and Valve 220 formats, read into the [`Map3D`] model.
//!
//! Entities: the world and `func_group` are structural; `func_detail` and `func_detail_wall`
//! are detail (they do not split the visibility tree; as in ericw-tools `func_detail` does not
//! seal and `func_detail_wall` does); so are liquids (they do not split clusters) and brushes
//! with Quake 2's detail contents flag (which, as `func_detail`, do not seal); other brush entities
//! (`func_door`, `func_wall`, `func_plat`, `func_button`, `trigger_*`, ...) keep their brushes,
//! marked as not sealing: the compiler makes each such entity a brush model of its own
//! (`compile::models`); `func_illusionary`, `func_detail_illusionary` and
//! `func_illusionary_visblocker` are models that are drawn and not solid, as in Quake.
//! Entities and keys ericw-tools honours and this reader does not are named in a warning.
//! Special textures:
//! `clip` (blocks, not drawn), `skip` (side not drawn), `hint*` brushes (dropped), `origin` brushes
//! (a brush entity's sets its `origin` key to the brush's centre, as qbsp; dropped),
//! `sky*` (solid sky), `*` liquids (`*lava*`, `*slime*`, others water: non-solid volumes).

use std::collections::BTreeMap;
use std::path::Path;

use glam::DVec3;

use super::map3d::{
    material_role, plane_from_points, BrushContents, BrushDef, Entity, Map3D, MaterialRole, SideDef, TexAxes,
};
use super::{Invalid, SourceError};
use crate::diag::{Location, Warning};

struct Cursor<'a> {
    s: &'a [u8],
    pos: usize,
    line: usize,
    col: usize,
    path: &'a Path,
}

impl Cursor<'_> {
    fn here(&self) -> Location {
        Location::file(self.path).at(self.line, self.col)
    }

    fn bump(&mut self) -> Option<u8> {
        let c = *self.s.get(self.pos)?;
        self.pos += 1;
        if c == b'\n' {
            self.line += 1;
            self.col = 1;
        } else {
            self.col += 1;
        }
        Some(c)
    }

    fn skip_trivia(&mut self) {
        loop {
            match self.s.get(self.pos) {
                Some(c) if c.is_ascii_whitespace() => {
                    self.bump();
                }
                Some(b'/') if self.s.get(self.pos + 1) == Some(&b'/') => {
                    while let Some(c) = self.bump() {
                        if c == b'\n' {
                            break;
                        }
                    }
                }
                _ => return,
            }
        }
    }

    fn peek(&mut self) -> Option<u8> {
        self.skip_trivia();
        self.s.get(self.pos).copied()
    }

    fn err(&self, element: &str, what: impl Into<String>) -> SourceError {
        let mut loc = self.here();
        if !element.is_empty() {
            loc = loc.element(element.to_string());
        }
        SourceError::Invalid { location: Box::new(loc), kind: Invalid::Syntax(what.into()) }
    }

    fn expect(&mut self, c: u8, element: &str) -> Result<(), SourceError> {
        match self.peek() {
            Some(x) if x == c => {
                self.bump();
                Ok(())
            }
            Some(x) => Err(self.err(element, format!("expected '{}', found '{}'", c as char, x as char))),
            None => Err(self.err(element, format!("expected '{}', found the end of the file", c as char))),
        }
    }

    /// A whitespace-delimited word (texture names may hold any printable character).
    fn word(&mut self, element: &str) -> Result<String, SourceError> {
        self.skip_trivia();
        let start = self.pos;
        while let Some(&c) = self.s.get(self.pos) {
            if c.is_ascii_whitespace() {
                break;
            }
            self.bump();
        }
        if start == self.pos {
            return Err(self.err(element, "expected a word, found the end of the file"));
        }
        Ok(String::from_utf8_lossy(&self.s[start..self.pos]).into_owned())
    }

    fn quoted(&mut self, element: &str) -> Result<String, SourceError> {
        self.expect(b'"', element)?;
        let start = self.pos;
        loop {
            match self.bump() {
                Some(b'"') => break,
                Some(b'\n') | None => return Err(self.err(element, "unterminated string")),
                _ => {}
            }
        }
        Ok(String::from_utf8_lossy(&self.s[start..self.pos - 1]).into_owned())
    }

    fn number(&mut self, element: &str) -> Result<f64, SourceError> {
        self.number_of(element, None)
    }

    /// A number; `texture` says it is one of a side's texture numbers (offset, rotation, scale),
    /// which an error names so, not as a coordinate.
    fn number_of(&mut self, element: &str, texture: Option<&str>) -> Result<f64, SourceError> {
        let loc = {
            self.skip_trivia();
            (self.line, self.col)
        };
        let w = self.word(element)?;
        let v: f64 = w.parse().map_err(|_| SourceError::Invalid {
            location: Box::new(Location::file(self.path).at(loc.0, loc.1).element(element.to_string())),
            kind: Invalid::Syntax(format!("expected a number, found {w:?}")),
        })?;
        if let Some(tex) = texture.filter(|_| !v.is_finite() || v.abs() > super::map3d::MAX_COORDINATE) {
            return Err(SourceError::Invalid {
                location: Box::new(Location::file(self.path).at(loc.0, loc.1).element(element.to_string())),
                kind: Invalid::Syntax(format!(
                    "the texture offset, rotation or scale {w} of {tex} is not a finite number within ±{:e}",
                    super::map3d::MAX_COORDINATE
                )),
            });
        }
        if !v.is_finite() || v.abs() > super::map3d::MAX_COORDINATE {
            return Err(SourceError::Invalid {
                location: Box::new(Location::file(self.path).at(loc.0, loc.1).element(element.to_string())),
                kind: Invalid::BadCoordinate { value: v, limit: super::map3d::MAX_COORDINATE },
            });
        }
        Ok(v)
    }

    fn point(&mut self, element: &str) -> Result<DVec3, SourceError> {
        self.expect(b'(', element)?;
        let p = DVec3::new(self.number(element)?, self.number(element)?, self.number(element)?);
        self.expect(b')', element)?;
        Ok(p)
    }
}

/// Quake 2's `CONTENTS_DETAIL`, on a side's contents integer.
const Q2_CONTENTS_DETAIL: i64 = 0x0800_0000;

/// How an entity's brushes are kept: `(detail, seals, model)`.
fn entity_role(classname: &str) -> (bool, bool, bool) {
    match classname {
        "worldspawn" | "func_group" => (false, true, false),
        // Detail: in the world's tree but not its clusters. As in ericw-tools, `func_detail`
        // does not seal (the outside flood passes through it) and `func_detail_wall` does (the
        // shared map lq_e4m4 is sealed by one, and compiles there).
        "func_detail" => (true, false, false),
        "func_detail_wall" => (true, true, false),
        // Brush models (triggers among them: neither drawn nor solid; illusionary ones drawn,
        // not solid).
        _ => (true, false, true),
    }
}

/// Entities and keys ericw-tools' qbsp honours that this compiler does not: each is named in a
/// warning (what qbsp does with it, what happens here) rather than silently ignored.
fn not_honoured(classname: &str, keys: &BTreeMap<String, String>) -> Vec<String> {
    const CLASSES: [(&str, &str); 2] = [
        (
            "func_illusionary_visblocker",
            "qbsp draws it, does not collide with it and lets it block visibility; here it is drawn and not solid, as func_illusionary, but does not block visibility",
        ),
        (
            "misc_external_map",
            "qbsp copies the brushes of the map its _external_map key names; here it is a point entity and adds no brushes",
        ),
    ];
    const KEYS: [(&str, &str); 3] = [
        ("_mirrorinside", "qbsp also draws the brushes' faces from inside; here they are drawn from outside only"),
        ("_noclipfaces", "qbsp keeps the faces between this entity's touching brushes; here they are removed"),
        ("_hulls", "qbsp leaves out the clip hulls it names; here the brushes collide as every brush does"),
    ];
    let mut out = Vec::new();
    for (name, what) in CLASSES {
        if classname == name {
            out.push(format!("{name} is not honoured: {what}"));
        }
    }
    for (key, what) in KEYS {
        if keys.get(key).is_some_and(|v| !v.trim().is_empty() && v.trim() != "0") {
            out.push(format!("key {key} on {classname} is not honoured: {what}"));
        }
    }
    out
}

/// A side's texture numbers as written: Valve 220 (two axes with offsets, scales) or standard
/// (offsets, rotation, scales).
#[derive(Clone, Copy, Debug)]
enum RawAxes {
    Valve([f64; 4], [f64; 4], [f64; 2]),
    Standard([f64; 2], f64, [f64; 2]),
}

/// Read a Quake `.map`.
pub fn parse(text: &str, path: &Path) -> Result<(Map3D, Vec<Warning>), SourceError> {
    let mut c = Cursor { s: text.as_bytes(), pos: 0, line: 1, col: 1, path };
    let mut map = Map3D {
        name: path.file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned()),
        ..Map3D::default()
    };
    let mut warnings = Vec::new();
    let mut dropped = BTreeMap::<&'static str, usize>::new();
    let mut e = 0usize;
    while c.peek().is_some() {
        let ent_loc = c.here().element(format!("entity {e}"));
        let ename = format!("entity {e}");
        c.expect(b'{', &ename)?;
        let mut keys = BTreeMap::new();
        // Per brush: where it starts, and its sides (three points, texture name, where).
        type RawSide = (DVec3, DVec3, DVec3, String, Location, Option<RawAxes>, bool);
        let mut raw_brushes: Vec<(Location, Vec<RawSide>)> = Vec::new();
        loop {
            match c.peek() {
                Some(b'}') => {
                    c.bump();
                    break;
                }
                Some(b'"') => {
                    let k = c.quoted(&ename)?;
                    let v = c.quoted(&ename)?;
                    keys.insert(k, v);
                }
                Some(b'{') => {
                    let b = raw_brushes.len();
                    let bname = format!("entity {e} brush {b}");
                    let bloc = c.here().element(bname.clone());
                    c.bump();
                    if c.peek().is_some_and(|x| x.is_ascii_alphabetic()) {
                        let w = c.word(&bname)?;
                        return Err(c.err(&bname, format!("{w} (patches, Quake 3 brush formats) are not supported")));
                    }
                    let mut faces = Vec::new();
                    loop {
                        match c.peek() {
                            Some(b'}') => {
                                c.bump();
                                break;
                            }
                            Some(b'(') => {
                                let floc = c.here().element(format!("{bname} side {}", faces.len()));
                                let p0 = c.point(&bname)?;
                                let p1 = c.point(&bname)?;
                                let p2 = c.point(&bname)?;
                                let tex = c.word(&bname)?;
                                // Texture axes and scales (standard: 5 numbers; Valve 220: two
                                // bracketed axes and 3 numbers; some editors add more).
                                let mut brackets: Vec<[f64; 4]> = Vec::new();
                                let mut numbers: Vec<f64> = Vec::new();
                                loop {
                                    match c.peek() {
                                        Some(b'[') => {
                                            c.bump();
                                            let mut v = [0.0; 4];
                                            for x in &mut v {
                                                *x = c.number_of(&bname, Some(&tex))?;
                                            }
                                            c.expect(b']', &bname)?;
                                            brackets.push(v);
                                        }
                                        Some(x) if x == b'-' || x == b'+' || x == b'.' || x.is_ascii_digit() => {
                                            numbers.push(c.number_of(&bname, Some(&tex))?);
                                        }
                                        _ => break,
                                    }
                                }
                                let n =
                                    |i: usize, d: f64| numbers.get(i).copied().filter(|v| v.is_finite()).unwrap_or(d);
                                let axes = if let [u, v] = brackets[..] {
                                    Some(RawAxes::Valve(u, v, [n(1, 1.0), n(2, 1.0)]))
                                } else if numbers.len() >= 5 {
                                    Some(RawAxes::Standard([n(0, 0.0), n(1, 0.0)], n(2, 0.0), [n(3, 1.0), n(4, 1.0)]))
                                } else {
                                    None
                                };
                                let given = axes.is_some();
                                let axes = axes.filter(|a| match a {
                                    RawAxes::Valve(u, v, _) => {
                                        u.iter().chain(v).all(|x| x.is_finite() && x.abs() < 1e9)
                                    }
                                    RawAxes::Standard(s, r, k) => {
                                        s.iter().chain(k).all(|x| x.abs() < 1e9) && r.abs() < 1e9
                                    }
                                });
                                if axes.is_none() {
                                    // In the mapper's terms: the numbers after the texture name.
                                    let why = if given { "out of range or not finite" } else { "missing" };
                                    warnings.push(Warning {
                                        location: floc.clone(),
                                        message: format!(
                                            "the texture offset, rotation and scale of {tex} are {why}; it is aligned as \"0 0 0 1 1\" would align it"
                                        ),
                                    });
                                }
                                // Quake 2's three integers after the axes: contents, surface
                                // flags, value. Only the contents' detail bit means anything to
                                // a Quake 1 compile (ericw-tools honours it as func_detail).
                                let extra = if brackets.len() == 2 { 3 } else { 5 };
                                let q2_detail = numbers
                                    .get(extra)
                                    .is_some_and(|&c| c.is_finite() && (c as i64) & Q2_CONTENTS_DETAIL != 0);
                                faces.push((p0, p1, p2, tex, floc, axes, q2_detail));
                            }
                            Some(x) => {
                                return Err(
                                    c.err(&bname, format!("expected a brush side '(' or '}}', found '{}'", x as char))
                                )
                            }
                            None => return Err(c.err(&bname, "the file ends inside a brush")),
                        }
                    }
                    raw_brushes.push((bloc, faces));
                }
                Some(x) => return Err(c.err(&ename, format!("expected a key, a brush or '}}', found '{}'", x as char))),
                None => return Err(c.err(&ename, "the file ends inside an entity")),
            }
        }
        let classname = keys.get("classname").cloned().unwrap_or_default();
        if e == 0 && classname != "worldspawn" {
            return Err(SourceError::Invalid {
                location: Box::new(ent_loc),
                kind: Invalid::Syntax(format!("the first entity must be worldspawn, not {classname:?}")),
            });
        }
        let mut origin = match keys.get("origin") {
            Some(o) => {
                let v: Vec<f64> = o.split_whitespace().filter_map(|t| t.parse().ok()).collect();
                if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
                    return Err(SourceError::Invalid {
                        location: Box::new(ent_loc),
                        kind: Invalid::Syntax(format!("bad origin {o:?}")),
                    });
                }
                Some(DVec3::new(v[0], v[1], v[2]))
            }
            None => None,
        };
        // An angle that does not parse is 0, as `atof` reads it; one that parses to NaN or an
        // infinity (or an absurd size) is an error, not a level the loader later refuses.
        let angle = keys.get("angle").and_then(|a| a.trim().parse::<f64>().ok()).unwrap_or(0.0);
        if !(angle.is_finite() && angle.abs() <= 1.0e6) {
            return Err(SourceError::Invalid {
                location: Box::new(ent_loc),
                kind: Invalid::Syntax(format!("bad angle {:?}: it must be a finite number of degrees", keys["angle"])),
            });
        }
        for message in not_honoured(&classname, &keys) {
            warnings.push(Warning { location: ent_loc.clone(), message });
        }
        let mut brush_origin = None;
        let (detail, seals, model) = entity_role(&classname);
        for (bloc, faces) in raw_brushes {
            let mut sides = Vec::with_capacity(faces.len());
            let mut roles = Vec::with_capacity(faces.len());
            let q2_detail = faces.iter().any(|f| f.6);
            for (p0, p1, p2, tex, floc, raw_axes, _) in faces {
                let Some(plane) = plane_from_points(p0, p1, p2) else {
                    warnings.push(Warning {
                        location: floc,
                        message: "degenerate side (its three points are collinear); dropped".into(),
                    });
                    continue;
                };
                let role = material_role(&tex);
                roles.push(role);
                let axes = raw_axes.map(|a| match a {
                    RawAxes::Valve(u, v, k) => TexAxes::valve(u, v, k),
                    RawAxes::Standard(shift, rot, k) => TexAxes::standard(plane.normal, shift, rot, k),
                });
                sides.push(SideDef {
                    plane,
                    visible: !matches!(role, MaterialRole::Invisible | MaterialRole::Clip),
                    material: tex,
                    axes,
                });
            }
            // Hint and origin brushes are not structure. A `trigger` side is only a texture:
            // trigger brushes are left out with their trigger entities, not by their sides.
            let hint = sides.iter().any(|s| s.material.to_ascii_lowercase().starts_with("hint"));
            let origin_brush = sides.iter().any(|s| s.material.eq_ignore_ascii_case("origin"));
            if origin_brush && !hint && e != 0 {
                // As qbsp: a brush entity's origin brush sets its origin to the brush's centre.
                match super::map3d::polytope_bounds(&sides) {
                    Some(b) => brush_origin = Some(b.center()),
                    None => warnings.push(Warning {
                        location: bloc.clone(),
                        message: "origin brush encloses no volume; dropped".into(),
                    }),
                }
                continue;
            }
            if hint || origin_brush {
                *dropped.entry("hint or origin").or_default() += 1;
                continue;
            }
            let Some(&first) = roles.first() else { continue };
            // A brush's contents are its first side's, as id's qbsp reads them.
            let contents_of = |r: MaterialRole| match r {
                MaterialRole::Liquid(l) => l,
                MaterialRole::Clip => BrushContents::Clip,
                MaterialRole::Sky => BrushContents::Sky,
                MaterialRole::Normal | MaterialRole::Invisible => BrushContents::Solid,
            };
            let contents = contents_of(first);
            if let Some(k) = roles.iter().position(|&r| contents_of(r) != contents) {
                warnings.push(Warning {
                    location: bloc.clone(),
                    message: format!(
                        "mixed contents: the first side is {} ({}) but side {k} is {} ({}); the brush is {} as the first side says",
                        contents.name(),
                        sides[0].material,
                        contents_of(roles[k]).name(),
                        sides[k].material,
                        contents.name()
                    ),
                });
            }
            // Detail for visibility: a detail entity's brushes, a brush with Quake 2's detail
            // flag (which, as func_detail, does not seal), and liquids (ericw-tools' qbsp does
            // not let water split clusters: the PVS sees through it either way).
            let liquid = matches!(contents, BrushContents::Water | BrushContents::Slime | BrushContents::Lava);
            let (detail, seals) = (detail || q2_detail || liquid, seals && !q2_detail);
            map.brushes.push(BrushDef { sides, contents, detail, seals, model, entity: e, location: bloc });
        }
        if let Some(o) = brush_origin {
            origin = Some(o);
            keys.insert("origin".into(), format!("{} {} {}", o.x, o.y, o.z));
        }
        if e == 0 {
            if let Some(m) = keys.get("message") {
                map.name = m.clone();
            }
        }
        map.entities.push(Entity { classname, origin, angle, keys, location: ent_loc });
        e += 1;
    }
    for (what, n) in dropped {
        warnings.push(Warning {
            location: Location::file(path),
            message: format!("{n} {what} brush(es) not kept (see docs/map3d-format.md)"),
        });
    }
    if map.player_start().is_none() {
        // qbsp warns and goes on; the view starts at the first point entity, else the middle.
        let from = match map.entities.iter().enumerate().skip(1).find(|(_, e)| e.origin.is_some()) {
            Some((i, e)) => format!("at entity {i} ({})", e.classname),
            None => "in the middle of the brushes".to_string(),
        };
        warnings.push(Warning {
            location: Location::file(path).element("entities"),
            message: format!("the map has no info_player_start: the view starts {from}"),
        });
    }
    Ok((map, warnings))
}

#[cfg(test)]
mod tests {
    use super::*;

    const ROOM: &str = r#"
// a box room
{
"classname" "worldspawn"
"message" "test room"
{
( -64 -64 -16 ) ( -64 -63 -16 ) ( -64 -64 -15 ) FLOOR 0 0 0 1 1
( -64 -64 -16 ) ( -64 -64 -15 ) ( -63 -64 -16 ) FLOOR 0 0 0 1 1
( -64 -64 -16 ) ( -63 -64 -16 ) ( -64 -63 -16 ) FLOOR 0 0 0 1 1
( 64 64 0 ) ( 64 65 0 ) ( 65 64 0 ) FLOOR 0 0 0 1 1
( 64 64 0 ) ( 65 64 0 ) ( 64 64 1 ) FLOOR 0 0 0 1 1
( 64 64 0 ) ( 64 64 1 ) ( 64 65 0 ) FLOOR 0 0 0 1 1
}
}
{
"classname" "info_player_start"
"origin" "0 0 24"
}
"#;

    #[test]
    fn standard_format_planes_face_out_of_the_brush() {
        let (m, w) = parse(ROOM, Path::new("room.map")).unwrap();
        assert!(w.is_empty(), "{w:?}");
        assert_eq!(m.name, "test room");
        assert_eq!(m.brushes.len(), 1);
        let b = &m.brushes[0];
        assert_eq!(b.sides.len(), 6);
        // The centre of the box is behind every side.
        let centre = DVec3::new(0.0, 0.0, -8.0);
        for s in &b.sides {
            assert!(s.plane.distance(centre) < 0.0, "{:?} faces inwards", s.plane);
        }
        assert_eq!(m.player_start().unwrap().origin, Some(DVec3::new(0.0, 0.0, 24.0)));
    }

    #[test]
    fn valve_220_axes_are_read() {
        let text = ROOM
            .replace("FLOOR 0 0 0 1 1", "FLOOR [ 1 0 0 0 ] [ 0 -1 0 0 ] 0 1 1")
            .replace("\"message\"", "\"mapversion\" \"220\"\n\"message\"");
        let (m, _) = parse(&text, Path::new("room.map")).unwrap();
        assert_eq!(m.brushes[0].sides.len(), 6);
    }

    #[test]
    fn errors_name_line_column_entity_and_brush() {
        let text = ROOM.replace("( 64 64 0 ) ( 64 65 0 ) ( 65 64 0 )", "( 64 64 0 ) ( 64 six 0 ) ( 65 64 0 )");
        let e = parse(&text, Path::new("room.map")).unwrap_err().to_string();
        // "six" starts at column 18 of line 10 (the leading newline of the text is line 1).
        assert!(e.starts_with("room.map:10:18: entity 0 brush 0"), "{e}");
        assert!(e.contains("expected a number"), "{e}");
    }

    #[test]
    fn special_textures_set_contents() {
        let water = ROOM.replace("FLOOR", "*water1");
        let (m, _) = parse(&water, Path::new("w.map")).unwrap();
        assert_eq!(m.brushes[0].contents, BrushContents::Water);
        let clip = ROOM.replace("FLOOR", "clip");
        let (m, _) = parse(&clip, Path::new("c.map")).unwrap();
        assert_eq!(m.brushes[0].contents, BrushContents::Clip);
        let sky = ROOM.replacen("FLOOR", "sky4", 1);
        let (m, _) = parse(&sky, Path::new("s.map")).unwrap();
        assert_eq!(m.brushes[0].contents, BrushContents::Sky);
    }
}
