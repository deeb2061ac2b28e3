//! The exchange of a sea face of ghosts (`sea.face = ghosts`; docs/method.md, "The sea
//! face of ghosts"). The ghosts across the face carry the sea's hydrostatic pressure
//! (`search::pair`), so the face holds the sea's head, and the water passes through it
//! both ways as whole particles:
//! - a fluid particle past the face leaves, with its salt;
//! - a site of the face's lattice (half a spacing inside the face, one per row up to the
//!   top) with no particle within a spacing is a hole, and a particle of sea water enters
//!   there at the sea's pressure and salinity.
//!
//! Volume and salt close exactly: what leaves and enters are whole particles' volumes and
//! salts, booked in the sea's budget (int_out = deleted, int_in = inserted, held = 0).

use crate::case::{Sea, Side};
use crate::scene::{Scene, DEAD, FLUID};
use crate::sea::{from_face, insertion_lattice, inside_face};

/// A face site with no particle within this many lattice spacings is a hole: under one,
/// so that a site whose particle has gone is a hole while its lattice neighbours stand a
/// spacing away (at exactly 1 the round-off of the site's position decided it).
pub const HOLE: f64 = 0.9;

/// Exchanges the step's particles with the sea through the face.
pub fn exchange(scene: &mut Scene) {
    let Some(sea) = scene.sea_boundary else {
        return;
    };
    leave(scene, sea.side);
    enter(scene, &sea);
}

/// Fluid particles past the face leave with their salt.
fn leave(scene: &mut Scene, side: Side) {
    for j in 0..scene.particles.len() {
        let pt = &scene.particles;
        if pt.kind[j] != FLUID || from_face(&scene.params, side, pt.x[j]) >= 0.0 {
            continue;
        }
        let (vp, c) = (pt.vp[j], pt.c[j]);
        let s = &mut scene.state.sea;
        s.int_out += vp;
        s.salt_out += vp * c;
        s.deleted += vp;
        s.deleted_count += 1;
        scene.particles.kind[j] = DEAD;
    }
}

/// The heights of the holes on the face's lattice: its sites (x, y) with no particle
/// within HOLE spacings.
fn holes(scene: &Scene, x: f64, sx: f64, sy: f64) -> Vec<f64> {
    let p = &scene.params;
    let pt = &scene.particles;
    let reach = HOLE * sx.min(sy);
    let near: Vec<(f64, f64)> = (0..pt.len())
        .filter(|&j| pt.kind[j] != DEAD && (pt.x[j] - x).abs() < reach)
        .map(|j| (pt.x[j], pt.y[j]))
        .collect();
    let rows = ((p.domain_max[1] - p.domain_min[1]) / sy).floor().max(0.0) as usize;
    (0..rows)
        .map(|k| p.domain_min[1] + (k as f64 + 0.5) * sy)
        .filter(|&y| near.iter().all(|&(a, b)| (a - x).hypot(b - y) >= reach))
        .collect()
}

/// Sea water enters at each hole of the face's lattice, at the sea's pressure, over the
/// band's columns (`sea.band_width_h` h deep, the kernel support by default). Where the
/// sea flows in, the aquifer's water moves away from the face: with holes sought in the
/// face's column alone, the particles put there sat at the sea's pressure with a gap
/// 5-8 cm wide behind them that the fill read as the sea (p' = 0), and in Henry's problem
/// the water along the lower face fell to C = 0.6 (0.9 with the band refilled).
fn enter(scene: &mut Scene, sea: &Sea) {
    let Some(r) = scene.params.reference else {
        return;
    };
    let (sx, sy, vp, columns) = insertion_lattice(scene, sea);
    for k in 0..columns {
        let x = inside_face(&scene.params, sea.side, (k as f64 + 0.5) * sx);
        enter_column(scene, sea, r, x, (sx, sy, vp));
    }
}

/// Sea water enters at each hole of the lattice column at x.
fn enter_column(
    scene: &mut Scene,
    sea: &Sea,
    r: crate::scene::Reference,
    x: f64,
    (sx, sy, vp): (f64, f64, f64),
) {
    let p = &scene.params;
    let rho = p.density(sea.salinity);
    let g = p.gravity;
    for y in holes(scene, x, sx, sy) {
        let id = scene.state.next_id;
        scene.state.next_id += 1;
        let pt = &mut scene.particles;
        pt.push(
            x,
            y,
            [0.0, 0.0],
            r.p(g, x, y),
            sea.salinity,
            rho,
            vp,
            FLUID,
            0,
            id,
        );
        let k = pt.len() - 1;
        let at = scene.materials.at([x, y]);
        pt.eps[k] = at.eps;
        pt.inv_kappa[k] = at.inv_kappa;
        pt.h[k] = scene.materials.h(at.eps);
        let s = &mut scene.state.sea;
        s.int_in += vp;
        s.salt_in += sea.salinity * vp;
        s.inserted += vp;
        s.inserted_count += 1;
    }
}
