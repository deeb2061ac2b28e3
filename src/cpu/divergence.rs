//! Divergence of the predicted velocity (eq 22) at x*, with free-slip ghosts; the diagonal
//! of the pressure Laplacian (eq 26, with the semi-implicit factors s_i eps_i* + s_j eps_j*);
//! the kernel sum; and the free-surface fill of the threshold-free rule.
//!
//! Threshold-free rule (a departure from the paper, docs/method.md): the part of the support
//! that is empty, measured by the geometric sum g_i = -sum_j V_j r dW/dr / (r^2 + eta^2)
//! against its full value on the lattice of the medium the particle is in, is filled with
//! the particle's own coefficient at p = 0, so missing neighbours count as air and porous
//! neighbours with weaker coefficients do not. (The full value must be the lattice's own:
//! it differs by 3 % between h = 1.2 dx and 1.15 dx, and a 3 % deficit filled at p = 0
//! leaks pressure from the interior. The kernel sum would be insensitive to the lattice,
//! but it reads the top row as 22 % empty where the geometric sum reads 32 %, and with it
//! the water expanded.)

use super::{Pair, Work};
use crate::case::FreeSurface;
use crate::cpu::neighbours::{for_candidates, Candidates};
use crate::scene::{Scene, FLUID};

/// Velocity of neighbour j (a ghost when `img` is not the identity) in the divergence. A
/// ghost mirrors (free-slip) the part of u*_j that is not the gravity increment
/// dt s_j eps_j g, and keeps that increment: the ghosts' pressure carries the hydrostatic
/// offset (see `ghost_pressure`), which removes gravity's increment at the wall, so the
/// wall must not also see it as flow into the wall.
#[inline]
pub fn ghost_velocity(
    img: &crate::cpu::walls::Image,
    ux: f64,
    uy: f64,
    f: f64,
    g: [f64; 2],
) -> (f64, f64) {
    if img.is_identity() {
        return (ux, uy);
    }
    let (wx, wy) = (f * g[0], f * g[1]);
    let (mx, my) = img.vel_free(ux - wx, uy - wy);
    (mx + wx, my + wy)
}

pub fn run(scene: &Scene, cand: &Candidates, w: &mut Work, dt: f64) {
    let n = scene.particles.len();
    let chunk = super::range_len(n);
    let mut bufs = std::mem::take(&mut w.pair_chunks);
    // per particle at x*: V = m / (eps* rho) and s eps*, which every pair reads
    let pt = &scene.particles;
    let vs: Vec<f64> = (0..n).map(|j| pt.m[j] / (w.eps_s[j] * pt.rho[j])).collect();
    let se: Vec<f64> = (0..n).map(|j| w.s[j] * w.eps_s[j]).collect();
    let (vs, se) = (&vs[..], &se[..]);
    let wr: &Work = w;
    // per range: (div, a, ksum, sea) and the neighbour span of each particle; the
    // neighbours themselves go to the range's buffer, in particle order
    let parts = super::par_ranges_with(n, chunk, &mut bufs, |range, pairs: &mut Vec<Pair>| {
        pairs.clear();
        let mut rows = Vec::with_capacity(range.len());
        for i in range {
            let before = pairs.len() as u32;
            let row = particle(scene, cand, wr, (vs, se), i, dt, pairs);
            rows.push((row, (before, pairs.len() as u32)));
        }
        rows
    });
    w.pair_chunks = bufs;
    w.chunk_len = chunk;
    w.span.clear();
    let mut i = 0;
    for rows in parts {
        for ((div, a, ksum, sea), span) in rows {
            w.span.push(span);
            w.div[i] = div;
            w.a_diag[i] = a;
            w.ksum[i] = ksum;
            (w.sea_alpha[i], w.sea_p[i]) = sea;
            i += 1;
        }
    }
}

/// Particle i's divergence, diagonal, kernel sum and sea coefficients, its neighbours
/// appended to `list`.
fn particle(
    scene: &Scene,
    cand: &Candidates,
    w: &Work,
    (vs, se): (&[f64], &[f64]),
    i: usize,
    dt: f64,
    list: &mut Vec<Pair>,
) -> (f64, f64, f64, (f64, f64)) {
    let pt = &scene.particles;
    let prm = &scene.params;
    if pt.kind[i] != FLUID {
        return (0.0, 0.0, 0.0, (0.0, 0.0));
    }
    let (mut div, mut a, mut g) = (0.0, 0.0, 0.0);
    let vi = vs[i];
    let mut ksum = vi * prm.kernel.w(0.0, w.h_s[i]);
    let sei = se[i];
    let inv_rho = 1.0 / pt.rho[i];
    let (uix, uiy) = (w.usx[i], w.usy[i]);
    let at = w.at_predicted(dt);
    for_candidates(prm, cand, i, at, |nb| {
        let (j, img, dx, dy, r, hij) = (nb.j, nb.img, nb.dx, nb.dy, nb.r, nb.hij);
        let vj = vs[j];
        let (wij, dwdr) = prm.kernel.w_and_dw_dr(r, hij);
        let gj = crate::cpu::scaled_gravity(prm.gravity, w.g_scale.get(j).copied());
        let (ujx, ujy) = ghost_velocity(img, w.usx[j], w.usy[j], dt * se[j], gj);
        div += vj * ((ujx - uix) * dx + (ujy - uiy) * dy) * dwdr / r;
        let geo = -vj * r * dwdr / (r * r + crate::kernel::ETA2 * hij * hij);
        g += geo;
        let aij = (sei + se[j]) * inv_rho * geo;
        a += aij;
        ksum += vj * wij;
        list.push(Pair {
            j: j as u32,
            g_offset: nb.g_offset,
            sea: nb.sea,
            a: aij,
            dwdr,
            r,
            dx,
            dy,
        });
    });
    // inside a sink's support the plain diagonal: the fill would read the sink's
    // compressed or emptied neighbourhood as air and push back against Gamma
    let by_face = by_sea_face(prm, w, i);
    let draws = by_face == Some(false) && prm.density_relaxation > 0.0;
    if prm.free_surface == FreeSurface::ThresholdFree && w.gamma[i] <= 0.0 && !draws {
        let g_full = w.gfull_s[i] / (w.h_s[i] * w.h_s[i]);
        a += 2.0 * sei / pt.rho[i] * (g_full - g).max(0.0);
    }
    // (a sea face of ghosts has no band)
    let sea = match &scene.sea_boundary {
        Some(sea) if prm.sea_wall.is_none() => {
            crate::cpu::sea::coefficients(scene, sea, w, i, ksum, dt)
        }
        _ => (0.0, 0.0),
    };
    // density relaxation, in porous media: expand where packed denser than the lattice,
    // and in a confined aquifer with a sea face, away from the face, also draw together
    // where packed looser (`draws`, in place of the fill), so that the aquifer draws the
    // water it lacks from the sea; not by the face, where the support's missing part is
    // the sea (the fill's) and the face's mirrored ghosts, as close to a particle as it is
    // to the face, read packing that is not there
    let relax = prm.density_relaxation > 0.0 && w.eps_s[i] < 1.0;
    if relax && by_face != Some(true) {
        let excess = ksum - 1.0;
        let excess = if draws { excess } else { excess.max(0.0) };
        div -= prm.density_relaxation * excess / dt;
    } else if relax {
        // by the face, only packing denser than the face's mirrored ghosts can read: the
        // face's ghost adds at most Vs (W(0) - W(s)) over the lattice neighbour it stands
        // for (its particle on the face; s the lattice spacing, Vs = s^2), and at the floor
        // or the top its corner ghost as much again (together Vs (W(0) - W(sqrt 2 s)), under
        // twice that). Without this, the water by the face's floor had nothing to keep it
        // from clumping: at 10 cm spacing 15 particles gathered in a spacing's room at
        // -140 Pa against the sea, the face let sea water in after them, and the run blew
        // up. With once the ghost's, the 5-6.25 cm runs' wedges lay 2 cm further from the
        // reference; with five times, the 7.5 cm half inflow blew up again
        // (docs/notebook/2026-12-25-henry-face-clumping.md)
        let s = vi.sqrt();
        let slack = 2.0 * vi * (prm.kernel.w(0.0, w.h_s[i]) - prm.kernel.w(s, w.h_s[i]));
        div -= prm.density_relaxation * (ksum - 1.0 - slack).max(0.0) / dt;
    }
    (div, a, ksum, sea)
}

/// Under a sea face of ghosts, whether particle i's support (at x*) reaches the face; None
/// without a face. Missing support is the sea there, at the sea's pressure, and the fill
/// reads it so; away from the face a confined aquifer has no free surface, and missing
/// support is water packed looser than the lattice, which the density relaxation, where
/// the case has it, draws together instead (read as the sea's pressure, it held the floor
/// of Henry's aquifer near the sea's and no sea water came in:
/// docs/notebook/2026-12-25-henry-loosened-aquifer.md). Without the relaxation the fill
/// stays: with neither, a fresh Darcy box carried 9 % less than Darcy's flux. The
/// correction reads the same strip (`correct`).
#[inline]
pub(crate) fn by_sea_face(prm: &crate::scene::Params, w: &Work, i: usize) -> Option<bool> {
    prm.sea_wall
        .map(|sw| (w.xs[i] - sw.x).abs() < 2.0 * w.h_s[i])
}
