//! The settling pre-step (`numerics.settle`): before t = 0 the water steps under its own
//! forces with its velocity damped, so that it leaves the seeding lattice for a packing
//! it keeps. A square lattice is a saddle of the scheme's forces, not a minimum: open
//! water left on it stays still for a few seconds and then rearranges at centimetres per
//! second. The damping takes the energy of that rearrangement out before the run starts.
//!
//! The water is first nudged off the lattice by a hundredth of its spacing, in a direction
//! set by each particle's id: on the cubic spline the lattice is so nearly balanced that,
//! unnudged, the damped water first slows to 3e-7 m/s, as if settled, and only leaves the
//! lattice 3-8 s later, when round-off has grown into the saddle's unstable mode. The
//! settling ends once the largest speed is under `speed_m_s`, after at least ten damping
//! times, or after `time_s` (then the account says that the water did not settle).
//!
//! Only the step's core runs (sort, predictor, divergence, pressure, correction): salt
//! does not move, inflow zones hold still (their velocity is zero while the water
//! settles), and no particle enters or leaves. Afterwards the run's state (the clock, the
//! step count, every budget) is the one the scene was seeded with, and the water is at
//! rest; only the particles' places, and the media and pressures that go with them, are
//! new. It runs on the CPU path whichever path runs the scene.

use super::CpuSim;
use crate::backend::{Backend, Pass};
use crate::case::Settle;
use crate::error::{Error, Result};
use crate::scene::{Scene, FLUID};
use std::collections::HashMap;

/// The nudge off the lattice, as a fraction of the local spacing.
const NUDGE: f64 = 0.01;

/// What the settling did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settled {
    pub steps: u64,
    /// The scene time it took (s).
    pub time_s: f64,
    /// The largest intrinsic speed |u| / eps of the last step, before its damping (m/s).
    pub speed: f64,
    /// The farthest any fluid particle moved from its seeded place (m).
    pub moved: f64,
    /// The closest pair of particles afterwards, as a fraction of their local spacing.
    pub closest: f64,
    pub wall_s: f64,
}

impl Settled {
    /// One line for the run's log.
    pub fn describe(&self, s: &Settle) -> String {
        let how = if self.speed < s.speed_m_s {
            format!("settled in {:.2} s before the run", self.time_s)
        } else {
            format!(
                "note: the water did not settle under {:.1e} m/s in {} s (numerics.settle.time_s)",
                s.speed_m_s, s.time_s
            )
        };
        format!(
            "{how} (numerics.settle, damping {} s): {} steps in {:.1} s; largest speed at the \
             end {:.2e} m/s, particles moved up to {:.2} mm, closest pair {:.2} of the spacing",
            s.damping_s,
            self.steps,
            self.wall_s,
            self.speed,
            self.moved * 1e3,
            self.closest
        )
    }
}

/// The passes of a settling step: the step's core, without transport or exchanges.
fn core(schedule: &[Pass]) -> Vec<Pass> {
    let keep = [
        Pass::Sort,
        Pass::Predictor,
        Pass::Divergence,
        Pass::Pressure,
        Pass::Correct,
    ];
    schedule
        .iter()
        .copied()
        .filter(|p| keep.contains(p))
        .collect()
}

/// Settles a freshly seeded scene (see the module's comment).
pub fn settle(mut scene: Scene, s: &Settle) -> Result<(Scene, Settled)> {
    let wall = std::time::Instant::now();
    let state = scene.state.clone();
    let zone_v: Vec<[f64; 2]> = scene.zones.iter().map(|z| z.v).collect();
    let seeded: HashMap<u32, [f64; 2]> = (0..scene.particles.len())
        .map(|i| {
            let pt = &scene.particles;
            (pt.id[i], [pt.x[i], pt.y[i]])
        })
        .collect();
    nudge(&mut scene);
    let mut sim = CpuSim::new(scene);
    sim.schedule = core(&sim.schedule);
    for z in sim.scene.zones.iter_mut() {
        z.v = [0.0, 0.0];
    }
    let mut speed = f64::INFINITY;
    let settled = |t: f64, u: f64| t >= 10.0 * s.damping_s && u < s.speed_m_s;
    while sim.scene.state.time < s.time_s && !settled(sim.scene.state.time, speed) {
        let dt = sim
            .step(s.time_s - sim.scene.state.time)
            .map_err(|e| match e {
                Error::Unstable { time, step, reason } => Error::Unstable {
                    time,
                    step,
                    reason: format!(
                        "while the water settled before the run (numerics.settle): {reason}"
                    ),
                },
                e => e,
            })?;
        speed = crate::cpu::timestep::max_speed(&sim.scene);
        let f = (-dt / s.damping_s).exp();
        let pt = &mut sim.scene.particles;
        for i in 0..pt.len() {
            if pt.kind[i] == FLUID {
                pt.ux[i] *= f;
                pt.uy[i] *= f;
            }
        }
    }
    let (steps, time_s) = (sim.scene.state.step, sim.scene.state.time);
    let mut scene = sim.scene;
    scene.state = state;
    for (z, v) in scene.zones.iter_mut().zip(zone_v) {
        z.v = v;
    }
    let pt = &mut scene.particles;
    let mut moved: f64 = 0.0;
    for i in 0..pt.len() {
        if pt.kind[i] != FLUID {
            continue;
        }
        pt.ux[i] = 0.0;
        pt.uy[i] = 0.0;
        if let Some(x0) = seeded.get(&pt.id[i]) {
            moved = moved.max((pt.x[i] - x0[0]).hypot(pt.y[i] - x0[1]));
        }
    }
    let closest = crate::diagnostics::closest_pair(&scene);
    let wall_s = wall.elapsed().as_secs_f64();
    Ok((
        scene,
        Settled {
            steps,
            time_s,
            speed,
            moved,
            closest,
            wall_s,
        },
    ))
}

/// Moves each fluid particle by NUDGE of its local spacing, in a direction set by its id
/// (a hash, so that neighbours move differently), and gives it the medium there.
fn nudge(scene: &mut Scene) {
    let hf = scene.params.h_factor;
    let pt = &mut scene.particles;
    for i in 0..pt.len() {
        if pt.kind[i] != FLUID {
            continue;
        }
        let hash = pt.id[i].wrapping_mul(0x9E37_79B9) ^ 0x5bd1_e995;
        let angle = f64::from(hash) / f64::from(u32::MAX) * std::f64::consts::TAU;
        let r = NUDGE * pt.h[i] / hf;
        pt.x[i] += r * angle.cos();
        pt.y[i] += r * angle.sin();
        pt.take_medium(i, &scene.materials);
    }
}
