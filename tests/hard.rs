//! Hard scenes that must run, on the CPU path and on the GPU path (skipped without an
//! adapter unless EISPH_REQUIRE_GPU=1): a brine, a very tight medium, a clay lens in sand
//! and a well pumping five times the upconing box's rate. Each runs a short time and is
//! held to what its physics says: rest where it starts at rest, volume conserved, no
//! particle through a wall, the sink's extraction at its rate.

mod common;

use common::{backends, case_with};
use eisph::diagnostics::particles_outside;
use eisph::Scene;
use serde_json::json;

/// Runs every backend of `case` to `end` s and hands each final scene to `check`, with
/// the backend's name.
fn on_both_paths(test: &str, case: &eisph::Case, end: f64, check: impl Fn(&str, &Scene)) {
    for mut b in backends(test, case, end) {
        let name = b.name();
        b.advance(end, u64::MAX)
            .unwrap_or_else(|e| panic!("{test} on {name}: {e}"));
        let s = b.scene().unwrap();
        assert_eq!(
            particles_outside(s),
            0,
            "{test} on {name}: particles outside"
        );
        // the volume balance closes: to round-off on the CPU, to f32 sums on the GPU
        let vol = s.fluid_volume();
        let balance = vol
            - (s.state.initial_volume + s.state.inflow_volume
                - s.state.deleted_volume
                - s.extracted_volume());
        assert!(
            balance.abs() < 1e-6 * s.state.initial_volume,
            "{test} on {name}: volume balance {balance:.3e} m^2"
        );
        check(&name, s);
    }
}

/// A brine (density ratio 1.2) under fresh water in a closed porous box at rest: the
/// stratification is stable, so it stays at rest. Measured on the CPU path: 1.2e-5 m/s at
/// 5 s (the start's settling), 6.4e-7 at 10 s; the bound 1e-5 m/s at 10 s is a fifth of a
/// millimetre a minute, against the 2.6e-3 m/s of the brine's own lock exchange.
#[test]
fn a_brine_stays_at_rest_under_fresh_water() {
    let case = case_with(
        "salt_rest.json",
        &[
            ("/fluids/salt/density", json!(1200.0)),
            ("/run/end_time_s", json!(10.0)),
        ],
    );
    on_both_paths("brine at rest", &case, 10.0, |name, s| {
        let u = eisph::cpu::timestep::max_speed(s);
        assert!(u < 1e-5, "brine at rest on {name}: {u:.3e} m/s");
    });
}

/// A very tight medium (K = 1e-7 m/s, drag rate dt lambda of some 1e6) at rest: the
/// semi-implicit drag must hold it. Its Darcy speed scale is K itself: the seeded start is
/// not the SPH equilibrium, and it settles at about 0.4 K (measured 1.2e-7 m/s intrinsic
/// at K = 1e-7, 1.1e-6 at 1e-6, 7e-6 at 1e-5, against 1e-8 in seconds at 4.5e-3), so over
/// 20 s the top rows hardly move and the pressure at depth reads 5 % above hydrostatic
/// (802.9 against 765.1 Pa at 2.5 cm over the floor). The bounds: K / eps, a unit head
/// gradient, and a hydrostatic error of 8 %.
#[test]
fn a_very_tight_medium_stays_at_rest() {
    let case = case_with(
        "hydrostatic_porous.json",
        &[("/media/0/conductivity_m_s", json!(1e-7))],
    );
    on_both_paths("tight medium", &case, 20.0, |name, s| {
        let u = eisph::cpu::timestep::max_speed(s);
        assert!(u < 1e-7 / 0.39, "tight medium on {name}: {u:.3e} m/s");
        let err = common::hydrostatic_error(s);
        assert!(
            err < 0.08,
            "tight medium on {name}: hydrostatic error {err:.3e}"
        );
    });
}

/// A clay lens (K 100 times smaller than the sand's) inside the recharged strip aquifer:
/// a 100:1 jump in the drag and the semi-implicit factor. It must run and conserve water;
/// the recharge above the clay passes around it.
#[test]
fn a_clay_lens_in_sand_runs() {
    let case = case_with(
        "recharge_mound.json",
        &[(
            "/media",
            // the first listed medium claims a point: the clay, then the sand around it
            json!([
                { "name": "clay", "porosity": 0.39, "conductivity_m_s": 4.5e-5,
                  "polygon": [[0.15, 0.02], [0.35, 0.02], [0.35, 0.05], [0.15, 0.05]] },
                { "name": "sand", "porosity": 0.39, "conductivity_m_s": 4.5e-3,
                  "polygon": [[0.0, 0.0], [0.5, 0.0], [0.5, 0.25], [0.0, 0.25]] }
            ]),
        )],
    );
    on_both_paths("clay lens", &case, 10.0, |name, s| {
        assert!(
            s.state.inflow_volume > 0.0,
            "clay lens on {name}: no recharge entered"
        );
        let pt = &s.particles;
        let (lo, hi) = pt
            .inv_kappa
            .iter()
            .zip(&pt.kind)
            .filter(|(_, &k)| k == eisph::scene::FLUID)
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), (&v, _)| {
                (lo.min(v), hi.max(v))
            });
        assert!(
            hi / lo > 99.0,
            "clay lens on {name}: no clay ({lo:.3e}, {hi:.3e})"
        );
    });
}

/// A well pumping five times the upconing box's rate (1.65e-4 m^2/s): the single-particle
/// removal keeps up, extracting the rate times the time to within one particle's volume.
#[test]
fn a_well_pumping_five_times_the_rate_runs() {
    let rate = 5.0 * 3.3e-5;
    let case = case_with("upconing_box.json", &[("/sinks/0/rate_m2_s", json!(rate))]);
    on_both_paths("well at five times", &case, 5.0, |name, s| {
        let sink = &s.state.sinks[0];
        let vp = s.particles.vp0.iter().cloned().fold(0.0, f64::max);
        let want = rate * s.state.time;
        assert!(
            (sink.extracted - want).abs() <= vp * (1.0 + 1e-6),
            "well on {name}: extracted {:.4e} m^2 against {want:.4e}",
            sink.extracted
        );
    });
}
