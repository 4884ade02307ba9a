//! The `handey` binary end to end: exit codes, messages, outputs written whole or not at all,
//! and the `cspace` dump checked against its documented contract by brute force.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_handey"))
}

fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// The shared small scene ([`common::cube_scene`]) named `cli-test`.
fn scene_text(urdf: &Path, putdown_obstacle: bool) -> String {
    common::cube_scene("cli-test", urdf, putdown_obstacle)
}

fn write_scene(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn urdf() -> PathBuf {
    root().join("fixtures/robots/puma560.urdf")
}

#[test]
fn gripper_only_plan_writes_plan_and_figures() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_scene(tmp.path(), "s.ron", &scene_text(&urdf(), false));
    let out = tmp.path().join("out");
    let o = bin()
        .args(["plan", "--gripper-only"])
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("plan found"), "{stdout}");
    let json: serde_json::Value = common::read_plan(&out.join("plan.json"));
    assert_eq!(json["feasible"], true);
    assert_eq!(json["verification"]["passed"], true);
    assert!(json["approach"].as_array().unwrap().len() >= 2);
    for f in [
        "fig09-projections.svg",
        "fig10-candidates.svg",
        "fig11-cspace-slices.svg",
        "fig12-grasp-approach-departure.svg",
        "fig14-arm-constraints.svg",
        "plan.svg",
    ] {
        let text = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(text.starts_with("<svg"), "{f}");
    }
    // No temporary files left behind.
    for e in std::fs::read_dir(&out).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.ends_with(".tmp"), "{name}");
    }
}

#[test]
fn same_scene_same_plan_apart_from_timings() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_scene(tmp.path(), "s.ron", &scene_text(&urdf(), false));
    let mut plans = Vec::new();
    for k in 0..2 {
        let out = tmp.path().join(format!("out{k}"));
        let o = bin()
            .args(["plan", "--gripper-only"])
            .arg(&scene)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0));
        let mut v: serde_json::Value = common::read_plan(&out.join("plan.json"));
        v.as_object_mut().unwrap().remove("timing");
        plans.push(serde_json::to_string(&v).unwrap());
        let svg = std::fs::read(out.join("plan.svg")).unwrap();
        plans.push(String::from_utf8(svg).unwrap());
    }
    assert_eq!(plans[0], plans[2]);
    assert_eq!(plans[1], plans[3]);
}

#[test]
fn impossible_putdown_exits_1_with_the_reason() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_scene(tmp.path(), "s.ron", &scene_text(&urdf(), true));
    let out = tmp.path().join("out");
    let o = bin()
        .args(["plan", "--gripper-only"])
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let json: serde_json::Value = common::read_plan(&out.join("plan.json"));
    assert_eq!(json["feasible"], false);
    let rejected = json["rejected"].as_array().unwrap();
    assert!(!rejected.is_empty());
    // The side pairs fail at putdown (the blocker); the top/bottom pair already at pickup
    // (the bottom face rests on the table).
    let stages: Vec<&str> = rejected
        .iter()
        .map(|r| r["stage"].as_str().unwrap())
        .collect();
    assert!(
        stages
            .iter()
            .filter(|s| **s == "gripper_collision_at_putdown")
            .count()
            >= 2,
        "{stages:?}"
    );
    assert!(
        stages
            .iter()
            .all(|s| s.starts_with("gripper_collision_at_")),
        "{stages:?}"
    );
}

#[test]
fn bad_scene_file_exits_2_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_scene(tmp.path(), "broken.ron", "Scene(name: \"x\", part: (");
    let out = tmp.path().join("out");
    let o = bin()
        .args(["plan", "--gripper-only"])
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("broken.ron"), "{err}");
    assert_eq!(err.lines().count(), 1, "one-line message: {err}");
    assert!(!out.exists(), "nothing may be written for bad input");

    let o = bin()
        .args(["plan", "--gripper-only", "/no/such/scene.ron", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/no/such/scene.ron"));
    assert!(!out.exists());
}

#[test]
fn missing_urdf_exits_2_naming_it() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_scene(
        tmp.path(),
        "s.ron",
        &scene_text(Path::new("/no/such/robot.urdf"), false),
    );
    let out = tmp.path().join("out");
    let o = bin()
        .arg("plan")
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("/no/such/robot.urdf"), "{err}");
    assert!(!out.exists());
}

fn read_pbm(path: &Path) -> (usize, usize, Vec<bool>) {
    let bytes = std::fs::read(path).unwrap();
    let text_end = {
        // "P4\n<w> <h>\n"
        let mut newlines = 0;
        let mut i = 0;
        while newlines < 2 {
            if bytes[i] == b'\n' {
                newlines += 1;
            }
            i += 1;
        }
        i
    };
    let header = std::str::from_utf8(&bytes[..text_end]).unwrap();
    let mut it = header.split_whitespace();
    assert_eq!(it.next(), Some("P4"));
    let w: usize = it.next().unwrap().parse().unwrap();
    let h: usize = it.next().unwrap().parse().unwrap();
    let stride = w.div_ceil(8);
    let data = &bytes[text_end..];
    assert_eq!(data.len(), stride * h);
    let mut cells = vec![false; w * h];
    for j in 0..h {
        for i in 0..w {
            cells[j * w + i] = data[j * stride + i / 8] & (0x80 >> (i % 8)) != 0;
        }
    }
    (w, h, cells)
}

#[test]
fn cspace_dump_follows_its_contract() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_scene(tmp.path(), "s.ron", &scene_text(&urdf(), false));
    let out = tmp.path().join("cs");
    let o = bin()
        .args([
            "cspace",
            "--gripper-only",
            "--phase",
            "pickup",
            "--slices",
            "4",
        ])
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let meta: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("meta.json")).unwrap()).unwrap();
    let (fw, fh) = (
        meta["frame"]["width"].as_u64().unwrap() as usize,
        meta["frame"]["height"].as_u64().unwrap() as usize,
    );
    assert_eq!(meta["theta_slices"].as_array().unwrap().len(), 4);
    assert!(
        !out.join("putdown").exists(),
        "--phase pickup dumps only pickup"
    );
    // Brute force the gripper C-space of slice 1 from the dumped obstacles and parts.
    let k = 1;
    let mut expected = vec![false; fw * fh];
    for part in ["finger_pos", "finger_neg", "body", "flange"] {
        let (ow, oh, obstacles) = read_pbm(&out.join(format!("pickup/obstacles-{part}.pbm")));
        assert_eq!((ow, oh), (fw, fh));
        let entry = meta["parts"][part]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e["slice"] == k)
            .unwrap();
        let (pw, ph, cells) = read_pbm(&out.join(entry["file"].as_str().unwrap()));
        let (ci, cj) = (
            entry["reference_cell"][0].as_i64().unwrap(),
            entry["reference_cell"][1].as_i64().unwrap(),
        );
        for qj in 0..ph {
            for qi in 0..pw {
                if !cells[qj * pw + qi] {
                    continue;
                }
                for pj in 0..fh {
                    for pi in 0..fw {
                        let (x, y) = (pi as i64 + qi as i64 - ci, pj as i64 + qj as i64 - cj);
                        if x >= 0
                            && y >= 0
                            && (x as usize) < fw
                            && (y as usize) < fh
                            && obstacles[y as usize * fw + x as usize]
                        {
                            expected[pj * fw + pi] = true;
                        }
                    }
                }
            }
        }
    }
    let (_, _, got) = read_pbm(&out.join(format!("pickup/cspace-gripper-{k}.pbm")));
    assert_eq!(got, expected);
    // The full slice contains the gripper slice.
    let (_, _, full) = read_pbm(&out.join(format!("pickup/cspace-{k}.pbm")));
    assert!(got.iter().zip(&full).all(|(g, f)| !g || *f));
}

#[test]
fn tables_then_plan_with_the_robot() {
    let tmp = tempfile::tempdir().unwrap();
    let gripper = tmp.path().join("g.ron");
    std::fs::write(&gripper, "Gripper(finger: (thickness: 0.008, width: 0.012, length: 0.03), body: (0.10, 0.04, 0.05), flange: (0.06, 0.06, 0.015), max_opening: 0.085, clearance: 0.008)").unwrap();
    let table = tmp.path().join("t.table");
    // A small table over the scene's neighbourhood (base frame).
    let o = bin()
        .args(["tables", "--robot"])
        .arg(urdf())
        .arg("--gripper")
        .arg(&gripper)
        .arg("--out")
        .arg(&table)
        .args([
            "--cell",
            "0.25",
            "--normals",
            "24",
            "--theta-bins",
            "8",
            "--refine",
            "0",
        ])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(table.exists());
    let scene = write_scene(tmp.path(), "s.ron", &scene_text(&urdf(), false));
    let out = tmp.path().join("out");
    let o = bin()
        .arg("plan")
        .arg(&scene)
        .arg("--table")
        .arg(&table)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let code = o.status.code();
    assert!(
        code == Some(0) || code == Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let json: serde_json::Value = common::read_plan(&out.join("plan.json"));
    if json["feasible"] == true {
        assert_eq!(json["verification"]["passed"], true);
        assert!(json["pickup"]["joints"].as_array().unwrap().len() == 6);
        // The complete motion, in order, each segment checked; the summary lists them.
        let names: Vec<&str> = json["segments"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["name"].as_str().unwrap())
            .collect();
        let all: Vec<&str> = handey_planner::SegmentName::ALL
            .iter()
            .map(|n| n.as_str())
            .collect();
        assert_eq!(names, all);
        assert!(
            json["segments"]
                .as_array()
                .unwrap()
                .iter()
                .all(|s| s["check"]["passed"] == true)
        );
        let stdout = String::from_utf8_lossy(&o.stdout);
        for name in all {
            assert!(stdout.contains(&format!("    {name} ")), "{stdout}");
        }
        // The wall-time breakdown names every output's part and accounts for the run.
        let wall = stdout
            .lines()
            .find(|l| l.trim_start().starts_with("wall "))
            .unwrap_or_else(|| panic!("no wall line: {stdout}"));
        for part in ["loading ", "planning ", "outputs ", "writing "] {
            assert!(wall.contains(part), "{part:?} missing: {wall}");
        }
        // Every output's own time, drawn in parallel within "outputs".
        let parallel = wall
            .split_once("(in parallel: ")
            .and_then(|(_, p)| p.split_once(" ms)"))
            .map(|(p, _)| p)
            .unwrap_or_else(|| panic!("no parallel parts: {wall}"));
        let names: Vec<&str> = parallel
            .split(", ")
            .map(|p| {
                let (name, ms) = p.rsplit_once(' ').unwrap();
                assert!(ms.parse::<f64>().unwrap() >= 0.0, "{wall}");
                name
            })
            .collect();
        assert_eq!(
            names,
            [
                "plan.json",
                "fig09",
                "fig10",
                "fig11",
                "fig12",
                "fig14",
                "plan.svg",
                "plan.html",
                "fig15",
                "fig16"
            ],
            "{wall}"
        );
        let share: f64 = wall
            .rsplit("; ")
            .next()
            .and_then(|t| t.strip_suffix(" % accounted for"))
            .and_then(|t| t.parse().ok())
            .unwrap_or_else(|| panic!("{wall}"));
        assert!(share >= 95.0, "{wall}");
    }
    // A start configuration outside the joint limits, or in collision: bad input (exit 2),
    // one line naming the scene and the configuration, nothing written.
    for (start, expected) in [
        (
            "Some((0.0, 4.0, 0.0, 0.0, 0.0, 0.0))",
            "joint 2 = 4.000000 rad is outside its limits",
        ),
        (
            "Some((-0.2802, 0.2293, -3.1436, 0.0, -0.4773, 0.0))",
            "in collision",
        ),
    ] {
        let text = scene_text(&urdf(), false).replace(
            "base: (translation: (0.0, 0.0, -0.6718)))",
            &format!("base: (translation: (0.0, 0.0, -0.6718)), start: {start})"),
        );
        assert_ne!(text, scene_text(&urdf(), false));
        let bad = write_scene(tmp.path(), "bad-start.ron", &text);
        let out_bad = tmp.path().join("out-bad");
        let o = bin()
            .arg("plan")
            .arg(&bad)
            .arg("--table")
            .arg(&table)
            .arg("--out")
            .arg(&out_bad)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
        assert!(
            stderr.contains("bad-start.ron")
                && stderr.contains("start configuration")
                && stderr.contains(expected),
            "{stderr}"
        );
        assert!(!out_bad.exists());
    }
    // A table built for another gripper is refused with the rebuild command.
    let other = tmp.path().join("g2.ron");
    std::fs::write(&other, "Gripper(finger: (thickness: 0.009, width: 0.012, length: 0.03), body: (0.10, 0.04, 0.05), flange: (0.06, 0.06, 0.015), max_opening: 0.085, clearance: 0.008)").unwrap();
    let text = scene_text(&urdf(), false).replace("thickness: 0.008", "thickness: 0.009");
    let scene2 = write_scene(tmp.path(), "s2.ron", &text);
    let o = bin()
        .arg("plan")
        .arg(&scene2)
        .arg("--table")
        .arg(&table)
        .arg("--out")
        .arg(tmp.path().join("out2"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("tables"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}
