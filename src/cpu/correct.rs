//! Correction (eq 20, 29): u^{n+1} = u* - dt s_i eps_i* G_i, then x^{n+1} = x^n + dt/2
//! (u^n/eps^n + u^{n+1}/eps*) (eq 30), and eps, 1/kappa, h at x^{n+1}.
//!
//! G_i is eq 29, sum_j (m_j/eps_j*) (p_i/rho_i^2 + p_j/rho_j^2) grad_i W_ij*, with
//! `numerics.pressure_gradient = "symmetric"`. By default it is (1/rho_i) sum_j V_j
//! (p_j - p_i + 2 min(p_i, rho_i cap)) grad_i W_ij*: eq 29 for equal densities where p_i is
//! below the cap, and otherwise the difference form with the symmetric form's repulsive
//! part 2 p_i sum_j V_j grad W at a capped pressure. That part keeps particles apart; at
//! full pressure it also lets a compression of a fraction of a percent balance a
//! density-driven flow (the error 2 p grad(sum V W) / rho of docs/method.md): with eq 29 a
//! porous lock exchange stalled after 6 mm, with the cap at rho g dx its toes ran at 0.88
//! and 1.05 of the Darcy estimate.
//!
//! Under a hydrostatic reference (a confined aquifer's sea face of ghosts) the difference
//! form takes p' = p - p_ref, the reference's gradient being in the predictor's gravity.
//! Within two smoothing lengths of the sea's face it has no repulsive part: the face's
//! mirrored ghosts close in on a particle that flows out, and their repulsion held the
//! outflow back. There, with density relaxation on and where p'_i > 0, it takes
//! (1/rho_i) sum_j V_j p'_j grad_i W_ij: the part of the support that no particle or ghost
//! fills is the sea, at p' = 0, as the pressure equation's fill reads it. The difference
//! form read it as p'_i, and a fresh Darcy box read 5-10 Pa over Darcy's profile by the
//! face, as if the face stood 5.5 cm out to sea (Henry's outflow, at 3-5 times the box's
//! flux, 25-30 Pa). Under the sea's pressure the difference form stays: the sea form pulls
//! particles under tension together, and in Henry's problem a particle at -80 Pa by the
//! lower face closed on its neighbour and blew the run up (at 19 885 s). Without the
//! relaxation it stays too: the sea form adds p'_i grad(sum_j V_j W_ij), and in the same
//! box, packed unevenly by the face, it carried 5 % less than Darcy's flux
//! (docs/notebook/2026-12-25-henry-loosened-aquifer.md).

use super::Work;
use crate::scene::{Scene, FLUID, INFLOW};

pub fn run(scene: &mut Scene, w: &Work, dt: f64) {
    let n = scene.particles.len();
    let new_u = {
        let pt = &scene.particles;
        let prm = &scene.params;
        // per particle: m / eps*, 1 / rho, p / rho^2 (a ghost's p / rho^2 adds g_offset / rho)
        let me: Vec<f64> = (0..n).map(|j| pt.m[j] / w.eps_s[j]).collect();
        let inv_rho: Vec<f64> = (0..n).map(|j| 1.0 / pt.rho[j]).collect();
        let pr2: Vec<f64> = (0..n).map(|j| pt.p[j] * inv_rho[j] * inv_rho[j]).collect();
        let p_of = |j: usize| w.reduced(pt.p[j], j);
        super::par_map(n, |i| {
            if pt.kind[i] != FLUID {
                return (0.0, 0.0, 0.0, 0.0, false);
            }
            let pi = pr2[i];
            let (capped, p_rep, held) = repulsion(prm, pt.p[i], pt.rho[i], w, i, dt);
            // under a hydrostatic reference every particle takes the difference form
            let capped = capped || prm.reference.is_some();
            let (mut gx, mut gy) = (0.0, 0.0);
            // grad of the kernel sum, sum_j V_j grad_i W_ij (ghosts included), for the shift
            let shifting = shifts(prm.shifting, w.ksum[i]);
            let (mut cx, mut cy) = (0.0, 0.0);
            // by a sea face the support's missing part is the sea, at p' = 0, where i
            // stands over the sea's pressure and the density relaxation keeps the
            // aquifer at its lattice's packing; else i's own (the difference form)
            let q = if super::divergence::by_sea_face(prm, w, i) == Some(true) {
                if prm.density_relaxation > 0.0 {
                    p_of(i).min(0.0)
                } else {
                    p_of(i)
                }
            } else {
                p_of(i) - 2.0 * p_rep
            };
            for nb in w.pairs_of(i) {
                let (j, dx, dy, r) = (nb.j as usize, nb.dx, nb.dy, nb.r);
                let f = nb.dwdr / r;
                if shifting {
                    let vf = me[j] * inv_rho[j] * f;
                    cx += vf * dx;
                    cy += vf * dy;
                }
                let c = if capped {
                    let pj = nb.pressure(p_of(j), pt.rho[j]);
                    me[j] * inv_rho[j] * (pj - q) * inv_rho[i] * f
                } else {
                    me[j] * (pi + pr2[j] + nb.g_offset * inv_rho[j]) * f
                };
                gx += c * dx;
                gy += c * dy;
            }
            let f = dt * w.s[i] * w.eps_s[i];
            let (ux, uy) = (w.usx[i] - f * gx, w.usy[i] - f * gy);
            let (sx, sy) = if shifting {
                shift(prm.shifting, w.h_s[i], [ux, uy], w.eps_s[i], dt, [cx, cy])
            } else {
                (0.0, 0.0)
            };
            (ux, uy, sx, sy, held)
        })
    };
    scene.state.gain_capped = new_u.iter().filter(|u| u.4).count() as u64;
    let pt = &mut scene.particles;
    for i in 0..n {
        match pt.kind[i] {
            FLUID => {
                let (ux, uy, sx, sy, _) = new_u[i];
                pt.x[i] += 0.5 * dt * (pt.ux[i] / pt.eps[i] + ux / w.eps_s[i]) + sx;
                pt.y[i] += 0.5 * dt * (pt.uy[i] / pt.eps[i] + uy / w.eps_s[i]) + sy;
                pt.ux[i] = ux;
                pt.uy[i] = uy;
            }
            INFLOW => {
                pt.x[i] = w.xs[i];
                pt.y[i] = w.ys[i];
            }
            _ => continue,
        }
        pt.take_medium(i, &scene.materials);
    }
}

/// Kernel sum under which a particle counts as at the free surface and is not shifted.
pub const SHIFT_SURFACE: f64 = 0.95;

/// Whether a particle with kernel sum `ksum` is shifted at coefficient `a`: shifting is on
/// and the particle is not at the free surface (kernel sum under SHIFT_SURFACE), where
/// grad C is the surface's normal and would pull the water apart.
#[inline]
pub fn shifts(a: f64, ksum: f64) -> bool {
    a > 0.0 && ksum >= SHIFT_SURFACE
}

/// Whether particle i takes the difference form with a capped repulsion, and the
/// repulsion's pressure. The case's cap (numerics.pressure_gradient) applies where it is
/// finite (in porous media only under `auto`); in porous media the gain cap also holds the
/// repulsion's gain dt^2 s 2 (p / rho) K / h^2 at numerics.repulsion_gain_max, so that a
/// particle with p / rho above rep_stab h*^2 / (dt^2 s) takes the difference form too.
/// Below both caps the particle keeps eq 29 (or the case's form) unchanged. The third
/// value: whether the gain cap held the repulsion (it bound, and below the case's cap).
pub(crate) fn repulsion(
    prm: &crate::scene::Params,
    p: f64,
    rho: f64,
    w: &Work,
    i: usize,
    dt: f64,
) -> (bool, f64, bool) {
    let porous = w.eps_s[i] < 1.0;
    let case_cap = prm.repulsion_cap.is_finite() && (porous || !prm.cap_porous_only);
    let stab = if prm.rep_stab > 0.0 && porous {
        prm.rep_stab * w.h_s[i] * w.h_s[i] / (dt * dt * w.s[i])
    } else {
        f64::INFINITY
    };
    let cap = if case_cap {
        prm.repulsion_cap.min(stab)
    } else {
        stab
    };
    let held = p > rho * stab && !(case_cap && prm.repulsion_cap <= stab);
    (case_cap || p > rho * stab, p.min(rho * cap), held)
}

/// The particle shift -A h |u/eps| dt grad C (numerics.shifting), grad C = sum_j V_j
/// grad_i W_ij at x*, capped at 0.1 h, for a particle that `shifts`.
#[inline]
pub fn shift(a: f64, h: f64, u: [f64; 2], eps: f64, dt: f64, grad_c: [f64; 2]) -> (f64, f64) {
    let d = a * h * (u[0] * u[0] + u[1] * u[1]).sqrt() / eps * dt;
    let (sx, sy) = (-d * grad_c[0], -d * grad_c[1]);
    let len = (sx * sx + sy * sy).sqrt();
    let cap = 0.1 * h;
    if len > cap {
        (sx * cap / len, sy * cap / len)
    } else {
        (sx, sy)
    }
}
