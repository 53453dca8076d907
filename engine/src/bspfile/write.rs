//! Writing a [`Bsp`] as BSP29 or BSP2: the mirror of [`super::read`], every count checked against
//! the fields the chosen format gives it, so that nothing is truncated silently. A count that
//! does not fit is an error naming the lump; [`fits`] tells the caller beforehand which format a
//! BSP needs (`mapc build` moves to BSP2 by itself, naming the limit, as ericw-tools' users ask).

use super::{limits, Bsp, BspError, Child, MipTex, Version, LUMP_NAMES};

/// The first lump whose count (or whose values: node and leaf bounds, face edge counts) BSP29
/// cannot hold, with its count and limit; `None` when the BSP fits BSP29.
#[must_use]
pub fn bsp29_overflow(bsp: &Bsp) -> Option<(&'static str, u64, u64)> {
    let lim = limits().bsp29;
    for (i, &n) in bsp.counts().iter().enumerate() {
        if let Some(l) = lim[i] {
            if n as u64 > l {
                return Some((LUMP_NAMES[i], n as u64, l));
            }
        }
    }
    // Node and leaf bounds are 16-bit in BSP29.
    let out = |v: &[f32; 3]| v.iter().any(|&x| !(-32_768.0..=32_767.0).contains(&x));
    if bsp.nodes.iter().any(|n| out(&n.mins) || out(&n.maxs)) || bsp.leafs.iter().any(|l| out(&l.mins) || out(&l.maxs))
    {
        return Some(("node and leaf bounds (16-bit coordinates)", 32_768, 32_767));
    }
    if let Some(f) = bsp.faces.iter().find(|f| f.num_edges > 32_767) {
        return Some(("face edges", u64::from(f.num_edges), 32_767));
    }
    None
}

/// Whether `bsp` fits `version`'s fields.
#[must_use]
pub fn fits(bsp: &Bsp, version: Version) -> bool {
    match version {
        Version::Bsp29 => bsp29_overflow(bsp).is_none(),
        _ => {
            let lim = limits().bsp2;
            bsp.counts().iter().enumerate().all(|(i, &n)| lim[i].is_none_or(|l| n as u64 <= l))
        }
    }
}

struct Out {
    data: Vec<u8>,
}

impl Out {
    fn i16(&mut self, v: i64) {
        self.data.extend_from_slice(&(v as i16).to_le_bytes());
    }
    fn u16(&mut self, v: u32) {
        self.data.extend_from_slice(&(v as u16).to_le_bytes());
    }
    fn i32(&mut self, v: i32) {
        self.data.extend_from_slice(&v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.data.extend_from_slice(&v.to_le_bytes());
    }
    fn f32(&mut self, v: f32) {
        self.data.extend_from_slice(&v.to_le_bytes());
    }
    fn vec3(&mut self, v: [f32; 3]) {
        for x in v {
            self.f32(x);
        }
    }
    fn short3(&mut self, v: [f32; 3]) {
        for x in v {
            self.i16(x.clamp(-32_768.0, 32_767.0) as i64);
        }
    }
    /// A node's or leaf's box: floats in BSP2, shorts otherwise.
    fn bounds(&mut self, mins: [f32; 3], maxs: [f32; 3], float: bool) {
        if float {
            self.vec3(mins);
            self.vec3(maxs);
        } else {
            self.short3(mins);
            self.short3(maxs);
        }
    }
    /// A first/count pair (faces, mark surfaces, edge vertices): 32 bits wide, else 16.
    fn pair(&mut self, a: u32, b: u32, wide: bool) {
        if wide {
            self.u32(a);
            self.u32(b);
        } else {
            self.u16(a);
            self.u16(b);
        }
    }
}

/// A child in the file's encoding.
fn child(c: Child) -> i32 {
    match c {
        Child::Node(n) => n as i32,
        Child::Leaf(l) => -1 - l as i32,
    }
}

/// The textures lump (see `read_textures`).
fn textures(list: &[Option<MipTex>]) -> Vec<u8> {
    let mut head: Vec<u8> = Vec::new();
    head.extend_from_slice(&(list.len() as u32).to_le_bytes());
    let mut body: Vec<u8> = Vec::new();
    let base = 4 + 4 * list.len();
    for t in list {
        let Some(t) = t else {
            head.extend_from_slice(&(-1i32).to_le_bytes());
            continue;
        };
        head.extend_from_slice(&((base + body.len()) as u32).to_le_bytes());
        let mut name = [0u8; 16];
        for (d, s) in name.iter_mut().zip(t.name.bytes().take(15)) {
            *d = s;
        }
        body.extend_from_slice(&name);
        body.extend_from_slice(&t.width.to_le_bytes());
        body.extend_from_slice(&t.height.to_le_bytes());
        match &t.mips {
            Some(mips) => {
                let mut at = 40u32;
                for m in mips {
                    body.extend_from_slice(&at.to_le_bytes());
                    at += m.len() as u32;
                }
                for m in mips {
                    body.extend_from_slice(m);
                }
            }
            None => body.extend_from_slice(&[0u8; 16]),
        }
        // Keep every miptex 4-byte aligned, as qbsp does.
        while body.len() % 4 != 0 {
            body.push(0);
        }
    }
    head.extend_from_slice(&body);
    head
}

/// The file's bytes in `version`'s layout. Refuses (naming the lump) a count the format's fields
/// cannot hold.
pub fn write(bsp: &Bsp, version: Version) -> Result<Vec<u8>, BspError> {
    if !fits(bsp, version) {
        let (lump, count, limit) = bsp29_overflow(bsp).unwrap_or(("a lump", 0, 0));
        return Err(BspError::BadValue {
            lump,
            index: count as usize,
            reason: format!("{count} is more than {} holds ({limit})", version.name()),
        });
    }
    let wide = version != Version::Bsp29;
    let float_bounds = version == Version::Bsp2;
    let mut lumps: Vec<Vec<u8>> = Vec::with_capacity(15);

    let mut ent = bsp.entities.clone().into_bytes();
    ent.push(0);
    lumps.push(ent);

    let mut o = Out { data: Vec::new() };
    for p in &bsp.planes {
        o.vec3(p.normal);
        o.f32(p.dist);
        o.i32(p.kind);
    }
    lumps.push(o.data);

    lumps.push(textures(&bsp.textures));

    let mut o = Out { data: Vec::new() };
    for v in &bsp.vertexes {
        o.vec3(*v);
    }
    lumps.push(o.data);

    lumps.push(bsp.visibility.clone());

    let mut o = Out { data: Vec::new() };
    for n in &bsp.nodes {
        o.i32(n.plane as i32);
        for c in n.children {
            if wide {
                o.i32(child(c));
            } else {
                o.i16(child(c).into());
            }
        }
        o.bounds(n.mins, n.maxs, float_bounds);
        o.pair(n.first_face, n.num_faces, wide);
    }
    lumps.push(o.data);

    let mut o = Out { data: Vec::new() };
    for t in &bsp.texinfo {
        for v in t.vecs {
            for x in v {
                o.f32(x);
            }
        }
        o.i32(t.miptex as i32);
        o.u32(t.flags);
    }
    lumps.push(o.data);

    let mut o = Out { data: Vec::new() };
    for f in &bsp.faces {
        if wide {
            o.i32(f.plane as i32);
            o.i32(i32::from(f.back));
            o.i32(f.first_edge as i32);
            o.i32(f.num_edges as i32);
            o.i32(f.texinfo as i32);
        } else {
            o.i16(f.plane.into());
            o.i16(i64::from(f.back));
            o.i32(f.first_edge as i32);
            o.i16(f.num_edges.into());
            o.i16(f.texinfo.into());
        }
        o.data.extend_from_slice(&f.styles);
        o.i32(f.lightofs.map_or(-1, |x| x as i32));
    }
    lumps.push(o.data);

    lumps.push(bsp.lighting.clone());

    let mut o = Out { data: Vec::new() };
    for c in &bsp.clipnodes {
        o.i32(c.plane as i32);
        for &ch in &c.children {
            if wide {
                o.i32(ch);
            } else {
                // Contents as 16-bit negatives, which FitzQuake's readers take as the values
                // from 0xFFF0 up.
                o.u16(ch as u32);
            }
        }
    }
    lumps.push(o.data);

    let mut o = Out { data: Vec::new() };
    for l in &bsp.leafs {
        o.i32(l.contents);
        o.i32(l.visofs.map_or(-1, |x| x as i32));
        o.bounds(l.mins, l.maxs, float_bounds);
        o.pair(l.first_marksurface, l.num_marksurfaces, wide);
        o.data.extend_from_slice(&l.ambient);
    }
    lumps.push(o.data);

    let mut o = Out { data: Vec::new() };
    for &m in &bsp.marksurfaces {
        if wide {
            o.u32(m);
        } else {
            o.u16(m);
        }
    }
    lumps.push(o.data);

    let mut o = Out { data: Vec::new() };
    for e in &bsp.edges {
        o.pair(e[0], e[1], wide);
    }
    lumps.push(o.data);

    let mut o = Out { data: Vec::new() };
    for &s in &bsp.surfedges {
        o.i32(s);
    }
    lumps.push(o.data);

    let mut o = Out { data: Vec::new() };
    for m in &bsp.models {
        o.vec3(m.mins);
        o.vec3(m.maxs);
        o.vec3(m.origin);
        for h in m.headnode {
            o.i32(h);
        }
        o.i32(m.visleafs as i32);
        o.i32(m.first_face as i32);
        o.i32(m.num_faces as i32);
    }
    lumps.push(o.data);

    let magic: [u8; 4] = match version {
        Version::Bsp29 => [29, 0, 0, 0],
        Version::Bsp2Rmq => *b"2PSB",
        Version::Bsp2 => *b"BSP2",
    };
    let mut file = Vec::with_capacity(124 + lumps.iter().map(Vec::len).sum::<usize>() + 64);
    file.extend_from_slice(&magic);
    file.resize(4 + 15 * 8, 0);
    for (i, l) in lumps.iter().enumerate() {
        while file.len() % 4 != 0 {
            file.push(0);
        }
        let (ofs, len) = (file.len() as u32, l.len() as u32);
        file[4 + 8 * i..8 + 8 * i].copy_from_slice(&ofs.to_le_bytes());
        file[8 + 8 * i..12 + 8 * i].copy_from_slice(&len.to_le_bytes());
        file.extend_from_slice(l);
    }
    Ok(file)
}

/// A `.lit` file (ericw-tools' and the engines' format: `QLIT`, version 1, then three bytes a
/// luxel in the lighting lump's order).
#[must_use]
pub fn lit_file(rgb: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(8 + rgb.len());
    out.extend_from_slice(b"QLIT");
    out.extend_from_slice(&1u32.to_le_bytes());
    out.extend_from_slice(rgb);
    out
}
