//! Per-episode and per-evaluation metrics, as CSV and JSONL side by side.

use std::fs::OpenOptions;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// One training episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
    /// Fraction of the episode's actions routed to the planner.
    pub planner_ratio: f64,
    /// Fraction of planner actions whose straight line was free.
    pub straight_line_ratio: f64,
    /// Planner actions that failed.
    pub planner_failures: u64,
    /// Seconds spent planning in the episode.
    pub planning_time_s: f64,
    /// Wall-clock seconds since the run started (over all resumes).
    pub wall_time_s: f64,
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
        let map = value
            .as_object()
            .ok_or_else(|| Error::InvalidInput("metrics record must be a struct".into()))?;
        let new_csv = !self.csv.exists();
        let mut csv = open_append(&self.csv)?;
        let line = |s: String| s + "\n";
        if new_csv {
            let header: Vec<&str> = map.keys().map(|k| k.as_str()).collect();
            csv.write_all(line(header.join(",")).as_bytes())
                .map_err(|e| Error::io(&self.csv, e))?;
        }
        let row: Vec<String> = map
            .values()
            .map(|v| match v {
                serde_json::Value::String(s) => s.clone(),
                other => other.to_string(),
            })
            .collect();
        csv.write_all(line(row.join(",")).as_bytes())
            .map_err(|e| Error::io(&self.csv, e))?;
        let mut jsonl = open_append(&self.jsonl)?;
        jsonl
            .write_all(line(value.to_string()).as_bytes())
            .map_err(|e| Error::io(&self.jsonl, e))
    }

    /// Reads every record of the JSONL file.
    pub fn read<T: for<'de> Deserialize<'de>>(&self) -> Result<Vec<T>> {
        read_jsonl(&self.jsonl)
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
        crate::io::write_atomic(path, kept.as_bytes())?;
    }
    Ok(())
}
