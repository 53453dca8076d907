//! The loader's checks: every invariant documented on [`Level`] (indices in range, the tree
//! acyclic and in pre-order, faces and portals where they belong, props and the PVS sound). A
//! compiled level is checked the same way before it is written, so a compiler bug never
//! reaches a file.

use super::io::LoadError;
use super::{ChildRef, Contents, Face, Level};

fn check(what: &'static str, index: usize, field: &'static str, value: u64, limit: u64) -> Result<(), LoadError> {
    if value >= limit {
        return Err(LoadError::BadIndex { what, index, field, value, limit });
    }
    Ok(())
}

fn check_range(
    what: &'static str,
    index: usize,
    field: &'static str,
    first: u32,
    count: u32,
    len: usize,
) -> Result<(), LoadError> {
    let end = u64::from(first) + u64::from(count);
    if end > len as u64 {
        return Err(LoadError::BadIndex { what, index, field, value: end, limit: len as u64 + 1 });
    }
    Ok(())
}

/// Check every invariant documented on [`Level`].
pub(crate) fn validate(level: &Level) -> Result<(), LoadError> {
    if let Some(grid) = &level.light_grid {
        grid.check().map_err(|reason| LoadError::BadValue { what: "light grid", index: 0, reason })?;
    }
    if let Some(lm) = &level.lightmaps {
        validate_lightmaps(lm, level.faces.len())?;
    }
    if let Some(surf) = &level.surfaces {
        validate_surfaces(surf, level.faces.len(), level.things.len())?;
    }
    // Props: every index in range, every level a whole number of triangles, sane sizes.
    for (mi, m) in level.meshes.iter().enumerate() {
        if m.levels.is_empty() {
            return Err(LoadError::BadValue { what: "mesh", index: mi, reason: "has no levels".into() });
        }
        if m.normals.len() != m.positions.len()
            || m.positions.iter().any(|p| !p.is_finite())
            || m.normals.iter().any(|n| !(n.is_finite() && n.length() <= 1.001))
        {
            return Err(LoadError::BadValue {
                what: "mesh",
                index: mi,
                reason: "positions or normals missing or not finite".into(),
            });
        }
        for (k, l) in m.levels.iter().enumerate() {
            if l.indices.len() % 3 != 0 || !(l.deviation.is_finite() && l.deviation >= 0.0) {
                return Err(LoadError::BadValue {
                    what: "mesh level",
                    index: k,
                    reason: format!("mesh {mi}: bad triangle list or deviation"),
                });
            }
            for &i in &l.indices {
                check("mesh level", k, "vertex", u64::from(i), m.positions.len() as u64)?;
            }
        }
    }
    let clusters = level.cluster_count() as u64;
    for (i, &c) in level.prop_clusters.iter().enumerate() {
        check("prop cluster", i, "cluster", u64::from(c), clusters)?;
    }
    for (pi, p) in level.props.iter().enumerate() {
        check("prop", pi, "mesh", u64::from(p.mesh), level.meshes.len() as u64)?;
        check_range("prop", pi, "clusters", p.first_cluster, p.cluster_count, level.prop_clusters.len())?;
        if !(p.scale > 0.0 && p.scale < 1e4) {
            return Err(LoadError::BadValue {
                what: "prop",
                index: pi,
                reason: format!("scale {} out of range", p.scale),
            });
        }
    }
    let nv = level.vertices.len() as u64;
    let np = level.planes.len() as u64;
    let nn = level.nodes.len() as u64;
    let nl = level.leaves.len() as u64;
    let nf = level.faces.len();
    let bad = |what, index, reason: &str| Err(LoadError::BadValue { what, index, reason: reason.to_string() });

    for (i, p) in level.planes.iter().enumerate() {
        if (p.normal.length() - 1.0).abs() > 1e-6 {
            return bad("plane", i, "normal is not unit length");
        }
    }
    if level.leaves.first().is_none_or(|l| l.contents != Contents::Solid || l.face_count != 0 || l.portal_count != 0) {
        return bad("leaf", 0, "leaf 0 must be the shared solid leaf, without faces or portals");
    }
    let check_child = |what, index: usize, c: ChildRef, parent: Option<u64>| -> Result<(), LoadError> {
        if c.is_leaf() {
            check(what, index, "leaf child", u64::from(c.index()), nl)
        } else {
            check(what, index, "node child", u64::from(c.index()), nn)?;
            if let Some(p) = parent {
                if u64::from(c.index()) <= p {
                    return Err(LoadError::BadValue {
                        what,
                        index,
                        reason: format!(
                            "child node {} does not follow its parent (nodes must be in pre-order)",
                            c.index()
                        ),
                    });
                }
            }
            Ok(())
        }
    };
    if nn == 0 && !level.root.is_leaf() {
        return bad("root", 0, "root names a node but there are none");
    }
    check_child("root", 0, level.root, None)?;
    if !level.root.is_leaf() && level.root.index() != 0 {
        return bad("root", 0, "the root node must be node 0");
    }
    for (i, n) in level.nodes.iter().enumerate() {
        check("node", i, "plane", u64::from(n.plane), np)?;
        for c in n.children {
            check_child("node", i, c, Some(i as u64))?;
        }
    }
    for (i, l) in level.leaves.iter().enumerate() {
        if !l.contents.is_open() && l.contents != Contents::Sky && (l.face_count != 0 || l.portal_count != 0) {
            return bad("leaf", i, "a solid leaf has faces or portals");
        }
        check_range("leaf", i, "faces", l.first_face, l.face_count, nf)?;
        check_range("leaf", i, "portals", l.first_portal, l.portal_count, level.leaf_portals.len())?;
        for f in &level.faces[l.first_face as usize..(l.first_face + l.face_count) as usize] {
            if f.leaf as usize != i {
                return bad("leaf", i, "lists a face that belongs to another leaf");
            }
        }
    }
    // Models: their faces are the tail of the face list and their brushes the tail of the brush
    // list, in order, each model's contiguous.
    let world_faces = level.world_faces();
    let world_brushes = level.world_brushes();
    let (mut next_face, mut next_brush) = (world_faces, world_brushes);
    for (i, m) in level.models.iter().enumerate() {
        check("model", i, "entity", u64::from(m.entity), level.entities.len() as u64)?;
        if m.first_face as usize != next_face || m.first_brush as usize != next_brush {
            return bad("model", i, "its faces or brushes do not follow the previous model's");
        }
        check_range("model", i, "faces", m.first_face, m.face_count, nf)?;
        check_range("model", i, "brushes", m.first_brush, m.brush_count, level.brushes.len())?;
        if !(m.origin.is_finite() && (m.bounds.is_empty() || m.bounds.min.is_finite() && m.bounds.max.is_finite())) {
            return bad("model", i, "has a non-finite origin or bounds");
        }
        next_face += m.face_count as usize;
        next_brush += m.brush_count as usize;
    }
    if next_face != level.faces.len() || next_brush != level.brushes.len() {
        return bad("model", level.models.len(), "faces or brushes past the last model belong to nothing");
    }
    for (i, f) in level.faces.iter().enumerate() {
        check("face", i, "plane", u64::from(f.plane), np)?;
        check("face", i, "material", u64::from(f.material), level.materials.len() as u64)?;
        if i >= world_faces {
            if f.leaf != Face::MODEL_LEAF {
                return bad("face", i, "is a model's but names a leaf of the world");
            }
            if f.vertex_count < 3 {
                return bad("face", i, "has fewer than 3 vertices");
            }
            check_range("face", i, "vertices", f.first_vertex, f.vertex_count, level.face_vertices.len())?;
            continue;
        }
        check("face", i, "leaf", u64::from(f.leaf), nl)?;
        if f.leaf == 0
            || !level.leaves[f.leaf as usize].contents.is_open()
                && level.leaves[f.leaf as usize].contents != Contents::Sky
        {
            return bad("face", i, "belongs to a solid leaf");
        }
        let l = &level.leaves[f.leaf as usize];
        if (i as u32) < l.first_face || (i as u32) >= l.first_face + l.face_count {
            return bad("face", i, "is not in its leaf's face range");
        }
        if f.vertex_count < 3 {
            return bad("face", i, "has fewer than 3 vertices");
        }
        check_range("face", i, "vertices", f.first_vertex, f.vertex_count, level.face_vertices.len())?;
    }
    for (i, &v) in level.face_vertices.iter().enumerate() {
        check("face vertex", i, "vertex", u64::from(v), nv)?;
    }
    for (i, &v) in level.portal_vertices.iter().enumerate() {
        check("portal vertex", i, "vertex", u64::from(v), nv)?;
    }
    for (i, p) in level.portals.iter().enumerate() {
        check("portal", i, "plane", u64::from(p.plane), np)?;
        for l in p.leaves {
            check("portal", i, "leaf", u64::from(l), nl)?;
            if !level.leaves[l as usize].contents.is_open() {
                return bad("portal", i, "opens into a solid leaf");
            }
            if !level.leaf_portal_ids(l).contains(&(i as u32)) {
                return bad("portal", i, "is not listed by one of its leaves");
            }
        }
        if p.leaves[0] == p.leaves[1] {
            return bad("portal", i, "joins a leaf to itself");
        }
        if p.vertex_count < 3 {
            return bad("portal", i, "has fewer than 3 vertices");
        }
        check_range("portal", i, "vertices", p.first_vertex, p.vertex_count, level.portal_vertices.len())?;
    }
    for (i, &p) in level.leaf_portals.iter().enumerate() {
        check("leaf portal", i, "portal", u64::from(p), level.portals.len() as u64)?;
    }
    for (i, l) in level.leaves.iter().enumerate() {
        check_range("leaf", i, "brushes", l.first_brush, l.brush_count, level.leaf_brushes.len())?;
    }
    for (i, &b) in level.leaf_brushes.iter().enumerate() {
        check("leaf brush", i, "brush", u64::from(b), world_brushes as u64)?;
    }
    for (i, b) in level.brushes.iter().enumerate() {
        check_range("brush", i, "planes", b.first_plane, b.plane_count, level.brush_planes.len())?;
        if b.plane_count < 4 {
            return bad("brush", i, "has fewer than 4 planes");
        }
    }
    for (i, p) in level.brush_planes.iter().enumerate() {
        if (p.normal.length() - 1.0).abs() > 1e-6 {
            return bad("brush plane", i, "normal is not unit length");
        }
    }
    if let Some(pvs) = &level.pvs {
        let clusters = crate::level::pvs::cluster_count(level);
        if pvs.clusters as usize != clusters {
            return Err(LoadError::BadValue {
                what: "PVS",
                index: 0,
                reason: format!("has {} clusters, the leaves have {clusters}", pvs.clusters),
            });
        }
        pvs.check().map_err(|reason| LoadError::BadValue { what: "PVS", index: 0, reason })?;
    }
    Ok(())
}

/// Textures whole, every texinfo finite and pointing at a texture, the palette complete.
fn validate_lightmaps(lm: &super::lightmap::Lightmaps, faces: usize) -> Result<(), LoadError> {
    use super::lightmap::{FaceLightmap, MAX_LIGHTMAP_SIDE};
    let bad = |index: usize, reason: String| Err(LoadError::BadValue { what: "lightmap", index, reason });
    if lm.faces.len() != faces {
        return bad(0, format!("{} lightmaps for {faces} faces", lm.faces.len()));
    }
    for (i, f) in lm.faces.iter().enumerate() {
        if f.offset == FaceLightmap::NONE {
            continue;
        }
        if f.width < 2 || f.height < 2 || f.width > MAX_LIGHTMAP_SIDE || f.height > MAX_LIGHTMAP_SIDE {
            return bad(i, format!("{}x{} luxels (2 to {MAX_LIGHTMAP_SIDE} a side)", f.width, f.height));
        }
        if f.s.iter().chain(&f.t).any(|v| !v.is_finite()) {
            return bad(i, "texture axes are not finite".into());
        }
        let end = f.offset as usize + f.bytes();
        if end > lm.data.len() {
            return bad(i, format!("luxels end at byte {end} of {}", lm.data.len()));
        }
    }
    Ok(())
}

fn validate_surfaces(surf: &super::surfaces::Surfaces, faces: usize, things: usize) -> Result<(), LoadError> {
    use super::surfaces::{TexInfo, MAX_TEXTURES, MAX_TEXTURE_SIDE};
    let bad = |what: &'static str, index: usize, reason: String| Err(LoadError::BadValue { what, index, reason });
    if surf.palette.rgb.len() != 256 || surf.palette.colormap.len() % 256 != 0 || surf.palette.rows() > 64 {
        return bad(
            "palette",
            0,
            format!("{} colours and {} colormap bytes", surf.palette.rgb.len(), surf.palette.colormap.len()),
        );
    }
    if surf.textures.len() > MAX_TEXTURES {
        return bad("textures", 0, format!("{} textures (limit {MAX_TEXTURES})", surf.textures.len()));
    }
    for (i, t) in surf.textures.iter().enumerate() {
        if t.width == 0 || t.height == 0 || t.width > MAX_TEXTURE_SIDE || t.height > MAX_TEXTURE_SIDE {
            return bad(
                "texture",
                i,
                format!("{}: size {}x{} (each side 1 to {MAX_TEXTURE_SIDE})", t.name, t.width, t.height),
            );
        }
        if t.pixels.len() != usize::from(t.width) * usize::from(t.height) {
            return bad("texture", i, format!("{}: {} pixels for {}x{}", t.name, t.pixels.len(), t.width, t.height));
        }
    }
    if surf.texinfo.len() != faces {
        return Err(LoadError::BadCount {
            section: "TEXS".into(),
            count: surf.texinfo.len() as u64,
            length: faces as u64,
        });
    }
    let n = surf.textures.len() as u64;
    for (i, ti) in surf.texinfo.iter().enumerate() {
        if ti.texture != TexInfo::NONE {
            check("texinfo", i, "texture", u64::from(ti.texture), n)?;
        }
        if ti.s.iter().chain(&ti.t).any(|v| !(v.is_finite() && v.abs() < 1e9)) {
            return bad("texinfo", i, "texture axes not finite".into());
        }
    }
    if surf.sky != TexInfo::NONE {
        check("textures", 0, "sky", u64::from(surf.sky), n)?;
    }
    if !surf.mips.is_empty() && surf.mips.len() != surf.textures.len() {
        return Err(LoadError::BadCount { section: "TEXS".into(), count: surf.mips.len() as u64, length: n });
    }
    for (i, &m) in surf.mips.iter().enumerate() {
        if m == 0 || m > 4 || i + usize::from(m) > surf.textures.len() {
            return bad("texture", i, format!("{m} mip levels"));
        }
    }
    if !surf.anims.is_empty() && surf.anims.len() != surf.textures.len() {
        return Err(LoadError::BadCount { section: "TEXS".into(), count: surf.anims.len() as u64, length: n });
    }
    for (i, &(k, frames)) in surf.anims.iter().enumerate() {
        if frames == 0
            || k >= frames
            || i < usize::from(k)
            || i - usize::from(k) + usize::from(frames) > surf.textures.len()
        {
            return bad("texture", i, format!("animation frame {k} of {frames}"));
        }
    }
    for (i, m) in surf.masked.iter().enumerate() {
        check("masked wall", i, "sprite", u64::from(m.texinfo.texture), surf.sprites.len() as u64)?;
        let coords = m.a.iter().chain(&m.b).chain([&m.z0, &m.z1]).chain(&m.texinfo.s).chain(&m.texinfo.t);
        if m.light > 15 || coords.into_iter().any(|v| !(v.is_finite() && v.abs() < 1e9)) {
            return bad("masked wall", i, "light or coordinates out of range".into());
        }
    }
    for (i, sp) in surf.sprites.iter().enumerate() {
        let size = usize::from(sp.width) * usize::from(sp.height);
        if sp.width == 0
            || sp.height == 0
            || sp.width > MAX_TEXTURE_SIDE
            || sp.height > MAX_TEXTURE_SIDE
            || sp.pixels.len() != size
            || sp.mask.len() != size
        {
            return bad("sprite", i, format!("{}: size {}x{} or its pixels", sp.name, sp.width, sp.height));
        }
    }
    if !surf.thing_sprites.is_empty() && surf.thing_sprites.len() != things {
        return Err(LoadError::BadCount {
            section: "TEXS".into(),
            count: surf.thing_sprites.len() as u64,
            length: things as u64,
        });
    }
    for (i, ts) in surf.thing_sprites.iter().enumerate() {
        let none = ts.rotations.iter().all(|r| r.0 == TexInfo::NONE);
        if !none {
            for r in ts.rotations {
                check("thing sprite", i, "sprite", u64::from(r.0), surf.sprites.len() as u64)?;
            }
        }
    }
    Ok(())
}
