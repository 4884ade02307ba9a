//! Joint-space gross motions for a 6-DOF arm: an exact collision model of the links, the
//! attached gripper and a held part among fixed obstacles, and a seeded RRT-Connect planner
//! with path shortening.
//!
//! - [`CollisionModel`]: the robot (links 1–6 of a [`handey_kinematics::Robot`] at a world
//!   base pose), optionally the gripper's four boxes ([`CollisionModel::with_gripper`]) and a
//!   held part ([`CollisionModel::with_held_part`]), tested exactly (parry3d-f64) against
//!   the solids of a [`handey_world::World`] with the world crate's one exact overlap test; [`CollisionModel::collision`] at a configuration,
//!   [`CollisionModel::motion_collision`] along a straight joint-space motion at a stated
//!   [`Resolution`] (max joint step and a rigorous bound on every point's displacement), and
//!   [`CollisionModel::motion_certified`]: free at *every* configuration of the motion, by
//!   bisection with clearance bounds (cheap bounding spheres and boxes per body, parry's exact
//!   distance only for the closest pairs), the planner's default check ([`MotionCheck`]).
//! - [`plan`]: RRT-Connect between a start and a goal ([`PlannerSettings`]: seed, iteration
//!   bound, step, shortcut attempts, motion check), returning a [`JointPath`] (configurations with the
//!   time-free parameter s ∈ [0, 1] by cumulative joint distance). Deterministic: the same
//!   seed and inputs give the same path. Bad endpoints give a [`GrossError`] naming the start
//!   or goal and why ([`Endpoint`], [`Body`]).
//!
//! ```
//! use glam::{DAffine3, DVec3};
//! use handey_world::{Placement, Solid, World};
//! use handey_gross::{CollisionModel, GrossError, PlannerSettings, Resolution, plan};
//! use handey_kinematics::Robot;
//! use handey_scene::Gripper;
//! use parry3d_f64::shape::SharedShape;
//!
//! let fixtures = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures");
//! let robot = Robot::from_urdf_file(format!("{fixtures}/robots/puma560.urdf"))?;
//! let gripper = Gripper::load(format!("{fixtures}/grippers/parallel-jaw.ron").as_ref())?;
//! // The fixtures' PUMA stands 0.6718 m below the world origin; the table top is at z = -0.4.
//! let pose_world_base = DAffine3::from_translation(DVec3::new(0.0, 0.0, -0.6718));
//! let boxed = |name: &str, centre: [f64; 3], half: [f64; 3]| {
//!     Solid::from_shape(
//!         name,
//!         SharedShape::cuboid(half[0], half[1], half[2]),
//!         DAffine3::from_translation(DVec3::from_array(centre)),
//!     )
//! };
//! let world = World::from_solids(Placement::Pickup, vec![
//!     boxed("table", [0.55, 0.0, -0.425], [0.35, 0.45, 0.025])?,
//!     boxed("wall", [0.55, 0.0, -0.25], [0.2, 0.02, 0.15])?,
//! ]);
//! let model = CollisionModel::new(&robot, pose_world_base, &world)?
//!     .with_gripper(&gripper, 0.03)?;
//! // Hand down over the table, on either side of the wall (flange at y = -0.3 and y = 0.3).
//! let start = [-0.2802, 0.4793, -3.1436, 0.0, -0.4773, 0.0];
//! let goal = [0.8007, 0.4793, -3.1436, 0.0, -0.4773, 0.0];
//! assert!(!model.motion_free(&start, &goal, &Resolution::default()));
//! let path = plan(&model, &start, &goal, &PlannerSettings::default())?;
//! assert_eq!((path.start(), path.goal()), (start, goal));
//! assert_eq!((path.s()[0], path.s()[path.s().len() - 1]), (0.0, 1.0));
//! for w in path.configurations().windows(2) {
//!     // Certified free, so free at any sampling resolution.
//!     assert!(model.motion_certified(&w[0], &w[1]));
//!     assert!(model.motion_free(&w[0], &w[1], &Resolution::default()));
//! }
//! // The hand lowered into the table: a clear error about the start.
//! let low = [-0.2802, 0.2293, -3.1436, 0.0, -0.4773, 0.0];
//! let e = plan(&model, &low, &goal, &PlannerSettings::default()).unwrap_err();
//! assert!(matches!(e, GrossError::InCollision { .. }));
//! assert!(e.to_string().starts_with("bad input: start configuration in collision"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod error;
mod model;
mod path;
mod rng;
mod rrt;

pub use error::{Endpoint, GrossError, Result};
pub use model::{
    Body, CLEARANCE_FLOOR_M, CLEARANCE_MARGIN_M, CollisionModel, Contact, MAX_PROBES, Resolution,
    SELF_CHECK_LINKS,
};
pub use path::{JointPath, joint_distance};
pub use rrt::{MotionCheck, PlannerSettings, plan};
