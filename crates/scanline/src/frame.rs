//! [`Frame`]: the map from plane coordinates in metres to grid cells.

use crate::ScanlineError;

/// Largest number of cells a [`Frame`] may have: 2^28 (268 435 456).
pub const MAX_CELLS: u64 = 1 << 28;

/// Largest width or height, in cells, of a [`Frame`], [`Region`](crate::Region) or
/// [`Shape`](crate::Shape): 2^20. Keeps every cell index and offset sum well inside `i32`.
pub const MAX_SIDE: u32 = 1 << 20;

/// A grid laid on the plane: cell `(i, j)` spans `x0 + i·h .. x0 + (i+1)·h` in x and
/// `y0 + j·h .. y0 + (j+1)·h` in y, where `origin = [x0, y0]` (metres) and `cell = h` (metres).
/// Row `j` is the y index. Cells are `0 <= i < width`, `0 <= j < height`.
///
/// ```
/// use handey_scanline::Frame;
/// let frame = Frame::new([-1.0, 0.0], 0.5, 4, 2)?;
/// assert_eq!(frame.cell_of([-0.9, 0.7]), (0, 1));
/// assert_eq!(frame.cell_center(0, 1), [-0.75, 0.75]);
/// assert!(frame.contains_cell(3, 1) && !frame.contains_cell(4, 0));
/// # Ok::<(), handey_scanline::ScanlineError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Lower-left corner of cell (0, 0), metres.
    pub origin: [f64; 2],
    /// Side length of a (square) cell, metres.
    pub cell: f64,
    /// Number of cells along x.
    pub width: u32,
    /// Number of cells along y (rows).
    pub height: u32,
}

impl Frame {
    /// Checks and builds a frame: origin finite, `cell` finite and > 0, `1 <= width, height <=`
    /// [`MAX_SIDE`] and `width · height <=` [`MAX_CELLS`].
    pub fn new(
        origin: [f64; 2],
        cell: f64,
        width: u32,
        height: u32,
    ) -> Result<Frame, ScanlineError> {
        Frame::check(origin, cell, width, height)?;
        let cells = u64::from(width) * u64::from(height);
        if cells > MAX_CELLS {
            return Err(ScanlineError::GridTooLarge {
                width: u64::from(width),
                height: u64::from(height),
                cells,
                limit: MAX_CELLS,
            });
        }
        Ok(Frame {
            origin,
            cell,
            width,
            height,
        })
    }

    /// Checks a frame built by hand (the fields are public): finite origin, finite positive
    /// cell, `1 <= width, height <=` [`MAX_SIDE`]. Unlike [`Frame::new`] it does not apply the
    /// [`MAX_CELLS`] limit (run-length work does not grow with the cell count).
    pub fn validate_geometry(&self) -> Result<(), ScanlineError> {
        Frame::check(self.origin, self.cell, self.width, self.height)
    }

    fn check(origin: [f64; 2], cell: f64, width: u32, height: u32) -> Result<(), ScanlineError> {
        for (field, value) in [("origin.x", origin[0]), ("origin.y", origin[1])] {
            if !value.is_finite() {
                return Err(ScanlineError::InvalidFrame {
                    field,
                    value,
                    reason: "the origin must be finite (metres)",
                });
            }
        }
        if !(cell.is_finite() && cell > 0.0) {
            return Err(ScanlineError::InvalidFrame {
                field: "cell",
                value: cell,
                reason: "the cell size must be finite and > 0 (metres)",
            });
        }
        for (field, value) in [("width", width), ("height", height)] {
            if value == 0 || value > MAX_SIDE {
                return Err(ScanlineError::InvalidFrame {
                    field,
                    value: f64::from(value),
                    reason: "must be between 1 and 2^20 cells",
                });
            }
        }
        Ok(())
    }

    /// The cell containing point `p` (metres): `(floor((x - x0)/h), floor((y - y0)/h))`. The
    /// cell may lie outside the frame (see [`Frame::contains_cell`]); non-finite coordinates
    /// saturate (NaN gives 0).
    pub fn cell_of(&self, p: [f64; 2]) -> (i64, i64) {
        (
            ((p[0] - self.origin[0]) / self.cell).floor() as i64,
            ((p[1] - self.origin[1]) / self.cell).floor() as i64,
        )
    }

    /// Centre of cell `(i, j)` in metres: `x0 + (i + 1/2)·h`, `y0 + (j + 1/2)·h`.
    pub fn cell_center(&self, i: i64, j: i64) -> [f64; 2] {
        [
            center_coord(self.origin[0], self.cell, i),
            center_coord(self.origin[1], self.cell, j),
        ]
    }

    /// True when `0 <= i < width` and `0 <= j < height`.
    pub fn contains_cell(&self, i: i64, j: i64) -> bool {
        (0..i64::from(self.width)).contains(&i) && (0..i64::from(self.height)).contains(&j)
    }
}

/// The one formula for a cell-centre coordinate, shared by the run-length rasteriser and the dense
/// reference so that both compare against bit-identical values.
#[inline]
pub(crate) fn center_coord(origin: f64, cell: f64, i: i64) -> f64 {
    origin + (i as f64 + 0.5) * cell
}

/// The one formula for a cell-boundary coordinate (`x0 + i·h`), shared like [`center_coord`].
#[inline]
pub(crate) fn boundary_coord(origin: f64, cell: f64, i: i64) -> f64 {
    origin + i as f64 * cell
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_frames() {
        assert!(matches!(
            Frame::new([f64::NAN, 0.0], 1.0, 1, 1),
            Err(ScanlineError::InvalidFrame {
                field: "origin.x",
                ..
            })
        ));
        assert!(matches!(
            Frame::new([0.0, 0.0], 0.0, 1, 1),
            Err(ScanlineError::InvalidFrame { field: "cell", .. })
        ));
        assert!(matches!(
            Frame::new([0.0, 0.0], f64::INFINITY, 1, 1),
            Err(ScanlineError::InvalidFrame { field: "cell", .. })
        ));
        assert!(matches!(
            Frame::new([0.0, 0.0], 1.0, 0, 1),
            Err(ScanlineError::InvalidFrame { field: "width", .. })
        ));
        let err = Frame::new([0.0, 0.0], 1.0, 1 << 15, 1 << 15).unwrap_err();
        assert!(matches!(err, ScanlineError::GridTooLarge { cells, .. } if cells == 1 << 30));
        assert!(err.to_string().contains("268435456"), "{err}");
    }

    #[test]
    fn cell_mapping() {
        let f = Frame::new([1.0, 2.0], 0.25, 8, 4).unwrap();
        assert_eq!(f.cell_of([1.0, 2.0]), (0, 0));
        assert_eq!(f.cell_of([0.99, 2.26]), (-1, 1));
        assert_eq!(f.cell_center(1, 2), [1.375, 2.625]);
        assert!(!f.contains_cell(-1, 0));
        assert!(!f.contains_cell(0, 4));
    }
}
