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

use crate::{Region, Run};

/// Integer lane type of the min/max loops: `i16` where every value fits (twice the SIMD lanes
/// and native min/max on baseline x86-64), `i32` otherwise.
pub(crate) trait Lane:
    Copy + Ord + std::ops::Sub<Output = Self> + std::ops::Add<Output = Self> + Into<i32>
{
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

/// Run ends and shape offsets of magnitude below this are handled with `i16` lanes.
pub(crate) const I16_REACH: i64 = 8000;

/// Neutral padding of the `i16` layouts, `±PAD16`: a real value `v` (`|v| < I16_REACH`) plus
/// one minus the padding, or the padding minus `v` (plus one), stays within `i16`, and lies
/// beyond every real result (`|a − d + 1| <= 2 I16_REACH − 1`), so padded lanes give empty
/// intervals.
const PAD16: i16 = i16::MAX - I16_REACH as i16 - 1;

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
    /// The same layouts with every chain's runs in reverse row order (filled by
    /// [`Chains::reverse`]; same chain starts).
    pub(crate) lo_rev: Vec<i32>,
    pub(crate) hi_rev: Vec<i32>,
    pub(crate) lo16_rev: Vec<i16>,
    pub(crate) hi16_rev: Vec<i16>,
    /// Scratch: (chain id, run) in scan order.
    entries: Vec<(u32, Run)>,
    active: Vec<(u32, Run)>,
    next: Vec<(u32, Run)>,
    cursor: Vec<u32>,
}

impl Chains {
    /// Rebuilds from rows given in increasing row order (`(row, runs)`, runs sorted and
    /// disjoint). Two runs of consecutive rows may chain when `a' < b + slack && a < b' + slack`:
    /// `slack = 0` requires overlap, `slack = 1` also accepts diagonal contact. With `narrow`
    /// (every run end less than [`I16_REACH`] in magnitude, and so is every offset it will be
    /// combined with) the runs go to `lo16`, `hi16`, else to `lo`, `hi`.
    pub(crate) fn build<'a>(
        &mut self,
        rows: impl Iterator<Item = (i32, &'a [Run])>,
        slack: i32,
        narrow: bool,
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
            true => fill_layout(
                &self.entries,
                &mut self.cursor,
                at,
                (PAD16, -PAD16),
                (&mut self.lo16, &mut self.hi16),
            ),
            false => fill_layout(
                &self.entries,
                &mut self.cursor,
                at,
                (i32::MAX / 2, i32::MIN / 2),
                (&mut self.lo, &mut self.hi),
            ),
        }
    }

    /// The obstacle chains of a region (diagonal contact allowed), `i16` layout; the region's
    /// width must be below [`I16_REACH`]. Scratch buffers are left empty.
    pub(crate) fn for_obstacles(region: &Region) -> Chains {
        let mut c = Chains::default();
        c.build(
            (0..region.height() as i32).map(|y| (y, region.row(y))),
            1,
            true,
        );
        c.entries = Vec::new();
        c.active = Vec::new();
        c.next = Vec::new();
        c.cursor = Vec::new();
        c
    }

    /// Fills the reversed layouts (`lo_rev`, …) of the layout built last (`narrow` as given to
    /// [`Chains::build`]).
    pub(crate) fn reverse(&mut self, narrow: bool) {
        fn rev<T: Copy>(chains: &[Chain], src: &[T], dst: &mut Vec<T>) {
            dst.clear();
            dst.extend_from_slice(src);
            for c in chains {
                dst[c.start as usize..(c.start + c.len) as usize].reverse();
            }
        }
        if narrow {
            rev(&self.chains, &self.lo16, &mut self.lo16_rev);
            rev(&self.chains, &self.hi16, &mut self.hi16_rev);
        } else {
            rev(&self.chains, &self.lo, &mut self.lo_rev);
            rev(&self.chains, &self.hi, &mut self.hi_rev);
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
    (cr, dr): (&[T], &[T]),
    (t_lo, t_hi): (usize, usize),
    lo: &mut [T],
    hi: &mut [T],
) -> u64 {
    let nq = c.len();
    // Per block of PAD rows the loop below runs over min(nq, np + PAD − 1) shape rows, the one
    // over obstacle rows over min(np, nq + PAD − 1): take the shorter chain outside.
    if np < nq {
        return chain_pair_by_obstacle_row((a, b, np), (cr, dr, nq), (t_lo, t_hi), lo, hi);
    }
    if np >= LONG_CHAIN {
        return chain_pair_long((a, b, np), (c, d), lo, hi);
    }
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

/// [`chain_pair`] with the obstacle rows in the outer loop (for obstacle chains shorter than
/// the shape chain): `cr`, `dr` are the shape chain's starts and ends in reverse row order with
/// [`PAD`] neutral entries before and after (`cr[PAD + off]` is shape row `nq − 1 − off`), so
/// the pairs `(k, ·)` landing in a block of rows `tb ..` are the contiguous offsets
/// `off = tb − k ..`; lanes outside the chain read the neutral padding.
fn chain_pair_by_obstacle_row<T: Lane>(
    (a, b, np): (&[T], &[T], usize),
    (cr, dr, nq): (&[T], &[T], usize),
    (t_lo, t_hi): (usize, usize),
    lo: &mut [T],
    hi: &mut [T],
) -> u64 {
    let mut tb = t_lo;
    while tb < t_hi {
        // Obstacle rows with some lane's off = tb + i - k in 0..nq, i in 0..PAD.
        let k_lo = (tb + 1).saturating_sub(nq);
        let k_hi = (tb + PAD - 1).min(np - 1);
        let mut acc_l = [T::MAX; PAD];
        let mut acc_h = [T::MIN; PAD];
        for k in k_lo..=k_hi {
            let (ak, bk) = (a[PAD + k] + T::ONE, b[PAD + k]);
            // Lane 0 reads PAD + tb - k >= 1 (k <= tb + PAD - 1); lane PAD - 1 reads at most
            // 2 PAD + nq - 2 (k >= tb + 1 - nq).
            let s0 = PAD + tb - k;
            let (Ok(xd), Ok(xc)) = (
                <&[T; PAD]>::try_from(&dr[s0..s0 + PAD]),
                <&[T; PAD]>::try_from(&cr[s0..s0 + PAD]),
            ) else {
                continue; // unreachable: both slices have PAD entries
            };
            for i in 0..PAD {
                acc_l[i] = acc_l[i].min(ak - xd[i]);
            }
            for i in 0..PAD {
                acc_h[i] = acc_h[i].max(bk - xc[i]);
            }
        }
        lo[tb..tb + PAD].copy_from_slice(&acc_l);
        hi[tb..tb + PAD].copy_from_slice(&acc_h);
        tb += PAD;
    }
    (np * nq) as u64
}

/// `acc[i] = min(acc[i], x[i] − v)` over one block of [`PAD`] lanes (`acc`, `x` of `PAD`
/// entries; fixed-size arrays so that the loop is vectorised).
#[inline(always)]
fn min_lanes<T: Lane>(acc: &mut [T], x: &[T], v: T) {
    if let (Ok(acc), Ok(x)) = (<&mut [T; PAD]>::try_from(acc), <&[T; PAD]>::try_from(x)) {
        for i in 0..PAD {
            acc[i] = acc[i].min(x[i] - v);
        }
    }
}

/// `acc[i] = max(acc[i], x[i] − v)`, as [`min_lanes`].
#[inline(always)]
fn max_lanes<T: Lane>(acc: &mut [T], x: &[T], v: T) {
    if let (Ok(acc), Ok(x)) = (<&mut [T; PAD]>::try_from(acc), <&[T; PAD]>::try_from(x)) {
        for i in 0..PAD {
            acc[i] = acc[i].max(x[i] - v);
        }
    }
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
            min_lanes(l, x, dj);
        }
        for (h, x) in hi[off..off + np_pad]
            .chunks_exact_mut(PAD)
            .zip(b.chunks_exact(PAD))
        {
            max_lanes(h, x, cj);
        }
    }
    (np * nq) as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every kernel of `chain_pair` (shape chain longer, obstacle chain long, short) against
    /// the min and max over the run pairs of each output row, on random ragged chains of 1..80
    /// rows, both lane types.
    #[test]
    fn chain_pair_kernels_match_brute_force() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut rnd = move |n: i32| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x % n as u64) as i32
        };
        let rows_of = |len: usize, rnd: &mut dyn FnMut(i32) -> i32| -> Vec<Vec<Run>> {
            let mut s = rnd(40);
            (0..len)
                .map(|_| {
                    s += rnd(5) - 2;
                    vec![Run::new(s, s + 3 + rnd(9))]
                })
                .collect()
        };
        for case in 0..300 {
            let (np, nq) = (1 + rnd(80) as usize, 1 + rnd(60) as usize);
            let orows = rows_of(np, &mut rnd);
            let srows = rows_of(nq, &mut rnd);
            let narrow = case % 2 == 0;
            let (mut o, mut s) = (Chains::default(), Chains::default());
            o.build(
                orows.iter().enumerate().map(|(y, r)| (y as i32, &r[..])),
                1,
                narrow,
            );
            s.build(
                srows
                    .iter()
                    .enumerate()
                    .map(|(y, r)| (y as i32 - 7, &r[..])),
                0,
                narrow,
            );
            s.reverse(narrow);
            // Consecutive runs overlap by construction (steps of at most 2, length >= 3).
            assert_eq!((o.chains.len(), s.chains.len()), (1, 1));
            let (p, q) = (o.chains[0], s.chains[0]);
            let n = np + nq - 1;
            let (t_lo, t_hi) = (rnd(n as i32) as usize, n);
            let (lo, hi): (Vec<i32>, Vec<i32>) = if narrow {
                let mut lo = vec![i16::MAX; n + PAD];
                let mut hi = vec![i16::MIN; n + PAD];
                let pairs = chain_pair(
                    (p.padded(&o.lo16), p.padded(&o.hi16), np),
                    (q.of(&s.lo16), q.of(&s.hi16)),
                    (q.padded(&s.lo16_rev), q.padded(&s.hi16_rev)),
                    (t_lo, t_hi),
                    &mut lo,
                    &mut hi,
                );
                assert_eq!(pairs, (np * nq) as u64);
                (
                    lo.iter().map(|&v| v.into()).collect(),
                    hi.iter().map(|&v| v.into()).collect(),
                )
            } else {
                let mut lo = vec![i32::MAX; n + PAD];
                let mut hi = vec![i32::MIN; n + PAD];
                chain_pair(
                    (p.padded(&o.lo), p.padded(&o.hi), np),
                    (q.of(&s.lo), q.of(&s.hi)),
                    (q.padded(&s.lo_rev), q.padded(&s.hi_rev)),
                    (t_lo, t_hi),
                    &mut lo,
                    &mut hi,
                );
                (lo, hi)
            };
            for t in t_lo..t_hi {
                // Pairs (k, j) with k + nq - 1 - j = t.
                let (mut want_lo, mut want_hi) = (i32::MAX, i32::MIN);
                for (k, orow) in orows.iter().enumerate() {
                    let Some(j) = (k + nq - 1).checked_sub(t).filter(|&j| j < nq) else {
                        continue;
                    };
                    let (a, b) = (orow[0], srows[j][0]);
                    want_lo = want_lo.min(a.start - b.end + 1);
                    want_hi = want_hi.max(a.end - b.start);
                }
                assert_eq!(
                    (lo[t], hi[t]),
                    (want_lo, want_hi),
                    "case {case} np {np} nq {nq} t {t}"
                );
            }
        }
    }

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
            false,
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
            false,
        );
        assert_eq!(ch.chains.len(), 4);
    }
}
