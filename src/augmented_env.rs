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

mod start_escape;
mod valid_goal;

pub use valid_goal::InvalidTargetHandling;

/// Displacements at most this large (L-infinity, rad) after clamping the
/// target into the joint limits are no motion: such an action is a direct
/// step that holds, never a planner query.
const ZERO_DISPLACEMENT: f64 = 1e-9;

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
    /// [`Simulator::contact_tolerant_checker`]) to the valid state the plan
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
    /// Candidate goals tried to replace an invalid target (0: the target
    /// was valid).
    pub goal_candidates_tried: usize,
    /// The target was invalid and a valid goal near it was used instead.
    pub target_adjusted: bool,
    /// The start was in a contact the physics allows, and the path first
    /// escaped it.
    pub start_escaped: bool,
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
    tolerant_validator: Option<DiscreteMotionValidator>,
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
        let resolution = self.sim.motion_resolution();
        let validator = DiscreteMotionValidator::new(checker, resolution);
        let tolerant_validator = self
            .sim
            .contact_tolerant_checker()
            .map(|c| DiscreteMotionValidator::new(c, resolution));
        Ok(AugmentedEnv {
            sim: self.sim,
            planner: self.planner,
            parameterizer: self.parameterizer,
            router: self.router,
            mapping: self.mapping,
            settings: self.settings,
            validator,
            tolerant_validator,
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

    /// The measured joint positions, clamped into the joint limits: a
    /// simulator may report a joint a rounding error past its limit (rapier
    /// keeps limits in `f32`), which the checker's inclusive `f64` limits
    /// would call invalid.
    pub fn joint_positions(&self) -> Vec<f64> {
        self.sim.joint_limits().clamp(&self.sim.joint_positions())
    }

    /// Executes one policy action (normalized to `[-1, 1]`).
    ///
    /// The target `q + Δq` is clamped into the joint limits and the action
    /// routed on the displacement that is left; a planner action whose
    /// clamped target is the current state is a direct step that holds.
    pub fn step(&mut self, action: &[f64]) -> Result<AugmentedStep> {
        Error::check_dim("AugmentedEnv::step action", self.action_dim(), action.len())?;
        if action.iter().any(|a| !a.is_finite()) {
            return Err(Error::InvalidInput(format!(
                "action {action:?} has a non-finite component"
            )));
        }
        let dof = self.sim.dof();
        let displacement = self.mapping.to_displacement(&action[..dof]);
        self.counters.policy_interactions += 1;
        let q = self.joint_positions();
        let target: Vec<f64> = q.iter().zip(&displacement).map(|(a, b)| a + b).collect();
        let target = self.sim.joint_limits().clamp(&target);
        let executed: Vec<f64> = target.iter().zip(&q).map(|(g, s)| g - s).collect();
        let route = match self.router.route(action, &executed) {
            Route::Plan if linf_norm(&executed) <= ZERO_DISPLACEMENT => Route::Direct,
            route => route,
        };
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
                goal_candidates_tried: 0,
                target_adjusted: false,
                start_escaped: false,
                env_steps: 1,
                target: None,
                success: out.info.success,
                end_effector: ee,
                samples: Vec::new(),
            },
        })
    }

    /// Finds the path of a planner action: escape from an allowed contact,
    /// a valid goal near the target, the straight line, and only when that
    /// is blocked the planner.
    fn plan_path(&mut self, q: &[f64], target: &[f64], query: &mut PlannerQuery) -> PathResult {
        let limits = self.sim.joint_limits();
        let checker = self.validator.state_checker();
        let mut start = q.to_vec();
        if !checker.is_valid(q) {
            let escaped = match (
                &self.tolerant_validator,
                self.settings.start_escape_distance,
            ) {
                (Some(tolerant), d) if d > 0.0 => start_escape::escape_start(
                    checker,
                    tolerant,
                    limits,
                    q,
                    target,
                    d,
                    &mut self.planner_rng,
                ),
                _ => None,
            };
            match escaped {
                Some(e) => {
                    query.start_escaped = true;
                    start = e;
                }
                None => return Err(PlannerStatus::InvalidStart),
            }
        }
        let (goal, tried) = self.settings.invalid_target.valid_goal(
            checker,
            limits,
            &start,
            target,
            &mut self.planner_rng,
        );
        query.goal_candidates_tried = tried;
        let Some(goal) = goal else {
            return Err(PlannerStatus::InvalidGoal);
        };
        query.target_adjusted = tried > 0;
        let problem = PlanningProblem {
            start: &start,
            goal: &goal,
            validator: &self.validator,
        };
        let straight = if self.settings.interpolate_first {
            straight_line_if_valid(&problem)
        } else {
            None
        };
        let mut path = match straight {
            Some(path) => {
                query.straight_line = true;
                path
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
                    (PlannerStatus::ExactSolution, Some(path)) => path,
                    (PlannerStatus::ExactSolution, None) => return Err(PlannerStatus::NoSolution),
                    (status, _) => return Err(status),
                }
            }
        };
        if query.start_escaped {
            path.states.insert(0, q.to_vec());
        }
        Ok(path)
    }

    fn planner_step(&mut self, q: &[f64], target: Vec<f64>) -> Result<AugmentedStep> {
        self.counters.planner_actions += 1;
        let started = Instant::now();
        let mut query = PlannerQuery::default();
        let planned = self.plan_path(q, &target, &mut query);
        let planned = planned.and_then(|path| match self.time_parameterize(&path) {
            Ok(t) if !t.is_empty() => Ok((path, t)),
            _ => Err(PlannerStatus::NoSolution),
        });
        let planning_time_s = started.elapsed().as_secs_f64();
        self.counters.targets_adjusted += query.target_adjusted as u64;
        self.counters.start_escapes += query.start_escaped as u64;
        let (path, samples) = match planned {
            Ok(p) => p,
            Err(status) => {
                return self.failed_planner_step(q, &target, status, planning_time_s, &query)
            }
        };
        if query.straight_line {
            self.counters.straight_line_actions += 1;
        } else {
            self.counters.sampling_planner_solutions += 1;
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
                    joint_positions: self.joint_positions(),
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
        self.counters.planner_env_steps += executed as u64;
        self.counters.planner_durations.record(executed);
        let ee = last
            .info
            .end_effector
            .clone()
            .or_else(|| self.sim.end_effector());
        if query.target_adjusted {
            reward += self.settings.adjusted_target_penalty;
            undiscounted_reward += self.settings.adjusted_target_penalty;
        }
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
                planner_status: Some(PlannerStatus::ExactSolution),
                straight_line: query.straight_line,
                planner_failed: false,
                planning_time_s,
                goal_candidates_tried: query.goal_candidates_tried,
                target_adjusted: query.target_adjusted,
                start_escaped: query.start_escaped,
                env_steps: executed,
                target: path.goal().map(|g| g.to_vec()),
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

    /// The env steps a planner action moving in a straight line from `from`
    /// to `to` takes when executed from rest (the time parameterizer's
    /// sample count); 1 for a router that never plans. Trajectory reuse
    /// labels relabelled segments with it.
    pub fn straight_line_duration(&mut self, from: &[f64], to: &[f64]) -> Result<usize> {
        let limits = self.sim.motion_limits();
        let dt = self.sim.control_period();
        match self.parameterizer.as_mut() {
            None => Ok(1),
            Some(p) => Ok(p.straight_line_samples(from, to, &limits, dt)?.max(1)),
        }
    }

    fn failed_planner_step(
        &mut self,
        q: &[f64],
        target: &[f64],
        status: PlannerStatus,
        planning_time_s: f64,
        query: &PlannerQuery,
    ) -> Result<AugmentedStep> {
        self.counters.planner_failures += 1;
        match status {
            PlannerStatus::InvalidStart => self.counters.failed_invalid_start += 1,
            PlannerStatus::InvalidGoal => self.counters.failed_invalid_goal += 1,
            PlannerStatus::Timeout => self.counters.failed_timeout += 1,
            PlannerStatus::NoSolution | PlannerStatus::ExactSolution => {
                self.counters.failed_no_solution += 1
            }
        }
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
        step.info.goal_candidates_tried = query.goal_candidates_tried;
        step.info.target_adjusted = query.target_adjusted;
        step.info.start_escaped = query.start_escaped;
        step.info.target = Some(target.to_vec());
        Ok(step)
    }
}

/// How one planner query was prepared and solved.
#[derive(Default)]
struct PlannerQuery {
    goal_candidates_tried: usize,
    target_adjusted: bool,
    start_escaped: bool,
    straight_line: bool,
}

type PathResult = std::result::Result<JointPath, PlannerStatus>;

#[cfg(test)]
mod tests;
