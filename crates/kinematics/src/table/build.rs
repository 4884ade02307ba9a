//! Building a table: every entry proven by the interval IK over its cell, θ bin and normal
//! neighbourhood, unsure entries subdivided.

use glam::{DAffine3, DMat3, DVec3};
use rayon::prelude::*;

use super::file::{TABLE_FORMAT_VERSION, TableHeader, identity_hash};
use super::settings::{TableRegion, TableSettings, ToolSpec, wrist_offset};
use super::{REFERENCE_AXIS_RULE, Table, pack};
#[cfg(doc)]
use crate::error::KinematicsError;
use crate::error::Result;
use crate::interval::Interval;
use crate::reach::{BranchReach, PlaneMap, reach_local};
use crate::robot::Robot;
use crate::sphere::{covering_estimate, fibonacci_normals, reference_axis};

/// Normal neighbourhood radius of the entries: the estimated covering radius of the normals
/// times this factor, plus [`NORMAL_RADIUS_SLACK`] (room for the azimuth spread of a query).
const NORMAL_RADIUS_FACTOR: f64 = 1.15;
/// See [`NORMAL_RADIUS_FACTOR`], radians.
const NORMAL_RADIUS_SLACK: f64 = 0.02;

/// The grasp-plane frame (x = `r`, y = `n × r`, z = `n`, origin 0) of tabulated normal `n`.
fn normal_frame(n: DVec3, r: DVec3) -> DAffine3 {
    DAffine3::from_mat3_translation(DMat3::from_cols(r, n.cross(r), n), DVec3::ZERO)
}

/// What one entry's evaluation needs.
struct EntryContext<'a> {
    robot: &'a Robot,
    map: PlaneMap,
    grow_wrist: f64,
    grow_rotation: f64,
}

impl EntryContext<'_> {
    /// The answer over r × z × θ (local frame), refined `levels` times where unsure.
    fn evaluate(&self, r: [f64; 2], z: [f64; 2], t: [f64; 2], levels: u32) -> BranchReach {
        let offset = [
            Interval::new(r[0], r[1]),
            Interval::point(0.0),
            Interval::new(z[0], z[1]),
        ];
        let here = reach_local(
            self.robot,
            &self.map,
            offset,
            Interval::new(t[0], t[1]),
            self.grow_wrist,
            self.grow_rotation,
        );
        if levels == 0 || here.unsure() == 0 {
            return here;
        }
        let half = |a: [f64; 2]| {
            let m = 0.5 * (a[0] + a[1]);
            [[a[0], m], [m, a[1]]]
        };
        let mut acc = BranchReach {
            sure: 0xff,
            never: 0xff,
        };
        for rr in half(r) {
            for zz in half(z) {
                for tt in half(t) {
                    acc = acc.union(self.evaluate(rr, zz, tt, levels - 1));
                    // Nothing more to learn once every open branch is mixed.
                    if (acc.sure | acc.never) & here.unsure() == 0 {
                        return here;
                    }
                }
            }
        }
        here.refine(acc)
    }
}

impl Table {
    /// Builds a table in parallel (rayon; the result does not depend on the thread count).
    /// `progress` is called with an increment after each (cell, normal) entry (the total is
    /// [`TableSettings::entry_count`] of [`TableRegion::of`]).
    ///
    /// # Errors
    /// [`KinematicsError::BadSettings`], [`KinematicsError::TableTooLarge`].
    pub fn build(
        robot: &Robot,
        tool: &ToolSpec,
        settings: &TableSettings,
        progress: impl Fn(u64) + Sync,
    ) -> Result<Self> {
        let region = TableRegion::of(robot, &tool.pose_flange_gripper)?;
        let c4 = super::settings::opw_parameters(robot)?.c4;
        settings.validate(&region)?;
        let dims = settings.dims(&region);
        let [nr, nz] = dims;
        let k_count = settings.normals as usize;
        let bins = settings.theta_bins as usize;
        let bin = std::f64::consts::TAU / bins as f64;
        let normals = fibonacci_normals(k_count);
        let reference_axes: Vec<DVec3> = normals.iter().map(|n| reference_axis(*n)).collect();
        let covering = covering_estimate(&normals);
        let normal_radius = covering * NORMAL_RADIUS_FACTOR + NORMAL_RADIUS_SLACK;
        let grow_rotation = 2.0 * (0.5 * normal_radius).sin();
        let grow_wrist = grow_rotation * wrist_offset(robot, &tool.pose_flange_gripper)?.length();
        let contexts: Vec<EntryContext<'_>> = normals
            .iter()
            .zip(&reference_axes)
            .map(|(n, r)| EntryContext {
                robot,
                map: PlaneMap::new(&normal_frame(*n, *r), c4, &tool.pose_flange_gripper),
                grow_wrist,
                grow_rotation,
            })
            .collect();
        let h = settings.cell;
        let entries: Vec<(Vec<u32>, [u64; 3])> = (0..nr * nz * k_count)
            .into_par_iter()
            .map(|e| {
                let (cell, k) = (e / k_count, e % k_count);
                let (ir, iz) = (cell % nr, cell / nr);
                let r = [ir as f64 * h, (ir + 1) as f64 * h];
                let z0 = region.z_min + iz as f64 * h;
                let z = [z0, z0 + h];
                let mut runs: Vec<u32> = Vec::new();
                let mut counts = [0u64; 3];
                let mut current: Option<(BranchReach, u32)> = None;
                if let Some(ctx) = contexts.get(k) {
                    for j in 0..bins {
                        let t = [j as f64 * bin, (j + 1) as f64 * bin];
                        let a = ctx.evaluate(r, z, t, settings.refine);
                        counts[0] += u64::from(a.sure.count_ones());
                        counts[1] += u64::from(a.never.count_ones());
                        counts[2] += u64::from(a.unsure().count_ones());
                        current = match current {
                            Some((b, len)) if b == a => Some((b, len + 1)),
                            Some((b, len)) => {
                                runs.push(pack(b, len));
                                Some((a, 1))
                            }
                            None => Some((a, 1)),
                        };
                    }
                }
                if let Some((b, len)) = current {
                    runs.push(pack(b, len));
                }
                progress(1);
                (runs, counts)
            })
            .collect();
        let mut starts = Vec::with_capacity(entries.len() + 1);
        let mut runs = Vec::new();
        let mut counts = [0u64; 3];
        starts.push(0u32);
        for (r, c) in &entries {
            runs.extend_from_slice(r);
            starts.push(runs.len() as u32);
            for i in 0..3 {
                counts[i] += c[i];
            }
        }
        let t = tool.pose_flange_gripper;
        let header = TableHeader {
            format_version: TABLE_FORMAT_VERSION,
            robot_name: robot.name().to_string(),
            robot_fingerprint: format!("{:016x}", robot.fingerprint()),
            gripper_name: tool.name.clone(),
            gripper_fingerprint: tool.fingerprint.clone(),
            tool_rotation: t.matrix3.to_cols_array(),
            tool_translation: t.translation.to_array(),
            settings: settings.clone(),
            region,
            normal_covering: covering,
            normal_radius,
            reference_axis_rule: REFERENCE_AXIS_RULE.to_string(),
            counts,
            hash: identity_hash(robot, tool, settings)?,
            body_hash: String::new(),
        };
        Ok(Self::assemble(header, starts, runs))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod local_tests {
    use super::*;
    use glam::DQuat;

    #[test]
    fn local_sets_of_reachable_poses_are_sure() {
        let robot = Robot::from_urdf_file(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/robots/puma560.urdf"
        ))
        .unwrap();
        let tool = DAffine3::from_translation(DVec3::new(0.0, 0.0, 0.08));
        let mut sure = 0;
        for i in 0..50 {
            let t = i as f64 * 0.37;
            let q = [
                0.8 * t.sin(),
                0.6 + 0.5 * (1.3 * t).cos(),
                -1.0 + 0.4 * (0.7 * t).sin(),
                1.2 * (0.9 * t).cos(),
                0.3 + 0.8 * (1.1 * t).sin(),
                2.0 * (0.5 * t).sin(),
            ];
            let g = robot.fk(&q) * tool;
            let p = g.translation;
            let phi = p.y.atan2(p.x);
            let turn = DQuat::from_rotation_z(-phi);
            let pl = turn * p;
            let n = turn * g.matrix3.x_axis;
            let tf = -(turn * g.matrix3.z_axis);
            let r = reference_axis(n);
            let theta = tf.dot(n.cross(r)).atan2(tf.dot(r));
            let map = PlaneMap::new(&normal_frame(n, r), robot.wrist_to_flange().unwrap(), &tool);
            let e = 1e-4;
            let a = reach_local(
                &robot,
                &map,
                [
                    Interval::new(pl.x - e, pl.x + e),
                    Interval::point(0.0),
                    Interval::new(pl.z - e, pl.z + e),
                ],
                Interval::new(theta - e, theta + e),
                0.0,
                0.0,
            );
            let b = robot.branch_of(&q);
            eprintln!(
                "{i}: pl {pl:?} branch {b} sure {:08b} never {:08b}",
                a.sure, a.never
            );
            assert_eq!(a.never & (1 << b.index()), 0);
            sure += usize::from(a.sure & (1 << b.index()) != 0);
        }
        assert!(sure > 40, "{sure}");
    }
}
