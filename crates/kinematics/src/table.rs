//! Orientation-range tables: per cell of the arm's reach, grasp-plane normal and θ bin, the
//! branches that surely reach every pose, those that reach none, and the rest unsure; built
//! once per robot and gripper with the interval IK of `reach.rs`.

use std::io::Write;
use std::path::{Path, PathBuf};

use glam::{DAffine3, DMat3, DQuat, DVec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::chain::fnv1a;
use crate::error::{KinematicsError, Result};
use crate::interval::{Interval, Tri};
use crate::reach::{BranchReach, GraspPlaneReach, PlaneMap, reach_local};
use crate::robot::Robot;
use crate::sphere::{NormalIndex, covering_estimate, fibonacci_normals, reference_axis};

/// Largest estimated working memory of [`Table::build`] ([`TableSettings::build_bytes`])
/// that [`TableSettings::validate`] accepts: 4 GiB.
pub const MAX_TABLE_BUILD_BYTES: u64 = 4 << 30;

/// Table file format version; bump when the layout or the meaning of the entries changes.
/// Version 2: three-valued entries over the robot's whole reach in cylindrical cells.
/// Version 3: the same entries, the body hashed with XXH3-64 (was a word-wise FNV-1a).
pub const TABLE_FORMAT_VERSION: u32 = 3;

const MAGIC: &[u8] = b"HANDEY-ORIENTATION-RANGE-TABLE\n";
const BODY_SEPARATOR: &[u8] = b"\n%%BODY%%\n";
const REFERENCE_AXIS_RULE: &str =
    "r(n) = normalised projection of base z onto the plane normal to n; base x when |n.z| > 0.99";

/// Normal neighbourhood radius of the entries: the estimated covering radius of the normals
/// times this factor, plus [`NORMAL_RADIUS_SLACK`] (room for the azimuth spread of a query).
const NORMAL_RADIUS_FACTOR: f64 = 1.15;
/// See [`NORMAL_RADIUS_FACTOR`], radians.
const NORMAL_RADIUS_SLACK: f64 = 0.02;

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
    pub fn of(robot: &Robot, pose_flange_gripper: &DAffine3) -> TableRegion {
        let p = robot.opw_parameters();
        let kappa = p.a2.hypot(p.c3);
        let arm = p.c2.abs() + kappa;
        let d = wrist_offset(robot, pose_flange_gripper).length();
        let r_wrist = (p.a1.abs() + arm).hypot(p.b);
        TableRegion {
            r_max: r_wrist + d + 1e-3,
            z_min: p.c1 - arm - d - 1e-3,
            z_max: p.c1 + arm + d + 1e-3,
        }
    }
}

/// The wrist centre in the gripper frame.
fn wrist_offset(robot: &Robot, pose_flange_gripper: &DAffine3) -> DVec3 {
    pose_flange_gripper
        .inverse()
        .transform_point3(DVec3::new(0.0, 0.0, -robot.wrist_to_flange()))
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

/// The RON header of a table file: what it was built for.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TableHeader {
    /// [`TABLE_FORMAT_VERSION`] when written.
    pub format_version: u32,
    /// The robot's name.
    pub robot_name: String,
    /// [`Robot::fingerprint`] in hex.
    pub robot_fingerprint: String,
    /// The gripper's name.
    pub gripper_name: String,
    /// The gripper's fingerprint.
    pub gripper_fingerprint: String,
    /// The tool rotation flange ← gripper (column-major 3 × 3).
    pub tool_rotation: [f64; 9],
    /// The tool translation flange ← gripper, metres.
    pub tool_translation: [f64; 3],
    /// The sampling settings.
    pub settings: TableSettings,
    /// The region covered (derived from the robot and the tool).
    pub region: TableRegion,
    /// The covering-radius estimate of the normals, radians.
    pub normal_covering: f64,
    /// The neighbourhood radius of every entry's normal, radians.
    pub normal_radius: f64,
    /// The reference-axis rule of the normals (informative).
    pub reference_axis_rule: String,
    /// Entries (cell × normal × θ bin × branch) sure, never and unsure (informative).
    pub counts: [u64; 3],
    /// Hash of version, robot, gripper, tool, settings and region.
    pub hash: String,
    /// Hash of the body bytes (detects truncation or corruption).
    pub body_hash: String,
}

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

/// The header hash of a table for this robot, tool and settings.
fn identity_hash(robot: &Robot, tool: &ToolSpec, settings: &TableSettings) -> String {
    let t = tool.pose_flange_gripper;
    let region = TableRegion::of(robot, &t);
    let text = format!(
        "v{TABLE_FORMAT_VERSION}|{:016x}|{}|{:?}|{:?}|{:?}|{:?}|{REFERENCE_AXIS_RULE}",
        robot.fingerprint(),
        tool.fingerprint,
        t.matrix3.to_cols_array(),
        t.translation.to_array(),
        settings,
        region
    );
    format!("{:016x}", fnv1a(text.as_bytes()))
}

/// The body hash: XXH3-64 (detects truncation and corruption; 1 MB in about 0.05 ms).
fn body_hash(bytes: &[u8]) -> u64 {
    xxhash_rust::xxh3::xxh3_64(bytes)
}

/// The file name under `dir` of the default table for this robot, tool and settings (the
/// identity hash is part of the name, so a changed robot or gripper gets a new file).
pub fn default_table_path(
    dir: &Path,
    robot: &Robot,
    tool: &ToolSpec,
    settings: &TableSettings,
) -> PathBuf {
    let safe = |s: &str| -> String {
        s.chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' {
                    c
                } else {
                    '_'
                }
            })
            .collect()
    };
    // Names are bounded (a 300-character robot name made the file name too long for the
    // file system): a long one keeps its first 40 characters and gets its hash.
    let bounded = |s: &str| -> String {
        let s = safe(s);
        if s.len() <= 48 {
            s
        } else {
            let head: String = s.chars().take(40).collect();
            format!("{head}-{:08x}", body_hash(s.as_bytes()) as u32)
        }
    };
    dir.join(format!(
        "{}-{}-v{TABLE_FORMAT_VERSION}-{}.table",
        bounded(robot.name()),
        bounded(&tool.name),
        identity_hash(robot, tool, settings)
    ))
}

/// The command that rebuilds a table.
pub fn rebuild_command(
    robot: &Robot,
    tool: &ToolSpec,
    settings: &TableSettings,
    out: &Path,
) -> String {
    format!(
        "handey tables --robot {} --gripper {} --out {} {}",
        robot.chain().source(),
        tool.source,
        out.display(),
        settings.cli_options()
    )
}

/// The grasp-plane frame (x = `r`, y = `n × r`, z = `n`, origin 0) of tabulated normal `n`.
fn normal_frame(n: DVec3, r: DVec3) -> DAffine3 {
    DAffine3::from_mat3_translation(DMat3::from_cols(r, n.cross(r), n), DVec3::ZERO)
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
        let region = TableRegion::of(robot, &tool.pose_flange_gripper);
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
        let grow_wrist = grow_rotation * wrist_offset(robot, &tool.pose_flange_gripper).length();
        let contexts: Vec<EntryContext<'_>> = normals
            .iter()
            .zip(&reference_axes)
            .map(|(n, r)| EntryContext {
                robot,
                map: PlaneMap::new(
                    &normal_frame(*n, *r),
                    robot.wrist_to_flange(),
                    &tool.pose_flange_gripper,
                ),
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
            hash: identity_hash(robot, tool, settings),
            body_hash: String::new(),
        };
        Ok(Self {
            header,
            dims,
            index: NormalIndex::with_covering(normals, covering),
            reference_axes,
            starts,
            runs,
            bin,
        })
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

    /// The stored answer (joints 2–6) of cell `(ir, iz)`, normal `k` and θ bin `j` (`UNKNOWN`
    /// for indices outside the table).
    pub fn entry(&self, ir: usize, iz: usize, k: usize, j: usize) -> BranchReach {
        let [nr, nz] = self.dims;
        let k_count = self.index.normals().len();
        if ir >= nr || iz >= nz || k >= k_count {
            return BranchReach::UNKNOWN;
        }
        let e = (iz * nr + ir) * k_count + k;
        let (Some(&lo), Some(&hi)) = (self.starts.get(e), self.starts.get(e + 1)) else {
            return BranchReach::UNKNOWN;
        };
        let mut at = 0usize;
        for &v in self.runs.get(lo as usize..hi as usize).unwrap_or(&[]) {
            let (a, len) = unpack(v);
            at += len as usize;
            if j < at {
                return a;
            }
        }
        BranchReach::UNKNOWN
    }

    /// The conjunction of bins `j0 ..= j1` (indices modulo the bin count; `j1 − j0` below it)
    /// of one (cell, normal).
    fn bins_answer(&self, e: usize, j0: i64, j1: i64) -> BranchReach {
        let bins = i64::from(self.header.settings.theta_bins);
        let (Some(&lo), Some(&hi)) = (self.starts.get(e), self.starts.get(e + 1)) else {
            return BranchReach::UNKNOWN;
        };
        let runs = self.runs.get(lo as usize..hi as usize).unwrap_or(&[]);
        let mut acc = BranchReach {
            sure: 0xff,
            never: 0xff,
        };
        // The wanted bins as at most two plain ranges within 0..bins.
        let a = j0.rem_euclid(bins);
        let b = a + (j1 - j0);
        let mut ranges = [(a, b.min(bins - 1)), (0, b - bins)];
        if b < bins {
            ranges[1] = (1, 0);
        }
        let mut start = 0i64;
        for &v in runs {
            let (ans, len) = unpack(v);
            let end = start + i64::from(len) - 1;
            if ranges
                .iter()
                .any(|&(lo, hi)| lo <= hi && start <= hi && end >= lo)
            {
                acc = acc.union(ans);
            }
            start = end + 1;
        }
        if start < bins {
            return BranchReach::UNKNOWN;
        }
        acc
    }

    /// Every branch's answer over a grasp-plane patch `[x0, x1] × [y0, y1] × [θ0, θ1]` of the
    /// grasp frame of `plane` (see the type's docs for the proof): joints 2–6 from the entries
    /// covering it, joint 1 on the patch itself. [`BranchReach::UNKNOWN`] where the table
    /// cannot cover the patch.
    pub fn reach(
        &self,
        plane: &GraspPlaneReach<'_>,
        x: [f64; 2],
        y: [f64; 2],
        theta: [f64; 2],
    ) -> BranchReach {
        self.reach_open(plane, x, y, theta, 0xff)
    }

    /// [`reach`](Self::reach) for the branches in `open`: joint 1 is checked only when the
    /// entries prove some of them reachable (a `never` needs no joint 1), so a useless lookup
    /// costs little.
    pub fn reach_open(
        &self,
        plane: &GraspPlaneReach<'_>,
        x: [f64; 2],
        y: [f64; 2],
        theta: [f64; 2],
        open: u8,
    ) -> BranchReach {
        let joints_2_6 = self.lookup(plane.pose_base_grasp(), x, y, theta);
        if joints_2_6.sure & open == 0 {
            return BranchReach {
                sure: 0,
                never: joints_2_6.never,
            };
        }
        with_joint1(joints_2_6, plane.joint1(x, y, theta))
    }

    /// Joints 2–6 of a patch from the entries (joint 1 free).
    fn lookup(
        &self,
        pose_base_grasp: &DAffine3,
        x: [f64; 2],
        y: [f64; 2],
        theta: [f64; 2],
    ) -> BranchReach {
        let unknown = BranchReach::UNKNOWN;
        let corners = [(x[0], y[0]), (x[1], y[0]), (x[1], y[1]), (x[0], y[1])]
            .map(|(a, b)| pose_base_grasp.transform_point3(DVec3::new(a, b, 0.0)));
        if !corners.iter().all(|c| c.is_finite()) {
            return unknown;
        }
        let (mut z0, mut z1, mut r1) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
        for c in &corners {
            z0 = z0.min(c.z);
            z1 = z1.max(c.z);
            r1 = r1.max(c.x.hypot(c.y));
        }
        let r0 = distance_to_quad(&corners);
        if r0 < 1e-6 {
            return unknown;
        }
        // Azimuths: the quadrilateral (convex, not around the axis) has its extreme azimuths
        // at corners; measured from the centre's.
        let centre = 0.25 * (corners[0] + corners[1] + corners[2] + corners[3]);
        let phi_c0 = centre.y.atan2(centre.x);
        let (mut d0, mut d1) = (f64::INFINITY, f64::NEG_INFINITY);
        for c in &corners {
            let d = wrap_pi(c.y.atan2(c.x) - phi_c0);
            d0 = d0.min(d);
            d1 = d1.max(d);
        }
        let phi_c = phi_c0 + 0.5 * (d0 + d1);
        let spread = 0.5 * (d1 - d0) + 1e-12;
        let turn = DQuat::from_rotation_z(-phi_c);
        let m = pose_base_grasp.matrix3;
        let n = (turn * m.z_axis).normalize();
        let u = (turn * m.x_axis).normalize();
        let k = self.index.nearest(n);
        let (Some(&n_k), Some(&r_k)) = (self.index.normals().get(k), self.reference_axes.get(k))
        else {
            return unknown;
        };
        let alpha = n_k.cross(n).length().atan2(n_k.dot(n));
        if alpha + spread > self.header.normal_radius - 1e-9 {
            return unknown;
        }
        // Carry r(n_k) into the queried plane by the shortest rotation n_k → n: grasp θ =
        // table θ + offset.
        let r_t = DQuat::from_rotation_arc(n_k, n) * r_k;
        let offset = n.dot(u.cross(r_t)).atan2(u.dot(r_t));
        let (t0, t1) = (theta[0].min(theta[1]), theta[0].max(theta[1]));
        if !(t0.is_finite() && t1.is_finite()) || t1 - t0 >= std::f64::consts::TAU {
            return unknown;
        }
        let j0 = ((t0 - offset - 1e-9) / self.bin).floor() as i64;
        let j1 = ((t1 - offset + 1e-9) / self.bin).floor() as i64;
        let h = self.header.settings.cell;
        let zr = self.header.region.z_min;
        let cell_of = |v: f64| ((v / h).floor()) as i64;
        let (ir0, ir1) = (cell_of(r0 - 1e-9), cell_of(r1 + 1e-9));
        let (iz0, iz1) = (cell_of(z0 - zr - 1e-9), cell_of(z1 - zr + 1e-9));
        let [nr, nz] = self.dims.map(|d| d as i64);
        if ir0 < 0 || iz0 < 0 || ir1 >= nr || iz1 >= nz {
            return unknown;
        }
        let k_count = self.index.normals().len();
        let mut acc = BranchReach {
            sure: 0xff,
            never: 0xff,
        };
        for iz in iz0..=iz1 {
            for ir in ir0..=ir1 {
                let e = ((iz * nr + ir) as usize) * k_count + k;
                acc = acc.union(self.bins_answer(e, j0, j1));
                if acc.sure == 0 && acc.never == 0 {
                    return acc;
                }
            }
        }
        acc
    }

    /// Writes the table atomically: to a temporary file in the same directory, then renamed.
    /// An interrupted write leaves at most a stray `.*.tmp` file, never a partial table.
    ///
    /// # Errors
    /// [`KinematicsError::Io`], [`KinematicsError::TableEncode`].
    pub fn save(&self, path: &Path) -> Result<()> {
        let mut body = Vec::with_capacity(8 + 4 * (self.starts.len() + self.runs.len()));
        body.extend_from_slice(&(self.starts.len() as u32).to_le_bytes());
        body.extend_from_slice(&(self.runs.len() as u32).to_le_bytes());
        for v in self.starts.iter().chain(&self.runs) {
            body.extend_from_slice(&v.to_le_bytes());
        }
        let mut header = self.header.clone();
        header.body_hash = format!("{:016x}", body_hash(&body));
        let header_text = ron::ser::to_string_pretty(&header, ron::ser::PrettyConfig::default())
            .map_err(|e| KinematicsError::TableEncode {
                path: path.to_path_buf(),
                message: format!("header: {e}"),
            })?;
        let io = |action: &'static str, p: &Path| {
            let p = p.to_path_buf();
            move |source| KinematicsError::Io {
                path: p,
                action,
                source,
            }
        };
        let dir = path
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        std::fs::create_dir_all(dir).map_err(io("create directory", dir))?;
        let file_name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "table".into());
        let tmp = dir.join(format!(".{file_name}.{}.tmp", std::process::id()));
        let result = (|| {
            let mut f = std::fs::File::create(&tmp).map_err(io("create", &tmp))?;
            f.write_all(MAGIC).map_err(io("write", &tmp))?;
            f.write_all(header_text.as_bytes())
                .map_err(io("write", &tmp))?;
            f.write_all(BODY_SEPARATOR).map_err(io("write", &tmp))?;
            f.write_all(&body).map_err(io("write", &tmp))?;
            f.sync_all().map_err(io("sync", &tmp))?;
            std::fs::rename(&tmp, path).map_err(io("rename into place", path))
        })();
        if result.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        result
    }

    /// Loads a table, refusing one built for another robot, gripper, tool transform, region,
    /// settings or format version (the message says what differs and how to rebuild).
    /// `expected_settings` may be `None` to accept any settings.
    ///
    /// # Errors
    /// [`KinematicsError::Io`], [`KinematicsError::TableCorrupt`],
    /// [`KinematicsError::TableMismatch`].
    pub fn load(
        path: &Path,
        robot: &Robot,
        tool: &ToolSpec,
        expected_settings: Option<&TableSettings>,
    ) -> Result<Self> {
        let bytes = crate::read::read_capped(path, crate::read::MAX_TABLE_FILE_BYTES, "table file")
            .map_err(|source| KinematicsError::Io {
                path: path.to_path_buf(),
                action: "read",
                source,
            })?;
        let settings_for_cmd = |h: Option<&TableHeader>| {
            expected_settings
                .cloned()
                .or_else(|| h.map(|h| h.settings.clone()))
                .unwrap_or_default()
        };
        let corrupt = |message: String, h: Option<&TableHeader>| KinematicsError::TableCorrupt {
            path: path.to_path_buf(),
            message,
            rebuild: rebuild_command(robot, tool, &settings_for_cmd(h), path),
        };
        let rest = bytes
            .strip_prefix(MAGIC)
            .ok_or_else(|| corrupt("not a handey table file (bad magic line)".into(), None))?;
        let sep = rest
            .windows(BODY_SEPARATOR.len())
            .position(|w| w == BODY_SEPARATOR)
            .ok_or_else(|| corrupt("no body separator".into(), None))?;
        let header_text = std::str::from_utf8(&rest[..sep])
            .map_err(|e| corrupt(format!("header is not UTF-8: {e}"), None))?;
        let body = &rest[sep + BODY_SEPARATOR.len()..];
        let mismatch = |found: String, expected: String, h: Option<&TableHeader>| {
            KinematicsError::TableMismatch {
                path: path.to_path_buf(),
                found,
                expected,
                rebuild: rebuild_command(robot, tool, &settings_for_cmd(h), path),
            }
        };
        // The version first, from the header's text, so that an older layout is named as
        // such rather than as unreadable.
        let version = header_text.split("format_version:").nth(1).and_then(|t| {
            t.trim_start()
                .split(|c: char| !c.is_ascii_digit())
                .next()
                .and_then(|d| d.parse::<u32>().ok())
        });
        if let Some(v) = version
            && v != TABLE_FORMAT_VERSION
        {
            return Err(mismatch(
                format!("table format version {v}"),
                format!(
                    "version {TABLE_FORMAT_VERSION} (three-valued entries over the robot's whole reach, XXH3 body hash)"
                ),
                None,
            ));
        }
        let header: TableHeader =
            ron::from_str(header_text).map_err(|e| corrupt(format!("header: {e}"), None))?;
        let h = Some(&header);
        let robot_fp = format!("{:016x}", robot.fingerprint());
        if header.robot_fingerprint != robot_fp {
            return Err(mismatch(
                format!(
                    "robot '{}' ({})",
                    header.robot_name, header.robot_fingerprint
                ),
                format!(
                    "robot '{}' ({robot_fp}) from {}",
                    robot.name(),
                    robot.chain().source()
                ),
                h,
            ));
        }
        if header.gripper_fingerprint != tool.fingerprint {
            return Err(mismatch(
                format!(
                    "gripper '{}' ({})",
                    header.gripper_name, header.gripper_fingerprint
                ),
                format!(
                    "gripper '{}' ({}) from {}",
                    tool.name, tool.fingerprint, tool.source
                ),
                h,
            ));
        }
        let t = tool.pose_flange_gripper;
        if header.tool_rotation != t.matrix3.to_cols_array()
            || header.tool_translation != t.translation.to_array()
        {
            return Err(mismatch(
                format!(
                    "tool transform {:?} / {:?}",
                    header.tool_rotation, header.tool_translation
                ),
                format!(
                    "tool transform {:?} / {:?}",
                    t.matrix3.to_cols_array(),
                    t.translation.to_array()
                ),
                h,
            ));
        }
        let region = TableRegion::of(robot, &t);
        if header.region != region {
            return Err(mismatch(
                format!(
                    "region r ≤ {:.4} m, z ∈ [{:.4}, {:.4}] m",
                    header.region.r_max, header.region.z_min, header.region.z_max
                ),
                format!(
                    "the reach of this robot and tool, r ≤ {:.4} m, z ∈ [{:.4}, {:.4}] m",
                    region.r_max, region.z_min, region.z_max
                ),
                h,
            ));
        }
        if let Some(s) = expected_settings
            && &header.settings != s
        {
            return Err(mismatch(
                format!("settings {:?}", header.settings),
                format!("settings {s:?}"),
                h,
            ));
        }
        let expected_hash = identity_hash(robot, tool, &header.settings);
        if header.hash != expected_hash {
            return Err(mismatch(
                format!("identity hash {}", header.hash),
                format!("identity hash {expected_hash}"),
                h,
            ));
        }
        if header.body_hash != format!("{:016x}", body_hash(body)) {
            return Err(corrupt(
                "body hash mismatch (truncated or modified file)".into(),
                h,
            ));
        }
        header
            .settings
            .validate(&header.region)
            .map_err(|e| corrupt(format!("settings: {e}"), h))?;
        let word = |i: usize| -> Option<u32> {
            let b = body.get(4 * i..4 * i + 4)?;
            let mut w = [0u8; 4];
            w.copy_from_slice(b);
            Some(u32::from_le_bytes(w))
        };
        let layout = || corrupt("body does not match the header's layout".into(), h);
        let (n_starts, n_runs) = match (word(0), word(1)) {
            (Some(a), Some(b)) => (a as usize, b as usize),
            _ => return Err(layout()),
        };
        let dims = header.settings.dims(&header.region);
        let k_count = header.settings.normals as usize;
        let entries = dims[0] * dims[1] * k_count;
        if n_starts != entries + 1 || body.len() != 4 * (2 + n_starts + n_runs) {
            return Err(layout());
        }
        let mut words = body[8..]
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]));
        let starts: Vec<u32> = words.by_ref().take(n_starts).collect();
        let runs: Vec<u32> = words.collect();
        let bins = header.settings.theta_bins;
        let consistent = starts.first() == Some(&0)
            && starts.windows(2).all(|w| w[0] <= w[1])
            && starts.last().map(|&l| l as usize) == Some(runs.len())
            && starts.windows(2).all(|w| {
                runs.get(w[0] as usize..w[1] as usize)
                    .is_some_and(|rs| rs.iter().map(|&v| unpack(v).1).sum::<u32>() == bins)
            });
        if !consistent {
            return Err(layout());
        }
        let normals = fibonacci_normals(k_count);
        let reference_axes = normals.iter().map(|n| reference_axis(*n)).collect();
        let bin = std::f64::consts::TAU / f64::from(bins);
        let covering = header.normal_covering;
        Ok(Self {
            header,
            dims,
            index: NormalIndex::with_covering(normals, covering),
            reference_axes,
            starts,
            runs,
            bin,
        })
    }

    /// Loads the table at `path`, or builds and saves it when it is missing, corrupt or was
    /// built for something else (meant for the default path from [`default_table_path`],
    /// whose name already encodes robot, gripper and settings).
    ///
    /// # Errors
    /// [`KinematicsError::Io`] (other than a missing file), [`KinematicsError::BadSettings`].
    pub fn load_or_build(
        path: &Path,
        robot: &Robot,
        tool: &ToolSpec,
        settings: &TableSettings,
        progress: impl Fn(u64) + Sync,
    ) -> Result<Self> {
        match Self::load(path, robot, tool, Some(settings)) {
            Ok(table) => return Ok(table),
            Err(KinematicsError::Io { source, .. })
                if source.kind() != std::io::ErrorKind::NotFound =>
            {
                return Err(KinematicsError::Io {
                    path: path.to_path_buf(),
                    action: "read",
                    source,
                });
            }
            Err(_) => {}
        }
        let table = Self::build(robot, tool, settings, progress)?;
        table.save(path)?;
        Ok(table)
    }
}

/// Joints 2–6 answers combined with joint 1's per shoulder (front = arm branches 0, 1 =
/// branches 0..4; back = branches 4..8).
fn with_joint1(mut a: BranchReach, j1: [Tri; 2]) -> BranchReach {
    for (sh, t) in j1.into_iter().enumerate() {
        let bits = 0x0fu8 << (4 * sh);
        match t {
            Tri::Sure => {}
            Tri::Never => {
                a.sure &= !bits;
                a.never |= bits;
            }
            Tri::Unsure => a.sure &= !bits,
        }
    }
    a
}

/// Distance from the z axis to the convex quadrilateral `corners` (projected onto the xy
/// plane): 0 when the projection holds the axis.
fn distance_to_quad(corners: &[DVec3; 4]) -> f64 {
    let p: Vec<glam::DVec2> = corners.iter().map(|c| c.truncate()).collect();
    let mut inside_pos = true;
    let mut inside_neg = true;
    let mut best = f64::INFINITY;
    for i in 0..4 {
        let (a, b) = (p[i], p[(i + 1) % 4]);
        let cross = a.perp_dot(b);
        inside_pos &= cross >= 0.0;
        inside_neg &= cross <= 0.0;
        let ab = b - a;
        let t = if ab.length_squared() > 0.0 {
            (-a.dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
        } else {
            0.0
        };
        best = best.min((a + t * ab).length());
    }
    if inside_pos || inside_neg { 0.0 } else { best }
}

/// Wraps to (−π, π].
fn wrap_pi(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let w = a - TAU * ((a + PI) / TAU).floor();
    if w <= -PI { w + TAU } else { w }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn pack_round_trips() {
        for (s, n, l) in [(0u8, 0u8, 1u32), (0xff, 0, 1024), (0x0f, 0xf0, 7)] {
            let a = BranchReach { sure: s, never: n };
            assert_eq!(unpack(pack(a, l)), (a, l));
        }
    }

    #[test]
    fn quad_distance_and_azimuth_wrap() {
        let sq =
            [(1.0, -0.5), (2.0, -0.5), (2.0, 0.5), (1.0, 0.5)].map(|(x, y)| DVec3::new(x, y, 0.3));
        assert!((distance_to_quad(&sq) - 1.0).abs() < 1e-12);
        let around = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
            .map(|(x, y)| DVec3::new(x, y, 0.0));
        assert_eq!(distance_to_quad(&around), 0.0);
        assert!((wrap_pi(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn joint1_is_combined_per_shoulder() {
        let a = BranchReach {
            sure: 0b1010_0101,
            never: 0b0101_0000,
        };
        let b = with_joint1(a, [Tri::Unsure, Tri::Never]);
        assert_eq!(b.sure, 0);
        assert_eq!(b.never, 0xf0);
        let c = with_joint1(a, [Tri::Sure, Tri::Sure]);
        assert_eq!(c, a);
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod local_tests {
    use super::*;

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
            let map = PlaneMap::new(&normal_frame(n, r), robot.wrist_to_flange(), &tool);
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
