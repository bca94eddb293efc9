//! The environment part of an experiment config: what builds the
//! [`AugmentedEnv`], without the agent or the schedule, so that code with no
//! learning agent (the Python package, a planner study) reads the same TOML
//! as `waymaker train` and builds the same environment.

use serde::de::IgnoredAny;
use serde::Deserialize;

use crate::{
    ActionMapping, ActionRouter, AugmentedEnv, AugmentedEnvSettings, Error, PlannerConfig, Result,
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
/// use waymaker::experiment::EnvConfig;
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
    pub router: Box<dyn ActionRouter>,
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
        let config: Self = crate::config::from_toml_str(text, origin)?;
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
        validate_env_tables(
            self.router.as_ref(),
            &self.action_mapping,
            &self.env,
            self.planner.is_some(),
            self.time_parameterizer.is_some(),
        )
    }

    /// Builds the augmented environment, as `waymaker train` does.
    pub fn build(&self) -> Result<AugmentedEnv> {
        build_env(
            self.task.as_ref(),
            self.planner.as_deref(),
            self.time_parameterizer.as_deref(),
            self.router.as_ref(),
            &self.action_mapping,
            &self.env,
        )
    }
}

/// The checks of the environment tables, shared by [`EnvConfig`] and the
/// experiment config.
pub(crate) fn validate_env_tables(
    router: &dyn ActionRouter,
    mapping: &ActionMapping,
    env: &AugmentedEnvSettings,
    has_planner: bool,
    has_time_parameterizer: bool,
) -> Result<()> {
    let err = |field: &str, msg: &str| Err(Error::config("<config>", field, msg));
    env.validate()?;
    mapping.validate()?;
    router.validate()?;
    if router.may_plan() {
        if !has_planner {
            return err(
                "planner",
                "the router can plan, so a [planner] table is required",
            );
        }
        if !has_time_parameterizer {
            return err(
                "time_parameterizer",
                "the router can plan, so a [time_parameterizer] table is required",
            );
        }
    }
    Ok(())
}

/// Builds the augmented environment from the environment tables.
pub(crate) fn build_env(
    task: &dyn TaskConfig,
    planner: Option<&dyn PlannerConfig>,
    time_parameterizer: Option<&dyn TimeParameterizerConfig>,
    router: &dyn ActionRouter,
    mapping: &ActionMapping,
    env: &AugmentedEnvSettings,
) -> Result<AugmentedEnv> {
    let sim = task.build()?;
    let mut builder = AugmentedEnv::builder(sim)
        .router(clone_router(router)?)
        .action_mapping(*mapping)
        .settings(env.clone());
    if let Some(p) = planner {
        builder = builder.planner(p.build()?);
    }
    if let Some(t) = time_parameterizer {
        builder = builder.time_parameterizer(t.build()?);
    }
    builder.build()
}

/// Routers are small data; a copy goes into each environment.
fn clone_router(router: &dyn ActionRouter) -> Result<Box<dyn ActionRouter>> {
    let value =
        serde_json::to_value(router).map_err(|e| Error::InvalidInput(format!("router: {e}")))?;
    serde_json::from_value(value).map_err(|e| Error::InvalidInput(format!("router: {e}")))
}
