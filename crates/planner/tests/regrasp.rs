//! Regrasping: stable resting poses against hand-derived ones, intermediate placements that
//! miss every solid, and plans with regrasps checked leg by leg by the exact verifier.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::path::Path;

use glam::DVec3;
use handey_planner::regrasp::{StablePose, stable_poses};
use handey_scene::Polyhedron;

fn margins_by_normal(poses: &[StablePose]) -> Vec<([i64; 3], f64)> {
    let mut out: Vec<([i64; 3], f64)> = poses
        .iter()
        .map(|p| {
            let n = p.normal_object * 1e4;
            (
                [n.x.round() as i64, n.y.round() as i64, n.z.round() as i64],
                p.margin_m,
            )
        })
        .collect();
    out.sort_by_key(|a| a.0);
    out
}

/// A 4 × 6 × 10 cm box rests on each of its six faces; the margin is the smaller half side of
/// the face (the centre of mass projects onto the face's centre).
#[test]
fn a_box_rests_on_its_six_faces() {
    let b = Polyhedron::cuboid([0.04, 0.06, 0.10], Path::new("test"), "box").unwrap();
    let got = margins_by_normal(&stable_poses(&b, 0.0));
    let want = [
        ([-10000, 0, 0], 0.03),
        ([0, -10000, 0], 0.02),
        ([0, 0, -10000], 0.02),
        ([0, 0, 10000], 0.02),
        ([0, 10000, 0], 0.02),
        ([10000, 0, 0], 0.03),
    ];
    assert_eq!(got.len(), 6, "{got:?}");
    for ((n, m), (wn, wm)) in got.iter().zip(want.iter()) {
        assert_eq!(n, wn);
        assert!((m - wm).abs() < 1e-9, "{n:?}: {m} vs {wm}");
    }
    // Each pose puts its face down: the outward normal ends along world −z.
    for p in stable_poses(&b, 0.0) {
        assert!((p.rotation * p.normal_object - DVec3::NEG_Z).length() < 1e-12);
    }
    // A margin above the smallest one leaves the two largest faces only.
    assert_eq!(stable_poses(&b, 0.025).len(), 2);
}

/// The 6 × 4 × 3 cm wedge (right triangle (−3, −1.5), (3, −1.5), (−3, 1.5) cm in x-z, 4 cm
/// deep): centre of mass (−1, 0, −0.5) cm. Bottom: margin 2 cm (the half depth); slope: the
/// projection lies 4.02 cm up a 6.71 cm slope, margin 2 cm (the half depth); back: 1 cm (to
/// the bottom edge); the triangular caps: the centroid's distance to the slope, 0.894 cm.
#[test]
fn a_wedge_rests_on_all_five_faces_with_hand_derived_margins() {
    let w = Polyhedron::wedge([0.06, 0.04, 0.03], Path::new("test"), "wedge").unwrap();
    let poses = stable_poses(&w, 0.0);
    assert_eq!(poses.len(), 5, "{poses:?}");
    let s5 = 5f64.sqrt();
    let find = |n: DVec3| {
        poses
            .iter()
            .find(|p| (p.normal_object - n).length() < 1e-9)
            .map(|p| p.margin_m)
            .unwrap()
    };
    assert!((find(DVec3::NEG_Z) - 0.02).abs() < 1e-9);
    assert!((find(DVec3::new(1.0 / s5, 0.0, 2.0 / s5)) - 0.02).abs() < 1e-9);
    assert!((find(DVec3::NEG_X) - 0.01).abs() < 1e-9);
    let cap = 0.02 / s5;
    assert!((find(DVec3::Y) - cap).abs() < 1e-9);
    assert!((find(DVec3::NEG_Y) - cap).abs() < 1e-9);
    // Most stable first.
    assert!(poses.windows(2).all(|w| w[0].margin_m >= w[1].margin_m));
}

/// fig6's 5 × 3 × 5 cm L block (the L profile (0,0) (5,0) (5,2) (2,2) (2,5) (0,5) cm in x-z,
/// 3 cm deep): centre of mass (1.9375, 0, 1.9375) cm (bars of 10 and 6 cm² at x = 2.5, z = 1
/// and x = 1, z = 3.5 cm). Its convex hull has seven faces: the caps (±y, the hull pentagon
/// without the inner corner: nearest edges x = 0 and z = 0, 1.9375 cm), the bottom, the back
/// (x = 0) and the slope from (5, 2) to (2, 5) (the projection at its middle, 2.12 cm from
/// its ends: the half depth 1.5 cm binds), and the two narrow faces x = 5 (z ≤ 2) and z = 5
/// (x ≤ 2), where the centre of mass projects 0.0625 cm inside the inner edge.
#[test]
fn the_l_block_rests_on_its_seven_hull_faces_with_hand_derived_margins() {
    let profile = [
        [0.0, 0.0],
        [0.05, 0.0],
        [0.05, 0.02],
        [0.02, 0.02],
        [0.02, 0.05],
        [0.0, 0.05],
    ];
    let l = Polyhedron::prism(&profile, 0.03, Path::new("test"), "l_block").unwrap();
    let poses = stable_poses(&l, 0.0);
    assert_eq!(poses.len(), 7, "{poses:?}");
    let s2 = std::f64::consts::FRAC_1_SQRT_2;
    let want = [
        (DVec3::Y, 0.019375),
        (DVec3::NEG_Y, 0.019375),
        (DVec3::NEG_Z, 0.015),
        (DVec3::NEG_X, 0.015),
        (DVec3::new(s2, 0.0, s2), 0.015),
        (DVec3::X, 0.000625),
        (DVec3::Z, 0.000625),
    ];
    for (n, m) in want {
        let got = poses
            .iter()
            .find(|p| (p.normal_object - n).length() < 1e-9)
            .unwrap_or_else(|| panic!("no resting face with normal {n}: {poses:?}"));
        assert!(
            (got.margin_m - m).abs() < 1e-9,
            "{n}: {} vs {m}",
            got.margin_m
        );
    }
    assert!(poses.windows(2).all(|w| w[0].margin_m >= w[1].margin_m));
    // The default stability margin (3 mm) drops the two narrow faces.
    assert_eq!(stable_poses(&l, 0.003).len(), 5);
}

fn fixture(name: &str) -> handey_scene::Scene {
    handey_scene::Scene::load(format!(
        "{}/../../fixtures/scenes/{name}.ron",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

/// `plan_with_regrasps` of `scene` with its robot (no table, arm collisions on), grasp only.
fn plan_regrasps(
    scene: &handey_scene::Scene,
    regrasp: &handey_planner::regrasp::RegraspOptions,
) -> handey_planner::regrasp::RegraspOutcome {
    use handey_planner::{ArmInputs, PlanOptions};
    let robot = handey_kinematics::Robot::from_urdf_file(&scene.robot.urdf).unwrap();
    let arm = ArmInputs {
        robot: &robot,
        table: None,
        arm_collisions: true,
    };
    let options = PlanOptions {
        complete_motion: false,
        ..PlanOptions::default()
    };
    handey_planner::regrasp::plan_with_regrasps(scene, Some(arm), &options, regrasp).unwrap()
}

/// regrasp-turn-over: no single grasp works (each graspable pair fails at one end); one
/// regrasp does, and every leg's plan passes the exact verification.
#[test]
fn the_turn_over_block_plans_with_one_regrasp() {
    use handey_planner::regrasp::RegraspOptions;
    let scene = fixture("regrasp-turn-over");
    let t = std::time::Instant::now();
    let out = plan_regrasps(&scene, &RegraspOptions::default());
    eprintln!(
        "regrasp-turn-over: {:?} regrasps, {:?} in {:?}",
        out.regrasps(),
        out.counts,
        t.elapsed()
    );
    assert!(out.direct.plan.is_none(), "a single grasp works");
    assert_eq!(out.regrasps(), Some(1));
    for leg in &out.legs {
        let plan = leg.outcome.plan.as_ref().unwrap();
        assert!(plan.verification.passed);
    }
}

/// A 3 × 9 × 9 cm block whose only graspable faces (3 cm apart) lie top and bottom at putdown:
/// no regrasp helps (every placement leaves those faces against the table at the end), and
/// the search says what it explored.
#[test]
fn no_regrasp_helps_when_the_only_grasp_faces_end_on_the_table() {
    use handey_planner::regrasp::RegraspOptions;
    let path = format!(
        "{}/../../fixtures/scenes/regrasp-turn-over.ron",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace(
            "Box(size: (0.03, 0.05, 0.09))",
            "Box(size: (0.03, 0.09, 0.09))",
        )
        .replace("(0.45, 0.185, -0.355)", "(0.45, 0.205, -0.355)")
        .replace("(0.45, 0.115, -0.355)", "(0.45, 0.095, -0.355)");
    let scene = handey_scene::Scene::from_str(&text, &path).unwrap();
    let regrasp = RegraspOptions {
        max_regrasps: 1,
        max_placements: 8,
        ..RegraspOptions::default()
    };
    let out = plan_regrasps(&scene, &regrasp);
    eprintln!("no regrasp helps: {:?}", out.counts);
    assert!(!out.feasible());
    assert!(out.direct.plan.is_none());
    assert_eq!(out.counts.placements, 8);
    // The putdown leaves the only grasp faces on the table: every leg into it is ruled out
    // without planning (asked first at the last level), so no leg is planned at all.
    assert_eq!(out.counts.legs_planned, 0, "{:?}", out.counts);
    assert!(out.counts.legs_ruled_out >= 8, "{:?}", out.counts);
}

/// `covered_faces` (faces a finger cannot reach, lying flat on a support): the block of
/// regrasp-turn-over at pickup (standing on its −z face between two walls 5 mm from its y
/// faces: only the bottom is covered), at putdown (lying on an x face), lifted 1 mm (nothing),
/// and overhanging the table's edge (not covered: a finger could reach the face from below).
#[test]
fn covered_faces_are_the_ones_flat_on_a_support() {
    use handey_planner::regrasp::covered_faces;
    let scene = fixture("regrasp-turn-over");
    let part = &scene.part.solid;
    let face_with_normal = |n: DVec3| {
        part.faces()
            .iter()
            .position(|f| (f.normal() - n).length() < 1e-9)
            .unwrap()
    };
    let down_at = |pose: &handey_scene::Pose| {
        let r = pose.to_affine();
        part.faces()
            .iter()
            .position(|f| (r.transform_vector3(f.normal()) + DVec3::Z).length() < 1e-9)
            .unwrap()
    };
    assert_eq!(
        covered_faces(&scene, &scene.part.pickup),
        vec![face_with_normal(-DVec3::Z)]
    );
    assert_eq!(
        covered_faces(&scene, &scene.part.putdown),
        vec![down_at(&scene.part.putdown)]
    );
    let mut lifted = scene.part.pickup;
    lifted.translation[2] += 0.001;
    assert!(covered_faces(&scene, &lifted).is_empty());
    // The table's edge is at x = 0.9: the block's centre 1 cm inside it overhangs by 5 mm.
    let mut overhang = scene.part.putdown;
    overhang.translation[0] = 0.89;
    overhang.translation[1] = 0.0;
    assert!(covered_faces(&scene, &overhang).is_empty());
    overhang.translation[0] = 0.80;
    assert_eq!(covered_faces(&scene, &overhang).len(), 1);
}

/// regrasp-upside-down: no plan with one regrasp, a plan with two (the part turned upside down
/// in two quarter turns), every leg verified; the legs meet.
#[test]
fn the_upside_down_block_needs_two_regrasps() {
    use handey_planner::regrasp::RegraspOptions;
    let scene = fixture("regrasp-upside-down");
    let one = RegraspOptions {
        max_regrasps: 1,
        ..RegraspOptions::default()
    };
    let out = plan_regrasps(&scene, &one);
    eprintln!("one regrasp: {:?}", out.counts);
    assert!(!out.feasible(), "one regrasp suffices");
    let out = plan_regrasps(&scene, &RegraspOptions::default());
    eprintln!("two regrasps: {:?}", out.counts);
    assert_eq!(out.regrasps(), Some(2));
    for w in out.legs.windows(2) {
        assert_eq!(w[0].scene.part.putdown, w[1].scene.part.pickup);
    }
    assert_eq!(out.legs[0].scene.part.pickup, scene.part.pickup);
    assert_eq!(out.legs[2].scene.part.putdown, scene.part.putdown);
    for leg in &out.legs {
        assert!(leg.outcome.plan.as_ref().unwrap().verification.passed);
    }
}
