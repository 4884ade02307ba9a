//! The robot's constraints in the grasp plane: kinematic limits from the orientation-range
//! table and arm collisions from the wrist circles, per phase, θ slice and branch.

use glam::{DAffine3, DVec3};
use handey_kinematics::{Branch, GraspPlaneReach, Robot};
use handey_projection::GraspPlaneProjection;
use handey_scanline::{Frame, Region};
use handey_scene::Scene;

use crate::cspace::{BranchConstraint, GraspPlaneConstraints, slice_range};
use crate::error::PlannerError;
use crate::kinematic::{KinematicPhase, KinematicStats};
use crate::plan::ArmInputs;
use handey_world::Placement;

/// Side (cells) of the largest squares of the kinematic quadtree for which the table is
/// consulted before the interval IK (kept for compatibility: see `kinematic.rs`).
pub const KINEMATIC_TILE_CELLS: u32 = 16;

/// Kinematic and arm constraints of one feature pair for a 6-DOF arm (8 branches), computed
/// per phase on first use (a pair that fails on gripper collisions costs nothing here).
pub struct RobotConstraints<'s> {
    frame: Frame,
    num_slices: usize,
    pose_world_base: DAffine3,
    poses_world_grasp: [DAffine3; 2],
    robot: &'s Robot,
    pose_flange_gripper: DAffine3,
    table: Option<&'s handey_kinematics::Table>,
    kinematic: [Option<KinematicPhase<'s>>; 2],
    arm_spaces: Option<&'s mut [handey_armspace::ArmSpace; 2]>,
    /// The wrist centre in the gripper frame (`None` for an arm without a spherical wrist,
    /// which has no arm spaces).
    p_gripper_wrist: Option<DVec3>,
    /// Units left unsure without evaluating the interval IK (an arm without wrist circles,
    /// with arm collisions): forbidden in the rasters and decided by the search's exact
    /// probes.
    exact_only_units: u64,
    lazy: [Option<handey_armspace::LazyWristPlane>; 2],
    /// Per (phase, slice, arm branch): the mask cells asked so far and their forbidden cells.
    arm_cache: Vec<Option<(Region, Region)>>,
    /// Arm collisions asked for an arm without wrist circles (a UR or a Panda): every unit is
    /// unsure for the links, forbidden in the rasters and decided by the exact probes.
    links_unsure: bool,
    /// Units (cell × slice × branch) left unsure that way.
    links_unsure_units: u64,
    build_ms: f64,
}

impl std::fmt::Debug for RobotConstraints<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RobotConstraints")
            .field("frame", &self.frame)
            .field("num_slices", &self.num_slices)
            .finish_non_exhaustive()
    }
}

impl<'s> RobotConstraints<'s> {
    /// The constraints of `projection`'s window with the grasp frames world ← grasp at pickup
    /// and putdown; `arm_spaces` (pickup, putdown) adds the arm collisions. The kinematic
    /// constraint is exact at the planner's resolution (see `kinematic.rs`); the table, when
    /// given, only makes it faster.
    pub fn new(
        scene: &Scene,
        arm: &ArmInputs<'s>,
        projection: &GraspPlaneProjection,
        poses_world_grasp: [DAffine3; 2],
        num_slices: usize,
        arm_spaces: Option<&'s mut [handey_armspace::ArmSpace; 2]>,
    ) -> RobotConstraints<'s> {
        RobotConstraints {
            frame: projection.frame,
            num_slices,
            pose_world_base: scene.robot.base.to_affine(),
            poses_world_grasp,
            robot: arm.robot,
            pose_flange_gripper: scene.gripper.pose_flange_gripper(),
            table: arm.table,
            kinematic: [None, None],
            arm_spaces,
            p_gripper_wrist: handey_armspace::gripper_wrist_offset(
                arm.robot,
                &scene.gripper.pose_flange_gripper(),
            )
            .ok(),
            exact_only_units: 0,
            lazy: [None, None],
            arm_cache: vec![None; 2 * num_slices * 4],
            links_unsure: arm.arm_collisions && arm.robot.opw_parameters().is_none(),
            links_unsure_units: 0,
            build_ms: 0.0,
        }
    }

    /// Forbidden reference cells of slice `k`, branch `b`, among `mask`, from the lazily
    /// evaluated wrist plane of phase `pi` (built on first use).
    fn arm_masked(
        &mut self,
        pi: usize,
        k: usize,
        b: usize,
        mask: &Region,
    ) -> Result<Option<Region>, PlannerError> {
        if self.links_unsure {
            self.links_unsure_units += mask.area();
            return Ok(Some(mask.clone()));
        }
        let Some(spaces) = self.arm_spaces.as_deref_mut() else {
            return Ok(None);
        };
        let err = |e: handey_armspace::ArmspaceError| PlannerError::Armspace {
            what: "wrist plane",
            source: e,
        };
        let (Some(space), Some(pose), Some(slot)) = (
            spaces.get_mut(pi),
            self.poses_world_grasp.get(pi),
            self.lazy.get_mut(pi),
        ) else {
            return Err(PlannerError::Internal {
                what: "phase index",
            });
        };
        if slot.is_none() {
            let Some(p_gripper_wrist) = self.p_gripper_wrist else {
                return Err(PlannerError::Internal {
                    what: "arm spaces for an arm without a wrist centre",
                });
            };
            *slot = Some(
                space
                    .lazy_wrist_plane(pose, &self.frame, p_gripper_wrist)
                    .map_err(err)?,
            );
        }
        let Some(plane) = slot.as_mut() else {
            return Err(PlannerError::Internal {
                what: "wrist plane",
            });
        };
        let branch =
            u8::try_from(b)
                .ok()
                .and_then(Branch::from_index)
                .ok_or(PlannerError::Internal {
                    what: "branch index",
                })?;
        // Both wrist branches of an arm branch share links 1-3: ask the wrist plane only for
        // the mask cells not covered yet for this (phase, slice, arm branch).
        let idx = (pi * self.num_slices + k) * 4 + usize::from(branch.index() >> 1);
        let theta = slice_range(k, self.num_slices);
        let forbidden = match self.arm_cache.get_mut(idx) {
            Some(Some((covered, forbidden))) => {
                let todo = mask.difference(covered);
                if !todo.is_empty() {
                    let more = plane.forbidden(space, theta, branch, &todo).map_err(err)?;
                    forbidden.union_with(&more);
                    covered.union_with(&todo);
                }
                forbidden.intersection(mask)
            }
            _ => {
                let r = plane.forbidden(space, theta, branch, mask).map_err(err)?;
                if let Some(slot) = self.arm_cache.get_mut(idx) {
                    *slot = Some((mask.clone(), r.clone()));
                }
                r
            }
        };
        Ok(Some(forbidden))
    }
}

/// Index of an end of the grasp plan (pickup 0, putdown 1): the constraints are per end; the
/// part is not held during the grasp planner's Cartesian motions.
fn phase_index(p: Placement) -> Result<usize, PlannerError> {
    match p {
        Placement::Pickup => Ok(0),
        Placement::Putdown => Ok(1),
        Placement::Holding => Err(PlannerError::Internal {
            what: "grasp-plane constraints asked for the holding placement",
        }),
    }
}

impl GraspPlaneConstraints for RobotConstraints<'_> {
    fn branches(&self) -> usize {
        8
    }

    fn build_ms(&self) -> f64 {
        self.build_ms
    }

    fn release(&mut self, phase: Placement, k: usize) {
        let Ok(pi) = phase_index(phase) else {
            return;
        };
        let first = (pi * self.num_slices + k) * 4;
        if let Some(slots) = self.arm_cache.get_mut(first..first + 4) {
            slots.iter_mut().for_each(|s| *s = None);
        }
        if let Some(Some(kinematic)) = self.kinematic.get_mut(pi) {
            kinematic.release(k);
        }
    }

    fn arm_within(
        &mut self,
        phase: Placement,
        k: usize,
        b: usize,
        mask: &Region,
    ) -> Result<Option<Region>, PlannerError> {
        let t0 = std::time::Instant::now();
        let r = phase_index(phase).and_then(|pi| self.arm_masked(pi, k, b, mask));
        self.build_ms += t0.elapsed().as_secs_f64() * 1e3;
        r
    }

    fn forbidden(
        &mut self,
        phase: Placement,
        k: usize,
        b: usize,
    ) -> Result<BranchConstraint, PlannerError> {
        self.forbidden_untimed(phase, k, b)
    }

    fn kinematic_within(
        &mut self,
        phase: Placement,
        k: usize,
        b: usize,
        mask: &Region,
    ) -> Result<Option<Region>, PlannerError> {
        let t0 = std::time::Instant::now();
        let pi = phase_index(phase)?;
        if self.links_unsure {
            // The arm constraint forbids every unit of such an arm (its links are decided by
            // the exact probes): the rasters allow nothing whatever the kinematics says, so it
            // is not evaluated (the units are counted unsure).
            self.exact_only_units += mask.area();
            return Ok(Some(mask.clone()));
        }
        if !self.robot.has_interval_ik() {
            // No interval IK for this arm: every unit is unsure, forbidden here and
            // decided by the exact probes of the configurations the search visits.
            self.exact_only_units += mask.area();
            return Ok(Some(mask.clone()));
        }
        let theta = slice_range(k, self.num_slices);
        let r = self
            .kinematic_phase(pi)?
            .forbidden_within(k, theta, b, mask)
            .ok_or(PlannerError::Internal {
                what: "kinematic slice index",
            });
        self.build_ms += t0.elapsed().as_secs_f64() * 1e3;
        r.map(Some)
    }
}

impl RobotConstraints<'_> {
    /// The kinematic constraint of slice `k`, branch `b` alone among `mask` (the units
    /// [`GraspPlaneConstraints::kinematic_within`] would decide, with only this branch's
    /// interval IK; for figures of a whole slice).
    pub fn kinematic_branch_within(
        &mut self,
        phase: Placement,
        k: usize,
        b: usize,
        mask: &Region,
    ) -> Result<Region, PlannerError> {
        let pi = phase_index(phase)?;
        if !self.robot.has_interval_ik() {
            return Ok(mask.clone());
        }
        let theta = slice_range(k, self.num_slices);
        self.kinematic_phase(pi)?
            .forbidden_for_branch(theta, b, mask)
            .ok_or(PlannerError::Internal {
                what: "kinematic branch index",
            })
    }

    /// Units (cell × slice × branch) the arm constraint left unsure because the arm has no
    /// wrist circles (a UR or a Panda with arm collisions): forbidden in the rasters, decided
    /// by the exact probes' link checks.
    pub fn links_unsure_units(&self) -> u64 {
        self.links_unsure_units
    }

    /// Work counters of the kinematic constraint, summed over both phases.
    pub fn kinematic_stats(&self) -> KinematicStats {
        let mut s = KinematicStats {
            units: self.exact_only_units,
            unsure_units: self.exact_only_units,
            ..KinematicStats::default()
        };
        for k in self.kinematic.iter().flatten() {
            let t = k.stats();
            s.slices += t.slices;
            s.units += t.units;
            s.unsure_units += t.unsure_units;
            s.table_answers += t.table_answers;
            s.interval_evaluations += t.interval_evaluations;
            s.exact_samples += t.exact_samples;
            s.split_proven += t.split_proven;
        }
        s
    }

    fn forbidden_untimed(
        &mut self,
        phase: Placement,
        k: usize,
        b: usize,
    ) -> Result<BranchConstraint, PlannerError> {
        // Both parts come lazily, on the cells that matter: see `kinematic_within` and
        // `arm_within`.
        let _ = (phase_index(phase)?, k, b);
        Ok(BranchConstraint::default())
    }
}

impl<'s> RobotConstraints<'s> {
    /// The kinematic constraint of phase `pi` (built on first use).
    fn kinematic_phase(&mut self, pi: usize) -> Result<&mut KinematicPhase<'s>, PlannerError> {
        let (Some(slot), Some(pose_world_grasp)) =
            (self.kinematic.get_mut(pi), self.poses_world_grasp.get(pi))
        else {
            return Err(PlannerError::Internal {
                what: "phase index",
            });
        };
        let robot = self.robot;
        let (table, frame, num_slices) = (self.table, self.frame, self.num_slices);
        let pose_base_grasp = self.pose_world_base.inverse() * *pose_world_grasp;
        let tool = self.pose_flange_gripper;
        if slot.is_none() {
            let reach = GraspPlaneReach::new(robot, pose_base_grasp, &tool).map_err(|e| {
                PlannerError::Kinematics {
                    source: Box::new(e),
                }
            })?;
            *slot = Some(KinematicPhase::new(reach, table, frame, num_slices));
        }
        slot.as_mut().ok_or(PlannerError::Internal {
            what: "kinematic phase",
        })
    }
}
