//! Materials by name, below both `source` and `compile`: which names mean sky or liquid (Doom's
//! `F_SKY1`, `NUKAGE`; Quake's `sky*`, `*water`), and a stable colour for a name that has none of
//! its own.

/// The flat colour of a sky material (drawn so where no sky texture is found).
pub const SKY_COLOUR: [u8; 3] = [110, 150, 210];

/// True for material names that mean "sky" (Doom's `F_SKY1`, Quake's `sky*`).
#[must_use]
pub fn is_sky_name(name: &str) -> bool {
    let u = name.to_ascii_uppercase();
    u.starts_with("F_SKY") || u.starts_with("SKY")
}

#[must_use]
pub fn is_liquid_name(name: &str) -> bool {
    let u = name.to_ascii_uppercase();
    ["NUKAGE", "FWATER", "LAVA", "BLOOD", "SLIME", "WATER", "*"].iter().any(|k| u.starts_with(k) || u.contains("WATER"))
}

/// A stable, pleasant colour for a material name (FNV-1a hash → hue).
#[must_use]
pub fn colour_for_name(name: &str) -> [u8; 3] {
    let mut h: u32 = 0x811c_9dc5;
    for b in name.to_ascii_uppercase().bytes() {
        h ^= u32::from(b);
        h = h.wrapping_mul(0x0100_0193);
    }
    // Muted, mostly earthy hues: what a level's stone, metal and wood would average to.
    let hue = (h % 360) as f64;
    let sat = 0.10 + f64::from((h >> 9) % 28) / 100.0;
    let val = 0.50 + f64::from((h >> 15) % 32) / 100.0;
    hsv(hue, sat, val)
}

fn hsv(h: f64, s: f64, v: f64) -> [u8; 3] {
    let c = v * s;
    let x = c * (1.0 - ((h / 60.0) % 2.0 - 1.0).abs());
    let m = v - c;
    let (r, g, b) = match (h / 60.0) as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    [((r + m) * 255.0) as u8, ((g + m) * 255.0) as u8, ((b + m) * 255.0) as u8]
}
