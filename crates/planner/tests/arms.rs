//! Arms without a spherical wrist (`fixtures/scenes/arms/`): a Universal Robots UR5 and a
//! Franka Panda (joint 7 held) plan the fig6 pick-and-place through the same planner, their
//! reach and arm collisions decided by exact tests at the configurations the search visits;
//! every plan is checked here independently (forward kinematics of the plan's configurations
//! against the grasp poses, handey-gross's collision model along every segment at fine steps).
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use glam::DAffine3;
use handey_gross::{CollisionModel, Resolution};
use handey_kinematics::{
    ArmFamily, KinematicsError, Robot, Table, TableSettings, ToolSpec, UrParameters,
};
use handey_planner::{ArmInputs, PlanOptions, PlanReport, Planner, SegmentName};
use handey_scene::{FeaturePair, Scene};
use handey_world::{Placement as Phase, World};

fn scene_path(name: &str) -> String {
    format!(
        "{}/../../fixtures/scenes/arms/{name}.ron",
        env!("CARGO_MANIFEST_DIR")
    )
}

fn load(name: &str) -> (Scene, Robot) {
    let scene = Scene::load(scene_path(name)).unwrap();
    let robot = Robot::from_urdf_file(&scene.robot.urdf).unwrap();
    (scene, robot)
}

fn plan(scene: &Scene, robot: &Robot, options: PlanOptions) -> PlanReport {
    let inputs = ArmInputs {
        robot,
        table: None,
        arm_collisions: true,
    };
    let outcome = Planner::new(scene, Some(inputs), options).plan().unwrap();
    PlanReport::new(scene, &outcome)
}

fn planned_pair<'s>(scene: &'s Scene, report: &PlanReport) -> &'s FeaturePair {
    let fp = report.feature_pair.as_ref().unwrap();
    scene
        .feature_pairs
        .iter()
        .find(|p| (p.face_a, p.face_b) == (fp.face_a, fp.face_b))
        .unwrap()
}

/// World ← gripper at the plan's grasp at `phase`.
fn grasp_pose(scene: &Scene, report: &PlanReport, phase: Phase) -> DAffine3 {
    let g = report.grasp.unwrap();
    let part = match phase {
        Phase::Pickup => scene.part.pickup.to_affine(),
        _ => scene.part.putdown.to_affine(),
    };
    planned_pair(scene, report)
        .frame
        .pose_world_gripper(&part, g.x, g.y, g.theta)
}

#[test]
fn the_ur5_fixture_is_the_published_ur5() {
    let (_, robot) = load("ur5-fig6");
    assert_eq!(robot.family(), ArmFamily::Ur);
    let p = robot.ur_arm().unwrap().parameters();
    let published = UrParameters::UR5;
    for (got, want) in [
        (p.d1, published.d1),
        (p.a2.abs(), published.a2.abs()),
        (p.a3.abs(), published.a3.abs()),
        (p.d4.abs(), published.d4.abs()),
        (p.d5.abs(), published.d5.abs()),
        (p.d6.abs(), published.d6.abs()),
    ] {
        assert!((got - want).abs() < 1e-12, "{p:?}");
    }
}

#[test]
fn tables_and_wrist_circles_refuse_a_ur_with_what_to_do() {
    let (scene, robot) = load("ur5-fig6");
    let tool = ToolSpec {
        name: "arms-test".to_string(),
        fingerprint: scene.gripper.fingerprint(),
        source: "fixtures/grippers/parallel-jaw.ron".to_string(),
        pose_flange_gripper: scene.gripper.pose_flange_gripper(),
    };
    let err = Table::build(&robot, &tool, &TableSettings::default(), |_| {}).unwrap_err();
    assert!(matches!(err, KinematicsError::NeedsOpw { .. }), "{err}");
    assert!(err.to_string().contains("ur5 is a UR arm"), "{err}");
    let err = handey_armspace::gripper_wrist_offset(&robot, &scene.gripper.pose_flange_gripper())
        .unwrap_err();
    assert!(err.to_string().contains("spherical wrist"), "{err}");
}

#[test]
fn a_ur5_plans_fig6_and_the_plan_holds_up_independently() {
    assert_complete_plan_holds_up("ur5-fig6", ArmFamily::Ur, "elbow_");
}

#[test]
fn a_panda_plans_fig6_and_the_plan_holds_up_independently() {
    assert_complete_plan_holds_up("panda-fig6", ArmFamily::Panda, "wrist_");
}

/// Plans `name` with its robot (of `family`) and checks the complete plan independently: the
/// seven segments, branch names of the family (containing `branch_word`), the grasp
/// configurations reproducing the grasp poses, every segment collision-free.
fn assert_complete_plan_holds_up(name: &str, family: ArmFamily, branch_word: &str) {
    let (scene, robot) = load(name);
    assert_eq!(robot.family(), family);
    let report = plan(&scene, &robot, PlanOptions::default());
    assert!(report.feasible, "{:?}", report.rejected);
    let v = report.verification.as_ref().unwrap();
    assert!(v.passed);
    assert_eq!(v.transit, "verified");
    let names: Vec<&str> = report.segments.iter().map(|s| s.name).collect();
    let expected: Vec<&str> = SegmentName::ALL.iter().map(|n| n.as_str()).collect();
    assert_eq!(names, expected);
    // Branch names are the family's.
    let branches = report.branch.as_ref().unwrap();
    assert!(branches.pickup.contains(branch_word), "{branches:?}");

    // The grasp configurations place the gripper at the grasp (forward kinematics, 1e-9).
    let base = scene.robot.base.to_affine();
    let tool = scene.gripper.pose_flange_gripper();
    let q_of = |segment: &str, last: bool| -> [f64; 6] {
        let s = report.segments.iter().find(|s| s.name == segment).unwrap();
        let q = if last {
            s.configurations.last()
        } else {
            s.configurations.first()
        };
        *q.unwrap()
    };
    for (phase, q) in [
        (Phase::Pickup, q_of("approach", true)),
        (Phase::Putdown, q_of("departure", false)),
    ] {
        let want = grasp_pose(&scene, &report, phase);
        let got = base * robot.fk(&q) * tool;
        let (dp, da) = handey_kinematics::pose_difference(&got, &want);
        // The report rounds joint values to 1e-12 rad.
        assert!(dp < 1e-9 && da < 1e-9, "{phase:?}: {dp} m, {da} rad");
        assert!(robot.joint_limits().contains(&q));
    }

    // Every segment collision-free by handey-gross's model at 2 mrad / 1 mm steps: the empty
    // gripper open among the pickup (putdown) solids; closed on the held part in between.
    let pair = planned_pair(&scene, &report);
    let open = scene.gripper.approach_opening(pair.distance);
    let closed = pair.distance + 2e-6;
    let world = |phase| World::new(&scene, phase).unwrap();
    let empty = |phase| {
        CollisionModel::new(&robot, base, &world(phase))
            .unwrap()
            .with_gripper(&scene.gripper, open)
            .unwrap()
    };
    let pose_gripper_part =
        grasp_pose(&scene, &report, Phase::Pickup).inverse() * scene.part.pickup.to_affine();
    let holding = CollisionModel::new(&robot, base, &world(Phase::Holding))
        .unwrap()
        .with_gripper(&scene.gripper, closed)
        .unwrap()
        .with_held_part(&scene.part.name, &scene.part.solid, tool, pose_gripper_part)
        .unwrap();
    let (at_pickup, at_putdown) = (empty(Phase::Pickup), empty(Phase::Putdown));
    let fine = Resolution {
        max_joint_step: 0.002,
        max_point_step: 0.001,
    };
    for seg in &report.segments {
        let model = match seg.name {
            "to_approach" | "approach" => &at_pickup,
            "lift_off" | "transit" | "set_down" => &holding,
            _ => &at_putdown,
        };
        for w in seg.configurations.windows(2) {
            // The set-down is checked backwards: its resting end is the one left out.
            let (qa, qb) = if seg.name == "set_down" {
                (w[1], w[0])
            } else {
                (w[0], w[1])
            };
            let hit = model.motion_collision(&qa, &qb, &fine);
            assert!(hit.is_none(), "segment {} collides: {hit:?}", seg.name);
        }
    }
}

#[test]
fn a_ur5_grasp_plan_is_the_same_twice() {
    let (scene, robot) = load("ur5-fig6");
    let options = PlanOptions {
        complete_motion: false,
        ..PlanOptions::default()
    };
    let a = handey_planner::to_json(&plan(&scene, &robot, options)).unwrap();
    let b = handey_planner::to_json(&plan(&scene, &robot, options)).unwrap();
    // Timings differ; everything else is the same.
    let strip = |s: &str| -> String {
        s.lines()
            .filter(|l| !l.contains("_ms"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(strip(&a), strip(&b));
}

/// Without wrist circles no raster claims the links free: every unit of every slice, branch
/// and phase is left unsure for the arm (forbidden, counted), so the exact probes' link checks
/// decide, and the kinematic constraint is not evaluated for the rasters (counted unsure).
/// Figure 14's one-branch evaluation still proves the UR's reachable interior (soundness:
/// `tests/kinematic.rs`).
#[test]
fn arms_without_wrist_circles_leave_the_links_to_the_exact_probes() {
    use handey_planner::testing::{GraspPlaneConstraints, RobotConstraints};
    use handey_scanline::Region;
    for name in ["ur5-fig6", "panda-fig6"] {
        let (scene, robot) = load(name);
        assert!(robot.has_interval_ik());
        let pair = &scene.feature_pairs[0];
        let projection = handey_projection::project(&scene, pair).unwrap();
        let frame = projection.frame;
        let poses = [
            scene.part.pickup.to_affine(),
            scene.part.putdown.to_affine(),
        ]
        .map(|p| p * pair.frame.pose_object_grasp);
        let arm = ArmInputs {
            robot: &robot,
            table: None,
            arm_collisions: true,
        };
        let n = scene.resolution.theta_slices as usize;
        let mut c = RobotConstraints::new(&scene, &arm, &projection, poses, n, None);
        let mask = Region::rect(frame.width, frame.height, 3, 4, 40, 30);
        let mut figure_allowed = 0u64;
        for phase in Phase::ENDS {
            for k in [0, n / 3, n - 1] {
                for b in 0..c.branches() {
                    let f = c.kinematic_within(phase, k, b, &mask).unwrap().unwrap();
                    assert_eq!(f, mask, "{name} {phase:?} slice {k} branch {b}");
                    let one = c.kinematic_branch_within(phase, k, b, &mask).unwrap();
                    figure_allowed += mask.difference(&one).area();
                    let links = c.arm_within(phase, k, b, &mask).unwrap().unwrap();
                    assert_eq!(links, mask, "{name} {phase:?} slice {k} branch {b}");
                }
            }
        }
        let units = 2 * 3 * 8 * mask.area();
        assert_eq!(c.links_unsure_units(), units);
        let stats = c.kinematic_stats();
        assert!(stats.unsure_units >= units);
        // (The Panda's reachable units lie elsewhere in this window: its interval IK is
        // measured in `tests/kinematic.rs`.)
        if name == "ur5-fig6" {
            assert!(figure_allowed > 0, "{name}: the interval IK proves nothing");
        }
    }
}
