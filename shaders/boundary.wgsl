// Inflow refill, deletion zones and outflow through open sides (src/cpu/boundary.rs). New
// inflow particles go to the slots after the current ones (a preallocated pool); the budgets
// are integer atomics: converted counts per zone, and the deleted volume in fixed point
// (two words with carry).

fn inflow_pressure(z: Zone, y: f32) -> f32 {
    if (z.p_mode == 0u) {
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
            q.p = inflow_pressure(z, q.pos.y);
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
    for (var z = 0u; z < P.n_zones; z = z + 1u) {
        let zn = zones[z];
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
