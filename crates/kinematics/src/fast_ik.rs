//! A lean closed-form OPW solver used to build the orientation-range tables quickly: the same
//! equations as rs-opw-kinematics (Brandstötter et al. 2014) without its singularity search and
//! forward-kinematics cross-check. Results are checked against [`crate::Robot::ik`] in tests.

use glam::{DAffine3, DVec3};

use crate::robot::OpwParameters;

/// Precomputed OPW constants.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FastOpw {
    p: OpwParameters,
    psi3: f64,
    kappa: f64,
    kappa2: f64,
}

impl FastOpw {
    pub(crate) fn new(p: OpwParameters) -> Self {
        let kappa2 = p.a2 * p.a2 + p.c3 * p.c3;
        Self {
            p,
            psi3: p.a2.atan2(p.c3),
            kappa: kappa2.sqrt(),
            kappa2,
        }
    }

    /// Up to eight solutions (URDF joint values, not yet wrapped into limits) for base ←
    /// flange; calls `f` for each.
    pub(crate) fn solve(&self, pose: &DAffine3, mut f: impl FnMut([f64; 6])) {
        let p = &self.p;
        let x = pose.matrix3.x_axis;
        let y = pose.matrix3.y_axis;
        let z = pose.matrix3.z_axis;
        let c: DVec3 = pose.translation - p.c4 * z;
        let radial2 = c.x * c.x + c.y * c.y - p.b * p.b;
        if radial2.is_nan() || radial2 < 0.0 {
            return;
        }
        let radial = radial2.sqrt();
        let nx1 = radial - p.a1;
        let tmp1 = c.y.atan2(c.x);
        let tmp2 = p.b.atan2(radial);
        let theta1_i = tmp1 - tmp2;
        let theta1_ii = tmp1 + tmp2 - std::f64::consts::PI;
        let tmp3 = c.z - p.c1;
        let s1_2 = nx1 * nx1 + tmp3 * tmp3;
        let tmp4 = radial + p.a1;
        let s2_2 = tmp4 * tmp4 + tmp3 * tmp3;
        let c2_2 = p.c2 * p.c2;
        let tmp9 = 2.0 * p.c2 * self.kappa;

        let mut arms: [(f64, f64, f64); 4] = [(f64::NAN, 0.0, 0.0); 4];
        // Front pair (θ1_i).
        let s1 = s1_2.sqrt();
        let a13 = (s1_2 + c2_2 - self.kappa2) / (2.0 * s1 * p.c2);
        let a11 = (s1_2 - c2_2 - self.kappa2) / tmp9;
        if (-1.0..=1.0).contains(&a13) && (-1.0..=1.0).contains(&a11) {
            let tmp13 = a13.acos();
            let tmp14 = nx1.atan2(tmp3);
            let tmp11 = a11.acos();
            arms[0] = (theta1_i, -tmp13 + tmp14, tmp11 - self.psi3);
            arms[1] = (theta1_i, tmp13 + tmp14, -tmp11 - self.psi3);
        }
        // Back pair (θ1_ii).
        let s2 = s2_2.sqrt();
        let a15 = (s2_2 + c2_2 - self.kappa2) / (2.0 * s2 * p.c2);
        let a12 = (s2_2 - c2_2 - self.kappa2) / tmp9;
        if (-1.0..=1.0).contains(&a15) && (-1.0..=1.0).contains(&a12) {
            let tmp15 = a15.acos();
            let tmp16 = tmp4.atan2(tmp3);
            let tmp12 = a12.acos();
            arms[2] = (theta1_ii, -tmp15 - tmp16, tmp12 - self.psi3);
            arms[3] = (theta1_ii, tmp15 - tmp16, -tmp12 - self.psi3);
        }
        for &(q1, q2, q3) in &arms {
            if q1.is_nan() {
                continue;
            }
            let (s1, c1) = q1.sin_cos();
            let (s23, c23) = (q2 + q3).sin_cos();
            let m = z.x * s23 * c1 + z.y * s23 * s1 + z.z * c23;
            let q4_y = z.y * c1 - z.x * s1;
            let q4_x = z.x * c23 * c1 + z.y * c23 * s1 - z.z * s23;
            let q6_y = y.x * s23 * c1 + y.y * s23 * s1 + y.z * c23;
            let q6_x = -x.x * s23 * c1 - x.y * s23 * s1 - x.z * c23;
            let q4 = q4_y.atan2(q4_x);
            let q5 = q4_x.hypot(q4_y).atan2(m);
            let q6 = q6_y.atan2(q6_x);
            let pi = std::f64::consts::PI;
            for theta in [
                [q1, q2, q3, q4, q5, q6],
                [q1, q2, q3, q4 + pi, -q5, q6 - pi],
            ] {
                f(std::array::from_fn(|i| {
                    (theta[i] + p.offsets[i]) * f64::from(p.sign_corrections[i])
                }));
            }
        }
    }
}
