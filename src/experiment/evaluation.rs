//! Evaluation of the deterministic policy.

use serde::{Deserialize, Serialize};

use crate::rng::derive_seed;
use crate::{Agent, AugmentedEnv, Result};

/// The result of one evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalRecord {
    /// Training env steps when the evaluation ran.
    pub env_steps: u64,
    /// Training policy interactions when the evaluation ran.
    pub policy_interactions: u64,
    /// Episodes evaluated.
    pub episodes: usize,
    /// Fraction of successful episodes.
    pub success_rate: f64,
    /// Lower end of the 95 % Wilson interval of the success rate.
    pub success_ci_low: f64,
    /// Upper end of the 95 % Wilson interval.
    pub success_ci_high: f64,
    /// Mean episode return.
    pub mean_return: f64,
    /// Mean env steps per episode.
    pub mean_env_steps: f64,
    /// Fraction of actions routed to the planner.
    pub planner_ratio: f64,
}

/// The 95 % Wilson score interval of `successes` out of `n`.
///
/// ```
/// let (lo, hi) = waymaker::experiment::wilson_interval(9, 10);
/// assert!(lo > 0.55 && lo < 0.6 && hi > 0.98 && hi <= 1.0);
/// ```
pub fn wilson_interval(successes: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let z = 1.959_963_984_540_054_f64;
    let n_f = n as f64;
    let p = successes as f64 / n_f;
    let denom = 1.0 + z * z / n_f;
    let centre = (p + z * z / (2.0 * n_f)) / denom;
    let half = z * (p * (1.0 - p) / n_f + z * z / (4.0 * n_f * n_f)).sqrt() / denom;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// Runs `episodes` episodes of the deterministic policy on `env` (episode
/// seeds derived from `seed`, independent of training) and summarises them.
/// `on_step` sees every augmented step (for rendering).
pub fn evaluate(
    env: &mut AugmentedEnv,
    agent: &mut dyn Agent,
    episodes: usize,
    seed: u64,
    mut on_step: impl FnMut(usize, &crate::AugmentedStep),
) -> Result<EvalRecord> {
    let mut successes = 0;
    let mut total_return = 0.0;
    let mut total_steps = 0u64;
    let (mut actions, mut planned) = (0u64, 0u64);
    for ep in 0..episodes {
        let mut obs = env.reset(derive_seed(seed, 0x6576_616c_0000 + ep as u64));
        let mut success = false;
        loop {
            let action = agent.act(&obs, false);
            let step = env.step(&action)?;
            actions += 1;
            planned += step.info.planned as u64;
            total_return += step.undiscounted_reward;
            total_steps += step.duration as u64;
            success |= step.info.success;
            on_step(ep, &step);
            obs = step.observation;
            if step.terminated || step.truncated {
                break;
            }
        }
        successes += success as usize;
    }
    let (lo, hi) = wilson_interval(successes, episodes);
    let n = episodes.max(1) as f64;
    Ok(EvalRecord {
        env_steps: 0,
        policy_interactions: 0,
        episodes,
        success_rate: successes as f64 / n,
        success_ci_low: lo,
        success_ci_high: hi,
        mean_return: total_return / n,
        mean_env_steps: total_steps as f64 / n,
        planner_ratio: if actions == 0 {
            0.0
        } else {
            planned as f64 / actions as f64
        },
    })
}
