//! The initial water.

use super::checks::{bad, check_polygon, domain_tol, finite, unit_interval};
use super::Case;
use crate::error::Result;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BoxShape {
    pub min: [f64; 2],
    pub max: [f64; 2],
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WaterRegion {
    /// An axis-aligned box (m). Give `box` or `polygon`.
    #[serde(default, rename = "box")]
    pub box_: Option<BoxShape>,
    /// A polygon (m).
    #[serde(default)]
    pub polygon: Option<Vec<[f64; 2]>>,
    /// Relative salinity C in [0, 1] (0 fresh, 1 salt).
    #[serde(default)]
    pub salinity: f64,
    /// Water fills the region only below this level (m). Default: the whole region.
    #[serde(default)]
    pub fill_level_m: Option<f64>,
}

impl WaterRegion {
    /// The region's bounding box (lower-left, upper-right corners); None for a region with
    /// neither shape (refused by validation).
    pub fn bounds(&self) -> Option<([f64; 2], [f64; 2])> {
        match (&self.box_, &self.polygon) {
            (Some(b), _) => Some((b.min, b.max)),
            (_, Some(p)) => {
                let fold = |k: usize, f: fn(f64, f64) -> f64, init: f64| {
                    p.iter().map(|v| v[k]).fold(init, f)
                };
                Some((
                    [
                        fold(0, f64::min, f64::INFINITY),
                        fold(1, f64::min, f64::INFINITY),
                    ],
                    [
                        fold(0, f64::max, f64::NEG_INFINITY),
                        fold(1, f64::max, f64::NEG_INFINITY),
                    ],
                ))
            }
            _ => None,
        }
    }

    /// The water's initial surface: the fill level, or the top of the region below it.
    pub fn surface(&self) -> Option<f64> {
        let (_, hi) = self.bounds()?;
        Some(self.fill_level_m.unwrap_or(hi[1]).min(hi[1]))
    }
}

impl Case {
    pub(super) fn validate_water(&self) -> Result<()> {
        let d = &self.domain;
        let tol = domain_tol(d);
        if self.water.is_empty() {
            return bad("water", "needs at least one region of initial water".into());
        }
        for (k, w) in self.water.iter().enumerate() {
            let f = format!("water[{k}]");
            match (&w.box_, &w.polygon) {
                (Some(b), None) => {
                    finite(&format!("{f}.box.min"), &b.min)?;
                    finite(&format!("{f}.box.max"), &b.max)?;
                    if b.max[0] <= b.min[0] || b.max[1] <= b.min[1] {
                        return bad(&format!("{f}.box"), "max must exceed min in x and y".into());
                    }
                    if !d.contains(b.min, tol) || !d.contains(b.max, tol) {
                        return bad(&format!("{f}.box"), "lies outside the domain".into());
                    }
                }
                (None, Some(p)) => check_polygon(&format!("{f}.polygon"), p, d, tol)?,
                _ => return bad(&f, "give exactly one of box or polygon".into()),
            }
            unit_interval(&format!("{f}.salinity"), w.salinity)?;
            if let Some(l) = w.fill_level_m {
                finite(&format!("{f}.fill_level_m"), &[l])?;
            }
        }
        Ok(())
    }
}
