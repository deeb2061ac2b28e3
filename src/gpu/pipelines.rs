//! The step's pipelines: the shader sources (common.wgsl and ds.wgsl before each stage),
//! the bind group layout and the bind groups, one compute pipeline per entry point, and the
//! neighbour-list slots the shaders are built for (list_slots).

use super::upload::{Pool, Tables};
use crate::grid::Grid;
use crate::scene::Scene;

/// The stage shaders, each prefixed by `common.wgsl` (the prefix sum stands alone).
pub const COMMON: &str = include_str!("../../shaders/common.wgsl");
/// Loop iterations in all after which lavapipe (llvmpipe's Vulkan) ends an invocation's
/// loops, silently (tests/gpu_shaders.rs two_float_sums_keep_their_low_word measured it: 65 535).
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

pub(super) struct Pipelines {
    pub(super) args_total: wgpu::ComputePipeline,
    pub(super) args_live: wgpu::ComputePipeline,
    pub(super) reduce_clear: wgpu::ComputePipeline,
    pub(super) reduce: wgpu::ComputePipeline,
    pub(super) step_begin: wgpu::ComputePipeline,
    pub(super) step_end: wgpu::ComputePipeline,
    pub(super) grid_clear: wgpu::ComputePipeline,
    pub(super) grid_count: wgpu::ComputePipeline,
    pub(super) grid_scatter: wgpu::ComputePipeline,
    pub(super) neighbours: wgpu::ComputePipeline,
    pub(super) carry: wgpu::ComputePipeline,
    pub(super) relist_predicted: wgpu::ComputePipeline,
    pub(super) relist_new: wgpu::ComputePipeline,
    pub(super) predictor: wgpu::ComputePipeline,
    pub(super) divergence: wgpu::ComputePipeline,
    pub(super) sweep: wgpu::ComputePipeline,
    pub(super) commit: wgpu::ComputePipeline,
    pub(super) gradient: wgpu::ComputePipeline,
    pub(super) advance: wgpu::ComputePipeline,
    pub(super) disp_coefficients: wgpu::ComputePipeline,
    pub(super) disp_rates: wgpu::ComputePipeline,
    pub(super) disp_apply: wgpu::ComputePipeline,
    pub(super) boundary: wgpu::ComputePipeline,
    pub(super) sink_source: wgpu::ComputePipeline,
    pub(super) sink_remove: wgpu::ComputePipeline,
    pub(super) sea_flux: wgpu::ComputePipeline,
    pub(super) sea_collect: wgpu::ComputePipeline,
    pub(super) sea_exchange: wgpu::ComputePipeline,
    pub(super) heads: wgpu::ComputePipeline,
}

pub(super) const BINDINGS: u32 = 22;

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

pub(super) fn layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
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
    pub(super) fn new(device: &wgpu::Device, bgl: &wgpu::BindGroupLayout, nb: usize) -> Pipelines {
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

/// The step's two bind groups, one for each direction of the particles' swap (a into b,
/// then b into a), the buffers in the order of the bindings (shaders/common.wgsl).
pub(super) fn bind_groups(
    device: &wgpu::Device,
    bgl: &wgpu::BindGroupLayout,
    pool: &Pool,
    tables: &Tables,
) -> [wgpu::BindGroup; 2] {
    let make_bg = |s: &wgpu::Buffer, d: &wgpu::Buffer| {
        let bufs: [&wgpu::Buffer; BINDINGS as usize] = [
            &tables.uniform,
            s,
            d,
            &pool.work,
            &pool.p_next,
            &pool.cell_count,
            &pool.cell_start,
            &pool.keyrank,
            &pool.state,
            &tables.media,
            &tables.verts,
            &tables.edges,
            &tables.zones,
            &tables.dels,
            &tables.args,
            &pool.nbr,
            &pool.nbr_count,
            &pool.coef,
            &pool.p_cur,
            &pool.disp,
            &tables.sinks,
            &tables.sea,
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
            layout: bgl,
            entries: &entries,
        })
    };
    let [pa, pb] = &pool.particles;
    [make_bg(pa, pb), make_bg(pb, pa)]
}
