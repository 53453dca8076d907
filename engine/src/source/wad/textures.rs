//! Average colours of a WAD's flats and wall textures (through PLAYPAL, PNAMES, TEXTURE1/2 and
//! the patches), so imported maps are shaded in their own colours. Anything missing or malformed
//! here is skipped silently: colours are cosmetic, and names without one get a derived colour.

use std::collections::{BTreeMap, BTreeSet, HashMap};

use super::patch::{rd_i16, rd_i32};
use super::Wad;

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

pub use crate::source::art::WadArt;

/// Vanilla's animated flats (`animdefs`, first and last frame; the frames are the lumps between).
const FLAT_ANIMS: [(&str, &str); 9] = [
    ("NUKAGE1", "NUKAGE3"),
    ("FWATER1", "FWATER4"),
    ("SWATER1", "SWATER4"),
    ("LAVA1", "LAVA4"),
    ("BLOOD1", "BLOOD3"),
    ("RROCK05", "RROCK08"),
    ("SLIME01", "SLIME04"),
    ("SLIME05", "SLIME08"),
    ("SLIME09", "SLIME12"),
];
/// Vanilla's animated wall textures (the frames are the textures between, in definition order).
const WALL_ANIMS: [(&str, &str); 13] = [
    ("BLODGR1", "BLODGR4"),
    ("SLADRIP1", "SLADRIP3"),
    ("BLODRIP1", "BLODRIP4"),
    ("FIREWALA", "FIREWALL"),
    ("GSTFONT1", "GSTFONT3"),
    ("FIRELAV3", "FIRELAVA"),
    ("FIREMAG1", "FIREMAG3"),
    ("FIREBLU1", "FIREBLU2"),
    ("ROCKRED1", "ROCKRED3"),
    ("BFALL1", "BFALL4"),
    ("SFALL1", "SFALL4"),
    ("WFALL1", "WFALL4"),
    ("DBRAIN1", "DBRAIN4"),
];

/// The sequences of `defs` within `order` (names in WAD order) that include a name of `used`.
fn sequences(defs: &[(&str, &str)], order: &[String], used: &BTreeSet<String>) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for (first, last) in defs {
        let (Some(a), Some(b)) = (order.iter().position(|n| n == first), order.iter().position(|n| n == last)) else {
            continue;
        };
        if a < b && b - a < 64 && order[a..=b].iter().any(|n| used.contains(n)) {
            out.push(order[a..=b].to_vec());
        }
    }
    out
}

pub use crate::level::surfaces::{Sprite, Texture};

/// Light rows of `COLORMAP` used for sector light (the rest are the invulnerability map and black).
pub const COLORMAP_ROWS: usize = 32;

/// Vanilla's sky texture for a map: `SKY1`–`SKY4` by episode, Doom II's by map number (1–11
/// `SKY1`, 12–20 `SKY2`, 21 on `SKY3`).
#[must_use]
pub fn sky_texture_name(map: &str) -> String {
    let m = map.to_ascii_uppercase();
    let b = m.as_bytes();
    if b.len() == 4 && b[0] == b'E' && b[2] == b'M' && b[1].is_ascii_digit() {
        return format!("SKY{}", (b[1] - b'0').clamp(1, 4));
    }
    match m.strip_prefix("MAP").and_then(|n| n.parse::<u32>().ok()) {
        Some(n) if n >= 21 => "SKY3".into(),
        Some(n) if n >= 12 => "SKY2".into(),
        _ => "SKY1".into(),
    }
}

/// The pictures of `names` (wall textures and flats) and of the sky, or `None` when the WAD has
/// no usable `PLAYPAL` or `COLORMAP`. Names the WAD lacks are left out (drawn in flat colour).
#[must_use]
pub fn load_art(
    wad: &Wad,
    names: &BTreeSet<String>,
    sky: &str,
    thing_types: &BTreeSet<u16>,
    masked_names: &BTreeSet<String>,
) -> Option<WadArt> {
    let pal = wad.find("PLAYPAL").map(|i| wad.lump_data(i)).filter(|p| p.len() >= 768)?;
    let palette: Vec<[u8; 3]> = pal[..768].chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    let cmap = wad.find("COLORMAP").map(|i| wad.lump_data(i)).filter(|c| c.len() >= COLORMAP_ROWS * 256)?;
    let colormap = cmap[..COLORMAP_ROWS * 256].to_vec();

    let mut flat_order = Vec::new();
    let mut in_flats = false;
    for l in &wad.lumps {
        match l.name.as_str() {
            "F_START" | "FF_START" => in_flats = true,
            "F_END" | "FF_END" => in_flats = false,
            n if in_flats && l.size >= 4096 => flat_order.push(n.to_string()),
            _ => {}
        }
    }
    let flat_anims = sequences(&FLAT_ANIMS, &flat_order, names);
    let mut wanted: BTreeSet<String> = names.clone();
    wanted.extend(flat_anims.iter().flatten().cloned());
    let mut flats = BTreeMap::new();
    in_flats = false;
    for (i, l) in wad.lumps.iter().enumerate() {
        match l.name.as_str() {
            "F_START" | "FF_START" => in_flats = true,
            "F_END" | "FF_END" => in_flats = false,
            n if in_flats && wanted.contains(n) && l.size >= 4096 => {
                let pixels = wad.lump_data(i)[..4096].to_vec();
                flats.insert(n.to_string(), Texture { name: n.to_string(), width: 64, height: 64, pixels });
            }
            _ => {}
        }
    }
    let flat_anims: Vec<Vec<String>> =
        flat_anims.into_iter().filter(|seq| seq.iter().all(|n| flats.contains_key(n))).collect();

    let pnames: Vec<String> = wad
        .find("PNAMES")
        .map(|i| wad.lump_data(i))
        .and_then(|d| {
            let n = rd_i32(d, 0)?;
            (0..n.clamp(0, 65_536) as usize).map(|k| d.get(4 + 8 * k..12 + 8 * k).map(name8)).collect()
        })
        .unwrap_or_default();
    let has_sky = names.iter().any(|n| n == "F_SKY1");
    // Texture names in definition order, for the animated sequences.
    let mut wall_order = Vec::new();
    for lump in ["TEXTURE1", "TEXTURE2"] {
        let Some(d) = wad.find(lump).map(|i| wad.lump_data(i)) else { continue };
        let Some(count) = rd_i32(d, 0) else { continue };
        for k in 0..count.clamp(0, 65_536) as usize {
            let Some(off) = rd_i32(d, 4 + 4 * k) else { break };
            if let Some(t) = d.get(off.max(0) as usize..off.max(0) as usize + 8).map(name8) {
                wall_order.push(t);
            }
        }
    }
    let wall_anims = sequences(&WALL_ANIMS, &wall_order, names);
    let mut names = names.clone();
    names.extend(wall_anims.iter().flatten().cloned());
    names.extend(masked_names.iter().cloned());
    let names = &names;
    let mut walls = BTreeMap::new();
    let mut masked = BTreeMap::new();
    for lump in ["TEXTURE1", "TEXTURE2"] {
        let Some(d) = wad.find(lump).map(|i| wad.lump_data(i)) else { continue };
        let Some(count) = rd_i32(d, 0) else { continue };
        for k in 0..count.clamp(0, 65_536) as usize {
            let Some(off) = rd_i32(d, 4 + 4 * k) else { break };
            let o = off.max(0) as usize;
            let Some(tex) = d.get(o..o + 8).map(name8) else { continue };
            let wanted = names.contains(&tex) || (has_sky && tex == sky);
            if !wanted || walls.contains_key(&tex) {
                continue;
            }
            if masked_names.contains(&tex) && !masked.contains_key(&tex) {
                if let Some(t) = compose_masked(wad, d, o, &tex, &pnames) {
                    masked.insert(tex.clone(), t);
                }
            }
            if let Some(t) = compose(wad, d, o, &tex, &pnames) {
                walls.insert(tex, t);
            }
        }
    }
    let sky = (has_sky && walls.contains_key(sky)).then(|| sky.to_string());

    let lumps = super::sprites::sprite_lumps(wad);
    let mut things = BTreeMap::new();
    let mut sprites = BTreeMap::new();
    for &t in thing_types {
        let Some((name, frame, bright, hang)) = super::sprites::spawn_sprite(t) else { continue };
        let Some(rot) = super::sprites::rotations(&lumps, name, frame) else { continue };
        let mut ok = true;
        for (lump, _) in &rot {
            if !sprites.contains_key(lump) {
                match super::sprites::read_sprite(lump, wad.lump_data(lumps[lump])) {
                    Some(sp) => {
                        sprites.insert(lump.clone(), sp);
                    }
                    None => ok = false,
                }
            }
        }
        if ok {
            things.insert(t, (rot, bright, hang));
        }
    }
    let wall_anims: Vec<Vec<String>> =
        wall_anims.into_iter().filter(|seq| seq.iter().all(|n| walls.contains_key(n))).collect();
    Some(WadArt { palette, colormap, walls, flats, sky, things, sprites, wall_anims, flat_anims, masked })
}

/// Compose the texture defined at `o` in a `TEXTURE1/2` lump from its patches. Pixels no patch
/// covers are index 0.
fn compose(wad: &Wad, d: &[u8], o: usize, name: &str, pnames: &[String]) -> Option<Texture> {
    let width = rd_i16(d, o + 12)?;
    let height = rd_i16(d, o + 14)?;
    let side = i16::try_from(crate::level::surfaces::MAX_TEXTURE_SIDE).unwrap_or(i16::MAX);
    if width <= 0 || height <= 0 || width > side || height > side {
        return None;
    }
    let (w, h) = (width as usize, height as usize);
    let mut pixels = vec![0u8; w * h];
    let patches = rd_i16(d, o + 20)?;
    // Which patch covers each column, and how many do (vanilla's `R_GenerateLookup`).
    let mut count = vec![0u32; w];
    let mut single: Vec<Option<(usize, usize)>> = vec![None; w];
    for p in 0..patches.max(0) as usize {
        let b = o + 22 + 10 * p;
        let (ox, oy, pi) = (rd_i16(d, b)?, rd_i16(d, b + 2)?, rd_i16(d, b + 4)?);
        let Some(lump) = pnames.get(pi.max(0) as usize).and_then(|n| wad.find(n)) else { continue };
        let data = wad.lump_data(lump);
        super::patch::draw(data, i32::from(ox), i32::from(oy), &mut pixels, w, h);
        let pw = i32::from(rd_i16(data, 0).unwrap_or(0));
        for x in i32::from(ox).max(0)..(i32::from(ox) + pw).min(w as i32) {
            count[x as usize] += 1;
            single[x as usize] = Some((lump, (x - i32::from(ox)) as usize));
        }
    }
    // Vanilla draws a column only one patch covers straight from the patch: its first post's
    // pixels from the texture's top, the patch's y origin ignored (Chocolate Doom keeps this).
    for x in 0..w {
        if let (1, Some((lump, px))) = (count[x], single[x]) {
            let data = wad.lump_data(lump);
            let Some(col) = rd_i32(data, 8 + 4 * px) else { continue };
            let start = col.max(0) as usize + 3;
            for y in 0..h {
                pixels[y * w + x] = data.get(start + y).copied().unwrap_or(0);
            }
        }
    }
    Some(Texture { name: name.to_string(), width: width as u16, height: height as u16, pixels })
}

/// A texture for a two-sided line's middle: its patches' posts with a coverage mask (vanilla
/// draws masked columns from the posts, transparent between them).
fn compose_masked(wad: &Wad, d: &[u8], o: usize, name: &str, pnames: &[String]) -> Option<Sprite> {
    let (width, height) = (rd_i16(d, o + 12)?, rd_i16(d, o + 14)?);
    let side = i16::try_from(crate::level::surfaces::MAX_TEXTURE_SIDE).unwrap_or(i16::MAX);
    if width <= 0 || height <= 0 || width > side || height > side {
        return None;
    }
    let (w, h) = (width as usize, height as usize);
    let (mut pixels, mut mask) = (vec![0u8; w * h], vec![0u8; w * h]);
    for p in 0..rd_i16(d, o + 20)?.max(0) as usize {
        let b = o + 22 + 10 * p;
        let (ox, oy, pi) = (rd_i16(d, b)?, rd_i16(d, b + 2)?, rd_i16(d, b + 4)?);
        let Some(lump) = pnames.get(pi.max(0) as usize).and_then(|n| wad.find(n)) else { continue };
        super::patch::draw_masked(
            wad.lump_data(lump),
            i32::from(ox),
            i32::from(oy),
            &mut pixels,
            Some(&mut mask),
            w,
            h,
        );
    }
    Some(Sprite { name: name.to_string(), width: width as u16, height: height as u16, left: 0, top: 0, pixels, mask })
}
