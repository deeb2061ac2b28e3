// Divergence of u* at x* (eq 22) with free-slip ghosts in the falling frame, the Laplacian
// diagonal (eq 26 with the semi-implicit factors), the kernel sum, and the threshold-free
// free-surface fill (src/cpu/divergence.rs), and the sinks' Gamma.

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let i = index(wid, nwg, lid);
    if (!stepping(i)) {
        return;
    }
    let pi = dst[i];
    let wi = work[i];
    // the sweeps take p' = p - p_ref at x* under the hydrostatic reference
    p_cur[i] = pi.p - p_ref_at(wi.xs);
    if (pi.kind != FLUID) {
        return;
    }
    let dt = dt_now();
    var div = 0.0;
    var a = 0.0;
    var g = 0.0;
    var rhs = 0.0;
    var ksum = pi.m / (wi.eps_s * pi.rho) * kw(0.0, wi.h_s);
    let sei = wi.s * wi.eps_s;
    let cnt = nbr_count[i];
    for (var sl = 0u; sl < cnt; sl = sl + 1u) {
        let s = slot_at_predicted(i, sl, wi.xs, wi.h_s, dt);
        let pr = s.pr;
        coef[i * NB + sl] = 0.0;
        if (!pr.ok) {
            continue;
        }
        let j = s.j;
        let wj = s.wj;
        var uj = wj.us;
        if (s.code != 0u) {
            // free-slip ghost velocity, keeping the gravity increment (src/cpu/divergence.rs)
            let inc = dt * wj.s * wj.eps_s * gravity_of(dst[j].rho);
            uj = img_vel_free(image_of(s.code), wj.us - inc) + inc;
        }
        let vj = dst[j].m / (wj.eps_s * dst[j].rho);
        let dwdr = dw_dr(pr.r, pr.hij);
        div = div + vj * dot(uj - wi.us, pr.d) * dwdr / pr.r;
        let geo = -vj * pr.r * dwdr / (pr.r2 + ETA2 * pr.hij * pr.hij);
        g = g + geo;
        let aij = (sei + wj.s * wj.eps_s) / pi.rho * geo;
        a = a + aij;
        // a sea ghost's p' is the sea's, 0 (src/cpu/work.rs, Pair::pressure)
        if (!s.seen.sea) {
            coef[i * NB + sl] = aij;
            rhs = rhs + aij * dst[j].rho * s.seen.g_off;
        }
        ksum = ksum + vj * kw(pr.r, pr.hij);
    }
    // sink term (src/cpu/sink.rs); inside a sink's support the plain diagonal
    var gamma = 0.0;
    for (var k = 0u; k < P.n_sinks; k = k + 1u) {
        let sk = sinks[k];
        gamma = gamma + sk.rate * sk.zeta * kw(length(wi.xs - sk.pos), wi.h_s);
    }
    // by a sea face of ghosts (src/cpu/divergence.rs, by_sea_face) and away from it
    let by_face = by_sea_face(wi.xs, wi.h_s);
    let draws = P.face != 0u && !by_face && P.density_relaxation > 0.0;
    if (P.fs_mode == 0u && gamma <= 0.0 && !draws) {
        let g_full = wi.gfull_s / (wi.h_s * wi.h_s);
        a = a + 2.0 * sei / pi.rho * max(g_full - g, 0.0);
    }
    // a sea band (src/cpu/sea.rs, coefficients): Gamma = alpha (p - p_sea)
    var sea_alpha = 0.0;
    var sea_p = 0.0;
    if (P.sea_side != 0u) {
        let band = P.sea_band_h * wi.h_s;
        var wall = P.domain_max.x - wi.xs.x;
        if (P.sea_side == 1u) {
            wall = wi.xs.x - P.domain_min.x;
        }
        if (ksum >= P.sea_surface_ksum && wall < band && wi.invk_s > 0.0) {
            let k = P.rho_f * P.g_abs / (P.mu_f * wi.invk_s);
            let spacing = P.dx / sqrt(wi.eps_s);
            sea_alpha = k / (P.sea_lc * spacing * band * P.sea_c * pi.rho * P.g_abs);
            // the depth in the sweeps' falling frame; held water counts as standing in the band
            let y = wi.xs.y - dt * dt * wi.s * P.gravity.y;
            let held = sea.head.held.x + sea.head.held.y;
            let lift = max(held, 0.0) / (wi.eps_s * band);
            sea_p = P.sea_c * P.g_abs * (P.sea_rho * (P.sea_level - y) - pi.rho * lift);
        }
    }
    work[i].sea_alpha = sea_alpha;
    work[i].sea_p = sea_p;
    // density relaxation, in porous media: expand where packed denser than the lattice;
    // in a confined aquifer with a sea face of ghosts, away from the face, draw together
    // where packed looser too, and by the face expand only packing denser than the face's
    // ghosts can read (src/cpu/divergence.rs)
    if (wi.eps_s < 1.0 && P.density_relaxation > 0.0) {
        let vi = pi.m / (wi.eps_s * pi.rho);
        var excess = max(ksum - 1.0, 0.0);
        if (draws) {
            excess = ksum - 1.0;
        } else if (by_face) {
            let slack = 2.0 * vi * (kw(0.0, wi.h_s) - kw(sqrt(vi), wi.h_s));
            excess = max(ksum - 1.0 - slack, 0.0);
        }
        div = div - P.density_relaxation * excess / dt;
    }
    // field stores only: the neighbours read this particle's predicted fields meanwhile
    work[i].div = div;
    work[i].a_diag = a;
    work[i].ksum = ksum;
    work[i].gamma = gamma;
    work[i].rhs = rhs - (div + gamma) / dt;
}
