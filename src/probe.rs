//! Probes of a scene's state that both backends and the diagnostics read: the largest
//! speed, a particle through a wall, and (from `scene::probe`) the kernel interpolation of
//! a field at a point and the head a head-dependent zone reads. A layer below `cpu`, `gpu` and `diagnostics`, so that
//! none of them imports another for these.

use crate::scene::{Scene, FLUID};

pub use crate::scene::probe::{internal_head, interpolate, pressure_at, probe_head};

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

/// Largest intrinsic speed |u|/eps of the fluid particles.
pub fn max_speed(scene: &Scene) -> f64 {
    let pt = &scene.particles;
    (0..pt.len())
        .filter(|&i| pt.kind[i] == FLUID)
        .map(|i| pt.ux[i].hypot(pt.uy[i]) / pt.eps[i])
        .fold(0.0, f64::max)
}
