//! The infeasible scenes (`fixtures/scenes/infeasible/`): the planner answers "no plan" with
//! the true cause of every pair, checked against an independent brute force over the same
//! grid (every grasp-candidate cell at every θ slice centre, the gripper's boxes against the
//! solids with parry and the IK of each end), and without probing what it proved.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::sync::OnceLock;

use glam::DAffine3;
use handey_kinematics::{Robot, Table};

mod common;
use common::small_table;
use handey_planner::baseline::{Sampling, sampling_baseline};
use handey_planner::{ArmInputs, ArmModel, PlanOptions, PlanOutcome, Planner, Stage, slice_centre};
use handey_projection::project;
use handey_scene::{GripperPart, Scene};
use handey_world::{Placement, World};

fn load(name: &str) -> Scene {
    let path = format!(
        "{}/../../fixtures/scenes/infeasible/{name}.ron",
        env!("CARGO_MANIFEST_DIR")
    );
    Scene::load(path).unwrap()
}

struct Arm {
    robot: Robot,
    table: Table,
}

/// The robot and a small orientation-range table (the kinematic constraint is exact at the
/// planner's resolution whatever the table).
fn arm() -> &'static Arm {
    static ARM: OnceLock<Arm> = OnceLock::new();
    ARM.get_or_init(|| {
        let scene = load("boxed-in");
        let robot = Robot::from_urdf_file(&scene.robot.urdf).unwrap();
        let table = small_table(&robot, &scene);
        Arm { robot, table }
    })
}

fn plan(scene: &Scene) -> PlanOutcome {
    let a = arm();
    let inputs = ArmInputs {
        robot: &a.robot,
        table: Some(&a.table),
        arm_collisions: true,
    };
    Planner::new(scene, Some(inputs), PlanOptions::default())
        .plan()
        .unwrap()
}

/// What the brute force finds per end over one pair's grasp-candidate cells × slice
/// centres: samples whose gripper (open by the clearance) is free, and of those, samples
/// with an IK solution within the joint limits.
#[derive(Debug, Default)]
struct Brute {
    samples: usize,
    free: [usize; 2],
    reachable: [usize; 2],
}

impl Brute {
    /// The first check that fails everywhere, in the planner's order (the gripper at pickup,
    /// at putdown, then the reach at pickup, at putdown), if one does.
    fn cause(&self) -> Option<Stage> {
        if self.free[0] == 0 {
            Some(Stage::GripperCollisionAtPickup)
        } else if self.free[1] == 0 {
            Some(Stage::GripperCollisionAtPutdown)
        } else if self.reachable[0] == 0 {
            Some(Stage::KinematicallyInfeasibleAtPickup)
        } else if self.reachable[1] == 0 {
            Some(Stage::KinematicallyInfeasibleAtPutdown)
        } else {
            None
        }
    }
}

/// [`Brute`] per feature pair of `scene`.
fn brute_force(scene: &Scene) -> Vec<Brute> {
    let robot = &arm().robot;
    let worlds = [
        World::new(scene, Placement::Pickup).unwrap(),
        World::new(scene, Placement::Putdown).unwrap(),
    ];
    let parts = [
        scene.part.pickup.to_affine(),
        scene.part.putdown.to_affine(),
    ];
    let pose_world_base = scene.robot.base.to_affine();
    let tool = scene.gripper.pose_flange_gripper();
    let n = scene.resolution.theta_slices as usize;
    let mut all = Vec::new();
    for pair in &scene.feature_pairs {
        let mut out = Brute::default();
        let projection = project(scene, pair).unwrap();
        let opening = scene.gripper.approach_opening(pair.distance);
        for (j, a, b) in projection.grasp_candidates.runs() {
            for i in a..b {
                let c = projection.frame.cell_center(i64::from(i), i64::from(j));
                for k in 0..n {
                    out.samples += 1;
                    for end in 0..2 {
                        let pose: DAffine3 = pair.frame.pose_world_gripper(
                            &parts[end],
                            c[0],
                            c[1],
                            slice_centre(k, n),
                        );
                        let free = GripperPart::ALL.iter().all(|p| {
                            let bx = scene.gripper.part_box(*p, opening);
                            worlds[end]
                                .box_hit(
                                    &(pose * DAffine3::from_translation(bx.centre)),
                                    bx.half_extents,
                                )
                                .is_none()
                        });
                        if free {
                            out.free[end] += 1;
                            let base_gripper = pose_world_base.inverse() * pose;
                            if !robot.ik_tool(&base_gripper, &tool).is_empty() {
                                out.reachable[end] += 1;
                            }
                        }
                    }
                }
            }
        }
        all.push(out);
    }
    all
}

/// The exhaustive sampler of the benchmarks finds no feasible grasp in any pair either.
fn sampler_finds_nothing(scene: &Scene) {
    let a = arm();
    let worlds = [
        World::new(scene, Placement::Pickup).unwrap(),
        World::new(scene, Placement::Putdown).unwrap(),
    ];
    let model = ArmModel {
        robot: &a.robot,
        pose_world_base: scene.robot.base.to_affine(),
        pose_flange_gripper: scene.gripper.pose_flange_gripper(),
    };
    let n = scene.resolution.theta_slices as usize;
    for pair in &scene.feature_pairs {
        let projection = project(scene, pair).unwrap();
        let b = sampling_baseline(
            scene,
            pair,
            &projection,
            &worlds,
            Some(&model),
            n,
            1,
            0.05,
            Sampling::Exhaustive,
        );
        assert!(b.sampled > 0, "{}: {b:?}", scene.name);
        assert_eq!(b.grasp_ok, 0, "{}: {b:?}", scene.name);
    }
}

fn assert_no_plan(scene: &Scene, out: &PlanOutcome) -> Vec<Stage> {
    assert!(out.plan.is_none(), "{}", scene.name);
    assert_eq!(out.pairs.len(), scene.feature_pairs.len(), "{}", scene.name);
    let brute = brute_force(scene);
    for (p, b) in out.pairs.iter().zip(&brute) {
        assert!(b.samples > 100, "{b:?}");
        assert_eq!(
            Some(p.stage),
            b.cause(),
            "{} pair {}-{}: {} ({b:?})",
            scene.name,
            p.pair.face_a,
            p.pair.face_b,
            p.reason
        );
    }
    // Proven for every resolution: not probed, not refined.
    assert_eq!(out.counts.exact_probes, 0, "{}", scene.name);
    for p in &out.pairs {
        assert!(
            p.proven,
            "{} pair {}-{}",
            scene.name, p.pair.face_a, p.pair.face_b
        );
        assert_eq!(p.resolution, scene.resolution, "{}", scene.name);
    }
    sampler_finds_nothing(scene);
    out.pairs.iter().map(|p| p.stage).collect()
}

/// The stages of the pairs: the side faces' pairs (x and y) fail as named, the z faces' pair
/// (the bottom face on the table) on the gripper at pickup.
fn expect(stages: &[Stage], sides: Stage) {
    assert_eq!(
        stages,
        [sides, sides, Stage::GripperCollisionAtPickup],
        "pairs (0, 1), (2, 3), (4, 5)"
    );
}

#[test]
fn boxed_in_fails_on_the_gripper_at_pickup() {
    let scene = load("boxed-in");
    let stages = assert_no_plan(&scene, &plan(&scene));
    expect(&stages, Stage::GripperCollisionAtPickup);
}

#[test]
fn putdown_boxed_in_fails_on_the_gripper_at_putdown() {
    let scene = load("putdown-boxed-in");
    let stages = assert_no_plan(&scene, &plan(&scene));
    expect(&stages, Stage::GripperCollisionAtPutdown);
}

#[test]
fn out_of_reach_is_kinematically_infeasible_at_putdown() {
    let scene = load("out-of-reach");
    let out = plan(&scene);
    let stages = assert_no_plan(&scene, &out);
    expect(&stages, Stage::KinematicallyInfeasibleAtPutdown);
    for p in out
        .pairs
        .iter()
        .filter(|p| p.stage == Stage::KinematicallyInfeasibleAtPutdown)
    {
        assert!(
            p.reason.contains("out of reach: the wrist centre is"),
            "pair {}-{}: {}",
            p.pair.face_a,
            p.pair.face_b,
            p.reason
        );
    }
}
