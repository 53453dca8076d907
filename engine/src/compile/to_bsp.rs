//! (Why this file is long: it makes all fifteen lumps of one file from one level, and each lump
//! needs another's numbering — planes, edges, texinfo and the luxel windows are shared by the
//! world and the models — so they are built in one pass over shared tables.)
//!
//! A compiled brush level as a Quake BSP ([`Bsp`]), for Quake engines: `mapc build MAP.map -o
//! MAP.bsp`. Every lump is made from the level:
//!
//! - **planes**: the level's, each stored once facing the way Quake's engines require (an axial
//!   plane's normal is +x, +y or +z, whose fast side test reads one coordinate; any other plane's
//!   largest component positive), a node's children swapped and a face's side flag set where the
//!   level's plane faces the other way;
//! - **nodes and leafs**: the level's tree as it is (already in pre-order from node 0), every
//!   solid leaf written as Quake's shared solid leaf 0, the open, liquid and sky leaves numbered
//!   from 1 in the level's order;
//! - **faces**: each level face on the deepest node of its leaf's path whose plane it lies on
//!   (where engines that walk the tree look for it), split where its texture extents pass 240
//!   texels (qbsp's `-subdivide 240`: software engines refuse a lightmap over 256 texels; sky and
//!   liquids are left whole, as the engines subdivide those themselves), its vertices in Quake's
//!   clockwise order, edges shared between faces and walked backwards (negative surfedges) by the
//!   second face;
//! - **marksurfaces**: a leaf's faces (each face of a level belongs to one leaf);
//! - **textures and texinfo**: the level's textures with their four mip levels (made by
//!   point-sampling where the level stores fewer), a placeholder for every material no texture
//!   was found for (named, counted: a checkerboard, with Quake's default axes for its plane);
//! - **lighting**: each face's lightmap window as the engines compute it from the written
//!   vertices and axes (luxels every 16 texels from `floor(min / 16)`), cut from the level's
//!   lightmap, grey in the BSP (the mean of the channels) and RGB in a `.lit` beside it when the
//!   light is coloured;
//! - **visibility**: the cluster PVS expanded to leaves (bit `j − 1` of a row is leaf `j`), rows
//!   run-length coded and shared by the leaves of one cluster;
//! - **models**: the world, then every brush model: its own hull-0 tree built from its collision
//!   brushes (a trigger's or illusionary model's, which has none, from its box), its faces;
//! - **clipnodes**: hulls 1 (32×32×56) and 2 (64×64×88) of the world and of every model, trees of
//!   the collision brushes (faces and bevels) pushed out by the hull's box, as qbsp builds them;
//! - **entities**: the level's, a brush entity given `"model" "*N"`.

use std::collections::HashMap;

use glam::DVec3;
use rayon::prelude::*;

use super::brushes::{Brush as TreeBrush, BrushSide, PlaneSet};
use super::bsp3d::{self, TreeChild};
use crate::bspfile::{
    self, contents, Bsp, Child, ClipNode, Face as QFace, Leaf as QLeaf, LumpInfo, MipTex, Model as QModel,
    Node as QNode, Plane as QPlane, TexInfo as QTexInfo, Version,
};
use crate::geom::{Aabb, Plane, Winding, PLANE_EPSILON};
use crate::level::lightmap::{FaceLightmap, LUXEL};
use crate::level::{ChildRef, Contents, Level, MaterialFlags};
use crate::source::map3d::{BrushContents, TexAxes};

/// qbsp's `-subdivide 240`: no face's lightmap spans more than this many texels.
pub const SUBDIVIDE: f64 = 240.0;

/// How a level is written as a BSP.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExportOptions {
    /// Split faces whose texture extents pass this many texels (qbsp's `-subdivide`; at most
    /// 240 for software engines, which refuse lightmaps over 256 texels); `None`: never split
    /// (GL engines such as quakespasm take faces up to 2,000 texels).
    pub subdivide: Option<f64>,
}

impl Default for ExportOptions {
    fn default() -> Self {
        ExportOptions { subdivide: Some(SUBDIVIDE) }
    }
}
/// Quake's hulls 1 and 2: the player's box and the large monsters' (shamblers, fiends).
pub const HULLS: [([f64; 3], [f64; 3]); 2] = [bspfile::HULL_BOXES[1], bspfile::HULL_BOXES[2]];
/// Texinfo flag: not lit, not subdivided (sky, liquids).
const TEX_SPECIAL: u32 = 1;
/// Side of a placeholder texture (a multiple of 16, as the engines require).
const PLACEHOLDER: u32 = 64;

/// What the export made, for the report.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ExportStats {
    /// Level faces in, BSP faces out (more where faces were subdivided).
    pub level_faces: usize,
    pub faces: usize,
    pub subdivided: usize,
    /// Level faces whose leaf path has no node on their plane (put on the leaf's parent node).
    pub off_node_faces: usize,
    /// Materials written as placeholders (no texture found), sorted.
    pub placeholders: Vec<String>,
    pub clipnodes: [usize; 2],
    pub hull_ms: f64,
    /// Frames of animated textures (`+0name`…) the level did not carry, written as copies of a
    /// frame it does (the engines refuse an animation with a frame missing).
    pub animation_frames_copied: usize,
}

/// The BSP of a level, and its `.lit` (RGB light) when the light is coloured.
pub struct Export {
    pub bsp: Bsp,
    pub lit: Option<Vec<u8>>,
    pub stats: ExportStats,
}

/// Why a level cannot be a Quake BSP.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("a Quake BSP is made from a brush map (.map); this level is a 2D map's (use `mapc export-wad` for Doom engines)")]
    NotBrushLevel,
    #[error("the level's {what} {index} lies at {value}, beyond the ±{limit} a BSP's coordinates hold")]
    Coordinates { what: &'static str, index: usize, value: f64, limit: f64 },
}

/// The plane table: each plane once, canonically oriented.
#[derive(Default)]
struct Planes {
    list: Vec<QPlane>,
    ids: HashMap<[u32; 4], u32>,
}

impl Planes {
    /// The id of `p` and whether the stored plane faces the other way.
    fn id(&mut self, p: &Plane) -> (u32, bool) {
        let mut n = p.normal;
        let mut d = p.dist;
        let axis = p.major_axis();
        let axial = n[axis].abs() > 1.0 - 1e-9;
        let flip = n[axis] < 0.0;
        if flip {
            n = -n;
            d = -d;
        }
        let (normal, kind) = if axial {
            let mut a = [0.0f32; 3];
            a[axis] = 1.0;
            (a, axis as i32)
        } else {
            ([n.x as f32, n.y as f32, n.z as f32], 3 + axis as i32)
        };
        let dist = d as f32;
        let key = [normal[0].to_bits(), normal[1].to_bits(), normal[2].to_bits(), (dist + 0.0).to_bits()];
        let next = self.list.len() as u32;
        let id = *self.ids.entry(key).or_insert(next);
        if id == next {
            self.list.push(QPlane { normal, dist, kind });
        }
        (id, flip)
    }
}

/// Vertices and edges, shared.
#[derive(Default)]
struct Edges {
    vertexes: Vec<[f32; 3]>,
    vertex_ids: HashMap<[u32; 3], u32>,
    edges: Vec<[u32; 2]>,
    /// Edge `a → b` not yet walked backwards, by `(a, b)`.
    open: HashMap<(u32, u32), u32>,
    surfedges: Vec<i32>,
}

impl Edges {
    fn new() -> Self {
        // Edge 0 is never used: its negative would be itself.
        Edges { edges: vec![[0, 0]], ..Edges::default() }
    }

    fn vertex(&mut self, p: DVec3) -> u32 {
        let v = [p.x as f32, p.y as f32, p.z as f32];
        let key = v.map(|x| (x + 0.0).to_bits());
        let next = self.vertexes.len() as u32;
        let id = *self.vertex_ids.entry(key).or_insert(next);
        if id == next {
            self.vertexes.push(v);
        }
        id
    }

    /// Append a face's loop of vertices; returns its first surfedge.
    fn face(&mut self, verts: &[u32]) -> u32 {
        let first = self.surfedges.len() as u32;
        for i in 0..verts.len() {
            let (a, b) = (verts[i], verts[(i + 1) % verts.len()]);
            if let Some(e) = self.open.remove(&(b, a)) {
                self.surfedges.push(-(e as i32));
            } else {
                let e = self.edges.len() as u32;
                self.edges.push([a, b]);
                self.open.insert((a, b), e);
                self.surfedges.push(e as i32);
            }
        }
        first
    }
}

/// A face ready to be written: its points (level order: counterclockwise from the front), its
/// plane, texinfo and the level face it came from.
struct Piece {
    points: Vec<DVec3>,
    plane: Plane,
    texinfo: u32,
    special: bool,
    source: usize,
}

/// Texture axes of a texinfo, f64.
fn tex_value(v: &[f32; 4], p: DVec3) -> f64 {
    f64::from(v[0]) * p.x + f64::from(v[1]) * p.y + f64::from(v[2]) * p.z + f64::from(v[3])
}

/// Split `w` until neither texture axis spans more than [`SUBDIVIDE`] texels, at luxel lines
/// (multiples of 16 texels), so each piece's lightmap is a window of the whole face's.
fn subdivide(w: Winding, vecs: &[[f32; 4]; 2], size: f64, out: &mut Vec<Winding>) {
    for (axis, v) in vecs.iter().enumerate() {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &p in &w.points {
            let s = tex_value(v, p);
            lo = lo.min(s);
            hi = hi.max(s);
        }
        let dir = DVec3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2]));
        let len = dir.length();
        if len < 1e-9 || hi - lo <= size {
            continue;
        }
        let at = (lo / LUXEL).floor() * LUXEL + size;
        let plane = Plane::new(dir / len, (at - f64::from(v[3])) / len);
        let (front, back) = w.split(&plane);
        match (front, back) {
            (Some(f), Some(b)) => {
                subdivide(b, vecs, size, out);
                subdivide(f, vecs, size, out);
                return;
            }
            _ => {
                let _ = axis;
                continue;
            }
        }
    }
    out.push(w);
}

/// Quake's default axes on a plane (scale 1, no shift), for faces with no texture found.
fn default_vecs(normal: DVec3) -> [[f32; 4]; 2] {
    let a = TexAxes::standard(normal, [0.0, 0.0], 0.0, [1.0, 1.0]);
    [a.s.map(|x| x as f32), a.t.map(|x| x as f32)]
}

/// Four mip levels of a picture whose level 0 is `pixels`, each half the last by point sampling.
fn mip_chain(width: u32, height: u32, pixels: &[u8]) -> [Vec<u8>; 4] {
    let mut out: [Vec<u8>; 4] = Default::default();
    for (m, level) in out.iter_mut().enumerate() {
        let (w, h) = (width >> m, height >> m);
        let mut v = Vec::with_capacity((w * h) as usize);
        for y in 0..h {
            for x in 0..w {
                v.push(pixels[((y << m) * width + (x << m)) as usize]);
            }
        }
        *level = v;
    }
    out
}

/// A checkerboard for a texture that was not found (two greys of Quake's palette).
fn placeholder(name: &str) -> MipTex {
    let mut px = Vec::with_capacity((PLACEHOLDER * PLACEHOLDER) as usize);
    for y in 0..PLACEHOLDER {
        for x in 0..PLACEHOLDER {
            px.push(if ((x / 16) + (y / 16)) % 2 == 0 { 6 } else { 11 });
        }
    }
    MipTex {
        name: name.to_string(),
        width: PLACEHOLDER,
        height: PLACEHOLDER,
        mips: Some(mip_chain(PLACEHOLDER, PLACEHOLDER, &px)),
    }
}

/// A texture name as a miptex holds it: lower case ASCII, at most 15 bytes (and a NUL).
fn miptex_name(name: &str) -> String {
    name.to_ascii_lowercase().chars().filter(|c| c.is_ascii() && *c != '\0').take(15).collect()
}

/// The textures lump and a lookup from (level texture or material) to its slot.
struct Textures {
    list: Vec<Option<MipTex>>,
    by_name: HashMap<String, u32>,
    placeholders: Vec<String>,
}

impl Textures {
    fn slot(&mut self, level: &Level, texture: u32, material: &str) -> u32 {
        let surfaces = level.surfaces.as_ref();
        let real = surfaces.and_then(|s| s.textures.get(texture as usize).map(|t| (s, t)));
        // The texture's own name (the WAD's), lower case as Quake's tools write it.
        let name = miptex_name(real.map_or(material, |(_, t)| t.name.as_str()));
        let name = if name.is_empty() { miptex_name(material) } else { name };
        if let Some(&i) = self.by_name.get(&name) {
            return i;
        }
        let i = self.list.len() as u32;
        let tex = match real {
            Some((s, t)) if t.width % 16 == 0 && t.height % 16 == 0 && t.width > 0 && t.height > 0 => {
                let (w, h) = (u32::from(t.width), u32::from(t.height));
                let levels = s.mips.get(texture as usize).copied().unwrap_or(1) as usize;
                let stored: Option<[Vec<u8>; 4]> = (levels >= 4).then(|| {
                    std::array::from_fn(|k| {
                        let m = &s.textures[texture as usize + k];
                        let (mw, mh) = ((w >> k) as usize, (h >> k) as usize);
                        if usize::from(m.width) == mw && usize::from(m.height) == mh {
                            m.pixels.clone()
                        } else {
                            mip_chain(w, h, &t.pixels)[k].clone()
                        }
                    })
                });
                MipTex {
                    name: name.clone(),
                    width: w,
                    height: h,
                    mips: Some(stored.unwrap_or_else(|| mip_chain(w, h, &t.pixels))),
                }
            }
            _ => {
                self.placeholders.push(name.clone());
                placeholder(&name)
            }
        };
        self.list.push(Some(tex));
        self.by_name.insert(name, i);
        i
    }
}

/// Fill the gaps in every animated texture's frames (`+0`–`+9`, and the alternate `+a`–`+j`)
/// with copies of a frame that is there; returns how many were added.
fn complete_animations(list: &mut Vec<Option<MipTex>>) -> usize {
    let mut groups: std::collections::BTreeMap<(String, bool), Vec<(u8, usize)>> = std::collections::BTreeMap::new();
    for (i, t) in list.iter().enumerate() {
        let Some(t) = t else { continue };
        let b = t.name.as_bytes();
        if b.len() < 3 || b[0] != b'+' {
            continue;
        }
        let (frame, alt) = match b[1] {
            c @ b'0'..=b'9' => (c - b'0', false),
            c @ b'a'..=b'j' => (c - b'a', true),
            _ => continue,
        };
        groups.entry((t.name[2..].to_string(), alt)).or_default().push((frame, i));
    }
    let mut added = 0;
    for ((suffix, alt), frames) in groups {
        let top = frames.iter().map(|f| f.0).max().unwrap_or(0);
        for k in 0..=top {
            if frames.iter().any(|f| f.0 == k) {
                continue;
            }
            let Some(Some(src)) = list.get(frames[0].1).cloned() else { continue };
            let c = if alt { b'a' + k } else { b'0' + k } as char;
            list.push(Some(MipTex { name: format!("+{c}{suffix}"), ..src }));
            added += 1;
        }
    }
    added
}

/// A brush made of `planes` (a convex solid: the back sides of every plane) for the tree
/// builder, or `None` if it has no volume.
fn tree_brush(
    planes: &[Plane],
    set: &mut PlaneSet,
    contents: BrushContents,
    original: u32,
    exposed: Option<&[bool]>,
) -> Option<TreeBrush> {
    let mut bounds = Aabb::EMPTY;
    let mut sides = Vec::with_capacity(planes.len());
    // A box around the brush to start each side's square from.
    let mut extent = 0.0f64;
    for p in planes {
        extent = extent.max(p.dist.abs());
    }
    let extent = extent * 2.0 + 1024.0;
    for (k, p) in planes.iter().enumerate() {
        let Some(w) = super::collision::face_winding(p, planes, extent, p.normal * p.dist) else { continue };
        for &q in &w.points {
            bounds.extend(q);
        }
        sides.push(BrushSide {
            plane: set.find(*p),
            winding: w,
            material: 0,
            visible: false,
            tested: false,
            original: true,
            exposed: exposed.is_none_or(|e| e[k]),
        });
    }
    if sides.len() < 4 || bounds.is_empty() || bounds.size().min_element() <= PLANE_EPSILON * 4.0 {
        return None;
    }
    Some(TreeBrush { sides, bounds, contents, detail: false, seals: true, original })
}

/// The planes of a box.
fn box_planes(b: &Aabb) -> Vec<Plane> {
    let mut out = Vec::with_capacity(6);
    for axis in 0..3 {
        let mut n = DVec3::ZERO;
        n[axis] = 1.0;
        out.push(Plane::new(n, b.max[axis]));
        out.push(Plane::new(-n, -b.min[axis]));
    }
    out
}

/// `planes` pushed out by a hull's box: the set of box origins at which the box overlaps the
/// brush (qbsp's `ExpandBrush`; the brush already carries its axial and edge bevels).
fn expand(planes: &[Plane], mins: [f64; 3], maxs: [f64; 3]) -> Vec<Plane> {
    planes
        .iter()
        .map(|p| {
            let mut d = p.dist;
            for i in 0..3 {
                d += p.normal[i] * if p.normal[i] > 0.0 { -mins[i] } else { -maxs[i] };
            }
            Plane::new(p.normal, d)
        })
        .collect()
}

/// A tree of convex solids: `(planes, contents)` each; with `exposed`, only the planes it marks
/// (per solid, per plane) partition space.
fn solids_tree(solids: &[(Vec<Plane>, BrushContents)], exposed: Option<&[Vec<bool>]>) -> (bsp3d::Tree, PlaneSet) {
    let mut set = PlaneSet::default();
    let brushes: Vec<TreeBrush> = solids
        .iter()
        .enumerate()
        .filter_map(|(i, (p, c))| tree_brush(p, &mut set, *c, i as u32, exposed.map(|e| &e[i][..])))
        .collect();
    let (tree, _) = bsp3d::build_tree(&brushes, &set);
    (tree, set)
}

/// Which planes of each world collision brush (in `world_solids`' order) can bound the open
/// space of a clip hull, so that only they partition the hull's tree (as the level's second
/// build partitions by exposed sides only). A point on a hull's boundary is where the box
/// touches a brush at a point beside open space, so the boundary lies on the expansion of a
/// face that borders open space, or on a bevel of a brush that has one: a brush side is kept
/// when a world face lies on its plane within its bounds, a bevel (a plane that touches the
/// brush along an edge or at a corner) when its brush keeps a side, every plane of a clip brush
/// (it has no faces). A region no kept plane crosses is all open or all in some solid, or lies
/// in the void, which the outside fill makes solid anyway.
fn exposed_planes(level: &Level) -> Vec<Vec<bool>> {
    let key = |n: DVec3, d: f64| {
        (
            (n.x * 1000.0).round() as i64,
            (n.y * 1000.0).round() as i64,
            (n.z * 1000.0).round() as i64,
            (d * 10.0).round() as i64,
        )
    };
    type PlaneKey = (i64, i64, i64, i64);
    let mut faces: HashMap<PlaneKey, Vec<(DVec3, f64, Aabb)>> = HashMap::new();
    for f in &level.faces[..level.world_faces()] {
        let p = level.planes[f.plane as usize];
        let mut b = Aabb::EMPTY;
        for q in level.face_points(f) {
            b.extend(q);
        }
        faces.entry(key(p.normal, p.dist)).or_default().push((p.normal, p.dist, b));
    }
    let touches = |p: &Plane, bounds: &Aabb| -> bool {
        let k = key(p.normal, p.dist);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    for dd in -1..=1 {
                        let Some(list) = faces.get(&(k.0 + dx, k.1 + dy, k.2 + dz, k.3 + dd)) else { continue };
                        if list.iter().any(|(n, d, b)| {
                            (*n - p.normal).length() < 1e-3
                                && (d - p.dist).abs() < 0.05
                                && b.min.cmple(bounds.max + DVec3::splat(0.1)).all()
                                && b.max.cmpge(bounds.min - DVec3::splat(0.1)).all()
                        }) {
                            return true;
                        }
                    }
                }
            }
        }
        false
    };
    level.brushes[..level.world_brushes()]
        .iter()
        .filter(|b| b.contents.blocks_movement())
        .map(|b| {
            let planes = level.brush_plane_list(b);
            if b.contents == Contents::Clip {
                return vec![true; planes.len()];
            }
            let extent = planes.iter().fold(0.0f64, |e, p| e.max(p.dist.abs())) * 2.0 + 1024.0;
            // A side: a plane whose face on the brush has area; the rest are bevels.
            let faces: Vec<Option<crate::geom::Winding>> = planes
                .iter()
                .map(|p| {
                    super::collision::face_winding(p, planes, extent, p.normal * p.dist).filter(|w| w.area() > 0.01)
                })
                .collect();
            let kept: Vec<bool> =
                planes.iter().zip(&faces).map(|(p, f)| f.is_some() && touches(p, &b.bounds)).collect();
            // A bevel touches the brush along the edge (or at the corner) where some sides meet:
            // it is kept when one of those sides is.
            planes
                .iter()
                .zip(&faces)
                .enumerate()
                .map(|(k, (p, f))| {
                    kept[k]
                        || (f.is_none()
                            && faces.iter().zip(&kept).any(|(g, &kg)| {
                                kg && g.as_ref().is_some_and(|w| w.points.iter().any(|q| p.distance(*q).abs() < 0.01))
                            }))
                })
                .collect()
        })
        .collect()
}

/// A clip hull's tree of solids and which of its leaves are solid: the solids' own leaves and
/// the space the outside reaches (through the tree's portals, from beyond the solids' box), as
/// qbsp fills each hull's outside.
struct HullTree {
    tree: bsp3d::Tree,
    set: PlaneSet,
    solid: Vec<bool>,
}

/// Build a hull's tree (the part of a hull that runs in parallel with the others).
fn hull_tree(
    solids: &[(Vec<Plane>, BrushContents)],
    exposed: Option<&[Vec<bool>]>,
    fill: Option<&crate::source::map3d::Map3D>,
) -> HullTree {
    let (tree, set) = solids_tree(solids, exposed);
    let mut solid: Vec<bool> = tree.leaves.iter().map(|l| l.contents != Contents::Empty).collect();
    if let Some(entities) = fill.filter(|_| !tree.nodes.is_empty()) {
        let (portals, _) = super::portals3d::make_portals(&tree, &set);
        // A hull that leaks (an entity the hull's box cannot reach from inside) keeps its tree.
        if let (Ok(outside), _) = super::outside::flood(&tree, &set, &portals, entities) {
            for (s, o) in solid.iter_mut().zip(outside) {
                *s |= o;
            }
        }
    }
    HullTree { tree, set, solid }
}

/// Append a hull's tree as clip nodes; returns the head (a clip node, or contents when the tree
/// is one leaf). Every node whose two sides hold the same contents is one leaf of those
/// contents. Nodes are written in pre-order.
fn emit_clip(hull: &HullTree, planes: &mut Planes, out: &mut Vec<ClipNode>) -> i32 {
    let HullTree { tree, set, solid } = hull;
    let solid = &solid[..];
    fn leaf_code(solid: &[bool], l: u32) -> i32 {
        if solid[l as usize] {
            contents::SOLID
        } else {
            contents::EMPTY
        }
    }
    // What each subtree comes to: one contents (every leaf below alike) or a node to write.
    fn collapse(c: TreeChild, tree: &bsp3d::Tree, solid: &[bool], memo: &mut [i32]) -> i32 {
        match c {
            TreeChild::Leaf(l) => leaf_code(solid, l),
            TreeChild::Node(n) => {
                let node = tree.nodes[n as usize];
                let f = collapse(node.children[0], tree, solid, memo);
                let b = collapse(node.children[1], tree, solid, memo);
                memo[n as usize] = if f < 0 && f == b { f } else { 0 };
                memo[n as usize]
            }
        }
    }
    // Written in pre-order: the engines require every node of a hull to follow its head node.
    fn emit(
        c: TreeChild,
        tree: &bsp3d::Tree,
        solid: &[bool],
        memo: &[i32],
        set: &PlaneSet,
        planes: &mut Planes,
        out: &mut Vec<ClipNode>,
    ) -> i32 {
        match c {
            TreeChild::Leaf(l) => leaf_code(solid, l),
            TreeChild::Node(n) if memo[n as usize] < 0 => memo[n as usize],
            TreeChild::Node(n) => {
                let node = tree.nodes[n as usize];
                let (plane, flip) = planes.id(set.get(node.plane));
                let at = out.len();
                out.push(ClipNode { plane, children: [0, 0] });
                let f = emit(node.children[0], tree, solid, memo, set, planes, out);
                let b = emit(node.children[1], tree, solid, memo, set, planes, out);
                out[at].children = if flip { [b, f] } else { [f, b] };
                at as i32
            }
        }
    }
    let mut memo = vec![0i32; tree.nodes.len()];
    collapse(tree.root, tree, solid, &mut memo);
    emit(tree.root, tree, solid, &memo, set, planes, out)
}

fn bounds_f32(b: &Aabb) -> ([f32; 3], [f32; 3]) {
    if b.is_empty() {
        return ([0.0; 3], [0.0; 3]);
    }
    (
        [b.min.x.floor() as f32, b.min.y.floor() as f32, b.min.z.floor() as f32],
        [b.max.x.ceil() as f32, b.max.y.ceil() as f32, b.max.z.ceil() as f32],
    )
}

fn quake_contents(c: Contents) -> i32 {
    match c {
        Contents::Empty => contents::EMPTY,
        Contents::Water => contents::WATER,
        Contents::Slime => contents::SLIME,
        Contents::Lava => contents::LAVA,
        Contents::Sky => contents::SKY,
        Contents::Solid | Contents::Clip => contents::SOLID,
    }
}

/// Does plane `a` lie on plane `b` (either facing)?
fn coplanar(a: &Plane, b: &Plane) -> bool {
    let same = (a.normal - b.normal).length() < 1e-6 && (a.dist - b.dist).abs() < 1e-3;
    let opp = (a.normal + b.normal).length() < 1e-6 && (a.dist + b.dist).abs() < 1e-3;
    same || opp
}

/// The level as a Quake BSP (BSP29's layout; the caller writes it as BSP29 or BSP2).
pub fn level_to_bsp(level: &Level, options: &ExportOptions) -> Result<Export, ExportError> {
    if level.family != crate::level::Family::Quake {
        return Err(ExportError::NotBrushLevel);
    }
    const LIMIT: f64 = 1.0e6;
    for (i, v) in level.vertices.iter().enumerate() {
        let m = v.abs().max_element();
        if !m.is_finite() || m > LIMIT {
            return Err(ExportError::Coordinates { what: "vertex", index: i, value: m, limit: LIMIT });
        }
    }
    let mut stats = ExportStats { level_faces: level.faces.len(), ..ExportStats::default() };
    let mut planes = Planes::default();
    let mut edges = Edges::new();
    let mut textures = Textures { list: Vec::new(), by_name: HashMap::new(), placeholders: Vec::new() };
    let mut texinfo: Vec<QTexInfo> = Vec::new();
    let mut texinfo_ids: HashMap<[u32; 10], u32> = HashMap::new();

    // Each level face's texinfo.
    let mut face_texinfo: Vec<(u32, bool)> = Vec::with_capacity(level.faces.len());
    for (fi, f) in level.faces.iter().enumerate() {
        let m = &level.materials[f.material as usize];
        let special = m.flags.has(MaterialFlags::SKY) || m.flags.has(MaterialFlags::LIQUID);
        let ti = level.surfaces.as_ref().and_then(|s| s.texinfo.get(fi)).copied();
        let (vecs, slot) = match ti {
            Some(t) if t.texture != crate::level::surfaces::TexInfo::NONE => {
                ([t.s, t.t], textures.slot(level, t.texture, &m.name))
            }
            _ => (default_vecs(level.planes[f.plane as usize].normal), textures.slot(level, u32::MAX, &m.name)),
        };
        let flags = if special { TEX_SPECIAL } else { 0 };
        let mut key = [0u32; 10];
        for (k, x) in vecs.iter().flatten().enumerate() {
            key[k] = (x + 0.0).to_bits();
        }
        key[8] = slot;
        key[9] = flags;
        let next = texinfo.len() as u32;
        let id = *texinfo_ids.entry(key).or_insert(next);
        if id == next {
            texinfo.push(QTexInfo { vecs, miptex: slot, flags });
        }
        face_texinfo.push((id, special));
    }

    // World leaves: solid ones are leaf 0, the rest numbered from 1.
    let mut qleaf: Vec<u32> = vec![0; level.leaves.len()];
    let mut leaf_of: Vec<usize> = vec![usize::MAX];
    for (i, l) in level.leaves.iter().enumerate() {
        if !matches!(l.contents, Contents::Solid | Contents::Clip) {
            qleaf[i] = leaf_of.len() as u32;
            leaf_of.push(i);
        }
    }
    let visleafs = leaf_of.len() - 1;

    // Each world face's node: the deepest on its leaf's path whose plane it lies on.
    let world_faces = level.world_faces();
    let mut face_node: Vec<u32> = vec![u32::MAX; world_faces];
    let mut stack: Vec<(ChildRef, Vec<u32>)> = vec![(level.root, Vec::new())];
    while let Some((c, path)) = stack.pop() {
        if c.is_leaf() {
            let l = c.index();
            for (k, f) in level.leaf_faces(l).iter().enumerate() {
                let fi = (level.leaves[l as usize].first_face as usize) + k;
                if fi >= world_faces {
                    continue;
                }
                let fp = &level.planes[f.plane as usize];
                let on = path
                    .iter()
                    .rev()
                    .find(|&&n| {
                        let np = level.nodes[n as usize].plane;
                        np == f.plane || coplanar(&level.planes[np as usize], fp)
                    })
                    .copied();
                face_node[fi] = match on {
                    Some(n) => n,
                    None => {
                        stats.off_node_faces += 1;
                        path.last().copied().unwrap_or(0)
                    }
                };
            }
        } else {
            let n = c.index();
            let mut p = path;
            p.push(n);
            for ch in level.nodes[n as usize].children {
                stack.push((ch, p.clone()));
            }
        }
    }

    // Pieces of the world faces, by node.
    let mut pieces_by_node: Vec<Vec<Piece>> = (0..level.nodes.len()).map(|_| Vec::new()).collect();
    let make_pieces = |fi: usize, offset: DVec3, stats: &mut ExportStats| -> Vec<Piece> {
        let f = &level.faces[fi];
        let (ti, special) = face_texinfo[fi];
        let plane = level.planes[f.plane as usize];
        let plane = Plane::new(plane.normal, plane.dist - plane.normal.dot(offset));
        let w = Winding::new(level.face_points(f).map(|p| p - offset).collect());
        let mut parts = Vec::new();
        if special || options.subdivide.is_none() {
            parts.push(w);
        } else {
            let size = options.subdivide.unwrap_or(SUBDIVIDE);
            subdivide(w, &texinfo[ti as usize].vecs, size, &mut parts);
            if parts.len() > 1 {
                stats.subdivided += 1;
            }
        }
        parts.into_iter().map(|w| Piece { points: w.points, plane, texinfo: ti, special, source: fi }).collect()
    };
    for (fi, &n) in face_node.iter().enumerate() {
        if n == u32::MAX {
            continue;
        }
        let p = make_pieces(fi, DVec3::ZERO, &mut stats);
        pieces_by_node[n as usize].extend(p);
    }

    let lightmaps = level.lightmaps.as_ref().filter(|l| !l.data.is_empty());
    let rgb = lightmaps.is_some_and(|l| l.faces.iter().any(|f| f.rgb && f.offset != FaceLightmap::NONE));
    let mut lighting: Vec<u8> = Vec::new();
    let mut lit: Vec<u8> = Vec::new();
    let mut faces: Vec<QFace> = Vec::new();
    let mut level_to_q: Vec<Vec<u32>> = vec![Vec::new(); level.faces.len()];

    let push_piece = |piece: &Piece,
                      planes: &mut Planes,
                      edges: &mut Edges,
                      faces: &mut Vec<QFace>,
                      lighting: &mut Vec<u8>,
                      lit: &mut Vec<u8>,
                      level_to_q: &mut Vec<Vec<u32>>| {
        let (plane, back) = planes.id(&piece.plane);
        // Quake's order: clockwise seen from the front.
        let mut verts: Vec<u32> = piece.points.iter().rev().map(|&p| edges.vertex(p)).collect();
        verts.dedup();
        while verts.len() > 1 && verts.first() == verts.last() {
            verts.pop();
        }
        if verts.len() < 3 {
            return;
        }
        let first_edge = edges.face(&verts);
        let ti = &texinfo[piece.texinfo as usize];
        let mut face = QFace {
            plane,
            back,
            first_edge,
            num_edges: verts.len() as u32,
            texinfo: piece.texinfo,
            styles: [255; 4],
            lightofs: None,
        };
        if let Some(lm) = lightmaps.filter(|_| !piece.special) {
            // The window the engines compute from the written vertices.
            let mut ext = [[f64::INFINITY, f64::NEG_INFINITY]; 2];
            for &v in &verts {
                let p = edges.vertexes[v as usize];
                let p = DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
                for (a, e) in ext.iter_mut().enumerate() {
                    let s = tex_value(&ti.vecs[a], p);
                    e[0] = e[0].min(s);
                    e[1] = e[1].max(s);
                }
            }
            let lo = [(ext[0][0] / LUXEL).floor() as i32, (ext[1][0] / LUXEL).floor() as i32];
            let hi = [(ext[0][1] / LUXEL).ceil() as i32, (ext[1][1] / LUXEL).ceil() as i32];
            let (w, h) = ((hi[0] - lo[0] + 1) as usize, (hi[1] - lo[1] + 1) as usize);
            let src = lm.faces.get(piece.source).copied().unwrap_or(FaceLightmap::UNLIT);
            face.lightofs = Some(lighting.len() as u32);
            face.styles = [0, 255, 255, 255];
            for j in 0..h {
                for i in 0..w {
                    let c = if src.offset == FaceLightmap::NONE {
                        [128; 3]
                    } else {
                        let si = (lo[0] + i as i32 - src.s0).clamp(0, i32::from(src.width) - 1) as usize;
                        let sj = (lo[1] + j as i32 - src.t0).clamp(0, i32::from(src.height) - 1) as usize;
                        lm.luxel(piece.source, si, sj).unwrap_or([128; 3])
                    };
                    lighting.push(((u32::from(c[0]) + u32::from(c[1]) + u32::from(c[2]) + 1) / 3) as u8);
                    if rgb {
                        lit.extend_from_slice(&c);
                    }
                }
            }
        }
        level_to_q[piece.source].push(faces.len() as u32);
        faces.push(face);
    };

    // World nodes, with their faces.
    let child = |c: ChildRef| -> Child {
        if c.is_leaf() {
            Child::Leaf(qleaf[c.index() as usize])
        } else {
            Child::Node(c.index())
        }
    };
    let mut nodes: Vec<QNode> = Vec::with_capacity(level.nodes.len());
    for (ni, n) in level.nodes.iter().enumerate() {
        let (plane, flip) = planes.id(&level.planes[n.plane as usize]);
        let first_face = faces.len() as u32;
        for p in &pieces_by_node[ni] {
            push_piece(p, &mut planes, &mut edges, &mut faces, &mut lighting, &mut lit, &mut level_to_q);
        }
        let (mins, maxs) = bounds_f32(&n.bounds);
        let ch = [child(n.children[0]), child(n.children[1])];
        nodes.push(QNode {
            plane,
            children: if flip { [ch[1], ch[0]] } else { ch },
            mins,
            maxs,
            first_face,
            num_faces: faces.len() as u32 - first_face,
        });
    }
    let world_qfaces = faces.len() as u32;
    stats.off_node_faces += face_node.iter().filter(|&&n| n == u32::MAX).count();

    // World leaves and their mark surfaces; the PVS rows.
    let mut leafs: Vec<QLeaf> = Vec::with_capacity(leaf_of.len());
    let mut marksurfaces: Vec<u32> = Vec::new();
    let mut visibility: Vec<u8> = Vec::new();
    let mut row_of_cluster: HashMap<u32, u32> = HashMap::new();
    leafs.push(QLeaf {
        contents: contents::SOLID,
        visofs: None,
        mins: [0.0; 3],
        maxs: [0.0; 3],
        first_marksurface: 0,
        num_marksurfaces: 0,
        ambient: [0; 4],
    });
    let row_bytes = visleafs.div_ceil(8);
    for &l in &leaf_of[1..] {
        let leaf = &level.leaves[l];
        let first = marksurfaces.len() as u32;
        let mut b = leaf.bounds;
        for (k, f) in level.leaf_faces(l as u32).iter().enumerate() {
            let fi = leaf.first_face as usize + k;
            marksurfaces.extend_from_slice(&level_to_q[fi]);
            for p in level.face_points(f) {
                b.extend(p);
            }
        }
        let visofs = match (&level.pvs, leaf.cluster) {
            (Some(pvs), c) if c != u32::MAX => Some(*row_of_cluster.entry(c).or_insert_with(|| {
                let seen = pvs.row(c);
                let mut row = vec![0u8; row_bytes];
                for (j, &other) in leaf_of[1..].iter().enumerate() {
                    let oc = level.leaves[other].cluster;
                    if oc != u32::MAX && (oc as usize) < seen.len() && seen.contains(oc as usize) {
                        row[j / 8] |= 1 << (j % 8);
                    }
                }
                let at = visibility.len() as u32;
                bspfile::compress_row(&row, &mut visibility);
                at
            })),
            _ => None,
        };
        let (mins, maxs) = bounds_f32(&b);
        leafs.push(QLeaf {
            contents: quake_contents(leaf.contents),
            visofs,
            mins,
            maxs,
            first_marksurface: first,
            num_marksurfaces: marksurfaces.len() as u32 - first,
            ambient: [0; 4],
        });
    }

    // Clip hulls of the world.
    let t0 = std::time::Instant::now();
    let mut clipnodes: Vec<ClipNode> = Vec::new();
    let world_solids =
        |hull: Option<usize>, first: usize, count: usize, offset: DVec3| -> Vec<(Vec<Plane>, BrushContents)> {
            level.brushes[first..first + count]
                .iter()
                .filter(|b| b.contents.blocks_movement())
                .map(|b| {
                    let p: Vec<Plane> = level
                        .brush_plane_list(b)
                        .iter()
                        .map(|p| Plane::new(p.normal, p.dist - p.normal.dot(offset)))
                        .collect();
                    let p = match hull {
                        Some(h) => expand(&p, HULLS[h].0, HULLS[h].1),
                        None => p,
                    };
                    (p, BrushContents::Solid)
                })
                .collect()
        };
    // The outside fill of each hull is qbsp's: from beyond the solids, through every opening the
    // hull's box passes (the entities take no part: with none in open space, the flood fills
    // only what the outside reaches; a hull cannot leak where the world did not).
    let entities = crate::source::map3d::Map3D {
        entities: level.entities.iter().take(1).cloned().collect(),
        ..Default::default()
    };
    // Every hull's tree is independent of the others: the world's two and each model's three are
    // built in parallel, then written in order (so the bytes do not depend on the threads).
    let exposed = exposed_planes(level);
    let world_hulls: Vec<HullTree> = (0..2)
        .into_par_iter()
        .map(|h| {
            hull_tree(&world_solids(Some(h), 0, level.world_brushes(), DVec3::ZERO), Some(&exposed), Some(&entities))
        })
        .collect();
    let model_solids = |m: &crate::level::Model| {
        let offset = m.origin;
        let local_box = Aabb::new(m.bounds.min - offset, m.bounds.max - offset);
        let mut solids = world_solids(None, m.first_brush as usize, m.brush_count as usize, offset);
        if solids.is_empty() && !m.bounds.is_empty() {
            solids.push((box_planes(&local_box), BrushContents::Solid));
        }
        // Hull 0 holds no clip brushes (they stop boxes, not points), as qbsp's.
        let clip: Vec<bool> = level.brushes[m.first_brush as usize..(m.first_brush + m.brush_count) as usize]
            .iter()
            .filter(|b| b.contents.blocks_movement())
            .map(|b| b.contents == Contents::Clip)
            .chain(std::iter::repeat(false))
            .take(solids.len())
            .collect();
        let hull0: Vec<(Vec<Plane>, BrushContents)> =
            solids.iter().zip(&clip).filter(|(_, &c)| !c).map(|(s, _)| s.clone()).collect();
        (solids, hull0)
    };
    let model_hulls: Vec<[HullTree; 3]> = level
        .models
        .par_iter()
        .map(|m| {
            let (solids, hull0) = model_solids(m);
            let boxed = |h: usize| -> Vec<(Vec<Plane>, BrushContents)> {
                solids.iter().map(|(p, c)| (expand(p, HULLS[h].0, HULLS[h].1), *c)).collect()
            };
            [hull_tree(&hull0, None, None), hull_tree(&boxed(0), None, None), hull_tree(&boxed(1), None, None)]
        })
        .collect();
    let mut world_heads = [0i32; 2];
    for (h, head) in world_heads.iter_mut().enumerate() {
        let before = clipnodes.len();
        *head = emit_clip(&world_hulls[h], &mut planes, &mut clipnodes);
        stats.clipnodes[h] += clipnodes.len() - before;
    }

    let mut models: Vec<QModel> = Vec::with_capacity(level.models.len() + 1);
    let (wmin, wmax) = bounds_f32(&level.bounds);
    models.push(QModel {
        mins: wmin,
        maxs: wmax,
        origin: [0.0; 3],
        headnode: [0, world_heads[0], world_heads[1], 0],
        visleafs: visleafs as u32,
        first_face: 0,
        num_faces: world_qfaces,
    });

    // Brush models: hull 0 from their collision brushes (or box), their faces on its nodes.
    for (m, hulls) in level.models.iter().zip(&model_hulls) {
        let offset = m.origin;
        let local_box = Aabb::new(m.bounds.min - offset, m.bounds.max - offset);
        let (tree, set) = (&hulls[0].tree, &hulls[0].set);
        // Hull 0: nodes and leaves.
        let first_node = nodes.len() as u32;
        fn walk0(
            c: TreeChild,
            tree: &bsp3d::Tree,
            set: &PlaneSet,
            planes: &mut Planes,
            nodes: &mut Vec<QNode>,
            leafs: &mut Vec<QLeaf>,
            bounds: ([f32; 3], [f32; 3]),
        ) -> Child {
            match c {
                TreeChild::Leaf(l) => {
                    if tree.leaves[l as usize].contents == Contents::Empty {
                        leafs.push(QLeaf {
                            contents: contents::EMPTY,
                            visofs: None,
                            mins: bounds.0,
                            maxs: bounds.1,
                            first_marksurface: 0,
                            num_marksurfaces: 0,
                            ambient: [0; 4],
                        });
                        Child::Leaf(leafs.len() as u32 - 1)
                    } else {
                        Child::Leaf(0)
                    }
                }
                TreeChild::Node(n) => {
                    let node = tree.nodes[n as usize];
                    let (plane, flip) = planes.id(set.get(node.plane));
                    let at = nodes.len();
                    nodes.push(QNode {
                        plane,
                        children: [Child::Leaf(0); 2],
                        mins: bounds.0,
                        maxs: bounds.1,
                        first_face: 0,
                        num_faces: 0,
                    });
                    let f = walk0(node.children[0], tree, set, planes, nodes, leafs, bounds);
                    let b = walk0(node.children[1], tree, set, planes, nodes, leafs, bounds);
                    nodes[at].children = if flip { [b, f] } else { [f, b] };
                    Child::Node(at as u32)
                }
            }
        }
        let mbounds = bounds_f32(&local_box);
        let root = match tree.root {
            TreeChild::Leaf(_) => {
                // No volume at all: one node whose both sides are empty, so the model still has a
                // head node.
                let (plane, _) = planes.id(&Plane::new(DVec3::Z, 0.0));
                leafs.push(QLeaf {
                    contents: contents::EMPTY,
                    visofs: None,
                    mins: mbounds.0,
                    maxs: mbounds.1,
                    first_marksurface: 0,
                    num_marksurfaces: 0,
                    ambient: [0; 4],
                });
                let l = Child::Leaf(leafs.len() as u32 - 1);
                nodes.push(QNode {
                    plane,
                    children: [l, l],
                    mins: mbounds.0,
                    maxs: mbounds.1,
                    first_face: 0,
                    num_faces: 0,
                });
                first_node
            }
            r => {
                let _ = walk0(r, tree, set, &mut planes, &mut nodes, &mut leafs, mbounds);
                first_node
            }
        };
        // The model's faces, each on the first of its nodes whose plane it lies on.
        let model_first_face = faces.len() as u32;
        let mut by_node: Vec<Vec<Piece>> = (0..nodes.len() - first_node as usize).map(|_| Vec::new()).collect();
        for fi in m.first_face as usize..(m.first_face + m.face_count) as usize {
            let fp = level.planes[level.faces[fi].plane as usize];
            let at = (first_node as usize..nodes.len())
                .find(|&k| {
                    let q = planes.list[nodes[k].plane as usize];
                    let qp = Plane::new(DVec3::from(q.normal.map(f64::from)), f64::from(q.dist));
                    let local = Plane::new(fp.normal, fp.dist - fp.normal.dot(offset));
                    coplanar(&qp, &local)
                })
                .unwrap_or(first_node as usize);
            let p = make_pieces(fi, offset, &mut stats);
            by_node[at - first_node as usize].extend(p);
        }
        for (k, list) in by_node.iter().enumerate() {
            let first = faces.len() as u32;
            for p in list {
                push_piece(p, &mut planes, &mut edges, &mut faces, &mut lighting, &mut lit, &mut level_to_q);
            }
            let n = &mut nodes[first_node as usize + k];
            n.first_face = first;
            n.num_faces = faces.len() as u32 - first;
        }
        // Clip hulls.
        let mut heads = [0i32; 2];
        for (h, head) in heads.iter_mut().enumerate() {
            let before = clipnodes.len();
            *head = emit_clip(&hulls[h + 1], &mut planes, &mut clipnodes);
            stats.clipnodes[h] += clipnodes.len() - before;
        }
        let (mins, maxs) = bounds_f32(&local_box);
        models.push(QModel {
            mins,
            maxs,
            origin: [offset.x as f32, offset.y as f32, offset.z as f32],
            headnode: [root as i32, heads[0], heads[1], 0],
            visleafs: 0,
            first_face: model_first_face,
            num_faces: faces.len() as u32 - model_first_face,
        });
    }
    stats.hull_ms = t0.elapsed().as_secs_f64() * 1e3;
    stats.animation_frames_copied = complete_animations(&mut textures.list);
    stats.faces = faces.len();
    stats.placeholders = textures.placeholders.clone();
    stats.placeholders.sort();

    let bsp = Bsp {
        version: Version::Bsp29,
        lumps: [LumpInfo::default(); 15],
        entities: entity_text(level),
        planes: planes.list,
        textures: textures.list,
        vertexes: edges.vertexes,
        visibility,
        nodes,
        texinfo,
        faces,
        lighting,
        clipnodes,
        leafs,
        marksurfaces,
        edges: edges.edges,
        surfedges: edges.surfedges,
        models,
    };
    Ok(Export { bsp, lit: rgb.then(|| bspfile::lit_file(&lit)), stats })
}

/// The entities lump: every entity of the level, a brush entity with its `"model" "*N"` (and its
/// `origin` when the model moves about one).
fn entity_text(level: &Level) -> String {
    let mut model_of: HashMap<u32, usize> = HashMap::new();
    for (k, m) in level.models.iter().enumerate() {
        model_of.insert(m.entity, k);
    }
    let mut out = String::new();
    for (i, e) in level.entities.iter().enumerate() {
        let mut keys = e.keys.clone();
        let model = model_of.get(&(i as u32)).copied();
        // As ericw-tools writes them: the compiler's own classes are gone from the entities (their
        // brushes are in the world), and the detail classes that became models are named as the
        // game's code knows them.
        let classname = match (e.classname.as_str(), model) {
            (
                "func_group" | "func_detail" | "func_detail_wall" | "func_detail_fence" | "func_detail_illusionary",
                None,
            ) => continue,
            ("func_detail_illusionary" | "func_illusionary_visblocker", Some(_)) => "func_illusionary",
            ("func_detail_wall" | "func_detail_fence" | "func_detail", Some(_)) => "func_wall",
            (c, _) => c,
        };
        keys.insert("classname".into(), classname.to_string());
        if let Some(k) = model {
            keys.insert("model".into(), format!("*{}", k + 1));
            let o = level.models[k].origin;
            if o != DVec3::ZERO {
                keys.insert("origin".into(), format!("{} {} {}", o.x, o.y, o.z));
            }
        }
        out.push_str("{\n");
        // classname first, as the tools write it.
        let quote = |s: &str| s.replace('"', "'");
        out.push_str(&format!("\"classname\" \"{}\"\n", quote(classname)));
        for (k, v) in &keys {
            if k == "classname" {
                continue;
            }
            out.push_str(&format!("\"{}\" \"{}\"\n", quote(k), quote(v)));
        }
        out.push_str("}\n");
    }
    out
}
