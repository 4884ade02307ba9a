//! Reading input files defensively: regular files only, a size cap checked before reading.
//!
//! Every file this crate reads (URDF, OPW parameters, collision meshes, tables) goes through
//! [`read_capped`], the shared reader of [`handey_read`] (regular files only, the size cap
//! checked before and during the read) with this crate's caps and wording.

use handey_read::ReadError;
use std::io::{Error, ErrorKind};
use std::path::Path;

/// Largest URDF file read (bytes): 32 MiB (xacro-expanded industrial URDFs are a few MB).
pub const MAX_URDF_FILE_BYTES: u64 = 32 << 20;
/// Largest OPW parameter file read (bytes): 1 MiB (seven numbers and a few names).
pub const MAX_OPW_FILE_BYTES: u64 = 1 << 20;
/// Largest collision mesh read (bytes): 256 MiB.
pub const MAX_ROBOT_MESH_FILE_BYTES: u64 = 256 << 20;
/// Largest table file read (bytes): the largest table [`Table::build`](crate::Table::build)
/// makes, [`MAX_TABLE_BUILD_BYTES`](crate::MAX_TABLE_BUILD_BYTES), plus 1 MiB of header.
pub const MAX_TABLE_FILE_BYTES: u64 = crate::MAX_TABLE_BUILD_BYTES + (1 << 20);

fn invalid(message: String) -> Error {
    Error::new(ErrorKind::InvalidInput, message)
}

fn too_large(size: u64, cap: u64, what: &str) -> Error {
    invalid(format!(
        "the file is {size} bytes, over the limit of {cap} bytes ({} MiB) for a {what}",
        cap >> 20
    ))
}

/// The shared reader's refusal as an I/O error of this crate's wording.
fn io_error(e: ReadError, what: &str) -> Error {
    match e {
        ReadError::Io(e) => e,
        ReadError::TooLarge { size, cap } => too_large(size, cap, what),
        ReadError::NotUtf8 { .. } => Error::new(ErrorKind::InvalidData, e.to_string()),
        other => invalid(other.to_string()),
    }
}

/// Reads the whole of `path`, a regular file of at most `cap` bytes ([`handey_read`]); `what`
/// names the kind of file in the message ("URDF file").
///
/// # Errors
/// The OS error, or [`ErrorKind::InvalidInput`] with a sentence: not a regular file, or over
/// the cap with both sizes.
pub(crate) fn read_capped(path: &Path, cap: u64, what: &str) -> std::io::Result<Vec<u8>> {
    handey_read::read_capped(path, cap).map_err(|e| io_error(e, what))
}

/// [`read_capped`] as UTF-8 text, a leading byte-order mark removed.
///
/// # Errors
/// As [`read_capped`], or [`ErrorKind::InvalidData`] when the file is not UTF-8.
pub(crate) fn read_text_capped(path: &Path, cap: u64, what: &str) -> std::io::Result<String> {
    handey_read::read_text_capped(path, cap).map_err(|e| io_error(e, what))
}
