//! Explicit Jacobi pressure update (eq 28): p_i = (sum_j a_ij p_j - B_i) / a_i with
//! a_ij = -A_ij > 0, B_i = (div_i + Gamma_i) / dt, repeated `pressure_sweeps` times with the same B.
//! With a threshold, particles whose kernel sum is below it are free-surface particles at
//! p = 0 (the paper). Inflow particles keep the pressure their zone prescribes. With
//! numerics.negative_pressure = clamp, each sweep's pressure is floored at 0. Under a
//! hydrostatic reference (`scene::Reference`) the sweeps take p' = p - p_ref at x*.

use super::Work;
use crate::case::FreeSurface;
use crate::scene::{Scene, FLUID};

pub fn run(scene: &mut Scene, w: &mut Work, dt: f64) {
    let n = scene.particles.len();
    let floor = if scene.params.clamp_negative {
        0.0
    } else {
        f64::NEG_INFINITY
    };
    reference_pressures(scene, w);
    for _ in 0..scene.params.sweeps {
        sweep(scene, w, dt);
        let pt = &mut scene.particles;
        for i in 0..n {
            if pt.kind[i] == FLUID {
                pt.p[i] = w.p_next[i].max(floor);
            }
        }
    }
}

/// One Jacobi sweep into w.p_next from scene.particles.p.
pub fn sweep(scene: &Scene, w: &mut Work, dt: f64) {
    let pt = &scene.particles;
    let prm = &scene.params;
    let wr: &Work = w;
    let p_next = super::par_map_light(pt.len(), |i| {
        let w = wr;
        if pt.kind[i] != FLUID {
            return pt.p[i];
        }
        if let FreeSurface::Threshold(t) = prm.free_surface {
            if w.ksum[i] < t {
                return 0.0;
            }
        }
        let mut sum = 0.0;
        for nb in w.pairs_of(i) {
            let j = nb.j as usize;
            sum += nb.a * nb.pressure(w.reduced(pt.p[j], j), pt.rho[j]);
        }
        let b = (w.div[i] + w.gamma[i]) / dt;
        // a sea band's Gamma = alpha (p_i - p_sea), taken implicitly: only its net part
        // (the last step's fraction of the inflow or the outflow that was not a swap), the
        // part the exchange realises as volume
        let ps = w.sea_p[i];
        let part = if pt.p[i] < ps {
            scene.state.sea.ppe_in
        } else {
            scene.state.sea.ppe_out
        };
        let al = part * w.sea_alpha[i] / dt;
        let p = if w.a_diag[i] + al > 0.0 {
            (sum - b + al * ps) / (w.a_diag[i] + al)
        } else {
            0.0
        };
        match w.p_ref.get(i) {
            Some(&r) => p + r,
            None => p,
        }
    });
    w.p_next = p_next;
}

/// The hydrostatic reference's pressure at each particle's predicted position, once a
/// step for the sweeps and the correction (`Work::p_ref`; empty without a reference).
fn reference_pressures(scene: &Scene, w: &mut Work) {
    w.p_ref.clear();
    if let Some(r) = scene.params.reference {
        let g = scene.params.gravity;
        let n = scene.particles.len();
        w.p_ref.extend((0..n).map(|j| r.p(g, w.xs[j], w.ys[j])));
    }
}
