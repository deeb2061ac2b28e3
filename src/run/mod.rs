//! Running a scene: the backend loop, output times, and the output directory.
//!
//! A run's directory holds `eisph-run.json` (the case as run, the backend, and a status of
//! running, complete or failed), `diagnostics.csv`, `particles_NNNN.vtp` with
//! `particles.pvd`, and `pressure_NNNN.png` / `salinity_NNNN.png`. A run refuses a directory
//! that holds a different earlier run (or files that are no run at all) unless forced.
//! When the directory holds an earlier run, the new run is written beside it (`DIR.new`)
//! and replaces it only once it completes, so a failing run never destroys results already
//! written.
//!
//! Here the public types and the entry points (`prepare`, `run`, `resume`); `directory`
//! protects a run's directory (its lock, the place a run writes, the move of a complete
//! run into place), `manifest` reads and writes `eisph-run.json`, `drive` is the run's
//! loop between its output times, `outputs` what is written at an output time, and
//! `resume` reads a run and its checkpoint back (`prepare_resume`).

pub mod backend;
mod directory;
mod drive;
mod manifest;
mod outputs;
mod resume;

pub use crate::backend::{before, Backend};
pub use directory::{claim_output, DirLock};
pub use manifest::completed;
pub use resume::prepare_resume;

use crate::case::Case;
use crate::error::{Error, Result};
use crate::scene::Scene;
use std::path::{Path, PathBuf};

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
    let mut scene = Scene::from_case(case)?;
    crate::limits::check_fixed(&scene)?;
    if let Some(note) = crate::limits::lag_note(&scene) {
        scene.add_note(note);
    }
    Ok(scene)
}

/// Settles a seeded scene before its run where the case asks (`numerics.settle`, on the
/// CPU path whichever path runs it), the settling's account added to the scene's notes.
pub fn settled(case: &Case, scene: Scene) -> Result<Scene> {
    let Some(s) = case.numerics.settle else {
        return Ok(scene);
    };
    let (mut scene, done) = crate::cpu::settle::settle(scene, &s)?;
    scene.add_note(done.describe(&s));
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

/// What the progress callback answers after each batch of steps: go on, or stop the run
/// there (its outputs and its last checkpoint are kept, and `resume` goes on from it).
pub type Flow = std::ops::ControlFlow<()>;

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

/// Maps an I/O error to the crate's, saying what failed.
fn io_err(what: String) -> impl FnOnce(std::io::Error) -> Error {
    move |e| Error::Io { what, source: e }
}

/// Runs a prepared scene on a backend, writing into `dir`.
pub fn run(
    case: &Case,
    backend: &mut dyn Backend,
    dir: &Path,
    force: bool,
    progress: &mut dyn FnMut(Progress) -> Flow,
) -> Result<Summary> {
    let case_json = serde_json::to_value(case)
        .expect("a case serialises")
        .to_string();
    let _lock = DirLock::take(dir)?;
    let target = claim_output(dir, &case_json, force)?;
    std::fs::create_dir_all(&target)
        .map_err(io_err(format!("cannot create {}", target.display())))?;
    drive::drive(case, backend, dir, &target, progress, None)
}

/// Goes on with a prepared resumable run on a backend made from its scene, in its own
/// directory; a run that was being written beside an earlier one (`DIR.new`, its manifest
/// naming `DIR` in `replaces`) replaces that one when it completes.
pub fn resume(
    r: &Resumable,
    backend: &mut dyn Backend,
    progress: &mut dyn FnMut(Progress) -> Flow,
) -> Result<Summary> {
    let target = &r.dir;
    let dir = r.replaces.clone().unwrap_or_else(|| target.clone());
    let _lock = DirLock::take(&dir)?;
    drive::drive(
        &r.case,
        backend,
        &dir,
        target,
        progress,
        Some(r.resume.clone()),
    )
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
