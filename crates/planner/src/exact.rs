//! The search's exact resolution of what its rasters leave unsure (three-valued): a grasp
//! configuration in a cell the conservative C-space calls free is surely free; one it blocks
//! may still be free, because the C-space grows every footprint by half a cell diagonal and
//! sweeps it over the whole θ slice. Those configurations are resolved by exact tests of the
//! configuration itself ([`ExactProbe`]: the gripper's boxes against the solids, IK within
//! the joint limits, the robot's links), the straight retreats along the approach axis by the
//! exact path check, and the plan, like every other, by the verifier.
//!
//! Per stability tier, after the rasters' search of the tier failed: every grasp-candidate
//! cell of the tier (nearest the projected centre of mass first) at every slice centre (and
//! at the preferred θ, e.g. the vertical approach, in its slice), skipping the cells the
//! rasters already searched, within [`SearchOptions::max_exact_probes`](crate::SearchOptions)
//! probes per attempt.

use handey_projection::GraspPlaneProjection;
use handey_scanline::{Frame, Region, StackStep, dilate_disk};
use handey_world::Placement;

use crate::cspace::{slice_centre, slice_of, slice_range};
use crate::error::PlannerError;
use crate::search::{Candidate, Config, Offer, PairSearch, Stage, along_axis};

/// Exact tests of single grasp-plane configurations (implemented by the verifier).
pub trait ExactProbe {
    /// The branches (indices below `branches`) in which grasp `c` is feasible at pickup and at
    /// putdown: the gripper free (open by the approach clearance, and closed on the faces), the
    /// IK within the joint limits, the robot's links free. Empty at an end where it is not.
    fn grasp_branches(&self, c: &Config, branches: usize) -> [Vec<usize>; 2];
    /// The margin of the approach/departure condition at `c` (m; the condition holds when it
    /// is ≥ 0): the circumscribed finger circle's distance from both faces.
    fn clear_margin(&self, c: &Config) -> f64;
    /// Whether the path through `waypoints` is free at `phase` in branch `branch` (the
    /// verifier's path check).
    fn path_free(&self, phase: Placement, waypoints: &[Config], branch: usize) -> bool;
    /// The radius (m) of a disk about the reference point that lies inside a finger's
    /// footprint at every θ, such that every point of the fingers' projection slabs `slabs`
    /// ([`GraspPlaneProjection::slabs`]) along the normal lies in the finger closed at the
    /// grasp or in the finger open by the approach clearance, both of which
    /// [`grasp_branches`](Self::grasp_branches) tests: a solid in a finger's slab whose
    /// projection meets that disk fails the probe. `None` (the default) when there is none.
    fn finger_disk(&self, slabs: &[(f64, f64); 4]) -> Option<f64> {
        let _ = slabs;
        None
    }
    /// Whether no branch reaches any grasp of the patch `x × y × θ` (grasp-plane metres and
    /// radians) at `phase` within the joint limits, proven (interval IK). `false` when not
    /// proven, and by default.
    fn surely_unreachable(
        &self,
        phase: Placement,
        x: [f64; 2],
        y: [f64; 2],
        theta: [f64; 2],
    ) -> bool {
        let _ = (phase, x, y, theta);
        false
    }
}

/// The margin (m) by which a solid's projection must enter the finger disk of
/// [`ExactProbe::finger_disk`] to count (beyond the rasters' rounding).
const SURE_MARGIN_M: f64 = 1e-6;

/// Per end (pickup, putdown), the cells in which every reference point, at every θ, fails
/// the exact probe ([`ExactProbe::grasp_branches`]) on a finger: the cells within
/// `r − 2h − margin` (centre to centre; `r` the finger disk's radius, `h` half a cell
/// diagonal) of a cell the fingers' obstacles touch. A point `p` of such an obstacle cell
/// lies within `h` of its centre, so within `r − margin` of every reference point of the
/// cell: inside the finger disk, in a finger's slab. Empty regions without a finger disk
/// or when the cells are too coarse for it.
pub(crate) fn sure_blocked(
    probe: Option<&dyn ExactProbe>,
    projection: &GraspPlaneProjection,
) -> [Region; 2] {
    let frame = &projection.frame;
    let empty = || Region::empty(frame.width, frame.height);
    let Some(r) = probe.and_then(|p| p.finger_disk(&projection.slabs)) else {
        return [empty(), empty()];
    };
    let reach = r - frame.cell * std::f64::consts::SQRT_2 - SURE_MARGIN_M;
    if reach.is_nan() || reach < 0.0 {
        return [empty(), empty()];
    }
    let cells = reach / frame.cell;
    [&projection.pickup, &projection.putdown].map(|o| dilate_disk(&o.fingers(), cells))
}

/// The extent `(x, y)` (grasp-plane metres) of the cells of `region`, if any.
pub(crate) fn extent(frame: &Frame, region: &Region) -> Option<([f64; 2], [f64; 2])> {
    let mut lo = [i32::MAX, i32::MAX];
    let mut hi = [i32::MIN, i32::MIN];
    for (j, a, b) in region.runs() {
        lo = [lo[0].min(a), lo[1].min(j)];
        hi = [hi[0].max(b), hi[1].max(j + 1)];
    }
    if lo[0] > hi[0] {
        return None;
    }
    let c0 = frame.cell_center(i64::from(lo[0]), i64::from(lo[1]));
    let c1 = frame.cell_center(i64::from(hi[0]), i64::from(hi[1]));
    let half = 0.5 * frame.cell;
    Some(([c0[0] - half, c1[0] - half], [c0[1] - half, c1[1] - half]))
}

/// The ray steps per cell of the search for the end of a straight retreat.
const RETREAT_STEPS_PER_CELL: f64 = 4.0;

impl PairSearch<'_, '_> {
    /// The exact pass over `tier` (see the module docs); calls `accept` on each candidate like
    /// the rasters' search.
    pub(crate) fn exact_tier(
        &mut self,
        tier: &Region,
        sure_blocked: &Region,
        tried: &mut usize,
        accept: &mut impl FnMut(&Candidate) -> Result<bool, PlannerError>,
    ) -> Result<Option<Candidate>, PlannerError> {
        let Some(probe) = self.exact else {
            return Ok(None);
        };
        let n = self.num_slices();
        let frame = *self.frame();
        let nb = self.constraints.branches();
        // Cells where every probe fails on a finger are not probed.
        let open = tier.difference(sure_blocked);
        let Some((x, y)) = extent(&frame, &open) else {
            return Ok(None);
        };
        let unreachable = |theta: [f64; 2]| {
            Placement::ENDS
                .iter()
                .any(|&at| probe.surely_unreachable(at, x, y, theta))
        };
        if unreachable([-std::f64::consts::PI, std::f64::consts::PI]) {
            return Ok(None);
        }
        // The tier's cells, the most stable first (ties in cell order: deterministic).
        let mut cells: Vec<(f64, i32, i32)> = Vec::new();
        for (j, a, b) in open.runs() {
            for i in a..b {
                let c = frame.cell_center(i64::from(i), i64::from(j));
                let d = -self.pair.stability(glam::DVec2::new(c[0], c[1]));
                cells.push((d, i, j));
            }
        }
        cells.sort_by(|a, b| a.0.total_cmp(&b.0).then((a.2, a.1).cmp(&(b.2, b.1))));
        let preferred = self.preferred_theta;
        for k in self.slice_order() {
            // No probe of a slice no branch reaches at one end.
            let (t0, t1) = slice_range(k, n);
            if unreachable([t0, t1]) {
                continue;
            }
            // The cells the rasters searched in this slice: free at both ends in some branch
            // (only the slices the rasters built: probing must not build C-spaces).
            let mut up = Region::empty(tier.width(), tier.height());
            let mut searched = Region::empty(tier.width(), tier.height());
            for b in 0..nb {
                if let Some(free) = self.pickup.built_free(k, b) {
                    up.union_with(free);
                }
            }
            for b in 0..nb {
                if let Some(free) = self.putdown.built_free(k, b) {
                    searched.union_with(&up.intersection(free));
                }
            }
            let centre = slice_centre(k, n);
            let mut thetas = vec![centre];
            if slice_of(preferred, n) == k && (preferred - centre).abs() > 1e-9 {
                thetas.insert(0, preferred);
            }
            for &theta in &thetas {
                for &(_, i, j) in &cells {
                    if theta == centre && searched.contains(i64::from(i), i64::from(j)) {
                        continue;
                    }
                    if self.exact_budget == 0 {
                        self.exact_exhausted = true;
                        return Ok(None);
                    }
                    self.exact_budget -= 1;
                    self.exact_probes += 1;
                    let c = frame.cell_center(i64::from(i), i64::from(j));
                    let g = Config {
                        x: c[0],
                        y: c[1],
                        theta,
                    };
                    let Some(cand) = self.exact_candidate(probe, &g, k, i, j, nb)? else {
                        continue;
                    };
                    match self.offer(cand, tried, accept)? {
                        Offer::Accepted(c) => return Ok(Some(c)),
                        Offer::Exhausted => return Ok(None),
                        Offer::Refused => {}
                    }
                }
            }
        }
        Ok(None)
    }

    /// The candidate of grasp `g` (in cell `(i, j)` of slice `k`) when it is feasible exactly
    /// and both straight retreats are free: the first branch at each end whose retreat passes.
    fn exact_candidate(
        &mut self,
        probe: &dyn ExactProbe,
        g: &Config,
        k: usize,
        i: i32,
        j: i32,
        nb: usize,
    ) -> Result<Option<Candidate>, PlannerError> {
        let [at_pickup, at_putdown] = probe.grasp_branches(g, nb);
        if at_pickup.is_empty() || at_putdown.is_empty() {
            return Ok(None);
        }
        self.advance(Stage::NoApproachConnection);
        let cell = self.frame().cell;
        let limit = f64::from(self.frame().width.max(self.frame().height)) * cell;
        // A retreat whose end clears the faces by a cell where one exists, else the shortest.
        let step = cell / RETREAT_STEPS_PER_CELL;
        let Some(len) = retreat_length(probe, g, step, limit, cell)
            .or_else(|| retreat_length(probe, g, step, limit, 0.0))
        else {
            return Ok(None);
        };

        let end = along_axis(g, len);
        let approach = vec![end, *g];
        let departure = vec![*g, end];
        let Some(&bp) = at_pickup
            .iter()
            .find(|&&b| probe.path_free(Placement::Pickup, &approach, b))
        else {
            return Ok(None);
        };
        self.advance(Stage::NoDepartureConnection);
        let Some(&bd) = at_putdown
            .iter()
            .find(|&&b| probe.path_free(Placement::Putdown, &departure, b))
        else {
            return Ok(None);
        };
        let step = StackStep { slice: k, i, j };
        let clearance = self.clearance(k, i, j)?;
        Ok(Some(Candidate {
            grasp: *g,
            branch_pickup: bp,
            branch_putdown: bd,
            approach,
            departure,
            approach_cells: vec![step],
            departure_cells: vec![step],
            clearance_m: f64::from(clearance) * cell,
        }))
    }
}

/// The shortest straight retreat from `g` along its approach axis (in steps of `step` metres,
/// up to `limit`) whose end meets the approach/departure condition exactly with at least
/// `margin` metres to spare, if any.
fn retreat_length(
    probe: &dyn ExactProbe,
    g: &Config,
    step: f64,
    limit: f64,
    margin: f64,
) -> Option<f64> {
    let mut t = step;
    while t <= limit {
        if probe.clear_margin(&along_axis(g, t)) >= margin {
            return Some(t);
        }
        t += step;
    }
    None
}
