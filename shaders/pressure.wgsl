// Explicit Jacobi pressure (eq 28; src/cpu/pressure.rs): `sweep` computes p_next from
// p_cur, `commit` copies it back; the step runs the pair `pressure_sweeps` times. The
// coefficients and the ghosts' hydrostatic continuation come from the divergence pass, so
// a sweep is one sparse product.

@compute @workgroup_size(64)
fn sweep(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let i = index(wid, nwg, lid);
    if (!stepping(i)) {
        return;
    }
    if (dst[i].kind != FLUID) {
        p_next[i] = p_cur[i];
        return;
    }
    if (P.fs_mode == 1u && work[i].ksum < P.fs_threshold) {
        p_next[i] = 0.0;
        return;
    }
    // p_i = (sum_j a_ij p_j + ghost offsets - B_i) / a_i, the coefficients cached by the
    // divergence pass
    var sum = work[i].rhs;
    let cnt = nbr_count[i];
    let base = i * NB;
    for (var sl = 0u; sl < cnt; sl = sl + 1u) {
        let j = nbr[base + sl] & NB_J_MASK;
        sum = sum + coef[base + sl] * p_cur[j];
    }
    // a sea band's Gamma, implicitly: its net part (src/cpu/pressure.rs)
    var al = 0.0;
    var ps = 0.0;
    if (P.sea_side != 0u) {
        ps = work[i].sea_p;
        let part = select(sea.head.ppe.y, sea.head.ppe.x, p_cur[i] < ps);
        al = part * work[i].sea_alpha / dt_now();
    }
    let a = work[i].a_diag + al;
    var p = 0.0;
    if (a > 0.0) {
        p = (sum + al * ps) / a;
    }
    p_next[i] = p;
}

@compute @workgroup_size(64)
fn commit(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let i = index(wid, nwg, lid);
    if (!stepping(i)) {
        return;
    }
    // p_next is p' = p - p_ref at x* under the hydrostatic reference (0 without one)
    var p = p_next[i];
    if (dst[i].kind == FLUID) {
        let r = p_ref_at(work[i].xs);
        var full = p + r;
        if (P.p_clamp != 0u) {
            full = max(full, 0.0);
            p = full - r;
        }
        dst[i].p = full;
    }
    p_cur[i] = p;
}
