//! The HANDEY grasp planner: C-space search for approach, grasp and departure points.
//!
//! (Under construction.)
