//! Writing output files so that a reader never sees half of one, and so that no write destroys a
//! file nobody named as output: a temporary file in the same directory, synced, then renamed over
//! the target. On any failure the target is untouched and the temporary removed. Levels, images,
//! WADs, CSV and pointfiles all go through here.
//!
//! What a write will not do:
//! - replace a file this process read as input (same file by identity, whatever its name), when
//!   the [`WritePolicy`] guards inputs (a program's does);
//! - replace an existing file that is not one of our outputs of the same kind (its first bytes
//!   differ from the new file's, or for text, it is not a `.csv`/`.pts`/`.lin`/`.svg`/`.prt`),
//!   unless the policy forces — the tools' `--force`;
//! - rename over a symlink (it writes, atomically, where the link points), a device or a FIFO
//!   (a character device or FIFO is written to directly, as `-o /dev/null` means; a block device
//!   or directory is refused).
//!
//! A temporary left by a killed writer (`.NAME.tmpPID` whose process is gone) is removed by the
//! next write of `NAME`.
//!
//! The policy is a value every write is given, built by a program from its flags; nothing here
//! is a process-wide switch. The one process-wide record is the log of files read: which files a
//! process has opened is a fact about the process, noted by [`crate::input`] wherever a loader
//! reads (a map's texture WADs, its OBJ props, a palette, …), which no caller could list.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Why an output could not be written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: refusing to write over {what}", path.display())]
    Refused { path: PathBuf, what: String },
}

/// What a write may replace. A program builds one from its flags ([`WritePolicy::program`]) and
/// passes it to every write; [`WritePolicy::default`] is a library's: it keeps files that are not
/// our outputs, but does not refuse the files this process read, which in a process shared with
/// other users of the engine (a test harness) may be anyone's.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WritePolicy {
    /// Refuse to replace a file this process read as input (same file by identity).
    pub guard_inputs: bool,
    /// Replace existing files that are not our outputs of the same kind (never a directory or a
    /// block device; never an input while `guard_inputs` holds): `--force`.
    pub force: bool,
}

impl WritePolicy {
    /// A program's policy: never over its inputs; `force` is its `--force`.
    #[must_use]
    pub const fn program(force: bool) -> Self {
        Self { guard_inputs: true, force }
    }

    /// The same policy for a file this run read and the user named as what to update in place
    /// (`mapc vis LEVEL`, `mapc light LEVEL`, as ericw-tools' vis and light rewrite their BSP):
    /// the one refusal left out is that it is an input. It is still replaced whole or not at all.
    #[must_use]
    pub const fn in_place(self) -> Self {
        Self { guard_inputs: false, ..self }
    }
}

/// The files this process has read, by identity (device, inode).
static INPUTS: Mutex<Vec<(u64, u64)>> = Mutex::new(Vec::new());

/// Note an opened input file (called by [`crate::input::read`]).
pub(crate) fn note_input(file: &std::fs::File) {
    use std::os::unix::fs::MetadataExt;
    if let Ok(m) = file.metadata() {
        let mut inputs = INPUTS.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if !inputs.contains(&(m.dev(), m.ino())) {
            inputs.push((m.dev(), m.ino()));
        }
    }
}

fn is_input(meta: &std::fs::Metadata) -> bool {
    use std::os::unix::fs::MetadataExt;
    INPUTS.lock().unwrap_or_else(std::sync::PoisonError::into_inner).contains(&(meta.dev(), meta.ino()))
}

/// Text outputs we write, by extension (their first bytes vary from file to file).
const TEXT_OUTPUTS: [&str; 5] = ["csv", "pts", "lin", "svg", "prt"];

/// True if an existing file at `path` (with metadata `meta`) is ours to replace with `bytes`.
fn is_replaceable(path: &Path, meta: &std::fs::Metadata, bytes: &[u8]) -> bool {
    if meta.len() == 0 {
        return true;
    }
    let mut head = [0u8; 8];
    let n = std::fs::File::open(path).and_then(|mut f| std::io::Read::read(&mut f, &mut head)).unwrap_or(0);
    let k = n.min(bytes.len()).min(4);
    if k == 4 && head[..4] == bytes[..4] {
        return true;
    }
    // Quake's three BSP versions are one kind of output (a map may move between BSP29 and BSP2).
    let bsp = |m: &[u8]| matches!(m, [29, 0, 0, 0] | b"BSP2" | b"2PSB");
    if k == 4 && bsp(&head[..4]) && bsp(&bytes[..4]) {
        return true;
    }
    let text = |b: &[u8]| std::str::from_utf8(b).is_ok_and(|s| !s.contains('\0'));
    path.extension().is_some_and(|e| TEXT_OUTPUTS.iter().any(|t| e.eq_ignore_ascii_case(t)))
        && text(&head[..n])
        && text(&bytes[..bytes.len().min(512)])
}

/// Where a write to `path` lands: `path` itself, or the end of its chain of symlinks.
fn resolve(path: &Path) -> std::io::Result<PathBuf> {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let target = std::fs::read_link(&p)?;
                p = match p.parent() {
                    Some(dir) if target.is_relative() => dir.join(target),
                    _ => target,
                };
            }
            _ => return Ok(p),
        }
    }
    Err(std::io::Error::other("too many levels of symbolic links"))
}

/// Remove `.NAME.tmpPID` files in `dir` whose writer process no longer exists.
fn remove_stale_temporaries(dir: &Path, name: &str) {
    let prefix = format!(".{name}.tmp");
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let file = e.file_name();
        let Some(pid) = file.to_str().and_then(|f| f.strip_prefix(&prefix)) else { continue };
        if pid.parse::<u32>().is_ok() && !Path::new("/proc").join(pid).exists() && Path::new("/proc/self").exists() {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// Check, before any work, that `path` can be an output: its folder exists and is a folder, and
/// `path` is not a directory or a block device. Writing checks everything again (and what this
/// cannot know yet: the new bytes, and whether the file was read as an input); this is so that a
/// long compile does not end in "No such file or directory".
pub fn check_destination(path: &Path) -> Result<(), WriteError> {
    let refuse = |what: String| WriteError::Refused { path: path.to_path_buf(), what };
    let target = resolve(path).map_err(|source| WriteError::Io { path: path.to_path_buf(), source })?;
    let dir = target.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => return Err(refuse(format!("a path whose folder {} is not a folder", dir.display()))),
        Err(_) => {
            return Err(WriteError::Refused {
                path: path.to_path_buf(),
                what: format!("a path in a folder that does not exist: {} (create it first)", dir.display()),
            })
        }
    }
    if let Ok(meta) = std::fs::metadata(&target) {
        use std::os::unix::fs::FileTypeExt;
        if meta.is_dir() {
            return Err(refuse("a directory".into()));
        }
        if meta.file_type().is_block_device() {
            return Err(refuse("a block device".into()));
        }
    }
    Ok(())
}

/// Write `bytes` to `path` atomically, as `policy` allows (see the module doc for what it
/// refuses).
pub fn write(path: &Path, bytes: &[u8], policy: WritePolicy) -> Result<(), WriteError> {
    let io = |source| WriteError::Io { path: path.to_path_buf(), source };
    let refuse = |what: String| WriteError::Refused { path: path.to_path_buf(), what };
    let target = resolve(path).map_err(io)?;
    if let Ok(meta) = std::fs::metadata(&target) {
        use std::os::unix::fs::FileTypeExt;
        let ft = meta.file_type();
        if policy.guard_inputs && is_input(&meta) {
            return Err(refuse("an input of this run (choose another output)".into()));
        }
        if ft.is_dir() {
            return Err(refuse("a directory".into()));
        }
        if ft.is_block_device() {
            return Err(refuse("a block device".into()));
        }
        if ft.is_char_device() || ft.is_fifo() {
            // Written in place: renaming would replace the device or FIFO with a file.
            return std::fs::OpenOptions::new()
                .write(true)
                .open(&target)
                .and_then(|mut f| f.write_all(bytes))
                .map_err(io);
        }
        if !ft.is_file() {
            return Err(refuse("something that is not a regular file".into()));
        }
        if !policy.force && !is_replaceable(&target, &meta, bytes) {
            return Err(refuse(format!(
                "an existing file that is not an output of this kind{} (pass --force to replace it)",
                if target == path { String::new() } else { format!(" ({})", target.display()) }
            )));
        }
    }
    let dir = target.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = target.file_name().map_or_else(|| "output".into(), |n| n.to_string_lossy().into_owned());
    remove_stale_temporaries(dir, &name);
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, &target)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("sightline-atomic-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_missing_folder_is_named_before_any_work() {
        let d = scratch("nodir");
        let e = check_destination(&d.join("nodir/x.lvl")).unwrap_err().to_string();
        assert!(e.contains("does not exist") && e.contains("nodir"), "{e}");
        assert!(check_destination(&d.join("x.lvl")).is_ok());
        assert!(check_destination(&d).unwrap_err().to_string().contains("a directory"));
        assert!(check_destination(Path::new("/dev/null")).is_ok());
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_foreign_file_is_kept_and_our_own_kind_is_replaced() {
        let d = scratch("foreign");
        let p = d.join("room.lvl");
        std::fs::write(&p, "Map2D(version: 1)").unwrap();
        let e = write(&p, b"SLVL....", WritePolicy::default()).unwrap_err().to_string();
        assert!(e.contains("--force"), "{e}");
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "Map2D(version: 1)");
        std::fs::write(&p, b"SLVLold").unwrap();
        write(&p, b"SLVLnew", WritePolicy::default()).unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"SLVLnew");
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn the_policy_decides_over_inputs_and_foreign_files() {
        let d = scratch("policy");
        let input = d.join("read.lvl");
        std::fs::write(&input, b"SLVLold").unwrap();
        // Made first: once the input is replaced, its inode number may be handed to a new file.
        let foreign = d.join("notes.lvl");
        std::fs::write(&foreign, "my notes").unwrap();
        crate::input::read(&input, crate::input::Kind::Level).unwrap();
        let e = write(&input, b"SLVLnew", WritePolicy::program(true)).unwrap_err().to_string();
        assert!(e.contains("an input of this run"), "{e}");
        assert_eq!(std::fs::read(&input).unwrap(), b"SLVLold");
        write(&input, b"SLVLnew", WritePolicy::program(false).in_place()).unwrap();
        assert_eq!(std::fs::read(&input).unwrap(), b"SLVLnew");
        assert!(write(&foreign, b"SLVL", WritePolicy::program(false)).is_err());
        write(&foreign, b"SLVL", WritePolicy::program(true)).unwrap();
        assert_eq!(std::fs::read(&foreign).unwrap(), b"SLVL");
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_symlink_is_written_through_and_stays_a_link() {
        let d = scratch("link");
        let target = d.join("real.png");
        std::fs::write(&target, b"\x89PNGold").unwrap();
        let link = d.join("link.png");
        std::os::unix::fs::symlink("real.png", &link).unwrap();
        write(&link, b"\x89PNGnew", WritePolicy::default()).unwrap();
        assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
        assert_eq!(std::fs::read(&target).unwrap(), b"\x89PNGnew");
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_character_device_is_written_in_place_and_stale_temporaries_go() {
        write(Path::new("/dev/null"), b"anything", WritePolicy::default()).unwrap();
        assert!(!std::fs::metadata("/dev/null").unwrap().file_type().is_file());
        let d = scratch("stale");
        // A pid far above any the kernel hands out.
        let stale = d.join(".out.csv.tmp4999999");
        std::fs::write(&stale, b"half").unwrap();
        write(&d.join("out.csv"), b"a,b\n", WritePolicy::default()).unwrap();
        assert!(!stale.exists());
        std::fs::remove_dir_all(&d).unwrap();
    }
}
