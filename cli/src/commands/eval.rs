//! `waymaker eval RUN_DIR [--episodes K]`.

use std::path::PathBuf;

use anyhow::Result;
use waymaker::experiment::{evaluate, Trainer};

/// Evaluate a run's deterministic policy over K episodes and print the
/// success rate with its 95 % (Wilson) confidence interval.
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
    /// Also render a filmstrip of the first episode into the run directory.
    #[arg(long)]
    pub render: bool,
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    let mut trainer = Trainer::resume(&args.run_dir)?;
    let mut env = trainer.config().build_env()?;
    let record = evaluate(
        &mut env,
        trainer.agent_mut(),
        args.episodes,
        args.seed,
        |_, _| {},
    )?;
    println!("{}", serde_json::to_string(&record)?);
    eprintln!(
        "{}: success {:.1}% (95% CI {:.1}–{:.1}%) over {} episodes, mean return {:.2}, planner ratio {:.2}",
        args.run_dir.display(),
        100.0 * record.success_rate,
        100.0 * record.success_ci_low,
        100.0 * record.success_ci_high,
        record.episodes,
        record.mean_return,
        record.planner_ratio
    );
    if args.render {
        let out = super::render::render_run(&args.run_dir, args.seed, 8)?;
        eprintln!("rendered {}", out.display());
    }
    Ok(())
}
