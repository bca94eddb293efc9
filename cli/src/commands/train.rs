//! `waymaker train [CONFIG] [--seed N] [--out DIR] [--resume RUN_DIR]`.

use std::path::{Path, PathBuf};

use anyhow::Result;
use waymaker_experiment::{EvalMode, EvalRecord, EvalSummary, MetricsLog, Trainer};

use crate::plots::{save_both, LearningCurve};
use crate::presets::load;
use crate::progress::BarObserver;
use waymaker_experiment::presets::DEFAULT_PRESET;
use waymaker_experiment::seed_results::Band;

/// Train an agent and write metrics, checkpoints, the resolved config and a
/// learning-curve plot under `runs/<name>/<seed>/` (or `--out`).
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A config file or preset name (see `waymaker config list`); default:
    /// `pusher-4obs-mp-sac`.
    pub config: Option<String>,
    /// Seed (default: the config's first seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Run directory (default: `<output_dir>/<name>/<seed>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Continue the run in this directory from its last checkpoint.
    #[arg(long, conflicts_with_all = ["config", "seed", "out"])]
    pub resume: Option<PathBuf>,
    /// Override the schedule's total env steps (e.g. for a short try).
    #[arg(long)]
    pub total_env_steps: Option<u64>,
    /// No progress bar (for logs and scripts).
    #[arg(long)]
    pub quiet: bool,
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    let mut trainer = match &args.resume {
        Some(dir) => Trainer::resume(dir)?,
        None => {
            let spec = args.config.as_deref().unwrap_or(DEFAULT_PRESET);
            let mut config = load(spec)?;
            let seed = args.seed.unwrap_or(config.seeds[0]);
            if let Some(n) = args.total_env_steps {
                config.schedule.total_env_steps = n;
            }
            config.validate()?;
            let dir = args.out.clone().unwrap_or_else(|| config.run_dir(seed));
            Trainer::new(config, seed, &dir)?
        }
    };
    if let (Some(n), Some(_)) = (args.total_env_steps, &args.resume) {
        trainer.set_total_env_steps(n)?;
    }
    let run_dir = trainer.run_dir().to_path_buf();
    let total = trainer.config().schedule.total_env_steps;
    eprintln!(
        "training {} (seed {}) into {}",
        trainer.config().name,
        trainer.state().seed,
        run_dir.display()
    );
    let mut observer = BarObserver::new(total, run_dir.clone())?;
    if args.quiet {
        observer.hide();
    }
    let state = trainer.run(&mut observer)?;
    observer.finish();
    let plots = plot_learning_curve(&run_dir)?;
    if observer.interrupted() {
        eprintln!(
            "interrupted at {} env steps; checkpoint written. Continue with: waymaker train --resume {}",
            state.counters.env_steps,
            run_dir.display()
        );
    } else {
        eprintln!(
            "done: {} env steps, {} policy interactions, {} episodes",
            state.counters.env_steps, state.counters.policy_interactions, state.episodes
        );
    }
    eprintln!("learning curve: {}", plots[0].display());
    Ok(())
}

/// Draws `learning_curve.{png,svg}` from a run's evaluations: success of
/// both evaluation modes with their 95 % intervals, and their mean return.
pub fn plot_learning_curve(run_dir: &Path) -> Result<[PathBuf; 2]> {
    let evals: Vec<EvalRecord> = MetricsLog::new(run_dir, "eval").read()?;
    let label = run_dir
        .parent()
        .and_then(|p| p.file_name())
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into());
    let band = |mode: EvalMode, value: fn(&EvalSummary) -> (f64, f64, f64)| Band {
        label: format!("{label}, {}", mode_name(mode)),
        colour: EvalMode::BOTH.iter().position(|&m| m == mode).unwrap_or(0),
        points: evals
            .iter()
            .map(|e| {
                let (v, lo, hi) = value(e.mode(mode));
                (e.env_steps as f64, v, lo, hi)
            })
            .collect(),
    };
    let success: Vec<Band> = EvalMode::BOTH
        .iter()
        .map(|&m| band(m, |s| (s.success_rate, s.success_ci_low, s.success_ci_high)))
        .collect();
    let returns: Vec<Band> = EvalMode::BOTH
        .iter()
        .map(|&m| band(m, |s| (s.mean_return, s.mean_return, s.mean_return)))
        .collect();
    save_both(
        &run_dir.join("learning_curve"),
        &LearningCurve {
            title: "evaluation success rate (95% CI over eval episodes)",
            success: &success,
            returns: &returns,
        },
    )
}

/// How a mode is named in legends.
fn mode_name(mode: EvalMode) -> &'static str {
    match mode {
        EvalMode::Stochastic => "stochastic",
        EvalMode::Deterministic => "deterministic",
    }
}
