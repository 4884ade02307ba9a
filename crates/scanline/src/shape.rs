//! [`Shape`]: a moving region in cells relative to a reference cell.

use crate::raster::rasterize_impl;
use crate::region::RowWriter;
use crate::{Coverage, Frame, MAX_SIDE, Polygon, Region, Run, ScanlineError};

/// A moving region: a set of cell offsets `(dx, dy)` relative to a reference cell, stored as
/// run-length rows `dy = dy_min ..= dy_max` with runs of `dx` (offsets may be negative).
///
/// When built from a polygon in metres, the polygon's coordinates are relative to the reference
/// point, and the reference point sits at the **centre** of the reference cell: offset cell
/// `(dx, dy)` spans `(dx - 1/2)·h .. (dx + 1/2)·h` in x, likewise in y.
///
/// ```
/// use handey_scanline::{Coverage, Polygon, Shape};
/// // A 3 x 1 cell bar centred on the reference point, cell 0.1 m.
/// let bar = Polygon::rect([-0.15, -0.05], [0.15, 0.05]);
/// let s = Shape::from_polygon(&bar, 0.1, Coverage::CellCentre)?;
/// assert_eq!(s.area(), 3);
/// assert!(s.contains(-1, 0) && s.contains(1, 0) && !s.contains(0, 1));
/// # Ok::<(), handey_scanline::ScanlineError>(())
/// ```
#[derive(Clone, PartialEq, Eq, Hash)]
pub struct Shape {
    dy_min: i32,
    /// `rows + 1` entries into `runs`.
    offsets: Vec<u32>,
    /// Runs of `dx`, row after row.
    runs: Vec<Run>,
}

impl std::fmt::Debug for Shape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "Shape area {} {{", self.area())?;
        for (dy, row) in self.rows() {
            write!(f, "  dy {dy}:")?;
            for r in row {
                write!(f, " {}..{}", r.start, r.end)?;
            }
            writeln!(f)?;
        }
        write!(f, "}}")
    }
}

impl Shape {
    /// The shape with no cells.
    pub fn empty() -> Shape {
        Shape {
            dy_min: 0,
            offsets: vec![0],
            runs: Vec::new(),
        }
    }

    /// Rasterises a polygon given in metres relative to the reference point (at the centre of
    /// the reference cell) with cell size `cell`.
    pub fn from_polygon(
        polygon: &Polygon,
        cell: f64,
        coverage: Coverage,
    ) -> Result<Shape, ScanlineError> {
        let margin = match coverage {
            Coverage::CellCentre => None,
            Coverage::Conservative => Some(0.0),
        };
        Shape::from_polygons_margin(std::slice::from_ref(polygon), cell, margin)
    }

    /// Union of several polygons' rasterisations, like [`Shape::from_polygon`].
    pub fn from_polygons(
        polygons: &[Polygon],
        cell: f64,
        coverage: Coverage,
    ) -> Result<Shape, ScanlineError> {
        let margin = match coverage {
            Coverage::CellCentre => None,
            Coverage::Conservative => Some(0.0),
        };
        Shape::from_polygons_margin(polygons, cell, margin)
    }

    fn from_polygons_margin(
        polygons: &[Polygon],
        cell: f64,
        margin: Option<f64>,
    ) -> Result<Shape, ScanlineError> {
        if !(cell.is_finite() && cell > 0.0) {
            return Err(ScanlineError::InvalidCellSize { value: cell });
        }
        for p in polygons {
            p.validate()?;
        }
        let m = margin.unwrap_or(0.0);
        let mut bb: Option<([f64; 2], [f64; 2])> = None;
        for p in polygons {
            if let Some((lo, hi)) = p.bbox() {
                bb = Some(match bb {
                    None => (lo, hi),
                    Some((a, b)) => (
                        [a[0].min(lo[0]), a[1].min(lo[1])],
                        [b[0].max(hi[0]), b[1].max(hi[1])],
                    ),
                });
            }
        }
        let Some((lo, hi)) = bb else {
            return Ok(Shape::empty());
        };
        // Offsets covering the bounding box (grown by the margin) with one spare cell each side.
        let mut lim = [(0i64, 0i64); 2];
        for (axis, name) in [(0usize, "x"), (1, "y")] {
            let a = ((lo[axis] - m) / cell).floor() - 2.0;
            let b = ((hi[axis] + m) / cell).ceil() + 2.0;
            // Offsets themselves must stay within ±MAX_SIDE (they are added to cell indices).
            let far = a < -f64::from(MAX_SIDE) || b > f64::from(MAX_SIDE);
            if b - a > f64::from(MAX_SIDE) || (b - a).is_nan() || far {
                return Err(ScanlineError::ShapeTooLarge {
                    axis: name,
                    extent: (b - a).max(a.abs()).max(b.abs()),
                    limit: MAX_SIDE,
                });
            }
            lim[axis] = (a as i64, b as i64);
        }
        let (w, h) = ((lim[0].1 - lim[0].0) as u32, (lim[1].1 - lim[1].0) as u32);
        // Cell k of this frame is offset lim.0 + k; its centre is at (lim.0 + k) * cell.
        let frame = Frame {
            origin: [
                (lim[0].0 as f64 - 0.5) * cell,
                (lim[1].0 as f64 - 0.5) * cell,
            ],
            cell,
            width: w,
            height: h,
        };
        let region = rasterize_impl(polygons, &frame, margin)?;
        Ok(Shape::from_region(&region, (-lim[0].0, -lim[1].0)))
    }

    /// The cells swept by `polygon` (metres, relative to the reference point) rotating about the
    /// reference point through every angle in `[theta0, theta1]` (radians, counter-clockwise),
    /// conservatively: every cell that the rotated polygon touches at some θ in the range is in.
    ///
    /// Method: the range is cut into `n` equal steps so that no vertex moves more than `h/4`
    /// from the step's mid-angle; each mid-angle polygon is rasterised conservatively with the
    /// cell squares grown by that bound. Result is at most about `h/4` plus one touched cell
    /// larger than the exact swept region. Ranges longer than 2π are cut to 2π.
    ///
    /// ```
    /// use handey_scanline::{Coverage, Polygon, Shape};
    /// let finger = Polygon::rect([0.2, -0.02], [0.3, 0.02]);
    /// let swept = Shape::swept(&finger, 0.0, 0.3, 0.01)?;
    /// for k in 0..=30 {
    ///     let at = Shape::from_polygon(&finger.rotated(0.01 * k as f64), 0.01, Coverage::Conservative)?;
    ///     assert!(swept.contains_shape(&at));
    /// }
    /// # Ok::<(), handey_scanline::ScanlineError>(())
    /// ```
    pub fn swept(
        polygon: &Polygon,
        theta0: f64,
        theta1: f64,
        cell: f64,
    ) -> Result<Shape, ScanlineError> {
        if !(theta0.is_finite() && theta1.is_finite() && theta0 <= theta1) {
            return Err(ScanlineError::InvalidAngleRange { theta0, theta1 });
        }
        if !(cell.is_finite() && cell > 0.0) {
            return Err(ScanlineError::InvalidCellSize { value: cell });
        }
        polygon.validate()?;
        let span = (theta1 - theta0).min(std::f64::consts::TAU);
        let r = polygon.max_radius();
        // Step count so that r * (span / n) / 2 <= cell / 4.
        let n_f = (span * r * 2.0 / cell).ceil().max(1.0);
        if n_f > 1.0e6 {
            return Err(ScanlineError::ShapeTooLarge {
                axis: "theta",
                extent: n_f,
                limit: 1_000_000,
            });
        }
        let n = n_f as usize;
        let step = span / n as f64;
        // A point at radius <= r moves at most r * step / 2 between a mid-angle and the ends of
        // its step (chord <= arc); a little slack covers rounding in the rotated vertices.
        let margin = r * step * 0.5 + cell * 1e-9 + r * 1e-12;
        let polys: Vec<Polygon> = (0..n)
            .map(|k| polygon.rotated(theta0 + (k as f64 + 0.5) * step))
            .collect();
        Shape::from_polygons_margin(&polys, cell, Some(margin))
    }

    /// The cells of `region` as offsets from the reference cell `reference = (i, j)`.
    pub fn from_region(region: &Region, reference: (i64, i64)) -> Shape {
        let h = region.height() as i32;
        let Some(j_lo) = (0..h).find(|&j| !region.row(j).is_empty()) else {
            return Shape::empty();
        };
        let j_hi = (0..h)
            .rev()
            .find(|&j| !region.row(j).is_empty())
            .unwrap_or(j_lo);
        let mut offsets = Vec::with_capacity((j_hi - j_lo + 2) as usize);
        let mut runs = Vec::new();
        offsets.push(0);
        let ri = reference.0.clamp(-i64::from(MAX_SIDE), i64::from(MAX_SIDE)) as i32;
        let rj = reference.1.clamp(-i64::from(MAX_SIDE), i64::from(MAX_SIDE)) as i32;
        for j in j_lo..=j_hi {
            runs.extend(
                region
                    .row(j)
                    .iter()
                    .map(|r| Run::new(r.start - ri, r.end - ri)),
            );
            offsets.push(runs.len() as u32);
        }
        Shape {
            dy_min: j_lo - rj,
            offsets,
            runs,
        }
    }

    /// A shape from cell offsets `(dx, dy)` (any order, duplicates allowed; each within
    /// `±MAX_SIDE/2`, others ignored).
    pub fn from_offsets(cells: &[(i32, i32)]) -> Shape {
        let lim = (MAX_SIDE / 2) as i32;
        let ok: Vec<(i32, i32)> = cells
            .iter()
            .copied()
            .filter(|c| c.0.abs() <= lim && c.1.abs() <= lim)
            .collect();
        if ok.is_empty() {
            return Shape::empty();
        }
        let (xmin, ymin) = ok
            .iter()
            .fold((i32::MAX, i32::MAX), |a, c| (a.0.min(c.0), a.1.min(c.1)));
        let (xmax, ymax) = ok
            .iter()
            .fold((i32::MIN, i32::MIN), |a, c| (a.0.max(c.0), a.1.max(c.1)));
        let mut b = crate::RegionBuilder::new((xmax - xmin + 1) as u32, (ymax - ymin + 1) as u32);
        for c in &ok {
            b.push_cell(i64::from(c.0 - xmin), i64::from(c.1 - ymin));
        }
        Shape::from_region(&b.build(), (-i64::from(xmin), -i64::from(ymin)))
    }

    /// The disk of radius `r` cells: offsets with `dx² + dy² <= r²` (non-finite or negative `r`
    /// gives the single reference cell; `r` is capped at `MAX_SIDE / 4`).
    pub fn disk(r: f64) -> Shape {
        let r = if r.is_finite() && r > 0.0 {
            r.min(f64::from(MAX_SIDE / 4))
        } else {
            0.0
        };
        let k = r.floor() as i32;
        let mut offsets = vec![0u32];
        let mut runs = Vec::with_capacity(2 * k as usize + 1);
        for dy in -k..=k {
            let dyf = f64::from(dy);
            // Largest dx with dx² + dy² <= r².
            let mut dx = (r * r - dyf * dyf).max(0.0).sqrt().floor() as i32;
            while f64::from(dx + 1).powi(2) + dyf * dyf <= r * r {
                dx += 1;
            }
            while dx >= 0 && f64::from(dx).powi(2) + dyf * dyf > r * r {
                dx -= 1;
            }
            if dx >= 0 {
                runs.push(Run::new(-dx, dx + 1));
            }
            offsets.push(runs.len() as u32);
        }
        Shape {
            dy_min: -k,
            offsets,
            runs,
        }
        .trimmed()
    }

    /// Removes empty rows at either end.
    fn trimmed(self) -> Shape {
        let (lo, hi) = match (
            self.rows().find(|r| !r.1.is_empty()),
            self.rows().filter(|r| !r.1.is_empty()).last(),
        ) {
            (Some(a), Some(b)) => (a.0, b.0),
            _ => return Shape::empty(),
        };
        let mut offsets = vec![0u32];
        let mut runs = Vec::with_capacity(self.runs.len());
        for (_, row) in self.rows().filter(|r| (lo..=hi).contains(&r.0)) {
            runs.extend_from_slice(row);
            offsets.push(runs.len() as u32);
        }
        Shape {
            dy_min: lo,
            offsets,
            runs,
        }
    }

    /// The shape dilated by a disk of radius `r` cells (see [`Shape::disk`]): every offset within
    /// centre distance `r` of a shape cell. Use to add a clearance margin.
    pub fn dilated(&self, r: f64) -> Shape {
        let Some((lo, hi)) = self.bbox() else {
            return Shape::empty();
        };
        let disk = Shape::disk(r);
        let k = disk.bbox().map_or(0, |(_, h)| h.0);
        let (w, h) = (
            (hi.0 - lo.0 + 1 + 2 * k) as u32,
            (hi.1 - lo.1 + 1 + 2 * k) as u32,
        );
        let reference = (i64::from(k - lo.0), i64::from(k - lo.1));
        let region = self.to_region(w, h, reference);
        let grown = crate::cspace_obstacle(&region, &disk).0;
        Shape::from_region(&grown, reference)
    }

    /// The shape reflected through the reference cell: offsets `(-dx, -dy)`.
    pub fn reflected(&self) -> Shape {
        let mut offsets = vec![0u32];
        let mut runs = Vec::with_capacity(self.runs.len());
        let rows: Vec<(i32, &[Run])> = self.rows().collect();
        let mut dy_min = 0;
        for (k, (dy, row)) in rows.iter().rev().enumerate() {
            if k == 0 {
                dy_min = -dy;
            }
            runs.extend(row.iter().rev().map(|r| Run::new(1 - r.end, 1 - r.start)));
            offsets.push(runs.len() as u32);
        }
        Shape {
            dy_min,
            offsets,
            runs,
        }
    }

    /// The shape's cells placed with the reference cell at `reference`, on a `width × height`
    /// grid (clipped).
    pub fn to_region(&self, width: u32, height: u32, reference: (i64, i64)) -> Region {
        let mut w = RowWriter::with_capacity(width, height, self.runs.len());
        for j in 0..i64::from(w.height()) {
            for r in self.row(j - reference.1) {
                w.push_clipped(
                    i64::from(r.start) + reference.0,
                    i64::from(r.end) + reference.0,
                );
            }
            w.end_row();
        }
        w.finish()
    }

    /// Rows `(dy, runs of dx)` from `dy_min` to `dy_max` (rows in between may be empty).
    pub fn rows(&self) -> impl Iterator<Item = (i32, &[Run])> + '_ {
        self.offsets.windows(2).enumerate().map(move |(k, w)| {
            (
                self.dy_min + k as i32,
                &self.runs[w[0] as usize..w[1] as usize],
            )
        })
    }

    /// The runs of row `dy` (empty outside the shape).
    pub fn row(&self, dy: i64) -> &[Run] {
        let k = dy - i64::from(self.dy_min);
        if k < 0 || k as usize + 1 >= self.offsets.len() {
            return &[];
        }
        let k = k as usize;
        &self.runs[self.offsets[k] as usize..self.offsets[k + 1] as usize]
    }

    /// First row offset `dy_min` (0 for the empty shape).
    pub fn dy_min(&self) -> i32 {
        self.dy_min
    }

    /// Number of stored rows.
    pub fn row_count(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Number of runs.
    pub fn run_count(&self) -> usize {
        self.runs.len()
    }

    /// Number of cells.
    pub fn area(&self) -> u64 {
        self.runs.iter().map(|r| u64::from(r.len())).sum()
    }

    /// True without cells.
    pub fn is_empty(&self) -> bool {
        self.runs.is_empty()
    }

    /// True when offset `(dx, dy)` is a cell of the shape.
    pub fn contains(&self, dx: i64, dy: i64) -> bool {
        let row = self.row(dy);
        let k = row.partition_point(|r| i64::from(r.end) <= dx);
        row.get(k).is_some_and(|r| i64::from(r.start) <= dx)
    }

    /// True when every cell of `other` is a cell of `self`.
    pub fn contains_shape(&self, other: &Shape) -> bool {
        other.rows().all(|(dy, row)| {
            let mine = self.row(i64::from(dy));
            row.iter().all(|r| {
                let k = mine.partition_point(|m| m.end <= r.start);
                mine.get(k)
                    .is_some_and(|m| m.start <= r.start && r.end <= m.end)
            })
        })
    }

    /// Offsets bounding box `((dx_min, dy_min), (dx_max, dy_max))`, inclusive, or `None`.
    pub fn bbox(&self) -> Option<((i32, i32), (i32, i32))> {
        let mut it = self.rows().filter(|r| !r.1.is_empty());
        let first = it.next()?;
        let mut lo = (i32::MAX, first.0);
        let mut hi = (i32::MIN, first.0);
        for (dy, row) in std::iter::once(first).chain(it) {
            hi.1 = dy;
            lo.0 = lo.0.min(row[0].start);
            hi.0 = hi.0.max(row[row.len() - 1].end - 1);
        }
        Some((lo, hi))
    }

    /// Iterator over all cell offsets `(dx, dy)` (slow; for tests and small shapes).
    pub fn cells(&self) -> impl Iterator<Item = (i32, i32)> + '_ {
        self.rows().flat_map(|(dy, row)| {
            row.iter()
                .flat_map(move |r| (r.start..r.end).map(move |dx| (dx, dy)))
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn disk_areas() {
        assert_eq!(Shape::disk(0.0).area(), 1);
        assert_eq!(Shape::disk(1.0).area(), 5);
        assert_eq!(Shape::disk(1.5).area(), 9);
        assert_eq!(Shape::disk(2.0).area(), 13);
        assert_eq!(Shape::disk(f64::NAN).area(), 1);
        assert_eq!(Shape::disk(-3.0).area(), 1);
    }

    #[test]
    fn reference_at_cell_centre() {
        // A tiny square around the reference point covers only the reference cell.
        let p = Polygon::rect([-0.01, -0.01], [0.01, 0.01]);
        let s = Shape::from_polygon(&p, 0.1, Coverage::Conservative).unwrap();
        assert_eq!(s.cells().collect::<Vec<_>>(), vec![(0, 0)]);
        // A square from the reference point to +x,+y by 0.2 m: centres (0,0)? No: boundary rule
        // puts centre (0, 0) on the left/bottom edge, so it is in.
        let q = Polygon::rect([0.0, 0.0], [0.2, 0.2]);
        let s = Shape::from_polygon(&q, 0.1, Coverage::CellCentre).unwrap();
        assert_eq!(
            s.cells().collect::<Vec<_>>(),
            vec![(0, 0), (1, 0), (0, 1), (1, 1)]
        );
    }

    #[test]
    fn reflect_and_offsets() {
        let s = Shape::from_offsets(&[(0, 0), (1, 0), (2, 0), (-1, 3)]);
        let r = s.reflected();
        let mut cells: Vec<_> = r.cells().collect();
        cells.sort();
        assert_eq!(cells, vec![(-2, 0), (-1, 0), (0, 0), (1, -3)]);
        assert_eq!(s.bbox(), Some(((-1, 0), (2, 3))));
        assert_eq!(r.reflected(), s);
    }

    #[test]
    fn dilated_grows() {
        let s = Shape::from_offsets(&[(0, 0)]);
        assert_eq!(s.dilated(1.0), Shape::disk(1.0));
        let t = Shape::from_offsets(&[(5, -7), (6, -7)]).dilated(1.0);
        assert_eq!(t.area(), 8);
        assert!(t.contains(5, -8) && t.contains(7, -7) && !t.contains(7, -8));
    }

    #[test]
    fn bad_inputs() {
        let p = Polygon::rect([0.0, 0.0], [1.0, 1.0]);
        assert!(matches!(
            Shape::from_polygon(&p, 0.0, Coverage::CellCentre),
            Err(ScanlineError::InvalidCellSize { .. })
        ));
        assert!(matches!(
            Shape::swept(&p, 1.0, 0.0, 0.1),
            Err(ScanlineError::InvalidAngleRange { .. })
        ));
        assert!(matches!(
            Shape::swept(&p, f64::NAN, 0.0, 0.1),
            Err(ScanlineError::InvalidAngleRange { .. })
        ));
        let far = Polygon::rect([1e9, 0.0], [1e9 + 1.0, 1.0]);
        assert!(matches!(
            Shape::from_polygon(&far, 1.0, Coverage::CellCentre),
            Err(ScanlineError::ShapeTooLarge { axis: "x", .. })
        ));
        assert!(matches!(
            Shape::from_polygon(&p, 1e-9, Coverage::CellCentre),
            Err(ScanlineError::ShapeTooLarge { .. })
        ));
        assert!(
            Shape::from_polygon(&Polygon::default(), 0.1, Coverage::CellCentre)
                .unwrap()
                .is_empty()
        );
    }
}
