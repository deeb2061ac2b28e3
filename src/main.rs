//! The `eisph` command: run, resume, validate, sweep, bench, plot.

use clap::{Parser, Subcommand};
use eisph::run::{prepare, Backend, Overrides};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "eisph",
    version,
    about = "EISPH for fresh and salt groundwater in porous media"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum BackendChoice {
    /// The GPU path on a hardware adapter; the CPU path where the only adapter is a
    /// software rasteriser on the CPU (lavapipe), or where none is found.
    Auto,
    Gpu,
    Cpu,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a scene and write diagnostics.csv, VTK particle files and PNG pictures.
    Run {
        /// The case file (JSON).
        case: PathBuf,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// End time (s), overriding the case's run.end_time_s.
        #[arg(long)]
        end_time: Option<f64>,
        /// Particle spacing in open water (m), overriding numerics.dx_m.
        #[arg(long)]
        dx: Option<f64>,
        /// Replace an output directory that holds a different earlier run.
        #[arg(long)]
        force: bool,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// auto (the default: the GPU path on a hardware GPU, the CPU path where the only
        /// adapter is a CPU rasteriser such as lavapipe or none is found), gpu or cpu.
        #[arg(long, value_enum)]
        backend: Option<BackendChoice>,
    },
    /// Go on with a run from its last checkpoint (a run that was stopped, or a complete
    /// one to a later --end-time), appending to its outputs.
    Resume {
        /// The run's output directory.
        dir: PathBuf,
        /// End time (s): past the run's own to extend it.
        #[arg(long)]
        end_time: Option<f64>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// gpu (the default when an adapter is found) or cpu; a checkpoint of either path
        /// resumes on either.
        #[arg(long, value_enum)]
        backend: Option<BackendChoice>,
    },
    /// Run a lens case at several recharge rates and plot its maximum depth against the
    /// Dupuit-Ghyben-Herzberg strip-island curve (sweep.csv, sweep.png).
    Sweep {
        /// The lens case (default: cases/lens_stoeckl2012.json).
        case: Option<PathBuf>,
        #[arg(long)]
        out: PathBuf,
        /// Recharge rates (m/s); default the paper's 1.33e-5 times 0.25, 0.5, 1, 1.5, 2.
        #[arg(long, value_delimiter = ',')]
        rates: Vec<f64>,
        #[arg(long)]
        end_time: Option<f64>,
        #[arg(long)]
        dx: Option<f64>,
        #[arg(long, value_enum)]
        backend: Option<BackendChoice>,
        /// Run every rate again, replacing complete runs of the same case (which are
        /// otherwise reused)
        #[arg(long)]
        force: bool,
        /// No progress bar
        #[arg(long)]
        quiet: bool,
        /// Rates run at once, each in its own process with its share of the CPU threads
        /// (EISPH_THREADS or every core); then the sweep collects them
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..))]
        jobs: u16,
        /// Run the rates but write no sweep.csv or sweep.png (for the jobs of --jobs)
        #[arg(long, hide = true)]
        no_summary: bool,
    },
    /// Measure particle-steps per second of both paths on one scene at several resolutions.
    Bench {
        /// The scene (default: cases/bench_porous_box.json).
        #[arg(long)]
        case: Option<PathBuf>,
        /// Spacings (m) to run, finest last (default: four from about 2 000 to 200 000 particles).
        #[arg(long, value_delimiter = ',')]
        dx: Vec<f64>,
        /// Steps per measurement.
        #[arg(long, default_value_t = 20)]
        steps: u64,
        /// Largest particle count at which the CPU path is timed too.
        #[arg(long, default_value_t = 250_000)]
        cpu_max: usize,
        /// CSV output file.
        #[arg(long, default_value = "bench.csv")]
        csv: PathBuf,
    },
    /// Plot one diagnostics column of several runs against another, as curves of one PNG.
    Plot {
        /// Run directories (or diagnostics.csv files), one curve each.
        inputs: Vec<PathBuf>,
        /// Column on the x axis.
        #[arg(long, default_value = "time_s")]
        x: String,
        /// Column on the y axis.
        #[arg(long)]
        y: String,
        /// PNG file to write.
        #[arg(long)]
        out: PathBuf,
    },
    /// Check a case file (schema, physical ranges, geometry, memory) without running it.
    Validate {
        case: PathBuf,
        /// Particle spacing (m) to check with, overriding numerics.dx_m.
        #[arg(long)]
        dx: Option<f64>,
    },
}

/// Runs a sweep's rates in `jobs` processes at once (`eisph sweep --rates ... --no-summary`),
/// each with its share of the CPU threads, and waits for them all.
#[allow(clippy::too_many_arguments)]
fn sweep_jobs(
    case: &std::path::Path,
    out: &std::path::Path,
    rates: &[f64],
    jobs: usize,
    end_time: Option<f64>,
    dx: Option<f64>,
    backend: Option<BackendChoice>,
    force: bool,
) -> eisph::Result<()> {
    use clap::ValueEnum;
    let exe = std::env::current_exe().map_err(|e| eisph::Error::Io {
        what: "cannot find this program to start the sweep's jobs".into(),
        source: e,
    })?;
    let threads = (eisph::cpu::threads() / jobs).max(1);
    let mut children = Vec::new();
    for j in 0..jobs.min(rates.len()) {
        // rates j, j + jobs, ...; `{}` prints an f64 that reads back bit for bit
        let mine: Vec<String> = rates
            .iter()
            .skip(j)
            .step_by(jobs)
            .map(|w| format!("{w}"))
            .collect();
        let mut cmd = std::process::Command::new(&exe);
        cmd.arg("sweep").arg(case).arg("--out").arg(out);
        cmd.arg("--rates")
            .arg(mine.join(","))
            .args(["--quiet", "--no-summary"]);
        if let Some(t) = end_time {
            cmd.arg("--end-time").arg(format!("{t}"));
        }
        if let Some(d) = dx {
            cmd.arg("--dx").arg(format!("{d}"));
        }
        if let Some(b) = backend.and_then(|b| b.to_possible_value()) {
            cmd.arg("--backend").arg(b.get_name());
        }
        if force {
            cmd.arg("--force");
        }
        cmd.env("EISPH_THREADS", threads.to_string());
        let child = cmd.spawn().map_err(|e| eisph::Error::Io {
            what: format!("cannot start the sweep's job for rates {}", mine.join(",")),
            source: e,
        })?;
        children.push((mine.join(","), child));
    }
    eprintln!("sweep: {} jobs of {threads} thread(s) each", children.len());
    let mut failed = Vec::new();
    for (mine, mut child) in children {
        match child.wait() {
            Ok(s) if s.success() => {}
            Ok(s) => failed.push(format!("rates {mine} ({s})")),
            Err(e) => failed.push(format!("rates {mine} ({e})")),
        }
    }
    if failed.is_empty() {
        Ok(())
    } else {
        Err(eisph::Error::Invalid {
            field: "sweep --jobs".into(),
            reason: format!(
                "the jobs for {} failed (their messages are above); the complete runs are kept",
                failed.join(", ")
            ),
        })
    }
}

/// The backend a run asked for (see `BackendChoice`).
fn make_backend(
    choice: Option<BackendChoice>,
    scene: eisph::Scene,
    end_time: f64,
) -> eisph::Result<Box<dyn Backend>> {
    make_resumed(choice, scene, None, end_time)
}

/// `make_backend` for a scene from a checkpoint, with the CPU path's sort state.
fn make_resumed(
    choice: Option<BackendChoice>,
    scene: eisph::Scene,
    sort: Option<eisph::checkpoint::SortState>,
    end_time: f64,
) -> eisph::Result<Box<dyn Backend>> {
    let cpu =
        |scene, sort| -> Box<dyn Backend> { Box::new(eisph::cpu::CpuSim::resume(scene, sort)) };
    Ok(match choice.unwrap_or(BackendChoice::Auto) {
        BackendChoice::Cpu => cpu(scene, sort),
        BackendChoice::Gpu => {
            let ctx = eisph::gpu::GpuContext::new()?;
            if ctx.is_software() {
                eprintln!(
                    "note: {} is a software rasteriser on the CPU; the CPU path is \
                     usually faster here (--backend auto takes it)",
                    ctx.info.name
                );
            }
            Box::new(eisph::gpu::GpuSim::new(ctx, scene, end_time)?)
        }
        BackendChoice::Auto => match eisph::gpu::GpuContext::new() {
            Ok(ctx) if ctx.is_software() => {
                eprintln!(
                    "backend: the CPU path, since the only adapter, {}, is a software \
                     rasteriser on the CPU (--backend gpu forces it)",
                    ctx.info.name
                );
                cpu(scene, sort)
            }
            Ok(ctx) => {
                eprintln!("backend: the GPU path on {}", ctx.describe());
                Box::new(eisph::gpu::GpuSim::new(ctx, scene, end_time)?)
            }
            Err(e) => {
                eprintln!(
                    "backend: the CPU path, since {e} (install a Vulkan driver for the GPU \
                     path; --backend cpu skips the search)"
                );
                cpu(scene, sort)
            }
        },
    })
}

/// Gives the Vulkan loader a private runtime directory when the environment names none
/// (a headless shell, a batch job): without one, the first thing a run prints is the
/// loader's "XDG_RUNTIME_DIR is invalid or not set". A directory that is set is kept.
fn private_runtime_dir() {
    use std::os::unix::fs::{DirBuilderExt, MetadataExt};
    let set =
        std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| std::path::Path::new(&d).is_dir());
    if set {
        return;
    }
    let uid = std::fs::metadata("/proc/self")
        .map(|m| m.uid())
        .unwrap_or(0);
    let dir = std::env::temp_dir().join(format!("eisph-runtime-{uid}"));
    // an existing directory is used only where it is this user's own
    let _ = std::fs::DirBuilder::new().mode(0o700).create(&dir);
    let ours = std::fs::metadata(&dir).is_ok_and(|m| m.is_dir() && m.uid() == uid);
    if ours {
        // before any thread is started: nothing else reads the environment concurrently
        std::env::set_var("XDG_RUNTIME_DIR", &dir);
    }
}

/// Particles above which `eisph validate` does not seed the scene (about a second).
const VALIDATE_SEED_MAX: f64 = 1e6;

fn main() -> ExitCode {
    let cli = Cli::parse();
    private_runtime_dir();
    match real_main(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn real_main(cli: Cli) -> eisph::Result<()> {
    match cli.cmd {
        Cmd::Validate { case, dx } => {
            let ov = Overrides {
                end_time_s: None,
                dx_m: dx,
            };
            // a scene too large to seed in a moment is checked without seeding: at dx =
            // 1e-4 m the lens took 22 s and 3 GB only to say it was valid
            let c = eisph::run::prepare_case(&case, ov)?;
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
        Cmd::Run {
            case,
            out,
            end_time,
            dx,
            force,
            quiet,
            backend,
        } => {
            let (c, scene) = prepare(
                &case,
                Overrides {
                    end_time_s: end_time,
                    dx_m: dx,
                },
            )?;
            let n = scene.particles.len();
            for note in scene.notes() {
                eprintln!("{note}");
            }
            let mut backend = make_backend(backend, scene, c.run.end_time_s)?;
            eprintln!(
                "{}: {} particles on the {} backend",
                c.name,
                n,
                backend.name()
            );
            let bar = progress_bar(quiet);
            let mut wall0 = Some(std::time::Instant::now());
            let summary = eisph::run::run(&c, backend.as_mut(), &out, force, &mut |p| {
                show_progress(&bar, &mut wall0, &p)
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
        Cmd::Resume {
            dir,
            end_time,
            quiet,
            backend,
        } => {
            let (r, (scene, sort)) = eisph::run::prepare_resume(&dir, end_time)?;
            if let Some(note) = &r.note {
                eprintln!("note: {note}");
            }
            let (t, end) = (scene.state.time, r.case.run.end_time_s);
            let n = scene.particles.len();
            let mut b = make_resumed(backend, scene, sort, end)?;
            eprintln!(
                "{}: resuming at t = {t} s (output {}, written on {}) to {end} s: {n} particles on the {} backend",
                r.case.name,
                r.resume.output,
                r.backend,
                b.name()
            );
            let bar = progress_bar(quiet);
            let mut wall0 = Some(std::time::Instant::now());
            let summary =
                eisph::run::resume(&r, b.as_mut(), &mut |p| show_progress(&bar, &mut wall0, &p));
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
        Cmd::Plot { inputs, x, y, out } => {
            eisph::plot::run(&inputs, &x, &y, &out)?;
            println!("wrote {}", out.display());
            Ok(())
        }
        Cmd::Sweep {
            case,
            out,
            rates,
            end_time,
            dx,
            backend,
            force,
            quiet,
            jobs,
            no_summary,
        } => {
            let case = case.unwrap_or_else(|| PathBuf::from("cases/lens_stoeckl2012.json"));
            let jobs = jobs as usize;
            if jobs > 1 {
                let all = eisph::sweep::rates_or_default(&rates);
                sweep_jobs(&case, &out, &all, jobs, end_time, dx, backend, force)?;
            }
            // after the jobs, every rate is a complete run to reuse
            let force = force && jobs <= 1;
            let mut make = |scene: eisph::Scene, end: f64| make_backend(backend, scene, end);
            let bar = progress_bar(quiet);
            // one clock per rate, restarted as each rate is announced
            let wall0 = std::cell::Cell::new(None);
            let rows = eisph::sweep::run(
                &case,
                &out,
                &rates,
                Overrides {
                    end_time_s: end_time,
                    dx_m: dx,
                },
                force,
                !no_summary,
                &mut make,
                &mut |p| {
                    let mut w = wall0.get();
                    show_progress(&bar, &mut w, &p);
                    wall0.set(w);
                },
                &mut |m| {
                    wall0.set(Some(std::time::Instant::now()));
                    bar.set_position(0);
                    bar.set_message("");
                    bar.suspend(|| eprintln!("{m}"));
                },
            );
            bar.finish_and_clear();
            let rows = rows?;
            println!(
                "recharge_m_s  lens_depth_max_m  dupuit_ghyben_herzberg_m  dupuit_ghyben_herzberg_beach_m  dupuit_ghyben_herzberg_beach_glover_m"
            );
            for r in rows {
                println!(
                    "{:.3e}  {:.4}  {:.4}  {:.4}  {:.4}",
                    r.recharge_m_s, r.depth_m, r.dupuit_m, r.beach_m, r.glover_m
                );
            }
            println!("written to {}", out.display());
            Ok(())
        }
        Cmd::Bench {
            case,
            dx,
            steps,
            cpu_max,
            csv,
        } => {
            let case = case.unwrap_or_else(|| PathBuf::from("cases/bench_porous_box.json"));
            eisph::bench::run(&case, &dx, steps, cpu_max, &csv)
        }
    }
}

/// The progress bar of a run (hidden with --quiet).
fn progress_bar(quiet: bool) -> indicatif::ProgressBar {
    let bar = if quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(1000)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {msg}").expect("a valid template"),
    );
    bar
}

/// Shows a run's progress: simulated time, steps, speed and the wall time left, timed
/// from `wall0` (from the first report where it is unset).
fn show_progress(
    bar: &indicatif::ProgressBar,
    wall0: &mut Option<std::time::Instant>,
    p: &eisph::run::Progress,
) {
    let t0 = *wall0.get_or_insert_with(std::time::Instant::now);
    let frac = ((p.time - p.start) / (p.end - p.start)).clamp(0.0, 1.0);
    bar.set_position((frac * 1000.0) as u64);
    let el = t0.elapsed().as_secs_f64();
    let left = if frac > 0.0 {
        el * (1.0 - frac) / frac
    } else {
        0.0
    };
    bar.set_message(format!(
        "t = {:.3} / {:.3} s, {} steps, {:.0} steps/s, {} particles, {:.0} s left",
        p.time, p.end, p.steps, p.steps_per_s, p.particles, left
    ));
}
