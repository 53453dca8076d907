//! Debug views drawn from a finished frame: the overdraw heat map (how often each pixel was
//! written), the cell view (each pixel in the colour of the leaf its face bounds), the PVS view
//! (faces in a cluster's PVS tinted green, the rest red) and 3D polylines such as a leak's
//! pointfile.

use glam::DVec3;

use super::{Framebuffer, Scene, View};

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

/// Tint each pixel by whether its face's cluster is in `cluster`'s PVS: green in it, red not
/// (rendered without PVS culling, this shows what the PVS admits from where it was taken).
pub fn pvs_view(scene: &Scene, fb: &mut Framebuffer, cluster: u32) {
    let level = &scene.level;
    for (c, &id) in fb.color.iter_mut().zip(&fb.ids) {
        if id == 0 {
            continue;
        }
        let leaf = level.faces[(id - 1) as usize].leaf as usize;
        let to = level.leaves.get(leaf).map_or(u32::MAX, |l| l.cluster);
        let visible = to != u32::MAX && level.cluster_visible(cluster, to);
        let [r, g, b] = super::shade::unpack(*c);
        let lum = (u32::from(r) * 3 + u32::from(g) * 6 + u32::from(b)) / 10;
        let k = (64 + lum.min(255) * 191 / 255) as u8;
        *c = super::shade::pack(if visible { [k / 4, k, k / 4] } else { [k, k / 5, k / 5] });
    }
}

/// Draw a 3D polyline (clipped at the near plane): solid where it is in front of the drawn
/// surfaces, dotted where it is behind them, so a leak path shows through walls.
pub fn polyline(fb: &mut Framebuffer, view: &View, points: &[DVec3], colour: u32) {
    let near = view.near.max(1e-3);
    for seg in points.windows(2) {
        let (mut a, mut b) = (view.to_view(seg[0]), view.to_view(seg[1]));
        if a.z < near && b.z < near {
            continue;
        }
        if a.z < near {
            a = a + (b - a) * ((near - a.z) / (b.z - a.z));
        } else if b.z < near {
            b = b + (a - b) * ((near - b.z) / (a.z - b.z));
        }
        let (pa, pb) = (view.project(a), view.project(b));
        let (wa, wb) = (1.0 / a.z, 1.0 / b.z);
        let steps = (pb.0 - pa.0).abs().max((pb.1 - pa.1).abs()).ceil().min(8192.0) as usize;
        for i in 0..=steps {
            let t = if steps == 0 { 0.0 } else { i as f64 / steps as f64 };
            let (x, y) = (pa.0 + (pb.0 - pa.0) * t, pa.1 + (pb.1 - pa.1) * t);
            if x < 0.0 || y < 0.0 || x >= fb.width as f64 || y >= fb.height as f64 {
                continue;
            }
            let k = y as usize * fb.width + x as usize;
            // Inverse depth interpolates linearly on screen.
            let w = wa + (wb - wa) * t;
            let in_front = f64::from(fb.depth[k]) <= w * (1.0 + 1e-6);
            if in_front || i % 3 == 0 {
                fb.color[k] = colour;
            }
        }
    }
}
