//! The experiment runner of waymaker: a TOML config describes task, planner,
//! time parameterizer, action space, agent and schedule; a
//! [`Trainer`] runs it, writing metrics, checkpoints and the resolved config
//! into a run directory, and resumes exactly where a run stopped. Also here:
//! the environment part of a config alone ([`EnvConfig`], for code with no
//! agent), evaluation in both modes, a run's policy loaded read-only
//! ([`load_policy`]) or exported ([`export_policy`]), and the shipped
//! presets ([`presets`]).
//!
//! The plugins a config names by `type` must be linked into the program,
//! since their registrations come with them: `waymaker_plugins::link()`
//! links every shipped one.
#![warn(missing_docs)]

mod checkpoint_manifest;
mod config;
mod csv_table;
mod end_effector_trace;
mod env_config;
mod evaluation;
mod metrics;
mod policy;
pub mod presets;
mod run_state;
pub mod seed_results;
mod trainer;
mod trajectory_reuse;

pub use checkpoint_manifest::{verify_manifest, write_manifest, MANIFEST_FILE};
pub use config::{ExperimentConfig, Schedule};
pub use csv_table::CsvTable;
pub use end_effector_trace::{CellCounts, EndEffectorTrace, CELLS_FILE, STORED_CELL_M, TRACE_FILE};
pub use env_config::EnvConfig;
pub use evaluation::{evaluate, evaluate_both, wilson_interval, EvalMode, EvalRecord, EvalSummary};
pub use metrics::{
    task_metrics_of, EpisodeRecord, MetricMeans, MetricsLog, PlannerUsage, TaskMetrics,
};
pub use policy::{export_policy, load_policy, LoadedPolicy, POLICY_DIR};
pub use run_state::RunState;
pub use trainer::{Progress, TrainObserver, Trainer, POLICY_SNAPSHOTS_DIR};
pub use trajectory_reuse::{reuse_transitions, TrajectoryReuse};

#[cfg(test)]
mod tests;
