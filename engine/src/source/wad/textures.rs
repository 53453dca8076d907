//! Average colours of a WAD's flats and wall textures (through PLAYPAL, PNAMES, TEXTURE1/2 and
//! the patches), so imported maps are shaded in their own colours. Anything missing or malformed
//! here is skipped silently: colours are cosmetic, and names without one get a derived colour.

use std::collections::{BTreeMap, BTreeSet, HashMap};

use super::Wad;

fn rd_i16(b: &[u8], o: usize) -> Option<i16> {
    Some(i16::from_le_bytes([*b.get(o)?, *b.get(o + 1)?]))
}

fn rd_i32(b: &[u8], o: usize) -> Option<i32> {
    Some(i32::from_le_bytes([*b.get(o)?, *b.get(o + 1)?, *b.get(o + 2)?, *b.get(o + 3)?]))
}

fn name8(b: &[u8]) -> String {
    let end = b.iter().position(|&c| c == 0).unwrap_or(b.len());
    String::from_utf8_lossy(&b[..end]).to_ascii_uppercase()
}

/// Running sum of palette colours.
#[derive(Clone, Copy, Default)]
struct Sum {
    rgb: [u64; 3],
    n: u64,
}

impl Sum {
    fn add(&mut self, pal: &[u8], index: u8) {
        let i = index as usize * 3;
        for c in 0..3 {
            self.rgb[c] += u64::from(pal[i + c]);
        }
        self.n += 1;
    }
    fn merge(&mut self, o: &Sum) {
        for c in 0..3 {
            self.rgb[c] += o.rgb[c];
        }
        self.n += o.n;
    }
    fn mean(&self) -> Option<[u8; 3]> {
        (self.n > 0).then(|| self.rgb.map(|v| (v / self.n) as u8))
    }
}

/// The average colour of each name in `names` that the WAD has as a flat or a texture.
#[must_use]
pub fn average_colours(wad: &Wad, names: &BTreeSet<String>) -> BTreeMap<String, [u8; 3]> {
    let mut out = BTreeMap::new();
    let Some(pal) = wad.find("PLAYPAL").map(|i| wad.lump_data(i)).filter(|p| p.len() >= 768) else { return out };
    let pal = &pal[..768];

    // Flats: lumps between F_START/FF_START and F_END/FF_END, 64×64 palette indices.
    let mut in_flats = false;
    for (i, l) in wad.lumps.iter().enumerate() {
        match l.name.as_str() {
            "F_START" | "FF_START" => in_flats = true,
            "F_END" | "FF_END" => in_flats = false,
            n if in_flats && names.contains(n) && l.size == 4096 => {
                let mut s = Sum::default();
                for &p in wad.lump_data(i) {
                    s.add(pal, p);
                }
                if let Some(c) = s.mean() {
                    out.insert(n.to_string(), c);
                }
            }
            _ => {}
        }
    }

    // Wall textures: TEXTURE1/TEXTURE2 definitions over PNAMES patches.
    let pnames: Vec<String> = wad
        .find("PNAMES")
        .map(|i| wad.lump_data(i))
        .and_then(|d| {
            let n = rd_i32(d, 0)?;
            (0..n.max(0) as usize).map(|k| d.get(4 + 8 * k..12 + 8 * k).map(name8)).collect()
        })
        .unwrap_or_default();
    let mut patch_cache: HashMap<usize, Sum> = HashMap::new();
    let sky_texture = if names.iter().any(|n| n == "F_SKY1") { Some("SKY1") } else { None };
    for lump in ["TEXTURE1", "TEXTURE2"] {
        let Some(d) = wad.find(lump).map(|i| wad.lump_data(i)) else { continue };
        let Some(count) = rd_i32(d, 0) else { continue };
        for k in 0..count.max(0) as usize {
            let Some(off) = rd_i32(d, 4 + 4 * k) else { break };
            let o = off.max(0) as usize;
            let Some(tex) = d.get(o..o + 8).map(name8) else { continue };
            let wanted = names.contains(&tex) || sky_texture == Some(tex.as_str());
            if !wanted || out.contains_key(&tex) {
                continue;
            }
            let Some(patches) = rd_i16(d, o + 20) else { continue };
            let mut sum = Sum::default();
            for p in 0..patches.max(0) as usize {
                let Some(pi) = rd_i16(d, o + 22 + 10 * p + 4) else { break };
                let Some(pname) = pnames.get(pi.max(0) as usize) else { continue };
                let Some(lump_index) = wad.find(pname) else { continue };
                let s = *patch_cache.entry(lump_index).or_insert_with(|| patch_sum(wad.lump_data(lump_index), pal));
                sum.merge(&s);
            }
            if let Some(c) = sum.mean() {
                out.insert(tex, c);
            }
        }
    }
    if let Some(c) = out.get("SKY1").copied() {
        if names.contains("F_SKY1") {
            out.insert("F_SKY1".into(), c);
        }
        if !names.contains("SKY1") {
            out.remove("SKY1");
        }
    }
    out
}

/// Sum of the opaque pixels of a patch in Doom's picture format (columns of posts).
fn patch_sum(d: &[u8], pal: &[u8]) -> Sum {
    let mut s = Sum::default();
    let Some(width) = rd_i16(d, 0) else { return s };
    for x in 0..width.max(0) as usize {
        let Some(col) = rd_i32(d, 8 + 4 * x) else { break };
        let mut p = col.max(0) as usize;
        let mut posts = 0;
        while let Some(&top) = d.get(p) {
            if top == 0xFF || posts > 256 {
                break;
            }
            let Some(&len) = d.get(p + 1) else { break };
            let Some(pixels) = d.get(p + 3..p + 3 + len as usize) else { break };
            for &px in pixels {
                s.add(pal, px);
            }
            p += len as usize + 4;
            posts += 1;
        }
    }
    s
}
