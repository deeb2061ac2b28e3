//! A fixed-flux inflow: a zone whose hydrostatic level the run adjusts until the aquifer
//! downstream carries the zone's Darcy velocity (`pressure: flux_matched`), on the CPU
//! path. A fresh confined aquifer between the zone and a fresh sea finds Darcy's head and
//! carries the flux; bad input is refused with its field named. Run with
//! `cargo test --release`.

mod common;

use eisph::case::Case;
use eisph::cpu::CpuSim;
use eisph::run::Backend;
use eisph::Scene;
use serde_json::{json, Value};

/// A fresh confined aquifer 2 m x 1 m (eps 0.35, K 0.01 m/s, 5 cm porous spacing) between
/// a zone 0.15 m deep upstream of x = 0, carrying a Darcy velocity of `q` with its level
/// matched from 1.0 m, and a fresh sea at 1.0 m on the right.
fn aquifer(q: f64) -> Value {
    json!({
        "name": "fresh aquifer under a fixed flux",
        "domain": {"min": [-0.15, 0.0], "max": [2.0, 1.0]},
        "gravity": [0.0, -9.81],
        "fluids": {
            "fresh": {"density": 1000.0, "viscosity": 0.001},
            "salt": {"density": 1024.5, "viscosity": 0.001}
        },
        "media": [{
            "name": "aquifer",
            "polygon": [[-0.15, 0.0], [2.0, 0.0], [2.0, 1.0], [-0.15, 1.0]],
            "porosity": 0.35,
            "conductivity_m_s": 0.01
        }],
        "water": [{"box": {"min": [0.0, 0.0], "max": [2.0, 1.0]}, "salinity": 0.0}],
        "inflows": [{
            "segment": [[0.0, 0.0], [0.0, 1.0]],
            "thickness_m": 0.15,
            "velocity_m_s": [q, 0.0],
            "pressure": {"flux_matched": {"start_level_m": 1.0, "response_s": 60.0}}
        }],
        "walls": {"left": "free_slip", "right": "free_slip", "bottom": "free_slip", "top": "free_slip"},
        "sea": {"side": "right", "level_m": 1.0, "salinity": 0.0, "face": "ghosts"},
        "numerics": {
            "dx_m": 0.02958,
            "dt": {"adaptive": {}},
            "pressure_sweeps": 5,
            "drag": "semi_implicit",
            "free_surface": "threshold_free",
            "density_relaxation": 0.01
        },
        "run": {"end_time_s": 600.0, "output_every_s": 60.0}
    })
}

fn case(v: &Value) -> Case {
    let case = Case::parse(&v.to_string(), "inflow_flux.rs").expect("parse");
    case.validate().expect("valid");
    case
}

/// The zone starts at the sea's level, where nothing flows, and its level rises until
/// the aquifer carries q = 1e-4 m/s. After 900 s (fifteen response times):
/// - the mean Darcy velocity over the aquifer's middle is within 5 % of q (measured
///   +1.0 %; it passes the face in whole columns);
/// - the heads at mid-depth, x = 0.5-1.5 m, averaged every 5 s over 600-900 s, lie on
///   Darcy's profile 1 + q (2 - x) / K within 1.5 mm (measured 0.55-0.95 mm). The mean,
///   since the heads swing by up to 3 mm as the water leaves the face in whole columns
///   (the mean was 0.7-1.2 mm before the correction read the face's gap as the sea, and
///   a single reading at 900 s, 0.3-0.5 mm, fell where the swing left it);
/// - the level is Darcy's head at the face, 1.02 m, within 5 mm (measured 1.0166 m: the
///   level is the zone's pressure, and the fluid's first columns, pressed by the zone's
///   particles, read 1-2 mm above it);
/// - the aquifer keeps its packing (mean kernel sum within 0.5 % of 1; measured 0.9998)
///   and its volume within one column of particles: what enters leaves.
#[test]
fn a_flux_matched_zone_finds_the_head_that_carries_its_flux() {
    let scene = Scene::from_case(&case(&aquifer(1e-4))).unwrap();
    let mut sim = CpuSim::new(scene);
    let xs = [0.5, 1.0, 1.5];
    let (mut heads, mut n) = ([0.0; 3], 0);
    let mut at: f64 = 600.0;
    while sim.time() < 900.0 - 1e-9 {
        sim.step(at.min(900.0) - sim.time()).unwrap();
        if sim.time() >= at - 1e-9 {
            for (k, x) in xs.iter().enumerate() {
                let p = eisph::diagnostics::pressure_at(&sim.scene, [*x, 0.5]);
                heads[k] += p / (1000.0 * 9.81) + 0.5;
            }
            n += 1;
            at += 5.0;
        }
    }
    let s = &sim.scene;
    let level = s.state.zone_levels[0];
    let middle = |x: f64, y: f64| x > 0.5 && x < 1.5 && y > 0.1 && y < 0.9;
    let q = mean(s, middle, |i| s.particles.ux[i]);
    eprintln!("level {level:.5} m, mean Darcy velocity {q:.4e} m/s");
    assert!((q / 1e-4 - 1.0).abs() < 0.05, "mean Darcy velocity {q:.4e}");
    for (k, x) in xs.iter().enumerate() {
        let h = heads[k] / n as f64;
        let darcy = 1.0 + 1e-4 * (2.0 - x) / 0.01;
        eprintln!("x {x}: mean head {h:.5} m, Darcy {darcy:.5}");
        assert!(
            (h - darcy).abs() < 1.5e-3,
            "x {x}: mean head {h:.5} m, Darcy {darcy:.5}"
        );
    }
    assert!(
        (level - 1.02).abs() < 5e-3,
        "level {level:.5} m, Darcy 1.02"
    );
    let packing = mean(
        s,
        |x, y| x > 0.3 && x < 1.7 && y > 0.2 && y < 0.8,
        |i| kernel_sum(s, i),
    );
    assert!((packing - 1.0).abs() < 5e-3, "mean kernel sum {packing}");
    let (pore, column) = (2.0 * 1.0 * 0.35, 20.0 * 0.05 * 0.05 * 0.35);
    let v = s.fluid_volume();
    assert!(
        (v - pore).abs() <= column + 1e-9,
        "fluid volume {v} m^2 against the pore volume {pore}"
    );
    assert!(
        s.state.sea.deleted_count > 0,
        "nothing left through the face"
    );
}

/// The mean of f over the fluid particles at (x, y) where `inside`.
fn mean(s: &Scene, inside: impl Fn(f64, f64) -> bool, f: impl Fn(usize) -> f64) -> f64 {
    let pt = &s.particles;
    let ids: Vec<usize> = (0..pt.len())
        .filter(|&i| pt.kind[i] == eisph::scene::FLUID && inside(pt.x[i], pt.y[i]))
        .collect();
    ids.iter().map(|&i| f(i)).sum::<f64>() / ids.len() as f64
}

/// Particle i's kernel sum over the real particles, sum_j m_j / (eps_j rho_j) W_ij (1 on
/// the seeding lattice, away from the walls).
fn kernel_sum(s: &Scene, i: usize) -> f64 {
    let pt = &s.particles;
    (0..pt.len())
        .filter(|&j| pt.kind[j] != eisph::scene::DEAD)
        .map(|j| {
            let r = (pt.x[i] - pt.x[j]).hypot(pt.y[i] - pt.y[j]);
            s.params.kernel.w(r, pt.h[i]) * pt.m[j] / (pt.eps[j] * pt.rho[j])
        })
        .sum()
}

/// A flux-matched zone with a head-dependent speed, with a response time that is not
/// positive, or in open water, is refused naming its field; the GPU path refuses it.
#[test]
fn a_flux_matched_zone_it_cannot_run_is_refused() {
    let refused = |v: &Value| -> String {
        match Case::parse(&v.to_string(), "t").and_then(|c| {
            c.validate()?;
            Scene::from_case(&c)
        }) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("taken: {v}"),
        }
    };
    let mut hd = aquifer(1e-4);
    hd["inflows"][0]["head_dependent"] = json!({
        "conductance_m2_s": 1e-3, "length_m": 1.0, "thickness_m": 1.0,
        "boundary_head_m": 1.02, "probes": [[0.5, 0.5]]
    });
    let e = refused(&hd);
    assert!(e.contains("inflows[0].head_dependent"), "{e}");
    let mut slow = aquifer(1e-4);
    slow["inflows"][0]["pressure"]["flux_matched"]["response_s"] = json!(0.0);
    let e = refused(&slow);
    assert!(e.contains("response_s") && e.contains("positive"), "{e}");
    let mut open = aquifer(1e-4);
    open["media"] = json!([]);
    open["inflows"][0]["thickness_m"] = json!(0.118);
    open.as_object_mut().unwrap().remove("sea");
    let e = refused(&open);
    assert!(
        e.contains("inflows[0].pressure.flux_matched") && e.contains("porous"),
        "{e}"
    );
}

/// Henry's aquifer starts full of sea water beside a fresh zone. A uniform inflow means
/// the same head drop at every height, so the zone's pressure follows the column of water
/// just downstream of its face: after the first step every zone particle's pressure is the
/// sea water's hydrostatic pressure within 1 Pa (the level moves 1e-5 m in a step, 0.1 Pa).
/// A zone held hydrostatic in its own fresh water would lie up to 245 Pa under it at the
/// floor, and drive an exchange through the face at 75 times the inflow.
#[test]
fn a_flux_matched_zone_follows_the_column_beside_it() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/cases/henry.json");
    let text = std::fs::read_to_string(path).unwrap();
    let mut sim =
        CpuSim::new(Scene::from_case(&case(&serde_json::from_str(&text).unwrap())).unwrap());
    sim.step(1.0).unwrap();
    let s = &sim.scene;
    let pt = &s.particles;
    let rho_g = 1024.5 * 9.81;
    let zone: Vec<usize> = (0..pt.len())
        .filter(|&i| pt.kind[i] == eisph::scene::INFLOW)
        .collect();
    assert!(!zone.is_empty());
    for &i in &zone {
        let sea = rho_g * (1.0 - pt.y[i]);
        assert!(
            (pt.p[i] - sea).abs() < 1.0,
            "zone particle at y {:.3}: {:.2} Pa, the sea water's column {sea:.2}",
            pt.y[i],
            pt.p[i]
        );
    }
}
