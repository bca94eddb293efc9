//! The runs of one task, by config and seed, read back from their CSV files
//! (`<dir>/<config>/<seed>/{eval,episodes}.csv`, the layout of `compare`'s
//! output and of `docs/results/<task>/`), and what the paper reports over
//! seeds: mean ± std success curves, the planner share over training and a
//! summary table.

use std::path::{Path, PathBuf};

use waymaker::{Error, Result};

use crate::CsvTable;

/// One curve with an optional band: `(x, mean, low, high)` points.
#[derive(Clone, Debug, PartialEq)]
pub struct Band {
    /// Legend label.
    pub label: String,
    /// Points `(x, y, y_low, y_high)`.
    pub points: Vec<(f64, f64, f64, f64)>,
    /// Index of its colour in a figure's palette (the same index for the
    /// same variant in every panel, see [`assign_colours`]).
    pub colour: usize,
}

/// `1234567` as `1.23M`.
pub fn human_steps(x: f64) -> String {
    steps_in_unit_of(x, x)
}

/// `x` env steps in the unit (M, k or none) that [`human_steps`] picks for
/// `scale`.
fn steps_in_unit_of(x: f64, scale: f64) -> String {
    if scale >= 1e6 {
        format!("{:.2}M", x / 1e6)
    } else if scale >= 1e3 {
        format!("{:.0}k", x / 1e3)
    } else {
        format!("{x:.0}")
    }
}

/// `m ± sd` env steps over `n` values, both in the unit [`human_steps`]
/// picks for `m` (a spread of 32 steps around 260k reads "260k ± 0k", not
/// "260k ± 32"); the mean alone for a single value, which has no spread.
///
/// ```
/// use waymaker_experiment::seed_results::human_steps_pm;
/// assert_eq!(human_steps_pm(260_000.0, 32.0, 2), "260k ± 0k");
/// assert_eq!(human_steps_pm(193_000.0, 64_000.0, 4), "193k ± 64k");
/// assert_eq!(human_steps_pm(1_250_000.0, 50_000.0, 3), "1.25M ± 0.05M");
/// assert_eq!(human_steps_pm(260_000.0, 0.0, 1), "260k");
/// ```
pub fn human_steps_pm(m: f64, sd: f64, n: usize) -> String {
    if n <= 1 {
        return human_steps(m);
    }
    format!("{} ± {}", human_steps(m), steps_in_unit_of(sd, m))
}

/// The evaluation curve of one run: one entry per evaluation.
#[derive(Clone, Debug, Default)]
pub struct EvalCurve {
    /// Env steps at each evaluation.
    pub env_steps: Vec<f64>,
    /// Policy interactions (semi-MDP transitions) at each evaluation.
    pub policy_interactions: Vec<f64>,
    /// Success rate with the sampled policy.
    pub stochastic: Vec<f64>,
    /// Success rate with the policy's mode.
    pub deterministic: Vec<f64>,
}

/// The training episodes of one run (`episodes.csv`), the columns the
/// summary needs.
#[derive(Clone, Debug, Default)]
pub struct TrainingLog {
    /// Env steps at the end of each episode.
    pub env_steps: Vec<f64>,
    /// Actions of each episode, and how many of them went to the planner.
    pub actions: Vec<f64>,
    /// Planner actions of each episode.
    pub planner_actions: Vec<f64>,
    /// Gradient updates during each episode.
    pub updates: Vec<f64>,
    /// Wall-clock seconds of the run at the end of each episode.
    pub wall_time_s: Vec<f64>,
}

/// One seed of one config.
#[derive(Clone, Debug)]
pub struct SeedRun {
    /// Its evaluations.
    pub eval: EvalCurve,
    /// Its training episodes, when `episodes.csv` is there.
    pub training: Option<TrainingLog>,
}

/// Every seed of one config.
#[derive(Clone, Debug)]
pub struct ConfigRuns {
    /// The config's name (its directory).
    pub name: String,
    /// Its colour in every figure (see [`assign_colours`]).
    pub colour: usize,
    /// Its seeds, in the order of their directory names.
    pub runs: Vec<SeedRun>,
}

/// Every config of one task (one directory).
#[derive(Clone, Debug)]
pub struct TaskRuns {
    /// The task's title (the directory's name).
    pub title: String,
    /// Its configs.
    pub configs: Vec<ConfigRuns>,
}

impl SeedRun {
    /// Reads `dir/eval.csv` (required) and `dir/episodes.csv` (optional).
    pub fn read(dir: &Path) -> Result<Self> {
        let t = CsvTable::read(&dir.join("eval.csv")).map_err(|e| {
            Error::InvalidInput(format!(
                "{e} (a run directory written by `waymaker train` is expected)"
            ))
        })?;
        let eval = EvalCurve {
            env_steps: t.numbers("env_steps")?,
            policy_interactions: t.numbers("policy_interactions")?,
            stochastic: t.numbers("stochastic_success_rate")?,
            deterministic: t.numbers("deterministic_success_rate")?,
        };
        let episodes = dir.join("episodes.csv");
        let training = if episodes.exists() {
            let t = CsvTable::read(&episodes)?;
            Some(TrainingLog {
                env_steps: t.numbers("env_steps")?,
                actions: t.numbers("episode_actions")?,
                planner_actions: t.numbers("planner_actions")?,
                updates: t.numbers("updates")?,
                wall_time_s: t.numbers("wall_time_s")?,
            })
        } else {
            None
        };
        Ok(Self { eval, training })
    }
}

impl TaskRuns {
    /// Every `<config>/<seed>/` under `dir` that holds an `eval.csv`,
    /// configs and seeds in name order; with `seeds = Some(n)` only the
    /// seed directories named `0` to `n - 1`. An error when there is none.
    pub fn read_dir(dir: &Path, seeds: Option<u64>) -> Result<Self> {
        let mut configs = Vec::new();
        for config_dir in sorted_subdirs(dir)? {
            let mut runs = Vec::new();
            for seed_dir in sorted_subdirs(&config_dir)? {
                let wanted = seeds.is_none_or(|n| {
                    file_name(&seed_dir)
                        .parse::<u64>()
                        .is_ok_and(|seed| seed < n)
                });
                if wanted && seed_dir.join("eval.csv").exists() {
                    runs.push(SeedRun::read(&seed_dir)?);
                }
            }
            if !runs.is_empty() {
                configs.push(ConfigRuns {
                    name: file_name(&config_dir),
                    colour: 0,
                    runs,
                });
            }
        }
        if configs.is_empty() {
            return Err(Error::InvalidInput(format!(
                "{}: no runs found (expected <config>/<seed>/eval.csv below it)",
                dir.display()
            )));
        }
        Ok(Self {
            title: file_name(dir),
            configs,
        })
    }

    /// The runs `dir/<name>/<seed>` for the given names and seeds `0..seeds`.
    pub fn read_named(dir: &Path, names: &[String], seeds: u64) -> Result<Self> {
        let configs = names
            .iter()
            .map(|name| {
                let runs = (0..seeds)
                    .map(|s| SeedRun::read(&dir.join(name).join(s.to_string())))
                    .collect::<Result<_>>()?;
                Ok(ConfigRuns {
                    name: name.clone(),
                    colour: 0,
                    runs,
                })
            })
            .collect::<Result<_>>()?;
        Ok(Self {
            title: file_name(dir),
            configs,
        })
    }

    /// The name of config `c` without the task's title in front
    /// (`pusher-4obs-mp-sac` in `pusher-4obs` is `mp-sac`).
    fn variant<'a>(&self, c: &'a ConfigRuns) -> &'a str {
        c.name
            .strip_prefix(&self.title)
            .and_then(|v| v.strip_prefix('-'))
            .unwrap_or(&c.name)
    }

    /// "over 4 seeds" when every config has as many, else "over seeds"
    /// (each legend entry says how many).
    pub fn over_seeds(&self) -> String {
        let mut counts = self.configs.iter().map(|c| c.runs.len());
        match counts.next() {
            Some(n) if counts.all(|m| m == n) => format!("over {}", seeds(n)),
            _ => "over seeds".into(),
        }
    }
}

/// Gives every config the colour of its variant (its name without the
/// task's title), so that e.g. plain SAC has one colour in every task's
/// panels.
pub fn assign_colours(tasks: &mut [TaskRuns]) {
    let mut variants: Vec<String> = Vec::new();
    for t in tasks.iter_mut() {
        for i in 0..t.configs.len() {
            let v = t.variant(&t.configs[i]).to_string();
            let colour = match variants.iter().position(|x| *x == v) {
                Some(k) => k,
                None => {
                    variants.push(v);
                    variants.len() - 1
                }
            };
            t.configs[i].colour = colour;
        }
    }
}

/// Which success curve, against which x axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CurveKind {
    /// Stochastic evaluation against env steps.
    StochasticByEnvSteps,
    /// Deterministic evaluation against env steps.
    DeterministicByEnvSteps,
    /// Stochastic evaluation against policy interactions.
    StochasticByInteractions,
    /// Deterministic evaluation against policy interactions.
    DeterministicByInteractions,
}

impl CurveKind {
    /// The four, in the order of the figure's columns.
    pub const ALL: [CurveKind; 4] = [
        CurveKind::StochasticByEnvSteps,
        CurveKind::DeterministicByEnvSteps,
        CurveKind::StochasticByInteractions,
        CurveKind::DeterministicByInteractions,
    ];

    /// Column title.
    pub fn title(self) -> &'static str {
        match self {
            CurveKind::StochasticByEnvSteps | CurveKind::StochasticByInteractions => {
                "stochastic evaluation"
            }
            _ => "deterministic evaluation",
        }
    }

    /// Label of the x axis.
    pub fn x_desc(self) -> &'static str {
        match self {
            CurveKind::StochasticByEnvSteps | CurveKind::DeterministicByEnvSteps => {
                "environment steps"
            }
            _ => "policy interactions",
        }
    }

    /// The curve of one run.
    pub fn curve(self, e: &EvalCurve) -> Vec<(f64, f64)> {
        let (x, y) = match self {
            CurveKind::StochasticByEnvSteps => (&e.env_steps, &e.stochastic),
            CurveKind::DeterministicByEnvSteps => (&e.env_steps, &e.deterministic),
            CurveKind::StochasticByInteractions => (&e.policy_interactions, &e.stochastic),
            CurveKind::DeterministicByInteractions => (&e.policy_interactions, &e.deterministic),
        };
        x.iter().copied().zip(y.iter().copied()).collect()
    }
}

impl ConfigRuns {
    /// Mean ± std over seeds of one success curve.
    pub fn success_band(&self, kind: CurveKind) -> Band {
        let curves: Vec<_> = self.runs.iter().map(|r| kind.curve(&r.eval)).collect();
        mean_std_band(&self.label(), self.colour, &curves, (0.0, 1.0))
    }

    /// Mean ± std over seeds of the share of training actions that went to
    /// the planner, per block of `block` env steps; `None` for a config that
    /// never used the planner or has no training log.
    pub fn planner_share_band(&self, block: f64) -> Option<Band> {
        let curves: Vec<Vec<(f64, f64)>> = self
            .runs
            .iter()
            .filter_map(|r| r.training.as_ref())
            .map(|t| planner_share_by_block(t, block))
            .collect();
        if curves.is_empty() || curves.iter().flatten().all(|p| p.1 == 0.0) {
            return None;
        }
        Some(mean_std_band(
            &self.label(),
            self.colour,
            &curves,
            (0.0, 1.0),
        ))
    }

    /// The legend entry: the config's name and its number of seeds.
    fn label(&self) -> String {
        format!("{} ({})", self.name, seeds(self.runs.len()))
    }
}

/// "1 seed", "4 seeds".
pub fn seeds(n: usize) -> String {
    if n == 1 {
        "1 seed".into()
    } else {
        format!("{n} seeds")
    }
}

/// Planner actions over all actions of the training episodes that ended in
/// each block of `block` env steps, at the block's end (the last block at
/// the run's last env step).
fn planner_share_by_block(t: &TrainingLog, block: f64) -> Vec<(f64, f64)> {
    let end = t.env_steps.last().copied().unwrap_or(0.0);
    let mut sums: Vec<(f64, f64)> = Vec::new();
    for i in 0..t.env_steps.len() {
        let b = ((t.env_steps[i] - 1.0).max(0.0) / block).floor() as usize;
        if sums.len() <= b {
            sums.resize(b + 1, (0.0, 0.0));
        }
        sums[b].0 += t.planner_actions[i];
        sums[b].1 += t.actions[i];
    }
    sums.iter()
        .enumerate()
        .filter(|(_, s)| s.1 > 0.0)
        .map(|(b, s)| (((b + 1) as f64 * block).min(end), s.0 / s.1))
        .collect()
}

/// Planner actions over all actions of the training episodes that ended in
/// the run's last `window` env steps; `None` without episodes.
fn final_planner_share(t: &TrainingLog, window: f64) -> Option<f64> {
    let end = *t.env_steps.last()?;
    let (mut planner, mut actions) = (0.0, 0.0);
    for i in 0..t.env_steps.len() {
        if t.env_steps[i] > end - window {
            planner += t.planner_actions[i];
            actions += t.actions[i];
        }
    }
    (actions > 0.0).then(|| planner / actions)
}

/// Linear interpolation of a curve at `x`; `None` beyond its last point.
pub fn value_at(curve: &[(f64, f64)], x: f64) -> Option<f64> {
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

/// Mean and (population) standard deviation; `None` for no values.
pub fn mean_std(v: &[f64]) -> Option<(f64, f64)> {
    if v.is_empty() {
        return None;
    }
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / n;
    Some((m, var.sqrt()))
}

/// Mean ± std across curves on the union of their x values, up to the
/// shortest curve, the band clipped to `clip`, drawn in palette colour
/// `colour`.
pub fn mean_std_band(
    label: &str,
    colour: usize,
    curves: &[Vec<(f64, f64)>],
    clip: (f64, f64),
) -> Band {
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
            mean_std(&vals).map(|(m, sd)| (x, m, (m - sd).max(clip.0), (m + sd).min(clip.1)))
        })
        .collect();
    Band {
        label: label.to_string(),
        points,
        colour,
    }
}

/// The budgets of the summary table that a run of `longest` env steps
/// reaches: 100k, 200k, 300k, 500k (where MoPA-RL reports its 2-D pusher)
/// and 1M where reached, else the run's end.
fn budgets(longest: f64) -> Vec<f64> {
    let mut b: Vec<f64> = [1e5, 2e5, 3e5, 5e5, 1e6]
        .into_iter()
        .filter(|&x| x <= longest + 1e-9)
        .collect();
    if b.is_empty() && longest > 0.0 {
        b.push(longest);
    }
    b
}

/// `m ± sd` with `digits` decimals, or `–`.
fn pm(v: &[f64], digits: usize) -> String {
    match mean_std(v) {
        Some((m, sd)) => format!("{m:.digits$} ± {sd:.digits$}"),
        None => "–".into(),
    }
}

/// The summary table of several tasks (Markdown): per config, success at
/// fixed budgets (stochastic, deterministic in parentheses), env steps to
/// 50 % and 80 % success, wall-clock per run, updates per env step and the
/// planner share over the last `block` env steps of training; mean ± std
/// over seeds.
pub fn summary_table(tasks: &[TaskRuns], block: f64) -> String {
    let longest = tasks
        .iter()
        .flat_map(|t| &t.configs)
        .flat_map(|c| &c.runs)
        .filter_map(|r| r.eval.env_steps.last().copied())
        .fold(0.0, f64::max);
    let budgets = budgets(longest);
    let mut out = String::from("| task | config | seeds |");
    for b in &budgets {
        out += &format!(" success @ {} |", human_steps(*b));
    }
    out += " env steps to 50 % | env steps to 80 % | wall-clock per run (min) | updates per env step | planner share at end |\n|---|---|---|";
    out += &"---|".repeat(budgets.len() + 5);
    out += "\n";
    for task in tasks {
        for c in &task.configs {
            out += &format!("| {} | {} | {} |", task.title, c.name, c.runs.len());
            for &b in &budgets {
                let at = |kind: CurveKind| -> Vec<f64> {
                    c.runs
                        .iter()
                        .filter_map(|r| value_at(&kind.curve(&r.eval), b))
                        .collect()
                };
                let s = at(CurveKind::StochasticByEnvSteps);
                let d = at(CurveKind::DeterministicByEnvSteps);
                // Only some seeds went on this far: say over how many.
                let seeds = if s.len() < c.runs.len() {
                    format!(" ({}/{} seeds)", s.len(), c.runs.len())
                } else {
                    String::new()
                };
                out += &if s.is_empty() {
                    " – |".to_string()
                } else {
                    format!(" {} ({}){seeds} |", pm(&s, 2), pm(&d, 2))
                };
            }
            for level in [0.5, 0.8] {
                let reached: Vec<f64> = c
                    .runs
                    .iter()
                    .filter_map(|r| {
                        let curve = CurveKind::StochasticByEnvSteps.curve(&r.eval);
                        curve.iter().find(|p| p.1 >= level).map(|p| p.0)
                    })
                    .collect();
                out += &match mean_std(&reached) {
                    Some((m, sd)) => format!(
                        " {} ({}/{}) |",
                        human_steps_pm(m, sd, reached.len()),
                        reached.len(),
                        c.runs.len()
                    ),
                    None => format!(" not reached (0/{}) |", c.runs.len()),
                };
            }
            let logs: Vec<&TrainingLog> =
                c.runs.iter().filter_map(|r| r.training.as_ref()).collect();
            let wall: Vec<f64> = logs
                .iter()
                .filter_map(|t| t.wall_time_s.last().map(|s| s / 60.0))
                .collect();
            let updates: Vec<f64> = logs
                .iter()
                .filter_map(|t| {
                    let steps = t.env_steps.last()?;
                    (*steps > 0.0).then(|| t.updates.iter().sum::<f64>() / steps)
                })
                .collect();
            let share: Vec<f64> = logs
                .iter()
                .filter_map(|t| final_planner_share(t, block))
                .collect();
            out += &format!(
                " {} | {} | {} |\n",
                pm(&wall, 0),
                pm(&updates, 2),
                pm(&share, 2)
            );
        }
    }
    out
}

fn sorted_subdirs(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Error::io(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    v.sort();
    Ok(v)
}

fn file_name(dir: &Path) -> String {
    dir.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| dir.display().to_string())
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
        let band = mean_std_band("x", 0, &[a, b], (0.0, 1.0));
        let mid = band.points.iter().find(|p| p.0 == 5.0).unwrap();
        assert!((mid.1 - 0.25).abs() < 1e-12 && (mid.3 - 0.5).abs() < 1e-12);
    }

    #[test]
    fn budgets_are_the_milestones_the_longest_run_reaches() {
        assert_eq!(budgets(5e4), vec![5e4]);
        assert_eq!(budgets(3e5), vec![1e5, 2e5, 3e5]);
        assert_eq!(budgets(500_051.0), vec![1e5, 2e5, 3e5, 5e5]);
        assert_eq!(budgets(1e6), vec![1e5, 2e5, 3e5, 5e5, 1e6]);
        assert!(budgets(0.0).is_empty());
    }

    #[test]
    fn a_budget_only_some_seeds_reached_names_how_many() {
        let run = |end: f64, success: f64| SeedRun {
            eval: EvalCurve {
                env_steps: vec![0.0, end],
                policy_interactions: vec![0.0, end],
                stochastic: vec![0.0, success],
                deterministic: vec![0.0, success],
            },
            training: None,
        };
        let tasks = [TaskRuns {
            title: "t".into(),
            configs: vec![ConfigRuns {
                name: "c".into(),
                colour: 0,
                runs: vec![run(5e5, 0.6), run(3e5, 0.3)],
            }],
        }];
        let table = summary_table(&tasks, 1e4);
        let row = table.lines().nth(2).unwrap();
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        // task, config, seeds, then 100k, 200k, 300k and 500k.
        // At 300k the longer run is interpolated: 0.36 and 0.30.
        assert_eq!(cells[6], "0.33 ± 0.03 (0.33 ± 0.03)");
        assert_eq!(cells[7], "0.60 ± 0.00 (0.60 ± 0.00) (1/2 seeds)");
        assert!(table.lines().next().unwrap().contains("success @ 500k"));
    }

    #[test]
    fn planner_share_is_summed_per_block_of_env_steps() {
        let t = TrainingLog {
            env_steps: vec![400.0, 800.0, 1200.0],
            actions: vec![10.0, 30.0, 20.0],
            planner_actions: vec![5.0, 5.0, 0.0],
            updates: vec![0.0; 3],
            wall_time_s: vec![1.0, 2.0, 3.0],
        };
        // Episodes ending at 400 and 800 fall in the first 1000 steps; the
        // last block ends where the run does.
        assert_eq!(
            planner_share_by_block(&t, 1000.0),
            vec![(1000.0, 0.25), (1200.0, 0.0)]
        );
        assert_eq!(final_planner_share(&t, 500.0), Some(5.0 / 50.0));
    }
}
