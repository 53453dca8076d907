//! Stage: brush windings. Each side of each brush gets its polygon (the plane's base square
//! clipped by every other side). Repairs, each with a warning naming the brush: degenerate and
//! duplicate planes are dropped, sides that bound nothing are dropped silently (editors leave
//! them), and brushes that are empty, unbounded or have fewer than four real sides are dropped.
//! Also here: the plane table (planes in opposite pairs, coplanar sides share one plane) and
//! brush splitting, used by the BSP stage. Entry point: [`make_brushes`].

use std::collections::HashMap;
use std::time::Instant;

use glam::DVec3;

use crate::diag::Warning;
use crate::geom::{Aabb, Plane, Side, Winding, PLANE_EPSILON};
use crate::source::map3d::{BrushContents, Map3D};

use crate::geom::epsilon::{PLANE_DIST_EPSILON as DIST_EPSILON, PLANE_NORMAL_EPSILON as NORMAL_EPSILON};
/// Brushes reaching beyond this are unbounded (a side is missing).
const WORLD_LIMIT: f64 = 1.0e8;

/// Every plane of a compile, stored in pairs: `id ^ 1` is the same plane facing the other way.
#[derive(Default)]
pub(crate) struct PlaneSet {
    pub(crate) planes: Vec<Plane>,
    lookup: HashMap<(i64, i64, i64, i64), Vec<u32>>,
}

impl PlaneSet {
    fn key(p: &Plane, d: [f64; 4]) -> (i64, i64, i64, i64) {
        let q = |v: f64, s: f64| (v * s).floor() as i64;
        (q(p.normal.x + d[0], 100.0), q(p.normal.y + d[1], 100.0), q(p.normal.z + d[2], 100.0), q(p.dist + d[3], 1.0))
    }

    /// The id of `p` (added, with its flip, if new).
    pub(crate) fn find(&mut self, p: Plane) -> u32 {
        // A plane within the epsilons lies in `p`'s cell or, when `p` is that close to a cell's
        // edge, in the neighbour across it: only those cells are looked in.
        let (lo, hi) = (
            Self::key(&p, [-NORMAL_EPSILON, -NORMAL_EPSILON, -NORMAL_EPSILON, -DIST_EPSILON]),
            Self::key(&p, [NORMAL_EPSILON, NORMAL_EPSILON, NORMAL_EPSILON, DIST_EPSILON]),
        );
        for x in lo.0..=hi.0 {
            for y in lo.1..=hi.1 {
                for z in lo.2..=hi.2 {
                    for d in lo.3..=hi.3 {
                        if let Some(list) = self.lookup.get(&(x, y, z, d)) {
                            for &id in list {
                                let q = &self.planes[id as usize];
                                if (q.normal - p.normal).length() < NORMAL_EPSILON
                                    && (q.dist - p.dist).abs() < DIST_EPSILON
                                {
                                    return id;
                                }
                            }
                        }
                    }
                }
            }
        }
        let id = self.planes.len() as u32;
        self.planes.push(p);
        self.planes.push(p.flipped());
        self.lookup.entry(Self::key(&p, [0.0; 4])).or_default().push(id);
        let f = p.flipped();
        self.lookup.entry(Self::key(&f, [0.0; 4])).or_default().push(id + 1);
        id
    }

    #[must_use]
    pub(crate) fn get(&self, id: u32) -> &Plane {
        &self.planes[id as usize]
    }
}

/// A brush side during the compile.
#[derive(Clone, Debug)]
pub(crate) struct BrushSide {
    pub(crate) plane: u32,
    pub(crate) winding: Winding,
    /// Index into the level's materials.
    pub(crate) material: u32,
    pub(crate) visible: bool,
    /// Already used as a partition on the way down the tree.
    pub(crate) tested: bool,
    /// False for sides made by splitting.
    pub(crate) original: bool,
    /// May partition the tree: every side on the first build; on the second only the sides that
    /// border open space (see [`super::bsp3d`]).
    pub(crate) exposed: bool,
}

/// A convex brush (or a fragment of one) during the compile.
#[derive(Clone, Debug)]
pub(crate) struct Brush {
    pub(crate) sides: Vec<BrushSide>,
    pub(crate) bounds: Aabb,
    pub(crate) contents: BrushContents,
    pub(crate) detail: bool,
    pub(crate) seals: bool,
    /// Index of the brush in the map (after repairs).
    pub(crate) original: u32,
}

impl Brush {
    fn update_bounds(&mut self) {
        let mut b = Aabb::EMPTY;
        for s in &self.sides {
            for &p in &s.winding.points {
                b.extend(p);
            }
        }
        self.bounds = b;
    }

    /// Which side of `plane` the brush lies on.
    #[must_use]
    pub(crate) fn side_of(&self, plane: &Plane) -> Side {
        // Quick: the box's extent along the normal.
        let c = self.bounds.center();
        let e = self.bounds.size() * 0.5;
        let r = plane.normal.x.abs() * e.x + plane.normal.y.abs() * e.y + plane.normal.z.abs() * e.z;
        let d = plane.distance(c);
        if d - r > PLANE_EPSILON {
            return Side::Front;
        }
        if d + r < -PLANE_EPSILON {
            return Side::Back;
        }
        if plane.is_axial() {
            // For an axial plane the box test is exact: the brush reaches its bounds.
            return if d - r >= -PLANE_EPSILON {
                Side::Front
            } else if d + r <= PLANE_EPSILON {
                Side::Back
            } else {
                Side::Spanning
            };
        }
        let (mut f, mut b) = (false, false);
        for s in &self.sides {
            for &p in &s.winding.points {
                let dist = plane.distance(p);
                f |= dist > PLANE_EPSILON;
                b |= dist < -PLANE_EPSILON;
            }
            if f && b {
                return Side::Spanning;
            }
        }
        match (f, b) {
            (true, false) => Side::Front,
            (false, true) => Side::Back,
            (true, true) => Side::Spanning,
            (false, false) => Side::On,
        }
    }

    /// Split by plane `id` of `planes` into the parts in front and behind. The new sides on the
    /// plane are marked tested and invisible; sides already on it are marked tested.
    #[must_use]
    pub(crate) fn split(self, planes: &PlaneSet, id: u32) -> (Option<Brush>, Option<Brush>) {
        let plane = *planes.get(id);
        // The cap: the plane's square clipped inside every side of the brush.
        let extent = self.bounds.size().max_element() * 2.0 + 64.0;
        let mut cap = Some(centred_base(&plane, extent, self.bounds.center()));
        for s in &self.sides {
            let Some(w) = cap else { break };
            cap = w.clip_front(&planes.get(s.plane).flipped());
        }
        let part = || Brush { sides: Vec::with_capacity(self.sides.len() + 1), ..self };
        let (mut front, mut back) = (part(), part());
        for s in self.sides {
            let (f, b) = s.winding.split_owned(&plane);
            let side = |winding| BrushSide { winding, plane: s.plane, ..s };
            if let Some(f) = f {
                front.sides.push(side(f));
            }
            if let Some(b) = b {
                back.sides.push(side(b));
            }
        }
        let cap = cap.filter(|w| w.area() > PLANE_EPSILON);
        let mut out = [None, None];
        for (k, (mut part, cap_plane)) in [(front, id ^ 1), (back, id)].into_iter().enumerate() {
            if let Some(cw) = &cap {
                // The front part's cap faces back (out of the front part), and vice versa.
                let w = if k == 0 { cw.reversed() } else { cw.clone() };
                part.sides.push(BrushSide {
                    plane: cap_plane,
                    winding: w,
                    material: 0,
                    visible: false,
                    tested: true,
                    original: false,
                    exposed: false,
                });
            }
            if part.sides.len() >= 4 {
                part.update_bounds();
                if volume_ok(&part) {
                    out[k] = Some(part);
                }
            }
        }
        let [f, b] = out;
        (f, b)
    }
}

/// A brush counts only if it has some volume (sliver fragments from rounding are dropped).
fn volume_ok(b: &Brush) -> bool {
    let s = b.bounds.size();
    s.min_element() > PLANE_EPSILON * 4.0
}

/// The square of half-size `extent` on `plane`, centred on the projection of `centre`.
#[must_use]
pub(crate) fn centred_base(plane: &Plane, extent: f64, centre: DVec3) -> Winding {
    let mut w = Winding::base_for_plane(plane, extent);
    let offset = centre - plane.normal * plane.distance(centre) - plane.normal * plane.dist;
    for p in &mut w.points {
        *p += offset;
    }
    w
}

#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct BrushStats {
    pub(crate) brushes_in: usize,
    pub(crate) brushes: usize,
    pub(crate) sides: usize,
    pub(crate) dropped: usize,
    pub(crate) time_ms: f64,
}

/// Material lookup for brush sides (the level builder's table).
pub(crate) trait MaterialTable {
    fn material(&mut self, name: &str) -> u32;
}

impl MaterialTable for super::LevelBuilder {
    fn material(&mut self, name: &str) -> u32 {
        super::LevelBuilder::material(self, name)
    }
}

/// Windings for every brush; repairs as the module says. Clip brushes are kept (for collision).
pub(crate) fn make_brushes(
    map: &Map3D,
    planes: &mut PlaneSet,
    materials: &mut dyn MaterialTable,
    warnings: &mut Vec<crate::diag::Warning>,
) -> (Vec<Brush>, BrushStats) {
    let t0 = Instant::now();
    let mut stats = BrushStats { brushes_in: map.brushes.len(), ..BrushStats::default() };
    let mut out = Vec::with_capacity(map.brushes.len());
    let warn = |warnings: &mut Vec<Warning>, loc: &crate::diag::Location, msg: String| {
        warnings.push(Warning { location: loc.clone(), message: msg });
    };
    for b in &map.brushes {
        // Planes: drop degenerate and duplicate ones.
        let mut ids: Vec<(u32, usize)> = Vec::with_capacity(b.sides.len());
        for (si, s) in b.sides.iter().enumerate() {
            if s.plane.normal.length_squared() < 0.5 {
                warn(warnings, &b.location, format!("side {si} is degenerate (no plane); dropped"));
                continue;
            }
            let id = planes.find(s.plane);
            if ids.iter().any(|&(j, _)| j == id) {
                warn(warnings, &b.location, format!("side {si} repeats an earlier plane; dropped"));
                continue;
            }
            if ids.iter().any(|&(j, _)| j == id ^ 1) {
                warn(
                    warnings,
                    &b.location,
                    format!("side {si} is the reverse of another side: the brush is empty; dropped"),
                );
                ids.clear();
                break;
            }
            ids.push((id, si));
        }
        if ids.len() < 4 {
            if !ids.is_empty() || b.sides.len() < 4 {
                warn(
                    warnings,
                    &b.location,
                    format!("has {} usable plane(s), fewer than the 4 a closed brush needs; dropped", ids.len()),
                );
            }
            stats.dropped += 1;
            continue;
        }
        let mut brush = Brush {
            sides: Vec::with_capacity(ids.len()),
            bounds: Aabb::EMPTY,
            contents: b.contents,
            detail: b.detail,
            seals: b.seals,
            original: out.len() as u32,
        };
        let centre = ids.iter().fold(DVec3::ZERO, |acc, &(id, _)| acc + planes.get(id).normal * planes.get(id).dist)
            / ids.len() as f64;
        for &(id, si) in &ids {
            let plane = *planes.get(id);
            let mut w = Some(centred_base(&plane, WORLD_LIMIT * 2.0, centre));
            for &(other, _) in &ids {
                if other == id {
                    continue;
                }
                let Some(x) = w else { break };
                w = x.clip_front(&planes.get(other).flipped());
            }
            let Some(w) = w.filter(|w| w.area() > PLANE_EPSILON) else { continue };
            let side = &b.sides[si];
            let material = materials.material(&side.material);
            brush.sides.push(BrushSide {
                plane: id,
                winding: w,
                material,
                visible: side.visible,
                tested: false,
                original: true,
                exposed: true,
            });
        }
        brush.update_bounds();
        if brush.sides.len() < 4 || !volume_ok(&brush) {
            warn(warnings, &b.location, "encloses no volume (an empty solid); dropped".into());
            stats.dropped += 1;
            continue;
        }
        if brush.bounds.min.abs().max_element() > WORLD_LIMIT * 0.5
            || brush.bounds.max.abs().max_element() > WORLD_LIMIT * 0.5
        {
            warn(warnings, &b.location, "is not closed (it reaches beyond ±5e7); dropped".into());
            stats.dropped += 1;
            continue;
        }
        stats.sides += brush.sides.len();
        out.push(brush);
    }
    stats.brushes = out.len();
    stats.time_ms = t0.elapsed().as_secs_f64() * 1e3;
    (out, stats)
}
