//! Stage: extrude the 2D BSP into the common 3D level. Each subsector becomes a convex prism
//! cell between its sector's floor and ceiling: a floor polygon, a ceiling polygon and wall
//! faces (upper / middle / lower). Two-sided segs and minisegs become portals carrying the
//! opening between the higher floor and the lower ceiling. The 2D partitions become vertical
//! planes; under each subsector a short chain of nodes (its wall lines where the region reaches
//! past them, then the floor and ceiling planes) makes everything outside the prism solid, so
//! one 3D point/ray query works for 2D and 3D maps alike. Entry point: [`extrude`].

use std::collections::HashMap;
use std::time::Instant;

use glam::{DVec2, DVec3};

use super::nodes2d::{PartitionChild, PartitionTree};
use super::skins2d::{Part, Skins};
use super::subsectors::{EdgeKind, SubsectorPolygon};
use super::{LevelBuilder, PlanClusters};
use crate::diag::{Location, Warning};
use crate::geom::{Aabb, Line2, Plane, Polygon2, PLANE_EPSILON};
use crate::level::{ChildRef, Contents, FaceKind, Family, Leaf, Node, Portal};
use crate::source::Map2D;

#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct ExtrudeStats {
    pub(crate) cells: usize,
    pub(crate) closed_subsectors: usize,
    pub(crate) faces: usize,
    pub(crate) portals: usize,
    pub(crate) unmatched_edges: usize,
    pub(crate) time_ms: f64,
}

/// Build the 3D level from the 2D BSP and subsector polygons.
pub(crate) fn extrude(
    map: &Map2D,
    bsp: &PartitionTree,
    polys: &[SubsectorPolygon],
    clusters: PlanClusters,
    file: &std::path::Path,
    warnings: &mut Vec<Warning>,
) -> (LevelBuilder, ExtrudeStats) {
    let t0 = Instant::now();
    let mut stats = ExtrudeStats::default();
    let mut lb = LevelBuilder::new(map.name.clone(), Family::Doom);
    for (name, c) in &map.materials {
        lb.set_material_colour(name, [c.r, c.g, c.b]);
    }
    let art = map.art.clone().unwrap_or_else(|| std::sync::Arc::new(procedural_art(map)));
    let mut skins = Some(Skins::new(art));

    // Which subsector and edge lies across each directed polygon edge.
    let mut edge_owner: HashMap<(u32, u32), (u32, usize)> = HashMap::new();
    for (s, p) in polys.iter().enumerate() {
        let n = p.vertices.len();
        for i in 0..n {
            edge_owner.insert((p.vertices[i], p.vertices[(i + 1) % n]), (s as u32, i));
        }
    }
    let heights = |s: u32| {
        let sec = &map.sectors[bsp.subsectors[s as usize].sector as usize];
        (sec.floor, sec.ceiling)
    };
    let open = |s: u32| {
        let (f, c) = heights(s);
        polys[s as usize].vertices.len() >= 3 && c - f > PLANE_EPSILON
    };

    // Leaves first: leaf 0 is solid, then one per open subsector.
    let mut leaf_of = vec![0u32; polys.len()];
    for s in 0..polys.len() as u32 {
        if open(s) {
            leaf_of[s as usize] = lb.leaves.len() as u32;
            let sector = bsp.subsectors[s as usize].sector;
            let (f, c) = heights(s);
            let mut bounds = Aabb::EMPTY;
            for &v in &polys[s as usize].vertices {
                let p = bsp.vertices[v as usize];
                bounds.extend(DVec3::new(p.x, p.y, f));
                bounds.extend(DVec3::new(p.x, p.y, c));
            }
            lb.leaves.push(Leaf {
                contents: Contents::Empty,
                first_face: 0,
                face_count: 0,
                first_portal: 0,
                portal_count: 0,
                bounds,
                sector,
                first_brush: 0,
                brush_count: 0,
                cluster: u32::MAX,
            });
            stats.cells += 1;
        } else if polys[s as usize].vertices.len() >= 3 {
            stats.closed_subsectors += 1;
        }
    }

    // Faces, per leaf in order so each leaf's faces are contiguous.
    for s in 0..polys.len() as u32 {
        if !open(s) {
            continue;
        }
        let leaf = leaf_of[s as usize];
        let p = &polys[s as usize];
        let ss = bsp.subsectors[s as usize];
        let sector = &map.sectors[ss.sector as usize];
        let (f, c) = (sector.floor, sector.ceiling);
        let first_face = lb.faces.len() as u32;
        let n = p.vertices.len();

        // Floor: counterclockwise seen from above (the polygon is clockwise), facing up.
        let floor: Vec<u32> = p.vertices.iter().rev().map(|&v| lb.vertex_at(v, bsp.vertices[v as usize], f)).collect();
        let floor_plane = lb.plane(Plane::new(DVec3::Z, f));
        let fm = lb.material(&sector.floor_material);
        lb.push_face(floor_plane, &floor, fm, sector.light, FaceKind::Floor, leaf);
        if let Some(sk) = &mut skins {
            sk.flat(&sector.floor_material);
        }
        // Ceiling: facing down.
        let ceil: Vec<u32> = p.vertices.iter().map(|&v| lb.vertex_at(v, bsp.vertices[v as usize], c)).collect();
        let ceil_plane = lb.plane(Plane::new(-DVec3::Z, -c));
        let cm = lb.material(&sector.ceiling_material);
        lb.push_face(ceil_plane, &ceil, cm, sector.light, FaceKind::Ceiling, leaf);
        if let Some(sk) = &mut skins {
            sk.flat(&sector.ceiling_material);
        }

        for i in 0..n {
            let (va, vb) = (p.vertices[i], p.vertices[(i + 1) % n]);
            let (a, b) = (bsp.vertices[va as usize], bsp.vertices[vb as usize]);
            let wall_plane = lb.plane(Line2::through(a, b).plane());
            let (side, line) = match p.edges[i] {
                EdgeKind::Seg(si) => {
                    let seg = &bsp.segs[si as usize];
                    let l = &map.lines[seg.line as usize];
                    if seg.side == 0 {
                        (Some(&l.front), Some((l, l.v1)))
                    } else {
                        (l.back.as_ref(), Some((l, l.v2)))
                    }
                }
                EdgeKind::Miniseg => (None, None),
            };
            // Where this side's texture starts and runs, its offsets and the line's pegging.
            let placement = line.zip(side).map(|((l, start), sd)| {
                let s = map.vertices[start as usize];
                (DVec2::new(s.0, s.1), (sd.x_offset, sd.y_offset), (l.upper_unpegged, l.lower_unpegged))
            });
            let dir = (b - a).normalize_or_zero();
            let mut skin = |name: &str, part: Option<Part>| {
                if let Some(sk) = &mut skins {
                    match (part, placement) {
                        (None, _) => sk.sky(),
                        (Some(part), Some((start, offsets, pegging))) => {
                            sk.wall(name, start, dir, offsets, pegging, part)
                        }
                        (Some(_), None) => sk.none(),
                    }
                }
            };
            let partner = edge_owner.get(&(vb, va)).map(|&(t, _)| t);
            let mut wall = |lb: &mut LevelBuilder, lo: f64, hi: f64, name: &str, kind: FaceKind, part: Option<Part>| {
                if hi - lo > PLANE_EPSILON {
                    skin(name, part);
                    let q = [
                        lb.vertex_at(va, a, lo),
                        lb.vertex_at(vb, b, lo),
                        lb.vertex_at(vb, b, hi),
                        lb.vertex_at(va, a, hi),
                    ];
                    let m = lb.material(name);
                    lb.push_face(wall_plane, &q, m, sector.light, kind, leaf);
                }
            };
            let pick = |names: [&str; 3]| -> String {
                names.iter().find(|n| !n.is_empty() && **n != "-").map_or("-".to_string(), |s| (*s).to_string())
            };
            match partner {
                Some(t) => {
                    let (tf, tc) = heights(t);
                    let lower_top = tf.clamp(f, c);
                    let upper_bottom = tc.clamp(f, c).max(lower_top);
                    let (up, mid, low) = side.map_or(("", "", ""), |s| (&s.upper[..], &s.middle[..], &s.lower[..]));
                    wall(
                        &mut lb,
                        f,
                        lower_top,
                        &pick([low, mid, up]),
                        FaceKind::Lower,
                        Some(Part::Lower { ceiling: c, back_floor: tf }),
                    );
                    let t_sector = &map.sectors[bsp.subsectors[t as usize].sector as usize];
                    // Doom's sky hack: between two sky ceilings the upper wall shows sky.
                    let both_sky = is_sky(&sector.ceiling_material) && is_sky(&t_sector.ceiling_material);
                    let upper_name = if both_sky { sector.ceiling_material.clone() } else { pick([up, mid, low]) };
                    let part = (!both_sky).then_some(Part::Upper { ceiling: c, back_ceiling: tc });
                    wall(&mut lb, upper_bottom, c, &upper_name, FaceKind::Upper, part);
                    let (lo, hi) = (f.max(tf), c.min(tc));
                    if hi - lo > PLANE_EPSILON && open(t) && s < t {
                        let q = [
                            lb.vertex_at(va, a, lo),
                            lb.vertex_at(vb, b, lo),
                            lb.vertex_at(vb, b, hi),
                            lb.vertex_at(va, a, hi),
                        ];
                        lb.pending_portals.push((leaf, leaf_of[t as usize], wall_plane, q.to_vec()));
                    }
                }
                None => {
                    if p.edges[i] == EdgeKind::Miniseg || map_is_two_sided(map, bsp, p.edges[i]) {
                        // Nothing across a miniseg or a two-sided seg: the map is open here.
                        stats.unmatched_edges += 1;
                        if stats.unmatched_edges <= 20 {
                            warnings.push(Warning {
                                location: Location::file(file).element(format!("subsector {s}")),
                                message: format!(
                                    "edge ({:.3}, {:.3})-({:.3}, {:.3}) has no neighbour across it; closed with a wall",
                                    a.x, a.y, b.x, b.y
                                ),
                            });
                        }
                    }
                    let name =
                        side.map_or_else(|| sector.floor_material.clone(), |s| pick([&s.middle, &s.lower, &s.upper]));
                    wall(&mut lb, f, c, &name, FaceKind::Middle, Some(Part::Middle { floor: f, ceiling: c }));
                }
            }
        }
        let face_count = lb.faces.len() as u32 - first_face;
        let l = &mut lb.leaves[leaf as usize];
        l.first_face = first_face;
        l.face_count = face_count;
    }
    stats.faces = lb.faces.len();

    // Portals, listed by both leaves.
    let pending = std::mem::take(&mut lb.pending_portals);
    for (l0, l1, plane, verts) in pending {
        let first = lb.portal_vertices.len() as u32;
        lb.portal_vertices.extend_from_slice(&verts);
        lb.portals.push(Portal { leaves: [l0, l1], plane, first_vertex: first, vertex_count: verts.len() as u32 });
    }
    super::builder::list_leaf_portals(&lb.portals, &mut lb.leaves, &mut lb.leaf_portals);
    stats.portals = lb.portals.len();
    if clusters == PlanClusters::Convex {
        plan_clusters(&mut lb, bsp, polys, &leaf_of);
    }

    // The 3D tree: the 2D partitions, then each subsector's chain.
    if let Some(root) = bsp.root {
        let r = emit(&mut lb, bsp, polys, &leaf_of, &open, &heights, root);
        lb.root = r;
    }

    // Things and the player start.
    for t in &map.things {
        let p = DVec2::new(t.x, t.y);
        let here = map.sector_at(p).map(|s| &map.sectors[s]);
        let z = here.map_or(0.0, |s| s.floor);
        if let Some(sk) = &mut skins {
            let (light, f, c) = here.map_or((0, 0.0, 0.0), |s| (s.light, s.floor, s.ceiling));
            sk.thing(t.doom_type.unwrap_or(0), light, f, c);
        }
        lb.things.push(crate::level::Thing {
            kind: t.kind,
            position: DVec3::new(t.x, t.y, z),
            angle: t.angle,
            radius: t.radius,
            height: t.height,
            doom_type: t.doom_type.unwrap_or(0),
        });
    }
    // The entities: a WAD map's own (things, special lines, tagged sectors); a native map's
    // things, as entities of class `thing`.
    lb.entities = if map.entities.is_empty() {
        map.things
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let keys = [
                    ("thing", i.to_string()),
                    ("kind", format!("{:?}", t.kind)),
                    ("x", t.x.to_string()),
                    ("y", t.y.to_string()),
                    ("angle", t.angle.to_string()),
                ];
                let location = crate::diag::Location::file(file).element(format!("things[{i}]"));
                let mut e = crate::level::entities::Entity::with_keys(
                    "thing",
                    keys.into_iter().map(|(k, v)| (k.to_string(), v)),
                    location,
                );
                e.origin = Some(DVec3::new(t.x, t.y, 0.0));
                e.angle = t.angle;
                e
            })
            .collect()
    } else {
        map.entities.clone()
    };
    if let Some(t) = map.player_start() {
        let z = map.sector_at(DVec2::new(t.x, t.y)).map_or(0.0, |s| map.sectors[s].floor);
        lb.player_start =
            crate::level::PlayerStart { eye: DVec3::new(t.x, t.y, z + Family::Doom.eye_height()), yaw: t.angle };
    }
    if let Some(sk) = &mut skins {
        sk.masked_walls(map);
    }
    lb.surfaces = skins.map(Skins::finish);
    stats.time_ms = t0.elapsed().as_secs_f64() * 1e3;
    (lb, stats)
}

/// The PVS clusters of a floor plan ([`PlanClusters::Convex`]): every open leaf starts as its
/// own; then, across each portal in order, two clusters become one when their union is convex in
/// the plan (the hull of both polygons has no more area than the two). The BSP cuts an open room
/// into many leaves wherever partitions cross it, and the flow's work grows with the square of
/// the clusters. Two convex clusters meet on one line at most, so the vis graph keeps one
/// segment per cluster pair; a cluster's PVS is what any of its leaves may see (conservative;
/// looser than per leaf where a step or a pillar's shadow divides what its parts see).
/// Leaf `leaf_of[s]` is open subsector `s` (0: closed). Greedy, so the clusters follow the order
/// of equally long portals, which a turn of the map may change (the invariance test allows it).
fn plan_clusters(lb: &mut LevelBuilder, bsp: &PartitionTree, polys: &[SubsectorPolygon], leaf_of: &[u32]) {
    let n = lb.leaves.len();
    let mut hull: Vec<Polygon2> = vec![Polygon2 { points: Vec::new() }; n];
    for (s, &leaf) in leaf_of.iter().enumerate() {
        if leaf != 0 {
            hull[leaf as usize] = Polygon2::hull(polys[s].vertices.iter().map(|&v| bsp.vertices[v as usize]).collect());
        }
    }
    let mut area: Vec<f64> = hull.iter().map(Polygon2::signed_area).collect();
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn find(parent: &mut [u32], mut i: u32) -> u32 {
        while parent[i as usize] != i {
            parent[i as usize] = parent[parent[i as usize] as usize];
            i = parent[i as usize];
        }
        i
    }
    // Longest shared edges first (then in portal order): rooms merge before the slivers along
    // their walls (freedoom2 MAP01: 277 clusters, 335 in portal order).
    let mut order: Vec<(f64, u32)> = lb
        .portals
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let v = &lb.portal_vertices[p.first_vertex as usize..];
            (lb.vertices[v[0] as usize].truncate().distance(lb.vertices[v[1] as usize].truncate()), k as u32)
        })
        .collect();
    order.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
    for &(_, k) in &order {
        let [l0, l1] = lb.portals[k as usize].leaves;
        let (a, b) = (find(&mut parent, l0), find(&mut parent, l1));
        if a == b {
            continue;
        }
        let (a, b) = (a.min(b), a.max(b));
        let joined = Polygon2::hull(hull[a as usize].points.iter().chain(&hull[b as usize].points).copied().collect());
        let (sum, got) = (area[a as usize] + area[b as usize], joined.signed_area());
        if got <= sum * (1.0 + 1e-9) {
            parent[b as usize] = a;
            hull[a as usize] = joined;
            hull[b as usize].points = Vec::new();
            area[a as usize] = sum;
        }
    }
    // Dense ids in leaf order.
    let mut id = vec![u32::MAX; n];
    let mut next = 0u32;
    for leaf in 1..n as u32 {
        if !lb.leaves[leaf as usize].contents.is_open() {
            continue;
        }
        let r = find(&mut parent, leaf) as usize;
        if id[r] == u32::MAX {
            id[r] = next;
            next += 1;
        }
        lb.leaves[leaf as usize].cluster = id[r];
    }
}

/// Procedural pictures for a map that brings none, each material in its colour.
fn procedural_art(map: &Map2D) -> crate::source::wad::textures::WadArt {
    let mut walls = std::collections::BTreeSet::new();
    let mut flats = std::collections::BTreeSet::new();
    for l in &map.lines {
        for sd in std::iter::once(&l.front).chain(&l.back) {
            for n in [&sd.upper, &sd.middle, &sd.lower] {
                if !n.is_empty() && n != "-" {
                    walls.insert(n.to_ascii_uppercase());
                }
            }
        }
    }
    for sec in &map.sectors {
        for n in [&sec.floor_material, &sec.ceiling_material] {
            if !is_sky(n) {
                flats.insert(n.to_ascii_uppercase());
            }
        }
    }
    // Floors can be closed with a wall of the floor's material (a miniseg): walls get them too.
    walls.extend(flats.iter().cloned());
    let colours: HashMap<String, [u8; 3]> =
        map.materials.iter().map(|(k, c)| (k.to_ascii_uppercase(), [c.r, c.g, c.b])).collect();
    let colour = |n: &str| colours.get(n).copied().unwrap_or_else(|| crate::materials::colour_for_name(n));
    crate::source::procedural::art(&walls, &flats, &colour)
}

fn map_is_two_sided(map: &Map2D, bsp: &PartitionTree, e: EdgeKind) -> bool {
    match e {
        EdgeKind::Seg(si) => map.lines[bsp.segs[si as usize].line as usize].back.is_some(),
        EdgeKind::Miniseg => false,
    }
}

fn is_sky(name: &str) -> bool {
    super::is_sky_name(name)
}

#[allow(clippy::too_many_arguments)]
fn emit(
    lb: &mut LevelBuilder,
    bsp: &PartitionTree,
    polys: &[SubsectorPolygon],
    leaf_of: &[u32],
    open: &dyn Fn(u32) -> bool,
    heights: &dyn Fn(u32) -> (f64, f64),
    child: PartitionChild,
) -> ChildRef {
    match child {
        PartitionChild::Node(n) => {
            let node = bsp.nodes[n as usize];
            let plane = lb.plane(node.line.plane());
            let idx = lb.reserve_node(plane);
            let f = emit(lb, bsp, polys, leaf_of, open, heights, node.children[0]);
            let b = emit(lb, bsp, polys, leaf_of, open, heights, node.children[1]);
            lb.finish_node(idx, [f, b]);
            ChildRef::node(idx)
        }
        PartitionChild::Subsector(s) => {
            if !open(s) {
                return lb.solid_leaf();
            }
            let p = &polys[s as usize];
            let (f, c) = heights(s);
            // The planes cutting the region down to the prism: wall lines the region reaches past,
            // then floor and ceiling.
            let mut planes: Vec<Plane> = Vec::new();
            let n = p.vertices.len();
            let mut region = p.region.clone();
            for i in 0..n {
                if !matches!(p.edges[i], EdgeKind::Seg(_)) {
                    continue;
                }
                let a = bsp.vertices[p.vertices[i] as usize];
                let b = bsp.vertices[p.vertices[(i + 1) % n] as usize];
                let line = Line2::through(a, b);
                let behind = region.clip_back(&line);
                if behind.signed_area() > PLANE_EPSILON {
                    let pl = line.plane();
                    if !planes
                        .iter()
                        .any(|q| (q.normal - pl.normal).length() < 1e-12 && (q.dist - pl.dist).abs() < PLANE_EPSILON)
                    {
                        planes.push(pl);
                    }
                    region = region.clip_front(&line);
                }
            }
            planes.push(Plane::new(DVec3::Z, f));
            planes.push(Plane::new(-DVec3::Z, -c));
            let leaf = ChildRef::leaf(leaf_of[s as usize]);
            let mut ids = Vec::with_capacity(planes.len());
            for pl in &planes {
                let pid = lb.plane(*pl);
                ids.push(lb.reserve_node(pid));
            }
            // Innermost first, so each node's bounds include its finished child's.
            for (k, &id) in ids.iter().enumerate().rev() {
                let front = if k + 1 < ids.len() { ChildRef::node(ids[k + 1]) } else { leaf };
                let solid = lb.solid_leaf();
                lb.finish_node(id, [front, solid]);
            }
            ChildRef::node(ids[0])
        }
    }
}

impl LevelBuilder {
    /// A new solid leaf: each solid region of the tree gets its own, so collision can give it a brush.
    fn solid_leaf(&mut self) -> ChildRef {
        let idx = self.leaves.len() as u32;
        self.leaves.push(Leaf::solid());
        ChildRef::leaf(idx)
    }

    fn reserve_node(&mut self, plane: u32) -> u32 {
        let idx = self.nodes.len() as u32;
        self.nodes.push(Node { plane, children: [ChildRef::SOLID; 2], bounds: Aabb::EMPTY });
        idx
    }

    fn finish_node(&mut self, idx: u32, children: [ChildRef; 2]) {
        let mut bounds = Aabb::EMPTY;
        for c in children {
            if c.is_leaf() {
                let l = &self.leaves[c.index() as usize];
                if l.contents.is_open() {
                    bounds = bounds.union(&l.bounds);
                }
            } else {
                bounds = bounds.union(&self.nodes[c.index() as usize].bounds);
            }
        }
        let n = &mut self.nodes[idx as usize];
        n.children = children;
        n.bounds = bounds;
    }
}
