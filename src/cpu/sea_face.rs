//! The exchange of a sea face of ghosts (`sea.face = ghosts`; docs/method.md, "The sea
//! face of ghosts"). The ghosts across the face carry the sea's hydrostatic pressure
//! (`search::pair`), so the face holds the sea's head, and the water passes through it
//! both ways as whole particles:
//! - a fluid particle past the face leaves, with its salt;
//! - each row of the face books the sea water that flows in through it, the Darcy flux
//!   from the face at the sea's pressure to the row's water by the face (read from its
//!   pressure) times the row's height and the step; a particle of sea water enters at the
//!   row's emptiest site of the band's lattice whenever a particle's volume is due, at the
//!   sea's pressure and salinity.
//!
//! Volume and salt close exactly: what leaves and enters are whole particles' volumes and
//! salts, booked in the sea's budget (int_out = deleted, int_in = inserted, held = 0).

use crate::case::{Sea, Side};
use crate::scene::{Reference, Scene, DEAD, FLUID};
use crate::sea::{face_rows, from_face, insertion_lattice, inside_face, FACE_MIN_GAP};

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

/// Sea water enters by the rows of the face, as through a head boundary. Row k's account
/// (`RunState::face_due`) gains dt sy q_k, with q_k = (kappa / mu) (0 - p'_k) / d_k the
/// Darcy flux from the face, at the sea's pressure, to the row's fluid within the band
/// (`sea.band_width_h` h deep, the kernel support by default): p'_k its mean pressure
/// against the sea's hydrostatic one, d_k its mean distance from the face, kappa / mu its
/// mean mobility. A particle's volume enters at the row's emptiest site whenever the
/// account holds one. The account does not fall under minus a particle's volume: where the
/// water flows out it stays there, so that jitter does not let the sea in. A row with no
/// fluid in the band at all takes a particle.
///
/// The flux is read from the pressure, not from the velocity of the water by the face:
/// where the aquifer draws sea water in, the water by the face stands under the sea's
/// pressure before it moves, and in Henry's problem the last particles of the lower face
/// stood 4-8 cm inside the face at -30 to -40 Pa, too far from the face's ghosts to be
/// drawn out to it, and no sea water came in (docs/notebook/2026-12-25-henry-loosened-aquifer.md).
/// Before the account, every hole of the band took sea water: where the water flows out, a
/// site its particle had just left took sea water that went straight out again.
fn enter(scene: &mut Scene, sea: &Sea, dt: f64) {
    let Some(r) = scene.params.reference else {
        return;
    };
    let (sx, sy, vp, columns) = insertion_lattice(scene, sea);
    let rows = face_rows(&scene.params, sy);
    let flux = row_fluxes(scene, sea, r, sx * columns as f64, sy, rows);
    let due = &mut scene.state.face_due;
    due.resize(rows, 0.0);
    for k in 0..rows {
        due[k] = match flux[k] {
            None => due[k].max(vp),
            Some(q) => (due[k] + dt * sy * q).max(-vp),
        };
    }
    for k in 0..rows {
        if scene.state.face_due[k] < vp {
            continue;
        }
        let y = scene.params.domain_min[1] + (k as f64 + 0.5) * sy;
        if let Some(x) = emptiest_site(scene, sea, columns, sx, y, sx.min(sy)) {
            insert(scene, sea, r, [x, y], vp);
            scene.state.face_due[k] -= vp;
        }
    }
}

/// Each row's Darcy flux into the aquifer from the face (m/s; see `enter`), None for a row
/// with no fluid within `depth` of the face.
fn row_fluxes(
    scene: &Scene,
    sea: &Sea,
    r: Reference,
    depth: f64,
    sy: f64,
    rows: usize,
) -> Vec<Option<f64>> {
    let p = &scene.params;
    let pt = &scene.particles;
    // per row: sums of p', distance and mobility, and the count
    let mut sums = vec![(0.0, 0.0, 0.0, 0usize); rows];
    for j in 0..pt.len() {
        let d = from_face(p, sea.side, pt.x[j]);
        // (open water has no Darcy resistance to read a flux from; the face's wall column
        // is porous, `seed::check_sea_medium`)
        if pt.kind[j] != FLUID || d >= depth || pt.inv_kappa[j] <= 0.0 {
            continue;
        }
        let k = ((pt.y[j] - p.domain_min[1]) / sy).floor();
        if k >= 0.0 && (k as usize) < rows {
            let s = &mut sums[k as usize];
            s.0 += pt.p[j] - r.p(p.gravity, pt.x[j], pt.y[j]);
            s.1 += d;
            s.2 += 1.0 / (pt.inv_kappa[j] * p.viscosity(pt.c[j]));
            s.3 += 1;
        }
    }
    // the distance is at least half a spacing: a particle on the face reads no gradient
    let d_min = 0.5 * sy;
    sums.iter()
        .map(|&(pp, d, mob, n)| {
            (n > 0).then(|| {
                let n = n as f64;
                -(mob / n) * (pp / n) / (d / n).max(d_min)
            })
        })
        .collect()
}

/// Of the row's sites at height y (the band's columns), the one farthest from every
/// particle, if that is at least FACE_MIN_GAP spacings s.
fn emptiest_site(scene: &Scene, sea: &Sea, columns: usize, sx: f64, y: f64, s: f64) -> Option<f64> {
    let pt = &scene.particles;
    let clearance = |x: f64| {
        (0..pt.len())
            .filter(|&j| pt.kind[j] != DEAD)
            .map(|j| (pt.x[j] - x).hypot(pt.y[j] - y))
            .fold(f64::INFINITY, f64::min)
    };
    (0..columns)
        .map(|c| inside_face(&scene.params, sea.side, (c as f64 + 0.5) * sx))
        .map(|x| (x, clearance(x)))
        .filter(|&(_, d)| d >= FACE_MIN_GAP * s)
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(x, _)| x)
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
