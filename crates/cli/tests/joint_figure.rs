//! `handey plan` writes fig15-joint-space.svg: the plan's segments over the joint 1–2 region
//! map, every segment named in the legend; no segments (`--no-motion`), no figure.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod common;
use common::handey;

use std::path::Path;

fn plan(table: &Path, out: &Path, extra: &[&str]) {
    let o = handey()
        .arg("plan")
        .arg("fixtures/scenes/fig6-sample.ron")
        .arg("--table")
        .arg(table)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn fig6_plan_writes_the_joint_space_figure() {
    let tmp = tempfile::tempdir().unwrap();
    let table = tmp.path().join("t.table");
    common::build_small_table(handey(), &table);
    let out = tmp.path().join("out");
    plan(&table, &out, &[]);
    let json: serde_json::Value = common::read_plan(&out.join("plan.json"));
    let segments = json["segments"].as_array().unwrap();
    assert_eq!(segments.len(), 7, "{json}");
    let svg = std::fs::read_to_string(out.join("fig15-joint-space.svg")).unwrap();
    assert!(svg.starts_with("<svg"), "{}", &svg[..80]);
    assert!(svg.trim_end().ends_with("</svg>"));
    // Every element opened is closed (the document is well nested).
    let opens = svg.matches("<g").count() - svg.matches("<g/>").count();
    assert_eq!(opens, svg.matches("</g>").count());
    for seg in segments {
        let name = seg["name"].as_str().unwrap();
        let label = if seg["holding_part"] == true {
            format!("\n{name} (holding the part)\n")
        } else {
            format!("\n{name}\n")
        };
        assert!(svg.contains(&label), "legend lacks {label:?}");
    }
    assert_eq!(svg.matches("class=\"path\"").count(), segments.len());
    // Held segments (lift_off, transit, set_down) are dashed, on the map and in the legend.
    assert_eq!(svg.matches("stroke-dasharray=\"8,4\"").count(), 2 * 3);
    for label in ["start", "grasp (pickup)", "grasp (putdown)", "final"] {
        assert!(svg.contains(&format!("\n{label}\n")), "{label}");
    }
    assert_eq!(svg.matches("class=\"marker\"").count(), 4);
    assert!(svg.contains("joint 1 (°)") && svg.contains("joint 2 (°)"));
    assert!(svg.contains("scene without the part"));
    assert!(svg.matches("class=\"cell\"").count() > 10);

    // Without the complete motion there are no segments and no figure.
    let out2 = tmp.path().join("out2");
    plan(&table, &out2, &["--no-motion"]);
    assert!(out2.join("plan.json").exists());
    assert!(!out2.join("fig15-joint-space.svg").exists());
}

/// Figure 14 draws the arm constraints where the planner evaluated them (inside the
/// gripper-free cells, saying so) unless `--whole-window-constraints` asks for the whole
/// window, recomputed after planning: only then is that time in the wall-time breakdown.
#[test]
fn fig14_whole_window_constraints_only_with_the_flag() {
    let tmp = tempfile::tempdir().unwrap();
    let table = tmp.path().join("t.table");
    common::build_small_table(handey(), &table);
    let run = |name: &str, extra: &[&str]| {
        let out = tmp.path().join(name);
        let o = handey()
            .arg("plan")
            .arg("fixtures/scenes/fig6-sample.ron")
            .arg("--table")
            .arg(&table)
            .arg("--no-motion")
            .arg("--out")
            .arg(&out)
            .args(extra)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0));
        let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
        let wall = stdout
            .lines()
            .find(|l| l.trim_start().starts_with("wall "))
            .unwrap()
            .to_string();
        let svg = std::fs::read_to_string(out.join("fig14-arm-constraints.svg")).unwrap();
        (wall, svg)
    };
    let (wall, evaluated) = run("evaluated", &[]);
    assert!(!wall.contains("fig14 constraints"), "{wall}");
    assert!(evaluated.contains("gripper-free (arm evaluated inside)"));
    assert!(evaluated.contains("--whole-window-constraints"));
    let (wall, whole) = run("whole", &["--whole-window-constraints"]);
    assert!(wall.contains("fig14 constraints"), "{wall}");
    assert!(!whole.contains("arm evaluated inside"));
    assert!(!whole.contains("--whole-window-constraints"));
    // The two differ in the arm constraint drawn outside the gripper-free cells only.
    assert_ne!(evaluated, whole);
}
