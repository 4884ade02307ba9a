//! Projection of obstacles into the grasp plane per gripper part, as scan-line regions (the
//! paper's "Outline of the approach", steps 2–3, Figures 8–10).
//!
//! For a feature pair's grasp plane, [`project`] returns a [`GraspPlaneProjection`]: one
//! [`Frame`](handey_scanline::Frame) (the window) and, separately at pickup and at putdown
//! ([`PhaseObstacles`]), the obstacle region of each gripper part: the conservative projection of
//! every solid (other objects, the table and the part itself) intersected with the slab the part
//! sweeps along the normal ([`part_slab`]). It also holds the grasp features ([`FeatureRegions`])
//! and the candidate grasp, approach and departure points. [`part_polygon`] gives each part's
//! footprint for the C-space.
//!
//! The geometric core is independent of scene types: [`SlabProjector`] / [`project_solid`] take a
//! closed triangle mesh in grasp coordinates and a [`Slab`], and mark every cell the projection
//! of (solid ∩ slab) touches — exact for non-convex solids, caps included. [`project_phase`]
//! does all parts of one phase for borrowed [`PlacedSolid`]s.
//!
//! ```
//! use glam::DVec3;
//! use handey_projection::{Slab, project_solid};
//! use handey_scanline::Frame;
//! // A 10 × 6 cm box spanning the slab: only its cap lies in the slab, and it projects to the
//! // cells it touches.
//! let (lo, hi) = (DVec3::new(0.013, 0.021, -1.0), DVec3::new(0.113, 0.081, 1.0));
//! let v: Vec<DVec3> = (0..8)
//!     .map(|k| DVec3::new(if k & 1 == 0 { lo.x } else { hi.x },
//!                         if k & 2 == 0 { lo.y } else { hi.y },
//!                         if k & 4 == 0 { lo.z } else { hi.z }))
//!     .collect();
//! let t = [[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4],
//!          [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]];
//! let frame = Frame::new([0.0, 0.0], 0.01, 20, 20)?; // 1 cm cells
//! let region = project_solid(&v, &t, Slab::new(-0.02, 0.02), &frame)?;
//! assert_eq!(region.area(), 11 * 7); // x cells 1..=11, y cells 2..=8
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod candidates;
mod error;
mod grid;
mod gripper;
mod phase;
mod project;
#[cfg(test)]
mod reference_tests;
mod solid;
mod window;

pub use candidates::{
    FeatureRegions, approach_candidates, grasp_candidates, grasp_candidates_touching,
    is_point_feature, point_feature_segment, point_in_ring, segment_box_distance, segment_cells,
};
pub use error::ProjectionError;
pub use gripper::{part_polygon, part_slab};
pub use phase::{PlacedSolid, project_phase};
pub use project::{
    GraspPlaneProjection, PhaseObstacles, ProjectionOptions, gripper_reach, project, project_with,
};
pub use solid::{ProjectionStats, Slab, SlabProjector, project_solid};
pub use window::{WindowSpec, window_frame};
