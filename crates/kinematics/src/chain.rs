//! The URDF kinematic chain: six revolute joints from the root to the tip link, their limits,
//! link frames and collision shapes (primitives, and meshes as convex hulls).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DAffine3, DQuat, DVec3, EulerRot};
use parry3d_f64::shape::SharedShape;

use crate::error::{KinematicsError, Result};
use crate::mesh::{MeshHull, extension, hull_of_stl};
use crate::packages::{MeshUri, PackagePath, classify, resolve_file};
use crate::tree::{IgnoredBranch, JointRole, Tree, kind_name, role};

/// Lower and upper limits of the six joints, radians (inclusive).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lower limit of each joint.
    pub lower: [f64; 6],
    /// Upper limit of each joint.
    pub upper: [f64; 6],
}

impl JointLimits {
    /// Whether every joint value lies within its limits.
    pub fn contains(&self, q: &[f64; 6]) -> bool {
        (0..6).all(|i| q[i] >= self.lower[i] && q[i] <= self.upper[i])
    }

    /// Whether joint `i` at value `q` has a representative `q + 2πk` within its limits.
    pub fn admits(&self, i: usize, q: f64) -> bool {
        match (self.lower.get(i), self.upper.get(i)) {
            (Some(&lo), Some(&hi)) => {
                if hi - lo >= std::f64::consts::TAU {
                    return q.is_finite();
                }
                // The smallest representative at or above `lo`.
                let r = lo + (q - lo).rem_euclid(std::f64::consts::TAU);
                r <= hi
            }
            _ => false,
        }
    }

    /// Joint `i` at value `q` moved by 2πk into its limits (as [`JointLimits::wrap_into`]).
    pub fn wrap_joint_into(&self, i: usize, q: f64) -> Option<f64> {
        wrap_joint(q, *self.lower.get(i)?, *self.upper.get(i)?)
    }

    /// Brings every joint value into its limits by adding multiples of 2π (a revolute joint at
    /// `q` and at `q + 2π` is the same pose). Where the limits span more than 2π, the
    /// representative nearest the middle of the range is chosen. `None` if some joint has no
    /// representative within its limits.
    pub fn wrap_into(&self, q: &[f64; 6]) -> Option<[f64; 6]> {
        let mut out = [0.0; 6];
        for (i, slot) in out.iter_mut().enumerate() {
            *slot = wrap_joint(q[i], self.lower[i], self.upper[i])?;
        }
        Some(out)
    }
}

/// The representative of `q + 2πk` within `[lower, upper]` nearest the range's middle.
fn wrap_joint(q: f64, lower: f64, upper: f64) -> Option<f64> {
    use std::f64::consts::TAU;
    if !q.is_finite() {
        return None;
    }
    let middle = 0.5 * (lower + upper);
    let k0 = ((middle - q) / TAU).round();
    let mut best: Option<f64> = None;
    for dk in [-1.0, 0.0, 1.0] {
        let candidate = q + (k0 + dk) * TAU;
        if candidate >= lower && candidate <= upper {
            let better = best.is_none_or(|b| (candidate - middle).abs() < (b - middle).abs());
            if better {
                best = Some(candidate);
            }
        }
    }
    best
}

/// Geometry of one collision shape, in the shape's own frame (URDF convention: cylinders and
/// capsules along their local z axis, centred on the origin).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ShapeGeometry {
    /// A box with the given half extents along x, y, z.
    Box {
        /// Half extents, metres.
        half_extents: DVec3,
    },
    /// A cylinder along z.
    Cylinder {
        /// Radius, metres.
        radius: f64,
        /// Half the length along z, metres.
        half_length: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius, metres.
        radius: f64,
    },
    /// A capsule along z (`half_length` is the half distance between the cap centres).
    Capsule {
        /// Radius, metres.
        radius: f64,
        /// Half the length of the straight part along z, metres.
        half_length: f64,
    },
}

/// One collision shape of a link: the URDF `<collision>` geometry and where it sits.
///
/// Primitives (`<box>`, `<cylinder>`, `<sphere>`, `<capsule>`) are kept exact. A `<mesh>` is
/// replaced by the convex hull of its vertices (conservative for collisions: the hull contains
/// the mesh): [`LinkShape::shape`] is the hull, [`LinkShape::mesh`] says where it came from,
/// and [`LinkShape::geometry`] is the hull's bounding box (a `Box` centred on the shape frame),
/// so that code reading only `geometry` sees a shape that contains the hull.
#[derive(Clone)]
pub struct LinkShape {
    /// The geometry in its own frame (URDF convention); for a mesh, the box bounding its hull.
    pub geometry: ShapeGeometry,
    /// Link ← shape (the URDF `<collision><origin>`, folded through fixed joints; for a mesh,
    /// moved on to the centre of the hull's bounding box).
    pub pose_link_shape: DAffine3,
    /// The same shape as a parry3d-f64 shape, in parry's convention (cylinders along parry's y
    /// axis); place it with [`LinkShape::parry_pose_link_shape`]. For a mesh, its convex hull.
    pub shape: SharedShape,
    /// For a mesh: the file, scale and hull (`None` for primitives).
    pub mesh: Option<Arc<MeshHull>>,
    /// The URDF link the shape belongs to (a fixed side link folded into this link frame keeps
    /// its own name here).
    pub urdf_link: String,
}

impl std::fmt::Debug for LinkShape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LinkShape")
            .field("geometry", &self.geometry)
            .field("pose_link_shape", &self.pose_link_shape)
            .field("urdf_link", &self.urdf_link)
            .field("mesh", &self.mesh.as_ref().map(|m| &m.file))
            .finish_non_exhaustive()
    }
}

impl LinkShape {
    /// Link ← parry shape frame, as a parry pose: [`Self::pose_link_shape`], followed for
    /// cylinders by the rotation taking parry's y axis onto the URDF's z axis.
    pub fn parry_pose_link_shape(&self) -> parry3d_f64::math::Pose {
        affine_to_parry(&self.pose_link_parry_shape())
    }

    /// Link ← parry shape frame as an affine transform (parry's cylinders run along y).
    fn pose_link_parry_shape(&self) -> DAffine3 {
        match self.geometry {
            ShapeGeometry::Cylinder { .. } => {
                self.pose_link_shape * DAffine3::from_rotation_x(std::f64::consts::FRAC_PI_2)
            }
            _ => self.pose_link_shape,
        }
    }

    /// A sphere containing the shape, in the link frame: (centre, radius). A cheap first test
    /// before an exact one: place the centre with world ← link, no parry pose needed.
    pub fn bounding_sphere_link(&self) -> (DVec3, f64) {
        let sphere = self.shape.compute_local_bounding_sphere();
        (
            self.pose_link_parry_shape()
                .transform_point3(sphere.center()),
            sphere.radius(),
        )
    }

    /// World ← parry shape frame, given world ← link (e.g. from [`Chain::link_poses`]).
    pub fn parry_pose_world_shape(&self, pose_world_link: &DAffine3) -> parry3d_f64::math::Pose {
        // One rotation-to-quaternion conversion per call (the composition is done on matrices).
        affine_to_parry(&(*pose_world_link * self.pose_link_parry_shape()))
    }
}

/// Converts a rigid `DAffine3` to a parry pose (the rotation part is assumed orthonormal); the
/// crate's own conversion for its link shapes (`handey_world::affine_to_parry` is the public one).
fn affine_to_parry(pose: &DAffine3) -> parry3d_f64::math::Pose {
    parry3d_f64::math::Pose::from_parts(
        pose.translation,
        DQuat::from_mat3(&pose.matrix3).normalize(),
    )
}

/// Velocity and effort limits of the six joints, from the URDF `<limit velocity effort>`.
///
/// `None` where the URDF gives none or gives 0 (a continuous joint without `<limit>`, or
/// ROS-Industrial's `effort="0"`): 0 is not a usable limit, and callers that need one (e.g.
/// trajectory timing) must say so rather than divide by it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointMotionLimits {
    /// Velocity limit of each joint, rad/s.
    pub velocity: [Option<f64>; 6],
    /// Effort limit of each joint, N·m.
    pub effort: [Option<f64>; 6],
}

/// The seventh joint of a 7-joint arm held at one value: loaded as a fixed joint, which makes
/// the arm a 6-joint one (see [`Chain::locked_joint`]).
#[derive(Clone, Debug, PartialEq)]
pub struct JointLock {
    /// The joint's URDF name, checked when given (it must be the chain's seventh actuated
    /// joint); `None` takes the seventh, whatever its name.
    pub joint: Option<String>,
    /// Its value, radians (within its limits).
    pub value: f64,
}

/// The last actuated joint of a chain held at a value ([`UrdfOptions::lock`]), with what the
/// whole chain looked like: the frames an analytic model of the unlocked arm needs.
#[derive(Clone, Debug, PartialEq)]
pub struct LockedJoint {
    /// The joint's URDF name.
    pub joint: String,
    /// The value it is held at, radians.
    pub value: f64,
    /// Link i ← joint i+1 frame at zero, for every actuated joint, the locked one last.
    pub joint_origins: Vec<DAffine3>,
    /// Unit joint axes in their joint frames.
    pub axes: Vec<DVec3>,
    /// The last link (moved by the locked joint) ← flange.
    pub pose_last_flange: DAffine3,
    /// Lower limits of every joint, the locked one last.
    pub lower: Vec<f64>,
    /// Upper limits of every joint.
    pub upper: Vec<f64>,
}

/// How a URDF is loaded: where `package://` packages are looked for and which link ends the
/// chain.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct UrdfOptions {
    /// Folders searched for `package://` packages, in order, before those of
    /// [`UrdfOptions::ros_package_path`] (the CLI's `--package-path`).
    pub package_path: Vec<PathBuf>,
    /// A `ROS_PACKAGE_PATH` value (colon-separated folders). [`UrdfOptions::from_environment`]
    /// takes it from the environment; `None` searches only [`UrdfOptions::package_path`].
    pub ros_package_path: Option<String>,
    /// The link that ends the chain (its frame is the flange). `None`: the default rule (the
    /// end of the longest chain of revolute joints from the root, then a fixed tail such as
    /// `tool0`; see [`Chain`]).
    pub tip_link: Option<String>,
    /// The last actuated joint of the chain held at a value (a 7-joint arm driven as six).
    pub lock: Option<JointLock>,
}

impl UrdfOptions {
    /// No explicit folders, no tip link, `ROS_PACKAGE_PATH` from the environment.
    pub fn from_environment() -> Self {
        Self {
            ros_package_path: std::env::var("ROS_PACKAGE_PATH").ok(),
            ..Self::default()
        }
    }

    /// The package search path these options describe.
    pub fn package_search_path(&self) -> PackagePath {
        PackagePath::new(&self.package_path, self.ros_package_path.as_deref())
    }
}

/// A serial chain of six revolute joints loaded from a URDF.
///
/// The URDF may be a tree: the chain is the path from the root link to the tip link (named in
/// [`UrdfOptions::tip_link`], or by default the end of the path from the root with the most
/// revolute/continuous joints, ties going to the path whose joints come first in the file,
/// followed by `tool0` if it hangs below through fixed joints, else by the unbranched run of
/// fixed joints after it). Link frames are numbered 0..=6: link 0 is the URDF's root (the robot
/// base), link `i` the link moved by joint `i`. Fixed joints are folded into the moving link
/// before them, and so are fixed side branches (ROS-Industrial's `base`, `flange`, a rigid
/// gripper body), their collision shapes included; the fixed tail up to the tip link becomes
/// the flange frame. Branches off the chain that hold an actuated joint (gripper fingers, a
/// second arm) are left out and listed ([`Chain::ignored_branches`], [`Chain::ignored_note`]).
#[derive(Clone, Debug)]
pub struct Chain {
    robot_name: String,
    source: String,
    link_names: [String; 7],
    joint_names: [String; 6],
    /// Link i ← joint i+1 frame at joint value zero (fixed joints folded in).
    joint_origins: [DAffine3; 6],
    /// Unit joint axes in their joint frames.
    axes: [DVec3; 6],
    limits: JointLimits,
    motion_limits: JointMotionLimits,
    /// Link 6 ← flange.
    pose_link6_flange: DAffine3,
    tip_link: String,
    shapes: [Vec<LinkShape>; 7],
    ignored: Vec<IgnoredBranch>,
    locked: Option<LockedJoint>,
    urdf_hash: u64,
}

impl Chain {
    /// Loads a chain from a URDF file, resolving `package://` URIs through `ROS_PACKAGE_PATH`
    /// ([`UrdfOptions::from_environment`]) and relative mesh paths against the URDF's folder.
    ///
    /// # Errors
    /// As [`Chain::from_urdf_file_with`].
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Self> {
        Self::from_urdf_file_with(path, &UrdfOptions::from_environment())
    }

    /// Loads a chain from a URDF file with explicit options.
    ///
    /// # Errors
    /// As [`Chain::from_urdf_str_with`], plus [`KinematicsError::Io`] when the file cannot be
    /// read.
    pub fn from_urdf_file_with(path: impl AsRef<Path>, options: &UrdfOptions) -> Result<Self> {
        let path = path.as_ref();
        let text =
            crate::read::read_text_capped(path, crate::read::MAX_URDF_FILE_BYTES, "URDF file")
                .map_err(|source| KinematicsError::Io {
                    path: path.to_path_buf(),
                    action: "read",
                    source,
                })?;
        Self::from_urdf_str_with(&text, &path.display().to_string(), path.parent(), options)
    }

    /// Parses a chain from URDF text; `source` names it in error messages. Relative mesh paths
    /// are taken relative to the working directory; `ROS_PACKAGE_PATH` is read from the
    /// environment.
    ///
    /// # Errors
    /// As [`Chain::from_urdf_str_with`].
    pub fn from_urdf_str(text: &str, source: &str) -> Result<Self> {
        Self::from_urdf_str_with(text, source, None, &UrdfOptions::from_environment())
    }

    /// Parses a chain from URDF text; `source` names it in error messages, `urdf_dir` is the
    /// folder relative mesh paths start from (`None`: the working directory).
    ///
    /// # Errors
    /// Refuses links and joints that do not form one tree, a chain from the root to the tip
    /// with other than six revolute/continuous joints (naming them) or through a prismatic or
    /// other joint, a tip link that does not exist, links referenced but not defined,
    /// non-finite numbers, zero axes, revolute joints without `<limit>` or with
    /// `lower >= upper`, and collision meshes that cannot be found
    /// ([`KinematicsError::PackageNotFound`], [`KinematicsError::MeshFile`]), are not STL
    /// ([`KinematicsError::MeshFormat`]) or have no volume.
    pub fn from_urdf_str_with(
        text: &str,
        source: &str,
        urdf_dir: Option<&Path>,
        options: &UrdfOptions,
    ) -> Result<Self> {
        // urdf-rs (through RustyXML) panics on some malformed XML, e.g. an attribute written
        // `effort="0":velocity="1"` ("No namespace prefix bound", found by the fuzz target
        // `urdf_from_str`): that is a parse error of this file, not a crash of handey.
        // Well-formed XML first (xml-rs, strict and namespace-aware), so that such input
        // never reaches urdf-rs; the panic is still caught should another one slip through.
        for event in xml::reader::EventReader::from_str(text) {
            if let Err(e) = event {
                return Err(KinematicsError::UrdfParse {
                    urdf: source.to_string(),
                    message: format!("malformed XML: {e}"),
                });
            }
        }
        let parsed = std::panic::catch_unwind(|| urdf_rs::read_from_string(text));
        let robot = match parsed {
            Ok(result) => result.map_err(|e| KinematicsError::UrdfParse {
                urdf: source.to_string(),
                message: e.to_string(),
            })?,
            Err(panic) => {
                let what = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "the XML parser failed".to_string());
                return Err(KinematicsError::UrdfParse {
                    urdf: source.to_string(),
                    message: format!(
                        "malformed XML ({what}); check the file's tags and attributes"
                    ),
                });
            }
        };
        let loader = Loader {
            source,
            urdf_dir,
            packages: options.package_search_path(),
        };
        build_chain(
            &robot,
            &loader,
            options.tip_link.as_deref(),
            options.lock.as_ref(),
            fnv1a(text.as_bytes()),
        )
    }

    /// The robot's name from the URDF `<robot name>`.
    pub fn robot_name(&self) -> &str {
        &self.robot_name
    }

    /// The name used for this chain in messages (usually the file path).
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Link names, base first (the links moved by each joint; see [`Chain::tip_link`] for the
    /// flange's link).
    pub fn link_names(&self) -> &[String; 7] {
        &self.link_names
    }

    /// Names of the six actuated joints.
    pub fn joint_names(&self) -> &[String; 6] {
        &self.joint_names
    }

    /// The URDF link whose frame is the flange (e.g. `tool0`; link 6 itself when the chain has
    /// no fixed tail).
    pub fn tip_link(&self) -> &str {
        &self.tip_link
    }

    /// The joint limits.
    pub fn joint_limits(&self) -> &JointLimits {
        &self.limits
    }

    /// The joints' velocity and effort limits.
    pub fn motion_limits(&self) -> &JointMotionLimits {
        &self.motion_limits
    }

    /// Branches off the chain that hold an actuated joint, left out of the model.
    pub fn ignored_branches(&self) -> &[IgnoredBranch] {
        &self.ignored
    }

    /// Names of every link left out of the model (of all [`Chain::ignored_branches`]).
    pub fn ignored_links(&self) -> Vec<&str> {
        self.ignored
            .iter()
            .flat_map(|b| b.links.iter().map(String::as_str))
            .collect()
    }

    /// A line for the user when links were left out, e.g. "ignored 2 links off the chain (not
    /// modelled, no collision checks): finger_l, finger_r (from prismatic joint 'finger_l_joint'
    /// on 'hand')"; `None` when nothing was.
    pub fn ignored_note(&self) -> Option<String> {
        if self.ignored.is_empty() {
            return None;
        }
        let parts: Vec<String> = self
            .ignored
            .iter()
            .map(|b| {
                format!(
                    "{} (from {} joint '{}' on '{}')",
                    b.links.join(", "),
                    b.kind,
                    b.joint,
                    b.parent
                )
            })
            .collect();
        let n: usize = self.ignored.iter().map(|b| b.links.len()).sum();
        Some(format!(
            "{}: ignored {n} link{} off the chain from '{}' to '{}' (not modelled, no collision checks): {}",
            self.source,
            if n == 1 { "" } else { "s" },
            self.link_names[0],
            self.tip_link,
            parts.join("; ")
        ))
    }

    /// Hash (FNV-1a, 64 bit) of the URDF text.
    pub fn urdf_hash(&self) -> u64 {
        self.urdf_hash
    }

    /// Base ← each link frame (index 0 is the base itself, the identity).
    pub fn link_poses(&self, q: &[f64; 6]) -> [DAffine3; 7] {
        let mut poses = [DAffine3::IDENTITY; 7];
        let mut pose = DAffine3::IDENTITY;
        for i in 0..6 {
            pose = pose * self.joint_origins[i] * DAffine3::from_axis_angle(self.axes[i], q[i]);
            poses[i + 1] = pose;
        }
        poses
    }

    /// World ← each link frame, given world ← base.
    pub fn link_poses_world(&self, pose_world_base: &DAffine3, q: &[f64; 6]) -> [DAffine3; 7] {
        self.link_poses(q).map(|p| *pose_world_base * p)
    }

    /// Base ← flange (the tip link's frame, after any fixed tail such as `tool0`).
    pub fn fk(&self, q: &[f64; 6]) -> DAffine3 {
        let mut pose = DAffine3::IDENTITY;
        for (i, &qi) in q.iter().enumerate() {
            pose = pose * self.joint_origins[i] * DAffine3::from_axis_angle(self.axes[i], qi);
        }
        pose * self.pose_link6_flange
    }

    /// Link 6 ← flange (identity unless the URDF has a fixed tail after joint 6, or a locked
    /// joint 7).
    pub fn pose_link6_flange(&self) -> DAffine3 {
        self.pose_link6_flange
    }

    /// The locked seventh joint, when the chain was loaded with [`UrdfOptions::lock`].
    pub fn locked_joint(&self) -> Option<&LockedJoint> {
        self.locked.as_ref()
    }

    /// Collision shapes per link frame (index as in [`Chain::link_poses`]).
    pub fn link_collision_shapes(&self) -> &[Vec<LinkShape>; 7] {
        &self.shapes
    }

    /// The unit axis of each joint in its own frame: joint `i`'s axis in the base frame is this
    /// vector turned by link `i + 1`'s pose ([`Chain::link_poses`]), through that frame's
    /// origin (as [`Chain::joint_axes`] gives it).
    pub fn joint_axes_local(&self) -> [DVec3; 6] {
        self.axes
    }

    /// Joint axes in the base frame at configuration `q`: (a point on the axis, unit direction).
    pub fn joint_axes(&self, q: &[f64; 6]) -> [(DVec3, DVec3); 6] {
        let poses = self.link_poses(q);
        std::array::from_fn(|i| {
            let frame = poses[i] * self.joint_origins[i];
            (frame.translation, frame.transform_vector3(self.axes[i]))
        })
    }

    /// The point where the axes of joints 4, 5 and 6 meet, at configuration `q`, and the largest
    /// distance of that point from any of the three axes (0 for a spherical wrist).
    pub fn wrist_axes_meeting_point(&self, q: &[f64; 6]) -> (DVec3, f64) {
        let axes = self.joint_axes(q);
        let (p4, d4) = axes[3];
        let (p5, d5) = axes[4];
        let (p6, d6) = axes[5];
        let Some(point) =
            closest_midpoint(p4, d4, p5, d5).or_else(|| closest_midpoint(p5, d5, p6, d6))
        else {
            return (p5, f64::INFINITY);
        };
        let gap = [(p4, d4), (p5, d5), (p6, d6)]
            .iter()
            .map(|&(p, d)| distance_to_line(point, p, d))
            .fold(0.0, f64::max);
        (point, gap)
    }
}

/// Midpoint of the closest points of two lines; `None` if they are parallel.
pub(crate) fn closest_midpoint(p1: DVec3, d1: DVec3, p2: DVec3, d2: DVec3) -> Option<DVec3> {
    let w = p1 - p2;
    let b = d1.dot(d2);
    let denom = 1.0 - b * b;
    if denom < 1e-12 {
        return None;
    }
    let d = d1.dot(w);
    let e = d2.dot(w);
    let s = (b * e - d) / denom;
    let t = (e - b * d) / denom;
    Some(0.5 * ((p1 + s * d1) + (p2 + t * d2)))
}

pub(crate) fn distance_to_line(x: DVec3, p: DVec3, d: DVec3) -> f64 {
    (x - p).cross(d).length()
}

/// FNV-1a hash, 64 bit: stable across platforms and releases (used in table headers).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        hash ^= u64::from(b);
        hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
    hash
}

/// What loading needs besides the URDF: its name, its folder and the package search path.
struct Loader<'a> {
    source: &'a str,
    urdf_dir: Option<&'a Path>,
    packages: PackagePath,
}

fn urdf_pose(
    pose: &urdf_rs::Pose,
    source: &str,
    element: &'static str,
    name: &str,
) -> Result<DAffine3> {
    let [x, y, z] = pose.xyz.0;
    let [roll, pitch, yaw] = pose.rpy.0;
    for (field, values) in [
        ("origin xyz", [x, y, z]),
        ("origin rpy", [roll, pitch, yaw]),
    ] {
        if values.iter().any(|v| !v.is_finite()) {
            return Err(KinematicsError::BadNumber {
                urdf: source.to_string(),
                element,
                name: name.to_string(),
                field,
                value: format!("{values:?}"),
                expected: "finite numbers",
            });
        }
    }
    let rotation = DQuat::from_euler(EulerRot::ZYX, yaw, pitch, roll);
    Ok(DAffine3::from_rotation_translation(
        rotation,
        DVec3::new(x, y, z),
    ))
}

impl Loader<'_> {
    /// The file a mesh `filename` names.
    fn mesh_path(&self, link: &str, filename: &str) -> Result<PathBuf> {
        let uri = classify(filename).map_err(|message| KinematicsError::MeshUri {
            urdf: self.source.to_string(),
            link: link.to_string(),
            uri: filename.to_string(),
            message,
        })?;
        match uri {
            MeshUri::Package { package, rel } => match self.packages.find(package) {
                Some(folder) => Ok(folder.join(rel)),
                None => Err(KinematicsError::PackageNotFound {
                    urdf: self.source.to_string(),
                    link: link.to_string(),
                    uri: filename.to_string(),
                    package: package.to_string(),
                    searched: self.packages.folders().into(),
                }),
            },
            MeshUri::File(path) => Ok(resolve_file(path, self.urdf_dir)),
        }
    }

    /// The collision shapes of `link`, placed in its moving link's frame.
    fn link_shapes(
        &self,
        link: &urdf_rs::Link,
        pose_moving_link: &DAffine3,
    ) -> Result<Vec<LinkShape>> {
        let source = self.source;
        let mut out = Vec::new();
        for collision in &link.collision {
            let pose =
                *pose_moving_link * urdf_pose(&collision.origin, source, "link", &link.name)?;
            let bad = |field: &'static str, value: String| KinematicsError::BadNumber {
                urdf: source.to_string(),
                element: "link",
                name: link.name.clone(),
                field,
                value,
                expected: "finite and positive",
            };
            let positive = |v: f64| v.is_finite() && v > 0.0;
            let primitive = |geometry, shape| LinkShape {
                geometry,
                pose_link_shape: pose,
                shape,
                mesh: None,
                urdf_link: link.name.clone(),
            };
            let shape = match &collision.geometry {
                urdf_rs::Geometry::Box { size } => {
                    if !size.0.iter().all(|&v| positive(v)) {
                        return Err(bad("box size", format!("{:?}", size.0)));
                    }
                    let h = DVec3::from_array(size.0) * 0.5;
                    primitive(
                        ShapeGeometry::Box { half_extents: h },
                        SharedShape::cuboid(h.x, h.y, h.z),
                    )
                }
                urdf_rs::Geometry::Cylinder { radius, length } => {
                    if !positive(*radius) || !positive(*length) {
                        return Err(bad("cylinder radius/length", format!("{radius}/{length}")));
                    }
                    primitive(
                        ShapeGeometry::Cylinder {
                            radius: *radius,
                            half_length: 0.5 * length,
                        },
                        SharedShape::cylinder(0.5 * length, *radius),
                    )
                }
                urdf_rs::Geometry::Capsule { radius, length } => {
                    if !positive(*radius) || !positive(*length) {
                        return Err(bad("capsule radius/length", format!("{radius}/{length}")));
                    }
                    primitive(
                        ShapeGeometry::Capsule {
                            radius: *radius,
                            half_length: 0.5 * length,
                        },
                        SharedShape::capsule_z(0.5 * length, *radius),
                    )
                }
                urdf_rs::Geometry::Sphere { radius } => {
                    if !positive(*radius) {
                        return Err(bad("sphere radius", format!("{radius}")));
                    }
                    primitive(
                        ShapeGeometry::Sphere { radius: *radius },
                        SharedShape::ball(*radius),
                    )
                }
                urdf_rs::Geometry::Mesh { filename, scale } => {
                    let scale = scale.map_or(DVec3::ONE, |s| DVec3::from_array(s.0));
                    if !scale.is_finite() || scale.x * scale.y * scale.z == 0.0 {
                        return Err(KinematicsError::BadNumber {
                            urdf: source.to_string(),
                            element: "link",
                            name: link.name.clone(),
                            field: "mesh scale",
                            value: format!("{:?}", scale.to_array()),
                            expected: "finite and non-zero",
                        });
                    }
                    let file = self.mesh_path(&link.name, filename)?;
                    let ext = extension(&file);
                    if ext != "stl" {
                        return Err(KinematicsError::MeshFormat {
                            urdf: source.to_string(),
                            link: link.name.clone(),
                            mesh: file,
                            extension: ext,
                        });
                    }
                    let hulled =
                        hull_of_stl(&file, scale).map_err(|message| KinematicsError::MeshFile {
                            urdf: source.to_string(),
                            link: link.name.clone(),
                            mesh: file.clone(),
                            message,
                        })?;
                    LinkShape {
                        geometry: ShapeGeometry::Box {
                            half_extents: hulled.half_extents,
                        },
                        pose_link_shape: pose * DAffine3::from_translation(hulled.centre),
                        shape: hulled.shape,
                        mesh: Some(Arc::new(hulled.info)),
                        urdf_link: link.name.clone(),
                    }
                }
            };
            out.push(shape);
        }
        Ok(out)
    }
}

/// Largest accepted magnitude of a revolute joint limit, radians: 4π, two full turns either
/// way. Anything beyond is a unit mistake or a hostile file, and would make every joint-space
/// grid over the limits (armspace's joint regions, the gross planner) absurdly large.
pub const MAX_REVOLUTE_LIMIT: f64 = 4.0 * std::f64::consts::PI;

/// A number for messages, at most about 25 characters (`1e300`, not 301 digits).
fn short_number(v: f64) -> String {
    let plain = format!("{v}");
    if plain.len() <= 24 {
        plain
    } else {
        format!("{v:e}")
    }
}

/// Lower/upper limits of a chain joint, and its velocity and effort limits.
fn joint_limits(joint: &urdf_rs::Joint, source: &str) -> Result<(f64, f64, f64, f64)> {
    use std::f64::consts::PI;
    let limit = &joint.limit;
    let continuous = joint.joint_type == urdf_rs::JointType::Continuous;
    let (lo, hi) =
        if continuous || (limit.lower == f64::NEG_INFINITY && limit.upper == f64::INFINITY) {
            // Continuous, or a URDF 1.2 revolute joint without lower/upper (no limit).
            (-PI, PI)
        } else {
            let absent = limit.lower == 0.0
                && limit.upper == 0.0
                && limit.effort == 0.0
                && limit.velocity == 0.0;
            if absent {
                return Err(KinematicsError::MissingLimit {
                    urdf: source.to_string(),
                    joint: joint.name.clone(),
                });
            }
            (limit.lower, limit.upper)
        };
    if !lo.is_finite() || !hi.is_finite() || lo >= hi {
        return Err(KinematicsError::BadNumber {
            urdf: source.to_string(),
            element: "joint",
            name: joint.name.clone(),
            field: "limit lower/upper",
            value: format!("{}/{}", short_number(lo), short_number(hi)),
            expected: "finite, lower < upper (a joint that cannot move should be type=\"fixed\")",
        });
    }
    if lo < -MAX_REVOLUTE_LIMIT || hi > MAX_REVOLUTE_LIMIT {
        return Err(KinematicsError::BadNumber {
            urdf: source.to_string(),
            element: "joint",
            name: joint.name.clone(),
            field: "limit lower/upper",
            value: format!("{}/{}", short_number(lo), short_number(hi)),
            expected: "within ±4π rad (±12.566) for a revolute joint: no real joint turns further; check the units (radians), or make a joint that turns without end type=\"continuous\"",
        });
    }
    for (field, v) in [
        ("limit velocity", limit.velocity),
        ("limit effort", limit.effort),
    ] {
        if !(v.is_finite() && v >= 0.0) && v != f64::INFINITY {
            return Err(KinematicsError::BadNumber {
                urdf: source.to_string(),
                element: "joint",
                name: joint.name.clone(),
                field,
                value: format!("{v}"),
                expected: "finite and >= 0",
            });
        }
    }
    Ok((lo, hi, limit.velocity, limit.effort))
}

fn build_chain(
    robot: &urdf_rs::Robot,
    loader: &Loader<'_>,
    tip_link: Option<&str>,
    lock: Option<&JointLock>,
    urdf_hash: u64,
) -> Result<Chain> {
    let source = loader.source;
    let unsupported = |problem: String| KinematicsError::UnsupportedChain {
        urdf: source.to_string(),
        problem,
    };
    let tree = Tree::new(robot, source)?;
    let tip = match tip_link {
        Some(name) => tree.find_link(name).ok_or_else(|| {
            let names: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
            KinematicsError::TipLink {
                urdf: source.to_string(),
                tip: name.to_string(),
                problem: format!(
                    "no link of that name (links: {}); name one of them",
                    names.join(", ")
                ),
            }
        })?,
        None => tree.default_tip(),
    };
    let path = tree.path_to(tip);
    if let Some(&j) = path
        .iter()
        .find(|&&j| role(tree.joint(j)) == JointRole::Other)
    {
        let joint = tree.joint(j);
        return Err(unsupported(format!(
            "joint '{}' on the chain from '{}' to '{}' is {}; only revolute, continuous and fixed joints are supported",
            joint.name,
            tree.link_name(tree.root),
            tree.link_name(tip),
            kind_name(joint)
        )));
    }
    // Which moving link (0..=n) each link on the path belongs to, and moving ← link.
    let mut on_path: Vec<Option<(usize, DAffine3)>> = vec![None; robot.links.len()];
    on_path[tree.root] = Some((0, DAffine3::IDENTITY));
    let mut link_names: Vec<String> = vec![tree.link_name(tree.root).to_string()];
    let mut joint_names: Vec<String> = Vec::new();
    let mut joint_origins: Vec<DAffine3> = Vec::new();
    let mut axes: Vec<DVec3> = Vec::new();
    let (mut lower, mut upper, mut velocity, mut effort) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut pose_moving_current = DAffine3::IDENTITY;
    for &j in &path {
        let joint = tree.joint(j);
        let origin = urdf_pose(&joint.origin, source, "joint", &joint.name)?;
        let child = tree.child_of[j];
        if role(joint) == JointRole::Fixed {
            pose_moving_current *= origin;
        } else {
            let axis = DVec3::from_array(joint.axis.xyz.0);
            if !axis.is_finite() || axis.length() < 1e-9 {
                return Err(KinematicsError::BadNumber {
                    urdf: source.to_string(),
                    element: "joint",
                    name: joint.name.clone(),
                    field: "axis",
                    value: format!("{:?}", joint.axis.xyz.0),
                    expected: "a finite, non-zero vector",
                });
            }
            let (lo, hi, v, e) = joint_limits(joint, source)?;
            joint_names.push(joint.name.clone());
            joint_origins.push(pose_moving_current * origin);
            axes.push(axis.normalize());
            lower.push(lo);
            upper.push(hi);
            velocity.push((v > 0.0 && v.is_finite()).then_some(v));
            effort.push((e > 0.0 && e.is_finite()).then_some(e));
            link_names.push(tree.link_name(child).to_string());
            pose_moving_current = DAffine3::IDENTITY;
        }
        on_path[child] = Some((joint_names.len(), pose_moving_current));
    }
    // Off-chain links: folded into the moving link they hang from through fixed joints, or
    // ignored below the first actuated joint.
    let mut ignored: Vec<IgnoredBranch> = Vec::new();
    let mut placed: Vec<Option<(usize, DAffine3)>> = on_path.clone();
    for link in tree.preorder(tree.root) {
        if placed[link].is_some() {
            continue;
        }
        let Some(j) = tree.parent[link] else { continue };
        let parent = tree.parent_of[j];
        let joint = tree.joint(j);
        match placed[parent] {
            Some((moving, pose)) if role(joint) == JointRole::Fixed => {
                let origin = urdf_pose(&joint.origin, source, "joint", &joint.name)?;
                placed[link] = Some((moving, pose * origin));
            }
            Some(_) => ignored.push(IgnoredBranch {
                joint: joint.name.clone(),
                kind: kind_name(joint),
                parent: tree.link_name(parent).to_string(),
                links: tree
                    .preorder(link)
                    .iter()
                    .map(|&l| tree.link_name(l).to_string())
                    .collect(),
            }),
            None => {} // below an ignored branch: listed with it
        }
    }
    // A locked last joint: folded into the flange, its link's shapes into link n − 1.
    let mut locked = None;
    if let Some(lock) = lock {
        if joint_names.len() != 7 {
            return Err(unsupported(format!(
                "a joint lock holds the seventh joint of a 7-joint arm, but the chain has {} actuated joints ({})",
                joint_names.len(),
                joint_names.join(", ")
            )));
        }
        if let Some(name) = &lock.joint
            && joint_names.last() != Some(name)
        {
            return Err(unsupported(format!(
                "the joint to lock, '{name}', is not the seventh actuated joint of the chain ({})",
                joint_names.join(", ")
            )));
        }
        let name = joint_names.last().cloned().unwrap_or_default();
        let (Some(&origin), Some(&axis), Some(&lo), Some(&hi)) = (
            joint_origins.last(),
            axes.last(),
            lower.last(),
            upper.last(),
        ) else {
            return Err(unsupported("no joint to lock".to_string()));
        };
        if !lock.value.is_finite() || lock.value < lo || lock.value > hi {
            return Err(unsupported(format!(
                "the locked joint '{name}' = {} rad is outside its limits [{lo}, {hi}]",
                lock.value
            )));
        }
        locked = Some(LockedJoint {
            joint: name,
            value: lock.value,
            joint_origins: joint_origins.clone(),
            axes: axes.clone(),
            pose_last_flange: pose_moving_current,
            lower: lower.clone(),
            upper: upper.clone(),
        });
        let n = joint_names.len();
        let pose_previous_locked = origin * DAffine3::from_axis_angle(axis, lock.value);
        for slot in placed.iter_mut().flatten() {
            if slot.0 == n {
                *slot = (n - 1, pose_previous_locked * slot.1);
            }
        }
        pose_moving_current = pose_previous_locked * pose_moving_current;
        joint_names.pop();
        joint_origins.pop();
        axes.pop();
        lower.pop();
        upper.pop();
        velocity.pop();
        effort.pop();
        link_names.pop();
    }
    let n = joint_names.len();
    if let (7, Some(joint), Some(&lower), Some(&upper)) =
        (n, joint_names.last(), lower.last(), upper.last())
    {
        return Err(KinematicsError::SevenJoints {
            urdf: source.to_string(),
            joints: joint_names.clone(),
            last: joint.clone(),
            limits: [lower, upper],
        });
    }
    if n != 6 {
        let mut problem = format!(
            "the chain from '{}' to '{}' has {n} actuated joints ({})",
            tree.link_name(tree.root),
            tree.link_name(tip),
            if joint_names.is_empty() {
                "none".to_string()
            } else {
                joint_names.join(", ")
            }
        );
        if n > 7 {
            problem.push_str("; arms with more than seven joints are not supported");
        }
        if !ignored.is_empty() {
            let off: Vec<String> = ignored
                .iter()
                .map(|b| format!("'{}' ({}) on '{}'", b.joint, b.kind, b.parent))
                .collect();
            problem.push_str(&format!("; off the chain: {}", off.join(", ")));
        }
        if tip_link.is_none() && n < 6 {
            problem.push_str(
                " (the tip link was chosen by the default rule; name another to pick a different chain)",
            );
        }
        return Err(unsupported(problem));
    }
    let mut shapes: Vec<Vec<LinkShape>> = vec![Vec::new(); 7];
    for link in tree.preorder(tree.root) {
        if let Some((moving, pose)) = placed[link] {
            let extra = loader.link_shapes(&robot.links[link], &pose)?;
            if let Some(list) = shapes.get_mut(moving) {
                list.extend(extra);
            }
        }
    }
    let to6 = |what: &str| unsupported(format!("it has {n} actuated joints ({what})"));
    Ok(Chain {
        robot_name: robot.name.clone(),
        source: source.to_string(),
        link_names: link_names.try_into().map_err(|_| to6("links"))?,
        joint_names: joint_names.try_into().map_err(|_| to6("joints"))?,
        joint_origins: joint_origins.try_into().map_err(|_| to6("origins"))?,
        axes: axes.try_into().map_err(|_| to6("axes"))?,
        limits: JointLimits {
            lower: lower.try_into().map_err(|_| to6("limits"))?,
            upper: upper.try_into().map_err(|_| to6("limits"))?,
        },
        motion_limits: JointMotionLimits {
            velocity: velocity.try_into().map_err(|_| to6("velocity limits"))?,
            effort: effort.try_into().map_err(|_| to6("effort limits"))?,
        },
        pose_link6_flange: pose_moving_current,
        tip_link: tree.link_name(tip).to_string(),
        shapes: shapes.try_into().map_err(|_| to6("shapes"))?,
        ignored,
        locked,
        urdf_hash,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    fn puma_chain() -> Chain {
        Chain::from_urdf_file(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/robots/puma560.urdf"
        ))
        .unwrap()
    }

    #[test]
    fn local_axes_placed_by_the_link_poses_are_the_joint_axes() {
        let chain = puma_chain();
        let q = [0.3, -0.7, 1.1, 0.4, -0.9, 2.0];
        let poses = chain.link_poses(&q);
        let local = chain.joint_axes_local();
        for (i, (point, dir)) in chain.joint_axes(&q).into_iter().enumerate() {
            assert!(poses[i + 1].translation.distance(point) < 1e-12);
            assert!(poses[i + 1].transform_vector3(local[i]).distance(dir) < 1e-12);
            assert!((local[i].length() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn bounding_sphere_contains_the_placed_shape() {
        let chain = puma_chain();
        let q = [0.3, -0.7, 1.1, 0.4, -0.9, 2.0];
        let poses = chain.link_poses(&q);
        let mut count = 0;
        for (pose_link, shapes) in poses.iter().zip(chain.link_collision_shapes()) {
            for s in shapes {
                let (centre, radius) = s.bounding_sphere_link();
                let c = pose_link.transform_point3(centre);
                // The shape placed by the parry pose: its extreme points along many
                // directions lie in the sphere placed by world ← link.
                let pose = s.parry_pose_world_shape(pose_link);
                let map = s.shape.as_support_map().unwrap();
                for k in 0..64 {
                    let (a, b) = (f64::from(k) * 0.7, f64::from(k) * 1.3);
                    let dir = DVec3::new(a.cos() * b.sin(), a.sin() * b.sin(), b.cos());
                    let local_dir = pose.rotation.inverse() * dir;
                    let support = pose.transform_point(map.local_support_point(local_dir));
                    assert!(
                        support.distance(c) <= radius + 1e-12,
                        "{}: {support} outside",
                        s.urdf_link
                    );
                }
                count += 1;
            }
        }
        assert!(count >= 6);
    }

    #[test]
    fn wrap_joint_picks_in_range_representative() {
        use std::f64::consts::PI;
        assert_eq!(wrap_joint(0.5, -PI, PI), Some(0.5));
        let w = wrap_joint(3.0 * PI / 2.0, -PI, PI).unwrap();
        assert!((w + PI / 2.0).abs() < 1e-12);
        assert_eq!(wrap_joint(2.0, -1.0, 1.0), None);
        // Limits wider than 2π: nearest the middle.
        let w = wrap_joint(2.0 * PI - 0.1, -4.6, 4.6).unwrap();
        assert!((w + 0.1).abs() < 1e-12);
    }

    #[test]
    fn admits_agrees_with_wrap_into() {
        let limits = JointLimits {
            lower: [-2.8, -0.8, -3.9, -1.9, -1.7, -4.6],
            upper: [2.8, 3.9, 0.8, 2.9, 1.7, 4.6],
        };
        let mut q = -20.0;
        while q < 20.0 {
            for i in 0..6 {
                let by_wrap = wrap_joint(q, limits.lower[i], limits.upper[i]).is_some();
                assert_eq!(limits.admits(i, q), by_wrap, "joint {i} at {q}");
            }
            q += 0.0137;
        }
    }

    #[test]
    fn closest_midpoint_of_crossing_lines() {
        let p =
            closest_midpoint(DVec3::ZERO, DVec3::X, DVec3::new(1.0, -1.0, 0.0), DVec3::Y).unwrap();
        assert!((p - DVec3::new(1.0, 0.0, 0.0)).length() < 1e-12);
        assert!(closest_midpoint(DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::X).is_none());
    }
}
