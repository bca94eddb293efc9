//! What a checkpoint holds besides the agent.

use std::path::Path;

use serde::{Deserialize, Serialize};

use waymaker::{Counters, Error, Result};

/// The trainer's own state: counters, schedule positions and how many
/// metric rows belong to it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunState {
    /// The run's seed.
    pub seed: u64,
    /// The environment's counters.
    pub counters: Counters,
    /// Finished training episodes.
    pub episodes: u64,
    /// Env steps at which the next evaluation is due.
    pub next_eval_at: u64,
    /// Env steps at which the next checkpoint is due.
    pub next_checkpoint_at: u64,
    /// Env steps from which the next policy snapshot is due.
    #[serde(default)]
    pub next_policy_snapshot_at: u64,
    /// Rows in the episode metrics.
    pub episode_rows: u64,
    /// Rows in the evaluation metrics.
    pub eval_rows: u64,
    /// Rows in the end-effector trace.
    pub trace_rows: u64,
    /// Wall-clock seconds of all sessions of this run.
    pub wall_time_s: f64,
    /// Whether the schedule is complete.
    pub finished: bool,
}

impl RunState {
    /// Reads `state.json` from a checkpoint directory.
    pub fn load(dir: &Path) -> Result<Self> {
        let path = dir.join("state.json");
        let bytes = std::fs::read(&path).map_err(|e| Error::io(&path, e))?;
        serde_json::from_slice(&bytes).map_err(|e| Error::Checkpoint {
            path,
            message: format!("state.json is not a run state: {e}"),
        })
    }

    /// Writes `state.json` into a checkpoint directory, atomically.
    pub fn save(&self, dir: &Path) -> Result<()> {
        let bytes = serde_json::to_vec_pretty(self)
            .map_err(|e| Error::InvalidInput(format!("run state: {e}")))?;
        waymaker::io::write_atomic(&dir.join("state.json"), &bytes)
    }
}
