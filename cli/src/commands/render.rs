//! `waymaker render RUN_DIR`: a filmstrip of one episode (the paper's Fig. 4).

use std::path::{Path, PathBuf};

use anyhow::Result;

/// Render one episode of a run's deterministic policy as a filmstrip, with
/// the planner's target configurations drawn as ghost arms.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The run directory.
    pub run_dir: PathBuf,
    /// Seed of the rendered episode.
    #[arg(long, default_value_t = 12345)]
    pub seed: u64,
    /// Frames in the filmstrip.
    #[arg(long, default_value_t = 8)]
    pub frames: usize,
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    let out = render_run(&args.run_dir, args.seed, args.frames)?;
    eprintln!("wrote {}", out.display());
    Ok(())
}

/// Renders one episode of the run in `run_dir`; returns the PNG path.
pub fn render_run(run_dir: &Path, seed: u64, frames: usize) -> Result<PathBuf> {
    let _ = (run_dir, seed, frames);
    super::usage("rendering needs a rapier task")
}
