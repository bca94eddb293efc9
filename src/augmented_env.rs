//! The planner-augmented semi-MDP environment: the paper's Algorithm 1 as a
//! reusable wrapper with a Gymnasium-like `reset` / `step`.

use std::sync::Arc;

use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use crate::rng::derive_seed;
use crate::space::linf_norm;
use crate::{
    ActionSpace, Counters, DiscreteMotionValidator, Error, Planner, PlannerStatus, Result, Route,
    SeededRng, Simulator, StateValidityChecker, StepOutcome, TimeParameterizer,
};

mod planner_action;
mod settings;
mod start_escape;
mod valid_goal;

pub use settings::{AugmentedEnvSettings, PlannerFailureHandling, RewardAggregation};
pub use valid_goal::InvalidTargetHandling;

/// Displacements at most this large (L-infinity, rad) after clamping the
/// target into the joint limits are no motion: such an action is a direct
/// step that holds, never a planner query.
const ZERO_DISPLACEMENT: f64 = 1e-9;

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
    action_space: ActionSpace,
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
    action_space: ActionSpace,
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
    /// The action space: mapping and router (default: the paper's, the
    /// linear map with `A = 2` and the norm threshold `eta = 0.1`).
    pub fn action_space(mut self, action_space: ActionSpace) -> Self {
        self.action_space = action_space;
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
        let can_plan = self.action_space.may_plan();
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
            action_space: self.action_space,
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
            action_space: ActionSpace::default(),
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
        self.action_space.dim(self.sim.dof())
    }

    /// The wrapped simulator.
    pub fn simulator(&self) -> &dyn Simulator {
        self.sim.as_ref()
    }

    /// The action space (mapping and router).
    pub fn action_space(&self) -> &ActionSpace {
        &self.action_space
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
        let displacement = self.action_space.displacement(action, dof);
        self.counters.policy_interactions += 1;
        let q = self.joint_positions();
        let target: Vec<f64> = q.iter().zip(&displacement).map(|(a, b)| a + b).collect();
        let target = self.sim.joint_limits().clamp(&target);
        let executed: Vec<f64> = target.iter().zip(&q).map(|(g, s)| g - s).collect();
        let route = match self.action_space.route(action, &executed) {
            Route::Plan if linf_norm(&executed) <= ZERO_DISPLACEMENT => Route::Direct,
            route => route,
        };
        match route {
            Route::Direct => self.direct_step(&target, route),
            Route::Plan => self.planner_step(&q, target),
        }
    }

    /// The end effector after a step: the one the step reported, else the
    /// simulator's.
    fn end_effector_after(&self, out: &StepOutcome) -> Option<Vec<f64>> {
        out.info
            .end_effector
            .clone()
            .or_else(|| self.sim.end_effector())
    }

    fn direct_step(&mut self, target: &[f64], route: Route) -> Result<AugmentedStep> {
        let out = self.sim.step(target)?;
        self.counters.env_steps += 1;
        let ee = self.end_effector_after(&out);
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
}

#[cfg(test)]
mod tests;
