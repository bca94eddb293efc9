//! `waymaker explore RUN_DIR... --steps 100000`: the paper's Fig. 5.

use std::path::PathBuf;

use anyhow::{Context, Result};

use crate::plots::{save_both, Exploration};
use waymaker_experiment::{CellCounts, EndEffectorTrace, CELLS_FILE, TRACE_FILE};

/// Plot where the end effector of each run went in its first N env steps,
/// runs side by side, and print how much of the plane each covered: one
/// JSON line per run with the number of `--cell`-sized squares its end
/// effector entered. A run directory holds the trace (`end_effector.csv`,
/// written by `waymaker train`) or its cell counts
/// (`end_effector_cells.csv`, written by `--cells-to` and committed under
/// `docs/results/` in place of the trace).
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Run directories.
    #[arg(required = true)]
    pub run_dirs: Vec<PathBuf>,
    /// Env-step budget to plot.
    #[arg(long, default_value_t = 100_000)]
    pub steps: u64,
    /// Output stem (PNG and SVG are written).
    #[arg(long, default_value = "exploration")]
    pub out: PathBuf,
    /// Side of the grid squares that measure coverage, in metres (a whole
    /// multiple of the 0.01 m cells that are stored and drawn).
    #[arg(long, default_value_t = 0.02)]
    pub cell: f64,
    /// Also write the run's cell counts to this file (one run directory
    /// only), the compact form of its trace that `explore` reads back.
    #[arg(long, value_name = "FILE")]
    pub cells_to: Option<PathBuf>,
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    if !(args.cell.is_finite() && args.cell > 0.0) {
        return super::usage("--cell must be a positive length in metres");
    }
    if args.cells_to.is_some() && args.run_dirs.len() != 1 {
        return super::usage("--cells-to takes exactly one run directory");
    }
    let mut panels = Vec::new();
    let mut configs: Vec<String> = Vec::new();
    for dir in &args.run_dirs {
        let counts = run_cells(dir, args.steps)?;
        let coverage = counts.coarsen(args.cell)?;
        let label = dir
            .parent()
            .and_then(|p| p.file_name())
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| dir.display().to_string());
        // One colour per config, whatever the seed.
        let colour = match configs.iter().position(|c| *c == label) {
            Some(i) => i,
            None => {
                configs.push(label.clone());
                configs.len() - 1
            }
        };
        let line = serde_json::json!({
            "run": super::run_label(dir),
            "env_steps": args.steps,
            "points": counts.total(),
            "cell_m": args.cell,
            "cells_visited": coverage.visits.len(),
        });
        println!("{line}");
        if let Some(path) = &args.cells_to {
            counts.write(path)?;
            eprintln!("wrote {}", path.display());
        }
        panels.push((super::run_label(dir), colour, counts));
    }
    let files = save_both(
        &args.out,
        &Exploration {
            panels: &panels,
            steps: args.steps,
        },
    )?;
    eprintln!("wrote {} and {}", files[0].display(), files[1].display());
    Ok(())
}

/// The cell counts of a run's first `steps` env steps, from its trace or,
/// without one, from its stored counts (which must cover exactly `steps`).
fn run_cells(dir: &std::path::Path, steps: u64) -> Result<CellCounts> {
    let trace = dir.join(TRACE_FILE);
    if trace.exists() {
        return Ok(CellCounts::from_trace(
            &EndEffectorTrace::read(&trace)?,
            steps,
        )?);
    }
    let cells = dir.join(CELLS_FILE);
    if !cells.exists() {
        anyhow::bail!(
            "{}: neither {TRACE_FILE} nor {CELLS_FILE} (a run directory written by `waymaker train` is expected)",
            dir.display()
        );
    }
    let counts =
        CellCounts::read(&cells).with_context(|| format!("reading {}", cells.display()))?;
    if counts.env_steps != steps {
        anyhow::bail!(
            "{}: counts the first {} env steps, not the {steps} asked for (--steps)",
            cells.display(),
            counts.env_steps
        );
    }
    Ok(counts)
}
