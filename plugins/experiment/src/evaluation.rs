//! Evaluation of a policy in both of its modes: deterministic (the squashed
//! mean) and stochastic (sampled actions, as MoPA-RL evaluates its
//! planner-augmented agent).

use serde::{Deserialize, Serialize};

use crate::{MetricMeans, PlannerUsage, TaskMetrics};
use waymaker::rng::derive_seed;
use waymaker::{Agent, AugmentedEnv, Result};

/// How the policy picks its actions during an evaluation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EvalMode {
    /// The mode of the policy (`tanh` of the Gaussian mean for SAC).
    Deterministic,
    /// Actions sampled from the policy, as in training.
    Stochastic,
}

impl EvalMode {
    /// Both modes, in the order evaluations run them.
    pub const BOTH: [EvalMode; 2] = [EvalMode::Stochastic, EvalMode::Deterministic];

    /// Whether the policy samples its actions in this mode (the `explore`
    /// argument of [`Agent::act`](waymaker::Agent::act)).
    pub fn explore(self) -> bool {
        self == EvalMode::Stochastic
    }
}

/// The outcome of evaluating one mode over a set of episodes.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct EvalSummary {
    /// Episodes run.
    pub episodes: usize,
    /// Fraction of episodes that solved the task.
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
    /// Planner actions by outcome, over all episodes.
    #[serde(flatten)]
    pub planner: PlannerUsage,
    /// Mean over the episodes of the task metrics after the reset.
    #[serde(default)]
    pub mean_task_at_start: TaskMetrics,
    /// Mean over the episodes of the task metrics in the last state.
    #[serde(default)]
    pub mean_task_at_end: TaskMetrics,
}

/// The result of one evaluation during training: both modes on the same
/// episode seeds. In `eval.csv` the columns of each mode carry its name as
/// a prefix (`stochastic_success_rate`, `deterministic_success_rate`, …).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EvalRecord {
    /// Training env steps when the evaluation ran.
    pub env_steps: u64,
    /// Training policy interactions when the evaluation ran.
    pub policy_interactions: u64,
    /// Sampled actions (the issue's and MoPA-RL's headline figure).
    pub stochastic: EvalSummary,
    /// The policy's mode.
    pub deterministic: EvalSummary,
}

impl EvalRecord {
    /// The summary of `mode`.
    pub fn mode(&self, mode: EvalMode) -> &EvalSummary {
        match mode {
            EvalMode::Stochastic => &self.stochastic,
            EvalMode::Deterministic => &self.deterministic,
        }
    }
}

/// The 95 % Wilson score interval of `successes` out of `n`.
///
/// ```
/// let (lo, hi) = waymaker_experiment::wilson_interval(9, 10);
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

/// Runs `episodes` episodes of the policy in `mode` on `env` (episode `k`
/// resets with a seed derived from `seed` and `k`, so every mode and every
/// evaluation sees the same episodes); `on_step` sees every step.
pub fn evaluate(
    env: &mut AugmentedEnv,
    agent: &mut dyn Agent,
    episodes: usize,
    seed: u64,
    mode: EvalMode,
    mut on_step: impl FnMut(usize, &waymaker::AugmentedStep),
) -> Result<EvalSummary> {
    let mut successes = 0;
    let mut total_return = 0.0;
    let mut total_steps = 0u64;
    let (mut actions, mut planned) = (0u64, 0u64);
    let before = env.counters();
    let (mut at_start, mut at_end) = (MetricMeans::default(), MetricMeans::default());
    for ep in 0..episodes {
        let mut obs = env.reset(derive_seed(seed, 0x6576_616c_0000 + ep as u64));
        at_start.add(env.simulator().task_metrics());
        let mut success = false;
        loop {
            let action = agent.act(&obs, mode.explore())?;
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
        at_end.add(env.simulator().task_metrics());
    }
    let (lo, hi) = wilson_interval(successes, episodes);
    let n = episodes.max(1) as f64;
    Ok(EvalSummary {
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
        planner: PlannerUsage::from_counters(&env.counters().since(&before)),
        mean_task_at_start: at_start.means(),
        mean_task_at_end: at_end.means(),
    })
}

/// Evaluates both modes on the same episodes (see [`evaluate`]).
pub fn evaluate_both(
    env: &mut AugmentedEnv,
    agent: &mut dyn Agent,
    episodes: usize,
    seed: u64,
) -> Result<EvalRecord> {
    let stochastic = evaluate(env, agent, episodes, seed, EvalMode::Stochastic, |_, _| {})?;
    let deterministic = evaluate(
        env,
        agent,
        episodes,
        seed,
        EvalMode::Deterministic,
        |_, _| {},
    )?;
    Ok(EvalRecord {
        env_steps: 0,
        policy_interactions: 0,
        stochastic,
        deterministic,
    })
}
