//! The joint-space collision model: robot links, an attached gripper and a held part, tested
//! exactly against fixed obstacles; motion checks at a stated resolution.

use glam::{DAffine3, DVec3};
use handey_kinematics::Robot;
use handey_scene::{Gripper, GripperPart, Polyhedron};
use handey_world::{MovingSolid, Solid, World, affine_to_parry};
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::math::Pose;
use parry3d_f64::query::intersection_test;
use parry3d_f64::shape::Shape;

use crate::error::{Endpoint, GrossError, Result};

mod clearance;
pub use clearance::{CLEARANCE_FLOOR_M, CLEARANCE_MARGIN_M, MAX_PROBES};

/// A moving body of the model, for messages.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Body {
    /// A robot link (1..=6, numbered as in `Robot::link_poses`), with its URDF name.
    Link {
        /// Link index, 1..=6.
        index: usize,
        /// The URDF link name.
        name: String,
    },
    /// One of the gripper's four boxes.
    Gripper(GripperPart),
    /// The held part, with its name.
    HeldPart(String),
}

impl std::fmt::Display for Body {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Body::Link { index, name } => write!(f, "robot link {index} (`{name}`)"),
            Body::Gripper(part) => write!(f, "gripper {}", part.name()),
            Body::HeldPart(name) => write!(f, "held part `{name}`"),
        }
    }
}

/// A contact found by the model: which moving body touches which obstacle.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Contact {
    /// The moving body.
    pub body: Body,
    /// The obstacle's name; for a self-contact of the gripper or the held part with the arm,
    /// `robot link K (`NAME`)`.
    pub obstacle: String,
}

/// The gripper and the held part are also checked against the arm's own links 1..=this (the
/// upper arm, forearm and their joints; the wrist links 5 and 6, next to the flange, are not).
pub const SELF_CHECK_LINKS: usize = 4;

/// The resolution at which a straight joint-space motion is checked.
///
/// A motion from `qa` to `qb` is split into `n` equal joint-space steps, `n` the smallest
/// integer such that both bounds hold for every step, and the `n` configurations after `qa`
/// are checked exactly:
/// - `max_joint_step`: no joint moves more than this (radians) in one step;
/// - `max_point_step`: no point of any moving body (links 1–6, gripper, held part) moves more
///   than this (metres) in one step. The bound used is `Σᵢ |Δqᵢ| · Rᵢ`, `Rᵢ` an upper bound of
///   the distance from joint `i`'s axis to any point moved by it ([`CollisionModel::sweep_radii`]),
///   which bounds the length of every point's path, so it is rigorous.
///
/// Obstacles thinner than `max_point_step` can therefore be missed between two checks; the
/// default is 0.01 rad and 5 mm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Resolution {
    /// Largest joint step between checks, radians.
    pub max_joint_step: f64,
    /// Largest displacement of any point of a moving body between checks, metres.
    pub max_point_step: f64,
}

impl Default for Resolution {
    fn default() -> Self {
        Self {
            max_joint_step: 0.01,
            max_point_step: 0.005,
        }
    }
}

impl Resolution {
    pub(crate) fn validate(&self) -> Result<()> {
        for (field, value) in [
            ("max_joint_step", self.max_joint_step),
            ("max_point_step", self.max_point_step),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(GrossError::InvalidSettings {
                    field,
                    value,
                    problem: "must be a finite positive step",
                });
            }
        }
        Ok(())
    }
}

/// A body rigidly attached to the flange (gripper box or held part).
#[derive(Clone)]
struct Attached {
    body: Body,
    solid: MovingSolid,
    /// Flange ← body.
    pose_flange_body: DAffine3,
}

/// The collision model of a 6-DOF arm among fixed obstacles, in joint space.
///
/// Moving bodies: the collision shapes of links 1–6 (the base, link 0, is fixed and not
/// checked), optionally the gripper's four boxes ([`CollisionModel::with_gripper`]) and a held
/// part ([`CollisionModel::with_held_part`]). Every moving body is tested exactly against
/// every obstacle with parry3d-f64 (`intersection_test`: touching counts as collision), after
/// an axis-aligned box broad phase. Triangle-mesh solids (non-convex polyhedra) are closed
/// solids: a body lying inside a mesh obstacle, or an obstacle inside a mesh body, collides
/// (even-odd ray parity of one interior point). Shape pairs parry cannot test count as
/// collisions (conservative). The gripper and the held part are also checked against the arm's
/// links 1..=[`SELF_CHECK_LINKS`]; collisions among the arm's own links are not checked.
#[derive(Clone)]
pub struct CollisionModel {
    robot: Robot,
    pose_world_base: DAffine3,
    /// Link 6 ← flange.
    pose_link6_flange: DAffine3,
    obstacles: Vec<Solid>,
    attached: Vec<Attached>,
    /// Per joint: an upper bound of the distance from its axis to any point it moves.
    sweep_radii: [f64; 6],
    /// Per link, per collision shape: a sphere containing the shape (centre in the link
    /// frame, radius): the broad phase against the obstacles' boxes.
    link_spheres: Vec<Vec<(DVec3, f64)>>,
    /// Every moving body prepared for [`CollisionModel::motion_certified`].
    movers: Vec<clearance::Mover>,
    /// Per obstacle: its convex hull when it is not convex (object frame).
    obstacle_hulls: Vec<Option<parry3d_f64::shape::SharedShape>>,
    /// The box around every obstacle's box (`None` without obstacles).
    obstacles_box: Option<Aabb>,
}

impl std::fmt::Debug for CollisionModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CollisionModel")
            .field("robot", &self.robot.name())
            .field("pose_world_base", &self.pose_world_base)
            .field(
                "obstacles",
                &self.obstacles.iter().map(Solid::name).collect::<Vec<_>>(),
            )
            .field(
                "attached",
                &self.attached.iter().map(|a| &a.body).collect::<Vec<_>>(),
            )
            .field("sweep_radii", &self.sweep_radii)
            .finish_non_exhaustive()
    }
}

impl CollisionModel {
    /// The bare arm (links 1–6) with its base at `pose_world_base` among the solids of
    /// `world` (world poses). For the empty-gripper motions of a pick-and-place task pass the
    /// pickup or putdown world (the part is an obstacle); while the part is held, the holding
    /// world ([`handey_world::Placement::Holding`]).
    ///
    /// # Errors
    /// [`GrossError::InvalidSolid`] when the base pose is not finite.
    pub fn new(robot: &Robot, pose_world_base: DAffine3, world: &World) -> Result<Self> {
        if !pose_world_base.is_finite() {
            return Err(GrossError::InvalidSolid {
                what: "robot base".into(),
                problem: format!("pose world ← base is not finite ({pose_world_base:?})"),
            });
        }
        let placed = world.solids().to_vec();
        let mut model = Self {
            robot: robot.clone(),
            pose_world_base,
            pose_link6_flange: robot.chain().pose_link6_flange(),
            obstacles: placed,
            attached: Vec::new(),
            sweep_radii: [0.0; 6],
            link_spheres: robot
                .link_collision_shapes()
                .iter()
                .map(|shapes| {
                    shapes
                        .iter()
                        .map(|s| {
                            let sphere = s.shape.compute_local_bounding_sphere();
                            (s.parry_pose_link_shape() * sphere.center(), sphere.radius())
                        })
                        .collect()
                })
                .collect(),
            movers: Vec::new(),
            obstacle_hulls: Vec::new(),
            obstacles_box: world
                .solids()
                .iter()
                .map(|o| *o.aabb())
                .reduce(|u, b| u.merged(&b)),
        };
        model.obstacle_hulls = model
            .obstacles
            .iter()
            .map(|o| clearance::hull_of(o.shape().as_ref()))
            .collect();
        model.sweep_radii = model.compute_sweep_radii();
        model.movers = model.compute_movers();
        Ok(model)
    }

    /// Attaches the gripper's four boxes (fingers with their inner faces `opening` apart, body,
    /// flange) at the robot's flange: world ← box = world ← flange · flange ← gripper ·
    /// gripper ← box, flange ← gripper = [`Gripper::pose_flange_gripper`]. Replaces a gripper
    /// attached before (e.g. to change the opening).
    ///
    /// # Errors
    /// [`GrossError::InvalidSettings`] when `opening` is negative or not finite.
    pub fn with_gripper(mut self, gripper: &Gripper, opening: f64) -> Result<Self> {
        if !(opening.is_finite() && opening >= 0.0) {
            return Err(GrossError::InvalidSettings {
                field: "gripper opening",
                value: opening,
                problem: "must be a finite opening >= 0 m",
            });
        }
        let pose_flange_gripper = gripper.pose_flange_gripper();
        self.attached
            .retain(|a| !matches!(a.body, Body::Gripper(_)));
        for part in [
            GripperPart::FingerPos,
            GripperPart::FingerNeg,
            GripperPart::Body,
            GripperPart::Flange,
        ] {
            let b = gripper.part_box(part, opening);
            self.attached.push(Attached {
                body: Body::Gripper(part),
                solid: MovingSolid::cuboid(part.name(), b.half_extents),
                pose_flange_body: pose_flange_gripper * DAffine3::from_translation(b.centre),
            });
        }
        self.sweep_radii = self.compute_sweep_radii();
        self.movers = self.compute_movers();
        Ok(self)
    }

    /// Attaches a held part rigidly to the gripper: `pose_gripper_part` is gripper ← part,
    /// `pose_flange_gripper` flange ← gripper (normally [`Gripper::pose_flange_gripper`]). The
    /// part must not be among the obstacles. Replaces a part held before.
    ///
    /// # Errors
    /// [`GrossError::InvalidSolid`] when the poses are not finite or parry refuses the solid.
    pub fn with_held_part(
        mut self,
        name: &str,
        solid: &Polyhedron,
        pose_flange_gripper: DAffine3,
        pose_gripper_part: DAffine3,
    ) -> Result<Self> {
        let what = format!("held part `{name}`");
        let pose_flange_part = pose_flange_gripper * pose_gripper_part;
        if !pose_flange_part.is_finite() {
            return Err(GrossError::InvalidSolid {
                what,
                problem: format!("pose flange ← part is not finite ({pose_flange_part:?})"),
            });
        }
        self.attached
            .retain(|a| !matches!(a.body, Body::HeldPart(_)));
        self.attached.push(Attached {
            body: Body::HeldPart(name.to_string()),
            solid: MovingSolid::from_polyhedron(name, solid).map_err(|e| {
                GrossError::InvalidSolid {
                    what: what.clone(),
                    problem: e.to_string(),
                }
            })?,
            pose_flange_body: pose_flange_part,
        });
        self.sweep_radii = self.compute_sweep_radii();
        self.movers = self.compute_movers();
        Ok(self)
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// World ← robot base.
    pub fn pose_world_base(&self) -> DAffine3 {
        self.pose_world_base
    }

    /// The obstacles' names, in the order given.
    pub fn obstacle_names(&self) -> Vec<&str> {
        self.obstacles.iter().map(Solid::name).collect()
    }

    /// Per joint `i` (0-based): an upper bound `Rᵢ` of the distance from the joint's axis to
    /// any point of the bodies it moves (links after it, gripper, held part), metres. Computed
    /// from the fixed distances between consecutive joint frames and each body's bounding
    /// sphere about its link frame, so valid at every configuration.
    pub fn sweep_radii(&self) -> [f64; 6] {
        self.sweep_radii
    }

    fn compute_sweep_radii(&self) -> [f64; 6] {
        // Frame k (1..=6) has its origin on joint k-1's axis (0-based joints); the distance
        // between consecutive frame origins does not depend on q.
        let poses = self.robot.link_poses(&[0.0; 6]);
        let shapes = self.robot.link_collision_shapes();
        let mut rho = [0.0f64; 7];
        for (k, slot) in rho.iter_mut().enumerate().skip(1) {
            for s in shapes.get(k).map(Vec::as_slice).unwrap_or(&[]) {
                *slot = slot.max(bounding_radius(
                    s.shape.as_ref(),
                    &s.parry_pose_link_shape(),
                ));
            }
        }
        for a in &self.attached {
            let pose_link6_body = affine_to_parry(&(self.pose_link6_flange * a.pose_flange_body));
            rho[6] = rho[6].max(bounding_radius(a.solid.shape().as_ref(), &pose_link6_body));
        }
        let mut d = [0.0f64; 7];
        for k in 1..6 {
            d[k] = poses[k + 1].translation.distance(poses[k].translation);
        }
        let mut radii = [0.0f64; 6];
        for (i, r) in radii.iter_mut().enumerate() {
            // Joint i moves frames i+1..=6.
            let mut along = 0.0;
            for j in (i + 1)..=6 {
                *r = r.max(along + rho[j]);
                along += d[j];
            }
        }
        radii
    }

    /// The number of equal steps a straight motion from `qa` to `qb` is split into at
    /// `resolution` (at least 1).
    pub fn steps(&self, qa: &[f64; 6], qb: &[f64; 6], resolution: &Resolution) -> usize {
        let mut max_dq = 0.0f64;
        let mut sweep = 0.0;
        for i in 0..6 {
            let dq = (qb[i] - qa[i]).abs();
            max_dq = max_dq.max(dq);
            sweep += dq * self.sweep_radii[i];
        }
        let n = (max_dq / resolution.max_joint_step)
            .ceil()
            .max((sweep / resolution.max_point_step).ceil())
            .max(1.0);
        // Finite inputs give a finite count; the cast saturates otherwise.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let n = n as usize;
        n.max(1)
    }

    /// The first contact at configuration `q` (moving bodies in order: links 1–6, gripper
    /// boxes, held part; obstacles in the order given), or `None` when `q` is collision-free.
    pub fn collision(&self, q: &[f64; 6]) -> Option<Contact> {
        let poses = self.robot.link_poses_world(&self.pose_world_base, q);
        let shapes = self.robot.link_collision_shapes();
        for (k, link_shapes) in shapes.iter().enumerate().skip(1) {
            let Some(pose_world_link) = poses.get(k) else {
                continue;
            };
            for (i, s) in link_shapes.iter().enumerate() {
                // Broad phase: the shape's bounding sphere against the obstacles' boxes.
                if let Some(&(centre, radius)) = self.link_spheres.get(k).and_then(|l| l.get(i)) {
                    let c = pose_world_link.transform_point3(centre);
                    if !self
                        .obstacles
                        .iter()
                        .any(|o| sphere_meets_box(c, radius, o.aabb()))
                    {
                        continue;
                    }
                }
                let pose = s.parry_pose_world_shape(pose_world_link);
                // Link shapes are centred primitives or convex hulls: the origin of a
                // primitive is interior; a hull's first point is a point of it.
                if let Some(o) = self.hit(s.shape.as_ref(), &pose, &[link_point(s, &pose)]) {
                    return Some(Contact {
                        body: Body::Link {
                            index: k,
                            name: self.link_name(k),
                        },
                        obstacle: o.to_string(),
                    });
                }
            }
        }
        if !self.attached.is_empty() {
            let pose_world_flange = poses[6] * self.pose_link6_flange;
            let placed: Vec<(Pose, Aabb)> = self
                .attached
                .iter()
                .map(|a| {
                    let pose = affine_to_parry(&(pose_world_flange * a.pose_flange_body));
                    (pose, a.solid.shape().compute_aabb(&pose))
                })
                .collect();
            for (a, (pose, _)) in self.attached.iter().zip(&placed) {
                let points: Vec<DVec3> = a
                    .solid
                    .points()
                    .iter()
                    .map(|p| pose.transform_point(*p))
                    .collect();
                if let Some(o) = self.hit(a.solid.shape().as_ref(), pose, &points) {
                    return Some(Contact {
                        body: a.body.clone(),
                        obstacle: o.to_string(),
                    });
                }
            }
            if let Some((body, k)) = self.self_hit(&placed, &poses) {
                return Some(Contact {
                    body,
                    obstacle: format!("robot link {k} (`{}`)", self.link_name(k)),
                });
            }
        }
        None
    }

    fn link_name(&self, k: usize) -> String {
        self.robot
            .chain()
            .link_names()
            .get(k)
            .cloned()
            .unwrap_or_default()
    }

    /// The first attached body (placed: pose and box, in [`Self::attached`] order) touching
    /// one of links 1..=[`SELF_CHECK_LINKS`], and that link.
    fn self_hit(&self, placed: &[(Pose, Aabb)], poses: &[DAffine3; 7]) -> Option<(Body, usize)> {
        let mut union: Option<Aabb> = None;
        for (_, b) in placed {
            union = Some(union.map_or(*b, |u| u.merged(b)));
        }
        let union = union?;
        let shapes = self.robot.link_collision_shapes();
        for k in 1..=SELF_CHECK_LINKS {
            let (Some(pose_world_link), Some(link_shapes)) = (poses.get(k), shapes.get(k)) else {
                continue;
            };
            for s in link_shapes {
                let pose_s = s.parry_pose_world_shape(pose_world_link);
                let aabb_s = s.shape.compute_aabb(&pose_s);
                if !union.intersects(&aabb_s) {
                    continue;
                }
                for (a, (pose, aabb)) in self.attached.iter().zip(placed) {
                    if !aabb.intersects(&aabb_s) {
                        continue;
                    }
                    let touches = intersection_test(
                        pose,
                        a.solid.shape().as_ref(),
                        &pose_s,
                        s.shape.as_ref(),
                    )
                    .map(|r| r.intersecting)
                    .unwrap_or(true);
                    // A link inside a mesh body (exact: the body is an oriented closed mesh).
                    let inside = a.solid.shape().contains_point(pose, link_point(s, &pose_s));
                    if touches || inside {
                        return Some((a.body.clone(), k));
                    }
                }
            }
        }
        None
    }

    /// Whether `q` is collision-free.
    pub fn is_free(&self, q: &[f64; 6]) -> bool {
        self.collision(q).is_none()
    }

    /// The first contact along the straight joint-space motion `qa → qb`, checked at the
    /// configurations `qa + k/n · (qb − qa)`, `k = 1..=n`, `n` = [`CollisionModel::steps`]
    /// (`qa` itself is not checked): the interpolation parameter `k/n` and the contact, or
    /// `None` when every checked configuration is free.
    pub fn motion_collision(
        &self,
        qa: &[f64; 6],
        qb: &[f64; 6],
        resolution: &Resolution,
    ) -> Option<(f64, Contact)> {
        let n = self.steps(qa, qb, resolution);
        // usize → f64 is exact for any realistic step count.
        #[allow(clippy::cast_precision_loss)]
        let nf = n as f64;
        for k in 1..=n {
            #[allow(clippy::cast_precision_loss)]
            let t = k as f64 / nf;
            let q = lerp(qa, qb, t);
            if let Some(c) = self.collision(&q) {
                return Some((t, c));
            }
        }
        None
    }

    /// Whether the straight motion `qa → qb` is free at `resolution` (see
    /// [`CollisionModel::motion_collision`]).
    ///
    /// Checks the same configurations as `motion_collision`, in coarse-to-fine order (the end
    /// `qb` first, then halving the stride), so that blocked motions are rejected early.
    pub fn motion_free(&self, qa: &[f64; 6], qb: &[f64; 6], resolution: &Resolution) -> bool {
        let n = self.steps(qa, qb, resolution);
        #[allow(clippy::cast_precision_loss)]
        let nf = n as f64;
        #[allow(clippy::cast_precision_loss)]
        let at = |k: usize| lerp(qa, qb, k as f64 / nf);
        if !self.is_free(&at(n)) {
            return false;
        }
        // Every k in 1..n is 2^v · odd for exactly one v: visit v from the top down.
        let mut stride = 1usize;
        while stride.saturating_mul(2) <= n {
            stride *= 2;
        }
        loop {
            let mut k = stride;
            while k < n {
                if !self.is_free(&at(k)) {
                    return false;
                }
                k += 2 * stride;
            }
            if stride == 1 {
                return true;
            }
            stride /= 2;
        }
    }

    /// Checks that `q` is finite, within the joint limits and collision-free; the error names
    /// `which` end and why.
    ///
    /// # Errors
    /// [`GrossError::NonFinite`], [`GrossError::OutsideLimits`], [`GrossError::InCollision`].
    pub fn check_endpoint(&self, which: Endpoint, q: &[f64; 6]) -> Result<()> {
        let limits = self.robot.joint_limits();
        for (i, &value) in q.iter().enumerate() {
            if !value.is_finite() {
                return Err(GrossError::NonFinite {
                    which,
                    joint: i + 1,
                    value,
                });
            }
            let (lower, upper) = (limits.lower[i], limits.upper[i]);
            if value < lower || value > upper {
                return Err(GrossError::OutsideLimits {
                    which,
                    joint: i + 1,
                    value,
                    lower,
                    upper,
                });
            }
        }
        if let Some(c) = self.collision(q) {
            return Err(GrossError::InCollision {
                which,
                body: c.body,
                obstacle: c.obstacle,
            });
        }
        Ok(())
    }

    /// The name of the first obstacle the body (shape at world pose `pose`, one world point
    /// of each of its pieces) overlaps: the world crate's exact test ([`Solid::overlaps`]).
    fn hit(&self, shape: &dyn Shape, pose: &Pose, points_world: &[DVec3]) -> Option<&str> {
        let aabb = shape.compute_aabb(pose).loosened(1e-12);
        self.obstacles
            .iter()
            .find(|o| o.overlaps(shape, pose, &aabb, points_world))
            .map(Solid::name)
    }
}

/// Whether the ball of `radius` about `centre` meets the box (touching counts).
fn sphere_meets_box(centre: DVec3, radius: f64, aabb: &Aabb) -> bool {
    let nearest = centre.clamp(aabb.mins, aabb.maxs);
    (nearest - centre).length_squared() <= radius * radius
}

/// A world point of a link shape at world pose `pose`: the origin of a centred primitive, the
/// first point of a convex hull.
fn link_point(s: &handey_kinematics::LinkShape, pose: &Pose) -> DVec3 {
    let local = handey_world::piece_points(s.shape.as_ref())
        .first()
        .copied()
        .unwrap_or(DVec3::ZERO);
    pose.transform_point(local)
}

/// Radius of a sphere about the frame origin containing `shape` placed at `pose` (frame ←
/// shape): the distance to its local box's centre plus the box's half diagonal.
fn bounding_radius(shape: &dyn Shape, pose: &Pose) -> f64 {
    let local = shape.compute_local_aabb();
    let centre = *pose * local.center();
    centre.length() + local.half_extents().length()
}

/// `qa + t (qb − qa)`.
pub(crate) fn lerp(qa: &[f64; 6], qb: &[f64; 6], t: f64) -> [f64; 6] {
    std::array::from_fn(|i| qa[i] + t * (qb[i] - qa[i]))
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use std::path::Path;

    fn l_prism(size: f64) -> Polyhedron {
        let s = size;
        Polyhedron::prism(
            &[
                [0.0, 0.0],
                [s, 0.0],
                [s, 0.4 * s],
                [0.4 * s, 0.4 * s],
                [0.4 * s, s],
                [0.0, s],
            ],
            0.6 * s,
            Path::new("test"),
            "L",
        )
        .unwrap()
    }

    /// A model with no robot bodies needed: only `hit` is exercised, with `obstacle` (a
    /// solid at its world pose) against `body` at `pose`.
    fn hit_with(obstacle: Solid, body: &MovingSolid, pose: &Pose) -> bool {
        let urdf = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/robots/puma560.urdf"
        );
        let robot = Robot::from_urdf_file(urdf).unwrap();
        let world = World::from_solids(handey_world::Placement::Holding, vec![obstacle]);
        let model = CollisionModel::new(&robot, DAffine3::IDENTITY, &world).unwrap();
        let points: Vec<DVec3> = body
            .points()
            .iter()
            .map(|p| pose.transform_point(*p))
            .collect();
        model.hit(body.shape().as_ref(), pose, &points).is_some()
    }

    #[test]
    fn mesh_against_mesh_surfaces_and_containment() {
        let big = MovingSolid::from_polyhedron("big", &l_prism(1.0)).unwrap();
        let small = MovingSolid::from_polyhedron("small", &l_prism(0.1)).unwrap();
        assert!(big.shape().as_trimesh().is_some() && small.shape().as_trimesh().is_some());
        let fixed = |poly: &Polyhedron, t: DVec3| {
            Solid::from_polyhedron("o", poly, DAffine3::from_translation(t)).unwrap()
        };
        let o = fixed(&l_prism(1.0), DVec3::ZERO);
        // The small L deep inside the big L's corner block: surfaces apart, contained.
        assert!(hit_with(
            o.clone(),
            &small,
            &Pose::translation(0.1, 0.0, 0.1)
        ));
        // In the notch of the big L (outside the solid), clear of it.
        assert!(!hit_with(
            o.clone(),
            &small,
            &Pose::translation(0.6, 0.0, 0.6)
        ));
        // Straddling the big L's inner face: surfaces cross.
        assert!(hit_with(o, &small, &Pose::translation(0.35, 0.0, 0.6)));
        // The small L as the obstacle inside the big L as the moving body.
        let inner = fixed(&l_prism(0.1), DVec3::new(0.1, 0.0, 0.1));
        assert!(hit_with(inner, &big, &Pose::IDENTITY));
    }

    #[test]
    fn resolution_is_validated() {
        assert!(Resolution::default().validate().is_ok());
        let bad = Resolution {
            max_joint_step: 0.0,
            ..Resolution::default()
        };
        assert!(matches!(
            bad.validate(),
            Err(GrossError::InvalidSettings {
                field: "max_joint_step",
                ..
            })
        ));
    }
}
