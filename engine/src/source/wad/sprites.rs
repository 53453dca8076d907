//! Things as sprites: the sprite and frame each Doom thing type spawns with (vanilla's
//! `mobjinfo` spawn states, for the types maps place), and the rotations of that frame read
//! from the WAD's `S_START`..`S_END` lumps (`NAMEfR`, `NAMEfRfR` for a mirrored pair; rotation
//! 0 for all eight).

use std::collections::BTreeMap;

use super::Wad;
use crate::level::surfaces::Sprite;

/// Spawn sprite of a thing type: (sprite name, frame letter, full bright, hangs from the ceiling).
#[must_use]
pub fn spawn_sprite(doom_type: u16) -> Option<(&'static str, u8, bool, bool)> {
    let (s, f, bright, hang) = match doom_type {
        // Monsters (frame A).
        3004 => ("POSS", b'A', false, false),
        9 => ("SPOS", b'A', false, false),
        65 => ("CPOS", b'A', false, false),
        3001 => ("TROO", b'A', false, false),
        3002 | 58 => ("SARG", b'A', false, false),
        3006 => ("SKUL", b'A', true, false),
        3005 => ("HEAD", b'A', false, false),
        3003 => ("BOSS", b'A', false, false),
        69 => ("BOS2", b'A', false, false),
        16 => ("CYBR", b'A', false, false),
        7 => ("SPID", b'A', false, false),
        66 => ("SKEL", b'A', false, false),
        67 => ("FATT", b'A', false, false),
        68 => ("BSPI", b'A', false, false),
        71 => ("PAIN", b'A', false, false),
        84 => ("SSWV", b'A', false, false),
        64 => ("VILE", b'A', false, false),
        72 => ("KEEN", b'A', false, true),
        88 => ("BBRN", b'A', false, false),
        // Weapons, ammo, health, armour, powers, keys.
        2001 => ("SHOT", b'A', false, false),
        82 => ("SGN2", b'A', false, false),
        2002 => ("MGUN", b'A', false, false),
        2003 => ("LAUN", b'A', false, false),
        2004 => ("PLAS", b'A', false, false),
        2005 => ("CSAW", b'A', false, false),
        2006 => ("BFUG", b'A', false, false),
        2007 => ("CLIP", b'A', false, false),
        2008 => ("SHEL", b'A', false, false),
        2010 => ("ROCK", b'A', false, false),
        2046 => ("BROK", b'A', false, false),
        2047 => ("CELL", b'A', false, false),
        17 => ("CELP", b'A', false, false),
        2048 => ("AMMO", b'A', false, false),
        2049 => ("SBOX", b'A', false, false),
        8 => ("BPAK", b'A', false, false),
        2011 => ("STIM", b'A', false, false),
        2012 => ("MEDI", b'A', false, false),
        2014 => ("BON1", b'A', false, false),
        2015 => ("BON2", b'A', false, false),
        2018 => ("ARM1", b'A', false, false),
        2019 => ("ARM2", b'A', true, false),
        2013 => ("SOUL", b'A', true, false),
        83 => ("MEGA", b'A', true, false),
        2022 => ("PINV", b'A', true, false),
        2023 => ("PSTR", b'A', true, false),
        2024 => ("PINS", b'A', true, false),
        2025 => ("SUIT", b'A', true, false),
        2026 => ("PMAP", b'A', true, false),
        2045 => ("PVIS", b'A', true, false),
        5 => ("BKEY", b'A', false, false),
        6 => ("YKEY", b'A', false, false),
        13 => ("RKEY", b'A', false, false),
        40 => ("BSKU", b'A', false, false),
        39 => ("YSKU", b'A', false, false),
        38 => ("RSKU", b'A', false, false),
        // Decorations.
        2035 => ("BAR1", b'A', false, false),
        70 => ("FCAN", b'A', true, false),
        2028 => ("COLU", b'A', true, false),
        34 => ("CAND", b'A', true, false),
        35 => ("CBRA", b'A', true, false),
        85 => ("TLMP", b'A', true, false),
        86 => ("TLP2", b'A', true, false),
        44 => ("TBLU", b'A', true, false),
        45 => ("TGRN", b'A', true, false),
        46 => ("TRED", b'A', true, false),
        55 => ("SMBT", b'A', true, false),
        56 => ("SMGT", b'A', true, false),
        57 => ("SMRT", b'A', true, false),
        48 => ("ELEC", b'A', false, false),
        30 => ("COL1", b'A', false, false),
        31 => ("COL2", b'A', false, false),
        32 => ("COL3", b'A', false, false),
        33 => ("COL4", b'A', false, false),
        36 => ("COL5", b'A', false, false),
        37 => ("COL6", b'A', false, false),
        41 => ("CEYE", b'A', true, false),
        42 => ("FSKU", b'A', true, false),
        43 => ("TRE1", b'A', false, false),
        54 => ("TRE2", b'A', false, false),
        47 => ("SMIT", b'A', false, false),
        24 => ("POL5", b'A', false, false),
        25 => ("POL1", b'A', false, false),
        26 => ("POL6", b'A', false, false),
        27 => ("POL4", b'A', false, false),
        28 => ("POL2", b'A', false, false),
        29 => ("POL3", b'A', false, false),
        49 | 63 => ("GOR1", b'A', false, true),
        50 | 59 => ("GOR2", b'A', false, true),
        51 | 61 => ("GOR3", b'A', false, true),
        52 | 60 => ("GOR4", b'A', false, true),
        53 | 62 => ("GOR5", b'A', false, true),
        73 => ("HDB1", b'A', false, true),
        74 => ("HDB2", b'A', false, true),
        75 => ("HDB3", b'A', false, true),
        76 => ("HDB4", b'A', false, true),
        77 => ("HDB5", b'A', false, true),
        78 => ("HDB6", b'A', false, true),
        79 => ("POB1", b'A', false, false),
        80 => ("POB2", b'A', false, false),
        81 => ("BRS1", b'A', false, false),
        10 | 12 => ("PLAY", b'W', false, false),
        15 => ("PLAY", b'N', false, false),
        18 => ("POSS", b'L', false, false),
        19 => ("SPOS", b'L', false, false),
        20 => ("TROO", b'M', false, false),
        21 => ("SARG", b'N', false, false),
        22 => ("HEAD", b'L', false, false),
        23 => ("SKUL", b'K', false, false),
        _ => return None,
    };
    Some((s, f, bright, hang))
}

pub use crate::source::art::Rotations;

/// The WAD's sprite lumps (`S_START`/`SS_START` .. `S_END`/`SS_END`) by name.
#[must_use]
pub fn sprite_lumps(wad: &Wad) -> BTreeMap<String, usize> {
    let mut out = BTreeMap::new();
    let mut inside = false;
    for (i, l) in wad.lumps.iter().enumerate() {
        match l.name.as_str() {
            "S_START" | "SS_START" => inside = true,
            "S_END" | "SS_END" => inside = false,
            n if inside && l.size > 8 => {
                out.insert(n.to_string(), i);
            }
            _ => {}
        }
    }
    out
}

/// The rotations of `sprite`'s frame `frame` among `lumps`.
#[must_use]
pub fn rotations(lumps: &BTreeMap<String, usize>, sprite: &str, frame: u8) -> Option<Rotations> {
    let mut rot: [Option<(String, bool)>; 8] = Default::default();
    for name in lumps.range(sprite.to_string()..).map(|(n, _)| n).take_while(|n| n.starts_with(sprite)) {
        let b = name.as_bytes();
        for (k, mirrored) in [(4usize, false), (6, true)] {
            if b.len() < k + 2 || b[k] != frame {
                continue;
            }
            match b[k + 1] {
                b'0' => {
                    for r in &mut rot {
                        r.get_or_insert((name.clone(), false));
                    }
                }
                d @ b'1'..=b'8' => rot[usize::from(d - b'1')] = Some((name.clone(), mirrored)),
                _ => {}
            }
        }
    }
    let all: Option<Vec<(String, bool)>> = rot.into_iter().collect();
    all.and_then(|v| v.try_into().ok())
}

/// Read a picture-format lump as a sprite: palette indices, a coverage mask and the offsets.
#[must_use]
pub fn read_sprite(name: &str, d: &[u8]) -> Option<Sprite> {
    let rd16 = |o: usize| d.get(o..o + 2).map(|b| i16::from_le_bytes([b[0], b[1]]));
    let (w, h, left, top) = (rd16(0)?, rd16(2)?, rd16(4)?, rd16(6)?);
    if w <= 0 || h <= 0 || w > 1024 || h > 1024 {
        return None;
    }
    let (wu, hu) = (w as usize, h as usize);
    let mut pixels = vec![0u8; wu * hu];
    let mut mask = vec![0u8; wu * hu];
    super::patch::draw_masked(d, 0, 0, &mut pixels, Some(&mut mask), wu, hu);
    Some(Sprite { name: name.to_string(), width: w as u16, height: h as u16, left, top, pixels, mask })
}
