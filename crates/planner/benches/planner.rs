//! End-to-end planning benchmarks on fig6-sample (2 mm cells, 64 θ slices): the grasp plan and
//! the complete pick-and-place plan (five segments plus lift-off and set-down) with the robot
//! and its table loaded, the full C-space (all slices, both phases), and the sampling
//! baseline on the same grid, side by side. `cargo bench -p handey-planner --bench planner`.
//! The table is built once (default settings) into `target/handey-bench-tables/`.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::sync::OnceLock;

use handey_kinematics::{Robot, Table, TableSettings};
use handey_planner::baseline::{Sampling, sampling_baseline};
use handey_planner::{ArmInputs, ArmModel, PlanOptions, Planner, tool_spec};
use handey_scene::Scene;
use handey_world::{Placement, World};

struct Fixture {
    scene: Scene,
    robot: Robot,
    table: Table,
}

/// A fixture scene with its robot and the default table for its gripper (built once into
/// `target/handey-bench-tables/`).
fn load_fixture(name: &str) -> Fixture {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let scene = Scene::load(format!("{root}/fixtures/scenes/{name}.ron")).unwrap();
    let robot = Robot::from_urdf_file(&scene.robot.urdf).unwrap();
    let tool = tool_spec(&scene.gripper, name);
    let settings = TableSettings::default();
    let dir = std::path::PathBuf::from(format!("{root}/target/handey-bench-tables"));
    let path = handey_kinematics::default_table_path(&dir, &robot, &tool, &settings);
    let table = Table::load_or_build(&path, &robot, &tool, &settings, |_| {}).unwrap();
    Fixture {
        scene,
        robot,
        table,
    }
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let mut f = load_fixture("fig6-sample");
        f.scene.resolution.cell = 0.002;
        f.scene.resolution.theta_slices = 64;
        f
    })
}

/// regrasp-turn-over (no single grasp works, one regrasp does) with the same robot and its
/// default table for the fixture's gripper.
fn turn_over() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| load_fixture("regrasp-turn-over"))
}

fn arm(f: &Fixture, arm_collisions: bool) -> ArmInputs<'_> {
    ArmInputs {
        robot: &f.robot,
        table: Some(&f.table),
        arm_collisions,
    }
}

fn main() {
    let f = fixture();
    // A one-off report of what each method finds, printed next to the timings.
    let planner = Planner::new(&f.scene, Some(arm(f, true)), PlanOptions::default());
    let out = planner.plan().unwrap();
    let pair = planner.feature_pairs().unwrap().remove(0);
    let n = f.scene.resolution.theta_slices as usize;
    // Grasp (cell, slice) pairs free at both ends in some branch, per set of constraints.
    let count = |arm_inputs: Option<ArmInputs<'_>>| -> u64 {
        let dump = Planner::new(&f.scene, arm_inputs, PlanOptions::default())
            .cspace_dump(&pair)
            .unwrap();
        (0..n)
            .map(|k| {
                dump.projection
                    .grasp_candidates
                    .difference(&dump.full[0][k])
                    .difference(&dump.full[1][k])
                    .area()
            })
            .sum()
    };
    let grasps = format!(
        "gripper only {}, + kinematic table {}, + arm collisions {}",
        count(None),
        count(Some(arm(f, false))),
        count(Some(arm(f, true)))
    );
    let dump = planner.cspace_dump(&pair).unwrap();
    let worlds = [
        World::new(&f.scene, Placement::Pickup).unwrap(),
        World::new(&f.scene, Placement::Putdown).unwrap(),
    ];
    let model = ArmModel {
        robot: &f.robot,
        pose_world_base: f.scene.robot.base.to_affine(),
        pose_flange_gripper: f.scene.gripper.pose_flange_gripper(),
    };
    let b = sampling_baseline(
        &f.scene,
        &pair,
        &dump.projection,
        &worlds,
        Some(&model),
        n,
        1,
        0.05,
        Sampling::Exhaustive,
    );
    println!(
        "fig6-sample, pair {}-{}: planner feasible = {}, grasp (cell, slice) free at both ends: {grasps}; \
         baseline sampled {} grasps, {} valid at both ends, {} with straight approach and departure",
        pair.face_a,
        pair.face_b,
        out.plan.is_some(),
        b.sampled,
        b.grasp_ok,
        b.feasible
    );
    divan::main();
}

/// The grasp plan only (the paper's planner: grasp, approach and departure, verified) with the
/// robot, its table and arm collisions.
#[divan::bench(sample_count = 20)]
fn plan_end_to_end() -> bool {
    let f = fixture();
    Planner::new(&f.scene, Some(arm(f, true)), grasp_only())
        .plan()
        .unwrap()
        .plan
        .is_some()
}

/// The complete pick-and-place plan (the README's main job): the grasp plan plus the three
/// gross motions, lift-off and set-down, every segment checked independently. Divan runs it
/// on one thread; the planner itself is single-threaded.
#[divan::bench(sample_count = 20)]
fn complete_plan() -> usize {
    let f = fixture();
    let outcome = Planner::new(&f.scene, Some(arm(f, true)), PlanOptions::default())
        .plan()
        .unwrap();
    outcome.plan.map_or(0, |p| p.segments.len())
}

/// The same complete plan with the gross planner's previous motion check, the dense sampled one
/// ([`handey_gross::MotionCheck::Sampled`] at its default resolution, shortcut pieces checked
/// again): the baseline of `complete_plan`, side by side in the same run.
#[divan::bench(sample_count = 20)]
fn complete_plan_sampled_checks() -> usize {
    let f = fixture();
    let mut options = PlanOptions::default();
    options.motion.gross.check = handey_gross::MotionCheck::Sampled;
    let outcome = Planner::new(&f.scene, Some(arm(f, true)), options)
        .plan()
        .unwrap();
    outcome.plan.map_or(0, |p| p.segments.len())
}

/// The one-regrasp plan of regrasp-turn-over, complete motion of both legs included (the
/// single-grasp attempt, the search over intermediate placements, the chain planned again).
#[divan::bench(sample_count = 5)]
fn regrasp_turn_over() -> usize {
    let f = turn_over();
    let out = handey_planner::regrasp::plan_with_regrasps(
        &f.scene,
        Some(arm(f, true)),
        &PlanOptions::default(),
        &handey_planner::regrasp::RegraspOptions::default(),
    )
    .unwrap();
    assert_eq!(out.regrasps(), Some(1));
    out.legs.len()
}

fn grasp_only() -> PlanOptions {
    PlanOptions {
        complete_motion: false,
        ..PlanOptions::default()
    }
}

/// The grasp plan without the arm-collision constraint (kinematic table only).
#[divan::bench(sample_count = 20)]
fn plan_without_arm_collisions() -> bool {
    let f = fixture();
    Planner::new(&f.scene, Some(arm(f, false)), grasp_only())
        .plan()
        .unwrap()
        .plan
        .is_some()
}

/// The plan for the gripper alone.
#[divan::bench(sample_count = 20)]
fn plan_gripper_only() -> bool {
    let f = fixture();
    Planner::new(&f.scene, None, PlanOptions::default())
        .plan()
        .unwrap()
        .plan
        .is_some()
}

/// The full C-space of the best pair: all θ slices, both phases, every branch's constraints.
#[divan::bench(sample_count = 10, args = [false, true])]
fn full_cspace(arm_collisions: bool) -> usize {
    let f = fixture();
    let planner = Planner::new(
        &f.scene,
        Some(arm(f, arm_collisions)),
        PlanOptions::default(),
    );
    let pair = planner.feature_pairs().unwrap().remove(0);
    planner.full_cspace(&pair).unwrap().full[0].len()
}

/// The gripper part of the full C-space alone: every slice, both phases.
#[divan::bench(sample_count = 10)]
fn full_cspace_gripper_only() -> usize {
    let f = fixture();
    let planner = Planner::new(&f.scene, None, PlanOptions::default());
    let pair = planner.feature_pairs().unwrap().remove(0);
    planner.full_cspace(&pair).unwrap().full[0].len()
}

/// The sampling baseline on the same grid and slices (IK and parry at both ends, straight
/// approach and departure of 5 cm checked every millimetre): every sample, as certifying
/// "no plan" needs.
#[divan::bench(sample_count = 3)]
fn sampling_baseline_same_grid() -> usize {
    sampler(Sampling::Exhaustive)
}

/// The same sampler stopping at its first feasible grasp (no stability order, no verification
/// of the path between samples): the fastest a sampler can say "a plan exists".
#[divan::bench(sample_count = 10)]
fn first_hit_sampler_same_grid() -> usize {
    sampler(Sampling::FirstHit)
}

fn sampler(sampling: Sampling) -> usize {
    let f = fixture();
    let planner = Planner::new(&f.scene, None, PlanOptions::default());
    let pair = planner.feature_pairs().unwrap().remove(0);
    let projection = handey_projection::project(&f.scene, &pair).unwrap();
    let worlds = [
        World::new(&f.scene, Placement::Pickup).unwrap(),
        World::new(&f.scene, Placement::Putdown).unwrap(),
    ];
    let model = ArmModel {
        robot: &f.robot,
        pose_world_base: f.scene.robot.base.to_affine(),
        pose_flange_gripper: f.scene.gripper.pose_flange_gripper(),
    };
    let n = f.scene.resolution.theta_slices as usize;
    sampling_baseline(
        &f.scene,
        &pair,
        &projection,
        &worlds,
        Some(&model),
        n,
        1,
        0.05,
        sampling,
    )
    .feasible
}
