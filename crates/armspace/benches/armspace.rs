//! Benchmark: the arm constraint for one phase (pickup) of fig6-sample: all 64 θ slices
//! (eager), and the lazy form for the planner's use (3 slices, gripper-free masks).
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use glam::{DAffine3, DVec2, DVec3};
use handey_armspace::{
    ArmBranch, ArmResolution, ArmSpace, gripper_wrist_offset, uniform_theta_slices,
};
use handey_kinematics::Robot;
use handey_scanline::Frame;
use handey_scene::Scene;
use handey_world::{Placement, World};

fn main() {
    divan::main();
}

struct Setup {
    robot: Robot,
    pose_world_base: DAffine3,
    world: World,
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
        world: World::new(&scene, Placement::Pickup).unwrap(),
        wrist: gripper_wrist_offset(&robot, &scene.gripper.pose_flange_gripper()).unwrap(),
        robot,
        pose_world_grasp,
        frame,
    }
}

#[divan::bench(sample_count = 20)]
fn fig6_pickup_64_slices(bencher: divan::Bencher) {
    let s = setup();
    let slices = uniform_theta_slices(64);
    let mut printed = false;
    bencher.bench_local(|| {
        let mut space = ArmSpace::new(
            &s.robot,
            s.pose_world_base,
            &s.world,
            ArmResolution::default(),
        )
        .unwrap();
        let c = space
            .arm_constraint(&s.pose_world_grasp, &s.frame, s.wrist, &slices)
            .unwrap();
        if !printed {
            printed = true;
            let forbidden: u64 = (0..c.num_slices())
                .flat_map(|k| ArmBranch::ALL.map(|a| c.forbidden_arm(k, a).map_or(0, |r| r.area())))
                .sum();
            eprintln!(
                "legal wrist cells (frame cells) per arm branch {:?}, forbidden (cell, slice, arm) {forbidden}, stats {:?}",
                ArmBranch::ALL.map(|a| c.wrist.wrist_ok(a).area()),
                space.stats()
            );
        }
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
            &s.world,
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
        &s.world,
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
            &s.world,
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

// --- The lazy form, as the planner uses it ---------------------------------------------------

/// The planner's inputs of fig6-sample at pickup, best pair: the projection window, and per
/// slice around θ = π/2 (the planner's slices `k` of 64: `−π + 2πk/64 ± π/64`, k = 47..=49)
/// the reference cells where the gripper is free (the mask the planner asks the arm constraint
/// for).
struct PlannerSetup {
    s: Setup,
    frame: Frame,
    slices: Vec<(f64, f64)>,
    masks: Vec<handey_scanline::Region>,
}

fn planner_setup() -> PlannerSetup {
    use handey_scanline::{CspaceSlice, Polygon, Shape};
    use handey_scene::GripperPart;
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/scenes/fig6-sample.ron"
    );
    let scene = Scene::load(path).unwrap();
    let projection = handey_projection::project(&scene, &scene.feature_pairs[0]).unwrap();
    let frame = projection.frame;
    let n = 64;
    let slices: Vec<(f64, f64)> = (47..=49)
        .map(|k| {
            let c = -std::f64::consts::PI + std::f64::consts::TAU * f64::from(k) / f64::from(n);
            let half = std::f64::consts::PI / f64::from(n);
            (c - half, c + half)
        })
        .collect();
    // The planner's footprints: each part's bounding rectangle grown by half a cell diagonal.
    let grow = frame.cell * std::f64::consts::FRAC_1_SQRT_2;
    let polygons: Vec<Polygon> = GripperPart::ALL
        .iter()
        .map(|&p| {
            let (lo, hi) = handey_projection::part_polygon(&scene.gripper, p)
                .bbox()
                .unwrap();
            Polygon::rect([lo[0] - grow, lo[1] - grow], [hi[0] + grow, hi[1] + grow])
        })
        .collect();
    let masks = slices
        .iter()
        .map(|&(t0, t1)| {
            let mut slice = CspaceSlice::new(frame.width, frame.height);
            for (part, poly) in GripperPart::ALL.iter().zip(&polygons) {
                let shape = Shape::swept(poly, t0, t1, frame.cell).unwrap();
                slice.add_obstacle(projection.pickup.part(*part), &shape);
            }
            slice.finish().complement()
        })
        .collect();
    PlannerSetup {
        s: setup(),
        frame,
        slices,
        masks,
    }
}

/// Eager: every slice on the projection window (what the planner computes today per phase).
#[divan::bench(sample_count = 20)]
fn fig6_pickup_eager_projection_window(bencher: divan::Bencher) {
    let p = planner_setup();
    let slices = uniform_theta_slices(64);
    bencher.bench_local(|| {
        let mut space = ArmSpace::new(
            &p.s.robot,
            p.s.pose_world_base,
            &p.s.world,
            ArmResolution::default(),
        )
        .unwrap();
        divan::black_box(
            space
                .arm_constraint(&p.s.pose_world_grasp, &p.frame, p.s.wrist, &slices)
                .unwrap(),
        );
    });
}

/// Lazy: 3 slices around θ = π/2, all four arm branches, masks = gripper-free cells; fresh
/// arm space every iteration.
#[divan::bench(sample_count = 20)]
fn fig6_pickup_lazy_3_slices_4_arms(bencher: divan::Bencher) {
    let p = planner_setup();
    let mut printed = false;
    bencher.bench_local(|| {
        let mut space = ArmSpace::new(
            &p.s.robot,
            p.s.pose_world_base,
            &p.s.world,
            ArmResolution::default(),
        )
        .unwrap();
        let mut lazy = space
            .lazy_wrist_plane(&p.s.pose_world_grasp, &p.frame, p.s.wrist)
            .unwrap();
        let mut area = 0;
        for (theta, mask) in p.slices.iter().zip(&p.masks) {
            for arm in ArmBranch::ALL {
                area += lazy
                    .forbidden_arm(&mut space, *theta, arm, mask)
                    .unwrap()
                    .area();
            }
        }
        if !printed {
            printed = true;
            eprintln!(
                "frame {}x{}, mask areas {:?}, lazy stats {:?}, forbidden area {area}",
                p.frame.width,
                p.frame.height,
                p.masks.iter().map(|m| m.area()).collect::<Vec<_>>(),
                lazy.stats()
            );
        }
        divan::black_box(area);
    });
}

/// Lazy: the same for the front-up arm branch only.
#[divan::bench(sample_count = 20)]
fn fig6_pickup_lazy_3_slices_1_arm(bencher: divan::Bencher) {
    let p = planner_setup();
    bencher.bench_local(|| {
        let mut space = ArmSpace::new(
            &p.s.robot,
            p.s.pose_world_base,
            &p.s.world,
            ArmResolution::default(),
        )
        .unwrap();
        let mut lazy = space
            .lazy_wrist_plane(&p.s.pose_world_grasp, &p.frame, p.s.wrist)
            .unwrap();
        let mut area = 0;
        for (theta, mask) in p.slices.iter().zip(&p.masks) {
            area += lazy
                .forbidden_arm(&mut space, *theta, ArmBranch::ALL[0], mask)
                .unwrap()
                .area();
        }
        divan::black_box(area);
    });
}

/// The fixed part of the lazy form: a fresh arm space and lazy wrist plane, nothing asked.
#[divan::bench(sample_count = 20)]
fn fig6_pickup_lazy_setup_only(bencher: divan::Bencher) {
    let p = planner_setup();
    bencher.bench_local(|| {
        let space = ArmSpace::new(
            &p.s.robot,
            p.s.pose_world_base,
            &p.s.world,
            ArmResolution::default(),
        )
        .unwrap();
        let lazy = space
            .lazy_wrist_plane(&p.s.pose_world_grasp, &p.frame, p.s.wrist)
            .unwrap();
        divan::black_box((space, lazy));
    });
}

/// Lazy over the whole projection window: one slice (θ = π/2), all four arm branches, the
/// full window as the mask (a figure of one slice's arm constraint); fresh arm space every
/// iteration.
#[divan::bench(sample_count = 20)]
fn fig6_pickup_lazy_whole_window_1_slice_4_arms(bencher: divan::Bencher) {
    let p = planner_setup();
    let full = handey_scanline::Region::full(p.frame.width, p.frame.height);
    let theta = p.slices[1];
    bencher.bench_local(|| {
        let mut space = ArmSpace::new(
            &p.s.robot,
            p.s.pose_world_base,
            &p.s.world,
            ArmResolution::default(),
        )
        .unwrap();
        let mut lazy = space
            .lazy_wrist_plane(&p.s.pose_world_grasp, &p.frame, p.s.wrist)
            .unwrap();
        let mut area = 0;
        for arm in ArmBranch::ALL {
            area += lazy
                .forbidden_arm(&mut space, theta, arm, &full)
                .unwrap()
                .area();
        }
        divan::black_box(area);
    });
}
