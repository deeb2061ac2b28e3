//! How the CPU path takes its steps, apart from the physics they are held to: one thread or
//! several give the same bits, the neighbour candidates hold every pair between sorts, a
//! run lands on its output times in equal steps and advances without a target, and the
//! zones convert a lane at a time and delete only above the volume they hold.

mod common;

use common::case_with;
use eisph::cpu::CpuSim;
use eisph::run::Backend;
use eisph::Scene;
use serde_json::json;

/// The CPU path's threads split the per-particle loops; each particle's sums are its own,
/// so one thread and several give the same bits.
#[test]
fn threads_do_not_change_the_result() {
    let case = case_with("bench_porous_box.json", &[("/numerics/dx_m", json!(0.004))]);
    let scene = Scene::from_case(&case).unwrap();
    assert!(
        scene.particles.len() > 4096,
        "enough particles for the threads to split"
    );
    let run = |threads: usize| {
        eisph::cpu::set_threads(threads);
        let mut sim = CpuSim::new(scene.clone());
        for _ in 0..3 {
            sim.step(f64::INFINITY).unwrap();
        }
        eisph::cpu::set_threads(0);
        sim.scene
    };
    let (a, b) = (run(1), run(3));
    assert_eq!(a.particles.x, b.particles.x);
    assert_eq!(a.particles.p, b.particles.p);
    assert_eq!(a.particles.uy, b.particles.uy);
}

/// The particles' present positions, for a neighbour search.
fn at_now(pt: &eisph::scene::Particles) -> eisph::cpu::At<'_> {
    eisph::cpu::At {
        x: &pt.x,
        y: &pt.y,
        h: &pt.h,
        fall: None,
        g_scale: None,
    }
}

/// A pair as (id of j, the image's flips and the bits of its wall coordinates).
type PairKey = (u32, bool, bool, u64, u64);

fn key(pt: &eisph::scene::Particles, nb: &eisph::cpu::Nb) -> PairKey {
    let m = nb.img;
    (
        pt.id[nb.j],
        m.flip_x,
        m.flip_y,
        m.xw.to_bits(),
        m.yw.to_bits(),
    )
}

/// Every pair within 2 h_ij of each fluid particle (ghosts included), by the particle's
/// id, from a search of a grid built at the present positions.
fn fresh_pairs(sim: &CpuSim) -> std::collections::HashMap<u32, Vec<PairKey>> {
    let mut fresh = CpuSim::new(sim.scene.clone());
    fresh.sort();
    let pt = &fresh.scene.particles;
    let at = at_now(pt);
    let mut out = std::collections::HashMap::new();
    for i in 0..pt.len() {
        if pt.kind[i] != eisph::scene::FLUID {
            continue;
        }
        let mut v = Vec::new();
        eisph::cpu::for_neighbours(&fresh.scene.params, &fresh.grid, i, at, |nb| {
            v.push(key(pt, &nb))
        });
        v.sort();
        out.insert(pt.id[i], v);
    }
    out
}

/// Steps `case` 400 times and, every 50 steps, holds each fluid particle's pairs from
/// the candidates at x^n against a fresh search, and the divergence pass's pairs at x*
/// against every pair within 2 h_ij there; returns the neighbourhoods checked and the
/// sorts.
fn candidates_match_a_fresh_search(case: &eisph::Case) -> (usize, u64) {
    let mut sim = CpuSim::new(Scene::from_case(case).unwrap());
    let mut checked = 0;
    for step in 0..400 {
        if step % 50 == 49 {
            let want = fresh_pairs(&sim);
            let pt = &sim.scene.particles;
            let at = at_now(pt);
            for i in 0..pt.len() {
                if pt.kind[i] != eisph::scene::FLUID {
                    continue;
                }
                let mut got = Vec::new();
                eisph::cpu::neighbours::for_candidates(&sim.scene.params, &sim.cand, i, at, |nb| {
                    got.push(key(pt, &nb))
                });
                got.sort();
                assert_eq!(
                    Some(&got),
                    want.get(&pt.id[i]),
                    "{}: particle {} at step {}: the candidates miss or add pairs at x^n",
                    case.name,
                    pt.id[i],
                    sim.scene.state.step
                );
                checked += 1;
            }
        }
        let dt = eisph::cpu::timestep::dt(&sim.scene);
        sim.step_with(dt);
        if step % 50 == 49 {
            // the pairs the divergence pass stored, at x*, against the grid's search there
            let w = &sim.work;
            let at = w.at_predicted(dt);
            let n = w.xs.len().min(sim.work.span.len());
            for i in 0..n {
                if sim.work.span[i].0 == sim.work.span[i].1 {
                    continue;
                }
                // every particle and every image, not the grid: the grid bins the
                // particles where the last sort found them
                let mut want = Vec::new();
                let p = &sim.scene.params;
                let mut imgs = [eisph::cpu::walls::Image::IDENTITY; 9];
                let k =
                    eisph::cpu::walls::images(p, at.x[i], at.y[i], at.h[i] + p.h_max, &mut imgs);
                for img in &imgs[..k] {
                    for j in 0..n {
                        if img.is_identity() && j == i {
                            continue;
                        }
                        if let Some(nb) = eisph::cpu::pair(p, at, i, j, img) {
                            want.push((nb.j, nb.dx.to_bits(), nb.dy.to_bits()));
                        }
                    }
                }
                let mut got: Vec<_> = w
                    .pairs_of(i)
                    .iter()
                    .map(|p| (p.j as usize, p.dx.to_bits(), p.dy.to_bits()))
                    .collect();
                want.sort();
                got.sort();
                assert_eq!(got, want, "{}: particle {i} at x*: pairs differ", case.name);
                checked += 1;
            }
        }
    }
    (checked, sim.sorts)
}

#[test]
fn neighbour_candidates_hold_every_pair_between_sorts() {
    // a porous lock exchange: every particle moves, so the displacement bound forces the
    // sorts; a draining column, whose particles leave through the floor, sorts on every
    // change of the particle set; water ponded on a porous column and a vertical
    // porosity jump: particles cross porosity ramps, where h changes
    let (checked, sorts) = candidates_match_a_fresh_search(&case_with("lock_exchange.json", &[]));
    eprintln!(
        "lock exchange: {checked} neighbourhoods equal a fresh search; {sorts} sorts in 400 steps"
    );
    // the test means something only if steps ran on candidates from an earlier sort
    assert!(sorts < 400, "every step sorted");
    assert!(checked > 0);
    // and the dam break, whose steps move particles up to 0.28 h: the list is rebuilt at
    // x* from a grid the particles have moved away from
    for name in [
        "darcy_column.json",
        "darcy_ponded.json",
        "jump_vertical.json",
        "dam_break.json",
    ] {
        let (checked, sorts) = candidates_match_a_fresh_search(&case_with(name, &[]));
        eprintln!(
            "{name}: {checked} neighbourhoods equal a fresh search; {sorts} sorts in 400 steps"
        );
        assert!(checked > 0);
    }
}

/// Output times do not perturb the steps. A run that lands on an output every second takes
/// equal steps within each interval, so with a steady natural step it is the run at the
/// fixed step 1 s / n, to round-off. Before, the natural step ran until under two were left
/// and those two were split: the short steps at each output time jolted the flow beside an
/// inflow zone, whose residual divergence enters the pressure as 1 / dt (in the upconing
/// tank with outputs every minute the face read 1 cm of head low at 300 s and the drawdown
/// 3 % high, against a run at a fixed step).
#[test]
fn landing_on_output_times_takes_equal_steps() {
    let case = case_with(
        "sink_box.json",
        &[
            ("/sinks", json!([])),
            ("/inflows", common::head_dependent_side_zone()),
            // a cap under the scene's limits keeps the natural step steady
            ("/numerics/dt", json!({ "adaptive": { "max_s": 0.0185 } })),
        ],
    );
    let scene = Scene::from_case(&case).unwrap();
    let natural = eisph::cpu::timestep::dt(&scene);
    let n = (1.0 / natural).ceil();
    let mut landed = CpuSim::new(scene);
    let mut steps = 0;
    for k in 1..=5 {
        steps += landed.advance(k as f64, u64::MAX).unwrap();
    }
    let mut fixed = case.clone();
    fixed.numerics.dt = eisph::case::TimeStep::FixedS(1.0 / n);
    let mut even = CpuSim::new(Scene::from_case(&fixed).unwrap());
    even.advance(5.0, u64::MAX).unwrap();
    assert_eq!(
        steps as f64,
        5.0 * n,
        "the natural step {natural} s stayed steady"
    );
    let (a, b) = (&landed.scene.particles, &even.scene.particles);
    assert_eq!(a.len(), b.len());
    let mut du: f64 = 0.0;
    let mut umax: f64 = 0.0;
    for i in 0..a.len() {
        du = du.max((a.ux[i] - b.ux[i]).hypot(a.uy[i] - b.uy[i]));
        umax = umax.max(b.ux[i].hypot(b.uy[i]));
    }
    // the same steps but for the round-off of (target - time) / n: 1e-9 of the flow's
    // speed; the two split steps before made the landed run differ at the flow's own scale
    assert!(du < 1e-9 * umax, "max |du| {du:.3e} against {umax:.3e} m/s");
}

#[test]
fn advance_without_a_target_takes_its_steps() {
    // an infinite target: the steps asked for, each the natural one (before, the
    // tolerance made the comparison NaN and no step ran, so a caller's loop never ended)
    let case = case_with("recharge_box.json", &[]);
    let mut sim = CpuSim::new(Scene::from_case(&case).unwrap());
    let mut natural = 0.0;
    for _ in 0..3 {
        natural += eisph::cpu::timestep::dt(&sim.scene);
        assert_eq!(sim.advance(f64::INFINITY, 1).unwrap(), 1);
    }
    assert!(
        (sim.scene.state.time - natural).abs() < 1e-12,
        "{} s against {natural} s",
        sim.scene.state.time
    );
    assert!(
        !eisph::run::before(1.0, f64::NAN, 1e-12),
        "a NaN target is reached"
    );
}

#[test]
fn staggered_zone_converts_a_lane_at_a_time() {
    // The recharge box's zone (12 lanes of 8.3 mm, rows of 8 mm moving 2e-3 / 0.39 m/s).
    // Its particles start half a row behind the face, and a staggered lane converts on
    // average half a row past it, so the booked inflow should follow the continuous
    // inflow rate t less one row's volume, from the first half row of travel on. The
    // golden-ratio phases of 12 lanes depart from even spacing by at most 1.2 conversions
    // (src/scene/zones.rs, lane_phase), hence 2.5 particle volumes; whole-row conversion swings
    // by up to a row, 12 particle volumes, and must fail the same bound.
    for staggered in [true, false] {
        let case = case_with(
            "recharge_box.json",
            &[
                ("/inflows/0/staggered", json!(staggered)),
                ("/numerics/dt", json!({ "fixed_s": 0.021 })),
            ],
        );
        let mut sim = CpuSim::new(Scene::from_case(&case).unwrap());
        let z = sim.scene.zones[0].clone();
        let eps = (0..sim.scene.particles.len())
            .find(|&i| sim.scene.particles.zone[i] == 0 && sim.scene.particles.kind[i] == 1)
            .map(|i| sim.scene.particles.eps[i])
            .unwrap();
        let row = z.thickness / z.rows as f64;
        let speed = z.rate / (z.face().0 * eps);
        let mut worst: f64 = 0.0;
        for _ in 0..300 {
            sim.step(f64::INFINITY).unwrap();
            let travel = speed * sim.scene.state.time / row;
            if travel >= 0.5 {
                let expected = z.rate * sim.scene.state.time - 0.5 * z.cols as f64 * z.vp;
                worst = worst.max((sim.scene.state.inflow_volume - expected).abs() / z.vp);
            }
        }
        assert!(
            speed * sim.scene.state.time / row > 3.5,
            "three rows crossed and more"
        );
        eprintln!(
            "staggered {staggered}: {worst:.3} particle volumes, {} lanes",
            z.cols
        );
        if staggered {
            assert!(worst < 2.5, "staggered: {worst:.2} particle volumes off");
        } else {
            assert!(worst > 5.0, "whole rows: {worst:.2} particle volumes off");
        }
    }
}

/// A deletion zone that holds its volume (`hold_volume`) removes particles only in a step
/// that begins with more water in its x-range than at the start (by half a particle), so a
/// free sea's level control never takes the sea below where it started: open water at rest
/// with the zone's level just under its top row loses that row to a plain zone in the first
/// step and nothing to a holding one; and with rain on a porous box the holding zone still
/// removes the excess, each time in a step that began with it.
#[test]
fn a_deletion_zone_that_holds_its_volume_never_drains_below_it() {
    // the top row of hydrostatic_free.json is at 0.0975 m: the level 1 mm under it
    let at_rest = |hold: bool| {
        let case = case_with(
            "hydrostatic_free.json",
            &[(
                "/deletions",
                json!([{ "x_range_m": [0.0, 0.1], "above_y_m": 0.0965, "hold_volume": hold }]),
            )],
        );
        let mut sim = CpuSim::new(Scene::from_case(&case).unwrap());
        let v0 = sim.scene.volume_in([0.0, 0.1]);
        sim.advance(1.0, u64::MAX).unwrap();
        (
            sim.scene.state.deleted_count,
            v0,
            sim.scene.volume_in([0.0, 0.1]),
        )
    };
    let (plain, _, _) = at_rest(false);
    let (held, v0, v1) = at_rest(true);
    eprintln!("open water at rest, level under the top row: plain zone deleted {plain}, holding zone {held}");
    // the plain zone takes the whole top row (20 particles) at once
    assert!(plain >= 20, "plain zone deleted {plain}");
    assert_eq!(held, 0);
    // nothing left the range: the same particles' volumes (a sum in another order at most)
    assert!((v1 - v0).abs() < 1e-12 * v0, "{v0} -> {v1}");

    // rain on the recharge box: the zone over x 0.07-0.1 above 0.12 m
    let case = case_with(
        "recharge_box.json",
        &[("/deletions/0/hold_volume", json!(true))],
    );
    let mut sim = CpuSim::new(Scene::from_case(&case).unwrap());
    let range = case.deletions[0].x_range_m;
    let (v0, slack) = sim.scene.state.deletion_hold[0].expect("a holding zone");
    let dt = 0.02;
    let mut steps_that_deleted = 0;
    for _ in 0..300 {
        let before = sim.scene.volume_in(range);
        let n = sim.scene.state.deleted_count;
        sim.step_with(dt);
        if sim.scene.state.deleted_count > n {
            steps_that_deleted += 1;
            assert!(
                before > v0 + slack,
                "deleted in a step that began with {before} against {v0} + {slack}"
            );
        }
    }
    eprintln!(
        "recharge box, holding zone: {} particles deleted in {steps_that_deleted} steps",
        sim.scene.state.deleted_count
    );
    assert!(
        steps_that_deleted > 0,
        "the holding zone never removed the rain's excess"
    );
}
