//! The GPU path's own machinery: the prefix sum, the run loop and its batches, the
//! neighbour lists and when they are sorted and rebuilt, the sea exchange's loop count.
//! They run on whatever adapter wgpu finds (lavapipe in CI, with EISPH_REQUIRE_GPU=1 so
//! that a missing adapter fails) and say "skipped" without one.

mod common;

use eisph::cpu::CpuSim;
use eisph::gpu::{context::for_test, GpuSim, Stage};
use eisph::params;
use eisph::run::Backend;
use eisph::Scene;
use serde_json::json;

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
    w: &[params::GpuWork],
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
        // 200 steps: the impact and the run-up. Past step 225 the GPU dam break is sometimes
        // flagged unstable under load (particle 97 at steps 229-231, beside other GPU tests
        // and a build: 1 of 14 runs before 2026-12-24's moves, 4 of 17 after): its f32
        // sums run in an order the sort's atomic ranks set, and the list check does not
        // need those steps
        for step in 0..200 {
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
        eprintln!("{label}: {at_star} pairs at x* and {at_new} at x^(n+1) in the lists; {steps_far} of 200 steps moved a particle past the margin; {relists} rebuilds");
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
    // the CPU path sorted 13 times in 400 steps of this scene (tests/stepping.rs); the GPU's
    // bound on the displacement since the sort (the sum of each step's largest) is cruder
    assert!(sorts < 100, "{sorts} sorts in 400 steps");
    assert!(checked > 0);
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
    let (cl, cc) = (live(&cpu.scene), cpu.scene.state.converted_count);
    let sorts = gpu.sorts().unwrap();
    let g = gpu.scene().unwrap();
    eprintln!(
        "after 600 steps: gpu {} particles, {} converted, {sorts} sorts; cpu {cl}, {cc}",
        live(g),
        g.state.converted_count
    );
    assert!(cc > 0, "the test needs inflow particles that turn fluid");
    assert!(sorts < 600, "the test needs steps that do not sort");
    assert_eq!((live(g), g.state.converted_count), (cl, cc));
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

/// The GPU path takes no GL adapter unless WGPU_BACKEND asks for one: on Mesa's llvmpipe
/// through GL, 6 of the 20 two-hundred-step comparisons of tests/gpu_runs.rs failed
/// (positions off by up to 0.23 m). Where no primary adapter exists, the error says how
/// to take GL anyway.
#[test]
fn the_gpu_path_takes_no_gl_adapter_unless_asked() {
    if std::env::var_os("WGPU_BACKEND").is_some() {
        eprintln!("skipped: WGPU_BACKEND chooses the backend");
        return;
    }
    match eisph::gpu::GpuContext::new() {
        Ok(c) => assert_ne!(c.info.backend, wgpu::Backend::Gl, "{}", c.describe()),
        Err(e) => assert!(e.to_string().contains("WGPU_BACKEND=gl"), "{e}"),
    }
}
