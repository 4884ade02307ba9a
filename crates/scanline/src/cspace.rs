//! C-space obstacles of a translating [`Shape`] among obstacle [`Region`]s, computed from runs.

use crate::bits::{bit_row_edges, row_is_full, set_bits, set_bits_wide};
use crate::chains::{Chains, I16_REACH, Lane, PAD, chain_pair};
use crate::{Region, Run, Shape};

/// Work counters of a C-space computation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct CspaceStats {
    /// Number of (obstacle run, shape run) pairs: all pairs of every (obstacle chain, shape
    /// chain) pair that reaches the slice (each is one Figure 13 interval, taken into its chain
    /// pair's min and max; see [`CspaceSlice`]).
    pub run_pairs: u64,
    /// Number of runs in the output region (set by `finish`).
    pub output_runs: u64,
    /// Output rows skipped by `add_obstacle` calls because they were already full when the call
    /// began (summed over calls).
    pub rows_skipped_full: u64,
    /// Number of `add_obstacle` calls skipped entirely because the slice was full.
    pub adds_skipped_full: u64,
    /// Number of merged intervals (one per obstacle chain, shape chain and output row, non-empty
    /// after clipping) OR-ed into the slice's bit rows; at most `run_pairs`.
    pub intervals: u64,
}

impl std::ops::AddAssign for CspaceStats {
    fn add_assign(&mut self, o: CspaceStats) {
        self.run_pairs += o.run_pairs;
        self.output_runs += o.output_runs;
        self.rows_skipped_full += o.rows_skipped_full;
        self.adds_skipped_full += o.adds_skipped_full;
        self.intervals += o.intervals;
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
/// i.e. the run `[a − d + 1, b − c)`. Both the obstacle rows and the shape rows are first cut
/// into *chains* (one run per row over consecutive rows, consecutive runs overlapping; the
/// obstacle's may also touch diagonally). For one obstacle chain and one shape chain, the pairs
/// landing in one output row come from consecutive rows of both chains, and their intervals
/// overlap or touch one another, so their union is the single interval
/// `[min(a − d) + 1, max(b − c))`: each (obstacle chain, shape chain, output row) costs a min
/// and a max per run pair and one write into the slice's bit rows (one `u64` per 64 cells).
/// The result is exactly the union of the per-pair intervals. `finish` turns the bit rows back
/// into runs. Rows already full are skipped, and an `add_obstacle` on a full slice returns at
/// once.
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
    /// Per-row scratch difference array, `width + 1` entries rounded up to a multiple of
    /// [`SWEEP_BLOCK`] (allocated on first use); all zero between rows.
    diff: Vec<i32>,
    /// Which merge to use (by width, see [`DIFF_MIN_WIDTH`]).
    use_diff: bool,
    /// Merge through obstacle/shape chains (see [`crate::chains`]).
    use_chains: bool,
    /// Use the obstacle chains cached in the obstacle region (else rebuild them per call).
    cached_chains: bool,
    /// Scratch chains of the obstacle region and of the shape.
    ochains: Chains,
    schains: Chains,
    /// Scratch per-output-row interval ends of one chain pair.
    lo: Vec<i32>,
    hi: Vec<i32>,
    lo16: Vec<i16>,
    hi16: Vec<i16>,
}

/// Grids at least this wide merge through the difference array (measured crossover).
const DIFF_MIN_WIDTH: u32 = 768;

/// Block length of the difference-array sweep (blocks of zeros are skipped).
const SWEEP_BLOCK: usize = 16;

/// Turns the difference array `diff` (entries `0..=width` used) into runs OR-ed into the bit row,
/// and zeroes it again. Blocks of zeros are skipped.
fn sweep_diff(diff: &mut [i32], width: usize, row: &mut [u64]) {
    let mut sum = 0i32;
    let mut start = 0usize;
    for (b, block) in diff.chunks_exact_mut(SWEEP_BLOCK).enumerate() {
        if block.iter().all(|&v| v == 0) {
            continue;
        }
        for (k, v) in block.iter_mut().enumerate() {
            if *v != 0 {
                let x = b * SWEEP_BLOCK + k;
                let next = sum + *v;
                if sum == 0 && next > 0 {
                    start = x;
                } else if sum > 0 && next == 0 && x > start {
                    set_bits(row, start, x.min(width));
                }
                sum = next;
                *v = 0;
            }
        }
    }
}

impl CspaceSlice {
    /// An empty slice of a `width × height` grid (sides clamped to [`MAX_SIDE`](crate::MAX_SIDE)).
    pub fn new(width: u32, height: u32) -> CspaceSlice {
        let e = Region::empty(width, height);
        let (width, height) = (e.width(), e.height());
        // Two spare words per row let `set_bits_wide` write any run over <= 3 words at once.
        let words = (width as usize) / 64 + 3;
        CspaceSlice {
            width,
            height,
            words,
            bits: vec![0; words * height as usize],
            row_full: vec![false; height as usize],
            full_rows: 0,
            stats: CspaceStats::default(),
            diff: Vec::new(),
            use_diff: width >= DIFF_MIN_WIDTH,
            use_chains: true,
            cached_chains: true,
            ochains: Chains::default(),
            schains: Chains::default(),
            lo: Vec::new(),
            hi: Vec::new(),
            lo16: Vec::new(),
            hi16: Vec::new(),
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
        let srows: Vec<(i32, &[Run])> = shape.rows().filter(|r| !r.1.is_empty()).collect();
        let (sy_lo, sy_hi) = match (srows.first(), srows.last()) {
            (Some(a), Some(b)) => (a.0, b.0),
            _ => return,
        };
        // Rows full before this call are skipped by both merges (and counted once here).
        let oh = obstacles.height() as i32;
        let already_full = (0..self.height as i32)
            .filter(|&y| self.row_full[y as usize] && y + sy_hi >= 0 && y + sy_lo < oh)
            .count();
        self.stats.rows_skipped_full += already_full as u64;
        let pairs = if self.use_chains {
            self.add_chains(obstacles, &srows)
        } else if self.use_diff {
            self.add_rows_diff(obstacles, &srows, (sy_lo, sy_hi))
        } else {
            self.add_rows_bits(obstacles, &srows, (sy_lo, sy_hi))
        };
        self.stats.run_pairs += pairs;
    }

    /// Merge per (obstacle chain, shape chain, output row): one interval from a min and a max
    /// over the run pairs (exact, see [`crate::chains`]).
    fn add_chains(&mut self, obstacles: &Region, srows: &[(i32, &[Run])]) -> u64 {
        let oh = obstacles.height() as i32;
        // Every value of the loops is a run end minus a shape offset (plus one): i16 lanes
        // when all of them fit with room to spare. Obstacle runs lie in 0..width.
        let reach = srows
            .iter()
            .flat_map(|r| r.1)
            .map(|r| r.start.unsigned_abs().max(r.end.unsigned_abs()))
            .max()
            .unwrap_or(0)
            .max(obstacles.width());
        let narrow = i64::from(reach) < I16_REACH;
        // Narrow: the obstacle chains cached in the region (built on first use), else built here.
        let cached = narrow && self.cached_chains;
        if !cached {
            self.ochains
                .build((0..oh).map(|y| (y, obstacles.row(y))), 1, narrow);
        }
        self.schains.build(srows.iter().copied(), 0, narrow);
        self.schains.reverse(narrow);
        let mut out = Out {
            bits: &mut self.bits,
            row_full: &self.row_full,
            words: self.words,
            width: self.width as i32,
            height: i64::from(self.height),
            intervals: 0,
        };
        let o = if cached {
            obstacles.obstacle_chains()
        } else {
            &self.ochains
        };
        let s = &self.schains;
        let pairs = if narrow {
            merge_chains(
                o,
                (&o.lo16, &o.hi16),
                s,
                (&s.lo16, &s.hi16),
                (&s.lo16_rev, &s.hi16_rev),
                (&mut self.lo16, &mut self.hi16),
                &mut out,
            )
        } else {
            merge_chains(
                o,
                (&o.lo, &o.hi),
                s,
                (&s.lo, &s.hi),
                (&s.lo_rev, &s.hi_rev),
                (&mut self.lo, &mut self.hi),
                &mut out,
            )
        };
        self.stats.intervals += out.intervals;
        self.mark_full_rows();
        pairs
    }

    /// Marks the rows that several intervals filled together (each write only checks its own).
    fn mark_full_rows(&mut self) {
        let words = self.words;
        for (yi, full) in self.row_full.iter_mut().enumerate() {
            if !*full && row_is_full(&self.bits[yi * words..(yi + 1) * words], self.width) {
                *full = true;
                self.full_rows += 1;
            }
        }
    }

    /// Merge by OR-ing every interval straight into the bit rows (obstacle-row-major, so consecutive
    /// writes go to different rows); fastest on narrow grids.
    fn add_rows_bits(
        &mut self,
        obstacles: &Region,
        srows: &[(i32, &[Run])],
        (sy_lo, sy_hi): (i32, i32),
    ) -> u64 {
        let width = self.width as i32;
        let words = self.words;
        let oh = obstacles.height() as i32;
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
            for &(dy, sruns) in srows {
                let y = yo - dy;
                if y < 0 || y >= h {
                    continue;
                }
                let yi = y as usize;
                if self.row_full[yi] {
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
        self.mark_full_rows();
        pairs
    }

    /// Merge per output row in the difference array, then OR the union into the bit row; fastest
    /// on wide grids, where intervals span many words.
    fn add_rows_diff(
        &mut self,
        obstacles: &Region,
        srows: &[(i32, &[Run])],
        (sy_lo, sy_hi): (i32, i32),
    ) -> u64 {
        let width = self.width as i32;
        let words = self.words;
        let oh = obstacles.height() as i32;
        let mut pairs = 0u64;
        let h = self.height as i32;
        let w = width as usize;
        // Allocated on first use (only this merge needs it).
        let diff_len = (width as usize + 1).div_ceil(SWEEP_BLOCK) * SWEEP_BLOCK;
        if self.diff.len() < diff_len {
            self.diff.resize(diff_len, 0);
        }
        let diff = &mut self.diff;
        for y in 0..h {
            // Shape rows whose obstacle row y + dy exists.
            if y + sy_hi < 0 || y + sy_lo >= oh {
                continue;
            }
            let yi = y as usize;
            if self.row_full[yi] {
                continue;
            }
            // Difference array of interval counts over 0..=width: +1 at each forbidden run's
            // start, -1 at its end. Empty intervals get both at one index and cancel, so the
            // inner loop has no branch.
            let mut touched = false;
            for &(dy, sruns) in srows {
                let orow = obstacles.row(y + dy);
                if orow.is_empty() {
                    continue;
                }
                touched = true;
                for s in sruns {
                    let (lo_off, hi_off) = (1 - s.end, -s.start);
                    for o in orow {
                        let lo = (o.start + lo_off).clamp(0, width);
                        let hi = (o.end + hi_off).clamp(lo, width);
                        diff[lo as usize] += 1;
                        diff[hi as usize] -= 1;
                    }
                }
                pairs += (orow.len() * sruns.len()) as u64;
            }
            if !touched {
                continue;
            }
            let row = &mut self.bits[yi * words..(yi + 1) * words];
            sweep_diff(&mut diff[..], w, row);
            if row_is_full(row, self.width) {
                self.row_full[yi] = true;
                self.full_rows += 1;
            }
        }
        pairs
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
        // Run ends, start after end, row after row (two runs per row before the buffer grows).
        let mut edges = Vec::with_capacity(4 * self.height as usize);
        let mut offsets = Vec::with_capacity(self.height as usize + 1);
        offsets.push(0u32);
        let used = self.width as usize / 64 + 1;
        for y in 0..self.height as usize {
            if self.row_full[y] {
                edges.extend([0, self.width as i32]);
            } else {
                // Bits past the width are clear, so the words up to the one holding bit
                // `width` give whole runs.
                let row = &self.bits[y * self.words..(y + 1) * self.words];
                bit_row_edges(&row[..used], &mut edges);
            }
            offsets.push((edges.len() / 2) as u32);
        }
        let runs = edges
            .chunks_exact(2)
            .map(|e| Run::new(e[0], e[1]))
            .collect();
        // Runs from bit rows are sorted, inside the grid and separated by clear cells.
        Region::from_parts(self.width, self.height, offsets, runs)
    }
}

/// The bit rows being written by [`merge_chains`].
struct Out<'a> {
    bits: &'a mut [u64],
    row_full: &'a [bool],
    words: usize,
    width: i32,
    height: i64,
    intervals: u64,
}

/// Every (obstacle chain, shape chain) pair: per output row, the merged interval of its run
/// pairs OR-ed into the bit rows (full rows skipped). Returns the number of run pairs.
fn merge_chains<T: Lane>(
    o: &Chains,
    (oa, ob): (&[T], &[T]),
    s: &Chains,
    (sc, sd): (&[T], &[T]),
    (sc_rev, sd_rev): (&[T], &[T]),
    (lo, hi): (&mut Vec<T>, &mut Vec<T>),
    out: &mut Out<'_>,
) -> u64 {
    let mut pairs = 0u64;
    let (h, width, words) = (out.height, out.width, out.words);
    for p in &o.chains {
        let pr = (p.padded(oa), p.padded(ob), p.len as usize);
        for q in &s.chains {
            let qr = (q.of(sc), q.of(sd));
            let qr_rev = (q.padded(sc_rev), q.padded(sd_rev));
            let (np, nq) = (i64::from(p.len), i64::from(q.len));
            // Output row of index t: y = ymin + t.
            let ymin = i64::from(p.y0) - i64::from(q.y0) - (nq - 1);
            let t_lo = (-ymin).max(0);
            let t_hi = (np + nq - 1).min(h - ymin);
            if t_hi <= t_lo {
                continue;
            }
            let n = (np + nq - 1) as usize + PAD;
            if lo.len() < n {
                lo.resize(n, T::MAX);
                hi.resize(n, T::MIN);
            }
            let (t_lo, t_hi) = (t_lo as usize, t_hi as usize);
            pairs += chain_pair(pr, qr, qr_rev, (t_lo, t_hi), lo, hi);
            // Output rows y0 .. y0 + (t_hi - t_lo), all inside 0..h by the choice of t_lo, t_hi.
            let y0 = (ymin + t_lo as i64) as usize;
            let rows = &mut out.bits[y0 * words..(y0 + t_hi - t_lo) * words];
            let full = &out.row_full[y0..y0 + t_hi - t_lo];
            let mut intervals = 0;
            for (((row, &f), &l), &r) in rows
                .chunks_exact_mut(words)
                .zip(full)
                .zip(&lo[t_lo..t_hi])
                .zip(&hi[t_lo..t_hi])
            {
                let (l, r): (i32, i32) = (l.into(), r.into());
                let (l, r) = (l.max(0), r.min(width));
                // Rows filled here are marked by `mark_full_rows` afterwards.
                if r > l && !f {
                    intervals += 1;
                    set_bits_wide(row, l as usize, r as usize);
                }
            }
            out.intervals += intervals;
        }
    }
    pairs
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

/// [`cspace_obstacle`] through the previous merge (every run pair OR-ed into the bit rows, or a
/// difference array on wide grids), kept for same-run comparisons in the benchmarks.
#[doc(hidden)]
pub fn cspace_obstacle_per_pair(obstacles: &Region, shape: &Shape) -> (Region, CspaceStats) {
    let mut s = CspaceSlice::new(obstacles.width(), obstacles.height());
    s.use_chains = false;
    s.add_obstacle(obstacles, shape);
    s.finish_with_stats()
}

/// [`cspace_obstacle`] with the obstacle chains rebuilt instead of taken from the region's
/// cache, for the benchmarks' first-use figure.
#[doc(hidden)]
pub fn cspace_obstacle_uncached(obstacles: &Region, shape: &Shape) -> (Region, CspaceStats) {
    let mut s = CspaceSlice::new(obstacles.width(), obstacles.height());
    s.cached_chains = false;
    s.add_obstacle(obstacles, shape);
    s.finish_with_stats()
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use crate::dense::Bitmap;

    #[test]
    fn both_merges_agree() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = move |n: u64| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x % n) as i64
        };
        for (w, h) in [(1u32, 1u32), (13, 9), (64, 20), (200, 30), (129, 7)] {
            let mut b = crate::RegionBuilder::new(w, h);
            for _ in 0..80 {
                let (j, s) = (rnd(u64::from(h)), rnd(u64::from(w) + 10) - 5);
                b.push(j, s, s + rnd(90));
            }
            let o = b.build();
            let cells: Vec<(i32, i32)> = (0..25)
                .map(|_| (rnd(41) as i32 - 20, rnd(21) as i32 - 10))
                .collect();
            let shape = Shape::from_offsets(&cells);
            let run = |diff: bool, chains: bool| {
                let mut s = CspaceSlice::new(w, h);
                s.use_diff = diff;
                s.use_chains = chains;
                s.add_obstacle(&o, &shape);
                s.add_obstacle(&o, &Shape::disk(2.0));
                s.finish_with_stats()
            };
            // (Pair counts may differ: the direct merge notices rows filled by a single interval
            // earlier and skips the rest of them.)
            let (a, sa) = run(false, false);
            let (b, sb) = run(true, false);
            let (c, sc) = run(false, true);
            assert_eq!(a, b, "{w}x{h}");
            assert_eq!(a, c, "{w}x{h}");
            // The cached obstacle chains (built by the calls above) and rebuilt ones agree.
            for sh in [&shape, &Shape::disk(2.0)] {
                assert_eq!(cspace_obstacle(&o, sh), cspace_obstacle_uncached(&o, sh));
                assert_eq!(cspace_obstacle(&o, sh), cspace_obstacle(&o.clone(), sh));
            }
            assert!(sa.run_pairs > 0 && sb.run_pairs > 0 && sc.run_pairs > 0);
            assert!(sc.intervals > 0 && sc.intervals <= sc.run_pairs);
            assert_eq!(
                Bitmap::from_region(&a),
                Bitmap::from_region(&o)
                    .cspace(&shape)
                    .union(&Bitmap::from_region(&o).dilate_disk(2.0))
            );
        }
    }

    #[test]
    fn long_chains_match_dense() {
        // Chains of up to 100 rows (both the block and the long-chain loops run), slanted and
        // ragged, with diagonal contacts, against the dense reference and the per-pair merge.
        let (w, h) = (90u32, 100u32);
        let mut b = crate::RegionBuilder::new(w, h);
        for j in 0..i64::from(h) {
            b.push(j, j / 2 + 5, j / 2 + 12 + j % 7);
            b.push(j, 80 - j * 3 / 4, 84 - j * 3 / 4 + (j % 3));
            if j % 11 < 6 {
                b.push(j, 40 + (j % 5) * 3, 45 + (j % 5) * 3);
            }
        }
        let o = b.build();
        let bar: Vec<(i32, i32)> = (-30..30)
            .flat_map(|t: i32| (0..3).map(move |k| (t * 2 / 3 + k, t)))
            .collect();
        for shape in [
            Shape::disk(18.0),
            Shape::from_offsets(&bar),
            Shape::disk(3.0),
        ] {
            let (c, st) = cspace_obstacle(&o, &shape);
            assert_eq!(
                Bitmap::from_region(&c),
                Bitmap::from_region(&o).cspace(&shape)
            );
            assert_eq!(c, cspace_obstacle_per_pair(&o, &shape).0);
            assert!(st.intervals > 0 && !c.is_full());
        }
    }

    #[test]
    fn i32_lanes_for_far_offsets() {
        // A far shape cell (beyond I16_REACH) switches the loops to i32 lanes; it lands outside
        // the grid everywhere, so the result equals the dense reference of the whole shape.
        let mut b = crate::RegionBuilder::new(40, 30);
        for j in 0..30i64 {
            b.push(j, (j * 7) % 23, (j * 7) % 23 + 1 + j % 9);
        }
        let o = b.build();
        let mut cells: Vec<(i32, i32)> = (-4..5).flat_map(|x| [(x, x / 2), (x, -1)]).collect();
        for far in [(9000, 2), (-9000, 0), (3, 9000)] {
            cells.push(far);
            let shape = Shape::from_offsets(&cells);
            let (c, st) = cspace_obstacle(&o, &shape);
            assert_eq!(
                Bitmap::from_region(&c),
                Bitmap::from_region(&o).cspace(&shape)
            );
            assert!(!c.is_empty() && st.intervals > 0);
        }
    }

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
