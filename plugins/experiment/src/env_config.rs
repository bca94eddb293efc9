//! The environment part of an experiment config: what builds the
//! [`AugmentedEnv`], without the agent or the schedule, so that code with no
//! learning agent (the Python package, a planner study) reads the same TOML
//! as `waymaker train` and builds the same environment.

use std::path::PathBuf;

use serde::de::IgnoredAny;
use serde::{Deserialize, Serialize};

use crate::TrajectoryReuse;
use waymaker::{
    ActionMapping, ActionSpaceConfig, AugmentedEnv, AugmentedEnvSettings, Error, PlannerConfig,
    Result, RouterConfig, TaskConfig, TimeParameterizerConfig,
};

/// The environment tables of an experiment config: `[task]`, `[planner]`,
/// `[time_parameterizer]`, `[action_space]` and `[env]`.
///
/// It reads a whole experiment config (a preset or a `waymaker train`
/// file): the tables that describe the experiment rather than the
/// environment (`name`, `seeds`, `output_dir`, `[trajectory_reuse]`,
/// `[agent]`, `[schedule]`) are read past without building the agent, so
/// no agent plugin needs to be linked. Any other key is an error.
///
/// ```
/// use waymaker_experiment::EnvConfig;
/// let text = r#"
///     name = "walk"
///     [task]
///     type = "point-robot"
///     [action_space]
///     router = { type = "never_plan" }
///     [agent]
///     type = "an agent this program does not link"
///     [schedule]
///     total_env_steps = 1000
/// "#;
/// let config = EnvConfig::from_toml_str(text, "walk.toml").unwrap();
/// let mut env = config.build().unwrap();
/// assert_eq!(env.reset(0).len(), env.observation_dim());
/// ```
#[derive(Debug, Serialize)]
pub struct EnvConfig {
    /// The simulated task.
    pub task: Box<dyn TaskConfig>,
    /// The motion planner (needed unless the router never plans).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub planner: Option<Box<dyn PlannerConfig>>,
    /// The time parameterizer (needed unless the router never plans).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_parameterizer: Option<Box<dyn TimeParameterizerConfig>>,
    /// The action space: the map from policy output to displacement and
    /// the rule that routes each action.
    pub action_space: ActionSpaceConfig,
    /// Settings of the augmented environment (the `[env]` table).
    #[serde(rename = "env")]
    pub settings: AugmentedEnvSettings,
}

impl EnvConfig {
    /// Parses the environment tables of an experiment config (TOML text);
    /// `origin` names the file in errors, which name the field as well.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self> {
        let file: ConfigFile<Option<IgnoredAny>, Option<IgnoredAny>> =
            waymaker::config::from_toml_str(text, origin)?;
        let (config, _) = file.split().map_err(|e| e.in_file(origin))?;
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
        let err = |field: &str, msg: &str| Err(Error::config("<config>", field, msg));
        self.task.validate().map_err(|e| e.in_table("task"))?;
        self.settings.validate()?;
        if self.action_space.build()?.may_plan() {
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

    /// Builds the augmented environment, as `waymaker train` does.
    pub fn build(&self) -> Result<AugmentedEnv> {
        let sim = self.task.build()?;
        let mut builder = AugmentedEnv::builder(sim)
            .action_space(self.action_space.build()?)
            .settings(self.settings.clone());
        if let Some(p) = &self.planner {
            builder = builder.planner(p.build()?);
        }
        if let Some(t) = &self.time_parameterizer {
            builder = builder.time_parameterizer(t.build()?);
        }
        builder.build()
    }
}

/// Every table of a config file, in one list: read as an experiment
/// ([`ExperimentConfig`](crate::ExperimentConfig), `Agent` and `Schedule`
/// built) or as its environment alone ([`EnvConfig`], both read past).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ConfigFile<Agent, Schedule> {
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub seeds: Option<Vec<u64>>,
    #[serde(default)]
    pub output_dir: Option<PathBuf>,
    pub task: Box<dyn TaskConfig>,
    #[serde(default)]
    pub planner: Option<Box<dyn PlannerConfig>>,
    #[serde(default)]
    pub time_parameterizer: Option<Box<dyn TimeParameterizerConfig>>,
    #[serde(default)]
    pub action_space: Option<ActionSpaceConfig>,
    #[serde(default)]
    pub env: AugmentedEnvSettings,
    #[serde(default)]
    pub trajectory_reuse: Option<TrajectoryReuse>,
    pub agent: Agent,
    pub schedule: Schedule,
    /// The layout before `[action_space]` (still written in older run
    /// directories): a top-level `[router]`, read into `action_space`.
    #[serde(default)]
    router: Option<Box<dyn RouterConfig>>,
    /// The same: a top-level `[action_mapping]`.
    #[serde(default)]
    action_mapping: Option<ActionMapping>,
}

/// The experiment's own tables of a [`ConfigFile`].
pub(crate) struct ExperimentTables<Agent, Schedule> {
    pub name: Option<String>,
    pub seeds: Option<Vec<u64>>,
    pub output_dir: Option<PathBuf>,
    pub trajectory_reuse: Option<TrajectoryReuse>,
    pub agent: Agent,
    pub schedule: Schedule,
}

impl<Agent, Schedule> ConfigFile<Agent, Schedule> {
    /// The environment and the experiment's own tables. A config in the
    /// layout before `[action_space]` (top-level `[router]` and
    /// `[action_mapping]`) reads as the same action space; one that mixes
    /// both layouts is refused with what to write.
    pub fn split(self) -> Result<(EnvConfig, ExperimentTables<Agent, Schedule>)> {
        let err = |field: &str, msg: &str| Err(Error::config("<config>", field, msg));
        let action_space =
            match (self.action_space, self.router, self.action_mapping) {
                (Some(space), None, None) => space,
                (None, Some(router), mapping) => ActionSpaceConfig {
                    mapping: mapping.unwrap_or_default(),
                    router,
                },
                (Some(_), router, _) => {
                    let table = if router.is_some() {
                        "router"
                    } else {
                        "action_mapping"
                    };
                    return err(
                        table,
                        "the action space is written once, in [action_space]: move this table's \
                     fields into `action_space.router` (or `action_space.mapping`) and remove it",
                    );
                }
                (None, None, Some(_)) => {
                    return err(
                        "action_mapping",
                        "expected an [action_space] table with this map as `mapping` and a \
                     `router` (e.g. `router = { type = \"norm_threshold\" }`)",
                    )
                }
                (None, None, None) => return err(
                    "action_space",
                    "expected an [action_space] table with a `router` (e.g. `router = { type = \
                     \"never_plan\" }`) and a `mapping` (default: `{ type = \"linear\", \
                     action_range = 2.0 }`)",
                ),
            };
        let env = EnvConfig {
            task: self.task,
            planner: self.planner,
            time_parameterizer: self.time_parameterizer,
            action_space,
            settings: self.env,
        };
        let experiment = ExperimentTables {
            name: self.name,
            seeds: self.seeds,
            output_dir: self.output_dir,
            trajectory_reuse: self.trajectory_reuse,
            agent: self.agent,
            schedule: self.schedule,
        };
        Ok((env, experiment))
    }
}
