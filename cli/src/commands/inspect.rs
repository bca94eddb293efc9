//! `waymaker inspect RUN_DIR`: what a run did, read from its logs without
//! changing anything in it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use waymaker::counters::DurationHistogram;
use waymaker_experiment::{
    EpisodeRecord, EvalMode, EvalRecord, MetricMeans, MetricsLog, PlannerUsage,
};

use crate::plots::{save_both, RunInspection};
use waymaker_experiment::seed_results::{human_steps, Band};

/// Summarize a run: env steps, policy interactions, success, planner share,
/// planner outcomes by status, the distribution of planner-action durations
/// `H`, updates per env step and throughput, overall and in blocks of env
/// steps, and where the training episodes end (the task's metrics, and the
/// failures that left a metric unchanged); draw the `H` histogram and the
/// planner share over training. Reads the run directory only; figures go to
/// `--out`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The run directory (holds `episodes.jsonl` and `eval.jsonl`, or, when
    /// published, `episodes.csv` and `eval.csv`).
    pub run_dir: PathBuf,
    /// Env steps per block of the over-training table and curves.
    #[arg(long, default_value_t = 50_000)]
    pub block: u64,
    /// Path stem of the figure (`.png` and `.svg` are added); default
    /// `inspect-<run>-<seed>` in the current directory.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the summary as one JSON object instead of tables.
    #[arg(long)]
    pub json: bool,
}

/// Totals over a set of training episodes.
#[derive(Clone, Debug, Default, serde::Serialize)]
struct Totals {
    episodes: u64,
    successes: u64,
    env_steps: u64,
    actions: u64,
    updates: u64,
    planner: PlannerUsage,
    planning_time_s: f64,
    env_time_s: f64,
    act_time_s: f64,
    update_time_s: f64,
    /// Wall-clock time of the run at the end of the last episode added.
    wall_time_s: f64,
    /// Task metrics over the episodes (serialized as their sums).
    task_at_start: MetricMeans,
    task_at_end: MetricMeans,
    /// By task metric: the failed episodes that ended with it within
    /// [`UNCHANGED`] of its value after the reset (for a pusher's
    /// `object_goal_distance`: the object was never moved).
    failed_unchanged: BTreeMap<String, u64>,
}

/// How far a task metric may move over an episode and still count as
/// unchanged: 5 mm, for the distances the tasks report in metres.
const UNCHANGED: f64 = 0.005;

impl Totals {
    fn add(&mut self, e: &EpisodeRecord) {
        self.episodes += 1;
        self.successes += e.success as u64;
        self.env_steps += e.episode_env_steps;
        self.actions += e.episode_actions;
        self.updates += e.updates;
        self.planning_time_s += e.planning_time_s;
        self.env_time_s += e.env_time_s;
        self.act_time_s += e.act_time_s;
        self.update_time_s += e.update_time_s;
        self.wall_time_s = self.wall_time_s.max(e.wall_time_s);
        self.planner.add(&e.planner);
        self.task_at_start
            .add(e.task_at_start.iter().map(|(k, v)| (k, *v)));
        self.task_at_end
            .add(e.task_at_end.iter().map(|(k, v)| (k, *v)));
        for (name, end) in &e.task_at_end {
            let count = self.failed_unchanged.entry(name.clone()).or_default();
            let start = e.task_at_start.get(name).copied().unwrap_or(f64::NAN);
            if !e.success && (end - start).abs() < UNCHANGED {
                *count += 1;
            }
        }
    }

    fn share(n: u64, d: u64) -> f64 {
        if d == 0 {
            0.0
        } else {
            n as f64 / d as f64
        }
    }

    fn planner_share(&self) -> f64 {
        Self::share(self.planner.planner_actions, self.actions)
    }

    fn failure_share(&self) -> f64 {
        Self::share(self.planner.failures(), self.planner.planner_actions)
    }

    fn success_rate(&self) -> f64 {
        Self::share(self.successes, self.episodes)
    }

    fn updates_per_env_step(&self) -> f64 {
        Self::share(self.updates, self.env_steps)
    }
}

/// The records of a run's log `stem`: from its JSONL file, or, in a run
/// published without one (`scripts/publish-run.sh` keeps the CSV files),
/// from its CSV file.
fn read_records<T>(dir: &Path, stem: &str, template: &T) -> Result<Vec<T>>
where
    T: serde::Serialize + for<'de> serde::Deserialize<'de>,
{
    let log = MetricsLog::new(dir, stem);
    if log.jsonl_path().is_file() {
        let path = log.jsonl_path().display().to_string();
        return log.read().with_context(|| format!("reading {path}"));
    }
    if log.csv_path().is_file() {
        let path = log.csv_path().display().to_string();
        return log
            .read_csv(template)
            .with_context(|| format!("reading {path}"));
    }
    if stem == "eval" {
        return Ok(Vec::new());
    }
    super::usage(format!(
        "{}: no {stem}.jsonl or {stem}.csv; expected a run directory written by `waymaker train` \
         (or published by scripts/publish-run.sh)",
        dir.display()
    ))
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    if args.block == 0 {
        return super::usage("--block: expected a number of env steps > 0");
    }
    let dir = &args.run_dir;
    let episodes: Vec<EpisodeRecord> = read_records(dir, "episodes", &EpisodeRecord::default())?;
    let evals: Vec<EvalRecord> = read_records(dir, "eval", &EvalRecord::default())?;
    let mut all = Totals::default();
    let mut blocks: Vec<(u64, Totals)> = Vec::new();
    for e in &episodes {
        all.add(e);
        let block = e.env_steps.saturating_sub(1) / args.block;
        match blocks.last_mut() {
            Some((b, t)) if *b == block => t.add(e),
            _ => {
                let mut t = Totals::default();
                t.add(e);
                blocks.push((block, t));
            }
        }
    }
    let last = episodes.last();
    let wall_s = last.map_or(0.0, |e| e.wall_time_s);
    let steps_per_s = if wall_s > 0.0 {
        all.env_steps as f64 / wall_s
    } else {
        0.0
    };
    let name = super::run_label(dir);
    if args.json {
        let summary = serde_json::json!({
            "run": dir.display().to_string(),
            "totals": all,
            "success_rate": all.success_rate(),
            "planner_share": all.planner_share(),
            "planner_failure_share": all.failure_share(),
            "updates_per_env_step": all.updates_per_env_step(),
            "env_steps_per_s": steps_per_s,
            "wall_time_s": wall_s,
            "last_eval": evals.last(),
        });
        println!("{summary}");
    } else {
        print_tables(
            &name,
            &all,
            &blocks,
            args.block,
            steps_per_s,
            wall_s,
            evals.last(),
        );
    }
    let stem = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("inspect-{name}")));
    let files = save_both(&stem, &figure(&name, &all, &blocks, args.block))?;
    eprintln!("figure: {} and {}", files[0].display(), files[1].display());
    Ok(())
}

/// The env steps of block `b` of `block` env steps, as "100k–150k".
fn block_range(b: u64, block: u64) -> String {
    format!(
        "{}–{}",
        human_steps((b * block) as f64),
        human_steps(((b + 1) * block) as f64)
    )
}

fn pct(x: f64) -> String {
    format!("{:.1} %", 100.0 * x)
}

fn print_tables(
    name: &str,
    all: &Totals,
    blocks: &[(u64, Totals)],
    block: u64,
    steps_per_s: f64,
    wall_s: f64,
    last_eval: Option<&EvalRecord>,
) {
    let p = &all.planner;
    println!("# {name}\n");
    println!("| quantity | value |\n|---|---|");
    println!("| env steps | {} |", all.env_steps);
    println!("| policy interactions | {} |", all.actions);
    println!("| episodes | {} |", all.episodes);
    println!(
        "| training success | {} ({} of {}) |",
        pct(all.success_rate()),
        all.successes,
        all.episodes
    );
    println!(
        "| planner share of actions | {} ({} of {}) |",
        pct(all.planner_share()),
        p.planner_actions,
        all.actions
    );
    let of = |n: u64| format!("{n} ({})", pct(Totals::share(n, p.planner_actions)));
    println!("| straight line | {} |", of(p.straight_line));
    println!("| sampling planner | {} |", of(p.sampling_planner));
    println!("| failed: invalid start | {} |", of(p.failed_invalid_start));
    println!("| failed: invalid goal | {} |", of(p.failed_invalid_goal));
    println!("| failed: timeout | {} |", of(p.failed_timeout));
    println!("| failed: no solution | {} |", of(p.failed_no_solution));
    println!(
        "| target adjusted (projected / backed off) | {} |",
        of(p.target_adjusted)
    );
    println!("| start escaped from contact | {} |", of(p.start_escaped));
    println!(
        "| mean H of planner actions | {:.2} |",
        p.mean_planner_duration
    );
    println!("| gradient updates | {} |", all.updates);
    println!(
        "| updates per env step | {:.3} |",
        all.updates_per_env_step()
    );
    println!("| wall-clock | {:.0} s |", wall_s);
    let recorded = all.env_time_s + all.act_time_s + all.update_time_s > 0.0;
    let seconds = |x: f64| {
        format!(
            "{x:.1} s ({})",
            pct(if wall_s > 0.0 { x / wall_s } else { 0.0 })
        )
    };
    let part = |x: f64| {
        if recorded {
            seconds(x)
        } else {
            "not recorded (the episodes predate the timing fields)".to_string()
        }
    };
    println!("| time in updates | {} |", part(all.update_time_s));
    println!(
        "| time in env steps (physics, planning, timing) | {} |",
        part(all.env_time_s)
    );
    println!(
        "| of which planning and timing | {} |",
        seconds(all.planning_time_s)
    );
    println!("| time choosing actions | {} |", part(all.act_time_s));
    println!("| env steps / s | {steps_per_s:.1} |");
    if let Some(e) = last_eval {
        for mode in EvalMode::BOTH {
            let s = e.mode(mode);
            println!(
                "| last evaluation, {mode:?} ({} env steps) | success {} (95 % CI {}–{}), return {:.1}, planner share {} |",
                e.env_steps,
                pct(s.success_rate),
                pct(s.success_ci_low),
                pct(s.success_ci_high),
                s.mean_return,
                pct(s.planner_ratio)
            );
        }
    }
    println!("\n## H of successful planner actions\n");
    println!(
        "| H | {} |\n|---|{}",
        DurationHistogram::LABELS.join(" | "),
        "---|".repeat(DurationHistogram::LABELS.len())
    );
    let counts = p.durations.counts();
    println!(
        "| actions | {} |",
        counts.map(|c| c.to_string()).join(" | ")
    );
    println!(
        "\n## Over training (blocks of {} env steps)\n",
        human_steps(block as f64)
    );
    println!("| env steps | episodes | success | planner share | failures | straight line | mean H | updates / env step | env steps / s |");
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut wall_before = 0.0;
    for (b, t) in blocks {
        let wall = t.wall_time_s - wall_before;
        wall_before = t.wall_time_s;
        println!(
            "| {} | {} | {} | {} | {} | {} | {:.2} | {:.3} | {:.1} |",
            block_range(*b, block),
            t.episodes,
            pct(t.success_rate()),
            pct(t.planner_share()),
            pct(t.failure_share()),
            pct(Totals::share(
                t.planner.straight_line,
                t.planner.planner_actions
            )),
            t.planner.mean_planner_duration,
            t.updates_per_env_step(),
            if wall > 0.0 {
                t.env_steps as f64 / wall
            } else {
                0.0
            }
        );
    }
    let all_end = all.task_at_end.means();
    let names: Vec<&String> = all_end.keys().collect();
    if names.is_empty() {
        return;
    }
    println!(
        "\n## Where training episodes end (mean task metrics: after the reset → at the end)\n"
    );
    println!(
        "| env steps | {} |\n|---|{}",
        names
            .iter()
            .map(|n| n.as_str())
            .collect::<Vec<_>>()
            .join(" | "),
        "---|".repeat(names.len())
    );
    for (b, t) in blocks {
        let (start, end) = (t.task_at_start.means(), t.task_at_end.means());
        let mean = |m: &std::collections::BTreeMap<String, f64>, n: &str| {
            m.get(n).copied().unwrap_or(f64::NAN)
        };
        let cells: Vec<String> = names
            .iter()
            .map(|n| format!("{:.3} → {:.3}", mean(&start, n), mean(&end, n)))
            .collect();
        println!("| {} | {} |", block_range(*b, block), cells.join(" | "));
    }
    println!(
        "\n## How training episodes end (share of the block's episodes; \"unchanged\": failed with the metric within {UNCHANGED} of its value after the reset)\n"
    );
    println!(
        "| env steps | succeeded | failed | {} |\n|---|---|---|{}",
        names
            .iter()
            .map(|n| format!("failed, {n} unchanged"))
            .collect::<Vec<_>>()
            .join(" | "),
        "---|".repeat(names.len())
    );
    for (b, t) in blocks {
        let cells: Vec<String> = names
            .iter()
            .map(|n| {
                let unchanged = t.failed_unchanged.get(n.as_str()).copied().unwrap_or(0);
                pct(Totals::share(unchanged, t.episodes))
            })
            .collect();
        println!(
            "| {} | {} | {} | {} |",
            block_range(*b, block),
            pct(t.success_rate()),
            pct(Totals::share(t.episodes - t.successes, t.episodes)),
            cells.join(" | ")
        );
    }
}

fn figure<'a>(
    name: &'a str,
    all: &Totals,
    blocks: &[(u64, Totals)],
    block: u64,
) -> RunInspection<'a> {
    let x = |b: u64| ((b as f64) + 0.5) * block as f64;
    let series = |colour: usize, label: &str, f: &dyn Fn(&Totals) -> f64| Band {
        label: label.to_string(),
        colour,
        points: blocks
            .iter()
            .map(|(b, t)| {
                let v = f(t);
                (x(*b), v, v, v)
            })
            .collect(),
    };
    RunInspection {
        title: name,
        histogram: DurationHistogram::LABELS
            .iter()
            .zip(all.planner.durations.counts())
            .map(|(l, c)| (l.to_string(), c))
            .collect(),
        shares: vec![
            series(0, "planner share of actions", &|t| t.planner_share()),
            series(1, "planner failures (of planner actions)", &|t| {
                t.failure_share()
            }),
            series(2, "training success", &|t| t.success_rate()),
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn episode(success: bool, start: f64, end: f64) -> EpisodeRecord {
        let mut e = EpisodeRecord {
            success,
            ..EpisodeRecord::default()
        };
        e.task_at_start.insert("object_goal_distance".into(), start);
        e.task_at_end.insert("object_goal_distance".into(), end);
        e
    }

    #[test]
    fn a_failed_episode_counts_as_unchanged_only_within_the_tolerance() {
        let mut t = Totals::default();
        t.add(&episode(false, 0.120, 0.118)); // failed, moved 2 mm: unchanged
        t.add(&episode(false, 0.120, 0.080)); // failed, moved 4 cm
        t.add(&episode(true, 0.120, 0.120)); // succeeded: not a failure
        t.add(&episode(false, 0.120, 0.120 + 2.0 * UNCHANGED));
        assert_eq!(t.episodes, 4);
        assert_eq!(t.failed_unchanged["object_goal_distance"], 1);
    }
}
