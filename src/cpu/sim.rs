//! The CPU backend: a scene with its grid, neighbour candidates and work arrays, and the
//! walk of a step's passes (`backend::schedule`), one stage module per pass.

use super::clock::{timed, StageClock};
use super::grid::Grid;
use super::{
    correct, dispersion, divergence, flux_zone, neighbours, predictor, pressure, sea, sink, zones,
    Work,
};
use crate::backend::Pass;
use crate::error::Result;
use crate::scene::Scene;

/// The CPU backend: a scene and its grid and work arrays.
pub struct CpuSim {
    pub scene: Scene,
    pub grid: Grid,
    /// Neighbour candidates (rebuilt by `sort`).
    pub cand: neighbours::Candidates,
    /// The grid must be built again before the next step: none yet, or a stage rebuilt
    /// the candidates from it within the step (see `ensure_candidates`).
    pub(super) must_sort: bool,
    /// The positions the grid binned the particles at (the last sort's).
    pub(super) binned: (Vec<f64>, Vec<f64>),
    /// Sorts so far, and rebuilds of the candidates within a step.
    pub sorts: u64,
    pub rebuilds: u64,
    pub work: Work,
    /// Wall time per stage, kept when EISPH_PROFILE is set (`eisph run` prints it).
    pub clock: Option<StageClock>,
    /// The passes of a step (`backend::schedule`).
    pub schedule: Vec<Pass>,
}

impl CpuSim {
    pub fn new(scene: Scene) -> CpuSim {
        let p = &scene.params;
        let grid = Grid::for_params(p);
        let schedule = crate::backend::schedule(&scene);
        CpuSim {
            schedule,
            scene,
            grid,
            cand: neighbours::Candidates::default(),
            must_sort: true,
            binned: (Vec::new(), Vec::new()),
            sorts: 0,
            rebuilds: 0,
            work: Work::default(),
            clock: std::env::var_os("EISPH_PROFILE").map(|_| StageClock::default()),
        }
    }

    /// One full step with the time step dt.
    pub fn step_with(&mut self, dt: f64) {
        for k in 0..self.schedule.len() {
            self.run_pass(self.schedule[k], dt);
        }
        self.scene.state.time += dt;
        self.scene.state.step += 1;
        self.scene.state.last_dt = dt;
    }

    /// One pass of a step of dt (`backend::Pass`), as the GPU's dispatches of it do.
    pub fn run_pass(&mut self, pass: Pass, dt: f64) {
        match pass {
            Pass::OpenDeletions => zones::open_deletions(&mut self.scene),
            Pass::Sort => {
                if timed!(self, "sort check", self.needs_sort(dt)) {
                    timed!(self, "sort", self.sort());
                }
            }
            Pass::Heads => timed!(self, "heads", {
                zones::heads(&mut self.scene);
                flux_zone::levels(&mut self.scene);
            }),
            Pass::Predictor => timed!(
                self,
                "predictor",
                predictor::run(&self.scene, &self.cand, &mut self.work, dt)
            ),
            Pass::SinkSource => timed!(self, "sink source", {
                let spread = self.moved_since_sort(&self.work.xs, &self.work.ys);
                sink::source(&mut self.scene, &self.grid, &mut self.work, spread)
            }),
            Pass::Divergence => {
                timed!(self, "sort check", self.ensure_candidates(true));
                timed!(
                    self,
                    "divergence",
                    divergence::run(&self.scene, &self.cand, &mut self.work, dt)
                );
            }
            Pass::Pressure => timed!(
                self,
                "pressure",
                pressure::run(&mut self.scene, &mut self.work, dt)
            ),
            Pass::SeaFlux => timed!(self, "sea", sea::flux(&self.scene, &mut self.work)),
            Pass::Correct => timed!(
                self,
                "correct",
                correct::run(&mut self.scene, &self.work, dt)
            ),
            Pass::Dispersion => {
                self.scene.state.disp_steps += 1;
                self.scene.state.disp_dt += dt;
                if self.scene.state.disp_steps >= self.scene.params.disp_every {
                    let span = self.scene.state.disp_dt;
                    timed!(self, "sort check", self.ensure_candidates(false));
                    timed!(
                        self,
                        "dispersion",
                        dispersion::run(&mut self.scene, &self.cand, span)
                    );
                    self.scene.state.disp_steps = 0;
                    self.scene.state.disp_dt = 0.0;
                }
            }
            Pass::SinkRemove => timed!(self, "sink remove", {
                let pt = &self.scene.particles;
                let spread = self.moved_since_sort(&pt.x, &pt.y);
                sink::remove(&mut self.scene, &self.grid, dt, spread)
            }),
            Pass::SeaExchange => {
                timed!(self, "sea", sea::exchange(&mut self.scene, &self.work, dt))
            }
            Pass::Boundary => timed!(self, "boundary", zones::run(&mut self.scene, dt)),
        }
    }
}

impl crate::backend::Backend for CpuSim {
    fn name(&self) -> String {
        "cpu".into()
    }
    fn step(&mut self, max_dt: f64) -> Result<f64> {
        let t0 = std::time::Instant::now();
        let natural = crate::cpu::timestep::dt(&self.scene);
        if let Some(c) = self.clock.as_mut() {
            c.add("time step", t0);
        }
        let dt = if matches!(self.scene.params.dt, crate::case::TimeStep::Adaptive(_)) {
            crate::cpu::timestep::landing(natural, max_dt.max(1e-12))
        } else {
            natural
        };
        self.step_with(dt);
        // report the step the limits allow, not one shortened to land on an output time
        self.scene.state.last_dt = natural;
        let t0 = std::time::Instant::now();
        self.check()?;
        if let Some(c) = self.clock.as_mut() {
            c.add("check", t0);
        }
        Ok(dt)
    }
    fn time(&self) -> f64 {
        self.scene.state.time
    }
    fn profile(&self) -> Option<String> {
        self.clock.as_ref().map(|c| {
            format!(
                "{}\n  {} sorts, {} rebuilds of the neighbour list within a step",
                c.report().trim_end(),
                self.sorts,
                self.rebuilds
            )
        })
    }
    fn scene(&mut self) -> Result<&Scene> {
        Ok(&self.scene)
    }
    fn sort_state(&self) -> Option<crate::backend::SortState> {
        CpuSim::sort_state(self)
    }
}
