//! The URDF kinematic chain: six revolute joints, their limits, link frames and collision shapes.

use std::path::Path;

use glam::{DAffine3, DQuat, DVec3, EulerRot};
use parry3d_f64::shape::SharedShape;

use crate::error::{KinematicsError, Result};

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
#[derive(Clone)]
pub struct LinkShape {
    /// The geometry in its own frame (URDF convention).
    pub geometry: ShapeGeometry,
    /// Link ← shape (the URDF `<collision><origin>`, folded through fixed joints).
    pub pose_link_shape: DAffine3,
    /// The same shape as a parry3d-f64 shape, in parry's convention (cylinders along parry's y
    /// axis); place it with [`LinkShape::parry_pose_link_shape`].
    pub shape: SharedShape,
}

impl std::fmt::Debug for LinkShape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LinkShape")
            .field("geometry", &self.geometry)
            .field("pose_link_shape", &self.pose_link_shape)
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

    /// World ← parry shape frame, given world ← link (e.g. from [`Chain::link_poses`]).
    pub fn parry_pose_world_shape(&self, pose_world_link: &DAffine3) -> parry3d_f64::math::Pose {
        // One rotation-to-quaternion conversion per call (the composition is done on matrices).
        affine_to_parry(&(*pose_world_link * self.pose_link_parry_shape()))
    }
}

/// Converts a rigid `DAffine3` to a parry pose (the rotation part is assumed orthonormal).
pub fn affine_to_parry(pose: &DAffine3) -> parry3d_f64::math::Pose {
    parry3d_f64::math::Pose::from_parts(
        pose.translation,
        DQuat::from_mat3(&pose.matrix3).normalize(),
    )
}

/// A serial chain of six revolute joints loaded from a URDF.
///
/// Link frames are numbered 0..=6: link 0 is the URDF's root (the robot base), link `i` the
/// link moved by joint `i`. Fixed joints are folded into the moving link before them; a fixed
/// tail after joint 6 (e.g. ROS-Industrial's `tool0`) becomes the flange frame.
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
    /// Link 6 ← flange.
    pose_link6_flange: DAffine3,
    shapes: [Vec<LinkShape>; 7],
    urdf_hash: u64,
}

impl Chain {
    /// Loads a chain from a URDF file.
    ///
    /// # Errors
    /// As [`Chain::from_urdf_str`], plus [`KinematicsError::Io`] when the file cannot be read.
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| KinematicsError::Io {
            path: path.to_path_buf(),
            action: "read",
            source,
        })?;
        Self::from_urdf_str(&text, &path.display().to_string())
    }

    /// Parses a chain from URDF text; `source` names it in error messages.
    ///
    /// # Errors
    /// Refuses anything but an unbranched serial chain of exactly six revolute (or continuous)
    /// joints: prismatic or other joint kinds, fewer or more than six actuated joints, links
    /// that are referenced but not defined, branches, non-finite numbers, zero axes, inverted
    /// limits and mesh collision geometry.
    pub fn from_urdf_str(text: &str, source: &str) -> Result<Self> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| KinematicsError::UrdfParse {
            urdf: source.to_string(),
            message: e.to_string(),
        })?;
        build_chain(&robot, source, fnv1a(text.as_bytes()))
    }

    /// The robot's name from the URDF `<robot name>`.
    pub fn robot_name(&self) -> &str {
        &self.robot_name
    }

    /// The name used for this chain in messages (usually the file path).
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Link names, base first.
    pub fn link_names(&self) -> &[String; 7] {
        &self.link_names
    }

    /// Names of the six actuated joints.
    pub fn joint_names(&self) -> &[String; 6] {
        &self.joint_names
    }

    /// The joint limits.
    pub fn joint_limits(&self) -> &JointLimits {
        &self.limits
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

    /// Base ← flange (the URDF's last link, after any fixed tail such as `tool0`).
    pub fn fk(&self, q: &[f64; 6]) -> DAffine3 {
        let mut pose = DAffine3::IDENTITY;
        for (i, &qi) in q.iter().enumerate() {
            pose = pose * self.joint_origins[i] * DAffine3::from_axis_angle(self.axes[i], qi);
        }
        pose * self.pose_link6_flange
    }

    /// Link 6 ← flange (identity unless the URDF has a fixed tail after joint 6).
    pub fn pose_link6_flange(&self) -> DAffine3 {
        self.pose_link6_flange
    }

    /// Collision shapes per link frame (index as in [`Chain::link_poses`]).
    pub fn link_collision_shapes(&self) -> &[Vec<LinkShape>; 7] {
        &self.shapes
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
fn closest_midpoint(p1: DVec3, d1: DVec3, p2: DVec3, d2: DVec3) -> Option<DVec3> {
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

fn distance_to_line(x: DVec3, p: DVec3, d: DVec3) -> f64 {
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

fn link_shapes(
    link: &urdf_rs::Link,
    pose_moving_link: &DAffine3,
    source: &str,
) -> Result<Vec<LinkShape>> {
    let mut out = Vec::new();
    for collision in &link.collision {
        let pose = *pose_moving_link * urdf_pose(&collision.origin, source, "link", &link.name)?;
        let bad = |field: &'static str, value: String| KinematicsError::BadNumber {
            urdf: source.to_string(),
            element: "link",
            name: link.name.clone(),
            field,
            value,
            expected: "finite and positive",
        };
        let positive = |v: f64| v.is_finite() && v > 0.0;
        let (geometry, shape) = match &collision.geometry {
            urdf_rs::Geometry::Box { size } => {
                if !size.0.iter().all(|&v| positive(v)) {
                    return Err(bad("box size", format!("{:?}", size.0)));
                }
                let h = DVec3::from_array(size.0) * 0.5;
                (
                    ShapeGeometry::Box { half_extents: h },
                    SharedShape::cuboid(h.x, h.y, h.z),
                )
            }
            urdf_rs::Geometry::Cylinder { radius, length } => {
                if !positive(*radius) || !positive(*length) {
                    return Err(bad("cylinder radius/length", format!("{radius}/{length}")));
                }
                (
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
                (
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
                (
                    ShapeGeometry::Sphere { radius: *radius },
                    SharedShape::ball(*radius),
                )
            }
            urdf_rs::Geometry::Mesh { .. } => {
                return Err(KinematicsError::UnsupportedGeometry {
                    urdf: source.to_string(),
                    link: link.name.clone(),
                    kind: "mesh",
                });
            }
        };
        out.push(LinkShape {
            geometry,
            pose_link_shape: pose,
            shape,
        });
    }
    Ok(out)
}

fn build_chain(robot: &urdf_rs::Robot, source: &str, urdf_hash: u64) -> Result<Chain> {
    let unsupported = |problem: String| KinematicsError::UnsupportedChain {
        urdf: source.to_string(),
        problem,
    };
    let link_by_name = |name: &str| robot.links.iter().find(|l| l.name == name);
    for joint in &robot.joints {
        for link in [&joint.parent.link, &joint.child.link] {
            if link_by_name(link).is_none() {
                return Err(KinematicsError::MissingLink {
                    urdf: source.to_string(),
                    joint: joint.name.clone(),
                    link: link.clone(),
                });
            }
        }
    }
    // The root: the one link that is no joint's child.
    let roots: Vec<&urdf_rs::Link> = robot
        .links
        .iter()
        .filter(|l| !robot.joints.iter().any(|j| j.child.link == l.name))
        .collect();
    let root = match roots.as_slice() {
        [root] => *root,
        [] => return Err(unsupported("the links form a loop (no root link)".into())),
        many => {
            let names: Vec<&str> = many.iter().map(|l| l.name.as_str()).collect();
            return Err(unsupported(format!(
                "{} links have no parent joint ({}); the chain must be connected",
                many.len(),
                names.join(", ")
            )));
        }
    };

    let mut link_names: Vec<String> = vec![root.name.clone()];
    let mut joint_names: Vec<String> = Vec::new();
    let mut joint_origins: Vec<DAffine3> = Vec::new();
    let mut axes: Vec<DVec3> = Vec::new();
    let mut lower = Vec::new();
    let mut upper = Vec::new();
    let mut shapes: Vec<Vec<LinkShape>> = vec![link_shapes(root, &DAffine3::IDENTITY, source)?];
    // Current moving link ← current (possibly fixed-attached) link.
    let mut pose_moving_current = DAffine3::IDENTITY;
    let mut current = root;
    let mut visited = 1usize;
    loop {
        let children: Vec<&urdf_rs::Joint> = robot
            .joints
            .iter()
            .filter(|j| j.parent.link == current.name)
            .collect();
        let joint = match children.as_slice() {
            [] => break,
            [joint] => *joint,
            many => {
                let names: Vec<&str> = many.iter().map(|j| j.name.as_str()).collect();
                return Err(unsupported(format!(
                    "link '{}' has {} child joints ({}): the chain branches",
                    current.name,
                    many.len(),
                    names.join(", ")
                )));
            }
        };
        visited += 1;
        if visited > robot.links.len() {
            return Err(unsupported("the joints form a loop".into()));
        }
        let origin = urdf_pose(&joint.origin, source, "joint", &joint.name)?;
        // Safe: every joint's child was checked to exist above.
        let Some(child) = link_by_name(&joint.child.link) else {
            return Err(KinematicsError::MissingLink {
                urdf: source.to_string(),
                joint: joint.name.clone(),
                link: joint.child.link.clone(),
            });
        };
        match joint.joint_type {
            urdf_rs::JointType::Fixed => {
                pose_moving_current *= origin;
                let extra = link_shapes(child, &pose_moving_current, source)?;
                if let Some(last) = shapes.last_mut() {
                    last.extend(extra);
                }
            }
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                if joint_names.len() == 6 {
                    return Err(unsupported(format!(
                        "joint '{}' is a 7th actuated joint",
                        joint.name
                    )));
                }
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
                let (lo, hi) = if joint.joint_type == urdf_rs::JointType::Continuous {
                    (-std::f64::consts::PI, std::f64::consts::PI)
                } else {
                    (joint.limit.lower, joint.limit.upper)
                };
                if !lo.is_finite() || !hi.is_finite() || lo > hi {
                    return Err(KinematicsError::BadNumber {
                        urdf: source.to_string(),
                        element: "joint",
                        name: joint.name.clone(),
                        field: "limit lower/upper",
                        value: format!("{lo}/{hi}"),
                        expected: "finite, lower <= upper",
                    });
                }
                joint_names.push(joint.name.clone());
                joint_origins.push(pose_moving_current * origin);
                axes.push(axis.normalize());
                lower.push(lo);
                upper.push(hi);
                link_names.push(child.name.clone());
                pose_moving_current = DAffine3::IDENTITY;
                shapes.push(link_shapes(child, &DAffine3::IDENTITY, source)?);
            }
            ref other => {
                return Err(unsupported(format!(
                    "joint '{}' is {:?}; only revolute, continuous and fixed joints are supported",
                    joint.name, other
                )));
            }
        }
        current = child;
    }
    if visited != robot.links.len() {
        return Err(unsupported(format!(
            "{} of {} links are not on the chain from the root '{}'",
            robot.links.len() - visited,
            robot.links.len(),
            root.name
        )));
    }
    let n = joint_names.len();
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
        pose_link6_flange: pose_moving_current,
        shapes: shapes.try_into().map_err(|_| to6("shapes"))?,
        urdf_hash,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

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
