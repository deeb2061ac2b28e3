//! The step's pipelines. Each stage's shader is the shared pieces it needs
//! (shaders/common/) and its own file; every binding that no function of the module writes
//! is declared read-only there (the access is read from naga's analysis of the module, so it
//! cannot drift from the code). Each entry point gets a pipeline whose layout holds only
//! the bindings it uses, and two bind groups (one per direction of the particles' swap).
//! The pipelines are built once per device and neighbour-list size (`cached`); the bind
//! groups once per simulation, over its buffers.

use super::upload::{Pool, Tables};
use crate::grid::Grid;
use crate::scene::Scene;
use std::collections::BTreeSet;
use std::sync::{Arc, Mutex};

/// The shared pieces of the stage shaders, by name.
pub const PIECES: &[(&str, &str)] = &[
    ("types", include_str!("../../shaders/common/types.wgsl")),
    ("state", include_str!("../../shaders/common/state.wgsl")),
    (
        "bindings",
        include_str!("../../shaders/common/bindings.wgsl"),
    ),
    ("atomics", include_str!("../../shaders/common/atomics.wgsl")),
    (
        "reference",
        include_str!("../../shaders/common/reference.wgsl"),
    ),
    ("list", include_str!("../../shaders/common/list.wgsl")),
    ("kernel", include_str!("../../shaders/common/kernel.wgsl")),
    (
        "material",
        include_str!("../../shaders/common/material.wgsl"),
    ),
    ("walls", include_str!("../../shaders/common/walls.wgsl")),
    ("ds", include_str!("../../shaders/common/ds.wgsl")),
];
/// Loop iterations in all after which lavapipe (llvmpipe's Vulkan) ends an invocation's
/// loops, silently (tests/gpu_shaders.rs two_float_sums_keep_their_low_word measured it: 65 535).
/// The sea exchange is one invocation; it walks the band (heap-sorted, m log m) and the
/// particles near the wall, not every particle, and counts its iterations (S_SEA_LOOPS)
/// so that a CPU adapter near the limit stops the run instead of going on wrong.
pub const CPU_ADAPTER_LOOPS: u32 = 65_535;

/// The pieces every stage takes: the structs, the state words, the bindings, the atomics,
/// the hydrostatic reference.
const BASE: [&str; 5] = ["types", "state", "bindings", "atomics", "reference"];

/// The stage shaders: the pieces each takes beyond `BASE`, and its own file (the prefix
/// sum stands alone).
pub const STAGES: &[(&str, &[&str], &str)] = &[
    (
        "grid_clear",
        &[],
        include_str!("../../shaders/grid_clear.wgsl"),
    ),
    (
        "grid_count",
        &["list"],
        include_str!("../../shaders/grid_count.wgsl"),
    ),
    (
        "grid_scatter",
        &[],
        include_str!("../../shaders/grid_scatter.wgsl"),
    ),
    (
        "neighbours",
        &["list", "walls"],
        include_str!("../../shaders/neighbours.wgsl"),
    ),
    ("step", &["list"], include_str!("../../shaders/step.wgsl")),
    (
        "predictor",
        &["list", "kernel", "material", "walls"],
        include_str!("../../shaders/predictor.wgsl"),
    ),
    (
        "divergence",
        &["list", "kernel", "walls"],
        include_str!("../../shaders/divergence.wgsl"),
    ),
    (
        "pressure",
        &["list"],
        include_str!("../../shaders/pressure.wgsl"),
    ),
    (
        "correct",
        &["list", "kernel", "material", "walls"],
        include_str!("../../shaders/correct.wgsl"),
    ),
    (
        "dispersion",
        &["list", "kernel", "material", "walls"],
        include_str!("../../shaders/dispersion.wgsl"),
    ),
    (
        "boundary",
        &["list", "kernel", "material", "ds"],
        include_str!("../../shaders/boundary.wgsl"),
    ),
    (
        "sinks",
        &["list", "kernel", "ds"],
        include_str!("../../shaders/sinks.wgsl"),
    ),
    (
        "sea",
        &["kernel", "material", "ds"],
        include_str!("../../shaders/sea.wgsl"),
    ),
];
pub const PREFIX_SUM: &str = include_str!("../../shaders/prefix_sum.wgsl");

/// The source of a stage as written: its pieces, then its own file (every binding
/// declared read_write).
fn written_source(name: &str) -> Option<String> {
    let (_, pieces, body) = STAGES.iter().find(|(n, _, _)| *n == name)?;
    let mut src = String::new();
    for piece in BASE.iter().chain(pieces.iter()) {
        let (_, text) = PIECES.iter().find(|(n, _)| n == piece)?;
        src.push_str(text);
        src.push('\n');
    }
    src.push_str(body);
    Some(src)
}

/// A module's bindings as naga's analysis finds them: those that some function of the
/// module writes (or uses atomically), and those each entry point uses, by entry name.
struct Reflection {
    written: BTreeSet<u32>,
    used: Vec<(String, BTreeSet<u32>)>,
    /// Whether the module takes the neighbour-list slots NB (the list's piece).
    has_nb: bool,
}

/// Parses and validates a module and reads its bindings' uses.
fn reflect(src: &str, name: &str) -> Result<Reflection, String> {
    let module = naga::front::wgsl::parse_str(src)
        .map_err(|e| format!("{name}: {}", e.emit_to_string(src)))?;
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)
    .map_err(|e| format!("{name}: {e:?}"))?;
    let binding = |h: naga::Handle<naga::GlobalVariable>| {
        module.global_variables[h]
            .binding
            .as_ref()
            .map(|b| b.binding)
    };
    let uses = |f: &naga::valid::FunctionInfo, mask: naga::valid::GlobalUse| {
        module
            .global_variables
            .iter()
            .filter(|(h, _)| f[*h].intersects(mask))
            .filter_map(|(h, _)| binding(h))
            .collect::<BTreeSet<u32>>()
    };
    let writes = naga::valid::GlobalUse::WRITE | naga::valid::GlobalUse::ATOMIC;
    let mut written = BTreeSet::new();
    for (h, _) in module.functions.iter() {
        written.extend(uses(&info[h], writes));
    }
    let mut used = Vec::new();
    for (k, ep) in module.entry_points.iter().enumerate() {
        written.extend(uses(info.get_entry_point(k), writes));
        used.push((
            ep.name.clone(),
            uses(info.get_entry_point(k), naga::valid::GlobalUse::all()),
        ));
    }
    let has_nb = module
        .overrides
        .iter()
        .any(|(_, o)| o.name.as_deref() == Some("NB"));
    Ok(Reflection {
        written,
        used,
        has_nb,
    })
}

/// `src` with the storage bindings that are not in `written` declared `read`.
fn read_only_where_only_read(src: &str, written: &BTreeSet<u32>) -> String {
    src.lines()
        .map(|line| match binding_of(line) {
            Some(b) if !written.contains(&b) => {
                line.replacen("var<storage, read_write>", "var<storage, read>", 1)
            }
            _ => line.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The binding number a line of the form `@group(0) @binding(N) var...` declares.
fn binding_of(line: &str) -> Option<u32> {
    let rest = line.trim_start().strip_prefix("@group(0) @binding(")?;
    rest[..rest.find(')')?].parse().ok()
}

/// A stage's module as it is built: its source, each binding that no function of the
/// module writes declared read-only, and its bindings' uses.
struct Module {
    name: &'static str,
    source: String,
    reflection: Reflection,
}

/// Every stage's module, parsed and analysed once per process (the sources are
/// compiled in): the device's limit, the tests and every device's pipelines read it.
fn modules() -> Result<&'static [Module], String> {
    static MODULES: std::sync::OnceLock<Result<Vec<Module>, String>> = std::sync::OnceLock::new();
    let built = MODULES.get_or_init(|| {
        STAGES
            .iter()
            .map(|(name, _, _)| {
                let src = written_source(name).expect("a stage");
                let reflection = reflect(&src, name)?;
                Ok(Module {
                    name,
                    source: read_only_where_only_read(&src, &reflection.written),
                    reflection,
                })
            })
            .collect()
    });
    built.as_deref().map_err(|e| e.clone())
}

/// The full source of a stage as it is built: its pieces and its own file, each binding
/// that no function of the module writes declared read-only.
pub fn stage_source(name: &str) -> Option<String> {
    let m = modules().ok()?.iter().find(|m| m.name == name)?;
    Some(m.source.clone())
}

/// Every entry point's bindings: (stage, entry, used bindings, those read-only: the uniform
/// and the storage buffers declared `read`).
/// Fails with the parser's or the validator's message for a shader that does not build.
#[allow(clippy::type_complexity)]
pub fn entry_bindings() -> Result<Vec<(String, String, BTreeSet<u32>, BTreeSet<u32>)>, String> {
    let mut out = Vec::new();
    for m in modules()? {
        let r = &m.reflection;
        for (entry, used) in &r.used {
            let read = used
                .iter()
                .copied()
                .filter(|b| !r.written.contains(b))
                .collect();
            out.push((m.name.to_string(), entry.clone(), used.clone(), read));
        }
    }
    Ok(out)
}

/// The most storage buffers one entry point binds (the device limit the step needs).
pub fn storage_buffers_needed() -> u32 {
    entry_bindings()
        .expect("the stage shaders build (tests/gpu_shaders.rs)")
        .iter()
        .map(|(_, _, used, _)| used.iter().filter(|&&b| b != UNIFORM).count() as u32)
        .max()
        .unwrap_or(0)
}

/// The binding of the parameters' uniform; every other binding is a storage buffer.
const UNIFORM: u32 = 0;
/// Bindings in all (shaders/common/bindings.wgsl).
pub(super) const BINDINGS: u32 = 22;

/// One entry point's pipeline, its bind group layout and the bindings that layout holds.
pub(super) struct Entry {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    bindings: Vec<u32>,
}

/// One entry point's pipeline with its two bind groups (particles a into b, b into a).
pub(super) struct Bound {
    pub(super) pipeline: wgpu::ComputePipeline,
    pub(super) groups: [wgpu::BindGroup; 2],
}

/// Declares `Entries<T>`, one T per entry point of the step's shaders, named by field,
/// with the stage module and the entry point each is built from.
macro_rules! entry_points {
    ($($field:ident: ($stage:literal, $entry:literal)),* $(,)?) => {
        pub(super) struct Entries<T> {
            $(pub(super) $field: T,)*
        }

        impl<T> Entries<T> {
            fn build(mut f: impl FnMut(&'static str, &'static str) -> T) -> Entries<T> {
                Entries { $($field: f($stage, $entry),)* }
            }

            fn map<U>(&self, mut f: impl FnMut(&T) -> U) -> Entries<U> {
                Entries { $($field: f(&self.$field),)* }
            }
        }
    };
}

entry_points! {
    args_total: ("step", "args_total"),
    args_live: ("step", "args_live"),
    reduce_clear: ("step", "reduce_clear"),
    reduce: ("step", "reduce"),
    step_begin: ("step", "step_begin"),
    step_end: ("step", "step_end"),
    grid_clear: ("grid_clear", "main"),
    grid_count: ("grid_count", "main"),
    grid_scatter: ("grid_scatter", "main"),
    carry: ("grid_scatter", "carry"),
    neighbours: ("neighbours", "main"),
    relist_predicted: ("neighbours", "at_predicted"),
    relist_new: ("neighbours", "at_new"),
    predictor: ("predictor", "main"),
    divergence: ("divergence", "main"),
    sweep: ("pressure", "sweep"),
    commit: ("pressure", "commit"),
    gradient: ("correct", "gradient"),
    advance: ("correct", "advance"),
    disp_coefficients: ("dispersion", "coefficients"),
    disp_rates: ("dispersion", "rates"),
    disp_apply: ("dispersion", "apply"),
    boundary: ("boundary", "main"),
    heads: ("boundary", "heads"),
    zone_collect: ("boundary", "zone_collect"),
    sink_source: ("sinks", "source"),
    sink_remove: ("sinks", "remove"),
    sea_flux: ("sea", "flux"),
    sea_collect: ("sea", "collect"),
    sea_exchange: ("sea", "exchange"),
    face_collect: ("sea", "face_collect"),
    face_exchange: ("sea", "face_exchange"),
}

/// The pipelines built on a device, by neighbour-list slots (the shaders' NB).
pub(super) type Cache = Arc<Mutex<Vec<(usize, Arc<Entries<Entry>>)>>>;

/// The pipelines for `nb` list slots on the context's device: built on first use, then
/// shared by every simulation on it.
pub(super) fn cached(ctx: &super::GpuContext, nb: usize) -> Arc<Entries<Entry>> {
    let mut cache = ctx.pipelines.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, e)) = cache.iter().find(|(n, _)| *n == nb) {
        return e.clone();
    }
    let built = Arc::new(build(&ctx.device, nb));
    cache.push((nb, built.clone()));
    built
}

/// Builds every entry point's pipeline for `nb` list slots.
fn build(device: &wgpu::Device, nb: usize) -> Entries<Entry> {
    let built = modules().expect("the stage shaders build (tests/gpu_shaders.rs)");
    let mut shaders: Vec<(&str, wgpu::ShaderModule)> = Vec::new();
    let constants = [("NB", nb as f64)];
    Entries::build(|stage, entry| {
        let m = built.iter().find(|m| m.name == stage).expect("a stage");
        if !shaders.iter().any(|(n, _)| *n == stage) {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(stage),
                source: wgpu::ShaderSource::Wgsl(m.source.as_str().into()),
            });
            shaders.push((stage, module));
        }
        let (_, module) = shaders.iter().find(|(n, _)| *n == stage).expect("built");
        let r = &m.reflection;
        let used = &r
            .used
            .iter()
            .find(|(e, _)| e == entry)
            .expect("an entry point")
            .1;
        let entries: Vec<wgpu::BindGroupLayoutEntry> = used
            .iter()
            .map(|&b| layout_entry(b, !r.written.contains(&b)))
            .collect();
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(entry),
            entries: &entries,
        });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(entry),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(entry),
            layout: Some(&pl),
            module,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions {
                // the list's slots, in the modules that take the list's piece
                constants: if r.has_nb { &constants } else { &[] },
                ..Default::default()
            },
            cache: None,
        });
        Entry {
            pipeline,
            layout,
            bindings: used.iter().copied().collect(),
        }
    })
}

/// A layout entry: the uniform, or a storage buffer, read-only or not.
fn layout_entry(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: if binding == UNIFORM {
                wgpu::BufferBindingType::Uniform
            } else {
                wgpu::BufferBindingType::Storage { read_only }
            },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// The fewest neighbour-list slots per particle (shaders/common/list.wgsl, NB).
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

/// Every entry point's pipeline with its bind groups over a simulation's buffers: the
/// buffers in the order of the bindings (shaders/common/bindings.wgsl), the particles'
/// two buffers swapped in the second group.
pub(super) fn bind(
    device: &wgpu::Device,
    pipes: &Entries<Entry>,
    pool: &Pool,
    tables: &Tables,
) -> Entries<Bound> {
    let [pa, pb] = &pool.particles;
    let buffers = |s: &wgpu::Buffer, d: &wgpu::Buffer| -> [wgpu::Buffer; BINDINGS as usize] {
        [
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
        ]
        .map(|b| b.clone())
    };
    let sides = [buffers(pa, pb), buffers(pb, pa)];
    pipes.map(|e| {
        let group = |bufs: &[wgpu::Buffer; BINDINGS as usize]| {
            let entries: Vec<wgpu::BindGroupEntry> = e
                .bindings
                .iter()
                .map(|&b| wgpu::BindGroupEntry {
                    binding: b,
                    resource: bufs[b as usize].as_entire_binding(),
                })
                .collect();
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: None,
                layout: &e.layout,
                entries: &entries,
            })
        };
        Bound {
            pipeline: e.pipeline.clone(),
            groups: [group(&sides[0]), group(&sides[1])],
        }
    })
}
