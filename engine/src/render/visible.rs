//! Stage 2 of a frame: which leaves may be drawn at all. The PVS row of the camera's cluster
//! and/or the leaves the portal flood reached, decided once per frame before any traversal;
//! every method and the props pass ask the same filter. Off stages admit everything (also with
//! no PVS in the level, or the camera in solid).

use super::camera::View;
use super::options::{FrameStats, RenderOptions};
use super::portals;
use crate::level::Level;

/// The leaves this frame may draw, and the buffers it was decided in (kept between frames).
#[derive(Default)]
pub(crate) struct LeafFilter {
    /// The camera cluster's decompressed PVS row.
    row: Vec<u8>,
    pvs_on: bool,
    /// Per leaf, the screen rectangle it was reached with (`x0 >= x1`: not reached).
    rects: Vec<[i32; 4]>,
    stack: Vec<(u32, [i32; 4])>,
    portals_on: bool,
}

impl LeafFilter {
    /// Decide this frame's leaves: decompress the camera cluster's row, run the portal flood.
    pub fn decide(&mut self, level: &Level, view: &View, options: &RenderOptions, stats: &mut FrameStats) {
        let leaf = level.point_leaf(view.origin) as usize;
        self.pvs_on = options.cull.pvs
            && level.pvs.as_ref().is_some_and(|pvs| {
                let c = level.leaves[leaf].cluster;
                c != u32::MAX && pvs.row_into(c, &mut self.row)
            });
        // A level without portals is not portal culled: the flood would stop at the camera's
        // leaf. (Every compiled level has them where it has two open leaves, and a level read
        // from a Quake BSP has the portals made from its tree.)
        self.portals_on =
            options.cull.portals && !level.portals.is_empty() && level.leaves[leaf].contents.is_open() && {
                let t = std::time::Instant::now();
                portals::flood(level, view, leaf, &mut self.rects, &mut self.stack, stats);
                stats.portal_ms = t.elapsed().as_secs_f64() * 1e3;
                true
            };
    }

    /// Is cluster `c` in the camera's PVS (true when PVS culling is off)?
    #[inline]
    #[must_use]
    pub fn cluster_admitted(&self, c: u32) -> bool {
        !self.pvs_on || {
            let c = c as usize;
            c != u32::MAX as usize && self.row.get(c >> 3).is_some_and(|b| b >> (c & 7) & 1 != 0)
        }
    }

    /// Whether PVS culling is in force this frame.
    #[must_use]
    pub fn pvs_on(&self) -> bool {
        self.pvs_on
    }

    /// Is leaf `leaf` (holding `faces` faces) admitted? Counts what each stage rules out.
    #[inline]
    pub fn admits(&self, level: &Level, leaf: usize, stats: &mut FrameStats, faces: u64) -> bool {
        if self.pvs_on && !self.cluster_admitted(level.leaves[leaf].cluster) {
            stats.leaves_culled_pvs += 1;
            stats.faces_culled_pvs += faces;
            return false;
        }
        if self.portals_on {
            let r = self.rects[leaf];
            if r[0] >= r[2] || r[1] >= r[3] {
                stats.leaves_culled_portals += 1;
                stats.faces_culled_portals += faces;
                return false;
            }
        }
        true
    }
}
