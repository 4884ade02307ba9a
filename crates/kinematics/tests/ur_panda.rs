//! Integration tests of the analytic UR and Panda models: parameters derived from URDF-style
//! joint frames, FK/IK round trips, joint limits, singular poses and refused structures.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use glam::{DAffine3, DQuat, DVec3};
use handey_kinematics::{
    JointLimits, KinematicsError, PandaArm, PandaBranch, PandaElbow, PandaLimits, PandaParameters,
    UrArm, UrBranch, UrParameters, pose_difference,
};
use proptest::prelude::*;

/// Deterministic uniform numbers in [0, 1) (xorshift64) from a non-zero seed.
fn xorshift(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A forward-kinematics function of N joint values.
type Fk<const N: usize> = Box<dyn Fn(&[f64; N]) -> DAffine3>;

/// Frames of a URDF-like description built from DH frames, as `from_joint_frames` takes them.
struct Frames<const N: usize> {
    joint_origins: [DAffine3; N],
    axes: [DVec3; N],
    pose_last_flange: DAffine3,
    /// The URDF chain's FK, computed here independently of the crate.
    fk: Fk<N>,
}

/// Standard DH link transform Rz(θ) Tz(d) Tx(a) Rx(α).
fn dh_standard(theta: f64, d: f64, a: f64, alpha: f64) -> DAffine3 {
    DAffine3::from_rotation_z(theta)
        * DAffine3::from_translation(DVec3::new(a, 0.0, d))
        * DAffine3::from_rotation_x(alpha)
}

/// Modified DH link transform Rx(α) Tx(a) Rz(θ) Tz(d).
fn dh_modified(alpha: f64, a: f64, theta: f64, d: f64) -> DAffine3 {
    DAffine3::from_rotation_x(alpha)
        * DAffine3::from_translation(DVec3::new(a, 0.0, 0.0))
        * DAffine3::from_rotation_z(theta)
        * DAffine3::from_translation(DVec3::new(0.0, 0.0, d))
}

/// A URDF-like frame set for a chain whose joint i turns about z of `frame_before[i]` (base ←
/// the frame whose z is joint i's axis, at URDF zero): each joint frame is that frame spun by
/// `spins[i]` about the axis, slid by `slides[i]` along it and then rotated by `rotations[i]`,
/// so the URDF axis in its own frame is `rotations[i]⁻¹ · (signs[i]·z)`.
#[allow(clippy::too_many_arguments)]
fn urdf_like<const N: usize>(
    pose_urdf_base_dh: DAffine3,
    frame_before: [DAffine3; N],
    dh_flange0: DAffine3,
    signs: [f64; N],
    spins: [f64; N],
    slides: [f64; N],
    rotations: [DQuat; N],
    pose_dh_flange: DAffine3,
    dh_fk: Fk<N>,
    offsets: [f64; N],
) -> Frames<N> {
    let joint: [DAffine3; N] = std::array::from_fn(|i| {
        pose_urdf_base_dh
            * frame_before[i]
            * DAffine3::from_rotation_z(spins[i])
            * DAffine3::from_translation(DVec3::new(0.0, 0.0, slides[i]))
            * DAffine3::from_quat(rotations[i])
    });
    let joint_origins: [DAffine3; N] = std::array::from_fn(|i| {
        if i == 0 {
            joint[0]
        } else {
            joint[i - 1].inverse() * joint[i]
        }
    });
    let axes: [DVec3; N] =
        std::array::from_fn(|i| rotations[i].inverse() * DVec3::new(0.0, 0.0, signs[i]));
    let flange0 = pose_urdf_base_dh * dh_flange0 * pose_dh_flange;
    let pose_last_flange = joint[N - 1].inverse() * flange0;
    let fk = Box::new(move |q: &[f64; N]| {
        let theta: [f64; N] = std::array::from_fn(|i| signs[i] * q[i] + offsets[i]);
        pose_urdf_base_dh * dh_fk(&theta) * pose_dh_flange
    });
    Frames {
        joint_origins,
        axes,
        pose_last_flange,
        fk,
    }
}

/// The URDF chain FK of a frame set (the chain.rs recipe), to check `Frames::fk` itself.
#[allow(clippy::needless_range_loop)]
fn chain_fk<const N: usize>(f: &Frames<N>, q: &[f64; N]) -> DAffine3 {
    let mut pose = DAffine3::IDENTITY;
    for i in 0..N {
        pose = pose * f.joint_origins[i] * DAffine3::from_axis_angle(f.axes[i].normalize(), q[i]);
    }
    pose * f.pose_last_flange
}

fn ur_dh_fk(p: UrParameters) -> impl Fn(&[f64; 6]) -> DAffine3 {
    move |t: &[f64; 6]| {
        let d = [p.d1, 0.0, 0.0, p.d4, p.d5, p.d6];
        let a = [0.0, p.a2, p.a3, 0.0, 0.0, 0.0];
        let alpha = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0];
        (0..6).fold(DAffine3::IDENTITY, |acc, i| {
            acc * dh_standard(t[i], d[i], a[i], alpha[i])
        })
    }
}

/// DH base ← DH frame i (i = 0..=6) at DH angles `t`.
fn ur_dh_frames(p: UrParameters, t: &[f64; 6]) -> [DAffine3; 7] {
    let d = [p.d1, 0.0, 0.0, p.d4, p.d5, p.d6];
    let a = [0.0, p.a2, p.a3, 0.0, 0.0, 0.0];
    let alpha = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0];
    let mut out = [DAffine3::IDENTITY; 7];
    for i in 0..6 {
        out[i + 1] = out[i] * dh_standard(t[i], d[i], a[i], alpha[i]);
    }
    out
}

#[allow(clippy::too_many_arguments)]
fn ur_frames(
    p: UrParameters,
    base: DAffine3,
    signs: [f64; 6],
    offsets: [f64; 6],
    spins: [f64; 6],
    slides: [f64; 6],
    rotations: [DQuat; 6],
    pose_dh6_flange: DAffine3,
) -> Frames<6> {
    let frames = ur_dh_frames(p, &offsets);
    urdf_like(
        base,
        std::array::from_fn(|i| frames[i]),
        frames[6],
        signs,
        spins,
        slides,
        rotations,
        pose_dh6_flange,
        Box::new(ur_dh_fk(p)),
        offsets,
    )
}

/// UR frames in the ROS convention: base rotated by π about z, zero offsets, tool0 = DH 6.
fn ros_ur_frames(p: UrParameters) -> Frames<6> {
    ur_frames(
        p,
        DAffine3::from_rotation_z(PI),
        [1.0; 6],
        [0.0; 6],
        [0.0; 6],
        [0.0; 6],
        [DQuat::IDENTITY; 6],
        DAffine3::IDENTITY,
    )
}

const PANDA_ALPHA: [f64; 7] = [
    0.0, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2,
];

fn panda_a_d(p: PandaParameters) -> ([f64; 7], [f64; 7]) {
    (
        [0.0, 0.0, 0.0, p.a4, p.a5, 0.0, p.a7],
        [p.d1, 0.0, p.d3, 0.0, p.d5, 0.0, 0.0],
    )
}

/// DH base ← DH frame i (i = 0..=7) and the DH flange at DH angles `t`.
fn panda_dh_frames(p: PandaParameters, t: &[f64; 7]) -> ([DAffine3; 8], DAffine3) {
    let (a, d) = panda_a_d(p);
    let mut out = [DAffine3::IDENTITY; 8];
    for i in 0..7 {
        out[i + 1] = out[i] * dh_modified(PANDA_ALPHA[i], a[i], t[i], d[i]);
    }
    let flange = out[7] * DAffine3::from_translation(DVec3::new(0.0, 0.0, p.d_flange));
    (out, flange)
}

#[allow(clippy::too_many_arguments)]
fn panda_frames(
    p: PandaParameters,
    base: DAffine3,
    signs: [f64; 7],
    offsets: [f64; 7],
    spins: [f64; 7],
    slides: [f64; 7],
    rotations: [DQuat; 7],
    pose_dh_flange: DAffine3,
) -> Frames<7> {
    let (frames, flange) = panda_dh_frames(p, &offsets);
    urdf_like(
        base,
        // In modified DH joint i turns about z of frame i (before θi is applied).
        std::array::from_fn(|i| {
            frames[i + 1]
                * DAffine3::from_translation(DVec3::new(
                    0.0,
                    0.0,
                    -[p.d1, 0.0, p.d3, 0.0, p.d5, 0.0, 0.0][i],
                ))
                * DAffine3::from_rotation_z(-offsets[i])
        }),
        flange,
        signs,
        spins,
        slides,
        rotations,
        pose_dh_flange,
        Box::new(move |t: &[f64; 7]| panda_dh_frames(p, t).1),
        offsets,
    )
}

fn close(a: &DAffine3, b: &DAffine3, tol: f64) -> bool {
    let (dp, da) = pose_difference(a, b);
    dp <= tol && da <= tol
}

/// Joint-space distance up to 2π wraps.
fn wrapped_distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| {
            let d = (x - y).rem_euclid(TAU);
            d.min(TAU - d)
        })
        .fold(0.0, f64::max)
}

fn quat(v: [f64; 4]) -> DQuat {
    let q = DQuat::from_array(v);
    if q.length() < 1e-3 {
        DQuat::IDENTITY
    } else {
        q.normalize()
    }
}

fn rigid(rot: [f64; 4], t: [f64; 3]) -> DAffine3 {
    DAffine3::from_rotation_translation(quat(rot), DVec3::from_array(t))
}

/// A random rigid base whose origin lies on joint 1's axis line (DH z0 through the DH base
/// origin) and a tool whose origin lies on the last axis: the DH table is then recovered as
/// generated (otherwise d1 and d6 / d_flange shift along the axis, which is as valid).
fn base_on_axis(rot: [f64; 4], t: [f64; 3]) -> DAffine3 {
    let r = quat(rot);
    let z = r * DVec3::Z;
    let t = DVec3::from_array(t);
    DAffine3::from_rotation_translation(r, t - t.dot(z) * z)
}

fn tool_on_axis(rot: [f64; 4], t: [f64; 3]) -> DAffine3 {
    DAffine3::from_rotation_translation(quat(rot), DVec3::new(t[0], t[1], 0.0))
}

fn sign(b: bool) -> f64 {
    if b { -1.0 } else { 1.0 }
}

// The UR derivation: recovered parameters and maps, and their FK against the frames'.
mod ur_frames {
    use super::*;

    #[test]
    fn ros_convention_gives_the_published_table_and_a_pi_base_rotation() {
        for p in [UrParameters::UR5, UrParameters::UR10, UrParameters::UR5E] {
            let f = ros_ur_frames(p);
            let (got, map) =
                UrParameters::from_joint_frames(&f.joint_origins, &f.axes, f.pose_last_flange)
                    .unwrap();
            for (x, y) in [
                (got.d1, p.d1),
                (got.a2, p.a2),
                (got.a3, p.a3),
                (got.d4, p.d4),
                (got.d5, p.d5),
                (got.d6, p.d6),
            ] {
                assert!((x - y).abs() < 1e-12, "{got:?} vs {p:?}");
            }
            assert_eq!(map.signs, [1; 6]);
            assert!(
                map.offsets.iter().all(|o| o.abs() < 1e-12),
                "{:?}",
                map.offsets
            );
            assert!(close(
                &map.pose_base_dh,
                &DAffine3::from_rotation_z(PI),
                1e-12
            ));
            assert!(close(&map.pose_dh6_flange, &DAffine3::IDENTITY, 1e-12));
        }
    }

    #[test]
    fn frame_builder_matches_the_chain_recipe() {
        let f = ur_frames(
            UrParameters::UR10,
            rigid([0.3, -0.2, 0.9, 0.1], [0.1, -0.4, 0.2]),
            [1.0, -1.0, 1.0, -1.0, -1.0, 1.0],
            [0.2, -0.4, 0.7, 1.1, -2.0, 0.3],
            [0.5, 1.0, -0.3, 2.0, 0.1, -1.0],
            [0.05, -0.1, 0.2, 0.0, 0.03, -0.02],
            [DQuat::from_rotation_y(0.7); 6],
            rigid([0.1, 0.2, 0.3, 0.9], [0.0, 0.01, 0.1]),
        );
        for q in [[0.0; 6], [0.3, -1.0, 2.0, 0.5, -0.7, 1.2]] {
            assert!(close(&chain_fk(&f, &q), &(f.fk)(&q), 1e-12));
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(96))]
        #[test]
        fn random_ur_like_frames_are_recovered(
            d1 in 0.05f64..0.3, a2 in -0.8f64..-0.1, a3 in -0.8f64..-0.1,
            d4 in 0.02f64..0.3, d5 in 0.02f64..0.2, d6 in 0.02f64..0.2,
            base_rot in prop::array::uniform4(-1.0f64..1.0),
            base_t in prop::array::uniform3(-1.0f64..1.0),
            flips in prop::array::uniform6(any::<bool>()),
            offsets in prop::array::uniform6(-PI..PI),
            spins in prop::array::uniform6(-PI..PI),
            slides in prop::array::uniform6(-0.2f64..0.2),
            rot in prop::array::uniform4(-1.0f64..1.0),
            tool_rot in prop::array::uniform4(-1.0f64..1.0),
            tool_t in prop::array::uniform3(-0.1f64..0.1),
            q in prop::array::uniform6(-PI..PI),
        ) {
            let p = UrParameters { d1, a2, a3, d4, d5, d6 };
            let signs = flips.map(sign);
            // Joint 1 slides along its axis would move the base origin off the DH base: keep 0.
            let mut slides = slides;
            slides[0] = 0.0;
            let rotations = std::array::from_fn(|i| quat(rot) * DQuat::from_rotation_x(0.3 * i as f64));
            let f = ur_frames(p, base_on_axis(base_rot, base_t), signs, offsets, spins, slides,
                rotations, tool_on_axis(tool_rot, tool_t));
            let arm = UrArm::from_joint_frames(&f.joint_origins, &f.axes, f.pose_last_flange).unwrap();
            let got = arm.parameters();
            for (x, y) in [(got.d1, d1), (got.a2, a2), (got.a3, a3), (got.d4, d4), (got.d5, d5), (got.d6, d6)] {
                prop_assert!((x - y).abs() < 1e-9, "{got:?} vs {p:?}");
            }
            prop_assert_eq!(arm.frame_map().signs, flips.map(|b| if b { -1 } else { 1 }));
            for i in 1..5 {
                let d = wrapped_distance(&[arm.frame_map().offsets[i]], &[offsets[i]]);
                prop_assert!(d < 1e-9, "offset {i}: {:?} vs {offsets:?}", arm.frame_map().offsets);
            }
            let expected = (f.fk)(&q);
            prop_assert!(close(&chain_fk(&f, &q), &expected, 1e-12));
            prop_assert!(close(&arm.fk(&q), &expected, 1e-9));
            // And the IK on the derived arm finds q.
            let sols = arm.ik(&expected);
            for s in &sols {
                prop_assert!(close(&chain_fk(&f, &s.q), &expected, 1e-9));
            }
        }
    }
}

// UR IK: round trips, branch labels, limits, singular and unreachable poses.
mod ur_ik {
    use super::*;

    fn arms() -> Vec<UrArm> {
        let ros = |p| {
            let f = ros_ur_frames(p);
            UrArm::from_joint_frames(&f.joint_origins, &f.axes, f.pose_last_flange).unwrap()
        };
        vec![
            ros(UrParameters::UR5),
            ros(UrParameters::UR10),
            UrArm::dh(UrParameters::UR5E).unwrap(),
            UrArm::dh(UrParameters::UR3E).unwrap(),
        ]
    }

    /// Distances from the three singularities at `q`, from FK geometry: the wrist point's
    /// distance from the plane of joints 1 and 2, |sin θ3| and |sin θ5|.
    fn singularity_margins(arm: &UrArm, q: &[f64; 6]) -> (f64, f64, f64) {
        let p = *arm.parameters();
        let t = arm.frame_map().dh_angles(q);
        let frames = ur_dh_frames(p, &t);
        let p5 = frames[5].translation;
        let x1 = frames[1].matrix3.x_axis;
        (p5.dot(x1).abs(), t[2].sin().abs(), t[4].sin().abs())
    }

    fn away_from_singularities(arm: &UrArm, q: &[f64; 6]) -> bool {
        let (a, b, c) = singularity_margins(arm, q);
        a > 1e-3 && b > 1e-3 && c > 1e-3
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]
        #[test]
        fn round_trip_finds_the_source_and_reproduces_the_pose(q in prop::array::uniform6(-PI..PI)) {
            for arm in arms() {
                let pose = arm.fk(&q);
                let sols = arm.ik(&pose);
                for s in &sols {
                    prop_assert!(s.q.iter().all(|v| v.is_finite() && *v > -PI - 1e-12 && *v <= PI + 1e-12));
                    let (dp, da) = pose_difference(&arm.fk(&s.q), &pose);
                    prop_assert!(dp <= 1e-9 && da <= 1e-9, "{}: {dp:e} m {da:e} rad", s.branch);
                }
                // Branches are distinct configurations (not all eight exist for every pose:
                // the two shoulders put joint 4 at different places).
                let distinct: std::collections::BTreeSet<u8> = sols.iter().map(|s| s.branch.index()).collect();
                prop_assert_eq!(distinct.len(), sols.len());
                if away_from_singularities(&arm, &q) {
                    let own = arm.branch_of(&q);
                    let found = sols.iter().find(|s| wrapped_distance(&s.q, &q) < 1e-7);
                    prop_assert!(found.is_some(), "source {q:?} not among {sols:?}");
                    prop_assert_eq!(found.map(|s| s.branch), Some(own));
                    for s in &sols {
                        if away_from_singularities(&arm, &s.q) {
                            prop_assert_eq!(arm.branch_of(&s.q), s.branch);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn branch_indices_and_names_are_stable() {
        let names: Vec<&str> = UrBranch::ALL.iter().map(|b| b.name()).collect();
        assert_eq!(names[0], "left-elbow_up-wrist_up");
        assert_eq!(names[5], "right-elbow_up-wrist_down");
        for b in UrBranch::ALL {
            assert_eq!(UrBranch::from_index(b.index()), Some(b));
            assert_eq!(UrBranch::new(b.shoulder(), b.elbow(), b.wrist()), b);
            assert_eq!(b.to_string(), b.name());
        }
        assert_eq!(UrBranch::from_index(8), None);
    }

    #[test]
    fn usual_working_pose_is_left_elbow_up_wrist_down() {
        let arm = UrArm::dh(UrParameters::UR5).unwrap();
        let q = [0.0, -FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, -FRAC_PI_2, 0.0];
        assert_eq!(arm.branch_of(&q).name(), "left-elbow_up-wrist_down");
        // The flange points down there.
        let z = arm.fk(&q).matrix3.z_axis;
        assert!((z - DVec3::new(0.0, 0.0, -1.0)).length() < 1e-12);
    }

    fn check_solutions(arm: &UrArm, pose: &DAffine3) -> usize {
        let sols = arm.ik(pose);
        for s in &sols {
            assert!(s.q.iter().all(|v| v.is_finite()), "{s:?}");
            let (dp, da) = pose_difference(&arm.fk(&s.q), pose);
            assert!(dp <= 1e-9 && da <= 1e-9, "{}: {dp:e} {da:e}", s.branch);
        }
        sols.len()
    }

    #[test]
    fn singular_poses_give_finite_solutions_that_reproduce_the_pose() {
        for arm in arms() {
            let p = *arm.parameters();
            let map = *arm.frame_map();
            let urdf = |t: [f64; 6]| map.joint_values(&t);
            // Shoulder: the wrist point on the plane of joints 1 and 2
            // (θ2 = −π/2, θ234 = π/2, a3 cos θ23 = −d5).
            let t23 = (-p.d5 / p.a3).acos();
            let shoulder = [0.4, -FRAC_PI_2, t23 + FRAC_PI_2, FRAC_PI_2 - t23, 0.7, 0.2];
            // Wrist: θ5 = 0. Stretched: θ3 = 0. The DH zero pose is both.
            let wrist = [0.4, -1.0, 1.3, 0.5, 0.0, 0.9];
            let stretched = [0.4, -1.0, 0.0, 0.5, 1.1, 0.9];
            let folded = [0.4, -1.0, PI, 0.5, 1.1, 0.9];
            for (name, t) in [
                ("shoulder", shoulder),
                ("wrist", wrist),
                ("stretched", stretched),
                ("folded", folded),
                ("zero", [0.0; 6]),
            ] {
                let q = urdf(t);
                let pose = arm.fk(&q);
                let n = check_solutions(&arm, &pose);
                assert!(n >= 1, "{name}: no solution");
                let best = arm
                    .ik(&pose)
                    .iter()
                    .map(|s| wrapped_distance(&s.q, &q))
                    .fold(f64::INFINITY, f64::min);
                // At a singularity the source may be one of a continuum; its pose is what counts.
                assert!(best.is_finite(), "{name}");
            }
            let (a, _, _) = singularity_margins(&arm, &urdf(shoulder));
            assert!(a < 1e-12, "the shoulder test pose is singular");
        }
    }

    #[test]
    fn joint_limits_wrap_and_clamp() {
        let arm = UrArm::dh(UrParameters::UR5).unwrap();
        // UR e-series limits: ±2π, elbow ±π.
        let limits = JointLimits {
            lower: [-TAU, -TAU, -PI, -TAU, -TAU, -TAU],
            upper: [TAU, TAU, PI, TAU, TAU, TAU],
        };
        let q = [TAU, -TAU, 1.2, -2.0, 0.8, TAU];
        let pose = arm.fk(&q);
        let sols = arm.ik_within(&pose, &limits);
        // Every joint has a representative within these limits.
        assert_eq!(sols.len(), arm.ik(&pose).len());
        assert!(sols.len() >= 2);
        assert!(sols.iter().any(|s| wrapped_distance(&s.q, &q) < 1e-9));
        for s in &sols {
            assert!(limits.contains(&s.q));
            assert!(close(&arm.fk(&s.q), &pose, 1e-9));
        }
        // A source exactly on narrow limits is found, within them.
        let q = [0.3, -1.2, 1.4, -0.9, 1.1, 0.2];
        let tight = JointLimits {
            lower: [0.3, -1.2, 1.0, -1.0, 1.0, -0.5],
            upper: [0.5, -1.0, 1.4, -0.9, 1.1, 0.2],
        };
        let sols = arm.ik_within(&arm.fk(&q), &tight);
        assert_eq!(sols.len(), 1, "{sols:?}");
        assert!(tight.contains(&sols[0].q));
        assert!(wrapped_distance(&sols[0].q, &q) < 1e-9);
    }

    #[test]
    fn unreachable_and_non_finite_poses_have_no_solution() {
        let arm = UrArm::dh(UrParameters::UR5).unwrap();
        assert!(
            arm.ik(&DAffine3::from_translation(DVec3::new(2.0, 0.0, 0.3)))
                .is_empty()
        );
        // Inside the d4 cylinder around joint 1 the wrist point cannot be.
        let pose = DAffine3::from_rotation_translation(
            DQuat::from_rotation_x(PI),
            DVec3::new(0.0, 0.0, 0.3),
        );
        assert!(arm.ik(&pose).is_empty());
        assert!(arm.ik(&DAffine3::from_translation(DVec3::NAN)).is_empty());
        assert_eq!(
            arm.ik_by_branch(&DAffine3::from_translation(DVec3::INFINITY)),
            [None; 8]
        );
    }

    #[test]
    fn from_chain_reads_a_urdf() {
        // A hand-written UR5-like URDF (boxes as collision shapes), joint frames from the
        // published DH: base turned by π about z, tool0 = DH frame 6.
        let p = UrParameters::UR5;
        let urdf = format!(
            r#"<robot name="ur_like">
  <link name="base"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="base_turned"/>
  <link name="l1"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="l2"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="l3"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="l4"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="l5"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="l6"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="tool"/>
  <joint name="turn" type="fixed"><parent link="base"/><child link="base_turned"/><origin rpy="0 0 {pi}" xyz="0 0 0"/></joint>
  <joint name="j1" type="revolute"><parent link="base_turned"/><child link="l1"/><origin rpy="0 0 0" xyz="0 0 {d1}"/><axis xyz="0 0 1"/><limit lower="-6.28" upper="6.28" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin rpy="{half} 0 0" xyz="0 0 0"/><axis xyz="0 0 1"/><limit lower="-6.28" upper="6.28" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin rpy="0 0 0" xyz="{a2} 0 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/><origin rpy="0 0 0" xyz="{a3} 0 {d4}"/><axis xyz="0 0 1"/><limit lower="-6.28" upper="6.28" effort="1" velocity="1"/></joint>
  <joint name="j5" type="revolute"><parent link="l4"/><child link="l5"/><origin rpy="{half} 0 0" xyz="0 {md5} 0"/><axis xyz="0 0 1"/><limit lower="-6.28" upper="6.28" effort="1" velocity="1"/></joint>
  <joint name="j6" type="revolute"><parent link="l5"/><child link="l6"/><origin rpy="{mhalf} 0 0" xyz="0 {d6} 0"/><axis xyz="0 0 1"/><limit lower="-6.28" upper="6.28" effort="1" velocity="1"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="l6"/><child link="tool"/><origin rpy="0 0 0" xyz="0 0 0"/></joint>
</robot>"#,
            pi = PI,
            half = FRAC_PI_2,
            mhalf = -FRAC_PI_2,
            d1 = p.d1,
            a2 = p.a2,
            a3 = p.a3,
            d4 = p.d4,
            md5 = -p.d5,
            d6 = p.d6,
        );
        let chain = handey_kinematics::Chain::from_urdf_str(&urdf, "ur_like.urdf").unwrap();
        let arm = UrArm::from_chain(&chain).unwrap();
        let got = arm.parameters();
        assert!((got.d1 - p.d1).abs() < 1e-12 && (got.a2 - p.a2).abs() < 1e-12);
        assert!((got.a3 - p.a3).abs() < 1e-12 && (got.d4 - p.d4).abs() < 1e-12);
        assert!((got.d5 - p.d5).abs() < 1e-12 && (got.d6 - p.d6).abs() < 1e-12);
        assert_eq!(arm.frame_map().signs, [1; 6]);
        assert!(close(
            &arm.frame_map().pose_base_dh,
            &DAffine3::from_rotation_z(PI),
            1e-12
        ));
        let q = [0.3, -1.1, 1.2, -0.7, 0.9, 0.4];
        assert!(close(&arm.fk(&q), &chain.fk(&q), 1e-12));
        let sols = arm.ik(&chain.fk(&q));
        assert_eq!(sols.len(), 8);
        assert!(sols.iter().any(|s| wrapped_distance(&s.q, &q) < 1e-9));
    }
}

// Frame sets of other structures are refused with the figure that shows it.
mod refused {
    use super::*;

    fn structure_problem(e: KinematicsError) -> String {
        match e {
            KinematicsError::ArmStructure { problem, .. } => problem,
            other => panic!("expected ArmStructure, got {other}"),
        }
    }

    #[test]
    fn a_puma_is_not_a_ur() {
        // PUMA 560 standard DH: spherical wrist, joints 2 and 3 parallel, joint 4 across them.
        let a = [0.0, 0.4318, 0.0203, 0.0, 0.0, 0.0];
        let d = [0.0, 0.0, 0.15005, 0.4318, 0.0, 0.0];
        let alpha = [FRAC_PI_2, 0.0, -FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, 0.0];
        let mut frames = [DAffine3::IDENTITY; 7];
        for i in 0..6 {
            frames[i + 1] = frames[i] * dh_standard(0.0, d[i], a[i], alpha[i]);
        }
        let joint_origins: [DAffine3; 6] = std::array::from_fn(|i| {
            if i == 0 {
                frames[0]
            } else {
                frames[i - 1].inverse() * frames[i]
            }
        });
        let err = UrParameters::from_joint_frames(
            &joint_origins,
            &[DVec3::Z; 6],
            frames[5].inverse() * frames[6],
        )
        .unwrap_err();
        assert_eq!(
            err.to_string(),
            "the joint frames are not a UR arm: joints 2-4 axes are not parallel: 1.571 rad apart"
        );
    }

    #[test]
    fn a_tilted_forearm_axis_is_named_with_its_angle() {
        let mut f = ros_ur_frames(UrParameters::UR5);
        f.axes[2] = DQuat::from_rotation_x(0.12) * f.axes[2];
        let e = UrParameters::from_joint_frames(&f.joint_origins, &f.axes, f.pose_last_flange)
            .unwrap_err();
        assert_eq!(
            structure_problem(e),
            "joints 2-4 axes are not parallel: 0.120 rad apart"
        );
    }

    #[test]
    fn a_shoulder_offset_is_named_with_its_length() {
        let mut f = ros_ur_frames(UrParameters::UR5);
        f.joint_origins[1] =
            DAffine3::from_translation(DVec3::new(0.05, 0.0, 0.0)) * f.joint_origins[1];
        let e = UrParameters::from_joint_frames(&f.joint_origins, &f.axes, f.pose_last_flange)
            .unwrap_err();
        assert_eq!(
            structure_problem(e),
            "joints 1 and 2 axes do not intersect: 0.050 m apart"
        );
    }

    #[test]
    fn frames_just_within_the_tolerance_but_off_the_model_are_a_mismatch() {
        // A UR10 scaled by 100 with wrist 2 tilted by 8e-10 rad about its crossing with joint 6:
        // the structure checks pass, the flange moves by about 1e-8 m.
        let s = 100.0;
        let p = UrParameters::UR10;
        let big = UrParameters {
            d1: s * p.d1,
            a2: s * p.a2,
            a3: s * p.a3,
            d4: s * p.d4,
            d5: s * p.d5,
            d6: s * p.d6,
        };
        let mut f = ros_ur_frames(big);
        f.axes[5] = DQuat::from_rotation_x(8e-10) * f.axes[5];
        match UrParameters::from_joint_frames(&f.joint_origins, &f.axes, f.pose_last_flange) {
            Err(KinematicsError::ArmModelMismatch {
                position_error_m, ..
            }) => {
                assert!(position_error_m > 1e-9);
            }
            other => panic!("expected a mismatch, got {other:?}"),
        }
    }

    #[test]
    fn a_ur_is_not_a_panda_and_an_offset_shoulder_is_named() {
        let mut f = panda_frames(
            PandaParameters::PANDA,
            DAffine3::IDENTITY,
            [1.0; 7],
            [0.0; 7],
            [0.0; 7],
            [0.0; 7],
            [DQuat::IDENTITY; 7],
            DAffine3::IDENTITY,
        );
        PandaParameters::from_joint_frames(&f.joint_origins, &f.axes, f.pose_last_flange).unwrap();
        f.joint_origins[2] =
            DAffine3::from_translation(DVec3::new(0.01, 0.0, 0.0)) * f.joint_origins[2];
        let e = PandaParameters::from_joint_frames(&f.joint_origins, &f.axes, f.pose_last_flange)
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "the joint frames are not a Panda arm: joints 1-3 axes do not meet in one point: 0.010 m apart"
        );
    }

    #[test]
    fn zero_and_non_finite_axes_are_refused() {
        let mut f = ros_ur_frames(UrParameters::UR5);
        f.axes[3] = DVec3::ZERO;
        let e = UrParameters::from_joint_frames(&f.joint_origins, &f.axes, f.pose_last_flange)
            .unwrap_err();
        assert!(structure_problem(e).starts_with("joint 4 has axis [0.0, 0.0, 0.0]"));
        let mut f = ros_ur_frames(UrParameters::UR5);
        f.joint_origins[0].translation.x = f64::NAN;
        assert!(
            UrParameters::from_joint_frames(&f.joint_origins, &f.axes, f.pose_last_flange).is_err()
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn random_frames_are_refused_with_the_angle_of_joints_1_and_2(
            rots in prop::array::uniform6(prop::array::uniform4(-1.0f64..1.0)),
            ts in prop::array::uniform6(prop::array::uniform3(-0.5f64..0.5)),
            axes in prop::array::uniform6(prop::array::uniform3(-1.0f64..1.0)),
        ) {
            let joint_origins: [DAffine3; 6] = std::array::from_fn(|i| rigid(rots[i], ts[i]));
            let axes: [DVec3; 6] = std::array::from_fn(|i| {
                let a = DVec3::from_array(axes[i]);
                if a.length() < 1e-3 { DVec3::Z } else { a }
            });
            let d1 = (joint_origins[0].matrix3 * axes[0].normalize()).normalize();
            let d2 = ((joint_origins[0] * joint_origins[1]).matrix3 * axes[1].normalize()).normalize();
            let angle = d1.cross(d2).length().atan2(d1.dot(d2).abs());
            let off = FRAC_PI_2 - angle;
            prop_assume!(off > 1e-3);
            let e = UrParameters::from_joint_frames(&joint_origins, &axes, DAffine3::IDENTITY).unwrap_err();
            prop_assert_eq!(
                e.to_string(),
                format!("the joint frames are not a UR arm: joints 1 and 2 axes are not perpendicular: {off:.3} rad from 90°")
            );
            let joint_origins7: [DAffine3; 7] = std::array::from_fn(|i| joint_origins[i.min(5)]);
            let axes7: [DVec3; 7] = std::array::from_fn(|i| axes[i.min(5)]);
            let e = PandaParameters::from_joint_frames(&joint_origins7, &axes7, DAffine3::IDENTITY).unwrap_err();
            prop_assert_eq!(
                e.to_string(),
                format!("the joint frames are not a Panda arm: joints 1 and 2 axes are not perpendicular: {off:.3} rad from 90°")
            );
        }
    }
}

// The Panda derivation: recovered parameters and maps, and their FK against the frames'.
mod panda_frames {
    use super::*;

    #[test]
    fn franka_convention_is_the_identity_map() {
        let f = panda_frames(
            PandaParameters::PANDA,
            DAffine3::IDENTITY,
            [1.0; 7],
            [0.0; 7],
            [0.0; 7],
            [0.0; 7],
            [DQuat::IDENTITY; 7],
            DAffine3::IDENTITY,
        );
        let (p, map) =
            PandaParameters::from_joint_frames(&f.joint_origins, &f.axes, f.pose_last_flange)
                .unwrap();
        let want = PandaParameters::PANDA;
        for (x, y) in [
            (p.d1, want.d1),
            (p.d3, want.d3),
            (p.a4, want.a4),
            (p.a5, want.a5),
            (p.d5, want.d5),
            (p.a7, want.a7),
            (p.d_flange, want.d_flange),
        ] {
            assert!((x - y).abs() < 1e-12, "{p:?}");
        }
        assert_eq!(map.signs, [1; 7]);
        assert!(map.offsets.iter().all(|o| o.abs() < 1e-12));
        assert!(close(&map.pose_base_dh, &DAffine3::IDENTITY, 1e-12));
        assert!(close(&map.pose_dh_flange, &DAffine3::IDENTITY, 1e-12));
        let q = [0.1, -0.5, 0.3, -2.0, 0.4, 1.5, 0.7];
        assert!(close(&PandaArm::panda().fk(&q), &chain_fk(&f, &q), 1e-12));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(96))]
        #[test]
        fn random_panda_like_frames_are_recovered(
            d1 in 0.2f64..0.5, d3 in 0.2f64..0.5, a4 in 0.02f64..0.15, a5 in -0.15f64..0.15,
            d5 in 0.2f64..0.5, a7 in 0.02f64..0.15, d_flange in 0.05f64..0.2,
            base_rot in prop::array::uniform4(-1.0f64..1.0),
            base_t in prop::array::uniform3(-1.0f64..1.0),
            flips in prop::array::uniform7(any::<bool>()),
            offsets in prop::array::uniform7(-PI..PI),
            spins in prop::array::uniform7(-PI..PI),
            slides in prop::array::uniform7(-0.2f64..0.2),
            rot in prop::array::uniform4(-1.0f64..1.0),
            tool_rot in prop::array::uniform4(-1.0f64..1.0),
            tool_t in prop::array::uniform3(-0.1f64..0.1),
            q in prop::array::uniform7(-PI..PI),
        ) {
            let p = PandaParameters { d1, d3, a4, a5, d5, a7, d_flange };
            let mut slides = slides;
            slides[0] = 0.0;
            let rotations = std::array::from_fn(|i| quat(rot) * DQuat::from_rotation_y(0.4 * i as f64));
            let f = panda_frames(p, base_on_axis(base_rot, base_t), flips.map(sign), offsets, spins,
                slides, rotations, tool_on_axis(tool_rot, tool_t));
            let expected = (f.fk)(&q);
            prop_assert!(close(&chain_fk(&f, &q), &expected, 1e-12));
            let arm = PandaArm::from_joint_frames(&f.joint_origins, &f.axes, f.pose_last_flange,
                PandaLimits::UNLIMITED).unwrap();
            let got = arm.parameters();
            for (x, y) in [(got.d1, d1), (got.d3, d3), (got.a4, a4), (got.a5, a5), (got.d5, d5),
                (got.a7, a7), (got.d_flange, d_flange)] {
                prop_assert!((x - y).abs() < 1e-9, "{got:?} vs {p:?}");
            }
            prop_assert!(close(&arm.fk(&q), &expected, 1e-9));
            // The derived arm's IK reproduces the frames' pose and honours q7.
            let q7 = (q[6] + PI).rem_euclid(TAU) - PI;
            for s in arm.ik(&expected, q7) {
                prop_assert_eq!(s[6].to_bits(), q7.to_bits());
                prop_assert!(close(&chain_fk(&f, &s), &expected, 1e-9));
            }
        }
    }
}

// Panda IK: round trips with q7 honoured, branch labels, the reversed elbow, limits, singular
// and unreachable poses, the sampled redundancy.
mod panda_ik {
    use super::*;

    fn within(u: &[f64; 7], limits: &PandaLimits, margin: f64) -> [f64; 7] {
        std::array::from_fn(|i| {
            let lo = limits.lower[i] + margin;
            let hi = limits.upper[i] - margin;
            lo + u[i] * (hi - lo)
        })
    }

    /// Distances from the singularities for the given q7, from the DH frames at `q`: lean of
    /// axis 3 from axis 1, sine of the elbow angle, and the normalised triple product of
    /// (shoulder → wrist, axis 6, axis 5).
    fn singularity_margins(q: &[f64; 7]) -> (f64, f64, f64) {
        let (frames, _) = panda_dh_frames(PandaParameters::PANDA, q);
        let z3 = frames[3].matrix3.z_axis;
        let lean = z3.x.hypot(z3.y);
        let s = frames[2].translation;
        let o4 = frames[4].translation;
        let w = frames[6].translation;
        let elbow = (s - o4).normalize().cross((w - o4).normalize()).length();
        let triple = (w - s)
            .normalize()
            .dot(frames[6].matrix3.z_axis.cross(frames[5].matrix3.z_axis));
        (lean, elbow, triple.abs())
    }

    fn away(q: &[f64; 7]) -> bool {
        let (a, b, c) = singularity_margins(q);
        a > 1e-3 && b > 1e-3 && c > 1e-3
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]
        #[test]
        fn round_trip_honours_q7_and_finds_the_source(u in prop::array::uniform7(0.0f64..1.0)) {
            let arm = PandaArm::panda();
            let q = within(&u, &PandaLimits::PUBLISHED, 1e-3);
            let pose = arm.fk(&q);
            let sols = arm.ik_branches(&pose, q[6]);
            for s in &sols {
                prop_assert_eq!(s.q[6].to_bits(), q[6].to_bits());
                prop_assert!(PandaLimits::PUBLISHED.contains(&s.q));
                let (dp, da) = pose_difference(&arm.fk(&s.q), &pose);
                prop_assert!(dp <= 1e-9 && da <= 1e-9, "{}: {dp:e} {da:e}", s.branch);
            }
            if away(&q) {
                let own = arm.branch_of(&q);
                let found = sols.iter().find(|s| s.q.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-7));
                prop_assert!(found.is_some(), "source {q:?} ({own}) not among {sols:?}");
                prop_assert_eq!(found.map(|s| s.branch), Some(own));
                for s in &sols {
                    if away(&s.q) {
                        prop_assert_eq!(arm.branch_of(&s.q), s.branch);
                    }
                }
            }
        }

        #[test]
        fn without_limits_the_source_is_found(u in prop::array::uniform7(0.0f64..1.0)) {
            let arm = PandaArm::new(PandaParameters::PANDA, handey_kinematics::PandaFrameMap::IDENTITY,
                PandaLimits::UNLIMITED).unwrap();
            let q: [f64; 7] = std::array::from_fn(|i| (2.0 * u[i] - 1.0) * 3.0);
            prop_assume!(away(&q));
            let sols = arm.ik_branches(&arm.fk(&q), q[6]);
            let own = arm.branch_of(&q);
            let found = sols.iter().find(|s| wrapped_distance(&s.q, &q) < 1e-7);
            prop_assert_eq!(found.map(|s| s.branch), Some(own));
        }
    }

    #[test]
    fn branch_indices_and_names_are_stable() {
        assert_eq!(PandaBranch::ALL[0].name(), "front-bent-wrist_pos");
        assert_eq!(PandaBranch::ALL[6].name(), "back-reversed-wrist_pos");
        for b in PandaBranch::ALL {
            assert_eq!(PandaBranch::from_index(b.index()), Some(b));
            assert_eq!(PandaBranch::new(b.shoulder(), b.elbow(), b.wrist()), b);
        }
    }

    #[test]
    fn the_reversed_elbow_within_limits_is_found() {
        // q4 = −0.3: the elbow bent past straight (straight is q4 = −0.467), inside the
        // Panda's joint-4 range; a one-root solver for q4 misses it.
        let arm = PandaArm::panda();
        let q = [0.2, 0.4, -0.3, -0.3, 0.5, 1.2, 0.3];
        assert!(away(&q));
        let sols = arm.ik_branches(&arm.fk(&q), q[6]);
        let own = arm.branch_of(&q);
        assert_eq!(own.elbow(), PandaElbow::Reversed);
        let found = sols
            .iter()
            .find(|s| s.q.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-9))
            .unwrap();
        assert_eq!(found.branch, own);
        assert!(sols.iter().any(|s| s.branch.elbow() == PandaElbow::Bent));
    }

    #[test]
    fn sources_on_the_joint_limits_are_found() {
        let arm = PandaArm::panda();
        let l = PandaLimits::PUBLISHED;
        for q in [
            [
                l.upper[0], l.lower[1], 0.3, l.upper[3], 0.2, l.lower[5], l.upper[6],
            ],
            [
                l.lower[0], l.upper[1], l.upper[2], l.lower[3], l.lower[4], l.upper[5], l.lower[6],
            ],
            [0.4, -0.6, l.lower[2], -1.5, l.upper[4], 2.0, 0.0],
        ] {
            let pose = arm.fk(&q);
            let sols = arm.ik(&pose, q[6]);
            for s in &sols {
                assert!(s.iter().all(|v| v.is_finite()));
                assert!(l.contains(s));
                assert!(close(&arm.fk(s), &pose, 1e-9));
                assert_eq!(s[6], q[6]);
            }
            assert!(
                sols.iter()
                    .any(|s| s.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-9)),
                "{q:?} not among {sols:?}"
            );
        }
        // q7 outside its limits: nothing, even for a reachable pose.
        let pose = arm.fk(&[0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.5]);
        assert!(arm.ik(&pose, 2.9).is_empty());
        assert!(arm.ik(&pose, f64::NAN).is_empty());
    }

    #[test]
    fn singular_poses_give_finite_solutions_that_reproduce_the_pose() {
        let arm = PandaArm::panda();
        let p = PandaParameters::PANDA;
        let beta = (p.a4 * p.d5 - p.d3 * p.a5).atan2(-p.a4 * p.a5 - p.d3 * p.d5);
        let stretched = beta - PI;
        assert!((stretched - (-0.467)).abs() < 1e-3);
        for (name, q) in [
            ("shoulder", [0.3, 0.0, 0.5, -2.0, 0.4, 1.5, 0.6]),
            ("stretched", [0.3, 0.5, 0.2, stretched, 0.4, 1.5, 0.6]),
            ("wrist", [0.3, 0.5, 0.2, -2.0, FRAC_PI_2, 1.5, 0.6]),
            (
                "shoulder and wrist",
                [0.0, 0.0, 0.0, -2.0, FRAC_PI_2, 1.5, 0.0],
            ),
        ] {
            let pose = arm.fk(&q);
            let sols = arm.ik_branches(&pose, q[6]);
            assert!(!sols.is_empty(), "{name}: no solution");
            for s in &sols {
                assert!(s.q.iter().all(|v| v.is_finite()), "{name}: {s:?}");
                let (dp, da) = pose_difference(&arm.fk(&s.q), &pose);
                assert!(
                    dp <= 1e-9 && da <= 1e-9,
                    "{name} {}: {dp:e} {da:e}",
                    s.branch
                );
                assert_eq!(s.q[6], q[6]);
            }
        }
        // Exactly on the shoulder singularity only q1 + q3 matters: the solution with q1 = 0
        // is listed even when the source's q1 and q3 are near opposite limits.
        let q = [2.8, 0.0, -2.7, -2.0, 0.4, 1.5, 0.6];
        let sols = arm.ik(&arm.fk(&q), q[6]);
        assert!(
            sols.iter()
                .any(|s| s[0] == 0.0 && (s[2] - 0.1).abs() < 1e-9),
            "{sols:?}"
        );
        let (lean, _, _) = singularity_margins(&[0.3, 0.0, 0.5, -2.0, 0.4, 1.5, 0.6]);
        assert!(lean < 1e-12);
        let (_, _, triple) = singularity_margins(&[0.3, 0.5, 0.2, -2.0, FRAC_PI_2, 1.5, 0.6]);
        assert!(triple < 1e-12);
    }

    #[test]
    fn unreachable_poses_have_no_solution() {
        let arm = PandaArm::panda();
        assert!(
            arm.ik(&DAffine3::from_translation(DVec3::new(1.5, 0.0, 0.3)), 0.0)
                .is_empty()
        );
        assert!(
            arm.ik(&DAffine3::from_translation(DVec3::NAN), 0.0)
                .is_empty()
        );
    }

    #[test]
    fn sampled_redundancy_names_sample_and_branch() {
        let arm = PandaArm::panda();
        let q = [0.1, -0.6, 0.2, -2.2, 0.3, 1.8, 0.4];
        let pose = arm.fk(&q);
        let samples = PandaLimits::PUBLISHED.q7_samples(16);
        assert_eq!(samples.len(), 16);
        assert!((samples[1] - samples[0] - 2.0 * 2.8973 / 16.0).abs() < 1e-12);
        let sols = arm.ik_sampled(&pose, &samples, &PandaLimits::PUBLISHED);
        assert!(!sols.is_empty());
        for w in sols.windows(2) {
            assert!((w[0].sample, w[0].branch) < (w[1].sample, w[1].branch));
        }
        for s in &sols {
            assert_eq!(s.q[6].to_bits(), samples[s.sample].to_bits());
            assert!(close(&arm.fk(&s.q), &pose, 1e-9));
        }
        // Narrower limits given to ik_sampled are honoured.
        let mut narrow = PandaLimits::PUBLISHED;
        narrow.lower[0] = 0.0;
        narrow.upper[0] = 0.2;
        for s in arm.ik_sampled(&pose, &samples, &narrow) {
            assert!(narrow.contains(&s.q));
        }
        // The source's branch appears at the sample nearest its q7, a caller can follow it.
        let own = arm.branch_of(&q);
        let nearest = samples
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1 - q[6]).abs().total_cmp(&(b.1 - q[6]).abs()))
            .unwrap()
            .0;
        assert!(sols.iter().any(|s| s.sample == nearest && s.branch == own));
    }

    #[test]
    fn a_flipped_and_offset_panda_round_trips_in_urdf_values() {
        let f = panda_frames(
            PandaParameters::PANDA,
            rigid([0.2, 0.1, -0.4, 0.9], [0.5, 0.1, 0.0]),
            [1.0, -1.0, 1.0, 1.0, -1.0, 1.0, -1.0],
            [0.0, 0.3, 0.0, -0.2, 0.0, 0.5, 0.7],
            [0.0; 7],
            [0.0; 7],
            [DQuat::IDENTITY; 7],
            DAffine3::from_rotation_z(-std::f64::consts::FRAC_PI_4),
        );
        let arm = PandaArm::from_joint_frames(
            &f.joint_origins,
            &f.axes,
            f.pose_last_flange,
            PandaLimits::UNLIMITED,
        )
        .unwrap();
        let q = [0.4, -0.5, 0.3, 1.1, 0.2, -1.0, 0.9];
        let pose = chain_fk(&f, &q);
        let sols = arm.ik_branches(&pose, q[6]);
        assert!(
            sols.iter().any(|s| wrapped_distance(&s.q, &q) < 1e-9),
            "{sols:?}"
        );
        for s in &sols {
            assert!(close(&chain_fk(&f, &s.q), &pose, 1e-9));
            assert_eq!(s.q[6], q[6]);
        }
    }
}

/// A UR arm behind [`handey_kinematics::Robot`] (the fixture `fixtures/robots/ur5.urdf`): the
/// interface the planner uses, against the arm's own closed form and the URDF chain.
mod ur_robot {
    use super::*;
    use handey_kinematics::{ArmFamily, IkCause, Robot};

    fn ur5() -> Robot {
        Robot::from_urdf_file(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/robots/ur5.urdf"
        ))
        .unwrap()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]
        #[test]
        fn ik_finds_the_source_and_every_solution_reproduces_the_pose(
            q in prop::array::uniform6(-PI..PI),
        ) {
            let robot = ur5();
            prop_assume!(q[2].abs() < PI);
            let pose = robot.fk(&q);
            let sols = robot.ik(&pose);
            let own = robot.branch_of(&q);
            prop_assert!(sols.iter().any(|s| s.branch == own
                && s.q.iter().zip(&q).all(|(a, b)| ((a - b + PI).rem_euclid(TAU) - PI).abs() < 1e-6)),
                "{q:?}: branch {} missing from {sols:?}", robot.branch_name(own));
            for s in &sols {
                let (dp, da) = pose_difference(&robot.fk(&s.q), &pose);
                prop_assert!(dp < 1e-9 && da < 1e-9, "{:?}: {dp} {da}", s.q);
                prop_assert!(robot.joint_limits().contains(&s.q));
                prop_assert_eq!(robot.branch_of(&s.q), s.branch);
            }
            // The same answers near any configuration (no free joint to follow).
            prop_assert_eq!(robot.ik_near(&pose, &q), sols.clone());
            let mask = sols.iter().fold(0u8, |m, s| m | (1 << s.branch.index()));
            prop_assert_eq!(robot.feasible_branches(&pose), mask);
            // The model's FK is the chain's.
            let (dp, da) = pose_difference(&robot.fk_model(&q).unwrap(), &pose);
            prop_assert!(dp < 1e-9 && da < 1e-9);
        }
    }

    #[test]
    fn a_ur_has_no_wrist_centre_and_says_so() {
        let robot = ur5();
        assert_eq!(robot.family(), ArmFamily::Ur);
        assert!(robot.wrist_centre(&[0.0; 6]).is_none());
        assert!(robot.wrist_to_flange().is_none());
        assert!(robot.arm_ik(DVec3::new(0.4, 0.0, 0.2)).is_none());
        assert!(
            robot
                .arm_ik_square(DVec3::new(0.4, 0.0, 0.2), DVec3::X * 0.01, DVec3::Y * 0.01)
                .is_none()
        );
        assert_eq!(
            robot.branch_name(handey_kinematics::Branch::from_index(1).unwrap()),
            "left-elbow_up-wrist_down"
        );
    }

    #[test]
    fn causes_agree_with_the_ik() {
        let robot = ur5();
        let mut next = xorshift(29);
        let (mut reachable, mut unreachable) = (0, 0);
        for _ in 0..2000 {
            let q: [f64; 6] = std::array::from_fn(|_| (next() - 0.5) * 6.0);
            let mut pose = robot.fk(&q);
            pose.translation *= 0.5 + next() * 1.5;
            let ik = robot.ik(&pose);
            match robot.explain(&pose) {
                IkCause::Reachable { branches, .. } => {
                    let mask = ik.iter().fold(0u8, |m, s| m | (1 << s.branch.index()));
                    assert_eq!(branches, mask);
                    reachable += 1;
                }
                IkCause::JointLimit { .. } => assert!(ik.is_empty()),
                IkCause::NoSolution { family } => {
                    assert_eq!(family, ArmFamily::Ur);
                    assert!(ik.is_empty());
                    assert!(robot.ur_arm().unwrap().ik(&pose).is_empty());
                    unreachable += 1;
                }
                other => panic!("a UR arm has no {other}"),
            }
        }
        assert!(
            reachable > 0 && unreachable > 0,
            "{reachable} {unreachable}"
        );
    }
}

/// The Panda behind [`handey_kinematics::Robot`] (the fixture `fixtures/robots/panda.urdf`):
/// seven joints driven as six with joint 7 held at a value.
mod panda_robot {
    use super::*;
    use handey_kinematics::{ArmFamily, Chain, IkCause, JointLock, Robot, RobotSpec, UrdfOptions};

    fn urdf() -> std::path::PathBuf {
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/robots/panda.urdf"
        )
        .into()
    }

    fn panda_at(q7: Option<f64>) -> Result<Robot, KinematicsError> {
        let mut spec = RobotSpec::new(urdf());
        spec.options.lock = q7.map(|value| JointLock { joint: None, value });
        Robot::load(&spec)
    }

    #[test]
    fn the_fixture_is_the_published_panda_with_joint_7_mid_range() {
        let robot = panda_at(None).unwrap();
        assert_eq!(robot.family(), ArmFamily::Panda);
        let (arm, q7) = robot.panda_arm().unwrap();
        assert_eq!(q7, 0.0);
        let p = arm.parameters();
        let published = PandaParameters::PANDA;
        assert!((p.d1 - published.d1).abs() < 1e-12, "{p:?}");
        assert!((p.d3 - published.d3).abs() < 1e-12, "{p:?}");
        assert!((p.d5 - published.d5).abs() < 1e-12, "{p:?}");
        assert!((p.a7 - published.a7).abs() < 1e-12, "{p:?}");
        assert_eq!(robot.chain().tip_link(), "panda_link8");
        let locked = robot.chain().locked_joint().unwrap();
        assert_eq!(locked.joint, "panda_joint7");
        assert!(robot.model_source().contains("held at 0 rad"));
        assert!(robot.wrist_centre(&[0.0; 6]).is_none());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(128))]
        #[test]
        fn ik_honours_the_held_joint_and_reproduces_every_pose(
            u in prop::array::uniform6(0.0f64..1.0),
            q7 in -2.8f64..2.8,
        ) {
            let robot = panda_at(Some(q7)).unwrap();
            let limits = robot.joint_limits();
            let q: [f64; 6] =
                std::array::from_fn(|i| limits.lower[i] + u[i] * (limits.upper[i] - limits.lower[i]));
            let pose = robot.fk(&q);
            let (arm, held) = robot.panda_arm().unwrap();
            prop_assert_eq!(held, q7);
            // The chain with joint 7 folded in is the seven-joint model at q7.
            let full = [q[0], q[1], q[2], q[3], q[4], q[5], q7];
            prop_assert!(close(&arm.fk(&full), &pose, 1e-9));
            let sols = robot.ik(&pose);
            let own = robot.branch_of(&q);
            prop_assert!(sols.iter().any(|s| s.branch == own
                && s.q.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-6)),
                "{q:?}: branch {} missing from {sols:?}", robot.branch_name(own));
            // The same solutions as the arm's own IK at q7, joint 7 dropped.
            let direct: Vec<[f64; 6]> = arm
                .ik(&pose, q7)
                .iter()
                .map(|s| [s[0], s[1], s[2], s[3], s[4], s[5]])
                .collect();
            prop_assert_eq!(sols.iter().map(|s| s.q).collect::<Vec<_>>(), direct);
            for s in &sols {
                prop_assert!(close(&robot.fk(&s.q), &pose, 1e-9));
                prop_assert!(limits.contains(&s.q));
            }
            let mask = sols.iter().fold(0u8, |m, s| m | (1 << s.branch.index()));
            prop_assert_eq!(robot.feasible_branches(&pose), mask);
        }
    }

    #[test]
    fn a_side_body_on_link_7_does_not_end_the_chain_there() {
        // As in Franka's URDF: a self-collision capsule hung on panda_link7 beside the flange.
        let text = std::fs::read_to_string(urdf()).unwrap().replace(
            "  <link name=\"panda_link8\"/>",
            r#"  <link name="panda_link8"/>
  <link name="panda_link7_sc"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <joint name="panda_link7_sc_joint" type="fixed"><parent link="panda_link7"/><child link="panda_link7_sc"/></joint>"#,
        );
        assert!(text.contains("panda_link7_sc_joint"));
        let chain = Chain::from_urdf_str_with(
            &text,
            "panda-with-capsule.urdf",
            None,
            &UrdfOptions {
                lock: Some(JointLock {
                    joint: None,
                    value: 0.0,
                }),
                ..UrdfOptions::default()
            },
        )
        .unwrap();
        assert_eq!(chain.tip_link(), "panda_link8");
        // The capsule is folded into link 6 with link 7 (joint 7 locked).
        assert_eq!(chain.link_collision_shapes()[6].len(), 3);
    }

    #[test]
    fn a_lock_outside_joint_7s_limits_or_on_six_joints_is_refused() {
        let err = panda_at(Some(3.0)).unwrap_err();
        assert!(err.to_string().contains("outside its limits"), "{err}");
        let options = UrdfOptions {
            lock: Some(JointLock {
                joint: None,
                value: 0.0,
            }),
            ..UrdfOptions::default()
        };
        let ur5 = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/robots/ur5.urdf"
        );
        let err = Chain::from_urdf_file_with(ur5, &options).unwrap_err();
        assert!(
            err.to_string().contains("the chain has 6 actuated joints"),
            "{err}"
        );
        let options = UrdfOptions {
            lock: Some(JointLock {
                joint: Some("panda_joint3".into()),
                value: 0.0,
            }),
            ..UrdfOptions::default()
        };
        let err = Chain::from_urdf_file_with(urdf(), &options).unwrap_err();
        assert!(err.to_string().contains("not the seventh"), "{err}");
    }

    #[test]
    fn causes_agree_with_the_ik() {
        let robot = panda_at(None).unwrap();
        let mut next = xorshift(31);
        let limits = *robot.joint_limits();
        let (mut reachable, mut limited, mut unreachable) = (0, 0, 0);
        for _ in 0..2000 {
            let q: [f64; 6] = std::array::from_fn(|i| {
                let (lo, hi) = (limits.lower[i], limits.upper[i]);
                lo - 0.5 + next() * (hi - lo + 1.0)
            });
            let mut pose = robot.fk(&q);
            pose.translation *= 0.7 + next() * 0.8;
            let ik = robot.ik(&pose);
            match robot.explain(&pose) {
                IkCause::Reachable { branches, .. } => {
                    let mask = ik.iter().fold(0u8, |m, s| m | (1 << s.branch.index()));
                    assert_eq!(branches, mask);
                    reachable += 1;
                }
                IkCause::JointLimit { .. } => {
                    assert!(ik.is_empty());
                    limited += 1;
                }
                IkCause::NoSolution { family } => {
                    assert_eq!(family, ArmFamily::Panda);
                    assert!(ik.is_empty());
                    unreachable += 1;
                }
                other => panic!("a Panda has no {other}"),
            }
        }
        assert!(
            reachable > 0 && limited > 0 && unreachable > 0,
            "{reachable} {limited} {unreachable}"
        );
    }
}
