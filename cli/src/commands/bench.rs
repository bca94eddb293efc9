//! `waymaker bench ...`: benchmarks that print JSON, one line per result.

use anyhow::Result;

/// Benchmarks (JSON on stdout, figures comparable with reference tools).
#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// Nanoseconds per state validity check on a scene file.
    Validity(super::bench_validity::Args),
    /// Time-optimal parameterization of the paths of a TOPP bench file.
    Topp(super::bench_topp::Args),
    /// Solve every query of scene files with a planner.
    Plan(super::bench_plan::Args),
    /// Env steps and physics substeps per second of a task.
    Sim(super::bench_sim::Args),
    /// SAC gradient updates per second.
    Sac(super::bench_sac::Args),
}

/// Runs the benchmark.
pub fn run(cmd: Command) -> Result<()> {
    match cmd {
        Command::Validity(a) => super::bench_validity::run(a),
        Command::Topp(a) => super::bench_topp::run(a),
        Command::Sac(a) => super::bench_sac::run(a),
        Command::Plan(a) => super::bench_plan::run(a),
        Command::Sim(a) => super::bench_sim::run(a),
    }
}
