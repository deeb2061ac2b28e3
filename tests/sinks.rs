//! Point sinks held to their budgets and to the flow they must make (cases/sink_box.json: a
//! well in a closed porous box with a free surface; cases/upconing_box.json: the same well
//! in fresh water over salt water). Run with `cargo test --release`.

mod common;

use common::case_with;
use eisph::cpu::CpuSim;
use eisph::diagnostics::{salt_particle_top, salt_top, water_table};
use eisph::run::Backend;
use eisph::scene::FLUID;
use eisph::Scene;
use serde_json::json;

/// What a run of the sink box measured.
struct Measured {
    deleted: u64,
    /// Largest |extracted - integral of Q dt| over the run, in particle volumes.
    worst_budget: f64,
    /// Smallest kernel sum at the sink (1 / zeta) at 0.5 t_p after a deletion.
    worst_recovery: f64,
    /// Water-table fall rate over [20, 60] s, least squares, against Q / (W eps).
    drawdown: f64,
    /// Inward flux through a ring of radius 3 cm around the sink, averaged over [20, 60]
    /// s (52 t_p), against Q.
    ring: f64,
}

fn slope(t: &[f64], y: &[f64]) -> f64 {
    let n = t.len() as f64;
    let (mt, my) = (t.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let num: f64 = t.iter().zip(y).map(|(a, b)| (a - mt) * (b - my)).sum();
    let den: f64 = t.iter().map(|a| (a - mt).powi(2)).sum();
    num / den
}

/// Inward Darcy flux through the circle of radius `r0` about `c`: the annulus integral of
/// u . n_in over [r0 - d, r0 + d], divided by 2 d.
fn ring_flux(s: &Scene, c: [f64; 2], r0: f64, d: f64) -> f64 {
    let pt = &s.particles;
    let mut f = 0.0;
    for i in 0..pt.len() {
        if pt.kind[i] != FLUID {
            continue;
        }
        let (dx, dy) = (c[0] - pt.x[i], c[1] - pt.y[i]);
        let r = dx.hypot(dy);
        if (r - r0).abs() < d {
            let v = pt.vp[i] / pt.eps[i];
            f += v * (pt.ux[i] * dx + pt.uy[i] * dy) / r;
        }
    }
    f / (2.0 * d)
}

fn run_sink_box(method: &str) -> Measured {
    let case = case_with(
        "sink_box.json",
        &[
            ("/sinks/0/method", json!(method)),
            ("/run/end_time_s", json!(60.0)),
        ],
    );
    let scene = Scene::from_case(&case).unwrap();
    let q = case.sinks[0].rate_at(0.0);
    let c = case.sinks[0].point;
    let vp = scene.particles.vp[0];
    let t_p = vp / q;
    let (w, eps) = (case.domain.max[0] - case.domain.min[0], 0.39);
    let mut sim = CpuSim::new(scene);
    let mut m = Measured {
        deleted: 0,
        worst_budget: 0.0,
        worst_recovery: f64::INFINITY,
        drawdown: 0.0,
        ring: 0.0,
    };
    let (mut ts, mut tables) = (Vec::new(), Vec::new());
    let (mut ring_sum, mut ring_n) = (0.0, 0usize);
    let mut last_deletion = f64::NAN;
    let mut next_table = 20.0;
    while sim.time() < 60.0 - 1e-9 {
        let before = sim.scene.sinks[0].deleted;
        sim.step(60.0 - sim.time()).unwrap();
        let s = &sim.scene;
        let k = &s.sinks[0];
        if k.deleted > before {
            last_deletion = s.time;
        }
        // the kernel sum at the sink, as the step's source stage measured it
        if (s.time - last_deletion - 0.5 * t_p).abs() <= 0.5 * s.last_dt {
            m.worst_recovery = m.worst_recovery.min(1.0 / k.zeta);
        }
        m.worst_budget = m.worst_budget.max((k.extracted - k.int_q).abs() / vp);
        if s.time >= 20.0 {
            ring_sum += ring_flux(s, c, 0.03, 0.01);
            ring_n += 1;
        }
        if s.time >= next_table - 1e-9 {
            ts.push(s.time);
            // four columns away from the sink: the surface jitters by a fraction of a row
            let xs = [0.02, 0.06, 0.14, 0.18];
            tables.push(xs.iter().map(|&x| water_table(s, x)).sum::<f64>() / 4.0);
            next_table += 1.0;
        }
    }
    m.deleted = sim.scene.sinks[0].deleted;
    m.drawdown = -slope(&ts, &tables) / (q / (w * eps));
    m.ring = ring_sum / ring_n as f64 / q;
    eprintln!(
        "{method}: {} deletions, budget within {:.3} Vp, kernel sum at the sink {:.3} at 0.5 t_p after a deletion, drawdown {:.4} of Q/(W eps), ring flux {:.4} of Q",
        m.deleted, m.worst_budget, m.worst_recovery, m.drawdown, m.ring
    );
    m
}

fn check(method: &str, budget_tol: f64) {
    let m = run_sink_box(method);
    // the run length: at least 20 particles deleted
    assert!(m.deleted >= 20, "{method}: {} deletions", m.deleted);
    // SPR removes whole particles: one particle's volume; the mass-reducing methods track
    // the integral continuously: a tenth of one
    assert!(
        m.worst_budget <= budget_tol,
        "{method}: extracted volume off the integral of Q dt by {} particle volumes",
        m.worst_budget
    );
    // no lasting void: the kernel sum at the sink recovers within half a t_p
    assert!(
        m.worst_recovery > 0.9,
        "{method}: kernel sum at the sink {} half a t_p after a deletion",
        m.worst_recovery
    );
    // a closed box: once the cone is established (its diffusion time is about 3 s) the
    // surface falls at Q / (W eps); 3 %, over 40 s (over 20 s windows the rows' jitter
    // alone moves the fitted rate by up to 5 %)
    assert!(
        (m.drawdown - 1.0).abs() < 0.03,
        "{method}: the surface falls at {} of Q / (W eps)",
        m.drawdown
    );
    // the flow into the sink: the flux through a ring equals Q within 10 %
    assert!(
        (m.ring - 1.0).abs() < 0.1,
        "{method}: ring flux {} of Q",
        m.ring
    );
}

#[test]
fn spr_sink_in_a_porous_box() {
    check("spr", 1.0);
}

#[test]
fn mrpr_k_sink_in_a_porous_box() {
    check("mrpr_k", 0.1);
}

#[test]
fn mrpr_e_sink_in_a_porous_box() {
    check("mrpr_e", 0.1);
}

#[test]
fn cmr_sink_in_a_porous_box() {
    check("cmr", 0.1);
}

/// Fresh water over salt water: the interface under the well rises, and keeps rising.
#[test]
fn sink_over_salt_water_raises_the_interface() {
    let case = case_with("upconing_box.json", &[]);
    let mut sim = CpuSim::new(Scene::from_case(&case).unwrap());
    let x = case.sinks[0].point[0];
    let y0 = salt_top(&sim.scene, x);
    let mut heights = vec![0.0];
    let mut tops = vec![salt_particle_top(&sim.scene, x)];
    for k in 1..=20 {
        sim.advance(2.0 * k as f64, u64::MAX).unwrap();
        heights.push(salt_top(&sim.scene, x) - y0);
        tops.push(salt_particle_top(&sim.scene, x));
    }
    // the highest salt particle under the well: half a row under the interface at the
    // start, then rising with the water (a particle's own motion, no interpolation)
    let row = sim.scene.materials.lattice_at([x, y0])[1];
    assert!(
        (tops[0] - (y0 - 0.5 * row)).abs() < 0.05 * row,
        "top salt particle at {} m, the interface at {y0} m",
        tops[0]
    );
    for w in tops.windows(2) {
        assert!(
            w[1] >= w[0] - 1e-6,
            "the top salt particle fell from {} to {} m",
            w[0],
            w[1]
        );
    }
    assert!(
        tops[20] - tops[0] > 1e-3,
        "the top salt particle rose {} m",
        tops[20] - tops[0]
    );
    eprintln!(
        "apex height (mm) every 2 s: {:?}",
        heights
            .iter()
            .map(|h| (h * 1e4).round() / 10.0)
            .collect::<Vec<_>>()
    );
    // monotone within 0.05 mm (a hundredth of a spacing: interpolation jitter)
    for w in heights.windows(2) {
        assert!(
            w[1] >= w[0] - 5e-5,
            "the apex fell from {} to {} m",
            w[0],
            w[1]
        );
    }
    assert!(
        *heights.last().unwrap() > 2e-3,
        "the apex rose only {} m in 40 s",
        heights.last().unwrap()
    );
}

/// The sinks' candidates (every fluid particle within one grid cell of the sink) do not
/// depend on when the grid was sorted: after the particles have moved since the sort, the
/// search widened by the displacement finds the same set as a search of every particle.
/// The shifts, 0.7 of a cell each way, are far past a step's; in at least one of them the
/// sort's 3 x 3 block (spread 0) misses particles, which the test asserts too, so it shows
/// that the widening matters.
#[test]
fn sink_candidates_hold_after_the_particles_moved_since_the_sort() {
    let case = case_with("sink_box.json", &[]);
    let mut sim = CpuSim::new(Scene::from_case(&case).unwrap());
    sim.sort();
    let pk = case.sinks[0].point;
    let cell = sim.grid.cell;
    let (x0, y0) = (sim.scene.particles.x.clone(), sim.scene.particles.y.clone());
    let mut block_missed = 0;
    for shift in [[0.7, 0.0], [-0.7, 0.0], [0.0, 0.7], [0.0, -0.7]] {
        let pt = &mut sim.scene.particles;
        for j in 0..pt.len() {
            pt.x[j] = x0[j] + shift[0] * cell;
            pt.y[j] = y0[j] + shift[1] * cell;
        }
        let pt = &sim.scene.particles;
        let mut brute: Vec<usize> = (0..pt.len())
            .filter(|&j| pt.kind[j] == FLUID && (pt.x[j] - pk[0]).hypot(pt.y[j] - pk[1]) < cell)
            .collect();
        brute.sort_unstable();
        let found = |spread: f64| {
            let mut c =
                eisph::cpu::sink::candidates(&sim.scene, &sim.grid, &pt.x, &pt.y, pk, spread);
            c.sort_unstable();
            c
        };
        assert!(brute.len() > 10, "{} particles near the sink", brute.len());
        assert_eq!(
            found(0.7 * cell),
            brute,
            "the widened search, shift {shift:?}"
        );
        block_missed += brute.len() - found(0.0).len();
    }
    assert!(
        block_missed > 0,
        "the sort's 3 x 3 block should miss some after a shift"
    );
}
