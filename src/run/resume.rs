//! Reading a run back to resume it: its manifest, its checkpoint (checked against the
//! manifest's case and the end time), the scene rebuilt at the checkpoint, and
//! diagnostics.csv up to the checkpoint's output.

use super::directory::eisph_process;
use super::manifest::MANIFEST;
use super::{io_err, validate_overridden, Overrides, Restored, Resumable, Resume};
use crate::case::Case;
use crate::checkpoint::{resume_err, Checkpoint, SceneState};
use crate::diagnostics;
use crate::error::{Error, Result};
use crate::scene::Scene;
use std::path::{Path, PathBuf};

/// Reads the run in `dir` and its checkpoint, for `resume`: the run, and its scene and
/// sort state at the checkpoint. `end_time_s` extends (or shortens, not below the
/// checkpoint) the case's end time.
pub fn prepare_resume(dir: &Path, end_time_s: Option<f64>) -> Result<(Resumable, Restored)> {
    let v = read_manifest(dir)?;
    refuse_running(dir, &v)?;
    let mut case = read_case(
        dir,
        v.get("case")
            .ok_or_else(|| resume_err(dir, format!("{MANIFEST} holds no case")))?,
        MANIFEST,
    )?;
    let ck = Checkpoint::read(dir)?;
    check_same_case(dir, &case, &ck.case)?;
    if let Some(t) = end_time_s {
        case.run.end_time_s = t;
    }
    validate_overridden(
        &case,
        Overrides {
            end_time_s,
            dx_m: None,
        },
    )?;
    check_before_end(dir, &case, ck.scene.state.time, end_time_s.is_some())?;
    let scene = restore_scene(dir, &case, ck.scene)?;
    let (csv, (columns, note)) = diagnostics_to(dir, &scene, ck.output)?;
    let resumable = Resumable {
        case,
        dir: dir.to_path_buf(),
        resume: Resume {
            output: ck.output,
            steps: ck.steps,
            wall_s: ck.wall_s,
            frames: ck.frames,
            csv,
            columns,
        },
        backend: ck.backend,
        note,
        replaces: v
            .get("replaces")
            .and_then(|d| d.as_str())
            .map(PathBuf::from),
    };
    Ok((resumable, (scene, ck.sort)))
}

/// The manifest of the run in `dir`, as JSON.
fn read_manifest(dir: &Path) -> Result<serde_json::Value> {
    let manifest = std::fs::read_to_string(dir.join(MANIFEST)).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => resume_err(dir, format!("it holds no {MANIFEST}")),
        _ => Error::Io {
            what: format!("cannot read {}", dir.join(MANIFEST).display()),
            source: e,
        },
    })?;
    serde_json::from_str(&manifest)
        .map_err(|e| resume_err(dir, format!("{MANIFEST} is not JSON ({e})")))
}

/// Refuses a run whose manifest says it is running while its process, another eisph,
/// does.
fn refuse_running(dir: &Path, v: &serde_json::Value) -> Result<()> {
    let status = v.get("status").and_then(|s| s.as_str()).unwrap_or("");
    if status == "running" {
        if let Some(pid) = v.get("pid").and_then(|p| p.as_u64()) {
            let (eisph, exe) = eisph_process(pid);
            if pid != std::process::id() as u64 && eisph {
                return Err(resume_err(
                    dir,
                    format!(
                        "its manifest says it is running, and process {pid} ({}) is; stop \
                         that process first",
                        exe.map(|e| e.display().to_string()).unwrap_or_default()
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The case that `value` in the file `what` of the run in `dir` holds.
fn read_case(dir: &Path, value: &serde_json::Value, what: &str) -> Result<Case> {
    serde_json::from_value::<Case>(value.clone())
        .map_err(|e| resume_err(dir, format!("the case in {what} does not read ({e})")))
}

/// Refuses a checkpoint whose case `ck_case` is another than the manifest's `case` (the
/// end time aside).
fn check_same_case(dir: &Path, case: &Case, ck_case: &serde_json::Value) -> Result<()> {
    let strip = |c: &Case| {
        let mut c = c.clone();
        c.run.end_time_s = 0.0;
        serde_json::to_value(c).expect("a case serialises")
    };
    if strip(case) != strip(&read_case(dir, ck_case, crate::checkpoint::FILE)?) {
        return Err(resume_err(
            dir,
            format!(
                "its {} is of another case than its {MANIFEST}",
                crate::checkpoint::FILE
            ),
        ));
    }
    Ok(())
}

/// Refuses a checkpoint at time `time` that is at the case's end time or past it;
/// `extended`, whether the end time was given.
fn check_before_end(dir: &Path, case: &Case, time: f64, extended: bool) -> Result<()> {
    let every = case.run.output_every_s;
    if time >= case.run.end_time_s - 1e-9 * every {
        return Err(resume_err(
            dir,
            format!(
                "its checkpoint is at t = {} s and the end time is {} s{}",
                time,
                case.run.end_time_s,
                if extended {
                    ""
                } else {
                    "; give --end-time past it to go on"
                }
            ),
        ));
    }
    Ok(())
}

/// The case's scene at the checkpoint's state, checked against the fixed step's limits.
fn restore_scene(dir: &Path, case: &Case, state: SceneState) -> Result<Scene> {
    let mut scene = Scene::from_case(case)?;
    state
        .restore(&mut scene)
        .map_err(|r| resume_err(dir, format!("its checkpoint does not fit the case: {r}")))?;
    crate::limits::check_fixed(&scene)?;
    Ok(scene)
}

/// The columns a resumed diagnostics.csv keeps where they are not this program's
/// (`CsvSeries::with_text`), and the note that names how they differ.
type Columns = (Option<Vec<Option<usize>>>, Option<String>);

/// diagnostics.csv of the run in `dir` up to the checkpoint's output `output` (a row
/// written after it is written again), with its columns and the note on them.
fn diagnostics_to(dir: &Path, scene: &Scene, output: u64) -> Result<(String, Columns)> {
    let csv_path = dir.join("diagnostics.csv");
    let text = std::fs::read_to_string(&csv_path)
        .map_err(io_err(format!("cannot read {}", csv_path.display())))?;
    let header = diagnostics::header(scene);
    let mut lines = text.lines();
    let old: Vec<String> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(|c| c.to_string())
        .collect();
    let columns = kept_columns(&old, &header);
    let want = usize::try_from(output)
        .ok()
        .and_then(|k| k.checked_add(1))
        .ok_or_else(|| {
            resume_err(
                dir,
                format!("its checkpoint's output {output} is not a row"),
            )
        })?;
    let rows: Vec<&str> = lines.take(want).collect();
    if rows.len() != want {
        return Err(resume_err(
            dir,
            format!(
                "its diagnostics.csv has {} rows, and the checkpoint is at output {}",
                rows.len(),
                output
            ),
        ));
    }
    let mut csv = old.join(",") + "\n";
    for r in rows {
        csv.push_str(r);
        csv.push('\n');
    }
    Ok((csv, columns))
}

/// A run written by another version of this program keeps its columns `old`: the ones
/// this version (`header`) no longer writes go on as NaN, the new ones are left out.
fn kept_columns(old: &[String], header: &[String]) -> Columns {
    if old == header {
        return (None, None);
    }
    let map: Vec<Option<usize>> = old
        .iter()
        .map(|c| header.iter().position(|h| h == c))
        .collect();
    let gone: Vec<&str> = old
        .iter()
        .zip(&map)
        .filter(|(_, k)| k.is_none())
        .map(|(c, _)| c.as_str())
        .collect();
    let new: Vec<&str> = header
        .iter()
        .filter(|h| !old.contains(h))
        .map(|h| h.as_str())
        .collect();
    (
        Some(map),
        Some(format!(
            "diagnostics.csv keeps the columns it was written with: left out {new:?}, \
             written as NaN {gone:?}"
        )),
    )
}
