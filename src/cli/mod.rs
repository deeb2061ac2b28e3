//! The subcommands' handlers, one function each: `eisph validate`, `run`, `resume`, `plot`
//! and `bench` here, `sweep` in its own module; the backend choice and the progress bar
//! they share.

mod backend;
mod progress;
pub mod sweep;

use crate::{BenchArgs, PlotArgs, ResumeArgs, RunArgs, ValidateArgs};
use backend::{make_backend, make_resumed};
use eisph::run::{prepare, Overrides};
use progress::{progress_bar, show_progress};
use std::path::PathBuf;

/// Particles above which `eisph validate` does not seed the scene (about a second).
const VALIDATE_SEED_MAX: f64 = 1e6;

/// `eisph validate`: checks a case, seeding it where that takes a moment, and says what
/// it holds.
pub fn validate(a: ValidateArgs) -> eisph::Result<()> {
    let ov = Overrides {
        end_time_s: None,
        dx_m: a.dx,
    };
    // a scene too large to seed in a moment is checked without seeding: at dx =
    // 1e-4 m the lens took 22 s and 3 GB only to say it was valid
    let c = eisph::run::prepare_case(&a.case, ov)?;
    let estimate = eisph::Scene::particle_estimate(&c);
    if estimate > VALIDATE_SEED_MAX {
        // the seeding's own memory check, which this skips
        eisph::Scene::check_memory(&c, eisph::scene::available_memory())?;
        println!(
            "{}: valid as far as checked without seeding it (at most {estimate:.3e} \
             particles, dx = {} m; a run seeds it and checks the rest)",
            c.name, c.numerics.dx_m
        );
        return Ok(());
    }
    let scene = eisph::run::seed(&c)?;
    for note in scene.notes() {
        println!("{note}");
    }
    println!(
        "{}: valid ({} fluid particles, {} inflow particles, dx = {} m)",
        c.name,
        scene.fluid_count(),
        scene.particles.len() - scene.fluid_count(),
        c.numerics.dx_m
    );
    Ok(())
}

/// `eisph run`: runs a case into its output directory with a progress bar, then says how
/// fast it went (and the stages' wall time under EISPH_PROFILE).
pub fn run(a: RunArgs) -> eisph::Result<()> {
    let (c, scene) = prepare(
        &a.case,
        Overrides {
            end_time_s: a.end_time,
            dx_m: a.dx,
        },
    )?;
    if let Some(s) = c.numerics.settle {
        eprintln!(
            "{}: settling before the run (until under {:.1e} m/s, at most {} s of scene time)",
            c.name, s.speed_m_s, s.time_s
        );
    }
    let scene = eisph::run::settled(&c, scene)?;
    let n = scene.particles.len();
    for note in scene.notes() {
        eprintln!("{note}");
    }
    let mut backend = make_backend(a.backend, scene, c.run.end_time_s)?;
    eprintln!(
        "{}: {} particles on the {} backend",
        c.name,
        n,
        backend.name()
    );
    let bar = progress_bar(a.quiet);
    let mut wall0 = Some(std::time::Instant::now());
    let summary = eisph::run::run(&c, backend.as_mut(), &a.out, a.force, &mut |p| {
        show_progress(&bar, &mut wall0, &p);
        eisph::run::Flow::Continue(())
    });
    bar.finish_and_clear();
    let s = summary?;
    eprintln!(
        "done: {} steps in {:.1} s ({:.0} steps/s, {:.3e} particle-steps/s) on {}; results in {}",
        s.steps,
        s.wall_s,
        s.steps as f64 / s.wall_s.max(1e-9),
        s.steps as f64 * s.particles as f64 / s.wall_s.max(1e-9),
        s.backend,
        s.dir.display()
    );
    if let Some(p) = backend.profile() {
        eprintln!("wall time per stage (EISPH_PROFILE):\n{p}");
    }
    Ok(())
}

/// `eisph resume`: goes on with a run from its last checkpoint, on either path.
pub fn resume(a: ResumeArgs) -> eisph::Result<()> {
    let (r, (scene, sort)) = eisph::run::prepare_resume(&a.dir, a.end_time)?;
    if let Some(note) = &r.note {
        eprintln!("note: {note}");
    }
    let (t, end) = (scene.state.time, r.case.run.end_time_s);
    let n = scene.particles.len();
    let mut b = make_resumed(a.backend, scene, sort, end)?;
    eprintln!(
        "{}: resuming at t = {t} s (output {}, written on {}) to {end} s: {n} particles on the {} backend",
        r.case.name,
        r.resume.output,
        r.backend,
        b.name()
    );
    let bar = progress_bar(a.quiet);
    let mut wall0 = Some(std::time::Instant::now());
    let summary = eisph::run::resume(&r, b.as_mut(), &mut |p| {
        show_progress(&bar, &mut wall0, &p);
        eisph::run::Flow::Continue(())
    });
    bar.finish_and_clear();
    let s = summary?;
    eprintln!(
        "done: {} more steps in {:.1} s ({:.0} steps/s) on {}; results in {}",
        s.steps,
        s.wall_s,
        s.steps as f64 / s.wall_s.max(1e-9),
        s.backend,
        s.dir.display()
    );
    Ok(())
}

/// `eisph plot`: one diagnostics column of several runs against another, in one PNG.
pub fn plot(a: PlotArgs) -> eisph::Result<()> {
    let axes = eisph::plot::Axes {
        x: &a.x,
        y: &a.y,
        log: [a.log_x, a.log_y],
    };
    eisph::plot::run(&a.inputs, axes, &a.out)?;
    println!("wrote {}", a.out.display());
    Ok(())
}

/// `eisph bench`: both paths' speed on one scene at several resolutions.
pub fn bench(a: BenchArgs) -> eisph::Result<()> {
    let case = a
        .case
        .unwrap_or_else(|| PathBuf::from("cases/bench_porous_box.json"));
    eisph::bench::run(&case, &a.dx, a.steps, a.cpu_max, &a.csv)
}
