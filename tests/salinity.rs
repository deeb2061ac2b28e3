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

/// The isochlor walks the water, not an inflow zone beside it: Henry's aquifer starts full
/// of sea water beside its zone of fresh water (x < 0), so its isochlors at t = 0 lie at
/// the zone's face, x = 0, within half a porous spacing (the nearest-particle test puts the
/// walk's first sample within half a spacing of the face). Before, the walk started at the
/// first sample the fluid's kernel reached, 9 cm inside the zone, and read -0.091 m at
/// every level.
#[test]
fn the_isochlor_starts_at_the_waters_edge_not_in_an_inflow_zone() {
    use eisph::case::Side;
    use eisph::diagnostics::isochlor;
    let case = case_with("henry.json", &[]);
    let scene = Scene::from_case(&case).unwrap();
    let spacing = scene.materials.lattice_at([1.0, 0.5])[0];
    for level in [0.25, 0.5, 0.75] {
        for y in [0.0, 0.5] {
            let x = isochlor(&scene, y, level, Side::Left);
            eprintln!("level {level} at y = {y}: {x:.4} m");
            assert!(x.abs() < 0.5 * spacing, "level {level} at y {y}: {x}");
        }
    }
}

/// A fluid particle left behind among the inflow zone's particles does not start the
/// walk: in the 3.5 cm Henry run the start's corner particle of salt water stayed in the
/// zone, 1.6 cm from its far side, at C = 0.28, and the 0.25 isochlor read -0.15 m, the
/// zone's far side, at 3 of the last 6 outputs. Here the fresh aquifer's particle nearest
/// the zone's far side, at the floor, is moved there and made sea water: the isochlor of
/// the fresh aquifer (none) stays none.
#[test]
fn a_particle_left_in_the_inflow_zone_does_not_start_the_isochlor() {
    use eisph::case::Side;
    use eisph::diagnostics::isochlor;
    let case = case_with(
        "henry.json",
        &[("/water/0/salinity", serde_json::json!(0.0))],
    );
    let mut scene = Scene::from_case(&case).unwrap();
    assert!(
        isochlor(&scene, 0.0, 0.25, Side::Left).is_nan(),
        "a fresh aquifer"
    );
    let pt = &mut scene.particles;
    let i = (0..pt.len())
        .filter(|&i| pt.kind[i] == eisph::scene::FLUID)
        .min_by(|&a, &b| (pt.x[a] + pt.y[a]).total_cmp(&(pt.x[b] + pt.y[b])))
        .expect("fluid");
    pt.x[i] = -0.135;
    pt.y[i] = 0.02;
    pt.c[i] = 1.0;
    let x = isochlor(&scene, 0.0, 0.25, Side::Left);
    assert!(
        x.is_nan(),
        "the 0.25 isochlor read {x} m from a particle in the zone"
    );
}
