//! `waymaker bench plan`: the planner benchmark on a planning scene (`docs/bench-formats.md`).

use std::path::PathBuf;

/// Solve every query of scene files on one thread and print one JSON object
/// per (scene, planner): success rate, solve time median and p95, raw and
/// simplified path length medians, validity checks per query (and the
/// roadmap's build time and size for PRM planners).
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scene file(s) in the shared bench format.
    #[arg(long, required = true, num_args = 1..)]
    pub scene: Vec<PathBuf>,
    /// Planner: rrt_connect, prm, lazy_prm, interpolate_first, or a TOML
    /// planner config file (`type = "..."`). Repeat for several; all named
    /// planners when omitted.
    #[arg(long)]
    pub planner: Vec<String>,
    /// Seed of the run (query k uses a stream derived from it).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Runs the benchmark and prints JSON lines.
pub fn run(args: Args) -> anyhow::Result<()> {
    let planners: Vec<String> = if args.planner.is_empty() {
        waymaker_bench::plan::PLANNER_NAMES
            .iter()
            .map(|s| s.to_string())
            .collect()
    } else {
        args.planner.clone()
    };
    for scene in &args.scene {
        for planner in &planners {
            let report = waymaker_bench::plan::plan_benchmark(scene, planner, args.seed)?;
            println!("{}", serde_json::to_string(&report)?);
        }
    }
    Ok(())
}
