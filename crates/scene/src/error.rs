//! The crate's single error type, [`SceneError`], naming the file, the object and the field.

use std::path::PathBuf;

/// A number for messages, never longer than about 25 characters: Rust's shortest round-trip
/// form when that is short (`0.00001`, `1000`), else scientific (`1e300`, `5e-324`), so a
/// hostile value cannot flood a message with hundreds of digits.
pub fn bounded_number(v: f64) -> String {
    let plain = format!("{v}");
    if plain.len() <= 24 {
        plain
    } else {
        format!("{v:e}")
    }
}

/// Everything that can go wrong while loading or validating a scene, a gripper or a mesh.
///
/// Every variant carries the file it came from (`path`), and where it applies the object
/// (`object`: the part's or obstacle's name, or `"gripper"`) and the field, so that the message
/// alone tells the user where to look and what to fix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SceneError {
    /// A file could not be read.
    #[error("{path}: cannot read file: {message}")]
    Io {
        /// The file that could not be read.
        path: PathBuf,
        /// The operating system's reason.
        message: String,
    },
    /// The RON text is malformed, has an unknown field or lacks a required one.
    #[error("{path}:{line}:{col}: {message}")]
    Parse {
        /// The RON file.
        path: PathBuf,
        /// 1-based line of the error (0 when unknown).
        line: usize,
        /// 1-based column of the error (0 when unknown).
        col: usize,
        /// ron's description (e.g. "Unexpected field named `foo`").
        message: String,
    },
    /// A scene given as a value ([`Scene::from_deserializer`](crate::Scene::from_deserializer),
    /// e.g. a Python dict) does not fit the scene file's schema.
    #[error("{}", value_message(path, field, message))]
    Value {
        /// The label the value was given (the base of its relative paths).
        path: PathBuf,
        /// Where in the value, dotted (`part.pickup.translation`, `obstacles[2].shape`); empty
        /// at the top.
        field: String,
        /// What is wrong (serde's description, e.g. "missing field `resolution`").
        message: String,
    },
    /// A number is NaN or infinite.
    #[error(
        "{path}: object `{object}`, field `{field}`: value {value} is not finite; give a finite number"
    )]
    NonFinite {
        /// The file.
        path: PathBuf,
        /// The object the number belongs to.
        object: String,
        /// The field.
        field: String,
        /// The offending value.
        value: f64,
    },
    /// A coordinate or size is beyond [`MAX_COORDINATE`](crate::MAX_COORDINATE) metres (far past
    /// any robot cell, where `f64` spacing would swamp the grid).
    #[error(
        "{path}: object `{object}`, field `{field}`: value {value:e} m is beyond the limit of {limit} m; scenes are in metres and a robot cell spans a few metres"
    )]
    OutOfRange {
        /// The file.
        path: PathBuf,
        /// The object the number belongs to.
        object: String,
        /// The field.
        field: String,
        /// The offending value.
        value: f64,
        /// The limit (metres).
        limit: f64,
    },
    /// A quaternion of (near) zero length, which is no rotation at all.
    #[error(
        "{path}: object `{object}`, field `{field}`: quaternion has zero length; use Quat(0, 0, 0, 1) for no rotation"
    )]
    ZeroQuaternion {
        /// The file.
        path: PathBuf,
        /// The object.
        object: String,
        /// The field (e.g. `pickup.rotation`).
        field: String,
    },
    /// A convenience shape (box, wedge, prism) or mesh has an invalid parameter.
    #[error("{path}: object `{object}`, field `{field}`: {message}")]
    InvalidShape {
        /// The file.
        path: PathBuf,
        /// The object.
        object: String,
        /// The field.
        field: String,
        /// What is wrong and what to do.
        message: String,
    },
    /// A face refers to a vertex index that does not exist.
    #[error(
        "{path}: object `{object}`: face {face} refers to vertex {index}, but there are only {vertex_count} vertices"
    )]
    BadVertexIndex {
        /// The file.
        path: PathBuf,
        /// The object.
        object: String,
        /// The face index.
        face: usize,
        /// The bad vertex index.
        index: usize,
        /// The number of vertices.
        vertex_count: usize,
    },
    /// A face has zero area (fewer than three distinct vertices, or collinear vertices).
    #[error(
        "{path}: object `{object}`: face {face} is degenerate (area {area:e} m²); remove it or fix its vertices"
    )]
    DegenerateFace {
        /// The file.
        path: PathBuf,
        /// The object.
        object: String,
        /// The face index.
        face: usize,
        /// Its area.
        area: f64,
    },
    /// A face's vertices do not lie in one plane, or the face polygon could not be triangulated.
    #[error("{path}: object `{object}`: face {face} {message}")]
    BadFace {
        /// The file.
        path: PathBuf,
        /// The object.
        object: String,
        /// The face index.
        face: usize,
        /// What is wrong.
        message: String,
    },
    /// The mesh is not closed: some edges belong to only one face.
    #[error(
        "{path}: object `{object}`: mesh is not closed: {boundary_edges} boundary edge(s) have no neighbouring face, e.g. edge {from}→{to} of face {face} at ({:.6}, {:.6}, {:.6}) m; every edge must be shared by exactly two faces (close the holes, or check the units if vertices should have merged)",
        at[0], at[1], at[2]
    )]
    OpenMesh {
        /// The file.
        path: PathBuf,
        /// The object.
        object: String,
        /// How many directed edges have no reverse edge.
        boundary_edges: usize,
        /// A face whose edge is unmatched.
        face: usize,
        /// That edge's first vertex.
        from: usize,
        /// That edge's second vertex.
        to: usize,
        /// The position of `from` (object frame, metres).
        at: [f64; 3],
    },
    /// Two triangles of one shell of a mesh cross each other (for inline meshes, two faces).
    #[error(
        "{path}: object `{object}`: mesh intersects itself: faces {triangle_a} and {triangle_b} cross near ({:.6}, {:.6}, {:.6}) m; repair the mesh (a closed surface must not pass through itself)",
        at[0], at[1], at[2]
    )]
    SelfIntersecting {
        /// The mesh file.
        path: PathBuf,
        /// The object.
        object: String,
        /// One face (a polygon of the file, or of the inline mesh).
        triangle_a: usize,
        /// The other face.
        triangle_b: usize,
        /// A point of the crossing (object frame, metres).
        at: [f64; 3],
    },
    /// Two faces traverse a shared edge in the same direction: their orientations disagree.
    #[error(
        "{path}: object `{object}`: mesh is not consistently oriented: edge {from}→{to} is used in the same direction by faces {face_a} and {face_b}; list every face counter-clockwise seen from outside"
    )]
    InconsistentOrientation {
        /// The file.
        path: PathBuf,
        /// The object.
        object: String,
        /// The first face.
        face_a: usize,
        /// The second face.
        face_b: usize,
        /// The edge's first vertex.
        from: usize,
        /// The edge's second vertex.
        to: usize,
    },
    /// More than two faces share one edge.
    #[error(
        "{path}: object `{object}`: mesh is not a manifold: edge {from}–{to} is shared by {count} faces (must be exactly two)"
    )]
    NonManifold {
        /// The file.
        path: PathBuf,
        /// The object.
        object: String,
        /// The edge's first vertex.
        from: usize,
        /// The edge's second vertex.
        to: usize,
        /// How many faces use it.
        count: usize,
    },
    /// The enclosed volume is not positive: the faces are oriented inwards (inside out) or flat.
    #[error(
        "{path}: object `{object}`: enclosed volume is {volume:e} m³ (must be positive); faces must be counter-clockwise seen from outside"
    )]
    InsideOut {
        /// The file.
        path: PathBuf,
        /// The object.
        object: String,
        /// The signed volume.
        volume: f64,
    },
    /// A mesh file (OBJ or STL) could not be read or has an unsupported extension.
    #[error("{path}: object `{object}`: mesh file {mesh}: {message}")]
    MeshFile {
        /// The scene file.
        path: PathBuf,
        /// The object.
        object: String,
        /// The mesh file (resolved).
        mesh: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A gripper dimension is invalid.
    #[error("{path}: gripper, field `{field}`: value {}: {message}", bounded_number(*value))]
    InvalidGripper {
        /// The file holding the gripper.
        path: PathBuf,
        /// The field.
        field: String,
        /// The value.
        value: f64,
        /// What is wrong and what to do.
        message: String,
    },
    /// No feature pair of the part fits between the gripper's fingers.
    #[error(
        "{path}: part `{object}`: no pair of opposite faces fits the gripper (nor a face against an opposite edge or vertex): the narrowest feature pair is {narrowest} m across, but the gripper opens at most {max_opening} m and needs {clearance} m clearance on each side; use a wider gripper or a smaller part"
    )]
    PartTooWide {
        /// The scene file.
        path: PathBuf,
        /// The part's name.
        object: String,
        /// The smallest distance of a feature pair: overlapping opposite faces, or a face large
        /// enough for the finger pad against an opposite edge or vertex.
        narrowest: f64,
        /// The gripper's maximum opening.
        max_opening: f64,
        /// The gripper's clearance.
        clearance: f64,
    },
    /// No two faces of the part are opposite and overlap by
    /// [`MIN_OVERLAP_AREA`](crate::MIN_OVERLAP_AREA), and no face large enough for the finger
    /// pad has an opposite edge or vertex: nothing to grasp whatever the gripper's opening (a
    /// part too small, or without such features).
    #[error(
        "{path}: part `{object}`: no pair of opposite faces overlaps by at least {min_overlap:e} m² (the part spans {:e} × {:e} × {:e} m), and no face large enough for the finger pad has an edge or a vertex opposite, so there is nothing to grasp; the part must have a face opposite another face, an edge or a vertex (check the units: the scene is in metres)",
        extent[0], extent[1], extent[2]
    )]
    NoOppositeFaces {
        /// The scene file.
        path: PathBuf,
        /// The part's name.
        object: String,
        /// The size of the part's bounding box (m).
        extent: [f64; 3],
        /// [`MIN_OVERLAP_AREA`](crate::MIN_OVERLAP_AREA).
        min_overlap: f64,
    },
    /// The scene's explicit `features: Some((a, b))` does not name a valid feature pair.
    #[error(
        "{path}: part `{object}`, field `features`: faces ({face_a}, {face_b}) are not a feature pair: {message}"
    )]
    InvalidFeatures {
        /// The scene file.
        path: PathBuf,
        /// The part's name.
        object: String,
        /// The first face.
        face_a: usize,
        /// The second face.
        face_b: usize,
        /// Why not.
        message: String,
    },
    /// The robot's URDF file does not exist.
    #[error(
        "{path}: robot, field `urdf`: file {urdf} does not exist (paths are relative to the scene file)"
    )]
    MissingUrdf {
        /// The scene file.
        path: PathBuf,
        /// The resolved URDF path.
        urdf: PathBuf,
    },
    /// A joint velocity or acceleration limit of the robot section is not positive.
    #[error(
        "{path}: robot, field `{field}`: value {}: a joint limit must be positive (rad/s for velocity, rad/s² for acceleration); remove `limits` to use the URDF's velocities and the default accelerations",
        bounded_number(*value)
    )]
    InvalidLimit {
        /// The scene file.
        path: PathBuf,
        /// The field, e.g. `limits.velocity[2]`.
        field: String,
        /// The value.
        value: f64,
    },
    /// The resolution is outside the accepted range.
    #[error("{path}: resolution, field `{field}`: value {}: {message}", bounded_number(*value))]
    InvalidResolution {
        /// The scene file.
        path: PathBuf,
        /// The field (`cell` or `theta_slices`).
        field: String,
        /// The value.
        value: f64,
        /// The accepted range.
        message: String,
    },
    /// The scene lists more obstacles than [`MAX_OBSTACLES`](crate::MAX_OBSTACLES).
    #[error(
        "{path}: {count} obstacles exceed the limit of {limit}; merge obstacles (one mesh file can hold many shells) or leave out those far from the part"
    )]
    TooManyObstacles {
        /// The scene file.
        path: PathBuf,
        /// How many obstacles it lists.
        count: usize,
        /// The limit.
        limit: usize,
    },
    /// The solids of the scene have more surface triangles together than
    /// [`MAX_SCENE_TRIANGLES`](crate::MAX_SCENE_TRIANGLES).
    #[error(
        "{path}: object `{object}`: the scene's solids reach {triangles} surface triangles with it, over the limit of {limit}; simplify the meshes (decimate them, or use boxes for obstacles far from the part)"
    )]
    SceneTooLarge {
        /// The scene file.
        path: PathBuf,
        /// The object whose solid went over the limit.
        object: String,
        /// The triangle count with it.
        triangles: usize,
        /// The limit.
        limit: usize,
    },
    /// Two objects of the scene share a name.
    #[error("{path}: object name `{object}` is used twice; give every object a unique name")]
    DuplicateName {
        /// The scene file.
        path: PathBuf,
        /// The repeated name.
        object: String,
    },
}

/// The message of [`SceneError::Value`]: the label, the field when there is one, what is wrong.
fn value_message(path: &std::path::Path, field: &str, message: &str) -> String {
    if field.is_empty() {
        format!(
            "{}: {message}; give the scene file's fields (see fixtures/scenes/README.md)",
            path.display()
        )
    } else {
        format!("{}: field `{field}`: {message}", path.display())
    }
}
