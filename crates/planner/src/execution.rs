//! The execution sequence of a complete plan: every segment timed along its path under joint
//! velocity and acceleration limits (handey-trajectory), the gripper and attach/detach steps
//! between them, as one ordered list of steps with start times and durations.
//!
//! Limits: each joint's velocity limit is the scene's `robot.limits.velocity`, else the URDF's
//! `<limit velocity>`, else [`DEFAULT_VELOCITY_LIMIT`] (with a warning, as MoveIt does for a
//! joint without bounds). URDFs carry no acceleration limits: each joint's is the scene's
//! `robot.limits.acceleration`, else [`DEFAULT_ACCELERATION_PER_VELOCITY`] times its velocity
//! limit. The scalings of [`ExecutionOptions`] then apply to both, as MoveIt's.
//!
//! Every segment is one move, from rest to rest: the gripper acts between segments, and the
//! gross and Cartesian segments were checked with different collision models. The Cartesian
//! segments (approach, lift-off, set-down, departure) are also held to a speed limit of the
//! gripper's reference point ([`ExecutionOptions::cartesian_speed_m_s`]).

use glam::DAffine3;
use handey_kinematics::{JointMotionLimits, Robot};
use handey_scene::{MotionLimits, Scene};
use handey_trajectory::{
    CartesianSpeedLimit, JointLimits, Sample, Settings, Trajectory, TrajectoryError, parameterize,
};

use crate::error::PlannerError;
use crate::motion::{Segment, SegmentKind, SegmentName};
use crate::plan::PlanOutcome;

/// Velocity limit (rad/s) of a joint whose URDF gives none (or 0) and the scene none either.
pub const DEFAULT_VELOCITY_LIMIT: f64 = 1.0;
/// Default acceleration limit per unit of velocity limit (1/s): a joint without an acceleration
/// limit in the scene accelerates at most at this times its velocity limit (rad/s²), i.e.
/// reaches full speed in 0.5 s. URDFs have no acceleration limits.
pub const DEFAULT_ACCELERATION_PER_VELOCITY: f64 = 2.0;

/// Tunables of the execution sequence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExecutionOptions {
    /// Factor in (0, 1] on every joint velocity limit (MoveIt's velocity scaling).
    pub velocity_scaling: f64,
    /// Factor in (0, 1] on every joint acceleration limit.
    pub acceleration_scaling: f64,
    /// Largest Euclidean joint-space distance (rad) of the timed path from the planned
    /// piecewise-linear path of each segment (it bounds the corner blends).
    pub path_tolerance_rad: f64,
    /// Speed limit (m/s) of the gripper's reference point on the Cartesian segments.
    pub cartesian_speed_m_s: f64,
    /// Time (s) the gripper takes to open or close.
    pub gripper_time_s: f64,
    /// Period (s) at which each move's trajectory is sampled for plan.json and the exports.
    pub sample_period_s: f64,
}

impl Default for ExecutionOptions {
    /// No scaling, 1 mrad path tolerance, 0.1 m/s on Cartesian segments, 0.5 s per gripper
    /// action, samples every 10 ms.
    fn default() -> Self {
        ExecutionOptions {
            velocity_scaling: 1.0,
            acceleration_scaling: 1.0,
            path_tolerance_rad: 1e-3,
            cartesian_speed_m_s: 0.1,
            gripper_time_s: 0.5,
            sample_period_s: 0.01,
        }
    }
}

impl ExecutionOptions {
    /// Checks every field.
    ///
    /// # Errors
    /// [`PlannerError::BadExecutionOption`] naming the field, its value and the accepted range.
    pub fn validate(&self) -> Result<(), PlannerError> {
        let bad = |field: &'static str, value: f64, expected: &'static str| {
            Err(PlannerError::BadExecutionOption {
                field,
                value,
                expected,
            })
        };
        for (field, v) in [
            ("velocity_scaling", self.velocity_scaling),
            ("acceleration_scaling", self.acceleration_scaling),
        ] {
            if !(v > 0.0 && v <= 1.0) {
                return bad(field, v, "a factor in (0, 1]");
            }
        }
        for (field, v) in [
            ("path_tolerance_rad", self.path_tolerance_rad),
            ("cartesian_speed_m_s", self.cartesian_speed_m_s),
            ("sample_period_s", self.sample_period_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(field, v, "a positive, finite number");
            }
        }
        if !(self.gripper_time_s.is_finite() && self.gripper_time_s >= 0.0) {
            return bad(
                "gripper_time_s",
                self.gripper_time_s,
                "a finite number of seconds ≥ 0",
            );
        }
        if self.sample_period_s > 1.0 {
            return bad(
                "sample_period_s",
                self.sample_period_s,
                "a period of at most 1 s",
            );
        }
        Ok(())
    }
}

/// Where a joint limit comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LimitSource {
    /// The URDF's `<limit velocity>`.
    Urdf,
    /// The scene's `robot.limits`.
    Scene,
    /// [`DEFAULT_VELOCITY_LIMIT`], or [`DEFAULT_ACCELERATION_PER_VELOCITY`] times the velocity
    /// limit.
    Default,
}

impl LimitSource {
    /// The name in plan.json.
    pub fn as_str(self) -> &'static str {
        match self {
            LimitSource::Urdf => "urdf",
            LimitSource::Scene => "scene",
            LimitSource::Default => "default",
        }
    }
}

/// The joint limits the plan is timed with, unscaled, and where each comes from.
#[derive(Debug, Clone, PartialEq)]
pub struct ExecutionLimits {
    /// Velocity limit per joint (rad/s), before scaling.
    pub velocity: [f64; 6],
    /// Acceleration limit per joint (rad/s²), before scaling.
    pub acceleration: [f64; 6],
    /// Source of each velocity limit.
    pub velocity_source: [LimitSource; 6],
    /// Source of each acceleration limit.
    pub acceleration_source: [LimitSource; 6],
}

impl ExecutionLimits {
    /// The limits of a robot with the URDF's `urdf` limits and the scene's `scene` override,
    /// and a warning per joint that falls back on [`DEFAULT_VELOCITY_LIMIT`]
    /// (`joint_names` name them).
    pub fn resolve(
        urdf: &JointMotionLimits,
        scene: Option<&MotionLimits>,
        joint_names: &[String; 6],
    ) -> (ExecutionLimits, Vec<String>) {
        let mut warnings = Vec::new();
        let mut velocity = [DEFAULT_VELOCITY_LIMIT; 6];
        let mut velocity_source = [LimitSource::Default; 6];
        let mut acceleration = [0.0; 6];
        let mut acceleration_source = [LimitSource::Default; 6];
        let scene_v = scene.and_then(|l| l.velocity);
        let scene_a = scene.and_then(|l| l.acceleration);
        for j in 0..6 {
            if let Some(v) = scene_v {
                velocity[j] = v[j];
                velocity_source[j] = LimitSource::Scene;
            } else if let Some(v) = urdf.velocity[j] {
                velocity[j] = v;
                velocity_source[j] = LimitSource::Urdf;
            } else {
                warnings.push(format!(
                    "joint '{}' has no velocity limit in the URDF (no <limit velocity>, or 0) nor in the scene: timed at the default {DEFAULT_VELOCITY_LIMIT} rad/s; give <limit velocity=\"..\"> in the URDF or robot.limits.velocity in the scene",
                    joint_names[j]
                ));
            }
            if let Some(a) = scene_a {
                acceleration[j] = a[j];
                acceleration_source[j] = LimitSource::Scene;
            } else {
                acceleration[j] = DEFAULT_ACCELERATION_PER_VELOCITY * velocity[j];
            }
        }
        (
            ExecutionLimits {
                velocity,
                acceleration,
                velocity_source,
                acceleration_source,
            },
            warnings,
        )
    }
}

/// Who the plan is for: the robot, its URDF, joints and tool frame, as a controller needs them
/// to run the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotIdentity {
    /// `<robot name>` of the URDF.
    pub name: String,
    /// The URDF file, as the scene resolved it.
    pub urdf: std::path::PathBuf,
    /// FNV-1a (64 bit) of the URDF text ([`handey_kinematics::fnv1a`]).
    pub urdf_fnv1a64: u64,
    /// The six actuated joints in chain order (the order of every joint vector of the plan).
    pub joint_names: [String; 6],
    /// The chain's root link.
    pub base_link: String,
    /// The link whose frame is the flange.
    pub tip_link: String,
    /// World ← base link.
    pub pose_world_base: DAffine3,
    /// Tip link ← gripper (the tool frame: the gripper's reference point, x the closing
    /// direction, z the approach direction).
    pub pose_tip_gripper: DAffine3,
    /// The analytic model the arm is driven by ([`handey_kinematics::ArmFamily::name`]).
    pub family: &'static str,
    /// A seventh joint held at a value (a Panda's joint 7): its name and value (rad).
    pub held_joint: Option<(String, f64)>,
}

impl RobotIdentity {
    /// The identity of `robot` as `scene` places it and its gripper.
    pub fn new(scene: &Scene, robot: &Robot) -> RobotIdentity {
        let chain = robot.chain();
        RobotIdentity {
            name: chain.robot_name().to_string(),
            urdf: scene.robot.urdf.clone(),
            urdf_fnv1a64: chain.urdf_hash(),
            joint_names: chain.joint_names().clone(),
            base_link: chain.link_names()[0].clone(),
            tip_link: chain.tip_link().to_string(),
            pose_world_base: scene.robot.base.to_affine(),
            pose_tip_gripper: scene.gripper.pose_flange_gripper(),
            family: robot.family().name(),
            held_joint: chain.locked_joint().map(|l| (l.joint.clone(), l.value)),
        }
    }
}

/// What one step of the execution sequence does.
#[derive(Debug, Clone)]
pub enum Action {
    /// Open the gripper to `width_m` (fingers apart, m).
    OpenGripper {
        /// Target opening, m.
        width_m: f64,
    },
    /// Close the gripper on the part.
    CloseGripper {
        /// Target opening (m): the opening the plan's holding segments were checked with.
        width_m: f64,
        /// Expected opening at contact (m): the distance between the grasped faces.
        contact_width_m: f64,
    },
    /// The part moves with the gripper from now on.
    Attach {
        /// The part's name.
        part: String,
        /// The link it is fixed to: the chain's tip link, which carries the gripper.
        link: String,
        /// Gripper ← part, fixed while attached.
        pose_gripper_part: DAffine3,
    },
    /// The part stays where it is from now on.
    Detach {
        /// The part's name.
        part: String,
        /// World ← part where it is left (its putdown pose, up to the plan's checks).
        pose_world_part: DAffine3,
    },
    /// A timed joint trajectory along one segment, from rest to rest.
    Move(Box<Move>),
}

impl Action {
    /// The name in plan.json.
    pub fn as_str(&self) -> &'static str {
        match self {
            Action::OpenGripper { .. } => "open_gripper",
            Action::CloseGripper { .. } => "close_gripper",
            Action::Attach { .. } => "attach",
            Action::Detach { .. } => "detach",
            Action::Move(_) => "move",
        }
    }
}

/// One timed segment.
#[derive(Debug, Clone)]
pub struct Move {
    /// The segment it follows.
    pub segment: SegmentName,
    /// Whether the part is in the gripper.
    pub holding_part: bool,
    /// The time parameterisation (times from the move's start).
    pub trajectory: Trajectory,
    /// The trajectory every [`ExecutionOptions::sample_period_s`] from 0, and at its end.
    pub samples: Vec<Sample>,
    /// Gripper reference point speed limit on this move (m/s), `None` on gross segments.
    pub cartesian_speed_m_s: Option<f64>,
}

/// One step: what it does, when it starts (s from the plan's start) and how long it takes.
#[derive(Debug, Clone)]
pub struct Step {
    /// Start time, s from the start of the execution.
    pub start_s: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// What it does.
    pub action: Action,
}

/// The whole pick-and-place as one ordered list of steps, each starting when the one before
/// ends.
#[derive(Debug, Clone)]
pub struct Execution {
    /// The options it was built with.
    pub options: ExecutionOptions,
    /// The joint limits (unscaled) and their sources.
    pub limits: ExecutionLimits,
    /// The steps, in order.
    pub steps: Vec<Step>,
    /// Total duration, s (the end of the last step).
    pub duration_s: f64,
    /// What the user should know (joints timed at a default limit).
    pub warnings: Vec<String>,
}

impl Execution {
    /// The move steps, in order.
    pub fn moves(&self) -> impl Iterator<Item = (&Step, &Move)> {
        self.steps.iter().filter_map(|s| match &s.action {
            Action::Move(m) => Some((s, m.as_ref())),
            _ => None,
        })
    }
}

/// The robot's side of the timing: the robot, its base pose and the tool.
struct Tool<'a> {
    robot: &'a Robot,
    pose_world_base: DAffine3,
    pose_flange_gripper: DAffine3,
}

impl Tool<'_> {
    fn pose_world_gripper(&self, q: &[f64; 6]) -> DAffine3 {
        self.pose_world_base * self.robot.fk(q) * self.pose_flange_gripper
    }
}

/// The execution sequence of `outcome`'s plan (a plan of `scene` for `robot`), or `None`
/// when it has no complete motion (no plan, no robot, or the grasp planner alone).
///
/// # Errors
/// [`PlannerError::BadExecutionOption`] for bad options; [`PlannerError::Timing`] when a
/// segment cannot be timed (bad limits, or a bug).
pub fn plan_execution(
    scene: &Scene,
    robot: &Robot,
    outcome: &PlanOutcome,
    options: &ExecutionOptions,
) -> Result<Option<Execution>, PlannerError> {
    options.validate()?;
    let Some(plan) = outcome.plan.as_ref().filter(|p| !p.segments.is_empty()) else {
        return Ok(None);
    };
    let Some(detail) = outcome.pairs.get(plan.pair) else {
        return Err(PlannerError::Internal {
            what: "the plan's feature pair is not among the pairs tried",
        });
    };
    let feature_distance = detail.pair.distance;
    let chain = robot.chain();
    let (limits, warnings) = ExecutionLimits::resolve(
        chain.motion_limits(),
        scene.robot.limits.as_ref(),
        chain.joint_names(),
    );
    let tool = Tool {
        robot,
        pose_world_base: scene.robot.base.to_affine(),
        pose_flange_gripper: scene.gripper.pose_flange_gripper(),
    };
    let joint_limits = JointLimits::new(limits.velocity.to_vec(), limits.acceleration.to_vec());
    let settings = Settings {
        velocity_scaling: options.velocity_scaling,
        acceleration_scaling: options.acceleration_scaling,
        path_tolerance: options.path_tolerance_rad,
    };
    let part = scene.part.name.clone();
    let open = scene.gripper.approach_opening(feature_distance);
    let mut seq = Sequence::default();
    seq.push(
        options.gripper_time_s,
        Action::OpenGripper { width_m: open },
    );
    for segment in &plan.segments {
        match segment.name {
            SegmentName::LiftOff => {
                // Close on the part where the approach ends (the lift-off's first configuration).
                let q = segment
                    .configurations
                    .first()
                    .ok_or(PlannerError::Internal {
                        what: "the lift-off has no configurations",
                    })?;
                seq.push(
                    options.gripper_time_s,
                    Action::CloseGripper {
                        width_m: segment.gripper_opening_m,
                        contact_width_m: feature_distance,
                    },
                );
                let pose_gripper_part =
                    tool.pose_world_gripper(q).inverse() * scene.part.pickup.to_affine();
                seq.push(
                    0.0,
                    Action::Attach {
                        part: part.clone(),
                        link: chain.tip_link().to_string(),
                        pose_gripper_part,
                    },
                );
            }
            SegmentName::Departure => {
                seq.push(
                    0.0,
                    Action::Detach {
                        part: part.clone(),
                        pose_world_part: scene.part.putdown.to_affine(),
                    },
                );
                seq.push(
                    options.gripper_time_s,
                    Action::OpenGripper {
                        width_m: segment.gripper_opening_m,
                    },
                );
            }
            _ => {}
        }
        let m = time_segment(segment, &tool, &joint_limits, &settings, options)?;
        seq.push(m.trajectory.duration(), Action::Move(Box::new(m)));
    }
    Ok(Some(Execution {
        options: *options,
        limits,
        duration_s: seq.time,
        steps: seq.steps,
        warnings,
    }))
}

/// Steps laid end to end.
#[derive(Default)]
struct Sequence {
    steps: Vec<Step>,
    time: f64,
}

impl Sequence {
    fn push(&mut self, duration_s: f64, action: Action) {
        self.steps.push(Step {
            start_s: self.time,
            duration_s,
            action,
        });
        self.time += duration_s;
    }
}

/// The time parameterisation of one segment, sampled.
fn time_segment(
    segment: &Segment,
    tool: &Tool<'_>,
    limits: &JointLimits,
    settings: &Settings,
    options: &ExecutionOptions,
) -> Result<Move, PlannerError> {
    let err = |source: TrajectoryError| PlannerError::Timing {
        segment: segment.name.as_str(),
        source,
    };
    let cartesian = segment.kind == SegmentKind::Cartesian;
    let speed_limit = cartesian.then(|| {
        let positions = segment
            .configurations
            .iter()
            .map(|q| tool.pose_world_gripper(q).translation.to_array())
            .collect();
        CartesianSpeedLimit::uniform(positions, options.cartesian_speed_m_s)
    });
    let trajectory = parameterize(
        &segment.configurations,
        limits,
        settings,
        speed_limit.as_ref(),
    )
    .map_err(err)?;
    let samples = trajectory.samples(options.sample_period_s).map_err(err)?;
    Ok(Move {
        segment: segment.name,
        holding_part: segment.holding_part,
        trajectory,
        samples,
        cartesian_speed_m_s: cartesian.then_some(options.cartesian_speed_m_s),
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn names() -> [String; 6] {
        std::array::from_fn(|j| format!("j{}", j + 1))
    }

    #[test]
    fn limits_come_from_the_scene_then_the_urdf_then_the_default() {
        let urdf = JointMotionLimits {
            velocity: [Some(1.0), Some(2.0), None, Some(3.0), Some(4.0), Some(5.0)],
            effort: [None; 6],
        };
        let (l, w) = ExecutionLimits::resolve(&urdf, None, &names());
        assert_eq!(
            l.velocity,
            [1.0, 2.0, DEFAULT_VELOCITY_LIMIT, 3.0, 4.0, 5.0]
        );
        assert_eq!(l.velocity_source[2], LimitSource::Default);
        assert_eq!(l.velocity_source[0], LimitSource::Urdf);
        assert_eq!(
            l.acceleration,
            l.velocity.map(|v| v * DEFAULT_ACCELERATION_PER_VELOCITY)
        );
        assert_eq!(w.len(), 1);
        assert!(w[0].contains("'j3'") && w[0].contains("robot.limits.velocity"));
        let scene = MotionLimits {
            velocity: Some([0.5; 6]),
            acceleration: Some([3.0; 6]),
        };
        let (l, w) = ExecutionLimits::resolve(&urdf, Some(&scene), &names());
        assert!(w.is_empty());
        assert_eq!((l.velocity, l.acceleration), ([0.5; 6], [3.0; 6]));
        assert_eq!(l.acceleration_source, [LimitSource::Scene; 6]);
        // Velocities from the scene, accelerations by default from them.
        let scene = MotionLimits {
            velocity: Some([0.5; 6]),
            acceleration: None,
        };
        let (l, _) = ExecutionLimits::resolve(&urdf, Some(&scene), &names());
        assert_eq!(l.acceleration, [0.5 * DEFAULT_ACCELERATION_PER_VELOCITY; 6]);
    }

    #[test]
    fn options_are_checked() {
        assert!(ExecutionOptions::default().validate().is_ok());
        let cases = [
            ExecutionOptions {
                velocity_scaling: 0.0,
                ..ExecutionOptions::default()
            },
            ExecutionOptions {
                acceleration_scaling: 1.5,
                ..ExecutionOptions::default()
            },
            ExecutionOptions {
                path_tolerance_rad: f64::NAN,
                ..ExecutionOptions::default()
            },
            ExecutionOptions {
                cartesian_speed_m_s: -0.1,
                ..ExecutionOptions::default()
            },
            ExecutionOptions {
                gripper_time_s: -1.0,
                ..ExecutionOptions::default()
            },
            ExecutionOptions {
                sample_period_s: 2.0,
                ..ExecutionOptions::default()
            },
        ];
        for c in cases {
            let e = c.validate().unwrap_err();
            assert!(matches!(e, PlannerError::BadExecutionOption { .. }), "{e}");
            assert!(e.is_bad_input());
        }
    }
}
