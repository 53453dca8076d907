//! The software framebuffer: colour (`0x00RRGGBB`), inverse depth, face ids and a write counter.

use std::path::Path;

use super::shade::unpack;

/// Colour of pixels no face covers.
pub const BACKGROUND: u32 = 0x0010_1018;

/// A colour step a viewer notices: channels differing by more than this (of 255, about 5 %)
/// count as a visible colour difference in [`FrameDiff::colour`]. One light band of the props'
/// shading is about a third of it; a change of face or of fog step is more.
pub const COLOUR_TOLERANCE: u32 = 12;

/// How two frames of the same view differ, as fractions of the pixels.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameDiff {
    /// A different surface is visible (face or prop id; both frames need the ids).
    pub coverage: f64,
    /// Colour differs by more than [`COLOUR_TOLERANCE`] in some channel.
    pub colour: f64,
    /// Colour differs at all.
    pub exact: f64,
}

#[derive(Clone, Debug, Default)]
pub struct Framebuffer {
    pub width: usize,
    pub height: usize,
    pub color: Vec<u32>,
    /// Inverse depth `1/z` of the visible surface (0 = nothing).
    pub depth: Vec<f32>,
    /// Visible face index + 1 (0 = nothing).
    pub ids: Vec<u32>,
    /// How many times each pixel was written this frame (kept only when counting is on).
    pub writes: Vec<u16>,
    /// Depth keys of the quantised depth formats (larger = nearer; used only by them).
    pub zkeys: Vec<u32>,
}

impl Framebuffer {
    /// How this frame differs from `other` (the same size).
    #[must_use]
    pub fn diff(&self, other: &Framebuffer) -> FrameDiff {
        let n = self.color.len().max(1) as f64;
        let coverage = self.ids.iter().zip(&other.ids).filter(|(a, b)| a != b).count();
        let (mut colour, mut exact) = (0usize, 0usize);
        for (&a, &b) in self.color.iter().zip(&other.color) {
            if a != b {
                exact += 1;
                let d = |s: u32| ((a >> s) & 255).abs_diff((b >> s) & 255);
                colour += usize::from(d(0).max(d(8)).max(d(16)) > COLOUR_TOLERANCE);
            }
        }
        FrameDiff { coverage: coverage as f64 / n, colour: colour as f64 / n, exact: exact as f64 / n }
    }

    #[must_use]
    pub fn new(width: usize, height: usize) -> Self {
        let mut fb = Self::default();
        fb.resize(width, height);
        fb
    }

    pub fn resize(&mut self, width: usize, height: usize) {
        let n = width * height;
        self.width = width;
        self.height = height;
        self.color.resize(n, BACKGROUND);
        self.depth.resize(n, 0.0);
        self.ids.resize(n, 0);
    }

    /// Clear for a new frame. `count_writes` sizes and clears the write counter.
    pub fn clear(&mut self, count_writes: bool) {
        self.color.fill(BACKGROUND);
        self.depth.fill(0.0);
        self.ids.fill(0);
        if count_writes {
            self.writes.resize(self.width * self.height, 0);
            self.writes.fill(0);
        }
    }

    /// Clear what a front-to-back frame does not overwrite itself: it writes colour and depth
    /// of every pixel it covers and clears the rest from its coverage buffer afterwards, so only
    /// the ids (when recorded) and the write counter are cleared here.
    pub fn clear_except_covered(&mut self, write_ids: bool, count_writes: bool) {
        if write_ids {
            self.ids.fill(0);
        }
        if count_writes {
            self.writes.resize(self.width * self.height, 0);
            self.writes.fill(0);
        }
    }

    /// RGB bytes, row by row.
    #[must_use]
    pub fn rgb_bytes(&self) -> Vec<u8> {
        self.color.iter().flat_map(|&c| unpack(c)).collect()
    }

    /// Encode as PNG.
    pub fn encode_png(&self) -> Result<Vec<u8>, image::ImageError> {
        encode_png_rgb(&self.rgb_bytes(), self.width, self.height)
    }

    /// Write a PNG atomically, as `policy` allows.
    pub fn save_png(&self, path: &Path, policy: crate::atomic::WritePolicy) -> Result<(), crate::Error> {
        let bytes = self.encode_png().map_err(|e| crate::Error::Image(e.to_string()))?;
        crate::atomic::write(path, &bytes, policy)?;
        Ok(())
    }
}

/// Encode RGB8 pixels as a PNG.
pub fn encode_png_rgb(rgb: &[u8], width: usize, height: usize) -> Result<Vec<u8>, image::ImageError> {
    use image::ImageEncoder;
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out).write_image(
        rgb,
        width as u32,
        height as u32,
        image::ExtendedColorType::Rgb8,
    )?;
    Ok(out)
}
