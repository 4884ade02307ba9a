//! The kinematic constraint of one phase, exact at the planner's resolution: per θ slice and
//! branch, the reference cells proven reachable for the whole cell and the whole slice.
//!
//! **What "exact at resolution" means.** A *unit* is one reference cell (the closed square of
//! the grasp-plane frame) × one θ slice (closed) × one IK branch. A unit is **allowed** only
//! when it is proven that for every reference point of the cell and every θ of the slice the
//! branch has an IK solution within the joint limits ([`handey_kinematics::BranchReach`]
//! `sure`); every other unit is forbidden. The proof comes from the orientation-range table
//! when one of its entries covers a larger square holding the cell, else from the interval IK
//! ([`GraspPlaneReach::reach`]) on a square of cells holding it (a quadtree from the whole
//! window down to single cells), else from the interval IK on the cell × each part of the
//! slice cut in `2^THETA_DEPTH`. Units that stay unsure after that (the joint-limit or reach
//! boundary passes through them within the interval IK's second-order slack, or they touch a
//! wrist singularity) are forbidden and counted ([`KinematicStats::unsure_units`]): the
//! resolution loss. So nothing forbidden by exact IK is ever allowed, and a unit whose every
//! pose is reachable is missed only where the boundary of the reachable set runs through it
//! within that slack.

use handey_kinematics::{BranchReach, GraspPlaneReach, Table};
use handey_scanline::{Frame, Region, RegionBuilder};

/// Times the last θ slice of a unit is halved for a single cell left unsure (8 parts).
const THETA_DEPTH: u32 = 2;

/// Smallest quadtree square (cells) tried for the θ-point disproof (on smaller ones the
/// cells' exact samples do it more cheaply).
const THETA_POINT_NODE_MIN: u32 = 4;

/// Largest quadtree square (cells) evaluated with the mean-value form (larger ones with plain
/// interval arithmetic).
const MEAN_VALUE_NODE_MAX: u32 = 2;

/// Largest quadtree square (cells) for which the table is asked before the interval IK (a
/// table entry rarely covers more).
const TABLE_NODE_MAX: u32 = crate::constraints::KINEMATIC_TILE_CELLS;

/// Work counters of the kinematic constraint.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct KinematicStats {
    /// (θ slice, phase) pairs evaluated.
    pub slices: u64,
    /// Units (cell × slice × branch) decided.
    pub units: u64,
    /// Units left unsure (forbidden without proof either way): the resolution loss.
    pub unsure_units: u64,
    /// Quadtree squares answered by the table for every open branch.
    pub table_answers: u64,
    /// Interval-IK evaluations.
    pub interval_evaluations: u64,
    /// Exact IK configurations tried (disproofs of single cells).
    pub exact_samples: u64,
    /// Units proven only by cutting the slice.
    pub split_proven: u64,
}

/// The kinematic constraint of one grasp frame at one phase: the allowed reference cells per
/// θ slice and branch, computed for all branches of a slice at once, lazily on the cells asked
/// for (the cells still free for the gripper), cached.
#[derive(Debug)]
pub(crate) struct KinematicPhase<'a> {
    plane: GraspPlaneReach<'a>,
    table: Option<&'a Table>,
    frame: Frame,
    /// Per slice: the cells evaluated so far and, among them, the allowed ones per branch.
    slices: Vec<Option<(Region, [Region; 8])>>,
    stats: KinematicStats,
    /// Prefix sums of the cells to evaluate in the current call ((w + 1) × (h + 1)).
    todo_sums: Vec<u32>,
}

impl<'a> KinematicPhase<'a> {
    /// The constraint of the grasp plane of `plane` over `frame`, `num_slices` θ slices.
    pub(crate) fn new(
        plane: GraspPlaneReach<'a>,
        table: Option<&'a Table>,
        frame: Frame,
        num_slices: usize,
    ) -> KinematicPhase<'a> {
        KinematicPhase {
            plane,
            table,
            frame,
            slices: vec![None; num_slices],
            stats: KinematicStats::default(),
            todo_sums: Vec::new(),
        }
    }

    /// Forgets what was evaluated for slice `k` (see `GraspPlaneConstraints::release`).
    pub(crate) fn release(&mut self, k: usize) {
        if let Some(slot) = self.slices.get_mut(k) {
            *slot = None;
        }
    }

    /// Work so far.
    pub(crate) fn stats(&self) -> KinematicStats {
        self.stats
    }

    /// The forbidden reference cells of slice `k` (θ range `theta`) for branch `b` among the
    /// cells of `mask` (cells outside it are left unset).
    pub(crate) fn forbidden_within(
        &mut self,
        k: usize,
        theta: (f64, f64),
        b: usize,
        mask: &Region,
    ) -> Option<Region> {
        let (w, h) = (self.frame.width, self.frame.height);
        let resized;
        let mask = if mask.width() == w && mask.height() == h {
            mask
        } else {
            resized = mask.resized(w, h);
            &resized
        };
        let todo = match self.slices.get(k)? {
            Some((covered, _)) => mask.difference(covered),
            None => mask.clone(),
        };
        if !todo.is_empty() {
            let allowed = self.evaluate(theta, &todo, 0xff);
            let slot = self.slices.get_mut(k)?;
            match slot {
                Some((covered, have)) => {
                    covered.union_with(&todo);
                    for (a, n) in have.iter_mut().zip(&allowed) {
                        a.union_with(n);
                    }
                }
                None => *slot = Some((todo, allowed)),
            }
        }
        let (_, allowed) = self.slices.get(k)?.as_ref()?;
        Some(mask.difference(allowed.get(b)?))
    }

    /// The forbidden reference cells of the θ range `theta` for branch `b` alone among the
    /// cells of `mask`, the same units decided as by [`forbidden_within`](Self::forbidden_within)
    /// but with only this branch's interval IK (not cached: for a figure of a whole slice).
    pub(crate) fn forbidden_for_branch(
        &mut self,
        theta: (f64, f64),
        b: usize,
        mask: &Region,
    ) -> Option<Region> {
        let bit = u8::try_from(b).ok().filter(|&b| b < 8)?;
        let mask = mask.resized(self.frame.width, self.frame.height);
        let allowed = self.evaluate(theta, &mask, 1 << bit);
        Some(mask.difference(allowed.get(b)?))
    }

    /// The allowed cells of the branches `open` (bits) among `todo` for the θ range `theta`.
    fn evaluate(&mut self, theta: (f64, f64), todo: &Region, open: u8) -> [Region; 8] {
        let (w, h) = (self.frame.width, self.frame.height);
        // Prefix sums of `todo`, for the quadtree's emptiness tests.
        let stride = w as usize + 1;
        self.todo_sums.clear();
        self.todo_sums.resize(stride * (h as usize + 1), 0);
        let mut row = vec![0u32; w as usize];
        for j in 0..h as usize {
            row.iter_mut().for_each(|v| *v = 0);
            for run in todo.row(j as i32) {
                let (a, b) = (run.start.max(0) as usize, run.end.max(0) as usize);
                for v in row.iter_mut().take(b).skip(a) {
                    *v = 1;
                }
            }
            // Row j + 1 of the sums from row j (split borrows of the two rows).
            let (done, rest) = self.todo_sums.split_at_mut((j + 1) * stride);
            let above = done.get(j * stride..(j + 1) * stride).unwrap_or(&[]);
            let mut acc = 0u32;
            for (i, (&cell, out)) in row.iter().zip(rest.iter_mut().skip(1)).enumerate() {
                acc += cell;
                *out = above.get(i + 1).copied().unwrap_or(0) + acc;
            }
        }
        let mut out: [RegionBuilder; 8] = std::array::from_fn(|_| RegionBuilder::new(w, h));
        let root = w.max(h).next_power_of_two();
        self.stats.slices += 1;
        self.stats.units += u64::from(open.count_ones()) * todo.area();
        self.node(0, 0, root, open, [theta.0, theta.1], &mut out);
        out.map(|b| b.build().intersection(todo))
    }

    /// Number of cells to evaluate in `[i0, i1) × [j0, j1)`.
    fn todo_in(&self, i0: u32, j0: u32, i1: u32, j1: u32) -> u32 {
        let stride = self.frame.width as usize + 1;
        let at = |i: u32, j: u32| {
            self.todo_sums
                .get(j as usize * stride + i as usize)
                .copied()
                .unwrap_or(0)
        };
        (at(i1, j1) + at(i0, j0)).wrapping_sub(at(i0, j1) + at(i1, j0))
    }

    /// The square of `size` cells at cell `(i0, j0)` (clipped to the window) for the branches
    /// `open`.
    fn node(
        &mut self,
        i0: u32,
        j0: u32,
        size: u32,
        open: u8,
        theta: [f64; 2],
        out: &mut [RegionBuilder; 8],
    ) {
        let (w, h) = (self.frame.width, self.frame.height);
        if i0 >= w || j0 >= h || open == 0 {
            return;
        }
        let (i1, j1) = ((i0 + size).min(w), (j0 + size).min(h));
        if self.todo_in(i0, j0, i1, j1) == 0 {
            return;
        }
        let c = self.frame.cell;
        let [ox, oy] = self.frame.origin;
        let x = [ox + f64::from(i0) * c, ox + f64::from(i1) * c];
        let y = [oy + f64::from(j0) * c, oy + f64::from(j1) * c];
        let mut a = BranchReach::UNKNOWN;
        if let Some(table) = self.table
            && size <= TABLE_NODE_MAX
        {
            a = table.reach_open(&self.plane, x, y, theta, open);
            if a.unsure() & open == 0 {
                self.stats.table_answers += 1;
            }
        }
        let mut open = open;
        if size == 1 && a.unsure() & open != 0 {
            // A single cell: exact IK at a few configurations first; a branch missing at one
            // of them is not reachable over the whole unit (a true negative, no proof needed).
            open &= self.samples(x, y, theta);
        }
        if a.unsure() & open != 0 {
            // The mean-value form pays on small squares only (on large ones the derivative
            // enclosures are too wide to decide more than plain intervals do).
            let ask = a.unsure() & open;
            a = a.refine(if size == 1 {
                self.plane.reach_open_theta(x, y, theta, ask)
            } else if size <= MEAN_VALUE_NODE_MAX {
                self.plane.reach_open(x, y, theta, ask)
            } else {
                self.plane.reach_plain_open(x, y, theta, ask)
            });
            self.stats.interval_evaluations += 1;
        }
        let sure = a.sure & open;
        push_rect(out, sure, i0, j0, i1, j1);
        let mut open = open & a.unsure();
        if open == 0 {
            return;
        }
        if size >= THETA_POINT_NODE_MIN {
            // A branch reachable nowhere on the square at one θ of the slice is not
            // reachable over the whole slice at any of its cells: forbidden for all of them.
            for t in [theta[0], 0.5 * (theta[0] + theta[1]), theta[1]] {
                let at = self.plane.reach_plain_open(x, y, [t, t], open);
                self.stats.interval_evaluations += 1;
                open &= !at.never;
                if open == 0 {
                    return;
                }
            }
        }
        if size > 1 {
            let half = size / 2;
            for (di, dj) in [(0, 0), (half, 0), (0, half), (half, half)] {
                self.node(i0 + di, j0 + dj, half, open, theta, out);
            }
            return;
        }
        let sure = self.theta_split(x, y, theta, open, THETA_DEPTH);
        self.stats.split_proven += u64::from(sure.count_ones());
        push_rect(out, sure, i0, j0, i1, j1);
        self.stats.unsure_units += u64::from((open & !sure).count_ones());
    }

    /// The branches with an exact IK solution at the cell's centre for θ at five points of
    /// `theta` (ends, quarters, middle) and at the cell's corners for the middle θ.
    fn samples(&mut self, x: [f64; 2], y: [f64; 2], theta: [f64; 2]) -> u8 {
        let (cx, cy) = (0.5 * (x[0] + x[1]), 0.5 * (y[0] + y[1]));
        let (t0, t1) = (theta[0], theta[1]);
        let tm = 0.5 * (t0 + t1);
        let points = [
            (cx, cy, tm),
            (cx, cy, t0),
            (cx, cy, t1),
            (cx, cy, 0.5 * (t0 + tm)),
            (cx, cy, 0.5 * (tm + t1)),
            (x[0], y[0], tm),
            (x[1], y[1], tm),
            (x[0], y[1], tm),
            (x[1], y[0], tm),
        ];
        let mut mask = 0xff;
        for (px, py, t) in points {
            mask &= self.plane.exact_branches(px, py, t);
            self.stats.exact_samples += 1;
            if mask == 0 {
                break;
            }
        }
        mask
    }

    /// The branches among `open` proven over the cell `x × y` for every part of `theta` cut
    /// in halves up to `depth` times.
    fn theta_split(
        &mut self,
        x: [f64; 2],
        y: [f64; 2],
        theta: [f64; 2],
        open: u8,
        depth: u32,
    ) -> u8 {
        if depth == 0 || open == 0 {
            return 0;
        }
        let mid = 0.5 * (theta[0] + theta[1]);
        let mut proven = open;
        for half in [[theta[0], mid], [mid, theta[1]]] {
            let a = self.plane.reach_open_theta(x, y, half, proven);
            self.stats.interval_evaluations += 1;
            let mut here = a.sure & proven;
            let rest = proven & a.unsure();
            if rest != 0 {
                here |= self.theta_split(x, y, half, rest, depth - 1);
            }
            proven &= here;
            if proven == 0 {
                break;
            }
        }
        proven
    }
}

/// Adds the rectangle `[i0, i1) × [j0, j1)` to the builders of the branches in `bits`.
fn push_rect(out: &mut [RegionBuilder; 8], bits: u8, i0: u32, j0: u32, i1: u32, j1: u32) {
    if bits == 0 {
        return;
    }
    for (b, builder) in out.iter_mut().enumerate() {
        if bits & (1 << b) != 0 {
            for j in j0..j1 {
                builder.push(i64::from(j), i64::from(i0), i64::from(i1));
            }
        }
    }
}
