//! The GPU path held to the CPU path. The shader and layout checks need no adapter; the
//! others run on whatever adapter wgpu finds (lavapipe in CI, with EISPH_REQUIRE_GPU=1 so
//! that a missing adapter fails) and say "skipped" without one.

mod common;

use eisph::cpu::CpuSim;
use eisph::gpu::{context::for_test, GpuSim, Stage};
use eisph::params;
use eisph::run::Backend;
use eisph::Scene;
use serde_json::json;
use std::collections::HashMap;

fn naga_module(src: &str, name: &str) -> naga::Module {
    let module = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{name}: {e:?}"));
    module
}

#[test]
fn every_shader_parses_and_validates() {
    for (name, _) in eisph::gpu::STAGES {
        naga_module(&eisph::gpu::stage_source(name).unwrap(), name);
    }
    naga_module(eisph::gpu::PREFIX_SUM, "prefix_sum");
}

/// Size and member offsets of a WGSL struct, from naga's layouter.
fn wgsl_layout(module: &naga::Module, name: &str) -> (u32, Vec<(String, u32)>) {
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    for (h, ty) in module.types.iter() {
        if ty.name.as_deref() == Some(name) {
            if let naga::TypeInner::Struct { members, .. } = &ty.inner {
                let m = members
                    .iter()
                    .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                    .collect();
                return (layouter[h].size, m);
            }
        }
    }
    panic!("no struct {name}");
}

macro_rules! check_twin {
    ($module:expr, $wgsl:literal, $rust:ty, [$($field:ident),* $(,)?]) => {{
        let (size, members) = wgsl_layout($module, $wgsl);
        assert_eq!(size as usize, std::mem::size_of::<$rust>(), "{} size", $wgsl);
        let rust: Vec<(String, u32)> = vec![$((stringify!($field).to_string(), std::mem::offset_of!($rust, $field) as u32)),*];
        assert_eq!(members, rust, "{} members and offsets", $wgsl);
    }};
}

/// The value of a u32 `const` of a WGSL module.
fn wgsl_const(module: &naga::Module, name: &str) -> naga::Literal {
    let c = module
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("no const {name}"))
        .1;
    match module.global_expressions[c.init] {
        naga::Expression::Literal(v) => v,
        ref e => panic!("const {name} is {e:?}"),
    }
}

fn wgsl_u32_const(module: &naga::Module, name: &str) -> u32 {
    match wgsl_const(module, name) {
        naga::Literal::U32(v) => v,
        v => panic!("const {name} is {v:?}"),
    }
}

/// The state words and limits that common.wgsl writes out as constants agree with their
/// Rust twins (src/params.rs), which the host reads and sizes by.
#[test]
fn wgsl_state_words_match_their_rust_twins() {
    let m = naga_module(&eisph::gpu::stage_source("step").unwrap(), "step");
    for (name, rust) in [
        ("S_N_TOTAL", params::state::N_TOTAL),
        ("S_N_LIVE", params::state::N_LIVE),
        ("S_OVERFLOW", params::state::OVERFLOW),
        ("S_UNSTABLE", params::state::UNSTABLE),
        ("S_UNSTABLE_ID", params::state::UNSTABLE_ID),
        ("S_NB_OVERFLOW", params::state::NB_OVERFLOW),
        ("S_SORT", params::state::SORT),
        ("S_MUST_SORT", params::state::MUST_SORT),
        ("S_SEA_LOOPS", params::state::SEA_LOOPS),
        ("S_DEL_VOLUME", params::state::DEL_VOLUME),
        ("S_GAIN_CAPPED", params::state::GAIN_CAPPED),
        ("S_ZONE0", params::state::ZONE0),
        ("MAX_HELD_DELETIONS", params::MAX_HELD_DELETIONS),
    ] {
        assert_eq!(wgsl_u32_const(&m, name) as usize, rust, "{name}");
    }
    assert_eq!(
        wgsl_const(&m, "SHIFT_SURFACE"),
        naga::Literal::F32(eisph::cpu::correct::SHIFT_SURFACE as f32),
        "SHIFT_SURFACE"
    );
}

#[test]
fn wgsl_structs_match_their_rust_twins() {
    let m = naga_module(&eisph::gpu::stage_source("predictor").unwrap(), "predictor");
    check_twin!(
        &m,
        "Params",
        params::Params,
        [
            domain_min,
            domain_max,
            gravity,
            grid_origin,
            cell,
            nx,
            ny,
            ncells,
            h_factor,
            dx,
            h_max,
            g_abs,
            rho_f,
            rho_s,
            mu_f,
            mu_s,
            walls,
            wall_spacing,
            r_c,
            lj_floor,
            sweeps,
            drag_semi,
            fs_mode,
            fs_threshold,
            n_media,
            open_g_full_h2,
            n_zones,
            n_deletions,
            capacity,
            dt_fixed,
            cfl,
            dt_static,
            open_coef,
            porous_coef,
            water_depth0,
            vol_unit,
            speed_limit,
            has_salt,
            salt_paper_weight,
            disp_harmonic,
            molecular_diffusion,
            open_disp_a,
            open_disp_b,
            disp_coef,
            disp_max,
            grad_capped,
            repulsion_cap,
            cap_porous_only,
            n_sinks,
            sea_side,
            sea_level,
            sea_salinity,
            sea_rho,
            sea_c,
            sea_lc,
            sea_band_h,
            sea_surface_ksum,
            sea_sx,
            sea_sy,
            sea_vp,
            sea_columns,
            disp_every,
            p_clamp,
            one,
            shift_a,
            density_relaxation,
            kernel,
            rep_stab,
            pad6,
        ]
    );
    check_twin!(
        &m,
        "Particle",
        params::Particle,
        [pos, vel, p, c, rho, m, vp, eps, invk, h, kind, zone, id, vp0, sea_acc, h_list]
    );
    check_twin!(
        &m,
        "Work",
        params::Work,
        [
            xs, us, eps_s, invk_s, h_s, gfull_s, s, div, a_diag, ksum, rhs, gamma, sea_alpha,
            sea_p, sea_q, pad
        ]
    );
    check_twin!(
        &m,
        "Medium",
        params::Medium,
        [
            bbox, eps, invk, ramp_width, g_full_h2, vert_start, vert_count, edge_start, edge_count,
            disp_l, disp_t, disp_a, disp_b
        ]
    );
    check_twin!(
        &m,
        "Zone",
        params::Zone,
        [
            a,
            n,
            v,
            thickness,
            salinity,
            rho,
            vp,
            p_mode,
            p_value,
            head_coef,
            head_b,
            head_offset,
            probe_start,
            probe_count,
            row_s,
            t,
            lane_w,
            pad
        ]
    );
    check_twin!(
        &m,
        "Deletion",
        params::Deletion,
        [x0, x1, above, hold, t_lo, t_hi, pad]
    );
    check_twin!(
        &m,
        "Sink",
        params::Sink,
        [pos, rate, method, zeta, cycle, salinity, deleted, int_q, extracted, salt, pad]
    );
    check_twin!(
        &m,
        "SeaHead",
        params::SeaHead,
        [
            int_out,
            int_in,
            deleted,
            inserted,
            held,
            held_salt,
            salt_in,
            salt_out,
            ppe,
            deleted_count,
            inserted_count
        ]
    );
    let s = naga_module(eisph::gpu::PREFIX_SUM, "prefix_sum");
    check_twin!(
        &s,
        "Level",
        params::Level,
        [offset_in, n_in, offset_out, gate]
    );
}

fn read_u32(ctx: &eisph::gpu::GpuContext, buf: &wgpu::Buffer, n: usize) -> Vec<u32> {
    let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: (n * 4).max(4) as u64,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    enc.copy_buffer_to_buffer(buf, 0, &staging, 0, (n * 4) as u64);
    ctx.queue.submit(Some(enc.finish()));
    let slice = staging.slice(..);
    slice.map_async(wgpu::MapMode::Read, |r| r.unwrap());
    ctx.device
        .poll(wgpu::PollType::wait_indefinitely())
        .unwrap();
    let v = bytemuck::cast_slice(&slice.get_mapped_range().unwrap()).to_vec();
    v
}

#[test]
fn prefix_sum_equals_cpu_scan() {
    let Some(ctx) = for_test("prefix_sum_equals_cpu_scan") else {
        return;
    };
    use wgpu::util::DeviceExt;
    for n in [0usize, 1, 255, 256, 257, 65_537, 1_000_000] {
        let mut seed = 12345u64 + n as u64;
        let input: Vec<u32> = (0..n)
            .map(|_| {
                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
                ((seed >> 33) % 7) as u32
            })
            .collect();
        let usage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_SRC
            | wgpu::BufferUsages::COPY_DST;
        let mut bytes = bytemuck::cast_slice::<u32, u8>(&input).to_vec();
        bytes.resize(bytes.len().max(4), 0);
        let inb = ctx
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: None,
                contents: &bytes,
                usage,
            });
        let outb = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: None,
            size: (n * 4).max(4) as u64,
            usage,
            mapped_at_creation: false,
        });
        let scan = eisph::gpu::scan::Scan::new(&ctx, n, None);
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        scan.record(&mut enc, Some(&inb), &outb);
        ctx.queue.submit(Some(enc.finish()));
        let got = read_u32(&ctx, &outb, n);
        let mut want = Vec::with_capacity(n);
        let mut s = 0u32;
        for &v in &input {
            want.push(s);
            s += v;
        }
        if let Some(k) = (0..n).find(|&k| got[k] != want[k]) {
            panic!(
                "n = {n}: first difference at {k}: {} against {}",
                got[k], want[k]
            );
        }
    }
}

fn gpu_and_cpu(case: &eisph::Case, end: f64, ctx: eisph::gpu::GpuContext) -> (GpuSim, CpuSim) {
    let scene = Scene::from_case(case).unwrap();
    let gpu = GpuSim::new(ctx, scene.clone(), end).unwrap();
    (gpu, CpuSim::new(scene))
}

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

/// Relative-and-absolute closeness, reporting the worst particle.
struct Cmp {
    name: &'static str,
    worst: f64,
    at: u32,
}

impl Cmp {
    fn new(name: &'static str) -> Cmp {
        Cmp {
            name,
            worst: 0.0,
            at: 0,
        }
    }
    fn add(&mut self, id: u32, gpu: f64, cpu: f64, scale: f64) {
        let e = (gpu - cpu).abs() / scale;
        if e > self.worst || e.is_nan() {
            self.worst = if e.is_nan() { f64::INFINITY } else { e };
            self.at = id;
        }
    }
    fn check(&self, tol: f64) {
        eprintln!(
            "  {}: worst {:.3e} (particle {})",
            self.name, self.worst, self.at
        );
        assert!(
            self.worst <= tol,
            "{}: {:.3e} at particle {} above {tol:e}",
            self.name,
            self.worst,
            self.at
        );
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
        warm.scene.step,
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
        use eisph::cpu::*;
        if upto >= Stage::Predictor {
            predictor::run(&cpu.scene, &cpu.cand, &mut cpu.work, dt);
        }
        if upto >= Stage::Divergence {
            divergence::run(&cpu.scene, &cpu.cand, &mut cpu.work, dt);
        }
        if upto >= Stage::Pressure {
            pressure::run(&mut cpu.scene, &mut cpu.work, dt);
        }
        if upto >= Stage::Correct {
            correct::run(&mut cpu.scene, &cpu.work, dt);
        }
        if upto >= Stage::Full {
            if cpu.scene.params.has_salt {
                dispersion::run(&mut cpu.scene, &cpu.cand, dt);
            }
            boundary::run(&mut cpu.scene, dt);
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
        // positions: f32 of a 0.1 m box is 1e-8 m, 2e-6 of a spacing
        xs.check(1e-5);
        us.check(1e-4);
        div.check(1e-3);
        a.check(1e-4);
        // pressure: one Jacobi sweep divides sums of ~30 terms of size p; 5 sweeps compound
        p.check(2e-4);
        x.check(1e-5);
        u.check(2e-3);
        // salinity in [0, 1]: f32 round-off of a sum of ~30 fluxes
        c.check(1e-5);
        if upto == Stage::Full {
            gpu.sync().unwrap();
            assert_eq!(
                gpu.scene.converted_count, cpu.scene.converted_count,
                "conversions"
            );
            assert_eq!(
                gpu.scene.deleted_count, cpu.scene.deleted_count,
                "deletions"
            );
        }
    }
}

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
    scene: &Scene,
    sort: Option<eisph::checkpoint::SortState>,
) -> (Scene, Option<eisph::checkpoint::SortState>) {
    let ck = eisph::checkpoint::Checkpoint::of(&scene.case, "test", 0, 0, 0.0, &[], scene, sort);
    let ck: eisph::checkpoint::Checkpoint =
        serde_json::from_str(&serde_json::to_string(&ck).unwrap()).unwrap();
    let mut fresh = Scene::from_case(&scene.case).unwrap();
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
            let (g, _) = through_checkpoint(&gpu.scene, None);
            gpu = GpuSim::new(ctx.clone(), g, span).unwrap();
            let (c, sort) = through_checkpoint(&cpu.scene, cpu.sort_state());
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
        let sunk = |s: &Scene| s.sinks.iter().map(|k| k.deleted).sum::<u64>();
        events.push((
            k,
            gpu.scene.converted_count,
            cpu.scene.converted_count,
            gpu.scene.deleted_count + sunk(&gpu.scene),
            cpu.scene.deleted_count + sunk(&cpu.scene),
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

/// The GPU backend through the run loop: outputs at the same times as the CPU.
#[test]
fn gpu_run_loop_lands_on_output_times() {
    let Some(ctx) = for_test("gpu_run_loop_lands_on_output_times") else {
        return;
    };
    let case = common::case_with("hydrostatic_free.json", &[]);
    let scene = Scene::from_case(&case).unwrap();
    let mut gpu = GpuSim::new(ctx, scene, 1.0).unwrap();
    for t in [0.1, 0.25] {
        gpu.advance(t, u64::MAX).unwrap();
        assert!(
            (gpu.time() - t).abs() < 1e-6,
            "time {} against {t}",
            gpu.time()
        );
    }
    let s = gpu.scene().unwrap();
    assert!(eisph::cpu::timestep::max_speed(s) < 1e-2);
}

/// Checks that every real pair within 2 h_ij at positions x with smoothing lengths h is
/// in the neighbour lists; returns the pairs checked, or the first one missing as
/// (i, j, r / h_ij).
fn lists_hold(
    lists: &[Vec<u32>],
    pt: &[params::Particle],
    x: &[[f32; 2]],
    h: &[f32],
) -> Result<usize, (usize, usize, f32)> {
    let mut checked = 0;
    for i in 0..lists.len() {
        if pt[i].kind != eisph::scene::FLUID {
            continue;
        }
        for j in 0..lists.len() {
            if j == i || pt[j].kind == eisph::scene::DEAD {
                continue;
            }
            let r = ((x[i][0] - x[j][0]).powi(2) + (x[i][1] - x[j][1]).powi(2)).sqrt();
            let hij = 0.5 * (h[i] + h[j]);
            // 1e-5 below the support: f32 round-off at its very edge is no miss
            if r < 2.0 * hij * (1.0 - 1e-5) {
                if !lists[i].contains(&(j as u32)) {
                    return Err((i, j, r / hij));
                }
                checked += 1;
            }
        }
    }
    Ok(checked)
}

/// `lists_hold` at the predicted positions of a step run up to its divergence.
fn lists_hold_at_predicted(
    gpu: &GpuSim,
    pt: &[params::Particle],
    w: &[params::Work],
) -> Result<usize, (usize, usize, f32)> {
    let xs: Vec<[f32; 2]> = w.iter().map(|w| w.xs).collect();
    let hs: Vec<f32> = w.iter().map(|w| w.h_s).collect();
    lists_hold(&gpu.read_neighbours().unwrap(), pt, &xs, &hs)
}

/// A step that moves particles further than the neighbour list's margin (the dam break's
/// impact and run-up, up to 0.28 h in a step) must not lose pairs: the GPU builds its
/// list at x^n, and where the step moved a particle past the margin or grew an h past it,
/// builds it again at x* (neighbours.wgsl), and at x^{n+1} for the salinity transport.
/// Every real pair within 2 h_ij at x* must be in the list the divergence reads, and with
/// salt, every pair at x^{n+1} in the list the transport reads. With the list left as
/// built at x^n, particle 161 missed its neighbour 180 at 1.99 h at step 49.
#[test]
fn gpu_neighbour_list_holds_every_pair_where_it_is_used() {
    let Some(ctx) = for_test("gpu_neighbour_list_holds_every_pair_where_it_is_used") else {
        return;
    };
    let salty = json!([
        {"box": {"min": [0.0, 0.0], "max": [0.05, 0.05]}, "salinity": 1.0},
        {"box": {"min": [0.0, 0.0], "max": [0.05, 0.1]}}
    ]);
    for (label, edits) in [
        ("fresh", vec![]),
        ("salt under fresh", vec![("/water", salty)]),
    ] {
        let case = common::case_with("dam_break.json", &edits);
        let mut gpu = GpuSim::new(ctx.clone(), Scene::from_case(&case).unwrap(), 1.0).unwrap();
        let (mut at_star, mut at_new, mut steps_far) = (0usize, 0usize, 0usize);
        let with_salt = !edits.is_empty();
        for step in 0..300 {
            gpu.partial_step(Stage::Divergence).unwrap();
            let pt = gpu.read_particles().unwrap();
            let w = gpu.read_work().unwrap();
            let n = w.len();
            let far = (0..n).any(|i| {
                let d = ((w[i].xs[0] - pt[i].pos[0]).powi(2) + (w[i].xs[1] - pt[i].pos[1]).powi(2))
                    .sqrt();
                d > 0.05 * 1.02 * pt[i].h
            });
            steps_far += far as usize;
            match lists_hold_at_predicted(&gpu, &pt, &w) {
                Ok(k) => at_star += k,
                Err((i, j, q)) => panic!(
                    "{label}, step {step}: particle {} misses its neighbour {} at x* (r = {q:.4} h)",
                    pt[i].id, pt[j].id
                ),
            }
            gpu.step_n(1).unwrap();
            if with_salt {
                let pt = gpu.read_particles().unwrap();
                let lists = gpu.read_neighbours().unwrap();
                let x: Vec<[f32; 2]> = pt.iter().map(|p| p.pos).collect();
                let h: Vec<f32> = pt.iter().map(|p| p.h).collect();
                match lists_hold(&lists, &pt[..lists.len()], &x, &h) {
                    Ok(k) => at_new += k,
                    Err((i, j, q)) => panic!(
                        "{label}, step {step}: particle {} misses its neighbour {} at x^(n+1) (r = {q:.4} h)",
                        pt[i].id, pt[j].id
                    ),
                }
            }
        }
        let relists = gpu.relists().unwrap();
        eprintln!("{label}: {at_star} pairs at x* and {at_new} at x^(n+1) in the lists; {steps_far} of 300 steps moved a particle past the margin; {relists} rebuilds");
        // the check means something only if steps went past the margin and the list was
        // rebuilt
        assert!(steps_far > 0 && relists > 0);
        assert!(!with_salt || at_new > 0);
    }
}

/// In slow porous flow the GPU sorts only when needed (shaders/step.wgsl, step_begin): a
/// porous lock exchange at its adaptive step sorts in under a quarter of its steps, and
/// the list of an earlier sort still holds every pair at x* after the steps it skipped.
#[test]
fn gpu_sorts_only_when_needed() {
    let Some(ctx) = for_test("gpu_sorts_only_when_needed") else {
        return;
    };
    let case = common::case_with("lock_exchange.json", &[]);
    let mut gpu = GpuSim::new(ctx, Scene::from_case(&case).unwrap(), 60.0).unwrap();
    let mut checked = 0;
    for k in 0..8 {
        gpu.step_n(49).unwrap();
        gpu.partial_step(Stage::Divergence).unwrap();
        let pt = gpu.read_particles().unwrap();
        let w = gpu.read_work().unwrap();
        match lists_hold_at_predicted(&gpu, &pt, &w) {
            Ok(n) => checked += n,
            Err((i, j, q)) => panic!(
                "after {} steps: particle {} misses its neighbour {} at x* (r = {q:.4} h)",
                50 * k + 49,
                pt[i].id,
                pt[j].id
            ),
        }
    }
    let (sorts, relists) = (gpu.sorts().unwrap(), gpu.relists().unwrap());
    eprintln!(
        "{sorts} sorts and {relists} rebuilds in 400 steps; {checked} pairs at x* in the lists"
    );
    // the CPU path sorted 13 times in 400 steps of this scene (tests/physics.rs); the GPU's
    // bound on the displacement since the sort (the sum of each step's largest) is cruder
    assert!(sorts < 100, "{sorts} sorts in 400 steps");
    assert!(checked > 0);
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

/// The run loop ends each batch with steps that do not run (it asks for a step or two more
/// than it needs, and the GPU stops at the target). Those steps must keep the particles
/// the last step added: a recharge box advanced in stops of 1.5 steps keeps every
/// inflow refill, as the CPU path does. (When such a step took the last sort's count of
/// live particles, refills made in the step before it were lost.)
#[test]
fn gpu_batches_keep_the_particles_their_last_step_added() {
    let Some(ctx) = for_test("gpu_batches_keep_the_particles_their_last_step_added") else {
        return;
    };
    let dt = 0.02;
    // the rain zone on the water table, so that the slow flow lets steps go without a sort
    let case = common::case_with(
        "recharge_box.json",
        &[
            ("/numerics/dt", json!({ "fixed_s": dt })),
            ("/inflows/0/segment", json!([[0.0, 0.1], [0.1, 0.1]])),
            (
                "/inflows/0/pressure",
                json!({ "hydrostatic": { "level_m": 0.12 } }),
            ),
        ],
    );
    let scene = Scene::from_case(&case).unwrap();
    let mut gpu = GpuSim::new(ctx, scene.clone(), 14.0).unwrap();
    let mut cpu = CpuSim::new(scene);
    for k in 1..=400 {
        gpu.advance(k as f64 * 1.5 * dt, u64::MAX).unwrap();
    }
    for _ in 0..600 {
        cpu.step_with(dt);
    }
    let live = |s: &Scene| {
        (0..s.particles.len())
            .filter(|&i| s.particles.kind[i] != eisph::scene::DEAD)
            .count()
    };
    let (cl, cc) = (live(&cpu.scene), cpu.scene.converted_count);
    let sorts = gpu.sorts().unwrap();
    let g = gpu.scene().unwrap();
    eprintln!(
        "after 600 steps: gpu {} particles, {} converted, {sorts} sorts; cpu {cl}, {cc}",
        live(g),
        g.converted_count
    );
    assert!(cc > 0, "the test needs inflow particles that turn fluid");
    assert!(sorts < 600, "the test needs steps that do not sort");
    assert_eq!((live(g), g.converted_count), (cl, cc));
}

/// The GPU budgets (sinks, sea boundary) are two-f32 sums, ds.wgsl's `ds_add`. Adding
/// 1e-7 twenty thousand times to 1 in plain f32 gives 1.00238 (each add rounds to one unit
/// of 1.19e-7); kept in two words, the sum is 1.002 to about 1e-10 (the low word's own
/// rounding, 2e4 x 2^-48 at most). A compiler that reassociates the two-sum ((a + b) - a
/// folded to b) loses the low word: lavapipe did, until ds.wgsl multiplied its partial sums
/// by a run-time 1 (measured then: 1.0023842, the plain sum). (2e4, not more: lavapipe
/// stops a shader's loops after 65 535 iterations in all, silently.)
#[test]
fn two_float_sums_keep_their_low_word() {
    let Some(ctx) = for_test("two_float_sums_keep_their_low_word") else {
        return;
    };
    let src = format!(
        "{}\n{}",
        eisph::gpu::DS,
        r#"
@group(0) @binding(0) var<storage, read> input: array<f32>;
@group(0) @binding(1) var<storage, read_write> output: array<vec2<f32>>;
fn ds_one() -> f32 {
    return input[3];
}
@compute @workgroup_size(1)
fn main() {
    var acc = vec2<f32>(input[0], 0.0);
    let n = u32(input[2]);
    for (var k = 0u; k < n; k = k + 1u) {
        acc = ds_add(acc, input[1]);
    }
    var plain = input[0];
    for (var k = 0u; k < n; k = k + 1u) {
        plain = plain + input[1];
    }
    output[0] = acc;
    output[1] = vec2<f32>(plain, 0.0);
}
"#
    );
    let dev = &ctx.device;
    let module = dev.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("ds test"),
        source: wgpu::ShaderSource::Wgsl(src.into()),
    });
    let pipeline = dev.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("ds test"),
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    use wgpu::util::DeviceExt;
    let input: [f32; 4] = [1.0, 1e-7, 2e4, 1.0];
    let bytes: Vec<u8> = input.iter().flat_map(|v| v.to_le_bytes()).collect();
    let inp = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("ds in"),
        contents: &bytes,
        usage: wgpu::BufferUsages::STORAGE,
    });
    let out = dev.create_buffer(&wgpu::BufferDescriptor {
        label: Some("ds out"),
        size: 16,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let back = dev.create_buffer(&wgpu::BufferDescriptor {
        label: Some("ds back"),
        size: 16,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let bind = dev.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("ds test"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: inp.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: out.as_entire_binding(),
            },
        ],
    });
    let mut enc = dev.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind, &[]);
        pass.dispatch_workgroups(1, 1, 1);
    }
    enc.copy_buffer_to_buffer(&out, 0, &back, 0, 16);
    ctx.queue.submit([enc.finish()]);
    let slice = back.slice(..);
    slice.map_async(wgpu::MapMode::Read, |r| r.expect("map the read-back"));
    dev.poll(wgpu::PollType::wait_indefinitely())
        .expect("the device");
    let v: Vec<f32> = slice
        .get_mapped_range()
        .expect("mapped range")
        .chunks(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    let ds = v[0] as f64 + v[1] as f64;
    let plain = v[2] as f64;
    let exact = 1.0 + 2e4 * (1e-7f32 as f64);
    eprintln!(
        "{}: two-f32 sum {ds:.12} (hi {}, lo {:e}), plain f32 {plain:.7}, exact {exact:.12}",
        ctx.describe(),
        v[0],
        v[1]
    );
    // the plain sum shows the test can tell: it is 1.2e-3 off
    assert!((plain - exact).abs() > 1e-4, "plain f32 sum {plain}");
    assert!(
        (ds - exact).abs() < 1e-8,
        "two-f32 sum {ds} against {exact}: the low word was lost"
    );
}

/// The sea exchange runs in one invocation. Lavapipe ends an invocation's loops after
/// 65 535 iterations in all without a word, and the exchange once walked every particle,
/// so a sea scene of more particles than that ran with a truncated band there. Now a
/// parallel pass collects the band and the particles near the wall, and the exchange walks
/// only those: the box at rest at a 0.4 mm spacing (some 66 000 particles, a band of about
/// a thousand) takes its step on any adapter, its exchange counting a small fraction of the limit
/// (it counts, and a CPU adapter near the limit would stop the run with an error).
#[test]
fn sea_exchange_walks_the_band_not_every_particle() {
    let Some(ctx) = for_test("sea_exchange_walks_the_band_not_every_particle") else {
        return;
    };
    let case = common::case_with("sea_rest.json", &[("/numerics/dx_m", json!(0.0004))]);
    let scene = Scene::from_case(&case).unwrap();
    let n = scene.fluid_count();
    assert!(
        n as u32 > eisph::gpu::CPU_ADAPTER_LOOPS,
        "{n} particles: not past the limit"
    );
    let mut sim = GpuSim::new(ctx, scene, 1.0).unwrap();
    sim.advance(0.02, 1).expect("the step");
    let loops = sim.sea_loops().unwrap();
    eprintln!("{n} particles: the exchange made {loops} loop iterations");
    // measured 26 349 (walking every particle took 66 144 and more: the cap): a heap
    // sort of the band, about 1.5 m log2 m, and nine passes over it (the exchange's five,
    // four deletion searches); half the cap leaves room for the rounding of m
    assert!(
        loops > 0 && loops < eisph::gpu::CPU_ADAPTER_LOOPS / 2,
        "{loops} iterations"
    );
}

#[test]
fn gpu_advance_without_a_target_takes_its_steps() {
    let Some(ctx) = for_test("gpu_advance_without_a_target_takes_its_steps") else {
        return;
    };
    let case = common::case_with("recharge_box.json", &[]);
    let mut sim = GpuSim::new(ctx, Scene::from_case(&case).unwrap(), 1.0).unwrap();
    assert_eq!(sim.advance(f64::INFINITY, 3).unwrap(), 3);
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
fn each_stage_agrees_with_the_cpu_with_the_wendland_kernel() {
    // the kernel and its gradient in every pass that uses them: density-driven flow with
    // dispersion in a porous box, and walls of both kinds with inflow, deletion and the
    // threshold-free free surface (its full sum computed for this kernel)
    for name in ["lock_exchange.json", "recharge_box.json"] {
        stages_agree_with(name, &[("/numerics/kernel", json!("wendland_c2"))]);
    }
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
