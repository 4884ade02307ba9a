//! The scene adapter: a feature pair's grasp-plane obstacles at pickup and putdown, and its
//! candidate grasp and approach/departure points.

use glam::{DAffine3, DVec2};
use handey_scanline::{Coverage, Frame, Polygon, Region, rasterize};
use handey_scene::{FeaturePair, Gripper, GripperPart, Polyhedron, Scene};

use crate::candidates::{
    FeatureRegions, approach_candidates, grasp_candidates, grasp_candidates_touching,
    point_feature_segment, segment_cells,
};
use crate::error::ProjectionError;
use crate::gripper::{part_index, part_slab};
use crate::phase::{PlacedSolid, project_phase};
use crate::solid::{ProjectionStats, Slab};
use crate::window::{WindowSpec, window_frame};

/// Tunables of [`project_with`]; [`Default`] gives the documented values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProjectionOptions {
    /// Margin of the window beyond the gripper's reach, in circumscribed finger radii (default
    /// 3: one radius keeps an approach point's finger circle off the features, two more leave
    /// room to choose it).
    pub margin_circumscribed_radii: f64,
    /// How far (metres) the fingers' slabs start beyond the grasp faces (default 1 µm): a
    /// finger touching its face is not in collision with it, nor with anything flush with the
    /// face plane, but anything protruding further is an obstacle.
    pub contact_tolerance: f64,
}

impl Default for ProjectionOptions {
    fn default() -> Self {
        Self {
            margin_circumscribed_radii: 3.0,
            contact_tolerance: 1e-6,
        }
    }
}

/// The obstacle regions of one phase, one per gripper part.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PhaseObstacles {
    /// Indexed in [`GripperPart::ALL`] order (`FingerPos`, `FingerNeg`, `Body`, `Flange`); use
    /// [`PhaseObstacles::part`].
    pub per_part: [Region; 4],
}

impl PhaseObstacles {
    /// The obstacles of `part`: the cells its footprint may not touch.
    pub fn part(&self, part: GripperPart) -> &Region {
        // part_index is < 4 for every part.
        &self.per_part[part_index(part)]
    }

    /// The union of both fingers' obstacles.
    pub fn fingers(&self) -> Region {
        self.part(GripperPart::FingerPos)
            .union(self.part(GripperPart::FingerNeg))
    }
}

/// Everything the planner needs from the grasp plane of one feature pair (paper, steps 2–3).
#[derive(Clone, Debug, PartialEq)]
pub struct GraspPlaneProjection {
    /// The window: the scan-line frame of every region here (grasp-plane metres → cells).
    pub frame: Frame,
    /// object ← grasp of the pair.
    pub pose_object_grasp: DAffine3,
    /// The slab `(z0, z1)` along `n` of each part, [`GripperPart::ALL`] order, as used (the
    /// fingers' slabs start `contact_tolerance` beyond the faces).
    pub slabs: [(f64, f64); 4],
    /// The grasp features rasterised at cell centres.
    pub features: FeatureRegions,
    /// Obstacles with the part at its pickup pose.
    pub pickup: PhaseObstacles,
    /// Obstacles with the part at its putdown pose (never merged with pickup).
    pub putdown: PhaseObstacles,
    /// Candidate grasp points (paper Figure 10a): cells every point of which has the inscribed
    /// finger circle inside both features (exact polygon geometry).
    pub grasp_candidates: Region,
    /// Candidate approach points (Figure 10b, pickup): cells every point of which has the
    /// circumscribed finger circle clear of the features and of the pickup finger obstacles.
    pub approach_candidates: Region,
    /// Candidate departure points (putdown): as `approach_candidates` with the putdown obstacles.
    pub departure_candidates: Region,
    /// Work counters over both phases.
    pub stats: ProjectionStats,
}

/// [`project_with`] with [`ProjectionOptions::default`].
///
/// # Errors
/// As [`project_with`].
pub fn project(scene: &Scene, pair: &FeaturePair) -> Result<GraspPlaneProjection, ProjectionError> {
    project_with(scene, pair, &ProjectionOptions::default())
}

/// Projects the scene's obstacles into the grasp plane of `pair`, per gripper part, separately
/// at pickup and at putdown, and computes the candidate regions.
///
/// Obstacles of a phase are every scene object (the table included) and the part itself at
/// that phase's pose; the grasp frame moves with the part (world ← grasp = world ← part ·
/// part ← grasp), so the window is the same for both phases. The window is the part's
/// projection onto the grasp plane grown by the gripper's reach (the farthest footprint point
/// from the reference point) plus [`ProjectionOptions::margin_circumscribed_radii`] circumscribed
/// finger radii, with the scene's resolution as cell size.
///
/// # Errors
/// [`ProjectionError::Window`] if the window cannot be built (e.g. too fine a resolution),
/// [`ProjectionError::Solid`] for a malformed mesh, [`ProjectionError::Feature`] if a face
/// polygon cannot be rasterised.
pub fn project_with(
    scene: &Scene,
    pair: &FeaturePair,
    options: &ProjectionOptions,
) -> Result<GraspPlaneProjection, ProjectionError> {
    let gripper = &scene.gripper;
    let pose_object_grasp = pair.frame.pose_object_grasp;
    let pose_grasp_object = pose_object_grasp.inverse();
    let part = &scene.part.solid;

    let (lo, hi) = part.vertices().iter().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(lo, hi), v| {
            let p = pose_grasp_object.transform_point3(*v).truncate();
            (lo.min(p), hi.max(p))
        },
    );
    let r_circ = gripper.circumscribed_radius();
    let spec = WindowSpec {
        cell: scene.resolution.cell,
        reach: gripper_reach(gripper),
        margin: options.margin_circumscribed_radii * r_circ,
    };
    let frame = window_frame(lo, hi, spec)?;

    let slabs = GripperPart::ALL.map(|p| {
        let (z0, z1) = part_slab(gripper, p, pair.distance);
        match p {
            GripperPart::FingerPos => (z0 + options.contact_tolerance, z1),
            GripperPart::FingerNeg => (z0, z1 - options.contact_tolerance),
            GripperPart::Body | GripperPart::Flange => (z0, z1),
        }
    });
    let slab_bounds = slabs.map(|(a, b)| Slab::new(a, b));

    // Triangles as u32 once, shell by shell (each shell is closed: its caps are filled on
    // their own, and the union of the shells is the solid); shared by both phases.
    let part_shells = shells_u32(part);
    let obstacle_shells: Vec<Vec<Vec<[u32; 3]>>> = scene
        .obstacles
        .iter()
        .map(|o| shells_u32(&o.solid))
        .collect();
    let mut stats = ProjectionStats::default();
    let mut phase = |pose_world_part: DAffine3| -> Result<PhaseObstacles, ProjectionError> {
        let mut solids: Vec<PlacedSolid<'_>> = Vec::new();
        for (o, shells) in scene.obstacles.iter().zip(&obstacle_shells) {
            for t in shells {
                solids.push(PlacedSolid {
                    name: &o.name,
                    vertices: o.solid.vertices(),
                    triangles: t,
                    pose_world_solid: o.pose_world_object.to_affine(),
                });
            }
        }
        for t in &part_shells {
            solids.push(PlacedSolid {
                name: &scene.part.name,
                vertices: part.vertices(),
                triangles: t,
                pose_world_solid: pose_world_part,
            });
        }
        let pose_grasp_world = (pose_world_part * pose_object_grasp).inverse();
        let (per_part, s) = project_phase(&solids, &pose_grasp_world, &slab_bounds, &frame)?;
        stats.accumulate(&s);
        Ok(PhaseObstacles { per_part })
    };
    let pickup = phase(scene.part.pickup.to_affine())?;
    let putdown = phase(scene.part.putdown.to_affine())?;

    // A face is the even-odd region of its rings (outer ring and holes).
    let face = |name: &'static str, rings: &[Vec<DVec2>]| -> Result<Region, ProjectionError> {
        let polygon = Polygon::new(
            rings
                .iter()
                .map(|r| r.iter().map(|p| [p.x, p.y]).collect())
                .collect(),
        );
        rasterize(&polygon, &frame, Coverage::CellCentre).map_err(|e| ProjectionError::Feature {
            face: name,
            reason: e.to_string(),
        })
    };
    // The second feature: a face, or an edge's segment or a vertex's point (face-edge and
    // face-vertex pairs), which covers the cells it meets.
    let point_feature = point_feature_segment(&pair.rings_b);
    let face_b = match point_feature {
        Some((p, q)) => segment_cells(&frame, p, q),
        None => face("face_b", &pair.rings_b)?,
    };
    let features = FeatureRegions::new(face("face_a", &pair.rings_a)?, face_b);
    let (a, b) = (&pair.rings_a, &pair.rings_b);
    let grasp = match point_feature {
        Some((p, q)) => grasp_candidates_touching(&frame, a, p, q, gripper.inscribed_radius()),
        None => grasp_candidates(&frame, a, b, gripper.inscribed_radius()),
    };
    let approach = approach_candidates(&frame, a, b, &pickup.fingers(), r_circ);
    let departure = approach_candidates(&frame, a, b, &putdown.fingers(), r_circ);

    Ok(GraspPlaneProjection {
        frame,
        pose_object_grasp,
        slabs,
        features,
        pickup,
        putdown,
        grasp_candidates: grasp,
        approach_candidates: approach,
        departure_candidates: departure,
        stats,
    })
}

/// Distance from the reference point to the farthest corner of the gripper's footprint
/// (fingers, body and flange at any θ): `hypot(l/2 + body.z + flange.z, max half width)`.
pub fn gripper_reach(gripper: &Gripper) -> f64 {
    let along = 0.5 * gripper.finger.length + gripper.body[2] + gripper.flange[2];
    let half_width = 0.5
        * gripper
            .finger
            .width
            .max(gripper.body[1])
            .max(gripper.flange[1]);
    along.hypot(half_width)
}

/// The polyhedron's closed shells, each as triangles with `u32` indices (vertex counts of scene
/// meshes are far below 2^32; larger indices saturate and are then reported as out of range by
/// the projector).
fn shells_u32(solid: &Polyhedron) -> Vec<Vec<[u32; 3]>> {
    (0..solid.shells().len())
        .map(|i| {
            solid
                .shell_triangles(i)
                .unwrap_or(&[])
                .iter()
                .map(|t| t.map(|i| u32::try_from(i).unwrap_or(u32::MAX)))
                .collect()
        })
        .collect()
}
