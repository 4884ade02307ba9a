//! The crate's one error type, [`RenderError`].

/// Why a drawing could not take an item: each variant names the item and says what to fix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// The [`LayerId`](crate::LayerId) was not returned by `layer` on this view.
    #[error(
        "{kind} `{name}`: layer {layer} does not exist in this view (it has {layer_count} layers); \
         use a LayerId returned by View3d::layer on the same view"
    )]
    UnknownLayer {
        /// "mesh", "polyline" or "marker".
        kind: &'static str,
        /// The item's name or label.
        name: String,
        /// The layer index given.
        layer: usize,
        /// How many layers the view has.
        layer_count: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error(
        "{kind} `{name}`: coordinate {axis} of point {index} is {value}; \
         every coordinate must be a finite number of metres (world frame)"
    )]
    NonFiniteCoordinate {
        /// "mesh", "polyline" or "marker".
        kind: &'static str,
        /// The item's name or label.
        name: String,
        /// The index of the vertex or point.
        index: usize,
        /// 'x', 'y' or 'z'.
        axis: char,
        /// The offending value.
        value: f64,
    },
    /// A triangle refers to a vertex the mesh does not have.
    #[error(
        "mesh `{mesh}`: triangle {triangle} refers to vertex {vertex}, but the mesh has only \
         {vertex_count} vertices; indices are 0-based into the mesh's own vertex list"
    )]
    TriangleIndexOutOfRange {
        /// The mesh's name.
        mesh: String,
        /// The index of the triangle.
        triangle: usize,
        /// The vertex index it uses.
        vertex: u32,
        /// How many vertices the mesh has.
        vertex_count: usize,
    },
    /// A colour is not a CSS hex colour.
    #[error(
        "{kind} `{name}`: colour {colour:?} is not a CSS hex colour; \
         write it as \"#rgb\" or \"#rrggbb\", e.g. \"#b03030\""
    )]
    BadColour {
        /// "mesh", "polyline" or "marker".
        kind: &'static str,
        /// The item's name or label.
        name: String,
        /// The colour given.
        colour: String,
    },
    /// An opacity outside `0..=1` (or NaN).
    #[error(
        "mesh `{mesh}`: opacity {opacity} is outside 0..=1; use 1 for opaque, \
         e.g. 0.4 for see-through"
    )]
    BadOpacity {
        /// The mesh's name.
        mesh: String,
        /// The opacity given.
        opacity: f64,
    },
    /// A polyline without points.
    #[error("polyline `{name}` has no points; give at least one point (or use View3d::marker)")]
    EmptyPolyline {
        /// The polyline's name.
        name: String,
    },
    /// A [`JointMap`](crate::JointMap) range that is not finite or not increasing.
    #[error(
        "joint map: the joint-{joint} range [{lo}, {hi}] is not a finite, increasing interval; \
         give the joint's limits in radians with lower < upper"
    )]
    BadJointRange {
        /// 1 (x axis) or 2 (y axis).
        joint: u8,
        /// The lower end given.
        lo: f64,
        /// The upper end given.
        hi: f64,
    },
    /// A [`JointMap`](crate::JointMap) with no cells or too many.
    #[error(
        "joint map: {n1} × {n2} cells; give at least one cell per joint and at most {max} cells \
         in all (use coarser cells)"
    )]
    BadCellCount {
        /// Cells along joint 1.
        n1: usize,
        /// Cells along joint 2.
        n2: usize,
        /// The most cells a map takes.
        max: usize,
    },
    /// A joint-space point is NaN or infinite.
    #[error(
        "{kind} `{name}`: joint {joint} of point {index} is {value}; \
         every joint value must be a finite number of radians"
    )]
    NonFiniteJoint {
        /// "joint-map path" or "joint-map marker".
        kind: &'static str,
        /// The item's name or label.
        name: String,
        /// The index of the point.
        index: usize,
        /// 1 or 2.
        joint: u8,
        /// The offending value.
        value: f64,
    },
    /// A joint-map path without points.
    #[error("joint-map path `{name}` has no points; give at least one (or use JointMap::marker)")]
    EmptyJointPath {
        /// The path's name.
        name: String,
    },
}
