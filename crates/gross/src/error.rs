//! The crate's error type.

use crate::model::Body;

/// Which end of a requested motion a message is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Endpoint {
    /// The start configuration.
    Start,
    /// The goal configuration.
    Goal,
}

impl std::fmt::Display for Endpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Endpoint::Start => "start",
            Endpoint::Goal => "goal",
        })
    }
}

/// Errors of the gross-motion planner.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GrossError {
    /// A joint value of the start or goal is NaN or infinite.
    #[error(
        "bad input: {which} configuration: joint {joint} is {value} (not finite); give finite radians"
    )]
    NonFinite {
        /// Start or goal.
        which: Endpoint,
        /// Joint number, 1-based.
        joint: usize,
        /// The value given.
        value: f64,
    },
    /// A joint value of the start or goal lies outside the joint's limits.
    #[error(
        "bad input: {which} configuration outside the joint limits: joint {joint} = {value:.6} rad, \
         limits [{lower:.6}, {upper:.6}] rad; move it into the limits"
    )]
    OutsideLimits {
        /// Start or goal.
        which: Endpoint,
        /// Joint number, 1-based.
        joint: usize,
        /// The value given, radians.
        value: f64,
        /// The joint's lower limit, radians.
        lower: f64,
        /// The joint's upper limit, radians.
        upper: f64,
    },
    /// The start or goal configuration is in collision.
    #[error(
        "bad input: {which} configuration in collision: {body} touches obstacle `{obstacle}`; \
         choose a collision-free {which} configuration"
    )]
    InCollision {
        /// Start or goal.
        which: Endpoint,
        /// The moving body in contact.
        body: Body,
        /// The obstacle's name.
        obstacle: String,
    },
    /// The planner exhausted its iterations without connecting start and goal.
    #[error(
        "no collision-free joint-space path found within {iterations} iterations (trees of \
         {start_nodes} and {goal_nodes} configurations, seed {seed}); raise max_iterations or \
         try another seed, or start and goal may lie in disconnected free regions"
    )]
    NoPath {
        /// Iterations run.
        iterations: usize,
        /// Configurations in the tree rooted at the start.
        start_nodes: usize,
        /// Configurations in the tree rooted at the goal.
        goal_nodes: usize,
        /// The seed used.
        seed: u64,
    },
    /// A planner or resolution setting is out of range.
    #[error("invalid setting {field} = {value}: {problem}")]
    InvalidSettings {
        /// The setting's name.
        field: &'static str,
        /// The value given.
        value: f64,
        /// What is wrong and what to give instead.
        problem: &'static str,
    },
    /// An obstacle, the gripper or the held part cannot be used as a collision solid.
    #[error("{what}: {problem}")]
    InvalidSolid {
        /// Which solid (obstacle name, `held part NAME`, `gripper`).
        what: String,
        /// What is wrong and what to fix.
        problem: String,
    },
    /// A joint path was built from no configurations.
    #[error("a joint path needs at least one configuration")]
    EmptyPath,
}

/// Result alias of this crate.
pub type Result<T, E = GrossError> = std::result::Result<T, E>;
