//! The plan report: what `plan.json` holds (field names are stable; see docs/plan-format.md).

use glam::{DAffine3, DQuat};

use crate::cspace::CspaceCounts;
use crate::motion::Segment;
use crate::search::{Config, Stage};
use crate::verify::Verification;

/// A rigid pose: position (m) and unit quaternion `[x, y, z, w]`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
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
pub(crate) fn round_all<const N: usize>(v: [f64; N]) -> [f64; N] {
    v.map(round12)
}

pub(crate) fn round12(x: f64) -> f64 {
    let r = (x * 1e12).round() / 1e12;
    if r == 0.0 { 0.0 } else { r }
}

/// The chosen feature pair and its grasp frame, in the part's frame.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FeaturePairOut {
    /// First face index (its outward normal is the grasp frame's z axis).
    pub face_a: usize,
    /// Second face index.
    pub face_b: usize,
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
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GripperAt {
    /// world ← gripper.
    pub pose_world_gripper: PoseOut,
    /// Joint angles (rad), when a robot is planned for.
    pub joints: Option<[f64; 6]>,
}

/// One waypoint of a Cartesian path in the grasp plane.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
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
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct BranchOut {
    /// Branch during the approach (pickup).
    pub pickup: String,
    /// Branch during the departure (putdown).
    pub putdown: String,
}

/// Why a feature pair gave no plan.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Rejection {
    /// First face.
    pub face_a: usize,
    /// Second face.
    pub face_b: usize,
    /// The stage that failed.
    pub stage: Stage,
    /// In words.
    pub reason: String,
}

/// A grasp that passed the exact verification but got no complete motion.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MotionRejection {
    /// First face.
    pub face_a: usize,
    /// Second face.
    pub face_b: usize,
    /// The grasp (x, y, θ) in the pair's grasp frame.
    pub grasp: Config,
    /// The segment that failed (see `segments`).
    pub segment: &'static str,
    /// In words.
    pub reason: String,
}

/// Wall-clock time per step, milliseconds (the only fields that differ between runs).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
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
    /// Everything.
    pub total_ms: f64,
}

/// Work counters.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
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
}

impl Counts {
    pub(crate) fn add(&mut self, c: &CspaceCounts) {
        self.slices_built += c.slices_built;
        self.slices_full += c.slices_full;
        self.branch_slices_built += c.branch_slices_built;
        self.runs_processed += c.run_pairs;
    }
}

/// The planner's answer for one scene (serialised as `plan.json`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PlanReport {
    /// Format version of this report.
    pub format: u32,
    /// The scene's name.
    pub scene: String,
    /// True when a verified plan exists.
    pub feasible: bool,
    /// The chosen feature pair (when feasible).
    pub feature_pair: Option<FeaturePairOut>,
    /// The grasp (x, y, θ) in the grasp frame.
    pub grasp: Option<Config>,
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
    /// The exact verification of the chosen plan.
    pub verification: Option<Verification>,
    /// The complete motion in execution order (`to_approach`, `approach`, `lift_off`,
    /// `transit`, `set_down`, `departure`, `to_final`), each checked; empty without a robot.
    pub segments: Vec<Segment>,
    /// Verified grasps whose complete motion failed, in the order tried, with the segment.
    pub motion_failures: Vec<MotionRejection>,
    /// Pairs that gave no plan, in the order tried, with the reason.
    pub rejected: Vec<Rejection>,
    /// Candidate plans from the rasters that the exact verification refused, with the first
    /// failure of each (the raster approximations are conservative for the gripper but not for
    /// the kinematic table, so IK failures show up here).
    pub verification_failures: Vec<String>,
    /// Work counters.
    pub counts: Counts,
    /// Timings (vary between runs).
    pub timing: Timings,
}

/// Formats a plan for `plan.json` (pretty, stable field order).
///
/// # Errors
/// Only if serialisation fails (it does not for finite numbers).
pub fn to_json(report: &PlanReport) -> Result<String, serde_json::Error> {
    serde_json::to_string_pretty(report)
}
