//! Probes of a scene's state that both backends and the diagnostics read: the kernel
//! interpolation of a field at a point, the head a head-dependent zone reads, the largest
//! speed, a particle through a wall. A layer below `cpu`, `gpu` and `diagnostics`, so that
//! none of them imports another for these.

use crate::scene::{Scene, FLUID};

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

/// The closed wall fluid particle i has passed by more than half the virtual particles'
/// spacing (dx / 4; the wall force holds particles about 0.2 dx inside), if any: a leak,
/// which stops the run at that step.
pub fn through_wall(scene: &Scene, i: usize) -> Option<&'static str> {
    use crate::case::WallKind::Open;
    let p = &scene.params;
    let pt = &scene.particles;
    let tol = 0.5 * p.wall_spacing;
    if p.walls[0] != Open && pt.x[i] < p.domain_min[0] - tol {
        Some("left")
    } else if p.walls[1] != Open && pt.x[i] > p.domain_max[0] + tol {
        Some("right")
    } else if p.walls[2] != Open && pt.y[i] < p.domain_min[1] - tol {
        Some("bottom")
    } else if p.walls[3] != Open && pt.y[i] > p.domain_max[1] + tol {
        Some("top")
    } else {
        None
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

/// Largest intrinsic speed |u|/eps of the fluid particles.
pub fn max_speed(scene: &Scene) -> f64 {
    let pt = &scene.particles;
    (0..pt.len())
        .filter(|&i| pt.kind[i] == FLUID)
        .map(|i| pt.ux[i].hypot(pt.uy[i]) / pt.eps[i])
        .fold(0.0, f64::max)
}
