//! The command line's error type: bad input (exit code 2, the message says what to fix) or an
//! internal failure (exit code 3, a bug to report); see [`CliError::exit_code`].

use std::path::{Path, PathBuf};

/// A failure of a `handey` command.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CliError {
    /// The scene file is unreadable or invalid.
    #[error(transparent)]
    Scene(#[from] handey_scene::SceneError),
    /// The robot or its table is unusable.
    #[error(transparent)]
    Kinematics(#[from] handey_kinematics::KinematicsError),
    /// Planning failed (malformed geometry or a grid over the resource limits, not the absence
    /// of a plan); the message names the scene file.
    #[error("{}: {source}", scene.display())]
    Planner {
        /// The scene file being planned.
        scene: PathBuf,
        /// The planner's error.
        source: handey_planner::PlannerError,
    },
    /// A file could not be written.
    #[error("cannot {action} {}: {source}", path.display())]
    Io {
        /// What was being done.
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A figure could not be drawn (its obstacles or maps could not be built).
    #[error("cannot draw {figure}: {message}")]
    Figure {
        /// The figure's file name.
        figure: &'static str,
        /// What went wrong.
        message: String,
    },
    /// A file given to `handey export` is not a plan it can export.
    #[error("{}: {message}", path.display())]
    Export {
        /// The file.
        path: PathBuf,
        /// What is wrong and what to give instead.
        message: String,
    },
    /// Another run holds the output folder's lock.
    #[error(
        "another handey run is writing into {}: wait for it to finish or choose another --out",
        crate::escape(&dir.display().to_string())
    )]
    Busy {
        /// The output folder.
        dir: PathBuf,
    },
    /// `handey cspace` would write more than it may (estimated before any slice is built).
    #[error(
        "handey cspace would write {files} files of about {bytes} bytes ({:.1} GiB) in all, more than {limit} ({limit_bytes} bytes); dump one phase (--phase pickup), fewer θ slices (--slices K) or a coarser cell (the scene's resolution)",
        *bytes as f64 / f64::from(1u32 << 30)
    )]
    DumpTooLarge {
        /// Files the dump would have.
        files: u64,
        /// Its estimated size, bytes.
        bytes: u64,
        /// The limit it exceeds, bytes.
        limit_bytes: u64,
        /// What the limit is, in words.
        limit: String,
    },
    /// A command-line value is out of range.
    #[error("{0}")]
    Usage(String),
    /// The 3-D view (plan.html) could not be drawn (an internal failure, e.g. a non-finite
    /// pose in the plan).
    #[error("cannot draw plan.html: {0}")]
    View(String),
    /// A broken invariant of handey itself (a bug: please report it with the input).
    #[error("internal error: {0}")]
    Internal(String),
}

impl CliError {
    /// The process exit code for this error: 2 for bad input, 3 for an internal failure.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Planner { source, .. } if !source.is_bad_input() => 3,
            CliError::View(_) | CliError::Internal(_) => 3,
            _ => 2,
        }
    }

    pub(crate) fn planner(scene: &Path) -> impl FnOnce(handey_planner::PlannerError) -> CliError {
        move |source| CliError::Planner {
            scene: scene.to_path_buf(),
            source,
        }
    }

    pub(crate) fn io(action: &'static str, path: &Path, source: std::io::Error) -> CliError {
        CliError::Io {
            action,
            path: path.to_path_buf(),
            source,
        }
    }
}
