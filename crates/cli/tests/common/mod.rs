//! Helpers shared by the `handey` binary's integration tests (each test file that uses them
//! has `mod common;`).
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// The repository root (fixture paths are relative to it).
pub fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// The `handey` binary, run from the repository root.
pub fn handey() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_handey"));
    c.current_dir(root());
    c
}

/// Builds a small orientation-range table at `out` with `cmd` (a `handey` command, e.g. with
/// its environment set): the default robot and gripper, which the fixture scenes use, over a
/// box around the fixtures' parts (base frame), 0.1 m cells, 96 normals, 32 θ samples — well
/// under a second.
pub fn build_small_table(mut cmd: Command, out: &Path) {
    let o = cmd
        .args(["tables", "--out"])
        .arg(out)
        .args(["--box", "0.35", "-0.25", "0.2", "0.65", "0.2", "0.45"])
        .args([
            "--region-cell",
            "0.1",
            "--normals",
            "96",
            "--theta-samples",
            "32",
        ])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}
