//! Run-length (scan-line) regions on a 2-D grid and C-space slice operations.
//!
//! (Under construction.)
