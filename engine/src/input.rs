//! Reading input files with limits: only regular files (a FIFO would block forever, `/dev/zero`
//! would be read until memory runs out), and no more bytes than the kind of input can need.
//! Every loader (maps, WADs, levels, models, heightmaps, scripts, camera paths) reads through here,
//! and each read notes the file's identity so that a guarded process never writes over an input
//! (see [`crate::atomic`]).

use std::io::Read;
use std::path::Path;

/// What a file is read as, and the most bytes it may have.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A RON or Quake `.map` source.
    Map,
    /// A Doom WAD.
    Wad,
    /// A compiled level.
    Level,
    /// A Quake BSP (BSP29 or BSP2).
    Bsp,
    /// An OBJ prop model.
    Model,
    /// A heightmap PNG.
    Heightmap,
    /// A texture picture (PNG) from a map's texture folder.
    Picture,
    /// A walk script or a camera path.
    Script,
}

impl Kind {
    /// The most bytes an input of this kind may have. The largest real inputs are far below:
    /// Freedoom 2's WAD is 29 MB, the biggest shipped Quake source 1.6 MB, the biggest level we
    /// write from them under 40 MB.
    #[must_use]
    pub const fn limit(self) -> u64 {
        match self {
            Kind::Map => 64 << 20,
            Kind::Wad | Kind::Level | Kind::Bsp => 1 << 30,
            Kind::Model | Kind::Heightmap => 256 << 20,
            Kind::Picture => 64 << 20,
            Kind::Script => 16 << 20,
        }
    }

    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Kind::Map => "a map source",
            Kind::Wad => "a WAD",
            Kind::Level => "a level",
            Kind::Bsp => "a Quake BSP",
            Kind::Model => "a model",
            Kind::Heightmap => "a heightmap",
            Kind::Picture => "a texture picture",
            Kind::Script => "a script",
        }
    }
}

/// A byte count for messages: `812 bytes`, `3.2 MB`, `1.1 GB`.
#[must_use]
pub fn size_text(bytes: u64) -> String {
    match bytes {
        b if b < 10_000 => format!("{b} bytes"),
        b if b < 10_000_000 => format!("{:.1} KB", b as f64 / 1e3),
        b if b < 10_000_000_000 => format!("{:.1} MB", b as f64 / 1e6),
        b => format!("{:.1} GB", b as f64 / 1e9),
    }
}

/// What a path is when it is not a regular file.
fn not_regular(ft: std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if ft.is_dir() {
        "a directory"
    } else if ft.is_fifo() {
        "a FIFO"
    } else if ft.is_char_device() {
        "a character device"
    } else if ft.is_block_device() {
        "a block device"
    } else if ft.is_socket() {
        "a socket"
    } else {
        "not a regular file"
    }
}

fn invalid(message: String) -> std::io::Error {
    std::io::Error::new(std::io::ErrorKind::InvalidInput, message)
}

/// Check that `path` is a regular file within `kind`'s limit, without opening it; its size.
pub fn check(path: &Path, kind: Kind) -> std::io::Result<u64> {
    let meta = std::fs::metadata(path)?;
    if !meta.file_type().is_file() {
        return Err(invalid(format!("is {}; {} must be a regular file", not_regular(meta.file_type()), kind.name())));
    }
    if meta.len() > kind.limit() {
        return Err(invalid(format!(
            "is {}; {} may be at most {}",
            size_text(meta.len()),
            kind.name(),
            size_text(kind.limit())
        )));
    }
    Ok(meta.len())
}

/// Read all of `path` as `kind`: refused if it is not a regular file or is larger than the limit
/// (checked again while reading, for files whose size the file system does not know).
pub fn read(path: &Path, kind: Kind) -> std::io::Result<Vec<u8>> {
    let len = check(path, kind)?;
    let file = std::fs::File::open(path)?;
    crate::atomic::note_input(&file);
    let mut data = Vec::with_capacity(len as usize);
    file.take(kind.limit() + 1).read_to_end(&mut data)?;
    if data.len() as u64 > kind.limit() {
        return Err(invalid(format!(
            "grew past {} while being read; {} may be at most that",
            size_text(kind.limit()),
            kind.name()
        )));
    }
    Ok(data)
}

/// Read `path` as UTF-8 text (a leading byte-order mark is dropped).
pub fn read_text(path: &Path, kind: Kind) -> std::io::Result<String> {
    let bytes = read(path, kind)?;
    let text = String::from_utf8(bytes).map_err(|e| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("is not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        )
    })?;
    Ok(strip_bom(text))
}

/// `text` without a leading UTF-8 byte-order mark.
#[must_use]
pub fn strip_bom(text: String) -> String {
    match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_string(),
        None => text,
    }
}

/// The first `N` bytes of `path` if it is a regular file that has them (format sniffing; never
/// opens a FIFO or a device).
#[must_use]
pub fn magic<const N: usize>(path: &Path) -> Option<[u8; N]> {
    let meta = std::fs::metadata(path).ok()?;
    if !meta.file_type().is_file() {
        return None;
    }
    let mut magic = [0u8; N];
    std::fs::File::open(path).and_then(|mut f| f.read_exact(&mut magic)).ok()?;
    Some(magic)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_fifos_and_directories_are_refused_by_name() {
        let e = read(Path::new("/dev/zero"), Kind::Map).unwrap_err();
        assert!(e.to_string().contains("character device"), "{e}");
        let e = read(Path::new("/"), Kind::Wad).unwrap_err();
        assert!(e.to_string().contains("directory"), "{e}");
        assert_eq!(magic::<4>(Path::new("/dev/zero")), None);
    }

    #[test]
    fn a_file_over_the_limit_is_refused_with_both_sizes() {
        let dir = std::env::temp_dir().join(format!("sightline-input-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("big.txt");
        std::fs::write(&p, vec![b' '; (Kind::Script.limit() + 1) as usize]).unwrap();
        let e = read(&p, Kind::Script).unwrap_err().to_string();
        assert!(e.contains("16.8 MB") && e.contains("at most"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_byte_order_mark_is_dropped() {
        assert_eq!(strip_bom("\u{feff}Map2D(".into()), "Map2D(");
        assert_eq!(strip_bom("Map2D(".into()), "Map2D(");
    }
}
