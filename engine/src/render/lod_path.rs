//! LOD along a camera path, measured: one [`LodRun`] per τ follows the path frame by frame (its
//! renderer keeps each prop's level between frames, for hysteresis), and each frame reports its
//! statistics, its difference from the full-detail frame, and **popping**: what each level
//! switch of the frame changes alone (the frame drawn with the previous frame's levels, and
//! again with only that prop's new level), and all the frame's switches together.
//!
//! Used by the LOD benchmark (`cargo bench --bench lod`), `vischeck compare --lod-tau` and the
//! tests, so they all measure the same thing.

use super::framebuffer::FrameDiff;
use super::{Camera, Cull, FrameStats, Framebuffer, Method, PropShading, RenderOptions, Renderer, Scene};

/// The options every LOD measurement draws with: front-to-back with every culling stage, ids
/// recorded with the props' own ids (so a different prop or face counts as a coverage change).
#[must_use]
pub fn options(tau: f32) -> RenderOptions {
    shaded_options(tau, PropShading::Gouraud)
}

/// [`options`] with props shaded by `shading`.
#[must_use]
pub fn shaded_options(tau: f32, shading: PropShading) -> RenderOptions {
    RenderOptions {
        prop_shading: shading,
        method: Method::FrontToBack,
        cull: Cull::ALL,
        lod_tau: tau,
        write_ids: true,
        prop_ids: true,
        ..RenderOptions::default()
    }
}

/// What one frame of a [`LodRun`] measured.
#[derive(Clone, Debug, Default)]
pub struct LodFrame {
    /// The (last of the timed) frame's statistics; `time_ms` is the fastest of the repeats.
    pub stats: FrameStats,
    /// Against the full-detail frame.
    pub error: FrameDiff,
    /// (prop, what its switch alone changed), for each prop whose level changed this frame.
    pub switches: Vec<(usize, FrameDiff)>,
    /// What all this frame's switches changed together (`None`: no switch).
    pub frame_pop: Option<FrameDiff>,
}

/// One τ along a path.
pub struct LodRun {
    pub tau: f32,
    /// How props are shaded (the full-detail frame it is measured against must be shaded alike).
    pub shading: PropShading,
    renderer: Renderer,
    fb: Framebuffer,
    held: Framebuffer,
    single: Framebuffer,
    previous: Option<Vec<u32>>,
}

impl LodRun {
    #[must_use]
    pub fn new(tau: f32, width: usize, height: usize) -> Self {
        Self::shaded(tau, PropShading::Gouraud, width, height)
    }

    /// A run with props shaded by `shading`.
    #[must_use]
    pub fn shaded(tau: f32, shading: PropShading, width: usize, height: usize) -> Self {
        Self {
            tau,
            shading,
            renderer: Renderer::new(),
            fb: Framebuffer::new(width, height),
            held: Framebuffer::new(width, height),
            single: Framebuffer::new(width, height),
            previous: None,
        }
    }

    /// The frame drawn last.
    #[must_use]
    pub fn frame_buffer(&self) -> &Framebuffer {
        &self.fb
    }

    /// Draw the next frame of the path (`repeats` timed draws, the fastest kept) and measure it
    /// against `full`, the same camera at full detail drawn with [`options`]`(0.0)`.
    pub fn frame(&mut self, scene: &Scene, camera: &Camera, full: &Framebuffer, repeats: usize) -> LodFrame {
        let o = shaded_options(self.tau, self.shading);
        let hold = RenderOptions { lod_hold: true, ..o };
        // Popping needs the frame as the last frame's levels draw it.
        if self.previous.is_some() && self.tau > 0.0 {
            self.renderer.render(scene, camera, &hold, &mut self.held);
        }
        let mut best = f64::INFINITY;
        let mut stats = FrameStats::default();
        for _ in 0..repeats.max(1) {
            stats = self.renderer.render(scene, camera, &o, &mut self.fb);
            best = best.min(stats.time_ms);
        }
        stats.time_ms = best;
        let levels = self.renderer.lod_levels().to_vec();
        let mut out = LodFrame { stats, error: self.fb.diff(full), ..LodFrame::default() };
        if let Some(prev) = self.previous.as_ref().filter(|p| self.tau > 0.0 && **p != levels) {
            out.frame_pop = Some(self.fb.diff(&self.held));
            for (p, (&was, &now)) in prev.iter().zip(&levels).enumerate() {
                // A prop seen for the first time (or not drawn) has no level to switch from.
                if was == now || was == u32::MAX || now == u32::MAX {
                    continue;
                }
                let mut one = prev.clone();
                one[p] = now;
                self.renderer.set_lod_levels(&one);
                self.renderer.render(scene, camera, &hold, &mut self.single);
                out.switches.push((p, self.single.diff(&self.held)));
            }
            self.renderer.set_lod_levels(&levels);
        }
        self.previous = Some(levels);
        out
    }
}
