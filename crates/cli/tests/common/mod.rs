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

/// The options of a small orientation-range table (the whole reach in 0.2 m cells, 24
/// normals, 8 θ bins, no subdivision: a tenth of a second). A coarse table plans the same
/// grasps as the default one, more slowly (the planner proves what the table leaves open).
pub const SMALL_TABLE: [&str; 8] = [
    "--cell",
    "0.2",
    "--normals",
    "24",
    "--theta-bins",
    "8",
    "--refine",
    "0",
];

/// Builds a small orientation-range table at `out` with `cmd` (a `handey` command, e.g. with
/// its environment set): the default robot and gripper, which the fixture scenes use, with
/// [`SMALL_TABLE`].
pub fn build_small_table(mut cmd: Command, out: &Path) {
    let o = cmd
        .args(["tables", "--out"])
        .arg(out)
        .args(SMALL_TABLE)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// `docs/plan.schema.json`, compiled once.
fn plan_schema() -> &'static jsonschema::Validator {
    static SCHEMA: std::sync::OnceLock<jsonschema::Validator> = std::sync::OnceLock::new();
    SCHEMA.get_or_init(|| {
        let text = std::fs::read_to_string(root().join("docs/plan.schema.json")).unwrap();
        let schema: serde_json::Value = serde_json::from_str(&text).unwrap();
        jsonschema::validator_for(&schema).expect("docs/plan.schema.json is a valid JSON Schema")
    })
}

/// Panics with every violation when `plan` does not follow `docs/plan.schema.json`.
pub fn assert_plan_schema(plan: &serde_json::Value, what: &str) {
    let errors: Vec<String> = plan_schema()
        .iter_errors(plan)
        .map(|e| format!("{}: {e}", e.instance_path()))
        .take(20)
        .collect();
    assert!(
        errors.is_empty(),
        "{what} does not follow docs/plan.schema.json:\n{}",
        errors.join("\n")
    );
}

/// Reads a plan.json the CLI wrote, checks it against `docs/plan.schema.json` and returns it.
pub fn read_plan(path: &Path) -> serde_json::Value {
    let plan: serde_json::Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    assert_plan_schema(&plan, &path.display().to_string());
    plan
}

/// A small scene: a 5 cm cube on the table, moved 15 cm sideways; `putdown_obstacle` puts a
/// 1 cm thick "C" of walls around where the cube is to go, touching its four sides, its
/// opening (4 mm) narrower than a finger (an impossible putdown; a block overlapping the cube
/// is refused as bad input). `name` names the scene.
pub fn cube_scene(name: &str, urdf: &Path, putdown_obstacle: bool) -> String {
    // The C's profile (object x, z) turned upright (object z → world y, y → world −z).
    let extra = if putdown_obstacle {
        r#"(name: "blocker", shape: Prism(profile: [(0.002, 0.025), (0.025, 0.025), (0.025, -0.025), (-0.025, -0.025), (-0.025, 0.025), (-0.002, 0.025), (-0.002, 0.035), (-0.035, 0.035), (-0.035, -0.035), (0.035, -0.035), (0.035, 0.035), (0.002, 0.035)], depth: 0.06), pose: (translation: (0.5, -0.1, -0.37), rotation: Rpy(-1.5707963267948966, 0.0, 0.0))),"#
    } else {
        ""
    };
    format!(
        r#"Scene(
    name: "{name}",
    part: (
        name: "cube",
        shape: Box(size: (0.05, 0.05, 0.05)),
        pickup: (translation: (0.5, 0.05, -0.375)),
        putdown: (translation: (0.5, -0.1, -0.375)),
    ),
    obstacles: [
        (name: "table", role: Table, shape: Box(size: (0.7, 0.9, 0.05)), pose: (translation: (0.55, 0.0, -0.425))),
        {extra}
    ],
    robot: (urdf: "{}", base: (translation: (0.0, 0.0, -0.6718))),
    gripper: Inline(Gripper(finger: (thickness: 0.008, width: 0.012, length: 0.03), body: (0.10, 0.04, 0.05),
        flange: (0.06, 0.06, 0.015), max_opening: 0.085, clearance: 0.008)),
    resolution: (cell: 0.002, theta_slices: 16),
)"#,
        urdf.display()
    )
}
