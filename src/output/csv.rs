//! diagnostics.csv: a header row, then one row per output time. The whole file is rewritten
//! atomically at each output time (it is small), so it is always complete.

use super::write_atomic;
use crate::error::Result;
use std::path::PathBuf;

pub struct CsvSeries {
    path: PathBuf,
    text: String,
    /// For a series that keeps another program's columns (a resumed run's): each of its
    /// columns' index in the rows pushed, or None for a column they lack (written NaN).
    columns: Option<Vec<Option<usize>>>,
}

impl CsvSeries {
    pub fn new(path: PathBuf, header: &[String]) -> CsvSeries {
        CsvSeries {
            path,
            text: header.join(",") + "\n",
            columns: None,
        }
    }

    /// A series that goes on from `text` (a header and rows, each ending in a newline),
    /// as a resumed run continues its diagnostics.csv; `columns` maps its columns to those
    /// of the rows pushed where the two differ (`CsvSeries::columns`).
    pub fn with_text(
        path: PathBuf,
        text: String,
        columns: Option<Vec<Option<usize>>>,
    ) -> CsvSeries {
        CsvSeries {
            path,
            text,
            columns,
        }
    }

    pub fn push(&mut self, row: &[f64]) -> Result<()> {
        let cells: Vec<String> = match &self.columns {
            None => row.iter().map(|v| format!("{v:.9e}")).collect(),
            Some(map) => map
                .iter()
                .map(|k| format!("{:.9e}", k.map_or(f64::NAN, |k| row[k])))
                .collect(),
        };
        self.text.push_str(&cells.join(","));
        self.text.push('\n');
        write_atomic(&self.path, self.text.as_bytes())
    }
}

/// Reads a CSV written by `CsvSeries` back: (header, rows).
pub fn read(path: &std::path::Path) -> std::io::Result<(Vec<String>, Vec<Vec<f64>>)> {
    let text = std::fs::read_to_string(path)?;
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(|s| s.to_string())
        .collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse::<f64>().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    Ok((header, rows))
}
