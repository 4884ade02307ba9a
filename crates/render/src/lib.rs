//! SVG figures of projections, C-space slices and plans.
//!
//! (Under construction.)
