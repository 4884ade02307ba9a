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
