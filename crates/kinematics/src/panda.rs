//! Analytic inverse kinematics of the Franka Emika Panda (7 revolute joints) with joint 7 as
//! the redundancy parameter: up to eight solutions per value of q7, joint limits applied.
//!
//! **Model.** Modified (Craig) DH as Franka publishes it, `T(i−1,i) = Rx(αi−1) Tx(ai−1) Rz(θi)
//! Tz(di)` with α = (0, −π/2, π/2, π/2, −π/2, π/2, π/2), a = (0, 0, 0, a4, a5, 0, a7), d =
//! (d1, 0, d3, 0, d5, 0, 0) and the flange at `d_flange` along joint 7 ([`PandaParameters`]).
//! The URDF differs from it by a base transform, joint directions, zero offsets and a flange
//! transform ([`PandaFrameMap`]), derived from the URDF's joint frames by
//! [`PandaParameters::from_joint_frames`].
//!
//! **Inverse kinematics** (the geometric method of He & Liu 2021, derived again on this model).
//! Given q7, the flange pose fixes frame 6: its origin is the wrist point W where axes 5 and 6
//! cross. Axes 1, 2, 3 cross at the shoulder point S = (0, 0, d1), and S and W both lie in the
//! plane normal to axis 4 through the elbow, at distances `L24 = |(a4, d3)|` and
//! `L46 = |(a5, d5)|` from it: `|SW|` fixes θ4 up to two roots (the elbow). In frame 6 the
//! vector W→S is `(ex c5 c6 + ey s6, −ex c5 s6 + ey c6, ex s5)` with `(ex, ey)` known from θ4,
//! which gives two roots θ6 (the wrist) and then θ5. Frame 4 and so frame 3 follow; frame 3's z
//! axis is `(cos θ1 sin θ2, sin θ1 sin θ2, cos θ2)`, two roots (θ1, θ2) and (θ1 + π, −θ2) (the
//! shoulder); θ3 closes frame 3. He & Liu keep one root of θ4 and so four solutions; the second
//! root lies within the Panda's joint-4 range too, for q4 ∈ (−0.467, −0.0698] (the elbow bent
//! past straight), which is why eight branches are listed here. Every solution is checked
//! against the pose by forward kinematics.

use glam::{DAffine3, DMat3, DVec3};
use serde::{Deserialize, Serialize};

use crate::error::{KinematicsError, Result};
use crate::joint_lines::{
    ARM_MODEL_TOLERANCE, chain_fk, check_configurations, closest_points, figure, frame,
    lines_at_zero, perpendicular_error, pose_error, rot_x_quarter, rot_z, same_pose, sign_of,
    signed_angle, wrap_into, wrap_pi,
};

const ARM: &str = "Panda";

/// Slack (radians) by which a solution may cross a joint limit before it is clamped onto it.
const LIMIT_SLACK: f64 = 1e-10;

/// Modified-DH parameters of a Franka Emika Panda (metres), as Franka publishes them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PandaParameters {
    /// Height of the shoulder point (where axes 1, 2, 3 cross) above the base.
    pub d1: f64,
    /// Upper arm: the shoulder point to the foot of the joint 3-4 common normal, along axis 3.
    pub d3: f64,
    /// Joint 3-4 common normal (the elbow offset out).
    pub a4: f64,
    /// Joint 4-5 common normal (the elbow offset back; negative for the Panda).
    pub a5: f64,
    /// Forearm: along axis 5 to the wrist point where axes 5 and 6 cross.
    pub d5: f64,
    /// Joint 6-7 common normal.
    pub a7: f64,
    /// Joint 6-7 common normal to the flange, along axis 7.
    pub d_flange: f64,
}

impl PandaParameters {
    /// The Panda's published DH (flange = `panda_link8`).
    pub const PANDA: Self = Self {
        d1: 0.333,
        d3: 0.316,
        a4: 0.0825,
        a5: -0.0825,
        d5: 0.384,
        a7: 0.088,
        d_flange: 0.107,
    };

    /// Checks that every length is finite and that the upper arm and forearm are not zero.
    ///
    /// # Errors
    /// [`KinematicsError::BadArmParameters`].
    pub fn validate(&self) -> Result<()> {
        let values = [
            self.d1,
            self.d3,
            self.a4,
            self.a5,
            self.d5,
            self.a7,
            self.d_flange,
        ];
        if values.iter().any(|v| !v.is_finite()) {
            return Err(KinematicsError::BadArmParameters {
                arm: ARM,
                message: format!("lengths must be finite, got {values:?}"),
            });
        }
        if self.a4.hypot(self.d3) <= ARM_MODEL_TOLERANCE
            || self.a5.hypot(self.d5) <= ARM_MODEL_TOLERANCE
        {
            return Err(KinematicsError::BadArmParameters {
                arm: ARM,
                message: format!(
                    "the upper arm (a4, d3) = ({}, {}) and the forearm (a5, d5) = ({}, {}) must not be zero",
                    self.a4, self.d3, self.a5, self.d5
                ),
            });
        }
        Ok(())
    }

    /// DH frame i−1 ← DH frame i for joint `i` (1-based) at DH angle `theta`.
    fn link(&self, i: usize, theta: f64) -> DAffine3 {
        let (s, c) = theta.sin_cos();
        // (α as Some(+π/2) / Some(−π/2) / None for 0, a, d)
        let (alpha, a, d) = match i {
            1 => (None, 0.0, self.d1),
            2 => (Some(false), 0.0, 0.0),
            3 => (Some(true), 0.0, self.d3),
            4 => (Some(true), self.a4, 0.0),
            5 => (Some(false), self.a5, self.d5),
            6 => (Some(true), 0.0, 0.0),
            _ => (Some(true), self.a7, 0.0),
        };
        let rz = rot_z(c, s);
        match alpha {
            None => DAffine3::from_mat3_translation(rz, DVec3::new(a, 0.0, d)),
            Some(plus) => {
                let sa = if plus { 1.0 } else { -1.0 };
                DAffine3::from_mat3_translation(
                    rot_x_quarter(plus) * rz,
                    DVec3::new(a, -sa * d, 0.0),
                )
            }
        }
    }

    /// DH base ← DH flange (frame 7 moved by `d_flange` along its z) at DH angles `theta`.
    pub fn fk_dh(&self, theta: &[f64; 7]) -> DAffine3 {
        let mut pose = DAffine3::IDENTITY;
        for (i, &t) in theta.iter().enumerate() {
            pose *= self.link(i + 1, t);
        }
        pose * DAffine3::from_translation(DVec3::new(0.0, 0.0, self.d_flange))
    }

    /// Derives the DH parameters and the URDF-to-DH map from URDF-style joint frames.
    ///
    /// `joint_origins[i]` is link i ← joint i+1 frame at the zero configuration (fixed joints
    /// folded in), `axes[i]` the joint axis in its joint frame, `pose_link7_flange` link 7 ←
    /// flange. The axes must have the Panda's structure: axes 1, 2, 3 crossing in one point with
    /// 1 ⟂ 2 ⟂ 3, 3 ⟂ 4 ⟂ 5, the common normals of 3-4 and 4-5 meeting axis 4 in one point,
    /// axes 5 and 6 crossing at right angles, 6 ⟂ 7 with their common normal meeting axis 6 at
    /// that crossing (to [`ARM_MODEL_TOLERANCE`]).
    ///
    /// The choices left open by DH are fixed so that the Panda's URDF gives Franka's table:
    /// d1, d3, d5, d_flange ≥ 0 and a4, a7 ≥ 0 (joint directions flipped where needed; a5's
    /// sign then follows from the geometry), joint 2 keeps its URDF direction, zero offsets
    /// for joints 1 and 7.
    ///
    /// # Errors
    /// [`KinematicsError::ArmStructure`] naming the first structural check that fails, with its
    /// figure; [`KinematicsError::ArmModelMismatch`] if the derived model does not reproduce
    /// the frames' forward kinematics to 1e-9 at a set of check configurations.
    pub fn from_joint_frames(
        joint_origins: &[DAffine3; 7],
        axes: &[DVec3; 7],
        pose_link7_flange: DAffine3,
    ) -> Result<(PandaParameters, PandaFrameMap)> {
        let (lines, unit_axes, pose_base_flange0) =
            lines_at_zero(ARM, joint_origins, axes, &pose_link7_flange)?;
        let structure = |problem: String| KinematicsError::ArmStructure { arm: ARM, problem };
        let u: [DVec3; 7] = lines.map(|l| l.dir);
        let tol = ARM_MODEL_TOLERANCE;
        for i in 0..6 {
            let e = perpendicular_error(u[i], u[i + 1]);
            if e > tol {
                return Err(structure(format!(
                    "joints {} and {} axes are not perpendicular: {} rad from 90°",
                    i + 1,
                    i + 2,
                    figure(e)
                )));
            }
        }
        // Perpendicular pairs are not parallel, so their common normals exist.
        let normal = |i: usize| -> Result<(DVec3, DVec3)> {
            closest_points(&lines[i], &lines[i + 1]).ok_or_else(|| {
                structure(format!("joints {} and {} axes are parallel", i + 1, i + 2))
            })
        };
        let (s12a, s12b) = normal(0)?;
        let (s23a, s23b) = normal(1)?;
        let spread = (s12a - s12b)
            .length()
            .max((s23a - s23b).length())
            .max((s12a - s23a).length());
        if spread > tol {
            return Err(structure(format!(
                "joints 1-3 axes do not meet in one point: {} m apart",
                figure(spread)
            )));
        }
        let s = s12a;
        let (p3, p4) = normal(2)?;
        let (q4, q5) = normal(3)?;
        let d4 = (q4 - p4).length();
        if d4 > tol {
            return Err(structure(format!(
                "the common normals of joints 3-4 and 4-5 meet joint 4's axis {} m apart",
                figure(d4)
            )));
        }
        let (w5, w6) = normal(4)?;
        let gap = (w5 - w6).length();
        if gap > tol {
            return Err(structure(format!(
                "joints 5 and 6 axes do not intersect: {} m apart",
                figure(gap)
            )));
        }
        let w = w5;
        let (r6, r7) = normal(5)?;
        let d6 = (r6 - w).length();
        if d6 > tol {
            return Err(structure(format!(
                "the common normal of joints 6 and 7 meets joint 6's axis {} m from the joint 5-6 crossing",
                figure(d6)
            )));
        }
        let o0 = lines[0].foot(DVec3::ZERO);
        let flange_foot = lines[6].foot(pose_base_flange0.translation);

        // Joint directions (see the doc comment).
        let s1 = sign_of((s - o0).dot(u[0]));
        let s2 = 1.0;
        let s3 = sign_of((p3 - s).dot(u[2]));
        let s4 = s3 * sign_of((p4 - p3).dot(u[2].cross(u[3])));
        let s5 = sign_of((w - q5).dot(u[4]));
        let s7 = sign_of((flange_foot - r7).dot(u[6]));
        let s6 = s7 * sign_of((r7 - r6).dot(u[5].cross(u[6])));
        let signs = [s1, s2, s3, s4, s5, s6, s7];
        let z: [DVec3; 7] = std::array::from_fn(|i| signs[i] * u[i]);
        // x_{i-1} = sgn(sin α_{i-1}) z_{i-1} × z_i for the right-angled pairs.
        let x1 = z[1].cross(z[0]).normalize();
        let x2 = z[1].cross(z[2]).normalize();
        let x3 = z[2].cross(z[3]).normalize();
        let x4 = z[4].cross(z[3]).normalize();
        let x5 = z[4].cross(z[5]).normalize();
        let x6 = z[5].cross(z[6]).normalize();
        let params = PandaParameters {
            d1: (s - o0).dot(z[0]),
            d3: (p3 - s).dot(z[2]),
            a4: (p4 - p3).dot(x3),
            a5: (q5 - q4).dot(x4),
            d5: (w - q5).dot(z[4]),
            a7: (r7 - r6).dot(x6),
            d_flange: (flange_foot - r7).dot(z[6]),
        };
        let offsets = [
            0.0,
            signed_angle(x1, x2, z[1]),
            signed_angle(x2, x3, z[2]),
            signed_angle(x3, x4, z[3]),
            signed_angle(x4, x5, z[4]),
            signed_angle(x5, x6, z[5]),
            0.0,
        ];
        let pose_base_dh = frame(o0, x1, z[0]);
        let dh_flange0 = frame(r7 + params.d_flange * z[6], x6, z[6]);
        let map = PandaFrameMap {
            pose_base_dh,
            signs: signs.map(|s| if s < 0.0 { -1 } else { 1 }),
            offsets,
            pose_dh_flange: dh_flange0.inverse() * pose_base_flange0,
        };
        // The structure checks used lines only: check the model against the frames' FK.
        let arm = PandaArm::new(params, map, PandaLimits::UNLIMITED)?;
        for q in check_configurations::<7>() {
            let urdf = chain_fk(joint_origins, &unit_axes, &pose_link7_flange, &q);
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

/// How a URDF's joint values and frames map onto the DH model of [`PandaParameters`]:
/// DH angle `θi = signs[i]·q[i] + offsets[i]`, and URDF base ← flange =
/// `pose_base_dh · fk_dh(θ) · pose_dh_flange`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PandaFrameMap {
    /// URDF base ← DH base frame.
    pub pose_base_dh: DAffine3,
    /// Direction of each URDF joint relative to its DH axis, +1 or −1.
    pub signs: [i8; 7],
    /// DH angle at URDF joint value zero, radians.
    pub offsets: [f64; 7],
    /// DH flange ← URDF flange.
    pub pose_dh_flange: DAffine3,
}

impl PandaFrameMap {
    /// The identity map (Franka's URDF `panda_link0` … `panda_link8` is exactly the DH model).
    pub const IDENTITY: Self = Self {
        pose_base_dh: DAffine3::IDENTITY,
        signs: [1; 7],
        offsets: [0.0; 7],
        pose_dh_flange: DAffine3::IDENTITY,
    };

    /// DH angles of URDF joint values `q`.
    pub fn dh_angles(&self, q: &[f64; 7]) -> [f64; 7] {
        std::array::from_fn(|i| f64::from(self.signs[i]) * q[i] + self.offsets[i])
    }

    /// URDF joint values of DH angles `theta` (not wrapped).
    pub fn joint_values(&self, theta: &[f64; 7]) -> [f64; 7] {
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
            ("pose_dh_flange", self.pose_dh_flange),
        ] {
            if !pose.is_finite() || (pose.matrix3.determinant() - 1.0).abs() > 1e-9 {
                return Err(bad(format!("{name} is not a finite rigid transform")));
            }
        }
        Ok(())
    }
}

/// Joint limits of a Panda (URDF joint values, radians, inclusive).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PandaLimits {
    /// Lower limit of each joint.
    pub lower: [f64; 7],
    /// Upper limit of each joint.
    pub upper: [f64; 7],
}

impl PandaLimits {
    /// The Panda's published limits.
    pub const PUBLISHED: Self = Self {
        lower: [
            -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973,
        ],
        upper: [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973],
    };

    /// No limits: every joint over (−π, π] (the value of q7 is taken as given).
    pub const UNLIMITED: Self = Self {
        lower: [-std::f64::consts::PI; 7],
        upper: [std::f64::consts::PI; 7],
    };

    /// Whether every joint value lies within its limits.
    pub fn contains(&self, q: &[f64; 7]) -> bool {
        (0..7).all(|i| q[i] >= self.lower[i] && q[i] <= self.upper[i])
    }

    /// `n` values of q7 at the centres of `n` equal cells of joint 7's range (the redundancy
    /// samples of [`PandaArm::ik_sampled`] at a resolution of `range / n`).
    pub fn q7_samples(&self, n: usize) -> Vec<f64> {
        let (lo, hi) = (self.lower[6], self.upper[6]);
        let step = (hi - lo) / n.max(1) as f64;
        (0..n).map(|k| lo + (k as f64 + 0.5) * step).collect()
    }

    fn validate(&self) -> Result<()> {
        for i in 0..7 {
            let (lo, hi) = (self.lower[i], self.upper[i]);
            if !lo.is_finite() || !hi.is_finite() || lo > hi {
                return Err(KinematicsError::BadArmParameters {
                    arm: ARM,
                    message: format!(
                        "joint {} limits [{lo}, {hi}] must be finite with lower <= upper",
                        i + 1
                    ),
                });
            }
        }
        Ok(())
    }
}

/// The shoulder part of a Panda branch, by the sign of DH θ2.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PandaShoulder {
    /// θ2 ≥ 0: the upper arm leans towards +x1 (joint 1's azimuth).
    Front,
    /// θ2 < 0: the upper arm leans towards −x1 (joint 1 turned by π, joint 2 mirrored).
    Back,
}

/// The elbow part of a Panda branch: the two roots of θ4 for one shoulder–wrist distance.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PandaElbow {
    /// `sin(θ4 − β) ≥ 0` with `β = atan2(a4 d5 − d3 a5, −a4 a5 − d3 d5)`: the Panda's usual
    /// elbow (q4 from −3.0718 to −0.467).
    Bent,
    /// `sin(θ4 − β) < 0`: the elbow bent past straight (for the Panda q4 ∈ (−0.467, −0.0698]
    /// within its limits).
    Reversed,
}

/// The wrist part of a Panda branch: the two roots of θ6 for one elbow.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PandaWrist {
    /// `ex · cos θ5 ≥ 0`, `ex` the x4 component of the wrist-to-shoulder vector: the triple
    /// product of (shoulder → wrist, axis 6, axis 5) is ≥ 0.
    Positive,
    /// `ex · cos θ5 < 0`.
    Negative,
}

/// One of the eight Panda IK branches for a given q7, encoded as `0..8`:
/// `4·shoulder + 2·elbow + wrist` with `Front/Bent/Positive = 0`. Labels change only at
/// configurations singular for the given q7 (shoulder: axes 1 and 3 aligned; elbow: arm
/// stretched or folded; wrist: the two θ6 roots meet, `ex · cos θ5 = 0`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct PandaBranch(u8);

impl PandaBranch {
    /// All eight branches, by index.
    pub const ALL: [PandaBranch; 8] = [
        PandaBranch(0),
        PandaBranch(1),
        PandaBranch(2),
        PandaBranch(3),
        PandaBranch(4),
        PandaBranch(5),
        PandaBranch(6),
        PandaBranch(7),
    ];

    /// The branch with these parts.
    pub fn new(shoulder: PandaShoulder, elbow: PandaElbow, wrist: PandaWrist) -> Self {
        PandaBranch(
            4 * u8::from(shoulder == PandaShoulder::Back)
                + 2 * u8::from(elbow == PandaElbow::Reversed)
                + u8::from(wrist == PandaWrist::Negative),
        )
    }

    /// The branch with index `i`, if `i < 8`.
    pub fn from_index(i: u8) -> Option<Self> {
        (i < 8).then_some(PandaBranch(i))
    }

    /// Index `0..8`.
    pub fn index(self) -> u8 {
        self.0
    }

    /// The shoulder part.
    pub fn shoulder(self) -> PandaShoulder {
        if self.0 & 4 == 0 {
            PandaShoulder::Front
        } else {
            PandaShoulder::Back
        }
    }

    /// The elbow part.
    pub fn elbow(self) -> PandaElbow {
        if self.0 & 2 == 0 {
            PandaElbow::Bent
        } else {
            PandaElbow::Reversed
        }
    }

    /// The wrist part.
    pub fn wrist(self) -> PandaWrist {
        if self.0 & 1 == 0 {
            PandaWrist::Positive
        } else {
            PandaWrist::Negative
        }
    }

    /// A readable name such as `"front-bent-wrist_pos"`.
    pub fn name(self) -> &'static str {
        const NAMES: [&str; 8] = [
            "front-bent-wrist_pos",
            "front-bent-wrist_neg",
            "front-reversed-wrist_pos",
            "front-reversed-wrist_neg",
            "back-bent-wrist_pos",
            "back-bent-wrist_neg",
            "back-reversed-wrist_pos",
            "back-reversed-wrist_neg",
        ];
        NAMES[usize::from(self.0 & 7)]
    }
}

impl std::fmt::Display for PandaBranch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One Panda IK solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PandaSolution {
    /// URDF joint values within the limits; `q[6]` is the requested q7 exactly.
    pub q: [f64; 7],
    /// The branch the solution belongs to (for that q7).
    pub branch: PandaBranch,
    /// Index of its q7 value in the samples given to [`PandaArm::ik_sampled`] (0 otherwise).
    pub sample: usize,
}

/// A Franka Emika Panda: [`PandaParameters`], the [`PandaFrameMap`] to its URDF and its joint
/// limits, with forward kinematics and analytic IK for a given q7. Immutable once built.
#[derive(Clone, Copy, Debug)]
pub struct PandaArm {
    params: PandaParameters,
    map: PandaFrameMap,
    limits: PandaLimits,
    pose_dh_base: DAffine3,
    pose_flange_dh: DAffine3,
    signs: [f64; 7],
    /// |(a4, d3)|, |(a5, d5)|, β (see [`PandaElbow`]).
    l24: f64,
    l46: f64,
    beta: f64,
}

impl PandaArm {
    /// The Panda with its published parameters, URDF = DH, and the published limits.
    pub fn panda() -> Self {
        Self::build(
            PandaParameters::PANDA,
            PandaFrameMap::IDENTITY,
            PandaLimits::PUBLISHED,
        )
    }

    /// Combines parameters, a frame map and joint limits.
    ///
    /// # Errors
    /// [`KinematicsError::BadArmParameters`] for non-finite values, a zero upper arm or
    /// forearm, signs other than ±1, non-rigid transforms or inverted limits.
    pub fn new(params: PandaParameters, map: PandaFrameMap, limits: PandaLimits) -> Result<Self> {
        params.validate()?;
        map.validate()?;
        limits.validate()?;
        Ok(Self::build(params, map, limits))
    }

    fn build(params: PandaParameters, map: PandaFrameMap, limits: PandaLimits) -> Self {
        let p = &params;
        Self {
            params,
            map,
            limits,
            pose_dh_base: map.pose_base_dh.inverse(),
            pose_flange_dh: map.pose_dh_flange.inverse(),
            signs: map.signs.map(f64::from),
            l24: p.a4.hypot(p.d3),
            l46: p.a5.hypot(p.d5),
            beta: (p.a4 * p.d5 - p.d3 * p.a5).atan2(-p.a4 * p.a5 - p.d3 * p.d5),
        }
    }

    /// Derives the arm from URDF-style joint frames (see
    /// [`PandaParameters::from_joint_frames`]) with the given limits.
    ///
    /// # Errors
    /// As [`PandaParameters::from_joint_frames`] and [`PandaArm::new`].
    pub fn from_joint_frames(
        joint_origins: &[DAffine3; 7],
        axes: &[DVec3; 7],
        pose_link7_flange: DAffine3,
        limits: PandaLimits,
    ) -> Result<Self> {
        let (params, map) =
            PandaParameters::from_joint_frames(joint_origins, axes, pose_link7_flange)?;
        Self::new(params, map, limits)
    }

    /// DH base ← URDF base.
    pub(crate) fn pose_dh_base(&self) -> DAffine3 {
        self.pose_dh_base
    }

    /// URDF flange ← DH flange.
    pub(crate) fn pose_flange_dh(&self) -> DAffine3 {
        self.pose_flange_dh
    }

    /// The DH angle of joint 7 at URDF value `q7`.
    pub(crate) fn joint7_dh(&self, q7: f64) -> f64 {
        self.signs[6] * q7 + self.map.offsets[6]
    }

    /// |(a4, d3)|, |(a5, d5)| and β (see [`PandaElbow`]).
    pub(crate) fn elbow_lengths(&self) -> (f64, f64, f64) {
        (self.l24, self.l46, self.beta)
    }

    /// The URDF joint value enclosure of joint `i` at DH angles `t`.
    pub(crate) fn joint_interval(&self, i: usize, t: crate::Interval) -> crate::Interval {
        let (sign, offset) = (
            self.signs.get(i).copied().unwrap_or(1.0),
            self.map.offsets.get(i).copied().unwrap_or(0.0),
        );
        t.add_f(-offset).mul_f(sign)
    }

    /// The DH parameters.
    pub fn parameters(&self) -> &PandaParameters {
        &self.params
    }

    /// The URDF-to-DH map.
    pub fn frame_map(&self) -> &PandaFrameMap {
        &self.map
    }

    /// The joint limits.
    pub fn limits(&self) -> &PandaLimits {
        &self.limits
    }

    /// URDF base ← flange at URDF joint values `q`.
    pub fn fk(&self, q: &[f64; 7]) -> DAffine3 {
        self.map.pose_base_dh * self.params.fk_dh(&self.map.dh_angles(q)) * self.map.pose_dh_flange
    }

    /// The branch of URDF joint values `q` (agrees with the labels of the IK for `q[6]` away
    /// from singular configurations).
    pub fn branch_of(&self, q: &[f64; 7]) -> PandaBranch {
        let t = self.map.dh_angles(q);
        let shoulder = if t[1].sin() >= 0.0 {
            PandaShoulder::Front
        } else {
            PandaShoulder::Back
        };
        let elbow = if (t[3] - self.beta).sin() >= 0.0 {
            PandaElbow::Bent
        } else {
            PandaElbow::Reversed
        };
        let (ex, _) = self.elbow_vector(t[3]);
        let wrist = if ex * t[4].cos() >= 0.0 {
            PandaWrist::Positive
        } else {
            PandaWrist::Negative
        };
        PandaBranch::new(shoulder, elbow, wrist)
    }

    /// IK solutions for URDF base ← flange with joint 7 at `q7`, within the arm's limits,
    /// sorted by branch; `q[6] == q7` exactly. Empty when q7 is outside its limits or the pose
    /// is unreachable with it.
    pub fn ik(&self, pose_base_flange: &DAffine3, q7: f64) -> Vec<[f64; 7]> {
        let mut out = Vec::with_capacity(8);
        self.solve(pose_base_flange, q7, 0, &self.limits, &mut out);
        out.into_iter().map(|s| s.q).collect()
    }

    /// As [`PandaArm::ik`], with the branch of each solution.
    pub fn ik_branches(&self, pose_base_flange: &DAffine3, q7: f64) -> Vec<PandaSolution> {
        let mut out = Vec::with_capacity(8);
        self.solve(pose_base_flange, q7, 0, &self.limits, &mut out);
        out
    }

    /// IK solutions for every q7 in `samples` (e.g. [`PandaLimits::q7_samples`]) within
    /// `limits`, ordered by sample then branch; each solution names its sample and branch, so
    /// a caller can follow one branch along a path.
    pub fn ik_sampled(
        &self,
        pose_base_flange: &DAffine3,
        samples: &[f64],
        limits: &PandaLimits,
    ) -> Vec<PandaSolution> {
        let mut out = Vec::with_capacity(4 * samples.len());
        for (k, &q7) in samples.iter().enumerate() {
            self.solve(pose_base_flange, q7, k, limits, &mut out);
        }
        out
    }

    /// `(ex, ey)`: the wrist-to-shoulder vector in frame 4 (its z component is 0) at DH θ4.
    fn elbow_vector(&self, theta4: f64) -> (f64, f64) {
        let p = &self.params;
        let (s4, c4) = theta4.sin_cos();
        (-c4 * p.a4 - s4 * p.d3 - p.a5, s4 * p.a4 - c4 * p.d3 - p.d5)
    }

    fn solve(
        &self,
        pose_base_flange: &DAffine3,
        q7: f64,
        sample: usize,
        limits: &PandaLimits,
        out: &mut Vec<PandaSolution>,
    ) {
        if !pose_base_flange.is_finite()
            || !q7.is_finite()
            || q7 < limits.lower[6]
            || q7 > limits.upper[6]
        {
            return;
        }
        let theta7 = self.signs[6] * q7 + self.map.offsets[6];
        let target = self.pose_dh_base * *pose_base_flange * self.pose_flange_dh;
        for (index, theta) in self.solve_dh(&target, theta7).into_iter().enumerate() {
            let Some(theta) = theta else { continue };
            let mut q = [q7; 7];
            let mut ok = true;
            for i in 0..6 {
                let v = self.signs[i] * (theta[i] - self.map.offsets[i]);
                match wrap_into(v, limits.lower[i], limits.upper[i], LIMIT_SLACK) {
                    Some(v) => q[i] = v,
                    None => ok = false,
                }
            }
            if ok && same_pose(&self.fk(&q), pose_base_flange) {
                out.push(PandaSolution {
                    q,
                    branch: PandaBranch(index as u8),
                    sample,
                });
            }
        }
    }

    /// The geometric solution on the DH model: DH base ← DH flange and θ7 → DH angles θ1..θ6
    /// by branch index.
    fn solve_dh(&self, target: &DAffine3, theta7: f64) -> [Option<[f64; 6]>; 8] {
        let p = &self.params;
        let mut out = [None; 8];
        let r07 = target.matrix3;
        let p7 = target.translation - p.d_flange * r07.z_axis;
        let (s7, c7) = theta7.sin_cos();
        // Frame 6 = frame 7 · (Rx(π/2) Tx(a7) Rz(θ7))⁻¹.
        let r06 = r07 * rot_z(c7, -s7) * rot_x_quarter(false);
        let w = p7 - p.a7 * r06.x_axis;
        let sw = DVec3::new(0.0, 0.0, p.d1) - w;
        let dist = sw.length();
        // Elbow: A cos θ4 + B sin θ4 = K with R = L24 L46; R ± K from the triangle's slack.
        let (l24, l46) = (self.l24, self.l46);
        let outer = l24 + l46 - dist;
        let inner = dist - (l24 - l46).abs();
        let slack = 1e-9;
        if !(outer >= -slack && inner >= -slack) {
            return out;
        }
        let r_plus_k = outer.max(0.0) * (l24 + l46 + dist) * 0.5;
        let r_minus_k = inner.max(0.0) * (dist + (l24 - l46).abs()) * 0.5;
        let k = 0.5 * (l24 * l24 + l46 * l46 - dist * dist);
        let root = (r_plus_k * r_minus_k).sqrt();
        // W → S in frame 6.
        let v1 = sw.dot(r06.x_axis);
        let v2 = sw.dot(r06.y_axis);
        let v3 = sw.dot(r06.z_axis);
        let rho2 = v1 * v1 + v2 * v2;
        let phi = v2.atan2(v1);
        for (elbow, e_sign) in [(PandaElbow::Bent, 1.0), (PandaElbow::Reversed, -1.0)] {
            let theta4 = self.beta + (e_sign * root).atan2(k);
            let (ex, ey) = self.elbow_vector(theta4);
            let h2 = rho2 - ey * ey;
            if h2 < -1e-12 * (rho2 + ey * ey).max(1e-12) {
                continue;
            }
            let h = h2.max(0.0).sqrt();
            let (s4, c4) = theta4.sin_cos();
            let r34 = rot_x_quarter(true) * rot_z(c4, s4);
            let sx = if ex < 0.0 { -1.0 } else { 1.0 };
            for (wrist, w_sign) in [(PandaWrist::Positive, 1.0), (PandaWrist::Negative, -1.0)] {
                let theta6 = ey.atan2(w_sign * h) - phi;
                let theta5 = (sx * v3).atan2(sx * w_sign * h);
                let (s5, c5) = theta5.sin_cos();
                let (s6, c6) = theta6.sin_cos();
                let r46 =
                    rot_x_quarter(false) * rot_z(c5, s5) * rot_x_quarter(true) * rot_z(c6, s6);
                let r03 = r06 * r46.transpose() * r34.transpose();
                let z3 = r03.z_axis;
                let x3 = r03.x_axis;
                let lean = z3.x.hypot(z3.y);
                // Axes 1 and 3 aligned: only θ1 ± θ3 matters; take URDF q1 = 0 (θ3 absorbs
                // the rest) instead of the direction of rounding noise.
                let theta1_front = if lean <= 1e-12 {
                    self.map.offsets[0]
                } else {
                    z3.y.atan2(z3.x)
                };
                let theta2_front = lean.atan2(z3.z);
                for (shoulder, theta1, theta2) in [
                    (PandaShoulder::Front, theta1_front, theta2_front),
                    (
                        PandaShoulder::Back,
                        wrap_pi(theta1_front + std::f64::consts::PI),
                        -theta2_front,
                    ),
                ] {
                    let (s1, c1) = theta1.sin_cos();
                    let (s2, c2) = theta2.sin_cos();
                    let m: DMat3 =
                        rot_z(c1, s1) * rot_x_quarter(false) * rot_z(c2, s2) * rot_x_quarter(true);
                    let theta3 = m.y_axis.dot(x3).atan2(m.x_axis.dot(x3));
                    let branch = PandaBranch::new(shoulder, elbow, wrist);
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
    fn ready_pose_round_trip() {
        let arm = PandaArm::panda();
        let q = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
        let pose = arm.fk(&q);
        let sols = arm.ik_branches(&pose, q[6]);
        assert!(!sols.is_empty());
        let own = arm.branch_of(&q);
        assert!(
            sols.iter()
                .any(|s| s.branch == own && s.q.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-9)),
            "{sols:?}"
        );
    }
}
