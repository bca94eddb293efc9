//! Per-episode and per-evaluation metrics, as CSV and JSONL side by side.

use std::collections::BTreeMap;
use std::fs::OpenOptions;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use waymaker::{Error, Result};

use crate::CsvTable;

/// Named task measurements of one state, by name (see
/// [`Simulator::task_metrics`](waymaker::Simulator::task_metrics)).
pub type TaskMetrics = BTreeMap<String, f64>;

/// [`Simulator::task_metrics`](waymaker::Simulator::task_metrics) of `sim`,
/// as a record field.
pub fn task_metrics_of(sim: &dyn waymaker::Simulator) -> TaskMetrics {
    sim.task_metrics()
        .into_iter()
        .map(|(name, value)| (name.to_string(), value))
        .collect()
}

/// Running means of named values, added a record at a time: the task
/// metrics of a set of episodes, an agent's update statistics.
///
/// ```
/// use waymaker_experiment::MetricMeans;
/// let mut m = MetricMeans::default();
/// m.add([("d", 1.0)]);
/// m.add([("d", 3.0)]);
/// assert_eq!(m.count(), 2);
/// assert_eq!(m.means()["d"], 2.0);
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MetricMeans {
    sums: BTreeMap<String, f64>,
    count: u64,
}

impl MetricMeans {
    /// Adds one record's values (a name missing from it counts as 0).
    pub fn add<K: AsRef<str>>(&mut self, values: impl IntoIterator<Item = (K, f64)>) {
        for (name, value) in values {
            match self.sums.get_mut(name.as_ref()) {
                Some(sum) => *sum += value,
                None => {
                    self.sums.insert(name.as_ref().to_string(), value);
                }
            }
        }
        self.count += 1;
    }

    /// Records added.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The mean of each value over the records added (empty before any).
    pub fn means(&self) -> BTreeMap<String, f64> {
        let n = self.count.max(1) as f64;
        self.sums.iter().map(|(k, v)| (k.clone(), v / n)).collect()
    }
}

/// Serialized as its sums, by name.
impl Serialize for MetricMeans {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        self.sums.serialize(s)
    }
}

/// One training episode.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// Episode index (0-based).
    pub episode: u64,
    /// Env steps at the end of the episode (cumulative).
    pub env_steps: u64,
    /// Policy interactions at the end of the episode (cumulative).
    pub policy_interactions: u64,
    /// Sum of the env rewards of the episode.
    pub episode_return: f64,
    /// Env steps of the episode.
    pub episode_env_steps: u64,
    /// Policy interactions of the episode.
    pub episode_actions: u64,
    /// Whether the task was solved.
    pub success: bool,
    /// The simulator's [`task_metrics`](waymaker::Simulator::task_metrics)
    /// after the reset (CSV columns `task_at_start_<name>`).
    #[serde(default)]
    pub task_at_start: TaskMetrics,
    /// The same in the episode's last state (`task_at_end_<name>`): where
    /// an unsolved episode stopped.
    #[serde(default)]
    pub task_at_end: TaskMetrics,
    /// Fraction of the episode's actions routed to the planner.
    pub planner_ratio: f64,
    /// Fraction of planner actions whose straight line was free.
    pub straight_line_ratio: f64,
    /// Planner actions that failed.
    pub planner_failures: u64,
    /// Planner actions by outcome.
    #[serde(flatten)]
    pub planner: PlannerUsage,
    /// Gradient updates the agent made during the episode (reused segments
    /// included).
    #[serde(default)]
    pub updates: u64,
    /// Mean over the episode's updates of each statistic the agent reports
    /// (SAC: `critic_loss`, `actor_loss`, `alpha_loss`, `alpha`, `entropy`,
    /// `q_mean`; CSV columns `agent_<name>`); empty before learning starts.
    #[serde(default)]
    pub agent: waymaker::Metrics,
    /// Seconds spent planning in the episode (part of `env_time_s`).
    pub planning_time_s: f64,
    /// Seconds in the environment's steps: physics, planning and time
    /// parameterization.
    #[serde(default)]
    pub env_time_s: f64,
    /// Seconds choosing actions (policy forward passes).
    #[serde(default)]
    pub act_time_s: f64,
    /// Seconds in the agent's gradient updates.
    #[serde(default)]
    pub update_time_s: f64,
    /// Wall-clock seconds since the run started (over all resumes).
    pub wall_time_s: f64,
}

impl EpisodeRecord {
    /// Zeroes the wall-clock fields, the only ones in which two runs of the
    /// same seed differ.
    pub fn clear_timings(&mut self) {
        self.wall_time_s = 0.0;
        self.planning_time_s = 0.0;
        self.env_time_s = 0.0;
        self.act_time_s = 0.0;
        self.update_time_s = 0.0;
    }
}

/// What became of the planner actions of an episode or an evaluation: each
/// ends as a straight line, a sampling-planner path or a failure by status;
/// `target_adjusted` and `start_escaped` say how queries were prepared.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PlannerUsage {
    /// Actions routed to the planner.
    pub planner_actions: u64,
    /// Solved by the straight line.
    pub straight_line: u64,
    /// Solved by the sampling planner (the line was blocked).
    pub sampling_planner: u64,
    /// The target was invalid and replaced by a valid goal near it.
    pub target_adjusted: u64,
    /// The start was in an allowed contact and was escaped first.
    pub start_escaped: u64,
    /// Failed: invalid start, no escape.
    pub failed_invalid_start: u64,
    /// Failed: no valid goal near the target.
    pub failed_invalid_goal: u64,
    /// Failed: the planning budget ran out.
    pub failed_timeout: u64,
    /// Failed: no path or no trajectory.
    pub failed_no_solution: u64,
    /// Mean env steps `H` of the successful planner actions.
    pub mean_planner_duration: f64,
    /// Successful planner actions by `H` (CSV columns `h_…`).
    #[serde(rename = "h")]
    pub durations: waymaker::counters::DurationHistogram,
}

impl PlannerUsage {
    /// The usage recorded in counters accumulated over an interval (see
    /// [`Counters::since`](waymaker::Counters::since)).
    pub fn from_counters(c: &waymaker::Counters) -> Self {
        Self {
            planner_actions: c.planner_actions,
            straight_line: c.straight_line_actions,
            sampling_planner: c.sampling_planner_solutions,
            target_adjusted: c.targets_adjusted,
            start_escaped: c.start_escapes,
            failed_invalid_start: c.failed_invalid_start,
            failed_invalid_goal: c.failed_invalid_goal,
            failed_timeout: c.failed_timeout,
            failed_no_solution: c.failed_no_solution,
            mean_planner_duration: c.mean_planner_duration(),
            durations: c.planner_durations,
        }
    }

    /// Adds `other`'s counts (the mean `H` weighted by solved actions).
    pub fn add(&mut self, other: &PlannerUsage) {
        let solved = |u: &PlannerUsage| (u.straight_line + u.sampling_planner) as f64;
        let (a, b) = (solved(self), solved(other));
        if a + b > 0.0 {
            self.mean_planner_duration =
                (self.mean_planner_duration * a + other.mean_planner_duration * b) / (a + b);
        }
        self.planner_actions += other.planner_actions;
        self.straight_line += other.straight_line;
        self.sampling_planner += other.sampling_planner;
        self.target_adjusted += other.target_adjusted;
        self.start_escaped += other.start_escaped;
        self.failed_invalid_start += other.failed_invalid_start;
        self.failed_invalid_goal += other.failed_invalid_goal;
        self.failed_timeout += other.failed_timeout;
        self.failed_no_solution += other.failed_no_solution;
        self.durations.add(&other.durations);
    }

    /// Failed planner actions.
    pub fn failures(&self) -> u64 {
        self.failed_invalid_start
            + self.failed_invalid_goal
            + self.failed_timeout
            + self.failed_no_solution
    }
}

/// Appends records of type `T` to `<stem>.csv` and `<stem>.jsonl`.
pub struct MetricsLog {
    csv: PathBuf,
    jsonl: PathBuf,
}

impl MetricsLog {
    /// A log writing `<dir>/<stem>.csv` and `<dir>/<stem>.jsonl`.
    pub fn new(dir: &Path, stem: &str) -> Self {
        Self {
            csv: dir.join(format!("{stem}.csv")),
            jsonl: dir.join(format!("{stem}.jsonl")),
        }
    }

    /// The CSV file.
    pub fn csv_path(&self) -> &Path {
        &self.csv
    }

    /// The JSONL file.
    pub fn jsonl_path(&self) -> &Path {
        &self.jsonl
    }

    /// Keeps only the first `rows` records in both files (on resume: records
    /// written after the checkpoint are dropped, so none is duplicated).
    pub fn truncate(&self, rows: u64) -> Result<()> {
        truncate_lines(&self.csv, rows + 1)?;
        truncate_lines(&self.jsonl, rows)
    }

    /// Appends one record to both files.
    pub fn append<T: Serialize>(&self, record: &T) -> Result<()> {
        let value = serde_json::to_value(record)
            .map_err(|e| Error::InvalidInput(format!("metrics record: {e}")))?;
        if !value.is_object() {
            return Err(Error::InvalidInput(
                "metrics record must be a struct".into(),
            ));
        }
        let mut columns = Vec::new();
        flatten_columns("", &value, &mut columns);
        let line = |s: String| s + "\n";
        let header = self.csv_header(&columns)?;
        let row: Vec<&str> = header
            .iter()
            .map(|h| {
                columns
                    .iter()
                    .find(|(k, _)| k == h)
                    .map_or("", |(_, v)| v.as_str())
            })
            .collect();
        let mut csv = open_append(&self.csv)?;
        csv.write_all(line(row.join(",")).as_bytes())
            .map_err(|e| Error::io(&self.csv, e))?;
        let mut jsonl = open_append(&self.jsonl)?;
        jsonl
            .write_all(line(value.to_string()).as_bytes())
            .map_err(|e| Error::io(&self.jsonl, e))
    }

    /// The CSV columns, once `columns` are written: a new file gets their
    /// header; a record with a column the header lacks (an agent's
    /// statistics appear once it learns) widens the header, and earlier rows
    /// get empty cells there. A column a record lacks is left empty.
    fn csv_header(&self, columns: &[(String, String)]) -> Result<Vec<String>> {
        let first_line = match std::fs::File::open(&self.csv) {
            Ok(f) => {
                let mut line = String::new();
                BufReader::new(f)
                    .read_line(&mut line)
                    .map_err(|e| Error::io(&self.csv, e))?;
                line
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
            Err(e) => return Err(Error::io(&self.csv, e)),
        };
        let first_line = first_line.trim_end_matches('\n');
        let mut header: Vec<String> = if first_line.is_empty() {
            Vec::new()
        } else {
            first_line.split(',').map(str::to_string).collect()
        };
        let old_width = header.len();
        for (k, _) in columns {
            if !header.contains(k) {
                header.push(k.clone());
            }
        }
        // Only a widening reads the rows (a new file has none).
        if old_width > 0 && header.len() != old_width {
            let text = std::fs::read_to_string(&self.csv).map_err(|e| Error::io(&self.csv, e))?;
            let pad = ",".repeat(header.len() - old_width);
            let mut rewritten = header.join(",") + "\n";
            for row in text.lines().skip(1) {
                rewritten.push_str(row);
                rewritten.push_str(&pad);
                rewritten.push('\n');
            }
            waymaker::io::write_atomic(&self.csv, rewritten.as_bytes())?;
        } else if old_width == 0 {
            waymaker::io::write_atomic(&self.csv, (header.join(",") + "\n").as_bytes())?;
        }
        Ok(header)
    }

    /// Reads every record back from the JSONL file.
    pub fn read<T: for<'de> Deserialize<'de>>(&self) -> Result<Vec<T>> {
        read_jsonl(&self.jsonl)
    }

    /// Reads every record back from the CSV file, for a log whose JSONL is
    /// not kept (a run published with `scripts/publish-run.sh`): each row
    /// is put back into the shape of `template`, a record of the same type
    /// (its nested objects say which `outer_inner` columns belong together;
    /// an empty map, such as the task metrics, takes the columns under its
    /// prefix that no named field claims; an empty cell is a value the
    /// record did not have).
    pub fn read_csv<T: Serialize + for<'de> Deserialize<'de>>(
        &self,
        template: &T,
    ) -> Result<Vec<T>> {
        let table = CsvTable::read(&self.csv)?;
        let shape = serde_json::to_value(template)
            .map_err(|e| Error::InvalidInput(format!("metrics record: {e}")))?;
        table
            .rows()
            .enumerate()
            .map(|(i, cells)| {
                let mut row: BTreeMap<String, String> = cells
                    .filter(|(_, c)| !c.is_empty())
                    .map(|(h, c)| (h.to_string(), c.to_string()))
                    .collect();
                let value = unflatten("", &shape, &mut row);
                serde_json::from_value(value).map_err(|e| {
                    Error::model(
                        table.path().display().to_string(),
                        format!("line {}", i + 2),
                        e.to_string(),
                    )
                })
            })
            .collect()
    }
}

/// The inverse of [`flatten_columns`] for one row: the value of the shape
/// `shape` at `prefix`, taking its columns out of `row`. Named fields are
/// read before empty maps, so that a map takes only what is left under its
/// prefix.
fn unflatten(
    prefix: &str,
    shape: &serde_json::Value,
    row: &mut BTreeMap<String, String>,
) -> serde_json::Value {
    use serde_json::Value;
    let key = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}_{k}")
        }
    };
    match shape {
        Value::Object(fields) if !fields.is_empty() => {
            let mut out = serde_json::Map::new();
            let (maps, named): (Vec<_>, Vec<_>) = fields
                .iter()
                .partition(|(_, v)| v.as_object().is_some_and(|m| m.is_empty()));
            for (k, v) in named.into_iter().chain(maps) {
                let value = unflatten(&key(k), v, row);
                if !value.is_null() {
                    out.insert(k.clone(), value);
                }
            }
            Value::Object(out)
        }
        Value::Object(_) => {
            let head = format!("{prefix}_");
            let names: Vec<String> = row
                .keys()
                .filter(|k| k.starts_with(&head))
                .cloned()
                .collect();
            let map = names
                .into_iter()
                .filter_map(|name| {
                    let cell = row.remove(&name)?;
                    Some((
                        name[head.len()..].to_string(),
                        cell_value(&cell, &Value::Null),
                    ))
                })
                .collect();
            Value::Object(map)
        }
        leaf => row
            .remove(prefix)
            .map_or(Value::Null, |cell| cell_value(&cell, leaf)),
    }
}

/// One CSV cell as the JSON value it was written from (`like` says whether
/// a text cell is a string).
fn cell_value(cell: &str, like: &serde_json::Value) -> serde_json::Value {
    match like {
        serde_json::Value::String(_) => serde_json::Value::String(cell.to_string()),
        _ => serde_json::from_str(cell)
            .unwrap_or_else(|_| serde_json::Value::String(cell.to_string())),
    }
}

/// Reads a JSONL file of records.
pub fn read_jsonl<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<Vec<T>> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut out = Vec::new();
    for (i, line) in BufReader::new(f).lines().enumerate() {
        let line = line.map_err(|e| Error::io(path, e))?;
        if line.trim().is_empty() {
            continue;
        }
        out.push(serde_json::from_str(&line).map_err(|e| {
            Error::model(
                path.display().to_string(),
                format!("line {}", i + 1),
                e.to_string(),
            )
        })?);
    }
    Ok(out)
}

/// CSV columns of a JSON value: nested objects become columns named
/// `outer_inner`, so that a record of two evaluation modes reads
/// `stochastic_success_rate, …, deterministic_success_rate, …`.
fn flatten_columns(prefix: &str, value: &serde_json::Value, out: &mut Vec<(String, String)>) {
    match value {
        serde_json::Value::Object(map) => {
            for (k, v) in map {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}_{k}")
                };
                flatten_columns(&key, v, out);
            }
        }
        serde_json::Value::String(s) => out.push((prefix.to_string(), s.clone())),
        other => out.push((prefix.to_string(), other.to_string())),
    }
}

fn open_append(path: &Path) -> Result<std::fs::File> {
    OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(|e| Error::io(path, e))
}

fn truncate_lines(path: &Path, keep: u64) -> Result<()> {
    if !path.exists() {
        return Ok(());
    }
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let kept: String = text.split_inclusive('\n').take(keep as usize).collect();
    if kept.len() != text.len() {
        waymaker::io::write_atomic(path, kept.as_bytes())?;
    }
    Ok(())
}
