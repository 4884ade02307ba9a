//! Benchmarks: FK, IK over all branches, and the orientation-range table query.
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
#[divan::bench]
fn table_query(bencher: divan::Bencher) {
    use glam::DVec3;
    use handey_kinematics::{Table, TableSettings, ToolSpec};
    let robot = puma();
    let tool = ToolSpec {
        name: "bench".into(),
        fingerprint: "bench".into(),
        source: "bench".into(),
        pose_flange_gripper: DAffine3::from_translation(DVec3::new(0.0, 0.0, 0.085)),
    };
    // The default layout (512 normals, 128 θ samples) over a smaller box, to keep setup short.
    let settings = TableSettings {
        region_min: [0.3, -0.2, 0.3],
        region_max: [0.6, 0.1, 0.5],
        ..TableSettings::default()
    };
    let table = Table::build(&robot, &tool, &settings, |_| {}).unwrap();
    let queries: Vec<(DVec3, DVec3, DVec3)> = (0..64)
        .map(|i| {
            let t = i as f64 * 0.61;
            let n = DVec3::new(t.cos(), t.sin(), (1.7 * t).sin()).normalize();
            let u = n.any_orthonormal_vector();
            let p = DVec3::new(
                0.35 + 0.2 * (0.3 * t).sin().abs(),
                -0.15 + 0.2 * (0.7 * t).cos().abs(),
                0.4,
            );
            (p, n, u)
        })
        .collect();
    let mut i = 0;
    bencher.bench_local(|| {
        i = (i + 1) % queries.len();
        let (p, n, u) = queries[i];
        table.query_base_point(black_box(p), black_box(n), black_box(u))
    });
}
