//! A sea boundary (README: the sea boundary). The sea's side of the domain is an ordinary
//! wall (virtual and ghost particles). The fluid particles of a band along it, at most
//! `band_width_h` smoothing lengths from the wall and not at the surface (kernel sum at least
//! 0.95), exchange water with the sea through a source term of the pressure equation:
//!
//!   Gamma_i = q_i / band width,  q_i = K_i (h_i - sl) / L_c,
//!   h_i = sl + (p_i - c rho_s g (sl - y_i)) / (c rho_i g),
//!
//! linear in p_i, so the Jacobi sweeps take it implicitly, and the exchange is booked from
//! the final pressure.
//!
//! h_i the particle's head against the sea's hydrostatic pressure at its depth (c the factor
//! by which the SPH gradient reads hydrostatic pressure), K_i the conductivity of its medium,
//! L_c `exchange_length_spacings` lattice spacings. Gamma > 0 drains the aquifer.
//!
//! `exchange` turns the exchanged volume into particles, after the correction: when the
//! integral of the outflow is a particle's volume ahead of what has been deleted, the band
//! particle with the largest accumulated outflow among the top three rows of the band
//! leaves (the globally largest leaves holes that the free surface reads as air; the
//! topmost draws the surface down at the wall); when the inflow is a particle ahead of what
//! has been inserted, a sea-water particle enters at the free lattice site next to the wall
//! nearest the band particle with the most accumulated inflow.

use super::Work;
use crate::case::{Sea, Side};
use crate::scene::{Scene, DEAD, FLUID};

/// Band particles with a kernel sum below this are surface particles, left out.
pub const SURFACE_KSUM: f64 = 0.95;
/// At most this many deletions and insertions per step.
const MAX_PER_STEP: usize = 4;

/// Distance of x from the sea's wall.
fn from_wall(scene: &Scene, sea: &Sea, x: f64) -> f64 {
    match sea.side {
        Side::Left => x - scene.params.domain_min[0],
        Side::Right => scene.params.domain_max[0] - x,
    }
}

/// Hydraulic conductivity of particle i's medium from its drag coefficient 1/kappa, with
/// the fresh water's mu and rho (0 in open water).
fn conductivity(scene: &Scene, inv_kappa: f64) -> f64 {
    let p = &scene.params;
    if inv_kappa > 0.0 {
        p.rho_fresh * p.g_abs / (p.mu_fresh * inv_kappa)
    } else {
        0.0
    }
}

/// The sea term of particle i as Gamma_i = alpha (p_i - p_sea): (alpha, p_sea), at its
/// predicted position; (0, 0) outside the band. The Jacobi sweeps take it implicitly (with
/// Gamma from the pressure at the start of the step, its gain K / (L_c band c rho g dt a_i)
/// is far above 1 and the band's pressure rings from step to step).
pub fn coefficients(scene: &Scene, sea: &Sea, w: &Work, i: usize, ksum: f64) -> (f64, f64) {
    let pt = &scene.particles;
    let band = sea.band_width_h * w.h_s[i];
    if pt.kind[i] != FLUID || ksum < SURFACE_KSUM || from_wall(scene, sea, w.xs[i]) >= band {
        return (0.0, 0.0);
    }
    let k = conductivity(scene, w.invk_s[i]);
    if k <= 0.0 {
        return (0.0, 0.0);
    }
    let p = &scene.params;
    let c = sea.lattice_factor;
    let sl = sea.level_m;
    // h_i - sl = (p_i - c rho_s g (sl - y_i)) / (c rho_i g), q = K (h_i - sl) / L_c
    let spacing = p.dx / w.eps_s[i].sqrt();
    let alpha = k / (sea.exchange_length_spacings * spacing * band * c * pt.rho[i] * p.g_abs);
    let p_sea = c * p.density(sea.salinity) * p.g_abs * (sl - w.ys[i]);
    (alpha, p_sea)
}

/// Deletes and inserts particles for the volume the band exchanged in this step.
pub fn exchange(scene: &mut Scene, w: &Work, dt: f64) {
    let Some(sea) = scene.case.sea else { return };
    let n = scene.particles.len();
    // accumulate, and find the band
    let mut band = Vec::new();
    for i in 0..n {
        if scene.particles.kind[i] != FLUID {
            continue;
        }
        let q = w.sea_q.get(i).copied().unwrap_or(0.0);
        if q != 0.0 {
            scene.particles.sea_acc[i] += q * dt;
            if q > 0.0 {
                scene.sea.int_out += q * dt;
            } else {
                scene.sea.int_in -= q * dt;
            }
            band.push(i);
        } else {
            scene.particles.sea_acc[i] = 0.0;
        }
    }
    if band.is_empty() {
        return;
    }
    // outflow: among the top three rows of the band, the largest accumulated outflow
    for _ in 0..MAX_PER_STEP {
        let pt = &scene.particles;
        let top = band
            .iter()
            .filter(|&&i| pt.kind[i] == FLUID)
            .map(|&i| pt.y[i])
            .fold(f64::NEG_INFINITY, f64::max);
        let pick = band
            .iter()
            .copied()
            .filter(|&i| {
                let s = scene.params.dx / pt.eps[i].sqrt();
                pt.kind[i] == FLUID && pt.y[i] >= top - 2.5 * s && pt.sea_acc[i] > 0.0
            })
            .max_by(|&a, &b| {
                pt.sea_acc[a]
                    .total_cmp(&pt.sea_acc[b])
                    .then(pt.id[b].cmp(&pt.id[a]))
            });
        let Some(j) = pick else { break };
        if scene.sea.int_out - scene.sea.deleted < pt.vp[j] {
            break;
        }
        let pt = &mut scene.particles;
        scene.sea.deleted += pt.vp[j];
        scene.sea.salt_out += pt.vp[j] * pt.c[j];
        scene.sea.deleted_count += 1;
        pt.kind[j] = DEAD;
    }
    // inflow: a sea-water particle at the free site next to the wall nearest the band
    // particle with the most accumulated inflow
    for _ in 0..MAX_PER_STEP {
        let pt = &scene.particles;
        let pick = band
            .iter()
            .copied()
            .filter(|&i| pt.kind[i] == FLUID && pt.sea_acc[i] < 0.0)
            .min_by(|&a, &b| {
                pt.sea_acc[a]
                    .total_cmp(&pt.sea_acc[b])
                    .then(pt.id[a].cmp(&pt.id[b]))
            });
        let Some(j) = pick else { break };
        let loc = scene.materials.at([pt.x[j], pt.y[j]]);
        let [sx, sy] = scene.materials.lattice_at([pt.x[j], pt.y[j]]);
        let vp = sx * sy * loc.eps;
        if scene.sea.int_in - scene.sea.inserted < vp {
            break;
        }
        let p = &scene.params;
        let x = match sea.side {
            Side::Left => p.domain_min[0] + 0.5 * sx,
            Side::Right => p.domain_max[0] - 0.5 * sx,
        };
        // lattice rows from the floor, nearest to the particle first, below sea level
        let row0 = ((pt.y[j] - p.domain_min[1]) / sy - 0.5).round();
        let free = |y: f64| {
            (0..pt.len())
                .all(|k| pt.kind[k] == DEAD || (pt.x[k] - x).hypot(pt.y[k] - y) >= 0.5 * sx.min(sy))
        };
        let mut site = None;
        for d in 0..6i64 {
            for r in [row0 + d as f64, row0 - d as f64] {
                let y = p.domain_min[1] + (r + 0.5) * sy;
                if r >= 0.0 && y < sea.level_m && free(y) {
                    site = Some(y);
                    break;
                }
            }
            if site.is_some() {
                break;
            }
        }
        let Some(y) = site else { break };
        let c = sea.salinity;
        let rho = p.density(c);
        let pressure = sea.lattice_factor * p.density(sea.salinity) * p.g_abs * (sea.level_m - y);
        let id = scene.next_id;
        scene.next_id += 1;
        let pt = &mut scene.particles;
        pt.sea_acc[j] += vp;
        pt.push(x, y, [0.0, 0.0], pressure, c, rho, vp, FLUID, 0, id);
        let k = pt.len() - 1;
        let at = scene.materials.at([x, y]);
        pt.eps[k] = at.eps;
        pt.inv_kappa[k] = at.inv_kappa;
        pt.h[k] = scene.materials.h(at.eps);
        scene.sea.inserted += vp;
        scene.sea.salt_in += vp * c;
        scene.sea.inserted_count += 1;
    }
}
