//! (Why this file is long: one container format with a checked reader per lump kind; the
//! checks are the point and read best next to the records they guard.)
//!
//! Doom WAD files (vanilla format): the container (header, directory, lumps) and the map lumps
//! THINGS, LINEDEFS, SIDEDEFS, VERTEXES, SECTORS (and SEGS, SSECTORS, NODES, REJECT, BLOCKMAP,
//! kept for comparison and export). Every offset, length, record size and index is checked; a
//! bad file gives a [`WadError`] naming the lump and record. Hexen-format and UDMF maps are
//! refused, not misread.

pub mod import;
mod patch;
pub mod sprites;
pub mod textures;

use std::fmt;
use std::path::{Path, PathBuf};

/// The lumps that may follow a map marker, in vanilla order.
pub const MAP_LUMPS: [&str; 10] =
    ["THINGS", "LINEDEFS", "SIDEDEFS", "VERTEXES", "SEGS", "SSECTORS", "NODES", "SECTORS", "REJECT", "BLOCKMAP"];

/// A WAD that failed to read, with the file it came from.
#[derive(Debug, thiserror::Error)]
#[error("{}: {kind}", file.display())]
pub struct WadError {
    pub file: PathBuf,
    pub kind: WadErrorKind,
}

#[derive(Debug, Clone, PartialEq)]
pub enum WadErrorKind {
    Io(String),
    NotAWad {
        magic: [u8; 4],
    },
    /// The header or directory is cut short.
    Truncated {
        what: &'static str,
        need: usize,
        have: usize,
    },
    /// The header's lump count or directory offset is negative.
    BadHeader {
        numlumps: i32,
        infotableofs: i32,
    },
    /// A directory entry points outside the file.
    LumpOutsideFile {
        index: usize,
        name: String,
        offset: i64,
        size: i64,
        file_len: usize,
    },
    MapNotFound {
        map: String,
        available: Vec<String>,
    },
    MissingLump {
        map: String,
        lump: &'static str,
    },
    /// A lump's size is not a whole number of records.
    RecordSize {
        map: String,
        lump: &'static str,
        size: usize,
        record: usize,
    },
    /// A record names something that does not exist.
    BadIndex {
        map: String,
        lump: &'static str,
        record: usize,
        field: &'static str,
        value: u32,
        count: usize,
    },
    Hexen {
        map: String,
    },
    Udmf {
        map: String,
    },
    /// A map exceeds what the vanilla format can hold.
    VanillaLimit {
        map: String,
        what: &'static str,
        count: usize,
        limit: usize,
    },
    Invalid {
        map: String,
        message: String,
    },
}

impl fmt::Display for WadErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io(m) => write!(f, "{m}"),
            Self::NotAWad { magic } => {
                write!(f, "not a WAD file (starts with {:?}, expected \"IWAD\" or \"PWAD\")", String::from_utf8_lossy(magic))
            }
            Self::Truncated { what, need, have } => write!(f, "truncated {what}: needs {need} bytes, the file has {have}"),
            Self::BadHeader { numlumps, infotableofs } => write!(
                f,
                "bad header: numlumps {numlumps} and infotableofs {infotableofs} must both be 0 or more"
            ),
            Self::LumpOutsideFile { index, name, offset, size, file_len } => write!(
                f,
                "directory entry {index} ({name}) points outside the file: offset {offset}, size {size}, file length {file_len}"
            ),
            Self::MapNotFound { map, available } => {
                write!(f, "no map {map} in this WAD (it has: {})", if available.is_empty() { "none".to_string() } else { available.join(" ") })
            }
            Self::MissingLump { map, lump } => write!(f, "map {map}: lump {lump} is missing"),
            Self::RecordSize { map, lump, size, record } => write!(
                f,
                "map {map}: lump {lump} is {size} bytes, not a whole number of {record}-byte records"
            ),
            Self::BadIndex { map, lump, record, field, value, count } => write!(
                f,
                "map {map}: {lump} record {record}: {field} {value} does not exist (there are {count})"
            ),
            Self::Hexen { map } => write!(
                f,
                "map {map} is in Hexen format (it has a BEHAVIOR lump); only vanilla Doom maps are supported"
            ),
            Self::Udmf { map } => write!(f, "map {map} is a UDMF (TEXTMAP) map; only vanilla Doom maps are supported"),
            Self::VanillaLimit { map, what, count, limit } => write!(
                f,
                "map {map}: {count} {what} exceed the vanilla format's limit of {limit}"
            ),
            Self::Invalid { map, message } => write!(f, "map {map}: {message}"),
        }
    }
}

/// One directory entry.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Lump {
    pub name: String,
    pub offset: usize,
    pub size: usize,
}

/// A WAD held in memory with a validated directory.
pub struct Wad {
    pub path: PathBuf,
    pub iwad: bool,
    pub lumps: Vec<Lump>,
    data: Vec<u8>,
}

fn lump_name(b: &[u8]) -> String {
    let end = b.iter().position(|&c| c == 0).unwrap_or(b.len());
    String::from_utf8_lossy(&b[..end]).to_ascii_uppercase()
}

fn i16_at(b: &[u8], o: usize) -> i16 {
    i16::from_le_bytes([b[o], b[o + 1]])
}

fn u16_at(b: &[u8], o: usize) -> u16 {
    u16::from_le_bytes([b[o], b[o + 1]])
}

fn i32_at(b: &[u8], o: usize) -> i32 {
    i32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]])
}

/// True for `ExMy` and `MAPxx` marker names.
#[must_use]
pub fn is_map_name(n: &str) -> bool {
    let b = n.as_bytes();
    (b.len() == 4 && b[0] == b'E' && b[1].is_ascii_digit() && b[2] == b'M' && b[3].is_ascii_digit())
        || (b.len() == 5 && n.starts_with("MAP") && b[3].is_ascii_digit() && b[4].is_ascii_digit())
}

impl Wad {
    pub fn open(path: &Path) -> Result<Wad, WadError> {
        let data = crate::input::read(path, crate::input::Kind::Wad)
            .map_err(|e| WadError { file: path.to_path_buf(), kind: WadErrorKind::Io(e.to_string()) })?;
        Wad::from_bytes(data, path)
    }

    pub fn from_bytes(data: Vec<u8>, path: &Path) -> Result<Wad, WadError> {
        let err = |kind| WadError { file: path.to_path_buf(), kind };
        if data.len() < 12 {
            return Err(err(WadErrorKind::Truncated { what: "header", need: 12, have: data.len() }));
        }
        let magic: [u8; 4] = [data[0], data[1], data[2], data[3]];
        let iwad = match &magic {
            b"IWAD" => true,
            b"PWAD" => false,
            _ => return Err(err(WadErrorKind::NotAWad { magic })),
        };
        let count = i32_at(&data, 4);
        let dir = i32_at(&data, 8);
        if count < 0 || dir < 0 {
            return Err(err(WadErrorKind::BadHeader { numlumps: count, infotableofs: dir }));
        }
        let (count, dir) = (count as usize, dir as usize);
        let need = dir.saturating_add(count.saturating_mul(16));
        if need > data.len() {
            return Err(err(WadErrorKind::Truncated { what: "directory", need, have: data.len() }));
        }
        let mut lumps = Vec::with_capacity(count);
        for i in 0..count {
            let e = dir + 16 * i;
            let offset = i64::from(i32_at(&data, e));
            let size = i64::from(i32_at(&data, e + 4));
            let name = lump_name(&data[e + 8..e + 16]);
            if offset < 0 || size < 0 || (offset + size) as usize > data.len() {
                return Err(err(WadErrorKind::LumpOutsideFile { index: i, name, offset, size, file_len: data.len() }));
            }
            lumps.push(Lump { name, offset: offset as usize, size: size as usize });
        }
        Ok(Wad { path: path.to_path_buf(), iwad, lumps, data })
    }

    #[must_use]
    pub fn lump_data(&self, i: usize) -> &[u8] {
        let l = &self.lumps[i];
        &self.data[l.offset..l.offset + l.size]
    }

    /// The last lump with this name (later lumps override earlier ones, as in Doom).
    #[must_use]
    pub fn find(&self, name: &str) -> Option<usize> {
        self.lumps.iter().rposition(|l| l.name == name)
    }

    /// Names of the maps, in directory order.
    #[must_use]
    pub fn map_names(&self) -> Vec<String> {
        (0..self.lumps.len())
            .filter(|&i| {
                is_map_name(&self.lumps[i].name)
                    && self.lumps.get(i + 1).is_some_and(|n| n.name == "THINGS" || n.name == "TEXTMAP")
            })
            .map(|i| self.lumps[i].name.clone())
            .collect()
    }

    fn err(&self, kind: WadErrorKind) -> WadError {
        WadError { file: self.path.clone(), kind }
    }

    /// Read one map's lumps and check every index.
    pub fn read_map(&self, name: &str) -> Result<DoomMap, WadError> {
        let name = name.to_ascii_uppercase();
        let marker = (0..self.lumps.len())
            .rev()
            .find(|&i| {
                self.lumps[i].name == name
                    && self.lumps.get(i + 1).is_some_and(|n| n.name == "THINGS" || n.name == "TEXTMAP")
            })
            .ok_or_else(|| self.err(WadErrorKind::MapNotFound { map: name.clone(), available: self.map_names() }))?;
        if self.lumps[marker + 1].name == "TEXTMAP" {
            return Err(self.err(WadErrorKind::Udmf { map: name }));
        }
        // The map's lumps: those after the marker with map-lump names (plus BEHAVIOR for Hexen).
        let mut found: Vec<(String, usize)> = Vec::new();
        let mut i = marker + 1;
        while i < self.lumps.len()
            && (MAP_LUMPS.contains(&self.lumps[i].name.as_str()) || self.lumps[i].name == "BEHAVIOR")
        {
            found.push((self.lumps[i].name.clone(), i));
            i += 1;
        }
        if found.iter().any(|(n, _)| n == "BEHAVIOR") {
            return Err(self.err(WadErrorKind::Hexen { map: name }));
        }
        let get = |lump: &str| self.map_lump(&found, lump);
        let need = |lump: &'static str| {
            get(lump).ok_or_else(|| self.err(WadErrorKind::MissingLump { map: name.clone(), lump }))
        };
        let records = |lump: &'static str, data: &[u8], size: usize| -> Result<usize, WadError> {
            if data.len() % size != 0 {
                return Err(self.err(WadErrorKind::RecordSize {
                    map: name.clone(),
                    lump,
                    size: data.len(),
                    record: size,
                }));
            }
            Ok(data.len() / size)
        };
        let bad = |lump, record, field, value: u32, count| {
            self.err(WadErrorKind::BadIndex { map: name.clone(), lump, record, field, value, count })
        };

        let d = need("VERTEXES")?;
        let n = records("VERTEXES", d, 4)?;
        let vertexes: Vec<(i16, i16)> = (0..n).map(|k| (i16_at(d, 4 * k), i16_at(d, 4 * k + 2))).collect();

        let d = need("SECTORS")?;
        let n = records("SECTORS", d, 26)?;
        let sectors: Vec<WadSector> = (0..n)
            .map(|k| {
                let r = &d[26 * k..26 * k + 26];
                WadSector {
                    floor: i16_at(r, 0),
                    ceiling: i16_at(r, 2),
                    floor_flat: lump_name(&r[4..12]),
                    ceiling_flat: lump_name(&r[12..20]),
                    light: i16_at(r, 20),
                    special: i16_at(r, 22),
                    tag: i16_at(r, 24),
                }
            })
            .collect();

        let d = need("SIDEDEFS")?;
        let n = records("SIDEDEFS", d, 30)?;
        let mut sidedefs = Vec::with_capacity(n);
        for k in 0..n {
            let r = &d[30 * k..30 * k + 30];
            let sector = u16_at(r, 28);
            if sector as usize >= sectors.len() {
                return Err(bad("SIDEDEFS", k, "sector", u32::from(sector), sectors.len()));
            }
            sidedefs.push(WadSidedef {
                x_offset: i16_at(r, 0),
                y_offset: i16_at(r, 2),
                upper: lump_name(&r[4..12]),
                lower: lump_name(&r[12..20]),
                middle: lump_name(&r[20..28]),
                sector,
            });
        }

        let d = need("LINEDEFS")?;
        let n = records("LINEDEFS", d, 14)?;
        let mut linedefs = Vec::with_capacity(n);
        for k in 0..n {
            let r = &d[14 * k..14 * k + 14];
            let l = WadLinedef {
                v1: u16_at(r, 0),
                v2: u16_at(r, 2),
                flags: u16_at(r, 4),
                special: i16_at(r, 6),
                tag: i16_at(r, 8),
                right: u16_at(r, 10),
                left: u16_at(r, 12),
            };
            for (field, v) in [("v1", l.v1), ("v2", l.v2)] {
                if v as usize >= vertexes.len() {
                    return Err(bad("LINEDEFS", k, field, u32::from(v), vertexes.len()));
                }
            }
            for (field, v) in [("right sidedef", l.right), ("left sidedef", l.left)] {
                if v != NO_SIDE && v as usize >= sidedefs.len() {
                    return Err(bad("LINEDEFS", k, field, u32::from(v), sidedefs.len()));
                }
            }
            linedefs.push(l);
        }

        let d = need("THINGS")?;
        let n = records("THINGS", d, 10)?;
        let things: Vec<WadThing> = (0..n)
            .map(|k| {
                let r = &d[10 * k..10 * k + 10];
                WadThing {
                    x: i16_at(r, 0),
                    y: i16_at(r, 2),
                    angle: i16_at(r, 4),
                    kind: u16_at(r, 6),
                    flags: u16_at(r, 8),
                }
            })
            .collect();

        let shipped = self.read_shipped_nodes(&name, &found, &linedefs).ok();
        Ok(DoomMap {
            name,
            things,
            linedefs,
            sidedefs,
            vertexes,
            sectors,
            shipped,
            reject: get("REJECT").map(<[u8]>::to_vec).unwrap_or_default(),
            blockmap: get("BLOCKMAP").map(<[u8]>::to_vec).unwrap_or_default(),
        })
    }

    fn map_lump<'a>(&'a self, found: &[(String, usize)], lump: &str) -> Option<&'a [u8]> {
        found.iter().find(|(n, _)| n == lump).map(|&(_, i)| self.lump_data(i))
    }

    /// The map's own NODES/SEGS/SSECTORS, validated (for comparison only).
    fn read_shipped_nodes(
        &self,
        map: &str,
        found: &[(String, usize)],
        linedefs: &[WadLinedef],
    ) -> Result<ShippedNodes, WadError> {
        let get = |lump: &str| self.map_lump(found, lump);
        let need = |lump: &'static str| {
            get(lump).ok_or_else(|| self.err(WadErrorKind::MissingLump { map: map.to_string(), lump }))
        };
        let bad = |lump, record, field, value: u32, count| {
            self.err(WadErrorKind::BadIndex { map: map.to_string(), lump, record, field, value, count })
        };
        let records = |lump: &'static str, data: &[u8], size: usize| -> Result<usize, WadError> {
            if data.len() % size != 0 {
                return Err(self.err(WadErrorKind::RecordSize {
                    map: map.to_string(),
                    lump,
                    size: data.len(),
                    record: size,
                }));
            }
            Ok(data.len() / size)
        };
        let d = need("SEGS")?;
        let n = records("SEGS", d, 12)?;
        let mut segs = Vec::with_capacity(n);
        for k in 0..n {
            let r = &d[12 * k..12 * k + 12];
            let s = WadSeg {
                v1: u16_at(r, 0),
                v2: u16_at(r, 2),
                angle: i16_at(r, 4),
                linedef: u16_at(r, 6),
                side: i16_at(r, 8),
                offset: i16_at(r, 10),
            };
            if s.linedef as usize >= linedefs.len() {
                return Err(bad("SEGS", k, "linedef", u32::from(s.linedef), linedefs.len()));
            }
            segs.push(s);
        }
        let d = need("SSECTORS")?;
        let n = records("SSECTORS", d, 4)?;
        let mut subsectors = Vec::with_capacity(n);
        for k in 0..n {
            let (count, first) = (u16_at(d, 4 * k), u16_at(d, 4 * k + 2));
            if count == 0 || first as usize + count as usize > segs.len() {
                return Err(bad("SSECTORS", k, "seg range end", u32::from(first) + u32::from(count), segs.len()));
            }
            subsectors.push((count, first));
        }
        let d = need("NODES")?;
        let n = records("NODES", d, 28)?;
        let mut nodes = Vec::with_capacity(n);
        for k in 0..n {
            let r = &d[28 * k..28 * k + 28];
            let children = [u16_at(r, 24), u16_at(r, 26)];
            for c in children {
                let (is_ss, idx) = (c & 0x8000 != 0, (c & 0x7FFF) as usize);
                if (is_ss && idx >= subsectors.len()) || (!is_ss && idx >= k) {
                    return Err(bad("NODES", k, "child", u32::from(c), if is_ss { subsectors.len() } else { k }));
                }
            }
            nodes.push(WadNode { x: i16_at(r, 0), y: i16_at(r, 2), dx: i16_at(r, 4), dy: i16_at(r, 6), children });
        }
        Ok(ShippedNodes { segs, subsectors, nodes })
    }
}

/// "No sidedef" in a linedef's side fields.
pub const NO_SIDE: u16 = 0xFFFF;

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WadThing {
    pub x: i16,
    pub y: i16,
    pub angle: i16,
    pub kind: u16,
    pub flags: u16,
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WadLinedef {
    pub v1: u16,
    pub v2: u16,
    pub flags: u16,
    pub special: i16,
    pub tag: i16,
    pub right: u16,
    pub left: u16,
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WadSidedef {
    pub x_offset: i16,
    pub y_offset: i16,
    pub upper: String,
    pub lower: String,
    pub middle: String,
    pub sector: u16,
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WadSector {
    pub floor: i16,
    pub ceiling: i16,
    pub floor_flat: String,
    pub ceiling_flat: String,
    pub light: i16,
    pub special: i16,
    pub tag: i16,
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WadSeg {
    pub v1: u16,
    pub v2: u16,
    pub angle: i16,
    pub linedef: u16,
    pub side: i16,
    pub offset: i16,
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WadNode {
    pub x: i16,
    pub y: i16,
    pub dx: i16,
    pub dy: i16,
    /// `[right, left]`; bit 15 marks a subsector.
    pub children: [u16; 2],
}

/// A map's shipped BSP, as read (vanilla format).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShippedNodes {
    pub segs: Vec<WadSeg>,
    /// `(seg count, first seg)`.
    pub subsectors: Vec<(u16, u16)>,
    pub nodes: Vec<WadNode>,
}

impl ShippedNodes {
    /// (max, average) subsector depth, root at depth 0 → leaves of a one-node tree at depth 1.
    #[must_use]
    pub fn depth(&self) -> (usize, f64) {
        if self.nodes.is_empty() {
            return (0, 0.0);
        }
        let mut stack = vec![(self.nodes.len() as u16 - 1, 0usize)];
        let (mut max, mut sum, mut count) = (0, 0, 0);
        while let Some((c, d)) = stack.pop() {
            if c & 0x8000 != 0 {
                max = max.max(d);
                sum += d;
                count += 1;
            } else if let Some(n) = self.nodes.get(c as usize) {
                for ch in n.children {
                    stack.push((ch, d + 1));
                }
            }
        }
        (max, if count == 0 { 0.0 } else { sum as f64 / f64::from(count) })
    }

    /// Splits: segs beyond one per linedef side that has any.
    #[must_use]
    pub fn splits(&self) -> usize {
        let mut sides: Vec<(u16, i16)> = self.segs.iter().map(|s| (s.linedef, s.side)).collect();
        sides.sort_unstable();
        sides.dedup();
        self.segs.len() - sides.len()
    }
}

/// One map's data as read from a WAD.
#[derive(Clone, Debug)]
pub struct DoomMap {
    pub name: String,
    pub things: Vec<WadThing>,
    pub linedefs: Vec<WadLinedef>,
    pub sidedefs: Vec<WadSidedef>,
    pub vertexes: Vec<(i16, i16)>,
    pub sectors: Vec<WadSector>,
    /// The nodes that came with the map, if present and valid.
    pub shipped: Option<ShippedNodes>,
    pub reject: Vec<u8>,
    pub blockmap: Vec<u8>,
}
