//! Obstacles as parry3d-f64 solids, and the broad- plus narrow-phase clearance test of a link.

use glam::{DAffine3, DVec3};
use handey_scene::{Polyhedron, Scene};
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::math::Pose;
use parry3d_f64::query::{ClosestPoints, closest_points, intersection_test};
use parry3d_f64::shape::{Ball, Capsule, ConvexPolyhedron, RoundShape, Shape, SharedShape};

use crate::error::{ArmspaceError, Result};

/// One fixed obstacle of a phase: a solid and its pose in the world.
///
/// A [`TriMesh`](parry3d_f64::shape::TriMesh) shape is taken as the **closed surface of a
/// solid**: besides surface proximity, a link whose interior point lies inside the mesh
/// (ray-parity test) collides. Every other parry shape is used as parry defines it (convex
/// shapes are solid).
#[derive(Clone)]
pub struct Obstacle {
    /// Name, for messages and statistics.
    pub name: String,
    /// The shape, in its own frame.
    pub shape: SharedShape,
    /// world ← obstacle.
    pub pose_world_obstacle: DAffine3,
}

impl std::fmt::Debug for Obstacle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Obstacle")
            .field("name", &self.name)
            .field("pose_world_obstacle", &self.pose_world_obstacle)
            .finish_non_exhaustive()
    }
}

impl Obstacle {
    /// An obstacle from any parry shape.
    pub fn new(name: impl Into<String>, shape: SharedShape, pose_world_obstacle: DAffine3) -> Self {
        Self {
            name: name.into(),
            shape,
            pose_world_obstacle,
        }
    }

    /// An obstacle from a scene polyhedron: its convex hull when it is convex (a solid parry
    /// shape), else its triangle mesh (a solid by the containment rule of [`Obstacle`]).
    ///
    /// # Errors
    /// [`ArmspaceError::InvalidObstacle`] when parry refuses the hull or the mesh.
    pub fn from_polyhedron(
        name: impl Into<String>,
        solid: &Polyhedron,
        pose_world_obstacle: DAffine3,
    ) -> Result<Self> {
        let name = name.into();
        let shape = if solid.is_convex() {
            let hull: Option<ConvexPolyhedron> = solid.to_convex_hull();
            match hull {
                Some(h) => SharedShape::new(h),
                None => mesh_shape(&name, solid)?,
            }
        } else {
            mesh_shape(&name, solid)?
        };
        Ok(Self::new(name, shape, pose_world_obstacle))
    }
}

fn mesh_shape(name: &str, solid: &Polyhedron) -> Result<SharedShape> {
    solid
        .to_trimesh()
        .map(SharedShape::new)
        .map_err(|e| ArmspaceError::InvalidObstacle {
            name: name.to_string(),
            problem: format!("cannot build the triangle mesh ({e}); check the solid"),
        })
}

/// Which phase of the pick-and-place task: where the part stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Phase {
    /// The part at its pickup pose.
    Pickup,
    /// The part at its putdown pose.
    Putdown,
}

/// The obstacles the arm must avoid at one phase: the part at that phase's pose, then every
/// scene object (table included), in scene order.
///
/// # Errors
/// As [`Obstacle::from_polyhedron`].
pub fn phase_obstacles(scene: &Scene, phase: Phase) -> Result<Vec<Obstacle>> {
    let part_pose = match phase {
        Phase::Pickup => &scene.part.pickup,
        Phase::Putdown => &scene.part.putdown,
    };
    let mut out = vec![Obstacle::from_polyhedron(
        scene.part.name.clone(),
        &scene.part.solid,
        part_pose.to_affine(),
    )?];
    for o in &scene.obstacles {
        out.push(Obstacle::from_polyhedron(
            o.name.clone(),
            &o.solid,
            o.pose_world_object.to_affine(),
        )?);
    }
    Ok(out)
}

/// One obstacle prepared for queries in the robot's base frame.
#[derive(Clone)]
struct Prepared {
    shape: SharedShape,
    pose_base_obstacle: Pose,
    aabb: Aabb,
    /// For triangle meshes: the triangles in the base frame, for the containment test.
    triangles: Option<Vec<[DVec3; 3]>>,
    /// For triangle meshes: the convex hull of the vertices (obstacle frame), a quick exact
    /// reject (a shape clear of the hull is clear of the mesh).
    hull: Option<SharedShape>,
}

/// The obstacles of one phase in the robot's base frame, with their bounding boxes.
#[derive(Clone)]
pub(crate) struct ObstacleSet {
    items: Vec<Prepared>,
    /// Narrow-phase queries run (statistics).
    pub(crate) narrow_tests: u64,
}

impl ObstacleSet {
    pub(crate) fn new(pose_world_base: &DAffine3, obstacles: &[Obstacle]) -> Result<Self> {
        let pose_base_world = pose_world_base.inverse();
        let mut items = Vec::with_capacity(obstacles.len());
        for o in obstacles {
            let pose = pose_base_world * o.pose_world_obstacle;
            if !pose.is_finite() {
                return Err(ArmspaceError::NonFinite {
                    what: "obstacle pose (base ← obstacle)",
                    value: format!("{} {pose:?}", o.name),
                });
            }
            let pose_base_obstacle = handey_kinematics::affine_to_parry(&pose);
            let aabb = o.shape.compute_aabb(&pose_base_obstacle);
            let triangles = o.shape.as_trimesh().map(|mesh| {
                mesh.triangles()
                    .map(|t| {
                        [
                            pose_base_obstacle * t.a,
                            pose_base_obstacle * t.b,
                            pose_base_obstacle * t.c,
                        ]
                    })
                    .collect()
            });
            let hull = o.shape.as_trimesh().and_then(|mesh| {
                ConvexPolyhedron::from_convex_hull(mesh.vertices()).map(SharedShape::new)
            });
            items.push(Prepared {
                shape: o.shape.clone(),
                pose_base_obstacle,
                aabb,
                triangles,
                hull,
            });
        }
        Ok(Self {
            items,
            narrow_tests: 0,
        })
    }

    /// True when `shape` at `pose_base_shape` comes within `margin` of some obstacle (or lies
    /// inside a mesh obstacle). Unsupported shape pairs count as collisions (conservative).
    pub(crate) fn hits(&mut self, shape: &dyn Shape, pose_base_shape: &Pose, margin: f64) -> bool {
        // Broad phase: the box around the rotated local box (cheaper than the exact box of a
        // rotated cylinder, slightly looser).
        let aabb = shape
            .compute_local_aabb()
            .transform_by(pose_base_shape)
            .loosened(margin);
        let mut dilated: Option<Dilated> = None;
        let mut prepared = false;
        for item in &self.items {
            if !aabb.intersects(&item.aabb) {
                continue;
            }
            if !prepared {
                dilated = Dilated::of(shape, margin);
                prepared = true;
            }
            self.narrow_tests += 1;
            let test = |obstacle: &dyn Shape| match &dilated {
                // The shape grown by the margin meets the obstacle iff their distance <= margin.
                Some(d) => intersection_test(
                    pose_base_shape,
                    d.as_shape(),
                    &item.pose_base_obstacle,
                    obstacle,
                )
                .map(|r| r.intersecting),
                None => closest_points(
                    pose_base_shape,
                    shape,
                    &item.pose_base_obstacle,
                    obstacle,
                    margin,
                )
                .map(|r| !matches!(r, ClosestPoints::Disjoint)),
            };
            if let Some(hull) = &item.hull
                && test(hull.as_ref()) == Ok(false)
            {
                // Clear of the convex hull: clear of the mesh and not inside it.
                continue;
            }
            let touches = test(item.shape.as_ref());
            // Unsupported pairs count as collisions (conservative).
            if touches.unwrap_or(true) {
                return true;
            }
            if let Some(tris) = &item.triangles
                && point_in_triangles(pose_base_shape.translation, tris)
            {
                return true;
            }
        }
        false
    }
}

/// A link shape grown by a margin (its Minkowski sum with a ball), for the primitive shapes of
/// URDF links.
enum Dilated {
    Ball(Ball),
    Capsule(Capsule),
    Cuboid(RoundShape<parry3d_f64::shape::Cuboid>),
    Cylinder(RoundShape<parry3d_f64::shape::Cylinder>),
    /// A cuboid with no margin.
    PlainCuboid(parry3d_f64::shape::Cuboid),
}

impl Dilated {
    /// `None` when the shape type has no grown form here (the caller measures distances).
    fn of(shape: &dyn Shape, margin: f64) -> Option<Dilated> {
        if let Some(b) = shape.as_ball() {
            return Some(Dilated::Ball(Ball::new(b.radius + margin)));
        }
        if let Some(c) = shape.as_capsule() {
            return Some(Dilated::Capsule(Capsule::new(
                c.segment.a,
                c.segment.b,
                c.radius + margin,
            )));
        }
        if let Some(c) = shape.as_cuboid() {
            if margin <= 0.0 {
                return Some(Dilated::PlainCuboid(*c));
            }
            return Some(Dilated::Cuboid(RoundShape {
                inner_shape: *c,
                border_radius: margin,
            }));
        }
        if let Some(c) = shape.as_cylinder() {
            return Some(Dilated::Cylinder(RoundShape {
                inner_shape: *c,
                border_radius: margin.max(0.0),
            }));
        }
        None
    }

    fn as_shape(&self) -> &dyn Shape {
        match self {
            Dilated::Ball(s) => s,
            Dilated::Capsule(s) => s,
            Dilated::Cuboid(s) => s,
            Dilated::Cylinder(s) => s,
            Dilated::PlainCuboid(s) => s,
        }
    }
}

/// Even-odd ray-parity test of a point against a closed triangle surface: a ray in a fixed,
/// generic direction is intersected with every triangle (Möller–Trumbore). True when the point
/// lies inside the solid the triangles bound; a point on the surface may go either way, so
/// callers pair it with a surface-contact test. Shared by the planner's and the gross-motion
/// planner's exact collision checks.
pub fn point_in_triangles(p: DVec3, triangles: &[[DVec3; 3]]) -> bool {
    // A generic direction, unlikely to graze edges of axis-aligned or simple meshes.
    let dir = DVec3::new(0.577_215_664_9, 0.331_127_093_5, 0.752_000_011_7).normalize();
    let mut crossings = 0u32;
    for [a, b, c] in triangles {
        // Möller–Trumbore.
        let e1 = *b - *a;
        let e2 = *c - *a;
        let pv = dir.cross(e2);
        let det = e1.dot(pv);
        if det.abs() < 1e-15 {
            continue;
        }
        let inv = 1.0 / det;
        let tv = p - *a;
        let u = tv.dot(pv) * inv;
        if !(0.0..=1.0).contains(&u) {
            continue;
        }
        let qv = tv.cross(e1);
        let v = dir.dot(qv) * inv;
        if v < 0.0 || u + v > 1.0 {
            continue;
        }
        if e2.dot(qv) * inv > 0.0 {
            crossings += 1;
        }
    }
    crossings % 2 == 1
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn point_in_cuboid_mesh() {
        let cube = Polyhedron::cuboid([0.2, 0.4, 0.6], Path::new("t"), "cube").unwrap();
        let mesh = cube.to_trimesh().unwrap();
        let tris: Vec<[DVec3; 3]> = mesh.triangles().map(|t| [t.a, t.b, t.c]).collect();
        assert!(point_in_triangles(DVec3::ZERO, &tris));
        assert!(point_in_triangles(DVec3::new(0.09, 0.19, -0.29), &tris));
        assert!(!point_in_triangles(DVec3::new(0.11, 0.0, 0.0), &tris));
        assert!(!point_in_triangles(DVec3::new(0.0, 0.0, 0.31), &tris));
    }

    #[test]
    fn mesh_obstacle_contains_small_link() {
        let big = Polyhedron::cuboid([1.0, 1.0, 1.0], Path::new("t"), "big").unwrap();
        let mesh = SharedShape::new(big.to_trimesh().unwrap());
        let obstacles = [Obstacle::new("big", mesh, DAffine3::IDENTITY)];
        let mut set = ObstacleSet::new(&DAffine3::IDENTITY, &obstacles).unwrap();
        let ball = SharedShape::ball(0.05);
        // Deep inside the solid: far from the surface, still a collision.
        assert!(set.hits(ball.as_ref(), &Pose::translation(0.0, 0.0, 0.0), 0.0));
        // Outside, 0.1 m from the surface: free at margin 0.01, hit at margin 0.2.
        let out = Pose::translation(0.65, 0.0, 0.0);
        assert!(!set.hits(ball.as_ref(), &out, 0.01));
        assert!(set.hits(ball.as_ref(), &out, 0.2));
    }

    #[test]
    fn convex_obstacle_margin() {
        let block = Polyhedron::cuboid([0.2, 0.2, 0.2], Path::new("t"), "b").unwrap();
        let o =
            Obstacle::from_polyhedron("b", &block, DAffine3::from_translation(DVec3::X)).unwrap();
        assert!(o.shape.as_trimesh().is_none());
        let mut set = ObstacleSet::new(&DAffine3::IDENTITY, &[o]).unwrap();
        let ball = SharedShape::ball(0.1);
        // Ball at x = 0.7: its surface at 0.8, the block's face at 0.9.
        let p = Pose::translation(0.7, 0.0, 0.0);
        assert!(!set.hits(ball.as_ref(), &p, 0.099));
        assert!(set.hits(ball.as_ref(), &p, 0.101));
    }
}
