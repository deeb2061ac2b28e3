//! Read-back: GPU buffers copied through the staging buffer and mapped, the state's
//! checks, and the host scene brought up to date with the GPU (`GpuSim::sync`).

use super::{GpuSim, CPU_ADAPTER_LOOPS};
use crate::error::{Error, Result};
use crate::params::{self, state, GpuWork, Particle};
use crate::scene::DEAD;

impl GpuSim {
    /// The buffer that holds the current particles.
    fn current(&self) -> &wgpu::Buffer {
        // step k (0-based) scatters from particles[k % 2] into particles[(k + 1) % 2]
        &self.particles[(self.recorded % 2) as usize]
    }

    fn read(&self, buf: &wgpu::Buffer, bytes: usize) -> Result<Vec<u8>> {
        self.read_at(buf, 0, bytes)
    }

    /// The flux-matched zones' levels (shaders/boundary.wgsl, flux_matched), by zone.
    fn read_flux_matched_levels(&self) -> Result<Vec<(usize, f64)>> {
        let zones = &self.scene.zones;
        if !zones.iter().any(crate::scene::InflowZone::flux_matched) {
            return Ok(Vec::new());
        }
        let size = std::mem::size_of::<params::Zone>();
        let words = self.read(&self.zones, zones.len() * size)?;
        let table: &[params::Zone] = bytemuck::cast_slice(&words);
        Ok((0..zones.len())
            .filter(|&k| zones[k].flux_matched())
            .map(|k| (k, table[k].p_value as f64 + table[k].level_lo as f64))
            .collect())
    }

    /// A sea face's row accounts (shaders/sea.wgsl, face_due_at), where the scene has one.
    fn read_face_due(&self) -> Result<Option<Vec<f64>>> {
        if self.scene.params.sea_wall.is_none() {
            return Ok(None);
        }
        let rows = self.face_rows;
        if rows == 0 {
            return Ok(Some(Vec::new()));
        }
        let at = std::mem::size_of::<params::SeaHead>() + 4 * 2 * self.capacity;
        let words = self.read_at(&self.sea, at, 4 * rows)?;
        let due: &[f32] = bytemuck::cast_slice(&words);
        Ok(Some(due.iter().map(|&d| d as f64).collect()))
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

    pub(super) fn read_state(&self) -> Result<Vec<u32>> {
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
    pub fn read_work(&self) -> Result<Vec<GpuWork>> {
        let st = self.read_state()?;
        let n = (st[state::N_LIVE] as usize).min(self.capacity);
        let bytes = self.read(&self.work, n * std::mem::size_of::<GpuWork>())?;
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

    pub(super) fn check_state(&self, st: &[u32]) -> Result<()> {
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
                "the sea exchange or a flux-matched inflow zone made {} loop iterations in one invocation, and {} is a CPU adapter (lavapipe), which ends an invocation's loops after {CPU_ADAPTER_LOOPS} without a word: the exchange or the zone's level would be wrong; run this scene with --backend cpu",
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
                        "particle {id} has a non-finite state, moves faster than {} sqrt(g H), passed a closed wall or moved more than 4 grid cells since the sort",
                        crate::limits::BLOWUP_SPEED_FACTOR
                    ),
                },
            });
        }
        Ok(())
    }

    /// Brings the host scene up to date with the GPU.
    pub fn sync(&mut self) -> Result<()> {
        if self.synced {
            return Ok(());
        }
        let st = self.read_state()?;
        let parts = self.read_particles()?;
        let gs: Vec<params::Sink> = match self.scene.state.sinks.len() {
            0 => Vec::new(),
            n => bytemuck::cast_slice(
                &self.read(&self.sinks, n * std::mem::size_of::<params::Sink>())?,
            )
            .to_vec(),
        };
        let sea: Option<params::SeaHead> = match self.scene.sea_boundary {
            Some(_) => Some(*bytemuck::from_bytes(
                &self.read(&self.sea, std::mem::size_of::<params::SeaHead>())?,
            )),
            None => None,
        };
        let face_due = self.read_face_due()?;
        let levels = self.read_flux_matched_levels()?;
        let s = &mut self.scene;
        for (k, l) in levels {
            s.state.zone_levels[k] = l;
        }
        if let Some(due) = face_due {
            s.state.face_due = due;
        }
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
        s.state.time = self.time0;
        s.state.step = self.steps0;
        s.state.last_dt = self.last_dt;
        s.state.next_id = st[state::NEXT_ID];
        s.state.disp_steps = st[state::DISP_STEPS];
        s.state.disp_dt = f32::from_bits(st[state::DISP_DT]) as f64;
        s.state.gain_capped = st[state::GAIN_CAPPED] as u64;
        s.state.converted_count = self.base.converted;
        s.state.inflow_volume = self.base.inflow;
        for (z, zone) in s.zones.iter().enumerate() {
            let c = st[state::ZONE0 + z] as u64;
            s.state.converted_count += c;
            s.state.inflow_volume += c as f64 * zone.vp;
        }
        let t = s.state.time;
        for ((st_k, g), c) in s.state.sinks.iter_mut().zip(&gs).zip(&s.sink_specs) {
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
            let b = &mut s.state.sea;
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
        s.state.deleted_count = self.base.deleted_count + st[state::DEL_COUNT] as u64;
        s.state.deleted_volume = self.base.deleted
            + ((st[state::DEL_HI] as u64) << 32 | st[state::DEL_LO] as u64) as f64 * self.vol_unit;
        self.synced = true;
        Ok(())
    }
}
