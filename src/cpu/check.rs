//! The check after each step that stops a blown-up run.

use super::CpuSim;
use crate::error::{Error, Result};
use crate::scene::{FLUID, INFLOW};

impl CpuSim {
    /// Aborts on a blown-up state: non-finite values or speeds far beyond any the scene can
    /// make (`limits::blowup_speed`, BLOWUP_SPEED_FACTOR sqrt(g H), the free-fall speed
    /// scale of the whole water depth).
    pub fn check(&self) -> Result<()> {
        let s = &self.scene;
        let pt = &s.particles;
        let limit = crate::limits::blowup_speed(&s.params);
        for i in 0..pt.len() {
            // an inflow particle's prescribed pressure enters its neighbours' sums
            if pt.kind[i] == INFLOW && !pt.p[i].is_finite() {
                return Err(Error::Unstable {
                    time: s.state.time,
                    step: s.state.step,
                    reason: format!("inflow particle {} has a non-finite pressure", pt.id[i]),
                });
            }
            if pt.kind[i] != FLUID {
                continue;
            }
            let speed = pt.ux[i].hypot(pt.uy[i]) / pt.eps[i];
            if !speed.is_finite()
                || !pt.p[i].is_finite()
                || !pt.x[i].is_finite()
                || !pt.y[i].is_finite()
            {
                return Err(Error::Unstable {
                    time: s.state.time,
                    step: s.state.step,
                    reason: format!("particle {} has a non-finite state", pt.id[i]),
                });
            }
            if speed > limit {
                return Err(Error::Unstable {
                    time: s.state.time,
                    step: s.state.step,
                    reason: format!(
                        "particle {} moves at {speed:.3e} m/s, above {} sqrt(g H) = {limit:.3} m/s; reduce dt",
                        pt.id[i],
                        crate::limits::BLOWUP_SPEED_FACTOR
                    ),
                });
            }
            if let Some(wall) = crate::probe::through_wall(s, i) {
                return Err(Error::Unstable {
                    time: s.state.time,
                    step: s.state.step,
                    reason: format!(
                        "particle {} left the domain through the {wall} wall, at ({:.4}, {:.4}) m",
                        pt.id[i], pt.x[i], pt.y[i]
                    ),
                });
            }
        }
        Ok(())
    }
}
