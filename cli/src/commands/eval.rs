//! `waymaker eval RUN_DIR [--episodes K]`.

use std::path::PathBuf;

use anyhow::Result;
use waymaker_experiment::{evaluate_both, load_policy, EvalMode};

/// Evaluate a run's policy from its last checkpoint over K episodes, with
/// sampled (stochastic) and deterministic actions, and print the success
/// rates with their 95 % (Wilson) confidence intervals. The run directory is
/// only read, so a run that is still training can be evaluated; a damaged
/// checkpoint is refused.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The run directory (holds `config.toml` and `checkpoint/`).
    pub run_dir: PathBuf,
    /// Episodes to run.
    #[arg(long, default_value_t = 50)]
    pub episodes: usize,
    /// Seed of the evaluation episodes.
    #[arg(long, default_value_t = 12345)]
    pub seed: u64,
    /// Also render a filmstrip of the first episode (stochastic policy) into
    /// `render-<run>-<seed>` in the current directory.
    #[arg(long)]
    pub render: bool,
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    let mut policy = load_policy(&args.run_dir)?;
    let mut env = policy.build_env()?;
    let counters = policy.state().counters;
    let mut record = evaluate_both(&mut env, policy.agent_mut(), args.episodes, args.seed)?;
    // The training step of the evaluated checkpoint.
    record.env_steps = counters.env_steps;
    record.policy_interactions = counters.policy_interactions;
    println!("{}", serde_json::to_string(&record)?);
    for mode in EvalMode::BOTH {
        let s = record.mode(mode);
        eprintln!(
            "{} ({}): success {:.1}% (95% CI {:.1}–{:.1}%) over {} episodes, mean return {:.2}, planner ratio {:.2}",
            args.run_dir.display(),
            match mode {
                EvalMode::Stochastic => "stochastic",
                EvalMode::Deterministic => "deterministic",
            },
            100.0 * s.success_rate,
            100.0 * s.success_ci_low,
            100.0 * s.success_ci_high,
            s.episodes,
            s.mean_return,
            s.planner_ratio
        );
        for (name, end) in &s.mean_task_at_end {
            let start = s.mean_task_at_start.get(name).copied().unwrap_or(f64::NAN);
            eprintln!("    mean {name}: {start:.3} after the reset, {end:.3} at the end");
        }
    }
    if args.render {
        let out_dir = super::render::default_out(&args.run_dir);
        let out =
            super::render::render_run(&args.run_dir, args.seed, 8, EvalMode::Stochastic, &out_dir)?;
        eprintln!("rendered {}", out.display());
    }
    Ok(())
}
