//! Fluids and porous media.

use super::checks::{bad, check_polygon, domain_tol, non_negative, positive, LIQUID_DENSITY};
use super::Case;
use crate::error::Result;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    /// Density (kg/m^3).
    pub density: f64,
    /// Dynamic viscosity (Pa s).
    pub viscosity: f64,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Fluids {
    pub fresh: Fluid,
    pub salt: Fluid,
    /// Molecular diffusion coefficient D_m of salt in water (m^2/s); in a porous medium the
    /// effective value is D_m eps^(4/3) (eq 33). Default 0.
    #[serde(default)]
    pub molecular_diffusion_m2_s: f64,
}

impl Fluids {
    /// Density of water of salinity C, linear between fresh and salt.
    pub fn density(&self, c: f64) -> f64 {
        self.fresh.density + c * (self.salt.density - self.fresh.density)
    }
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum FluidRef {
    Fresh,
    Salt,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Dispersivity {
    /// Longitudinal dispersivity d_l (m).
    pub longitudinal: f64,
    /// Transverse dispersivity d_t (m).
    pub transverse: f64,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Medium {
    pub name: String,
    /// Closed polygon (m), at least 3 vertices, not self-intersecting, inside the domain.
    pub polygon: Vec<[f64; 2]>,
    /// Porosity eps in (0, 1].
    pub porosity: f64,
    /// Hydraulic conductivity K (m/s); give this or `permeability_m2`, not both.
    #[serde(default)]
    pub conductivity_m_s: Option<f64>,
    /// Intrinsic permeability kappa (m^2).
    #[serde(default)]
    pub permeability_m2: Option<f64>,
    /// Which fluid's density and viscosity turn K into kappa = K mu / (rho g). Default fresh.
    #[serde(default = "default_fresh")]
    pub conductivity_fluid: FluidRef,
    /// Dispersivities (m); used by salinity transport.
    #[serde(default)]
    pub dispersivity_m: Option<Dispersivity>,
    /// Width (m) of a linear ramp of porosity, drag and h inside the polygon, from its edges
    /// that face open water. 0 keeps the jump sharp (the paper).
    #[serde(default)]
    pub ramp_width_m: f64,
}

fn default_fresh() -> FluidRef {
    FluidRef::Fresh
}

impl Case {
    pub(super) fn validate_fluids(&self) -> Result<()> {
        for (name, f) in [("fresh", &self.fluids.fresh), ("salt", &self.fluids.salt)] {
            positive(&format!("fluids.{name}.density"), f.density)?;
            positive(&format!("fluids.{name}.viscosity"), f.viscosity)?;
            if !(LIQUID_DENSITY.0..=LIQUID_DENSITY.1).contains(&f.density) {
                return bad(
                    &format!("fluids.{name}.density"),
                    format!(
                        "{} kg/m^3 is not a liquid's density ({}-{} kg/m^3)",
                        f.density, LIQUID_DENSITY.0, LIQUID_DENSITY.1
                    ),
                );
            }
        }
        non_negative(
            "fluids.molecular_diffusion_m2_s",
            self.fluids.molecular_diffusion_m2_s,
        )?;
        if self.fluids.salt.density < self.fluids.fresh.density {
            return bad(
                "fluids.salt.density",
                format!(
                    "{} kg/m^3 is below the fresh density {} kg/m^3",
                    self.fluids.salt.density, self.fluids.fresh.density
                ),
            );
        }
        Ok(())
    }

    pub(super) fn validate_media(&self) -> Result<()> {
        let d = &self.domain;
        let tol = domain_tol(d);
        for (k, m) in self.media.iter().enumerate() {
            let f = format!("media[{k}]");
            check_polygon(&format!("{f}.polygon"), &m.polygon, d, tol)?;
            if !(m.porosity > 0.0 && m.porosity <= 1.0) {
                return bad(
                    &format!("{f}.porosity"),
                    format!("{} is outside (0, 1]", m.porosity),
                );
            }
            // a medium smaller than a quarter of its lattice cell holds no particle's worth
            // of sand: a polygon shrunk to a speck is an error, not an empty medium (the
            // cell needs a spacing, checked here first so that a bad one is named)
            positive("numerics.dx_m", self.numerics.dx_m)?;
            let cell = self.numerics.dx_m * self.numerics.dx_m / m.porosity;
            let area = crate::geometry::polygon_area(&m.polygon).abs();
            if area < 0.25 * cell {
                return bad(
                    &format!("{f}.polygon"),
                    format!(
                        "encloses {area:.3e} m^2, under a quarter of one lattice cell of the \
                         medium ({cell:.3e} m^2): it would hold no particle"
                    ),
                );
            }
            match (m.conductivity_m_s, m.permeability_m2) {
                (Some(_), Some(_)) => {
                    return bad(
                        &f,
                        "give conductivity_m_s or permeability_m2, not both".into(),
                    )
                }
                (None, None) => return bad(&f, "needs conductivity_m_s or permeability_m2".into()),
                (Some(k), None) => positive(&format!("{f}.conductivity_m_s"), k)?,
                (None, Some(k)) => positive(&format!("{f}.permeability_m2"), k)?,
            }
            if let Some(dd) = m.dispersivity_m {
                non_negative(&format!("{f}.dispersivity_m.longitudinal"), dd.longitudinal)?;
                non_negative(&format!("{f}.dispersivity_m.transverse"), dd.transverse)?;
            }
            non_negative(&format!("{f}.ramp_width_m"), m.ramp_width_m)?;
            // a ramp wider than the domain reaches every open-water particle: a unit
            // slip (mm read as m), not a ramp
            let d = &self.domain;
            let span = (d.max[0] - d.min[0]).max(d.max[1] - d.min[1]);
            if m.ramp_width_m > span {
                return bad(
                    &format!("{f}.ramp_width_m"),
                    format!(
                        "{} m is wider than the domain ({span} m across): the ramp would make \
                         all the open water porous; it is a width in metres, usually a few \
                         spacings",
                        m.ramp_width_m
                    ),
                );
            }
        }
        Ok(())
    }
}
