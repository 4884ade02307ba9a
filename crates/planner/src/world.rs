//! The exact collision model of one phase: the scene's solids as parry3d-f64 meshes, tested
//! against gripper boxes and robot link shapes (surfaces and containment, so solid ∩ solid).

use glam::{DAffine3, DVec3};
use handey_armspace::point_in_triangles;
use handey_scene::{Scene, affine_to_parry};
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::query::intersection_test;
use parry3d_f64::shape::{Cuboid, Shape, SharedShape};

use crate::error::PlannerError;

/// Which end of the pick-and-place the obstacles describe.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    /// The part at its pickup pose.
    Pickup,
    /// The part at its putdown pose.
    Putdown,
}

impl Phase {
    /// Both phases, pickup first.
    pub const BOTH: [Phase; 2] = [Phase::Pickup, Phase::Putdown];

    /// `"pickup"` or `"putdown"`.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Pickup => "pickup",
            Phase::Putdown => "putdown",
        }
    }
}

/// One closed solid of the world: its mesh, pose and world bounding box.
#[derive(Clone)]
pub struct Solid {
    /// The object's name in the scene.
    pub name: String,
    /// The convex hull of a convex solid (GJK, fast), else its closed triangle mesh.
    shape: SharedShape,
    pose: parry3d_f64::math::Pose,
    /// World-frame vertices (for containment tests).
    vertices_world: Vec<DVec3>,
    /// World-frame triangles (for the ray-parity inside test).
    triangles_world: Vec<[DVec3; 3]>,
    aabb: Aabb,
}

impl std::fmt::Debug for Solid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Solid")
            .field("name", &self.name)
            .finish_non_exhaustive()
    }
}

impl Solid {
    fn new(
        name: &str,
        poly: &handey_scene::Polyhedron,
        pose_world_object: &DAffine3,
    ) -> Result<Solid, PlannerError> {
        let shape = solid_shape(name, poly)?;
        let vertices_world = poly.vertices_world(pose_world_object);
        let triangles_world = corner_triangles(poly, &vertices_world);
        let (lo, hi) = vertices_world.iter().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), v| (lo.min(*v), hi.max(*v)),
        );
        Ok(Solid {
            name: name.to_string(),
            shape,
            pose: affine_to_parry(pose_world_object),
            vertices_world,
            triangles_world,
            aabb: Aabb::new(lo, hi),
        })
    }

    /// True when the world point lies strictly inside the closed solid (ray parity along a
    /// fixed generic direction; points on the surface may go either way, which the surface
    /// intersection test covers).
    pub fn contains_point(&self, p: DVec3) -> bool {
        if !self.aabb.contains_local_point(p) {
            return false;
        }
        point_in_triangles(p, &self.triangles_world)
    }

    /// True when `shape` at world pose `pose` (world box `aabb`) overlaps the solid (touching
    /// counts): surface contact, or one inside the other. Without surface contact a point of
    /// either solid decides containment: `interior`, a point of the moving shape (world), tested
    /// inside this solid, and this solid's first vertex tested with `contains` (inside the
    /// moving shape?).
    fn overlaps(
        &self,
        shape: &dyn Shape,
        pose: &parry3d_f64::math::Pose,
        aabb: &Aabb,
        interior: DVec3,
        contains: impl Fn(DVec3) -> bool,
    ) -> bool {
        if !self.aabb.intersects(aabb) {
            return false;
        }
        if intersection_test(pose, shape, &self.pose, self.shape.as_ref())
            .map_or(true, |r| r.intersecting)
        {
            return true;
        }
        self.contains_point(interior) || self.vertices_world.first().is_some_and(|v| contains(*v))
    }
}

/// The triangles of `poly` with their corners taken from `vertices` (the solid's vertices in
/// some frame, in the solid's order).
fn corner_triangles(poly: &handey_scene::Polyhedron, vertices: &[DVec3]) -> Vec<[DVec3; 3]> {
    poly.triangles()
        .iter()
        .filter_map(|t| {
            let [a, b, c] = t.map(|i| vertices.get(i).copied());
            Some([a?, b?, c?])
        })
        .collect()
}

/// The collision shape of a closed solid: its convex hull when convex (GJK, fast), else its
/// closed triangle mesh.
fn solid_shape(name: &str, poly: &handey_scene::Polyhedron) -> Result<SharedShape, PlannerError> {
    let hull = if poly.is_convex() {
        poly.to_convex_hull()
    } else {
        None
    };
    match hull {
        Some(h) => Ok(SharedShape::new(h)),
        None => Ok(SharedShape::new(poly.to_trimesh().map_err(|e| {
            PlannerError::Scene {
                object: name.to_string(),
                message: e.to_string(),
            }
        })?)),
    }
}

/// A closed solid that moves (the held part): its collision mesh and triangles in its own
/// frame, for [`World::moving_hit`].
#[derive(Clone)]
pub struct MovingSolid {
    shape: SharedShape,
    vertices: Vec<DVec3>,
    triangles: Vec<[DVec3; 3]>,
}

impl std::fmt::Debug for MovingSolid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MovingSolid")
            .field("vertices", &self.vertices.len())
            .finish_non_exhaustive()
    }
}

impl MovingSolid {
    /// From a validated polyhedron (object frame).
    ///
    /// # Errors
    /// The collision mesh cannot be built.
    pub fn new(name: &str, poly: &handey_scene::Polyhedron) -> Result<MovingSolid, PlannerError> {
        let vertices = poly.vertices().to_vec();
        let triangles = corner_triangles(poly, &vertices);
        Ok(MovingSolid {
            shape: solid_shape(name, poly)?,
            vertices,
            triangles,
        })
    }

    /// The collision shape (object frame): convex hull or closed triangle mesh.
    pub fn shape(&self) -> &dyn Shape {
        self.shape.as_ref()
    }
}

/// The solids of one phase: every scene object (table included) and the part at that phase;
/// or, for the transit ([`World::without_part`]), the scene objects alone.
#[derive(Debug, Clone)]
pub struct World {
    /// The phase these solids describe (`None`: the part is held, not among the solids).
    pub phase: Option<Phase>,
    solids: Vec<Solid>,
}

impl World {
    /// The world of `scene` at `phase`.
    ///
    /// # Errors
    /// [`PlannerError::Scene`] if a solid cannot be turned into a mesh.
    pub fn new(scene: &Scene, phase: Phase) -> Result<World, PlannerError> {
        let mut solids = Vec::with_capacity(scene.obstacles.len() + 1);
        for o in &scene.obstacles {
            solids.push(Solid::new(
                &o.name,
                &o.solid,
                &o.pose_world_object.to_affine(),
            )?);
        }
        let pose = match phase {
            Phase::Pickup => scene.part.pickup.to_affine(),
            Phase::Putdown => scene.part.putdown.to_affine(),
        };
        solids.push(Solid::new(&scene.part.name, &scene.part.solid, &pose)?);
        Ok(World {
            phase: Some(phase),
            solids,
        })
    }

    /// The scene objects without the part (the solids of the transit, while the part is held).
    ///
    /// # Errors
    /// An object whose collision mesh cannot be built.
    pub fn without_part(scene: &Scene) -> Result<World, PlannerError> {
        let solids = scene
            .obstacles
            .iter()
            .map(|o| Solid::new(&o.name, &o.solid, &o.pose_world_object.to_affine()))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(World {
            phase: None,
            solids,
        })
    }

    /// The first solid the moving solid `m` at world ← object `pose` meets (surface contact or
    /// containment either way).
    pub fn moving_hit(&self, m: &MovingSolid, pose_world_object: &DAffine3) -> Option<&str> {
        let pose = affine_to_parry(pose_world_object);
        let aabb = m.shape.compute_aabb(&pose).loosened(1e-9);
        // A vertex of a closed solid is a point of it; the moving mesh's inside test is ray
        // parity in its own frame.
        let vertex = m
            .vertices
            .first()
            .map_or(pose.translation, |v| pose_world_object.transform_point3(*v));
        let object_world = pose_world_object.inverse();
        let contains =
            |p: DVec3| point_in_triangles(object_world.transform_point3(p), &m.triangles);
        self.solids
            .iter()
            .find(|s| s.overlaps(m.shape.as_ref(), &pose, &aabb, vertex, contains))
            .map(|s| s.name.as_str())
    }

    /// The solids, in scene order (the part last, when present).
    pub fn solids(&self) -> &[Solid] {
        &self.solids
    }

    /// The name of the first solid that a box (half extents, world ← box) overlaps.
    pub fn box_hit(&self, pose_world_box: &DAffine3, half_extents: DVec3) -> Option<&str> {
        let cuboid = Cuboid::new(half_extents);
        self.shape_hit(&cuboid, &affine_to_parry(pose_world_box))
    }

    /// The first of the gripper's `parts` (boxes with the fingers `opening` apart, gripper at
    /// world pose `pose_world_gripper`) that overlaps a solid: (part, solid name).
    pub fn gripper_hit(
        &self,
        gripper: &handey_scene::Gripper,
        parts: &[handey_scene::GripperPart],
        pose_world_gripper: &DAffine3,
        opening: f64,
    ) -> Option<(handey_scene::GripperPart, &str)> {
        parts.iter().find_map(|&part| {
            let b = gripper.part_box(part, opening);
            let pose_box = *pose_world_gripper * DAffine3::from_translation(b.centre);
            self.box_hit(&pose_box, b.half_extents)
                .map(|hit| (part, hit))
        })
    }

    /// The first moving robot link (URDF links 1–6: the paper's links 1-3 are links 1–4, up
    /// to the wrist centre; the wrist links 5–6 too) at the world link poses `links` (from
    /// `Robot::link_poses_world`) that overlaps a solid: (link name, solid name).
    pub fn link_hit<'r>(
        &self,
        robot: &'r handey_kinematics::Robot,
        links: &[DAffine3; 7],
    ) -> Option<(&'r str, &str)> {
        let names = robot.chain().link_names();
        let shapes = robot.link_collision_shapes();
        for (k, (pose_link, link_shapes)) in links.iter().zip(shapes.iter()).enumerate().skip(1) {
            for ls in link_shapes {
                let p = ls.parry_pose_world_shape(pose_link);
                if let Some(hit) = self.shape_hit(ls.shape.as_ref(), &p) {
                    return Some((names.get(k).map_or("?", String::as_str), hit));
                }
            }
        }
        None
    }

    /// The name of the first solid that `shape` at world pose `pose` overlaps.
    pub fn shape_hit(&self, shape: &dyn Shape, pose: &parry3d_f64::math::Pose) -> Option<&str> {
        let aabb = shape.compute_aabb(pose).loosened(1e-9);
        self.solids
            .iter()
            // Gripper boxes and link shapes are primitives centred on their frame: its origin is
            // interior, and parry's own inside test is exact for them.
            .find(|s| {
                s.overlaps(shape, pose, &aabb, pose.translation, |p| {
                    shape.contains_point(pose, p)
                })
            })
            .map(|s| s.name.as_str())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn ray_parity_inside_and_outside_a_cube() {
        let poly =
            handey_scene::Polyhedron::cuboid([0.1, 0.1, 0.1], std::path::Path::new("t"), "cube")
                .unwrap();
        let s = Solid::new(
            "cube",
            &poly,
            &DAffine3::from_translation(DVec3::new(1.0, 0.0, 0.0)),
        )
        .unwrap();
        assert!(s.contains_point(DVec3::new(1.0, 0.0, 0.0)));
        assert!(s.contains_point(DVec3::new(1.04, -0.04, 0.03)));
        assert!(!s.contains_point(DVec3::new(1.06, 0.0, 0.0)));
        assert!(!s.contains_point(DVec3::ZERO));
    }

    #[test]
    fn boxes_inside_touching_and_apart() {
        let poly =
            handey_scene::Polyhedron::cuboid([0.2, 0.2, 0.2], std::path::Path::new("t"), "big")
                .unwrap();
        let world = World {
            phase: Some(Phase::Pickup),
            solids: vec![Solid::new("big", &poly, &DAffine3::IDENTITY).unwrap()],
        };
        let small = DVec3::splat(0.01);
        // Fully inside: no surface contact, still a collision.
        assert_eq!(world.box_hit(&DAffine3::IDENTITY, small), Some("big"));
        // Crossing the surface.
        assert!(
            world
                .box_hit(
                    &DAffine3::from_translation(DVec3::new(0.1, 0.0, 0.0)),
                    small
                )
                .is_some()
        );
        // Apart.
        assert!(
            world
                .box_hit(
                    &DAffine3::from_translation(DVec3::new(0.2, 0.0, 0.0)),
                    small
                )
                .is_none()
        );
        // The solid inside a huge box.
        assert!(
            world
                .box_hit(&DAffine3::IDENTITY, DVec3::splat(1.0))
                .is_some()
        );
    }
}
