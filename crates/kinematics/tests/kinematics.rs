//! Integration tests of handey-kinematics: URDF loading, FK vs the OPW model, IK round trips,
//! bad input, and the orientation-range tables.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use glam::{DAffine3, DQuat, DVec3};
use handey_kinematics::{KinematicsError, Robot, pose_difference};
use proptest::prelude::*;

mod urdf;

fn fixture(name: &str) -> String {
    format!(
        "{}/../../fixtures/robots/{name}",
        env!("CARGO_MANIFEST_DIR")
    )
}

fn puma() -> Robot {
    Robot::from_urdf_file(fixture("puma560.urdf")).unwrap()
}

fn irb120() -> Robot {
    Robot::from_urdf_file(fixture("irb120.urdf")).unwrap()
}

fn robots() -> Vec<Robot> {
    vec![puma(), irb120()]
}

/// The arms with an interval IK of the grasp plane: the OPW arms, a Universal Robots arm (no
/// wrist centre: through its wrist point p5) and a Franka Panda with joint 7 held (through
/// its frame 6).
fn interval_ik_robots() -> Vec<Robot> {
    let ur5 = Robot::from_urdf_file(fixture("ur5.urdf")).unwrap();
    let panda = Robot::from_urdf_file(fixture("panda.urdf")).unwrap();
    vec![puma(), irb120(), ur5, panda]
}

/// A configuration strictly within the robot's limits from unit samples in [0, 1].
fn within_limits(robot: &Robot, u: &[f64; 6]) -> [f64; 6] {
    let l = robot.joint_limits();
    std::array::from_fn(|i| {
        let lo = l.lower[i].max(-std::f64::consts::PI) + 1e-3;
        let hi = l.upper[i].min(std::f64::consts::PI) - 1e-3;
        lo + u[i] * (hi - lo)
    })
}

// FK of the URDF chain against the OPW model.
mod fk {
    use super::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn urdf_chain_equals_opw_model(q in prop::array::uniform6(-6.5f64..6.5)) {
            for robot in robots() {
                let (dp, da) = pose_difference(&robot.fk(&q), &robot.fk_model(&q).unwrap());
                prop_assert!(dp <= 1e-9, "{}: position differs by {dp}", robot.name());
                prop_assert!(da <= 1e-9, "{}: angle differs by {da}", robot.name());
            }
        }
    }

    #[test]
    fn puma_zero_pose_is_the_dh_zero_pose() {
        let robot = puma();
        let flange = robot.fk(&[0.0; 6]);
        // Upper arm along +x (0.4318), forearm up (0.4318 + flange 0.05625), offsets a3, d3.
        let expected = DVec3::new(0.4318 + 0.0203, -0.15005, 0.6718 + 0.4318 + 0.05625);
        assert!((flange.translation - expected).length() < 1e-12);
        let wrist = robot.wrist_centre(&[0.0; 6]).unwrap();
        assert!((wrist - (expected - DVec3::new(0.0, 0.0, 0.05625))).length() < 1e-12);
    }

    #[test]
    fn link_poses_end_at_the_flange() {
        for robot in robots() {
            let q = [0.3, -0.2, 0.4, 1.0, -0.5, 2.0];
            let poses = robot.link_poses(&q);
            let flange = poses[6] * robot.chain().pose_link6_flange();
            let (dp, da) = pose_difference(&flange, &robot.fk(&q));
            assert!(dp < 1e-12 && da < 1e-12);
            assert_eq!(poses[0], DAffine3::IDENTITY);
            // The wrist centre is on the axes of joints 4, 5, 6.
            let (point, gap) = robot.chain().wrist_axes_meeting_point(&q);
            assert!(gap < 1e-9);
            assert!((point - robot.wrist_centre(&q).unwrap()).length() < 1e-9);
        }
    }

    #[test]
    fn parry_cylinders_lie_along_the_urdf_axis() {
        use handey_kinematics::ShapeGeometry;
        let mut cylinders = 0;
        for robot in robots() {
            for shapes in robot.link_collision_shapes() {
                for s in shapes {
                    let parry = s.parry_pose_link_shape();
                    assert!((parry.translation - s.pose_link_shape.translation).length() < 1e-12);
                    if let ShapeGeometry::Cylinder { half_length, .. } = s.geometry {
                        cylinders += 1;
                        let axis = parry.rotation * DVec3::Y;
                        assert!((axis - s.pose_link_shape.matrix3.z_axis).length() < 1e-12);
                        let c = s.shape.as_cylinder().unwrap();
                        assert!((c.half_height - half_length).abs() < 1e-15);
                    }
                }
            }
        }
        assert!(cylinders >= 4);
    }

    #[test]
    fn every_link_has_collision_shapes() {
        for robot in robots() {
            for (i, shapes) in robot.link_collision_shapes().iter().enumerate() {
                assert!(!shapes.is_empty(), "{} link {i}", robot.name());
            }
        }
    }
}

// IK round trips, branches, unreachable poses.
mod ik {
    use super::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn round_trip_finds_the_source_branch(u in prop::array::uniform6(0.0f64..1.0)) {
            for robot in robots() {
                let q = within_limits(&robot, &u);
                let pose = robot.fk(&q);
                let solutions = robot.ik(&pose);
                let branch = robot.branch_of(&q);
                let found = solutions.iter().find(|s| s.branch == branch);
                prop_assert!(found.is_some(), "{}: branch {branch} of {q:?} not found in {solutions:?}", robot.name());
                for s in &solutions {
                    prop_assert!(robot.joint_limits().contains(&s.q));
                    prop_assert_eq!(robot.branch_of(&s.q), s.branch);
                    let (dp, da) = pose_difference(&robot.fk(&s.q), &pose);
                    prop_assert!(dp <= 1e-9 && da <= 1e-9, "{}: {s:?} misses by {dp} m {da} rad", robot.name());
                }
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// The one closed form agrees with rs-opw-kinematics (an independent implementation of
        /// the same model): the same configurations, up to whole turns, within the limits.
        #[test]
        fn ik_agrees_with_rs_opw_kinematics(u in prop::array::uniform6(0.0f64..1.0)) {
            use rs_opw_kinematics::kinematic_traits::Kinematics;
            for (robot, opw) in [(puma(), "puma560.opw.ron"), (irb120(), "irb120.opw.ron")] {
                let text = std::fs::read_to_string(fixture(opw)).unwrap();
                let p = handey_kinematics::OpwParameters::from_ron_str(&text, opw).unwrap();
                let reference = rs_opw_kinematics::kinematics_impl::OPWKinematics::new(
                    rs_opw_kinematics::parameters::opw_kinematics::Parameters {
                        a1: p.a1, a2: p.a2, b: p.b, c1: p.c1, c2: p.c2, c3: p.c3, c4: p.c4,
                        offsets: p.offsets, sign_corrections: p.sign_corrections, dof: 6,
                    });
                let q = within_limits(&robot, &u);
                let pose = robot.fk(&q);
                let rq = DQuat::from_mat3(&pose.matrix3).normalize();
                let rpose = rs_opw_kinematics::pose::Pose::from_parts(
                    rs_opw_kinematics::glam::DVec3::from_array(pose.translation.to_array()),
                    rs_opw_kinematics::glam::DQuat::from_array(rq.to_array()),
                );
                let same = |a: &[f64; 6], b: &[f64; 6]| (0..6).all(|i| {
                    let d = (a[i] - b[i]).rem_euclid(std::f64::consts::TAU);
                    d.min(std::f64::consts::TAU - d) < 1e-7
                });
                let ours = robot.ik(&pose);
                let theirs: Vec<[f64; 6]> = reference
                    .inverse(&rpose)
                    .into_iter()
                    .filter_map(|s| robot.joint_limits().wrap_into(&s))
                    .collect();
                for t in &theirs {
                    prop_assert!(ours.iter().any(|s| same(&s.q, t)),
                        "{}: rs-opw solution {t:?} missing from {ours:?}", robot.name());
                }
                for s in &ours {
                    prop_assert!(theirs.iter().any(|t| same(&s.q, t)),
                        "{}: solution {s:?} not among rs-opw's {theirs:?}", robot.name());
                }
            }
        }
    }

    #[test]
    fn a_path_through_the_wrist_singularity_stays_continuous() {
        // Joint 5 = 0: only joint 4 + joint 6 is determined; `ik_near` keeps joint 4.
        let robot = irb120();
        let q = [0.3, 0.2, -0.4, 0.9, 0.0, -0.5];
        let pose = robot.fk(&q);
        let near = robot.ik_near(&pose, &q);
        let s = near.iter().find(|s| (s.q[3] - q[3]).abs() < 1e-9).unwrap();
        let (dp, da) = pose_difference(&robot.fk(&s.q), &pose);
        assert!(dp < 1e-9 && da < 1e-9, "{dp} {da}");
        assert!((s.q[5] - q[5]).abs() < 1e-9, "{:?}", s.q);
        for s in robot.ik(&pose) {
            let (dp, da) = pose_difference(&robot.fk(&s.q), &pose);
            assert!(dp < 1e-9 && da < 1e-9, "{s:?}: {dp} {da}");
        }
    }

    #[test]
    fn all_eight_branches_without_limits_are_distinct() {
        // A pose well inside the PUMA's reach: every branch that exists has one solution.
        let robot = puma();
        let q = [0.2, 0.6, -1.2, 0.4, 0.7, 0.3];
        let solutions = robot.ik(&robot.fk(&q));
        let mut branches: Vec<u8> = solutions.iter().map(|s| s.branch.index()).collect();
        branches.dedup();
        assert_eq!(branches.len(), solutions.len());
        assert!(solutions.len() >= 2);
    }

    #[test]
    fn unreachable_poses_have_no_solution() {
        for robot in robots() {
            for p in [
                DVec3::new(3.0, 0.0, 0.5),
                DVec3::new(0.0, 0.0, 5.0),
                DVec3::new(-2.0, 1.5, -1.0),
            ] {
                let pose = DAffine3::from_rotation_translation(DQuat::from_rotation_y(0.3), p);
                assert!(robot.ik(&pose).is_empty(), "{} at {p}", robot.name());
            }
            let nan = DAffine3::from_translation(DVec3::new(f64::NAN, 0.0, 0.0));
            assert!(robot.ik(&nan).is_empty());
        }
    }

    #[test]
    fn ik_tool_places_the_gripper() {
        let robot = puma();
        let pose_flange_gripper = DAffine3::from_translation(DVec3::new(0.0, 0.0, 0.12));
        let q = [0.1, 0.4, -0.9, 0.2, 0.8, -0.4];
        let pose_base_gripper = robot.fk(&q) * pose_flange_gripper;
        let solutions = robot.ik_tool(&pose_base_gripper, &pose_flange_gripper);
        assert!(!solutions.is_empty());
        for s in solutions {
            let (dp, da) =
                pose_difference(&(robot.fk(&s.q) * pose_flange_gripper), &pose_base_gripper);
            assert!(dp < 1e-9 && da < 1e-9);
        }
    }

    #[test]
    fn ik_tool_world_accounts_for_the_base_pose() {
        let robot = irb120();
        let pose_world_base = DAffine3::from_rotation_translation(
            DQuat::from_rotation_z(1.1),
            DVec3::new(0.2, -0.5, 0.7),
        );
        let pose_flange_gripper = DAffine3::from_translation(DVec3::new(0.0, 0.0, 0.085));
        let q = [0.3, 0.2, -0.4, 0.5, 0.6, 0.7];
        let pose_world_gripper = pose_world_base * robot.fk(&q) * pose_flange_gripper;
        let solutions =
            robot.ik_tool_world(&pose_world_base, &pose_world_gripper, &pose_flange_gripper);
        assert!(
            solutions
                .iter()
                .any(|s| s.q.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-9))
        );
    }

    #[test]
    fn joint_six_wraps_into_wide_limits() {
        // IRB 120 joint 6 spans ±400°: a solution is returned once, nearest the middle.
        let robot = irb120();
        let q = [0.1, 0.2, -0.3, 0.4, 0.5, 6.0];
        let solutions = robot.ik(&robot.fk(&q));
        let s = solutions
            .iter()
            .find(|s| s.branch == robot.branch_of(&q))
            .unwrap();
        assert!((s.q[5] - (6.0 - std::f64::consts::TAU)).abs() < 1e-9);
    }
}

// Bad input: refused with clear errors.
mod bad_input {
    use super::*;

    fn puma_text() -> String {
        std::fs::read_to_string(fixture("puma560.urdf")).unwrap()
    }

    fn opw_text() -> String {
        std::fs::read_to_string(fixture("puma560.opw.ron")).unwrap()
    }

    fn load(urdf: &str) -> Result<Robot, KinematicsError> {
        Robot::from_urdf_str(urdf, "test.urdf", &opw_text(), "test.opw.ron")
    }

    #[test]
    fn fixtures_load() {
        assert_eq!(load(&puma_text()).unwrap().name(), "puma560");
    }

    /// Found by the fuzz target `urdf_from_str`: two attributes run together with a
    /// colon made urdf-rs's XML layer panic ("No namespace prefix bound"); now a parse error
    /// naming the file (the text is checked as XML before urdf-rs sees it).
    #[test]
    fn malformed_xml_that_panics_the_parser_is_a_parse_error() {
        let text = puma_text();
        let limit = text.find(" effort=\"").unwrap();
        let (head, tail) = text.split_at(limit);
        let tail = tail.replacen("\" velocity=", "\":velocity=", 1);
        let e = handey_kinematics::Chain::from_urdf_str(&format!("{head}{tail}"), "colon.urdf")
            .unwrap_err();
        assert!(matches!(e, KinematicsError::UrdfParse { .. }), "{e}");
        assert!(e.to_string().contains("colon.urdf"), "{e}");
        assert!(
            e.to_string()
                .contains("malformed XML: 71:77 Unexpected token inside opening tag"),
            "{e}"
        );
    }

    #[test]
    fn prismatic_joint_is_refused() {
        let text = puma_text().replacen(
            r#"<joint name="joint3" type="revolute">"#,
            r#"<joint name="joint3" type="prismatic">"#,
            1,
        );
        let err = load(&text).unwrap_err();
        assert!(
            matches!(err, KinematicsError::UnsupportedChain { .. }),
            "{err}"
        );
        assert!(err.to_string().contains("joint3"), "{err}");
    }

    #[test]
    fn five_joints_are_refused() {
        let text = puma_text().replacen(
            r#"<joint name="joint6" type="revolute">"#,
            r#"<joint name="joint6" type="fixed">"#,
            1,
        );
        let err = load(&text).unwrap_err();
        assert!(err.to_string().contains("5 actuated joints"), "{err}");
    }

    #[test]
    fn seven_joints_are_refused() {
        let text = puma_text().replacen(
            "</robot>",
            r#"<link name="link7"/><joint name="joint7" type="revolute"><parent link="link6"/><child link="link7"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#,
            1,
        );
        let err = load(&text).unwrap_err();
        assert!(err.to_string().contains("joint7"), "{err}");
    }

    #[test]
    fn missing_link_is_refused() {
        let text = puma_text().replacen(r#"<child link="link4"/>"#, r#"<child link="link4x"/>"#, 1);
        let err = load(&text).unwrap_err();
        assert!(
            matches!(err, KinematicsError::MissingLink { ref link, .. } if link == "link4x"),
            "{err}"
        );
    }

    #[test]
    fn nan_origin_is_refused() {
        let text = puma_text().replacen(r#"xyz="0 0 0.1718""#, r#"xyz="0 NaN 0.1718""#, 1);
        let err = load(&text).unwrap_err();
        assert!(matches!(err, KinematicsError::BadNumber { .. }), "{err}");
        assert!(err.to_string().contains("joint2"), "{err}");
    }

    #[test]
    fn fixed_side_link_is_folded_not_refused() {
        // URDF trees are accepted (see the urdf module): a fixed side link joins link 3.
        let text = puma_text().replacen(
            "</robot>",
            r#"<link name="extra"><collision><geometry><sphere radius="0.01"/></geometry></collision></link><joint name="j_extra" type="fixed"><parent link="link3"/><child link="extra"/></joint></robot>"#,
            1,
        );
        let robot = load(&text).unwrap();
        assert!(
            robot.link_collision_shapes()[3]
                .iter()
                .any(|s| s.urdf_link == "extra")
        );
    }

    #[test]
    fn wrong_opw_parameters_are_refused_naming_both_files() {
        let opw = opw_text().replacen("c3: 0.4318", "c3: 0.4300", 1);
        let err =
            Robot::from_urdf_str(&puma_text(), "test.urdf", &opw, "test.opw.ron").unwrap_err();
        let message = err.to_string();
        assert!(
            matches!(err, KinematicsError::OpwMismatch { .. }),
            "{message}"
        );
        assert!(
            message.contains("test.urdf") && message.contains("test.opw.ron"),
            "{message}"
        );
    }

    #[test]
    fn no_spherical_wrist_is_refused() {
        // Move joint 6 sideways off the joint-4 axis.
        let text = puma_text().replacen(r#"xyz="0 0 0.05625""#, r#"xyz="0.01 0 0.05625""#, 1);
        let err = load(&text).unwrap_err();
        assert!(
            matches!(err, KinematicsError::NoSphericalWrist { .. }),
            "{err}"
        );
    }
}

// The fast feasibility path used by the tables agrees with the full IK.
mod fast_path {
    use super::*;

    /// The IRB 120 with joints 4 and 6 restricted to less than a full turn.
    fn narrow_irb120() -> Robot {
        let urdf = std::fs::read_to_string(fixture("irb120.urdf")).unwrap();
        let urdf = urdf
            .replacen(
                r#"lower="-6.981317007977318" upper="6.981317007977318""#,
                r#"lower="-2.0" upper="1.5""#,
                1,
            )
            .replacen(
                r#"lower="-2.792526803190927" upper="2.792526803190927""#,
                r#"lower="-1.0" upper="2.5""#,
                1,
            );
        assert!(urdf.contains(r#"lower="-2.0" upper="1.5""#));
        let opw = std::fs::read_to_string(fixture("irb120.opw.ron")).unwrap();
        Robot::from_urdf_str(&urdf, "narrow-irb120.urdf", &opw, "irb120.opw.ron").unwrap()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(128))]
        #[test]
        fn feasible_branches_equals_ik_branches(u in prop::array::uniform6(0.0f64..1.0), v in prop::array::uniform6(-1.0f64..1.0)) {
            for robot in [puma(), irb120(), narrow_irb120()] {
                // A reachable pose, and a perturbed one that may be out of reach or limits.
                let q = within_limits(&robot, &u);
                for pose in [robot.fk(&q), robot.fk(&q) * DAffine3::from_rotation_translation(
                    DQuat::from_scaled_axis(DVec3::new(v[0], v[1], v[2])),
                    DVec3::new(v[3], v[4], v[5]) * 0.3,
                )] {
                    let from_ik = robot.ik(&pose).iter().fold(0u8, |m, s| m | (1 << s.branch.index()));
                    prop_assert_eq!(robot.feasible_branches(&pose), from_ik, "{} at {:?}", robot.name(), pose);
                }
            }
        }
    }
}

// Orientation-range tables: three-valued answers that hold at every sampled pose, the region
// derived from the robot, files and their refusals.
mod tables {
    use super::*;
    use glam::DMat3;
    use handey_kinematics::{
        BranchReach, GraspPlaneReach, Table, TableRegion, TableSettings, ToolSpec,
    };

    fn tool() -> ToolSpec {
        ToolSpec {
            name: "test-gripper".into(),
            fingerprint: "0123456789abcdef".into(),
            source: "fixtures/grippers/parallel-jaw.ron".into(),
            pose_flange_gripper: DAffine3::from_translation(DVec3::new(0.0, 0.0, 0.08)),
        }
    }

    /// A table over the whole reach built in well under a second.
    fn small_settings() -> TableSettings {
        TableSettings {
            cell: 0.15,
            normals: 48,
            theta_bins: 12,
            refine: 0,
        }
    }

    fn small_table(robot: &Robot) -> Table {
        Table::build(robot, &tool(), &small_settings(), |_| {}).unwrap()
    }

    /// Deterministic uniform numbers in [0, 1).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// A random grasp frame (base ← grasp) with its origin in the arm's reach.
    fn random_frame(rng: &mut Rng) -> DAffine3 {
        let axis = DVec3::new(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5).normalize();
        let rot = DMat3::from_quat(DQuat::from_axis_angle(axis, rng.next() * 6.2));
        let r = 0.15 + 0.8 * rng.next();
        let phi = (rng.next() - 0.5) * 6.2;
        let origin = DVec3::new(r * phi.cos(), r * phi.sin(), -0.2 + 1.6 * rng.next());
        DAffine3::from_mat3_translation(rot, origin)
    }

    /// The branch mask of exact IK for grasp configuration (x, y, θ) of a frame.
    fn exact(robot: &Robot, frame: &DAffine3, x: f64, y: f64, theta: f64) -> u8 {
        let (s, c) = theta.sin_cos();
        let g = DAffine3::from_cols(
            DVec3::Z,
            DVec3::new(-s, c, 0.0),
            DVec3::new(-c, -s, 0.0),
            DVec3::new(x, y, 0.0),
        );
        robot
            .ik_tool(&(*frame * g), &tool().pose_flange_gripper)
            .iter()
            .fold(0u8, |m, sol| m | (1 << sol.branch.index()))
    }

    /// Random patches of random grasp planes across the workspace: the table's answer
    /// (joints 2–6 from its entries, joint 1 on the patch) holds at every sampled pose — sure
    /// ⇒ exact IK has the branch, never ⇒ it has not — for both robots; the share of
    /// (patch, branch) the table decides is printed.
    #[test]
    fn table_answers_hold_at_sampled_poses() {
        for robot in robots() {
            let table = small_table(&robot);
            let mut rng = Rng(0x7ab1e ^ robot.fingerprint());
            let (mut decided, mut asked) = (0u64, 0u64);
            for case in 0..400 {
                let frame = random_frame(&mut rng);
                let plane =
                    GraspPlaneReach::new(&robot, frame, &tool().pose_flange_gripper).unwrap();
                let size = [0.004, 0.016, 0.05][case % 3];
                let dt = [0.05, 0.1, 0.3][(case / 3) % 3];
                let (x0, y0, t0) = (
                    (rng.next() - 0.5) * 0.2,
                    (rng.next() - 0.5) * 0.2,
                    rng.next() * 6.2,
                );
                let (x, y, t) = ([x0, x0 + size], [y0, y0 + size], [t0, t0 + dt]);
                let a: BranchReach = table.reach(&plane, x, y, t);
                assert_eq!(a.sure & a.never, 0);
                asked += 8;
                decided += u64::from((a.sure | a.never).count_ones());
                for _ in 0..12 {
                    let m = exact(
                        &robot,
                        &frame,
                        x0 + rng.next() * size,
                        y0 + rng.next() * size,
                        t0 + rng.next() * dt,
                    );
                    assert_eq!(
                        a.sure & !m,
                        0,
                        "{} case {case}: sure {:08b}, exact {m:08b}",
                        robot.name(),
                        a.sure
                    );
                    assert_eq!(
                        a.never & m,
                        0,
                        "{} case {case}: never {:08b}, exact {m:08b}",
                        robot.name(),
                        a.never
                    );
                }
            }
            eprintln!(
                "{}: the small table decides {:.1} % of (patch, branch)",
                robot.name(),
                100.0 * decided as f64 / asked as f64
            );
            assert!(decided > 0);
        }
    }

    /// The interval IK on its own (no table) at random patches: sound at sampled poses, and
    /// small patches are mostly decided.
    #[test]
    fn interval_ik_answers_hold_at_sampled_poses() {
        for robot in interval_ik_robots() {
            let mut rng = Rng(0x1a7 ^ robot.fingerprint());
            let (mut decided, mut asked) = (0u64, 0u64);
            for case in 0..300 {
                let frame = random_frame(&mut rng);
                let plane =
                    GraspPlaneReach::new(&robot, frame, &tool().pose_flange_gripper).unwrap();
                let size = [0.002, 0.01][case % 2];
                let dt = [0.02, 0.1][(case / 2) % 2];
                let (x0, y0, t0) = (rng.next() * 0.1, rng.next() * 0.1, rng.next() * 6.2);
                let a = plane.reach([x0, x0 + size], [y0, y0 + size], [t0, t0 + dt]);
                asked += 8;
                decided += u64::from((a.sure | a.never).count_ones());
                for _ in 0..12 {
                    let m = exact(
                        &robot,
                        &frame,
                        x0 + rng.next() * size,
                        y0 + rng.next() * size,
                        t0 + rng.next() * dt,
                    );
                    assert_eq!(a.sure & !m, 0, "{} case {case}", robot.name());
                    assert_eq!(a.never & m, 0, "{} case {case}", robot.name());
                }
                // The single-configuration disproof agrees with the full IK.
                let m = exact(&robot, &frame, x0, y0, t0);
                assert_eq!(plane.exact_branches(x0, y0, t0), m);
            }
            let share = decided as f64 / asked as f64;
            eprintln!(
                "{}: interval IK decides {:.1} % of small (patch, branch)",
                robot.name(),
                100.0 * share
            );
            assert!(share > 0.8, "{share}");
        }
    }

    /// The region holds every reachable reference point: random configurations within the
    /// limits put the gripper's reference point inside it (and a point beyond it is never
    /// reachable).
    #[test]
    fn region_covers_the_reach() {
        for robot in robots() {
            let region = TableRegion::of(&robot, &tool().pose_flange_gripper).unwrap();
            let mut rng = Rng(5);
            for _ in 0..5000 {
                let u: [f64; 6] = std::array::from_fn(|_| rng.next());
                let q = within_limits(&robot, &u);
                let p = (robot.fk(&q) * tool().pose_flange_gripper).translation;
                let r = p.x.hypot(p.y);
                assert!(
                    r <= region.r_max && p.z >= region.z_min && p.z <= region.z_max,
                    "{}: {p:?} outside {region:?}",
                    robot.name()
                );
            }
        }
    }

    #[test]
    fn save_load_round_trip_and_refusals() {
        let robot = puma();
        let table = small_table(&robot);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.table");
        table.save(&path).unwrap();
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "no temporary files left: {names:?}");
        let loaded = Table::load(&path, &robot, &tool(), Some(&small_settings())).unwrap();
        assert_eq!(loaded.run_count(), table.run_count());
        let [nr, nz] = table.dims();
        for ir in 0..nr {
            for iz in 0..nz {
                for k in (0..48).step_by(7) {
                    for j in 0..12 {
                        assert_eq!(loaded.entry(ir, iz, k, j), table.entry(ir, iz, k, j));
                    }
                }
            }
        }
        // Saving again gives the same bytes.
        let again = dir.path().join("u.table");
        loaded.save(&again).unwrap();
        assert_eq!(
            std::fs::read(&path).unwrap(),
            std::fs::read(&again).unwrap()
        );
        std::fs::remove_file(&again).unwrap();

        // Another robot.
        let err = Table::load(&path, &irb120(), &tool(), None).unwrap_err();
        assert!(
            matches!(err, KinematicsError::TableMismatch { .. }),
            "{err}"
        );
        assert!(err.to_string().contains("handey tables"), "{err}");
        // Another gripper.
        let mut other = tool();
        other.fingerprint = "ffffffffffffffff".into();
        let err = Table::load(&path, &robot, &other, None).unwrap_err();
        assert!(err.to_string().contains("gripper"), "{err}");
        // The same gripper name and fingerprint with another tool transform: another region.
        let mut moved = tool();
        moved.pose_flange_gripper = DAffine3::from_translation(DVec3::new(0.0, 0.0, 0.2));
        let err = Table::load(&path, &robot, &moved, None).unwrap_err();
        assert!(err.to_string().contains("tool transform"), "{err}");
        // Other settings.
        let mut s = small_settings();
        s.normals = 60;
        let err = Table::load(&path, &robot, &tool(), Some(&s)).unwrap_err();
        assert!(err.to_string().contains("settings"), "{err}");
        // An older format (version 2: the same layout, another body hash): named as such,
        // with the command that rebuilds it.
        let text = std::fs::read(&path).unwrap();
        let old =
            String::from_utf8_lossy(&text).replacen("format_version: 3", "format_version: 2", 1);
        let old_path = dir.path().join("old.table");
        std::fs::write(&old_path, old.as_bytes()).unwrap();
        let err = Table::load(&old_path, &robot, &tool(), None).unwrap_err();
        assert!(err.to_string().contains("table format version 2"), "{err}");
        assert!(err.to_string().contains("handey tables --robot"), "{err}");
        // Truncated body.
        std::fs::write(&path, &text[..text.len() - 10]).unwrap();
        let err = Table::load(&path, &robot, &tool(), None).unwrap_err();
        assert!(matches!(err, KinematicsError::TableCorrupt { .. }), "{err}");
        // load_or_build repairs it.
        let rebuilt =
            Table::load_or_build(&path, &robot, &tool(), &small_settings(), |_| {}).unwrap();
        assert_eq!(rebuilt.run_count(), table.run_count());
        assert!(Table::load(&path, &robot, &tool(), None).is_ok());
    }

    #[test]
    fn failed_save_leaves_no_temporary_file() {
        let robot = puma();
        let table = small_table(&robot);
        let dir = tempfile::tempdir().unwrap();
        // The target is a non-empty directory: the final rename fails.
        let path = dir.path().join("occupied");
        std::fs::create_dir(&path).unwrap();
        std::fs::write(path.join("keep"), b"x").unwrap();
        let err = table.save(&path).unwrap_err();
        assert!(matches!(err, KinematicsError::Io { .. }), "{err}");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("occupied")]);
    }

    /// The same settings give the same bytes whatever the thread count.
    #[test]
    fn build_is_deterministic() {
        let robot = irb120();
        let s = small_settings();
        let a = Table::build(&robot, &tool(), &s, |_| {}).unwrap();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let b = pool.install(|| Table::build(&robot, &tool(), &s, |_| {}).unwrap());
        let dir = tempfile::tempdir().unwrap();
        a.save(&dir.path().join("a")).unwrap();
        b.save(&dir.path().join("b")).unwrap();
        assert_eq!(
            std::fs::read(dir.path().join("a")).unwrap(),
            std::fs::read(dir.path().join("b")).unwrap()
        );
        assert!(a.header().counts[0] + a.header().counts[1] > 0);
    }

    #[test]
    fn oversized_settings_are_refused_with_the_figure() {
        let robot = puma();
        let region = TableRegion::of(&robot, &tool().pose_flange_gripper).unwrap();
        TableSettings::default().validate(&region).unwrap();
        let e = TableSettings {
            cell: 0.001,
            ..TableSettings::default()
        }
        .validate(&region)
        .unwrap_err();
        assert!(e.to_string().contains("cell"), "{e}");
        let e = TableSettings {
            normals: 100_000,
            theta_bins: 1024,
            ..TableSettings::default()
        }
        .validate(&region)
        .unwrap_err();
        assert!(matches!(e, KinematicsError::TableTooLarge { .. }), "{e}");
        assert!(e.to_string().contains("GB of memory"), "{e}");
    }
}

// Every branch occurs and round-trips (deterministic sampling over the joint ranges).
mod branches {
    use super::*;

    #[test]
    fn every_branch_round_trips() {
        for robot in robots() {
            let mut seen = [0usize; 8];
            let mut state = 0x1234_5678_9abc_def0u64;
            let mut next = move || {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 11) as f64 / (1u64 << 53) as f64
            };
            for _ in 0..3000 {
                let u: [f64; 6] = std::array::from_fn(|_| next());
                let q = within_limits(&robot, &u);
                let branch = robot.branch_of(&q);
                let pose = robot.fk(&q);
                let solutions = robot.ik(&pose);
                let s = solutions.iter().find(|s| s.branch == branch);
                assert!(s.is_some(), "{}: {branch} of {q:?} lost", robot.name());
                seen[usize::from(branch.index())] += 1;
            }
            assert!(
                seen.iter().all(|&c| c > 0),
                "{}: branches seen {seen:?}",
                robot.name()
            );
        }
    }
}

// Joints 1-3 from a wrist centre (for the armspace crate).
mod arm {
    use super::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn arm_ik_reproduces_the_wrist_centre(u in prop::array::uniform6(0.0f64..1.0)) {
            for robot in robots() {
                let q = within_limits(&robot, &u);
                let wrist = robot.wrist_centre(&q).unwrap();
                prop_assert!((robot.wrist_centre_of_flange(&robot.fk(&q)).unwrap() - wrist).length() < 1e-12);
                let tool = DAffine3::from_translation(DVec3::new(0.0, 0.0, 0.085));
                prop_assert!((robot.wrist_centre_of_gripper(&(robot.fk(&q) * tool), &tool).unwrap() - wrist).length() < 1e-12);
                let arms = robot.arm_ik(wrist).unwrap();
                let b = robot.branch_of(&q);
                let own = arms[b.arm().index()];
                prop_assert!(own.is_some_and(|a| (0..3).all(|i| (a[i] - q[i]).abs() < 1e-9)),
                    "{}: {q:?} (branch {b}) not in {arms:?}", robot.name());
                for (index, a) in arms.iter().enumerate() {
                    let Some(a) = a else { continue };
                    let q2 = [a[0], a[1], a[2], 0.3, -0.7, 1.1];
                    prop_assert!((robot.wrist_centre(&q2).unwrap() - wrist).length() < 1e-9);
                    prop_assert_eq!(robot.branch_of(&q2).arm().index(), index);
                }
            }
        }
    }

    #[test]
    fn far_wrist_centres_have_no_arm_solution() {
        assert_eq!(puma().arm_ik(DVec3::new(2.0, 0.0, 0.7)), Some([None; 4]));
        assert_eq!(puma().arm_ik(DVec3::splat(f64::NAN)), Some([None; 4]));
    }
}
