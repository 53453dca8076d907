//! Quake's textures: WAD2 files of miptex (a name, a size and four mip levels of palette
//! indices), found as the Quake tools find them — the worldspawn `wad` key lists files, each
//! resolved by its file name in the map's folder and then in every `--wad-path` directory —
//! and the palette (`palette.lmp` in those folders, or a `PALETTE` lump). A name the map uses
//! that no WAD holds gets a checkerboard and is counted in one warning.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use super::map3d::Map3D;
use super::{texdir, SourceError};
use crate::diag::{Location, Warning};
use crate::level::surfaces::Texture;

pub use super::art::QuakeArt;

/// One entry of the `wad` key, read: a WAD2's miptex by name, or a folder's pictures.
enum Entry {
    Miptex(BTreeMap<String, Vec<Texture>>),
    Folder(BTreeMap<String, texdir::Picture>),
}

/// Miptex lump type in a WAD2 directory.
const TYPE_MIPTEX: u8 = 0x44;
/// Palette lump type.
const TYPE_PALETTE: u8 = 0x40;

fn rd_u32(b: &[u8], o: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(o..o + 4)?.try_into().ok()?))
}

fn name16(b: &[u8]) -> String {
    let end = b.iter().position(|&c| c == 0).unwrap_or(b.len());
    String::from_utf8_lossy(&b[..end]).to_ascii_uppercase()
}

/// A WAD2's lumps: (name, type, data range).
fn wad2_lumps(data: &[u8]) -> Option<Vec<(String, u8, std::ops::Range<usize>)>> {
    if data.get(0..4)? != b"WAD2" {
        return None;
    }
    let (n, dir) = (rd_u32(data, 4)? as usize, rd_u32(data, 8)? as usize);
    if n > 1 << 16 || dir.checked_add(n * 32)? > data.len() {
        return None;
    }
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let e = dir + 32 * k;
        let (pos, size) = (rd_u32(data, e)? as usize, rd_u32(data, e + 4)? as usize);
        let (ty, compression) = (data[e + 12], data[e + 13]);
        if compression != 0 || pos.checked_add(size).is_none_or(|end| end > data.len()) {
            continue;
        }
        out.push((name16(&data[e + 16..e + 32]), ty, pos..pos + size));
    }
    Some(out)
}

/// The mip levels of a miptex lump (those that fit).
fn miptex(name: &str, d: &[u8]) -> Option<Vec<Texture>> {
    let (w, h) = (rd_u32(d, 16)?, rd_u32(d, 20)?);
    if w == 0 || h == 0 || w > 4096 || h > 4096 {
        return None;
    }
    let mut mips = Vec::new();
    for m in 0..4 {
        let (mw, mh) = ((w >> m).max(1), (h >> m).max(1));
        let off = rd_u32(d, 24 + 4 * m)? as usize;
        let Some(pixels) = d.get(off..off + (mw * mh) as usize) else { break };
        if off == 0 {
            break;
        }
        mips.push(Texture { name: name.to_string(), width: mw as u16, height: mh as u16, pixels: pixels.to_vec() });
    }
    (!mips.is_empty()).then_some(mips)
}

/// A 64x64 checkerboard of two palette colours with the texture's name across it (two lines of
/// 8x8 glyphs on a dark band), for a texture no WAD holds: what is missing shows in the level.
fn checkerboard(name: &str, palette: &[[u8; 3]]) -> Vec<Texture> {
    const S: usize = 64;
    // The palette's brightest and darkest non-fullbright colours.
    let lum = |c: [u8; 3]| u32::from(c[0]) * 3 + u32::from(c[1]) * 6 + u32::from(c[2]);
    let range = 0..palette.len().min(224);
    let hi = range.clone().max_by_key(|&i| (lum(palette[i]), i)).unwrap_or(15) as u8;
    let lo = range.min_by_key(|&i| (lum(palette[i]), i)).unwrap_or(0) as u8;
    let mut base: Vec<u8> = (0..S * S).map(|i| if ((i % S) / 8 + (i / S) / 8) % 2 == 0 { hi } else { lo }).collect();
    let chars: Vec<usize> = name
        .chars()
        .take(16)
        .map(|c| if c.is_ascii() && !c.is_ascii_control() { c as usize } else { '?' as usize })
        .collect();
    if !chars.is_empty() {
        let lines: Vec<&[usize]> = chars.chunks(8).collect();
        let top = S / 2 - 4 * lines.len();
        base[(top - 2) * S..(top + 8 * lines.len() + 2) * S].fill(lo);
        for (li, line) in lines.iter().enumerate() {
            let x0 = (S - 8 * line.len()) / 2;
            for (ci, &code) in line.iter().enumerate() {
                for (row, bits) in font8x8::legacy::BASIC_LEGACY[code].iter().enumerate() {
                    for col in (0..8).filter(|col| bits >> col & 1 != 0) {
                        base[(top + 8 * li + row) * S + x0 + 8 * ci + col] = hi;
                    }
                }
            }
        }
    }
    (0..4)
        .map(|m| {
            let s = S >> m;
            let pixels = (0..s * s).map(|i| base[((i / s) << m) * S + ((i % s) << m)]).collect();
            Texture { name: name.to_string(), width: s as u16, height: s as u16, pixels }
        })
        .collect()
}

/// The textures `map` uses, from the WADs (and PNG folders, see `source::texdir`) its `wad`
/// key names, in order, the first holding a name giving it; `Ok(None)` (and a warning) when it
/// names none that can be found or no palette is found. A PNG that cannot be read is an error.
pub fn load(
    map: &Map3D,
    map_path: &Path,
    dirs: &[PathBuf],
    warnings: &mut Vec<Warning>,
) -> Result<Option<QuakeArt>, SourceError> {
    let used: BTreeSet<String> = map
        .brushes
        .iter()
        .flat_map(|b| &b.sides)
        .filter(|s| s.visible)
        .map(|s| s.material.to_ascii_uppercase())
        .collect();
    let key = map.entities.first().and_then(|e| e.keys.get("wad")).cloned().unwrap_or_default();
    let map_dir = map_path.parent().unwrap_or(Path::new("."));
    let names: Vec<&str> = key.split([';', ',']).map(str::trim).filter(|s| !s.is_empty()).collect();
    let mut found = Vec::new();
    let mut not_found = Vec::new();
    for n in &names {
        match texdir::locate(n, map_dir, dirs) {
            Some(p) => found.push(p),
            None => not_found.push(*n),
        }
    }
    let here = Location::file(map_path).element("worldspawn".to_string());
    if !not_found.is_empty() && !names.is_empty() {
        warnings.push(texdir::not_found_warning(&here, "texture WADs", &not_found, names.len(), dirs));
    }
    if found.is_empty() {
        // No texture source at all: every texture is missing, and is drawn as its named
        // checkerboard on a grey palette, so the level still shows its faces apart and its light.
        return Ok(placeholders(&used, grey_palette(), &here, warnings));
    }
    let mut palette: Option<Vec<[u8; 3]>> = std::iter::once(map_dir)
        .chain(dirs.iter().map(PathBuf::as_path))
        .map(|d| d.join("palette.lmp"))
        .find_map(|p| std::fs::read(p).ok().filter(|b| b.len() >= 768))
        .map(|b| b[..768].chunks(3).map(|c| [c[0], c[1], c[2]]).collect());
    // Each source in the key's order: a WAD2's miptex, or a folder's pictures.
    let mut sources: Vec<Entry> = Vec::new();
    let mut budget = texdir::MAX_FOLDER_TEXELS;
    for path in &found {
        if path.is_dir() {
            sources.push(Entry::Folder(texdir::read_folder(path, &used, &mut budget)?));
            continue;
        }
        let Ok(data) = crate::input::read(path, crate::input::Kind::Wad) else { continue };
        let Some(lumps) = wad2_lumps(&data) else {
            warnings.push(Warning { location: Location::file(path), message: "not a WAD2 file; ignored".into() });
            continue;
        };
        let mut here_tex = BTreeMap::new();
        for (name, ty, range) in lumps {
            if ty == TYPE_PALETTE && palette.is_none() && range.len() >= 768 {
                palette = Some(data[range.start..range.start + 768].chunks(3).map(|c| [c[0], c[1], c[2]]).collect());
            }
            if ty == TYPE_MIPTEX && used.contains(&name) && !here_tex.contains_key(&name) {
                if let Some(m) = miptex(&name, &data[range]) {
                    here_tex.insert(name, m);
                }
            }
        }
        sources.push(Entry::Miptex(here_tex));
    }
    if palette.is_none() && sources.iter().any(|s| matches!(s, Entry::Folder(_))) {
        // PNG folders alone: a palette of their own, from the pictures the map uses.
        let folders = sources.iter().filter_map(|s| if let Entry::Folder(f) = s { Some(f) } else { None });
        palette = Some(texdir::folders_palette(folders, false));
    }
    let mut textures: BTreeMap<String, Vec<Texture>> = BTreeMap::new();
    if let Some(pal) = &palette {
        let mut nearest = texdir::Nearest::new(pal, texdir::QUANT_COLOURS);
        for src in sources {
            match src {
                Entry::Miptex(wad) => {
                    for (n, t) in wad {
                        textures.entry(n).or_insert(t);
                    }
                }
                Entry::Folder(folder) => {
                    for (n, p) in folder {
                        textures.entry(n.clone()).or_insert_with(|| texdir::indexed(&n, &p, &mut nearest, 4));
                    }
                }
            }
        }
    }
    let Some(palette) = palette else {
        warnings.push(Warning {
            location: here.clone(),
            message: "no palette (palette.lmp beside the map or the WADs, or a PALETTE lump): every texture is \
                      drawn as a checkerboard on a grey palette"
                .into(),
        });
        return Ok(placeholders(&used, grey_palette(), &here, warnings));
    };
    let mut art = QuakeArt { palette, textures, missing: BTreeSet::new() };
    add_checkerboards(&mut art, &used, &here, warnings);
    Ok(Some(art))
}

/// The art of a map none of whose textures can be found: only checkerboards.
fn placeholders(
    used: &BTreeSet<String>,
    palette: Vec<[u8; 3]>,
    here: &Location,
    warnings: &mut Vec<Warning>,
) -> Option<QuakeArt> {
    let mut art = QuakeArt { palette, textures: BTreeMap::new(), missing: BTreeSet::new() };
    add_checkerboards(&mut art, used, here, warnings);
    (!art.textures.is_empty()).then_some(art)
}

/// Give every used name that `art` lacks (sky and `skip` aside) its checkerboard, list it in
/// `art.missing`, and say so in one counted warning.
fn add_checkerboards(art: &mut QuakeArt, used: &BTreeSet<String>, here: &Location, warnings: &mut Vec<Warning>) {
    let missing: BTreeSet<String> = used
        .iter()
        .filter(|n| !art.textures.contains_key(*n) && !crate::materials::is_sky_name(n) && !n.starts_with("SKIP"))
        .cloned()
        .collect();
    if !missing.is_empty() {
        let list: Vec<&str> = missing.iter().take(10).map(String::as_str).collect();
        warnings.push(Warning {
            location: here.clone(),
            message: format!(
                "{} texture(s) in no WAD, drawn as checkerboards: {}{}",
                missing.len(),
                list.join(", "),
                if missing.len() > 10 { ", …" } else { "" }
            ),
        });
    }
    for n in &missing {
        art.textures.insert(n.clone(), checkerboard(n, &art.palette));
    }
    art.missing = missing;
}

/// A palette for a map without one: 224 greys from dark to light (a checkerboard's two colours
/// are its darkest and lightest, about a quarter and three quarters of white, so light drawn
/// over them reads as light on mid grey), then 32 greys as the full-bright entries.
pub(crate) fn grey_palette() -> Vec<[u8; 3]> {
    (0..256)
        .map(|i: u32| {
            let g = if i < 224 { 64 + i * 128 / 223 } else { 64 + (i - 224) * 4 };
            [g as u8; 3]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The glyphs read back from a checkerboard's band: what a viewer reads on the wall.
    fn read_name(t: &Texture, len: usize) -> String {
        let s = usize::from(t.width);
        let lines = len.div_ceil(8);
        let top = s / 2 - 4 * lines;
        let hi = t.pixels[0];
        let mut out = String::new();
        for k in 0..len {
            let (li, ci) = (k / 8, k % 8);
            let n = if li + 1 == lines { len - 8 * li } else { 8 };
            let x0 = (s - 8 * n) / 2 + 8 * ci;
            let glyph: [u8; 8] = std::array::from_fn(|row| {
                (0..8).fold(0u8, |b, col| b | u8::from(t.pixels[(top + 8 * li + row) * s + x0 + col] == hi) << col)
            });
            let code = (32..127).find(|&c| font8x8::legacy::BASIC_LEGACY[c] == glyph).unwrap_or('#' as usize);
            out.push(code as u8 as char);
        }
        out
    }

    #[test]
    fn a_missing_texture_is_a_checkerboard_that_shows_its_name() {
        let palette: Vec<[u8; 3]> = (0..256).map(|i| [i as u8; 3]).collect();
        for name in ["WALL", "CITY2_5", "*WATER0", "SOME_LONG_NAME_X"] {
            let mips = checkerboard(name, &palette);
            assert_eq!(mips.len(), 4);
            assert_eq!((mips[0].width, mips[0].height), (64, 64));
            assert_eq!(read_name(&mips[0], name.len()), name);
            let colours: BTreeSet<u8> = mips[0].pixels.iter().copied().collect();
            assert_eq!(colours.len(), 2, "{name}: two colours");
            // The corners stay a checkerboard of 8-texel cells.
            let p = |x: usize, y: usize| mips[0].pixels[y * 64 + x];
            assert!(p(0, 0) != p(8, 0) && p(0, 0) == p(8, 8) && p(63, 63) == p(0, 0), "{name}: cells");
        }
    }
}
