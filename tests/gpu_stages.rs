//! The GPU path held to the CPU path stage by stage: the sort's grid, and each stage of a
//! step run once from the same state on both paths, per particle. They run on whatever
//! adapter wgpu finds (lavapipe in CI, with EISPH_REQUIRE_GPU=1 so that a missing adapter
//! fails) and say "skipped" without one.

mod common;

use common::gpu::{gpu_and_cpu, Cmp};
use eisph::cpu::CpuSim;
use eisph::gpu::{context::for_test, GpuSim, Stage};
use eisph::Scene;
use serde_json::json;
use std::collections::HashMap;

#[test]
fn gpu_grid_equals_cpu_grid() {
    let Some(ctx) = for_test("gpu_grid_equals_cpu_grid") else {
        return;
    };
    let case = common::case_with("recharge_box.json", &[]);
    let (mut gpu, mut cpu) = gpu_and_cpu(&case, 1.0, ctx);
    gpu.partial_step(Stage::Sort).unwrap();
    cpu.sort();
    let starts = gpu.read_cell_start().unwrap();
    let cells = cpu.grid.cells();
    assert_eq!(
        &starts[..cells + 1],
        &cpu.grid.start[..cells + 1],
        "cell starts"
    );
    // the same particles in each cell (the order inside a cell follows the atomics)
    let parts = gpu.read_particles().unwrap();
    for c in 0..cells {
        let (a, b) = (starts[c] as usize, starts[c + 1] as usize);
        let mut g: Vec<u32> = parts[a..b].iter().map(|q| q.id).collect();
        let mut k: Vec<u32> = cpu.scene.particles.id[a..b].to_vec();
        g.sort();
        k.sort();
        assert_eq!(g, k, "cell {c}");
    }
}

/// Each stage, run once from the same state on both paths, agrees per particle. The
/// tolerances are f32 round-off scaled by each quantity's natural size: sums of ~30
/// neighbour terms in f32 carry about 1e-6 of their largest term.
#[test]
fn each_stage_agrees_with_the_cpu() {
    // walls of both kinds, inflow and deletion
    stages_agree("recharge_box.json");
}

#[test]
fn each_stage_agrees_with_the_cpu_with_salt() {
    // fresh beside salt: density coupling and the dispersion stage
    stages_agree("lock_exchange.json");
}

#[test]
fn each_stage_agrees_with_the_cpu_with_the_paper_free_surface() {
    // open water: a step within its limit (0.3 h/sqrt(gH) is 1.8e-3 s here)
    stages_agree_with(
        "hydrostatic_free.json",
        &[
            ("/numerics/free_surface", json!({ "threshold": 0.85 })),
            ("/numerics/dt", json!({ "fixed_s": 0.0015 })),
        ],
    );
}

fn stages_agree(name: &str) {
    stages_agree_with(name, &[]);
}

fn stages_agree_with(name: &str, extra: &[(&str, serde_json::Value)]) {
    let Some(ctx) = for_test(name) else {
        return;
    };
    let mut edits = vec![("/numerics/dt", json!({ "fixed_s": 0.01 }))];
    edits.extend(extra.iter().cloned());
    let case = common::case_with(name, &edits);
    let dt = match case.numerics.dt {
        eisph::case::TimeStep::FixedS(dt) => dt,
        _ => unreachable!("the edits fix dt"),
    };
    let scene = Scene::from_case(&case).unwrap();
    // run the CPU a few steps so that the state is not a lattice at rest
    let mut warm = CpuSim::new(scene);
    for _ in 0..30 {
        warm.step_with(dt);
    }
    eprintln!(
        "{name}: warmed up {} steps of {dt} s, {} particles, max speed {:.2e} m/s",
        warm.scene.state.step,
        warm.scene.particles.len(),
        eisph::cpu::timestep::max_speed(&warm.scene)
    );
    let ctx_holder = Some(ctx);
    let mut ctx_opt = ctx_holder;
    for upto in [
        Stage::Predictor,
        Stage::Divergence,
        Stage::Pressure,
        Stage::Correct,
        Stage::Full,
    ] {
        let ctx = ctx_opt
            .take()
            .unwrap_or_else(|| eisph::gpu::GpuContext::new().unwrap());
        let mut gpu = GpuSim::new(ctx, warm.scene.clone(), 10.0).unwrap();
        let mut cpu = CpuSim::new(warm.scene.clone());
        cpu.sort();
        // the scene's one schedule, as the GPU records it (the sort done above)
        let schedule = eisph::backend::schedule(&cpu.scene);
        for &pass in schedule.iter().take_while(|p| p.stage() <= upto) {
            if pass != eisph::backend::Pass::Sort {
                cpu.run_pass(pass, dt);
            }
        }
        gpu.partial_step(upto).unwrap();
        let gp = gpu.read_particles().unwrap();
        let gw = gpu.read_work().unwrap();
        let pt = &cpu.scene.particles;
        let by_id: HashMap<u32, usize> = (0..pt.len()).map(|i| (pt.id[i], i)).collect();
        eprintln!("stage {upto:?}:");
        let s = cpu.scene.params.dx;
        let mut c = Cmp::new("salinity");
        let (mut xs, mut us, mut div, mut a, mut p, mut x, mut u) = (
            Cmp::new("x*"),
            Cmp::new("u*"),
            Cmp::new("div"),
            Cmp::new("a_diag"),
            Cmp::new("p"),
            Cmp::new("x"),
            Cmp::new("u"),
        );
        let pmax = pt.p.iter().cloned().fold(1.0, f64::max);
        let amax = cpu.work.a_diag.iter().cloned().fold(1e-30, f64::max);
        let umax = cpu
            .work
            .usx
            .iter()
            .chain(cpu.work.usy.iter())
            .map(|v| v.abs())
            .fold(1e-6, f64::max);
        let divmax = cpu.work.div.iter().map(|v| v.abs()).fold(1e-9, f64::max);
        let mut matched = 0;
        for (k, q) in gp.iter().enumerate() {
            if q.kind == eisph::scene::DEAD && upto < Stage::Full {
                continue;
            }
            let Some(&i) = by_id.get(&q.id) else { continue };
            matched += 1;
            if upto < Stage::Full && pt.kind[i] == eisph::scene::FLUID {
                let w = &gw[k];
                xs.add(q.id, w.xs[0] as f64, cpu.work.xs[i], s);
                xs.add(q.id, w.xs[1] as f64, cpu.work.ys[i], s);
                us.add(q.id, w.us[0] as f64, cpu.work.usx[i], umax);
                us.add(q.id, w.us[1] as f64, cpu.work.usy[i], umax);
                if upto >= Stage::Divergence && upto < Stage::Correct {
                    div.add(q.id, w.div as f64, cpu.work.div[i], divmax);
                    a.add(q.id, w.a_diag as f64, cpu.work.a_diag[i], amax);
                }
            }
            if pt.kind[i] == eisph::scene::FLUID {
                p.add(q.id, q.p as f64, pt.p[i], pmax);
                x.add(q.id, q.pos[0] as f64, pt.x[i], s);
                x.add(q.id, q.pos[1] as f64, pt.y[i], s);
                u.add(q.id, q.vel[0] as f64, pt.ux[i], umax);
                u.add(q.id, q.vel[1] as f64, pt.uy[i], umax);
                c.add(q.id, q.c as f64, pt.c[i], 1.0);
            }
            assert_eq!(q.kind, pt.kind[i], "kind of particle {}", q.id);
        }
        assert!(matched >= pt.len() - 1, "matched {matched} of {}", pt.len());
        // positions: f32 of a 0.1 m box is 1e-8 m, 2e-6 of a spacing; a larger domain's
        // coordinates carry f32 round-off of about eps_f32 L (L its largest coordinate),
        // taken four times over a spacing (the upconing tank, 1.18 m at dx = 10.3 mm,
        // read 1.1e-5)
        let d = &cpu.scene.params;
        let extent = [d.domain_min, d.domain_max]
            .iter()
            .flatten()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        let pos_tol = 1e-5f64.max(4.0 * f32::EPSILON as f64 * extent / s);
        xs.check(pos_tol);
        us.check(1e-4);
        div.check(1e-3);
        a.check(1e-4);
        // pressure: one Jacobi sweep divides sums of ~30 terms of size p; 5 sweeps compound
        p.check(2e-4);
        x.check(pos_tol);
        u.check(2e-3);
        // salinity in [0, 1]: f32 round-off of a sum of ~30 fluxes
        c.check(1e-5);
        if upto == Stage::Full {
            gpu.sync().unwrap();
            assert_eq!(
                gpu.scene.state.converted_count, cpu.scene.state.converted_count,
                "conversions"
            );
            assert_eq!(
                gpu.scene.state.deleted_count, cpu.scene.state.deleted_count,
                "deletions"
            );
        }
    }
}

#[test]
fn each_stage_agrees_with_the_cpu_with_a_sink_a_sea_and_heads() {
    // the passes the other scenes leave out: a well's source and removal, the sea band's
    // flux and exchange, and the head-dependent zones' speeds
    for name in [
        "sink_box.json",
        "sea_intrusion.json",
        "upconing_werner2009.json",
    ] {
        stages_agree(name);
    }
}

#[test]
fn each_stage_agrees_with_the_cpu_with_the_wendland_kernel() {
    // the kernel and its gradient in every pass that uses them: density-driven flow with
    // dispersion in a porous box, and walls of both kinds with inflow, deletion and the
    // threshold-free free surface (its full sum computed for this kernel)
    for name in ["lock_exchange.json", "recharge_box.json"] {
        stages_agree_with(name, &[("/numerics/kernel", json!("wendland_c2"))]);
    }
}
