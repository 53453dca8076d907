//! The pictures a map brings to the compile, whatever read them: a 2D map's ([`WadArt`]: from
//! its Doom WADs, PNG folders or procedural pictures) and a brush map's ([`QuakeArt`]: from its
//! WAD2 files, PNG folders or procedural pictures). The maps hold them; the readers fill them.

use std::collections::{BTreeMap, BTreeSet};

use crate::level::surfaces::{Sprite, Texture};

/// A thing type's eight rotations of its spawn frame: (sprite lump name, mirrored), by
/// rotation 1–8 (index 0–7), or `None` when the WAD lacks them.
pub type Rotations = [(String, bool); 8];

/// A map's pictures from its WAD: the palette, the light tables, and the wall textures and
/// flats it names, composed as vanilla Doom composes them.
#[derive(Clone, Debug, PartialEq)]
pub struct WadArt {
    pub palette: Vec<[u8; 3]>,
    /// `COLORMAP`'s 32 light rows (row 0 brightest), 256 bytes each.
    pub colormap: Vec<u8>,
    pub walls: BTreeMap<String, Texture>,
    pub flats: BTreeMap<String, Texture>,
    /// The sky texture's name (in `walls`) when the map has sky and the WAD the texture.
    pub sky: Option<String>,
    /// Each placed thing type's spawn frame: rotations, full bright, hanging.
    pub things: BTreeMap<u16, (Rotations, bool, bool)>,
    /// The sprite pictures those rotations name.
    pub sprites: BTreeMap<String, Sprite>,
    /// Animated wall textures and flats the map uses (vanilla's `animdefs`): every frame's
    /// name in order; every frame is in `walls` or `flats`.
    pub wall_anims: Vec<Vec<String>>,
    pub flat_anims: Vec<Vec<String>>,
    /// Two-sided lines' middle textures, with their transparency.
    pub masked: BTreeMap<String, Sprite>,
}

/// The textures of one map, ready for the compile.
#[derive(Clone, Debug, PartialEq)]
pub struct QuakeArt {
    pub palette: Vec<[u8; 3]>,
    /// Each used texture's mip levels (1 to 4; level 0 full size), by upper-case name.
    pub textures: BTreeMap<String, Vec<Texture>>,
    /// Names the map uses that no WAD holds (drawn as checkerboards).
    pub missing: BTreeSet<String>,
}
