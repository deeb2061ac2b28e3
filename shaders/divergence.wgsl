// Divergence of u* at x* (eq 22) with free-slip ghosts in the falling frame, the Laplacian
// diagonal (eq 26 with the semi-implicit factors), the kernel sum, and the threshold-free
// free-surface fill (src/cpu/divergence.rs).

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let i = index(wid, nwg, lid);
    if (i >= atomicLoad(&state[S_N_LIVE]) || done()) {
        return;
    }
    let pi = dst[i];
    let wi = work[i];
    if (pi.kind != FLUID) {
        return;
    }
    let dt = dt_now();
    var div = 0.0;
    var a = 0.0;
    var g = 0.0;
    var ksum = pi.m / (wi.eps_s * pi.rho) * kw(0.0, wi.h_s);
    let sei = wi.s * wi.eps_s;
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
                var uj = wj.us;
                if (!ident) {
                    let fall = dt * dt * wj.s * P.gravity;
                    xj = img_point(im, wj.xs - fall) + fall;
                    let inc = dt * wj.s * wj.eps_s * P.gravity;
                    uj = img_vel_free(im, wj.us - inc) + inc;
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
                let dwdr = dw_dr(r, hij);
                div = div + vj * dot(uj - wi.us, d) * dwdr / r;
                let geo = -vj * r * dwdr / (r2 + 1e-6 * hij * hij);
                g = g + geo;
                a = a + (sei + wj.s * wj.eps_s) / pi.rho * geo;
                ksum = ksum + vj * kw(r, hij);
            }
        }
    }
    if (P.fs_mode == 0u) {
        let g_full = wi.gfull_s / (wi.h_s * wi.h_s);
        a = a + 2.0 * sei / pi.rho * max(g_full - g, 0.0);
    }
    // field stores only: the neighbours read this particle's predicted fields meanwhile
    work[i].div = div;
    work[i].a_diag = a;
    work[i].ksum = ksum;
}
