//! Arm collisions in the grasp plane (the paper's "Considering the rest of the robot",
//! Figure 14): the legal regions of the first three joints, and their wrist circles
//! intersected with the wrist plane as forbidden reference points per θ slice.
//!
//! - [`JointRegions`]: a lazily filled grid over (joint 1, joint 2) within the joint limits,
//!   each cell holding the legal joint-3 intervals for which links 1–4 (everything moved by
//!   joints 1–3, up to the wrist centre) clear the obstacles; conservative over each joint box.
//!   The representation a gross-motion planner searches.
//! - [`ArmSpace`]: the joint regions of one placement (a [`handey_world::World`]) plus the mapping of a
//!   grasp frame's wrist plane into them: [`ArmSpace::wrist_plane`] gives a [`WristPlane`]
//!   (legal wrist positions per [`ArmBranch`]), [`ArmSpace::arm_constraint`] an
//!   [`ArmConstraint`] (forbidden reference points per θ slice and branch, to add to the C-space
//!   obstacles); [`ArmSpace::lazy_wrist_plane`] gives a [`LazyWristPlane`], the same
//!   constraint evaluated on demand per θ slice, branch and mask of reference cells.
//! - The obstacles are the solids of a [`handey_world::World`] (one placement of the task:
//!   convex hulls and oriented closed meshes).
//!
//! ```
//! use handey_armspace::{ArmResolution, ArmSpace, gripper_wrist_offset, uniform_theta_slices};
//! use handey_world::{Placement, Solid, World};
//! use handey_kinematics::{Branch, Robot};
//! use handey_scanline::Frame;
//! use glam::{DAffine3, DMat3, DVec3};
//! use parry3d_f64::shape::SharedShape;
//! let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/robots/puma560.urdf");
//! let robot = Robot::from_urdf_file(urdf)?;
//! let table = Solid::from_shape("table", SharedShape::cuboid(0.4, 0.5, 0.02),
//!                               DAffine3::from_translation(DVec3::new(0.55, 0.0, 0.18)))?;
//! let world = World::from_solids(Placement::Pickup, vec![table]);
//! let mut space = ArmSpace::new(&robot, DAffine3::IDENTITY, &world, ArmResolution::default())?;
//! // A vertical grasp plane 0.5 m in front of the robot, 0.35 m above the floor (world = base),
//! // n along +y, u along +x, v up.
//! let pose_world_grasp = DAffine3::from_mat3_translation(
//!     DMat3::from_cols(DVec3::X, DVec3::Z, -DVec3::Y), DVec3::new(0.5, 0.0, 0.35));
//! let frame = Frame::new([-0.05, -0.05], 0.005, 20, 20)?;
//! let wrist = DVec3::new(0.0, 0.0, -0.14); // centred tool, wrist 14 cm behind the reference point
//! let c = space.arm_constraint(&pose_world_grasp, &frame, wrist, &uniform_theta_slices(8))?;
//! assert_eq!(c.num_slices(), 8);
//! // Gripper pointing down (wrist above, θ = 90°): the front-up arm reaches every placement.
//! let down = c.forbidden(2, Branch::from_index(0).unwrap()).unwrap();
//! assert!(down.is_empty());
//! // The same answer on demand, for the reference cells of a mask only.
//! let mut lazy = space.lazy_wrist_plane(&pose_world_grasp, &frame, wrist)?;
//! let mask = handey_scanline::Region::rect(20, 20, 0, 0, 10, 20);
//! let front_up = Branch::from_index(0).unwrap();
//! let lazy_down = lazy.forbidden(&mut space, c.theta_slices[2], front_up, &mask)?;
//! assert_eq!(lazy_down, down.intersection(&mask));
//! # let _ = gripper_wrist_offset;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod arm;
mod error;
mod joint_regions;
mod obstacle;
mod wrist;

pub use error::{ArmspaceError, Result};
pub use handey_kinematics::ArmBranch;
pub use joint_regions::{
    JointRegions, JointResolution, JointStats, MAX_JOINT_GRID_CELLS, MAX_JOINT3_CELLS, halve_box,
};
pub use wrist::{
    ArmConstraint, ArmResolution, ArmSpace, ArmStats, LazyWristPlane, WristPlane,
    gripper_wrist_offset, uniform_theta_slices,
};
