//! The comparison baseline: what a MoveIt or OpenRAVE user would do without C-spaces. Sample
//! grasps (x, y, θ) on the planner's own grid, test each exactly (parry boxes vs meshes, IK) at
//! pickup and at putdown, and accept it when a straight-line approach and departure along the
//! gripper's approach axis are collision-free. Used by the benchmarks, not by the planner.

use glam::DAffine3;
use handey_projection::GraspPlaneProjection;
use handey_scene::{FeaturePair, GripperPart, Scene};

use crate::cspace::slice_centre;
use crate::search::Config;
use crate::verify::ArmModel;
use handey_world::World;

/// What the baseline found.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BaselineResult {
    /// Grasps sampled (grasp-candidate cells × θ slices).
    pub sampled: usize,
    /// Grasps collision-free and reachable at both ends.
    pub grasp_ok: usize,
    /// Of those, grasps with a collision-free straight approach and departure.
    pub feasible: usize,
    /// The first feasible grasp in sampling order (cells row by row, then θ slices).
    pub first: Option<Config>,
}

/// How far the baseline samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sampling {
    /// Every sample (what certifying "no plan" takes).
    Exhaustive,
    /// Stops at the first feasible grasp (the fastest a sampler can answer "a plan exists").
    FirstHit,
}

/// Runs the baseline on the grasp-candidate cells of `projection` (every `stride`-th cell in
/// x and y) at the centres of `num_slices` θ slices, every sample or up to the first feasible
/// one (`sampling`). The straight approach and departure
/// retreat `retreat` metres along the gripper's −z (towards the flange), checked every 1 mm.
#[allow(clippy::too_many_arguments)]
pub fn sampling_baseline(
    scene: &Scene,
    pair: &FeaturePair,
    projection: &GraspPlaneProjection,
    worlds: &[World; 2],
    arm: Option<&ArmModel<'_>>,
    num_slices: usize,
    stride: usize,
    retreat: f64,
    sampling: Sampling,
) -> BaselineResult {
    let mut out = BaselineResult::default();
    let frame = projection.frame;
    let gripper = &scene.gripper;
    let opening = gripper.approach_opening(pair.distance);
    let poses_part = [
        scene.part.pickup.to_affine(),
        scene.part.putdown.to_affine(),
    ];
    let gripper_free = |world: &World, pose: &DAffine3| {
        GripperPart::ALL.iter().all(|part| {
            let b = gripper.part_box(*part, opening);
            world
                .box_hit(
                    &(*pose * DAffine3::from_translation(b.centre)),
                    b.half_extents,
                )
                .is_none()
        })
    };
    let reachable = |pose_world_gripper: &DAffine3| match arm {
        None => true,
        Some(a) => !a
            .robot
            .ik_tool(
                &(a.pose_world_base.inverse() * *pose_world_gripper),
                &a.pose_flange_gripper,
            )
            .is_empty(),
    };
    let stride = stride.max(1) as i32;
    for (j, a, b) in projection.grasp_candidates.runs() {
        if j % stride != 0 {
            continue;
        }
        for i in (a..b).filter(|i| i % stride == 0) {
            let c = frame.cell_center(i64::from(i), i64::from(j));
            for k in 0..num_slices {
                out.sampled += 1;
                let g = Config {
                    x: c[0],
                    y: c[1],
                    theta: slice_centre(k, num_slices),
                };
                let poses: Vec<DAffine3> = poses_part
                    .iter()
                    .map(|p| pair.frame.pose_world_gripper(p, g.x, g.y, g.theta))
                    .collect();
                let ok = poses
                    .iter()
                    .zip(worlds)
                    .all(|(pose, world)| gripper_free(world, pose) && reachable(pose));
                if !ok {
                    continue;
                }
                out.grasp_ok += 1;
                // Straight line along the approach axis: the gripper backs off along its -z.
                let steps = (retreat / 0.001).ceil().max(1.0) as usize;
                let line_free = poses.iter().zip(worlds).all(|(pose, world)| {
                    (1..=steps).all(|s| {
                        let d = retreat * s as f64 / steps as f64;
                        let p = *pose * DAffine3::from_translation(glam::DVec3::new(0.0, 0.0, -d));
                        gripper_free(world, &p) && (s < steps || reachable(&p))
                    })
                });
                if line_free {
                    out.feasible += 1;
                    out.first.get_or_insert(g);
                    if sampling == Sampling::FirstHit {
                        return out;
                    }
                }
            }
        }
    }
    out
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// The first-hit sampler stops at the exhaustive sampler's first feasible grasp, having
    /// sampled no more.
    #[test]
    fn first_hit_stops_at_the_exhaustive_samplers_first_grasp() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/scenes/fig6-sample.ron"
        );
        let scene = Scene::load(std::path::Path::new(path)).unwrap();
        let pair = &scene.feature_pairs[0];
        let projection = handey_projection::project(&scene, pair).unwrap();
        let worlds = [
            World::new(&scene, handey_world::Placement::Pickup).unwrap(),
            World::new(&scene, handey_world::Placement::Putdown).unwrap(),
        ];
        let run = |s| sampling_baseline(&scene, pair, &projection, &worlds, None, 8, 3, 0.03, s);
        let all = run(Sampling::Exhaustive);
        let first = run(Sampling::FirstHit);
        assert!(all.feasible > 1, "{all:?}");
        assert_eq!(first.feasible, 1);
        assert_eq!(first.first, all.first);
        assert!(first.sampled < all.sampled, "{first:?} {all:?}");
    }
}
