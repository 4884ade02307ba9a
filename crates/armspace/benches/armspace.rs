//! Benchmark: the arm constraint for one phase (pickup) of fig6-sample, all 64 θ slices.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use glam::{DAffine3, DVec2, DVec3};
use handey_armspace::{
    ArmResolution, ArmSpace, Obstacle, Phase, gripper_wrist_offset, phase_obstacles,
    uniform_theta_slices,
};
use handey_kinematics::Robot;
use handey_scanline::Frame;
use handey_scene::Scene;

fn main() {
    divan::main();
}

struct Setup {
    robot: Robot,
    pose_world_base: DAffine3,
    obstacles: Vec<Obstacle>,
    pose_world_grasp: DAffine3,
    frame: Frame,
    wrist: DVec3,
}

fn setup() -> Setup {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/scenes/fig6-sample.ron"
    );
    let scene = Scene::load(path).unwrap();
    let robot = Robot::from_urdf_file(&scene.robot.urdf).unwrap();
    let pair = &scene.feature_pairs[0];
    let pose_world_object = scene.part.pickup.to_affine();
    let pose_world_grasp = pose_world_object * pair.frame.pose_object_grasp;
    // The projection crate's window: the part's extent in the grasp plane grown by the
    // gripper's reach (9 cm) plus 3 circumscribed finger radii (6.7 cm).
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for v in scene.part.solid.vertices() {
        let p = pair.frame.to_grasp(*v).truncate();
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let grow = 0.157;
    let cell = scene.resolution.cell;
    let size = (hi - lo + DVec2::splat(2.0 * grow)) / cell;
    let frame = Frame::new(
        (lo - DVec2::splat(grow)).to_array(),
        cell,
        size.x.ceil() as u32,
        size.y.ceil() as u32,
    )
    .unwrap();
    Setup {
        pose_world_base: scene.robot.base.to_affine(),
        obstacles: phase_obstacles(&scene, Phase::Pickup).unwrap(),
        wrist: gripper_wrist_offset(&robot, &scene.gripper.pose_flange_gripper()),
        robot,
        pose_world_grasp,
        frame,
    }
}

#[divan::bench(sample_count = 20)]
fn fig6_pickup_64_slices(bencher: divan::Bencher) {
    let s = setup();
    let slices = uniform_theta_slices(64);
    bencher.bench_local(|| {
        let mut space = ArmSpace::new(
            &s.robot,
            s.pose_world_base,
            &s.obstacles,
            ArmResolution::default(),
        )
        .unwrap();
        let c = space
            .arm_constraint(&s.pose_world_grasp, &s.frame, s.wrist, &slices)
            .unwrap();
        divan::black_box(c);
    });
}

#[divan::bench(sample_count = 20)]
fn fig6_pickup_wrist_plane_only(bencher: divan::Bencher) {
    let s = setup();
    bencher.bench_local(|| {
        let mut space = ArmSpace::new(
            &s.robot,
            s.pose_world_base,
            &s.obstacles,
            ArmResolution::default(),
        )
        .unwrap();
        divan::black_box(
            space
                .wrist_plane(&s.pose_world_grasp, &s.frame, s.wrist)
                .unwrap(),
        );
    });
}

#[divan::bench(sample_count = 20)]
fn fig6_pickup_slices_warm(bencher: divan::Bencher) {
    let s = setup();
    let slices = uniform_theta_slices(64);
    let mut space = ArmSpace::new(
        &s.robot,
        s.pose_world_base,
        &s.obstacles,
        ArmResolution::default(),
    )
    .unwrap();
    let c = space
        .arm_constraint(&s.pose_world_grasp, &s.frame, s.wrist, &slices)
        .unwrap();
    eprintln!(
        "frame {}x{}, extended {}x{}, stats {:?}, joint stats {:?}, filled cells {}",
        s.frame.width,
        s.frame.height,
        c.wrist.frame.width,
        c.wrist.frame.height,
        space.stats(),
        space.joint_regions().stats(),
        space.joint_regions().filled_cells()
    );
    bencher.bench_local(|| {
        divan::black_box(
            space
                .arm_constraint(&s.pose_world_grasp, &s.frame, s.wrist, &slices)
                .unwrap(),
        );
    });
}

/// Filling whole (q1, q2) cells (all joint-3 intervals), as a gross-motion planner would:
/// 100 cells around the arm pointing at the part.
#[divan::bench(sample_count = 20)]
fn fig6_legal_q3_100_cells(bencher: divan::Bencher) {
    let s = setup();
    bencher.bench_local(|| {
        let mut regions = handey_armspace::JointRegions::new(
            &s.robot,
            &s.pose_world_base,
            &s.obstacles,
            handey_armspace::JointResolution::default(),
        )
        .unwrap();
        let mut n = 0;
        for a in 0..10 {
            for b in 0..10 {
                let q1 = 0.1 + 0.035 * f64::from(a);
                let q2 = -0.2 + 0.035 * f64::from(b);
                n += regions.legal_q3(q1, q2).len();
            }
        }
        divan::black_box(n);
    });
}
