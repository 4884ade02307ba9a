//! [`Placement`] (which moment of the task) and [`World`] (the solids that exist then).

use glam::{DAffine3, DVec3};
use handey_scene::{Gripper, GripperPart, Scene};
use parry3d_f64::bounding_volume::BoundingVolume;
use parry3d_f64::math::Pose;
use parry3d_f64::shape::{Cuboid, Shape};

use crate::error::WorldError;
use crate::solid::{Interpenetration, MovingSolid, Solid, affine_to_parry};

/// The moment of a pick-and-place task a world describes, by where the part is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Placement {
    /// The part rests at its pickup pose (an obstacle like any other).
    Pickup,
    /// The part rests at its putdown pose.
    Putdown,
    /// The part is in the gripper: not among the fixed solids (it moves with the arm).
    Holding,
}

impl Placement {
    /// The two ends of the task, pickup first (the grasp planner's C-spaces).
    pub const ENDS: [Placement; 2] = [Placement::Pickup, Placement::Putdown];

    /// `"pickup"`, `"putdown"` or `"holding"`.
    pub fn name(self) -> &'static str {
        match self {
            Placement::Pickup => "pickup",
            Placement::Putdown => "putdown",
            Placement::Holding => "holding",
        }
    }

    /// Index 0, 1, 2 (pickup, putdown, holding).
    pub fn index(self) -> usize {
        match self {
            Placement::Pickup => 0,
            Placement::Putdown => 1,
            Placement::Holding => 2,
        }
    }
}

impl std::fmt::Display for Placement {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Everything fixed in the world at one [`Placement`]: every scene object (the table included)
/// in scene order, then, at pickup and putdown, the part at that placement's pose.
#[derive(Debug, Clone)]
pub struct World {
    placement: Placement,
    solids: Vec<Solid>,
    /// World ← part where the part rests (pickup, putdown); `None` while it is held.
    pose_world_part: Option<DAffine3>,
}

impl World {
    /// The world of `scene` at `placement`.
    ///
    /// # Errors
    /// As [`Solid::from_polyhedron`].
    pub fn new(scene: &Scene, placement: Placement) -> Result<World, WorldError> {
        let mut solids = Vec::with_capacity(scene.obstacles.len() + 1);
        for o in &scene.obstacles {
            solids.push(Solid::from_polyhedron(
                &o.name,
                &o.solid,
                o.pose_world_object.to_affine(),
            )?);
        }
        let part_pose = match placement {
            Placement::Pickup => Some(scene.part.pickup.to_affine()),
            Placement::Putdown => Some(scene.part.putdown.to_affine()),
            Placement::Holding => None,
        };
        if let Some(pose) = part_pose {
            solids.push(Solid::from_polyhedron(
                &scene.part.name,
                &scene.part.solid,
                pose,
            )?);
        }
        Ok(World {
            placement,
            solids,
            pose_world_part: part_pose,
        })
    }

    /// A world of given solids (tests, other front ends); no resting part.
    pub fn from_solids(placement: Placement, solids: Vec<Solid>) -> World {
        World {
            placement,
            solids,
            pose_world_part: None,
        }
    }

    /// World ← part where the part rests in this world (`None` while it is held, or for a
    /// world made [`from_solids`](Self::from_solids)).
    pub fn pose_world_part(&self) -> Option<&DAffine3> {
        self.pose_world_part.as_ref()
    }

    /// The moment this world describes.
    pub fn placement(&self) -> Placement {
        self.placement
    }

    /// The solids, scene objects first, the part last (when present).
    pub fn solids(&self) -> &[Solid] {
        &self.solids
    }

    /// The first scene object whose interior the resting part's overlaps (not just touches;
    /// see [`Solid::interpenetration`]), with how: a scene that places the part inside an
    /// obstacle at pickup or putdown. `None` while the part is held, for a world made
    /// [`from_solids`](Self::from_solids), or when the part at most touches every object.
    pub fn part_interpenetration(&self) -> Option<(&Solid, Interpenetration)> {
        self.pose_world_part?;
        let (part, objects) = self.solids.split_last()?;
        objects
            .iter()
            .find_map(|o| part.interpenetration(o).map(|how| (o, how)))
    }

    /// The first solid that `shape` at world pose `pose` overlaps (see [`Solid::overlaps`]).
    /// `points_world` holds one world point of each of the shape's pieces
    /// ([`crate::piece_points`]); for a centred primitive it is `[pose.translation]`.
    pub fn shape_hit(
        &self,
        shape: &dyn Shape,
        pose: &Pose,
        points_world: &[DVec3],
    ) -> Option<&Solid> {
        let aabb = shape.compute_aabb(pose).loosened(1e-12);
        self.solids
            .iter()
            .find(|s| s.overlaps(shape, pose, &aabb, points_world))
    }

    /// The first solid a moving [`MovingSolid`] at world pose `pose_world_moving` overlaps.
    pub fn moving_hit(&self, body: &MovingSolid, pose_world_moving: &Pose) -> Option<&Solid> {
        let points: Vec<DVec3> = body
            .points()
            .iter()
            .map(|p| pose_world_moving.transform_point(*p))
            .collect();
        self.shape_hit(body.shape().as_ref(), pose_world_moving, &points)
    }

    /// The name of the first solid that a box (half extents, world ← box) overlaps.
    pub fn box_hit(&self, pose_world_box: &DAffine3, half_extents: DVec3) -> Option<&str> {
        let cuboid = Cuboid::new(half_extents);
        let pose = affine_to_parry(pose_world_box);
        self.shape_hit(&cuboid, &pose, &[pose.translation])
            .map(Solid::name)
    }

    /// The first of the gripper's `parts` (boxes with the fingers `opening` apart, gripper at
    /// world ← gripper `pose_world_gripper`) that overlaps a solid: (part, solid name).
    pub fn gripper_hit(
        &self,
        gripper: &Gripper,
        parts: &[GripperPart],
        pose_world_gripper: &DAffine3,
        opening: f64,
    ) -> Option<(GripperPart, &str)> {
        parts.iter().find_map(|&part| {
            let b = gripper.part_box(part, opening);
            let pose_box = *pose_world_gripper * DAffine3::from_translation(b.centre);
            self.box_hit(&pose_box, b.half_extents)
                .map(|hit| (part, hit))
        })
    }
}

/// The three worlds of one scene, built once and shared by every checker of a plan.
#[derive(Debug, Clone)]
pub struct Worlds {
    worlds: [World; 3],
}

impl Worlds {
    /// The pickup, putdown and holding worlds of `scene`.
    ///
    /// # Errors
    /// As [`World::new`].
    pub fn new(scene: &Scene) -> Result<Worlds, WorldError> {
        Ok(Worlds {
            worlds: [
                World::new(scene, Placement::Pickup)?,
                World::new(scene, Placement::Putdown)?,
                World::new(scene, Placement::Holding)?,
            ],
        })
    }

    /// The world at `placement`.
    pub fn at(&self, placement: Placement) -> &World {
        // The array is indexed by Placement::index (0..3).
        &self.worlds[placement.index()]
    }
}
