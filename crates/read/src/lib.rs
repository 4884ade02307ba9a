//! Reading input files defensively: regular files only, a size cap checked before reading.
//!
//! [`read_capped`] reads a whole file when the path (symbolic links followed) names a regular
//! file — a FIFO, device, socket or folder is refused without blocking: the type is checked
//! before opening, the file is opened non-blocking and checked again on the open handle — whose
//! size is within the cap, and bounds the read itself by the cap (a file that grows while being
//! read is refused, not read on). [`read_text_capped`] adds UTF-8 and drops a byte-order mark.
//! Failures are a [`ReadError`]; each caller words its message (the scene and kinematics
//! crates, which read every input file of handey through here).
//!
//! ```
//! use handey_read::{ReadError, read_text_capped};
//! let dir = tempfile::tempdir()?;
//! let path = dir.path().join("a.ron");
//! std::fs::write(&path, "\u{feff}Gripper()")?;
//! assert_eq!(read_text_capped(&path, 100)?, "Gripper()");
//! assert!(matches!(
//!     read_text_capped(&path, 4),
//!     Err(ReadError::TooLarge { size: 12, cap: 4 })
//! ));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::io::Read;
use std::path::Path;

/// Why a file was not read.
#[derive(Debug)]
#[non_exhaustive]
pub enum ReadError {
    /// The OS error (missing file, no permission, read failure).
    Io(std::io::Error),
    /// The path names something other than a regular file; the sentence says what and what
    /// to do ("it is a folder, not a file").
    NotRegular(&'static str),
    /// The file is larger than the cap (its size when known before reading, else the bytes
    /// read, one past the cap).
    TooLarge {
        /// Size in bytes.
        size: u64,
        /// The cap in bytes.
        cap: u64,
    },
    /// The file is not UTF-8 text ([`read_text_capped`]).
    NotUtf8 {
        /// Offset of the first invalid byte.
        offset: usize,
    },
}

impl std::fmt::Display for ReadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReadError::Io(e) => write!(f, "{e}"),
            ReadError::NotRegular(problem) => f.write_str(problem),
            ReadError::TooLarge { size, cap } => {
                write!(f, "the file is {size} bytes, over the limit of {cap} bytes")
            }
            ReadError::NotUtf8 { offset } => write!(
                f,
                "the file is not UTF-8 text (invalid byte at offset {offset}); save it as UTF-8"
            ),
        }
    }
}

impl std::error::Error for ReadError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ReadError::Io(e) => Some(e),
            _ => None,
        }
    }
}

impl From<std::io::Error> for ReadError {
    fn from(e: std::io::Error) -> Self {
        ReadError::Io(e)
    }
}

/// Why `meta` is not a readable input file: the sentence after the path.
fn kind_problem(meta: &std::fs::Metadata) -> Option<&'static str> {
    let t = meta.file_type();
    if t.is_file() {
        return None;
    }
    if t.is_dir() {
        return Some("it is a folder, not a file");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return Some("it is a named pipe (FIFO), not a regular file; give the path of a file");
        }
        if t.is_char_device() || t.is_block_device() {
            return Some("it is a device, not a regular file; give the path of a file");
        }
        if t.is_socket() {
            return Some("it is a socket, not a regular file; give the path of a file");
        }
    }
    Some("it is not a regular file; give the path of a file")
}

#[cfg(unix)]
fn open_nonblocking(path: &Path) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::OpenOptionsExt;
    std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
}

#[cfg(not(unix))]
fn open_nonblocking(path: &Path) -> std::io::Result<std::fs::File> {
    std::fs::File::open(path)
}

/// `Ok` for a regular file of at most `cap` bytes.
fn check(meta: &std::fs::Metadata, cap: u64) -> Result<(), ReadError> {
    if let Some(problem) = kind_problem(meta) {
        return Err(ReadError::NotRegular(problem));
    }
    if meta.len() > cap {
        return Err(ReadError::TooLarge {
            size: meta.len(),
            cap,
        });
    }
    Ok(())
}

/// Reads the whole of `path`, a regular file of at most `cap` bytes.
///
/// # Errors
/// [`ReadError::Io`], [`ReadError::NotRegular`], [`ReadError::TooLarge`].
pub fn read_capped(path: &Path, cap: u64) -> Result<Vec<u8>, ReadError> {
    // The type first, following symbolic links, so that a FIFO is never opened.
    check(&std::fs::metadata(path)?, cap)?;
    let file = open_nonblocking(path)?;
    // Again on the open handle: the path may have been replaced in between.
    let meta = file.metadata()?;
    check(&meta, cap)?;
    let mut bytes = Vec::with_capacity(usize::try_from(meta.len()).unwrap_or(0));
    file.take(cap.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > cap {
        return Err(ReadError::TooLarge {
            size: bytes.len() as u64,
            cap,
        });
    }
    Ok(bytes)
}

/// [`read_capped`] as UTF-8 text, a leading byte-order mark removed.
///
/// # Errors
/// As [`read_capped`], or [`ReadError::NotUtf8`].
pub fn read_text_capped(path: &Path, cap: u64) -> Result<String, ReadError> {
    let bytes = read_capped(path, cap)?;
    let text = String::from_utf8(bytes).map_err(|e| ReadError::NotUtf8 {
        offset: e.utf8_error().valid_up_to(),
    })?;
    Ok(match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_string(),
        None => text,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn each_refusal_is_its_own_variant() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.ron");
        std::fs::write(&p, "\u{feff}Gripper()").unwrap();
        assert_eq!(read_capped(&p, 12).unwrap().len(), 12);
        assert_eq!(read_text_capped(&p, 12).unwrap(), "Gripper()");
        let too_large = read_capped(&p, 11);
        assert!(matches!(
            too_large,
            Err(ReadError::TooLarge { size: 12, cap: 11 })
        ));
        let folder = read_capped(dir.path(), 100);
        assert!(matches!(folder, Err(ReadError::NotRegular(m)) if m.contains("folder")));
        let missing = read_capped(&dir.path().join("missing"), 100);
        assert!(
            matches!(missing, Err(ReadError::Io(e)) if e.kind() == std::io::ErrorKind::NotFound)
        );
        std::fs::write(&p, [b'a', 0xff, b'b']).unwrap();
        let bad = read_text_capped(&p, 100);
        assert!(matches!(bad, Err(ReadError::NotUtf8 { offset: 1 })));
    }

    #[cfg(unix)]
    #[test]
    fn devices_and_fifos_are_refused_without_reading() {
        let e = read_capped(Path::new("/dev/zero"), 100).unwrap_err();
        assert!(e.to_string().contains("is a device"), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("fifo");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            let e = read_capped(&fifo, 100).unwrap_err();
            assert!(e.to_string().contains("named pipe"), "{e}");
        }
    }
}
