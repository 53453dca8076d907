//! Quake's surface cache. A lightmapped face is drawn from a *surface*: its texture at one mip
//! level, already multiplied by its lightmap, one colour per texel over the face's texture-space
//! extents. The light of a texel is the lightmap sampled bilinearly at the texel's centre, so a
//! surface is a pure function of (face, mip level, look) and a pixel's colour a pure function of
//! (face, pixel centre): every method reads the same surface through the same texel address,
//! and the ray cast stays the rasterizers' exact reference. Drawing a surface costs what drawing
//! an unlit texture costs (less: no light row per pixel); the light is paid once per texel when
//! the surface is built, and again only after eviction.
//!
//! The cache lives in the [`super::Renderer`] (per window or tool, like its scratch buffers):
//! during a frame it only grows (a `OnceCell` per face and mip level, so the surfaces a frame
//! reads stay borrowed for the whole frame); between frames, surfaces unused for longest go
//! first whenever it holds more than [`BUDGET_BYTES`]. Eviction changes what a frame costs,
//! never what it draws.

use std::cell::{Cell, OnceCell};

use super::options::{RenderOptions, Shading};

/// How a lit surface's texels are made, derived once per frame from the options: the cache's
/// key and the surface build's parameters alike.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct SurfaceLook {
    /// Mid grey instead of the texture (the lightmap look).
    pub grey: bool,
    /// The light's cap: 255 with overbright light, 128 without.
    pub cap: u32,
}

impl SurfaceLook {
    pub(crate) fn of(options: &RenderOptions) -> Self {
        Self { grey: options.shading == Shading::Lightmap, cap: if options.overbright { 255 } else { 128 } }
    }
}

/// Mip levels a surface may be built at (Quake's four).
pub(crate) const MIPS: usize = 4;

/// Surfaces larger than this many texels are not cached: their faces are lit per pixel (the
/// same light function, sampled at the pixel; see `texture::LitRow`). 2 M texels (8 MiB, e.g.
/// 1448x1448): the largest faces of the shared maps (about 900x950 texels at mip 0) fit, a
/// 96-unit-high wall would need to be 22,000 units long not to.
pub(crate) const MAX_SURFACE_TEXELS: u64 = 1 << 21;

/// What the cache may hold between frames before the least recently used surfaces go.
pub(crate) const BUDGET_BYTES: usize = 96 << 20;

/// One face's lit texels at one mip level: `pixels[row·width + column]`, `0x00RRGGBB`.
pub(crate) struct Surface {
    pub pixels: Box<[u32]>,
    pub width: u32,
    pub height: u32,
}

impl Surface {
    fn bytes(&self) -> usize {
        self.pixels.len() * 4
    }
}

#[derive(Default)]
struct Slot {
    surface: OnceCell<Surface>,
    /// The frame that last read it.
    used: Cell<u32>,
}

/// What a frame did with the cache (see [`super::FrameStats`]).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct CacheStats {
    pub built: u64,
    pub texels_built: u64,
    pub bytes: usize,
}

/// The surfaces built so far, per (face, mip level), for one level and one look.
#[derive(Default)]
pub struct SurfaceCache {
    slots: Vec<Slot>,
    /// The skin (level) and look (lightmap only, light cap) the surfaces were built for.
    key: (u64, SurfaceLook),
    frame: u32,
    bytes: Cell<usize>,
    built: Cell<u64>,
    texels_built: Cell<u64>,
}

impl SurfaceCache {
    /// Before a frame of `faces` faces drawn from skin `skin` in `look`: forget surfaces of
    /// another level or look, and evict down to half the budget when over it.
    pub(crate) fn begin(&mut self, skin: u64, faces: usize, look: SurfaceLook) {
        let key = (skin, look);
        if self.key != key || self.slots.len() != faces * MIPS {
            self.slots.clear();
            self.slots.resize_with(faces * MIPS, Slot::default);
            self.key = key;
            self.bytes.set(0);
        }
        self.frame = self.frame.wrapping_add(1);
        self.built.set(0);
        self.texels_built.set(0);
        if self.bytes.get() > BUDGET_BYTES {
            let mut held: Vec<(u32, usize)> = (self.slots.iter().enumerate())
                .filter(|(_, s)| s.surface.get().is_some())
                .map(|(i, s)| (self.frame.wrapping_sub(s.used.get()), i))
                .collect();
            // Oldest first (largest age); ties by slot, so eviction is deterministic too.
            held.sort_unstable_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
            let mut bytes = self.bytes.get();
            for (_, i) in held {
                if bytes <= BUDGET_BYTES / 2 {
                    break;
                }
                if let Some(s) = self.slots[i].surface.take() {
                    bytes -= s.bytes();
                }
            }
            self.bytes.set(bytes);
        }
    }

    /// The surface of `face` at `mip`, built by `build` if this cache does not hold it.
    pub(crate) fn get(&self, face: usize, mip: usize, build: impl FnOnce() -> Surface) -> Option<&Surface> {
        let slot = self.slots.get(face * MIPS + mip)?;
        slot.used.set(self.frame);
        Some(slot.surface.get_or_init(|| {
            let s = build();
            self.bytes.set(self.bytes.get() + s.bytes());
            self.built.set(self.built.get() + 1);
            self.texels_built.set(self.texels_built.get() + s.pixels.len() as u64);
            s
        }))
    }

    /// This frame's builds so far and the bytes held.
    pub(crate) fn stats(&self) -> CacheStats {
        CacheStats { built: self.built.get(), texels_built: self.texels_built.get(), bytes: self.bytes.get() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn surface(n: usize) -> Surface {
        Surface { pixels: vec![7; n].into_boxed_slice(), width: n as u32, height: 1 }
    }

    #[test]
    fn surfaces_are_built_once_and_the_oldest_evicted_over_budget() {
        let mut c = SurfaceCache::default();
        c.begin(1, 4, SurfaceLook { grey: false, cap: 255 });
        let n = BUDGET_BYTES / 4 / 3 + 1; // three of these are over budget
        for f in 0..3 {
            assert!(c.get(f, 0, || surface(n)).is_some());
        }
        assert_eq!(c.stats().built, 3);
        assert!(c.get(0, 0, || panic!("cached")).is_some());
        c.begin(1, 4, SurfaceLook { grey: false, cap: 255 });
        // Face 0 was read last frame after 1 and 2, but all in the same frame: ties by slot.
        assert!(c.stats().bytes <= BUDGET_BYTES / 2);
        let kept = (0..3).filter(|&f| c.get(f, 0, || surface(1)).is_some_and(|s| s.pixels.len() == n)).count();
        assert_eq!(kept, 1, "evicted down to half the budget");
        // Another look forgets everything.
        c.begin(1, 4, SurfaceLook { grey: true, cap: 255 });
        assert_eq!(c.stats().bytes, 0);
        assert!(c.get(9, 0, || surface(1)).is_none(), "no such face");
    }
}
