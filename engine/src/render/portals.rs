//! Portal culling: from the camera's leaf, flood through the portals whose far side the eye can
//! see, each time narrowing the screen rectangle to the portal's projected bounds. A leaf is
//! drawn only if some chain of portals reaches it with a non-empty rectangle. Conservative: the
//! bounds of a chain's projected portals contain the intersection of the portals, which is all
//! of the leaf a line of sight through that chain can reach. Needs no precomputed PVS.

use super::camera::View;
use super::FrameStats;
use crate::level::Level;

/// Rectangles are `[x0, y0, x1, y1]` in whole pixels, `x0 >= x1` meaning empty.
const EMPTY: [i32; 4] = [i32::MAX, i32::MAX, i32::MIN, i32::MIN];

/// Fill `rects` (one per leaf) with the union of the rectangles each leaf was reached with.
pub(crate) fn flood(
    level: &Level,
    view: &View,
    start: usize,
    rects: &mut Vec<[i32; 4]>,
    stack: &mut Vec<(u32, [i32; 4])>,
    stats: &mut FrameStats,
) {
    rects.clear();
    rects.resize(level.leaves.len(), EMPTY);
    let full = [0, 0, view.width as i32, view.height as i32];
    rects[start] = full;
    stats.leaves_reached_portals = 1;
    stack.clear();
    stack.push((start as u32, full));
    while let Some((l, r)) = stack.pop() {
        for &pid in level.leaf_portal_ids(l) {
            stats.portals_tested += 1;
            let p = &level.portals[pid as usize];
            let (other, sign) = if p.leaves[0] == l { (p.leaves[1], 1.0) } else { (p.leaves[0], -1.0) };
            if !level.leaves[other as usize].contents.is_open() {
                continue;
            }
            // The eye must be on this leaf's side of the portal to look through it.
            let d = level.planes[p.plane as usize].distance(view.origin) * sign;
            if d < -1e-6 {
                continue;
            }
            let next = if d <= view.near {
                // Too close to narrow (the portal may be cut by the near plane): keep the rectangle.
                r
            } else {
                match project_bounds(level, view, p) {
                    None => r,
                    Some(b) => [r[0].max(b[0]), r[1].max(b[1]), r[2].min(b[2]), r[3].min(b[3])],
                }
            };
            if next[0] >= next[2] || next[1] >= next[3] {
                continue;
            }
            let have = &mut rects[other as usize];
            if have[0] <= next[0] && have[1] <= next[1] && have[2] >= next[2] && have[3] >= next[3] {
                continue;
            }
            if have[0] >= have[2] {
                stats.leaves_reached_portals += 1;
            }
            // Go on with the union, not just the new rectangle: a later, smaller arrival is
            // skipped above only because the union already covers it, so the union is what
            // must have been propagated (rectangles only grow, in whole pixels: it ends).
            *have = [have[0].min(next[0]), have[1].min(next[1]), have[2].max(next[2]), have[3].max(next[3])];
            stack.push((other, *have));
        }
    }
}

/// The pixel bounds (one pixel of margin) of a portal's projection, or `None` if part of it lies
/// behind the near plane (then it cannot narrow anything).
fn project_bounds(level: &Level, view: &View, p: &crate::level::Portal) -> Option<[i32; 4]> {
    let (mut x0, mut y0, mut x1, mut y1) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for q in level.portal_points(p) {
        let v = view.to_view(q);
        if v.z < view.near {
            return None;
        }
        let (sx, sy) = view.project(v);
        x0 = x0.min(sx);
        y0 = y0.min(sy);
        x1 = x1.max(sx);
        y1 = y1.max(sy);
    }
    if !(x0.is_finite() && y1.is_finite()) {
        return None;
    }
    let clamp = |v: f64| v.clamp(-1.0e6, 1.0e6) as i32;
    Some([clamp(x0.floor()) - 1, clamp(y0.floor()) - 1, clamp(x1.ceil()) + 1, clamp(y1.ceil()) + 1])
}
