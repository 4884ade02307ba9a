//! URDF kinematic chains, analytic IK and the offline orientation-range tables.
//!
//! (Under construction.)
