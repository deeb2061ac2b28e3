//! What a backend is: the trait the CPU and GPU paths implement and the run loop drives, a
//! layer below both (neither backend imports the run loop).

use crate::error::Result;
use crate::scene::Scene;
use serde::{Deserialize, Serialize};

/// Whether `time` is short of the target `until` by more than `rel` of it (of 1 s at
/// least); an infinite target is never reached (`until - rel until` would be NaN there,
/// and no step would run).
pub fn before(time: f64, until: f64, rel: f64) -> bool {
    if until.is_infinite() {
        return until > time;
    }
    time < until - rel * until.abs().max(1.0)
}

/// The state of the CPU path's last sort: positions, hb and kinds at the build of the
/// neighbour candidates (`cpu::neighbours::Candidates::build_state`). A checkpoint keeps it,
/// so that a resume takes the same steps.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SortState {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub hb: Vec<f64>,
    pub kind: Vec<u32>,
}

/// A backend advances a scene by steps and hands back its state at output times.
pub trait Backend {
    /// A short name, with the adapter for the GPU: "cpu", "gpu (llvmpipe ...)".
    fn name(&self) -> String;
    /// Advances one step; returns dt. `max_dt` caps it (to land on output times).
    fn step(&mut self, max_dt: f64) -> Result<f64>;
    /// Advances whole steps up to (not past) time `until`, at most `max_steps`; returns
    /// the steps taken. A GPU backend does this in one submission.
    fn advance(&mut self, until: f64, max_steps: u64) -> Result<u64> {
        let mut n = 0;
        while n < max_steps && before(self.time(), until, 1e-12) {
            self.step(until - self.time())?;
            n += 1;
        }
        Ok(n)
    }
    fn time(&self) -> f64;
    /// Wall time per stage, when EISPH_PROFILE is set and the backend keeps one.
    fn profile(&self) -> Option<String> {
        None
    }
    /// The scene's state, brought up to date (a GPU backend reads back here).
    fn scene(&mut self) -> Result<&Scene>;
    /// The state of the last sort a checkpoint keeps for a resume that takes the same
    /// steps (the CPU path's; None where the next step sorts anyway).
    fn sort_state(&self) -> Option<SortState> {
        None
    }
}

/// How far into a step to go (the stage-by-stage comparison of the two paths).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Stage {
    Sort,
    Predictor,
    Divergence,
    Pressure,
    Correct,
    Full,
}

/// A pass of a step. Both paths run the passes of `schedule`, in its order: the CPU path
/// as one function each (`CpuSim::run_pass`), the GPU path as its dispatches
/// (`GpuSim::record_physics`; its sort, always first, is a pass of its own).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pass {
    /// Which deletion zones that hold their volume may remove particles this step.
    OpenDeletions,
    /// The neighbour grid and lists, where the particles moved past their margin.
    Sort,
    /// The head-dependent inflow zones' speeds, from the heads inside the model, and the
    /// flux-matched zones' levels.
    Heads,
    Predictor,
    /// The point sinks' source term.
    SinkSource,
    Divergence,
    /// The Jacobi sweeps.
    Pressure,
    /// The sea band's exchange rates, from the final pressure.
    SeaFlux,
    Correct,
    /// The salinity transport (every `dispersion_every_steps` steps).
    Dispersion,
    /// The point sinks' removal.
    SinkRemove,
    /// The sea band's exchange.
    SeaExchange,
    /// Inflow refills and deletions.
    Boundary,
}

impl Pass {
    /// The stage the pass belongs to.
    pub fn stage(self) -> Stage {
        match self {
            Pass::OpenDeletions | Pass::Sort => Stage::Sort,
            Pass::Heads | Pass::Predictor => Stage::Predictor,
            Pass::SinkSource | Pass::Divergence => Stage::Divergence,
            Pass::Pressure | Pass::SeaFlux => Stage::Pressure,
            Pass::Correct => Stage::Correct,
            _ => Stage::Full,
        }
    }
}

/// The passes a step of this scene runs, in order, leaving out those it does not use (no
/// sinks, no sea, no salt, no head-dependent zone, no deletion zone that holds its volume).
pub fn schedule(scene: &Scene) -> Vec<Pass> {
    let sinks = !scene.state.sinks.is_empty();
    let sea = scene.sea_boundary.is_some();
    let mut out = Vec::new();
    if scene.state.deletion_hold.iter().any(|h| h.is_some()) {
        out.push(Pass::OpenDeletions);
    }
    out.push(Pass::Sort);
    if scene
        .zones
        .iter()
        .any(|z| z.head.is_some() || z.flux_matched())
    {
        out.push(Pass::Heads);
    }
    out.push(Pass::Predictor);
    if sinks {
        out.push(Pass::SinkSource);
    }
    out.push(Pass::Divergence);
    out.push(Pass::Pressure);
    if sea {
        out.push(Pass::SeaFlux);
    }
    out.push(Pass::Correct);
    if scene.params.has_salt {
        out.push(Pass::Dispersion);
    }
    if sinks {
        out.push(Pass::SinkRemove);
    }
    if sea {
        out.push(Pass::SeaExchange);
    }
    out.push(Pass::Boundary);
    out
}
