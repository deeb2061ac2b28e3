//! Broken scenes get clear errors on the command line (and leave no output behind), and
//! `eisph validate` accepts every shipped case and checks a huge scene without seeding it.

mod common;

use common::{base, edit, run_case};
use serde_json::{json, Value};
use std::path::PathBuf;
use std::process::Command;

fn bin() -> Command {
    common::bin()
}

fn scratch(name: &str) -> PathBuf {
    common::scratch("cli_errors", name)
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
            // accepted before, and every open-water particle took the ramp's porosity
            "a ramp wider than the domain",
            pretty(edit(base(), "/media/0/ramp_width_m", json!(60.0))),
            vec!["media[0].ramp_width_m", "wider than the domain"],
        ),
        (
            // the media's check of a polygon against its lattice cell came first and
            // named the polygon
            "negative dx of a metre",
            pretty(edit(base(), "/numerics/dx_m", json!(-1.0))),
            vec!["numerics.dx_m", "positive"],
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
            "settling shorter than its damping",
            pretty(edit(
                base(),
                "/numerics/settle",
                json!({ "time_s": 1.0, "damping_s": 0.2 }),
            )),
            vec!["numerics.settle.time_s", "under ten damping times"],
        ),
        (
            "settling with no damping",
            pretty(edit(
                base(),
                "/numerics/settle",
                json!({ "damping_s": 0.0 }),
            )),
            vec!["numerics.settle.damping_s", "positive"],
        ),
        (
            "settling to a negative speed",
            pretty(edit(
                base(),
                "/numerics/settle",
                json!({ "speed_m_s": -1.0 }),
            )),
            vec!["numerics.settle.speed_m_s", "positive"],
        ),
        (
            "settling with an unknown field",
            pretty(edit(base(), "/numerics/settle", json!({ "steps": 100 }))),
            vec!["numerics.settle", "steps"],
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
