//! The word-parallel bitmap baseline: 64 cells per `u64`, the C-space obstacle as shifted ORs
//! of whole rows, horizontal runs by a doubling table built once per obstacle set.

use handey_scanline::{Region, RegionBuilder, Shape};

/// The obstacle bitmap with its doubling table: level `k` holds, at cell `x`, the OR of the
/// obstacle cells `x .. x + 2^k`. A shape run `[c, d)` of length `L` (`2^k <= L < 2^(k+1)`)
/// then forbids, in its output row, `level_k(x + c) | level_k(x + d − 2^k)`: two shifted word
/// ORs per output word whatever `L`. Rows carry `pad` zero words on both sides so that every
/// shift reads inside the row (cells outside the grid are free).
pub struct WordBitmap {
    width: usize,
    height: usize,
    /// Output words per row.
    words: usize,
    /// Zero words on each side of a stored row.
    pad: usize,
    /// Stored row length: `pad + words + pad + 1`.
    stride: usize,
    /// `levels[k]`: `height` rows of `stride` words.
    levels: Vec<Vec<u64>>,
}

/// Bits `s ..` of a padded row (`s >= 0`), word `w`: a funnel shift of two words (the
/// `<< 1 << (63 − sh)` form is zero for `sh = 0` without a branch).
#[inline(always)]
fn shifted(row: &[u64], s: usize, w: usize) -> u64 {
    let (q, sh) = (s / 64 + w, s % 64);
    (row[q] >> sh) | ((row[q + 1] << 1) << (63 - sh))
}

impl WordBitmap {
    /// `reach`: largest |dx| of any shape offset to be used; `max_run`: longest shape run.
    pub fn new(obstacles: &Region, reach: usize, max_run: usize) -> WordBitmap {
        let (width, height) = (obstacles.width() as usize, obstacles.height() as usize);
        let words = width.div_ceil(64).max(1);
        let pad = reach.div_ceil(64) + 1;
        let stride = pad + words + pad + 1;
        let mut base = vec![0u64; height * stride];
        for (j, s, e) in obstacles.runs() {
            let row = &mut base[j as usize * stride..(j as usize + 1) * stride];
            for i in s as usize..e as usize {
                let b = 64 * pad + i;
                row[b / 64] |= 1 << (b % 64);
            }
        }
        let mut levels = vec![base];
        let mut len = 1;
        while 2 * len <= max_run.max(1) {
            // level k+1 (x) = level k (x) | level k (x + len).
            let prev = &levels[levels.len() - 1];
            let mut next = vec![0u64; height * stride];
            for y in 0..height {
                let src = &prev[y * stride..(y + 1) * stride];
                let dst = &mut next[y * stride..(y + 1) * stride];
                // Words past the row are zero.
                let at = |q: usize| src.get(q).copied().unwrap_or(0);
                for (w, d) in dst.iter_mut().enumerate() {
                    let (q, sh) = (w + len / 64, len % 64);
                    *d = src[w] | (at(q) >> sh) | ((at(q + 1) << 1) << (63 - sh));
                }
            }
            levels.push(next);
            len *= 2;
        }
        WordBitmap {
            width,
            height,
            words,
            pad,
            stride,
            levels,
        }
    }

    /// Words per output row.
    pub fn words(&self) -> usize {
        self.words
    }

    /// The C-space obstacle of `shape` as bit rows (`words()` per row, cells past the width
    /// clear) in `out`: cell `p` set iff some shape cell `q` has an obstacle at `p + q`.
    pub fn slice_into(&self, shape: &Shape, out: &mut Vec<u64>) {
        let (w_n, stride) = (self.words, self.stride);
        out.clear();
        out.resize(self.height * w_n, 0);
        // Shape runs as (dy, shift of the first read, shift of the second read, level).
        let base = 64 * self.pad as i64;
        let mut runs: Vec<(i32, usize, usize, usize)> = Vec::new();
        for (dy, row) in shape.rows() {
            for r in row {
                let len = (r.end - r.start) as usize;
                let k = len.ilog2() as usize;
                assert!(k < self.levels.len(), "shape run longer than `max_run`");
                let s1 = (base + i64::from(r.start)) as usize;
                let s2 = (base + i64::from(r.end) - (1i64 << k)) as usize;
                runs.push((dy, s1, s2, k));
            }
        }
        let last_mask = match self.width % 64 {
            0 => !0u64,
            r => (1u64 << r) - 1,
        };
        // Run by run over all output rows it reaches: the row pair (output, level) advances
        // by whole rows, the shifts stay fixed.
        let h = self.height as i64;
        for &(dy, s1, s2, k) in &runs {
            let dy = i64::from(dy);
            let (y0, y1) = ((-dy).max(0), (h - dy).min(h));
            if y1 <= y0 {
                continue;
            }
            let (y0, y1) = (y0 as usize, y1 as usize);
            let yo0 = (y0 as i64 + dy) as usize;
            let level = &self.levels[k][yo0 * stride..(yo0 + y1 - y0) * stride];
            for (acc, row) in out[y0 * w_n..y1 * w_n]
                .chunks_exact_mut(w_n)
                .zip(level.chunks_exact(stride))
            {
                for (w, a) in acc.iter_mut().enumerate() {
                    *a |= shifted(row, s1, w) | shifted(row, s2, w);
                }
            }
        }
        for acc in out.chunks_exact_mut(w_n) {
            acc[w_n - 1] &= last_mask;
        }
    }

    /// Bit rows as a region (for checking).
    pub fn to_region(&self, bits: &[u64]) -> Region {
        let mut b = RegionBuilder::new(self.width as u32, self.height as u32);
        for (y, row) in bits.chunks_exact(self.words).enumerate() {
            for (w, &word) in row.iter().enumerate() {
                for i in 0..64 {
                    if word >> i & 1 == 1 {
                        b.push_cell((64 * w + i) as i64, y as i64);
                    }
                }
            }
        }
        b.build()
    }
}
