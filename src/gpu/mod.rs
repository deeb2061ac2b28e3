//! The GPU path: the CPU step's stages as WGSL compute passes on wgpu.
//!
//! Particles live in two storage buffers that swap roles every step (the counting sort
//! scatters from one into the other). dt, the clock, counters and budgets live in a GPU
//! state buffer, so many steps go into one submission; the CPU reads back the small state
//! after a batch (to learn whether the batch reached its target time) and the particles
//! only at output times. The scene decides which passes run: no ghosts without walls (the
//! image list is empty), no inflow or deletion work without zones.

pub mod context;
pub mod scan;

pub use context::GpuContext;

use crate::case::{Drag, FreeSurface, InflowPressure, TimeStep, WallKind};
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::limits::static_limits;
use crate::params::{self, state, Deletion, Medium, Particle, Work, Zone};
use crate::scene::{Scene, DEAD};
use scan::Scan;
use wgpu::util::DeviceExt;

/// The stage shaders, each prefixed by `common.wgsl` (the prefix sum stands alone).
pub const COMMON: &str = include_str!("../../shaders/common.wgsl");
/// Loop iterations in all after which lavapipe (llvmpipe's Vulkan) ends an invocation's
/// loops, silently (tests/gpu.rs two_float_sums_keep_their_low_word measured it: 65 535).
/// The sea exchange is one invocation; it walks the band (heap-sorted, m log m) and the
/// particles near the wall, not every particle, and counts its iterations (S_SEA_LOOPS)
/// so that a CPU adapter near the limit stops the run instead of going on wrong.
pub const CPU_ADAPTER_LOOPS: u32 = 65_535;
/// The two-f32 sum of the budgets (part of every stage, after common.wgsl).
pub const DS: &str = include_str!("../../shaders/ds.wgsl");
pub const STAGES: &[(&str, &str)] = &[
    ("grid_clear", include_str!("../../shaders/grid_clear.wgsl")),
    ("grid_count", include_str!("../../shaders/grid_count.wgsl")),
    (
        "grid_scatter",
        include_str!("../../shaders/grid_scatter.wgsl"),
    ),
    ("neighbours", include_str!("../../shaders/neighbours.wgsl")),
    ("step", include_str!("../../shaders/step.wgsl")),
    ("predictor", include_str!("../../shaders/predictor.wgsl")),
    ("divergence", include_str!("../../shaders/divergence.wgsl")),
    ("pressure", include_str!("../../shaders/pressure.wgsl")),
    ("correct", include_str!("../../shaders/correct.wgsl")),
    ("dispersion", include_str!("../../shaders/dispersion.wgsl")),
    ("boundary", include_str!("../../shaders/boundary.wgsl")),
    ("sinks", include_str!("../../shaders/sinks.wgsl")),
    ("sea", include_str!("../../shaders/sea.wgsl")),
];
pub const PREFIX_SUM: &str = include_str!("../../shaders/prefix_sum.wgsl");

/// The full source of a stage: common.wgsl, ds.wgsl, then the stage.
pub fn stage_source(name: &str) -> Option<String> {
    STAGES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, s)| format!("{COMMON}\n{DS}\n{s}"))
}

/// How far into a step to go (for the stage-by-stage comparison with the CPU).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Stage {
    Sort,
    Predictor,
    Divergence,
    Pressure,
    Correct,
    Full,
}

struct Pipelines {
    args_total: wgpu::ComputePipeline,
    args_live: wgpu::ComputePipeline,
    reduce_clear: wgpu::ComputePipeline,
    reduce: wgpu::ComputePipeline,
    step_begin: wgpu::ComputePipeline,
    step_end: wgpu::ComputePipeline,
    grid_clear: wgpu::ComputePipeline,
    grid_count: wgpu::ComputePipeline,
    grid_scatter: wgpu::ComputePipeline,
    neighbours: wgpu::ComputePipeline,
    carry: wgpu::ComputePipeline,
    relist_predicted: wgpu::ComputePipeline,
    relist_new: wgpu::ComputePipeline,
    predictor: wgpu::ComputePipeline,
    divergence: wgpu::ComputePipeline,
    sweep: wgpu::ComputePipeline,
    commit: wgpu::ComputePipeline,
    gradient: wgpu::ComputePipeline,
    advance: wgpu::ComputePipeline,
    disp_coefficients: wgpu::ComputePipeline,
    disp_rates: wgpu::ComputePipeline,
    disp_apply: wgpu::ComputePipeline,
    boundary: wgpu::ComputePipeline,
    sink_source: wgpu::ComputePipeline,
    sink_remove: wgpu::ComputePipeline,
    sea_flux: wgpu::ComputePipeline,
    sea_collect: wgpu::ComputePipeline,
    sea_exchange: wgpu::ComputePipeline,
    heads: wgpu::ComputePipeline,
}

const BINDINGS: u32 = 22;

/// The fewest neighbour-list slots per particle (shaders/common.wgsl, NB).
pub const NB_MIN: usize = 64;

/// Neighbour-list slots per particle for a scene: 1.5 times the most candidates a particle
/// has at the start (the CPU path's list, which the GPU's matches), in multiples of 16,
/// and at least NB_MIN. At h_factor 1.2 a particle has about 30; at 2, about 60.
/// (Counted on the particles in sort order: only their positions, h and kinds are copied,
/// not the scene.)
pub fn list_slots(scene: &Scene) -> usize {
    let p = &scene.params;
    let pt = &scene.particles;
    let mut grid = Grid::for_params(p);
    let order = grid.sort(&pt.x, &pt.y, &pt.kind);
    let take = |v: &[f64]| -> Vec<f64> { order.iter().map(|&k| v[k as usize]).collect() };
    let kind: Vec<u32> = order.iter().map(|&k| pt.kind[k as usize]).collect();
    let most =
        crate::grid::most_candidates(p, &grid, &take(&pt.x), &take(&pt.y), &take(&pt.h), &kind);
    (most * 3 / 2).div_ceil(16).max(NB_MIN / 16) * 16
}

fn layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    let entries: Vec<wgpu::BindGroupLayoutEntry> = (0..BINDINGS)
        .map(|b| wgpu::BindGroupLayoutEntry {
            binding: b,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: if b == 0 {
                    wgpu::BufferBindingType::Uniform
                } else {
                    wgpu::BufferBindingType::Storage { read_only: false }
                },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        })
        .collect();
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("eisph step"),
        entries: &entries,
    })
}

impl Pipelines {
    fn new(device: &wgpu::Device, bgl: &wgpu::BindGroupLayout, nb: usize) -> Pipelines {
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("eisph step"),
            bind_group_layouts: &[Some(bgl)],
            immediate_size: 0,
        });
        let module = |name: &str| {
            device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(name),
                source: wgpu::ShaderSource::Wgsl(stage_source(name).expect("a stage").into()),
            })
        };
        let constants = [("NB", nb as f64)];
        let mk = |m: &wgpu::ShaderModule, entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&pl),
                module: m,
                entry_point: Some(entry),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &constants,
                    ..Default::default()
                },
                cache: None,
            })
        };
        let step = module("step");
        let pressure = module("pressure");
        let correct = module("correct");
        let dispersion = module("dispersion");
        let sinks = module("sinks");
        let boundary = module("boundary");
        let sea = module("sea");
        let neighbours = module("neighbours");
        let scatter = module("grid_scatter");
        Pipelines {
            args_total: mk(&step, "args_total"),
            args_live: mk(&step, "args_live"),
            reduce_clear: mk(&step, "reduce_clear"),
            reduce: mk(&step, "reduce"),
            step_begin: mk(&step, "step_begin"),
            step_end: mk(&step, "step_end"),
            grid_clear: mk(&module("grid_clear"), "main"),
            grid_count: mk(&module("grid_count"), "main"),
            grid_scatter: mk(&scatter, "main"),
            carry: mk(&scatter, "carry"),
            neighbours: mk(&neighbours, "main"),
            relist_predicted: mk(&neighbours, "at_predicted"),
            relist_new: mk(&neighbours, "at_new"),
            predictor: mk(&module("predictor"), "main"),
            divergence: mk(&module("divergence"), "main"),
            sweep: mk(&pressure, "sweep"),
            commit: mk(&pressure, "commit"),
            gradient: mk(&correct, "gradient"),
            advance: mk(&correct, "advance"),
            disp_coefficients: mk(&dispersion, "coefficients"),
            disp_rates: mk(&dispersion, "rates"),
            disp_apply: mk(&dispersion, "apply"),
            boundary: mk(&boundary, "main"),
            heads: mk(&boundary, "heads"),
            sink_source: mk(&sinks, "source"),
            sink_remove: mk(&sinks, "remove"),
            sea_flux: mk(&sea, "flux"),
            sea_collect: mk(&sea, "collect"),
            sea_exchange: mk(&sea, "exchange"),
        }
    }
}

/// Workgroup counts (x, y) for n invocations of 64, 2D above 65 535 groups.
pub fn groups_2d(n: usize) -> (u32, u32) {
    let g = n.div_ceil(64).max(1);
    let x = g.min(65_535);
    (x as u32, g.div_ceil(x) as u32)
}

/// The GPU backend.
pub struct GpuSim {
    ctx: GpuContext,
    pipes: Pipelines,
    scan: Scan,
    bind: [wgpu::BindGroup; 2],
    particles: [wgpu::Buffer; 2],
    work: wgpu::Buffer,
    state: wgpu::Buffer,
    sinks: wgpu::Buffer,
    sea: wgpu::Buffer,
    cell_start: wgpu::Buffer,
    nbr: wgpu::Buffer,
    nbr_count: wgpu::Buffer,
    args: wgpu::Buffer,
    indirect: wgpu::Buffer,
    staging: wgpu::Buffer,
    ncells: usize,
    capacity: usize,
    /// Neighbour-list slots per particle (list_slots).
    nb: usize,
    sweeps: u32,
    has_salt: bool,
    vol_unit: f64,
    /// Steps recorded so far: the current particles are in particles[recorded % 2] after
    /// an even count... see `current`.
    recorded: u64,
    /// The host copy: constants, and the state as of the last sync.
    pub scene: Scene,
    synced: bool,
    /// Absolute time (f64) at the start of the current batch; the GPU clock is relative.
    time0: f64,
    /// The scene's budgets at the upload (zero but for a resumed scene), to which the
    /// GPU's own counts add.
    base: Budgets,
    /// Steps taken as of the last state read.
    steps0: u64,
    last_dt: f64,
    /// The absolute target time of the current batch (infinite when none).
    batch_target: f64,
}

fn to_gpu_sink(s: &crate::scene::SinkState) -> params::Sink {
    use crate::case::SinkMethod;
    let split = |v: f64| {
        let hi = v as f32;
        [hi, (v - hi as f64) as f32]
    };
    params::Sink {
        pos: [s.point[0] as f32, s.point[1] as f32],
        rate: s.rate as f32,
        method: match s.method {
            SinkMethod::Spr => 0,
            SinkMethod::MrprK => 1,
            SinkMethod::MrprE => 2,
            SinkMethod::Cmr => 3,
        },
        zeta: s.zeta as f32,
        cycle: s.cycle as f32,
        salinity: s.salinity as f32,
        deleted: s.deleted as u32,
        int_q: split(s.int_q),
        extracted: split(s.extracted),
        salt: split(s.salt),
        pad: [0.0; 2],
    }
}

fn to_gpu(scene: &Scene, i: usize) -> Particle {
    let pt = &scene.particles;
    Particle {
        pos: [pt.x[i] as f32, pt.y[i] as f32],
        vel: [pt.ux[i] as f32, pt.uy[i] as f32],
        p: pt.p[i] as f32,
        c: pt.c[i] as f32,
        rho: pt.rho[i] as f32,
        m: pt.m[i] as f32,
        vp: pt.vp[i] as f32,
        eps: pt.eps[i] as f32,
        invk: pt.inv_kappa[i] as f32,
        h: pt.h[i] as f32,
        kind: pt.kind[i],
        zone: pt.zone[i],
        id: pt.id[i],
        vp0: pt.vp0[i] as f32,
        sea_acc: pt.sea_acc[i] as f32,
        h_list: 0.0,
    }
}

/// GPU parameters of a scene; `capacity` is the particle pool's size.
pub fn gpu_params(scene: &Scene, grid: &Grid, capacity: usize, vol_unit: f64) -> params::Params {
    let p = &scene.params;
    let wall = |w: WallKind| match w {
        WallKind::NoSlip => 0,
        WallKind::FreeSlip => 1,
        WallKind::Open => 2,
    };
    let (dt_fixed, factors) = match p.dt {
        TimeStep::FixedS(dt) => (dt as f32, crate::case::AdaptiveDt::default()),
        TimeStep::Adaptive(f) => (0.0, f),
    };
    // the depth-free limits, and the coefficients of those that scale with the depth
    let mut dt_static = factors.max_s;
    let (mut open_coef, mut porous_coef) = (0.0f64, f64::INFINITY);
    for l in static_limits(p, &scene.materials, &factors, 1.0) {
        if l.name.starts_with("open water") {
            open_coef = l.dt;
        } else if l.name.starts_with("porous") {
            porous_coef = porous_coef.min(l.dt);
        } else {
            dt_static = dt_static.min(l.dt);
        }
    }
    if !porous_coef.is_finite() {
        porous_coef = 0.0;
    }
    params::Params {
        domain_min: [p.domain_min[0] as f32, p.domain_min[1] as f32],
        domain_max: [p.domain_max[0] as f32, p.domain_max[1] as f32],
        gravity: [p.gravity[0] as f32, p.gravity[1] as f32],
        grid_origin: [grid.origin[0] as f32, grid.origin[1] as f32],
        cell: grid.cell as f32,
        nx: grid.nx as u32,
        ny: grid.ny as u32,
        ncells: grid.cells() as u32,
        h_factor: p.h_factor as f32,
        dx: p.dx as f32,
        h_max: p.h_max as f32,
        g_abs: p.g_abs as f32,
        rho_f: p.rho_fresh as f32,
        rho_s: p.rho_salt as f32,
        mu_f: p.mu_fresh as f32,
        mu_s: p.mu_salt as f32,
        walls: [
            wall(p.walls[0]),
            wall(p.walls[1]),
            wall(p.walls[2]),
            wall(p.walls[3]),
        ],
        wall_spacing: p.wall_spacing as f32,
        r_c: p.r_c as f32,
        lj_floor: p.lj_floor as f32,
        sweeps: p.sweeps,
        drag_semi: (p.drag == Drag::SemiImplicit) as u32,
        fs_mode: match p.free_surface {
            FreeSurface::ThresholdFree => 0,
            FreeSurface::Threshold(_) => 1,
        },
        fs_threshold: match p.free_surface {
            FreeSurface::Threshold(t) => t as f32,
            FreeSurface::ThresholdFree => 0.0,
        },
        n_media: scene.materials.media.len() as u32,
        open_g_full_h2: scene.materials.open_g_full_h2 as f32,
        n_zones: scene.zones.len() as u32,
        n_deletions: scene.case.deletions.len() as u32,
        capacity: capacity as u32,
        dt_fixed,
        cfl: factors.cfl as f32,
        dt_static: dt_static as f32,
        open_coef: open_coef as f32,
        porous_coef: porous_coef as f32,
        water_depth0: p.water_depth as f32,
        vol_unit: vol_unit as f32,
        speed_limit: (10.0 * (p.g_abs * p.water_depth).sqrt()) as f32,
        has_salt: p.has_salt as u32,
        salt_paper_weight: (p.salt_weight == crate::case::SaltWeight::Paper) as u32,
        disp_harmonic: (p.dispersion_form == crate::case::DispersionForm::Harmonic) as u32,
        molecular_diffusion: p.molecular_diffusion as f32,
        open_disp_a: scene.materials.open_disp_ab[0] as f32,
        open_disp_b: scene.materials.open_disp_ab[1] as f32,
        disp_coef: (factors.dispersion * (p.h_factor * p.dx).powi(2) / p.disp_every as f64) as f32,
        disp_every: p.disp_every,
        disp_max: crate::limits::max_dispersivity(&scene.materials) as f32,
        grad_capped: p.repulsion_cap.is_finite() as u32,
        repulsion_cap: if p.repulsion_cap.is_finite() {
            p.repulsion_cap as f32
        } else {
            0.0
        },
        cap_porous_only: p.cap_porous_only as u32,
        n_sinks: scene.sinks.len() as u32,
        p_clamp: p.clamp_negative as u32,
        one: 1.0,
        shift_a: p.shifting as f32,
        kernel: p.kernel.gpu_id(),
        density_relaxation: p.density_relaxation as f32,
        rep_stab: p.rep_stab as f32,
        ..sea_params(scene)
    }
}

/// The sea boundary's part of the parameters (zero without one).
fn sea_params(scene: &Scene) -> params::Params {
    let Some(sea) = scene.case.sea else {
        return params::Params::default();
    };
    let (sx, sy, vp, columns) = crate::sea::insertion_lattice(scene, &sea);
    params::Params {
        sea_side: match sea.side {
            crate::case::Side::Left => 1,
            crate::case::Side::Right => 2,
        },
        sea_level: sea.level_m as f32,
        sea_salinity: sea.salinity as f32,
        sea_rho: scene.params.density(sea.salinity) as f32,
        sea_c: crate::sea::lattice_factor(scene, &sea) as f32,
        sea_lc: sea.exchange_length_spacings as f32,
        sea_band_h: sea.band_width_h as f32,
        sea_surface_ksum: crate::sea::SURFACE_KSUM as f32,
        sea_sx: sx as f32,
        sea_sy: sy as f32,
        sea_vp: vp as f32,
        sea_columns: columns as u32,
        ..Default::default()
    }
}

/// A sum hi + lo of two f32 for an f64.
fn split(v: f64) -> [f32; 2] {
    let hi = v as f32;
    [hi, (v - hi as f64) as f32]
}

fn to_gpu_sea(s: &crate::scene::SeaBudget) -> params::SeaHead {
    params::SeaHead {
        int_out: split(s.int_out),
        int_in: split(s.int_in),
        deleted: split(s.deleted),
        inserted: split(s.inserted),
        held: split(s.held),
        held_salt: split(s.held_salt),
        salt_in: split(s.salt_in),
        salt_out: split(s.salt_out),
        ppe: [s.ppe_in as f32, s.ppe_out as f32],
        deleted_count: s.deleted_count as u32,
        inserted_count: s.inserted_count as u32,
    }
}

/// Inflow and deletion budgets of a scene.
#[derive(Debug, Clone, Copy)]
struct Budgets {
    converted: u64,
    inflow: f64,
    deleted_count: u64,
    deleted: f64,
}

impl GpuSim {
    /// Uploads a scene. `end_time` sizes the inflow pool (the particles inflow zones can
    /// add by then).
    pub fn new(ctx: GpuContext, scene: Scene, end_time: f64) -> Result<GpuSim> {
        if scene.zones.len() > state::MAX_ZONES {
            return Err(Error::Invalid {
                field: "inflows".into(),
                reason: format!(
                    "the GPU path takes at most {} inflow zones",
                    state::MAX_ZONES
                ),
            });
        }
        let device = &ctx.device;
        let p = &scene.params;
        let grid = Grid::for_params(p);
        let n = scene.particles.len();
        let span = (end_time - scene.time).max(0.0);
        let extra: f64 = scene
            .zones
            .iter()
            .map(|z| {
                // a head-dependent zone at its largest speed (H_t at the floor)
                let rate = match &z.head {
                    Some(hd) => hd.speed(p.domain_min[1]) * z.face().0,
                    None => z.rate,
                };
                rate * span / z.vp * 1.05 + (z.cols * z.rows) as f64 + 16.0
            })
            .sum();
        // room for what a sea boundary's held water adds
        let sea_room = if scene.case.sea.is_some() {
            n / 8 + 64
        } else {
            0
        };
        let capacity = n + extra.ceil() as usize + 64 + sea_room;
        let nb = list_slots(&scene);
        let limits = device.limits();
        let bytes = (capacity * std::mem::size_of::<Particle>()).max(capacity * nb * 4) as u64;
        if bytes > limits.max_storage_buffer_binding_size || bytes > limits.max_buffer_size {
            return Err(Error::Gpu(format!(
                "{capacity} particles need {} MiB in their largest buffer (the neighbour lists), above this adapter's {} MiB per binding",
                bytes >> 20,
                limits.max_storage_buffer_binding_size >> 20
            )));
        }
        if grid.cells() + 2 > 16_000_000 {
            return Err(Error::Gpu(format!(
                "{} grid cells exceed the prefix sum's 16 million",
                grid.cells()
            )));
        }
        let vol_unit = p.dx * p.dx / (1u64 << 20) as f64;
        let gp = gpu_params(&scene, &grid, capacity, vol_unit);
        let usage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC;
        let mk = |label: &str, size: usize| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(256) as u64,
                usage,
                mapped_at_creation: false,
            })
        };
        let init = |label: &str, data: &[u8]| {
            let mut bytes = data.to_vec();
            // at least one element of any struct, for empty tables
            bytes.resize(bytes.len().max(256), 0);
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: &bytes,
                usage,
            })
        };
        let mut host: Vec<Particle> = (0..n).map(|i| to_gpu(&scene, i)).collect();
        host.resize(
            capacity,
            Particle {
                kind: DEAD,
                ..Default::default()
            },
        );
        let pa = init("particles a", bytemuck::cast_slice(&host));
        let pb = init("particles b", bytemuck::cast_slice(&host));
        let work = mk("work", capacity * std::mem::size_of::<Work>());
        let p_next = mk("p_next", capacity * 4);
        let cell_start = mk("cell_start", (grid.cells() + 2) * 4);
        let keyrank = mk("keyrank", capacity * 8);
        let nbr = mk("neighbours", capacity * nb * 4);
        let nbr_count = mk("neighbour counts", capacity * 4);
        let coef = mk("laplacian coefficients", capacity * nb * 4);
        let p_cur = mk("jacobi pressure", capacity * 4);
        let disp = mk("dispersion coefficients", capacity * 16);
        let mut words = vec![0u32; state::WORDS];
        words[state::N_TOTAL] = n as u32;
        words[state::NEXT_ID] = scene.next_id;
        words[state::DISP_STEPS] = scene.disp_steps;
        words[state::MUST_SORT] = 1;
        words[state::DISP_DT] = (scene.disp_dt as f32).to_bits();
        let state_buf = init("state", bytemuck::cast_slice(&words));
        // the cell counts are the scan's input, scanned in place on the steps that sort
        let scan = Scan::new(
            &ctx,
            grid.cells() + 2,
            Some(scan::Gate {
                buffer: &state_buf,
                index: state::SORT as u32,
            }),
        );
        let cell_count = scan.data().clone();
        // media, polygon vertices and ramp edges
        let mut media = Vec::new();
        let mut verts: Vec<[f32; 2]> = Vec::new();
        let mut edges: Vec<[f32; 4]> = Vec::new();
        for m in &scene.materials.media {
            media.push(Medium {
                bbox: [
                    m.bbox[0] as f32,
                    m.bbox[1] as f32,
                    m.bbox[2] as f32,
                    m.bbox[3] as f32,
                ],
                eps: m.eps as f32,
                invk: m.inv_kappa as f32,
                ramp_width: m.ramp_width as f32,
                g_full_h2: m.g_full_h2 as f32,
                vert_start: verts.len() as u32,
                vert_count: m.polygon.len() as u32,
                edge_start: edges.len() as u32,
                edge_count: m.ramp_edges.len() as u32,
                disp_l: m.dispersivity[0] as f32,
                disp_t: m.dispersivity[1] as f32,
                disp_a: m.disp_ab[0] as f32,
                disp_b: m.disp_ab[1] as f32,
            });
            verts.extend(m.polygon.iter().map(|v| [v[0] as f32, v[1] as f32]));
            edges.extend(m.ramp_edges.iter().map(|e| {
                [
                    e[0][0] as f32,
                    e[0][1] as f32,
                    e[1][0] as f32,
                    e[1][1] as f32,
                ]
            }));
        }
        // head probes after the polygon vertices
        let mut probe_at = Vec::new();
        for z in &scene.zones {
            probe_at.push(verts.len() as u32);
            if let Some(hd) = &z.head {
                verts.extend(hd.probes.iter().map(|v| [v[0] as f32, v[1] as f32]));
            }
        }
        let zones: Vec<Zone> = scene
            .zones
            .iter()
            .zip(&probe_at)
            .map(|(z, &probe_start)| {
                let (len, t) = z.face();
                Zone {
                    head_coef: z
                        .head
                        .as_ref()
                        .map(|hd| (hd.conductance_m2_s / (hd.length_m * hd.thickness_m)) as f32)
                        .unwrap_or(0.0),
                    head_b: z
                        .head
                        .as_ref()
                        .map(|hd| hd.boundary_head_m as f32)
                        .unwrap_or(0.0),
                    head_offset: z.head_offset as f32,
                    probe_start,
                    probe_count: z
                        .head
                        .as_ref()
                        .map(|hd| hd.probes.len() as u32)
                        .unwrap_or(0),
                    row_s: if z.staggered {
                        (z.thickness / z.rows as f64) as f32
                    } else {
                        0.0
                    },
                    t: [t[0] as f32, t[1] as f32],
                    lane_w: (len / z.cols as f64) as f32,
                    pad: 0,
                    a: [z.a[0] as f32, z.a[1] as f32],
                    n: [z.n[0] as f32, z.n[1] as f32],
                    v: [z.v[0] as f32, z.v[1] as f32],
                    thickness: z.thickness as f32,
                    salinity: z.salinity as f32,
                    rho: z.rho as f32,
                    vp: z.vp as f32,
                    p_mode: match z.pressure {
                        InflowPressure::Hydrostatic { .. } => 0,
                        InflowPressure::Fixed { .. } => 1,
                    },
                    p_value: match z.pressure {
                        InflowPressure::Hydrostatic { level_m } => level_m as f32,
                        InflowPressure::Fixed { pa } => pa as f32,
                    },
                }
            })
            .collect();
        // a resumed scene's particles are not the start's, whose volume a held deletion
        // zone keeps: the start's particles are seeded again, so that the threshold is
        // the uninterrupted run's, rounded as it rounds it
        let seeded;
        let start_pt = if scene.step > 0 && scene.deletion_hold.iter().any(|h| h.is_some()) {
            seeded = Scene::from_case(&scene.case)?;
            &seeded.particles
        } else {
            &scene.particles
        };
        let dels: Vec<Deletion> = scene
            .case
            .deletions
            .iter()
            .enumerate()
            .map(|(k, d)| {
                // the start's volume plus slack in the reduction's units, each particle
                // rounded as the reduction rounds it (f32 vp over f32 vol_unit)
                let t = match scene.deletion_hold[k] {
                    Some((_, slack)) => {
                        let pt = start_pt;
                        let units = |v: f64| ((v as f32) / (vol_unit as f32)).round() as u64;
                        let v0: u64 = (0..pt.len())
                            .filter(|&i| {
                                pt.kind[i] == crate::scene::FLUID
                                    && (pt.x[i] as f32) >= d.x_range_m[0] as f32
                                    && (pt.x[i] as f32) <= d.x_range_m[1] as f32
                            })
                            .map(|i| units(pt.vp[i]))
                            .sum();
                        v0 + units(slack)
                    }
                    None => 0,
                };
                Deletion {
                    x0: d.x_range_m[0] as f32,
                    x1: d.x_range_m[1] as f32,
                    above: d.above_y_m as f32,
                    hold: d.hold_volume as u32,
                    t_lo: t as u32,
                    t_hi: (t >> 32) as u32,
                    pad: [0; 2],
                }
            })
            .collect();
        let media_buf = init("media", bytemuck::cast_slice(&media));
        let verts_buf = init("verts", bytemuck::cast_slice(&verts));
        let edges_buf = init("ramp edges", bytemuck::cast_slice(&edges));
        let zones_buf = init("zones", bytemuck::cast_slice(&zones));
        let dels_buf = init("deletions", bytemuck::cast_slice(&dels));
        let sinks: Vec<params::Sink> = scene.sinks.iter().map(to_gpu_sink).collect();
        let sinks_buf = init("sinks", bytemuck::cast_slice(&sinks));
        let mut sea_words: Vec<u8> = bytemuck::bytes_of(&to_gpu_sea(&scene.sea)).to_vec();
        let sea_len = if scene.case.sea.is_some() {
            2 * capacity
        } else {
            1
        };
        sea_words.resize(sea_words.len() + 4 * sea_len, 0);
        let sea_buf = init("sea", &sea_words);
        let args = mk("args", 16);
        let indirect = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("indirect"),
            size: 16,
            usage: wgpu::BufferUsages::INDIRECT | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("params"),
            contents: bytemuck::bytes_of(&gp),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let bgl = layout(device);
        let pipes = Pipelines::new(device, &bgl, nb);
        let make_bg = |s: &wgpu::Buffer, d: &wgpu::Buffer| {
            let bufs: [&wgpu::Buffer; BINDINGS as usize] = [
                &uniform,
                s,
                d,
                &work,
                &p_next,
                &cell_count,
                &cell_start,
                &keyrank,
                &state_buf,
                &media_buf,
                &verts_buf,
                &edges_buf,
                &zones_buf,
                &dels_buf,
                &args,
                &nbr,
                &nbr_count,
                &coef,
                &p_cur,
                &disp,
                &sinks_buf,
                &sea_buf,
            ];
            let entries: Vec<wgpu::BindGroupEntry> = bufs
                .iter()
                .enumerate()
                .map(|(k, b)| wgpu::BindGroupEntry {
                    binding: k as u32,
                    resource: b.as_entire_binding(),
                })
                .collect();
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("eisph step"),
                layout: &bgl,
                entries: &entries,
            })
        };
        let bind = [make_bg(&pa, &pb), make_bg(&pb, &pa)];
        let staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("staging"),
            size: (capacity * std::mem::size_of::<Particle>()).max(state::WORDS * 4) as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let time0 = scene.time;
        let steps0 = scene.step;
        // the GPU counts inflow and deletion from zero: a resumed scene's budgets so far
        let base = Budgets {
            converted: scene.converted_count,
            inflow: scene.inflow_volume,
            deleted_count: scene.deleted_count,
            deleted: scene.deleted_volume,
        };
        Ok(GpuSim {
            pipes,
            scan,
            bind,
            particles: [pa, pb],
            work,
            state: state_buf,
            sinks: sinks_buf,
            sea: sea_buf,
            cell_start,
            nbr,
            nbr_count,
            args,
            indirect,
            staging,
            ncells: grid.cells(),
            capacity,
            nb,
            sweeps: p.sweeps,
            has_salt: p.has_salt,
            vol_unit,
            recorded: 0,
            scene,
            synced: true,
            time0,
            steps0,
            base,
            last_dt: 0.0,
            batch_target: f64::INFINITY,
            ctx,
        })
    }

    pub fn adapter(&self) -> String {
        self.ctx.describe()
    }

    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// The buffer that holds the current particles.
    fn current(&self) -> &wgpu::Buffer {
        // step k (0-based) scatters from particles[k % 2] into particles[(k + 1) % 2]
        &self.particles[(self.recorded % 2) as usize]
    }

    fn dispatch_fixed(pass: &mut wgpu::ComputePass, pipe: &wgpu::ComputePipeline, n: usize) {
        pass.set_pipeline(pipe);
        let (x, y) = groups_2d(n);
        pass.dispatch_workgroups(x, y, 1);
    }

    fn single(pass: &mut wgpu::ComputePass, pipe: &wgpu::ComputePipeline) {
        pass.set_pipeline(pipe);
        pass.dispatch_workgroups(1, 1, 1);
    }

    fn indirect(&self, pass: &mut wgpu::ComputePass, pipe: &wgpu::ComputePipeline) {
        pass.set_pipeline(pipe);
        pass.dispatch_workgroups_indirect(&self.indirect, 0);
    }

    /// Records one step (or its first stages) into the encoder.
    fn record_step(&mut self, enc: &mut wgpu::CommandEncoder, upto: Stage) {
        let bg = &self.bind[(self.recorded % 2) as usize];
        let p = &self.pipes;
        let n_sinks = self.scene.sinks.len();
        let has_heads = self.scene.zones.iter().any(|z| z.head.is_some());
        let has_sea = self.scene.case.sea.is_some();
        fn begin<'e>(
            enc: &'e mut wgpu::CommandEncoder,
            bg: &wgpu::BindGroup,
            label: &'static str,
        ) -> wgpu::ComputePass<'e> {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(label),
                timestamp_writes: None,
            });
            pass.set_bind_group(0, bg, &[]);
            pass
        }
        {
            let mut pass = begin(enc, bg, "args");
            Self::single(&mut pass, &p.args_total);
        }
        enc.copy_buffer_to_buffer(&self.args, 0, &self.indirect, 0, 12);
        {
            let mut pass = begin(enc, bg, "reduce and count");
            Self::single(&mut pass, &p.reduce_clear);
            self.indirect(&mut pass, &p.reduce);
            Self::single(&mut pass, &p.step_begin);
            Self::dispatch_fixed(&mut pass, &p.grid_clear, self.ncells + 2);
            self.indirect(&mut pass, &p.grid_count);
        }
        self.scan.record(enc, None, &self.cell_start);
        {
            let mut pass = begin(enc, bg, "scatter");
            self.indirect(&mut pass, &p.grid_scatter);
            self.indirect(&mut pass, &p.carry);
            Self::single(&mut pass, &p.args_live);
        }
        enc.copy_buffer_to_buffer(&self.args, 0, &self.indirect, 0, 12);
        {
            let mut pass = begin(enc, bg, "neighbours");
            self.indirect(&mut pass, &p.neighbours);
        }
        {
            let mut pass = begin(enc, bg, "physics");
            if upto >= Stage::Predictor && has_heads {
                Self::single(&mut pass, &p.heads);
            }
            if upto >= Stage::Predictor {
                self.indirect(&mut pass, &p.predictor);
            }
            if upto >= Stage::Divergence {
                // the list again at x* where the step moved a particle past its margin
                self.indirect(&mut pass, &p.relist_predicted);
                if n_sinks > 0 {
                    Self::single(&mut pass, &p.sink_source);
                }
                self.indirect(&mut pass, &p.divergence);
            }
            if upto >= Stage::Pressure {
                for _ in 0..self.sweeps {
                    self.indirect(&mut pass, &p.sweep);
                    self.indirect(&mut pass, &p.commit);
                }
                if has_sea {
                    self.indirect(&mut pass, &p.sea_flux);
                }
            }
            if upto >= Stage::Correct {
                self.indirect(&mut pass, &p.gradient);
                self.indirect(&mut pass, &p.advance);
            }
            if upto >= Stage::Full {
                if self.has_salt {
                    // and at x^{n+1}, where the transport runs
                    self.indirect(&mut pass, &p.relist_new);
                    self.indirect(&mut pass, &p.disp_coefficients);
                    self.indirect(&mut pass, &p.disp_rates);
                    self.indirect(&mut pass, &p.disp_apply);
                }
                if n_sinks > 0 {
                    Self::single(&mut pass, &p.sink_remove);
                }
                if has_sea {
                    self.indirect(&mut pass, &p.sea_collect);
                    Self::single(&mut pass, &p.sea_exchange);
                }
                self.indirect(&mut pass, &p.boundary);
                Self::single(&mut pass, &p.step_end);
            }
        }
        self.recorded += 1;
        self.synced = false;
    }

    fn write_words(&self, at: usize, words: &[u32]) {
        self.ctx
            .queue
            .write_buffer(&self.state, (at * 4) as u64, bytemuck::cast_slice(words));
    }

    fn read(&self, buf: &wgpu::Buffer, bytes: usize) -> Result<Vec<u8>> {
        self.read_at(buf, 0, bytes)
    }

    /// Reads `bytes` (at most the staging buffer's size) from `offset` in `buf`.
    fn read_at(&self, buf: &wgpu::Buffer, offset: usize, bytes: usize) -> Result<Vec<u8>> {
        let mut enc = self.ctx.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(buf, offset as u64, &self.staging, 0, bytes as u64);
        self.ctx.queue.submit(Some(enc.finish()));
        let slice = self.staging.slice(..bytes as u64);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.ctx
            .device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| Error::Gpu(format!("waiting for the device: {e}")))?;
        rx.recv()
            .map_err(|_| Error::Gpu("the read-back was dropped".into()))?
            .map_err(|e| Error::Gpu(format!("mapping the read-back: {e}")))?;
        let out = {
            let view = slice
                .get_mapped_range()
                .map_err(|e| Error::Gpu(format!("mapped range: {e}")))?;
            view.to_vec()
        };
        self.staging.unmap();
        Ok(out)
    }

    fn read_state(&self) -> Result<Vec<u32>> {
        Ok(bytemuck::cast_slice(&self.read(&self.state, state::WORDS * 4)?).to_vec())
    }

    /// Reads the current particles (all slots in use, dead ones included).
    pub fn read_particles(&self) -> Result<Vec<Particle>> {
        let st = self.read_state()?;
        let n = (st[state::N_TOTAL] as usize).min(self.capacity);
        let bytes = self.read(self.current(), n * std::mem::size_of::<Particle>())?;
        Ok(bytemuck::cast_slice(&bytes).to_vec())
    }

    /// Reads the per-particle work arrays (for the stage comparison).
    pub fn read_work(&self) -> Result<Vec<Work>> {
        let st = self.read_state()?;
        let n = (st[state::N_LIVE] as usize).min(self.capacity);
        let bytes = self.read(&self.work, n * std::mem::size_of::<Work>())?;
        Ok(bytemuck::cast_slice(&bytes).to_vec())
    }

    /// How many times a step rebuilt the neighbour list at x* or x^{n+1} (a particle moved
    /// past the list's margin, or an h grew past it), over the run.
    pub fn relists(&self) -> Result<u64> {
        Ok(self.read_state()?[state::RELISTS] as u64)
    }

    /// How many steps sorted the particles (the others kept the last sort's order and
    /// neighbour list), over the run.
    pub fn sorts(&self) -> Result<u64> {
        Ok(self.read_state()?[state::SORTS] as u64)
    }

    /// The most loop iterations one sea exchange made, over the run (CPU_ADAPTER_LOOPS).
    pub fn sea_loops(&self) -> Result<u32> {
        Ok(self.read_state()?[state::SEA_LOOPS])
    }

    /// Reads each live particle's neighbour list: entries j | image code << 28.
    pub fn read_neighbours(&self) -> Result<Vec<Vec<u32>>> {
        let st = self.read_state()?;
        let n = (st[state::N_LIVE] as usize).min(self.capacity);
        let counts: Vec<u32> = bytemuck::cast_slice(&self.read(&self.nbr_count, n * 4)?).to_vec();
        // in pieces of whole lists that fit the staging buffer
        let per = (self.staging.size() as usize / (self.nb * 4)).max(1);
        let mut all: Vec<u32> = Vec::with_capacity(n * self.nb);
        for a in (0..n).step_by(per) {
            let b = (a + per).min(n);
            let bytes = self.read_at(&self.nbr, a * self.nb * 4, (b - a) * self.nb * 4)?;
            all.extend_from_slice(bytemuck::cast_slice(&bytes));
        }
        Ok((0..n)
            .map(|i| all[i * self.nb..i * self.nb + (counts[i] as usize).min(self.nb)].to_vec())
            .collect())
    }

    /// Reads the cell starts of the last sort.
    pub fn read_cell_start(&self) -> Result<Vec<u32>> {
        let bytes = self.read(&self.cell_start, (self.ncells + 2) * 4)?;
        Ok(bytemuck::cast_slice(&bytes).to_vec())
    }

    fn check_state(&self, st: &[u32]) -> Result<()> {
        if st[state::OVERFLOW] != 0 {
            return Err(Error::Gpu(format!(
                "the inflow pool of {} particles is full; the run added more inflow than its end time allows for",
                self.capacity
            )));
        }
        if st[state::NB_OVERFLOW] != 0 {
            return Err(Error::Gpu(format!(
                "a particle has more than {} neighbour candidates (1.5 times the most at the start): the particles have clumped (an unstable run?)",
                self.nb
            )));
        }
        if self.ctx.info.device_type == wgpu::DeviceType::Cpu
            && st[state::SEA_LOOPS] >= CPU_ADAPTER_LOOPS - 512
        {
            return Err(Error::Gpu(format!(
                "the sea exchange made {} loop iterations in one invocation, and {} is a CPU adapter (lavapipe), which ends an invocation's loops after {CPU_ADAPTER_LOOPS} without a word: the band and its insertions would be wrong; run this scene with --backend cpu",
                st[state::SEA_LOOPS],
                self.ctx.info.name
            )));
        }
        if st[state::UNSTABLE] != 0 {
            return Err(Error::Unstable {
                time: self.time0 + f32::from_bits(st[state::TIME]) as f64,
                step: self.steps0 + st[state::STEPS] as u64,
                reason: match st[state::UNSTABLE_ID] {
                    // (a sink's or probe's search: no particle of its own)
                    u32::MAX => "a particle moved more than 4 grid cells since the sort".into(),
                    id => format!(
                        "particle {id} has a non-finite state, moves faster than 10 sqrt(g H), passed a closed wall or moved more than 4 grid cells since the sort"
                    ),
                },
            });
        }
        Ok(())
    }

    /// Starts a batch: the GPU clock restarts at 0 with the given target.
    fn start_batch(&mut self, target: f64) {
        self.batch_target = target;
        let rel = if target.is_finite() {
            (target - self.time0) as f32
        } else {
            f32::MAX
        };
        self.write_words(state::STEPS, &[0, 0, 0f32.to_bits(), 0, rel.to_bits()]);
        // a batch does not cross a rate change (the run loop stops there)
        for (k, s) in self.scene.case.sinks.iter().enumerate() {
            let rate = s.rate_at(self.time0) as f32;
            let at = k * std::mem::size_of::<params::Sink>() + 8;
            self.ctx
                .queue
                .write_buffer(&self.sinks, at as u64, bytemuck::bytes_of(&rate));
        }
    }

    /// Ends a batch: folds the GPU clock into the f64 time.
    fn end_batch(&mut self, st: &[u32]) {
        let rel = f32::from_bits(st[state::TIME]) as f64;
        let target = f32::from_bits(st[state::TARGET]) as f64;
        let natural = f32::from_bits(st[state::DT_NATURAL]) as f64;
        // a batch that reached its target ends on it: the f32 clock's round-off (under
        // 1e-3 of a step, shaders/step.wgsl) does not accumulate in the f64 time
        let landed = (target - rel).abs() < 1e-3 * natural + 1e-6 * target;
        self.time0 = if target < f32::MAX as f64 && landed && self.batch_target.is_finite() {
            self.batch_target
        } else {
            self.time0 + rel
        };
        self.steps0 += st[state::STEPS] as u64;
        self.last_dt = f32::from_bits(st[state::DT_NATURAL]) as f64;
    }

    /// Runs exactly `n` steps (no target time), in one submission.
    pub fn step_n(&mut self, n: u64) -> Result<()> {
        self.start_batch(f64::INFINITY);
        let mut enc = self.ctx.device.create_command_encoder(&Default::default());
        for _ in 0..n {
            self.record_step(&mut enc, Stage::Full);
        }
        self.ctx.queue.submit(Some(enc.finish()));
        let st = self.read_state()?;
        self.end_batch(&st);
        self.check_state(&st)
    }

    /// Runs one step up to a stage (for comparisons); the clock does not advance unless
    /// the stage is Full.
    pub fn partial_step(&mut self, upto: Stage) -> Result<()> {
        self.start_batch(f64::INFINITY);
        let mut enc = self.ctx.device.create_command_encoder(&Default::default());
        self.record_step(&mut enc, upto);
        self.ctx.queue.submit(Some(enc.finish()));
        let st = self.read_state()?;
        self.end_batch(&st);
        if upto < Stage::Full {
            // the step's end did not fold its displacement into the bound since the sort
            self.write_words(state::MUST_SORT, &[1]);
        }
        self.check_state(&st)
    }

    /// Brings the host scene up to date with the GPU.
    pub fn sync(&mut self) -> Result<()> {
        if self.synced {
            return Ok(());
        }
        let st = self.read_state()?;
        let parts = self.read_particles()?;
        let gs: Vec<params::Sink> = match self.scene.sinks.len() {
            0 => Vec::new(),
            n => bytemuck::cast_slice(
                &self.read(&self.sinks, n * std::mem::size_of::<params::Sink>())?,
            )
            .to_vec(),
        };
        let sea: Option<params::SeaHead> = match self.scene.case.sea {
            Some(_) => Some(*bytemuck::from_bytes(
                &self.read(&self.sea, std::mem::size_of::<params::SeaHead>())?,
            )),
            None => None,
        };
        let s = &mut self.scene;
        let mut np = crate::scene::Particles::default();
        for q in parts.iter().filter(|q| q.kind != DEAD) {
            np.push(
                q.pos[0] as f64,
                q.pos[1] as f64,
                [q.vel[0] as f64, q.vel[1] as f64],
                q.p as f64,
                q.c as f64,
                q.rho as f64,
                q.vp as f64,
                q.kind,
                q.zone,
                q.id,
            );
            let k = np.len() - 1;
            np.m[k] = q.m as f64;
            np.vp0[k] = q.vp0 as f64;
            np.sea_acc[k] = q.sea_acc as f64;
            np.eps[k] = q.eps as f64;
            np.inv_kappa[k] = q.invk as f64;
            np.h[k] = q.h as f64;
        }
        s.particles = np;
        s.time = self.time0;
        s.step = self.steps0;
        s.last_dt = self.last_dt;
        s.next_id = st[state::NEXT_ID];
        s.disp_steps = st[state::DISP_STEPS];
        s.disp_dt = f32::from_bits(st[state::DISP_DT]) as f64;
        s.gain_capped = st[state::GAIN_CAPPED] as u64;
        s.converted_count = self.base.converted;
        s.inflow_volume = self.base.inflow;
        for (z, zone) in s.zones.iter().enumerate() {
            let c = st[state::ZONE0 + z] as u64;
            s.converted_count += c;
            s.inflow_volume += c as f64 * zone.vp;
        }
        let t = s.time;
        for ((st_k, g), c) in s.sinks.iter_mut().zip(&gs).zip(&s.case.sinks) {
            let ds = |v: [f32; 2]| v[0] as f64 + v[1] as f64;
            st_k.rate = c.rate_at(t);
            st_k.zeta = g.zeta as f64;
            st_k.int_q = ds(g.int_q);
            st_k.extracted = ds(g.extracted);
            st_k.salt = ds(g.salt);
            st_k.cycle = g.cycle as f64;
            st_k.salinity = g.salinity as f64;
            st_k.deleted = g.deleted as u64;
        }
        if let Some(h) = sea {
            let ds = |v: [f32; 2]| v[0] as f64 + v[1] as f64;
            let b = &mut s.sea;
            b.int_out = ds(h.int_out);
            b.int_in = ds(h.int_in);
            b.deleted = ds(h.deleted);
            b.inserted = ds(h.inserted);
            b.held = ds(h.held);
            b.held_salt = ds(h.held_salt);
            b.salt_in = ds(h.salt_in);
            b.salt_out = ds(h.salt_out);
            b.ppe_in = h.ppe[0] as f64;
            b.ppe_out = h.ppe[1] as f64;
            b.deleted_count = h.deleted_count as u64;
            b.inserted_count = h.inserted_count as u64;
        }
        s.deleted_count = self.base.deleted_count + st[state::DEL_COUNT] as u64;
        s.deleted_volume = self.base.deleted
            + ((st[state::DEL_HI] as u64) << 32 | st[state::DEL_LO] as u64) as f64 * self.vol_unit;
        self.synced = true;
        Ok(())
    }
}

impl crate::backend::Backend for GpuSim {
    fn name(&self) -> String {
        format!("gpu ({})", self.ctx.describe())
    }

    fn step(&mut self, max_dt: f64) -> Result<f64> {
        let target = if max_dt.is_finite() {
            self.time0 + max_dt
        } else {
            f64::INFINITY
        };
        self.start_batch(target);
        let mut enc = self.ctx.device.create_command_encoder(&Default::default());
        self.record_step(&mut enc, Stage::Full);
        self.ctx.queue.submit(Some(enc.finish()));
        let st = self.read_state()?;
        self.end_batch(&st);
        self.check_state(&st)?;
        Ok(f32::from_bits(st[state::DT]) as f64)
    }

    /// No wall time per stage on the GPU (the passes run in one submission); the sorts and
    /// the list's rebuilds, when EISPH_PROFILE is set.
    fn profile(&self) -> Option<String> {
        std::env::var_os("EISPH_PROFILE")?;
        let st = self.read_state().ok()?;
        Some(format!(
            "  no per-stage times on the GPU; {} sorts, {} rebuilds of the neighbour list within a step",
            st[state::SORTS],
            st[state::RELISTS]
        ))
    }

    fn advance(&mut self, until: f64, max_steps: u64) -> Result<u64> {
        let mut taken = 0u64;
        while taken < max_steps && crate::backend::before(self.time0, until, 1e-9) {
            // batch size from the last step; the GPU stops by itself at the target (in f64,
            // where an infinite target saturates instead of overflowing)
            let guess = match self.scene.params.dt {
                TimeStep::FixedS(dt) => ((until - self.time0) / dt).ceil() + 1.0,
                TimeStep::Adaptive(_) if self.last_dt > 0.0 => {
                    ((until - self.time0) / self.last_dt).ceil() + 2.0
                }
                TimeStep::Adaptive(_) => 4.0,
            };
            let batch = (guess.clamp(1.0, 500.0) as u64).min(max_steps - taken);
            self.start_batch(until);
            let mut enc = self.ctx.device.create_command_encoder(&Default::default());
            for _ in 0..batch {
                self.record_step(&mut enc, Stage::Full);
            }
            self.ctx.queue.submit(Some(enc.finish()));
            let st = self.read_state()?;
            let n = st[state::STEPS] as u64;
            self.end_batch(&st);
            self.check_state(&st)?;
            taken += n;
            if n == 0 {
                break;
            }
        }
        Ok(taken)
    }

    fn time(&self) -> f64 {
        self.time0
    }

    fn scene(&mut self) -> Result<&Scene> {
        self.sync()?;
        Ok(&self.scene)
    }
}
