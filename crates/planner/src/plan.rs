//! The planner: feature pairs best first, each through named stages (projection, lazily
//! built C-spaces, search, exact verification, complete motion), and the domain outcome
//! ([`PlanOutcome`]) that the report ([`crate::PlanReport`]) is built from.

use std::time::Instant;

use glam::DAffine3;
use handey_kinematics::{Branch, Robot};
use handey_projection::{GraspPlaneProjection, project};
use handey_scene::{FeaturePair, Scene, enumerate_feature_pairs};
use handey_world::{Interpenetration, Placement, Worlds};

use crate::constraints::RobotConstraints;
use crate::cspace::{GraspPlaneConstraints, GripperOnly, PhaseCspace, SliceShapes};
use crate::error::PlannerError;
use crate::execution::{Execution, ExecutionOptions, RobotIdentity, plan_execution};
use crate::motion::{MotionFailure, MotionOptions, Motions, Segment};
use crate::report::{Counts, Timings};
use crate::search::{Candidate, Config, PairSearch, SearchOptions, Stage};
use crate::verify::{ArmModel, Verification, Verifier, VerifyOptions};

/// The robot side of a problem: the arm and, optionally, its orientation-range table.
#[derive(Debug, Clone, Copy)]
pub struct ArmInputs<'a> {
    /// The robot.
    pub robot: &'a Robot,
    /// The orientation-range table for this robot and gripper: it makes the kinematic
    /// constraint faster; the constraint is exact at the planner's resolution with or without
    /// it.
    pub table: Option<&'a handey_kinematics::Table>,
    /// Whether to add the arm-collision constraint (joint 1-3 regions, wrist circles).
    pub arm_collisions: bool,
}

/// Tunables of [`Planner`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanOptions {
    /// At most this many feature pairs are tried, best first.
    pub max_pairs: usize,
    /// Search tunables.
    pub search: SearchOptions,
    /// Verification step limits.
    pub verify: VerifyOptions,
    /// Plan the complete motion (gross motions, lift-off, set-down) when a robot is given;
    /// `false` plans the grasp, approach and departure only (the paper's grasp planner).
    pub complete_motion: bool,
    /// Tunables of the complete motion.
    pub motion: MotionOptions,
    /// A pair that fails at the scene's resolution for a reason the resolution can cause (the
    /// conservative rasters of the grasp and approach regions and of the C-space) is searched
    /// again at half the cell size and twice the θ slices, up to this many times.
    pub refine_levels: u32,
    /// Tunables of the execution sequence (time parameterisation, gripper timing).
    pub execution: ExecutionOptions,
}

impl Default for PlanOptions {
    fn default() -> Self {
        PlanOptions {
            max_pairs: 16,
            search: SearchOptions::default(),
            verify: VerifyOptions::default(),
            complete_motion: true,
            motion: MotionOptions::default(),
            refine_levels: 1,
            execution: ExecutionOptions::default(),
        }
    }
}

/// One feature pair as the planner tried it: the intermediate results, for figures and
/// inspection, and how far it got.
#[derive(Debug, Clone)]
pub struct PairDetail {
    /// The pair.
    pub pair: FeaturePair,
    /// Its rank in the stability order (0 = most stable).
    pub rank: usize,
    /// The resolution of the search recorded here (the scene's, or a refinement of it).
    pub resolution: handey_scene::Resolution,
    /// Its projection.
    pub projection: GraspPlaneProjection,
    /// The stage it reached.
    pub stage: Stage,
    /// Why it gave no plan, in words (empty for the planned pair).
    pub reason: String,
    /// The accepted candidate, if any.
    pub candidate: Option<Candidate>,
    /// Gripper-blocked slices that were built, per phase (slice index, region).
    pub blocked: [Vec<(usize, handey_scanline::Region)>; 2],
    /// Branch-free slices that were built, per phase (slice, branch, region).
    pub free: [Vec<(usize, usize, handey_scanline::Region)>; 2],
    /// Whether its "no plan" is proven for every resolution by exact disproofs (so no finer
    /// attempt is made).
    pub proven: bool,
}

/// The chosen plan, at full precision (the report rounds it).
#[derive(Debug, Clone)]
pub struct Planned {
    /// Index of its pair in [`PlanOutcome::pairs`].
    pub pair: usize,
    /// The grasp, approach and departure (grasp-plane configurations).
    pub candidate: Candidate,
    /// The IK branches at pickup and putdown (`None` for the gripper alone).
    pub branches: [Option<Branch>; 2],
    /// The family of the arm (names its branches; `None` for the gripper alone).
    pub arm_family: Option<handey_kinematics::ArmFamily>,
    /// The exact verification (passed).
    pub verification: Verification,
    /// The complete motion in execution order (empty without a robot or without
    /// [`PlanOptions::complete_motion`]).
    pub segments: Vec<Segment>,
    /// The complete motion as timed steps (with the gripper's), when it has segments.
    pub execution: Option<Execution>,
}

impl Planned {
    /// The name of a branch of this plan (`gripper-only` without a robot).
    pub fn branch_name(&self, b: Option<Branch>) -> String {
        match (b, self.arm_family) {
            (Some(b), Some(family)) => family.branch_name(b).to_string(),
            (Some(b), None) => b.name().to_string(),
            (None, _) => "gripper-only".to_string(),
        }
    }
}

/// A verified grasp whose complete motion failed (or was not attempted).
#[derive(Debug, Clone, PartialEq)]
pub struct GraspMotionFailure {
    /// First face of the pair.
    pub face_a: usize,
    /// Second face.
    pub face_b: usize,
    /// The grasp in the pair's grasp frame.
    pub grasp: Config,
    /// What failed.
    pub failure: MotionFailure,
}

/// What the planner found for one scene, at full precision: the plan (if any), every pair
/// tried, and the failures on the way. [`crate::PlanReport::new`] turns it into `plan.json`.
#[derive(Debug, Clone)]
pub struct PlanOutcome {
    /// The verified plan, if one exists.
    pub plan: Option<Planned>,
    /// Every pair tried, in order (the planned one last).
    pub pairs: Vec<PairDetail>,
    /// Verified grasps whose complete motion failed, in the order tried.
    pub motion_failures: Vec<GraspMotionFailure>,
    /// Candidate plans the exact verification refused, with the first failure of each.
    pub verification_failures: Vec<String>,
    /// Work counters.
    pub counts: Counts,
    /// Wall-clock times.
    pub timing: Timings,
    /// The robot planned for (`None` for the gripper alone).
    pub robot: Option<RobotIdentity>,
}

/// The HANDEY grasp planner for one scene. Does no file IO.
#[derive(Debug, Clone, Copy)]
pub struct Planner<'a> {
    scene: &'a Scene,
    arm: Option<ArmInputs<'a>>,
    options: PlanOptions,
}

impl<'a> Planner<'a> {
    /// A planner for `scene`; `arm` adds the robot (kinematics, arm collisions, IK in plans).
    pub fn new(scene: &'a Scene, arm: Option<ArmInputs<'a>>, options: PlanOptions) -> Planner<'a> {
        Planner {
            scene,
            arm,
            options,
        }
    }

    /// The feature pairs in the order they are tried.
    ///
    /// # Errors
    /// [`PlannerError::BadFeatures`] when the scene names a pair that is not graspable.
    pub fn feature_pairs(&self) -> Result<Vec<FeaturePair>, PlannerError> {
        let all = enumerate_feature_pairs(&self.scene.part.solid, &self.scene.gripper);
        match self.scene.features {
            None => Ok(all.into_iter().take(self.options.max_pairs).collect()),
            Some((a, b)) => {
                let (a, b) = (a.min(b), a.max(b));
                all.into_iter()
                    .find(|p| p.face_a == a && p.face_b == b)
                    .map(|p| vec![p])
                    .ok_or_else(|| PlannerError::BadFeatures {
                        part: self.scene.part.name.clone(),
                        face_a: a,
                        face_b: b,
                        reason: "not two opposite, overlapping faces whose distance fits the gripper's opening".to_string(),
                    })
            }
        }
    }

    /// Plans: tries the feature pairs best first and returns the first verified plan (with
    /// its complete motion when a robot is given), or the reasons why none exists.
    ///
    /// # Errors
    /// Malformed geometry or constraint failures (not the absence of a plan).
    pub fn plan(&self) -> Result<PlanOutcome, PlannerError> {
        let t_start = Instant::now();
        self.options.execution.validate()?;
        let worlds = Worlds::new(self.scene)?;
        check_resting_part(self.scene, &worlds)?;
        let mut run = Run::new(self, &worlds)?;
        for (rank, pair) in self.feature_pairs()?.into_iter().enumerate() {
            run.try_pair(rank, pair)?;
            if run.plan.is_some() {
                break;
            }
        }
        let mut outcome = run.finish();
        if let Some(arm) = &self.arm {
            outcome.robot = Some(RobotIdentity::new(self.scene, arm.robot));
            // 5. The execution sequence: every segment timed, the gripper steps between.
            let t_exec = Instant::now();
            let execution =
                plan_execution(self.scene, arm.robot, &outcome, &self.options.execution)?;
            if let Some(plan) = outcome.plan.as_mut() {
                plan.execution = execution;
            }
            outcome.timing.execution_ms = ms(t_exec);
        }
        outcome.timing.total_ms = ms(t_start);
        Ok(outcome)
    }
}

/// The state of one [`Planner::plan`] call, shared by the pairs it tries.
struct Run<'p, 'a> {
    planner: &'p Planner<'a>,
    worlds: &'p Worlds,
    /// Swept footprints per refinement level (0: the scene's resolution).
    shapes: Vec<SliceShapes>,
    arm_spaces: Option<[handey_armspace::ArmSpace; 2]>,
    motions: Option<Motions<'p>>,
    budget: MotionBudget,
    pairs: Vec<PairDetail>,
    plan: Option<Planned>,
    motion_failures: Vec<GraspMotionFailure>,
    verification_failures: Vec<String>,
    counts: Counts,
    timing: Timings,
}

/// The per-plan budget of complete-motion attempts ([`MotionOptions::max_attempts`]).
#[derive(Debug, Clone, Copy)]
struct MotionBudget {
    used: usize,
    max: usize,
}

impl<'p, 'a> Run<'p, 'a> {
    /// Stage 0: what every pair shares: the swept footprints, the arm's joint regions, the
    /// gross-motion context (checks the start and final configurations).
    fn new(planner: &'p Planner<'a>, worlds: &'p Worlds) -> Result<Self, PlannerError> {
        let scene = planner.scene;
        let mut timing = Timings::default();
        let t_arm = Instant::now();
        let arm_spaces = planner.arm_spaces(worlds)?;
        timing.slices_ms += ms(t_arm);
        let t_motion = Instant::now();
        let motions = match &planner.arm {
            Some(a) if planner.options.complete_motion => Some(Motions::new(
                scene,
                a.robot,
                worlds,
                planner.options.motion,
            )?),
            _ => None,
        };
        timing.motion_ms += ms(t_motion);
        Ok(Run {
            planner,
            worlds,
            shapes: vec![SliceShapes::new(
                &scene.gripper,
                scene.resolution.theta_slices as usize,
                scene.resolution.cell,
            )],
            arm_spaces,
            motions,
            budget: MotionBudget {
                used: 0,
                max: planner.options.motion.max_attempts,
            },
            pairs: Vec::new(),
            plan: None,
            motion_failures: Vec::new(),
            verification_failures: Vec::new(),
            counts: Counts::default(),
            timing,
        })
    }

    /// One pair: an attempt at the scene's resolution and, when it fails for a reason the
    /// resolution can cause, at finer ones ([`PlanOptions::refine_levels`]); records the last
    /// attempt.
    fn try_pair(&mut self, rank: usize, pair: FeaturePair) -> Result<(), PlannerError> {
        let base = self.planner.scene;
        self.counts.pairs_tried += 1;
        let mut level = 0u32;
        let mut refined: Option<Scene> = None;
        loop {
            let scene = refined.as_ref().unwrap_or(base);
            let (mut detail, found) = self.attempt(scene, level as usize, rank, pair.clone())?;
            let finer = refined_resolution(&base.resolution, level + 1);
            let retry = found.is_none()
                && !detail.proven
                && level < self.planner.options.refine_levels
                && detail.stage.resolution_sensitive()
                && finer.is_some();
            if !retry {
                if level > 0 && found.is_none() {
                    detail.reason = format!(
                        "{} (also at {:.2} mm cells and {} θ slices)",
                        detail.reason,
                        detail.resolution.cell * 1e3,
                        detail.resolution.theta_slices
                    );
                }
                self.record(detail, found);
                return Ok(());
            }
            let mut s = base.clone();
            if let Some(r) = finer {
                s.resolution = r;
            }
            refined = Some(s);
            level += 1;
        }
    }

    /// Records one pair's final attempt (and the plan, when it has one).
    fn record(&mut self, detail: PairDetail, found: Option<Found>) {
        let index = self.pairs.len();
        let has_arm = self.planner.arm.is_some();
        if let (Some(c), Some((verification, segments))) = (&detail.candidate, found) {
            self.plan = Some(Planned {
                pair: index,
                candidate: c.clone(),
                branches: [
                    branch(has_arm, c.branch_pickup),
                    branch(has_arm, c.branch_putdown),
                ],
                arm_family: self.planner.arm.map(|a| a.robot.family()),
                verification,
                segments,
                execution: None,
            });
        }
        self.pairs.push(detail);
    }

    /// One search of `pair` at `scene`'s resolution (refinement `level`): project, constrain,
    /// search (verifying each candidate and planning its complete motion).
    fn attempt(
        &mut self,
        scene: &Scene,
        level: usize,
        rank: usize,
        pair: FeaturePair,
    ) -> Result<(PairDetail, Option<Found>), PlannerError> {
        let planner = self.planner;
        let num_slices = scene.resolution.theta_slices as usize;
        while self.shapes.len() <= level {
            self.shapes.push(SliceShapes::new(
                &scene.gripper,
                num_slices,
                scene.resolution.cell,
            ));
        }
        let Some(shapes) = self.shapes.get_mut(level) else {
            return Err(PlannerError::Internal {
                what: "slice shapes of a refinement level",
            });
        };

        // 1. Projection into the grasp plane.
        let t0 = Instant::now();
        let projection = project(scene, &pair).map_err(|e| PlannerError::Projection {
            face_a: pair.face_a,
            face_b: pair.face_b,
            source: e,
        })?;
        self.timing.projection_ms += ms(t0);

        // 2. The kinematic and arm constraints of the pair's grasp frames.
        let poses_world_grasp = Placement::ENDS.map(|at| {
            self.worlds
                .at(at)
                .pose_world_part()
                .copied()
                .unwrap_or(DAffine3::IDENTITY)
                * pair.frame.pose_object_grasp
        });
        let t_c = Instant::now();
        let mut constraints: Box<dyn GraspPlaneConstraints> = match &planner.arm {
            Some(arm) => Box::new(RobotConstraints::new(
                scene,
                arm,
                &projection,
                poses_world_grasp,
                num_slices,
                self.arm_spaces.as_mut(),
            )),
            None => Box::new(GripperOnly),
        };
        self.timing.slices_ms += ms(t_c);

        // 3. The search, each candidate checked exactly (and its complete motion planned).
        let verifier = Verifier {
            gripper: &scene.gripper,
            frame: &pair.frame,
            feature_distance: pair.distance,
            faces: [&pair.rings_a, &pair.rings_b],
            worlds: self.worlds,
            arm: planner.arm.map(|a| ArmModel {
                robot: a.robot,
                pose_world_base: scene.robot.base.to_affine(),
                pose_flange_gripper: scene.gripper.pose_flange_gripper(),
            }),
            options: planner.options.verify,
        };
        let nb = constraints.branches();
        let (w, h) = (projection.frame.width, projection.frame.height);
        let mut search = PairSearch {
            pair: &pair,
            projection: &projection,
            pickup: PhaseCspace::new(Placement::Pickup, &projection.pickup, w, h, num_slices, nb),
            putdown: PhaseCspace::new(
                Placement::Putdown,
                &projection.putdown,
                w,
                h,
                num_slices,
                nb,
            ),
            shapes,
            constraints: constraints.as_mut(),
            preferred_theta: preferred_theta(&poses_world_grasp),
            options: planner.options.search,
            stage: Stage::NoGraspRegion,
            exact: Some(&verifier),
            exact_budget: planner.options.search.max_exact_probes,
            exact_probes: 0,
            exact_exhausted: false,
            proven: false,
        };
        let mut check = GraspCheck {
            pair: &pair,
            verifier: &verifier,
            motions: self.motions.as_ref(),
            has_arm: planner.arm.is_some(),
            budget: &mut self.budget,
            motion_failures: &mut self.motion_failures,
            verification_failures: &mut self.verification_failures,
            verify_ms: 0.0,
            motion_ms: 0.0,
            verified: 0,
            pair_motion_failures: 0,
            last: None,
        };
        let t1 = Instant::now();
        let found = search.run(|cand| check.check(cand))?;
        let search_total = ms(t1);

        // 4. Bookkeeping: times, counts, the stage and its reason.
        let slices_ms =
            search.pickup.build_ms + search.putdown.build_ms + search.constraints.build_ms();
        self.timing.slices_ms += slices_ms;
        self.timing.verification_ms += check.verify_ms;
        self.timing.motion_ms += check.motion_ms;
        self.timing.search_ms +=
            (search_total - slices_ms - check.verify_ms - check.motion_ms).max(0.0);
        self.counts.candidates_verified += check.verified;
        self.counts.add(&search.pickup.counts);
        self.counts.add(&search.putdown.counts);
        self.counts.exact_probes += search.exact_probes as u64;
        let exact_exhausted = search.exact_exhausted;
        let proven = search.proven;
        let mut stage = search.stage;
        if found.is_none() && check.pair_motion_failures > 0 {
            stage = stage.max(Stage::MotionFailed);
        }
        let blocked = [
            collect_blocked(&search.pickup, num_slices),
            collect_blocked(&search.putdown, num_slices),
        ];
        let free = [
            collect_free(&search.pickup, num_slices, nb),
            collect_free(&search.putdown, num_slices, nb),
        ];
        let last = check.last.take();
        // The search and the check borrow the run's shapes, budget and arm spaces.
        drop(search);
        drop(check);
        drop(constraints);
        let reason = match &found {
            Some(_) => String::new(),
            None => {
                let mut reason = self.reason(stage, last.as_ref());
                if stage == Stage::NoGraspRegion && pair.kind() != "face-face" {
                    reason = format!(
                        "no grasp region: the inscribed finger circle fits inside face {} while meeting the {} nowhere",
                        pair.face_a,
                        if pair.kind() == "face-edge" {
                            "edge's projection"
                        } else {
                            "vertex's projection"
                        }
                    );
                }
                if exact_exhausted {
                    reason = format!(
                        "{reason} (the exact probes of the configurations the rasters block stopped at SearchOptions::max_exact_probes = {})",
                        planner.options.search.max_exact_probes
                    );
                }
                // The binding constraint of a kinematic or arm rejection (diagnose.rs).
                if let Some(arm) = &planner.arm
                    && let Some(cause) =
                        crate::diagnose::rejection_cause(&crate::diagnose::Rejected {
                            scene,
                            robot: arm.robot,
                            worlds: self.worlds,
                            pair: &pair,
                            projection: &projection,
                            stage,
                            preferred_theta: preferred_theta(&poses_world_grasp),
                        })
                {
                    reason = format!("{reason}: {cause}");
                }
                reason
            }
        };
        let detail = PairDetail {
            pair,
            rank,
            resolution: scene.resolution,
            projection,
            stage,
            reason,
            candidate: found.clone(),
            blocked,
            free,
            proven,
        };
        Ok((detail, found.and(last)))
    }

    /// Why a pair that reached `stage` gave no plan, in words.
    fn reason(&self, stage: Stage, last: Option<&(Verification, Vec<Segment>)>) -> String {
        let mut reason = stage.explain().to_string();
        if stage == Stage::MotionFailed
            && let Some(f) = self.motion_failures.last()
        {
            let segment = f.failure.segment.map_or("not_attempted", |s| s.as_str());
            reason = format!("{reason}: last, {segment}: {}", f.failure.reason);
        }
        if stage == Stage::VerificationFailed
            && let Some((v, _)) = last
            && let Some(f) = v.paths.iter().find_map(|p| p.failure.clone())
        {
            reason = format!("{reason}: {f}");
        }
        reason
    }

    fn finish(self) -> PlanOutcome {
        PlanOutcome {
            plan: self.plan,
            pairs: self.pairs,
            motion_failures: self.motion_failures,
            verification_failures: self.verification_failures,
            counts: self.counts,
            timing: self.timing,
            robot: None,
        }
    }
}

/// The check of each candidate a pair's search finds: the exact verification, then (with a
/// robot and within the budget) the complete motion. Accepts the first that passes both.
struct GraspCheck<'c, 'v> {
    pair: &'c FeaturePair,
    verifier: &'c Verifier<'v>,
    motions: Option<&'c Motions<'v>>,
    has_arm: bool,
    budget: &'c mut MotionBudget,
    motion_failures: &'c mut Vec<GraspMotionFailure>,
    verification_failures: &'c mut Vec<String>,
    verify_ms: f64,
    motion_ms: f64,
    verified: usize,
    pair_motion_failures: usize,
    /// The last candidate's verification and, when it got one, its complete motion.
    last: Option<(Verification, Vec<Segment>)>,
}

impl GraspCheck<'_, '_> {
    fn check(&mut self, cand: &Candidate) -> Result<bool, PlannerError> {
        let tv = Instant::now();
        let bp = branch(self.has_arm, cand.branch_pickup);
        let bd = branch(self.has_arm, cand.branch_putdown);
        let v = self
            .verifier
            .verify(&cand.approach, &cand.departure, bp, bd);
        self.verify_ms += ms(tv);
        self.verified += 1;
        if let Some(f) = v.paths.iter().find_map(|p| p.failure.clone()) {
            self.verification_failures
                .push(format!("{}: {f}", self.pair.label()));
        }
        let mut ok = v.passed;
        let mut segments = Vec::new();
        if let (true, Some(m), Some(bp), Some(bd)) = (ok, self.motions, bp, bd) {
            let tm = Instant::now();
            let result = if self.budget.used < self.budget.max {
                self.budget.used += 1;
                m.complete(self.verifier, cand, &v, [bp, bd])
            } else {
                Err(MotionFailure {
                    segment: None,
                    reason: format!(
                        "the budget of {} complete-motion attempts per plan is spent (MotionOptions::max_attempts)",
                        self.budget.max
                    ),
                })
            };
            match result {
                Ok(s) => segments = s,
                Err(failure) => {
                    ok = false;
                    self.pair_motion_failures += 1;
                    self.motion_failures.push(GraspMotionFailure {
                        face_a: self.pair.face_a,
                        face_b: self.pair.face_b,
                        grasp: cand.grasp,
                        failure,
                    });
                }
            }
            self.motion_ms += ms(tm);
        }
        self.last = Some((v, segments));
        Ok(ok)
    }
}

impl Planner<'_> {
    /// The joint 1-3 regions of both phases (pickup, putdown), when arm collisions are on.
    fn arm_spaces(
        &self,
        worlds: &Worlds,
    ) -> Result<Option<[handey_armspace::ArmSpace; 2]>, PlannerError> {
        let scene = self.scene;
        // An arm without a spherical wrist has no wrist circles: its links are checked
        // exactly at the configurations the search visits (the exact probes and the verifier).
        let Some(a) = self
            .arm
            .filter(|a| a.arm_collisions && a.robot.opw_parameters().is_some())
        else {
            return Ok(None);
        };
        let base = scene.robot.base.to_affine();
        let err = |e: handey_armspace::ArmspaceError| PlannerError::Armspace {
            what: "joint regions",
            source: e,
        };
        let mk = |at: Placement| -> Result<handey_armspace::ArmSpace, PlannerError> {
            handey_armspace::ArmSpace::new(
                a.robot,
                base,
                worlds.at(at),
                handey_armspace::ArmResolution::default(),
            )
            .map_err(err)
        };
        Ok(Some([mk(Placement::Pickup)?, mk(Placement::Putdown)?]))
    }

    /// Every stage of the C-space of `pair` for inspection (`handey cspace`): the projection,
    /// the parts' swept footprints per slice, and per phase and slice the gripper C-space
    /// obstacle (union of the four parts' O ⊕ −R, cells outside the window free) and the full
    /// slice (cells free in no branch once the border band, kinematic and arm constraints are
    /// added).
    ///
    /// # Errors
    /// As [`Planner::plan`].
    pub fn cspace_dump(&self, pair: &FeaturePair) -> Result<CspaceDump, PlannerError> {
        self.build_cspace(pair, true)
    }

    /// The full C-space of `pair` as the planner builds it: every θ slice of both phases, every
    /// branch (gripper, border, kinematic and arm constraints). Like [`Planner::cspace_dump`]
    /// without the border-less gripper slices (`gripper` is empty).
    ///
    /// # Errors
    /// As [`Planner::plan`].
    pub fn full_cspace(&self, pair: &FeaturePair) -> Result<CspaceDump, PlannerError> {
        self.build_cspace(pair, false)
    }

    /// The window of `pair`'s grasp-plane projection as [`handey_projection::project`] sizes
    /// it (the part's projection grown by the gripper's reach and the default margin, at the
    /// scene's cell), without projecting anything: cheap, for sizing a dump before it starts.
    ///
    /// # Errors
    /// [`PlannerError::Projection`] when the window cannot be built (too fine a resolution).
    pub fn window(&self, pair: &FeaturePair) -> Result<handey_scanline::Frame, PlannerError> {
        let scene = self.scene;
        let pose_grasp_object = pair.frame.pose_object_grasp.inverse();
        let (lo, hi) = scene.part.solid.vertices().iter().fold(
            (
                glam::DVec2::splat(f64::INFINITY),
                glam::DVec2::splat(f64::NEG_INFINITY),
            ),
            |(lo, hi), v| {
                let p = pose_grasp_object.transform_point3(*v).truncate();
                (lo.min(p), hi.max(p))
            },
        );
        let gripper = &scene.gripper;
        let spec = handey_projection::WindowSpec {
            cell: scene.resolution.cell,
            reach: handey_projection::gripper_reach(gripper),
            margin: handey_projection::ProjectionOptions::default().margin_circumscribed_radii
                * gripper.circumscribed_radius(),
        };
        handey_projection::window_frame(lo, hi, spec).map_err(|e| PlannerError::Projection {
            face_a: pair.face_a,
            face_b: pair.face_b,
            source: e,
        })
    }

    /// [`Planner::cspace_dump`] one piece at a time, for dumps too large for memory: `sink`
    /// gets the projection first (before any slice is built: the place to refuse a dump
    /// that would be too large), then the parts' footprints of every slice, then, for each
    /// phase of `phases` (pickup, putdown) and each slice, that slice's gripper C-space
    /// obstacle and full slice. Each slice is forgotten once `sink` has seen it, so memory
    /// holds one slice's regions (and the footprints), not the whole dump. The items are
    /// the same as [`Planner::cspace_dump`]'s.
    ///
    /// # Errors
    /// As [`Planner::plan`], and whatever `sink` returns (which stops the dump).
    pub fn cspace_dump_each<E: From<PlannerError>>(
        &self,
        pair: &FeaturePair,
        phases: [bool; 2],
        sink: impl FnMut(DumpItem<'_>) -> Result<(), E>,
    ) -> Result<(), E> {
        self.stream_cspace(pair, true, phases, sink)
    }

    /// The kinematic and the arm-collision constraint of `pair` at `phase`, θ slice `k`,
    /// configuration branch `b`, over the pair's whole window — the planner evaluates them
    /// only on the cells still free for the gripper; figures show them everywhere. `None`:
    /// nothing forbidden (always for the gripper alone, and for the arm without arm
    /// collisions).
    ///
    /// # Errors
    /// As [`Planner::plan`]; [`PlannerError::Internal`] for a slice or branch out of range.
    pub fn constraints_over_window(
        &self,
        pair: &FeaturePair,
        phase: Placement,
        k: usize,
        b: usize,
    ) -> Result<WindowConstraints, PlannerError> {
        let projection = project(self.scene, pair).map_err(|e| PlannerError::Projection {
            face_a: pair.face_a,
            face_b: pair.face_b,
            source: e,
        })?;
        let mut out = self.constraints_over_window_at(pair, &projection, &[(phase, k, b)])?;
        Ok(out.pop().unwrap_or((None, None)))
    }

    /// [`Planner::constraints_over_window`] at both phases at once (`slices`: the θ slice and
    /// branch at pickup, then at putdown) with the pair's projection as the planner built it
    /// (`PairDetail::projection`): the worlds and the arm's joint regions are built once.
    ///
    /// # Errors
    /// As [`Planner::constraints_over_window`].
    pub fn constraints_over_window_both(
        &self,
        pair: &FeaturePair,
        projection: &GraspPlaneProjection,
        slices: [(usize, usize); 2],
    ) -> Result<[WindowConstraints; 2], PlannerError> {
        let [(kp, bp), (kd, bd)] = slices;
        let mut out = self
            .constraints_over_window_at(
                pair,
                projection,
                &[(Placement::Pickup, kp, bp), (Placement::Putdown, kd, bd)],
            )?
            .into_iter();
        let mut next = || out.next().unwrap_or((None, None));
        Ok([next(), next()])
    }

    /// [`Planner::constraints_over_window`] for each `(phase, slice, branch)` of `asks`, in
    /// order, with the pair's projection as the planner built it (the worlds and the arm's
    /// joint regions built once for all). One call per phase from two threads computes the
    /// phases in parallel (the planner itself is single-threaded).
    ///
    /// # Errors
    /// As [`Planner::constraints_over_window`].
    pub fn constraints_over_window_at(
        &self,
        pair: &FeaturePair,
        projection: &GraspPlaneProjection,
        asks: &[(Placement, usize, usize)],
    ) -> Result<Vec<WindowConstraints>, PlannerError> {
        let scene = self.scene;
        let n = scene.resolution.theta_slices as usize;
        let Some(arm) = &self.arm else {
            return Ok(vec![(None, None); asks.len()]);
        };
        if asks.iter().any(|&(_, k, _)| k >= n) {
            return Err(PlannerError::Internal {
                what: "slice index out of range",
            });
        }
        let worlds = Worlds::new(scene)?;
        let mut arm_spaces = self.arm_spaces(&worlds)?;
        let poses = [
            scene.part.pickup.to_affine() * pair.frame.pose_object_grasp,
            scene.part.putdown.to_affine() * pair.frame.pose_object_grasp,
        ];
        let mut constraints =
            RobotConstraints::new(scene, arm, projection, poses, n, arm_spaces.as_mut());
        if asks.iter().any(|&(_, _, b)| b >= constraints.branches()) {
            return Err(PlannerError::Internal {
                what: "branch index out of range",
            });
        }
        let (w, h) = (projection.frame.width, projection.frame.height);
        let everywhere = handey_scanline::Region::empty(w, h).complement();
        asks.iter()
            .map(|&(phase, k, b)| {
                // One branch only: only its interval IK (see `kinematic_branch_within`).
                let kinematic =
                    Some(constraints.kinematic_branch_within(phase, k, b, &everywhere)?);
                let arm = constraints.arm_within(phase, k, b, &everywhere)?;
                Ok((kinematic, arm))
            })
            .collect()
    }

    fn build_cspace(
        &self,
        pair: &FeaturePair,
        gripper_slices: bool,
    ) -> Result<CspaceDump, PlannerError> {
        let mut projection = None;
        let mut part_shapes = Vec::new();
        let mut gripper = [Vec::new(), Vec::new()];
        let mut full = [Vec::new(), Vec::new()];
        self.stream_cspace(pair, gripper_slices, [true, true], |item| {
            match item {
                DumpItem::Projection(p) => projection = Some(p.clone()),
                DumpItem::Parts { shapes, .. } => part_shapes.push(shapes.clone()),
                DumpItem::Slice {
                    phase,
                    gripper: g,
                    full: f,
                    ..
                } => {
                    let pi = phase.index();
                    if let (Some(list), Some(g)) = (gripper.get_mut(pi), g) {
                        list.push(g.clone());
                    }
                    if let Some(list) = full.get_mut(pi) {
                        list.push(f.clone());
                    }
                }
            }
            Ok::<(), PlannerError>(())
        })?;
        let projection = projection.ok_or(PlannerError::Internal {
            what: "C-space dump without its projection",
        })?;
        Ok(CspaceDump {
            projection,
            part_shapes,
            gripper,
            full,
        })
    }

    /// The C-space of `pair`, piece by piece (see [`Planner::cspace_dump_each`]);
    /// `gripper_slices` adds the border-less gripper C-space obstacles.
    fn stream_cspace<E: From<PlannerError>>(
        &self,
        pair: &FeaturePair,
        gripper_slices: bool,
        phases: [bool; 2],
        mut sink: impl FnMut(DumpItem<'_>) -> Result<(), E>,
    ) -> Result<(), E> {
        let scene = self.scene;
        let n = scene.resolution.theta_slices as usize;
        let projection = project(scene, pair).map_err(|e| PlannerError::Projection {
            face_a: pair.face_a,
            face_b: pair.face_b,
            source: e,
        })?;
        sink(DumpItem::Projection(&projection))?;
        let worlds = Worlds::new(scene).map_err(PlannerError::from)?;
        let mut arm_spaces = self.arm_spaces(&worlds)?;
        let poses = [
            scene.part.pickup.to_affine() * pair.frame.pose_object_grasp,
            scene.part.putdown.to_affine() * pair.frame.pose_object_grasp,
        ];
        let mut constraints: Box<dyn GraspPlaneConstraints> = match &self.arm {
            Some(arm) => Box::new(RobotConstraints::new(
                scene,
                arm,
                &projection,
                poses,
                n,
                arm_spaces.as_mut(),
            )),
            None => Box::new(GripperOnly),
        };
        let nb = constraints.branches();
        let mut shapes = SliceShapes::new(&scene.gripper, n, scene.resolution.cell);
        let (w, h) = (projection.frame.width, projection.frame.height);
        for k in 0..n {
            sink(DumpItem::Parts {
                k,
                shapes: shapes.get(k)?,
            })?;
        }
        for (pi, (phase, obstacles)) in [
            (Placement::Pickup, &projection.pickup),
            (Placement::Putdown, &projection.putdown),
        ]
        .into_iter()
        .enumerate()
        {
            if !phases.get(pi).copied().unwrap_or(false) {
                continue;
            }
            let mut cs = PhaseCspace::new(phase, obstacles, w, h, n, nb);
            for k in 0..n {
                let gripper = if gripper_slices {
                    let mut slice = handey_scanline::CspaceSlice::new(w, h);
                    for (part, shape) in handey_scene::GripperPart::ALL.iter().zip(shapes.get(k)?) {
                        slice.add_obstacle(obstacles.part(*part), shape);
                    }
                    Some(slice.finish())
                } else {
                    None
                };
                let mut any_free = handey_scanline::Region::empty(w, h);
                for b in 0..nb {
                    any_free.union_with(cs.free(k, b, &mut shapes, constraints.as_mut())?);
                }
                let full = any_free.complement();
                drop(any_free);
                cs.release(k);
                constraints.release(phase, k);
                sink(DumpItem::Slice {
                    phase,
                    k,
                    gripper: gripper.as_ref(),
                    full: &full,
                })?;
            }
        }
        Ok(())
    }
}

/// The kinematic and the arm-collision constraint of one slice and branch over the whole
/// window (see [`Planner::constraints_over_window`]).
pub type WindowConstraints = (
    Option<handey_scanline::Region>,
    Option<handey_scanline::Region>,
);

/// Refuses a scene whose part, where it rests at pickup or putdown, overlaps the interior of a
/// scene object (touching, as on a table, is fine): no grasp could be collision-free there,
/// and the pairs would all be rejected for reasons that do not say why.
///
/// # Errors
/// [`PlannerError::PartOverlapsObstacle`] naming the phase, the part and the object.
fn check_resting_part(scene: &Scene, worlds: &Worlds) -> Result<(), PlannerError> {
    for phase in Placement::ENDS {
        if let Some((obstacle, how)) = worlds.at(phase).part_interpenetration() {
            return Err(PlannerError::PartOverlapsObstacle {
                phase,
                part: scene.part.name.clone(),
                obstacle: obstacle.name().to_string(),
                how: match how {
                    Interpenetration::Depth(d) => format!("by {:.3} mm", d * 1e3),
                    Interpenetration::Containment => "one inside the other".to_string(),
                },
            });
        }
    }
    Ok(())
}

/// One piece of a streamed C-space dump ([`Planner::cspace_dump_each`]), in order: the
/// projection, the footprints of every slice, then the slices of each phase.
#[derive(Debug, Clone, Copy)]
pub enum DumpItem<'r> {
    /// The projection (window, per-part obstacles, candidate regions), before any slice.
    Projection(&'r GraspPlaneProjection),
    /// Slice `k`'s four parts' footprints ([`handey_scene::GripperPart::ALL`] order).
    Parts {
        /// The slice.
        k: usize,
        /// The footprints.
        shapes: &'r [handey_scanline::Shape; 4],
    },
    /// Slice `k` of `phase`.
    Slice {
        /// Pickup or putdown.
        phase: Placement,
        /// The slice.
        k: usize,
        /// The gripper C-space obstacle (see [`CspaceDump::gripper`]).
        gripper: Option<&'r handey_scanline::Region>,
        /// The cells free in no branch (see [`CspaceDump::full`]).
        full: &'r handey_scanline::Region,
    },
}

/// The stages of one pair's C-space (see [`Planner::cspace_dump`]).
#[derive(Debug, Clone)]
pub struct CspaceDump {
    /// The projection (window, per-part obstacles, candidate regions).
    pub projection: GraspPlaneProjection,
    /// Per slice, the four parts' footprints ([`handey_scene::GripperPart::ALL`] order).
    pub part_shapes: Vec<[handey_scanline::Shape; 4]>,
    /// Per phase (pickup, putdown), per slice: the gripper C-space obstacle.
    pub gripper: [Vec<handey_scanline::Region>; 2],
    /// Per phase, per slice: cells free in no branch (gripper, border, kinematics, arm).
    pub full: [Vec<handey_scanline::Region>; 2],
}

/// The tool description of a gripper for the orientation-range tables: its transform flange ←
/// gripper and its fingerprint. The name is derived from the fingerprint, so the same gripper
/// given inline or in a file shares one table.
pub fn tool_spec(gripper: &handey_scene::Gripper, source: &str) -> handey_kinematics::ToolSpec {
    let fingerprint = gripper.fingerprint();
    handey_kinematics::ToolSpec {
        name: format!(
            "gripper-{}",
            fingerprint.chars().take(8).collect::<String>()
        ),
        fingerprint,
        source: source.to_string(),
        pose_flange_gripper: gripper.pose_flange_gripper(),
    }
}

/// A planned grasp's verification and complete motion.
type Found = (Verification, Vec<Segment>);

/// The resolution of refinement `level` of `base`: half the cell and twice the θ slices per
/// level, `None` beyond the accepted ranges.
fn refined_resolution(
    base: &handey_scene::Resolution,
    level: u32,
) -> Option<handey_scene::Resolution> {
    let factor = 2u32.checked_pow(level)?;
    let cell = base.cell / f64::from(factor);
    let theta_slices = base.theta_slices.checked_mul(factor)?;
    (cell >= handey_scene::MIN_CELL && theta_slices <= handey_scene::MAX_THETA_SLICES)
        .then_some(handey_scene::Resolution { cell, theta_slices })
}

/// The branch of index `b` with a robot, `None` for the gripper alone.
fn branch(has_arm: bool, b: usize) -> Option<Branch> {
    if has_arm {
        u8::try_from(b).ok().and_then(Branch::from_index)
    } else {
        None
    }
}

fn collect_blocked(cs: &PhaseCspace<'_>, n: usize) -> Vec<(usize, handey_scanline::Region)> {
    (0..n)
        .filter_map(|k| cs.built_blocked(k).map(|r| (k, r.clone())))
        .collect()
}

fn collect_free(
    cs: &PhaseCspace<'_>,
    n: usize,
    nb: usize,
) -> Vec<(usize, usize, handey_scanline::Region)> {
    let mut out = Vec::new();
    for k in 0..n {
        for b in 0..nb {
            if let Some(r) = cs.built_free(k, b) {
                out.push((k, b, r.clone()));
            }
        }
    }
    out
}

/// The θ whose in-plane flange direction points most upwards (world +z), summed over the
/// phases: the gripper then comes from above, away from the table.
fn preferred_theta(poses_world_grasp: &[DAffine3]) -> f64 {
    let (mut uz, mut vz) = (0.0, 0.0);
    for p in poses_world_grasp {
        uz += p.matrix3.x_axis.z;
        vz += p.matrix3.y_axis.z;
    }
    if uz.abs() < 1e-12 && vz.abs() < 1e-12 {
        0.0
    } else {
        vz.atan2(uz)
    }
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}
