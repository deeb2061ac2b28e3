// Explicit Jacobi pressure (eq 28; src/cpu/pressure.rs): `sweep` computes p_next from p,
// `commit` copies it back; the step runs the pair `pressure_sweeps` times. Ghost pressure
// continues the hydrostatic field through the wall.

@compute @workgroup_size(64)
fn sweep(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let i = index(wid, nwg, lid);
    if (i >= atomicLoad(&state[S_N_LIVE]) || done()) {
        return;
    }
    let pi = dst[i];
    if (pi.kind != FLUID) {
        p_next[i] = pi.p;
        return;
    }
    let wi = work[i];
    if (P.fs_mode == 1u && wi.ksum < P.fs_threshold) {
        p_next[i] = 0.0;
        return;
    }
    let dt = dt_now();
    let sei = wi.s * wi.eps_s;
    var sum = 0.0;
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
                let vj = pj.m / (wj.eps_s * pj.rho);
                let geo = -vj * r * dw_dr(r, hij) / (r2 + 1e-6 * hij * hij);
                let p_j = pj.p + pj.rho * g_off;
                sum = sum + (sei + wj.s * wj.eps_s) / pi.rho * geo * p_j;
            }
        }
    }
    let b = wi.div / dt;
    var p = 0.0;
    if (wi.a_diag > 0.0) {
        p = (sum - b) / wi.a_diag;
    }
    p_next[i] = p;
}

@compute @workgroup_size(64)
fn commit(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let i = index(wid, nwg, lid);
    if (i >= atomicLoad(&state[S_N_LIVE]) || done()) {
        return;
    }
    if (dst[i].kind == FLUID) {
        dst[i].p = p_next[i];
    }
}
