//! Salinity transport (eq 31-36) on the CPU path: diffusion against erfc, salt
//! conservation to round-off, and dispersion in a uniform Darcy flow.

mod common;

use common::case_with;
use eisph::cpu::CpuSim;
use eisph::run::Backend;
use eisph::scene::FLUID;
use eisph::Scene;
use serde_json::json;

/// erfc by Abramowitz and Stegun 7.1.26 (absolute error below 1.5e-7).
fn erfc(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.3275911 * x.abs());
    let y = t
        * (0.254829592
            + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429))))
        * (-x * x).exp();
    if x >= 0.0 {
        y
    } else {
        2.0 - y
    }
}

#[test]
fn diffusion_at_rest_follows_erfc() {
    let case = case_with("salt_diffusion.json", &[]);
    let mut sim = CpuSim::new(Scene::from_case(&case).unwrap());
    let de = 3.5e-5 * 0.39f64.powf(4.0 / 3.0);
    let spacing = 0.005 / 0.39f64.sqrt();
    let t = 50.0;
    sim.advance(t, u64::MAX).unwrap();
    let pt = &sim.scene.particles;
    let worst = (0..pt.len())
        .filter(|&i| pt.kind[i] == FLUID)
        .map(|i| (pt.c[i] - 0.5 * erfc((pt.x[i] - 0.2) / (2.0 * (de * t).sqrt()))).abs())
        .fold(0.0, f64::max);
    let width = 2.0 * 1.8124 * (de * t).sqrt();
    eprintln!(
        "diffusion: worst |C - erfc| = {worst:.4} with the 10-90 % front {:.1} spacings wide",
        width / spacing
    );
    assert!(
        width >= 10.0 * spacing,
        "the front must span 10 spacings for the test to mean anything"
    );
    // 2 % of the jump: the bound
    assert!(worst < 0.02, "profile error {worst}");
}

fn salt_drift(weight: &str, steps: u64) -> f64 {
    // two media of different porosity side by side, salt in one half: the pair form is
    // tested across the porosity jump
    let case = case_with(
        "salt_diffusion.json",
        &[
            ("/domain", json!({ "min": [0.0, 0.0], "max": [0.1, 0.08] })),
            (
                "/media",
                json!([
                    { "name": "coarse", "polygon": [[0.0, 0.0], [0.05, 0.0], [0.05, 0.08], [0.0, 0.08]], "porosity": 0.39, "conductivity_m_s": 4.5e-3 },
                    { "name": "fine", "polygon": [[0.05, 0.0], [0.1, 0.0], [0.1, 0.08], [0.05, 0.08]], "porosity": 0.25, "conductivity_m_s": 1.0e-3 }
                ]),
            ),
            (
                "/water",
                json!([
                    { "box": { "min": [0.0, 0.0], "max": [0.03, 0.08] }, "salinity": 1.0, "fill_level_m": 0.06 },
                    { "box": { "min": [0.0, 0.0], "max": [0.1, 0.08] }, "salinity": 0.0, "fill_level_m": 0.06 }
                ]),
            ),
            ("/numerics/salt_weight", json!(weight)),
            ("/numerics/dt", json!({ "fixed_s": 0.005 })),
        ],
    );
    let mut sim = CpuSim::new(Scene::from_case(&case).unwrap());
    let s0 = sim.scene.salt_volume();
    for _ in 0..steps {
        sim.step_with(0.005);
    }
    sim.check().unwrap();
    (sim.scene.salt_volume() - s0) / s0
}

#[test]
fn salt_is_conserved_to_round_off() {
    let conservative = salt_drift("conservative", 10_000);
    let paper = salt_drift("paper", 2_000);
    eprintln!("salt content drift across a porosity jump: conservative {conservative:.2e} (10 000 steps), paper's form {paper:.2e} (2 000 steps)");
    // f64 round-off: each step adds antisymmetric pair fluxes; 1e-9 is the bound,
    // far above the 1e-14 measured
    assert!(
        conservative.abs() < 1e-9,
        "conservative drift {conservative}"
    );
    // the paper's weight conserves sum V C, not the salt content, across the jump: it must
    // drift measurably, or the test does not tell the forms apart
    assert!(
        paper.abs() > 1e3 * conservative.abs().max(1e-15),
        "paper drift {paper}"
    );
}

/// Salt-weighted variances (x, y) and centre y of the salt distribution.
fn moments(s: &Scene) -> (f64, f64, f64) {
    let pt = &s.particles;
    let (mut w, mut mx, mut my) = (0.0, 0.0, 0.0);
    for i in (0..pt.len()).filter(|&i| pt.kind[i] == FLUID) {
        let q = pt.vp[i] * pt.c[i];
        w += q;
        mx += q * pt.x[i];
        my += q * pt.y[i];
    }
    let (mx, my) = (mx / w, my / w);
    let (mut vx, mut vy) = (0.0, 0.0);
    for i in (0..pt.len()).filter(|&i| pt.kind[i] == FLUID) {
        let q = pt.vp[i] * pt.c[i];
        vx += q * (pt.x[i] - mx).powi(2);
        vy += q * (pt.y[i] - my).powi(2);
    }
    (vx / w, vy / w, my)
}

#[test]
fn patch_variances_grow_as_two_d_t() {
    // the transport every step, and every 5 steps with their summed dt (5 dt stays far
    // under the dispersion limit, so the variances must grow as fast)
    for (form, every, tol) in [
        ("tensor", 1, 0.10),
        ("tensor", 5, 0.10),
        ("harmonic", 1, f64::INFINITY),
    ] {
        let case = case_with(
            "salt_patch.json",
            &[
                ("/numerics/dispersion_form", json!(form)),
                ("/numerics/dispersion_every_steps", json!(every)),
            ],
        );
        let mut sim = CpuSim::new(Scene::from_case(&case).unwrap());
        // after 1 s the column drains at its steady Darcy velocity K
        sim.advance(1.0, u64::MAX).unwrap();
        let (vx0, vy0, y0) = moments(&sim.scene);
        sim.advance(10.0, u64::MAX).unwrap();
        let (vx, vy, y1) = moments(&sim.scene);
        let u = 4.5e-3;
        let de = 0.0;
        let (d_l, d_t) = (de + 5e-3 * u, de + 2e-3 * u);
        let t = 9.0;
        let (rl, rt) = ((vy - vy0) / (2.0 * d_l * t), (vx - vx0) / (2.0 * d_t * t));
        eprintln!(
            "{form} form, transport every {every} steps: longitudinal {rl:.3}, transverse {rt:.3} of 2 D t; patch moved {:.4} m",
            y0 - y1
        );
        // the patch moves with the Darcy flow: K t / eps
        assert!(((y0 - y1) / (u * t / 0.39) - 1.0).abs() < 0.03);
        // 10 %: the bound (the paper's harmonic form is reported, not held to it)
        assert!(
            (rl - 1.0).abs() < tol && (rt - 1.0).abs() < tol,
            "{form}: {rl} {rt}"
        );
    }
}

#[test]
fn dispersion_calibration_is_exact_on_its_lattice_and_continuum_like() {
    let [a, b] = eisph::kernel::dispersion_calibration(
        eisph::kernel::Kernel::CubicSpline,
        1.0 / 1.2,
        1.0 / 1.2,
    );
    // the continuum values are 4 and 1; a coarse lattice shifts them, but not wildly
    assert!(a > 3.0 && a < 4.0 && b > 0.5 && b < 1.0, "{a} {b}");
    // isotropic D: the pair factor a D - 2 b D must be the Brookshaw 2 D (within the 1 %
    // the lattice's second moment is off)
    assert!((a - 2.0 * b - 2.0).abs() < 0.05, "a - 2b = {}", a - 2.0 * b);
}

/// Fresh beside salt in a closed porous box: salt runs right along the floor, fresh left
/// along the top, at the Darcy estimate K (drho/rho) / (2 eps).
#[test]
fn lock_exchange_toes_run_at_the_darcy_estimate() {
    let case = case_with("lock_exchange.json", &[]);
    let mut sim = CpuSim::new(Scene::from_case(&case).unwrap());
    let toes = |s: &Scene| {
        let r = eisph::diagnostics::row(s);
        let h = eisph::diagnostics::header(s);
        let col = |name: &str| r[h.iter().position(|c| c == name).unwrap()];
        (col("salt_max_x_m_y0.005"), col("fresh_min_x_m_y0.09"))
    };
    // from the release to 60 s, while the toes are far from the end walls (the tips slow
    // as the interface rotates toward the floor: from 20 to 120 s they ran at 0.75 and 0.58
    // of the estimate)
    let (s0, f0) = toes(&sim.scene);
    sim.advance(60.0, u64::MAX).unwrap();
    let (s1, f1) = toes(&sim.scene);
    let estimate = 1.0e-2 * (25.0 / 1012.5) / (2.0 * 0.39);
    let (vs, vf) = ((s1 - s0) / 60.0, (f0 - f1) / 60.0);
    eprintln!(
        "lock exchange: salt toe {vs:.3e} m/s, fresh toe {vf:.3e} m/s, estimate {estimate:.3e} m/s"
    );
    // both toes move the right way, each within 20 % of the estimate (the bound)
    assert!((vs / estimate - 1.0).abs() < 0.2, "salt toe {vs}");
    assert!((vf / estimate - 1.0).abs() < 0.2, "fresh toe {vf}");
}

/// Salt under fresh water in a porous box is a stable stratification: it stays at rest
/// (with the capped repulsion that `auto` chooses where salinity varies).
#[test]
fn stratified_salt_stays_at_rest() {
    let case = case_with("salt_rest.json", &[]);
    let mut sim = CpuSim::new(Scene::from_case(&case).unwrap());
    assert!(
        sim.scene.params.repulsion_cap.is_finite(),
        "auto must cap the repulsion here"
    );
    let depth = |s: &Scene| *eisph::diagnostics::row(s).last().unwrap();
    let d0 = depth(&sim.scene);
    sim.advance(2.0, u64::MAX).unwrap();
    let u = eisph::cpu::timestep::max_speed(&sim.scene);
    let moved = (depth(&sim.scene) - d0).abs();
    eprintln!("stratified rest: max speed {u:.2e} m/s, interface moved {moved:.2e} m");
    // the rest bounds of the single-fluid boxes: 1e-4 m/s; the interface within 1 mm
    assert!(u < 1e-4, "max speed {u}");
    assert!(moved < 1e-3, "interface moved {moved}");
    assert_eq!(eisph::diagnostics::particles_outside(&sim.scene), 0);
}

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

/// The isochlor diagnostic on fields set by hand in the stratified box: a step in C at x0
/// reads its 0.5 isochlor at x0 (the kernel is symmetric, so the interpolated step crosses
/// 0.5 half-way between the columns on either side), its 0.25 and 0.75 isochlors symmetric
/// about x0; a linear ramp reads each level where the ramp has it (Shepard interpolation of
/// a linear field is exact on the symmetric interior lattice); from the other wall the
/// mirrored step reads the same x0; a fresh line reads NaN. Tolerance 3 % of a column
/// (0.24 mm): the walk samples every dx / 10 (0.5 mm) and interpolates linearly between
/// samples, so a walk that returned its sample would be off by up to twice that.
#[test]
fn the_isochlor_lies_where_the_salinity_crosses_its_level() {
    use eisph::case::Side;
    use eisph::diagnostics::isochlor;
    let case = case_with("salt_rest.json", &[]);
    let mut scene = Scene::from_case(&case).unwrap();
    let spacing = scene.materials.lattice_at([0.1, 0.025])[0];
    let n = scene.particles.len();
    // a step between two columns of particles near x = 0.1
    let cols: Vec<f64> = {
        let mut v: Vec<f64> = (0..n).map(|i| scene.particles.x[i]).collect();
        v.sort_by(f64::total_cmp);
        v.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        v
    };
    let k = cols.iter().position(|&x| x > 0.1).unwrap();
    let x0 = 0.5 * (cols[k - 1] + cols[k]);
    let y = 0.025;
    for i in 0..n {
        scene.particles.c[i] = if scene.particles.x[i] > x0 { 1.0 } else { 0.0 };
    }
    let x50 = isochlor(&scene, y, 0.5, Side::Left);
    assert!(
        (x50 - x0).abs() < 0.03 * spacing,
        "step at {x0}: 0.5 isochlor at {x50}"
    );
    let (x25, x75) = (
        isochlor(&scene, y, 0.25, Side::Left),
        isochlor(&scene, y, 0.75, Side::Left),
    );
    assert!(x25 < x50 && x50 < x75, "{x25} {x50} {x75}");
    assert!(
        ((x25 + x75) / 2.0 - x0).abs() < 0.03 * spacing,
        "{x25} {x75} about {x0}"
    );
    // the mirrored step, walked from the right
    for i in 0..n {
        scene.particles.c[i] = 1.0 - scene.particles.c[i];
    }
    let xr = isochlor(&scene, y, 0.5, Side::Right);
    assert!(
        (xr - x0).abs() < 0.03 * spacing,
        "from the right: {xr} against {x0}"
    );
    // a ramp from 0 at x = 0.04 to 1 at x = 0.16
    let (xa, xb) = (0.04, 0.16);
    for i in 0..n {
        scene.particles.c[i] = ((scene.particles.x[i] - xa) / (xb - xa)).clamp(0.0, 1.0);
    }
    for level in [0.25, 0.5, 0.75] {
        let x = isochlor(&scene, y, level, Side::Left);
        let want = xa + level * (xb - xa);
        assert!(
            (x - want).abs() < 0.03 * spacing,
            "ramp level {level}: {x} against {want}"
        );
    }
    // a fresh line has no isochlor
    for i in 0..n {
        scene.particles.c[i] = 0.0;
    }
    assert!(isochlor(&scene, y, 0.5, Side::Left).is_nan());
}
