//! Output files: staged in memory, then each written atomically (temporary file + rename), so
//! an error or an interruption never leaves a half-written file behind.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::CliError;

/// Files to write under one output directory.
#[derive(Debug, Default)]
pub struct Outputs {
    files: Vec<(PathBuf, Vec<u8>)>,
}

impl Outputs {
    /// Adds a file (path relative to the output directory).
    pub fn add(&mut self, relative: impl Into<PathBuf>, bytes: impl Into<Vec<u8>>) {
        self.files.push((relative.into(), bytes.into()));
    }

    /// Number of staged files.
    pub fn len(&self) -> usize {
        self.files.len()
    }

    /// True when nothing is staged.
    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }

    /// The staged relative paths.
    pub fn paths(&self) -> impl Iterator<Item = &Path> {
        self.files.iter().map(|(p, _)| p.as_path())
    }

    /// Writes every file under `dir` (created if missing), each atomically.
    ///
    /// # Errors
    /// [`CliError::Io`] naming the file.
    pub fn write_all(&self, dir: &Path) -> Result<(), CliError> {
        for (rel, bytes) in &self.files {
            write_atomic(&dir.join(rel), bytes)?;
        }
        Ok(())
    }
}

/// Writes `bytes` to `path` through a temporary file in the same directory and a rename.
///
/// # Errors
/// [`CliError::Io`] naming the file and the step that failed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| CliError::io("create directory", dir, e))?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp).map_err(|e| CliError::io("create", &tmp, e))?;
        f.write_all(bytes)
            .map_err(|e| CliError::io("write", &tmp, e))?;
        f.sync_all().map_err(|e| CliError::io("sync", &tmp, e))?;
        std::fs::rename(&tmp, path).map_err(|e| CliError::io("rename into place", path, e))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
