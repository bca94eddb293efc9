//! `waymaker bench sim --task NAME`: simulator speed with random actions, one
//! thread, as one JSON line.

/// Measure env steps/s and physics substeps/s of a task.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Task name: reacher-4obs, pusher-2obs or pusher-4obs.
    #[arg(long, default_value = "pusher-4obs")]
    pub task: String,
    /// Env steps per timed repeat (three repeats; best and median reported).
    #[arg(long, default_value_t = 20_000)]
    pub steps: usize,
    /// Seed of the episodes and of the random actions.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Runs the benchmark and prints its JSON line.
pub fn run(args: Args) -> anyhow::Result<()> {
    let report = waymaker_bench::sim::sim_benchmark(&args.task, args.steps, args.seed)?;
    println!("{}", report.json_line());
    Ok(())
}
