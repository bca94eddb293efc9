//! The settings of the augmented environment: how rewards along a planned
//! trajectory are aggregated, what invalid targets and failed planner
//! actions do, the planning budget.

use serde::{Deserialize, Serialize};

use super::InvalidTargetHandling;
use crate::{Error, PlanningBudget, Result};

/// How the rewards along a planned trajectory become one reward.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RewardAggregation {
    /// `sum_i gamma^i r_i` (consistent with a `gamma^H` critic target).
    #[default]
    Discounted,
    /// `sum_i r_i`, the paper's plain sum.
    Sum,
}

/// What a failed planner action does with its one env step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum PlannerFailureHandling {
    /// Hold the current joint positions for one step (MoPA-RL).
    #[default]
    Hold,
    /// Take one direct step toward the goal, scaled so that its largest
    /// joint displacement is `max_step` (rad).
    ClippedStep {
        /// Largest joint displacement of the step (rad).
        max_step: f64,
    },
}

/// Settings of [`AugmentedEnv`](super::AugmentedEnv); defaults follow the paper and MoPA-RL.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AugmentedEnvSettings {
    /// Discount used to aggregate rewards along a trajectory.
    pub gamma: f64,
    /// Discounted or plain sum.
    pub reward_aggregation: RewardAggregation,
    /// Invalid-goal handling.
    pub invalid_target: InvalidTargetHandling,
    /// Planner-failure handling.
    pub planner_failure: PlannerFailureHandling,
    /// Reward added to a failed planner action (0 = none).
    pub failure_penalty: f64,
    /// Reward added to a planner action whose target was not a valid state
    /// and was replaced by a valid goal (`invalid_target`), so that asking
    /// for a state inside an obstacle is not free (0 = none). It is added
    /// to the action's reward, not to any executed step's.
    pub adjusted_target_penalty: f64,
    /// Try the straight joint-space line before calling the planner.
    pub interpolate_first: bool,
    /// Budget of one planner call.
    pub planning_budget: PlanningBudget,
    /// Largest escape (L-infinity, rad) from a start state that the
    /// physics left in contact (valid only under the simulator's
    /// [`Simulator::contact_tolerant_checker`](crate::Simulator::contact_tolerant_checker)) to the valid state the plan
    /// starts from; 0 turns escapes off, so such starts fail as
    /// `invalid_start`.
    pub start_escape_distance: f64,
    /// Record every executed sample (for trajectory reuse and renders).
    pub record_samples: bool,
}

impl Default for AugmentedEnvSettings {
    fn default() -> Self {
        Self {
            gamma: 0.99,
            reward_aggregation: RewardAggregation::Discounted,
            invalid_target: InvalidTargetHandling::default(),
            planner_failure: PlannerFailureHandling::default(),
            failure_penalty: 0.0,
            adjusted_target_penalty: 0.0,
            interpolate_first: true,
            planning_budget: PlanningBudget::default(),
            start_escape_distance: 0.3,
            record_samples: true,
        }
    }
}

impl AugmentedEnvSettings {
    /// Checks value ranges; errors name the field.
    pub fn validate(&self) -> Result<()> {
        let err = |f: &str, m: &str| Err(Error::config("<config>", format!("env.{f}"), m));
        if !(self.gamma > 0.0 && self.gamma <= 1.0) {
            return err("gamma", "expected 0 < gamma <= 1");
        }
        self.planning_budget.validate()?;
        self.invalid_target.validate()?;
        if !(self.start_escape_distance.is_finite() && self.start_escape_distance >= 0.0) {
            return err(
                "start_escape_distance",
                "expected a finite value >= 0 (rad; 0 turns escapes off)",
            );
        }
        if let PlannerFailureHandling::ClippedStep { max_step } = self.planner_failure {
            crate::error::require_positive("<config>", "env.planner_failure.max_step", max_step)?;
        }
        for (field, v) in [
            ("failure_penalty", self.failure_penalty),
            ("adjusted_target_penalty", self.adjusted_target_penalty),
        ] {
            if !v.is_finite() {
                return err(field, "expected a finite reward");
            }
        }
        Ok(())
    }
}
