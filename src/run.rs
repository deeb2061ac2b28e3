//! Running a scene: the backend loop, output times, and the output directory.
//!
//! A run's directory holds `eisph-run.json` (the case as run, the backend, and a status of
//! running, complete or failed), `diagnostics.csv`, `particles_NNNN.vtp` with
//! `particles.pvd`, and `pressure_NNNN.png` / `salinity_NNNN.png`. A run refuses a directory
//! that holds a different earlier run (or files that are no run at all) unless forced.
//! When the directory holds an earlier run, the new run is written beside it (`DIR.new`)
//! and replaces it only once it completes, so a failing run never destroys results already
//! written.

pub use crate::backend::{before, Backend};
use crate::case::Case;
use crate::diagnostics;
use crate::error::{Error, Result};
use crate::output::{csv::CsvSeries, png, vtk, write_atomic};
use crate::scene::Scene;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Overrides from the command line.
#[derive(Debug, Clone, Copy, Default)]
pub struct Overrides {
    pub end_time_s: Option<f64>,
    pub dx_m: Option<f64>,
}

/// Loads, overrides and validates a case, and builds its scene. Nothing is written.
pub fn prepare(path: &Path, ov: Overrides) -> Result<(Case, Scene)> {
    let case = prepare_case(path, ov)?;
    let scene = seed(&case)?;
    Ok((case, scene))
}

/// Builds a validated case's scene and checks a fixed step against its limits.
pub fn seed(case: &Case) -> Result<Scene> {
    let scene = Scene::from_case(case)?;
    crate::limits::check_fixed(&scene)?;
    Ok(scene)
}

/// Loads, overrides and validates a case, without seeding it.
pub fn prepare_case(path: &Path, ov: Overrides) -> Result<Case> {
    let mut case = Case::load(path)?;
    if let Some(t) = ov.end_time_s {
        case.run.end_time_s = t;
    }
    if let Some(dx) = ov.dx_m {
        case.numerics.dx_m = dx;
    }
    validate_overridden(&case, ov)?;
    Ok(case)
}

/// Validates a case with the command line's overrides in it, an error in an overridden
/// field naming the option (`--end-time`, `--dx`) instead.
fn validate_overridden(case: &Case, ov: Overrides) -> Result<()> {
    case.validate().map_err(|e| match e {
        Error::Invalid { field, reason } => Error::Invalid {
            field: match field.as_str() {
                "run.end_time_s" if ov.end_time_s.is_some() => "--end-time".into(),
                "numerics.dx_m" if ov.dx_m.is_some() => "--dx".into(),
                _ => field,
            },
            reason,
        },
        e => e,
    })
}

/// What the progress callback is told after each batch of steps.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    pub time: f64,
    pub start: f64,
    pub end: f64,
    pub steps: u64,
    pub steps_per_s: f64,
    pub particles: usize,
}

/// Summary of a finished run.
#[derive(Debug, Clone)]
pub struct Summary {
    pub dir: PathBuf,
    pub steps: u64,
    pub wall_s: f64,
    pub particles: usize,
    pub backend: String,
}

const MANIFEST: &str = "eisph-run.json";

fn io_err(what: String) -> impl FnOnce(std::io::Error) -> Error {
    move |e| Error::Io { what, source: e }
}

/// The status, the case (as compact JSON; serde_json's float_roundtrip reads every number
/// back to the bits it was written from) and the backend of the run whose manifest `dir`
/// holds. The case is read as a case and written again, so that a run made before a field
/// with a default was added compares as the case with that default.
fn earlier_run(dir: &Path) -> Option<(String, String, String)> {
    let manifest = std::fs::read_to_string(dir.join(MANIFEST)).ok()?;
    let v = serde_json::from_str::<serde_json::Value>(&manifest).ok()?;
    let status = v.get("status")?.as_str()?.to_string();
    let backend = v.get("backend").and_then(|b| b.as_str()).unwrap_or("");
    let case = v.get("case")?;
    let case = serde_json::from_value::<Case>(case.clone())
        .ok()
        .and_then(|c| serde_json::to_value(c).ok())
        .map_or_else(|| case.to_string(), |c| c.to_string());
    Some((status, case, backend.to_string()))
}

/// The backend of the complete run of exactly this case that `dir` holds, if it holds
/// one (the sweep reuses it).
pub fn completed(dir: &Path, case: &Case) -> Option<String> {
    let case_json = serde_json::to_value(case)
        .expect("a case serialises")
        .to_string();
    match earlier_run(dir) {
        Some((status, c, backend)) if status == "complete" && c == case_json => Some(backend),
        _ => None,
    }
}

/// Whether process `pid` runs an eisph program (its program as Linux's /proc shows it),
/// and that program's path.
fn eisph_process(pid: u64) -> (bool, Option<PathBuf>) {
    let exe = std::fs::read_link(format!("/proc/{pid}/exe")).ok();
    let eisph = exe
        .as_ref()
        .and_then(|e| e.file_name())
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.starts_with("eisph"));
    (eisph, exe)
}

/// A lock on a run's output directory, `DIR.lock` beside it (a run writes into a staging
/// directory and renames it, so the lock cannot live inside): a second run or resume into
/// the directory is refused while the first runs. The file holds the owner's process id;
/// a lock whose process is gone or is no eisph (a killed run's) is stale and taken over.
/// Released when dropped.
pub struct DirLock {
    path: PathBuf,
}

impl DirLock {
    pub fn take(dir: &Path) -> Result<DirLock> {
        let mut name = dir.as_os_str().to_owned();
        name.push(".lock");
        let path = PathBuf::from(name);
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent)
                .map_err(io_err(format!("cannot create {}", parent.display())))?;
        }
        for _ in 0..2 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    use std::io::Write;
                    write!(f, "{}", std::process::id())
                        .map_err(io_err(format!("cannot write {}", path.display())))?;
                    return Ok(DirLock { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let owner = std::fs::read_to_string(&path)
                        .ok()
                        .and_then(|t| t.trim().parse::<u64>().ok());
                    if let Some(pid) = owner {
                        if pid != std::process::id() as u64 && eisph_process(pid).0 {
                            return Err(Error::OutputExists {
                                dir: dir.display().to_string(),
                                reason: format!(
                                    "another eisph (process {pid}) is writing to it now ({} \
                                     is its lock)",
                                    path.display()
                                ),
                            });
                        }
                    }
                    // stale: its process is gone
                    let _ = std::fs::remove_file(&path);
                }
                Err(e) => {
                    return Err(Error::Io {
                        what: format!("cannot create the lock {}", path.display()),
                        source: e,
                    })
                }
            }
        }
        Err(Error::OutputExists {
            dir: dir.display().to_string(),
            reason: format!("its lock {} could not be taken", path.display()),
        })
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Decides where a run writes: `dir` itself when it is new or empty, or a staging
/// directory beside it when it holds an earlier run that may be replaced.
pub fn claim_output(dir: &Path, case_json: &str, force: bool) -> Result<PathBuf> {
    if !dir.exists() {
        return Ok(dir.to_path_buf());
    }
    if !dir.is_dir() {
        // not a run that --force could replace
        return Err(Error::Invalid {
            field: "--out".into(),
            reason: format!("{} is a file, not a directory", dir.display()),
        });
    }
    let empty = std::fs::read_dir(dir)
        .map_err(io_err(format!("cannot read {}", dir.display())))?
        .next()
        .is_none();
    if empty {
        return Ok(dir.to_path_buf());
    }
    if !force {
        match earlier_run(dir).map(|(_, c, _)| c) {
            None => {
                return Err(Error::OutputExists {
                    dir: dir.display().to_string(),
                    reason: "it holds files that are not an eisph run".into(),
                })
            }
            Some(c) if c != case_json => {
                return Err(Error::OutputExists {
                    dir: dir.display().to_string(),
                    reason: "that run had a different case".into(),
                })
            }
            Some(_) => {}
        }
    }
    let mut staging = dir.as_os_str().to_owned();
    staging.push(".new");
    let staging = PathBuf::from(staging);
    if staging.exists() {
        std::fs::remove_dir_all(&staging)
            .map_err(io_err(format!("cannot clear {}", staging.display())))?;
    }
    Ok(staging)
}

/// The manifest of the run in `dir`; `replaces`, the run directory that a run written
/// beside it (`DIR.new`) replaces when it completes.
#[allow(clippy::too_many_arguments)]
fn write_manifest(
    dir: &Path,
    case: &Case,
    backend: &str,
    status: &str,
    message: &str,
    steps: u64,
    wall: f64,
    replaces: Option<&Path>,
) -> Result<()> {
    let mut v = serde_json::json!({
        "program": concat!("eisph ", env!("CARGO_PKG_VERSION")),
        "status": status,
        "pid": std::process::id(),
        "message": message,
        "backend": backend,
        "steps": steps,
        "wall_s": wall,
        "case": serde_json::to_value(case).expect("a case serialises"),
    });
    if let Some(d) = replaces {
        v["replaces"] = serde_json::json!(d.display().to_string());
    }
    write_atomic(
        &dir.join(MANIFEST),
        serde_json::to_string_pretty(&v).expect("json").as_bytes(),
    )
}

/// Runs a prepared scene on a backend, writing into `dir`.
pub fn run(
    case: &Case,
    backend: &mut dyn Backend,
    dir: &Path,
    force: bool,
    progress: &mut dyn FnMut(Progress),
) -> Result<Summary> {
    let case_json = serde_json::to_value(case)
        .expect("a case serialises")
        .to_string();
    let _lock = DirLock::take(dir)?;
    let target = claim_output(dir, &case_json, force)?;
    std::fs::create_dir_all(&target)
        .map_err(io_err(format!("cannot create {}", target.display())))?;
    drive(case, backend, dir, &target, progress, None)
}

/// Runs into `target` (the run's directory `dir`, or the staging directory beside it) and
/// puts the complete run in place: the manifest's status, and `target` moved to `dir`.
fn drive(
    case: &Case,
    backend: &mut dyn Backend,
    dir: &Path,
    target: &Path,
    progress: &mut dyn FnMut(Progress),
    resume: Option<Resume>,
) -> Result<Summary> {
    let name = backend.name();
    let (steps0, wall0) = resume.as_ref().map_or((0, 0.0), |r| (r.steps, r.wall_s));
    let replaces = (target != dir).then_some(dir);
    write_manifest(target, case, &name, "running", "", steps0, wall0, replaces)?;
    let t0 = Instant::now();
    let result = run_into(case, backend, target, progress, t0, resume);
    let wall = t0.elapsed().as_secs_f64();
    match result {
        Ok((steps, particles)) => {
            write_manifest(
                target,
                case,
                &name,
                "complete",
                "",
                steps0 + steps,
                wall0 + wall,
                replaces,
            )?;
            if target != dir {
                let mut old = dir.as_os_str().to_owned();
                old.push(".old");
                let old = PathBuf::from(old);
                if old.exists() {
                    std::fs::remove_dir_all(&old)
                        .map_err(io_err(format!("cannot clear {}", old.display())))?;
                }
                if dir.exists() {
                    std::fs::rename(dir, &old)
                        .map_err(io_err(format!("cannot move {} aside", dir.display())))?;
                }
                std::fs::rename(target, dir).map_err(io_err(format!(
                    "cannot move the new run into {}",
                    dir.display()
                )))?;
                if old.exists() {
                    std::fs::remove_dir_all(&old)
                        .map_err(io_err(format!("cannot remove {}", old.display())))?;
                }
            }
            Ok(Summary {
                dir: dir.to_path_buf(),
                steps,
                wall_s: wall,
                particles,
                backend: name,
            })
        }
        Err(e) => {
            let msg = if target != dir {
                format!(
                    "{e} (the earlier run in {} is untouched; this run's partial output is in {})",
                    dir.display(),
                    target.display()
                )
            } else {
                e.to_string()
            };
            // the steps it took: a blow-up names its step (counted from the run's start)
            let steps = match &e {
                Error::Unstable { step, .. } => (*step).max(steps0),
                _ => steps0,
            };
            write_manifest(
                target,
                case,
                &name,
                "failed",
                &msg,
                steps,
                wall0 + wall,
                replaces,
            )?;
            Err(match e {
                Error::Unstable { time, step, reason } => Error::Unstable {
                    time,
                    step,
                    reason: if target != dir {
                        format!("{reason}; the earlier run in {} is untouched, this run's partial output is in {}", dir.display(), target.display())
                    } else {
                        reason
                    },
                },
                e => e,
            })
        }
    }
}

/// Where a resumed run picks up: the output its checkpoint was written at, the steps and
/// wall time before it, the .pvd series and diagnostics.csv up to that output.
#[derive(Debug, Clone)]
pub struct Resume {
    pub output: u64,
    pub steps: u64,
    pub wall_s: f64,
    pub frames: Vec<(f64, String)>,
    pub csv: String,
    /// diagnostics.csv's columns where they are not this program's (`CsvSeries::with_text`).
    pub columns: Option<Vec<Option<usize>>>,
}

/// A run to resume, read from its directory: the case (with the end time asked for) and
/// where it picks up (`prepare_resume` hands its scene and sort state beside it, for the
/// backend to take).
pub struct Resumable {
    pub case: Case,
    pub dir: PathBuf,
    pub resume: Resume,
    /// The backend the checkpoint was written on.
    pub backend: String,
    /// What the resume does differently from the run, to tell the user.
    pub note: Option<String>,
    /// The run directory this one replaces when it completes (a run written beside an
    /// earlier one, `DIR.new`).
    pub replaces: Option<PathBuf>,
}

/// A checkpoint's scene and the CPU path's sort state, for the backend a resume runs on.
pub type Restored = (Scene, Option<crate::backend::SortState>);

/// Reads the run in `dir` and its checkpoint, for `resume`: the run, and its scene and
/// sort state at the checkpoint. `end_time_s` extends (or shortens, not below the
/// checkpoint) the case's end time.
pub fn prepare_resume(dir: &Path, end_time_s: Option<f64>) -> Result<(Resumable, Restored)> {
    use crate::checkpoint::{resume_err, Checkpoint};
    let manifest = std::fs::read_to_string(dir.join(MANIFEST)).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => resume_err(dir, format!("it holds no {MANIFEST}")),
        _ => Error::Io {
            what: format!("cannot read {}", dir.join(MANIFEST).display()),
            source: e,
        },
    })?;
    let v: serde_json::Value = serde_json::from_str(&manifest)
        .map_err(|e| resume_err(dir, format!("{MANIFEST} is not JSON ({e})")))?;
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
    let as_case = |value: &serde_json::Value, what: &str| {
        serde_json::from_value::<Case>(value.clone())
            .map_err(|e| resume_err(dir, format!("the case in {what} does not read ({e})")))
    };
    let mut case = as_case(
        v.get("case")
            .ok_or_else(|| resume_err(dir, format!("{MANIFEST} holds no case")))?,
        MANIFEST,
    )?;
    let ck = Checkpoint::read(dir)?;
    let same = |a: &Case, b: &Case| {
        let strip = |c: &Case| {
            let mut c = c.clone();
            c.run.end_time_s = 0.0;
            serde_json::to_value(c).expect("a case serialises")
        };
        strip(a) == strip(b)
    };
    if !same(&case, &as_case(&ck.case, crate::checkpoint::FILE)?) {
        return Err(resume_err(
            dir,
            format!(
                "its {} is of another case than its {MANIFEST}",
                crate::checkpoint::FILE
            ),
        ));
    }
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
    let every = case.run.output_every_s;
    if ck.scene.state.time >= case.run.end_time_s - 1e-9 * every {
        return Err(resume_err(
            dir,
            format!(
                "its checkpoint is at t = {} s and the end time is {} s{}",
                ck.scene.state.time,
                case.run.end_time_s,
                if end_time_s.is_some() {
                    ""
                } else {
                    "; give --end-time past it to go on"
                }
            ),
        ));
    }
    let mut scene = Scene::from_case(&case)?;
    ck.scene
        .restore(&mut scene)
        .map_err(|r| resume_err(dir, format!("its checkpoint does not fit the case: {r}")))?;
    crate::limits::check_fixed(&scene)?;
    // diagnostics.csv up to the checkpoint's output (a row written after it is written
    // again)
    let csv_path = dir.join("diagnostics.csv");
    let text = std::fs::read_to_string(&csv_path)
        .map_err(io_err(format!("cannot read {}", csv_path.display())))?;
    let header = diagnostics::header(&scene);
    let mut lines = text.lines();
    let old: Vec<String> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(|c| c.to_string())
        .collect();
    // a run written by another version of this program keeps its columns: the ones this
    // version no longer writes go on as NaN, the new ones are left out
    let (columns, note) = if old == header {
        (None, None)
    } else {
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
    };
    let want = usize::try_from(ck.output)
        .ok()
        .and_then(|k| k.checked_add(1))
        .ok_or_else(|| {
            resume_err(
                dir,
                format!("its checkpoint's output {} is not a row", ck.output),
            )
        })?;
    let rows: Vec<&str> = lines.take(want).collect();
    if rows.len() != want {
        return Err(resume_err(
            dir,
            format!(
                "its diagnostics.csv has {} rows, and the checkpoint is at output {}",
                rows.len(),
                ck.output
            ),
        ));
    }
    let mut csv = old.join(",") + "\n";
    for r in rows {
        csv.push_str(r);
        csv.push('\n');
    }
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

/// Goes on with a prepared resumable run on a backend made from its scene, in its own
/// directory; a run that was being written beside an earlier one (`DIR.new`, its manifest
/// naming `DIR` in `replaces`) replaces that one when it completes.
pub fn resume(
    r: &Resumable,
    backend: &mut dyn Backend,
    progress: &mut dyn FnMut(Progress),
) -> Result<Summary> {
    let target = &r.dir;
    let dir = r.replaces.clone().unwrap_or_else(|| target.clone());
    let _lock = DirLock::take(&dir)?;
    drive(
        &r.case,
        backend,
        &dir,
        target,
        progress,
        Some(r.resume.clone()),
    )
}

/// The output loop: writes the outputs (and a checkpoint) at each output time and
/// advances between them; returns the steps this call took and the fluid particles at
/// the end. A resumed run starts past the output its checkpoint holds.
fn run_into(
    case: &Case,
    backend: &mut dyn Backend,
    dir: &Path,
    progress: &mut dyn FnMut(Progress),
    t0: Instant,
    resume: Option<Resume>,
) -> Result<(u64, usize)> {
    let (start, end, every) = (
        case.run.start_time_s,
        case.run.end_time_s,
        case.run.output_every_s,
    );
    let csv_path = dir.join("diagnostics.csv");
    let (mut csv, mut frames, mut k, steps0, wall0, mut written) = match resume {
        None => {
            let header = diagnostics::header(backend.scene()?);
            (
                CsvSeries::new(csv_path, &header),
                Vec::new(),
                0,
                0,
                0.0,
                false,
            )
        }
        Some(r) => (
            CsvSeries::with_text(csv_path, r.csv, r.columns),
            r.frames,
            r.output,
            r.steps,
            r.wall_s,
            true,
        ),
    };
    let mut steps = 0u64;
    let outputs = ((end - start) / every - 1e-9).ceil().max(0.0) as u64;
    // the output time slot, start + slot every: the file index k but where a resumed run
    // ended off the grid (at an end time that was no multiple of the interval), which the
    // next slot follows (a fixed step lands up to a step past its slot)
    let mut slot = if written {
        (((backend.time() - start) / every) + 1e-6).floor().max(0.0) as u64
    } else {
        0
    };
    let mut particles;
    let name = backend.name();
    loop {
        // the sort's state is copied only for a checkpoint this output writes
        let sort = if case.outputs.checkpoint && !written {
            backend.sort_state()
        } else {
            None
        };
        let scene = backend.scene()?;
        particles = scene.fluid_count();
        if !written {
            write_outputs(case, dir, scene, k, &mut csv, &mut frames)?;
            screens_submerged(case, scene)?;
            if case.outputs.checkpoint {
                crate::checkpoint::Checkpoint::of(
                    case,
                    &name,
                    k,
                    steps0 + steps,
                    wall0 + t0.elapsed().as_secs_f64(),
                    &frames,
                    scene,
                    sort,
                )
                .write(dir)?;
            }
        }
        written = false;
        // the last output is the one at the end time (counted, not compared with the
        // clock, which the GPU keeps in f32 batches)
        if slot >= outputs || backend.time() >= end - 1e-9 * every {
            break;
        }
        k += 1;
        slot += 1;
        let next = (start + slot as f64 * every).min(end);
        while backend.time() < next - 1e-9 * every {
            // a fixed step may overshoot `next`: the output is then written at the first
            // step past it
            // steps end at the sinks' rate changes, so each step has one rate
            let t = backend.time();
            let stop = case
                .sinks
                .iter()
                .map(|s| s.next_change(t + 1e-9 * t.abs().max(1.0)))
                .fold(next, f64::min);
            let n = backend.advance(stop, 200)?;
            if n == 0 {
                // within round-off of the output time (the GPU clock is f32)
                break;
            }
            steps += n;
            let wall = t0.elapsed().as_secs_f64();
            progress(Progress {
                time: backend.time(),
                start,
                end,
                steps,
                steps_per_s: steps as f64 / wall.max(1e-9),
                particles,
            });
        }
    }
    Ok((steps, particles))
}

/// The outputs at output time k: a row of diagnostics.csv, the VTK file and the .pvd
/// series, the pictures.
fn write_outputs(
    case: &Case,
    dir: &Path,
    scene: &Scene,
    k: u64,
    csv: &mut CsvSeries,
    frames: &mut Vec<(f64, String)>,
) -> Result<()> {
    csv.push(&diagnostics::row(scene))?;
    if case.outputs.vtk {
        let f = format!("particles_{k:04}.vtp");
        vtk::write_vtp(&dir.join(&f), scene)?;
        frames.push((scene.state.time, f));
        vtk::write_pvd(&dir.join("particles.pvd"), frames)?;
    }
    if case.outputs.png {
        let w = case.outputs.png_width_px;
        png::write_pressure(&dir.join(format!("pressure_{k:04}.png")), scene, w)?;
        png::write_salinity(&dir.join(format!("salinity_{k:04}.png")), scene, w)?;
    }
    Ok(())
}

/// At each output, after it is written: a well screen's step limits assume it under water
/// (the porous water-table limit leaves it out, and a surfaced screen would need that limit
/// at its own K, 1/f times the medium's), so a water table fallen into a screen stops the
/// run, naming it.
fn screens_submerged(case: &Case, scene: &crate::Scene) -> Result<()> {
    for (k, m) in scene.materials.screens() {
        let sk = &case.sinks[k];
        let table = diagnostics::water_table(scene, sk.point[0]);
        if table < m.bbox[3] {
            return Err(Error::Unstable {
                time: scene.state.time,
                step: scene.state.step,
                reason: format!(
                    "the water table at sinks[{k}] ('{}') fell to {table:.4} m, into its well \
                     screen (top {:.4} m), whose step limits assume it under water; place the \
                     screen deeper or make it shorter",
                    sk.name, m.bbox[3]
                ),
            });
        }
    }
    Ok(())
}
