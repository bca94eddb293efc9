//! The planner interface: a problem, a budget, a status.

use std::time::Duration;

use serde::{Deserialize, Serialize};

use crate::{JointPath, MotionValidator, Result, SeededRng};

/// One planning query: plan from `start` to `goal` with motions checked by
/// `validator`.
pub struct PlanningProblem<'a> {
    /// Start state.
    pub start: &'a [f64],
    /// Goal state (reached exactly).
    pub goal: &'a [f64],
    /// Checks states and straight segments.
    pub validator: &'a dyn MotionValidator,
}

/// How long a planner may work on one query.
///
/// The default is an iteration limit only, so that the same seed gives the
/// same plans on any machine and a resumed run continues exactly; a
/// wall-clock limit (OMPL's and MoPA-RL's way) stays available and, when
/// both are set, whichever runs out first ends the query.
///
/// ```
/// let budget: waymaker::PlanningBudget = toml::from_str("time_limit_s = 1.0").unwrap();
/// assert_eq!(budget.max_iterations, None);
/// assert!(budget.validate().is_ok());
/// assert!(waymaker::PlanningBudget::default().max_iterations.is_some());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanningBudget {
    /// Optional wall-clock limit in seconds (not reproducible across
    /// machines or loads).
    #[serde(default)]
    pub time_limit_s: Option<f64>,
    /// Limit on planner iterations (tree extensions, roadmap samples): the
    /// deterministic budget.
    #[serde(default)]
    pub max_iterations: Option<usize>,
}

/// Default of [`PlanningBudget::max_iterations`]: RRT-Connect solves the
/// shipped tasks' blocked queries in a few hundred iterations; this leaves
/// an order of magnitude to spare while bounding a hopeless query to a few
/// milliseconds.
pub const DEFAULT_MAX_ITERATIONS: usize = 5_000;

impl Default for PlanningBudget {
    fn default() -> Self {
        Self {
            time_limit_s: None,
            max_iterations: Some(DEFAULT_MAX_ITERATIONS),
        }
    }
}

impl PlanningBudget {
    /// A wall-clock budget of `seconds` with no iteration limit.
    pub fn wall_clock(seconds: f64) -> Self {
        Self {
            time_limit_s: Some(seconds),
            max_iterations: None,
        }
    }

    /// An iteration budget with no wall-clock limit.
    pub fn iterations(n: usize) -> Self {
        Self {
            time_limit_s: None,
            max_iterations: Some(n),
        }
    }

    /// The time limit as a [`Duration`] ([`Duration::MAX`] when unset).
    pub fn time_limit(&self) -> Duration {
        match self.time_limit_s {
            Some(s) => Duration::from_secs_f64(s.max(0.0)),
            None => Duration::MAX,
        }
    }

    /// What is left of this budget after `elapsed_s` seconds (the iteration
    /// limit is handed on whole).
    pub fn remaining_after(&self, elapsed_s: f64) -> Self {
        Self {
            time_limit_s: self.time_limit_s.map(|s| (s - elapsed_s).max(0.0)),
            max_iterations: self.max_iterations,
        }
    }

    /// Checks that the budget is finite: at least one limit, each > 0.
    pub fn validate(&self) -> Result<()> {
        let err = |f: &str, m: String| Err(crate::Error::config("<config>", f, m));
        if let Some(s) = self.time_limit_s {
            crate::error::require_positive("<config>", "env.planning_budget.time_limit_s", s)?;
        }
        match (self.time_limit_s, self.max_iterations) {
            (_, Some(0)) => err(
                "env.planning_budget.max_iterations",
                "is 0; expected at least 1".into(),
            ),
            (None, None) => err(
                "env.planning_budget",
                "sets no limit; expected max_iterations (deterministic) or time_limit_s".into(),
            ),
            _ => Ok(()),
        }
    }
}

/// How a planning query ended (OMPL's `PlannerStatus`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlannerStatus {
    /// A path from start to exactly the goal was found.
    ExactSolution,
    /// The start state is invalid.
    InvalidStart,
    /// The goal state is invalid.
    InvalidGoal,
    /// The budget ran out before a solution was found.
    Timeout,
    /// The planner proved or decided that no solution exists.
    NoSolution,
}

impl PlannerStatus {
    /// Whether a path was found.
    pub fn is_success(&self) -> bool {
        matches!(self, PlannerStatus::ExactSolution)
    }
}

/// Work counters of one query.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlannerStats {
    /// Iterations (samples drawn).
    pub iterations: usize,
    /// Wall-clock seconds spent.
    pub time_s: f64,
    /// Whether the straight line was used without calling a sampling planner.
    pub straight_line: bool,
}

/// What a planner returns: a status, and a path when the status is a success.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannerOutcome {
    /// How the query ended.
    pub status: PlannerStatus,
    /// The path (start first, goal last) when `status` is a success.
    pub path: Option<JointPath>,
    /// Work counters.
    pub stats: PlannerStats,
}

impl PlannerOutcome {
    /// An outcome with no path.
    pub fn failure(status: PlannerStatus, stats: PlannerStats) -> Self {
        Self {
            status,
            path: None,
            stats,
        }
    }

    /// A successful outcome.
    pub fn solved(path: JointPath, stats: PlannerStats) -> Self {
        Self {
            status: PlannerStatus::ExactSolution,
            path: Some(path),
            stats,
        }
    }
}

/// A motion planner. Planners may keep state across queries (a roadmap), and
/// must drop it when [`Planner::clear`] is called (the static scene changed).
pub trait Planner: Send {
    /// Short name, e.g. `"rrt_connect"`.
    fn name(&self) -> &str;
    /// Solves one query under `budget`, drawing randomness only from `rng`.
    fn plan(
        &mut self,
        problem: &PlanningProblem<'_>,
        budget: &PlanningBudget,
        rng: &mut SeededRng,
    ) -> PlannerOutcome;
    /// Forgets everything learned about the scene (e.g. a roadmap).
    fn clear(&mut self) {}
}

/// A planner's configuration, selectable in TOML by `type = "..."`.
#[typetag::serde(tag = "type")]
pub trait PlannerConfig: std::fmt::Debug + Send + Sync {
    /// Builds the planner.
    fn build(&self) -> Result<Box<dyn Planner>>;
}

/// Checks the straight segment first and returns it when valid; the paper's
/// interpolation-first trick. Returns `None` when the segment is blocked.
pub fn straight_line_if_valid(problem: &PlanningProblem<'_>) -> Option<JointPath> {
    problem
        .validator
        .is_motion_valid(problem.start, problem.goal)
        .then(|| JointPath::new(vec![problem.start.to_vec(), problem.goal.to_vec()]))
}
