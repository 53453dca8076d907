//! Texture sources a native map names: folders of PNG pictures (one per material, `BRICK1.png`
//! for `BRICK1`, names matched without regard to case) and, for a 2D map, Doom WADs. A 2D
//! map's `textures` list and a 3D map's worldspawn `wad` key are both read in order, the
//! first source holding a name giving its picture, each entry found as written from the map's
//! folder, then by its file name there and in every `--wad-path` folder.
//!
//! A level stores 8-bit pictures. With a WAD's palette present, each PNG texel takes the
//! palette's nearest colour; a map whose sources are only folders gets a palette of its own,
//! NeuQuant over the pictures it uses ([`QUANT_COLOURS`] colours, so none lands in Quake's
//! full-bright range), and light rows built from it. A 2D map's two-sided middle textures keep
//! their PNG's alpha as transparency (drawn masked, as a WAD's are); walls and flats are opaque.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::{Path, PathBuf};

use super::wad::textures::{sky_texture_name, WadArt};
use super::{Invalid, Map2D, SourceError};
use crate::diag::{Location, Warning};
use crate::level::surfaces::Texture;

/// The largest picture side (as Quake's miptex and the level format's 16-bit sizes allow).
pub const MAX_SIDE: u32 = 4096;
/// Colours a folder-only palette gets (Quake's entries 224–255 are full bright).
pub const QUANT_COLOURS: usize = 224;
/// The most texels one map reads from its texture folders (two of the largest pictures): the
/// work and memory of the import stay bounded whatever the folders hold.
pub const MAX_FOLDER_TEXELS: u64 = 2 * (MAX_SIDE as u64) * (MAX_SIDE as u64);
/// The most colour samples the palette is fitted to (an even stride through the pictures).
const MAX_PALETTE_SAMPLES: usize = 1 << 20;

/// A decoded picture, RGB, row by row, and whether each texel is opaque (alpha ≥ 128).
#[derive(Clone, Debug, PartialEq)]
pub struct Picture {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<[u8; 3]>,
    pub opaque: Vec<bool>,
}

/// Where a texture source named `entry` is: as written from `map_dir`, then by its file name in
/// `map_dir` and in each of `dirs` (a file or a folder).
#[must_use]
pub fn locate(entry: &str, map_dir: &Path, dirs: &[PathBuf]) -> Option<PathBuf> {
    let e = Path::new(entry.trim());
    let base = e.file_name()?;
    let usable = |p: &PathBuf| p.is_file() || p.is_dir();
    std::iter::once(map_dir.join(e))
        .chain(std::iter::once(map_dir).chain(dirs.iter().map(PathBuf::as_path)).map(|d| d.join(base)))
        .find(usable)
}

/// The warning for the texture sources a map names that [`locate`] did not find (`what`: the
/// kind of source, `total`: how many the map names).
pub(crate) fn not_found_warning(
    here: &Location,
    what: &str,
    not_found: &[&str],
    total: usize,
    dirs: &[PathBuf],
) -> Warning {
    Warning {
        location: here.clone(),
        message: format!(
            "{} of the {total} {what} the map names are not in its folder{}: {}",
            not_found.len(),
            if dirs.is_empty() { " (add folders with --wad-path DIR)" } else { " or the --wad-path folders" },
            not_found.join(", ")
        ),
    }
}

fn bad(path: &Path, what: String) -> SourceError {
    SourceError::Invalid { location: Box::new(Location::file(path)), kind: Invalid::Picture(what) }
}

/// The pictures of folder `dir` whose names (file stems, upper case) are in `names`. A picture
/// that cannot be decoded, or is larger than [`MAX_SIDE`], is an error naming its file.
pub fn read_folder(
    dir: &Path,
    names: &BTreeSet<String>,
    budget: &mut u64,
) -> Result<BTreeMap<String, Picture>, SourceError> {
    let entries = std::fs::read_dir(dir).map_err(|source| SourceError::Io { path: dir.to_path_buf(), source })?;
    // By name, the first path in byte order when two files differ only in case: deterministic.
    let mut files: BTreeMap<String, PathBuf> = BTreeMap::new();
    for e in entries.flatten() {
        let p = e.path();
        if !p.extension().is_some_and(|x| x.eq_ignore_ascii_case("png")) {
            continue;
        }
        let Some(stem) = p.file_stem().and_then(|s| s.to_str()).map(str::to_ascii_uppercase) else { continue };
        if names.contains(&stem) {
            let slot = files.entry(stem).or_insert_with(|| p.clone());
            if p < *slot {
                *slot = p;
            }
        }
    }
    let mut out = BTreeMap::new();
    for (name, path) in files {
        out.insert(name, read_picture(&path, budget)?);
    }
    Ok(out)
}

/// One PNG, its declared size checked before it is decoded (against [`MAX_SIDE`] and the texels
/// left of `budget`, which it then takes).
pub fn read_picture(path: &Path, budget: &mut u64) -> Result<Picture, SourceError> {
    let bytes = crate::input::read(path, crate::input::Kind::Picture)
        .map_err(|source| SourceError::Io { path: path.to_path_buf(), source })?;
    let reader = || image::ImageReader::with_format(std::io::Cursor::new(&bytes), image::ImageFormat::Png);
    let (w, h) = reader().into_dimensions().map_err(|e| bad(path, format!("not a readable PNG: {e}")))?;
    if w == 0 || h == 0 || w > MAX_SIDE || h > MAX_SIDE {
        return Err(bad(path, format!("picture is {w}x{h}; a texture is 1 to {MAX_SIDE} pixels a side")));
    }
    let texels = u64::from(w) * u64::from(h);
    if texels > *budget {
        return Err(bad(
            path,
            format!(
                "picture is {w}x{h} ({texels} texels), past what is left ({}) of the {MAX_FOLDER_TEXELS} texels a map \
                 may read from its texture folders",
                *budget
            ),
        ));
    }
    *budget -= texels;
    let img = reader().decode().map_err(|e| bad(path, format!("not a readable PNG: {e}")))?.to_rgba8();
    let rgb = img.pixels().map(|p| [p.0[0], p.0[1], p.0[2]]).collect();
    Ok(Picture { width: w, height: h, rgb, opaque: img.pixels().map(|p| p.0[3] >= 128).collect() })
}

/// Brightnesses a Doom-lit palette must hold every picture's colours at: sector light and
/// distance darken a texel through the light rows, which can only pick palette colours.
const RAMP: [f64; 6] = [1.0, 0.78, 0.6, 0.44, 0.3, 0.16];

/// A palette of [`QUANT_COLOURS`] colours for `pictures` (NeuQuant, deterministic), padded to
/// 256 entries with black. With `ramps`, it is fitted to the pictures at every [`RAMP`]
/// brightness, as Doom's palette holds each colour's darker shades (a 2D map is lit through
/// light rows); without, to the pictures as they are (a 3D map is lit by RGB lightmaps).
#[must_use]
pub fn palette_for<'a>(pictures: impl Iterator<Item = &'a Picture>, ramps: bool) -> Vec<[u8; 3]> {
    let pictures: Vec<&Picture> = pictures.collect();
    let levels: &[f64] = if ramps { &RAMP } else { &RAMP[..1] };
    let total: usize = pictures.iter().map(|p| p.rgb.len()).sum::<usize>() * levels.len();
    let stride = total.div_ceil(MAX_PALETTE_SAMPLES).max(1);
    let mut rgba = Vec::with_capacity(4 * total.min(MAX_PALETTE_SAMPLES + levels.len()));
    for p in &pictures {
        for &f in levels {
            let dim = |v: u8| (f64::from(v) * f).round() as u8;
            rgba.extend(p.rgb.iter().step_by(stride).flat_map(|c| [dim(c[0]), dim(c[1]), dim(c[2]), 255]));
        }
    }
    if rgba.is_empty() {
        rgba.extend([0, 0, 0, 255]);
    }
    let nq = color_quant::NeuQuant::new(10, QUANT_COLOURS, &rgba);
    let mut palette: Vec<[u8; 3]> = nq.color_map_rgb().chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    palette.resize(256, [0, 0, 0]);
    palette
}

/// [`palette_for`] the pictures of `folders`, each name's from the first folder holding it.
pub(crate) fn folders_palette<'a>(
    folders: impl Iterator<Item = &'a BTreeMap<String, Picture>>,
    ramps: bool,
) -> Vec<[u8; 3]> {
    let mut used: BTreeMap<&String, &Picture> = BTreeMap::new();
    for f in folders {
        for (n, p) in f {
            used.entry(n).or_insert(p);
        }
    }
    palette_for(used.values().copied(), ramps)
}

/// Nearest palette entries (among the first `usable`), remembered per colour.
pub struct Nearest<'a> {
    palette: &'a [[u8; 3]],
    usable: usize,
    memo: HashMap<[u8; 3], u8>,
}

impl<'a> Nearest<'a> {
    #[must_use]
    pub fn new(palette: &'a [[u8; 3]], usable: usize) -> Self {
        Self { palette, usable: usable.clamp(1, palette.len()), memo: HashMap::new() }
    }

    /// The index of the nearest colour to `c` (squared RGB distance; ties to the lower index),
    /// `c` taken to the centre of its cell of 4 levels a channel first, so a picture of millions
    /// of colours costs at most 2¹⁸ searches (the cell moves a channel by at most 2).
    pub fn index(&mut self, c: [u8; 3]) -> u8 {
        let (palette, usable) = (self.palette, self.usable);
        let c = c.map(|v| (v & !3) + 2);
        *self.memo.entry(c).or_insert_with(|| {
            let d = |p: [u8; 3]| (0..3).map(|k| (i32::from(p[k]) - i32::from(c[k])).pow(2)).sum::<i32>();
            (0..usable).min_by_key(|&i| (d(palette[i]), i)).unwrap_or(0) as u8
        })
    }
}

/// `picture` as palette indices, with up to `levels` mip levels (each half the last, by 2x2
/// averages of the RGB picture, as Quake's tools make them).
pub fn indexed(name: &str, picture: &Picture, nearest: &mut Nearest<'_>, levels: usize) -> Vec<Texture> {
    let mut out = Vec::with_capacity(levels);
    let mut cur = picture.clone();
    for m in 0..levels.max(1) {
        if m > 0 {
            if cur.width < 2 && cur.height < 2 {
                break;
            }
            cur = half(&cur);
        }
        out.push(Texture {
            name: name.to_string(),
            width: cur.width as u16,
            height: cur.height as u16,
            pixels: cur.rgb.iter().map(|&c| nearest.index(c)).collect(),
        });
    }
    out
}

/// A picture at half the size (at least 1), each texel the rounded mean of its 2x2 block.
fn half(p: &Picture) -> Picture {
    let (w, h) = ((p.width / 2).max(1), (p.height / 2).max(1));
    let mut rgb = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let mut sum = [0u32; 3];
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let (sx, sy) = ((2 * x + dx).min(p.width - 1), (2 * y + dy).min(p.height - 1));
                let c = p.rgb[(sy * p.width + sx) as usize];
                for k in 0..3 {
                    sum[k] += u32::from(c[k]);
                }
            }
            rgb.push(sum.map(|s| ((s + 2) / 4) as u8));
        }
    }
    Picture { width: w, height: h, opaque: vec![true; rgb.len()], rgb }
}

/// The names a 2D map's walls and flats use (upper case): walls, flats, two-sided middles, and
/// whether a sector shows sky.
fn names_2d(map: &Map2D) -> (BTreeSet<String>, BTreeSet<String>, BTreeSet<String>, bool) {
    let (mut walls, mut flats, mut masked) = (BTreeSet::new(), BTreeSet::new(), BTreeSet::new());
    for l in &map.lines {
        for sd in std::iter::once(&l.front).chain(&l.back) {
            for n in [&sd.upper, &sd.middle, &sd.lower] {
                if !n.is_empty() && n != "-" {
                    walls.insert(n.to_ascii_uppercase());
                }
            }
            if l.back.is_some() && !sd.middle.is_empty() && sd.middle != "-" {
                masked.insert(sd.middle.to_ascii_uppercase());
            }
        }
    }
    let mut sky = false;
    for sec in &map.sectors {
        for n in [&sec.floor_material, &sec.ceiling_material] {
            if crate::materials::is_sky_name(n) {
                sky = true;
            } else {
                flats.insert(n.to_ascii_uppercase());
            }
        }
    }
    (walls, flats, masked, sky)
}

/// The pictures a 2D map's `textures` list gives it, or `None` (and a warning) when no entry is
/// found. Doom WADs give walls, flats, sky, sprites and light tables as an imported map's; later
/// entries fill the names earlier ones lack (a later WAD's pictures mapped to the first one's
/// palette). Names no entry holds are counted in one warning and drawn in their flat colour.
pub fn doom_art(
    map: &Map2D,
    map_path: &Path,
    dirs: &[PathBuf],
    warnings: &mut Vec<Warning>,
) -> Result<Option<WadArt>, SourceError> {
    let here = Location::file(map_path).element("textures".to_string());
    let map_dir = map_path.parent().unwrap_or(Path::new("."));
    let (walls, flats, masked, has_sky) = names_2d(map);
    let sky_names = [sky_texture_name(&map.name), "SKY".to_string()];
    let mut all: BTreeSet<String> = walls.union(&flats).cloned().collect();
    if has_sky {
        all.insert("F_SKY1".into());
        all.extend(sky_names.iter().cloned());
    }
    let types: BTreeSet<u16> = map.things.iter().filter_map(|t| t.doom_type).collect();
    // Every entry read, in the list's order.
    let mut sources: Vec<Entry> = Vec::new();
    let mut not_found = Vec::new();
    let mut budget = MAX_FOLDER_TEXELS;
    for entry in &map.textures {
        let Some(path) = locate(entry, map_dir, dirs) else {
            not_found.push(entry.as_str());
            continue;
        };
        if path.is_dir() {
            sources.push(Entry::Folder(read_folder(&path, &all, &mut budget)?));
            continue;
        }
        let wad = super::wad::Wad::open(&path)?;
        let sky = sky_texture_name(&map.name);
        match super::wad::textures::load_art(&wad, &all, &sky, &types, &masked) {
            Some(a) => sources.push(Entry::Wad(Box::new(a))),
            None => warnings.push(Warning {
                location: Location::file(&path),
                message: "the WAD has no PLAYPAL or COLORMAP; its pictures are not used".into(),
            }),
        }
    }
    if !not_found.is_empty() {
        warnings.push(not_found_warning(&here, "texture sources", &not_found, map.textures.len(), dirs));
    }
    if sources.is_empty() {
        return Ok(None);
    }
    // The first WAD gives the palette, light tables, sprites and animations; without one, a
    // palette of the pictures the map uses (the first folder holding each).
    let first_wad = sources.iter().find_map(|s| if let Entry::Wad(a) = s { Some(a) } else { None });
    let mut art = match first_wad {
        Some(a) => WadArt { walls: BTreeMap::new(), flats: BTreeMap::new(), masked: BTreeMap::new(), ..(**a).clone() },
        None => {
            let folders = sources.iter().filter_map(|s| if let Entry::Folder(f) = s { Some(f) } else { None });
            let palette = folders_palette(folders, true);
            let colormap = super::procedural::light_rows(&palette);
            WadArt {
                palette,
                colormap,
                walls: BTreeMap::new(),
                flats: BTreeMap::new(),
                sky: None,
                things: BTreeMap::new(),
                sprites: BTreeMap::new(),
                wall_anims: Vec::new(),
                flat_anims: Vec::new(),
                masked: BTreeMap::new(),
            }
        }
    };
    // Each name from the first entry holding it.
    let palette = art.palette.clone();
    let mut nearest = Nearest::new(&palette, 256);
    for src in sources {
        match src {
            Entry::Wad(b) => merge_wad(&mut art, *b),
            Entry::Folder(folder) => {
                for (name, pic) in &folder {
                    let wall = (walls.contains(name) || sky_names.contains(name)) && !art.walls.contains_key(name);
                    let flat = flats.contains(name) && !art.flats.contains_key(name);
                    let middle = masked.contains(name) && !art.masked.contains_key(name);
                    if !(wall || flat || middle) {
                        continue;
                    }
                    // Indexed once, for each use it fills.
                    let t = indexed(name, pic, &mut nearest, 1).remove(0);
                    if wall {
                        art.walls.insert(name.clone(), t.clone());
                    }
                    if flat {
                        art.flats.insert(name.clone(), t.clone());
                    }
                    if middle {
                        let mask = pic.opaque.iter().map(|&o| u8::from(o)).collect();
                        let sprite = crate::level::surfaces::Sprite {
                            name: name.clone(),
                            width: t.width,
                            height: t.height,
                            left: 0,
                            top: 0,
                            pixels: t.pixels,
                            mask,
                        };
                        art.masked.insert(name.clone(), sprite);
                    }
                }
            }
        }
    }
    if has_sky && art.sky.is_none() {
        art.sky = sky_names.iter().find(|n| art.walls.contains_key(*n)).cloned();
    }
    let missing: Vec<&String> = walls
        .iter()
        .filter(|n| !art.walls.contains_key(*n) && !art.flats.contains_key(*n))
        .chain(flats.iter().filter(|n| !art.flats.contains_key(*n) && !walls.contains(*n)))
        .collect();
    if !missing.is_empty() {
        let list: Vec<&str> = missing.iter().take(10).map(|s| s.as_str()).collect();
        warnings.push(Warning {
            location: here,
            message: format!(
                "{} picture(s) in none of the map's texture sources, drawn in flat colour: {}{}",
                missing.len(),
                list.join(", "),
                if missing.len() > 10 { ", …" } else { "" }
            ),
        });
    }
    Ok(Some(art))
}

/// Fill `a`'s missing walls, flats and masked middles from a WAD's art, mapped to `a`'s palette
/// (unchanged when it is the same palette).
fn merge_wad(a: &mut WadArt, b: WadArt) {
    let lut: Vec<u8> = if b.palette == a.palette {
        (0..=255).collect()
    } else {
        let mut nearest = Nearest::new(&a.palette, 256);
        (0..256).map(|i| nearest.index(b.palette.get(i).copied().unwrap_or([0; 3]))).collect()
    };
    let remap = |p: &mut Vec<u8>| {
        for v in p {
            *v = lut[usize::from(*v)];
        }
    };
    for (n, mut t) in b.walls {
        a.walls.entry(n).or_insert_with(|| {
            remap(&mut t.pixels);
            t
        });
    }
    for (n, mut t) in b.flats {
        a.flats.entry(n).or_insert_with(|| {
            remap(&mut t.pixels);
            t
        });
    }
    for (n, mut t) in b.masked {
        a.masked.entry(n).or_insert_with(|| {
            remap(&mut t.pixels);
            t
        });
    }
    if a.sky.is_none() {
        a.sky = b.sky;
    }
}

/// One entry of a 2D map's `textures` list, read.
enum Entry {
    Wad(Box<WadArt>),
    Folder(BTreeMap<String, Picture>),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn halving_averages_blocks_and_keeps_one_pixel() {
        let p = Picture {
            width: 2,
            height: 2,
            rgb: vec![[0, 0, 0], [255, 255, 255], [0, 0, 0], [255, 255, 255]],
            opaque: vec![true; 4],
        };
        assert_eq!(half(&p), Picture { width: 1, height: 1, rgb: vec![[128, 128, 128]], opaque: vec![true] });
        let one = Picture { width: 1, height: 1, rgb: vec![[9, 9, 9]], opaque: vec![true] };
        assert_eq!(half(&one), one);
    }

    #[test]
    fn a_folder_palette_holds_the_pictures_colours_below_the_full_bright_range() {
        let red = Picture { width: 8, height: 8, rgb: vec![[200, 20, 20]; 64], opaque: vec![true; 64] };
        let blue = Picture { width: 8, height: 8, rgb: vec![[20, 20, 200]; 64], opaque: vec![true; 64] };
        let pal = palette_for([&red, &blue].into_iter(), false);
        assert_eq!(pal.len(), 256);
        assert!(pal[QUANT_COLOURS..].iter().all(|&c| c == [0, 0, 0]));
        let mut n = Nearest::new(&pal, QUANT_COLOURS);
        for want in [[200, 20, 20], [20, 20, 200]] {
            let got = pal[usize::from(n.index(want))];
            assert!((0..3).all(|k| (i32::from(got[k]) - i32::from(want[k])).abs() <= 8), "{want:?} -> {got:?}");
        }
    }
}
