//! Inflows and deletion zones.

use super::checks::{
    bad, domain_tol, finite, positive, unit_interval, MAX_HEAD_M, MAX_HELD_DELETIONS,
};
use super::{Case, Domain};
use crate::error::Result;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum InflowPressure {
    /// p = rho |g| (level_m - y), never below 0.
    Hydrostatic { level_m: f64 },
    /// A fixed pressure (Pa).
    Fixed { pa: f64 },
    /// A fixed-flux inflow: p = rho |g| (level - y), from a level that the run adjusts
    /// (from `start_level_m`) until the fluid just downstream of the face carries the
    /// zone's Darcy velocity. The level moves by dt / response_s times the velocity's
    /// shortfall over the aquifer's conductance (`cpu::zones::levels`), so `response_s`
    /// must exceed the time the head field takes to settle (about 60 s in Henry's
    /// aquifer at 5 cm).
    FluxMatched {
        start_level_m: f64,
        #[serde(default = "default_response_s")]
        response_s: f64,
    },
}

/// The default response time (s) of a flux-matched zone's level.
fn default_response_s() -> f64 {
    300.0
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Inflow {
    #[serde(default)]
    pub name: String,
    /// The face (m) through which inflow particles enter the fluid. The zone of inflow
    /// particles lies upstream of it, `thickness_m` deep.
    pub segment: [[f64; 2]; 2],
    /// Zone depth (m); at least the kernel support 2h.
    pub thickness_m: f64,
    /// Darcy velocity (m/s) of the inflow; it must cross the segment. With
    /// `head_dependent` only its direction counts.
    pub velocity_m_s: [f64; 2],
    /// Relative salinity C in [0, 1] of the water that enters.
    #[serde(default)]
    pub salinity: f64,
    pub pressure: InflowPressure,
    /// The inflow speed follows the head inside the model (eq 15-16 as read in
    /// docs/method.md): q = M (H_b - H_t) / (length thickness), never negative.
    #[serde(default)]
    pub head_dependent: Option<HeadDependent>,
    /// Convert the zone's particles to fluid lane by lane instead of a whole row at once:
    /// the lane k along the segment converts where its particles are a fraction
    /// phi_k in [0, 1) of a row past the face (phi_k from the golden-ratio sequence), so
    /// a slow zone feeds the fluid a particle at a time. Off by default.
    #[serde(default)]
    pub staggered: bool,
}

/// A head-dependent inflow (the Werner et al. 2009 side boundaries).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct HeadDependent {
    /// Conductance M (m^2/s).
    pub conductance_m2_s: f64,
    /// The length (m) of the conductance's denominator.
    pub length_m: f64,
    /// Tank thickness (m).
    pub thickness_m: f64,
    /// Boundary head H_b (m).
    pub boundary_head_m: f64,
    /// Points where the internal head H_t is read: the mean of y + p / (rho_fresh |g|)
    /// there, the pressure interpolated with the kernel.
    pub probes: Vec<[f64; 2]>,
}

impl HeadDependent {
    /// Inflow Darcy speed (m/s) for the internal head h_t.
    pub fn speed(&self, h_t: f64) -> f64 {
        (self.conductance_m2_s * (self.boundary_head_m - h_t) / (self.length_m * self.thickness_m))
            .max(0.0)
    }
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Deletion {
    /// x-range (m) in which the zone acts.
    pub x_range_m: [f64; 2],
    /// Particles above this level (m) are removed.
    pub above_y_m: f64,
    /// Hold the water volume in the x-range at its start: remove the particles above the
    /// level only in a step that begins with more than that volume (by half the smallest
    /// particle's). Without it the zone is one-sided: water that waves lift past the level
    /// goes, and nothing gives it back.
    #[serde(default)]
    pub hold_volume: bool,
}

impl Case {
    pub(super) fn validate_inflows(&self) -> Result<()> {
        let d = &self.domain;
        let n = &self.numerics;
        let tol = domain_tol(d);
        for (k, inf) in self.inflows.iter().enumerate() {
            let f = format!("inflows[{k}]");
            finite(
                &format!("{f}.segment"),
                &[
                    inf.segment[0][0],
                    inf.segment[0][1],
                    inf.segment[1][0],
                    inf.segment[1][1],
                ],
            )?;
            finite(&format!("{f}.velocity_m_s"), &inf.velocity_m_s)?;
            unit_interval(&format!("{f}.salinity"), inf.salinity)?;
            let [a, b] = inf.segment;
            let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
            if len <= 0.0 {
                return bad(&format!("{f}.segment"), "has zero length".into());
            }
            let nrm = [-(b[1] - a[1]) / len, (b[0] - a[0]) / len];
            let vn = inf.velocity_m_s[0] * nrm[0] + inf.velocity_m_s[1] * nrm[1];
            if vn.abs() < 1e-12 {
                return bad(
                    &format!("{f}.velocity_m_s"),
                    "does not cross the segment (it is parallel to it or zero)".into(),
                );
            }
            positive(&format!("{f}.thickness_m"), inf.thickness_m)?;
            let nrm = if vn > 0.0 { nrm } else { [-nrm[0], -nrm[1]] };
            for p in [a, b] {
                let back = [
                    p[0] - nrm[0] * inf.thickness_m,
                    p[1] - nrm[1] * inf.thickness_m,
                ];
                if !d.contains(p, tol) || !d.contains(back, tol) {
                    return bad(&f, "its zone lies outside the domain".into());
                }
            }
            let mid = [
                (a[0] + b[0]) / 2.0 - nrm[0] * inf.thickness_m / 2.0,
                (a[1] + b[1]) / 2.0 - nrm[1] * inf.thickness_m / 2.0,
            ];
            let eps = self.porosity_at(mid);
            let h = n.h_factor * n.dx_m / eps.sqrt();
            if inf.thickness_m < 2.0 * h * (1.0 - 1e-9) {
                return bad(
                    &format!("{f}.thickness_m"),
                    format!(
                        "{} m is thinner than the kernel support 2h = {:.4} m there",
                        inf.thickness_m,
                        2.0 * h
                    ),
                );
            }
            inflow_boundary(&f, inf, d, tol)?;
        }
        Ok(())
    }

    pub(super) fn validate_deletions(&self) -> Result<()> {
        for (k, del) in self.deletions.iter().enumerate() {
            let f = format!("deletions[{k}]");
            finite(&format!("{f}.x_range_m"), &del.x_range_m)?;
            if del.x_range_m[1] <= del.x_range_m[0] {
                return bad(
                    &format!("{f}.x_range_m"),
                    "must be [low, high] with low < high".into(),
                );
            }
            finite(&format!("{f}.above_y_m"), &[del.above_y_m])?;
            if del.hold_volume && k >= MAX_HELD_DELETIONS {
                return bad(
                    &format!("{f}.hold_volume"),
                    format!(
                        "at most the first {} deletion zones can hold their volume (the GPU path keeps two state words for each)",
                        MAX_HELD_DELETIONS
                    ),
                );
            }
        }
        Ok(())
    }
}

/// An inflow's head-dependent speed and its pressure.
fn inflow_boundary(f: &str, inf: &Inflow, d: &Domain, tol: f64) -> Result<()> {
    if let Some(hd) = &inf.head_dependent {
        let g = format!("{f}.head_dependent");
        positive(&format!("{g}.conductance_m2_s"), hd.conductance_m2_s)?;
        positive(&format!("{g}.length_m"), hd.length_m)?;
        positive(&format!("{g}.thickness_m"), hd.thickness_m)?;
        finite(&format!("{g}.boundary_head_m"), &[hd.boundary_head_m])?;
        if hd.probes.is_empty() {
            return bad(&format!("{g}.probes"), "needs at least one point".into());
        }
        for (j, p) in hd.probes.iter().enumerate() {
            finite(&format!("{g}.probes[{j}]"), p)?;
            if !d.contains(*p, tol) {
                return bad(
                    &format!("{g}.probes[{j}]"),
                    "lies outside the domain".into(),
                );
            }
        }
    }
    let level = |g: String, level_m: f64| -> Result<()> {
        // a level that makes rho g (level - y) overflow gave the zone p = inf, and
        // nothing said so; a head of more than 10 km of water is no aquifer's
        finite(&g, &[level_m])?;
        if (level_m - d.min[1]).abs() > MAX_HEAD_M {
            return bad(
                &g,
                format!("{level_m} m stands more than {MAX_HEAD_M} m from the domain's floor"),
            );
        }
        Ok(())
    };
    match inf.pressure {
        InflowPressure::Fixed { pa } => finite(&format!("{f}.pressure.fixed.pa"), &[pa])?,
        InflowPressure::Hydrostatic { level_m } => {
            level(format!("{f}.pressure.hydrostatic.level_m"), level_m)?
        }
        InflowPressure::FluxMatched {
            start_level_m,
            response_s,
        } => {
            let g = format!("{f}.pressure.flux_matched");
            level(format!("{g}.start_level_m"), start_level_m)?;
            positive(&format!("{g}.response_s"), response_s)?;
            if inf.head_dependent.is_some() {
                return bad(
                    &format!("{f}.head_dependent"),
                    "sets the zone's speed from the heads, and a flux-matched pressure holds the speed given: give one or the other".into(),
                );
            }
        }
    }
    Ok(())
}
