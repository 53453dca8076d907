//! The interface between a face's paint and a span writer: [`RowColour`], a colour (and the
//! inverse depth) per pixel of one row, which every span writer and the ray cast call; and the
//! simplest paint, a flat face's ramp.

use super::shade::{ramp_index, RAMP_LEN};

/// A colour per pixel of one row, for a span writer's inner loop.
pub trait RowColour: Copy {
    /// The face's `w` is the same at every pixel of the row (its `a` is zero).
    const CONST_W: bool = false;

    /// The inverse depth of pixel `x` (centre `xc`) of a row whose `w` is `row + a·xc`: that,
    /// unless the paint holds the value already (`row + 0·xc` is `row`; a column cache holds
    /// its columns' `w`, the same bits).
    #[inline(always)]
    fn w(&self, _x: usize, xc: f32, row: f32, a: f32) -> f32 {
        if Self::CONST_W {
            row
        } else {
            row + a * xc
        }
    }
    /// The colour of pixel `x` (centre `xc = x + 0.5`) whose inverse depth is `w`.
    fn colour(&self, x: usize, xc: f32, w: f32) -> u32;
}

/// The ramp of a flat-coloured face.
#[derive(Clone, Copy)]
pub struct RampRow<'a>(pub &'a [u32; RAMP_LEN]);

impl RowColour for RampRow<'_> {
    #[inline(always)]
    fn colour(&self, _x: usize, _xc: f32, w: f32) -> u32 {
        self.0[ramp_index(w)]
    }
}
