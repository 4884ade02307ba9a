//! The paper's scenarios (Figures 1–6, `fixtures/scenes/fig*`): the obvious choice — the most
//! stable feature pair, its most stable grasp point, in the θ slice the planner tries first —
//! fails where the paper says it does (independent exact checks), and the planner with the
//! robot returns a verified plan that avoids the failure. The `fig*_counterfactual_*` tests
//! remove the obstacle, move the putdown or widen the joint limit the fixture names, and the
//! obvious grasp becomes the plan.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::f64::consts::TAU;
use std::sync::OnceLock;

use glam::{DAffine3, DVec3};
use handey_gross::{CollisionModel, Resolution};
use handey_kinematics::{Robot, Table};

mod common;
use common::small_table;
use handey_planner::{
    ArmInputs, Config, MotionOptions, PlanOptions, PlanReport, Planner, PlannerError, SegmentName,
    Stage, slice_centre, slice_of,
};
use handey_projection::project;
use handey_scene::{FeaturePair, GripperPart, Scene};
use handey_world::{Placement as Phase, World};

fn scene_path(name: &str) -> String {
    format!(
        "{}/../../fixtures/scenes/{name}.ron",
        env!("CARGO_MANIFEST_DIR")
    )
}

/// The robot and a small orientation-range table over the default workspace box (every
/// fixture uses the same robot and gripper), built once per test binary.
struct Arm {
    robot: Robot,
    table: Table,
}

fn arm() -> &'static Arm {
    static ARM: OnceLock<Arm> = OnceLock::new();
    ARM.get_or_init(|| {
        let scene = Scene::load(scene_path("fig6-sample")).unwrap();
        let robot = Robot::from_urdf_file(&scene.robot.urdf).unwrap();
        let table = small_table(&robot, &scene);
        Arm { robot, table }
    })
}

/// The naive grasp: the most stable feature pair, the gripper at the slice whose θ points the
/// flange most upwards at pickup, and the grasp-candidate cell nearest the projected centre of
/// mass among those that pass every check at pickup (gripper free closed and open, IK exists):
/// the most stable grasp, checked only at pickup.
struct Naive {
    pair: FeaturePair,
    grasp: Config,
}

fn naive(scene: &Scene) -> Naive {
    let planner = Planner::new(scene, None, PlanOptions::default());
    let pair = planner.feature_pairs().unwrap().remove(0);
    let projection = project(scene, &pair).unwrap();
    let frame = projection.frame;
    // Flange direction in the grasp plane: (cos θ, sin θ); its world z at pickup.
    let r = (scene.part.pickup.to_affine() * pair.frame.pose_object_grasp).matrix3;
    let up = r.y_axis.z.atan2(r.x_axis.z);
    let n = scene.resolution.theta_slices as usize;
    let theta = slice_centre(slice_of(up, n), n);
    let mut cells = Vec::new();
    for (j, a, b) in projection.grasp_candidates.runs() {
        for i in a..b {
            let c = frame.cell_center(i64::from(i), i64::from(j));
            cells.push((c[0].hypot(c[1]), j, i, c));
        }
    }
    cells.sort_by(|a, b| a.0.total_cmp(&b.0).then((a.1, a.2).cmp(&(b.1, b.2))));
    let world = World::new(scene, Phase::Pickup).unwrap();
    let grasp = cells
        .iter()
        .map(|&(_, _, _, [x, y])| Config { x, y, theta })
        .find(|c| {
            [closed(&pair), open(scene, &pair)]
                .iter()
                .all(|&o| gripper_hit(scene, &world, &pair, c, o).is_none())
                && ik_count(scene, &pair, Phase::Pickup, c) > 0
        })
        .expect("a grasp of the most stable pair passes the pickup checks");
    Naive { pair, grasp }
}

fn pose_of(scene: &Scene, phase: Phase) -> DAffine3 {
    match phase {
        Phase::Pickup => scene.part.pickup.to_affine(),
        Phase::Putdown | Phase::Holding => scene.part.putdown.to_affine(),
    }
}

/// The first solid the gripper's four boxes touch at `c`, fingers `opening` apart (exact,
/// parry3d-f64 through the planner's `World` of one phase, the part itself included).
fn gripper_hit(
    scene: &Scene,
    world: &World,
    pair: &FeaturePair,
    c: &Config,
    opening: f64,
) -> Option<String> {
    let pose = pair
        .frame
        .pose_world_gripper(&pose_of(scene, world.placement()), c.x, c.y, c.theta);
    GripperPart::ALL.iter().find_map(|&part| {
        let b = scene.gripper.part_box(part, opening);
        world
            .box_hit(
                &(pose * DAffine3::from_translation(b.centre)),
                b.half_extents,
            )
            .map(str::to_string)
    })
}

/// [`gripper_hit`] in `phase`.
fn hit_at(
    scene: &Scene,
    pair: &FeaturePair,
    phase: Phase,
    c: &Config,
    opening: f64,
) -> Option<String> {
    gripper_hit(scene, &World::new(scene, phase).unwrap(), pair, c, opening)
}

/// Fingers closed on the faces (1 µm off each, so touching the grasped faces is no collision).
fn closed(pair: &FeaturePair) -> f64 {
    pair.distance + 2e-6
}

fn open(scene: &Scene, pair: &FeaturePair) -> f64 {
    scene.gripper.approach_opening(pair.distance)
}

/// IK solutions within the joint limits for the gripper at `c` (any branch).
fn ik_count(scene: &Scene, pair: &FeaturePair, phase: Phase, c: &Config) -> usize {
    let a = arm();
    let pose = pair
        .frame
        .pose_world_gripper(&pose_of(scene, phase), c.x, c.y, c.theta);
    let base = scene.robot.base.to_affine();
    a.robot
        .ik_tool(
            &(base.inverse() * pose),
            &scene.gripper.pose_flange_gripper(),
        )
        .len()
}

/// The naive grasp passes every check at pickup: gripper free closed and open, IK exists.
fn assert_fine_at_pickup(scene: &Scene, n: &Naive) {
    for opening in [closed(&n.pair), open(scene, &n.pair)] {
        assert_eq!(
            hit_at(scene, &n.pair, Phase::Pickup, &n.grasp, opening),
            None,
            "{}: naive grasp collides at pickup (opening {opening})",
            scene.name
        );
    }
    assert!(
        ik_count(scene, &n.pair, Phase::Pickup, &n.grasp) > 0,
        "{}: naive grasp has no IK at pickup",
        scene.name
    );
}

/// The scene's feature pair the plan uses.
fn planned_pair<'s>(scene: &'s Scene, report: &PlanReport) -> &'s FeaturePair {
    let fp = report.feature_pair.as_ref().unwrap();
    scene
        .feature_pairs
        .iter()
        .find(|p| (p.face_a, p.face_b) == (fp.face_a, fp.face_b))
        .unwrap()
}

fn plan_with(scene: &Scene, options: PlanOptions) -> Result<PlanReport, PlannerError> {
    let a = arm();
    let inputs = ArmInputs {
        robot: &a.robot,
        table: Some(&a.table),
        arm_collisions: true,
    };
    Planner::new(scene, Some(inputs), options)
        .plan()
        .map(|o| PlanReport::new(scene, &o))
}

/// Re-checks every segment of the complete motion with handey-gross's collision model, an
/// implementation independent of the planner's own check (its `World`), at 0.002 rad and 1 mm
/// steps: the empty gripper open by the clearance among the pickup (putdown) solids, part
/// included; the gripper closed on the held part among the other solids for lift-off, transit
/// and set-down (the part's resting configuration on its support excepted). Consecutive
/// segments meet; `s` runs from 0 to 1.
fn assert_motion_checked(scene: &Scene, report: &PlanReport) {
    let names: Vec<&str> = report.segments.iter().map(|s| s.name).collect();
    let expected: Vec<&str> = SegmentName::ALL.iter().map(|n| n.as_str()).collect();
    assert_eq!(names, expected, "{}", scene.name);
    assert_eq!(report.verification.as_ref().unwrap().transit, "verified");
    for w in report.segments.windows(2) {
        assert_eq!(
            w[0].configurations.last(),
            w[1].configurations.first(),
            "{}: {} does not end where {} starts",
            scene.name,
            w[0].name,
            w[1].name
        );
    }
    let a = arm();
    let base = scene.robot.base.to_affine();
    let pair = planned_pair(scene, report);
    let g = grasp_of(report);
    let pickup = scene.part.pickup.to_affine();
    let pose_world_gripper = pair.frame.pose_world_gripper(&pickup, g.x, g.y, g.theta);
    let pose_gripper_part = pose_world_gripper.inverse() * pickup;
    let obstacles =
        |phase: Option<Phase>| World::new(scene, phase.unwrap_or(Phase::Holding)).unwrap();
    let empty = |phase| {
        CollisionModel::new(&a.robot, base, &obstacles(Some(phase)))
            .unwrap()
            .with_gripper(&scene.gripper, open(scene, pair))
            .unwrap()
    };
    let models = [
        empty(Phase::Pickup),
        CollisionModel::new(&a.robot, base, &obstacles(None))
            .unwrap()
            .with_gripper(&scene.gripper, closed(pair))
            .unwrap()
            .with_held_part(
                &scene.part.name,
                &scene.part.solid,
                scene.gripper.pose_flange_gripper(),
                pose_gripper_part,
            )
            .unwrap(),
        empty(Phase::Putdown),
    ];
    let fine = Resolution {
        max_joint_step: 0.002,
        max_point_step: 0.001,
    };
    for seg in &report.segments {
        let model = match seg.name {
            "to_approach" | "approach" => &models[0],
            "lift_off" | "transit" | "set_down" => &models[1],
            _ => &models[2],
        };
        assert_eq!(seg.holding_part, std::ptr::eq(model, &models[1]));
        assert!(seg.check.passed, "{}: {seg:?}", scene.name);
        assert_eq!(seg.s.first(), Some(&0.0));
        assert_eq!(seg.s.len(), seg.configurations.len());
        let qs = &seg.configurations;
        if seg.name == "to_approach" {
            assert!(model.collision(&qs[0]).is_none());
        }
        for w in qs.windows(2) {
            // `motion_collision` checks the configurations after its first argument: the
            // set-down is checked backwards, so that its resting end is the one left out.
            let (qa, qb) = if seg.name == "set_down" {
                (w[1], w[0])
            } else {
                (w[0], w[1])
            };
            let hit = model.motion_collision(&qa, &qb, &fine);
            assert!(
                hit.is_none(),
                "{}: segment {} collides: {hit:?}",
                scene.name,
                seg.name
            );
        }
    }
}

/// Plans with the robot (table, arm collisions) and checks the plan independently: verified,
/// the grasp free at both ends (closed and open) with IK at both ends, every segment of the
/// complete motion collision-free.
fn plan(scene: &Scene) -> PlanReport {
    let report = plan_with(scene, PlanOptions::default()).unwrap();
    assert!(
        report.feasible,
        "{}: no plan: {:?}",
        scene.name, report.rejected
    );
    let v = report.verification.as_ref().unwrap();
    assert!(v.passed, "{}: {v:?}", scene.name);
    assert!(v.paths.iter().all(|p| p.passed && p.samples > 1));
    let pair = planned_pair(scene, &report);
    let g = grasp_of(&report);
    for phase in Phase::ENDS {
        for opening in [closed(pair), open(scene, pair)] {
            assert_eq!(
                hit_at(scene, pair, phase, &g, opening),
                None,
                "{}: planned grasp collides at {}",
                scene.name,
                phase.name()
            );
        }
        assert!(ik_count(scene, pair, phase, &g) > 0);
    }
    // The approach ends and the departure starts at the grasp.
    let (last, first) = (
        report.approach.last().unwrap(),
        report.departure.first().unwrap(),
    );
    for w in [last, first] {
        assert!((w.x - g.x).abs() < 1e-9 && (w.y - g.y).abs() < 1e-9);
        assert!(
            (w.theta - g.theta)
                .rem_euclid(TAU)
                .min((g.theta - w.theta).rem_euclid(TAU))
                < 1e-9
        );
    }
    assert_motion_checked(scene, &report);
    report
}

/// The planned grasp is not the naive one: another pair, or a point more than two cells away,
/// or θ at least one slice away.
fn assert_differs(scene: &Scene, report: &PlanReport, n: &Naive) {
    let fp = report.feature_pair.as_ref().unwrap();
    let g = grasp_of(report);
    let same_pair = (fp.face_a, fp.face_b) == (n.pair.face_a, n.pair.face_b);
    let dxy = (g.x - n.grasp.x).hypot(g.y - n.grasp.y);
    let dtheta = (g.theta - n.grasp.theta)
        .rem_euclid(TAU)
        .min((n.grasp.theta - g.theta).rem_euclid(TAU));
    let slice = TAU / f64::from(scene.resolution.theta_slices);
    assert!(
        !same_pair || dxy > 2.0 * scene.resolution.cell || dtheta > 0.5 * slice,
        "{}: the plan uses the naive grasp {g:?}",
        scene.name
    );
}

/// The planned grasp as a grasp-plane configuration.
fn grasp_of(report: &PlanReport) -> Config {
    let g = report.grasp.unwrap();
    Config {
        x: g.x,
        y: g.y,
        theta: g.theta,
    }
}

fn rejection(report: &PlanReport, pair: &FeaturePair) -> Option<&'static str> {
    report
        .rejected
        .iter()
        .find(|r| (r.face_a, r.face_b) == (pair.face_a, pair.face_b))
        .map(|r| r.stage)
}

/// Whether two grasps of `pair` are the same: the same grasp-plane cell (centres within half a
/// cell) and the same θ slice.
fn same_grasp(scene: &Scene, a: &Config, b: &Config) -> bool {
    let dtheta = (a.theta - b.theta)
        .rem_euclid(TAU)
        .min((b.theta - a.theta).rem_euclid(TAU));
    (a.x - b.x).hypot(a.y - b.y) < 0.5 * scene.resolution.cell
        && dtheta < 0.5 * TAU / f64::from(scene.resolution.theta_slices)
}

/// The distance (m) of a grasp point to the pair's projected centre of mass.
fn com_distance(pair: &FeaturePair, c: &Config) -> f64 {
    -pair.stability(glam::DVec2::new(c.x, c.y))
}

/// Plans without the robot (the gripper alone, grasp plan only).
fn plan_gripper_only(scene: &Scene) -> PlanReport {
    let options = PlanOptions {
        complete_motion: false,
        ..PlanOptions::default()
    };
    let outcome = Planner::new(scene, None, options).plan().unwrap();
    let report = PlanReport::new(scene, &outcome);
    assert!(report.feasible, "{}: {:?}", scene.name, report.rejected);
    report
}

/// fig1, counterfactual: without the low block the plan is the obvious grasp — the most stable
/// pair at its centroid from above, the naive grasp — and with it that grasp lands a finger on
/// the low block at putdown (at every θ, exact), so the plan is a less stable grasp of the same
/// faces.
#[test]
fn fig1_counterfactual_the_low_block_forces_a_less_stable_grasp() {
    let scene = Scene::load(scene_path("fig1-stability")).unwrap();
    let mut free = scene.clone();
    free.obstacles.retain(|o| o.name != "low_block");
    assert_eq!(free.obstacles.len() + 1, scene.obstacles.len());

    // Without the low block: the obvious grasp is the plan.
    let n = naive(&free);
    assert_eq!((n.pair.face_a, n.pair.face_b), (0, 1));
    assert!(com_distance(&n.pair, &n.grasp) < 0.005, "{:?}", n.grasp);
    assert!((n.grasp.theta - std::f64::consts::FRAC_PI_2).abs() < 0.05);
    let obvious = plan(&free);
    let fp = obvious.feature_pair.as_ref().unwrap();
    assert_eq!((fp.face_a, fp.face_b), (0, 1));
    let g0 = grasp_of(&obvious);
    assert!(
        same_grasp(&scene, &g0, &n.grasp),
        "plan {g0:?}, naive {:?}",
        n.grasp
    );

    // With it: the obvious grasp is free at pickup, and at putdown the finger on the
    // robot-facing face hits the low block; so does every grasp at the centroid, at every θ
    // (among the part and the low block alone: some θ hit the table too).
    assert_fine_at_pickup(&scene, &n);
    assert_eq!(
        hit_at(&scene, &n.pair, Phase::Putdown, &g0, closed(&n.pair)).as_deref(),
        Some("low_block")
    );
    let com = n.pair.p_grasp_com;
    let mut only_block = scene.clone();
    only_block.obstacles.retain(|o| o.name == "low_block");
    for k in 0..scene.resolution.theta_slices {
        let theta = TAU * f64::from(k) / f64::from(scene.resolution.theta_slices);
        let c = Config {
            x: com.x,
            y: com.y,
            theta,
        };
        assert_eq!(
            hit_at(&only_block, &n.pair, Phase::Putdown, &c, closed(&n.pair)).as_deref(),
            Some("low_block"),
            "θ = {theta}"
        );
    }
    let report = plan(&scene);
    assert_differs(&scene, &report, &n);
    // Same faces, a less stable point: higher on the faces, the finger above the low block.
    let g = grasp_of(&report);
    let fp = report.feature_pair.as_ref().unwrap();
    assert_eq!((fp.face_a, fp.face_b), (0, 1));
    assert!(
        com_distance(&n.pair, &g) > com_distance(&n.pair, &g0) + 0.005,
        "{g:?} vs {g0:?}"
    );
    assert!(g.y > g0.y);
}

/// fig2, counterfactual: the gripper alone plans the obvious grasp (the most stable pair at its
/// centre of mass, the slice the planner tries first); with the robot it is collision-free at
/// both ends but has no IK solution at putdown, so the robot plans another grasp — the
/// kinematic constraint steers the choice. With the putdown 14 cm closer to the robot, the
/// obvious grasp is the robot's plan.
#[test]
fn fig2_counterfactual_the_far_putdown_steers_the_grasp() {
    let scene = Scene::load(scene_path("fig2-kinematics")).unwrap();
    let obvious = plan_gripper_only(&scene);
    let pair = planned_pair(&scene, &obvious).clone();
    assert_eq!((pair.face_a, pair.face_b), (0, 1));
    assert_eq!(
        (pair.face_a, pair.face_b),
        (scene.feature_pairs[0].face_a, scene.feature_pairs[0].face_b)
    );
    let g0 = grasp_of(&obvious);
    assert!(com_distance(&pair, &g0) < 0.005, "{g0:?}");
    for phase in Phase::ENDS {
        for opening in [closed(&pair), open(&scene, &pair)] {
            assert_eq!(hit_at(&scene, &pair, phase, &g0, opening), None);
        }
    }
    assert!(ik_count(&scene, &pair, Phase::Pickup, &g0) > 0);
    assert_eq!(ik_count(&scene, &pair, Phase::Putdown, &g0), 0);
    // At putdown the flange points up and away from the robot, the fingertips down and back
    // towards it.
    let pose = pair
        .frame
        .pose_world_gripper(&scene.part.putdown.to_affine(), g0.x, g0.y, g0.theta);
    let fingertips = pose.transform_vector3(DVec3::Z);
    assert!(
        fingertips.x < -0.5 && fingertips.z < -0.5,
        "fingertips {fingertips}"
    );
    let report = plan(&scene);
    let n = Naive {
        pair: pair.clone(),
        grasp: g0,
    };
    assert_differs(&scene, &report, &n);

    // The counterfactual: the wedge and its pedestal 14 cm closer to the robot.
    let mut near = scene.clone();
    near.part.putdown.translation[0] -= 0.14;
    let pedestal = near
        .obstacles
        .iter_mut()
        .find(|o| o.name == "pedestal")
        .unwrap();
    pedestal.pose_world_object.translation[0] -= 0.14;
    let gripper_only = grasp_of(&plan_gripper_only(&near));
    assert!(same_grasp(&near, &gripper_only, &g0), "{gripper_only:?}");
    assert!(ik_count(&near, &pair, Phase::Putdown, &g0) > 0);
    let report = plan(&near);
    assert_eq!(planned_pair(&near, &report).face_a, 0);
    let g = grasp_of(&report);
    assert!(same_grasp(&near, &g, &g0), "plan {g:?}, obvious {g0:?}");
}

/// The gripper's boxes (fingers closed on the part) touch `obstacle` somewhere along the straight
/// line of `length` metres from the grasp `c` at putdown in world direction `d` (exact, 0.5 mm
/// steps; `obstacle` alone).
fn set_down_line_hits(
    scene: &Scene,
    pair: &FeaturePair,
    c: &Config,
    d: DVec3,
    length: f64,
    obstacle: &str,
) -> bool {
    let mut alone = scene.clone();
    alone.obstacles.retain(|o| o.name == obstacle);
    assert_eq!(alone.obstacles.len(), 1);
    let world = World::new(&alone, Phase::Holding).unwrap();
    let pose = pair
        .frame
        .pose_world_gripper(&scene.part.putdown.to_affine(), c.x, c.y, c.theta);
    let steps = (length / 0.0005).ceil() as u32;
    (0..=steps).any(|k| {
        let shift = DAffine3::from_translation(d * (length * f64::from(k) / f64::from(steps)));
        GripperPart::ALL.iter().any(|&part| {
            let b = scene.gripper.part_box(part, closed(pair));
            world.box_hit(
                &(shift * pose * DAffine3::from_translation(b.centre)),
                b.half_extents,
            ) == Some(obstacle)
        })
    })
}

/// The planner's 17 lift-off and set-down directions: straight up, then tilted 45° and 70° from
/// the vertical at eight azimuths.
fn lift_directions() -> Vec<DVec3> {
    let mut out = vec![DVec3::Z];
    for tilt in [45.0_f64, 70.0] {
        for k in 0..8 {
            let az = TAU * f64::from(k) / 8.0;
            let t = tilt.to_radians();
            out.push(DVec3::new(t.sin() * az.cos(), t.sin() * az.sin(), t.cos()));
        }
    }
    out
}

/// fig3, counterfactual: the obvious grasp — the most stable pair at its centre of mass, the
/// gripper horizontal — is free at both ends, but holding the block that way every straight
/// set-down line onto the putdown post carries the gripper body into the bracket: the planner
/// reports those grasps under motion failures (set-down) and plans the other pair. Without the
/// bracket the obvious grasp is the plan.
#[test]
fn fig3_counterfactual_the_bracket_blocks_setting_the_block_down_held_the_obvious_way() {
    let scene = Scene::load(scene_path("fig3-transit")).unwrap();
    let slice = TAU / f64::from(scene.resolution.theta_slices);
    let off_pi = |c: &Config| (c.theta.rem_euclid(TAU) - std::f64::consts::PI).abs();
    let mut free = scene.clone();
    free.obstacles.retain(|o| o.name != "bracket");
    assert_eq!(free.obstacles.len() + 1, scene.obstacles.len());

    // Without the bracket: the obvious grasp is the plan, set down straight.
    let obvious = plan(&free);
    let pair = planned_pair(&free, &obvious).clone();
    assert_eq!((pair.face_a, pair.face_b), (0, 1));
    assert_eq!(
        (pair.face_a, pair.face_b),
        (scene.feature_pairs[0].face_a, scene.feature_pairs[0].face_b)
    );
    let g0 = grasp_of(&obvious);
    assert!(com_distance(&pair, &g0) < 0.005, "{g0:?}");
    assert!(off_pi(&g0) < 0.5 * slice, "{g0:?}");
    let set_down = obvious
        .segments
        .iter()
        .find(|s| s.name == "set_down")
        .unwrap();
    assert_eq!(set_down.direction, Some([0.0, 0.0, 1.0]));

    // With the bracket: the obvious grasp is still free at both ends, closed and open, with
    // IK at both ends; every set-down line of 3 cm hits the bracket with the gripper.
    for phase in Phase::ENDS {
        for opening in [closed(&pair), open(&scene, &pair)] {
            assert_eq!(hit_at(&scene, &pair, phase, &g0, opening), None);
        }
        assert!(ik_count(&scene, &pair, phase, &g0) > 0);
    }
    let lift = MotionOptions::default().lift_m;
    for d in lift_directions() {
        assert!(
            set_down_line_hits(&scene, &pair, &g0, d, lift, "bracket"),
            "{d}"
        );
    }
    // The planner tries the grasps of pair (0, 1) near the obvious one (its rasters, 2 mm
    // cells, block the 180° slice itself at putdown, 5 mm under the bracket), each fails at
    // the set-down on the bracket; it plans pair (2, 3).
    let report = plan(&scene);
    let fp = report.feature_pair.as_ref().unwrap();
    assert_eq!((fp.face_a, fp.face_b), (2, 3));
    let failures: Vec<_> = report
        .motion_failures
        .iter()
        .filter(|m| (m.face_a, m.face_b) == (0, 1))
        .collect();
    assert!(!failures.is_empty());
    for m in &failures {
        assert_eq!(m.segment, "set_down", "{m:?}");
        assert!(m.reason.contains("touches `bracket`"), "{m:?}");
        let c = Config {
            x: m.grasp.x,
            y: m.grasp.y,
            theta: m.grasp.theta,
        };
        assert!(com_distance(&pair, &c) < 0.005, "{m:?}");
        assert!(off_pi(&c) < 1.5 * slice, "{m:?}");
        for d in lift_directions() {
            assert!(set_down_line_hits(&scene, &pair, &c, d, lift, "bracket"));
        }
    }
    assert_eq!(rejection(&report, &pair), Some(Stage::MotionFailed.name()));
    // The plan's grasp sets the block down without touching the bracket.
    let planned = planned_pair(&scene, &report);
    let g = grasp_of(&report);
    assert!(!set_down_line_hits(
        &scene,
        planned,
        &g,
        DVec3::Z,
        lift,
        "bracket"
    ));

    // The attempt budget bounds the work: past it, verified grasps are reported as not
    // attempted.
    let mut budget = PlanOptions::default();
    budget.motion.max_attempts = 2;
    let limited = plan_with(&scene, budget).unwrap();
    assert!(!limited.feasible);
    let segments: Vec<&str> = limited.motion_failures.iter().map(|m| m.segment).collect();
    assert!(segments.len() > 2, "{segments:?}");
    assert_eq!(segments[..2], ["set_down", "set_down"]);
    assert!(
        segments[2..].iter().all(|s| *s == "not_attempted"),
        "{segments:?}"
    );
}

#[test]
fn fig4_obvious_grasp_cannot_open_to_depart_at_putdown() {
    let scene = Scene::load(scene_path("fig4-departure")).unwrap();
    let n = naive(&scene);
    assert_eq!((n.pair.face_a, n.pair.face_b), (0, 1));
    assert_fine_at_pickup(&scene, &n);
    // Closed, the grasp fits at putdown; the fingers cannot open by the clearance.
    assert_eq!(
        hit_at(&scene, &n.pair, Phase::Putdown, &n.grasp, closed(&n.pair)),
        None
    );
    assert_eq!(
        hit_at(
            &scene,
            &n.pair,
            Phase::Putdown,
            &n.grasp,
            open(&scene, &n.pair)
        )
        .as_deref(),
        Some("block_behind")
    );
    let report = plan(&scene);
    assert_differs(&scene, &report, &n);
    assert_eq!(
        rejection(&report, &n.pair),
        Some(Stage::GripperCollisionAtPutdown.name())
    );
}

/// The fixtures' PUMA with joint 3's lower limit (the elbow) widened from -3.927 to -4.6 rad,
/// and a small orientation-range table for it.
fn wide_elbow_arm() -> &'static Arm {
    static ARM: OnceLock<Arm> = OnceLock::new();
    ARM.get_or_init(|| {
        let robots = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/robots/");
        let urdf = std::fs::read_to_string(format!("{robots}puma560.urdf")).unwrap();
        let limit = r#"<limit lower="-3.9269908169872414" upper="0.7853981633974483""#;
        assert_eq!(urdf.matches(limit).count(), 1);
        let urdf = urdf.replace(limit, r#"<limit lower="-4.6" upper="0.7853981633974483""#);
        let opw = std::fs::read_to_string(format!("{robots}puma560.opw.ron")).unwrap();
        let robot = Robot::from_urdf_str(&urdf, "puma560-wide-elbow.urdf", &opw, "puma560.opw.ron")
            .unwrap();
        assert_eq!(robot.joint_limits().lower[2], -4.6);
        let scene = Scene::load(scene_path("fig5-joint-limits")).unwrap();
        let table = small_table(&robot, &scene);
        Arm { robot, table }
    })
}

/// IK solutions of `robot` for the gripper at `c` at putdown, moved `back` metres along its
/// approach axis towards the flange (the straight departure).
fn ik_at_putdown(
    robot: &Robot,
    scene: &Scene,
    pair: &FeaturePair,
    c: &Config,
    back: f64,
) -> Vec<handey_kinematics::IkSolution> {
    let pose = pair
        .frame
        .pose_world_gripper(&scene.part.putdown.to_affine(), c.x, c.y, c.theta)
        * DAffine3::from_translation(DVec3::new(0.0, 0.0, -back));
    let base = scene.robot.base.to_affine();
    robot.ik_tool(
        &(base.inverse() * pose),
        &scene.gripper.pose_flange_gripper(),
    )
}

/// fig5, counterfactual: the obvious grasp (the most stable pair from above, the gripper-only
/// plan) is collision-free at both ends and reachable at putdown, the elbow (joint 3) within
/// 0.01 rad of its lower limit; its straight departure (up, along the approach axis) leaves the
/// joint range within 5 mm. The planner plans another grasp; with the elbow's limit widened
/// (the same URDF, joint 3 down to -4.6 rad) the obvious grasp is the plan, departing straight
/// up with the elbow beyond the PUMA's limit.
#[test]
fn fig5_counterfactual_the_elbow_limit_leaves_no_departure() {
    let scene = Scene::load(scene_path("fig5-joint-limits")).unwrap();
    let real = &arm().robot;
    let elbow_min = real.joint_limits().lower[2];
    let obvious = plan_gripper_only(&scene);
    let pair = planned_pair(&scene, &obvious).clone();
    assert_eq!((pair.face_a, pair.face_b), (0, 1));
    let g0 = grasp_of(&obvious);
    assert!(
        (g0.theta - std::f64::consts::FRAC_PI_2).abs() < 0.05,
        "{g0:?}"
    );
    for phase in Phase::ENDS {
        for opening in [closed(&pair), open(&scene, &pair)] {
            assert_eq!(hit_at(&scene, &pair, phase, &g0, opening), None);
        }
    }
    assert!(ik_count(&scene, &pair, Phase::Pickup, &g0) > 0);
    // Reachable at putdown, the elbow at its limit.
    let at_grasp = ik_at_putdown(real, &scene, &pair, &g0, 0.0);
    assert!(!at_grasp.is_empty());
    assert!(
        at_grasp
            .iter()
            .all(|s| s.q[2] - elbow_min < 0.01 && s.q[2] >= elbow_min),
        "{at_grasp:?}"
    );
    // The straight departure: no IK within the limits from 5 mm on; with the wider elbow
    // limit, IK all the way (3 cm), the elbow beyond the PUMA's limit.
    let wide = wide_elbow_arm();
    for k in 5..=30 {
        let back = 0.001 * f64::from(k);
        assert!(
            ik_at_putdown(real, &scene, &pair, &g0, back).is_empty(),
            "{back}"
        );
        let sols = ik_at_putdown(&wide.robot, &scene, &pair, &g0, back);
        assert!(sols.iter().any(|s| s.q[2] < elbow_min), "{back}: {sols:?}");
    }
    let report = plan(&scene);
    let n = Naive {
        pair: pair.clone(),
        grasp: g0,
    };
    assert_differs(&scene, &report, &n);

    // The counterfactual: the same scene, the elbow's limit widened.
    let inputs = ArmInputs {
        robot: &wide.robot,
        table: Some(&wide.table),
        arm_collisions: true,
    };
    let options = PlanOptions {
        complete_motion: false,
        ..PlanOptions::default()
    };
    let outcome = Planner::new(&scene, Some(inputs), options).plan().unwrap();
    let widened = PlanReport::new(&scene, &outcome);
    assert!(widened.feasible, "{:?}", widened.rejected);
    assert!(widened.verification.as_ref().unwrap().passed);
    assert_eq!(planned_pair(&scene, &widened).face_a, 0);
    let g = grasp_of(&widened);
    assert!(same_grasp(&scene, &g, &g0), "plan {g:?}, obvious {g0:?}");
}

#[test]
fn fig6_sample_has_a_verified_complete_plan() {
    let scene = Scene::load(scene_path("fig6-sample")).unwrap();
    let report = plan(&scene);
    assert_eq!(report.verification.as_ref().unwrap().transit, "verified");
    // Without the robot there is no motion to plan.
    let outcome = Planner::new(&scene, None, PlanOptions::default())
        .plan()
        .unwrap();
    let gripper_only = PlanReport::new(&scene, &outcome);
    assert!(gripper_only.feasible && gripper_only.segments.is_empty());
    assert_eq!(
        gripper_only.verification.as_ref().unwrap().transit,
        "not_checked"
    );
}

/// A rejection names the binding constraint (diagnose.rs): fig5's T set down on a 30 cm block
/// close to the robot (x in [0.25, 0.37], top at z = -0.1) instead of the table, where every
/// grasp of the obvious pair is out of the joint limits at putdown; the message says which
/// joint.
#[test]
fn fig5_on_a_block_the_rejection_names_the_joint_limit() {
    let path = scene_path("fig5-joint-limits");
    let text = std::fs::read_to_string(&path).unwrap();
    let put = "putdown: (translation: (0.275, 0.0, -0.4),";
    let table = "pose: (translation: (0.55, 0.0, -0.425))),";
    let base = "base: (translation: (0.0, 0.0, -0.6718)),";
    for s in [put, table, base] {
        assert_eq!(text.matches(s).count(), 1, "{s}");
    }
    let text = text
        .replace(put, "putdown: (translation: (0.29, 0.0, -0.1),")
        .replace(
            table,
            &format!(
                "{table}\n(name: \"large_block\", shape: Box(size: (0.12, 0.2, 0.3)), \
                 pose: (translation: (0.31, 0.0, -0.25))),"
            ),
        )
        // The zero configuration would put link 2 through the block: joint 1 turned away.
        .replace(
            base,
            &format!(
                "{base} start: Some((-1.2, 0.0, 0.0, 0.0, 0.0, 0.0)), \
                 final: Some((-1.2, 0.0, 0.0, 0.0, 0.0, 0.0)),"
            ),
        );
    let scene = Scene::from_str(&text, std::path::Path::new(&path)).unwrap();
    assert_eq!(scene.obstacles.len(), 2);
    let report = plan_with(
        &scene,
        PlanOptions {
            complete_motion: false,
            ..PlanOptions::default()
        },
    )
    .unwrap();
    let r = report
        .rejected
        .iter()
        .find(|r| (r.face_a, r.face_b) == (0, 1))
        .expect("pair (0, 1) is rejected");
    assert_eq!(r.stage, Stage::KinematicallyInfeasibleAtPutdown.name());
    assert!(
        r.reason.contains("joint limit: joint 3") && r.reason.contains("most stable grasp"),
        "{}",
        r.reason
    );
}

/// fig2 and fig5 plan at 32 θ slices as at 64 (`handey plan --slices 32`): the kinematic
/// constraint is exact at the planner's resolution, so the wider slices keep the narrow
/// feasible grasps.
#[test]
fn fig2_and_fig5_plan_at_32_slices() {
    for name in ["fig2-kinematics", "fig5-joint-limits"] {
        let mut scene = Scene::load(scene_path(name)).unwrap();
        scene.resolution.theta_slices = 32;
        plan(&scene);
    }
}

/// A new user's scene: the PUMA at the world origin, the parts on a low table
/// (base-frame heights 0–0.1 m). The tables cover the arm's whole reach, so it plans — with
/// any table (this test's is small; `handey plan fixtures/scenes/low-table.ron` uses the
/// default one).
#[test]
fn low_table_plans() {
    let scene = Scene::load(scene_path("low-table")).unwrap();
    let base = scene.robot.base.to_affine().inverse();
    for pose in [scene.part.pickup, scene.part.putdown] {
        let z = base.transform_point3(pose.to_affine().translation).z;
        assert!((0.0..=0.1).contains(&z), "{z}");
    }
    plan(&scene);
}

#[test]
fn a_bad_start_or_final_configuration_is_a_clear_error() {
    let scene = Scene::load(scene_path("fig6-sample")).unwrap();
    let err = |start: Option<[f64; 6]>, final_: Option<[f64; 6]>| {
        let mut s = scene.clone();
        s.robot.start = start;
        s.robot.final_ = final_;
        plan_with(&s, PlanOptions::default())
            .unwrap_err()
            .to_string()
    };
    // Joint 2 beyond its upper limit.
    let e = err(Some([0.0, 4.0, 0.0, 0.0, 0.0, 0.0]), None);
    assert!(
        e.contains("robot's start configuration")
            && e.contains("joint 2 = 4.000000 rad is outside its limits"),
        "{e}"
    );
    // The hand lowered into the table (the final configuration defaults to the start).
    let low = [-0.2802, 0.2293, -3.1436, 0.0, -0.4773, 0.0];
    let e = err(None, Some(low));
    assert!(
        e.contains("robot's final configuration")
            && e.contains("in collision")
            && e.contains("`table`"),
        "{e}"
    );
    let e = err(Some([0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0]), None);
    assert!(e.contains("joint 3 is NaN"), "{e}");
}

/// A part overlapping an obstacle where it rests was rejected pair by pair for
/// misleading reasons (exit 1); now it is one error naming the phase, the part and the
/// obstacle. A part resting on the table (touching it) is not an overlap.
#[test]
fn a_part_overlapping_an_obstacle_at_rest_is_its_own_error() {
    let path = scene_path("fig1-stability");
    let text = std::fs::read_to_string(&path).unwrap();
    let plan = |text: &str| {
        let scene = Scene::from_str(text, std::path::Path::new(&path)).unwrap();
        Planner::new(&scene, None, PlanOptions::default()).plan()
    };
    // The fixture as it is: the part touches the table at both ends and plans.
    assert!(plan(&text).unwrap().plan.is_some());
    // The low block 5 mm into the trapezoid at putdown.
    let block = "pose: (translation: (0.461, -0.15, -0.394))";
    assert!(text.contains(block));
    let e = plan(&text.replace(block, "pose: (translation: (0.47, -0.15, -0.394))")).unwrap_err();
    match &e {
        PlannerError::PartOverlapsObstacle {
            phase,
            part,
            obstacle,
            how,
        } => {
            assert_eq!(
                (*phase, part.as_str(), obstacle.as_str(), how.as_str()),
                (Phase::Putdown, "trapezoid", "low_block", "by 5.000 mm")
            );
        }
        other => panic!("{other}"),
    }
    assert!(e.is_bad_input());
    let message = e.to_string();
    assert!(
        message.contains("at putdown the part 'trapezoid' overlaps the obstacle 'low_block'")
            && message.contains("move the part's putdown pose or the obstacle"),
        "{message}"
    );
    // The block sunk 1 cm into the table at pickup.
    let pickup = "pickup: (translation: (0.45, 0.2, -0.4)";
    assert!(text.contains(pickup));
    let e = plan(&text.replace(pickup, "pickup: (translation: (0.45, 0.2, -0.41)")).unwrap_err();
    assert!(
        matches!(&e, PlannerError::PartOverlapsObstacle { phase: Phase::Pickup, obstacle, .. } if obstacle == "table"),
        "{e}"
    );
}

/// `handey cspace` streams its dump (`Planner::cspace_dump_each`, each slice
/// forgotten once handed over): the streamed items equal `cspace_dump`'s, in order, with the
/// robot's constraints too; a phase left out is not built.
#[test]
fn a_streamed_cspace_dump_equals_the_collected_one() {
    let mut scene = Scene::load(scene_path("fig1-stability")).unwrap();
    scene.resolution.theta_slices = 6;
    let a = arm();
    let arm_inputs = ArmInputs {
        robot: &a.robot,
        table: Some(&a.table),
        arm_collisions: true,
    };
    for planner in [
        Planner::new(&scene, None, PlanOptions::default()),
        Planner::new(&scene, Some(arm_inputs), PlanOptions::default()),
    ] {
        let pair = planner.feature_pairs().unwrap().remove(0);
        let dump = planner.cspace_dump(&pair).unwrap();
        for phases in [[true, true], [false, true]] {
            let mut parts = 0;
            let mut slices = Vec::new();
            planner
                .cspace_dump_each(&pair, phases, |item| {
                    match item {
                        handey_planner::DumpItem::Projection(p) => {
                            assert_eq!(p.frame, dump.projection.frame);
                            assert_eq!((parts, slices.len()), (0, 0), "the projection first");
                        }
                        handey_planner::DumpItem::Parts { k, shapes } => {
                            assert_eq!(k, parts);
                            assert_eq!(shapes, &dump.part_shapes[k]);
                            parts += 1;
                        }
                        handey_planner::DumpItem::Slice {
                            phase,
                            k,
                            gripper,
                            full,
                        } => {
                            let pi = phase.index();
                            assert_eq!(gripper, Some(&dump.gripper[pi][k]), "{phase} {k}");
                            assert_eq!(full, &dump.full[pi][k], "{phase} {k}");
                            slices.push((pi, k));
                        }
                    }
                    Ok::<(), PlannerError>(())
                })
                .unwrap();
            assert_eq!(parts, 6);
            let expected: Vec<(usize, usize)> = (0..2)
                .filter(|&pi| phases[pi])
                .flat_map(|pi| (0..6).map(move |k| (pi, k)))
                .collect();
            assert_eq!(slices, expected);
        }
    }
}

/// `Planner::window` (the dump's size, before anything is built) is the frame the projection
/// uses, for every fixture's first pairs.
#[test]
fn the_window_is_the_projections_frame() {
    for name in [
        "fig1-stability",
        "fig2-kinematics",
        "fig3-transit",
        "fig4-departure",
        "fig5-joint-limits",
        "fig6-sample",
        "low-table",
    ] {
        let scene = Scene::load(scene_path(name)).unwrap();
        let planner = Planner::new(&scene, None, PlanOptions::default());
        for pair in planner.feature_pairs().unwrap().iter().take(3) {
            assert_eq!(
                planner.window(pair).unwrap(),
                project(&scene, pair).unwrap().frame,
                "{name} ({}, {})",
                pair.face_a,
                pair.face_b
            );
        }
    }
}
