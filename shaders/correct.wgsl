// Correction (eq 20, 29) and position update (eq 30); src/cpu/correct.rs. The new velocity
// goes to work.us first (`gradient`), and positions move in `advance`, so that every
// particle's gradient sees the predicted state of its neighbours.

@compute @workgroup_size(64)
fn gradient(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let i = index(wid, nwg, lid);
    if (!stepping(i)) {
        return;
    }
    let pi = dst[i];
    if (pi.kind != FLUID) {
        return;
    }
    let wi = work[i];
    let dt = dt_now();
    let pri = pi.p / (pi.rho * pi.rho);
    // src/cpu/correct.rs repulsion: the case's cap, and in porous media the gain cap
    let porous = wi.eps_s < 1.0;
    let case_cap = P.grad_capped != 0u && (porous || P.cap_porous_only == 0u);
    var p_rep = pi.p;
    if (case_cap) {
        p_rep = min(p_rep, pi.rho * P.repulsion_cap);
    }
    var over = false;
    if (P.rep_stab > 0.0 && porous) {
        let stab = P.rep_stab * wi.h_s * wi.h_s / (dt * dt * wi.s);
        over = pi.p > pi.rho * stab;
        p_rep = min(p_rep, pi.rho * stab);
        if (over && !(case_cap && P.repulsion_cap <= stab)) {
            atomicAdd(&state[S_GAIN_CAPPED], 1u);
        }
    }
    // under the hydrostatic reference every particle takes the difference form, with
    // p' = p - p_ref (p_cur after the sweeps); by a sea face of ghosts without the
    // repulsive part, and with the density relaxation the sea's p' = 0 in the support's
    // missing part where p'_i > 0 (src/cpu/correct.rs)
    let capped = case_cap || over || P.ref_on != 0u;
    var q = pi.p - 2.0 * p_rep;
    if (P.ref_on != 0u) {
        q = p_cur[i] - 2.0 * p_rep;
        if (by_sea_face(wi.xs, wi.h_s)) {
            q = p_cur[i];
            if (P.density_relaxation > 0.0) {
                q = min(q, 0.0);
            }
        }
    }
    var grad = vec2<f32>(0.0, 0.0);
    // grad of the kernel sum, sum_j V_j grad_i W_ij (ghosts included), for the shift
    let shifting = P.shift_a > 0.0 && wi.ksum >= SHIFT_SURFACE;
    var cgrad = vec2<f32>(0.0, 0.0);
    let cnt = nbr_count[i];
    for (var sl = 0u; sl < cnt; sl = sl + 1u) {
        let s = slot_at_predicted(i, sl, wi.xs, wi.h_s, dt);
        let pr = s.pr;
        if (!pr.ok) {
            continue;
        }
        let j = s.j;
        let wj = s.wj;
        let g_off = s.seen.g_off;
        let rho_j = dst[j].rho;
        var p_j = dst[j].p + rho_j * g_off;
        if (P.ref_on != 0u) {
            p_j = select(p_cur[j] + rho_j * g_off, 0.0, s.seen.sea);
        }
        let dwdr = dw_dr(pr.r, pr.hij);
        let vj = dst[j].m / (wj.eps_s * rho_j);
        if (shifting) {
            cgrad = cgrad + vj * (dwdr / pr.r) * pr.d;
        }
        var c = 0.0;
        if (capped) {
            c = vj * (p_j - q) / pi.rho * dwdr / pr.r;
        } else {
            c = dst[j].m / wj.eps_s * (pri + p_j / (rho_j * rho_j)) * dwdr / pr.r;
        }
        grad = grad + c * pr.d;
    }
    // the new velocity goes to work.div and work.a_diag, which no stage reads after the
    // pressure sweeps (field stores only: the neighbours read the predicted fields)
    let u_new = wi.us - dt * wi.s * wi.eps_s * grad;
    work[i].div = u_new.x;
    work[i].a_diag = u_new.y;
    // the shift goes to work.rhs and work.pad (the sweeps' constant, read no more)
    var sh = vec2<f32>(0.0, 0.0);
    if (shifting) {
        sh = -(P.shift_a * wi.h_s * length(u_new) / wi.eps_s * dt) * cgrad;
        let len = length(sh);
        let cap = 0.1 * wi.h_s;
        if (len > cap) {
            sh = sh * (cap / len);
        }
    }
    work[i].rhs = sh.x;
    work[i].pad = sh.y;
}

@compute @workgroup_size(64)
fn advance(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let i = index(wid, nwg, lid);
    if (!stepping(i)) {
        return;
    }
    var q = dst[i];
    let w = work[i];
    let dt = dt_now();
    let x_old = q.pos;
    if (q.kind == FLUID) {
        let u_new = vec2<f32>(w.div, w.a_diag);
        q.pos = q.pos + 0.5 * dt * (q.vel / q.eps + u_new / w.eps_s) + vec2<f32>(w.rhs, w.pad);
        q.vel = u_new;
    } else if (q.kind == INFLOW) {
        q.pos = w.xs;
    } else {
        return;
    }
    let loc = material_at(q.pos);
    q.eps = loc.eps;
    q.invk = loc.invk;
    q.h = h_of(loc.eps);
    dst[i] = q;
    // what the sort's decision and the neighbour list's check at x^{n+1} need (step.wgsl,
    // neighbours.wgsl at_new, where the transport uses the list): the list was built at
    // the last sort, or again at x*
    atomic_max_f(S_MOVED_STEP, length(q.pos - x_old));
    let relisted = atomicLoad(&state[S_RELISTED]) != 0u;
    let h_list = select(q.h_list, w.h_s, relisted);
    if (q.h > HB_SLACK * h_list) {
        atomicStore(&state[S_GROWN_NEW], 1u);
    }
    if (P.has_salt != 0u) {
        atomic_max_f(S_MOVED_NEW, length(q.pos - w.xs));
    }
}
