//! `waymaker explore RUN_DIR... --steps 100000`: the paper's Fig. 5.

use std::path::PathBuf;

use anyhow::{Context, Result};

use crate::plots::{save_both, Exploration};

/// Plot the end-effector positions each run visited in its first N env
/// steps, runs side by side (`end_effector.csv` of each run directory), and
/// print how much of the plane each covered: one JSON line per run with
/// the number of `--cell`-sized squares its end effector entered.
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
    /// Side of the grid squares that measure coverage, in metres.
    #[arg(long, default_value_t = 0.02)]
    pub cell: f64,
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    if !(args.cell.is_finite() && args.cell > 0.0) {
        return super::usage("--cell must be a positive length in metres");
    }
    let mut panels = Vec::new();
    for dir in &args.run_dirs {
        let path = dir.join("end_effector.csv");
        let text = std::fs::read_to_string(&path)
            .map_err(|e| waymaker::Error::io(&path, e))
            .context("a run directory written by `waymaker train` is expected")?;
        let mut pts = Vec::new();
        for (i, line) in text.lines().enumerate().skip(1) {
            let f: Vec<&str> = line.split(',').collect();
            let parse = |s: &str| s.trim().parse::<f64>();
            match (
                f.first().map(|s| parse(s)),
                f.get(1).map(|s| parse(s)),
                f.get(2).map(|s| parse(s)),
            ) {
                (Some(Ok(step)), Some(Ok(x)), Some(Ok(y))) => {
                    if step <= args.steps as f64 {
                        pts.push((x, y));
                    }
                }
                _ => {
                    return Err(waymaker::Error::model(
                        path.display().to_string(),
                        format!("line {}", i + 1),
                        "expected `env_step,x,y`",
                    )
                    .into())
                }
            }
        }
        let label = dir
            .parent()
            .and_then(|p| p.file_name())
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| dir.display().to_string());
        panels.push((label, pts));
    }
    for (label, pts) in &panels {
        let cells: std::collections::HashSet<(i64, i64)> = pts
            .iter()
            .map(|&(x, y)| {
                (
                    (x / args.cell).floor() as i64,
                    (y / args.cell).floor() as i64,
                )
            })
            .collect();
        let line = serde_json::json!({
            "run": label,
            "env_steps": args.steps,
            "points": pts.len(),
            "cell_m": args.cell,
            "cells_visited": cells.len(),
        });
        println!("{line}");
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
