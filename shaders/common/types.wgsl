// The structs every stage shares (each has a #[repr(C)] twin in src/params.rs, checked
// by a test with naga's layouter), the particle kinds and the workgroup size.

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
    // a sea face of ghosts (sea.wgsl face_exchange, src/cpu/sea_face.rs): 0 none, 1 left, 2 right; its
    // exchange takes the sea_* lattice and salinity (sea_side stays 0)
    face: u32,
    // the hydrostatic reference (src/scene/reference.rs) where ref_on is 1
    ref_on: u32,
    ref_rho: f32,
    ref_level: f32,
    face_rows: u32,
    // open water's pressure lag when lag_coef > 0: dt <= lag_coef / lag_shape(H, lag_width)
    // (src/limits.rs OPEN_LAG)
    lag_coef: f32,
    lag_width: f32,
    pad8: u32,
    pad9: u32,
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
    // a flux-matched zone (p_mode 2; src/cpu/flux_zone.rs): its level p_value moves by
    // dt fm_coef (q - q_f); the column's density bins fm_bin high; the face fm_len long
    fm_coef: f32,
    fm_bin: f32,
    fm_len: f32,
    // the level is p_value + level_lo, two f32 (ds.wgsl), so that a step's change under
    // f32's resolution at the level is not lost
    level_lo: f32,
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
