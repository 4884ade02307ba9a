//! [`ArmspaceError`]: everything that can go wrong in this crate.

/// Errors of the arm-space computations. Each variant names the offending input.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ArmspaceError {
    /// The wrist-circle construction needs an arm with a spherical wrist (OPW).
    #[error(
        "the joint 1-3 wrist-circle regions need an arm with a spherical wrist (OPW); {robot} is a {family} arm: check its arm collisions by exact link tests at the configurations visited (the planner does this)"
    )]
    NeedsOpw {
        /// The robot's name.
        robot: String,
        /// Its family.
        family: &'static str,
    },
    /// A joint-space resolution is not a finite positive angle.
    #[error(
        "joint resolution {field} = {value} rad is invalid: give a finite angle in (0, 0.5] rad (e.g. 2° = 0.0349)"
    )]
    InvalidResolution {
        /// Which resolution (`q12`, `q3`, `wrist_cell`).
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// The joint limits over the joint resolution make a grid too large to hold.
    #[error(
        "the joint grid of {} x {} x {} cells (joint ranges {:.3e}, {:.3e}, {:.3e} rad at {q12:.3e} rad for joints 1-2, {q3:.3e} rad for joint 3) is too large (at most {} cells for joints 1-2 together, {} for joint 3): use a coarser joint resolution, or check the URDF's joint limits",
        counts[0], counts[1], counts[2], spans[0], spans[1], spans[2],
        crate::MAX_JOINT_GRID_CELLS, crate::MAX_JOINT3_CELLS
    )]
    JointGridTooLarge {
        /// Cells along joints 1, 2, 3 (saturated at `usize::MAX`).
        counts: [usize; 3],
        /// The joint ranges, radians.
        spans: [f64; 3],
        /// The joint 1-2 resolution, radians.
        q12: f64,
        /// The joint 3 resolution, radians.
        q3: f64,
    },
    /// A pose or vector input is not finite.
    #[error("{what} is not finite ({value}); check the scene poses and the gripper dimensions")]
    NonFinite {
        /// What was given.
        what: &'static str,
        /// Debug text of the value.
        value: String,
    },
    /// An obstacle's shape cannot be used.
    #[error("obstacle '{name}': {problem}")]
    InvalidObstacle {
        /// The obstacle's name.
        name: String,
        /// What is wrong and what to do.
        problem: String,
    },
    /// A θ slice is not an increasing finite range.
    #[error(
        "θ slice {index} = ({theta0}, {theta1}) is invalid: give finite radians with theta0 <= theta1"
    )]
    InvalidThetaSlice {
        /// Slice index.
        index: usize,
        /// Start angle, radians.
        theta0: f64,
        /// End angle, radians.
        theta1: f64,
    },
    /// The wrist plane (the grasp-plane frame grown by the wrist reach) has too many cells to
    /// evaluate whole ([`ArmSpace::wrist_plane`](crate::ArmSpace::wrist_plane),
    /// [`ArmSpace::arm_constraint`](crate::ArmSpace::arm_constraint)).
    #[error(
        "the wrist plane of {width} x {height} cells of {cell} m is too large to evaluate whole (at most about 4000 x 4000): use a smaller window, a coarser cell, or the lazy wrist plane (ArmSpace::lazy_wrist_plane, which the planner uses)"
    )]
    WristPlaneTooLarge {
        /// Extended frame width, cells.
        width: u32,
        /// Extended frame height, cells.
        height: u32,
        /// Cell size, metres.
        cell: f64,
    },
    /// The wrist cells of a grasp frame (all refinement levels) would need more memo than the
    /// limit, even evaluated lazily.
    #[error(
        "the wrist plane of {width} x {height} cells of {cell} m needs {bytes} bytes to remember its wrist cells (finest {finest_cell} m), over the limit of {limit} bytes: use a smaller window, a coarser cell or a larger wrist cell"
    )]
    WristMemoTooLarge {
        /// Extended frame width, cells.
        width: u32,
        /// Extended frame height, cells.
        height: u32,
        /// Cell size, metres.
        cell: f64,
        /// Side of the finest wrist cells, metres.
        finest_cell: f64,
        /// Bytes needed.
        bytes: u64,
        /// The limit, bytes.
        limit: u64,
    },
    /// A [`LazyWristPlane`](crate::LazyWristPlane) was asked with an [`ArmSpace`](crate::ArmSpace)
    /// other than the one that made it.
    #[error(
        "the lazy wrist plane was made by arm space #{made_by} but queried with arm space #{given}: pass the ArmSpace whose lazy_wrist_plane made it"
    )]
    ForeignArmSpace {
        /// Id of the arm space that made the lazy wrist plane.
        made_by: u64,
        /// Id of the arm space given.
        given: u64,
    },
    /// A scan-line operation failed (frame or shape too large).
    #[error("scan-line operation failed while {during}: {source}")]
    Scanline {
        /// What was being computed.
        during: &'static str,
        /// The scan-line error.
        #[source]
        source: handey_scanline::ScanlineError,
    },
}

/// Result with [`ArmspaceError`].
pub type Result<T, E = ArmspaceError> = std::result::Result<T, E>;
