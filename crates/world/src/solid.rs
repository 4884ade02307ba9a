//! [`Solid`]: one closed solid placed in the world, and the exact overlap test every checker
//! shares.

use glam::{DAffine3, DQuat, DVec3};
use handey_scene::Polyhedron;
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::math::Pose;
use parry3d_f64::query::{contact, intersection_test};
use parry3d_f64::shape::{Shape, SharedShape, TriMesh, TriMeshFlags};

use crate::error::WorldError;

/// A rigid `DAffine3` (its linear part a rotation) as a parry3d-f64 pose.
pub fn affine_to_parry(pose: &DAffine3) -> Pose {
    Pose::from_parts(
        pose.translation,
        DQuat::from_mat3(&pose.matrix3).normalize(),
    )
}

/// The collision shape of a closed polyhedron (object frame): its convex hull when the solid is
/// convex (a solid parry shape: GJK, fast), else its closed triangle mesh with
/// [`TriMeshFlags::ORIENTED`], whose pseudo-normals make parry's `contains_point` an exact
/// inside test of the solid it bounds.
///
/// # Errors
/// [`WorldError::BadShape`] when parry refuses the mesh.
pub fn polyhedron_shape(name: &str, poly: &Polyhedron) -> Result<SharedShape, WorldError> {
    if poly.is_convex()
        && let Some(hull) = poly.to_convex_hull()
    {
        return Ok(SharedShape::new(hull));
    }
    // A union of convex pieces (a convex decomposition): a compound of the pieces, exact for
    // overlapping pieces where one triangle mesh of all shells would not be.
    if poly.shells().len() > 1
        && let Some(pieces) = poly.convex_pieces()
    {
        let parts = pieces
            .into_iter()
            .map(|c| (Pose::identity(), SharedShape::new(c)))
            .collect::<Vec<_>>();
        return Ok(SharedShape::compound(parts));
    }
    let indices: Vec<[u32; 3]> = poly
        .triangles()
        .iter()
        .map(|t| t.map(|i| u32::try_from(i).unwrap_or(u32::MAX)))
        .collect();
    TriMesh::with_flags(poly.vertices().to_vec(), indices, TriMeshFlags::ORIENTED)
        .map(SharedShape::new)
        .map_err(|e| WorldError::BadShape {
            name: name.to_string(),
            problem: format!("parry refused the triangle mesh: {e:?}"),
        })
}

/// One point of every connected piece of `shape` (its own frame): a vertex of each connected
/// component of a triangle mesh, the first point of a convex polyhedron, each part of a
/// compound, the origin of a centred primitive (ball, cuboid, cylinder, capsule, cone). Two
/// solids whose surfaces do not meet overlap exactly when one contains a point of a piece of
/// the other, so these points decide containment.
pub fn piece_points(shape: &dyn Shape) -> Vec<DVec3> {
    if let Some(mesh) = shape.as_trimesh() {
        return component_vertices(mesh);
    }
    if let Some(c) = shape.as_convex_polyhedron() {
        return c.points().first().copied().into_iter().collect();
    }
    if let Some(compound) = shape.as_compound() {
        return compound
            .shapes()
            .iter()
            .flat_map(|(pose, part)| {
                piece_points(part.as_ref())
                    .into_iter()
                    .map(move |p| pose.transform_point(p))
            })
            .collect();
    }
    // Centred primitives: the origin is an interior point.
    vec![DVec3::ZERO]
}

/// A vertex of each connected component (by shared vertices) of a triangle mesh.
fn component_vertices(mesh: &TriMesh) -> Vec<DVec3> {
    let n = mesh.vertices().len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(parent: &mut [usize], mut i: usize) -> usize {
        while let Some(&p) = parent.get(i) {
            if p == i {
                break;
            }
            let gp = parent.get(p).copied().unwrap_or(p);
            if let Some(slot) = parent.get_mut(i) {
                *slot = gp;
            }
            i = gp;
        }
        i
    }
    let mut used = vec![false; n];
    for t in mesh.indices() {
        let [a, b, c] = t.map(|i| i as usize);
        for &v in &[a, b, c] {
            if let Some(u) = used.get_mut(v) {
                *u = true;
            }
        }
        let (ra, rb, rc) = (
            find(&mut parent, a),
            find(&mut parent, b),
            find(&mut parent, c),
        );
        if let Some(slot) = parent.get_mut(rb) {
            *slot = ra;
        }
        if let Some(slot) = parent.get_mut(rc) {
            *slot = ra;
        }
    }
    let mut out = Vec::new();
    for v in 0..n {
        if used.get(v) == Some(&true)
            && find(&mut parent, v) == v
            && let Some(p) = mesh.vertices().get(v)
        {
            out.push(*p);
        }
    }
    out
}

/// Penetrations up to this depth (metres) are taken as touching: the rounding of poses and
/// vertices, e.g. a part whose bottom face rests on a table's top face
/// ([`Solid::interpenetration`]).
pub const TOUCH_TOLERANCE: f64 = 1e-6;

/// How two solids' interiors overlap ([`Solid::interpenetration`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Interpenetration {
    /// Their surfaces cross: the penetration depth, metres (the distance one would have to
    /// move to separate them, as parry measures it).
    Depth(f64),
    /// Their surfaces are apart and one contains the other.
    Containment,
}

/// A closed solid placed in the world: its collision shape, pose, world bounding box and one
/// world point per connected piece. Cheap to clone (the shape is shared).
///
/// The one exact overlap test of the project ([`Solid::overlaps`]): solids overlap when their
/// surfaces meet or touch (parry3d-f64 `intersection_test`) or when one contains a piece of the
/// other (parry's `contains_point`: exact for convex shapes and for oriented closed triangle
/// meshes). The verifier, the gross-motion planner and the arm constraint all call it.
#[derive(Clone)]
pub struct Solid {
    name: String,
    shape: SharedShape,
    pose: Pose,
    pose_world_object: DAffine3,
    aabb: Aabb,
    points_world: Vec<DVec3>,
}

impl std::fmt::Debug for Solid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Solid")
            .field("name", &self.name)
            .field("pose_world_object", &self.pose_world_object)
            .finish_non_exhaustive()
    }
}

impl Solid {
    /// A scene polyhedron at world ← object `pose_world_object` (see [`polyhedron_shape`]).
    ///
    /// # Errors
    /// [`WorldError::NonFinitePose`], [`WorldError::BadShape`].
    pub fn from_polyhedron(
        name: &str,
        poly: &Polyhedron,
        pose_world_object: DAffine3,
    ) -> Result<Solid, WorldError> {
        let shape = polyhedron_shape(name, poly)?;
        Solid::from_shape(name, shape, pose_world_object)
    }

    /// Any parry shape at world ← object `pose_world_object`. A triangle mesh is taken as the
    /// closed surface of a solid and must carry [`TriMeshFlags::ORIENTED`] (it is rebuilt with
    /// it otherwise).
    ///
    /// # Errors
    /// [`WorldError::NonFinitePose`], [`WorldError::BadShape`].
    pub fn from_shape(
        name: &str,
        shape: SharedShape,
        pose_world_object: DAffine3,
    ) -> Result<Solid, WorldError> {
        if !pose_world_object.is_finite() {
            return Err(WorldError::NonFinitePose {
                name: name.to_string(),
                what: "world ← object",
                value: format!("{pose_world_object:?}"),
            });
        }
        let shape = oriented(name, shape)?;
        let pose = affine_to_parry(&pose_world_object);
        let aabb = shape.compute_aabb(&pose);
        let points_world = piece_points(shape.as_ref())
            .into_iter()
            .map(|p| pose.transform_point(p))
            .collect();
        Ok(Solid {
            name: name.to_string(),
            shape,
            pose,
            pose_world_object,
            aabb,
            points_world,
        })
    }

    /// The solid's name (the scene object's).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The collision shape in the object frame.
    pub fn shape(&self) -> &SharedShape {
        &self.shape
    }

    /// World ← object as a parry pose.
    pub fn pose(&self) -> &Pose {
        &self.pose
    }

    /// World ← object.
    pub fn pose_world_object(&self) -> &DAffine3 {
        &self.pose_world_object
    }

    /// The world-frame bounding box.
    pub fn aabb(&self) -> &Aabb {
        &self.aabb
    }

    /// One world point of each connected piece (see [`piece_points`]).
    pub fn points_world(&self) -> &[DVec3] {
        &self.points_world
    }

    /// Whether the world point lies in the closed solid (exact; points on the surface count).
    pub fn contains_point(&self, p_world: DVec3) -> bool {
        self.aabb.contains_local_point(p_world) && self.shape.contains_point(&self.pose, p_world)
    }

    /// Whether a moving shape overlaps the solid (touching counts): `shape` at world pose
    /// `pose`, its world box `aabb` and one world point of each of its pieces
    /// `points_world` (see [`piece_points`]). Shape pairs parry cannot test count as
    /// overlapping (conservative).
    pub fn overlaps(
        &self,
        shape: &dyn Shape,
        pose: &Pose,
        aabb: &Aabb,
        points_world: &[DVec3],
    ) -> bool {
        if !self.aabb.intersects(aabb) {
            return false;
        }
        if intersection_test(pose, shape, &self.pose, self.shape.as_ref())
            .map_or(true, |r| r.intersecting)
        {
            return true;
        }
        // Surfaces apart: one solid may still contain the other.
        points_world.iter().any(|p| self.contains_point(*p))
            || self
                .points_world
                .iter()
                .any(|p| aabb.contains_local_point(*p) && shape.contains_point(pose, *p))
    }

    /// Whether the interiors of this solid and `other` overlap, not just their surfaces touch:
    /// a penetration deeper than [`TOUCH_TOLERANCE`] (parry's `contact`: exact for convex
    /// solids and compounds of convex pieces, the deepest triangle contact for a triangle
    /// mesh), or one containing the other with the surfaces apart. A part resting on a table
    /// touches it and is not an interpenetration; a shape pair parry cannot measure is not
    /// one either (this test refuses input, so it errs towards accepting).
    pub fn interpenetration(&self, other: &Solid) -> Option<Interpenetration> {
        if !self.aabb.intersects(&other.aabb) {
            return None;
        }
        let (shape, pose) = (other.shape.as_ref(), &other.pose);
        match intersection_test(&self.pose, self.shape.as_ref(), pose, shape) {
            Ok(r) if r.intersecting => {
                match contact(&self.pose, self.shape.as_ref(), pose, shape, 0.0) {
                    Ok(Some(c)) if c.dist < -TOUCH_TOLERANCE => {
                        Some(Interpenetration::Depth(-c.dist))
                    }
                    // Surfaces touching within the tolerance, or not measurable.
                    _ => None,
                }
            }
            Ok(_) => {
                // Surfaces apart: an overlap is one solid containing the other.
                let contains = other.points_world.iter().any(|p| self.contains_point(*p))
                    || self.points_world.iter().any(|p| other.contains_point(*p));
                contains.then_some(Interpenetration::Containment)
            }
            Err(_) => None,
        }
    }

    /// [`overlaps`](Self::overlaps) for a moving [`MovingSolid`].
    pub fn overlaps_moving(&self, body: &MovingSolid, pose_world_moving: &Pose) -> bool {
        let aabb = body.shape.compute_aabb(pose_world_moving).loosened(1e-12);
        let points: Vec<DVec3> = body
            .points
            .iter()
            .map(|p| pose_world_moving.transform_point(*p))
            .collect();
        self.overlaps(body.shape.as_ref(), pose_world_moving, &aabb, &points)
    }
}

/// A solid that moves (a gripper box, a robot link shape, the held part): its shape and a
/// point of each piece in its own frame. Test it against the world with
/// [`Solid::overlaps_moving`] or [`crate::World::moving_hit`].
#[derive(Clone)]
pub struct MovingSolid {
    name: String,
    shape: SharedShape,
    points: Vec<DVec3>,
}

impl std::fmt::Debug for MovingSolid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MovingSolid")
            .field("name", &self.name)
            .finish_non_exhaustive()
    }
}

impl MovingSolid {
    /// A moving polyhedron (object frame), e.g. the held part.
    ///
    /// # Errors
    /// [`WorldError::BadShape`].
    pub fn from_polyhedron(name: &str, poly: &Polyhedron) -> Result<MovingSolid, WorldError> {
        MovingSolid::from_shape(name, polyhedron_shape(name, poly)?)
    }

    /// A moving parry shape (a triangle mesh is made oriented, see [`Solid::from_shape`]).
    ///
    /// # Errors
    /// [`WorldError::BadShape`].
    pub fn from_shape(name: &str, shape: SharedShape) -> Result<MovingSolid, WorldError> {
        let shape = oriented(name, shape)?;
        let points = piece_points(shape.as_ref());
        Ok(MovingSolid {
            name: name.to_string(),
            shape,
            points,
        })
    }

    /// A box with the given half extents centred on its frame.
    pub fn cuboid(name: &str, half_extents: DVec3) -> MovingSolid {
        MovingSolid {
            name: name.to_string(),
            shape: SharedShape::cuboid(half_extents.x, half_extents.y, half_extents.z),
            points: vec![DVec3::ZERO],
        }
    }

    /// The body's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The collision shape (own frame).
    pub fn shape(&self) -> &SharedShape {
        &self.shape
    }

    /// One point of each piece, own frame.
    pub fn points(&self) -> &[DVec3] {
        &self.points
    }
}

/// `shape`, with a triangle mesh rebuilt as [`TriMeshFlags::ORIENTED`] when it is not.
fn oriented(name: &str, shape: SharedShape) -> Result<SharedShape, WorldError> {
    match shape.as_trimesh() {
        Some(mesh) if !mesh.flags().contains(TriMeshFlags::ORIENTED) => TriMesh::with_flags(
            mesh.vertices().to_vec(),
            mesh.indices().to_vec(),
            mesh.flags() | TriMeshFlags::ORIENTED,
        )
        .map(SharedShape::new)
        .map_err(|e| WorldError::BadShape {
            name: name.to_string(),
            problem: format!("parry refused the triangle mesh: {e:?}"),
        }),
        _ => Ok(shape),
    }
}
