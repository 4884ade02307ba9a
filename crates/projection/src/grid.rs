//! A fixed cell grid and a bit-per-cell mask with touched-cell (conservative) and cell-centre fills.

use glam::DVec2;
use handey_scanline::{Frame, Region, RegionBuilder};

/// Slack, in cells, added on every side of a conservative fill so that rounding in the last bit can
/// only ever mark one more cell, never one fewer.
const TOUCH_SLACK: f64 = 1e-9;

/// The cell grid of the grasp plane: cell `(i, j)` spans `x0 + i·h .. x0 + (i+1)·h` and likewise in
/// `y`, for `i < nx`, `j < ny` (the same convention as `handey_scanline::Frame`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Grid {
    /// Grasp-plane `u` coordinate of the grid's lower-left corner (metres).
    pub x0: f64,
    /// Grasp-plane `v` coordinate of the grid's lower-left corner (metres).
    pub y0: f64,
    /// Cell side (metres), positive.
    pub cell: f64,
    /// Number of columns.
    pub nx: usize,
    /// Number of rows.
    pub ny: usize,
}

impl Grid {
    /// The grid of a scan-line frame.
    pub fn from_frame(frame: &Frame) -> Self {
        Self {
            x0: frame.origin[0],
            y0: frame.origin[1],
            cell: frame.cell,
            nx: frame.width as usize,
            ny: frame.height as usize,
        }
    }

    /// Converts a grasp-plane point (metres) into grid units (cells, from the lower-left corner).
    #[inline]
    pub fn to_grid(self, p_grasp: DVec2) -> DVec2 {
        DVec2::new(
            (p_grasp.x - self.x0) / self.cell,
            (p_grasp.y - self.y0) / self.cell,
        )
    }
}

/// One bit per cell, row-major; rows padded to whole 64-bit words.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct CellMask {
    nx: usize,
    ny: usize,
    words_per_row: usize,
    bits: Vec<u64>,
}

impl CellMask {
    /// An empty mask of `nx × ny` cells.
    pub fn new(nx: usize, ny: usize) -> Self {
        let words_per_row = nx.div_ceil(64);
        Self {
            nx,
            ny,
            words_per_row,
            bits: vec![0; words_per_row * ny],
        }
    }

    #[cfg(test)]
    /// Number of columns.
    pub fn nx(&self) -> usize {
        self.nx
    }

    #[cfg(test)]
    /// Number of rows.
    pub fn ny(&self) -> usize {
        self.ny
    }

    #[cfg(test)]
    /// Whether cell `(i, j)` is set (false outside the grid).
    pub fn get(&self, i: usize, j: usize) -> bool {
        if i >= self.nx || j >= self.ny {
            return false;
        }
        self.bits
            .get(j * self.words_per_row + i / 64)
            .is_some_and(|w| (w >> (i % 64)) & 1 == 1)
    }

    #[cfg(test)]
    /// Number of set cells.
    pub fn count(&self) -> usize {
        self.bits.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// Sets cells `i0..=i1` of row `j`; the caller guarantees `i0 <= i1 < nx` and `j < ny`.
    fn set_span(&mut self, j: usize, i0: usize, i1: usize) {
        let row = j * self.words_per_row;
        let (w0, w1) = (i0 / 64, i1 / 64);
        let lo_mask = !0u64 << (i0 % 64);
        let hi_mask = !0u64 >> (63 - i1 % 64);
        let Some(words) = self.bits.get_mut(row + w0..=row + w1) else {
            return;
        };
        let last = words.len() - 1; // non-empty: w0 <= w1
        for (k, w) in words.iter_mut().enumerate() {
            let mut m = !0u64;
            if k == 0 {
                m &= lo_mask;
            }
            if k == last {
                m &= hi_mask;
            }
            *w |= m;
        }
    }

    /// Sets row `j`'s cells whose index lies in `[lo, hi]` (real numbers, clamped to the grid).
    fn set_clamped(&mut self, j: usize, lo: f64, hi: f64) {
        if j >= self.ny || hi < 0.0 || lo > (self.nx as f64 - 1.0) || lo > hi || self.nx == 0 {
            return;
        }
        // Both are within [0, nx - 1] after clamping, so the casts are exact and in range.
        let i0 = lo.max(0.0) as usize;
        let i1 = hi.min(self.nx as f64 - 1.0) as usize;
        if i0 <= i1 {
            self.set_span(j, i0, i1);
        }
    }

    #[cfg(test)]
    /// Sets cell `(i, j)` (ignored outside the grid).
    pub fn set_cell(&mut self, i: usize, j: usize) {
        if i < self.nx && j < self.ny {
            self.set_span(j, i, i);
        }
    }

    /// The mask as a scan-line region of the same size.
    pub fn to_region(&self) -> Region {
        // Frame sides are at most 2^20, so the sizes fit in u32.
        let mut b = RegionBuilder::new(self.nx as u32, self.ny as u32);
        let mut runs = Vec::new();
        for j in 0..self.ny {
            self.row_runs(j, &mut runs);
            for &(s, e) in &runs {
                b.push(j as i64, i64::from(s), i64::from(e));
            }
        }
        b.build()
    }

    /// The set cells of row `j` as half-open runs `[start, end)`, left to right.
    pub fn row_runs(&self, j: usize, out: &mut Vec<(u32, u32)>) {
        out.clear();
        let Some(row) = self
            .bits
            .get(j * self.words_per_row..(j + 1) * self.words_per_row)
        else {
            return;
        };
        let mut i = 0;
        while let Some(s) = next_bit(row, i, false) {
            if s >= self.nx {
                break;
            }
            // Padding bits beyond nx are never set, so a zero is always found by nx.
            let e = next_bit(row, s, true).unwrap_or(self.nx).min(self.nx);
            out.push((s as u32, e as u32));
            i = e;
        }
    }
}

/// The index of the first bit at or after `from` that is set (`zero == false`) or clear (`zero ==
/// true`), or `None` if there is none in `row`.
fn next_bit(row: &[u64], from: usize, zero: bool) -> Option<usize> {
    let mut k = from / 64;
    let word = |k: usize| row.get(k).map(|&w| if zero { !w } else { w });
    let mut w = word(k)? & (!0u64 << (from % 64));
    while w == 0 {
        k += 1;
        w = word(k)?;
    }
    Some(k * 64 + w.trailing_zeros() as usize)
}

/// `floor(x)` for `x` clamped to `[lo, hi]` (a range well inside `i64`), without a libm call.
#[inline]
fn floor_in(x: f64, lo: f64, hi: f64) -> f64 {
    let x = x.clamp(lo, hi);
    // |x| is far below 2^63, so the truncating cast is exact up to the fractional part.
    let t = x as i64 as f64;
    if t > x { t - 1.0 } else { t }
}

/// `ceil(x)` for `x` clamped to `[lo, hi]`.
#[inline]
fn ceil_in(x: f64, lo: f64, hi: f64) -> f64 {
    -floor_in(-x, -hi, -lo)
}

/// Marks every cell that the closed convex polygon `pts` (grid units, in order, 1 to 5 points;
/// points and segments included) touches, boundary contact included. `rows` is reused storage.
///
/// Each edge updates the x-extent of the rows it crosses (for a convex polygon the extent of
/// polygon ∩ row band is that of its boundary ∩ band), then each row's touched cells are set.
pub(crate) fn fill_convex_touched(mask: &mut CellMask, pts: &[DVec2], rows: &mut Vec<(f64, f64)>) {
    let Some(first) = pts.first() else { return };
    let (mut lo, mut hi) = (*first, *first);
    for p in pts {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let (ymin, ymax) = (lo.y, hi.y);
    let (nx, ny) = (mask.nx as f64, mask.ny as f64);
    // Quick rejection of pieces outside the window (and of non-finite input).
    let outside = hi.x < -TOUCH_SLACK
        || lo.x > nx + TOUCH_SLACK
        || ymax < -TOUCH_SLACK
        || ymin > ny + TOUCH_SLACK;
    if outside || !(lo.is_finite() && hi.is_finite()) {
        return;
    }
    // Row j spans [j, j+1] (closed): touched iff j + 1 >= ymin and j <= ymax.
    let row_of = |y: f64, up: bool| -> f64 {
        if up {
            floor_in(y + TOUCH_SLACK, -1.0, ny)
        } else {
            ceil_in(y - TOUCH_SLACK, 0.0, ny + 1.0) - 1.0
        }
    };
    // Both are clamped into [0, ny - 1], so the casts are exact.
    let j0 = row_of(ymin, false).max(0.0) as usize;
    let j1 = row_of(ymax, true).min(ny - 1.0) as usize;
    rows.clear();
    rows.resize(j1 + 1 - j0, (f64::INFINITY, f64::NEG_INFINITY));
    let n = pts.len();
    // A segment's two directed edges are the same; a point is one degenerate edge.
    let edges = if n <= 2 { 1 } else { n };
    for k in 0..edges {
        let a = pts[k];
        let b = pts[(k + 1) % n];
        let (p, q) = if a.y <= b.y { (a, b) } else { (b, a) };
        let (ja, jb) = (
            row_of(p.y, false).max(j0 as f64),
            row_of(q.y, true).min(j1 as f64),
        );
        if ja > jb {
            continue; // the edge misses the polygon's clamped rows (it lies outside the grid)
        }
        // j0 <= ja <= jb <= j1 < ny, so the casts are exact.
        let (ja, jb) = (ja as usize, jb as usize);
        let dy = q.y - p.y;
        for j in ja..=jb {
            let Some(slot) = rows.get_mut(j - j0) else {
                continue;
            };
            let (lo, hi) = (j as f64 - TOUCH_SLACK, j as f64 + 1.0 + TOUCH_SLACK);
            let (x1, x2) = if dy == 0.0 {
                (p.x, q.x)
            } else {
                let x_at = |y: f64| -> f64 {
                    if y <= p.y {
                        p.x
                    } else if y >= q.y {
                        q.x
                    } else {
                        p.x + (y - p.y) * (q.x - p.x) / dy
                    }
                };
                (x_at(lo), x_at(hi))
            };
            slot.0 = slot.0.min(x1.min(x2));
            slot.1 = slot.1.max(x1.max(x2));
        }
    }
    for (r, &(xmin, xmax)) in rows.iter().enumerate() {
        if xmin <= xmax {
            // Cell i spans [i, i+1]: touched iff i + 1 >= xmin and i <= xmax.
            let i_lo = ceil_in(xmin - TOUCH_SLACK, -1.0, nx + 1.0) - 1.0;
            let i_hi = floor_in(xmax + TOUCH_SLACK, -2.0, nx + 1.0);
            mask.set_clamped(j0 + r, i_lo, i_hi);
        }
    }
}

/// Reference for [`fill_convex_touched`]: every row against every edge.
#[cfg(test)]
pub(crate) fn fill_convex_touched_reference(mask: &mut CellMask, pts: &[DVec2]) {
    let Some(first) = pts.first() else { return };
    let (mut ymin, mut ymax) = (first.y, first.y);
    for p in pts {
        ymin = ymin.min(p.y);
        ymax = ymax.max(p.y);
    }
    let ny = mask.ny as f64;
    if ymax < -TOUCH_SLACK || ymin > ny + TOUCH_SLACK || !(ymin.is_finite() && ymax.is_finite()) {
        return;
    }
    // Row j spans [j, j+1] (closed): touched iff j + 1 >= ymin and j <= ymax.
    let j0 = ((ymin - TOUCH_SLACK).ceil() - 1.0).max(0.0) as usize;
    let j1 = ((ymax + TOUCH_SLACK).floor()).min(ny - 1.0) as usize;
    let n = pts.len();
    for j in j0..=j1 {
        let (lo, hi) = (j as f64 - TOUCH_SLACK, j as f64 + 1.0 + TOUCH_SLACK);
        let (mut xmin, mut xmax) = (f64::INFINITY, f64::NEG_INFINITY);
        for k in 0..n {
            let a = pts[k];
            let b = pts[(k + 1) % n];
            if let Some((x_lo, x_hi)) = edge_x_range_in_band(a, b, lo, hi) {
                xmin = xmin.min(x_lo);
                xmax = xmax.max(x_hi);
            }
        }
        if xmin <= xmax {
            // Cell i spans [i, i+1]: touched iff i + 1 >= xmin and i <= xmax.
            let i_lo = (xmin - TOUCH_SLACK).ceil() - 1.0;
            let i_hi = (xmax + TOUCH_SLACK).floor();
            mask.set_clamped(j, i_lo, i_hi);
        }
    }
}

/// The x-range of segment `ab` restricted to `lo <= y <= hi`, or `None` if it misses the band.
#[cfg(test)]
fn edge_x_range_in_band(a: DVec2, b: DVec2, lo: f64, hi: f64) -> Option<(f64, f64)> {
    if a.y == b.y {
        return (a.y >= lo && a.y <= hi).then(|| (a.x.min(b.x), a.x.max(b.x)));
    }
    let (ylo, yhi) = (a.y.min(b.y), a.y.max(b.y));
    if yhi < lo || ylo > hi {
        return None;
    }
    let x_at = |y: f64| -> f64 {
        if y <= ylo {
            if a.y < b.y { a.x } else { b.x }
        } else if y >= yhi {
            if a.y < b.y { b.x } else { a.x }
        } else {
            a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y)
        }
    };
    let (x1, x2) = (x_at(lo.max(ylo)), x_at(hi.min(yhi)));
    Some((x1.min(x2), x1.max(x2)))
}

/// Marks the cells whose centre lies inside the even-odd region bounded by the closed segment soup
/// `segments` (grid units). Every vertex must be shared by an even number of segments with bitwise
/// equal coordinates (true for the cross-sections of a closed mesh). `scratch` is reused storage.
pub(crate) fn fill_even_odd_centres(
    mask: &mut CellMask,
    segments: &[[DVec2; 2]],
    scratch: &mut Vec<(u32, f64)>,
) {
    scratch.clear();
    let ny = mask.ny as f64;
    for &[a, b] in segments {
        if a.y == b.y {
            continue;
        }
        let (p, q) = if a.y < b.y { (a, b) } else { (b, a) };
        // Half-open rule: the segment crosses centre line y = j + 0.5 iff p.y <= j + 0.5 < q.y.
        let j_lo = (p.y - 0.5).ceil().max(0.0);
        let j_hi = ((q.y - 0.5).ceil() - 1.0).min(ny - 1.0);
        if j_lo > j_hi || j_lo.is_nan() || j_hi.is_nan() {
            continue;
        }
        let slope = (q.x - p.x) / (q.y - p.y);
        // Both bounds are within [0, ny - 1], so the casts are exact.
        for j in (j_lo as usize)..=(j_hi as usize) {
            let yc = j as f64 + 0.5;
            scratch.push((j as u32, p.x + (yc - p.y) * slope));
        }
    }
    scratch.sort_unstable_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut k = 0;
    while k + 1 < scratch.len() {
        let (ja, xa) = scratch[k];
        let (jb, xb) = scratch[k + 1];
        if ja != jb {
            // Odd count in row ja (an open mesh): drop the stray crossing.
            k += 1;
            continue;
        }
        // Cell i's centre i + 0.5 lies in [xa, xb].
        mask.set_clamped(ja as usize, (xa - 0.5).ceil(), (xb - 0.5).floor());
        k += 2;
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    fn runs(m: &CellMask, j: usize) -> Vec<(u32, u32)> {
        let mut v = Vec::new();
        m.row_runs(j, &mut v);
        v
    }

    #[test]
    fn spans_and_runs_across_words() {
        let mut m = CellMask::new(200, 3);
        m.set_span(1, 3, 5);
        m.set_span(1, 60, 130);
        m.set_span(1, 199, 199);
        m.set_span(2, 0, 63);
        assert_eq!(runs(&m, 0), vec![]);
        assert_eq!(runs(&m, 1), vec![(3, 6), (60, 131), (199, 200)]);
        assert_eq!(runs(&m, 2), vec![(0, 64)]);
        assert_eq!(m.count(), 3 + 71 + 1 + 64);
        // Reference: bit by bit.
        for j in 0..3 {
            let mut r = Vec::new();
            let mut i = 0;
            while i < 200 {
                if m.get(i, j) {
                    let s = i;
                    while i < 200 && m.get(i, j) {
                        i += 1;
                    }
                    r.push((s as u32, i as u32));
                } else {
                    i += 1;
                }
            }
            assert_eq!(runs(&m, j), r);
        }
    }

    #[test]
    fn runs_match_bits_for_patterns() {
        // Deterministic pseudo-random patterns.
        let mut state = 12345u64;
        for _ in 0..50 {
            let mut m = CellMask::new(150, 1);
            for i in 0..150 {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                if (state >> 33).is_multiple_of(3) {
                    m.set_span(0, i, i);
                }
            }
            let mut expected = Vec::new();
            let mut i = 0;
            while i < 150 {
                if m.get(i, 0) {
                    let s = i;
                    while i < 150 && m.get(i, 0) {
                        i += 1;
                    }
                    expected.push((s as u32, i as u32));
                } else {
                    i += 1;
                }
            }
            assert_eq!(runs(&m, 0), expected);
        }
    }

    #[test]
    fn point_touches_one_cell_and_corner_touches_four() {
        let mut m = CellMask::new(10, 10);
        fill_convex_touched(&mut m, &[DVec2::new(3.5, 4.5)], &mut Vec::new());
        assert_eq!(m.count(), 1);
        assert!(m.get(3, 4));
        let mut m = CellMask::new(10, 10);
        fill_convex_touched(&mut m, &[DVec2::new(3.0, 4.0)], &mut Vec::new());
        assert_eq!(m.count(), 4);
        assert!(m.get(2, 3) && m.get(3, 3) && m.get(2, 4) && m.get(3, 4));
    }

    #[test]
    fn thin_diagonal_segment_touches_its_cells() {
        let mut m = CellMask::new(10, 10);
        fill_convex_touched(
            &mut m,
            &[DVec2::new(0.2, 0.1), DVec2::new(2.7, 1.3)],
            &mut Vec::new(),
        );
        // y in [0.1, 1.3]: row 0 covers x from 0.2 to x(y=1)=0.2+0.9*2.5/1.2=2.075, row 1 from 2.075 to 2.7.
        assert_eq!(runs(&m, 0), vec![(0, 3)]);
        assert_eq!(runs(&m, 1), vec![(2, 3)]);
        assert_eq!(m.count(), 4);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(512))]

        /// The edge-walking fill equals the row-by-edge reference on random small convex pieces
        /// (points, segments, triangles, and triangles cut by two horizontal lines), partly
        /// outside the grid.
        #[test]
        fn fast_fill_matches_reference(
            coords in proptest::collection::vec(-3.0..15.0f64, 6),
            cut in (-3.0..15.0f64, 0.0..8.0f64),
            kind in 0usize..4,
        ) {
            let p = [DVec2::new(coords[0], coords[1]), DVec2::new(coords[2], coords[3]),
                     DVec2::new(coords[4], coords[5])];
            let pts: Vec<DVec2> = match kind {
                0 => vec![p[0]],
                1 => vec![p[0], p[1]],
                2 => p.to_vec(),
                _ => clip_band(&p, cut.0, cut.0 + cut.1),
            };
            let mut fast = CellMask::new(12, 10);
            let mut slow = CellMask::new(12, 10);
            fill_convex_touched(&mut fast, &pts, &mut Vec::new());
            fill_convex_touched_reference(&mut slow, &pts);
            proptest::prop_assert_eq!(fast, slow);
        }
    }

    /// Clips a polygon to `lo <= y <= hi` (Sutherland–Hodgman, test helper).
    fn clip_band(p: &[DVec2], lo: f64, hi: f64) -> Vec<DVec2> {
        let clip = |input: Vec<DVec2>, keep: &dyn Fn(DVec2) -> bool, y: f64| -> Vec<DVec2> {
            let mut out = Vec::new();
            for k in 0..input.len() {
                let (a, b) = (input[k], input[(k + 1) % input.len()]);
                if keep(a) {
                    out.push(a);
                }
                if keep(a) != keep(b) {
                    let t = (y - a.y) / (b.y - a.y);
                    out.push(DVec2::new(a.x + t * (b.x - a.x), y));
                }
            }
            out
        };
        let v = clip(p.to_vec(), &|q| q.y >= lo, lo);
        clip(v, &|q| q.y <= hi, hi)
    }

    #[test]
    fn even_odd_square_with_hole() {
        let sq = |a: f64, b: f64| {
            let p = [
                DVec2::new(a, a),
                DVec2::new(b, a),
                DVec2::new(b, b),
                DVec2::new(a, b),
            ];
            (0..4)
                .map(move |k| [p[k], p[(k + 1) % 4]])
                .collect::<Vec<_>>()
        };
        let mut segs = sq(1.2, 8.8);
        segs.extend(sq(3.2, 6.8));
        let mut m = CellMask::new(10, 10);
        fill_even_odd_centres(&mut m, &segs, &mut Vec::new());
        for j in 0..10 {
            for i in 0..10 {
                let (x, y) = (i as f64 + 0.5, j as f64 + 0.5);
                let outer = x > 1.2 && x < 8.8 && y > 1.2 && y < 8.8;
                let inner = x > 3.2 && x < 6.8 && y > 3.2 && y < 6.8;
                assert_eq!(m.get(i, j), outer && !inner, "cell {i},{j}");
            }
        }
    }
}
