//! `waymaker bench ...`: benchmarks that print JSON, one line per result.

use anyhow::Result;

/// Benchmarks (JSON on stdout, figures comparable with reference tools).
#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// Nanoseconds per state validity check on a scene file.
    Validity(super::bench_validity::Args),
    /// Time-optimal parameterization of the paths of a TOPP bench file.
    Topp(super::bench_topp::Args),
}

/// Runs the benchmark.
pub fn run(cmd: Command) -> Result<()> {
    match cmd {
        Command::Validity(a) => super::bench_validity::run(a),
        Command::Topp(a) => super::bench_topp::run(a),
    }
}
