//! Checkpoints and `eisph resume`: a run stopped and resumed is the run it continues, bit
//! for bit on the CPU path, and a run that cannot be resumed says why and is left as it was.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    common::bin()
}

fn scratch(name: &str) -> PathBuf {
    common::scratch("resume", name)
}

fn run(case: &Path, out: &Path, end: f64) -> Output {
    let o = bin()
        .arg("run")
        .arg(case)
        .arg("--out")
        .arg(out)
        .args([
            "--quiet",
            "--backend",
            "cpu",
            "--end-time",
            &format!("{end}"),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

fn resume(dir: &Path, end: Option<f64>) -> Output {
    let mut c = bin();
    c.arg("resume")
        .arg(dir)
        .args(["--quiet", "--backend", "cpu"]);
    if let Some(t) = end {
        c.arg(format!("--end-time={t}"));
    }
    c.output().unwrap()
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The state in a run's checkpoint (particles and budgets), as JSON.
fn state(dir: &Path) -> serde_json::Value {
    let v: serde_json::Value = serde_json::from_slice(&read(&dir.join("checkpoint.json"))).unwrap();
    v["scene"].clone()
}

#[test]
fn a_resumed_run_is_the_run_bit_for_bit() {
    // the 15 mm lens with its sea boundary: recharge by inflow, the band's exchange and
    // insertions, salinity; 6 minutes with outputs each minute, against 3 minutes, a
    // resume to 6, where the run had been stopped after writing a row of diagnostics.csv
    // and before its checkpoint (that row is written again)
    let d = scratch("bit_for_bit");
    let case = common::case_path("lens_stoeckl2012_sea_boundary_dx15mm.json");
    let (full, part) = (d.join("full"), d.join("part"));
    run(&case, &full, 360.0);
    run(&case, &part, 180.0);
    let csv = part.join("diagnostics.csv");
    let mut text = String::from_utf8(read(&csv)).unwrap();
    let last = text.lines().last().unwrap().to_string();
    text.push_str(&last.replace('e', "E"));
    text.push('\n');
    std::fs::write(&csv, text).unwrap();
    let o = resume(&part, Some(360.0));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("resuming at t = 180"), "{err}");
    assert_eq!(
        String::from_utf8(read(&full.join("diagnostics.csv"))).unwrap(),
        String::from_utf8(read(&csv)).unwrap()
    );
    // every particle's every value and every budget, to the bit (float_roundtrip)
    assert!(
        state(&full) == state(&part),
        "the states at 6 minutes differ"
    );
    for f in ["particles.pvd", "particles_0006.vtp", "salinity_0006.png"] {
        assert!(read(&full.join(f)) == read(&part.join(f)), "{f} differs");
    }
    let m: serde_json::Value = serde_json::from_slice(&read(&part.join("eisph-run.json"))).unwrap();
    let mf: serde_json::Value =
        serde_json::from_slice(&read(&full.join("eisph-run.json"))).unwrap();
    assert_eq!(m["status"], "complete");
    // the manifest counts the steps of both sessions
    assert_eq!(m["steps"], mf["steps"]);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_run_that_cannot_be_resumed_says_why_and_is_left_as_it_was() {
    let d = scratch("refusals");
    let case = common::case_path("hydrostatic_porous.json");
    let out = d.join("out");
    run(&case, &out, 0.2);
    let before = read(&out.join("diagnostics.csv"));
    let expect = |o: Output, what: &str| {
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert!(!o.status.success(), "{what}: resumed");
        assert!(err.contains(what), "expected '{what}' in: {err}");
        assert!(!err.contains("panicked"), "{err}");
    };
    // a complete run, not extended
    expect(resume(&out, None), "give --end-time past it");
    // an end time before the checkpoint
    expect(resume(&out, Some(0.1)), "the end time is 0.1 s");
    expect(resume(&out, Some(-1.0)), "--end-time");
    // no run there
    expect(resume(&d.join("nothing"), None), "holds no eisph-run.json");
    // a checkpoint of another case
    let manifest = out.join("eisph-run.json");
    let m = read(&manifest);
    let mut v: serde_json::Value = serde_json::from_slice(&m).unwrap();
    v["case"]["numerics"]["pressure_sweeps"] = serde_json::json!(7);
    std::fs::write(&manifest, serde_json::to_vec(&v).unwrap()).unwrap();
    expect(resume(&out, Some(0.4)), "of another case");
    std::fs::write(&manifest, &m).unwrap();
    // a torn checkpoint
    let ck = out.join("checkpoint.json");
    let c = read(&ck);
    std::fs::write(&ck, &c[..c.len() / 2]).unwrap();
    expect(
        resume(&out, Some(0.4)),
        "not a checkpoint this program reads",
    );
    // none at all
    std::fs::remove_file(&ck).unwrap();
    expect(resume(&out, Some(0.4)), "holds no checkpoint.json");
    assert!(
        read(&out.join("diagnostics.csv")) == before,
        "the run was changed"
    );
    // the checkpoint back: the run extends
    std::fs::write(&ck, &c).unwrap();
    let o = resume(&out, Some(0.4));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(read(&out.join("diagnostics.csv"))).unwrap();
    // outputs every 0.1 s: 0 to 0.4
    assert_eq!(text.lines().count(), 1 + 5, "{text}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_run_of_another_version_keeps_its_columns() {
    // diagnostics.csv as an older program wrote it: without `gain_capped`, with a column
    // this one no longer writes; the resumed rows keep that header, the old column NaN
    let d = scratch("columns");
    let out = d.join("out");
    run(&common::case_path("hydrostatic_porous.json"), &out, 0.2);
    let csv = out.join("diagnostics.csv");
    let text = String::from_utf8(read(&csv)).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let k = header.iter().position(|c| *c == "gain_capped").unwrap();
    let edit = |line: &str, extra: &str| {
        let mut cells: Vec<&str> = line.split(',').collect();
        cells.remove(k);
        cells.push(extra);
        cells.join(",")
    };
    let mut lines = text.lines();
    let mut older = edit(lines.next().unwrap(), "retired_column") + "\n";
    for l in lines {
        older += &(edit(l, "1.0e0") + "\n");
    }
    std::fs::write(&csv, &older).unwrap();
    let o = resume(&out, Some(0.4));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("left out [\"gain_capped\"]") && err.contains("NaN [\"retired_column\"]"),
        "{err}"
    );
    let text = String::from_utf8(read(&csv)).unwrap();
    assert!(
        text.starts_with(&older),
        "the rows before the resume changed"
    );
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(rows.len(), 1 + 5);
    for r in &rows[4..] {
        let cells: Vec<&str> = r.split(',').collect();
        assert_eq!(cells.len(), header.len(), "{r}");
        assert_eq!(*cells.last().unwrap(), "NaN", "{r}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

fn times(dir: &Path) -> Vec<f64> {
    let text = String::from_utf8(read(&dir.join("diagnostics.csv"))).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect()
}

#[test]
fn an_extended_run_keeps_its_output_times_and_its_neighbours() {
    // outputs every 0.1 s: a run that ended at 0.25 s, off that grid, extends to 0.5 s
    // with outputs at 0.3, 0.4 and 0.5 s
    let d = scratch("extend");
    let case = common::case_path("hydrostatic_porous.json");
    let out = d.join("out");
    run(&case, &out, 0.25);
    let o = resume(&out, Some(0.5));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t = times(&out);
    let want = [0.0, 0.1, 0.2, 0.25, 0.3, 0.4, 0.5];
    assert_eq!(t.len(), want.len(), "{t:?}");
    for (a, b) in t.iter().zip(want) {
        assert!((a - b).abs() < 1e-9, "{t:?}");
    }
    // a directory named like a staging one (`X.new`) but not one: its neighbour X, another
    // run, is left alone
    let (x, xnew) = (d.join("x"), d.join("x.new"));
    run(&case, &x, 0.1);
    run(&case, &xnew, 0.1);
    let before = read(&x.join("diagnostics.csv"));
    let o = resume(&xnew, Some(0.2));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(read(&x.join("diagnostics.csv")) == before, "x was replaced");
    assert_eq!(times(&xnew).len(), 3);
    // a staging directory proper (its manifest names the run it replaces) replaces it when
    // the resumed run completes
    let m = xnew.join("eisph-run.json");
    let mut v: serde_json::Value = serde_json::from_slice(&read(&m)).unwrap();
    v["replaces"] = serde_json::json!(x.display().to_string());
    v["status"] = serde_json::json!("running");
    std::fs::write(&m, serde_json::to_vec(&v).unwrap()).unwrap();
    let o = resume(&xnew, Some(0.3));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!xnew.exists(), "x.new is still there");
    assert_eq!(times(&x).len(), 4);
    let _ = std::fs::remove_dir_all(&d);
}

/// A long resume chain: the upconing box (a pumping well, salt) run to 10 s in ten pieces,
/// each a resume that extends the last to the next second, is the uninterrupted run bit for
/// bit: every particle value and budget, diagnostics.csv, and the manifest's step count.
#[test]
fn ten_resumes_are_the_run_bit_for_bit() {
    let d = scratch("chain");
    let case = common::case_path("upconing_box.json");
    let (full, part) = (d.join("full"), d.join("part"));
    run(&case, &full, 10.0);
    run(&case, &part, 1.0);
    for k in 2..=10 {
        let o = resume(&part, Some(k as f64));
        assert!(
            o.status.success(),
            "resume {k}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    assert_eq!(
        String::from_utf8(read(&full.join("diagnostics.csv"))).unwrap(),
        String::from_utf8(read(&part.join("diagnostics.csv"))).unwrap()
    );
    assert!(state(&full) == state(&part), "the states at 10 s differ");
    let m: serde_json::Value = serde_json::from_slice(&read(&part.join("eisph-run.json"))).unwrap();
    let mf: serde_json::Value =
        serde_json::from_slice(&read(&full.join("eisph-run.json"))).unwrap();
    assert_eq!(m["steps"], mf["steps"]);
    let _ = std::fs::remove_dir_all(&d);
}

/// A run that its progress callback stops (the Python face's Ctrl-C) ends with
/// `Error::Stopped`, its manifest says "stopped", and it keeps its outputs and its last
/// checkpoint; resumed, it is the uninterrupted run, diagnostics.csv bit for bit.
#[test]
fn a_run_its_callback_stops_keeps_its_outputs_and_resumes() {
    use eisph::run::{Backend, Flow};
    let d = scratch("stopped");
    let case = common::case_with("recharge_box.json", &[("/run/end_time_s", 1.5.into())]);
    let cpu = |scene| -> Box<dyn Backend> { Box::new(eisph::cpu::CpuSim::new(scene)) };
    let (full, part) = (d.join("full"), d.join("part"));
    let scene = eisph::run::seed(&case).unwrap();
    eisph::run::run(&case, cpu(scene).as_mut(), &full, false, &mut |_| {
        Flow::Continue(())
    })
    .unwrap();
    // stopped in the batch that passes 0.7 s (it ends at the output time 1 s, before that
    // output is written), past the output and checkpoint at 0.5 s
    let scene = eisph::run::seed(&case).unwrap();
    let e = eisph::run::run(&case, cpu(scene).as_mut(), &part, false, &mut |p| {
        if p.time > 0.7 {
            Flow::Break(())
        } else {
            Flow::Continue(())
        }
    })
    .unwrap_err();
    assert!(
        matches!(e, eisph::Error::Stopped { time } if time > 0.7 && time <= 1.0 + 1e-9),
        "{e}"
    );
    let manifest: serde_json::Value =
        serde_json::from_slice(&read(&part.join("eisph-run.json"))).unwrap();
    assert_eq!(manifest["status"], "stopped");
    assert!(part.join("checkpoint.json").exists() && part.join("particles_0001.vtp").exists());
    let (r, (scene, sort)) = eisph::run::prepare_resume(&part, None).unwrap();
    let mut b: Box<dyn Backend> = Box::new(eisph::cpu::CpuSim::resume(scene, sort));
    eisph::run::resume(&r, b.as_mut(), &mut |_| Flow::Continue(())).unwrap();
    assert_eq!(
        String::from_utf8(read(&full.join("diagnostics.csv"))).unwrap(),
        String::from_utf8(read(&part.join("diagnostics.csv"))).unwrap()
    );
}

/// Henry's problem (a flux-matched inflow zone, whose level is state of the run, and a sea
/// face of ghosts), run to 200 s against 100 s and a resume to 200: bit for bit, the
/// level included.
#[test]
fn a_resumed_flux_matched_zone_keeps_its_level() {
    let d = scratch("flux_matched");
    std::fs::create_dir_all(&d).unwrap();
    let mut v: serde_json::Value =
        serde_json::from_slice(&read(&common::case_path("henry.json"))).unwrap();
    v["run"]["output_every_s"] = serde_json::json!(50.0);
    v["outputs"] = serde_json::json!({"vtk": false, "png": false});
    let case = d.join("henry.json");
    std::fs::write(&case, v.to_string()).unwrap();
    let (full, part) = (d.join("full"), d.join("part"));
    run(&case, &full, 200.0);
    run(&case, &part, 100.0);
    let o = resume(&part, Some(200.0));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let level = &state(&full)["zone_levels"][0];
    assert!(
        level.as_f64().is_some_and(|l| l != 1.0),
        "the level did not move from its start: {level}"
    );
    assert!(state(&full) == state(&part), "the states at 200 s differ");
    assert_eq!(
        String::from_utf8(read(&full.join("diagnostics.csv"))).unwrap(),
        String::from_utf8(read(&part.join("diagnostics.csv"))).unwrap()
    );
    let _ = std::fs::remove_dir_all(&d);
}
