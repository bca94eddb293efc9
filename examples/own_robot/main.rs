//! Tutorial 2 (docs/tutorials/02-own-robot.md): a robot of your own, from
//! a URDF, with a planner in the action space, trained from your own
//! program. The task is registered under `type = "three-link-reacher"` and
//! the experiment is a TOML file, as for the shipped tasks.
//!
//! ```sh
//! cargo run --release -p waymaker-examples --example own_robot            # 20k env steps
//! cargo run --release -p waymaker-examples --example own_robot -- --quick # a few seconds
//! ```
//!
//! Arguments: an experiment file (default: the tutorial's), `--quick`,
//! `--out DIR` (default: the file's `output_dir/name/seed`).

mod arm;
mod task;

use std::path::PathBuf;

use anyhow::Context;
use waymaker_experiment::{EvalRecord, ExperimentConfig, TrainObserver, Trainer};

const CONFIG: &str = "examples/own_robot/three_link_reacher.toml";

/// Prints each evaluation as it comes.
struct PrintEvaluations;

impl TrainObserver for PrintEvaluations {
    fn on_eval(&mut self, r: &EvalRecord) {
        println!(
            "{:>6} env steps: success {:.2} (stochastic) {:.2} (deterministic), return {:.1}, planner share {:.2}",
            r.env_steps,
            r.stochastic.success_rate,
            r.deterministic.success_rate,
            r.stochastic.mean_return,
            r.stochastic.planner_ratio
        );
    }
}

fn main() -> anyhow::Result<()> {
    let (mut config_path, mut quick, mut out) = (PathBuf::from(CONFIG), false, None);
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--quick" => quick = true,
            "--out" => {
                out = Some(PathBuf::from(
                    args.next().context("--out needs a directory")?,
                ))
            }
            flag if flag.starts_with("--") => anyhow::bail!("unknown flag {flag}"),
            file => config_path = PathBuf::from(file),
        }
    }
    // The shipped planners, time parameterizers and SAC; this program's own
    // task registers itself by being linked (its `#[typetag::serde]` impl).
    waymaker_plugins::link();
    let mut config = ExperimentConfig::from_file(&config_path)?;
    if quick {
        config.schedule.total_env_steps = 3000;
        config.schedule.eval_interval = 300;
        config.schedule.eval_episodes = 2;
    }
    let seed = config.seeds[0];
    let run_dir = out.unwrap_or_else(|| config.run_dir(seed));
    let mut trainer = Trainer::new(config, seed, &run_dir)
        .with_context(|| format!("starting a run in {}", run_dir.display()))?;
    let state = trainer.run(&mut PrintEvaluations)?;
    println!(
        "{} env steps, {} policy interactions, {} episodes; run directory {}",
        state.counters.env_steps,
        state.counters.policy_interactions,
        state.episodes,
        run_dir.display()
    );
    Ok(())
}
