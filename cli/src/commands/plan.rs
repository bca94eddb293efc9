//! `waymaker plan`: solve a scene file's queries and write a path file.

use std::path::PathBuf;

/// Solve every query of a scene file and write the solutions in the path-file
/// format of `docs/bench-formats.md` (`states: null` for a query not solved
/// within the scene's time limit). Prints a JSON summary.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scene file in the shared bench format.
    #[arg(long)]
    pub scene: PathBuf,
    /// Planner: rrt_connect, prm, lazy_prm, interpolate_first, or a TOML
    /// planner config file (`type = "..."`).
    #[arg(long)]
    pub planner: String,
    /// Path file to write.
    #[arg(long)]
    pub output: PathBuf,
    /// Seed of the run.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write the planner's raw paths instead of simplified ones.
    #[arg(long)]
    pub no_simplify: bool,
}

/// Plans, writes the path file, prints a summary.
pub fn run(args: Args) -> anyhow::Result<()> {
    let file =
        waymaker_bench::plan::plan_scene(&args.scene, &args.planner, args.seed, !args.no_simplify)?;
    file.to_json_file(&args.output)?;
    let solved = file.paths.iter().filter(|p| p.states.is_some()).count();
    println!(
        "{}",
        serde_json::json!({
            "scene": file.scene,
            "planner": file.planner,
            "output": args.output.display().to_string(),
            "n_queries": file.paths.len(),
            "solved": solved,
        })
    );
    Ok(())
}
