//! End-effector coverage: visits per square cell of the plane in a run's
//! first env steps (the paper's Fig. 5), counted from the run's
//! `end_effector.csv` trace or read from an `end_effector_cells.csv` file,
//! the compact form committed under `docs/results/` in place of the trace.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context, Result};
use waymaker_experiment::CsvTable;

/// Side of the cells that are stored and drawn, in metres. Coverage can be
/// counted at any whole multiple of it.
pub const STORED_CELL_M: f64 = 0.01;

/// The file name of stored cell counts in a run (or results) directory.
pub const CELLS_FILE: &str = "end_effector_cells.csv";

/// Visits of the end effector per square cell, in the first `env_steps`.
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
    /// Counts the positions of `end_effector.csv` (`env_step,x,y`) up to
    /// env step `env_steps`, in cells of [`STORED_CELL_M`].
    pub fn from_trace(path: &Path, env_steps: u64) -> Result<Self> {
        let t = CsvTable::read(path)?;
        let (steps, xs, ys) = (t.numbers("env_step")?, t.numbers("x")?, t.numbers("y")?);
        let mut visits = BTreeMap::new();
        for i in 0..t.len() {
            if steps[i] <= env_steps as f64 && xs[i].is_finite() && ys[i].is_finite() {
                *visits
                    .entry(cell_of(xs[i], ys[i], STORED_CELL_M))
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
            waymaker::Error::model(
                path.display().to_string(),
                what.to_string(),
                "expected the same env_steps and cell_m on every row and whole, non-negative visits",
            )
        };
        let (Some(&env_steps), Some(&cell_m)) = (steps.first(), cells.first()) else {
            return Err(bad("rows").into());
        };
        let mut visits = BTreeMap::new();
        for (i, &v) in counts.iter().enumerate() {
            if steps[i] != env_steps || cells[i] != cell_m {
                return Err(bad(&format!("line {}", i + 2)).into());
            }
            if !(v >= 0.0 && v.fract() == 0.0) {
                return Err(bad(&format!("line {}, column `visits`", i + 2)).into());
            }
            visits.insert((ix[i] as i64, iy[i] as i64), v as u64);
        }
        if !(cell_m > 0.0 && env_steps >= 0.0) {
            return Err(bad("column `cell_m`").into());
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
        waymaker::io::write_atomic(path, text.as_bytes())
            .with_context(|| format!("writing {}", path.display()))
    }

    /// The counts in cells of side `cell_m`, a whole multiple of this
    /// grid's cell.
    pub fn coarsen(&self, cell_m: f64) -> Result<Self> {
        let k = cell_m / self.cell_m;
        if !(k >= 1.0 - 1e-9 && (k - k.round()).abs() < 1e-6) {
            anyhow::bail!(
                "coverage cells of {cell_m} m cannot be counted from cells of {} m: use a whole multiple of {} m",
                self.cell_m,
                self.cell_m
            );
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
    fn counts_survive_a_round_trip_and_coarsen_to_multiples_only() {
        let dir = tempfile::tempdir().unwrap();
        let trace = dir.path().join("end_effector.csv");
        std::fs::write(
            &trace,
            "env_step,x,y\n1,0.005,0.005\n2,0.015,0.005\n3,-0.005,0.0\n4,0.3,0.3\n",
        )
        .unwrap();
        let c = CellCounts::from_trace(&trace, 3).unwrap();
        assert_eq!(c.total(), 3);
        assert_eq!(c.visits.len(), 3);
        let file = dir.path().join(CELLS_FILE);
        c.write(&file).unwrap();
        assert_eq!(CellCounts::read(&file).unwrap(), c);
        let coarse = c.coarsen(0.02).unwrap();
        assert_eq!(coarse.visits.len(), 2, "{coarse:?}");
        assert_eq!(coarse.visits[&(0, 0)], 2);
        assert!(c.coarsen(0.015).is_err());
        std::fs::write(&file, "env_steps,cell_m,ix,iy,visits\n3,0.01,0,0,1.5\n").unwrap();
        let e = CellCounts::read(&file).unwrap_err().to_string();
        assert!(e.contains("line 2"), "{e}");
    }
}
