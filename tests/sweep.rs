//! The lens's recharge sweep: the Dupuit-Ghyben-Herzberg depths it draws beside the runs, a
//! case read back bit for bit from a run's manifest (how an earlier run is known to be of
//! the same case), and the `eisph sweep` command.

mod common;

use common::case_with;
use serde_json::json;

/// The strip-island formula against a hand calculation: with the paper's K, densities and
/// recharge, a recharged half-width of 0.49 m gives z0 = alpha L sqrt(W / (K (1 + alpha)))
/// = 0.17 m.
#[test]
fn dupuit_ghyben_herzberg_depth_matches_the_numerics_check() {
    let case = case_with("lens_stoeckl2012.json", &[]);
    let mut c = case.clone();
    c.inflows[0].segment = [[0.51, 0.33], [1.0, 0.33]];
    let (z0, l) = eisph::sweep::dupuit_depth(&c, 1.33e-5).unwrap();
    assert!((l - 0.49).abs() < 1e-12);
    // the hand calculation's two digits
    assert!((z0 - 0.17).abs() < 0.005, "z0 {z0}");
}

/// The strip island with its unrecharged beach: both lens cases put the shoreline (the
/// island's outline at sea level) at x = 0.5 m, the free sea on the sloped flank and the sea
/// boundary at its wall, 0.04 m seaward of the recharge zone; with no beach the two curves
/// are the same.
#[test]
fn dupuit_ghyben_herzberg_with_beach_finds_the_shoreline() {
    for name in [
        "lens_stoeckl2012.json",
        "lens_stoeckl2012_sea_boundary.json",
    ] {
        let c = case_with(name, &[]);
        let (z0, l) = eisph::sweep::dupuit_depth(&c, 1.33e-5).unwrap();
        let (zb, b) = eisph::sweep::dupuit_depth_with_beach(&c, 1.33e-5).unwrap();
        assert!((b - 0.04).abs() < 1e-9, "{name}: beach {b}");
        // z scales with the effective half-width sqrt(L^2 + 2 L b)
        let ratio = ((l * l + 2.0 * l * b).sqrt() / l, zb / z0);
        assert!((ratio.0 - ratio.1).abs() < 1e-12, "{name}: {ratio:?}");
        eprintln!("{name}: strip island {z0:.4} m, with the beach {zb:.4} m");
        // Glover's outflow gap: the interface meets the shoreline at Q / (K delta) =
        // alpha W L / K (5.7 cm here) instead of 0, which adds in quadrature
        let (zg, bg) = eisph::sweep::dupuit_glover_depth(&c, 1.33e-5).unwrap();
        let alpha = c.fluids.fresh.density / (c.fluids.salt.density - c.fluids.fresh.density);
        let gap = alpha * 1.33e-5 * l / c.media[0].conductivity_m_s.unwrap();
        assert!((gap - 0.0570).abs() < 1e-4, "{name}: gap {gap}");
        assert!(
            bg == b && (zg * zg - zb * zb - gap * gap).abs() < 1e-12,
            "{name}: {zg}"
        );
        eprintln!("{name}: with Glover's outflow gap {zg:.4} m");
        let mut c = c.clone();
        c.inflows[0].segment[0][0] = 0.5;
        let (z0, _) = eisph::sweep::dupuit_depth(&c, 1.33e-5).unwrap();
        let (zb, b) = eisph::sweep::dupuit_depth_with_beach(&c, 1.33e-5).unwrap();
        assert!(
            b.abs() < 1e-12 && (zb - z0).abs() < 1e-15,
            "{name}: {b} {zb} {z0}"
        );
    }
}

/// Without a shoreline seaward of the recharge zone the beach curve is an error that names
/// the island's outline (or the missing sea level), not a beach of 0 drawn under its name;
/// the plain curve needs no shoreline and still comes.
#[test]
fn dupuit_ghyben_herzberg_with_beach_needs_a_shoreline() {
    let c = case_with("lens_stoeckl2012_sea_boundary.json", &[]);
    // a sea above the island's top (0.36 m): the outline never meets sea level
    let mut drowned = c.clone();
    drowned.sea.as_mut().expect("the case has a sea").level_m = 0.37;
    assert!(eisph::sweep::dupuit_depth(&drowned, 1.33e-5).is_ok());
    let e = eisph::sweep::dupuit_depth_with_beach(&drowned, 1.33e-5)
        .expect_err("no shoreline")
        .to_string();
    assert!(
        e.contains("media[0].polygon") && e.contains("sea level"),
        "{e}"
    );
    // no sea and no lens diagnostic: no sea level to find a shoreline at
    let mut bare = c.clone();
    bare.sea = None;
    bare.diagnostics.clear();
    let e = eisph::sweep::dupuit_depth_with_beach(&bare, 1.33e-5)
        .expect_err("no sea level")
        .to_string();
    assert!(e.contains("diagnostics") && e.contains("sea level"), "{e}");
    // the free-sea island mirrored (sea on the right, centre on the left wall): its outline
    // meets sea level on the symmetry wall at the zone's end, which is no shoreline
    let free = case_with("lens_stoeckl2012.json", &[]);
    let mut mirrored = free.clone();
    let w = free.domain.max[0] + free.domain.min[0];
    for v in mirrored.media[0].polygon.iter_mut() {
        v[0] = w - v[0];
    }
    mirrored.media[0].polygon.reverse();
    for v in mirrored.inflows[0].segment.iter_mut() {
        v[0] = w - v[0];
    }
    let e = eisph::sweep::dupuit_depth_with_beach(&mirrored, 1.33e-5)
        .expect_err("the symmetry wall is no shoreline")
        .to_string();
    assert!(
        e.contains("media[0].polygon") && e.contains("side wall"),
        "{e}"
    );
    // the sea boundary with its sea on the right
    let mut right = c.clone();
    right.sea.as_mut().expect("the case has a sea").side = eisph::case::Side::Right;
    let e = eisph::sweep::dupuit_depth_with_beach(&right, 1.33e-5)
        .expect_err("sea on the right")
        .to_string();
    assert!(e.contains("sea.side"), "{e}");
}

/// A run's manifest holds its case as JSON, and a later run (or the sweep) compares that
/// with its own case to decide whether the earlier run is of the same case: every number
/// must read back to the bits it was written from, including long ones like the products
/// the sweep makes (the reading must not be one ulp off).
#[test]
fn case_json_reads_back_bit_for_bit() {
    let case = case_with("lens_stoeckl2012_sea_boundary.json", &[]);
    let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut worst = 0usize;
    for k in 0..2000i32 {
        // values over many magnitudes with all 53 bits used
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let unit = (state >> 11) as f64 / (1u64 << 53) as f64;
        let v = unit * 10f64.powi(k % 24 - 12);
        let mut c = case.clone();
        c.run.end_time_s = v;
        c.inflows[0].velocity_m_s = [0.0, -1.33e-5 * (1.0 + unit)];
        let once = serde_json::to_value(&c).unwrap().to_string();
        let back: serde_json::Value = serde_json::from_str(&once).unwrap();
        // (compared as text: a Value compared with a String would test for a JSON string)
        let twice = back.to_string();
        if twice != once {
            worst += 1;
        }
    }
    assert_eq!(worst, 0, "{worst} of 2000 cases did not read back the same");
}

/// Runs the eisph command with these arguments: (success, stderr).
fn eisph(args: &[&str]) -> (bool, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_eisph"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

/// A sweep whose island has no shoreline stops with the error before it runs any rate.
#[test]
fn sweep_without_a_shoreline_stops_before_running() {
    let dir = std::env::temp_dir().join(format!("eisph-sweep-drowned-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let text =
        std::fs::read_to_string(common::case_path("lens_stoeckl2012_sea_boundary.json")).unwrap();
    let mut json: serde_json::Value = serde_json::from_str(&text).unwrap();
    json["sea"]["level_m"] = json!(0.37);
    let case = dir.join("drowned.json");
    std::fs::write(&case, serde_json::to_string(&json).unwrap()).unwrap();
    let out = dir.join("out");
    let args = [
        "sweep",
        case.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--end-time",
        "0.01",
        "--backend",
        "cpu",
        "--quiet",
    ];
    let (ok, log) = eisph(&args);
    // the sea level above the island's sand at the sea's wall is refused either by the
    // sweep's shoreline check or, first, by the sea's own (open water beside its wall)
    assert!(
        !ok && (log.contains("media[0].polygon") || log.contains("open water beside it")),
        "{log}"
    );
    assert!(!out.exists(), "a rate ran before the error");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The sweep command writes one run per rate, the CSV and the plot, and reuses complete
/// runs of the same case.
#[test]
fn sweep_writes_runs_csv_and_plot() {
    let dir = std::env::temp_dir().join(format!("eisph-sweep-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let lens = common::case_path("lens_stoeckl2012.json");
    let (lens, out) = (lens.to_str().unwrap(), dir.to_str().unwrap());
    let sweep = |end: &str, extra: &[&str]| {
        let mut args = vec!["sweep", lens, "--out", out, "--end-time", end];
        args.extend(["--rates", "6.65e-6,1.33e-5", "--backend", "cpu", "--quiet"]);
        args.extend(extra);
        eisph(&args)
    };
    let (ok, log) = sweep("0.01", &[]);
    assert!(ok, "{log}");
    let csv = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(
        rows[0],
        "recharge_m_s,lens_depth_max_m,dupuit_ghyben_herzberg_m,dupuit_ghyben_herzberg_beach_m,dupuit_ghyben_herzberg_beach_glover_m"
    );
    assert_eq!(rows.len(), 3);
    // the analytic column grows as sqrt(W): doubling W multiplies it by sqrt(2)
    let a: Vec<f64> = rows[1..]
        .iter()
        .map(|r| r.split(',').nth(2).unwrap().parse().unwrap())
        .collect();
    assert!((a[1] / a[0] - 2f64.sqrt()).abs() < 1e-6);
    // the beach column: the lens case's 0.04 m beach (shoreline 0.5 m, zone from 0.54 m)
    // lengthens the effective half-width to sqrt(0.46^2 + 2 0.46 0.04) = 0.4984 m
    let b: Vec<f64> = rows[1..]
        .iter()
        .map(|r| r.split(',').nth(3).unwrap().parse().unwrap())
        .collect();
    assert!((b[1] / a[1] - 0.4984f64 / 0.46).abs() < 1e-3, "{b:?} {a:?}");
    // the Glover column: its gap grows as W and the beach term as sqrt(W), so doubling W
    // multiplies it by more than sqrt(2) and less than 2; it is never under the beach column
    let g: Vec<f64> = rows[1..]
        .iter()
        .map(|r| r.split(',').nth(4).unwrap().parse().unwrap())
        .collect();
    let rg = g[1] / g[0];
    assert!(
        rg > 2f64.sqrt() && rg < 2.0 && g[0] > b[0] && g[1] > b[1],
        "{g:?} {b:?}"
    );
    assert_eq!(&std::fs::read(dir.join("sweep.png")).unwrap()[1..4], b"PNG");
    assert!(dir
        .join("recharge_1.330e-5")
        .join("diagnostics.csv")
        .exists());

    // the same sweep again reuses both complete runs and writes the same CSV; a longer end
    // time is another case, which does not replace the earlier runs unless forced
    let (ok, log) = sweep("0.01", &[]);
    assert!(ok, "{log}");
    assert_eq!(log.matches("reusing the complete run").count(), 2, "{log}");
    assert_eq!(std::fs::read_to_string(dir.join("sweep.csv")).unwrap(), csv);
    let (ok, log) = sweep("0.02", &[]);
    assert!(
        !ok && log.contains("that run had a different case"),
        "{log}"
    );
    let (ok, log) = sweep("0.02", &["--force"]);
    assert!(ok, "{log}");
    assert_eq!(log.matches("reusing").count(), 0, "{log}");
    assert_eq!(
        log.matches("running on the cpu backend").count(),
        2,
        "{log}"
    );
    // a run of the case itself is the sweep's run at the case's own recharge
    let _ = std::fs::remove_dir_all(&dir);
    let own = dir.join("recharge_1.330e-5");
    let (ok, log) = eisph(&[
        "run",
        lens,
        "--out",
        own.to_str().unwrap(),
        "--end-time",
        "0.02",
        "--backend",
        "cpu",
        "--quiet",
    ]);
    assert!(ok, "{log}");
    let (ok, log) = sweep("0.02", &[]);
    assert!(ok, "{log}");
    assert_eq!(log.matches("reusing").count(), 1, "{log}");
    // a run that did not complete is run again, not reused
    let manifest = dir.join("recharge_6.650e-6").join("eisph-run.json");
    let m = std::fs::read_to_string(&manifest).unwrap();
    assert!(m.contains("\"complete\""));
    std::fs::write(&manifest, m.replace("\"complete\"", "\"failed\"")).unwrap();
    let (ok, log) = sweep("0.02", &[]);
    assert!(ok, "{log}");
    assert_eq!(log.matches("reusing").count(), 1, "{log}");
    assert_eq!(
        log.matches("running on the cpu backend").count(),
        1,
        "{log}"
    );
    // a run made before a field with a default existed is still the same case
    let manifest = dir.join("recharge_1.330e-5").join("eisph-run.json");
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&manifest).unwrap()).unwrap();
    let numerics = m["case"]["numerics"].as_object_mut().unwrap();
    assert!(numerics.remove("negative_pressure").is_some());
    std::fs::write(&manifest, m.to_string()).unwrap();
    let (ok, log) = sweep("0.02", &[]);
    assert!(ok, "{log}");
    assert_eq!(log.matches("reusing").count(), 2, "{log}");

    // --jobs 2 runs the two rates in two processes at once, then collects them: the same
    // depths as the runs in this process
    let depths = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    let (ok, log) = sweep("0.02", &["--jobs", "2", "--force"]);
    assert!(ok, "{log}");
    assert!(log.contains("sweep: 2 jobs of"), "{log}");
    assert_eq!(
        log.matches("running on the cpu backend").count(),
        2,
        "{log}"
    );
    assert_eq!(log.matches("reusing").count(), 2, "{log}");
    assert_eq!(
        std::fs::read_to_string(dir.join("sweep.csv")).unwrap(),
        depths
    );
    let _ = std::fs::remove_dir_all(&dir);
}
