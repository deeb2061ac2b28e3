//! diagnostics.csv: a header row, then one row per output time. The whole file is rewritten
//! atomically at each output time (it is small), so it is always complete.

use super::write_atomic;
use crate::error::Result;
use std::path::PathBuf;

pub struct CsvSeries {
    path: PathBuf,
    text: String,
}

impl CsvSeries {
    pub fn new(path: PathBuf, header: &[String]) -> CsvSeries {
        CsvSeries {
            path,
            text: header.join(",") + "\n",
        }
    }

    /// A series that goes on from `text` (a header and rows, each ending in a newline),
    /// as a resumed run continues its diagnostics.csv.
    pub fn with_text(path: PathBuf, text: String) -> CsvSeries {
        CsvSeries { path, text }
    }

    pub fn push(&mut self, row: &[f64]) -> Result<()> {
        let cells: Vec<String> = row.iter().map(|v| format!("{v:.9e}")).collect();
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
