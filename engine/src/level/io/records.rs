//! One record type per list section: each knows its tag, its size in the file, and how it is
//! written and read, so the writer, the reader and `docs/level-format.md` (held to
//! [`RECORD_SIZES`] by a test) cannot drift apart.

use glam::DVec3;

use super::bytes::{Reader, Writer};
use super::LoadError;
use crate::geom::Plane;
use crate::level::{
    Brush, ChildRef, Contents, Face, FaceKind, Leaf, Material, MaterialFlags, Node, Portal, Thing, ThingKind,
};

/// A fixed-layout record of a list section (a `u32` count, then the records).
pub(crate) trait Record: Sized {
    /// Bytes one record takes (for records with a string: the least it can take).
    const SIZE: usize;
    fn write(&self, o: &mut Writer);
    /// Read record `index` of the section.
    fn read(r: &mut Reader<'_>, index: usize) -> Result<Self, LoadError>;
}

/// Every list section's tag and record size, as `docs/level-format.md` states them.
pub const RECORD_SIZES: [(&str, usize); 13] = [
    ("VERT", <DVec3 as Record>::SIZE),
    ("PLAN", <Plane as Record>::SIZE),
    ("NODE", <Node as Record>::SIZE),
    ("LEAF", <Leaf as Record>::SIZE),
    ("FACE", <Face as Record>::SIZE),
    ("FVTX", <u32 as Record>::SIZE),
    ("PVTX", <u32 as Record>::SIZE),
    ("LPRT", <u32 as Record>::SIZE),
    ("PORT", <Portal as Record>::SIZE),
    ("MATS", <Material as Record>::SIZE),
    ("THNG", <Thing as Record>::SIZE),
    ("BRSH", <Brush as Record>::SIZE),
    ("BPLN", <Plane as Record>::SIZE),
];

/// Write a list section: the count, then every record.
pub(crate) fn write_list<T: Record>(o: &mut Writer, items: &[T]) {
    o.u32(items.len() as u32);
    for it in items {
        it.write(o);
    }
}

/// Read a list section written by [`write_list`].
pub(crate) fn read_list<T: Record>(r: &mut Reader<'_>) -> Result<Vec<T>, LoadError> {
    let n = r.count(T::SIZE)?;
    (0..n).map(|i| T::read(r, i)).collect()
}

impl Record for u32 {
    const SIZE: usize = 4;
    fn write(&self, o: &mut Writer) {
        o.u32(*self);
    }
    fn read(r: &mut Reader<'_>, _: usize) -> Result<Self, LoadError> {
        r.u32()
    }
}

impl Record for DVec3 {
    const SIZE: usize = 24;
    fn write(&self, o: &mut Writer) {
        o.vec3(*self);
    }
    fn read(r: &mut Reader<'_>, _: usize) -> Result<Self, LoadError> {
        r.vec3()
    }
}

impl Record for Plane {
    const SIZE: usize = 32;
    fn write(&self, o: &mut Writer) {
        o.vec3(self.normal);
        o.f64(self.dist);
    }
    fn read(r: &mut Reader<'_>, _: usize) -> Result<Self, LoadError> {
        Ok(Plane::new(r.vec3()?, r.f64()?))
    }
}

impl Record for Node {
    const SIZE: usize = 60;
    fn write(&self, o: &mut Writer) {
        o.u32(self.plane);
        o.u32(self.children[0].0);
        o.u32(self.children[1].0);
        o.aabb(&self.bounds);
    }
    fn read(r: &mut Reader<'_>, _: usize) -> Result<Self, LoadError> {
        Ok(Node { plane: r.u32()?, children: [ChildRef(r.u32()?), ChildRef(r.u32()?)], bounds: r.aabb()? })
    }
}

fn contents(v: u8, what: &'static str, index: usize) -> Result<Contents, LoadError> {
    Contents::from_u8(v).ok_or_else(|| LoadError::BadValue { what, index, reason: format!("unknown contents {v}") })
}

/// A leaf's brush range is not here: it is in `LBRS` (see [`LeafBrushes`]).
impl Record for Leaf {
    const SIZE: usize = 73;
    fn write(&self, o: &mut Writer) {
        o.u8(self.contents as u8);
        o.u32(self.first_face);
        o.u32(self.face_count);
        o.u32(self.first_portal);
        o.u32(self.portal_count);
        o.u32(self.sector);
        o.u32(self.cluster);
        o.aabb(&self.bounds);
    }
    fn read(r: &mut Reader<'_>, index: usize) -> Result<Self, LoadError> {
        let contents = contents(r.u8()?, "leaf", index)?;
        Ok(Leaf {
            contents,
            first_face: r.u32()?,
            face_count: r.u32()?,
            first_portal: r.u32()?,
            portal_count: r.u32()?,
            sector: r.u32()?,
            cluster: r.u32()?,
            bounds: r.aabb()?,
            first_brush: 0,
            brush_count: 0,
        })
    }
}

impl Record for Face {
    const SIZE: usize = 22;
    fn write(&self, o: &mut Writer) {
        o.u32(self.plane);
        o.u32(self.first_vertex);
        o.u32(self.vertex_count);
        o.u32(self.material);
        o.u8(self.light);
        o.u8(self.kind as u8);
        o.u32(self.leaf);
    }
    fn read(r: &mut Reader<'_>, index: usize) -> Result<Self, LoadError> {
        let plane = r.u32()?;
        let first_vertex = r.u32()?;
        let vertex_count = r.u32()?;
        let material = r.u32()?;
        let light = r.u8()?;
        let k = r.u8()?;
        let kind = FaceKind::from_u8(k).ok_or_else(|| LoadError::BadValue {
            what: "face",
            index,
            reason: format!("unknown kind {k}"),
        })?;
        Ok(Face { plane, first_vertex, vertex_count, material, light, kind, leaf: r.u32()? })
    }
}

impl Record for Portal {
    const SIZE: usize = 20;
    fn write(&self, o: &mut Writer) {
        o.u32(self.leaves[0]);
        o.u32(self.leaves[1]);
        o.u32(self.plane);
        o.u32(self.first_vertex);
        o.u32(self.vertex_count);
    }
    fn read(r: &mut Reader<'_>, _: usize) -> Result<Self, LoadError> {
        Ok(Portal { leaves: [r.u32()?, r.u32()?], plane: r.u32()?, first_vertex: r.u32()?, vertex_count: r.u32()? })
    }
}

impl Record for Material {
    /// An empty name (2) + colour (3) + flags (1).
    const SIZE: usize = 6;
    fn write(&self, o: &mut Writer) {
        o.str(&self.name);
        o.bytes(&self.colour);
        o.u8(self.flags.0);
    }
    fn read(r: &mut Reader<'_>, _: usize) -> Result<Self, LoadError> {
        let name = r.str()?;
        let c = r.take(3)?;
        Ok(Material { name, colour: [c[0], c[1], c[2]], flags: MaterialFlags(r.u8()?) })
    }
}

impl Record for Thing {
    const SIZE: usize = 51;
    fn write(&self, o: &mut Writer) {
        o.u8(self.kind as u8);
        o.vec3(self.position);
        o.f64(self.angle);
        o.f64(self.radius);
        o.f64(self.height);
        o.u16(self.doom_type);
    }
    fn read(r: &mut Reader<'_>, index: usize) -> Result<Self, LoadError> {
        let k = r.u8()?;
        let kind = ThingKind::from_u8(k).ok_or_else(|| LoadError::BadValue {
            what: "thing",
            index,
            reason: format!("unknown kind {k}"),
        })?;
        Ok(Thing {
            kind,
            position: r.vec3()?,
            angle: r.f64()?,
            radius: r.f64()?,
            height: r.f64()?,
            doom_type: r.u16()?,
        })
    }
}

impl Record for Brush {
    const SIZE: usize = 57;
    fn write(&self, o: &mut Writer) {
        o.u32(self.first_plane);
        o.u32(self.plane_count);
        o.u8(self.contents as u8);
        o.aabb(&self.bounds);
    }
    fn read(r: &mut Reader<'_>, index: usize) -> Result<Self, LoadError> {
        let first_plane = r.u32()?;
        let plane_count = r.u32()?;
        let contents = contents(r.u8()?, "brush", index)?;
        Ok(Brush { first_plane, plane_count, contents, bounds: r.aabb()? })
    }
}

/// `LBRS`: each leaf's range of collision brushes (one record per leaf), then the brush list.
pub(crate) struct LeafBrushes;

impl LeafBrushes {
    /// Bytes of one leaf's range.
    pub const SIZE: usize = 8;

    pub fn write(o: &mut Writer, leaves: &[Leaf], list: &[u32]) {
        o.u32(leaves.len() as u32);
        for l in leaves {
            o.u32(l.first_brush);
            o.u32(l.brush_count);
        }
        for &b in list {
            o.u32(b);
        }
    }

    /// Fill the leaves' ranges and return the list.
    pub fn read(r: &mut Reader<'_>, leaves: &mut [Leaf]) -> Result<Vec<u32>, LoadError> {
        let n = r.count(Self::SIZE)?;
        if n != leaves.len() {
            return Err(LoadError::BadCount { section: "LBRS".into(), count: n as u64, length: leaves.len() as u64 });
        }
        for l in leaves.iter_mut() {
            l.first_brush = r.u32()?;
            l.brush_count = r.u32()?;
        }
        if r.remaining() % 4 != 0 {
            return Err(LoadError::BadCount { section: "LBRS".into(), count: r.remaining() as u64, length: 4 });
        }
        (0..r.remaining() / 4).map(|_| r.u32()).collect()
    }
}
