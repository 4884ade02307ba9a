//! Run-length (scan-line) regions on a 2-D grid and the C-space slice operations of HANDEY.
//!
//! A [`Frame`] maps plane coordinates (metres) to grid cells; a [`Region`] is a set of cells
//! stored as sorted, disjoint, half-open [`Run`]s per row in one flat buffer. [`rasterize`] turns
//! [`Polygon`]s (even-odd rule, holes as extra rings) into regions by cell centres or
//! conservatively; a [`Shape`] is a moving region relative to a reference cell, and
//! [`cspace_obstacle`] / [`CspaceSlice`] compute its C-space obstacle `O ⊕ −R` from run pairs
//! (the paper's "C-spaces for scan-converted objects"). Morphology ([`dilate_disk`],
//! [`erode_disk`]), connectivity ([`components`], [`flood_fill`], [`StackSearch`] over a lazily
//! built stack of θ slices) complete it. The crate knows nothing of 3-D.
//!
//! The `dense` module (hidden from these docs: tests, benchmarks and fuzz targets only) holds
//! the dense-bitmap reference of every operation, the obvious version the run-length code is
//! checked against.
//!
//! ```
//! use handey_scanline::{cspace_obstacle, rasterize, Coverage, Frame, Polygon, Shape};
//! let frame = Frame::new([0.0, 0.0], 0.01, 100, 100)?; // 1 m x 1 m, 1 cm cells
//! let wall = Polygon::rect([0.40, 0.0], [0.45, 0.60]);
//! let obstacles = rasterize(&wall, &frame, Coverage::Conservative)?;
//! // A 10 cm x 2 cm finger centred on the reference point.
//! let finger = Shape::from_polygon(&Polygon::rect([-0.05, -0.01], [0.05, 0.01]), 0.01, Coverage::Conservative)?;
//! let (forbidden, stats) = cspace_obstacle(&obstacles, &finger);
//! let (i, j) = frame.cell_of([0.30, 0.30]);
//! assert!(!forbidden.contains(i, j)); // 30 cm: 5 cm of finger ends well before the wall
//! let (i, j) = frame.cell_of([0.37, 0.30]);
//! assert!(forbidden.contains(i, j));
//! assert!(stats.run_pairs > 0);
//! # Ok::<(), handey_scanline::ScanlineError>(())
//! ```

mod bits;
mod chains;
mod connect;
mod cspace;
#[doc(hidden)]
pub mod dense;
mod error;
mod frame;
mod morph;
mod raster;
mod region;
mod shape;

pub use connect::{Labels, StackHit, StackSearch, StackStep, components, flood_fill};
pub use cspace::{
    CspaceSlice, CspaceStats, cspace_obstacle, cspace_obstacle_per_pair, cspace_obstacle_uncached,
};
pub use error::ScanlineError;
pub use frame::{Frame, MAX_CELLS, MAX_SIDE};
pub use morph::{dilate_disk, erode_disk};
pub use raster::{Coverage, Polygon, rasterize, rasterize_many};
pub use region::{Region, RegionBuilder, Run};
pub use shape::Shape;
