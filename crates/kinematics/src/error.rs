//! The crate's error type: what went wrong loading a robot or a table, and how to fix it.

use std::path::PathBuf;

/// Everything that can go wrong in `handey-kinematics`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum KinematicsError {
    /// A file could not be read or written.
    #[error("{path}: cannot {action}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What was attempted ("read", "write", "rename to").
        action: &'static str,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// The URDF text is not valid URDF XML.
    #[error("{urdf}: not a valid URDF: {message}")]
    UrdfParse {
        /// Name of the URDF (file path or name given for messages).
        urdf: String,
        /// The parser's message.
        message: String,
    },
    /// The URDF describes something other than a serial chain of six revolute joints.
    #[error("{urdf}: {problem}; handey needs a serial chain of exactly 6 revolute joints")]
    UnsupportedChain {
        /// Name of the URDF.
        urdf: String,
        /// What is wrong, naming the joint or link.
        problem: String,
    },
    /// The chain has seven actuated joints: it is driven with the last one held at a value
    /// ([`crate::UrdfOptions::lock`]; [`crate::Robot::load`] holds it mid-range by default).
    #[error(
        "{urdf}: the chain has 7 actuated joints ({}); handey drives a 7-joint arm as six joints with the last one ('{last}', limits [{:.4}, {:.4}] rad) held at a value: set UrdfOptions::lock (CLI: --joint7 <rad>)",
        joints.join(", "), limits[0], limits[1]
    )]
    SevenJoints {
        /// Name of the URDF.
        urdf: String,
        /// The actuated joints, base first.
        joints: Vec<String>,
        /// The last one.
        last: String,
        /// Its limits, radians.
        limits: [f64; 2],
    },
    /// A joint or link refers to a link that does not exist.
    #[error(
        "{urdf}: joint '{joint}' refers to link '{link}', which is not defined; add the <link>"
    )]
    MissingLink {
        /// Name of the URDF.
        urdf: String,
        /// The joint.
        joint: String,
        /// The missing link.
        link: String,
    },
    /// A number in the URDF is not finite or out of range.
    #[error("{urdf}: {element} '{name}': {field} = {value} is invalid ({expected})")]
    BadNumber {
        /// Name of the URDF.
        urdf: String,
        /// Element kind ("joint", "link").
        element: &'static str,
        /// Element name.
        name: String,
        /// The field ("origin xyz", "axis", "limit lower", ...).
        field: &'static str,
        /// The offending value, formatted.
        value: String,
        /// What would be valid.
        expected: &'static str,
    },
    /// A collision geometry kind handey does not model.
    #[error(
        "{urdf}: link '{link}' has a <{kind}> collision geometry; use <box>, <cylinder>, <sphere> or <capsule>"
    )]
    UnsupportedGeometry {
        /// Name of the URDF.
        urdf: String,
        /// The link.
        link: String,
        /// The geometry kind.
        kind: &'static str,
    },
    /// Joints 4, 5 and 6 do not meet in one point.
    #[error(
        "{urdf}: joints 4, 5 and 6 do not intersect in one point (gap {gap_m:.3e} m): no spherical wrist, so the analytic IK cannot be used"
    )]
    NoSphericalWrist {
        /// Name of the URDF.
        urdf: String,
        /// Largest distance between the wrist axes.
        gap_m: f64,
    },
    /// The OPW parameter file could not be parsed or has invalid values.
    #[error("{opw}: invalid OPW parameters: {message}")]
    OpwParse {
        /// Name of the OPW parameter file.
        opw: String,
        /// What is wrong.
        message: String,
    },
    /// The OPW parameters do not reproduce the URDF's forward kinematics.
    #[error(
        "{opw} does not match {urdf}: at q = {q:?} the OPW flange pose differs from the URDF chain's by {position_error_m:.3e} m / {angle_error_rad:.3e} rad (allowed 1e-9); fix the OPW parameters (offsets, sign corrections, lengths) or the URDF frames"
    )]
    OpwMismatch {
        /// Name of the OPW parameter file.
        opw: String,
        /// Name of the URDF.
        urdf: String,
        /// The sample configuration that showed the mismatch.
        q: [f64; 6],
        /// Flange position difference.
        position_error_m: f64,
        /// Flange orientation difference.
        angle_error_rad: f64,
    },
    /// A table file could not be decoded.
    #[error(
        "{path}: corrupt or unreadable orientation-range table ({message}); rebuild it with `{rebuild}`"
    )]
    TableCorrupt {
        /// The table file.
        path: PathBuf,
        /// What failed.
        message: String,
        /// Command that rebuilds it.
        rebuild: String,
    },
    /// A table file was built for another robot, gripper, settings or format version.
    #[error(
        "{path}: orientation-range table was built for {found}, but {expected} is needed; rebuild it with `{rebuild}`"
    )]
    TableMismatch {
        /// The table file.
        path: PathBuf,
        /// What the table was built for.
        found: String,
        /// What the caller needs.
        expected: String,
        /// Command that rebuilds it.
        rebuild: String,
    },
    /// A table could not be encoded for writing.
    #[error("{path}: cannot encode the orientation-range table: {message}")]
    TableEncode {
        /// The table file.
        path: PathBuf,
        /// The encoder's message.
        message: String,
    },
    /// Table settings are out of range.
    #[error("invalid table settings: {field} = {value} ({expected})")]
    BadSettings {
        /// The settings field.
        field: &'static str,
        /// The value.
        value: String,
        /// What would be valid.
        expected: &'static str,
    },
    /// Table settings whose build would need more memory than the limit.
    #[error(
        "invalid table settings: building this table needs about {:.1} GB of memory ({entries} cell x normal entries x {theta_bins} θ bins), over the limit of {:.1} GB; use a larger cell, fewer normals or fewer theta_bins",
        *needed_bytes as f64 / 1e9,
        *limit_bytes as f64 / 1e9
    )]
    TableTooLarge {
        /// Estimated bytes ([`crate::TableSettings::build_bytes`]).
        needed_bytes: u64,
        /// The limit ([`crate::MAX_TABLE_BUILD_BYTES`]).
        limit_bytes: u64,
        /// (cell, normal) entries.
        entries: u64,
        /// θ bins.
        theta_bins: u32,
    },
    /// A `package://` URI names a package that no search folder holds.
    #[error(
        "{urdf}: link '{link}': mesh '{uri}': package '{package}' not found (searched: {}); pass the folder that holds it with --package-path or add it to ROS_PACKAGE_PATH (colon-separated folders)",
        if searched.is_empty() { "no folders".to_string() } else { searched.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(":") }
    )]
    PackageNotFound {
        /// Name of the URDF.
        urdf: String,
        /// The link whose collision mesh it is.
        link: String,
        /// The URI as written.
        uri: String,
        /// The package name.
        package: String,
        /// The folders searched, in order.
        searched: Box<[PathBuf]>,
    },
    /// A mesh filename that is not a `package://` or `file://` URI or a path.
    #[error("{urdf}: link '{link}': mesh '{uri}': {message}")]
    MeshUri {
        /// Name of the URDF.
        urdf: String,
        /// The link.
        link: String,
        /// The filename as written.
        uri: String,
        /// What is wrong.
        message: String,
    },
    /// A collision mesh in a format handey does not read.
    #[error(
        "{urdf}: link '{link}': collision mesh {} is a .{extension} file, which handey does not read; export the collision mesh as STL (binary or ASCII) and point the URDF's <collision><mesh filename> at it",
        mesh.display()
    )]
    MeshFormat {
        /// Name of the URDF.
        urdf: String,
        /// The link.
        link: String,
        /// The mesh file.
        mesh: PathBuf,
        /// Its extension (lower case, "" when none).
        extension: String,
    },
    /// A collision mesh file that cannot be read or has no volume.
    #[error("{urdf}: link '{link}': collision mesh {}: {message}", mesh.display())]
    MeshFile {
        /// Name of the URDF.
        urdf: String,
        /// The link.
        link: String,
        /// The mesh file.
        mesh: PathBuf,
        /// What failed.
        message: String,
    },
    /// A revolute joint without `<limit>` (urdf-rs would read lower = upper = 0).
    #[error(
        "{urdf}: joint '{joint}' is revolute but has no <limit> (it would be frozen at 0); add <limit lower=\"..\" upper=\"..\" effort=\"..\" velocity=\"..\"/> (radians, rad/s), or make it type=\"continuous\""
    )]
    MissingLimit {
        /// Name of the URDF.
        urdf: String,
        /// The joint.
        joint: String,
    },
    /// The requested tip link cannot end the chain.
    #[error("{urdf}: tip link '{tip}': {problem}")]
    TipLink {
        /// Name of the URDF.
        urdf: String,
        /// The link asked for.
        tip: String,
        /// What is wrong.
        problem: String,
    },
    /// The arm is not ortho-parallel with a spherical wrist, so OPW parameters do not exist.
    #[error(
        "{urdf}: not an ortho-parallel arm with a spherical wrist, so handey's analytic IK (OPW) cannot drive it: {}",
        reasons.join("; ")
    )]
    NotOpw {
        /// Name of the URDF.
        urdf: String,
        /// Each failed condition, with its figure (e.g. "joints 4-6 axes do not meet in a
        /// point: 0.109 m apart").
        reasons: Vec<String>,
    },
    /// The arm fits none of handey's analytic models: neither OPW nor Universal Robots.
    #[error(
        "{urdf}: no analytic arm model of handey fits this arm: not an ortho-parallel arm with a spherical wrist (OPW): {}; not a Universal Robots arm: {ur}",
        opw.join("; ")
    )]
    NoArmModel {
        /// Name of the URDF.
        urdf: String,
        /// Each OPW condition that fails, with its figure.
        opw: Vec<String>,
        /// Why the UR model does not fit, with its figure.
        ur: String,
    },
    /// A 7-joint arm that is not a Franka Emika Panda (the only 7-joint model).
    #[error(
        "{urdf}: a 7-joint arm must be a Franka Emika Panda, the only 7-joint model of handey: {problem}"
    )]
    SevenJointModel {
        /// Name of the URDF.
        urdf: String,
        /// Why the Panda model does not fit, with its figure.
        problem: String,
    },
    /// The operation needs an OPW arm (its wrist centre: orientation-range tables, the interval
    /// IK of the wrist centre, the wrist-circle arm regions).
    #[error("{what} needs an arm with a spherical wrist (OPW); {robot} is a {family} arm: {fix}")]
    NeedsOpw {
        /// What was asked for.
        what: &'static str,
        /// The robot's name.
        robot: String,
        /// The robot's family.
        family: &'static str,
        /// What the user can do instead.
        fix: &'static str,
    },
    /// The arm fits the OPW model only with fixed base or flange transforms, which the IK does
    /// not apply yet.
    #[error(
        "{urdf}: the OPW model fits this arm only with a fixed transform the IK does not apply yet: {}; {fix}",
        needs.join("; ")
    )]
    OpwFrames {
        /// Name of the URDF.
        urdf: String,
        /// Each transform needed, with its figure.
        needs: Vec<String>,
        /// What the user can do.
        fix: String,
    },
    /// Joint frames given to an analytic arm model (UR, Panda) do not have that arm's structure.
    #[error("the joint frames are not a {arm} arm: {problem}")]
    ArmStructure {
        /// The arm family ("UR", "Panda").
        arm: &'static str,
        /// What is wrong, with the figure that shows it.
        problem: String,
    },
    /// An analytic arm model derived from joint frames does not reproduce their forward
    /// kinematics (the frames are close to, but not exactly, the arm's structure).
    #[error(
        "the {arm} model derived from the joint frames does not reproduce them: at q = {q:?} the flange differs by {position_error_m:.3e} m / {angle_error_rad:.3e} rad (allowed 1e-9); make the joint frames exactly {arm}-shaped (right angles, parallel and intersecting axes to 1e-9)"
    )]
    ArmModelMismatch {
        /// The arm family.
        arm: &'static str,
        /// The joint values (URDF) that showed the mismatch.
        q: Vec<f64>,
        /// Flange position difference.
        position_error_m: f64,
        /// Flange orientation difference.
        angle_error_rad: f64,
    },
    /// Analytic arm parameters or frame maps that are not finite or out of range.
    #[error("invalid {arm} parameters: {message}")]
    BadArmParameters {
        /// The arm family.
        arm: &'static str,
        /// What is wrong, with the value.
        message: String,
    },
}

/// Result alias of this crate.
pub type Result<T, E = KinematicsError> = std::result::Result<T, E>;
