//! [`Region`]: a set of cells of a W×H grid stored as run-length rows, and [`RegionBuilder`].

use std::sync::{Arc, OnceLock};

use crate::MAX_SIDE;
use crate::bits::{bits_to_runs, set_bits};
use crate::chains::Chains;

/// A half-open run of cells `start <= i < end` in one row. Runs stored in a [`Region`] are
/// non-empty.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Run {
    /// First cell (x index) in the run.
    pub start: i32,
    /// One past the last cell.
    pub end: i32,
}

impl Run {
    /// The run `start..end`.
    pub const fn new(start: i32, end: i32) -> Run {
        Run { start, end }
    }

    /// Number of cells (0 if `end <= start`).
    pub fn len(&self) -> u32 {
        if self.end > self.start {
            self.end.abs_diff(self.start)
        } else {
            0
        }
    }

    /// True when the run holds no cell.
    pub fn is_empty(&self) -> bool {
        self.end <= self.start
    }
}

/// A set of cells of a `width × height` grid, stored as run-length rows.
///
/// Invariants (kept by every constructor and operation, so derived equality is set equality):
/// all runs live in one flat buffer, row `j`'s runs are `runs[offsets[j]..offsets[j+1]]`; within
/// a row they are non-empty, inside `0..width`, sorted, and separated by at least one cell
/// (touching runs are merged).
///
/// Binary operations take a second region of the same size; if the sizes differ, the other
/// region's cells are read at the same indices and cells outside `self`'s grid are ignored.
///
/// ```
/// use handey_scanline::{Region, RegionBuilder};
/// let mut b = RegionBuilder::new(8, 2);
/// b.push(0, 1, 4);
/// b.push(0, 3, 6); // overlapping runs are merged
/// b.push(1, 0, 2);
/// let a = b.build();
/// assert_eq!(a.area(), 7);
/// assert!(a.contains(5, 0) && !a.contains(6, 0));
/// let c = a.complement();
/// assert_eq!(c.area(), 16 - 7);
/// assert_eq!(a.union(&c), Region::full(8, 2));
/// assert!(a.intersection(&c).is_empty());
/// assert_eq!(a.translate(1, 0).row(1), &[handey_scanline::Run::new(1, 3)]);
/// ```
#[derive(Clone, PartialEq, Eq, Hash)]
pub struct Region {
    width: u32,
    height: u32,
    /// `height + 1` entries; row `j` is `runs[offsets[j]..offsets[j+1]]`.
    offsets: Vec<u32>,
    runs: Vec<Run>,
    /// The region's obstacle chains, built on first use as an obstacle of a C-space slice.
    chains: ChainCache,
}

/// Lazily built obstacle chains of a region (see [`crate::chains`]), kept with it so that
/// every C-space slice against the same obstacles reuses them (shared by clones). Not part of
/// the region's value: equal and hashed alike whether built or not.
#[derive(Clone, Default)]
struct ChainCache(OnceLock<Arc<Chains>>);

impl PartialEq for ChainCache {
    fn eq(&self, _: &ChainCache) -> bool {
        true
    }
}

impl Eq for ChainCache {}

impl std::hash::Hash for ChainCache {
    fn hash<H: std::hash::Hasher>(&self, _: &mut H) {}
}

impl std::fmt::Debug for Region {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "Region {}x{} area {} {{",
            self.width,
            self.height,
            self.area()
        )?;
        for j in 0..self.height {
            let row = self.row(j as i32);
            if !row.is_empty() {
                write!(f, "  {j}:")?;
                for r in row {
                    write!(f, " {}..{}", r.start, r.end)?;
                }
                writeln!(f)?;
            }
        }
        write!(f, "}}")
    }
}

/// Clamps a requested side to `0..=MAX_SIDE`.
fn clamp_side(n: u32) -> u32 {
    n.min(MAX_SIDE)
}

impl Region {
    /// The empty region of a `width × height` grid (sides are clamped to [`MAX_SIDE`]).
    pub fn empty(width: u32, height: u32) -> Region {
        let (width, height) = (clamp_side(width), clamp_side(height));
        Region {
            width,
            height,
            offsets: vec![0; height as usize + 1],
            runs: Vec::new(),
            chains: ChainCache::default(),
        }
    }

    /// The region holding every cell of a `width × height` grid (sides clamped to [`MAX_SIDE`]).
    pub fn full(width: u32, height: u32) -> Region {
        let (width, height) = (clamp_side(width), clamp_side(height));
        if width == 0 {
            return Region::empty(width, height);
        }
        Region {
            width,
            height,
            offsets: (0..=height).collect(),
            runs: vec![Run::new(0, width as i32); height as usize],
            chains: ChainCache::default(),
        }
    }

    /// The rectangle of cells `i0 <= i < i1`, `j0 <= j < j1`, clipped to the grid.
    pub fn rect(width: u32, height: u32, i0: i64, j0: i64, i1: i64, j1: i64) -> Region {
        let mut w = RowWriter::new(width, height);
        let h = i64::from(w.height());
        for j in 0..h {
            if (j0..j1).contains(&j) {
                w.push_clipped(i0, i1);
            }
            w.end_row();
        }
        w.finish()
    }

    /// Grid width in cells.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Grid height in cells (number of rows).
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Number of cells in the region.
    pub fn area(&self) -> u64 {
        self.runs.iter().map(|r| u64::from(r.len())).sum()
    }

    /// Number of runs in the region.
    pub fn run_count(&self) -> usize {
        self.runs.len()
    }

    /// True when no cell is set.
    pub fn is_empty(&self) -> bool {
        self.runs.is_empty()
    }

    /// True when every cell of the grid is set (an empty grid is full and empty).
    pub fn is_full(&self) -> bool {
        self.area() == u64::from(self.width) * u64::from(self.height)
    }

    /// The runs of row `j`, sorted; empty for rows outside the grid.
    pub fn row(&self, j: i32) -> &[Run] {
        if j < 0 || j as u32 >= self.height {
            return &[];
        }
        let j = j as usize;
        // Safe: offsets has height + 1 monotone entries, each <= runs.len() (struct invariant).
        let (a, b) = (self.offsets[j] as usize, self.offsets[j + 1] as usize);
        &self.runs[a..b]
    }

    /// Index range in [`Region::all_runs`] of row `j`'s runs (empty outside the grid).
    pub fn row_range(&self, j: i32) -> std::ops::Range<usize> {
        if j < 0 || j as u32 >= self.height {
            return 0..0;
        }
        let j = j as usize;
        self.offsets[j] as usize..self.offsets[j + 1] as usize
    }

    /// All runs, row after row, in one flat slice (see [`Region::row_range`]).
    pub fn all_runs(&self) -> &[Run] {
        &self.runs
    }

    /// The row of run number `k` in [`Region::all_runs`] (binary search), or `None`.
    pub fn row_of_run(&self, k: usize) -> Option<i32> {
        if k >= self.runs.len() {
            return None;
        }
        // First row whose end offset is > k.
        let j = self.offsets[1..].partition_point(|&o| (o as usize) <= k);
        Some(j as i32)
    }

    /// Membership test; `false` outside the grid.
    pub fn contains(&self, i: i64, j: i64) -> bool {
        if j < 0 || j >= i64::from(self.height) {
            return false;
        }
        let row = self.row(j as i32);
        let k = row.partition_point(|r| i64::from(r.end) <= i);
        row.get(k).is_some_and(|r| i64::from(r.start) <= i)
    }

    /// Iterator over all runs as `(row, start, end)`, rows ascending, runs left to right.
    pub fn runs(&self) -> impl Iterator<Item = (i32, i32, i32)> + '_ {
        (0..self.height as i32)
            .flat_map(move |j| self.row(j).iter().map(move |r| (j, r.start, r.end)))
    }

    /// Iterator over all cells `(i, j)` in scan order (slow; for tests and small regions).
    pub fn cells(&self) -> impl Iterator<Item = (i32, i32)> + '_ {
        self.runs()
            .flat_map(|(j, s, e)| (s..e).map(move |i| (i, j)))
    }

    /// Cells in either region.
    pub fn union(&self, other: &Region) -> Region {
        self.combine(other, |a, b| a || b)
    }

    /// Cells in both regions.
    pub fn intersection(&self, other: &Region) -> Region {
        self.combine(other, |a, b| a && b)
    }

    /// Cells in `self` but not in `other`.
    pub fn difference(&self, other: &Region) -> Region {
        self.combine(other, |a, b| a && !b)
    }

    /// Cells in exactly one of the regions.
    pub fn symmetric_difference(&self, other: &Region) -> Region {
        self.combine(other, |a, b| a != b)
    }

    /// In-place union (`self = self ∪ other`).
    pub fn union_with(&mut self, other: &Region) {
        if other.is_empty() {
            return;
        }
        *self = self.union(other);
    }

    /// In-place intersection.
    pub fn intersect_with(&mut self, other: &Region) {
        *self = self.intersection(other);
    }

    /// In-place difference.
    pub fn subtract(&mut self, other: &Region) {
        if other.is_empty() {
            return;
        }
        *self = self.difference(other);
    }

    /// The grid cells not in the region (complement inside the frame).
    pub fn complement(&self) -> Region {
        let mut w = RowWriter::with_capacity(self.width, self.height, self.runs.len() + 1);
        let width = self.width as i32;
        for j in 0..self.height as i32 {
            let mut x = 0;
            for r in self.row(j) {
                if r.start > x {
                    w.push_sorted(x, r.start);
                }
                x = r.end;
            }
            if x < width {
                w.push_sorted(x, width);
            }
            w.end_row();
        }
        w.finish()
    }

    /// The region moved by `(di, dj)` whole cells, clipped to the grid.
    pub fn translate(&self, di: i64, dj: i64) -> Region {
        let mut w = RowWriter::with_capacity(self.width, self.height, self.runs.len());
        let h = i64::from(self.height);
        for j in 0..h {
            let src = j - dj;
            if (0..h).contains(&src) {
                for r in self.row(src as i32) {
                    w.push_clipped(i64::from(r.start) + di, i64::from(r.end) + di);
                }
            }
            w.end_row();
        }
        w.finish()
    }

    /// The same cells on a `width × height` grid (cells outside it are dropped).
    pub fn resized(&self, width: u32, height: u32) -> Region {
        let mut w = RowWriter::with_capacity(width, height, self.runs.len());
        for j in 0..w.height() as i32 {
            for r in self.row(j) {
                w.push_clipped(i64::from(r.start), i64::from(r.end));
            }
            w.end_row();
        }
        w.finish()
    }

    fn combine(&self, other: &Region, op: impl Fn(bool, bool) -> bool) -> Region {
        if other.width != self.width || other.height != self.height {
            let o = other.resized(self.width, self.height);
            return self.combine(&o, op);
        }
        let mut w =
            RowWriter::with_capacity(self.width, self.height, self.runs.len() + other.runs.len());
        for j in 0..self.height as i32 {
            combine_rows(self.row(j), other.row(j), &op, &mut w);
            w.end_row();
        }
        w.finish()
    }

    /// Builds a region from parts already satisfying the invariants (crate-internal).
    pub(crate) fn from_parts(width: u32, height: u32, offsets: Vec<u32>, runs: Vec<Run>) -> Region {
        debug_assert_eq!(offsets.len(), height as usize + 1);
        Region {
            width,
            height,
            offsets,
            runs,
            chains: ChainCache::default(),
        }
    }

    /// The obstacle chains of this region, built on first use (`i16` layout: the width must be
    /// below [`I16_REACH`](crate::chains::I16_REACH)).
    pub(crate) fn obstacle_chains(&self) -> &Chains {
        self.chains
            .0
            .get_or_init(|| Arc::new(Chains::for_obstacles(self)))
    }
}

/// Merges two sorted run lists under a boolean operator with `op(false, false) == false`.
fn combine_rows(a: &[Run], b: &[Run], op: &impl Fn(bool, bool) -> bool, w: &mut RowWriter) {
    #[inline]
    fn ev(r: &[Run], t: usize) -> i32 {
        let run = r[t / 2];
        if t.is_multiple_of(2) {
            run.start
        } else {
            run.end
        }
    }
    let (na, nb) = (a.len() * 2, b.len() * 2);
    let (mut ta, mut tb) = (0, 0);
    let mut cur = false;
    let mut start = 0;
    while ta < na || tb < nb {
        let xa = if ta < na { ev(a, ta) } else { i32::MAX };
        let xb = if tb < nb { ev(b, tb) } else { i32::MAX };
        let x = xa.min(xb);
        // Separated runs: at most one event per list at a coordinate.
        if xa == x {
            ta += 1;
        }
        if xb == x {
            tb += 1;
        }
        let v = op(ta % 2 == 1, tb % 2 == 1);
        if v != cur {
            if v {
                start = x;
            } else {
                w.push_sorted(start, x);
            }
            cur = v;
        }
    }
}

/// Writes a region row by row, with runs of a row pushed left to right (overlapping or
/// touching runs are merged). Crate-internal fast path; see [`RegionBuilder`] for arbitrary order.
pub(crate) struct RowWriter {
    width: u32,
    height: u32,
    offsets: Vec<u32>,
    runs: Vec<Run>,
    row_start: usize,
}

impl RowWriter {
    pub(crate) fn new(width: u32, height: u32) -> RowWriter {
        RowWriter::with_capacity(width, height, 0)
    }

    pub(crate) fn with_capacity(width: u32, height: u32, runs: usize) -> RowWriter {
        let (width, height) = (clamp_side(width), clamp_side(height));
        let mut offsets = Vec::with_capacity(height as usize + 1);
        offsets.push(0);
        RowWriter {
            width,
            height,
            offsets,
            runs: Vec::with_capacity(runs),
            row_start: 0,
        }
    }

    pub(crate) fn height(&self) -> u32 {
        self.height
    }

    /// Rows written so far.
    pub(crate) fn rows_done(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Pushes `start..end` (already within the grid, start >= previous start of this row).
    #[inline]
    pub(crate) fn push_sorted(&mut self, start: i32, end: i32) {
        if end <= start {
            return;
        }
        if self.runs.len() > self.row_start {
            // Safe: the row has at least one run (checked just above).
            let last = self.runs.len() - 1;
            let l = &mut self.runs[last];
            if start <= l.end {
                l.end = l.end.max(end);
                return;
            }
        }
        self.runs.push(Run { start, end });
    }

    /// Clips `start..end` to `0..width` and pushes it (starts must be non-decreasing in a row).
    #[inline]
    pub(crate) fn push_clipped(&mut self, start: i64, end: i64) {
        let s = start.max(0);
        let e = end.min(i64::from(self.width));
        if e > s {
            self.push_sorted(s as i32, e as i32);
        }
    }

    /// Closes the current row (extra rows beyond the height are ignored).
    #[inline]
    pub(crate) fn end_row(&mut self) {
        if self.rows_done() < self.height as usize {
            self.offsets.push(self.runs.len() as u32);
            self.row_start = self.runs.len();
        } else {
            self.runs.truncate(self.row_start);
        }
    }

    /// Closes remaining rows and returns the region.
    pub(crate) fn finish(mut self) -> Region {
        if self.rows_done() < self.height as usize {
            self.end_row();
        } else {
            self.runs.truncate(self.row_start);
        }
        while self.rows_done() < self.height as usize {
            self.offsets.push(self.runs.len() as u32);
        }
        Region::from_parts(self.width, self.height, self.offsets, self.runs)
    }
}

/// Collects runs in any order (any row, overlapping, out of the grid) and builds a
/// [`Region`]: runs are clipped to the grid, sorted and merged.
///
/// ```
/// use handey_scanline::{RegionBuilder, Run};
/// let mut b = RegionBuilder::new(10, 3);
/// b.push(2, 5, 9);
/// b.push(0, -4, 2); // clipped to 0..2
/// b.push(2, 1, 5); // touches 5..9: merged
/// b.push(7, 0, 3); // row outside the grid: ignored
/// let r = b.build();
/// assert_eq!(r.row(2), &[Run::new(1, 9)]);
/// assert_eq!(r.area(), 10);
/// ```
#[derive(Debug, Clone)]
pub struct RegionBuilder {
    width: u32,
    height: u32,
    items: Vec<(u32, Run)>,
}

impl RegionBuilder {
    /// A builder for a `width × height` grid (sides clamped to [`MAX_SIDE`]).
    pub fn new(width: u32, height: u32) -> RegionBuilder {
        RegionBuilder {
            width: clamp_side(width),
            height: clamp_side(height),
            items: Vec::new(),
        }
    }

    /// Adds cells `start <= i < end` of row `j` (clipped; empty or outside input is ignored).
    pub fn push(&mut self, j: i64, start: i64, end: i64) {
        if j < 0 || j >= i64::from(self.height) {
            return;
        }
        let s = start.max(0);
        let e = end.min(i64::from(self.width));
        if e > s {
            self.items.push((j as u32, Run::new(s as i32, e as i32)));
        }
    }

    /// Adds a single cell.
    pub fn push_cell(&mut self, i: i64, j: i64) {
        self.push(j, i, i.saturating_add(1));
    }

    /// Adds every cell of a region at the same indices.
    pub fn push_region(&mut self, r: &Region) {
        for (j, s, e) in r.runs() {
            self.push(i64::from(j), i64::from(s), i64::from(e));
        }
    }

    /// Number of runs pushed so far (before merging).
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// True when nothing was pushed.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// Sorts, merges and returns the region. The builder is left empty for reuse.
    ///
    /// Many runs on a small grid are merged in a bit matrix (one `u64` per 64 cells of the rows
    /// touched); otherwise runs are bucketed by row and sorted.
    pub fn build_and_clear(&mut self) -> Region {
        let (rmin, rmax) = self
            .items
            .iter()
            .fold((u32::MAX, 0), |(a, b), (j, _)| (a.min(*j), b.max(*j)));
        let words = self.width as usize / 64 + 1;
        let rows = if self.items.is_empty() {
            0
        } else {
            (rmax - rmin + 1) as usize
        };
        let region = if !self.items.is_empty() && words * rows <= 2 * self.items.len() + 1024 {
            self.build_bits(rmin as usize, rows, words)
        } else {
            self.build_sorted()
        };
        self.items.clear();
        region
    }

    fn build_bits(&self, rmin: usize, rows: usize, words: usize) -> Region {
        let mut bits = vec![0u64; rows * words];
        for (j, r) in &self.items {
            let k = *j as usize - rmin;
            // Runs were clipped to 0..width on push, so lo < hi <= width.
            set_bits(
                &mut bits[k * words..(k + 1) * words],
                r.start as usize,
                r.end as usize,
            );
        }
        let mut w = RowWriter::with_capacity(self.width, self.height, self.items.len());
        for j in 0..self.height as usize {
            if (rmin..rmin + rows).contains(&j) {
                let k = j - rmin;
                bits_to_runs(&bits[k * words..(k + 1) * words], &mut w);
            }
            w.end_row();
        }
        w.finish()
    }

    fn build_sorted(&self) -> Region {
        let h = self.height as usize;
        // Counting sort by row, then sort each row by start.
        let mut counts = vec![0u32; h + 1];
        for (j, _) in &self.items {
            counts[*j as usize + 1] += 1;
        }
        for k in 0..h {
            counts[k + 1] += counts[k];
        }
        let mut sorted = vec![Run::new(0, 0); self.items.len()];
        let mut next = counts.clone();
        for (j, r) in &self.items {
            let slot = &mut next[*j as usize];
            sorted[*slot as usize] = *r;
            *slot += 1;
        }
        let mut w = RowWriter::with_capacity(self.width, self.height, sorted.len());
        for k in 0..h {
            let row = &mut sorted[counts[k] as usize..counts[k + 1] as usize];
            row.sort_unstable();
            for r in row.iter() {
                w.push_sorted(r.start, r.end);
            }
            w.end_row();
        }
        w.finish()
    }

    /// Sorts, merges and returns the region.
    pub fn build(mut self) -> Region {
        self.build_and_clear()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn combine_and_complement() {
        let mut b = RegionBuilder::new(10, 1);
        b.push(0, 0, 3);
        b.push(0, 5, 8);
        let a = b.build();
        let mut b = RegionBuilder::new(10, 1);
        b.push(0, 2, 6);
        let c = b.build();
        assert_eq!(a.union(&c).row(0), &[Run::new(0, 8)]);
        assert_eq!(a.intersection(&c).row(0), &[Run::new(2, 3), Run::new(5, 6)]);
        assert_eq!(a.difference(&c).row(0), &[Run::new(0, 2), Run::new(6, 8)]);
        assert_eq!(a.complement().row(0), &[Run::new(3, 5), Run::new(8, 10)]);
        assert_eq!(a.symmetric_difference(&c).area(), 2 + 2 + 2);
    }

    #[test]
    fn empty_and_full() {
        let e = Region::empty(5, 4);
        assert!(e.is_empty() && !e.is_full());
        assert_eq!(e.complement(), Region::full(5, 4));
        assert!(Region::full(5, 4).is_full());
        assert_eq!(Region::full(5, 4).complement(), e);
        assert!(!e.contains(0, 0) && !Region::full(5, 4).contains(5, 0));
        assert!(Region::full(5, 4).contains(4, 3));
        let z = Region::empty(0, 0);
        assert!(z.is_empty() && z.is_full());
    }

    #[test]
    fn translate_clips() {
        let f = Region::full(4, 4);
        let t = f.translate(2, -1);
        assert_eq!(t.area(), 2 * 3);
        assert!(t.contains(2, 0) && !t.contains(1, 0) && !t.contains(2, 3));
        assert!(f.translate(4, 0).is_empty());
        assert!(f.translate(i64::MAX / 2, i64::MIN / 2).is_empty());
    }

    #[test]
    fn mismatched_sizes_are_clipped() {
        let a = Region::full(3, 3);
        let b = Region::full(5, 5);
        assert_eq!(a.union(&b), a);
        assert_eq!(b.intersection(&a).area(), 9);
        assert_eq!(b.difference(&a).area(), 16);
    }

    #[test]
    fn builder_paths_agree() {
        // Both merge strategies of the builder on the same pseudo-random runs.
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for (w, h) in [(1, 1), (7, 3), (64, 5), (130, 40), (300, 2)] {
            let mut b = RegionBuilder::new(w, h);
            for _ in 0..200 {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                let j = (x % u64::from(h)) as i64;
                let s = ((x >> 20) % (u64::from(w) + 6)) as i64 - 3;
                let len = ((x >> 40) % 20) as i64;
                b.push(j, s, s + len);
            }
            let (rmin, rmax) = b
                .items
                .iter()
                .fold((u32::MAX, 0), |(a, c), (j, _)| (a.min(*j), c.max(*j)));
            let words = w as usize / 64 + 1;
            let bits = b.build_bits(rmin as usize, (rmax - rmin + 1) as usize, words);
            let sorted = b.build_sorted();
            assert_eq!(bits, sorted, "{w}x{h}");
            let cells: std::collections::BTreeSet<(i32, i32)> = b
                .items
                .iter()
                .flat_map(|(j, r)| (r.start..r.end).map(move |i| (i, *j as i32)))
                .collect();
            assert_eq!(
                sorted.cells().collect::<std::collections::BTreeSet<_>>(),
                cells
            );
        }
    }

    #[test]
    fn row_of_run() {
        let r = Region::rect(4, 5, 1, 1, 3, 4);
        assert_eq!(r.row_of_run(0), Some(1));
        assert_eq!(r.row_of_run(2), Some(3));
        assert_eq!(r.row_of_run(3), None);
        assert_eq!(r.row_range(2), 1..2);
    }
}
