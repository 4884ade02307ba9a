//! The pick-and-place problem: polyhedra, poses, gripper, robot, resolution; loaded from RON and validated.
//!
//! (Under construction.)
