// The neighbour list and the grid: slots, margins, candidates near a point.
// neighbour-list slots per particle, set per scene (src/gpu/mod.rs, list_slots)
override NB: u32 = 64u;
// the neighbour list's margins (src/cpu/neighbours.rs HB_SLACK, src/cpu/mod.rs CELL_MARGIN)
const HB_SLACK: f32 = 1.02;
const CELL_MARGIN: f32 = 1.05;
// the sort's forecast of a step's displacement, 2 dt u_max times this (src/cpu/mod.rs)
const RESORT_SPEED_SLACK: f32 = 2.0;
// beyond this many natural steps ahead a target does not shorten the step (the CPU's
// limits::LANDING_SPLIT_MAX)
const LANDING_SPLIT_MAX: f32 = 1e6;

// how far particles may move from the list's build, the smallest h since then being
// hmin, before the list may miss a pair (src/cpu/neighbours.rs, Candidates::reach)
fn list_margin(hmin: f32) -> f32 {
    return (CELL_MARGIN - 1.0) * min(HB_SLACK * hmin, P.h_max);
}

fn pred(j: u32) -> Pred {
    return Pred(work[j].xs, work[j].us, work[j].s, work[j].eps_s, work[j].h_s);
}

// Neighbour-list entries (neighbours.wgsl): j | image code << 28.
const NB_J_MASK: u32 = 0x0fffffffu;

fn nb_entry(i: u32, sl: u32) -> vec2<u32> {
    let e = nbr[i * NB + sl];
    return vec2<u32>(e & NB_J_MASK, e >> 28u);
}

// The fluid particles within one grid cell (2.1 h_max, past every kernel's reach) of a
// point, at x* (`at_work`) or at the particles' positions, in id order (as
// src/cpu/sink.rs, candidates: the sums and choices over them do not depend on when
// either path sorted), for the single-invocation passes at points: the sinks and
// the head probes. The grid bins the particles where the last sort found them, and
// `spread` bounds how far any has moved since (moved_since_sort), so the search widens the
// cell block by it and the set does not depend on when the grid was sorted. More than
// MAX_CAND means the particles have clumped: the run stops with the neighbour-overflow
// error.
const MAX_CAND: u32 = 256u;
var<private> cand: array<u32, 256>;
var<private> n_cand: u32;

// particle j's position and h: at x* from the predictor's work, else the particles'
fn pos_of(j: u32, at_work: bool) -> vec2<f32> {
    if (at_work) {
        return work[j].xs;
    }
    return dst[j].pos;
}

fn h_of_slot(j: u32, at_work: bool) -> f32 {
    if (at_work) {
        return work[j].h_s;
    }
    return dst[j].h;
}

// the bound on the displacement since the sort: the steps before this one, and this one's
// to x* (x_new false) or to x^{n+1}; before the predictor, only the steps before
fn moved_since_sort(x_new: bool) -> f32 {
    let before = bitcast<f32>(atomicLoad(&state[S_MOVED_ACC]));
    if (x_new) {
        return before + bitcast<f32>(atomicLoad(&state[S_MOVED_STEP]));
    }
    return before + bitcast<f32>(atomicLoad(&state[S_MOVED_PRED]));
}

fn gather(p: vec2<f32>, at_work: bool, spread_in: f32) {
    // a blown-up step: as build_list, search no further than 4 cells, and stop the run
    // (flagged here too, so that a search that missed particles never goes unreported)
    var spread = spread_in;
    if (!(spread <= 4.0 * P.cell)) {
        spread = 4.0 * P.cell;
        atomicStore(&state[S_UNSTABLE], 1u);
        atomicStore(&state[S_UNSTABLE_ID], 0xffffffffu);
    }
    // (1e-4 of a cell over the f32 bound, which sums rounded per-step maxima)
    let ext = 1.0001 * P.cell + spread;
    let lo_c = cell_coords(p - vec2<f32>(ext, ext));
    let hi_c = cell_coords(p + vec2<f32>(ext, ext));
    let reach2 = P.cell * P.cell;
    n_cand = 0u;
    for (var row = lo_c.y; row <= hi_c.y; row = row + 1u) {
        let lo = cell_start[row * P.nx + lo_c.x];
        let hi = cell_start[row * P.nx + hi_c.x + 1u];
        for (var j = lo; j < hi; j = j + 1u) {
            if (dst[j].kind != FLUID) {
                continue;
            }
            let d = pos_of(j, at_work) - p;
            if (!(dot(d, d) < reach2)) {
                continue;
            }
            if (n_cand < MAX_CAND) {
                cand[n_cand] = j;
                n_cand = n_cand + 1u;
            } else {
                atomicStore(&state[S_NB_OVERFLOW], 1u);
            }
        }
    }
    // id order (insertion sort: a few dozen entries, one invocation)
    for (var a = 1u; a < n_cand; a = a + 1u) {
        let j = cand[a];
        let key = dst[j].id;
        var b = a;
        while (b > 0u && dst[cand[b - 1u]].id > key) {
            cand[b] = cand[b - 1u];
            b = b - 1u;
        }
        cand[b] = j;
    }
}
// ---- grid ----
fn cell_coords(x: vec2<f32>) -> vec2<u32> {
    var c = floor((x - P.grid_origin) / P.cell);
    // NaN-safe clamp: a NaN compares false, so it lands in cell 0
    var cx = 0.0;
    var cy = 0.0;
    if (c.x > 0.0) {
        cx = min(c.x, f32(P.nx - 1u));
    }
    if (c.y > 0.0) {
        cy = min(c.y, f32(P.ny - 1u));
    }
    return vec2<u32>(u32(cx), u32(cy));
}
