//! `eisph plot`: one column of several runs' diagnostics.csv against another, as curves of
//! one PNG (the upconing apex of the four sink methods against time, say). The axes are
//! labelled from the column names ("apex_height_m" reads "apex height (m)"), the legend
//! names each run (its directory, or a CSV file's name), and the title is the name of the
//! case the runs ran (from their eisph-run.json), when they say. Either axis may be drawn on
//! a log scale (`--log-x`, `--log-y`): the values are then drawn as their log10, the axis
//! says so, and points at or under zero are left out. A curve of a dozen points or fewer
//! (a table of runs rather than a time series) is drawn with markers.

use crate::error::{Error, Result};
use crate::output::png;
use std::path::{Path, PathBuf};

/// Okabe and Ito's colours, told apart with any colour vision.
const COLOURS: [[u8; 3]; 7] = [
    [0, 114, 178],
    [213, 94, 0],
    [0, 158, 115],
    [204, 121, 167],
    [230, 159, 0],
    [86, 180, 233],
    [0, 0, 0],
];

/// The diagnostics file of a run directory, or the file itself.
fn csv_of(p: &Path) -> PathBuf {
    if p.is_dir() {
        p.join("diagnostics.csv")
    } else {
        p.to_path_buf()
    }
}

/// The units a column name may end with (its tokens split at '_'), longest first.
const UNITS: [(&[&str], &str); 6] = [
    (&["m2", "s"], "m\u{b2}/s"),
    (&["m", "s"], "m/s"),
    (&["m2"], "m\u{b2}"),
    (&["m"], "m"),
    (&["s"], "s"),
    (&["pa"], "Pa"),
];

/// A position qualifier at a column's end: "x0.25", "y0.1" or a number.
fn qualifier(tok: &str) -> bool {
    let num = |s: &str| !s.is_empty() && s.parse::<f64>().is_ok();
    num(tok) || ((tok.starts_with('x') || tok.starts_with('y')) && num(&tok[1..]))
}

/// An axis label for a diagnostics column: its words, where it is measured and its unit,
/// as in "apex height (m)", "max speed (m/s)", "pressure at (0.05, 0.025) m (Pa)",
/// "water table at x = 0.25 m (m)". A name it cannot read is given as it is.
pub fn axis_label(column: &str) -> String {
    let toks: Vec<&str> = column.split('_').collect();
    if toks.iter().any(|t| t.is_empty()) {
        return column.to_string();
    }
    let mut end = toks.len();
    while end > 1 && qualifier(toks[end - 1]) {
        end -= 1;
    }
    let quals = &toks[end..];
    let mut name_end = end;
    let mut unit = "";
    for (pat, u) in UNITS {
        if end > pat.len() && toks[end - pat.len()..end] == *pat {
            name_end = end - pat.len();
            unit = u;
            break;
        }
    }
    let words = toks[..name_end].join(" ");
    let words = match words.as_str() {
        "dt" => "time step".to_string(),
        "max speed" => "maximum speed".to_string(),
        _ => words,
    };
    let at = match quals {
        [] => String::new(),
        [a, b] if !qualifier_xy(a) && !qualifier_xy(b) => format!(" at ({a}, {b}) m"),
        [q] if qualifier_xy(q) => format!(" at {} = {} m", &q[..1], &q[1..]),
        qs => format!(" {}", qs.join(" ")),
    };
    if unit.is_empty() {
        format!("{words}{at}")
    } else {
        format!("{words}{at} ({unit})")
    }
}

fn qualifier_xy(tok: &str) -> bool {
    tok.starts_with('x') || tok.starts_with('y')
}

/// The case name a run's manifest gives, if `dir` holds one.
fn case_name(dir: &Path) -> Option<String> {
    let text = std::fs::read_to_string(dir.join("eisph-run.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    let name = v.get("case")?.get("name")?.as_str()?.trim().to_string();
    (!name.is_empty()).then_some(name)
}

/// The columns a plot draws, and which of its axes are on a log scale.
#[derive(Debug, Clone, Copy)]
pub struct Axes<'a> {
    pub x: &'a str,
    pub y: &'a str,
    /// [x, y]: drawn as log10.
    pub log: [bool; 2],
}

/// A curve of this many points or fewer is drawn with markers.
const MARKED_POINTS: usize = 12;

/// The points as drawn: each log axis's value as its log10, points with a value at or
/// under zero there left out.
pub fn scaled(points: &[(f64, f64)], log: [bool; 2]) -> Vec<(f64, f64)> {
    let axis = |v: f64, on: bool| match on {
        false => Some(v),
        true => (v > 0.0).then(|| v.log10()),
    };
    points
        .iter()
        .filter_map(|&(x, y)| Some((axis(x, log[0])?, axis(y, log[1])?)))
        .collect()
}

/// An axis's label, with its scale where it is a log one.
fn scaled_label(column: &str, log: bool) -> String {
    let label = axis_label(column);
    if log {
        format!("log10 of {label}")
    } else {
        label
    }
}

/// Plots column `y` against column `x` of each input (a run directory or a CSV), labelled by
/// the directory's name (a CSV other than diagnostics.csv by its own name), into `out`.
pub fn run(inputs: &[PathBuf], axes: Axes, out: &Path) -> Result<()> {
    let (x, y) = (axes.x, axes.y);
    if inputs.is_empty() {
        return Err(Error::Invalid {
            field: "inputs".into(),
            reason: "give at least one run directory or diagnostics.csv".into(),
        });
    }
    let mut labels = Vec::new();
    let mut curves = Vec::new();
    let mut cases: Vec<String> = Vec::new();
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
        let points: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r.len() > cx.max(cy))
            .map(|r| (r[cx], r[cy]))
            .collect();
        let drawn = scaled(&points, axes.log);
        if drawn.is_empty() && !points.is_empty() {
            return Err(Error::Invalid {
                field: if axes.log[1] { y } else { x }.to_string(),
                reason: format!(
                    "{} has no point with both values above zero for the log axis",
                    f.display()
                ),
            });
        }
        curves.push(drawn);
        let dir = if p.is_dir() {
            p.as_path()
        } else {
            p.parent().unwrap_or(p)
        };
        let own_name = !p.is_dir() && f.file_name().is_some_and(|n| n != "diagnostics.csv");
        let label = if own_name {
            f.file_stem().map(|n| n.to_string_lossy().into_owned())
        } else {
            dir.file_name().map(|n| n.to_string_lossy().into_owned())
        };
        labels.push(label.unwrap_or_else(|| p.display().to_string()));
        if let Some(name) = case_name(dir) {
            if !cases.contains(&name) {
                cases.push(name);
            }
        }
    }
    // runs of the same name in different places are told apart by their paths
    for k in 0..labels.len() {
        if labels.iter().filter(|l| **l == labels[k]).count() > 1 {
            let same: Vec<usize> = (0..labels.len())
                .filter(|&j| labels[j] == labels[k])
                .collect();
            for j in same {
                labels[j] = inputs[j].display().to_string();
            }
        }
    }
    let series: Vec<png::Series> = curves
        .into_iter()
        .zip(&labels)
        .enumerate()
        .map(|(k, (points, label))| png::Series {
            label,
            markers: points.len() <= MARKED_POINTS,
            points,
            colour: COLOURS[k % COLOURS.len()],
        })
        .collect();
    let title = if cases.len() <= 3 {
        cases.join(" / ")
    } else {
        String::new()
    };
    let (lx, ly) = (scaled_label(x, axes.log[0]), scaled_label(y, axes.log[1]));
    png::write_plot(out, &title, &lx, &ly, &series)
}

#[cfg(test)]
mod tests {
    use super::{axis_label, scaled};

    /// A log axis draws log10 of the values and leaves out those at or under zero; a linear
    /// one draws them as they are.
    #[test]
    fn log_axes_draw_the_powers_of_ten() {
        let pts = [(1.0, 1e-14), (10.0, 0.0), (100.0, 2e-3), (0.0, 1.0)];
        assert_eq!(scaled(&pts, [false, false]), pts.to_vec());
        let y = scaled(&pts, [false, true]);
        assert_eq!(y.len(), 3);
        assert!((y[0].1 + 14.0).abs() < 1e-12 && (y[1].1 - 2e-3f64.log10()).abs() < 1e-12);
        let xy = scaled(&pts, [true, true]);
        assert_eq!(xy.len(), 2);
        assert!((xy[1].0 - 2.0).abs() < 1e-12, "{xy:?}");
    }

    #[test]
    fn columns_read_as_axis_labels() {
        assert_eq!(axis_label("time_s"), "time (s)");
        assert_eq!(axis_label("apex_height_m"), "apex height (m)");
        assert_eq!(axis_label("max_speed_m_s"), "maximum speed (m/s)");
        assert_eq!(axis_label("fluid_volume_m2"), "fluid volume (m\u{b2})");
        assert_eq!(
            axis_label("sink_well_rate_m2_s"),
            "sink well rate (m\u{b2}/s)"
        );
        assert_eq!(
            axis_label("pressure_pa_0.05_0.025"),
            "pressure at (0.05, 0.025) m (Pa)"
        );
        assert_eq!(
            axis_label("water_table_m_x0.25"),
            "water table at x = 0.25 m (m)"
        );
        assert_eq!(
            axis_label("salt_max_x_m_y0.1"),
            "salt max x at y = 0.1 m (m)"
        );
        assert_eq!(axis_label("mean_u_m_s_3"), "mean u 3 (m/s)");
        assert_eq!(axis_label("dt_s"), "time step (s)");
        assert_eq!(axis_label("step"), "step");
        assert_eq!(axis_label("sink0_salinity"), "sink0 salinity");
        assert_eq!(axis_label("odd__name"), "odd__name");
    }
}
