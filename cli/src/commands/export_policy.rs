//! `waymaker export-policy RUN_DIR DEST_DIR`.

use std::path::PathBuf;

use anyhow::Result;
use waymaker_experiment::export_policy;

/// Write a run's trained policy (from its last checkpoint) into
/// `DEST_DIR/policy/`, with the run's `config.toml` beside it: a directory
/// that `eval` and `render` accept in place of the run. It holds only what
/// acting needs (for SAC the actor and the temperature, a few hundred
/// kilobytes), so it can be committed with the run's results
/// (`scripts/publish-run.sh` does) and the run's filmstrips redrawn without
/// its checkpoint. The run directory is only read.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The run directory (holds `config.toml` and `checkpoint/`).
    pub run_dir: PathBuf,
    /// Where to write `policy/` and `config.toml` (e.g.
    /// `docs/results/<task>/<config>/<seed>`).
    pub dest_dir: PathBuf,
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    let out = export_policy(&args.run_dir, &args.dest_dir)?;
    eprintln!("wrote {}", out.display());
    Ok(())
}
