//! Kernel interpolation of a scene's fields at a point, and the heads a head-dependent zone
//! reads. Part of the scene, since building one calibrates its zones' heads with them;
//! the shared layer's probe module re-exports them beside the probes that only the stages
//! read.

use super::{Scene, FLUID};

/// Shepard-normalised SPH pressure at a point.
pub fn pressure_at(scene: &Scene, q: [f64; 2]) -> f64 {
    interpolate(scene, q, |i| scene.particles.p[i])
}

/// Shepard interpolation of a particle field at a point (NaN where no particle reaches).
pub fn interpolate(scene: &Scene, q: [f64; 2], f: impl Fn(usize) -> f64) -> f64 {
    let pt = &scene.particles;
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..pt.len() {
        if pt.kind[i] != FLUID {
            continue;
        }
        let r = (pt.x[i] - q[0]).hypot(pt.y[i] - q[1]);
        let w = scene.params.kernel.w(r, pt.h[i]) * pt.m[i] / (pt.eps[i] * pt.rho[i]);
        num += w * f(i);
        den += w;
    }
    if den > 0.0 {
        num / den
    } else {
        f64::NAN
    }
}

/// The internal head H_t of a head-dependent zone: the mean over its probes of
/// y + p / (rho_fresh |g|), the pressure interpolated with the kernel, plus the zone's
/// calibration offset.
pub fn internal_head(scene: &Scene, hd: &crate::case::HeadDependent, offset: f64) -> f64 {
    offset + probe_head(scene, &hd.probes)
}

/// The mean over the probes of y + p / (rho_fresh |g|), uncalibrated.
pub fn probe_head(scene: &Scene, probes: &[[f64; 2]]) -> f64 {
    let rg = scene.params.rho_fresh * scene.params.g_abs;
    probes
        .iter()
        .map(|&q| q[1] + pressure_at(scene, q) / rg)
        .sum::<f64>()
        / probes.len() as f64
}
