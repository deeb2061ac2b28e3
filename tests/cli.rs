//! The command line: runs write what they promise, output directories are protected, and
//! a failing run stops cleanly (broken scenes and `eisph validate`: tests/cli_errors.rs).

mod common;

use common::{base, edit, run_case};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    common::bin()
}

fn scratch(name: &str) -> PathBuf {
    common::scratch("cli", name)
}

/// A run writes the CSV, the VTK series (read back) and the PNGs; a different case into the
/// same directory is refused without --force; a failing run leaves an earlier result intact.
#[test]
fn run_outputs_and_directory_protection() {
    let dir = scratch("outputs");
    let text = serde_json::to_string(&edit(base(), "/run/end_time_s", json!(0.3))).unwrap();
    let (out, outdir) = run_case(&dir, &text, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (header, rows) = eisph::output::csv::read(&outdir.join("diagnostics.csv")).unwrap();
    assert_eq!(
        &header[..5],
        &[
            "time_s",
            "step",
            "particles",
            "max_speed_m_s",
            "fluid_volume_m2"
        ]
    );
    assert_eq!(rows.len(), 4, "outputs at 0, 0.1, 0.2, 0.3 s");
    assert!((rows[3][0] - 0.3).abs() < 1e-9);
    // the VTK frames read back with the particle count of the CSV
    let pvd = std::fs::read_to_string(outdir.join("particles.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 4);
    let f = eisph::output::vtk::read_vtp(&outdir.join("particles_0003.vtp")).unwrap();
    assert_eq!(f.points.len() as f64, rows[3][2]);
    let names: Vec<&str> = f.arrays.iter().map(|a| a.0.as_str()).collect();
    for want in [
        "velocity", "pressure", "salinity", "density", "porosity", "kind",
    ] {
        assert!(names.contains(&want), "{want} missing from {names:?}");
    }
    let p = &f.arrays.iter().find(|a| a.0 == "pressure").unwrap().2;
    assert!(p.iter().all(|v| v.is_finite()) && p.iter().cloned().fold(0.0, f32::max) > 500.0);
    for png in ["pressure_0003.png", "salinity_0000.png"] {
        let bytes = std::fs::read(outdir.join(png)).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{png}");
    }
    let manifest = std::fs::read_to_string(outdir.join("eisph-run.json")).unwrap();
    assert!(manifest.contains("\"complete\""));
    assert!(std::fs::read_dir(&outdir).unwrap().all(|e| !e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .ends_with(".partial")));

    // the same case again: allowed (it replaces the run)
    let (again, _) = run_case(&dir, &text, &[]);
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );

    // a different case: refused, the earlier run untouched
    let other = serde_json::to_string(&edit(base(), "/run/end_time_s", json!(0.2))).unwrap();
    let (refused, _) = run_case(&dir, &other, &[]);
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(
        !refused.status.success()
            && err.contains("different earlier run")
            && err.contains("--force"),
        "{err}"
    );
    assert_eq!(
        eisph::output::csv::read(&outdir.join("diagnostics.csv"))
            .unwrap()
            .1
            .len(),
        4
    );

    // a run that blows up, forced into the directory: fails, and the earlier run survives
    let unstable = edit(
        edit(
            serde_json::from_str(
                &std::fs::read_to_string(common::case_path("hydrostatic_free.json")).unwrap(),
            )
            .unwrap(),
            "/numerics/dt",
            json!({ "adaptive": { "open_water": 2.0, "cfl": 2.0 } }),
        ),
        "/run/end_time_s",
        json!(2.0),
    );
    // the blow-up is the run's, not the settling's (nothing is written while it settles)
    let unstable = edit(unstable, "/numerics/settle", json!(null));
    // the paper's pressure gradient blows up at this step (the capped default does not):
    // at 0.65 s on the CPU path and 0.08 s on lavapipe, in each of several runs. (At the
    // open-water factor 0.8 alone the CPU path blew up at 1.83 s, and lavapipe, whose runs
    // differ by the order of its atomics, sometimes held to 2 s once its neighbour list
    // stopped losing pairs in fast steps.)
    let unstable = edit(unstable, "/numerics/pressure_gradient", json!("symmetric"));
    let (failed, _) = run_case(
        &dir,
        &serde_json::to_string(&unstable).unwrap(),
        &["--force"],
    );
    let err = String::from_utf8_lossy(&failed.stderr);
    assert!(
        !failed.status.success() && err.contains("unstable") && err.contains("untouched"),
        "{err}"
    );
    assert_eq!(
        eisph::output::csv::read(&outdir.join("diagnostics.csv"))
            .unwrap()
            .1
            .len(),
        4
    );
    assert!(std::fs::read_to_string(outdir.join("eisph-run.json"))
        .unwrap()
        .contains("\"complete\""));

    // a directory holding other files is refused
    let foreign = dir.join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), "mine").unwrap();
    let file = dir.join("case.json");
    std::fs::write(&file, &text).unwrap();
    let out = bin()
        .arg("run")
        .arg(&file)
        .arg("--out")
        .arg(&foreign)
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(
        !out.status.success() && String::from_utf8_lossy(&out.stderr).contains("not an eisph run")
    );
    assert_eq!(
        std::fs::read_to_string(foreign.join("notes.txt")).unwrap(),
        "mine"
    );
}

/// `eisph plot` with `args`, into `png`, of `runs`.
fn plot(args: &[&str], png: &Path, runs: &[PathBuf]) -> std::process::Output {
    bin()
        .arg("plot")
        .args(args)
        .arg("--out")
        .arg(png)
        .args(runs)
        .output()
        .unwrap()
}

/// Whether `path` is a PNG file: its signature.
fn is_png(path: &Path) -> bool {
    std::fs::read(path).is_ok_and(|b| b.starts_with(b"\x89PNG\r\n\x1a\n"))
}

/// `eisph plot` draws a column of several runs; a missing column is an error naming it.
#[test]
fn plot_draws_columns_of_several_runs() {
    let dir = scratch("plot");
    for (name, slope) in [("a", 1.0), ("b", 2.0)] {
        let d = dir.join(name);
        std::fs::create_dir_all(&d).unwrap();
        let rows: String = (0..5)
            .map(|k| format!("{},{}\n", k as f64, slope * k as f64))
            .collect();
        std::fs::write(
            d.join("diagnostics.csv"),
            format!("time_s,apex_height_m\n{rows}"),
        )
        .unwrap();
    }
    let runs = [dir.join("a"), dir.join("b")];
    let png = dir.join("apex.png");
    let out = plot(&["--y", "apex_height_m"], &png, &runs);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(is_png(&png));
    let out = plot(&["--y", "drawdown_m"], &png, &runs[..1]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no column drawdown_m"), "{err}");
    // on log axes the points above zero are drawn (the runs' apex is 0 at t = 0 only); a run
    // with no point above zero is refused, naming the column
    let log = dir.join("apex_log.png");
    let out = plot(&["--y", "apex_height_m", "--log-x", "--log-y"], &log, &runs);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(is_png(&log));
    let zero = dir.join("zero");
    std::fs::create_dir_all(&zero).unwrap();
    std::fs::write(
        zero.join("diagnostics.csv"),
        "time_s,apex_height_m\n0,0\n1,0\n",
    )
    .unwrap();
    let out = plot(&["--y", "apex_height_m", "--log-y"], &log, &[zero]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("apex_height_m") && err.contains("log axis"),
        "{err}"
    );
}

/// A sink's rate schedule: the steps end on its times, so the integral of Q dt is exact,
/// on both backends.
/// A well whose drawdown brings the water table into its screen stops at the first
/// output that sees it, naming the screen, and keeps the outputs written before.
#[test]
fn a_surfacing_well_screen_stops_the_run() {
    let dir = scratch("surfacing_screen");
    let mut v: Value =
        serde_json::from_str(&std::fs::read_to_string(common::case_path("sink_box.json")).unwrap())
            .unwrap();
    // the screen's top at 0.104 m, 1.6 cm under the surface at 0.12 m; the well draws the
    // surface down by about 1 mm/s near it
    v["sinks"][0]["point"] = json!([0.1, 0.09]);
    v["sinks"][0]["screen"] = json!({ "length_m": 0.03, "drag_factor": 0.5 });
    v["run"]["end_time_s"] = json!(60.0);
    let (out, dir_out) = run_case(
        &dir,
        &serde_json::to_string(&v).unwrap(),
        &["--backend", "cpu"],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "the run went on: {err}");
    assert!(
        err.contains("into its well screen") && err.contains("sinks[0]"),
        "{err}"
    );
    let rows = std::fs::read_to_string(dir_out.join("diagnostics.csv")).unwrap();
    assert!(
        rows.lines().count() > 3,
        "the outputs before the stop are kept"
    );
}

#[test]
fn sink_schedule_lands_on_its_times() {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/sink_box.json"),
    )
    .unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    // 3.3e-5 m^2/s, off from 0.7 s, 6.6e-5 from 1.3 s (neither an output time)
    v["sinks"][0]["schedule"] = json!([[0.7, 0.0], [1.3, 6.6e-5]]);
    v["run"]["end_time_s"] = json!(2.0);
    v["run"]["output_every_s"] = json!(0.5);
    let exact = |t: f64| 3.3e-5 * t.min(0.7) + 6.6e-5 * (t - 1.3).max(0.0);
    for backend in ["cpu", "gpu"] {
        let dir = scratch(&format!("schedule-{backend}"));
        let (out, outdir) = run_case(
            &dir,
            &serde_json::to_string(&v).unwrap(),
            &["--backend", backend],
        );
        let err = String::from_utf8_lossy(&out.stderr);
        if backend == "gpu" && !out.status.success() && std::env::var("EISPH_REQUIRE_GPU").is_err()
        {
            eprintln!("sink_schedule_lands_on_its_times: gpu skipped ({err})");
            continue;
        }
        assert!(out.status.success(), "{backend}: {err}");
        let (header, rows) = eisph::output::csv::read(&outdir.join("diagnostics.csv")).unwrap();
        let col = |n: &str| header.iter().position(|h| h == n).unwrap();
        let (t, q, iq) = (
            col("time_s"),
            col("sink_well_rate_m2_s"),
            col("sink_well_integral_q_m2"),
        );
        for r in &rows {
            let want_q = if r[t] < 0.7 - 1e-9 || r[t] >= 1.3 - 1e-9 {
                if r[t] < 0.7 {
                    3.3e-5
                } else {
                    6.6e-5
                }
            } else {
                0.0
            };
            assert!(
                (r[q] - want_q).abs() < 1e-12,
                "{backend}: rate {} at {} s",
                r[q],
                r[t]
            );
            // f64 sums on the CPU; two-f32 sums and an f32 clock on the GPU: 1e-5
            let tol = if backend == "cpu" { 1e-9 } else { 1e-5 };
            assert!(
                (r[iq] - exact(r[t])).abs() <= tol * exact(2.0),
                "{backend}: integral {} at {} s, exact {}",
                r[iq],
                r[t],
                exact(r[t])
            );
        }
    }
}

/// The default backend (`auto`) says which path it took and why, and a run in an
/// environment without XDG_RUNTIME_DIR prints no "error:" line: lavapipe (a CPU
/// rasteriser) or no adapter at all both give the CPU path, a hardware GPU the GPU path.
#[test]
fn the_default_backend_names_its_choice_and_prints_no_error() {
    let dir = scratch("auto-backend");
    let text = serde_json::to_string(&edit(base(), "/run/end_time_s", json!(0.05))).unwrap();
    let file = dir.join("case.json");
    std::fs::write(&file, text).unwrap();
    let out = bin()
        .arg("run")
        .arg(&file)
        .arg("--out")
        .arg(dir.join("out"))
        .arg("--quiet")
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        !err.contains("error"),
        "a normal run printed an error line:\n{err}"
    );
    let line = err
        .lines()
        .find(|l| l.starts_with("backend: "))
        .unwrap_or_else(|| panic!("no backend line:\n{err}"));
    // the CPU path gives its reason (a software rasteriser, or no usable adapter); the GPU
    // path names the adapter it runs on
    if line.starts_with("backend: the CPU path") {
        assert!(line.contains(", since "), "no reason given: {line}");
    } else {
        assert!(line.starts_with("backend: the GPU path on "), "{line}");
        assert!(
            !line.contains("Cpu"),
            "a software adapter was taken: {line}"
        );
    }
    if std::env::var("EISPH_REQUIRE_GPU").is_ok() {
        // CI has lavapipe: auto must have found it and left it for the CPU path
        assert!(line.contains("software rasteriser"), "{line}");
    }
}

/// A lock on the output directory: a second run into a directory that a first run is
/// writing is refused (naming the first's process), a stale lock of a process that is gone
/// is taken over, the lock goes when the run ends, and `--out` naming a file is refused
/// with or without --force.
#[test]
fn one_run_at_a_time_writes_a_directory() {
    let dir = scratch("lock");
    let out = dir.join("out");
    let lock = dir.join("out.lock");
    // long enough that the second run starts while the first still runs
    let slow = serde_json::to_string(&edit(base(), "/run/end_time_s", json!(3000.0))).unwrap();
    std::fs::write(dir.join("slow.json"), &slow).unwrap();
    let mut first = bin()
        .arg("run")
        .arg(dir.join("slow.json"))
        .arg("--out")
        .arg(&out)
        .args(["--quiet", "--backend", "cpu"])
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while !lock.exists() && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert!(lock.exists(), "the first run took no lock");
    let second = bin()
        .arg("run")
        .arg(dir.join("slow.json"))
        .arg("--out")
        .arg(&out)
        .args(["--quiet", "--backend", "cpu", "--force"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&second.stderr);
    let still = first.try_wait().unwrap().is_none();
    first.kill().ok();
    first.wait().unwrap();
    // 3 000 s of the box is some 100 000 steps: the first is still running
    assert!(still, "the first run ended before the second started");
    assert!(!second.status.success(), "a second run was let in");
    assert!(err.contains("another eisph (process"), "{err}");
    // the killed run left its lock: stale, since its process is gone
    std::fs::write(&lock, format!("{}", first.id())).unwrap();
    let short = serde_json::to_string(&edit(base(), "/run/end_time_s", json!(0.05))).unwrap();
    let (o, _) = run_case(&dir, &short, &["--force", "--backend", "cpu"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!lock.exists(), "the lock outlived its run");
    // --out naming a file
    let file = dir.join("a_file");
    std::fs::write(&file, "x").unwrap();
    for extra in [&[][..], &["--force"][..]] {
        let o = bin()
            .arg("run")
            .arg(dir.join("case.json"))
            .arg("--out")
            .arg(&file)
            .arg("--quiet")
            .args(extra)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success());
        assert!(
            err.contains("is a file, not a directory") && !err.contains("--force"),
            "{err}"
        );
    }
}

/// A run that blows up stops at the first bad step, naming the step and the time, records
/// its steps in the manifest, and leaves no row written after its last good state (before,
/// a closed box wrote rows with particles_outside climbing to every particle, with NaN
/// pressures, and a manifest of 0 steps). Open water at an open-water step factor of 10 and
/// a CFL factor of 5 (defaults 0.3 and 0.25): both paths blow up within 9 steps. At the
/// open-water factor alone the GPU run on lavapipe sometimes lasted its 2 s, its f32 sums
/// in another order than the CPU's; the GPU path stops its batch at the flagged step.
#[test]
fn a_blow_up_stops_at_its_first_bad_step() {
    let dir = scratch("blow-up");
    let v: Value = serde_json::from_str(
        &std::fs::read_to_string(common::case_path("hydrostatic_free.json")).unwrap(),
    )
    .unwrap();
    let v = edit(v, "/walls/top", json!("no_slip"));
    // the blow-up is the run's, not the settling's
    let v = edit(v, "/numerics/settle", json!(null));
    let v = edit(v, "/run/end_time_s", json!(2.0));
    let v = edit(
        v,
        "/numerics/dt",
        json!({ "adaptive": { "open_water": 10.0, "cfl": 5.0 } }),
    );
    let v = edit(v, "/run/output_every_s", json!(0.01));
    for backend in ["cpu", "gpu"] {
        let d = dir.join(backend);
        std::fs::create_dir_all(&d).unwrap();
        let (out, outdir) = run_case(&d, &v.to_string(), &["--backend", backend]);
        let err = String::from_utf8_lossy(&out.stderr);
        if backend == "gpu" && err.contains("GPU") && std::env::var("EISPH_REQUIRE_GPU").is_err() {
            eprintln!("gpu: skipped ({err})");
            continue;
        }
        assert!(
            !out.status.success(),
            "{backend}: it did not blow up: {err}"
        );
        assert!(
            err.contains("unstable at t = ") && err.contains("(step "),
            "{backend}: {err}"
        );
        let manifest: Value =
            serde_json::from_str(&std::fs::read_to_string(outdir.join("eisph-run.json")).unwrap())
                .unwrap();
        assert_eq!(manifest["status"], "failed");
        assert!(
            manifest["steps"].as_u64().unwrap() > 0,
            "{backend}: {manifest}"
        );
        let (header, rows) = eisph::output::csv::read(&outdir.join("diagnostics.csv")).unwrap();
        let k = header
            .iter()
            .position(|c| c == "particles_outside")
            .unwrap();
        for r in &rows {
            assert_eq!(r[k], 0.0, "{backend}: a row with particles outside: {r:?}");
            assert!(
                r.iter().all(|x| x.is_finite()),
                "{backend}: a row that is not finite: {r:?}"
            );
        }
    }
}
