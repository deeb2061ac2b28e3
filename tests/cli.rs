//! The command line: broken scenes get clear errors (and leave no output behind), runs
//! write what they promise, and output directories are protected.

mod common;

use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    common::bin()
}

fn scratch(name: &str) -> PathBuf {
    common::scratch("cli", name)
}

fn base() -> Value {
    serde_json::from_str(
        &std::fs::read_to_string(common::case_path("hydrostatic_porous.json")).unwrap(),
    )
    .unwrap()
}

fn edit(mut v: Value, ptr: &str, val: Value) -> Value {
    let (parent, key) = ptr.rsplit_once('/').unwrap();
    let obj = if parent.is_empty() {
        &mut v
    } else {
        v.pointer_mut(parent).unwrap()
    };
    match obj {
        Value::Object(m) => {
            m.insert(key.into(), val);
        }
        Value::Array(a) => a[key.parse::<usize>().unwrap()] = val,
        _ => panic!(),
    }
    v
}

fn run_case(dir: &Path, text: &str, extra: &[&str]) -> (Output, PathBuf) {
    let file = dir.join("case.json");
    std::fs::write(&file, text).unwrap();
    let out = dir.join("out");
    let mut cmd = bin();
    cmd.arg("run")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .args(extra);
    (cmd.output().unwrap(), out)
}

/// Each broken scene: the message it must contain, and that nothing was written.
#[test]
fn broken_scenes_get_clear_errors() {
    let dir = scratch("broken");
    let pretty = |v: Value| serde_json::to_string_pretty(&v).unwrap();
    let inflow = json!([{ "segment": [[0.0, 0.12], [0.1, 0.12]], "thickness_m": 0.01,
        "velocity_m_s": [0.0, -1e-3], "pressure": { "fixed": { "pa": 0.0 } } }]);
    let sink = |v: Value| edit(base(), "/sinks", json!([v]));
    // an SPR sink at x = 0.05 m, height y, with a well screen
    let screened = |y: f64, length_m: f64, drag_factor: f64| {
        sink(
            json!({ "point": [0.05, y], "method": "spr", "rate_m2_s": 1e-6,
            "screen": { "length_m": length_m, "drag_factor": drag_factor } }),
        )
    };
    // nine deletion zones, the ninth holding its volume
    let nine_deletions: Value = (0..9)
        .map(|k| {
            json!({ "x_range_m": [0.0, 0.1], "above_y_m": 0.1 + 0.001 * k as f64,
            "hold_volume": k == 8 })
        })
        .collect();
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "sea level above an open top",
            pretty(edit(
                base(),
                "/sea",
                json!({ "side": "right", "level_m": 0.2 }),
            )),
            vec!["sea.level_m", "outside the domain", "closed top"],
        ),
        (
            "sea level far above a closed top",
            pretty(edit(
                edit(base(), "/walls/top", json!("no_slip")),
                "/sea",
                json!({ "side": "right", "level_m": 0.5 }),
            )),
            vec!["sea.level_m", "more than the domain's height"],
        ),
        (
            "sea beside open water",
            pretty(edit(
                edit(
                    base(),
                    "/media/0/polygon",
                    json!([[0.0, 0.0], [0.06, 0.0], [0.06, 0.15], [0.0, 0.15]]),
                ),
                "/sea",
                json!({ "side": "right", "level_m": 0.08 }),
            )),
            vec!["sea.side", "open water beside it"],
        ),
        (
            "isochlor level outside (0, 1)",
            pretty(edit(
                base(),
                "/diagnostics",
                json!([{ "kind": "isochlor", "y_m": 0.01, "level": 1.0, "from": "left" }]),
            )),
            vec!["diagnostics[0].level", "strictly between 0 and 1"],
        ),
        (
            "isochlor line outside the domain",
            pretty(edit(
                base(),
                "/diagnostics",
                json!([{ "kind": "isochlor", "y_m": -0.5, "level": 0.5, "from": "left" }]),
            )),
            vec!["diagnostics[0].y_m", "outside the domain"],
        ),
        (
            "sink without a rate",
            pretty(sink(json!({ "point": [0.05, 0.03], "method": "spr" }))),
            vec!["sinks[0]", "needs a rate"],
        ),
        (
            "sink in m^3/s without a thickness",
            pretty(sink(
                json!({ "point": [0.05, 0.03], "method": "cmr", "rate_m3_s": 1e-7 }),
            )),
            vec!["sinks[0].thickness_m", "rate_m3_s"],
        ),
        (
            "sink outside the domain",
            pretty(sink(
                json!({ "point": [5.0, 0.03], "method": "spr", "rate_m2_s": 1e-6 }),
            )),
            vec!["sinks[0].point", "outside the domain"],
        ),
        (
            "sink with an unknown method",
            pretty(sink(
                json!({ "point": [0.05, 0.03], "method": "fast", "rate_m2_s": 1e-6 }),
            )),
            vec!["sinks[0].method", "unknown variant"],
        ),
        (
            "sink schedule going back in time",
            pretty(sink(
                json!({ "point": [0.05, 0.03], "method": "spr", "rate_m2_s": 1e-6,
                "schedule": [[10.0, 0.0], [5.0, 1e-6]] }),
            )),
            vec!["sinks[0].schedule[1]", "does not increase"],
        ),
        (
            "well screen without drag",
            pretty(screened(0.03, 0.02, 0.0)),
            vec!["sinks[0].screen.drag_factor", "not in (0, 1]"],
        ),
        (
            "well screen above the water",
            pretty(screened(0.09, 0.04, 0.1)),
            vec!["sinks[0].screen", "must be submerged"],
        ),
        (
            "well screen longer than its medium",
            pretty(edit(
                screened(0.03, 0.04, 0.1),
                "/media/0/polygon",
                json!([[0.0, 0.02], [0.1, 0.02], [0.1, 0.15], [0.0, 0.15]]),
            )),
            vec!["sinks[0].screen.length_m", "outside the medium 'sand'"],
        ),
        (
            "well screen across a medium listed before its own",
            pretty(edit(
                screened(0.03, 0.02, 0.5),
                "/media",
                json!([
                    { "name": "clay", "polygon": [[0.0, 0.032], [0.1, 0.032], [0.1, 0.036], [0.0, 0.036]],
                      "porosity": 0.3, "conductivity_m_s": 1e-5 },
                    { "name": "sand", "polygon": [[0.0, 0.0], [0.1, 0.0], [0.1, 0.15], [0.0, 0.15]],
                      "porosity": 0.39, "conductivity_m_s": 0.0045 }
                ]),
            )),
            vec![
                "sinks[0].screen",
                "meets the medium 'clay'",
                "before the medium 'sand'",
            ],
        ),
        (
            "unknown field",
            pretty(edit(base(), "/domian", json!(1))),
            vec!["unknown field `domian`", "case.json:"],
        ),
        (
            "a ninth deletion zone that holds its volume",
            pretty(edit(base(), "/deletions", nine_deletions)),
            vec!["deletions[8].hold_volume", "at most the first 8"],
        ),
        (
            "wrong type",
            pretty(edit(base(), "/numerics/dx_m", json!("five"))),
            vec!["field `numerics.dx_m`", "invalid type"],
        ),
        (
            "porosity above 1",
            pretty(edit(base(), "/media/0/porosity", json!(1.5))),
            vec!["media[0].porosity", "outside (0, 1]"],
        ),
        (
            "porosity zero",
            pretty(edit(base(), "/media/0/porosity", json!(0.0))),
            vec!["media[0].porosity"],
        ),
        (
            "negative permeability",
            pretty(edit(
                edit(base(), "/media/0/conductivity_m_s", Value::Null),
                "/media/0/permeability_m2",
                json!(-1e-10),
            )),
            vec!["media[0].permeability_m2", "positive"],
        ),
        (
            "both K and kappa",
            pretty(edit(base(), "/media/0/permeability_m2", json!(1e-10))),
            vec!["media[0]", "not both"],
        ),
        (
            "zero dx",
            pretty(edit(base(), "/numerics/dx_m", json!(0.0))),
            vec!["numerics.dx_m", "positive"],
        ),
        (
            "negative dx",
            pretty(edit(base(), "/numerics/dx_m", json!(-0.01))),
            vec!["numerics.dx_m"],
        ),
        (
            "zero dt",
            pretty(edit(base(), "/numerics/dt", json!({ "fixed_s": 0.0 }))),
            vec!["numerics.dt.fixed_s", "positive"],
        ),
        (
            "negative shifting",
            pretty(edit(base(), "/numerics/shifting", json!(-1.0))),
            vec!["numerics.shifting", "outside 0..=10"],
        ),
        (
            "density relaxation above 1",
            pretty(edit(base(), "/numerics/density_relaxation", json!(2.0))),
            vec!["numerics.density_relaxation", "outside 0..=1"],
        ),
        (
            "zero repulsion gain",
            pretty(edit(base(), "/numerics/repulsion_gain_max", json!(0.0))),
            vec!["numerics.repulsion_gain_max", "outside (0, 4]"],
        ),
        (
            "repulsion gain as text",
            pretty(edit(base(), "/numerics/repulsion_gain_max", json!("high"))),
            vec!["numerics.repulsion_gain_max"],
        ),
        (
            "polygon outside",
            pretty(edit(
                base(),
                "/media/0/polygon",
                json!([[0.0, 0.0], [0.3, 0.0], [0.1, 0.15]]),
            )),
            vec!["media[0].polygon[1]", "outside the domain"],
        ),
        (
            "self-intersecting polygon",
            pretty(edit(
                base(),
                "/media/0/polygon",
                json!([[0.0, 0.0], [0.1, 0.15], [0.1, 0.0], [0.0, 0.15]]),
            )),
            vec!["media[0].polygon", "self-intersecting"],
        ),
        (
            "inflow thinner than 2h",
            pretty(edit(base(), "/inflows", inflow)),
            vec!["inflows[0].thickness_m", "thinner than the kernel support"],
        ),
        (
            "inflow whose whole rows leave the domain",
            // asked 2 cm up to the domain's top: seeded as 3 rows of about 8 mm
            pretty(edit(
                base(),
                "/inflows",
                json!([{ "segment": [[0.0, 0.13], [0.1, 0.13]], "thickness_m": 0.02,
                    "velocity_m_s": [0.0, -1e-3], "pressure": { "fixed": { "pa": 0.0 } } }]),
            )),
            vec!["inflows[0].thickness_m", "reaches outside the domain"],
        ),
        (
            "end before start",
            pretty(edit(base(), "/run/end_time_s", json!(-1.0))),
            vec!["run.end_time_s", "not after the start"],
        ),
        (
            "salinity above 1",
            pretty(edit(base(), "/water/0/salinity", json!(2.0))),
            vec!["water[0].salinity", "outside [0, 1]"],
        ),
        (
            "unknown wall kind",
            pretty(edit(base(), "/walls/left", json!("sticky"))),
            vec!["walls.left", "unknown variant `sticky`"],
        ),
        (
            "water outside the domain",
            pretty(edit(
                base(),
                "/water/0/box",
                json!({ "min": [0.0, 0.0], "max": [0.5, 0.1] }),
            )),
            vec!["water[0].box", "outside the domain"],
        ),
        (
            "fixed dt above a limit",
            pretty(edit(base(), "/numerics/dt", json!({ "fixed_s": 1.0 }))),
            vec!["numerics.dt.fixed_s", "stability limit"],
        ),
        (
            "syntax error",
            "{ \"name\": \"x\",\n  \"domain\": { \"min\": [0, 0], }\n}".to_string(),
            vec!["case.json:2:"],
        ),
        (
            "dx too small for memory",
            pretty(edit(base(), "/numerics/dx_m", json!(1e-6))),
            vec!["too large", "would need about", "GiB"],
        ),
        (
            "unknown kernel",
            pretty(edit(base(), "/numerics/kernel", json!("gaussian"))),
            vec!["unknown variant `gaussian`", "cubic_spline", "wendland_c2"],
        ),
        (
            "a sea boundary on the Wendland kernel without its lattice factor",
            pretty(edit(
                serde_json::from_str(
                    &std::fs::read_to_string(common::case_path("sea_rest.json")).unwrap(),
                )
                .unwrap(),
                "/numerics/kernel",
                json!("wendland_c2"),
            )),
            vec!["sea.lattice_factor", "wendland_c2", "cubic spline"],
        ),
        (
            "a trailing comma",
            {
                let t = serde_json::to_string(&base()).unwrap();
                assert!(t.contains("\"min\":[0.0,0.0]}"), "{t}");
                t.replacen("\"min\":[0.0,0.0]}", "\"min\":[0.0,0.0],}", 1)
            },
            vec!["field `domain`", "trailing comma"],
        ),
        (
            "a point with three coordinates",
            pretty(edit(
                base(),
                "/sinks",
                json!([{ "point": [0.05, 0.03, 0.0],
                "method": "spr", "rate_m2_s": 1e-6 }]),
            )),
            vec!["sinks[0].point", "more values than the field takes"],
        ),
        (
            "a fill level a hair over the floor (it hung the validation)",
            pretty(edit(base(), "/water/0/fill_level_m", json!(1e-9))),
            vec!["seeds no fluid particle"],
        ),
        (
            "a medium shrunk to a speck",
            pretty(edit(
                base(),
                "/media/0/polygon",
                json!([[0.05, 0.05], [0.051, 0.05], [0.05, 0.051]]),
            )),
            vec!["media[0].polygon", "under a quarter of one lattice cell"],
        ),
        (
            "text after the closing brace",
            pretty(base()) + "garbage",
            vec!["text after the scene's closing brace"],
        ),
        (
            "a second object after the first",
            pretty(base()) + "{\"name\": 5}",
            vec!["text after the scene's closing brace"],
        ),
        (
            "gravity sideways",
            pretty(edit(base(), "/gravity", json!([9.81, 0.0]))),
            vec!["gravity", "must point down the y axis"],
        ),
        (
            "gravity up",
            pretty(edit(base(), "/gravity", json!([0.0, 9.81]))),
            vec!["gravity", "must point down the y axis"],
        ),
        (
            "a salt density no liquid has",
            pretty(edit(base(), "/fluids/salt/density", json!(1e30))),
            vec!["fluids.salt.density", "not a liquid's density"],
        ),
        (
            "outputs every picosecond",
            pretty(edit(base(), "/run/output_every_s", json!(1e-12))),
            vec!["run.output_every_s", "outputs over", "longer interval"],
        ),
        (
            "a fixed step of 1e-300 s",
            pretty(edit(base(), "/numerics/dt", json!({ "fixed_s": 1e-300 }))),
            vec!["numerics.dt.fixed_s", "steps to", "at most"],
        ),
        (
            "a domain corner at 1e30 m",
            pretty(edit(base(), "/domain/max", json!([1e30, 0.15]))),
            vec!["numerics.dx_m", "spacings", "larger dx"],
        ),
        (
            "a sink name with a comma",
            pretty(sink(
                json!({ "name": "a,b", "point": [0.05, 0.03], "method": "spr", "rate_m2_s": 1e-6 }),
            )),
            vec!["sinks[0].name", "letters, digits"],
        ),
        (
            "a sink name with a newline",
            pretty(sink(
                json!({ "name": "a\nb", "point": [0.05, 0.03], "method": "spr", "rate_m2_s": 1e-6 }),
            )),
            vec!["sinks[0].name", "letters, digits"],
        ),
        (
            "two sinks of one name",
            pretty(edit(
                base(),
                "/sinks",
                json!([
                    { "name": "w", "point": [0.03, 0.03], "method": "spr", "rate_m2_s": 1e-6 },
                    { "name": "w", "point": [0.07, 0.03], "method": "spr", "rate_m2_s": 1e-6 }
                ]),
            )),
            vec!["sinks[1].name", "names an earlier sink"],
        ),
        (
            "missing field",
            pretty({
                let mut v = base();
                v.as_object_mut().unwrap().remove("numerics");
                v
            }),
            vec!["missing field `numerics`"],
        ),
    ];
    assert!(cases.len() >= 15);
    // a file that is not UTF-8: the place of the first bad byte
    let mut bytes = pretty(base()).into_bytes();
    let at = bytes.iter().position(|&b| b == b'h').unwrap();
    bytes[at] = 0xff;
    std::fs::write(dir.join("bad_utf8.json"), &bytes).unwrap();
    let o = bin()
        .arg("validate")
        .arg(dir.join("bad_utf8.json"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("not UTF-8") && err.contains(".json:"),
        "{err}"
    );
    // a message that echoes a long value is cut
    let long = "x".repeat(200_000);
    let (out, _) = run_case(
        &dir,
        &pretty(edit(base(), "/numerics/kernel", json!(long))),
        &[],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.len() < 1_000 && err.contains("more characters"),
        "a {}-character message",
        err.len()
    );
    for (what, text, needles) in &cases {
        let (out, outdir) = run_case(&dir, text, &[]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{what}: exited 0");
        for n in needles {
            assert!(err.contains(n), "{what}: message {err:?} lacks {n:?}");
        }
        assert!(
            !err.contains("panicked") && !err.contains("backtrace"),
            "{what}: {err}"
        );
        assert!(!outdir.exists(), "{what}: an output directory was created");
        // validate says the same
        let v = bin()
            .arg("validate")
            .arg(dir.join("case.json"))
            .output()
            .unwrap();
        assert!(!v.status.success(), "{what}: validate accepted it");
    }
    // a missing file
    let out = bin()
        .args(["run", "/nonexistent/case.json", "--out"])
        .arg(dir.join("o"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("cannot read case file /nonexistent/case.json"),
        "{err}"
    );
    assert!(!dir.join("o").exists());
}

#[test]
fn validate_accepts_every_shipped_case() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("cases");
    let mut n = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().and_then(|s| s.to_str()) == Some("json") {
            let out = bin().arg("validate").arg(&p).output().unwrap();
            assert!(
                out.status.success(),
                "{}: {}",
                p.display(),
                String::from_utf8_lossy(&out.stderr)
            );
            n += 1;
        }
    }
    assert!(n >= 5);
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
    let png = dir.join("apex.png");
    let out = bin()
        .args(["plot", "--y", "apex_height_m", "--out"])
        .arg(&png)
        .arg(dir.join("a"))
        .arg(dir.join("b"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // a PNG file: its signature
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let out = bin()
        .args(["plot", "--y", "drawdown_m", "--out"])
        .arg(&png)
        .arg(dir.join("a"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no column drawdown_m"), "{err}");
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

/// `eisph validate` of a scene too large to seed in a moment checks it without seeding
/// (the lens at dx = 1e-4 m, some 4e7 particles, took 22 s and 3 GB to be called valid),
/// and says so; one it can seed it seeds and counts.
#[test]
fn validate_does_not_seed_a_huge_scene() {
    let lens = common::case_path("lens_stoeckl2012.json");
    let t0 = std::time::Instant::now();
    let o = bin()
        .arg("validate")
        .arg(&lens)
        .args(["--dx", "1e-4"])
        .output()
        .unwrap();
    let secs = t0.elapsed().as_secs_f64();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("without seeding"), "{out}");
    // generous against a loaded machine: the seeding took 22 s
    assert!(secs < 5.0, "validate took {secs:.1} s");
    let o = bin().arg("validate").arg(&lens).output().unwrap();
    assert!(String::from_utf8_lossy(&o.stdout).contains("fluid particles"));
}
