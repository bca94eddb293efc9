//! The experiment loop: a TOML config describes task, planner, time
//! parameterizer, router, action mapping, agent and schedule; a [`Trainer`]
//! runs it, writing metrics, checkpoints and the resolved config into a run
//! directory, and resumes exactly where a run stopped.

mod config;
mod evaluation;
mod metrics;
mod run_state;
mod trainer;
mod trajectory_reuse;

pub use config::{ExperimentConfig, Schedule};
pub use evaluation::{evaluate, wilson_interval, EvalRecord};
pub use metrics::{EpisodeRecord, MetricsLog};
pub use run_state::RunState;
pub use trainer::{Progress, TrainObserver, Trainer};
pub use trajectory_reuse::{reuse_transitions, TrajectoryReuse};

#[cfg(test)]
mod tests;
