//! `handey export`: a plan.json (format 3 or 4) written as ROS `trajectory_msgs/JointTrajectory`
//! messages in JSON (one per move step, or one for the whole plan) or as CSV for plotting.

use std::path::{Path, PathBuf};

use clap::Args;
use serde::{Deserialize, Serialize};

use crate::error::CliError;
use crate::output::Outputs;

/// The plan.json format `handey export` reads.
pub const EXPORT_PLAN_FORMATS: [u64; 2] = [3, 4];

/// The export formats, as `--format` takes them.
pub const EXPORT_FORMATS: [&str; 2] = ["joint-trajectory", "csv"];

/// Options of `handey export`.
#[derive(Args, Debug, Clone)]
pub struct ExportArgs {
    /// The plan.json to export (format 3 or 4, written by `handey plan`).
    pub plan: PathBuf,
    /// `joint-trajectory`: ROS trajectory_msgs/JointTrajectory messages as JSON, one per move
    /// step (the gripper acts between them; see plan.json's `execution.steps`); `csv`: time, q,
    /// qd, qdd per joint, every sample of the plan.
    #[arg(long, value_name = "FORMAT")]
    pub format: String,
    /// The file to write (atomically).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// With `--format joint-trajectory`: one JointTrajectory for the whole plan instead, the
    /// arm at rest while the gripper acts (the gripper steps are not in it).
    #[arg(long)]
    pub concatenate: bool,
}

/// What `handey export` reads of a plan.json.
#[derive(Debug, Deserialize)]
struct PlanFile {
    scene: String,
    robot: Option<RobotFile>,
    execution: Option<ExecutionFile>,
}

#[derive(Debug, Deserialize)]
struct RobotFile {
    name: String,
    joint_names: Vec<String>,
}

#[derive(Debug, Deserialize)]
struct ExecutionFile {
    duration: f64,
    steps: Vec<StepFile>,
}

#[derive(Debug, Deserialize)]
struct StepFile {
    index: usize,
    action: String,
    start: f64,
    #[serde(default)]
    segment: Option<String>,
    #[serde(default)]
    samples: Vec<SampleFile>,
}

/// One timed sample of plan.json (`t` from the move's start).
#[derive(Debug, Clone, Deserialize)]
struct SampleFile {
    t: f64,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
}

/// `builtin_interfaces/Time` (and `Duration`'s layout): seconds and nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub struct Time {
    /// Whole seconds.
    pub sec: i64,
    /// Nanoseconds, `0..1_000_000_000`.
    pub nanosec: u32,
}

impl Time {
    /// `t` seconds (≥ 0), rounded to the nanosecond.
    pub fn from_seconds(t: f64) -> Time {
        // Plan times are finite, ≥ 0 and far below 2⁵³ ns; rounding to ns is the message's
        // resolution.
        #[allow(clippy::cast_possible_truncation)]
        let ns = (t.max(0.0) * 1e9).round() as i64;
        Time {
            sec: ns.div_euclid(1_000_000_000),
            nanosec: u32::try_from(ns.rem_euclid(1_000_000_000)).unwrap_or(0),
        }
    }
}

/// `std_msgs/Header`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Header {
    /// Zero: start as soon as received.
    pub stamp: Time,
    /// Empty (joint space).
    pub frame_id: String,
}

/// `trajectory_msgs/JointTrajectoryPoint`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointTrajectoryPoint {
    /// Joint positions (rad), in `joint_names` order.
    pub positions: Vec<f64>,
    /// Joint velocities (rad/s).
    pub velocities: Vec<f64>,
    /// Joint accelerations (rad/s²).
    pub accelerations: Vec<f64>,
    /// Empty: no efforts.
    pub effort: Vec<f64>,
    /// Time from the trajectory's start.
    pub time_from_start: Time,
}

/// `trajectory_msgs/JointTrajectory`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointTrajectory {
    /// Zero stamp, empty frame.
    pub header: Header,
    /// The robot's joints in chain order.
    pub joint_names: Vec<String>,
    /// The points.
    pub points: Vec<JointTrajectoryPoint>,
}

/// One move step as a JointTrajectory.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MoveTrajectory {
    /// Index of the step in plan.json's `execution.steps`.
    pub step: usize,
    /// The segment it follows.
    pub segment: String,
    /// Its start, seconds from the start of the execution.
    pub start: f64,
    /// The message (times from the step's start).
    pub trajectory: JointTrajectory,
}

/// The file `--format joint-trajectory` writes (without `--concatenate`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MoveTrajectories {
    /// `handey-joint-trajectories`.
    pub format: &'static str,
    /// 1.
    pub version: u32,
    /// The scene's name.
    pub scene: String,
    /// The robot's name.
    pub robot: String,
    /// Total duration of the execution (s), gripper steps included.
    pub duration: f64,
    /// One per move step, in execution order.
    pub trajectories: Vec<MoveTrajectory>,
}

fn export_error(path: &Path, message: impl Into<String>) -> CliError {
    CliError::Export {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// Largest plan.json `handey export` reads (bytes): 1 GiB.
pub const MAX_PLAN_FILE_BYTES: u64 = 1 << 30;

/// Reads and checks a plan.json for export.
fn read_plan(path: &Path) -> Result<(String, RobotFile, ExecutionFile), CliError> {
    let bytes = handey_scene::read_capped(path, MAX_PLAN_FILE_BYTES, "plan.json")
        .map_err(|e| export_error(path, format!("cannot read the plan: {e}")))?;
    let value: serde_json::Value = serde_json::from_slice(&bytes).map_err(|e| {
        export_error(
            path,
            format!("not a plan.json: not JSON ({e}); give the plan.json that `handey plan` wrote"),
        )
    })?;
    let Some(format) = value.get("format").and_then(serde_json::Value::as_u64) else {
        return Err(export_error(
            path,
            "not a plan.json: no integer `format` field; give the plan.json that `handey plan` wrote",
        ));
    };
    if !EXPORT_PLAN_FORMATS.contains(&format) {
        return Err(export_error(
            path,
            format!(
                "plan.json format {format}, but `handey export` reads formats 3 and 4 (timed steps); re-run `handey plan` on the scene to write it"
            ),
        ));
    }
    let plan: PlanFile = serde_json::from_value(value)
        .map_err(|e| export_error(path, format!("not a valid format-{format} plan.json: {e}")))?;
    let PlanFile {
        scene,
        robot,
        execution,
    } = plan;
    let (Some(robot), Some(execution)) = (robot, execution) else {
        return Err(export_error(
            path,
            "the plan has no execution sequence (no plan was found, or it was planned with --gripper-only or --no-motion); nothing to export",
        ));
    };
    let n = robot.joint_names.len();
    for step in &execution.steps {
        for (i, s) in step.samples.iter().enumerate() {
            if s.q.len() != n || s.qd.len() != n || s.qdd.len() != n {
                return Err(export_error(
                    path,
                    format!(
                        "execution.steps[{}].samples[{i}] does not have {n} values in each of q, qd, qdd (one per joint name)",
                        step.index
                    ),
                ));
            }
        }
    }
    Ok((scene, robot, execution))
}

fn point(s: &SampleFile, t: f64) -> JointTrajectoryPoint {
    JointTrajectoryPoint {
        positions: s.q.clone(),
        velocities: s.qd.clone(),
        accelerations: s.qdd.clone(),
        effort: Vec::new(),
        time_from_start: Time::from_seconds(t),
    }
}

fn message(joint_names: &[String], points: Vec<JointTrajectoryPoint>) -> JointTrajectory {
    JointTrajectory {
        header: Header {
            stamp: Time { sec: 0, nanosec: 0 },
            frame_id: String::new(),
        },
        joint_names: joint_names.to_vec(),
        points,
    }
}

/// The move steps of a plan, in order.
fn moves(execution: &ExecutionFile) -> impl Iterator<Item = &StepFile> {
    execution.steps.iter().filter(|s| s.action == "move")
}

/// The export of a plan of `scene` in `format`, as file contents.
fn render(
    scene: &str,
    robot: &RobotFile,
    execution: &ExecutionFile,
    format: &str,
    concatenate: bool,
) -> Result<String, CliError> {
    let names = &robot.joint_names;
    let json = |v: Result<String, serde_json::Error>| {
        v.map(|s| format!("{s}\n"))
            .map_err(|e| CliError::Internal(format!("cannot format the export: {e}")))
    };
    match format {
        "joint-trajectory" if concatenate => {
            let mut points: Vec<JointTrajectoryPoint> = Vec::new();
            for step in moves(execution) {
                for s in &step.samples {
                    let p = point(s, step.start + s.t);
                    // The first sample of a move repeats the last of the one before when no
                    // gripper step lies between: keep the times strictly increasing.
                    if points
                        .last()
                        .is_some_and(|last| last.time_from_start >= p.time_from_start)
                    {
                        continue;
                    }
                    points.push(p);
                }
            }
            json(serde_json::to_string_pretty(&message(names, points)))
        }
        "joint-trajectory" => {
            let trajectories = moves(execution)
                .map(|step| MoveTrajectory {
                    step: step.index,
                    segment: step.segment.clone().unwrap_or_default(),
                    start: step.start,
                    trajectory: message(
                        names,
                        step.samples.iter().map(|s| point(s, s.t)).collect(),
                    ),
                })
                .collect();
            json(serde_json::to_string_pretty(&MoveTrajectories {
                format: "handey-joint-trajectories",
                version: 1,
                scene: scene.to_string(),
                robot: robot.name.clone(),
                duration: execution.duration,
                trajectories,
            }))
        }
        "csv" => {
            let mut out = String::from("time,step,segment");
            for prefix in ["q", "qd", "qdd"] {
                for n in names {
                    out.push_str(&format!(",{prefix}_{n}"));
                }
            }
            out.push('\n');
            for step in moves(execution) {
                let segment = step.segment.as_deref().unwrap_or("");
                for s in &step.samples {
                    out.push_str(&format!("{},{},{segment}", step.start + s.t, step.index));
                    for v in s.q.iter().chain(&s.qd).chain(&s.qdd) {
                        out.push_str(&format!(",{v}"));
                    }
                    out.push('\n');
                }
            }
            Ok(out)
        }
        other => Err(CliError::Usage(format!(
            "--format {other}: expected one of {}",
            EXPORT_FORMATS.join(", ")
        ))),
    }
}

/// `handey export`: writes the plan's timed trajectory in another format.
///
/// # Errors
/// [`CliError::Usage`] for an unknown format, [`CliError::Export`] for a file that is not a
/// format-3 or -4 plan.json with an execution sequence, [`CliError::Io`] when writing fails.
pub fn export(args: &ExportArgs) -> Result<(), CliError> {
    if !EXPORT_FORMATS.contains(&args.format.as_str()) {
        return Err(CliError::Usage(format!(
            "--format {}: expected one of {}",
            args.format,
            EXPORT_FORMATS.join(", ")
        )));
    }
    if args.concatenate && args.format != "joint-trajectory" {
        return Err(CliError::Usage(format!(
            "--concatenate applies to --format joint-trajectory only, not {}",
            args.format
        )));
    }
    let (scene, robot, execution) = read_plan(&args.plan)?;
    let text = render(&scene, &robot, &execution, &args.format, args.concatenate)?;
    let (dir, name) = match (args.out.parent(), args.out.file_name()) {
        (Some(d), Some(n)) => (d.to_path_buf(), n.to_os_string()),
        _ => {
            return Err(CliError::Usage(format!(
                "--out {}: give a file path",
                args.out.display()
            )));
        }
    };
    let mut outputs = Outputs::default();
    outputs.add(name, text);
    outputs.write_all(&dir)?;
    let moves = moves(&execution).count();
    let samples: usize = moves_samples(&execution);
    crate::output::say(format_args!(
        "wrote {} ({}, {moves} moves, {samples} samples, {:.3} s) from {}",
        args.out.display(),
        args.format,
        execution.duration,
        args.plan.display()
    ));
    Ok(())
}

fn moves_samples(execution: &ExecutionFile) -> usize {
    moves(execution).map(|s| s.samples.len()).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_round_to_nanoseconds_with_carry() {
        assert_eq!(Time::from_seconds(0.0), Time { sec: 0, nanosec: 0 });
        assert_eq!(
            Time::from_seconds(1.25),
            Time {
                sec: 1,
                nanosec: 250_000_000
            }
        );
        assert_eq!(
            Time::from_seconds(2.999_999_999_9),
            Time { sec: 3, nanosec: 0 }
        );
        assert_eq!(
            Time::from_seconds(0.01),
            Time {
                sec: 0,
                nanosec: 10_000_000
            }
        );
    }
}
