//! `waymaker compare CONFIG... --seeds 4`: the paper's Fig. 3.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use anyhow::{Context, Result};
use waymaker::experiment::{EvalRecord, MetricsLog};

use crate::plots::{human_steps, save_both, Band, SuccessCurves};
use crate::presets::load;

/// Train every config with every seed (separate processes, at most one per
/// core at a time), then plot success rate against env steps with mean ±
/// std bands, one colour per config, and print a table of success at fixed
/// budgets.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Config files or preset names.
    #[arg(required = true)]
    pub configs: Vec<String>,
    /// Seeds per config (0, 1, ..., N-1).
    #[arg(long, default_value_t = 4)]
    pub seeds: u64,
    /// Output directory (runs go to `<out>/<name>/<seed>`).
    #[arg(long, default_value = "runs/compare")]
    pub out: PathBuf,
    /// Processes at once (default: the number of cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Override each config's total env steps.
    #[arg(long)]
    pub total_env_steps: Option<u64>,
    /// Only plot runs that already exist (train nothing).
    #[arg(long)]
    pub plot_only: bool,
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    if args.seeds == 0 {
        return super::usage("--seeds must be at least 1");
    }
    let mut names = Vec::new();
    let mut totals = Vec::new();
    for spec in &args.configs {
        let c = load(spec)?;
        totals.push(args.total_env_steps.unwrap_or(c.schedule.total_env_steps));
        names.push(c.name);
    }
    if !args.plot_only {
        let jobs = args
            .jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
            .max(1);
        let mut queue = Vec::new();
        for (spec, name) in args.configs.iter().zip(&names) {
            for seed in 0..args.seeds {
                queue.push((
                    spec.clone(),
                    seed,
                    args.out.join(name).join(seed.to_string()),
                ));
            }
        }
        run_all(queue, jobs, args.total_env_steps)?;
    }
    let mut bands = Vec::new();
    let mut table = String::from("| config | ");
    let budgets: Vec<f64> = [0.25, 0.5, 0.75, 1.0]
        .iter()
        .map(|f| f * totals.iter().copied().max().unwrap_or(1) as f64)
        .collect();
    table += &budgets
        .iter()
        .map(|b| format!("success @ {}", human_steps(*b)))
        .collect::<Vec<_>>()
        .join(" | ");
    table += " |\n|---|";
    table += &"---|".repeat(budgets.len());
    table += "\n";
    for name in &names {
        let curves: Vec<Vec<(f64, f64)>> = (0..args.seeds)
            .map(|s| read_curve(&args.out.join(name).join(s.to_string())))
            .collect::<Result<_>>()?;
        let band = mean_std_band(name, &curves);
        table += &format!("| {name} |");
        for b in &budgets {
            let at: Vec<f64> = curves.iter().filter_map(|c| value_at(c, *b)).collect();
            table += &match summarize(&at) {
                Some((m, sd)) => format!(" {m:.2} ± {sd:.2} (n={}) |", at.len()),
                None => " – |".to_string(),
            };
        }
        table += "\n";
        bands.push(band);
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let plots = save_both(
        &args.out.join("compare"),
        &SuccessCurves {
            title: &format!("success rate, mean ± std over {} seeds", args.seeds),
            bands: &bands,
        },
    )?;
    let md = args.out.join("compare.md");
    std::fs::write(&md, &table).with_context(|| format!("writing {}", md.display()))?;
    print!("{table}");
    eprintln!("plot: {} and {}", plots[0].display(), plots[1].display());
    Ok(())
}

fn run_all(queue: Vec<(String, u64, PathBuf)>, jobs: usize, total: Option<u64>) -> Result<()> {
    let exe = std::env::current_exe().context("locating the waymaker binary")?;
    let mut running: Vec<(Child, PathBuf)> = Vec::new();
    let mut failures = Vec::new();
    let mut pending = queue.into_iter();
    loop {
        while running.len() < jobs {
            let Some((spec, seed, dir)) = pending.next() else {
                break;
            };
            let mut cmd = Command::new(&exe);
            if dir.join("checkpoint").exists() {
                cmd.args(["train", "--quiet", "--resume"]).arg(&dir);
            } else {
                cmd.args([
                    "train",
                    "--quiet",
                    &spec,
                    "--seed",
                    &seed.to_string(),
                    "--out",
                ])
                .arg(&dir);
            }
            if let Some(n) = total {
                cmd.args(["--total-env-steps", &n.to_string()]);
            }
            std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
            let log = std::fs::File::create(dir.join("train.log"))?;
            eprintln!("started {}", dir.display());
            let child = cmd
                .stdout(Stdio::null())
                .stderr(Stdio::from(log))
                .spawn()
                .context("starting a training process")?;
            running.push((child, dir));
        }
        if running.is_empty() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(200));
        let mut i = 0;
        while i < running.len() {
            if let Some(status) = running[i].0.try_wait()? {
                let (_, dir) = running.swap_remove(i);
                eprintln!("finished {} ({status})", dir.display());
                if !status.success() {
                    failures.push(dir);
                }
            } else {
                i += 1;
            }
        }
    }
    if !failures.is_empty() {
        let list: Vec<String> = failures
            .iter()
            .map(|d| format!("{}/train.log", d.display()))
            .collect();
        anyhow::bail!(
            "{} training runs failed; see {}",
            failures.len(),
            list.join(", ")
        );
    }
    Ok(())
}

fn read_curve(run_dir: &Path) -> Result<Vec<(f64, f64)>> {
    let evals: Vec<EvalRecord> = MetricsLog::new(run_dir, "eval").read()?;
    Ok(evals
        .iter()
        .map(|e| (e.env_steps as f64, e.stochastic.success_rate))
        .collect())
}

/// Linear interpolation of a curve at `x`; `None` beyond its last point.
fn value_at(curve: &[(f64, f64)], x: f64) -> Option<f64> {
    let last = curve.last()?;
    if x > last.0 + 1e-9 {
        return None;
    }
    let i = curve.iter().position(|p| p.0 >= x)?;
    if i == 0 {
        return Some(curve[0].1);
    }
    let (a, b) = (curve[i - 1], curve[i]);
    let t = if b.0 > a.0 {
        (x - a.0) / (b.0 - a.0)
    } else {
        1.0
    };
    Some(a.1 + t * (b.1 - a.1))
}

fn summarize(v: &[f64]) -> Option<(f64, f64)> {
    if v.is_empty() {
        return None;
    }
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / n;
    Some((m, var.sqrt()))
}

/// Mean ± std across seeds on the union of the seeds' evaluation steps,
/// up to the shortest run.
fn mean_std_band(name: &str, curves: &[Vec<(f64, f64)>]) -> Band {
    let end = curves
        .iter()
        .filter_map(|c| c.last().map(|p| p.0))
        .fold(f64::INFINITY, f64::min);
    let mut xs: Vec<f64> = curves
        .iter()
        .flat_map(|c| c.iter().map(|p| p.0))
        .filter(|x| *x <= end)
        .collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup_by(|a, b| (*a - *b).abs() < 1.0);
    let points = xs
        .into_iter()
        .filter_map(|x| {
            let vals: Vec<f64> = curves.iter().filter_map(|c| value_at(c, x)).collect();
            summarize(&vals).map(|(m, sd)| (x, m, (m - sd).max(0.0), (m + sd).min(1.0)))
        })
        .collect();
    Band {
        label: name.to_string(),
        points,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_and_bands() {
        let a = vec![(0.0, 0.0), (10.0, 1.0)];
        let b = vec![(0.0, 0.0), (5.0, 0.0), (10.0, 0.0)];
        assert_eq!(value_at(&a, 5.0), Some(0.5));
        assert_eq!(value_at(&a, 11.0), None);
        let band = mean_std_band("x", &[a, b]);
        let mid = band.points.iter().find(|p| p.0 == 5.0).unwrap();
        assert!((mid.1 - 0.25).abs() < 1e-12 && (mid.3 - 0.5).abs() < 1e-12);
    }
}
