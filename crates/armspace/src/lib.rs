//! Arm collisions in the grasp plane: joint 1-3 regions and wrist circles.
//!
//! (Under construction.)
