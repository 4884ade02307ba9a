//! The wrist plane and the arm constraint: wrist circles of the legal joint regions
//! intersected with the wrist plane, turned into forbidden reference points per θ slice.

use glam::{DAffine3, DVec3};
use handey_kinematics::{Branch, Robot};
use handey_scanline::{CspaceSlice, Frame, Polygon, Region, RegionBuilder, Shape};

use crate::arm::{ArmBranch, ArmSolutions};
use crate::error::{ArmspaceError, Result};
use crate::joint_regions::{JointRegions, JointResolution};
use crate::obstacle::Obstacle;

/// Resolution of an [`ArmSpace`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmResolution {
    /// Joint-space cells of the [`JointRegions`].
    pub joints: JointResolution,
    /// Side of the wrist-plane cells before refinement, metres, rounded down to `2^m` (at least
    /// 1) grasp-plane frame cells.
    pub wrist_cell: f64,
    /// Largest change of any of joints 1–3 (radians) across one wrist-plane cell; cells with a
    /// larger change are near a singular configuration and are marked illegal.
    pub max_joint_span: f64,
    /// When the joint-grid boxes covering a wrist cell are not all legal, also test the wrist
    /// cell's own joint box directly ([`JointRegions::box_free`]: tighter, not cached); the
    /// cell is legal if either test passes.
    pub refine: bool,
    /// Levels of boundary refinement: after the wrist cells of `wrist_cell`, illegal cells next
    /// to legal ones are split into four and tested again, this many times (down to single
    /// frame cells at most).
    pub refine_levels: u32,
}

impl Default for ArmResolution {
    /// 2° joint cells, 8 mm wrist cells refined twice at the boundary (2 mm at a 2 mm frame),
    /// 0.35 rad largest joint span per wrist cell, direct box tests on.
    fn default() -> Self {
        Self {
            joints: JointResolution::default(),
            wrist_cell: 0.008,
            max_joint_span: 0.35,
            refine: true,
            refine_levels: 2,
        }
    }
}

/// The wrist centre in the gripper frame for a robot and a tool transform flange ← gripper:
/// `pose_flange_gripper⁻¹ · (0, 0, −c4)` (the wrist centre lies `c4` behind the flange on its
/// z axis). For a centred tool it is `(0, 0, −(flange_offset + c4))`.
pub fn gripper_wrist_offset(robot: &Robot, pose_flange_gripper: &DAffine3) -> DVec3 {
    pose_flange_gripper
        .inverse()
        .transform_point3(DVec3::new(0.0, 0.0, -robot.wrist_to_flange()))
}

/// `n` equal θ slices covering `[0, 2π)`: slice `k` is `[2πk/n, 2π(k+1)/n]`.
pub fn uniform_theta_slices(n: usize) -> Vec<(f64, f64)> {
    let step = std::f64::consts::TAU / n.max(1) as f64;
    (0..n)
        .map(|k| (k as f64 * step, (k + 1) as f64 * step))
        .collect()
}

/// The wrist plane of one grasp frame: per arm branch, the wrist-centre positions reachable
/// without arm collision (the wrist circles of the legal joint regions intersected with the
/// plane), as regions on an extended copy of the grasp-plane frame.
///
/// The wrist plane is the grasp plane shifted by [`n_offset`](Self::n_offset) along `n`; its
/// points are given in grasp-plane coordinates. A frame cell is in
/// [`wrist_ok`](Self::wrist_ok) only when the whole wrist cell containing it (of
/// [`cells_per_wrist_cell`](Self::cells_per_wrist_cell) frame cells, or smaller after
/// refinement) is reachable in that branch with legal joint boxes covering the cell's joint
/// range (see [`ArmSpace::wrist_plane`]).
#[derive(Clone, Debug)]
pub struct WristPlane {
    /// The extended frame: the grasp-plane frame grown by [`margin`](Self::margin) cells on
    /// every side.
    pub frame: Frame,
    /// Cells added on each side of the grasp-plane frame.
    pub margin: u32,
    /// Offset of the wrist plane from the grasp plane along `n`, metres.
    pub n_offset: f64,
    /// In-plane offset from the reference point to the wrist centre at θ = 0, metres
    /// (rotating with θ).
    pub d0: [f64; 2],
    /// Side of the wrist-plane cells before refinement, in frame cells.
    pub cells_per_wrist_cell: u32,
    wrist_ok: [Region; 4],
}

impl WristPlane {
    /// The legal wrist positions of an arm branch (a region on [`frame`](Self::frame)).
    pub fn wrist_ok(&self, arm: ArmBranch) -> &Region {
        // Safe: ArmBranch indices are 0..4.
        &self.wrist_ok[arm.index() & 3]
    }
}

/// The arm constraint of one grasp frame at one phase: per θ slice and arm branch, the
/// **forbidden** reference points (set cells), on the grasp-plane frame, ready to be added to
/// the C-space obstacles like any gripper obstacle.
///
/// Conservative: a reference point in a cell that is *not* set, with any θ in the slice, has its
/// wrist centre in a legal wrist cell, so joints 1–3 of that branch reach it within limits with
/// links 1–4 collision-free. Set cells may still be legal (resolution losses; see the notes).
#[derive(Clone, Debug)]
pub struct ArmConstraint {
    /// The grasp-plane frame.
    pub frame: Frame,
    /// The θ slices `(θ0, θ1)`, radians.
    pub theta_slices: Vec<(f64, f64)>,
    /// The wrist plane the constraint was made from.
    pub wrist: WristPlane,
    slices: Vec<[Region; 4]>,
}

impl ArmConstraint {
    /// Number of θ slices.
    pub fn num_slices(&self) -> usize {
        self.slices.len()
    }

    /// Forbidden reference points of slice `k` for a full IK branch (the wrist flip does not
    /// matter: branches `2a` and `2a + 1` share arm branch `a`). `None` if `k` is out of range.
    pub fn forbidden(&self, k: usize, branch: Branch) -> Option<&Region> {
        self.forbidden_arm(k, ArmBranch::of(branch))
    }

    /// Forbidden reference points of slice `k` for an arm branch.
    pub fn forbidden_arm(&self, k: usize, arm: ArmBranch) -> Option<&Region> {
        self.slices.get(k).and_then(|s| s.get(arm.index()))
    }
}

/// Work counters of one [`ArmSpace::wrist_plane`] (or [`ArmSpace::arm_constraint`]) call.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ArmStats {
    /// Wrist-plane cells evaluated (all refinement levels), summed over branches.
    pub wrist_cells: u64,
    /// Wrist-plane cells found legal, summed over branches.
    pub wrist_cells_legal: u64,
    /// Position-IK solves (lattice nodes).
    pub ik_solves: u64,
}

/// Arm collisions for one phase: the [`JointRegions`] of the phase's obstacles and the
/// mapping of grasp frames' wrist planes into them.
#[derive(Clone)]
pub struct ArmSpace {
    regions: JointRegions,
    pose_base_world: DAffine3,
    resolution: ArmResolution,
    stats: ArmStats,
}

impl std::fmt::Debug for ArmSpace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ArmSpace")
            .field("regions", &self.regions)
            .field("resolution", &self.resolution)
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

impl ArmSpace {
    /// Arm space of `robot` (base at `pose_world_base`) among `obstacles`.
    ///
    /// # Errors
    /// As [`JointRegions::new`], plus [`ArmspaceError::InvalidResolution`] for a wrist cell that
    /// is not finite and positive or a joint span outside `(0, π]`.
    pub fn new(
        robot: &Robot,
        pose_world_base: DAffine3,
        obstacles: &[Obstacle],
        resolution: ArmResolution,
    ) -> Result<Self> {
        if !(resolution.wrist_cell.is_finite() && resolution.wrist_cell > 0.0) {
            return Err(ArmspaceError::InvalidResolution {
                field: "wrist_cell",
                value: resolution.wrist_cell,
            });
        }
        let span = resolution.max_joint_span;
        if !(span.is_finite() && span > 0.0 && span <= std::f64::consts::PI) {
            return Err(ArmspaceError::InvalidResolution {
                field: "max_joint_span",
                value: span,
            });
        }
        let regions = JointRegions::new(robot, &pose_world_base, obstacles, resolution.joints)?;
        Ok(Self {
            regions,
            pose_base_world: pose_world_base.inverse(),
            resolution,
            stats: ArmStats::default(),
        })
    }

    /// The joint regions (filled so far).
    pub fn joint_regions(&self) -> &JointRegions {
        &self.regions
    }

    /// The joint regions, mutably (to fill more cells).
    pub fn joint_regions_mut(&mut self) -> &mut JointRegions {
        &mut self.regions
    }

    /// Counters of the last [`wrist_plane`](Self::wrist_plane) call.
    pub fn stats(&self) -> ArmStats {
        self.stats
    }

    /// The wrist plane of a grasp frame (world ← grasp `pose_world_grasp`) for the reference
    /// points of `frame` (grasp-plane coordinates) and the wrist centre at `p_gripper_wrist` in
    /// the gripper frame (see [`gripper_wrist_offset`]).
    ///
    /// Method: the extended frame is tiled with wrist cells of `k = 2^m` frame cells
    /// ([`ArmResolution::wrist_cell`]). For each wrist cell the closed-form position IK of
    /// joints 1–3 ([`JointRegions::wrist_ik`]) is solved at its 9 half-cell lattice points
    /// (corners, edge midpoints, centre; shared between cells). Per arm branch, the cell is
    /// legal when all 9 points have a solution of that branch, the sampled joint ranges
    /// (unwrapped, padded by 25% of their width plus a curvature allowance of 50 rad/m² ×
    /// (side/2)², which covers second derivatives up to 200 rad/m² between the samples) are
    /// below `max_joint_span`, and
    /// either every joint box of the grid meeting the padded range is legal
    /// ([`JointRegions::range_legal`], lazily filled and cached) or, with
    /// [`ArmResolution::refine`], the padded range itself passes
    /// [`JointRegions::box_free_with_arm_angle`]. Each wrist point lies on the wrist circle of
    /// exactly its (q1, q2), so this intersects the wrist circles of the legal regions with the
    /// plane. Then, [`ArmResolution::refine_levels`] times, every illegal cell with a legal
    /// neighbour (the boundary of `wrist_ok`) is split into four cells tested the same way.
    ///
    /// Conservative (every point of a legal cell is reachable in its branch, within the joint
    /// 1–3 limits, with links 1–4 collision-free) where the IK map over a cell stays within its
    /// padded sampled range: true for smooth maps over small cells, away from singular
    /// configurations, which the span limit rejects. The tests check it against exact IK and
    /// exact collision tests at random points.
    ///
    /// # Errors
    /// [`ArmspaceError::NonFinite`] for a non-finite pose or offset,
    /// [`ArmspaceError::Scanline`] if the extended frame is too large.
    pub fn wrist_plane(
        &mut self,
        pose_world_grasp: &DAffine3,
        frame: &Frame,
        p_gripper_wrist: DVec3,
    ) -> Result<WristPlane> {
        if !pose_world_grasp.is_finite() {
            return Err(ArmspaceError::NonFinite {
                what: "pose_world_grasp",
                value: format!("{pose_world_grasp:?}"),
            });
        }
        if !p_gripper_wrist.is_finite() {
            return Err(ArmspaceError::NonFinite {
                what: "p_gripper_wrist",
                value: format!("{p_gripper_wrist:?}"),
            });
        }
        let h = frame.cell;
        // Gripper x = n, y = (−sin θ, cos θ), z = (−cos θ, −sin θ): the wrist at θ = 0 sits at
        // (−z_w, y_w) in the plane and x_w along n.
        let d0 = [-p_gripper_wrist.z, p_gripper_wrist.y];
        let n_offset = p_gripper_wrist.x;
        let reach = d0[0].hypot(d0[1]);
        let margin_f = ((reach + h) / h).ceil() + 2.0;
        // Wrist cells of k = 2^m frame cells (the largest not above wrist_cell).
        let ratio = (self.resolution.wrist_cell / h).clamp(1.0, 4096.0);
        let k = 1u32 << (ratio.log2().floor() as u32).min(12);
        let ext_w = f64::from(frame.width) + 2.0 * margin_f;
        let ext_h = f64::from(frame.height) + 2.0 * margin_f;
        if !(margin_f.is_finite() && ext_w <= 1e6 && ext_h <= 1e6) {
            return Err(ArmspaceError::Scanline {
                during: "extending the grasp-plane frame by the wrist offset",
                source: handey_scanline::ScanlineError::InvalidFrame {
                    field: "width",
                    value: ext_w.max(ext_h),
                    reason: "the wrist offset is too large for the frame's cell",
                },
            });
        }
        let margin = margin_f as u32;
        let ext = Frame::new(
            [
                frame.origin[0] - f64::from(margin) * h,
                frame.origin[1] - f64::from(margin) * h,
            ],
            h,
            frame.width + 2 * margin,
            frame.height + 2 * margin,
        )
        .map_err(|source| ArmspaceError::Scanline {
            during: "building the extended wrist frame",
            source,
        })?;
        let nodes = (2 * u64::from(ext.width) + 1) * (2 * u64::from(ext.height) + 1);
        if nodes > MAX_LATTICE_NODES {
            return Err(ArmspaceError::WristPlaneTooLarge {
                width: ext.width,
                height: ext.height,
                cell: h,
            });
        }
        let pose_base_grasp = self.pose_base_world * *pose_world_grasp;
        let mut lattice = Lattice {
            pose_base_grasp,
            origin: ext.origin,
            half_cell: 0.5 * h,
            n_offset,
            stride: 2 * ext.width as usize + 1,
            index: vec![u32::MAX; (2 * ext.width as usize + 1) * (2 * ext.height as usize + 1)],
            nodes: Vec::new(),
        };
        let mut eval = CellEval {
            span: self.resolution.max_joint_span,
            sign: self.regions.arm_plane_sign().unwrap_or(1.0),
            refine: self.resolution.refine,
            stats: ArmStats::default(),
        };
        let (w, hgt) = (ext.width as usize, ext.height as usize);
        // Per fine cell of the extended frame: bit a = legal for arm branch a.
        let mut legal = vec![0u8; w * hgt];
        let fill = |legal: &mut Vec<u8>, i0: usize, j0: usize, size: usize, mask: u8| {
            for j in j0..(j0 + size).min(hgt) {
                for i in i0..(i0 + size).min(w) {
                    if let Some(c) = legal.get_mut(j * w + i) {
                        *c |= mask;
                    }
                }
            }
        };
        // Level 0: every wrist cell of k frame cells.
        let k_us = k as usize;
        for j0 in (0..hgt).step_by(k_us) {
            for i0 in (0..w).step_by(k_us) {
                let mask = eval.cell(&mut self.regions, &mut lattice, i0, j0, k_us, 0b1111);
                fill(&mut legal, i0, j0, k_us, mask);
            }
        }
        // Refinement: split the illegal cells next to legal ones (the boundary of wrist_ok)
        // into four, level after level.
        let mut size = k_us;
        for _ in 0..self.resolution.refine_levels {
            if size < 2 {
                break;
            }
            let half = size / 2;
            for j0 in (0..hgt).step_by(size) {
                for i0 in (0..w).step_by(size) {
                    let own = legal.get(j0 * w + i0).copied().unwrap_or(0);
                    let ring = ring_mask(&legal, w, hgt, i0, j0, size);
                    let candidates = ring & !own & 0b1111;
                    if candidates == 0 {
                        continue;
                    }
                    for (di, dj) in [(0, 0), (half, 0), (0, half), (half, half)] {
                        let (ci, cj) = (i0 + di, j0 + dj);
                        if ci >= w || cj >= hgt {
                            continue;
                        }
                        let mask =
                            eval.cell(&mut self.regions, &mut lattice, ci, cj, half, candidates);
                        fill(&mut legal, ci, cj, half, mask);
                    }
                }
            }
            size = half;
        }
        let mut stats = eval.stats;
        stats.ik_solves = lattice.nodes.len() as u64;
        let wrist_ok: [Region; 4] = std::array::from_fn(|a| {
            let bit = 1u8 << a;
            let mut b = RegionBuilder::new(ext.width, ext.height);
            for j in 0..hgt {
                let mut start: Option<usize> = None;
                for i in 0..=w {
                    let on = i < w && legal.get(j * w + i).is_some_and(|c| c & bit != 0);
                    match (on, start) {
                        (true, None) => start = Some(i),
                        (false, Some(s0)) => {
                            b.push(j as i64, s0 as i64, i as i64);
                            start = None;
                        }
                        _ => {}
                    }
                }
            }
            b.build()
        });
        self.stats = stats;
        Ok(WristPlane {
            frame: ext,
            margin,
            n_offset,
            d0,
            cells_per_wrist_cell: k,
            wrist_ok,
        })
    }

    /// The arm constraint of a grasp frame for every θ slice (see [`ArmConstraint`]).
    ///
    /// Per slice `[θ0, θ1]`, the wrist of a reference point `p` sweeps the arc
    /// `p + R(θ)·d0`. A reference cell is forbidden when the arc of a disk of radius `h/√2`
    /// (the reference cell's circumcircle) around the wrist, swept over the slice
    /// ([`Shape::swept`], conservative), meets a cell outside `wrist_ok`: the C-space
    /// obstacle of that shape among the complement of `wrist_ok` on the extended frame, read
    /// on the grasp-plane frame. The extended frame is larger than the swept shape's reach, so
    /// no shape cell of a grasp-plane reference cell falls outside it (outside would count as
    /// free in [`CspaceSlice`]).
    ///
    /// # Errors
    /// As [`wrist_plane`](Self::wrist_plane), plus [`ArmspaceError::InvalidThetaSlice`].
    pub fn arm_constraint(
        &mut self,
        pose_world_grasp: &DAffine3,
        frame: &Frame,
        p_gripper_wrist: DVec3,
        theta_slices: &[(f64, f64)],
    ) -> Result<ArmConstraint> {
        for (index, &(theta0, theta1)) in theta_slices.iter().enumerate() {
            if !(theta0.is_finite() && theta1.is_finite() && theta0 <= theta1) {
                return Err(ArmspaceError::InvalidThetaSlice {
                    index,
                    theta0,
                    theta1,
                });
            }
        }
        let wrist = self.wrist_plane(pose_world_grasp, frame, p_gripper_wrist)?;
        let h = frame.cell;
        let bad: [Region; 4] = std::array::from_fn(|a| {
            wrist.wrist_ok.get(a).map_or_else(
                || Region::full(wrist.frame.width, wrist.frame.height),
                Region::complement,
            )
        });
        // An octagon circumscribing the disk of radius h/√2 around the wrist point.
        let apothem = h * std::f64::consts::FRAC_1_SQRT_2 * (1.0 + 1e-9);
        let r = apothem / (std::f64::consts::PI / 8.0).cos();
        let octagon = Polygon::from_ring(
            (0..8)
                .map(|i| {
                    let a = (f64::from(i) + 0.5) * std::f64::consts::FRAC_PI_4;
                    [wrist.d0[0] + r * a.cos(), wrist.d0[1] + r * a.sin()]
                })
                .collect(),
        );
        let m = wrist.margin as i32;
        let mut slices = Vec::with_capacity(theta_slices.len());
        for &(theta0, theta1) in theta_slices {
            let swept = Shape::swept(&octagon, theta0, theta1, h).map_err(|source| {
                ArmspaceError::Scanline {
                    during: "sweeping the wrist disk over a θ slice",
                    source,
                }
            })?;
            // Shift the offsets by the margin: slice cell p reads the extended grid at p + q + m.
            let shifted: Vec<(i32, i32)> = swept.cells().map(|(dx, dy)| (dx + m, dy + m)).collect();
            let shape = Shape::from_offsets(&shifted);
            // The margin covers the swept disk by construction; should a shape cell still fall
            // outside the extended grid (it would count as free), forbid the whole slice.
            let inside = swept
                .bbox()
                .is_none_or(|((x0, y0), (x1, y1))| x0.min(y0) >= -m && x1.max(y1) <= m);
            let forbidden: [Region; 4] = std::array::from_fn(|a| {
                if !inside {
                    return Region::full(frame.width, frame.height);
                }
                let mut slice = CspaceSlice::new(frame.width, frame.height);
                if let Some(obstacles) = bad.get(a) {
                    slice.add_obstacle(obstacles, &shape);
                }
                slice.finish()
            });
            slices.push(forbidden);
        }
        Ok(ArmConstraint {
            frame: *frame,
            theta_slices: theta_slices.to_vec(),
            wrist,
            slices,
        })
    }
}

/// The lattice of wrist-plane points at half-frame-cell spacing, with their position IK solved
/// on first use: node `(a, b)` is the wrist-plane point `origin + (a, b)·h/2`.
struct Lattice {
    pose_base_grasp: DAffine3,
    origin: [f64; 2],
    half_cell: f64,
    n_offset: f64,
    /// Lattice width in nodes (`2·width + 1` of the extended frame).
    stride: usize,
    /// Per node: index into `nodes`, or `u32::MAX` when not solved yet.
    index: Vec<u32>,
    nodes: Vec<ArmSolutions>,
}

impl Lattice {
    /// Index into `nodes` of node `(a, b)`, solving its IK on first use (`None` only for a
    /// node outside the lattice, which callers never ask for).
    fn node(&mut self, regions: &JointRegions, a: usize, b: usize) -> Option<usize> {
        let slot = (a < self.stride).then(|| b * self.stride + a)?;
        let entry = *self.index.get(slot)?;
        if entry != u32::MAX {
            return Some(entry as usize);
        }
        let x = self.origin[0] + a as f64 * self.half_cell;
        let y = self.origin[1] + b as f64 * self.half_cell;
        let p_base = self
            .pose_base_grasp
            .transform_point3(DVec3::new(x, y, self.n_offset));
        let i = self.nodes.len();
        self.nodes.push(regions.arm_position_ik(p_base));
        if let Some(e) = self.index.get_mut(slot) {
            *e = i as u32;
        }
        Some(i)
    }
}

/// Largest half-cell lattice of a wrist plane (its index is 4 bytes a node): 2^26.
const MAX_LATTICE_NODES: u64 = 1 << 26;

/// Curvature allowance of the sampled joint ranges of a wrist cell, rad/m² (see
/// [`CellEval::cell`]).
const CURVATURE: f64 = 50.0;

/// The legality test of one wrist cell.
struct CellEval {
    span: f64,
    sign: f64,
    refine: bool,
    stats: ArmStats,
}

impl CellEval {
    /// Bit mask of the arm branches (among `mask`) for which the wrist cell of `size` frame
    /// cells at fine cell `(i0, j0)` is legal (see [`ArmSpace::wrist_plane`]).
    fn cell(
        &mut self,
        regions: &mut JointRegions,
        lattice: &mut Lattice,
        i0: usize,
        j0: usize,
        size: usize,
        mask: u8,
    ) -> u8 {
        let mut nine = [None; 9];
        for db in 0..3 {
            for da in 0..3 {
                if let Some(slot) = nine.get_mut(db * 3 + da) {
                    *slot = lattice.node(regions, 2 * i0 + da * size, 2 * j0 + db * size);
                }
            }
        }
        let nodes = &lattice.nodes;
        let solution = |t: usize, f: usize| -> Option<([f64; 3], ArmBranch)> {
            let i = (*nine.get(t)?)?;
            *nodes.get(i)?.get(f)?
        };
        let mut out = 0u8;
        for f in 0..4 {
            let Some((qc, branch)) = solution(4, f) else {
                continue;
            };
            let bit = 1u8 << branch.index();
            if mask & bit == 0 || out & bit != 0 {
                continue;
            }
            self.stats.wrist_cells += 1;
            let mut lo = [0.0f64; 4];
            let mut hi = [0.0f64; 4];
            let mut ok = true;
            for t in 0..9 {
                match solution(t, f) {
                    Some((q, b)) if b == branch => {
                        let mut d = [0.0; 4];
                        for i in 0..3 {
                            d[i] = wrap_pi(q[i] - qc[i]);
                        }
                        // The arm-plane angle q2 + σ·q3 (relative to the centre).
                        d[3] = d[1] + self.sign * d[2];
                        for i in 0..4 {
                            lo[i] = lo[i].min(d[i]);
                            hi[i] = hi[i].max(d[i]);
                        }
                    }
                    _ => {
                        ok = false;
                        break;
                    }
                }
            }
            if !ok || (0..3).any(|i| hi[i] - lo[i] > self.span) {
                continue;
            }
            let mut qlo = [0.0; 3];
            let mut qhi = [0.0; 3];
            // Curvature allowance: an interior extremum lies within s·√2/4 of a lattice point,
            // so it exceeds the samples by at most |f''|·s²/16; this pad covers |f''| up to
            // 4·CURVATURE rad/m² (position IK away from singularities stays far below).
            let side = size as f64 * 2.0 * lattice.half_cell;
            let bend = CURVATURE * 0.25 * side * side + 1e-6;
            for i in 0..3 {
                let pad = 0.25 * (hi[i] - lo[i]) + bend;
                qlo[i] = qc[i] + lo[i] - pad;
                qhi[i] = qc[i] + hi[i] + pad;
            }
            let pad = 0.25 * (hi[3] - lo[3]) + 2.0 * bend;
            let s_c = qc[1] + self.sign * qc[2];
            let (s_lo, s_hi) = (s_c + lo[3] - pad, s_c + hi[3] + pad);
            let legal = regions.range_legal(qlo, qhi)
                || (self.refine && regions.box_free_with_arm_angle(qlo, qhi, s_lo, s_hi));
            if legal {
                self.stats.wrist_cells_legal += 1;
                out |= bit;
            }
        }
        out
    }
}

/// Union of the branch bits of the fine cells just outside the `size`-square at `(i0, j0)`.
fn ring_mask(legal: &[u8], w: usize, h: usize, i0: usize, j0: usize, size: usize) -> u8 {
    let mut m = 0u8;
    let get = |i: isize, j: isize| -> u8 {
        if i < 0 || j < 0 || i as usize >= w || j as usize >= h {
            0
        } else {
            legal.get(j as usize * w + i as usize).copied().unwrap_or(0)
        }
    };
    let (i0, j0, s) = (i0 as isize, j0 as isize, size as isize);
    for t in -1..=s {
        m |= get(i0 + t, j0 - 1) | get(i0 + t, j0 + s) | get(i0 - 1, j0 + t) | get(i0 + s, j0 + t);
    }
    m
}

/// Wraps an angle to (−π, π].
fn wrap_pi(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let mut w = a.rem_euclid(TAU);
    if w > PI {
        w -= TAU;
    }
    w
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    /// The margin-shifted C-space slice read on the small grid equals the dense definition:
    /// reference cell `p` is forbidden iff some shape cell `q` has a bad wrist cell at
    /// `p + q + m` of the extended grid.
    #[test]
    fn shifted_slice_matches_dense_reference() {
        let (w, h, m) = (23u32, 17u32, 9i32);
        let (ew, eh) = (w + 2 * m as u32, h + 2 * m as u32);
        let mut b = RegionBuilder::new(ew, eh);
        let mut state = 7u64;
        for j in 0..eh {
            for i in 0..ew {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1);
                if (state >> 60) < 3 {
                    b.push_cell(i64::from(i), i64::from(j));
                }
            }
        }
        let bad = b.build();
        let octagon = Polygon::rect([0.05, -0.004], [0.058, 0.004]);
        let swept = Shape::swept(&octagon, 0.3, 0.9, 0.01).unwrap();
        let shifted: Vec<(i32, i32)> = swept.cells().map(|(x, y)| (x + m, y + m)).collect();
        let mut slice = CspaceSlice::new(w, h);
        slice.add_obstacle(&bad, &Shape::from_offsets(&shifted));
        let got = slice.finish();
        for j in 0..h as i64 {
            for i in 0..w as i64 {
                let want = swept
                    .cells()
                    .any(|(dx, dy)| bad.contains(i + i64::from(dx + m), j + i64::from(dy + m)));
                assert_eq!(got.contains(i, j), want, "cell ({i}, {j})");
            }
        }
        assert!(got.area() > 0 && got.area() < u64::from(w * h));
    }

    #[test]
    fn uniform_slices_cover_the_turn() {
        let s = uniform_theta_slices(16);
        assert_eq!(s.len(), 16);
        assert_eq!(s[0].0, 0.0);
        assert!((s[15].1 - std::f64::consts::TAU).abs() < 1e-12);
        assert!(s.windows(2).all(|p| p[0].1 == p[1].0));
    }
}
