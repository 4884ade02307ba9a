//! The crate's error type.

use thiserror::Error;

/// What can go wrong while projecting obstacles into the grasp plane.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ProjectionError {
    /// A triangle refers to a vertex that does not exist.
    #[error(
        "triangle {triangle} refers to vertex {index}, but the solid has only {vertex_count} \
         vertices; fix the mesh's triangle indices"
    )]
    VertexIndex {
        /// Index of the offending triangle.
        triangle: usize,
        /// The out-of-range vertex index.
        index: u32,
        /// Number of vertices of the solid.
        vertex_count: usize,
    },
}
