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
