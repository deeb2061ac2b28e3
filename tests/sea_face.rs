//! A confined aquifer's sea face of Dirichlet ghosts (`sea.face = ghosts`) on the CPU path:
//! Henry's aquifer full of sea water against the sea stays at rest to round-off, with the
//! sea at its top and above it; a fresh box between a hydrostatic inflow zone and the sea
//! carries the Darcy flux with the sea's head at the face; bad input is refused. Run with
//! `cargo test --release`.

mod common;

use eisph::case::Case;
use eisph::cpu::CpuSim;
use eisph::run::Backend;
use eisph::Scene;
use serde_json::{json, Value};

/// Henry's aquifer (2 m x 1 m, eps 0.35, K 0.01 m/s, dx 2.96 cm: 800 particles at 5 cm
/// porous spacing) under a closed top, full of water of salinity `c`, with the sea on the
/// right at `level` and salinity `c`.
fn aquifer(level: f64, c: f64) -> Value {
    json!({
        "name": "confined aquifer against the sea",
        "domain": {"min": [0.0, 0.0], "max": [2.0, 1.0]},
        "gravity": [0.0, -9.81],
        "fluids": {
            "fresh": {"density": 1000.0, "viscosity": 0.001},
            "salt": {"density": 1024.5, "viscosity": 0.001},
            "molecular_diffusion_m2_s": 2.6758e-5
        },
        "media": [{
            "name": "aquifer",
            "polygon": [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]],
            "porosity": 0.35,
            "conductivity_m_s": 0.01
        }],
        "water": [{"box": {"min": [0.0, 0.0], "max": [2.0, 1.0]}, "salinity": c}],
        "walls": {"left": "free_slip", "right": "free_slip", "bottom": "free_slip", "top": "free_slip"},
        "sea": {"side": "right", "level_m": level, "salinity": c, "face": "ghosts"},
        "numerics": {
            "dx_m": 0.02958,
            "dt": {"adaptive": {}},
            "pressure_sweeps": 5,
            "drag": "semi_implicit",
            "free_surface": "threshold_free"
        },
        "run": {"end_time_s": 200.0, "output_every_s": 20.0}
    })
}

fn case(v: &Value) -> Case {
    let case = Case::parse(&v.to_string(), "sea_face.rs").expect("parse");
    case.validate().expect("valid");
    case
}

fn run_to(sim: &mut CpuSim, t: f64) {
    while sim.time() < t - 1e-9 {
        sim.step(t - sim.time()).unwrap();
    }
}

/// The sea's water against the sea: the stages take the pressure against the sea's
/// hydrostatic reference, which the face's ghosts carry, so the aquifer at rest is an
/// exact equilibrium on its lattice. The largest speed stays at round-off (1e-16 m/s
/// measured; the bound 1e-12 m/s is 1e-8 of Henry's pore velocity), no particle crosses
/// the face, and the pressure by the face is the sea's to 1e-6 Pa (1e-10 m of head). With
/// the lattice factor the band and the first ghost faces took (c = 0.991), the same box ran
/// at 2.6e-3 m/s and lost 14 particles through the face's top half by 600 s
/// (docs/notebook/2026-12-24-sea-ghost-face-today.md).
#[test]
fn a_confined_aquifer_at_the_seas_head_stays_exactly_at_rest() {
    for level in [1.0, 1.2] {
        let scene = Scene::from_case(&case(&aquifer(level, 1.0))).unwrap();
        assert!(scene.params.confined && scene.params.reference.is_some());
        let mut sim = CpuSim::new(scene);
        run_to(&mut sim, 200.0);
        let s = &sim.scene;
        let speed = eisph::cpu::timestep::max_speed(s);
        assert!(
            speed < 1e-12,
            "sea at {level} m: largest speed {speed:.3e} m/s"
        );
        assert_eq!(s.state.sea.deleted_count + s.state.sea.inserted_count, 0);
        let face = eisph::diagnostics::sea_face_head(s);
        assert!(
            (face - level).abs() < 1e-9,
            "sea at {level} m: the face's head {face} m"
        );
        let rho_g = 1024.5 * 9.81;
        for y in [0.1, 0.5, 0.9] {
            let p = eisph::diagnostics::pressure_at(s, [1.96, y]);
            let sea = rho_g * (level - y);
            assert!(
                (p - sea).abs() < 1e-6,
                "sea at {level} m, y {y}: {p} Pa, the sea's {sea}"
            );
        }
    }
}

/// Fresh water between an inflow zone held at a hydrostatic level of 1.02 m (its face at
/// x = 0) and a fresh sea at 1.0 m (at x = 2): Darcy's q = K (1.02 - 1.0) / 2 = 1e-4 m/s.
/// The mean Darcy velocity over the aquifer's middle, every 5 s over 300-600 s (the head
/// field settles in about 60 s; the flux swings by up to 9 % as the water leaves the face
/// in whole columns), is within 10 % of q (measured +0.1 %; the zone's and the face's
/// first columns sit half a spacing inside their faces, 2.5 % of the length), and at 600 s
/// the head 4 cm inside the face is the linear Darcy profile's, 1.0004 m, within 1 mm
/// (measured 1.00044 m).
#[test]
fn fresh_water_passes_the_face_as_darcy_says() {
    let mut v = aquifer(1.0, 0.0);
    v["domain"]["min"] = json!([-0.15, 0.0]);
    v["media"][0]["polygon"] = json!([[-0.15, 0.0], [2.0, 0.0], [2.0, 1.0], [-0.15, 1.0]]);
    v["inflows"] = json!([{
        "segment": [[0.0, 0.0], [0.0, 1.0]],
        "thickness_m": 0.15,
        "velocity_m_s": [1e-4, 0.0],
        "pressure": {"hydrostatic": {"level_m": 1.02}}
    }]);
    let scene = Scene::from_case(&case(&v)).unwrap();
    let mut sim = CpuSim::new(scene);
    let (mut sum, mut n) = (0.0, 0);
    for k in 0..=60 {
        run_to(&mut sim, 300.0 + 5.0 * k as f64);
        let pt = &sim.scene.particles;
        for i in 0..pt.len() {
            let inside = pt.x[i] > 0.5 && pt.x[i] < 1.5 && pt.y[i] > 0.1 && pt.y[i] < 0.9;
            if pt.kind[i] == eisph::scene::FLUID && inside {
                sum += pt.ux[i];
                n += 1;
            }
        }
    }
    let s = &sim.scene;
    let q = sum / n as f64;
    assert!(
        (q / 1e-4 - 1.0).abs() < 0.1,
        "mean Darcy velocity {q:.4e} m/s, Darcy 1e-4"
    );
    let head = eisph::diagnostics::pressure_at(s, [1.96, 0.5]) / (1000.0 * 9.81) + 0.5;
    eprintln!("mean Darcy velocity {q:.4e} m/s, head by the face {head:.5} m");
    assert!(
        (head - 1.0004).abs() < 1e-3,
        "head by the face {head:.5} m, Darcy 1.0004"
    );
    // the face's mean head, half a spacing inside it: Darcy's 1.00025 m, within 1 mm
    let face = eisph::diagnostics::sea_face_head(s);
    eprintln!("the face's mean head {face:.5} m");
    assert!(
        (face - 1.00025).abs() < 1e-3,
        "the face's mean head {face:.5} m"
    );
    assert!(
        s.state.sea.deleted_count > 0,
        "no water left through the face"
    );
    let b = &s.state.sea;
    let held = b.int_in - b.int_out - (b.inserted - b.deleted);
    assert!(
        held.abs() < 1e-12,
        "the sea's budget does not close: {held:e}"
    );
}

/// Sea water enters by the face's rows where the water by the face stands under the sea's
/// pressure, as through a head boundary, at the emptiest site of the face's band (the
/// kernel support, 3 columns at 5 cm): with the particles of x in (1.9, 1.96) m taken away
/// and the water held 1 Pa under the sea's hydrostatic pressure, each row books the Darcy
/// flux (K / (rho_f g)) (1 Pa) / d, d = 0.075 m the mean distance of the row's two
/// remaining band particles from the face: 1.36e-5 m/s, and over 2 000 s 2000 s x 0.05 m
/// x 1.36e-5 m/s = 1.36e-3 m^2, between one and two particles' 8.75e-4. So each row takes
/// one particle of sea water, at the sea's salinity, where its particle was missing. Held
/// 1 Pa over the sea's pressure, no row takes any: the water flows out.
#[test]
fn a_gap_by_the_face_fills_with_sea_water_where_the_water_stands_under_the_seas_pressure() {
    for (dp, expect) in [(-1.0, 20), (1.0, 0)] {
        let mut scene = Scene::from_case(&case(&aquifer(1.0, 1.0))).unwrap();
        let r = scene
            .params
            .reference
            .expect("a face of ghosts has its reference");
        let g = scene.params.gravity;
        let pt = &mut scene.particles;
        let mut removed = Vec::new();
        for i in 0..pt.len() {
            pt.p[i] = r.p(g, pt.x[i], pt.y[i]) + dp;
            if pt.x[i] > 1.9 && pt.x[i] < 1.96 {
                pt.kind[i] = eisph::scene::DEAD;
                removed.push((pt.x[i], pt.y[i]));
            }
        }
        assert_eq!(removed.len(), 20, "one lattice column");
        eisph::cpu::sea_face::exchange(&mut scene, 2000.0);
        assert_eq!(
            scene.state.sea.inserted_count, expect,
            "{dp} Pa against the sea: sea particles put in"
        );
        let pt = &scene.particles;
        for i in (800..pt.len()).filter(|&i| pt.kind[i] == eisph::scene::FLUID) {
            assert_eq!(pt.c[i], 1.0);
            let near = removed
                .iter()
                .any(|&(x, y)| (x - pt.x[i]).hypot(y - pt.y[i]) < 0.01);
            assert!(
                near,
                "sea water at ({}, {}), where none was missing",
                pt.x[i], pt.y[i]
            );
        }
    }
}

/// A sea face of ghosts under an open top, with the sea under the top, or with eq 29, and
/// a sea face head without a sea, are refused with the field named.
#[test]
fn a_sea_face_of_ghosts_outside_a_confined_aquifer_is_refused() {
    let mut open = aquifer(0.9, 1.0);
    open["walls"]["top"] = json!("open");
    open["domain"]["max"] = json!([2.0, 1.1]);
    open["media"][0]["polygon"] = json!([[0.0, 0.0], [2.0, 0.0], [2.0, 1.1], [0.0, 1.1]]);
    let e = Scene::from_case(&case(&open)).unwrap_err().to_string();
    assert!(e.contains("sea.face") && e.contains("confined"), "{e}");
    let mut low = aquifer(0.95, 1.0);
    low["walls"]["top"] = json!("free_slip");
    let err = match Case::parse(&low.to_string(), "t").and_then(|c| {
        c.validate()?;
        Scene::from_case(&c)
    }) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("a sea under the confined top was taken"),
    };
    assert!(err.contains("sea.level_m"), "{err}");
    let mut sym = aquifer(1.0, 1.0);
    sym["numerics"]["pressure_gradient"] = json!("symmetric");
    let e = Case::parse(&sym.to_string(), "t")
        .unwrap()
        .validate()
        .unwrap_err();
    assert!(e.to_string().contains("sea.face"), "{e}");
    let mut no_sea = aquifer(1.0, 1.0);
    no_sea.as_object_mut().unwrap().remove("sea");
    no_sea["diagnostics"] = json!([{"kind": "sea_face_head"}]);
    let e = Case::parse(&no_sea.to_string(), "t")
        .unwrap()
        .validate()
        .unwrap_err();
    assert!(e.to_string().contains("needs a sea"), "{e}");
}

/// Fresh water over the floor of an aquifer whose sea is salt: the floor's ghosts continue
/// the fresh particles' pressure against the sea's hydrostatic reference, p' falling with
/// depth at (rho_s - rho_f) g, so the floor pushes the bottom rows no harder than the water
/// above them. The aquifer starts fresh at the sea's head, with no inflow. Over its middle
/// (x 0.4-1.2 m, away from the sea's face and the wall), the reference's flow equation
/// (scripts/henry_reference.py, `solve_flow` at C = 0, no inflow) puts the mean vertical
/// Darcy velocity at 0.7e-6 m/s on the bottom row's level and 2.2e-6 m/s on the second's.
/// eisph reads 1.2e-6 and 3.6e-6 m/s at 5 s (its explicit pressure is still settling: the
/// second row reads 2.3-9.7e-6 m/s from 0.2 s to 20 s as the sea water comes in). The bound
/// is 1e-5 m/s, about four times the reference's. When the ghosts' p' was floored at their
/// particles' (a floor meant for the pressure itself, under a closed top), a bottom-row
/// ghost read (rho_s - rho_f) g 2d = 12 Pa too high. The rows then rose at 2.2e-5 and
/// 6.9e-5 m/s.
#[test]
fn the_floor_pushes_fresh_water_no_harder_than_the_water_above() {
    let mut v = aquifer(1.0, 1.0);
    v["water"][0]["salinity"] = json!(0.0);
    let mut sim = CpuSim::new(Scene::from_case(&case(&v)).unwrap());
    run_to(&mut sim, 5.0);
    let pt = &sim.scene.particles;
    let mean_uy = |lo: f64, hi: f64| {
        let v: Vec<f64> = (0..pt.len())
            .filter(|&i| pt.kind[i] == eisph::scene::FLUID)
            .filter(|&i| pt.x[i] > 0.4 && pt.x[i] < 1.2 && pt.y[i] > lo && pt.y[i] < hi)
            .map(|i| pt.uy[i])
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let (bottom, second) = (mean_uy(0.0, 0.05), mean_uy(0.05, 0.1));
    eprintln!(
        "mean vertical Darcy velocity at 5 s: bottom row {bottom:.3e} m/s, second row {second:.3e} m/s"
    );
    for (row, u) in [("bottom", bottom), ("second", second)] {
        assert!(u.abs() < 1e-5, "the {row} row rises at {u:e} m/s");
    }
}

/// Henry's problem at 10 cm porous spacing with 5 sweeps (200 particles, steps of about
/// 0.7 s; dx rounded as `scripts/henry_resolutions.py` writes it) to 0.5 d: it runs without
/// a blow-up, its bottom 0.5 isochlor lies within 10 cm of the 80 x 40 finite-volume
/// reference's (1.195 m; the bound for a fast coarse result; measured 1.252 m on
/// one thread and 1.257 m on two, 5.7-6.2 cm), and the salt closes on the sea's exchange to 1e-12 m^2 (round-off of sums of
/// 3.5e-3 m^2 particles). Before the density relaxation expanded water packed denser by
/// the face than its ghosts can read, this run blew up at 18 900 s, and five variants of it
/// between 14 000 and 22 000 s: the water by the face's floor clumped, 15 particles in a
/// spacing's room at -140 Pa against the sea, and the face let sea water in after them
/// (docs/notebook/2026-12-25-henry-face-clumping.md).
#[test]
fn henrys_problem_at_10_cm_runs_past_the_clumping_by_the_faces_floor() {
    let t = 0.3;
    let case = common::case_with(
        "henry.json",
        &[
            ("/numerics/dx_m", json!(0.059161)),
            ("/numerics/pressure_sweeps", json!(5)),
            ("/inflows/0/thickness_m", json!(t)),
            ("/domain/min", json!([-t, 0.0])),
            (
                "/media/0/polygon",
                json!([[-t, 0.0], [2.0, 0.0], [2.0, 1.0], [-t, 1.0]]),
            ),
        ],
    );
    let scene = Scene::from_case(&case).unwrap();
    let salt0 = scene.salt_volume();
    let mut sim = CpuSim::new(scene);
    run_to(&mut sim, 43_200.0);
    let s = &sim.scene;
    let x = eisph::diagnostics::isochlor(s, 0.0, 0.5, eisph::case::Side::Left);
    eprintln!("bottom 0.5 isochlor at 0.5 d: {x:.4} m (reference 1.195 m)");
    assert!((x - 1.195).abs() < 0.1, "bottom 0.5 isochlor at {x:.4} m");
    let b = &s.state.sea;
    let salt = salt0 + b.salt_in - b.salt_out - s.salt_volume();
    assert!(salt.abs() < 1e-12, "the salt does not close: {salt:e} m^2");
}
