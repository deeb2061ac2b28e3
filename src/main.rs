//! The `eisph` command: run, resume, validate, sweep, bench, plot.

mod cli;

use clap::{Args, Parser, Subcommand};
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
    Run(RunArgs),
    /// Go on with a run from its last checkpoint (a run that was stopped, or a complete
    /// one to a later --end-time), appending to its outputs.
    Resume(ResumeArgs),
    /// Run a lens case at several recharge rates and plot its maximum depth against the
    /// Dupuit-Ghyben-Herzberg strip-island curve (sweep.csv, sweep.png).
    Sweep(SweepArgs),
    /// Measure particle-steps per second of both paths on one scene at several resolutions.
    Bench(BenchArgs),
    /// Plot one diagnostics column of several runs against another, as curves of one PNG.
    Plot(PlotArgs),
    /// Check a case file (schema, physical ranges, geometry, memory) without running it.
    Validate(ValidateArgs),
}

/// The options of `eisph run` (its help text is the `Cmd` variant's).
#[derive(Args)]
struct RunArgs {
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
}

/// The options of `eisph resume` (its help text is the `Cmd` variant's).
#[derive(Args)]
struct ResumeArgs {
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
}

/// The options of `eisph sweep` (its help text is the `Cmd` variant's).
#[derive(Args)]
struct SweepArgs {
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
}

/// The options of `eisph bench` (its help text is the `Cmd` variant's).
#[derive(Args)]
struct BenchArgs {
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
}

/// The options of `eisph plot` (its help text is the `Cmd` variant's).
#[derive(Args)]
struct PlotArgs {
    /// Run directories (or diagnostics.csv files), one curve each.
    inputs: Vec<PathBuf>,
    /// Column on the x axis.
    #[arg(long, default_value = "time_s")]
    x: String,
    /// Column on the y axis.
    #[arg(long)]
    y: String,
    /// Draw the x axis on a log scale: as the log10 of its values, leaving out points at
    /// or under 0.
    #[arg(long)]
    log_x: bool,
    /// Draw the y axis on a log scale (as --log-x).
    #[arg(long)]
    log_y: bool,
    /// PNG file to write.
    #[arg(long)]
    out: PathBuf,
}

/// The options of `eisph validate` (its help text is the `Cmd` variant's).
#[derive(Args)]
struct ValidateArgs {
    case: PathBuf,
    /// Particle spacing (m) to check with, overriding numerics.dx_m.
    #[arg(long)]
    dx: Option<f64>,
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

/// Hands the subcommand to its handler (src/cli/).
fn real_main(cli: Cli) -> eisph::Result<()> {
    match cli.cmd {
        Cmd::Validate(a) => cli::validate(a),
        Cmd::Run(a) => cli::run(a),
        Cmd::Resume(a) => cli::resume(a),
        Cmd::Plot(a) => cli::plot(a),
        Cmd::Sweep(a) => cli::sweep::sweep(a),
        Cmd::Bench(a) => cli::bench(a),
    }
}
