//! `waymaker bench sac`: gradient updates per second.
//!
//! For each hidden size the agent is built with random parameters and a
//! replay buffer of random transitions, warmed up, and timed over several
//! repeats (best and median reported). The same update written naively with
//! autograd ([`crate::reference::NaiveSac`]) is timed in the same process
//! and interleaved with it, so that the speed-up holds on a noisy machine.
//!
//! `gflops_per_s` counts the matmul FLOPs this implementation performs per
//! update (2 per multiply-add):
//! actor forward on `2B` rows (`s` and `s'`), target critics on `B`, twin
//! critics on `2B` (`(s, a)` and `(s, a~)`), critic weight gradients on `B`
//! rows and input gradients on `B` rows per critic plus `B` rows in all for
//! the actor loss (each `(s, a~)` row goes back through its smaller critic
//! only), actor weight and input gradients on `B`.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use waymaker::{Agent, Result, SeededRng, Transition};

use crate::networks::{actor_dims, critic_dims, forward_flops};
use crate::reference::NaiveSac;
use crate::{DeviceChoice, Sac, SacConfig};

/// What to measure.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BenchOptions {
    /// Observation dimension (20, MoPA-RL's 2-D pusher).
    pub obs_dim: usize,
    /// Action dimension (4).
    pub action_dim: usize,
    /// Minibatch size.
    pub batch: usize,
    /// Hidden layer widths to measure (actor and critics alike).
    pub hidden: Vec<Vec<usize>>,
    /// Device.
    pub device: DeviceChoice,
    /// Threads of an update (`None`: the agent's default, see `SacConfig::num_threads`).
    pub threads: Option<usize>,
    /// Seconds per timed repeat.
    pub seconds_per_repeat: f64,
    /// Timed repeats (best and median reported).
    pub repeats: usize,
    /// Also time the naive autograd reference.
    pub reference: bool,
}

impl Default for BenchOptions {
    fn default() -> Self {
        Self {
            obs_dim: 20,
            action_dim: 4,
            batch: 256,
            hidden: vec![vec![256, 256], vec![64, 64]],
            device: DeviceChoice::Cpu,
            threads: Some(2),
            seconds_per_repeat: 1.0,
            repeats: 5,
            reference: true,
        }
    }
}

/// One line of the benchmark.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BenchResult {
    /// Hidden layer widths.
    pub hidden: Vec<usize>,
    /// Minibatch size.
    pub batch: usize,
    /// Best updates per second over the repeats.
    pub updates_per_s: f64,
    /// Median updates per second.
    pub updates_per_s_median: f64,
    /// Achieved GFLOP/s at the best rate (matmul FLOPs of this implementation).
    pub gflops_per_s: f64,
    /// Matmul FLOPs per update of this implementation.
    pub flops_per_update: f64,
    /// Matmul FLOPs per update of a Stable-Baselines3-style update (for comparison).
    pub sb3_flops_per_update: f64,
    /// The device, e.g. `"cpu"` or `"cuda:0"`.
    pub device: String,
    /// Threads of an update (two side by side when 2 or more).
    pub threads: usize,
    /// Timed repeats.
    pub repeats: usize,
    /// Best updates per second of the naive autograd reference.
    pub reference_updates_per_s: Option<f64>,
    /// `updates_per_s / reference_updates_per_s`.
    pub speedup_vs_reference: Option<f64>,
}

/// Matmul FLOPs of one update, this implementation and an SB3-style one.
pub fn flops_per_update(
    obs_dim: usize,
    action_dim: usize,
    hidden: &[usize],
    batch: usize,
) -> (f64, f64) {
    let a = actor_dims(obs_dim, action_dim, hidden);
    let c = critic_dims(obs_dim, action_dim, hidden);
    let actor = forward_flops(&a, 1, batch);
    let critics = forward_flops(&c, 2, batch);
    // Input gradient of a layer stack, skipping the first layer's (not needed).
    let input_grad = |dims: &[usize], copies: usize| forward_flops(&dims[1..], copies, batch);
    let ours = 2.0 * actor // forward s, s'
        + critics // target
        + 2.0 * critics // (s, a) and (s, a~)
        + critics // critic weight gradients
        + input_grad(&c, 2) // critic input gradients, (s, a) rows
        + input_grad(&c, 1) // and (s, a~) rows, through the smaller critic
        + 2.0 * batch as f64 * (action_dim * c[1]) as f64 // d a~ through layer 1
        + actor // actor weight gradients
        + input_grad(&a, 1); // actor input gradients
                             // SB3: the same forwards, full weight and input gradients through the
                             // critics for the actor loss too.
    let sb3 = 3.0 * actor + 6.0 * critics + input_grad(&c, 2) + input_grad(&a, 1);
    (ours, sb3)
}

fn filled_agent(opts: &BenchOptions, hidden: &[usize]) -> Result<Sac> {
    let config = SacConfig {
        actor_hidden: hidden.to_vec(),
        critic_hidden: hidden.to_vec(),
        batch_size: opts.batch,
        buffer_size: 10_000,
        learning_starts: 0,
        device: opts.device,
        num_threads: opts.threads,
        ..SacConfig::default()
    };
    let mut sac = Sac::new(config, opts.obs_dim, opts.action_dim, 1)?;
    let mut rng = SeededRng::seed_from_u64(2);
    let mut v = |n: usize| -> Vec<f64> { (0..n).map(|_| rng.random_range(-1.0..1.0)).collect() };
    for k in 0..10_000 {
        sac.observe(Transition {
            observation: v(opts.obs_dim),
            action: v(opts.action_dim),
            reward: v(1)[0],
            next_observation: v(opts.obs_dim),
            terminated: k % 97 == 0,
            truncated: false,
            duration: 1 + k % 5,
        })?;
    }
    Ok(sac)
}

/// Times `step` for about `seconds`; returns updates per second.
fn rate(seconds: f64, mut step: impl FnMut() -> Result<()>) -> Result<f64> {
    let start = Instant::now();
    let mut n = 0u64;
    loop {
        for _ in 0..10 {
            step()?;
        }
        n += 10;
        let t = start.elapsed().as_secs_f64();
        if t >= seconds {
            return Ok(n as f64 / t);
        }
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// Runs the benchmark; one result per hidden size.
pub fn sac_benchmark(opts: &BenchOptions) -> Result<Vec<BenchResult>> {
    let mut results = Vec::new();
    for hidden in &opts.hidden {
        let mut sac = filled_agent(opts, hidden)?;
        let mut naive = opts.reference.then(|| NaiveSac::from_agent(&sac));
        sac.train_steps(20)?;
        if let Some(n) = naive.as_mut() {
            for _ in 0..5 {
                n.update();
            }
        }
        let (mut ours, mut theirs) = (Vec::new(), Vec::new());
        for _ in 0..opts.repeats.max(1) {
            ours.push(rate(opts.seconds_per_repeat, || {
                sac.train_steps(1).map(|_| ())
            })?);
            if let Some(n) = naive.as_mut() {
                theirs.push(rate(opts.seconds_per_repeat / 2.0, || {
                    n.update();
                    Ok(())
                })?);
            }
        }
        // the final update reads its metrics back: a check that it is finite
        sac.train_steps(1)?;
        let best = ours.iter().cloned().fold(0.0, f64::max);
        let (flops, sb3_flops) =
            flops_per_update(opts.obs_dim, opts.action_dim, hidden, opts.batch);
        let reference = (!theirs.is_empty()).then(|| theirs.iter().cloned().fold(0.0, f64::max));
        results.push(BenchResult {
            hidden: hidden.clone(),
            batch: opts.batch,
            updates_per_s: best,
            updates_per_s_median: median(ours.clone()),
            gflops_per_s: best * flops / 1e9,
            flops_per_update: flops,
            sb3_flops_per_update: sb3_flops,
            device: format!("{:?}", sac.device())
                .to_lowercase()
                .replace("cuda(", "cuda:")
                .replace(')', ""),
            threads: sac.config().threads(),
            repeats: ours.len(),
            reference_updates_per_s: reference,
            speedup_vs_reference: reference.map(|r| best / r),
        });
    }
    Ok(results)
}
