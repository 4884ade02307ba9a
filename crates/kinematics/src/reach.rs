//! Interval inverse kinematics: which IK branches reach *every* pose of a set, which reach
//! *none*, and which cannot be told (three answers, [`BranchReach`]), by evaluating the OPW
//! closed form of `opw.rs` over the whole set with outward-rounded interval arithmetic
//! (`interval.rs`).
//!
//! # Soundness
//!
//! The closed form maps a flange pose to, per branch, joint values through `+ − × ÷ √ sin cos
//! atan2 acos`. Evaluated on intervals enclosing the pose set (the wrist centre and the flange
//! rotation, both computed from the set's parameters with interval arithmetic), every
//! intermediate interval encloses that quantity for every pose of the set (the enclosure
//! property of `interval.rs`, by induction over the expression). The branch answers follow
//! from enclosures only:
//!
//! - *reach*: the position sub-problem has a solution of a shoulder iff `radial² ≥ 0`, the
//!   shoulder–wrist distance is `> 0` and both `acos` arguments lie in `[−1, 1]` (the exact
//!   code accepts `1e-12` beyond); *surely* when the enclosures lie inside, *never* when they
//!   lie outside.
//! - *limits*: a joint is surely within its limits when its whole interval, shifted by one
//!   multiple of 2π, lies inside them by [`LIMIT_MARGIN`]; never when no value of it has a
//!   representative inside ([`Interval::within_limits`]).
//! - *wrist branch*: the two wrist solutions are `(θ4, θ5, θ6)` and `(θ4 + π, −θ5, θ6 − π)`;
//!   a solution's branch (the sign of joint 5) is known when its joint-5 interval keeps one
//!   sign.
//!
//! A branch is **surely reachable** on the set when its arm solution surely exists with joints
//! 1–3 surely within limits and one of the wrist solutions is surely of that branch with
//! joints 4–6 surely within limits: then [`Robot::ik`] returns a solution of that branch for
//! every pose of the set. It is **never reachable** when the arm solution never exists or a
//! joint 1–3 is never within limits, or each wrist solution is surely of the other branch or
//! has a joint 4–6 never within limits. Everything else is unsure.
//!
//! The exact code in `Robot::ik` computes the same quantities in `f64` along a slightly
//! different expression graph (quaternions for the forearm, the pose built by its caller);
//! the two differ by rounding only, which matters where the closed form is ill-conditioned:
//! the `acos` arguments are widened by `1e-14` (their float error is below `1e-15`, and near
//! ±1 a tiny argument error moves the angle by its square root), the unit-vector components
//! fed to the wrist's `atan2` by `1e-13` (the float error of θ4 and θ6 grows as `1/sin θ5`;
//! below `sin θ5 = 2·10⁻¹⁰` the wrist counts as singular and the exact code takes θ4 from a
//! reference: joints 4 and 6 are then unsure), the pose inputs by `1e-15`, and the limit tests
//! keep [`LIMIT_MARGIN`] = `1e-9` rad. Wrist centres within `1e-10` of the joint-1 axis (where
//! the exact code takes joint 1 from a reference) give joint 1 a full turn.
//!
//! # Tightness
//!
//! Plain interval evaluation over-estimates where a quantity enters an expression twice. When
//! the plain answer leaves a branch unsure, the **mean-value form** is tried: the same code run
//! on [`Dual`] numbers encloses every quantity's gradient `G` over the parameter box `X`, and
//! by the mean-value theorem `f(X) ⊆ f(c) + G·(X − c)` (`c` the box centre, `f(c)` evaluated
//! on point intervals); each quantity's enclosure is intersected with it. Angles from
//! `atan2` are aligned to a common branch (a 2π shift) before intersecting. This bounds each
//! quantity to second order in the box width, so small boxes are decided unless they touch a
//! limit, a reach boundary or a singularity.

use glam::{DAffine3, DVec3};

use crate::chain::JointLimits;
use crate::error::KinematicsError;
use crate::interval::{Angle, Dual, Harmonic, Interval, Scalar, Tri};
use crate::opw::{ACOS_SLACK, Opw};
use crate::panda_reach::PandaPlane;
use crate::robot::{Branch, Robot};
use crate::ur_reach::UrPlane;

/// Margin of the three-valued joint-limit tests, radians: a joint interval counts as within
/// its limits only `1e-9` inside them, as outside only `1e-9` beyond.
pub const LIMIT_MARGIN: f64 = 1e-9;

/// Widening of the `acos` arguments (see the module docs).
const ACOS_ARG_SLACK: f64 = 1e-14;

/// Widening of the unit-vector components fed to the wrist's `atan2` (see the module docs).
const UNIT_SLACK: f64 = 1e-13;

/// Widening of the pose inputs (rounding of the caller's pose construction).
const INPUT_SLACK: f64 = 1e-15;

/// Below this `sin θ5` the wrist may be singular for the exact code (which switches at
/// `1e-10`): joints 4 and 6 are then unsure.
const SINGULAR_S5: f64 = 2e-10;

/// Per branch (bit = [`Branch::index`]): reachable for every pose of a set (`sure`), for none
/// (`never`), or unknown (neither bit). `sure & never == 0`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct BranchReach {
    /// Branches with an IK solution within the joint limits at every pose of the set.
    pub sure: u8,
    /// Branches with no IK solution within the joint limits at any pose of the set.
    pub never: u8,
}

impl BranchReach {
    /// Nothing known.
    pub const UNKNOWN: BranchReach = BranchReach { sure: 0, never: 0 };

    /// The branches neither sure nor never.
    pub fn unsure(self) -> u8 {
        !(self.sure | self.never)
    }

    /// The answer for one branch.
    pub fn of(self, branch: Branch) -> Tri {
        let bit = 1u8 << (branch.index() & 7);
        if self.sure & bit != 0 {
            Tri::Sure
        } else if self.never & bit != 0 {
            Tri::Never
        } else {
            Tri::Unsure
        }
    }

    /// The answer over the union of two sets with these answers: sure where both are, never
    /// where both are.
    pub fn union(self, o: BranchReach) -> BranchReach {
        BranchReach {
            sure: self.sure & o.sure,
            never: self.never & o.never,
        }
    }

    /// Two answers about the same set combined (each may decide what the other left open).
    pub fn refine(self, o: BranchReach) -> BranchReach {
        let sure = self.sure | o.sure;
        BranchReach {
            sure,
            never: (self.never | o.never) & !sure,
        }
    }
}

/// A set of gripper poses: the reference point anywhere on a rectangle of a grasp plane, the
/// gripper rotated about the plane's normal by any θ of an interval (the grasp-plane
/// configurations `(x, y, θ)` of `handey_scene::pose_grasp_gripper`: gripper x = `n`, gripper
/// −z = `cos θ·u + sin θ·v`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GraspPatch {
    /// Robot base ← grasp frame (x = `u`, y = `v`, z = `n`).
    pub pose_base_grasp: DAffine3,
    /// Range of the reference point's x (along `u`), metres.
    pub x: [f64; 2],
    /// Range of y (along `v`), metres.
    pub y: [f64; 2],
    /// Range of θ, radians.
    pub theta: [f64; 2],
}

/// Joints 1–3 of one arm branch over a set of wrist centres (see [`Robot::arm_ik_square`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmBox {
    /// Whether the arm solution exists with joints 1–3 within their limits for every wrist
    /// centre of the set (`Sure`), for none (`Never`), or unknown.
    pub tri: Tri,
    /// Enclosures of joints 1–3 (URDF values), each shifted by the multiple of 2π that puts it
    /// within its limits when that is possible for the whole interval.
    pub q: [Interval; 3],
    /// Enclosure of `q2 + q3` (of the shifted values).
    pub q2_plus_q3: Interval,
    /// Enclosure of `q2 − q3` (of the shifted values).
    pub q2_minus_q3: Interval,
}

impl ArmBox {
    /// No arm solution for any wrist centre of the set.
    pub const NEVER: ArmBox = ArmBox {
        tri: Tri::Never,
        q: [Interval::ENTIRE; 3],
        q2_plus_q3: Interval::ENTIRE,
        q2_minus_q3: Interval::ENTIRE,
    };
}

/// Per-shoulder quantities: shoulder–wrist distance in the arm plane, the two `acos`
/// arguments, θ1.
const SH_LEN: usize = 0;
const SH_A: usize = 1;
const SH_B: usize = 2;
const SH_T1: usize = 3;
/// Per-arm quantities: θ2, θ3, θ2 + θ3, θ4, θ5, sin θ5, θ6 (wrist solution A).
const ARM_T2: usize = 0;
const ARM_T3: usize = 1;
const ARM_SUM: usize = 2;
const ARM_T4: usize = 3;
const ARM_T5: usize = 4;
const ARM_S5: usize = 5;
const ARM_T6: usize = 6;
/// Which per-arm quantities are angles (aligned modulo 2π in the mean-value form).
const ARM_ANGLE: [bool; 7] = [true, true, true, true, true, false, true];

/// The closed form's quantities over a set (model angles).
#[derive(Clone, Copy, Debug)]
struct Eval<T> {
    radial2: T,
    shoulder: [[T; 4]; 2],
    arm: [[T; 7]; 4],
}

/// Base ← flange rotation enclosure, row-major (`r[i][j]` = component `i` of axis `j`).
pub(crate) type Rot<T> = [[T; 3]; 3];

/// Wrist centre and flange rotation of a pose set, from the set's parameters.
pub(crate) struct PoseSet<T> {
    pub(crate) wrist: [T; 3],
    pub(crate) rotation: Rot<T>,
}

/// The constants of a grasp plane: the wrist centre and the flange rotation of a gripper pose
/// are affine in the reference point and harmonic in θ.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PlaneMap {
    /// Base-frame constant of the wrist centre: `o + w_x·n`.
    c0: [f64; 3],
    u: [f64; 3],
    v: [f64; 3],
    /// Per base axis `i`: the wrist centre's `a_i cos θ + b_i sin θ`.
    w: [Harmonic; 3],
    /// Flange rotation `r[i][j] = k[i][j] + (ka cos θ + kb sin θ)[i][j]`.
    k: [[f64; 3]; 3],
    r: [[Harmonic; 3]; 3],
}

impl PlaneMap {
    /// The map of the grasp frame base ← grasp `(o, u, v, n)` for a tool flange ← gripper and
    /// the robot's wrist-to-flange distance `c4`.
    pub(crate) fn new(
        pose_base_grasp: &DAffine3,
        c4: f64,
        pose_flange_gripper: &DAffine3,
    ) -> PlaneMap {
        let m = pose_base_grasp.matrix3;
        let (u, v, n) = (m.x_axis, m.y_axis, m.z_axis);
        let o = pose_base_grasp.translation;
        let gf = pose_flange_gripper.inverse();
        // The wrist centre in the gripper frame.
        let w = gf.transform_point3(DVec3::new(0.0, 0.0, -c4));
        let g = gf.matrix3;
        // Gripper axes in base: x = n, y = −s·u + c·v, z = −c·u − s·v; R_gf rows g_k.
        let gr = |k: usize, j: usize| g.col(j)[k];
        let zero = Harmonic::new(0.0, 0.0);
        let mut out = PlaneMap {
            c0: [0.0; 3],
            u: u.to_array(),
            v: v.to_array(),
            w: [zero; 3],
            k: [[0.0; 3]; 3],
            r: [[zero; 3]; 3],
        };
        for i in 0..3 {
            out.c0[i] = o[i] + w.x * n[i];
            out.w[i] = Harmonic::new(-w.z * u[i] + w.y * v[i], -w.y * u[i] - w.z * v[i]);
            for j in 0..3 {
                out.k[i][j] = n[i] * gr(0, j);
                out.r[i][j] = Harmonic::new(
                    v[i] * gr(1, j) - u[i] * gr(2, j),
                    -u[i] * gr(1, j) - v[i] * gr(2, j),
                );
            }
        }
        out
    }

    /// The wrist centre and flange rotation for reference points `x·u + y·v` (+ the
    /// constant) and θ, in any number type (rotation columns 0 and 1 only with `full`).
    pub(crate) fn pose_set<T: Scalar>(&self, x: T, y: T, theta: T, full: bool) -> PoseSet<T> {
        let offset = std::array::from_fn(|i| x.mul_f(self.u[i]) + y.mul_f(self.v[i]));
        self.pose_set_at(offset, theta, full, 0.0, 0.0)
    }

    /// [`pose_set`](Self::pose_set) with the reference point's offset from the frame origin
    /// given directly (base frame), the wrist centre widened by `grow_wrist` and each rotation
    /// entry by `grow_rotation` (for sets of rotations near these, see the tables).
    pub(crate) fn pose_set_at<T: Scalar>(
        &self,
        offset: [T; 3],
        theta: T,
        full: bool,
        grow_wrist: f64,
        grow_rotation: f64,
    ) -> PoseSet<T> {
        let at = Angle::of(theta.value());
        let wrist = std::array::from_fn(|i| {
            (offset[i] + theta.harmonic(&self.w[i], &at))
                .add_f(self.c0[i])
                .widen(INPUT_SLACK + grow_wrist)
        });
        let zero = T::constant(0.0);
        let mut rotation = [[zero; 3]; 3];
        for (i, row) in rotation.iter_mut().enumerate() {
            for (j, slot) in row.iter_mut().enumerate() {
                if j == 2 || full {
                    *slot = theta
                        .harmonic(&self.r[i][j], &at)
                        .add_f(self.k[i][j])
                        .widen(INPUT_SLACK + grow_rotation);
                }
            }
        }
        PoseSet { wrist, rotation }
    }
}

impl Opw {
    /// The position and wrist quantities over a pose set (wrist quantities 0 without a
    /// rotation, and for the arm branches outside `arms`, a bit mask by arm index).
    fn eval<T: Scalar>(
        &self,
        c: &[T; 3],
        r: Option<&Rot<T>>,
        need_t6: bool,
        arms: u8,
        shoulders: u8,
    ) -> Eval<T> {
        use std::f64::consts::PI;
        let p = &self.p;
        let zero = T::constant(0.0);
        let rxy2 = c[0].sqr() + c[1].sqr();
        let radial2 = rxy2.add_f(-p.b * p.b);
        let radial = radial2.sqrt();
        let dz = c[2].add_f(-p.c1);
        // Near the joint-1 axis the exact code takes joint 1 from a reference: a full turn.
        let phi = if rxy2.value().lo() < 1e-20 {
            T::full_turn()
        } else {
            T::atan2(c[1], c[0])
        };
        let lateral = T::atan2(T::constant(p.b), radial);
        let c2_2 = p.c2 * p.c2;
        // acos((s² + c2² − κ²) / (2 s c2)) and acos((s² − c2² − κ²) / (2 c2 κ)).
        let alpha = 0.5 / p.c2;
        let beta = (c2_2 - self.kappa2) * 0.5 / p.c2;
        let inv_b = 0.5 / (p.c2 * self.kappa);
        let mut shoulder = [[zero; 4]; 2];
        let mut arm = [[zero; 7]; 4];
        for (sh, slot) in shoulder.iter_mut().enumerate() {
            if shoulders & (1 << sh) == 0 {
                continue;
            }
            let along = if sh == 0 {
                radial.add_f(-p.a1)
            } else {
                radial.add_f(p.a1)
            };
            let s2 = along.sqr() + dz.sqr();
            let s = s2.sqrt();
            let arg_a = s.lin_recip(alpha, beta);
            let arg_b = s2.add_f(-c2_2 - self.kappa2).mul_f(inv_b);
            let a = arg_a.widen(ACOS_ARG_SLACK).acos();
            let b = arg_b.widen(ACOS_ARG_SLACK).acos();
            let g = T::atan2(along, dz);
            let t1 = if sh == 0 {
                phi - lateral
            } else {
                (phi + lateral).add_f(-PI)
            };
            *slot = [s, arg_a, arg_b, t1];
            // Front-up, front-down, back-up, back-down (opw.rs `position`).
            let pairs = if sh == 0 {
                [
                    ((-a) + g, b.add_f(-self.psi3)),
                    (a + g, (-b).add_f(-self.psi3)),
                ]
            } else {
                [
                    (a - g, (-b).add_f(-self.psi3)),
                    ((-a) - g, b.add_f(-self.psi3)),
                ]
            };
            for (e, (t2, t3)) in pairs.into_iter().enumerate() {
                let row = &mut arm[2 * sh + e];
                row[ARM_T2] = t2;
                row[ARM_T3] = t3;
                // θ2 + θ3 in one expression (a and b enter once each).
                row[ARM_SUM] = match (sh, e) {
                    (0, 0) => (b - a) + g,
                    (0, _) => (a - b) + g,
                    (_, 0) => (a - b) - g,
                    _ => (b - a) - g,
                }
                .add_f(-self.psi3);
            }
        }
        let mut e = Eval {
            radial2,
            shoulder,
            arm,
        };
        if let Some(r) = r {
            self.wrist_eval(&mut e, r, need_t6, arms);
        }
        e
    }

    /// The wrist quantities of the arm branches in `arms` (bit mask by arm index).
    fn wrist_eval<T: Scalar>(&self, e: &mut Eval<T>, r: &Rot<T>, need_t6: bool, arms: u8) {
        let shoulder = &e.shoulder;
        let arm = &mut e.arm;
        {
            let trig1 = [shoulder[0][SH_T1].sin_cos(), shoulder[1][SH_T1].sin_cos()];
            for (ai, row) in arm.iter_mut().enumerate() {
                if arms & (1 << ai) == 0 {
                    continue;
                }
                let (s1, c1) = trig1[ai / 2];
                let (ss, cs) = row[ARM_SUM].sin_cos();
                let (zx, zy, zz) = (r[0][2], r[1][2], r[2][2]);
                // z_c = Ry(−s23)·Rz(−θ1)·z_flange.
                let vx = c1 * zx + s1 * zy;
                let vy = s1 * (-zx) + c1 * zy;
                let zcx = (cs * vx - ss * zz).widen(UNIT_SLACK);
                let zcy = vy.widen(UNIT_SLACK);
                let zcz = (ss * vx + cs * zz).widen(UNIT_SLACK);
                let s5 = (zcx.sqr() + zcy.sqr()).sqrt();
                row[ARM_S5] = s5;
                row[ARM_T4] = T::atan2(zcy, zcx);
                row[ARM_T5] = T::atan2(s5, zcz);
                if need_t6 {
                    // w = R_flangeᵀ·(forearm z axis): θ6 = atan2(w_y, −w_x).
                    let fa = [c1 * ss, s1 * ss, cs];
                    let w = |j: usize| r[0][j] * fa[0] + r[1][j] * fa[1] + r[2][j] * fa[2];
                    let (wx, wy) = (w(0).widen(UNIT_SLACK), w(1).widen(UNIT_SLACK));
                    row[ARM_T6] = T::atan2(wy, -wx);
                }
            }
        }
    }

    /// The three-valued branch answers from (tightened) enclosures; the wrist is read only
    /// for the arm branches in `arms` (the others are decided by joints 1–3 or left unsure).
    /// Also returns the arm branches whose arm part (reach, joints 1–3) is never.
    fn decide(
        &self,
        e: &Eval<Interval>,
        limits: &JointLimits,
        joint1: bool,
        need_t6: bool,
        arms: u8,
        shoulders: u8,
    ) -> (BranchReach, u8) {
        let mut arm_never = 0u8;
        use std::f64::consts::PI;
        let mut out = BranchReach::UNKNOWN;
        let lim = |i: usize, t: Interval| -> Tri {
            self.joint_interval(i, t)
                .within_limits(limits.lower[i], limits.upper[i], LIMIT_MARGIN)
        };
        let radial = nonneg(e.radial2.widen(1e-14));
        for (sh, q) in e.shoulder.iter().enumerate() {
            if shoulders & (1 << sh) == 0 {
                continue;
            }
            let reach = radial
                .and(positive(q[SH_LEN].widen(1e-15)))
                .and(unit_arg(q[SH_A]))
                .and(unit_arg(q[SH_B]));
            let j1 = if joint1 { lim(0, q[SH_T1]) } else { Tri::Sure };
            for elbow in 0..2 {
                let a = 2 * sh + elbow;
                let Some(row) = e.arm.get(a) else { continue };
                let arm = reach
                    .and(j1)
                    .and(lim(1, row[ARM_T2]))
                    .and(lim(2, row[ARM_T3]));
                let bits = 0b11u8 << (2 * a);
                if arm == Tri::Never {
                    out.never |= bits;
                    arm_never |= 1 << a;
                    continue;
                }
                if arms & (1 << a) == 0 {
                    continue;
                }
                let singular = row[ARM_S5].lo() < SINGULAR_S5;
                let solutions = [
                    (row[ARM_T4], row[ARM_T5], row[ARM_T6]),
                    (row[ARM_T4].add_f(PI), -row[ARM_T5], row[ARM_T6].add_f(-PI)),
                ];
                let mut sure_w = [false; 2];
                let mut never_w = [true; 2];
                for (t4, t5, t6) in solutions {
                    let free =
                        |i: usize| limits.upper[i] - limits.lower[i] >= std::f64::consts::TAU;
                    let j4 = if singular && !free(3) {
                        Tri::Unsure
                    } else {
                        lim(3, t4)
                    };
                    let j6 = if free(5) {
                        Tri::Sure
                    } else if singular || !need_t6 {
                        Tri::Unsure
                    } else {
                        lim(5, t6)
                    };
                    let q5 = self.joint_interval(4, t5);
                    let wrist = j4.and(lim(4, t5)).and(j6);
                    let flip = flip_of(q5);
                    for w in 0..2 {
                        let is_w = flip == Some(w == 1);
                        let other = flip == Some(w != 1);
                        if arm == Tri::Sure && is_w && wrist == Tri::Sure {
                            sure_w[w] = true;
                        }
                        if !(other || wrist == Tri::Never) {
                            never_w[w] = false;
                        }
                    }
                }
                for w in 0..2 {
                    let bit = 1u8 << (2 * a + w);
                    if sure_w[w] {
                        out.sure |= bit;
                    } else if never_w[w] {
                        out.never |= bit;
                    }
                }
            }
        }
        (out, arm_never)
    }

    /// The URDF value enclosure of joint `i` at model angles `t`.
    #[inline]
    fn joint_interval(&self, i: usize, t: Interval) -> Interval {
        t.add_f(self.p.offsets[i]).mul_f(self.signs[i])
    }
}

/// Sure when the interval is ≥ 0, never when below 0.
fn nonneg(x: Interval) -> Tri {
    if x.lo() >= 0.0 {
        Tri::Sure
    } else if x.hi() < 0.0 {
        Tri::Never
    } else {
        Tri::Unsure
    }
}

/// Sure when the interval is > 0, never when ≤ 0.
fn positive(x: Interval) -> Tri {
    if x.lo() > 0.0 {
        Tri::Sure
    } else if x.hi() <= 0.0 {
        Tri::Never
    } else {
        Tri::Unsure
    }
}

/// An `acos` argument (widened): sure within `[−1, 1]`, never clear of the exact code's
/// accepted `[−1 − 1e-12, 1 + 1e-12]`.
fn unit_arg(x: Interval) -> Tri {
    let x = x.widen(ACOS_ARG_SLACK);
    if x.lo() >= -1.0 && x.hi() <= 1.0 {
        Tri::Sure
    } else if x.lo() > 1.0 + ACOS_SLACK || x.hi() < -1.0 - ACOS_SLACK {
        Tri::Never
    } else {
        Tri::Unsure
    }
}

/// The wrist branch of a joint-5 enclosure: `Some(true)` (flip: joint 5 wrapped to (−π, π]
/// is negative) or `Some(false)` for the whole interval, `None` when it may change sign.
fn flip_of(q5: Interval) -> Option<bool> {
    use std::f64::consts::{PI, TAU};
    if !q5.is_finite() || q5.width() >= PI {
        return None;
    }
    let m = 1e-12;
    let k = ((q5.lo() + PI) / TAU).floor();
    let lo = q5.lo() - k * TAU;
    let hi = q5.hi() - k * TAU;
    if lo >= m && hi <= PI - m {
        Some(false)
    } else if lo >= -PI + m && hi <= -m {
        Some(true)
    } else {
        None
    }
}

/// Whether every value of `q`, moved by some multiple of 2π, lies within `[lower, upper]`
/// (by [`LIMIT_MARGIN`]): `Sure`; whether no value of it does for any multiple: `Never`.
pub(crate) fn within_wrapped(q: Interval, lower: f64, upper: f64) -> Tri {
    use std::f64::consts::TAU;
    if !q.is_finite() {
        return if upper - lower >= TAU + 2.0 * LIMIT_MARGIN {
            Tri::Sure
        } else {
            Tri::Unsure
        };
    }
    let (lo, hi) = (lower + LIMIT_MARGIN, upper - LIMIT_MARGIN);
    // Every single value fits once the range spans a full turn.
    if hi - lo >= TAU {
        return Tri::Sure;
    }
    if wrap_within(q, lower, upper).is_some() {
        return Tri::Sure;
    }
    // Some shift meets the range (with the exact code's slack): unsure; none: never.
    let slack = 1e-9;
    let k_first = ((lower - slack - q.hi()) / TAU).ceil();
    let meets = q.add_f(k_first * TAU).lo() <= upper + slack;
    if meets { Tri::Unsure } else { Tri::Never }
}

/// `q` moved by the multiple of 2π that puts all of it within `[lower, upper]` (by
/// [`LIMIT_MARGIN`]), if one does.
fn wrap_within(q: Interval, lower: f64, upper: f64) -> Option<Interval> {
    use std::f64::consts::TAU;
    let (lo, hi) = (lower + LIMIT_MARGIN, upper - LIMIT_MARGIN);
    if !q.is_finite() || q.width() > hi - lo {
        return None;
    }
    let k = ((lo - q.lo()) / TAU).ceil();
    let shifted = q.add_f(k * TAU);
    (shifted.lo() >= lo && shifted.hi() <= hi).then_some(shifted)
}

/// A closed form evaluated over grasp-plane patches step by step (the UR's and the Panda's
/// interval forms, `ur_reach.rs` and `panda_reach.rs`): its quantities over a pose set in any
/// number type, their intersection with the mean-value form, and its three-valued decision.
pub(crate) trait PatchForm {
    /// The closed form's quantities in number type `T`.
    type Eval<T: Scalar>: Copy;
    /// The grasp plane's map from patch parameters to poses.
    fn map(&self) -> &PlaneMap;
    /// The quantities over `set`; `plain`, when given, is the plain evaluation of the same
    /// patch, whose discrete choices this one repeats.
    fn eval<T: Scalar>(
        &self,
        set: &PoseSet<T>,
        plain: Option<&Self::Eval<Interval>>,
    ) -> Self::Eval<T>;
    /// `plain` intersected with its mean-value form (`dual` over the box of half-widths
    /// `radius`, `at_c` at its centre).
    fn tighten<const N: usize>(
        plain: &Self::Eval<Interval>,
        dual: &Self::Eval<Dual<N>>,
        at_c: &Self::Eval<Interval>,
        radius: &[f64; N],
    ) -> Self::Eval<Interval>;
    /// The three-valued answers from (tightened) enclosures.
    fn decide(&self, e: &Self::Eval<Interval>, limits: &JointLimits) -> BranchReach;
}

/// Three-valued reach of the branches `open` over the patch `x × y × θ` by `form`: plain
/// intervals, then, for what stays unsure, the mean-value form over all three parameters
/// (`Some(true)`) or over θ only (`Some(false)`).
pub(crate) fn patch_reach<F: PatchForm>(
    form: &F,
    limits: &JointLimits,
    [x, y, t]: [Interval; 3],
    open: u8,
    mean: Option<bool>,
) -> BranchReach {
    let set = form.map().pose_set(x, y, t, true);
    let plain = form.eval(&set, None);
    let first = form.decide(&plain, limits);
    let open = first.unsure() & open;
    let Some(full) = mean.filter(|_| open != 0) else {
        return first;
    };
    let (cx, cy, ct) = (x.mid(), y.mid(), t.mid());
    let rt = (t.hi() - ct).max(ct - t.lo());
    let map = form.map();
    let tight = if full {
        let d = map.pose_set(
            Dual::<3>::param(x, 0),
            Dual::param(y, 1),
            Dual::param(t, 2),
            true,
        );
        let c = map.pose_set(
            Interval::point(cx),
            Interval::point(cy),
            Interval::point(ct),
            true,
        );
        let radius = [
            (x.hi() - cx).max(cx - x.lo()),
            (y.hi() - cy).max(cy - y.lo()),
            rt,
        ];
        F::tighten(
            &plain,
            &form.eval(&d, Some(&plain)),
            &form.eval(&c, Some(&plain)),
            &radius,
        )
    } else {
        let d = map.pose_set(Dual::<1>::fixed(x), Dual::fixed(y), Dual::param(t, 0), true);
        let c = map.pose_set(x, y, Interval::point(ct), true);
        F::tighten(
            &plain,
            &form.eval(&d, Some(&plain)),
            &form.eval(&c, Some(&plain)),
            &[rt],
        )
    };
    first.refine(form.decide(&tight, limits))
}

/// A quantity's plain enclosure `p` intersected with its mean-value form: `c` evaluated at
/// the box centre, `d` (value and derivative enclosures) over the box of half-widths
/// `radius`; `angle` for an unwrapped angle (arcs aligned by a multiple of 2π first).
pub(crate) fn mean_value<const N: usize>(
    p: Interval,
    d: &Dual<N>,
    c: Interval,
    radius: &[f64; N],
    angle: bool,
) -> Interval {
    use std::f64::consts::{PI, TAU};
    let base = p.intersect(d.v).unwrap_or(p);
    if !c.is_finite() {
        return base;
    }
    // Σ_j G_j·[−r_j, r_j] = [−Σ |G_j|·r_j, Σ |G_j|·r_j] (rounded up).
    let mut spread = 0.0f64;
    for (g, r) in d.d.iter().zip(radius) {
        spread = (spread + (g.mag() * r).next_up()).next_up();
    }
    let mv = c.widen(spread);
    if !mv.is_finite() {
        return base;
    }
    if !angle {
        return base.intersect(mv).unwrap_or(base);
    }
    // Unwrapped arcs of one continuous angle, each up to a multiple of 2π: a full turn
    // says nothing; two arcs under a half turn each that share the true range have
    // midpoints less than π apart once aligned, so rounding finds the alignment.
    if base.width() >= TAU {
        return if mv.width() < TAU { mv } else { base };
    }
    if base.width() >= PI || mv.width() >= PI {
        return base;
    }
    let k = ((base.mid() - mv.mid()) / TAU).round();
    let mv = mv.add_f(k * TAU);
    base.intersect(mv).unwrap_or(base)
}

/// Each quantity of a table of rows of `plain` (out) intersected with its mean-value form
/// ([`mean_value`]): `dual` and `at_c` the same table over the box and at its centre;
/// `angle[q]` for the columns that are unwrapped angles.
pub(crate) fn mean_value_rows<const R: usize, const Q: usize, const N: usize>(
    out: &mut [[Interval; Q]; R],
    dual: &[[Dual<N>; Q]; R],
    at_c: &[[Interval; Q]; R],
    radius: &[f64; N],
    angle: &[bool; Q],
) {
    for ((row, d), c) in out.iter_mut().zip(dual).zip(at_c) {
        for (q, slot) in row.iter_mut().enumerate() {
            *slot = mean_value(*slot, &d[q], c[q], radius, angle[q]);
        }
    }
}

/// Intersects every quantity of the plain evaluation `plain` with its mean-value form: `at_c`
/// evaluated at the box centre, `dual` over the box of half-widths `radius`.
fn tighten<const N: usize>(
    plain: &Eval<Interval>,
    dual: &Eval<Dual<N>>,
    at_c: &Eval<Interval>,
    radius: &[f64; N],
    arms: u8,
    wrist: bool,
) -> Eval<Interval> {
    let one = |p: Interval, d: &Dual<N>, c: Interval, angle: bool| -> Interval {
        mean_value(p, d, c, radius, angle)
    };
    let mut out = *plain;
    out.radial2 = one(plain.radial2, &dual.radial2, at_c.radial2, false);
    for sh in 0..2 {
        for q in 0..4 {
            out.shoulder[sh][q] = one(
                plain.shoulder[sh][q],
                &dual.shoulder[sh][q],
                at_c.shoulder[sh][q],
                q == SH_T1,
            );
        }
    }
    // The wrist quantities only where asked for (`dual` holds them for `arms` only).
    let quantities = if wrist { 7 } else { 3 };
    for a in 0..4 {
        if arms & (1 << a) == 0 {
            continue;
        }
        for (q, &angle) in ARM_ANGLE.iter().enumerate().take(quantities) {
            out.arm[a][q] = one(plain.arm[a][q], &dual.arm[a][q], at_c.arm[a][q], angle);
        }
    }
    out
}

/// The interval IK of one grasp frame and tool, prepared once and asked about many patches
/// of the plane (see the module docs): per patch `[x0, x1] × [y0, y1] × [θ0, θ1]`, which
/// branches reach every pose, which none.
#[derive(Clone, Debug)]
pub struct GraspPlaneReach<'r> {
    robot: &'r Robot,
    model: PlaneModel<'r>,
    map: PlaneMap,
    pose_base_grasp: DAffine3,
    pose_flange_gripper: DAffine3,
    need_t6: bool,
}

impl<'r> GraspPlaneReach<'r> {
    /// The evaluator of the grasp frame base ← grasp for the tool flange ← gripper: the
    /// interval IK through the wrist centre for an OPW arm, through the wrist point `p5` for
    /// a Universal Robots arm (`ur_reach.rs`), through frame 6 for a Panda
    /// (`panda_reach.rs`).
    ///
    /// # Errors
    /// [`KinematicsError::NeedsOpw`] for an arm without an interval form (none `Robot`
    /// loads today).
    pub fn new(
        robot: &'r Robot,
        pose_base_grasp: DAffine3,
        pose_flange_gripper: &DAffine3,
    ) -> Result<GraspPlaneReach<'r>, KinematicsError> {
        let limits = robot.chain().joint_limits();
        let need_t6 = limits.upper[5] - limits.lower[5] < std::f64::consts::TAU;
        if let Some((arm, q7)) = robot.panda_arm() {
            let panda = PandaPlane::new(arm, q7, &pose_base_grasp, pose_flange_gripper);
            return Ok(GraspPlaneReach {
                robot,
                model: PlaneModel::Panda(Box::new(panda)),
                // Unused for a Panda (its plane map lives in `PandaPlane`, in DH frames).
                map: PlaneMap::new(&pose_base_grasp, 0.0, pose_flange_gripper),
                pose_base_grasp,
                pose_flange_gripper: *pose_flange_gripper,
                need_t6,
            });
        }
        if let Some(arm) = robot.ur_arm() {
            let ur = UrPlane::new(arm, &pose_base_grasp, pose_flange_gripper);
            return Ok(GraspPlaneReach {
                robot,
                model: PlaneModel::Ur(Box::new(ur)),
                // Unused for a UR arm (its plane map lives in `UrPlane`, in DH frames).
                map: PlaneMap::new(&pose_base_grasp, 0.0, pose_flange_gripper),
                pose_base_grasp,
                pose_flange_gripper: *pose_flange_gripper,
                need_t6,
            });
        }
        let model = robot.opw_model().ok_or_else(|| KinematicsError::NeedsOpw {
            what: "the interval IK of the grasp plane",
            robot: robot.name().to_string(),
            family: robot.family().name(),
            fix: "decide reach by exact IK (Robot::ik) at the configurations asked about",
        })?;
        Ok(GraspPlaneReach {
            robot,
            model: PlaneModel::Opw(&model.ik),
            map: PlaneMap::new(&pose_base_grasp, model.params.c4, pose_flange_gripper),
            pose_base_grasp,
            pose_flange_gripper: *pose_flange_gripper,
            need_t6,
        })
    }

    /// The OPW closed form, `None` for a UR arm.
    pub(crate) fn opw(&self) -> Option<&'r Opw> {
        match self.model {
            PlaneModel::Opw(o) => Some(o),
            PlaneModel::Ur(_) | PlaneModel::Panda(_) => None,
        }
    }

    /// The robot.
    pub fn robot(&self) -> &'r Robot {
        self.robot
    }

    /// Base ← grasp.
    pub fn pose_base_grasp(&self) -> &DAffine3 {
        &self.pose_base_grasp
    }

    /// Flange ← gripper.
    pub fn pose_flange_gripper(&self) -> &DAffine3 {
        &self.pose_flange_gripper
    }

    /// Every branch's answer over the patch: plain interval arithmetic, then the mean-value
    /// form for the arm branches with a branch left unsure.
    pub fn reach(&self, x: [f64; 2], y: [f64; 2], theta: [f64; 2]) -> BranchReach {
        self.evaluate(x, y, theta, MeanValue::Full, 0xff)
    }

    /// [`reach`](Self::reach) for the branches in `open` only (bit = [`crate::Branch`]
    /// index): the wrist is evaluated only for their arm branches, and the answer for the
    /// other branches may be left unknown (cheaper).
    pub fn reach_open(&self, x: [f64; 2], y: [f64; 2], theta: [f64; 2], open: u8) -> BranchReach {
        self.evaluate(x, y, theta, MeanValue::Full, open)
    }

    /// [`reach_open`](Self::reach_open) with the mean-value form in θ only (x and y as plain
    /// intervals): cheaper, and as tight for cells small against the θ range.
    pub fn reach_open_theta(
        &self,
        x: [f64; 2],
        y: [f64; 2],
        theta: [f64; 2],
        open: u8,
    ) -> BranchReach {
        self.evaluate(x, y, theta, MeanValue::Theta, open)
    }

    /// [`reach`](Self::reach) with plain interval arithmetic only (cheaper, looser).
    pub fn reach_plain(&self, x: [f64; 2], y: [f64; 2], theta: [f64; 2]) -> BranchReach {
        self.evaluate(x, y, theta, MeanValue::Off, 0xff)
    }

    /// [`reach_open`](Self::reach_open) with plain interval arithmetic only.
    pub fn reach_plain_open(
        &self,
        x: [f64; 2],
        y: [f64; 2],
        theta: [f64; 2],
        open: u8,
    ) -> BranchReach {
        self.evaluate(x, y, theta, MeanValue::Off, open)
    }

    /// The branches with an IK solution within the joint limits at the single configuration
    /// `(x, y, θ)` (exact, [`Robot::feasible_branches`]): a cheap disproof of a patch holding
    /// it.
    pub fn exact_branches(&self, x: f64, y: f64, theta: f64) -> u8 {
        let (s, c) = theta.sin_cos();
        let g = DAffine3::from_cols(
            DVec3::Z,
            DVec3::new(-s, c, 0.0),
            DVec3::new(-c, -s, 0.0),
            DVec3::new(x, y, 0.0),
        );
        let pose = self.pose_base_grasp * g * self.pose_flange_gripper.inverse();
        self.robot.feasible_branches(&pose)
    }

    /// Joint 1 alone over the patch, per shoulder (front, back): within its limits for every
    /// pose whose arm solution exists (`Sure`), for none (`Never`), or unknown. Plain interval
    /// arithmetic on the position sub-problem.
    pub fn joint1(&self, x: [f64; 2], y: [f64; 2], theta: [f64; 2]) -> [Tri; 2] {
        let Some(o) = self.opw() else {
            return [Tri::Unsure; 2];
        };
        let limits = self.robot.chain().joint_limits();
        let (x, y, t) = (ordered(x), ordered(y), ordered(theta));
        let set = self.map.pose_set(x, y, t, false);
        let e = o.eval(&set.wrist, None, false, 0, 0b11);
        [0, 1].map(|sh| {
            o.joint_interval(0, e.shoulder[sh][SH_T1]).within_limits(
                limits.lower[0],
                limits.upper[0],
                LIMIT_MARGIN,
            )
        })
    }

    fn evaluate(
        &self,
        x: [f64; 2],
        y: [f64; 2],
        theta: [f64; 2],
        mean_value: MeanValue,
        open: u8,
    ) -> BranchReach {
        let limits = self.robot.chain().joint_limits();
        let o = match &self.model {
            PlaneModel::Opw(o) => *o,
            PlaneModel::Ur(ur) => {
                let mean = match mean_value {
                    MeanValue::Off => None,
                    MeanValue::Full => Some(true),
                    MeanValue::Theta => Some(false),
                };
                return patch_reach(
                    &**ur,
                    limits,
                    [ordered(x), ordered(y), ordered(theta)],
                    open,
                    mean,
                );
            }
            PlaneModel::Panda(panda) => {
                let mean = match mean_value {
                    MeanValue::Off => None,
                    MeanValue::Full => Some(true),
                    MeanValue::Theta => Some(false),
                };
                return patch_reach(
                    &**panda,
                    limits,
                    [ordered(x), ordered(y), ordered(theta)],
                    open,
                    mean,
                );
            }
        };
        let need_t6 = self.need_t6;
        let map = &self.map;
        let (x, y, t) = (ordered(x), ordered(y), ordered(theta));
        // Plain intervals: the arm part first (the shoulders of `open` only), the wrist for
        // the arm branches left.
        let sh = shoulders_of(open);
        let set = map.pose_set(x, y, t, need_t6);
        let mut plain = o.eval(&set.wrist, None, need_t6, 0, sh);
        let (_, arm_never) = o.decide(&plain, limits, true, need_t6, 0, sh);
        let live = !arm_never & arms_of(open);
        o.wrist_eval(&mut plain, &set.rotation, need_t6, live);
        let (first, _) = o.decide(&plain, limits, true, need_t6, live, sh);
        let open = first.unsure() & open;
        if open == 0 || mean_value == MeanValue::Off {
            return first;
        }
        // The mean-value form for the arm branches with an open branch.
        let arms = arms_of(open);
        let sh = shoulders_of(open);
        let (cx, cy, ct) = (x.mid(), y.mid(), t.mid());
        let rt = (t.hi() - ct).max(ct - t.lo());
        let tight = if mean_value == MeanValue::Theta {
            // In θ only: f(X, Y, T) ⊆ f(X, Y, θc) + ∂f/∂θ(X, Y, T)·(T − θc).
            let d = map.pose_set(
                Dual::<1>::fixed(x),
                Dual::fixed(y),
                Dual::param(t, 0),
                need_t6,
            );
            let dual = o.eval(&d.wrist, Some(&d.rotation), need_t6, arms, sh);
            let c = map.pose_set(x, y, Interval::point(ct), need_t6);
            let at_c = o.eval(&c.wrist, Some(&c.rotation), need_t6, arms, sh);
            tighten(&plain, &dual, &at_c, &[rt], arms, true)
        } else {
            let d = map.pose_set(
                Dual::<3>::param(x, 0),
                Dual::param(y, 1),
                Dual::param(t, 2),
                need_t6,
            );
            let dual = o.eval(&d.wrist, Some(&d.rotation), need_t6, arms, sh);
            let c = map.pose_set(
                Interval::point(cx),
                Interval::point(cy),
                Interval::point(ct),
                need_t6,
            );
            let at_c = o.eval(&c.wrist, Some(&c.rotation), need_t6, arms, sh);
            let radius = [
                (x.hi() - cx).max(cx - x.lo()),
                (y.hi() - cy).max(cy - y.lo()),
                rt,
            ];
            // Wrist quantities of arm branches outside `arms` are not evaluated in `dual`:
            // the decision below reads the wrist of `arms` only.
            tighten(&plain, &dual, &at_c, &radius, arms, true)
        };
        first.refine(o.decide(&tight, limits, true, need_t6, arms, sh).0)
    }
}

/// The closed form a [`GraspPlaneReach`] evaluates.
#[derive(Clone, Debug)]
enum PlaneModel<'r> {
    /// An OPW arm, through its wrist centre.
    Opw(&'r Opw),
    /// A Universal Robots arm, through its wrist point `p5`.
    Ur(Box<UrPlane<'r>>),
    /// A Franka Panda with joint 7 held, through the origin of its frame 6.
    Panda(Box<PandaPlane<'r>>),
}

/// Which mean-value form [`GraspPlaneReach`] adds to plain interval arithmetic.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum MeanValue {
    /// None.
    Off,
    /// Over x, y and θ.
    Full,
    /// Over θ only (x and y as plain intervals: cheaper, as tight for small cells).
    Theta,
}

/// The shoulders (bit 0 front, bit 1 back) of the branches `bits`.
fn shoulders_of(bits: u8) -> u8 {
    u8::from(bits & 0x0f != 0) | (u8::from(bits & 0xf0 != 0) << 1)
}

/// The arm branches (bit mask by arm index) of the branches `bits`.
fn arms_of(bits: u8) -> u8 {
    (0..4).fold(0u8, |m, a| {
        m | (u8::from(bits & (0b11 << (2 * a)) != 0) << a)
    })
}

/// A pair of bounds in either order as an interval.
fn ordered(r: [f64; 2]) -> Interval {
    Interval::new(r[0].min(r[1]), r[0].max(r[1]))
}

/// Joints 2–6 (joint 1 free) over a set of poses in a grasp plane through the base origin,
/// `map` (the tables' local sets): reference points in the box `offset` (base frame), θ in
/// `theta`, every rotation within `grow` (the entry-wise bound `2 sin(ρ/2)` of rotations by
/// at most ρ) of these, the wrist centre within `grow·|w_g|` of its value. Plain interval
/// arithmetic.
pub(crate) fn reach_local(
    robot: &Robot,
    map: &PlaneMap,
    offset: [Interval; 3],
    theta: Interval,
    grow_wrist: f64,
    grow_rotation: f64,
) -> BranchReach {
    let Some(model) = robot.opw_model() else {
        return BranchReach::UNKNOWN;
    };
    let o = &model.ik;
    let limits = robot.chain().joint_limits();
    let need_t6 = limits.upper[5] - limits.lower[5] < std::f64::consts::TAU;
    let set = map.pose_set_at(offset, theta, need_t6, grow_wrist, grow_rotation);
    let mut e = o.eval(&set.wrist, None, need_t6, 0, 0b11);
    let (_, arm_never) = o.decide(&e, limits, false, need_t6, 0, 0b11);
    let live = !arm_never & 0x0f;
    o.wrist_eval(&mut e, &set.rotation, need_t6, live);
    o.decide(&e, limits, false, need_t6, live, 0b11).0
}

impl Robot {
    /// Whether [`GraspPlaneReach`] proves reach for this arm: an OPW arm (through its wrist
    /// centre), a Universal Robots arm (through its wrist point) or a Franka Panda with joint
    /// 7 held (through its frame 6); every arm `Robot` loads has one.
    pub fn has_interval_ik(&self) -> bool {
        self.opw_model().is_some() || self.ur_arm().is_some() || self.panda_arm().is_some()
    }

    /// Three-valued reachability of every branch over a grasp-plane patch (see the module
    /// docs for the proof), for the tool flange ← gripper `pose_flange_gripper`: plain
    /// interval arithmetic first, the mean-value form for the branches left unsure. (For many
    /// patches of one plane, prepare a [`GraspPlaneReach`] once.) Nothing is known
    /// ([`BranchReach::UNKNOWN`]) for an arm without a spherical wrist.
    pub fn reach_patch(&self, patch: &GraspPatch, pose_flange_gripper: &DAffine3) -> BranchReach {
        GraspPlaneReach::new(self, patch.pose_base_grasp, pose_flange_gripper)
            .map_or(BranchReach::UNKNOWN, |plane| {
                plane.reach(patch.x, patch.y, patch.theta)
            })
    }

    /// Joints 1–3 of every arm branch over the wrist centres of a parallelogram (base frame):
    /// `centre + s·e1 + t·e2` for `s, t ∈ [−1, 1]` (the arm constraint's wrist cells), by the
    /// mean-value form over `(s, t)` intersected with plain interval arithmetic (see the module
    /// docs). Per [`crate::ArmBranch`] index; `None` for an arm without a spherical wrist.
    pub fn arm_ik_square(&self, centre: DVec3, e1: DVec3, e2: DVec3) -> Option<[ArmBox; 4]> {
        self.arm_ik_square_of(centre, e1, e2, 0x0f)
    }

    /// [`arm_ik_square`](Self::arm_ik_square) for the arm branches in `arms` (bit mask by
    /// index); the entries of the others are unspecified (not evaluated).
    pub fn arm_ik_square_of(
        &self,
        centre: DVec3,
        e1: DVec3,
        e2: DVec3,
        arms: u8,
    ) -> Option<[ArmBox; 4]> {
        let o = &self.opw_model()?.ik;
        let limits = self.chain().joint_limits();
        let unit = Interval::new(-1.0, 1.0);
        let at = |s: Interval, t: Interval| -> [Interval; 3] {
            std::array::from_fn(|i| {
                (s.mul_f(e1[i]) + t.mul_f(e2[i]))
                    .add_f(centre[i])
                    .widen(INPUT_SLACK)
            })
        };
        let sh = u8::from(arms & 0b0011 != 0) | (u8::from(arms & 0b1100 != 0) << 1);
        let plain = o.eval(&at(unit, unit), None, false, 0, sh);
        let first = self.arm_boxes(o, &plain);
        // The mean-value form for the arm branches asked for that plain arithmetic leaves
        // possible.
        let live = (0..4).fold(0u8, |m, a| {
            m | (u8::from(arms & (1 << a) != 0 && first[a].tri != Tri::Never) << a)
        });
        if live == 0 {
            return Some(first);
        }
        let ds = Dual::<2>::param(unit, 0);
        let dt = Dual::<2>::param(unit, 1);
        let dual_c: [Dual<2>; 3] = std::array::from_fn(|i| {
            (ds.mul_f(e1[i]) + dt.mul_f(e2[i]))
                .add_f(centre[i])
                .widen(INPUT_SLACK)
        });
        let dual = o.eval(&dual_c, None, false, 0, sh);
        let zero = Interval::point(0.0);
        let at_c = o.eval(&at(zero, zero), None, false, 0, sh);
        let e = tighten(&plain, &dual, &at_c, &[1.0, 1.0], live, false);
        let _ = limits;
        Some(self.arm_boxes(o, &e))
    }

    /// Per arm branch: reach and joints 1–3 limits, the shifted joint intervals, `q2 ± q3`.
    fn arm_boxes(&self, o: &Opw, e: &Eval<Interval>) -> [ArmBox; 4] {
        let limits = self.chain().joint_limits();
        let radial = nonneg(e.radial2.widen(1e-14));
        std::array::from_fn(|a| {
            let sh = &e.shoulder[a / 2];
            let row = &e.arm[a];
            let reach = radial
                .and(positive(sh[SH_LEN].widen(1e-15)))
                .and(unit_arg(sh[SH_A]))
                .and(unit_arg(sh[SH_B]));
            let model = [sh[SH_T1], row[ARM_T2], row[ARM_T3]];
            let mut tri = reach;
            let mut q = [Interval::ENTIRE; 3];
            let mut shift = [0.0; 3];
            for i in 0..3 {
                let v = o.joint_interval(i, model[i]);
                tri = tri.and(v.within_limits(limits.lower[i], limits.upper[i], LIMIT_MARGIN));
                match shift_into(v, limits.lower[i], limits.upper[i]) {
                    Some(k) => {
                        shift[i] = k;
                        q[i] = v.add_f(k);
                    }
                    None => q[i] = v,
                }
            }
            // q2 ± q3 from θ2 + θ3 when the signs allow (one expression), else the sum.
            let (s2, s3) = (o.signs[1], o.signs[2]);
            let (o2, o3) = (o.p.offsets[1], o.p.offsets[2]);
            let from_sum = |sigma: f64| -> Interval {
                if (sigma * s3 - s2).abs() < 1e-12 {
                    row[ARM_SUM]
                        .mul_f(s2)
                        .add_f(s2 * o2 + sigma * s3 * o3)
                        .add_f(shift[1] + sigma * shift[2])
                } else if sigma > 0.0 {
                    q[1] + q[2]
                } else {
                    q[1] - q[2]
                }
            };
            let (plus, minus) = (from_sum(1.0), from_sum(-1.0));
            ArmBox {
                tri,
                q,
                q2_plus_q3: plus.intersect(q[1] + q[2]).unwrap_or(plus),
                q2_minus_q3: minus.intersect(q[1] - q[2]).unwrap_or(minus),
            }
        })
    }
}

/// The multiple of 2π that moves the whole interval within `[lower, upper]` (nearest the
/// middle when the range spans more than 2π), `None` when no single one does.
fn shift_into(x: Interval, lower: f64, upper: f64) -> Option<f64> {
    use std::f64::consts::TAU;
    if !x.is_finite() {
        return None;
    }
    let middle = 0.5 * (lower + upper);
    let k0 = ((middle - x.mid()) / TAU).round();
    let mut best: Option<f64> = None;
    for dk in [-1.0, 0.0, 1.0] {
        let k = (k0 + dk) * TAU;
        if x.lo() + k >= lower && x.hi() + k <= upper {
            let better =
                best.is_none_or(|b| (x.mid() + k - middle).abs() < (x.mid() + b - middle).abs());
            if better {
                best = Some(k);
            }
        }
    }
    best
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use glam::{DMat3, DQuat};

    fn puma() -> Robot {
        Robot::from_urdf_file(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/robots/puma560.urdf"
        ))
        .unwrap()
    }

    /// The point evaluation reproduces the exact code's angles (the θ6 formula of `eval`
    /// against `Opw::wrist`).
    #[test]
    fn point_evaluation_matches_the_closed_form() {
        let robot = puma();
        let o = &robot.opw_model().unwrap().ik;
        let mut state = 5u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..500 {
            let q: [f64; 6] = std::array::from_fn(|_| (next() - 0.5) * 5.0);
            let pose = robot.fk(&q);
            let c = o.wrist_centre(pose.translation, pose.matrix3.z_axis);
            let r = pose.matrix3;
            let ci = c.to_array().map(Interval::point);
            let ri: Rot<Interval> =
                std::array::from_fn(|i| std::array::from_fn(|j| Interval::point(r.col(j)[i])));
            let e = o.eval(&ci, Some(&ri), true, 0x0f, 0b11);
            let exact = o.position(c, None);
            for (a, t) in exact.iter().enumerate() {
                let Some(t) = t else { continue };
                let row = &e.arm[a];
                let near = |iv: Interval, v: f64| {
                    let k = ((iv.mid() - v) / std::f64::consts::TAU).round();
                    iv.widen(1e-9).contains(v + k * std::f64::consts::TAU)
                };
                assert!(near(e.shoulder[a / 2][SH_T1], t[0]));
                assert!(near(row[ARM_T2], t[1]), "{a}: {:?} {}", row[ARM_T2], t[1]);
                assert!(near(row[ARM_T3], t[2]));
                assert!(near(row[ARM_SUM], t[1] + t[2]));
                let [w, _] = o.wrist(*t, &r, None);
                assert!(near(row[ARM_T4], w[0]), "{:?} {}", row[ARM_T4], w[0]);
                assert!(near(row[ARM_T5], w[1]));
                assert!(near(row[ARM_T6], w[2]), "{:?} {}", row[ARM_T6], w[2]);
            }
        }
    }

    /// Random patches of random grasp planes: every sampled pose agrees with the answer (sure
    /// ⇒ a solution of the branch, never ⇒ none); small patches are mostly decided.
    #[test]
    fn patch_answers_hold_at_sampled_poses() {
        let robot = puma();
        let tool = DAffine3::from_translation(DVec3::new(0.0, 0.0, 0.085));
        let mut state = 99u64;
        let mut next = move || {
            state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut decided, mut total) = (0u32, 0u32);
        for case in 0..600 {
            let axis = DVec3::new(next() - 0.5, next() - 0.5, next() - 0.5).normalize();
            let rot = DMat3::from_quat(DQuat::from_axis_angle(axis, next() * 6.0));
            let origin = DVec3::new(
                (next() - 0.5) * 1.6,
                (next() - 0.5) * 1.6,
                next() * 1.4 - 0.1,
            );
            let size = [0.002, 0.02, 0.2][case % 3];
            let dtheta = [0.02, 0.1, 0.4][(case / 3) % 3];
            let (x0, y0, t0) = (next() * 0.05, next() * 0.05, next() * 6.0);
            let patch = GraspPatch {
                pose_base_grasp: DAffine3::from_mat3_translation(rot, origin),
                x: [x0, x0 + size],
                y: [y0, y0 + size],
                theta: [t0, t0 + dtheta],
            };
            let answer = robot.reach_patch(&patch, &tool);
            assert_eq!(answer.sure & answer.never, 0);
            total += 8;
            decided += (answer.sure | answer.never).count_ones();
            for _ in 0..24 {
                let (x, y) = (x0 + next() * size, y0 + next() * size);
                let theta = t0 + next() * dtheta;
                let (s, c) = theta.sin_cos();
                let g = DAffine3::from_cols(
                    DVec3::Z,
                    DVec3::new(-s, c, 0.0),
                    DVec3::new(-c, -s, 0.0),
                    DVec3::new(x, y, 0.0),
                );
                let pose = patch.pose_base_grasp * g * tool.inverse();
                let mask = robot
                    .ik(&pose)
                    .iter()
                    .fold(0u8, |m, s| m | (1 << s.branch.index()));
                assert_eq!(
                    mask & answer.never,
                    0,
                    "case {case}: never {:08b} but IK {mask:08b}",
                    answer.never
                );
                assert_eq!(
                    answer.sure & !mask,
                    0,
                    "case {case}: sure {:08b} but IK {mask:08b}",
                    answer.sure
                );
            }
        }
        eprintln!("decided {decided} of {total} (patch, branch)");
        assert!(decided * 2 > total);
    }
}
