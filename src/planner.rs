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
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanningBudget {
    /// Wall-clock limit in seconds.
    pub time_limit_s: f64,
    /// Optional limit on planner iterations (tree extensions, roadmap
    /// samples); a deterministic budget for reproducible runs.
    #[serde(default)]
    pub max_iterations: Option<usize>,
}

impl Default for PlanningBudget {
    /// MoPA-RL's 1.0 s limit, no iteration limit.
    fn default() -> Self {
        Self {
            time_limit_s: 1.0,
            max_iterations: None,
        }
    }
}

impl PlanningBudget {
    /// The time limit as a [`Duration`].
    pub fn time_limit(&self) -> Duration {
        Duration::from_secs_f64(self.time_limit_s.max(0.0))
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
        .check_motion(problem.start, problem.goal)
        .is_valid()
        .then(|| JointPath::new(vec![problem.start.to_vec(), problem.goal.to_vec()]))
}
