//! Closed-form inverse kinematics of the Universal Robots arms (UR3/5/10, CB and e-series): six
//! revolute joints without a spherical wrist, up to eight solutions per flange pose.
//!
//! **Model.** Standard DH as Universal Robots publishes it, `T(i−1,i) = Rz(θi) Tz(di) Tx(ai)
//! Rx(αi)` with α = (π/2, 0, 0, π/2, −π/2, 0), a = (0, a2, a3, 0, 0, 0), d = (d1, 0, 0, d4, d5,
//! d6) ([`UrParameters`]). A URDF differs from it by a base transform, joint directions, zero
//! offsets and a flange transform ([`UrFrameMap`]); both are derived from the URDF's joint
//! frames by [`UrParameters::from_joint_frames`], which refuses frames of another structure.
//!
//! **Inverse kinematics** (after Hawkins 2013, derived again on this model). Axes 2, 3, 4 are
//! parallel to `z1 = (sin θ1, −cos θ1, 0)`, and everything from frame 1 to the wrist point `p5`
//! (where axes 5 and 6 cross, `p5 = p6 − d6·z6`) moves in planes normal to `z1` except the
//! offset d4, so `p5 · z1 = d4`: two roots θ1 (the shoulder). Axis 6 makes the angle θ5 with
//! `z1`: `cos θ5 = z6 · z1`, two roots (the wrist). In frame 6, `z1 = (sin θ5 cos θ6, −sin θ5 sin
//! θ6, cos θ5)` gives θ6. Frame 4 then follows from frame 6, `p4 = p5 − d5·z4`, and θ2, θ3 are a
//! planar two-link problem in the plane (x1, z0) (two roots, the elbow); θ4 closes the angle sum
//! θ2 + θ3 + θ4 given by x4. Every solution is checked against the pose by forward kinematics.

use glam::{DAffine3, DMat3, DVec3};
use serde::{Deserialize, Serialize};

use crate::chain::{Chain, JointLimits};
use crate::error::{KinematicsError, Result};
use crate::joint_lines::{
    ARM_MODEL_TOLERANCE, chain_fk, check_configurations, closest_points, figure, frame, line_angle,
    lines_at_zero, perpendicular_error, pose_error, reject, rot_x_quarter, rot_z, same_pose,
    sign_of, signed_angle, wrap_into, wrap_pi,
};

const ARM: &str = "UR";

/// Slack (radians) by which a solution may cross a joint limit before it is clamped onto it.
const LIMIT_SLACK: f64 = 1e-10;

/// DH parameters of a Universal Robots arm (metres), standard DH as Universal Robots publishes
/// them: α = (π/2, 0, 0, π/2, −π/2, 0), `a2`, `a3` negative in UR's own tables.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct UrParameters {
    /// Height of the shoulder (joint 2 axis) above the base, along joint 1.
    pub d1: f64,
    /// Upper arm: joint 2 axis to joint 3 axis (negative in UR's convention).
    pub a2: f64,
    /// Forearm: joint 3 axis to joint 4 axis (negative in UR's convention).
    pub a3: f64,
    /// Sum of the offsets along the parallel axes 2, 3, 4 (joint 1 axis to the wrist plane).
    pub d4: f64,
    /// Joint 4 axis to the joint 6 axis, along joint 5.
    pub d5: f64,
    /// Joint 5 axis to the flange, along joint 6.
    pub d6: f64,
}

impl UrParameters {
    /// UR3 (CB3), Universal Robots' published DH.
    pub const UR3: Self = Self {
        d1: 0.1519,
        a2: -0.24365,
        a3: -0.21325,
        d4: 0.11235,
        d5: 0.08535,
        d6: 0.0819,
    };
    /// UR5 (CB3), Universal Robots' published DH.
    pub const UR5: Self = Self {
        d1: 0.089159,
        a2: -0.425,
        a3: -0.39225,
        d4: 0.10915,
        d5: 0.09465,
        d6: 0.0823,
    };
    /// UR10 (CB3), Universal Robots' published DH.
    pub const UR10: Self = Self {
        d1: 0.1273,
        a2: -0.612,
        a3: -0.5723,
        d4: 0.163941,
        d5: 0.1157,
        d6: 0.0922,
    };
    /// UR3e, Universal Robots' published DH.
    pub const UR3E: Self = Self {
        d1: 0.15185,
        a2: -0.24355,
        a3: -0.2132,
        d4: 0.13105,
        d5: 0.08535,
        d6: 0.0921,
    };
    /// UR5e, Universal Robots' published DH.
    pub const UR5E: Self = Self {
        d1: 0.1625,
        a2: -0.425,
        a3: -0.3922,
        d4: 0.1333,
        d5: 0.0997,
        d6: 0.0996,
    };
    /// UR10e, Universal Robots' published DH.
    pub const UR10E: Self = Self {
        d1: 0.1807,
        a2: -0.6127,
        a3: -0.57155,
        d4: 0.17415,
        d5: 0.11985,
        d6: 0.11655,
    };

    /// Checks that every length is finite and that the upper arm and forearm are not zero.
    ///
    /// # Errors
    /// [`KinematicsError::BadArmParameters`].
    pub fn validate(&self) -> Result<()> {
        let values = [self.d1, self.a2, self.a3, self.d4, self.d5, self.d6];
        if values.iter().any(|v| !v.is_finite()) {
            return Err(KinematicsError::BadArmParameters {
                arm: ARM,
                message: format!("lengths must be finite, got {values:?}"),
            });
        }
        if self.a2.abs() <= ARM_MODEL_TOLERANCE || self.a3.abs() <= ARM_MODEL_TOLERANCE {
            return Err(KinematicsError::BadArmParameters {
                arm: ARM,
                message: format!(
                    "a2 = {} and a3 = {} must both be non-zero (upper arm and forearm)",
                    self.a2, self.a3
                ),
            });
        }
        Ok(())
    }

    /// DH frame i−1 ← DH frame i for joint `i` (1-based) at DH angle `theta`.
    fn link(&self, i: usize, theta: f64) -> DAffine3 {
        let (s, c) = theta.sin_cos();
        let rz = rot_z(c, s);
        let (d, a, rx) = match i {
            1 => (self.d1, 0.0, Some(true)),
            2 => (0.0, self.a2, None),
            3 => (0.0, self.a3, None),
            4 => (self.d4, 0.0, Some(true)),
            5 => (self.d5, 0.0, Some(false)),
            _ => (self.d6, 0.0, None),
        };
        let m = match rx {
            Some(plus) => rz * rot_x_quarter(plus),
            None => rz,
        };
        DAffine3::from_mat3_translation(m, DVec3::new(a * c, a * s, d))
    }

    /// DH base ← DH frame 6 at DH angles `theta`.
    pub fn fk_dh(&self, theta: &[f64; 6]) -> DAffine3 {
        let mut pose = DAffine3::IDENTITY;
        for (i, &t) in theta.iter().enumerate() {
            pose *= self.link(i + 1, t);
        }
        pose
    }

    /// Derives the DH parameters and the URDF-to-DH map from URDF-style joint frames.
    ///
    /// `joint_origins[i]` is link i ← joint i+1 frame at the zero configuration (fixed joints
    /// folded in, as [`Chain`] computes them), `axes[i]` the joint axis in its joint frame, and
    /// `pose_link6_flange` link 6 ← flange. The joint axes must have the UR structure: joint 1
    /// ⟂ joint 2 and crossing it, joints 2, 3, 4 parallel and distinct, joint 5 ⟂ joint 4 and
    /// crossing it, joint 6 ⟂ joint 5 and crossing it (to [`ARM_MODEL_TOLERANCE`]).
    ///
    /// The choices left open by DH are fixed so that UR's own URDF gives UR's table: d1, d4,
    /// d5, d6 ≥ 0 and a2, a3 < 0 (joint directions flipped where needed), zero offsets for joints
    /// 1 and 6 (the DH base origin is the foot of the URDF base origin on joint 1's axis, DH
    /// frame 6 sits on joint 6's axis at the foot of the flange origin).
    ///
    /// # Errors
    /// [`KinematicsError::ArmStructure`] naming the first structural check that fails, with its
    /// figure (for example "joints 2-4 axes are not parallel: 0.120 rad apart");
    /// [`KinematicsError::ArmModelMismatch`] if the derived model does not reproduce the frames'
    /// forward kinematics to 1e-9 at a set of check configurations.
    pub fn from_joint_frames(
        joint_origins: &[DAffine3; 6],
        axes: &[DVec3; 6],
        pose_link6_flange: DAffine3,
    ) -> Result<(UrParameters, UrFrameMap)> {
        let (lines, unit_axes, pose_base_flange0) =
            lines_at_zero(ARM, joint_origins, axes, &pose_link6_flange)?;
        let structure = |problem: String| KinematicsError::ArmStructure { arm: ARM, problem };
        let u: [DVec3; 6] = lines.map(|l| l.dir);
        let tol = ARM_MODEL_TOLERANCE;

        let perpendicular = |i: usize, j: usize| -> Result<()> {
            let e = perpendicular_error(u[i], u[j]);
            if e > tol {
                return Err(structure(format!(
                    "joints {} and {} axes are not perpendicular: {} rad from 90°",
                    i + 1,
                    j + 1,
                    figure(e)
                )));
            }
            Ok(())
        };
        perpendicular(0, 1)?;
        let parallel = line_angle(u[1], u[2])
            .max(line_angle(u[1], u[3]))
            .max(line_angle(u[2], u[3]));
        if parallel > tol {
            return Err(structure(format!(
                "joints 2-4 axes are not parallel: {} rad apart",
                figure(parallel)
            )));
        }
        perpendicular(3, 4)?;
        perpendicular(4, 5)?;
        let crossing = |i: usize, j: usize| -> Result<DVec3> {
            let Some((a, b)) = closest_points(&lines[i], &lines[j]) else {
                return Err(structure(format!(
                    "joints {} and {} axes are parallel",
                    i + 1,
                    j + 1
                )));
            };
            let gap = (a - b).length();
            if gap > tol {
                return Err(structure(format!(
                    "joints {} and {} axes do not intersect: {} m apart",
                    i + 1,
                    j + 1,
                    figure(gap)
                )));
            }
            Ok(0.5 * (a + b))
        };
        let o1 = crossing(0, 1)?;
        let o4 = crossing(3, 4)?;
        let o5 = crossing(4, 5)?;
        let o2 = lines[2].foot(o1);
        let o3 = lines[3].foot(o2);
        for (name, a, b) in [("2 and 3", o1, o2), ("3 and 4", o2, o3)] {
            let gap = (b - a).length();
            if gap <= tol {
                return Err(structure(format!(
                    "joints {name} axes coincide ({} m apart): no upper arm or forearm",
                    figure(gap)
                )));
            }
        }

        // Joint directions: d1, d4, d5, d6 non-negative.
        let o0 = lines[0].foot(DVec3::ZERO);
        let s1 = sign_of((o1 - o0).dot(u[0]));
        let s2 = sign_of((o4 - o3).dot(u[1]));
        let s3 = s2 * u[1].dot(u[2]).signum();
        let s4 = s2 * u[1].dot(u[3]).signum();
        let s5 = sign_of((o5 - o4).dot(u[4]));
        let o6 = lines[5].foot(pose_base_flange0.translation);
        let s6 = sign_of((o6 - o5).dot(u[5]));
        let z0 = s1 * u[0];
        let z1 = s2 * u[1];
        let z4 = s5 * u[4];
        let z5 = s6 * u[5];

        let x1 = z0.cross(z1).normalize();
        let r2 = reject(o2 - o1, z1);
        let r3 = reject(o3 - o2, z1);
        let x2 = -r2.normalize();
        let x3 = -r3.normalize();
        let x4 = z1.cross(z4).normalize();
        let x5 = z5.cross(z4).normalize();
        let params = UrParameters {
            d1: (o1 - o0).dot(z0),
            a2: -r2.length(),
            a3: -r3.length(),
            d4: (o4 - o3).dot(z1),
            d5: (o5 - o4).dot(z4),
            d6: (o6 - o5).dot(z5),
        };
        let offsets = [
            0.0,
            signed_angle(x1, x2, z1),
            signed_angle(x2, x3, z1),
            signed_angle(x3, x4, z1),
            signed_angle(x4, x5, z4),
            0.0,
        ];
        let pose_base_dh = frame(o0, x1, z0);
        let pose_dh6_flange = frame(o6, x5, z5).inverse() * pose_base_flange0;
        let map = UrFrameMap {
            pose_base_dh,
            signs: [s1, s2, s3, s4, s5, s6].map(|s| if s < 0.0 { -1 } else { 1 }),
            offsets,
            pose_dh6_flange,
        };
        let arm = UrArm::new(params, map)?;
        for q in check_configurations::<6>() {
            let urdf = chain_fk(joint_origins, &unit_axes, &pose_link6_flange, &q);
            let (dp, da) = pose_error(&urdf, &arm.fk(&q));
            if !(dp <= tol && da <= tol) {
                return Err(KinematicsError::ArmModelMismatch {
                    arm: ARM,
                    q: q.to_vec(),
                    position_error_m: dp,
                    angle_error_rad: da,
                });
            }
        }
        Ok((params, map))
    }
}

/// How a URDF's joint values and frames map onto the DH model of [`UrParameters`]:
/// DH angle `θi = signs[i]·q[i] + offsets[i]`, and URDF base ← flange =
/// `pose_base_dh · fk_dh(θ) · pose_dh6_flange`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct UrFrameMap {
    /// URDF base ← DH base frame.
    pub pose_base_dh: DAffine3,
    /// Direction of each URDF joint relative to its DH axis, +1 or −1.
    pub signs: [i8; 6],
    /// DH angle at URDF joint value zero, radians.
    pub offsets: [f64; 6],
    /// DH frame 6 ← URDF flange.
    pub pose_dh6_flange: DAffine3,
}

impl UrFrameMap {
    /// The identity map: URDF joint values are DH angles, base and flange are the DH frames.
    pub const IDENTITY: Self = Self {
        pose_base_dh: DAffine3::IDENTITY,
        signs: [1; 6],
        offsets: [0.0; 6],
        pose_dh6_flange: DAffine3::IDENTITY,
    };

    /// DH angles of URDF joint values `q`.
    pub fn dh_angles(&self, q: &[f64; 6]) -> [f64; 6] {
        std::array::from_fn(|i| f64::from(self.signs[i]) * q[i] + self.offsets[i])
    }

    /// URDF joint values of DH angles `theta` (not wrapped).
    pub fn joint_values(&self, theta: &[f64; 6]) -> [f64; 6] {
        std::array::from_fn(|i| f64::from(self.signs[i]) * (theta[i] - self.offsets[i]))
    }

    fn validate(&self) -> Result<()> {
        let bad = |message: String| KinematicsError::BadArmParameters { arm: ARM, message };
        if self.signs.iter().any(|s| *s != 1 && *s != -1) {
            return Err(bad(format!("signs must be 1 or -1, got {:?}", self.signs)));
        }
        if self.offsets.iter().any(|o| !o.is_finite()) {
            return Err(bad(format!(
                "offsets must be finite, got {:?}",
                self.offsets
            )));
        }
        for (name, pose) in [
            ("pose_base_dh", self.pose_base_dh),
            ("pose_dh6_flange", self.pose_dh6_flange),
        ] {
            if !pose.is_finite() || (pose.matrix3.determinant() - 1.0).abs() > 1e-9 {
                return Err(bad(format!("{name} is not a finite rigid transform")));
            }
        }
        Ok(())
    }
}

/// The shoulder part of a UR branch: which side of the arm plane the wrist lies on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum UrShoulder {
    /// Seen from above (along z0) looking from joint 1 towards the wrist point, the wrist point
    /// lies to the left of the arm's plane: the wrist point is behind joint 1 along x1 (`p5 · x1
    /// < 0`), as at the DH zero pose.
    Left,
    /// The wrist point lies to the right of the arm's plane (`p5 · x1 > 0`).
    Right,
}

/// The elbow part of a UR branch.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum UrElbow {
    /// The elbow (joint 3) lies above the line from the shoulder (joint 2) to joint 4 (DH
    /// `sin θ3 > 0` for a left shoulder, `< 0` for a right one).
    Up,
    /// The elbow lies below that line.
    Down,
}

/// The wrist part of a UR branch, by the sign of DH `sin θ5`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum UrWrist {
    /// DH `sin θ5 > 0`: the flange axis z6 points along −x4.
    Up,
    /// DH `sin θ5 < 0`: the flange axis points along +x4 (with the upper arm up and the forearm
    /// level, wrist 1 pointing down, the flange points down).
    Down,
}

/// One of the eight UR IK branches, encoded as `0..8`: `4·shoulder + 2·elbow + wrist` with
/// `Left/Up/Up = 0` and `Right/Down/Down = 1`. Labels change only at singular configurations
/// (shoulder: wrist point on the plane of joints 1 and 2; elbow: arm stretched or folded, DH
/// `sin θ3 = 0`; wrist: DH `sin θ5 = 0`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct UrBranch(u8);

impl UrBranch {
    /// All eight branches, by index.
    pub const ALL: [UrBranch; 8] = [
        UrBranch(0),
        UrBranch(1),
        UrBranch(2),
        UrBranch(3),
        UrBranch(4),
        UrBranch(5),
        UrBranch(6),
        UrBranch(7),
    ];

    /// The branch with these parts.
    pub fn new(shoulder: UrShoulder, elbow: UrElbow, wrist: UrWrist) -> Self {
        UrBranch(
            4 * u8::from(shoulder == UrShoulder::Right)
                + 2 * u8::from(elbow == UrElbow::Down)
                + u8::from(wrist == UrWrist::Down),
        )
    }

    /// The branch with index `i`, if `i < 8`.
    pub fn from_index(i: u8) -> Option<Self> {
        (i < 8).then_some(UrBranch(i))
    }

    /// Index `0..8`.
    pub fn index(self) -> u8 {
        self.0
    }

    /// The shoulder part.
    pub fn shoulder(self) -> UrShoulder {
        if self.0 & 4 == 0 {
            UrShoulder::Left
        } else {
            UrShoulder::Right
        }
    }

    /// The elbow part.
    pub fn elbow(self) -> UrElbow {
        if self.0 & 2 == 0 {
            UrElbow::Up
        } else {
            UrElbow::Down
        }
    }

    /// The wrist part.
    pub fn wrist(self) -> UrWrist {
        if self.0 & 1 == 0 {
            UrWrist::Up
        } else {
            UrWrist::Down
        }
    }

    /// A readable name such as `"left-elbow_up-wrist_down"`.
    pub fn name(self) -> &'static str {
        const NAMES: [&str; 8] = [
            "left-elbow_up-wrist_up",
            "left-elbow_up-wrist_down",
            "left-elbow_down-wrist_up",
            "left-elbow_down-wrist_down",
            "right-elbow_up-wrist_up",
            "right-elbow_up-wrist_down",
            "right-elbow_down-wrist_up",
            "right-elbow_down-wrist_down",
        ];
        NAMES[usize::from(self.0 & 7)]
    }
}

impl std::fmt::Display for UrBranch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One UR IK solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UrSolution {
    /// URDF joint values, radians.
    pub q: [f64; 6],
    /// The branch the solution belongs to.
    pub branch: UrBranch,
}

/// A Universal Robots arm: [`UrParameters`] and the [`UrFrameMap`] to its URDF, with forward
/// kinematics and closed-form IK over the eight [`UrBranch`]es. Immutable once built.
#[derive(Clone, Copy, Debug)]
pub struct UrArm {
    params: UrParameters,
    map: UrFrameMap,
    pose_dh_base: DAffine3,
    pose_flange_dh6: DAffine3,
    signs: [f64; 6],
}

impl UrArm {
    /// Combines parameters and a frame map.
    ///
    /// # Errors
    /// [`KinematicsError::BadArmParameters`] for non-finite values, zero a2 or a3, signs other
    /// than ±1 or non-rigid transforms.
    pub fn new(params: UrParameters, map: UrFrameMap) -> Result<Self> {
        params.validate()?;
        map.validate()?;
        Ok(Self {
            params,
            map,
            pose_dh_base: map.pose_base_dh.inverse(),
            pose_flange_dh6: map.pose_dh6_flange.inverse(),
            signs: map.signs.map(f64::from),
        })
    }

    /// An arm in DH conventions ([`UrFrameMap::IDENTITY`]), e.g. `UrArm::dh(UrParameters::UR5)`.
    ///
    /// # Errors
    /// As [`UrArm::new`].
    pub fn dh(params: UrParameters) -> Result<Self> {
        Self::new(params, UrFrameMap::IDENTITY)
    }

    /// Derives the arm from URDF-style joint frames (see [`UrParameters::from_joint_frames`]).
    ///
    /// # Errors
    /// As [`UrParameters::from_joint_frames`].
    pub fn from_joint_frames(
        joint_origins: &[DAffine3; 6],
        axes: &[DVec3; 6],
        pose_link6_flange: DAffine3,
    ) -> Result<Self> {
        let (params, map) =
            UrParameters::from_joint_frames(joint_origins, axes, pose_link6_flange)?;
        Self::new(params, map)
    }

    /// Derives the arm from a loaded [`Chain`] (its joint frames at zero, its flange).
    ///
    /// # Errors
    /// As [`UrParameters::from_joint_frames`].
    pub fn from_chain(chain: &Chain) -> Result<Self> {
        let links = chain.link_poses(&[0.0; 6]);
        let axes_base = chain.joint_axes(&[0.0; 6]);
        let joint_origins: [DAffine3; 6] =
            std::array::from_fn(|i| links[i].inverse() * links[i + 1]);
        let axes: [DVec3; 6] =
            std::array::from_fn(|i| links[i + 1].matrix3.transpose().mul_vec3(axes_base[i].1));
        Self::from_joint_frames(&joint_origins, &axes, chain.pose_link6_flange())
    }

    /// The DH parameters.
    pub fn parameters(&self) -> &UrParameters {
        &self.params
    }

    /// DH base ← URDF base.
    pub(crate) fn pose_dh_base(&self) -> DAffine3 {
        self.pose_dh_base
    }

    /// URDF flange ← DH frame 6.
    pub(crate) fn pose_flange_dh6(&self) -> DAffine3 {
        self.pose_flange_dh6
    }

    /// The URDF joint value enclosure of joint `i` at DH angles `t`.
    pub(crate) fn joint_interval(&self, i: usize, t: crate::Interval) -> crate::Interval {
        let (sign, offset) = (
            self.signs.get(i).copied().unwrap_or(1.0),
            self.map.offsets.get(i).copied().unwrap_or(0.0),
        );
        t.add_f(-offset).mul_f(sign)
    }

    /// The URDF-to-DH map.
    pub fn frame_map(&self) -> &UrFrameMap {
        &self.map
    }

    /// URDF base ← flange at URDF joint values `q`.
    pub fn fk(&self, q: &[f64; 6]) -> DAffine3 {
        self.map.pose_base_dh * self.params.fk_dh(&self.map.dh_angles(q)) * self.map.pose_dh6_flange
    }

    /// The branch of URDF joint values `q` (agrees with the labels of [`UrArm::ik`] away from
    /// singular configurations).
    pub fn branch_of(&self, q: &[f64; 6]) -> UrBranch {
        let p = &self.params;
        let t = self.map.dh_angles(q);
        let t23 = t[1] + t[2];
        let t234 = t23 + t[3];
        // p5 · x1: the wrist point's coordinate along x1 in the arm plane.
        let along_x1 = p.a2 * t[1].cos() + p.a3 * t23.cos() + p.d5 * t234.sin();
        let shoulder = if along_x1 < 0.0 {
            UrShoulder::Left
        } else {
            UrShoulder::Right
        };
        let elbow = if (t[2].sin() >= 0.0) == (shoulder == UrShoulder::Left) {
            UrElbow::Up
        } else {
            UrElbow::Down
        };
        let wrist = if t[4].sin() >= 0.0 {
            UrWrist::Up
        } else {
            UrWrist::Down
        };
        UrBranch::new(shoulder, elbow, wrist)
    }

    /// The IK solutions for URDF base ← flange by branch index ([`UrBranch::index`]), URDF
    /// joint values wrapped to (−π, π]; `None` where the branch has no solution. No allocation.
    ///
    /// At singular poses branches meet: the coinciding branches each list an (equivalent)
    /// solution. Every solution reproduces the pose to 1e-9 (position and angle); a candidate
    /// that does not (only possible within rounding of a singular or unreachable pose) is left
    /// out.
    pub fn ik_by_branch(&self, pose_base_flange: &DAffine3) -> [Option<[f64; 6]>; 8] {
        let mut out = [None; 8];
        if !pose_base_flange.is_finite() {
            return out;
        }
        let target = self.pose_dh_base * *pose_base_flange * self.pose_flange_dh6;
        for (index, theta) in self.solve_dh(&target).into_iter().enumerate() {
            let Some(theta) = theta else { continue };
            let q: [f64; 6] =
                std::array::from_fn(|i| wrap_pi(self.signs[i] * (theta[i] - self.map.offsets[i])));
            if same_pose(&self.fk(&q), pose_base_flange) {
                out[index] = Some(q);
            }
        }
        out
    }

    /// All IK solutions for URDF base ← flange, sorted by branch, joint values in (−π, π].
    /// Empty when the pose is unreachable or not finite.
    pub fn ik(&self, pose_base_flange: &DAffine3) -> Vec<UrSolution> {
        self.ik_by_branch(pose_base_flange)
            .into_iter()
            .zip(UrBranch::ALL)
            .filter_map(|(q, branch)| q.map(|q| UrSolution { q, branch }))
            .collect()
    }

    /// The IK solutions within joint limits: each joint value moved by 2πk into its limits
    /// (nearest the middle of the range when several fit; values within 1e-10 rad outside a
    /// limit are clamped onto it).
    pub fn ik_within(&self, pose_base_flange: &DAffine3, limits: &JointLimits) -> Vec<UrSolution> {
        let mut out = Vec::with_capacity(8);
        for s in self.ik(pose_base_flange) {
            let mut q = [0.0; 6];
            let mut ok = true;
            for (i, slot) in q.iter_mut().enumerate() {
                match wrap_into(s.q[i], limits.lower[i], limits.upper[i], LIMIT_SLACK) {
                    Some(v) => *slot = v,
                    None => ok = false,
                }
            }
            if ok {
                out.push(UrSolution {
                    q,
                    branch: s.branch,
                });
            }
        }
        out
    }

    /// The closed form on the DH model: DH base ← DH frame 6 → DH angles by branch index.
    fn solve_dh(&self, target: &DAffine3) -> [Option<[f64; 6]>; 8] {
        let p = &self.params;
        let mut out = [None; 8];
        let r = target.matrix3;
        let (x6, y6, z6) = (r.x_axis, r.y_axis, r.z_axis);
        let p5 = target.translation - p.d6 * z6;
        // Shoulder: p5 · z1 = d4 with z1 = (sin θ1, −cos θ1, 0).
        let radial2 = p5.x * p5.x + p5.y * p5.y;
        let d4_2 = p.d4 * p.d4;
        let mut disc = radial2 - d4_2;
        if disc < 0.0 {
            if disc < -1e-12 * radial2.max(d4_2).max(1e-12) {
                return out;
            }
            disc = 0.0;
        }
        let h = disc.sqrt();
        let phi = p5.y.atan2(p5.x);
        for (shoulder, h_signed) in [(UrShoulder::Left, -h), (UrShoulder::Right, h)] {
            let theta1 = phi + p.d4.atan2(h_signed);
            let (s1, c1) = theta1.sin_cos();
            let x1 = DVec3::new(c1, s1, 0.0);
            let z1 = DVec3::new(s1, -c1, 0.0);
            // Wrist: cos θ5 = z6 · z1; z1 in frame 6 = (s5 c6, −s5 s6, c5).
            let zx = z1.dot(x6);
            let zy = z1.dot(y6);
            let c5 = z1.dot(z6);
            let s5_abs = zx.hypot(zy);
            for (wrist, sigma) in [(UrWrist::Up, 1.0), (UrWrist::Down, -1.0)] {
                let theta5 = (sigma * s5_abs).atan2(c5);
                let theta6 = (-sigma * zy).atan2(sigma * zx);
                let (s5, c5b) = theta5.sin_cos();
                let (s6, c6) = theta6.sin_cos();
                // Frame 4 ← frame 6 rotation: Rz(θ5) Rx(−π/2) Rz(θ6).
                let r46: DMat3 = rot_z(c5b, s5) * rot_x_quarter(false) * rot_z(c6, s6);
                let r4 = r * r46.transpose();
                let x4 = r4.x_axis;
                let z4 = r4.z_axis;
                let p4 = p5 - p.d5 * z4;
                let v = p4 - DVec3::new(0.0, 0.0, p.d1);
                let u = v.dot(x1);
                let w = v.z;
                let c3 = (u * u + w * w - p.a2 * p.a2 - p.a3 * p.a3) / (2.0 * p.a2 * p.a3);
                if c3.is_nan() || c3.abs() > 1.0 + 1e-12 {
                    continue;
                }
                let c3 = c3.clamp(-1.0, 1.0);
                let s3_abs = ((1.0 - c3) * (1.0 + c3)).sqrt();
                let theta234 = x4.z.atan2(x4.dot(x1));
                for s3 in [s3_abs, -s3_abs] {
                    let theta3 = s3.atan2(c3);
                    let theta2 = w.atan2(u) - (p.a3 * s3).atan2(p.a2 + p.a3 * c3);
                    let theta4 = theta234 - theta2 - theta3;
                    let elbow = if (s3 >= 0.0) == (shoulder == UrShoulder::Left) {
                        UrElbow::Up
                    } else {
                        UrElbow::Down
                    };
                    let branch = UrBranch::new(shoulder, elbow, wrist);
                    out[usize::from(branch.index())] =
                        Some([theta1, theta2, theta3, theta4, theta5, theta6]);
                }
            }
        }
        out
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn dh_zero_pose_is_the_published_one() {
        let p = UrParameters::UR5;
        let pose = p.fk_dh(&[0.0; 6]);
        let expected = DVec3::new(p.a2 + p.a3, -p.d4 - p.d6, p.d1 - p.d5);
        assert!((pose.translation - expected).length() < 1e-12);
        assert!((pose.matrix3.z_axis - DVec3::new(0.0, -1.0, 0.0)).length() < 1e-12);
    }

    #[test]
    fn all_eight_branches_at_a_generic_pose() {
        let arm = UrArm::dh(UrParameters::UR5).unwrap();
        let q = [0.3, -1.1, 1.2, -0.7, 0.9, 0.4];
        let pose = arm.fk(&q);
        let sols = arm.ik(&pose);
        assert_eq!(sols.len(), 8);
        for s in &sols {
            let (dp, da) = pose_error(&arm.fk(&s.q), &pose);
            assert!(dp < 1e-10 && da < 1e-10, "{}: {dp} {da}", s.branch);
            assert_eq!(arm.branch_of(&s.q), s.branch);
        }
    }
}
