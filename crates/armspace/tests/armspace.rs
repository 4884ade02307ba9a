//! Integration tests of handey-armspace against brute force: exact IK (rs-opw via
//! `Robot::ik_tool`) plus exact parry intersection tests of links 1–4.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::sync::OnceLock;

use glam::{DAffine3, DMat3, DVec3};
use handey_armspace::{
    ArmBranch, ArmConstraint, ArmResolution, ArmSpace, JointRegions, JointResolution, WristPlane,
    gripper_wrist_offset, uniform_theta_slices,
};
use handey_kinematics::Robot;
use handey_scanline::{Frame, Region, RegionBuilder};
use handey_scene::{Gripper, pose_grasp_gripper};
use handey_world::{Placement, Solid, World};
use parry3d_f64::query::intersection_test;
use parry3d_f64::shape::SharedShape;
use proptest::prelude::*;

const URDF: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../fixtures/robots/puma560.urdf"
);

fn puma() -> Robot {
    Robot::from_urdf_file(URDF).unwrap()
}

/// The PUMA with joints 4–6 free over a full turn: its IK then gives every arm solution of a
/// pose (the arm constraint does not model the wrist joints' limits).
fn puma_free_wrist() -> Robot {
    let text = std::fs::read_to_string(URDF).unwrap();
    let text = text
        .replace(
            r#"lower="-1.9198621771937625" upper="2.9670597283903604""#,
            r#"lower="-3.1415926536" upper="3.1415926536""#,
        )
        .replace(
            r#"lower="-1.7453292519943295" upper="1.7453292519943295""#,
            r#"lower="-3.1415926536" upper="3.1415926536""#,
        );
    let opw = std::fs::read_to_string(URDF.replace(".urdf", ".opw.ron")).unwrap();
    Robot::from_urdf_str(&text, "puma-free-wrist", &opw, "puma560.opw.ron").unwrap()
}

fn gripper() -> Gripper {
    Gripper::from_str_at(
        "Gripper(finger: (thickness: 0.008, width: 0.02, length: 0.04),
                 body: (0.10, 0.04, 0.05), flange: (0.06, 0.06, 0.015),
                 max_opening: 0.085, clearance: 0.008)",
        std::path::Path::new("inline"),
    )
    .unwrap()
}

fn cuboid(name: &str, size: [f64; 3], centre: [f64; 3]) -> Solid {
    Solid::from_shape(
        name,
        SharedShape::cuboid(0.5 * size[0], 0.5 * size[1], 0.5 * size[2]),
        DAffine3::from_translation(DVec3::from_array(centre)),
    )
    .unwrap()
}

/// A scene built in code: PUMA base at the world origin, a table with its top at z = 0.27
/// (below the shoulder at 0.6718), a few blocks about 0.5 m in front; the part, a 4 cm cube,
/// at (0.5, 0.05, 0.29).
fn code_obstacles() -> Vec<Solid> {
    vec![
        cuboid("table", [0.7, 0.9, 0.05], [0.55, 0.0, 0.245]),
        cuboid("part", [0.04, 0.04, 0.04], [0.5, 0.05, 0.29]),
        cuboid("post", [0.03, 0.03, 0.20], [0.42, -0.05, 0.37]),
        cuboid("block", [0.06, 0.06, 0.08], [0.58, 0.14, 0.31]),
        cuboid("beam", [0.30, 0.04, 0.04], [0.50, -0.12, 0.55]),
    ]
}

/// Exact reference: links 1–4 at the full joint vector `q` (true joint 4) intersect no obstacle
/// (parry intersection tests; obstacle meshes are small, so a link cannot lie wholly inside one).
fn exact_free(
    robot: &Robot,
    pose_world_base: &DAffine3,
    obstacles: &[Solid],
    q: &[f64; 6],
) -> bool {
    let poses = robot.link_poses_world(pose_world_base, q);
    for (link, shapes) in robot
        .link_collision_shapes()
        .iter()
        .enumerate()
        .take(5)
        .skip(1)
    {
        for s in shapes {
            let pose_link = s.parry_pose_world_shape(&poses[link]);
            for o in obstacles {
                if intersection_test(&pose_link, s.shape.as_ref(), o.pose(), o.shape().as_ref())
                    .unwrap()
                    .intersecting
                {
                    return false;
                }
            }
        }
    }
    true
}

/// Per arm branch: is there an exact IK solution of that branch with links 1–4 collision-free?
fn exact_placement(fx: &Fixture, x: f64, y: f64, theta: f64) -> [bool; 4] {
    let pose_world_gripper = fx.pose_world_grasp * pose_grasp_gripper(x, y, theta);
    let pose_base_gripper = fx.pose_world_base.inverse() * pose_world_gripper;
    let mut out = [false; 4];
    for s in fx
        .robot_free
        .ik_tool(&pose_base_gripper, &fx.pose_flange_gripper)
    {
        if exact_free(&fx.robot_free, &fx.pose_world_base, &fx.obstacles, &s.q) {
            out[ArmBranch::of(s.branch).index()] = true;
        }
    }
    out
}

struct Fixture {
    name: &'static str,
    robot_free: Robot,
    pose_world_base: DAffine3,
    obstacles: Vec<Solid>,
    pose_world_grasp: DAffine3,
    pose_flange_gripper: DAffine3,
    frame: Frame,
    constraint: ArmConstraint,
}

impl Fixture {
    fn world(&self) -> World {
        World::from_solids(Placement::Pickup, self.obstacles.clone())
    }
}

fn build_fixture(
    name: &'static str,
    pose_world_base: DAffine3,
    obstacles: Vec<Solid>,
    pose_world_grasp: DAffine3,
    pose_flange_gripper: DAffine3,
    frame: Frame,
    slices: usize,
) -> Fixture {
    build_fixture_with(
        name,
        pose_world_base,
        obstacles,
        pose_world_grasp,
        pose_flange_gripper,
        frame,
        slices,
        ArmResolution::default(),
    )
}

#[allow(clippy::too_many_arguments)]
fn build_fixture_with(
    name: &'static str,
    pose_world_base: DAffine3,
    obstacles: Vec<Solid>,
    pose_world_grasp: DAffine3,
    pose_flange_gripper: DAffine3,
    frame: Frame,
    slices: usize,
    resolution: ArmResolution,
) -> Fixture {
    build_fixture_for(
        name,
        &puma(),
        puma_free_wrist(),
        pose_world_base,
        obstacles,
        pose_world_grasp,
        pose_flange_gripper,
        frame,
        slices,
        resolution,
    )
}

/// [`build_fixture_with`] for any robot: `robot` builds the constraint, `robot_free` (the same
/// arm with joints 4–6 free over a full turn) is the exact reference's IK.
#[allow(clippy::too_many_arguments)]
fn build_fixture_for(
    name: &'static str,
    robot: &Robot,
    robot_free: Robot,
    pose_world_base: DAffine3,
    obstacles: Vec<Solid>,
    pose_world_grasp: DAffine3,
    pose_flange_gripper: DAffine3,
    frame: Frame,
    slices: usize,
    resolution: ArmResolution,
) -> Fixture {
    let world = World::from_solids(Placement::Pickup, obstacles.clone());
    let mut space = ArmSpace::new(robot, pose_world_base, &world, resolution).unwrap();
    let wrist = gripper_wrist_offset(robot, &pose_flange_gripper).unwrap();
    let constraint = space
        .arm_constraint(
            &pose_world_grasp,
            &frame,
            wrist,
            &uniform_theta_slices(slices),
        )
        .unwrap();
    Fixture {
        name,
        robot_free,
        pose_world_base,
        obstacles,
        pose_world_grasp,
        pose_flange_gripper,
        frame,
        constraint,
    }
}

/// Vertical grasp plane through the code scene's part: u = +x, v = +z, n = −y.
fn code_vertical() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let pose = DAffine3::from_mat3_translation(
            DMat3::from_cols(DVec3::X, DVec3::Z, -DVec3::Y),
            DVec3::new(0.5, 0.05, 0.29),
        );
        let frame = Frame::new([-0.12, -0.12], 0.004, 60, 60).unwrap();
        build_fixture(
            "code-vertical",
            DAffine3::IDENTITY,
            code_obstacles(),
            pose,
            gripper().pose_flange_gripper(),
            frame,
            16,
        )
    })
}

/// Horizontal grasp plane through the part's centre: u = +x, v = +y, n = +z (the gripper
/// lies flat just above the table, the forearm low).
fn code_horizontal() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let pose = DAffine3::from_translation(DVec3::new(0.5, 0.05, 0.29));
        let frame = Frame::new([-0.12, -0.12], 0.004, 60, 60).unwrap();
        build_fixture(
            "code-horizontal",
            DAffine3::IDENTITY,
            code_obstacles(),
            pose,
            gripper().pose_flange_gripper(),
            frame,
            16,
        )
    })
}

/// fig6-sample at pickup, the best feature pair, a 4 mm frame around the part.
fn fig6() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/scenes/fig6-sample.ron"
        );
        let scene = handey_scene::Scene::load(path).unwrap();
        let pair = &scene.feature_pairs[0];
        let pose_world_grasp = scene.part.pickup.to_affine() * pair.frame.pose_object_grasp;
        let frame = Frame::new([-0.16, -0.16], 0.004, 80, 80).unwrap();
        build_fixture(
            "fig6-pickup",
            scene.robot.base.to_affine(),
            World::new(&scene, Placement::Pickup)
                .unwrap()
                .solids()
                .to_vec(),
            pose_world_grasp,
            scene.gripper.pose_flange_gripper(),
            frame,
            16,
        )
    })
}

fn fixtures() -> [&'static Fixture; 3] {
    [code_vertical(), code_horizontal(), fig6()]
}

/// Deterministic uniform numbers in [0, 1).
struct SplitMix(u64);
impl SplitMix {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

// --- The arm constraint against brute force at random placements ---------------------------

/// Placements the constraint marks legal are exactly legal at the cell centre for every θ of
/// the slice tried; the share of exactly-legal placements marked forbidden is reported.
#[test]
fn constraint_is_conservative_and_reports_misses() {
    for fx in fixtures() {
        let c = &fx.constraint;
        let mut rng = SplitMix(0x5eed ^ fx.name.len() as u64);
        let (mut legal_exact, mut missed, mut marked_legal) = (0u64, 0u64, 0u64);
        for _ in 0..1500 {
            let i = (rng.next() * f64::from(fx.frame.width)) as i64;
            let j = (rng.next() * f64::from(fx.frame.height)) as i64;
            let k = (rng.next() * c.num_slices() as f64) as usize;
            let (t0, t1) = c.theta_slices[k];
            let theta = t0 + rng.next() * (t1 - t0);
            let [x, y] = fx.frame.cell_center(i, j);
            let exact = exact_placement(fx, x, y, theta);
            for arm in ArmBranch::ALL {
                let forbidden = c.forbidden_arm(k, arm).unwrap().contains(i, j);
                let ok = exact[arm.index()];
                if !forbidden {
                    marked_legal += 1;
                    assert!(
                        ok,
                        "{}: cell ({i}, {j}) slice {k} θ {theta} branch {arm} marked legal, exact test fails",
                        fx.name
                    );
                }
                if ok {
                    legal_exact += 1;
                    if forbidden {
                        missed += 1;
                    }
                }
            }
        }
        assert!(
            marked_legal > 0,
            "{}: nothing marked legal, test is vacuous",
            fx.name
        );
        eprintln!(
            "{}: {legal_exact} exactly-legal (placement, branch) samples, {missed} marked forbidden: miss share {:.1}%; {marked_legal} marked legal",
            fx.name,
            100.0 * missed as f64 / legal_exact.max(1) as f64
        );
    }
}

/// Slice ends and a fine θ sweep for a few marked-legal cells (the whole slice is covered).
#[test]
fn constraint_holds_over_whole_slice() {
    for fx in fixtures() {
        let c = &fx.constraint;
        let mut rng = SplitMix(77);
        let (mut checked, mut tries) = (0, 0);
        while checked < 30 && tries < 100_000 {
            tries += 1;
            let i = (rng.next() * f64::from(fx.frame.width)) as i64;
            let j = (rng.next() * f64::from(fx.frame.height)) as i64;
            let k = (rng.next() * c.num_slices() as f64) as usize;
            let arm = ArmBranch::ALL[(rng.next() * 4.0) as usize];
            if c.forbidden_arm(k, arm).unwrap().contains(i, j) {
                continue;
            }
            checked += 1;
            let (t0, t1) = c.theta_slices[k];
            for step in 0..=8 {
                let theta = t0 + (t1 - t0) * f64::from(step) / 8.0;
                // Anywhere in the reference cell (its corners), not only the centre.
                let [cx, cy] = fx.frame.cell_center(i, j);
                let h = 0.5 * fx.frame.cell;
                for (dx, dy) in [(0.0, 0.0), (-h, -h), (h, h), (-h, h), (h, -h)] {
                    assert!(
                        exact_placement(fx, cx + dx, cy + dy, theta)[arm.index()],
                        "{}: cell ({i}, {j}) slice {k} θ {theta} branch {arm}",
                        fx.name
                    );
                }
            }
        }
        assert_eq!(checked, 30, "{}: too few legal cells", fx.name);
    }
}

// --- The wrist plane -----------------------------------------------------------------------

fn wrist_plane_of(fx: &Fixture) -> &WristPlane {
    &fx.constraint.wrist
}

/// Every point of a legal wrist cell has an exact, collision-free arm solution of its branch.
#[test]
fn wrist_ok_cells_are_exactly_legal() {
    for fx in fixtures() {
        let w = wrist_plane_of(fx);
        let c4 = fx.robot_free.wrist_to_flange().unwrap();
        let mut rng = SplitMix(99);
        let mut checked = 0;
        for arm in ArmBranch::ALL {
            let ok = w.wrist_ok(arm);
            let cells: Vec<(i32, i32)> = ok.cells().collect();
            if cells.is_empty() {
                continue;
            }
            for _ in 0..100 {
                let (i, j) = cells[(rng.next() * cells.len() as f64) as usize];
                let x = w.frame.origin[0] + (f64::from(i) + rng.next()) * w.frame.cell;
                let y = w.frame.origin[1] + (f64::from(j) + rng.next()) * w.frame.cell;
                let p_world = fx
                    .pose_world_grasp
                    .transform_point3(DVec3::new(x, y, w.n_offset));
                let p_base = fx.pose_world_base.inverse().transform_point3(p_world);
                // Any orientation: flange along +z from the wrist centre.
                let flange = DAffine3::from_translation(p_base + DVec3::Z * c4);
                let sols = fx.robot_free.ik(&flange);
                let good = sols.iter().any(|s| {
                    ArmBranch::of(s.branch) == arm
                        && exact_free(&fx.robot_free, &fx.pose_world_base, &fx.obstacles, &s.q)
                });
                assert!(
                    good,
                    "{}: wrist cell ({i}, {j}) branch {arm} point ({x}, {y})",
                    fx.name
                );
                checked += 1;
            }
        }
        assert!(checked > 0, "{}: no legal wrist cell", fx.name);
    }
}

/// The wrist-circle intersection against sampled joint-3 values: for (q1, q2) cells, joint 3
/// is swept finely, the wrist centre's crossings of the wrist plane located, and each crossing
/// must (a) be found by the position IK with the same joints and (b) where the wrist plane
/// marks its cell legal, be legal in the joint regions and exactly free.
#[test]
fn wrist_circles_cross_the_wrist_plane_where_the_ik_says() {
    let fx = code_vertical();
    let robot = puma();
    let w = wrist_plane_of(fx);
    let regions = JointRegions::new(
        &robot,
        &fx.pose_world_base,
        &fx.world(),
        JointResolution::default(),
    )
    .unwrap();
    let pose_grasp_base = fx.pose_world_grasp.inverse() * fx.pose_world_base;
    let lower = regions.lower();
    let upper = regions.upper();
    let mut rng = SplitMix(4242);
    let (mut crossings, mut legal_crossings) = (0, 0);
    // (q1, q2) pointing the arm at the part region (front and back shoulder).
    let target = fx
        .pose_world_base
        .inverse()
        .transform_point3(fx.pose_world_grasp.translation);
    let phi = target.y.atan2(target.x);
    for _ in 0..300 {
        let q1 = phi
            + (rng.next() - 0.5) * 0.8
            + if rng.next() < 0.3 {
                std::f64::consts::PI
            } else {
                0.0
            };
        let q1 = if q1 > upper[0] {
            q1 - std::f64::consts::TAU
        } else {
            q1
        };
        let q2 = lower[1] + rng.next() * (upper[1] - lower[1]);
        if q1 < lower[0] || q1 > upper[0] {
            continue;
        }
        let n = 4000;
        let signed = |q3: f64| {
            pose_grasp_base
                .transform_point3(robot.wrist_centre(&[q1, q2, q3, 0.0, 0.0, 0.0]).unwrap())
                .z
                - w.n_offset
        };
        let mut prev = (lower[2], signed(lower[2]));
        for s in 1..=n {
            let q3 = lower[2] + (upper[2] - lower[2]) * f64::from(s) / f64::from(n);
            let d = signed(q3);
            if prev.1 * d < 0.0 {
                // Bisect the crossing.
                let (mut a, mut b) = (prev.0, q3);
                for _ in 0..60 {
                    let m = 0.5 * (a + b);
                    if (signed(m) < 0.0) == (signed(a) < 0.0) {
                        a = m
                    } else {
                        b = m
                    }
                }
                let q3c = 0.5 * (a + b);
                let p_base = robot.wrist_centre(&[q1, q2, q3c, 0.0, 0.0, 0.0]).unwrap();
                assert!((regions.wrist_centre([q1, q2, q3c]) - p_base).length() < 1e-12);
                let p_grasp = pose_grasp_base.transform_point3(p_base);
                crossings += 1;
                let sols = regions.wrist_ik(p_base);
                let found = sols.iter().find(|(q, _)| {
                    (q[0] - q1).abs() < 1e-6
                        && (q[1] - q2).abs() < 1e-6
                        && (q[2] - q3c).abs() < 1e-6
                });
                let Some((_, arm)) = found else {
                    panic!("crossing q = ({q1}, {q2}, {q3c}) not among IK solutions {sols:?}");
                };
                let (i, j) = w.frame.cell_of([p_grasp.x, p_grasp.y]);
                if w.wrist_ok(*arm).contains(i, j) {
                    legal_crossings += 1;
                    // A legal wrist cell's configurations are collision-free (its own joint
                    // box passed the direct test, which the 2° grid box need not).
                    assert!(exact_free(
                        &robot,
                        &fx.pose_world_base,
                        &fx.obstacles,
                        &[q1, q2, q3c, 0.0, 0.0, 0.0]
                    ));
                }
            }
            prev = (q3, d);
        }
    }
    eprintln!(
        "wrist circles: {crossings} crossings of the wrist plane, {legal_crossings} in legal wrist cells"
    );
    assert!(
        crossings > 20 && legal_crossings > 0,
        "{crossings} / {legal_crossings}"
    );
}

// --- Joint regions against exact collision tests -------------------------------------------

/// A joint resolution that would make an absurd grid is refused, quickly and without a huge
/// allocation (it once gave "capacity overflow" or took gigabytes).
#[test]
fn an_absurd_joint_grid_is_refused() {
    let world = World::from_solids(Placement::Pickup, code_obstacles());
    let t = std::time::Instant::now();
    let err = JointRegions::new(
        &puma(),
        &DAffine3::IDENTITY,
        &world,
        JointResolution {
            q12: 1e-4,
            q3: 1e-4,
        },
    )
    .unwrap_err();
    assert!(t.elapsed().as_secs_f64() < 1.0);
    assert!(
        matches!(
            err,
            handey_armspace::ArmspaceError::JointGridTooLarge { .. }
        ),
        "{err}"
    );
    assert!(
        err.to_string().contains("coarser joint resolution"),
        "{err}"
    );
    // The default resolution stays well within the limit.
    let r = JointRegions::new(
        &puma(),
        &DAffine3::IDENTITY,
        &world,
        JointResolution::default(),
    )
    .unwrap();
    let [n1, n2, n3] = r.cell_counts();
    assert!(
        n1 * n2 <= handey_armspace::MAX_JOINT_GRID_CELLS && n3 <= handey_armspace::MAX_JOINT3_CELLS
    );
}

fn code_regions() -> JointRegions {
    JointRegions::new(
        &puma(),
        &DAffine3::IDENTITY,
        &World::from_solids(Placement::Pickup, code_obstacles()),
        JointResolution::default(),
    )
    .unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// A legal joint box is exactly free everywhere inside (random point of the box, random
    /// joint 4).
    #[test]
    fn legal_boxes_are_free_inside(
        u in proptest::array::uniform3(0.0f64..1.0),
        v in proptest::array::uniform3(0.0f64..1.0),
        q4 in -3.0f64..3.0,
    ) {
        let mut r = code_regions();
        let robot = puma_free_wrist();
        let (lo, hi) = (r.lower(), r.upper());
        // Bias towards the obstacles: joint 1 within ±40° of straight ahead.
        let q1 = -0.7 + 1.4 * u[0];
        let q = [q1, lo[1] + u[1] * (hi[1] - lo[1]), lo[2] + u[2] * (hi[2] - lo[2])];
        if r.is_legal(q[0], q[1], q[2]) {
            let size = r.cell_size();
            // The box of q: snap to its cell, then a random point in it.
            let mut p = [0.0; 3];
            for k in 0..3 {
                let cell = ((q[k] - lo[k]) / size[k]).floor().min((r.cell_counts()[k] - 1) as f64);
                p[k] = lo[k] + (cell + v[k]) * size[k];
            }
            prop_assert!(exact_free(&robot, &DAffine3::IDENTITY, &code_obstacles(), &[p[0], p[1], p[2], q4, 0.3, 0.0]),
                "box of {q:?} legal, point {p:?} collides");
        }
    }

    /// `legal_q3` intervals agree with the per-box `is_legal` tests.
    #[test]
    fn intervals_agree_with_boxes(u in 0.0f64..1.0, v in 0.0f64..1.0, w in 0.0f64..1.0) {
        let mut r = code_regions();
        let (lo, hi) = (r.lower(), r.upper());
        let q1 = -0.7 + 1.4 * u;
        let q2 = lo[1] + v * (hi[1] - lo[1]);
        let q3 = lo[2] + w * (hi[2] - lo[2]);
        let inside = r.legal_q3(q1, q2).iter().any(|&(a, b)| q3 >= a && q3 <= b);
        let boxed = r.is_legal(q1, q2, q3);
        // A q3 exactly on an interval end may belong to the neighbouring (illegal) cell.
        prop_assert!(inside || !boxed);
        if !inside { prop_assert!(!boxed); }
    }
}

/// The boxes at the ends of legal joint-3 intervals (next to illegal boxes, where the clearance
/// margin decides) are exactly free at random points inside, with random joint 4.
#[test]
fn boundary_boxes_are_free_inside() {
    let mut r = code_regions();
    let robot = puma_free_wrist();
    let obstacles = code_obstacles();
    let [s1, s2, s3] = r.cell_size();
    let mut rng = SplitMix(2024);
    let mut checked = 0;
    for a in 0..12 {
        for b in 0..12 {
            let (i1, i2) = r
                .cell_of(-0.4 + 0.07 * f64::from(a), -0.3 + 0.12 * f64::from(b))
                .unwrap();
            let (c1, c2) = r.cell_centre(i1, i2);
            let intervals = r.cell_intervals(i1, i2).to_vec();
            let (lo3, hi3) = (r.lower()[2], r.upper()[2]);
            for (start, end) in intervals {
                // The first and last joint-3 cell of the interval, unless at the joint limits.
                for edge in [
                    (start > lo3 + 1e-9).then_some(start),
                    (end < hi3 - 1e-9).then_some(end - s3),
                ]
                .into_iter()
                .flatten()
                {
                    for _ in 0..6 {
                        let q = [
                            c1 + (rng.next() - 0.5) * s1,
                            c2 + (rng.next() - 0.5) * s2,
                            edge + rng.next() * s3,
                        ];
                        let q4 = (rng.next() - 0.5) * 6.0;
                        assert!(
                            exact_free(
                                &robot,
                                &DAffine3::IDENTITY,
                                &obstacles,
                                &[q[0], q[1], q[2], q4, 0.5, 0.0]
                            ),
                            "boundary box point {q:?} collides"
                        );
                        checked += 1;
                    }
                }
            }
        }
    }
    assert!(checked > 100, "{checked}");
}

/// The arm space of the PUMA at the default resolution among `fx`'s obstacles, and the
/// wrist offset of `fx`'s gripper.
fn default_space(fx: &Fixture) -> (ArmSpace, DVec3) {
    let robot = puma();
    let space = ArmSpace::new(
        &robot,
        fx.pose_world_base,
        &fx.world(),
        ArmResolution::default(),
    )
    .unwrap();
    (
        space,
        gripper_wrist_offset(&robot, &fx.pose_flange_gripper).unwrap(),
    )
}

#[test]
fn lazy_fill_touches_only_needed_cells() {
    let fx = code_vertical();
    let (mut space, wrist) = default_space(fx);
    space
        .wrist_plane(&fx.pose_world_grasp, &fx.frame, wrist)
        .unwrap();
    let r = space.joint_regions();
    let [n1, n2, _] = r.cell_counts();
    let touched = r.stats().cells_touched as usize;
    assert!(
        touched > 0 && touched < n1 * n2 / 4,
        "{touched} of {}",
        n1 * n2
    );
    assert_eq!(r.filled_cells(), 0);
}

/// The scenes' finest cell (0.1 mm) with the robot: a 0.2 m window is too large for the eager
/// wrist plane (about 4800 cells a side, evaluated whole), but the lazy one, which the planner
/// uses, builds it and answers masks; every reference cell it leaves legal is exactly legal
/// (exact IK and collision tests at random θ of the slice), and it leaves some legal.
#[test]
fn the_finest_scene_cell_works_with_the_lazy_wrist_plane() {
    let fx = code_horizontal();
    let (mut space, wrist) = default_space(fx);
    let frame = Frame::new([-0.1, -0.1], 1e-4, 2000, 2000).unwrap();
    let e = space
        .wrist_plane(&fx.pose_world_grasp, &frame, wrist)
        .unwrap_err();
    assert!(e.to_string().contains("too large"), "{e}");
    assert!(e.to_string().contains("lazy"), "{e}");
    let mut lazy = space
        .lazy_wrist_plane(&fx.pose_world_grasp, &frame, wrist)
        .unwrap();
    let slices = uniform_theta_slices(64);
    let mut rng = SplitMix(0xf1e);
    let (mut marked_legal, mut forbidden) = (0u64, 0u64);
    for k in [0usize, 16, 40] {
        // A 30 × 30 block of reference cells near the part (the fixture's frame centre).
        let (i0, j0) = (985 + 10 * (k % 3) as i64, 985i64);
        let mask = Region::rect(frame.width, frame.height, i0, j0, i0 + 30, j0 + 30);
        for arm in ArmBranch::ALL {
            let got = lazy
                .forbidden_arm(&mut space, slices[k], arm, &mask)
                .unwrap();
            for _ in 0..25 {
                let i = i0 + (rng.next() * 30.0) as i64;
                let j = j0 + (rng.next() * 30.0) as i64;
                if got.contains(i, j) {
                    forbidden += 1;
                    continue;
                }
                let (t0, t1) = slices[k];
                let theta = t0 + rng.next() * (t1 - t0);
                let [x, y] = frame.cell_center(i, j);
                marked_legal += 1;
                assert!(
                    exact_placement(fx, x, y, theta)[arm.index()],
                    "cell ({i}, {j}) slice {k} θ {theta} branch {arm} marked legal, exact test fails"
                );
            }
        }
    }
    assert!(
        marked_legal > 0,
        "nothing marked legal, the test is vacuous"
    );
    eprintln!(
        "0.1 mm cells: {marked_legal} samples marked legal (all exact), {forbidden} forbidden; {:?}",
        lazy.stats()
    );
}

// --- The lazy arm constraint against the eager one -----------------------------------------

/// A random mask of reference cells: a union of rectangles, scattered cells, or everything.
fn random_mask(rng: &mut SplitMix, frame: &Frame) -> Region {
    let (w, h) = (frame.width, frame.height);
    let kind = (rng.next() * 4.0) as u32;
    let mut b = RegionBuilder::new(w, h);
    match kind {
        0 => return Region::full(w, h),
        1 => {
            // ~20 % of the cells, scattered.
            for j in 0..i64::from(h) {
                for i in 0..i64::from(w) {
                    if rng.next() < 0.2 {
                        b.push_cell(i, j);
                    }
                }
            }
        }
        _ => {
            for _ in 0..(1 + (rng.next() * 4.0) as u32) {
                let i0 = (rng.next() * f64::from(w)) as i64;
                let j0 = (rng.next() * f64::from(h)) as i64;
                let i1 = i0 + 1 + (rng.next() * 0.4 * f64::from(w)) as i64;
                let j1 = j0 + 1 + (rng.next() * 0.4 * f64::from(h)) as i64;
                for j in j0..j1 {
                    b.push(j, i0, i1);
                }
            }
        }
    }
    b.build()
}

/// `LazyWristPlane::forbidden` on a mask equals the eager constraint on that mask, cell for
/// cell, for uniform and odd θ slices, every branch, random masks and two call orders (each
/// with its own arm space, so the joint caches fill in different orders too); a small mask
/// evaluates fewer wrist cells than the eager plane.
#[test]
fn lazy_constraint_equals_eager_on_the_mask() {
    // Wrist cells of 4 frame cells refined twice, of 8 refined three times, of 4 refined once
    // (finest cells of 2 frame cells), and the default (2 frame cells refined once at 4 mm).
    let coarse = ArmResolution {
        wrist_cell: 0.016,
        refine_levels: 3,
        ..ArmResolution::default()
    };
    let deep = ArmResolution {
        wrist_cell: 0.032,
        refine_levels: 3,
        ..ArmResolution::default()
    };
    let shallow = ArmResolution {
        wrist_cell: 0.016,
        refine_levels: 1,
        ..ArmResolution::default()
    };
    let cases = [
        (code_vertical(), ArmResolution::default()),
        (code_horizontal(), ArmResolution::default()),
        (fig6(), ArmResolution::default()),
        (fig6(), coarse),
        (code_vertical(), deep),
        (code_horizontal(), shallow),
    ];
    for (case, (fx, resolution)) in cases.into_iter().enumerate() {
        let robot = puma();
        let wrist = gripper_wrist_offset(&robot, &fx.pose_flange_gripper).unwrap();
        let mut slices = uniform_theta_slices(16);
        slices.extend([(1.2, 1.35), (-0.4, 0.3), (3.0, 3.0), (5.9, 6.6)]);
        let mut eager_space =
            ArmSpace::new(&robot, fx.pose_world_base, &fx.world(), resolution).unwrap();
        let eager = eager_space
            .arm_constraint(&fx.pose_world_grasp, &fx.frame, wrist, &slices)
            .unwrap();
        let eager_cells = eager_space.stats().wrist_cells;
        let mut rng = SplitMix(0x1a2b_u64.wrapping_add(case as u64));
        // Mostly (slice, branch) pairs whose answer is neither empty nor everything.
        let area = u64::from(fx.frame.width * fx.frame.height);
        let interesting: Vec<(usize, ArmBranch)> = (0..slices.len())
            .flat_map(|k| ArmBranch::ALL.map(|arm| (k, arm)))
            .filter(|&(k, arm)| {
                let a = eager.forbidden_arm(k, arm).unwrap().area();
                a > 0 && a < area
            })
            .collect();
        assert!(interesting.len() >= 4, "{}: {interesting:?}", fx.name);
        let queries: Vec<(usize, ArmBranch, Region)> = (0..14)
            .map(|_| {
                let (k, arm) = if rng.next() < 0.75 {
                    interesting[(rng.next() * interesting.len() as f64) as usize]
                } else {
                    (
                        (rng.next() * slices.len() as f64) as usize,
                        ArmBranch::ALL[(rng.next() * 4.0) as usize],
                    )
                };
                (k, arm, random_mask(&mut rng, &fx.frame))
            })
            .collect();
        for order in [false, true] {
            let mut space =
                ArmSpace::new(&robot, fx.pose_world_base, &fx.world(), resolution).unwrap();
            let mut lazy = space
                .lazy_wrist_plane(&fx.pose_world_grasp, &fx.frame, wrist)
                .unwrap();
            assert_eq!(lazy.stats().wrist_cells, 0);
            let mut idx: Vec<usize> = (0..queries.len()).collect();
            if order {
                idx.reverse();
            }
            let mut nonempty = 0;
            for q in idx {
                let (k, arm, mask) = &queries[q];
                let got = lazy
                    .forbidden_arm(&mut space, slices[*k], *arm, mask)
                    .unwrap();
                let want = eager.forbidden_arm(*k, *arm).unwrap().intersection(mask);
                assert_eq!(
                    got,
                    want,
                    "{} case {case}: slice {k} {:?} branch {arm}, order {order}: {} cells differ",
                    fx.name,
                    slices[*k],
                    got.symmetric_difference(&want).area()
                );
                nonempty += usize::from(!want.is_empty() && want != *mask);
            }
            assert!(nonempty > 0, "{}: every answer trivial", fx.name);
        }
        // The full-frame answer through a full mask, for every branch, via a Branch.
        let mut space = ArmSpace::new(&robot, fx.pose_world_base, &fx.world(), resolution).unwrap();
        let mut lazy = space
            .lazy_wrist_plane(&fx.pose_world_grasp, &fx.frame, wrist)
            .unwrap();
        let full = Region::full(fx.frame.width, fx.frame.height);
        let one = Region::rect(fx.frame.width, fx.frame.height, 10, 10, 11, 11);
        let k = 4;
        let b0 = handey_kinematics::Branch::from_index(0).unwrap();
        let single = lazy.forbidden(&mut space, slices[k], b0, &one).unwrap();
        assert_eq!(single, eager.forbidden(k, b0).unwrap().intersection(&one));
        let small = lazy.stats().wrist_cells;
        assert!(
            small > 0 && small * 4 < eager_cells,
            "{}: one reference cell evaluated {small} wrist cells, eager {eager_cells}",
            fx.name
        );
        for arm in ArmBranch::ALL {
            let got = lazy
                .forbidden_arm(&mut space, slices[k], arm, &full)
                .unwrap();
            assert_eq!(&got, eager.forbidden_arm(k, arm).unwrap(), "{}", fx.name);
        }
        // Another arm space is refused.
        let mut other = ArmSpace::new(&robot, fx.pose_world_base, &fx.world(), resolution).unwrap();
        assert!(
            lazy.forbidden_arm(&mut other, slices[k], ArmBranch::ALL[0], &full)
                .is_err()
        );
    }
}

#[test]
fn errors_name_the_bad_input() {
    let robot = puma();
    let bad = ArmResolution {
        wrist_cell: -1.0,
        ..ArmResolution::default()
    };
    let e = ArmSpace::new(
        &robot,
        DAffine3::IDENTITY,
        &World::from_solids(Placement::Holding, Vec::new()),
        bad,
    )
    .err()
    .unwrap();
    assert!(e.to_string().contains("wrist_cell"), "{e}");
    let mut space = ArmSpace::new(
        &robot,
        DAffine3::IDENTITY,
        &World::from_solids(Placement::Holding, Vec::new()),
        ArmResolution::default(),
    )
    .unwrap();
    let frame = Frame::new([0.0, 0.0], 0.01, 4, 4).unwrap();
    let e = space
        .arm_constraint(
            &DAffine3::IDENTITY,
            &frame,
            DVec3::new(0.0, 0.0, -0.14),
            &[(1.0, 0.5)],
        )
        .err()
        .unwrap();
    assert!(e.to_string().contains("θ slice 0"), "{e}");
    let huge = Frame::new([0.0, 0.0], 0.001, 5000, 5000).unwrap();
    let e = space
        .wrist_plane(&DAffine3::IDENTITY, &huge, DVec3::new(0.0, 0.0, -0.14))
        .err()
        .unwrap();
    assert!(e.to_string().contains("too large"), "{e}");
}

/// Miss shares for several resolutions (run with `--ignored --nocapture`; for the notes).
#[test]
#[ignore]
fn miss_share_survey() {
    let base = code_horizontal();
    let fig = fig6();
    for (label, fx0) in [("code-horizontal", base), ("fig6-pickup", fig)] {
        for slices in [16usize, 64] {
            for (q, wc, levels, refine) in [
                (2.0f64, 0.016, 0u32, false),
                (2.0, 0.008, 0, false),
                (2.0, 0.008, 0, true),
                (2.0, 0.008, 2, true),
                (2.0, 0.016, 3, true),
                (1.0, 0.008, 2, true),
                (2.0, 0.004, 1, true),
                (2.0, 0.002, 0, true),
            ] {
                let res = ArmResolution {
                    joints: JointResolution {
                        q12: q.to_radians(),
                        q3: q.to_radians(),
                    },
                    wrist_cell: wc,
                    refine_levels: levels,
                    refine,
                    ..ArmResolution::default()
                };
                let t = std::time::Instant::now();
                let fx = build_fixture_with(
                    "survey",
                    fx0.pose_world_base,
                    fx0.obstacles.clone(),
                    fx0.pose_world_grasp,
                    fx0.pose_flange_gripper,
                    // The scenes' resolution: 2 mm cells.
                    Frame::new([-0.16, -0.16], 0.002, 160, 160).unwrap(),
                    slices,
                    res,
                );
                let dt = t.elapsed();
                let mut rng = SplitMix(1);
                let (mut legal, mut missed) = (0u64, 0u64);
                for _ in 0..600 {
                    let i = (rng.next() * f64::from(fx.frame.width)) as i64;
                    let j = (rng.next() * f64::from(fx.frame.height)) as i64;
                    let k = (rng.next() * slices as f64) as usize;
                    let (t0, t1) = fx.constraint.theta_slices[k];
                    let theta = t0 + rng.next() * (t1 - t0);
                    let [x, y] = fx.frame.cell_center(i, j);
                    let exact = exact_placement(&fx, x, y, theta);
                    for arm in ArmBranch::ALL {
                        if exact[arm.index()] {
                            legal += 1;
                            if fx.constraint.forbidden_arm(k, arm).unwrap().contains(i, j) {
                                missed += 1;
                            }
                        }
                    }
                }
                eprintln!(
                    "{label}: {slices} slices, joints {q}°, wrist cell {wc} m, {levels} refinements, direct {refine}: miss {:.1}% of {legal} ({dt:?} incl. building the test robot)",
                    100.0 * missed as f64 / legal.max(1) as f64
                );
            }
        }
    }
}

/// Miss shares at the planner's resolution (2 mm cells, 64 θ slices, the default
/// `ArmResolution`), against exact IK + exact collision tests of links 1–4: pointwise (a
/// random configuration of a random cell and slice, exactly legal, marked forbidden) and per
/// unit (a cell × slice exactly legal at its corners and centre for 9 θ across the slice, i.e.
/// legal as a whole as far as sampling tells, marked forbidden: the loss beyond the slice
/// quantization). Also checks that nothing marked legal is exactly illegal. Run with
/// `--ignored --nocapture` (about a minute); the figures go to the report.
#[test]
#[ignore]
fn miss_share_at_planner_resolution() {
    for (label, fx0) in [
        ("code-horizontal", code_horizontal()),
        ("fig6-pickup", fig6()),
    ] {
        let t = std::time::Instant::now();
        let fx = build_fixture_with(
            label,
            fx0.pose_world_base,
            fx0.obstacles.clone(),
            fx0.pose_world_grasp,
            fx0.pose_flange_gripper,
            Frame::new([-0.16, -0.16], 0.002, 160, 160).unwrap(),
            64,
            ArmResolution::default(),
        );
        let build = t.elapsed();
        planner_resolution_misses(label, &fx, build);
    }
}

/// The pointwise and per-unit miss shares of `fx` (160 × 160 cells, 64 slices) and the wrist
/// plane's, printed; panics on a placement marked legal that the exact test rejects.
fn planner_resolution_misses(label: &str, fx: &Fixture, build: std::time::Duration) {
    {
        let c = &fx.constraint;
        // The wrist plane alone: exactly legal wrist positions (an arm solution of the branch
        // with links 1–4 free) outside `wrist_ok`.
        {
            let w = &c.wrist;
            let mut rng = SplitMix(77);
            let (mut ok, mut miss) = (0u64, 0u64);
            for _ in 0..3000 {
                let i = (rng.next() * f64::from(w.frame.width)) as i32;
                let j = (rng.next() * f64::from(w.frame.height)) as i32;
                let x = w.frame.origin[0] + (f64::from(i) + 0.5) * w.frame.cell;
                let y = w.frame.origin[1] + (f64::from(j) + 0.5) * w.frame.cell;
                let p_base = fx.pose_world_base.inverse().transform_point3(
                    fx.pose_world_grasp
                        .transform_point3(DVec3::new(x, y, w.n_offset)),
                );
                let flange = DAffine3::from_translation(
                    p_base + DVec3::Z * fx.robot_free.wrist_to_flange().unwrap(),
                );
                for s in fx.robot_free.ik(&flange) {
                    let arm = ArmBranch::of(s.branch);
                    if s.branch.index() % 2 == 1 {
                        continue;
                    }
                    if exact_free(&fx.robot_free, &fx.pose_world_base, &fx.obstacles, &s.q) {
                        ok += 1;
                        miss += u64::from(!w.wrist_ok(arm).contains(i64::from(i), i64::from(j)));
                    }
                }
            }
            eprintln!(
                "{label}: wrist plane: {:.1} % of {ok} exactly legal wrist positions outside wrist_ok",
                100.0 * miss as f64 / ok.max(1) as f64
            );
        }
        let mut rng = SplitMix(0x0ddba11);
        let (mut legal, mut missed, mut unit_legal, mut unit_missed) = (0u64, 0u64, 0u64, 0u64);
        for _ in 0..500 {
            let i = (rng.next() * 160.0) as i64;
            let j = (rng.next() * 160.0) as i64;
            let k = (rng.next() * 64.0) as usize;
            let (t0, t1) = c.theta_slices[k];
            let theta = t0 + rng.next() * (t1 - t0);
            let [x, y] = fx.frame.cell_center(i, j);
            let exact = exact_placement(fx, x, y, theta);
            let h = 0.5 * fx.frame.cell;
            let mut unit = [true; 4];
            for (dx, dy) in [(0.0, 0.0), (-h, -h), (h, h), (-h, h), (h, -h)] {
                for s in 0..=8 {
                    let th = t0 + (t1 - t0) * f64::from(s) / 8.0;
                    let e = exact_placement(fx, x + dx, y + dy, th);
                    for a in 0..4 {
                        unit[a] &= e[a];
                    }
                }
            }
            for arm in ArmBranch::ALL {
                let forbidden = c.forbidden_arm(k, arm).unwrap().contains(i, j);
                let a = arm.index();
                if !forbidden {
                    assert!(
                        exact[a],
                        "{label}: ({i}, {j}) slice {k} {arm} marked legal, illegal at θ {theta}"
                    );
                }
                if exact[a] {
                    legal += 1;
                    missed += u64::from(forbidden);
                }
                if unit[a] {
                    unit_legal += 1;
                    unit_missed += u64::from(forbidden);
                }
            }
        }
        eprintln!(
            "{label} (2 mm, 64 slices, default resolution; built in {build:?}): pointwise miss {:.1} % of {legal}; per unit {:.1} % of {unit_legal}",
            100.0 * missed as f64 / legal.max(1) as f64,
            100.0 * unit_missed as f64 / unit_legal.max(1) as f64
        );
    }
}

/// `robot` with its wrist joints (4–6) free over a full turn, loaded from a copy of its URDF
/// with those joints' limits replaced (the exact reference's IK; the arm constraint does not
/// model the wrist joints' limits). `package://` meshes resolve through `ROS_PACKAGE_PATH`.
fn free_wrist(robot: &Robot, urdf: &std::path::Path, dir: &std::path::Path) -> Robot {
    let mut text = std::fs::read_to_string(urdf).unwrap();
    for name in &robot.chain().joint_names()[3..] {
        let start = text.find(&format!("<joint name=\"{name}\"")).unwrap();
        let end = start + text[start..].find("</joint>").unwrap();
        let block = &text[start..end];
        let l = block.find("<limit").unwrap();
        let le = l + block[l..].find("/>").unwrap();
        let limit = &block[l..le];
        let attr = |limit: &str, key: &str, value: &str| {
            let k = limit.find(&format!("{key}=\"")).unwrap();
            let v0 = k + key.len() + 2;
            let v1 = v0 + limit[v0..].find('"').unwrap();
            format!("{}{value}{}", &limit[..v0], &limit[v1..])
        };
        let new = attr(
            &attr(limit, "lower", "-3.14159265358"),
            "upper",
            "3.14159265358",
        );
        let block = format!("{}{new}{}", &block[..l], &block[le..]);
        text = format!("{}{block}{}", &text[..start], &text[end..]);
    }
    let path = dir.join("free-wrist.urdf");
    std::fs::write(&path, text).unwrap();
    let mut spec = handey_kinematics::RobotSpec::new(&path);
    spec.opw = handey_kinematics::OpwSource::Derived;
    Robot::load(&spec).unwrap()
}

/// Miss shares of the arm constraint at the planner's resolution for the scenes named in
/// `HANDEY_MISS_SCENES` (comma-separated scene files; robots as the scenes name them, their
/// packages through `ROS_PACKAGE_PATH`): pickup, the best feature pair, as
/// [`miss_share_at_planner_resolution`]. Run with `--ignored --nocapture`; for the notes on
/// robots the project does not ship.
#[test]
#[ignore]
fn miss_share_of_scenes() {
    let Ok(list) = std::env::var("HANDEY_MISS_SCENES") else {
        eprintln!("miss_share_of_scenes: SKIPPED, set HANDEY_MISS_SCENES to scene files");
        return;
    };
    for path in list.split(',').filter(|p| !p.is_empty()) {
        let scene = handey_scene::Scene::load(path).unwrap();
        let robot = Robot::load(&handey_kinematics::RobotSpec::new(&scene.robot.urdf)).unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let robot_free = free_wrist(&robot, &scene.robot.urdf, tmp.path());
        let pair = &scene.feature_pairs[0];
        let t = std::time::Instant::now();
        let fx = build_fixture_for(
            "scene",
            &robot,
            robot_free,
            scene.robot.base.to_affine(),
            World::new(&scene, Placement::Pickup)
                .unwrap()
                .solids()
                .to_vec(),
            scene.part.pickup.to_affine() * pair.frame.pose_object_grasp,
            scene.gripper.pose_flange_gripper(),
            Frame::new([-0.16, -0.16], 0.002, 160, 160).unwrap(),
            64,
            ArmResolution::default(),
        );
        planner_resolution_misses(
            &format!("{} ({})", scene.name, robot.name()),
            &fx,
            t.elapsed(),
        );
    }
}
