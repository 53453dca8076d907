//! (Why this file is long: it is the whole data model of a compiled level — every record type
//! with its invariants — which the other modules only read.)
//!
//! The compiled level: one format for 2D and 3D maps. A BSP of planes whose leaves are convex
//! cells (empty or solid), the faces bounding each empty leaf, the portals between leaves,
//! materials, things and the player start. Flat arrays and indices throughout.
//!
//! Invariants (checked by [`Level::validate`], which loading always runs):
//! - nodes are stored in pre-order: the root is node 0 and every child node index is greater than
//!   its parent's, so the tree is acyclic;
//! - leaf 0 is a solid leaf; solid leaves have no faces and no portals (each solid region of
//!   the tree may have its own solid leaf, which collision gives a brush);
//! - every face belongs to exactly one empty leaf and faces into it; a leaf's faces are contiguous;
//! - every portal joins two distinct empty leaves and is listed by both; its plane's normal points
//!   into `leaves[0]`.

pub mod entities;
pub mod hulls;
pub mod io;
pub mod lightgrid;
pub mod lightmap;
pub mod pvs;
pub mod query;
pub mod sample;
pub mod surfaces;
mod validate;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::geom::{Aabb, Plane};

/// A child of a node: a node index or (with [`ChildRef::LEAF_BIT`]) a leaf index.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ChildRef(pub u32);

impl ChildRef {
    pub const LEAF_BIT: u32 = 0x8000_0000;
    /// The shared solid leaf.
    pub const SOLID: ChildRef = ChildRef(Self::LEAF_BIT);

    #[must_use]
    pub fn node(i: u32) -> Self {
        ChildRef(i)
    }
    #[must_use]
    pub fn leaf(i: u32) -> Self {
        ChildRef(i | Self::LEAF_BIT)
    }
    #[must_use]
    pub fn is_leaf(self) -> bool {
        self.0 & Self::LEAF_BIT != 0
    }
    #[must_use]
    pub fn index(self) -> u32 {
        self.0 & !Self::LEAF_BIT
    }
}

/// What fills a leaf.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[repr(u8)]
pub enum Contents {
    Solid = 0,
    Empty = 1,
    Water = 2,
    Slime = 3,
    Lava = 4,
    Sky = 5,
    /// Blocks movement, is not drawn (brushes only).
    Clip = 6,
}

impl Contents {
    #[must_use]
    pub fn from_u8(v: u8) -> Option<Self> {
        Some(match v {
            0 => Contents::Solid,
            1 => Contents::Empty,
            2 => Contents::Water,
            3 => Contents::Slime,
            4 => Contents::Lava,
            5 => Contents::Sky,
            6 => Contents::Clip,
            _ => return None,
        })
    }

    /// Leaves the camera and the player may be in.
    #[must_use]
    pub fn is_open(self) -> bool {
        !matches!(self, Contents::Solid | Contents::Sky | Contents::Clip)
    }

    /// Brushes that stop a moving box.
    #[must_use]
    pub fn blocks_movement(self) -> bool {
        matches!(self, Contents::Solid | Contents::Sky | Contents::Clip)
    }
}

/// The map family, which sets player size and eye height.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[repr(u8)]
pub enum Family {
    /// 2D maps (Doom-like): radius 16, height 56, eye at 41.
    Doom = 0,
    /// 3D brush maps (Quake-like): 32×32×56 box, eye at 22 above the box centre.
    Quake = 1,
}

impl Family {
    #[must_use]
    pub fn eye_height(self) -> f64 {
        match self {
            Family::Doom => 41.0,
            Family::Quake => 46.0,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Node {
    pub plane: u32,
    /// `[front, back]`.
    pub children: [ChildRef; 2],
    pub bounds: Aabb,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Leaf {
    pub contents: Contents,
    pub first_face: u32,
    pub face_count: u32,
    /// Range in [`Level::leaf_portals`].
    pub first_portal: u32,
    pub portal_count: u32,
    pub bounds: Aabb,
    /// Source sector (2D maps) or `u32::MAX`.
    pub sector: u32,
    /// Range in [`Level::leaf_brushes`]: the collision brushes touching this leaf.
    pub first_brush: u32,
    pub brush_count: u32,
    /// The visibility cluster of an open leaf (`u32::MAX` for solid leaves): leaves of one
    /// cluster share a PVS row. 2D maps: open leaves merged while convex in the plan
    /// (or one a leaf, [`crate::compile::PlanClusters`]); brush maps: the structural
    /// leaf the detail brushes split it from.
    pub cluster: u32,
}

impl Leaf {
    /// An empty solid leaf (no faces, portals, brushes or cluster).
    #[must_use]
    pub fn solid() -> Leaf {
        Leaf {
            contents: Contents::Solid,
            first_face: 0,
            face_count: 0,
            first_portal: 0,
            portal_count: 0,
            bounds: Aabb::EMPTY,
            sector: u32::MAX,
            first_brush: 0,
            brush_count: 0,
            cluster: u32::MAX,
        }
    }
}

/// A convex collision solid: the intersection of the back sides of its planes (faces and bevels).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Brush {
    /// Range in [`Level::brush_planes`].
    pub first_plane: u32,
    pub plane_count: u32,
    pub contents: Contents,
    pub bounds: Aabb,
}

/// Which part of the map a face comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[repr(u8)]
pub enum FaceKind {
    Floor = 0,
    Ceiling = 1,
    Upper = 2,
    Middle = 3,
    Lower = 4,
    Brush = 5,
}

impl FaceKind {
    #[must_use]
    pub fn from_u8(v: u8) -> Option<Self> {
        Some(match v {
            0 => FaceKind::Floor,
            1 => FaceKind::Ceiling,
            2 => FaceKind::Upper,
            3 => FaceKind::Middle,
            4 => FaceKind::Lower,
            5 => FaceKind::Brush,
            _ => return None,
        })
    }
}

/// A convex polygon bounding an empty leaf, facing into it (counterclockwise seen from the front).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Face {
    pub plane: u32,
    pub first_vertex: u32,
    pub vertex_count: u32,
    pub material: u32,
    /// 0–255.
    pub light: u8,
    pub kind: FaceKind,
    pub leaf: u32,
}

impl Face {
    /// The `leaf` of a brush model's face: it belongs to no leaf of the world's tree.
    pub const MODEL_LEAF: u32 = u32::MAX;
}

/// A brush model: a brush entity's own geometry (Quake's `models` lump past the world), kept out
/// of the world's tree, drawn and collided at its place through the depth buffer and its own
/// brushes. A model never seals the world. Its faces are `Level::faces[first_face..][..face_count]`
/// (after every world face, `leaf` [`Face::MODEL_LEAF`]), its collision brushes
/// `Level::brushes[first_brush..][..brush_count]` (after the world's, in no leaf's list).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Model {
    /// The entity that owns it (an index into `Level::entities`).
    pub entity: u32,
    pub first_face: u32,
    pub face_count: u32,
    pub first_brush: u32,
    pub brush_count: u32,
    pub bounds: Aabb,
    /// Its origin (the centre of its `origin` brush, or its `origin` key; else zero), about
    /// which it moves.
    pub origin: DVec3,
    /// Drawn (a trigger's brushes are not).
    pub drawn: bool,
    /// Stops movement (a trigger's brushes do not).
    pub solid: bool,
}

/// An opening between two empty leaves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Portal {
    pub leaves: [u32; 2],
    /// Normal points into `leaves[0]`.
    pub plane: u32,
    pub first_vertex: u32,
    pub vertex_count: u32,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct MaterialFlags(pub u8);

impl MaterialFlags {
    pub const SKY: u8 = 1;
    pub const LIQUID: u8 = 2;

    #[must_use]
    pub fn has(self, f: u8) -> bool {
        self.0 & f != 0
    }
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Material {
    pub name: String,
    pub colour: [u8; 3],
    pub flags: MaterialFlags,
}

/// What a thing is (its role, whatever map format it came from).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[repr(u8)]
pub enum ThingKind {
    PlayerStart = 0,
    Monster = 1,
    Item = 2,
    Decoration = 3,
    Light = 4,
    Other = 5,
}

impl ThingKind {
    #[must_use]
    pub fn from_u8(v: u8) -> Option<Self> {
        Some(match v {
            0 => ThingKind::PlayerStart,
            1 => ThingKind::Monster,
            2 => ThingKind::Item,
            3 => ThingKind::Decoration,
            4 => ThingKind::Light,
            5 => ThingKind::Other,
            _ => return None,
        })
    }
}

/// A dynamic object (monster, item, decoration) or start spot, standing at `position` (feet).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thing {
    pub kind: ThingKind,
    pub position: DVec3,
    pub angle: f64,
    pub radius: f64,
    pub height: f64,
    pub doom_type: u16,
}

/// A mesh prop placed in the level: which LOD chain, where, how big, which way.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prop {
    pub mesh: u32,
    pub origin: DVec3,
    pub scale: f64,
    /// Degrees about +Z.
    pub yaw: f64,
    /// The clusters of the open leaves its box touches, `Level::prop_clusters[first..first +
    /// count]`; a prop is drawn only when one of them is in the camera's PVS. Count 0: no
    /// clusters known (a prop entirely in solid, or a level without clusters): never PVS-culled.
    pub first_cluster: u32,
    pub cluster_count: u32,
}

impl Prop {
    /// A prop at `origin`, not yet placed in clusters.
    #[must_use]
    pub fn new(mesh: u32, origin: DVec3, scale: f64, yaw: f64) -> Self {
        Self { mesh, origin, scale, yaw, first_cluster: 0, cluster_count: 0 }
    }

    /// Its box in the world: the chain's box scaled and turned by the yaw (conservative: the
    /// box of the turned box's corners).
    #[must_use]
    pub fn world_box(&self, chain: &crate::lod::LodChain) -> crate::geom::Aabb {
        let (lo, hi) = crate::lod::bounds(&chain.positions);
        let (sin, cos) = self.yaw.to_radians().sin_cos();
        let mut b = crate::geom::Aabb { min: DVec3::splat(f64::INFINITY), max: DVec3::splat(f64::NEG_INFINITY) };
        for k in 0..8 {
            let c = glam::Vec3::new(
                if k & 1 == 0 { lo.x } else { hi.x },
                if k & 2 == 0 { lo.y } else { hi.y },
                if k & 4 == 0 { lo.z } else { hi.z },
            );
            let q = c.as_dvec3() * self.scale;
            let w = self.origin + DVec3::new(q.x * cos - q.y * sin, q.x * sin + q.y * cos, q.z);
            b.min = b.min.min(w);
            b.max = b.max.max(w);
        }
        b
    }
}

/// Where the player starts: the eye position and the yaw in degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlayerStart {
    pub eye: DVec3,
    pub yaw: f64,
}

/// Statistics of the build that stay true for the compiled file (no times: the file is
/// deterministic). The tree is the node builder's: the 2D tree of a 2D map (its leaves are the
/// subsectors), the brush BSP of a brush map.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct BuildStats {
    pub source: String,
    pub segs: u64,
    pub splits: u64,
    pub tree_nodes: u64,
    pub tree_leaves: u64,
    pub minisegs: u64,
    pub depth_max: u64,
    pub depth_avg: f64,
    pub tjunctions_fixed: u64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Level {
    pub name: String,
    pub family: Family,
    pub vertices: Vec<DVec3>,
    pub planes: Vec<Plane>,
    pub nodes: Vec<Node>,
    pub leaves: Vec<Leaf>,
    pub faces: Vec<Face>,
    pub face_vertices: Vec<u32>,
    pub portals: Vec<Portal>,
    pub portal_vertices: Vec<u32>,
    pub leaf_portals: Vec<u32>,
    pub materials: Vec<Material>,
    pub things: Vec<Thing>,
    /// Mesh props (never in the BSP: drawn through the depth buffer) and their LOD chains.
    pub props: Vec<Prop>,
    /// The props' cluster lists (see [`Prop::first_cluster`]).
    pub prop_clusters: Vec<u32>,
    pub meshes: Vec<crate::lod::LodChain>,
    pub player_start: PlayerStart,
    pub root: ChildRef,
    pub bounds: Aabb,
    pub build: BuildStats,
    pub brushes: Vec<Brush>,
    pub brush_planes: Vec<Plane>,
    pub leaf_brushes: Vec<u32>,
    /// The potentially-visible set over clusters (`None`: not computed, everything visible).
    pub pvs: Option<pvs::Pvs>,
    /// Textures, palette and per-face texinfo (`None`: drawn in flat material colours).
    pub surfaces: Option<surfaces::Surfaces>,
    /// Baked light per face (`None`: not lit by the light stage).
    pub lightmaps: Option<lightmap::Lightmaps>,
    /// Light in the open, for props, patches and terrain (`None`: they are lit by a fixed
    /// directional light).
    pub light_grid: Option<lightgrid::LightGrid>,
    /// The source's entities (see [`entities`]), in the source's order.
    pub entities: Vec<entities::Entity>,
    /// Brush models (see [`Model`]), in entity order.
    pub models: Vec<Model>,
    /// A BSP's clip hulls, when the level was read from one (what it collides with: such a
    /// level has no brushes). Not kept in a `.lvl` file, which holds the brushes instead.
    pub clip_hulls: Option<hulls::ClipHulls>,
}

impl Level {
    /// A level with nothing in it but its name, family and the shared solid leaf's absence
    /// (the loader and the compiler fill the arrays).
    #[must_use]
    pub fn empty(name: String, family: Family) -> Self {
        Level {
            name,
            family,
            vertices: Vec::new(),
            planes: Vec::new(),
            nodes: Vec::new(),
            leaves: Vec::new(),
            faces: Vec::new(),
            face_vertices: Vec::new(),
            portals: Vec::new(),
            portal_vertices: Vec::new(),
            leaf_portals: Vec::new(),
            materials: Vec::new(),
            things: Vec::new(),
            props: Vec::new(),
            prop_clusters: Vec::new(),
            meshes: Vec::new(),
            player_start: PlayerStart { eye: DVec3::ZERO, yaw: 0.0 },
            root: ChildRef::SOLID,
            bounds: Aabb::EMPTY,
            build: BuildStats::default(),
            brushes: Vec::new(),
            brush_planes: Vec::new(),
            leaf_brushes: Vec::new(),
            pvs: None,
            surfaces: None,
            lightmaps: None,
            light_grid: None,
            entities: Vec::new(),
            models: Vec::new(),
            clip_hulls: None,
        }
    }

    /// How many faces belong to the world's tree (the rest are the models').
    #[must_use]
    pub fn world_faces(&self) -> usize {
        self.models.first().map_or(self.faces.len(), |m| m.first_face as usize)
    }

    /// How many collision brushes belong to the world's tree (the rest are the models').
    #[must_use]
    pub fn world_brushes(&self) -> usize {
        self.models.first().map_or(self.brushes.len(), |m| m.first_brush as usize)
    }

    /// The vertices of a face.
    pub fn face_points(&self, f: &Face) -> impl ExactSizeIterator<Item = DVec3> + '_ {
        let r = f.first_vertex as usize..(f.first_vertex + f.vertex_count) as usize;
        self.face_vertices[r].iter().map(|&v| self.vertices[v as usize])
    }

    pub fn portal_points(&self, p: &Portal) -> impl ExactSizeIterator<Item = DVec3> + '_ {
        let r = p.first_vertex as usize..(p.first_vertex + p.vertex_count) as usize;
        self.portal_vertices[r].iter().map(|&v| self.vertices[v as usize])
    }

    #[must_use]
    pub fn leaf_faces(&self, leaf: u32) -> &[Face] {
        let l = &self.leaves[leaf as usize];
        &self.faces[l.first_face as usize..(l.first_face + l.face_count) as usize]
    }

    #[must_use]
    pub fn leaf_brush_ids(&self, leaf: u32) -> &[u32] {
        let l = &self.leaves[leaf as usize];
        &self.leaf_brushes[l.first_brush as usize..(l.first_brush + l.brush_count) as usize]
    }

    #[must_use]
    pub fn brush_plane_list(&self, b: &Brush) -> &[Plane] {
        &self.brush_planes[b.first_plane as usize..(b.first_plane + b.plane_count) as usize]
    }

    #[must_use]
    pub fn leaf_portal_ids(&self, leaf: u32) -> &[u32] {
        let l = &self.leaves[leaf as usize];
        &self.leaf_portals[l.first_portal as usize..(l.first_portal + l.portal_count) as usize]
    }

    /// Depth of every leaf occurrence in the tree: (max, average).
    #[must_use]
    pub fn depth(&self) -> (usize, f64) {
        let mut stack = vec![(self.root, 0usize)];
        let (mut max, mut sum, mut count) = (0usize, 0usize, 0usize);
        while let Some((c, d)) = stack.pop() {
            if c.is_leaf() {
                if self.leaves[c.index() as usize].contents.is_open() {
                    max = max.max(d);
                    sum += d;
                    count += 1;
                }
            } else {
                for ch in self.nodes[c.index() as usize].children {
                    stack.push((ch, d + 1));
                }
            }
        }
        (max, if count == 0 { 0.0 } else { sum as f64 / count as f64 })
    }

    /// Give every prop the clusters of the open leaves its box touches (the compiler does this
    /// once the tree and its clusters exist).
    pub fn assign_prop_clusters(&mut self) {
        self.prop_clusters.clear();
        for pi in 0..self.props.len() {
            let b = self.props[pi].world_box(&self.meshes[self.props[pi].mesh as usize]);
            let mut cl: Vec<u32> = self
                .box_leaves(&b)
                .into_iter()
                .map(|l| self.leaves[l as usize].cluster)
                .filter(|&c| c != u32::MAX)
                .collect();
            cl.sort_unstable();
            cl.dedup();
            let p = &mut self.props[pi];
            p.first_cluster = self.prop_clusters.len() as u32;
            p.cluster_count = cl.len() as u32;
            self.prop_clusters.extend(cl);
        }
    }

    /// Whether cluster `to` may be visible from cluster `from` (true without a PVS).
    #[must_use]
    pub fn cluster_visible(&self, from: u32, to: u32) -> bool {
        match &self.pvs {
            None => true,
            Some(p) => p.row(from).contains(to as usize),
        }
    }

    /// Number of visibility clusters.
    #[must_use]
    pub fn cluster_count(&self) -> usize {
        pvs::cluster_count(self)
    }

    /// Number of empty (open) leaves.
    #[must_use]
    pub fn open_leaves(&self) -> usize {
        self.leaves.iter().filter(|l| l.contents.is_open()).count()
    }

    /// Check every invariant of the module docs; loading calls this.
    pub fn validate(&self) -> Result<(), io::LoadError> {
        validate::validate(self)
    }
}
