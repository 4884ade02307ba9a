//! The paper's scenarios (Figures 1–6, `fixtures/scenes/fig*`): the naive choice — the most
//! stable feature pair, its most stable grasp point, the gripper from above, checked only at
//! pickup — fails where the paper says it does (independent exact checks), and the planner with
//! the robot returns a verified plan that avoids the failure.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::f64::consts::TAU;
use std::sync::OnceLock;

use glam::{DAffine3, DVec3};
use handey_gross::{CollisionModel, Resolution};
use handey_kinematics::{Robot, Table, TableSettings, ToolSpec};
use handey_planner::{
    ArmInputs, Config, MotionOptions, PlanOptions, PlanReport, Planner, PlannerError, SegmentName,
    Stage, slice_centre, slice_of,
};
use handey_projection::project;
use handey_scene::{FeaturePair, GripperPart, Pose, Scene};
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
        let fingerprint = scene.gripper.fingerprint();
        let tool = ToolSpec {
            name: "scenario-test".to_string(),
            fingerprint,
            source: "fixtures/grippers/parallel-jaw.ron".to_string(),
            pose_flange_gripper: scene.gripper.pose_flange_gripper(),
        };
        // A small table (a tenth of a second): the kinematic constraint is exact at the
        // planner's resolution whatever the table (it proves what the table leaves open), so
        // a coarse table plans the same grasps as the default one, only more slowly.
        let settings = TableSettings {
            cell: 0.2,
            normals: 24,
            theta_bins: 8,
            refine: 0,
        };
        let table = Table::build(&robot, &tool, &settings, |_| {}).unwrap();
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

#[test]
fn fig1_most_stable_grasp_collides_at_putdown_a_less_stable_one_works() {
    let scene = Scene::load(scene_path("fig1-stability")).unwrap();
    let n = naive(&scene);
    assert_eq!((n.pair.face_a, n.pair.face_b), (0, 1));
    assert_fine_at_pickup(&scene, &n);
    // At putdown the finger lands on the cube in front of the block.
    assert_eq!(
        hit_at(&scene, &n.pair, Phase::Putdown, &n.grasp, closed(&n.pair)).as_deref(),
        Some("cube")
    );
    let report = plan(&scene);
    assert_differs(&scene, &report, &n);
    // Same faces, less stable point: higher on the faces, above the cube.
    let g = grasp_of(&report);
    let fp = report.feature_pair.as_ref().unwrap();
    assert_eq!((fp.face_a, fp.face_b), (0, 1));
    assert!(
        n.pair.stability(glam::DVec2::new(g.x, g.y))
            < n.pair.stability(glam::DVec2::new(n.grasp.x, n.grasp.y))
    );
}

#[test]
fn fig2_obvious_grasp_has_no_ik_at_putdown() {
    let scene = Scene::load(scene_path("fig2-kinematics")).unwrap();
    let n = naive(&scene);
    assert_eq!((n.pair.face_a, n.pair.face_b), (0, 1));
    assert_fine_at_pickup(&scene, &n);
    // At putdown the hand points back at the robot: collision-free (the wedge stands on a
    // pedestal narrower than itself, so the horizontal flange passes beside it), but no IK
    // solution within the joint limits.
    for opening in [closed(&n.pair), open(&scene, &n.pair)] {
        assert_eq!(
            hit_at(&scene, &n.pair, Phase::Putdown, &n.grasp, opening),
            None
        );
    }
    assert_eq!(ik_count(&scene, &n.pair, Phase::Putdown, &n.grasp), 0);
    let pose = n.pair.frame.pose_world_gripper(
        &scene.part.putdown.to_affine(),
        n.grasp.x,
        n.grasp.y,
        n.grasp.theta,
    );
    let fingertips = pose.transform_vector3(DVec3::Z);
    assert!(
        fingertips.x < -0.9,
        "the fingertips point back at the robot: {fingertips}"
    );
    let report = plan(&scene);
    assert_differs(&scene, &report, &n);
}

#[test]
fn fig3_the_grasp_must_let_the_block_out_from_under_the_bracket() {
    let scene = Scene::load(scene_path("fig3-transit")).unwrap();
    // The most stable pair (the ±x faces) is no option here: none of its grasps from above
    // passes the pickup checks (the bracket hangs 1 cm from the -x face), and at putdown one
    // of its faces lies on the table.
    let report = plan(&scene);
    let fp = report.feature_pair.as_ref().unwrap();
    assert_eq!((fp.face_a, fp.face_b), (2, 3));
    // Straight up from the putdown the held block would hit the bracket 1.5 cm above it: the
    // complete plan lowers it in along a tilted line instead.
    let set_down = report
        .segments
        .iter()
        .find(|s| s.name == "set_down")
        .unwrap();
    assert!(set_down.direction.unwrap()[2] < 0.99, "{set_down:?}");

    // With vertical lifts only, every grasp valid at both ends fails at the set-down, the held
    // block hitting the bracket (the empty gripper and arm are free at that very
    // configuration: the body named is the part): the planner tries the next grasps and
    // reports each, then no plan with the stage.
    let vertical = PlanOptions {
        motion: MotionOptions {
            tilted_lifts: false,
            ..MotionOptions::default()
        },
        ..PlanOptions::default()
    };
    let report = plan_with(&scene, vertical).unwrap();
    assert!(!report.feasible);
    assert!(report.segments.is_empty());
    let failures: Vec<_> = report
        .motion_failures
        .iter()
        .filter(|m| (m.face_a, m.face_b) == (2, 3))
        .collect();
    assert!(failures.len() >= 2, "{:?}", report.motion_failures);
    let distinct = failures
        .iter()
        .map(|m| {
            (
                m.grasp.x.to_bits(),
                m.grasp.y.to_bits(),
                m.grasp.theta.to_bits(),
            )
        })
        .collect::<std::collections::BTreeSet<_>>();
    assert_eq!(
        distinct.len(),
        failures.len(),
        "each failure is another grasp"
    );
    for m in &failures {
        assert_eq!(m.segment, "set_down", "{m:?}");
        assert!(
            m.reason.contains("held part `block` touches `bracket`"),
            "{m:?}"
        );
    }
    let pair23 = scene
        .feature_pairs
        .iter()
        .find(|p| (p.face_a, p.face_b) == (2, 3))
        .unwrap();
    assert_eq!(rejection(&report, pair23), Some(Stage::MotionFailed.name()));
    // The attempt budget bounds the work: past it, verified grasps are reported as not
    // attempted.
    let mut budget = vertical;
    budget.motion.max_attempts = 2;
    let limited = plan_with(&scene, budget).unwrap();
    let segments: Vec<&str> = limited.motion_failures.iter().map(|m| m.segment).collect();
    assert_eq!(segments.len(), report.motion_failures.len());
    assert_eq!(segments[..2], ["set_down", "set_down"]);
    assert!(
        segments[2..].iter().all(|s| *s == "not_attempted"),
        "{segments:?}"
    );
    // Holding the part changes the answer: 2.5 cm above the first failed grasp at putdown the
    // empty gripper (closed, among the same solids) and the arm are free, the held block is not.
    let m = failures[0];
    let a = arm();
    let base = scene.robot.base.to_affine();
    let pose_world_gripper = pair23.frame.pose_world_gripper(
        &scene.part.putdown.to_affine(),
        m.grasp.x,
        m.grasp.y,
        m.grasp.theta,
    );
    let pose_gripper_part = pair23
        .frame
        .pose_world_gripper(
            &scene.part.pickup.to_affine(),
            m.grasp.x,
            m.grasp.y,
            m.grasp.theta,
        )
        .inverse()
        * scene.part.pickup.to_affine();
    let solids = World::new(&scene, Phase::Holding).unwrap();
    let empty = CollisionModel::new(&a.robot, base, &solids)
        .unwrap()
        .with_gripper(&scene.gripper, closed(pair23))
        .unwrap();
    let holding = empty
        .clone()
        .with_held_part(
            "block",
            &scene.part.solid,
            scene.gripper.pose_flange_gripper(),
            pose_gripper_part,
        )
        .unwrap();
    let up = DAffine3::from_translation(DVec3::new(0.0, 0.0, 0.025)) * pose_world_gripper;
    let sols = a
        .robot
        .ik_tool(&(base.inverse() * up), &scene.gripper.pose_flange_gripper());
    assert!(!sols.is_empty());
    assert!(sols.iter().any(|s| {
        empty.collision(&s.q).is_none()
            && holding
                .collision(&s.q)
                .is_some_and(|c| c.obstacle == "bracket")
    }));

    // The failure the paper points at: tipping the block over its lower near edge from the
    // pickup to the putdown pose sweeps it through the bracket, while neither end touches it.
    let mut only_bracket = scene.clone();
    only_bracket.obstacles.retain(|o| o.name == "bracket");
    assert_eq!(only_bracket.obstacles.len(), 1);
    only_bracket.part.pickup = Pose {
        translation: [5.0, 5.0, 5.0],
        ..Pose::default()
    };
    let world = World::new(&only_bracket, Phase::Pickup).unwrap();
    let (lo, hi) = scene.part.solid.aabb();
    let half = 0.5 * (hi - lo);
    let centre = 0.5 * (hi + lo);
    let edge = DVec3::new(0.485, 0.0, -0.4);
    let tipped = |phi: f64| {
        DAffine3::from_translation(edge)
            * DAffine3::from_rotation_y(phi)
            * DAffine3::from_translation(-edge)
            * scene.part.pickup.to_affine()
    };
    let end = tipped(-std::f64::consts::FRAC_PI_2);
    let put = scene.part.putdown.to_affine();
    assert!(
        end.abs_diff_eq(put, 1e-9),
        "the tipping ends at the putdown pose"
    );
    let hit_at = |phi: f64| {
        world
            .box_hit(&(tipped(phi) * DAffine3::from_translation(centre)), half)
            .is_some()
    };
    assert!(!hit_at(0.0));
    assert!(!hit_at(-std::f64::consts::FRAC_PI_2));
    let hits = (1..90)
        .filter(|d| hit_at(-f64::from(*d).to_radians()))
        .count();
    assert!(
        hits > 5,
        "the swept block hits the bracket at {hits} of 89 angles"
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

#[test]
fn fig5_obvious_grasp_is_out_of_the_joint_limits_at_putdown() {
    let scene = Scene::load(scene_path("fig5-joint-limits")).unwrap();
    let n = naive(&scene);
    assert_eq!((n.pair.face_a, n.pair.face_b), (0, 1));
    assert_fine_at_pickup(&scene, &n);
    for opening in [closed(&n.pair), open(&scene, &n.pair)] {
        assert_eq!(
            hit_at(&scene, &n.pair, Phase::Putdown, &n.grasp, opening),
            None
        );
    }
    assert_eq!(ik_count(&scene, &n.pair, Phase::Putdown, &n.grasp), 0);
    let report = plan(&scene);
    assert_differs(&scene, &report, &n);
    assert_eq!(
        rejection(&report, &n.pair),
        Some(Stage::KinematicallyInfeasibleAtPutdown.name())
    );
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

/// fig5's rejection names the binding constraint (diagnose.rs): the obvious pair fails at
/// putdown on a joint limit, and the message says which joint.
#[test]
fn fig5_rejection_names_the_joint_limit() {
    let scene = Scene::load(scene_path("fig5-joint-limits")).unwrap();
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
    // The cube 5 mm into the block at putdown.
    let cube = "pose: (translation: (0.461, -0.15, -0.388))";
    let e = plan(&text.replace(cube, "pose: (translation: (0.47, -0.15, -0.388))")).unwrap_err();
    match &e {
        PlannerError::PartOverlapsObstacle {
            phase,
            part,
            obstacle,
            how,
        } => {
            assert_eq!(
                (*phase, part.as_str(), obstacle.as_str(), how.as_str()),
                (Phase::Putdown, "trapezoid", "cube", "by 5.000 mm")
            );
        }
        other => panic!("{other}"),
    }
    assert!(e.is_bad_input());
    let message = e.to_string();
    assert!(
        message.contains("at putdown the part 'trapezoid' overlaps the obstacle 'cube'")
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
