//! The wrist cells of one grasp frame: their geometry on the extended frame, the refinement
//! levels, the one memo of what is known per cell and arm branch, and the cell test.

use glam::{DAffine3, DVec3};
use handey_kinematics::Tri;
use handey_scanline::{Frame, Region, RegionBuilder};

#[cfg(doc)]
use super::{ArmResolution, LazyWristPlane};
use super::{ArmSpace, ArmStats};
use crate::error::{ArmspaceError, Result};
use crate::joint_regions::JointRegions;

/// Reach of the refinement ring, in cells of the parent level: a cell illegal after a level
/// is split when a cell within this many cells (Chebyshev distance) of it is legal.
const RING: usize = 2;

impl ArmSpace {
    /// The wrist cells of a grasp frame, none evaluated yet (the geometry of
    /// [`wrist_plane`](Self::wrist_plane)).
    pub(super) fn wrist_cells(
        &self,
        pose_world_grasp: &DAffine3,
        frame: &Frame,
        p_gripper_wrist: DVec3,
    ) -> Result<WristCells> {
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
        let log_k = (ratio.log2().floor() as u32).min(12);
        let k = 1u32 << log_k;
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
        let pose_base_grasp = self.pose_base_world * *pose_world_grasp;
        let lattice = Lattice {
            pose_base_grasp,
            origin: ext.origin,
            cell: h,
            n_offset,
        };
        let eval = CellEval {
            span: self.resolution.max_joint_span,
            sign: self.regions.arm_plane_sign().unwrap_or(1.0),
            refine: self.resolution.refine,
            stats: ArmStats::default(),
        };
        let levels = self.resolution.refine_levels.min(log_k) as usize;
        let (w, hgt) = (ext.width as usize, ext.height as usize);
        let dims: Vec<(usize, usize)> = (0..=levels)
            .map(|l| {
                let s = (k as usize) >> l;
                (w.div_ceil(s), hgt.div_ceil(s))
            })
            .collect();
        let below = dims.get(..levels).unwrap_or(&[]);
        // The memo is all a wrist plane holds per cell (the lattice only computes squares):
        // one byte per wrist cell of every level, three below the finest.
        let cells_of = |d: &[(usize, usize)]| -> u64 {
            d.iter()
                .map(|&(gw, gh)| (gw as u64).saturating_mul(gh as u64))
                .fold(0u64, u64::saturating_add)
        };
        let memo_bytes = cells_of(&dims).saturating_add(cells_of(below).saturating_mul(2));
        if memo_bytes > MAX_WRIST_MEMO_BYTES {
            return Err(ArmspaceError::WristMemoTooLarge {
                width: ext.width,
                height: ext.height,
                cell: h,
                finest_cell: h * ((k as usize) >> levels) as f64,
                bytes: memo_bytes,
                limit: MAX_WRIST_MEMO_BYTES,
            });
        }
        Ok(WristCells {
            frame: ext,
            margin,
            n_offset,
            d0,
            k,
            levels,
            legal: BitMemo::new(&dims),
            candidate: BitMemo::new(below),
            row_or: BitMemo::new(below),
            dims,
            lattice,
            eval,
        })
    }
}

/// The wrist cells of one grasp frame, evaluated on demand and cached per arm branch (shared
/// by [`ArmSpace::wrist_plane`] and [`LazyWristPlane`]).
///
/// Level 0 cells are the `k`-squares of the extended frame; a level-`l` cell (side `k >> l`)
/// is legal for a branch when its parent (level `l − 1`) is, or when the parent is illegal, one
/// of the parent's same-level neighbours within [`RING`] cells is legal and the cell's own test
/// passes. A frame
/// cell's legality is that of the finest-level cell containing it.
#[derive(Clone)]
pub(super) struct WristCells {
    pub(super) frame: Frame,
    pub(super) margin: u32,
    pub(super) n_offset: f64,
    pub(super) d0: [f64; 2],
    pub(super) k: u32,
    /// Refinement levels used (at most `log2 k`).
    levels: usize,
    /// Per level: cells across and down.
    dims: Vec<(usize, usize)>,
    /// Per level and cell: legal (see [`state`](Self::state)).
    legal: BitMemo,
    /// Per level below `levels` and cell: refinement candidate (see
    /// [`candidates`](Self::candidates)).
    candidate: BitMemo,
    /// Per level below `levels` and cell: some cell of the row within [`RING`] cells legal
    /// (see [`row_or`](Self::row_or)).
    row_or: BitMemo,
    lattice: Lattice,
    eval: CellEval,
}

impl WristCells {
    pub(super) fn stats(&self) -> ArmStats {
        self.eval.stats
    }

    /// Side of the finest-level cells, frame cells.
    fn finest(&self) -> usize {
        (self.k as usize) >> self.levels
    }

    /// Evaluates the branches `bits` of every finest-level cell meeting `region` (on the
    /// extended frame).
    pub(super) fn ensure(&mut self, regions: &mut JointRegions, bits: u8, region: &Region) {
        let s = self.finest();
        let l = self.levels;
        let gw = self.dims.get(l).map_or(0, |d| d.0);
        for (j, x0, x1) in region.runs() {
            let (cj, x0, x1) = (j as usize / s, x0 as usize, x1 as usize);
            let (c0, c1) = (x0 / s, x1.div_ceil(s));
            if l == 0 {
                for ci in c0..c1 {
                    self.state(regions, (l, ci, cj), bits);
                }
                continue;
            }
            // By parent cells: where the parent is no refinement candidate (most cells), the
            // children take its state without a test of their own (as `state_slow` would).
            let pj = cj / 2;
            for pi in c0 / 2..c1.div_ceil(2) {
                let own = self.state(regions, (l - 1, pi, pj), bits);
                let need = bits & !own;
                let candidates = if need == 0 {
                    0
                } else {
                    self.candidates(regions, (l - 1, pi, pj), need)
                };
                for ci in (2 * pi).max(c0)..(2 * pi + 2).min(c1) {
                    if candidates == 0 {
                        self.legal.record(l, cj * gw + ci, bits, own);
                    } else {
                        self.state(regions, (l, ci, cj), bits);
                    }
                }
            }
        }
    }

    /// The legal frame cells of arm branch `a` within `within` (whose cells must have been
    /// [`ensure`](Self::ensure)d for that branch; others count as illegal).
    pub(super) fn legal_region(&self, a: usize, within: &Region) -> Region {
        let s = self.finest();
        let bit = 0x10u8 << a;
        let gw = self.dims.get(self.levels).map_or(0, |d| d.0);
        let memo = self.legal.level(self.levels);
        let mut b = RegionBuilder::new(self.frame.width, self.frame.height);
        for (j, x0, x1) in within.runs() {
            let (row, x0, x1) = ((j as usize / s) * gw, x0 as usize, x1 as usize);
            let mut start: Option<usize> = None;
            for ci in x0 / s..x1.div_ceil(s) {
                let on = memo.get(row + ci).is_some_and(|m| m & bit != 0);
                let c0 = (ci * s).max(x0);
                match (on, start) {
                    (true, None) => start = Some(c0),
                    (false, Some(s0)) => {
                        b.push(i64::from(j), s0 as i64, c0 as i64);
                        start = None;
                    }
                    _ => {}
                }
            }
            if let Some(s0) = start {
                b.push(i64::from(j), s0 as i64, x1 as i64);
            }
        }
        b.build()
    }

    /// Legal bits among `bits` of cell `(ci, cj)` of level `l` (0 for a cell outside the
    /// level's grid), evaluating what is missing (recursion depth at most `levels` ≤ 12).
    #[inline]
    fn state(&mut self, regions: &mut JointRegions, at: At, bits: u8) -> u8 {
        self.memoized(Memo::Legal, regions, at, bits, Self::compute_state)
    }

    /// Refinement candidates among `bits` of cell `(ci, cj)` of level `l < levels`: the
    /// branches illegal in the cell with a legal same-level cell within [`RING`] cells (its
    /// four children are then tested).
    #[inline]
    fn candidates(&mut self, regions: &mut JointRegions, at: At, bits: u8) -> u8 {
        self.memoized(Memo::Candidate, regions, at, bits, Self::compute_candidates)
    }

    /// OR of the legal bits among `bits` of the level-`l` cells `ci − RING ..= ci + RING` of
    /// row `cj` (cells outside the grid count as illegal).
    #[inline]
    fn row_or(&mut self, regions: &mut JointRegions, at: At, bits: u8) -> u8 {
        self.memoized(Memo::RowOr, regions, at, bits, Self::compute_row_or)
    }

    /// The one memo lookup of the three caches: the bits among `bits` of cell `(ci, cj)` of
    /// level `l` in `memo` (0 for a cell outside the level's grid), `compute` called (and its
    /// answer recorded) for the branches not known yet.
    #[inline]
    fn memoized(
        &mut self,
        memo: Memo,
        regions: &mut JointRegions,
        (l, ci, cj): At,
        bits: u8,
        compute: fn(&mut Self, &mut JointRegions, At, u8) -> u8,
    ) -> u8 {
        let Some(&(gw, gh)) = self.dims.get(l) else {
            return 0;
        };
        if ci >= gw || cj >= gh {
            return 0;
        }
        let idx = cj * gw + ci;
        let entry = self.memo(memo).get(l, idx);
        let missing = bits & !entry & 0x0f;
        if missing == 0 {
            return (entry >> 4) & bits;
        }
        let fresh = compute(self, regions, (l, ci, cj), missing) & missing;
        self.memo_mut(memo).record(l, idx, missing, fresh);
        ((entry >> 4) | fresh) & bits
    }

    fn memo(&self, memo: Memo) -> &BitMemo {
        match memo {
            Memo::Legal => &self.legal,
            Memo::Candidate => &self.candidate,
            Memo::RowOr => &self.row_or,
        }
    }

    fn memo_mut(&mut self, memo: Memo) -> &mut BitMemo {
        match memo {
            Memo::Legal => &mut self.legal,
            Memo::Candidate => &mut self.candidate,
            Memo::RowOr => &mut self.row_or,
        }
    }

    /// [`state`](Self::state) of the branches `missing`, not known yet: the cell test at level
    /// 0; below, the parent's state, and the cell's own test for the parent's refinement
    /// candidates.
    #[inline(never)]
    fn compute_state(&mut self, regions: &mut JointRegions, (l, ci, cj): At, missing: u8) -> u8 {
        let size = (self.k as usize) >> l;
        let (i0, j0) = (ci * size, cj * size);
        if l == 0 {
            return self
                .eval
                .cell(regions, &self.lattice, i0, j0, size, missing);
        }
        let (pi, pj) = (ci / 2, cj / 2);
        let own = self.state(regions, (l - 1, pi, pj), missing);
        let need = missing & !own;
        let candidates = if need == 0 {
            0
        } else {
            self.candidates(regions, (l - 1, pi, pj), need)
        };
        let fresh = if candidates == 0 {
            0
        } else {
            self.eval
                .cell(regions, &self.lattice, i0, j0, size, candidates)
        };
        own | fresh
    }

    /// [`candidates`](Self::candidates) of the branches `missing`, not known yet.
    #[inline(never)]
    fn compute_candidates(
        &mut self,
        regions: &mut JointRegions,
        (l, ci, cj): At,
        missing: u8,
    ) -> u8 {
        let own = self.state(regions, (l, ci, cj), missing);
        let need = missing & !own;
        // The (2·RING + 1)² window as RING-wide row ORs (the cell itself is illegal for
        // `need`, so including it changes nothing).
        let mut ring = 0u8;
        for nj in cj.saturating_sub(RING)..=cj + RING {
            if ring & need == need {
                break;
            }
            ring |= self.row_or(regions, (l, ci, nj), need & !ring);
        }
        ring & need
    }

    /// [`row_or`](Self::row_or) of the branches `missing`, not known yet.
    fn compute_row_or(&mut self, regions: &mut JointRegions, (l, ci, cj): At, missing: u8) -> u8 {
        let mut or = 0u8;
        for ni in ci.saturating_sub(RING)..=ci + RING {
            if or & missing == missing {
                break;
            }
            or |= self.state(regions, (l, ni, cj), missing & !or);
        }
        or & missing
    }
}

/// A wrist cell: level, column, row (of that level's grid).
type At = (usize, usize, usize);

/// Which cache of the wrist cells.
#[derive(Clone, Copy)]
enum Memo {
    Legal,
    Candidate,
    RowOr,
}

/// Per level and cell, four bits of knowledge, one per arm branch: bits 0–3 say which
/// branches are known, bits 4–7 their values. The three caches of [`WristCells`] (legality,
/// refinement candidacy, row ORs) have this form and one lookup,
/// [`WristCells::memoized`].
#[derive(Clone)]
struct BitMemo {
    levels: Vec<Vec<u8>>,
}

impl BitMemo {
    /// Nothing known, for the levels of `dims` (cells across and down).
    fn new(dims: &[(usize, usize)]) -> Self {
        Self {
            levels: dims.iter().map(|&(gw, gh)| vec![0u8; gw * gh]).collect(),
        }
    }

    /// The entry of cell `idx` of level `l`; a cell not held reads as known and false for
    /// every branch (nothing outside the grids is legal).
    #[inline]
    fn get(&self, l: usize, idx: usize) -> u8 {
        self.levels
            .get(l)
            .and_then(|v| v.get(idx))
            .copied()
            .unwrap_or(0x0f)
    }

    /// Records the `values` of the branches `known` in cell `idx` of level `l`.
    #[inline]
    fn record(&mut self, l: usize, idx: usize, known: u8, values: u8) {
        if let Some(e) = self.levels.get_mut(l).and_then(|v| v.get_mut(idx)) {
            *e |= (known & 0x0f) | ((values & known & 0x0f) << 4);
        }
    }

    /// The entries of level `l` (empty for a level not held).
    fn level(&self, l: usize) -> &[u8] {
        self.levels.get(l).map_or(&[], Vec::as_slice)
    }
}

/// The geometry of a wrist plane's cells: frame cell `(i, j)` of the extended frame spans
/// `origin + [i, i + 1]·h × [j, j + 1]·h` in grasp-plane coordinates, at `n_offset` along the
/// grasp plane's normal.
#[derive(Clone)]
struct Lattice {
    pose_base_grasp: DAffine3,
    origin: [f64; 2],
    cell: f64,
    n_offset: f64,
}

impl Lattice {
    /// The wrist cell of `size` frame cells at `(i0, j0)` as a base-frame parallelogram:
    /// centre and half-side vectors along the grasp plane's `u` and `v`.
    fn square(&self, i0: usize, j0: usize, size: usize) -> (DVec3, DVec3, DVec3) {
        let half = 0.5 * size as f64 * self.cell;
        let cx = self.origin[0] + i0 as f64 * self.cell + half;
        let cy = self.origin[1] + j0 as f64 * self.cell + half;
        let m = self.pose_base_grasp.matrix3;
        (
            self.pose_base_grasp
                .transform_point3(DVec3::new(cx, cy, self.n_offset)),
            half * m.x_axis,
            half * m.y_axis,
        )
    }
}

/// Largest wrist-cell memo of one grasp frame (all levels and caches), bytes: 128 MiB. At the
/// default [`ArmResolution`] and the finest scene cell (0.1 mm: 1.6 mm finest wrist cells) a
/// 1 m × 1 m window needs under 2 MB.
pub(super) const MAX_WRIST_MEMO_BYTES: u64 = 1 << 27;

/// Largest extended wrist frame that [`ArmSpace::wrist_plane`] evaluates whole, in half-cell
/// lattice nodes `(2w + 1)(2h + 1)`: 2^26 (about 4000 × 4000 cells). The lazy form
/// ([`ArmSpace::lazy_wrist_plane`]) evaluates only what its masks need and has no such
/// limit, only [`MAX_WRIST_MEMO_BYTES`].
pub(super) const MAX_EAGER_LATTICE_NODES: u64 = 1 << 26;

/// The legality test of one wrist cell.
#[derive(Clone)]
struct CellEval {
    span: f64,
    sign: f64,
    refine: bool,
    stats: ArmStats,
}

impl CellEval {
    /// Bit mask of the arm branches (among `mask`) for which the wrist cell of `size` frame
    /// cells at fine cell `(i0, j0)` is legal (see [`ArmSpace::wrist_plane`]).
    ///
    /// The interval IK of joints 1–3 over the whole cell ([`Robot::arm_ik_square`]: plain
    /// interval arithmetic intersected with the mean-value form) gives, per arm branch, a
    /// joint box `[lo, hi]` and an arm-plane angle range `[s_lo, s_hi]` holding the branch's
    /// solution for **every** wrist centre of the cell, and says whether that solution exists
    /// within the joint limits for all of them (`Sure`). The cell is legal when it does, the
    /// box spans at most `max_joint_span` per joint, and the box is collision-free: every grid
    /// box meeting it is legal ([`JointRegions::range_legal`]) or, with
    /// [`ArmResolution::refine`], the box itself passes
    /// [`JointRegions::box_free_near_wrist`] for the wrist centres of the cell. Both tests are
    /// conservative over every configuration they are asked about, so a legal cell is legal
    /// at every point.
    fn cell(
        &mut self,
        regions: &mut JointRegions,
        lattice: &Lattice,
        i0: usize,
        j0: usize,
        size: usize,
        mask: u8,
    ) -> u8 {
        let (centre, e1, e2) = lattice.square(i0, j0, size);
        let boxes = regions.arm_ik_square(centre, e1, e2, mask);
        self.stats.ik_solves += 1;
        let mut out = 0u8;
        for (f, b) in boxes.iter().enumerate() {
            let bit = 1u8 << f;
            if mask & bit == 0 || b.tri != Tri::Sure {
                continue;
            }
            self.stats.wrist_cells += 1;
            if b.q.iter().any(|q| q.width() > self.span) {
                continue;
            }
            let qlo = b.q.map(|q| q.lo());
            let qhi = b.q.map(|q| q.hi());
            let s = if self.sign > 0.0 {
                b.q2_plus_q3
            } else {
                b.q2_minus_q3
            };
            let legal = regions.range_legal(qlo, qhi)
                || (self.refine
                    && regions.box_free_near_wrist(
                        qlo,
                        qhi,
                        s.lo(),
                        s.hi(),
                        centre,
                        (e1.length_squared() + e2.length_squared()).sqrt(),
                    ));
            if legal {
                self.stats.wrist_cells_legal += 1;
                out |= bit;
            }
        }
        out
    }
}
