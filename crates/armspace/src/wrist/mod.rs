//! The wrist plane and the arm constraint: wrist circles of the legal joint regions
//! intersected with the wrist plane, turned into forbidden reference points per θ slice.
//!
//! The types and [`ArmSpace`] here; the wrist cells (geometry, the one memo of their
//! legality and refinement, the cell test) in `cells.rs`, the swept wrist disk per θ slice in
//! `slice.rs`, the on-demand form in `lazy.rs`.

use glam::{DAffine3, DVec3};
use handey_kinematics::{Branch, Robot};
use handey_scanline::{Frame, Region};

use crate::error::{ArmspaceError, Result};
use crate::joint_regions::{JointRegions, JointResolution};
use handey_kinematics::ArmBranch;
#[cfg(doc)]
use handey_scanline::{CspaceSlice, Shape};
use handey_world::World;

mod cells;
mod lazy;
mod slice;

pub use lazy::LazyWristPlane;
use slice::{check_theta, slice_forbidden, slice_shape, wrist_disk};

/// Resolution of an [`ArmSpace`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmResolution {
    /// Joint-space cells of the [`JointRegions`].
    pub joints: JointResolution,
    /// Side of the wrist-plane cells before refinement, metres, rounded down to `2^m` (at least
    /// 1) grasp-plane frame cells.
    pub wrist_cell: f64,
    /// Largest change of any of joints 1–3 (radians) across one wrist-plane cell; cells with a
    /// larger change are near a singular configuration and are marked illegal.
    pub max_joint_span: f64,
    /// When the joint-grid boxes covering a wrist cell are not all legal, also test the wrist
    /// cell's own joint box directly ([`JointRegions::box_free`]: tighter, not cached); the
    /// cell is legal if either test passes.
    pub refine: bool,
    /// Levels of boundary refinement: after the wrist cells of `wrist_cell`, illegal cells next
    /// to legal ones are split into four and tested again, this many times (down to single
    /// frame cells at most).
    pub refine_levels: u32,
}

impl Default for ArmResolution {
    /// 2° joint cells, 8 mm wrist cells refined twice at the boundary (2 mm at a 2 mm frame),
    /// 0.35 rad largest joint span per wrist cell, direct box tests on.
    fn default() -> Self {
        Self {
            joints: JointResolution::default(),
            wrist_cell: 0.008,
            max_joint_span: 0.35,
            refine: true,
            refine_levels: 2,
        }
    }
}

/// The wrist centre in the gripper frame for a robot and a tool transform flange ← gripper:
/// `pose_flange_gripper⁻¹ · (0, 0, −c4)` (the wrist centre lies `c4` behind the flange on its
/// z axis). For a centred tool it is `(0, 0, −(flange_offset + c4))`.
///
/// # Errors
/// [`ArmspaceError::NeedsOpw`](crate::ArmspaceError::NeedsOpw) for an arm without a spherical
/// wrist.
pub fn gripper_wrist_offset(robot: &Robot, pose_flange_gripper: &DAffine3) -> crate::Result<DVec3> {
    let c4 = crate::arm::opw_c4(robot)?;
    Ok(pose_flange_gripper
        .inverse()
        .transform_point3(DVec3::new(0.0, 0.0, -c4)))
}

/// `n` equal θ slices covering `[0, 2π)`: slice `k` is `[2πk/n, 2π(k+1)/n]`.
pub fn uniform_theta_slices(n: usize) -> Vec<(f64, f64)> {
    let step = std::f64::consts::TAU / n.max(1) as f64;
    (0..n)
        .map(|k| (k as f64 * step, (k + 1) as f64 * step))
        .collect()
}

/// The wrist plane of one grasp frame: per arm branch, the wrist-centre positions reachable
/// without arm collision (the wrist circles of the legal joint regions intersected with the
/// plane), as regions on an extended copy of the grasp-plane frame.
///
/// The wrist plane is the grasp plane shifted by [`n_offset`](Self::n_offset) along `n`; its
/// points are given in grasp-plane coordinates. A frame cell is in
/// [`wrist_ok`](Self::wrist_ok) only when the whole wrist cell containing it (of
/// [`cells_per_wrist_cell`](Self::cells_per_wrist_cell) frame cells, or smaller after
/// refinement) is reachable in that branch with legal joint boxes covering the cell's joint
/// range (see [`ArmSpace::wrist_plane`]).
#[derive(Clone, Debug)]
pub struct WristPlane {
    /// The extended frame: the grasp-plane frame grown by [`margin`](Self::margin) cells on
    /// every side.
    pub frame: Frame,
    /// Cells added on each side of the grasp-plane frame.
    pub margin: u32,
    /// Offset of the wrist plane from the grasp plane along `n`, metres.
    pub n_offset: f64,
    /// In-plane offset from the reference point to the wrist centre at θ = 0, metres
    /// (rotating with θ).
    pub d0: [f64; 2],
    /// Side of the wrist-plane cells before refinement, in frame cells.
    pub cells_per_wrist_cell: u32,
    wrist_ok: [Region; 4],
}

impl WristPlane {
    /// The legal wrist positions of an arm branch (a region on [`frame`](Self::frame)).
    pub fn wrist_ok(&self, arm: ArmBranch) -> &Region {
        // Safe: ArmBranch indices are 0..4.
        &self.wrist_ok[arm.index() & 3]
    }
}

/// The arm constraint of one grasp frame at one phase: per θ slice and arm branch, the
/// **forbidden** reference points (set cells), on the grasp-plane frame, ready to be added to
/// the C-space obstacles like any gripper obstacle.
///
/// Conservative: a reference point in a cell that is *not* set, with any θ in the slice, has its
/// wrist centre in a legal wrist cell, so joints 1–3 of that branch reach it within limits with
/// links 1–4 collision-free. Set cells may still be legal (resolution losses; see the notes).
#[derive(Clone, Debug)]
pub struct ArmConstraint {
    /// The grasp-plane frame.
    pub frame: Frame,
    /// The θ slices `(θ0, θ1)`, radians.
    pub theta_slices: Vec<(f64, f64)>,
    /// The wrist plane the constraint was made from.
    pub wrist: WristPlane,
    slices: Vec<[Region; 4]>,
}

impl ArmConstraint {
    /// Number of θ slices.
    pub fn num_slices(&self) -> usize {
        self.slices.len()
    }

    /// Forbidden reference points of slice `k` for a full IK branch (the wrist flip does not
    /// matter: branches `2a` and `2a + 1` share arm branch `a`). `None` if `k` is out of range.
    pub fn forbidden(&self, k: usize, branch: Branch) -> Option<&Region> {
        self.forbidden_arm(k, ArmBranch::of(branch))
    }

    /// Forbidden reference points of slice `k` for an arm branch.
    pub fn forbidden_arm(&self, k: usize, arm: ArmBranch) -> Option<&Region> {
        self.slices.get(k).and_then(|s| s.get(arm.index()))
    }
}

/// Work counters of one [`ArmSpace::wrist_plane`] (or [`ArmSpace::arm_constraint`]) call.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ArmStats {
    /// Wrist-plane cells evaluated (all refinement levels), summed over branches.
    pub wrist_cells: u64,
    /// Wrist-plane cells found legal, summed over branches.
    pub wrist_cells_legal: u64,
    /// Interval position-IK evaluations (one per wrist cell tested).
    pub ik_solves: u64,
}

/// Source of [`ArmSpace`] ids.
static NEXT_ARM_SPACE_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

/// Arm collisions for one phase: the [`JointRegions`] of the phase's obstacles and the
/// mapping of grasp frames' wrist planes into them.
#[derive(Clone)]
pub struct ArmSpace {
    regions: JointRegions,
    pose_base_world: DAffine3,
    resolution: ArmResolution,
    stats: ArmStats,
    /// Identifies the arm space to its [`LazyWristPlane`]s (clones share it).
    id: u64,
}

impl std::fmt::Debug for ArmSpace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ArmSpace")
            .field("regions", &self.regions)
            .field("resolution", &self.resolution)
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

impl ArmSpace {
    /// Arm space of `robot` (base at `pose_world_base`) among `obstacles`.
    ///
    /// # Errors
    /// As [`JointRegions::new`], plus [`ArmspaceError::InvalidResolution`] for a wrist cell that
    /// is not finite and positive or a joint span outside `(0, π]`.
    pub fn new(
        robot: &Robot,
        pose_world_base: DAffine3,
        world: &World,
        resolution: ArmResolution,
    ) -> Result<Self> {
        if !(resolution.wrist_cell.is_finite() && resolution.wrist_cell > 0.0) {
            return Err(ArmspaceError::InvalidResolution {
                field: "wrist_cell",
                value: resolution.wrist_cell,
            });
        }
        let span = resolution.max_joint_span;
        if !(span.is_finite() && span > 0.0 && span <= std::f64::consts::PI) {
            return Err(ArmspaceError::InvalidResolution {
                field: "max_joint_span",
                value: span,
            });
        }
        let regions = JointRegions::new(robot, &pose_world_base, world, resolution.joints)?;
        Ok(Self {
            regions,
            pose_base_world: pose_world_base.inverse(),
            resolution,
            stats: ArmStats::default(),
            id: NEXT_ARM_SPACE_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
        })
    }

    /// The joint regions (filled so far).
    pub fn joint_regions(&self) -> &JointRegions {
        &self.regions
    }

    /// The joint regions, mutably (to fill more cells).
    pub fn joint_regions_mut(&mut self) -> &mut JointRegions {
        &mut self.regions
    }

    /// Counters of the last [`wrist_plane`](Self::wrist_plane) call.
    pub fn stats(&self) -> ArmStats {
        self.stats
    }

    /// The wrist plane of a grasp frame (world ← grasp `pose_world_grasp`) for the reference
    /// points of `frame` (grasp-plane coordinates) and the wrist centre at `p_gripper_wrist` in
    /// the gripper frame (see [`gripper_wrist_offset`]).
    ///
    /// Method: the extended frame is tiled with wrist cells of `k = 2^m` frame cells
    /// ([`ArmResolution::wrist_cell`]). For each wrist cell the closed-form position IK of
    /// joints 1–3 ([`JointRegions::wrist_ik`]) is solved at its 9 half-cell lattice points
    /// (corners, edge midpoints, centre; shared between cells). Per arm branch, the cell is
    /// legal when all 9 points have a solution of that branch, the sampled joint ranges
    /// (unwrapped, padded by 25% of their width plus a curvature allowance of 50 rad/m² ×
    /// (side/2)², which covers second derivatives up to 200 rad/m² between the samples) are
    /// below `max_joint_span`, and
    /// either every joint box of the grid meeting the padded range is legal
    /// ([`JointRegions::range_legal`], lazily filled and cached) or, with
    /// [`ArmResolution::refine`], the padded range itself passes
    /// [`JointRegions::box_free_with_arm_angle`]. Each wrist point lies on the wrist circle of
    /// exactly its (q1, q2), so this intersects the wrist circles of the legal regions with the
    /// plane. Then, [`ArmResolution::refine_levels`] times, every cell that is illegal after the
    /// previous level while a cell of the same size within 2 cells of it (its 24 neighbours) is
    /// legal (a band along the boundary of `wrist_ok` as it was after the previous level) is
    /// split into four cells tested the same way. (Each cell's result depends only on its neighbourhood, not on an evaluation order:
    /// [`ArmSpace::lazy_wrist_plane`] evaluates the same cells on demand.)
    ///
    /// Conservative (every point of a legal cell is reachable in its branch, within the joint
    /// 1–3 limits, with links 1–4 collision-free) where the IK map over a cell stays within its
    /// padded sampled range: true for smooth maps over small cells, away from singular
    /// configurations, which the span limit rejects. The tests check it against exact IK and
    /// exact collision tests at random points.
    ///
    /// # Errors
    /// [`ArmspaceError::NonFinite`] for a non-finite pose or offset,
    /// [`ArmspaceError::Scanline`] if the extended frame is too large,
    /// [`ArmspaceError::WristPlaneTooLarge`] if it is too large to evaluate whole (about 4000
    /// cells a side; [`lazy_wrist_plane`](Self::lazy_wrist_plane) has no such limit),
    /// [`ArmspaceError::WristMemoTooLarge`].
    pub fn wrist_plane(
        &mut self,
        pose_world_grasp: &DAffine3,
        frame: &Frame,
        p_gripper_wrist: DVec3,
    ) -> Result<WristPlane> {
        let mut cells = self.wrist_cells(pose_world_grasp, frame, p_gripper_wrist)?;
        let ext = cells.frame;
        let nodes = (2 * u64::from(ext.width) + 1) * (2 * u64::from(ext.height) + 1);
        if nodes > cells::MAX_EAGER_LATTICE_NODES {
            return Err(ArmspaceError::WristPlaneTooLarge {
                width: ext.width,
                height: ext.height,
                cell: frame.cell,
            });
        }
        let full = Region::full(cells.frame.width, cells.frame.height);
        cells.ensure(&mut self.regions, 0b1111, &full);
        self.stats = cells.stats();
        let wrist_ok: [Region; 4] = std::array::from_fn(|a| cells.legal_region(a, &full));
        Ok(WristPlane {
            frame: cells.frame,
            margin: cells.margin,
            n_offset: cells.n_offset,
            d0: cells.d0,
            cells_per_wrist_cell: cells.k,
            wrist_ok,
        })
    }

    /// The arm constraint of a grasp frame for every θ slice (see [`ArmConstraint`]).
    ///
    /// Per slice `[θ0, θ1]`, the wrist of a reference point `p` sweeps the arc
    /// `p + R(θ)·d0`. A reference cell is forbidden when the arc of a disk of radius `h/√2`
    /// (the reference cell's circumcircle) around the wrist, swept over the slice
    /// ([`Shape::swept`], conservative), meets a cell outside `wrist_ok`: the C-space
    /// obstacle of that shape among the complement of `wrist_ok` on the extended frame, read
    /// on the grasp-plane frame. The extended frame is larger than the swept shape's reach, so
    /// no shape cell of a grasp-plane reference cell falls outside it (outside would count as
    /// free in [`CspaceSlice`]).
    ///
    /// # Errors
    /// As [`wrist_plane`](Self::wrist_plane), plus [`ArmspaceError::InvalidThetaSlice`].
    pub fn arm_constraint(
        &mut self,
        pose_world_grasp: &DAffine3,
        frame: &Frame,
        p_gripper_wrist: DVec3,
        theta_slices: &[(f64, f64)],
    ) -> Result<ArmConstraint> {
        for (index, &theta) in theta_slices.iter().enumerate() {
            check_theta(index, theta)?;
        }
        let wrist = self.wrist_plane(pose_world_grasp, frame, p_gripper_wrist)?;
        let h = frame.cell;
        let bad: [Region; 4] = std::array::from_fn(|a| {
            wrist.wrist_ok.get(a).map_or_else(
                || Region::full(wrist.frame.width, wrist.frame.height),
                Region::complement,
            )
        });
        let disk = wrist_disk(wrist.d0, h);
        let mut slices = Vec::with_capacity(theta_slices.len());
        for &theta in theta_slices {
            let shape = slice_shape(&disk, theta, h, wrist.margin)?;
            let forbidden: [Region; 4] = std::array::from_fn(|a| match (&shape, bad.get(a)) {
                (Some(shape), Some(bad)) => slice_forbidden(bad, shape, frame),
                _ => Region::full(frame.width, frame.height),
            });
            slices.push(forbidden);
        }
        Ok(ArmConstraint {
            frame: *frame,
            theta_slices: theta_slices.to_vec(),
            wrist,
            slices,
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn uniform_slices_cover_the_turn() {
        let s = uniform_theta_slices(16);
        assert_eq!(s.len(), 16);
        assert_eq!(s[0].0, 0.0);
        assert!((s[15].1 - std::f64::consts::TAU).abs() < 1e-12);
        assert!(s.windows(2).all(|p| p[0].1 == p[1].0));
    }
}
