//! The fig6 problem planned by each arm family, side by side in one run: the PUMA 560 (OPW: its
//! orientation-range table, interval IK and wrist-circle arm constraint), the UR5 of
//! `fixtures/scenes/arms/ur5-fig6.ron` and the Panda of `panda-fig6.ron` (no spherical wrist:
//! reach and arm collisions by exact probes). Grasp plan only (`--no-motion`), arm collisions on; then the complete plans.
//! `cargo bench -p handey-planner --bench arms`. The PUMA's table is built once (default
//! settings) into `target/handey-bench-tables/`.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::sync::OnceLock;

use handey_kinematics::{ArmFamily, Robot, Table, TableSettings};
use handey_planner::{ArmInputs, PlanOptions, Planner, tool_spec};
use handey_scene::Scene;

const ARMS: [&str; 3] = ["puma560", "ur5", "panda"];

struct Fixture {
    scene: Scene,
    robot: Robot,
    table: Option<Table>,
}

fn load(path: &str) -> Fixture {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let scene = Scene::load(format!("{root}/fixtures/scenes/{path}.ron")).unwrap();
    let robot = Robot::from_urdf_file(&scene.robot.urdf).unwrap();
    let table = (robot.family() == ArmFamily::Opw).then(|| {
        let tool = tool_spec(&scene.gripper, path);
        let settings = TableSettings::default();
        let dir = std::path::PathBuf::from(format!("{root}/target/handey-bench-tables"));
        let file = handey_kinematics::default_table_path(&dir, &robot, &tool, &settings);
        Table::load_or_build(&file, &robot, &tool, &settings, |_| {}).unwrap()
    });
    Fixture {
        scene,
        robot,
        table,
    }
}

fn fixture(arm: &str) -> &'static Fixture {
    static PUMA: OnceLock<Fixture> = OnceLock::new();
    static UR5: OnceLock<Fixture> = OnceLock::new();
    static PANDA: OnceLock<Fixture> = OnceLock::new();
    match arm {
        "puma560" => PUMA.get_or_init(|| load("fig6-sample")),
        "panda" => PANDA.get_or_init(|| load("arms/panda-fig6")),
        _ => UR5.get_or_init(|| load("arms/ur5-fig6")),
    }
}

/// The plan of `arm`'s fixture, arm collisions on.
fn outcome(arm: &str, complete_motion: bool) -> handey_planner::PlanOutcome {
    let f = fixture(arm);
    let inputs = ArmInputs {
        robot: &f.robot,
        table: f.table.as_ref(),
        arm_collisions: true,
    };
    let options = PlanOptions {
        complete_motion,
        ..PlanOptions::default()
    };
    Planner::new(&f.scene, Some(inputs), options)
        .plan()
        .unwrap()
}

fn plan(arm: &str, complete_motion: bool) -> bool {
    outcome(arm, complete_motion).plan.is_some()
}

fn main() {
    // What each arm's grasp plan did, printed next to the timings.
    for arm in ARMS {
        let f = fixture(arm);
        let out = outcome(arm, false);
        let c = &out.counts;
        println!(
            "{arm} ({}): plan {}, {} exact probes, {} candidates verified",
            f.robot.family(),
            out.plan.is_some(),
            c.exact_probes,
            c.candidates_verified
        );
    }
    divan::main();
}

/// The grasp plan (grasp, approach and departure, verified), arm collisions on.
#[divan::bench(sample_count = 20, args = ARMS)]
fn grasp_plan(arm: &str) -> bool {
    plan(arm, false)
}

/// The complete pick-and-place plan (gross motions, lift-off and set-down).
#[divan::bench(sample_count = 10, args = ARMS)]
fn complete_plan(arm: &str) -> bool {
    plan(arm, true)
}
