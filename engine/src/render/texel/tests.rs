//! The texel rows' exactness: the column cache, the fixed-point flats and walls, the checks.

use super::*;
use crate::render::skin::WALL_V_SHIFT;

/// A 64x64 texture seen as a wall: `u·w` constant down the screen (`u[1] = 0`), a light
/// table by scale, 32 light rows.
fn wall_shade<'a>(pixels: &'a [u8], light: &'a [u8; LIGHT_TABLE], lut: &'a [u32]) -> TexShade<'a> {
    TexShade {
        u: [0.37, 0.0, 3.1],
        v: [0.011, 0.29, -1.7],
        pixels,
        width: 64,
        height: 64.0,
        inv_height: 1.0 / 64.0,
        hmax: 63,
        hmod: fastmod_multiplier(64),
        mask: 63,
        wrap: 64.0,
        inv_wrap: 1.0 / 64.0,
        wmax: 63,
        masked_columns: true,
        shifts_rows: shifts_rows(64, 64, 63),
        light,
        kw: 4000.0,
        kz: 0.0,
        lut,
        v_shift: WALL_V_SHIFT,
        centre: (160, 100),
    }
    .checked()
}

#[test]
fn the_column_cache_gives_the_per_pixel_colours_and_computes_each_column_once() {
    let pixels: Vec<u8> = (0..64 * 64).map(|i| (i * 7 % 251) as u8).collect();
    let mut light = [0u8; LIGHT_TABLE];
    for (i, l) in light.iter_mut().enumerate() {
        *l = (i / 4) as u8;
    }
    let lut: Vec<u32> = (0..32 * 256).map(|i| (i as u32).wrapping_mul(2_654_435_761)).collect();
    let t = wall_shade(&pixels, &light, &lut);
    assert!(t.columns_constant());
    let (a, w_row) = (-0.000_13f32, 0.09f32);
    let mut cache = ColumnCache::default();
    cache.begin_frame(320);
    // Two disjoint runs, then rows that overlap both and the gap between.
    for (y, x0, x1) in [(10, 20, 60), (11, 200, 260), (12, 40, 230), (15, 255, 262), (13, 10, 300), (14, 10, 300)] {
        let row = t.row::<WRAP_MASKS, false, true>(y, w_row);
        let (mut colours, mut depths) = (vec![0u32; x1 - x0], vec![0f32; x1 - x0]);
        cache.draw::<WRAP_MASKS>(7, (&t, y), (w_row, a), (x0, x1), &mut colours, &mut depths);
        let col_row = cache.row(row);
        for x in x0..x1 {
            let xc = x as f32 + 0.5;
            let w = w_row + a * xc;
            assert_eq!(col_row.colour(x, xc, w), row.colour(x, xc, w), "row {y} column {x}");
            assert_eq!((colours[x - x0], depths[x - x0]), (row.colour(x, xc, w), w), "written, row {y} column {x}");
        }
    }
    assert_eq!(cache.computed, 290, "each of columns 10..300 computed once");
    // Columns shifted into the texel index (a power-of-two width) give the same colours.
    assert!(t.shifts_rows());
    let mut shifted = ColumnCache::default();
    shifted.begin_frame(320);
    for (y, x0, x1) in [(10, 20, 60), (12, 40, 230), (399, 0, 320), (0, 5, 300)] {
        let (mut colours, mut depths) = (vec![0u32; x1 - x0], vec![0f32; x1 - x0]);
        shifted.draw::<WRAP_SHIFT>(7, (&t, y), (w_row, a), (x0, x1), &mut colours, &mut depths);
        let row = t.row::<WRAP_MASKS, false, true>(y, w_row);
        for x in x0..x1 {
            let xc = x as f32 + 0.5;
            assert_eq!(colours[x - x0], row.colour(x, xc, w_row + a * xc), "shifted, row {y} column {x}");
        }
    }
    // Another face takes a new stamp; so does a new frame, and a stamp that wraps around.
    let row = t.row::<WRAP_MASKS, false, true>(0, w_row);
    cache.fill(8, &row, w_row, a, 0, 5);
    assert_eq!(cache.computed, 295);
    // Columns 10..300 still hold face 7's stamp, 2; after the wrap the next face's stamp is
    // 2 again, so only clearing the stamps keeps them from passing as valid.
    cache.stamp = u32::MAX;
    cache.begin_frame(320);
    cache.fill(8, &row, w_row, a, 10, 15);
    cache.fill(8, &row, w_row, a, 10, 15);
    assert_eq!((cache.computed, cache.stamp), (5, 2));
}

/// The columns are keyed by the texels too: one face id painted with another texture (a
/// narrower one here) computes its columns again, so the unchecked reads of `draw` only
/// ever see columns computed for the texels they read.
#[test]
fn the_column_cache_recomputes_columns_for_other_texels() {
    let wide: Vec<u8> = (0..64 * 64).map(|i| (i % 251) as u8).collect();
    let narrow: Vec<u8> = (0..16 * 64).map(|i| (i % 13) as u8).collect();
    let light = [3u8; LIGHT_TABLE];
    let lut: Vec<u32> = (0..LIGHT_ROWS as u32 * 256).collect();
    let t = wall_shade(&wide, &light, &lut);
    let u =
        TexShade { pixels: &narrow, width: 16, mask: 15, wrap: 16.0, inv_wrap: 1.0 / 16.0, wmax: 15, ..t }.checked();
    let (a, w_row) = (-0.000_13f32, 0.09f32);
    let mut cache = ColumnCache::default();
    cache.begin_frame(320);
    let (mut colours, mut depths) = (vec![0u32; 100], vec![0f32; 100]);
    cache.draw::<WRAP_MASKS>(5, (&t, 20), (w_row, a), (100, 200), &mut colours, &mut depths);
    assert_eq!(cache.computed, 100);
    cache.draw::<WRAP_MASKS>(5, (&u, 20), (w_row, a), (100, 200), &mut colours, &mut depths);
    let row = u.row::<WRAP_MASKS, false, true>(20, w_row);
    assert_eq!(cache.computed, 200, "the same face with other texels");
    for (k, &c) in colours.iter().enumerate() {
        let xc = (100 + k) as f32 + 0.5;
        assert_eq!(c, row.colour(100 + k, xc, w_row + a * xc), "column {}", 100 + k);
    }
}

/// A shade whose texels or colour rows are fewer than its rows may index is refused.
#[test]
#[should_panic(expected = "out of its texels' bounds")]
fn a_shade_beyond_its_texels_is_refused() {
    let pixels = vec![0u8; 64 * 63];
    let (light, lut) = ([0u8; LIGHT_TABLE], vec![0u32; LIGHT_ROWS * 256]);
    let _ = wall_shade(&pixels, &light, &lut);
}

#[test]
fn fastmod_is_the_remainder_and_fixed_rounds_down() {
    for h in (1..=300u32).chain([1 << 15, 65_535, 65_536]) {
        let m = fastmod_multiplier(h);
        for n in (0..2000u32).chain([u32::MAX, u32::MAX - 1, 1 << 31, 123_456_789]) {
            assert_eq!(fastmod(n, m, h), n % h, "{n} mod {h}");
        }
    }
    for (x, f) in [(1.0, 65_536), (-1.0, -65_536), (-1e-9, -1), (0.5 / 65_536.0, 0), (-2.75, -180_224)] {
        assert_eq!(fixed(x), f, "{x}");
    }
}

/// The fixed point `u` and `v` of floors and of wall columns are within a small, bounded
/// distance of the exact (f64) value: they pick the exact texel except where that value lies
/// within the bound of a texel edge.
#[test]
fn fixed_point_texels_are_the_exact_ones_away_from_texel_edges() {
    // Texels numbered by (row, column), so a texel read back names its row and column.
    let pixels: Vec<u8> = (0..64 * 64).map(|i| ((i / 64) * 4 % 64 + (i % 64) / 16) as u8).collect();
    let light = [0u8; LIGHT_TABLE];
    let lut: Vec<u32> = (0..LIGHT_ROWS as u32 * 256).collect();
    let mut t = wall_shade(&pixels, &light, &lut);
    let near_edge = |x: f64, tol: f64| (x - x.round()).abs() < tol;
    let (mut checked, mut near) = (0, 0);
    // A wall column: v down the column against (vrow(y) + av·xc)/w in f64.
    let (a, w_row) = (-0.000_13f32, 0.09f32);
    for y in [0usize, 37, 99, 100, 101, 160, 199, 399] {
        let row = t.row::<WRAP_MASKS, false, true>(y, w_row);
        for x in (0..320).step_by(7) {
            let xc = x as f32 + 0.5;
            let w = w_row + a * xc;
            let inv = 1.0 / w;
            let vrow = f64::from(t.v[2]) + f64::from(t.v[1]) * (y as f64 + 0.5 + f64::from(t.v_shift));
            let v = (vrow + f64::from(t.v[0]) * (f64::from(xc) + f64::from(U_SHIFT))) * f64::from(inv);
            let got = row.column_row(row.column_v(xc, inv));
            checked += 1;
            // |error| ≤ ½ + |y − centre| units of 2⁻¹⁶ (the rounded mid, the floored slope).
            if near_edge(v, (1.0 + (y as f64 - 100.0).abs()) / 65_536.0) {
                near += 1;
                continue;
            }
            assert_eq!(got, (v.floor() as i64).rem_euclid(64) as u32, "wall row {y} column {x}: v = {v}");
        }
    }
    // A floor row: u and v along the row against (urow + au·xc)/w in f64.
    t.u = [0.0031, 0.0007, -0.9];
    t.v = [-0.0017, 0.0011, 2.3];
    t.v_shift = 0.0;
    for y in [120usize, 150, 199] {
        let w_row = 0.002 + 0.0001 * y as f32;
        let row = t.row::<WRAP_MASKS, true, false>(y, w_row);
        assert!(t.shifts_rows());
        let shifted = t.row::<WRAP_SHIFT, true, false>(y, w_row);
        let inv = f64::from(1.0 / w_row);
        let yc = y as f64 + 0.5;
        for x in 0..320 {
            let xc = x as f64 + 0.5 + f64::from(U_SHIFT);
            let u = (f64::from(t.u[2]) + f64::from(t.u[1]) * yc + f64::from(t.u[0]) * xc) * inv;
            let v = (f64::from(t.v[2]) + f64::from(t.v[1]) * yc + f64::from(t.v[0]) * xc) * inv;
            checked += 1;
            // Rows shifted into place read the same texel as rows multiplied there.
            assert_eq!(shifted.floor_uv(x), row.floor_uv(x), "shifted, floor row {y} pixel {x}");
            let tol = (2.0 + (x as f64 - 160.0).abs()) / 65_536.0;
            if near_edge(u, tol) || near_edge(v, tol) {
                near += 1;
                continue;
            }
            let (col, r) = ((u.floor() as i64).rem_euclid(64), (v.floor() as i64).rem_euclid(64));
            assert_eq!(i64::from(row.floor_uv(x)), r * 4 % 64 + col / 16, "floor row {y} pixel {x}");
        }
    }
    assert!(near * 50 < checked, "{near} of {checked} pixels near a texel edge: the test checks too little");
}

#[test]
fn floor_is_exact_without_libm() {
    for x in [-2.5f32, -2.0, -0.5, 0.0, 0.25, 1.0, 7.999, -1e-7] {
        assert_eq!(floor_i(x), x.floor() as i32, "{x}");
    }
}
