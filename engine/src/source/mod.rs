//! Map sources: the formats a level is compiled from, parsed and validated, every error with a
//! location (file:line:col and the element index).

pub mod art;
pub mod builder;
pub mod map2d;
pub mod map3d;
pub mod procedural;
pub mod quake;
pub mod ron_locate;
pub mod texdir;
pub mod wad;
pub mod wad2;

use std::fmt;
use std::path::{Path, PathBuf};

use crate::diag::{Location, Warning};
pub use map2d::Map2D;

/// A parsed, validated map of any family.
#[derive(Clone, Debug, PartialEq)]
pub enum Source {
    Map2D(Map2D),
    Map3D(map3d::Map3D),
}

impl Source {
    #[must_use]
    pub fn name(&self) -> &str {
        match self {
            Source::Map2D(m) => &m.name,
            Source::Map3D(m) => &m.name,
        }
    }
}

/// Why a source could not be read.
#[derive(Debug, thiserror::Error)]
pub enum SourceError {
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{location}: {kind}")]
    Invalid { location: Box<Location>, kind: Invalid },
    #[error(transparent)]
    Wad(#[from] wad::WadError),
    #[error("{}: a WAD holds several maps; name the one to use (it has: {})", path.display(), maps.join(" "))]
    WadNeedsMap { path: PathBuf, maps: Vec<String> },
}

impl SourceError {
    pub(crate) fn syntax(path: &Path, e: &ron::error::SpannedError) -> SourceError {
        SourceError::Invalid {
            location: Box::new(Location::file(path).at(e.span.start.line, e.span.start.col)),
            kind: Invalid::Syntax(e.code.to_string()),
        }
    }

    /// The rule that was broken, when the input was read but refused.
    #[must_use]
    pub fn invalid(&self) -> Option<&Invalid> {
        match self {
            SourceError::Invalid { kind, .. } => Some(kind),
            _ => None,
        }
    }
}

/// The rules a source can break. Each names what it found.
#[derive(Clone, Debug, PartialEq)]
pub enum Invalid {
    Syntax(String),
    UnknownFormat(String),
    UnsupportedVersion {
        found: u32,
        supported: u32,
    },
    Empty,
    BadCoordinate {
        value: f64,
        limit: f64,
    },
    FloorAboveCeiling {
        floor: f64,
        ceiling: f64,
    },
    DanglingVertex {
        vertex: u32,
        count: usize,
    },
    DanglingSector {
        side: &'static str,
        sector: u32,
        count: usize,
    },
    ZeroLength {
        v1: u32,
        v2: u32,
    },
    SameSectorSameFacing {
        sector: u32,
    },
    SideFacesAway {
        side: &'static str,
        sector: u32,
    },
    SectorUnused,
    SectorNotClosed {
        vertex: u32,
        x: f64,
        y: f64,
        leaving: u32,
        arriving: u32,
        lines: Vec<usize>,
    },
    NoPlayerStart,
    /// A 3D RON map without an `info_player_start` entity (a Quake `.map` only warns, as qbsp).
    NoPlayerStartEntity,
    PlayerStartOutside {
        x: f64,
        y: f64,
    },
    Picture(String),
}

impl fmt::Display for Invalid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Invalid::Syntax(m) => write!(f, "syntax error: {m}"),
            Invalid::UnknownFormat(m) => write!(f, "unknown map format: {m}"),
            Invalid::UnsupportedVersion { found, supported } => {
                write!(f, "unsupported format version {found} (this build reads version {supported})")
            }
            Invalid::Empty => write!(f, "the map has no lines or no sectors"),
            Invalid::BadCoordinate { value, limit } => {
                write!(f, "coordinate {value} is not a finite number within ±{limit:e}")
            }
            Invalid::FloorAboveCeiling { floor, ceiling } => {
                write!(f, "floor height {floor} is above ceiling height {ceiling}")
            }
            Invalid::DanglingVertex { vertex, count } => {
                write!(f, "vertex index {vertex} does not exist (the map has {count} vertices)")
            }
            Invalid::DanglingSector { side, sector, count } => {
                write!(f, "{side} side names sector {sector}, which does not exist (the map has {count} sectors)")
            }
            Invalid::ZeroLength { v1, v2 } => {
                write!(f, "zero-length line: its vertices {v1} and {v2} are at the same point")
            }
            Invalid::SameSectorSameFacing { sector } => write!(
                f,
                "two-sided line has sector {sector} on both sides, but both sides face the same way \
                 (one side is outside sector {sector}); make it one-sided or fix the sector"
            ),
            Invalid::SideFacesAway { side, sector } => write!(
                f,
                "the {side} side faces away from its sector {sector} (the front is on the right of v1 -> v2; \
                 swap v1 and v2 or the sides)"
            ),
            Invalid::SectorUnused => write!(f, "no line side refers to this sector"),
            Invalid::SectorNotClosed { vertex, x, y, leaving, arriving, lines } => write!(
                f,
                "sector does not close at vertex {vertex} ({x}, {y}): its boundary arrives there {arriving} time(s) \
                 but leaves {leaving} time(s) (lines touching it: {lines:?}; a wall is missing or points the wrong way)"
            ),
            Invalid::NoPlayerStart => write!(f, "the map has no player start (a thing with kind: PlayerStart)"),
            Invalid::NoPlayerStartEntity => {
                write!(f, "the map has no player start (an entity with classname: \"info_player_start\" and an origin)")
            }
            Invalid::PlayerStartOutside { x, y } => write!(f, "the player start ({x}, {y}) is outside every sector"),
            Invalid::Picture(m) => write!(f, "{m}"),
        }
    }
}

/// The result of reading a source: the map and any warnings.
pub type Loaded = (Source, Vec<Warning>);

/// Parse a native RON map held in memory (2D or 3D), dispatching on the leading struct name
/// (files are read with [`load`]).
pub fn parse_ron(text: &str, path: &Path) -> Result<Loaded, SourceError> {
    match leading_ident(text) {
        Some("Map2D") => {
            let (m, w) = Map2D::from_ron(text, path)?;
            Ok((Source::Map2D(m), w))
        }
        Some("Map3D") => {
            let (mut m, w) = map3d::from_ron(text, path)?;
            // Without texture WADs (see `load`), procedural pictures, as the 2D maps.
            if !names_wads(&m) {
                m.art = Some(std::sync::Arc::new(procedural::quake_art(&m)));
            }
            Ok((Source::Map3D(m), w))
        }
        other => {
            let (line, col) = first_token_position(text);
            Err(SourceError::Invalid {
                location: Box::new(Location::file(path).at(line, col)),
                kind: Invalid::UnknownFormat(format!(
                    "expected the file to start with `Map2D(` or `Map3D(`, found {}",
                    other.map_or("something else".to_string(), |s| format!("`{s}`"))
                )),
            })
        }
    }
}

/// Does a 3D map's worldspawn name texture WADs (`wad`)?
fn names_wads(m: &map3d::Map3D) -> bool {
    m.entities.first().is_some_and(|e| e.keys.contains_key("wad"))
}

/// True if the file starts like a WAD.
#[must_use]
pub fn is_wad(path: &Path) -> bool {
    crate::input::magic::<4>(path).is_some_and(|m| &m == b"IWAD" || &m == b"PWAD")
}

/// How a source is read into a map (settings of the importers, not of the compile).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ImportOptions {
    /// How a WAD's doors are drawn.
    pub doors: wad::import::Doors,
    /// Folders where a Quake map's texture WADs are looked for (after the map's own folder).
    pub wad_paths: Vec<std::path::PathBuf>,
}

/// Read a map source file, the one way in: a native RON map (2D or 3D), a Quake `.map` (its
/// texture WADs looked for in its own folder and `import.wad_paths`), or map `map` of a Doom WAD.
pub fn load(path: &Path, map: Option<&str>, import: &ImportOptions) -> Result<Loaded, SourceError> {
    if is_wad(path) || path.extension().is_some_and(|e| e.eq_ignore_ascii_case("wad")) {
        let wad = wad::Wad::open(path)?;
        let Some(name) = map else {
            return Err(SourceError::WadNeedsMap { path: path.to_path_buf(), maps: wad.map_names() });
        };
        let dm = wad.read_map(name)?;
        let (m, w) = wad::import::import_with(&wad, &dm, import.doors)?;
        return Ok((Source::Map2D(m), w));
    }
    load_text_file(path, import)
}

/// A RON or `.map` file (no WAD).
fn load_text_file(path: &Path, import: &ImportOptions) -> Result<Loaded, SourceError> {
    let bytes = crate::input::read(path, crate::input::Kind::Map)
        .map_err(|source| SourceError::Io { path: path.to_path_buf(), source })?;
    if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("map")) {
        // Quake maps are often Latin-1: read bytes as characters.
        let body = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(&bytes);
        let text: String = body.iter().map(|&b| b as char).collect();
        let (mut m, mut w) = quake::parse(&text, path)?;
        m.art = wad2::load(&m, path, &import.wad_paths, &mut w)?.map(std::sync::Arc::new);
        return Ok((Source::Map3D(m), w));
    }
    let text = String::from_utf8(bytes).map_err(|e| SourceError::Invalid {
        location: Box::new(Location::file(path)),
        kind: Invalid::Syntax(format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to())),
    })?;
    let (mut source, mut w) = parse_ron(&crate::input::strip_bom(text), path)?;
    match &mut source {
        // A native 3D map names its texture WADs (and PNG folders) as a Quake map does
        // (worldspawn `wad`).
        Source::Map3D(m) if names_wads(m) => {
            m.art = wad2::load(m, path, &import.wad_paths, &mut w)?.map(std::sync::Arc::new);
        }
        // A native 2D map lists Doom WADs and PNG folders in `textures`; without them (or when
        // none is found) the compile draws procedural pictures.
        Source::Map2D(m) if !m.textures.is_empty() => {
            m.art = texdir::doom_art(m, path, &import.wad_paths, &mut w)?.map(std::sync::Arc::new);
        }
        _ => {}
    }
    Ok((source, w))
}

/// The first identifier after comments, whitespace and `#![...]` attributes.
fn leading_ident(text: &str) -> Option<&str> {
    let rest = skip_preamble(text);
    let end = rest.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).unwrap_or(rest.len());
    (end > 0).then(|| &rest[..end])
}

fn skip_preamble(mut text: &str) -> &str {
    loop {
        let t = text.trim_start();
        if let Some(r) = t.strip_prefix("//") {
            text = r.find('\n').map_or("", |i| &r[i..]);
        } else if let Some(r) = t.strip_prefix("/*") {
            text = r.find("*/").map_or("", |i| &r[i + 2..]);
        } else if let Some(r) = t.strip_prefix("#") {
            text = r.find(']').map_or("", |i| &r[i + 1..]);
        } else {
            return t;
        }
    }
}

fn first_token_position(text: &str) -> (usize, usize) {
    let offset = text.len() - skip_preamble(text).len();
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}
