//! [`Polygon`] and its rasterisation into a [`Region`] ([`rasterize`], [`rasterize_many`]).

use crate::frame::{boundary_coord, center_coord};
use crate::{Frame, Region, RegionBuilder, ScanlineError};

/// A planar polygon with one or more rings of `[x, y]` vertices (metres), each ring implicitly
/// closed (last vertex joins the first).
///
/// Fill rule: **even-odd**. A point is inside when a horizontal ray from it crosses the rings an
/// odd number of times, so holes are simply extra rings (their orientation does not matter) and
/// several disjoint outer rings may share one polygon. Degenerate rings (fewer than three
/// vertices, repeated vertices, zero area, self-touching) are allowed: they enclose nothing but
/// still count as touched cells under [`Coverage::Conservative`].
///
/// ```
/// use handey_scanline::Polygon;
/// // A 2 m square with a 1 m square hole.
/// let p = Polygon::new(vec![
///     vec![[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]],
///     vec![[0.5, 0.5], [1.5, 0.5], [1.5, 1.5], [0.5, 1.5]],
/// ]);
/// assert!(p.contains_point([0.25, 1.0]));
/// assert!(!p.contains_point([1.0, 1.0]));
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Polygon {
    /// The rings; holes are rings too (even-odd rule).
    pub rings: Vec<Vec<[f64; 2]>>,
}

/// Which cells a rasterised polygon covers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Coverage {
    /// A cell is in when its centre is inside the polygon (even-odd rule). Boundary rule: with
    /// the cell centre `c`, an edge from `p` to `q` counts as crossed when
    /// `min(p.y, q.y) <= c.y < max(p.y, q.y)` and its crossing `x <= c.x`; so a centre exactly on a
    /// left or bottom edge is in, on a right or top edge out. Zero-area polygons cover nothing.
    CellCentre,
    /// Every cell whose closed square meets the closed polygon (interior or boundary): all cells
    /// the polygon touches, including those touched only by a segment or a single point (a cell
    /// touched exactly on its border counts, so both neighbours of a grid line are taken, and
    /// all four cells round a grid corner an edge passes through). Ties are decided exactly when
    /// the coordinates are exact in binary relative to the grid (e.g. multiples of a
    /// power-of-two fraction of a power-of-two cell); otherwise a touch of measure zero is
    /// decided by rounding, like any floating-point predicate. Use for obstacles.
    Conservative,
}

impl Polygon {
    /// A polygon with the given rings.
    pub fn new(rings: Vec<Vec<[f64; 2]>>) -> Polygon {
        Polygon { rings }
    }

    /// A polygon with one ring.
    pub fn from_ring(ring: Vec<[f64; 2]>) -> Polygon {
        Polygon { rings: vec![ring] }
    }

    /// The axis-aligned rectangle `min..max` (metres).
    pub fn rect(min: [f64; 2], max: [f64; 2]) -> Polygon {
        Polygon::from_ring(vec![min, [max[0], min[1]], max, [min[0], max[1]]])
    }

    /// Checks that every vertex is finite.
    pub fn validate(&self) -> Result<(), ScanlineError> {
        for (ring, pts) in self.rings.iter().enumerate() {
            for (vertex, p) in pts.iter().enumerate() {
                if !(p[0].is_finite() && p[1].is_finite()) {
                    return Err(ScanlineError::NonFiniteVertex {
                        ring,
                        vertex,
                        x: p[0],
                        y: p[1],
                    });
                }
            }
        }
        Ok(())
    }

    /// The polygon rotated by `theta` radians (counter-clockwise) about the origin.
    pub fn rotated(&self, theta: f64) -> Polygon {
        let (s, c) = theta.sin_cos();
        self.map(|p| [c * p[0] - s * p[1], s * p[0] + c * p[1]])
    }

    /// The polygon moved by `d` (metres).
    pub fn translated(&self, d: [f64; 2]) -> Polygon {
        self.map(|p| [p[0] + d[0], p[1] + d[1]])
    }

    /// The polygon with every vertex mapped by `f`.
    pub fn map(&self, mut f: impl FnMut([f64; 2]) -> [f64; 2]) -> Polygon {
        Polygon {
            rings: self
                .rings
                .iter()
                .map(|r| r.iter().map(|&p| f(p)).collect())
                .collect(),
        }
    }

    /// Bounding box `(min, max)` of all vertices, or `None` without vertices.
    pub fn bbox(&self) -> Option<([f64; 2], [f64; 2])> {
        let mut it = self.rings.iter().flatten();
        let first = *it.next()?;
        Some(it.fold((first, first), |(lo, hi), p| {
            (
                [lo[0].min(p[0]), lo[1].min(p[1])],
                [hi[0].max(p[0]), hi[1].max(p[1])],
            )
        }))
    }

    /// Largest distance of a vertex from the origin (0 without vertices).
    pub fn max_radius(&self) -> f64 {
        self.rings
            .iter()
            .flatten()
            .map(|p| p[0].hypot(p[1]))
            .fold(0.0, f64::max)
    }

    /// Every edge `(p, q)` of every ring, closing edges included (a one-vertex ring gives the
    /// zero-length edge `(v, v)`).
    pub fn edges(&self) -> impl Iterator<Item = ([f64; 2], [f64; 2])> + '_ {
        self.rings.iter().flat_map(|r| {
            let n = r.len();
            (0..n).map(move |k| (r[k], r[(k + 1) % n]))
        })
    }

    /// Even-odd point test with the boundary rule of [`Coverage::CellCentre`].
    pub fn contains_point(&self, c: [f64; 2]) -> bool {
        let mut inside = false;
        for (p, q) in self.edges() {
            let (lo, hi) = if p[1] < q[1] { (p, q) } else { (q, p) };
            if lo[1] <= c[1] && c[1] < hi[1] && edge_x_at(p, q, c[1]) <= c[0] {
                inside = !inside;
            }
        }
        inside
    }
}

/// The x where edge `p–q` (not horizontal) crosses the line at height `y`. One formula (lower
/// endpoint first), shared with the dense reference so both get bit-identical crossings.
#[inline]
pub(crate) fn edge_x_at(p: [f64; 2], q: [f64; 2], y: f64) -> f64 {
    EdgeLine::new(p, q).x_at(y)
}

/// A non-horizontal edge as `x = x0 + (y - y0) · slope` (lower endpoint first).
#[derive(Clone, Copy)]
struct EdgeLine {
    x0: f64,
    y0: f64,
    dx: f64,
    dy: f64,
    slope: f64,
}

impl EdgeLine {
    #[inline]
    fn new(p: [f64; 2], q: [f64; 2]) -> EdgeLine {
        let (lo, hi) = if p[1] < q[1] { (p, q) } else { (q, p) };
        let (dx, dy) = (hi[0] - lo[0], hi[1] - lo[1]);
        EdgeLine {
            x0: lo[0],
            y0: lo[1],
            dx,
            dy,
            slope: dx / dy,
        }
    }

    /// The crossing used for cell centres (bit-identical with the dense reference).
    #[inline]
    fn x_at(&self, y: f64) -> f64 {
        self.x0 + (y - self.y0) * self.slope
    }

    /// The crossing used for conservative coverage, `x0 + ((y - y0) · dx) / dy`: one rounding
    /// fewer than [`EdgeLine::x_at`] (no rounded slope), so when the product is exact (few-bit
    /// coordinates, e.g. vertices on a dyadic lattice of the grid) and the true crossing is a
    /// float, the result is that float exactly. An edge through a cell corner then lands on the
    /// corner and both cells that touch it only there are kept, as the closed-square rule (and
    /// the dense reference) says.
    #[inline]
    fn x_at_exact(&self, y: f64) -> f64 {
        self.x0 + ((y - self.y0) * self.dx) / self.dy
    }
}

/// Smallest `i` in `0..=n` with `i == n || pred(i)`, for a monotone `pred` (false…true), starting
/// the search from the estimate `approx`.
#[inline]
fn first_true(n: i64, approx: f64, pred: impl Fn(i64) -> bool) -> i64 {
    let mut i = if approx.is_nan() {
        0
    } else {
        approx.clamp(0.0, n as f64) as i64
    };
    // The estimate is almost always off by at most one: the first step each way is peeled off
    // so the common case stays scalar (the compiler vectorises the loops, which only pays off
    // for long walks).
    if i > 0 && pred(i - 1) {
        i -= 1;
        while i > 0 && pred(i - 1) {
            i -= 1;
        }
        return i;
    }
    if i < n && !pred(i) {
        i += 1;
        if i < n && !pred(i) {
            i += 1;
            while i < n && !pred(i) {
                i += 1;
            }
        }
    }
    i
}

/// First cell index in `0..=n` whose centre is `>= v`.
#[inline]
fn first_center_ge(o: f64, h: f64, inv_h: f64, n: i64, v: f64) -> i64 {
    first_true(n, (v - o) * inv_h + 0.5, |i| center_coord(o, h, i) >= v)
}

/// Rasterises one polygon (see [`Coverage`]).
///
/// Cells outside the frame are dropped; a polygon partly or wholly outside is clipped. Errors on
/// NaN or infinite vertices, naming the ring and vertex, and on a hand-built frame that fails
/// [`Frame::validate_geometry`].
///
/// ```
/// use handey_scanline::{rasterize, Coverage, Frame, Polygon};
/// let frame = Frame::new([0.0, 0.0], 1.0, 4, 4)?;
/// // Triangle: centres (0.5, 0.5), (1.5, 0.5), (0.5, 1.5) are inside.
/// let tri = Polygon::from_ring(vec![[0.0, 0.0], [2.2, 0.0], [0.0, 2.2]]);
/// assert_eq!(rasterize(&tri, &frame, Coverage::CellCentre)?.area(), 3);
/// // Conservative: every cell the closed triangle touches.
/// assert_eq!(rasterize(&tri, &frame, Coverage::Conservative)?.area(), 6);
/// // A segment covers nothing by centres, but conservatively the cells it touches.
/// let seg = Polygon::from_ring(vec![[0.5, 0.5], [2.5, 0.5]]);
/// assert!(rasterize(&seg, &frame, Coverage::CellCentre)?.is_empty());
/// assert_eq!(rasterize(&seg, &frame, Coverage::Conservative)?.area(), 3);
/// let bad = Polygon::from_ring(vec![[0.0, 0.0], [f64::NAN, 1.0], [1.0, 1.0]]);
/// assert!(rasterize(&bad, &frame, Coverage::CellCentre).is_err());
/// # Ok::<(), handey_scanline::ScanlineError>(())
/// ```
pub fn rasterize(
    polygon: &Polygon,
    frame: &Frame,
    coverage: Coverage,
) -> Result<Region, ScanlineError> {
    rasterize_many(std::slice::from_ref(polygon), frame, coverage)
}

/// Rasterises several polygons into one region (the union of their individual rasterisations;
/// each polygon's even-odd rule applies to its own rings only), in one pass.
///
/// ```
/// use handey_scanline::{rasterize_many, Coverage, Frame, Polygon};
/// let frame = Frame::new([0.0, 0.0], 1.0, 6, 6)?;
/// let a = Polygon::rect([0.0, 0.0], [2.0, 2.0]);
/// let b = Polygon::rect([1.0, 1.0], [3.0, 3.0]);
/// assert_eq!(rasterize_many(&[a, b], &frame, Coverage::CellCentre)?.area(), 7);
/// # Ok::<(), handey_scanline::ScanlineError>(())
/// ```
pub fn rasterize_many(
    polygons: &[Polygon],
    frame: &Frame,
    coverage: Coverage,
) -> Result<Region, ScanlineError> {
    let margin = match coverage {
        Coverage::CellCentre => None,
        Coverage::Conservative => Some(0.0),
    };
    rasterize_impl(polygons, frame, margin)
}

/// Rasterisation core. `margin = None`: cell centres. `Some(m)`: every cell whose closed square,
/// grown by `m` metres on each side, meets the closed polygon.
pub(crate) fn rasterize_impl(
    polygons: &[Polygon],
    frame: &Frame,
    margin: Option<f64>,
) -> Result<Region, ScanlineError> {
    frame.validate_geometry()?;
    for p in polygons {
        p.validate()?;
    }
    let mut out = RegionBuilder::new(frame.width, frame.height);
    let mut scratch = Scratch::default();
    for p in polygons {
        match margin {
            Some(m) if is_convex_ring(p) => convex_spans(p, frame, m, &mut scratch, &mut out),
            Some(m) => {
                centre_spans(p, frame, &mut scratch, &mut out);
                edge_spans(p, frame, m, &mut out);
            }
            None => centre_spans(p, frame, &mut scratch, &mut out),
        }
    }
    Ok(out.build())
}

/// Pushes the cell-centre spans of one polygon.
/// Reused buffers of the rasteriser.
#[derive(Default)]
struct Scratch {
    /// (row, x) of every edge crossing of the current polygon.
    crossings: Vec<(u32, f64)>,
    /// Counting-sort offsets per row of the polygon's row range.
    counts: Vec<u32>,
    /// Crossing x values bucketed by row.
    xs: Vec<f64>,
    /// Per edge of a convex ring: x range, y range, and the line (`None` when horizontal).
    edges: Vec<([f64; 2], [f64; 2], Option<EdgeLine>)>,
}

fn centre_spans(poly: &Polygon, frame: &Frame, scratch: &mut Scratch, out: &mut RegionBuilder) {
    let Scratch {
        crossings,
        counts,
        xs,
        ..
    } = scratch;
    let (ox, oy, h) = (frame.origin[0], frame.origin[1], frame.cell);
    // Only for first estimates; exact cell bounds come from comparisons with `center_coord` and
    // `boundary_coord`.
    let inv_h = 1.0 / h;
    let (nw, nh) = (i64::from(frame.width), i64::from(frame.height));
    crossings.clear();
    for (p, q) in poly.edges() {
        if p[1] == q[1] {
            continue;
        }
        let (ylo, yhi) = (p[1].min(q[1]), p[1].max(q[1]));
        let j0 = first_center_ge(oy, h, inv_h, nh, ylo);
        let j1 = first_center_ge(oy, h, inv_h, nh, yhi);
        let line = EdgeLine::new(p, q);
        for j in j0..j1 {
            let yc = center_coord(oy, h, j);
            crossings.push((j as u32, line.x_at(yc)));
        }
    }
    if crossings.is_empty() {
        return;
    }
    // Counting sort by row over the polygon's row range, then sort each row's crossings by x.
    let (jmin, jmax) = crossings
        .iter()
        .fold((u32::MAX, 0), |(a, b), c| (a.min(c.0), b.max(c.0)));
    let rows = (jmax - jmin + 1) as usize;
    counts.clear();
    counts.resize(rows + 1, 0);
    for c in crossings.iter() {
        counts[(c.0 - jmin) as usize + 1] += 1;
    }
    for k in 0..rows {
        counts[k + 1] += counts[k];
    }
    xs.clear();
    xs.resize(crossings.len(), 0.0);
    for c in crossings.iter() {
        let slot = &mut counts[(c.0 - jmin) as usize];
        xs[*slot as usize] = c.1;
        *slot += 1;
    }
    // Now counts[k] is the end of row k's bucket (and the start of row k + 1's).
    let mut start = 0usize;
    for (k, &end) in counts[..rows].iter().enumerate() {
        let end = end as usize;
        let row = &mut xs[start..end];
        if row.len() == 2 {
            if row[1] < row[0] {
                row.swap(0, 1);
            }
        } else {
            row.sort_unstable_by(f64::total_cmp);
        }
        let j = i64::from(jmin) + k as i64;
        for pair in row.chunks_exact(2) {
            let s = first_center_ge(ox, h, inv_h, nw, pair[0]);
            let e = first_center_ge(ox, h, inv_h, nw, pair[1]);
            out.push(j, s, e);
        }
        start = end;
    }
}

/// True for one non-empty ring that bounds a convex set (or is a point or segment): no turn
/// of opposite signs, and each coordinate's direction changes sign at most twice round the
/// ring (which rules out star polygons that turn the same way throughout).
fn is_convex_ring(poly: &Polygon) -> bool {
    let [ring] = &poly.rings[..] else {
        return false;
    };
    let n = ring.len();
    if n == 0 {
        return false;
    }
    let (mut pos, mut neg) = (false, false);
    let (mut flips_x, mut flips_y) = (0, 0);
    let (mut last_sx, mut last_sy) = (0.0f64, 0.0f64);
    let mut prev: Option<[f64; 2]> = None;
    // Two passes over the edges so the closing turn and the first flips are seen.
    for k in 0..2 * n {
        let (p, q) = (ring[k % n], ring[(k + 1) % n]);
        let e = [q[0] - p[0], q[1] - p[1]];
        if e == [0.0, 0.0] {
            continue;
        }
        if let Some(d) = prev {
            let cross = d[0] * e[1] - d[1] * e[0];
            pos |= cross > 0.0;
            neg |= cross < 0.0;
        }
        prev = Some(e);
        if k < n {
            continue;
        }
        for (v, last, flips) in [
            (e[0], &mut last_sx, &mut flips_x),
            (e[1], &mut last_sy, &mut flips_y),
        ] {
            if v != 0.0 {
                let sv = v.signum();
                if *last != 0.0 && sv != *last {
                    *flips += 1;
                }
                *last = sv;
            }
        }
    }
    !(pos && neg) && flips_x <= 2 && flips_y <= 2
}

/// Conservative cells of a convex polygon: per row, the polygon's part inside the row's grown
/// band is convex, so the cells meeting it are those whose grown x-range meets its x-extent,
/// the hull of the per-edge extents of [`edge_spans`] (same formulas, so the same cells as
/// edge and centre spans together).
fn convex_spans(
    poly: &Polygon,
    frame: &Frame,
    m: f64,
    scratch: &mut Scratch,
    out: &mut RegionBuilder,
) {
    let Some((lo, hi)) = poly.bbox() else {
        return;
    };
    let edges = &mut scratch.edges;
    edges.clear();
    edges.extend(poly.edges().map(|(p, q)| {
        (
            [p[0].min(q[0]), p[0].max(q[0])],
            [p[1].min(q[1]), p[1].max(q[1])],
            (p[1] != q[1]).then(|| EdgeLine::new(p, q)),
        )
    }));
    let (ox, oy, h) = (frame.origin[0], frame.origin[1], frame.cell);
    let inv_h = 1.0 / h;
    let (nw, nh) = (i64::from(frame.width), i64::from(frame.height));
    let j0 = first_true(nh, (lo[1] - m - oy) * inv_h, |j| {
        boundary_coord(oy, h, j + 1) + m >= lo[1]
    });
    let j1 = first_true(nh, (hi[1] + m - oy) * inv_h + 1.0, |j| {
        boundary_coord(oy, h, j) - m > hi[1]
    });
    for j in j0..j1 {
        let (band_lo, band_hi) = (
            boundary_coord(oy, h, j) - m,
            boundary_coord(oy, h, j + 1) + m,
        );
        let (mut x0, mut x1) = (f64::INFINITY, f64::NEG_INFINITY);
        for &([xlo, xhi], [ylo, yhi], line) in edges.iter() {
            // The rows edge_spans gives this edge.
            if !(band_hi >= ylo && band_lo <= yhi) {
                continue;
            }
            let (xl, xr) = match line {
                None => (xlo, xhi),
                Some(line) => {
                    let xa = line.x_at_exact(band_lo.max(ylo)).clamp(xlo, xhi);
                    let xb = line.x_at_exact(band_hi.min(yhi)).clamp(xlo, xhi);
                    (xa.min(xb), xa.max(xb))
                }
            };
            x0 = x0.min(xl);
            x1 = x1.max(xr);
        }
        if x0 > x1 {
            continue;
        }
        let i0 = first_true(nw, (x0 - m - ox) * inv_h, |i| {
            boundary_coord(ox, h, i + 1) + m >= x0
        });
        let i1 = first_true(nw, (x1 + m - ox) * inv_h + 1.0, |i| {
            boundary_coord(ox, h, i) - m > x1
        });
        out.push(j, i0, i1);
    }
}

/// Pushes the cells whose closed squares, grown by `m`, meet an edge of the polygon.
fn edge_spans(poly: &Polygon, frame: &Frame, m: f64, out: &mut RegionBuilder) {
    let (ox, oy, h) = (frame.origin[0], frame.origin[1], frame.cell);
    // Only for first estimates; exact cell bounds come from comparisons with `center_coord` and
    // `boundary_coord`.
    let inv_h = 1.0 / h;
    let (nw, nh) = (i64::from(frame.width), i64::from(frame.height));
    for (p, q) in poly.edges() {
        let (xlo, xhi) = (p[0].min(q[0]), p[0].max(q[0]));
        let (ylo, yhi) = (p[1].min(q[1]), p[1].max(q[1]));
        // Unused (and not finite) for horizontal edges.
        let line = EdgeLine::new(p, q);
        // Rows whose grown band [b(j) - m, b(j+1) + m] meets [ylo, yhi].
        let j0 = first_true(nh, (ylo - m - oy) * inv_h, |j| {
            boundary_coord(oy, h, j + 1) + m >= ylo
        });
        let j1 = first_true(nh, (yhi + m - oy) * inv_h + 1.0, |j| {
            boundary_coord(oy, h, j) - m > yhi
        });
        for j in j0..j1 {
            let (xl, xr) = if p[1] == q[1] {
                (xlo, xhi)
            } else {
                let ya = (boundary_coord(oy, h, j) - m).max(ylo);
                let yb = (boundary_coord(oy, h, j + 1) + m).min(yhi);
                let xa = line.x_at_exact(ya).clamp(xlo, xhi);
                let xb = line.x_at_exact(yb).clamp(xlo, xhi);
                (xa.min(xb), xa.max(xb))
            };
            let i0 = first_true(nw, (xl - m - ox) * inv_h, |i| {
                boundary_coord(ox, h, i + 1) + m >= xl
            });
            let i1 = first_true(nw, (xr + m - ox) * inv_h + 1.0, |i| {
                boundary_coord(ox, h, i) - m > xr
            });
            out.push(j, i0, i1);
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    fn frame(w: u32, h: u32) -> Frame {
        Frame::new([0.0, 0.0], 1.0, w, h).unwrap()
    }

    #[test]
    fn convex_ring_detection() {
        let ring = |v: &[[f64; 2]]| Polygon::from_ring(v.to_vec());
        let star: Vec<[f64; 2]> = (0..5)
            .map(|k| {
                let a = std::f64::consts::TAU * f64::from(k * 2) / 5.0;
                [a.cos(), a.sin()]
            })
            .collect();
        assert!(
            !is_convex_ring(&ring(&star)),
            "pentagram turns one way but is not convex"
        );
        assert!(is_convex_ring(&Polygon::rect([0.0, 0.0], [2.0, 1.0])));
        assert!(is_convex_ring(&ring(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])));
        assert!(is_convex_ring(&ring(&[[0.0, 0.0], [1.0, 1.0]])));
        assert!(is_convex_ring(&ring(&[[0.5, 0.5]])));
        let l = [
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ];
        assert!(!is_convex_ring(&ring(&l)));
        assert!(!is_convex_ring(&Polygon::default()));
        // Two rings (a hole) never take the convex path.
        let holed = Polygon::new(vec![
            vec![[0.0, 0.0], [3.0, 0.0], [3.0, 3.0], [0.0, 3.0]],
            vec![[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]],
        ]);
        assert!(!is_convex_ring(&holed));
    }

    #[test]
    fn square_with_hole() {
        let p = Polygon::new(vec![
            vec![[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]],
            vec![[1.0, 1.0], [1.0, 3.0], [3.0, 3.0], [3.0, 1.0]],
        ]);
        let r = rasterize(&p, &frame(6, 6), Coverage::CellCentre).unwrap();
        assert_eq!(r.area(), 16 - 4);
        assert!(!r.contains(1, 1) && r.contains(0, 0) && r.contains(3, 3));
    }

    #[test]
    fn zero_area_and_points() {
        let f = frame(5, 5);
        let pt = Polygon::from_ring(vec![[2.5, 2.5]]);
        assert!(rasterize(&pt, &f, Coverage::CellCentre).unwrap().is_empty());
        let r = rasterize(&pt, &f, Coverage::Conservative).unwrap();
        assert_eq!(r.area(), 1);
        assert!(r.contains(2, 2));
        // A point on a grid corner touches four cells.
        let corner = Polygon::from_ring(vec![[2.0, 2.0]]);
        assert_eq!(
            rasterize(&corner, &f, Coverage::Conservative)
                .unwrap()
                .area(),
            4
        );
        // A degenerate (collinear) triangle.
        let flat = Polygon::from_ring(vec![[0.5, 0.5], [2.5, 2.5], [1.5, 1.5]]);
        assert!(
            rasterize(&flat, &f, Coverage::CellCentre)
                .unwrap()
                .is_empty()
        );
        assert!(rasterize(&flat, &f, Coverage::Conservative).unwrap().area() >= 3);
        assert!(
            rasterize(&Polygon::default(), &f, Coverage::Conservative)
                .unwrap()
                .is_empty()
        );
        assert!(
            rasterize(&Polygon::new(vec![vec![]]), &f, Coverage::Conservative)
                .unwrap()
                .is_empty()
        );
    }

    #[test]
    fn outside_and_huge() {
        let f = frame(4, 4);
        let far = Polygon::rect([100.0, 100.0], [101.0, 101.0]);
        assert!(
            rasterize(&far, &f, Coverage::Conservative)
                .unwrap()
                .is_empty()
        );
        let huge = Polygon::rect([-1e300, -1e300], [1e300, 1e300]);
        assert!(
            rasterize(&huge, &f, Coverage::CellCentre)
                .unwrap()
                .is_full()
        );
        assert!(
            rasterize(&huge, &f, Coverage::Conservative)
                .unwrap()
                .is_full()
        );
    }

    #[test]
    fn non_finite_is_an_error() {
        let f = frame(4, 4);
        let p = Polygon::new(vec![
            vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]],
            vec![[0.0, 0.0], [0.0, f64::INFINITY]],
        ]);
        let e = rasterize(&p, &f, Coverage::CellCentre).unwrap_err();
        assert_eq!(
            e,
            ScanlineError::NonFiniteVertex {
                ring: 1,
                vertex: 1,
                x: 0.0,
                y: f64::INFINITY
            }
        );
        assert!(e.to_string().contains("ring 1, vertex 1"));
    }

    #[test]
    fn hand_built_bad_frame_is_an_error() {
        let p = Polygon::rect([0.0, 0.0], [1.0, 1.0]);
        for f in [
            Frame {
                origin: [0.0, 0.0],
                cell: 0.0,
                width: 4,
                height: 4,
            },
            Frame {
                origin: [f64::NAN, 0.0],
                cell: 1.0,
                width: 4,
                height: 4,
            },
            Frame {
                origin: [0.0, 0.0],
                cell: 1.0,
                width: 0,
                height: 4,
            },
            Frame {
                origin: [0.0, 0.0],
                cell: 1.0,
                width: u32::MAX,
                height: 4,
            },
        ] {
            assert!(matches!(
                rasterize(&p, &f, Coverage::Conservative),
                Err(ScanlineError::InvalidFrame { .. })
            ));
        }
    }

    #[test]
    fn boundary_rule() {
        // Square exactly on cell centres: left/bottom edges in, right/top out.
        let f = frame(4, 4);
        let p = Polygon::rect([0.5, 0.5], [2.5, 2.5]);
        let r = rasterize(&p, &f, Coverage::CellCentre).unwrap();
        assert_eq!(r.area(), 4);
        assert!(r.contains(0, 0) && r.contains(1, 1) && !r.contains(2, 2));
    }
}
