//! Tutorial 3 (docs/tutorials/03-own-planner-and-router.md): a planner and
//! a router of your own, registered by name and chosen in TOML, on a shipped
//! task, with a random agent; then the errors a wrong file gives.
//!
//! ```sh
//! cargo run --release -p waymaker-examples --example own_planner_router
//! cargo run --release -p waymaker-examples --example own_planner_router -- --quick
//! ```

use std::collections::BTreeMap;
use std::time::Instant;

use rand::Rng;
use serde::{Deserialize, Serialize};
use waymaker::error::require_positive;
use waymaker::space::{distance, interpolate};
use waymaker::{
    ActionMapping, ActionRouter, Agent, Error, JointPath, Planner, PlannerConfig, PlannerOutcome,
    PlannerStats, PlannerStatus, PlanningBudget, PlanningProblem, RandomAgent, Result, Route,
    RouterConfig, SeededRng,
};
use waymaker_experiment::EnvConfig;

const CONFIG: &str = "examples/own_planner_router.toml";

// ---------------------------------------------------------------- planner

/// Tries the straight line, then detours through one random via point near
/// the midpoint: the simplest planner that goes around an obstacle. Each
/// try is one iteration of the budget.
#[derive(Debug)]
pub struct RandomDetour {
    tries: usize,
    max_offset: f64,
}

impl Planner for RandomDetour {
    fn name(&self) -> &str {
        "random_detour"
    }

    fn plan(
        &mut self,
        problem: &PlanningProblem<'_>,
        budget: &PlanningBudget,
        rng: &mut SeededRng,
    ) -> PlannerOutcome {
        let started = Instant::now();
        let checker = problem.validator.state_checker();
        let mut stats = PlannerStats::default();
        if !checker.is_valid(problem.start) {
            return PlannerOutcome::failure(PlannerStatus::InvalidStart, stats);
        }
        if !checker.is_valid(problem.goal) {
            return PlannerOutcome::failure(PlannerStatus::InvalidGoal, stats);
        }
        let (start, goal) = (problem.start.to_vec(), problem.goal.to_vec());
        if problem.validator.is_motion_valid(&start, &goal) {
            stats.straight_line = true;
            return PlannerOutcome::solved(JointPath::new(vec![start, goal]), stats);
        }
        let limits = checker.joint_limits();
        let midpoint = interpolate(&start, &goal, 0.5);
        let reach = self.max_offset * distance(&start, &goal).max(0.1);
        for _ in 0..self.tries {
            let out_of_budget = budget.max_iterations.is_some_and(|n| stats.iterations >= n)
                || started.elapsed() >= budget.time_limit();
            if out_of_budget {
                stats.time_s = started.elapsed().as_secs_f64();
                return PlannerOutcome::failure(PlannerStatus::Timeout, stats);
            }
            stats.iterations += 1;
            let via: Vec<f64> = midpoint
                .iter()
                .map(|m| m + rng.random_range(-reach..=reach))
                .collect();
            let via = limits.clamp(&via);
            if problem.validator.is_motion_valid(&start, &via)
                && problem.validator.is_motion_valid(&via, &goal)
            {
                stats.time_s = started.elapsed().as_secs_f64();
                return PlannerOutcome::solved(JointPath::new(vec![start, via, goal]), stats);
            }
        }
        stats.time_s = started.elapsed().as_secs_f64();
        PlannerOutcome::failure(PlannerStatus::NoSolution, stats)
    }
}

/// The `[planner]` table of [`RandomDetour`].
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomDetourConfig {
    /// Via points tried before giving up.
    #[serde(default = "default_tries")]
    pub tries: usize,
    /// How far from the midpoint a via point may lie, per joint, as a
    /// fraction of the start-goal distance.
    #[serde(default = "default_max_offset")]
    pub max_offset: f64,
}

fn default_tries() -> usize {
    200
}

fn default_max_offset() -> f64 {
    1.0
}

#[typetag::serde(name = "random_detour")]
impl PlannerConfig for RandomDetourConfig {
    fn build(&self) -> Result<Box<dyn Planner>> {
        if self.tries == 0 {
            return Err(Error::config("<config>", "planner.tries", "expected >= 1"));
        }
        require_positive("<config>", "planner.max_offset", self.max_offset)?;
        Ok(Box::new(RandomDetour {
            tries: self.tries,
            max_offset: self.max_offset,
        }))
    }
}

// ----------------------------------------------------------------- router

/// Plans when the displacement's Euclidean length exceeds `radius` (the
/// paper's rule uses its largest joint component instead).
#[derive(Debug)]
pub struct EuclideanThreshold {
    radius: f64,
}

impl ActionRouter for EuclideanThreshold {
    fn route(&self, _action: &[f64], displacement: &[f64]) -> Route {
        let length = displacement.iter().map(|d| d * d).sum::<f64>().sqrt();
        if length > self.radius {
            Route::Plan
        } else {
            Route::Direct
        }
    }
}

/// The `router` table of [`EuclideanThreshold`] (in `[action_space]`).
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EuclideanThresholdConfig {
    /// Displacement length (rad) above which an action is a planner goal.
    pub radius: f64,
}

#[typetag::serde(name = "euclidean_threshold")]
impl RouterConfig for EuclideanThresholdConfig {
    fn build(&self, mapping: &ActionMapping) -> Result<Box<dyn ActionRouter>> {
        // The piecewise map already says which displacements are planner
        // goals (its eta); a second rule would contradict it.
        if matches!(mapping, ActionMapping::Piecewise { .. }) {
            return Err(Error::config(
                "<config>",
                "mapping.type",
                "the euclidean_threshold router needs type = \"linear\"",
            ));
        }
        require_positive("<config>", "router.radius", self.radius)?;
        Ok(Box::new(EuclideanThreshold {
            radius: self.radius,
        }))
    }
}

// ------------------------------------------------------------------- main

fn main() -> Result<()> {
    let quick = std::env::args().any(|a| a == "--quick");
    waymaker_plugins::link();
    let config = EnvConfig::from_file(CONFIG.as_ref())?;
    let mut env = config.build()?;
    let mut agent = RandomAgent::new(env.action_dim(), 0);
    let mut outcomes: BTreeMap<String, usize> = BTreeMap::new();
    let mut obs = env.reset(0);
    let actions = if quick { 200 } else { 2000 };
    for episode in 1..=actions {
        let step = env.step(&agent.act(&obs, true)?)?;
        let outcome = match (step.info.planned, step.info.planner_status) {
            (false, _) => "direct step".to_string(),
            (true, _) if step.info.straight_line => "straight line".to_string(),
            (true, Some(status)) => format!("planner: {status:?}"),
            (true, None) => "planner: not called".to_string(),
        };
        *outcomes.entry(outcome).or_default() += 1;
        obs = step.observation;
        if step.terminated || step.truncated {
            obs = env.reset(episode as u64);
        }
    }
    println!("{actions} random actions on {}:", env.simulator().name());
    for (outcome, n) in &outcomes {
        println!("  {outcome:<24} {n:>5}");
    }

    // What a user sees for a wrong file.
    let text = std::fs::read_to_string(CONFIG).map_err(|e| Error::io(CONFIG, e))?;
    for (what, wrong) in [
        (
            "an unknown type",
            text.replace("\"random_detour\"", "\"random_detuor\""),
        ),
        ("a misspelt field", text.replace("tries =", "trys =")),
        (
            "the piecewise map",
            text.replace(
                "type = \"linear\"",
                "type = \"piecewise\"\nomega = 0.5\neta = 0.1",
            ),
        ),
    ] {
        let error = EnvConfig::from_toml_str(&wrong, CONFIG).and_then(|c| c.build().map(drop));
        println!("{what}: {}", error.expect_err("the file is wrong"));
    }
    Ok(())
}
