// Salinity transport (eq 31-36; src/cpu/dispersion.rs), at x^{n+1} with u^{n+1}:
// `coefficients` gives each particle its diagonal dispersion (D_11, D_22) and the tensor
// form's calibration, `rates` the pair sums into p_next (free after the pressure sweeps),
// `apply` C, rho and m, with the dt summed since the last transport (every
// P.disp_every steps). Ghosts carry their particle's salinity; inflow particles are sources.

@compute @workgroup_size(64)
fn coefficients(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let i = index(wid, nwg, lid);
    if (!stepping(i) || !disp_due()) {
        return;
    }
    let q = dst[i];
    let loc = material_at(q.pos);
    let de = P.molecular_diffusion * pow(q.eps, 4.0 / 3.0);
    let speed = length(q.vel);
    var d = vec2<f32>(de, de);
    if (speed > 0.0) {
        let dl = loc.disp.x;
        let dt_ = loc.disp.y;
        d = vec2<f32>(de + dt_ * speed, de + dt_ * speed) + (dl - dt_) * q.vel * q.vel / speed;
    }
    disp[i] = vec4<f32>(d, loc.disp_ab);
}

@compute @workgroup_size(64)
fn rates(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let i = index(wid, nwg, lid);
    if (!stepping(i) || !disp_due()) {
        return;
    }
    let pi = dst[i];
    if (pi.kind != FLUID) {
        p_next[i] = 0.0;
        return;
    }
    let di = disp[i];
    var sum = 0.0;
    let cnt = nbr_count[i];
    for (var sl = 0u; sl < cnt; sl = sl + 1u) {
        let s = slot_at_positions(i, sl, pi.pos, pi.h);
        let pr = s.pr;
        if (!pr.ok) {
            continue;
        }
        let j = s.j;
        // no salt crosses an inflow zone's face but with its particles
        // (src/cpu/dispersion.rs)
        if (dst[j].kind == INFLOW) {
            continue;
        }
        let dj = disp[j];
        let dd = 0.5 * (di.xy + dj.xy);
        let ev = pr.d / pr.r;
        var f = 0.0;
        if (P.disp_harmonic != 0u) {
            let den = ev.x * ev.x * dd.y + ev.y * ev.y * dd.x;
            if (den > 0.0) {
                f = 2.0 * dd.x * dd.y / den;
            }
        } else {
            let ab = 0.5 * (di.zw + dj.zw);
            f = max(ab.x * (ev.x * ev.x * dd.x + ev.y * ev.y * dd.y) - ab.y * (dd.x + dd.y), 0.0);
        }
        if (f <= 0.0) {
            continue;
        }
        var w = 0.0;
        if (P.salt_paper_weight != 0u) {
            w = dst[j].m / (dst[j].eps * dst[j].rho);
        } else {
            w = dst[j].m / (dst[j].rho * 0.5 * (pi.eps + dst[j].eps));
        }
        sum = sum + w * f * pr.r * dw_dr(pr.r, pr.hij) / (pr.r2 + ETA2 * pr.hij * pr.hij) * (pi.c - dst[j].c);
    }
    p_next[i] = sum;
}

@compute @workgroup_size(64)
fn apply(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let i = index(wid, nwg, lid);
    if (!stepping(i) || !disp_due()) {
        return;
    }
    if (dst[i].kind != FLUID) {
        return;
    }
    let c = dst[i].c + bitcast<f32>(atomicLoad(&state[S_DISP_DT])) * p_next[i];
    let rho = density(c);
    dst[i].c = c;
    dst[i].rho = rho;
    dst[i].m = rho * dst[i].vp;
}
