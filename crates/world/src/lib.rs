//! What exists in a pick-and-place world at one moment, as exact solids: the one list of
//! solids at pickup, at putdown and while the part is held, and the one overlap test that the
//! arm constraint, the gross-motion planner and the plan verifier share.
//!
//! - [`Placement`]: pickup, putdown or holding (the part in the gripper).
//! - [`World`]: the scene's solids at a placement ([`World::new`]); [`Worlds`] builds the three
//!   once per scene. Queries: [`World::shape_hit`], [`World::moving_hit`], [`World::box_hit`],
//!   [`World::gripper_hit`].
//! - [`Solid`]: a closed solid placed in the world: a convex hull (convex parts) or an oriented
//!   closed triangle mesh ([`polyhedron_shape`]), its world box and one point per piece;
//!   [`Solid::overlaps`] is the exact test (surfaces meet, or one contains the other).
//! - [`MovingSolid`]: a solid that moves (the held part, a gripper box, a link shape).
//!
//! Everything is in metres; poses are world ← object. The crate knows scenes (to list the
//! solids) but nothing of robots, rasters or plans.
//!
//! ```
//! use glam::{DAffine3, DVec3};
//! use handey_world::{MovingSolid, Placement, Solid, World};
//! use handey_scene::Polyhedron;
//! use std::path::Path;
//!
//! // A non-convex L prism standing at the origin (an oriented triangle mesh).
//! let l = Polyhedron::prism(
//!     &[[0.0, 0.0], [0.1, 0.0], [0.1, 0.04], [0.04, 0.04], [0.04, 0.1], [0.0, 0.1]],
//!     0.06, Path::new("doc"), "L")?;
//! let world = World::from_solids(
//!     Placement::Pickup,
//!     vec![Solid::from_polyhedron("L", &l, DAffine3::IDENTITY)?],
//! );
//! // A small box deep inside the L's corner: no surface contact, still a collision.
//! let inside = DAffine3::from_translation(DVec3::new(0.02, 0.0, 0.02));
//! assert_eq!(world.box_hit(&inside, DVec3::splat(0.005)), Some("L"));
//! // In the L's notch: free.
//! let notch = DAffine3::from_translation(DVec3::new(0.07, 0.0, 0.07));
//! assert_eq!(world.box_hit(&notch, DVec3::splat(0.005)), None);
//! // The held L as a moving body, far away: free.
//! let held = MovingSolid::from_polyhedron("held", &l)?;
//! let far = handey_world::affine_to_parry(&DAffine3::from_translation(DVec3::X));
//! assert!(world.moving_hit(&held, &far).is_none());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod error;
mod solid;
mod world;

pub use error::WorldError;
pub use solid::{
    Interpenetration, MovingSolid, Solid, TOUCH_TOLERANCE, affine_to_parry, piece_points,
    polyhedron_shape,
};
pub use world::{Placement, World, Worlds};

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use glam::{DAffine3, DQuat, DVec3};
    use handey_scene::Polyhedron;
    use parry3d_f64::shape::SharedShape;
    use std::path::Path;

    /// The L profile (x, z) extruded over y ∈ [−0.03, 0.03]: two boxes, [0, 0.1]×[0, 0.04] and
    /// [0, 0.04]×[0, 0.1].
    fn l_prism() -> Polyhedron {
        Polyhedron::prism(
            &[
                [0.0, 0.0],
                [0.1, 0.0],
                [0.1, 0.04],
                [0.04, 0.04],
                [0.04, 0.1],
                [0.0, 0.1],
            ],
            0.06,
            Path::new("test"),
            "L",
        )
        .unwrap()
    }

    fn l_contains(p: DVec3) -> bool {
        let in_y = p.y.abs() <= 0.03;
        let a = (0.0..=0.1).contains(&p.x) && (0.0..=0.04).contains(&p.z);
        let b = (0.0..=0.04).contains(&p.x) && (0.0..=0.1).contains(&p.z);
        in_y && (a || b)
    }

    #[test]
    fn a_non_convex_solid_contains_exactly_its_points() {
        let s = Solid::from_polyhedron("L", &l_prism(), DAffine3::IDENTITY).unwrap();
        assert!(s.shape().as_trimesh().is_some());
        let mut state = 5u64;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut inside = 0;
        for _ in 0..4000 {
            let p = DVec3::new(rnd() * 0.14 - 0.02, rnd() * 0.1 - 0.05, rnd() * 0.14 - 0.02);
            // Stay off the surface (within 1e-6) where either answer is right.
            let near = [
                p.x,
                p.x - 0.1,
                p.x - 0.04,
                p.z,
                p.z - 0.1,
                p.z - 0.04,
                p.y.abs() - 0.03,
            ]
            .iter()
            .any(|d| d.abs() < 1e-6);
            if near {
                continue;
            }
            let want = l_contains(p);
            inside += usize::from(want);
            assert_eq!(s.contains_point(p), want, "{p:?}");
        }
        assert!(inside > 300);
    }

    #[test]
    fn world_lists_the_part_at_the_ends_only() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/scenes/fig6-sample.ron"
        );
        let scene = handey_scene::Scene::load(path).unwrap();
        let worlds = Worlds::new(&scene).unwrap();
        let names = |p: Placement| -> Vec<String> {
            worlds
                .at(p)
                .solids()
                .iter()
                .map(|s| s.name().to_string())
                .collect()
        };
        let n = scene.obstacles.len();
        assert_eq!(names(Placement::Pickup).len(), n + 1);
        assert_eq!(names(Placement::Pickup).last().unwrap(), &scene.part.name);
        assert_eq!(names(Placement::Putdown).last().unwrap(), &scene.part.name);
        assert_eq!(names(Placement::Holding).len(), n);
        assert!(!names(Placement::Holding).contains(&scene.part.name));
        // The part's pickup and putdown solids are at their poses.
        let at = |p: Placement| *worlds.at(p).solids()[n].pose_world_object();
        assert_eq!(at(Placement::Pickup), scene.part.pickup.to_affine());
        assert_eq!(at(Placement::Putdown), scene.part.putdown.to_affine());
    }

    #[test]
    fn containment_either_way_counts() {
        let big = Polyhedron::cuboid([0.2, 0.2, 0.2], Path::new("t"), "big").unwrap();
        let world = World::from_solids(
            Placement::Holding,
            vec![Solid::from_polyhedron("big", &big, DAffine3::IDENTITY).unwrap()],
        );
        // Inside, crossing, apart, and the solid inside a huge box.
        assert_eq!(
            world.box_hit(&DAffine3::IDENTITY, DVec3::splat(0.01)),
            Some("big")
        );
        assert!(
            world
                .box_hit(
                    &DAffine3::from_translation(DVec3::X * 0.1),
                    DVec3::splat(0.01)
                )
                .is_some()
        );
        assert!(
            world
                .box_hit(
                    &DAffine3::from_translation(DVec3::X * 0.2),
                    DVec3::splat(0.01)
                )
                .is_none()
        );
        assert!(
            world
                .box_hit(&DAffine3::IDENTITY, DVec3::splat(1.0))
                .is_some()
        );
        // A moving L mesh around the fixed box: the box inside the L's corner block.
        let l = l_prism();
        let small = Polyhedron::cuboid([0.01, 0.01, 0.01], Path::new("t"), "small").unwrap();
        let world = World::from_solids(
            Placement::Holding,
            vec![
                Solid::from_polyhedron(
                    "small",
                    &small,
                    DAffine3::from_translation(DVec3::new(0.02, 0.0, 0.02)),
                )
                .unwrap(),
            ],
        );
        let body = MovingSolid::from_polyhedron("L", &l).unwrap();
        assert!(
            world
                .moving_hit(&body, &affine_to_parry(&DAffine3::IDENTITY))
                .is_some()
        );
        let moved = DAffine3::from_translation(DVec3::new(-0.06, 0.0, -0.06));
        assert!(world.moving_hit(&body, &affine_to_parry(&moved)).is_none());
    }

    #[test]
    fn two_shells_are_two_pieces() {
        // Two disjoint cubes in one oriented mesh: one point each.
        let cube = Polyhedron::cuboid([0.1, 0.1, 0.1], Path::new("t"), "c").unwrap();
        let mesh = cube.to_trimesh().unwrap();
        let mut vertices = mesh.vertices().to_vec();
        let mut indices = mesh.indices().to_vec();
        let offset = vertices.len() as u32;
        vertices.extend(mesh.vertices().iter().map(|v| *v + DVec3::X));
        indices.extend(mesh.indices().iter().map(|t| t.map(|i| i + offset)));
        let two = SharedShape::trimesh(vertices, indices).unwrap();
        let points = piece_points(two.as_ref());
        assert_eq!(points.len(), 2);
        // A box around the second shell only is still a collision with the two-shell body.
        let solid = Solid::from_shape("two", two, DAffine3::IDENTITY).unwrap();
        let world = World::from_solids(Placement::Holding, vec![solid]);
        assert!(
            world
                .box_hit(&DAffine3::from_translation(DVec3::X), DVec3::splat(0.3))
                .is_some()
        );
    }

    /// fig1-stability with the low block's pose replaced.
    fn fig1_with_cube_at(translation: &str) -> handey_scene::Scene {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/scenes/fig1-stability.ron"
        );
        let text = std::fs::read_to_string(path).unwrap();
        let cube = "pose: (translation: (0.461, -0.15, -0.394))";
        assert!(text.contains(cube));
        let text = text.replace(cube, &format!("pose: (translation: {translation})"));
        handey_scene::Scene::from_str(&text, Path::new(path)).unwrap()
    }

    /// The part resting on the table and a cube beside it touch nothing's interior;
    /// the cube moved into the block at putdown is reported there (and only there), with the
    /// penetration depth.
    #[test]
    fn a_part_inside_an_obstacle_is_told_from_one_resting_on_the_table() {
        let scene = fig1_with_cube_at("(0.461, -0.15, -0.394)");
        let worlds = Worlds::new(&scene).unwrap();
        for p in Placement::ENDS {
            assert!(worlds.at(p).part_interpenetration().is_none(), "{p}");
        }
        assert!(
            worlds
                .at(Placement::Holding)
                .part_interpenetration()
                .is_none()
        );
        // The cube 1 mm from the block's face (x = 0.48): still apart.
        let apart = Worlds::new(&fig1_with_cube_at("(0.464, -0.15, -0.394)")).unwrap();
        assert!(
            apart
                .at(Placement::Putdown)
                .part_interpenetration()
                .is_none()
        );
        // The cube's face on the block's face exactly: touching.
        let touching = Worlds::new(&fig1_with_cube_at("(0.465, -0.15, -0.394)")).unwrap();
        assert!(
            touching
                .at(Placement::Putdown)
                .part_interpenetration()
                .is_none()
        );
        // 5 mm into the block: reported at putdown, 5 mm deep (the shallowest way out).
        let scene = fig1_with_cube_at("(0.47, -0.15, -0.394)");
        let worlds = Worlds::new(&scene).unwrap();
        assert!(
            worlds
                .at(Placement::Pickup)
                .part_interpenetration()
                .is_none()
        );
        let (obstacle, how) = worlds
            .at(Placement::Putdown)
            .part_interpenetration()
            .unwrap();
        assert_eq!(obstacle.name(), "low_block");
        match how {
            Interpenetration::Depth(d) => assert!((d - 0.005).abs() < 1e-7, "{d}"),
            other => panic!("{other:?}"),
        }
    }

    /// A small obstacle wholly inside the part (surfaces apart) is an interpenetration: with its
    /// depth inside a convex part, a containment inside the non-convex L (a triangle mesh,
    /// whose surface the obstacle does not meet).
    #[test]
    fn an_obstacle_inside_the_part_is_a_containment() {
        // A 3 cm cube does not fit inside the block; a 5 mm one does.
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/scenes/fig1-stability.ron"
        ))
        .unwrap()
        .replace("(0.461, -0.15, -0.394)", "(0.5, -0.15, -0.384)")
        .replace(
            "Box(size: (0.03, 0.03, 0.012))",
            "Box(size: (0.005, 0.005, 0.005))",
        );
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/scenes/fig1-stability.ron"
        );
        let scene = handey_scene::Scene::from_str(&text, Path::new(path)).unwrap();
        let worlds = Worlds::new(&scene).unwrap();
        // Convex solids: parry measures the depth even when one contains the other (the
        // cube's way out of the trapezoid, 16 mm + half its side, along z).
        let (obstacle, how) = worlds
            .at(Placement::Putdown)
            .part_interpenetration()
            .unwrap();
        assert_eq!(obstacle.name(), "low_block");
        match how {
            Interpenetration::Depth(d) => assert!((d - 0.0185).abs() < 1e-7, "{d}"),
            other => panic!("{other:?}"),
        }
        // The L mesh around a small cube in its corner block.
        let l = Solid::from_polyhedron("L", &l_prism(), DAffine3::IDENTITY).unwrap();
        let small = Polyhedron::cuboid([0.01, 0.01, 0.01], Path::new("t"), "small").unwrap();
        let inside = Solid::from_polyhedron(
            "small",
            &small,
            DAffine3::from_translation(DVec3::new(0.02, 0.0, 0.02)),
        )
        .unwrap();
        assert_eq!(
            l.interpenetration(&inside),
            Some(Interpenetration::Containment)
        );
        assert_eq!(
            inside.interpenetration(&l),
            Some(Interpenetration::Containment)
        );
        // In the L's notch (x, z in [0.04, 0.1]): outside it.
        let notch = Solid::from_polyhedron(
            "small",
            &small,
            DAffine3::from_translation(DVec3::new(0.07, 0.0, 0.07)),
        )
        .unwrap();
        assert_eq!(l.interpenetration(&notch), None);
    }

    #[test]
    fn non_finite_poses_are_refused() {
        let cube = Polyhedron::cuboid([0.1, 0.1, 0.1], Path::new("t"), "c").unwrap();
        let bad = DAffine3::from_translation(DVec3::new(f64::NAN, 0.0, 0.0));
        let e = Solid::from_polyhedron("c", &cube, bad).unwrap_err();
        assert!(e.to_string().contains("`c`"), "{e}");
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config::with_cases(256))]
        /// A box against the non-convex L mesh overlaps exactly when it overlaps one of the
        /// L's two convex boxes (parry's convex-convex test, another code path).
        #[test]
        fn mesh_overlap_matches_convex_decomposition(
            x in -0.08f64..0.18, y in -0.08f64..0.08, z in -0.08f64..0.18,
            h in 0.002f64..0.06, angle in 0.0f64..6.3,
        ) {
            let l = Solid::from_polyhedron("L", &l_prism(), DAffine3::IDENTITY).unwrap();
            let pieces = [
                Solid::from_shape("a", SharedShape::cuboid(0.05, 0.03, 0.02),
                    DAffine3::from_translation(DVec3::new(0.05, 0.0, 0.02))).unwrap(),
                Solid::from_shape("b", SharedShape::cuboid(0.02, 0.03, 0.05),
                    DAffine3::from_translation(DVec3::new(0.02, 0.0, 0.05))).unwrap(),
            ];
            let pose = DAffine3::from_rotation_translation(
                DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), angle),
                DVec3::new(x, y, z),
            );
            let one = World::from_solids(Placement::Holding, vec![l]);
            let two = World::from_solids(Placement::Holding, pieces.to_vec());
            let half = DVec3::new(h, 0.7 * h, 0.4 * h);
            proptest::prop_assert_eq!(
                one.box_hit(&pose, half).is_some(),
                two.box_hit(&pose, half).is_some()
            );
        }
    }
}
