//! The simulator speed benchmark, `waymaker bench sim`: env steps and
//! physics substeps per second of a rapier task
//! ([`waymaker_rapier::make_task`]) under random joint-target actions, one
//! thread.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use waymaker::{Result, SeededRng, Simulator};

use waymaker_rapier::make_task;

use crate::stats::upper_median;

/// What [`sim_benchmark`] measures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimBenchmarkReport {
    /// Task name.
    pub task: String,
    /// Env steps (`Simulator::step` calls) per wall-clock second, best of
    /// the repeats.
    pub env_steps_per_s: f64,
    /// Median over the repeats.
    pub env_steps_per_s_median: f64,
    /// Physics substeps (integration steps with a constraint solve) per
    /// second, best of the repeats.
    pub substeps_per_s: f64,
    /// Physics substeps per env step: pipeline steps × solver substeps.
    pub substeps_per_env_step: usize,
    /// rapier pipeline steps (collision detection + solve) per env step.
    pub pipeline_steps_per_env_step: usize,
    /// Length of one physics substep (s).
    pub substep_s: f64,
    /// Simulated seconds per env step.
    pub control_period_s: f64,
    /// Simulated seconds per wall-clock second (best).
    pub realtime_factor: f64,
    /// Env steps per repeat.
    pub n_steps: usize,
    /// Repeats.
    pub repeats: usize,
    /// Episodes reset during the run (resets are timed too).
    pub resets: usize,
}

impl SimBenchmarkReport {
    /// The report as one JSON line.
    pub fn json_line(&self) -> String {
        serde_json::to_string(self).expect("plain numbers serialize")
    }
}

/// Runs `n_steps` env steps of the named task with random actions (each joint
/// target is the current position plus a uniform displacement of at most
/// 0.1 rad, the largest direct action of the paper's `eta`), resetting when
/// an episode ends, three times; reports the best and the median rate.
pub fn sim_benchmark(task: &str, n_steps: usize, seed: u64) -> Result<SimBenchmarkReport> {
    let mut sim = make_task(task)?;
    let physics = sim.spec().physics.clone();
    let dof = sim.spec().arm.dof();
    let mut rng = SeededRng::seed_from_u64(seed);
    let mut target = vec![0.0; dof];
    let mut q = vec![0.0; dof];
    let repeats = 3;
    let mut rates = Vec::with_capacity(repeats);
    let mut resets = 0;
    let mut episode = seed;
    for _ in 0..repeats {
        sim.reset(episode);
        let start = Instant::now();
        for _ in 0..n_steps {
            sim.joint_positions_into(&mut q);
            for (t, qi) in target.iter_mut().zip(&q) {
                *t = qi + rng.random_range(-0.1..=0.1);
            }
            let out = sim.step(&target)?;
            if out.terminated || out.truncated {
                episode += 1;
                resets += 1;
                sim.reset(episode);
            }
        }
        rates.push(n_steps as f64 / start.elapsed().as_secs_f64());
    }
    // Sorts the rates: the best is the last.
    let median = upper_median(&mut rates).expect("three repeats");
    let best = rates[repeats - 1];
    let substeps = physics.substeps * physics.solver_iterations;
    Ok(SimBenchmarkReport {
        task: task.to_string(),
        env_steps_per_s: best,
        env_steps_per_s_median: median,
        substeps_per_s: best * substeps as f64,
        substeps_per_env_step: substeps,
        pipeline_steps_per_env_step: physics.substeps,
        substep_s: physics.control_period_s / substeps as f64,
        control_period_s: physics.control_period_s,
        realtime_factor: best * physics.control_period_s,
        n_steps,
        repeats,
        resets,
    })
}
