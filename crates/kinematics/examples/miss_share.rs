//! Reports the share of IK-feasible (θ, branch) samples a table misses, at its sample points.
//!
//! `cargo run --release -p handey-kinematics --example miss_share -- [region_cell]`
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use glam::{DAffine3, DMat3, DVec3};
use handey_kinematics::{Branch, Robot, Table, TableSettings, ToolSpec};

fn main() {
    let cell: f64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(0.1);
    let robot = Robot::from_urdf_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/robots/puma560.urdf"
    ))
    .unwrap();
    let tool = ToolSpec {
        name: "parallel-jaw".into(),
        fingerprint: "example".into(),
        source: "fixtures/grippers/parallel-jaw.ron".into(),
        pose_flange_gripper: DAffine3::from_translation(DVec3::new(0.0, 0.0, 0.085)),
    };
    // A 0.2 m cube in the middle of the default box, default normals and θ samples.
    let settings = TableSettings {
        region_min: [0.4, -0.1, 0.35],
        region_max: [0.6, 0.1, 0.55],
        region_cell: cell,
        ..TableSettings::default()
    };
    let table = Table::build(&robot, &tool, &settings, |_| {}).unwrap();
    let fine = 4 * settings.theta_samples as usize;
    let (mut feasible, mut missed) = (0u64, 0u64);
    for r in 0..table.region_count() {
        for (k, &n) in table.normals().iter().enumerate().step_by(5) {
            let u = handey_kinematics::reference_axis(n);
            let stored = table.stored_ranges(r, k);
            for p in table.region_sample_points(r) {
                for j in 0..fine {
                    let theta = j as f64 * std::f64::consts::TAU / fine as f64;
                    let towards_flange = theta.cos() * u + theta.sin() * n.cross(u);
                    let z = -towards_flange;
                    let g = DAffine3::from_mat3_translation(DMat3::from_cols(n, z.cross(n), z), p);
                    let mask = robot.feasible_branches(&(g * tool.pose_flange_gripper.inverse()));
                    for b in Branch::ALL {
                        if mask & (1 << b.index()) != 0 {
                            feasible += 1;
                            missed += u64::from(!stored.contains(b, theta));
                        }
                    }
                }
            }
        }
    }
    println!(
        "cell {cell} m: {missed} of {feasible} feasible (θ, branch) samples missed = {:.1} %",
        100.0 * missed as f64 / feasible.max(1) as f64
    );
}
