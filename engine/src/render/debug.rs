//! Debug views drawn from a finished frame: the overdraw heat map (how often each pixel was
//! written) and the cell view (each pixel in the colour of the leaf its face bounds).

use super::{Framebuffer, Scene};

/// Heat colours for 0, 1, 2, ... writes (black, blue, green, yellow, orange, red, white).
const HEAT: [u32; 7] = [0x0000_0000, 0x0020_40C0, 0x0020_A040, 0x00D0_D020, 0x00F0_8010, 0x00E0_2010, 0x00FF_FFFF];

/// Replace the colours with the write counts as heat (needs `count_writes`).
pub fn overdraw_heat(fb: &mut Framebuffer) {
    if fb.writes.len() != fb.color.len() {
        return;
    }
    for (c, &w) in fb.color.iter_mut().zip(&fb.writes) {
        *c = HEAT[(w as usize).min(HEAT.len() - 1)];
    }
}

/// Replace the colours with a colour per leaf, shaded by the original brightness (needs ids).
pub fn cell_view(scene: &Scene, fb: &mut Framebuffer) {
    let level = &scene.level;
    for (c, &id) in fb.color.iter_mut().zip(&fb.ids) {
        if id == 0 {
            continue;
        }
        let leaf = level.faces[(id - 1) as usize].leaf;
        let mut h = leaf.wrapping_mul(0x9E37_79B9) ^ 0x5bd1_e995;
        h ^= h >> 15;
        let base = [(h & 0xFF) | 0x40, ((h >> 8) & 0xFF) | 0x40, ((h >> 16) & 0xFF) | 0x40];
        let [r, g, b] = super::shade::unpack(*c);
        let lum = (u32::from(r) * 3 + u32::from(g) * 6 + u32::from(b)) / 10;
        let k = 96 + lum.min(255) * 160 / 255;
        *c = super::shade::pack(base.map(|v| ((v * k / 255).min(255)) as u8));
    }
}
