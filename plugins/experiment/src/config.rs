//! The experiment configuration.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::env_config::EnvTables;
use crate::TrajectoryReuse;
use waymaker::{
    ActionMapping, Agent, AgentConfig, AgentContext, AugmentedEnv, AugmentedEnvSettings, Error,
    PlannerConfig, Result, RouterConfig, TaskConfig, TimeParameterizerConfig,
};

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
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentConfig {
    /// Run name; runs go to `<output_dir>/<name>/<seed>/`.
    pub name: String,
    /// Seeds to run (`train` uses the first unless `--seed` is given).
    #[serde(default = "ExperimentConfig::default_seeds")]
    pub seeds: Vec<u64>,
    /// Where run directories are created.
    #[serde(default = "ExperimentConfig::default_output_dir")]
    pub output_dir: PathBuf,
    /// The simulated task.
    pub task: Box<dyn TaskConfig>,
    /// The motion planner (needed unless the router never plans).
    #[serde(default)]
    pub planner: Option<Box<dyn PlannerConfig>>,
    /// The time parameterizer (needed unless the router never plans).
    #[serde(default)]
    pub time_parameterizer: Option<Box<dyn TimeParameterizerConfig>>,
    /// Direct step or planner call, per action.
    pub router: Box<dyn RouterConfig>,
    /// Policy output to joint displacement.
    #[serde(default)]
    pub action_mapping: ActionMapping,
    /// Settings of the augmented environment.
    #[serde(default)]
    pub env: AugmentedEnvSettings,
    /// MoPA-RL's trajectory reuse (off when absent).
    #[serde(default)]
    pub trajectory_reuse: Option<TrajectoryReuse>,
    /// The learning agent.
    pub agent: Box<dyn AgentConfig>,
    /// Stop, evaluation and checkpoint schedule.
    pub schedule: Schedule,
}

impl ExperimentConfig {
    fn default_seeds() -> Vec<u64> {
        vec![0]
    }
    fn default_output_dir() -> PathBuf {
        PathBuf::from("runs")
    }

    /// Parses a config from TOML text; `origin` names the file in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self> {
        let config: Self = waymaker::config::from_toml_str(text, origin)?;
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
            return err("name", "expected a non-empty run name");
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
            reuse.validate(&self.env)?;
        }
        self.env_tables().validate()
    }

    /// Builds the augmented environment.
    pub fn build_env(&self) -> Result<AugmentedEnv> {
        self.env_tables().build()
    }

    fn env_tables(&self) -> EnvTables<'_> {
        EnvTables {
            task: self.task.as_ref(),
            planner: self.planner.as_deref(),
            time_parameterizer: self.time_parameterizer.as_deref(),
            router: self.router.as_ref(),
            action_mapping: &self.action_mapping,
            env: &self.env,
        }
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
