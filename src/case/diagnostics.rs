//! Extra diagnostics.

use super::checks::{bad, domain_tol};
use super::{Case, Side};
use crate::error::Result;
use serde::{Deserialize, Serialize};

/// Extra diagnostics written as columns of diagnostics.csv.
#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Diagnostic {
    /// Height (m) of the free surface at x: the top of the water column standing on the
    /// lowest fluid particle within one smoothing length of x (particles above a gap of
    /// more than two spacings, such as falling recharge, do not count), plus half a
    /// spacing. Column `water_table_m_x<X>`.
    WaterTable { x_m: f64 },
    /// SPH-interpolated pressure (Pa) at a point. Column `pressure_pa_<X>_<Y>`.
    PressureAt { point: [f64; 2] },
    /// Piezometric head y + p / (rho |g|) (m) at a point, from the SPH-interpolated
    /// pressure: what a piezometer there reads. Column `head_m_<X>_<Y>`.
    Head { point: [f64; 2] },
    /// The farthest x (m) that salt water (C >= 0.5) reaches within one smoothing length of
    /// the level y: the toe of a salt wedge advancing to the right. Column
    /// `salt_max_x_m_y<Y>`.
    SaltMaxX { y_m: f64 },
    /// The smallest x (m) that salt water (C >= 0.5) reaches within one smoothing length of
    /// the level y: the toe of a salt wedge advancing to the left, as from a sea on the
    /// right. Column `salt_min_x_m_y<Y>`.
    SaltMinX { y_m: f64 },
    /// The smallest x (m) of fresh water (C < 0.5) within one smoothing length of the level
    /// y: the toe of fresh water advancing to the left. Column `fresh_min_x_m_y<Y>`.
    FreshMinX { y_m: f64 },
    /// Depth (m) below `sea_level_m` of the top of the salt water (C >= 0.5) within one
    /// smoothing length of x: the fresh-salt interface under a lens. Column
    /// `interface_depth_m_x<X>`.
    InterfaceDepth { x_m: f64, sea_level_m: f64 },
    /// The freshwater lens: depth (m) below `sea_level_m` of the C = 0.5 interface (the top
    /// of the salt water) at the right end of `x_range_m` (the island centre on a symmetry
    /// wall), and its maximum over the range, sampled every smoothing length. Columns
    /// `lens_depth_m` and `lens_depth_max_m`.
    LensDepth {
        sea_level_m: f64,
        x_range_m: [f64; 2],
    },
    /// Upconing under a well: height (m) above `initial_m` of the C = 0.5 contour on the
    /// vertical line x (the salinity interpolated with the kernel, walking up from the
    /// floor). Column `apex_height_m`.
    ApexHeight { x_m: f64, initial_m: f64 },
    /// Mean Darcy velocity (m/s) of the fluid particles inside a box. Columns
    /// `mean_u_m_s_<i>`, `mean_v_m_s_<i>`.
    MeanVelocity { min: [f64; 2], max: [f64; 2] },
    /// An isochlor: the x (m) where the salinity, interpolated with the kernel along the
    /// horizontal line y (so that it does not jump with single particles), first reaches
    /// `level`, walking from the `from` wall (the land side: `left` for a sea on the
    /// right) in steps of a tenth of dx; NaN where the line never reaches it. The toe of a
    /// salt wedge is the isochlor along the floor. Column `isochlor_x_m_c<LEVEL>_y<Y>`.
    Isochlor { y_m: f64, level: f64, from: Side },
    /// The sea face's mean head in sea water (m): the sea's level plus the mean over the
    /// face's rows (the lattice's, from the floor to the sea level or the top) of
    /// (p - rho_s |g| (level - y)) / (rho_s |g|), p interpolated with the kernel half a
    /// lattice spacing inside the face; the sea's level where the face holds the sea's
    /// head. Needs a `sea`. Column `sea_face_head_m`.
    SeaFaceHead,
}

impl Case {
    pub(super) fn validate_diagnostics(&self) -> Result<()> {
        let d = &self.domain;
        let tol = domain_tol(d);
        for (k, dg) in self.diagnostics.iter().enumerate() {
            let f = format!("diagnostics[{k}]");
            if let Diagnostic::Isochlor { level, .. } = *dg {
                if !(level > 0.0 && level < 1.0) {
                    return bad(
                        &format!("{f}.level"),
                        format!("{level} is not a salinity strictly between 0 and 1"),
                    );
                }
            }
            match *dg {
                Diagnostic::SaltMaxX { y_m }
                | Diagnostic::SaltMinX { y_m }
                | Diagnostic::FreshMinX { y_m }
                | Diagnostic::Isochlor { y_m, .. } => {
                    if !(y_m >= d.min[1] && y_m <= d.max[1]) {
                        return bad(&format!("{f}.y_m"), "lies outside the domain".into());
                    }
                }
                Diagnostic::InterfaceDepth { x_m, .. }
                | Diagnostic::WaterTable { x_m }
                | Diagnostic::ApexHeight { x_m, .. } => {
                    if !(x_m >= d.min[0] && x_m <= d.max[0]) {
                        return bad(&format!("{f}.x_m"), "lies outside the domain".into());
                    }
                }
                Diagnostic::PressureAt { point } | Diagnostic::Head { point } => {
                    if !d.contains(point, tol) {
                        return bad(&format!("{f}.point"), "lies outside the domain".into());
                    }
                }
                Diagnostic::LensDepth { x_range_m, .. } => {
                    if x_range_m[1] <= x_range_m[0] {
                        return bad(
                            &format!("{f}.x_range_m"),
                            "must be [low, high] with low < high".into(),
                        );
                    }
                }
                Diagnostic::MeanVelocity { min, max } => {
                    if max[0] <= min[0] || max[1] <= min[1] {
                        return bad(&f, "max must exceed min in x and y".into());
                    }
                }
                Diagnostic::SeaFaceHead => {
                    if self.sea.is_none() {
                        return bad(&f, "sea_face_head needs a sea".into());
                    }
                }
            }
        }
        Ok(())
    }
}
