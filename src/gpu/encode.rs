//! Recording: a step's passes into a command encoder, in the CPU step's order, and the
//! start and end of a batch of steps (the GPU clock, the target and the sinks' rates).

use super::pipelines::Bound;
use super::{GpuSim, Stage};
use crate::backend::Pass;
use crate::params::{self, state};

/// Workgroup counts (x, y) for n invocations of 64, 2D above 65 535 groups.
pub fn groups_2d(n: usize) -> (u32, u32) {
    let g = n.div_ceil(64).max(1);
    let x = g.min(65_535);
    (x as u32, g.div_ceil(x) as u32)
}

/// A compute pass.
fn begin<'e>(enc: &'e mut wgpu::CommandEncoder, label: &'static str) -> wgpu::ComputePass<'e> {
    enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
        label: Some(label),
        timestamp_writes: None,
    })
}

impl GpuSim {
    /// Sets an entry point's pipeline and its bind group for this step's direction of
    /// the particles' swap.
    fn set(&self, pass: &mut wgpu::ComputePass, b: &Bound) {
        pass.set_pipeline(&b.pipeline);
        pass.set_bind_group(0, &b.groups[(self.recorded % 2) as usize], &[]);
    }

    fn dispatch_fixed(&self, pass: &mut wgpu::ComputePass, b: &Bound, n: usize) {
        self.set(pass, b);
        let (x, y) = groups_2d(n);
        pass.dispatch_workgroups(x, y, 1);
    }

    fn single(&self, pass: &mut wgpu::ComputePass, b: &Bound) {
        self.set(pass, b);
        pass.dispatch_workgroups(1, 1, 1);
    }

    fn indirect(&self, pass: &mut wgpu::ComputePass, b: &Bound) {
        self.set(pass, b);
        pass.dispatch_workgroups_indirect(&self.indirect, 0);
    }

    /// Records one step (or its first stages) into the encoder.
    pub(super) fn record_step(&mut self, enc: &mut wgpu::CommandEncoder, upto: Stage) {
        self.record_sort(enc);
        self.record_physics(enc, upto);
        self.recorded += 1;
        self.synced = false;
    }

    /// Records a step's stages up to the sort's: the dispatch arguments, the reduction
    /// and the cell counts, the scan, the scatter and the neighbour lists.
    fn record_sort(&self, enc: &mut wgpu::CommandEncoder) {
        let p = &self.pipes;
        {
            let mut pass = begin(enc, "args");
            self.single(&mut pass, &p.args_total);
        }
        enc.copy_buffer_to_buffer(&self.args, 0, &self.indirect, 0, 12);
        {
            let mut pass = begin(enc, "reduce and count");
            self.single(&mut pass, &p.reduce_clear);
            self.indirect(&mut pass, &p.reduce);
            self.single(&mut pass, &p.step_begin);
            self.dispatch_fixed(&mut pass, &p.grid_clear, self.ncells + 2);
            self.indirect(&mut pass, &p.grid_count);
        }
        self.scan.record(enc, None, &self.cell_start);
        {
            let mut pass = begin(enc, "scatter");
            self.indirect(&mut pass, &p.grid_scatter);
            self.indirect(&mut pass, &p.carry);
            self.single(&mut pass, &p.args_live);
        }
        enc.copy_buffer_to_buffer(&self.args, 0, &self.indirect, 0, 12);
        {
            let mut pass = begin(enc, "neighbours");
            self.indirect(&mut pass, &p.neighbours);
        }
    }

    /// Records the physics pass of a step: the passes of the scene's schedule after the
    /// sort (`backend::schedule`; the deletions' volumes and the sort are the sort pass's),
    /// up to the stage `upto`.
    fn record_physics(&self, enc: &mut wgpu::CommandEncoder, upto: Stage) {
        let p = &self.pipes;
        let mut pass = begin(enc, "physics");
        let mut relisted = false;
        for &step_pass in &self.schedule {
            if step_pass.stage() > upto {
                break;
            }
            if step_pass.stage() == Stage::Divergence && !relisted {
                // the list again at x* where the step moved a particle past its margin
                self.indirect(&mut pass, &p.relist_predicted);
                relisted = true;
            }
            match step_pass {
                Pass::OpenDeletions | Pass::Sort => {}
                Pass::Heads => {
                    // the flux-matched zones' particles, listed in parallel for the heads
                    // pass's one invocation
                    if self
                        .scene
                        .zones
                        .iter()
                        .any(crate::scene::InflowZone::flux_matched)
                    {
                        self.indirect(&mut pass, &p.zone_collect);
                    }
                    self.single(&mut pass, &p.heads);
                }
                Pass::Predictor => self.indirect(&mut pass, &p.predictor),
                Pass::SinkSource => self.single(&mut pass, &p.sink_source),
                Pass::Divergence => self.indirect(&mut pass, &p.divergence),
                Pass::Pressure => {
                    for _ in 0..self.sweeps {
                        self.indirect(&mut pass, &p.sweep);
                        self.indirect(&mut pass, &p.commit);
                    }
                }
                // a sea face of ghosts has no band, whose rates this books
                Pass::SeaFlux if self.scene.params.sea_wall.is_some() => {}
                Pass::SeaFlux => self.indirect(&mut pass, &p.sea_flux),
                Pass::Correct => {
                    self.indirect(&mut pass, &p.gradient);
                    self.indirect(&mut pass, &p.advance);
                }
                Pass::Dispersion => {
                    // and at x^{n+1}, where the transport runs
                    self.indirect(&mut pass, &p.relist_new);
                    self.indirect(&mut pass, &p.disp_coefficients);
                    self.indirect(&mut pass, &p.disp_rates);
                    self.indirect(&mut pass, &p.disp_apply);
                }
                Pass::SinkRemove => self.single(&mut pass, &p.sink_remove),
                Pass::SeaExchange if self.scene.params.sea_wall.is_some() => {
                    self.indirect(&mut pass, &p.face_collect);
                    self.single(&mut pass, &p.face_exchange);
                }
                Pass::SeaExchange => {
                    self.indirect(&mut pass, &p.sea_collect);
                    self.single(&mut pass, &p.sea_exchange);
                }
                Pass::Boundary => {
                    self.indirect(&mut pass, &p.boundary);
                    self.single(&mut pass, &p.step_end);
                }
            }
        }
    }

    pub(super) fn write_words(&self, at: usize, words: &[u32]) {
        self.ctx
            .queue
            .write_buffer(&self.state, (at * 4) as u64, bytemuck::cast_slice(words));
    }

    /// Starts a batch: the GPU clock restarts at 0 with the given target.
    pub(super) fn start_batch(&mut self, target: f64) {
        self.batch_target = target;
        let rel = if target.is_finite() {
            (target - self.time0) as f32
        } else {
            f32::MAX
        };
        self.write_words(state::STEPS, &[0, 0, 0f32.to_bits(), 0, rel.to_bits()]);
        // a batch does not cross a rate change (the run loop stops there)
        for (k, s) in self.scene.sink_specs.iter().enumerate() {
            let rate = s.rate_at(self.time0) as f32;
            let at = k * std::mem::size_of::<params::Sink>() + 8;
            self.ctx
                .queue
                .write_buffer(&self.sinks, at as u64, bytemuck::bytes_of(&rate));
        }
    }

    /// Ends a batch: folds the GPU clock into the f64 time.
    pub(super) fn end_batch(&mut self, st: &[u32]) {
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
}
