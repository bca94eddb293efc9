//! The end-effector trace of a run's first env steps (`end_effector.csv`:
//! `env_step` and one column per coordinate, `x,y` for a planar task,
//! `x,y,z` in 3-D), its writer used by the trainer and its reader, and the
//! coverage counted from it: visits per square cell of the plane (the
//! paper's Fig. 5), kept as `end_effector_cells.csv` where the trace itself
//! is too large to commit.

use std::collections::BTreeMap;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

use waymaker::io::write_atomic;
use waymaker::{Error, Result};

use crate::CsvTable;

/// The trace's file name in a run directory.
pub const TRACE_FILE: &str = "end_effector.csv";

/// The file name of stored cell counts in a run (or results) directory.
pub const CELLS_FILE: &str = "end_effector_cells.csv";

/// Side of the cells that are stored and drawn, in metres. Coverage can be
/// counted at any whole multiple of it.
pub const STORED_CELL_M: f64 = 0.01;

/// Column names of a trace whose points have `dim` coordinates: `x`, `y`,
/// `z` up to three, `p0`, `p1`, … beyond.
fn coordinate_columns(dim: usize) -> Vec<String> {
    if dim <= 3 {
        ["x", "y", "z"][..dim]
            .iter()
            .map(|c| c.to_string())
            .collect()
    } else {
        (0..dim).map(|i| format!("p{i}")).collect()
    }
}

/// Appends `env_step,<coordinates>` rows for the first `limit` env steps.
/// The dimension is fixed by the file's header, or by the first point when
/// the file is new.
pub(crate) struct TraceWriter {
    path: PathBuf,
    out: Option<std::io::BufWriter<std::fs::File>>,
    dim: Option<usize>,
    limit: u64,
    /// Rows written, the file's header not counted.
    pub(crate) rows: u64,
}

impl TraceWriter {
    /// A writer appending to `path` (created at the first point), which
    /// already holds `rows` rows.
    pub(crate) fn open(path: &Path, limit: u64, rows: u64) -> Self {
        Self {
            path: path.to_path_buf(),
            out: None,
            dim: None,
            limit,
            rows,
        }
    }

    /// Records the end effector at `env_step` (nothing when the task gives
    /// none or the step is past the limit).
    pub(crate) fn record(&mut self, env_step: u64, ee: Option<&[f64]>) -> Result<()> {
        let Some(ee) = ee else { return Ok(()) };
        if env_step > self.limit || ee.is_empty() {
            return Ok(());
        }
        if self.out.is_none() {
            self.open_file(ee.len())?;
        }
        if self.dim != Some(ee.len()) {
            return Err(Error::model(
                self.path.display().to_string(),
                format!("env step {env_step}"),
                format!(
                    "an end effector of {} coordinates, as in the file's header (got {})",
                    self.dim.unwrap_or(0),
                    ee.len()
                ),
            ));
        }
        let w = self.out.as_mut().expect("opened above");
        let io = |e| Error::io(&self.path, e);
        write!(w, "{env_step}").map_err(io)?;
        for v in ee {
            write!(w, ",{v}").map_err(io)?;
        }
        writeln!(w).map_err(io)?;
        self.rows += 1;
        Ok(())
    }

    fn open_file(&mut self, dim: usize) -> Result<()> {
        // The header alone decides the dimension of an existing trace.
        let existing = match std::fs::File::open(&self.path) {
            Ok(f) => {
                let mut header = String::new();
                std::io::BufReader::new(f)
                    .read_line(&mut header)
                    .map_err(|e| Error::io(&self.path, e))?;
                header.lines().next().map(|h| h.split(',').count() - 1)
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
            Err(e) => return Err(Error::io(&self.path, e)),
        };
        let f = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&self.path)
            .map_err(|e| Error::io(&self.path, e))?;
        let mut w = std::io::BufWriter::new(f);
        match existing {
            Some(d) => self.dim = Some(d),
            None => {
                let header = coordinate_columns(dim).join(",");
                writeln!(w, "env_step,{header}").map_err(|e| Error::io(&self.path, e))?;
                self.dim = Some(dim);
            }
        }
        self.out = Some(w);
        Ok(())
    }

    /// Flushes the rows written so far to the file.
    pub(crate) fn flush(&mut self) -> Result<()> {
        if let Some(w) = self.out.as_mut() {
            w.flush().map_err(|e| Error::io(&self.path, e))?;
        }
        Ok(())
    }
}

/// Cuts the trace at `path` back to its header and first `rows` rows (a
/// resumed run drops what was written after its last checkpoint).
pub(crate) fn truncate_trace(path: &Path, rows: u64) -> Result<()> {
    if !path.exists() {
        return Ok(());
    }
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let keep = if rows == 0 { 0 } else { rows as usize + 1 };
    let kept: String = text.split_inclusive('\n').take(keep).collect();
    if kept.len() != text.len() {
        write_atomic(path, kept.as_bytes())?;
    }
    Ok(())
}

/// An end-effector trace read back.
#[derive(Clone, Debug, PartialEq)]
pub struct EndEffectorTrace {
    /// Coordinates per point.
    pub dim: usize,
    /// Env step of each point.
    pub env_steps: Vec<u64>,
    /// The points, `dim` values each, flat.
    pub coordinates: Vec<f64>,
}

impl EndEffectorTrace {
    /// Reads a trace written by a run (`end_effector.csv`).
    ///
    /// ```
    /// # let dir = tempfile::tempdir().unwrap();
    /// # let path = dir.path().join("end_effector.csv");
    /// std::fs::write(&path, "env_step,x,y\n1,0.5,0.25\n2,0.5,0.3\n").unwrap();
    /// let trace = waymaker_experiment::EndEffectorTrace::read(&path).unwrap();
    /// assert_eq!((trace.dim, trace.len()), (2, 2));
    /// assert_eq!(trace.point(1), &[0.5, 0.3]);
    /// ```
    pub fn read(path: &Path) -> Result<Self> {
        let t = CsvTable::read(path)?;
        let dim = if t.has_column("p0") {
            (0..).take_while(|i| t.has_column(&format!("p{i}"))).count()
        } else {
            ["x", "y", "z"]
                .iter()
                .take_while(|c| t.has_column(c))
                .count()
        };
        if dim == 0 {
            return Err(Error::model(
                path.display().to_string(),
                "header",
                "columns env_step and x, y (, z) or p0, p1, …",
            ));
        }
        let steps = t.numbers("env_step")?;
        let columns = coordinate_columns(dim)
            .iter()
            .map(|c| t.numbers(c))
            .collect::<Result<Vec<_>>>()?;
        let mut env_steps = Vec::with_capacity(t.len());
        let mut coordinates = Vec::with_capacity(t.len() * dim);
        for (i, &s) in steps.iter().enumerate() {
            if !(s >= 0.0 && s.fract() == 0.0) {
                return Err(Error::model(
                    path.display().to_string(),
                    format!("line {}, column `env_step`", i + 2),
                    "a whole, non-negative env step",
                ));
            }
            env_steps.push(s as u64);
            coordinates.extend(columns.iter().map(|c| c[i]));
        }
        Ok(Self {
            dim,
            env_steps,
            coordinates,
        })
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.env_steps.len()
    }

    /// Whether the trace has no point.
    pub fn is_empty(&self) -> bool {
        self.env_steps.is_empty()
    }

    /// Point `i`'s coordinates.
    pub fn point(&self, i: usize) -> &[f64] {
        &self.coordinates[i * self.dim..(i + 1) * self.dim]
    }
}

/// Visits of the end effector per square cell of the plane (its first two
/// coordinates), in the first `env_steps`.
#[derive(Clone, Debug, PartialEq)]
pub struct CellCounts {
    /// Cell side in metres.
    pub cell_m: f64,
    /// The env steps counted (the first ones of the run).
    pub env_steps: u64,
    /// Visits per cell `(floor(x / cell_m), floor(y / cell_m))`.
    pub visits: BTreeMap<(i64, i64), u64>,
}

impl CellCounts {
    /// Counts the points of `trace` up to env step `env_steps` by their
    /// first two coordinates, in cells of [`STORED_CELL_M`].
    pub fn from_trace(trace: &EndEffectorTrace, env_steps: u64) -> Result<Self> {
        if trace.dim < 2 {
            return Err(Error::InvalidInput(format!(
                "coverage in the plane needs at least 2 end-effector coordinates; the trace has {}",
                trace.dim
            )));
        }
        let mut visits = BTreeMap::new();
        for i in 0..trace.len() {
            let p = trace.point(i);
            if trace.env_steps[i] <= env_steps && p[0].is_finite() && p[1].is_finite() {
                *visits
                    .entry(cell_of(p[0], p[1], STORED_CELL_M))
                    .or_insert(0) += 1;
            }
        }
        Ok(Self {
            cell_m: STORED_CELL_M,
            env_steps,
            visits,
        })
    }

    /// Reads a file written by [`CellCounts::write`].
    pub fn read(path: &Path) -> Result<Self> {
        let t = CsvTable::read(path)?;
        let col = |c: &str| t.numbers(c);
        let (steps, cells, ix, iy, counts) = (
            col("env_steps")?,
            col("cell_m")?,
            col("ix")?,
            col("iy")?,
            col("visits")?,
        );
        let bad = |what: &str| {
            Error::model(
                path.display().to_string(),
                what.to_string(),
                "expected the same env_steps and cell_m on every row and whole, non-negative visits",
            )
        };
        let (Some(&env_steps), Some(&cell_m)) = (steps.first(), cells.first()) else {
            return Err(bad("rows"));
        };
        let mut visits = BTreeMap::new();
        for (i, &v) in counts.iter().enumerate() {
            if steps[i] != env_steps || cells[i] != cell_m {
                return Err(bad(&format!("line {}", i + 2)));
            }
            if !(v >= 0.0 && v.fract() == 0.0) {
                return Err(bad(&format!("line {}, column `visits`", i + 2)));
            }
            visits.insert((ix[i] as i64, iy[i] as i64), v as u64);
        }
        if !(cell_m > 0.0 && env_steps >= 0.0) {
            return Err(bad("column `cell_m`"));
        }
        Ok(Self {
            cell_m,
            env_steps: env_steps as u64,
            visits,
        })
    }

    /// Writes `env_steps,cell_m,ix,iy,visits`, one row per visited cell.
    pub fn write(&self, path: &Path) -> Result<()> {
        let mut text = String::from("env_steps,cell_m,ix,iy,visits\n");
        for ((ix, iy), v) in &self.visits {
            text += &format!("{},{},{ix},{iy},{v}\n", self.env_steps, self.cell_m);
        }
        write_atomic(path, text.as_bytes())
    }

    /// The counts in cells of side `cell_m`, a whole multiple of this
    /// grid's cell.
    pub fn coarsen(&self, cell_m: f64) -> Result<Self> {
        let k = cell_m / self.cell_m;
        if !(k >= 1.0 - 1e-9 && (k - k.round()).abs() < 1e-6) {
            return Err(Error::InvalidInput(format!(
                "coverage cells of {cell_m} m cannot be counted from cells of {} m: use a whole multiple of {} m",
                self.cell_m, self.cell_m
            )));
        }
        let k = k.round() as i64;
        let mut visits = BTreeMap::new();
        for (&(ix, iy), &v) in &self.visits {
            *visits
                .entry((ix.div_euclid(k), iy.div_euclid(k)))
                .or_insert(0) += v;
        }
        Ok(Self {
            cell_m: self.cell_m * k as f64,
            env_steps: self.env_steps,
            visits,
        })
    }

    /// Positions counted.
    pub fn total(&self) -> u64 {
        self.visits.values().sum()
    }
}

fn cell_of(x: f64, y: f64, cell: f64) -> (i64, i64) {
    ((x / cell).floor() as i64, (y / cell).floor() as i64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_trace_of_any_dimension_reads_back_as_written() {
        let dir = tempfile::tempdir().unwrap();
        for dim in [2, 3, 5] {
            let path = dir.path().join(format!("trace{dim}.csv"));
            let mut w = TraceWriter::open(&path, 10, 0);
            for step in 1..=12u64 {
                let p: Vec<f64> = (0..dim).map(|j| step as f64 + 0.25 * j as f64).collect();
                w.record(step, Some(&p)).unwrap();
            }
            w.flush().unwrap();
            assert_eq!(w.rows, 10, "steps past the limit are not recorded");
            let t = EndEffectorTrace::read(&path).unwrap();
            assert_eq!((t.dim, t.len()), (dim, 10));
            assert_eq!(t.point(3)[dim - 1], 4.0 + 0.25 * (dim - 1) as f64);
        }
    }

    #[test]
    fn a_point_of_another_dimension_is_an_error_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(TRACE_FILE);
        let mut w = TraceWriter::open(&path, 100, 0);
        w.record(1, Some(&[0.0, 1.0])).unwrap();
        let e = w.record(2, Some(&[0.0, 1.0, 2.0])).unwrap_err().to_string();
        assert!(e.contains(TRACE_FILE) && e.contains("env step 2"), "{e}");
    }

    #[test]
    fn a_resumed_writer_keeps_the_files_dimension() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(TRACE_FILE);
        std::fs::write(&path, "env_step,x,y,z\n1,0,0,0\n2,1,1,1\n").unwrap();
        truncate_trace(&path, 1).unwrap();
        let mut w = TraceWriter::open(&path, 100, 1);
        assert!(w.record(3, Some(&[1.0, 2.0])).is_err());
        w.record(3, Some(&[1.0, 2.0, 3.0])).unwrap();
        w.flush().unwrap();
        let t = EndEffectorTrace::read(&path).unwrap();
        assert_eq!(t.env_steps, vec![1, 3]);
    }

    #[test]
    fn coverage_counts_cells_and_coarsens_to_whole_multiples() {
        let trace = EndEffectorTrace {
            dim: 2,
            env_steps: vec![1, 2, 3, 4],
            coordinates: vec![0.005, 0.005, 0.015, 0.005, 0.015, 0.015, 0.5, 0.5],
        };
        let c = CellCounts::from_trace(&trace, 3).unwrap();
        assert_eq!((c.visits.len(), c.total()), (3, 3));
        let coarse = c.coarsen(0.02).unwrap();
        assert_eq!(coarse.visits.get(&(0, 0)), Some(&3));
        assert!(c.coarsen(0.015).is_err());
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(CELLS_FILE);
        c.write(&path).unwrap();
        assert_eq!(CellCounts::read(&path).unwrap(), c);
        std::fs::write(&path, "env_steps,cell_m,ix,iy,visits\n3,0.01,0,0,1.5\n").unwrap();
        let e = CellCounts::read(&path).unwrap_err().to_string();
        assert!(e.contains("line 2"), "{e}");
    }
}
