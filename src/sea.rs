//! What both paths share of the sea boundary (docs/method.md, "The sea boundary"): the
//! lattice its held water enters on, the lattice factor c by which the SPH pressure reads
//! hydrostatic, and the band's surface threshold. The exchange itself is each path's
//! (cpu::sea, shaders/sea.wgsl).

use crate::case::{Sea, Side};
use crate::scene::{Params, Scene};

/// Distance of x inside the sea's side wall (negative past it).
#[inline]
pub fn from_face(p: &Params, side: Side, x: f64) -> f64 {
    match side {
        Side::Left => x - p.domain_min[0],
        Side::Right => p.domain_max[0] - x,
    }
}

/// The x at distance d inside the sea's side wall.
#[inline]
pub fn inside_face(p: &Params, side: Side, d: f64) -> f64 {
    match side {
        Side::Left => p.domain_min[0] + d,
        Side::Right => p.domain_max[0] - d,
    }
}

/// The lattice that held water enters on: the seeding lattice (sx, sy) of the medium at the
/// foot of the sea's wall, a particle's fluid volume there, and the band's columns.
pub fn insertion_lattice(scene: &Scene, sea: &Sea) -> (f64, f64, f64, usize) {
    let p = &scene.params;
    let x = inside_face(p, sea.side, 0.5 * p.dx);
    let at = [x, p.domain_min[1] + 0.5 * p.dx];
    let eps = scene.materials.at(at).eps;
    let [sx, sy] = scene.materials.lattice_at(at);
    let columns = (sea.band_width_h * scene.materials.h(eps) / sx)
        .ceil()
        .max(1.0);
    (sx, sy, sx * sy * eps, columns as usize)
}

/// The lattice factor c with the symmetric gradient (eq 29): the prototype's, and what
/// `cases/sea_rest.json` reads at rest on its seeded lattice (1.004-1.008).
pub const LATTICE_FACTOR_SYMMETRIC: f64 = 1.008;

/// The lattice factor c with the capped repulsion (the gradient `auto` gives porous media
/// wherever salinity varies): the 5 mm sea-boundary island with its recharge off, settled
/// at rest for 60 s, reads p / (rho g (sl - y)) = 1.0017-1.0022 in the band below its top
/// 3 cm (1.0005-1.0021 at 15 mm). With 1.008 there the band's deep rows read heads 1.8 mm
/// under the sea's at the floor and the band circulated 1.4 times the lens's recharge at
/// rest; with 1.002, 0.23 times (tests/sea.rs).
pub const LATTICE_FACTOR_CAPPED: f64 = 1.002;

/// The band's lattice factor c: the case's, or by default the one measured for the pressure
/// gradient the band's porous medium takes (the capped repulsion or eq 29).
pub fn lattice_factor(scene: &Scene, sea: &Sea) -> f64 {
    sea.lattice_factor
        .unwrap_or(if scene.params.repulsion_cap.is_finite() {
            LATTICE_FACTOR_CAPPED
        } else {
            LATTICE_FACTOR_SYMMETRIC
        })
}

/// Band particles with a kernel sum below this are surface particles, left out.
pub const SURFACE_KSUM: f64 = 0.98;

/// A sea face of ghosts' rows of height sy (src/cpu/sea_face.rs, shaders/sea.wgsl).
pub fn face_rows(p: &Params, sy: f64) -> usize {
    ((p.domain_max[1] - p.domain_min[1]) / sy).floor().max(0.0) as usize
}

/// A site of a sea face's rows takes sea water only where no particle lies within this
/// many lattice spacings: nearer a particle the site is no gap, and the sea water would be
/// put on top of it. (A gap of one missing particle leaves its site a spacing from the
/// nearest; the row's account, not this, decides how much enters.)
pub const FACE_MIN_GAP: f64 = 0.5;
