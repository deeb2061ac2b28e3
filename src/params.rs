//! `#[repr(C)]` Pod twins of the WGSL structs in `shaders/common/types.wgsl`. A test checks each
//! one's size and field offsets against naga's layouter.

use bytemuck::{Pod, Zeroable};

/// The GPU's f32 constants of a scene (WGSL `Params`; the CPU's f64 ones are
/// `scene::Params`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, Default)]
pub struct GpuParams {
    pub domain_min: [f32; 2],
    pub domain_max: [f32; 2],
    pub gravity: [f32; 2],
    pub grid_origin: [f32; 2],
    pub cell: f32,
    pub nx: u32,
    pub ny: u32,
    pub ncells: u32,
    pub h_factor: f32,
    pub dx: f32,
    pub h_max: f32,
    pub g_abs: f32,
    pub rho_f: f32,
    pub rho_s: f32,
    pub mu_f: f32,
    pub mu_s: f32,
    pub walls: [u32; 4],
    pub wall_spacing: f32,
    pub r_c: f32,
    pub lj_floor: f32,
    pub sweeps: u32,
    pub drag_semi: u32,
    pub fs_mode: u32,
    pub fs_threshold: f32,
    pub n_media: u32,
    pub open_g_full_h2: f32,
    pub n_zones: u32,
    pub n_deletions: u32,
    pub capacity: u32,
    pub dt_fixed: f32,
    pub cfl: f32,
    pub dt_static: f32,
    pub open_coef: f32,
    pub porous_coef: f32,
    pub water_depth0: f32,
    pub vol_unit: f32,
    pub speed_limit: f32,
    pub has_salt: u32,
    pub salt_paper_weight: u32,
    pub disp_harmonic: u32,
    pub molecular_diffusion: f32,
    pub open_disp_a: f32,
    pub open_disp_b: f32,
    pub disp_coef: f32,
    pub disp_max: f32,
    pub grad_capped: u32,
    pub repulsion_cap: f32,
    pub cap_porous_only: u32,
    pub n_sinks: u32,
    /// Sea boundary (shaders/sea.wgsl): 0 none, 1 on the left wall, 2 on the right.
    pub sea_side: u32,
    pub sea_level: f32,
    pub sea_salinity: f32,
    pub sea_rho: f32,
    pub sea_c: f32,
    pub sea_lc: f32,
    pub sea_band_h: f32,
    pub sea_surface_ksum: f32,
    /// The lattice held water enters on (src/cpu/sea.rs, insertion_lattice).
    pub sea_sx: f32,
    pub sea_sy: f32,
    pub sea_vp: f32,
    pub sea_columns: u32,
    /// Salinity transport every this many steps (numerics.dispersion_every_steps).
    pub disp_every: u32,
    /// 1: p = max(p, 0) after each Jacobi sweep.
    pub p_clamp: u32,
    /// 1.0, read at run time by ds.wgsl's two-sum so that the compiler cannot fold it.
    pub one: f32,
    /// Particle shifting coefficient A (numerics.shifting; 0: off).
    pub shift_a: f32,
    /// Density relaxation beta (numerics.density_relaxation; 0: off).
    pub density_relaxation: f32,
    /// numerics.kernel: 0 the cubic spline, 1 the Wendland C2 (kernel::Kernel::gpu_id).
    pub kernel: u32,
    /// Repulsion gain cap's coefficient (scene::Params::rep_stab; 0: off).
    pub rep_stab: f32,
    /// A sea face of ghosts (shaders/sea.wgsl face_exchange, src/cpu/sea_face.rs): 0 none, 1 on the
    /// left wall, 2 on the right. Its exchange takes the sea_* lattice and salinity above
    /// (sea_side stays 0: the band's terms are off).
    pub face: u32,
    /// The hydrostatic reference (scene::Reference) where ref_on is 1: its density and
    /// level.
    pub ref_on: u32,
    pub ref_rho: f32,
    pub ref_level: f32,
    /// The face's rows of height sea_sy.
    pub face_rows: u32,
    /// Open water's pressure-lag limit when lag_coef > 0: dt <= lag_coef / lag_shape(H,
    /// lag_width) (limits::OPEN_LAG, limits::lag_shape).
    pub lag_coef: f32,
    pub lag_width: f32,
    pub pad8: u32,
    pub pad9: u32,
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, Default, PartialEq)]
pub struct Particle {
    pub pos: [f32; 2],
    pub vel: [f32; 2],
    pub p: f32,
    pub c: f32,
    pub rho: f32,
    pub m: f32,
    pub vp: f32,
    pub eps: f32,
    pub invk: f32,
    pub h: f32,
    pub kind: u32,
    pub zone: u32,
    pub id: u32,
    pub vp0: f32,
    /// Volume exchanged with a sea boundary since the particle entered its band.
    pub sea_acc: f32,
    /// h when the neighbour list was built (shaders/neighbours.wgsl).
    pub h_list: f32,
}

/// A particle's per-step work values on the GPU (WGSL `Work`; the CPU path's are the
/// arrays of `cpu::Work`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, Default)]
pub struct GpuWork {
    pub xs: [f32; 2],
    pub us: [f32; 2],
    pub eps_s: f32,
    pub invk_s: f32,
    pub h_s: f32,
    pub gfull_s: f32,
    pub s: f32,
    pub div: f32,
    pub a_diag: f32,
    pub ksum: f32,
    pub rhs: f32,
    pub gamma: f32,
    /// A sea band's Gamma = sea_alpha (p - sea_p), and its volume rate V Gamma.
    pub sea_alpha: f32,
    pub sea_p: f32,
    pub sea_q: f32,
    pub pad: f32,
}

/// The sea boundary's state (shaders/sea.wgsl, SeaHead), followed in its buffer by the
/// band's particle indices: budgets as sums hi + lo of two f32.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, Default)]
pub struct SeaHead {
    pub int_out: [f32; 2],
    pub int_in: [f32; 2],
    pub deleted: [f32; 2],
    pub inserted: [f32; 2],
    pub held: [f32; 2],
    pub held_salt: [f32; 2],
    pub salt_in: [f32; 2],
    pub salt_out: [f32; 2],
    pub ppe: [f32; 2],
    pub deleted_count: u32,
    pub inserted_count: u32,
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, Default)]
pub struct Medium {
    pub bbox: [f32; 4],
    pub eps: f32,
    pub invk: f32,
    pub ramp_width: f32,
    pub g_full_h2: f32,
    pub vert_start: u32,
    pub vert_count: u32,
    pub edge_start: u32,
    pub edge_count: u32,
    pub disp_l: f32,
    pub disp_t: f32,
    pub disp_a: f32,
    pub disp_b: f32,
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, Default)]
pub struct Zone {
    pub a: [f32; 2],
    pub n: [f32; 2],
    pub v: [f32; 2],
    pub thickness: f32,
    pub salinity: f32,
    pub rho: f32,
    pub vp: f32,
    pub p_mode: u32,
    pub p_value: f32,
    /// Head-dependent inflow (shaders/sinks.wgsl, heads): speed = head_coef (H_b - H_t),
    /// H_t the mean head at the probes verts[probe_start..+probe_count] plus head_offset;
    /// head_coef 0 for a zone of fixed velocity.
    pub head_coef: f32,
    pub head_b: f32,
    pub head_offset: f32,
    pub probe_start: u32,
    pub probe_count: u32,
    /// A staggered zone's row spacing (m), 0 otherwise: its lane k (along the unit
    /// tangent `t`, lanes `lane_w` wide from `a`) converts lane_phase(k) row_s past the face.
    pub row_s: f32,
    pub t: [f32; 2],
    pub lane_w: f32,
    /// A flux-matched zone (p_mode 2; src/cpu/flux_zone.rs): its level (p_value) moves by
    /// dt fm_coef (q - q_f), fm_coef = reach / (K response_s); the column's density bins
    /// are fm_bin high; the face is fm_len long.
    pub fm_coef: f32,
    pub fm_bin: f32,
    pub fm_len: f32,
    /// The level's low word: the level is the sum p_value + level_lo of two f32, so that a
    /// step's change under f32's resolution at the level is not lost.
    pub level_lo: f32,
    pub pad: u32,
}

/// A point sink and its budgets (shaders/sinks.wgsl). The budgets are unevaluated sums
/// hi + lo of two f32 (about 48 bits).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, Default)]
pub struct Sink {
    pub pos: [f32; 2],
    pub rate: f32,
    /// 0 SPR, 1 MRPR_K, 2 MRPR_E, 3 CMR
    pub method: u32,
    pub zeta: f32,
    pub cycle: f32,
    pub salinity: f32,
    pub deleted: u32,
    pub int_q: [f32; 2],
    pub extracted: [f32; 2],
    pub salt: [f32; 2],
    pub pad: [f32; 2],
}

/// Deletion zones that may hold their volume (the first ones; two state words each).
pub use crate::case::MAX_HELD_DELETIONS;
// their words (state::DEL_VOLUME on) end before the inflow zones' (state::ZONE0 on)
const _: () = assert!(state::DEL_VOLUME + 2 * MAX_HELD_DELETIONS <= state::ZONE0);

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, Default)]
pub struct Deletion {
    pub x0: f32,
    pub x1: f32,
    pub above: f32,
    /// 1: remove only in a step that begins with more than (t_hi, t_lo) volume units in
    /// the x-range (state words DEL_VOLUME + 2k, + 2k + 1), the start's volume plus slack.
    pub hold: u32,
    pub t_lo: u32,
    pub t_hi: u32,
    pub pad: [u32; 2],
}

/// The prefix sum's per-level uniform (shaders/prefix_sum.wgsl), padded to the 256-byte
/// dynamic-offset alignment.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, Default)]
pub struct Level {
    pub offset_in: u32,
    pub n_in: u32,
    pub offset_out: u32,
    /// The index of the gate word (shaders/prefix_sum.wgsl).
    pub gate: u32,
}

/// Indices into the GPU state words (shaders/common/state.wgsl, S_*).
pub mod state {
    pub const N_TOTAL: usize = 0;
    pub const N_LIVE: usize = 1;
    pub const OVERFLOW: usize = 3;
    pub const UMAX: usize = 4;
    pub const DEL_LO: usize = 7;
    pub const DEL_HI: usize = 8;
    pub const DEL_COUNT: usize = 9;
    pub const UNSTABLE: usize = 10;
    pub const UNSTABLE_ID: usize = 11;
    pub const STEPS: usize = 12;
    pub const DONE: usize = 13;
    pub const TIME: usize = 14;
    pub const DT: usize = 15;
    pub const TARGET: usize = 16;
    pub const DT_NATURAL: usize = 17;
    pub const NEXT_ID: usize = 18;
    pub const NB_OVERFLOW: usize = 19;
    pub const DISP_STEPS: usize = 20;
    pub const DISP_DT: usize = 21;
    pub const RELISTS: usize = 29;
    pub const SORTS: usize = 31;
    /// Whether this step sorts (step_begin); it gates the prefix scan.
    pub const SORT: usize = 32;
    pub const MUST_SORT: usize = 33;
    /// The most loop iterations one invocation of the sea exchange made.
    pub const SEA_LOOPS: usize = 39;
    /// Fluid volume in each volume-holding deletion zone's x-range at the step's start,
    /// two words (lo, hi) per zone from here (super::MAX_HELD_DELETIONS zones).
    pub const DEL_VOLUME: usize = 42;
    /// Fluid particles whose repulsion the gain cap held this step.
    pub const GAIN_CAPPED: usize = 58;
    /// The last step's natural step, for the flux-matched zones' levels.
    pub const DT_PREV: usize = 59;
    /// The particles the flux-matched zones' collect listed (boundary.wgsl zone_collect).
    pub const ZONE_LIST_N: usize = 60;
    pub const ZONE0: usize = 64;
    pub const WORDS: usize = 96;
    // the deletion zones' words, the gain cap's count and the zones' counts do not overlap
    const _: () =
        assert!(DEL_VOLUME + 2 * super::MAX_HELD_DELETIONS <= GAIN_CAPPED && ZONE_LIST_N < ZONE0);
    pub const MAX_ZONES: usize = WORDS - ZONE0;
}
