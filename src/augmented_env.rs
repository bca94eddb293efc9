//! The planner-augmented semi-MDP environment: the paper's Algorithm 1 as a
//! reusable wrapper with a Gymnasium-like `reset` / `step`.

use std::sync::Arc;
use std::time::Instant;

use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use crate::planner::straight_line_if_valid;
use crate::rng::derive_seed;
use crate::space::linf_norm;
use crate::{
    ActionMapping, ActionRouter, Counters, DiscreteMotionValidator, Error, JointPath,
    MotionValidator, NormThreshold, Planner, PlannerStatus, PlanningBudget, PlanningProblem,
    Result, Route, SeededRng, Simulator, StateValidityChecker, StepOutcome, TimeParameterizer,
};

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

/// What to do when the goal `g = q + a` is not a valid state.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum InvalidTargetHandling {
    /// Move `g` back toward `q` by `step` (L-infinity, rad) per try, up to
    /// `max_tries` tries, as MoPA-RL does (0.04 rad, 100 tries in 2-D).
    BackOff {
        /// Back-off per try (rad, L-infinity).
        step: f64,
        /// Largest number of tries.
        max_tries: usize,
    },
    /// Report the action as a planner failure at once.
    Fail,
}

impl Default for InvalidTargetHandling {
    fn default() -> Self {
        InvalidTargetHandling::BackOff {
            step: 0.04,
            max_tries: 100,
        }
    }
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

/// Settings of [`AugmentedEnv`]; defaults follow the paper and MoPA-RL.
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
    /// Try the straight joint-space line before calling the planner.
    pub interpolate_first: bool,
    /// Budget of one planner call.
    pub planning_budget: PlanningBudget,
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
            interpolate_first: true,
            planning_budget: PlanningBudget::default(),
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
        if !crate::error::is_positive(self.planning_budget.time_limit_s) {
            return err("planning_budget.time_limit_s", "expected a value > 0");
        }
        if let InvalidTargetHandling::BackOff { step, .. } = self.invalid_target {
            if !crate::error::is_positive(step) {
                return err("invalid_target.step", "expected a value > 0");
            }
        }
        if let PlannerFailureHandling::ClippedStep { max_step } = self.planner_failure {
            if !crate::error::is_positive(max_step) {
                return err("planner_failure.max_step", "expected a value > 0");
            }
        }
        Ok(())
    }
}

/// One executed simulator step inside a planner action.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExecutedSample {
    /// Joint positions reached after the step.
    pub joint_positions: Vec<f64>,
    /// Observation after the step.
    pub observation: Vec<f64>,
    /// Reward of the step.
    pub reward: f64,
    /// End-effector position after the step, when known.
    pub end_effector: Option<Vec<f64>>,
}

/// Facts about one augmented step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AugmentedInfo {
    /// How the action was routed.
    pub route: Route,
    /// Whether the action was routed to the planner.
    pub planned: bool,
    /// The planner status (or `InvalidGoal` for an unusable target), for
    /// planner actions.
    pub planner_status: Option<PlannerStatus>,
    /// Whether the straight line sufficed (no sampling planner call).
    pub straight_line: bool,
    /// Whether the planner action failed (it then used one env step).
    pub planner_failed: bool,
    /// Seconds spent planning and time-parameterizing.
    pub planning_time_s: f64,
    /// Back-off tries used to make the target valid.
    pub backoff_tries: usize,
    /// Environment steps this action used (`H`).
    pub env_steps: usize,
    /// The planner goal `g`, for planner actions.
    pub target: Option<Vec<f64>>,
    /// The task is solved in the final state.
    pub success: bool,
    /// End-effector position in the final state, when known.
    pub end_effector: Option<Vec<f64>>,
    /// The executed steps of a planner action (when recording is on).
    pub samples: Vec<ExecutedSample>,
}

/// What [`AugmentedEnv::step`] returns: one semi-MDP transition.
#[derive(Clone, Debug, PartialEq)]
pub struct AugmentedStep {
    /// Observation after the action.
    pub observation: Vec<f64>,
    /// Aggregated reward (the semi-MDP reward the agent learns from).
    pub reward: f64,
    /// Plain sum of the per-step rewards (for episode returns).
    pub undiscounted_reward: f64,
    /// A terminal state was reached.
    pub terminated: bool,
    /// The horizon cut the episode.
    pub truncated: bool,
    /// Duration `H` in env steps.
    pub duration: usize,
    /// Extra facts.
    pub info: AugmentedInfo,
}

/// The planner-augmented environment (Algorithm 1).
///
/// Build it with [`AugmentedEnv::builder`]; see the crate docs for an
/// example.
pub struct AugmentedEnv {
    sim: Box<dyn Simulator>,
    planner: Option<Box<dyn Planner>>,
    parameterizer: Option<Box<dyn TimeParameterizer>>,
    router: Box<dyn ActionRouter>,
    mapping: ActionMapping,
    settings: AugmentedEnvSettings,
    validator: DiscreteMotionValidator,
    planner_rng: SeededRng,
    counters: Counters,
}

/// Builder of [`AugmentedEnv`].
pub struct AugmentedEnvBuilder {
    sim: Box<dyn Simulator>,
    planner: Option<Box<dyn Planner>>,
    parameterizer: Option<Box<dyn TimeParameterizer>>,
    router: Box<dyn ActionRouter>,
    mapping: ActionMapping,
    settings: AugmentedEnvSettings,
}

impl AugmentedEnvBuilder {
    /// The planner used when the straight line is blocked.
    pub fn planner(mut self, planner: Box<dyn Planner>) -> Self {
        self.planner = Some(planner);
        self
    }
    /// The time parameterizer for planned paths.
    pub fn time_parameterizer(mut self, p: Box<dyn TimeParameterizer>) -> Self {
        self.parameterizer = Some(p);
        self
    }
    /// The router (default: `NormThreshold { eta: 0.1 }`).
    pub fn router(mut self, router: Box<dyn ActionRouter>) -> Self {
        self.router = router;
        self
    }
    /// The action mapping (default: linear with `A = 2`).
    pub fn action_mapping(mut self, mapping: ActionMapping) -> Self {
        self.mapping = mapping;
        self
    }
    /// The settings.
    pub fn settings(mut self, settings: AugmentedEnvSettings) -> Self {
        self.settings = settings;
        self
    }
    /// Checks the parts and builds the environment. A router that can plan
    /// needs a planner and a time parameterizer.
    pub fn build(self) -> Result<AugmentedEnv> {
        self.settings.validate()?;
        self.mapping.validate()?;
        self.router.validate()?;
        let can_plan = self.router.may_plan();
        if can_plan && (self.planner.is_none() || self.parameterizer.is_none()) {
            return Err(Error::config(
                "<config>",
                "planner",
                "a router that can plan needs a planner and a time_parameterizer",
            ));
        }
        let checker: Arc<dyn StateValidityChecker> = self.sim.static_validity_checker();
        let validator = DiscreteMotionValidator::new(checker, self.sim.motion_resolution());
        Ok(AugmentedEnv {
            sim: self.sim,
            planner: self.planner,
            parameterizer: self.parameterizer,
            router: self.router,
            mapping: self.mapping,
            settings: self.settings,
            validator,
            planner_rng: SeededRng::seed_from_u64(0),
            counters: Counters::default(),
        })
    }
}

impl AugmentedEnv {
    /// Starts a builder around a simulator.
    pub fn builder(sim: Box<dyn Simulator>) -> AugmentedEnvBuilder {
        AugmentedEnvBuilder {
            sim,
            planner: None,
            parameterizer: None,
            router: Box::new(NormThreshold::default()),
            mapping: ActionMapping::default(),
            settings: AugmentedEnvSettings::default(),
        }
    }

    /// Observation length.
    pub fn observation_dim(&self) -> usize {
        self.sim.observation_dim()
    }

    /// Action length the policy must output: one per joint plus the router's
    /// extra dimensions.
    pub fn action_dim(&self) -> usize {
        self.sim.dof() + self.router.extra_action_dims()
    }

    /// The wrapped simulator.
    pub fn simulator(&self) -> &dyn Simulator {
        self.sim.as_ref()
    }

    /// The action mapping.
    pub fn action_mapping(&self) -> &ActionMapping {
        &self.mapping
    }

    /// The router.
    pub fn router(&self) -> &dyn ActionRouter {
        self.router.as_ref()
    }

    /// The settings.
    pub fn settings(&self) -> &AugmentedEnvSettings {
        &self.settings
    }

    /// The motion validator over the static scene.
    pub fn motion_validator(&self) -> &DiscreteMotionValidator {
        &self.validator
    }

    /// Counters since construction (or since [`AugmentedEnv::set_counters`]).
    pub fn counters(&self) -> Counters {
        self.counters
    }

    /// Restores counters (when resuming a run).
    pub fn set_counters(&mut self, counters: Counters) {
        self.counters = counters;
    }

    /// Starts an episode; the planner's random stream is derived from `seed`
    /// so that an episode replays exactly.
    pub fn reset(&mut self, seed: u64) -> Vec<f64> {
        self.counters.episodes += 1;
        self.planner_rng = SeededRng::seed_from_u64(derive_seed(seed, 0x706c_616e));
        self.sim.reset(seed)
    }

    /// Executes one policy action (normalized to `[-1, 1]`).
    pub fn step(&mut self, action: &[f64]) -> Result<AugmentedStep> {
        Error::check_dim("AugmentedEnv::step action", self.action_dim(), action.len())?;
        if action.iter().any(|a| !a.is_finite()) {
            return Err(Error::InvalidInput(format!(
                "action {action:?} has a non-finite component"
            )));
        }
        let dof = self.sim.dof();
        let displacement = self.mapping.to_displacement(&action[..dof]);
        let route = self.router.route(action, &displacement);
        self.counters.policy_interactions += 1;
        let q = self.sim.joint_positions();
        let target: Vec<f64> = q.iter().zip(&displacement).map(|(a, b)| a + b).collect();
        let target = self.sim.joint_limits().clamp(&target);
        match route {
            Route::Direct => self.direct_step(&target, route),
            Route::Plan => self.planner_step(&q, target),
        }
    }

    fn direct_step(&mut self, target: &[f64], route: Route) -> Result<AugmentedStep> {
        let out = self.sim.step(target)?;
        self.counters.env_steps += 1;
        let ee = out
            .info
            .end_effector
            .clone()
            .or_else(|| self.sim.end_effector());
        Ok(AugmentedStep {
            observation: self.sim.observation(),
            reward: out.reward,
            undiscounted_reward: out.reward,
            terminated: out.terminated,
            truncated: out.truncated,
            duration: 1,
            info: AugmentedInfo {
                route,
                planned: route == Route::Plan,
                planner_status: None,
                straight_line: false,
                planner_failed: false,
                planning_time_s: 0.0,
                backoff_tries: 0,
                env_steps: 1,
                target: None,
                success: out.info.success,
                end_effector: ee,
                samples: Vec::new(),
            },
        })
    }

    /// Makes the goal valid by backing off toward `q`; returns the goal and
    /// the tries used, or `None`.
    fn valid_target(&self, q: &[f64], target: Vec<f64>) -> (Option<Vec<f64>>, usize) {
        let checker = self.validator.state_checker();
        if checker.is_valid(&target) {
            return (Some(target), 0);
        }
        let InvalidTargetHandling::BackOff { step, max_tries } = self.settings.invalid_target
        else {
            return (None, 0);
        };
        let delta: Vec<f64> = target.iter().zip(q).map(|(g, s)| g - s).collect();
        let norm = linf_norm(&delta);
        for k in 1..=max_tries {
            let scale = 1.0 - k as f64 * step / norm;
            if scale <= 0.0 {
                return (None, k);
            }
            let g: Vec<f64> = q.iter().zip(&delta).map(|(s, d)| s + scale * d).collect();
            if checker.is_valid(&g) {
                return (Some(g), k);
            }
        }
        (None, max_tries)
    }

    fn planner_step(&mut self, q: &[f64], target: Vec<f64>) -> Result<AugmentedStep> {
        self.counters.planner_actions += 1;
        let started = Instant::now();
        let (goal, backoff_tries) = self.valid_target(q, target.clone());
        let mut straight_line = false;
        let mut planned = match goal {
            None => Err(PlannerStatus::InvalidGoal),
            Some(goal) => {
                let problem = PlanningProblem {
                    start: q,
                    goal: &goal,
                    validator: &self.validator,
                };
                let straight = if self.settings.interpolate_first {
                    straight_line_if_valid(&problem)
                } else {
                    None
                };
                match straight {
                    Some(path) => {
                        straight_line = true;
                        Ok(path)
                    }
                    None => {
                        let planner = self
                            .planner
                            .as_mut()
                            .expect("checked by the builder: a planning router has a planner");
                        let outcome = planner.plan(
                            &problem,
                            &self.settings.planning_budget,
                            &mut self.planner_rng,
                        );
                        match (outcome.status, outcome.path) {
                            (PlannerStatus::ExactSolution, Some(path)) => Ok(path),
                            (PlannerStatus::ExactSolution, None) => Err(PlannerStatus::NoSolution),
                            (status, _) => Err(status),
                        }
                    }
                }
            }
        };
        let mut trajectory = None;
        if let Ok(path) = &planned {
            match self.time_parameterize(path) {
                Ok(t) if !t.is_empty() => trajectory = Some(t),
                _ => planned = Err(PlannerStatus::NoSolution),
            }
        }
        let planning_time_s = started.elapsed().as_secs_f64();
        let status = match &planned {
            Ok(_) => PlannerStatus::ExactSolution,
            Err(s) => *s,
        };
        let goal = planned
            .as_ref()
            .ok()
            .and_then(|p| p.goal().map(|g| g.to_vec()));
        let Some(samples) = trajectory else {
            return self.failed_planner_step(q, &target, status, planning_time_s, backoff_tries);
        };
        if straight_line {
            self.counters.straight_line_actions += 1;
        }
        let mut reward = 0.0;
        let mut undiscounted_reward = 0.0;
        let mut discount = 1.0;
        let mut last = StepOutcome::default();
        let mut recorded = Vec::new();
        let mut executed = 0;
        for sample in &samples {
            last = self.sim.step(sample)?;
            executed += 1;
            reward += discount * last.reward;
            undiscounted_reward += last.reward;
            if self.settings.reward_aggregation == RewardAggregation::Discounted {
                discount *= self.settings.gamma;
            }
            if self.settings.record_samples {
                recorded.push(ExecutedSample {
                    joint_positions: self.sim.joint_positions(),
                    observation: self.sim.observation(),
                    reward: last.reward,
                    end_effector: last
                        .info
                        .end_effector
                        .clone()
                        .or_else(|| self.sim.end_effector()),
                });
            }
            if last.terminated || last.truncated {
                break;
            }
        }
        self.counters.env_steps += executed as u64;
        let ee = last
            .info
            .end_effector
            .clone()
            .or_else(|| self.sim.end_effector());
        Ok(AugmentedStep {
            observation: self.sim.observation(),
            reward,
            undiscounted_reward,
            terminated: last.terminated,
            truncated: last.truncated,
            duration: executed,
            info: AugmentedInfo {
                route: Route::Plan,
                planned: true,
                planner_status: Some(status),
                straight_line,
                planner_failed: false,
                planning_time_s,
                backoff_tries,
                env_steps: executed,
                target: goal,
                success: last.info.success,
                end_effector: ee,
                samples: recorded,
            },
        })
    }

    fn time_parameterize(&mut self, path: &JointPath) -> Result<Vec<Vec<f64>>> {
        let limits = self.sim.motion_limits();
        let dt = self.sim.control_period();
        let p = self
            .parameterizer
            .as_mut()
            .expect("checked by the builder: a planning router has a time parameterizer");
        let mut trajectory = p.parameterize(path, &limits, dt)?;
        // The goal is reached exactly: the last sample is the path's end.
        if let (Some(last), Some(goal)) = (trajectory.positions.last_mut(), path.goal()) {
            last.copy_from_slice(goal);
        }
        Ok(trajectory.positions)
    }

    fn failed_planner_step(
        &mut self,
        q: &[f64],
        target: &[f64],
        status: PlannerStatus,
        planning_time_s: f64,
        backoff_tries: usize,
    ) -> Result<AugmentedStep> {
        self.counters.planner_failures += 1;
        let step_target = match self.settings.planner_failure {
            PlannerFailureHandling::Hold => q.to_vec(),
            PlannerFailureHandling::ClippedStep { max_step } => {
                let delta: Vec<f64> = target.iter().zip(q).map(|(g, s)| g - s).collect();
                let scale = (max_step / linf_norm(&delta).max(f64::MIN_POSITIVE)).min(1.0);
                let t: Vec<f64> = q.iter().zip(&delta).map(|(s, d)| s + scale * d).collect();
                self.sim.joint_limits().clamp(&t)
            }
        };
        let mut step = self.direct_step(&step_target, Route::Plan)?;
        step.reward += self.settings.failure_penalty;
        step.undiscounted_reward += self.settings.failure_penalty;
        step.info.planner_status = Some(status);
        step.info.planner_failed = true;
        step.info.planning_time_s = planning_time_s;
        step.info.backoff_tries = backoff_tries;
        step.info.target = Some(target.to_vec());
        Ok(step)
    }
}

#[cfg(test)]
mod tests;
