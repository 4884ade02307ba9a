//! [`Scene`]: one pick-and-place problem, read from RON and validated.

use std::collections::BTreeSet;
use std::fmt;
use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::DVec3;
use serde::de::{self, MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::error::{SceneError, bounded_number};
use crate::features::{FeaturePair, enumerate_feature_pairs, narrowest_pair_distance};
use crate::gripper::Gripper;
use crate::intake::{DEFAULT_FLATNESS, IntakeReport, MeshIntake, Progress, StepTime, intake_mesh};
use crate::mesh;
use crate::polyhedron::Polyhedron;
use crate::pose::Pose;
use crate::read;

/// Smallest accepted cell size (m): 0.1 mm.
pub const MIN_CELL: f64 = 1e-4;
/// Largest accepted cell size (m): 10 cm.
pub const MAX_CELL: f64 = 0.1;
/// Largest accepted number of θ slices.
pub const MAX_THETA_SLICES: u32 = 4096;
/// Largest accepted number of obstacles (the table included) in a scene: each costs the
/// planner about 15 kB and a projection per feature pair.
pub const MAX_OBSTACLES: usize = 1024;
/// Largest accepted number of surface triangles over every solid of a scene (the part and
/// every obstacle): two mesh files at [`MAX_MESH_TRIANGLES`](crate::MAX_MESH_TRIANGLES).
pub const MAX_SCENE_TRIANGLES: usize = 2_000_000;

/// A solid as written in RON. All sizes in metres, in the object frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Shape {
    /// `Box(size: (x, y, z))`: axis-aligned, centred on the origin ([`Polyhedron::cuboid`]).
    Box {
        /// Full sizes along x, y, z.
        size: [f64; 3],
    },
    /// `Wedge(size: (x, y, z))`: right-angled wedge in its centred bounding box, slope
    /// descending towards +x ([`Polyhedron::wedge`]).
    Wedge {
        /// Bounding-box sizes along x, y, z.
        size: [f64; 3],
    },
    /// `Prism(profile: [(x, z), ...], depth: d)`: a simple polygon in the x-z plane (either
    /// orientation, convex or not: T, L, V shapes) extruded along y over `[-d/2, d/2]`
    /// ([`Polyhedron::prism`]).
    Prism {
        /// Profile points `(x, z)`.
        profile: Vec<[f64; 2]>,
        /// Extrusion length along y.
        depth: f64,
    },
    /// `Mesh(vertices: [(x, y, z), ...], faces: [[i, j, k, ...], ...])`: inline polygons,
    /// counter-clockwise seen from outside.
    Mesh {
        /// Vertices.
        vertices: Vec<[f64; 3]>,
        /// Faces as vertex-index lists.
        faces: Vec<Vec<usize>>,
    },
    /// `File("path.obj")` or `File("path.stl")`, relative to the scene file, or with options
    /// `File((path: "part.stl", units: "mm", flatness: 0.0002))` ([`MeshFile`]). The mesh is taken
    /// in as CAD tools and scanners write it (see [`MeshIntake`]): vertices welded, degenerate
    /// triangles dropped with a warning, several shells taken as their union, facets grouped
    /// into planar faces (holes allowed) within the flatness tolerance.
    File(MeshFile),
}

/// A mesh file and how to read it: `File("part.obj")` or, with options (note the inner
/// parentheses: the options are one value), `File((path: "part.stl", units: "mm",
/// flatness: 0.0002))`.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshFile {
    /// The file, relative to the scene file.
    pub path: PathBuf,
    /// The file's length unit (`None`: metres).
    pub units: Option<Units>,
    /// The flatness tolerance of its faces (m; `None`: the scene's [`MeshSettings::flatness`]).
    pub flatness: Option<f64>,
}

impl MeshFile {
    /// A file in metres with the scene's flatness.
    pub fn new(path: impl Into<PathBuf>) -> MeshFile {
        MeshFile {
            path: path.into(),
            units: None,
            flatness: None,
        }
    }
}

impl From<PathBuf> for MeshFile {
    fn from(path: PathBuf) -> MeshFile {
        MeshFile::new(path)
    }
}

/// A mesh file's length unit: `"m"`, `"dm"`, `"cm"`, `"mm"`, `"in"`, or a number of metres per
/// file unit (`0.001` for millimetres).
#[derive(Debug, Clone, PartialEq)]
pub enum Units {
    /// A unit name as written.
    Named(String),
    /// Metres per file unit.
    Scale(f64),
}

impl Units {
    /// Metres per file unit.
    ///
    /// # Errors
    /// A sentence naming the accepted units, for an unknown name or a non-positive number.
    pub fn metres_per_unit(&self) -> Result<f64, String> {
        match self {
            Units::Named(name) => match name.as_str() {
                "m" => Ok(1.0),
                "dm" => Ok(0.1),
                "cm" => Ok(0.01),
                "mm" => Ok(0.001),
                "in" => Ok(0.0254),
                other => Err(format!(
                    "unknown unit `{other}`; use \"m\", \"dm\", \"cm\", \"mm\", \"in\" or a number of metres per file unit"
                )),
            },
            Units::Scale(s) if s.is_finite() && *s > 0.0 => Ok(*s),
            Units::Scale(s) => Err(format!(
                "scale {} must be a positive number of metres per file unit",
                bounded_number(*s)
            )),
        }
    }
}

impl Serialize for MeshFile {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        if self.units.is_none() && self.flatness.is_none() {
            return self.path.serialize(serializer);
        }
        let mut st = serializer.serialize_struct("MeshFile", 3)?;
        st.serialize_field("path", &self.path)?;
        match &self.units {
            Some(Units::Named(n)) => st.serialize_field("units", n)?,
            Some(Units::Scale(x)) => st.serialize_field("units", x)?,
            None => st.skip_field("units")?,
        }
        match &self.flatness {
            Some(f) => st.serialize_field("flatness", f)?,
            None => st.skip_field("flatness")?,
        }
        st.end()
    }
}

impl<'de> Deserialize<'de> for Units {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Units;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(
                    "a unit name (\"m\", \"cm\", \"mm\", ...) or a number of metres per file unit",
                )
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Units, E> {
                Ok(Units::Named(v.to_string()))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Units, E> {
                Ok(Units::Scale(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Units, E> {
                Ok(Units::Scale(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Units, E> {
                Ok(Units::Scale(v as f64))
            }
        }
        deserializer.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for MeshFile {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = MeshFile;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a mesh file path, or (path: \"...\", units: \"mm\", flatness: 0.0005)")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<MeshFile, E> {
                Ok(MeshFile::new(v))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<MeshFile, A::Error> {
                let mut path: Option<PathBuf> = None;
                let mut units: Option<Units> = None;
                let mut flatness: Option<f64> = None;
                while let Some(key) = map.next_key::<String>()? {
                    match key.as_str() {
                        "path" => path = Some(map.next_value()?),
                        "units" | "scale" => {
                            if units.is_some() {
                                return Err(de::Error::custom("give `units` (or `scale`) once"));
                            }
                            units = Some(map.next_value()?);
                        }
                        "flatness" => flatness = Some(map.next_value()?),
                        other => {
                            return Err(de::Error::unknown_field(
                                other,
                                &["path", "units", "scale", "flatness"],
                            ));
                        }
                    }
                }
                let path = path.ok_or_else(|| de::Error::missing_field("path"))?;
                Ok(MeshFile {
                    path,
                    units,
                    flatness,
                })
            }
        }
        deserializer.deserialize_any(V)
    }
}

/// Scene-wide settings of the mesh intake: `meshes: (flatness: 0.0005)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshSettings {
    /// Flatness tolerance (m) of faces of mesh files: facets within it of a fitted plane form
    /// one planar face (default [`DEFAULT_FLATNESS`], 0.5 mm).
    #[serde(default = "default_flatness")]
    pub flatness: f64,
}

fn default_flatness() -> f64 {
    DEFAULT_FLATNESS
}

impl Default for MeshSettings {
    fn default() -> Self {
        MeshSettings {
            flatness: DEFAULT_FLATNESS,
        }
    }
}

/// Where the time of a load went: one entry per step and object, in order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LoadStats {
    /// The steps (parse, each mesh's intake steps, features, ...).
    pub steps: Vec<StepTime>,
    /// Wall-clock milliseconds of the whole load.
    pub total_ms: f64,
}

impl LoadStats {
    /// The milliseconds the steps account for.
    pub fn accounted_ms(&self) -> f64 {
        self.steps.iter().map(|s| s.ms).sum()
    }

    fn push(&mut self, object: &str, step: &'static str, since: &mut Instant) {
        self.steps.push(StepTime {
            object: object.to_string(),
            step,
            ms: since.elapsed().as_secs_f64() * 1e3,
        });
        *since = Instant::now();
    }
}

/// Options of [`Scene::load_with`]: a progress callback for long steps.
#[derive(Default)]
pub struct LoadOptions<'a> {
    /// Called during long steps (mesh intake) with the step's progress.
    pub progress: Option<&'a mut dyn FnMut(&Progress<'_>)>,
}

impl fmt::Debug for LoadOptions<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("LoadOptions")
            .field("progress", &self.progress.is_some())
            .finish()
    }
}

impl Shape {
    /// Builds the validated solid. `path` is the file being read (relative mesh paths resolve
    /// against its directory); `object` labels errors. Mesh files use the default
    /// [`MeshSettings`]; see [`Shape::build_with`] for the intake's report.
    ///
    /// # Errors
    /// Any geometric [`SceneError`] (see [`Polyhedron::new`]) or [`SceneError::MeshFile`].
    pub fn build(&self, path: &Path, object: &str) -> Result<Polyhedron, SceneError> {
        self.build_with(path, object, &MeshSettings::default(), &mut |_| {})
            .map(|(p, _)| p)
    }

    /// [`Shape::build`] with the scene's mesh settings and a progress callback; a mesh file
    /// also returns its [`IntakeReport`] (warnings, figures, the time of each step).
    ///
    /// # Errors
    /// As [`Shape::build`]; an invalid `units` or `flatness` is [`SceneError::InvalidShape`].
    pub fn build_with(
        &self,
        path: &Path,
        object: &str,
        settings: &MeshSettings,
        progress: &mut dyn FnMut(&Progress<'_>),
    ) -> Result<(Polyhedron, Option<IntakeReport>), SceneError> {
        let solid = match self {
            Shape::Box { size } => Polyhedron::cuboid(*size, path, object)?,
            Shape::Wedge { size } => Polyhedron::wedge(*size, path, object)?,
            Shape::Prism { profile, depth } => Polyhedron::prism(profile, *depth, path, object)?,
            Shape::Mesh { vertices, faces } => Polyhedron::new(
                vertices.iter().map(|v| DVec3::from_array(*v)).collect(),
                faces.clone(),
                path,
                object,
            )?,
            Shape::File(file) => {
                let invalid = |field: &str, message: String| SceneError::InvalidShape {
                    path: path.to_path_buf(),
                    object: object.to_string(),
                    field: field.to_string(),
                    message,
                };
                let scale = match &file.units {
                    None => 1.0,
                    Some(u) => u.metres_per_unit().map_err(|m| invalid("shape.units", m))?,
                };
                let flatness = file.flatness.unwrap_or(settings.flatness);
                if !(flatness.is_finite() && flatness >= 0.0) {
                    return Err(invalid(
                        "shape.flatness",
                        format!(
                            "flatness {} m must be a finite non-negative length",
                            bounded_number(flatness)
                        ),
                    ));
                }
                let resolved = resolve(path, &file.path);
                let t = Instant::now();
                let (v, f) = mesh::load_mesh_file(&resolved, path, object)?;
                let read_ms = t.elapsed().as_secs_f64() * 1e3;
                progress(&Progress {
                    object,
                    step: "read",
                    done: 1,
                    total: 1,
                });
                let options = MeshIntake { scale, flatness };
                let (solid, mut report) =
                    intake_mesh(&v, &f, &options, &resolved, object, progress)?;
                report.steps.insert(
                    0,
                    StepTime {
                        object: object.to_string(),
                        step: "read",
                        ms: read_ms,
                    },
                );
                return Ok((solid, Some(report)));
            }
        };
        Ok((solid, None))
    }
}

/// What an obstacle is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Role {
    /// An ordinary obstacle.
    #[default]
    Obstacle,
    /// The table (the support surface).
    Table,
}

/// A fixed object of the scene (an obstacle or the table).
#[derive(Debug, Clone, PartialEq)]
pub struct SceneObject {
    /// Unique name.
    pub name: String,
    /// The shape as written.
    pub shape: Shape,
    /// The validated solid (object frame).
    pub solid: Polyhedron,
    /// world ← object.
    pub pose_world_object: Pose,
    /// Obstacle or table.
    pub role: Role,
}

/// The part to move.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    /// Unique name.
    pub name: String,
    /// The shape as written.
    pub shape: Shape,
    /// The validated solid (object frame).
    pub solid: Polyhedron,
    /// world ← object at pickup.
    pub pickup: Pose,
    /// world ← object at putdown.
    pub putdown: Pose,
}

/// The robot.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    /// The URDF file, resolved relative to the scene file (checked to exist, not parsed).
    pub urdf: PathBuf,
    /// world ← robot base.
    pub base: Pose,
    /// Optional start joint configuration (radians).
    pub start: Option<[f64; 6]>,
    /// Optional final joint configuration (radians).
    pub final_: Option<[f64; 6]>,
    /// Optional joint velocity and acceleration limits for timing the plan, overriding the
    /// URDF's `<limit velocity>` (and the default accelerations: URDFs have none).
    pub limits: Option<MotionLimits>,
}

/// Joint velocity and acceleration limits given in the scene's robot section
/// (`limits: Some((velocity: Some((..six..)), acceleration: Some((..six..))))`), each
/// optional, six positive values in chain order when given.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionLimits {
    /// Largest joint speed |q̇ⱼ| (rad/s) per joint; `None`: the URDF's `<limit velocity>`.
    #[serde(default)]
    pub velocity: Option<[f64; 6]>,
    /// Largest joint acceleration |q̈ⱼ| (rad/s²) per joint; `None`: the planner's default.
    #[serde(default)]
    pub acceleration: Option<[f64; 6]>,
}

/// The discretisation of the grasp-plane C-space.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Resolution {
    /// Scan-line cell size (m), in `[MIN_CELL, MAX_CELL]`.
    pub cell: f64,
    /// Number of θ slices over `[0, 2π)`, in `1..=MAX_THETA_SLICES`.
    pub theta_slices: u32,
}

/// A gripper inline or in a separate file (relative to the scene file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum GripperSource {
    /// `File("../grippers/parallel-jaw.ron")`.
    File(PathBuf),
    /// `Inline(Gripper(...))`.
    Inline(Gripper),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PartFile {
    name: String,
    shape: Shape,
    pickup: Pose,
    putdown: Pose,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectFile {
    name: String,
    shape: Shape,
    pose: Pose,
    #[serde(default)]
    role: Role,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotFile {
    urdf: PathBuf,
    #[serde(default)]
    base: Pose,
    #[serde(default)]
    start: Option<[f64; 6]>,
    #[serde(default, rename = "final")]
    final_: Option<[f64; 6]>,
    #[serde(default)]
    limits: Option<MotionLimits>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename = "Scene")]
struct SceneFile {
    name: String,
    part: PartFile,
    #[serde(default)]
    obstacles: Vec<ObjectFile>,
    robot: RobotFile,
    gripper: GripperSource,
    resolution: Resolution,
    #[serde(default)]
    features: Option<(usize, usize)>,
    #[serde(default)]
    meshes: MeshSettings,
}

/// One pick-and-place problem (see `fixtures/scenes/README.md` for the RON layout).
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The scene's name.
    pub name: String,
    /// The file it was read from (labels messages; base of relative paths).
    pub path: PathBuf,
    /// The part to move.
    pub part: Part,
    /// The fixed objects, table included (see [`Role`]).
    pub obstacles: Vec<SceneObject>,
    /// The robot.
    pub robot: Robot,
    /// The gripper.
    pub gripper: Gripper,
    /// The C-space resolution.
    pub resolution: Resolution,
    /// The user's choice of grasp faces `(a, b)`, or `None` for automatic choice.
    pub features: Option<(usize, usize)>,
    /// The candidate feature pairs, best first: the user's pair alone when `features` is
    /// given, else every pair that fits the gripper. Never empty.
    pub feature_pairs: Vec<FeaturePair>,
    /// The mesh intake's settings (`meshes: (flatness: ...)`).
    pub meshes: MeshSettings,
    /// What the mesh intake repaired or dropped, one line each, naming the file and object.
    pub warnings: Vec<String>,
    /// Where the load's time went.
    pub load_stats: LoadStats,
}

/// `file` relative to the directory of `base_file` (absolute paths are kept).
fn resolve(base_file: &Path, file: &Path) -> PathBuf {
    if file.is_absolute() {
        file.to_path_buf()
    } else {
        base_file
            .parent()
            .map_or_else(|| file.to_path_buf(), |d| d.join(file))
    }
}

/// Reads a scene or gripper file ([`read::read_text_capped`]: a regular file within `cap`).
fn read_text(path: &Path, cap: u64, what: &str) -> Result<String, SceneError> {
    read::read_text_capped(path, cap, what).map_err(|message| SceneError::Io {
        path: path.to_path_buf(),
        message,
    })
}

/// The 1-based (line, column) just past the last non-whitespace character of `text`.
fn end_position(text: &str) -> (usize, usize) {
    let trimmed = text.trim_end();
    let line = trimmed.lines().count().max(1);
    let last = trimmed.rsplit('\n').next().unwrap_or("");
    (line, last.chars().count() + 1)
}

fn parse<T: serde::de::DeserializeOwned>(text: &str, path: &Path) -> Result<T, SceneError> {
    // A byte-order mark (as some Windows editors save UTF-8) is not RON: drop it.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    if text.trim().is_empty() {
        return Err(SceneError::Parse {
            path: path.to_path_buf(),
            line: 1,
            col: 1,
            message: "the file is empty; expected a RON value such as `Scene(...)`".into(),
        });
    }
    ron::from_str(text).map_err(|e| {
        let (line, col) = (e.span.start.line, e.span.start.col);
        let mut message = e.code.to_string();
        let end = end_position(text);
        if (line, col) >= end || (e.span.end.line, e.span.end.col) >= end {
            message.push_str(" at the end of the file; it looks truncated");
        }
        SceneError::Parse {
            path: path.to_path_buf(),
            line,
            col,
            message,
        }
    })
}

impl Gripper {
    /// Reads and validates a gripper RON file.
    ///
    /// # Errors
    /// [`SceneError::Io`], [`SceneError::Parse`], [`SceneError::InvalidGripper`].
    pub fn load(path: &Path) -> Result<Gripper, SceneError> {
        let text = read_text(path, read::MAX_GRIPPER_FILE_BYTES, "gripper file")?;
        Gripper::from_str_at(&text, path)
    }

    /// Parses and validates gripper RON text; `path` labels messages.
    ///
    /// # Errors
    /// [`SceneError::Parse`], [`SceneError::InvalidGripper`].
    pub fn from_str_at(text: &str, path: &Path) -> Result<Gripper, SceneError> {
        let g: Gripper = parse(text, path)?;
        g.validate(path)?;
        Ok(g)
    }
}

fn check_joints(joints: &Option<[f64; 6]>, path: &Path, field: &str) -> Result<(), SceneError> {
    if let Some(q) = joints {
        for (i, v) in q.iter().enumerate() {
            if !v.is_finite() {
                return Err(SceneError::NonFinite {
                    path: path.to_path_buf(),
                    object: "robot".into(),
                    field: format!("{field}[{i}]"),
                    value: *v,
                });
            }
        }
    }
    Ok(())
}

/// Each given limit is finite and positive.
fn check_limits(limits: &Option<MotionLimits>, path: &Path) -> Result<(), SceneError> {
    let Some(l) = limits else {
        return Ok(());
    };
    for (field, values) in [("velocity", l.velocity), ("acceleration", l.acceleration)] {
        let Some(values) = values else {
            continue;
        };
        for (i, &v) in values.iter().enumerate() {
            let field = format!("limits.{field}[{i}]");
            if !v.is_finite() {
                return Err(SceneError::NonFinite {
                    path: path.to_path_buf(),
                    object: "robot".into(),
                    field,
                    value: v,
                });
            }
            if v <= 0.0 {
                return Err(SceneError::InvalidLimit {
                    path: path.to_path_buf(),
                    field,
                    value: v,
                });
            }
        }
    }
    Ok(())
}

impl Scene {
    /// Reads and validates a scene file.
    ///
    /// # Errors
    /// Any [`SceneError`]; the message names the file, the object and the field.
    pub fn load(path: impl AsRef<Path>) -> Result<Scene, SceneError> {
        Scene::load_with(path, LoadOptions::default())
    }

    /// [`Scene::load`] with options (a progress callback for the long steps).
    ///
    /// # Errors
    /// Any [`SceneError`].
    pub fn load_with(
        path: impl AsRef<Path>,
        options: LoadOptions<'_>,
    ) -> Result<Scene, SceneError> {
        let path = path.as_ref();
        let t = Instant::now();
        let text = read_text(path, read::MAX_SCENE_FILE_BYTES, "scene file")?;
        let read_ms = t.elapsed().as_secs_f64() * 1e3;
        let mut scene = Scene::from_str_with(&text, path, options)?;
        scene.load_stats.steps.insert(
            0,
            StepTime {
                object: "scene".into(),
                step: "read",
                ms: read_ms,
            },
        );
        scene.load_stats.total_ms += read_ms;
        Ok(scene)
    }

    /// Parses and validates scene RON text. `path` labels messages and is the base for
    /// relative paths (meshes, gripper file, URDF).
    ///
    /// Checks, in order: RON syntax and unknown fields; resolution limits; the gripper; the
    /// part's poses and solid; each obstacle's name, pose and solid; the robot's base pose,
    /// joint values and that the URDF file exists (it is not parsed); the feature pairs.
    /// A part with no feature pair that fits the gripper is an error
    /// ([`SceneError::PartTooWide`]), as is an explicit `features` pair that is not a fitting
    /// feature pair ([`SceneError::InvalidFeatures`]): a loaded scene always has at least one
    /// candidate pair.
    ///
    /// # Errors
    /// Any [`SceneError`].
    #[allow(clippy::should_implement_trait)]
    pub fn from_str(text: &str, path: impl AsRef<Path>) -> Result<Scene, SceneError> {
        Scene::from_str_with(text, path, LoadOptions::default())
    }

    /// [`Scene::from_str`] with options (a progress callback for the long steps).
    ///
    /// # Errors
    /// Any [`SceneError`].
    pub fn from_str_with(
        text: &str,
        path: impl AsRef<Path>,
        options: LoadOptions<'_>,
    ) -> Result<Scene, SceneError> {
        let path = path.as_ref();
        let start = Instant::now();
        let file: SceneFile = parse(text, path)?;
        Scene::from_file(file, path, options, start)
    }

    /// A scene from any self-describing serde value with the RON file's schema (e.g. JSON, or a
    /// Python dict through a serde bridge): structs as maps (`{"name": ..., "part": {...}}`),
    /// enum variants externally tagged (`{"Box": {"size": [0.1, 0.1, 0.1]}}`,
    /// `{"Rpy": [0, 0, 1.57]}`, `{"File": "../meshes/l-block.obj"}`, `"Table"`), tuples and
    /// arrays as sequences, `Option`s as null or the value. `path` labels messages and is the
    /// base for relative paths, as the file's path is for [`Scene::from_str`]; the checks are
    /// the same. A value that does not fit the schema is a [`SceneError::Value`] naming the
    /// field (`part.pickup.translation`).
    ///
    /// ```
    /// use handey_scene::{Scene, SceneError};
    /// let json = r#"{
    ///     "name": "block",
    ///     "part": {"name": "block", "shape": {"Box": {"size": [0.03, 0.04, 0.05]}},
    ///              "pickup": {"translation": [0.5, 0.1, 0.025]},
    ///              "putdown": {"translation": [0.5, -0.1, 0.025], "rotation": {"Rpy": [0, 0, 1.57]}}},
    ///     "robot": {"urdf": "../robots/puma560.urdf"},
    ///     "gripper": {"File": "../grippers/parallel-jaw.ron"},
    ///     "resolution": {"cell": 0.002, "theta_slices": 16}
    /// }"#;
    /// // Relative paths are resolved against the label's folder, as against a scene file's.
    /// let label = "../../fixtures/scenes/block.json";
    /// let scene = Scene::from_deserializer(&mut serde_json::Deserializer::from_str(json), label)?;
    /// assert_eq!(scene.part.name, "block");
    /// let bad = json.replace("[0.5, 0.1, 0.025]", "[0.5, 0.1]");
    /// let e = Scene::from_deserializer(&mut serde_json::Deserializer::from_str(&bad), label);
    /// assert!(matches!(&e, Err(SceneError::Value { field, .. }) if field == "part.pickup.translation"));
    /// # Ok::<(), SceneError>(())
    /// ```
    ///
    /// # Errors
    /// [`SceneError::Value`], or any error of [`Scene::from_str`] after the parse.
    pub fn from_deserializer<'de, D>(value: D, path: impl AsRef<Path>) -> Result<Scene, SceneError>
    where
        D: serde::Deserializer<'de>,
    {
        let path = path.as_ref();
        let start = Instant::now();
        let file: SceneFile = serde_path_to_error::deserialize(value).map_err(|e| {
            let field = e.path().to_string();
            SceneError::Value {
                path: path.to_path_buf(),
                field: if field == "." { String::new() } else { field },
                message: e.into_inner().to_string(),
            }
        })?;
        Scene::from_file(file, path, LoadOptions::default(), start)
    }

    /// The files a scene file reads, without building its solids: the scene file itself, the
    /// mesh files of the part and the obstacles, the gripper file (when not inline), the URDF
    /// and the URDF's OPW override `<robot>.opw.ron` when it exists, each resolved as loading
    /// resolves it and listed once, in that order. What a rerun compares to know its inputs are
    /// unchanged (`handey batch`).
    ///
    /// # Errors
    /// [`SceneError::Io`] or [`SceneError::Parse`] of the scene file.
    pub fn input_files(path: impl AsRef<Path>) -> Result<Vec<PathBuf>, SceneError> {
        let path = path.as_ref();
        let text = read_text(path, read::MAX_SCENE_FILE_BYTES, "scene file")?;
        let file: SceneFile = parse(&text, path)?;
        let mut files = vec![path.to_path_buf()];
        let shapes =
            std::iter::once(&file.part.shape).chain(file.obstacles.iter().map(|o| &o.shape));
        for shape in shapes {
            if let Shape::File(f) = shape {
                files.push(resolve(path, &f.path));
            }
        }
        if let GripperSource::File(g) = &file.gripper {
            files.push(resolve(path, g));
        }
        let urdf = resolve(path, &file.robot.urdf);
        let opw = urdf.with_extension("opw.ron");
        files.push(urdf);
        if opw.is_file() {
            files.push(opw);
        }
        let mut seen = BTreeSet::new();
        files.retain(|f| seen.insert(f.clone()));
        Ok(files)
    }

    /// The checks and solid building of a parsed scene file (shared by every entry).
    fn from_file(
        file: SceneFile,
        path: &Path,
        mut options: LoadOptions<'_>,
        start: Instant,
    ) -> Result<Scene, SceneError> {
        let mut since = Instant::now();
        let mut stats = LoadStats::default();
        let mut warnings = Vec::new();
        let mut no_progress = |_: &Progress<'_>| {};
        let progress: &mut dyn FnMut(&Progress<'_>) = match options.progress.as_mut() {
            Some(p) => *p,
            None => &mut no_progress,
        };
        if file.obstacles.len() > MAX_OBSTACLES {
            return Err(SceneError::TooManyObstacles {
                path: path.to_path_buf(),
                count: file.obstacles.len(),
                limit: MAX_OBSTACLES,
            });
        }
        let meshes = file.meshes;
        if !(meshes.flatness.is_finite() && meshes.flatness >= 0.0) {
            return Err(SceneError::InvalidShape {
                path: path.to_path_buf(),
                object: "meshes".into(),
                field: "flatness".into(),
                message: format!(
                    "flatness {} m must be a finite non-negative length",
                    bounded_number(meshes.flatness)
                ),
            });
        }
        stats.push("scene", "parse", &mut since);
        let mut triangles = 0usize;
        let mut build = |shape: &Shape,
                         name: &str,
                         stats: &mut LoadStats,
                         since: &mut Instant|
         -> Result<Polyhedron, SceneError> {
            let (solid, report) = shape.build_with(path, name, &meshes, progress)?;
            triangles = triangles.saturating_add(solid.surface_triangles().len());
            if triangles > MAX_SCENE_TRIANGLES {
                return Err(SceneError::SceneTooLarge {
                    path: path.to_path_buf(),
                    object: name.to_string(),
                    triangles,
                    limit: MAX_SCENE_TRIANGLES,
                });
            }
            match report {
                Some(r) => {
                    let mesh = match shape {
                        Shape::File(f) => resolve(path, &f.path),
                        _ => path.to_path_buf(),
                    };
                    warnings.extend(
                        r.warnings
                            .iter()
                            .map(|w| format!("{}: object `{name}`: {w}", mesh.display())),
                    );
                    stats.steps.extend(r.steps);
                    *since = Instant::now();
                }
                None => stats.push(name, "shape", since),
            }
            Ok(solid)
        };

        let resolution = file.resolution;
        let cell = resolution.cell;
        if !cell.is_finite() || !(MIN_CELL..=MAX_CELL).contains(&cell) {
            return Err(SceneError::InvalidResolution {
                path: path.to_path_buf(),
                field: "cell".into(),
                value: cell,
                message: format!("cell size must lie in [{MIN_CELL}, {MAX_CELL}] m"),
            });
        }
        if !(1..=MAX_THETA_SLICES).contains(&resolution.theta_slices) {
            return Err(SceneError::InvalidResolution {
                path: path.to_path_buf(),
                field: "theta_slices".into(),
                value: f64::from(resolution.theta_slices),
                message: format!("theta_slices must lie in 1..={MAX_THETA_SLICES}"),
            });
        }

        let gripper = match &file.gripper {
            GripperSource::File(g) => Gripper::load(&resolve(path, g))?,
            GripperSource::Inline(g) => {
                g.validate(path)?;
                *g
            }
        };

        stats.push("gripper", "check", &mut since);
        let mut names = BTreeSet::new();
        let pf = file.part;
        names.insert(pf.name.clone());
        let mut pickup = pf.pickup;
        pickup.validate(path, &pf.name, "pickup")?;
        let mut putdown = pf.putdown;
        putdown.validate(path, &pf.name, "putdown")?;
        let solid = build(&pf.shape, &pf.name, &mut stats, &mut since)?;
        let part = Part {
            name: pf.name,
            shape: pf.shape,
            solid,
            pickup,
            putdown,
        };

        let mut obstacles = Vec::with_capacity(file.obstacles.len());
        for o in file.obstacles {
            if !names.insert(o.name.clone()) {
                return Err(SceneError::DuplicateName {
                    path: path.to_path_buf(),
                    object: o.name,
                });
            }
            let mut pose = o.pose;
            pose.validate(path, &o.name, "pose")?;
            let solid = build(&o.shape, &o.name, &mut stats, &mut since)?;
            obstacles.push(SceneObject {
                name: o.name,
                shape: o.shape,
                solid,
                pose_world_object: pose,
                role: o.role,
            });
        }

        let rf = file.robot;
        let mut base = rf.base;
        base.validate(path, "robot", "base")?;
        check_joints(&rf.start, path, "start")?;
        check_joints(&rf.final_, path, "final")?;
        check_limits(&rf.limits, path)?;
        let urdf = resolve(path, &rf.urdf);
        if !urdf.is_file() {
            return Err(SceneError::MissingUrdf {
                path: path.to_path_buf(),
                urdf,
            });
        }
        let robot = Robot {
            urdf,
            base,
            start: rf.start,
            final_: rf.final_,
            limits: rf.limits,
        };

        stats.push("robot", "check", &mut since);
        let feature_pairs = match file.features {
            Some((a, b)) => {
                let invalid = |message: String| SceneError::InvalidFeatures {
                    path: path.to_path_buf(),
                    object: part.name.clone(),
                    face_a: a,
                    face_b: b,
                    message,
                };
                let pair = FeaturePair::from_faces(&part.solid, a, b).map_err(invalid)?;
                if !gripper.fits(pair.distance) {
                    return Err(invalid(format!(
                        "they are {} m apart, but distance + 2 × clearance ({} m) must not exceed max_opening ({} m)",
                        pair.distance, gripper.clearance, gripper.max_opening
                    )));
                }
                vec![pair]
            }
            None => {
                let pairs = enumerate_feature_pairs(&part.solid, &gripper);
                if pairs.is_empty() {
                    let narrowest = narrowest_pair_distance(&part.solid, &gripper);
                    if !narrowest.is_finite() {
                        let (lo, hi) = crate::polyhedron::bounds(part.solid.vertices());
                        return Err(SceneError::NoOppositeFaces {
                            path: path.to_path_buf(),
                            object: part.name.clone(),
                            extent: (hi - lo).to_array(),
                            min_overlap: crate::MIN_OVERLAP_AREA,
                        });
                    }
                    return Err(SceneError::PartTooWide {
                        path: path.to_path_buf(),
                        object: part.name.clone(),
                        narrowest,
                        max_opening: gripper.max_opening,
                        clearance: gripper.clearance,
                    });
                }
                pairs
            }
        };

        stats.push(&part.name, "features", &mut since);
        stats.total_ms = start.elapsed().as_secs_f64() * 1e3;
        Ok(Scene {
            meshes,
            warnings,
            load_stats: stats,
            name: file.name,
            path: path.to_path_buf(),
            part,
            obstacles,
            robot,
            gripper,
            resolution,
            features: file.features,
            feature_pairs,
        })
    }

    /// The first obstacle with [`Role::Table`], if any.
    pub fn table(&self) -> Option<&SceneObject> {
        self.obstacles.iter().find(|o| o.role == Role::Table)
    }

    /// The best candidate feature pair (the list is never empty for a loaded scene).
    pub fn best_feature_pair(&self) -> Option<&FeaturePair> {
        self.feature_pairs.first()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn empty_file_says_so() {
        for text in ["", "  \n\t\n"] {
            let e = Scene::from_str(text, "empty.ron").unwrap_err();
            assert!(matches!(
                &e,
                SceneError::Parse {
                    line: 1,
                    col: 1,
                    ..
                }
            ));
            assert!(
                e.to_string()
                    .starts_with("empty.ron:1:1: the file is empty"),
                "{e}"
            );
        }
    }

    #[test]
    fn truncated_file_says_so() {
        let full = "Gripper(finger: (thickness: 0.008, width: 0.012, length: 0.03),\n  body: (0.10, 0.04, 0.05), flange: (0.06, 0.06, 0.015), max_opening: 0.085, clearance: 0.008)";
        assert!(Gripper::from_str_at(full, Path::new("g.ron")).is_ok());
        for cut in [20, 40, 70, 100, full.len() - 1] {
            let e = Gripper::from_str_at(&full[..cut], Path::new("g.ron")).unwrap_err();
            assert!(e.to_string().contains("looks truncated"), "cut {cut}: {e}");
        }
        // An error before the end is not called a truncation.
        let e =
            Gripper::from_str_at(&full.replace("0.012", "\"x\""), Path::new("g.ron")).unwrap_err();
        assert!(!e.to_string().contains("truncated"), "{e}");
    }

    /// fig6's scene text with `extra` added to its robot section.
    fn fig6_with_robot(extra: &str) -> Result<Scene, SceneError> {
        let path = Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/scenes/fig6-sample.ron"
        ));
        let text = std::fs::read_to_string(path).unwrap();
        let base = "base: (translation: (0.0, 0.0, -0.6718)),";
        assert!(text.contains(base));
        Scene::from_str(&text.replace(base, &format!("{base} {extra}")), path)
    }

    #[test]
    fn robot_limits_are_optional_and_checked() {
        assert_eq!(fig6_with_robot("").unwrap().robot.limits, None);
        let s = fig6_with_robot(
            "limits: Some((velocity: Some((1.0, 1.0, 1.5, 2.0, 2.0, 3.0)), acceleration: None)),",
        )
        .unwrap();
        let l = s.robot.limits.unwrap();
        assert_eq!(l.velocity, Some([1.0, 1.0, 1.5, 2.0, 2.0, 3.0]));
        assert_eq!(l.acceleration, None);
        let s =
            fig6_with_robot("limits: Some((acceleration: Some((4.0, 4.0, 4.0, 8.0, 8.0, 8.0)))),")
                .unwrap();
        assert_eq!(s.robot.limits.unwrap().velocity, None);
        let e = fig6_with_robot("limits: Some((velocity: Some((1.0, 1.0, 0.0, 2.0, 2.0, 3.0)))),")
            .unwrap_err();
        assert!(
            e.to_string().contains("limits.velocity[2]") && e.to_string().contains("positive"),
            "{e}"
        );
        let e = fig6_with_robot("limits: Some((jerk: Some((1.0, 1.0, 1.0, 1.0, 1.0, 1.0)))),")
            .unwrap_err();
        assert!(matches!(e, SceneError::Parse { .. }), "{e}");
    }
}
