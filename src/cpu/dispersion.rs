//! Salinity transport (eq 31-34) with the diagonal anisotropic dispersion tensor, then
//! density and mass from salinity (eq 35-36). At x^{n+1}, with u^{n+1}; ghosts carry their
//! particle's salinity (no flux through walls); inflow particles are sources of their zone's
//! salinity and are not changed.
//!
//! D_e = D_m eps^(4/3); D_kk = D_e + d_t |u| + (d_l - d_t) u_k^2 / |u| (u the Darcy
//! velocity); the pair takes the mean of both particles' D_kk and, by default, the tensor
//! form 4 e.D.e - tr D (Espanol and Revenga 2003), exact for a diagonal tensor; the
//! paper's direction-weighted harmonic form (`numerics.dispersion_form`) measured 19 % low
//! along the flow and 15 % high across it at an anisotropy of 2.5.
//! Pair weight: the paper's m_j/(eps_j rho_j) conserves sum V C; the conservative
//! m_j/(rho_j (eps_i + eps_j)/2) conserves the salt content sum Vp C exactly.

use super::At;
use crate::case::{DispersionForm, SaltWeight};
use crate::cpu::neighbours::{for_candidates, Candidates};
use crate::scene::{Scene, FLUID, INFLOW};

/// Diagonal dispersion coefficients (D_11, D_22) of a particle.
#[inline]
pub fn coefficients(dm: f64, eps: f64, disp: [f64; 2], u: [f64; 2]) -> [f64; 2] {
    let de = dm * eps.powf(4.0 / 3.0);
    let speed = u[0].hypot(u[1]);
    if speed <= 0.0 {
        return [de, de];
    }
    let (dl, dt) = (disp[0], disp[1]);
    [
        de + dt * speed + (dl - dt) * u[0] * u[0] / speed,
        de + dt * speed + (dl - dt) * u[1] * u[1] / speed,
    ]
}

/// The pair's dispersion coefficient (the factor of (x . grad W)/r^2 (C_i - C_j) V_j):
/// `Tensor`: a e.D.e - b tr D with the lattice calibration (a, b) (4 and 1 in the continuum,
/// where it is exact for a diagonal tensor), clamped at 0; `Harmonic`: the paper's
/// 2 (e_1^2/D_11 + e_2^2/D_22)^-1.
#[inline]
pub fn pair_coefficient(
    form: DispersionForm,
    ab: [f64; 2],
    e1: f64,
    e2: f64,
    d11: f64,
    d22: f64,
) -> f64 {
    match form {
        DispersionForm::Tensor => {
            (ab[0] * (e1 * e1 * d11 + e2 * e2 * d22) - ab[1] * (d11 + d22)).max(0.0)
        }
        DispersionForm::Harmonic => {
            let den = e1 * e1 * d22 + e2 * e2 * d11;
            if den > 0.0 {
                2.0 * d11 * d22 / den
            } else {
                0.0
            }
        }
    }
}

pub fn run(scene: &mut Scene, cand: &Candidates, dt: f64) {
    let n = scene.particles.len();
    let dcdt = {
        let pt = &scene.particles;
        let prm = &scene.params;
        let local: Vec<_> = (0..n)
            .map(|i| scene.materials.at([pt.x[i], pt.y[i]]))
            .collect();
        let d: Vec<[f64; 2]> = (0..n)
            .map(|i| {
                coefficients(
                    prm.molecular_diffusion,
                    pt.eps[i],
                    local[i].disp,
                    [pt.ux[i], pt.uy[i]],
                )
            })
            .collect();
        let at = At {
            x: &pt.x,
            y: &pt.y,
            h: &pt.h,
            fall: None,
            g_scale: None,
        };
        super::par_map(n, |i| {
            if pt.kind[i] != FLUID {
                return 0.0;
            }
            let mut sum = 0.0;
            for_candidates(prm, cand, i, at, |nb| {
                let j = nb.j;
                // no salt crosses an inflow zone's face but with its particles: the zone's
                // water would otherwise take the fluid's salt by diffusion, and nothing
                // books it (Henry's zone took 0.0126 m^2 in its first 1 800 s, a tenth of
                // what the outflow carried)
                if pt.kind[j] == INFLOW {
                    return;
                }
                let d11 = 0.5 * (d[i][0] + d[j][0]);
                let d22 = 0.5 * (d[i][1] + d[j][1]);
                let (e1, e2) = (nb.dx / nb.r, nb.dy / nb.r);
                let ab = [
                    0.5 * (local[i].disp_ab[0] + local[j].disp_ab[0]),
                    0.5 * (local[i].disp_ab[1] + local[j].disp_ab[1]),
                ];
                let dd = pair_coefficient(prm.dispersion_form, ab, e1, e2, d11, d22);
                if dd <= 0.0 {
                    return;
                }
                let w = match prm.salt_weight {
                    SaltWeight::Paper => pt.m[j] / (pt.eps[j] * pt.rho[j]),
                    SaltWeight::Conservative => {
                        pt.m[j] / (pt.rho[j] * 0.5 * (pt.eps[i] + pt.eps[j]))
                    }
                };
                let r = nb.r;
                sum += w * dd * r * prm.kernel.dw_dr(r, nb.hij)
                    / (r * r + crate::kernel::ETA2 * nb.hij * nb.hij)
                    * (pt.c[i] - pt.c[j]);
            });
            sum
        })
    };
    let prm = scene.params.clone();
    let pt = &mut scene.particles;
    for i in 0..n {
        if pt.kind[i] != FLUID {
            continue;
        }
        pt.c[i] += dt * dcdt[i];
        pt.rho[i] = prm.density(pt.c[i]);
        pt.m[i] = pt.rho[i] * pt.vp[i];
    }
}
