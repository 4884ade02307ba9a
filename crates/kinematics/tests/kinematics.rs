//! Integration tests of handey-kinematics: URDF loading, FK vs the OPW model, IK round trips,
//! bad input, and the orientation-range tables.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use glam::{DAffine3, DQuat, DVec3};
use handey_kinematics::{KinematicsError, Robot, pose_difference};
use proptest::prelude::*;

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
                let (dp, da) = pose_difference(&robot.fk(&q), &robot.fk_opw(&q).unwrap());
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
        let wrist = robot.wrist_centre(&[0.0; 6]);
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
            assert!((point - robot.wrist_centre(&q)).length() < 1e-9);
        }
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
        assert!(
            matches!(
                err,
                KinematicsError::BadNumber { .. } | KinematicsError::UrdfParse { .. }
            ),
            "{err}"
        );
    }

    #[test]
    fn branching_chain_is_refused() {
        let text = puma_text().replacen(
            "</robot>",
            r#"<link name="extra"/><joint name="j_extra" type="fixed"><parent link="link3"/><child link="extra"/></joint></robot>"#,
            1,
        );
        let err = load(&text).unwrap_err();
        assert!(err.to_string().contains("branches"), "{err}");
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
