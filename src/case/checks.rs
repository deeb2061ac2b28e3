//! The checking helpers and limits the section validators share.

use super::Domain;
use crate::error::{Error, Result};
use crate::geometry::polygon_self_intersects;

/// Densities (kg/m^3) a scene's fluids may have: from light oils to dense brines; a salt
/// density of 1e30 was accepted and hung its run.
pub(super) const LIQUID_DENSITY: (f64, f64) = (500.0, 3000.0);
/// Deletion zones that hold their volume a scene may have: the GPU keeps each one's volume
/// in two state words (params::state::DEL_VOLUME).
pub const MAX_HELD_DELETIONS: usize = 8;
/// The largest distance (m) of an inflow's hydrostatic level from the domain's floor.
pub(super) const MAX_HEAD_M: f64 = 1e4;
/// Spacings a domain may span along either axis.
pub(super) const MAX_SPANS: f64 = 1e6;
/// Outputs a run may write: 1e-12 s between outputs wrote 7 105 files (1.2 GB) in 60 s.
pub(super) const MAX_OUTPUTS: f64 = 1e5;
/// Fixed steps a run may take (about a day at 1e5 steps per second).
pub(super) const MAX_STEPS: f64 = 1e10;

/// The tolerance (m) of the domain's containment checks: 1e-9 of its diagonal.
pub(super) fn domain_tol(d: &Domain) -> f64 {
    let diag = ((d.max[0] - d.min[0]).powi(2) + (d.max[1] - d.min[1]).powi(2)).sqrt();
    1e-9 * diag
}

/// Whether a name may go into a file's column or name: letters, digits, `_`, `-`, `.`.
pub(super) fn plain_name(name: &str) -> bool {
    name.chars()
        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.')
}

pub(super) fn bad(field: &str, reason: String) -> Result<()> {
    Err(Error::Invalid {
        field: field.to_string(),
        reason,
    })
}

pub(super) fn finite(field: &str, v: &[f64]) -> Result<()> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        bad(field, format!("{v:?} is not finite"))
    }
}

pub(super) fn positive(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        bad(field, format!("{v} must be positive"))
    }
}

pub(super) fn non_negative(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        bad(field, format!("{v} must not be negative"))
    }
}

pub(super) fn unit_interval(field: &str, v: f64) -> Result<()> {
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        bad(field, format!("{v} is outside [0, 1]"))
    }
}

pub(super) fn check_polygon(field: &str, p: &[[f64; 2]], d: &Domain, tol: f64) -> Result<()> {
    if p.len() < 3 {
        return bad(
            field,
            format!("has {} vertices; a polygon needs at least 3", p.len()),
        );
    }
    for (i, v) in p.iter().enumerate() {
        finite(&format!("{field}[{i}]"), v)?;
        if !d.contains(*v, tol) {
            return bad(
                &format!("{field}[{i}]"),
                format!(
                    "vertex {v:?} lies outside the domain {:?} to {:?}",
                    d.min, d.max
                ),
            );
        }
    }
    if let Some((a, b)) = polygon_self_intersects(p) {
        return bad(
            field,
            format!("is self-intersecting (edges {a} and {b} cross)"),
        );
    }
    let area = crate::geometry::polygon_area(p).abs();
    if area <= 0.0 {
        return bad(field, "has zero area".into());
    }
    Ok(())
}
