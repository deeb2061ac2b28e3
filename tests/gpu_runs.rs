//! The GPU path held to the CPU path over whole runs: 200 steps of each case on both paths
//! (inflows, deletions, sinks, the sea boundary, resumed runs, kernels, options), per
//! particle and in the diagnostics. They run on whatever adapter wgpu finds (lavapipe in
//! CI, with EISPH_REQUIRE_GPU=1 so that a missing adapter fails) and say "skipped" without
//! one.

mod common;

use common::gpu::{gpu_and_cpu, Cmp};
use eisph::cpu::CpuSim;
use eisph::gpu::{context::for_test, GpuSim};
use eisph::run::Backend;
use eisph::Scene;
use serde_json::json;
use std::collections::HashMap;

/// 200 steps of a scene on both paths: per particle and in the diagnostics.
fn two_hundred_steps(
    name: &str,
    edits: &[(&str, serde_json::Value)],
    chunk: u64,
    x_tol: f64,
    p_tol: f64,
) {
    two_hundred_steps_resumed(name, edits, chunk, x_tol, p_tol, false)
}

/// A scene through a checkpoint's JSON and back, as `eisph resume` reads it.
fn through_checkpoint(
    case: &eisph::case::Case,
    scene: &Scene,
    sort: Option<eisph::checkpoint::SortState>,
) -> (Scene, Option<eisph::checkpoint::SortState>) {
    let ck = eisph::checkpoint::Checkpoint::of(case, "test", 0, 0, 0.0, &[], scene, sort);
    let ck: eisph::checkpoint::Checkpoint =
        serde_json::from_str(&serde_json::to_string(&ck).unwrap()).unwrap();
    let mut fresh = Scene::from_case(case).unwrap();
    ck.scene.restore(&mut fresh).unwrap();
    (fresh, ck.sort)
}

/// `two_hundred_steps`; with `resume`, both paths are rebuilt after 100 steps from their
/// own state through a checkpoint (`through_checkpoint`), as `eisph resume` does.
fn two_hundred_steps_resumed(
    name: &str,
    edits: &[(&str, serde_json::Value)],
    chunk: u64,
    x_tol: f64,
    p_tol: f64,
    resume: bool,
) {
    let Some(ctx) = for_test(name) else { return };
    let case = common::case_with(name, edits);
    // the inflow pool sized for twice the 200 steps
    let span = match case.numerics.dt {
        eisph::case::TimeStep::FixedS(dt) => 400.0 * dt,
        _ => panic!("{name}: the comparison runs at a fixed dt"),
    };
    let (mut gpu, mut cpu) = gpu_and_cpu(&case, span, ctx.clone());
    let mut events = Vec::new();
    for k in 0..200 / chunk {
        if resume && k == 100 / chunk {
            gpu.sync().unwrap();
            let (g, _) = through_checkpoint(&case, &gpu.scene, None);
            gpu = GpuSim::new(ctx.clone(), g, span).unwrap();
            let (c, sort) = through_checkpoint(&case, &cpu.scene, cpu.sort_state());
            cpu = CpuSim::resume(c, sort);
        }
        gpu.step_n(chunk).unwrap();
        let dt = match cpu.scene.params.dt {
            eisph::case::TimeStep::FixedS(dt) => dt,
            _ => unreachable!(),
        };
        for _ in 0..chunk {
            cpu.step_with(dt);
        }
        gpu.sync().unwrap();
        let sunk = |s: &Scene| s.state.sinks.iter().map(|k| k.deleted).sum::<u64>();
        events.push((
            k,
            gpu.scene.state.converted_count,
            cpu.scene.state.converted_count,
            gpu.scene.state.deleted_count + sunk(&gpu.scene),
            cpu.scene.state.deleted_count + sunk(&cpu.scene),
        ));
        // the same particles, by id
        let ids = |s: &Scene| {
            let mut v: Vec<u32> = (0..s.particles.len())
                .filter(|&i| s.particles.kind[i] == eisph::scene::FLUID)
                .map(|i| s.particles.id[i])
                .collect();
            v.sort_unstable();
            v
        };
        let (ig, ic) = (ids(&gpu.scene), ids(&cpu.scene));
        assert!(
            ig == ic,
            "{name}: the fluid particles differ after chunk {k} of {chunk} steps: only on the gpu {:?}, only on the cpu {:?}",
            ig.iter().filter(|i| !ic.contains(i)).collect::<Vec<_>>(),
            ic.iter().filter(|i| !ig.contains(i)).collect::<Vec<_>>()
        );
    }
    let g = &gpu.scene;
    let c = &cpu.scene;
    let changes: Vec<_> = events
        .windows(2)
        .filter(|w| w[0].1 != w[1].1 || w[0].3 != w[1].3)
        .map(|w| w[1])
        .collect();
    eprintln!("{name}: 200 steps, {} particles; (after step chunk, conversions gpu/cpu, deletions gpu/cpu) where they change: {changes:?}", c.particles.len());
    for e in &events {
        assert_eq!(
            e.1, e.2,
            "{name}: inflow conversions differ after chunk {} of {chunk} steps",
            e.0
        );
        assert_eq!(
            e.3, e.4,
            "{name}: deletions differ after chunk {} of {chunk} steps",
            e.0
        );
    }
    assert_eq!(g.fluid_count(), c.fluid_count());
    let by_id: HashMap<u32, usize> = (0..c.particles.len())
        .map(|i| (c.particles.id[i], i))
        .collect();
    let (mut x, mut p, mut sal) = (
        Cmp::new("position"),
        Cmp::new("pressure"),
        Cmp::new("salinity"),
    );
    let pmax = c.particles.p.iter().cloned().fold(1.0, f64::max);
    for k in 0..g.particles.len() {
        if g.particles.kind[k] != eisph::scene::FLUID {
            continue;
        }
        let Some(&i) = by_id.get(&g.particles.id[k]) else {
            continue;
        };
        x.add(
            g.particles.id[k],
            g.particles.x[k],
            c.particles.x[i],
            c.params.dx,
        );
        x.add(
            g.particles.id[k],
            g.particles.y[k],
            c.particles.y[i],
            c.params.dx,
        );
        p.add(g.particles.id[k], g.particles.p[k], c.particles.p[i], pmax);
        sal.add(g.particles.id[k], g.particles.c[k], c.particles.c[i], 1.0);
    }
    x.check(x_tol);
    p.check(p_tol);
    // salinity in [0, 1], f32 fluxes over 200 steps
    sal.check(1e-4);
    // diagnostics within 1 %
    let (rg, rc) = (eisph::diagnostics::row(g), eisph::diagnostics::row(c));
    let header = eisph::diagnostics::header(c);
    for (k, h) in header.iter().enumerate() {
        if h == "max_speed_m_s" || h == "volume_balance_error_m2" || h == "dt_s" {
            continue;
        }
        if h == "gain_capped" {
            // a count of the particles past a threshold, which f32 and f64 may put a
            // particle or two apart on: within 10 % or 2
            eprintln!("  {h}: gpu {} cpu {}", rg[k], rc[k]);
            assert!(
                (rg[k] - rc[k]).abs() <= (0.1 * rc[k]).max(2.0),
                "{name}: {h} gpu {} cpu {}",
                rg[k],
                rc[k]
            );
            continue;
        }
        if rg[k].is_nan() && rc[k].is_nan() {
            continue;
        }
        let scale = rc[k].abs().max(1e-12);
        eprintln!("  {h}: gpu {:.6e} cpu {:.6e}", rg[k], rc[k]);
        assert!(
            (rg[k] - rc[k]).abs() <= 0.01 * scale + 1e-9,
            "{name}: {h} gpu {} cpu {}",
            rg[k],
            rc[k]
        );
    }
    // the largest speed is a small number at rest: compare on the scale of the flow
    let umax = rc[3].max(1e-4);
    assert!(
        (rg[3] - rc[3]).abs() < 0.05 * umax + 1e-5,
        "max speed gpu {} cpu {}",
        rg[3],
        rc[3]
    );
}

#[test]
fn hydrostatic_200_steps_agree() {
    // per particle: f32 against f64 over 200 steps of water at rest; positions within 1e-4
    // of a spacing, pressures within 1e-3 of the largest
    two_hundred_steps(
        "hydrostatic_porous.json",
        &[("/numerics/dt", json!({ "fixed_s": 0.02 }))],
        50,
        1e-4,
        1e-3,
    );
}

#[test]
fn darcy_200_steps_agree() {
    // a moving flow: round-off grows with the motion; 1e-3 of a spacing
    two_hundred_steps(
        "darcy_column.json",
        &[("/numerics/dt", json!({ "fixed_s": 0.005 }))],
        1,
        1e-3,
        2e-3,
    );
}

#[test]
fn inflow_and_deletion_200_steps_agree() {
    // compared after every step: refills and deletions at the same steps. At dt = 0.02 s
    // the zone's first row (half an 8 mm row above its face, moving 2e-3 / 0.39 m/s)
    // reached the face exactly at step 39, where f32 and f64 round the tie apart; 0.021 s
    // puts every row's crossing mid-step (37.1 steps, then every 74.3)
    two_hundred_steps(
        "recharge_box.json",
        &[("/numerics/dt", json!({ "fixed_s": 0.021 }))],
        1,
        1e-3,
        2e-3,
    );
}

#[test]
fn staggered_inflow_200_steps_agree() {
    // a zone converting lane by lane (each lane its own depth past the face): the same
    // lanes refill at the same steps on both paths (0.021 s: no crossing tie, above)
    two_hundred_steps(
        "recharge_box.json",
        &[
            ("/numerics/dt", json!({ "fixed_s": 0.021 })),
            ("/inflows/0/staggered", json!(true)),
        ],
        1,
        1e-3,
        2e-3,
    );
}

#[test]
fn held_deletion_200_steps_agree() {
    // a deletion zone that holds its volume opens on the same steps on both paths
    two_hundred_steps(
        "recharge_box.json",
        &[
            // 0.021 s: no crossing tie (inflow_and_deletion_200_steps_agree)
            ("/numerics/dt", json!({ "fixed_s": 0.021 })),
            ("/deletions/0/hold_volume", json!(true)),
        ],
        1,
        1e-3,
        2e-3,
    );
}

#[test]
fn lock_exchange_200_steps_agree() {
    // density-driven flow with dispersion
    two_hundred_steps(
        "lock_exchange.json",
        &[("/numerics/dt", json!({ "fixed_s": 0.01 }))],
        50,
        1e-3,
        2e-3,
    );
}

#[test]
fn diffusion_every_7_steps_200_steps_agree() {
    // the transport every 7 steps with their summed dt: 7 does not divide the 50-step
    // batches, so the GPU's step counter and summed dt must carry across submissions (a
    // diffusing front, where a transport step more or less shows in the salinity)
    two_hundred_steps(
        "salt_diffusion.json",
        &[
            ("/numerics/dt", json!({ "fixed_s": 0.01 })),
            ("/numerics/dispersion_every_steps", json!(7)),
        ],
        50,
        1e-3,
        2e-3,
    );
}

#[test]
fn porosity_jump_200_steps_agree() {
    // the ramp outside the medium, on both paths
    two_hundred_steps(
        "jump_vertical.json",
        &[("/numerics/dt", json!({ "fixed_s": 0.0015 }))],
        50,
        1e-3,
        2e-3,
    );
}

#[test]
fn sinks_200_steps_agree() {
    // every method: the same particles deleted at the same steps, budgets within 1 %
    for m in ["spr", "mrpr_k", "mrpr_e", "cmr"] {
        two_hundred_steps(
            "sink_box.json",
            &[
                ("/numerics/dt", json!({ "fixed_s": 0.02 })),
                ("/sinks/0/method", json!(m)),
            ],
            1,
            1e-3,
            2e-3,
        );
    }
}

#[test]
fn well_screen_200_steps_agree() {
    // a screen of a fifth of the sand's drag around the SPR well: the GPU finds it among
    // the media as the CPU does (dt lambda = 3.4 in the screen; at a tenth, 1.7, the
    // column's sideways offset grew 1.6x a step for 45 steps on both paths, from the f32
    // seeding's 1e-9 m to a millimetre on the GPU: docs/validation/well-screen.md)
    two_hundred_steps(
        "sink_box.json",
        &[
            ("/numerics/dt", json!({ "fixed_s": 0.02 })),
            (
                "/sinks/0/screen",
                json!({ "length_m": 0.03, "drag_factor": 0.2 }),
            ),
        ],
        1,
        2e-3,
        2e-3,
    );
}

#[test]
fn deep_screen_gain_cap_200_steps_agree() {
    // the repulsion's gain cap binds in the screen and the sand near it (tests/sinks.rs,
    // screen_deep_in_fine_sand_holds_still_under_the_gain_cap): without it the paper's
    // repulsion overshoots there, and by 200 steps the screen's column swings at 0.1 m/s
    two_hundred_steps("sink_box.json", &common::deep_screen_edits(), 1, 2e-3, 2e-3);
}

#[test]
fn head_dependent_inflow_200_steps_agree() {
    // a well drawing down a box fed by a head-dependent side inflow: the zone's speed
    // follows the head at two probes (on the GPU from the GPU's particles); a column of
    // refills and the sink's deletions at the same steps
    two_hundred_steps(
        "sink_box.json",
        &[
            ("/numerics/dt", json!({ "fixed_s": 0.02 })),
            ("/inflows", common::head_dependent_side_zone()),
        ],
        1,
        // the fastest motion of these tests (the inflow face): 2e-3 of a spacing
        2e-3,
        2e-3,
    );
}

#[test]
fn upconing_scene_200_steps_agree() {
    // the whole Werner scene: layered salt, head-dependent zones on both sides, an SPR well
    // pumping 3x the experiment's rate, so that it deletes within the 200 steps
    two_hundred_steps(
        "upconing_werner2009.json",
        &[
            ("/numerics/dt", json!({ "fixed_s": 0.028 })),
            ("/sinks/0/rate_m3_s", json!(2.1e-6)),
            ("/outputs", json!({ "vtk": false, "png": false })),
        ],
        50,
        1e-3,
        2e-3,
    );
}

#[test]
fn sea_boundary_200_steps_agree() {
    // the sea boundary's exchange, compared after every step: a draining box (deletions
    // among the band's top rows) and a fresh box beside a salt sea (the swap and the
    // column shift change the band's salinity)
    for name in ["sea_drainage.json", "sea_intrusion.json"] {
        two_hundred_steps(
            name,
            &[("/numerics/dt", json!({ "fixed_s": 0.02 }))],
            1,
            1e-3,
            2e-3,
        );
    }
}

#[test]
fn resumed_runs_agree() {
    // both paths rebuilt after 100 of the 200 steps from a checkpoint of their own state:
    // the inflow and deletion counts go on from the checkpoint's (the GPU counts from zero
    // and adds them), a held deletion zone keeps the start's volume, the sea boundary its
    // budgets, with the tolerances of the uninterrupted comparisons above
    let dt = |s: f64| ("/numerics/dt", json!({ "fixed_s": s }));
    two_hundred_steps_resumed("recharge_box.json", &[dt(0.021)], 1, 1e-3, 2e-3, true);
    two_hundred_steps_resumed(
        "recharge_box.json",
        &[dt(0.021), ("/deletions/0/hold_volume", json!(true))],
        1,
        1e-3,
        2e-3,
        true,
    );
    two_hundred_steps_resumed("sea_drainage.json", &[dt(0.02)], 1, 1e-3, 2e-3, true);
}

/// The neighbour list's slots follow the scene (eisph::gpu::list_slots): at h_factor 2 a
/// particle in the porosity ramp has more candidates than the 64 slots of h_factor 1.2,
/// and the GPU still agrees with the CPU over 200 steps.
#[test]
fn wide_kernel_200_steps_agree() {
    // without the density relaxation the case now sets, the scene this bound was set on
    // (with it a fast particle in the ramp ran 1.5e-3 to 2.3e-3 apart, varying between
    // runs with the GPU sort's order)
    let edits = [
        ("/numerics/dt", json!({ "fixed_s": 0.0015 })),
        ("/numerics/h_factor", json!(2.0)),
        ("/numerics/density_relaxation", json!(0.0)),
    ];
    let case = common::case_with("jump_vertical.json", &edits);
    let scene = Scene::from_case(&case).unwrap();
    let mut cpu = CpuSim::new(scene.clone());
    cpu.sort();
    let (most, slots) = (cpu.cand.max_len(), eisph::gpu::list_slots(&scene));
    eprintln!("h_factor 2: at most {most} candidates, {slots} slots");
    assert!(most > eisph::gpu::NB_MIN && slots >= most * 3 / 2);
    // positions within 2e-3 of a spacing, twice porosity_jump_200_steps_agree's: a
    // particle sums about 2.5 times the pairs in f32 (measured 7.8e-4)
    two_hundred_steps("jump_vertical.json", &edits, 50, 2e-3, 2e-3);
}

/// Runs `steps` steps of `name` at the fixed step dt with `edits` on the GPU and the CPU,
/// and on the CPU without the last edit (the option under test): the largest position
/// difference between the two paths, and the option's own effect, in spacings.
fn option_on_both_paths(
    ctx: eisph::gpu::GpuContext,
    name: &str,
    edits: &[(&str, serde_json::Value)],
    dt: f64,
    steps: u64,
) -> (f64, f64) {
    let case = common::case_with(name, edits);
    let (mut gpu, mut cpu) = gpu_and_cpu(&case, 2.0 * steps as f64 * dt, ctx);
    let plain = common::case_with(name, &edits[..edits.len() - 1]);
    let mut without = CpuSim::new(Scene::from_case(&plain).unwrap());
    gpu.step_n(steps).unwrap();
    gpu.sync().unwrap();
    for _ in 0..steps {
        cpu.step_with(dt);
        without.step_with(dt);
    }
    let pos = |s: &Scene| -> HashMap<u32, (f64, f64)> {
        (0..s.particles.len())
            .filter(|&i| s.particles.kind[i] == eisph::scene::FLUID)
            .map(|i| (s.particles.id[i], (s.particles.x[i], s.particles.y[i])))
            .collect()
    };
    let (g, c, u) = (pos(&gpu.scene), pos(&cpu.scene), pos(&without.scene));
    let worst = |a: &HashMap<u32, (f64, f64)>, b: &HashMap<u32, (f64, f64)>| {
        a.iter()
            .filter_map(|(id, p)| b.get(id).map(|q| (p.0 - q.0).hypot(p.1 - q.1)))
            .fold(0.0, f64::max)
    };
    assert_eq!(
        g.len(),
        c.len(),
        "{name}: the paths hold different particles"
    );
    let dx = cpu.scene.params.dx;
    let (paths, effect) = (worst(&g, &c) / dx, worst(&c, &u) / dx);
    eprintln!("{name}: {steps} steps, the option's effect {effect:.3e} of a spacing, gpu against cpu {paths:.3e}");
    (paths, effect)
}

/// Particle shifting (numerics.shifting) on both paths: the dam break's first 60 steps at a
/// fixed step, with A = 2. The shift must move the particles by far more than the two paths
/// differ: the GPU and CPU positions agree within a tenth of the shift's own effect (the
/// CPU run without shifting against the one with it), and within 2e-3 of a spacing (f32
/// positions and sums over 60 steps of a fast flow).
#[test]
fn shifting_agrees_with_the_cpu() {
    let Some(ctx) = for_test("shifting_agrees_with_the_cpu") else {
        return;
    };
    let edits = [
        ("/numerics/dt", json!({ "fixed_s": 5e-4 })),
        ("/numerics/shifting", json!(2.0)),
    ];
    let (paths, effect) = option_on_both_paths(ctx, "dam_break.json", &edits, 5e-4, 60);
    assert!(effect > 1e-2, "the shift moved nothing: {effect}");
    assert!(
        paths < 0.1 * effect,
        "gpu {paths} against the effect {effect}"
    );
    assert!(paths < 2e-3, "gpu against cpu {paths}");
}

/// Density relaxation (numerics.density_relaxation) on both paths: the sea-boundary lens at
/// 15 mm, 200 steps of 0.02 s with beta = 0.1, in which the island (left alone) packs
/// denser under its recharge. The GPU and CPU agree within a tenth of the relaxation's own
/// effect, and within 2e-3 of a spacing.
#[test]
fn density_relaxation_agrees_with_the_cpu() {
    let Some(ctx) = for_test("density_relaxation_agrees_with_the_cpu") else {
        return;
    };
    let edits = [
        ("/numerics/dt", json!({ "fixed_s": 0.02 })),
        ("/numerics/density_relaxation", json!(0.1)),
    ];
    let name = "lens_stoeckl2012_sea_boundary_dx15mm.json";
    let (paths, effect) = option_on_both_paths(ctx, name, &edits, 0.02, 200);
    assert!(effect > 1e-3, "the relaxation moved nothing: {effect}");
    assert!(
        paths < 0.1 * effect,
        "gpu {paths} against the effect {effect}"
    );
    assert!(paths < 2e-3, "gpu against cpu {paths}");
}

#[test]
fn wendland_kernel_200_steps_agree() {
    // a sink's kernel-weighted source and removal (MRPR_K), on the Wendland kernel; the
    // bounds of sinks_200_steps_agree
    two_hundred_steps(
        "sink_box.json",
        &[
            ("/numerics/dt", json!({ "fixed_s": 0.02 })),
            ("/numerics/kernel", json!("wendland_c2")),
            ("/sinks/0/method", json!("mrpr_k")),
        ],
        1,
        1e-3,
        2e-3,
    );
}

#[test]
fn confined_box_200_steps_agree() {
    // the confined aquifer at rest (closed top, capped repulsion, top ghosts at the top
    // row's pressure): as the open box at rest, positions within 1e-4 of a spacing and
    // pressures within 1e-3 of the largest
    let mut edits = common::confined_box_edits();
    edits.push(("/numerics/dt", json!({ "fixed_s": 0.02 })));
    two_hundred_steps("hydrostatic_porous.json", &edits, 50, 1e-4, 1e-3);
}

#[test]
fn settled_open_water_stays_at_rest_on_both_paths() {
    // open water settled on the CPU path before the run (numerics.settle) and then run on
    // both paths: the GPU's f32 state must hold the rest the CPU's holds (under 1e-4 m/s,
    // the bound; the CPU path measured 5e-9 m/s over 30 s), and the two agree per
    // particle within 1e-3 of a spacing (a few thousand steps of f32 round-off at rest)
    let Some(ctx) = for_test("settled open water") else {
        return;
    };
    let end = 2.0;
    let case = common::case_with("hydrostatic_free.json", &[]);
    let scene = eisph::run::settled(&case, Scene::from_case(&case).unwrap()).unwrap();
    let mut gpu = GpuSim::new(ctx, scene.clone(), end).unwrap();
    let mut cpu = CpuSim::new(scene);
    for k in 1..=4 {
        let t = 0.5 * k as f64;
        gpu.advance(t, u64::MAX).expect("stable on the GPU");
        cpu.advance(t, u64::MAX).expect("stable on the CPU");
        let u = eisph::cpu::timestep::max_speed(gpu.scene().unwrap());
        eprintln!("  t = {t} s: largest speed on the GPU {u:.2e} m/s");
        assert!(u < 1e-4, "GPU path at {t} s: largest speed {u}");
    }
    let dx = case.numerics.dx_m;
    let g = gpu.scene().unwrap().clone();
    let c = &cpu.scene;
    let at: HashMap<u32, usize> = (0..c.particles.len())
        .map(|i| (c.particles.id[i], i))
        .collect();
    let mut x = Cmp::new("positions (of dx)");
    for i in 0..g.particles.len() {
        let j = at[&g.particles.id[i]];
        x.add(g.particles.id[i], g.particles.x[i], c.particles.x[j], dx);
        x.add(g.particles.id[i], g.particles.y[i], c.particles.y[j], dx);
    }
    x.check(1e-3);
}

/// Open water's pressure-lag limit on the GPU path (`lag_shape` in shaders/step.wgsl): open
/// water 0.4 m wide and 0.1 m deep at dx = 10 mm with one sweep a step, where the lag limit
/// sets the step (1.1e-3 s, 0.31 of the open-water limit's). Both paths take 100 adaptive
/// steps, and the GPU path's clock reads the CPU path's within 1e-5 (its f32 sum of the
/// steps), and within 1 % of 100 of the lag's first step, where the open-water limit's
/// step is three times as long.
#[test]
fn the_pressure_lag_limit_sets_the_step_on_both_paths() {
    let Some(ctx) = for_test("the pressure-lag limit") else {
        return;
    };
    let case = common::case_with("hydrostatic_free.json", &common::wide_open_water_edits());
    let scene = Scene::from_case(&case).unwrap();
    let lag = common::lag_step(&scene);
    let prm = &scene.params;
    let eisph::case::TimeStep::Adaptive(f) = prm.dt else {
        panic!("the case's step is adaptive")
    };
    let depth = eisph::limits::water_depth(&scene);
    let open = f.open_water * prm.h_factor * prm.dx / (prm.g_abs * depth).sqrt();
    assert!(
        lag < 0.6 * open,
        "the lag limit {lag} does not bind (open water {open})"
    );
    let mut gpu = GpuSim::new(ctx, scene.clone(), 1.0).unwrap();
    let mut cpu = CpuSim::new(scene);
    gpu.advance(1.0, 100).expect("stable on the GPU");
    cpu.advance(1.0, 100).expect("stable on the CPU");
    let (tg, tc) = (gpu.scene().unwrap().state.time, cpu.scene.state.time);
    eprintln!("  100 steps: gpu {tg:.6e} s, cpu {tc:.6e} s; the lag's step {lag:.4e} s, open water's {open:.4e} s");
    assert!((tg / tc - 1.0).abs() < 1e-5, "gpu {tg} cpu {tc}");
    // the limit reads the water's depth each step, which moves by a fraction of a spacing
    // as the seeded water leaves its lattice: within 1 % of the first step's (0.4 %)
    assert!(
        (tc / (100.0 * lag) - 1.0).abs() < 1e-2,
        "cpu {tc}, 100 lag steps {}",
        100.0 * lag
    );
}
