//! `eisph plot`: one column of several runs' diagnostics.csv against another, as curves of
//! one PNG (the upconing apex of the four sink methods against time, say).

use crate::error::{Error, Result};
use crate::output::png;
use std::path::{Path, PathBuf};

const COLOURS: [[u8; 3]; 6] = [
    [200, 30, 30],
    [30, 30, 200],
    [20, 140, 40],
    [200, 120, 0],
    [130, 30, 160],
    [0, 150, 160],
];

/// The diagnostics file of a run directory, or the file itself.
fn csv_of(p: &Path) -> PathBuf {
    if p.is_dir() {
        p.join("diagnostics.csv")
    } else {
        p.to_path_buf()
    }
}

/// Plots column `y` against column `x` of each input (a run directory or a CSV), labelled by
/// the directory's name, into `out`.
pub fn run(inputs: &[PathBuf], x: &str, y: &str, out: &Path) -> Result<()> {
    if inputs.is_empty() {
        return Err(Error::Invalid {
            field: "inputs".into(),
            reason: "give at least one run directory or diagnostics.csv".into(),
        });
    }
    let mut labels = Vec::new();
    let mut curves = Vec::new();
    for p in inputs {
        let f = csv_of(p);
        let (header, rows) = crate::output::csv::read(&f).map_err(|e| Error::Io {
            what: format!("cannot read {}", f.display()),
            source: e,
        })?;
        let col = |name: &str| {
            header
                .iter()
                .position(|h| h == name)
                .ok_or_else(|| Error::Invalid {
                    field: name.to_string(),
                    reason: format!("{} has no column {name}", f.display()),
                })
        };
        let (cx, cy) = (col(x)?, col(y)?);
        curves.push(
            rows.iter()
                .filter(|r| r.len() > cx.max(cy))
                .map(|r| (r[cx], r[cy]))
                .collect::<Vec<_>>(),
        );
        let dir = if p.is_dir() {
            p.as_path()
        } else {
            p.parent().unwrap_or(p)
        };
        labels.push(
            dir.file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| p.display().to_string()),
        );
    }
    let series: Vec<png::Series> = curves
        .into_iter()
        .zip(&labels)
        .enumerate()
        .map(|(k, (points, label))| png::Series {
            label,
            points,
            colour: COLOURS[k % COLOURS.len()],
            markers: false,
        })
        .collect();
    png::write_plot(out, &format!("{y} against {x}"), x, y, &series)
}
