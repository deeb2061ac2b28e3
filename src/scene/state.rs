//! What of a scene changes as it runs, apart from its particles: the clock, the next
//! particle id and every budget. The checkpoint writes it as it is, so that a new budget
//! is added in one place.

use super::{SeaBudget, SinkState};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunState {
    pub time: f64,
    pub step: u64,
    pub next_id: u32,
    /// Budgets in f64: volume added by inflow and removed by deletion (m^2).
    pub inflow_volume: f64,
    pub deleted_volume: f64,
    pub deleted_count: u64,
    pub converted_count: u64,
    /// Fluid volume at the start (m^2).
    pub initial_volume: f64,
    /// Per deletion zone that holds its volume (`hold_volume`): the fluid volume in its
    /// x-range at the start and the slack, half the smallest particle volume (m^2).
    pub deletion_hold: Vec<Option<(f64, f64)>>,
    /// Per deletion zone: whether this step may remove particles (set at the step's start).
    pub deletion_open: Vec<bool>,
    /// Time step of the last step (s).
    pub last_dt: f64,
    /// The point sinks' budgets, in the order of the case's `sinks`.
    pub sinks: Vec<SinkState>,
    /// The sea boundary's budgets (all zero without one).
    pub sea: SeaBudget,
    /// Steps, and their summed dt, since the salinity transport last ran.
    pub disp_steps: u32,
    pub disp_dt: f64,
    /// Fluid particles whose repulsion the gain cap (numerics.repulsion_gain_max) held in
    /// the last step (a checkpoint written before this count existed reads 0).
    #[serde(default)]
    pub gain_capped: u64,
    /// Each inflow zone's hydrostatic level now (m; 0 for a fixed pressure): a
    /// flux-matched zone's moves as the run goes (`cpu::zones::levels`). A checkpoint
    /// written before the levels existed reads none, and takes the case's.
    #[serde(default)]
    pub zone_levels: Vec<f64>,
    /// A sea face of ghosts: each face row's sea water due to enter (m^2; from minus a
    /// particle's volume up, `cpu::sea_face`). A checkpoint written before it reads none.
    #[serde(default)]
    pub face_due: Vec<f64>,
}

impl RunState {
    /// The scalars of the state, named, for the checkpoint's check that every one is
    /// finite.
    pub fn scalars(&self) -> Vec<(&'static str, f64)> {
        let sea = &self.sea;
        let mut scalars = vec![
            ("the time", self.time),
            ("the inflow volume", self.inflow_volume),
            ("the deleted volume", self.deleted_volume),
            ("the initial volume", self.initial_volume),
            ("the last dt", self.last_dt),
            ("the dispersion's summed dt", self.disp_dt),
        ];
        for v in [
            sea.int_out,
            sea.int_in,
            sea.deleted,
            sea.inserted,
            sea.salt_out,
            sea.salt_in,
            sea.held,
            sea.held_salt,
            sea.ppe_in,
            sea.ppe_out,
        ] {
            scalars.push(("a sea budget", v));
        }
        for s in &self.sinks {
            for v in [
                s.rate,
                s.zeta,
                s.int_q,
                s.extracted,
                s.salt,
                s.cycle,
                s.salinity,
            ] {
                scalars.push(("a sink budget", v));
            }
        }
        for &d in &self.face_due {
            scalars.push(("a sea face row's due water", d));
        }
        for &l in &self.zone_levels {
            scalars.push(("an inflow zone's level", l));
        }
        for h in self.deletion_hold.iter().flatten() {
            scalars.push(("a deletion zone's volume", h.0));
            scalars.push(("a deletion zone's slack", h.1));
        }
        scalars
    }
}
