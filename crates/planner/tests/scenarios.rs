//! The paper's scenarios (Figures 1–6, `fixtures/scenes/fig*`): the naive choice — the most
//! stable feature pair, its most stable grasp point, the gripper from above, checked only at
//! pickup — fails where the paper says it does (independent exact checks), and the planner with
//! the robot returns a verified plan that avoids the failure.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::f64::consts::TAU;
use std::sync::OnceLock;

use glam::{DAffine3, DVec3};
use handey_kinematics::{Robot, Table, TableSettings, ToolSpec};
use handey_planner::{
    ArmInputs, Config, Phase, PlanOptions, PlanReport, Planner, Stage, World, slice_centre,
    slice_of,
};
use handey_projection::project;
use handey_scene::{FeaturePair, GripperPart, Pose, Scene};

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
        // The CLI's default table (a few seconds in release): coarser tables are more
        // conservative and lose the narrow feasible grasps of fig5.
        let settings = TableSettings::default();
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
        Phase::Putdown => scene.part.putdown.to_affine(),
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
        .pose_world_gripper(&pose_of(scene, world.phase), c.x, c.y, c.theta);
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

/// Plans with the robot (table, arm collisions) and checks the plan independently: verified,
/// the grasp free at both ends (closed and open) with IK at both ends.
fn plan(scene: &Scene) -> PlanReport {
    let a = arm();
    let inputs = ArmInputs {
        robot: &a.robot,
        table: Some(&a.table),
        arm_collisions: true,
    };
    let report = Planner::new(scene, Some(inputs), PlanOptions::default())
        .plan()
        .unwrap()
        .report;
    assert!(
        report.feasible,
        "{}: no plan: {:?}",
        scene.name, report.rejected
    );
    let v = report.verification.as_ref().unwrap();
    assert!(v.passed, "{}: {v:?}", scene.name);
    assert!(v.paths.iter().all(|p| p.passed && p.samples > 1));
    let fp = report.feature_pair.as_ref().unwrap();
    let pair = scene
        .feature_pairs
        .iter()
        .find(|p| (p.face_a, p.face_b) == (fp.face_a, fp.face_b))
        .unwrap();
    let g = report.grasp.unwrap();
    for phase in Phase::BOTH {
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
    report
}

/// The planned grasp is not the naive one: another pair, or a point more than two cells away,
/// or θ at least one slice away.
fn assert_differs(scene: &Scene, report: &PlanReport, n: &Naive) {
    let fp = report.feature_pair.as_ref().unwrap();
    let g = report.grasp.unwrap();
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

fn rejection(report: &PlanReport, pair: &FeaturePair) -> Option<Stage> {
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
    let g = report.grasp.unwrap();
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
fn fig3_plan_valid_at_both_ends_with_the_transit_not_checked() {
    let scene = Scene::load(scene_path("fig3-transit")).unwrap();
    // The most stable pair (the ±x faces) is no option here: none of its grasps from above
    // passes the pickup checks (the bracket hangs 1 cm from the -x face), and at putdown one
    // of its faces lies on the table.
    let report = plan(&scene);
    let fp = report.feature_pair.as_ref().unwrap();
    assert_eq!((fp.face_a, fp.face_b), (2, 3));
    assert_eq!(report.verification.as_ref().unwrap().transit, "not_checked");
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
        Some(Stage::GripperCollisionAtPutdown)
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
        Some(Stage::KinematicallyInfeasibleAtPutdown)
    );
}

#[test]
fn fig6_sample_has_a_verified_plan() {
    let scene = Scene::load(scene_path("fig6-sample")).unwrap();
    let report = plan(&scene);
    assert_eq!(report.verification.as_ref().unwrap().transit, "not_checked");
}
