//! One phase (pickup or putdown): every obstacle solid projected into every gripper part's slab.

use glam::{DAffine3, DVec3};
use handey_scanline::{Frame, Region};

use crate::error::ProjectionError;
use crate::grid::Grid;
use crate::solid::{ProjectionStats, Slab, SlabProjector, z_range};

/// A closed polyhedral solid placed in the world, borrowed: vertices in its own frame, triangles
/// indexing them, and its pose world ← solid.
#[derive(Clone, Copy, Debug)]
pub struct PlacedSolid<'a> {
    /// Name for error messages.
    pub name: &'a str,
    /// Vertices in the solid's own frame (metres).
    pub vertices: &'a [DVec3],
    /// Triangles of the closed boundary, indexing `vertices`.
    pub triangles: &'a [[u32; 3]],
    /// Pose world ← solid.
    pub pose_world_solid: DAffine3,
}

/// The obstacle regions of one phase for the slabs `slabs` (one per gripper part, in
/// `GripperPart::ALL` order): each region is the conservative projection of
/// `⋃ (solid ∩ slab)` over `solids`, in grasp-plane cells of `frame`.
///
/// `pose_grasp_world` maps world coordinates into the grasp frame of this phase (`z` = the
/// grasp-plane normal `n`). Each solid's vertices are transformed once and reused for every slab.
///
/// # Errors
/// [`ProjectionError::Solid`] naming the solid if its triangles index past its vertices.
pub fn project_phase(
    solids: &[PlacedSolid<'_>],
    pose_grasp_world: &DAffine3,
    slabs: &[Slab; 4],
    frame: &Frame,
) -> Result<([Region; 4], ProjectionStats), ProjectionError> {
    let grid = Grid::from_frame(frame);
    let mut projectors = slabs.map(|slab| SlabProjector::on_grid(grid, slab));
    let mut vertices_grasp: Vec<DVec3> = Vec::new();
    for solid in solids {
        let pose_grasp_solid = *pose_grasp_world * solid.pose_world_solid;
        vertices_grasp.clear();
        vertices_grasp.extend(
            solid
                .vertices
                .iter()
                .map(|v| pose_grasp_solid.transform_point3(*v)),
        );
        let range = z_range(&vertices_grasp);
        for projector in &mut projectors {
            projector
                .add_solid_with_range(&vertices_grasp, solid.triangles, range)
                .map_err(|source| ProjectionError::Solid {
                    object: solid.name.to_owned(),
                    source: Box::new(source),
                })?;
        }
    }
    let mut stats = ProjectionStats::default();
    let regions = projectors.map(|p| {
        let (region, s) = p.finish();
        stats.accumulate(&s);
        region
    });
    Ok((regions, stats))
}
