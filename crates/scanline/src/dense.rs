//! Dense bitmap reference implementations of every operation (for tests and benchmarks only).
//!
//! Each function here is the simplest, obviously right version of a run-length operation of
//! this crate: one `bool` per cell and loops over cells. The planner never uses them; the tests
//! compare the run-length code with them cell for cell, and the benchmarks time them.

use std::collections::VecDeque;

use crate::frame::{boundary_coord, center_coord};
use crate::raster::edge_x_at;
use crate::{Coverage, Frame, Polygon, Region, RegionBuilder, ScanlineError, Shape};

/// A dense `width × height` grid of cells, one `bool` per cell, row-major (`j * width + i`).
///
/// ```
/// use handey_scanline::{dense::Bitmap, Region};
/// let r = Region::rect(5, 5, 1, 1, 3, 4);
/// let b = Bitmap::from_region(&r);
/// assert!(b.get(1, 1) && !b.get(0, 0) && !b.get(-1, 0));
/// assert_eq!(b.area(), 6);
/// assert_eq!(b.to_region(), r);
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Bitmap {
    width: u32,
    height: u32,
    cells: Vec<bool>,
}

impl Bitmap {
    /// All cells clear.
    pub fn new(width: u32, height: u32) -> Bitmap {
        Bitmap {
            width,
            height,
            cells: vec![false; width as usize * height as usize],
        }
    }

    /// All cells set.
    pub fn full(width: u32, height: u32) -> Bitmap {
        Bitmap {
            width,
            height,
            cells: vec![true; width as usize * height as usize],
        }
    }

    /// Width in cells.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in cells.
    pub fn height(&self) -> u32 {
        self.height
    }

    fn index(&self, i: i64, j: i64) -> Option<usize> {
        ((0..i64::from(self.width)).contains(&i) && (0..i64::from(self.height)).contains(&j))
            .then(|| j as usize * self.width as usize + i as usize)
    }

    /// Cell value (`false` outside).
    pub fn get(&self, i: i64, j: i64) -> bool {
        self.index(i, j).is_some_and(|k| self.cells[k])
    }

    /// Sets a cell (ignored outside).
    pub fn set(&mut self, i: i64, j: i64, v: bool) {
        if let Some(k) = self.index(i, j) {
            self.cells[k] = v;
        }
    }

    /// Number of set cells.
    pub fn area(&self) -> u64 {
        self.cells.iter().filter(|&&c| c).count() as u64
    }

    /// Every cell `(i, j)` of the grid, row-major.
    fn all(&self) -> impl Iterator<Item = (i64, i64)> + use<> {
        let (w, h) = (i64::from(self.width), i64::from(self.height));
        (0..h).flat_map(move |j| (0..w).map(move |i| (i, j)))
    }

    /// From a region, cell by cell.
    pub fn from_region(r: &Region) -> Bitmap {
        let mut b = Bitmap::new(r.width(), r.height());
        for (i, j) in b.all() {
            b.set(i, j, r.contains(i, j));
        }
        b
    }

    /// To a region (one single-cell run per set cell, merged by the builder).
    pub fn to_region(&self) -> Region {
        let mut rb = RegionBuilder::new(self.width, self.height);
        for (i, j) in self.all() {
            if self.get(i, j) {
                rb.push_cell(i, j);
            }
        }
        rb.build()
    }

    fn map2(&self, o: &Bitmap, f: impl Fn(bool, bool) -> bool) -> Bitmap {
        let mut b = Bitmap::new(self.width, self.height);
        for (i, j) in self.all() {
            b.set(i, j, f(self.get(i, j), o.get(i, j)));
        }
        b
    }

    /// Cell-wise or.
    pub fn union(&self, o: &Bitmap) -> Bitmap {
        self.map2(o, |a, b| a || b)
    }

    /// Cell-wise and.
    pub fn intersection(&self, o: &Bitmap) -> Bitmap {
        self.map2(o, |a, b| a && b)
    }

    /// Cell-wise and-not.
    pub fn difference(&self, o: &Bitmap) -> Bitmap {
        self.map2(o, |a, b| a && !b)
    }

    /// Cell-wise not.
    pub fn complement(&self) -> Bitmap {
        self.map2(self, |a, _| !a)
    }

    /// Moved by `(di, dj)`, clipped.
    pub fn translate(&self, di: i64, dj: i64) -> Bitmap {
        let mut b = Bitmap::new(self.width, self.height);
        for (i, j) in self.all() {
            b.set(i, j, self.get(i - di, j - dj));
        }
        b
    }

    /// Rasterises polygons cell by cell: each cell centre tested against each polygon (even-odd
    /// crossing count), and, for [`Coverage::Conservative`], each closed cell square tested
    /// against each edge.
    pub fn rasterize(
        polygons: &[Polygon],
        frame: &Frame,
        coverage: Coverage,
    ) -> Result<Bitmap, ScanlineError> {
        frame.validate_geometry()?;
        for p in polygons {
            p.validate()?;
        }
        let mut b = Bitmap::new(frame.width, frame.height);
        let (ox, oy, h) = (frame.origin[0], frame.origin[1], frame.cell);
        for (i, j) in b.all() {
            let c = [center_coord(ox, h, i), center_coord(oy, h, j)];
            let bx = [boundary_coord(ox, h, i), boundary_coord(ox, h, i + 1)];
            let by = [boundary_coord(oy, h, j), boundary_coord(oy, h, j + 1)];
            let inside = polygons.iter().any(|p| {
                let crossings = p
                    .edges()
                    .filter(|&(a, q)| {
                        a[1].min(q[1]) <= c[1]
                            && c[1] < a[1].max(q[1])
                            && edge_x_at(a, q, c[1]) <= c[0]
                    })
                    .count();
                crossings % 2 == 1
                    || (coverage == Coverage::Conservative
                        && p.edges().any(|(a, q)| segment_meets_box(a, q, bx, by)))
            });
            b.set(i, j, inside);
        }
        Ok(b)
    }

    /// C-space obstacle by brute force: `p` is set iff some shape cell `q` has `self[p + q]` set.
    pub fn cspace(&self, shape: &Shape) -> Bitmap {
        let q: Vec<(i32, i32)> = shape.cells().collect();
        let mut b = Bitmap::new(self.width, self.height);
        for (i, j) in b.all() {
            let hit = q
                .iter()
                .any(|&(dx, dy)| self.get(i + i64::from(dx), j + i64::from(dy)));
            b.set(i, j, hit);
        }
        b
    }

    /// Dilation by the disk `dx² + dy² <= r²`, brute force.
    pub fn dilate_disk(&self, r: f64) -> Bitmap {
        let d = disk_offsets(r);
        let mut b = Bitmap::new(self.width, self.height);
        for (i, j) in b.all() {
            b.set(i, j, d.iter().any(|&(dx, dy)| self.get(i + dx, j + dy)));
        }
        b
    }

    /// Erosion by the disk `dx² + dy² <= r²`, brute force; outside the grid counts as out.
    pub fn erode_disk(&self, r: f64) -> Bitmap {
        let d = disk_offsets(r);
        let mut b = Bitmap::new(self.width, self.height);
        for (i, j) in b.all() {
            b.set(i, j, d.iter().all(|&(dx, dy)| self.get(i + dx, j + dy)));
        }
        b
    }

    /// Cells of `self` 4-connected within `self` to a set cell of `seeds`, by BFS on cells.
    pub fn flood_fill(&self, seeds: &Bitmap) -> Bitmap {
        let mut out = Bitmap::new(self.width, self.height);
        let mut q = VecDeque::new();
        for (i, j) in self.all() {
            if self.get(i, j) && seeds.get(i, j) {
                out.set(i, j, true);
                q.push_back((i, j));
            }
        }
        while let Some((i, j)) = q.pop_front() {
            for (a, b) in [(i - 1, j), (i + 1, j), (i, j - 1), (i, j + 1)] {
                if self.get(a, b) && !out.get(a, b) {
                    out.set(a, b, true);
                    q.push_back((a, b));
                }
            }
        }
        out
    }

    /// Number of 4-connected components, by repeated flood fill.
    pub fn component_count(&self) -> u32 {
        let mut left = self.clone();
        let mut n = 0;
        for (i, j) in self.all() {
            if left.get(i, j) {
                let mut seed = Bitmap::new(self.width, self.height);
                seed.set(i, j, true);
                let c = left.flood_fill(&seed);
                left = left.difference(&c);
                n += 1;
            }
        }
        n
    }
}

/// The disk offsets by enumeration (independent of [`Shape::disk`]).
pub fn disk_offsets(r: f64) -> Vec<(i64, i64)> {
    let r = if r.is_finite() && r > 0.0 { r } else { 0.0 };
    let k = r.ceil() as i64;
    let mut v = Vec::new();
    for dy in -k..=k {
        for dx in -k..=k {
            if ((dx * dx + dy * dy) as f64) <= r * r {
                v.push((dx, dy));
            }
        }
    }
    v
}

/// Closed segment `p–q` against the closed box `bx × by` (separating axes: the box's two axes
/// and the segment's normal).
pub fn segment_meets_box(p: [f64; 2], q: [f64; 2], bx: [f64; 2], by: [f64; 2]) -> bool {
    if p[0].max(q[0]) < bx[0]
        || p[0].min(q[0]) > bx[1]
        || p[1].max(q[1]) < by[0]
        || p[1].min(q[1]) > by[1]
    {
        return false;
    }
    let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
    let side = |x: f64, y: f64| dx * (y - p[1]) - dy * (x - p[0]);
    let s = [
        side(bx[0], by[0]),
        side(bx[1], by[0]),
        side(bx[0], by[1]),
        side(bx[1], by[1]),
    ];
    !(s.iter().all(|&v| v > 0.0) || s.iter().all(|&v| v < 0.0))
}

/// Reachable cells of a stack of free slices by BFS on `(slice, i, j)` cells: 4-neighbours in a
/// slice, same cell in slices `k ± 1` (wrapping when `wrap`). `seeds` are `(slice, i, j)`.
pub fn stack_reach(slices: &[Bitmap], seeds: &[(usize, i64, i64)], wrap: bool) -> Vec<Bitmap> {
    let n = slices.len();
    let mut out: Vec<Bitmap> = slices
        .iter()
        .map(|s| Bitmap::new(s.width, s.height))
        .collect();
    let mut q = VecDeque::new();
    for &(k, i, j) in seeds {
        if k < n && slices[k].get(i, j) && !out[k].get(i, j) {
            out[k].set(i, j, true);
            q.push_back((k, i, j));
        }
    }
    while let Some((k, i, j)) = q.pop_front() {
        let mut next = vec![(k, i - 1, j), (k, i + 1, j), (k, i, j - 1), (k, i, j + 1)];
        if k + 1 < n {
            next.push((k + 1, i, j));
        } else if wrap && n > 1 {
            next.push((0, i, j));
        }
        if k > 0 {
            next.push((k - 1, i, j));
        } else if wrap && n > 1 {
            next.push((n - 1, i, j));
        }
        for (a, b, c) in next {
            if slices[a].get(b, c) && !out[a].get(b, c) {
                out[a].set(b, c, true);
                q.push_back((a, b, c));
            }
        }
    }
    out
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn segment_box() {
        let (bx, by) = ([0.0, 1.0], [0.0, 1.0]);
        assert!(segment_meets_box([-1.0, 0.5], [2.0, 0.5], bx, by));
        assert!(segment_meets_box([1.0, 1.0], [2.0, 2.0], bx, by)); // touches a corner
        assert!(!segment_meets_box([1.5, 0.0], [2.5, 1.0], bx, by));
        assert!(!segment_meets_box([-1.0, 0.5], [0.0, 2.0], bx, by)); // passes the corner outside
        assert!(segment_meets_box([0.5, 0.5], [0.5, 0.5], bx, by)); // a point
    }

    #[test]
    fn disk() {
        assert_eq!(disk_offsets(1.0).len(), 5);
        assert_eq!(disk_offsets(0.0), vec![(0, 0)]);
    }
}
