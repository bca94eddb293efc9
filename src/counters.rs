//! The counters the paper distinguishes.

use serde::{Deserialize, Serialize};

/// Policy interactions (one per action, whatever its duration) versus
/// environment steps (one per executed simulator step).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Counters {
    /// Actions the policy chose.
    pub policy_interactions: u64,
    /// Simulator steps executed (a planner action counts each sample).
    pub env_steps: u64,
    /// Actions routed to the planner.
    pub planner_actions: u64,
    /// Planner actions whose straight line was free (no sampling planner).
    pub straight_line_actions: u64,
    /// Planner actions that failed (invalid target or no path).
    pub planner_failures: u64,
    /// Episodes started.
    pub episodes: u64,
}
