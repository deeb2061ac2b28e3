//! The sea boundary.

use super::checks::{bad, positive, unit_interval};
use super::{Case, WallKind};
use crate::error::Result;
use serde::{Deserialize, Serialize};

/// The side wall a sea lies behind.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    Left,
    Right,
}

fn d_one() -> f64 {
    1.0
}
fn d_two() -> f64 {
    2.0
}
fn d_exchange_length() -> f64 {
    4.0
}

/// How the sea meets the aquifer.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum SeaFace {
    /// A band of fluid particles along the wall exchanges water with the sea through a
    /// head-dependent source term of the pressure equation.
    #[default]
    Band,
    /// The ghosts across the face carry the sea's hydrostatic pressure (a Dirichlet face),
    /// particles that cross it leave, and sea water enters where the face's first column
    /// opens a hole: a confined aquifer's sea face.
    Ghosts,
}

/// A sea boundary: the side is an ordinary wall, and the fluid particles of a band along
/// it exchange water with a sea at rest through a head-dependent source term of the
/// pressure equation (docs/method.md, "The sea boundary").
#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Sea {
    pub side: Side,
    /// Sea level (m).
    pub level_m: f64,
    /// Salinity C of the sea water, in [0, 1]; default 1.
    #[serde(default = "d_one")]
    pub salinity: f64,
    /// c, the factor by which the SPH pressure at rest stands above hydrostatic; by default
    /// the one measured for the pressure gradient the band's medium takes (`sea::lattice_factor`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lattice_factor: Option<f64>,
    /// L_c of q = K (h - h_sea) / L_c, in lattice spacings; default 4.
    #[serde(default = "d_exchange_length")]
    pub exchange_length_spacings: f64,
    /// Width of the exchange band along the wall, in smoothing lengths; default 2.
    #[serde(default = "d_two")]
    pub band_width_h: f64,
    /// The face's design (`band`, the default, or `ghosts`).
    #[serde(default, skip_serializing_if = "is_band")]
    pub face: SeaFace,
}

fn is_band(f: &SeaFace) -> bool {
    *f == SeaFace::Band
}

impl Case {
    pub(super) fn validate_sea(&self) -> Result<()> {
        let d = &self.domain;
        if let Some(sea) = &self.sea {
            let wall = match sea.side {
                Side::Left => self.walls.left,
                Side::Right => self.walls.right,
            };
            if wall == WallKind::Open {
                return bad(
                    "sea.side",
                    "the sea lies behind a wall: that side must be no_slip or free_slip".into(),
                );
            }
            // under a closed top (a confined aquifer) the sea may stand at or above the top,
            // up to the domain's own height above it; under an open top it must lie inside
            let height = d.max[1] - d.min[1];
            let closed_top = self.walls.top != WallKind::Open;
            if closed_top && sea.level_m >= d.max[1] {
                if sea.level_m > d.max[1] + height {
                    return bad(
                        "sea.level_m",
                        format!(
                            "{} m stands more than the domain's height ({height} m) above \
                             the closed top at {} m",
                            sea.level_m, d.max[1]
                        ),
                    );
                }
            } else if !(sea.level_m > d.min[1] && sea.level_m < d.max[1]) {
                return bad(
                    "sea.level_m",
                    format!(
                        "{} m lies outside the domain (at or above the top only under a \
                         closed top wall)",
                        sea.level_m
                    ),
                );
            }
            unit_interval("sea.salinity", sea.salinity)?;
            if let Some(c) = sea.lattice_factor {
                positive("sea.lattice_factor", c)?;
            } else if self.numerics.kernel != crate::kernel::Kernel::CubicSpline {
                return bad(
                    "sea.lattice_factor",
                    "must be given with numerics.kernel = wendland_c2: the default factors \
                     (1.002 and 1.008) were measured at rest with the cubic spline, and the \
                     Wendland kernel reads the rest pressure differently"
                        .into(),
                );
            }
            if sea.face == SeaFace::Ghosts
                && self.numerics.pressure_gradient == super::PressureGradient::Symmetric
            {
                return bad(
                    "sea.face",
                    "a sea face of ghosts takes the pressure against the sea's hydrostatic \
                     reference, which the difference form of the pressure gradient reads \
                     exactly and eq 29 does not: leave numerics.pressure_gradient at auto or \
                     give a capped_repulsion"
                        .into(),
                );
            }
            positive("sea.exchange_length_spacings", sea.exchange_length_spacings)?;
            positive("sea.band_width_h", sea.band_width_h)?;
        }
        Ok(())
    }
}
