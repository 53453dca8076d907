//! BSP back-to-front: the far child of every node first, each leaf's faces overwriting what is
//! behind. Within a (convex) leaf, faces whose plane faces the eye lie behind the ones that do
//! not, so those go first: exact with or without back-face culling, at the cost of overdraw.

use super::super::faces::{covered_pixels, draw_face, face_visible, Frame};
use super::super::framebuffer::Framebuffer;
use super::super::options::FrameStats;
use super::super::raster::RasterScratch;
use super::super::walk::{walk, LeafVisitor, Order};
use super::super::writers::{with_sink_flags, OverSink};
use super::Scratch;

pub(crate) fn render(frame: &Frame, scratch: &mut Scratch, fb: &mut Framebuffer, stats: &mut FrameStats) {
    with_sink_flags!(frame.options, overwrite, frame, scratch, fb, stats);
    stats.pixels_covered = covered_pixels(fb);
}

struct Painter<'a, 'f, const IDS: bool, const COUNT: bool> {
    frame: &'a Frame<'f>,
    raster: &'a mut RasterScratch,
    sink: OverSink<'a, IDS, COUNT>,
}

impl<const IDS: bool, const COUNT: bool> LeafVisitor for Painter<'_, '_, IDS, COUNT> {
    fn leaf(&mut self, leaf: usize, mask: u8, stats: &mut FrameStats) {
        let level = &self.frame.scene.level;
        let l = &level.leaves[leaf];
        let faces = l.first_face as usize..(l.first_face + l.face_count) as usize;
        for facing in [true, false] {
            for fi in faces.clone() {
                let d = level.planes[level.faces[fi].plane as usize].distance(self.frame.view.origin);
                if (d > 0.0) == facing
                    && face_visible(self.frame, fi, mask, stats)
                    && draw_face(self.raster, self.frame, fi, &mut self.sink, stats)
                {
                    stats.faces_drawn += 1;
                }
            }
        }
    }
}

fn overwrite<const IDS: bool, const COUNT: bool>(
    frame: &Frame,
    scratch: &mut Scratch,
    fb: &mut Framebuffer,
    stats: &mut FrameStats,
) {
    let mut painter = Painter::<IDS, COUNT> { frame, raster: &mut scratch.raster, sink: OverSink::new(fb) };
    walk(frame, Order::BackToFront, &mut scratch.walk, stats, &mut painter);
    stats.pixels_written = painter.sink.pixels;
    stats.wall_columns = painter.sink.columns_computed();
}
