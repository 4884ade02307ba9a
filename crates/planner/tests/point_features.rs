//! Face-edge and face-vertex grasps (the paper: "at least one of the features should be an
//! object face"): a wedge whose only fitting pairs are face-edge pairs and a tetrahedron, which
//! has no two parallel faces, get grasps; each plan passes the planner's exact verification and
//! an independent check written here (the edge or vertex on the closed `-x` finger's pad, the
//! inscribed circle inside the face, parry3d-f64 on the part's own mesh: both pads pressed 1 µm
//! in touch the part, 1 µm off they touch nothing).
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use glam::{DAffine3, DVec2, DVec3};
use handey_planner::{PlanOptions, PlanOutcome, Planner, VerifyOptions};
use handey_scene::{Feature, FeaturePair, GripperPart, Scene, pose_grasp_gripper};
use handey_world::Worlds;
use parry3d_f64::query::intersection_test;
use parry3d_f64::shape::Cuboid;

fn fixture(name: &str) -> Scene {
    Scene::load(format!(
        "{}/../../fixtures/scenes/{name}.ron",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

/// A right-angled wedge 4 × 12 × 4 cm (its caps, 12 cm apart, do not fit the 8.5 cm
/// gripper) on a narrow post at pickup and at putdown (turned by 90°).
fn wedge_scene() -> Scene {
    let text = r#"Scene(
        name: "wedge-edge",
        part: (name: "wedge", shape: Wedge(size: (0.04, 0.12, 0.04)),
            pickup: (translation: (0.45, 0.12, -0.33)),
            putdown: (translation: (0.45, -0.12, -0.33), rotation: Rpy(0.0, 0.0, 1.5707963267948966))),
        obstacles: [
            (name: "table", role: Table, shape: Box(size: (0.7, 0.9, 0.05)), pose: (translation: (0.55, 0.0, -0.425))),
            (name: "post_pickup", shape: Box(size: (0.008, 0.04, 0.05)), pose: (translation: (0.45, 0.12, -0.375))),
            (name: "post_putdown", shape: Box(size: (0.04, 0.008, 0.05)), pose: (translation: (0.45, -0.12, -0.375))),
        ],
        robot: (urdf: "../robots/puma560.urdf", base: (translation: (0.0, 0.0, -0.6718))),
        gripper: File("../grippers/parallel-jaw.ron"),
        resolution: (cell: 0.002, theta_slices: 64),
    )"#;
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/scenes/wedge-edge.ron"
    );
    Scene::from_str(text, path).unwrap()
}

fn gripper_only(scene: &Scene) -> PlanOutcome {
    Planner::new(scene, None, PlanOptions::default())
        .plan()
        .unwrap()
}

/// Distance from `p` to the segment `a b` (a point when `a == b`), written afresh.
fn dist_segment(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let t = if ab.length_squared() == 0.0 {
        0.0
    } else {
        ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
    };
    (a + t * ab - p).length()
}

/// Signed depth of `p` in the convex counter-clockwise polygon `ring` (positive inside).
fn convex_depth(ring: &[DVec2], p: DVec2) -> f64 {
    let n = ring.len();
    (0..n)
        .map(|k| {
            let (a, b) = (ring[k], ring[(k + 1) % n]);
            let e = (b - a).normalize();
            // Inward normal of a counter-clockwise ring: e rotated by +90°.
            DVec2::new(-e.y, e.x).dot(p - a)
        })
        .fold(f64::INFINITY, f64::min)
}

/// The independent check of a face-edge or face-vertex grasp at both ends.
fn check_point_grasp(scene: &Scene, pair: &FeaturePair, grasp: [f64; 3]) {
    let [x, y, theta] = grasp;
    let g = &scene.gripper;
    let part = &scene.part.solid;
    // The feature's vertices, from the pair's second feature.
    let ids: Vec<usize> = match pair.second {
        Feature::Edge([a, b]) => vec![a, b],
        Feature::Vertex(v) => vec![v],
        Feature::Face(_) => panic!("not a point feature: {}", pair.label()),
    };
    let pose_object_gripper = pair.frame.pose_object_grasp * pose_grasp_gripper(x, y, theta);
    let to_gripper = pose_object_gripper.inverse();
    let d = pair.distance;
    // In the gripper frame the -x pad closed on the feature is the plane x = -d/2, the pad the
    // rectangle |y| ≤ width/2, |z| ≤ length/2; the feature lies in that plane and the part
    // nowhere beyond it.
    let pts: Vec<DVec3> = ids
        .iter()
        .map(|&i| to_gripper.transform_point3(part.vertices()[i]))
        .collect();
    for p in &pts {
        assert!((p.x + 0.5 * d).abs() < 1e-9, "{p} not on the -x pad plane");
    }
    for v in part.vertices() {
        let q = to_gripper.transform_point3(*v);
        assert!(q.x >= -0.5 * d - 1e-9 && q.x <= 0.5 * d + 1e-9, "{q}");
    }
    // Some point of the feature lies on the pad (sampled segment, every 0.1 mm).
    let on_pad = |p: DVec3| {
        p.y.abs() <= 0.5 * g.finger.width + 1e-12 && p.z.abs() <= 0.5 * g.finger.length + 1e-12
    };
    let steps = 1000;
    let touches = (0..=steps).any(|k| {
        let t = f64::from(k) / f64::from(steps);
        on_pad(pts[0] + t * (pts[pts.len() - 1] - pts[0]))
    });
    assert!(touches, "the feature misses the -x pad: {pts:?}");
    // The inscribed circle at the grasp point lies inside face_a (convex faces here) and meets
    // the feature's projection.
    let p = DVec2::new(x, y);
    let r = g.inscribed_radius();
    assert!(convex_depth(&pair.polygon_a, p) >= r - 1e-12);
    let b = &pair.polygon_b;
    assert!(dist_segment(p, b[0], b[b.len() - 1]) <= r + 1e-12);
    // parry3d-f64 on the part's own mesh and the obstacles, at pickup and putdown.
    let mesh = part.to_trimesh().unwrap();
    for pose_world_part in [
        scene.part.pickup.to_affine(),
        scene.part.putdown.to_affine(),
    ] {
        let pose_world_gripper = pose_world_part * pose_object_gripper;
        let finger = |f: GripperPart, opening: f64| {
            let b = g.part_box(f, opening);
            (
                handey_scene::Pose::from_affine(
                    &(pose_world_gripper * DAffine3::from_translation(b.centre)),
                )
                .to_parry(),
                Cuboid::new(b.half_extents),
            )
        };
        let part_pose = handey_scene::Pose::from_affine(&pose_world_part).to_parry();
        for f in [GripperPart::FingerPos, GripperPart::FingerNeg] {
            let (pose, cuboid) = finger(f, d - 2e-6);
            assert!(
                intersection_test(&pose, &cuboid, &part_pose, &mesh)
                    .unwrap()
                    .intersecting,
                "{f:?} pressed 1 µm in does not touch the part"
            );
            let (pose, cuboid) = finger(f, d + 2e-6);
            assert!(
                !intersection_test(&pose, &cuboid, &part_pose, &mesh)
                    .unwrap()
                    .intersecting,
                "{f:?} 1 µm off touches the part"
            );
            for o in &scene.obstacles {
                let hull = o.solid.to_convex_hull().unwrap();
                let op =
                    handey_scene::Pose::from_affine(&o.pose_world_object.to_affine()).to_parry();
                assert!(
                    !intersection_test(&pose, &cuboid, &op, &hull)
                        .unwrap()
                        .intersecting,
                    "{f:?} closed touches {}",
                    o.name
                );
            }
        }
    }
}

/// The planned pair and grasp of an outcome, re-verified by the planner's verifier.
fn planned(scene: &Scene, outcome: &PlanOutcome) -> (FeaturePair, [f64; 3]) {
    let plan = outcome.plan.as_ref().expect("a plan");
    let pair = outcome.pairs[plan.pair].pair.clone();
    let worlds = Worlds::new(scene).unwrap();
    let verifier = handey_planner::testing::Verifier {
        gripper: &scene.gripper,
        frame: &pair.frame,
        feature_distance: pair.distance,
        faces: [&pair.rings_a, &pair.rings_b],
        worlds: &worlds,
        arm: None,
        options: VerifyOptions::default(),
    };
    let c = &plan.candidate;
    let v = verifier.verify(&c.approach, &c.departure, None, None);
    assert!(v.passed, "{v:?}");
    assert!(v.margins.grasp_m >= 0.0, "{v:?}");
    assert!(
        v.checks
            .iter()
            .any(|c| c.contains("face-edge or face-vertex"))
    );
    (pair, [c.grasp.x, c.grasp.y, c.grasp.theta])
}

#[test]
fn wedge_pairs_are_face_edge() {
    let scene = wedge_scene();
    let kinds: Vec<(&str, usize)> = scene
        .feature_pairs
        .iter()
        .map(|p| (p.kind(), p.face_a))
        .collect();
    // Faces: 0, 1 the caps (too far apart), 2 bottom, 3 slope, 4 back. The slope against the
    // bottom back edge first (the projected centre of mass lies on that edge's projection),
    // then the bottom against the ridge and the back against the front edge (both project onto
    // their face's boundary).
    assert_eq!(
        kinds,
        [("face-edge", 3), ("face-edge", 2), ("face-edge", 4)],
        "{:?}",
        scene
            .feature_pairs
            .iter()
            .map(FeaturePair::label)
            .collect::<Vec<_>>()
    );
    let slope = &scene.feature_pairs[0];
    assert!((slope.distance - 0.04 * 0.04 / (0.04f64.hypot(0.04))).abs() < 1e-12);
    assert!(slope.com_offset < 1e-12);
    assert_eq!(slope.overlap_area, 0.0);
    // The edge projects onto the slope along its full 12 cm.
    let piece = &slope.overlap[0];
    assert!(
        ((piece[1] - piece[0]).length() - 0.12).abs() < 1e-12,
        "{piece:?}"
    );
}

#[test]
fn a_wedge_gets_a_face_edge_grasp() {
    let scene = wedge_scene();
    let outcome = gripper_only(&scene);
    let (pair, grasp) = planned(&scene, &outcome);
    assert_eq!(pair.kind(), "face-edge");
    check_point_grasp(&scene, &pair, grasp);
}

#[test]
fn a_tetrahedron_gets_a_face_vertex_grasp() {
    let scene = fixture("tetrahedron-vertex");
    assert_eq!(scene.feature_pairs.len(), 4);
    assert!(
        scene
            .feature_pairs
            .iter()
            .all(|p| p.kind() == "face-vertex")
    );
    // Every face against the opposite vertex: the regular tetrahedron's height.
    for p in &scene.feature_pairs {
        assert!((p.distance - 0.06 * (2.0f64 / 3.0).sqrt()).abs() < 1e-12);
        let Feature::Vertex(v) = p.second else {
            panic!()
        };
        let face = scene.part.solid.face(p.face_a).unwrap();
        assert!(!face.outer().contains(&v));
    }
    let outcome = gripper_only(&scene);
    let (pair, grasp) = planned(&scene, &outcome);
    assert_eq!(pair.kind(), "face-vertex");
    check_point_grasp(&scene, &pair, grasp);
    // The bottom face (on the post) gave no plan.
    assert!(
        outcome
            .pairs
            .iter()
            .all(|d| d.pair.face_a != 0 || d.candidate.is_none())
    );
}

#[test]
fn a_tetrahedron_plans_with_the_robot() {
    let scene = fixture("tetrahedron-vertex");
    let robot = handey_kinematics::Robot::from_urdf_file(&scene.robot.urdf).unwrap();
    let arm = handey_planner::ArmInputs {
        robot: &robot,
        table: None,
        arm_collisions: true,
    };
    let options = PlanOptions {
        complete_motion: false,
        ..PlanOptions::default()
    };
    let outcome = Planner::new(&scene, Some(arm), options).plan().unwrap();
    let plan = outcome.plan.as_ref().expect("a plan with the robot");
    assert!(plan.verification.passed);
    let pair = &outcome.pairs[plan.pair].pair;
    assert_eq!(pair.kind(), "face-vertex");
    let g = plan.candidate.grasp;
    check_point_grasp(&scene, pair, [g.x, g.y, g.theta]);
}

/// The verifier refuses a face-vertex grasp moved off the vertex: the pad no longer touches
/// it, and the inscribed circle no longer meets it.
#[test]
fn a_grasp_moved_off_the_vertex_is_refused() {
    let scene = fixture("tetrahedron-vertex");
    let outcome = gripper_only(&scene);
    for d in &outcome.pairs {
        eprintln!(
            "{} (rank {}): {:?} {}",
            d.pair.label(),
            d.rank,
            d.stage,
            d.reason
        );
    }
    let plan = outcome.plan.as_ref().unwrap();
    let pair = &outcome.pairs[plan.pair].pair;
    let worlds = Worlds::new(&scene).unwrap();
    let verifier = handey_planner::testing::Verifier {
        gripper: &scene.gripper,
        frame: &pair.frame,
        feature_distance: pair.distance,
        faces: [&pair.rings_a, &pair.rings_b],
        worlds: &worlds,
        arm: None,
        options: VerifyOptions::default(),
    };
    let c = &plan.candidate;
    let g = c.grasp;
    let vertex = pair.polygon_b[0];
    // Away from the vertex's projection by the finger's half length plus 2 mm: the pad cannot
    // cover it at any θ... along the face, towards its centroid side opposite the vertex.
    let centroid = pair.polygon_a.iter().copied().sum::<DVec2>() / pair.polygon_a.len() as f64;
    let away = (centroid - vertex).normalize_or(DVec2::X);
    let shift = 0.5
        * scene
            .gripper
            .finger
            .length
            .hypot(scene.gripper.finger.width)
        + 0.002;
    let target = vertex + away * shift;
    let moved = handey_planner::Config {
        x: target.x,
        y: target.y,
        theta: g.theta,
    };
    let mut approach = c.approach.clone();
    *approach.last_mut().unwrap() = moved;
    let mut departure = c.departure.clone();
    departure[0] = moved;
    let v = verifier.verify(&approach, &departure, None, None);
    assert!(!v.passed, "{v:?}");
    assert!(v.margins.grasp_m < 0.0, "{v:?}");
    let f = v.paths[0].failure.clone().unwrap_or_default();
    assert!(
        f.contains("does not touch the part")
            || f.contains("misses the edge or vertex")
            || f.contains(" hits "),
        "{f}"
    );
    eprintln!("moved grasp: {f}");
}
