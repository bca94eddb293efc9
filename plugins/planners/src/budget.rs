//! A running [`PlanningBudget`]: wall clock plus an optional iteration cap.

use std::time::{Duration, Instant};

use waymaker::PlanningBudget;

/// Tracks one query's budget.
#[derive(Clone, Copy, Debug)]
pub struct BudgetClock {
    started: Instant,
    limit: Duration,
    max_iterations: usize,
}

impl BudgetClock {
    /// Starts the clock now.
    pub fn start(budget: &PlanningBudget) -> Self {
        Self {
            started: Instant::now(),
            limit: budget.time_limit(),
            max_iterations: budget.max_iterations.unwrap_or(usize::MAX),
        }
    }

    /// Whether `iterations` done so far exhaust the budget.
    #[inline]
    pub fn exhausted(&self, iterations: usize) -> bool {
        iterations >= self.max_iterations || self.started.elapsed() >= self.limit
    }

    /// Whether the wall-clock part of the budget is spent.
    #[inline]
    pub fn out_of_time(&self) -> bool {
        self.started.elapsed() >= self.limit
    }

    /// Seconds since the start.
    pub fn elapsed_s(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }
}
