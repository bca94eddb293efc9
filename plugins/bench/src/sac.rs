//! `waymaker bench sac`: gradient updates per second of
//! [`waymaker_sac::Sac`].
//!
//! For each hidden size the agent is built with random parameters and a
//! replay buffer of random transitions, warmed up, and timed over several
//! repeats (best and median reported). The same update written naively with
//! autograd ([`waymaker_sac::reference::NaiveSac`]) is timed in the same
//! process and interleaved with it, so that the speed-up holds on a noisy
//! machine.
//!
//! With [`BenchOptions::checkpoint`] the agent is instead a trained one,
//! restored from a training checkpoint with its replay buffer and Adam
//! state, so that the figure is what a long run spends on each update (a
//! fresh agent's state can be faster: subnormal Adam moments, for one,
//! only accumulate over training).
//!
//! `gflops_per_s` counts the matmul FLOPs this implementation performs per
//! update, as [`waymaker_sac::flops_per_update`] counts them.

use std::path::{Path, PathBuf};
use std::time::Instant;

use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use waymaker::{Agent, Result, SeededRng, Transition};

use waymaker_sac::reference::NaiveSac;
use waymaker_sac::{flops_per_update, DeviceChoice, Sac, SacConfig};

use crate::stats::{max, upper_median};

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
    /// A training checkpoint to measure instead of random agents: a
    /// directory holding `sac_checkpoint.bin`, or a run directory (its
    /// `checkpoint/agent/`). Dimensions, widths and batch size are then
    /// the checkpoint's, and `hidden`, `obs_dim`, `action_dim` and `batch`
    /// are not used.
    pub checkpoint: Option<PathBuf>,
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
            checkpoint: None,
        }
    }
}

/// One line of the benchmark.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BenchResult {
    /// Hidden layer widths (the critics'; the FLOP counts assume the
    /// actor's are the same, as in every preset).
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
    /// The checkpoint measured (`None`: a random agent).
    pub checkpoint: Option<String>,
    /// Adam moments that were subnormal when the agent was built (see
    /// [`Sac::subnormal_adam_moments`]).
    pub subnormal_adam_moments: usize,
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

/// Where a measured agent comes from.
enum AgentSource<'a> {
    /// Random parameters and transitions, these hidden widths.
    Random(&'a [usize]),
    /// A training checkpoint (a run directory or its agent directory).
    Checkpoint(&'a Path),
}

/// The checkpoint directory `path` names: itself when it holds
/// `sac_checkpoint.bin`, else a run directory's `checkpoint/agent/`.
fn checkpoint_dir(path: &Path) -> Result<PathBuf> {
    let file = waymaker_sac::checkpoint::CHECKPOINT_FILE;
    let in_run = path.join("checkpoint").join("agent");
    if path.join(file).is_file() {
        Ok(path.to_path_buf())
    } else if in_run.join(file).is_file() {
        Ok(in_run)
    } else {
        Err(waymaker::Error::InvalidInput(format!(
            "{}: expected a directory holding {file} or a run directory with checkpoint/agent/{file}",
            path.display()
        )))
    }
}

/// Runs the benchmark; one result per hidden size, or one for the
/// checkpoint.
pub fn sac_benchmark(opts: &BenchOptions) -> Result<Vec<BenchResult>> {
    let mut results = Vec::new();
    let agents: Vec<AgentSource> = match &opts.checkpoint {
        Some(path) => vec![AgentSource::Checkpoint(path)],
        None => opts.hidden.iter().map(|h| AgentSource::Random(h)).collect(),
    };
    for source in agents {
        let (mut sac, checkpoint) = match source {
            AgentSource::Random(hidden) => (filled_agent(opts, hidden)?, None),
            AgentSource::Checkpoint(path) => {
                let dir = checkpoint_dir(path)?;
                let sac = Sac::from_checkpoint(&dir, Some(opts.device), opts.threads)?;
                (sac, Some(dir.display().to_string()))
            }
        };
        let subnormal_adam_moments = sac.subnormal_adam_moments();
        let hidden = sac.config().critic_hidden.clone();
        let (obs_dim, action_dim, batch) = (
            sac.observation_dim(),
            sac.action_dim(),
            sac.config().batch_size,
        );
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
        let best = max(ours.iter().copied());
        let (flops, sb3_flops) = flops_per_update(obs_dim, action_dim, &hidden, batch);
        let reference = (!theirs.is_empty()).then(|| max(theirs.iter().copied()));
        results.push(BenchResult {
            hidden,
            batch,
            updates_per_s: best,
            updates_per_s_median: upper_median(&mut ours.clone()).expect("one repeat or more"),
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
            checkpoint,
            subnormal_adam_moments,
        });
    }
    Ok(results)
}
