//! [`JointRegions`]: the legal joint-3 intervals over a lazily filled (joint 1, joint 2) grid.

use glam::DAffine3;
use handey_kinematics::{ArmBranch, Robot};
use handey_scanline::{Region, RegionBuilder};
use handey_world::affine_to_parry;

use crate::arm::{ArmModel, BoxHalf};
use crate::error::{ArmspaceError, Result};
use crate::obstacle::ObstacleSet;
use handey_world::World;

/// Joint-space cell sizes of a [`JointRegions`], radians.
///
/// Each joint range is cut into `ceil(range / size)` equal cells (so the size used is at most the
/// one asked for, see [`JointRegions::cell_size`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointResolution {
    /// Cell size of the (joint 1, joint 2) grid.
    pub q12: f64,
    /// Cell size of the joint-3 sampling.
    pub q3: f64,
}

impl Default for JointResolution {
    /// 2° for joints 1 and 2, 2° for joint 3.
    fn default() -> Self {
        let two_degrees = 2f64.to_radians();
        Self {
            q12: two_degrees,
            q3: two_degrees,
        }
    }
}

/// Largest (joint 1, joint 2) grid of a [`JointRegions`], cells: 2²² (about 2000 × 2000, e.g.
/// 0.2° cells over ±200°). Each cell costs about 40 bytes before it is filled.
pub const MAX_JOINT_GRID_CELLS: usize = 1 << 22;
/// Largest number of joint-3 cells of a [`JointRegions`].
pub const MAX_JOINT3_CELLS: usize = 1 << 16;

/// Work counters of a [`JointRegions`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct JointStats {
    /// (joint 1, joint 2) cells touched (links 1–2 tested).
    pub cells_touched: u64,
    /// Joint boxes (cell × joint-3 cell) tested.
    pub boxes_tested: u64,
    /// Narrow-phase parry queries run (after the bounding-box broad phase).
    pub narrow_tests: u64,
    /// Off-grid boxes tested by [`JointRegions::box_free`].
    pub direct_tests: u64,
    /// Blocks of joint boxes tested at once by [`JointRegions::fill_all`].
    pub block_tests: u64,
}

/// An equal-cell grid over one joint's limits.
#[derive(Clone, Copy, Debug)]
struct Axis {
    lo: f64,
    hi: f64,
    step: f64,
    n: usize,
}

impl Axis {
    fn new(lo: f64, hi: f64, size: f64) -> Self {
        let span = (hi - lo).max(0.0);
        // Saturating (an infinite span gives usize::MAX); callers check `n` against the limits.
        let n = ((span / size).ceil() as usize).max(1);
        Self {
            lo,
            hi,
            step: if span > 0.0 { span / n as f64 } else { size },
            n,
        }
    }

    /// The cell holding `q`, `None` outside the limits (the upper limit is in the last cell).
    fn index(&self, q: f64) -> Option<usize> {
        if !(q >= self.lo && q <= self.hi) {
            return None;
        }
        Some((((q - self.lo) / self.step).floor() as usize).min(self.n - 1))
    }

    fn centre(&self, i: usize) -> f64 {
        self.lo + (i as f64 + 0.5) * self.step
    }

    fn start(&self, i: usize) -> f64 {
        self.lo + i as f64 * self.step
    }
}

/// The legal configurations of joints 1–3 for one phase's obstacles (the paper's "valid
/// regions of the first three joints"): a grid over (joint 1, joint 2) within the joint limits,
/// each cell filled on demand with the legal joint-3 intervals.
///
/// **Cells and what "legal" means.** Each joint range is cut into equal cells
/// ([`JointResolution`]). A *joint box* is one (joint 1, joint 2) cell times one joint-3 cell.
/// A box is legal when links 1–4 (every shape moved by joints 1–3: links 1–3 and the forearm
/// link 4, whose shapes not symmetric about the joint-4 axis are replaced by the cylinder about
/// that axis holding them at every joint-4 angle) at the box centre keep a clearance of `δ` from
/// every obstacle, where `δ` bounds how far any point of the shape moves within the box
/// (`Σ_j (box half-width_j) · (distance of the shape from joint j's axis)`). So a legal
/// box is **conservative**: every configuration inside it is collision-free and within the
/// joint limits. Illegal boxes may contain free configurations (the miss is about `δ` of
/// clearance, a few centimetres at 2° cells).
///
/// Fill on demand: [`legal_q3`](Self::legal_q3) fills a whole cell; the wrist-plane mapping
/// tests only the boxes it needs. Links 1–2 are tested once per cell.
///
/// ```
/// use handey_armspace::{JointRegions, JointResolution};
/// use handey_world::{Placement, Solid, World};
/// use handey_kinematics::Robot;
/// use glam::{DAffine3, DVec3};
/// use parry3d_f64::shape::SharedShape;
/// let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/robots/puma560.urdf");
/// let robot = Robot::from_urdf_file(urdf)?;
/// // A wall 0.6 m in front of the robot.
/// let wall = Solid::from_shape("wall", SharedShape::cuboid(0.05, 1.0, 1.0),
///                          DAffine3::from_translation(DVec3::new(0.65, 0.0, 0.5)))?;
/// let world = World::from_solids(Placement::Pickup, vec![wall]);
/// let mut regions = JointRegions::new(&robot, &DAffine3::IDENTITY, &world, JointResolution::default())?;
/// // Arm straight up: free for every joint 3 near zero.
/// assert!(regions.is_legal(0.0, std::f64::consts::FRAC_PI_2, 0.0));
/// // Arm stretched out along +x at shoulder height: the forearm hits the wall.
/// assert!(!regions.is_legal(0.0, 0.0, -std::f64::consts::FRAC_PI_2));
/// assert_eq!(regions.filled_cells(), 0); // single boxes were tested, no whole cell
/// let intervals = regions.legal_q3(0.0, 0.0).to_vec();
/// assert!(!intervals.is_empty() && regions.filled_cells() == 1);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone)]
pub struct JointRegions {
    arm: ArmModel,
    obstacles: ObstacleSet,
    axes: [Axis; 3],
    cells: Vec<Option<Cell>>,
    link1_free: Vec<Option<bool>>,
    filled: usize,
    stats: JointStats,
    empty: Vec<(f64, f64)>,
}

#[derive(Clone, Debug)]
struct Cell {
    /// Links 1–2 are clear over the whole cell.
    base_free: bool,
    /// Per joint-3 cell: tested yet?
    evaluated: Vec<u64>,
    /// Per joint-3 cell: legal (valid only where evaluated).
    legal: Vec<u64>,
    /// Set once every joint-3 cell is evaluated.
    intervals: Option<Vec<(f64, f64)>>,
}

fn bit(words: &[u64], s: usize) -> bool {
    words.get(s / 64).is_some_and(|w| w >> (s % 64) & 1 == 1)
}

fn set_bit(words: &mut [u64], s: usize) {
    if let Some(w) = words.get_mut(s / 64) {
        *w |= 1 << (s % 64);
    }
}

impl std::fmt::Debug for JointRegions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("JointRegions")
            .field("cell_counts", &self.cell_counts())
            .field("cell_size", &self.cell_size())
            .field("filled_cells", &self.filled)
            .field("stats", &self.stats())
            .finish_non_exhaustive()
    }
}

/// A box of grid cells `[lo, hi)` cut in two across its longest side (in joint angle: cells
/// × `step`; ties to the lower joint): the lower half, then the upper half. A side of one cell
/// is never cut; a box of one cell comes back as itself and an empty box.
pub fn halve_box(lo: [usize; 3], hi: [usize; 3], step: [f64; 3]) -> [([usize; 3], [usize; 3]); 2] {
    let count: [usize; 3] = std::array::from_fn(|k| hi[k].saturating_sub(lo[k]));
    let widths: [f64; 3] = std::array::from_fn(|k| count[k] as f64 * step[k]);
    let k = (0..3)
        .filter(|&k| count[k] > 1)
        .max_by(|&a, &b| widths[a].total_cmp(&widths[b]).then(b.cmp(&a)))
        .unwrap_or(0);
    let mid = lo[k] + count[k] / 2;
    let (mut hi_a, mut lo_b) = (hi, lo);
    hi_a[k] = mid;
    lo_b[k] = mid;
    [(lo, hi_a), (lo_b, hi)]
}

impl JointRegions {
    /// Joint regions of `robot` (base at `pose_world_base`) among `obstacles`.
    ///
    /// # Errors
    /// [`ArmspaceError::InvalidResolution`] for sizes outside `[1e-4, 0.5]` rad,
    /// [`ArmspaceError::NonFinite`] for a non-finite base or obstacle pose,
    /// [`ArmspaceError::JointGridTooLarge`] when the joint limits over the resolution make more
    /// than [`MAX_JOINT_GRID_CELLS`] (joints 1, 2) or [`MAX_JOINT3_CELLS`] (joint 3) cells.
    pub fn new(
        robot: &Robot,
        pose_world_base: &DAffine3,
        world: &World,
        resolution: JointResolution,
    ) -> Result<Self> {
        for (field, value) in [("q12", resolution.q12), ("q3", resolution.q3)] {
            if !(value.is_finite() && (1e-4..=0.5).contains(&value)) {
                return Err(ArmspaceError::InvalidResolution { field, value });
            }
        }
        if !pose_world_base.is_finite() {
            return Err(ArmspaceError::NonFinite {
                what: "pose_world_base",
                value: format!("{pose_world_base:?}"),
            });
        }
        let arm = ArmModel::new(robot)?;
        let obstacles = ObstacleSet::new(pose_world_base, world.solids())?;
        let axes = [
            Axis::new(arm.lower[0], arm.upper[0], resolution.q12),
            Axis::new(arm.lower[1], arm.upper[1], resolution.q12),
            Axis::new(arm.lower[2], arm.upper[2], resolution.q3),
        ];
        let grid = axes[0]
            .n
            .checked_mul(axes[1].n)
            .filter(|&c| c <= MAX_JOINT_GRID_CELLS && axes[2].n <= MAX_JOINT3_CELLS);
        let Some(grid) = grid else {
            return Err(ArmspaceError::JointGridTooLarge {
                counts: axes.map(|a| a.n),
                spans: axes.map(|a| a.hi - a.lo),
                q12: resolution.q12,
                q3: resolution.q3,
            });
        };
        Ok(Self {
            cells: vec![None; grid],
            link1_free: vec![None; axes[0].n],
            arm,
            obstacles,
            axes,
            filled: 0,
            stats: JointStats::default(),
            empty: Vec::new(),
        })
    }

    /// Cell counts along joints 1, 2, 3.
    pub fn cell_counts(&self) -> [usize; 3] {
        self.axes.map(|a| a.n)
    }

    /// Cell sizes along joints 1, 2, 3, radians.
    pub fn cell_size(&self) -> [f64; 3] {
        self.axes.map(|a| a.step)
    }

    /// Lower limits of joints 1–3 (the grid's origin), radians.
    pub fn lower(&self) -> [f64; 3] {
        self.axes.map(|a| a.lo)
    }

    /// Upper limits of joints 1–3, radians.
    pub fn upper(&self) -> [f64; 3] {
        self.axes.map(|a| a.hi)
    }

    /// The (joint 1, joint 2) cell holding `(q1, q2)`, `None` outside the limits.
    pub fn cell_of(&self, q1: f64, q2: f64) -> Option<(usize, usize)> {
        Some((self.axes[0].index(q1)?, self.axes[1].index(q2)?))
    }

    /// Centre `(q1, q2)` of cell `(i1, i2)`.
    pub fn cell_centre(&self, i1: usize, i2: usize) -> (f64, f64) {
        (self.axes[0].centre(i1), self.axes[1].centre(i2))
    }

    /// Number of (joint 1, joint 2) cells whose joint-3 intervals are complete.
    pub fn filled_cells(&self) -> usize {
        self.filled
    }

    /// Work counters so far.
    pub fn stats(&self) -> JointStats {
        JointStats {
            narrow_tests: self.obstacles.narrow_tests,
            ..self.stats
        }
    }

    /// The legal joint-3 intervals `[start, end]` (radians, increasing, disjoint; maximal runs
    /// of legal joint-3 cells) for joints 1, 2 in the cell of `(q1, q2)`; fills the cell on
    /// first use. Empty outside the joint limits. Every `(q1', q2', q3)` with `(q1', q2')` in
    /// the cell and `q3` in an interval is collision-free (see the type's docs).
    pub fn legal_q3(&mut self, q1: f64, q2: f64) -> &[(f64, f64)] {
        match self.cell_of(q1, q2) {
            Some((i1, i2)) => self.cell_intervals(i1, i2),
            None => &self.empty,
        }
    }

    /// Like [`legal_q3`](Self::legal_q3) for cell `(i1, i2)`; empty for indices outside the grid.
    pub fn cell_intervals(&mut self, i1: usize, i2: usize) -> &[(f64, f64)] {
        if i1 >= self.axes[0].n || i2 >= self.axes[1].n {
            return &self.empty;
        }
        let n3 = self.axes[2].n;
        let complete = self.cell(i1, i2).is_none_or(|c| c.intervals.is_some());
        if !complete {
            for s in 0..n3 {
                self.box_legal(i1, i2, s);
            }
            let axis3 = self.axes[2];
            let Some(cell) = self.cell(i1, i2) else {
                return &self.empty;
            };
            let mut out = Vec::new();
            let mut start: Option<usize> = None;
            for s in 0..=n3 {
                let legal = s < n3 && cell.base_free && bit(&cell.legal, s);
                match (legal, start) {
                    (true, None) => start = Some(s),
                    (false, Some(a)) => {
                        out.push((
                            axis3.start(a),
                            if s == n3 { axis3.hi } else { axis3.start(s) },
                        ));
                        start = None;
                    }
                    _ => {}
                }
            }
            cell.intervals = Some(out);
            self.filled += 1;
        }
        let index = i1 + self.axes[0].n * i2;
        match self.cells.get(index) {
            Some(Some(Cell {
                intervals: Some(v), ..
            })) => v,
            _ => &self.empty,
        }
    }

    /// Fills every cell (as [`cell_intervals`](Self::cell_intervals) of each would), proving
    /// blocks of joint boxes legal at once: a block (a range of cells along each joint) whose
    /// cells all have links 1–2 clear, and whose links 3–4 at the block's centre clear the
    /// obstacles by the margin of the block's half-widths, holds only collision-free
    /// configurations (the same motion bound as a single box, `ArmModel::shape_margin`), so every box
    /// in it is legal; other blocks are halved along their longest side, down to single boxes
    /// tested as usual. Every box marked legal is therefore collision-free, as with the lazy
    /// fill; a box may come out legal here that its own test would have refused (its block's
    /// proof is the tighter one), never the reverse. Work: about the boxes near obstacles,
    /// instead of every box (for figures of the whole map).
    pub fn fill_all(&mut self) {
        let n = self.axes.map(|a| a.n);
        for i2 in 0..n[1] {
            for i1 in 0..n[0] {
                let _ = self.cell(i1, i2);
            }
        }
        let mut stack = vec![([0usize; 3], n)];
        while let Some((lo, hi)) = stack.pop() {
            let count: [usize; 3] = std::array::from_fn(|k| hi[k] - lo[k]);
            if count.contains(&0) {
                continue;
            }
            if count == [1, 1, 1] {
                self.box_legal(lo[0], lo[1], lo[2]);
                continue;
            }
            if self.block_legal(lo, hi) {
                for i2 in lo[1]..hi[1] {
                    for i1 in lo[0]..hi[0] {
                        if let Some(cell) = self.cell(i1, i2) {
                            for s in lo[2]..hi[2] {
                                set_bit(&mut cell.evaluated, s);
                                set_bit(&mut cell.legal, s);
                            }
                        }
                    }
                }
                continue;
            }
            let [a, b] = halve_box(lo, hi, self.axes.map(|a| a.step));
            stack.push(b);
            stack.push(a);
        }
        for i2 in 0..n[1] {
            for i1 in 0..n[0] {
                let _ = self.cell_intervals(i1, i2);
            }
        }
    }

    /// Whether every configuration of the block of cells `lo..hi` (half-open, per joint) is
    /// collision-free: links 1–2 clear over each of its (joint 1, joint 2) cells, links 3–4 at
    /// the block's centre clear by the margin of its half-widths.
    fn block_legal(&mut self, lo: [usize; 3], hi: [usize; 3]) -> bool {
        for i2 in lo[1]..hi[1] {
            for i1 in lo[0]..hi[0] {
                if !self.cell(i1, i2).is_some_and(|c| c.base_free) {
                    return false;
                }
            }
        }
        let a = self.axes;
        let centre: [f64; 3] =
            std::array::from_fn(|k| 0.5 * (a[k].start(lo[k]) + a[k].start(hi[k])));
        let half: [f64; 3] = std::array::from_fn(|k| 0.5 * (hi[k] - lo[k]) as f64 * a[k].step);
        self.stats.block_tests += 1;
        let poses = self.arm.link_poses(centre);
        self.links_clear(&poses, 3..=4, Some(BoxHalf::Axis(half)))
    }

    /// Whether `(q1, q2, q3)` lies in a legal joint box (conservative: `true` ⇒ collision-free
    /// and within limits). Tests only that box (and links 1–2 of its cell) on first use.
    pub fn is_legal(&mut self, q1: f64, q2: f64, q3: f64) -> bool {
        match (self.cell_of(q1, q2), self.axes[2].index(q3)) {
            (Some((i1, i2)), Some(s)) => self.box_legal(i1, i2, s),
            _ => false,
        }
    }

    /// Whether every joint box meeting the joint-space box `[lo, hi]` is legal (`false` when it
    /// leaves the joint limits).
    pub fn range_legal(&mut self, lo: [f64; 3], hi: [f64; 3]) -> bool {
        let mut range = [(0usize, 0usize); 3];
        for k in 0..3 {
            match (self.axes[k].index(lo[k]), self.axes[k].index(hi[k])) {
                (Some(a), Some(b)) if a <= b => range[k] = (a, b),
                _ => return false,
            }
        }
        for i2 in range[1].0..=range[1].1 {
            for i1 in range[0].0..=range[0].1 {
                for s in range[2].0..=range[2].1 {
                    if !self.box_legal(i1, i2, s) {
                        return false;
                    }
                }
            }
        }
        true
    }

    /// Direct conservative test of one arbitrary joint-space box `[lo, hi]` (not on the grid,
    /// not cached): links 3–4 at its centre clear the obstacles by the margin of its
    /// half-widths, and links 1–2 are clear over every (joint 1, joint 2) grid cell the box
    /// meets (cached). `false` when the box leaves the joint limits.
    pub fn box_free(&mut self, lo: [f64; 3], hi: [f64; 3]) -> bool {
        self.box_free_impl(lo, hi, None, None)
    }

    /// Like [`box_free`](Self::box_free) with, in addition, the range `[s_lo, s_hi]` of the
    /// arm-plane angle `s = q2 + σ·q3` over the set tested (σ = ±1 by the directions of the
    /// parallel joint-2 and joint-3 axes, see [`arm_plane_sign`](Self::arm_plane_sign)): a
    /// tighter margin for links 3–4 when joints 2 and 3 move in opposite senses. The set tested
    /// is every configuration with joints in `[lo, hi]` and `s` in `[s_lo, s_hi]`. Falls back to
    /// [`box_free`](Self::box_free) when the axes are not parallel.
    pub fn box_free_with_arm_angle(
        &mut self,
        lo: [f64; 3],
        hi: [f64; 3],
        s_lo: f64,
        s_hi: f64,
    ) -> bool {
        self.box_free_impl(lo, hi, Some((s_lo, s_hi)), None)
    }

    /// Like [`box_free_with_arm_angle`](Self::box_free_with_arm_angle) for the configurations
    /// of the set whose wrist centre lies within `wrist_radius` of `p_base_wrist` (base
    /// frame): links 3–4 keep the smaller of the box's margin and the wrist-anchored one
    /// (`ArmModel::wrist_margin`), tighter for the wrist's own links. The arm constraint's
    /// wrist cells need exactly these configurations.
    pub fn box_free_near_wrist(
        &mut self,
        lo: [f64; 3],
        hi: [f64; 3],
        s_lo: f64,
        s_hi: f64,
        p_base_wrist: glam::DVec3,
        wrist_radius: f64,
    ) -> bool {
        self.box_free_impl(
            lo,
            hi,
            Some((s_lo, s_hi)),
            Some((p_base_wrist, wrist_radius)),
        )
    }

    /// `Some(σ)` when joints 2 and 3 have parallel axes (σ = +1 for the same direction, −1 for
    /// opposite): links 3–4 then turn in the arm plane by `q2 + σ·q3`.
    pub fn arm_plane_sign(&self) -> Option<f64> {
        self.arm.sum_sign
    }

    fn box_free_impl(
        &mut self,
        lo: [f64; 3],
        hi: [f64; 3],
        sum: Option<(f64, f64)>,
        wrist: Option<(glam::DVec3, f64)>,
    ) -> bool {
        if (0..3).any(|k| {
            lo[k].partial_cmp(&hi[k]).is_none_or(|o| o.is_gt())
                || self.axes[k].index(lo[k]).is_none()
                || self.axes[k].index(hi[k]).is_none()
        }) {
            return false;
        }
        let mut centre: [f64; 3] = std::array::from_fn(|k| 0.5 * (lo[k] + hi[k]));
        let half: [f64; 3] = std::array::from_fn(|k| 0.5 * (hi[k] - lo[k]));
        self.stats.direct_tests += 1;
        let margin = match (sum, self.arm.sum_sign) {
            (Some((s_lo, s_hi)), Some(sign)) if s_lo <= s_hi => {
                // Centre configuration: joint 2 at its middle, s at its middle.
                centre[2] = sign * (0.5 * (s_lo + s_hi) - centre[1]);
                BoxHalf::Planar {
                    h1: half[0],
                    h2: half[1],
                    hs: 0.5 * (s_hi - s_lo),
                }
            }
            _ => BoxHalf::Axis(half),
        };
        // Links 1–2 from the grid (cached, conservative over each (q1, q2) cell), then links
        // 3–4 against this box's own margin.
        let (Some(a1), Some(b1), Some(a2), Some(b2)) = (
            self.axes[0].index(lo[0]),
            self.axes[0].index(hi[0]),
            self.axes[1].index(lo[1]),
            self.axes[1].index(hi[1]),
        ) else {
            return false;
        };
        for i2 in a2..=b2 {
            for i1 in a1..=b1 {
                if !self.cell(i1, i2).is_some_and(|c| c.base_free) {
                    return false;
                }
            }
        }
        let poses = self.arm.link_poses(centre);
        // The wrist-anchored bound: the wrist centre of every configuration asked for lies
        // within its radius of the given point, hence within that plus this distance of the
        // centre configuration's.
        let wrist_shift = match (wrist, margin) {
            (Some((p, r)), BoxHalf::Planar { .. }) if r.is_finite() && p.is_finite() => {
                Some(r + (self.arm.wrist_centre(centre) - p).length())
            }
            _ => None,
        };
        self.links_clear_near_wrist(&poses, margin, wrist_shift)
    }

    /// [`links_clear`](Self::links_clear) of links 3–4 for a box, each shape with the smaller
    /// of its box margin and, given the wrist shift, its wrist-anchored margin.
    fn links_clear_near_wrist(
        &mut self,
        poses: &[DAffine3; 7],
        half: BoxHalf,
        wrist_shift: Option<f64>,
    ) -> bool {
        let (h1, hs) = match half {
            BoxHalf::Planar { h1, hs, .. } => (h1, hs),
            BoxHalf::Axis(_) => (0.0, 0.0),
        };
        for s in self.arm.shapes.iter().rev() {
            if !(3..=4).contains(&s.link) {
                continue;
            }
            let Some(pose_base_link) = poses.get(s.link) else {
                return false;
            };
            let pose = affine_to_parry(pose_base_link) * s.pose_link_shape;
            let mut margin = self.arm.shape_margin(s, poses, half);
            if let Some(shift) = wrist_shift
                && let Some(m) = self.arm.wrist_margin(s, h1, hs, shift)
            {
                margin = margin.min(m);
            }
            if self.obstacles.hits(s.shape.as_ref(), &pose, margin) {
                return false;
            }
        }
        true
    }

    /// The cells with complete intervals and some legal joint 3, as a region over
    /// `(i1, i2)` = (joint-1 cell, joint-2 cell) (width = joint-1 cells; for figures).
    pub fn legal_map(&self) -> Region {
        self.map(|c| c.intervals.as_ref().is_some_and(|v| !v.is_empty()))
    }

    /// The cells whose intervals are complete, as a region like [`legal_map`](Self::legal_map).
    pub fn filled_map(&self) -> Region {
        self.map(|c| c.intervals.is_some())
    }

    fn map(&self, pred: impl Fn(&Cell) -> bool) -> Region {
        let (n1, n2) = (self.axes[0].n, self.axes[1].n);
        let mut b = RegionBuilder::new(n1 as u32, n2 as u32);
        for (index, cell) in self.cells.iter().enumerate() {
            if let Some(c) = cell
                && pred(c)
            {
                b.push_cell((index % n1) as i64, (index / n1) as i64);
            }
        }
        b.build()
    }

    /// Exact test (no margin) of links 1–4 at joints 1–3 = `q` (joint 4 at 0) against the
    /// obstacles; `false` outside the joint limits. The reference the boxes are conservative to.
    pub fn is_free_exact(&mut self, q: [f64; 3]) -> bool {
        if (0..3).any(|k| self.axes[k].index(q[k]).is_none()) {
            return false;
        }
        let poses = self.arm.link_poses(q);
        self.links_clear(&poses, 1..=4, None)
    }

    /// The wrist centre in the robot's base frame at joints 1–3 = `q` (a point of the wrist
    /// circle of `(q[0], q[1])`).
    pub fn wrist_centre(&self, q: [f64; 3]) -> glam::DVec3 {
        self.arm.wrist_centre(q)
    }

    /// Joint 1–3 values placing the wrist centre at `p_base_wrist` (robot base frame): the
    /// closed-form OPW position sub-problem, one solution per reachable arm branch, within the
    /// joint 1–3 limits (moved by multiples of 2π into them), sorted by branch. These are the
    /// points where the wrist circles of their `(q1, q2)` pass through `p_base_wrist`.
    pub fn wrist_ik(&self, p_base_wrist: glam::DVec3) -> Vec<([f64; 3], ArmBranch)> {
        // `ArmModel::new` refused arms without a spherical wrist: `arm_ik` answers.
        self.arm
            .robot
            .arm_ik(p_base_wrist)
            .unwrap_or([None; 4])
            .into_iter()
            .zip(ArmBranch::ALL)
            .filter_map(|(q, b)| q.map(|q| (q, b)))
            .collect()
    }

    /// [`Robot::arm_ik_square`] of the arm: joints 1–3 per arm branch index over a
    /// parallelogram of wrist centres.
    pub(crate) fn arm_ik_square(
        &self,
        centre: glam::DVec3,
        e1: glam::DVec3,
        e2: glam::DVec3,
        arms: u8,
    ) -> [handey_kinematics::ArmBox; 4] {
        // `ArmModel::new` refused arms without a spherical wrist, so this always answers; the
        // fallback says "never reachable" for all four arm branches.
        self.arm
            .robot
            .arm_ik_square_of(centre, e1, e2, arms)
            .unwrap_or([handey_kinematics::ArmBox::NEVER; 4])
    }

    /// The cell, created (links 1–2 tested) on first use. Callers pass in-range indices.
    fn cell(&mut self, i1: usize, i2: usize) -> Option<&mut Cell> {
        let index = i1 + self.axes[0].n * i2;
        let missing = self.cells.get(index).is_some_and(Option::is_none);
        if missing {
            let base_free = self.test_base(i1, i2);
            let words = self.axes[2].n.div_ceil(64);
            if let Some(slot) = self.cells.get_mut(index) {
                *slot = Some(Cell {
                    base_free,
                    evaluated: vec![0; words],
                    legal: vec![0; words],
                    intervals: None,
                });
            }
            self.stats.cells_touched += 1;
        }
        // `None` only for indices outside the grid (callers pass grid indices).
        self.cells.get_mut(index).and_then(Option::as_mut)
    }

    fn box_legal(&mut self, i1: usize, i2: usize, s: usize) -> bool {
        let Some(cell) = self.cell(i1, i2) else {
            return false;
        };
        if !cell.base_free {
            return false;
        }
        if bit(&cell.evaluated, s) {
            return bit(&cell.legal, s);
        }
        let q = [
            self.axes[0].centre(i1),
            self.axes[1].centre(i2),
            self.axes[2].centre(s),
        ];
        let half = self.axes.map(|a| 0.5 * a.step);
        let poses = self.arm.link_poses(q);
        let legal = self.links_clear(&poses, 3..=4, Some(BoxHalf::Axis(half)));
        self.stats.boxes_tested += 1;
        if let Some(cell) = self.cell(i1, i2) {
            set_bit(&mut cell.evaluated, s);
            if legal {
                set_bit(&mut cell.legal, s);
            }
        }
        legal
    }

    fn test_base(&mut self, i1: usize, i2: usize) -> bool {
        let half = self.axes.map(|a| 0.5 * a.step);
        let link1 = match self.link1_free.get(i1).copied().flatten() {
            Some(v) => v,
            None => {
                let poses = self.arm.link_poses([self.axes[0].centre(i1), 0.0, 0.0]);
                let v = self.links_clear(&poses, 1..=1, Some(BoxHalf::Axis(half)));
                if let Some(slot) = self.link1_free.get_mut(i1) {
                    *slot = Some(v);
                }
                v
            }
        };
        if !link1 {
            return false;
        }
        let poses = self
            .arm
            .link_poses([self.axes[0].centre(i1), self.axes[1].centre(i2), 0.0]);
        self.links_clear(&poses, 2..=2, Some(BoxHalf::Axis(half)))
    }

    /// True when every shape of the links in `links` at `poses` clears the obstacles by its
    /// margin for a joint box of half-widths `half` ([`ArmModel::shape_margin`]), or touches
    /// none (margin 0, joint 4 as posed) for `None`.
    fn links_clear(
        &mut self,
        poses: &[DAffine3; 7],
        links: std::ops::RangeInclusive<usize>,
        half: Option<BoxHalf>,
    ) -> bool {
        // Outer links first: near the wrist they are the likeliest to touch.
        for s in self.arm.shapes.iter().rev() {
            if !links.contains(&s.link) {
                continue;
            }
            let Some(pose_base_link) = poses.get(s.link) else {
                return false;
            };
            let pose = affine_to_parry(pose_base_link) * s.pose_link_shape;
            if self.obstacles.hits(
                s.shape.as_ref(),
                &pose,
                half.map_or(0.0, |h| self.arm.shape_margin(s, poses, h)),
            ) {
                return false;
            }
        }
        true
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use glam::DVec3;
    use parry3d_f64::shape::SharedShape;

    fn puma() -> Robot {
        Robot::from_urdf_file(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/robots/puma560.urdf"
        ))
        .unwrap()
    }

    #[test]
    fn axis_tiles_the_range() {
        let a = Axis::new(-1.0, 1.0, 0.3);
        assert_eq!(a.n, 7);
        assert_eq!(a.index(-1.0), Some(0));
        assert_eq!(a.index(1.0), Some(6));
        assert_eq!(a.index(1.0001), None);
        assert!((a.start(7) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn no_obstacles_everything_legal() {
        let robot = puma();
        let empty = World::from_solids(handey_world::Placement::Holding, Vec::new());
        let mut r = JointRegions::new(
            &robot,
            &DAffine3::IDENTITY,
            &empty,
            JointResolution::default(),
        )
        .unwrap();
        let iv = r.legal_q3(0.1, 0.2).to_vec();
        assert_eq!(iv.len(), 1);
        assert!((iv[0].0 - r.lower()[2]).abs() < 1e-12 && (iv[0].1 - r.upper()[2]).abs() < 1e-12);
        assert_eq!(r.filled_cells(), 1);
        assert_eq!(r.legal_map().area(), 1);
        assert!(r.legal_q3(5.0, 0.0).is_empty());
    }

    /// `fill_all` against the box-by-box fill: every box its own test makes legal stays
    /// legal, the extra ones are collision-free at sampled configurations (exact reference),
    /// and the block proofs did save box tests.
    #[test]
    fn fill_all_keeps_every_legal_box_and_adds_only_free_ones() {
        let robot = puma();
        let solids = vec![
            handey_world::Solid::from_shape(
                "table",
                SharedShape::cuboid(1.0, 1.0, 0.05),
                DAffine3::from_translation(DVec3::new(0.5, 0.0, -0.3)),
            )
            .unwrap(),
            handey_world::Solid::from_shape(
                "post",
                SharedShape::cuboid(0.05, 0.05, 0.3),
                DAffine3::from_translation(DVec3::new(0.45, 0.25, 0.0)),
            )
            .unwrap(),
        ];
        let world = World::from_solids(handey_world::Placement::Holding, solids);
        let res = JointResolution {
            q12: 10f64.to_radians(),
            q3: 10f64.to_radians(),
        };
        let mut lazy = JointRegions::new(&robot, &DAffine3::IDENTITY, &world, res).unwrap();
        let mut all = lazy.clone();
        all.fill_all();
        let [n1, n2, n3] = all.cell_counts();
        let (lo, size) = (all.lower(), all.cell_size());
        let mut state = 7u64;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut own, mut extra, mut blocked) = (0, 0, 0);
        for i2 in 0..n2 {
            for i1 in 0..n1 {
                for s3 in 0..n3 {
                    let q = [
                        lo[0] + (i1 as f64 + 0.5) * size[0],
                        lo[1] + (i2 as f64 + 0.5) * size[1],
                        lo[2] + (s3 as f64 + 0.5) * size[2],
                    ];
                    let by_box = lazy.is_legal(q[0], q[1], q[2]);
                    let by_block = all.is_legal(q[0], q[1], q[2]);
                    assert!(!by_box || by_block, "box {i1},{i2},{s3} lost");
                    if by_block {
                        if by_box {
                            own += 1;
                        } else {
                            extra += 1;
                        }
                        for _ in 0..3 {
                            let p: [f64; 3] =
                                std::array::from_fn(|k| q[k] + (rnd() - 0.5) * size[k]);
                            assert!(all.is_free_exact(p), "{p:?} in a legal box collides");
                        }
                    } else {
                        blocked += 1;
                    }
                }
            }
        }
        assert!(own > 0 && blocked > 0, "{own} {extra} {blocked}");
        assert_eq!(all.filled_cells(), n1 * n2);
        let (a, b) = (all.stats(), lazy.stats());
        assert!(a.block_tests > 0);
        assert!(
            a.boxes_tested < b.boxes_tested,
            "fill_all tested {} boxes, the box-by-box fill {}",
            a.boxes_tested,
            b.boxes_tested
        );
    }

    #[test]
    fn intervals_match_box_tests() {
        let robot = puma();
        let floor = handey_world::Solid::from_shape(
            "slab",
            SharedShape::cuboid(1.0, 1.0, 0.05),
            DAffine3::from_translation(DVec3::new(0.0, 0.0, 0.3)),
        )
        .unwrap();
        let world = World::from_solids(handey_world::Placement::Pickup, vec![floor]);
        let mut r = JointRegions::new(
            &robot,
            &DAffine3::IDENTITY,
            &world,
            JointResolution::default(),
        )
        .unwrap();
        let iv = r.legal_q3(0.0, 0.3).to_vec();
        assert!(!iv.is_empty());
        let [_, _, s3] = r.cell_size();
        let lo3 = r.lower()[2];
        for k in 0..r.cell_counts()[2] {
            let q3 = lo3 + (k as f64 + 0.5) * s3;
            let inside = iv.iter().any(|&(a, b)| q3 > a && q3 < b);
            assert_eq!(inside, r.is_legal(0.0, 0.3, q3), "q3 {q3}");
            if inside {
                assert!(r.is_free_exact([0.0, 0.3, q3]));
            }
        }
    }
}
