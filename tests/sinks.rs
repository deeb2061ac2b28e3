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

fn run_sink_box(method: &str, screen: Option<serde_json::Value>) -> Measured {
    let mut edits = vec![
        ("/sinks/0/method", json!(method)),
        ("/run/end_time_s", json!(60.0)),
    ];
    if let Some(sc) = screen {
        edits.push(("/sinks/0/screen", sc));
    }
    let case = case_with("sink_box.json", &edits);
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
        let before = sim.scene.state.sinks[0].deleted;
        sim.step(60.0 - sim.time()).unwrap();
        let s = &sim.scene;
        let k = &s.state.sinks[0];
        if k.deleted > before {
            last_deletion = s.state.time;
        }
        // the kernel sum at the sink, as the step's source stage measured it
        if (s.state.time - last_deletion - 0.5 * t_p).abs() <= 0.5 * s.state.last_dt {
            m.worst_recovery = m.worst_recovery.min(1.0 / k.zeta);
        }
        m.worst_budget = m.worst_budget.max((k.extracted - k.int_q).abs() / vp);
        if s.state.time >= 20.0 {
            ring_sum += ring_flux(s, c, 0.03, 0.01);
            ring_n += 1;
        }
        if s.state.time >= next_table - 1e-9 {
            ts.push(s.state.time);
            // four columns away from the sink: the surface jitters by a fraction of a row
            let xs = [0.02, 0.06, 0.14, 0.18];
            tables.push(xs.iter().map(|&x| water_table(s, x)).sum::<f64>() / 4.0);
            next_table += 1.0;
        }
    }
    m.deleted = sim.scene.state.sinks[0].deleted;
    m.drawdown = -slope(&ts, &tables) / (q / (w * eps));
    m.ring = ring_sum / ring_n as f64 / q;
    eprintln!(
        "{method}: {} deletions, budget within {:.3} Vp, kernel sum at the sink {:.3} at 0.5 t_p after a deletion, drawdown {:.4} of Q/(W eps), ring flux {:.4} of Q",
        m.deleted, m.worst_budget, m.worst_recovery, m.drawdown, m.ring
    );
    m
}

fn check(method: &str, budget_tol: f64) {
    check_with(method, budget_tol, None)
}

fn check_with(method: &str, budget_tol: f64, screen: Option<serde_json::Value>) {
    let m = run_sink_box(method, screen);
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

/// The same well with a screen (3 cm, a fifth of the sand's drag) holds the same budgets,
/// recovery, drawdown and ring flux: the screen changes where the water flows near the
/// sink, not how much.
#[test]
fn spr_sink_with_a_screen_in_a_porous_box() {
    check_with(
        "spr",
        1.0,
        Some(json!({ "length_m": 0.03, "drag_factor": 0.2 })),
    );
}

/// A screen is a strip of the sand's own lattice with less drag: the seeding is the same
/// with or without it, the strip is one column wide and covers the rows whose centres
/// lie within its length, its particles get the factor on the sand's drag, and the
/// porous water-table limit is the sand's alone (the screen is under water); the screen
/// adds its own limit, 0.075 s / K.
#[test]
fn well_screen_keeps_the_seeding_and_cuts_the_drag() {
    let plain = Scene::from_case(&case_with("sink_box.json", &[])).unwrap();
    let case = case_with(
        "sink_box.json",
        &[(
            "/sinks/0/screen",
            json!({ "length_m": 0.03, "drag_factor": 0.2 }),
        )],
    );
    let screened = Scene::from_case(&case).unwrap();
    // the same on a sand whose lattice does not start at the domain's corner (open water
    // under and beside it): the strip follows the medium's own lattice lines
    let offset = |screen: bool| {
        let mut edits = vec![(
            "/media/0/polygon",
            json!([[0.003, 0.0043], [0.2, 0.0043], [0.2, 0.16], [0.003, 0.16]]),
        )];
        if screen {
            edits.push((
                "/sinks/0/screen",
                json!({ "length_m": 0.03, "drag_factor": 0.2 }),
            ));
        }
        Scene::from_case(&case_with("sink_box.json", &edits)).unwrap()
    };
    let (o0, o1) = (offset(false), offset(true));
    let mut s0: Vec<_> = (0..o0.particles.len())
        .map(|i| (o0.particles.x[i].to_bits(), o0.particles.y[i].to_bits()))
        .collect();
    let mut s1: Vec<_> = (0..o1.particles.len())
        .map(|i| (o1.particles.x[i].to_bits(), o1.particles.y[i].to_bits()))
        .collect();
    s0.sort_unstable();
    s1.sort_unstable();
    assert_eq!(s0, s1, "the screen moved the offset sand's sites");
    let (scr, sand) = (&o1.materials.media[0], &o1.materials.media[1]);
    let col = (scr.bbox[0] - sand.origin[0]) / sand.lattice[0];
    let row = (scr.bbox[1] - sand.origin[1]) / sand.lattice[1];
    assert!((col - col.round()).abs() < 1e-9 && (row - row.round()).abs() < 1e-9);
    assert!(sand.origin[0] > 0.0 && sand.origin[1] > 0.0);
    let (a, b) = (&plain.particles, &screened.particles);
    // the same sites and volumes (the screen's lattice is seeded first, so in another order)
    let sites = |p: &eisph::scene::Particles| {
        let mut v: Vec<[u64; 3]> = (0..p.len())
            .map(|i| [p.x[i].to_bits(), p.y[i].to_bits(), p.vp[i].to_bits()])
            .collect();
        v.sort_unstable();
        v
    };
    assert_eq!(sites(a), sites(b));
    let mats = &screened.materials;
    assert_eq!(mats.media.len(), 2);
    let (scr, sand) = (&mats.media[0], &mats.media[1]);
    assert!(scr.screen == Some(0) && sand.screen.is_none());
    let [x0, y0, x1, y1] = scr.bbox;
    let p = case.sinks[0].point;
    assert!(x0 < p[0] && p[0] < x1 && y0 < p[1] && p[1] < y1);
    assert!(((x1 - x0) - sand.lattice[0]).abs() < 1e-12);
    // rows of 8 mm: the centres at 28, 36, 44 and 52 mm lie within 40 +- 15 mm
    assert!(((y1 - y0) - 4.0 * sand.lattice[1]).abs() < 1e-12);
    let inside: Vec<usize> = (0..b.len())
        .filter(|&i| b.x[i] > x0 && b.x[i] < x1 && b.y[i] > y0 && b.y[i] < y1)
        .collect();
    assert_eq!(inside.len(), 4);
    for &i in &inside {
        let here = mats.at([b.x[i], b.y[i]]);
        assert!((here.inv_kappa - 0.2 * sand.inv_kappa).abs() <= 1e-12 * sand.inv_kappa);
        assert_eq!(here.eps, sand.eps);
    }
    let limits = |s: &Scene| {
        eisph::cpu::timestep::static_limits(
            &s.params,
            &s.materials,
            &eisph::cpu::timestep::HARD,
            s.params.water_depth,
        )
        .into_iter()
        .filter(|l| l.name.starts_with("porous") || l.name.starts_with("well screen"))
        .map(|l| (l.name, l.dt))
        .collect::<Vec<_>>()
    };
    let (lp, ls) = (limits(&plain), limits(&screened));
    assert_eq!(lp.len(), 1);
    assert_eq!(ls.len(), 2);
    assert!(ls.contains(&lp[0]));
    // K = 4.5e-3 / 0.2, s = 8 mm (the sand's lattice: 0.2 / 25 across, 0.12 / 15 up)
    let screen = ls.iter().find(|l| l.0.starts_with("well screen")).unwrap();
    let want = 0.075 * 0.008 / (4.5e-3 / 0.2);
    // K from the permeability at the densest and least viscous fluid: within 3 %
    assert!(
        (screen.1 / want - 1.0).abs() < 0.03,
        "{} against {want}",
        screen.1
    );
}

/// The screen's step limit is what keeps its column of particles on its axis. The sink
/// box is symmetric about the well's column, and the sink on that axis deletes the
/// column's particles first, so over the first 1.5 s the column's sideways offset is
/// round-off; at a fixed dt of 2e-2 s a screen of a fifth of the sand's drag
/// (dt K / s = 0.056) keeps it there, while a tenth (0.11, over the limit, which the run
/// refuses: the step is forced here) amplifies it by orders of magnitude (measured: from
/// 1e-17 m to 2e-6 m).
#[test]
fn well_screen_holds_its_axis_under_its_step_limit() {
    let offset = |factor: f64, cap: serde_json::Value| {
        let case = case_with(
            "sink_box.json",
            &[
                ("/numerics/dt", json!({ "fixed_s": 0.02 })),
                (
                    "/sinks/0/screen",
                    json!({ "length_m": 0.03, "drag_factor": factor }),
                ),
                ("/numerics/repulsion_gain_max", cap),
            ],
        );
        let scene = Scene::from_case(&case).unwrap();
        let refused = eisph::cpu::timestep::check_fixed(&scene).is_err();
        let pt = &scene.particles;
        let column: Vec<u32> = (0..pt.len())
            .filter(|&i| (pt.x[i] - 0.1).abs() < 1e-9 && (pt.y[i] - 0.04).abs() < 0.016)
            .map(|i| pt.id[i])
            .collect();
        assert_eq!(column.len(), 4);
        let mut sim = CpuSim::new(scene);
        let mut worst: f64 = 0.0;
        for _ in 0..75 {
            sim.step_with(0.02);
            let pt = &sim.scene.particles;
            for i in 0..pt.len() {
                if column.contains(&pt.id[i]) {
                    worst = worst.max((pt.x[i] - 0.1).abs());
                }
            }
        }
        (refused, worst)
    };
    // the limit was measured with the paper's full repulsion (the gain cap off)
    let (refused_ok, held) = offset(0.2, json!(null));
    let (refused_bad, grew) = offset(0.1, json!(null));
    // with the gain cap (the default) the tenth holds too: the offset's growth was the
    // repulsion's overshoot (docs/method.md, "The repulsion's gain")
    let (_, capped) = offset(0.1, json!(1.5));
    eprintln!("sideways offset of the well's column over 1.5 s: {held:.2e} m at a fifth of the drag, {grew:.2e} m at a tenth, {capped:.2e} m at a tenth with the gain cap");
    assert!(!refused_ok && refused_bad);
    // round-off of positions near 0.1 m is 1e-17 m; a thousandfold is not round-off
    assert!(held < 1e-14, "{held} m at a fifth of the drag");
    assert!(grew > 1e-11, "{grew} m at a tenth of the drag");
    assert!(
        capped < 1e-14,
        "{capped} m at a tenth of the drag with the gain cap"
    );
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

/// In the upconing tank (dt 2.8e-2 s, the sand's dt lambda about 65) a screen of a tenth
/// of the sand's drag puts its drag factor s 8.8 times the sand's, which clumped the
/// well's neighbours and blew the run up at 705 s: the contrast limit refuses that step
/// and bounds an adaptive one by 4 / ((1 - 5 f) lambda); at a quarter (3.8 times) the
/// case's step stands.
#[test]
fn well_screen_drag_contrast_limits_the_step() {
    let scene = |factor: f64| {
        let case = case_with(
            "upconing_werner2009.json",
            &[
                ("/numerics/dt", json!({ "fixed_s": 0.028 })),
                (
                    "/sinks/0/screen",
                    json!({ "length_m": 0.05, "drag_factor": factor }),
                ),
                ("/outputs", json!({ "vtk": false, "png": false })),
            ],
        );
        Scene::from_case(&case).unwrap()
    };
    let weak = scene(0.1);
    let err = eisph::cpu::timestep::check_fixed(&weak)
        .unwrap_err()
        .to_string();
    assert!(err.contains("contrast"), "{err}");
    let m = &weak.materials.media[1];
    assert!(m.screen.is_none());
    let p = &weak.params;
    let lambda = m.eps * p.mu_fresh.max(p.mu_salt) * m.inv_kappa / p.rho_fresh.min(p.rho_salt);
    let limit = eisph::cpu::timestep::static_limits(
        p,
        &weak.materials,
        &eisph::cpu::timestep::HARD,
        p.water_depth,
    )
    .into_iter()
    .find(|l| l.name.contains("contrast"))
    .unwrap();
    let want = 4.0 / ((1.0 - 0.5) * lambda);
    assert!(
        (limit.dt / want - 1.0).abs() < 1e-9,
        "{} against {want}",
        limit.dt
    );
    // the limit is where the contrast is 5: (1 + dt lambda) / (1 + dt f lambda)
    let contrast = (1.0 + limit.dt * lambda) / (1.0 + limit.dt * 0.1 * lambda);
    assert!((contrast - 5.0).abs() < 1e-9, "contrast {contrast}");
    assert!(eisph::cpu::timestep::check_fixed(&scene(0.25)).is_ok());
}

/// A screen deep in fine sand: the water above it presses its particles hard enough that
/// the paper's full repulsion, integrated explicitly, overshoots (its gain dt^2 s 2 (p /
/// rho) K / h^2 is 3.3 in the screen here, above the 2 where a displaced particle swings
/// past its place), and the screen's column jittered at centimetres per second; the gain
/// cap (numerics.repulsion_gain_max, the default 1.5) holds it near the Darcy speed of the
/// flow into the well (docs/method.md, "The repulsion's gain").
#[test]
fn screen_deep_in_fine_sand_holds_still_under_the_gain_cap() {
    let run = |cap: serde_json::Value| {
        let mut edits = common::deep_screen_edits();
        edits.push(("/numerics/repulsion_gain_max", cap));
        let case = case_with("sink_box.json", &edits);
        let scene = Scene::from_case(&case).unwrap();
        eisph::cpu::timestep::check_fixed(&scene).expect("dt within the limits");
        let mut sim = CpuSim::new(scene);
        let mut speeds = Vec::new();
        while sim.scene.state.time < 30.0 {
            sim.step_with(0.027);
            if sim.scene.state.time > 10.0 {
                speeds.push(eisph::cpu::timestep::max_speed(&sim.scene));
            }
        }
        // the median step: a deletion (one every 2.5 s) is followed by a few steps of its
        // neighbours' refill at up to 5e-2 m/s, with or without the cap
        speeds.sort_by(f64::total_cmp);
        speeds[speeds.len() / 2]
    };
    let (capped, full) = (run(json!(1.5)), run(json!(null)));
    eprintln!(
        "deep screen, median over 10-30 s of the step's largest speed: {capped:.2e} m/s with the gain cap, {full:.2e} m/s without"
    );
    // the flow into the well: Q / (2 pi r eps) at a spacing from it is 5e-4 m/s, and the
    // capped run measured 9.7e-4; 5e-3 is ten times the flow, and a twentieth of the median
    // without the cap (measured 0.11 m/s)
    assert!(capped < 5e-3, "{capped} m/s with the gain cap");
    assert!(full > 1e-2, "{full} m/s without the gain cap");
}
