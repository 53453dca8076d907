//! Baked light: per face a grid of luxels every 16 texture units over the face's texture-space
//! extents, as Quake lays them out (so they are texture-aligned), grey or RGB, written by the light
//! stage (`compile::light`) and sampled bilinearly by the renderer.
//!
//! A luxel's value is Quake's light level per channel, 0–255: 128 shows the texture as drawn, 255
//! nearly twice as bright (the renderer's overbright setting caps it at 128).

/// Texture units a luxel covers (Quake's 16).
pub const LUXEL: f64 = 16.0;

/// Where a face's lightmap lies on it and in [`Lightmaps::data`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaceLightmap {
    /// Byte offset into [`Lightmaps::data`], or [`FaceLightmap::NONE`] (the face is not lit by
    /// the lightmap: sky, liquids, faces the stage skipped).
    pub offset: u32,
    /// Luxels across (`s`) and down (`t`), at least 2 each.
    pub width: u16,
    pub height: u16,
    /// Texture axes in texels (`s = axis[0..3]·P + axis[3]`), the face's texinfo's.
    pub s: [f32; 4],
    pub t: [f32; 4],
    /// Luxel `(0, 0)` lies at texture coordinates `(16·s0, 16·t0)`.
    pub s0: i32,
    pub t0: i32,
    /// Three bytes a luxel (RGB) or one (grey).
    pub rgb: bool,
}

impl FaceLightmap {
    pub const NONE: u32 = u32::MAX;
    pub const UNLIT: FaceLightmap =
        FaceLightmap { offset: Self::NONE, width: 0, height: 0, s: [0.0; 4], t: [0.0; 4], s0: 0, t0: 0, rgb: false };

    /// Bytes of this face's luxels.
    #[must_use]
    pub fn bytes(&self) -> usize {
        if self.offset == Self::NONE {
            0
        } else {
            usize::from(self.width) * usize::from(self.height) * if self.rgb { 3 } else { 1 }
        }
    }
}

/// The level's lightmaps: one entry per face, in face order.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Lightmaps {
    pub faces: Vec<FaceLightmap>,
    pub data: Vec<u8>,
}

/// Luxels per lightmap side at most (a 65,536-unit face at 16 units a luxel, plus one).
pub const MAX_LIGHTMAP_SIDE: u16 = 4097;

impl Lightmaps {
    /// The luxel `(i, j)` of face `face` as RGB, if it has a lightmap and the luxel exists.
    #[must_use]
    pub fn luxel(&self, face: usize, i: usize, j: usize) -> Option<[u8; 3]> {
        let f = self.faces.get(face)?;
        if f.offset == FaceLightmap::NONE || i >= usize::from(f.width) || j >= usize::from(f.height) {
            return None;
        }
        let k = j * usize::from(f.width) + i;
        let at = f.offset as usize;
        Some(if f.rgb {
            let p = &self.data[at + 3 * k..at + 3 * k + 3];
            [p[0], p[1], p[2]]
        } else {
            [self.data[at + k]; 3]
        })
    }

    /// Luxels stored over all faces.
    #[must_use]
    pub fn luxels(&self) -> usize {
        self.faces
            .iter()
            .filter(|f| f.offset != FaceLightmap::NONE)
            .map(|f| usize::from(f.width) * usize::from(f.height))
            .sum()
    }
}
