// Predictor (eq 17-19; src/cpu/predictor.rs): u* from the Morris viscous term, gravity,
// drag (explicit or consistent semi-implicit) and the wall force; x* = x + dt u*/eps; and
// eps*, 1/kappa*, h* at x*. Inflow particles move with their zone.

// u* from u^n and the force f (per unit mass, drag aside) with the drag lambda, explicit
// or consistent semi-implicit, and the drag factor s: (u*, s)
fn step_velocity(u: vec2<f32>, f: vec2<f32>, lambda: f32, dt: f32) -> vec3<f32> {
    if (P.drag_semi != 0u) {
        let s = 1.0 / (1.0 + dt * lambda);
        return vec3<f32>(s * (u + dt * f), s);
    }
    return vec3<f32>(u + dt * (f - lambda * u), 1.0);
}

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let i = index(wid, nwg, lid);
    if (!stepping(i)) {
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
        let cnt = nbr_count[i];
        for (var sl = 0u; sl < cnt; sl = sl + 1u) {
            let s = slot_at_positions(i, sl, pi.pos, pi.h);
            let pr = s.pr;
            if (!pr.ok) {
                continue;
            }
            let j = s.j;
            let uj = s.visc_sign * dst[j].vel;
            let mu_j = viscosity(dst[j].c);
            let eta2 = ETA2 * pr.hij * pr.hij;
            let rs = pi.rho + dst[j].rho;
            let coef = 4.0 * dst[j].m * (mu_i + mu_j) * pr.r * dw_dr(pr.r, pr.hij) / (dst[j].eps * rs * rs * (pr.r2 + eta2));
            visc = visc + coef * (pi.vel - uj);
        }
        let eps = pi.eps;
        let lambda = eps * mu_i * pi.invk / pi.rho;
        // the step without the wall: the intrinsic velocity it would give, and the drag
        // factor s (1 with explicit drag) on the wall's kick (src/cpu/predictor.rs)
        // under the hydrostatic reference, g (1 - rho_ref / rho)
        let g = gravity_of(pi.rho);
        let free = step_velocity(pi.vel, visc + eps * g, lambda, dt);
        let a_wall = capped_wall_kick(lennard_jones(pi.pos, v_l), free.xy / eps, free.z * dt);
        let with_wall = step_velocity(pi.vel, visc + eps * (g + a_wall), lambda, dt);
        w.us = with_wall.xy;
        w.s = with_wall.z;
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
    // what the neighbour list's check at x* needs (neighbours.wgsl, at_predicted)
    atomic_max_f(S_MOVED_PRED, length(w.xs - pi.pos));
    atomic_min_f(S_HMIN, min(pi.h, w.h_s));
    if (w.h_s > HB_SLACK * pi.h_list) {
        atomicStore(&state[S_GROWN_PRED], 1u);
    }
}
