//! The agent interface, and a uniform-random agent.

use std::collections::BTreeMap;
use std::path::Path;

use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::{Result, SeededRng};

/// Scalar training metrics, by name (e.g. `"critic_loss"`).
pub type Metrics = BTreeMap<String, f64>;

/// The metric under which [`Agent::update`] reports how many gradient steps
/// it ran, for an agent that may run more than one per call (SAC with
/// `updates_per_step > 1`); an update that does not report it counts as
/// one.
pub const GRADIENT_STEPS: &str = "gradient_steps";

/// One semi-MDP transition `(s, a, r, s', done, H)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Transition {
    /// Observation before the action.
    pub observation: Vec<f64>,
    /// The normalized action in `[-1, 1]`.
    pub action: Vec<f64>,
    /// Reward (for a planner action, the aggregated sum along the path).
    pub reward: f64,
    /// Observation after the action.
    pub next_observation: Vec<f64>,
    /// The episode reached a terminal state (no bootstrapping).
    pub terminated: bool,
    /// The episode was cut by the horizon (bootstrapping continues).
    pub truncated: bool,
    /// Duration `H` in env steps (1 for a direct step); the critic target
    /// discounts by `gamma^H`.
    pub duration: usize,
}

/// A learning agent. Actions are normalized to `[-1, 1]`.
pub trait Agent: Send {
    /// Short name, e.g. `"sac"`.
    fn name(&self) -> &str;
    /// Action dimension.
    fn action_dim(&self) -> usize;
    /// Chooses an action; `explore` samples from the policy (and from the
    /// warm-up distribution early on), otherwise the deterministic action.
    /// An observation the agent cannot use (wrong length) is an error.
    fn act(&mut self, observation: &[f64], explore: bool) -> Result<Vec<f64>>;
    /// Stores a transition; one the agent cannot use (wrong length,
    /// non-finite value, zero duration) is an error.
    fn observe(&mut self, transition: Transition) -> Result<()>;
    /// Performs the scheduled learning updates; returns metrics when any
    /// update ran, with their number under [`GRADIENT_STEPS`] when it can be
    /// more than one.
    fn update(&mut self) -> Result<Option<Metrics>>;
    /// Writes the whole agent state (atomically) under `dir`.
    fn save(&self, dir: &Path) -> Result<()>;
    /// Restores the state written by [`Agent::save`].
    fn load(&mut self, dir: &Path) -> Result<()>;
    /// Writes what acting needs (the policy, without replay buffer or
    /// optimizer state) atomically under `dir`; by default the whole state.
    fn save_policy(&self, dir: &Path) -> Result<()> {
        self.save(dir)
    }
    /// Restores what [`Agent::save_policy`] wrote, so that the agent acts
    /// as the one that saved it.
    fn load_policy(&mut self, dir: &Path) -> Result<()> {
        self.load(dir)
    }
}

/// What an agent is built for: the environment's dimensions and discount,
/// and the agent's seed. The discount is the semi-MDP's (`[env] gamma`),
/// written once: an agent discounts a transition of duration `H` by
/// `gamma^H` with it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgentContext {
    /// Observation length.
    pub observation_dim: usize,
    /// Action length (one per joint plus any the router reads).
    pub action_dim: usize,
    /// Discount per env step.
    pub gamma: f64,
    /// Seed of the agent's generators.
    pub seed: u64,
}

impl AgentContext {
    /// The context of an agent acting in `env`.
    pub fn for_env(env: &crate::AugmentedEnv, seed: u64) -> Self {
        Self {
            observation_dim: env.observation_dim(),
            action_dim: env.action_dim(),
            gamma: env.settings().gamma,
            seed,
        }
    }
}

/// An agent's configuration, selectable in TOML by `type`.
#[typetag::serde(tag = "type")]
pub trait AgentConfig: std::fmt::Debug + Send + Sync {
    /// Builds the agent for `context`; errors name the field.
    fn build(&self, context: &AgentContext) -> Result<Box<dyn Agent>>;
}

/// Chooses actions uniformly in `[-1, 1]` and learns nothing: a baseline and
/// a tool for tests and exploration plots.
#[derive(Clone, Debug)]
pub struct RandomAgent {
    action_dim: usize,
    rng: SeededRng,
}

impl RandomAgent {
    /// A random agent with a seeded generator.
    pub fn new(action_dim: usize, seed: u64) -> Self {
        Self {
            action_dim,
            rng: SeededRng::seed_from_u64(seed),
        }
    }
}

impl Agent for RandomAgent {
    fn name(&self) -> &str {
        "random"
    }
    fn action_dim(&self) -> usize {
        self.action_dim
    }
    fn act(&mut self, _observation: &[f64], _explore: bool) -> Result<Vec<f64>> {
        Ok((0..self.action_dim)
            .map(|_| self.rng.random_range(-1.0..=1.0))
            .collect())
    }
    fn observe(&mut self, _transition: Transition) -> Result<()> {
        Ok(())
    }
    fn update(&mut self) -> Result<Option<Metrics>> {
        Ok(None)
    }
    fn save(&self, dir: &Path) -> Result<()> {
        let state = serde_json::to_vec(&(self.action_dim, &self.rng))
            .map_err(|e| crate::Error::InvalidInput(e.to_string()))?;
        crate::io::write_atomic(&dir.join("random_agent.json"), &state)
    }
    fn load(&mut self, dir: &Path) -> Result<()> {
        let path = dir.join("random_agent.json");
        let bytes = std::fs::read(&path).map_err(|e| crate::Error::io(&path, e))?;
        let (dim, rng): (usize, SeededRng) =
            serde_json::from_slice(&bytes).map_err(|e| crate::Error::Checkpoint {
                path: path.clone(),
                message: e.to_string(),
            })?;
        if dim != self.action_dim {
            return Err(crate::Error::Checkpoint {
                path,
                message: format!("action dimension {dim}, expected {}", self.action_dim),
            });
        }
        self.rng = rng;
        Ok(())
    }
}

/// Configuration of [`RandomAgent`] (`type = "random"`).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomAgentConfig {}

#[typetag::serde(name = "random")]
impl AgentConfig for RandomAgentConfig {
    fn build(&self, context: &AgentContext) -> Result<Box<dyn Agent>> {
        Ok(Box::new(RandomAgent::new(context.action_dim, context.seed)))
    }
}
