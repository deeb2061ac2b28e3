//! The CPU step held to physics: hydrostatics, Darcy's law, time-step limits and volume
//! budgets. Run with `cargo test --release` (they step thousands of times).

mod common;

use common::{case_with, hydrostatic_error};
use eisph::cpu::timestep::{check_fixed, max_speed};
use eisph::cpu::CpuSim;
use eisph::diagnostics::{particles_outside, row};
use eisph::run::Backend;
use eisph::{Error, Scene};
use serde_json::json;

fn run_to(case: &eisph::Case, t: f64) -> CpuSim {
    let scene = Scene::from_case(case).expect("scene");
    check_fixed(&scene).expect("dt within limits");
    let mut sim = CpuSim::new(scene);
    sim.advance(t, u64::MAX).expect("stable run");
    sim
}

fn rest_checks(name: &str) {
    let case = case_with(name, &[]);
    let sim0 = CpuSim::new(Scene::from_case(&case).unwrap());
    let v0 = sim0.scene.fluid_volume();
    let sim = run_to(&case, 2.0);
    let s = &sim.scene;
    let err = hydrostatic_error(s);
    let u = max_speed(s);
    eprintln!(
        "{name}: pressure L2 error {err:.4}, max speed {u:.3e} m/s, {} steps",
        s.state.step
    );
    // 2 %: the bound; the SPH gradient reads a linear field about 0.8-0.9 % off on
    // a lattice (docs/method.md), and the top rows' p = 0 sits within a row of the surface.
    assert!(err < 0.02, "{name}: pressure error {err}");
    // 1e-4 m/s: the bound for water at rest (intrinsic speed |u|/eps).
    assert!(u < 1e-4, "{name}: max speed {u}");
    assert_eq!(
        particles_outside(s),
        0,
        "{name}: particles outside the walls"
    );
    // No inflow or deletion: the fluid volume is a sum of constants, so only the order of
    // summation can change it (the sort reorders): 1e-12 relative.
    assert!(
        (s.fluid_volume() - v0).abs() < 1e-12 * v0,
        "{name}: volume changed"
    );
}

#[test]
fn hydrostatic_free_water_stays_at_rest() {
    rest_checks("hydrostatic_free.json");
}

#[test]
fn hydrostatic_porous_box_stays_at_rest() {
    rest_checks("hydrostatic_porous.json");
}

/// Mean vertical Darcy velocity of the fluid particles in a horizontal band.
fn mean_v(scene: &Scene, y0: f64, y1: f64) -> f64 {
    let pt = &scene.particles;
    let (mut s, mut n) = (0.0, 0);
    for i in 0..pt.len() {
        if pt.kind[i] == eisph::scene::FLUID && pt.y[i] > y0 && pt.y[i] < y1 {
            s += pt.uy[i];
            n += 1;
        }
    }
    s / n as f64
}

/// A saturated column drains through its open bottom under gravity alone: p = 0 at the
/// free surface and at the seepage face, head gradient 1, so the Darcy velocity is K.
#[test]
fn darcy_drainage_column_reaches_k() {
    for drag in ["semi_implicit", "explicit"] {
        let case = case_with("darcy_column.json", &[("/numerics/drag", json!(drag))]);
        let sim = run_to(&case, 2.0);
        let v = mean_v(&sim.scene, 0.1, 0.2);
        let k = 4.5e-3;
        eprintln!(
            "drainage column, {drag} drag: v = {v:.5e}, K = {k:.3e}, ratio {:.4}",
            -v / k
        );
        // 3 %: the bound for Darcy flow
        assert!((-v / k - 1.0).abs() < 0.03, "{drag}: v {v} against K {k}");
    }
}

/// A column under a draining pond: the head gradient comes from the pressure, not from
/// gravity alone; the Darcy velocity must follow K (L + H) / L_eff as the pond depth H falls.
#[test]
fn ponded_column_follows_darcy() {
    for drag in ["semi_implicit", "explicit"] {
        let case = case_with("darcy_ponded.json", &[("/numerics/drag", json!(drag))]);
        let scene = Scene::from_case(&case).unwrap();
        let mut sim = CpuSim::new(scene);
        // the porous column is 0.25 m long; its 2 cm porosity ramp above the top (in the
        // pond, where the drag falls linearly to 0) adds the series resistance of half its
        // width: L_eff = L + w/2
        let (l, k, top, w) = (0.25, 4.5e-3, 0.25, 0.02);
        let mut ratios = Vec::new();
        let mut t = 1.0;
        sim.advance(t, u64::MAX).unwrap();
        while t < 4.0 - 1e-9 {
            t += 0.5;
            sim.advance(t, u64::MAX).unwrap();
            let s = &sim.scene;
            let table = eisph::diagnostics::water_table(s, 0.04);
            let v = mean_v(s, 0.05, 0.15);
            let expect = k * (l + (table - top)) / (l + 0.5 * w);
            ratios.push(-v / expect);
        }
        let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
        eprintln!("ponded column, {drag} drag: v / (K i) = {ratios:.4?}, mean {mean:.4}");
        // 3 %: the bound; the free surface lags the pressure beneath it by 2-3 mm
        // (docs/method.md), about 1 % of the 0.28 m head here.
        assert!((mean - 1.0).abs() < 0.03, "{drag}: mean ratio {mean}");
        assert!(
            ratios.iter().all(|r| (r - 1.0).abs() < 0.05),
            "{drag}: {ratios:?}"
        );
    }
}

#[test]
fn fixed_dt_above_a_limit_is_refused() {
    let cases = [
        ("hydrostatic_free.json", "semi_implicit", 0.01, "open water"),
        ("hydrostatic_porous.json", "semi_implicit", 0.2, "porous"),
        ("hydrostatic_porous.json", "explicit", 0.01, "explicit drag"),
    ];
    for (name, drag, dt, limit) in cases {
        let case = case_with(
            name,
            &[
                ("/numerics/dt", json!({ "fixed_s": dt })),
                ("/numerics/drag", json!(drag)),
            ],
        );
        let scene = Scene::from_case(&case).unwrap();
        match check_fixed(&scene) {
            Err(Error::Invalid { field, reason }) => {
                assert_eq!(field, "numerics.dt.fixed_s");
                assert!(reason.contains(limit), "{name}: {reason}");
            }
            other => panic!("{name} at dt {dt}: expected a refusal, got {other:?}"),
        }
    }
}

/// The limits are real: just above them the runs fail, and the adaptive step (the
/// hydrostatic tests above) holds.
#[test]
fn stability_limits_are_where_the_runs_fail() {
    // open water: h/sqrt(g H) = 6.06e-3 s here; with the paper's gradient (eq 29) 0.8 of it
    // must blow up (0.6 held; the capped repulsion, the default, held even at 1.3, so the
    // refusal threshold is the conservative one of eq 29)
    let case = case_with(
        "hydrostatic_free.json",
        &[
            ("/numerics/dt", json!({ "fixed_s": 0.8 * 6.06e-3 })),
            ("/numerics/pressure_gradient", json!("symmetric")),
        ],
    );
    let mut sim = CpuSim::new(Scene::from_case(&case).unwrap());
    assert!(check_fixed(&sim.scene).is_err());
    match sim.advance(2.0, u64::MAX) {
        Err(Error::Unstable { .. }) => {}
        other => panic!("free water at 0.8 h/sqrt(gH) did not blow up: {other:?}"),
    }
    // porous: dx^2/(K H) = 0.0556 s; at 1.8 of it the box at rest falls apart with the
    // paper's full repulsion (the gain cap off); with the cap (the default) it stays at rest
    // (docs/method.md, "The repulsion's gain": the porous limit is the repulsion's overshoot)
    let porous = |cap: serde_json::Value| {
        let case = case_with(
            "hydrostatic_porous.json",
            &[
                ("/numerics/dt", json!({ "fixed_s": 0.1 })),
                ("/numerics/repulsion_gain_max", cap),
            ],
        );
        let mut sim = CpuSim::new(Scene::from_case(&case).unwrap());
        assert!(check_fixed(&sim.scene).is_err());
        match sim.advance(2.0, u64::MAX) {
            Err(Error::Unstable { .. }) => None,
            Err(e) => panic!("{e}"),
            Ok(_) => Some((
                particles_outside(&sim.scene),
                hydrostatic_error(&sim.scene),
                max_speed(&sim.scene),
                sim.scene.state.gain_capped,
            )),
        }
    };
    let failed = match porous(json!(null)) {
        None => true,
        Some((out, err, _, capped)) => {
            // without the cap no particle is counted as held by it
            assert_eq!(capped, 0);
            out > 0 || err > 0.1
        }
    };
    assert!(failed, "porous box at 1.8 dx^2/(K H) stayed at rest");
    let held = porous(json!(1.5));
    eprintln!("porous box at 1.8 dx^2/(K H), gain cap 1.5: (outside, error, speed) {held:?}");
    // the bounds of the rest tests above (rest_checks): 2 % pressure error, 1e-4 m/s; the
    // box measured 0.98 % and 7e-5 m/s at 2 s (settling: 1.5e-6 m/s at 14 s), without the
    // cap 3e-2 m/s
    let (out, err, speed, capped) = held.expect("the capped box blew up");
    assert!(out == 0 && err < 0.02 && speed < 1e-4, "{held:?}");
    // the cap holds the deep rows' repulsion at 1.8 times the porous limit (a = 5.4 at
    // the floor without it, 1.49 at the default 0.5): the last step counted some (the
    // diagnostic gain_capped)
    assert!(capped > 0, "{held:?}");
}

#[test]
fn inflow_particles_have_the_volume_of_the_fluid_particles_they_join() {
    // each case's zone is 2.5 rows of its medium's lattice thick (2 cm at dx/sqrt(eps) = 8
    // mm): rounded to 2 rows its particles were 25 % larger than the fluid particles below
    for name in [
        "recharge_box.json",
        "lens_stoeckl2012_sea_boundary.json",
        "lens_stoeckl2012_sea_boundary_dx15mm.json",
    ] {
        let case = case_with(name, &[]);
        let scene = Scene::from_case(&case).unwrap();
        let pt = &scene.particles;
        for (z, asked) in scene.zones.iter().zip(&case.inflows) {
            // the fluid particle nearest the zone's middle, on the medium's lattice
            let mid = [(z.a[0] + z.b[0]) / 2.0, (z.a[1] + z.b[1]) / 2.0];
            let nearest = (0..pt.len())
                .filter(|&i| pt.kind[i] == eisph::scene::FLUID)
                .min_by(|&a, &b| {
                    let d = |i: usize| (pt.x[i] - mid[0]).hypot(pt.y[i] - mid[1]);
                    d(a).total_cmp(&d(b))
                })
                .unwrap();
            // the zone's columns are fitted to its segment and the medium's lattice to its
            // box: the two spacings along the segment differ by up to half a column over
            // the segment's length (0.46 m / 57 columns: 0.1 %); 1 % allows for that
            let ratio = z.vp / pt.vp[nearest];
            eprintln!("{name}: zone '{}' particle volume / fluid particle volume {ratio:.4}, {} rows, {:.2} mm thick (asked {:.2})", asked.name, z.rows, 1e3 * z.thickness, 1e3 * asked.thickness_m);
            assert!((ratio - 1.0).abs() < 0.01, "{name}: ratio {ratio}");
            // at least as thick as asked, less at most 5 % of a row (the rounding's slack)
            let row = z.thickness / z.rows as f64;
            assert!(
                z.thickness >= asked.thickness_m - 0.05 * row,
                "{name}: {} m",
                z.thickness
            );
            assert!(
                z.thickness < asked.thickness_m + row,
                "{name}: {} m",
                z.thickness
            );
        }
    }
}

#[test]
fn inflow_adds_its_rate_and_deletion_removes_what_it_counts() {
    let case = case_with("recharge_box.json", &[]);
    let mut sim = CpuSim::new(Scene::from_case(&case).unwrap());
    let v0 = sim.scene.fluid_volume();
    let zone = sim.scene.zones[0].clone();
    let row_volume = zone.cols as f64 * zone.vp;
    for t in [1.0, 2.0, 3.0, 4.0] {
        sim.advance(t, u64::MAX).unwrap();
        let s = &sim.scene;
        // f64 budgets: what entered and left are sums of the same constants as the fluid
        // volume, so the balance closes to round-off
        let balance = s.fluid_volume() - (v0 + s.state.inflow_volume - s.state.deleted_volume);
        assert!(balance.abs() < 1e-12 * v0, "t {t}: balance {balance}");
        // a sum of converted volumes: equal to count x vp to summation round-off
        let conv = s.state.converted_count as f64 * zone.vp;
        assert!((s.state.inflow_volume - conv).abs() < 1e-12 * conv.max(v0));
        // inflow arrives a row at a time: within one row of rate x time
        let expect = zone.rate * (s.state.time - case.run.start_time_s);
        assert!(
            (s.state.inflow_volume - expect).abs() <= row_volume * (1.0 + 1e-9),
            "t {t}: inflow {} against rate x time {expect} (row {row_volume})",
            s.state.inflow_volume
        );
        let r = row(s);
        assert!(
            r[7].abs() < 1e-12 * v0,
            "diagnostic balance column {}",
            r[7]
        );
    }
    let s = &sim.scene;
    assert!(
        s.state.converted_count > 0 && s.state.deleted_count > 0,
        "the scene must both add and delete"
    );
    assert!(
        (s.state.deleted_volume - s.state.deleted_count as f64 * zone.vp).abs()
            < 1e-15 * s.state.deleted_volume.max(1.0) + 1e-18
    );
}

/// Largest displacement (m) of any particle from where it started.
fn max_displacement(scene: &Scene, start: &std::collections::HashMap<u32, (f64, f64)>) -> f64 {
    let pt = &scene.particles;
    (0..pt.len())
        .filter_map(|i| {
            start
                .get(&pt.id[i])
                .map(|&(x, y)| (pt.x[i] - x).hypot(pt.y[i] - y))
        })
        .fold(0.0, f64::max)
}

/// Mean relative pressure bias against rho g (column surface - y) of the particles within
/// 2 cm of a jump, two rows or more below the surface.
fn pressure_bias_near(scene: &Scene, near: impl Fn(f64, f64) -> bool) -> f64 {
    let pt = &scene.particles;
    let g = scene.params.g_abs;
    let spacing = |i: usize| (pt.vp[i] / pt.eps[i]).sqrt();
    let top = |x: f64, s: f64| {
        (0..pt.len())
            .filter(|&j| pt.kind[j] == eisph::scene::FLUID && (pt.x[j] - x).abs() < 0.5 * s)
            .map(|j| pt.y[j] + 0.5 * spacing(j))
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let (mut bias, mut scale) = (0.0, 0.0);
    for i in (0..pt.len()).filter(|&i| pt.kind[i] == eisph::scene::FLUID) {
        let s = spacing(i);
        let t = top(pt.x[i], s);
        if near(pt.x[i], pt.y[i]) && pt.y[i] < t - 2.0 * s {
            let expect = pt.rho[i] * g * (t - pt.y[i]);
            bias += pt.p[i] - expect;
            scale += expect;
        }
    }
    bias / scale
}

/// Water at rest across a porosity jump (eps 0.39 to open water, ramped over 2 cm outside
/// the medium, each lattice fitted to its own region, density relaxation 0.01 in the
/// medium), on both paths. The bounds: displacement under 3 mm and pressure bias
/// under 2 % near the jump over 2 s. Measured (CPU; the GPU within 0.06 mm): horizontal
/// jump 1.98 mm, vertical jump 2.93 mm (the top row in the ramp drifts towards the open
/// water; without the density relaxation 3.01 mm at 2 s, 10.6 mm at 4 s; with it 5.2 mm at
/// 4 s: docs/validation/rest-and-darcy.md). With the ramp inside the medium it moved 110 mm, with lattices fitted to
/// the domain 5 mm.
#[test]
fn porosity_jumps_stay_at_rest() {
    type Near = fn(f64, f64) -> bool;
    let cases: [(&str, Near); 2] = [
        ("jump_vertical.json", |x, _| (x - 0.1).abs() < 0.02),
        ("jump_horizontal.json", |_, y| (y - 0.05).abs() < 0.02),
    ];
    for (name, near) in cases {
        let case = case_with(name, &[]);
        for mut sim in common::backends("porosity_jumps_stay_at_rest", &case, 2.0) {
            let pt = &sim.scene().unwrap().particles;
            let start: std::collections::HashMap<u32, (f64, f64)> = (0..pt.len())
                .map(|i| (pt.id[i], (pt.x[i], pt.y[i])))
                .collect();
            sim.advance(2.0, u64::MAX).unwrap();
            let path = sim.name();
            let s = sim.scene().unwrap();
            let d = max_displacement(s, &start);
            let bias = pressure_bias_near(s, near);
            let u = max_speed(s);
            eprintln!("{name}, {path}: largest displacement {:.2} mm, pressure bias near the jump {:+.2} %, max speed {u:.2e} m/s after 2 s", d * 1e3, bias * 100.0);
            assert!(d < 3e-3, "{name}, {path}: displacement {d}");
            assert!(bias.abs() < 0.02, "{name}, {path}: pressure bias {bias}");
            assert_eq!(particles_outside(s), 0);
        }
    }
}

/// The paper's free-surface rule (p = 0 below a kernel-sum threshold) works but rings:
/// a prototype of the scheme measured 2-5e-2 m/s in free water at rest, the reason the
/// threshold-free rule is the default. Held here: stable, inside the walls, the pressure
/// hydrostatic within 10 % and the water slower than 0.1 m/s (measured: 2.4 % and 1.0e-2 m/s
/// in free water, 5.8 % and 3.6e-3 m/s in the porous box; this rule lets the top row sink
/// until its kernel sum reaches the threshold, so its p = 0 sits up to a row off the lattice
/// surface the error is measured from).
#[test]
fn paper_threshold_free_surface_runs_at_rest() {
    for name in ["hydrostatic_free.json", "hydrostatic_porous.json"] {
        let case = case_with(
            name,
            &[("/numerics/free_surface", json!({ "threshold": 0.85 }))],
        );
        let sim = run_to(&case, 2.0);
        let err = hydrostatic_error(&sim.scene);
        let u = max_speed(&sim.scene);
        eprintln!(
            "{name} with the 0.85 threshold: pressure L2 error {err:.4}, max speed {u:.2e} m/s"
        );
        assert!(err < 0.10 && u < 0.1, "{name}: {err} {u}");
        assert_eq!(particles_outside(&sim.scene), 0);
    }
}

/// Kinetic plus potential energy of the fluid (J per metre of thickness), the potential
/// from the floor.
fn mechanical_energy(s: &Scene) -> f64 {
    let pt = &s.particles;
    let g = s.params.g_abs;
    (0..pt.len())
        .filter(|&i| pt.kind[i] == eisph::scene::FLUID)
        .map(|i| {
            let u2 = (pt.ux[i] * pt.ux[i] + pt.uy[i] * pt.uy[i]) / (pt.eps[i] * pt.eps[i]);
            pt.m[i] * (0.5 * u2 + g * (pt.y[i] - s.params.domain_min[1]))
        })
        .sum()
}

/// A hard scene: the dam break (cases/dam_break.json) runs 1 s at the adaptive step with
/// the pressure clamp and the capped wall kick, and its water never gains energy (walls,
/// viscosity and the impact only take it away). Without the clamp it blows up at the
/// run-up, at 0.08 s.
#[test]
fn dam_break_holds_and_loses_energy() {
    let case = case_with("dam_break.json", &[]);
    let mut sim = CpuSim::new(Scene::from_case(&case).unwrap());
    let e0 = mechanical_energy(&sim.scene);
    // the energy that can be released: the column's centre of mass falls at most from
    // H/2 = 0.05 m to the half-depth of the water spread over the box, 0.025 m
    let released = e0 * (0.05 - 0.025) / 0.05;
    let n0 = sim.scene.fluid_count();
    let mut worst: f64 = f64::NEG_INFINITY;
    let mut kinetic_peak: f64 = 0.0;
    for k in 1..=20 {
        let t = 0.05 * k as f64;
        sim.advance(t, u64::MAX).unwrap();
        let s = &sim.scene;
        let e = mechanical_energy(s);
        worst = worst.max(e - e0);
        let pt = &s.particles;
        let kin: f64 = (0..pt.len())
            .map(|i| 0.5 * pt.m[i] * (pt.ux[i] * pt.ux[i] + pt.uy[i] * pt.uy[i]))
            .sum();
        kinetic_peak = kinetic_peak.max(kin);
        assert_eq!(particles_outside(s), 0, "t = {t}");
        assert_eq!(s.fluid_count(), n0, "t = {t}: water left the box");
        eprintln!(
            "dam break t = {t:.2}: (E - E0) / released {:.4}, kinetic / released {:.4}",
            (e - e0) / released,
            kin / released
        );
    }
    // the collapse happened: at its peak the water carried a good part of what it can release
    assert!(kinetic_peak > 0.3 * released, "kinetic peak {kinetic_peak}");
    // never more energy than at the start, to 1 % of what the collapse releases (the step's
    // pressure is an incompressible projection, which takes energy away, not adds it)
    assert!(
        worst <= 0.01 * released,
        "energy grew by {} of what the collapse releases",
        worst / released
    );
}

/// The Wendland C2 kernel (`numerics.kernel`) lets open water at rest settle. The square
/// lattice is not its equilibrium (it over-reads the lattice's kernel sum by 1.8 % at
/// h = 1.2 dx), so the water rearranges in its first seconds, then settles, its pressure
/// steady. The cubic spline's square lattice holds for 5 s, then rearranges (its top row
/// slides off the second) and keeps moving (docs/method.md, "Departures from the paper").
#[test]
fn wendland_open_water_settles_where_the_cubic_spline_keeps_moving() {
    let q = [0.05, 0.025];
    let mut seen = Vec::new();
    for kernel in ["cubic_spline", "wendland_c2"] {
        let case = case_with(
            "hydrostatic_free.json",
            &[("/numerics/kernel", json!(kernel))],
        );
        let mut sim = CpuSim::new(Scene::from_case(&case).unwrap());
        let mut p = Vec::new();
        for t in 1..=20 {
            sim.advance(t as f64, u64::MAX).expect("stable run");
            if t >= 10 {
                p.push(eisph::diagnostics::pressure_at(&sim.scene, q));
            }
        }
        let (lo, hi) = p
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        let p_rest = 1000.0 * 9.81 * (0.1 - q[1]);
        let (u, err) = (max_speed(&sim.scene), hydrostatic_error(&sim.scene));
        eprintln!(
            "{kernel}: at 20 s largest speed {u:.3e} m/s, L2 pressure error {err:.4}; \
             p at {q:?} over 10-20 s {lo:.2}-{hi:.2} Pa (hydrostatic {p_rest:.2})"
        );
        assert_eq!(particles_outside(&sim.scene), 0, "{kernel}");
        seen.push((u, (hi - lo) / p_rest, err));
    }
    let (cubic, wendland) = (seen[0], seen[1]);
    // settled: the pressure at depth steady to 0.2 % of rho g d over 10-20 s (measured
    // 0.03 %), where the cubic spline's swings by more than 0.5 % (measured 1.8 %)
    assert!(wendland.1 < 2e-3, "Wendland pressure swings {}", wendland.1);
    assert!(
        cubic.1 > 5e-3,
        "cubic spline pressure swings only {}",
        cubic.1
    );
    // and slower than the cubic spline at 20 s, under 1e-3 m/s (measured 3e-4 against
    // 1.7e-3): the rearrangement decays instead of going on
    assert!(
        wendland.0 < 1e-3 && wendland.0 < cubic.0,
        "speeds at 20 s: Wendland {} cubic {}",
        wendland.0,
        cubic.0
    );
    // 2 %: the bound for water at rest
    assert!(wendland.2 < 0.02, "Wendland pressure error {}", wendland.2);
}

/// Open water settled before the run (`numerics.settle`) stays at rest, on both kernels,
/// where the same water started on its seeding lattice rearranges within seconds. The
/// square lattice is a saddle of the scheme's forces: left on it, the cubic spline's water
/// stays under 3e-5 m/s for about 4 s and then moves at 1e-3 to 2e-2 m/s
/// (docs/notebook/2026-12-15-open-water-rest-and-shifting.md). Settled (damping 0.2 s,
/// until under 1e-8 m/s: 12.5 s on the cubic spline, 7.1 s on the Wendland), the largest
/// speed over the next 30 s was 5.0e-9 and 6.3e-9 m/s, the pressure at depth 0.24 % and
/// 0.22 % under hydrostatic, and the closest pair 0.79 and 0.89 of the spacing.
#[test]
fn settled_open_water_stays_at_rest_where_the_seeding_lattice_rearranges() {
    let q = [0.05, 0.025];
    let p_rest = 1000.0 * 9.81 * (0.1 - q[1]);
    let history = |case: &eisph::Case, settle: bool| {
        let seeded = Scene::from_case(case).unwrap();
        let scene = if settle {
            eisph::run::settled(case, seeded).expect("the water settles")
        } else {
            seeded
        };
        let mut sim = CpuSim::new(scene);
        let mut umax = 0.0f64;
        for k in 1..=60 {
            sim.advance(0.5 * k as f64, u64::MAX).expect("stable run");
            umax = umax.max(max_speed(&sim.scene));
        }
        (sim, umax)
    };
    for kernel in ["cubic_spline", "wendland_c2"] {
        // the case settles with a damping of 0.2 s until under 1e-8 m/s
        let case = case_with(
            "hydrostatic_free.json",
            &[("/numerics/kernel", json!(kernel))],
        );
        let (sim, umax) = history(&case, true);
        let p = eisph::diagnostics::pressure_at(&sim.scene, q);
        let closest = eisph::diagnostics::closest_pair(&sim.scene);
        eprintln!(
            "{kernel}, settled: largest speed over 30 s {umax:.2e} m/s, p at {q:?} {p:.2} Pa \
             (hydrostatic {p_rest:.2}), closest pair {closest:.2} of the spacing"
        );
        // the bounds for open water at rest: under 1e-4 m/s throughout, the
        // pressure at depth within 1 % of hydrostatic, no pair closer than 0.7 spacing
        assert!(umax < 1e-4, "{kernel}: largest speed {umax}");
        assert!((p / p_rest - 1.0).abs() < 0.01, "{kernel}: pressure {p}");
        assert!(closest > 0.7, "{kernel}: closest pair {closest}");
        assert_eq!(particles_outside(&sim.scene), 0, "{kernel}");
    }
    // the control: the same water started on its lattice (cubic spline) passes 1e-3 m/s
    let case = case_with("hydrostatic_free.json", &[]);
    let (_, umax) = history(&case, false);
    eprintln!("cubic spline, on the lattice: largest speed over 30 s {umax:.2e} m/s");
    assert!(umax > 1e-3, "unsettled water stayed at rest: {umax}");
}

/// Open water's pressure lag (`limits::OPEN_LAG`): open water 0.4 m wide and 0.1 m deep at
/// dx = 10 mm with one Jacobi sweep a step. Its adaptive step is the lag limit's (1.08e-3
/// s, omega tau = 0.2); settled, it stayed at rest: the largest speed over the next 20 s
/// was 1.3e-8 m/s, at their start (2.7e-10 m/s at 5 s, 1e-13 by 60 s). At a fixed 2.2e-3 s (omega tau = 0.39, just under the fixed step's refusal,
/// and 0.61 of the 3.6e-3 s the open-water limit alone gives) the lagging pressure feeds
/// its surface waves: the settling ended at 2.4e-7 m/s, not under 1e-8, and the water
/// moved at 8e-3 m/s by 5 s and at 1-5e-2 m/s to 60 s (4.4e-2 m/s over 20 s). The test
/// runs 20 s and asks for under 1e-7 m/s (8 times the measured) and over 1e-4 m/s (400
/// times under it).
#[test]
fn open_water_rests_under_the_pressure_lag_limit() {
    let edits = |dt: serde_json::Value| {
        let mut e = common::wide_open_water_edits();
        e.push(("/numerics/dt", dt));
        e
    };
    let largest_speed = |case: &eisph::Case| {
        let seeded = Scene::from_case(case).unwrap();
        let scene = eisph::run::settled(case, seeded).expect("the settling is stable");
        let mut sim = CpuSim::new(scene);
        let mut umax = 0.0f64;
        for k in 1..=40 {
            sim.advance(0.5 * k as f64, u64::MAX).expect("stable run");
            umax = umax.max(max_speed(&sim.scene));
        }
        (sim, umax)
    };
    let case = case_with("hydrostatic_free.json", &edits(json!({ "adaptive": {} })));
    // the log says that this limit sets the step, and not for the shipped box, which it
    // does not limit
    let lag_noted = |case: &eisph::Case| {
        let scene = eisph::run::seed(case).unwrap();
        scene
            .notes()
            .iter()
            .any(|n| n.contains("pressure-lag limit sets the step"))
    };
    assert!(lag_noted(&case), "no note of the lag limit");
    assert!(
        !lag_noted(&case_with("hydrostatic_free.json", &[])),
        "a note for the shipped box"
    );
    let (sim, umax) = largest_speed(&case);
    let lag = common::lag_step(&sim.scene);
    let dt = eisph::limits::dt(&sim.scene);
    eprintln!("under the lag limit (dt {dt:.3e} s, the lag's {lag:.3e}): largest speed over 20 s {umax:.2e} m/s");
    assert!(
        (dt / lag - 1.0).abs() < 1e-9,
        "the lag limit does not set the step: {dt} {lag}"
    );
    assert!(umax < 1e-7, "largest speed {umax}");
    assert_eq!(particles_outside(&sim.scene), 0);
    let case = case_with(
        "hydrostatic_free.json",
        &edits(json!({ "fixed_s": 2.2e-3 })),
    );
    let (_, umax) = largest_speed(&case);
    eprintln!("at a fixed 2.2e-3 s: largest speed over 20 s {umax:.2e} m/s");
    assert!(
        umax > 1e-4,
        "the lagging pressure did not move the water: {umax}"
    );
}

/// A confined aquifer at rest: a porous box filled to a closed top. Before the ghosts above
/// a closed top kept the top row's pressure and `auto` took the capped repulsion there,
/// its columns slid past each other and it blew up at 26 s (with the capped repulsion
/// alone at 1 158 s; docs/notebook/2026-12-22-confined-box.md). Now it settles: at the
/// confined step limit (0.05 s, max_s) the largest speed was 1.8e-6 m/s at 30 s, 4.1e-9 at
/// 60 s and 3e-16 from 630 s to 900 s; the test asks for under 2e-8 at 60 s and a tenfold
/// fall from 30 s, and the pressure rises with depth at rho g within 2.5 % between two
/// probes 5 cm apart. The level of a closed box's pressure is set by its start and drift
/// alone, so only the gradient is physics; the capped repulsion's difference form reads
/// a linear field times the arrangement's second moment B_yy, and the settled box reads
/// slopes of 0.981-0.984 rho g between probes 0.012-0.084 m (a B_yy of 1.016-1.019).
#[test]
fn a_confined_porous_box_stays_at_rest() {
    let case = common::case_with("hydrostatic_porous.json", &common::confined_box_edits());
    let scene = Scene::from_case(&case).unwrap();
    assert!(scene.params.confined, "the box is not read as confined");
    // no water table: the pressure's convergence over the column (src/limits.rs, CONFINED)
    let f = eisph::case::AdaptiveDt::default();
    let limits = eisph::cpu::timestep::static_limits(&scene.params, &scene.materials, &f, 0.1);
    assert!(limits
        .iter()
        .any(|l| l.name == eisph::limits::CONFINED_LIMIT));
    assert!(!limits.iter().any(|l| l.name.contains("water table")));
    let mut sim = CpuSim::new(scene);
    let mut at_30 = f64::NAN;
    while sim.time() < 60.0 - 1e-9 {
        let to = if sim.time() < 30.0 - 1e-9 { 30.0 } else { 60.0 };
        sim.step(to - sim.time()).unwrap();
        if (sim.time() - 30.0).abs() < 1e-9 {
            at_30 = eisph::cpu::timestep::max_speed(&sim.scene);
        }
    }
    let s = &sim.scene;
    let speed = eisph::cpu::timestep::max_speed(s);
    assert!(speed < 2e-8, "largest speed {speed:.3e} m/s at 60 s");
    assert!(
        speed < 0.1 * at_30,
        "not settling: {at_30:.3e} m/s at 30 s, {speed:.3e} at 60 s"
    );
    let (lo, hi) = (
        eisph::diagnostics::pressure_at(s, [0.1, 0.025]),
        eisph::diagnostics::pressure_at(s, [0.1, 0.075]),
    );
    let slope = (lo - hi) / (s.params.rho_fresh * s.params.g_abs * 0.05);
    assert!((slope - 1.0).abs() < 0.025, "dp/dy / (rho g) = {slope}");
}

/// Henry's aquifer (2 m x 1 m, eps 0.35, K = 0.01 m/s, dx 2.96 cm: 800 particles) full of sea
/// water under a closed top, no sea, on the adaptive step: at rest, the largest speed falls
/// under 1e-5 m/s by 400 s, 5 % of Henry's pore velocity (1.9e-4 m/s), so that a jitter does
/// not swamp the flow. The confined limit (src/limits.rs, CONFINED) gives 0.050 s, and the
/// box read 5e-7 m/s at 400 s at 0.05 s; the limit it replaced (0.1 s / K, 0.244 s) let it
/// jitter at 2.2e-4 m/s at 400 s (docs/notebook/2026-12-24-confined-step-limit.md).
#[test]
fn henrys_confined_aquifer_settles_on_the_adaptive_step() {
    let case = common::case_with(
        "hydrostatic_porous.json",
        &[
            ("/domain/max", json!([2.0, 1.0])),
            (
                "/media/0/polygon",
                json!([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]),
            ),
            ("/media/0/porosity", json!(0.35)),
            ("/media/0/conductivity_m_s", json!(0.01)),
            (
                "/fluids/salt",
                json!({"density": 1024.5, "viscosity": 0.001}),
            ),
            ("/water/0/box/max", json!([2.0, 1.0])),
            ("/water/0/salinity", json!(1.0)),
            (
                "/walls",
                json!({"left": "no_slip", "right": "free_slip", "bottom": "free_slip", "top": "free_slip"}),
            ),
            ("/numerics/dx_m", json!(0.02958)),
        ],
    );
    let scene = Scene::from_case(&case).unwrap();
    assert!(scene.params.confined, "the aquifer is not read as confined");
    let mut sim = CpuSim::new(scene);
    let mut steps = 0;
    while sim.time() < 400.0 - 1e-9 {
        sim.step(400.0 - sim.time()).unwrap();
        steps += 1;
    }
    let dt = 400.0 / steps as f64;
    assert!(dt < 0.06, "the adaptive step averaged {dt:.3} s");
    let speed = eisph::cpu::timestep::max_speed(&sim.scene);
    assert!(
        speed < 1e-5,
        "largest speed {speed:.3e} m/s at 400 s (dt {dt:.3} s)"
    );
}
