//! A lean closed-form OPW solver used to build the orientation-range tables quickly: the same
//! equations as rs-opw-kinematics (Brandstötter et al. 2014) without its singularity search and
//! forward-kinematics cross-check. Results are checked against [`crate::Robot::ik`] in tests.

use glam::{DAffine3, DVec3};

use crate::chain::JointLimits;
use crate::robot::OpwParameters;

/// Precomputed OPW constants.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FastOpw {
    p: OpwParameters,
    psi3: f64,
    kappa: f64,
    kappa2: f64,
    signs: [f64; 6],
}

impl FastOpw {
    pub(crate) fn new(p: OpwParameters) -> Self {
        let kappa2 = p.a2 * p.a2 + p.c3 * p.c3;
        Self {
            p,
            psi3: p.a2.atan2(p.c3),
            kappa: kappa2.sqrt(),
            kappa2,
            signs: p.sign_corrections.map(f64::from),
        }
    }

    /// The four arm (joints 1–3) solutions placing the wrist centre at `c` (base frame), in
    /// OPW model angles, with their branch index (wrist bit clear); `None` where unreachable.
    pub(crate) fn arm_solutions(&self, c: DVec3) -> [Option<([f64; 3], u8)>; 4] {
        let p = &self.p;
        let mut out = [None; 4];
        let radial2 = c.x * c.x + c.y * c.y - p.b * p.b;
        if radial2.is_nan() || radial2 < 0.0 {
            return out;
        }
        let radial = radial2.sqrt();
        let nx1 = radial - p.a1;
        let tmp1 = c.y.atan2(c.x);
        let tmp2 = p.b.atan2(radial);
        let tmp3 = c.z - p.c1;
        let s1_2 = nx1 * nx1 + tmp3 * tmp3;
        let tmp4 = radial + p.a1;
        let s2_2 = tmp4 * tmp4 + tmp3 * tmp3;
        let c2_2 = p.c2 * p.c2;
        let tmp9 = 2.0 * p.c2 * self.kappa;
        let a13 = (s1_2 + c2_2 - self.kappa2) / (2.0 * s1_2.sqrt() * p.c2);
        let a11 = (s1_2 - c2_2 - self.kappa2) / tmp9;
        if (-1.0..=1.0).contains(&a13) && (-1.0..=1.0).contains(&a11) {
            let (tmp13, tmp14, tmp11) = (a13.acos(), nx1.atan2(tmp3), a11.acos());
            let q1 = tmp1 - tmp2;
            out[0] = Some(([q1, -tmp13 + tmp14, tmp11 - self.psi3], 0));
            out[1] = Some(([q1, tmp13 + tmp14, -tmp11 - self.psi3], 2));
        }
        let a15 = (s2_2 + c2_2 - self.kappa2) / (2.0 * s2_2.sqrt() * p.c2);
        let a12 = (s2_2 - c2_2 - self.kappa2) / tmp9;
        if (-1.0..=1.0).contains(&a15) && (-1.0..=1.0).contains(&a12) {
            let (tmp15, tmp16, tmp12) = (a15.acos(), tmp4.atan2(tmp3), a12.acos());
            let q1 = tmp1 + tmp2 - std::f64::consts::PI;
            out[2] = Some(([q1, -tmp15 - tmp16, tmp12 - self.psi3], 6));
            out[3] = Some(([q1, tmp15 - tmp16, -tmp12 - self.psi3], 4));
        }
        out
    }

    /// Bit mask of the branches (bit = [`crate::Branch`] index) with a solution for base ←
    /// flange within `limits`. Arm solutions outside the limits of joints 1–3 are dropped
    /// before the wrist is solved. Branch labels come from the closed form's own structure
    /// (front pair θ1_i: up = +acos, down = −acos; back pair θ1_ii: the reverse; wrist flip =
    /// joint 5 < 0), which agrees with [`crate::Robot::branch_of`] away from singular poses.
    pub(crate) fn feasible_mask(&self, pose: &DAffine3, limits: &JointLimits) -> u8 {
        use std::f64::consts::PI;
        let p = &self.p;
        let x = pose.matrix3.x_axis;
        let y = pose.matrix3.y_axis;
        let z = pose.matrix3.z_axis;
        let c: DVec3 = pose.translation - p.c4 * z;
        let radial2 = c.x * c.x + c.y * c.y - p.b * p.b;
        if radial2.is_nan() || radial2 < 0.0 {
            return 0;
        }
        let radial = radial2.sqrt();
        let nx1 = radial - p.a1;
        let tmp3 = c.z - p.c1;
        let s1_2 = nx1 * nx1 + tmp3 * tmp3;
        let tmp4 = radial + p.a1;
        let s2_2 = tmp4 * tmp4 + tmp3 * tmp3;
        let c2_2 = p.c2 * p.c2;
        let tmp9 = 2.0 * p.c2 * self.kappa;
        // Reachability of each shoulder pair before any trigonometry.
        let a13 = (s1_2 + c2_2 - self.kappa2) / (2.0 * s1_2.sqrt() * p.c2);
        let a11 = (s1_2 - c2_2 - self.kappa2) / tmp9;
        let front = (-1.0..=1.0).contains(&a13) && (-1.0..=1.0).contains(&a11);
        let a15 = (s2_2 + c2_2 - self.kappa2) / (2.0 * s2_2.sqrt() * p.c2);
        let a12 = (s2_2 - c2_2 - self.kappa2) / tmp9;
        let back = (-1.0..=1.0).contains(&a15) && (-1.0..=1.0).contains(&a12);
        if !front && !back {
            return 0;
        }
        let tmp1 = c.y.atan2(c.x);
        let tmp2 = p.b.atan2(radial);
        let to_joint = |i: usize, theta: f64| (theta + p.offsets[i]) * self.signs[i];
        // (q1, q2, q3, branch index with wrist bit clear)
        let mut arms: [(f64, f64, f64, u8); 4] = [(f64::NAN, 0.0, 0.0, 0); 4];
        let theta1_i = tmp1 - tmp2;
        if front && admits(limits, 0, to_joint(0, theta1_i)) {
            let tmp13 = a13.acos();
            let tmp14 = nx1.atan2(tmp3);
            let tmp11 = a11.acos();
            arms[0] = (theta1_i, -tmp13 + tmp14, tmp11 - self.psi3, 0);
            arms[1] = (theta1_i, tmp13 + tmp14, -tmp11 - self.psi3, 2);
        }
        let theta1_ii = tmp1 + tmp2 - PI;
        if back && admits(limits, 0, to_joint(0, theta1_ii)) {
            let tmp15 = a15.acos();
            let tmp16 = tmp4.atan2(tmp3);
            let tmp12 = a12.acos();
            arms[2] = (theta1_ii, -tmp15 - tmp16, tmp12 - self.psi3, 6);
            arms[3] = (theta1_ii, tmp15 - tmp16, -tmp12 - self.psi3, 4);
        }
        let j6_free = limits.upper[5] - limits.lower[5] >= std::f64::consts::TAU;
        let mut mask = 0u8;
        for &(q1, q2, q3, branch) in &arms {
            if q1.is_nan()
                || !admits(limits, 1, to_joint(1, q2))
                || !admits(limits, 2, to_joint(2, q3))
            {
                continue;
            }
            let (s1, c1) = q1.sin_cos();
            let (s23, c23) = (q2 + q3).sin_cos();
            let m = z.x * s23 * c1 + z.y * s23 * s1 + z.z * c23;
            let q4_y = z.y * c1 - z.x * s1;
            let q4_x = z.x * c23 * c1 + z.y * c23 * s1 - z.z * s23;
            let q4 = q4_y.atan2(q4_x);
            let q5 = q4_x.hypot(q4_y).atan2(m);
            // Joint 6 only matters when its range is narrower than a full turn.
            let q6 = if j6_free {
                0.0
            } else {
                let q6_y = y.x * s23 * c1 + y.y * s23 * s1 + y.z * c23;
                let q6_x = -x.x * s23 * c1 - x.y * s23 * s1 - x.z * c23;
                q6_y.atan2(q6_x)
            };
            for (t4, t5, t6) in [(q4, q5, q6), (q4 + PI, -q5, q6 - PI)] {
                let j5 = to_joint(4, t5);
                if admits(limits, 3, to_joint(3, t4))
                    && admits(limits, 4, j5)
                    && (j6_free || admits(limits, 5, to_joint(5, t6)))
                {
                    let flip = u8::from(wrap_pi_fast(j5) < 0.0);
                    mask |= 1 << (branch | flip);
                }
            }
        }
        mask
    }
}

/// [`JointLimits::admits`] with `floor` instead of `rem_euclid` (the table build's hot path).
#[inline]
fn admits(limits: &JointLimits, i: usize, q: f64) -> bool {
    use std::f64::consts::TAU;
    let (lo, hi) = (limits.lower[i], limits.upper[i]);
    if hi - lo >= TAU {
        return q.is_finite();
    }
    let d = q - lo;
    let r = d - TAU * (d / TAU).floor();
    r <= hi - lo
}

/// Wraps to (−π, π] with `floor` (agrees with `robot::wrap_pi` up to rounding).
#[inline]
fn wrap_pi_fast(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let w = a - TAU * ((a + PI) / TAU).floor();
    if w <= -PI { w + TAU } else { w }
}
