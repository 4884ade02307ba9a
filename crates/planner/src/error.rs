//! The planner's error type.

/// Everything that can stop the planner (a plan that does not exist is not an error: it is an
/// outcome without a plan). Errors keep their causes as sources; bad input
/// ([`PlannerError::is_bad_input`]) is told apart from a broken invariant
/// ([`PlannerError::Internal`]).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlannerError {
    /// Projection into the grasp plane failed.
    #[error("projecting into the grasp plane of feature pair (faces {face_a}, {face_b})")]
    Projection {
        /// First face.
        face_a: usize,
        /// Second face.
        face_b: usize,
        /// What went wrong.
        #[source]
        source: handey_projection::ProjectionError,
    },
    /// A footprint or region could not be rasterised.
    #[error("rasterising the {what}")]
    Raster {
        /// What was rasterised.
        what: &'static str,
        /// What went wrong.
        #[source]
        source: handey_scanline::ScanlineError,
    },
    /// The arm-collision constraint (joint regions, wrist plane) failed.
    #[error("the arm constraint ({what})")]
    Armspace {
        /// Which step.
        what: &'static str,
        /// What went wrong.
        #[source]
        source: handey_armspace::ArmspaceError,
    },
    /// The kinematic constraint could not be set up for this arm.
    #[error("the kinematic constraint")]
    Kinematics {
        /// What went wrong.
        #[source]
        source: Box<handey_kinematics::KinematicsError>,
    },
    /// The gross-motion model could not be built.
    #[error("the gross-motion model")]
    Gross(#[source] handey_gross::GrossError),
    /// A scene solid could not be turned into a collision shape.
    #[error(transparent)]
    World(#[from] handey_world::WorldError),
    /// The scene names grasp features that are not a valid feature pair.
    #[error(
        "the scene's features ({face_a}, {face_b}) are not a graspable face pair of part '{part}': {reason}; remove `features` for automatic choice or name two opposite faces that fit the gripper"
    )]
    BadFeatures {
        /// The part.
        part: String,
        /// First face.
        face_a: usize,
        /// Second face.
        face_b: usize,
        /// Why not.
        reason: String,
    },
    /// The part, where it rests at pickup or putdown, overlaps a scene object's interior.
    #[error(
        "bad input: at {phase} the part '{part}' overlaps the obstacle '{obstacle}' ({how}); move the part's {phase} pose or the obstacle so that they at most touch"
    )]
    PartOverlapsObstacle {
        /// Pickup or putdown.
        phase: handey_world::Placement,
        /// The part's name.
        part: String,
        /// The scene object's name.
        obstacle: String,
        /// How far: the penetration depth, or one inside the other.
        how: String,
    },
    /// The scene's start or final robot configuration cannot be used.
    #[error(
        "bad input: the robot's {which} configuration: {problem}; give `{which}` in the scene's robot section as six joint angles (radians) within the limits and free of collision"
    )]
    BadConfiguration {
        /// `start` or `final`.
        which: &'static str,
        /// What is wrong with it.
        problem: String,
    },
    /// An option of the execution sequence (time parameterisation, gripper) is out of range.
    #[error("bad input: execution option `{field}` = {value}: give {expected}")]
    BadExecutionOption {
        /// The field of `ExecutionOptions`.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The accepted range, in words.
        expected: &'static str,
    },
    /// A segment of the complete motion could not be timed.
    #[error("timing segment `{segment}`")]
    Timing {
        /// The segment's name.
        segment: &'static str,
        /// What went wrong.
        #[source]
        source: handey_trajectory::TrajectoryError,
    },
    /// A broken internal invariant (a bug: please report it).
    #[error("internal error: {what}")]
    Internal {
        /// The invariant.
        what: &'static str,
    },
}

impl PlannerError {
    /// Whether the error is caused by the input (scene, robot, gripper, resolution) rather
    /// than by a broken invariant of the planner: the CLI exits 2 for bad input, 3 for an
    /// internal error.
    pub fn is_bad_input(&self) -> bool {
        match self {
            PlannerError::Internal { .. } => false,
            PlannerError::Timing { source, .. } => {
                !matches!(source, handey_trajectory::TrajectoryError::Numerical { .. })
            }
            _ => true,
        }
    }
}
