//! The complete pick-and-place motion around a verified grasp: the three gross motions in joint
//! space (start → approach point with the empty gripper, the transit holding the part, departure
//! point → final configuration; `handey-gross` RRT-Connect with exact checks) and the part's
//! lift-off from its support and set-down onto it (Cartesian), each then verified by an
//! independent exact check at fine steps (this crate's [`World`], not the gross planner's model).

use glam::{DAffine3, DVec3};
use handey_gross::{CollisionModel, GrossError, PlannerSettings, Resolution};
use handey_kinematics::{Branch, Robot};
use handey_scene::{GripperPart, Scene};
use handey_world::{MovingSolid, Placement, World, Worlds, affine_to_parry};
use parry3d_f64::query::intersection_test;

use crate::error::PlannerError;
use crate::search::Candidate;
use crate::verify::{
    ArmModel, CLOSED_GAP_M, PathCheck, Verification, Verifier, VerifyOptions, link_hit,
    sphere_meets_any,
};

/// Tunables of the complete motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionOptions {
    /// How far (m) the part is lifted off its support at pickup, and lowered onto it at
    /// putdown, along a straight line before and after the transit.
    pub lift_m: f64,
    /// The gross-motion planner (seed, iteration bound, its motion check: certified free at
    /// every configuration by default, `handey_gross::MotionCheck`).
    pub gross: PlannerSettings,
    /// Try tilted lift-off and set-down directions when straight up is blocked (`false`:
    /// vertical only, the usual choice of a pick-and-place cell).
    pub tilted_lifts: bool,
    /// At most this many grasps get a complete-motion attempt per plan (over all feature
    /// pairs): a gross motion that does not exist costs the planner's whole iteration bound,
    /// so the budget bounds the time of a plan without one. Verified grasps beyond it are
    /// reported as not attempted.
    pub max_attempts: usize,
    /// Resolution of the independent check of every segment: largest joint step (rad) and
    /// largest displacement of any point of the arm, gripper or part (m) between samples.
    pub check: Resolution,
}

impl Default for MotionOptions {
    fn default() -> Self {
        MotionOptions {
            lift_m: 0.03,
            tilted_lifts: true,
            max_attempts: 12,
            gross: PlannerSettings {
                shortcut_attempts: SHORTCUTS,
                ..PlannerSettings::default()
            },
            check: Resolution {
                max_joint_step: 0.005,
                max_point_step: 0.002,
            },
        }
    }
}

const SHORTCUTS: usize = 30;

/// The segments of a complete pick-and-place motion, in execution order ([`SegmentName::ALL`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SegmentName {
    /// Start configuration → approach point, the gripper empty and open (gross).
    ToApproach,
    /// Approach point → grasp at pickup (Cartesian, the grasp planner's path).
    Approach,
    /// The part lifted off its support (Cartesian, holding the part).
    LiftOff,
    /// Pickup → putdown holding the part (gross).
    Transit,
    /// The part lowered onto its putdown support (Cartesian, holding the part).
    SetDown,
    /// Grasp at putdown → departure point (Cartesian, the grasp planner's path).
    Departure,
    /// Departure point → final configuration (gross).
    ToFinal,
}

impl SegmentName {
    /// All seven, in execution order.
    pub const ALL: [SegmentName; 7] = [
        SegmentName::ToApproach,
        SegmentName::Approach,
        SegmentName::LiftOff,
        SegmentName::Transit,
        SegmentName::SetDown,
        SegmentName::Departure,
        SegmentName::ToFinal,
    ];

    /// The name in `plan.json` (`snake_case`).
    pub fn as_str(self) -> &'static str {
        match self {
            SegmentName::ToApproach => "to_approach",
            SegmentName::Approach => "approach",
            SegmentName::LiftOff => "lift_off",
            SegmentName::Transit => "transit",
            SegmentName::SetDown => "set_down",
            SegmentName::Departure => "departure",
            SegmentName::ToFinal => "to_final",
        }
    }

    /// How the segment moves.
    pub fn kind(self) -> SegmentKind {
        match self {
            SegmentName::ToApproach | SegmentName::Transit | SegmentName::ToFinal => {
                SegmentKind::Gross
            }
            _ => SegmentKind::Cartesian,
        }
    }

    /// Whether the part is in the gripper during the segment.
    pub fn holding_part(self) -> bool {
        matches!(
            self,
            SegmentName::LiftOff | SegmentName::Transit | SegmentName::SetDown
        )
    }
}

impl std::fmt::Display for SegmentName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// How a segment moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SegmentKind {
    /// Joint-interpolated between consecutive configurations.
    Gross,
    /// A straight line of the gripper (IK at every sample, listed densely).
    Cartesian,
}

/// The independent check of one segment.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentCheck {
    /// Every sample passed.
    pub passed: bool,
    /// Configurations checked.
    pub samples: usize,
    /// Largest joint step between samples (rad).
    pub max_joint_step_rad: f64,
    /// Bound on any point's displacement between samples (m).
    pub max_point_step_m: f64,
    /// The first failure, if any.
    pub failure: Option<String>,
}

/// One segment of the complete motion, in execution order.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// Which segment.
    pub name: SegmentName,
    /// Gross (joint interpolation) or Cartesian.
    pub kind: SegmentKind,
    /// The part is in the gripper.
    pub holding_part: bool,
    /// Distance between the fingers (m).
    pub gripper_opening_m: f64,
    /// IK branch of a Cartesian segment.
    pub branch: Option<Branch>,
    /// Direction of a lift-off or set-down (world frame, unit, pointing away from the support).
    pub direction: Option<DVec3>,
    /// Joint configurations (rad), in order.
    pub configurations: Vec<[f64; 6]>,
    /// Time-free parameter in [0, 1] per configuration (cumulative joint distance).
    pub s: Vec<f64>,
    /// The independent check.
    pub check: SegmentCheck,
}

/// Why a verified grasp got no complete motion.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionFailure {
    /// The segment that failed; `None` when the grasp got no attempt (the plan's budget of
    /// complete-motion attempts, [`MotionOptions::max_attempts`], was spent).
    pub segment: Option<SegmentName>,
    /// In words.
    pub reason: String,
}

/// Directions tried for lift-off and set-down, world frame: straight up, then (when `tilted`)
/// tilted by 45° and by 70° from the vertical at eight azimuths.
fn lift_directions(tilted: bool) -> Vec<DVec3> {
    let mut out = vec![DVec3::Z];
    if !tilted {
        return out;
    }
    for tilt in [45.0_f64, 70.0] {
        let (st, ct) = tilt.to_radians().sin_cos();
        for k in 0..8 {
            let (sa, ca) = (f64::from(k) * std::f64::consts::FRAC_PI_4).sin_cos();
            out.push(DVec3::new(st * ca, st * sa, ct));
        }
    }
    out
}

/// The context of the complete motions of one scene.
pub(crate) struct Motions<'a> {
    scene: &'a Scene,
    robot: &'a Robot,
    pose_world_base: DAffine3,
    start: [f64; 6],
    final_: [f64; 6],
    /// The scene's worlds: pickup and putdown (part as obstacle), holding (no part).
    worlds: &'a Worlds,
    part: MovingSolid,
    options: MotionOptions,
}

impl<'a> Motions<'a> {
    /// Checks the start and final configurations (finite, within the limits, collision-free
    /// with the gripper open at its maximum opening) and prepares the obstacles.
    ///
    /// # Errors
    /// [`PlannerError::BadConfiguration`] for a bad start or final configuration; mesh errors.
    pub(crate) fn new(
        scene: &'a Scene,
        robot: &'a Robot,
        worlds: &'a Worlds,
        options: MotionOptions,
    ) -> Result<Motions<'a>, PlannerError> {
        let gross_err = PlannerError::Gross;
        let pose_world_base = scene.robot.base.to_affine();
        let start = scene.robot.start.unwrap_or([0.0; 6]);
        let final_ = scene.robot.final_.unwrap_or(start);
        for (which, q, at) in [
            ("start", &start, Placement::Pickup),
            ("final", &final_, Placement::Putdown),
        ] {
            let model = CollisionModel::new(robot, pose_world_base, worlds.at(at))
                .and_then(|m| m.with_gripper(&scene.gripper, scene.gripper.max_opening))
                .map_err(gross_err)?;
            check_configuration(&model, which, q)?;
        }
        Ok(Motions {
            scene,
            robot,
            pose_world_base,
            start,
            final_,
            worlds,
            part: MovingSolid::from_polyhedron(&scene.part.name, &scene.part.solid)?,
            options,
        })
    }

    /// The seven segments of the complete motion around the verified candidate `cand`
    /// (`verification` passed), or the first segment that cannot be planned or fails its check.
    pub(crate) fn complete(
        &self,
        verifier: &Verifier<'_>,
        cand: &Candidate,
        verification: &Verification,
        branches: [Branch; 2],
    ) -> Result<Vec<Segment>, MotionFailure> {
        let fail = |segment: SegmentName| {
            move |reason: String| MotionFailure {
                segment: Some(segment),
                reason,
            }
        };
        let gripper = &self.scene.gripper;
        let arm = ArmModel {
            robot: self.robot,
            pose_world_base: self.pose_world_base,
            pose_flange_gripper: gripper.pose_flange_gripper(),
        };
        let (approach, departure) = match verification.paths.as_slice() {
            [a, d] => (a, d),
            _ => {
                return Err(fail(SegmentName::Approach)(
                    "no verified approach and departure".into(),
                ));
            }
        };
        let (Some(q_approach), Some(q_grasp_pickup)) = (
            approach.sample_joints.first(),
            approach.sample_joints.last(),
        ) else {
            return Err(fail(SegmentName::Approach)(
                "the approach has no joint angles".into(),
            ));
        };
        let (Some(q_grasp_putdown), Some(q_departure)) = (
            departure.sample_joints.first(),
            departure.sample_joints.last(),
        ) else {
            return Err(fail(SegmentName::Departure)(
                "the departure has no joint angles".into(),
            ));
        };
        let open = gripper.approach_opening(verifier.feature_distance);
        let closed = verifier.feature_distance + 2.0 * CLOSED_GAP_M;
        let model_err = |segment: SegmentName| {
            move |e: GrossError| MotionFailure {
                segment: Some(segment),
                reason: e.to_string(),
            }
        };
        let empty = |at: Placement, segment: SegmentName| {
            CollisionModel::new(self.robot, self.pose_world_base, self.worlds.at(at))
                .and_then(|m| m.with_gripper(gripper, open))
                .map_err(model_err(segment))
        };
        let ends = (
            verifier.pose_world_gripper(Placement::Pickup, &cand.grasp),
            verifier.pose_world_gripper(Placement::Putdown, &cand.grasp),
            verifier.pose_world_part(Placement::Pickup),
        );
        let (Some(pose_world_gripper_pickup), Some(pose_world_gripper_putdown), Some(part_pickup)) =
            ends
        else {
            return Err(fail(SegmentName::Approach)(
                "the pickup or putdown world has no resting part".into(),
            ));
        };
        let pose_gripper_part = pose_world_gripper_pickup.inverse() * part_pickup;
        let holding = CollisionModel::new(
            self.robot,
            self.pose_world_base,
            self.worlds.at(Placement::Holding),
        )
        .and_then(|m| m.with_gripper(gripper, closed))
        .and_then(|m| {
            m.with_held_part(
                &self.scene.part.name,
                &self.scene.part.solid,
                gripper.pose_flange_gripper(),
                pose_gripper_part,
            )
        })
        .map_err(model_err(SegmentName::Transit))?;

        // 1. Start → approach point, the gripper open.
        let model_pickup = empty(Placement::Pickup, SegmentName::ToApproach)?;
        let to_approach =
            handey_gross::plan(&model_pickup, &self.start, q_approach, &self.options.gross)
                .map_err(|e| {
                    fail(SegmentName::ToApproach)(gross_reason(
                        &e,
                        "the start configuration",
                        "the approach point",
                    ))
                })?;
        // 3. Lift-off at pickup and 5. set-down at putdown (computed upwards from the grasp).
        let (lift_dir, lift) = self
            .lift(
                &holding,
                &arm,
                &verifier.options,
                &pose_world_gripper_pickup,
                branches[0],
                q_grasp_pickup,
            )
            .map_err(fail(SegmentName::LiftOff))?;
        let (down_dir, mut set_down) = self
            .lift(
                &holding,
                &arm,
                &verifier.options,
                &pose_world_gripper_putdown,
                branches[1],
                q_grasp_putdown,
            )
            .map_err(fail(SegmentName::SetDown))?;
        set_down.reverse();
        let (Some(q_lifted), Some(q_above)) = (lift.last(), set_down.first()) else {
            return Err(fail(SegmentName::LiftOff)("empty lift".into()));
        };
        // 4. Transit, holding the part.
        let transit = handey_gross::plan(&holding, q_lifted, q_above, &self.options.gross)
            .map_err(|e| {
                fail(SegmentName::Transit)(gross_reason(
                    &e,
                    "the part lifted off at pickup",
                    "the part above its putdown",
                ))
            })?;
        // 7. Departure point → final configuration, the gripper open.
        let model_putdown = empty(Placement::Putdown, SegmentName::ToFinal)?;
        let to_final = handey_gross::plan(
            &model_putdown,
            q_departure,
            &self.final_,
            &self.options.gross,
        )
        .map_err(|e| {
            fail(SegmentName::ToFinal)(gross_reason(
                &e,
                "the departure point",
                "the final configuration",
            ))
        })?;

        let worlds = [
            self.worlds.at(Placement::Pickup),
            self.worlds.at(Placement::Holding),
            self.worlds.at(Placement::Putdown),
        ];
        let mut segments = vec![
            self.gross_segment(
                SegmentName::ToApproach,
                to_approach.configurations(),
                open,
                None,
                worlds[0],
                &model_pickup,
            ),
            cartesian_from_check(SegmentName::Approach, approach, open, branches[0]),
        ];
        let lift_segment = |name, qs: &[[f64; 6]], exempt, branch: Branch, dir: DVec3| {
            let mut seg = self.gross_segment(
                name,
                qs,
                closed,
                Some((pose_gripper_part, exempt)),
                worlds[1],
                &holding,
            );
            seg.kind = SegmentKind::Cartesian;
            seg.branch = Some(branch);
            seg.direction = Some(dir);
            seg
        };
        segments.push(lift_segment(
            SegmentName::LiftOff,
            &lift,
            Exempt::First,
            branches[0],
            lift_dir,
        ));
        segments.push(self.gross_segment(
            SegmentName::Transit,
            transit.configurations(),
            closed,
            Some((pose_gripper_part, Exempt::None)),
            worlds[1],
            &holding,
        ));
        segments.push(lift_segment(
            SegmentName::SetDown,
            &set_down,
            Exempt::Last,
            branches[1],
            down_dir,
        ));
        segments.push(cartesian_from_check(
            SegmentName::Departure,
            departure,
            open,
            branches[1],
        ));
        segments.push(self.gross_segment(
            SegmentName::ToFinal,
            to_final.configurations(),
            open,
            None,
            worlds[2],
            &model_putdown,
        ));
        check_continuity(&mut segments);
        if let Some(bad) = segments.iter().find(|s| !s.check.passed) {
            return Err(MotionFailure {
                segment: Some(bad.name),
                reason: format!(
                    "the independent check failed: {}",
                    bad.check.failure.as_deref().unwrap_or("?")
                ),
            });
        }
        Ok(segments)
    }

    /// The straight lift of the gripper holding the part from the grasp at
    /// `pose_world_gripper` by `lift_m`, in `branch`, starting at `q_grasp`: the first
    /// direction of [`lift_directions`] along which IK is continuous and every sample but the
    /// first (the part on its support) is collision-free in `model`.
    fn lift(
        &self,
        model: &CollisionModel,
        arm: &ArmModel<'_>,
        verify: &VerifyOptions,
        pose_world_gripper: &DAffine3,
        branch: Branch,
        q_grasp: &[f64; 6],
    ) -> Result<(DVec3, Vec<[f64; 6]>), String> {
        let n = (self.options.lift_m / verify.max_step_m).ceil().max(1.0) as usize;
        let mut first_failure = None;
        let directions = lift_directions(self.options.tilted_lifts);
        'dirs: for d in &directions {
            let d = *d;
            let mut qs = vec![*q_grasp];
            for i in 1..=n {
                let h = self.options.lift_m * i as f64 / n as f64;
                let pose = DAffine3::from_translation(d * h) * *pose_world_gripper;
                let prev = qs.last().copied();
                let Some(q) = arm.follow(&pose, branch, prev.as_ref()) else {
                    first_failure.get_or_insert_with(|| {
                        format!("no IK solution in branch {branch} {h:.3} m up")
                    });
                    continue 'dirs;
                };
                if prev.is_some_and(|p| {
                    crate::verify::joint_distance(&p, &q) > verify.max_joint_step_rad
                }) {
                    first_failure.get_or_insert_with(|| {
                        format!("joint jump in branch {branch} {h:.3} m up (near a singularity)")
                    });
                    continue 'dirs;
                }
                if let Some(c) = model.collision(&q) {
                    first_failure.get_or_insert_with(|| {
                        format!(
                            "along ({:.2}, {:.2}, {:.2}), {} touches `{}` after {h:.3} m",
                            d.x, d.y, d.z, c.body, c.obstacle
                        )
                    });
                    continue 'dirs;
                }
                qs.push(q);
            }
            return Ok((d, qs));
        }
        Err(format!(
            "no collision-free straight lift of {:.3} m off the support in {} ({}); first: {}",
            self.options.lift_m,
            if directions.len() == 1 {
                "1 direction"
            } else {
                "17 directions"
            },
            if directions.len() == 1 {
                "vertical only"
            } else {
                "vertical, tilted 45° and 70° at 8 azimuths"
            },
            first_failure.unwrap_or_default()
        ))
    }

    /// A segment through `qs` (joint interpolation between them), checked independently at
    /// [`MotionOptions::check`] steps against `world`: every link 1–6, the gripper's four
    /// boxes at `opening`, and the held part (if any, with the exempted end on its support).
    fn gross_segment(
        &self,
        name: SegmentName,
        qs: &[[f64; 6]],
        opening: f64,
        held: Option<(DAffine3, Exempt)>,
        world: &World,
        model: &CollisionModel,
    ) -> Segment {
        let res = self.options.check;
        let mut check = SegmentCheck {
            passed: true,
            samples: 0,
            max_joint_step_rad: 0.0,
            max_point_step_m: 0.0,
            failure: None,
        };
        let limits = self.robot.joint_limits();
        let total = qs.len();
        let spheres = Spheres {
            gripper: gripper_sphere(&self.scene.gripper, opening),
            part: self.part.shape().compute_local_bounding_sphere(),
        };
        let record = |q: &[f64; 6], at_end: Option<bool>, check: &mut SegmentCheck| {
            check.samples += 1;
            if let Some(j) =
                (0..6).find(|&j| q[j] < limits.lower[j] - 1e-9 || q[j] > limits.upper[j] + 1e-9)
            {
                return Some(format!(
                    "joint {} = {:.4} rad outside its limits [{:.4}, {:.4}]",
                    j + 1,
                    q[j],
                    limits.lower[j],
                    limits.upper[j]
                ));
            }
            let exempt = matches!(
                (held, at_end),
                (Some((_, Exempt::First)), Some(false)) | (Some((_, Exempt::Last)), Some(true))
            );
            self.config_hit(q, opening, held.map(|h| h.0), exempt, world, &spheres)
        };
        let mut fail_at = None;
        if let Some(q0) = qs.first() {
            fail_at = record(q0, Some(false), &mut check);
        }
        'outer: for (i, w) in qs.windows(2).enumerate() {
            if fail_at.is_some() {
                break;
            }
            let (qa, qb) = (w[0], w[1]);
            // The sample count of the gross planner's own resolution rule (sweep radii bound
            // every point's displacement), at this check's finer steps.
            let n = model.steps(&qa, &qb, &res);
            let radii = model.sweep_radii();
            let max_dq = (0..6).map(|j| (qb[j] - qa[j]).abs()).fold(0.0, f64::max);
            let sweep: f64 = (0..6).map(|j| (qb[j] - qa[j]).abs() * radii[j]).sum();
            check.max_joint_step_rad = check.max_joint_step_rad.max(max_dq / n as f64);
            check.max_point_step_m = check.max_point_step_m.max(sweep / n as f64);
            for k in 1..=n {
                let t = k as f64 / n as f64;
                let q: [f64; 6] = std::array::from_fn(|j| qa[j] + t * (qb[j] - qa[j]));
                let last = i + 2 == total && k == n;
                if let Some(f) = record(&q, if last { Some(true) } else { None }, &mut check) {
                    fail_at = Some(f);
                    break 'outer;
                }
            }
        }
        if let Some(f) = fail_at {
            check.passed = false;
            check.failure = Some(f);
        }
        let configurations = qs.to_vec();
        Segment {
            name,
            kind: SegmentKind::Gross,
            holding_part: held.is_some(),
            gripper_opening_m: opening,
            branch: None,
            direction: None,
            s: time_free(&configurations),
            configurations,
            check,
        }
    }

    /// The first contact of the arm at `q`: links 1–6, gripper boxes at `opening`, and the held
    /// part at gripper ← part `held` (against the world unless `exempt`, and against links
    /// 1–4 always), as a message.
    fn config_hit(
        &self,
        q: &[f64; 6],
        opening: f64,
        held: Option<DAffine3>,
        exempt: bool,
        world: &World,
        spheres: &Spheres,
    ) -> Option<String> {
        let links = self.robot.link_poses_world(&self.pose_world_base, q);
        if let Some((link, hit)) = link_hit(world, self.robot, &links) {
            return Some(format!("robot link '{link}' hits '{hit}'"));
        }
        let pose_world_flange = links.last().copied()?;
        let pose_world_gripper = pose_world_flange * self.scene.gripper.pose_flange_gripper();
        // Bounding spheres first (each contains its body, so a sphere clear of every solid's
        // box is a body clear of every solid: the same answers as the exact tests alone).
        let (gripper_centre, gripper_radius) = spheres.gripper;
        if sphere_meets_any(
            world,
            pose_world_gripper.transform_point3(gripper_centre),
            gripper_radius,
        ) && let Some((part, hit)) = world.gripper_hit(
            &self.scene.gripper,
            &GripperPart::ALL,
            &pose_world_gripper,
            opening,
        ) {
            return Some(format!("gripper {} hits '{hit}'", part.name()));
        }
        let pose_gripper_part = held?;
        let pose_world_part = pose_world_gripper * pose_gripper_part;
        let pose_part = affine_to_parry(&pose_world_part);
        let part_sphere = &spheres.part;
        let part_centre = pose_part.transform_point(part_sphere.center());
        if !exempt
            && sphere_meets_any(world, part_centre, part_sphere.radius())
            && let Some(hit) = world.moving_hit(&self.part, &pose_part)
        {
            return Some(format!(
                "the held part '{}' hits '{}'",
                self.scene.part.name,
                hit.name()
            ));
        }
        let shapes = self.robot.link_collision_shapes();
        let names = self.robot.chain().link_names();
        for (k, link_shapes) in shapes.iter().enumerate().take(5).skip(1) {
            let Some(pose_link) = links.get(k) else {
                continue;
            };
            for ls in link_shapes {
                let (centre, radius) = ls.bounding_sphere_link();
                let r = radius + part_sphere.radius();
                if pose_link
                    .transform_point3(centre)
                    .distance_squared(part_centre)
                    > r * r
                {
                    continue;
                }
                let p = ls.parry_pose_world_shape(pose_link);
                if intersection_test(
                    &pose_part,
                    self.part.shape().as_ref(),
                    &p,
                    ls.shape.as_ref(),
                )
                .map_or(true, |r| r.intersecting)
                {
                    return Some(format!(
                        "the held part '{}' hits robot link '{}'",
                        self.scene.part.name,
                        names.get(k).map_or("?", String::as_str)
                    ));
                }
            }
        }
        None
    }
}

/// Bounding spheres of the gripper (gripper frame: centre, radius) and of the held part (part
/// frame), for the independent check's first tests.
struct Spheres {
    gripper: (DVec3, f64),
    part: parry3d_f64::bounding_volume::BoundingSphere,
}

/// A sphere containing the gripper's four boxes at `opening`, in the gripper frame: (centre,
/// radius).
fn gripper_sphere(gripper: &handey_scene::Gripper, opening: f64) -> (DVec3, f64) {
    let boxes = GripperPart::ALL.map(|p| gripper.part_box(p, opening));
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for b in &boxes {
        lo = lo.min(b.centre - b.half_extents);
        hi = hi.max(b.centre + b.half_extents);
    }
    let centre = 0.5 * (lo + hi);
    (centre, (hi - centre).length())
}

/// Which end of a held-part segment rests on the support (not checked against the world).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Exempt {
    None,
    First,
    Last,
}

/// A Cartesian segment from the exact verification of the approach or departure.
fn cartesian_from_check(
    name: SegmentName,
    path: &PathCheck,
    opening: f64,
    branch: Branch,
) -> Segment {
    let configurations = path.sample_joints.clone();
    Segment {
        name,
        kind: SegmentKind::Cartesian,
        holding_part: false,
        gripper_opening_m: opening,
        branch: Some(branch),
        direction: None,
        s: time_free(&configurations),
        configurations,
        check: SegmentCheck {
            passed: path.passed,
            samples: path.samples,
            max_joint_step_rad: path.max_joint_step_rad,
            max_point_step_m: 0.001,
            failure: path.failure.clone(),
        },
    }
}

/// Consecutive segments must meet: the last configuration of one is the first of the next.
fn check_continuity(segments: &mut [Segment]) {
    for i in 1..segments.len() {
        let (a, b) = segments.split_at_mut(i);
        let (Some(prev), Some(next)) = (a.last(), b.first_mut()) else {
            continue;
        };
        let (Some(end), Some(start)) = (prev.configurations.last(), next.configurations.first())
        else {
            continue;
        };
        let gap = crate::verify::joint_distance(end, start);
        if gap > 1e-9 && next.check.passed {
            next.check.passed = false;
            next.check.failure = Some(format!(
                "does not start where '{}' ends (joint gap {gap:.6} rad)",
                prev.name
            ));
        }
    }
}

/// s ∈ [0, 1] by cumulative Euclidean joint distance ([`handey_gross::JointPath::s`]).
fn time_free(qs: &[[f64; 6]]) -> Vec<f64> {
    handey_gross::JointPath::new(qs.to_vec())
        .map(|p| p.s().to_vec())
        .unwrap_or_default()
}

/// A gross-motion error in the words of this segment's ends.
fn gross_reason(e: &GrossError, from: &str, to: &str) -> String {
    match e {
        GrossError::InCollision {
            which,
            body,
            obstacle,
        } => {
            let end = match which {
                handey_gross::Endpoint::Start => from,
                handey_gross::Endpoint::Goal => to,
            };
            format!("at {end}, {body} touches `{obstacle}`")
        }
        other => format!("from {from} to {to}: {other}"),
    }
}

/// A start or final configuration: finite, within the limits, collision-free.
fn check_configuration(
    model: &CollisionModel,
    which: &'static str,
    q: &[f64; 6],
) -> Result<(), PlannerError> {
    let bad = |problem: String| PlannerError::BadConfiguration { which, problem };
    let limits = model.robot().joint_limits();
    for (j, &v) in q.iter().enumerate() {
        if !v.is_finite() {
            return Err(bad(format!("joint {} is {v}, not a finite angle", j + 1)));
        }
        let (lo, hi) = (limits.lower[j], limits.upper[j]);
        if v < lo || v > hi {
            return Err(bad(format!(
                "joint {} = {v:.6} rad is outside its limits [{lo:.6}, {hi:.6}] rad",
                j + 1
            )));
        }
    }
    if let Some(c) = model.collision(q) {
        return Err(bad(format!(
            "in collision: {} touches `{}` (checked with the gripper open at its maximum opening)",
            c.body, c.obstacle
        )));
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn lift_directions_point_away_from_the_support() {
        assert_eq!(lift_directions(false), vec![DVec3::Z]);
        let d = lift_directions(true);
        assert_eq!(d.len(), 17);
        assert_eq!(d[0], DVec3::Z);
        for v in &d {
            assert!((v.length() - 1.0).abs() < 1e-12);
            assert!(v.z > 0.3);
        }
    }

    #[test]
    fn time_free_parameter_runs_from_zero_to_one() {
        let qs = [
            [0.0; 6],
            [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [1.0, 3.0, 0.0, 0.0, 0.0, 0.0],
        ];
        assert_eq!(time_free(&qs), vec![0.0, 0.25, 1.0]);
        assert_eq!(time_free(&qs[..1]), vec![0.0]);
    }
}
