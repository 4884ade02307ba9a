//! URDF kinematic chains, analytic inverse kinematics over all branches, and the offline
//! orientation-range tables of the HANDEY grasp planner.
//!
//! - [`Chain`]: a serial chain of six revolute joints loaded from a URDF (urdf-rs): joint
//!   limits ([`JointLimits`]), forward kinematics of every link ([`Chain::link_poses`]) and
//!   the links' collision shapes as parry3d-f64 shapes ([`LinkShape`]).
//! - [`Robot`]: a chain plus its OPW parameters ([`OpwParameters`], a `.opw.ron` fixture beside
//!   the URDF), verified against rs-opw-kinematics' forward kinematics of the same parameters
//!   and the URDF's; one closed-form IK over the eight [`Branch`]es ([`Robot::ik`],
//!   [`Robot::ik_near`], [`Robot::ik_tool`]), its joints 1–3 part per [`ArmBranch`]
//!   ([`Robot::arm_ik`]) and its branch mask ([`Robot::feasible_branches`]) used by everything.
//! - [`GraspPlaneReach`]: the interval IK (outward-rounded [`Interval`] arithmetic over the
//!   same closed form): for a whole patch of a grasp plane (a rectangle of reference points ×
//!   a θ interval), the branches that reach every pose, those that reach none, and the rest
//!   unsure ([`BranchReach`]), for an OPW arm through its wrist centre, a Universal Robots
//!   arm through its wrist point, a Panda through its frame 6 ([`Robot::has_interval_ik`]);
//!   [`Robot::arm_ik_square`] bounds joints 1–3 over a patch of wrist centres (the arm
//!   constraint).
//! - [`Table`]: the paper's pre-computed orientation-range tables, three-valued and
//!   conservative over whole cells of the arm's reach ([`TableRegion`], derived from the
//!   robot): per (r, z) cell, normal and θ bin, which branches surely reach, which never;
//!   built in parallel ([`Table::build`], driven by `handey tables`), stored atomically and
//!   refused when built for another robot, gripper, region or settings ([`Table::load`]),
//!   queried per grasp-plane patch ([`Table::reach`]), unsure where it cannot tell.
//!
//! The public API uses glam 0.33 (as parry3d-f64 does); rs-opw-kinematics 3 uses glam 0.32, so
//! poses cross that boundary inside [`Robot`] as plain arrays (translation, quaternion).
//!
//! Frames: `pose_a_b` maps b-frame coordinates to a-frame (a ← b). The flange is the URDF's
//! last link (z out of the flange); the tool transform is flange ← gripper.
//!
//! ```
//! use handey_kinematics::Robot;
//! let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/robots/puma560.urdf");
//! let robot = Robot::from_urdf_file(urdf)?;
//! let q = [0.1, 0.5, -0.4, 0.3, 0.6, -0.2];
//! let pose_base_flange = robot.fk(&q);
//! let solutions = robot.ik(&pose_base_flange);
//! assert!(solutions.iter().any(|s| s.branch == robot.branch_of(&q)));
//! for s in &solutions {
//!     let (dp, da) = handey_kinematics::pose_difference(&robot.fk(&s.q), &pose_base_flange);
//!     assert!(dp < 1e-9 && da < 1e-9);
//! }
//! # Ok::<(), handey_kinematics::KinematicsError>(())
//! ```

mod chain;
mod error;
mod explain;
mod interval;
mod joint_lines;
mod mesh;
mod opw;
mod opw_derive;
mod packages;
mod panda;
mod panda_reach;
mod reach;
mod read;
mod robot;
mod sphere;
mod table;
mod tree;
mod ur;
mod ur_reach;

pub use chain::{
    Chain, JointLimits, JointLock, JointMotionLimits, LinkShape, LockedJoint, ShapeGeometry,
    UrdfOptions, fnv1a,
};
pub use error::{KinematicsError, Result};
pub use explain::IkCause;
pub use interval::{Interval, Tri};
pub use joint_lines::ARM_MODEL_TOLERANCE;
pub use mesh::MeshHull;
pub use opw_derive::{OPW_STRUCTURE_TOLERANCE, OpwDerivation, derive_opw};
pub use packages::{MAX_CRAWL_DEPTH, PackagePath};
pub use panda::{
    PandaArm, PandaBranch, PandaElbow, PandaFrameMap, PandaLimits, PandaParameters, PandaShoulder,
    PandaSolution, PandaWrist,
};
pub use reach::{ArmBox, BranchReach, GraspPatch, GraspPlaneReach, LIMIT_MARGIN};
pub use read::{
    MAX_OPW_FILE_BYTES, MAX_ROBOT_MESH_FILE_BYTES, MAX_TABLE_FILE_BYTES, MAX_URDF_FILE_BYTES,
};
pub use robot::{
    ArmBranch, ArmFamily, ArmSolutions, Branch, Elbow, IkSolution, OPW_MATCH_TOLERANCE,
    OpwParameters, OpwSource, Robot, RobotSpec, Shoulder, Wrist, pose_difference,
};
pub use sphere::{
    NormalIndex, covering_estimate, fibonacci_normals, nearest_brute, reference_axis,
};
pub use table::{
    MAX_TABLE_BUILD_BYTES, TABLE_FORMAT_VERSION, Table, TableHeader, TableRegion, TableSettings,
    ToolSpec, default_table_path, rebuild_command,
};
pub use tree::IgnoredBranch;
pub use ur::{UrArm, UrBranch, UrElbow, UrFrameMap, UrParameters, UrShoulder, UrSolution, UrWrist};
