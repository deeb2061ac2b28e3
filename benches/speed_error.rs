//! Speed against error on an analytic solution: `cargo bench --bench speed_error`.
//!
//! The scene is cases/sea_drainage.json (a porous box draining through a sea boundary,
//! issue 6's acceptance scene), whose water table at the far wall has the linearised 2D
//! Darcy solution (`diagnostics::sea_drainage_table`). It runs on the CPU path, one
//! thread, to 40 s at several spacings, sweep counts and steps, and prints for each the
//! worst error of the table at 10, 20 and 40 s against the solution, the wall time and the
//! particle-steps per second, with the machine named. A second table runs the spacings
//! to 200 s with the sea's lattice factor c at 1.008 (the default) and 0.9906 (the ratio
//! of the SPH pressure to hydrostatic in a drained box): the table where the box comes to
//! rest, above sea level, and the worst error measured from that rest level instead of
//! from sea level. Nothing is asserted: the acceptance bound (3 mm) is tests/sea.rs's.

use eisph::cpu::CpuSim;
use eisph::diagnostics::{sea_drainage_table, water_table};
use eisph::run::Backend;
use eisph::Scene;
use std::time::Instant;

struct Run {
    dx: f64,
    sweeps: u32,
    dt: f64,
}

fn main() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/sea_drainage.json");
    let text = std::fs::read_to_string(&path).expect("cases/sea_drainage.json");
    println!(
        "speed against error: {} (CPU path, one thread)",
        path.display()
    );
    println!("machine: {}", eisph::bench::cpu_model());
    println!("error: worst |table - linearised 2D Darcy| at the far wall at 10, 20 and 40 s");
    println!();
    println!(
        "{:>8} {:>12} {:>7} {:>8} {:>10} {:>8} {:>9} {:>10} {:>14}",
        "dx_m",
        "porous_s_m",
        "sweeps",
        "dt_s",
        "particles",
        "steps",
        "error_mm",
        "wall_s",
        "pstep_per_s"
    );
    // dt scales with dx^2 (the porous limit's scale) from the scene's 2e-2 s at 5 mm
    let base = 0.005;
    let mut runs: Vec<Run> = [0.005, 0.0035, 0.0025, 0.0018]
        .iter()
        .map(|&dx| Run {
            dx,
            sweeps: 5,
            dt: 0.02 * (dx / base) * (dx / base),
        })
        .collect();
    for sweeps in [2, 10] {
        runs.push(Run {
            dx: base,
            sweeps,
            dt: 0.02,
        });
    }
    for dt in [0.01, 0.04] {
        runs.push(Run {
            dx: base,
            sweeps: 5,
            dt,
        });
    }
    eisph::cpu::set_threads(1);
    for r in runs {
        let Drainage {
            case,
            mut sim,
            porous_s,
            eta0,
        } = match drainage(&text, &r, None) {
            Ok(d) => d,
            Err(e) => {
                println!(
                    "{:>8} {:>12} {:>7} {:>8}  refused: {e}",
                    r.dx, "", r.sweeps, r.dt
                );
                continue;
            }
        };
        let n = sim.scene.fluid_count();
        let t0 = Instant::now();
        let mut worst: f64 = 0.0;
        let mut steps = 0;
        let mut failed = None;
        for t in [10.0, 20.0, 40.0] {
            match sim.advance(t, u64::MAX) {
                Ok(k) => steps += k,
                Err(e) => {
                    failed = Some(e);
                    break;
                }
            }
            let got = water_table(&sim.scene, 0.02);
            let want = sea_drainage_table(&case, eta0, t).expect("the drainage scene");
            worst = worst.max((got - want).abs());
        }
        let wall = t0.elapsed().as_secs_f64();
        if let Some(e) = failed {
            // a step too long for the scene is a result too: say where it failed
            println!(
                "{:>8} {:>12.4} {:>7} {:>8.5} {:>10}  failed: {e}",
                r.dx, porous_s, r.sweeps, r.dt, n
            );
            continue;
        }
        println!(
            "{:>8} {:>12.4} {:>7} {:>8.5} {:>10} {:>8} {:>9.2} {:>10.2} {:>14.3e}",
            r.dx,
            porous_s,
            r.sweeps,
            r.dt,
            n,
            steps,
            worst * 1e3,
            wall,
            steps as f64 * n as f64 / wall
        );
    }
    equilibrium(&text);
}

/// One drainage run set up: the case, its simulation, the porous lattice spacing, and the
/// lattice's own starting table above sea level (as tests/sea.rs takes it).
struct Drainage {
    case: eisph::Case,
    sim: CpuSim,
    porous_s: f64,
    eta0: f64,
}

/// The scene with the run's spacing, sweeps and step, and the sea's lattice factor; the
/// case's refusal if it has one.
fn drainage(text: &str, r: &Run, c: Option<f64>) -> eisph::Result<Drainage> {
    let mut v: serde_json::Value = serde_json::from_str(text).expect("json");
    v["numerics"]["dx_m"] = r.dx.into();
    v["numerics"]["pressure_sweeps"] = r.sweeps.into();
    v["numerics"]["dt"] = serde_json::json!({ "fixed_s": r.dt });
    if let Some(c) = c {
        v["sea"]["lattice_factor"] = c.into();
    }
    let case = eisph::Case::parse(&v.to_string(), "sea_drainage.json")?;
    case.validate()?;
    let sea = case.sea.expect("the scene has a sea");
    let scene = Scene::from_case(&case)?;
    let porous_s = scene.particles.vp[0].sqrt() / scene.particles.eps[0].sqrt();
    let sim = CpuSim::new(scene);
    let eta0 = water_table(&sim.scene, 0.02) - sea.level_m;
    Ok(Drainage {
        case,
        sim,
        porous_s,
        eta0,
    })
}

/// The drainage to 200 s, where the box has come to rest, for two lattice factors: the
/// rest level above sea level, the worst error at 10, 20 and 40 s against the solution, and
/// the same error with the table measured from the rest level (the solution's decay
/// against the run's own).
fn equilibrium(text: &str) {
    println!();
    println!("lattice factor c: the table's rest level at 200 s, and the error measured from it");
    println!();
    println!(
        "{:>8} {:>12} {:>7} {:>14} {:>9} {:>16}",
        "dx_m", "porous_s_m", "c", "rest_above_mm", "error_mm", "error_rest_mm"
    );
    for dx in [0.005, 0.0025] {
        for c in [1.008, 0.9906] {
            let r = Run {
                dx,
                sweeps: 5,
                dt: 0.02 * (dx / 0.005) * (dx / 0.005),
            };
            let Drainage {
                case,
                mut sim,
                porous_s,
                eta0,
            } = drainage(text, &r, Some(c)).expect("the drainage scene at these spacings");
            let sea = case.sea.expect("the scene has a sea");
            let mut got = Vec::new();
            for t in [10.0, 20.0, 40.0, 200.0] {
                if let Err(e) = sim.advance(t, u64::MAX) {
                    println!("{dx:>8} {porous_s:>12.4} {c:>7}  failed: {e}");
                    break;
                }
                got.push(water_table(&sim.scene, 0.02));
            }
            if got.len() < 4 {
                continue;
            }
            let rest = got[3];
            let (mut worst, mut worst_rest): (f64, f64) = (0.0, 0.0);
            for (k, t) in [10.0, 20.0, 40.0].into_iter().enumerate() {
                let want = sea_drainage_table(&case, eta0, t).expect("the drainage scene");
                worst = worst.max((got[k] - want).abs());
                worst_rest = worst_rest.max(((got[k] - rest) - (want - sea.level_m)).abs());
            }
            println!(
                "{:>8} {:>12.4} {:>7} {:>14.2} {:>9.2} {:>16.2}",
                dx,
                porous_s,
                c,
                (rest - sea.level_m) * 1e3,
                worst * 1e3,
                worst_rest * 1e3
            );
        }
    }
}
