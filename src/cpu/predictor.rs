//! Predictor (eq 17-19): u* = u^n + dt [visc + eps (g - mu/(rho kappa) u) + eps a_wall],
//! with the viscous term in the Morris form (docs/method.md: the printed eq 18 is 4x small),
//! and drag explicit (the paper) or consistent semi-implicit (s_i = 1/(1 + dt lambda_i)).
//! Then x* = x^n + dt u*/eps^n, and eps*, 1/kappa*, h* at x*. Inflow particles move with
//! their zone's velocity.

use super::walls::{capped_wall_kick, lennard_jones};
use super::{At, Work};
use crate::case::Drag;
use crate::cpu::neighbours::{for_candidates, Candidates};
use crate::scene::{Scene, FLUID, INFLOW};

/// V_L of the Lennard-Jones force: the square of the largest intrinsic speed, floored
/// (as the GPU's predictor squares its largest speed).
pub fn wall_strength(scene: &Scene) -> f64 {
    let u = super::timestep::max_speed(scene);
    (u * u).max(scene.params.lj_floor)
}

/// The predictor for every particle: u*, the drag factor s and x*, with the medium at x*.
pub fn run(scene: &Scene, cand: &Candidates, w: &mut Work, dt: f64) {
    let pt = &scene.particles;
    let prm = &scene.params;
    let v_l = wall_strength(scene);
    let n = pt.len();
    // per particle: viscosity and 4 m / eps, which every pair reads
    let mu: Vec<f64> = (0..n).map(|j| prm.viscosity(pt.c[j])).collect();
    let me4: Vec<f64> = (0..n).map(|j| 4.0 * pt.m[j] / pt.eps[j]).collect();
    // under a hydrostatic reference each particle falls with g (1 - rho_ref / rho)
    w.g_scale.clear();
    if let Some(r) = prm.reference {
        w.g_scale.extend(pt.rho.iter().map(|&rho| r.g_scale(rho)));
    }
    let g_scale = &w.g_scale;
    let out = super::par_map(n, |i| {
        let mut r = match pt.kind[i] {
            FLUID => {
                let g = super::scaled_gravity(prm.gravity, g_scale.get(i).copied());
                fluid(scene, cand, (&mu, &me4), (v_l, g), i, dt)
            }
            INFLOW => {
                let z = &scene.zones[pt.zone[i] as usize];
                Predicted {
                    u: z.v,
                    s: 1.0,
                    x: [
                        pt.x[i] + dt * z.v[0] / pt.eps[i],
                        pt.y[i] + dt * z.v[1] / pt.eps[i],
                    ],
                    local: None,
                }
            }
            _ => Predicted::default(),
        };
        r.local = Some(scene.materials.at(r.x));
        r
    });
    for (i, r) in out.into_iter().enumerate() {
        let loc = r.local.expect("every particle gets its material");
        w.usx[i] = r.u[0];
        w.usy[i] = r.u[1];
        w.s[i] = r.s;
        w.xs[i] = r.x[0];
        w.ys[i] = r.x[1];
        w.eps_s[i] = loc.eps;
        w.invk_s[i] = loc.inv_kappa;
        w.h_s[i] = scene.materials.h(loc.eps);
        w.gfull_s[i] = loc.g_full_h2;
    }
}

/// Fluid particle i's u*, s and x* (its medium still to find): the viscous sum, gravity
/// and drag, and the wall's kick capped on the step without it. `mu` and `me4` are every
/// particle's viscosity and 4 m / eps, v_l the wall's strength, gravity the particle's
/// (reduced under a hydrostatic reference).
fn fluid(
    scene: &Scene,
    cand: &Candidates,
    (mu, me4): (&[f64], &[f64]),
    (v_l, gravity): (f64, [f64; 2]),
    i: usize,
    dt: f64,
) -> Predicted {
    let pt = &scene.particles;
    let prm = &scene.params;
    let mu_i = mu[i];
    let (vx, vy) = viscous(scene, cand, mu, me4, i);
    let eps = pt.eps[i];
    let lambda = eps * mu_i * pt.inv_kappa[i] / pt.rho[i];
    // u* and the drag factor s with the wall's acceleration (ax, ay)
    let step = |ax: f64, ay: f64| {
        let fx = vx + eps * (gravity[0] + ax);
        let fy = vy + eps * (gravity[1] + ay);
        match prm.drag {
            Drag::Explicit => (
                pt.ux[i] + dt * (fx - lambda * pt.ux[i]),
                pt.uy[i] + dt * (fy - lambda * pt.uy[i]),
                1.0,
            ),
            Drag::SemiImplicit => {
                let s = 1.0 / (1.0 + dt * lambda);
                (s * (pt.ux[i] + dt * fx), s * (pt.uy[i] + dt * fy), s)
            }
        }
    };
    // the intrinsic velocity the step would give without the wall; the wall
    // adds s dt a to it
    let (u0x, u0y, s) = step(0.0, 0.0);
    let (ax, ay) = capped_wall_kick(
        prm,
        lennard_jones(prm, pt.x[i], pt.y[i], v_l),
        (u0x / eps, u0y / eps),
        s * dt,
    );
    let (ux, uy, s) = step(ax, ay);
    Predicted {
        u: [ux, uy],
        s,
        x: [pt.x[i] + dt * ux / eps, pt.y[i] + dt * uy / eps],
        local: None,
    }
}

/// The viscous term of fluid particle i (Morris form) over its neighbours at x^n.
fn viscous(scene: &Scene, cand: &Candidates, mu: &[f64], me4: &[f64], i: usize) -> (f64, f64) {
    let pt = &scene.particles;
    let prm = &scene.params;
    let mu_i = mu[i];
    let (mut vx, mut vy) = (0.0, 0.0);
    let at = At {
        x: &pt.x,
        y: &pt.y,
        h: &pt.h,
        fall: None,
        g_scale: None,
    };
    for_candidates(prm, cand, i, at, |nb| {
        let (j, r, hij) = (nb.j, nb.r, nb.hij);
        let eta2 = crate::kernel::ETA2 * hij * hij;
        let rs = pt.rho[i] + pt.rho[j];
        // x_ij . grad W = r dW/dr
        let coef =
            me4[j] * (mu_i + mu[j]) * r * prm.kernel.dw_dr(r, hij) / (rs * rs * (r * r + eta2));
        let (ujx, ujy) = nb.img.vel_visc(pt.ux[j], pt.uy[j]);
        vx += coef * (pt.ux[i] - ujx);
        vy += coef * (pt.uy[i] - ujy);
    });
    (vx, vy)
}

/// One particle's predicted state.
#[derive(Clone, Default)]
struct Predicted {
    u: [f64; 2],
    s: f64,
    x: [f64; 2],
    local: Option<crate::material::Local>,
}
