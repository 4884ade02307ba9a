//! The true cause of a kinematic or arm-collision rejection: exact IK (and, for the arm, the
//! exact link test) at a representative grasp of the pair — out of reach (distance and reach),
//! a joint limit (which joint), the wrist singularity, or an arm collision (which link, which
//! obstacle).

use glam::DAffine3;
use handey_kinematics::{IkCause, Robot};
use handey_projection::GraspPlaneProjection;
use handey_scene::{FeaturePair, Scene};
use handey_world::{Placement, Worlds};

use crate::cspace::slice_centre;
use crate::search::Stage;
use crate::verify::link_hit;

/// Below this `|sin joint 5|` a reachable grasp counts as at the wrist singularity (about 3°).
const SINGULAR_SINE: f64 = 0.05;

/// Nearer than this to a joint limit (radians) a reachable grasp counts as at that limit
/// (about half a θ slice of 32).
const NEAR_LIMIT: f64 = 0.1;

/// What the planner knows of a rejected pair, for [`rejection_cause`].
pub(crate) struct Rejected<'a> {
    pub(crate) scene: &'a Scene,
    pub(crate) robot: &'a Robot,
    pub(crate) worlds: &'a Worlds,
    pub(crate) pair: &'a FeaturePair,
    pub(crate) projection: &'a GraspPlaneProjection,
    pub(crate) stage: Stage,
    /// The θ tried first (the flange pointing up).
    pub(crate) preferred_theta: f64,
}

/// The binding constraint behind a kinematic or arm-collision rejection, in words, or `None`
/// for other stages (or a pair without grasp candidates). The representative grasp is the
/// grasp-candidate cell nearest the grasp frame's origin (the most stable grasp point); θ is
/// the slice the search tried first, then the other slice centres in order for the arm.
pub(crate) fn rejection_cause(r: &Rejected<'_>) -> Option<String> {
    let phases: &[Placement] = match r.stage {
        Stage::KinematicallyInfeasibleAtPickup => &[Placement::Pickup],
        Stage::KinematicallyInfeasibleAtPutdown => &[Placement::Putdown],
        Stage::ArmCollision => &[Placement::Pickup, Placement::Putdown],
        _ => return None,
    };
    let frame = &r.projection.frame;
    let mut best: Option<(f64, [f64; 2])> = None;
    for (j, a, b) in r.projection.grasp_candidates.runs() {
        for i in a..b {
            let c = frame.cell_center(i64::from(i), i64::from(j));
            let d = c[0].hypot(c[1]);
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, c));
            }
        }
    }
    let (_, [x, y]) = best?;
    let theta = r.preferred_theta;
    let pose_base_world = r.scene.robot.base.to_affine().inverse();
    let tool_inverse = r.scene.gripper.pose_flange_gripper().inverse();
    let part = |p: Placement| match p {
        Placement::Putdown => r.scene.part.putdown.to_affine(),
        _ => r.scene.part.pickup.to_affine(),
    };
    let flange = |p: Placement, theta: f64| -> DAffine3 {
        pose_base_world * r.pair.frame.pose_world_gripper(&part(p), x, y, theta) * tool_inverse
    };
    let at = format!("at the most stable grasp (x = {x:.4} m, y = {y:.4} m");
    if r.stage != Stage::ArmCollision {
        let phase = phases.first().copied().unwrap_or(Placement::Pickup);
        let cause = r.robot.explain(&flange(phase, theta));
        let words = match cause {
            IkCause::Reachable {
                wrist_sine,
                nearest_limit: (joint, margin),
                ..
            } => {
                if !r.robot.has_interval_ik() {
                    // No raster proves reach for such an arm: the exact probes decided.
                    format!(
                        "reachable here ({cause}), but no probed grasp was also free for the links with free straight retreats at both ends"
                    )
                } else if wrist_sine < SINGULAR_SINE {
                    format!(
                        "wrist singularity: joint 5 is within {:.3} rad of 0 (joints 4 and 6 turn about one axis), so no branch holds over a whole θ slice",
                        wrist_sine.asin()
                    )
                } else if margin < NEAR_LIMIT {
                    format!(
                        "joint limit: joint {} is within {margin:.3} rad of its limit, so no branch holds over a whole θ slice",
                        joint + 1
                    )
                } else {
                    format!(
                        "reachable here, but no branch holds over a whole θ slice at the grasps free for the gripper ({cause})"
                    )
                }
            }
            other => other.to_string(),
        };
        return Some(format!("{at}, θ = {theta:.4} rad): {words}"));
    }
    // The arm: the first link that hits an obstacle in a reachable branch, over the slices.
    let n = r.scene.resolution.theta_slices as usize;
    let pose_world_base = r.scene.robot.base.to_affine();
    let mut thetas = vec![theta];
    thetas.extend((0..n).map(|k| slice_centre(k, n)));
    for t in thetas {
        for &phase in phases {
            for sol in r.robot.ik(&flange(phase, t)) {
                let links = r.robot.link_poses_world(&pose_world_base, &sol.q);
                if let Some((link, obstacle)) = link_hit(r.worlds.at(phase), r.robot, &links) {
                    return Some(format!(
                        "{at}, θ = {t:.4} rad, {}, branch {}): arm collision: link '{link}' hits '{obstacle}'",
                        phase.name(),
                        r.robot.branch_name(sol.branch)
                    ));
                }
            }
        }
    }
    Some(format!(
        "{at}): no exact arm collision found at the slice centres; the arm constraint's clearance margins rule these grasps out"
    ))
}
