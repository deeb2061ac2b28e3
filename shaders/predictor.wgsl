// Predictor (eq 17-19; src/cpu/predictor.rs): u* from the Morris viscous term, gravity,
// drag (explicit or consistent semi-implicit) and the wall force; x* = x + dt u*/eps; and
// eps*, 1/kappa*, h* at x*. Inflow particles move with their zone.

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let i = index(wid, nwg, lid);
    if (i >= atomicLoad(&state[S_N_LIVE]) || done()) {
        return;
    }
    let dt = dt_now();
    let pi = dst[i];
    var w: Work;
    if (pi.kind == FLUID) {
        let umax = bitcast<f32>(atomicLoad(&state[S_UMAX]));
        let v_l = max(umax * umax, P.lj_floor);
        let mu_i = viscosity(pi.c);
        var visc = vec2<f32>(0.0, 0.0);
        let imgs = make_images(pi.pos, pi.h + P.h_max);
        for (var k = 0u; k < imgs.n; k = k + 1u) {
            let im = imgs.m[k];
            let ident = is_identity(im);
            let b = block(img_point(im, pi.pos));
            for (var row = 0u; row < b.rows; row = row + 1u) {
                for (var j = b.lo[row]; j < b.hi[row]; j = j + 1u) {
                    if (ident && j == i) {
                        continue;
                    }
                    let pj = dst[j];
                    let d = pi.pos - img_point(im, pj.pos);
                    let hij = 0.5 * (pi.h + pj.h);
                    let r2 = dot(d, d);
                    if (r2 >= 4.0 * hij * hij) {
                        continue;
                    }
                    let r = sqrt(r2);
                    if (r < 1e-9 * hij) {
                        continue;
                    }
                    let mu_j = viscosity(pj.c);
                    let eta2 = 1e-6 * hij * hij;
                    let rs = pi.rho + pj.rho;
                    let coef = 4.0 * pj.m * (mu_i + mu_j) * r * dw_dr(r, hij) / (pj.eps * rs * rs * (r2 + eta2));
                    let uj = im.visc_sign * pj.vel;
                    visc = visc + coef * (pi.vel - uj);
                }
            }
        }
        let eps = pi.eps;
        let a_wall = lennard_jones(pi.pos, v_l);
        let lambda = eps * mu_i * pi.invk / pi.rho;
        let f = visc + eps * (P.gravity + a_wall);
        if (P.drag_semi != 0u) {
            let s = 1.0 / (1.0 + dt * lambda);
            w.us = s * (pi.vel + dt * f);
            w.s = s;
        } else {
            w.us = pi.vel + dt * (f - lambda * pi.vel);
            w.s = 1.0;
        }
        w.xs = pi.pos + dt * w.us / eps;
    } else {
        let z = zones[pi.zone];
        w.us = z.v;
        w.s = 1.0;
        w.xs = pi.pos + dt * z.v / pi.eps;
    }
    let loc = material_at(w.xs);
    w.eps_s = loc.eps;
    w.invk_s = loc.invk;
    w.h_s = h_of(loc.eps);
    w.gfull_s = loc.g_full_h2;
    w.div = 0.0;
    w.a_diag = 0.0;
    w.ksum = 0.0;
    work[i] = w;
}
