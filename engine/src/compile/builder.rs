//! The level under construction: every stage appends to its arrays, and it deduplicates planes,
//! vertices and materials as they arrive, so stages share them exactly.

use std::collections::HashMap;
use std::path::Path;

use glam::{DVec2, DVec3};

use super::CompileError;
use crate::geom::{Aabb, Plane};
use crate::level::{
    BuildStats, ChildRef, Face, FaceKind, Family, Leaf, Level, Material, MaterialFlags, Node, PlayerStart, Portal,
    Thing,
};
use crate::materials::{colour_for_name, is_liquid_name, is_sky_name};

/// Accumulates a level's arrays while stages run, deduplicating planes, vertices and materials.
pub struct LevelBuilder {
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
    pub props: Vec<crate::level::Prop>,
    pub meshes: Vec<crate::lod::LodChain>,
    pub player_start: PlayerStart,
    pub root: ChildRef,
    pub build: BuildStats,
    pub brushes: Vec<crate::level::Brush>,
    pub brush_planes: Vec<Plane>,
    pub leaf_brushes: Vec<u32>,
    pub(crate) pending_portals: Vec<(u32, u32, u32, Vec<u32>)>,
    /// Textures and per-face texinfo, when the source has textures (kept in face order).
    pub surfaces: Option<crate::level::surfaces::Surfaces>,
    /// The source's entities, as the level keeps them.
    pub entities: Vec<crate::level::entities::Entity>,
    /// Brush models, their faces and brushes appended after the world's.
    pub models: Vec<crate::level::Model>,
    plane_ids: HashMap<[u64; 4], u32>,
    vertex_ids: HashMap<(u32, u64), u32>,
    vertex_grid: HashMap<(i64, i64, i64), Vec<u32>>,
    material_ids: HashMap<String, u32>,
    colour_overrides: HashMap<String, [u8; 3]>,
}

impl LevelBuilder {
    #[must_use]
    pub fn new(name: String, family: Family) -> Self {
        let solid = Leaf::solid();
        Self {
            name,
            family,
            vertices: Vec::new(),
            planes: Vec::new(),
            nodes: Vec::new(),
            leaves: vec![solid],
            faces: Vec::new(),
            face_vertices: Vec::new(),
            portals: Vec::new(),
            portal_vertices: Vec::new(),
            leaf_portals: Vec::new(),
            materials: Vec::new(),
            things: Vec::new(),
            props: Vec::new(),
            meshes: Vec::new(),
            player_start: PlayerStart { eye: DVec3::ZERO, yaw: 0.0 },
            root: ChildRef::SOLID,
            build: BuildStats::default(),
            brushes: Vec::new(),
            brush_planes: Vec::new(),
            leaf_brushes: Vec::new(),
            pending_portals: Vec::new(),
            surfaces: None,
            entities: Vec::new(),
            models: Vec::new(),
            plane_ids: HashMap::new(),
            vertex_ids: HashMap::new(),
            vertex_grid: HashMap::new(),
            material_ids: HashMap::new(),
            colour_overrides: HashMap::new(),
        }
    }

    pub fn set_material_colour(&mut self, name: &str, colour: [u8; 3]) {
        self.colour_overrides.insert(name.to_ascii_uppercase(), colour);
    }

    /// The index of a plane, adding it if new (exact match).
    pub fn plane(&mut self, p: Plane) -> u32 {
        // Normalise -0.0 so equal planes hash equally.
        let z = |v: f64| if v == 0.0 { 0.0f64 } else { v };
        let key = [z(p.normal.x).to_bits(), z(p.normal.y).to_bits(), z(p.normal.z).to_bits(), z(p.dist).to_bits()];
        if let Some(&i) = self.plane_ids.get(&key) {
            return i;
        }
        let i = self.planes.len() as u32;
        self.planes.push(Plane::new(DVec3::new(z(p.normal.x), z(p.normal.y), z(p.normal.z)), z(p.dist)));
        self.plane_ids.insert(key, i);
        i
    }

    /// The 3D vertex above 2D vertex `v` (at `p`) at height `z`, shared exactly between faces.
    pub fn vertex_at(&mut self, v: u32, p: DVec2, z: f64) -> u32 {
        let key = (v, z.to_bits());
        if let Some(&i) = self.vertex_ids.get(&key) {
            return i;
        }
        let i = self.vertices.len() as u32;
        self.vertices.push(DVec3::new(p.x, p.y, z));
        self.vertex_ids.insert(key, i);
        i
    }

    /// A vertex at `p`, shared with any earlier one within the epsilon.
    pub fn vertex3(&mut self, p: DVec3) -> u32 {
        let key = |q: DVec3| ((q.x * 8.0).floor() as i64, (q.y * 8.0).floor() as i64, (q.z * 8.0).floor() as i64);
        let (lo, hi) =
            (key(p - DVec3::splat(crate::geom::PLANE_EPSILON)), key(p + DVec3::splat(crate::geom::PLANE_EPSILON)));
        for x in lo.0..=hi.0 {
            for y in lo.1..=hi.1 {
                for z in lo.2..=hi.2 {
                    if let Some(list) = self.vertex_grid.get(&(x, y, z)) {
                        for &v in list {
                            if self.vertices[v as usize].distance(p) <= crate::geom::PLANE_EPSILON {
                                return v;
                            }
                        }
                    }
                }
            }
        }
        let i = self.vertices.len() as u32;
        self.vertices.push(p);
        self.vertex_grid.entry(key(p)).or_default().push(i);
        i
    }

    pub fn material(&mut self, name: &str) -> u32 {
        let key = name.to_ascii_uppercase();
        if let Some(&i) = self.material_ids.get(&key) {
            return i;
        }
        let mut flags = 0;
        if is_sky_name(&key) {
            flags |= MaterialFlags::SKY;
        }
        if is_liquid_name(&key) {
            flags |= MaterialFlags::LIQUID;
        }
        let colour = self.colour_overrides.get(&key).copied().unwrap_or_else(|| {
            if flags & MaterialFlags::SKY != 0 {
                crate::materials::SKY_COLOUR
            } else {
                colour_for_name(&key)
            }
        });
        let i = self.materials.len() as u32;
        self.materials.push(Material { name: key.clone(), colour, flags: MaterialFlags(flags) });
        self.material_ids.insert(key, i);
        i
    }

    pub fn push_face(&mut self, plane: u32, verts: &[u32], material: u32, light: u8, kind: FaceKind, leaf: u32) {
        let first = self.face_vertices.len() as u32;
        self.face_vertices.extend_from_slice(verts);
        self.faces.push(Face {
            plane,
            first_vertex: first,
            vertex_count: verts.len() as u32,
            material,
            light,
            kind,
            leaf,
        });
    }

    /// The finished level. Open leaves without a cluster get one each.
    #[must_use]
    pub fn finish(mut self) -> Level {
        if self.leaves.iter().all(|l| l.cluster == u32::MAX) {
            let mut next = 0;
            for l in &mut self.leaves {
                if l.contents.is_open() {
                    l.cluster = next;
                    next += 1;
                }
            }
        }
        let mut bounds = Aabb::EMPTY;
        for l in &self.leaves[1..] {
            bounds = bounds.union(&l.bounds);
        }
        Level {
            name: self.name,
            family: self.family,
            vertices: self.vertices,
            planes: self.planes,
            nodes: self.nodes,
            leaves: self.leaves,
            faces: self.faces,
            face_vertices: self.face_vertices,
            portals: self.portals,
            portal_vertices: self.portal_vertices,
            leaf_portals: self.leaf_portals,
            materials: self.materials,
            things: self.things,
            props: self.props,
            prop_clusters: Vec::new(),
            meshes: self.meshes,
            player_start: self.player_start,
            root: self.root,
            bounds,
            build: self.build,
            brushes: self.brushes,
            brush_planes: self.brush_planes,
            leaf_brushes: self.leaf_brushes,
            pvs: None,
            surfaces: self.surfaces,
            lightmaps: None,
            light_grid: None,
            entities: self.entities,
            models: self.models,
            clip_hulls: None,
        }
    }

    /// Finish the level and check it as loading would: a failure here is a compiler bug, said so.
    pub fn finish_checked(self, file: &Path) -> Result<Level, CompileError> {
        let level = self.finish();
        level.validate().map_err(|e| CompileError::Internal {
            file: file.to_path_buf(),
            message: format!("the compiled level is inconsistent: {e}"),
        })?;
        Ok(level)
    }
}

/// List each portal under both its leaves, in portal order: every leaf's `first_portal` and
/// `portal_count` range into `leaf_portals`, which this fills (the three places that make
/// portals — 2D extrusion, the 3D emit, a BSP's tree — share it).
pub(crate) fn list_leaf_portals(portals: &[Portal], leaves: &mut [Leaf], leaf_portals: &mut Vec<u32>) {
    let mut per_leaf: Vec<Vec<u32>> = vec![Vec::new(); leaves.len()];
    for (id, p) in portals.iter().enumerate() {
        for l in p.leaves {
            per_leaf[l as usize].push(id as u32);
        }
    }
    for (l, list) in leaves.iter_mut().zip(per_leaf) {
        l.first_portal = leaf_portals.len() as u32;
        l.portal_count = list.len() as u32;
        leaf_portals.extend(list);
    }
}
