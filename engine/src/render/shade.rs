//! Flat shading: a face's colour is its material colour times its light, dimmed with distance.
//!
//! The colour of a pixel is a pure function of (face, inverse depth `w`): every method — the
//! rasterizers and the ray caster — calls [`ramp_index`] on the same `w`, so exact methods agree
//! to the bit. Colours come from a per-(material, light, orientation) ramp of [`RAMP_LEN`]
//! entries indexed by the float bits of `w` (8 steps per octave of distance): one shift and one
//! load per pixel, no divide.

/// Entries per ramp: 16 octaves of distance (1 to 65,536 units) × 8 steps.
pub const RAMP_LEN: usize = 128;
/// Steps per octave = 2^RAMP_MANTISSA_BITS.
const RAMP_MANTISSA_BITS: u32 = 3;
/// Biased exponent·8 of w = 2^-16 (z = 65,536), the farthest entry.
const RAMP_BASE: i32 = (127 - 16) << RAMP_MANTISSA_BITS;

/// Ramp entry for an inverse depth `w` (larger = nearer).
#[inline(always)]
#[must_use]
pub fn ramp_index(w: f32) -> usize {
    let k = (w.to_bits() >> (23 - RAMP_MANTISSA_BITS)) as i32 - RAMP_BASE;
    k.clamp(0, RAMP_LEN as i32 - 1) as usize
}

/// Distance (z) at the middle of ramp entry `i`.
fn entry_distance(i: usize) -> f64 {
    let k = (i as i32 + RAMP_BASE) as f64 + 0.5;
    let log2w = k / f64::from(1u32 << RAMP_MANTISSA_BITS) - 127.0;
    1.0 / log2w.exp2()
}

/// Pack 8-bit RGB as `0x00RRGGBB` (softbuffer's layout).
#[inline]
#[must_use]
pub fn pack(rgb: [u8; 3]) -> u32 {
    (u32::from(rgb[0]) << 16) | (u32::from(rgb[1]) << 8) | u32::from(rgb[2])
}

#[must_use]
pub fn unpack(c: u32) -> [u8; 3] {
    [(c >> 16) as u8, (c >> 8) as u8, c as u8]
}

/// Build a ramp: `colour` at light level `light` (0–255), scaled by `contrast`, dimming with
/// distance like Doom's diminished lighting (darker sectors fade sooner). `fullbright` skips dimming.
#[must_use]
pub fn build_ramp(colour: [u8; 3], light: u8, contrast: f64, fullbright: bool) -> [u32; RAMP_LEN] {
    let mut ramp = [0u32; RAMP_LEN];
    let l = f64::from(light) / 255.0;
    for (i, e) in ramp.iter_mut().enumerate() {
        let b = if fullbright {
            1.0
        } else {
            let z = entry_distance(i);
            // Brighter sectors keep their light further out.
            let reach = 160.0 + 1400.0 * l * l;
            let fade = 1.0 / (1.0 + z / reach);
            (l.powf(0.6) * (0.5 + 0.9 * fade) * contrast).clamp(0.04, 1.0)
        };
        let c = colour.map(|v| (f64::from(v) * b).round().clamp(0.0, 255.0) as u8);
        *e = pack(c);
    }
    ramp
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_index_is_monotone_in_depth_and_covers_the_range() {
        assert_eq!(ramp_index(1.0 / 100_000.0), 0);
        assert_eq!(ramp_index(2.0), RAMP_LEN - 1);
        let mut last = 0;
        for z in (1..60000).step_by(7) {
            let i = ramp_index(1.0 / z as f32);
            assert!(i < RAMP_LEN);
            if z > 1 {
                assert!(i <= last, "nearer must not be darker index-wise");
            }
            last = i;
        }
        // Entry distances fall within their octave step.
        let i = ramp_index(1.0 / 300.0);
        let z = entry_distance(i);
        assert!(z > 300.0 / 1.1 && z < 300.0 * 1.1, "{z}");
    }

    #[test]
    fn far_is_darker_than_near() {
        let r = build_ramp([200, 100, 50], 160, 1.0, false);
        let near = unpack(r[ramp_index(1.0 / 50.0)]);
        let far = unpack(r[ramp_index(1.0 / 3000.0)]);
        assert!(near[0] > far[0]);
    }
}
