//! Three-valued reach of grasp-plane patches for a Franka Panda with joint 7 held: the closed
//! form of [`PandaArm`] (`panda.rs`, `solve_dh`) evaluated step by step in outward-rounded
//! interval arithmetic over a patch of gripper poses, plain and in the mean-value form, as
//! `reach.rs` does for an OPW arm and `ur_reach.rs` for a UR.
//!
//! **The proof.** With joint 7 held, frame 6 is rigidly attached to the gripper: its origin
//! `w` (the wrist point) and its rotation `R06` are affine in the reference point and harmonic
//! in θ ([`PlaneMap`] with DH frame 6 as the "flange" and no offset). Every quantity of the
//! closed form is enclosed over the patch: the shoulder–wrist distance and the elbow
//! triangle's slacks, θ4 and the elbow vector per elbow, the wrist's `h² = ρ² − e_y²`, θ5 and
//! θ6 per (elbow, wrist), the lean of axis 3, θ1, θ2 and θ3 per branch. A branch is **sure**
//! when for every pose the exact code takes the same path, keeps its solution and finds it
//! within the joint limits: both triangle slacks, `h²` and the lean are positive by margins
//! (clear of the degenerate cases the exact code handles specially), the sign of the elbow
//! vector's x is fixed, and every joint enclosure lies within its limits. It is **never**
//! when a slack or `h²` is negative beyond the exact code's tolerance everywhere, or a joint
//! enclosure is outside its limits everywhere. Otherwise unsure (the caller's exact IK
//! decides).

use glam::DAffine3;

use crate::chain::JointLimits;
use crate::interval::{Dual, Interval, Scalar, Tri, strictly_negative};
use crate::joint_lines::rot_x_quarter;
use crate::panda::{PandaArm, PandaBranch, PandaElbow, PandaShoulder, PandaWrist};
use crate::reach::{
    BranchReach, PatchForm, PlaneMap, PoseSet, Rot, mean_value, mean_value_rows, within_wrapped,
};

/// Margin of the elbow triangle's slacks, `h²` and the lean of axis 3 above 0 for a sure
/// answer (metres, m², and sine).
const MARGIN: f64 = 1e-9;

/// The exact code's tolerance of the elbow triangle (`panda.rs`: slack ≥ −1e-9).
const TRIANGLE_TOLERANCE: f64 = 1e-9;

/// Slack of unit-vector components (the rotation enclosures' rounding).
const UNIT_SLACK: f64 = 1e-13;

/// The closed form's quantities over a pose set.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PandaEval<T> {
    /// The elbow triangle's outer and inner slacks.
    slack: [T; 2],
    /// Per elbow: θ4, `h²`, the elbow vector's x, `ρ² + e_y²` (the scale of `h²`).
    elbow: [[T; 4]; 2],
    /// Per (elbow, wrist) `2·elbow + wrist`: θ5, θ6, the lean of axis 3.
    wrist: [[T; 3]; 4],
    /// Per branch index: θ1, θ2, θ3.
    arm: [[T; 3]; 8],
    /// Per elbow: the sign of the elbow vector's x the evaluation took (the exact code's
    /// `sx`), ±1.
    sx: [f64; 2],
}

/// Which quantities of an elbow are angles (for the mean-value form's arc alignment).
const E_ANGLE: [bool; 4] = [true, false, false, false];
const W_ANGLE: [bool; 3] = [true, true, false];

/// The interval prover of one grasp frame and tool for a Panda, joint 7 at `theta7` (DH).
#[derive(Clone, Debug)]
pub(crate) struct PandaPlane<'r> {
    arm: &'r PandaArm,
    map: PlaneMap,
}

impl<'r> PandaPlane<'r> {
    /// The prover of base ← grasp (URDF base) for the tool flange ← gripper, joint 7 at `q7`
    /// (URDF value).
    pub(crate) fn new(
        arm: &'r PandaArm,
        q7: f64,
        pose_base_grasp: &DAffine3,
        pose_flange_gripper: &DAffine3,
    ) -> PandaPlane<'r> {
        let p = arm.parameters();
        let theta7 = arm.joint7_dh(q7);
        // DH 6 ← DH 7 = Rx(π/2)·Tx(a7)·Rz(θ7); DH 7 ← DH flange = Tz(d_flange).
        let pose_6_7 = DAffine3::from_mat3(rot_x_quarter(true))
            * DAffine3::from_translation(glam::DVec3::new(p.a7, 0.0, 0.0))
            * DAffine3::from_rotation_z(theta7);
        let pose_7_flange = DAffine3::from_translation(glam::DVec3::new(0.0, 0.0, p.d_flange));
        let tool = pose_6_7 * pose_7_flange * arm.pose_flange_dh().inverse() * *pose_flange_gripper;
        let grasp = arm.pose_dh_base() * *pose_base_grasp;
        PandaPlane {
            arm,
            map: PlaneMap::new(&grasp, 0.0, &tool),
        }
    }

    /// `solve_dh` of `panda.rs` over the pose set with frame 6's origin `w` (DH base) and
    /// rotation `r06` (row-major: `r[i][j]` = component `i` of axis `j`); the elbow
    /// vector's x signs `sx` as given (the mean-value form takes the plain evaluation's),
    /// else from this evaluation.
    fn quantities<T: Scalar>(
        &self,
        w: &[T; 3],
        r06: &Rot<T>,
        sx: Option<[f64; 2]>,
    ) -> PandaEval<T> {
        let p = self.arm.parameters();
        let (l24, l46, beta) = self.arm.elbow_lengths();
        let zero = T::constant(0.0);
        let sw = [-w[0], -w[1], (-w[2]).add_f(p.d1)];
        let dist2 = sw[0].sqr() + sw[1].sqr() + sw[2].sqr();
        let dist = dist2.sqrt();
        let outer = (-dist).add_f(l24 + l46);
        let inner = dist.add_f(-(l24 - l46).abs());
        let r_plus_k = outer * dist.add_f(l24 + l46).mul_f(0.5);
        let r_minus_k = inner * dist.add_f((l24 - l46).abs()).mul_f(0.5);
        let k = (-dist2).add_f(l24 * l24 + l46 * l46).mul_f(0.5);
        let root = (r_plus_k * r_minus_k).sqrt();
        let col = |j: usize| [r06[0][j], r06[1][j], r06[2][j]];
        let dot = |a: &[T; 3], b: &[T; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let (x6, y6, z6) = (col(0), col(1), col(2));
        let v1 = dot(&sw, &x6);
        let v2 = dot(&sw, &y6);
        let v3 = dot(&sw, &z6);
        let rho2 = v1.sqr() + v2.sqr();
        let phi = T::atan2(v2, v1);
        let mut out = PandaEval {
            slack: [outer, inner],
            elbow: [[zero; 4]; 2],
            wrist: [[zero; 3]; 4],
            arm: [[zero; 3]; 8],
            sx: [1.0; 2],
        };
        for (e, elbow) in [PandaElbow::Bent, PandaElbow::Reversed]
            .into_iter()
            .enumerate()
        {
            let e_sign = if e == 0 { 1.0 } else { -1.0 };
            let t4 = T::atan2(root.mul_f(e_sign), k).add_f(beta);
            let (s4, c4) = t4.sin_cos();
            // elbow_vector: (−c4·a4 − s4·d3 − a5, s4·a4 − c4·d3 − d5).
            let ex = (c4.mul_f(-p.a4) - s4.mul_f(p.d3)).add_f(-p.a5);
            let ey = (s4.mul_f(p.a4) - c4.mul_f(p.d3)).add_f(-p.d5);
            let h2 = rho2 - ey.sqr();
            let h = h2.sqrt();
            if let Some(slot) = out.elbow.get_mut(e) {
                *slot = [t4, h2, ex, rho2 + ey.sqr()];
            }
            // sx = sign(ex), −1 below 0 (an undecided sign leaves the elbow unsure).
            let sx = match sx {
                Some(given) => given.get(e).copied().unwrap_or(1.0),
                None if strictly_negative(ex.value()) == Some(true) => -1.0,
                None => 1.0,
            };
            if let Some(slot) = out.sx.get_mut(e) {
                *slot = sx;
            }
            // r34 = Rx(π/2)·Rz(θ4): rows (c4, −s4, 0), (0, 0, −1), (s4, c4, 0).
            let r34: Rot<T> = [
                [c4, -s4, zero],
                [zero, zero, T::constant(-1.0)],
                [s4, c4, zero],
            ];
            for (wi, wrist) in [PandaWrist::Positive, PandaWrist::Negative]
                .into_iter()
                .enumerate()
            {
                let w_sign = if wi == 0 { 1.0 } else { -1.0 };
                let t6 = T::atan2(ey, h.mul_f(w_sign)) - phi;
                let t5 = T::atan2(v3.mul_f(sx), h.mul_f(sx * w_sign));
                let (s5, c5) = t5.sin_cos();
                let (s6, c6) = t6.sin_cos();
                // r46 = Rx(−π/2)·Rz(θ5)·Rx(π/2)·Rz(θ6).
                let r46 = r46_of(s5, c5, s6, c6, zero);
                // r03 = r06 · r46ᵀ · r34ᵀ: columns x3 and z3 only.
                let r36t = mul_t(&r46, &r34, zero);
                let r03: Rot<T> = std::array::from_fn(|i| {
                    std::array::from_fn(|j| {
                        (r06[i][0] * r36t[0][j] + r06[i][1] * r36t[1][j] + r06[i][2] * r36t[2][j])
                            .widen(UNIT_SLACK)
                    })
                });
                let x3 = [r03[0][0], r03[1][0], r03[2][0]];
                let z3 = [r03[0][2], r03[1][2], r03[2][2]];
                let lean = (z3[0].sqr() + z3[1].sqr()).sqrt();
                let t1f = T::atan2(z3[1], z3[0]);
                let t2f = T::atan2(lean, z3[2]);
                if let Some(slot) = out.wrist.get_mut(2 * e + wi) {
                    *slot = [t5, t6, lean];
                }
                for (shoulder, t1, t2) in [
                    (PandaShoulder::Front, t1f, t2f),
                    (PandaShoulder::Back, t1f.add_f(std::f64::consts::PI), -t2f),
                ] {
                    let (s1, c1) = t1.sin_cos();
                    let (s2, c2) = t2.sin_cos();
                    // m = Rz(θ1)·Rx(−π/2)·Rz(θ2)·Rx(π/2): its x and y columns.
                    let mx = [c1 * c2, s1 * c2, -s2];
                    let my = [-s1, c1, zero];
                    let t3 = T::atan2(dot(&my, &x3), dot(&mx, &x3));
                    let b = PandaBranch::new(shoulder, elbow, wrist).index();
                    if let Some(slot) = out.arm.get_mut(usize::from(b)) {
                        *slot = [t1, t2, t3];
                    }
                }
            }
        }
        out
    }

    /// The three-valued answers from (tightened) enclosures (see the module docs).
    fn answers(&self, e: &PandaEval<Interval>) -> BranchReach {
        let mut out = BranchReach::UNKNOWN;
        let limits = self.arm.limits();
        let slack_tri = |s: Interval| {
            if s.lo() > MARGIN {
                Tri::Sure
            } else if s.hi() < -2.0 * TRIANGLE_TOLERANCE {
                Tri::Never
            } else {
                Tri::Unsure
            }
        };
        let triangle = slack_tri(e.slack[0]).and(slack_tri(e.slack[1]));
        if triangle == Tri::Never {
            out.never = 0xff;
            return out;
        }
        let lim = |i: usize, t: Interval| -> Tri {
            within_wrapped(
                self.arm.joint_interval(i, t),
                limits.lower[i],
                limits.upper[i],
            )
        };
        for (ei, elbow) in [PandaElbow::Bent, PandaElbow::Reversed]
            .into_iter()
            .enumerate()
        {
            let Some(el) = e.elbow.get(ei) else { continue };
            let (h2, scale) = (el[1], el[3]);
            // The evaluation's `sx` must be the exact code's at every pose.
            let sx = e.sx.get(ei).copied().unwrap_or(1.0);
            let sign_fixed = strictly_negative(el[2]) == Some(sx < 0.0);
            let wrist_reach = if h2.lo() > MARGIN && sign_fixed {
                Tri::Sure
            } else if h2.hi() < -2e-12 * scale.lo().max(1e-12) {
                Tri::Never
            } else {
                Tri::Unsure
            };
            let elbow_tri = triangle.and(wrist_reach).and(lim(3, el[0]));
            for (wi, wrist) in [PandaWrist::Positive, PandaWrist::Negative]
                .into_iter()
                .enumerate()
            {
                let Some(wr) = e.wrist.get(2 * ei + wi) else {
                    continue;
                };
                let regular = if wr[2].lo() > MARGIN {
                    Tri::Sure
                } else {
                    Tri::Unsure
                };
                let wrist_tri = elbow_tri.and(lim(4, wr[0])).and(lim(5, wr[1]));
                for shoulder in [PandaShoulder::Front, PandaShoulder::Back] {
                    let b = PandaBranch::new(shoulder, elbow, wrist).index();
                    let Some(arm) = e.arm.get(usize::from(b)) else {
                        continue;
                    };
                    let joints = lim(0, arm[0]).and(lim(1, arm[1])).and(lim(2, arm[2]));
                    let all = wrist_tri.and(regular).and(joints);
                    let bit = 1u8 << b;
                    if all == Tri::Sure {
                        out.sure |= bit;
                    } else if wrist_tri == Tri::Never || joints == Tri::Never {
                        out.never |= bit;
                    }
                }
            }
        }
        out
    }
}

impl PatchForm for PandaPlane<'_> {
    type Eval<T: Scalar> = PandaEval<T>;

    fn map(&self) -> &PlaneMap {
        &self.map
    }

    fn eval<T: Scalar>(
        &self,
        set: &PoseSet<T>,
        plain: Option<&PandaEval<Interval>>,
    ) -> PandaEval<T> {
        self.quantities(&set.wrist, &set.rotation, plain.map(|p| p.sx))
    }

    fn tighten<const N: usize>(
        plain: &PandaEval<Interval>,
        dual: &PandaEval<Dual<N>>,
        at_c: &PandaEval<Interval>,
        radius: &[f64; N],
    ) -> PandaEval<Interval> {
        tighten(plain, dual, at_c, radius)
    }

    /// The Panda applies its own limits (those of its model, from the chain at load).
    fn decide(&self, e: &PandaEval<Interval>, _limits: &JointLimits) -> BranchReach {
        self.answers(e)
    }
}

/// `Rx(−π/2)·Rz(θ5)·Rx(π/2)·Rz(θ6)` from the sines and cosines (row-major).
fn r46_of<T: Scalar>(s5: T, c5: T, s6: T, c6: T, zero: T) -> Rot<T> {
    // Rx(−π/2)·Rz(θ5)·Rx(π/2) = Ry(θ5): rows (c5, 0, s5), (0, 1, 0), (−s5, 0, c5); then
    // ·Rz(θ6).
    let a: Rot<T> = [
        [c5, zero, s5],
        [zero, T::constant(1.0), zero],
        [-s5, zero, c5],
    ];
    let rz: Rot<T> = [
        [c6, -s6, zero],
        [s6, c6, zero],
        [zero, zero, T::constant(1.0)],
    ];
    std::array::from_fn(|i| {
        std::array::from_fn(|j| a[i][0] * rz[0][j] + a[i][1] * rz[1][j] + a[i][2] * rz[2][j])
    })
}

/// `aᵀ·bᵀ = (b·a)ᵀ` (row-major), for `r46ᵀ·r34ᵀ`.
fn mul_t<T: Scalar>(a: &Rot<T>, b: &Rot<T>, zero: T) -> Rot<T> {
    let mut out = [[zero; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, slot) in row.iter_mut().enumerate() {
            // (aᵀ bᵀ)[i][j] = Σ_k a[k][i]·b[j][k].
            *slot = a[0][i] * b[j][0] + a[1][i] * b[j][1] + a[2][i] * b[j][2];
        }
    }
    out
}

/// Every quantity of `plain` intersected with its mean-value form.
fn tighten<const N: usize>(
    plain: &PandaEval<Interval>,
    dual: &PandaEval<Dual<N>>,
    at_c: &PandaEval<Interval>,
    radius: &[f64; N],
) -> PandaEval<Interval> {
    let mut out = *plain;
    for ((slot, d), c) in out.slack.iter_mut().zip(&dual.slack).zip(&at_c.slack) {
        *slot = mean_value(*slot, d, *c, radius, false);
    }
    mean_value_rows(&mut out.elbow, &dual.elbow, &at_c.elbow, radius, &E_ANGLE);
    mean_value_rows(&mut out.wrist, &dual.wrist, &at_c.wrist, radius, &W_ANGLE);
    mean_value_rows(&mut out.arm, &dual.arm, &at_c.arm, radius, &[true; 3]);
    out
}
