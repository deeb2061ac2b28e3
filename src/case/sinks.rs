//! Point sinks (pumping wells) and their screens.

use super::checks::{bad, domain_tol, finite, non_negative, plain_name, positive};
use super::{cut, Case, Domain};
use crate::error::Result;
use crate::geometry::point_in_polygon;
use serde::{Deserialize, Serialize};

/// How a sink removes the fluid it extracts (section 2.3).
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SinkMethod {
    /// Single particle removal: the particle nearest the sink is deleted each time the
    /// extracted volume reaches its fluid volume.
    Spr,
    /// Mass reduction, particle removal: every step the sink's particles lose Q dt of fluid
    /// volume split by kernel weight; when it adds up to the nearest particle's volume that
    /// particle is deleted and the others get their volume back.
    MrprK,
    /// As `mrpr_k`, the loss split evenly.
    MrprE,
    /// Continuous mass reduction: the loss split evenly, a particle deleted once it holds
    /// less than 1 % of its volume (its residual credited against later removals).
    Cmr,
}

/// A point sink. The rate is the extracted fluid volume per time: per unit thickness in
/// 2D (`rate_m2_s`), or in 3D with the tank's thickness (`rate_m3_s` and `thickness_m`).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Sink {
    #[serde(default)]
    pub name: String,
    /// Sink point (m).
    pub point: [f64; 2],
    pub method: SinkMethod,
    /// Extraction rate per unit thickness (m^2/s) from the start.
    #[serde(default)]
    pub rate_m2_s: Option<f64>,
    /// Extraction rate (m^3/s) from the start; needs `thickness_m`.
    #[serde(default)]
    pub rate_m3_s: Option<f64>,
    /// Thickness (m) of the 3D tank a `rate_m3_s` is divided by.
    #[serde(default)]
    pub thickness_m: Option<f64>,
    /// Later rates, as [time s, rate] in the unit of the rate given: each holds from its
    /// time until the next (times increasing).
    #[serde(default)]
    pub schedule: Vec<[f64; 2]>,
    /// The well's screen around the sink point, where the sand's drag is reduced.
    #[serde(default)]
    pub screen: Option<WellScreen>,
}

/// A well screen: a vertical strip one column of the surrounding medium's lattice wide and
/// `length_m` long, centred on the sink point, whose drag is `drag_factor` times the
/// medium's (the paper's screen has none; docs/validation/well-screen.md, for why a factor).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WellScreen {
    pub length_m: f64,
    pub drag_factor: f64,
}

impl Sink {
    /// The 2D rate (m^2/s) at time t.
    pub fn rate_at(&self, t: f64) -> f64 {
        let scale = match (self.rate_m2_s, self.rate_m3_s, self.thickness_m) {
            (Some(_), _, _) => 1.0,
            (None, Some(_), Some(w)) => 1.0 / w,
            _ => 0.0,
        };
        let mut q = self.rate_m2_s.or(self.rate_m3_s).unwrap_or(0.0);
        for s in &self.schedule {
            if t >= s[0] {
                q = s[1];
            }
        }
        q * scale
    }

    /// The first schedule time after t (infinite when none).
    pub fn next_change(&self, t: f64) -> f64 {
        self.schedule
            .iter()
            .map(|s| s[0])
            .find(|&ts| ts > t)
            .unwrap_or(f64::INFINITY)
    }
}

impl Case {
    pub(super) fn validate_sinks(&self) -> Result<()> {
        let d = &self.domain;
        let tol = domain_tol(d);
        for (k, sk) in self.sinks.iter().enumerate() {
            let f = format!("sinks[{k}]");
            // the name goes into diagnostics.csv's header (sink_<name>_...)
            if !plain_name(&sk.name) {
                return bad(
                    &format!("{f}.name"),
                    format!(
                        "{:?} may hold only letters, digits, '_', '-' and '.' (it names \
                         columns of diagnostics.csv)",
                        cut(&sk.name)
                    ),
                );
            }
            if !sk.name.is_empty() && self.sinks[..k].iter().any(|o| o.name == sk.name) {
                return bad(
                    &format!("{f}.name"),
                    format!("{:?} names an earlier sink too", sk.name),
                );
            }
            finite(&format!("{f}.point"), &sk.point)?;
            if !d.contains(sk.point, tol) {
                return bad(&format!("{f}.point"), "lies outside the domain".into());
            }
            match (sk.rate_m2_s, sk.rate_m3_s, sk.thickness_m) {
                (Some(q), None, None) => non_negative(&format!("{f}.rate_m2_s"), q)?,
                (None, Some(q), Some(w)) => {
                    non_negative(&format!("{f}.rate_m3_s"), q)?;
                    positive(&format!("{f}.thickness_m"), w)?;
                }
                (None, Some(_), None) => {
                    return bad(
                        &format!("{f}.thickness_m"),
                        "is needed with rate_m3_s (the 2D rate is rate_m3_s / thickness_m)".into(),
                    )
                }
                (Some(_), None, Some(_)) => {
                    return bad(
                        &format!("{f}.thickness_m"),
                        "goes with rate_m3_s, not with rate_m2_s".into(),
                    )
                }
                (Some(_), Some(_), _) => {
                    return bad(&f, "give rate_m2_s or rate_m3_s, not both".into())
                }
                (None, None, _) => {
                    return bad(
                        &f,
                        "needs a rate: rate_m2_s, or rate_m3_s with thickness_m".into(),
                    )
                }
            }
            let mut last = f64::NEG_INFINITY;
            for (j, e) in sk.schedule.iter().enumerate() {
                let g = format!("{f}.schedule[{j}]");
                finite(&g, e)?;
                if e[0] <= last {
                    return bad(&g, format!("time {} s does not increase", e[0]));
                }
                non_negative(&format!("{g}[1]"), e[1])?;
                last = e[0];
            }
            self.validate_screen(&f, sk, d)?;
        }
        Ok(())
    }

    /// A sink's well screen: inside the domain, the sink's medium and the initial water.
    fn validate_screen(&self, f: &str, sk: &Sink, d: &Domain) -> Result<()> {
        if let Some(sc) = &sk.screen {
            let g = format!("{f}.screen");
            positive(&format!("{g}.length_m"), sc.length_m)?;
            let df = sc.drag_factor;
            if !(df > 0.0 && df <= 1.0) {
                return bad(
                    &format!("{g}.drag_factor"),
                    format!(
                        "{df} is not in (0, 1]: the screen keeps that fraction of the \
                         medium's drag (none at all is not stable at a porous step)"
                    ),
                );
            }
            let Some(medium) = self
                .media
                .iter()
                .find(|m| point_in_polygon(sk.point, &m.polygon))
            else {
                return bad(&g, "the sink point is not in a porous medium".into());
            };
            let (lo, hi) = (
                sk.point[1] - 0.5 * sc.length_m,
                sk.point[1] + 0.5 * sc.length_m,
            );
            if lo <= d.min[1] || hi >= d.max[1] {
                return bad(
                    &format!("{g}.length_m"),
                    "reaches outside the domain".into(),
                );
            }
            // the screen takes the medium's lattice and porosity: it must lie in it
            let first_at = |y: f64| {
                self.media
                    .iter()
                    .find(|m| point_in_polygon([sk.point[0], y], &m.polygon))
                    .is_some_and(|m| std::ptr::eq(m, medium))
            };
            if !first_at(lo) || !first_at(hi) {
                return bad(
                    &format!("{g}.length_m"),
                    format!(
                        "reaches outside the medium '{}' the sink lies in",
                        medium.name
                    ),
                );
            }
            // the porous step's water-table limit leaves the screen out: it must be
            // under water
            let x = sk.point[0];
            let surface = self
                .water
                .iter()
                .filter_map(|w| {
                    let (lo, hi) = w.bounds()?;
                    (x >= lo[0] && x <= hi[0]).then(|| w.surface()).flatten()
                })
                .fold(f64::NEG_INFINITY, f64::max);
            if hi >= surface {
                return bad(
                    &g,
                    format!(
                        "reaches {hi} m, not under the water's initial surface at x = {x} m \
                         ({surface} m; a screen must be submerged)"
                    ),
                );
            }
        }
        Ok(())
    }
}
