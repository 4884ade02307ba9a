//! Projection of polyhedra into the grasp plane per gripper part, as scan-line regions.
//!
//! (Under construction.)

mod error;
mod grid;
#[cfg(test)]
mod reference_tests;
mod solid;

pub use error::ProjectionError;
pub use solid::{ProjectionStats, Slab};
