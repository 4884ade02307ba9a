//! Projection of polyhedra into the grasp plane per gripper part, as scan-line regions.
//!
//! (Under construction.)
