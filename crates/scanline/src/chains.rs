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

/// One chain: rows `y0 .. y0 + len`, its runs at `start .. start + len` of [`Chains::lo`] and
/// [`Chains::hi`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Chain {
    pub(crate) y0: i32,
    pub(crate) start: u32,
    pub(crate) len: u32,
}

/// A decomposition into chains, with reusable buffers.
#[derive(Debug, Clone, Default)]
pub(crate) struct Chains {
    pub(crate) chains: Vec<Chain>,
    /// Run starts, chain after chain, row order within a chain.
    pub(crate) lo: Vec<i32>,
    /// Run ends, same order.
    pub(crate) hi: Vec<i32>,
    /// Scratch: (chain id, run) in scan order.
    entries: Vec<(u32, Run)>,
    active: Vec<(u32, Run)>,
    next: Vec<(u32, Run)>,
    cursor: Vec<u32>,
}

impl Chains {
    /// Rebuilds from rows given in increasing row order (`(row, runs)`, runs sorted and
    /// disjoint). Two runs of consecutive rows may chain when `a' < b + slack && a < b' + slack`:
    /// `slack = 0` requires overlap, `slack = 1` also accepts diagonal contact.
    pub(crate) fn build<'a>(&mut self, rows: impl Iterator<Item = (i32, &'a [Run])>, slack: i32) {
        self.chains.clear();
        self.entries.clear();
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
        self.cursor.clear();
        let mut at = 0u32;
        for c in &mut self.chains {
            c.start = at;
            self.cursor.push(at);
            at += c.len;
        }
        self.lo.clear();
        self.lo.resize(at as usize, 0);
        self.hi.clear();
        self.hi.resize(at as usize, 0);
        for &(id, r) in &self.entries {
            let k = &mut self.cursor[id as usize];
            self.lo[*k as usize] = r.start;
            self.hi[*k as usize] = r.end;
            *k += 1;
        }
    }

    /// The runs (starts, ends) of chain `c`.
    pub(crate) fn runs(&self, c: &Chain) -> (&[i32], &[i32]) {
        let r = c.start as usize..(c.start + c.len) as usize;
        (&self.lo[r.clone()], &self.hi[r])
    }
}

/// Merged intervals of obstacle chain (`a`, `b`: run starts and ends of rows `yo0 ..`) and shape
/// chain (`c`, `d`: rows `dy0 ..`), for the output rows with index `t` in `t_lo .. t_hi`, where
/// output row `y = yo0 − dy0 − (c.len() − 1) + t`. On return `lo[t]`/`hi[t]` hold
/// `min(a − d) + 1` / `max(b − c)` over the pairs landing in that row (unclipped). Returns the
/// number of run pairs evaluated.
pub(crate) fn chain_pair(
    (a, b): (&[i32], &[i32]),
    (c, d): (&[i32], &[i32]),
    t_lo: usize,
    t_hi: usize,
    lo: &mut [i32],
    hi: &mut [i32],
) -> u64 {
    let (np, nq) = (a.len(), c.len());
    lo[t_lo..t_hi].fill(i32::MAX);
    hi[t_lo..t_hi].fill(i32::MIN);
    let mut pairs = 0u64;
    for j in 0..nq {
        // Pair (k, j) lands at t = k + nq - 1 - j.
        let off = nq - 1 - j;
        let k0 = t_lo.saturating_sub(off);
        let k1 = t_hi.saturating_sub(off).min(np);
        if k1 <= k0 {
            continue;
        }
        let (dj, cj) = (d[j] - 1, c[j]);
        let (lo_t, hi_t) = (&mut lo[k0 + off..k1 + off], &mut hi[k0 + off..k1 + off]);
        for (l, &x) in lo_t.iter_mut().zip(&a[k0..k1]) {
            *l = (*l).min(x - dj);
        }
        for (h, &x) in hi_t.iter_mut().zip(&b[k0..k1]) {
            *h = (*h).max(x - cj);
        }
        pairs += (k1 - k0) as u64;
    }
    pairs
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
        ch.build(rows.iter().enumerate().map(|(y, r)| (y as i32, &r[..])), 0);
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
        ch.build(rows.iter().enumerate().map(|(y, r)| (y as i32, &r[..])), 1);
        assert_eq!(ch.chains.len(), 4);
    }
}
