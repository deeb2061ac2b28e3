// The sea boundary's exchange (src/cpu/sea.rs). `flux` (after the Jacobi sweeps) books
// each band particle's volume rate V Gamma from the final pressure; `collect` gathers the
// band and the particles near the wall; `exchange` (after the correction, dispersion and
// the sinks; one invocation over those lists, as the CPU does it) realises the
// step's exchange: the swap, the band's column shift with upwind salinity, held water, and
// the particles that leave and enter.

@compute @workgroup_size(64)
fn flux(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let i = index(wid, nwg, lid);
    if (!stepping(i)) {
        return;
    }
    let q = dst[i];
    let w = work[i];
    var rate = 0.0;
    if (q.kind == FLUID && w.sea_alpha > 0.0) {
        rate = w.sea_alpha * (q.p - w.sea_p) * q.m / (w.eps_s * q.rho);
    }
    work[i].sea_q = rate;
}

// Before the exchange, in parallel: the band (the fluid particles with an exchange) into
// sea.band[0..], and the particles near the sea's wall, within a column of the band's
// columns (where insertions look), into sea.band[capacity..], each in any order: the
// exchange sorts the band and only reads the near list. It clears both counts.
@compute @workgroup_size(64)
fn collect(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let i = index(wid, nwg, lid);
    if (!stepping(i)) {
        return;
    }
    let q = dst[i];
    if (q.kind == FLUID && work[i].sea_q != 0.0) {
        sea.band[atomicAdd(&state[S_SEA_BAND_N], 1u)] = i;
    } else {
        dst[i].sea_acc = 0.0;
    }
    if (q.kind != DEAD && near_wall(q.pos)) {
        sea.band[P.capacity + atomicAdd(&state[S_SEA_NEAR_N], 1u)] = i;
    }
}

// The sea's wall: the band's (sea_side) or a face of ghosts' (face), 1 left, 2 right;
// a scene has at most one of them.
fn sea_wall_side() -> u32 {
    return max(P.sea_side, P.face);
}

// Distance of x inside the sea's wall (negative past it; src/sea.rs, from_face).
fn from_sea_wall(x: f32) -> f32 {
    if (sea_wall_side() == 1u) {
        return x - P.domain_min.x;
    }
    return P.domain_max.x - x;
}

// The x at distance d inside the sea's wall (src/sea.rs, inside_face).
fn inside_sea_wall(d: f32) -> f32 {
    if (sea_wall_side() == 1u) {
        return P.domain_min.x + d;
    }
    return P.domain_max.x - d;
}

// within a column of the band's columns of the sea's wall (insertion's reach: a column's
// top, and the free site above it, lie within 0.75 of a column past them; a face's rows
// read and fill the band's columns)
fn near_wall(x: vec2<f32>) -> bool {
    return from_sea_wall(x.x) < (f32(P.sea_columns) + 1.0) * P.sea_sx;
}

// band entry a goes before entry b: lower, then the smaller id
fn band_before(a: u32, b: u32) -> bool {
    let ya = dst[a].pos.y;
    let yb = dst[b].pos.y;
    return ya < yb || (ya == yb && dst[a].id < dst[b].id);
}

const SEA_MAX_PER_STEP: u32 = 4u;
const NONE: u32 = 0xffffffffu;

fn held_now() -> f32 {
    return sea.head.held.x + sea.head.held.y;
}

fn spacing_of(j: u32) -> f32 {
    return P.dx / sqrt(dst[j].eps);
}

// loop iterations of the exchange's invocation, for the host (S_SEA_LOOPS: lavapipe stops
// an invocation's loops after 65 535 in all), and the near list's length
var<private> it: u32;
var<private> nn: u32;

@compute @workgroup_size(1)
fn exchange() {
    if (done()) {
        return;
    }
    it = 0u;
    let m = atomicLoad(&state[S_SEA_BAND_N]);
    nn = atomicLoad(&state[S_SEA_NEAR_N]);
    atomicStore(&state[S_SEA_BAND_N], 0u);
    atomicStore(&state[S_SEA_NEAR_N], 0u);
    if (m == 0u) {
        atomicMax(&state[S_SEA_LOOPS], it);
        return;
    }
    sort_band(m);
    let top = dst[sea.band[m - 1u]].pos.y;
    let net = net_shares(m);
    shift_columns(m, net, salinity_above(m, top));
    delete_owed(m, top);
    near_past_live();
    insert_held();
    atomicMax(&state[S_SEA_LOOPS], it);
}

// The band (collect), sorted by height (then id): a heap sort, m log m. Heapify, then take
// the largest to the end, m - 1 times.
fn sort_band(m: u32) {
    var start = m / 2u;
    var end = m;
    loop {
        it = it + 1u;
        if (end <= 1u) {
            break;
        }
        if (start > 0u) {
            start = start - 1u;
        } else {
            end = end - 1u;
            let t = sea.band[end];
            sea.band[end] = sea.band[0];
            sea.band[0] = t;
        }
        // sift down from start within [0, end)
        var root = start;
        loop {
            it = it + 1u;
            var child = 2u * root + 1u;
            if (child >= end) {
                break;
            }
            if (child + 1u < end && band_before(sea.band[child], sea.band[child + 1u])) {
                child = child + 1u;
            }
            if (band_before(sea.band[root], sea.band[child])) {
                let t = sea.band[root];
                sea.band[root] = sea.band[child];
                sea.band[child] = t;
                root = child;
            } else {
                break;
            }
        }
    }
}

// The shares of the band's inflow and outflow that are net exchange, not a swap (the
// pressure equation's next step takes only these), booked in sea.head.ppe.
fn net_shares(m: u32) -> vec2<f32> {
    var q_in = 0.0;
    var q_out = 0.0;
    for (var k = 0u; k < m; k = k + 1u) {
        it = it + 1u;
        let q = work[sea.band[k]].sea_q;
        if (q < 0.0) {
            q_in = q_in - q;
        } else {
            q_out = q_out + q;
        }
    }
    let swap = min(q_in, q_out);
    var net_in = 0.0;
    if (q_in > 0.0) {
        net_in = 1.0 - swap / q_in;
    }
    var net_out = 0.0;
    if (q_out > 0.0) {
        net_out = 1.0 - swap / q_out;
    }
    sea.head.ppe = vec2<f32>(net_in, net_out);
    return vec2<f32>(net_in, net_out);
}

// The salinity of the water above the band's top face: the held water's, or the top rows'.
fn salinity_above(m: u32, top: f32) -> f32 {
    var v_top = 0.0;
    var c_top = 0.0;
    for (var k = 0u; k < m; k = k + 1u) {
        it = it + 1u;
        let j = sea.band[k];
        if (dst[j].pos.y >= top - 2.5 * spacing_of(j)) {
            v_top = v_top + dst[j].vp;
            c_top = c_top + dst[j].vp * dst[j].c;
        }
    }
    let held0 = held_now();
    var c_above = 0.0;
    if (held0 > 1e-3 * v_top) {
        let hs = sea.head.held_salt.x + sea.head.held_salt.y;
        c_above = clamp(hs / held0, 0.0, max(P.sea_salinity, 1.0));
    } else if (v_top > 0.0) {
        c_above = c_top / v_top;
    }
    return c_above;
}

// The swap and the column shift, in height order, with upwind salinity across each face;
// the budgets and the held water take the step's whole exchange.
fn shift_columns(m: u32, net_share: vec2<f32>, c_above: f32) {
    let dt = dt_now();
    let sal = P.sea_salinity;
    var flux_below = 0.0;
    var c_prev = 0.0;
    var c_face_top = c_above;
    for (var k = 0u; k < m; k = k + 1u) {
        it = it + 1u;
        let j = sea.band[k];
        let dv = -work[j].sea_q * dt;
        var part = net_share.y;
        if (dv > 0.0) {
            part = net_share.x;
        }
        let net = dv * part;
        let flux_above = flux_below + net;
        let c_old = dst[j].c;
        var cb = c_old;
        if (flux_below > 0.0) {
            cb = c_prev;
        }
        var ca = c_above;
        if (flux_above > 0.0) {
            ca = c_old;
        } else if (k + 1u < m) {
            ca = dst[sea.band[k + 1u]].c;
        }
        var salt = cb * flux_below - ca * flux_above;
        if (dv > 0.0) {
            let swapped = dv - net;
            sea.head.int_in = ds_add(sea.head.int_in, dv);
            sea.head.salt_in = ds_add(sea.head.salt_in, sal * dv);
            sea.head.salt_out = ds_add(sea.head.salt_out, c_old * swapped);
            salt = salt + (sal - c_old) * swapped + sal * net;
        } else {
            sea.head.int_out = ds_add(sea.head.int_out, -dv);
            sea.head.salt_out = ds_add(sea.head.salt_out, -c_old * net);
            salt = salt + c_old * net;
        }
        dst[j].sea_acc = dst[j].sea_acc - dv;
        // held takes the step's whole exchange, dv by dv as int_in and int_out do: the
        // swap's parts cancel in the sum, and booked as the f32 sum of the net parts
        // (flux_below, which the salt uses) the budget drifted by 3e-5 in 12 000 steps
        sea.head.held = ds_add(sea.head.held, dv);
        let c_new = max(c_old + salt / dst[j].vp, 0.0);
        let rho = density(c_new);
        dst[j].c = c_new;
        dst[j].rho = rho;
        dst[j].m = rho * dst[j].vp;
        c_prev = c_old;
        flux_below = flux_above;
        if (k + 1u == m) {
            c_face_top = ca;
        }
    }
    sea.head.held_salt = ds_add(sea.head.held_salt, c_face_top * flux_below);
}

// The particles owed to the sea, at most SEA_MAX_PER_STEP: each time, among the top three
// rows, the one with the largest accumulated outflow (then the smaller id).
fn delete_owed(m: u32, top: f32) {
    for (var t = 0u; t < SEA_MAX_PER_STEP; t = t + 1u) {
        it = it + 1u;
        var pick = NONE;
        var best = 0.0;
        for (var k = 0u; k < m; k = k + 1u) {
            it = it + 1u;
            let j = sea.band[k];
            let q = dst[j];
            if (q.kind != FLUID || q.pos.y < top - 2.5 * spacing_of(j) || q.sea_acc <= 0.0) {
                continue;
            }
            if (pick == NONE || q.sea_acc > best || (q.sea_acc == best && q.id < dst[pick].id)) {
                pick = j;
                best = q.sea_acc;
            }
        }
        if (pick == NONE) {
            break;
        }
        let vp = dst[pick].vp;
        if (-held_now() < vp) {
            break;
        }
        sea.head.held = ds_add(sea.head.held, vp);
        sea.head.held_salt = ds_add(sea.head.held_salt, vp * dst[pick].c);
        sea.head.deleted = ds_add(sea.head.deleted, vp);
        sea.head.deleted_count = sea.head.deleted_count + 1u;
        dst[pick].kind = DEAD;
    }
}

// The near list (collect) has the live particles; any past the live count (none so far:
// inflow refills come after the exchange) join it here.
fn near_past_live() {
    let ntot0 = atomicLoad(&state[S_N_TOTAL]) + atomicLoad(&state[S_N_NEW]);
    for (var i = atomicLoad(&state[S_N_LIVE]); i < ntot0; i = i + 1u) {
        it = it + 1u;
        if (dst[i].kind != DEAD && near_wall(dst[i].pos)) {
            sea.band[P.capacity + nn] = i;
            nn = nn + 1u;
        }
    }
}

// A lattice site on top of one of the band's columns, if one is free.
struct Site {
    found: bool,
    at: vec2<f32>,
}

// The lowest free lattice site on top of the band's columns, below the domain's top.
fn lowest_free_site() -> Site {
    let sx = P.sea_sx;
    let sy = P.sea_sy;
    var site = Site(false, vec2<f32>(0.0, 0.0));
    for (var col = 0u; col < P.sea_columns; col = col + 1u) {
        it = it + 1u;
        let x = inside_sea_wall((f32(col) + 0.5) * sx);
        var ytop = P.domain_min.y - 0.5 * sy;
        for (var k = 0u; k < nn; k = k + 1u) {
            it = it + 1u;
            let i = sea.band[P.capacity + k];
            if (dst[i].kind != DEAD && abs(dst[i].pos.x - x) < 0.5 * sx) {
                ytop = max(ytop, dst[i].pos.y);
            }
        }
        let y = ytop + sy;
        var free = true;
        for (var k = 0u; k < nn; k = k + 1u) {
            it = it + 1u;
            let i = sea.band[P.capacity + k];
            if (dst[i].kind != DEAD && length(dst[i].pos - vec2<f32>(x, y)) < 0.75 * min(sx, sy)) {
                free = false;
                break;
            }
        }
        if (free && y < P.domain_max.y - 0.5 * sy && (!site.found || y < site.at.y)) {
            site = Site(true, vec2<f32>(x, y));
        }
    }
    return site;
}

// Each particle's volume held, at most SEA_MAX_PER_STEP, enters at the lowest free site
// with the held water's salinity, and joins the near list.
fn insert_held() {
    for (var t = 0u; t < SEA_MAX_PER_STEP; t = t + 1u) {
        it = it + 1u;
        let held = held_now();
        if (held < P.sea_vp) {
            break;
        }
        let ntot = atomicLoad(&state[S_N_TOTAL]) + atomicLoad(&state[S_N_NEW]);
        let site = lowest_free_site();
        if (!site.found) {
            break;
        }
        let slot = ntot;
        if (slot >= P.capacity) {
            atomicStore(&state[S_OVERFLOW], 1u);
            break;
        }
        atomicAdd(&state[S_N_NEW], 1u);
        let hs = sea.head.held_salt.x + sea.head.held_salt.y;
        let c = hs / held;
        let vp = P.sea_vp;
        dst[slot] = sea_particle(site.at, c, vp);
        sea.band[P.capacity + nn] = slot;
        nn = nn + 1u;
        sea.head.held = ds_add(sea.head.held, -vp);
        sea.head.held_salt = ds_add(sea.head.held_salt, -c * vp);
        sea.head.inserted = ds_add(sea.head.inserted, vp);
        sea.head.inserted_count = sea.head.inserted_count + 1u;
    }
}

// A fluid particle of volume vp and salinity c at rest at x, with the medium there and
// the next id.
fn sea_particle(x: vec2<f32>, c: f32, vp: f32) -> Particle {
    let rho = density(c);
    let loc = material_at(x);
    var nq: Particle;
    nq.pos = x;
    nq.vel = vec2<f32>(0.0, 0.0);
    nq.p = 0.0;
    nq.c = c;
    nq.rho = rho;
    nq.m = rho * vp;
    nq.vp = vp;
    nq.eps = loc.eps;
    nq.invk = loc.invk;
    nq.h = h_of(loc.eps);
    nq.kind = FLUID;
    nq.zone = 0u;
    nq.id = atomicAdd(&state[S_NEXT_ID], 1u);
    nq.vp0 = vp;
    nq.sea_acc = 0.0;
    nq.h_list = 0.0;
    return nq;
}

// ---- a sea face of ghosts (src/cpu/sea_face.rs) ----
// The face's scratch in sea.band past the band's two lists: the rows' accounts
// (RunState::face_due) from FACE_DUE, then four sums per row from FACE_SUMS.
fn face_due_at(k: u32) -> u32 {
    return 2u * P.capacity + k;
}

fn face_sum_at(k: u32, c: u32) -> u32 {
    return 2u * P.capacity + P.face_rows + 4u * k + c;
}

// In parallel, before the exchange: the particles within a column past the band's columns
// of the face (those past it among them) into sea.band[capacity..].
@compute @workgroup_size(64)
fn face_collect(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let i = index(wid, nwg, lid);
    if (!stepping(i)) {
        return;
    }
    let q = dst[i];
    if (q.kind != DEAD && near_wall(q.pos)) {
        sea.band[P.capacity + atomicAdd(&state[S_SEA_NEAR_N], 1u)] = i;
    }
}

// The face's exchange, one invocation over the near list: the fluid past the face leaves
// with its salt; each row books the Darcy flux from the face at the sea's pressure to its
// fluid within the band, and takes a particle of sea water at its emptiest site whenever a
// particle's volume is due (src/cpu/sea_face.rs, exchange).
@compute @workgroup_size(1)
fn face_exchange() {
    if (done()) {
        return;
    }
    it = 0u;
    nn = atomicLoad(&state[S_SEA_NEAR_N]);
    atomicStore(&state[S_SEA_NEAR_N], 0u);
    face_leave();
    face_enter();
    atomicMax(&state[S_SEA_LOOPS], it);
}

fn face_leave() {
    for (var k = 0u; k < nn; k = k + 1u) {
        it = it + 1u;
        let i = sea.band[P.capacity + k];
        let q = dst[i];
        if (q.kind != FLUID || from_sea_wall(q.pos.x) >= 0.0) {
            continue;
        }
        sea.head.int_out = ds_add(sea.head.int_out, q.vp);
        sea.head.salt_out = ds_add(sea.head.salt_out, q.vp * q.c);
        sea.head.deleted = ds_add(sea.head.deleted, q.vp);
        sea.head.deleted_count = sea.head.deleted_count + 1u;
        dst[i].kind = DEAD;
    }
}

fn face_enter() {
    let sx = P.sea_sx;
    let sy = P.sea_sy;
    let vp = P.sea_vp;
    let depth = sx * f32(P.sea_columns);
    let rows = P.face_rows;
    for (var k = 0u; k < rows; k = k + 1u) {
        it = it + 1u;
        for (var c = 0u; c < 4u; c = c + 1u) {
            sea.band[face_sum_at(k, c)] = 0u;
        }
    }
    // per row: sums of p', distance and mobility, and the count
    for (var n = 0u; n < nn; n = n + 1u) {
        it = it + 1u;
        let q = dst[sea.band[P.capacity + n]];
        let d = from_sea_wall(q.pos.x);
        if (q.kind != FLUID || d >= depth || q.invk <= 0.0) {
            continue;
        }
        let kf = floor((q.pos.y - P.domain_min.y) / sy);
        if (kf < 0.0 || kf >= f32(rows)) {
            continue;
        }
        let k = u32(kf);
        face_sum_add(k, 0u, q.p - p_ref_at(q.pos));
        face_sum_add(k, 1u, d);
        face_sum_add(k, 2u, 1.0 / (q.invk * viscosity(q.c)));
        face_sum_add(k, 3u, 1.0);
    }
    let dt = dt_now();
    let d_min = 0.5 * sy;
    for (var k = 0u; k < rows; k = k + 1u) {
        it = it + 1u;
        let cnt = bitcast<f32>(sea.band[face_sum_at(k, 3u)]);
        var due = bitcast<f32>(sea.band[face_due_at(k)]);
        if (cnt == 0.0) {
            due = max(due, vp);
        } else {
            let pp = bitcast<f32>(sea.band[face_sum_at(k, 0u)]) / cnt;
            let d = max(bitcast<f32>(sea.band[face_sum_at(k, 1u)]) / cnt, d_min);
            let mob = bitcast<f32>(sea.band[face_sum_at(k, 2u)]) / cnt;
            due = max(due + dt * sy * (-mob * pp / d), -vp);
        }
        sea.band[face_due_at(k)] = bitcast<u32>(due);
    }
    for (var k = 0u; k < rows; k = k + 1u) {
        it = it + 1u;
        let due = bitcast<f32>(sea.band[face_due_at(k)]);
        if (due < vp) {
            continue;
        }
        let y = P.domain_min.y + (f32(k) + 0.5) * sy;
        let site = emptiest_face_site(y, min(sx, sy));
        if (!site.found) {
            continue;
        }
        let slot = atomicLoad(&state[S_N_TOTAL]) + atomicLoad(&state[S_N_NEW]);
        if (slot >= P.capacity) {
            atomicStore(&state[S_OVERFLOW], 1u);
            return;
        }
        atomicAdd(&state[S_N_NEW], 1u);
        var nq = sea_particle(site.at, P.sea_salinity, vp);
        nq.p = p_ref_at(site.at);
        dst[slot] = nq;
        sea.band[P.capacity + nn] = slot;
        nn = nn + 1u;
        sea.head.int_in = ds_add(sea.head.int_in, vp);
        sea.head.salt_in = ds_add(sea.head.salt_in, P.sea_salinity * vp);
        sea.head.inserted = ds_add(sea.head.inserted, vp);
        sea.head.inserted_count = sea.head.inserted_count + 1u;
        sea.band[face_due_at(k)] = bitcast<u32>(due - vp);
    }
}

fn face_sum_add(k: u32, c: u32, v: f32) {
    let at = face_sum_at(k, c);
    sea.band[at] = bitcast<u32>(bitcast<f32>(sea.band[at]) + v);
}

// Of the row's sites at height y (the band's columns), the one farthest from every
// particle near the face, if that is at least FACE_MIN_GAP spacings s.
fn emptiest_face_site(y: f32, s: f32) -> Site {
    var best = Site(false, vec2<f32>(0.0, 0.0));
    var best_d = 0.0;
    for (var col = 0u; col < P.sea_columns; col = col + 1u) {
        it = it + 1u;
        let at = vec2<f32>(inside_sea_wall((f32(col) + 0.5) * P.sea_sx), y);
        var clear = 3.0e38;
        for (var n = 0u; n < nn; n = n + 1u) {
            it = it + 1u;
            let q = dst[sea.band[P.capacity + n]];
            if (q.kind != DEAD) {
                clear = min(clear, length(q.pos - at));
            }
        }
        if (clear >= FACE_MIN_GAP * s && (!best.found || clear >= best_d)) {
            best = Site(true, at);
            best_d = clear;
        }
    }
    return best;
}

// src/sea.rs FACE_MIN_GAP
const FACE_MIN_GAP: f32 = 0.5;
