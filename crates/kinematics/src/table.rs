//! Orientation-range tables: the paper's pre-computed θ ranges per region, normal and branch.

use std::io::Write;
use std::path::{Path, PathBuf};

use glam::{DAffine3, DMat3, DQuat, DVec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::chain::fnv1a;
use crate::error::{KinematicsError, Result};
use crate::robot::{Branch, Robot};
use crate::sphere::{NormalIndex, fibonacci_normals, reference_axis};

/// Largest estimated working memory of [`Table::build`] ([`TableSettings::build_bytes`])
/// that [`TableSettings::validate`] accepts: 4 GiB. Settings over it are refused up front with
/// the figure instead of running into an out-of-memory kill. The default settings need about
/// 47 MB.
pub const MAX_TABLE_BUILD_BYTES: u64 = 4 << 30;

/// Table file format version; bump when the layout or the sampling rules change.
pub const TABLE_FORMAT_VERSION: u32 = 1;

/// The eight corners of a region cell as index offsets, lower corner first, upper corner last.
const CELL_CORNERS: [(usize, usize, usize); 8] = [
    (0, 0, 0),
    (1, 0, 0),
    (0, 1, 0),
    (1, 1, 0),
    (0, 0, 1),
    (1, 0, 1),
    (0, 1, 1),
    (1, 1, 1),
];

const MAGIC: &[u8] = b"HANDEY-ORIENTATION-RANGE-TABLE\n";
const BODY_SEPARATOR: &[u8] = b"\n%%BODY%%\n";
const REFERENCE_AXIS_RULE: &str =
    "r(n) = normalised projection of base z onto the plane normal to n; base x when |n.z| > 0.99";

/// How a table is sampled.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TableSettings {
    /// Lower corner of the region box, robot base frame, metres.
    pub region_min: [f64; 3],
    /// Upper corner of the region box, robot base frame, metres.
    pub region_max: [f64; 3],
    /// Cell side, metres.
    pub region_cell: f64,
    /// Number of tabulated grasp-plane normals.
    pub normals: u32,
    /// Number of θ samples around the circle.
    pub theta_samples: u32,
    /// Ranges narrower than this (radians) are dropped.
    pub min_width: f64,
}

impl Default for TableSettings {
    /// The default workspace box of `fixtures/scenes/README.md` (x ∈ [0.25, 0.75],
    /// y ∈ [−0.35, 0.35], world z ∈ [−0.4, 0.0], i.e. PUMA base z ∈ [0.2718, 0.6718], the base
    /// standing 0.6718 m below the world origin) grown by 5 cm on every side so that approach and
    /// departure points next to the fixtures' objects are covered: base-frame x ∈ [0.2, 0.8],
    /// y ∈ [−0.4, 0.4], z ∈ [0.2218, 0.7218]; 0.1 m cells (6 × 8 × 5), 512 normals, 128 θ
    /// samples, minimum width two θ steps.
    fn default() -> Self {
        Self {
            region_min: [0.2, -0.4, 0.2218],
            region_max: [0.8, 0.4, 0.7218],
            region_cell: 0.1,
            normals: 512,
            theta_samples: 128,
            min_width: 2.0 * std::f64::consts::TAU / 128.0,
        }
    }
}

impl TableSettings {
    /// Number of cells along x, y, z.
    pub fn dims(&self) -> [usize; 3] {
        std::array::from_fn(|i| {
            let n = ((self.region_max[i] - self.region_min[i]) / self.region_cell - 1e-9).ceil();
            if n.is_finite() && n >= 1.0 {
                n as usize
            } else {
                1
            }
        })
    }

    /// Number of sample points (cell corners plus cell centres): the unit of build progress.
    pub fn sample_point_count(&self) -> u64 {
        let [nx, ny, nz] = self.dims().map(|n| n as u64);
        let corners = (nx + 1).saturating_mul(ny + 1).saturating_mul(nz + 1);
        corners.saturating_add(nx.saturating_mul(ny).saturating_mul(nz))
    }

    /// Number of region cells (saturating; exact below `u64::MAX`).
    fn cell_count(&self) -> u64 {
        let [nx, ny, nz] = self.dims().map(|n| n as u64);
        nx.saturating_mul(ny).saturating_mul(nz)
    }

    /// Estimated peak memory of [`Table::build`] in bytes (saturating): the feasibility masks
    /// (per sample point, normal and branch one bit per θ sample, rounded up to 64-bit words),
    /// the per-(normal, θ) flange frames and the per-(cell, normal) index. The θ ranges
    /// themselves come on top (at most a few per (cell, normal, branch), usually far fewer).
    pub fn build_bytes(&self) -> u64 {
        let normals = u64::from(self.normals);
        let words = u64::from(self.theta_samples).div_ceil(64);
        let masks = self
            .sample_point_count()
            .saturating_mul(normals.saturating_mul(8 * 8 * words).saturating_add(24));
        let frames = normals.saturating_mul(u64::from(self.theta_samples)) * 96;
        let index = self.cell_count().saturating_mul(normals).saturating_mul(4);
        masks.saturating_add(frames).saturating_add(index)
    }

    /// Checks the settings.
    ///
    /// # Errors
    /// [`KinematicsError::BadSettings`] naming the field.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: &'static str, value: String, expected: &'static str| {
            Err(KinematicsError::BadSettings {
                field,
                value,
                expected,
            })
        };
        for i in 0..3 {
            let (lo, hi) = (self.region_min[i], self.region_max[i]);
            if !lo.is_finite() || !hi.is_finite() || lo >= hi {
                return bad(
                    "region_min/region_max",
                    format!("{:?}/{:?}", self.region_min, self.region_max),
                    "finite, min < max on every axis",
                );
            }
        }
        if !(self.region_cell.is_finite() && self.region_cell > 0.0) {
            return bad("region_cell", self.region_cell.to_string(), "finite, > 0");
        }
        let cells = self.cell_count();
        if cells > 1_000_000 {
            let [nx, ny, nz] = self.dims();
            let cells = if cells == u64::MAX {
                "over 1.8e19".to_string()
            } else {
                cells.to_string()
            };
            return bad(
                "region_cell",
                format!("{} ({nx} x {ny} x {nz} = {cells} cells)", self.region_cell),
                "at most 10^6 cells in the box",
            );
        }
        if !(1..=100_000).contains(&self.normals) {
            return bad("normals", self.normals.to_string(), "1 ..= 100000");
        }
        if !(8..=16_384).contains(&self.theta_samples) {
            return bad(
                "theta_samples",
                self.theta_samples.to_string(),
                "8 ..= 16384",
            );
        }
        if !(self.min_width.is_finite() && self.min_width >= 0.0) {
            return bad("min_width", self.min_width.to_string(), "finite, >= 0");
        }
        let needed_bytes = self.build_bytes();
        if needed_bytes > MAX_TABLE_BUILD_BYTES {
            return Err(KinematicsError::TableTooLarge {
                needed_bytes,
                limit_bytes: MAX_TABLE_BUILD_BYTES,
                points: self.sample_point_count(),
                normals: self.normals,
                theta_samples: self.theta_samples,
            });
        }
        Ok(())
    }

    /// The `cargo xtask tables` options reproducing these settings.
    pub fn xtask_options(&self) -> String {
        let [x0, y0, z0] = self.region_min;
        let [x1, y1, z1] = self.region_max;
        format!(
            "--box {x0} {y0} {z0} {x1} {y1} {z1} --region-cell {} --normals {} --theta-samples {} --min-width {}",
            self.region_cell, self.normals, self.theta_samples, self.min_width
        )
    }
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
    /// The tool translation flange ← gripper, metres (informative).
    pub tool_translation: [f64; 3],
    /// The sampling settings.
    pub settings: TableSettings,
    /// The reference-axis rule of the normals (informative).
    pub reference_axis_rule: String,
    /// Hash of version, robot, gripper and settings.
    pub hash: String,
    /// Hash of the body bytes (detects truncation or corruption).
    pub body_hash: String,
}

#[derive(Serialize, Deserialize)]
struct TableBody {
    /// Start of each (region, normal)'s ranges in `ranges`; length regions · normals + 1.
    starts: Vec<u32>,
    /// Packed ranges: bits 0..3 branch, 3..17 first θ sample, 17..32 length in θ steps.
    ranges: Vec<u32>,
}

fn pack(branch: u8, start: u32, len: u32) -> u32 {
    u32::from(branch) | (start << 3) | (len << 17)
}

fn unpack(v: u32) -> (u8, u32, u32) {
    ((v & 7) as u8, (v >> 3) & 0x3fff, v >> 17)
}

/// Legal θ ranges per branch for one query, in the grasp frame's own θ (about the grasp
/// frame's z axis `n`, from its x axis `u`). Each range is `(lo, hi)` with `lo ∈ [0, 2π)` and
/// `lo ≤ hi ≤ lo + 2π`; it covers `lo..=hi` modulo 2π (`(lo, lo + 2π)` is the whole circle).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ThetaRanges {
    /// Ranges per [`Branch`] index.
    pub per_branch: [Vec<(f64, f64)>; 8],
}

impl ThetaRanges {
    /// Whether θ (any real, taken modulo 2π) lies in a range of `branch`.
    pub fn contains(&self, branch: Branch, theta: f64) -> bool {
        self.per_branch[usize::from(branch.index() & 7)]
            .iter()
            .any(|&(lo, hi)| (theta - lo).rem_euclid(std::f64::consts::TAU) <= hi - lo + 1e-12)
    }

    /// Whether θ lies in a range of any branch.
    pub fn contains_any(&self, theta: f64) -> bool {
        Branch::ALL.iter().any(|b| self.contains(*b, theta))
    }

    /// The union over all branches, as sorted, disjoint, non-wrapping intervals within
    /// `[0, 2π]` (a range crossing 2π is split in two).
    pub fn union_all(&self) -> Vec<(f64, f64)> {
        use std::f64::consts::TAU;
        let mut pieces: Vec<(f64, f64)> = Vec::new();
        for &(lo, hi) in self.per_branch.iter().flatten() {
            if hi - lo >= TAU {
                return vec![(0.0, TAU)];
            }
            let lo = lo.rem_euclid(TAU);
            let hi = lo + (hi - lo);
            if hi > TAU {
                pieces.push((lo, TAU));
                pieces.push((0.0, hi - TAU));
            } else {
                pieces.push((lo, hi));
            }
        }
        pieces.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut merged: Vec<(f64, f64)> = Vec::with_capacity(pieces.len());
        for (lo, hi) in pieces {
            match merged.last_mut() {
                Some(last) if lo <= last.1 => last.1 = last.1.max(hi),
                _ => merged.push((lo, hi)),
            }
        }
        merged
    }

    /// True when no branch has a range.
    pub fn is_empty(&self) -> bool {
        self.per_branch.iter().all(Vec::is_empty)
    }
}

/// An orientation-range table for one robot and gripper: the paper's "very simple
/// pre-computed approximation" of the gripper rotations θ about a grasp-plane normal for which
/// the arm has an IK solution. Immutable once built or loaded.
///
/// Layout: the region box (robot base frame) is cut into cubic cells of side `region_cell`
/// (the last cell along an axis is clipped at the box). For every cell, its 8 corners and its
/// centre are the sample points; for every tabulated normal `n` (a Fibonacci lattice of
/// `normals` directions) with its reference axis `r(n)` ([`reference_axis`]) and every θ sample
/// `θ_j = j · 2π / theta_samples`, the gripper is put with its reference point at the sample
/// point, its x axis along `n` and its "towards the flange" direction (−z) at
/// `cos θ · r + sin θ · (n × r)`, and the fast IK ([`Robot::feasible_branches`]) says which
/// branches reach it within the joint limits. Per branch, the feasible θ samples of the nine
/// points are intersected, maximal circular runs of feasible samples become ranges
/// `[θ_first, θ_last]`, and ranges narrower than `min_width` are dropped.
///
/// The result is conservative **only at the sampled points and θ samples**: between samples a
/// θ in a range is very likely, but not proven, feasible; a nearby normal is only an
/// approximation. Callers verify final plans with exact IK.
#[derive(Clone, Debug)]
pub struct Table {
    header: TableHeader,
    dims: [usize; 3],
    index: NormalIndex,
    reference_axes: Vec<DVec3>,
    starts: Vec<u32>,
    ranges: Vec<u32>,
    step: f64,
}

/// The header hash of a table for this robot, tool and settings.
fn identity_hash(robot: &Robot, tool: &ToolSpec, settings: &TableSettings) -> String {
    let t = tool.pose_flange_gripper;
    let text = format!(
        "v{TABLE_FORMAT_VERSION}|{:016x}|{}|{:?}|{:?}|{:?}|{REFERENCE_AXIS_RULE}",
        robot.fingerprint(),
        tool.fingerprint,
        t.matrix3.to_cols_array(),
        t.translation.to_array(),
        settings
    );
    format!("{:016x}", fnv1a(text.as_bytes()))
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
    dir.join(format!(
        "{}-{}-{}.table",
        safe(robot.name()),
        safe(&tool.name),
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
        "cargo xtask tables --robot {} --gripper {} --out {} {}",
        robot.chain().source(),
        tool.source,
        out.display(),
        settings.xtask_options()
    )
}

/// Pose base ← gripper rotation for normal `n`, reference `r` and θ.
fn gripper_rotation(n: DVec3, r: DVec3, theta: f64) -> DMat3 {
    let s = n.cross(r);
    let (st, ct) = theta.sin_cos();
    let towards_flange = ct * r + st * s;
    let z = -towards_flange;
    let x = n;
    let y = z.cross(x);
    DMat3::from_cols(x, y, z)
}

impl Table {
    /// Builds a table in parallel (rayon). `progress` is called with an increment after each
    /// sample point (the total is [`TableSettings::sample_point_count`]).
    ///
    /// # Errors
    /// [`KinematicsError::BadSettings`].
    pub fn build(
        robot: &Robot,
        tool: &ToolSpec,
        settings: &TableSettings,
        progress: impl Fn(u64) + Sync,
    ) -> Result<Self> {
        settings.validate()?;
        let dims = settings.dims();
        let [nx, ny, nz] = dims;
        let k_count = settings.normals as usize;
        let n_theta = settings.theta_samples as usize;
        let words = n_theta.div_ceil(64);
        let step = std::f64::consts::TAU / n_theta as f64;
        let normals = fibonacci_normals(k_count);
        let reference_axes: Vec<DVec3> = normals.iter().map(|n| reference_axis(*n)).collect();

        // Per (normal, θ): the flange rotation and base-frame offset gripper → flange.
        let pose_gripper_flange = tool.pose_flange_gripper.inverse();
        let flange_frames: Vec<(DMat3, DVec3)> = (0..k_count * n_theta)
            .map(|i| {
                let (k, j) = (i / n_theta, i % n_theta);
                let r_bg = gripper_rotation(normals[k], reference_axes[k], j as f64 * step);
                let r_bf = r_bg * pose_gripper_flange.matrix3;
                (r_bf, r_bg * pose_gripper_flange.translation)
            })
            .collect();

        let cell_bound = |axis: usize, i: usize| {
            (settings.region_min[axis] + i as f64 * settings.region_cell)
                .min(settings.region_max[axis])
        };
        let corner_count = (nx + 1) * (ny + 1) * (nz + 1);
        let corner_index = |i: usize, j: usize, k: usize| i + (nx + 1) * (j + (ny + 1) * k);
        let mut points: Vec<DVec3> = Vec::with_capacity(corner_count + nx * ny * nz);
        for k in 0..=nz {
            for j in 0..=ny {
                for i in 0..=nx {
                    points.push(DVec3::new(
                        cell_bound(0, i),
                        cell_bound(1, j),
                        cell_bound(2, k),
                    ));
                }
            }
        }
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let lo = DVec3::new(cell_bound(0, i), cell_bound(1, j), cell_bound(2, k));
                    let hi = DVec3::new(
                        cell_bound(0, i + 1),
                        cell_bound(1, j + 1),
                        cell_bound(2, k + 1),
                    );
                    points.push(0.5 * (lo + hi));
                }
            }
        }

        // Feasible θ bits per point, normal, branch.
        let bits_per_point = k_count * 8 * words;
        let masks: Vec<Vec<u64>> = points
            .par_iter()
            .map(|p| {
                let mut bits = vec![0u64; bits_per_point];
                for k in 0..k_count {
                    for j in 0..n_theta {
                        let (rotation, offset) = flange_frames[k * n_theta + j];
                        let pose = DAffine3 {
                            matrix3: rotation,
                            translation: *p + offset,
                        };
                        let mut mask = robot.feasible_branches(&pose);
                        while mask != 0 {
                            let b = mask.trailing_zeros() as usize;
                            mask &= mask - 1;
                            bits[(k * 8 + b) * words + j / 64] |= 1u64 << (j % 64);
                        }
                    }
                }
                progress(1);
                bits
            })
            .collect();

        // Intersect per region, extract circular runs.
        let min_steps = settings.min_width / step;
        let region_ranges: Vec<Vec<(u32, u32)>> = (0..nx * ny * nz)
            .into_par_iter()
            .map(|r| {
                let (i, j, k) = (r % nx, (r / nx) % ny, r / (nx * ny));
                let mut members = Vec::with_capacity(9);
                for (di, dj, dk) in CELL_CORNERS {
                    members.push(corner_index(i + di, j + dj, k + dk));
                }
                members.push(corner_count + r);
                // (normal index, packed range), ordered by normal then branch.
                let mut out: Vec<(u32, u32)> = Vec::new();
                let mut acc = vec![0u64; words];
                for kn in 0..k_count {
                    for b in 0..8u8 {
                        let base = (kn * 8 + usize::from(b)) * words;
                        acc.iter_mut().for_each(|w| *w = u64::MAX);
                        for &m in &members {
                            for (w, a) in acc.iter_mut().enumerate() {
                                *a &= masks[m][base + w];
                            }
                        }
                        for (start, len) in circular_runs(&acc, n_theta) {
                            if len as f64 >= min_steps - 1e-9 {
                                out.push((kn as u32, pack(b, start, len)));
                            }
                        }
                    }
                }
                out
            })
            .collect();

        let mut starts = Vec::with_capacity(nx * ny * nz * k_count + 1);
        let mut ranges = Vec::new();
        starts.push(0u32);
        for region in &region_ranges {
            let mut cursor = 0;
            for kn in 0..k_count as u32 {
                while cursor < region.len() && region[cursor].0 == kn {
                    ranges.push(region[cursor].1);
                    cursor += 1;
                }
                starts.push(ranges.len() as u32);
            }
        }
        let header = TableHeader {
            format_version: TABLE_FORMAT_VERSION,
            robot_name: robot.name().to_string(),
            robot_fingerprint: format!("{:016x}", robot.fingerprint()),
            gripper_name: tool.name.clone(),
            gripper_fingerprint: tool.fingerprint.clone(),
            tool_translation: tool.pose_flange_gripper.translation.to_array(),
            settings: settings.clone(),
            reference_axis_rule: REFERENCE_AXIS_RULE.to_string(),
            hash: identity_hash(robot, tool, settings),
            body_hash: String::new(),
        };
        Ok(Self {
            header,
            dims,
            index: NormalIndex::new(normals),
            reference_axes,
            starts,
            ranges,
            step,
        })
    }

    /// The header (robot, gripper, settings, hashes).
    pub fn header(&self) -> &TableHeader {
        &self.header
    }

    /// The sampling settings.
    pub fn settings(&self) -> &TableSettings {
        &self.header.settings
    }

    /// The tabulated normals (base frame).
    pub fn normals(&self) -> &[DVec3] {
        self.index.normals()
    }

    /// The reference axis of each tabulated normal.
    pub fn reference_axes(&self) -> &[DVec3] {
        &self.reference_axes
    }

    /// Number of regions (cells).
    pub fn region_count(&self) -> usize {
        self.dims.iter().product()
    }

    /// Total number of stored ranges.
    pub fn range_count(&self) -> usize {
        self.ranges.len()
    }

    /// The region containing `p_base`, if inside the box.
    pub fn region_of(&self, p_base: DVec3) -> Option<usize> {
        let s = &self.header.settings;
        let mut idx = [0usize; 3];
        for axis in 0..3 {
            let v = p_base[axis];
            if !(v >= s.region_min[axis] && v <= s.region_max[axis]) {
                return None;
            }
            let i = ((v - s.region_min[axis]) / s.region_cell) as usize;
            idx[axis] = i.min(self.dims[axis] - 1);
        }
        Some(idx[0] + self.dims[0] * (idx[1] + self.dims[1] * idx[2]))
    }

    /// The sample points of region `r` (its 8 corners, then its centre), base frame.
    pub fn region_sample_points(&self, r: usize) -> [DVec3; 9] {
        let s = &self.header.settings;
        let [nx, ny, _] = self.dims;
        let (i, j, k) = (r % nx, (r / nx) % ny, r / (nx * ny));
        let bound = |axis: usize, i: usize| {
            (s.region_min[axis] + i as f64 * s.region_cell).min(s.region_max[axis])
        };
        let mut out = [DVec3::ZERO; 9];
        let mut lo = DVec3::ZERO;
        let mut hi = DVec3::ZERO;
        for (slot, (di, dj, dk)) in CELL_CORNERS.into_iter().enumerate() {
            out[slot] = DVec3::new(bound(0, i + di), bound(1, j + dj), bound(2, k + dk));
            if slot == 0 {
                lo = out[slot];
            }
            if slot == 7 {
                hi = out[slot];
            }
        }
        out[8] = 0.5 * (lo + hi);
        out
    }

    /// The stored ranges of region `r` and tabulated normal `k`, in the table's own θ (about
    /// normal `k` from its reference axis), per branch.
    pub fn stored_ranges(&self, r: usize, k: usize) -> ThetaRanges {
        self.ranges_with_offset(r, k, 0.0)
    }

    fn ranges_with_offset(&self, r: usize, k: usize, offset: f64) -> ThetaRanges {
        let mut out = ThetaRanges::default();
        let cell = r * self.index.normals().len() + k;
        let (Some(&lo), Some(&hi)) = (self.starts.get(cell), self.starts.get(cell + 1)) else {
            return out;
        };
        for &packed in self.ranges.get(lo as usize..hi as usize).unwrap_or(&[]) {
            let (b, start, len) = unpack(packed);
            let a = (start as f64 * self.step + offset).rem_euclid(std::f64::consts::TAU);
            out.per_branch[usize::from(b & 7)].push((a, a + len as f64 * self.step));
        }
        out
    }

    /// Legal θ ranges for a gripper reference point `p_base` in a grasp plane with normal
    /// `n_base` and in-plane axis `u_base` (all in the robot base frame), in the grasp frame's
    /// own θ (from `u` about `n`). Uses the region containing the point and the nearest
    /// tabulated normal; `None` outside the region box or when `n` is zero or `u` is parallel
    /// to `n`.
    pub fn query_base_point(
        &self,
        p_base: DVec3,
        n_base: DVec3,
        u_base: DVec3,
    ) -> Option<ThetaRanges> {
        let r = self.region_of(p_base)?;
        let n = n_base.try_normalize()?;
        let u = (u_base - u_base.dot(n) * n).try_normalize()?;
        let k = self.index.nearest(n);
        let n_k = *self.index.normals().get(k)?;
        let r_k = *self.reference_axes.get(k)?;
        // Carry r(n_k) into the queried plane by the shortest rotation n_k → n.
        let r_t = DQuat::from_rotation_arc(n_k, n) * r_k;
        let offset = n.dot(u.cross(r_t)).atan2(u.dot(r_t));
        Some(self.ranges_with_offset(r, k, offset))
    }

    /// This table placed in the world by the robot base pose world ← base.
    pub fn with_base(&self, pose_world_base: DAffine3) -> PlacedTable<'_> {
        PlacedTable {
            table: self,
            pose_base_world: pose_world_base.inverse(),
        }
    }

    /// Writes the table atomically: to a temporary file in the same directory, then renamed.
    /// An interrupted write leaves at most a stray `.*.tmp` file, never a partial table.
    ///
    /// # Errors
    /// [`KinematicsError::Io`].
    pub fn save(&self, path: &Path) -> Result<()> {
        let body = postcard::to_stdvec(&TableBody {
            starts: self.starts.clone(),
            ranges: self.ranges.clone(),
        })
        .map_err(|e| KinematicsError::TableEncode {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let mut header = self.header.clone();
        header.body_hash = format!("{:016x}", fnv1a(&body));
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

    /// Loads a table, refusing one built for another robot, gripper, settings or format
    /// version (the message says how to rebuild). `expected_settings` may be `None` to accept
    /// any settings.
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
        let bytes = std::fs::read(path).map_err(|source| KinematicsError::Io {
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
        let body_bytes = &rest[sep + BODY_SEPARATOR.len()..];
        let header: TableHeader =
            ron::from_str(header_text).map_err(|e| corrupt(format!("header: {e}"), None))?;
        let mismatch = |found: String, expected: String| KinematicsError::TableMismatch {
            path: path.to_path_buf(),
            found,
            expected,
            rebuild: rebuild_command(robot, tool, &settings_for_cmd(Some(&header)), path),
        };
        if header.format_version != TABLE_FORMAT_VERSION {
            return Err(mismatch(
                format!("table format version {}", header.format_version),
                format!("version {TABLE_FORMAT_VERSION}"),
            ));
        }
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
            ));
        }
        if let Some(s) = expected_settings
            && &header.settings != s
        {
            return Err(mismatch(
                format!("settings {:?}", header.settings),
                format!("settings {s:?}"),
            ));
        }
        let expected_hash = identity_hash(robot, tool, &header.settings);
        if header.hash != expected_hash {
            return Err(mismatch(
                format!(
                    "identity hash {} (tool transform or format differs)",
                    header.hash
                ),
                format!("identity hash {expected_hash}"),
            ));
        }
        if header.body_hash != format!("{:016x}", fnv1a(body_bytes)) {
            return Err(corrupt(
                "body hash mismatch (truncated or modified file)".into(),
                Some(&header),
            ));
        }
        header
            .settings
            .validate()
            .map_err(|e| corrupt(format!("settings: {e}"), Some(&header)))?;
        let body: TableBody = postcard::from_bytes(body_bytes)
            .map_err(|e| corrupt(format!("body: {e}"), Some(&header)))?;
        let settings = &header.settings;
        let dims = settings.dims();
        let k_count = settings.normals as usize;
        let cells = dims.iter().product::<usize>() * k_count;
        let consistent = body.starts.len() == cells + 1
            && body.starts.first() == Some(&0)
            && body.starts.windows(2).all(|w| w[0] <= w[1])
            && body.starts.last().map(|&l| l as usize) == Some(body.ranges.len())
            && body.ranges.iter().all(|&v| {
                let (_, start, len) = unpack(v);
                start < settings.theta_samples && len <= settings.theta_samples
            });
        if !consistent {
            return Err(corrupt(
                "body does not match the header's layout".into(),
                Some(&header),
            ));
        }
        let normals = fibonacci_normals(k_count);
        let reference_axes = normals.iter().map(|n| reference_axis(*n)).collect();
        let step = std::f64::consts::TAU / f64::from(settings.theta_samples);
        Ok(Self {
            header,
            dims,
            index: NormalIndex::new(normals),
            reference_axes,
            starts: body.starts,
            ranges: body.ranges,
            step,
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

/// Maximal circular runs of set bits among the first `n` bits: `(first sample, length in
/// steps)`; the whole circle is `(0, n)`.
fn circular_runs(bits: &[u64], n: usize) -> Vec<(u32, u32)> {
    let get = |i: usize| bits.get(i / 64).is_some_and(|w| (w >> (i % 64)) & 1 == 1);
    let Some(zero) = (0..n).find(|&i| !get(i)) else {
        return if n > 0 {
            vec![(0, n as u32)]
        } else {
            Vec::new()
        };
    };
    let mut out = Vec::new();
    let mut run_start: Option<usize> = None;
    for t in 1..=n {
        let i = (zero + t) % n;
        if get(i) {
            if run_start.is_none() {
                run_start = Some(zero + t);
            }
        } else if let Some(s) = run_start.take() {
            // Run covers s ..= zero + t - 1 (unwrapped indices).
            out.push(((s % n) as u32, (zero + t - 1 - s) as u32));
        }
    }
    out.sort_unstable();
    out
}

/// A [`Table`] placed in the world by the robot's base pose: queries take world frames.
#[derive(Clone, Copy, Debug)]
pub struct PlacedTable<'a> {
    table: &'a Table,
    pose_base_world: DAffine3,
}

impl PlacedTable<'_> {
    /// Legal θ ranges for the gripper reference point at grasp-plane coordinates `(x, y)` of
    /// the grasp frame world ← grasp (z = normal `n`, x = `u`), in the grasp frame's own θ.
    pub fn query(&self, pose_world_grasp: &DAffine3, x: f64, y: f64) -> Option<ThetaRanges> {
        let p_world = pose_world_grasp.transform_point3(DVec3::new(x, y, 0.0));
        self.query_point(
            p_world,
            pose_world_grasp.matrix3.z_axis,
            pose_world_grasp.matrix3.x_axis,
        )
    }

    /// Legal θ ranges for the gripper reference point `p_world` in the grasp plane with normal
    /// `n_world` and in-plane axis `u_world`; `None` outside the table's region box.
    pub fn query_point(
        &self,
        p_world: DVec3,
        n_world: DVec3,
        u_world: DVec3,
    ) -> Option<ThetaRanges> {
        self.table.query_base_point(
            self.pose_base_world.transform_point3(p_world),
            self.pose_base_world.transform_vector3(n_world),
            self.pose_base_world.transform_vector3(u_world),
        )
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    fn bits_of(set: &[usize], n: usize) -> Vec<u64> {
        let mut b = vec![0u64; n.div_ceil(64)];
        for &i in set {
            b[i / 64] |= 1 << (i % 64);
        }
        b
    }

    #[test]
    fn oversized_settings_are_refused_with_the_figure() {
        let d = TableSettings::default();
        d.validate().unwrap();
        // Masks: (7·9·6 + 240 = 618 points) × 512 normals × 8 branches × 2 words × 8 bytes ≈
        // 40.5 MB; flange frames 512 × 128 × 96 bytes ≈ 6.3 MB; index 0.5 MB.
        let b = d.build_bytes();
        assert!((47_000_000..47_500_000).contains(&b), "{b}");
        // A tiny cell: the cell count (saturating, no overflow) is in the message.
        for cell in [1e-3, 1e-300] {
            let e = TableSettings {
                region_cell: cell,
                ..d.clone()
            }
            .validate()
            .unwrap_err();
            assert!(matches!(
                e,
                KinematicsError::BadSettings {
                    field: "region_cell",
                    ..
                }
            ));
            assert!(e.to_string().contains("cells)"), "{e}");
        }
        // Within the cell and count limits each, over the memory limit together.
        for s in [
            TableSettings {
                normals: 100_000,
                ..d.clone()
            },
            TableSettings {
                region_cell: 0.02,
                theta_samples: 16_384,
                ..d.clone()
            },
        ] {
            let e = s.validate().unwrap_err();
            let KinematicsError::TableTooLarge {
                needed_bytes,
                limit_bytes,
                ..
            } = e
            else {
                panic!("{e}")
            };
            assert_eq!(limit_bytes, MAX_TABLE_BUILD_BYTES);
            assert!(needed_bytes > limit_bytes);
            assert_eq!(needed_bytes, s.build_bytes());
            let msg = e.to_string();
            assert!(
                msg.contains("GB of memory") && msg.contains("limit of 4.3 GB"),
                "{msg}"
            );
        }
    }

    #[test]
    fn circular_runs_find_maximal_runs_and_wrap() {
        let n = 16;
        assert_eq!(circular_runs(&bits_of(&[], n), n), vec![]);
        assert_eq!(
            circular_runs(&bits_of(&(0..16).collect::<Vec<_>>(), n), n),
            vec![(0, 16)]
        );
        assert_eq!(
            circular_runs(&bits_of(&[2, 3, 4, 9], n), n),
            vec![(2, 2), (9, 0)]
        );
        assert_eq!(
            circular_runs(&bits_of(&[14, 15, 0, 1, 7], n), n),
            vec![(7, 0), (14, 3)]
        );
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config::with_cases(256))]
        #[test]
        fn circular_runs_cover_exactly_the_set_bits_maximally(
            n in 8usize..200,
            seed in proptest::prelude::any::<u64>(),
        ) {
            let mut state = seed | 1;
            let set: Vec<usize> = (0..n)
                .filter(|_| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    state % 3 != 0
                })
                .collect();
            let bits = bits_of(&set, n);
            let runs = circular_runs(&bits, n);
            // Reference: membership by brute force.
            let mut covered = vec![0usize; n];
            for &(start, len) in &runs {
                for t in 0..=len as usize {
                    covered[(start as usize + t) % n] += 1;
                }
                if (len as usize) < n {
                    // Maximal: the neighbours outside the run are clear.
                    let before = (start as usize + n - 1) % n;
                    let after = (start as usize + len as usize + 1) % n;
                    proptest::prop_assert!(!set.contains(&before) && !set.contains(&after));
                }
            }
            let full = runs == vec![(0, n as u32)];
            for (i, &c) in covered.iter().enumerate() {
                let expected = usize::from(set.contains(&i));
                proptest::prop_assert!(c == expected || (full && c >= 1), "bit {i}");
            }
        }
    }

    #[test]
    fn pack_round_trips() {
        for (b, s, l) in [(0u8, 0u32, 0u32), (7, 16383, 16384), (3, 100, 5)] {
            assert_eq!(unpack(pack(b, s, l)), (b, s, l));
        }
    }

    #[test]
    fn theta_ranges_contains_wraps() {
        let mut t = ThetaRanges::default();
        t.per_branch[2].push((6.0, 6.5));
        let b = Branch::from_index(2).unwrap();
        assert!(t.contains(b, 6.2));
        assert!(t.contains(b, 0.1));
        assert!(!t.contains(b, 0.3));
        assert!(!t.contains(Branch::from_index(1).unwrap(), 6.2));
    }

    #[test]
    fn union_all_agrees_with_contains_any() {
        let mut t = ThetaRanges::default();
        t.per_branch[0].push((6.0, 6.9));
        t.per_branch[3].push((0.5, 1.0));
        t.per_branch[5].push((0.8, 1.5));
        t.per_branch[7].push((3.0, 3.0));
        let union = t.union_all();
        for i in 0..10_000 {
            let theta = i as f64 * std::f64::consts::TAU / 10_000.0;
            let in_union = union.iter().any(|&(lo, hi)| theta >= lo && theta <= hi);
            assert_eq!(in_union, t.contains_any(theta), "θ = {theta}");
        }
        assert!(union.windows(2).all(|w| w[0].1 < w[1].0));
        let mut full = ThetaRanges::default();
        full.per_branch[1].push((1.0, 1.0 + std::f64::consts::TAU));
        assert_eq!(full.union_all(), vec![(0.0, std::f64::consts::TAU)]);
    }

    #[test]
    fn gripper_rotation_is_a_frame_with_x_along_n() {
        let n = DVec3::new(0.3, -0.4, 0.5).normalize();
        let r = reference_axis(n);
        let m = gripper_rotation(n, r, 0.7);
        assert!((m.x_axis - n).length() < 1e-12);
        assert!((m.determinant() - 1.0).abs() < 1e-12);
        // θ = 0: towards the flange (−z) along r.
        let m0 = gripper_rotation(n, r, 0.0);
        assert!((-m0.z_axis - r).length() < 1e-12);
    }
}
