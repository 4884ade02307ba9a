//! The crate's error type, [`ScanlineError`].

/// Everything that can go wrong in `handey-scanline`.
///
/// Every variant names the offending input (ring and vertex index, frame field, value) and the
/// message says what to change.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ScanlineError {
    /// A polygon vertex has a NaN or infinite coordinate.
    #[error(
        "polygon ring {ring}, vertex {vertex}: coordinate ({x}, {y}) is not finite; \
         every vertex must have finite coordinates in metres"
    )]
    NonFiniteVertex {
        /// Index of the ring in the polygon.
        ring: usize,
        /// Index of the vertex in the ring.
        vertex: usize,
        /// The vertex's x coordinate as given.
        x: f64,
        /// The vertex's y coordinate as given.
        y: f64,
    },
    /// A frame's origin or cell size is not usable.
    #[error("frame {field} = {value} is invalid: {reason}")]
    InvalidFrame {
        /// Which field (`origin.x`, `origin.y`, `cell`, `width`, `height`).
        field: &'static str,
        /// The value given.
        value: f64,
        /// What is wrong and what is expected.
        reason: &'static str,
    },
    /// A frame would have more cells than [`MAX_CELLS`](crate::MAX_CELLS).
    #[error(
        "frame of {width} x {height} = {cells} cells exceeds the limit of {limit} cells (2^28); \
         use a coarser cell size or a smaller area"
    )]
    GridTooLarge {
        /// Requested width in cells.
        width: u64,
        /// Requested height in cells.
        height: u64,
        /// Their product.
        cells: u64,
        /// The limit, [`MAX_CELLS`](crate::MAX_CELLS).
        limit: u64,
    },
    /// A cell size (for a [`Shape`](crate::Shape)) is not finite and positive.
    #[error("cell size {value} is invalid: it must be finite and > 0 (metres)")]
    InvalidCellSize {
        /// The value given.
        value: f64,
    },
    /// A moving shape would span more cells than [`MAX_SIDE`](crate::MAX_SIDE) along one axis,
    /// or lie farther than that from its reference cell.
    #[error(
        "shape spans about {extent} cells along {axis} (or lies that far from its reference \
         point), more than the limit of {limit}; use a coarser cell size, a smaller shape, or \
         coordinates relative to the reference point"
    )]
    ShapeTooLarge {
        /// `"x"` or `"y"`.
        axis: &'static str,
        /// Extent in cells (approximate).
        extent: f64,
        /// The limit, [`MAX_SIDE`](crate::MAX_SIDE).
        limit: u32,
    },
    /// An orientation range is not finite or is reversed.
    #[error(
        "angle range [{theta0}, {theta1}] rad is invalid: both ends must be finite and \
         theta0 <= theta1"
    )]
    InvalidAngleRange {
        /// Start of the range (radians).
        theta0: f64,
        /// End of the range (radians).
        theta1: f64,
    },
}
