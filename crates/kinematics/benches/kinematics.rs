//! Benchmarks: FK, IK over all branches, the orientation-range table query and load.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use divan::black_box;
use glam::DAffine3;
use handey_kinematics::Robot;

fn main() {
    divan::main();
}

fn puma() -> Robot {
    Robot::from_urdf_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/robots/puma560.urdf"
    ))
    .unwrap()
}

/// Reachable flange poses from deterministic configurations.
fn poses(robot: &Robot) -> Vec<DAffine3> {
    (0..64)
        .map(|i| {
            let t = i as f64 * 0.37;
            robot.fk(&[
                0.8 * t.sin(),
                0.6 + 0.5 * (1.3 * t).cos(),
                -1.0 + 0.4 * (0.7 * t).sin(),
                1.2 * (0.9 * t).cos(),
                0.3 + 0.8 * (1.1 * t).sin(),
                2.0 * (0.5 * t).sin(),
            ])
        })
        .collect()
}

#[divan::bench]
fn fk_flange(bencher: divan::Bencher) {
    let robot = puma();
    let q = [0.1, 0.5, -0.4, 0.3, 0.6, -0.2];
    bencher.bench(|| robot.fk(black_box(&q)));
}

#[divan::bench]
fn link_poses(bencher: divan::Bencher) {
    let robot = puma();
    let q = [0.1, 0.5, -0.4, 0.3, 0.6, -0.2];
    bencher.bench(|| robot.link_poses(black_box(&q)));
}

/// All branches for one pose (the figure compared with the 5 µs target).
#[divan::bench]
fn ik_all_branches(bencher: divan::Bencher) {
    let robot = puma();
    let poses = poses(&robot);
    let mut i = 0;
    bencher.bench_local(|| {
        i = (i + 1) % poses.len();
        robot.ik(black_box(&poses[i]))
    });
}

/// The fast all-branch feasibility mask used to build tables.
#[divan::bench]
fn feasible_branches(bencher: divan::Bencher) {
    let robot = puma();
    let poses = poses(&robot);
    let mut i = 0;
    bencher.bench_local(|| {
        i = (i + 1) % poses.len();
        robot.feasible_branches(black_box(&poses[i]))
    });
}

/// One table query: region, nearest normal, θ ranges converted to the grasp frame.
fn bench_tool() -> DAffine3 {
    DAffine3::from_translation(glam::DVec3::new(0.0, 0.0, 0.08))
}

/// The bench tool as the tables see it.
fn bench_tool_spec() -> handey_kinematics::ToolSpec {
    handey_kinematics::ToolSpec {
        name: "bench".into(),
        fingerprint: "bench".into(),
        source: "bench".into(),
        pose_flange_gripper: bench_tool(),
    }
}

/// A grasp frame and a patch of it: x, y and θ ranges.
type Patch = (DAffine3, [f64; 2], [f64; 2], [f64; 2]);

/// Grasp frames across the workspace and 2 mm × one-of-64-slices patches in them.
fn patches() -> Vec<Patch> {
    use glam::{DQuat, DVec3};
    (0..64)
        .map(|i| {
            let t = i as f64 * 0.61;
            let rot = DQuat::from_axis_angle(
                DVec3::new(t.cos(), t.sin(), (1.7 * t).sin()).normalize(),
                t,
            );
            let origin = DVec3::new(
                0.35 + 0.2 * (0.3 * t).sin().abs(),
                -0.15 + 0.2 * (0.7 * t).cos().abs(),
                0.4,
            );
            let th = (i as f64 * 0.37) % 6.0;
            let step = std::f64::consts::TAU / 64.0;
            (
                DAffine3::from_rotation_translation(rot, origin),
                [0.0, 0.002],
                [0.0, 0.002],
                [th, th + step],
            )
        })
        .collect()
}

/// One interval-IK evaluation of a 2 mm cell × one θ slice (of 64), all branches.
#[divan::bench]
fn interval_ik_patch(bencher: divan::Bencher) {
    use handey_kinematics::GraspPlaneReach;
    let robot = puma();
    let tool = bench_tool();
    let planes: Vec<_> = patches()
        .into_iter()
        .map(|(f, x, y, t)| (GraspPlaneReach::new(&robot, f, &tool).unwrap(), x, y, t))
        .collect();
    let mut i = 0;
    bencher.bench_local(|| {
        i = (i + 1) % planes.len();
        let (p, x, y, t) = &planes[i];
        p.reach(black_box(*x), black_box(*y), black_box(*t))
    });
}

/// One table query of a 16 mm square × one θ slice (of 64), joint 1 included (a small table:
/// the query's cost does not depend on the table's size).
#[divan::bench]
fn table_query(bencher: divan::Bencher) {
    use handey_kinematics::{GraspPlaneReach, Table, TableSettings};
    let robot = puma();
    let tool = bench_tool_spec();
    let settings = TableSettings {
        cell: 0.1,
        normals: 128,
        theta_bins: 32,
        refine: 0,
    };
    let table = Table::build(&robot, &tool, &settings, |_| {}).unwrap();
    let planes: Vec<_> = patches()
        .into_iter()
        .map(|(f, _, _, t)| {
            (
                GraspPlaneReach::new(&robot, f, &tool.pose_flange_gripper).unwrap(),
                [0.0, 0.016],
                [0.0, 0.016],
                t,
            )
        })
        .collect();
    let mut i = 0;
    bencher.bench_local(|| {
        i = (i + 1) % planes.len();
        let (p, x, y, t) = &planes[i];
        table.reach(p, black_box(*x), black_box(*y), black_box(*t))
    });
}

/// `Table::load` of a default-settings PUMA table (built once and saved to a temporary folder):
/// what a plan pays before its first table query (read, checks, hash, decode, index).
#[divan::bench(sample_count = 40, sample_size = 1)]
fn table_load(bencher: divan::Bencher) {
    use handey_kinematics::{Table, TableSettings};
    let robot = puma();
    let tool = bench_tool_spec();
    let settings = TableSettings::default();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("default.table");
    Table::build(&robot, &tool, &settings, |_| {})
        .unwrap()
        .save(&path)
        .unwrap();
    eprintln!(
        "table_load: {} bytes",
        std::fs::metadata(&path).unwrap().len()
    );
    bencher.bench_local(|| Table::load(black_box(&path), &robot, &tool, Some(&settings)).unwrap());
}
