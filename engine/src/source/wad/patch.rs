//! Doom's picture format (patches, sprites): a picture drawn column by column into an 8-bit
//! canvas. Used by the wall textures' composition (`textures`) and the sprites (`sprites`), so
//! neither reaches into the other.

/// A little-endian `i16` at `o`, if the bytes are there.
pub(super) fn rd_i16(b: &[u8], o: usize) -> Option<i16> {
    Some(i16::from_le_bytes([*b.get(o)?, *b.get(o + 1)?]))
}

/// A little-endian `i32` at `o`, if the bytes are there.
pub(super) fn rd_i32(b: &[u8], o: usize) -> Option<i32> {
    Some(i32::from_le_bytes([*b.get(o)?, *b.get(o + 1)?, *b.get(o + 2)?, *b.get(o + 3)?]))
}

/// Draw a picture-format patch at `(ox, oy)` into a `w`×`h` canvas, clipped. Tall patches (a
/// post's top not below the previous one's: the offset is relative) are read as the ports do.
pub(super) fn draw(d: &[u8], ox: i32, oy: i32, canvas: &mut [u8], w: usize, h: usize) {
    draw_masked(d, ox, oy, canvas, None, w, h);
}

/// [`draw`], marking the pixels drawn in `mask` when given.
pub(super) fn draw_masked(
    d: &[u8],
    ox: i32,
    oy: i32,
    canvas: &mut [u8],
    mut mask: Option<&mut [u8]>,
    w: usize,
    h: usize,
) {
    let Some(pw) = rd_i16(d, 0) else { return };
    for x in 0..pw.max(0) as usize {
        let cx = ox + x as i32;
        let Some(col) = rd_i32(d, 8 + 4 * x) else { break };
        if cx < 0 || cx >= w as i32 {
            continue;
        }
        let mut p = col.max(0) as usize;
        let mut top = -1i32;
        let mut posts = 0;
        while let Some(&delta) = d.get(p) {
            if delta == 0xFF || posts > 1024 {
                break;
            }
            let delta = i32::from(delta);
            top = if delta <= top { top + delta } else { delta };
            let Some(&len) = d.get(p + 1) else { break };
            let Some(px) = d.get(p + 3..p + 3 + len as usize) else { break };
            for (i, &c) in px.iter().enumerate() {
                let y = oy + top + i as i32;
                if y >= 0 && (y as usize) < h {
                    canvas[y as usize * w + cx as usize] = c;
                    if let Some(m) = mask.as_deref_mut() {
                        m[y as usize * w + cx as usize] = 1;
                    }
                }
            }
            p += len as usize + 4;
            posts += 1;
        }
    }
}
