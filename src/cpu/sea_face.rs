//! The exchange of a sea face of ghosts (`sea.face = ghosts`; docs/method.md, "The sea
//! face of ghosts"). The ghosts across the face carry the sea's hydrostatic pressure
//! (`search::pair`), so the face holds the sea's head, and the water passes through it
//! both ways as whole particles:
//! - a fluid particle past the face leaves, with its salt;
//! - each row of the face books the sea water that flows in through it, the inward Darcy
//!   velocity of the fluid by the face times the row's height and the step; a particle of
//!   sea water enters at the row's nearest hole (a site of the band's lattice with no
//!   particle within a spacing) whenever a particle's volume is due, at the sea's pressure
//!   and salinity.
//!
//! Volume and salt close exactly: what leaves and enters are whole particles' volumes and
//! salts, booked in the sea's budget (int_out = deleted, int_in = inserted, held = 0).

use crate::case::{Sea, Side};
use crate::scene::{Reference, Scene, DEAD, FLUID};
use crate::sea::{from_face, insertion_lattice, inside_face};

/// A site of the band's lattice with no particle within this many lattice spacings is a
/// hole (its lattice neighbours a spacing away, less a part in 1e9 for the round-off of
/// the site's position, do not fill it).
pub const HOLE: f64 = 1.0;

/// Exchanges the step's particles with the sea through the face.
pub fn exchange(scene: &mut Scene, dt: f64) {
    let Some(sea) = scene.sea_boundary else {
        return;
    };
    leave(scene, sea.side);
    enter(scene, &sea, dt);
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

/// Sea water enters by the rows of the face. Row k's account (`RunState::face_due`)
/// gains dt sy u_k, u_k the mean inward Darcy velocity of the fluid in the row within the
/// band (`sea.band_width_h` h deep, the kernel support by default), and a particle's volume
/// enters at the row's hole nearest the face whenever the account holds one. The account
/// does not fall under minus a particle's volume: where the water flows out, it stays
/// there, so that jitter does not let the sea in. A row with no fluid in the band at all
/// takes a particle at its nearest hole. Before the account, every hole of the band took
/// sea water: where the water flows out, a site its particle had just left took sea water
/// that went straight out again, and in Henry's problem, whose face carries only outflow
/// for its first 8 000 s, 16 particles of sea water had passed by 1 800 s.
fn enter(scene: &mut Scene, sea: &Sea, dt: f64) {
    let Some(r) = scene.params.reference else {
        return;
    };
    let (sx, sy, vp, columns) = insertion_lattice(scene, sea);
    let p = &scene.params;
    let rows = ((p.domain_max[1] - p.domain_min[1]) / sy).floor().max(0.0) as usize;
    let depth = columns as f64 * sx;
    let inward = (inside_face(p, sea.side, 1.0) - inside_face(p, sea.side, 0.0)).signum();
    let (mut u, mut n) = (vec![0.0; rows], vec![0usize; rows]);
    let pt = &scene.particles;
    for j in 0..pt.len() {
        if pt.kind[j] != FLUID || from_face(p, sea.side, pt.x[j]) >= depth {
            continue;
        }
        let k = ((pt.y[j] - p.domain_min[1]) / sy).floor();
        if k >= 0.0 && (k as usize) < rows {
            u[k as usize] += inward * pt.ux[j];
            n[k as usize] += 1;
        }
    }
    let due = &mut scene.state.face_due;
    due.resize(rows, 0.0);
    for k in 0..rows {
        due[k] = match n[k] {
            0 => due[k].max(vp),
            c => (due[k] + dt * sy * u[k] / c as f64).max(-vp),
        };
    }
    for k in 0..rows {
        if scene.state.face_due[k] < vp {
            continue;
        }
        let y = scene.params.domain_min[1] + (k as f64 + 0.5) * sy;
        let site = (0..columns)
            .map(|c| inside_face(&scene.params, sea.side, (c as f64 + 0.5) * sx))
            .find(|&x| is_hole(scene, x, y, sx.min(sy)));
        if let Some(x) = site {
            insert(scene, sea, r, [x, y], vp);
            scene.state.face_due[k] -= vp;
        }
    }
}

/// Whether no particle lies within HOLE spacings s of (x, y).
fn is_hole(scene: &Scene, x: f64, y: f64, s: f64) -> bool {
    let pt = &scene.particles;
    let reach = HOLE * s * (1.0 - 1e-9);
    !(0..pt.len()).any(|j| pt.kind[j] != DEAD && (pt.x[j] - x).hypot(pt.y[j] - y) < reach)
}

/// A particle of sea water at `at`, at the sea's pressure and salinity, booked.
fn insert(scene: &mut Scene, sea: &Sea, r: Reference, [x, y]: [f64; 2], vp: f64) {
    let p = &scene.params;
    let rho = p.density(sea.salinity);
    let pressure = r.p(p.gravity, x, y);
    let id = scene.state.next_id;
    scene.state.next_id += 1;
    let pt = &mut scene.particles;
    pt.push(
        x,
        y,
        [0.0, 0.0],
        pressure,
        sea.salinity,
        rho,
        vp,
        FLUID,
        0,
        id,
    );
    pt.take_medium(pt.len() - 1, &scene.materials);
    let s = &mut scene.state.sea;
    s.int_in += vp;
    s.salt_in += sea.salinity * vp;
    s.inserted += vp;
    s.inserted_count += 1;
}
