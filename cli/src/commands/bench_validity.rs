//! `waymaker bench validity`: ns per state check of a scene's fast checker.

use std::path::PathBuf;

/// Times the validity checker of a planning scene on uniform random states
/// within its joint limits (one thread) and prints one JSON line with
/// `scene`, `n_states`, `ns_per_check`, `valid_fraction` (and more).
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Planning-scene file (the format of docs/bench-formats.md).
    #[arg(long)]
    pub scene: PathBuf,
    /// Number of random states to check.
    #[arg(long, default_value_t = 1_000_000)]
    pub states: usize,
    /// Seed of the state sampler.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Timed passes over the same states; each figure is the median pass.
    #[arg(long, default_value_t = waymaker_bench::validity::DEFAULT_PASSES)]
    pub passes: usize,
}

/// Runs the benchmark and prints its JSON.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.states == 0 {
        return super::usage("--states must be at least 1");
    }
    if args.passes == 0 {
        return super::usage("--passes must be at least 1");
    }
    let result = waymaker_bench::validity::validity_benchmark(
        &args.scene,
        args.states,
        args.seed,
        args.passes,
    )?;
    println!("{}", serde_json::to_string(&result)?);
    Ok(())
}
