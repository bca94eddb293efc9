//! A metrics CSV file (`eval.csv`, `episodes.csv`) read back by column
//! name: what `waymaker compare --from` plots from committed results, which
//! keep the CSV files of a run and not its JSONL twins.

use std::path::{Path, PathBuf};

use waymaker::{Error, Result};

/// The rows of a CSV file written by [`MetricsLog`](super::MetricsLog), with
/// its header. Cells are not quoted (records hold numbers and booleans).
///
/// ```
/// use waymaker_experiment::CsvTable;
/// let t = CsvTable::parse("eval.csv", "env_steps,success\n0,false\n5000,true\n").unwrap();
/// assert_eq!(t.len(), 2);
/// assert_eq!(t.numbers("env_steps").unwrap(), vec![0.0, 5000.0]);
/// assert_eq!(t.numbers("success").unwrap(), vec![0.0, 1.0]);
/// assert!(t.numbers("reward").is_err());
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct CsvTable {
    path: PathBuf,
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl CsvTable {
    /// Reads `path`; a missing or empty file is an error naming it.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::parse(path, &text)
    }

    /// Parses `text` as the contents of `path` (named in errors). Every row
    /// must have as many cells as the header.
    pub fn parse(path: impl Into<PathBuf>, text: &str) -> Result<Self> {
        let path = path.into();
        let mut lines = text.lines();
        let header: Vec<String> = match lines.next() {
            Some(h) if !h.trim().is_empty() => h.split(',').map(|s| s.trim().to_string()).collect(),
            _ => {
                return Err(Error::model(
                    path.display().to_string(),
                    "line 1",
                    "expected a header row of column names",
                ))
            }
        };
        let mut rows = Vec::new();
        for (i, line) in lines.enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let cells: Vec<String> = line.split(',').map(|s| s.trim().to_string()).collect();
            if cells.len() != header.len() {
                return Err(Error::model(
                    path.display().to_string(),
                    format!("line {}", i + 2),
                    format!(
                        "expected {} cells as in the header, found {}",
                        header.len(),
                        cells.len()
                    ),
                ));
            }
            rows.push(cells);
        }
        Ok(Self { path, header, rows })
    }

    /// The file it was read from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Rows (the header not counted).
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether the file has no rows.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Each row as `(column, cell)` pairs in the header's order.
    pub fn rows(&self) -> impl Iterator<Item = impl Iterator<Item = (&str, &str)>> {
        self.rows.iter().map(|row| {
            self.header
                .iter()
                .map(String::as_str)
                .zip(row.iter().map(String::as_str))
        })
    }

    /// Whether the file has a column `name`.
    pub fn has_column(&self, name: &str) -> bool {
        self.header.iter().any(|h| h == name)
    }

    /// The values of column `name`, one per row: numbers as they are,
    /// `true`/`false` as 1 and 0, an empty cell as NaN (a statistic that a
    /// row does not have yet). A missing column or any other cell is an
    /// error naming the file, the column and the line.
    pub fn numbers(&self, name: &str) -> Result<Vec<f64>> {
        let file = || self.path.display().to_string();
        let col = self.header.iter().position(|h| h == name).ok_or_else(|| {
            Error::model(
                file(),
                format!("column `{name}`"),
                "no such column in the header",
            )
        })?;
        self.rows
            .iter()
            .enumerate()
            .map(|(i, row)| match row[col].as_str() {
                "" => Ok(f64::NAN),
                "true" => Ok(1.0),
                "false" => Ok(0.0),
                cell => cell.parse::<f64>().map_err(|_| {
                    Error::model(
                        file(),
                        format!("line {}, column `{name}`", i + 2),
                        format!("expected a number or true/false, found `{cell}`"),
                    )
                }),
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ragged_rows_and_bad_cells_name_the_line_and_column() {
        let e = CsvTable::parse("e.csv", "a,b\n1,2\n3\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("e.csv") && e.contains("line 3"), "{e}");
        let t = CsvTable::parse("e.csv", "a,b\n1,x\n,2\n").unwrap();
        let e = t.numbers("b").unwrap_err().to_string();
        assert!(
            e.contains("line 2") && e.contains("`b`") && e.contains("`x`"),
            "{e}"
        );
        assert!(t.numbers("a").unwrap()[1].is_nan());
        assert!(CsvTable::parse("e.csv", "").is_err());
    }
}
