//! Orientation-range tables: per cell of the arm's reach, grasp-plane normal and θ bin, the
//! branches that surely reach every pose, those that reach none, and the rest unsure; built
//! once per robot and gripper with the interval IK of `reach.rs`.
//!
//! [`Table`] and its layout here; the settings, region and tool in `settings.rs`, the build
//! (the proof of each entry) in `build.rs`, the queries in `query.rs`, the file format (header,
//! hashes, save and load with their identity checks) in `file.rs`.

use glam::{DAffine3, DMat3, DVec3};

use crate::reach::BranchReach;
use crate::sphere::{NormalIndex, fibonacci_normals, reference_axis};

mod build;
mod file;
mod query;
mod settings;

pub use file::{TABLE_FORMAT_VERSION, TableHeader, default_table_path, rebuild_command};
pub use settings::{MAX_TABLE_BUILD_BYTES, TableRegion, TableSettings, ToolSpec};

const REFERENCE_AXIS_RULE: &str =
    "r(n) = normalised projection of base z onto the plane normal to n; base x when |n.z| > 0.99";

/// An orientation-range table for one robot and gripper: the paper's pre-computed θ ranges,
/// made three-valued and conservative over whole cells. Immutable once built or loaded.
///
/// **Layout.** The base frame's joint-1 axis is the z axis (the OPW model's), and the arm's
/// IK is symmetric about it: turning a gripper pose about base z by φ turns joint 1 by φ and
/// leaves joints 2–6 and the branch unchanged. So a pose is tabulated in its **local frame**,
/// turned about z until the reference point lies at azimuth 0: reference point `(r, 0, z)`.
/// The (r, z) half-plane over the [`TableRegion`] is cut into square cells of side
/// [`TableSettings::cell`]. Per cell, per tabulated normal `n_k` (Fibonacci lattice, reference
/// axis `r_k` = [`reference_axis`]`(n_k)`) and per θ bin `[jΔ, (j+1)Δ]` (`Δ = 2π / bins`; θ
/// about `n_k` from `r_k` of the direction towards the flange, as the grasp planes'), an entry
/// holds a [`BranchReach`] for joints 2–6 (joint 1 free) valid for **every** pose
/// `(p, Q·R_k(θ))` with `p` in the cell (at azimuth 0), θ in the bin and `Q` any rotation by
/// at most [`TableHeader::normal_radius`] ρ.
///
/// **Proof of an entry.** `reach_local` (the crate's interval IK module) evaluates the interval IK of
/// `reach.rs` on the cell × bin with the wrist centre widened by `2 sin(ρ/2)·|w_g|` and every
/// flange-rotation entry by `2 sin(ρ/2)` (a rotation by at most ρ moves a vector of length
/// `ℓ` by at most `2 sin(ρ/2)·ℓ`, and each entry of a rotated unit axis by at most that);
/// unsure entries are split into 8 (r, z, θ halves) [`TableSettings::refine`] times and get
/// `sure` (`never`) where all children have it.
///
/// **Query** ([`Table::reach`]): a grasp-plane patch (rectangle × θ interval) is turned by
/// `−φ_c` (the azimuth of its centre); its azimuths lie within `φ_c ± δ`, its (r, z) within
/// the cells met, its normal within α of the nearest tabulated one; when `α + δ ≤ ρ` every
/// pose of the patch is, in its local frame, some `(p, Q·R_k(θ'))` of those entries (θ'
/// shifted by the transport of the reference axis, as the grasp frame's own θ), so the
/// patch's answer is the conjunction (sure where all entries are, never where all are) with
/// joint 1 checked on the patch itself. Anything the table cannot cover (a normal too far, a
/// point on the axis, outside the region) is [`BranchReach::UNKNOWN`], never "unreachable":
/// the caller evaluates those patches directly.
#[derive(Clone, Debug)]
pub struct Table {
    header: TableHeader,
    dims: [usize; 2],
    index: NormalIndex,
    reference_axes: Vec<DVec3>,
    /// Start of each (cell, normal)'s runs; length cells · normals + 1.
    starts: Vec<u32>,
    /// Runs over the θ bins: bits 0–7 sure, 8–15 never, 16–31 length − 1.
    runs: Vec<u32>,
    bin: f64,
}

impl Table {
    /// A table from its header and runs (shared by the build and the load): the normals,
    /// their reference axes and index, the cell counts and the bin width follow from the
    /// header.
    fn assemble(header: TableHeader, starts: Vec<u32>, runs: Vec<u32>) -> Table {
        let normals = fibonacci_normals(header.settings.normals as usize);
        let reference_axes = normals.iter().map(|n| reference_axis(*n)).collect();
        Table {
            dims: header.settings.dims(&header.region),
            bin: std::f64::consts::TAU / f64::from(header.settings.theta_bins),
            index: NormalIndex::with_covering(normals, header.normal_covering),
            reference_axes,
            starts,
            runs,
            header,
        }
    }

    /// The header (robot, gripper, settings, region, hashes).
    pub fn header(&self) -> &TableHeader {
        &self.header
    }

    /// The sampling settings.
    pub fn settings(&self) -> &TableSettings {
        &self.header.settings
    }

    /// The region covered.
    pub fn region(&self) -> &TableRegion {
        &self.header.region
    }

    /// The tabulated normals (local frame).
    pub fn normals(&self) -> &[DVec3] {
        self.index.normals()
    }

    /// The reference axis of each tabulated normal.
    pub fn reference_axes(&self) -> &[DVec3] {
        &self.reference_axes
    }

    /// Number of (r, z) cells along r and z.
    pub fn dims(&self) -> [usize; 2] {
        self.dims
    }

    /// Total number of stored runs (a measure of the file's size).
    pub fn run_count(&self) -> usize {
        self.runs.len()
    }

    /// The tool flange ← gripper the table was built for.
    pub fn pose_flange_gripper(&self) -> DAffine3 {
        DAffine3::from_mat3_translation(
            DMat3::from_cols_array(&self.header.tool_rotation),
            DVec3::from_array(self.header.tool_translation),
        )
    }

    /// The (r, z) ranges of cell `(ir, iz)`.
    pub fn cell_bounds(&self, ir: usize, iz: usize) -> ([f64; 2], [f64; 2]) {
        let h = self.header.settings.cell;
        let z0 = self.header.region.z_min + iz as f64 * h;
        ([ir as f64 * h, (ir + 1) as f64 * h], [z0, z0 + h])
    }
}

/// Packs a run of `len` bins with answer `a`.
fn pack(a: BranchReach, len: u32) -> u32 {
    u32::from(a.sure) | (u32::from(a.never) << 8) | ((len.saturating_sub(1)) << 16)
}

/// Unpacks a run: answer and length.
fn unpack(v: u32) -> (BranchReach, u32) {
    (
        BranchReach {
            sure: (v & 0xff) as u8,
            never: ((v >> 8) & 0xff) as u8,
        },
        (v >> 16) + 1,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pack_round_trips() {
        for (s, n, l) in [(0u8, 0u8, 1u32), (0xff, 0, 1024), (0x0f, 0xf0, 7)] {
            let a = BranchReach { sure: s, never: n };
            assert_eq!(unpack(pack(a, l)), (a, l));
        }
    }
}
