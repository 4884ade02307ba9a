//! `handey export`: fig6's timed plan round-trips into ROS JointTrajectory JSON (per move and
//! concatenated) and CSV with the plan's own samples; bad input exits 2 with one line.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod common;
use common::handey;

use std::path::{Path, PathBuf};
use std::process::Output;

fn run(args: &[&str], files: &[&Path]) -> Output {
    let mut c = handey();
    c.args(args);
    for f in files {
        c.arg(f);
    }
    c.output().unwrap()
}

fn ok(o: &Output) {
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// fig6 planned with the robot (a small table) into `dir/out`; returns plan.json's path.
fn fig6_plan(dir: &Path) -> PathBuf {
    let table = dir.join("t.table");
    common::build_small_table(handey(), &table);
    let out = dir.join("out");
    let o = handey()
        .args(["plan", "fixtures/scenes/fig6-sample.ron", "--table"])
        .arg(&table)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    ok(&o);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("execution: 12 steps"), "{stdout}");
    assert!(out.join("fig16-trajectory.svg").exists());
    out.join("plan.json")
}

fn export(plan: &Path, format: &str, out: &Path, extra: &[&str]) -> Output {
    let mut c = handey();
    c.arg("export")
        .arg(plan)
        .args(["--format", format, "--out"])
        .arg(out)
        .args(extra);
    c.output().unwrap()
}

fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// `{sec, nanosec}` in seconds.
fn seconds(t: &serde_json::Value) -> f64 {
    t["sec"].as_f64().unwrap() + t["nanosec"].as_f64().unwrap() * 1e-9
}

/// (start of the move, sample) for every sample of every move, in order.
fn plan_samples(plan: &serde_json::Value) -> Vec<(usize, f64, serde_json::Value)> {
    let mut out = Vec::new();
    for step in plan["execution"]["steps"].as_array().unwrap() {
        if step["action"] == "move" {
            for s in step["samples"].as_array().unwrap() {
                out.push((
                    step["index"].as_u64().unwrap() as usize,
                    step["start"].as_f64().unwrap(),
                    s.clone(),
                ));
            }
        }
    }
    out
}

fn assert_point_is_sample(p: &serde_json::Value, s: &serde_json::Value, t: f64) {
    assert_eq!(floats(&p["positions"]), floats(&s["q"]));
    assert_eq!(floats(&p["velocities"]), floats(&s["qd"]));
    assert_eq!(floats(&p["accelerations"]), floats(&s["qdd"]));
    assert!(p["effort"].as_array().unwrap().is_empty());
    assert!(
        (seconds(&p["time_from_start"]) - t).abs() <= 0.51e-9,
        "{} vs {t}",
        p["time_from_start"]
    );
    assert!(p["time_from_start"]["nanosec"].as_u64().unwrap() < 1_000_000_000);
}

#[test]
fn fig6_exports_round_trip_the_plans_samples() {
    let tmp = tempfile::tempdir().unwrap();
    let plan_path = fig6_plan(tmp.path());
    let plan = common::read_plan(&plan_path);
    let names = plan["robot"]["joint_names"].clone();
    assert_eq!(names.as_array().unwrap().len(), 6);
    let samples = plan_samples(&plan);
    let exports = tmp.path().join("exports");

    // One JointTrajectory per move step.
    let file = exports.join("fig6.trajectory.json");
    ok(&export(&plan_path, "joint-trajectory", &file, &[]));
    let j = read_json(&file);
    assert_eq!(j["format"], "handey-joint-trajectories");
    assert_eq!(j["scene"], plan["scene"]);
    assert_eq!(j["duration"], plan["execution"]["duration"]);
    let moves: Vec<&serde_json::Value> = plan["execution"]["steps"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["action"] == "move")
        .collect();
    let trajectories = j["trajectories"].as_array().unwrap();
    assert_eq!(trajectories.len(), moves.len());
    assert_eq!(moves.len(), 7);
    for (tr, step) in trajectories.iter().zip(&moves) {
        assert_eq!(tr["step"], step["index"]);
        assert_eq!(tr["segment"], step["segment"]);
        assert_eq!(tr["start"], step["start"]);
        let m = &tr["trajectory"];
        assert_eq!(m["header"]["stamp"]["sec"], 0);
        assert_eq!(m["header"]["stamp"]["nanosec"], 0);
        assert_eq!(m["header"]["frame_id"], "");
        assert_eq!(m["joint_names"], names);
        let points = m["points"].as_array().unwrap();
        let step_samples = step["samples"].as_array().unwrap();
        assert_eq!(points.len(), step_samples.len());
        for (p, s) in points.iter().zip(step_samples) {
            assert_point_is_sample(p, s, s["t"].as_f64().unwrap());
        }
    }

    // One JointTrajectory for the whole plan, times from the start of the execution.
    let file = exports.join("fig6.concatenated.json");
    ok(&export(
        &plan_path,
        "joint-trajectory",
        &file,
        &["--concatenate"],
    ));
    let m = read_json(&file);
    assert_eq!(m["joint_names"], names);
    let points = m["points"].as_array().unwrap();
    let mut k = 0;
    let nanoseconds = |t: &serde_json::Value| {
        t["sec"].as_i64().unwrap() * 1_000_000_000 + t["nanosec"].as_i64().unwrap()
    };
    let mut last = i64::MIN;
    for (_, start, s) in &samples {
        let t = start + s["t"].as_f64().unwrap();
        if ((t * 1e9).round() as i64) <= last {
            // A move's first sample repeating the one before (no gripper step between).
            continue;
        }
        assert_point_is_sample(&points[k], s, t);
        let now = nanoseconds(&points[k]["time_from_start"]);
        assert!(now > last, "times increase strictly");
        last = now;
        k += 1;
    }
    assert_eq!(k, points.len());
    assert!(
        (seconds(&points[k - 1]["time_from_start"])
            - plan["execution"]["duration"].as_f64().unwrap())
        .abs()
            < 1e-9
    );

    // CSV: one row per sample, time q qd qdd per joint.
    let file = exports.join("fig6.csv");
    ok(&export(&plan_path, "csv", &file, &[]));
    let text = std::fs::read_to_string(&file).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 3 + 18);
    assert_eq!(&header[..3], ["time", "step", "segment"]);
    let first = names[0].as_str().unwrap();
    assert_eq!(header[3], format!("q_{first}"));
    assert_eq!(header[9], format!("qd_{first}"));
    assert_eq!(header[15], format!("qdd_{first}"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), samples.len());
    for (row, (index, start, s)) in rows.iter().zip(&samples) {
        let cells: Vec<&str> = row.split(',').collect();
        assert_eq!(cells.len(), header.len());
        let time: f64 = cells[0].parse().unwrap();
        assert!((time - (start + s["t"].as_f64().unwrap())).abs() < 1e-12);
        assert_eq!(cells[1], index.to_string());
        let values: Vec<f64> = cells[3..].iter().map(|c| c.parse().unwrap()).collect();
        let expected: Vec<f64> = [floats(&s["q"]), floats(&s["qd"]), floats(&s["qdd"])].concat();
        assert_eq!(values, expected);
    }
    // Written atomically: nothing but the three exports in the folder.
    let mut names: Vec<String> = std::fs::read_dir(&exports)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        ["fig6.concatenated.json", "fig6.csv", "fig6.trajectory.json"]
    );

    // A format-2 plan.json is refused (exit 2, one line, naming the file and what to do).
    let old = tmp.path().join("format2.json");
    let mut v = plan.clone();
    v["format"] = serde_json::json!(2);
    std::fs::write(&old, serde_json::to_string(&v).unwrap()).unwrap();
    refused(
        &export(&old, "joint-trajectory", &tmp.path().join("x.json"), &[]),
        &["format2.json", "format 2", "formats 3 and 4", "handey plan"],
    );
}

/// Exit 2, one line on stderr containing every fragment, nothing on stdout.
fn refused(o: &Output, fragments: &[&str]) {
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(stderr.starts_with("error: "), "{stderr}");
    for f in fragments {
        assert!(stderr.contains(f), "{f:?} missing: {stderr}");
    }
}

#[test]
fn bad_input_exits_2_with_one_line_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let out = dir.join("out.json");
    let not_json = dir.join("notes.txt");
    std::fs::write(&not_json, "not a plan").unwrap();
    refused(
        &export(&not_json, "joint-trajectory", &out, &[]),
        &["notes.txt", "not a plan.json", "not JSON"],
    );
    let no_format = dir.join("other.json");
    std::fs::write(&no_format, r#"{"scene": "x"}"#).unwrap();
    refused(
        &export(&no_format, "csv", &out, &[]),
        &["other.json", "no integer `format` field"],
    );
    let missing = dir.join("missing.json");
    refused(
        &export(&missing, "csv", &out, &[]),
        &["missing.json", "cannot read"],
    );
    // A plan without a robot has no execution sequence.
    let plan_dir = dir.join("gripper-only");
    ok(&run(
        &[
            "plan",
            "--gripper-only",
            "fixtures/scenes/fig6-sample.ron",
            "--out",
        ],
        &[&plan_dir],
    ));
    let plan = plan_dir.join("plan.json");
    let json = common::read_plan(&plan);
    assert!(json["execution"].is_null() && json["robot"].is_null());
    refused(
        &export(&plan, "joint-trajectory", &out, &[]),
        &["plan.json", "no execution sequence", "--gripper-only"],
    );
    // An unknown format, and --concatenate with CSV.
    refused(
        &export(&plan, "yaml", &out, &[]),
        &["--format yaml", "joint-trajectory, csv"],
    );
    refused(
        &export(&plan, "csv", &out, &["--concatenate"]),
        &["--concatenate"],
    );
    assert!(!out.exists());
}
