//! The plan report: what `plan.json` holds (field names are stable; see docs/plan-format.md),
//! built at the edge from the planner's domain types ([`PlanReport::new`]). Only this module
//! knows serde; numbers are rounded here, nowhere else.

use glam::{DAffine3, DQuat};
use handey_scene::Scene;
use serde::Serialize;

use crate::cspace::CspaceCounts;
use crate::execution::{
    Action, DEFAULT_ACCELERATION_PER_VELOCITY, DEFAULT_VELOCITY_LIMIT, Execution, RobotIdentity,
};
use crate::motion::{Segment, SegmentKind};
use crate::plan::{PlanOutcome, Planned};
use crate::search::Config;
use crate::verify::{PathCheck, VerifyOptions};

/// Format version of `plan.json` (4: the optional `regrasp` section).
pub const PLAN_FORMAT: u32 = 4;

/// A rigid pose: position (m) and unit quaternion `[x, y, z, w]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PoseOut {
    /// Translation, metres.
    pub position: [f64; 3],
    /// Rotation as a unit quaternion `[x, y, z, w]` (w ≥ 0).
    pub quaternion: [f64; 4],
}

impl PoseOut {
    /// From an affine transform (rotation part orthonormal).
    pub fn from_affine(a: &DAffine3) -> PoseOut {
        let mut q = DQuat::from_mat3(&a.matrix3).normalize();
        if q.w < 0.0 {
            q = -q;
        }
        PoseOut {
            position: round_all(a.translation.to_array()),
            quaternion: round_all(q.to_array()),
        }
    }
}

/// Rounds to 1e-12 so that the printed plan does not depend on the last floating-point bit.
fn round_all<const N: usize>(v: [f64; N]) -> [f64; N] {
    v.map(round12)
}

fn round12(x: f64) -> f64 {
    let r = (x * 1e12).round() / 1e12;
    if r == 0.0 { 0.0 } else { r }
}

/// A grasp-plane configuration `(x, y, θ)`, rounded.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ConfigOut {
    /// x along `u`, metres.
    pub x: f64,
    /// y along `v`, metres.
    pub y: f64,
    /// θ about `n` from `u`, radians.
    pub theta: f64,
}

impl From<&Config> for ConfigOut {
    fn from(c: &Config) -> Self {
        ConfigOut {
            x: round12(c.x),
            y: round12(c.y),
            theta: round12(c.theta),
        }
    }
}

/// The second feature of a pair: `{"face": i}`, `{"edge": [i, j]}` (end vertices) or
/// `{"vertex": i}`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SecondFeatureOut {
    /// A face index (face-face pair).
    Face(usize),
    /// An edge's end vertex indices (face-edge pair).
    Edge([usize; 2]),
    /// A vertex index (face-vertex pair).
    Vertex(usize),
}

impl SecondFeatureOut {
    /// The pair of face `face_a` with this feature in words: `faces 0-1`, `face 3 and edge
    /// 4-7`, `face 2 and vertex 5`.
    pub fn label(&self, face_a: usize) -> String {
        match self {
            SecondFeatureOut::Face(b) => format!("faces {face_a}-{b}"),
            SecondFeatureOut::Edge([a, b]) => format!("face {face_a} and edge {a}-{b}"),
            SecondFeatureOut::Vertex(v) => format!("face {face_a} and vertex {v}"),
        }
    }
}

impl From<handey_scene::Feature> for SecondFeatureOut {
    fn from(f: handey_scene::Feature) -> Self {
        match f {
            handey_scene::Feature::Face(i) => SecondFeatureOut::Face(i),
            handey_scene::Feature::Edge(e) => SecondFeatureOut::Edge(e),
            handey_scene::Feature::Vertex(v) => SecondFeatureOut::Vertex(v),
        }
    }
}

/// The chosen feature pair and its grasp frame, in the part's frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FeaturePairOut {
    /// First face index (its outward normal is the grasp frame's z axis).
    pub face_a: usize,
    /// Second face index (`face_a` again for a face-edge or face-vertex pair: see `second`).
    pub face_b: usize,
    /// `"face-face"`, `"face-edge"` or `"face-vertex"`.
    pub kind: &'static str,
    /// The second feature.
    pub second: SecondFeatureOut,
    /// Distance between the faces (m).
    pub distance: f64,
    /// Overlap area of the two faces (m²).
    pub overlap_area: f64,
    /// part ← grasp frame.
    pub pose_part_grasp: PoseOut,
    /// Rank of the pair in the stability order (0 = most stable).
    pub rank: usize,
}

/// The gripper at one end of the plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GripperAt {
    /// world ← gripper.
    pub pose_world_gripper: PoseOut,
    /// Joint angles (rad), when a robot is planned for.
    pub joints: Option<[f64; 6]>,
}

/// One waypoint of a Cartesian path in the grasp plane.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Waypoint {
    /// x (m, grasp frame).
    pub x: f64,
    /// y (m, grasp frame).
    pub y: f64,
    /// θ (rad, about the grasp normal).
    pub theta: f64,
    /// world ← gripper.
    pub pose_world_gripper: PoseOut,
    /// Joint angles (rad), when a robot is planned for.
    pub joints: Option<[f64; 6]>,
}

/// The configuration branches of the plan.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct BranchOut {
    /// Branch during the approach (pickup).
    pub pickup: String,
    /// Branch during the departure (putdown).
    pub putdown: String,
}

/// Why a feature pair gave no plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rejection {
    /// First face.
    pub face_a: usize,
    /// Second face (`face_a` again for a face-edge or face-vertex pair: see `second`).
    pub face_b: usize,
    /// The second feature.
    pub second: SecondFeatureOut,
    /// The stage that failed (see `Stage::name`).
    pub stage: &'static str,
    /// In words.
    pub reason: String,
}

/// A grasp that passed the exact verification but got no complete motion.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MotionRejection {
    /// First face.
    pub face_a: usize,
    /// Second face.
    pub face_b: usize,
    /// The grasp (x, y, θ) in the pair's grasp frame.
    pub grasp: ConfigOut,
    /// The segment that failed (see `segments`), or `not_attempted`.
    pub segment: &'static str,
    /// In words.
    pub reason: String,
}

/// Wall-clock time per step, milliseconds (the only fields that differ between runs).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Timings {
    /// Projection into the grasp plane (all parts, both phases, all pairs tried).
    pub projection_ms: f64,
    /// Building C-space slices (gripper, kinematic and arm constraints).
    pub slices_ms: f64,
    /// The search itself (minus slice building).
    pub search_ms: f64,
    /// Exact verification.
    pub verification_ms: f64,
    /// Gross motions, lift-off and set-down, planned and checked.
    pub motion_ms: f64,
    /// The execution sequence: every segment timed and sampled.
    pub execution_ms: f64,
    /// Everything.
    pub total_ms: f64,
}

/// Work counters.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Counts {
    /// Feature pairs considered.
    pub pairs_tried: usize,
    /// Candidate plans handed to verification.
    pub candidates_verified: usize,
    /// Gripper C-space slices built (both phases).
    pub slices_built: u64,
    /// Of those, full slices.
    pub slices_full: u64,
    /// Per-branch free slices built.
    pub branch_slices_built: u64,
    /// Obstacle-run × shape-run pairs processed.
    pub runs_processed: u64,
    /// Grasp configurations the rasters blocked that the search tested exactly.
    pub exact_probes: u64,
}

impl Counts {
    pub(crate) fn add(&mut self, c: &CspaceCounts) {
        self.slices_built += c.slices_built;
        self.slices_full += c.slices_full;
        self.branch_slices_built += c.branch_slices_built;
        self.runs_processed += c.run_pairs;
    }
}

/// The verification's step limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct VerifyOptionsOut {
    /// Largest translation between samples (m).
    pub max_step_m: f64,
    /// Largest rotation between samples (rad).
    pub max_step_rad: f64,
    /// Largest joint change between samples of one continuous motion (rad).
    pub max_joint_step_rad: f64,
}

impl From<&VerifyOptions> for VerifyOptionsOut {
    fn from(o: &VerifyOptions) -> Self {
        VerifyOptionsOut {
            max_step_m: o.max_step_m,
            max_step_rad: o.max_step_rad,
            max_joint_step_rad: o.max_joint_step_rad,
        }
    }
}

/// The check of one Cartesian path.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PathCheckOut {
    /// `"approach"` or `"departure"`.
    pub path: &'static str,
    /// `"pickup"` or `"putdown"`.
    pub phase: &'static str,
    /// Configurations checked.
    pub samples: usize,
    /// Every sample passed.
    pub passed: bool,
    /// The first failure, if any.
    pub failure: Option<String>,
    /// Largest joint step between consecutive samples (rad), 0 without a robot.
    pub max_joint_step_rad: f64,
}

impl From<&PathCheck> for PathCheckOut {
    fn from(p: &PathCheck) -> Self {
        PathCheckOut {
            path: p.path,
            phase: p.phase.name(),
            samples: p.samples,
            passed: p.passed,
            failure: p.failure.clone(),
            max_joint_step_rad: round12(p.max_joint_step_rad),
        }
    }
}

/// The exact verification of the chosen plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VerificationOut {
    /// Both paths passed.
    pub passed: bool,
    /// The step limits used.
    pub options: VerifyOptionsOut,
    /// Approach and departure.
    pub paths: Vec<PathCheckOut>,
    /// What was checked, in words.
    pub checks: Vec<&'static str>,
    /// `"verified"` when the complete motion (`segments`) was planned and every segment
    /// passed its check; `"not_checked"` without a robot or with `--no-motion`.
    pub transit: &'static str,
    /// The paper's candidate conditions in continuous geometry (m; ≥ 0 when they hold): the
    /// grasp point's inscribed finger circle inside both faces, the approach and departure
    /// points' circumscribed circles clear of them.
    pub candidate_margins_m: MarginsOut,
}

/// The candidate conditions' margins, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MarginsOut {
    /// At the grasp point.
    pub grasp: f64,
    /// At the approach point.
    pub approach: f64,
    /// At the departure point.
    pub departure: f64,
}

/// The independent check of one segment.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SegmentCheckOut {
    /// Every sample passed.
    pub passed: bool,
    /// Configurations checked.
    pub samples: usize,
    /// Largest joint step between samples (rad).
    pub max_joint_step_rad: f64,
    /// Bound on any point's displacement between samples (m).
    pub max_point_step_m: f64,
    /// The first failure, if any.
    pub failure: Option<String>,
}

/// One segment of the complete motion.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SegmentOut {
    /// `to_approach`, `approach`, `lift_off`, `transit`, `set_down`, `departure`, `to_final`.
    pub name: &'static str,
    /// `gross` or `cartesian`.
    pub kind: &'static str,
    /// The part is in the gripper.
    pub holding_part: bool,
    /// Distance between the fingers (m).
    pub gripper_opening_m: f64,
    /// IK branch of a Cartesian segment.
    pub branch: Option<&'static str>,
    /// Direction of a lift-off or set-down (world frame, unit, away from the support).
    pub direction: Option<[f64; 3]>,
    /// Joint configurations (rad), in order.
    pub configurations: Vec<[f64; 6]>,
    /// Time-free parameter in [0, 1] per configuration.
    pub s: Vec<f64>,
    /// The independent check.
    pub check: SegmentCheckOut,
}

impl SegmentOut {
    /// The segment, its branch named in the arm's `family`.
    fn new(s: &Segment, family: Option<handey_kinematics::ArmFamily>) -> Self {
        SegmentOut {
            name: s.name.as_str(),
            kind: match s.kind {
                SegmentKind::Gross => "gross",
                SegmentKind::Cartesian => "cartesian",
            },
            holding_part: s.holding_part,
            gripper_opening_m: round12(s.gripper_opening_m),
            branch: s.branch.map(|b| match family {
                Some(f) => f.branch_name(b),
                None => b.name(),
            }),
            direction: s.direction.map(|d| round_all(d.to_array())),
            configurations: s.configurations.iter().map(|q| round_all(*q)).collect(),
            s: s.s.iter().map(|v| round12(*v)).collect(),
            check: SegmentCheckOut {
                passed: s.check.passed,
                samples: s.check.samples,
                max_joint_step_rad: round12(s.check.max_joint_step_rad),
                max_point_step_m: round12(s.check.max_point_step_m),
                failure: s.check.failure.clone(),
            },
        }
    }
}

/// The planner's answer for one scene (serialised as `plan.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanReport {
    /// Format version of this report ([`PLAN_FORMAT`]).
    pub format: u32,
    /// The scene's name.
    pub scene: String,
    /// Units of every number.
    pub units: Units,
    /// The robot planned for (null for the gripper alone).
    pub robot: Option<RobotOut>,
    /// True when a verified plan exists.
    pub feasible: bool,
    /// The chosen feature pair (when feasible).
    pub feature_pair: Option<FeaturePairOut>,
    /// The grasp (x, y, θ) in the grasp frame.
    pub grasp: Option<ConfigOut>,
    /// The configuration branches.
    pub branch: Option<BranchOut>,
    /// The gripper at the grasp, pickup.
    pub pickup: Option<GripperAt>,
    /// The gripper at the grasp, putdown.
    pub putdown: Option<GripperAt>,
    /// Approach point → grasp point (pickup).
    pub approach: Vec<Waypoint>,
    /// Grasp point → departure point (putdown).
    pub departure: Vec<Waypoint>,
    /// Length of the approach in the grasp plane (m).
    pub approach_length_m: Option<f64>,
    /// Length of the departure in the grasp plane (m).
    pub departure_length_m: Option<f64>,
    /// The grasp's clearance in the C-space at both ends (m, see `Candidate::clearance_m`).
    pub grasp_clearance_m: Option<f64>,
    /// The exact verification of the chosen plan.
    pub verification: Option<VerificationOut>,
    /// The complete motion in execution order, each segment checked; empty without a robot.
    pub segments: Vec<SegmentOut>,
    /// The complete motion as timed steps with the gripper's (null without segments).
    pub execution: Option<ExecutionOut>,
    /// Verified grasps whose complete motion failed, in the order tried, with the segment.
    pub motion_failures: Vec<MotionRejection>,
    /// Pairs that gave no plan, in the order tried, with the reason.
    pub rejected: Vec<Rejection>,
    /// Candidate plans from the rasters that the exact verification refused, with the first
    /// failure of each.
    pub verification_failures: Vec<String>,
    /// Work counters.
    pub counts: Counts,
    /// Timings (vary between runs).
    pub timing: Timings,
    /// The plan with regrasps, when one was searched for (`handey plan --regrasp`); absent
    /// otherwise. The fields above are the single-grasp attempt.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub regrasp: Option<RegraspOut>,
}

/// A search for a plan with regrasps (`plan.json`'s `regrasp`): the legs in execution order,
/// each a plan of its own (its `plan.json`, figures and 3-D view in `folder`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RegraspOut {
    /// Whether a plan with up to the asked number of regrasps exists.
    pub feasible: bool,
    /// Its number of regrasps (legs − 1), null without a plan.
    pub regrasps: Option<usize>,
    /// The legs in order: the part moves from each leg's `from` to its `to` with one grasp.
    pub legs: Vec<LegOut>,
    /// What the search explored.
    pub explored: ExploredOut,
}

/// One leg of a plan with regrasps.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LegOut {
    /// The folder (relative to plan.json's) holding the leg's own plan.json and figures.
    pub folder: String,
    /// The part's pose (world ← object) where the leg picks it up.
    pub from: PoseOut,
    /// The part's pose where the leg puts it down.
    pub to: PoseOut,
    /// The leg's feature pair.
    pub feature_pair: Option<FeaturePairOut>,
    /// The leg's grasp in its pair's grasp frame.
    pub grasp: Option<ConfigOut>,
    /// Whether the leg's plan passed the exact verification.
    pub verified: bool,
    /// Segments of the leg's complete motion (0 without it).
    pub segments: usize,
    /// The leg's execution time (s), null without a complete motion.
    pub duration_s: Option<f64>,
}

/// Work counters of the regrasp search ([`crate::regrasp::RegraspCounts`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ExploredOut {
    /// Stable resting orientations of the part.
    pub stable_poses: usize,
    /// Intermediate placements tried.
    pub placements: usize,
    /// Legs planned during the search.
    pub legs_planned: usize,
    /// Legs ruled out without planning (every pair uses a face flat on a support, or failed
    /// before for want of a gripper-free grasp at the same pickup).
    pub legs_ruled_out: usize,
    /// Chains planned again with the caller's options.
    pub chains_completed: usize,
}

impl RegraspOut {
    /// The report of a regrasp search; leg `k` (from 1) lives in `leg-k/`.
    pub fn new(r: &crate::regrasp::RegraspOutcome) -> RegraspOut {
        let legs = r
            .legs
            .iter()
            .enumerate()
            .map(|(k, leg)| {
                let report = PlanReport::new(&leg.scene, &leg.outcome);
                LegOut {
                    folder: format!("leg-{}", k + 1),
                    from: PoseOut::from_affine(&leg.scene.part.pickup.to_affine()),
                    to: PoseOut::from_affine(&leg.scene.part.putdown.to_affine()),
                    feature_pair: report.feature_pair,
                    grasp: report.grasp,
                    verified: report.verification.as_ref().is_some_and(|v| v.passed),
                    segments: report.segments.len(),
                    duration_s: report.execution.as_ref().map(|e| e.duration),
                }
            })
            .collect();
        let c = r.counts;
        RegraspOut {
            feasible: r.feasible(),
            regrasps: r.regrasps(),
            legs,
            explored: ExploredOut {
                stable_poses: c.stable_poses,
                placements: c.placements,
                legs_planned: c.legs_planned,
                legs_ruled_out: c.legs_ruled_out,
                chains_completed: c.chains_completed,
            },
        }
    }
}

impl PlanReport {
    /// The report of `outcome`, a plan of `scene`.
    pub fn new(scene: &Scene, outcome: &PlanOutcome) -> PlanReport {
        let mut report = PlanReport {
            format: PLAN_FORMAT,
            regrasp: None,
            scene: scene.name.clone(),
            units: Units::SI,
            robot: outcome.robot.as_ref().map(RobotOut::from),
            feasible: outcome.plan.is_some(),
            feature_pair: None,
            grasp: None,
            branch: None,
            pickup: None,
            putdown: None,
            approach: Vec::new(),
            departure: Vec::new(),
            approach_length_m: None,
            departure_length_m: None,
            grasp_clearance_m: None,
            verification: None,
            segments: Vec::new(),
            execution: None,
            motion_failures: outcome
                .motion_failures
                .iter()
                .map(|m| MotionRejection {
                    face_a: m.face_a,
                    face_b: m.face_b,
                    grasp: ConfigOut::from(&m.grasp),
                    segment: m.failure.segment.map_or("not_attempted", |s| s.as_str()),
                    reason: m.failure.reason.clone(),
                })
                .collect(),
            rejected: outcome
                .pairs
                .iter()
                .filter(|d| d.candidate.is_none())
                .map(|d| Rejection {
                    face_a: d.pair.face_a,
                    face_b: d.pair.face_b,
                    second: d.pair.second.into(),
                    stage: d.stage.name(),
                    reason: d.reason.clone(),
                })
                .collect(),
            verification_failures: outcome.verification_failures.clone(),
            counts: outcome.counts,
            timing: outcome.timing,
        };
        if let Some(plan) = &outcome.plan {
            report.fill_plan(scene, outcome, plan);
        }
        report
    }

    fn fill_plan(&mut self, scene: &Scene, outcome: &PlanOutcome, plan: &Planned) {
        let Some(detail) = outcome.pairs.get(plan.pair) else {
            return;
        };
        let pair = &detail.pair;
        let cand = &plan.candidate;
        let verification = &plan.verification;
        let frame = &pair.frame;
        let pose_pickup = scene.part.pickup.to_affine();
        let pose_putdown = scene.part.putdown.to_affine();
        let joints_of = |path: usize, i: usize| -> Option<[f64; 6]> {
            verification
                .paths
                .get(path)
                .and_then(|p| p.waypoint_joints.get(i))
                .map(|q| round_all(*q))
        };
        let waypoints = |cs: &[Config], pose_part: DAffine3, path: usize| -> Vec<Waypoint> {
            cs.iter()
                .enumerate()
                .map(|(i, c)| Waypoint {
                    x: round12(c.x),
                    y: round12(c.y),
                    theta: round12(c.theta),
                    pose_world_gripper: PoseOut::from_affine(
                        &frame.pose_world_gripper(&pose_part, c.x, c.y, c.theta),
                    ),
                    joints: joints_of(path, i),
                })
                .collect()
        };
        self.approach = waypoints(&cand.approach, pose_pickup, 0);
        self.departure = waypoints(&cand.departure, pose_putdown, 1);
        let g = cand.grasp;
        let at = |pose_part: &DAffine3, joints| GripperAt {
            pose_world_gripper: PoseOut::from_affine(
                &frame.pose_world_gripper(pose_part, g.x, g.y, g.theta),
            ),
            joints,
        };
        self.pickup = Some(at(
            &pose_pickup,
            self.approach.last().and_then(|w| w.joints),
        ));
        self.putdown = Some(at(
            &pose_putdown,
            self.departure.first().and_then(|w| w.joints),
        ));
        self.grasp = Some(ConfigOut::from(&g));
        self.approach_length_m = Some(round12(cand.approach_length()));
        self.departure_length_m = Some(round12(cand.departure_length()));
        self.grasp_clearance_m = Some(round12(cand.clearance_m));
        self.branch = Some(BranchOut {
            pickup: plan.branch_name(plan.branches[0]),
            putdown: plan.branch_name(plan.branches[1]),
        });
        self.feature_pair = Some(FeaturePairOut {
            face_a: pair.face_a,
            face_b: pair.face_b,
            kind: pair.kind(),
            second: pair.second.into(),
            distance: round12(pair.distance),
            overlap_area: round12(pair.overlap_area),
            pose_part_grasp: PoseOut::from_affine(&frame.pose_object_grasp),
            rank: detail.rank,
        });
        self.verification = Some(VerificationOut {
            passed: verification.passed,
            options: VerifyOptionsOut::from(&verification.options),
            paths: verification.paths.iter().map(PathCheckOut::from).collect(),
            checks: verification.checks.clone(),
            transit: if plan.segments.is_empty() {
                "not_checked"
            } else {
                "verified"
            },
            candidate_margins_m: MarginsOut {
                grasp: round12(verification.margins.grasp_m),
                approach: round12(verification.margins.approach_m),
                departure: round12(verification.margins.departure_m),
            },
        });
        self.segments = plan
            .segments
            .iter()
            .map(|s| SegmentOut::new(s, plan.arm_family))
            .collect();
        self.execution = plan.execution.as_ref().map(ExecutionOut::from);
    }
}

/// The units of plan.json's numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Units {
    /// Lengths and positions.
    pub length: &'static str,
    /// Angles and joint positions.
    pub angle: &'static str,
    /// Times.
    pub time: &'static str,
    /// Joint velocities.
    pub joint_velocity: &'static str,
    /// Joint accelerations.
    pub joint_acceleration: &'static str,
    /// Gripper speeds.
    pub speed: &'static str,
}

impl Units {
    /// Metres, radians, seconds.
    pub const SI: Units = Units {
        length: "m",
        angle: "rad",
        time: "s",
        joint_velocity: "rad/s",
        joint_acceleration: "rad/s^2",
        speed: "m/s",
    };
}

/// The URDF's content hash.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct HashOut {
    /// `fnv1a-64` (offset basis 0xcbf29ce484222325, prime 0x100000001b3, over the file's bytes).
    pub algorithm: &'static str,
    /// 16 lower-case hex digits.
    pub value: String,
}

/// The tool frame: the gripper frame on the tip link.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ToolFrameOut {
    /// `gripper`.
    pub name: &'static str,
    /// The link it is fixed to (the chain's tip link, the flange).
    pub parent_link: String,
    /// Tip link ← gripper.
    pub pose_parent_gripper: PoseOut,
    /// What the frame is, in words.
    pub description: &'static str,
}

/// The robot planned for.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobotOut {
    /// `<robot name>` of the URDF.
    pub name: String,
    /// The URDF file as the scene resolved it.
    pub urdf: String,
    /// Hash of the URDF text.
    pub urdf_hash: HashOut,
    /// The six actuated joints, in chain order: the order of every joint vector in this file.
    pub joint_names: Vec<String>,
    /// The chain's root link.
    pub base_link: String,
    /// The chain's tip link (the flange).
    pub tip_link: String,
    /// World ← base link.
    pub pose_world_base: PoseOut,
    /// The gripper frame on the tip link.
    pub tool_frame: ToolFrameOut,
    /// The analytic model the arm is driven by: `"OPW"`, `"UR"` or `"Panda"`.
    pub family: &'static str,
    /// A seventh joint held at a value (a Panda's joint 7, `--joint7`); absent for a
    /// six-joint arm.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub held_joint: Option<HeldJointOut>,
}

/// A joint held at a value while the others move.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HeldJointOut {
    /// The joint's URDF name.
    pub name: String,
    /// Its value, radians.
    pub value_rad: f64,
}

impl From<&RobotIdentity> for RobotOut {
    fn from(r: &RobotIdentity) -> Self {
        RobotOut {
            name: r.name.clone(),
            urdf: r.urdf.display().to_string(),
            urdf_hash: HashOut {
                algorithm: "fnv1a-64",
                value: format!("{:016x}", r.urdf_fnv1a64),
            },
            joint_names: r.joint_names.to_vec(),
            base_link: r.base_link.clone(),
            tip_link: r.tip_link.clone(),
            pose_world_base: PoseOut::from_affine(&r.pose_world_base),
            tool_frame: ToolFrameOut {
                name: "gripper",
                parent_link: r.tip_link.clone(),
                pose_parent_gripper: PoseOut::from_affine(&r.pose_tip_gripper),
                description: "origin at the gripper's reference point (the centre of the finger pads, midway between the fingers); x the closing direction, z the approach direction (flange towards fingertips), y = z × x",
            },
            family: r.family,
            held_joint: r.held_joint.as_ref().map(|(name, value)| HeldJointOut {
                name: name.clone(),
                value_rad: *value,
            }),
        }
    }
}

/// The settings the plan was timed with.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ExecutionSettingsOut {
    /// Factor on every joint velocity limit.
    pub velocity_scaling: f64,
    /// Factor on every joint acceleration limit.
    pub acceleration_scaling: f64,
    /// Largest Euclidean joint-space distance of the timed path from each segment's planned
    /// piecewise-linear path (rad).
    pub path_tolerance_rad: f64,
    /// Speed limit of the gripper's reference point on Cartesian segments (m/s).
    pub cartesian_speed_limit_m_s: f64,
    /// Time the gripper takes to open or close (s).
    pub gripper_time_s: f64,
    /// Period of the samples of each move (s; the last sample of a move is at its end).
    pub sample_period_s: f64,
}

/// The joint limits the plan is timed with.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LimitsOut {
    /// Velocity limit per joint (rad/s), before scaling.
    pub velocity: [f64; 6],
    /// Acceleration limit per joint (rad/s²), before scaling.
    pub acceleration: [f64; 6],
    /// `urdf`, `scene` or `default` per joint.
    pub velocity_source: [&'static str; 6],
    /// `scene` or `default` per joint.
    pub acceleration_source: [&'static str; 6],
    /// Velocity limit (rad/s) of a joint with none in the URDF or the scene.
    pub default_velocity: f64,
    /// A `default` acceleration limit is this times the joint's velocity limit (1/s).
    pub default_acceleration_per_velocity: f64,
    /// Velocity limit per joint as used (rad/s): `velocity × velocity_scaling`.
    pub scaled_velocity: [f64; 6],
    /// Acceleration limit per joint as used (rad/s²): `acceleration × acceleration_scaling`.
    pub scaled_acceleration: [f64; 6],
}

/// One sample of a move.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SampleOut {
    /// Time from the move's start (s).
    pub t: f64,
    /// Joint positions (rad).
    pub q: [f64; 6],
    /// Joint velocities (rad/s).
    pub qd: [f64; 6],
    /// Joint accelerations (rad/s²).
    pub qdd: [f64; 6],
}

/// What one step does.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "action", rename_all = "snake_case")]
pub enum ActionOut {
    /// Open the gripper.
    OpenGripper {
        /// Target opening (m).
        width: f64,
    },
    /// Close the gripper on the part.
    CloseGripper {
        /// Target opening (m).
        width: f64,
        /// Expected opening at contact (m): the distance between the grasped faces.
        contact_width: f64,
    },
    /// The part moves with the gripper from here on.
    Attach {
        /// The part's name.
        part: String,
        /// The link it is attached to (the tip link).
        link: String,
        /// Gripper ← part.
        pose_gripper_part: PoseOut,
    },
    /// The part stays where it is from here on.
    Detach {
        /// The part's name.
        part: String,
        /// World ← part where it is left.
        pose_world_part: PoseOut,
    },
    /// A timed joint trajectory along one segment, rest to rest.
    Move {
        /// The segment (see `segments`).
        segment: &'static str,
        /// The part is in the gripper.
        holding_part: bool,
        /// Gripper speed limit (m/s) on a Cartesian segment, else null.
        cartesian_speed_limit_m_s: Option<f64>,
        /// Time from the move's start (s) at which the trajectory is closest to each of the
        /// segment's configurations.
        waypoint_times: Vec<f64>,
        /// The trajectory every `sample_period_s` from 0, and at its end.
        samples: Vec<SampleOut>,
    },
}

/// One step of the execution sequence.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepOut {
    /// Position in the sequence, from 0.
    pub index: usize,
    /// Start time (s from the start of the execution).
    pub start: f64,
    /// Duration (s).
    pub duration: f64,
    /// What it does (the `action` field and its own fields).
    #[serde(flatten)]
    pub action: ActionOut,
}

/// The complete motion as timed steps.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExecutionOut {
    /// How the segments were timed, in words.
    pub method: &'static str,
    /// The settings.
    pub settings: ExecutionSettingsOut,
    /// The joint limits.
    pub limits: LimitsOut,
    /// Total duration (s).
    pub duration: f64,
    /// The steps, in order, each starting when the one before ends.
    pub steps: Vec<StepOut>,
    /// What the user should know (e.g. joints timed at the default velocity limit).
    pub warnings: Vec<String>,
}

impl From<&Execution> for ExecutionOut {
    fn from(e: &Execution) -> Self {
        let o = &e.options;
        let l = &e.limits;
        let steps = e
            .steps
            .iter()
            .enumerate()
            .map(|(index, step)| StepOut {
                index,
                start: round12(step.start_s),
                duration: round12(step.duration_s),
                action: match &step.action {
                    Action::OpenGripper { width_m } => ActionOut::OpenGripper {
                        width: round12(*width_m),
                    },
                    Action::CloseGripper {
                        width_m,
                        contact_width_m,
                    } => ActionOut::CloseGripper {
                        width: round12(*width_m),
                        contact_width: round12(*contact_width_m),
                    },
                    Action::Attach {
                        part,
                        link,
                        pose_gripper_part,
                    } => ActionOut::Attach {
                        part: part.clone(),
                        link: link.clone(),
                        pose_gripper_part: PoseOut::from_affine(pose_gripper_part),
                    },
                    Action::Detach {
                        part,
                        pose_world_part,
                    } => ActionOut::Detach {
                        part: part.clone(),
                        pose_world_part: PoseOut::from_affine(pose_world_part),
                    },
                    Action::Move(m) => ActionOut::Move {
                        segment: m.segment.as_str(),
                        holding_part: m.holding_part,
                        cartesian_speed_limit_m_s: m.cartesian_speed_m_s.map(round12),
                        waypoint_times: m
                            .trajectory
                            .waypoint_times()
                            .iter()
                            .map(|t| round12(*t))
                            .collect(),
                        samples: m
                            .samples
                            .iter()
                            .map(|s| SampleOut {
                                t: round12(s.time),
                                q: round_slice(&s.q),
                                qd: round_slice(&s.qd),
                                qdd: round_slice(&s.qdd),
                            })
                            .collect(),
                    },
                },
            })
            .collect();
        ExecutionOut {
            method: "each segment timed from rest to rest along its configurations (corners blended by circular arcs within path_tolerance_rad, Kunz & Stilman 2012), time-optimal under the scaled joint velocity and acceleration limits by reachability analysis (TOPP-RA, Pham & Pham 2018) with the limits holding over whole intervals; Cartesian segments also under the gripper speed limit (handey-trajectory)",
            settings: ExecutionSettingsOut {
                velocity_scaling: o.velocity_scaling,
                acceleration_scaling: o.acceleration_scaling,
                path_tolerance_rad: o.path_tolerance_rad,
                cartesian_speed_limit_m_s: o.cartesian_speed_m_s,
                gripper_time_s: o.gripper_time_s,
                sample_period_s: o.sample_period_s,
            },
            limits: LimitsOut {
                velocity: round_all(l.velocity),
                acceleration: round_all(l.acceleration),
                velocity_source: l.velocity_source.map(|s| s.as_str()),
                acceleration_source: l.acceleration_source.map(|s| s.as_str()),
                default_velocity: DEFAULT_VELOCITY_LIMIT,
                default_acceleration_per_velocity: DEFAULT_ACCELERATION_PER_VELOCITY,
                scaled_velocity: round_all(l.velocity.map(|v| v * o.velocity_scaling)),
                scaled_acceleration: round_all(l.acceleration.map(|a| a * o.acceleration_scaling)),
            },
            duration: round12(e.duration_s),
            steps,
            warnings: e.warnings.clone(),
        }
    }
}

/// The first six values of `v`, rounded (zeros for missing ones: the planner's joint vectors
/// have six).
fn round_slice(v: &[f64]) -> [f64; 6] {
    std::array::from_fn(|j| v.get(j).copied().map_or(0.0, round12))
}

/// Formats a plan for `plan.json` (pretty, stable field order).
///
/// # Errors
/// Only if serialisation fails (it does not for finite numbers).
pub fn to_json(report: &PlanReport) -> Result<String, serde_json::Error> {
    serde_json::to_string_pretty(report)
}
