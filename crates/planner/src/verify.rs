//! Exact verification of a candidate plan, independent of the rasters: the gripper's four boxes
//! against every solid at fine steps, IK within the joint limits in one continuous branch, and
//! every robot link free of collision.

use glam::{DAffine3, DVec2};
use handey_kinematics::{Branch, Robot};
use handey_scene::{GraspFrame, Gripper, GripperPart, pose_grasp_gripper};

use handey_world::{Placement, World, Worlds, piece_points};

use crate::search::Config;

/// Gap (m) between a closed finger and its face in the closed-grasp check: touching counts as
/// a collision, and the grasped faces are touched by design (the projection's contact
/// tolerance).
pub(crate) const CLOSED_GAP_M: f64 = 1e-6;

/// The arm as the verification needs it.
#[derive(Debug, Clone, Copy)]
pub struct ArmModel<'a> {
    /// The robot (chain, IK, collision shapes).
    pub robot: &'a Robot,
    /// world ← robot base.
    pub pose_world_base: DAffine3,
    /// flange ← gripper.
    pub pose_flange_gripper: DAffine3,
}

impl ArmModel<'_> {
    /// The IK solution in `branch` for the gripper at `pose_world_gripper`, within the joint
    /// limits, nearest `prev` (joints moved by whole turns where the limits allow, see
    /// `nearest_equivalent`); `None` when the branch has no solution there.
    pub fn follow(
        &self,
        pose_world_gripper: &DAffine3,
        branch: Branch,
        prev: Option<&[f64; 6]>,
    ) -> Option<[f64; 6]> {
        let pose_base_flange = self.pose_world_base.inverse()
            * *pose_world_gripper
            * self.pose_flange_gripper.inverse();
        // Near the previous sample the free joint of a singularity follows it.
        let sols = match prev {
            Some(p) => self.robot.ik_near(&pose_base_flange, p),
            None => self.robot.ik(&pose_base_flange),
        };
        let limits = self.robot.joint_limits();
        sols.iter()
            .filter(|s| s.branch == branch)
            .map(|s| match prev {
                Some(p) => nearest_equivalent(&s.q, p, &limits.lower, &limits.upper),
                None => s.q,
            })
            .min_by(|a, b| {
                let da = prev.map_or(0.0, |p| joint_distance(p, a));
                let db = prev.map_or(0.0, |p| joint_distance(p, b));
                da.total_cmp(&db)
            })
    }
}

/// Step limits of the verification.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VerifyOptions {
    /// Largest translation between samples (m); 1 mm by default.
    pub max_step_m: f64,
    /// Largest rotation between samples (rad); 0.5° by default.
    pub max_step_rad: f64,
    /// Largest change of any joint between consecutive samples (rad) for the IK solutions to
    /// count as one continuous motion.
    pub max_joint_step_rad: f64,
}

impl Default for VerifyOptions {
    fn default() -> Self {
        VerifyOptions {
            max_step_m: 0.001,
            max_step_rad: 0.5_f64.to_radians(),
            max_joint_step_rad: 0.05,
        }
    }
}

/// The outcome of checking one Cartesian path.
#[derive(Debug, Clone, PartialEq)]
pub struct PathCheck {
    /// `"approach"` or `"departure"`.
    pub path: &'static str,
    /// Where the part rests: pickup (approach) or putdown (departure).
    pub phase: Placement,
    /// Configurations checked.
    pub samples: usize,
    /// True when every sample passed.
    pub passed: bool,
    /// The first failure, if any (what, where).
    pub failure: Option<String>,
    /// Joint angles at each waypoint of the path (empty without a robot).
    pub waypoint_joints: Vec<[f64; 6]>,
    /// Largest joint step between consecutive samples (rad), 0 without a robot.
    pub max_joint_step_rad: f64,
    /// Joint angles at every sample, in order (empty without a robot): the Cartesian segment
    /// as the robot follows it.
    pub sample_joints: Vec<[f64; 6]>,
}

/// The verification of a whole plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Verification {
    /// Both paths passed.
    pub passed: bool,
    /// The step limits used.
    pub options: VerifyOptions,
    /// Approach and departure.
    pub paths: Vec<PathCheck>,
    /// What was checked, for readers of plan.json.
    pub checks: Vec<&'static str>,
    /// The paper's candidate conditions in continuous geometry, with their margins.
    pub margins: CandidateMargins,
}

/// The paper's candidate conditions at the plan's points, in continuous geometry (metres; a
/// condition holds when its margin is ≥ 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CandidateMargins {
    /// Grasp point: how far the inscribed finger circle stays inside both faces (the distance
    /// of the grasp point to the nearer face boundary minus the inscribed radius; negative
    /// when the circle pokes out, or the point lies outside a face).
    pub grasp_m: f64,
    /// Approach point: how far the circumscribed finger circle stays clear of both faces.
    pub approach_m: f64,
    /// Departure point: the same at the departure point.
    pub departure_m: f64,
}

/// Inputs shared by the checks of one pair.
#[derive(Debug, Clone, Copy)]
pub struct Verifier<'a> {
    /// The gripper.
    pub gripper: &'a Gripper,
    /// The pair's grasp frame (object ← grasp).
    pub frame: &'a GraspFrame,
    /// The distance between the grasp faces (m).
    pub feature_distance: f64,
    /// The two grasp features in grasp-plane coordinates: the face's rings (outer first, then
    /// holes), and the second face's rings or, for a face-edge or face-vertex pair, one ring of
    /// two points (the edge) or one point (the vertex), as `FeaturePair::rings_b`.
    pub faces: [&'a [Vec<DVec2>]; 2],
    /// The scene's worlds (the verifier checks against pickup and putdown).
    pub worlds: &'a Worlds,
    /// The arm, if any.
    pub arm: Option<ArmModel<'a>>,
    /// Step limits.
    pub options: VerifyOptions,
}

impl Verifier<'_> {
    /// World ← part where it rests at `at` (pickup or putdown; `None` while held).
    pub fn pose_world_part(&self, at: Placement) -> Option<DAffine3> {
        self.worlds.at(at).pose_world_part().copied()
    }

    /// World ← gripper at `c` where the part rests at `at` (`None` while it is held: the
    /// grasp frame is the part's).
    pub fn pose_world_gripper(&self, at: Placement, c: &Config) -> Option<DAffine3> {
        self.pose_world_part(at)
            .map(|part| part * self.frame.pose_object_grasp * pose_grasp_gripper(c.x, c.y, c.theta))
    }

    /// Verifies approach (pickup, `branch_pickup`) and departure (putdown, `branch_putdown`).
    pub fn verify(
        &self,
        approach: &[Config],
        departure: &[Config],
        branch_pickup: Option<Branch>,
        branch_putdown: Option<Branch>,
    ) -> Verification {
        let mut a = self.check_path("approach", Placement::Pickup, approach, branch_pickup);
        let mut d = self.check_path("departure", Placement::Putdown, departure, branch_putdown);
        // The grasp itself (the approach's end, the departure's start): the fingers closed on
        // the faces.
        for (check, phase, grasp) in [
            (&mut a, Placement::Pickup, approach.last()),
            (&mut d, Placement::Putdown, departure.first()),
        ] {
            if let (true, Some(g)) = (check.passed, grasp)
                && let Some(msg) = self
                    .closed_hit(phase, g)
                    .or_else(|| self.contact_miss(phase, g))
            {
                check.passed = false;
                check.failure = Some(msg);
            }
        }
        // The paper's candidate conditions at the grasp, approach and departure points.
        let margins = CandidateMargins {
            grasp_m: approach
                .last()
                .map_or(f64::NEG_INFINITY, |g| self.grasp_margin(g)),
            approach_m: approach
                .first()
                .map_or(f64::NEG_INFINITY, |p| self.clear_margin(p)),
            departure_m: departure
                .last()
                .map_or(f64::NEG_INFINITY, |p| self.clear_margin(p)),
        };
        let conditions = [
            (
                0usize,
                margins.grasp_m,
                "the grasp point's inscribed finger circle leaves a grasp face (or misses the edge or vertex)",
                "inscribed",
            ),
            (
                0,
                margins.approach_m,
                "the approach point's circumscribed finger circle overlaps a grasp face",
                "circumscribed",
            ),
            (
                1,
                margins.departure_m,
                "the departure point's circumscribed finger circle overlaps a grasp face",
                "circumscribed",
            ),
        ];
        for (path, margin, what, radius) in conditions {
            let check = if path == 0 { &mut a } else { &mut d };
            if check.passed && (margin.is_nan() || margin < 0.0) {
                check.passed = false;
                check.failure = Some(format!(
                    "{what} by {:.3} mm ({radius} radius, continuous geometry)",
                    -margin * 1e3
                ));
            }
        }
        let mut checks = vec![
            "gripper boxes (fingers open by the clearance, body, flange) vs every solid, parry3d-f64, surface and containment",
            "fingers closed on the faces (1 µm off) at the grasp vs every solid",
            "candidate conditions in continuous geometry: the inscribed finger circle inside both faces at the grasp point, the circumscribed one clear of both faces at the approach and departure points",
        ];
        if handey_projection::is_point_feature(self.faces[1]) {
            checks.push("face-edge or face-vertex pair: the inscribed finger circle inside the face and meeting the edge or vertex at the grasp point; both fingers pressed 1 µm past their contact planes touch the part (parry3d-f64)");
        }
        if self.arm.is_some() {
            checks.push("IK within joint limits in one branch, continuous between samples");
            checks.push("every moving robot link (URDF links 1-6: the arm up to the wrist centre and the wrist; URDF collision geometry) vs every solid");
        }
        Verification {
            passed: a.passed && d.passed,
            options: self.options,
            paths: vec![a, d],
            checks,
            margins,
        }
    }

    /// The grasp condition's margin at `c`: the signed distance of the grasp point into the
    /// nearer face minus the inscribed radius; for an edge or a vertex as second feature, the
    /// smaller of that (for the face) and of the inscribed radius minus the distance to the
    /// edge or vertex (the circle must meet it).
    fn grasp_margin(&self, c: &Config) -> f64 {
        let p = DVec2::new(c.x, c.y);
        let r = self.gripper.inscribed_radius();
        self.faces
            .iter()
            .map(|f| match handey_projection::point_feature_segment(f) {
                Some((a, b)) => r - segment_distance(p, a, b),
                None => signed_depth(f, p) - r,
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// For a face-edge or face-vertex pair, whether each finger closed `CLOSED_GAP_M` past its
    /// contact plane overlaps the part at the grasp `c` (parry3d-f64, the part's own mesh):
    /// the pads really touch the face and the edge or vertex. `None` when they do (and for
    /// face-face pairs, whose pads cover the inscribed circle inside both planar faces), else
    /// the failure.
    fn contact_miss(&self, phase: Placement, c: &Config) -> Option<String> {
        if !handey_projection::is_point_feature(self.faces[1]) {
            return None;
        }
        let world = self.worlds.at(phase);
        let (Some(pose), Some(part)) = (
            self.pose_world_gripper(phase, c),
            world.pose_world_part().and(world.solids().last()),
        ) else {
            return Some(format!("no resting part in the {phase} world"));
        };
        let pressed = self.feature_distance - 2.0 * CLOSED_GAP_M;
        [GripperPart::FingerPos, GripperPart::FingerNeg]
            .into_iter()
            .find(|&finger| {
                let b = self.gripper.part_box(finger, pressed);
                let pose_box = handey_world::affine_to_parry(
                    &(pose * DAffine3::from_translation(b.centre)),
                );
                let cuboid = parry3d_f64::shape::Cuboid::new(b.half_extents);
                let aabb = parry3d_f64::shape::Shape::compute_aabb(&cuboid, &pose_box);
                !part.overlaps(&cuboid, &pose_box, &aabb, &[pose_box.translation])
            })
            .map(|finger| {
                format!(
                    "gripper {} closed at the grasp does not touch the part (pressed {:.1} µm past its contact plane) at x = {:.4} m, y = {:.4} m, θ = {:.4} rad",
                    finger.name(),
                    CLOSED_GAP_M * 1e6,
                    c.x,
                    c.y,
                    c.theta
                )
            })
    }

    /// The approach/departure condition's margin at `c`: the distance of the point outside the
    /// nearer face minus the circumscribed radius.
    fn clear_margin(&self, c: &Config) -> f64 {
        let p = DVec2::new(c.x, c.y);
        self.faces
            .iter()
            .map(|f| -signed_depth(f, p))
            .fold(f64::INFINITY, f64::min)
            - self.gripper.circumscribed_radius()
    }

    /// The first solid a finger closed on the faces (each 1 µm off its face, as the
    /// projection's contact tolerance) touches at the grasp `c`, as a failure message.
    fn closed_hit(&self, phase: Placement, c: &Config) -> Option<String> {
        let world = self.worlds.at(phase);
        let Some(pose) = self.pose_world_gripper(phase, c) else {
            return Some(format!("no resting part in the {phase} world"));
        };
        let closed = self.feature_distance + 2.0 * CLOSED_GAP_M;
        let fingers = [GripperPart::FingerPos, GripperPart::FingerNeg];
        world
            .gripper_hit(self.gripper, &fingers, &pose, closed)
            .map(|(part, hit)| {
                format!(
                    "gripper {} closed at the grasp hits '{hit}' at x = {:.4} m, y = {:.4} m, θ = {:.4} rad",
                    part.name(),
                    c.x,
                    c.y,
                    c.theta
                )
            })
    }

    fn check_path(
        &self,
        name: &'static str,
        phase: Placement,
        waypoints: &[Config],
        branch: Option<Branch>,
    ) -> PathCheck {
        let world = self.worlds.at(phase);
        let mut check = PathCheck {
            path: name,
            phase,
            samples: 0,
            passed: true,
            failure: None,
            waypoint_joints: Vec::new(),
            max_joint_step_rad: 0.0,
            sample_joints: Vec::new(),
        };
        let opening = self.gripper.approach_opening(self.feature_distance);
        let mut prev_q: Option<[f64; 6]> = None;
        let fail = |check: &mut PathCheck, msg: String| {
            check.passed = false;
            check.failure = Some(msg);
        };
        let Some(first) = waypoints.first() else {
            fail(&mut check, "empty path".to_string());
            return check;
        };
        let mut samples: Vec<(Config, bool)> = vec![(*first, true)];
        for w in waypoints.windows(2) {
            let (a, b) = (w[0], w[1]);
            let dist = (b.x - a.x).hypot(b.y - a.y);
            let n = ((dist / self.options.max_step_m).ceil())
                .max(((b.theta - a.theta).abs() / self.options.max_step_rad).ceil())
                .max(1.0) as usize;
            for s in 1..=n {
                let f = s as f64 / n as f64;
                let c = Config {
                    x: a.x + f * (b.x - a.x),
                    y: a.y + f * (b.y - a.y),
                    theta: a.theta + f * (b.theta - a.theta),
                };
                samples.push((c, s == n));
            }
        }
        for (c, is_waypoint) in samples {
            check.samples += 1;
            let Some(pose) = self.pose_world_gripper(phase, &c) else {
                fail(&mut check, format!("no resting part in the {phase} world"));
                return check;
            };
            if let Some((part, hit)) =
                world.gripper_hit(self.gripper, &GripperPart::ALL, &pose, opening)
            {
                fail(
                    &mut check,
                    format!(
                        "gripper {} hits '{hit}' at x = {:.4} m, y = {:.4} m, θ = {:.4} rad",
                        part.name(),
                        c.x,
                        c.y,
                        c.theta
                    ),
                );
                return check;
            }
            let (Some(arm), Some(branch)) = (&self.arm, branch) else {
                continue;
            };
            let best = arm.follow(&pose, branch, prev_q.as_ref());
            let Some(q) = best else {
                fail(
                    &mut check,
                    format!(
                        "no IK solution in branch {branch} within the joint limits at x = {:.4} m, y = {:.4} m, θ = {:.4} rad",
                        c.x, c.y, c.theta
                    ),
                );
                return check;
            };
            if let Some(p) = prev_q {
                let step = joint_distance(&p, &q);
                check.max_joint_step_rad = check.max_joint_step_rad.max(step);
                if step > self.options.max_joint_step_rad {
                    fail(
                        &mut check,
                        format!(
                            "joint jump of {step:.3} rad in branch {branch} at x = {:.4} m, y = {:.4} m, θ = {:.4} rad (near a singularity)",
                            c.x, c.y, c.theta
                        ),
                    );
                    return check;
                }
            }
            prev_q = Some(q);
            check.sample_joints.push(q);
            if is_waypoint || check.waypoint_joints.is_empty() {
                check.waypoint_joints.push(q);
            }
            let links = arm.robot.link_poses_world(&arm.pose_world_base, &q);
            if let Some((link, hit)) = link_hit(world, arm.robot, &links) {
                fail(
                    &mut check,
                    format!(
                        "robot link '{link}' hits '{hit}' at x = {:.4} m, y = {:.4} m, θ = {:.4} rad",
                        c.x, c.y, c.theta
                    ),
                );
                return check;
            }
        }
        check
    }
}

impl Verifier<'_> {
    /// The branches (below `branches`) in which grasp `c` is feasible at `phase`: the gripper
    /// free open by the approach clearance and closed on the faces (one test for every
    /// branch, so first), then per branch the IK within the joint limits and the links free.
    fn grasp_branches_at(&self, phase: Placement, c: &Config, branches: usize) -> Vec<usize> {
        let world = self.worlds.at(phase);
        let Some(pose) = self.pose_world_gripper(phase, c) else {
            return Vec::new();
        };
        let opening = self.gripper.approach_opening(self.feature_distance);
        if world
            .gripper_hit(self.gripper, &GripperPart::ALL, &pose, opening)
            .is_some()
            || self.closed_hit(phase, c).is_some()
            || self.contact_miss(phase, c).is_some()
        {
            return Vec::new();
        }
        match &self.arm {
            None => vec![0],
            Some(arm) => (0..branches)
                .filter(|&b| {
                    let Some(branch) = u8::try_from(b).ok().and_then(Branch::from_index) else {
                        return false;
                    };
                    arm.follow(&pose, branch, None).is_some_and(|q| {
                        let links = arm.robot.link_poses_world(&arm.pose_world_base, &q);
                        link_hit(world, arm.robot, &links).is_none()
                    })
                })
                .collect(),
        }
    }
}

impl crate::exact::ExactProbe for Verifier<'_> {
    fn grasp_branches(&self, c: &Config, branches: usize) -> [Vec<usize>; 2] {
        let mut ends: [Vec<usize>; 2] = [Vec::new(), Vec::new()];
        for (slot, phase) in ends.iter_mut().zip(Placement::ENDS) {
            *slot = self.grasp_branches_at(phase, c, branches);
            // Infeasible at one end: the other end does not matter.
            if slot.is_empty() {
                break;
            }
        }
        ends
    }

    fn clear_margin(&self, c: &Config) -> f64 {
        Verifier::clear_margin(self, c)
    }

    fn path_free(&self, phase: Placement, waypoints: &[Config], branch: usize) -> bool {
        let b = match &self.arm {
            Some(_) => match u8::try_from(branch).ok().and_then(Branch::from_index) {
                Some(b) => Some(b),
                None => return false,
            },
            None => None,
        };
        self.check_path("exact probe", phase, waypoints, b).passed
    }

    fn finger_disk(&self, slabs: &[(f64, f64); 4]) -> Option<f64> {
        // Along the normal the closed finger spans [d/2 + gap, d/2 + gap + t] (the positive
        // one; the negative one mirrored), the open one [d/2 + c, d/2 + c + t]: every point
        // of a slab within their union is inside one of them.
        let g = self.gripper;
        let (half_d, t, c) = (0.5 * self.feature_distance, g.finger.thickness, g.clearance);
        let (lo, hi) = (half_d + CLOSED_GAP_M, half_d + c + t);
        let covered = c <= CLOSED_GAP_M + t
            && slabs[0].0 >= lo
            && slabs[0].1 <= hi
            && -slabs[1].1 >= lo
            && -slabs[1].0 <= hi;
        // The footprint [-l/2, l/2] × [-w/2, w/2] about the reference point holds the disk.
        covered.then(|| 0.5 * g.finger.width.min(g.finger.length))
    }

    fn surely_unreachable(
        &self,
        phase: Placement,
        x: [f64; 2],
        y: [f64; 2],
        theta: [f64; 2],
    ) -> bool {
        let (Some(arm), Some(part)) = (&self.arm, self.pose_world_part(phase)) else {
            return false;
        };
        let pose_base_grasp = arm.pose_world_base.inverse() * part * self.frame.pose_object_grasp;
        handey_kinematics::GraspPlaneReach::new(
            arm.robot,
            pose_base_grasp,
            &arm.pose_flange_gripper,
        )
        .is_ok_and(|reach| reach.reach(x, y, theta).never == 0xff)
    }
}

/// The first moving robot link (URDF links 1–6: the paper's links 1-3 are links 1–4, up to the
/// wrist centre; the wrist links 5–6 too) at the world link poses `links` (from
/// `Robot::link_poses_world`) that overlaps a solid of `world`: (link name, solid name).
pub(crate) fn link_hit<'r, 'w>(
    world: &'w World,
    robot: &'r Robot,
    links: &[DAffine3; 7],
) -> Option<(&'r str, &'w str)> {
    let names = robot.chain().link_names();
    let shapes = robot.link_collision_shapes();
    for (k, (pose_link, link_shapes)) in links.iter().zip(shapes.iter()).enumerate().skip(1) {
        for ls in link_shapes {
            // The shape lies in its bounding sphere: a sphere clear of every solid's box is
            // clear of every solid, without the exact test (same answer, cheaper).
            let (centre, radius) = ls.bounding_sphere_link();
            if !sphere_meets_any(world, pose_link.transform_point3(centre), radius) {
                continue;
            }
            let p = ls.parry_pose_world_shape(pose_link);
            let points: Vec<glam::DVec3> = piece_points(ls.shape.as_ref())
                .into_iter()
                .map(|v| p.transform_point(v))
                .collect();
            if let Some(hit) = world.shape_hit(ls.shape.as_ref(), &p, &points) {
                return Some((names.get(k).map_or("?", String::as_str), hit.name()));
            }
        }
    }
    None
}

/// Whether the ball of `radius` about the world point `centre` meets (or touches) the world box
/// of a solid of `world`.
pub(crate) fn sphere_meets_any(world: &World, centre: glam::DVec3, radius: f64) -> bool {
    world.solids().iter().any(|s| {
        let b = s.aabb();
        (centre.clamp(b.mins, b.maxs) - centre).length_squared() <= radius * radius
    })
}

/// Distance from `p` to the segment `a b` (a point when `a == b`).
fn segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let t = if ab.length_squared() > 0.0 {
        ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + t * ab)).length()
}

/// Signed depth of `p` in the face bounded by `rings`: the distance to its boundary, positive
/// inside, negative outside (crossing-number inside test, point-to-segment distances).
fn signed_depth(rings: &[Vec<DVec2>], p: DVec2) -> f64 {
    let mut inside = false;
    let mut d = f64::INFINITY;
    for (ring, k) in rings.iter().flat_map(|r| (0..r.len()).map(move |k| (r, k))) {
        let n = ring.len();
        let (a, b) = (ring[k], ring[(k + 1) % n]);
        if (a.y > p.y) != (b.y > p.y) && a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) > p.x {
            inside = !inside;
        }
        let ab = b - a;
        let t = if ab.length_squared() > 0.0 {
            ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
        } else {
            0.0
        };
        d = d.min((p - (a + t * ab)).length());
    }
    if inside { d } else { -d }
}

/// `q` with each joint moved by a whole number of turns to the value nearest `prev` that stays
/// within `[lower, upper]` (joints whose range exceeds a turn, e.g. a PUMA's wrist, can follow
/// a motion through ±π without a jump).
pub fn nearest_equivalent(
    q: &[f64; 6],
    prev: &[f64; 6],
    lower: &[f64; 6],
    upper: &[f64; 6],
) -> [f64; 6] {
    let tau = std::f64::consts::TAU;
    std::array::from_fn(|j| {
        let k = ((prev[j] - q[j]) / tau).round();
        let cand = q[j] + k * tau;
        if cand >= lower[j] && cand <= upper[j] {
            cand
        } else {
            q[j]
        }
    })
}

/// Largest absolute joint difference.
pub fn joint_distance(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use handey_scene::Scene;

    /// A 4 × 4 × 3 cm box on the table; at pickup a 2 mm plate stands 2 mm from its +x face:
    /// inside the closed finger's slab, outside the open one's.
    const SCENE: &str = r#"Scene(
        name: "plate",
        part: (name: "box", shape: Box(size: (0.04, 0.04, 0.03)),
            pickup: (translation: (0.5, 0.1, -0.385)), putdown: (translation: (0.5, -0.1, -0.385))),
        obstacles: [
            (name: "table", role: Table, shape: Box(size: (0.7, 0.9, 0.05)), pose: (translation: (0.55, 0.0, -0.425))),
            (name: "plate", shape: Box(size: (0.002, 0.04, 0.03)), pose: (translation: (0.523, 0.1, -0.385))),
        ],
        robot: (urdf: "../robots/puma560.urdf", base: (translation: (0.0, 0.0, -0.6718))),
        gripper: File("../grippers/parallel-jaw.ron"),
        resolution: (cell: 0.002, theta_slices: 64),
    )"#;

    #[test]
    fn the_grasp_is_checked_with_the_fingers_closed() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/scenes/plate.ron"
        );
        let scene = Scene::from_str(SCENE, path).unwrap();
        let pickup = scene.part.pickup.to_affine();
        let pair = scene
            .feature_pairs
            .iter()
            .find(|p| pickup.transform_vector3(p.normal).x.abs() > 0.999)
            .unwrap();
        let worlds = Worlds::new(&scene).unwrap();
        let verifier = Verifier {
            gripper: &scene.gripper,
            frame: &pair.frame,
            feature_distance: pair.distance,
            faces: [&pair.rings_a, &pair.rings_b],
            worlds: &worlds,
            arm: None,
            options: VerifyOptions::default(),
        };
        // From above, 8 mm below the top: fingertips 7 mm above the table, the body 8 mm above
        // the box and the plate.
        let pose_world_grasp = pickup * pair.frame.pose_object_grasp;
        let p = pose_world_grasp
            .inverse()
            .transform_point3(glam::DVec3::new(0.5, 0.1, -0.378));
        let r = pose_world_grasp.matrix3;
        let grasp = Config {
            x: p.x,
            y: p.y,
            theta: r.y_axis.z.atan2(r.x_axis.z),
        };
        let up = verifier
            .pose_world_gripper(Placement::Pickup, &grasp)
            .unwrap()
            .transform_vector3(glam::DVec3::NEG_Z);
        assert!((up - glam::DVec3::Z).length() < 1e-9);
        // The departure retreats 8 cm along the approach axis (clear of both faces).
        let away = Config {
            x: grasp.x + 0.08 * grasp.theta.cos(),
            y: grasp.y + 0.08 * grasp.theta.sin(),
            theta: grasp.theta,
        };
        let v = verifier.verify(&[grasp], &[grasp, away], None, None);
        let failure = v.paths[0].failure.clone().unwrap_or_default();
        assert!(
            !v.passed && failure.contains("closed") && failure.contains("'plate'"),
            "{v:?}"
        );
        // Open (the whole approach) it is free, and at putdown, without the plate, so is the
        // closed grasp.
        assert_eq!(v.paths[0].samples, 1);
        assert!(v.paths[1].passed, "{v:?}");
        assert!(v.margins.departure_m > 0.05, "{v:?}");
        // The approach point is the grasp itself: its circumscribed circle overlaps the faces.
        assert!(
            v.margins.approach_m < 0.0 && v.margins.grasp_m > 0.0,
            "{v:?}"
        );
    }

    /// The candidate checks catch a plan whose grasp point is moved out of the faces' overlap
    /// and one whose departure point is moved back onto the faces.
    #[test]
    fn the_candidate_conditions_are_checked_in_continuous_geometry() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/scenes/fig6-sample.ron"
        );
        let scene = Scene::load(path).unwrap();
        let outcome = crate::Planner::new(&scene, None, crate::PlanOptions::default())
            .plan()
            .unwrap();
        let plan = outcome.plan.as_ref().unwrap();
        let pair = &outcome.pairs[plan.pair].pair;
        let worlds = Worlds::new(&scene).unwrap();
        let verifier = Verifier {
            gripper: &scene.gripper,
            frame: &pair.frame,
            feature_distance: pair.distance,
            faces: [&pair.rings_a, &pair.rings_b],
            worlds: &worlds,
            arm: None,
            options: VerifyOptions::default(),
        };
        let c = &plan.candidate;
        let v = verifier.verify(&c.approach, &c.departure, None, None);
        assert!(v.passed, "{v:?}");
        let m = v.margins;
        assert!(m.grasp_m >= 0.0 && m.approach_m >= 0.0 && m.departure_m >= 0.0);
        // The grasp point moved by its own margin plus one cell towards the nearest face
        // boundary: the inscribed circle pokes out.
        let cell = scene.resolution.cell;
        let g = c.grasp;
        let mut moved = None;
        for k in 0..16 {
            let a = f64::from(k) * std::f64::consts::TAU / 16.0;
            let step = m.grasp_m + cell;
            let p = Config {
                x: g.x + step * a.cos(),
                y: g.y + step * a.sin(),
                theta: g.theta,
            };
            if verifier.grasp_margin(&p) < 0.0 {
                moved = Some(p);
                break;
            }
        }
        let moved = moved.expect("some direction leaves the faces");
        let mut approach = c.approach.clone();
        if let Some(last) = approach.last_mut() {
            *last = moved;
        }
        let v = verifier.verify(&approach, &c.departure, None, None);
        // The path may also hit a solid on the way to the moved point (reported first); the
        // grasp condition's margin is negative either way.
        let f = v.paths[0].failure.clone().unwrap_or_default();
        assert!(!v.passed && v.margins.grasp_m < 0.0, "{v:?}");
        assert!(
            f.contains("inscribed finger circle") || f.contains(" hits "),
            "{v:?}"
        );
        // The departure point moved back onto the grasp point.
        let departure = vec![g, g];
        let v = verifier.verify(&c.approach, &departure, None, None);
        let f = v.paths[1].failure.clone().unwrap_or_default();
        assert!(!v.passed && f.contains("departure point"), "{v:?}");
    }
}
