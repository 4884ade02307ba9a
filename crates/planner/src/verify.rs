//! Exact verification of a candidate plan, independent of the rasters: the gripper's four boxes
//! against every solid at fine steps, IK within the joint limits in one continuous branch, and
//! links 1-3 free of collision.

use glam::DAffine3;
use handey_kinematics::{Branch, Robot};
use handey_scene::{GraspFrame, Gripper, GripperPart, pose_grasp_gripper};

use crate::search::Config;
use crate::world::{Phase, World};

/// The arm as the verification needs it.
#[derive(Debug, Clone, Copy)]
pub struct ArmModel<'a> {
    /// The robot (chain, IK, collision shapes).
    pub robot: &'a Robot,
    /// world ← robot base.
    pub pose_world_base: DAffine3,
    /// flange ← gripper.
    pub pose_flange_gripper: DAffine3,
}

/// Step limits of the verification.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct VerifyOptions {
    /// Largest translation between samples (m); the issue asks ≤ 1 mm.
    pub max_step_m: f64,
    /// Largest rotation between samples (rad); the issue asks ≤ 0.5°.
    pub max_step_rad: f64,
    /// Largest change of any joint between consecutive samples (rad) for the IK solutions to
    /// count as one continuous motion.
    pub max_joint_step_rad: f64,
}

impl Default for VerifyOptions {
    fn default() -> Self {
        VerifyOptions {
            max_step_m: 0.001,
            max_step_rad: 0.5_f64.to_radians(),
            max_joint_step_rad: 0.05,
        }
    }
}

/// The outcome of checking one Cartesian path.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PathCheck {
    /// `"approach"` or `"departure"`.
    pub path: &'static str,
    /// `"pickup"` or `"putdown"`.
    pub phase: Phase,
    /// Configurations checked.
    pub samples: usize,
    /// True when every sample passed.
    pub passed: bool,
    /// The first failure, if any (what, where).
    pub failure: Option<String>,
    /// Joint angles at each waypoint of the path (empty without a robot).
    #[serde(skip)]
    pub waypoint_joints: Vec<[f64; 6]>,
    /// Largest joint step between consecutive samples (rad), 0 without a robot.
    pub max_joint_step_rad: f64,
}

/// The verification of a whole plan.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Verification {
    /// Both paths passed.
    pub passed: bool,
    /// The step limits used.
    pub options: VerifyOptions,
    /// Approach and departure.
    pub paths: Vec<PathCheck>,
    /// What was checked, for readers of plan.json.
    pub checks: Vec<&'static str>,
    /// The gross transit from pickup to putdown is not checked by the grasp planner.
    pub transit: &'static str,
}

/// Inputs shared by the checks of one pair.
#[derive(Debug, Clone, Copy)]
pub struct Verifier<'a> {
    /// The gripper.
    pub gripper: &'a Gripper,
    /// The pair's grasp frame (object ← grasp).
    pub frame: &'a GraspFrame,
    /// The distance between the grasp faces (m).
    pub feature_distance: f64,
    /// world ← part at pickup.
    pub pose_world_part_pickup: DAffine3,
    /// world ← part at putdown.
    pub pose_world_part_putdown: DAffine3,
    /// Solids at pickup.
    pub pickup: &'a World,
    /// Solids at putdown.
    pub putdown: &'a World,
    /// The arm, if any.
    pub arm: Option<ArmModel<'a>>,
    /// Step limits.
    pub options: VerifyOptions,
}

impl Verifier<'_> {
    /// world ← gripper at `c` in `phase`.
    pub fn pose_world_gripper(&self, phase: Phase, c: &Config) -> DAffine3 {
        let part = match phase {
            Phase::Pickup => self.pose_world_part_pickup,
            Phase::Putdown => self.pose_world_part_putdown,
        };
        part * self.frame.pose_object_grasp * pose_grasp_gripper(c.x, c.y, c.theta)
    }

    /// Verifies approach (pickup, `branch_pickup`) and departure (putdown, `branch_putdown`).
    pub fn verify(
        &self,
        approach: &[Config],
        departure: &[Config],
        branch_pickup: Option<Branch>,
        branch_putdown: Option<Branch>,
    ) -> Verification {
        let a = self.check_path("approach", Phase::Pickup, approach, branch_pickup);
        let d = self.check_path("departure", Phase::Putdown, departure, branch_putdown);
        let mut checks = vec![
            "gripper boxes (fingers open by the clearance, body, flange) vs every solid, parry3d-f64, surface and containment",
        ];
        if self.arm.is_some() {
            checks.push("IK within joint limits in one branch, continuous between samples");
            checks.push("robot links 1-3 (URDF collision geometry) vs every solid");
        }
        Verification {
            passed: a.passed && d.passed,
            options: self.options,
            paths: vec![a, d],
            checks,
            transit: "not_checked",
        }
    }

    fn check_path(
        &self,
        name: &'static str,
        phase: Phase,
        waypoints: &[Config],
        branch: Option<Branch>,
    ) -> PathCheck {
        let world = match phase {
            Phase::Pickup => self.pickup,
            Phase::Putdown => self.putdown,
        };
        let mut check = PathCheck {
            path: name,
            phase,
            samples: 0,
            passed: true,
            failure: None,
            waypoint_joints: Vec::new(),
            max_joint_step_rad: 0.0,
        };
        let opening = self.gripper.approach_opening(self.feature_distance);
        let mut prev_q: Option<[f64; 6]> = None;
        let fail = |check: &mut PathCheck, msg: String| {
            check.passed = false;
            check.failure = Some(msg);
        };
        let Some(first) = waypoints.first() else {
            fail(&mut check, "empty path".to_string());
            return check;
        };
        let mut samples: Vec<(Config, bool)> = vec![(*first, true)];
        for w in waypoints.windows(2) {
            let (a, b) = (w[0], w[1]);
            let dist = (b.x - a.x).hypot(b.y - a.y);
            let n = ((dist / self.options.max_step_m).ceil())
                .max(((b.theta - a.theta).abs() / self.options.max_step_rad).ceil())
                .max(1.0) as usize;
            for s in 1..=n {
                let f = s as f64 / n as f64;
                let c = Config {
                    x: a.x + f * (b.x - a.x),
                    y: a.y + f * (b.y - a.y),
                    theta: a.theta + f * (b.theta - a.theta),
                };
                samples.push((c, s == n));
            }
        }
        for (c, is_waypoint) in samples {
            check.samples += 1;
            let pose = self.pose_world_gripper(phase, &c);
            for part in GripperPart::ALL {
                let b = self.gripper.part_box(part, opening);
                let pose_box = pose * DAffine3::from_translation(b.centre);
                if let Some(hit) = world.box_hit(&pose_box, b.half_extents) {
                    fail(
                        &mut check,
                        format!(
                            "gripper {} hits '{hit}' at x = {:.4} m, y = {:.4} m, θ = {:.4} rad",
                            part.name(),
                            c.x,
                            c.y,
                            c.theta
                        ),
                    );
                    return check;
                }
            }
            let (Some(arm), Some(branch)) = (&self.arm, branch) else {
                continue;
            };
            let pose_base_gripper = arm.pose_world_base.inverse() * pose;
            let sols = arm
                .robot
                .ik_tool(&pose_base_gripper, &arm.pose_flange_gripper);
            let limits = arm.robot.joint_limits();
            let best = sols
                .iter()
                .filter(|s| s.branch == branch)
                .map(|s| {
                    let mut s = *s;
                    if let Some(p) = prev_q {
                        s.q = nearest_equivalent(&s.q, &p, &limits.lower, &limits.upper);
                    }
                    s
                })
                .min_by(|a, b| {
                    let da = prev_q.map_or(0.0, |p| joint_distance(&p, &a.q));
                    let db = prev_q.map_or(0.0, |p| joint_distance(&p, &b.q));
                    da.total_cmp(&db)
                });
            let Some(sol) = best else {
                fail(
                    &mut check,
                    format!(
                        "no IK solution in branch {branch} within the joint limits at x = {:.4} m, y = {:.4} m, θ = {:.4} rad",
                        c.x, c.y, c.theta
                    ),
                );
                return check;
            };
            if let Some(p) = prev_q {
                let step = joint_distance(&p, &sol.q);
                check.max_joint_step_rad = check.max_joint_step_rad.max(step);
                if step > self.options.max_joint_step_rad {
                    fail(
                        &mut check,
                        format!(
                            "joint jump of {step:.3} rad in branch {branch} at x = {:.4} m, y = {:.4} m, θ = {:.4} rad (near a singularity)",
                            c.x, c.y, c.theta
                        ),
                    );
                    return check;
                }
            }
            prev_q = Some(sol.q);
            if is_waypoint || check.waypoint_joints.is_empty() {
                check.waypoint_joints.push(sol.q);
            }
            let links = arm.robot.link_poses_world(&arm.pose_world_base, &sol.q);
            let shapes = arm.robot.link_collision_shapes();
            for link in 1..=3 {
                let (Some(pose_link), Some(link_shapes)) = (links.get(link), shapes.get(link))
                else {
                    continue;
                };
                for ls in link_shapes {
                    let p = ls.parry_pose_world_shape(pose_link);
                    if let Some(hit) = world.shape_hit(ls.shape.as_ref(), &p) {
                        fail(
                            &mut check,
                            format!(
                                "robot link {link} hits '{hit}' at x = {:.4} m, y = {:.4} m, θ = {:.4} rad",
                                c.x, c.y, c.theta
                            ),
                        );
                        return check;
                    }
                }
            }
        }
        check
    }
}

/// `q` with each joint moved by a whole number of turns to the value nearest `prev` that stays
/// within `[lower, upper]` (joints whose range exceeds a turn, e.g. a PUMA's wrist, can follow
/// a motion through ±π without a jump).
pub fn nearest_equivalent(
    q: &[f64; 6],
    prev: &[f64; 6],
    lower: &[f64; 6],
    upper: &[f64; 6],
) -> [f64; 6] {
    let tau = std::f64::consts::TAU;
    std::array::from_fn(|j| {
        let k = ((prev[j] - q[j]) / tau).round();
        let cand = q[j] + k * tau;
        if cand >= lower[j] && cand <= upper[j] {
            cand
        } else {
            q[j]
        }
    })
}

/// Largest absolute joint difference.
pub fn joint_distance(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}
