//! `waymaker compare CONFIG... --seeds 4`: the paper's Fig. 3; `waymaker
//! compare --from DIR...`: the same figures and table from runs already on
//! disk (e.g. the committed `docs/results/<task>/`), one row per task.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use anyhow::{Context, Result};

use crate::plots::{save_both, BandGrid, Panel};
use crate::presets::load;
use waymaker_experiment::seed_results::{assign_colours, summary_table, CurveKind, TaskRuns};

/// Seeds per config that `compare` trains when `--seeds` is not given.
const DEFAULT_SEEDS: u64 = 4;

/// Train every config with every seed (separate processes, at most one per
/// core at a time), then plot success rate (stochastic and deterministic
/// evaluation, against env steps and against policy interactions) with mean
/// ± std bands over seeds, one colour per config, draw the planner share
/// over training, and write a table of success at fixed budgets, env steps
/// to 50 % and 80 % success, wall-clock, updates per env step and the final
/// planner share. With `--from`, train nothing and read the runs under each
/// directory instead.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Config files or preset names; with `--from`, the names of the
    /// configs to plot (default: every config found).
    #[arg(required_unless_present = "from")]
    pub configs: Vec<String>,
    /// Seeds per config (0, 1, ..., N-1): trained (default 4), or with
    /// `--from` the seed directories plotted (default: every one found).
    #[arg(long)]
    pub seeds: Option<u64>,
    /// Output directory (runs go to `<out>/<name>/<seed>`; the figures and
    /// the table to `<out>/<stem>.*`).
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
    /// Plot the runs `<DIR>/<config>/<seed>/` (their `eval.csv` and
    /// `episodes.csv`) instead of training; repeat for one row per task.
    #[arg(long, value_name = "DIR")]
    pub from: Vec<PathBuf>,
    /// File stem of the outputs: `<stem>.{png,svg,md}` and
    /// `<stem>-planner-share.{png,svg}`.
    #[arg(long, default_value = "compare")]
    pub stem: String,
    /// Env steps per block of the planner-share curve and of the final
    /// planner share in the table.
    #[arg(long, default_value_t = 10_000)]
    pub block: u64,
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    if args.seeds == Some(0) {
        return super::usage("--seeds must be at least 1");
    }
    if args.block == 0 {
        return super::usage("--block must be at least 1 env step");
    }
    let mut tasks = if args.from.is_empty() {
        let seeds = args.seeds.unwrap_or(DEFAULT_SEEDS);
        let mut names = Vec::new();
        for spec in &args.configs {
            names.push(load(spec)?.name);
        }
        if !args.plot_only {
            let jobs = args
                .jobs
                .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
                .max(1);
            let mut queue = Vec::new();
            for (spec, name) in args.configs.iter().zip(&names) {
                for seed in 0..seeds {
                    queue.push((
                        spec.clone(),
                        seed,
                        args.out.join(name).join(seed.to_string()),
                    ));
                }
            }
            run_all(queue, jobs, args.total_env_steps)?;
        }
        vec![TaskRuns::read_named(&args.out, &names, seeds)?]
    } else {
        let mut tasks = args
            .from
            .iter()
            .map(|d| TaskRuns::read_dir(d, args.seeds))
            .collect::<waymaker::Result<Vec<_>>>()?;
        if !args.configs.is_empty() {
            for t in &mut tasks {
                t.configs.retain(|c| args.configs.contains(&c.name));
            }
            tasks.retain(|t| !t.configs.is_empty());
            if tasks.is_empty() {
                return super::usage(format!(
                    "none of the configs {:?} has runs under the --from directories",
                    args.configs
                ));
            }
        }
        tasks
    };
    assign_colours(&mut tasks);
    report(&tasks, &args.out, &args.stem, args.block as f64)
}

/// Draws `<out>/<stem>.{png,svg}` (success), `<out>/<stem>-planner-share`
/// (when a config used the planner) and writes and prints the table.
fn report(tasks: &[TaskRuns], out: &Path, stem: &str, block: f64) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let success = BandGrid {
        rows: tasks
            .iter()
            .map(|t| {
                CurveKind::ALL
                    .iter()
                    .map(|&kind| Panel {
                        title: format!(
                            "{}: {}, mean ± std {}",
                            t.title,
                            kind.title(),
                            t.over_seeds()
                        ),
                        x_desc: kind.x_desc(),
                        y_desc: "success rate",
                        y_range: Some((0.0, 1.02)),
                        bands: t.configs.iter().map(|c| c.success_band(kind)).collect(),
                    })
                    .collect()
            })
            .collect(),
    };
    let mut written = save_both(&out.join(stem), &success)?.to_vec();
    let shares: Vec<Panel> = tasks
        .iter()
        .filter_map(|t| {
            let bands: Vec<_> = t
                .configs
                .iter()
                .filter_map(|c| c.planner_share_band(block))
                .collect();
            (!bands.is_empty()).then(|| Panel {
                title: format!("{}: share of actions sent to the planner", t.title),
                x_desc: "environment steps",
                y_desc: "planner share (training)",
                y_range: Some((0.0, 1.02)),
                bands,
            })
        })
        .collect();
    if !shares.is_empty() {
        let grid = BandGrid { rows: vec![shares] };
        written.extend(save_both(
            &out.join(format!("{stem}-planner-share")),
            &grid,
        )?);
    }
    let table = summary_table(tasks, block);
    let md = out.join(format!("{stem}.md"));
    std::fs::write(&md, &table).with_context(|| format!("writing {}", md.display()))?;
    print!("{table}");
    let list: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
    eprintln!("table: {}; plots: {}", md.display(), list.join(", "));
    Ok(())
}

fn run_all(queue: Vec<(String, u64, PathBuf)>, jobs: usize, total: Option<u64>) -> Result<()> {
    let exe = std::env::current_exe().context("locating the waymaker binary")?;
    // Runs that share the machine share its cores: each gets its part as
    // OMP_NUM_THREADS (what an agent's automatic thread count reads), unless
    // the user set it.
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads_per_run = (jobs > 1 && std::env::var_os("OMP_NUM_THREADS").is_none())
        .then(|| (cores / jobs).max(1).to_string());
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
            if let Some(threads) = &threads_per_run {
                cmd.env("OMP_NUM_THREADS", threads);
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
