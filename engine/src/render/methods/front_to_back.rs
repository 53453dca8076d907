//! Front-to-back: walk the BSP nearest child first, draw each leaf's faces through the coverage
//! buffer (each pixel written once), skip subtrees and faces whose screen rectangle is already
//! covered, and stop once the screen is full. The pixels nothing covered get the background
//! afterwards (the frame is not cleared up front).

use super::super::faces::{draw_face, face_visible, occluded, Frame};
use super::super::framebuffer::{Framebuffer, BACKGROUND};
use super::super::options::FrameStats;
use super::super::raster::RasterScratch;
use super::super::walk::{walk, LeafVisitor, Order};
use super::super::writers::{with_sink_flags, CoverSink};
use super::super::View;
use super::Scratch;
use crate::geom::Aabb;

pub(crate) fn render(frame: &Frame, scratch: &mut Scratch, fb: &mut Framebuffer, stats: &mut FrameStats) {
    with_sink_flags!(frame.options, covered, frame, scratch, fb, stats);
    stats.pixels_covered = stats.pixels_written;
}

struct Cover<'a, 'f, const IDS: bool, const COUNT: bool> {
    frame: &'a Frame<'f>,
    raster: &'a mut RasterScratch,
    sink: CoverSink<'a, IDS, COUNT>,
}

impl<const IDS: bool, const COUNT: bool> LeafVisitor for Cover<'_, '_, IDS, COUNT> {
    fn done(&self) -> bool {
        self.sink.coverage.is_full()
    }

    /// Everything drawn so far is nearer than this subtree (BSP order), so if the screen
    /// rectangle of its bounds is already covered, nothing in it can show.
    fn prune(&mut self, view: &View, bounds: &Aabb, stats: &mut FrameStats) -> bool {
        let hidden = occluded(view, bounds, self.sink.coverage);
        stats.nodes_culled_occlusion += u64::from(hidden);
        hidden
    }

    fn leaf(&mut self, leaf: usize, mask: u8, stats: &mut FrameStats) {
        let (scene, view) = (self.frame.scene, self.frame.view);
        let l = &scene.level.leaves[leaf];
        for fi in l.first_face as usize..(l.first_face + l.face_count) as usize {
            if !face_visible(self.frame, fi, mask, stats) {
                continue;
            }
            // A face whose screen rectangle is already covered cannot show (BSP order).
            if occluded(view, scene.face_bounds(fi), self.sink.coverage) {
                stats.faces_culled_occlusion += 1;
                continue;
            }
            if draw_face(self.raster, self.frame, fi, &mut self.sink, stats) {
                stats.faces_drawn += 1;
            }
        }
    }
}

fn covered<const IDS: bool, const COUNT: bool>(
    frame: &Frame,
    scratch: &mut Scratch,
    fb: &mut Framebuffer,
    stats: &mut FrameStats,
) {
    let mut coverage = std::mem::take(&mut scratch.coverage);
    coverage.reset(fb.width, fb.height);
    let mut cover = Cover::<IDS, COUNT> {
        frame,
        raster: &mut scratch.raster,
        sink: CoverSink::new(fb, &mut coverage, &mut scratch.columns),
    };
    walk(frame, Order::FrontToBack, &mut scratch.walk, stats, &mut cover);
    stats.pixels_written = cover.sink.pixels;
    stats.wall_columns = cover.sink.columns_computed();
    if !coverage.is_full() {
        let w = fb.width;
        coverage.for_each_gap(|y, x0, x1| {
            fb.color[y * w + x0..y * w + x1].fill(BACKGROUND);
            fb.depth[y * w + x0..y * w + x1].fill(0.0);
        });
    }
    scratch.coverage = coverage;
}
