//! The arm constraint of one grasp frame evaluated on demand, per θ slice, arm branch and
//! mask of reference cells.

use glam::{DAffine3, DVec3};
use handey_kinematics::{ArmBranch, Branch};
use handey_scanline::{CspaceSlice, Frame, Polygon, Region, Shape};

use super::cells::WristCells;
use super::slice::{check_theta, slice_forbidden, slice_shape, wrist_disk};
#[cfg(doc)]
use super::{ArmConstraint, WristPlane};
use super::{ArmSpace, ArmStats};
use crate::error::{ArmspaceError, Result};

impl ArmSpace {
    /// The lazy form of [`arm_constraint`](Self::arm_constraint) for one grasp frame (same
    /// arguments as [`wrist_plane`](Self::wrist_plane)): cheap, no wrist cell is evaluated
    /// until [`LazyWristPlane::forbidden`] asks for the reference cells of a mask.
    ///
    /// Any frame the scan-line rasters accept works here at any cell, down to the scenes'
    /// finest (0.1 mm): nothing is held per frame cell, only a memo per wrist cell
    /// ([`ArmspaceError::WristMemoTooLarge`] past 128 MiB of it).
    ///
    /// # Errors
    /// [`ArmspaceError::NonFinite`], [`ArmspaceError::Scanline`],
    /// [`ArmspaceError::WristMemoTooLarge`] (as [`wrist_plane`](Self::wrist_plane), without
    /// its limit on evaluating the whole plane).
    pub fn lazy_wrist_plane(
        &self,
        pose_world_grasp: &DAffine3,
        frame: &Frame,
        p_gripper_wrist: DVec3,
    ) -> Result<LazyWristPlane> {
        let cells = self.wrist_cells(pose_world_grasp, frame, p_gripper_wrist)?;
        Ok(LazyWristPlane {
            frame: *frame,
            disk: wrist_disk(cells.d0, frame.cell),
            cells,
            space_id: self.id,
            shapes: Vec::new(),
            last_needed: None,
        })
    }
}

/// The arm constraint of one grasp frame evaluated on demand: per θ slice, arm branch and mask
/// of reference cells, exactly the cells of [`ArmSpace::arm_constraint`]'s
/// [`forbidden`](ArmConstraint::forbidden) within the mask, evaluating only the wrist cells
/// the mask's swept wrist disks can touch. Wrist-cell legality (all refinement levels) is
/// cached per arm branch across calls, so the answers do not depend on the call order.
///
/// Made by [`ArmSpace::lazy_wrist_plane`]; query it with that same [`ArmSpace`] (or a clone).
#[derive(Clone)]
pub struct LazyWristPlane {
    frame: Frame,
    disk: Polygon,
    cells: WristCells,
    space_id: u64,
    /// Swept shapes by θ slice (bit patterns of θ0, θ1): `None` = whole slice forbidden, else
    /// the shifted shape and its reflection.
    shapes: Vec<(ThetaKey, Option<(Shape, Shape)>)>,
    /// The last needed-wrist-cell region: θ slice, mask, region (branches of one slice
    /// usually share the mask).
    last_needed: Option<(ThetaKey, Region, Region)>,
}

/// A θ slice's bit patterns `(θ0, θ1)`, as a cache key.
type ThetaKey = (u64, u64);

impl std::fmt::Debug for LazyWristPlane {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LazyWristPlane")
            .field("frame", &self.frame)
            .field("wrist_frame", &self.cells.frame)
            .field("stats", &self.stats())
            .finish_non_exhaustive()
    }
}

impl LazyWristPlane {
    /// The grasp-plane frame (of the reference cells).
    pub fn frame(&self) -> &Frame {
        &self.frame
    }

    /// The extended frame of the wrist cells (as [`WristPlane::frame`]).
    pub fn wrist_frame(&self) -> &Frame {
        &self.cells.frame
    }

    /// Work done so far (cumulative over all calls): wrist cells evaluated, position-IK
    /// solves.
    pub fn stats(&self) -> ArmStats {
        self.cells.stats()
    }

    /// Forbidden reference points of the θ slice `theta = (θ0, θ1)` for a full IK branch (the
    /// wrist flip does not matter), among the cells of `mask`: a set cell is a forbidden
    /// reference point; cells outside `mask` are never set. Equal, cell for cell, to
    /// `arm_constraint(..).forbidden(k, branch) ∩ mask` for a slice `k` equal to `theta`.
    /// `mask` is read on [`frame`](Self::frame) (a mask of other dimensions is clipped or
    /// padded with unset cells).
    ///
    /// `space` must be the [`ArmSpace`] that made this plane (or a clone of it).
    ///
    /// # Errors
    /// [`ArmspaceError::InvalidThetaSlice`] for a non-finite or decreasing `theta`,
    /// [`ArmspaceError::ForeignArmSpace`] for another arm space, [`ArmspaceError::Scanline`]
    /// if the swept shape cannot be built.
    pub fn forbidden(
        &mut self,
        space: &mut ArmSpace,
        theta: (f64, f64),
        branch: Branch,
        mask: &Region,
    ) -> Result<Region> {
        self.forbidden_arm(space, theta, ArmBranch::of(branch), mask)
    }

    /// [`forbidden`](Self::forbidden) for an arm branch.
    ///
    /// # Errors
    /// As [`forbidden`](Self::forbidden).
    pub fn forbidden_arm(
        &mut self,
        space: &mut ArmSpace,
        theta: (f64, f64),
        arm: ArmBranch,
        mask: &Region,
    ) -> Result<Region> {
        check_theta(0, theta)?;
        if space.id != self.space_id {
            return Err(ArmspaceError::ForeignArmSpace {
                made_by: self.space_id,
                given: space.id,
            });
        }
        let (w, h) = (self.frame.width, self.frame.height);
        let resized;
        let mask = if mask.width() == w && mask.height() == h {
            mask
        } else {
            resized = mask.resized(w, h);
            &resized
        };
        if mask.is_empty() {
            return Ok(Region::empty(w, h));
        }
        let key = (theta.0.to_bits(), theta.1.to_bits());
        let slot = match self.shapes.iter().position(|(k, _)| *k == key) {
            Some(i) => i,
            None => {
                let shape = slice_shape(&self.disk, theta, self.frame.cell, self.cells.margin)?
                    .map(|s| {
                        let r = s.reflected();
                        (s, r)
                    });
                self.shapes.push((key, shape));
                self.shapes.len() - 1
            }
        };
        let Some((_, Some((shape, reflected)))) = self.shapes.get(slot) else {
            return Ok(mask.clone());
        };
        // The wrist cells the mask's reference cells read: p + q + margin for p in the mask, q
        // in the shape, i.e. the C-space obstacle of the reflected shape among the mask.
        let needed = match &self.last_needed {
            Some((k, m, needed)) if *k == key && m == mask => needed.clone(),
            _ => {
                let ext = self.cells.frame;
                let mut slice = CspaceSlice::new(ext.width, ext.height);
                slice.add_obstacle(mask, reflected);
                let needed = slice.finish();
                self.last_needed = Some((key, mask.clone(), needed.clone()));
                needed
            }
        };
        let a = arm.index() & 3;
        self.cells.ensure(&mut space.regions, 1 << a, &needed);
        // Illegal wrist cells among the needed ones: every cell a mask cell reads is there, so
        // the C-space op gives the eager answer on the mask.
        let bad = needed.difference(&self.cells.legal_region(a, &needed));
        Ok(slice_forbidden(&bad, shape, &self.frame).intersection(mask))
    }
}
