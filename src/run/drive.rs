//! A run's drive: the manifest around the run, the output loop and the steps between its
//! output times, and what a failed run leaves behind.

use super::directory::replace_earlier;
use super::manifest::Manifest;
use super::outputs::Outputs;
use super::{Backend, Flow, Progress, Resume, Summary};
use crate::case::Case;
use crate::error::{Error, Result};
use std::path::Path;
use std::time::Instant;

/// Runs into `target` (the run's directory `dir`, or the staging directory beside it) and
/// puts the complete run in place: the manifest's status, and `target` moved to `dir`.
pub(super) fn drive(
    case: &Case,
    backend: &mut dyn Backend,
    dir: &Path,
    target: &Path,
    progress: &mut dyn FnMut(Progress) -> Flow,
    resume: Option<Resume>,
) -> Result<Summary> {
    let name = backend.name();
    let (steps0, wall0) = resume.as_ref().map_or((0, 0.0), |r| (r.steps, r.wall_s));
    let manifest = Manifest {
        dir: target,
        case,
        backend: &name,
        replaces: (target != dir).then_some(dir),
    };
    manifest.write("running", "", steps0, wall0)?;
    let t0 = Instant::now();
    let result = run_into(case, backend, target, &name, progress, t0, resume);
    let wall = t0.elapsed().as_secs_f64();
    match result {
        Ok((steps, particles)) => {
            manifest.write("complete", "", steps0 + steps, wall0 + wall)?;
            if target != dir {
                replace_earlier(dir, target)?;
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
            let msg = failure_message(&e, dir, target);
            let status = match e {
                Error::Stopped { .. } => "stopped",
                _ => "failed",
            };
            manifest.write(status, &msg, steps_at_failure(&e, steps0), wall0 + wall)?;
            Err(naming_earlier_run(e, dir, target))
        }
    }
}

/// The failed run's message in its manifest: the error, and where a run written beside
/// an earlier one leaves both.
fn failure_message(e: &Error, dir: &Path, target: &Path) -> String {
    if target != dir {
        format!(
            "{e} (the earlier run in {} is untouched; this run's partial output is in {})",
            dir.display(),
            target.display()
        )
    } else {
        e.to_string()
    }
}

/// The steps a failed run took, `steps0` before this call: a blow-up names its step
/// (counted from the run's start).
fn steps_at_failure(e: &Error, steps0: u64) -> u64 {
    match e {
        Error::Unstable { step, .. } => (*step).max(steps0),
        _ => steps0,
    }
}

/// The error a failed run returns: a blow-up of a run written beside an earlier one says
/// that the earlier one is untouched and where this one's partial output is.
fn naming_earlier_run(e: Error, dir: &Path, target: &Path) -> Error {
    match e {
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
    }
}

/// The output loop: writes the outputs (and a checkpoint) at each output time and
/// advances between them; returns the steps this call took and the fluid particles at
/// the end. A resumed run starts past the output its checkpoint holds.
fn run_into(
    case: &Case,
    backend: &mut dyn Backend,
    dir: &Path,
    name: &str,
    progress: &mut dyn FnMut(Progress) -> Flow,
    t0: Instant,
    resume: Option<Resume>,
) -> Result<(u64, usize)> {
    let (start, end, every) = (
        case.run.start_time_s,
        case.run.end_time_s,
        case.run.output_every_s,
    );
    let (mut outputs, mut k, steps0, wall0, mut written) = match resume {
        None => (
            Outputs::new(case, dir, name, backend.scene()?),
            0,
            0,
            0.0,
            false,
        ),
        Some(r) => (
            Outputs::resumed(case, dir, name, r.csv, r.columns, r.frames),
            r.output,
            r.steps,
            r.wall_s,
            true,
        ),
    };
    let mut steps = 0u64;
    let last = ((end - start) / every - 1e-9).ceil().max(0.0) as u64;
    let mut slot = if written {
        resumed_slot(backend.time(), start, every)
    } else {
        0
    };
    let mut particles;
    loop {
        let wall_s = || wall0 + t0.elapsed().as_secs_f64();
        particles = outputs.at(backend, k, written, steps0 + steps, wall_s)?;
        written = false;
        // the last output is the one at the end time (counted, not compared with the
        // clock, which the GPU keeps in f32 batches)
        if slot >= last || backend.time() >= end - 1e-9 * every {
            break;
        }
        k += 1;
        slot += 1;
        let next = (start + slot as f64 * every).min(end);
        advance_to(case, backend, next, &mut steps, particles, t0, progress)?;
    }
    Ok((steps, particles))
}

/// The output time slot of a resumed run at `time`, its output time being start + slot
/// every: the file index k but where a resumed run ended off the grid (at an end time
/// that was no multiple of the interval), which the next slot follows (a fixed step lands
/// up to a step past its slot).
fn resumed_slot(time: f64, start: f64, every: f64) -> u64 {
    (((time - start) / every) + 1e-6).floor().max(0.0) as u64
}

/// Advances the backend to the output time `next`, in batches that end at the sinks' rate
/// changes, telling `progress` after each; `steps` counts the steps of this call.
fn advance_to(
    case: &Case,
    backend: &mut dyn Backend,
    next: f64,
    steps: &mut u64,
    particles: usize,
    t0: Instant,
    progress: &mut dyn FnMut(Progress) -> Flow,
) -> Result<()> {
    let (start, end, every) = (
        case.run.start_time_s,
        case.run.end_time_s,
        case.run.output_every_s,
    );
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
        *steps += n;
        let wall = t0.elapsed().as_secs_f64();
        let flow = progress(Progress {
            time: backend.time(),
            start,
            end,
            steps: *steps,
            steps_per_s: *steps as f64 / wall.max(1e-9),
            particles,
        });
        if flow.is_break() {
            return Err(Error::Stopped {
                time: backend.time(),
            });
        }
    }
    Ok(())
}
