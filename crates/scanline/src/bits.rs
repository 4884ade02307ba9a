//! Bit-row helpers: the merge buffer behind C-space slices and the region builder.

use crate::region::RowWriter;

/// Sets bits `lo..hi` of a bit row (`lo < hi`; the row has a spare word past bit `hi - 1`).
#[inline]
pub(crate) fn set_bits(row: &mut [u64], lo: usize, hi: usize) {
    let (w, len) = (lo / 64, hi - lo);
    if len <= 64 && w + 1 < row.len() {
        // Short run: one 128-bit mask over words w and w + 1.
        let m = ((1u128 << len) - 1) << (lo % 64);
        row[w] |= m as u64;
        row[w + 1] |= (m >> 64) as u64;
        return;
    }
    let (wl, wh) = (lo / 64, (hi - 1) / 64);
    let ml = !0u64 << (lo % 64);
    let mh = !0u64 >> (63 - (hi - 1) % 64);
    if wl == wh {
        row[wl] |= ml & mh;
    } else {
        row[wl] |= ml;
        for x in &mut row[wl + 1..wh] {
            *x = !0;
        }
        row[wh] |= mh;
    }
}

/// Sets bits `lo..hi` of a bit row (`lo < hi`; the row has two spare words past bit `hi - 1`):
/// runs over at most three words (any run of <= 129 cells) are written without branching on
/// their length.
#[inline]
pub(crate) fn set_bits_wide(row: &mut [u64], lo: usize, hi: usize) {
    let (wl, wh) = (lo / 64, (hi - 1) / 64);
    let ml = !0u64 << (lo % 64);
    let mh = !0u64 >> (63 - (hi - 1) % 64);
    let span = wh - wl;
    if span <= 2 {
        // All ones when the run reaches word wl + 1 (resp. wl + 2), else zero.
        let reach1 = 0u64.wrapping_sub(u64::from(span >= 1));
        let reach2 = 0u64.wrapping_sub(u64::from(span >= 2));
        let m0 = ml & (mh | reach1);
        let m1 = reach1 & (mh | reach2);
        let m2 = reach2 & mh;
        if let [w0, w1, w2, ..] = &mut row[wl..] {
            *w0 |= m0;
            *w1 |= m1;
            *w2 |= m2;
        }
        return;
    }
    row[wl] |= ml;
    for x in &mut row[wl + 1..wh] {
        *x = !0;
    }
    row[wh] |= mh;
}

/// True when bits `0..width` are all set.
pub(crate) fn row_is_full(row: &[u64], width: u32) -> bool {
    let full_words = (width / 64) as usize;
    if row[..full_words].iter().any(|&w| w != !0) {
        return false;
    }
    let rest = width % 64;
    rest == 0 || row[full_words] & ((1u64 << rest) - 1) == (1u64 << rest) - 1
}

/// Appends the cells where runs of a bit row start or end (start, end, start, …; a run still
/// open at the last bit is left open).
#[inline]
pub(crate) fn bit_row_edges(row: &[u64], edges: &mut Vec<i32>) {
    let mut carry = 0u64;
    for (k, &x) in row.iter().enumerate() {
        let mut e = x ^ ((x << 1) | carry);
        carry = x >> 63;
        let base = (k * 64) as i32;
        while e != 0 {
            edges.push(base + e.trailing_zeros() as i32);
            e &= e - 1;
        }
    }
}

/// Appends the runs of a bit row: the set bits of `x ^ (x << 1)` (carried across words) are
/// the cells where a run starts or ends, visited lowest first; zero words cost one test.
pub(crate) fn bits_to_runs(row: &[u64], w: &mut RowWriter) {
    let mut carry = 0u64; // bit 63 of the previous word
    let mut start = 0usize;
    for (k, &x) in row.iter().enumerate() {
        let mut edges = x ^ ((x << 1) | carry);
        carry = x >> 63;
        let base = k * 64;
        while edges != 0 {
            let i = edges.trailing_zeros() as usize;
            if x >> i & 1 == 1 {
                start = base + i;
            } else {
                w.push_sorted(start as i32, (base + i) as i32);
            }
            edges &= edges - 1;
        }
    }
    if carry == 1 {
        w.push_sorted(start as i32, (row.len() * 64) as i32);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Run;

    #[test]
    fn bit_helpers() {
        let mut row = vec![0u64; 3];
        set_bits(&mut row, 3, 70);
        set_bits(&mut row, 100, 101);
        set_bits(&mut row, 190, 192);
        let mut w = RowWriter::new(192, 1);
        bits_to_runs(&row, &mut w);
        w.end_row();
        let r = w.finish();
        assert_eq!(
            r.row(0),
            &[Run::new(3, 70), Run::new(100, 101), Run::new(190, 192)]
        );
        assert!(!row_is_full(&row, 192));
        set_bits(&mut row, 0, 150);
        set_bits(&mut row, 150, 190);
        assert!(row_is_full(&row, 192));
        // The branch-free writer agrees with the general one.
        for (lo, hi) in [
            (0, 1),
            (3, 64),
            (63, 65),
            (10, 139),
            (64, 192),
            (5, 250),
            (0, 256),
        ] {
            let mut a = vec![0u64; 6];
            let mut b = vec![0u64; 6];
            set_bits(&mut a, lo, hi);
            set_bits_wide(&mut b, lo, hi);
            assert_eq!(a, b, "{lo}..{hi}");
            assert_eq!(
                b.iter().map(|w| w.count_ones()).sum::<u32>() as usize,
                hi - lo
            );
        }
        let mut r2 = vec![0u64; 1];
        set_bits(&mut r2, 0, 10);
        assert!(row_is_full(&r2, 10) && !row_is_full(&r2, 11));
    }
}
