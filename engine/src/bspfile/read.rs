//! Reading a BSP's bytes into [`Bsp`], every offset, count and index checked.

use super::{
    lump, BspError, Child, ClipNode, Face, Leaf, LumpInfo, MipTex, Model, Node, Plane, TexInfo, Version, LUMP_NAMES,
};

/// A lump's bytes, read record by record.
struct Records<'a> {
    data: &'a [u8],
    pos: usize,
}

impl Records<'_> {
    fn array<const N: usize>(&mut self) -> [u8; N] {
        // Callers read whole records of a lump whose length is a multiple of the record size.
        let mut a = [0u8; N];
        a.copy_from_slice(&self.data[self.pos..self.pos + N]);
        self.pos += N;
        a
    }
    fn i16(&mut self) -> i16 {
        i16::from_le_bytes(self.array())
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes(self.array())
    }
    fn i32(&mut self) -> i32 {
        i32::from_le_bytes(self.array())
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.array())
    }
    fn f32(&mut self) -> f32 {
        f32::from_le_bytes(self.array())
    }
    fn u8x4(&mut self) -> [u8; 4] {
        self.array()
    }
    fn vec3(&mut self) -> [f32; 3] {
        [self.f32(), self.f32(), self.f32()]
    }
    fn short3(&mut self) -> [f32; 3] {
        [f32::from(self.i16()), f32::from(self.i16()), f32::from(self.i16())]
    }
}

fn finite(lump: &'static str, index: usize, v: &[f32]) -> Result<(), BspError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(BspError::BadValue { lump, index, reason: format!("holds a value that is not finite: {v:?}") })
    }
}

/// Check `value < limit` for a field of `lump`'s record `index` that indexes `target`.
fn index(
    lump: &'static str,
    index: usize,
    field: &'static str,
    value: i64,
    target: &'static str,
    limit: usize,
) -> Result<u32, BspError> {
    if value < 0 || value as u64 >= limit as u64 {
        return Err(BspError::BadIndex { lump, index, field, value, target, limit });
    }
    Ok(value as u32)
}

/// Check that `first..first + count` lies inside `target`'s `limit` records.
fn range(
    lump: &'static str,
    i: usize,
    field: &'static str,
    first: u32,
    count: u32,
    target: &'static str,
    limit: usize,
) -> Result<(), BspError> {
    let end = u64::from(first) + u64::from(count);
    if end > limit as u64 {
        return Err(BspError::BadIndex { lump, index: i, field, value: end as i64, target, limit });
    }
    Ok(())
}

/// Read and validate a whole BSP29, 2PSB or BSP2 file.
pub fn read(data: &[u8]) -> Result<super::Bsp, BspError> {
    if data.len() < 4 + 15 * 8 {
        return Err(BspError::TooShort { length: data.len() });
    }
    let magic = u32::from_le_bytes([data[0], data[1], data[2], data[3]]);
    let version = match &data[..4] {
        [29, 0, 0, 0] => Version::Bsp29,
        b"2PSB" => Version::Bsp2Rmq,
        b"BSP2" => Version::Bsp2,
        _ => return Err(BspError::BadVersion { found: magic }),
    };
    let sizes = version.record_sizes();
    let mut lumps = [LumpInfo::default(); 15];
    let mut bytes: [&[u8]; 15] = [&[]; 15];
    for (i, l) in lumps.iter_mut().enumerate() {
        let at = 4 + 8 * i;
        let offset = u32::from_le_bytes(data[at..at + 4].try_into().unwrap_or_default());
        let length = u32::from_le_bytes(data[at + 4..at + 8].try_into().unwrap_or_default());
        let end = u64::from(offset) + u64::from(length);
        if end > data.len() as u64 {
            return Err(BspError::LumpOutside { lump: LUMP_NAMES[i], offset: offset.into(), end, file: data.len() });
        }
        if sizes[i] != 0 && length as usize % sizes[i] != 0 {
            return Err(BspError::FunnyLumpSize { lump: LUMP_NAMES[i], length, record: sizes[i] });
        }
        *l = LumpInfo { offset, length };
        bytes[i] = &data[offset as usize..end as usize];
    }
    let count = |i: usize| bytes[i].len() / sizes[i];
    let rec = |i: usize| Records { data: bytes[i], pos: 0 };
    let wide = version != Version::Bsp29;
    let float_bounds = version == Version::Bsp2;

    // Counts first, so that every index can be checked as its record is read.
    let (n_planes, n_vertexes, n_nodes, n_texinfo, n_faces) =
        (count(lump::PLANES), count(lump::VERTEXES), count(lump::NODES), count(lump::TEXINFO), count(lump::FACES));
    let (n_clip, n_leafs, n_marks, n_edges, n_surfedges) = (
        count(lump::CLIPNODES),
        count(lump::LEAFS),
        count(lump::MARKSURFACES),
        count(lump::EDGES),
        count(lump::SURFEDGES),
    );
    let visibility = bytes[lump::VISIBILITY].to_vec();
    let lighting = bytes[lump::LIGHTING].to_vec();

    // Entities: text, ended by a NUL in most files.
    let ent = bytes[lump::ENTITIES];
    let ent = &ent[..ent.iter().position(|&b| b == 0).unwrap_or(ent.len())];
    let entities = String::from_utf8_lossy(ent).into_owned();

    let mut r = rec(lump::PLANES);
    let mut planes = Vec::with_capacity(n_planes);
    for i in 0..n_planes {
        let p = Plane { normal: r.vec3(), dist: r.f32(), kind: r.i32() };
        finite("plane", i, &[p.normal[0], p.normal[1], p.normal[2], p.dist])?;
        planes.push(p);
    }

    let mut r = rec(lump::VERTEXES);
    let mut vertexes = Vec::with_capacity(n_vertexes);
    for i in 0..n_vertexes {
        let v = r.vec3();
        finite("vertex", i, &v)?;
        vertexes.push(v);
    }

    let textures = read_textures(bytes[lump::TEXTURES])?;

    let child = |lump: &'static str, i: usize, v: i32| -> Result<Child, BspError> {
        let c = Child::decode(v);
        match c {
            Child::Node(n) => index(lump, i, "child node", n.into(), "nodes", n_nodes)?,
            Child::Leaf(l) => index(lump, i, "child leaf", l.into(), "leafs", n_leafs)?,
        };
        Ok(c)
    };
    let mut r = rec(lump::NODES);
    let mut nodes = Vec::with_capacity(n_nodes);
    for i in 0..n_nodes {
        let plane = index("node", i, "plane", r.i32().into(), "planes", n_planes)?;
        let raw = if wide { [r.i32(), r.i32()] } else { [i32::from(r.i16()), i32::from(r.i16())] };
        let children = [child("node", i, raw[0])?, child("node", i, raw[1])?];
        let (mins, maxs) = if float_bounds { (r.vec3(), r.vec3()) } else { (r.short3(), r.short3()) };
        finite("node", i, &[mins, maxs].concat())?;
        let (first_face, num_faces) = if wide { (r.u32(), r.u32()) } else { (r.u16().into(), r.u16().into()) };
        range("node", i, "face range end", first_face, num_faces, "faces", n_faces)?;
        nodes.push(Node { plane, children, mins, maxs, first_face, num_faces });
    }

    let mut r = rec(lump::TEXINFO);
    let mut texinfo = Vec::with_capacity(n_texinfo);
    for i in 0..n_texinfo {
        let vecs = [[r.f32(), r.f32(), r.f32(), r.f32()], [r.f32(), r.f32(), r.f32(), r.f32()]];
        finite("texinfo", i, &[vecs[0], vecs[1]].concat())?;
        let miptex = index("texinfo", i, "miptex", r.i32().into(), "textures", textures.len())?;
        texinfo.push(TexInfo { vecs, miptex, flags: r.u32() });
    }

    let mut r = rec(lump::FACES);
    let mut faces = Vec::with_capacity(n_faces);
    for i in 0..n_faces {
        let (plane, side) = if wide { (r.i32(), r.i32()) } else { (r.i16().into(), r.i16().into()) };
        let plane = index("face", i, "plane", plane.into(), "planes", n_planes)?;
        if side != 0 && side != 1 {
            return Err(BspError::BadValue {
                lump: "face",
                index: i,
                reason: format!("side {side} is neither 0 nor 1"),
            });
        }
        let first_edge = r.i32();
        let num_edges = if wide { r.i32() } else { r.i16().into() };
        if first_edge < 0 || num_edges < 3 {
            return Err(BspError::BadValue {
                lump: "face",
                index: i,
                reason: format!("edges {first_edge}+{num_edges}: a face needs at least 3 edges from a first edge ≥ 0"),
            });
        }
        range("face", i, "edge range end", first_edge as u32, num_edges as u32, "surfedges", n_surfedges)?;
        let texinfo = if wide { r.i32() } else { r.i16().into() };
        let texinfo = index("face", i, "texinfo", texinfo.into(), "texinfo", n_texinfo)?;
        let styles = r.u8x4();
        let lightofs = match r.i32() {
            -1 => None,
            o if o >= 0 && (o as usize) < lighting.len() => Some(o as u32),
            o => {
                return Err(BspError::BadIndex {
                    lump: "face",
                    index: i,
                    field: "light offset",
                    value: o.into(),
                    target: "lighting",
                    limit: lighting.len(),
                })
            }
        };
        faces.push(Face {
            plane,
            back: side == 1,
            first_edge: first_edge as u32,
            num_edges: num_edges as u32,
            texinfo,
            styles,
            lightofs,
        });
    }

    let mut r = rec(lump::CLIPNODES);
    let mut clipnodes = Vec::with_capacity(n_clip);
    for i in 0..n_clip {
        let plane = index("clipnode", i, "plane", r.i32().into(), "planes", n_planes)?;
        let mut children = [0i32; 2];
        for c in &mut children {
            // BSP29's children are 16 bits: quakespasm and FitzQuake read them unsigned, so a
            // value below the clip node count is a node and the rest are contents (how maps
            // with more than 32,767 clip nodes, such as lq_e4m4's 32,668+, still load).
            *c = if wide {
                r.i32()
            } else {
                let u = i32::from(r.u16());
                if (u as usize) < n_clip {
                    u
                } else {
                    u - 65_536
                }
            };
            if *c >= 0 {
                index("clipnode", i, "child", (*c).into(), "clipnodes", n_clip)?;
            } else if super::contents::name(*c).is_none() {
                return Err(BspError::BadValue {
                    lump: "clipnode",
                    index: i,
                    reason: format!("child contents {c} is unknown"),
                });
            }
        }
        clipnodes.push(ClipNode { plane, children });
    }

    let mut r = rec(lump::LEAFS);
    let mut leafs = Vec::with_capacity(n_leafs);
    for i in 0..n_leafs {
        let contents = r.i32();
        let visofs = match r.i32() {
            -1 => None,
            o if o >= 0 && (o as usize) < visibility.len().max(1) => Some(o as u32),
            o => {
                return Err(BspError::BadIndex {
                    lump: "leaf",
                    index: i,
                    field: "vis offset",
                    value: o.into(),
                    target: "visibility",
                    limit: visibility.len(),
                })
            }
        };
        let (mins, maxs) = if float_bounds { (r.vec3(), r.vec3()) } else { (r.short3(), r.short3()) };
        finite("leaf", i, &[mins, maxs].concat())?;
        let (first_marksurface, num_marksurfaces) =
            if wide { (r.u32(), r.u32()) } else { (r.u16().into(), r.u16().into()) };
        range("leaf", i, "mark surface range end", first_marksurface, num_marksurfaces, "marksurfaces", n_marks)?;
        leafs.push(Leaf { contents, visofs, mins, maxs, first_marksurface, num_marksurfaces, ambient: r.u8x4() });
    }
    // An empty visibility lump with offsets 0 is what a compiler without vis writes in places;
    // offsets are only meaningful into a non-empty lump.
    if visibility.is_empty() {
        for l in &mut leafs {
            l.visofs = None;
        }
    }

    let mut r = rec(lump::MARKSURFACES);
    let mut marksurfaces = Vec::with_capacity(n_marks);
    for i in 0..n_marks {
        let m = if wide { r.u32() } else { r.u16().into() };
        marksurfaces.push(index("marksurface", i, "face", m.into(), "faces", n_faces)?);
    }

    let mut r = rec(lump::EDGES);
    let mut edges = Vec::with_capacity(n_edges);
    for i in 0..n_edges {
        let v = if wide { [r.u32(), r.u32()] } else { [r.u16().into(), r.u16().into()] };
        for x in v {
            index("edge", i, "vertex", x.into(), "vertexes", n_vertexes)?;
        }
        edges.push(v);
    }

    let mut r = rec(lump::SURFEDGES);
    let mut surfedges = Vec::with_capacity(n_surfedges);
    for i in 0..n_surfedges {
        let e = r.i32();
        index("surfedge", i, "edge", i64::from(e).abs(), "edges", n_edges)?;
        surfedges.push(e);
    }

    let mut r = rec(lump::MODELS);
    let n_models = count(lump::MODELS);
    let mut models = Vec::with_capacity(n_models);
    for i in 0..n_models {
        let (mins, maxs, origin) = (r.vec3(), r.vec3(), r.vec3());
        finite("model", i, &[mins, maxs, origin].concat())?;
        let headnode = [r.i32(), r.i32(), r.i32(), r.i32()];
        index("model", i, "hull 0 head node", headnode[0].into(), "nodes", n_nodes)?;
        for h in &headnode[1..] {
            // A hull a compiler did not build is -1 or a contents value; a node index must exist.
            if *h >= 0 {
                index("model", i, "clip hull head node", (*h).into(), "clipnodes", n_clip.max(1))?;
            }
        }
        let visleafs = r.i32();
        if visleafs < 0 || visleafs as usize >= n_leafs.max(1) {
            return Err(BspError::BadIndex {
                lump: "model",
                index: i,
                field: "visleafs",
                value: visleafs.into(),
                target: "leafs",
                limit: n_leafs,
            });
        }
        let (first_face, num_faces) = (r.i32(), r.i32());
        if first_face < 0 || num_faces < 0 {
            return Err(BspError::BadValue {
                lump: "model",
                index: i,
                reason: format!("face range {first_face}+{num_faces}"),
            });
        }
        range("model", i, "face range end", first_face as u32, num_faces as u32, "faces", n_faces)?;
        models.push(Model {
            mins,
            maxs,
            origin,
            headnode,
            visleafs: visleafs as u32,
            first_face: first_face as u32,
            num_faces: num_faces as u32,
        });
    }
    if models.is_empty() {
        return Err(BspError::BadValue { lump: "models", index: 0, reason: "no world model (model 0)".into() });
    }
    for (i, l) in leafs.iter().enumerate() {
        if super::contents::name(l.contents).is_none() {
            return Err(BspError::BadValue {
                lump: "leaf",
                index: i,
                reason: format!("contents {} is unknown", l.contents),
            });
        }
    }

    Ok(super::Bsp {
        version,
        lumps,
        entities,
        planes,
        textures,
        vertexes,
        visibility,
        nodes,
        texinfo,
        faces,
        lighting,
        clipnodes,
        leafs,
        marksurfaces,
        edges,
        surfedges,
        models,
    })
}

/// The textures lump: a count, that many offsets (-1: no texture), then `miptex_t`s (a 16-byte
/// name, width, height, four offsets from the miptex's start) with their pixels.
fn read_textures(data: &[u8]) -> Result<Vec<Option<MipTex>>, BspError> {
    const LUMP: &str = "textures";
    if data.is_empty() {
        return Ok(Vec::new());
    }
    let word =
        |at: usize| -> Option<u32> { data.get(at..at + 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]])) };
    let bad = |index: usize, reason: String| BspError::BadValue { lump: LUMP, index, reason };
    let n = word(0).ok_or_else(|| bad(0, "shorter than its count".into()))? as usize;
    if n.saturating_mul(4).saturating_add(4) > data.len() {
        return Err(bad(0, format!("{n} entries do not fit in its {} bytes", data.len())));
    }
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let ofs = word(4 + 4 * i).unwrap_or(u32::MAX) as i32;
        if ofs == -1 {
            out.push(None);
            continue;
        }
        let at = ofs as usize;
        if ofs < 0 || at.saturating_add(40) > data.len() {
            return Err(bad(i, format!("offset {ofs} lies outside the lump's {} bytes", data.len())));
        }
        let name_bytes = &data[at..at + 16];
        let name = &name_bytes[..name_bytes.iter().position(|&b| b == 0).unwrap_or(16)];
        let name = String::from_utf8_lossy(name).into_owned();
        let (width, height) = (word(at + 16).unwrap_or(0), word(at + 20).unwrap_or(0));
        let offsets = [word(at + 24), word(at + 28), word(at + 32), word(at + 36)].map(|o| o.unwrap_or(0));
        if width == 0 || height == 0 || width > 4096 || height > 4096 || width % 16 != 0 || height % 16 != 0 {
            // ericw-tools writes such entries (zero size, no pixels) for textures it did not find.
            if offsets == [0; 4] {
                out.push(Some(MipTex { name, width, height, mips: None }));
                continue;
            }
            return Err(bad(
                i,
                format!("texture {name:?} is {width}x{height}: sizes must be multiples of 16 up to 4096"),
            ));
        }
        let mips = if offsets == [0; 4] {
            None
        } else {
            let mut mips: [Vec<u8>; 4] = Default::default();
            for (m, mip) in mips.iter_mut().enumerate() {
                let len = ((width >> m) * (height >> m)) as usize;
                let start = at + offsets[m] as usize;
                let px = data.get(start..start.saturating_add(len)).ok_or_else(|| {
                    bad(i, format!("texture {name:?}'s mip {m} ({len} bytes at {}) lies outside the lump", offsets[m]))
                })?;
                *mip = px.to_vec();
            }
            Some(mips)
        };
        out.push(Some(MipTex { name, width, height, mips }));
    }
    Ok(out)
}
