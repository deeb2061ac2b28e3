//! The GPU path: the CPU step's stages as WGSL compute passes on wgpu.
//!
//! Particles live in two storage buffers that swap roles every step (the counting sort
//! scatters from one into the other). dt, the clock, counters and budgets live in a GPU
//! state buffer, so many steps go into one submission; the CPU reads back the small state
//! after a batch (to learn whether the batch reached its target time) and the particles
//! only at output times. The scene decides which passes run: no ghosts without walls (the
//! image list is empty), no inflow or deletion work without zones.

pub mod context;
mod convert;
mod encode;
mod pipelines;
mod readback;
pub mod scan;
mod upload;

pub use context::GpuContext;
pub use convert::gpu_params;
pub use encode::groups_2d;
pub use pipelines::{
    entry_bindings, list_slots, stage_source, storage_buffers_needed, CPU_ADAPTER_LOOPS, NB_MIN,
    PIECES, PREFIX_SUM, STAGES,
};

use crate::case::TimeStep;
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::params::{state, Particle};
use crate::scene::Scene;
use pipelines::{Bound, Entries};
use scan::Scan;
use upload::{Pool, Tables};

pub use crate::backend::Stage;

/// The GPU backend.
pub struct GpuSim {
    ctx: GpuContext,
    /// Every entry point's pipeline with its bind groups.
    pipes: Entries<Bound>,
    scan: Scan,
    particles: [wgpu::Buffer; 2],
    work: wgpu::Buffer,
    state: wgpu::Buffer,
    sinks: wgpu::Buffer,
    sea: wgpu::Buffer,
    /// The inflow zones (a flux-matched zone's level moves there).
    zones: wgpu::Buffer,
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
    /// A sea face's rows (GpuParams::face_rows), whose accounts the sea buffer holds.
    face_rows: usize,
    sweeps: u32,
    /// The passes of a step (`backend::schedule`).
    schedule: Vec<crate::backend::Pass>,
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
        let (capacity, nb) = upload::pool_size(device, &scene, &grid, end_time)?;
        let vol_unit = p.dx * p.dx / (1u64 << 20) as f64;
        let gp = gpu_params(&scene, &grid, capacity, vol_unit);
        let (pool, scan) = upload::pool_buffers(&ctx, &scene, &grid, capacity, nb);
        let tables = upload::table_buffers(device, &scene, capacity, vol_unit, &gp)?;
        let pipes = pipelines::bind(device, &pipelines::cached(&ctx, nb), &pool, &tables);
        let staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("staging"),
            size: (capacity * std::mem::size_of::<Particle>()).max(state::WORDS * 4) as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let time0 = scene.state.time;
        let steps0 = scene.state.step;
        // the GPU counts inflow and deletion from zero: a resumed scene's budgets so far
        let base = Budgets {
            converted: scene.state.converted_count,
            inflow: scene.state.inflow_volume,
            deleted_count: scene.state.deleted_count,
            deleted: scene.state.deleted_volume,
        };
        let Pool {
            particles,
            work,
            state: state_buf,
            cell_start,
            nbr,
            nbr_count,
            ..
        } = pool;
        let Tables {
            sinks: sinks_buf,
            sea: sea_buf,
            zones: zones_buf,
            args,
            indirect,
            ..
        } = tables;
        let schedule = crate::backend::schedule(&scene);
        Ok(GpuSim {
            pipes,
            scan,
            particles,
            work,
            state: state_buf,
            sinks: sinks_buf,
            sea: sea_buf,
            zones: zones_buf,
            cell_start,
            nbr,
            nbr_count,
            args,
            indirect,
            staging,
            ncells: grid.cells(),
            capacity,
            nb,
            face_rows: gp.face_rows as usize,
            sweeps: p.sweeps,
            schedule,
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
