//! The experiment configuration.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::env_config::ConfigFile;
use crate::{EnvConfig, TrajectoryReuse};
use waymaker::{Agent, AgentConfig, AgentContext, AugmentedEnv, Error, Result};

/// When to stop, evaluate and checkpoint, in environment steps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Schedule {
    /// Training stops after this many env steps (the episode in progress is
    /// finished).
    pub total_env_steps: u64,
    /// Evaluate the deterministic policy every this many env steps.
    #[serde(default = "Schedule::default_eval_interval")]
    pub eval_interval: u64,
    /// Episodes per evaluation.
    #[serde(default = "Schedule::default_eval_episodes")]
    pub eval_episodes: usize,
    /// Write a checkpoint every this many env steps.
    #[serde(default = "Schedule::default_checkpoint_interval")]
    pub checkpoint_interval: u64,
    /// Record end-effector positions for the first this many env steps
    /// (the exploration plot, the paper's Fig. 5).
    #[serde(default = "Schedule::default_trace_env_steps")]
    pub trace_env_steps: u64,
    /// Keep the policy (what acting needs, a fraction of a checkpoint) at
    /// the first checkpoint after every this many env steps, in
    /// `policies/<env steps>/`, which `eval` and `render` accept as a run;
    /// 0 keeps none.
    #[serde(default)]
    pub policy_snapshot_interval: u64,
}

impl Schedule {
    fn default_eval_interval() -> u64 {
        10_000
    }
    fn default_eval_episodes() -> usize {
        10
    }
    fn default_checkpoint_interval() -> u64 {
        50_000
    }
    fn default_trace_env_steps() -> u64 {
        100_000
    }
}

/// One experiment, as data. Every plugin part is chosen by its `type`.
///
/// In TOML the environment's tables (`[task]`, `[planner]`,
/// `[time_parameterizer]`, `[action_space]`, `[env]`) sit beside the
/// experiment's own; in code they are [`EnvConfig`], the part that builds
/// the environment.
#[derive(Debug, Serialize)]
pub struct ExperimentConfig {
    /// Run name; runs go to `<output_dir>/<name>/<seed>/`.
    pub name: String,
    /// Seeds to run (`train` uses the first unless `--seed` is given;
    /// default `[0]`).
    pub seeds: Vec<u64>,
    /// Where run directories are created (default `runs`).
    pub output_dir: PathBuf,
    /// The environment: task, planner, time parameterizer, action space
    /// and the semi-MDP's settings.
    #[serde(flatten)]
    pub environment: EnvConfig,
    /// MoPA-RL's trajectory reuse (off when absent).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub trajectory_reuse: Option<TrajectoryReuse>,
    /// The learning agent.
    pub agent: Box<dyn AgentConfig>,
    /// Stop, evaluation and checkpoint schedule.
    pub schedule: Schedule,
}

impl ExperimentConfig {
    /// Parses a config from TOML text; `origin` names the file in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self> {
        let file: ConfigFile<Box<dyn AgentConfig>, Schedule> =
            waymaker::config::from_toml_str(text, origin)?;
        let (environment, tables) = file.split().map_err(|e| e.in_file(origin))?;
        let config = Self {
            name: tables.name.unwrap_or_default(),
            seeds: tables.seeds.unwrap_or_else(|| vec![0]),
            output_dir: tables.output_dir.unwrap_or_else(|| PathBuf::from("runs")),
            environment,
            trajectory_reuse: tables.trajectory_reuse,
            agent: tables.agent,
            schedule: tables.schedule,
        };
        config.validate().map_err(|e| e.in_file(origin))?;
        Ok(config)
    }

    /// Reads a config file.
    pub fn from_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// The config as TOML (the resolved config written into run directories).
    pub fn to_toml_string(&self) -> Result<String> {
        toml::to_string(self).map_err(|e| Error::InvalidInput(format!("serializing config: {e}")))
    }

    /// Checks values that types cannot express; errors name the field.
    pub fn validate(&self) -> Result<()> {
        let err = |field: &str, msg: &str| Err(Error::config("<config>", field, msg));
        if self.name.trim().is_empty() {
            return err("name", "expected a non-empty run name (`name = \"...\"`)");
        }
        if self.seeds.is_empty() {
            return err("seeds", "expected at least one seed");
        }
        if self.schedule.total_env_steps == 0 {
            return err("schedule.total_env_steps", "expected a value > 0");
        }
        if self.schedule.eval_interval == 0 {
            return err("schedule.eval_interval", "expected a value > 0");
        }
        if self.schedule.checkpoint_interval == 0 {
            return err("schedule.checkpoint_interval", "expected a value > 0");
        }
        if let Some(reuse) = &self.trajectory_reuse {
            reuse.validate(&self.environment.settings)?;
        }
        self.environment.validate()
    }

    /// Builds the augmented environment.
    pub fn build_env(&self) -> Result<AugmentedEnv> {
        self.environment.build()
    }

    /// Builds the agent for `env`.
    pub fn build_agent(&self, env: &AugmentedEnv, seed: u64) -> Result<Box<dyn Agent>> {
        self.agent.build(&AgentContext::for_env(env, seed))
    }

    /// The run directory of `seed`: `<output_dir>/<name>/<seed>`.
    pub fn run_dir(&self, seed: u64) -> PathBuf {
        self.output_dir.join(&self.name).join(seed.to_string())
    }
}
