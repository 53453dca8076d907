//! What a level's faces look like: palette-indexed textures, the palette and its light tables
//! (Doom's `COLORMAP`), and per face the texture and its axes (Quake's texinfo: `u = s·P + s₀`,
//! `v = t·P + t₀`, in texels). Optional: a level without it is drawn in flat colours.

use glam::DVec3;

/// A palette-indexed picture, rows top to bottom (`pixels[y * width + x]`).
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    pub name: String,
    pub width: u16,
    pub height: u16,
    pub pixels: Vec<u8>,
}

impl Texture {
    /// The largest power of two not above the width, less one: vanilla's column wrap.
    #[must_use]
    pub fn column_mask(&self) -> u32 {
        let w = u32::from(self.width.max(1));
        (1u32 << (31 - w.leading_zeros())) - 1
    }
}

/// The texture of one face and where it lies on the face.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TexInfo {
    /// `u = s[0..3]·P + s[3]`.
    pub s: [f32; 4],
    /// `v = t[0..3]·P + t[3]`.
    pub t: [f32; 4],
    /// Index into [`Surfaces::textures`], or [`TexInfo::NONE`] (drawn in the material's colour).
    pub texture: u32,
}

impl TexInfo {
    pub const NONE: u32 = u32::MAX;
    pub const UNTEXTURED: TexInfo = TexInfo { s: [0.0; 4], t: [0.0; 4], texture: Self::NONE };

    /// Texture coordinates of a world point (f64, for set-up and tests).
    #[must_use]
    pub fn uv(&self, p: DVec3) -> (f64, f64) {
        let d = |a: &[f32; 4]| f64::from(a[0]) * p.x + f64::from(a[1]) * p.y + f64::from(a[2]) * p.z + f64::from(a[3]);
        (d(&self.s), d(&self.t))
    }
}

/// How a face's light falls off with distance (vanilla Doom's two tables).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum LightModel {
    /// No palette light tables: the material colour ramps are used.
    None = 0,
    /// Doom: walls by scale, flats by distance, through `COLORMAP`.
    Doom = 1,
    /// Until a level has baked light: each face lit by its orientation (as the flat look), by
    /// distance through the light rows.
    Orientation = 2,
}

/// Palette and light tables: `colormap[row * 256 + index]` is the palette index of `index` at
/// light row `row` (row 0 brightest).
#[derive(Clone, Debug, PartialEq)]
pub struct Palette {
    pub rgb: Vec<[u8; 3]>,
    pub colormap: Vec<u8>,
}

impl Palette {
    /// Light rows in the colormap.
    #[must_use]
    pub fn rows(&self) -> usize {
        self.colormap.len() / 256
    }
}

/// A sprite picture: palette indices where `mask` is 1 (transparent elsewhere), and Doom's
/// offsets (`left`: texels from the picture's left edge to the thing's centre; `top`: texels
/// from its top edge down to the thing's feet).
#[derive(Clone, Debug, PartialEq)]
pub struct Sprite {
    pub name: String,
    pub width: u16,
    pub height: u16,
    pub left: i16,
    pub top: i16,
    pub pixels: Vec<u8>,
    pub mask: Vec<u8>,
}

/// How one thing is drawn: a sprite per rotation (1–8 as index 0–7; mirrored or not), its light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThingSprite {
    /// `(sprite index, mirrored)`; sprite [`TexInfo::NONE`]: the thing has no sprite.
    pub rotations: [(u32, bool); 8],
    /// The sector light where the thing stands (0–255).
    pub light: u8,
    pub fullbright: bool,
    /// Hangs from the ceiling: `z` is the ceiling, the sprite hangs below it.
    pub hanging: bool,
    /// Floor and ceiling heights where the thing stands.
    pub floor: f32,
    pub ceiling: f32,
}

impl ThingSprite {
    pub const NONE: ThingSprite = ThingSprite {
        rotations: [(TexInfo::NONE, false); 8],
        light: 0,
        fullbright: false,
        hanging: false,
        floor: 0.0,
        ceiling: 0.0,
    };
}

/// A two-sided line's middle texture: a vertical quad from `a` to `b` (seen from the side whose
/// normal `Line2::through(a, b)` gives) between heights `z0` and `z1`, its picture a masked
/// [`Sprite`] (`texinfo.texture` indexes [`Surfaces::sprites`]), not tiled vertically.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MaskedWall {
    pub a: [f32; 2],
    pub b: [f32; 2],
    pub z0: f32,
    pub z1: f32,
    pub texinfo: TexInfo,
    /// Doom light level after the fake contrast, 0–15.
    pub light: u8,
}

/// The textures of a level and every face's texinfo.
#[derive(Clone, Debug, PartialEq)]
pub struct Surfaces {
    pub light: LightModel,
    pub palette: Palette,
    pub textures: Vec<Texture>,
    /// One per face, in face order.
    pub texinfo: Vec<TexInfo>,
    /// The sky texture (index into `textures`) for sky faces, or [`TexInfo::NONE`].
    pub sky: u32,
    pub sprites: Vec<Sprite>,
    /// One per thing (in thing order), or none at all.
    pub thing_sprites: Vec<ThingSprite>,
    /// Per texture, how many mip levels are stored from it on (level `k` of texture `i` is
    /// texture `i + k`, half the size each); empty: one level each.
    pub mips: Vec<u8>,
    /// Per texture, `(frame, frames)` of its animation (frame `j` of the animation of texture `i`
    /// is texture `i − frame + j`; vanilla's 8 tics a frame); empty: nothing animates.
    pub anims: Vec<(u8, u8)>,
    /// Two-sided lines' middle textures, drawn masked after the world.
    pub masked: Vec<MaskedWall>,
    /// The texture names no texture source held, sorted: they are drawn as named checkerboards
    /// (`mapc info` lists them as `textures_missing`).
    pub missing: Vec<String>,
}

/// Largest texture side the format accepts (vanilla's limit is 1024 wide; tall patches go
/// to 1024 as well in the ports that have them).
pub const MAX_TEXTURE_SIDE: u16 = 4096;
/// Most textures a level may carry.
pub const MAX_TEXTURES: usize = 1 << 16;
