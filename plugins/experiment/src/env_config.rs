//! The environment part of an experiment config: what builds the
//! [`AugmentedEnv`], without the agent or the schedule, so that code with no
//! learning agent (the Python package, a planner study) reads the same TOML
//! as `waymaker train` and builds the same environment.

use serde::de::IgnoredAny;
use serde::Deserialize;

use waymaker::{
    ActionMapping, AugmentedEnv, AugmentedEnvSettings, Error, PlannerConfig, Result, RouterConfig,
    TaskConfig, TimeParameterizerConfig,
};

/// The environment tables of an experiment config: `[task]`, `[planner]`,
/// `[time_parameterizer]`, `[router]`, `[action_mapping]` and `[env]`.
///
/// It reads a whole experiment config (a preset or a `waymaker train`
/// file): the tables that describe the experiment rather than the
/// environment (`name`, `seeds`, `output_dir`, `[trajectory_reuse]`,
/// `[agent]`, `[schedule]`) are read past without building them, so no
/// agent plugin needs to be linked. Any other key is an error.
///
/// ```
/// use waymaker_experiment::EnvConfig;
/// let text = r#"
///     name = "walk"
///     [task]
///     type = "point-robot"
///     [router]
///     type = "never_plan"
///     [agent]
///     type = "an agent this program does not link"
///     [schedule]
///     total_env_steps = 1000
/// "#;
/// let config = EnvConfig::from_toml_str(text, "walk.toml").unwrap();
/// let mut env = config.build().unwrap();
/// assert_eq!(env.reset(0).len(), env.observation_dim());
/// ```
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvConfig {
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
    // The experiment's own tables: accepted, and skipped without being
    // built (so that no agent plugin is needed).
    #[serde(default, rename = "name")]
    _name: Option<IgnoredAny>,
    #[serde(default, rename = "seeds")]
    _seeds: Option<IgnoredAny>,
    #[serde(default, rename = "output_dir")]
    _output_dir: Option<IgnoredAny>,
    #[serde(default, rename = "trajectory_reuse")]
    _trajectory_reuse: Option<IgnoredAny>,
    #[serde(default, rename = "agent")]
    _agent: Option<IgnoredAny>,
    #[serde(default, rename = "schedule")]
    _schedule: Option<IgnoredAny>,
}

impl EnvConfig {
    /// Parses the environment tables of an experiment config (TOML text);
    /// `origin` names the file in errors, which name the field as well.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self> {
        let config: Self = waymaker::config::from_toml_str(text, origin)?;
        config.validate().map_err(|e| e.in_file(origin))?;
        Ok(config)
    }

    /// Reads the environment tables of an experiment config file.
    pub fn from_file(path: &std::path::Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Checks values that types cannot express; errors name the field.
    pub fn validate(&self) -> Result<()> {
        self.tables().validate()
    }

    /// Builds the augmented environment, as `waymaker train` does.
    pub fn build(&self) -> Result<AugmentedEnv> {
        self.tables().build()
    }

    fn tables(&self) -> EnvTables<'_> {
        EnvTables {
            task: self.task.as_ref(),
            planner: self.planner.as_deref(),
            time_parameterizer: self.time_parameterizer.as_deref(),
            router: self.router.as_ref(),
            action_mapping: &self.action_mapping,
            env: &self.env,
        }
    }
}

/// The environment tables, borrowed from [`EnvConfig`] or from the
/// experiment config: the one place that checks them and builds the
/// environment from them.
pub(crate) struct EnvTables<'a> {
    pub task: &'a dyn TaskConfig,
    pub planner: Option<&'a dyn PlannerConfig>,
    pub time_parameterizer: Option<&'a dyn TimeParameterizerConfig>,
    pub router: &'a dyn RouterConfig,
    pub action_mapping: &'a ActionMapping,
    pub env: &'a AugmentedEnvSettings,
}

impl EnvTables<'_> {
    /// Checks values that types cannot express; errors name the field.
    pub fn validate(&self) -> Result<()> {
        let err = |field: &str, msg: &str| Err(Error::config("<config>", field, msg));
        self.task.validate().map_err(|e| e.in_table("task"))?;
        self.env.validate()?;
        self.action_mapping.validate()?;
        if self.router.build(self.action_mapping)?.may_plan() {
            if self.planner.is_none() {
                return err(
                    "planner",
                    "the router can plan, so a [planner] table is required",
                );
            }
            if self.time_parameterizer.is_none() {
                return err(
                    "time_parameterizer",
                    "the router can plan, so a [time_parameterizer] table is required",
                );
            }
        }
        Ok(())
    }

    /// Builds the augmented environment.
    pub fn build(&self) -> Result<AugmentedEnv> {
        let sim = self.task.build()?;
        let mut builder = AugmentedEnv::builder(sim)
            .router(self.router.build(self.action_mapping)?)
            .action_mapping(*self.action_mapping)
            .settings(self.env.clone());
        if let Some(p) = self.planner {
            builder = builder.planner(p.build()?);
        }
        if let Some(t) = self.time_parameterizer {
            builder = builder.time_parameterizer(t.build()?);
        }
        builder.build()
    }
}
