//! Overlays drawn after the 3D frame: text (8×8 bitmap glyphs) and simple shapes.

use font8x8::legacy::BASIC_LEGACY;

use super::Framebuffer;

/// Draw `text` with its top-left corner at `(x, y)`, glyphs scaled by `scale`, with a one-pixel
/// dark shadow so it reads on any background. Characters outside ASCII are drawn as `?`.
pub fn draw_text(fb: &mut Framebuffer, x: usize, y: usize, scale: usize, colour: u32, text: &str) {
    let scale = scale.max(1);
    for (k, ch) in text.chars().enumerate() {
        let code = if ch.is_ascii() && !ch.is_ascii_control() { ch as usize } else { '?' as usize };
        let glyph = BASIC_LEGACY[code];
        let gx = x + k * 8 * scale;
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..8 {
                if bits & (1 << col) == 0 {
                    continue;
                }
                for sy in 0..scale {
                    for sx in 0..scale {
                        let px = gx + col * scale + sx;
                        let py = y + row * scale + sy;
                        put(fb, px + 1, py + 1, 0x0000_0000);
                        put(fb, px, py, colour);
                    }
                }
            }
        }
    }
}

/// Darken a rectangle (a backdrop for text).
pub fn shade_rect(fb: &mut Framebuffer, x0: usize, y0: usize, x1: usize, y1: usize) {
    for y in y0..y1.min(fb.height) {
        for x in x0..x1.min(fb.width) {
            let c = &mut fb.color[y * fb.width + x];
            *c = (*c >> 1) & 0x007F_7F7F;
        }
    }
}

#[inline]
fn put(fb: &mut Framebuffer, x: usize, y: usize, c: u32) {
    if x < fb.width && y < fb.height {
        fb.color[y * fb.width + x] = c;
    }
}

/// Width in pixels of `text` at `scale`.
#[must_use]
pub fn text_width(text: &str, scale: usize) -> usize {
    text.chars().count() * 8 * scale.max(1)
}
