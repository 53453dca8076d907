//! Quake's BSP file: BSP29 (the 1996 format every Quake engine reads), BSP2 and its older
//! variant 2PSB (the "limit-removing" formats of RMQ and ericw-tools, read by quakespasm, FTE,
//! ironwail and most modern engines). The lumps are held close to the file — indices, the leaf
//! and contents encodings of node children, the raw lighting and compressed visibility — so
//! that what is read can be checked against other compilers' statistics and written back.
//!
//! [`read`] validates everything: each lump lies inside the file and holds whole records ("funny
//! lump size", as the engines say), every index points inside the lump it names, every float is
//! finite. A BSP that passes loads in an engine without a crash from bad indices. [`limits`]
//! names what each lump may hold in each format.
//!
//! The layouts are those of id's `bspfile.h` and of the BSP2 extension as ericw-tools and
//! quakespasm read it; none of their code is used.

mod entities;
mod read;
mod visdata;
mod write;

pub use entities::{parse_entities, BspEntity};
pub use read::read;
pub use visdata::{compress_row, decompress_row};
pub use write::{bsp29_overflow, fits, lit_file, write};

use std::path::{Path, PathBuf};

/// The 15 lumps, in the file's order.
pub const LUMP_NAMES: [&str; 15] = [
    "entities",
    "planes",
    "textures",
    "vertexes",
    "visibility",
    "nodes",
    "texinfo",
    "faces",
    "lighting",
    "clipnodes",
    "leafs",
    "marksurfaces",
    "edges",
    "surfedges",
    "models",
];

/// Lump indices.
pub mod lump {
    pub const ENTITIES: usize = 0;
    pub const PLANES: usize = 1;
    pub const TEXTURES: usize = 2;
    pub const VERTEXES: usize = 3;
    pub const VISIBILITY: usize = 4;
    pub const NODES: usize = 5;
    pub const TEXINFO: usize = 6;
    pub const FACES: usize = 7;
    pub const LIGHTING: usize = 8;
    pub const CLIPNODES: usize = 9;
    pub const LEAFS: usize = 10;
    pub const MARKSURFACES: usize = 11;
    pub const EDGES: usize = 12;
    pub const SURFEDGES: usize = 13;
    pub const MODELS: usize = 14;
}

/// Which BSP format a file is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Version {
    /// Version 29: 16-bit node children, face indices, edge vertices and bounds.
    Bsp29,
    /// `2PSB` (RMQ's first BSP2): 32-bit indices, 16-bit node and leaf bounds.
    Bsp2Rmq,
    /// `BSP2`: 32-bit indices and float node and leaf bounds.
    Bsp2,
}

impl Version {
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Version::Bsp29 => "bsp29",
            Version::Bsp2Rmq => "2psb",
            Version::Bsp2 => "bsp2",
        }
    }

    /// Bytes per record of each lump (0: not a record lump).
    #[must_use]
    pub const fn record_sizes(self) -> [usize; 15] {
        // entities, planes, textures, vertexes, visibility, nodes, texinfo, faces, lighting,
        // clipnodes, leafs, marksurfaces, edges, surfedges, models
        match self {
            Version::Bsp29 => [0, 20, 0, 12, 0, 24, 40, 20, 0, 8, 28, 2, 4, 4, 64],
            Version::Bsp2Rmq => [0, 20, 0, 12, 0, 32, 40, 28, 0, 12, 32, 4, 8, 4, 64],
            Version::Bsp2 => [0, 20, 0, 12, 0, 44, 40, 28, 0, 12, 44, 4, 8, 4, 64],
        }
    }
}

/// Leaf and clip-hull contents.
/// The boxes hulls 0, 1 and 2 are made for, `(mins, maxs)` about an entity's origin: a point,
/// the player (32×32×56) and large monsters (64×64×88).
pub const HULL_BOXES: [([f64; 3], [f64; 3]); 3] =
    [([0.0; 3], [0.0; 3]), ([-16.0, -16.0, -24.0], [16.0, 16.0, 32.0]), ([-32.0, -32.0, -24.0], [32.0, 32.0, 64.0])];

pub mod contents {
    pub const EMPTY: i32 = -1;
    pub const SOLID: i32 = -2;
    pub const WATER: i32 = -3;
    pub const SLIME: i32 = -4;
    pub const LAVA: i32 = -5;
    pub const SKY: i32 = -6;

    /// A contents value's name (`"water"`), or `None` for a value no Quake engine knows.
    #[must_use]
    pub fn name(c: i32) -> Option<&'static str> {
        Some(match c {
            EMPTY => "empty",
            SOLID => "solid",
            WATER => "water",
            SLIME => "slime",
            LAVA => "lava",
            SKY => "sky",
            _ => return None,
        })
    }
}

/// Where a lump lies in the file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LumpInfo {
    pub offset: u32,
    pub length: u32,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    pub normal: [f32; 3],
    pub dist: f32,
    /// 0–2: axial (x, y, z); 3–5: nearest that axis.
    pub kind: i32,
}

/// A child of a node: a node index, or a leaf.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Child {
    Node(u32),
    Leaf(u32),
}

impl Child {
    /// The file's encoding: `n ≥ 0` a node, `n < 0` the leaf `-1 - n`.
    #[must_use]
    pub const fn decode(n: i32) -> Self {
        if n >= 0 {
            Child::Node(n as u32)
        } else {
            Child::Leaf((-1 - n) as u32)
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Node {
    pub plane: u32,
    /// Front, back.
    pub children: [Child; 2],
    pub mins: [f32; 3],
    pub maxs: [f32; 3],
    pub first_face: u32,
    pub num_faces: u32,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Leaf {
    pub contents: i32,
    /// Offset of the leaf's compressed row in the visibility lump, `None` for "sees everything"
    /// (the engines' -1).
    pub visofs: Option<u32>,
    pub mins: [f32; 3],
    pub maxs: [f32; 3],
    pub first_marksurface: u32,
    pub num_marksurfaces: u32,
    pub ambient: [u8; 4],
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TexInfo {
    /// `s = vecs[0].xyz · p + vecs[0].w`, the same for `t`.
    pub vecs: [[f32; 4]; 2],
    pub miptex: u32,
    /// 1: special (sky, liquids: not lit, not subdivided).
    pub flags: u32,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Face {
    pub plane: u32,
    /// The face looks along the plane's normal (`false`) or against it (`true`).
    pub back: bool,
    pub first_edge: u32,
    pub num_edges: u32,
    pub texinfo: u32,
    /// Light styles; 255 ends the list.
    pub styles: [u8; 4],
    /// Offset of the face's first lightmap in the lighting lump, `None` for unlit (-1).
    pub lightofs: Option<u32>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ClipNode {
    pub plane: u32,
    /// Front, back: a clip node, or contents (negative).
    pub children: [i32; 2],
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Model {
    pub mins: [f32; 3],
    pub maxs: [f32; 3],
    pub origin: [f32; 3],
    /// Hull 0's head node (in `nodes`), hulls 1–3's (in `clipnodes`).
    pub headnode: [i32; 4],
    /// Leaves the model's visibility rows cover (the world's: every leaf but leaf 0).
    pub visleafs: u32,
    pub first_face: u32,
    pub num_faces: u32,
}

/// A texture of the textures lump.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MipTex {
    pub name: String,
    pub width: u32,
    pub height: u32,
    /// The four mip levels' palette indices (full, ½, ¼, ⅛ size), or `None` where the compiler
    /// found no picture (an entry with no offsets, or a -1 directory entry).
    pub mips: Option<[Vec<u8>; 4]>,
}

/// A whole BSP file.
#[derive(Clone, Debug)]
pub struct Bsp {
    pub version: Version,
    pub lumps: [LumpInfo; 15],
    pub entities: String,
    pub planes: Vec<Plane>,
    /// One per directory entry; `None` for a -1 entry.
    pub textures: Vec<Option<MipTex>>,
    pub vertexes: Vec<[f32; 3]>,
    pub visibility: Vec<u8>,
    pub nodes: Vec<Node>,
    pub texinfo: Vec<TexInfo>,
    pub faces: Vec<Face>,
    pub lighting: Vec<u8>,
    pub clipnodes: Vec<ClipNode>,
    pub leafs: Vec<Leaf>,
    pub marksurfaces: Vec<u32>,
    pub edges: Vec<[u32; 2]>,
    pub surfedges: Vec<i32>,
    pub models: Vec<Model>,
}

impl Bsp {
    /// Each lump's record count (textures: directory entries; entities, visibility, lighting:
    /// bytes).
    #[must_use]
    pub fn counts(&self) -> [usize; 15] {
        [
            self.entities.len(),
            self.planes.len(),
            self.textures.len(),
            self.vertexes.len(),
            self.visibility.len(),
            self.nodes.len(),
            self.texinfo.len(),
            self.faces.len(),
            self.lighting.len(),
            self.clipnodes.len(),
            self.leafs.len(),
            self.marksurfaces.len(),
            self.edges.len(),
            self.surfedges.len(),
            self.models.len(),
        ]
    }

    /// A face's vertex indices, in order (its surfedges: positive walks an edge forward,
    /// negative backward). Indices were checked by [`read`].
    pub fn face_vertices(&self, f: &Face) -> impl Iterator<Item = u32> + '_ {
        let se = &self.surfedges[f.first_edge as usize..(f.first_edge + f.num_edges) as usize];
        se.iter().map(|&e| if e >= 0 { self.edges[e as usize][0] } else { self.edges[e.unsigned_abs() as usize][1] })
    }

    /// The PVS row of leaf `leaf` (1-based as in the file; leaf 0 is the shared solid leaf), as
    /// one bit per visible leaf from leaf 1, over the world model's `visleafs`. `None` when the
    /// leaf has no row (the engines then see everything).
    #[must_use]
    pub fn pvs_row(&self, leaf: usize) -> Option<Vec<u8>> {
        let visleafs = self.models.first().map_or(0, |m| m.visleafs as usize);
        let ofs = self.leafs.get(leaf)?.visofs?;
        Some(decompress_row(&self.visibility[ofs as usize..], visleafs.div_ceil(8)))
    }
}

/// What each lump may hold: the count the format's fields can address.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Per lump, in the order of [`LUMP_NAMES`]; `None` where the format sets no count limit.
    pub bsp29: [Option<u64>; 15],
    /// Vanilla Quake's engine limits (`bspfile.h`, 1996), which many maps must still meet.
    pub vanilla: [Option<u64>; 15],
    pub bsp2: [Option<u64>; 15],
}

/// The limits table. BSP29's come from its field widths: node children are signed 16-bit with
/// leaves as negatives (32,767 nodes, 32,768 leaves counting leaf 0); clip node children are read
/// unsigned by FitzQuake's descendants, values from the count up being contents (65,520 clip
/// nodes; vanilla reads them signed: 32,767); face plane and texinfo numbers signed 16-bit, edge vertices,
/// mark surfaces and node face ranges unsigned 16-bit. BSP2 widens them to 32 bits.
#[must_use]
pub const fn limits() -> Limits {
    const I16: Option<u64> = Some(32_767);
    const U16: Option<u64> = Some(65_535);
    const I32: Option<u64> = Some(i32::MAX as u64);
    const U32: Option<u64> = Some(u32::MAX as u64);
    Limits {
        // entities, planes, textures, vertexes, visibility, nodes, texinfo, faces, lighting,
        // clipnodes, leafs, marksurfaces, edges, surfedges, models
        bsp29: [None, I16, I32, U16, I32, I16, I16, U16, I32, Some(65_520), Some(32_768), U16, I32, I32, I32],
        vanilla: [
            Some(65_536),
            Some(32_767),
            Some(512),
            Some(65_535),
            Some(0x10_0000),
            Some(32_767),
            Some(4_096),
            Some(65_535),
            Some(0x10_0000),
            Some(32_767),
            Some(8_192),
            Some(65_535),
            Some(256_000),
            Some(512_000),
            Some(256),
        ],
        bsp2: [None, I32, I32, U32, I32, I32, I32, I32, I32, I32, I32, U32, I32, I32, I32],
    }
}

/// Why a BSP could not be read.
#[derive(Debug, thiserror::Error)]
pub enum BspError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: {error}", path.display())]
    InFile { path: PathBuf, error: Box<BspError> },
    #[error("not a Quake BSP: {length} bytes, shorter than the 124-byte header")]
    TooShort { length: usize },
    #[error("not a Quake BSP: version {found:#010x} (BSP29 is 29, BSP2 is \"BSP2\" or \"2PSB\")")]
    BadVersion { found: u32 },
    #[error("lump {lump} lies at {offset}..{end}, outside the file's {file} bytes")]
    LumpOutside { lump: &'static str, offset: u64, end: u64, file: usize },
    #[error("funny lump size: {lump} is {length} bytes, not a multiple of its {record}-byte records")]
    FunnyLumpSize { lump: &'static str, length: u32, record: usize },
    #[error("{lump} {index}: {field} {value} is out of range (the {target} lump holds {limit})")]
    BadIndex { lump: &'static str, index: usize, field: &'static str, value: i64, target: &'static str, limit: usize },
    #[error("{lump} {index}: {reason}")]
    BadValue { lump: &'static str, index: usize, reason: String },
}

/// Read and validate the BSP at `path` (bounded as a compiled level is).
pub fn load(path: &Path) -> Result<Bsp, BspError> {
    let data = crate::input::read(path, crate::input::Kind::Bsp)
        .map_err(|source| BspError::Io { path: path.to_path_buf(), source })?;
    read(&data).map_err(|e| BspError::InFile { path: path.to_path_buf(), error: Box::new(e) })
}

/// Whether `path` starts as a Quake BSP does (version 29, `BSP2` or `2PSB`).
#[must_use]
pub fn is_bsp(path: &Path) -> bool {
    matches!(crate::input::magic::<4>(path), Some([29, 0, 0, 0] | [b'B', b'S', b'P', b'2'] | [b'2', b'P', b'S', b'B']))
}
