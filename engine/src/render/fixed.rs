//! The number steps the pixel rows share: floors without a libm call, 16.16 fixed point, the
//! remainder by multiplication, and Quake's turbulence.

/// `floor(x)` as an integer without a libm call (baseline x86-64 has no `roundss`).
#[inline(always)]
pub(crate) fn floor_i(x: f32) -> i32 {
    let t = x as i32;
    t - i32::from(x < t as f32)
}

/// Quake's `turbsin`: 8·sin over 256 steps of a turn.
pub(super) fn turb(a: f32) -> f32 {
    8.0 * (a * (std::f32::consts::TAU / 256.0)).sin()
}

/// `floor(x)` for `|x| < 2²²` by the float-magic rounding of `x − ½` (ties to even: an exact
/// integer may land one below, the same in every method); outside that range an arbitrary
/// integer, which every caller masks or clamps. No saturating conversion in the inner loop.
#[inline(always)]
pub(super) fn fast_floor(x: f32) -> i32 {
    ((x - 0.5 + 12_582_912.0).to_bits() as i32).wrapping_sub(0x4B40_0000)
}

/// `x` in 16.16 fixed point, rounded down (saturating far outside any texture).
#[inline(always)]
pub(super) fn fixed(x: f64) -> i64 {
    let t = x * 65536.0;
    let i = t as i64;
    i - i64::from(i as f64 > t)
}

/// [`fastmod`]'s multiplier for divisor `h` (`h ≥ 1`).
#[must_use]
pub(super) fn fastmod_multiplier(h: u32) -> u64 {
    (u64::MAX / u64::from(h.max(1))).wrapping_add(1)
}

/// `n mod h` for every 32-bit `n`, given `m = fastmod_multiplier(h)` (Lemire, Kaser and Kurz,
/// "Faster remainder by direct computation", 2019): two multiplies instead of a divide.
#[inline(always)]
pub(super) fn fastmod(n: u32, m: u64, h: u32) -> u32 {
    ((u128::from(m.wrapping_mul(u64::from(n))) * u128::from(h)) >> 64) as u32
}
