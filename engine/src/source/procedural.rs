//! Procedural textures for maps that bring no pictures (the native RON formats): a pattern
//! chosen by the material's name (bricks, tiles, steps, wood, panels, stone) in the material's
//! colour, a sky for sky materials, a palette of eight shades per material and a Doom-style
//! light table, so every map is drawn textured and lit. Deterministic: the same names and
//! colours give the same pictures.

use std::collections::{BTreeMap, BTreeSet};

use crate::level::surfaces::Texture;
use crate::source::wad::textures::{WadArt, COLORMAP_ROWS};

/// Shades per material in the palette.
const SHADES: usize = 8;
/// Materials with a ramp of their own (the palette's 256 entries; index 0 stays black).
const SLOTS: usize = 256 / SHADES;

/// A small integer hash (deterministic noise).
fn hash(x: u32, y: u32, seed: u32) -> u32 {
    let mut h = x.wrapping_mul(0x27d4_eb2d) ^ y.wrapping_mul(0x1656_67b1) ^ seed.wrapping_mul(0x9e37_79b9);
    h ^= h >> 15;
    h = h.wrapping_mul(0x85eb_ca6b);
    h ^= h >> 13;
    h
}

/// Smooth value noise in 0..1 with period `period` (a power of two dividing the texture).
fn noise(x: u32, y: u32, period: u32, seed: u32) -> f64 {
    let (gx, gy) = (x / period, y / period);
    let (fx, fy) = (f64::from(x % period) / f64::from(period), f64::from(y % period) / f64::from(period));
    let wrap = 64 / period.max(1);
    let v = |i: u32, j: u32| f64::from(hash(i % wrap.max(1), j % wrap.max(1), seed) & 0xFFFF) / 65535.0;
    let (a, b, c, d) = (v(gx, gy), v(gx + 1, gy), v(gx, gy + 1), v(gx + 1, gy + 1));
    let s = |t: f64| t * t * (3.0 - 2.0 * t);
    let (sx, sy) = (s(fx), s(fy));
    (a * (1.0 - sx) + b * sx) * (1.0 - sy) + (c * (1.0 - sx) + d * sx) * sy
}

/// The shade (0 darkest .. 7 brightest) of texel `(x, y)` of a 64x64 pattern for `name`.
fn shade(name: &str, x: u32, y: u32, seed: u32) -> usize {
    let n = noise(x, y, 8, seed) * 0.6 + noise(x, y, 2, seed + 1) * 0.4;
    let grain = |base: f64| ((base + (n - 0.5) * 2.5).round().clamp(0.0, 7.0)) as usize;
    let has = |k: &str| name.contains(k);
    if has("BRICK") {
        let row = y / 16;
        let bx = (x + if row % 2 == 1 { 16 } else { 0 }) % 32;
        if y % 16 == 15 || bx == 31 {
            return 1;
        }
        return grain(4.0 + f64::from(hash(row, (x + 16 * (row % 2)) / 32, seed) % 3) * 0.5);
    }
    if has("FLOOR") || has("CEIL") || has("FLAT") || has("TILE") || has("MARBLE") {
        if x % 32 == 0 || y % 32 == 0 {
            return 2;
        }
        return grain(if has("MARBLE") { 5.5 } else { 4.5 });
    }
    if has("STEP") {
        return if y % 16 < 2 {
            6
        } else if y % 16 > 13 {
            2
        } else {
            grain(4.0)
        };
    }
    if has("WOOD") {
        let g = ((f64::from(x) * 0.7 + noise(x, y, 16, seed) * 6.0).sin() * 0.5 + 0.5) * 3.0;
        return (2.0 + g + (n - 0.5)).round().clamp(0.0, 7.0) as usize;
    }
    if has("COMP") || has("TEK") || has("DOOR") || has("SUPPORT") || has("METAL") || has("START") {
        let (px, py) = (x % 32, y % 32);
        if px == 0 || py == 0 {
            return 6;
        }
        if px == 31 || py == 31 {
            return 1;
        }
        return grain(4.0);
    }
    grain(4.0)
}

/// A sky: a blue gradient with clouds, 256x128.
fn sky_texture(name: &str) -> Texture {
    let (w, h) = (256usize, 128usize);
    let mut pixels = vec![0u8; w * h];
    for y in 0..h {
        for x in 0..w {
            let c = noise(x as u32 % 64, y as u32 % 64, 16, 7) * 0.7 + noise(x as u32 % 64, y as u32 % 64, 4, 8) * 0.3;
            let base = 7.0 - (y as f64 / h as f64) * 3.0 + (c - 0.5) * 3.0;
            pixels[y * w + x] = base.round().clamp(1.0, 7.0) as u8;
        }
    }
    Texture { name: name.to_string(), width: w as u16, height: h as u16, pixels }
}

/// A Doom-style light table for a 256-colour `palette`: row `r` (of [`COLORMAP_ROWS`]) maps each
/// colour to the palette's nearest to it at `1 − r/32` brightness.
#[must_use]
pub fn light_rows(palette: &[[u8; 3]]) -> Vec<u8> {
    light_rows_keeping(palette, 256, false)
}

/// [`light_rows`], the darkened colours matched among the first `matched` entries only; the
/// entries from `matched` on (Quake's full-bright colours) and, with `row0_as_is`, all of row 0
/// stay themselves.
#[must_use]
pub fn light_rows_keeping(palette: &[[u8; 3]], matched: usize, row0_as_is: bool) -> Vec<u8> {
    let mut colormap = Vec::with_capacity(COLORMAP_ROWS * 256);
    for r in 0..COLORMAP_ROWS {
        let f = 1.0 - r as f64 / COLORMAP_ROWS as f64;
        for (i, c) in palette.iter().enumerate() {
            if i >= matched || (row0_as_is && r == 0) {
                colormap.push(i as u8);
                continue;
            }
            let want = c.map(|v| f64::from(v) * f);
            let best = (0..matched)
                .min_by(|&a, &b| {
                    let d = |i: usize| (0..3).map(|k| (f64::from(palette[i][k]) - want[k]).powi(2)).sum::<f64>();
                    d(a).total_cmp(&d(b)).then(a.cmp(&b))
                })
                .unwrap_or(0);
            colormap.push(best as u8);
        }
    }
    colormap
}

/// Pictures, palette and light tables for `names`, each in its colour from `colour`.
#[must_use]
pub fn art(walls: &BTreeSet<String>, flats: &BTreeSet<String>, colour: &dyn Fn(&str) -> [u8; 3]) -> WadArt {
    let mut palette = vec![[0u8; 3]; 256];
    let mut slot_of: BTreeMap<String, usize> = BTreeMap::new();
    let all: BTreeSet<&String> = walls.iter().chain(flats).collect();
    let sky_name = "SKY";
    for (k, name) in all.iter().enumerate() {
        slot_of.insert((*name).clone(), k % SLOTS);
    }
    let fill = |palette: &mut Vec<[u8; 3]>, slot: usize, c: [u8; 3]| {
        for s in 0..SHADES {
            let f = 0.45 + 0.9 * s as f64 / (SHADES - 1) as f64;
            let i = slot * SHADES + s;
            if i > 0 {
                palette[i] = c.map(|v| (f64::from(v) * f).round().clamp(0.0, 255.0) as u8);
            }
        }
    };
    for (name, &slot) in &slot_of {
        fill(&mut palette, slot, colour(name));
    }
    // The sky's ramp takes the last slot.
    fill(&mut palette, SLOTS - 1, [96, 140, 210]);
    let colormap = light_rows(&palette);
    let picture = |name: &str, seed: u32| {
        let slot = slot_of.get(name).copied().unwrap_or(0);
        let (w, h) = (64usize, 64usize);
        let mut pixels = vec![0u8; w * h];
        for y in 0..h {
            for x in 0..w {
                let s = shade(name, x as u32, y as u32, seed);
                pixels[y * w + x] = ((slot * SHADES + s).max(1)) as u8;
            }
        }
        Texture { name: name.to_string(), width: w as u16, height: h as u16, pixels }
    };
    let seed_of = |n: &str| n.bytes().fold(17u32, |h, b| h.wrapping_mul(31).wrapping_add(u32::from(b)));
    let mut out_walls: BTreeMap<String, Texture> = walls.iter().map(|n| (n.clone(), picture(n, seed_of(n)))).collect();
    let out_flats = flats.iter().map(|n| (n.clone(), picture(n, seed_of(n)))).collect();
    let mut sky = sky_texture(sky_name);
    let base = ((SLOTS - 1) * SHADES) as u8;
    for p in &mut sky.pixels {
        *p += base;
    }
    out_walls.insert(sky_name.to_string(), sky);
    WadArt {
        palette,
        colormap,
        walls: out_walls,
        flats: out_flats,
        sky: Some(sky_name.to_string()),
        things: BTreeMap::new(),
        sprites: BTreeMap::new(),
        wall_anims: Vec::new(),
        flat_anims: Vec::new(),
        masked: BTreeMap::new(),
    }
}

/// Procedural pictures for a native 3D map that names no texture WAD: one 64x64 picture per
/// visible side material (the pattern by its name, in its `materials` colour or the name's
/// colour), so its faces are drawn textured and, with a light stage, lit. Sky sides keep their
/// flat colour (Quake's sky needs a 256x128 picture).
#[must_use]
pub fn quake_art(map: &crate::source::map3d::Map3D) -> crate::source::wad2::QuakeArt {
    let names: BTreeSet<String> = (map.brushes.iter().flat_map(|b| &b.sides))
        .filter(|s| s.visible && !crate::materials::is_sky_name(&s.material))
        .map(|s| s.material.to_ascii_uppercase())
        .collect();
    let colours: BTreeMap<String, [u8; 3]> = map.colours.iter().map(|(k, &c)| (k.to_ascii_uppercase(), c)).collect();
    let colour = |n: &str| colours.get(n).copied().unwrap_or_else(|| crate::materials::colour_for_name(n));
    let art = art(&names, &BTreeSet::new(), &colour);
    crate::source::wad2::QuakeArt {
        palette: art.palette,
        textures: art.walls.into_iter().filter(|(k, _)| names.contains(k)).map(|(k, t)| (k, vec![t])).collect(),
        missing: BTreeSet::new(),
    }
}
