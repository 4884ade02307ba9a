//! Integration tests of handey-scene: fixtures, feature enumeration, every validation error,
//! mesh files, and property tests against brute-force references.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use glam::{DAffine3, DQuat, DVec2, DVec3};
use handey_scene::{
    FeaturePair, Gripper, GripperPart, Polyhedron, Pose, Rotation, Scene, SceneError,
    enumerate_feature_pairs, opposite_face_pairs, pose_grasp_gripper, quat_from_rpy, rpy_from_quat,
};
use proptest::prelude::*;
use std::f64::consts::FRAC_PI_2;

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures")
}

fn gripper() -> Gripper {
    Gripper::load(&fixtures().join("grippers/parallel-jaw.ron")).unwrap()
}

/// The face-face pairs, as `(face_a, face_b)`.
fn pairs_of(pairs: &[FeaturePair]) -> Vec<(usize, usize)> {
    pairs
        .iter()
        .filter(|p| p.kind() == "face-face")
        .map(|p| (p.face_a, p.face_b))
        .collect()
}

/// The face-edge and face-vertex pairs, in words (`face 3 and edge 0-3`).
fn point_pairs_of(pairs: &[FeaturePair]) -> Vec<String> {
    pairs
        .iter()
        .filter(|p| p.kind() != "face-face")
        .map(FeaturePair::label)
        .collect()
}

const T_PROFILE: [[f64; 2]; 8] = [
    [-0.01, 0.0],
    [0.01, 0.0],
    [0.01, 0.05],
    [0.03, 0.05],
    [0.03, 0.065],
    [-0.03, 0.065],
    [-0.03, 0.05],
    [-0.01, 0.05],
];

mod intake;

/// Fixture scenes: every one loads, with the feature pairs its comment promises.
mod fixtures_load {
    use super::*;

    fn load(name: &str) -> Scene {
        Scene::load(fixtures().join("scenes").join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
    }

    #[test]
    fn every_fixture_loads() {
        let mut names: Vec<PathBuf> = std::fs::read_dir(fixtures().join("scenes"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "ron"))
            .collect();
        names.sort();
        assert_eq!(names.len(), 10);
        for p in names {
            let s = Scene::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            assert!(!s.feature_pairs.is_empty());
            assert!(s.table().is_some(), "{}", s.name);
            assert_eq!(
                s.robot.urdf.file_name().unwrap().to_str().unwrap(),
                "puma560.urdf"
            );
            assert_eq!(s.gripper, gripper());
        }
    }

    #[test]
    fn fixture_objects_lie_in_the_default_workspace_box() {
        // README.md: x in [0.25, 0.75], y in [-0.35, 0.35], z in [-0.4, 0.0] (the table excepted).
        // `low-table.ron` stands the robot at the world origin with the parts near the floor,
        // outside this box on purpose (the orientation-range tables cover the arm's whole reach).
        for entry in std::fs::read_dir(fixtures().join("scenes")).unwrap() {
            let p = entry.unwrap().path();
            if p.extension().is_none_or(|e| e != "ron")
                || p.file_stem().is_some_and(|s| s == "low-table")
            {
                continue;
            }
            let s = Scene::load(&p).unwrap();
            let mut solids = vec![
                (s.part.name.clone(), &s.part.solid, s.part.pickup),
                (s.part.name.clone(), &s.part.solid, s.part.putdown),
            ];
            for o in s.obstacles.iter().filter(|o| o.name != "table") {
                solids.push((o.name.clone(), &o.solid, o.pose_world_object));
            }
            for (name, solid, pose) in solids {
                for v in solid.vertices_world(&pose.to_affine()) {
                    let ok = (0.25 - 1e-9..=0.75 + 1e-9).contains(&v.x)
                        && (-0.35 - 1e-9..=0.35 + 1e-9).contains(&v.y)
                        && (-0.4 - 1e-9..=1e-9).contains(&v.z);
                    assert!(ok, "{}: {name} vertex {v} outside the box", s.name);
                }
            }
        }
    }

    #[test]
    fn fixture_feature_pairs() {
        let s = load("fig1-stability.ron");
        assert_eq!(pairs_of(&s.feature_pairs), [(0, 1), (2, 4)]);
        assert!((s.feature_pairs[0].overlap_area - 0.5 * (0.05 + 0.025) * 0.032).abs() < 1e-12);
        // The trapezoid's slanted sides against the opposite bottom edges, after the face pairs.
        assert_eq!(
            point_pairs_of(&s.feature_pairs),
            ["face 3 and edge 0-4", "face 5 and edge 1-5"]
        );
        assert_eq!(s.feature_pairs[2].kind(), "face-edge");
        let s = load("fig2-kinematics.ron");
        assert_eq!(pairs_of(&s.feature_pairs), [(0, 1)]);
        assert_eq!(
            point_pairs_of(&s.feature_pairs),
            [
                "face 3 and edge 0-3",
                "face 4 and edge 1-4",
                "face 2 and edge 2-5"
            ]
        );
        let s = load("tetrahedron-vertex.ron");
        assert!(pairs_of(&s.feature_pairs).is_empty());
        assert_eq!(
            point_pairs_of(&s.feature_pairs),
            [
                "face 0 and vertex 3",
                "face 1 and vertex 2",
                "face 2 and vertex 0",
                "face 3 and vertex 1"
            ]
        );
        let s = load("fig3-transit.ron");
        assert_eq!(pairs_of(&s.feature_pairs), [(0, 1), (2, 3), (4, 5)]);
        let s = load("fig4-departure.ron");
        assert_eq!(
            pairs_of(&s.feature_pairs),
            [(0, 1), (3, 9), (2, 6), (4, 6), (6, 8), (5, 7)]
        );
        let s = load("fig6-sample.ron");
        assert_eq!(s.feature_pairs.len(), 5);
        assert_eq!(pairs_of(&s.feature_pairs)[0], (0, 1));
        // Boxes, Ts and Ls: every face is in a face-face pair or faces a face.
        for name in [
            "fig3-transit.ron",
            "fig4-departure.ron",
            "fig5-joint-limits.ron",
            "fig6-sample.ron",
            "low-table.ron",
            "regrasp-turn-over.ron",
        ] {
            assert!(
                point_pairs_of(&load(name).feature_pairs).is_empty(),
                "{name}"
            );
        }
    }

    fn intersects(a: &Polyhedron, pa: &DAffine3, b: &Polyhedron, pb: &DAffine3) -> bool {
        let (ha, hb) = (a.to_convex_hull().unwrap(), b.to_convex_hull().unwrap());
        parry3d_f64::query::intersection_test(
            &handey_scene::Pose::from_affine(pa).to_parry(),
            &ha,
            &handey_scene::Pose::from_affine(pb).to_parry(),
            &hb,
        )
        .unwrap()
        .intersecting
    }

    #[test]
    fn fig3_bracket_clears_the_block_and_hangs_just_above_the_obvious_grasp() {
        let s = load("fig3-transit.ron");
        let bracket = s.obstacles.iter().find(|o| o.name == "bracket").unwrap();
        let pb = bracket.pose_world_object.to_affine();
        let part = &s.part.solid;
        let pick = s.part.pickup.to_affine();
        let put = s.part.putdown.to_affine();
        assert!(!intersects(part, &pick, &bracket.solid, &pb));
        assert!(!intersects(part, &put, &bracket.solid, &pb));
        // Turned upside down on the way: the block's +z face points down at putdown.
        let up = put.transform_vector3(DVec3::Z);
        assert!((up + DVec3::Z).length() < 1e-12);
        // The obvious grasp (pair (0, 1) 4 mm from the centre of mass, gripper horizontal: the
        // plan without the bracket) is free at both ends, closed and open; raised by 1 cm the
        // gripper body meets the bracket. 4 mm further in, the flange already touches it.
        let p = s.feature_pairs.first().unwrap();
        assert_eq!((p.face_a, p.face_b), (0, 1));
        let (x, y, theta) = (-0.004, -0.001, std::f64::consts::PI);
        for opening in [p.distance, s.gripper.approach_opening(p.distance)] {
            for w_o in [pick, put] {
                let hit = gripper_hit(&s, p, &w_o, x, y, theta, opening);
                assert_eq!(hit, None, "opening {opening}");
            }
        }
        let raised = DAffine3::from_translation(DVec3::new(0.0, 0.0, 0.01)) * put;
        assert_eq!(
            gripper_hit(&s, p, &raised, x, y, theta, p.distance),
            Some((GripperPart::Body, "bracket".to_string()))
        );
        assert_eq!(
            gripper_hit(&s, p, &put, 0.0, y, theta, p.distance),
            Some((GripperPart::Flange, "bracket".to_string()))
        );
    }

    /// Whether the gripper at grasp configuration (x, y, θ) of `pair`, fingers `opening`
    /// apart, touches any obstacle when the part is at `w_o`.
    fn gripper_collides(
        s: &Scene,
        pair: &FeaturePair,
        w_o: &DAffine3,
        x: f64,
        y: f64,
        theta: f64,
        opening: f64,
    ) -> bool {
        gripper_hit(s, pair, w_o, x, y, theta, opening).is_some()
    }

    /// The first gripper part and obstacle that touch, as [`gripper_collides`].
    fn gripper_hit(
        s: &Scene,
        pair: &FeaturePair,
        w_o: &DAffine3,
        x: f64,
        y: f64,
        theta: f64,
        opening: f64,
    ) -> Option<(GripperPart, String)> {
        let w_g = pair.frame.pose_world_gripper(w_o, x, y, theta);
        GripperPart::ALL.iter().find_map(|&part| {
            let b = s.gripper.part_box(part, opening);
            let solid =
                Polyhedron::cuboid((2.0 * b.half_extents).to_array(), Path::new("g"), "g").unwrap();
            let pose = w_g * DAffine3::from_translation(b.centre);
            s.obstacles
                .iter()
                .find(|o| intersects(&solid, &pose, &o.solid, &o.pose_world_object.to_affine()))
                .map(|o| (part, o.name.clone()))
        })
    }

    #[test]
    fn fig3_the_other_pair_is_free_at_both_ends_and_raised_at_putdown() {
        let s = load("fig3-transit.ron");
        let p = pair(&s, 2, 3);
        let pick = s.part.pickup.to_affine();
        let put = s.part.putdown.to_affine();
        let theta = std::f64::consts::PI;
        for opening in [p.distance, s.gripper.approach_opening(p.distance)] {
            for w_o in [pick, put] {
                let hit = gripper_hit(&s, p, &w_o, -0.005, 0.0, theta, opening);
                assert_eq!(hit, None, "opening {opening}");
            }
        }
        // Closed on the block, raised 3 cm straight up from the putdown: still free.
        let raised = DAffine3::from_translation(DVec3::new(0.0, 0.0, 0.03)) * put;
        assert_eq!(
            gripper_hit(&s, p, &raised, -0.005, 0.0, theta, p.distance),
            None
        );
    }

    fn thetas() -> impl Iterator<Item = f64> {
        (0..16).map(|k| std::f64::consts::TAU * f64::from(k) / 16.0)
    }

    fn pair(s: &Scene, a: usize, b: usize) -> &FeaturePair {
        s.feature_pairs
            .iter()
            .find(|p| (p.face_a, p.face_b) == (a, b))
            .unwrap()
    }

    #[test]
    fn fig1_centroid_grasp_collides_at_putdown_a_higher_one_does_not() {
        let s = load("fig1-stability.ron");
        let p = pair(&s, 0, 1);
        let (pick, put) = (s.part.pickup.to_affine(), s.part.putdown.to_affine());
        let closed = p.distance;
        for theta in thetas() {
            assert!(
                gripper_collides(&s, p, &put, 0.0, 0.0, theta, closed),
                "θ {theta}"
            );
        }
        // 9 mm above the centroid, nearly horizontal (163°, tilted up), the finger above the
        // low block: free at both ends.
        let (x, y, theta) = (-0.006, 0.009, 163f64.to_radians());
        assert!(p.overlap_contains(DVec2::new(x, y)));
        for opening in [closed, s.gripper.approach_opening(closed)] {
            assert!(!gripper_collides(&s, p, &pick, x, y, theta, opening));
            assert!(!gripper_collides(&s, p, &put, x, y, theta, opening));
        }
        assert!(p.stability(DVec2::new(x, y)) < p.stability(DVec2::ZERO));
    }

    #[test]
    fn fig4_open_fingers_collide_on_the_t_faces_pair_but_not_on_the_bar_ends() {
        let s = load("fig4-departure.ron");
        let put = s.part.putdown.to_affine();
        let pick = s.part.pickup.to_affine();
        let faces = pair(&s, 0, 1);
        let open = s.gripper.approach_opening(faces.distance);
        // Closed on the T at the centre of mass from above: fits at putdown.
        assert!(!gripper_collides(
            &s,
            faces,
            &put,
            0.0,
            0.0,
            FRAC_PI_2,
            faces.distance
        ));
        // Open, at every grasp point (inscribed finger circle inside the faces' overlap, checked
        // at 16 points of the circle), any θ: hits the block.
        let r = s.gripper.inscribed_radius();
        let inscribed_inside = |q: DVec2| {
            faces.overlap_contains(q)
                && (0..16).all(|k| {
                    let a = std::f64::consts::TAU * f64::from(k) / 16.0;
                    faces.overlap_contains(q + r * DVec2::new(a.cos(), a.sin()))
                })
        };
        let mut grasp_points = 0;
        for i in -20..=20 {
            for j in -20..=20 {
                let q = DVec2::new(f64::from(i) * 0.002, f64::from(j) * 0.002);
                if !inscribed_inside(q) {
                    continue;
                }
                grasp_points += 1;
                for theta in thetas() {
                    assert!(
                        gripper_collides(&s, faces, &put, q.x, q.y, theta, open),
                        "{q} θ {theta}"
                    );
                }
            }
        }
        assert!(grasp_points > 50, "{grasp_points} grasp points");
        // The bar's ends from above: free at both ends, fingers open.
        let ends = pair(&s, 5, 7);
        let open = s.gripper.approach_opening(ends.distance);
        let up = (0..16)
            .map(|k| std::f64::consts::TAU * f64::from(k) / 16.0)
            .find(|t| {
                (ends
                    .frame
                    .pose_world_gripper(&put, 0.0, 0.0, *t)
                    .transform_vector3(DVec3::NEG_Z)
                    - DVec3::Z)
                    .length()
                    < 1e-9
            })
            .unwrap();
        assert!(!gripper_collides(&s, ends, &put, 0.0, 0.0, up, open));
        assert!(!gripper_collides(&s, ends, &pick, 0.0, 0.0, up, open));
    }

    #[test]
    fn fig5_and_fig6_have_collision_free_grasps_at_both_ends() {
        let s = load("fig5-joint-limits.ron");
        let p = pair(&s, 3, 9);
        let open = s.gripper.approach_opening(p.distance);
        let theta = 135f64.to_radians();
        for pose in [s.part.pickup, s.part.putdown] {
            assert!(!gripper_collides(
                &s,
                p,
                &pose.to_affine(),
                0.0,
                0.0,
                theta,
                open
            ));
        }
        let s = load("fig6-sample.ron");
        let free = s.feature_pairs.iter().any(|p| {
            let open = s.gripper.approach_opening(p.distance);
            thetas().any(|t| {
                [s.part.pickup, s.part.putdown]
                    .iter()
                    .all(|pose| !gripper_collides(&s, p, &pose.to_affine(), 0.0, 0.0, t, open))
            })
        });
        assert!(free);
    }

    #[test]
    fn fig4_finger_fits_closed_but_cannot_open() {
        let s = load("fig4-departure.ron");
        let g = gripper();
        let block = s
            .obstacles
            .iter()
            .find(|o| o.name == "block_behind")
            .unwrap();
        let put = s.part.putdown.to_affine();
        // Face 0 (object -y) faces the block (world +x).
        let n = put.transform_vector3(s.part.solid.face_normal(0).unwrap());
        assert!((n - DVec3::X).length() < 1e-12);
        let face_x = s
            .part
            .solid
            .vertices_world(&put)
            .iter()
            .map(|v| v.x)
            .fold(f64::NEG_INFINITY, f64::max);
        let block_x = block.pose_world_object.translation()[0] + block.solid.aabb().0.x;
        let gap = block_x - face_x;
        assert!(
            gap >= g.finger.thickness && gap < g.finger.thickness + g.clearance,
            "gap {gap}"
        );
        let pb = block.pose_world_object.to_affine();
        assert!(!intersects(&s.part.solid, &put, &block.solid, &pb));
    }

    #[test]
    fn fig1_low_block_blocks_the_centroid_grasp_but_not_the_top() {
        // Geometry check of the fixture's premise: at putdown the low block lies within the
        // finger's thickness of the robot-facing trapezoid face, and the finger's inscribed
        // circle around the centroid reaches below its top.
        let s = load("fig1-stability.ron");
        let pair = &s.feature_pairs[0];
        let block = s.obstacles.iter().find(|o| o.name == "low_block").unwrap();
        let w_o = s.part.putdown.to_affine();
        // Face 1 (+y in the object) faces the robot (world -x) after the 90° yaw.
        let n_world = w_o.transform_vector3(s.part.solid.face_normal(1).unwrap());
        assert!((n_world - DVec3::NEG_X).length() < 1e-12);
        let (lo, hi) = block.solid.aabb();
        let block_max_x = block.pose_world_object.translation()[0] + hi.x;
        let face_x = 0.5 - 0.02;
        assert!(face_x - block_max_x < gripper().finger.thickness);
        assert!(block.pose_world_object.translation()[2] + lo.z <= -0.4 + 1e-12);
        let com_world = w_o.transform_point3(s.part.solid.centre_of_mass());
        let block_top = block.pose_world_object.translation()[2] + hi.z;
        assert!(com_world.z - s.gripper.inscribed_radius() < block_top);
        // The trapezoid's top is above the low block's by more than the finger's width.
        assert!(w_o.translation.z + 0.032 - block_top > gripper().finger.width);
        assert!(pair.overlap_contains(DVec2::ZERO));
    }
}

/// Feature enumeration on boxes, wedges and T prisms against hand-computed pairs.
mod features {
    use super::*;

    #[test]
    fn cube_has_three_pairs_and_a_long_box_fewer() {
        let g = gripper();
        let cube = Polyhedron::cuboid([0.04; 3], Path::new("t"), "cube").unwrap();
        let pairs = enumerate_feature_pairs(&cube, &g);
        assert_eq!(pairs_of(&pairs), [(0, 1), (2, 3), (4, 5)]);
        for p in &pairs {
            assert!((p.distance - 0.04).abs() < 1e-15);
            assert!((p.overlap_area - 0.0016).abs() < 1e-15);
            assert_eq!(p.com_offset, 0.0);
        }
        // 0.07 + 2·0.008 > 0.085: the x pair does not fit.
        let b = Polyhedron::cuboid([0.07, 0.03, 0.04], Path::new("t"), "b").unwrap();
        assert_eq!(pairs_of(&enumerate_feature_pairs(&b, &g)), [(2, 3), (4, 5)]);
        assert_eq!(opposite_face_pairs(&b).len(), 3);
        let b = Polyhedron::cuboid([0.07, 0.09, 0.04], Path::new("t"), "b").unwrap();
        assert_eq!(pairs_of(&enumerate_feature_pairs(&b, &g)), [(4, 5)]);
    }

    #[test]
    fn wedge_has_its_triangles_then_face_edge_pairs() {
        let w = Polyhedron::wedge([0.06, 0.04, 0.04], Path::new("t"), "w").unwrap();
        let pairs = enumerate_feature_pairs(&w, &gripper());
        assert_eq!(pairs_of(&pairs), [(0, 1)]);
        // Slope, back and bottom against the edge opposite each (no two are parallel).
        assert_eq!(
            point_pairs_of(&pairs),
            [
                "face 3 and edge 0-3",
                "face 4 and edge 1-4",
                "face 2 and edge 2-5"
            ]
        );
        assert_eq!(pairs[0].kind(), "face-face");
        let p = &pairs[0];
        assert!((p.overlap_area - 0.5 * 0.06 * 0.04).abs() < 1e-15);
        assert!((p.normal - DVec3::NEG_Y).length() < 1e-15);
        // n = -y: u is object x (x and z tie at 0, x first), v = n × u = +z.
        assert!((p.frame.u() - DVec3::X).length() < 1e-15);
        assert!((p.frame.v() - DVec3::Z).length() < 1e-15);
        // Origin: the centroid of the triangle (-x/3, -z/3 from the box centre... i.e. -0.01, -0.00667).
        let c = p.frame.origin();
        assert!((c - DVec3::new(-0.01, 0.0, -0.02 / 3.0)).length() < 1e-12);
    }

    #[test]
    fn t_prism_pairs() {
        let t = Polyhedron::prism(&T_PROFILE, 0.03, Path::new("t"), "t").unwrap();
        let pairs = enumerate_feature_pairs(&t, &gripper());
        assert_eq!(
            pairs_of(&pairs),
            [(0, 1), (3, 9), (2, 6), (4, 6), (6, 8), (5, 7)]
        );
        let area = |a, b| {
            pairs
                .iter()
                .find(|p| (p.face_a, p.face_b) == (a, b))
                .unwrap()
                .overlap_area
        };
        assert!((area(0, 1) - (0.02 * 0.05 + 0.06 * 0.015)).abs() < 1e-15);
        assert!((area(3, 9) - 0.05 * 0.03).abs() < 1e-15);
        assert!((area(2, 6) - 0.02 * 0.03).abs() < 1e-15);
        assert!((area(4, 6) - 0.02 * 0.03).abs() < 1e-15);
        assert!((area(5, 7) - 0.015 * 0.03).abs() < 1e-15);
        // Overhang pairs are 1.5 cm apart; the centre of mass is 1 cm from their overlap.
        let p46 = pairs
            .iter()
            .find(|p| (p.face_a, p.face_b) == (4, 6))
            .unwrap();
        assert!((p46.distance - 0.015).abs() < 1e-15);
        assert!((p46.com_offset - 0.01).abs() < 1e-12);
        // The stem's side and the opposite bar end only touch: no pair.
        assert!(FeaturePair::from_faces(&t, 3, 7).is_err());
    }

    #[test]
    fn grasp_configuration_to_gripper_pose() {
        let c = Polyhedron::cuboid([0.03, 0.04, 0.05], Path::new("t"), "c").unwrap();
        let pair = FeaturePair::from_faces(&c, 0, 1).unwrap();
        let g = gripper();
        let theta = 0.7;
        let o_g = pair.frame.pose_object_gripper(0.01, -0.005, theta);
        // Reference point on the mid-plane at x·u + y·v.
        let r = o_g.transform_point3(DVec3::ZERO);
        let expected = pair.frame.origin() + 0.01 * pair.frame.u() - 0.005 * pair.frame.v();
        assert!((r - expected).length() < 1e-15);
        // Gripper x along n; -z along cos θ u + sin θ v.
        assert!((o_g.transform_vector3(DVec3::X) - pair.normal).length() < 1e-15);
        let back = theta.cos() * pair.frame.u() + theta.sin() * pair.frame.v();
        assert!((o_g.transform_vector3(DVec3::NEG_Z) - back).length() < 1e-15);
        // Finger +x closed on the part lies on face_a's side, outside the part.
        let fp = g.part_box(GripperPart::FingerPos, pair.distance);
        let inner = o_g.transform_point3(DVec3::new(fp.min().x, 0.0, 0.0));
        assert!((inner.x - (-0.015)).abs() < 1e-15, "{inner}");
        // World pose composes world ← object.
        let w_o = DAffine3::from_translation(DVec3::new(0.5, 0.0, -0.4));
        let w_g = pair.frame.pose_world_gripper(&w_o, 0.01, -0.005, theta);
        assert!(
            (w_g.transform_point3(DVec3::ZERO) - (expected + w_o.translation)).length() < 1e-15
        );
        let _ = pose_grasp_gripper(0.0, 0.0, 0.0);
    }

    #[test]
    fn stability_prefers_the_centre_of_mass() {
        let c = Polyhedron::cuboid([0.03, 0.04, 0.05], Path::new("t"), "c").unwrap();
        let pair = FeaturePair::from_faces(&c, 2, 3).unwrap();
        assert_eq!(pair.stability(DVec2::ZERO), 0.0);
        assert!(pair.stability(DVec2::new(0.01, 0.0)) > pair.stability(DVec2::new(0.0, 0.02)));
        assert!((pair.stability(DVec2::new(0.003, 0.004)) + 0.005).abs() < 1e-15);
    }
}

/// Every validation error, produced by an input, with its message checked.
mod validation {
    use super::*;

    struct Dir {
        dir: tempfile::TempDir,
    }

    impl Dir {
        fn new() -> Dir {
            let dir = tempfile::tempdir().unwrap();
            std::fs::write(dir.path().join("robot.urdf"), "<robot name=\"r\"/>").unwrap();
            Dir { dir }
        }
        fn path(&self, name: &str) -> PathBuf {
            self.dir.path().join(name)
        }
        fn scene(&self, text: &str) -> Result<Scene, SceneError> {
            let p = self.path("scene.ron");
            std::fs::write(&p, text).unwrap();
            Scene::load(&p)
        }
    }

    const GRIPPER: &str = "Inline(Gripper(finger: (thickness: 0.008, width: 0.02, length: 0.04), \
        body: (0.10, 0.04, 0.05), flange: (0.06, 0.06, 0.015), max_opening: 0.085, clearance: 0.008))";

    /// A valid scene with substitutions: SHAPE, PICKUP, EXTRA (part fields), URDF, RES, FEATURES.
    fn scene_text(subs: &[(&str, &str)]) -> String {
        let mut t = String::from(
            "Scene(
    name: \"t\",
    part: (
        name: \"block\",
        shape: @SHAPE@,
        pickup: @PICKUP@,
        putdown: (translation: (0.5, -0.1, -0.38)),@EXTRA@
    ),
    obstacles: [
        (name: \"table\", role: Table, shape: Box(size: (0.7, 0.9, 0.05)), pose: (translation: (0.55, 0.0, -0.425))),
    ],
    robot: (urdf: @URDF@),
    gripper: @GRIPPER@,
    resolution: @RES@,
    features: @FEATURES@,
)",
        );
        let defaults = [
            ("SHAPE", "Box(size: (0.04, 0.04, 0.04))"),
            (
                "PICKUP",
                "(translation: (0.5, 0.1, -0.38), rotation: Quat(0.0, 0.0, 0.0, 1.0))",
            ),
            ("EXTRA", ""),
            ("URDF", "\"robot.urdf\""),
            ("GRIPPER", GRIPPER),
            ("RES", "(cell: 0.002, theta_slices: 16)"),
            ("FEATURES", "None"),
        ];
        for (k, default) in defaults {
            let v = subs
                .iter()
                .find(|(s, _)| *s == k)
                .map_or(default, |(_, v)| v);
            t = t.replace(&format!("@{k}@"), v);
        }
        t
    }

    pub(super) fn scene_text_for_tests(subs: &[(&str, &str)]) -> String {
        scene_text(subs)
    }

    const CUBE_V: &str = "vertices: [(0.0, 0.0, 0.0), (0.04, 0.0, 0.0), (0.0, 0.04, 0.0), (0.04, 0.04, 0.0), \
        (0.0, 0.0, 0.04), (0.04, 0.0, 0.04), (0.0, 0.04, 0.04), (0.04, 0.04, 0.04)]";

    fn mesh(faces: &str) -> String {
        format!("Mesh({CUBE_V}, faces: [{faces}])")
    }

    const CUBE_FACES: [&str; 6] = [
        "[0, 4, 6, 2]",
        "[1, 3, 7, 5]",
        "[0, 1, 5, 4]",
        "[2, 6, 7, 3]",
        "[0, 2, 3, 1]",
        "[4, 5, 7, 6]",
    ];

    #[test]
    fn valid_template_loads() {
        let d = Dir::new();
        let s = d.scene(&scene_text(&[])).unwrap();
        assert_eq!(s.feature_pairs.len(), 3);
        let s = d
            .scene(&scene_text(&[("SHAPE", &mesh(&CUBE_FACES.join(", ")))]))
            .unwrap();
        assert!((s.part.solid.volume() - 0.04f64.powi(3)).abs() < 1e-15);
    }

    #[test]
    fn unreadable_file() {
        let e = Scene::load("/nonexistent/dir/scene.ron").unwrap_err();
        assert!(matches!(e, SceneError::Io { .. }));
        let m = e.to_string();
        assert!(
            m.starts_with("/nonexistent/dir/scene.ron: cannot read file"),
            "{m}"
        );
    }

    #[test]
    fn unknown_field() {
        let d = Dir::new();
        let e = d
            .scene(&scene_text(&[("EXTRA", "\n        colour: \"red\",")]))
            .unwrap_err();
        assert!(matches!(e, SceneError::Parse { line: 8, .. }), "{e:?}");
        let m = e.to_string();
        assert!(m.contains("scene.ron:8:") && m.contains("colour"), "{m}");
    }

    #[test]
    fn syntax_error_has_a_position() {
        let d = Dir::new();
        let e = d.scene("Scene(name: \"x\",, )").unwrap_err();
        assert!(matches!(e, SceneError::Parse { line: 1, .. }), "{e:?}");
    }

    #[test]
    fn non_finite_number() {
        let d = Dir::new();
        let e = d
            .scene(&scene_text(&[(
                "PICKUP",
                "(translation: (NaN, 0.1, -0.38))",
            )]))
            .unwrap_err();
        let m = e.to_string();
        assert!(matches!(e, SceneError::NonFinite { .. }), "{m}");
        assert!(
            m.contains("object `block`, field `pickup.translation.x`: value NaN is not finite"),
            "{m}"
        );
        let e = d
            .scene(&scene_text(&[("SHAPE", "Box(size: (0.04, inf, 0.04))")]))
            .unwrap_err();
        assert!(
            e.to_string()
                .contains("field `size.y`: value inf is not finite"),
            "{e}"
        );
    }

    #[test]
    fn zero_quaternion() {
        let d = Dir::new();
        let e = d
            .scene(&scene_text(&[(
                "PICKUP",
                "(translation: (0.5, 0.1, -0.38), rotation: Quat(0.0, 0.0, 0.0, 0.0))",
            )]))
            .unwrap_err();
        assert!(matches!(e, SceneError::ZeroQuaternion { .. }));
        let m = e.to_string();
        assert!(
            m.contains("object `block`, field `pickup.rotation`: quaternion has zero length"),
            "{m}"
        );
    }

    #[test]
    fn open_mesh() {
        let d = Dir::new();
        let e = d
            .scene(&scene_text(&[(
                "SHAPE",
                &mesh(&CUBE_FACES[..5].join(", ")),
            )]))
            .unwrap_err();
        assert!(
            matches!(
                e,
                SceneError::OpenMesh {
                    boundary_edges: 4,
                    ..
                }
            ),
            "{e:?}"
        );
        let m = e.to_string();
        assert!(
            m.contains("object `block`: mesh is not closed: 4 boundary edge(s)"),
            "{m}"
        );
    }

    #[test]
    fn inconsistent_orientation() {
        let d = Dir::new();
        let mut faces = CUBE_FACES;
        faces[5] = "[4, 6, 7, 5]";
        let e = d
            .scene(&scene_text(&[("SHAPE", &mesh(&faces.join(", ")))]))
            .unwrap_err();
        assert!(
            matches!(e, SceneError::InconsistentOrientation { .. }),
            "{e:?}"
        );
        assert!(
            e.to_string().contains("mesh is not consistently oriented"),
            "{e}"
        );
    }

    #[test]
    fn inside_out_mesh() {
        let d = Dir::new();
        let flipped: Vec<String> = CUBE_FACES
            .iter()
            .map(|f| {
                let mut v: Vec<&str> = f.trim_matches(['[', ']']).split(", ").collect();
                v.reverse();
                format!("[{}]", v.join(", "))
            })
            .collect();
        let e = d
            .scene(&scene_text(&[("SHAPE", &mesh(&flipped.join(", ")))]))
            .unwrap_err();
        assert!(matches!(e, SceneError::InsideOut { .. }), "{e:?}");
        assert!(e.to_string().contains("enclosed volume is -"), "{e}");
    }

    #[test]
    fn degenerate_face() {
        let d = Dir::new();
        let mut faces = CUBE_FACES.map(String::from);
        faces[4] = "[0, 2, 2, 3, 1]".into();
        let e = d
            .scene(&scene_text(&[("SHAPE", &mesh(&faces.join(", ")))]))
            .unwrap_err();
        assert!(
            matches!(e, SceneError::DegenerateFace { face: 4, .. }),
            "{e:?}"
        );
        let m = e.to_string();
        assert!(m.contains("object `block`: face 4 is degenerate"), "{m}");
        // Collinear vertices: zero area.
        let shape = "Mesh(vertices: [(0.0, 0.0, 0.0), (0.02, 0.0, 0.0), (0.04, 0.0, 0.0), (0.0, 0.04, 0.0), (0.0, 0.0, 0.04)], \
            faces: [[0, 1, 2], [0, 3, 2], [0, 4, 3], [0, 2, 4], [2, 3, 4]])";
        let e = d.scene(&scene_text(&[("SHAPE", shape)])).unwrap_err();
        assert!(
            matches!(e, SceneError::DegenerateFace { face: 0, .. }),
            "{e:?}"
        );
    }

    #[test]
    fn non_planar_face_and_bad_index() {
        let d = Dir::new();
        let shape = "Mesh(vertices: [(0.0, 0.0, 0.0), (0.04, 0.0, 0.0), (0.04, 0.04, 0.01), (0.0, 0.04, 0.0), (0.02, 0.02, 0.04)], \
            faces: [[0, 3, 2, 1], [0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]])";
        let e = d.scene(&scene_text(&[("SHAPE", shape)])).unwrap_err();
        assert!(e.to_string().contains("face 0 is not planar"), "{e}");
        let e = d
            .scene(&scene_text(&[(
                "SHAPE",
                &mesh("[0, 4, 6, 9], [1, 3, 7, 5], [0, 1, 5, 4], [2, 6, 7, 3]"),
            )]))
            .unwrap_err();
        assert!(
            e.to_string()
                .contains("face 0 refers to vertex 9, but there are only 8 vertices"),
            "{e}"
        );
    }

    #[test]
    fn part_wider_than_the_opening() {
        let d = Dir::new();
        let e = d
            .scene(&scene_text(&[("SHAPE", "Box(size: (0.08, 0.09, 0.1))")]))
            .unwrap_err();
        assert!(matches!(e, SceneError::PartTooWide { .. }), "{e:?}");
        let m = e.to_string();
        assert!(
            m.contains("part `block`: no pair of opposite faces fits the gripper (nor a face against an opposite edge or vertex): the narrowest feature pair is 0.08 m across, but the gripper opens at most 0.085 m"),
            "{m}"
        );
    }

    #[test]
    fn missing_urdf() {
        let d = Dir::new();
        let e = d
            .scene(&scene_text(&[("URDF", "\"../robots/nope.urdf\"")]))
            .unwrap_err();
        assert!(matches!(e, SceneError::MissingUrdf { .. }));
        let m = e.to_string();
        assert!(
            m.contains("robot, field `urdf`: file") && m.contains("nope.urdf does not exist"),
            "{m}"
        );
    }

    #[test]
    fn resolution_limits() {
        let d = Dir::new();
        let e = d
            .scene(&scene_text(&[("RES", "(cell: 0.00001, theta_slices: 16)")]))
            .unwrap_err();
        assert!(
            e.to_string().contains(
                "resolution, field `cell`: value 0.00001: cell size must lie in [0.0001, 0.1] m"
            ) || e
                .to_string()
                .contains("resolution, field `cell`: value 0.00001"),
            "{e}"
        );
        let e = d
            .scene(&scene_text(&[(
                "RES",
                "(cell: 0.002, theta_slices: 10000)",
            )]))
            .unwrap_err();
        assert!(
            e.to_string()
                .contains("field `theta_slices`: value 10000: theta_slices must lie in 1..=4096"),
            "{e}"
        );
    }

    #[test]
    fn explicit_features() {
        let d = Dir::new();
        let s = d
            .scene(&scene_text(&[("FEATURES", "Some((3, 2))")]))
            .unwrap();
        assert_eq!(pairs_of(&s.feature_pairs), [(2, 3)]);
        let e = d
            .scene(&scene_text(&[("FEATURES", "Some((0, 2))")]))
            .unwrap_err();
        assert!(
            e.to_string().contains("field `features`: faces (0, 2) are not a feature pair: their normals are not opposite"),
            "{e}"
        );
        let e = d
            .scene(&scene_text(&[("FEATURES", "Some((0, 17))")]))
            .unwrap_err();
        assert!(matches!(e, SceneError::InvalidFeatures { .. }), "{e}");
        let e = d
            .scene(&scene_text(&[
                ("SHAPE", "Box(size: (0.08, 0.04, 0.04))"),
                ("FEATURES", "Some((0, 1))"),
            ]))
            .unwrap_err();
        assert!(e.to_string().contains("must not exceed max_opening"), "{e}");
    }

    #[test]
    fn gripper_errors() {
        let d = Dir::new();
        let g = GRIPPER.replace("clearance: 0.008", "clearance: -0.001");
        let e = d.scene(&scene_text(&[("GRIPPER", &g)])).unwrap_err();
        assert!(
            e.to_string().contains(
                "gripper, field `clearance`: value -0.001: must be finite and not negative"
            ),
            "{e}"
        );
        let e = d
            .scene(&scene_text(&[("GRIPPER", "File(\"missing.ron\")")]))
            .unwrap_err();
        assert!(matches!(e, SceneError::Io { .. }), "{e}");
        assert!(
            e.to_string().contains("missing.ron: cannot read file"),
            "{e}"
        );
        std::fs::write(d.path("g.ron"), "Gripper(finger: (thickness: 0.008, width: 0.02, length: 0.04), body: (0.1, 0.04, 0.05), flange: (0.06, 0.06, 0.015), max_opening: 0.085, clearance: 0.008, colour: 1)").unwrap();
        let e = d
            .scene(&scene_text(&[("GRIPPER", "File(\"g.ron\")")]))
            .unwrap_err();
        assert!(matches!(e, SceneError::Parse { .. }), "{e}");
        assert!(
            e.to_string().contains("g.ron:1:") && e.to_string().contains("colour"),
            "{e}"
        );
    }

    #[test]
    fn shape_parameter_errors() {
        let d = Dir::new();
        let e = d
            .scene(&scene_text(&[("SHAPE", "Box(size: (0.04, 0.0, 0.04))")]))
            .unwrap_err();
        assert!(
            e.to_string()
                .contains("field `size.y`: size 0 must be positive"),
            "{e}"
        );
        let e = d
            .scene(&scene_text(&[(
                "SHAPE",
                "Prism(profile: [(0.0, 0.0), (0.04, 0.04), (0.04, 0.0), (0.0, 0.04)], depth: 0.03)",
            )]))
            .unwrap_err();
        assert!(
            e.to_string()
                .contains("field `profile`: is not a simple polygon"),
            "{e}"
        );
        let e = d
            .scene(&scene_text(&[("SHAPE", "File(\"part.ply\")")]))
            .unwrap_err();
        assert!(e.to_string().contains("cannot read"), "{e}");
        std::fs::write(d.path("part.ply"), "ply").unwrap();
        let e = d
            .scene(&scene_text(&[("SHAPE", "File(\"part.ply\")")]))
            .unwrap_err();
        assert!(
            e.to_string()
                .contains("unsupported extension `ply`; use .obj or .stl"),
            "{e}"
        );
        std::fs::write(
            d.path("bad.stl"),
            "solid x\n facet normal 0 0 1\n outer loop\n",
        )
        .unwrap();
        let e = d
            .scene(&scene_text(&[("SHAPE", "File(\"bad.stl\")")]))
            .unwrap_err();
        assert!(matches!(e, SceneError::MeshFile { .. }), "{e}");
    }

    #[test]
    fn duplicate_names() {
        let d = Dir::new();
        let t = scene_text(&[]).replace("(name: \"table\"", "(name: \"block\"");
        let e = d.scene(&t).unwrap_err();
        assert!(
            e.to_string().contains("object name `block` is used twice"),
            "{e}"
        );
    }
}

/// Hostile inputs: special files, oversized files, overflowing numbers, absurd
/// counts. Each is refused quickly with a message naming the file, or read correctly.
mod hostile {
    use super::*;
    use std::sync::mpsc;
    use std::time::Duration;

    fn fixture_scene_text() -> String {
        std::fs::read_to_string(fixtures().join("scenes/fig6-sample.ron")).unwrap()
    }

    /// Runs `f` on a thread; fails the test if it does not return within 10 s (a FIFO read
    /// would block forever).
    fn within_10s<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            let _ = tx.send(f());
        });
        rx.recv_timeout(Duration::from_secs(10))
            .expect("the load hung (a FIFO must be refused without opening it for reading)")
    }

    #[cfg(unix)]
    fn mkfifo(path: &Path) {
        let ok = std::process::Command::new("mkfifo")
            .arg(path)
            .status()
            .unwrap()
            .success();
        assert!(ok, "mkfifo failed");
    }

    #[cfg(unix)]
    #[test]
    fn fifo_scene_gripper_and_mesh_are_refused_without_hanging() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("pipe.ron");
        mkfifo(&fifo);
        let f = fifo.clone();
        let e = within_10s(move || Scene::load(&f)).unwrap_err();
        assert!(matches!(e, SceneError::Io { .. }), "{e:?}");
        assert!(e.to_string().contains("named pipe (FIFO)"), "{e}");
        let f = fifo.clone();
        let e = within_10s(move || Gripper::load(&f)).unwrap_err();
        assert!(e.to_string().contains("named pipe (FIFO)"), "{e}");
        // A FIFO as a mesh file of an otherwise valid scene.
        let stl = dir.path().join("part.stl");
        mkfifo(&stl);
        std::fs::write(dir.path().join("robot.urdf"), "<robot name=\"r\"/>").unwrap();
        let text = validation_text(&[("SHAPE", "File(\"part.stl\")")]);
        let p = dir.path().join("scene.ron");
        std::fs::write(&p, text).unwrap();
        let e = within_10s(move || Scene::load(&p)).unwrap_err();
        assert!(matches!(e, SceneError::MeshFile { .. }), "{e:?}");
        assert!(e.to_string().contains("named pipe (FIFO)"), "{e}");
    }

    #[cfg(unix)]
    #[test]
    fn devices_and_folders_are_refused() {
        let e = within_10s(|| Scene::load("/dev/zero")).unwrap_err();
        assert!(e.to_string().contains("/dev/zero: "), "{e}");
        assert!(e.to_string().contains("is a device"), "{e}");
        let e = within_10s(|| Gripper::load(Path::new("/dev/zero"))).unwrap_err();
        assert!(e.to_string().contains("is a device"), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let e = Scene::load(dir.path()).unwrap_err();
        assert!(e.to_string().contains("is a folder"), "{e}");
    }

    #[test]
    fn oversized_files_are_refused_before_reading() {
        let dir = tempfile::tempdir().unwrap();
        // Sparse: 17 MiB of nothing, refused from its size alone.
        let p = dir.path().join("big.ron");
        let f = std::fs::File::create(&p).unwrap();
        f.set_len(handey_scene::MAX_SCENE_FILE_BYTES + 1).unwrap();
        let t = std::time::Instant::now();
        let e = Scene::load(&p).unwrap_err();
        assert!(t.elapsed() < Duration::from_secs(1));
        let m = e.to_string();
        assert!(
            m.contains("over the limit of 16.8 MB for a scene file"),
            "{m}"
        );
        f.set_len(handey_scene::MAX_GRIPPER_FILE_BYTES + 1).unwrap();
        let e = Gripper::load(&p).unwrap_err();
        assert!(e.to_string().contains("for a gripper file"), "{e}");
    }

    #[test]
    fn byte_order_mark_is_accepted() {
        let dir = tempfile::tempdir().unwrap();
        let text = fixture_scene_text();
        // The fixture's relative paths made absolute, so that the copy loads from a tempdir.
        let scenes = dir.path().join("scenes");
        std::fs::create_dir(&scenes).unwrap();
        let text = text.replace("\"../", &format!("\"{}/", fixtures().display()));
        let p = scenes.join("bom.ron");
        std::fs::write(&p, format!("\u{feff}{text}")).unwrap();
        Scene::load(&p).unwrap();
    }

    #[test]
    fn overflowing_quaternion_is_normalised_not_identity() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("robot.urdf"), "<robot name=\"r\"/>").unwrap();
        let text = validation_text(&[(
            "PICKUP",
            "(translation: (0.5, 0.1, -0.38), rotation: Quat(0.0, 0.0, 1e155, 1e155))",
        )]);
        let p = dir.path().join("scene.ron");
        std::fs::write(&p, text).unwrap();
        let s = Scene::load(&p).unwrap();
        let q = s.part.pickup.rotation.to_quat();
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!((q.z - h).abs() < 1e-12 && (q.w - h).abs() < 1e-12, "{q:?}");
        for bad in ["Quat(0.0, 0.0, inf, 1.0)", "Quat(0.0, 0.0, 0.0, 1e-300)"] {
            let text = validation_text(&[(
                "PICKUP",
                &format!("(translation: (0.5, 0.1, -0.38), rotation: {bad})"),
            )]);
            std::fs::write(&p, text).unwrap();
            assert!(Scene::load(&p).is_err(), "{bad} accepted");
        }
    }

    #[test]
    fn too_many_obstacles_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("robot.urdf"), "<robot name=\"r\"/>").unwrap();
        let many: String = (0..=handey_scene::MAX_OBSTACLES)
            .map(|i| {
                format!(
                    "(name: \"o{i}\", shape: Box(size: (0.01, 0.01, 0.01)), pose: (translation: (-0.5, 0.0, 0.5))),\n"
                )
            })
            .collect();
        let text = validation_text(&[])
            .replace("    obstacles: [\n", &format!("    obstacles: [\n{many}"));
        let p = dir.path().join("scene.ron");
        std::fs::write(&p, text).unwrap();
        let t = std::time::Instant::now();
        let e = Scene::load(&p).unwrap_err();
        assert!(t.elapsed() < Duration::from_secs(5));
        assert!(
            matches!(e, SceneError::TooManyObstacles { count: 1026, .. }),
            "{e:?}"
        );
        assert!(e.to_string().contains("exceed the limit of 1024"), "{e}");
    }

    #[test]
    fn tiny_gripper_and_huge_numbers_give_short_messages() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("robot.urdf"), "<robot name=\"r\"/>").unwrap();
        let p = dir.path().join("scene.ron");
        let text = validation_text(&[]).replace("thickness: 0.008", "thickness: 5e-324");
        std::fs::write(&p, text).unwrap();
        let e = Scene::load(&p).unwrap_err();
        assert!(
            e.to_string().contains("below the smallest accepted size"),
            "{e}"
        );
        let text = validation_text(&[("RES", "(cell: 1e300, theta_slices: 16)")]);
        std::fs::write(&p, text).unwrap();
        let m = Scene::load(&p).unwrap_err().to_string();
        assert!(m.contains("value 1e300"), "{m}");
        assert!(m.len() < 400, "{m}");
    }

    /// A tiny cube once got "narrowest distance is inf m"; it is now its own reason.
    #[test]
    fn a_part_without_graspable_face_pairs_says_so() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("robot.urdf"), "<robot name=\"r\"/>").unwrap();
        let p = dir.path().join("scene.ron");
        let text = validation_text(&[("SHAPE", "Box(size: (0.000005, 0.000005, 0.000005))")]);
        std::fs::write(&p, text).unwrap();
        let e = Scene::load(&p).unwrap_err();
        let m = e.to_string();
        assert!(matches!(e, SceneError::NoOppositeFaces { .. }), "{m}");
        assert!(!m.contains("inf m"), "{m}");
        assert!(m.contains("nothing to grasp") && m.contains("block"), "{m}");
    }

    fn validation_text(subs: &[(&str, &str)]) -> String {
        super::validation::scene_text_for_tests(subs)
    }
}

/// OBJ and STL meshes: the committed fixtures and a binary STL written here.
mod mesh_files {
    use super::*;

    fn same_solid(a: &Polyhedron, b: &Polyhedron) {
        assert_eq!(a.face_count(), b.face_count());
        // Mesh files store f32 coordinates.
        assert!((a.volume() - b.volume()).abs() < 1e-6 * a.volume());
        assert!((a.centre_of_mass() - b.centre_of_mass()).length() < 1e-8);
        let g = gripper();
        let pa = enumerate_feature_pairs(a, &g);
        let pb = enumerate_feature_pairs(b, &g);
        assert_eq!(pa.len(), pb.len());
        for (x, y) in pa.iter().zip(&pb) {
            assert!((x.overlap_area - y.overlap_area).abs() < 1e-9);
            assert!((x.distance - y.distance).abs() < 1e-7);
        }
    }

    const L_PROFILE: [[f64; 2]; 6] = [
        [0.0, 0.0],
        [0.05, 0.0],
        [0.05, 0.02],
        [0.02, 0.02],
        [0.02, 0.05],
        [0.0, 0.05],
    ];
    const V_PROFILE: [[f64; 2]; 7] = [
        [-0.03, 0.0],
        [0.03, 0.0],
        [0.03, 0.04],
        [0.015, 0.04],
        [0.0, 0.02],
        [-0.015, 0.04],
        [-0.03, 0.04],
    ];

    fn load_file(path: &Path) -> Polyhedron {
        let shape = handey_scene::Shape::File(path.to_path_buf().into());
        shape.build(Path::new("x.ron"), "m").unwrap()
    }

    #[test]
    fn obj_l_block_matches_the_prism() {
        let obj = load_file(&fixtures().join("meshes/l-block.obj"));
        let prism = Polyhedron::prism(&L_PROFILE, 0.03, Path::new("t"), "l").unwrap();
        same_solid(&obj, &prism);
        assert_eq!(enumerate_feature_pairs(&obj, &gripper()).len(), 5);
    }

    #[test]
    fn ascii_stl_v_block_merges_into_polygons() {
        let stl = load_file(&fixtures().join("meshes/v-block.stl"));
        let prism = Polyhedron::prism(&V_PROFILE, 0.04, Path::new("t"), "v").unwrap();
        // 24 triangles merged back into 2 caps and 7 sides.
        assert_eq!(stl.face_count(), 9);
        same_solid(&stl, &prism);
        let pairs = enumerate_feature_pairs(&stl, &gripper());
        assert_eq!(pairs_of(&pairs).len(), 4);
        // The groove's slopes against the block's bottom edges.
        assert_eq!(
            point_pairs_of(&pairs),
            ["face 5 and edge 1-9", "face 6 and edge 0-7"]
        );
    }

    #[test]
    fn binary_stl_round_trip() {
        let prism = Polyhedron::prism(&T_PROFILE, 0.03, Path::new("t"), "t").unwrap();
        let v = prism.vertices();
        let tris: Vec<stl_io::Triangle> = prism
            .triangles()
            .iter()
            .map(|t| {
                let p = t.map(|i| v[i]);
                let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
                let f = |q: DVec3| stl_io::Vector::new([q.x as f32, q.y as f32, q.z as f32]);
                stl_io::Triangle {
                    normal: f(n),
                    vertices: [f(p[0]), f(p[1]), f(p[2])],
                }
            })
            .collect();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.stl");
        let mut file = std::fs::File::create(&path).unwrap();
        stl_io::write_stl(&mut file, tris.iter()).unwrap();
        drop(file);
        let stl = load_file(&path);
        same_solid(&stl, &prism);
        assert_eq!(enumerate_feature_pairs(&stl, &gripper()).len(), 6);
    }
}

/// Property tests against simple references.
mod properties {
    use super::*;

    fn same_rotation(a: DQuat, b: DQuat) -> bool {
        a.dot(b).abs() > 1.0 - 1e-12
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn rpy_round_trip(r in -3.1f64..3.1, p in -1.5f64..1.5, y in -3.1f64..3.1) {
            let q = quat_from_rpy(r, p, y);
            let [r2, p2, y2] = rpy_from_quat(q);
            prop_assert!(same_rotation(q, quat_from_rpy(r2, p2, y2)));
            prop_assert!((r - r2).abs() < 1e-9 && (p - p2).abs() < 1e-9 && (y - y2).abs() < 1e-9);
            // Reference: the matrix product Rz·Ry·Rx.
            let m = glam::DMat3::from_rotation_z(y) * glam::DMat3::from_rotation_y(p) * glam::DMat3::from_rotation_x(r);
            let v = DVec3::new(0.3, -0.5, 0.8);
            prop_assert!((m * v - q * v).length() < 1e-12);
        }

        #[test]
        fn pose_round_trip(
            t in prop::array::uniform3(-1.0f64..1.0),
            q in prop::array::uniform4(-1.0f64..1.0),
        ) {
            prop_assume!(q.iter().map(|x| x * x).sum::<f64>() > 1e-3);
            let mut pose = Pose { translation: t, rotation: Rotation::Quat(q[0], q[1], q[2], q[3]) };
            let text = ron::to_string(&pose).unwrap();
            let back: Pose = ron::from_str(&text).unwrap();
            prop_assert_eq!(back, pose);
            pose = Pose::from_affine(&pose.to_affine());
            let a = pose.to_affine();
            let b = Pose::from_affine(&a).to_affine();
            let p = DVec3::new(0.1, 0.2, 0.3);
            prop_assert!((a.transform_point3(p) - b.transform_point3(p)).length() < 1e-12);
            let parry = pose.to_parry();
            prop_assert!((parry.transform_point(p) - a.transform_point3(p)).length() < 1e-12);
        }

        /// Never panics on input: random polygon soups are accepted or refused with an error.
        #[test]
        fn random_meshes_never_panic(
            verts in prop::collection::vec(prop::array::uniform3(-1.0f64..1.0), 0..10),
            faces in prop::collection::vec(prop::collection::vec(0usize..12, 0..6), 0..10),
        ) {
            let v: Vec<DVec3> = verts.iter().map(|a| DVec3::from_array(*a)).collect();
            if let Ok(p) = Polyhedron::new(v, faces, Path::new("t"), "soup") {
                prop_assert!(p.volume() > 0.0);
                let _ = opposite_face_pairs(&p);
            }
        }

        /// Never panics on input: a valid scene with a random span deleted or replaced.
        #[test]
        fn mangled_scene_text_never_panics(start in 0usize..2000, len in 0usize..40, junk in "[(),:a-z0-9.\\-]{0,6}") {
            let path = fixtures().join("scenes/fig4-departure.ron");
            let text = std::fs::read_to_string(&path).unwrap();
            let chars: Vec<char> = text.chars().collect();
            let start = start.min(chars.len());
            let end = (start + len).min(chars.len());
            let mangled: String = chars[..start].iter().chain(junk.chars().collect::<Vec<_>>().iter()).chain(chars[end..].iter()).collect();
            let _ = Scene::from_str(&mangled, &path);
        }

        #[test]
        fn box_pairs_match_brute_force(size in prop::array::uniform3(0.005f64..0.12)) {
            let g = gripper();
            let b = Polyhedron::cuboid(size, Path::new("t"), "b").unwrap();
            let pairs = enumerate_feature_pairs(&b, &g);
            // Brute force: every face pair, opposite normals by exact dot product, distance by
            // the vertex extents, overlap = the product of the other two sizes.
            let mut expected = Vec::new();
            for a in 0..6 {
                for c in (a + 1)..6 {
                    let (na, nc) = (b.face_normal(a).unwrap(), b.face_normal(c).unwrap());
                    if na.dot(nc) > -0.999_999 {
                        continue;
                    }
                    let axis = (0..3).find(|k| na[*k].abs() > 0.5).unwrap();
                    let d = size[axis];
                    if d + 2.0 * g.clearance <= g.max_opening {
                        let area: f64 = (0..3).filter(|k| *k != axis).map(|k| size[k]).product();
                        expected.push((a, c, d, area));
                    }
                }
            }
            prop_assert_eq!(pairs.len(), expected.len());
            for (a, c, d, area) in expected {
                let p = pairs.iter().find(|p| (p.face_a, p.face_b) == (a, c)).unwrap();
                prop_assert!((p.distance - d).abs() < 1e-12);
                prop_assert!((p.overlap_area - area).abs() < 1e-12 * area.max(1e-6));
                prop_assert!(p.overlap_contains(DVec2::ZERO));
            }
            // Ranked by non-increasing area.
            for w in pairs.windows(2) {
                prop_assert!(w[0].overlap_area >= w[1].overlap_area - 1e-12);
            }
        }

        #[test]
        fn prism_overlap_matches_grid_sampling(
            stem in 0.01f64..0.03, bar in 0.035f64..0.07, h in 0.02f64..0.05, t in 0.005f64..0.02,
        ) {
            // A T prism; the caps pair's overlap is the whole T; check the overlap membership
            // against point-in-T on a grid (reference: the profile inequalities).
            let prof = [
                [-stem / 2.0, 0.0], [stem / 2.0, 0.0], [stem / 2.0, h], [bar / 2.0, h],
                [bar / 2.0, h + t], [-bar / 2.0, h + t], [-bar / 2.0, h], [-stem / 2.0, h],
            ];
            let tee = Polyhedron::prism(&prof, 0.03, Path::new("t"), "t").unwrap();
            let pair = FeaturePair::from_faces(&tee, 0, 1).unwrap();
            let area = stem * h + bar * t;
            prop_assert!((pair.overlap_area - area).abs() < 1e-12);
            let inside_t = |x: f64, z: f64| {
                (x.abs() < stem / 2.0 && z > 0.0 && z < h) || (x.abs() < bar / 2.0 && z > h && z < h + t)
            };
            let o = pair.frame;
            for i in 0..20 {
                for j in 0..20 {
                    let x = -0.04 + 0.08 * (f64::from(i) + 0.37) / 20.0;
                    let z = -0.005 + 0.1 * (f64::from(j) + 0.41) / 20.0;
                    let p = o.to_grasp(DVec3::new(x, 0.0, z));
                    prop_assert_eq!(pair.overlap_contains(DVec2::new(p.x, p.y)), inside_t(x, z), "({}, {})", x, z);
                }
            }
        }
    }
}
