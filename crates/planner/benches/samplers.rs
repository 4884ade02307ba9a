//! The grasp planner against the samplers, scene by scene, in one run: per fixture scene
//! (`fixtures/scenes/*.ron` and `arms/`) the grasp plan (`--no-motion`: grasp, approach,
//! departure, verified) beside the first-hit sampler (the same exact checks at the same grid
//! and θ slices, straight 5 cm approach and departure, the pairs in the planner's order, stopping
//! at the first feasible grasp); per infeasible scene (`fixtures/scenes/infeasible/`) the
//! planner's "no plan" beside the exhaustive sampler (every sample of every pair, as certifying
//! "no plan" by sampling takes). Both sides load nothing while timed: scene, robot and table
//! come loaded; each side builds its own worlds and projections.
//!
//! Before divan's table it prints, per scene, both medians from interleaved runs and the ratio
//! sampler / planner (> 1: the planner is faster), with the load average.
//! `cargo bench -p handey-planner --bench samplers`. The default table is built once into
//! `target/handey-bench-tables/`.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;
use std::sync::OnceLock;
use std::time::Instant;

use handey_kinematics::{Robot, Table, TableSettings};
use handey_planner::baseline::{Sampling, sampling_baseline};
use handey_planner::{ArmInputs, ArmModel, PlanOptions, Planner, tool_spec};
use handey_scene::Scene;
use handey_world::{Placement, World};

/// The fixture scenes (relative to `fixtures/scenes/`); the regrasp ones have no single-grasp
/// plan.
const FEASIBLE: &[&str] = &[
    "fig1-stability",
    "fig2-kinematics",
    "fig3-transit",
    "fig4-departure",
    "fig5-joint-limits",
    "fig6-sample",
    "low-table",
    "regrasp-turn-over",
    "regrasp-upside-down",
    "tetrahedron-vertex",
    "arms/ur5-fig6",
    "arms/panda-fig6",
];

/// The scenes without a plan.
const INFEASIBLE: &[&str] = &[
    "infeasible/boxed-in",
    "infeasible/putdown-boxed-in",
    "infeasible/out-of-reach",
];

struct Fixture {
    scene: Scene,
    robot: Robot,
    table: Option<Table>,
}

fn load(name: &str) -> Fixture {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let scene = Scene::load(format!("{root}/fixtures/scenes/{name}.ron")).unwrap();
    let robot = Robot::from_urdf_file(&scene.robot.urdf).unwrap();
    // Arms without a spherical wrist have no table.
    let table = robot.opw_parameters().map(|_| {
        let tool = tool_spec(&scene.gripper, name);
        let settings = TableSettings::default();
        let dir = std::path::PathBuf::from(format!("{root}/target/handey-bench-tables"));
        let path = handey_kinematics::default_table_path(&dir, &robot, &tool, &settings);
        Table::load_or_build(&path, &robot, &tool, &settings, |_| {}).unwrap()
    });
    Fixture {
        scene,
        robot,
        table,
    }
}

fn fixture(name: &str) -> &'static Fixture {
    static ALL: OnceLock<BTreeMap<&'static str, Fixture>> = OnceLock::new();
    ALL.get_or_init(|| {
        FEASIBLE
            .iter()
            .chain(INFEASIBLE)
            .map(|&n| (n, load(n)))
            .collect()
    })
    .get(name)
    .expect("a scene of the lists")
}

/// The grasp plan (no gross motions) with the robot, its table and arm collisions: whether
/// it found a plan.
fn plan(f: &Fixture) -> bool {
    let arm = ArmInputs {
        robot: &f.robot,
        table: f.table.as_ref(),
        arm_collisions: true,
    };
    let options = PlanOptions {
        complete_motion: false,
        ..PlanOptions::default()
    };
    Planner::new(&f.scene, Some(arm), options)
        .plan()
        .unwrap()
        .plan
        .is_some()
}

/// The sampler over the feature pairs in the planner's order: the feasible grasps it found
/// (with [`Sampling::FirstHit`], 1 at the first pair with one).
fn sample(f: &Fixture, sampling: Sampling) -> usize {
    let scene = &f.scene;
    let worlds = [
        World::new(scene, Placement::Pickup).unwrap(),
        World::new(scene, Placement::Putdown).unwrap(),
    ];
    let model = ArmModel {
        robot: &f.robot,
        pose_world_base: scene.robot.base.to_affine(),
        pose_flange_gripper: scene.gripper.pose_flange_gripper(),
    };
    let n = scene.resolution.theta_slices as usize;
    let pairs = Planner::new(scene, None, PlanOptions::default())
        .feature_pairs()
        .unwrap();
    let mut feasible = 0;
    for pair in &pairs {
        let projection = handey_projection::project(scene, pair).unwrap();
        let b = sampling_baseline(
            scene,
            pair,
            &projection,
            &worlds,
            Some(&model),
            n,
            1,
            0.05,
            sampling,
        );
        feasible += b.feasible;
        if sampling == Sampling::FirstHit && b.feasible > 0 {
            break;
        }
    }
    feasible
}

#[divan::bench(args = FEASIBLE, sample_count = 10)]
fn grasp_plan(name: &str) -> bool {
    plan(fixture(name))
}

#[divan::bench(args = FEASIBLE, sample_count = 10)]
fn first_hit_sampler(name: &str) -> usize {
    sample(fixture(name), Sampling::FirstHit)
}

#[divan::bench(args = INFEASIBLE, sample_count = 10)]
fn no_plan(name: &str) -> bool {
    plan(fixture(name))
}

#[divan::bench(args = INFEASIBLE, sample_count = 3)]
fn exhaustive_sampler(name: &str) -> usize {
    sample(fixture(name), Sampling::Exhaustive)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Interleaved medians (ms) of `a` and `b`, `runs` runs each after one warm-up.
fn side_by_side(runs: usize, mut a: impl FnMut(), mut b: impl FnMut()) -> (f64, f64) {
    a();
    b();
    let (mut ta, mut tb) = (Vec::new(), Vec::new());
    for _ in 0..runs {
        let t = Instant::now();
        a();
        ta.push(t.elapsed().as_secs_f64() * 1e3);
        let t = Instant::now();
        b();
        tb.push(t.elapsed().as_secs_f64() * 1e3);
    }
    (median(ta), median(tb))
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

fn main() {
    println!("load average before: {}", load_average());
    println!("| scene | planner (ms) | sampler (ms) | sampler / planner |");
    println!("|---|---|---|---|");
    for &name in FEASIBLE {
        let f = fixture(name);
        // The regrasp fixtures have no single-grasp plan: there the first-hit sampler samples
        // everything, and the comparison is the certificate of "no plan".
        let planned = plan(f);
        let hits = sample(f, Sampling::FirstHit);
        assert_eq!(
            hits,
            usize::from(planned),
            "{name}: planner and sampler agree"
        );
        let (p, s) = side_by_side(
            if planned { 7 } else { 3 },
            || {
                plan(f);
            },
            || {
                sample(f, Sampling::FirstHit);
            },
        );
        let what = if planned {
            "grasp plan vs first hit"
        } else {
            "no single-grasp plan vs first hit (exhaustive)"
        };
        println!("| {name} ({what}) | {p:.2} | {s:.2} | {:.2} |", s / p);
    }
    for &name in INFEASIBLE {
        let f = fixture(name);
        assert!(!plan(f), "{name}: no plan");
        assert_eq!(
            sample(f, Sampling::Exhaustive),
            0,
            "{name}: no feasible sample"
        );
        let (p, s) = side_by_side(
            3,
            || {
                plan(f);
            },
            || {
                sample(f, Sampling::Exhaustive);
            },
        );
        println!(
            "| {name} (no plan vs exhaustive) | {p:.2} | {s:.2} | {:.1} |",
            s / p
        );
    }
    println!("load average after: {}", load_average());
    divan::main();
}
