//! The arm up to the wrist centre: links 1–4 as moved by joints 1–3, the closed-form position
//! IK of joints 1–3 for a wrist centre, and the displacement bounds that make joint boxes
//! conservative.

use glam::{DAffine3, DVec3};
use handey_kinematics::{Robot, ShapeGeometry};

use crate::error::{ArmspaceError, Result};
use parry3d_f64::math::Pose;
use parry3d_f64::shape::SharedShape;

/// One collision shape of links 1–4 with what the conservative test needs.
#[derive(Clone)]
pub(crate) struct ArmShape {
    /// Link index 1..=4 (as in [`Robot::link_poses`]).
    pub(crate) link: usize,
    pub(crate) shape: SharedShape,
    /// Link ← parry shape frame.
    pub(crate) pose_link_shape: Pose,
    /// Centre of the shape's bounding sphere in the link frame.
    pub(crate) sphere_centre: DVec3,
    /// Radius of the shape's bounding sphere.
    pub(crate) sphere_radius: f64,
}

/// Links 1–4 of a robot, its joint 1–3 limits, and the closed-form position IK.
#[derive(Clone)]
pub(crate) struct ArmModel {
    pub(crate) robot: Robot,
    pub(crate) shapes: Vec<ArmShape>,
    /// `reach[j][k]`: bound on the distance from the pivot of joint `j+1` to any point of
    /// link `k+1`'s shapes (`j <= k`), metres; independent of the configuration.
    pub(crate) reach: [[f64; 4]; 4],
    pub(crate) lower: [f64; 3],
    pub(crate) upper: [f64; 3],
    /// Unit axes of joints 1–3 in the frames of links 1–3 (each axis passes through its link
    /// frame's origin).
    pub(crate) axis_local: [DVec3; 3],
    /// `Some(σ)` when the axes of joints 2 and 3 are parallel (σ = +1 same direction, −1
    /// opposite): links 3–4 then turn in the arm plane by `q2 + σ·q3`.
    pub(crate) sum_sign: Option<f64>,
    /// The wrist centre in the frames of links 3 and 4 (fixed there: joints 4–6 do not move
    /// it); unused entries zero.
    pub(crate) wrist_local: [DVec3; 7],
    /// Wrist centre to flange along the flange z axis (OPW c4).
    pub(crate) c4: f64,
}

/// The extent of a joint box around its centre configuration, for clearance margins.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum BoxHalf {
    /// Half-widths of joints 1–3.
    Axis([f64; 3]),
    /// Half-widths of joint 1, joint 2 and of the arm-plane angle `s = q2 + σ·q3` (only for
    /// parallel joint-2 and joint-3 axes, see [`ArmModel::sum_sign`]).
    Planar {
        /// Joint 1.
        h1: f64,
        /// Joint 2.
        h2: f64,
        /// `q2 + σ·q3`.
        hs: f64,
    },
}

impl ArmModel {
    /// The model of an OPW arm.
    ///
    /// # Errors
    /// [`ArmspaceError::NeedsOpw`] for an arm without a spherical wrist.
    pub(crate) fn new(robot: &Robot) -> Result<Self> {
        let c4 = opw_c4(robot)?;
        let link_shapes = robot.link_collision_shapes();
        let zero = robot.link_poses(&[0.0; 6]);
        // Joint-4 axis in the link-4 frame (through its origin).
        let axes = robot.chain().joint_axes(&[0.0; 6]);
        let axis4 = zero[4].inverse().transform_vector3(axes[3].1).normalize();
        let mut shapes = Vec::new();
        let mut rho = [0.0f64; 4];
        for (link, list) in link_shapes.iter().enumerate().take(5).skip(1) {
            for s in list {
                // A link-4 shape not symmetric about the joint-4 axis is replaced by
                // cylinders about that axis that hold it at every joint-4 angle (its swept
                // volume's bound, slab by slab along the axis).
                let parts = if link == 4 && !symmetric_about(s.geometry, &s.pose_link_shape, axis4)
                {
                    swept_about_axis(&link_frame_points(s), axis4)
                } else {
                    vec![(s.shape.clone(), s.parry_pose_link_shape())]
                };
                for (shape, pose) in parts {
                    let sphere = shape.compute_local_bounding_sphere();
                    let centre = pose * sphere.center();
                    let r = centre.length() + sphere.radius();
                    rho[link - 1] = rho[link - 1].max(r);
                    shapes.push(ArmShape {
                        link,
                        shape,
                        pose_link_shape: pose,
                        sphere_centre: centre,
                        sphere_radius: sphere.radius(),
                    });
                }
            }
        }
        // Pivot-to-pivot distances (joint j+1 to joint j+2), invariant under the joints.
        let hop: [f64; 3] =
            std::array::from_fn(|m| (zero[m + 2].translation - zero[m + 1].translation).length());
        let mut reach = [[0.0; 4]; 4];
        for (j, row) in reach.iter_mut().enumerate() {
            for (k, slot) in row.iter_mut().enumerate().skip(j) {
                *slot = hop[j..k].iter().sum::<f64>() + rho[k];
            }
        }
        let limits = robot.joint_limits();
        let axis_local = std::array::from_fn(|j| {
            zero[j + 1]
                .inverse()
                .transform_vector3(axes[j].1)
                .normalize()
        });
        let sum_sign = {
            let (a2, a3) = (axes[1].1.normalize(), axes[2].1.normalize());
            (a2.cross(a3).length() < 1e-9).then(|| a2.dot(a3).signum())
        };
        let w0 = wrist_centre_at(robot, c4, &[0.0; 6]);
        let wrist_local = std::array::from_fn(|k| {
            if k == 3 || k == 4 {
                zero[k].inverse().transform_point3(w0)
            } else {
                DVec3::ZERO
            }
        });
        Ok(Self {
            axis_local,
            sum_sign,
            wrist_local,
            robot: robot.clone(),
            shapes,
            reach,
            lower: [limits.lower[0], limits.lower[1], limits.lower[2]],
            upper: [limits.upper[0], limits.upper[1], limits.upper[2]],
            c4,
        })
    }

    /// Base ← link 1..=4 at joints `q` (joints 4–6 at 0).
    pub(crate) fn link_poses(&self, q: [f64; 3]) -> [DAffine3; 7] {
        self.robot.link_poses(&[q[0], q[1], q[2], 0.0, 0.0, 0.0])
    }

    /// Bound on how far any point of link `link` (1..=4) moves when joints 1–3 change by at
    /// most `dq` (absolute, radians): `Σ_j dq_j · reach[j][link]` (a rotation by `δ` about an
    /// axis moves a point at distance `ρ` by at most `ρ·δ`; telescoping over the joints).
    pub(crate) fn displacement_bound(&self, link: usize, dq: [f64; 3]) -> f64 {
        let k = link.clamp(1, 4) - 1;
        (0..3)
            .filter(|&j| j <= k)
            .map(|j| dq[j] * self.reach[j][k])
            .sum()
    }

    /// Clearance margin of shape `s` for a joint box of half-widths `half` centred at the
    /// configuration with link poses `poses` (base ← link).
    ///
    /// Moving from the centre to any configuration of the box one joint at a time, joint 1
    /// first, each step rotates the shape about axis `j` by at most `half[j]`; the distance of a
    /// point to axis `j` is unchanged by the earlier steps (they move the point and axis `j`
    /// rigidly), so it is the distance at the centre configuration, at most the bounding
    /// sphere's centre distance plus its radius. Hence every point moves by at most
    /// `Σ_j half[j] · (dist(centre, axis_j) + radius)`. (Shapes of link 4 are symmetric about
    /// the joint-4 axis, or replaced by the cylinder about it that holds them at every joint-4
    /// angle, so joint 4 moves none of them.)
    ///
    /// For [`BoxHalf::Planar`] and links 3–4: after joint 1, joints 2 and 3 (parallel axes) move
    /// the shape rigidly in the arm plane: the joint-3 pivot turns about axis 2 by `Δq2`
    /// (moving at most `h2 · dist(pivot 3, axis 2)`), and the shape turns by `Δs` about axis 3
    /// (a point moves at most `hs · dist(point, axis 3)` more). So the margin is
    /// `h1·d1 + h2·dist(pivot 3, axis 2) + hs·d3`. Tighter than the per-axis sum when joints 2
    /// and 3 turn in opposite senses (the wrist moving along the forearm).
    pub(crate) fn shape_margin(&self, s: &ArmShape, poses: &[DAffine3; 7], half: BoxHalf) -> f64 {
        let half = match half {
            BoxHalf::Axis(h) => h,
            BoxHalf::Planar { h1, h2, hs } => {
                if s.link < 3 {
                    [h1, h2, hs + h2]
                } else {
                    return self.planar_margin(s, poses, h1, h2, hs);
                }
            }
        };
        let Some(pose_link) = poses.get(s.link) else {
            return self.displacement_bound(s.link, half);
        };
        let centre = pose_link.transform_point3(s.sphere_centre);
        let mut margin = 0.0;
        for (j, (h, axis)) in half
            .iter()
            .zip(&self.axis_local)
            .enumerate()
            .take(s.link.min(3))
        {
            let Some(frame) = poses.get(j + 1) else {
                continue;
            };
            let dir = frame.transform_vector3(*axis);
            let d = distance_to_axis(centre - frame.translation, dir) + s.sphere_radius;
            margin += h * d;
        }
        margin
    }

    /// Clearance margin of a link 3–4 shape for the configurations of a planar box (joint 1
    /// within `h1`, the arm-plane angle within `hs` of the centre configuration) whose wrist
    /// centre lies within `wrist_shift` of the centre configuration's: the forearm is one
    /// rigid body through the wrist centre, turned from the centre configuration by a rotation
    /// of angle at most `h1 + hs` (joint 1 about the base axis, then the arm-plane angle about
    /// the parallel joint-2/3 direction; angles of composed rotations add at most), so a point
    /// at distance `ρ` from the wrist centre moves by at most `wrist_shift + (h1 + hs)·ρ`.
    /// `None` for other links or arms without parallel joint-2/3 axes.
    pub(crate) fn wrist_margin(
        &self,
        s: &ArmShape,
        h1: f64,
        hs: f64,
        wrist_shift: f64,
    ) -> Option<f64> {
        if !(s.link == 3 || s.link == 4) || self.sum_sign.is_none() {
            return None;
        }
        let w = self.wrist_local.get(s.link)?;
        let rho = (s.sphere_centre - *w).length() + s.sphere_radius;
        Some(wrist_shift + (h1 + hs) * rho)
    }

    fn planar_margin(&self, s: &ArmShape, poses: &[DAffine3; 7], h1: f64, h2: f64, hs: f64) -> f64 {
        let (Some(l1), Some(l2), Some(l3), Some(link)) =
            (poses.get(1), poses.get(2), poses.get(3), poses.get(s.link))
        else {
            return f64::INFINITY;
        };
        let centre = link.transform_point3(s.sphere_centre);
        let axis = |frame: &DAffine3, j: usize| frame.transform_vector3(self.axis_local[j]);
        let d1 = distance_to_axis(centre - l1.translation, axis(l1, 0)) + s.sphere_radius;
        let e = distance_to_axis(l3.translation - l2.translation, axis(l2, 1));
        let d3 = distance_to_axis(centre - l3.translation, axis(l3, 2)) + s.sphere_radius;
        h1 * d1 + h2 * e + hs * d3
    }

    /// The wrist centre in the base frame at joints 1–3 = `q`.
    pub(crate) fn wrist_centre(&self, q: [f64; 3]) -> DVec3 {
        wrist_centre_at(&self.robot, self.c4, &[q[0], q[1], q[2], 0.0, 0.0, 0.0])
    }
}

/// The OPW wrist-to-flange distance c4 of `robot`, or the error saying the construction
/// needs it.
pub(crate) fn opw_c4(robot: &Robot) -> Result<f64> {
    robot
        .wrist_to_flange()
        .ok_or_else(|| ArmspaceError::NeedsOpw {
            robot: robot.name().to_string(),
            family: robot.family().name(),
        })
}

/// The wrist centre (base frame) at `q`, `c4` behind the flange on its z axis.
fn wrist_centre_at(robot: &Robot, c4: f64, q: &[f64; 6]) -> DVec3 {
    let flange = robot.fk(q);
    flange.translation - c4 * flange.matrix3.z_axis
}

fn distance_to_axis(p: DVec3, axis: DVec3) -> f64 {
    (p - axis * p.dot(axis)).length()
}

/// Points of a link shape (link frame) whose convex hull contains it: a mesh's hull vertices,
/// else the corners of the primitive's bounding box (a sphere's, a cylinder's or a capsule's).
fn link_frame_points(s: &handey_kinematics::LinkShape) -> Vec<DVec3> {
    if let Some(mesh) = &s.mesh {
        return mesh
            .hull_points
            .iter()
            .map(|p| s.pose_link_shape.transform_point3(*p))
            .collect();
    }
    let half = match s.geometry {
        ShapeGeometry::Box { half_extents } => half_extents,
        ShapeGeometry::Cylinder {
            radius,
            half_length,
        } => DVec3::new(radius, radius, half_length),
        ShapeGeometry::Capsule {
            radius,
            half_length,
        } => DVec3::new(radius, radius, half_length + radius),
        ShapeGeometry::Sphere { radius } => DVec3::splat(radius),
    };
    let mut out = Vec::with_capacity(8);
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                let corner = DVec3::new(sx * half.x, sy * half.y, sz * half.z);
                out.push(s.pose_link_shape.transform_point3(corner));
            }
        }
    }
    out
}

/// Axial segments of the cylinders that replace a link-4 shape not symmetric about the
/// joint-4 axis.
const SWEPT_SEGMENTS: usize = 6;

/// Cylinders about `axis` (unit, through the link frame's origin) whose union contains the
/// solid of revolution of the convex hull of `points` about that axis: the hull's axial extent
/// cut into [`SWEPT_SEGMENTS`] slabs, each slab's cylinder as wide as the hull's largest
/// distance from the axis within the slab. The distance is convex, so over the hull ∩ slab
/// polytope it peaks at a vertex: a hull point inside the slab or a hull edge crossing a slab
/// plane. Every segment between two points lies in the hull and crossing points of all of
/// them include the edges', so their largest distance bounds the slab's. As parry shapes
/// (cylinders along their y axis) with link ← shape.
fn swept_about_axis(points: &[DVec3], axis: DVec3) -> Vec<(SharedShape, Pose)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in points {
        lo = lo.min(p.dot(axis));
        hi = hi.max(p.dot(axis));
    }
    if points.is_empty() || lo.is_nan() || hi.is_nan() {
        return Vec::new();
    }
    let n = if hi - lo > 1e-6 { SWEPT_SEGMENTS } else { 1 };
    let step = (hi - lo) / n as f64;
    let plane = |k: usize| if k == n { hi } else { lo + step * k as f64 };
    let mut radius = vec![0.0f64; n];
    // Slab k spans [plane(k), plane(k + 1)]; a point on a plane counts for both slabs.
    let slabs_of = |t: f64| {
        let k = (((t - lo) / step.max(1e-300)).floor().max(0.0) as usize).min(n - 1);
        let mut ks = vec![k];
        if k > 0 && (t - plane(k)).abs() <= 1e-12 {
            ks.push(k - 1);
        }
        if k + 1 < n && (t - plane(k + 1)).abs() <= 1e-12 {
            ks.push(k + 1);
        }
        ks
    };
    for p in points {
        let d = distance_to_axis(*p, axis);
        for k in slabs_of(p.dot(axis)) {
            radius[k] = radius[k].max(d);
        }
    }
    // Crossings of the inner planes by segments between hull points.
    for (a_index, a) in points.iter().enumerate() {
        let ta = a.dot(axis);
        for b in &points[a_index + 1..] {
            let tb = b.dot(axis);
            for k in 1..n {
                let t = plane(k);
                if (ta - t) * (tb - t) < 0.0 {
                    let c = *a + (*b - *a) * ((t - ta) / (tb - ta));
                    let d = distance_to_axis(c, axis);
                    radius[k - 1] = radius[k - 1].max(d);
                    radius[k] = radius[k].max(d);
                }
            }
        }
    }
    let rotation = glam::DQuat::from_rotation_arc(DVec3::Y, axis);
    (0..n)
        .map(|k| {
            let (t0, t1) = (plane(k), plane(k + 1));
            let pose = Pose::from_parts(axis * (0.5 * (t0 + t1)), rotation);
            let half = (0.5 * (t1 - t0)).max(1e-9);
            (SharedShape::cylinder(half, radius[k].max(1e-9)), pose)
        })
        .collect()
}

/// Whether a URDF shape is invariant under rotation about the axis through the origin.
fn symmetric_about(geometry: ShapeGeometry, pose_link_shape: &DAffine3, axis: DVec3) -> bool {
    let centre = pose_link_shape.translation;
    let on_axis = distance_to_axis(centre, axis) < 1e-9;
    match geometry {
        ShapeGeometry::Sphere { .. } => on_axis,
        ShapeGeometry::Cylinder { .. } | ShapeGeometry::Capsule { .. } => {
            let z = pose_link_shape.matrix3.z_axis.normalize();
            on_axis && z.cross(axis).length() < 1e-9
        }
        ShapeGeometry::Box { .. } => false,
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    fn puma() -> Robot {
        Robot::from_urdf_file(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/robots/puma560.urdf"
        ))
        .unwrap()
    }

    #[test]
    fn displacement_bound_holds() {
        let robot = puma();
        let arm = ArmModel::new(&robot).unwrap();
        let q = [0.3, 0.8, -1.2];
        let dq = [0.02, -0.03, 0.025];
        let q2 = [q[0] + dq[0], q[1] + dq[1], q[2] + dq[2]];
        let (a, b) = (arm.link_poses(q), arm.link_poses(q2));
        for s in &arm.shapes {
            let bound = arm.displacement_bound(s.link, dq.map(f64::abs));
            let sphere = s.shape.compute_local_bounding_sphere();
            // Points of the shape's bounding box corners (all within the shape's sphere).
            for corner in 0..8 {
                let d = DVec3::new(
                    if corner & 1 == 0 { -1.0 } else { 1.0 },
                    if corner & 2 == 0 { -1.0 } else { 1.0 },
                    if corner & 4 == 0 { -1.0 } else { 1.0 },
                ) * sphere.radius()
                    / 3f64.sqrt();
                let local = s.pose_link_shape * (sphere.center() + d);
                let pa = a[s.link].transform_point3(local);
                let pb = b[s.link].transform_point3(local);
                assert!((pa - pb).length() <= bound + 1e-12, "link {}", s.link);
            }
        }
    }

    #[test]
    fn shape_margin_bounds_box_motion() {
        let robot = puma();
        let arm = ArmModel::new(&robot).unwrap();
        let mut state = 99u64;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..300 {
            let q: [f64; 3] = std::array::from_fn(|_| (rnd() - 0.5) * 4.0);
            let half: [f64; 3] = std::array::from_fn(|_| rnd() * 0.05);
            let planar = rnd() < 0.5;
            let sign = arm.sum_sign.unwrap();
            let q2: [f64; 3] = if planar {
                let d1 = (2.0 * rnd() - 1.0) * half[0];
                let d2 = (2.0 * rnd() - 1.0) * half[1];
                let ds = (2.0 * rnd() - 1.0) * half[2];
                // s = q2 + σ q3 changes by ds.
                [q[0] + d1, q[1] + d2, q[2] + sign * (ds - d2)]
            } else {
                std::array::from_fn(|i| q[i] + (2.0 * rnd() - 1.0) * half[i])
            };
            let (a, b) = (arm.link_poses(q), arm.link_poses(q2));
            let box_half = if planar {
                BoxHalf::Planar {
                    h1: half[0],
                    h2: half[1],
                    hs: half[2],
                }
            } else {
                BoxHalf::Axis(half)
            };
            for s in &arm.shapes {
                let bound = arm.shape_margin(s, &a, box_half);
                for corner in 0..8 {
                    let d = DVec3::new(
                        if corner & 1 == 0 { -1.0 } else { 1.0 },
                        if corner & 2 == 0 { -1.0 } else { 1.0 },
                        if corner & 4 == 0 { -1.0 } else { 1.0 },
                    ) * s.sphere_radius
                        / 3f64.sqrt();
                    let local = s.sphere_centre + d;
                    let moved = (a[s.link].transform_point3(local)
                        - b[s.link].transform_point3(local))
                    .length();
                    assert!(
                        moved <= bound + 1e-12,
                        "link {} moved {moved} > {bound}",
                        s.link
                    );
                }
            }
        }
    }

    #[test]
    fn puma_link4_is_symmetric() {
        let arm = ArmModel::new(&puma()).unwrap();
        assert_eq!(arm.sum_sign, Some(1.0));
        assert_eq!(arm.shapes.iter().filter(|s| s.link == 4).count(), 1);
        // The PUMA's forearm is symmetric about the joint-4 axis: kept as it is.
        let forearm = arm.shapes.iter().find(|s| s.link == 4).unwrap();
        let original = &robot_link4(&puma())[0];
        assert_eq!(forearm.pose_link_shape, original.parry_pose_link_shape());
    }

    fn robot_link4(robot: &Robot) -> Vec<handey_kinematics::LinkShape> {
        robot.link_collision_shapes()[4].clone()
    }

    /// A vendor-style package arm whose forearm mesh is off the joint-4 axis: the replacing
    /// cylinder holds every hull vertex of the mesh at every joint-4 angle, and is no wider
    /// than the vertices' largest distance from the axis.
    #[test]
    fn the_swept_forearm_holds_the_mesh_at_every_joint_4_angle() {
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/robots");
        let spec = handey_kinematics::RobotSpec {
            urdf: format!("{root}/mesh-arm/urdf/mesh_arm.urdf").into(),
            options: handey_kinematics::UrdfOptions {
                package_path: vec![root.into()],
                ros_package_path: None,
                tip_link: None,
                lock: None,
            },
            opw: handey_kinematics::OpwSource::Derived,
        };
        let robot = Robot::load(&spec).unwrap();
        let arm = ArmModel::new(&robot).unwrap();
        let zero = robot.link_poses(&[0.0; 6]);
        let axes = robot.chain().joint_axes(&[0.0; 6]);
        let axis = zero[4].inverse().transform_vector3(axes[3].1).normalize();
        let originals = robot_link4(&robot);
        let swept: Vec<&ArmShape> = arm.shapes.iter().filter(|s| s.link == 4).collect();
        let mut off_axis = 0;
        for o in &originals {
            let points = link_frame_points(o);
            off_axis += usize::from(!symmetric_about(o.geometry, &o.pose_link_shape, axis));
            // Points of the hull: its vertices and random convex combinations of them.
            let mut rng = 0x1234_5678_u64;
            let mut next = move || {
                rng = rng.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
                (rng >> 11) as f64 / (1u64 << 53) as f64
            };
            let mut inside: Vec<DVec3> = points.clone();
            for _ in 0..200 {
                let w: Vec<f64> = points.iter().map(|_| next().powi(8)).collect();
                let total: f64 = w.iter().sum();
                inside.push(points.iter().zip(&w).map(|(p, w)| *p * (*w / total)).sum());
            }
            for k in 0..64 {
                let angle = std::f64::consts::TAU * f64::from(k) / 64.0;
                let turn = DAffine3::from_axis_angle(axis, angle);
                for p in &inside {
                    let q = turn.transform_point3(*p);
                    // 1 µm: the hull's own rounding.
                    let d = swept
                        .iter()
                        .map(|s| s.shape.distance_to_point(&s.pose_link_shape, q, true))
                        .fold(f64::INFINITY, f64::min);
                    assert!(d <= 1e-6, "point {q} at {angle} rad outside by {d}");
                }
            }
        }
        // Cut into slabs: tighter than one cylinder as wide as the widest point.
        assert!(swept.len() > originals.len());
        assert!(
            off_axis > 0,
            "the fixture's forearm is expected off the axis"
        );
    }
}
