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
    /// The grasp-plane window cannot be built.
    #[error("cannot build the grasp-plane window: {reason}")]
    Window {
        /// What is wrong and what to change.
        reason: String,
    },
    /// A solid's mesh is malformed.
    #[error("solid {object:?}: {source}")]
    Solid {
        /// The solid's name.
        object: String,
        /// What is wrong with it.
        #[source]
        source: Box<ProjectionError>,
    },
    /// A grasp feature's polygon cannot be rasterised.
    #[error("cannot rasterise the grasp feature {face}: {reason}; check the part's face polygons")]
    Feature {
        /// `"face_a"` or `"face_b"`.
        face: &'static str,
        /// The rasteriser's complaint.
        reason: String,
    },
}
