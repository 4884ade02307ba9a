//! How a table is sampled ([`TableSettings`]), the part of the reach it covers
//! ([`TableRegion`]) and the gripper it is built for ([`ToolSpec`]).

use glam::{DAffine3, DVec3};
use serde::{Deserialize, Serialize};

#[cfg(doc)]
use super::Table;
use crate::error::{KinematicsError, Result};
use crate::robot::Robot;

/// Largest estimated working memory of [`Table::build`] ([`TableSettings::build_bytes`])
/// that [`TableSettings::validate`] accepts: 4 GiB.
pub const MAX_TABLE_BUILD_BYTES: u64 = 4 << 30;

/// How a table is sampled. The region is not a setting: it is derived from the robot and the
/// tool ([`TableRegion::of`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TableSettings {
    /// Side of the square cells of the (r, z) half-plane, metres (r = distance of the
    /// gripper's reference point from the joint-1 axis, z = its height in the base frame).
    pub cell: f64,
    /// Number of tabulated grasp-plane normals (a Fibonacci lattice).
    pub normals: u32,
    /// Number of θ bins around the circle.
    pub theta_bins: u32,
    /// Levels of subdivision of an entry left unsure (each halves r, z and θ: 8 children).
    pub refine: u32,
}

impl Default for TableSettings {
    /// 0.1 m cells, 256 normals, 32 θ bins, one level of subdivision: for the PUMA 560 with the
    /// fixtures' gripper, 11 × 21 cells, about 1.1 MB, built in about 15 s on one core, loaded
    /// in about 1 ms (the `table_load` bench). The entries are coarse (0.2 % of the entry ×
    /// branch answers sure, 49 % never, the rest unsure): the planner proves the rest at its own
    /// resolution, and a finer table (`--cell 0.05 --normals 512`: 11 MB, 40 s, 0.8 % sure) does
    /// not plan the fixtures faster while it is ten times as much to read and check.
    fn default() -> Self {
        Self {
            cell: 0.1,
            normals: 256,
            theta_bins: 32,
            refine: 1,
        }
    }
}

impl TableSettings {
    /// Number of cells along r and z for `region`.
    pub fn dims(&self, region: &TableRegion) -> [usize; 2] {
        let count = |len: f64| {
            let n = (len / self.cell - 1e-9).ceil();
            if n.is_finite() && n >= 1.0 {
                n as usize
            } else {
                1
            }
        };
        [count(region.r_max), count(region.z_max - region.z_min)]
    }

    /// Number of (cell, normal) entries for `region`: the unit of build progress.
    pub fn entry_count(&self, region: &TableRegion) -> u64 {
        let [nr, nz] = self.dims(region).map(|n| n as u64);
        nr.saturating_mul(nz)
            .saturating_mul(u64::from(self.normals))
    }

    /// Estimated peak memory of [`Table::build`] in bytes (saturating): at most one run per θ
    /// bin per entry, 4 bytes each, twice (collected, then flattened).
    pub fn build_bytes(&self, region: &TableRegion) -> u64 {
        self.entry_count(region)
            .saturating_mul(u64::from(self.theta_bins).saturating_add(1))
            .saturating_mul(8)
    }

    /// Checks the settings for `region`.
    ///
    /// # Errors
    /// [`KinematicsError::BadSettings`] naming the field, [`KinematicsError::TableTooLarge`].
    pub fn validate(&self, region: &TableRegion) -> Result<()> {
        let bad = |field: &'static str, value: String, expected: &'static str| {
            Err(KinematicsError::BadSettings {
                field,
                value,
                expected,
            })
        };
        if !(self.cell.is_finite() && (0.005..=2.0).contains(&self.cell)) {
            return bad("cell", self.cell.to_string(), "0.005 ..= 2 metres");
        }
        let [nr, nz] = self.dims(region);
        let cells = (nr as u64).saturating_mul(nz as u64);
        if cells > 1_000_000 {
            return bad(
                "cell",
                format!("{} ({nr} x {nz} = {cells} cells)", self.cell),
                "at most 10^6 cells over the reach",
            );
        }
        if !(1..=100_000).contains(&self.normals) {
            return bad("normals", self.normals.to_string(), "1 ..= 100000");
        }
        if !(4..=1024).contains(&self.theta_bins) {
            return bad("theta_bins", self.theta_bins.to_string(), "4 ..= 1024");
        }
        if self.refine > 4 {
            return bad("refine", self.refine.to_string(), "0 ..= 4");
        }
        let needed_bytes = self.build_bytes(region);
        if needed_bytes > MAX_TABLE_BUILD_BYTES {
            return Err(KinematicsError::TableTooLarge {
                needed_bytes,
                limit_bytes: MAX_TABLE_BUILD_BYTES,
                entries: self.entry_count(region),
                theta_bins: self.theta_bins,
            });
        }
        Ok(())
    }

    /// The `handey tables` / `cargo xtask tables` options reproducing these settings.
    pub fn cli_options(&self) -> String {
        format!(
            "--cell {} --normals {} --theta-bins {} --refine {}",
            self.cell, self.normals, self.theta_bins, self.refine
        )
    }
}

/// The part of the (r, z) half-plane a table covers (robot base frame, metres): every
/// reference point the arm can reach with the tool, for any placement of the robot.
///
/// Derived in [`TableRegion::of`] from the OPW lengths: the wrist centre lies at distance
/// `s ≤ c2 + √(a2² + c3²)` from the shoulder in the arm plane (the elbow triangle), the
/// shoulder `|a1|` out from the joint-1 axis and `|b|` aside, so the wrist centre's distance
/// from the joint-1 axis is at most `√((|a1| + c2 + κ)² + b²)` and its height within
/// `c1 ± (c2 + κ)`; the reference point is the wrist centre minus the rotated wrist offset of
/// the tool (length `d`), so `r ≤ √((|a1| + c2 + κ)² + b²) + d` and `z ∈ c1 ± (c2 + κ + d)`.
/// Outside it no pose has an IK solution, whatever the joint limits.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TableRegion {
    /// Largest distance from the joint-1 axis.
    pub r_max: f64,
    /// Lowest height.
    pub z_min: f64,
    /// Highest height.
    pub z_max: f64,
}

impl TableRegion {
    /// The reach of `robot` with the tool flange ← gripper (see the type's docs), grown by 1 mm.
    ///
    /// # Errors
    /// [`KinematicsError::NeedsOpw`](crate::KinematicsError::NeedsOpw) for an arm without a
    /// spherical wrist: the tables are indexed by the wrist centre.
    pub fn of(robot: &Robot, pose_flange_gripper: &DAffine3) -> Result<TableRegion> {
        let p = opw_parameters(robot)?;
        let kappa = p.a2.hypot(p.c3);
        let arm = p.c2.abs() + kappa;
        let d = wrist_offset(robot, pose_flange_gripper)?.length();
        let r_wrist = (p.a1.abs() + arm).hypot(p.b);
        Ok(TableRegion {
            r_max: r_wrist + d + 1e-3,
            z_min: p.c1 - arm - d - 1e-3,
            z_max: p.c1 + arm + d + 1e-3,
        })
    }
}

/// The OPW parameters of `robot`, or the error saying the tables need them.
pub(super) fn opw_parameters(robot: &Robot) -> Result<&crate::robot::OpwParameters> {
    robot
        .opw_parameters()
        .ok_or_else(|| crate::KinematicsError::NeedsOpw {
            what: "an orientation-range table",
            robot: robot.name().to_string(),
            family: robot.family().name(),
            fix: "plan without a table: the planner decides reach by exact IK at the configurations it visits",
        })
}

/// The wrist centre in the gripper frame.
pub(super) fn wrist_offset(robot: &Robot, pose_flange_gripper: &DAffine3) -> Result<DVec3> {
    let c4 = opw_parameters(robot)?.c4;
    Ok(pose_flange_gripper
        .inverse()
        .transform_point3(DVec3::new(0.0, 0.0, -c4)))
}

/// The gripper as the tables see it: the tool transform and what identifies it.
#[derive(Clone, Debug, PartialEq)]
pub struct ToolSpec {
    /// A short name (e.g. the gripper file's stem).
    pub name: String,
    /// A stable fingerprint of the gripper's dimensions (e.g. `handey_scene::Gripper::fingerprint`).
    pub fingerprint: String,
    /// The gripper file, for messages.
    pub source: String,
    /// Flange ← gripper.
    pub pose_flange_gripper: DAffine3,
}
