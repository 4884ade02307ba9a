//! The (x, y, θ) C-space of one feature pair at one phase, as lazily built θ slices.
//!
//! Slice `k` of `K` covers θ ∈ [−π + 2π(k − ½)/K, −π + 2π(k + ½)/K]. Its gripper part is the union of the
//! four parts' C-space obstacles (each part's footprint grown by half a cell diagonal, so that
//! every reference point inside a free cell, not just its centre, is free, then swept over the
//! slice's θ range) plus the border band where the gripper would leave the window. Kinematic and arm
//! constraints are added per configuration branch by a [`GraspPlaneConstraints`].

use handey_projection::{PhaseObstacles, part_polygon};
use handey_scanline::{CspaceSlice, Polygon, Region, Shape};
use handey_scene::{Gripper, GripperPart};

use crate::error::PlannerError;
use handey_world::Placement;

/// The θ range of slice `k` of `num_slices`: centred on `−π + 2πk/K`, width `2π/K`, so that
/// for `K` divisible by 4 the axis directions (θ = 0, ±π/2, π) are slice centres.
pub fn slice_range(k: usize, num_slices: usize) -> (f64, f64) {
    let c = slice_centre(k, num_slices);
    let half = std::f64::consts::PI / num_slices.max(1) as f64;
    (c - half, c + half)
}

/// The slice containing θ (any real angle; wraps).
pub fn slice_of(theta: f64, num_slices: usize) -> usize {
    let n = num_slices.max(1);
    let step = std::f64::consts::TAU / n as f64;
    let t = (theta + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU);
    ((t / step).round() as usize) % n
}

/// The θ at the middle of slice `k`: `−π + 2πk/K`.
pub fn slice_centre(k: usize, num_slices: usize) -> f64 {
    -std::f64::consts::PI + std::f64::consts::TAU * k as f64 / num_slices.max(1) as f64
}

/// The gripper parts' swept footprints per θ slice, shared by every pair and both phases.
#[derive(Debug, Clone)]
pub struct SliceShapes {
    num_slices: usize,
    cell: f64,
    polygons: [Polygon; 4],
    shapes: Vec<Option<[Shape; 4]>>,
}

impl SliceShapes {
    /// Footprints of `gripper` for `num_slices` slices at cell size `cell` (built on demand).
    pub fn new(gripper: &Gripper, num_slices: usize, cell: f64) -> SliceShapes {
        SliceShapes {
            num_slices,
            cell,
            polygons: GripperPart::ALL.map(|p| {
                grown(
                    &part_polygon(gripper, p),
                    cell * std::f64::consts::FRAC_1_SQRT_2,
                )
            }),
            shapes: vec![None; num_slices],
        }
    }

    /// Number of θ slices.
    pub fn num_slices(&self) -> usize {
        self.num_slices
    }

    /// The four parts' footprints, grown by half a cell diagonal, swept over slice `k`.
    ///
    /// # Errors
    /// [`PlannerError::Raster`] if a footprint cannot be rasterised.
    pub fn get(&mut self, k: usize) -> Result<&[Shape; 4], PlannerError> {
        let n = self.num_slices;
        let slot = self.shapes.get_mut(k).ok_or(PlannerError::Internal {
            what: "slice index out of range",
        })?;
        if slot.is_none() {
            let (t0, t1) = slice_range(k, n);
            let mut out: [Shape; 4] = [
                Shape::empty(),
                Shape::empty(),
                Shape::empty(),
                Shape::empty(),
            ];
            for (o, poly) in out.iter_mut().zip(&self.polygons) {
                *o = Shape::swept(poly, t0, t1, self.cell).map_err(|e| PlannerError::Raster {
                    what: "gripper footprint",
                    source: e,
                })?;
            }
            *slot = Some(out);
        }
        slot.as_ref().ok_or(PlannerError::Internal {
            what: "slice shapes missing",
        })
    }
}

/// Constraints beyond the gripper: the arm's kinematic limits and arm collisions, per phase,
/// θ slice and configuration branch, as forbidden reference cells of the pair's window.
pub trait GraspPlaneConstraints {
    /// Number of configuration branches (8 for a 6-DOF arm; 1 for the gripper alone).
    fn branches(&self) -> usize;
    /// Reference cells forbidden in slice `k` for branch `b` at `phase` (`None`: none), split
    /// into the kinematic and the arm-collision part.
    ///
    /// # Errors
    /// Whatever the constraint source reports.
    fn forbidden(
        &mut self,
        phase: Placement,
        k: usize,
        b: usize,
    ) -> Result<BranchConstraint, PlannerError>;
    /// The kinematic part for the cells of `mask` only (cells outside it may be left unset).
    /// The default takes the `kinematic` part of [`forbidden`](Self::forbidden); a source
    /// that works lazily on the mask (the robot's, exact at the planner's resolution)
    /// overrides it and may leave `forbidden`'s kinematic part empty.
    ///
    /// # Errors
    /// Whatever the constraint source reports.
    fn kinematic_within(
        &mut self,
        phase: Placement,
        k: usize,
        b: usize,
        mask: &Region,
    ) -> Result<Option<Region>, PlannerError> {
        let _ = mask;
        Ok(self.forbidden(phase, k, b)?.kinematic)
    }
    /// The arm-collision part for the cells of `mask` only (the cells still free once the
    /// gripper and the kinematic constraint are applied); cells outside `mask` may be left
    /// unset. The default takes the `arm` part of [`forbidden`](Self::forbidden); a source
    /// that can work lazily on the mask overrides it.
    ///
    /// # Errors
    /// Whatever the constraint source reports.
    fn arm_within(
        &mut self,
        phase: Placement,
        k: usize,
        b: usize,
        mask: &Region,
    ) -> Result<Option<Region>, PlannerError> {
        let _ = mask;
        Ok(self.forbidden(phase, k, b)?.arm)
    }
    /// Milliseconds spent building constraints so far (for the timing breakdown).
    fn build_ms(&self) -> f64 {
        0.0
    }
    /// Forgets what was cached for slice `k` at `phase` (a dump that streams its slices keeps
    /// one in memory at a time); asked again, it is computed again. The default caches nothing.
    fn release(&mut self, phase: Placement, k: usize) {
        let _ = (phase, k);
    }
}

/// The forbidden cells of one (phase, slice, branch).
#[derive(Debug, Clone, Default)]
pub struct BranchConstraint {
    /// Cells where IK has no solution in this branch for the whole slice (orientation tables).
    pub kinematic: Option<Region>,
    /// Cells where links 1-3 would collide (wrist circles).
    pub arm: Option<Region>,
}

/// No constraints beyond the gripper: one branch, nothing forbidden.
#[derive(Debug, Clone, Copy, Default)]
pub struct GripperOnly;

impl GraspPlaneConstraints for GripperOnly {
    fn branches(&self) -> usize {
        1
    }
    fn forbidden(
        &mut self,
        _: Placement,
        _: usize,
        _: usize,
    ) -> Result<BranchConstraint, PlannerError> {
        Ok(BranchConstraint::default())
    }
}

/// Counters of the C-space work.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CspaceCounts {
    /// Gripper slices built (per phase and slice).
    pub slices_built: u64,
    /// Of those, slices that came out full (no free cell).
    pub slices_full: u64,
    /// Obstacle-run × shape-run pairs processed.
    pub run_pairs: u64,
    /// Branch-constrained free slices built.
    pub branch_slices_built: u64,
}

/// The lazily built C-space of one pair at one phase.
#[derive(Debug)]
pub struct PhaseCspace<'a> {
    /// The phase.
    pub phase: Placement,
    obstacles: &'a PhaseObstacles,
    width: u32,
    height: u32,
    blocked: Vec<Option<Region>>,
    /// Complements of `blocked` (gripper-free cells), shared by the branches of a slice.
    gripper_free: Vec<Option<Region>>,
    free: Vec<Vec<Option<Region>>>,
    /// Work counters.
    pub counts: CspaceCounts,
    /// Milliseconds spent building slices and their constraints.
    pub build_ms: f64,
}

impl<'a> PhaseCspace<'a> {
    /// The C-space over a `width × height` window with the given per-part obstacles.
    pub fn new(
        phase: Placement,
        obstacles: &'a PhaseObstacles,
        width: u32,
        height: u32,
        num_slices: usize,
        branches: usize,
    ) -> PhaseCspace<'a> {
        PhaseCspace {
            phase,
            obstacles,
            width,
            height,
            blocked: vec![None; num_slices],
            gripper_free: vec![None; num_slices],
            free: vec![vec![None; branches]; num_slices],
            counts: CspaceCounts::default(),
            build_ms: 0.0,
        }
    }

    /// Forgets slice `k` (its gripper-blocked, gripper-free and per-branch free cells); asked
    /// again, it is built again. For dumps that stream their slices.
    pub fn release(&mut self, k: usize) {
        for slot in [self.blocked.get_mut(k), self.gripper_free.get_mut(k)]
            .into_iter()
            .flatten()
        {
            *slot = None;
        }
        if let Some(branches) = self.free.get_mut(k) {
            branches.iter_mut().for_each(|b| *b = None);
        }
    }

    /// Reference cells where the gripper (any branch) collides or leaves the window, slice `k`.
    ///
    /// # Errors
    /// As [`SliceShapes::get`].
    pub fn gripper_blocked(
        &mut self,
        k: usize,
        shapes: &mut SliceShapes,
    ) -> Result<&Region, PlannerError> {
        let (w, h) = (self.width, self.height);
        let slot = self.blocked.get_mut(k).ok_or(PlannerError::Internal {
            what: "slice index out of range",
        })?;
        if slot.is_none() {
            let t0 = std::time::Instant::now();
            let parts = shapes.get(k)?;
            let mut slice = CspaceSlice::new(w, h);
            // The border band: reference cells whose footprint would leave the window, where the
            // obstacles are unknown.
            slice.add_region(&border_band(parts, w, h));
            for (part, shape) in GripperPart::ALL.iter().zip(parts) {
                slice.add_obstacle(self.obstacles.part(*part), shape);
            }
            let (region, stats) = slice.finish_with_stats();
            self.counts.slices_built += 1;
            self.counts.run_pairs += stats.run_pairs;
            if region.is_full() {
                self.counts.slices_full += 1;
            }
            *slot = Some(region);
            self.build_ms += t0.elapsed().as_secs_f64() * 1e3;
        }
        slot.as_ref().ok_or(PlannerError::Internal {
            what: "slice missing",
        })
    }

    /// Reference cells of slice `k` where the gripper (any branch) is free of collision and
    /// inside the window: the complement of [`gripper_blocked`](Self::gripper_blocked), cached.
    ///
    /// # Errors
    /// As [`SliceShapes::get`].
    pub fn gripper_free(
        &mut self,
        k: usize,
        shapes: &mut SliceShapes,
    ) -> Result<&Region, PlannerError> {
        if self.gripper_free.get(k).is_some_and(Option::is_none) {
            let c = self.gripper_blocked(k, shapes)?.complement();
            if let Some(slot) = self.gripper_free.get_mut(k) {
                *slot = Some(c);
            }
        }
        self.gripper_free
            .get(k)
            .and_then(Option::as_ref)
            .ok_or(PlannerError::Internal {
                what: "slice index out of range",
            })
    }

    /// Free reference cells of slice `k` in branch `b`: not blocked for the gripper and not
    /// forbidden by the constraints.
    ///
    /// # Errors
    /// As [`SliceShapes::get`] and the constraints.
    pub fn free(
        &mut self,
        k: usize,
        b: usize,
        shapes: &mut SliceShapes,
        constraints: &mut dyn GraspPlaneConstraints,
    ) -> Result<&Region, PlannerError> {
        let cached = self
            .free
            .get(k)
            .and_then(|v| v.get(b))
            .is_some_and(Option::is_some);
        if !cached {
            let full = self.gripper_blocked(k, shapes)?.is_full();
            if self.gripper_free.get(k).is_some_and(Option::is_none)
                && let Some(b) = self.blocked.get(k).and_then(Option::as_ref)
            {
                let c = b.complement();
                if let Some(slot) = self.gripper_free.get_mut(k) {
                    *slot = Some(c);
                }
            }
            // The constraints time themselves (GraspPlaneConstraints::build_ms).
            let c = if full {
                BranchConstraint::default()
            } else {
                constraints.forbidden(self.phase, k, b)?
            };
            // Own time in segments between the lazy constraint calls.
            let mut seg = std::time::Instant::now();
            let mut own_ms = 0.0;
            let mut free = if full {
                Region::empty(self.width, self.height)
            } else {
                let mut f = self.gripper_free.get(k).and_then(Option::clone).ok_or(
                    PlannerError::Internal {
                        what: "gripper-free slice missing",
                    },
                )?;
                if let Some(kin) = &c.kinematic {
                    f.subtract(kin);
                }
                if let Some(arm) = &c.arm {
                    f.subtract(arm);
                }
                // The lazy parts on the cells still free: the kinematic constraint, then the
                // arm collisions.
                if c.kinematic.is_none() && !f.is_empty() {
                    own_ms += seg.elapsed().as_secs_f64() * 1e3;
                    let kin = constraints.kinematic_within(self.phase, k, b, &f)?;
                    seg = std::time::Instant::now();
                    if let Some(kin) = kin {
                        f.subtract(&kin);
                    }
                }
                if !f.is_empty() {
                    own_ms += seg.elapsed().as_secs_f64() * 1e3;
                    let arm = constraints.arm_within(self.phase, k, b, &f)?;
                    seg = std::time::Instant::now();
                    if let Some(arm) = arm {
                        f.subtract(&arm);
                    }
                }
                f
            };
            if free.width() != self.width {
                free = free.resized(self.width, self.height);
            }
            self.counts.branch_slices_built += 1;
            let slot =
                self.free
                    .get_mut(k)
                    .and_then(|v| v.get_mut(b))
                    .ok_or(PlannerError::Internal {
                        what: "branch index out of range",
                    })?;
            *slot = Some(free);
            self.build_ms += own_ms + seg.elapsed().as_secs_f64() * 1e3;
        }
        self.free
            .get(k)
            .and_then(|v| v.get(b))
            .and_then(Option::as_ref)
            .ok_or(PlannerError::Internal {
                what: "free slice missing",
            })
    }

    /// The free slice `k` of branch `b` if it was built.
    pub fn built_free(&self, k: usize, b: usize) -> Option<&Region> {
        self.free
            .get(k)
            .and_then(|v| v.get(b))
            .and_then(Option::as_ref)
    }

    /// The gripper-blocked slice `k` if it was built.
    pub fn built_blocked(&self, k: usize) -> Option<&Region> {
        self.blocked.get(k).and_then(Option::as_ref)
    }
}

/// The bounding rectangle of `polygon` grown by `margin` on every side. Footprints are
/// rectangles, so this is the rectangle grown; growing by half a cell's diagonal makes the
/// C-space conservative for every reference point inside a free cell, not only its centre
/// (the Minkowski sum of the footprint with the cell square, at any rotation, lies inside).
fn grown(polygon: &Polygon, margin: f64) -> Polygon {
    match polygon.bbox() {
        Some((lo, hi)) => Polygon::rect(
            [lo[0] - margin, lo[1] - margin],
            [hi[0] + margin, hi[1] + margin],
        ),
        None => polygon.clone(),
    }
}

/// Reference cells of a `w × h` window for which some part's footprint leaves the window.
fn border_band(parts: &[Shape; 4], w: u32, h: u32) -> Region {
    let (mut lo, mut hi) = ((0i64, 0i64), (0i64, 0i64));
    for s in parts {
        if let Some(((x0, y0), (x1, y1))) = s.bbox() {
            lo = (lo.0.min(i64::from(x0)), lo.1.min(i64::from(y0)));
            hi = (hi.0.max(i64::from(x1)), hi.1.max(i64::from(y1)));
        }
    }
    let inside = Region::rect(w, h, -lo.0, -lo.1, i64::from(w) - hi.0, i64::from(h) - hi.1);
    inside.complement()
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn slices_cover_the_circle_and_wrap() {
        let n = 16;
        for k in 0..n {
            let c = slice_centre(k, n);
            assert_eq!(slice_of(c, n), k);
            assert_eq!(slice_of(c + std::f64::consts::TAU, n), k);
            assert_eq!(slice_of(c - 3.0 * std::f64::consts::TAU, n), k);
        }
        for k in 0..n {
            let (_, b) = slice_range(k, n);
            let (a, _) = slice_range((k + 1) % n, n);
            assert!(
                ((a - b).rem_euclid(std::f64::consts::TAU))
                    .min((b - a).rem_euclid(std::f64::consts::TAU))
                    < 1e-12
            );
        }
        assert_eq!(slice_of(0.0, 16), 8);
        assert_eq!(slice_of(-std::f64::consts::FRAC_PI_2, 16), 4);
    }
}
