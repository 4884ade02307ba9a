//! Why a flange pose has no IK solution within the joint limits, from the closed form
//! without limits: out of the arm's reach (with the distance and the reach), inside the
//! shoulder offset, or a joint limit (which joint, its value and limits, in the branch that
//! comes closest).

use glam::DAffine3;

use crate::robot::{Branch, Robot};

/// The binding constraint of one flange pose (see [`Robot::explain`]).
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum IkCause {
    /// Some branch has a solution within the joint limits.
    Reachable {
        /// The branches that reach it (bit = [`Branch::index`]).
        branches: u8,
        /// `|sin|` of the wrist joint of the solution farthest from the wrist singularity (0 at
        /// the singularity: joint 5 of an OPW or UR arm, where joints 4 and 6 turn about one
        /// axis; joint 6 of a Panda, where joints 5 and 7 do).
        wrist_sine: f64,
        /// The joint (0-based) of the reaching solutions nearest its limit, and how near
        /// (radians), in the solution that keeps the largest such margin.
        nearest_limit: (usize, f64),
    },
    /// The wrist centre lies nearer to the joint-1 axis than the shoulder's lateral offset.
    InsideShoulderOffset {
        /// Distance of the wrist centre from the joint-1 axis, metres.
        radius: f64,
        /// The shoulder offset |b|, metres.
        offset: f64,
    },
    /// The wrist centre is farther from (or nearer to) the shoulder than the arm reaches.
    OutOfReach {
        /// Distance of the wrist centre from the shoulder in the arm plane (the nearer of the
        /// two shoulder sides), metres.
        distance: f64,
        /// The arm's reach from the shoulder, `[|c2 − κ|, c2 + κ]`, metres.
        reach: [f64; 2],
    },
    /// The arm's closed form has no solution at all, even without joint limits (for a UR arm:
    /// the wrist point out of the arm's reach or inside the offset d4 of joint 1; for a Panda,
    /// with joint 7 at its held value).
    NoSolution {
        /// The arm's family.
        family: crate::robot::ArmFamily,
    },
    /// The arm reaches the pose, but every solution has a joint outside its limits.
    JointLimit {
        /// The branch whose solution comes closest (smallest total excess).
        branch: Branch,
        /// The joint (0-based) furthest outside its limits in that solution.
        joint: usize,
        /// Its value (shifted by whole turns nearest the range), radians.
        value: f64,
        /// Its limits, radians.
        limits: [f64; 2],
        /// The arm's family (names the branch).
        family: crate::robot::ArmFamily,
    },
}

impl std::fmt::Display for IkCause {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            IkCause::Reachable {
                branches,
                wrist_sine,
                nearest_limit,
            } => write!(
                f,
                "reachable in {} branch(es) (|sin| of the wrist joint up to {wrist_sine:.3}; joint {} within {:.3} rad of its limit)",
                branches.count_ones(),
                nearest_limit.0 + 1,
                nearest_limit.1
            ),
            IkCause::InsideShoulderOffset { radius, offset } => write!(
                f,
                "out of reach: the wrist centre is {radius:.3} m from the joint-1 axis, inside the shoulder offset of {offset:.3} m"
            ),
            IkCause::OutOfReach { distance, reach } => write!(
                f,
                "out of reach: the wrist centre is {distance:.3} m from the shoulder, the arm reaches {:.3}–{:.3} m",
                reach[0], reach[1]
            ),
            IkCause::NoSolution { family } => write!(
                f,
                "out of reach: the {family} closed form has no solution even without joint limits"
            ),
            IkCause::JointLimit {
                branch,
                joint,
                value,
                limits,
                family,
            } => write!(
                f,
                "joint limit: joint {} would be at {value:.3} rad, outside [{:.3}, {:.3}] (branch {}, the closest)",
                joint + 1,
                limits[0],
                limits[1],
                family.branch_name(*branch)
            ),
        }
    }
}

impl Robot {
    /// The binding constraint of the flange pose base ← flange: reachable (with the margin
    /// to the nearest joint limit and to the wrist singularity), or why not. Uses the same
    /// closed form as [`Robot::ik`], without the joint limits.
    pub fn explain(&self, pose_base_flange: &DAffine3) -> IkCause {
        let limits = self.chain().joint_limits();
        // Every solution without the limits: (branch, URDF joint values, |sin| of joint 5).
        let mut solutions: Vec<(Branch, [f64; 6], f64)> = Vec::with_capacity(8);
        let reach = match self.opw_model() {
            Some(model) => {
                let o = &model.ik;
                let p = &o.p;
                let r = pose_base_flange.matrix3;
                let c = o.wrist_centre(pose_base_flange.translation, r.z_axis);
                let rxy = c.x.hypot(c.y);
                if rxy * rxy < p.b * p.b {
                    return IkCause::InsideShoulderOffset {
                        radius: rxy,
                        offset: p.b.abs(),
                    };
                }
                let arms = o.position(c, None);
                let reach = [(p.c2 - o.kappa).abs(), p.c2 + o.kappa];
                if arms.iter().all(Option::is_none) {
                    let radial = (rxy * rxy - p.b * p.b).max(0.0).sqrt();
                    let dz = c.z - p.c1;
                    let front = (radial - p.a1).hypot(dz);
                    let back = (radial + p.a1).hypot(dz);
                    return IkCause::OutOfReach {
                        distance: front.min(back),
                        reach,
                    };
                }
                for (a, t) in arms.iter().enumerate() {
                    let Some(t) = t else { continue };
                    for w in o.wrist(*t, &r, None) {
                        let raw = [t[0], t[1], t[2], w[0], w[1], w[2]];
                        let q: [f64; 6] = std::array::from_fn(|i| o.joint(i, raw[i]));
                        let flip = crate::opw::wrap_pi(q[4]) < 0.0;
                        let branch = Branch::from_arm(
                            crate::robot::ArmBranch::ALL[a & 3],
                            if flip {
                                crate::robot::Wrist::Flip
                            } else {
                                crate::robot::Wrist::NoFlip
                            },
                        );
                        solutions.push((branch, q, raw[4].sin().abs()));
                    }
                }
                Some(reach)
            }
            None => {
                if let Some(ur) = self.ur_arm() {
                    for s in ur.ik(pose_base_flange) {
                        let sine = ur.frame_map().dh_angles(&s.q)[4].sin().abs();
                        if let Some(branch) = Branch::from_index(s.branch.index()) {
                            solutions.push((branch, s.q, sine));
                        }
                    }
                }
                if let Some((arm, q7)) = self.panda_arm() {
                    let unlimited = crate::panda::PandaLimits::UNLIMITED;
                    for s in arm.ik_sampled(pose_base_flange, &[q7], &unlimited) {
                        // The Panda's wrist singularity: axes 5 and 7 aligned (DH θ6 = 0, π).
                        let sine = arm.frame_map().dh_angles(&s.q)[5].sin().abs();
                        let q = [s.q[0], s.q[1], s.q[2], s.q[3], s.q[4], s.q[5]];
                        if let Some(branch) = Branch::from_index(s.branch.index()) {
                            solutions.push((branch, q, sine));
                        }
                    }
                }
                if solutions.is_empty() {
                    return IkCause::NoSolution {
                        family: self.family(),
                    };
                }
                None
            }
        };
        limit_cause(&solutions, limits, reach, self.family())
    }
}

/// The cause from every closed-form solution without the limits: reachable when one is within
/// them, else the joint limit of the solution that comes closest.
fn limit_cause(
    solutions: &[(Branch, [f64; 6], f64)],
    limits: &crate::chain::JointLimits,
    reach: Option<[f64; 2]>,
    family: crate::robot::ArmFamily,
) -> IkCause {
    use std::f64::consts::TAU;
    // Per solution: each joint's value nearest its range and its excess beyond it.
    let mut best_fail: Option<(f64, Branch, usize, f64)> = None;
    let mut reach_bits = 0u8;
    let mut sine = 0.0f64;
    let mut margin_best: Option<(usize, f64)> = None;
    for &(branch, q, wrist_sine) in solutions {
        let mut total = 0.0;
        let mut worst = (0usize, 0.0f64, 0.0f64);
        let mut margin = (0usize, f64::INFINITY);
        for (i, &qi) in q.iter().enumerate() {
            let (lo, hi) = (limits.lower[i], limits.upper[i]);
            if hi - lo >= TAU {
                continue;
            }
            // The representative nearest the middle of the range.
            let mid = 0.5 * (lo + hi);
            let v = qi + ((mid - qi) / TAU).round() * TAU;
            let excess = (lo - v).max(v - hi).max(0.0);
            total += excess;
            if excess > worst.2 {
                worst = (i, v, excess);
            }
            let m = (v - lo).min(hi - v);
            if m < margin.1 {
                margin = (i, m);
            }
        }
        if total == 0.0 {
            reach_bits |= 1 << branch.index();
            sine = sine.max(wrist_sine);
            if margin_best.is_none_or(|(_, m)| margin.1 > m) {
                margin_best = Some(margin);
            }
        } else if best_fail.is_none_or(|(t, ..)| total < t) {
            best_fail = Some((total, branch, worst.0, worst.1));
        }
    }
    if reach_bits != 0 {
        return IkCause::Reachable {
            branches: reach_bits,
            wrist_sine: sine,
            nearest_limit: margin_best.unwrap_or((0, f64::INFINITY)),
        };
    }
    match (best_fail, reach) {
        (Some((_, branch, joint, value)), _) => IkCause::JointLimit {
            branch,
            joint,
            value,
            limits: [limits.lower[joint], limits.upper[joint]],
            family,
        },
        (None, Some(reach)) => IkCause::OutOfReach {
            distance: f64::NAN,
            reach,
        },
        (None, None) => IkCause::NoSolution { family },
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use glam::DVec3;

    fn puma() -> Robot {
        Robot::from_urdf_file(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/robots/puma560.urdf"
        ))
        .unwrap()
    }

    #[test]
    fn causes_agree_with_the_ik() {
        let robot = puma();
        let mut state = 17u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut seen = [0usize; 4];
        for _ in 0..3000 {
            let q: [f64; 6] = std::array::from_fn(|_| (next() - 0.5) * 7.0);
            let scale = 0.6 + next() * 1.2;
            let mut pose = robot.fk(&q);
            pose.translation *= scale;
            let ik = robot.ik(&pose);
            let cause = robot.explain(&pose);
            match cause {
                IkCause::Reachable { branches, .. } => {
                    let mask = ik.iter().fold(0u8, |m, s| m | (1 << s.branch.index()));
                    assert_eq!(branches, mask, "{pose:?}");
                    seen[0] += 1;
                }
                IkCause::JointLimit { .. } => {
                    assert!(ik.is_empty());
                    seen[1] += 1;
                }
                IkCause::OutOfReach { distance, reach } => {
                    assert!(ik.is_empty());
                    assert!(distance > reach[1] || distance < reach[0], "{cause}");
                    seen[2] += 1;
                }
                IkCause::InsideShoulderOffset { .. } => {
                    assert!(ik.is_empty());
                    seen[3] += 1;
                }
                IkCause::NoSolution { .. } => panic!("an OPW arm says why: {cause}"),
            }
        }
        assert!(seen[0] > 0 && seen[1] > 0 && seen[2] > 0, "{seen:?}");
        let far = DAffine3::from_translation(DVec3::new(3.0, 0.0, 0.5));
        let msg = robot.explain(&far).to_string();
        assert!(
            msg.contains("out of reach") && msg.contains("m from the shoulder"),
            "{msg}"
        );
    }
}
