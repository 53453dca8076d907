//! Author 2D maps from sector polygons: give each sector its outline (and holes), heights and
//! materials; the builder welds vertices, splits edges where another sector's vertex lies on
//! them, and derives one- and two-sided lines with the right front/back sides. Used to generate
//! the maps in `maps/` and by tests that need maps of a given shape.

use std::collections::BTreeMap;

use super::map2d::{Linedef, Map2D, MaterialColour, Sector, Sidedef, Thing, ThingKind, MAP2D_VERSION};

/// One sector: an outline, optional holes (pillars, or room for inner sectors), heights, looks.
#[derive(Clone, Debug)]
pub struct SectorSpec {
    pub outer: Vec<(f64, f64)>,
    pub holes: Vec<Vec<(f64, f64)>>,
    pub floor: f64,
    pub ceiling: f64,
    pub light: u8,
    pub floor_material: String,
    pub ceiling_material: String,
    /// Material of this sector's one-sided walls.
    pub wall: String,
    /// Material of the risers (lower walls) and fascias (upper walls) this sector shows to its
    /// neighbours.
    pub trim: String,
}

impl SectorSpec {
    #[must_use]
    pub fn new(outer: Vec<(f64, f64)>, floor: f64, ceiling: f64) -> Self {
        Self {
            outer,
            holes: Vec::new(),
            floor,
            ceiling,
            light: 176,
            floor_material: "FLOOR".into(),
            ceiling_material: "CEIL".into(),
            wall: "WALL".into(),
            trim: "TRIM".into(),
        }
    }

    #[must_use]
    pub fn rect(x0: f64, y0: f64, x1: f64, y1: f64, floor: f64, ceiling: f64) -> Self {
        Self::new(vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1)], floor, ceiling)
    }

    #[must_use]
    pub fn hole(mut self, h: Vec<(f64, f64)>) -> Self {
        self.holes.push(h);
        self
    }

    #[must_use]
    pub fn light(mut self, l: u8) -> Self {
        self.light = l;
        self
    }

    #[must_use]
    pub fn looks(mut self, floor: &str, ceiling: &str, wall: &str, trim: &str) -> Self {
        self.floor_material = floor.into();
        self.ceiling_material = ceiling.into();
        self.wall = wall.into();
        self.trim = trim.into();
        self
    }
}

/// An axis-aligned rectangle as a polygon.
#[must_use]
pub fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<(f64, f64)> {
    vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
}

/// A regular polygon approximating a circle.
#[must_use]
pub fn ngon(cx: f64, cy: f64, r: f64, n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            ((cx + r * a.cos()).round(), (cy + r * a.sin()).round())
        })
        .collect()
}

#[derive(Default)]
pub struct MapBuilder {
    pub name: String,
    pub sectors: Vec<SectorSpec>,
    pub things: Vec<Thing>,
    pub materials: BTreeMap<String, MaterialColour>,
}

fn signed_area(p: &[(f64, f64)]) -> f64 {
    let n = p.len();
    (0..n).map(|i| p[i].0 * p[(i + 1) % n].1 - p[(i + 1) % n].0 * p[i].1).sum::<f64>() * 0.5
}

impl MapBuilder {
    #[must_use]
    pub fn new(name: &str) -> Self {
        Self { name: name.into(), ..Self::default() }
    }

    pub fn sector(&mut self, s: SectorSpec) -> usize {
        self.sectors.push(s);
        self.sectors.len() - 1
    }

    pub fn thing(&mut self, kind: ThingKind, x: f64, y: f64, angle: f64) {
        self.things.push(Thing { kind, x, y, angle, doom_type: None, radius: 16.0, height: 56.0 });
    }

    pub fn colour(&mut self, name: &str, r: u8, g: u8, b: u8) {
        self.materials.insert(name.into(), MaterialColour { r, g, b });
    }

    /// Derive vertices and lines. Sector outlines run clockwise (interior on the right of each
    /// edge, Doom's front-side convention) and holes counterclockwise, whatever order they were given in.
    #[must_use]
    pub fn build(&self) -> Map2D {
        let mut vertices: Vec<(f64, f64)> = Vec::new();
        let mut vid: BTreeMap<(u64, u64), u32> = BTreeMap::new();
        let mut vertex = |p: (f64, f64), vertices: &mut Vec<(f64, f64)>| -> u32 {
            *vid.entry((p.0.to_bits(), p.1.to_bits())).or_insert_with(|| {
                vertices.push(p);
                (vertices.len() - 1) as u32
            })
        };
        // Directed edges with the sector on their right.
        let mut edges: Vec<(u32, u32, usize)> = Vec::new();
        for (s, spec) in self.sectors.iter().enumerate() {
            let mut loops = vec![(spec.outer.clone(), true)];
            loops.extend(spec.holes.iter().map(|h| (h.clone(), false)));
            for (mut pts, outer) in loops {
                let cw = signed_area(&pts) < 0.0;
                if cw != outer {
                    pts.reverse();
                }
                let ids: Vec<u32> = pts.iter().map(|&p| vertex(p, &mut vertices)).collect();
                for i in 0..ids.len() {
                    edges.push((ids[i], ids[(i + 1) % ids.len()], s));
                }
            }
        }
        // Split edges at vertices lying on them.
        let mut split: Vec<(u32, u32, usize)> = Vec::new();
        for &(a, b, s) in &edges {
            let (pa, pb) = (vertices[a as usize], vertices[b as usize]);
            let (dx, dy) = (pb.0 - pa.0, pb.1 - pa.1);
            let len2 = dx * dx + dy * dy;
            let mut on: Vec<(f64, u32)> = vertices
                .iter()
                .enumerate()
                .filter_map(|(i, &p)| {
                    let t = ((p.0 - pa.0) * dx + (p.1 - pa.1) * dy) / len2;
                    let cross = (p.0 - pa.0) * dy - (p.1 - pa.1) * dx;
                    (t > 1e-9 && t < 1.0 - 1e-9 && (cross * cross / len2) < 1e-12).then_some((t, i as u32))
                })
                .collect();
            on.sort_by(|x, y| x.0.total_cmp(&y.0));
            let mut prev = a;
            for (_, v) in on {
                split.push((prev, v, s));
                prev = v;
            }
            split.push((prev, b, s));
        }
        // Pair directed edges into lines.
        let mut by_pair: BTreeMap<(u32, u32), Vec<(u32, usize)>> = BTreeMap::new();
        for &(a, b, s) in &split {
            by_pair.entry((a.min(b), a.max(b))).or_default().push((a, s));
        }
        let side = |sector: usize, other: Option<usize>| -> Sidedef {
            let spec = &self.sectors[sector];
            match other {
                None => Sidedef { sector: sector as u32, middle: spec.wall.clone(), ..Sidedef::default() },
                Some(o) => {
                    let trim = &self.sectors[o].trim;
                    Sidedef { sector: sector as u32, upper: trim.clone(), lower: trim.clone(), ..Sidedef::default() }
                }
            }
        };
        let mut lines = Vec::new();
        for ((lo, hi), sides) in by_pair {
            let fwd: Vec<usize> = sides.iter().filter(|x| x.0 == lo).map(|x| x.1).collect();
            let back: Vec<usize> = sides.iter().filter(|x| x.0 == hi).map(|x| x.1).collect();
            let line = match (fwd.first(), back.first()) {
                (Some(&f), Some(&b)) => Linedef {
                    v1: lo,
                    v2: hi,
                    front: side(f, Some(b)),
                    back: Some(side(b, Some(f))),
                    ..Linedef::default()
                },
                (Some(&f), None) => Linedef { v1: lo, v2: hi, front: side(f, None), ..Linedef::default() },
                (None, Some(&b)) => Linedef { v1: hi, v2: lo, front: side(b, None), ..Linedef::default() },
                (None, None) => continue,
            };
            lines.push(line);
        }
        Map2D {
            version: MAP2D_VERSION,
            name: self.name.clone(),
            vertices,
            sectors: self
                .sectors
                .iter()
                .map(|s| Sector {
                    floor: s.floor,
                    ceiling: s.ceiling,
                    light: s.light,
                    floor_material: s.floor_material.clone(),
                    ceiling_material: s.ceiling_material.clone(),
                })
                .collect(),
            lines,
            things: self.things.clone(),
            materials: self.materials.clone(),
            textures: Vec::new(),
            art: None,
            entities: Vec::new(),
        }
    }
}

impl Map2D {
    /// The map as RON text, in the layout the docs describe (one element per line).
    #[must_use]
    pub fn to_ron(&self) -> String {
        use std::fmt::Write;
        let f = |v: f64| if v.fract() == 0.0 { format!("{}", v as i64) } else { format!("{v}") };
        let side = |s: &Sidedef| {
            let mut out = format!("(sector: {}", s.sector);
            for (k, v) in [("upper", &s.upper), ("middle", &s.middle), ("lower", &s.lower)] {
                if !v.is_empty() {
                    let _ = write!(out, ", {k}: {v:?}");
                }
            }
            for (k, v) in [("x_offset", s.x_offset), ("y_offset", s.y_offset)] {
                if v != 0.0 {
                    let _ = write!(out, ", {k}: {}", f(v));
                }
            }
            out.push(')');
            out
        };
        let mut o = String::new();
        let _ = writeln!(o, "Map2D(\n    version: {},\n    name: {:?},", self.version, self.name);
        o.push_str("    vertices: [\n");
        for (i, v) in self.vertices.iter().enumerate() {
            let _ = writeln!(o, "        ({}, {}), // {i}", f(v.0), f(v.1));
        }
        o.push_str("    ],\n    sectors: [\n");
        for (i, s) in self.sectors.iter().enumerate() {
            let _ = writeln!(
                o,
                "        (floor: {}, ceiling: {}, light: {}, floor_material: {:?}, ceiling_material: {:?}), // {i}",
                f(s.floor),
                f(s.ceiling),
                s.light,
                s.floor_material,
                s.ceiling_material
            );
        }
        o.push_str("    ],\n    lines: [\n");
        for (i, l) in self.lines.iter().enumerate() {
            let _ = write!(o, "        (v1: {}, v2: {}, front: {}", l.v1, l.v2, side(&l.front));
            if let Some(b) = &l.back {
                let _ = write!(o, ", back: {}", side(b));
            }
            for (k, v) in [("upper_unpegged", l.upper_unpegged), ("lower_unpegged", l.lower_unpegged)] {
                if v {
                    let _ = write!(o, ", {k}: true");
                }
            }
            let _ = writeln!(o, "), // {i}");
        }
        o.push_str("    ],\n    things: [\n");
        for t in &self.things {
            let _ = writeln!(o, "        (kind: {:?}, x: {}, y: {}, angle: {}),", t.kind, f(t.x), f(t.y), f(t.angle));
        }
        o.push_str("    ],\n");
        if !self.materials.is_empty() {
            o.push_str("    materials: {\n");
            for (k, c) in &self.materials {
                let _ = writeln!(o, "        {k:?}: (r: {}, g: {}, b: {}),", c.r, c.g, c.b);
            }
            o.push_str("    },\n");
        }
        o.push_str(")\n");
        o
    }
}
