//! `waymaker bench topp`: times every path of a `topp_paths.json` file with
//! the time-optimal parameterization and prints per-path duration, compute
//! time and the largest velocity / acceleration ratios to the limits over a
//! dense sampling, and their medians, as JSON.

use std::path::PathBuf;

/// Benchmark the time-optimal path parameterization.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The paths file (format in docs/bench-formats.md).
    #[arg(long)]
    pub paths: PathBuf,
    /// Grid points of the cone program per path.
    #[arg(long, default_value_t = waymaker_timing::topp::DEFAULT_GRID_POINTS)]
    pub grid: usize,
    /// Parts each program interval is split into by the refinement (1: the
    /// cone program's solution as is).
    #[arg(long, default_value_t = waymaker_timing::topp::DEFAULT_REFINE_FACTOR)]
    pub refine_factor: usize,
    /// Timed repeats per path; the best is reported as `compute_s`.
    #[arg(long, default_value_t = 5)]
    pub repeats: usize,
    /// Dense samples per grid interval for the limit ratios (at least 10).
    #[arg(long, default_value_t = 16)]
    pub dense: usize,
}

/// Runs the benchmark and prints its report.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.dense < 10 {
        anyhow::bail!(
            "--dense is {}; expected at least 10 samples per grid interval",
            args.dense
        );
    }
    let report = waymaker_bench::topp::topp_benchmark_with(
        &args.paths,
        &waymaker_bench::topp::ToppBenchOptions {
            grid_points: args.grid,
            refine_factor: args.refine_factor,
            repeats: args.repeats.max(1),
            dense_samples_per_interval: args.dense,
        },
    )?;
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}
