//! A [`Chain`] with its verified OPW model: analytic inverse kinematics over all branches (the
//! closed form of `opw.rs`), checked at load against rs-opw-kinematics' forward kinematics.
//!
//! rs-opw-kinematics uses glam 0.32 while this crate (and parry3d-f64) use glam 0.33: poses
//! cross that boundary as plain arrays in `from_opw_pose`.

use std::path::{Path, PathBuf};

use glam::{DAffine3, DQuat, DVec3};
use rs_opw_kinematics::kinematics_impl::OPWKinematics;
use rs_opw_kinematics::parameters::opw_kinematics::Parameters;
use serde::{Deserialize, Serialize};

use crate::chain::{Chain, JointLimits, JointLock, LinkShape, UrdfOptions, fnv1a};
use crate::error::{KinematicsError, Result};
use crate::opw::Opw;
use crate::opw_derive::{derive_opw, frame_needs};
use crate::panda::{PandaArm, PandaBranch, PandaLimits};
use crate::ur::{UrArm, UrBranch};

/// OPW parameters of a 6-axis arm with a parallel base and a spherical wrist, as read from a
/// `<robot>.opw.ron` fixture beside the URDF (lengths in metres, offsets in radians).
///
/// The OPW model angle of joint `i` is `sign_corrections[i] * q[i] - offsets[i]`, `q` the URDF
/// joint value (the rs-opw-kinematics convention).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OpwParameters {
    /// Shoulder offset along the joint-1 frame's x (joint 1 to joint 2).
    pub a1: f64,
    /// Elbow offset (joint 3 to the forearm axis), along x of the joint-3 frame.
    pub a2: f64,
    /// Lateral offset along y between the joint-1 axis and the arm plane.
    pub b: f64,
    /// Height of joint 2 above the base.
    pub c1: f64,
    /// Upper arm length (joint 2 to joint 3).
    pub c2: f64,
    /// Forearm length (joint 3 to the wrist centre).
    pub c3: f64,
    /// Wrist centre to flange.
    pub c4: f64,
    /// Joint zero offsets, radians, each within ±2π.
    pub offsets: [f64; 6],
    /// Joint directions, each +1 or -1.
    pub sign_corrections: [i8; 6],
}

impl OpwParameters {
    /// Parses the RON fixture; `source` names it in messages.
    ///
    /// # Errors
    /// [`KinematicsError::OpwParse`] for RON syntax errors, non-finite lengths, offsets outside
    /// ±2π or sign corrections other than ±1.
    pub fn from_ron_str(text: &str, source: &str) -> Result<Self> {
        let params: Self = ron::from_str(text).map_err(|e| KinematicsError::OpwParse {
            opw: source.to_string(),
            message: e.to_string(),
        })?;
        params.validate(source)?;
        Ok(params)
    }

    fn validate(&self, source: &str) -> Result<()> {
        let bad = |message: String| KinematicsError::OpwParse {
            opw: source.to_string(),
            message,
        };
        let lengths = [self.a1, self.a2, self.b, self.c1, self.c2, self.c3, self.c4];
        if lengths.iter().any(|v| !v.is_finite()) {
            return Err(bad(format!("lengths must be finite, got {lengths:?}")));
        }
        let tau = std::f64::consts::TAU;
        if self.offsets.iter().any(|o| !(-tau..=tau).contains(o)) {
            return Err(bad(format!(
                "offsets must be finite radians within ±2π, got {:?}",
                self.offsets
            )));
        }
        if self.sign_corrections.iter().any(|s| *s != 1 && *s != -1) {
            return Err(bad(format!(
                "sign_corrections must be 1 or -1, got {:?}",
                self.sign_corrections
            )));
        }
        Ok(())
    }

    fn to_opw(self) -> Parameters {
        Parameters {
            a1: self.a1,
            a2: self.a2,
            b: self.b,
            c1: self.c1,
            c2: self.c2,
            c3: self.c3,
            c4: self.c4,
            offsets: self.offsets,
            sign_corrections: self.sign_corrections,
            dof: 6,
        }
    }

    /// The OPW model angles of URDF joint values `q`.
    pub fn model_angles(&self, q: &[f64; 6]) -> [f64; 6] {
        std::array::from_fn(|i| f64::from(self.sign_corrections[i]) * q[i] - self.offsets[i])
    }
}

/// The shoulder part of an IK branch: is the wrist centre in front of or behind the joint-1
/// axis, in the arm's own vertical plane? (For the PUMA 560, whose shoulder offset points to
/// the robot's right at the zero pose, `Front` is the PUMA's "righty" arm and `Back` "lefty".)
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Shoulder {
    /// Wrist centre on the +x side of the joint-1 frame.
    Front,
    /// Wrist centre on the −x side (joint 1 turned by about π, the arm reaching back over).
    Back,
}

/// The elbow part of an IK branch: is the elbow above or below the shoulder–wrist line?
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Elbow {
    /// Elbow above the line from the shoulder to the wrist centre.
    Up,
    /// Elbow below it.
    Down,
}

/// The wrist part of an IK branch, by the sign of joint 5.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Wrist {
    /// Joint 5 (wrapped to (−π, π]) ≥ 0.
    NoFlip,
    /// Joint 5 < 0 (joints 4 and 6 turned by π relative to `NoFlip`).
    Flip,
}

/// One of the eight IK configuration branches, encoded as `0..8`:
/// `4·shoulder + 2·elbow + wrist` with `Front/Up/NoFlip = 0` and `Back/Down/Flip = 1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Branch(u8);

impl Branch {
    /// All eight branches, by index.
    pub const ALL: [Branch; 8] = [
        Branch(0),
        Branch(1),
        Branch(2),
        Branch(3),
        Branch(4),
        Branch(5),
        Branch(6),
        Branch(7),
    ];

    /// The branch with these parts.
    pub fn new(shoulder: Shoulder, elbow: Elbow, wrist: Wrist) -> Self {
        Branch(
            4 * u8::from(shoulder == Shoulder::Back)
                + 2 * u8::from(elbow == Elbow::Down)
                + u8::from(wrist == Wrist::Flip),
        )
    }

    /// The branch with index `i`, if `i < 8`.
    pub fn from_index(i: u8) -> Option<Self> {
        (i < 8).then_some(Branch(i))
    }

    /// Index `0..8`.
    pub fn index(self) -> u8 {
        self.0
    }

    /// The shoulder part.
    pub fn shoulder(self) -> Shoulder {
        if self.0 & 4 == 0 {
            Shoulder::Front
        } else {
            Shoulder::Back
        }
    }

    /// The elbow part.
    pub fn elbow(self) -> Elbow {
        if self.0 & 2 == 0 {
            Elbow::Up
        } else {
            Elbow::Down
        }
    }

    /// The wrist part.
    pub fn wrist(self) -> Wrist {
        if self.0 & 1 == 0 {
            Wrist::NoFlip
        } else {
            Wrist::Flip
        }
    }

    /// A readable name such as `"front-up-noflip"`.
    pub fn name(self) -> &'static str {
        const NAMES: [&str; 8] = [
            "front-up-noflip",
            "front-up-flip",
            "front-down-noflip",
            "front-down-flip",
            "back-up-noflip",
            "back-up-flip",
            "back-down-noflip",
            "back-down-flip",
        ];
        NAMES[usize::from(self.0 & 7)]
    }
}

impl std::fmt::Display for Branch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl Branch {
    /// The arm part (shoulder × elbow): the branch of joints 1–3.
    pub fn arm(self) -> ArmBranch {
        ArmBranch(self.0 >> 1)
    }

    /// The branch of an arm branch and a wrist.
    pub fn from_arm(arm: ArmBranch, wrist: Wrist) -> Self {
        Branch((arm.0 << 1) | u8::from(wrist == Wrist::Flip))
    }
}

/// The arm part of an IK branch: shoulder × elbow (the wrist flip does not move joints 1–3).
/// Index `0..4` is `2·shoulder + elbow` (`Front/Up = 0`), i.e. [`Branch::index`]` >> 1`: one
/// numbering for the arm IK, the tables and the arm constraint.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ArmBranch(u8);

impl ArmBranch {
    /// The four arm branches, by index.
    pub const ALL: [ArmBranch; 4] = [ArmBranch(0), ArmBranch(1), ArmBranch(2), ArmBranch(3)];

    /// The arm part of a full branch (as [`Branch::arm`]).
    pub fn of(branch: Branch) -> Self {
        branch.arm()
    }

    /// The arm branch with these parts.
    pub fn new(shoulder: Shoulder, elbow: Elbow) -> Self {
        ArmBranch(2 * u8::from(shoulder == Shoulder::Back) + u8::from(elbow == Elbow::Down))
    }

    /// Index `0..4`.
    pub fn index(self) -> usize {
        usize::from(self.0)
    }

    /// The shoulder part.
    pub fn shoulder(self) -> Shoulder {
        if self.0 & 2 == 0 {
            Shoulder::Front
        } else {
            Shoulder::Back
        }
    }

    /// The elbow part.
    pub fn elbow(self) -> Elbow {
        if self.0 & 1 == 0 {
            Elbow::Up
        } else {
            Elbow::Down
        }
    }

    /// A readable name such as `"front-up"`.
    pub fn name(self) -> &'static str {
        const NAMES: [&str; 4] = ["front-up", "front-down", "back-up", "back-down"];
        NAMES[usize::from(self.0 & 3)]
    }
}

impl std::fmt::Display for ArmBranch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One inverse-kinematics solution within the joint limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkSolution {
    /// URDF joint values, radians, within the joint limits.
    pub q: [f64; 6],
    /// The configuration branch of `q`.
    pub branch: Branch,
}

/// Joints 1–3 (URDF values within their limits) placing the wrist centre at a point, per
/// [`ArmBranch`] index: front-up, front-down, back-up, back-down (see [`Robot::arm_ik`]).
pub type ArmSolutions = [Option<[f64; 3]>; 4];

/// The arm families handey drives: which kinematic model stands behind a [`Robot`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ArmFamily {
    /// Ortho-parallel base with a spherical wrist (OPW: PUMA, KUKA, ABB, FANUC, …): the
    /// orientation-range tables, the interval IK of the wrist centre and the joint 1–3
    /// wrist-circle arm regions apply.
    Opw,
    /// Universal Robots (UR3/5/10, CB and e-series): six joints without a spherical wrist,
    /// closed-form IK over eight branches ([`UrArm`]). It has no wrist centre, so the planner
    /// decides reach and arm collisions by exact tests of the configurations it visits.
    Ur,
    /// The Franka Emika Panda (7 joints), driven as six with joint 7 held at a value
    /// ([`crate::UrdfOptions::lock`]; [`PandaArm`]'s IK with q7 as its redundancy parameter).
    /// Like a UR it has no wrist centre.
    Panda,
}

impl ArmFamily {
    /// `"OPW"` or `"UR"`.
    pub fn name(self) -> &'static str {
        match self {
            ArmFamily::Opw => "OPW",
            ArmFamily::Ur => "UR",
            ArmFamily::Panda => "Panda",
        }
    }

    /// The name of branch `b` in this family (e.g. `"front-up-noflip"` for an OPW arm,
    /// `"left-elbow_up-wrist_down"` for a UR, [`UrBranch::name`]).
    pub fn branch_name(self, b: Branch) -> &'static str {
        match self {
            ArmFamily::Opw => b.name(),
            ArmFamily::Ur => UrBranch::from_index(b.index()).map_or("?", UrBranch::name),
            ArmFamily::Panda => PandaBranch::from_index(b.index()).map_or("?", PandaBranch::name),
        }
    }
}

impl std::fmt::Display for ArmFamily {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// An OPW arm's model: its parameters, the closed form, and rs-opw-kinematics' model (the
/// independent reference of the load-time FK check).
#[derive(Clone, Debug)]
pub(crate) struct OpwModel {
    pub(crate) params: OpwParameters,
    solver: OPWKinematics,
    pub(crate) ik: Opw,
}

/// The kinematic model of a [`Robot`].
#[derive(Clone, Debug)]
enum Model {
    Opw(Box<OpwModel>),
    Ur(Box<UrArm>),
    /// The Panda with joint 7 held at `q7` (the chain's locked joint).
    Panda {
        arm: Box<PandaArm>,
        q7: f64,
    },
}

/// A 6-revolute-joint arm: the URDF [`Chain`] and its analytic model (OPW with a spherical
/// wrist, or a Universal Robots arm, [`ArmFamily`]), verified at load to agree with the chain's
/// forward kinematics to [`OPW_MATCH_TOLERANCE`]. Immutable once built.
///
/// Everything a planner needs of an arm is family-independent: [`Robot::ik`] (all branches
/// within the joint limits, as [`Branch`] indices), [`Robot::fk`], [`Robot::link_poses`],
/// [`Robot::link_collision_shapes`], [`Robot::branch_of`]. What only an OPW arm has (its wrist
/// centre: [`Robot::wrist_centre`], [`Robot::arm_ik`], [`Robot::wrist_to_flange`]) returns
/// `None` for other families.
#[derive(Clone, Debug)]
pub struct Robot {
    chain: Chain,
    model: Model,
    model_source: String,
    hash: u64,
}

/// Where a robot's OPW parameters come from (see [`Robot::load`]).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum OpwSource {
    /// `name.opw.ron` beside `name.urdf` if that file exists, else derived from the URDF.
    #[default]
    Auto,
    /// This parameter file (it must exist); still checked against the URDF.
    File(PathBuf),
    /// Derived from the URDF ([`derive_opw`]), ignoring any file beside it.
    Derived,
}

/// What to load as a robot: the URDF, how to read it, and where the OPW parameters come from.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotSpec {
    /// The URDF file.
    pub urdf: PathBuf,
    /// Package search path and tip link.
    pub options: UrdfOptions,
    /// The OPW parameters.
    pub opw: OpwSource,
}

impl RobotSpec {
    /// The URDF with `ROS_PACKAGE_PATH` from the environment, the default tip link and
    /// [`OpwSource::Auto`].
    pub fn new(urdf: impl Into<PathBuf>) -> Self {
        Self {
            urdf: urdf.into(),
            options: UrdfOptions::from_environment(),
            opw: OpwSource::Auto,
        }
    }
}

/// Tolerance of the URDF-vs-model forward kinematics check, metres and radians.
pub const OPW_MATCH_TOLERANCE: f64 = 1e-9;

impl Robot {
    /// Loads a robot from a URDF file as [`Robot::load`] with [`RobotSpec::new`]: packages
    /// through `ROS_PACKAGE_PATH`, the default tip link, the OPW parameters from
    /// `name.opw.ron` beside `name.urdf` if that file exists, else derived from the URDF.
    ///
    /// # Errors
    /// As [`Robot::load`].
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Self> {
        Self::load(&RobotSpec::new(path.as_ref()))
    }

    /// Loads a robot as `spec` says: the chain ([`Chain::from_urdf_file_with`]), then its
    /// model. An arm with the OPW structure ([`derive_opw`]) gets the parameters of
    /// [`RobotSpec::opw`], checked by [`Robot::new`]. An arm without it is tried as a
    /// Universal Robots arm ([`UrArm::from_chain`], checked by [`Robot::new_ur`]), unless a
    /// parameter file was asked for.
    ///
    /// # Errors
    /// As [`Chain::from_urdf_file_with`], [`Robot::new`] and [`Robot::new_ur`];
    /// [`KinematicsError::NoArmModel`] for an arm that is neither OPW nor UR (with the reasons
    /// and figures of both); [`KinematicsError::NotOpw`] when an OPW parameter file is given
    /// for an arm without the OPW structure; [`KinematicsError::OpwFrames`] when the OPW model
    /// would need a base or flange transform (joint 1 not along the base z axis through its
    /// origin, or a tip frame whose z axis is not joint 6's axis), which the IK does not apply
    /// yet; [`KinematicsError::Io`] and [`KinematicsError::OpwParse`] for a parameter file that
    /// cannot be read.
    pub fn load(spec: &RobotSpec) -> Result<Self> {
        let chain = match Chain::from_urdf_file_with(&spec.urdf, &spec.options) {
            // A 7-joint arm without a lock: joint 7 held at the middle of its range.
            Err(KinematicsError::SevenJoints { last, limits, .. })
                if spec.options.lock.is_none() =>
            {
                let options = UrdfOptions {
                    lock: Some(JointLock {
                        joint: Some(last),
                        value: 0.5 * (limits[0] + limits[1]),
                    }),
                    ..spec.options.clone()
                };
                Chain::from_urdf_file_with(&spec.urdf, &options)?
            }
            other => other?,
        };
        if chain.locked_joint().is_some() {
            return Self::new_panda(chain);
        }
        let derived = match derive_opw(&chain) {
            Ok(derived) => derived,
            Err(KinematicsError::NotOpw { urdf, reasons }) => {
                if matches!(spec.opw, OpwSource::File(_)) {
                    return Err(KinematicsError::NotOpw { urdf, reasons });
                }
                return match UrArm::from_chain(&chain) {
                    Ok(ur) => {
                        let name = format!("UR model derived from {urdf}");
                        Self::new_ur(chain, ur, &name)
                    }
                    Err(e) => Err(KinematicsError::NoArmModel {
                        urdf,
                        opw: reasons,
                        ur: e.to_string(),
                    }),
                };
            }
            Err(e) => return Err(e),
        };
        let (needs, fix) = frame_needs(&chain, &derived);
        if !needs.is_empty() {
            return Err(KinematicsError::OpwFrames {
                urdf: chain.source().to_string(),
                needs,
                fix,
            });
        }
        let file = match &spec.opw {
            OpwSource::Auto => {
                let beside = spec.urdf.with_extension("opw.ron");
                beside.is_file().then_some(beside)
            }
            OpwSource::File(path) => Some(path.clone()),
            OpwSource::Derived => None,
        };
        match file {
            Some(opw_path) => {
                let opw_text = crate::read::read_text_capped(
                    &opw_path,
                    crate::read::MAX_OPW_FILE_BYTES,
                    "OPW parameter file",
                )
                .map_err(|source| KinematicsError::Io {
                    path: opw_path.clone(),
                    action: "read (OPW parameters)",
                    source,
                })?;
                let opw_name = opw_path.display().to_string();
                let opw = OpwParameters::from_ron_str(&opw_text, &opw_name)?;
                Self::new(chain, opw, &opw_name)
            }
            None => {
                let name = format!(
                    "OPW parameters derived from {} (FK residual {:.1e} m / {:.1e} rad)",
                    chain.source(),
                    derived.residual.0,
                    derived.residual.1
                );
                Self::new(chain, derived.parameters, &name)
            }
        }
    }

    /// Builds a robot from URDF text and OPW fixture text (names are for messages).
    ///
    /// # Errors
    /// As [`Chain::from_urdf_str`], [`OpwParameters::from_ron_str`] and [`Robot::new`].
    pub fn from_urdf_str(
        urdf_text: &str,
        urdf_name: &str,
        opw_text: &str,
        opw_name: &str,
    ) -> Result<Self> {
        let chain = Chain::from_urdf_str(urdf_text, urdf_name)?;
        let opw = OpwParameters::from_ron_str(opw_text, opw_name)?;
        Self::new(chain, opw, opw_name)
    }

    /// Combines a chain with its OPW parameters, checking that the chain has a spherical wrist
    /// and that the OPW forward kinematics equals the chain's at a set of sample
    /// configurations to [`OPW_MATCH_TOLERANCE`].
    ///
    /// # Errors
    /// [`KinematicsError::NoSphericalWrist`], [`KinematicsError::OpwMismatch`],
    /// [`KinematicsError::OpwParse`].
    pub fn new(chain: Chain, opw: OpwParameters, opw_source: &str) -> Result<Self> {
        opw.validate(opw_source)?;
        let samples = sample_configurations();
        for q in &samples {
            let (_, gap) = chain.wrist_axes_meeting_point(q);
            if gap.is_nan() || gap > OPW_MATCH_TOLERANCE {
                return Err(KinematicsError::NoSphericalWrist {
                    urdf: chain.source().to_string(),
                    gap_m: gap,
                });
            }
        }
        let solver = OPWKinematics::new(opw.to_opw());
        for q in &samples {
            let urdf = chain.fk(q);
            let model = solver
                .try_forward(q)
                .map(|p| from_opw_pose(&p))
                .unwrap_or(DAffine3::from_translation(DVec3::splat(f64::INFINITY)));
            let (position_error_m, angle_error_rad) = pose_difference(&urdf, &model);
            if position_error_m.is_nan()
                || angle_error_rad.is_nan()
                || position_error_m > OPW_MATCH_TOLERANCE
                || angle_error_rad > OPW_MATCH_TOLERANCE
            {
                return Err(KinematicsError::OpwMismatch {
                    opw: opw_source.to_string(),
                    urdf: chain.source().to_string(),
                    q: *q,
                    position_error_m,
                    angle_error_rad,
                });
            }
        }
        let mut identity = chain.urdf_hash().to_le_bytes().to_vec();
        identity.extend_from_slice(format!("{opw:?}").as_bytes());
        let hash = fnv1a(&identity);
        Ok(Self {
            chain,
            model: Model::Opw(Box::new(OpwModel {
                params: opw,
                solver,
                ik: Opw::new(opw),
            })),
            model_source: opw_source.to_string(),
            hash,
        })
    }

    /// Combines a chain with a Universal Robots model, checking that the model's forward
    /// kinematics equals the chain's at a set of sample configurations to
    /// [`OPW_MATCH_TOLERANCE`].
    ///
    /// # Errors
    /// [`KinematicsError::ArmModelMismatch`].
    pub fn new_ur(chain: Chain, ur: UrArm, source: &str) -> Result<Self> {
        for q in &sample_configurations() {
            let (position_error_m, angle_error_rad) = pose_difference(&chain.fk(q), &ur.fk(q));
            if position_error_m.is_nan()
                || angle_error_rad.is_nan()
                || position_error_m > OPW_MATCH_TOLERANCE
                || angle_error_rad > OPW_MATCH_TOLERANCE
            {
                return Err(KinematicsError::ArmModelMismatch {
                    arm: "UR",
                    q: q.to_vec(),
                    position_error_m,
                    angle_error_rad,
                });
            }
        }
        let mut identity = chain.urdf_hash().to_le_bytes().to_vec();
        identity.extend_from_slice(format!("UR {:?}", ur.parameters()).as_bytes());
        let hash = fnv1a(&identity);
        Ok(Self {
            chain,
            model: Model::Ur(Box::new(ur)),
            model_source: source.to_string(),
            hash,
        })
    }

    /// Combines a chain loaded with its seventh joint locked ([`Chain::locked_joint`]) with
    /// the Panda model derived from its seven joint frames, checking that the model's forward
    /// kinematics (joint 7 at the locked value) equals the chain's at a set of sample
    /// configurations to [`OPW_MATCH_TOLERANCE`].
    ///
    /// # Errors
    /// [`KinematicsError::SevenJointModel`] when the chain has no locked joint or the seven
    /// joints are not a Panda's; [`KinematicsError::ArmModelMismatch`].
    pub fn new_panda(chain: Chain) -> Result<Self> {
        let not_panda = |problem: String| KinematicsError::SevenJointModel {
            urdf: chain.source().to_string(),
            problem,
        };
        let locked = chain
            .locked_joint()
            .ok_or_else(|| not_panda("the chain has no locked seventh joint".to_string()))?;
        fn seven<T: Copy>(v: &[T]) -> std::result::Result<[T; 7], usize> {
            v.try_into().map_err(|_| v.len())
        }
        let (origins, axes, lower, upper) = match (
            seven(&locked.joint_origins),
            seven(&locked.axes),
            seven(&locked.lower),
            seven(&locked.upper),
        ) {
            (Ok(o), Ok(a), Ok(l), Ok(u)) => (o, a, l, u),
            _ => {
                let n = locked.joint_origins.len();
                return Err(not_panda(format!(
                    "it has {n} joints with the locked one, not 7"
                )));
            }
        };
        let q7 = locked.value;
        let arm = PandaArm::from_joint_frames(
            &origins,
            &axes,
            locked.pose_last_flange,
            PandaLimits { lower, upper },
        )
        .map_err(|e| not_panda(e.to_string()))?;
        for q in &sample_configurations() {
            let q_all = [q[0], q[1], q[2], q[3], q[4], q[5], q7];
            let (position_error_m, angle_error_rad) =
                pose_difference(&chain.fk(q), &arm.fk(&q_all));
            if position_error_m.is_nan()
                || angle_error_rad.is_nan()
                || position_error_m > OPW_MATCH_TOLERANCE
                || angle_error_rad > OPW_MATCH_TOLERANCE
            {
                return Err(KinematicsError::ArmModelMismatch {
                    arm: "Panda",
                    q: q_all.to_vec(),
                    position_error_m,
                    angle_error_rad,
                });
            }
        }
        let source = format!(
            "Panda model derived from {}, joint 7 ('{}') held at {q7} rad",
            chain.source(),
            locked.joint
        );
        let mut identity = chain.urdf_hash().to_le_bytes().to_vec();
        identity.extend_from_slice(format!("Panda {:?} q7 {q7:?}", arm.parameters()).as_bytes());
        let hash = fnv1a(&identity);
        Ok(Self {
            chain,
            model: Model::Panda {
                arm: Box::new(arm),
                q7,
            },
            model_source: source,
            hash,
        })
    }

    /// The URDF chain.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The robot's name from the URDF.
    pub fn name(&self) -> &str {
        self.chain.robot_name()
    }

    /// The family of the arm's analytic model.
    pub fn family(&self) -> ArmFamily {
        match self.model {
            Model::Opw(_) => ArmFamily::Opw,
            Model::Ur(_) => ArmFamily::Ur,
            Model::Panda { .. } => ArmFamily::Panda,
        }
    }

    /// The OPW parameters; `None` for an arm of another family.
    pub fn opw_parameters(&self) -> Option<&OpwParameters> {
        self.opw_model().map(|m| &m.params)
    }

    /// The Universal Robots model; `None` for an arm of another family.
    pub fn ur_arm(&self) -> Option<&UrArm> {
        match &self.model {
            Model::Ur(ur) => Some(ur),
            _ => None,
        }
    }

    /// The Panda model and the value joint 7 is held at; `None` for an arm of another family.
    pub fn panda_arm(&self) -> Option<(&PandaArm, f64)> {
        match &self.model {
            Model::Panda { arm, q7 } => Some((arm, *q7)),
            _ => None,
        }
    }

    /// The OPW model, for the tables, the interval IK and the explanations.
    pub(crate) fn opw_model(&self) -> Option<&OpwModel> {
        match &self.model {
            Model::Opw(m) => Some(m),
            _ => None,
        }
    }

    /// Where the model comes from (the OPW fixture, or what it was derived from; for messages).
    pub fn model_source(&self) -> &str {
        &self.model_source
    }

    /// A stable hash of the URDF text and the model's parameters: identifies the robot in
    /// tables.
    pub fn fingerprint(&self) -> u64 {
        self.hash
    }

    /// The joint limits.
    pub fn joint_limits(&self) -> &JointLimits {
        self.chain.joint_limits()
    }

    /// Base ← flange at `q` (URDF chain).
    pub fn fk(&self, q: &[f64; 6]) -> DAffine3 {
        self.chain.fk(q)
    }

    /// Base ← flange at `q` computed by the analytic model (rs-opw-kinematics for an OPW arm;
    /// equal to [`Robot::fk`] to 1e-9).
    pub fn fk_model(&self, q: &[f64; 6]) -> Option<DAffine3> {
        match &self.model {
            Model::Opw(m) => m.solver.try_forward(q).ok().map(|p| from_opw_pose(&p)),
            Model::Ur(ur) => Some(ur.fk(q)),
            Model::Panda { arm, q7 } => Some(arm.fk(&[q[0], q[1], q[2], q[3], q[4], q[5], *q7])),
        }
    }

    /// Base ← each link frame at `q` (see [`Chain::link_poses`]).
    pub fn link_poses(&self, q: &[f64; 6]) -> [DAffine3; 7] {
        self.chain.link_poses(q)
    }

    /// World ← each link frame at `q`, given world ← base.
    pub fn link_poses_world(&self, pose_world_base: &DAffine3, q: &[f64; 6]) -> [DAffine3; 7] {
        self.chain.link_poses_world(pose_world_base, q)
    }

    /// Collision shapes per link (see [`Chain::link_collision_shapes`]).
    pub fn link_collision_shapes(&self) -> &[Vec<LinkShape>; 7] {
        self.chain.link_collision_shapes()
    }

    /// The wrist centre (where the axes of joints 4, 5, 6 meet) in the base frame at `q`;
    /// `None` for an arm without a spherical wrist.
    pub fn wrist_centre(&self, q: &[f64; 6]) -> Option<DVec3> {
        let c4 = self.wrist_to_flange()?;
        let flange = self.chain.fk(q);
        Some(flange.translation - c4 * flange.matrix3.z_axis)
    }

    /// The wrist centre (base frame) when the flange is at base ← flange; `None` for an arm
    /// without a spherical wrist.
    pub fn wrist_centre_of_flange(&self, pose_base_flange: &DAffine3) -> Option<DVec3> {
        let c4 = self.wrist_to_flange()?;
        Some(pose_base_flange.translation - c4 * pose_base_flange.matrix3.z_axis)
    }

    /// The wrist centre (base frame) when the gripper is at base ← gripper with the tool
    /// transform flange ← gripper; `None` for an arm without a spherical wrist.
    pub fn wrist_centre_of_gripper(
        &self,
        pose_base_gripper: &DAffine3,
        pose_flange_gripper: &DAffine3,
    ) -> Option<DVec3> {
        self.wrist_centre_of_flange(&(*pose_base_gripper * pose_flange_gripper.inverse()))
    }

    /// Joints 1–3 solutions placing the wrist centre at `p_base_wrist` (base frame), per
    /// [`ArmBranch`] index (front-up, front-down, back-up, back-down), each within the limits
    /// of joints 1–3 (moved by multiples of 2π into them) or `None`. Joints 4–6 do not move the
    /// wrist centre, so [`Robot::link_poses`] with any wrist angles gives the arm links' poses.
    /// `None` (instead of the array) for an arm without a spherical wrist.
    pub fn arm_ik(&self, p_base_wrist: DVec3) -> Option<ArmSolutions> {
        let o = &self.opw_model()?.ik;
        let limits = self.chain.joint_limits();
        let mut out = [None; 4];
        for (slot, t) in out.iter_mut().zip(o.position(p_base_wrist, None)) {
            let Some(t) = t else { continue };
            let joint = |i: usize| limits.wrap_joint_into(i, o.joint(i, t[i]));
            if let (Some(q1), Some(q2), Some(q3)) = (joint(0), joint(1), joint(2)) {
                *slot = Some([q1, q2, q3]);
            }
        }
        Some(out)
    }

    /// Distance from the wrist centre to the flange origin along the flange's z axis (OPW c4);
    /// `None` for an arm without a spherical wrist.
    pub fn wrist_to_flange(&self) -> Option<f64> {
        self.opw_parameters().map(|p| p.c4)
    }

    /// The configuration branch of joint values `q`.
    pub fn branch_of(&self, q: &[f64; 6]) -> Branch {
        let p = match &self.model {
            Model::Opw(m) => &m.params,
            Model::Ur(ur) => return Branch(ur.branch_of(q).index()),
            Model::Panda { arm, q7 } => {
                let q = [q[0], q[1], q[2], q[3], q[4], q[5], *q7];
                return Branch(arm.branch_of(&q).index());
            }
        };
        let t = p.model_angles(q);
        let psi3 = p.a2.atan2(p.c3);
        let kappa = p.a2.hypot(p.c3);
        let x_arm = p.c2 * t[1].sin() + kappa * (t[1] + t[2] + psi3).sin() + p.a1;
        let shoulder = if x_arm >= 0.0 {
            Shoulder::Front
        } else {
            Shoulder::Back
        };
        let bend = wrap_pi(t[2] + psi3) >= 0.0;
        let elbow = if bend == (shoulder == Shoulder::Front) {
            Elbow::Up
        } else {
            Elbow::Down
        };
        let wrist = if wrap_pi(q[4]) >= 0.0 {
            Wrist::NoFlip
        } else {
            Wrist::Flip
        };
        Branch::new(shoulder, elbow, wrist)
    }

    /// The name of branch `b` in this arm's family (e.g. `"front-up-noflip"` for an OPW arm,
    /// `"left-elbow_up-wrist_down"` for a UR).
    pub fn branch_name(&self, b: Branch) -> &'static str {
        self.family().branch_name(b)
    }

    /// All IK solutions for base ← flange within the joint limits, sorted by branch (at most
    /// one per branch). Joint values are moved by multiples of 2π into the limits (nearest the
    /// middle of a joint's range when it spans more than 2π). Empty when the pose is
    /// unreachable or not finite. At a wrist singularity of an OPW arm (joint 5 at 0 or π,
    /// where only joint 4 + joint 6 matters) joint 4 is taken at its model zero; see
    /// [`Robot::ik_near`].
    pub fn ik(&self, pose_base_flange: &DAffine3) -> Vec<IkSolution> {
        self.solve(pose_base_flange, None)
    }

    /// [`Robot::ik`], with the free joint at a singularity (joint 4 at a wrist singularity,
    /// joint 1 with the wrist centre on the joint-1 axis) taken from `near` (e.g. the previous
    /// configuration of a path), so that a path through a singularity stays continuous. A UR
    /// arm's closed form has no free joint to choose (at its singular poses coinciding
    /// branches each list a solution): the same as [`Robot::ik`].
    pub fn ik_near(&self, pose_base_flange: &DAffine3, near: &[f64; 6]) -> Vec<IkSolution> {
        self.solve(pose_base_flange, Some(near))
    }

    fn solve(&self, pose: &DAffine3, near: Option<&[f64; 6]>) -> Vec<IkSolution> {
        let mut out: Vec<IkSolution> = Vec::with_capacity(8);
        if !pose.is_finite() {
            return out;
        }
        let limits = self.chain.joint_limits();
        let o = match &self.model {
            Model::Opw(m) => &m.ik,
            Model::Ur(ur) => {
                return ur
                    .ik_within(pose, limits)
                    .into_iter()
                    .map(|s| IkSolution {
                        q: s.q,
                        branch: Branch(s.branch.index()),
                    })
                    .collect();
            }
            Model::Panda { arm, q7 } => {
                return arm
                    .ik_branches(pose, *q7)
                    .into_iter()
                    .map(|s| IkSolution {
                        q: [s.q[0], s.q[1], s.q[2], s.q[3], s.q[4], s.q[5]],
                        branch: Branch(s.branch.index()),
                    })
                    .collect();
            }
        };
        let r = pose.matrix3;
        let c = o.wrist_centre(pose.translation, r.z_axis);
        let arms = o.position(c, near.map(|q| o.model(0, q[0])));
        for (a, t) in arms.iter().enumerate() {
            let Some(t) = t else { continue };
            for w in o.wrist(*t, &r, near.map(|q| o.model(3, q[3]))) {
                let raw = [t[0], t[1], t[2], w[0], w[1], w[2]];
                let q: [f64; 6] = std::array::from_fn(|i| o.joint(i, raw[i]));
                let Some(q) = limits.wrap_into(&q) else {
                    continue;
                };
                let flip = crate::opw::wrap_pi(q[4]) < 0.0;
                // Indices 0..4 from the enumeration of the four arm branches.
                let branch = Branch(((a as u8) << 1) | u8::from(flip));
                if out.iter().any(|s| s.branch == branch) {
                    continue;
                }
                out.push(IkSolution { q, branch });
            }
        }
        out.sort_by_key(|s| s.branch);
        out
    }

    /// All IK solutions placing the gripper at base ← gripper, given the tool transform
    /// flange ← gripper.
    pub fn ik_tool(
        &self,
        pose_base_gripper: &DAffine3,
        pose_flange_gripper: &DAffine3,
    ) -> Vec<IkSolution> {
        self.ik(&(*pose_base_gripper * pose_flange_gripper.inverse()))
    }

    /// [`Robot::ik_tool`] with world-frame poses: the robot base at world ← base, the gripper
    /// at world ← gripper.
    pub fn ik_tool_world(
        &self,
        pose_world_base: &DAffine3,
        pose_world_gripper: &DAffine3,
        pose_flange_gripper: &DAffine3,
    ) -> Vec<IkSolution> {
        self.ik_tool(
            &(pose_world_base.inverse() * *pose_world_gripper),
            pose_flange_gripper,
        )
    }

    /// Bit mask of the branches (bit `i` = [`Branch`] index `i`) with an IK solution within the
    /// joint limits for base ← flange: the same closed form as [`Robot::ik`], without forming
    /// the solutions for an OPW arm (the tables' hot path).
    pub fn feasible_branches(&self, pose_base_flange: &DAffine3) -> u8 {
        if !pose_base_flange.is_finite() {
            return 0;
        }
        match &self.model {
            Model::Opw(m) => m.ik.feasible_mask(
                pose_base_flange.translation,
                &pose_base_flange.matrix3,
                self.chain.joint_limits(),
            ),
            Model::Ur(_) | Model::Panda { .. } => self
                .ik(pose_base_flange)
                .iter()
                .fold(0, |mask, s| mask | (1 << s.branch.index())),
        }
    }
}

/// Wraps an angle to (−π, π].
pub(crate) fn wrap_pi(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let mut w = a.rem_euclid(TAU);
    if w > PI {
        w -= TAU;
    }
    w
}

/// Position and rotation-angle difference of two rigid poses (stable for small angles).
pub fn pose_difference(a: &DAffine3, b: &DAffine3) -> (f64, f64) {
    let dp = (a.translation - b.translation).length();
    let ra = a.matrix3;
    let rb = b.matrix3;
    let frob = ((ra.x_axis - rb.x_axis).length_squared()
        + (ra.y_axis - rb.y_axis).length_squared()
        + (ra.z_axis - rb.z_axis).length_squared())
    .sqrt();
    // ‖Ra − Rb‖_F = 2√2 sin(θ/2).
    let angle = 2.0 * (frob / (2.0 * std::f64::consts::SQRT_2)).min(1.0).asin();
    (dp, angle)
}

/// Deterministic sample configurations for checks: zero, then pseudo-random in [−π, π]⁶.
fn sample_configurations() -> Vec<[f64; 6]> {
    let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut out = vec![[0.0; 6]];
    for _ in 0..24 {
        out.push(std::array::from_fn(|_| {
            (next() * 2.0 - 1.0) * std::f64::consts::PI
        }));
    }
    out
}

fn from_opw_pose(pose: &rs_opw_kinematics::pose::Pose) -> DAffine3 {
    DAffine3::from_rotation_translation(
        DQuat::from_array(pose.rotation.to_array()).normalize(),
        DVec3::from_array(pose.translation.to_array()),
    )
}
