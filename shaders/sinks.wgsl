// Point sinks (src/cpu/sink.rs). One invocation does every sink in turn, visiting the fluid
// particles within one cell of the sink in id order (common/list.wgsl, gather), as the CPU does, so both
// paths pick the same particles. `source` (after the predictor) sets zeta; the divergence
// pass then adds Gamma. `remove` (after the correction and dispersion) takes the fluid out.

const CMR_RESIDUAL: f32 = 0.01;
const CMR_OVERSHOOT: f32 = 0.05;
const SALINITY_WINDOW: f32 = 5.0;
const TIE: f32 = 1e-3;

@compute @workgroup_size(1)
fn source() {
    if (done()) {
        return;
    }
    for (var k = 0u; k < P.n_sinks; k = k + 1u) {
        let pk = sinks[k].pos;
        gather(pk, true, moved_since_sort(false));
        var norm = 0.0;
        for (var q = 0u; q < n_cand; q = q + 1u) {
            let j = cand[q];
            let wj = work[j];
            norm = norm + dst[j].m / (wj.eps_s * dst[j].rho) * kw(length(wj.xs - pk), wj.h_s);
        }
        var zeta = 0.0;
        if (norm > 0.0) {
            zeta = 1.0 / norm;
        }
        sinks[k].zeta = zeta;
    }
}

fn book(k: u32, v: f32, c: f32, vref: f32) {
    sinks[k].extracted = ds_add(sinks[k].extracted, v);
    sinks[k].salt = ds_add(sinks[k].salt, v * c);
    if (v > 0.0) {
        let s = sinks[k].salinity;
        if (s < 0.0) {
            sinks[k].salinity = c;
        } else {
            let a = min(v / (SALINITY_WINDOW * vref), 1.0);
            sinks[k].salinity = s + a * (c - s);
        }
    }
}

fn take_volume(k: u32, j: u32, v: f32, vref: f32) {
    let vp = dst[j].vp - v;
    dst[j].vp = vp;
    dst[j].m = dst[j].rho * vp;
    book(k, v, dst[j].c, vref);
}

fn delete_particle(k: u32, j: u32, vref: f32) {
    book(k, dst[j].vp, dst[j].c, vref);
    dst[j].kind = DEAD;
    sinks[k].deleted = sinks[k].deleted + 1u;
}

fn r2_of(j: u32, pk: vec2<f32>) -> f32 {
    let d = dst[j].pos - pk;
    return dot(d, d);
}

fn in_support(j: u32, pk: vec2<f32>) -> bool {
    let h = dst[j].h;
    return dst[j].kind == FLUID && r2_of(j, pk) < 4.0 * h * h;
}

@compute @workgroup_size(1)
fn remove() {
    if (done()) {
        return;
    }
    let dt = dt_now();
    for (var k = 0u; k < P.n_sinks; k = k + 1u) {
        let pk = sinks[k].pos;
        let dv = sinks[k].rate * dt;
        sinks[k].int_q = ds_add(sinks[k].int_q, dv);
        gather(pk, false, moved_since_sort(true));
        let sp = support_near(pk);
        if (sp.nearest == 0xffffffffu) {
            continue;
        }
        let method = sinks[k].method;
        if (method == 0u) {
            remove_spr(k, sp, dv);
        } else if (method == 1u || method == 2u) {
            remove_mrpr(k, pk, sp, dv, method == 1u);
        } else {
            remove_cmr(k, pk, sp);
        }
    }
}

// What a sink's removal needs of the candidates near it (gather): the kernel-weight sum of
// its support and the support's count, and the nearest particle (NONE when none).
struct Support {
    wsum: f32,
    count: u32,
    nearest: u32,
}

// The support of the sink at pk among the candidates, and the nearest candidate: the
// smallest id within TIE dx^2 of the smallest distance (exact ties on symmetry lines).
fn support_near(pk: vec2<f32>) -> Support {
    var best = 1e30;
    var wsum = 0.0;
    var count = 0u;
    for (var q = 0u; q < n_cand; q = q + 1u) {
        let j = cand[q];
        let d = r2_of(j, pk);
        best = min(best, d);
        if (in_support(j, pk)) {
            wsum = wsum + kw(sqrt(d), dst[j].h);
            count = count + 1u;
        }
    }
    var n = 0xffffffffu;
    var nid = 0xffffffffu;
    let lim = best + TIE * P.dx * P.dx;
    for (var q = 0u; q < n_cand; q = q + 1u) {
        let j = cand[q];
        if (r2_of(j, pk) <= lim && dst[j].id < nid) {
            nid = dst[j].id;
            n = j;
        }
    }
    return Support(wsum, count, n);
}

// SPR: the nearest particle goes once the volume since the last deletion reaches its own.
fn remove_spr(k: u32, sp: Support, dv: f32) {
    let n = sp.nearest;
    let vref = dst[n].vp0;
    let cyc = sinks[k].cycle + dv;
    let vn = dst[n].vp;
    if (cyc >= vn) {
        sinks[k].cycle = cyc - vn;
        delete_particle(k, n, vref);
    } else {
        sinks[k].cycle = cyc;
    }
}

// MRPR: the support gives up the step's volume (kernel-weighted, `by_kernel`, or in equal
// shares); once a particle's volume is taken the nearest goes and the others are
// restored.
fn remove_mrpr(k: u32, pk: vec2<f32>, sp: Support, dv: f32, by_kernel: bool) {
    let n = sp.nearest;
    let vref = dst[n].vp0;
    for (var q = 0u; q < n_cand; q = q + 1u) {
        let j = cand[q];
        if (!in_support(j, pk)) {
            continue;
        }
        var f = 1.0 / f32(sp.count);
        if (by_kernel) {
            f = kw(sqrt(r2_of(j, pk)), dst[j].h) / sp.wsum;
        }
        take_volume(k, j, min(dv * f, dst[j].vp * (1.0 - CMR_RESIDUAL)), vref);
    }
    let cyc = sinks[k].cycle + dv;
    let v0 = dst[n].vp0;
    if (cyc >= v0) {
        sinks[k].cycle = cyc - v0;
        delete_particle(k, n, vref);
        for (var q = 0u; q < n_cand; q = q + 1u) {
            let j = cand[q];
            if (j != n && dst[j].vp < dst[j].vp0) {
                take_volume(k, j, dst[j].vp - dst[j].vp0, vref);
            }
        }
    } else {
        sinks[k].cycle = cyc;
    }
}

// CMR: the support gives up what the sink owes in equal shares; spent particles go.
fn remove_cmr(k: u32, pk: vec2<f32>, sp: Support) {
    let vref = dst[sp.nearest].vp0;
    let iq = sinks[k].int_q;
    let ex = sinks[k].extracted;
    let owed = (iq.x - ex.x) + (iq.y - ex.y);
    if (owed > 0.0 && sp.count > 0u) {
        let each = owed / f32(sp.count);
        for (var q = 0u; q < n_cand; q = q + 1u) {
            let j = cand[q];
            if (in_support(j, pk)) {
                take_volume(k, j, min(each, dst[j].vp), vref);
            }
        }
    }
    // spent particles go, no more per step than keep the extraction within
    // CMR_OVERSHOOT of a particle ahead of the integral (src/cpu/sink.rs)
    for (var q = 0u; q < n_cand; q = q + 1u) {
        let j = cand[q];
        if (in_support(j, pk) && dst[j].vp < CMR_RESIDUAL * dst[j].vp0) {
            let ex2 = sinks[k].extracted;
            let iq2 = sinks[k].int_q;
            let ahead = (ex2.x - iq2.x) + (ex2.y - iq2.y) + dst[j].vp;
            if (ahead <= CMR_OVERSHOOT * dst[j].vp0) {
                delete_particle(k, j, vref);
            }
        }
    }
}
