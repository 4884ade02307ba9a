//! The kinematic constraint at the planner's resolution against exact IK: on fig6's grasp
//! planes and on random grasp planes across the workspace, nothing the constraint allows is
//! unreachable (asserted: 0 unsound), and the share of exactly reachable cells it forbids is
//! measured and printed (pointwise, and per unit = cell × slice reachable at all its samples).
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use glam::{DAffine3, DMat3, DQuat, DVec3};
use handey_kinematics::{Robot, Table};

mod common;
use common::small_table;
use handey_planner::testing::{GraspPlaneConstraints, RobotConstraints};
use handey_planner::{ArmInputs, slice_range};
use handey_projection::project;
use handey_scanline::Region;
use handey_scene::{Scene, pose_grasp_gripper};
use handey_world::Placement;

fn scene() -> Scene {
    Scene::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/scenes/fig6-sample.ron"
    ))
    .unwrap()
}

/// Deterministic uniform numbers in [0, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Counts of one comparison.
#[derive(Default, Debug)]
struct Counts {
    allowed_checked: u64,
    point_feasible: u64,
    point_missed: u64,
    unit_feasible: u64,
    unit_missed: u64,
}

/// Compares the constraint of the grasp frames `poses` (pickup, putdown) with exact IK on a
/// `size × size` block of the window at cell `(i0, j0)` for the slices `slices`.
#[allow(clippy::too_many_arguments)]
fn compare(
    scene: &Scene,
    robot: &Robot,
    table: Option<&Table>,
    poses: [DAffine3; 2],
    block: (i64, i64, i64),
    slices: &[usize],
    rng: &mut Rng,
    counts: &mut Counts,
) {
    let pair = &scene.feature_pairs[0];
    let projection = project(scene, pair).unwrap();
    let frame = projection.frame;
    let n = scene.resolution.theta_slices as usize;
    let arm = ArmInputs {
        robot,
        table,
        arm_collisions: false,
    };
    let mut c = RobotConstraints::new(scene, &arm, &projection, poses, n, None);
    let mut single = RobotConstraints::new(scene, &arm, &projection, poses, n, None);
    let (i0, j0, size) = block;
    let mask = Region::rect(frame.width, frame.height, i0, j0, i0 + size, j0 + size);
    let base = scene.robot.base.to_affine().inverse();
    let tool = scene.gripper.pose_flange_gripper().inverse();
    let exact = |pose_world_grasp: &DAffine3, x: f64, y: f64, theta: f64| -> u8 {
        let pose = base * *pose_world_grasp * pose_grasp_gripper(x, y, theta) * tool;
        robot
            .ik(&pose)
            .iter()
            .fold(0u8, |m, s| m | (1 << s.branch.index()))
    };
    for (pi, phase) in [Placement::Pickup, Placement::Putdown]
        .into_iter()
        .enumerate()
    {
        for &k in slices {
            let forbidden: Vec<Region> = (0..8)
                .map(|b| {
                    c.kinematic_within(phase, k, b, &mask)
                        .unwrap()
                        .unwrap_or_else(|| Region::empty(frame.width, frame.height))
                })
                .collect();
            // The one-branch evaluation (Figure 14's) forbids no unit the all-branch one
            // allows; its own allowed units are checked below like the others.
            let forbidden_single: Vec<Region> = (0..8)
                .map(|b| single.kinematic_branch_within(phase, k, b, &mask).unwrap())
                .collect();
            for (b, (all, one)) in forbidden.iter().zip(&forbidden_single).enumerate() {
                assert!(
                    one.difference(all).is_empty(),
                    "{} slice {k} branch {b}: the one-branch evaluation forbids {} cells the all-branch one allows",
                    phase.name(),
                    one.difference(all).area()
                );
            }
            let (t0, t1) = slice_range(k, n);
            for _ in 0..40 {
                let i = i0 + (rng.next() * size as f64) as i64;
                let j = j0 + (rng.next() * size as f64) as i64;
                let [cx, cy] = frame.cell_center(i, j);
                let h = 0.5 * frame.cell;
                // The unit's samples: corners and centre × 9 θ across the slice.
                let mut all = 0xffu8;
                for (dx, dy) in [(0.0, 0.0), (-h, -h), (h, -h), (-h, h), (h, h)] {
                    for s in 0..=8 {
                        let t = t0 + (t1 - t0) * f64::from(s) / 8.0;
                        all &= exact(&poses[pi], cx + dx, cy + dy, t);
                    }
                }
                let t = t0 + rng.next() * (t1 - t0);
                let (px, py) = (
                    cx + (rng.next() - 0.5) * 2.0 * h,
                    cy + (rng.next() - 0.5) * 2.0 * h,
                );
                let point = exact(&poses[pi], px, py, t);
                for (b, f) in forbidden_single.iter().enumerate() {
                    let bit = 1u8 << b;
                    if !f.contains(i, j) {
                        assert!(
                            all & bit != 0 && point & bit != 0,
                            "{} slice {k}: cell ({i}, {j}) branch {b} allowed by the one-branch evaluation, exact IK misses it",
                            phase.name()
                        );
                    }
                }
                for (b, f) in forbidden.iter().enumerate() {
                    let bit = 1u8 << b;
                    let allowed = !f.contains(i, j);
                    if allowed {
                        counts.allowed_checked += 1;
                        assert!(
                            all & bit != 0 && point & bit != 0,
                            "{} slice {k}: cell ({i}, {j}) branch {b} allowed, exact IK misses it ({all:08b} / {point:08b})",
                            phase.name()
                        );
                    }
                    if point & bit != 0 {
                        counts.point_feasible += 1;
                        counts.point_missed += u64::from(!allowed);
                    }
                    if all & bit != 0 {
                        counts.unit_feasible += 1;
                        counts.unit_missed += u64::from(!allowed);
                    }
                }
            }
        }
    }
}

/// A random grasp frame world ← grasp in the arm's reach: any orientation, its origin at a
/// distance `r[0] + r[1]·u` from the base's z axis and a height `z[0] + z[1]·u` (base frame).
fn random_plane(rng: &mut Rng, world_base: DAffine3, r: [f64; 2], z: [f64; 2]) -> DAffine3 {
    let axis = DVec3::new(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5).normalize();
    let rot = DMat3::from_quat(DQuat::from_axis_angle(axis, rng.next() * 6.2));
    let radius = r[0] + r[1] * rng.next();
    let phi = (rng.next() - 0.5) * 5.0;
    let origin = DVec3::new(
        radius * phi.cos(),
        radius * phi.sin(),
        z[0] + z[1] * rng.next(),
    );
    world_base * DAffine3::from_mat3_translation(rot, origin)
}

fn print(label: &str, c: &Counts) {
    eprintln!(
        "{label}: {} allowed (cell, slice, branch) checked, 0 unsound; miss share pointwise {:.2} % of {}, per unit {:.2} % of {}",
        c.allowed_checked,
        100.0 * c.point_missed as f64 / c.point_feasible.max(1) as f64,
        c.point_feasible,
        100.0 * c.unit_missed as f64 / c.unit_feasible.max(1) as f64,
        c.unit_feasible
    );
}

/// fig6's own grasp planes (the best pair at pickup and putdown), with and without a table.
#[test]
fn fig6_constraint_is_sound_and_its_misses_are_measured() {
    let scene = scene();
    let robot = Robot::from_urdf_file(&scene.robot.urdf).unwrap();
    let table = small_table(&robot, &scene);
    let pair = &scene.feature_pairs[0];
    let poses = [
        scene.part.pickup.to_affine() * pair.frame.pose_object_grasp,
        scene.part.putdown.to_affine() * pair.frame.pose_object_grasp,
    ];
    for (label, t) in [
        ("fig6, small table", Some(&table)),
        ("fig6, no table", None),
    ] {
        let mut rng = Rng(6);
        let mut counts = Counts::default();
        for _ in 0..4 {
            let i0 = (rng.next() * 120.0) as i64;
            let j0 = (rng.next() * 120.0) as i64;
            let slices: Vec<usize> = (0..3).map(|_| (rng.next() * 64.0) as usize).collect();
            compare(
                &scene,
                &robot,
                t,
                poses,
                (i0, j0, 24),
                &slices,
                &mut rng,
                &mut counts,
            );
        }
        print(label, &counts);
        assert!(counts.allowed_checked > 100, "{counts:?}");
    }
}

/// Random grasp planes across the workspace (the base frame's reach, any orientation).
#[test]
fn random_planes_constraint_is_sound_and_its_misses_are_measured() {
    let scene = scene();
    let robot = Robot::from_urdf_file(&scene.robot.urdf).unwrap();
    let table = small_table(&robot, &scene);
    let world_base = scene.robot.base.to_affine();
    let mut rng = Rng(0x5eed);
    let mut counts = Counts::default();
    for _ in 0..12 {
        let pose = random_plane(&mut rng, world_base, [0.2, 0.6], [0.1, 1.0]);
        let i0 = (rng.next() * 120.0) as i64;
        let j0 = (rng.next() * 120.0) as i64;
        let slices: Vec<usize> = (0..2).map(|_| (rng.next() * 64.0) as usize).collect();
        compare(
            &scene,
            &robot,
            Some(&table),
            [pose, pose],
            (i0, j0, 24),
            &slices,
            &mut rng,
            &mut counts,
        );
    }
    print("random grasp planes", &counts);
    assert!(counts.allowed_checked > 100, "{counts:?}");
}

/// The arms without a wrist centre (fig6 with a UR5, and with a Panda, joint 7 held): their
/// own grasp planes and random ones, the constraint from their interval IK (no table).
#[test]
fn ur5_and_panda_constraints_are_sound_and_their_misses_are_measured() {
    // The share of exactly reachable units each may forbid (measured: UR5 0.3 %, Panda 24 %;
    // the Panda's interval form is looser, its chain of rotation products wider).
    for (name, max_missed) in [("ur5-fig6", 0.05), ("panda-fig6", 0.35)] {
        let scene = Scene::load(format!(
            "{}/../../fixtures/scenes/arms/{name}.ron",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap();
        let robot = Robot::from_urdf_file(&scene.robot.urdf).unwrap();
        assert!(robot.opw_parameters().is_none() && robot.has_interval_ik());
        let pair = &scene.feature_pairs[0];
        let own = [
            scene.part.pickup.to_affine() * pair.frame.pose_object_grasp,
            scene.part.putdown.to_affine() * pair.frame.pose_object_grasp,
        ];
        let world_base = scene.robot.base.to_affine();
        let mut rng = Rng(0x0e5);
        let mut counts = Counts::default();
        for case in 0..12 {
            let poses = if case < 4 {
                own
            } else {
                let pose = random_plane(&mut rng, world_base, [0.2, 0.5], [-0.2, 0.9]);
                [pose, pose]
            };
            let i0 = (rng.next() * 120.0) as i64;
            let j0 = (rng.next() * 120.0) as i64;
            let slices: Vec<usize> = (0..2).map(|_| (rng.next() * 64.0) as usize).collect();
            compare(
                &scene,
                &robot,
                None,
                poses,
                (i0, j0, 24),
                &slices,
                &mut rng,
                &mut counts,
            );
        }
        print(&format!("{name}, own and random grasp planes"), &counts);
        assert!(counts.allowed_checked > 100, "{name}: {counts:?}");
        // The interval IK decides the interior: most exactly reachable units are allowed.
        assert!(
            (counts.unit_missed as f64) < max_missed * counts.unit_feasible as f64,
            "{name}: the constraint forbids {} of {} reachable units",
            counts.unit_missed,
            counts.unit_feasible
        );
    }
}
