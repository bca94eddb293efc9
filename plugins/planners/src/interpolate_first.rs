//! Interpolation first: the paper's speed trick. Most planner actions during
//! training are short and their straight line is free, so it is tried
//! before the sampling planner is called.

use serde::{Deserialize, Serialize};
use waymaker::planner::straight_line_if_valid;
use waymaker::{
    Planner, PlannerConfig, PlannerOutcome, PlannerStats, PlannerStatus, PlanningBudget,
    PlanningProblem, Result, SeededRng,
};

use crate::budget::BudgetClock;

/// Parameters of [`InterpolateFirst`] (`type = "interpolate_first"`): the
/// planner to call when the straight line is blocked.
///
/// ```
/// use waymaker::PlannerConfig;
/// use waymaker_planners::{InterpolateFirstConfig, RrtConnectConfig};
/// // In a config file: `type = "interpolate_first"` and an `[inner]` table.
/// let cfg = InterpolateFirstConfig { inner: Box::new(RrtConnectConfig::default()) };
/// assert_eq!(cfg.build().unwrap().name(), "interpolate_first");
/// ```
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InterpolateFirstConfig {
    /// The sampling planner behind the straight line.
    pub inner: Box<dyn PlannerConfig>,
}

#[typetag::serde(name = "interpolate_first")]
impl PlannerConfig for InterpolateFirstConfig {
    fn build(&self) -> Result<Box<dyn Planner>> {
        Ok(Box::new(InterpolateFirst::new(self.inner.build()?)))
    }
}

/// Tries the straight segment start → goal, and calls the inner planner
/// only when it is blocked.
pub struct InterpolateFirst {
    inner: Box<dyn Planner>,
}

impl InterpolateFirst {
    /// Wraps `inner`.
    pub fn new(inner: Box<dyn Planner>) -> Self {
        Self { inner }
    }

    /// The wrapped planner.
    pub fn inner(&self) -> &dyn Planner {
        self.inner.as_ref()
    }
}

impl Planner for InterpolateFirst {
    fn name(&self) -> &str {
        "interpolate_first"
    }

    fn plan(
        &mut self,
        problem: &PlanningProblem<'_>,
        budget: &PlanningBudget,
        rng: &mut SeededRng,
    ) -> PlannerOutcome {
        let clock = BudgetClock::start(budget);
        let checker = problem.validator.state_checker();
        let dof = checker.dof();
        let stats = |straight_line| PlannerStats {
            iterations: 0,
            time_s: clock.elapsed_s(),
            straight_line,
        };
        if problem.start.len() != dof || !checker.is_valid(problem.start) {
            return PlannerOutcome::failure(PlannerStatus::InvalidStart, stats(false));
        }
        if problem.goal.len() != dof || !checker.is_valid(problem.goal) {
            return PlannerOutcome::failure(PlannerStatus::InvalidGoal, stats(false));
        }
        if let Some(path) = straight_line_if_valid(problem) {
            return PlannerOutcome::solved(path, stats(true));
        }
        let remaining = budget.remaining_after(clock.elapsed_s());
        let mut outcome = self.inner.plan(problem, &remaining, rng);
        outcome.stats.time_s = clock.elapsed_s();
        outcome
    }

    fn clear(&mut self) {
        self.inner.clear();
    }
}
