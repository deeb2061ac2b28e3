// Inflow refill, deletion zones and outflow through open sides (src/cpu/boundary.rs). New
// inflow particles go to the slots after the current ones (a preallocated pool); the budgets
// are integer atomics: converted counts per zone, and the deleted volume in fixed point
// (two words with carry).

fn inflow_pressure(z: Zone, y: f32) -> f32 {
    if (z.p_mode != 1u) {
        return max(z.rho * P.g_abs * (z.p_value - y), 0.0);
    }
    return z.p_value;
}

// how far past its face (along n) a particle at pos becomes fluid: 0, or in a staggered
// zone its lane's phase of a row (src/scene.rs, lane_phase: exact in f32 as in f64)
fn conversion_depth(z: Zone, pos: vec2<f32>) -> f32 {
    if (z.row_s == 0.0) {
        return 0.0;
    }
    let lane = u32(max(floor(dot(pos - z.a, z.t) / z.lane_w), 0.0));
    return f32((lane * 40503u) & 0xFFFFu) / 65536.0 * z.row_s;
}

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let i = index(wid, nwg, lid);
    if (!stepping(i)) {
        return;
    }
    var q = dst[i];
    if (q.kind == INFLOW) {
        let z = zones[q.zone];
        if (dot(q.pos - z.a, z.n) > conversion_depth(z, q.pos)) {
            q.kind = FLUID;
            // a flux-matched zone's particle leaves the column's density behind
            if (z.p_mode == 2u) {
                q.m = q.m * (z.rho / q.rho);
                q.rho = z.rho;
            }
            atomicAdd(&state[S_ZONE0 + q.zone], 1u);
            let slot = atomicLoad(&state[S_N_TOTAL]) + atomicAdd(&state[S_N_NEW], 1u);
            if (slot < P.capacity) {
                var nq = q;
                nq.kind = INFLOW;
                nq.pos = q.pos - z.n * z.thickness;
                nq.vel = z.v;
                nq.c = z.salinity;
                nq.rho = z.rho;
                nq.vp = z.vp;
                nq.vp0 = z.vp;
                nq.m = z.rho * z.vp;
                nq.p = inflow_pressure(z, nq.pos.y);
                // new ids continue the scene's sequence
                nq.id = atomicAdd(&state[S_NEXT_ID], 1u);
                let loc = material_at(nq.pos);
                nq.eps = loc.eps;
                nq.invk = loc.invk;
                nq.h = h_of(loc.eps);
                dst[slot] = nq;
            } else {
                atomicStore(&state[S_OVERFLOW], 1u);
            }
        } else {
            // a flux-matched zone's pressure follows its fluid (heads)
            if (z.p_mode != 2u) {
                q.p = inflow_pressure(z, q.pos.y);
            }
            dst[i] = q;
            return;
        }
    }
    if (q.kind != FLUID) {
        return;
    }
    var out = (P.walls.x == 2u && q.pos.x < P.domain_min.x) || (P.walls.y == 2u && q.pos.x > P.domain_max.x) || (P.walls.z == 2u && q.pos.y < P.domain_min.y) || (P.walls.w == 2u && q.pos.y > P.domain_max.y);
    for (var k = 0u; k < P.n_deletions; k = k + 1u) {
        let d = deletions[k];
        if (q.pos.x >= d.x0 && q.pos.x <= d.x1 && q.pos.y > d.above && deletion_open(k)) {
            out = true;
        }
    }
    if (out) {
        q.kind = DEAD;
        let add = u32(round(q.vp / P.vol_unit));
        let old = atomicAdd(&state[S_DEL_LO], add);
        if (old + add < old) {
            atomicAdd(&state[S_DEL_HI], 1u);
        }
        atomicAdd(&state[S_DEL_COUNT], 1u);
    }
    dst[i] = q;
}

// Head-dependent inflow (src/cpu/boundary.rs, heads): before the predictor, each such
// zone's velocity becomes n head_coef (H_b - H_t), never negative, H_t the mean over its
// probes of y + p / (rho_f |g|) with p interpolated over the fluid particles (Shepard), plus
// the zone's calibration offset.
@compute @workgroup_size(1)
fn heads() {
    if (done()) {
        return;
    }
    let rg = P.rho_f * P.g_abs;
    let listed = atomicLoad(&state[S_ZONE_LIST_N]);
    atomicStore(&state[S_ZONE_LIST_N], 0u);
    let base = fm_list_base();
    for (var z = 0u; z < P.n_zones; z = z + 1u) {
        let zn = zones[z];
        if (zn.p_mode == 2u) {
            flux_matched(z, listed, base);
            continue;
        }
        if (zn.head_coef <= 0.0) {
            continue;
        }
        var sum = 0.0;
        for (var k = 0u; k < zn.probe_count; k = k + 1u) {
            let q = verts[zn.probe_start + k];
            // (before the predictor: moved_since_sort counts the steps before this one)
            gather(q, false, moved_since_sort(false));
            var num = 0.0;
            var den = 0.0;
            for (var c = 0u; c < n_cand; c = c + 1u) {
                let pj = dst[cand[c]];
                let w = kw(length(pj.pos - q), pj.h) * pj.m / (pj.eps * pj.rho);
                num = num + w * pj.p;
                den = den + w;
            }
            var p = 0.0;
            if (den > 0.0) {
                p = num / den;
            }
            sum = sum + q.y + p / rg;
        }
        let ht = zn.head_offset + sum / f32(zn.probe_count);
        zones[z].v = zn.n * max(zn.head_coef * (zn.head_b - ht), 0.0);
    }
}

// whether deletion zone k may remove particles this step: always, or for a zone that holds
// its volume, when the step began with more than the start's volume plus slack
fn deletion_open(k: u32) -> bool {
    let d = deletions[k];
    if (d.hold == 0u || k >= MAX_HELD_DELETIONS) {
        return true;
    }
    let lo = atomicLoad(&state[S_DEL_VOLUME + 2u * k]);
    let hi = atomicLoad(&state[S_DEL_VOLUME + 2u * k + 1u]);
    return hi > d.t_hi || (hi == d.t_hi && lo > d.t_lo);
}

// The height bins of flux-matched zone zn (a lattice row each, over the domain's height).
fn fm_bins(zn: Zone) -> u32 {
    return u32(max(ceil((P.domain_max.y - P.domain_min.y) / zn.fm_bin), 1.0));
}

// Where zone_collect's list starts in p_next: after the bins of the zone with the most
// (p_next holds the bins' sums, then the list; nothing reads it before the sweeps).
fn fm_list_base() -> u32 {
    var most = 0u;
    for (var z = 0u; z < P.n_zones; z = z + 1u) {
        if (zones[z].p_mode == 2u) {
            most = max(most, fm_bins(zones[z]));
        }
    }
    return 2u * most;
}

// Whether q is fluid within its 2h downstream of flux-matched zone zn's face, over its length.
fn in_fm_band(zn: Zone, q: Particle) -> bool {
    let past = dot(q.pos - zn.a, zn.n);
    let along = dot(q.pos - zn.a, zn.t);
    return q.kind == FLUID && past > 0.0 && past <= 2.0 * q.h && along >= 0.0 && along <= zn.fm_len;
}

// Before heads, in parallel: the particles a flux-matched zone reads or sets (the fluid in
// a zone's band and the zones' own particles), as f32 indices (exact below 2^24) into
// p_next after the bins, in any order; S_ZONE_LIST_N counts them, and heads clears it.
// Where the list does not fit, flux_matched walks every particle instead.
@compute @workgroup_size(64)
fn zone_collect(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let i = index(wid, nwg, lid);
    if (!stepping(i)) {
        return;
    }
    let q = dst[i];
    for (var z = 0u; z < P.n_zones; z = z + 1u) {
        let zn = zones[z];
        if (zn.p_mode == 2u && (in_fm_band(zn, q) || (q.kind == INFLOW && q.zone == z))) {
            let k = fm_list_base() + atomicAdd(&state[S_ZONE_LIST_N], 1u);
            if (k < P.capacity) {
                p_next[k] = f32(i);
            }
            return;
        }
    }
}

// The k-th particle flux_matched walks: zone_collect's k-th, or particle k itself.
fn fm_walked(k: u32, base: u32, walk_all: bool) -> u32 {
    if (walk_all) {
        return k;
    }
    return u32(p_next[base + k]);
}

// A flux-matched zone (src/cpu/flux_zone.rs, levels): its level moves by dt fm_coef
// (q - q_f), q_f the mean normal Darcy velocity of the fluid within 2h downstream of its
// face, and its particles take the pressure and density of the column of that fluid under
// the level, binned by height. One invocation over zone_collect's list of `listed`
// particles from p_next[base] (every live particle where the list did not fit); the bins'
// densities are in p_next[2b], and in p_next[2b + 1] the column's weight from bin b up to
// the level, so that each particle's pressure is two terms, not a sum over the bins.
fn flux_matched(z: u32, listed: u32, base: u32) {
    let zn = zones[z];
    let y0 = P.domain_min.y;
    let bins = fm_bins(zn);
    let walk_all = base + listed > P.capacity;
    var len = listed;
    if (walk_all) {
        len = atomicLoad(&state[S_N_LIVE]);
    }
    // counted as the sea exchange's loops are (S_SEA_LOOPS), for a CPU adapter's limit
    atomicMax(&state[S_SEA_LOOPS], 2u * len + 4u * bins);
    for (var b = 0u; b < 2u * bins; b = b + 1u) {
        p_next[b] = 0.0;
    }
    var q_sum = 0.0;
    var count = 0u;
    for (var k = 0u; k < len; k = k + 1u) {
        let i = fm_walked(k, base, walk_all);
        let q = dst[i];
        if (in_fm_band(zn, q)) {
            q_sum = q_sum + dot(q.vel, zn.n);
            count = count + 1u;
            let b = min(u32(max(floor((q.pos.y - y0) / zn.fm_bin), 0.0)), bins - 1u);
            p_next[2u * b] = p_next[2u * b] + q.rho;
            p_next[2u * b + 1u] = p_next[2u * b + 1u] + 1.0;
        }
    }
    for (var b = 0u; b < bins; b = b + 1u) {
        let c = p_next[2u * b + 1u];
        p_next[2u * b] = select(zn.rho, p_next[2u * b] / c, c > 0.0);
    }
    var level = zn.p_value;
    if (count > 0u) {
        let dt = bitcast<f32>(atomicLoad(&state[S_DT_PREV]));
        let sum = ds_add(vec2<f32>(zn.p_value, zn.level_lo), dt * zn.fm_coef * (dot(zn.v, zn.n) - q_sum / f32(count)));
        zones[z].p_value = sum.x;
        zones[z].level_lo = sum.y;
        level = sum.x;
    }
    // the column's weight per unit g from each bin's floor up to the level
    var above = 0.0;
    for (var b = bins; b > 0u; b = b - 1u) {
        let lo = y0 + f32(b - 1u) * zn.fm_bin;
        let hi = min(lo + zn.fm_bin, level);
        above = above + p_next[2u * (b - 1u)] * max(hi - lo, 0.0);
        p_next[2u * (b - 1u) + 1u] = above;
    }
    let top = y0 + zn.fm_bin * f32(bins);
    for (var k = 0u; k < len; k = k + 1u) {
        let i = fm_walked(k, base, walk_all);
        let q = dst[i];
        if (q.kind != INFLOW || q.zone != z) {
            continue;
        }
        let y = q.pos.y;
        let bf = floor((y - y0) / zn.fm_bin);
        var p = 0.0;
        if (y < level) {
            p = zn.rho * max(level - max(top, y), 0.0);
            if (y < top) {
                // the part of y's bin above y, then the bins above it
                let b = min(u32(max(bf, 0.0)), bins - 1u);
                let lo = max(y0 + f32(b) * zn.fm_bin, y);
                let hi = min(y0 + f32(b + 1u) * zn.fm_bin, level);
                p = p + p_next[2u * b] * max(hi - lo, 0.0);
                if (b + 1u < bins) {
                    p = p + p_next[2u * (b + 1u) + 1u];
                }
            }
            p = P.g_abs * max(p, 0.0);
        }
        var rho = zn.rho;
        if (bf >= 0.0 && bf < f32(bins)) {
            rho = p_next[2u * u32(bf)];
        }
        dst[i].p = p;
        dst[i].m = q.m * (rho / q.rho);
        dst[i].rho = rho;
    }
}
