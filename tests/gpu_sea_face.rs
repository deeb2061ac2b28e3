//! Henry's problem on both paths: the confined aquifer's sea face of ghosts (the hydrostatic
//! reference, the face's ghosts, its exchange) and the flux-matched inflow zone, the GPU
//! path held to the CPU path per particle. They run on whatever adapter wgpu finds
//! (lavapipe in CI, with EISPH_REQUIRE_GPU=1 so that a missing adapter fails) and say
//! "skipped" without one.

mod common;

use eisph::cpu::CpuSim;
use eisph::gpu::{context::for_test, GpuSim};
use eisph::run::Backend;
use eisph::scene::{DEAD, FLUID};
use eisph::Scene;
use serde_json::json;
use std::collections::HashMap;

/// Henry's case as shipped (5 cm, 20 sweeps), at a fixed step of 0.05 s (the adaptive
/// step's f32 and f64 reductions would part the two paths' step sequences).
fn henry() -> eisph::Case {
    common::case_with("henry.json", &[("/numerics/dt", json!({"fixed_s": 0.05}))])
}

/// The largest differences between the paths, per particle by id: positions (of dx),
/// velocities (m/s) and p' = p - p_ref (Pa, against the sea's hydrostatic reference), with
/// the CPU path's largest speed and |p'|.
struct Apart {
    x: f64,
    u: f64,
    p: f64,
    u_max: f64,
    p_max: f64,
    matched: usize,
}

fn apart(g: &Scene, c: &Scene) -> Apart {
    let r = c
        .params
        .reference
        .expect("a face of ghosts has its reference");
    let gr = c.params.gravity;
    let at: HashMap<u32, usize> = (0..c.particles.len())
        .filter(|&i| c.particles.kind[i] != DEAD)
        .map(|i| (c.particles.id[i], i))
        .collect();
    let mut a = Apart {
        x: 0.0,
        u: 0.0,
        p: 0.0,
        u_max: 0.0,
        p_max: 0.0,
        matched: 0,
    };
    let (gp, cp) = (&g.particles, &c.particles);
    for i in 0..gp.len() {
        let Some(&j) = at.get(&gp.id[i]) else {
            continue;
        };
        a.matched += 1;
        a.x =
            a.x.max((gp.x[i] - cp.x[j]).abs().max((gp.y[i] - cp.y[j]).abs()));
        a.u =
            a.u.max((gp.ux[i] - cp.ux[j]).abs().max((gp.uy[i] - cp.uy[j]).abs()));
        a.u_max = a.u_max.max(cp.ux[j].hypot(cp.uy[j]));
        if cp.kind[j] == FLUID {
            let pg = gp.p[i] - r.p(gr, gp.x[i], gp.y[i]);
            let pc = cp.p[j] - r.p(gr, cp.x[j], cp.y[j]);
            a.p = a.p.max((pg - pc).abs());
            a.p_max = a.p_max.max(pc.abs());
        }
    }
    a.x /= c.params.dx;
    a
}

/// 200 steps of Henry's problem from its start (sea water against a fresh flux-matched
/// zone): per particle, positions within 1e-4 of a spacing (measured 3.4e-5: f32 round-off of 2 m coordinates is 4e-6 of one), velocities within 1e-3 of the
/// inflow's 6.6e-5 m/s (measured 6.7e-4 of it), p' within 2e-3 of the largest |p'|
/// (measured 1.5e-2 of 17.7 Pa, 8.5e-4: the f32 pressure of 1e4 Pa carries 1e-3 Pa, and
/// 20 sweeps compound it), the zone's level within 1e-6 m
/// (measured 4-8e-9 m: the level is a sum of two f32) and the face's row accounts within 1e-2 of the
/// largest (measured 1.5e-3: they book the flux read from the face's p', which stands
/// within a fraction of a pascal of the sea's, where the f32 pressure's 1e-3 Pa is a
/// larger part).
#[test]
fn henrys_problem_agrees_on_both_paths() {
    let Some(ctx) = for_test("henry on both paths") else {
        return;
    };
    let case = henry();
    let scene = Scene::from_case(&case).unwrap();
    let mut gpu = GpuSim::new(ctx, scene.clone(), 20.0).unwrap();
    let mut cpu = CpuSim::new(scene);
    gpu.advance(10.0, u64::MAX).expect("the GPU path runs");
    cpu.advance(10.0, u64::MAX).expect("the CPU path runs");
    let g = gpu.scene().unwrap().clone();
    let c = &cpu.scene;
    assert_eq!(g.state.step, c.state.step, "steps");
    let a = apart(&g, c);
    eprintln!(
        "  after {} steps: x {:.2e} dx, u {:.2e} m/s, p' {:.2e} Pa (largest {:.2e}), level {} / {}",
        c.state.step, a.x, a.u, a.p, a.p_max, g.state.zone_levels[0], c.state.zone_levels[0]
    );
    assert_eq!(a.matched, c.particles.len(), "particles matched by id");
    assert!(a.x < 1e-4, "positions {:.3e} of a spacing apart", a.x);
    assert!(a.u < 6.6e-8, "velocities {:.3e} m/s apart", a.u);
    assert!(a.p < 2e-3 * a.p_max, "p' {:.3e} Pa apart", a.p);
    let level = (g.state.zone_levels[0] - c.state.zone_levels[0]).abs();
    assert!(level < 1e-6, "the zone's level {level:.3e} m apart");
    // the zone's one invocation walks zone_collect's list (its band and its own particles)
    // and the face's its near list, where walking every particle twice made 2 n + 3 bins
    let loops = gpu.sea_loops().unwrap() as usize;
    let n = c.particles.len();
    eprintln!("  the most loops of one invocation: {loops}, for {n} particles");
    assert!(loops < n, "{loops} loops for {n} particles");
    let due_g = &g.state.face_due;
    let due_c = &c.state.face_due;
    assert_eq!(due_g.len(), due_c.len(), "the face's rows");
    let top = due_c.iter().fold(0.0f64, |m, d| m.max(d.abs()));
    for (k, (dg, dc)) in due_g.iter().zip(due_c).enumerate() {
        assert!(
            (dg - dc).abs() <= 1e-2 * top,
            "row {k}'s account: {dg:e} on the GPU, {dc:e} on the CPU"
        );
    }
}

/// Henry's problem at 1 cm porous spacing (21 500 particles; its inflow zone 15 columns of
/// 100 rows, the column binned in 100 rows): the zone's particles take the column's
/// pressure on the GPU path as on the CPU path. Before the zone read its pressure from the
/// bins' suffix sums, each of its 1 500 particles summed the 100 bins in the zone's one
/// invocation, and lavapipe, which ends an invocation's loops after 65 535, left part of
/// the zone at its old pressure: after 14 steps of the adaptive step the head at (0.05,
/// 0.5) m read 0.9794 m on lavapipe against the CPU path's 0.9901 m. Now it reads
/// 0.9901 m. The test asks the zone's particles' pressures to agree within 1e-3 of the
/// largest (f32 round-off of a 1e4 Pa column over 14 steps).
#[test]
fn henrys_inflow_zone_at_1_cm_agrees_on_both_paths() {
    let Some(ctx) = for_test("henry at 1 cm on both paths") else {
        return;
    };
    let dx = 0.01 * 0.35f64.sqrt();
    let case = common::case_with("henry.json", &[("/numerics/dx_m", json!(dx))]);
    let scene = Scene::from_case(&case).unwrap();
    let zone_particles = scene
        .particles
        .kind
        .iter()
        .filter(|&&k| k == eisph::scene::INFLOW)
        .count();
    assert!(
        zone_particles >= 1_400,
        "{zone_particles} particles in the zone"
    );
    let mut gpu = GpuSim::new(ctx, scene.clone(), 1.0).unwrap();
    let mut cpu = CpuSim::new(scene);
    gpu.advance(1.0, 14).expect("the GPU path runs");
    cpu.advance(1.0, 14).expect("the CPU path runs");
    let g = gpu.scene().unwrap().clone();
    let c = &cpu.scene;
    let at: HashMap<u32, usize> = (0..c.particles.len())
        .filter(|&i| c.particles.kind[i] == eisph::scene::INFLOW)
        .map(|i| (c.particles.id[i], i))
        .collect();
    let (mut worst, mut largest, mut matched) = (0.0f64, 0.0f64, 0);
    for i in 0..g.particles.len() {
        if g.particles.kind[i] != eisph::scene::INFLOW {
            continue;
        }
        let Some(&j) = at.get(&g.particles.id[i]) else {
            continue;
        };
        matched += 1;
        worst = worst.max((g.particles.p[i] - c.particles.p[j]).abs());
        largest = largest.max(c.particles.p[j].abs());
    }
    eprintln!("  {matched} zone particles: pressures within {worst:.3e} Pa of the CPU's (largest {largest:.3e} Pa)");
    assert_eq!(matched, at.len(), "the zone's particles matched by id");
    assert!(
        worst < 1e-3 * largest,
        "zone pressures {worst:.3e} Pa apart"
    );
}

/// The face's exchange on both paths: Henry's aquifer with every other particle of the
/// column by the face (x in 1.9-1.96 m) taken away, each row's account a hair under a
/// particle's volume, and every third particle of the face's column put just past the
/// face. In the first step both paths let the same particles leave and put sea water at
/// the same sites (the same ids, within 1e-4 of a spacing), and the sea's budget closes on
/// the GPU path to f32 sums: int_in - int_out = inserted - deleted within 1e-6 of the
/// exchanged volume.
#[test]
fn the_sea_faces_exchange_agrees_on_both_paths() {
    let Some(ctx) = for_test("the sea face's exchange on both paths") else {
        return;
    };
    let case = henry();
    let mut scene = Scene::from_case(&case).unwrap();
    let sea = scene.sea_boundary.expect("Henry has a sea");
    let (_, sy, vp, _) = eisph::sea::insertion_lattice(&scene, &sea);
    let rows = eisph::sea::face_rows(&scene.params, sy);
    scene.state.face_due = vec![0.999 * vp; rows];
    let pt = &scene.particles;
    let gap = |i: usize| pt.x[i] > 1.9 && pt.x[i] < 1.96 && i.is_multiple_of(2);
    let keep: Vec<u32> = (0..pt.len())
        .filter(|&i| !gap(i))
        .map(|i| i as u32)
        .collect();
    let past: Vec<bool> = keep
        .iter()
        .map(|&i| pt.x[i as usize] > 1.96 && i.is_multiple_of(3))
        .collect();
    scene.particles.permute(&keep);
    for (k, _) in past.iter().enumerate().filter(|(_, &p)| p) {
        scene.particles.x[k] = 2.0 + 1e-4;
    }
    let mut gpu = GpuSim::new(ctx, scene.clone(), 20.0).unwrap();
    let mut cpu = CpuSim::new(scene);
    gpu.step(1.0).expect("the GPU path steps");
    cpu.step(1.0).expect("the CPU path steps");
    let g = gpu.scene().unwrap().clone();
    let c = &cpu.scene;
    let (bg, bc) = (&g.state.sea, &c.state.sea);
    eprintln!(
        "  inserted {} / {}, deleted {} / {}",
        bg.inserted_count, bc.inserted_count, bg.deleted_count, bc.deleted_count
    );
    assert!(
        bc.inserted_count >= 10 && bc.deleted_count >= 5,
        "no exchange to compare"
    );
    assert_eq!(bg.inserted_count, bc.inserted_count, "sea water put in");
    assert_eq!(bg.deleted_count, bc.deleted_count, "water let out");
    let a = apart(&g, c);
    let live = c.particles.kind.iter().filter(|&&k| k != DEAD).count();
    assert_eq!(a.matched, live, "particles matched by id");
    assert!(a.x < 1e-4, "positions {:.3e} of a spacing apart", a.x);
    let held = bg.int_in - bg.int_out - (bg.inserted - bg.deleted);
    let scale = bg.int_in + bg.int_out;
    assert!(
        held.abs() <= 1e-6 * scale,
        "the GPU path's sea budget: {held:e} m^2 of {scale:e}"
    );
}

/// The confined aquifer full of sea water at the sea's head (the sea at its top) on the GPU
/// path: 400 steps of 0.05 s hold it at rest to f32 round-off, the largest speed under
/// 1e-6 m/s (measured 4.8e-8 m/s; the CPU path holds 1e-16 m/s; a p' round-off of 1e-3 Pa
/// over a spacing moves water at 2e-8 m/s), and nothing crosses the face.
#[test]
fn a_confined_aquifer_at_the_seas_head_stays_at_rest_on_the_gpu() {
    let Some(ctx) = for_test("a confined aquifer at rest on the GPU") else {
        return;
    };
    // Henry's aquifer without its inflow zone, 0 to 2 m, and without the density
    // relaxation, which draws the lattice's water together where its kernel sum is short of
    // 1 and so lets sea water in: as sea_face.rs holds it at rest on the CPU path
    let case = common::case_with(
        "henry.json",
        &[
            ("/numerics/dt", json!({"fixed_s": 0.05})),
            ("/numerics/density_relaxation", json!(0.0)),
            ("/numerics/pressure_gradient", json!("auto")),
            ("/inflows", json!([])),
            ("/domain/min", json!([0.0, 0.0])),
            (
                "/media/0/polygon",
                json!([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]),
            ),
        ],
    );
    let scene = Scene::from_case(&case).unwrap();
    let mut gpu = GpuSim::new(ctx, scene, 30.0).unwrap();
    gpu.advance(20.0, u64::MAX).expect("the GPU path runs");
    let s = gpu.scene().unwrap();
    let speed = eisph::cpu::timestep::max_speed(s);
    eprintln!("  largest speed after 20 s: {speed:.2e} m/s");
    assert!(speed < 1e-6, "largest speed {speed:.3e} m/s");
    let b = &s.state.sea;
    assert_eq!(
        b.inserted_count + b.deleted_count,
        0,
        "the face exchanged water"
    );
}
