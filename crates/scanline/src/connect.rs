//! Connectivity over runs: [`components`], [`flood_fill`] and the (x, y, θ) [`StackSearch`].

use std::collections::VecDeque;

use crate::{Region, Run};

/// Indices (into `row`) of the runs overlapping `s..e` (sharing at least one column).
#[inline]
fn overlapping(row: &[Run], s: i32, e: i32) -> std::ops::Range<usize> {
    let a = row.partition_point(|r| r.end <= s);
    let b = a + row[a..].partition_point(|r| r.start < e);
    a..b
}

/// Connected components of a region (4-connected: runs in neighbouring rows that share a
/// column), by union-find over runs. Labels are `0..count`, numbered in scan order of each
/// component's first run (deterministic).
///
/// ```
/// use handey_scanline::{components, RegionBuilder};
/// let mut b = RegionBuilder::new(6, 3);
/// b.push(0, 0, 2);
/// b.push(1, 1, 2); // touches the run above: same component
/// b.push(2, 2, 3); // only diagonal to (1, 1): a new component
/// b.push(0, 4, 6);
/// let labels = components(&b.build());
/// assert_eq!(labels.count(), 3);
/// assert_eq!(labels.label_of(0, 0), labels.label_of(1, 1));
/// assert_ne!(labels.label_of(1, 1), labels.label_of(2, 2));
/// assert_eq!(labels.label_of(3, 0), None);
/// assert_eq!(labels.component(0).area(), 3);
/// ```
pub fn components(region: &Region) -> Labels {
    let runs = region.all_runs();
    let mut parent: Vec<u32> = (0..runs.len() as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            let g = p[p[x as usize] as usize];
            p[x as usize] = g;
            x = g;
        }
        x
    }
    for j in 1..region.height() as i32 {
        let (above, here) = (region.row_range(j - 1), region.row_range(j));
        let (ra, rh) = (&runs[above.clone()], &runs[here.clone()]);
        let (mut a, mut h) = (0, 0);
        while a < ra.len() && h < rh.len() {
            if ra[a].start < rh[h].end && rh[h].start < ra[a].end {
                let x = find(&mut parent, (above.start + a) as u32);
                let y = find(&mut parent, (here.start + h) as u32);
                // Keep the smaller index as root.
                let (lo, hi) = if x < y { (x, y) } else { (y, x) };
                parent[hi as usize] = lo;
            }
            if ra[a].end < rh[h].end {
                a += 1;
            } else {
                h += 1;
            }
        }
    }
    let mut labels = vec![u32::MAX; runs.len()];
    let mut count = 0u32;
    for k in 0..runs.len() {
        let root = find(&mut parent, k as u32) as usize;
        if labels[root] == u32::MAX {
            labels[root] = count;
            count += 1;
        }
        labels[k] = labels[root];
    }
    Labels {
        region: region.clone(),
        labels,
        count,
    }
}

/// Component labels of a region's runs, from [`components`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Labels {
    region: Region,
    labels: Vec<u32>,
    count: u32,
}

impl Labels {
    /// Number of components.
    pub fn count(&self) -> u32 {
        self.count
    }

    /// Label of each run, parallel to [`Region::all_runs`].
    pub fn run_labels(&self) -> &[u32] {
        &self.labels
    }

    /// The labelled region.
    pub fn region(&self) -> &Region {
        &self.region
    }

    /// Label of cell `(i, j)`, or `None` if the cell is not in the region.
    pub fn label_of(&self, i: i64, j: i64) -> Option<u32> {
        if j < 0 || j >= i64::from(self.region.height()) {
            return None;
        }
        let range = self.region.row_range(j as i32);
        let row = &self.region.all_runs()[range.clone()];
        let k = row.partition_point(|r| i64::from(r.end) <= i);
        let r = row.get(k)?;
        (i64::from(r.start) <= i).then(|| self.labels[range.start + k])
    }

    /// The cells of component `label` (empty for unknown labels).
    pub fn component(&self, label: u32) -> Region {
        let mut w = crate::region::RowWriter::new(self.region.width(), self.region.height());
        for j in 0..self.region.height() as i32 {
            for k in self.region.row_range(j) {
                if self.labels[k] == label {
                    let r = self.region.all_runs()[k];
                    w.push_sorted(r.start, r.end);
                }
            }
            w.end_row();
        }
        w.finish()
    }

    /// Cell count of each component, indexed by label.
    pub fn sizes(&self) -> Vec<u64> {
        let mut s = vec![0u64; self.count as usize];
        for (r, &l) in self.region.all_runs().iter().zip(&self.labels) {
            s[l as usize] += u64::from(r.len());
        }
        s
    }
}

/// The cells of `free` 4-connected (within `free`) to some cell of `seeds ∩ free`, by
/// breadth-first search over runs.
///
/// ```
/// use handey_scanline::{flood_fill, Region};
/// let free = Region::rect(8, 3, 0, 0, 8, 3).difference(&Region::rect(8, 3, 4, 0, 5, 3));
/// let seeds = Region::rect(8, 3, 0, 0, 1, 1);
/// assert_eq!(flood_fill(&free, &seeds), Region::rect(8, 3, 0, 0, 4, 3));
/// ```
pub fn flood_fill(free: &Region, seeds: &Region) -> Region {
    let runs = free.all_runs();
    let mut seen = vec![false; runs.len()];
    let mut queue = VecDeque::new();
    for j in 0..free.height() as i32 {
        let range = free.row_range(j);
        let row = &runs[range.clone()];
        for sr in seeds.row(j) {
            for k in overlapping(row, sr.start, sr.end) {
                let idx = range.start + k;
                if !seen[idx] {
                    seen[idx] = true;
                    queue.push_back((j, idx));
                }
            }
        }
    }
    while let Some((j, idx)) = queue.pop_front() {
        let r = runs[idx];
        for nj in [j - 1, j + 1] {
            let range = free.row_range(nj);
            for k in overlapping(&runs[range.clone()], r.start, r.end) {
                let n = range.start + k;
                if !seen[n] {
                    seen[n] = true;
                    queue.push_back((nj, n));
                }
            }
        }
    }
    let mut w = crate::region::RowWriter::new(free.width(), free.height());
    for j in 0..free.height() as i32 {
        for k in free.row_range(j) {
            if seen[k] {
                w.push_sorted(runs[k].start, runs[k].end);
            }
        }
        w.end_row();
    }
    w.finish()
}

/// A reached goal of a [`StackSearch`]: slice `slice`, cell `(i, j)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct StackHit {
    /// Slice index (θ step).
    pub slice: usize,
    /// Cell x index.
    pub i: i32,
    /// Cell y index (row).
    pub j: i32,
}

/// One step of a [`StackSearch`] path: cell `(i, j)` of slice `slice`.
pub type StackStep = StackHit;

const UNSEEN: u64 = u64::MAX;
const SEED: u64 = u64::MAX - 1;

#[inline]
fn pack(slice: usize, run: usize) -> u64 {
    ((slice as u64) << 32) | run as u64
}

#[inline]
fn unpack(p: u64) -> (usize, usize) {
    ((p >> 32) as usize, (p & 0xffff_ffff) as usize)
}

/// Breadth-first search over runs through a stack of free-space slices (e.g. θ slices of the
/// (x, y, θ) C-space), with slices supplied lazily.
///
/// Connectivity: within a slice, 4-connected (runs in neighbouring rows sharing a column);
/// between slices `k` and `k ± 1`, the same cell (runs in the same row sharing a column), with
/// slice `n − 1` next to slice `0` when `wrap` is set (θ wraps around). A slice is requested from
/// the caller only when the search first needs it (a seed lies in it, or a reached run lies in a
/// neighbouring slice). Search order is breadth-first over runs, so paths are short in run steps.
///
/// ```
/// use handey_scanline::{Region, StackSearch};
/// // Three slices of an 8 x 1 corridor: slice 0 has a wall at x = 4, slice 1 at x = 2, slice 2
/// // none. From x = 0 in slice 0 the search goes round the wall through another slice.
/// let wall = |x: i64| Region::full(8, 1).difference(&Region::rect(8, 1, x, 0, x + 1, 1));
/// let slices = [wall(4), wall(2), Region::full(8, 1)];
/// let mut search = StackSearch::new(3, true);
/// search.add_seeds(0, &Region::rect(8, 1, 0, 0, 1, 1));
/// let goal_x = 7;
/// let hit = search
///     .run(
///         |k| Ok::<_, std::convert::Infallible>(slices[k].clone()),
///         |_k, _j, s, e| (s..e).contains(&goal_x).then_some(goal_x),
///     )
///     .unwrap()
///     .expect("the goal is reachable");
/// assert_ne!(hit.slice, 0);
/// assert_eq!((hit.i, hit.j), (7, 0));
/// let path = search.path_to(hit.slice, hit.i, hit.j).unwrap();
/// assert_eq!((path[0].slice, path[0].i), (0, 0));
/// assert_eq!(*path.last().unwrap(), hit);
/// // Consecutive steps: 4-neighbours in a slice or the same cell in a neighbouring slice.
/// for w in path.windows(2) {
///     let d = (w[0].i - w[1].i).abs() + (w[0].j - w[1].j).abs();
///     assert!((w[0].slice == w[1].slice && d == 1) || (w[0].slice != w[1].slice && d == 0));
/// }
/// ```
#[derive(Debug, Clone)]
pub struct StackSearch {
    num_slices: usize,
    wrap: bool,
    slices: Vec<Option<Region>>,
    seeds: Vec<Option<Region>>,
    pending_seeds: Vec<usize>,
    /// Per loaded slice, per run: predecessor (packed slice/run), `SEED` or `UNSEEN`.
    pred: Vec<Vec<u64>>,
    queue: VecDeque<(usize, usize)>,
    hit: Option<StackHit>,
}

impl StackSearch {
    /// A search over `num_slices` slices; `wrap` joins the last slice to the first.
    pub fn new(num_slices: usize, wrap: bool) -> StackSearch {
        StackSearch {
            num_slices,
            wrap,
            slices: vec![None; num_slices],
            seeds: vec![None; num_slices],
            pending_seeds: Vec::new(),
            pred: vec![Vec::new(); num_slices],
            queue: VecDeque::new(),
            hit: None,
        }
    }

    /// Number of slices.
    pub fn num_slices(&self) -> usize {
        self.num_slices
    }

    /// Adds seed cells in slice `k` (only seeds inside the slice's free region take effect);
    /// ignored for `k >= num_slices`. Seeds are taken up by the next [`StackSearch::run`].
    pub fn add_seeds(&mut self, k: usize, seeds: &Region) {
        let Some(slot) = self.seeds.get_mut(k) else {
            return;
        };
        match slot {
            Some(s) => s.union_with(seeds),
            None => *slot = Some(seeds.clone()),
        }
        self.pending_seeds.push(k);
    }

    /// The slice `k` if it was loaded.
    pub fn slice(&self, k: usize) -> Option<&Region> {
        self.slices.get(k).and_then(Option::as_ref)
    }

    /// The last goal reached.
    pub fn hit(&self) -> Option<StackHit> {
        self.hit
    }

    /// Runs (or resumes) the search.
    ///
    /// `slice(k)` must return the free region of slice `k`; it is called at most once per slice.
    /// `goal(k, row, start, end)` is called once for every run reached (seed runs included) and
    /// returns the x index of a goal cell in that run (clamped into `start..end`), or `None`.
    /// Returns the first goal reached, or `None` when the reachable set is exhausted (then
    /// [`StackSearch::reached`] is the full reachable set). A later call resumes from where
    /// the search stopped. Errors from `slice` are passed through.
    pub fn run<E>(
        &mut self,
        mut slice: impl FnMut(usize) -> Result<Region, E>,
        mut goal: impl FnMut(usize, i32, i32, i32) -> Option<i32>,
    ) -> Result<Option<StackHit>, E> {
        let pending = std::mem::take(&mut self.pending_seeds);
        for k in pending {
            self.load(k, &mut slice)?;
            let (Some(free), Some(seeds)) = (&self.slices[k], &self.seeds[k]) else {
                continue;
            };
            let mut new = Vec::new();
            for j in 0..free.height() as i32 {
                let range = free.row_range(j);
                let row = &free.all_runs()[range.clone()];
                for sr in seeds.row(j) {
                    for idx in overlapping(row, sr.start, sr.end) {
                        new.push((j, range.start + idx));
                    }
                }
            }
            for (j, idx) in new {
                if self.pred[k][idx] == UNSEEN {
                    self.pred[k][idx] = SEED;
                    self.queue.push_back((k, idx));
                    if let Some(h) = self.check_goal(k, j, idx, &mut goal) {
                        return Ok(Some(h));
                    }
                }
            }
        }
        while let Some((k, idx)) = self.queue.pop_front() {
            let (j, r) = {
                let Some(free) = &self.slices[k] else {
                    continue;
                };
                let Some(j) = free.row_of_run(idx) else {
                    continue;
                };
                (j, free.all_runs()[idx])
            };
            // Neighbours: rows j - 1 and j + 1 of slice k, then row j of slices k - 1 and k + 1.
            let mut targets: [(usize, i32); 4] =
                [(k, j - 1), (k, j + 1), (usize::MAX, j), (usize::MAX, j)];
            if let Some(p) = self.neighbour_slice(k, false) {
                targets[2].0 = p;
            }
            if let Some(n) = self.neighbour_slice(k, true)
                && Some(n) != self.neighbour_slice(k, false)
            {
                targets[3].0 = n;
            }
            for (tk, tj) in targets {
                if tk == usize::MAX || (tk == k && tj == j) {
                    continue;
                }
                self.load(tk, &mut slice)?;
                let Some(free) = &self.slices[tk] else {
                    continue;
                };
                let range = free.row_range(tj);
                let hits = overlapping(&free.all_runs()[range.clone()], r.start, r.end);
                for n in hits.map(|x| range.start + x) {
                    if self.pred[tk][n] == UNSEEN {
                        self.pred[tk][n] = pack(k, idx);
                        self.queue.push_back((tk, n));
                        if let Some(h) = self.check_goal(tk, tj, n, &mut goal) {
                            return Ok(Some(h));
                        }
                    }
                }
            }
        }
        Ok(None)
    }

    fn check_goal(
        &mut self,
        k: usize,
        j: i32,
        idx: usize,
        goal: &mut impl FnMut(usize, i32, i32, i32) -> Option<i32>,
    ) -> Option<StackHit> {
        let r = self.slices[k].as_ref()?.all_runs()[idx];
        let x = goal(k, j, r.start, r.end)?;
        let h = StackHit {
            slice: k,
            i: x.clamp(r.start, r.end - 1),
            j,
        };
        self.hit = Some(h);
        Some(h)
    }

    fn neighbour_slice(&self, k: usize, up: bool) -> Option<usize> {
        let n = self.num_slices;
        if up {
            if k + 1 < n {
                Some(k + 1)
            } else if self.wrap && n > 1 {
                Some(0)
            } else {
                None
            }
        } else if k > 0 {
            Some(k - 1)
        } else if self.wrap && n > 1 {
            Some(n - 1)
        } else {
            None
        }
    }

    fn load<E>(
        &mut self,
        k: usize,
        slice: &mut impl FnMut(usize) -> Result<Region, E>,
    ) -> Result<(), E> {
        if k < self.num_slices && self.slices[k].is_none() {
            let r = slice(k)?;
            self.pred[k] = vec![UNSEEN; r.run_count()];
            self.slices[k] = Some(r);
        }
        Ok(())
    }

    /// The cells reached so far in slice `k` (whole runs; empty if not loaded).
    pub fn reached(&self, k: usize) -> Region {
        let Some(free) = self.slice(k) else {
            return Region::empty(0, 0);
        };
        let mut w = crate::region::RowWriter::new(free.width(), free.height());
        for j in 0..free.height() as i32 {
            for idx in free.row_range(j) {
                if self.pred[k][idx] != UNSEEN {
                    let r = free.all_runs()[idx];
                    w.push_sorted(r.start, r.end);
                }
            }
            w.end_row();
        }
        w.finish()
    }

    /// Finds the run of slice `k` containing cell `(i, j)`.
    fn run_at(&self, k: usize, i: i32, j: i32) -> Option<usize> {
        let free = self.slice(k)?;
        let range = free.row_range(j);
        let row = &free.all_runs()[range.clone()];
        let x = row.partition_point(|r| r.end <= i);
        let r = row.get(x)?;
        (r.start <= i).then_some(range.start + x)
    }

    /// A path of cells from a seed cell to the reached cell `(i, j)` of slice `k`: consecutive
    /// steps are 4-neighbours in one slice or the same cell in neighbouring slices; every step
    /// is a free cell. `None` if the cell was not reached.
    pub fn path_to(&self, k: usize, i: i32, j: i32) -> Option<Vec<StackStep>> {
        let mut idx = self.run_at(k, i, j)?;
        let mut p = *self.pred.get(k)?.get(idx)?;
        if p == UNSEEN {
            return None;
        }
        let (mut k, mut i, mut j) = (k, i, j);
        let mut out = vec![StackStep { slice: k, i, j }];
        // Walks along row j of slice k from column i to column x (all inside one run).
        let walk = |out: &mut Vec<StackStep>, k: usize, j: i32, from: i32, to: i32| {
            let step = if to > from { 1 } else { -1 };
            let mut c = from;
            while c != to {
                c += step;
                out.push(StackStep { slice: k, i: c, j });
            }
        };
        loop {
            if p == SEED {
                let free = self.slice(k)?;
                let r = free.all_runs()[idx];
                let seeds = self.seeds[k].as_ref()?;
                // Nearest seed cell of this run to column i.
                let mut best: Option<i32> = None;
                for sr in seeds.row(j) {
                    let (lo, hi) = (sr.start.max(r.start), sr.end.min(r.end));
                    if lo < hi {
                        let x = i.clamp(lo, hi - 1);
                        if best.is_none_or(|b| (x - i).abs() < (b - i).abs()) {
                            best = Some(x);
                        }
                    }
                }
                walk(&mut out, k, j, i, best?);
                break;
            }
            let (pk, pidx) = unpack(p);
            let pfree = self.slice(pk)?;
            let pj = pfree.row_of_run(pidx)?;
            let (pr, r) = (pfree.all_runs()[pidx], self.slice(k)?.all_runs()[idx]);
            let (lo, hi) = (pr.start.max(r.start), pr.end.min(r.end));
            let x = i.clamp(lo, hi - 1);
            walk(&mut out, k, j, i, x);
            out.push(StackStep {
                slice: pk,
                i: x,
                j: pj,
            });
            (k, i, j, idx) = (pk, x, pj, pidx);
            p = self.pred[k][idx];
        }
        out.reverse();
        Some(out)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn components_u_shape() {
        // A U: two columns joined at the bottom row form one component.
        let mut b = crate::RegionBuilder::new(5, 4);
        b.push(0, 0, 5);
        for j in 1..4 {
            b.push(j, 0, 1);
            b.push(j, 4, 5);
        }
        let l = components(&b.build());
        assert_eq!(l.count(), 1);
        assert_eq!(l.sizes(), vec![11]);
        assert_eq!(components(&Region::empty(3, 3)).count(), 0);
    }

    #[test]
    fn stack_search_without_goal_reaches_all() {
        let free = Region::full(4, 4);
        let mut s = StackSearch::new(3, false);
        s.add_seeds(1, &Region::rect(4, 4, 0, 0, 1, 1));
        let hit = s
            .run(|_| Ok::<_, ()>(free.clone()), |_, _, _, _| None)
            .unwrap();
        assert!(hit.is_none());
        for k in 0..3 {
            assert_eq!(s.reached(k), free);
        }
        let path = s.path_to(2, 3, 3).unwrap();
        assert_eq!(
            path.first(),
            Some(&StackStep {
                slice: 1,
                i: 0,
                j: 0
            })
        );
        assert_eq!(
            path.last(),
            Some(&StackStep {
                slice: 2,
                i: 3,
                j: 3
            })
        );
    }

    #[test]
    fn loader_errors_pass_through() {
        let mut s = StackSearch::new(2, true);
        s.add_seeds(0, &Region::full(2, 2));
        let r = s.run(
            |k| {
                if k == 0 {
                    Ok(Region::full(2, 2))
                } else {
                    Err(k)
                }
            },
            |_, _, _, _| None,
        );
        assert_eq!(r, Err(1));
    }
}
