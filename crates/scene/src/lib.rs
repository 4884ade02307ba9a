//! The pick-and-place problem for handey: polyhedra, poses, gripper, robot and resolution,
//! loaded from RON and validated, plus the part's grasp features.
//!
//! A reader meets first:
//! - [`Scene`] ([`Scene::load`]): the part ([`Part`]) with its pickup and putdown [`Pose`]s,
//!   the obstacles and table ([`SceneObject`]), the [`Robot`], the [`Gripper`], the
//!   [`Resolution`] and the candidate [`FeaturePair`]s; every error is a [`SceneError`] naming
//!   file, object and field. This crate never panics on input and does no planning.
//! - [`Polyhedron`]: a validated closed polygonal solid, convex or not, with conversions to
//!   parry3d-f64 ([`Polyhedron::to_trimesh`]): planar [`Face`]s (holes allowed, each with its
//!   [`FacePlane`]) over one or more closed [`Shell`]s whose union is the solid.
//! - [`intake_mesh`]: mesh files as CAD tools and scanners export them ([`MeshIntake`]: units,
//!   flatness) made a [`Polyhedron`], with an [`IntakeReport`] of warnings and step times;
//!   [`Scene::load_with`] reports progress ([`LoadOptions`]) and [`Scene::load_stats`] the time
//!   of every load step.
//! - [`Gripper`]: the paper's four boxes ([`GripperPart`], [`Gripper::part_box`]).
//! - [`FeaturePair`] and [`GraspFrame`]: grasp features, the grasp frame's axes and
//!   [`pose_grasp_gripper`] (conventions below).
//!
//! Poses are world ← object, translation in metres, rotation as `Quat(x, y, z, w)` or
//! `Rpy(roll, pitch, yaw)` (radians, `R = Rz(yaw)·Ry(pitch)·Rx(roll)`).
//!
//! # Grasp frames
//!
//! A [`FeaturePair`] is two faces `face_a < face_b` whose outward normals are opposite within
//! [`NORMAL_TOLERANCE_RAD`] ([`MAX_PARALLEL_TOLERANCE_RAD`] when a face is near-planar), that
//! face away from each other (the part lies between them, `distance > 0`, measured along
//! `face_a`'s normal between the two faces' outermost vertices, where closed fingers touch), and
//! whose projections along the normal overlap by at least [`MIN_OVERLAP_AREA`] (holes excluded). For a gripper, a pair fits when `distance + 2 · clearance ≤
//! max_opening` ([`Gripper::fits`]).
//!
//! A face may also be paired with an edge or a vertex ([`Feature`]; the paper: "at least one of
//! the features should be an object face"): for a face in no face-face pair whose area is at
//! least that of the finger pad's inscribed circle, the part's extreme set along the face's
//! reversed normal (vertices within `1e-9 ×` the diameter of the smallest `n · p`) when it is
//! one vertex, or collinear vertices joined by mesh edges (an edge perpendicular to `n`). The
//! `+x` finger's pad lies on the face, the `-x` finger's touches the edge or vertex, the gripper
//! closes along the face's normal; `distance` runs from the face's support plane to the
//! feature, `face_b == face_a`, `rings_b` is the projected segment or point and `overlap` its
//! part inside the face.
//!
//! Its [`GraspFrame`] (object ← grasp):
//! - `n` (grasp z) is the outward unit normal of `face_a`;
//! - `u` (grasp x) is the object-frame axis (x, y, z, in that order of preference on ties within
//!   `1e-9`) most perpendicular to `n` (smallest `|n · e|`), projected onto the plane and
//!   normalised;
//! - `v` (grasp y) `= n × u`;
//! - the origin is the part's centre of mass projected onto the mid-plane between the faces'
//!   support planes,
//!   so the projected centre of mass is `p_grasp = (0, 0)`.
//!
//! A grasp-plane configuration `(x, y, θ)` puts the gripper's reference point at `x·u + y·v`,
//! its x axis along `n` (finger `+x` on `face_a`'s side, outside the part) and its `-z` axis
//! (towards the flange) along `cos θ·u + sin θ·v` ([`pose_grasp_gripper`]).
//!
//! # Stability (the paper's constraint 2)
//!
//! Pairs are ranked best first by overlap area (larger resists twisting better; compared in
//! units of `1e-12 m²`; 0 for face-edge and face-vertex pairs, which therefore follow every
//! face-face pair), then by the distance from the projected centre of mass to the overlap
//! region (smaller means less gravity torque about the grasp axis; `1e-9 m` units), then by
//! kind (face-face, face-edge, face-vertex), then by face indices and the second feature. Within a pair, [`FeaturePair::stability`] of a grasp point is minus its
//! distance to the projected centre of mass: 0 is best, more negative is worse.
//!
//! # Example
//!
//! ```
//! use handey_scene::{Gripper, Polyhedron, enumerate_feature_pairs};
//! use std::path::Path;
//!
//! let gripper = Gripper::from_str_at(
//!     "Gripper(finger: (thickness: 0.008, width: 0.02, length: 0.04),
//!              body: (0.10, 0.04, 0.05), flange: (0.06, 0.06, 0.015),
//!              max_opening: 0.085, clearance: 0.008)",
//!     Path::new("inline"),
//! )?;
//! // A 3 × 4 × 10 cm block: the 10 cm pair does not fit the 8.5 cm opening.
//! let block = Polyhedron::cuboid([0.03, 0.04, 0.10], Path::new("inline"), "block")?;
//! let pairs = enumerate_feature_pairs(&block, &gripper);
//! assert_eq!(pairs.len(), 2);
//! assert!((pairs[0].overlap_area - 0.04 * 0.10).abs() < 1e-12);
//! # Ok::<(), handey_scene::SceneError>(())
//! ```

mod error;
mod features;
mod geom2;
mod gripper;
mod intake;
mod mesh;
mod polyhedron;
mod pose;
mod read;
mod scene;

pub use error::{SceneError, bounded_number};
pub use features::{
    Feature, FeaturePair, GraspFrame, MAX_PARALLEL_TOLERANCE_RAD, MIN_OVERLAP_AREA,
    NORMAL_TOLERANCE_RAD, enumerate_feature_pairs, opposite_face_pairs, pose_grasp_gripper,
};
pub use gripper::{Finger, Gripper, GripperPart, MIN_GRIPPER_SIZE, PartBox};
pub use intake::{
    DEFAULT_FLATNESS, IntakeReport, LENGTH_TOLERANCE_REL, MAX_FACET_TILT_RAD, MAX_MESH_TRIANGLES,
    MeshIntake, Progress, StepTime, intake_mesh,
};
pub use polyhedron::{Face, FacePlane, MAX_FACE_VERTICES, MAX_FACES, Polyhedron, Shell};
pub use pose::{MAX_COORDINATE, Pose, Rotation, quat_from_rpy, rpy_from_quat};
pub use read::{MAX_GRIPPER_FILE_BYTES, MAX_MESH_FILE_BYTES, MAX_SCENE_FILE_BYTES, read_capped};
pub use scene::{
    GripperSource, LoadOptions, LoadStats, MAX_CELL, MAX_OBSTACLES, MAX_SCENE_TRIANGLES,
    MAX_THETA_SLICES, MIN_CELL, MeshFile, MeshSettings, MotionLimits, Part, Resolution, Robot,
    Role, Scene, SceneObject, Shape, Units,
};
