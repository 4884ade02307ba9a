//! Output files and streams.
//!
//! Files: staged in memory, then written into a hidden staging folder inside the output folder;
//! only when every file is written and synced are the old files moved aside (the ones being
//! replaced and the stale handey outputs of an earlier run that this run does not write), and
//! the new ones renamed into place. Any failure puts the old files back and removes the new
//! ones: an errored run replaces nothing. Runs into one output folder take an advisory lock
//! (`.handey.lock`, released when the process ends, even by SIGKILL), so concurrent runs fail
//! fast with a clear message instead of mixing their files; leftovers of killed runs (hidden
//! staging folders and temporaries) are removed under the lock.
//!
//! Streams: [`say`] and [`warn`] print informational lines and ignore a closed or full
//! stream; [`write_stdout`] writes requested output (`--json`) and reports failure as an
//! error, so a broken pipe or a full disk is an exit code and a message, never a panic.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::CliError;

/// Files to write under one output directory.
#[derive(Debug, Default)]
pub struct Outputs {
    files: Vec<(PathBuf, Vec<u8>)>,
}

/// How the staged files are made durable before they are renamed into place (every scheme
/// syncs the folders the renames change afterwards). `benches/output.rs` compares them;
/// [`SyncScheme::default`] is the fastest measured on ext4.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SyncScheme {
    /// Each file written and `fsync`ed in turn (one journal commit per file).
    Sequential,
    /// Every file written first, then all `fsync`ed at once from parallel threads (the
    /// file system joins them into few journal commits).
    Parallel,
    /// Each file written and its `fsync` started on a thread of its own as soon as it is
    /// staged ([`Staged::add`]), so that the disk works while the next output is drawn;
    /// [`Staged::commit`] waits for them all.
    #[default]
    Pipelined,
    /// Every file written first, then one `syncfs` of the output folder's file system (Linux;
    /// elsewhere as [`SyncScheme::Parallel`]). Also waits for other programs' data there.
    FileSystem,
    /// No sync at all: not durable (a crash may leave empty or old files). For comparison only.
    NoSync,
}

/// Which existing files of an output folder are stale outputs of an earlier run: a folder
/// relative to the output folder (`""` for itself) and a test on file names in it.
pub type StaleRule = (&'static str, fn(&str) -> bool);

/// The files `handey plan` writes: `plan.json`, `plan.svg`, `plan.html` and the `figNN-*.svg`
/// figures.
pub const PLAN_OUTPUTS: &[StaleRule] = &[
    ("", is_plan_output),
    ("explain", is_svg),
    ("leg-1", is_plan_output),
    ("leg-2", is_plan_output),
    ("leg-3", is_plan_output),
    ("leg-4", is_plan_output),
    ("leg-5", is_plan_output),
];

/// The files `handey cspace` writes: `meta.json`, and `*.pbm` at the top and per phase.
pub const CSPACE_OUTPUTS: &[StaleRule] = &[
    ("", is_cspace_output),
    ("pickup", is_pbm),
    ("putdown", is_pbm),
];

fn is_svg(name: &str) -> bool {
    name.ends_with(".svg")
}

fn is_plan_output(name: &str) -> bool {
    matches!(
        name,
        "plan.json" | "plan.svg" | "plan.html" | "regrasp.json"
    ) || (name.starts_with("fig") && name.ends_with(".svg"))
}

fn is_cspace_output(name: &str) -> bool {
    name == "meta.json" || is_pbm(name)
}

fn is_pbm(name: &str) -> bool {
    name.ends_with(".pbm")
}

/// The name of the lock file in an output folder.
pub const LOCK_FILE: &str = ".handey.lock";
const STAGING_PREFIX: &str = ".handey-staging-";
const OLD_PREFIX: &str = ".handey-old-";

/// An output folder locked for this run (the lock is released when this is dropped or the
/// process ends).
#[derive(Debug)]
pub struct OutputDir {
    dir: PathBuf,
    _lock: Option<std::fs::File>,
    /// This run created the folder ([`OutputDir::discard`] removes it again).
    created: bool,
}

impl OutputDir {
    /// Creates `dir` if needed and locks it: see [`OutputDir::lock_existing`].
    ///
    /// # Errors
    /// [`CliError::Io`] when the folder or its lock file cannot be created,
    /// [`CliError::Busy`] when another run holds the lock.
    pub fn lock(dir: &Path) -> Result<OutputDir, CliError> {
        let created = std::fs::symlink_metadata(dir).is_err();
        std::fs::create_dir_all(dir).map_err(|e| CliError::io("create directory", dir, e))?;
        let mut out = OutputDir::lock_existing(dir)?
            .ok_or_else(|| CliError::io("lock", dir, std::io::ErrorKind::NotFound.into()))?;
        out.created = created;
        Ok(out)
    }

    /// For a run that failed after locking: removes the folder again when this run created
    /// it and nothing but the lock file is in it (a failed run creates nothing).
    pub fn discard(self) {
        if self.created && self._lock.is_some() {
            let _ = std::fs::remove_file(self.dir.join(LOCK_FILE));
            let _ = std::fs::remove_dir(&self.dir);
        }
    }

    /// Locks `dir` when it exists (`None` when it does not: nothing to protect yet, and a
    /// run that fails creates nothing), then removes the leftovers of killed runs.
    ///
    /// # Errors
    /// As [`OutputDir::lock`].
    pub fn lock_existing(dir: &Path) -> Result<Option<OutputDir>, CliError> {
        match std::fs::metadata(dir) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(CliError::io("open the output folder", dir, e)),
            Ok(m) if !m.is_dir() => {
                return Err(CliError::Usage(format!(
                    "--out {}: it is not a folder; give a folder (created if missing)",
                    crate::escape(&dir.display().to_string())
                )));
            }
            Ok(_) => {}
        }
        let path = dir.join(LOCK_FILE);
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)
            .map_err(|e| CliError::io("create the lock file", &path, e))?;
        if !try_lock(&file).map_err(|e| CliError::io("lock", &path, e))? {
            return Err(CliError::Busy {
                dir: dir.to_path_buf(),
            });
        }
        remove_leftovers(dir);
        Ok(Some(OutputDir {
            dir: dir.to_path_buf(),
            _lock: Some(file),
            created: false,
        }))
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.dir
    }
}

/// Takes an exclusive advisory lock (`flock`) on `file` without waiting: `false` when another
/// open file holds it. (`File::try_lock` would need Rust 1.89, above the MSRV.)
#[cfg(unix)]
fn try_lock(file: &std::fs::File) -> std::io::Result<bool> {
    use rustix::fs::{FlockOperation, flock};
    match flock(file, FlockOperation::NonBlockingLockExclusive) {
        Ok(()) => Ok(true),
        Err(e) if e == rustix::io::Errno::WOULDBLOCK => Ok(false),
        Err(e) => Err(e.into()),
    }
}

/// Without `flock`, no lock: concurrent runs are not detected.
#[cfg(not(unix))]
fn try_lock(_file: &std::fs::File) -> std::io::Result<bool> {
    Ok(true)
}

/// Removes what killed runs left in `dir` (the caller holds its lock): hidden staging and
/// old-file folders, and hidden `.*.tmp` temporaries.
fn remove_leftovers(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Ok(t) = e.file_type() else { continue };
        if t.is_dir() && (name.starts_with(STAGING_PREFIX) || name.starts_with(OLD_PREFIX)) {
            let _ = std::fs::remove_dir_all(e.path());
        } else if t.is_file() && name.starts_with('.') && name.ends_with(".tmp") {
            let _ = std::fs::remove_file(e.path());
        }
    }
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

    /// The staged files: (path relative to the output directory, bytes).
    pub fn into_files(self) -> Vec<(PathBuf, Vec<u8>)> {
        self.files
    }

    /// The staged relative paths.
    pub fn paths(&self) -> impl Iterator<Item = &Path> {
        self.files.iter().map(|(p, _)| p.as_path())
    }

    /// Writes every file under `dir` (created if missing; `""` is the current folder),
    /// replacing nothing on error; removes no other file and takes no lock (for a file the
    /// user names, e.g. `handey export --out`).
    ///
    /// # Errors
    /// As [`Outputs::commit`].
    pub fn write_all(&self, dir: &Path) -> Result<(), CliError> {
        let dir = if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        };
        std::fs::create_dir_all(dir).map_err(|e| CliError::io("create directory", dir, e))?;
        let out = OutputDir {
            dir: dir.to_path_buf(),
            _lock: None,
            created: false,
        };
        self.commit(&out, &[])
    }

    /// Writes every file under the locked folder `out` and removes the stale outputs `stale`
    /// describes that this run does not write, all or nothing: on an error the folder is as
    /// before (old files put back, no temporaries).
    ///
    /// # Errors
    /// [`CliError::Io`] naming the file; [`CliError::Usage`] when a path to write is held
    /// by something other than a regular file (a folder, a link, a device).
    pub fn commit(&self, out: &OutputDir, stale: &[StaleRule]) -> Result<(), CliError> {
        self.commit_with(out, stale, SyncScheme::default())
    }

    /// [`Outputs::commit`] with the given way of syncing.
    ///
    /// # Errors
    /// As [`Outputs::commit`].
    pub fn commit_with(
        &self,
        out: &OutputDir,
        stale: &[StaleRule],
        scheme: SyncScheme,
    ) -> Result<(), CliError> {
        let mut staged = Staged::with_scheme(out, scheme)?;
        for (rel, bytes) in &self.files {
            staged.add(rel, bytes)?;
        }
        staged.commit(stale)
    }
}

/// Files written one by one into a hidden staging folder of a locked output folder as they
/// are produced (so a large output need not fit in memory), then put in place all at once by
/// [`Staged::commit`], with [`Outputs::commit`]'s guarantees: on an error, or when dropped
/// without a commit, the folder is as before (the staging folder is removed).
#[derive(Debug)]
pub struct Staged<'o> {
    out: &'o OutputDir,
    staging: tempfile::TempDir,
    /// (path relative to the output folder, its staged copy).
    files: Vec<(PathBuf, PathBuf)>,
    bytes: u64,
    scheme: SyncScheme,
    /// The syncs started by [`SyncScheme::Pipelined`], not yet waited for.
    pending: Vec<std::thread::JoinHandle<Result<(), CliError>>>,
}

impl<'o> Staged<'o> {
    /// An empty staging folder in `out`.
    ///
    /// # Errors
    /// [`CliError::Io`] when the staging folder cannot be created.
    pub fn new(out: &'o OutputDir) -> Result<Staged<'o>, CliError> {
        Staged::with_scheme(out, SyncScheme::default())
    }

    /// [`Staged::new`] with the given way of syncing.
    ///
    /// # Errors
    /// As [`Staged::new`].
    pub fn with_scheme(out: &'o OutputDir, scheme: SyncScheme) -> Result<Staged<'o>, CliError> {
        let dir = out.path();
        let staging = tempfile::Builder::new()
            .prefix(STAGING_PREFIX)
            .tempdir_in(dir)
            .map_err(|e| CliError::io("create a hidden staging folder in", dir, e))?;
        Ok(Staged {
            out,
            staging,
            files: Vec::new(),
            bytes: 0,
            scheme,
            pending: Vec::new(),
        })
    }

    /// Writes one file of the output, `relative` to the output folder (synced now with
    /// [`SyncScheme::Sequential`], else all together at [`Staged::commit`]).
    ///
    /// # Errors
    /// [`CliError::Io`] naming the staged file (a full disk, say).
    pub fn add(&mut self, relative: impl Into<PathBuf>, bytes: &[u8]) -> Result<(), CliError> {
        let tmp = self.staging.path().join(self.files.len().to_string());
        write_file(&tmp, bytes, self.scheme == SyncScheme::Sequential)?;
        if self.scheme == SyncScheme::Pipelined {
            let path = tmp.clone();
            self.pending
                .push(std::thread::spawn(move || sync_file(&path)));
        }
        self.files.push((relative.into(), tmp));
        self.bytes += bytes.len() as u64;
        Ok(())
    }

    /// Number of files staged.
    pub fn len(&self) -> usize {
        self.files.len()
    }

    /// True when nothing is staged.
    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }

    /// Bytes staged.
    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    /// Puts every staged file in place and removes the stale outputs `stale` describes that
    /// this run does not write, all or nothing: on an error the folder is as before (old
    /// files put back, no temporaries).
    ///
    /// # Errors
    /// [`CliError::Io`] naming the file; [`CliError::Usage`] when a path to write is held
    /// by something other than a regular file (a folder, a link, a device).
    pub fn commit(self, stale: &[StaleRule]) -> Result<(), CliError> {
        let dir = self.out.path();
        let targets: Vec<PathBuf> = self.files.iter().map(|(rel, _)| dir.join(rel)).collect();
        // What is there must be a file handey may replace, checked before anything changes.
        let mut aside: Vec<PathBuf> = Vec::new();
        for t in &targets {
            match std::fs::symlink_metadata(t) {
                Ok(m) if m.is_file() => aside.push(t.clone()),
                Ok(m) => {
                    let kind = if m.is_dir() {
                        "a folder"
                    } else if m.file_type().is_symlink() {
                        "a symbolic link"
                    } else {
                        "not a regular file"
                    };
                    return Err(CliError::Usage(format!(
                        "cannot write {}: it is {kind}, not a file handey wrote; move it away or choose another --out",
                        crate::escape(&t.display().to_string())
                    )));
                }
                Err(_) => {}
            }
        }
        for (sub, rule) in stale {
            let folder = dir.join(sub);
            let Ok(entries) = std::fs::read_dir(&folder) else {
                continue;
            };
            for e in entries.flatten() {
                let p = e.path();
                let name = e.file_name().to_string_lossy().into_owned();
                if e.file_type().is_ok_and(|t| t.is_file()) && rule(&name) && !targets.contains(&p)
                {
                    aside.push(p);
                }
            }
        }
        // 1. Every new file is already written in the staging folder: made durable now.
        for h in self.pending {
            h.join()
                .map_err(|_| CliError::Internal("a sync thread panicked".into()))??;
        }
        sync_staged(self.staging.path(), &self.files, self.scheme)?;
        // 2. The old files moved aside.
        let old = tempfile::Builder::new()
            .prefix(OLD_PREFIX)
            .tempdir_in(dir)
            .map_err(|e| CliError::io("create a hidden staging folder in", dir, e))?;
        let mut moved: Vec<(PathBuf, PathBuf)> = Vec::with_capacity(aside.len());
        let restore = |moved: &[(PathBuf, PathBuf)]| {
            for (orig, backup) in moved.iter().rev() {
                let _ = std::fs::rename(backup, orig);
            }
        };
        for (k, p) in aside.iter().enumerate() {
            let backup = old.path().join(k.to_string());
            if let Err(e) = std::fs::rename(p, &backup) {
                restore(&moved);
                return Err(CliError::io("move aside", p, e));
            }
            moved.push((p.clone(), backup));
        }
        // 3. The new files renamed into place.
        let mut placed: Vec<&Path> = Vec::with_capacity(targets.len());
        for ((_, tmp), target) in self.files.iter().zip(&targets) {
            let result = match target.parent() {
                Some(parent) => std::fs::create_dir_all(parent)
                    .map_err(|e| CliError::io("create directory", parent, e)),
                None => Ok(()),
            }
            .and_then(|()| {
                std::fs::rename(tmp, target)
                    .map_err(|e| CliError::io("rename into place", target, e))
            });
            if let Err(e) = result {
                for p in &placed {
                    let _ = std::fs::remove_file(p);
                }
                restore(&moved);
                return Err(e);
            }
            placed.push(target);
        }
        // 4. The renames made durable: every folder that gained or lost an entry, synced.
        if self.scheme != SyncScheme::NoSync {
            let mut folders: Vec<&Path> = targets.iter().filter_map(|t| t.parent()).collect();
            folders.extend(aside.iter().filter_map(|p| p.parent()));
            folders.sort();
            folders.dedup();
            for f in folders {
                sync_folder(f)?;
            }
        }
        // 5. Done: dropping `old` deletes the replaced and stale files, the staging folder
        // is empty.
        drop(old);
        drop(self.staging);
        Ok(())
    }
}

fn write_file(path: &Path, bytes: &[u8], sync: bool) -> Result<(), CliError> {
    let mut f = std::fs::File::create(path).map_err(|e| CliError::io("create", path, e))?;
    f.write_all(bytes)
        .map_err(|e| CliError::io("write", path, e))?;
    if sync {
        f.sync_all().map_err(|e| CliError::io("sync", path, e))?;
    }
    Ok(())
}

/// Threads that sync staged files together ([`SyncScheme::Parallel`]).
const SYNC_THREADS: usize = 16;

/// Makes the staged files (written, closed) durable by `scheme`.
fn sync_staged(
    staging: &Path,
    files: &[(PathBuf, PathBuf)],
    scheme: SyncScheme,
) -> Result<(), CliError> {
    let sync = |p: &Path| sync_file(p);
    match scheme {
        SyncScheme::Sequential | SyncScheme::Pipelined | SyncScheme::NoSync => Ok(()),
        #[cfg(target_os = "linux")]
        SyncScheme::FileSystem => {
            let d = std::fs::File::open(staging)
                .map_err(|e| CliError::io("open the staging folder", staging, e))?;
            rustix::fs::syncfs(&d).map_err(|e| CliError::io("sync", staging, e.into()))
        }
        _ => {
            // A few threads wait on the disk together, not one file after the other.
            let chunk = files.len().div_ceil(SYNC_THREADS).max(1);
            std::thread::scope(|scope| {
                let handles: Vec<_> = files
                    .chunks(chunk)
                    .map(|c| scope.spawn(move || c.iter().try_for_each(|(_, tmp)| sync(tmp))))
                    .collect();
                handles.into_iter().try_for_each(|h| {
                    h.join()
                        .map_err(|_| CliError::Internal("a sync thread panicked".into()))?
                })
            })
        }
    }
}

/// Makes a written, closed file durable.
fn sync_file(p: &Path) -> Result<(), CliError> {
    std::fs::File::open(p)
        .and_then(|f| f.sync_all())
        .map_err(|e| CliError::io("sync", p, e))
}

/// Syncs a folder's entries (its renames and new files) to disk. Where folders cannot be
/// opened for syncing (not Unix), nothing.
fn sync_folder(dir: &Path) -> Result<(), CliError> {
    #[cfg(unix)]
    {
        let d = std::fs::File::open(dir).map_err(|e| CliError::io("open", dir, e))?;
        d.sync_all().map_err(|e| CliError::io("sync", dir, e))?;
    }
    #[cfg(not(unix))]
    let _ = dir;
    Ok(())
}

/// Prints an informational line on standard output; a closed or full stream is ignored.
pub fn say(line: std::fmt::Arguments<'_>) {
    let _ = writeln!(std::io::stdout().lock(), "{line}");
}

/// Prints a line on standard error (warnings, notes, the error line); a closed or full
/// stream is ignored.
pub fn warn(line: std::fmt::Arguments<'_>) {
    let _ = writeln!(std::io::stderr().lock(), "{line}");
}

/// Writes requested output (e.g. `--json`) on standard output.
///
/// # Errors
/// [`CliError::Io`] naming standard output (a closed pipe, a full disk).
pub fn write_stdout(text: &str) -> Result<(), CliError> {
    let mut w = std::io::stdout().lock();
    w.write_all(text.as_bytes())
        .and_then(|()| w.flush())
        .map_err(|e| CliError::io("write to", Path::new("standard output"), e))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn a_failed_write_replaces_nothing_and_leaves_no_temporaries() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        std::fs::write(dir.join("plan.json"), "old plan").unwrap();
        // `blocker` is a file, so `blocker/fig.svg` cannot be created.
        std::fs::write(dir.join("blocker"), "a file, not a folder").unwrap();
        let mut outputs = Outputs::default();
        outputs.add("plan.json", "new plan");
        outputs.add("blocker/fig.svg", "<svg/>");
        assert!(outputs.write_all(dir).is_err());
        assert_eq!(
            std::fs::read_to_string(dir.join("plan.json")).unwrap(),
            "old plan"
        );
        assert_eq!(names(dir), ["blocker", "plan.json"]);
        // Without the blocker every file is written.
        std::fs::remove_file(dir.join("blocker")).unwrap();
        outputs.write_all(dir).unwrap();
        assert_eq!(
            std::fs::read_to_string(dir.join("plan.json")).unwrap(),
            "new plan"
        );
        assert_eq!(
            std::fs::read_to_string(dir.join("blocker/fig.svg")).unwrap(),
            "<svg/>"
        );
    }

    /// A rename failing after the first (here a folder where a figure goes)
    /// replaced plan.json; now nothing changes.
    #[test]
    fn a_folder_in_the_way_replaces_nothing() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        std::fs::write(dir.join("plan.json"), "old plan").unwrap();
        std::fs::create_dir(dir.join("fig09-projections.svg")).unwrap();
        std::fs::write(dir.join("fig09-projections.svg/x"), "x").unwrap();
        let mut outputs = Outputs::default();
        outputs.add("plan.json", "new plan");
        outputs.add("fig09-projections.svg", "<svg/>");
        let out = OutputDir::lock(dir).unwrap();
        let e = outputs.commit(&out, PLAN_OUTPUTS).unwrap_err();
        assert!(e.to_string().contains("it is a folder"), "{e}");
        assert_eq!(
            std::fs::read_to_string(dir.join("plan.json")).unwrap(),
            "old plan"
        );
        assert_eq!(
            names(dir),
            [LOCK_FILE, "fig09-projections.svg", "plan.json"]
        );
    }

    #[test]
    fn stale_outputs_are_removed_other_files_kept() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        for f in [
            "plan.json",
            "plan.svg",
            "fig15-joint-space.svg",
            "notes.txt",
        ] {
            std::fs::write(dir.join(f), "old").unwrap();
        }
        // Leftovers of a killed run.
        std::fs::create_dir(dir.join(".handey-staging-abc")).unwrap();
        std::fs::write(dir.join(".plan.json.123.tmp"), "half").unwrap();
        let mut outputs = Outputs::default();
        outputs.add("plan.json", "new plan");
        let out = OutputDir::lock(dir).unwrap();
        outputs.commit(&out, PLAN_OUTPUTS).unwrap();
        assert_eq!(names(dir), [LOCK_FILE, "notes.txt", "plan.json"]);
        assert_eq!(
            std::fs::read_to_string(dir.join("plan.json")).unwrap(),
            "new plan"
        );
    }

    #[test]
    fn a_second_lock_on_one_folder_fails_fast() {
        let tmp = tempfile::tempdir().unwrap();
        let _first = OutputDir::lock(tmp.path()).unwrap();
        let e = OutputDir::lock(tmp.path()).unwrap_err();
        assert!(matches!(e, CliError::Busy { .. }), "{e}");
        assert!(e.to_string().contains("another handey run"), "{e}");
        assert!(
            OutputDir::lock_existing(&tmp.path().join("new"))
                .unwrap()
                .is_none()
        );
    }
}
