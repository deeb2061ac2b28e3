// Shared by every stage of the step: structs (each has a #[repr(C)] twin in src/params.rs,
// checked by a test with naga's layouter), bindings, the kernel, the material map, wall
// images and the Lennard-Jones wall force. Prepended to each stage's file.

struct Params {
    domain_min: vec2<f32>,
    domain_max: vec2<f32>,
    gravity: vec2<f32>,
    grid_origin: vec2<f32>,
    cell: f32,
    nx: u32,
    ny: u32,
    ncells: u32,
    h_factor: f32,
    dx: f32,
    h_max: f32,
    g_abs: f32,
    rho_f: f32,
    rho_s: f32,
    mu_f: f32,
    mu_s: f32,
    // per side (left, right, bottom, top): 0 no-slip, 1 free-slip, 2 open
    walls: vec4<u32>,
    wall_spacing: f32,
    r_c: f32,
    lj_floor: f32,
    sweeps: u32,
    drag_semi: u32,
    // 0 threshold-free, 1 threshold
    fs_mode: u32,
    fs_threshold: f32,
    n_media: u32,
    open_g_full_h2: f32,
    n_zones: u32,
    n_deletions: u32,
    capacity: u32,
    // 0 when adaptive
    dt_fixed: f32,
    cfl: f32,
    // min of the limits that depend on nothing (viscous, explicit drag, max_s)
    dt_static: f32,
    // dt <= open_coef / sqrt(H) when > 0; dt <= porous_coef / H when > 0
    open_coef: f32,
    porous_coef: f32,
    water_depth0: f32,
    // fixed-point unit (m^2) of the deleted-volume budget
    vol_unit: f32,
    // blow-up threshold 10 sqrt(g H0)
    speed_limit: f32,
    // salinity transport (src/cpu/dispersion.rs): on when salinity varies
    has_salt: u32,
    // 0 conservative pair weight, 1 the paper's
    salt_paper_weight: u32,
    // 0 calibrated tensor form, 1 the paper's harmonic form
    disp_harmonic: u32,
    molecular_diffusion: f32,
    open_disp_a: f32,
    open_disp_b: f32,
    // dt <= disp_coef / (D_m + disp_max u)
    disp_coef: f32,
    disp_max: f32,
    // correction gradient: 0 eq 29, 1 difference form with the repulsion capped at
    // rho repulsion_cap (src/cpu/correct.rs)
    grad_capped: u32,
    repulsion_cap: f32,
    // the cap applies to porous particles only (eps* < 1)
    cap_porous_only: u32,
    n_sinks: u32,
    // sea boundary (sea.wgsl, src/cpu/sea.rs): side 0 none, 1 left wall, 2 right wall
    sea_side: u32,
    sea_level: f32,
    sea_salinity: f32,
    sea_rho: f32,
    sea_c: f32,
    sea_lc: f32,
    sea_band_h: f32,
    sea_surface_ksum: f32,
    // the lattice held water enters on, and the band's columns
    sea_sx: f32,
    sea_sy: f32,
    sea_vp: f32,
    sea_columns: u32,
    // salinity transport every this many steps, with their summed dt (S_DISP_*)
    disp_every: u32,
    p_clamp: u32,
    // 1.0, which ds.wgsl multiplies its partial sums by (see there)
    one: f32,
    // particle shifting coefficient A (src/cpu/correct.rs, shift; 0: off)
    shift_a: f32,
    // density relaxation beta (src/cpu/divergence.rs; 0: off)
    density_relaxation: f32,
    // 0 the cubic spline (eq 12), 1 the Wendland C2 (src/kernel.rs)
    kernel: u32,
    // the repulsion's gain cap: a porous particle's repulsion pressure is at most
    // rho rep_stab h*^2 / (dt^2 s) (src/cpu/correct.rs; 0: off)
    rep_stab: f32,
    pad6: u32,
}

struct Particle {
    pos: vec2<f32>,
    vel: vec2<f32>,
    p: f32,
    c: f32,
    rho: f32,
    m: f32,
    vp: f32,
    eps: f32,
    invk: f32,
    h: f32,
    kind: u32,
    zone: u32,
    id: u32,
    // the fluid volume the particle was made with (sinks reduce vp and restore it)
    vp0: f32,
    // volume exchanged with a sea boundary since the particle entered its band
    sea_acc: f32,
    // h when the neighbour list was built (neighbours.wgsl; 0 before)
    h_list: f32,
}

struct Work {
    xs: vec2<f32>,
    us: vec2<f32>,
    eps_s: f32,
    invk_s: f32,
    h_s: f32,
    gfull_s: f32,
    s: f32,
    div: f32,
    a_diag: f32,
    ksum: f32,
    // sum over ghost pairs of a_ij rho_j g . (x_ghost - x_j), minus B_i (the constant
    // part of the Jacobi update)
    rhs: f32,
    // sink term Gamma_i (eq 9)
    gamma: f32,
    // a sea band's Gamma = sea_alpha (p - sea_p), and its volume rate V Gamma
    sea_alpha: f32,
    sea_p: f32,
    sea_q: f32,
    pad: f32,
}

// The predicted fields of a neighbour, read field by field: while a stage writes its own
// particle's div, a_diag or ksum, the others read only these.
struct Pred {
    xs: vec2<f32>,
    us: vec2<f32>,
    s: f32,
    eps_s: f32,
    h_s: f32,
}

struct Medium {
    bbox: vec4<f32>,
    eps: f32,
    invk: f32,
    ramp_width: f32,
    g_full_h2: f32,
    vert_start: u32,
    vert_count: u32,
    edge_start: u32,
    edge_count: u32,
    // longitudinal and transverse dispersivity, and the tensor form's calibration (a, b)
    disp_l: f32,
    disp_t: f32,
    disp_a: f32,
    disp_b: f32,
}

struct Zone {
    a: vec2<f32>,
    n: vec2<f32>,
    v: vec2<f32>,
    thickness: f32,
    salinity: f32,
    rho: f32,
    vp: f32,
    // 0 hydrostatic from `level`, 1 fixed `value`
    p_mode: u32,
    p_value: f32,
    // head-dependent inflow (sinks.wgsl, heads): speed = head_coef (H_b - H_t); 0 when
    // the velocity is fixed
    head_coef: f32,
    head_b: f32,
    head_offset: f32,
    probe_start: u32,
    probe_count: u32,
    // a staggered zone's row spacing, 0 otherwise: its lane k (along the unit tangent t,
    // lanes lane_w wide from a) converts lane_phase(k) row_s past the face
    row_s: f32,
    t: vec2<f32>,
    lane_w: f32,
    pad: u32,
}

// a point sink (sinks.wgsl); the budgets are sums hi + lo of two f32
struct Sink {
    pos: vec2<f32>,
    rate: f32,
    // 0 SPR, 1 MRPR_K, 2 MRPR_E, 3 CMR
    method: u32,
    zeta: f32,
    cycle: f32,
    salinity: f32,
    deleted: u32,
    int_q: vec2<f32>,
    extracted: vec2<f32>,
    salt: vec2<f32>,
    pad: vec2<f32>,
}

// the sea boundary's budgets, sums hi + lo of two f32 (src/cpu/sea.rs, SeaBudget)
struct SeaHead {
    int_out: vec2<f32>,
    int_in: vec2<f32>,
    deleted: vec2<f32>,
    inserted: vec2<f32>,
    held: vec2<f32>,
    held_salt: vec2<f32>,
    salt_in: vec2<f32>,
    salt_out: vec2<f32>,
    // the net fractions of the last step's inflow and outflow
    ppe: vec2<f32>,
    deleted_count: u32,
    inserted_count: u32,
}

struct SeaBuf {
    head: SeaHead,
    // scratch of the exchange: the band's particle indices from 0, the particles near
    // the wall from P.capacity (sea.wgsl collect)
    band: array<u32>,
}

struct Deletion {
    x0: f32,
    x1: f32,
    above: f32,
    // 1: remove only in a step that begins with more than (t_hi, t_lo) volume units in the
    // x-range (S_DEL_VOLUME + 2k, + 1; step.wgsl reduce), the start's volume plus slack
    hold: u32,
    t_lo: u32,
    t_hi: u32,
    pad: vec2<u32>,
}

const FLUID: u32 = 0u;
const INFLOW: u32 = 1u;
const DEAD: u32 = 2u;
const WG: u32 = 64u;
// kernel sum under which a particle is at the free surface and not shifted
// (src/cpu/correct.rs)
const SHIFT_SURFACE: f32 = 0.95;

// state words
const S_N_TOTAL: u32 = 0u;
const S_N_LIVE: u32 = 1u;
const S_N_NEW: u32 = 2u;
const S_OVERFLOW: u32 = 3u;
const S_UMAX: u32 = 4u;
const S_YMIN: u32 = 5u;
const S_YMAX: u32 = 6u;
const S_DEL_LO: u32 = 7u;
const S_DEL_HI: u32 = 8u;
const S_DEL_COUNT: u32 = 9u;
const S_UNSTABLE: u32 = 10u;
const S_UNSTABLE_ID: u32 = 11u;
const S_STEPS: u32 = 12u;
const S_DONE: u32 = 13u;
const S_TIME: u32 = 14u;
const S_DT: u32 = 15u;
const S_TARGET: u32 = 16u;
const S_DT_NATURAL: u32 = 17u;
const S_NEXT_ID: u32 = 18u;
const S_NB_OVERFLOW: u32 = 19u;
// steps since the salinity transport last ran, and their summed dt (f32 bits)
const S_DISP_STEPS: u32 = 20u;
const S_DISP_DT: u32 = 21u;
// The neighbour list's checks (neighbours.wgsl), for this step, reset by step_begin: the
// largest displacement x* - x^n, x^{n+1} - x* and x^{n+1} - x^n (f32 bits); an h grown
// past its hb at x* and at x^{n+1}; the smallest h at x^n or x* (f32 bits); whether the
// list was built again at x* and at x^{n+1}.
const S_MOVED_PRED: u32 = 22u;
const S_MOVED_NEW: u32 = 23u;
const S_MOVED_STEP: u32 = 24u;
const S_GROWN_PRED: u32 = 25u;
const S_GROWN_NEW: u32 = 26u;
const S_HMIN: u32 = 27u;
const S_RELISTED: u32 = 28u;
const S_RELISTED_NEW: u32 = 30u;
// rebuilds within a step, and sorts, over the run
const S_RELISTS: u32 = 29u;
const S_SORTS: u32 = 31u;
// The sort only when needed (step.wgsl, step_begin): whether this step sorts; a sort
// owed (set at the start); the displacement bound since the last sort (the sum of each
// step's largest, f32 bits) and the smallest h since then; whether the step's particles
// hold a dead one, and how many inflow particles they hold, now and at the last sort.
const S_SORT: u32 = 32u;
const S_MUST_SORT: u32 = 33u;
const S_MOVED_ACC: u32 = 34u;
const S_HMIN_ACC: u32 = 35u;
const S_ANY_DEAD: u32 = 36u;
const S_INFLOW_COUNT: u32 = 37u;
const S_INFLOW_AT_SORT: u32 = 38u;
// the most loop iterations one sea exchange invocation made (sea.wgsl)
const S_SEA_LOOPS: u32 = 39u;
// the sea band's and the near list's counts (sea.wgsl collect; the exchange clears them)
const S_SEA_BAND_N: u32 = 40u;
const S_SEA_NEAR_N: u32 = 41u;
// fluid volume (lo, hi words, units of P.vol_unit) in each volume-holding deletion zone
const S_DEL_VOLUME: u32 = 42u;
// deletion zones that may hold their volume, two of those words each (params.rs twin)
const MAX_HELD_DELETIONS: u32 = 8u;
// fluid particles whose repulsion the gain cap held this step (correct.wgsl; reset by
// step_begin), after the deletion zones' words
const S_GAIN_CAPPED: u32 = 58u;
const S_ZONE0: u32 = 64u;

@group(0) @binding(0) var<uniform> P: Params;
@group(0) @binding(1) var<storage, read_write> src: array<Particle>;
@group(0) @binding(2) var<storage, read_write> dst: array<Particle>;
@group(0) @binding(3) var<storage, read_write> work: array<Work>;
@group(0) @binding(4) var<storage, read_write> p_next: array<f32>;
@group(0) @binding(5) var<storage, read_write> cell_count: array<atomic<u32>>;
@group(0) @binding(6) var<storage, read_write> cell_start: array<u32>;
@group(0) @binding(7) var<storage, read_write> keyrank: array<vec2<u32>>;
@group(0) @binding(8) var<storage, read_write> state: array<atomic<u32>>;
@group(0) @binding(9) var<storage, read_write> media: array<Medium>;
@group(0) @binding(10) var<storage, read_write> verts: array<vec2<f32>>;
@group(0) @binding(11) var<storage, read_write> ramp_edges: array<vec4<f32>>;
@group(0) @binding(12) var<storage, read_write> zones: array<Zone>;
@group(0) @binding(13) var<storage, read_write> deletions: array<Deletion>;
@group(0) @binding(14) var<storage, read_write> args: array<u32>;
// neighbour candidates per particle: j | image code << 28, NB slots each
@group(0) @binding(15) var<storage, read_write> nbr: array<u32>;
@group(0) @binding(16) var<storage, read_write> nbr_count: array<u32>;
// the Laplacian coefficient a_ij = -A_ij of each neighbour slot (divergence), and the
// pressure the Jacobi sweeps read
@group(0) @binding(17) var<storage, read_write> coef: array<f32>;
@group(0) @binding(18) var<storage, read_write> p_cur: array<f32>;
// per particle (D_11, D_22, a, b) of the salinity transport
@group(0) @binding(19) var<storage, read_write> disp: array<vec4<f32>>;
@group(0) @binding(20) var<storage, read_write> sinks: array<Sink>;
@group(0) @binding(21) var<storage, read_write> sea: SeaBuf;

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

fn index(wid: vec3<u32>, nwg: vec3<u32>, lid: vec3<u32>) -> u32 {
    return (wid.y * nwg.x + wid.x) * WG + lid.x;
}

// state[w] = max(state[w], v) for v >= 0 (f32 bits order as u32 there); the load first
// spares most invocations the atomic
fn atomic_max_f(w: u32, v: f32) {
    if (v > bitcast<f32>(atomicLoad(&state[w]))) {
        atomicMax(&state[w], bitcast<u32>(v));
    }
}

fn atomic_min_f(w: u32, v: f32) {
    if (v < bitcast<f32>(atomicLoad(&state[w]))) {
        atomicMin(&state[w], bitcast<u32>(v));
    }
}

// the same for words that hold u32 order (ord of an f32 of any sign)
fn atomic_max_u(w: u32, v: u32) {
    if (v > atomicLoad(&state[w])) {
        atomicMax(&state[w], v);
    }
}

fn atomic_min_u(w: u32, v: u32) {
    if (v < atomicLoad(&state[w])) {
        atomicMin(&state[w], v);
    }
}

fn done() -> bool {
    return atomicLoad(&state[S_DONE]) != 0u;
}

// Whether invocation i has a live particle to work on in a step that is still running.
fn stepping(i: u32) -> bool {
    return i < atomicLoad(&state[S_N_LIVE]) && !done();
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

fn dt_now() -> f32 {
    return bitcast<f32>(atomicLoad(&state[S_DT]));
}

// this step runs the salinity transport (step_begin has counted it)
fn disp_due() -> bool {
    return atomicLoad(&state[S_DISP_STEPS]) >= P.disp_every;
}

// ---- kernel, support 2h: the cubic spline of eq 12 or the Wendland C2 (P.kernel;
// src/kernel.rs) ----
const PI: f32 = 3.14159265358979;

fn kw(r: f32, h: f32) -> f32 {
    let q = r / h;
    if (q >= 2.0) {
        return 0.0;
    }
    if (P.kernel == 1u) {
        let t = 1.0 - 0.5 * q;
        return 7.0 / (4.0 * PI * h * h) * t * t * t * t * (2.0 * q + 1.0);
    }
    let a = 15.0 / (7.0 * PI * h * h);
    if (q < 1.0) {
        return a * (2.0 / 3.0 - q * q + 0.5 * q * q * q);
    }
    let t = 2.0 - q;
    return a * t * t * t / 6.0;
}

fn dw_dr(r: f32, h: f32) -> f32 {
    let q = r / h;
    if (q >= 2.0) {
        return 0.0;
    }
    if (P.kernel == 1u) {
        let t = 1.0 - 0.5 * q;
        return -5.0 * 7.0 / (4.0 * PI * h * h * h) * q * t * t * t;
    }
    let a = 15.0 / (7.0 * PI * h * h * h);
    if (q < 1.0) {
        return a * (-2.0 * q + 1.5 * q * q);
    }
    let t = 2.0 - q;
    return -a * 0.5 * t * t;
}

fn density(c: f32) -> f32 {
    return P.rho_f + c * (P.rho_s - P.rho_f);
}

fn viscosity(c: f32) -> f32 {
    return P.mu_f + c * (P.mu_s - P.mu_f);
}

fn h_of(eps: f32) -> f32 {
    return P.h_factor * P.dx / sqrt(eps);
}

// ---- material map ----
struct Local {
    eps: f32,
    invk: f32,
    g_full_h2: f32,
    disp: vec2<f32>,
    disp_ab: vec2<f32>,
}

fn in_polygon(p: vec2<f32>, start: u32, count: u32) -> bool {
    var inside = false;
    var j = start + count - 1u;
    for (var i = start; i < start + count; i = i + 1u) {
        let a = verts[i];
        let b = verts[j];
        if ((a.y > p.y) != (b.y > p.y)) {
            let x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if (p.x < x) {
                inside = !inside;
            }
        }
        j = i;
    }
    return inside;
}

fn seg_dist(p: vec2<f32>, a: vec2<f32>, b: vec2<f32>) -> f32 {
    let v = b - a;
    let l2 = dot(v, v);
    var t = 0.0;
    if (l2 > 0.0) {
        t = clamp(dot(p - a, v) / l2, 0.0, 1.0);
    }
    return length(p - a - t * v);
}

fn material_at(p: vec2<f32>) -> Local {
    for (var k = 0u; k < P.n_media; k = k + 1u) {
        let m = media[k];
        if (p.x >= m.bbox.x && p.x <= m.bbox.z && p.y >= m.bbox.y && p.y <= m.bbox.w && in_polygon(p, m.vert_start, m.vert_count)) {
            return Local(m.eps, m.invk, m.g_full_h2, vec2<f32>(m.disp_l, m.disp_t), vec2<f32>(m.disp_a, m.disp_b));
        }
    }
    // open water: within a ramp width outside a ramp edge, eps and drag ramp from the
    // medium's values to open water (src/material.rs)
    var best_d = 1e30;
    var best = 0xffffffffu;
    for (var k = 0u; k < P.n_media; k = k + 1u) {
        let m = media[k];
        if (m.ramp_width <= 0.0) {
            continue;
        }
        var d = 1e30;
        for (var e = m.edge_start; e < m.edge_start + m.edge_count; e = e + 1u) {
            let ed = ramp_edges[e];
            d = min(d, seg_dist(p, ed.xy, ed.zw));
        }
        if (d < m.ramp_width && d < best_d) {
            best_d = d;
            best = k;
        }
    }
    if (best != 0xffffffffu) {
        let m = media[best];
        let t = 1.0 - best_d / m.ramp_width;
        return Local(1.0 + t * (m.eps - 1.0), t * m.invk, P.open_g_full_h2, t * vec2<f32>(m.disp_l, m.disp_t), vec2<f32>(P.open_disp_a, P.open_disp_b));
    }
    return Local(1.0, 0.0, P.open_g_full_h2, vec2<f32>(0.0, 0.0), vec2<f32>(P.open_disp_a, P.open_disp_b));
}

// ---- wall images (src/cpu/walls.rs) ----
struct Image {
    flip: vec2<f32>,
    // wall position per axis (used where flipped)
    w: vec2<f32>,
    visc_sign: vec2<f32>,
    // flip x | flip y << 1 | right wall << 2 | top wall << 3 (0: the particle itself)
    code: u32,
}

struct Images {
    m: array<Image, 9>,
    n: u32,
}

fn sign_x(kind: u32) -> vec2<f32> {
    if (kind == 0u) {
        return vec2<f32>(-1.0, -1.0);
    }
    return vec2<f32>(-1.0, 1.0);
}

fn sign_y(kind: u32) -> vec2<f32> {
    if (kind == 0u) {
        return vec2<f32>(-1.0, -1.0);
    }
    return vec2<f32>(1.0, -1.0);
}

fn make_images(x: vec2<f32>, reach: f32) -> Images {
    var out: Images;
    out.m[0] = Image(vec2<f32>(0.0, 0.0), vec2<f32>(0.0, 0.0), vec2<f32>(1.0, 1.0), 0u);
    var n = 1u;
    var xw: array<vec2<f32>, 2>;
    var xs: array<vec2<f32>, 2>;
    var xc: array<u32, 2>;
    var nx = 0u;
    var yw: array<vec2<f32>, 2>;
    var ys: array<vec2<f32>, 2>;
    var yc: array<u32, 2>;
    var ny = 0u;
    if (P.walls.x != 2u && x.x - P.domain_min.x < reach) {
        xw[nx] = vec2<f32>(P.domain_min.x, 0.0);
        xs[nx] = sign_x(P.walls.x);
        xc[nx] = 1u;
        nx = nx + 1u;
    }
    if (P.walls.y != 2u && P.domain_max.x - x.x < reach) {
        xw[nx] = vec2<f32>(P.domain_max.x, 0.0);
        xs[nx] = sign_x(P.walls.y);
        xc[nx] = 1u | 4u;
        nx = nx + 1u;
    }
    if (P.walls.z != 2u && x.y - P.domain_min.y < reach) {
        yw[ny] = vec2<f32>(0.0, P.domain_min.y);
        ys[ny] = sign_y(P.walls.z);
        yc[ny] = 2u;
        ny = ny + 1u;
    }
    if (P.walls.w != 2u && P.domain_max.y - x.y < reach) {
        yw[ny] = vec2<f32>(0.0, P.domain_max.y);
        ys[ny] = sign_y(P.walls.w);
        yc[ny] = 2u | 8u;
        ny = ny + 1u;
    }
    for (var a = 0u; a < nx; a = a + 1u) {
        out.m[n] = Image(vec2<f32>(1.0, 0.0), xw[a], xs[a], xc[a]);
        n = n + 1u;
    }
    for (var b = 0u; b < ny; b = b + 1u) {
        out.m[n] = Image(vec2<f32>(0.0, 1.0), yw[b], ys[b], yc[b]);
        n = n + 1u;
    }
    for (var a = 0u; a < nx; a = a + 1u) {
        for (var b = 0u; b < ny; b = b + 1u) {
            out.m[n] = Image(vec2<f32>(1.0, 1.0), vec2<f32>(xw[a].x, yw[b].y), xs[a] * ys[b], xc[a] | yc[b]);
            n = n + 1u;
        }
    }
    out.n = n;
    return out;
}

// The image a neighbour-list entry names (see make_images for the code).
fn image_of(code: u32) -> Image {
    var im: Image;
    im.code = code;
    im.flip = vec2<f32>(f32(code & 1u), f32((code >> 1u) & 1u));
    let right = (code & 4u) != 0u;
    let top = (code & 8u) != 0u;
    im.w = vec2<f32>(select(P.domain_min.x, P.domain_max.x, right), select(P.domain_min.y, P.domain_max.y, top));
    var sg = vec2<f32>(1.0, 1.0);
    if ((code & 1u) != 0u) {
        sg = sg * sign_x(select(P.walls.x, P.walls.y, right));
    }
    if ((code & 2u) != 0u) {
        sg = sg * sign_y(select(P.walls.z, P.walls.w, top));
    }
    im.visc_sign = sg;
    return im;
}

// Position of neighbour j at the predicted positions: the ghost of image `code` is
// mirrored in the frame that falls with dt^2 s_j g (src/cpu/mod.rs, At::fall), and g_off
// is g . (x_ghost - x_j), the hydrostatic continuation of its pressure, never below its
// particle's own (a ghost above a closed top keeps the top row's pressure).
// eta^2 / h^2 of the regularised 1 / (r^2 + eta^2) (src/kernel.rs ETA2)
const ETA2: f32 = 1e-6;

struct Seen {
    x: vec2<f32>,
    g_off: f32,
}

fn seen_at_predicted(code: u32, wj: Pred, dt: f32) -> Seen {
    if (code == 0u) {
        return Seen(wj.xs, 0.0);
    }
    let fall = dt * dt * wj.s * P.gravity;
    let base = wj.xs - fall;
    let m = img_point(image_of(code), base);
    return Seen(m + fall, max(dot(P.gravity, m - base), 0.0));
}

// A pair (i, j) at x_i - x_j = d with the mean smoothing length h_ij: `ok` when j is
// within 2 h_ij and not on top of i (src/cpu/mod.rs, for_neighbours).
struct Pair {
    d: vec2<f32>,
    r: f32,
    r2: f32,
    hij: f32,
    ok: bool,
}

fn pair(d: vec2<f32>, hi: f32, hj: f32) -> Pair {
    let hij = 0.5 * (hi + hj);
    let r2 = dot(d, d);
    let r = sqrt(r2);
    return Pair(d, r, r2, hij, r2 < 4.0 * hij * hij && r >= 1e-9 * hij);
}

fn is_identity(im: Image) -> bool {
    return im.flip.x == 0.0 && im.flip.y == 0.0;
}

fn img_point(im: Image, x: vec2<f32>) -> vec2<f32> {
    return select(x, 2.0 * im.w - x, im.flip != vec2<f32>(0.0, 0.0));
}

fn img_vel_free(im: Image, u: vec2<f32>) -> vec2<f32> {
    return select(u, -u, im.flip != vec2<f32>(0.0, 0.0));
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

// ---- Lennard-Jones wall force (eq 14) ----
fn lj_add(d: vec2<f32>, v_l: f32) -> vec2<f32> {
    let r2 = dot(d, d);
    let rc2 = P.r_c * P.r_c;
    if (r2 > 0.0 && r2 <= rc2) {
        let q2 = rc2 / r2;
        return v_l * (q2 * q2 - q2) / r2 * d;
    }
    return vec2<f32>(0.0, 0.0);
}

// src/cpu/walls.rs capped_wall_kick: the wall leaves a particle moving away along its
// force at most as fast as it approached (w, its velocity after the other forces, reversed)
// plus sqrt(lj_floor)
fn capped_wall_kick(a: vec2<f32>, w: vec2<f32>, dt: f32) -> vec2<f32> {
    let mag = length(a);
    if (mag == 0.0) {
        return a;
    }
    let wn = dot(w, a) / mag;
    let limit = max(max(-wn, 0.0) + sqrt(P.lj_floor) - wn, 0.0);
    if (mag * dt <= limit) {
        return a;
    }
    return a * (limit / (mag * dt));
}

fn lennard_jones(x: vec2<f32>, v_l: f32) -> vec2<f32> {
    var f = vec2<f32>(0.0, 0.0);
    let s = P.wall_spacing;
    let rc = P.r_c;
    let nxv = i32(round((P.domain_max.x - P.domain_min.x) / s));
    let nyv = i32(round((P.domain_max.y - P.domain_min.y) / s));
    let wys = array<f32, 2>(P.domain_min.y, P.domain_max.y);
    let wyk = array<u32, 2>(P.walls.z, P.walls.w);
    for (var w = 0; w < 2; w = w + 1) {
        if (wyk[w] == 2u || abs(x.y - wys[w]) > rc) {
            continue;
        }
        let k0 = max(i32(floor((x.x - rc - P.domain_min.x) / s)), 0);
        let k1 = min(i32(ceil((x.x + rc - P.domain_min.x) / s)), nxv);
        for (var k = k0; k <= k1; k = k + 1) {
            f = f + lj_add(vec2<f32>(x.x - (P.domain_min.x + f32(k) * s), x.y - wys[w]), v_l);
        }
    }
    let wxs = array<f32, 2>(P.domain_min.x, P.domain_max.x);
    let wxk = array<u32, 2>(P.walls.x, P.walls.y);
    let kb = select(1, 0, P.walls.z == 2u);
    let kt = select(nyv - 1, nyv, P.walls.w == 2u);
    for (var w = 0; w < 2; w = w + 1) {
        if (wxk[w] == 2u || abs(x.x - wxs[w]) > rc) {
            continue;
        }
        let k0 = max(i32(floor((x.y - rc - P.domain_min.y) / s)), kb);
        let k1 = min(i32(ceil((x.y + rc - P.domain_min.y) / s)), kt);
        for (var k = k0; k <= k1; k = k + 1) {
            f = f + lj_add(vec2<f32>(x.x - wxs[w], x.y - (P.domain_min.y + f32(k) * s)), v_l);
        }
    }
    return f;
}

// ordered u32 encoding of an f32 (monotone for all finite values), for atomicMin/Max
fn ord(v: f32) -> u32 {
    let b = bitcast<u32>(v);
    if ((b & 0x80000000u) != 0u) {
        return ~b;
    }
    return b | 0x80000000u;
}

fn unord(u: u32) -> f32 {
    if ((u & 0x80000000u) != 0u) {
        return bitcast<f32>(u & 0x7fffffffu);
    }
    return bitcast<f32>(~u);
}

// the 1 of ds.wgsl's two-sum, from the parameters: a value the compiler cannot see
fn ds_one() -> f32 {
    return P.one;
}
