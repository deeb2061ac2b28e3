// Correction (eq 20, 29) and position update (eq 30); src/cpu/correct.rs. The new velocity
// goes to work.us first (`gradient`), and positions move in `advance`, so that every
// particle's gradient sees the predicted state of its neighbours.

@compute @workgroup_size(64)
fn gradient(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let i = index(wid, nwg, lid);
    if (i >= atomicLoad(&state[S_N_LIVE]) || done()) {
        return;
    }
    let pi = dst[i];
    if (pi.kind != FLUID) {
        return;
    }
    let wi = work[i];
    let dt = dt_now();
    let pri = pi.p / (pi.rho * pi.rho);
    var grad = vec2<f32>(0.0, 0.0);
    let imgs = make_images(wi.xs, wi.h_s + P.h_max);
    for (var k = 0u; k < imgs.n; k = k + 1u) {
        let im = imgs.m[k];
        let ident = is_identity(im);
        let b = block(img_point(im, wi.xs));
        for (var row = 0u; row < b.rows; row = row + 1u) {
            for (var j = b.lo[row]; j < b.hi[row]; j = j + 1u) {
                if (ident && j == i) {
                    continue;
                }
                let pj = dst[j];
                let wj = pred(j);
                var xj = wj.xs;
                var g_off = 0.0;
                if (!ident) {
                    let fall = dt * dt * wj.s * P.gravity;
                    let base = wj.xs - fall;
                    let m = img_point(im, base);
                    xj = m + fall;
                    g_off = dot(P.gravity, m - base);
                }
                let d = wi.xs - xj;
                let hij = 0.5 * (wi.h_s + wj.h_s);
                let r2 = dot(d, d);
                if (r2 >= 4.0 * hij * hij) {
                    continue;
                }
                let r = sqrt(r2);
                if (r < 1e-9 * hij) {
                    continue;
                }
                let p_j = pj.p + pj.rho * g_off;
                let c = pj.m / wj.eps_s * (pri + p_j / (pj.rho * pj.rho)) * dw_dr(r, hij) / r;
                grad = grad + c * d;
            }
        }
    }
    // the new velocity goes to work.div and work.a_diag, which no stage reads after the
    // pressure sweeps (field stores only: the neighbours read the predicted fields)
    let u_new = wi.us - dt * wi.s * wi.eps_s * grad;
    work[i].div = u_new.x;
    work[i].a_diag = u_new.y;
}

@compute @workgroup_size(64)
fn advance(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let i = index(wid, nwg, lid);
    if (i >= atomicLoad(&state[S_N_LIVE]) || done()) {
        return;
    }
    var q = dst[i];
    let w = work[i];
    let dt = dt_now();
    if (q.kind == FLUID) {
        let u_new = vec2<f32>(w.div, w.a_diag);
        q.pos = q.pos + 0.5 * dt * (q.vel / q.eps + u_new / w.eps_s);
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
}
