//! A confined aquifer's sea face of Dirichlet ghosts (`sea.face = ghosts`) and the
//! hydrostatic reference its stages take the pressure against (docs/method.md, "The sea
//! face of ghosts").

use super::{Particles, LEFT, RIGHT};
use crate::case::{Case, SeaFace, Side};

/// A hydrostatic reference p_ref = rho_ref g . (x - (0, level)) (rho_ref |g| (level - y)
/// for gravity along -y). Where it is set, the predictor takes the gravity
/// g (1 - rho_ref / rho_i), the reference's gradient taken exactly, and the pressure
/// equation and the correction's difference form take p' = p - p_ref at each particle's
/// predicted position; p stays the whole pressure (outputs, diagnostics, the repulsion).
/// Water of the reference density at its hydrostatic pressure is then at rest on any
/// arrangement of its particles, with no lattice factor and no wall rule to read, and the
/// sea's face, at the reference, has p' = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    pub rho: f64,
    pub level: f64,
}

impl Reference {
    /// The reference pressure at (x, y) for gravity g.
    #[inline]
    pub fn p(&self, g: [f64; 2], x: f64, y: f64) -> f64 {
        self.rho * (g[0] * x + g[1] * (y - self.level))
    }

    /// The factor on gravity for a particle of density rho.
    #[inline]
    pub fn g_scale(&self, rho: f64) -> f64 {
        1.0 - self.rho / rho
    }
}

/// The wall of a sea face of ghosts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeaWall {
    /// LEFT or RIGHT.
    pub side: usize,
    /// The wall's x (m).
    pub x: f64,
}

/// The sea face's wall and the reference, where the case's sea has a face of ghosts.
pub(super) fn sea_face(case: &Case) -> Option<(SeaWall, Reference)> {
    let sea = case.sea.filter(|s| s.face == SeaFace::Ghosts)?;
    let d = case.domain;
    let (side, x) = match sea.side {
        Side::Left => (LEFT, d.min[0]),
        Side::Right => (RIGHT, d.max[0]),
    };
    let f = &case.fluids;
    let rho = f.fresh.density + sea.salinity * (f.salt.density - f.fresh.density);
    Some((
        SeaWall { side, x },
        Reference {
            rho,
            level: sea.level_m,
        },
    ))
}

/// The water starts at the whole hydrostatic pressure from the sea's level where that
/// stands above the closed top: the seeding's pressure from the water's top, plus
/// rho_i |g| (level - top).
pub(super) fn start_at_sea_level(
    parts: &mut Particles,
    fluid: &[usize],
    level: f64,
    top: f64,
    g_abs: f64,
) {
    let above = (level - top).max(0.0);
    for &i in fluid {
        parts.p[i] += parts.rho[i] * g_abs * above;
    }
}
