//! `eisph sweep`: the lens at several recharge rates, in this process or spread over
//! `--jobs` processes that the sweep then collects.

use super::backend::make_backend;
use super::progress::{progress_bar, show_progress};
use crate::SweepArgs;
use eisph::run::Overrides;
use std::path::{Path, PathBuf};
use std::process::{Child, Command};

/// `eisph sweep`: runs the rates (with --jobs, first in that many processes), then reads
/// every rate's run and prints and writes the sweep's table.
pub fn sweep(a: SweepArgs) -> eisph::Result<()> {
    let case = a
        .case
        .clone()
        .unwrap_or_else(|| PathBuf::from("cases/lens_stoeckl2012.json"));
    let jobs = a.jobs as usize;
    if jobs > 1 {
        let all = eisph::sweep::rates_or_default(&a.rates);
        run_jobs(&a, &case, &all, jobs)?;
    }
    // after the jobs, every rate is a complete run to reuse
    let force = a.force && jobs <= 1;
    let mut make = |scene: eisph::Scene, end: f64| make_backend(a.backend, scene, end);
    let bar = progress_bar(a.quiet);
    // one clock per rate, restarted as each rate is announced
    let wall0 = std::cell::Cell::new(None);
    let rows = eisph::sweep::run(
        &case,
        &a.out,
        &a.rates,
        Overrides {
            end_time_s: a.end_time,
            dx_m: a.dx,
        },
        force,
        !a.no_summary,
        &mut make,
        &mut |p| {
            let mut w = wall0.get();
            show_progress(&bar, &mut w, &p);
            wall0.set(w);
            eisph::run::Flow::Continue(())
        },
        &mut |m| {
            wall0.set(Some(std::time::Instant::now()));
            bar.set_position(0);
            bar.set_message("");
            bar.suspend(|| eprintln!("{m}"));
        },
    );
    bar.finish_and_clear();
    print_rows(&rows?, &a.out);
    Ok(())
}

/// Prints the sweep's table: each rate's lens depth beside the three curves'.
fn print_rows(rows: &[eisph::sweep::Row], out: &Path) {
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
}

/// Runs a sweep's rates in `jobs` processes at once (`eisph sweep --rates ... --no-summary`),
/// each with its share of the CPU threads, and waits for them all.
fn run_jobs(a: &SweepArgs, case: &Path, rates: &[f64], jobs: usize) -> eisph::Result<()> {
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
        let mut cmd = job_command(&exe, a, case, &mine.join(","));
        cmd.env("EISPH_THREADS", threads.to_string());
        let child = cmd.spawn().map_err(|e| eisph::Error::Io {
            what: format!("cannot start the sweep's job for rates {}", mine.join(",")),
            source: e,
        })?;
        children.push((mine.join(","), child));
    }
    eprintln!("sweep: {} jobs of {threads} thread(s) each", children.len());
    wait_jobs(children)
}

/// The command line of one job: this sweep's case, directory and options for the rates
/// `mine` (comma-separated), quiet and without the summary.
fn job_command(exe: &Path, a: &SweepArgs, case: &Path, mine: &str) -> Command {
    use clap::ValueEnum;
    let mut cmd = Command::new(exe);
    cmd.arg("sweep").arg(case).arg("--out").arg(&a.out);
    cmd.arg("--rates")
        .arg(mine)
        .args(["--quiet", "--no-summary"]);
    if let Some(t) = a.end_time {
        cmd.arg("--end-time").arg(format!("{t}"));
    }
    if let Some(d) = a.dx {
        cmd.arg("--dx").arg(format!("{d}"));
    }
    if let Some(b) = a.backend.and_then(|b| b.to_possible_value()) {
        cmd.arg("--backend").arg(b.get_name());
    }
    if a.force {
        cmd.arg("--force");
    }
    cmd
}

/// Waits for every job (named by its rates); an error names those that failed.
fn wait_jobs(children: Vec<(String, Child)>) -> eisph::Result<()> {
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
