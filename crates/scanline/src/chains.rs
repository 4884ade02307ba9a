//! Chains (one run per row, consecutive rows overlapping) and their exact run-pair union.
//!
//! A set of rows of runs is cut into *chains*: pieces with exactly one run in each of a range
//! of consecutive rows, where consecutive runs of a chain overlap (obstacle side: or touch
//! diagonally). Every run belongs to exactly one chain, so the chains' union is the set.
//!
//! Why this helps the C-space computation (the paper's Figure 13): an obstacle run `[a, b)` in
//! row `yo` and a shape run `[c, d)` in shape row `dy` forbid `[a − d + 1, b − c)` in row
//! `y = yo − dy`. For an obstacle chain `P` and a shape chain `Q`, the pairs that land in one
//! output row `y` are `(yo, dy), (yo + 1, dy + 1), …`: consecutive rows of both chains. With
//! `g = a' − b` (gap between consecutive obstacle runs, `<= 0` in a chain) and
//! `g' = c − d'` (`<= −1` in a shape chain), the intervals of two such consecutive pairs satisfy
//! `lo' <= hi` and `lo <= hi'` (each condition is `g + g' <= −1`), so their union is one
//! interval; by induction the union over the whole row is
//! `[min(a − d) + 1, max(b − c))`. So each (obstacle chain, shape chain, output row) gives one
//! merged interval computed with a min and a max per run pair, instead of one bit-row write per
//! run pair; the result is exactly the union of the Figure 13 intervals.

use crate::Run;

/// Integer lane type of the min/max loops: `i16` where every value fits (twice the SIMD lanes
/// and native min/max on baseline x86-64), `i32` otherwise.
pub(crate) trait Lane: Copy + Ord + std::ops::Sub<Output = Self> + Into<i32> {
    /// Identity of `min`.
    const MAX: Self;
    /// Identity of `max`.
    const MIN: Self;
    /// One.
    const ONE: Self;
    /// From `i32` (the caller has checked that the value fits).
    fn from_i32(v: i32) -> Self;
}

impl Lane for i16 {
    const MAX: i16 = i16::MAX;
    const MIN: i16 = i16::MIN;
    const ONE: i16 = 1;
    fn from_i32(v: i32) -> i16 {
        v as i16
    }
}

impl Lane for i32 {
    const MAX: i32 = i32::MAX;
    const MIN: i32 = i32::MIN;
    const ONE: i32 = 1;
    fn from_i32(v: i32) -> i32 {
        v
    }
}

/// Neutral entries before and after each chain; the min/max loops compute blocks of `PAD`
/// output rows and read up to `PAD − 1` rows past either end of an obstacle chain.
pub(crate) const PAD: usize = 16;

/// Obstacle chains at least this long use [`chain_pair_long`].
const LONG_CHAIN: usize = 2 * PAD;

/// Largest magnitude of run ends and shape offsets handled with `i16` lanes.
pub(crate) const I16_REACH: i64 = 8000;

/// One chain: rows `y0 .. y0 + len`, its runs at `start .. start + len` of [`Chains::lo`] and
/// [`Chains::hi`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Chain {
    pub(crate) y0: i32,
    pub(crate) start: u32,
    pub(crate) len: u32,
}

/// Writes the runs of `entries` into `lo`, `hi` at their chains' cursors, the rest padding.
fn fill_layout<T: Lane>(
    entries: &[(u32, Run)],
    cursor: &mut [u32],
    len: u32,
    (pad_lo, pad_hi): (T, T),
    (lo, hi): (&mut Vec<T>, &mut Vec<T>),
) {
    lo.clear();
    lo.resize(len as usize, pad_lo);
    hi.clear();
    hi.resize(len as usize, pad_hi);
    for &(id, r) in entries {
        // `id` indexes the chains and `cursor`; cursors stay inside their chain's slots.
        let k = &mut cursor[id as usize];
        lo[*k as usize] = T::from_i32(r.start);
        hi[*k as usize] = T::from_i32(r.end);
        *k += 1;
    }
}

impl Chain {
    /// This chain's part of a per-run array.
    pub(crate) fn of<'a, T>(&self, v: &'a [T]) -> &'a [T] {
        &v[self.start as usize..(self.start + self.len) as usize]
    }

    /// This chain's part of a per-run array with the padding before and after it.
    pub(crate) fn padded<'a, T>(&self, v: &'a [T]) -> &'a [T] {
        &v[self.start as usize - PAD..self.start as usize + self.len as usize + PAD]
    }
}

/// A decomposition into chains, with reusable buffers.
#[derive(Debug, Clone, Default)]
pub(crate) struct Chains {
    pub(crate) chains: Vec<Chain>,
    /// Run starts, chain after chain, row order within a chain.
    pub(crate) lo: Vec<i32>,
    /// Run ends, same order.
    pub(crate) hi: Vec<i32>,
    /// `lo`, `hi` as `i16` (when built narrow).
    pub(crate) lo16: Vec<i16>,
    pub(crate) hi16: Vec<i16>,
    /// Scratch: (chain id, run) in scan order.
    entries: Vec<(u32, Run)>,
    active: Vec<(u32, Run)>,
    next: Vec<(u32, Run)>,
    cursor: Vec<u32>,
}

impl Chains {
    /// Rebuilds from rows given in increasing row order (`(row, runs)`, runs sorted and
    /// disjoint). Two runs of consecutive rows may chain when `a' < b + slack && a < b' + slack`:
    /// `slack = 0` requires overlap, `slack = 1` also accepts diagonal contact. With
    /// `narrow = Some(reach)` (every run end at most `reach < I16_REACH` in magnitude, and so
    /// is every offset it will be combined with) the runs go to `lo16`, `hi16`, else to `lo`,
    /// `hi`.
    pub(crate) fn build<'a>(
        &mut self,
        rows: impl Iterator<Item = (i32, &'a [Run])>,
        slack: i32,
        narrow: Option<i32>,
    ) {
        self.chains.clear();
        self.entries.clear();
        self.entries.reserve(4 * rows.size_hint().0);
        self.active.clear();
        let mut prev_y = i32::MIN;
        for (y, runs) in rows {
            if y != prev_y.wrapping_add(1) {
                self.active.clear();
            }
            prev_y = y;
            self.next.clear();
            let mut i = 0;
            for r in runs {
                // Previous-row runs wholly left of r cannot chain r or any later run.
                while i < self.active.len() && self.active[i].1.end + slack <= r.start {
                    i += 1;
                }
                let id = match self.active.get(i) {
                    Some(&(id, p)) if p.start < r.end + slack => {
                        i += 1;
                        id
                    }
                    _ => {
                        self.chains.push(Chain {
                            y0: y,
                            start: 0,
                            len: 0,
                        });
                        (self.chains.len() - 1) as u32
                    }
                };
                // `id` indexes `chains` (pushed above or carried from an earlier row).
                self.chains[id as usize].len += 1;
                self.entries.push((id, *r));
                self.next.push((id, *r));
            }
            std::mem::swap(&mut self.active, &mut self.next);
        }
        // Lay the chains out contiguously (entries are in row order, so each chain's runs stay
        // in row order).
        // PAD neutral entries before the first chain and after every chain.
        self.cursor.clear();
        let mut at = PAD as u32;
        for c in &mut self.chains {
            c.start = at;
            self.cursor.push(at);
            at += c.len + PAD as u32;
        }
        match narrow {
            // Padding `±(i16::MAX − reach − 1)`: minus any offset it stays within `i16` and
            // beyond every real value (`<= 2·reach + 1`, as reach < I16_REACH).
            Some(reach) => {
                let pad = (i32::from(i16::MAX) - reach - 1) as i16;
                fill_layout(
                    &self.entries,
                    &mut self.cursor,
                    at,
                    (pad, -pad),
                    (&mut self.lo16, &mut self.hi16),
                );
            }
            None => fill_layout(
                &self.entries,
                &mut self.cursor,
                at,
                (i32::MAX / 2, i32::MIN / 2),
                (&mut self.lo, &mut self.hi),
            ),
        }
    }

    /// The runs (starts, ends) of chain `c`.
    #[cfg(test)]
    pub(crate) fn runs(&self, c: &Chain) -> (&[i32], &[i32]) {
        (c.of(&self.lo), c.of(&self.hi))
    }
}

/// Merged intervals of obstacle chain (`a`, `b`: run starts and ends of its `np` rows `yo0 ..`,
/// with [`PAD`] neutral entries before and after: `a[PAD + k]` is row `yo0 + k`) and shape chain
/// (`c`, `d`: rows `dy0 ..`): on return, for every output row index `t` in `t_lo .. t_hi`
/// (output row `y = yo0 − dy0 − (nq − 1) + t`, `t_hi <= np + nq − 1`), `lo[t]` / `hi[t]` hold
/// `min(a − d) + 1` / `max(b − c)` over the run pairs landing in that row (unclipped); `lo`,
/// `hi` need `t_hi + PAD` entries. Returns `np · nq`.
///
/// Blocks of `PAD` consecutive rows are accumulated in registers: pair `(k, j)` lands at
/// `t = k + off` with `off = nq − 1 − j`, so for a block starting at `tb` and one `off` the
/// obstacle rows are the contiguous `k = tb − off ..`; rows outside the chain read padding.
pub(crate) fn chain_pair<T: Lane>(
    (a, b, np): (&[T], &[T], usize),
    (c, d): (&[T], &[T]),
    (t_lo, t_hi): (usize, usize),
    lo: &mut [T],
    hi: &mut [T],
) -> u64 {
    // A block of PAD rows evaluates about np + PAD offsets for all its lanes: cheap for short
    // obstacle chains, twice the pairs for long ones (measured crossover about 2 PAD).
    if np >= LONG_CHAIN {
        return chain_pair_long((a, b, np), (c, d), lo, hi);
    }
    let nq = c.len();
    let mut tb = t_lo;
    while tb < t_hi {
        // Offsets with some lane's k = tb + i - off in 0..np, i in 0..PAD.
        let off_lo = (tb + 1).saturating_sub(np);
        let off_hi = (tb + PAD - 1).min(nq - 1);
        let mut acc_l = [T::MAX; PAD];
        let mut acc_h = [T::MIN; PAD];
        for off in off_lo..=off_hi {
            let j = nq - 1 - off;
            let (dj, cj) = (d[j] - T::ONE, c[j]);
            // Index of lane 0: PAD + tb - off >= 1 (off <= tb + PAD - 1); lane PAD - 1 reads
            // at most PAD + np + PAD - 1 (off >= tb + 1 - np).
            let k0 = PAD + tb - off;
            let (xa, xb) = (&a[k0..k0 + PAD], &b[k0..k0 + PAD]);
            for i in 0..PAD {
                acc_l[i] = acc_l[i].min(xa[i] - dj);
                acc_h[i] = acc_h[i].max(xb[i] - cj);
            }
        }
        lo[tb..tb + PAD].copy_from_slice(&acc_l);
        hi[tb..tb + PAD].copy_from_slice(&acc_h);
        tb += PAD;
    }
    (np * nq) as u64
}

/// [`chain_pair`] for long obstacle chains: one pass over the obstacle chain per shape row
/// (contiguous blocks, every pair evaluated once), computing every `t < np + nq − 1`.
fn chain_pair_long<T: Lane>(
    (a, b, np): (&[T], &[T], usize),
    (c, d): (&[T], &[T]),
    lo: &mut [T],
    hi: &mut [T],
) -> u64 {
    let nq = c.len();
    // Whole blocks of PAD; entries past np are the chain's neutral padding.
    let np_pad = np.div_ceil(PAD) * PAD;
    let (a, b) = (&a[PAD..PAD + np_pad], &b[PAD..PAD + np_pad]);
    let n = nq - 1 + np_pad;
    lo[..n].fill(T::MAX);
    hi[..n].fill(T::MIN);
    // Pair (k, j) lands at t = k + nq - 1 - j.
    for (off, (&cj, &dj)) in c.iter().zip(d).rev().enumerate() {
        let dj = dj - T::ONE;
        for (l, x) in lo[off..off + np_pad]
            .chunks_exact_mut(PAD)
            .zip(a.chunks_exact(PAD))
        {
            for i in 0..PAD {
                l[i] = l[i].min(x[i] - dj);
            }
        }
        for (h, x) in hi[off..off + np_pad]
            .chunks_exact_mut(PAD)
            .zip(b.chunks_exact(PAD))
        {
            for i in 0..PAD {
                h[i] = h[i].max(x[i] - cj);
            }
        }
    }
    (np * nq) as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chains_cover_every_run_once() {
        let rows: Vec<Vec<Run>> = vec![
            vec![Run::new(0, 3), Run::new(5, 8)],
            vec![Run::new(2, 6)],
            vec![Run::new(6, 7), Run::new(9, 10)],
            vec![],
            vec![Run::new(1, 2)],
        ];
        let mut ch = Chains::default();
        ch.build(
            rows.iter().enumerate().map(|(y, r)| (y as i32, &r[..])),
            0,
            None,
        );
        let mut seen: Vec<(i32, i32, i32)> = Vec::new();
        for c in &ch.chains {
            let (lo, hi) = ch.runs(c);
            for k in 0..c.len as usize {
                seen.push((c.y0 + k as i32, lo[k], hi[k]));
                if k > 0 {
                    assert!(
                        lo[k] < hi[k - 1] && lo[k - 1] < hi[k],
                        "chained runs overlap"
                    );
                }
            }
        }
        seen.sort_unstable();
        let mut want: Vec<(i32, i32, i32)> = rows
            .iter()
            .enumerate()
            .flat_map(|(y, r)| r.iter().map(move |r| (y as i32, r.start, r.end)))
            .collect();
        want.sort_unstable();
        assert_eq!(seen, want);
        // [0,3) -> [2,6) -> (no overlap with [6,7) strictly) ; [5,8) alone; [6,7); [9,10); [1,2).
        assert_eq!(ch.chains.len(), 5);
        // With diagonal contact allowed, [2,6) continues into [6,7).
        ch.build(
            rows.iter().enumerate().map(|(y, r)| (y as i32, &r[..])),
            1,
            None,
        );
        assert_eq!(ch.chains.len(), 4);
    }
}
