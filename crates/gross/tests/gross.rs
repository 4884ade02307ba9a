//! Integration tests of the gross-motion planner on the fixtures' PUMA 560.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::path::Path;

use glam::{DAffine3, DVec3};
use handey_gross::{
    Body, CollisionModel, Endpoint, GrossError, JointPath, PlannerSettings, Resolution, plan,
};
use handey_kinematics::Robot;
use handey_scene::{Gripper, GripperPart, Polyhedron};
use handey_world::{Placement, Solid, World};
use parry3d_f64::query::distance;
use parry3d_f64::shape::SharedShape;
use proptest::prelude::*;

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures");

fn robot() -> Robot {
    Robot::from_urdf_file(format!("{FIXTURES}/robots/puma560.urdf")).unwrap()
}

fn gripper() -> Gripper {
    Gripper::load(Path::new(&format!("{FIXTURES}/grippers/parallel-jaw.ron"))).unwrap()
}

fn base() -> DAffine3 {
    DAffine3::from_translation(DVec3::new(0.0, 0.0, -0.6718))
}

/// An axis-aligned box obstacle from its world min and max corners.
fn block(name: &str, min: [f64; 3], max: [f64; 3]) -> Solid {
    let (min, max) = (DVec3::from_array(min), DVec3::from_array(max));
    let h = 0.5 * (max - min);
    Solid::from_shape(
        name,
        SharedShape::cuboid(h.x, h.y, h.z),
        DAffine3::from_translation(0.5 * (min + max)),
    )
    .unwrap()
}

fn table() -> Solid {
    block("table", [0.2, -0.45, -0.45], [0.9, 0.45, -0.4])
}

/// Hand down over the table: flange at (0.5, -0.3, -0.25) and, by joint 1 only, at
/// (0.5, 0.3, -0.25) (IK of the fixtures' PUMA, branch front-up-flip); fingertips at z = -0.345.
const START: [f64; 6] = [
    -0.280_157_614,
    0.479_291_762,
    -3.143_629_29,
    0.0,
    -0.477_255_125,
    0.0,
];
const GOAL: [f64; 6] = [
    0.800_681_386,
    0.479_291_762,
    -3.143_629_29,
    0.0,
    -0.477_255_125,
    0.0,
];

/// The opening of the fingers while holding the 3 cm part.
const OPENING: f64 = 0.03;

fn held_block() -> Polyhedron {
    Polyhedron::cuboid([0.03, 0.03, 0.08], Path::new("test"), "rod").unwrap()
}

fn arm_with_gripper(obstacles: &[Solid]) -> CollisionModel {
    CollisionModel::new(
        &robot(),
        base(),
        &World::from_solids(Placement::Pickup, obstacles.to_vec()),
    )
    .unwrap()
    .with_gripper(&gripper(), OPENING)
    .unwrap()
}

fn arm_holding(obstacles: &[Solid]) -> CollisionModel {
    let g = gripper();
    arm_with_gripper(obstacles)
        .with_held_part(
            "rod",
            &held_block(),
            g.pose_flange_gripper(),
            DAffine3::IDENTITY,
        )
        .unwrap()
}

/// Every moving body at `q`, placed in the world, computed independently of the model: links
/// 1-6 from forward kinematics, the gripper boxes and optionally the held rod (a cuboid).
fn bodies(
    robot: &Robot,
    q: &[f64; 6],
    holding: bool,
) -> Vec<(SharedShape, parry3d_f64::math::Pose)> {
    let g = gripper();
    let poses = robot.link_poses_world(&base(), q);
    let mut out = Vec::new();
    for (pose_world_link, shapes) in poses.iter().zip(robot.link_collision_shapes()).skip(1) {
        for s in shapes {
            out.push((s.shape.clone(), s.parry_pose_world_shape(pose_world_link)));
        }
    }
    let pose_world_gripper = poses[6] * robot.chain().pose_link6_flange() * g.pose_flange_gripper();
    for part in [
        GripperPart::FingerPos,
        GripperPart::FingerNeg,
        GripperPart::Body,
        GripperPart::Flange,
    ] {
        let b = g.part_box(part, OPENING);
        let h = b.half_extents;
        out.push((
            SharedShape::cuboid(h.x, h.y, h.z),
            handey_world::affine_to_parry(
                &(pose_world_gripper * DAffine3::from_translation(b.centre)),
            ),
        ));
    }
    if holding {
        out.push((
            SharedShape::cuboid(0.015, 0.015, 0.04),
            handey_world::affine_to_parry(&pose_world_gripper),
        ));
    }
    out
}

/// Brute reference: some body at distance 0 from some (convex) obstacle.
fn brute_collides(robot: &Robot, q: &[f64; 6], holding: bool, obstacles: &[Solid]) -> bool {
    bodies(robot, q, holding).iter().any(|(shape, pose)| {
        obstacles.iter().any(|o| {
            distance(pose, shape.as_ref(), o.pose(), o.shape().as_ref())
                .unwrap()
                .distance
                <= 0.0
        })
    })
}

/// Re-checks every segment of `path` at joint steps of at most `step` radians.
fn brute_path_free(path: &JointPath, holding: bool, obstacles: &[Solid], step: f64) -> bool {
    let robot = robot();
    path.configurations().windows(2).all(|w| {
        let (a, b) = (w[0], w[1]);
        let max_dq = (0..6).map(|i| (b[i] - a[i]).abs()).fold(0.0, f64::max);
        let n = (max_dq / step).ceil().max(1.0) as usize;
        (0..=n).all(|k| {
            let t = k as f64 / n as f64;
            let q: [f64; 6] = std::array::from_fn(|i| a[i] + t * (b[i] - a[i]));
            !brute_collides(&robot, &q, holding, obstacles)
        })
    })
}

fn wall_scene() -> Vec<Solid> {
    vec![
        table(),
        block("wall", [0.35, -0.02, -0.4], [0.75, 0.02, -0.1]),
    ]
}

fn barrier_scene() -> Vec<Solid> {
    vec![
        table(),
        block("barrier", [0.3, -0.02, -0.4], [0.8, 0.02, -0.36]),
    ]
}

#[test]
fn plans_around_a_wall_and_every_segment_is_free_at_fine_steps() {
    let obstacles = wall_scene();
    let model = arm_with_gripper(&obstacles);
    assert!(model.is_free(&START) && model.is_free(&GOAL));
    let (t, contact) = model
        .motion_collision(&START, &GOAL, &Resolution::default())
        .expect("the direct motion crosses the wall");
    assert!(t > 0.0 && t < 1.0);
    assert_eq!(contact.obstacle, "wall");
    let path = plan(&model, &START, &GOAL, &PlannerSettings::default()).unwrap();
    assert_eq!(path.start(), START);
    assert_eq!(path.goal(), GOAL);
    assert!(path.segment_count() >= 2);
    assert!(path.s().windows(2).all(|w| w[0] <= w[1]));
    assert!(brute_path_free(&path, false, &obstacles, 0.002));
    for w in path.configurations().windows(2) {
        assert!(model.motion_free(&w[0], &w[1], &Resolution::default()));
    }
    for q in path.configurations() {
        assert!(model.robot().joint_limits().contains(q));
    }
}

#[test]
fn start_or_goal_in_collision_is_a_clear_error() {
    let obstacles = wall_scene();
    let model = arm_with_gripper(&obstacles);
    // The hand lowered into the table: joint 2 down.
    let mut low = START;
    low[1] -= 0.25;
    let contact = model.collision(&low).expect("lowered into the table");
    assert_eq!(contact.obstacle, "table");
    let e = plan(&model, &low, &GOAL, &PlannerSettings::default()).unwrap_err();
    match &e {
        GrossError::InCollision {
            which, obstacle, ..
        } => {
            assert_eq!(*which, Endpoint::Start);
            assert_eq!(obstacle, "table");
        }
        other => panic!("expected InCollision, got {other:?}"),
    }
    let text = e.to_string();
    assert_eq!(
        text,
        "bad input: start configuration in collision: gripper finger_pos touches obstacle \
         `table`; choose a collision-free start configuration"
    );
    let e = plan(&model, &START, &low, &PlannerSettings::default()).unwrap_err();
    assert!(
        matches!(
            e,
            GrossError::InCollision {
                which: Endpoint::Goal,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn outside_limits_or_non_finite_is_a_clear_error() {
    let model = arm_with_gripper(&wall_scene());
    let mut bad = START;
    bad[1] = 4.0; // joint 2 limit: 225° = 3.927 rad
    let e = plan(&model, &bad, &GOAL, &PlannerSettings::default()).unwrap_err();
    match &e {
        GrossError::OutsideLimits {
            which,
            joint,
            value,
            upper,
            ..
        } => {
            assert_eq!(*which, Endpoint::Start);
            assert_eq!(*joint, 2);
            assert_eq!(*value, 4.0);
            assert!((*upper - 3.926_990_816_987_241_4).abs() < 1e-12);
        }
        other => panic!("expected OutsideLimits, got {other:?}"),
    }
    assert!(
        e.to_string()
            .contains("start configuration outside the joint limits: joint 2"),
        "{e}"
    );
    let mut nan = GOAL;
    nan[4] = f64::NAN;
    let e = plan(&model, &START, &nan, &PlannerSettings::default()).unwrap_err();
    assert!(
        matches!(
            e,
            GrossError::NonFinite {
                which: Endpoint::Goal,
                joint: 5,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn same_seed_same_path() {
    let obstacles = wall_scene();
    let model = arm_with_gripper(&obstacles);
    let settings = PlannerSettings::default();
    let a = plan(&model, &START, &GOAL, &settings).unwrap();
    let b = plan(&model, &START, &GOAL, &settings).unwrap();
    assert_eq!(a, b);
    let other = PlannerSettings {
        seed: 12345,
        ..settings
    };
    let c = plan(&model, &START, &GOAL, &other).unwrap();
    assert_eq!(c, plan(&model, &START, &GOAL, &other).unwrap());
    assert!(brute_path_free(&c, false, &obstacles, 0.002));
}

#[test]
fn holding_the_part_changes_the_answer() {
    let obstacles = barrier_scene();
    let empty = arm_with_gripper(&obstacles);
    let holding = arm_holding(&obstacles);
    assert!(holding.is_free(&START) && holding.is_free(&GOAL));
    // The empty hand passes over the low barrier with the fingertips 1.5 cm above it ...
    assert!(empty.motion_free(&START, &GOAL, &Resolution::default()));
    assert!(brute_path_free(
        &JointPath::new(vec![START, GOAL]).unwrap(),
        false,
        &obstacles,
        0.002
    ));
    let direct = plan(&empty, &START, &GOAL, &PlannerSettings::default()).unwrap();
    assert_eq!(direct.configurations(), &[START, GOAL]);
    // ... the rod hanging 2 cm below the fingertips does not.
    let (_, contact) = holding
        .motion_collision(&START, &GOAL, &Resolution::default())
        .expect("the held rod hits the barrier");
    assert_eq!(contact.body, Body::HeldPart("rod".into()));
    assert_eq!(contact.obstacle, "barrier");
    assert!(!brute_path_free(
        &JointPath::new(vec![START, GOAL]).unwrap(),
        true,
        &obstacles,
        0.002
    ));
    let detour = plan(&holding, &START, &GOAL, &PlannerSettings::default()).unwrap();
    assert!(detour.segment_count() >= 2);
    assert!(detour.length() > direct.length());
    assert!(brute_path_free(&detour, true, &obstacles, 0.002));
}

#[test]
fn iteration_bound_gives_no_path() {
    let model = arm_with_gripper(&wall_scene());
    let settings = PlannerSettings {
        max_iterations: 1,
        ..PlannerSettings::default()
    };
    let e = plan(&model, &START, &GOAL, &settings).unwrap_err();
    match e {
        GrossError::NoPath {
            iterations,
            start_nodes,
            goal_nodes,
            ..
        } => {
            assert_eq!(iterations, 1);
            assert!(start_nodes >= 1 && goal_nodes >= 1);
        }
        other => panic!("expected NoPath, got {other:?}"),
    }
}

#[test]
fn mesh_obstacle_is_a_solid() {
    // A non-convex L prism (a triangle mesh) so large that the whole moving arm lies inside its
    // corner block, clear of its surface: only the containment test can see the collision.
    let l = Polyhedron::prism(
        &[
            [0.0, 0.0],
            [6.0, 0.0],
            [6.0, 2.0],
            [2.0, 2.0],
            [2.0, 6.0],
            [0.0, 6.0],
        ],
        6.0,
        Path::new("test"),
        "L",
    )
    .unwrap();
    assert!(!l.is_convex());
    let obstacle = Solid::from_polyhedron(
        "L",
        &l,
        DAffine3::from_translation(DVec3::new(-1.0, 0.0, -1.5)),
    )
    .unwrap();
    assert!(obstacle.shape().as_trimesh().is_some());
    let model = arm_with_gripper(std::slice::from_ref(&obstacle));
    let contact = model.collision(&START).expect("the arm lies inside the L");
    assert_eq!(contact.obstacle, "L");
    assert_eq!(
        contact.body,
        Body::Link {
            index: 1,
            name: "link1".into()
        }
    );
    // Moved away, the L is clear.
    let far = Solid::from_polyhedron(
        "L",
        &l,
        DAffine3::from_translation(DVec3::new(5.0, 0.0, -1.5)),
    )
    .unwrap();
    assert!(arm_with_gripper(&[far]).is_free(&START));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The model's configuration test agrees with the brute distance reference.
    #[test]
    fn collision_matches_brute_reference(
        dq in proptest::array::uniform6(-0.6f64..0.6),
        holding in any::<bool>(),
    ) {
        let obstacles = wall_scene();
        let model = if holding { arm_holding(&obstacles) } else { arm_with_gripper(&obstacles) };
        let mid: [f64; 6] = std::array::from_fn(|i| 0.5 * (START[i] + GOAL[i]) + dq[i]);
        let q = model.robot().joint_limits().wrap_into(&mid).unwrap_or(mid);
        prop_assert_eq!(model.is_free(&q), !brute_collides(model.robot(), &q, holding, &obstacles));
    }

    /// Between consecutive checked configurations no point of a moving body (sampled: box
    /// corners and centres) travels farther than `max_point_step`.
    #[test]
    fn point_step_bound_holds(
        qa in proptest::array::uniform6(-1.5f64..1.5),
        qb in proptest::array::uniform6(-1.5f64..1.5),
    ) {
        let model = arm_holding(&[]);
        let resolution = Resolution { max_joint_step: 10.0, max_point_step: 0.02 };
        let n = model.steps(&qa, &qb, &resolution);
        let robot = model.robot();
        let points = |q: &[f64; 6]| -> Vec<DVec3> {
            bodies(robot, q, true)
                .iter()
                .flat_map(|(shape, pose)| {
                    let aabb = shape.compute_local_aabb();
                    let mut v: Vec<DVec3> = aabb.vertices().iter().map(|p| *pose * *p).collect();
                    v.push(*pose * aabb.center());
                    v
                })
                .collect()
        };
        let sub = 16;
        for k in 0..n {
            let mut travelled: Option<Vec<f64>> = None;
            let mut prev = points(&lerp(&qa, &qb, k as f64 / n as f64));
            for j in 1..=sub {
                let t = (k as f64 + j as f64 / sub as f64) / n as f64;
                let now = points(&lerp(&qa, &qb, t));
                let d: Vec<f64> = prev.iter().zip(&now).map(|(a, b)| a.distance(*b)).collect();
                travelled = Some(match travelled {
                    None => d,
                    Some(acc) => acc.iter().zip(&d).map(|(a, b)| a + b).collect(),
                });
                prev = now;
            }
            let worst = travelled.unwrap().into_iter().fold(0.0, f64::max);
            prop_assert!(worst <= 0.02 + 1e-12, "step {k}/{n}: a point moved {worst} m");
        }
    }
}

fn lerp(a: &[f64; 6], b: &[f64; 6], t: f64) -> [f64; 6] {
    std::array::from_fn(|i| a[i] + t * (b[i] - a[i]))
}

#[test]
fn fixture_scene_transit_holding_the_part() {
    let scene = handey_scene::Scene::load(format!("{FIXTURES}/scenes/fig6-sample.ron")).unwrap();
    let robot = robot();
    let pose_world_base = scene.robot.base.to_affine();
    // Empty-hand motions see the part as an obstacle; the transit does not.
    let pickup = World::new(&scene, Placement::Pickup).unwrap();
    assert_eq!(pickup.solids().len(), scene.obstacles.len() + 1);
    let transit = World::new(&scene, Placement::Holding).unwrap();
    assert_eq!(transit.solids().len(), scene.obstacles.len());
    let g = &scene.gripper;
    // The part centred between the fingers.
    let pose_gripper_part = DAffine3::from_translation(-scene.part.solid.centre_of_mass());
    let model = CollisionModel::new(&robot, pose_world_base, &transit)
        .unwrap()
        .with_gripper(g, 0.03)
        .unwrap()
        .with_held_part(
            &scene.part.name,
            &scene.part.solid,
            g.pose_flange_gripper(),
            pose_gripper_part,
        )
        .unwrap();
    // Hand down 30 cm above the table on either side of the workspace.
    let start = [
        -0.280_157_614,
        0.479_291_762,
        -3.143_629_29,
        0.0,
        -0.477_255_125,
        0.0,
    ];
    let mut high = start;
    high[2] += 0.6;
    let mut goal = high;
    goal[0] = 0.8;
    let path = plan(&model, &high, &goal, &PlannerSettings::default()).unwrap();
    let fine = Resolution {
        max_joint_step: 0.002,
        max_point_step: 0.001,
    };
    for w in path.configurations().windows(2) {
        assert!(model.motion_free(&w[0], &w[1], &fine));
    }
}

#[test]
fn held_part_against_the_arm_itself_is_a_collision() {
    // A 40 cm rod held so that it reaches back from the fingers along the forearm.
    let g = gripper();
    let rod = Polyhedron::cuboid([0.02, 0.02, 0.4], Path::new("test"), "rod").unwrap();
    let model = arm_with_gripper(&[])
        .with_held_part(
            "rod",
            &rod,
            g.pose_flange_gripper(),
            DAffine3::from_translation(DVec3::new(0.0, 0.0, -0.25)),
        )
        .unwrap();
    let q = [0.0, 0.5, -1.5, 0.0, 0.0, 0.0];
    let c = model.collision(&q).expect("the rod runs into the forearm");
    assert_eq!(c.body, Body::HeldPart("rod".into()));
    assert!(c.obstacle.starts_with("robot link"), "{}", c.obstacle);
    // Held normally (centred between the fingers), the same configuration is free.
    assert!(arm_holding(&[]).is_free(&q));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The coarse-to-fine check and the in-order check agree.
    #[test]
    fn motion_free_matches_motion_collision(
        da in proptest::array::uniform6(-0.8f64..0.8),
        db in proptest::array::uniform6(-0.8f64..0.8),
    ) {
        let model = arm_holding(&wall_scene());
        let qa: [f64; 6] = std::array::from_fn(|i| START[i] + da[i]);
        let qb: [f64; 6] = std::array::from_fn(|i| GOAL[i] + db[i]);
        let r = Resolution { max_joint_step: 0.05, max_point_step: 0.02 };
        prop_assert_eq!(model.motion_free(&qa, &qb, &r), model.motion_collision(&qa, &qb, &r).is_none());
    }
}

#[test]
fn attaching_again_replaces() {
    let g = gripper();
    let once = arm_holding(&[]);
    let twice = arm_holding(&[])
        .with_gripper(&g, OPENING)
        .unwrap()
        .with_held_part(
            "rod",
            &held_block(),
            g.pose_flange_gripper(),
            DAffine3::IDENTITY,
        )
        .unwrap();
    let text = format!("{twice:?}");
    assert_eq!(text.matches("Gripper(").count(), 4, "{text}");
    assert_eq!(text.matches("HeldPart(").count(), 1, "{text}");
    assert_eq!(once.sweep_radii(), twice.sweep_radii());
    // The held rod enlarges the sweep radius of every joint over the bare arm's.
    let bare = CollisionModel::new(
        &robot(),
        base(),
        &World::from_solids(Placement::Holding, Vec::new()),
    )
    .unwrap();
    assert!(
        bare.sweep_radii()
            .iter()
            .zip(once.sweep_radii())
            .all(|(b, h)| *b < h)
    );
}

/// The fixtures' PUMA with joints 2–6 confined to ±`half` rad around [`START`]'s values: a
/// narrow slot of joint space in which the hand can only swing about joint 1 at its height.
fn slot_robot(half: f64) -> Robot {
    let urdf = std::fs::read_to_string(format!("{FIXTURES}/robots/puma560.urdf")).unwrap();
    let opw = std::fs::read_to_string(format!("{FIXTURES}/robots/puma560.opw.ron")).unwrap();
    let mut joint = 0;
    let text: Vec<String> = urdf
        .lines()
        .map(|line| {
            if !line.trim_start().starts_with("<limit") {
                return line.to_string();
            }
            joint += 1;
            if joint == 1 {
                return line.to_string();
            }
            let v = START[joint - 1];
            format!(
                r#"    <limit lower="{}" upper="{}" effort="100" velocity="1.0"/>"#,
                v - half,
                v + half
            )
        })
        .collect();
    assert_eq!(joint, 6);
    Robot::from_urdf_str(&text.join("\n"), "slot.urdf", &opw, "puma560.opw.ron").unwrap()
}

#[test]
fn in_a_joint_space_slot_the_empty_arm_passes_and_the_holding_arm_does_not() {
    let obstacles = barrier_scene();
    let robot = slot_robot(0.005);
    let g = gripper();
    let empty = CollisionModel::new(
        &robot,
        base(),
        &World::from_solids(Placement::Pickup, obstacles.clone()),
    )
    .unwrap()
    .with_gripper(&g, OPENING)
    .unwrap();
    let holding = empty
        .clone()
        .with_held_part(
            "rod",
            &held_block(),
            g.pose_flange_gripper(),
            DAffine3::IDENTITY,
        )
        .unwrap();
    let settings = PlannerSettings {
        max_iterations: 300,
        ..PlannerSettings::default()
    };
    let path = plan(&empty, &START, &GOAL, &settings).unwrap();
    assert!(brute_path_free(&path, false, &obstacles, 0.002));
    let e = plan(&holding, &START, &GOAL, &settings).unwrap_err();
    assert!(
        matches!(
            e,
            GrossError::NoPath {
                iterations: 300,
                ..
            }
        ),
        "{e}"
    );
}

/// The fig6 fixture's pickup world (empty gripper) and holding world (part in the gripper).
fn fig6_models() -> [CollisionModel; 2] {
    let scene = handey_scene::Scene::load(format!("{FIXTURES}/scenes/fig6-sample.ron")).unwrap();
    let robot = robot();
    let base = scene.robot.base.to_affine();
    let g = &scene.gripper;
    let pickup = World::new(&scene, Placement::Pickup).unwrap();
    let holding = World::new(&scene, Placement::Holding).unwrap();
    let empty = CollisionModel::new(&robot, base, &pickup)
        .unwrap()
        .with_gripper(g, 0.046)
        .unwrap();
    let pose_gripper_part = DAffine3::from_translation(-scene.part.solid.centre_of_mass());
    let held = CollisionModel::new(&robot, base, &holding)
        .unwrap()
        .with_gripper(g, 0.03)
        .unwrap()
        .with_held_part(
            &scene.part.name,
            &scene.part.solid,
            g.pose_flange_gripper(),
            pose_gripper_part,
        )
        .unwrap();
    [empty, held]
}

/// The certified motion check against the dense sampled check at a 4× finer resolution on
/// random motions near the fig6 table: it never calls a motion free that the dense check finds
/// colliding (nor one whose start collides); how often it refuses a motion the dense check
/// passes is printed.
#[test]
fn certified_motion_is_never_free_where_the_dense_check_collides() {
    let fine = Resolution {
        max_joint_step: 0.0025,
        max_point_step: 0.00125,
    };
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    for model in fig6_models() {
        let limits = *model.robot().joint_limits();
        let (mut both_free, mut both_blocked, mut refused) = (0, 0, 0);
        for _ in 0..300 {
            // Around the hand-down pose over the table, so that many motions graze something.
            let q = |next: &mut dyn FnMut() -> f64| -> [f64; 6] {
                std::array::from_fn(|i| {
                    let v = START[i] + 0.9 * (2.0 * next() - 1.0);
                    v.clamp(limits.lower[i], limits.upper[i])
                })
            };
            let qa = q(&mut next);
            let qb = q(&mut next);
            let certified = model.motion_certified(&qa, &qb);
            let dense = model.is_free(&qa) && model.motion_collision(&qa, &qb, &fine).is_none();
            assert!(
                !certified || dense,
                "certified free, dense collides: {qa:?} → {qb:?}"
            );
            match (certified, dense) {
                (true, true) => both_free += 1,
                (false, false) => both_blocked += 1,
                _ => refused += 1,
            }
        }
        println!(
            "certified vs dense (4x finer): {both_free} both free, {both_blocked} both blocked, \
             {refused} refused by the certified check only"
        );
        assert!(
            both_free > 20 && both_blocked > 20,
            "the sample covers both outcomes"
        );
    }
}
