//! The HANDEY grasp planner: searches the (x, y, θ) C-spaces at pickup and putdown for an
//! approach point, a grasp point and a departure point connected through free space, and
//! verifies every plan exactly before returning it.
//!
//! - [`Planner`]: one scene, optionally with the robot ([`ArmInputs`]: the arm, its
//!   orientation-range table, arm collisions). [`Planner::plan`] returns a [`PlanOutcome`] at
//!   full precision: the [`Planned`] grasp (its [`Candidate`], [`Verification`] and, with a
//!   robot, the complete pick-and-place motion as seven [`Segment`]s, [`SegmentName::ALL`]),
//!   every pair tried ([`PairDetail`], with the [`Stage`] it reached and why it failed), and
//!   the grasps whose motion failed ([`GraspMotionFailure`]).
//! - With a robot, the complete motion is also timed: [`Planned::execution`] is the
//!   [`Execution`], the whole pick-and-place as ordered [`Step`]s (moves along the segments,
//!   timed under joint velocity and acceleration limits by handey-trajectory, and the gripper
//!   and attach/detach [`Action`]s between them; [`ExecutionOptions`], [`ExecutionLimits`],
//!   [`plan_execution`]); [`PlanOutcome::robot`] names the robot ([`RobotIdentity`]).
//! - [`PlanReport::new`] builds `plan.json`'s content from an outcome ([`report`]: the only
//!   serialised types, rounded); [`to_json`] formats it.
//! - [`Planner::cspace_dump`]: every stage of one pair's C-space, for inspection.
//!
//! The planner does no file IO: scenes, robots and tables come in loaded.
//!
//! ```
//! use handey_planner::{PlanOptions, PlanReport, Planner};
//! use handey_scene::Scene;
//!
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/scenes/fig6-sample.ron");
//! let scene = Scene::load(path)?;
//! // Gripper only (no robot): the C-space search and the exact gripper check.
//! let outcome = Planner::new(&scene, None, PlanOptions::default()).plan()?;
//! let plan = outcome.plan.as_ref().expect("fig6 has a plan");
//! assert!(plan.verification.passed);
//! let report = PlanReport::new(&scene, &outcome);
//! assert!(report.feasible && report.verification.unwrap().passed);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#[doc(hidden)]
pub mod baseline;
mod constraints;
mod cspace;
mod diagnose;
mod error;
mod exact;
mod execution;
mod kinematic;
mod motion;
mod plan;
pub mod regrasp;
pub mod report;
mod search;
mod verify;

pub use cspace::{slice_centre, slice_of, slice_range};
pub use error::PlannerError;
pub use execution::{
    Action, DEFAULT_ACCELERATION_PER_VELOCITY, DEFAULT_VELOCITY_LIMIT, Execution, ExecutionLimits,
    ExecutionOptions, LimitSource, Move, RobotIdentity, Step, plan_execution,
};
pub use kinematic::KinematicStats;
pub use motion::{MotionFailure, MotionOptions, Segment, SegmentCheck, SegmentKind, SegmentName};
pub use plan::{
    ArmInputs, CspaceDump, DumpItem, GraspMotionFailure, PairDetail, PlanOptions, PlanOutcome,
    Planned, Planner, WindowConstraints, tool_spec,
};
pub use report::{PlanReport, to_json};
pub use search::{Candidate, Config, GraspOrder, SearchOptions, Stage};
pub use verify::{ArmModel, CandidateMargins, PathCheck, Verification, VerifyOptions};

/// The planner's internals that tests and benchmarks measure against references (the
/// kinematic and arm constraints of one pair); not part of the stable API.
#[doc(hidden)]
pub mod testing {
    pub use crate::constraints::RobotConstraints;
    pub use crate::cspace::{BranchConstraint, GraspPlaneConstraints};
    pub use crate::verify::Verifier;
}
