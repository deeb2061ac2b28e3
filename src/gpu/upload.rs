//! Buffers and upload: the particle pool, the scene's tables and the parameters in GPU
//! buffers (the structs from super::convert).

use super::convert::{
    deletion_table, media_tables, to_gpu, to_gpu_sea, to_gpu_sink, zone_table, MediaTables,
};
use super::pipelines::list_slots;
use super::scan::{self, Scan};
use super::GpuContext;
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::params::{self, state, GpuWork, Particle};
use crate::scene::{Scene, DEAD};
use wgpu::util::DeviceExt;

/// The particle pool's size (the scene's particles, what the inflow zones can add by
/// `end_time` and room for a sea boundary's held water) and the neighbour-list slots per
/// particle, checked against the adapter's limits.
pub(super) fn pool_size(
    device: &wgpu::Device,
    scene: &Scene,
    grid: &Grid,
    end_time: f64,
) -> Result<(usize, usize)> {
    let p = &scene.params;
    let n = scene.particles.len();
    let span = (end_time - scene.state.time).max(0.0);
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
    let sea_room = if scene.sea_boundary.is_some() {
        n / 8 + 64
    } else {
        0
    };
    let capacity = n + extra.ceil() as usize + 64 + sea_room;
    let nb = list_slots(scene);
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
    Ok((capacity, nb))
}

/// The usage of the step's storage buffers.
fn usage() -> wgpu::BufferUsages {
    wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC
}

/// A zeroed storage buffer of `size` bytes, at least 256.
fn storage(device: &wgpu::Device, label: &str, size: usize) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(256) as u64,
        usage: usage(),
        mapped_at_creation: false,
    })
}

/// A storage buffer that holds `data`, padded with zeros to 256 bytes where shorter.
fn storage_init(device: &wgpu::Device, label: &str, data: &[u8]) -> wgpu::Buffer {
    let mut bytes = data.to_vec();
    // at least one element of any struct, for empty tables
    bytes.resize(bytes.len().max(256), 0);
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: &bytes,
        usage: usage(),
    })
}

/// The particle pool's buffers: the particles (two, which swap roles every step), the
/// per-particle work arrays and neighbour lists, the grid's cells and the GPU state.
pub(super) struct Pool {
    pub(super) particles: [wgpu::Buffer; 2],
    pub(super) work: wgpu::Buffer,
    pub(super) p_next: wgpu::Buffer,
    pub(super) cell_count: wgpu::Buffer,
    pub(super) cell_start: wgpu::Buffer,
    pub(super) keyrank: wgpu::Buffer,
    pub(super) state: wgpu::Buffer,
    pub(super) nbr: wgpu::Buffer,
    pub(super) nbr_count: wgpu::Buffer,
    pub(super) coef: wgpu::Buffer,
    pub(super) p_cur: wgpu::Buffer,
    pub(super) disp: wgpu::Buffer,
}

/// Uploads the scene's particles into a pool of `capacity` (dead slots after them), with
/// `nb` neighbour-list slots per particle, the state and the gated scan of the cell counts.
pub(super) fn pool_buffers(
    ctx: &GpuContext,
    scene: &Scene,
    grid: &Grid,
    capacity: usize,
    nb: usize,
) -> (Pool, Scan) {
    let device = &ctx.device;
    let n = scene.particles.len();
    let mk = |label: &str, size: usize| storage(device, label, size);
    let init = |label: &str, data: &[u8]| storage_init(device, label, data);
    let mut host: Vec<Particle> = (0..n).map(|i| to_gpu(scene, i)).collect();
    host.resize(
        capacity,
        Particle {
            kind: DEAD,
            ..Default::default()
        },
    );
    let pa = init("particles a", bytemuck::cast_slice(&host));
    let pb = init("particles b", bytemuck::cast_slice(&host));
    let work = mk("work", capacity * std::mem::size_of::<GpuWork>());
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
    words[state::NEXT_ID] = scene.state.next_id;
    words[state::DISP_STEPS] = scene.state.disp_steps;
    words[state::MUST_SORT] = 1;
    words[state::DISP_DT] = (scene.state.disp_dt as f32).to_bits();
    // the step before the first, as the CPU path's RunState::last_dt has it
    words[state::DT_NATURAL] = (scene.state.last_dt as f32).to_bits();
    let state_buf = init("state", bytemuck::cast_slice(&words));
    // the cell counts are the scan's input, scanned in place on the steps that sort
    let scan = Scan::new(
        ctx,
        grid.cells() + 2,
        Some(scan::Gate {
            buffer: &state_buf,
            index: state::SORT as u32,
        }),
    );
    let cell_count = scan.data().clone();
    let pool = Pool {
        particles: [pa, pb],
        work,
        p_next,
        cell_count,
        cell_start,
        keyrank,
        state: state_buf,
        nbr,
        nbr_count,
        coef,
        p_cur,
        disp,
    };
    (pool, scan)
}

/// The scene's tables (media, vertices and ramp edges, inflow and deletion zones, sinks,
/// the sea boundary's head and lists), the dispatch arguments and the parameters.
pub(super) struct Tables {
    pub(super) media: wgpu::Buffer,
    pub(super) verts: wgpu::Buffer,
    pub(super) edges: wgpu::Buffer,
    pub(super) zones: wgpu::Buffer,
    pub(super) dels: wgpu::Buffer,
    pub(super) sinks: wgpu::Buffer,
    pub(super) sea: wgpu::Buffer,
    pub(super) args: wgpu::Buffer,
    pub(super) indirect: wgpu::Buffer,
    pub(super) uniform: wgpu::Buffer,
}

/// Uploads the scene's tables (the sea's lists sized for a pool of `capacity`) and the
/// GPU parameters `gp`.
pub(super) fn table_buffers(
    device: &wgpu::Device,
    scene: &Scene,
    capacity: usize,
    vol_unit: f64,
    gp: &params::GpuParams,
) -> Result<Tables> {
    let mk = |label: &str, size: usize| storage(device, label, size);
    let init = |label: &str, data: &[u8]| storage_init(device, label, data);
    let MediaTables {
        media,
        verts,
        edges,
        probe_at,
    } = media_tables(scene);
    let zones = zone_table(scene, &probe_at);
    let dels = deletion_table(scene, vol_unit);
    let media_buf = init("media", bytemuck::cast_slice(&media));
    let verts_buf = init("verts", bytemuck::cast_slice(&verts));
    let edges_buf = init("ramp edges", bytemuck::cast_slice(&edges));
    let zones_buf = init("zones", bytemuck::cast_slice(&zones));
    let dels_buf = init("deletions", bytemuck::cast_slice(&dels));
    let sinks: Vec<params::Sink> = scene
        .state
        .sinks
        .iter()
        .zip(&scene.sink_specs)
        .map(to_gpu_sink)
        .collect();
    let sinks_buf = init("sinks", bytemuck::cast_slice(&sinks));
    let mut sea_words: Vec<u8> = bytemuck::bytes_of(&to_gpu_sea(&scene.state.sea)).to_vec();
    // the band's two lists, and a sea face's rows: their accounts and four sums each
    // (shaders/sea.wgsl, face_due_at)
    let rows = gp.face_rows as usize;
    let sea_len = if scene.sea_boundary.is_some() {
        2 * capacity + 5 * rows
    } else {
        1
    };
    let head = sea_words.len();
    sea_words.resize(head + 4 * sea_len, 0);
    if gp.face != 0 {
        for (k, d) in scene.state.face_due.iter().take(rows).enumerate() {
            let at = head + 4 * (2 * capacity + k);
            sea_words[at..at + 4].copy_from_slice(&(*d as f32).to_le_bytes());
        }
    }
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
        contents: bytemuck::bytes_of(gp),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    Ok(Tables {
        media: media_buf,
        verts: verts_buf,
        edges: edges_buf,
        zones: zones_buf,
        dels: dels_buf,
        sinks: sinks_buf,
        sea: sea_buf,
        args,
        indirect,
        uniform,
    })
}
