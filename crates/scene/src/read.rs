//! Reading input files defensively: regular files only, a size cap checked before reading.
//!
//! Every file this crate reads (scene, gripper, mesh) goes through [`read_capped`], the shared
//! reader of [`handey_read`] (regular files only, refused without blocking; the size cap
//! checked before and during the read) with this crate's caps and wording.

use std::path::Path;

use handey_read::ReadError;

/// Largest scene file read (bytes): 16 MiB, a thousand times a typical scene; inline meshes
/// are limited to [`MAX_FACES`](crate::MAX_FACES) faces per object anyway.
pub const MAX_SCENE_FILE_BYTES: u64 = 16 << 20;
/// Largest gripper file read (bytes): 1 MiB (a gripper is eleven numbers).
pub const MAX_GRIPPER_FILE_BYTES: u64 = 1 << 20;
/// Largest mesh file read (bytes): 256 MiB, an ASCII STL of about the
/// [`MAX_MESH_TRIANGLES`](crate::MAX_MESH_TRIANGLES) limit.
pub const MAX_MESH_FILE_BYTES: u64 = 256 << 20;

/// A byte count for messages: `17.3 MB`, `512 kB`, `12 bytes`.
pub(crate) fn human_bytes(n: u64) -> String {
    let x = n as f64;
    if x >= 1e9 {
        format!("{:.1} GB", x / 1e9)
    } else if x >= 1e6 {
        format!("{:.1} MB", x / 1e6)
    } else if x >= 1e3 {
        format!("{:.0} kB", x / 1e3)
    } else {
        format!("{n} bytes")
    }
}

/// The shared reader's refusal as this crate's sentence (without the path).
fn message(e: ReadError, what: &str) -> String {
    match e {
        ReadError::TooLarge { size, cap } => format!(
            "the file is {} ({size} bytes), over the limit of {} for a {what}",
            human_bytes(size),
            human_bytes(cap)
        ),
        other => other.to_string(),
    }
}

/// Reads the whole of `path`, a regular file of at most `cap` bytes ([`handey_read`]); `what`
/// names the kind of file in the message ("scene file", "mesh file").
///
/// # Errors
/// A sentence (without the path) saying why: the OS error, not a regular file, or over the
/// cap with both sizes.
pub fn read_capped(path: &Path, cap: u64, what: &str) -> Result<Vec<u8>, String> {
    handey_read::read_capped(path, cap).map_err(|e| message(e, what))
}

/// [`read_capped`] as UTF-8 text, a leading byte-order mark removed.
///
/// # Errors
/// As [`read_capped`], or a sentence naming the first byte that is not UTF-8.
pub(crate) fn read_text_capped(path: &Path, cap: u64, what: &str) -> Result<String, String> {
    handey_read::read_text_capped(path, cap).map_err(|e| message(e, what))
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn regular_files_within_the_cap_are_read() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.ron");
        std::fs::write(&p, "\u{feff}Gripper()").unwrap();
        assert_eq!(read_text_capped(&p, 100, "x").unwrap(), "Gripper()");
        let e = read_capped(&p, 4, "scene file").unwrap_err();
        assert!(
            e.contains("over the limit of 4 bytes for a scene file"),
            "{e}"
        );
        let e = read_capped(dir.path(), 100, "x").unwrap_err();
        assert!(e.contains("is a folder"), "{e}");
        let e = read_capped(&dir.path().join("missing"), 100, "x").unwrap_err();
        assert!(e.contains("No such file"), "{e}");
        std::fs::write(&p, [b'a', 0xff, b'b']).unwrap();
        let e = read_text_capped(&p, 100, "x").unwrap_err();
        assert!(
            e.contains("not UTF-8 text (invalid byte at offset 1)"),
            "{e}"
        );
    }

    #[cfg(unix)]
    #[test]
    fn devices_are_refused_without_reading() {
        let e = read_capped(Path::new("/dev/zero"), 100, "x").unwrap_err();
        assert!(e.contains("is a device"), "{e}");
    }
}
