//! C-space obstacles of a translating [`Shape`] among obstacle [`Region`]s, computed from runs.

use crate::bits::{bits_to_runs, row_is_full, set_bits};
use crate::region::RowWriter;
use crate::{Region, Run, Shape};

/// Work counters of a C-space computation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct CspaceStats {
    /// Number of (obstacle run, shape run) pairs turned into forbidden intervals.
    pub run_pairs: u64,
    /// Number of runs in the output region (set by `finish`).
    pub output_runs: u64,
    /// (Obstacle row, shape row) combinations skipped because their output row was already
    /// full.
    pub rows_skipped_full: u64,
    /// Number of `add_obstacle` calls skipped entirely because the slice was full.
    pub adds_skipped_full: u64,
}

impl std::ops::AddAssign for CspaceStats {
    fn add_assign(&mut self, o: CspaceStats) {
        self.run_pairs += o.run_pairs;
        self.output_runs += o.output_runs;
        self.rows_skipped_full += o.rows_skipped_full;
        self.adds_skipped_full += o.adds_skipped_full;
    }
}

/// One C-space slice being accumulated: the union of the C-space obstacles of several
/// (obstacle region, moving shape) pairs on one `width × height` grid.
///
/// Cell `p` of the slice is set when, for some added pair, some shape cell `q` has an obstacle
/// cell at `p + q` (the obstacle `O ⊕ −R`). Obstacle cells are read at the slice's indices; cells
/// `p + q` outside the obstacle grid count as **free**.
///
/// Algorithm (the paper's Figure 13): an obstacle run `[a, b)` in row `yo` and a shape run
/// `[c, d)` in shape row `dy` forbid, in row `yo − dy`, the reference cells `a − d < p < b − c`,
/// i.e. the run `[a − d + 1, b − c)`. Intervals are merged per output row in a reusable bit row
/// (one `u64` per 64 cells) and turned back into runs by [`CspaceSlice::finish`]. Rows already
/// full are skipped, and an `add_obstacle` on a full slice returns at once.
///
/// ```
/// use handey_scanline::{CspaceSlice, Region, Shape};
/// let obstacle = Region::rect(10, 5, 4, 2, 6, 3); // cells x 4..6 of row 2
/// let finger = Shape::from_offsets(&[(0, 0), (1, 0)]); // two cells, reference on the left
/// let mut slice = CspaceSlice::new(10, 5);
/// slice.add_obstacle(&obstacle, &finger);
/// let (c, stats) = slice.finish_with_stats();
/// // Reference cells 3, 4, 5 of row 2 put a finger cell on the obstacle.
/// assert_eq!(c, Region::rect(10, 5, 3, 2, 6, 3));
/// assert_eq!(stats.run_pairs, 1);
/// ```
#[derive(Debug, Clone)]
pub struct CspaceSlice {
    width: u32,
    height: u32,
    words: usize,
    bits: Vec<u64>,
    row_full: Vec<bool>,
    full_rows: u32,
    stats: CspaceStats,
}

impl CspaceSlice {
    /// An empty slice of a `width × height` grid (sides clamped to [`MAX_SIDE`](crate::MAX_SIDE)).
    pub fn new(width: u32, height: u32) -> CspaceSlice {
        let e = Region::empty(width, height);
        let (width, height) = (e.width(), e.height());
        // One spare word per row lets `set_bits` write any run of <= 64 cells as two words.
        let words = (width as usize) / 64 + 1;
        CspaceSlice {
            width,
            height,
            words,
            bits: vec![0; words * height as usize],
            row_full: vec![false; height as usize],
            full_rows: 0,
            stats: CspaceStats::default(),
        }
    }

    /// Empties the slice, keeping its buffers.
    pub fn clear(&mut self) {
        self.bits.fill(0);
        self.row_full.fill(false);
        self.full_rows = 0;
        self.stats = CspaceStats::default();
    }

    /// Grid width.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Grid height.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// True when every cell is forbidden (further additions are skipped).
    pub fn is_full(&self) -> bool {
        self.full_rows == self.height
    }

    /// Counters so far.
    pub fn stats(&self) -> CspaceStats {
        self.stats
    }

    /// Adds the C-space obstacle of `shape` among `obstacles` (see the type's docs).
    pub fn add_obstacle(&mut self, obstacles: &Region, shape: &Shape) {
        if self.is_full() {
            self.stats.adds_skipped_full += 1;
            return;
        }
        if obstacles.is_empty() || shape.is_empty() {
            return;
        }
        let width = self.width as i32;
        let words = self.words;
        let oh = obstacles.height() as i32;
        let srows: Vec<(i32, &[Run])> = shape.rows().filter(|r| !r.1.is_empty()).collect();
        let (sy_lo, sy_hi) = match (srows.first(), srows.last()) {
            (Some(a), Some(b)) => (a.0, b.0),
            _ => return,
        };
        let mut pairs = 0u64;
        let h = self.height as i32;
        // Obstacle rows that reach some output row: yo - dy in 0..h for some shape row dy.
        let yo_lo = sy_lo.max(0);
        let yo_hi = (h - 1 + sy_hi).min(oh - 1);
        // Outer loop over obstacle rows, inner over shape rows: consecutive interval writes go
        // to different output rows, so they do not wait on each other.
        for yo in yo_lo..=yo_hi {
            let orow = obstacles.row(yo);
            if orow.is_empty() {
                continue;
            }
            for &(dy, sruns) in &srows {
                let y = yo - dy;
                if y < 0 || y >= h {
                    continue;
                }
                let yi = y as usize;
                if self.row_full[yi] {
                    self.stats.rows_skipped_full += 1;
                    continue;
                }
                let row = &mut self.bits[yi * words..(yi + 1) * words];
                for s in sruns {
                    let (lo_off, hi_off) = (1 - s.end, -s.start);
                    for o in orow {
                        let lo = (o.start + lo_off).max(0);
                        let hi = (o.end + hi_off).min(width);
                        if hi > lo {
                            set_bits(row, lo as usize, hi as usize);
                            if lo == 0 && hi == width && !self.row_full[yi] {
                                self.row_full[yi] = true;
                                self.full_rows += 1;
                            }
                        }
                    }
                }
                pairs += (orow.len() * sruns.len()) as u64;
            }
        }
        // Rows filled by several intervals together.
        for (yi, full) in self.row_full.iter_mut().enumerate() {
            if !*full && row_is_full(&self.bits[yi * words..(yi + 1) * words], self.width) {
                *full = true;
                self.full_rows += 1;
            }
        }
        self.stats.run_pairs += pairs;
    }

    /// Marks every cell of `region` as forbidden (e.g. constraints from other sources).
    pub fn add_region(&mut self, region: &Region) {
        let width = self.width as i32;
        for y in 0..self.height.min(region.height()) as i32 {
            let yi = y as usize;
            if self.row_full[yi] {
                continue;
            }
            let row = &mut self.bits[yi * self.words..(yi + 1) * self.words];
            for r in region.row(y) {
                let (lo, hi) = (r.start.max(0), r.end.min(width));
                if hi > lo {
                    set_bits(row, lo as usize, hi as usize);
                }
            }
            if row_is_full(row, self.width) {
                self.row_full[yi] = true;
                self.full_rows += 1;
            }
        }
    }

    /// The slice as a region.
    pub fn finish(self) -> Region {
        self.finish_with_stats().0
    }

    /// The slice as a region, with the counters (including `output_runs`).
    pub fn finish_with_stats(self) -> (Region, CspaceStats) {
        let mut s = self;
        let r = s.to_region();
        s.stats.output_runs = r.run_count() as u64;
        (r, s.stats)
    }

    /// The current contents as a region (the slice stays usable).
    pub fn to_region(&self) -> Region {
        let mut w = RowWriter::new(self.width, self.height);
        for y in 0..self.height as usize {
            if self.row_full[y] {
                w.push_sorted(0, self.width as i32);
            } else {
                bits_to_runs(&self.bits[y * self.words..(y + 1) * self.words], &mut w);
            }
            w.end_row();
        }
        w.finish()
    }
}

/// The C-space obstacle of `shape` among `obstacles`, on the obstacle region's grid: cell `p` is
/// set iff some shape cell `q` has an obstacle at `p + q` (cells `p + q` outside the grid count
/// as free). See [`CspaceSlice`] for the algorithm and for accumulating several pairs.
///
/// ```
/// use handey_scanline::{cspace_obstacle, Region, Shape};
/// let obstacles = Region::rect(8, 8, 3, 3, 5, 5);
/// let (c, stats) = cspace_obstacle(&obstacles, &Shape::disk(1.0));
/// assert_eq!(c.area(), 4 + 4 * 2); // the 2x2 block grown by a plus sign
/// assert!(stats.run_pairs > 0 && stats.output_runs == 4);
/// ```
pub fn cspace_obstacle(obstacles: &Region, shape: &Shape) -> (Region, CspaceStats) {
    let mut s = CspaceSlice::new(obstacles.width(), obstacles.height());
    s.add_obstacle(obstacles, shape);
    s.finish_with_stats()
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn full_slice_reported_and_skipped() {
        let o = Region::full(5, 5);
        let mut s = CspaceSlice::new(5, 5);
        s.add_obstacle(&o, &Shape::disk(0.0));
        assert!(s.is_full());
        s.add_obstacle(&o, &Shape::disk(3.0));
        assert_eq!(s.stats().adds_skipped_full, 1);
        assert!(s.finish().is_full());
    }

    #[test]
    fn outside_counts_free_and_big_shapes() {
        // Shape far larger than the frame: every placement overlaps the single obstacle cell.
        let o = Region::rect(4, 4, 1, 1, 2, 2);
        let big = Shape::from_offsets(
            &(-10..10)
                .flat_map(|x| (-10..10).map(move |y| (x, y)))
                .collect::<Vec<_>>(),
        );
        assert!(cspace_obstacle(&o, &big).0.is_full());
        // Shape whose only cell is far away: lands outside the grid everywhere: free.
        let far = Shape::from_offsets(&[(100, 0)]);
        assert!(cspace_obstacle(&o, &far).0.is_empty());
        assert!(cspace_obstacle(&Region::empty(4, 4), &big).0.is_empty());
        assert!(cspace_obstacle(&o, &Shape::empty()).0.is_empty());
    }
}
