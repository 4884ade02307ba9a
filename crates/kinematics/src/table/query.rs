//! Table queries: a stored entry, and a grasp-plane patch's answer from the entries
//! covering it (joint 1 on the patch itself).

use glam::{DAffine3, DQuat, DVec3};

use super::{Table, unpack};
use crate::interval::Tri;
use crate::reach::{BranchReach, GraspPlaneReach};

impl Table {
    /// The stored answer (joints 2–6) of cell `(ir, iz)`, normal `k` and θ bin `j` (`UNKNOWN`
    /// for indices outside the table).
    pub fn entry(&self, ir: usize, iz: usize, k: usize, j: usize) -> BranchReach {
        let [nr, nz] = self.dims;
        let k_count = self.index.normals().len();
        if ir >= nr || iz >= nz || k >= k_count {
            return BranchReach::UNKNOWN;
        }
        let e = (iz * nr + ir) * k_count + k;
        let (Some(&lo), Some(&hi)) = (self.starts.get(e), self.starts.get(e + 1)) else {
            return BranchReach::UNKNOWN;
        };
        let mut at = 0usize;
        for &v in self.runs.get(lo as usize..hi as usize).unwrap_or(&[]) {
            let (a, len) = unpack(v);
            at += len as usize;
            if j < at {
                return a;
            }
        }
        BranchReach::UNKNOWN
    }

    /// The conjunction of bins `j0 ..= j1` (indices modulo the bin count; `j1 − j0` below it)
    /// of one (cell, normal).
    fn bins_answer(&self, e: usize, j0: i64, j1: i64) -> BranchReach {
        let bins = i64::from(self.header.settings.theta_bins);
        let (Some(&lo), Some(&hi)) = (self.starts.get(e), self.starts.get(e + 1)) else {
            return BranchReach::UNKNOWN;
        };
        let runs = self.runs.get(lo as usize..hi as usize).unwrap_or(&[]);
        let mut acc = BranchReach {
            sure: 0xff,
            never: 0xff,
        };
        // The wanted bins as at most two plain ranges within 0..bins.
        let a = j0.rem_euclid(bins);
        let b = a + (j1 - j0);
        let mut ranges = [(a, b.min(bins - 1)), (0, b - bins)];
        if b < bins {
            ranges[1] = (1, 0);
        }
        let mut start = 0i64;
        for &v in runs {
            let (ans, len) = unpack(v);
            let end = start + i64::from(len) - 1;
            if ranges
                .iter()
                .any(|&(lo, hi)| lo <= hi && start <= hi && end >= lo)
            {
                acc = acc.union(ans);
            }
            start = end + 1;
        }
        if start < bins {
            return BranchReach::UNKNOWN;
        }
        acc
    }

    /// Every branch's answer over a grasp-plane patch `[x0, x1] × [y0, y1] × [θ0, θ1]` of the
    /// grasp frame of `plane` (see the type's docs for the proof): joints 2–6 from the entries
    /// covering it, joint 1 on the patch itself. [`BranchReach::UNKNOWN`] where the table
    /// cannot cover the patch.
    pub fn reach(
        &self,
        plane: &GraspPlaneReach<'_>,
        x: [f64; 2],
        y: [f64; 2],
        theta: [f64; 2],
    ) -> BranchReach {
        self.reach_open(plane, x, y, theta, 0xff)
    }

    /// [`reach`](Self::reach) for the branches in `open`: joint 1 is checked only when the
    /// entries prove some of them reachable (a `never` needs no joint 1), so a useless lookup
    /// costs little.
    pub fn reach_open(
        &self,
        plane: &GraspPlaneReach<'_>,
        x: [f64; 2],
        y: [f64; 2],
        theta: [f64; 2],
        open: u8,
    ) -> BranchReach {
        let joints_2_6 = self.lookup(plane.pose_base_grasp(), x, y, theta);
        if joints_2_6.sure & open == 0 {
            return BranchReach {
                sure: 0,
                never: joints_2_6.never,
            };
        }
        with_joint1(joints_2_6, plane.joint1(x, y, theta))
    }

    /// Joints 2–6 of a patch from the entries (joint 1 free).
    fn lookup(
        &self,
        pose_base_grasp: &DAffine3,
        x: [f64; 2],
        y: [f64; 2],
        theta: [f64; 2],
    ) -> BranchReach {
        let unknown = BranchReach::UNKNOWN;
        let corners = [(x[0], y[0]), (x[1], y[0]), (x[1], y[1]), (x[0], y[1])]
            .map(|(a, b)| pose_base_grasp.transform_point3(DVec3::new(a, b, 0.0)));
        if !corners.iter().all(|c| c.is_finite()) {
            return unknown;
        }
        let (mut z0, mut z1, mut r1) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
        for c in &corners {
            z0 = z0.min(c.z);
            z1 = z1.max(c.z);
            r1 = r1.max(c.x.hypot(c.y));
        }
        let r0 = distance_to_quad(&corners);
        if r0 < 1e-6 {
            return unknown;
        }
        // Azimuths: the quadrilateral (convex, not around the axis) has its extreme azimuths
        // at corners; measured from the centre's.
        let centre = 0.25 * (corners[0] + corners[1] + corners[2] + corners[3]);
        let phi_c0 = centre.y.atan2(centre.x);
        let (mut d0, mut d1) = (f64::INFINITY, f64::NEG_INFINITY);
        for c in &corners {
            let d = wrap_pi(c.y.atan2(c.x) - phi_c0);
            d0 = d0.min(d);
            d1 = d1.max(d);
        }
        let phi_c = phi_c0 + 0.5 * (d0 + d1);
        let spread = 0.5 * (d1 - d0) + 1e-12;
        let turn = DQuat::from_rotation_z(-phi_c);
        let m = pose_base_grasp.matrix3;
        let n = (turn * m.z_axis).normalize();
        let u = (turn * m.x_axis).normalize();
        let k = self.index.nearest(n);
        let (Some(&n_k), Some(&r_k)) = (self.index.normals().get(k), self.reference_axes.get(k))
        else {
            return unknown;
        };
        let alpha = n_k.cross(n).length().atan2(n_k.dot(n));
        if alpha + spread > self.header.normal_radius - 1e-9 {
            return unknown;
        }
        // Carry r(n_k) into the queried plane by the shortest rotation n_k → n: grasp θ =
        // table θ + offset.
        let r_t = DQuat::from_rotation_arc(n_k, n) * r_k;
        let offset = n.dot(u.cross(r_t)).atan2(u.dot(r_t));
        let (t0, t1) = (theta[0].min(theta[1]), theta[0].max(theta[1]));
        if !(t0.is_finite() && t1.is_finite()) || t1 - t0 >= std::f64::consts::TAU {
            return unknown;
        }
        let j0 = ((t0 - offset - 1e-9) / self.bin).floor() as i64;
        let j1 = ((t1 - offset + 1e-9) / self.bin).floor() as i64;
        let h = self.header.settings.cell;
        let zr = self.header.region.z_min;
        let cell_of = |v: f64| ((v / h).floor()) as i64;
        let (ir0, ir1) = (cell_of(r0 - 1e-9), cell_of(r1 + 1e-9));
        let (iz0, iz1) = (cell_of(z0 - zr - 1e-9), cell_of(z1 - zr + 1e-9));
        let [nr, nz] = self.dims.map(|d| d as i64);
        if ir0 < 0 || iz0 < 0 || ir1 >= nr || iz1 >= nz {
            return unknown;
        }
        let k_count = self.index.normals().len();
        let mut acc = BranchReach {
            sure: 0xff,
            never: 0xff,
        };
        for iz in iz0..=iz1 {
            for ir in ir0..=ir1 {
                let e = ((iz * nr + ir) as usize) * k_count + k;
                acc = acc.union(self.bins_answer(e, j0, j1));
                if acc.sure == 0 && acc.never == 0 {
                    return acc;
                }
            }
        }
        acc
    }
}

/// Joints 2–6 answers combined with joint 1's per shoulder (front = arm branches 0, 1 =
/// branches 0..4; back = branches 4..8).
fn with_joint1(mut a: BranchReach, j1: [Tri; 2]) -> BranchReach {
    for (sh, t) in j1.into_iter().enumerate() {
        let bits = 0x0fu8 << (4 * sh);
        match t {
            Tri::Sure => {}
            Tri::Never => {
                a.sure &= !bits;
                a.never |= bits;
            }
            Tri::Unsure => a.sure &= !bits,
        }
    }
    a
}

/// Distance from the z axis to the convex quadrilateral `corners` (projected onto the xy
/// plane): 0 when the projection holds the axis.
fn distance_to_quad(corners: &[DVec3; 4]) -> f64 {
    let p: Vec<glam::DVec2> = corners.iter().map(|c| c.truncate()).collect();
    let mut inside_pos = true;
    let mut inside_neg = true;
    let mut best = f64::INFINITY;
    for i in 0..4 {
        let (a, b) = (p[i], p[(i + 1) % 4]);
        let cross = a.perp_dot(b);
        inside_pos &= cross >= 0.0;
        inside_neg &= cross <= 0.0;
        let ab = b - a;
        let t = if ab.length_squared() > 0.0 {
            (-a.dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
        } else {
            0.0
        };
        best = best.min((a + t * ab).length());
    }
    if inside_pos || inside_neg { 0.0 } else { best }
}

/// Wraps to (−π, π].
fn wrap_pi(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let w = a - TAU * ((a + PI) / TAU).floor();
    if w <= -PI { w + TAU } else { w }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn quad_distance_and_azimuth_wrap() {
        let sq =
            [(1.0, -0.5), (2.0, -0.5), (2.0, 0.5), (1.0, 0.5)].map(|(x, y)| DVec3::new(x, y, 0.3));
        assert!((distance_to_quad(&sq) - 1.0).abs() < 1e-12);
        let around = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
            .map(|(x, y)| DVec3::new(x, y, 0.0));
        assert_eq!(distance_to_quad(&around), 0.0);
        assert!((wrap_pi(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn joint1_is_combined_per_shoulder() {
        let a = BranchReach {
            sure: 0b1010_0101,
            never: 0b0101_0000,
        };
        let b = with_joint1(a, [Tri::Unsure, Tri::Never]);
        assert_eq!(b.sure, 0);
        assert_eq!(b.never, 0xf0);
        let c = with_joint1(a, [Tri::Sure, Tri::Sure]);
        assert_eq!(c, a);
    }
}
