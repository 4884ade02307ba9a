//! The search of one feature pair: grasp points free at pickup and putdown, connected through
//! free space to an approach point (pickup C-space) and to a departure point (putdown C-space).

use handey_projection::GraspPlaneProjection;
use handey_scanline::{Frame, Region, StackSearch, StackStep};
use handey_scene::FeaturePair;

use crate::cspace::{GraspPlaneConstraints, PhaseCspace, SliceShapes, slice_centre, slice_of};
use crate::error::PlannerError;
use crate::exact::{ExactProbe, extent};
use handey_world::Placement;

/// How far a pair got before it failed; later stages are better. Ordered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Stage {
    /// No reference point whose inscribed finger circle lies inside both features.
    NoGraspRegion,
    /// Every candidate grasp point collides with the gripper at pickup.
    GripperCollisionAtPickup,
    /// Every candidate grasp point collides with the gripper at putdown.
    GripperCollisionAtPutdown,
    /// No branch reaches a collision-free grasp at pickup within the joint limits.
    KinematicallyInfeasibleAtPickup,
    /// No branch reaches a collision-free grasp at putdown within the joint limits.
    KinematicallyInfeasibleAtPutdown,
    /// The arm (links 1-3) collides at every remaining grasp.
    ArmCollision,
    /// No remaining grasp is connected to an approach point at pickup.
    NoApproachConnection,
    /// No remaining grasp is connected to a departure point at putdown.
    NoDepartureConnection,
    /// Candidate plans were found but none passed the exact verification.
    VerificationFailed,
    /// Verified grasps were found but none has a complete motion (start, lift-off, transit,
    /// set-down or final motion failed).
    MotionFailed,
    /// A verified plan.
    Planned,
}

impl Stage {
    /// The stage's name in `plan.json` (`snake_case`).
    pub fn name(self) -> &'static str {
        match self {
            Stage::NoGraspRegion => "no_grasp_region",
            Stage::GripperCollisionAtPickup => "gripper_collision_at_pickup",
            Stage::GripperCollisionAtPutdown => "gripper_collision_at_putdown",
            Stage::KinematicallyInfeasibleAtPickup => "kinematically_infeasible_at_pickup",
            Stage::KinematicallyInfeasibleAtPutdown => "kinematically_infeasible_at_putdown",
            Stage::ArmCollision => "arm_collision",
            Stage::NoApproachConnection => "no_approach_connection",
            Stage::NoDepartureConnection => "no_departure_connection",
            Stage::VerificationFailed => "verification_failed",
            Stage::MotionFailed => "motion_failed",
            Stage::Planned => "planned",
        }
    }

    /// Whether a failure at this stage may be caused by the conservative rasters (grasp and
    /// approach regions, C-space growth and sweep, kinematic tiles), so that a finer resolution
    /// can change it.
    pub fn resolution_sensitive(self) -> bool {
        !matches!(
            self,
            Stage::VerificationFailed | Stage::MotionFailed | Stage::Planned
        )
    }

    /// A sentence for reports.
    pub fn explain(self) -> &'static str {
        match self {
            Stage::NoGraspRegion => {
                "no grasp region: the inscribed finger circle fits inside the overlap of the two faces nowhere"
            }
            Stage::GripperCollisionAtPickup => {
                "every candidate grasp puts the gripper in collision at pickup"
            }
            Stage::GripperCollisionAtPutdown => {
                "every candidate grasp free at pickup puts the gripper in collision at putdown"
            }
            Stage::KinematicallyInfeasibleAtPickup => {
                "kinematically infeasible at pickup: no collision-free grasp is reachable within the joint limits"
            }
            Stage::KinematicallyInfeasibleAtPutdown => {
                "kinematically infeasible at putdown: no grasp reachable at pickup is reachable at putdown"
            }
            Stage::ArmCollision => {
                "arm collision: links 1-3 hit an obstacle at every remaining grasp"
            }
            Stage::NoApproachConnection => {
                "no approach connection: no grasp is connected through free space to an approach point at pickup"
            }
            Stage::NoDepartureConnection => {
                "no departure connection: no grasp reachable from an approach point is connected to a departure point at putdown"
            }
            Stage::VerificationFailed => "candidate plans failed the exact verification",
            Stage::MotionFailed => {
                "no complete motion: every verified grasp failed its gross motions, lift-off or set-down"
            }
            Stage::Planned => "planned",
        }
    }
}

/// A grasp-plane configuration: reference point `(x, y)` (metres, grasp frame) and θ (radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Config {
    /// x along `u`, metres.
    pub x: f64,
    /// y along `v`, metres.
    pub y: f64,
    /// θ about `n` from `u`, radians.
    pub theta: f64,
}

/// A candidate plan of one pair from the rasters, before exact verification.
#[derive(Debug, Clone)]
pub struct Candidate {
    /// The grasp configuration (a cell centre at a slice centre).
    pub grasp: Config,
    /// Pickup branch index.
    pub branch_pickup: usize,
    /// Putdown branch index.
    pub branch_putdown: usize,
    /// Approach point → grasp point, simplified waypoints.
    pub approach: Vec<Config>,
    /// Grasp point → departure point, simplified waypoints.
    pub departure: Vec<Config>,
    /// Raw cell paths (slice, i, j), for figures: approach → grasp and grasp → departure.
    pub approach_cells: Vec<StackStep>,
    /// See `approach_cells`.
    pub departure_cells: Vec<StackStep>,
    /// Clearance of the grasp in the gripper's C-space (m): the smaller, over pickup and
    /// putdown, of the distance from the grasp cell to the nearest cell of its slice where the
    /// gripper collides (a lower bound in whole cells, measured up to
    /// [`SearchOptions::max_clearance_cells`]).
    pub clearance_m: f64,
}

impl Candidate {
    /// Length of the approach path in the grasp plane (m, reference point).
    pub fn approach_length(&self) -> f64 {
        path_length(&self.approach)
    }

    /// Length of the departure path in the grasp plane (m, reference point).
    pub fn departure_length(&self) -> f64 {
        path_length(&self.departure)
    }
}

fn path_length(cs: &[Config]) -> f64 {
    cs.windows(2)
        .map(|w| (w[1].x - w[0].x).hypot(w[1].y - w[0].y))
        .sum()
}

/// Tunables of the search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchOptions {
    /// At most this many candidate grasps are handed to verification per pair.
    pub max_candidates: usize,
    /// At most this many breadth-first pickup searches per (tier, slice, branch) after the
    /// clearest seeds before giving up on it.
    pub max_retries: usize,
    /// The order in which grasps are preferred.
    pub grasp_order: GraspOrder,
    /// Width of a stability tier (m): grasps whose distances to the projected centre of mass
    /// differ by less count as equally stable ([`GraspOrder::StabilityFirst`]).
    pub stability_tolerance_m: f64,
    /// Seeds per (tier, slice, branch) tried one by one in order of clearance before the
    /// breadth-first search over the rest.
    pub max_clearest_seeds: usize,
    /// Clearance is measured up to this many cells (larger counts as this).
    pub max_clearance_cells: u32,
    /// At most this many exact probes of grasp configurations the rasters block, per search
    /// of a pair at one resolution (the exact pass, `exact.rs`); 0 searches the rasters only.
    pub max_exact_probes: usize,
}

/// Which grasps the search prefers, among those that work at both ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GraspOrder {
    /// (1) stability: the distance of the grasp point to the projected centre of mass, in
    /// tiers of [`SearchOptions::stability_tolerance_m`] (the pairs themselves are tried in
    /// order of overlap area); (2) clearance at both ends; (3) the shortest approach and
    /// departure (straight retreats first).
    #[default]
    StabilityFirst,
    /// Clearance first, then stability (no tiers), then the shortest paths.
    ClearanceFirst,
}

impl Default for SearchOptions {
    fn default() -> Self {
        SearchOptions {
            max_candidates: 8,
            max_retries: 6,
            grasp_order: GraspOrder::StabilityFirst,
            stability_tolerance_m: 0.005,
            max_clearest_seeds: 4,
            max_clearance_cells: 12,
            max_exact_probes: 20_000,
        }
    }
}

/// Everything the search of one pair needs, borrowed.
pub struct PairSearch<'p, 'c> {
    /// The pair.
    pub pair: &'p FeaturePair,
    /// Its projection.
    pub projection: &'p GraspPlaneProjection,
    /// Pickup C-space.
    pub pickup: PhaseCspace<'p>,
    /// Putdown C-space.
    pub putdown: PhaseCspace<'p>,
    /// Footprint shapes per slice.
    pub shapes: &'c mut SliceShapes,
    /// Kinematic and arm constraints.
    pub constraints: &'c mut dyn GraspPlaneConstraints,
    /// The θ slice to try first (e.g. flange pointing up); then neighbours alternately.
    pub preferred_theta: f64,
    /// Tunables.
    pub options: SearchOptions,
    /// Furthest stage reached.
    pub stage: Stage,
    /// The exact tests of configurations the rasters block ([`crate::exact`]); `None`: the
    /// rasters only.
    pub exact: Option<&'c dyn ExactProbe>,
    /// Exact probes left in this attempt (from [`SearchOptions::max_exact_probes`]).
    pub exact_budget: usize,
    /// Exact probes made.
    pub exact_probes: usize,
    /// Whether the exact pass stopped because its budget was spent.
    pub exact_exhausted: bool,
    /// Whether [`run`](Self::run)'s "no plan" is proven for every resolution (exact
    /// disproofs of every grasp point of the pair at one end, whatever the cell size and the
    /// slice count): a finer attempt cannot find a plan.
    pub proven: bool,
}

/// What became of a candidate offered to the verification ([`PairSearch::offer`]).
pub(crate) enum Offer {
    /// Verified: the search's answer.
    Accepted(Candidate),
    /// Refused; the search goes on.
    Refused,
    /// Refused, and the candidate budget is spent.
    Exhausted,
}

impl<'p, 'c> PairSearch<'p, 'c> {
    /// Offers candidate `cand` to `accept` (the exact verification), counting it in `tried`:
    /// accepted, refused, or refused with [`SearchOptions::max_candidates`] reached.
    pub(crate) fn offer(
        &mut self,
        cand: Candidate,
        tried: &mut usize,
        accept: &mut impl FnMut(&Candidate) -> Result<bool, PlannerError>,
    ) -> Result<Offer, PlannerError> {
        *tried += 1;
        if accept(&cand)? {
            self.advance(Stage::Planned);
            return Ok(Offer::Accepted(cand));
        }
        self.advance(Stage::VerificationFailed);
        Ok(if *tried >= self.options.max_candidates {
            Offer::Exhausted
        } else {
            Offer::Refused
        })
    }

    pub(crate) fn num_slices(&self) -> usize {
        self.shapes.num_slices()
    }

    pub(crate) fn frame(&self) -> &Frame {
        &self.projection.frame
    }

    pub(crate) fn advance(&mut self, s: Stage) {
        if s > self.stage {
            self.stage = s;
        }
    }

    /// Slices in search order: the preferred one, then alternately its neighbours.
    pub(crate) fn slice_order(&self) -> Vec<usize> {
        let n = self.num_slices();
        let k0 = slice_of(self.preferred_theta, n);
        let mut out = Vec::with_capacity(n);
        out.push(k0);
        for d in 1..=n / 2 {
            out.push((k0 + d) % n);
            let down = (k0 + n - d % n) % n;
            if !out.contains(&down) {
                out.push(down);
            }
        }
        out.truncate(n);
        out
    }

    /// Runs the search and calls `accept` on each candidate (the exact verification) until it
    /// returns true. Returns the accepted candidate, if any; `self.stage` says how far it got.
    ///
    /// Grasps are tried in the order of [`GraspOrder`]: by default stability first (the grasp
    /// cells in tiers of [`SearchOptions::stability_tolerance_m`] by their distance to the
    /// projected centre of mass, the nearest tier first, every θ slice of a tier before the next
    /// tier), then clearance (within a tier, slice and branch, the seeds farthest from the
    /// nearest blocked cell at both ends first), then the shortest approach and departure (the
    /// straight retreat along the gripper's approach axis when it is free, else the shortest
    /// path through free cells).
    ///
    /// # Errors
    /// Errors from building slices or constraints.
    pub fn run(
        &mut self,
        mut accept: impl FnMut(&Candidate) -> Result<bool, PlannerError>,
    ) -> Result<Option<Candidate>, PlannerError> {
        let grasp_candidates = self.projection.grasp_candidates.clone();
        if grasp_candidates.is_empty() {
            self.advance(Stage::NoGraspRegion);
            return Ok(None);
        }
        let tiers = match self.options.grasp_order {
            GraspOrder::StabilityFirst => self.stability_tiers(&grasp_candidates),
            GraspOrder::ClearanceFirst => vec![grasp_candidates.clone()],
        };
        // What the exact probes would surely refuse: grasps where a finger cannot avoid a
        // solid at any θ (at either end), the pair out of reach at one end.
        let sure = crate::exact::sure_blocked(self.exact, self.projection);
        let sure_any = sure[0].union(&sure[1]);
        let stage_of = |at_pickup: bool, pickup: Stage, putdown: Stage| {
            if at_pickup { pickup } else { putdown }
        };
        if grasp_candidates.difference(&sure_any).is_empty() {
            // Proven for every resolution when the cells of any resolution's grasp points are.
            self.proven = self
                .any_resolution_cells()
                .is_some_and(|cells| cells.difference(&sure_any).is_empty());
            let at_pickup = grasp_candidates.difference(&sure[0]).is_empty();
            self.advance(stage_of(
                at_pickup,
                Stage::GripperCollisionAtPickup,
                Stage::GripperCollisionAtPutdown,
            ));
            self.first_slices(!at_pickup)?;
            return Ok(None);
        }
        if let Some(probe) = self.exact {
            let turn = [-std::f64::consts::PI, std::f64::consts::PI];
            // The whole window (padded by two cells: a finer window is no larger), then the
            // grasps left.
            let frame = *self.frame();
            let pad = 2.0 * frame.cell;
            let window = extent(&frame, &Region::full(frame.width, frame.height))
                .map(|(x, y)| ([x[0] - pad, x[1] + pad], [y[0] - pad, y[1] + pad]));
            let left = extent(&frame, &grasp_candidates.difference(&sure_any));
            for (area, proven) in [(window, true), (left, false)] {
                let Some((x, y)) = area else { continue };
                for (at, stage) in [
                    (Placement::Pickup, Stage::KinematicallyInfeasibleAtPickup),
                    (Placement::Putdown, Stage::KinematicallyInfeasibleAtPutdown),
                ] {
                    if probe.surely_unreachable(at, x, y, turn) {
                        self.proven = proven;
                        self.advance(stage);
                        self.first_slices(true)?;
                        return Ok(None);
                    }
                }
            }
        }
        let mut tried = 0usize;
        for tier in &tiers {
            if tier.difference(&sure[0]).is_empty() {
                // Every grasp of the tier puts a finger on a solid at pickup at every θ: the
                // rasters would block it in every slice.
                self.advance(Stage::GripperCollisionAtPickup);
                continue;
            }
            for k in self.slice_order() {
                if let Some(c) = self.slice(k, tier, &sure[1], &mut tried, &mut accept)? {
                    return Ok(Some(c));
                }
                if tried >= self.options.max_candidates {
                    return Ok(None);
                }
            }
            // What the rasters block in this tier, resolved exactly before a less stable tier.
            if let Some(c) = self.exact_tier(tier, &sure_any, &mut tried, &mut accept)? {
                return Ok(Some(c));
            }
            if tried >= self.options.max_candidates {
                return Ok(None);
            }
        }
        Ok(None)
    }

    /// The gripper slice tried first at pickup (and at putdown), built for the figures of a
    /// pair the proofs rejected before any slice was needed.
    fn first_slices(&mut self, putdown: bool) -> Result<(), PlannerError> {
        let k = slice_of(self.preferred_theta, self.num_slices());
        self.pickup.gripper_blocked(k, self.shapes)?;
        if putdown {
            self.putdown.gripper_blocked(k, self.shapes)?;
        }
        Ok(())
    }

    /// Cells of the window that hold every grasp point of the pair at any resolution: a
    /// grasp point has its inscribed finger circle inside the face (both faces of a
    /// face-face pair), so the centre of its cell, within half a cell diagonal of it, lies
    /// inside too when that radius exceeds half a cell diagonal. `None` otherwise (or
    /// without exact probes).
    fn any_resolution_cells(&self) -> Option<&Region> {
        let r = self.exact?.finger_disk(&self.projection.slabs)?;
        if r <= self.frame().cell * std::f64::consts::FRAC_1_SQRT_2 {
            return None;
        }
        let f = &self.projection.features;
        Some(if self.pair.kind() == "face-face" {
            &f.overlap
        } else {
            &f.face_a
        })
    }

    /// The grasp seeds of `tier` in slice `k`, searched branch by branch (see [`Self::run`]).
    fn slice(
        &mut self,
        k: usize,
        tier: &Region,
        sure_blocked_putdown: &Region,
        tried: &mut usize,
        accept: &mut impl FnMut(&Candidate) -> Result<bool, PlannerError>,
    ) -> Result<Option<Candidate>, PlannerError> {
        let nb = self.constraints.branches();
        // Grasp points free for the gripper at both ends.
        let at_pickup = tier.difference(self.pickup.gripper_blocked(k, self.shapes)?);
        if at_pickup.is_empty() {
            self.advance(Stage::GripperCollisionAtPickup);
            return Ok(None);
        }
        if at_pickup.difference(sure_blocked_putdown).is_empty() {
            // A finger hits a solid at putdown at every θ (the rasters block them all).
            self.advance(Stage::GripperCollisionAtPutdown);
            return Ok(None);
        }
        let both = at_pickup.difference(self.putdown.gripper_blocked(k, self.shapes)?);
        if both.is_empty() {
            self.advance(Stage::GripperCollisionAtPutdown);
            return Ok(None);
        }
        // Past the gripper checks: the next possible failure is kinematic (the stage is the
        // failure that stopped the furthest progress).
        self.advance(Stage::KinematicallyInfeasibleAtPickup);
        // Per branch: reachable grasps at putdown (any branch) and at pickup (branch bp).
        let mut put_any = Region::empty(both.width(), both.height());
        let mut put_kin_any = Region::empty(both.width(), both.height());
        for bd in 0..nb {
            let kin = self
                .constraints
                .kinematic_within(Placement::Putdown, k, bd, &both)?;
            let mut kin_ok = both.clone();
            if let Some(kin) = &kin {
                kin_ok.subtract(kin);
            }
            put_kin_any.union_with(&kin_ok);
            let free = self.putdown.free(k, bd, self.shapes, self.constraints)?;
            put_any.union_with(&both.intersection(free));
        }
        for bp in 0..nb {
            let kin = self
                .constraints
                .kinematic_within(Placement::Pickup, k, bp, &both)?;
            let mut kin_ok = both.clone();
            if let Some(kin) = &kin {
                kin_ok.subtract(kin);
            }
            if kin_ok.is_empty() {
                continue;
            }
            self.advance(Stage::KinematicallyInfeasibleAtPutdown);
            if kin_ok.intersection(&put_kin_any).is_empty() {
                continue;
            }
            self.advance(Stage::ArmCollision);
            let free_p = self
                .pickup
                .free(k, bp, self.shapes, self.constraints)?
                .clone();
            let mut seeds = both.intersection(&free_p).intersection(&put_any);
            if seeds.is_empty() {
                continue;
            }
            self.advance(Stage::NoApproachConnection);
            // The clearest seeds first, each with its own (straight if possible) paths.
            for (gi, gj) in self.clearest_seeds(k, &seeds)? {
                let Some(cand) = self.seed_candidate(k, bp, gi, gj)? else {
                    seeds.subtract(&cell_region(&seeds, gi, gj));
                    continue;
                };
                match self.offer(cand, tried, accept)? {
                    Offer::Accepted(c) => return Ok(Some(c)),
                    Offer::Exhausted => return Ok(None),
                    Offer::Refused => {}
                }
                seeds.subtract(&neighbourhood(&seeds, gi, gj, 2));
            }
            // The remaining seeds together: the nearest connected one.
            if let Some(c) = self.multi_seed(k, bp, seeds, tried, accept)? {
                return Ok(Some(c));
            }
            if *tried >= self.options.max_candidates {
                return Ok(None);
            }
        }
        Ok(None)
    }

    /// Up to [`SearchOptions::max_clearest_seeds`] seed cells of slice `k` by decreasing
    /// clearance ([`Self::clearance`]), ties by stability then cell order (deterministic).
    fn clearest_seeds(
        &mut self,
        k: usize,
        seeds: &Region,
    ) -> Result<Vec<(i32, i32)>, PlannerError> {
        let mut scored: Vec<(u32, f64, i32, i32)> = Vec::new();
        for (j, a, b) in seeds.runs() {
            for i in a..b {
                let clearance = self.clearance(k, i, j)?;
                let c = self.frame().cell_center(i64::from(i), i64::from(j));
                let stability = self.pair.stability(glam::DVec2::new(c[0], c[1]));
                scored.push((clearance, stability, i, j));
            }
        }
        scored.sort_by(|a, b| {
            b.0.cmp(&a.0)
                .then(b.1.total_cmp(&a.1))
                .then((a.3, a.2).cmp(&(b.3, b.2)))
        });
        scored.truncate(self.options.max_clearest_seeds);
        Ok(scored.into_iter().map(|(_, _, i, j)| (i, j)).collect())
    }

    /// The clearance of grasp cell `(i, j)` in slice `k`, in cells: the smaller, over pickup
    /// and putdown, of the distance to the nearest cell where the gripper collides (or leaves
    /// the window), measured up to [`SearchOptions::max_clearance_cells`].
    pub(crate) fn clearance(&mut self, k: usize, i: i32, j: i32) -> Result<u32, PlannerError> {
        let max_r = self.options.max_clearance_cells;
        let up = clearance_cells(self.pickup.gripper_free(k, self.shapes)?, i, j, max_r);
        let down = clearance_cells(self.putdown.gripper_free(k, self.shapes)?, i, j, max_r);
        Ok(up.min(down))
    }

    /// The candidate of one grasp seed `(gi, gj)` of slice `k`: the approach at pickup in branch
    /// `bp` and the departure at putdown in the first putdown branch that has one, each the
    /// straight retreat along the approach axis when it is free, else the shortest path through
    /// free cells; `None` when either does not exist.
    fn seed_candidate(
        &mut self,
        k: usize,
        bp: usize,
        gi: i32,
        gj: i32,
    ) -> Result<Option<Candidate>, PlannerError> {
        let (approach_cells, approach_len) =
            match self.straight_retreat(Placement::Pickup, k, bp, gi, gj)? {
                Some((mut line, len)) => {
                    line.reverse();
                    (line, Some(len))
                }
                None => {
                    let seed = cell_region(&self.projection.grasp_candidates, gi, gj);
                    match self.pickup_search(k, bp, &seed)? {
                        Some((_, path)) => (path, None),
                        None => return Ok(None),
                    }
                }
            };
        self.advance(Stage::NoDepartureConnection);
        let nb = self.constraints.branches();
        for bd in 0..nb {
            let free_d = self.putdown.free(k, bd, self.shapes, self.constraints)?;
            if !free_d.contains(i64::from(gi), i64::from(gj)) {
                continue;
            }
            let departure = match self.straight_retreat(Placement::Putdown, k, bd, gi, gj)? {
                Some((line, len)) => Some((line, Some(len))),
                None => self.putdown_search(k, bd, gi, gj)?.ok().map(|p| (p, None)),
            };
            if let Some((departure_cells, departure_len)) = departure {
                let mut cand = self.candidate(k, bp, bd, approach_cells, departure_cells)?;
                // Straight retreats end exactly on the approach axis.
                let g = cand.grasp;
                if let Some(len) = approach_len {
                    cand.approach = vec![along_axis(&g, len), g];
                }
                if let Some(len) = departure_len {
                    cand.departure = vec![g, along_axis(&g, len)];
                }
                return Ok(Some(cand));
            }
        }
        Ok(None)
    }

    /// The straight retreat from grasp cell `(gi, gj)` of slice `k` along the approach axis
    /// (towards the flange, θ at the slice's centre) to the first approach (pickup) or departure
    /// (putdown) candidate cell, every cell the ray crosses on the way free in branch `b`: the
    /// grasp and end cells and the retreat's length (m, the middle of the ray's chord through
    /// the end cell, so the end point lies on the axis), or `None` when the ray is blocked or
    /// leaves the window first.
    fn straight_retreat(
        &mut self,
        phase: Placement,
        k: usize,
        b: usize,
        gi: i32,
        gj: i32,
    ) -> Result<Option<(Vec<StackStep>, f64)>, PlannerError> {
        let n = self.num_slices();
        let frame = *self.frame();
        let theta = slice_centre(k, n);
        let dir = theta.sin_cos();
        let goal = match phase {
            Placement::Pickup => &self.projection.approach_candidates,
            _ => &self.projection.departure_candidates,
        };
        let start = StackStep {
            slice: k,
            i: gi,
            j: gj,
        };
        let Some(cells) = ray_cells(gi, gj, (dir.1, dir.0), frame.width, frame.height, goal) else {
            return Ok(None);
        };
        let Some(&(ei, ej, t_mid)) = cells.last() else {
            return Ok(None);
        };
        let cs = match phase {
            Placement::Pickup => &mut self.pickup,
            _ => &mut self.putdown,
        };
        let free = cs.free(k, b, self.shapes, self.constraints)?;
        if !cells
            .iter()
            .all(|&(i, j, _)| free.contains(i64::from(i), i64::from(j)))
        {
            return Ok(None);
        }
        let end = StackStep {
            slice: k,
            i: ei,
            j: ej,
        };
        Ok(Some((vec![start, end], t_mid * frame.cell)))
    }

    /// The breadth-first fallback: searches from all remaining `seeds` at once for the nearest
    /// one connected to an approach point, then its departure; drops failing grasps and retries
    /// (at most [`SearchOptions::max_retries`] times).
    fn multi_seed(
        &mut self,
        k: usize,
        bp: usize,
        mut seeds: Region,
        tried: &mut usize,
        accept: &mut impl FnMut(&Candidate) -> Result<bool, PlannerError>,
    ) -> Result<Option<Candidate>, PlannerError> {
        let nb = self.constraints.branches();
        for _ in 0..self.options.max_retries {
            if seeds.is_empty() {
                break;
            }
            let Some((grasp_cell, approach_cells)) = self.pickup_search(k, bp, &seeds)? else {
                break;
            };
            self.advance(Stage::NoDepartureConnection);
            let (gi, gj) = (grasp_cell.i, grasp_cell.j);
            let mut found = None;
            // Seeds known to fail in every putdown branch: in a branch whose search failed,
            // those in the grasp's component; in a branch where the grasp is not free
            // (untested), only those not free in it either.
            let mut dead = Region::full(seeds.width(), seeds.height());
            for bd in 0..nb {
                let free_d = self.putdown.free(k, bd, self.shapes, self.constraints)?;
                if !free_d.contains(i64::from(gi), i64::from(gj)) {
                    dead.subtract(free_d);
                    continue;
                }
                match self.putdown_search(k, bd, gi, gj)? {
                    Ok(path) => {
                        found = Some((bd, path));
                        break;
                    }
                    Err(reached) => dead.intersect_with(&reached),
                }
            }
            let Some((bd, departure_cells)) = found else {
                // Every grasp in the same putdown components fails the same way.
                dead.union_with(&cell_region(&seeds, gi, gj));
                seeds.subtract(&dead);
                continue;
            };
            let candidate = self.candidate(k, bp, bd, approach_cells, departure_cells)?;
            *tried += 1;
            if accept(&candidate)? {
                self.advance(Stage::Planned);
                return Ok(Some(candidate));
            }
            self.advance(Stage::VerificationFailed);
            if *tried >= self.options.max_candidates {
                return Ok(None);
            }
            // Drop this grasp and its neighbourhood; try again.
            seeds.subtract(&neighbourhood(&seeds, gi, gj, 2));
        }
        Ok(None)
    }

    /// The grasp candidates in tiers of [`SearchOptions::stability_tolerance_m`] by the
    /// distance of their cell centres to the projected centre of mass, nearest first.
    fn stability_tiers(&self, candidates: &Region) -> Vec<Region> {
        let frame = *self.frame();
        let tol = self.options.stability_tolerance_m.max(1e-9);
        let dist = |i: i32, j: i32| {
            let c = frame.cell_center(i64::from(i), j64(j));
            -self.pair.stability(glam::DVec2::new(c[0], c[1]))
        };
        let mut best = f64::INFINITY;
        for (j, a, b) in candidates.runs() {
            for i in a..b {
                best = best.min(dist(i, j));
            }
        }
        let mut tiers: Vec<handey_scanline::RegionBuilder> = Vec::new();
        for (j, a, b) in candidates.runs() {
            for i in a..b {
                // Bounded: distances within the window, tolerance ≥ 1e-9 m.
                let t = ((dist(i, j) - best) / tol).floor().max(0.0) as usize;
                while tiers.len() <= t {
                    tiers.push(handey_scanline::RegionBuilder::new(
                        candidates.width(),
                        candidates.height(),
                    ));
                }
                if let Some(tb) = tiers.get_mut(t) {
                    tb.push_cell(i64::from(i), i64::from(j));
                }
            }
        }
        tiers
            .into_iter()
            .map(handey_scanline::RegionBuilder::build)
            .filter(|r| !r.is_empty())
            .collect()
    }

    /// Breadth-first search in the pickup C-space of branch `bp` from the seeds in slice `k` to
    /// an approach point. Returns the grasp cell and the path approach → grasp.
    fn pickup_search(
        &mut self,
        k: usize,
        bp: usize,
        seeds: &Region,
    ) -> Result<Option<(StackStep, Vec<StackStep>)>, PlannerError> {
        let n = self.num_slices();
        let mut search = StackSearch::new(n, true);
        search.add_seeds(k, seeds);
        let goal_region = &self.projection.approach_candidates;
        let (pickup, shapes, constraints) =
            (&mut self.pickup, &mut *self.shapes, &mut *self.constraints);
        let hit = search.run(
            |s| pickup.free(s, bp, shapes, constraints).cloned(),
            |_s, j, a, b| first_in(goal_region, j, a, b),
        )?;
        let Some(hit) = hit else { return Ok(None) };
        let Some(mut path) = search.path_to(hit.slice, hit.i, hit.j) else {
            return Err(PlannerError::Internal {
                what: "search hit without a path",
            });
        };
        let Some(&grasp) = path.first() else {
            return Err(PlannerError::Internal {
                what: "empty search path",
            });
        };
        path.reverse();
        Ok(Some((grasp, path)))
    }

    /// Search in the putdown C-space of branch `bd` from the grasp cell to a departure point:
    /// the path grasp → departure, or the reached cells of slice `k` when none is reachable.
    fn putdown_search(
        &mut self,
        k: usize,
        bd: usize,
        gi: i32,
        gj: i32,
    ) -> Result<Result<Vec<StackStep>, Region>, PlannerError> {
        let n = self.num_slices();
        let (w, h) = (self.frame().width, self.frame().height);
        let mut search = StackSearch::new(n, true);
        search.add_seeds(
            k,
            &Region::rect(
                w,
                h,
                i64::from(gi),
                i64::from(gj),
                i64::from(gi) + 1,
                i64::from(gj) + 1,
            ),
        );
        let goal_region = &self.projection.departure_candidates;
        let (putdown, shapes, constraints) =
            (&mut self.putdown, &mut *self.shapes, &mut *self.constraints);
        let hit = search.run(
            |s| putdown.free(s, bd, shapes, constraints).cloned(),
            |_s, j, a, b| first_in(goal_region, j, a, b),
        )?;
        match hit {
            Some(hit) => {
                search
                    .path_to(hit.slice, hit.i, hit.j)
                    .map(Ok)
                    .ok_or(PlannerError::Internal {
                        what: "search hit without a path",
                    })
            }
            None => Ok(Err(search.reached(k))),
        }
    }

    fn candidate(
        &mut self,
        k: usize,
        bp: usize,
        bd: usize,
        approach_cells: Vec<StackStep>,
        departure_cells: Vec<StackStep>,
    ) -> Result<Candidate, PlannerError> {
        let n = self.num_slices();
        let frame = *self.frame();
        let grasp_step = departure_cells
            .first()
            .copied()
            .ok_or(PlannerError::Internal {
                what: "empty departure path",
            })?;
        let c = frame.cell_center(i64::from(grasp_step.i), i64::from(grasp_step.j));
        let grasp = Config {
            x: c[0],
            y: c[1],
            theta: slice_centre(k, n),
        };
        let approach = self.simplify(Placement::Pickup, bp, &approach_cells)?;
        let departure = self.simplify(Placement::Putdown, bd, &departure_cells)?;
        let clearance = self.clearance(k, grasp_step.i, grasp_step.j)?;
        Ok(Candidate {
            grasp,
            branch_pickup: bp,
            branch_putdown: bd,
            approach,
            departure,
            approach_cells,
            departure_cells,
            clearance_m: f64::from(clearance) * frame.cell,
        })
    }

    /// Few straight segments through free cells: from each kept step, the farthest later step
    /// whose straight (x, y, θ) segment stays in free cells of the branch's slices.
    fn simplify(
        &mut self,
        phase: Placement,
        b: usize,
        steps: &[StackStep],
    ) -> Result<Vec<Config>, PlannerError> {
        let n = self.num_slices();
        let frame = *self.frame();
        let conf = |s: &StackStep| {
            let c = frame.cell_center(i64::from(s.i), i64::from(s.j));
            (c[0], c[1], s.slice)
        };
        let mut out = Vec::new();
        let Some(first) = steps.first() else {
            return Ok(out);
        };
        let mut i = 0usize;
        let (x, y, s) = conf(first);
        out.push(Config {
            x,
            y,
            theta: slice_centre(s, n),
        });
        // Unwrapped slice coordinate along the path, so θ interpolation follows the path.
        let mut unwrapped = vec![0i64; steps.len()];
        for w in 1..steps.len() {
            let d = steps[w].slice as i64 - steps[w - 1].slice as i64;
            let d = if d > 1 {
                d - n as i64
            } else if d < -1 {
                d + n as i64
            } else {
                d
            };
            unwrapped[w] = unwrapped[w - 1] + d;
        }
        while i + 1 < steps.len() {
            let mut best = i + 1;
            // Binary-ish scan from the far end keeps segment count low; linear is fine for
            // the short paths the breadth-first search gives.
            for j in (i + 2..steps.len()).rev() {
                if self.segment_free(phase, b, &steps[i], &steps[j], unwrapped[i], unwrapped[j])? {
                    best = j;
                    break;
                }
            }
            let (x, y, s) = conf(&steps[best]);
            let theta = slice_centre(steps[0].slice, n)
                + (unwrapped[best]) as f64 * std::f64::consts::TAU / n as f64;
            let _ = s;
            out.push(Config { x, y, theta });
            i = best;
        }
        Ok(out)
    }

    /// True when the straight segment between two path steps stays in free cells, sampled at
    /// a tenth of a cell in (x, y) and a tenth of a slice in θ.
    fn segment_free(
        &mut self,
        phase: Placement,
        b: usize,
        a: &StackStep,
        c: &StackStep,
        ua: i64,
        uc: i64,
    ) -> Result<bool, PlannerError> {
        let n = self.num_slices() as i64;
        let di = f64::from(c.i - a.i);
        let dj = f64::from(c.j - a.j);
        let ds = (uc - ua) as f64;
        let samples = ((di.abs().max(dj.abs()).max(ds.abs())) * 10.0)
            .ceil()
            .max(1.0) as usize;
        for t in 0..=samples {
            let f = t as f64 / samples as f64;
            let ci = (f64::from(a.i) + 0.5 + f * di).floor() as i64;
            let cj = (f64::from(a.j) + 0.5 + f * dj).floor() as i64;
            let us = ua as f64 + f * ds;
            // The slice of the interpolated θ (slice index along the unwrapped path).
            let s_rel = us.round() as i64;
            let s = (a.slice as i64 + (s_rel - ua)).rem_euclid(n) as usize;
            // At exact half-slice points θ lies on a boundary; both neighbours must be free.
            let boundary = (us - us.floor() - 0.5).abs() < 1e-9;
            let cs = match phase {
                Placement::Pickup => &mut self.pickup,
                Placement::Putdown => &mut self.putdown,
                Placement::Holding => {
                    return Err(PlannerError::Internal {
                        what: "grasp-plane path asked for the holding placement",
                    });
                }
            };
            if !cs
                .free(s, b, self.shapes, self.constraints)?
                .contains(ci, cj)
            {
                return Ok(false);
            }
            if boundary {
                let s2 = (a.slice as i64 + (us.floor() as i64 - ua)).rem_euclid(n) as usize;
                if !cs
                    .free(s2, b, self.shapes, self.constraints)?
                    .contains(ci, cj)
                {
                    return Ok(false);
                }
            }
        }
        Ok(true)
    }
}

#[inline]
fn j64(j: i32) -> i64 {
    i64::from(j)
}

/// The one cell `(i, j)` on a region of `like`'s size.
fn cell_region(like: &Region, i: i32, j: i32) -> Region {
    neighbourhood(like, i, j, 0)
}

/// The `(2r + 1)²` cells around `(i, j)` on a region of `like`'s size.
fn neighbourhood(like: &Region, i: i32, j: i32, r: i32) -> Region {
    Region::rect(
        like.width(),
        like.height(),
        i64::from(i - r),
        i64::from(j - r),
        i64::from(i + r + 1),
        i64::from(j + r + 1),
    )
}

/// The largest `r ≤ max` such that the `(2r + 1)²` square of cells around `(i, j)` lies in
/// `free` (0 when only the cell itself, or not even it, is free): the clearance in cells, a
/// lower bound of the distance from any point of the cell to the nearest blocked cell, in
/// cell sides.
fn clearance_cells(free: &Region, i: i32, j: i32, max: u32) -> u32 {
    let mut r = 0u32;
    while r < max {
        let q = r as i32 + 1;
        let row_free = |jj: i32| {
            free.row(jj)
                .iter()
                .any(|run| run.start <= i - q && run.end > i + q)
        };
        if !(j - q..=j + q).all(row_free) {
            break;
        }
        r += 1;
    }
    r
}

/// The configuration `length` metres from `g` along its approach axis (towards the flange).
pub(crate) fn along_axis(g: &Config, length: f64) -> Config {
    let (sin, cos) = g.theta.sin_cos();
    Config {
        x: g.x + length * cos,
        y: g.y + length * sin,
        theta: g.theta,
    }
}

/// The cells a ray from the centre of cell `(gi, gj)` along `dir` (unit, cell units) crosses,
/// in order (grid traversal: every cell the ray touches), up to the first cell of `goal`:
/// `(i, j, t)` with `t` the middle of the ray's chord through the cell (cells). `None` when the
/// ray leaves the `width × height` window before reaching `goal`.
fn ray_cells(
    gi: i32,
    gj: i32,
    dir: (f64, f64),
    width: u32,
    height: u32,
    goal: &Region,
) -> Option<Vec<(i32, i32, f64)>> {
    let (dx, dy) = dir;
    let (mut i, mut j) = (gi, gj);
    let step = |d: f64| if d > 0.0 { 1 } else { -1 };
    let (si, sj) = (step(dx), step(dy));
    // Ray parameter at which the next vertical / horizontal cell boundary is crossed.
    let first = |d: f64| {
        if d.abs() < 1e-12 {
            f64::INFINITY
        } else {
            0.5 / d.abs()
        }
    };
    let delta = |d: f64| {
        if d.abs() < 1e-12 {
            f64::INFINITY
        } else {
            1.0 / d.abs()
        }
    };
    let (mut ti, mut tj) = (first(dx), first(dy));
    let (di, dj) = (delta(dx), delta(dy));
    let mut t_in = 0.0;
    let mut out = Vec::new();
    loop {
        let t_out = ti.min(tj);
        if (i, j) != (gi, gj) && goal.contains(i64::from(i), i64::from(j)) {
            out.push((i, j, 0.5 * (t_in + t_out)));
            return Some(out);
        }
        out.push((i, j, 0.5 * (t_in + t_out)));
        // Through a corner both neighbours are crossed: step both (the corner cells are
        // touched only at a point; both are kept for soundness).
        if (ti - tj).abs() < 1e-12 {
            out.push((i + si, j, t_out));
            out.push((i, j + sj, t_out));
            i += si;
            j += sj;
            ti += di;
            tj += dj;
        } else if ti < tj {
            i += si;
            ti += di;
        } else {
            j += sj;
            tj += dj;
        }
        t_in = t_out;
        let outside = |i: i32, j: i32| {
            i < 0 || j < 0 || i64::from(i) >= i64::from(width) || i64::from(j) >= i64::from(height)
        };
        if outside(i, j) || out.iter().any(|&(a, b, _)| outside(a, b)) {
            return None;
        }
    }
}

/// The first cell of `region` in row `j` within `[a, b)`, if any.
fn first_in(region: &Region, j: i32, a: i32, b: i32) -> Option<i32> {
    region
        .row(j)
        .iter()
        .find(|r| r.end > a && r.start < b)
        .map(|r| r.start.max(a))
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use crate::cspace::BranchConstraint;
    use handey_projection::project;
    use handey_scene::{Scene, enumerate_feature_pairs};

    /// Forbids every cell of one phase, as a kinematic or as an arm constraint.
    struct ForbidAll {
        phase: Placement,
        kinematic: bool,
        width: u32,
        height: u32,
    }

    impl GraspPlaneConstraints for ForbidAll {
        fn branches(&self) -> usize {
            2
        }
        fn forbidden(
            &mut self,
            phase: Placement,
            _k: usize,
            _b: usize,
        ) -> Result<BranchConstraint, PlannerError> {
            if phase != self.phase {
                return Ok(BranchConstraint::default());
            }
            let all = Some(Region::full(self.width, self.height));
            Ok(if self.kinematic {
                BranchConstraint {
                    kinematic: all,
                    arm: None,
                }
            } else {
                BranchConstraint {
                    kinematic: None,
                    arm: all,
                }
            })
        }
    }

    /// The stage a pair of fig6 reaches when one phase is entirely forbidden: the reported
    /// stage must name the constraint that actually failed.
    fn stage_with(forbid: Option<(Placement, bool)>) -> (Stage, bool) {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/scenes/fig6-sample.ron"
        );
        let scene = Scene::load(path).unwrap();
        let pair = enumerate_feature_pairs(&scene.part.solid, &scene.gripper)
            .into_iter()
            .next()
            .unwrap();
        let projection = project(&scene, &pair).unwrap();
        let n = scene.resolution.theta_slices as usize;
        let mut shapes = SliceShapes::new(&scene.gripper, n, scene.resolution.cell);
        let (w, h) = (projection.frame.width, projection.frame.height);
        let mut forbid_all;
        let mut gripper_only = crate::cspace::GripperOnly;
        let constraints: &mut dyn GraspPlaneConstraints = match forbid {
            Some((phase, kinematic)) => {
                forbid_all = ForbidAll {
                    phase,
                    kinematic,
                    width: w,
                    height: h,
                };
                &mut forbid_all
            }
            None => &mut gripper_only,
        };
        let nb = constraints.branches();
        let mut search = PairSearch {
            pair: &pair,
            projection: &projection,
            pickup: PhaseCspace::new(Placement::Pickup, &projection.pickup, w, h, n, nb),
            putdown: PhaseCspace::new(Placement::Putdown, &projection.putdown, w, h, n, nb),
            shapes: &mut shapes,
            constraints,
            preferred_theta: std::f64::consts::FRAC_PI_2,
            options: SearchOptions::default(),
            stage: Stage::NoGraspRegion,
            exact: None,
            exact_budget: 0,
            exact_probes: 0,
            exact_exhausted: false,
            proven: false,
        };
        let found = search.run(|_| Ok(true)).unwrap();
        (search.stage, found.is_some())
    }

    /// Putdown constraints of two branches: branch 0 allows only `island` (no departure point
    /// in it), branch 1 forbids the cells of `half`.
    struct IslandAndHalf {
        island: Region,
        half: Region,
    }

    impl GraspPlaneConstraints for IslandAndHalf {
        fn branches(&self) -> usize {
            2
        }
        fn forbidden(
            &mut self,
            phase: Placement,
            _k: usize,
            b: usize,
        ) -> Result<BranchConstraint, PlannerError> {
            if phase == Placement::Pickup {
                return Ok(BranchConstraint::default());
            }
            let arm = if b == 0 {
                self.island.complement()
            } else {
                self.half.clone()
            };
            Ok(BranchConstraint {
                kinematic: None,
                arm: Some(arm),
            })
        }
    }

    /// A grasp whose departure fails in one branch and which is not free in the other must
    /// not rule out the seeds that are free in the other branch.
    #[test]
    fn an_untested_putdown_branch_keeps_its_seeds() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/scenes/fig6-sample.ron"
        );
        let scene = Scene::load(path).unwrap();
        let pair = enumerate_feature_pairs(&scene.part.solid, &scene.gripper)
            .into_iter()
            .next()
            .unwrap();
        let projection = project(&scene, &pair).unwrap();
        let n = scene.resolution.theta_slices as usize;
        let (w, h) = (projection.frame.width, projection.frame.height);
        // Branch 0 at putdown: everything but the departure points (so its search always
        // fails, having reached every seed of the grasp's component).
        let island = projection.departure_candidates.complement();
        let run = |half: Region| {
            let mut constraints = IslandAndHalf {
                island: island.clone(),
                half,
            };
            let mut shapes = SliceShapes::new(&scene.gripper, n, scene.resolution.cell);
            let mut search = PairSearch {
                pair: &pair,
                projection: &projection,
                pickup: PhaseCspace::new(Placement::Pickup, &projection.pickup, w, h, n, 2),
                putdown: PhaseCspace::new(Placement::Putdown, &projection.putdown, w, h, n, 2),
                shapes: &mut shapes,
                constraints: &mut constraints,
                preferred_theta: std::f64::consts::FRAC_PI_2,
                options: SearchOptions::default(),
                stage: Stage::NoGraspRegion,
                exact: None,
                exact_budget: 0,
                exact_probes: 0,
                exact_exhausted: false,
                proven: false,
            };
            let found = search.run(|_| Ok(true)).unwrap();
            (found, search.stage)
        };
        // Branch 1 unconstrained: the first grasp fails in branch 0 and departs in branch 1.
        let (found, _) = run(Region::empty(w, h));
        let c = found.unwrap();
        assert_eq!(c.branch_putdown, 1);
        let (gi, gj, slice) = (
            i64::from(c.departure_cells[0].i),
            i64::from(c.departure_cells[0].j),
            c.departure_cells[0].slice,
        );
        // Branch 1 now forbids a 5 × 5 box around that grasp: the grasp is untested in branch 1,
        // the other seeds are free there and must still be tried.
        let (found, stage) = run(Region::rect(w, h, gi - 2, gj - 2, gi + 3, gj + 3));
        let c = found.unwrap_or_else(|| panic!("no plan: {stage:?}"));
        assert_eq!(c.branch_putdown, 1);
        let g2 = (
            i64::from(c.departure_cells[0].i),
            i64::from(c.departure_cells[0].j),
        );
        // Elsewhere in the slice, or at another θ: the failed grasp did not rule out the other
        // seeds free in branch 1.
        assert!(
            (g2.0 - gi).abs() > 2 || (g2.1 - gj).abs() > 2 || c.departure_cells[0].slice != slice
        );
    }

    #[test]
    fn the_stage_names_the_constraint_that_failed() {
        assert_eq!(stage_with(None), (Stage::Planned, true));
        assert_eq!(
            stage_with(Some((Placement::Pickup, true))),
            (Stage::KinematicallyInfeasibleAtPickup, false)
        );
        assert_eq!(
            stage_with(Some((Placement::Putdown, true))),
            (Stage::KinematicallyInfeasibleAtPutdown, false)
        );
        assert_eq!(
            stage_with(Some((Placement::Pickup, false))),
            (Stage::ArmCollision, false)
        );
        assert_eq!(
            stage_with(Some((Placement::Putdown, false))),
            (Stage::ArmCollision, false)
        );
    }
}
