//! The sea boundary at dt = 2e-2 s, on the CPU path and on the GPU path (on whatever
//! adapter wgpu finds; skipped without one, unless EISPH_REQUIRE_GPU=1): a porous box at
//! sea level stays at rest, a box whose water table starts above sea level drains towards
//! it as the linearised 2D Darcy solution says, and salt water enters a fresh box as a
//! wedge. Run with `cargo test --release`.

mod common;

use common::{backends, case_with, hydrostatic_error};
use eisph::cpu::CpuSim;
use eisph::diagnostics::{particles_outside, water_table};
use eisph::run::Backend;
use eisph::Scene;
use serde_json::json;

/// The exchange's balances close to f64 round-off on the CPU. On the GPU each step's
/// fluxes are f32, but every budget sums the same f32 numbers in two-f32 words (about 48
/// bits), so the balance closes to their rounding: 2^-48 per add over some 4e5 adds in the
/// intrusion is 2e-12 of the volume exchanged as a random walk; the bound is 1e-10
/// (measured 6e-15; 3e-5 while lavapipe folded the two-sum's low word away, ds.wgsl).
fn balance_tolerance(name: &str, b: &eisph::scene::SeaBudget) -> f64 {
    if name == "cpu" {
        1e-12
    } else {
        1e-10 * (b.int_in + b.int_out)
    }
}

#[test]
fn porous_box_at_sea_level_stays_at_rest() {
    let case = case_with("sea_rest.json", &[]);
    for mut sim in backends("porous_box_at_sea_level_stays_at_rest", &case, 20.0) {
        let n0 = sim.scene().unwrap().fluid_count() as f64;
        sim.advance(20.0, u64::MAX).unwrap();
        let name = sim.name();
        let s = sim.scene().unwrap();
        let speed = eisph::cpu::timestep::max_speed(s);
        let err = hydrostatic_error(s);
        let n = s.fluid_count() as f64;
        eprintln!(
            "sea boundary at rest, 20 s, {name}: max speed {speed:.2e} m/s, pressure L2 error {:.3} %, particles {n0} -> {n}, exchanged out {:.2e} in {:.2e} m^2",
            100.0 * err,
            s.state.sea.int_out,
            s.state.sea.int_in
        );
        // the bounds: speeds about 1e-5 m/s, pressure within 1 %, count within 1 %
        assert!(speed < 2e-5, "{name}: max speed {speed}");
        assert!(err < 0.01, "{name}: pressure L2 error {err}");
        assert!((n - n0).abs() <= 0.01 * n0, "{name}: particles {n0} -> {n}");
        assert_eq!(particles_outside(s), 0);
    }
}

#[test]
fn box_drains_to_sea_level_as_darcy_says() {
    let case = case_with("sea_drainage.json", &[]);
    let sea = case.sea.unwrap();
    for mut sim in backends("box_drains_to_sea_level_as_darcy_says", &case, 40.0) {
        let name = sim.name();
        let x_far = 0.02;
        // the lattice's own starting table (rows 8 mm apart: 0.144 m for the 0.1476 m asked)
        let eta0 = water_table(sim.scene().unwrap(), x_far) - sea.level_m;
        let mut worst: f64 = 0.0;
        for t in [10.0, 20.0, 40.0] {
            sim.advance(t, u64::MAX).unwrap();
            let got = water_table(sim.scene().unwrap(), x_far);
            let want = eisph::diagnostics::sea_drainage_table(&case, eta0, t)
                .expect("a drainage box with a sea and a conductivity");
            eprintln!("{name}: t = {t} s: table {got:.5} m, Darcy {want:.5} m");
            worst = worst.max((got - want).abs());
        }
        let s = sim.scene().unwrap();
        let vp = s.particles.vp[0];
        eprintln!(
            "drainage, {name}: worst {:.2} mm; outflow integral {:.3e}, deleted {:.3e} ({} particles); inflow integral {:.3e}, inserted {:.3e}",
            worst * 1e3,
            s.state.sea.int_out,
            s.state.sea.deleted,
            s.state.sea.deleted_count,
            s.state.sea.int_in,
            s.state.sea.inserted
        );
        // the bound: 3 mm (the base scheme keeps a draining surface 2-3 mm high)
        assert!(
            worst < 3e-3,
            "{name}: table off the Darcy solution by {worst} m"
        );
        // the particles deleted and inserted follow the exchange's integral: what is held
        // back is under one particle's volume, and the balance closes to round-off
        let b = &s.state.sea;
        let gap = (b.int_in - b.int_out) - (b.inserted - b.deleted + b.held);
        let tol = balance_tolerance(&name, b);
        assert!(gap.abs() < tol, "{name}: exchange balance off by {gap}");
        assert!(
            b.held.abs() <= vp,
            "{name}: held {} of a particle volume {vp}",
            b.held
        );
        assert_eq!(particles_outside(s), 0);
    }
}

/// A fresh box at sea level beside a salt sea: salt enters at the bottom by the sea and a
/// wedge forms, its toe running along the floor.
#[test]
fn salt_wedge_enters_a_fresh_box() {
    let case = case_with("sea_intrusion.json", &[]);
    for mut sim in backends("salt_wedge_enters_a_fresh_box", &case, 240.0) {
        let name = sim.name();
        let col = |s: &Scene, c: &str| {
            let h = eisph::diagnostics::header(s);
            eisph::diagnostics::row(s)[h.iter().position(|x| x == c).unwrap()]
        };
        sim.advance(60.0, u64::MAX).unwrap();
        let s = sim.scene().unwrap();
        let (floor60, mid60) = (col(s, "salt_min_x_m_y0.005"), col(s, "salt_min_x_m_y0.06"));
        sim.advance(240.0, u64::MAX).unwrap();
        let s = sim.scene().unwrap();
        let (floor240, mid240) = (col(s, "salt_min_x_m_y0.005"), col(s, "salt_min_x_m_y0.06"));
        // the porous gravity current's toe speed K (drho/rho) / (2 eps), as the lock exchange
        let estimate = 4.5e-3 * (25.0 / 1012.5) / (2.0 * 0.39);
        let speed = (floor60 - floor240) / 180.0;
        eprintln!(
            "intrusion, {name}: toe on the floor {floor60:.4} m at 60 s, {floor240:.4} m at 240 s ({:.2} of the Darcy estimate); at mid-depth {mid60:.4} m, {mid240:.4} m",
            speed / estimate
        );
        // within a minute salt stands on the floor by the sea, farther out than at
        // mid-depth (NaN there: no salt yet)
        assert!(
            floor60 < 0.2 - 0.01,
            "{name}: no salt on the floor at 60 s: {floor60}"
        );
        assert!(
            mid60.is_nan() || mid60 > floor60,
            "{name}: no wedge at 60 s"
        );
        assert!(
            mid240.is_nan() || mid240 > floor240 + 0.01,
            "{name}: no wedge at 240 s"
        );
        // the toe runs at the estimate's order: the lock exchange's toes ran at 0.6 to 1.0
        // of it, slowing as the interface tilts; the bounds allow for the band, which the
        // sea water enters as a whole
        assert!(
            speed > 0.4 * estimate && speed < 1.3 * estimate,
            "{name}: toe speed {speed} m/s against {estimate} m/s"
        );
        // salt: what the aquifer holds plus what is held in transit is what came in less
        // what went out
        let b = &s.state.sea;
        let tol = balance_tolerance(&name, b);
        // on the GPU each particle's salinity is an f32 that dispersion and the exchange
        // update every step: at most 6e-8 of a particle's salt (C vp <= 2.5e-5 m^2) per
        // update, 4.8e6 updates (every particle, every step) as a random walk, 3e-9 m^2 or
        // 1.6e-6 of the salt that came in; the bound is 1e-5 (measured 1e-11 to 6e-7;
        // 5.7e-5 while the two-sum's low word was lost, ds.wgsl)
        let salt_tol = if name == "cpu" { tol } else { 1e-5 * b.salt_in };
        let salt_gap = s.salt_volume() + b.held_salt - (b.salt_in - b.salt_out);
        assert!(
            salt_gap.abs() < salt_tol,
            "{name}: salt balance off by {salt_gap}"
        );
        let gap = (b.int_in - b.int_out) - (b.inserted - b.deleted + b.held);
        eprintln!(
            "{name}: salt balance {salt_gap:.2e} of {:.2e} in, exchange balance {gap:.2e} of {:.2e} m^2 exchanged",
            b.salt_in,
            b.int_in + b.int_out
        );
        assert!(gap.abs() < tol, "{name}: exchange balance off by {gap}");
        assert_eq!(particles_outside(s), 0);
    }
}

/// The mean kernel sum of the sea-boundary lens island's interior, clear of the sea face
/// (two band widths at 15 mm), the centre wall, the floor and, below `top` (m), the water
/// table; and how many particles it averages.
fn island_kernel_sum(sim: &CpuSim, top: f64) -> (f64, usize) {
    let pt = &sim.scene.particles;
    let inside: Vec<f64> = (0..pt.len())
        .filter(|&i| {
            pt.kind[i] == eisph::scene::FLUID
                && (0.6..0.95).contains(&pt.x[i])
                && (0.03..top).contains(&pt.y[i])
        })
        .map(|i| sim.work.ksum[i])
        .collect();
    (
        inside.iter().sum::<f64>() / inside.len() as f64,
        inside.len(),
    )
}

/// Density relaxation (numerics.density_relaxation). The 5 mm sea-boundary lens's island
/// settles denser than its lattice in its first 20 s, before the recharge zone has released
/// a row (mean kernel sum 1.008), and the divergence form of the pressure equation does
/// not see a packing once formed. With beta = 0.01 it stays within 1e-3 of the lattice's 1.
/// The sea's lattice factor is held at 1.008, at which this was measured: the relaxation's
/// expansion leaves through the band in these 20 s (5e-4 m^2 booked out, particles
/// deleted), and with the capped gradient's default 1.002 the band drains it at another
/// pace (a particle inserted just before 20 s) and the relaxed island reads 1.0037 then.
#[test]
fn density_relaxation_keeps_the_island_at_lattice_density() {
    let packing = |beta: f64| {
        let case = case_with(
            "lens_stoeckl2012_sea_boundary.json",
            &[
                ("/numerics/density_relaxation", json!(beta)),
                ("/sea/lattice_factor", json!(1.008)),
            ],
        );
        let mut sim = CpuSim::new(Scene::from_case(&case).unwrap());
        sim.advance(20.0, u64::MAX).unwrap();
        island_kernel_sum(&sim, 0.2).0
    };
    let (plain, relaxed) = (packing(0.0), packing(0.01));
    eprintln!("island's mean kernel sum at 20 s: {plain:.5} without density relaxation, {relaxed:.5} with beta = 0.01");
    // without it the island packs (the measured 1.008); with it, within 1e-3 of 1
    assert!(plain > 1.004, "the island did not pack: {plain}");
    assert!((relaxed - 1.0).abs() < 1e-3, "relaxed island: {relaxed}");
}

#[test]
fn recharge_does_not_pack_the_island() {
    // the 15 mm sea-boundary lens for 40 minutes, its recharge zone's particles on the
    // island's lattice: with the zone's 2.5 rows rounded to 2 (particles 25 % larger than
    // the island's) the interior's mean kernel sum read 1.058 at 40 min (about 1.004 at
    // 20 min, 1.05-1.06 for hours after); with whole rows 1.0005
    let case = case_with(
        "lens_stoeckl2012_sea_boundary_dx15mm.json",
        &[("/run/end_time_s", json!(2400.0))],
    );
    let mut sim = CpuSim::new(Scene::from_case(&case).unwrap());
    sim.advance(2400.0, u64::MAX).unwrap();
    let (mean, n) = island_kernel_sum(&sim, 0.24);
    eprintln!("island's mean kernel sum at 40 min: {mean:.4} over {n} particles");
    // 1.5 % is a third of the packing the mismatched zone made and three times the
    // lattice's own 0.5 % deficit under the free surface's influence (0.995 at 5 mm)
    assert!((mean - 1.0).abs() < 0.015, "island kernel sum {mean}");
}

/// The band's default lattice factor where the capped repulsion applies
/// (`sea::LATTICE_FACTOR_CAPPED`): the 5 mm sea-boundary island with its recharge off and
/// the capped repulsion's gradient (the one the lens's salt takes) stays at rest, and the
/// band books little exchange. The band's head compares the SPH pressure with c rho_s g
/// (sl - y): with c = 1.008 (the symmetric gradient's factor) the deep rows read 1.8 mm
/// under the sea's head at the floor and the band booked 1.0e-3 m^2 of inflow in 120 s,
/// 1.38 times the lens's recharge over that time; with 1.002, 1.7e-4 (0.23 times).
#[test]
fn salt_island_band_books_little_exchange_at_rest() {
    let case = case_with(
        "lens_stoeckl2012_sea_boundary.json",
        &[
            ("/inflows", json!([])),
            (
                "/numerics/pressure_gradient",
                json!({ "capped_repulsion": 1.0 }),
            ),
            // the island's whole top is now a free water table: the porous limit's 0.72
            ("/numerics/dt", json!({ "adaptive": { "porous": 0.72 } })),
        ],
    );
    let mut sim = CpuSim::new(Scene::from_case(&case).unwrap());
    let n0 = sim.scene.fluid_count() as f64;
    sim.advance(120.0, u64::MAX).unwrap();
    let s = &sim.scene;
    let n = s.fluid_count() as f64;
    let c = eisph::cpu::sea::lattice_factor(s, &case.sea.unwrap());
    // the lens's recharge over the same 120 s: 1.33e-5 m/s over the 0.46 m zone
    let recharge = 1.33e-5 * 0.46 * 120.0;
    eprintln!(
        "salt island at rest, c = {c}: booked in {:.2e}, out {:.2e} m^2 ({:.2} and {:.2} of the lens's recharge), particles {n0} -> {n}, max speed {:.2e} m/s",
        s.state.sea.int_in,
        s.state.sea.int_out,
        s.state.sea.int_in / recharge,
        s.state.sea.int_out / recharge,
        eisph::cpu::timestep::max_speed(s)
    );
    assert_eq!(c, eisph::cpu::sea::LATTICE_FACTOR_CAPPED);
    // half the recharge: the measured 0.23 with room for the band's noise, and far under
    // the 1.38 that 1.008 books
    assert!(
        s.state.sea.int_in < 0.5 * recharge,
        "the band booked {} m^2 of inflow at rest",
        s.state.sea.int_in
    );
    assert!((n - n0).abs() <= 0.01 * n0, "particles {n0} -> {n}");
    assert_eq!(particles_outside(s), 0);
}

/// The diagnostics row has its columns in the header's order where a scene has both a sea
/// and a head-dependent inflow: the header put `drawdown_m` before the sea's seven columns
/// and the row after them, so every one of those eight columns read another's value.
#[test]
fn the_drawdown_and_sea_columns_keep_their_order() {
    let case = case_with(
        "sink_box.json",
        &[
            ("/sinks", json!([])),
            ("/inflows", common::head_dependent_side_zone()),
            ("/sea", json!({ "side": "right", "level_m": 0.12 })),
        ],
    );
    let mut sim = CpuSim::new(Scene::from_case(&case).unwrap());
    // a few steps, so that the columns hold values that differ from one another
    for _ in 0..50 {
        sim.step(f64::INFINITY).unwrap();
    }
    let scene = &sim.scene;
    let (h, r) = (
        eisph::diagnostics::header(scene),
        eisph::diagnostics::row(scene),
    );
    assert_eq!(h.len(), r.len());
    let z = scene.zones.iter().find(|z| z.head.is_some()).unwrap();
    let hd = z.head.as_ref().unwrap();
    let want = hd.boundary_head_m - eisph::probe::internal_head(scene, hd, z.head_offset);
    assert!(
        want != 0.0 && scene.state.sea.int_out != want,
        "the columns do not differ"
    );
    let k = h.iter().position(|c| c == "drawdown_m").unwrap();
    assert_eq!(r[k].to_bits(), want.to_bits(), "drawdown_m reads {}", r[k]);
    let k = h.iter().position(|c| c == "sea_out_integral_m2").unwrap();
    assert_eq!(
        r[k], scene.state.sea.int_out,
        "sea_out_integral_m2 reads {}",
        r[k]
    );
}
