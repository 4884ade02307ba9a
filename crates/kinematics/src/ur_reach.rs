//! Three-valued reach of grasp-plane patches for a Universal Robots arm: the closed form of
//! [`UrArm`] (`ur.rs`, `solve_dh`) evaluated step by step in outward-rounded interval
//! arithmetic over a patch of gripper poses, plain and in the mean-value form, as
//! `reach.rs` does for an OPW arm.
//!
//! **The proof.** A UR arm has no wrist centre, but it has the point `p5 = p6 − d6·z6` (the
//! intersection of joints 5 and 6, in the DH model): over a patch `[x0, x1] × [y0, y1] ×
//! [θ0, θ1]` it and the flange rotation are affine in the reference point and harmonic in θ
//! ([`PlaneMap`], with the DH frame 6 as the "flange" and `d6` as the wrist offset). Every
//! quantity of the closed form is then enclosed over the patch: the shoulder discriminant
//! `|p5_xy|² − d4²`, θ1 per shoulder, the wrist's `sin θ5` and θ5, θ6 per wrist, the elbow's
//! `cos θ3`, θ2, θ3 and θ4 per branch. A branch is **sure** when, for every pose, the exact
//! code takes the same path and keeps its solution: the discriminant is positive, `|sin θ5|`
//! is clear of the wrist singularity, `cos θ3` is inside `(−1, 1)` (each by a margin that
//! keeps the solution's pose check of `ur.rs` far from failing), and every joint value,
//! moved by a multiple of 2π, lies within the joint limits. It is **never** when the
//! discriminant is negative beyond the exact code's tolerance everywhere, or `cos θ3` is
//! outside `[−1, 1]` beyond it, or a joint value is outside its limits for every multiple of
//! 2π. Otherwise unsure (the caller's exact IK decides).

use glam::DAffine3;

use crate::chain::JointLimits;
use crate::interval::{Dual, Interval, Scalar, Tri};
use crate::reach::{
    BranchReach, PatchForm, PlaneMap, PoseSet, Rot, mean_value, mean_value_rows, within_wrapped,
};
use crate::ur::{UrArm, UrBranch, UrElbow, UrShoulder, UrWrist};

/// Margin of `|sin θ5|` above 0 for a sure answer (θ6 is taken from `atan2(∓zy, ±zx)`).
const SINGULAR_S5: f64 = 1e-6;

/// Margin of `|cos θ3|` below 1 for a sure answer.
const ELBOW_MARGIN: f64 = 1e-9;

/// Relative tolerance of the exact code's shoulder discriminant (`ur.rs`: `disc ≥ −1e-12 ·
/// max(|p5_xy|², d4², 1e-12)` is accepted).
const DISC_TOLERANCE: f64 = 1e-12;

/// Tolerance of the exact code's `|cos θ3| ≤ 1 + 1e-12`.
const ELBOW_TOLERANCE: f64 = 1e-12;

/// Slack of unit-vector components (the rotation enclosures' rounding).
const UNIT_SLACK: f64 = 1e-13;

/// The closed form's quantities over a pose set.
#[derive(Clone, Copy, Debug)]
pub(crate) struct UrEval<T> {
    /// `|p5_xy|² − d4²`.
    disc: T,
    /// `|p5_xy|²`.
    radial2: T,
    /// Per wrist path `2·shoulder + wrist`: `|sin θ5|`, `cos θ3`, θ1, θ5, θ6.
    path: [[T; 5]; 4],
    /// Per branch index: θ2, θ3, θ4.
    arm: [[T; 3]; 8],
}

const P_S5: usize = 0;
const P_C3: usize = 1;
const P_T1: usize = 2;
const P_T5: usize = 3;
const P_T6: usize = 4;
/// Which quantities of a path are angles (for the mean-value form's arc alignment).
const P_ANGLE: [bool; 5] = [false, false, true, true, true];

/// The interval prover of one grasp frame and tool for a UR arm.
#[derive(Clone, Debug)]
pub(crate) struct UrPlane<'r> {
    arm: &'r UrArm,
    map: PlaneMap,
}

impl<'r> UrPlane<'r> {
    /// The prover of base ← grasp (URDF base) for the tool flange ← gripper.
    pub(crate) fn new(
        arm: &'r UrArm,
        pose_base_grasp: &DAffine3,
        pose_flange_gripper: &DAffine3,
    ) -> UrPlane<'r> {
        // In the DH model: DH base ← grasp, and DH frame 6 ← gripper as the tool.
        let grasp = arm.pose_dh_base() * *pose_base_grasp;
        let tool = arm.pose_flange_dh6().inverse() * *pose_flange_gripper;
        UrPlane {
            arm,
            map: PlaneMap::new(&grasp, arm.parameters().d6, &tool),
        }
    }

    /// `solve_dh` of `ur.rs` over the pose set with `p5` = `wrist` (DH base) and DH frame 6's
    /// rotation `r` (row-major: `r[i][j]` = component `i` of axis `j`).
    fn quantities<T: Scalar>(&self, p5: &[T; 3], r: &Rot<T>) -> UrEval<T> {
        let p = self.arm.parameters();
        let zero = T::constant(0.0);
        let radial2 = p5[0].sqr() + p5[1].sqr();
        let disc = radial2.add_f(-p.d4 * p.d4);
        let h = disc.sqrt();
        let phi = if radial2.value().lo() < 1e-20 {
            T::full_turn()
        } else {
            T::atan2(p5[1], p5[0])
        };
        let mut out = UrEval {
            disc,
            radial2,
            path: [[zero; 5]; 4],
            arm: [[zero; 3]; 8],
        };
        let col = |j: usize| [r[0][j], r[1][j], r[2][j]];
        let (x6, y6, z6) = (col(0), col(1), col(2));
        for (sh, shoulder) in [UrShoulder::Left, UrShoulder::Right]
            .into_iter()
            .enumerate()
        {
            let h_signed = if sh == 0 { -h } else { h };
            let t1 = phi + T::atan2(T::constant(p.d4), h_signed);
            let (s1, c1) = t1.sin_cos();
            // z1 = (sin θ1, −cos θ1, 0), x1 = (cos θ1, sin θ1, 0).
            let dot_z1 = |v: &[T; 3]| s1 * v[0] - c1 * v[1];
            let zx = dot_z1(&x6).widen(UNIT_SLACK);
            let zy = dot_z1(&y6).widen(UNIT_SLACK);
            let c5 = dot_z1(&z6).widen(UNIT_SLACK);
            let s5_abs = (zx.sqr() + zy.sqr()).sqrt();
            for (w, wrist) in [UrWrist::Up, UrWrist::Down].into_iter().enumerate() {
                let sigma = if w == 0 { 1.0 } else { -1.0 };
                let t5 = T::atan2(s5_abs.mul_f(sigma), c5);
                let t6 = T::atan2(zy.mul_f(-sigma), zx.mul_f(sigma));
                let (s5, c5b) = t5.sin_cos();
                let (s6, c6) = t6.sin_cos();
                // Rows 0 and 2 of r46 = Rz(θ5)·Rx(−π/2)·Rz(θ6): (c5 c6, −c5 s6, −s5) and
                // (−s6, −c6, 0); x4 and z4 = r·(those rows)ᵀ.
                let row0 = [c5b * c6, -(c5b * s6), -s5];
                let row2 = [-s6, -c6, zero];
                let x4: [T; 3] = std::array::from_fn(|i| {
                    (r[i][0] * row0[0] + r[i][1] * row0[1] + r[i][2] * row0[2]).widen(UNIT_SLACK)
                });
                let z4: [T; 3] = std::array::from_fn(|i| {
                    (r[i][0] * row2[0] + r[i][1] * row2[1]).widen(UNIT_SLACK)
                });
                let v: [T; 3] = std::array::from_fn(|i| {
                    let c = p5[i] - z4[i].mul_f(p.d5);
                    if i == 2 { c.add_f(-p.d1) } else { c }
                });
                let u = v[0] * c1 + v[1] * s1;
                let wz = v[2];
                let c3 = (u.sqr() + wz.sqr())
                    .add_f(-p.a2 * p.a2 - p.a3 * p.a3)
                    .mul_f(0.5 / (p.a2 * p.a3));
                let s3_abs = (T::constant(1.0) - c3.sqr()).sqrt();
                let t234 = T::atan2(x4[2], x4[0] * c1 + x4[1] * s1);
                let path = 2 * sh + w;
                if let Some(slot) = out.path.get_mut(path) {
                    *slot = [s5_abs, c3, t1, t5, t6];
                }
                for (e, s3) in [s3_abs, -s3_abs].into_iter().enumerate() {
                    let t3 = T::atan2(s3, c3);
                    let t2 = T::atan2(wz, u) - T::atan2(s3.mul_f(p.a3), c3.mul_f(p.a3).add_f(p.a2));
                    let t4 = t234 - t2 - t3;
                    let elbow = if (e == 0) == (shoulder == UrShoulder::Left) {
                        UrElbow::Up
                    } else {
                        UrElbow::Down
                    };
                    let b = UrBranch::new(shoulder, elbow, wrist).index();
                    if let Some(slot) = out.arm.get_mut(usize::from(b)) {
                        *slot = [t2, t3, t4];
                    }
                }
            }
        }
        out
    }

    /// The three-valued answers from (tightened) enclosures (see the module docs).
    fn answers(&self, e: &UrEval<Interval>, limits: &JointLimits) -> BranchReach {
        let mut out = BranchReach::UNKNOWN;
        let scale = e
            .radial2
            .hi()
            .max(self.arm.parameters().d4.powi(2))
            .max(1e-12);
        let shoulder = if e.disc.lo() > 0.0 {
            Tri::Sure
        } else if e.disc.hi() < -DISC_TOLERANCE * scale * 2.0 {
            Tri::Never
        } else {
            Tri::Unsure
        };
        if shoulder == Tri::Never {
            out.never = 0xff;
            return out;
        }
        let lim = |i: usize, t: Interval| -> Tri {
            let q = self.arm.joint_interval(i, t);
            within_wrapped(q, limits.lower[i], limits.upper[i])
        };
        for sh in 0..2usize {
            for w in 0..2usize {
                let Some(path) = e.path.get(2 * sh + w) else {
                    continue;
                };
                let c3 = path[P_C3];
                let elbow = if c3.lo() > -1.0 + ELBOW_MARGIN && c3.hi() < 1.0 - ELBOW_MARGIN {
                    Tri::Sure
                } else if c3.lo() > 1.0 + 2.0 * ELBOW_TOLERANCE
                    || c3.hi() < -1.0 - 2.0 * ELBOW_TOLERANCE
                {
                    Tri::Never
                } else {
                    Tri::Unsure
                };
                let regular = if path[P_S5].lo() > SINGULAR_S5 {
                    Tri::Sure
                } else {
                    Tri::Unsure
                };
                let shoulder_s = [UrShoulder::Left, UrShoulder::Right][sh];
                let wrist_s = [UrWrist::Up, UrWrist::Down][w];
                let common = shoulder
                    .and(elbow)
                    .and(lim(0, path[P_T1]))
                    .and(lim(4, path[P_T5]));
                for elbow_s in [UrElbow::Up, UrElbow::Down] {
                    let b = UrBranch::new(shoulder_s, elbow_s, wrist_s).index();
                    let Some(arm) = e.arm.get(usize::from(b)) else {
                        continue;
                    };
                    let limits_tri = lim(1, arm[0]).and(lim(2, arm[1])).and(lim(3, arm[2]));
                    // θ6 is only meaningful clear of the wrist singularity.
                    let j6 = if regular == Tri::Sure {
                        lim(5, path[P_T6])
                    } else {
                        Tri::Unsure
                    };
                    let all = common.and(regular).and(limits_tri).and(j6);
                    let bit = 1u8 << b;
                    if all == Tri::Sure {
                        out.sure |= bit;
                    } else if common == Tri::Never || limits_tri == Tri::Never {
                        out.never |= bit;
                    }
                }
            }
        }
        out
    }
}

impl PatchForm for UrPlane<'_> {
    type Eval<T: Scalar> = UrEval<T>;

    fn map(&self) -> &PlaneMap {
        &self.map
    }

    fn eval<T: Scalar>(&self, set: &PoseSet<T>, _plain: Option<&UrEval<Interval>>) -> UrEval<T> {
        self.quantities(&set.wrist, &set.rotation)
    }

    fn tighten<const N: usize>(
        plain: &UrEval<Interval>,
        dual: &UrEval<Dual<N>>,
        at_c: &UrEval<Interval>,
        radius: &[f64; N],
    ) -> UrEval<Interval> {
        tighten(plain, dual, at_c, radius)
    }

    fn decide(&self, e: &UrEval<Interval>, limits: &JointLimits) -> BranchReach {
        self.answers(e, limits)
    }
}

/// Every quantity of `plain` intersected with its mean-value form.
fn tighten<const N: usize>(
    plain: &UrEval<Interval>,
    dual: &UrEval<Dual<N>>,
    at_c: &UrEval<Interval>,
    radius: &[f64; N],
) -> UrEval<Interval> {
    let mut out = *plain;
    out.disc = mean_value(plain.disc, &dual.disc, at_c.disc, radius, false);
    mean_value_rows(&mut out.path, &dual.path, &at_c.path, radius, &P_ANGLE);
    mean_value_rows(&mut out.arm, &dual.arm, &at_c.arm, radius, &[true; 3]);
    out
}
