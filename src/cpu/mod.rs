//! The CPU reference step: the same stages, in the same order, as the GPU passes in
//! `shaders/`, one module per stage. All arithmetic in f64.
//!
//! One step (Appendix A of the paper, as docs/method.md describes it):
//! 1. `grid`: counting sort of the particles into cells of at least 2 h_max.
//! 2. `predictor`: u* from viscosity, gravity, drag and the wall force; x*; eps*, h* at x*.
//! 3. `divergence`: div u*, the Laplacian diagonal and the kernel sums at x*.
//! 4. `pressure`: Jacobi sweeps of eq 28 with the free-surface rule.
//! 5. `correct`: u^{n+1} from the pressure gradient (eq 29), x^{n+1} (eq 30).
//! 6. `dispersion`: salinity transport, then density and mass (only where salinity varies;
//!    every numerics.dispersion_every_steps steps, with their summed dt).
//! 7. `sink` (when the scene has sinks): Gamma after the predictor; removal here.
//! 8. `boundary`: inflow particles that left their zone become fluid and are refilled;
//!    deletion zones remove particles.

pub mod correct;
pub mod dispersion;
pub mod divergence;
pub mod zones;
pub use crate::grid;
pub mod neighbours;
pub mod predictor;
pub mod pressure;
pub mod sea;
pub mod sink;
pub use crate::limits as timestep;
pub mod walls;

use crate::backend::Pass;
use crate::error::{Error, Result};
use crate::scene::{Params, Scene, DEAD, FLUID, INFLOW};
use grid::Grid;
use walls::{images, Image};

static THREADS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// Threads of the CPU path's per-particle loops: EISPH_THREADS, else every core. Each
/// particle's sums are its own, so the result does not depend on the count.
pub fn threads() -> usize {
    match THREADS.load(std::sync::atomic::Ordering::Relaxed) {
        0 => std::env::var("EISPH_THREADS")
            .ok()
            .and_then(|v| v.parse().ok())
            .filter(|&n| n > 0)
            .unwrap_or_else(|| {
                std::thread::available_parallelism()
                    .map(|n| n.get())
                    .unwrap_or(1)
            }),
        n => n,
    }
}

/// Sets the thread count (0: back to EISPH_THREADS or every core); the bench times one.
pub fn set_threads(n: usize) {
    THREADS.store(n, std::sync::atomic::Ordering::Relaxed);
}

/// The worker pool for `t` threads: rayon's global pool when t is every core, else one
/// built once per count (the bench times one thread against all). Workers persist across
/// steps, so a stage costs a wake-up, not a thread start.
fn pool(t: usize) -> Option<std::sync::Arc<rayon::ThreadPool>> {
    static POOLS: std::sync::Mutex<Vec<(usize, std::sync::Arc<rayon::ThreadPool>)>> =
        std::sync::Mutex::new(Vec::new());
    if t == rayon::current_num_threads() {
        return None;
    }
    let mut pools = POOLS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, p)) = pools.iter().find(|(n, _)| *n == t) {
        return Some(p.clone());
    }
    let p = std::sync::Arc::new(
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .expect("the CPU path could not start its worker threads"),
    );
    pools.push((t, p.clone()));
    Some(p)
}

/// Runs op on the pool of `t` threads.
fn on_pool<R: Send>(t: usize, op: impl FnOnce() -> R + Send) -> R {
    match pool(t) {
        Some(p) => p.install(op),
        None => op(),
    }
}

/// f(i) for i in 0..n, over the threads (sequential below 2 048).
pub fn par_map<T: Send>(n: usize, f: impl Fn(usize) -> T + Sync + Send) -> Vec<T> {
    use rayon::prelude::*;
    let t = threads();
    if t <= 1 || n < 2048 {
        return (0..n).map(f).collect();
    }
    on_pool(t, || {
        (0..n)
            .into_par_iter()
            .with_min_len(n.div_ceil(4 * t))
            .map(f)
            .collect()
    })
}

/// f(range, buffer) for contiguous ranges of `chunk` particles covering 0..n, each with
/// its own persistent buffer from `bufs` (resized to the range count), in order.
pub fn par_ranges_with<B: Send + Default, T: Send>(
    n: usize,
    chunk: usize,
    bufs: &mut Vec<B>,
    f: impl Fn(std::ops::Range<usize>, &mut B) -> T + Sync + Send,
) -> Vec<T> {
    use rayon::prelude::*;
    let chunk = chunk.max(1);
    let k = n.div_ceil(chunk).max(1);
    bufs.resize_with(k, B::default);
    if k == 1 {
        return vec![f(0..n, &mut bufs[0])];
    }
    let range = |c: usize| c * chunk..((c + 1) * chunk).min(n);
    on_pool(threads(), || {
        bufs.par_iter_mut()
            .enumerate()
            .map(|(c, b)| f(range(c), b))
            .collect()
    })
}

/// The range length par_ranges_with should use for n particles: eight ranges per thread
/// for balance (one range below 2 048 or on one thread).
pub fn range_len(n: usize) -> usize {
    let t = threads();
    if t <= 1 || n < 2048 {
        n.max(1)
    } else {
        n.div_ceil(8 * t)
    }
}

/// par_map for light per-particle work (a Jacobi sweep: a sum over a stored neighbour
/// list), where waking the workers costs more than it saves below LIGHT particles.
pub fn par_map_light<T: Send>(n: usize, f: impl Fn(usize) -> T + Sync + Send) -> Vec<T> {
    if n < LIGHT {
        (0..n).map(f).collect()
    } else {
        par_map(n, f)
    }
}

/// Below this many particles the light stages run on one thread.
pub const LIGHT: usize = 16384;

/// Per-step work arrays (the predicted state and the pressure system).
#[derive(Debug, Clone, Default)]
pub struct Work {
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
    pub usx: Vec<f64>,
    pub usy: Vec<f64>,
    pub eps_s: Vec<f64>,
    pub invk_s: Vec<f64>,
    pub h_s: Vec<f64>,
    /// Full geometric sum times h^2 of the lattice at x* (threshold-free rule).
    pub gfull_s: Vec<f64>,
    /// Semi-implicit drag factor s_i = 1 / (1 + dt lambda_i) (1 with explicit drag).
    pub s: Vec<f64>,
    pub div: Vec<f64>,
    /// Sink term Gamma_i of the pressure equation (eq 9), 1/s.
    pub gamma: Vec<f64>,
    /// Volume rate V_i Gamma_i (m^2/s) a sea boundary's band exchanges through particle i
    /// (positive out of the aquifer).
    pub sea_q: Vec<f64>,
    /// Sea band: Gamma_i = sea_alpha_i (p_i - sea_p_i), implicit in the Jacobi sweeps
    /// (sea_alpha 0 outside the band).
    pub sea_alpha: Vec<f64>,
    pub sea_p: Vec<f64>,
    /// Laplacian diagonal sum_j a_ij with the free-surface fill (a_ij = -A_ij > 0).
    pub a_diag: Vec<f64>,
    /// Kernel sum sum_j V_j W_ij (self included).
    pub ksum: Vec<f64>,
    pub p_next: Vec<f64>,
    /// The neighbours at x* (real and ghost), which the divergence pass finds and the
    /// Jacobi sweeps and the correction reuse (`pairs_of`): one buffer per worker's range
    /// of particles, kept from step to step; particle i's are
    /// pair_chunks[i / chunk_len][span[i].0..span[i].1].
    pub span: Vec<(u32, u32)>,
    pub chunk_len: usize,
    pub pair_chunks: Vec<Vec<Pair>>,
}

impl Work {
    /// Particle i's neighbours at x*, as the divergence pass stored them.
    #[inline]
    pub fn pairs_of(&self, i: usize) -> &[Pair] {
        let (a, b) = self.span[i];
        &self.pair_chunks[i / self.chunk_len][a as usize..b as usize]
    }
}

/// One neighbour j of particle i at x*, with what the sweeps and the correction need.
#[derive(Debug, Clone, Copy, Default)]
pub struct Pair {
    pub j: u32,
    /// g . (x_j' - x_j) of a ghost (0 for a real neighbour): its pressure is p_j + rho_j this.
    pub g_offset: f64,
    /// The Jacobi coefficient a_ij of eq 28.
    pub a: f64,
    /// dW/dr, r, and x_i - x_j' (the ghost's position for a ghost).
    pub dwdr: f64,
    pub r: f64,
    pub dx: f64,
    pub dy: f64,
}

impl Pair {
    #[inline]
    pub fn pressure(&self, p: f64, rho: f64) -> f64 {
        p + rho * self.g_offset
    }
}

impl Work {
    /// The predicted positions, for the stages that take their sums there.
    pub fn at_predicted(&self, dt: f64) -> At<'_> {
        At {
            x: &self.xs,
            y: &self.ys,
            h: &self.h_s,
            fall: Some((&self.s, dt * dt)),
        }
    }

    pub fn resize(&mut self, n: usize) {
        for v in [
            &mut self.xs,
            &mut self.ys,
            &mut self.usx,
            &mut self.usy,
            &mut self.eps_s,
            &mut self.invk_s,
            &mut self.h_s,
            &mut self.gfull_s,
            &mut self.s,
            &mut self.div,
            &mut self.gamma,
            &mut self.sea_q,
            &mut self.sea_alpha,
            &mut self.sea_p,
            &mut self.a_diag,
            &mut self.ksum,
            &mut self.p_next,
        ] {
            v.resize(n, 0.0);
        }
    }
}

/// The CPU backend: a scene and its grid and work arrays.
pub struct CpuSim {
    pub scene: Scene,
    pub grid: Grid,
    /// Neighbour candidates (rebuilt by `sort`).
    pub cand: neighbours::Candidates,
    /// The grid must be built again before the next step: none yet, or a stage rebuilt
    /// the candidates from it within the step (see `ensure_candidates`).
    must_sort: bool,
    /// The positions the grid binned the particles at (the last sort's).
    binned: (Vec<f64>, Vec<f64>),
    /// Sorts so far, and rebuilds of the candidates within a step.
    pub sorts: u64,
    pub rebuilds: u64,
    pub work: Work,
    /// Wall time per stage, kept when EISPH_PROFILE is set (`eisph run` prints it).
    pub clock: Option<StageClock>,
    /// The passes of a step (`backend::schedule`).
    pub schedule: Vec<Pass>,
}

/// Before a step, `step_with` sorts again when the neighbour candidates would not hold
/// through it (`neighbours::Candidates::holds`) with this step's two displacements (to x*
/// and x^{n+1}) bounded by 2 dt u_max, u_max the largest intrinsic speed now times
/// RESORT_SPEED_SLACK for the step's acceleration. Where that bound fails within the step,
/// the stage at x* or x^{n+1} rebuilds the list from the grid, as the search did before.
pub const RESORT_SPEED_SLACK: f64 = 2.0;

/// Accumulated wall time of each stage of the step, in the order first seen.
#[derive(Debug, Clone, Default)]
pub struct StageClock {
    /// (stage, seconds, calls)
    pub stages: Vec<(&'static str, f64, u64)>,
}

impl StageClock {
    /// Adds the time since `since` to stage `name`, as one call.
    pub fn add(&mut self, name: &'static str, since: std::time::Instant) {
        let s = since.elapsed().as_secs_f64();
        match self.stages.iter_mut().find(|(n, _, _)| *n == name) {
            Some((_, t, k)) => {
                *t += s;
                *k += 1;
            }
            None => self.stages.push((name, s, 1)),
        }
    }

    /// One line per stage: seconds, share of the total and calls.
    pub fn report(&self) -> String {
        let total: f64 = self.stages.iter().map(|(_, t, _)| t).sum();
        let mut out = String::new();
        for (n, t, k) in &self.stages {
            out += &format!(
                "  {n:<12} {t:9.3} s {:5.1} % {k:>9} calls\n",
                100.0 * t / total.max(1e-12)
            );
        }
        out
    }
}

/// Times `$e` as stage `$name` when the clock is on.
macro_rules! timed {
    ($sim:expr, $name:expr, $e:expr) => {{
        let t0 = std::time::Instant::now();
        let r = $e;
        if let Some(c) = $sim.clock.as_mut() {
            c.add($name, t0);
        }
        r
    }};
}

pub use crate::grid::CELL_MARGIN;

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

    /// A simulation that goes on from a checkpoint's scene. With the last sort's state
    /// (`sort`, from `sort_state`), the grid and the neighbour candidates are rebuilt as
    /// that sort left them, so that the steps that follow are those the uninterrupted run
    /// takes, bit for bit; without it (or where it does not fit the scene) the first step
    /// sorts, as it would have anyway.
    pub fn resume(scene: Scene, sort: Option<crate::backend::SortState>) -> CpuSim {
        let mut sim = CpuSim::new(scene);
        let Some(st) = sort else {
            return sim;
        };
        let n = sim.scene.particles.len();
        if [st.x.len(), st.y.len(), st.hb.len(), st.kind.len()] != [n; 4] {
            // a particle was added since the sort: the next step sorts (`holds` fails)
            return sim;
        }
        // the particles are in the order that sort left them in, so sorting their
        // positions at that sort again is the identity (the counting sort is stable)
        let order = sim.grid.sort(&st.x, &st.y, &st.kind);
        let identity = order.iter().enumerate().all(|(i, &o)| o as usize == i);
        if !identity || sim.grid.live() != n {
            return sim;
        }
        sim.work.resize(n);
        sim.cand.build_hb(
            &sim.scene.params,
            &sim.grid,
            &st.x,
            &st.y,
            st.hb,
            &st.kind,
            0.0,
        );
        sim.binned = (st.x, st.y);
        sim.must_sort = false;
        sim
    }

    /// The last sort's state for a checkpoint (None where the next step sorts anyway).
    pub fn sort_state(&self) -> Option<crate::backend::SortState> {
        (!self.must_sort).then(|| self.cand.build_state())
    }

    /// Stage 1: sort particles by cell (dead ones drop off the end), and find the
    /// neighbour candidates.
    pub fn sort(&mut self) {
        let pt = &mut self.scene.particles;
        let order = self.grid.sort(&pt.x, &pt.y, &pt.kind);
        pt.permute(&order);
        let live = self.grid.live();
        if live < pt.len() {
            let t = |v: &mut Vec<f64>| v.truncate(live);
            t(&mut pt.x);
            t(&mut pt.y);
            t(&mut pt.ux);
            t(&mut pt.uy);
            t(&mut pt.p);
            t(&mut pt.c);
            t(&mut pt.rho);
            t(&mut pt.m);
            t(&mut pt.vp);
            t(&mut pt.vp0);
            t(&mut pt.sea_acc);
            t(&mut pt.eps);
            t(&mut pt.inv_kappa);
            t(&mut pt.h);
            pt.kind.truncate(live);
            pt.zone.truncate(live);
            pt.id.truncate(live);
        }
        self.work.resize(live);
        let pt = &self.scene.particles;
        self.cand.build(
            &self.scene.params,
            &self.grid,
            &pt.x,
            &pt.y,
            &pt.h,
            &pt.kind,
            0.0,
        );
        self.binned.0.clear();
        self.binned.0.extend_from_slice(&pt.x);
        self.binned.1.clear();
        self.binned.1.extend_from_slice(&pt.y);
        self.sorts += 1;
        self.must_sort = false;
    }

    /// Whether the grid and the candidates would not hold through a step of dt: a
    /// particle was added, removed or changed kind, or a particle would move or an h grow
    /// past what the candidates allow (see RESORT_SPEED_SLACK). In slow porous flow a
    /// sort then lasts many steps.
    pub fn needs_sort(&self, dt: f64) -> bool {
        if self.must_sort {
            return true;
        }
        let pt = &self.scene.particles;
        let extra = 2.0 * dt * RESORT_SPEED_SLACK * timestep::max_speed(&self.scene);
        !self.cand.holds(&pt.x, &pt.y, &pt.h, &pt.kind, extra)
    }

    /// Rebuilds the candidates at the given positions where they no longer hold there
    /// (from the grid of the last sort, which the next step replaces).
    fn ensure_candidates(&mut self, at_predicted: bool) {
        let pt = &self.scene.particles;
        let w = &self.work;
        let (x, y, h) = if at_predicted {
            (&w.xs, &w.ys, &w.h_s)
        } else {
            (&pt.x, &pt.y, &pt.h)
        };
        if !self.cand.holds(x, y, h, &pt.kind, 0.0) {
            // (the particles are those of the sort: `holds` fails on any change)
            let spread = self.moved_since_sort(x, y);
            self.cand
                .build(&self.scene.params, &self.grid, x, y, h, &pt.kind, spread);
            self.must_sort = true;
            self.rebuilds += 1;
        }
    }

    /// The largest distance of a live particle at (x, y) from where the last sort binned
    /// it, capped at 4 cells: a particle that moved further has blown up (the check after
    /// the step stops the run), and no search should then cover most of the grid. Particles
    /// added since the sort are not in the grid at all; the next step sorts them in.
    fn moved_since_sort(&self, x: &[f64], y: &[f64]) -> f64 {
        let (xg, yg) = &self.binned;
        let kind = &self.scene.particles.kind;
        (0..x.len().min(xg.len()))
            .filter(|&i| kind[i] != DEAD)
            .map(|i| (x[i] - xg[i]).hypot(y[i] - yg[i]))
            .fold(0.0, f64::max)
            .min(4.0 * self.grid.cell)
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
            Pass::Heads => timed!(self, "heads", zones::heads(&mut self.scene)),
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

    /// Aborts on a blown-up state: non-finite values or speeds far beyond any the scene can
    /// make (`limits::blowup_speed`, BLOWUP_SPEED_FACTOR sqrt(g H), the free-fall speed
    /// scale of the whole water depth).
    pub fn check(&self) -> Result<()> {
        let s = &self.scene;
        let pt = &s.particles;
        let limit = crate::limits::blowup_speed(&s.params);
        for i in 0..pt.len() {
            // an inflow particle's prescribed pressure enters its neighbours' sums
            if pt.kind[i] == INFLOW && !pt.p[i].is_finite() {
                return Err(Error::Unstable {
                    time: s.state.time,
                    step: s.state.step,
                    reason: format!("inflow particle {} has a non-finite pressure", pt.id[i]),
                });
            }
            if pt.kind[i] != FLUID {
                continue;
            }
            let speed = pt.ux[i].hypot(pt.uy[i]) / pt.eps[i];
            if !speed.is_finite()
                || !pt.p[i].is_finite()
                || !pt.x[i].is_finite()
                || !pt.y[i].is_finite()
            {
                return Err(Error::Unstable {
                    time: s.state.time,
                    step: s.state.step,
                    reason: format!("particle {} has a non-finite state", pt.id[i]),
                });
            }
            if speed > limit {
                return Err(Error::Unstable {
                    time: s.state.time,
                    step: s.state.step,
                    reason: format!(
                        "particle {} moves at {speed:.3e} m/s, above {} sqrt(g H) = {limit:.3} m/s; reduce dt",
                        pt.id[i],
                        crate::limits::BLOWUP_SPEED_FACTOR
                    ),
                });
            }
            if let Some(wall) = crate::probe::through_wall(s, i) {
                return Err(Error::Unstable {
                    time: s.state.time,
                    step: s.state.step,
                    reason: format!(
                        "particle {} left the domain through the {wall} wall, at ({:.4}, {:.4}) m",
                        pt.id[i], pt.x[i], pt.y[i]
                    ),
                });
            }
        }
        Ok(())
    }
}

/// Positions at which a stage takes its sums.
#[derive(Clone, Copy)]
pub struct At<'a> {
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub h: &'a [f64],
    /// At predicted positions: the drag factors s and dt^2. Ghosts are then mirrored in the
    /// frame that falls with the predictor's gravity displacement dt^2 s_j g, so water at
    /// rest keeps its lattice against the wall at x* (a plain mirror of x* would bring each
    /// ghost 2 dt^2 g closer and read the wall rows as compressed: a kernel sum of 1.017
    /// and a 2e-2 m/s kick on the first step at dt = 3e-3 s).
    pub fall: Option<(&'a [f64], f64)>,
}

/// One neighbour of particle i.
#[derive(Clone, Copy)]
pub struct Nb<'a> {
    pub j: usize,
    pub img: &'a Image,
    /// x_i - x_j' (x_j' the ghost position for a ghost).
    pub dx: f64,
    pub dy: f64,
    pub r: f64,
    pub hij: f64,
    /// g . (x_j' - x_j): a ghost's pressure is p_j + rho_j times this (hydrostatic
    /// continuation through the wall); 0 for a real neighbour.
    pub g_offset: f64,
}

impl Nb<'_> {
    #[inline]
    pub fn pressure(&self, p: f64, rho: f64) -> f64 {
        p + rho * self.g_offset
    }
}

/// The pair of particle i with neighbour j seen through `img` (the identity or a wall's
/// mirror) at the positions `at`, if it lies within 2 h_ij and r > 0.
#[inline]
pub fn pair<'a>(params: &Params, at: At, i: usize, j: usize, img: &'a Image) -> Option<Nb<'a>> {
    let (xs, ys, hs) = (at.x, at.y, at.h);
    let g = params.gravity;
    let (xj, yj, g_offset) = if img.is_identity() {
        (xs[j], ys[j], 0.0)
    } else {
        let (fx, fy) = match at.fall {
            Some((s, dt2)) => (dt2 * s[j] * g[0], dt2 * s[j] * g[1]),
            None => (0.0, 0.0),
        };
        let (bx, by) = (xs[j] - fx, ys[j] - fy);
        let (mx, my) = img.point(bx, by);
        // the hydrostatic continuation of the ghost's pressure, never below its
        // particle's own: a ghost above a closed top would otherwise carry a pressure
        // under the top row's, and the top rows' pairs with it a tension that let the
        // columns of a confined box slide (docs/notebook/2026-12-22-confined-box.md)
        let off = g[0] * (mx - bx) + g[1] * (my - by);
        (mx + fx, my + fy, off.max(0.0))
    };
    let (dx, dy) = (xs[i] - xj, ys[i] - yj);
    let hij = 0.5 * (hs[i] + hs[j]);
    let r2 = dx * dx + dy * dy;
    if r2 >= 4.0 * hij * hij {
        return None;
    }
    let r = r2.sqrt();
    // a ghost or a neighbour exactly on top of i has no direction: skip it
    if r < 1e-9 * hij {
        return None;
    }
    Some(Nb {
        j,
        img,
        dx,
        dy,
        r,
        hij,
        g_offset,
    })
}

/// Visits every neighbour j of particle i (real particles and wall ghosts) within 2 h_ij
/// (r > 0), at the positions `at`.
#[inline]
pub fn for_neighbours(params: &Params, grid: &Grid, i: usize, at: At, mut f: impl FnMut(Nb)) {
    let (xi, yi, hi) = (at.x[i], at.y[i], at.h[i]);
    let reach = hi + params.h_max;
    let mut imgs = [Image::IDENTITY; 9];
    let n = images(params, xi, yi, reach, &mut imgs);
    for img in &imgs[..n] {
        let (qx, qy) = img.point(xi, yi);
        let ident = img.is_identity();
        grid.for_block(qx, qy, |range| {
            for j in range {
                if ident && j == i {
                    continue;
                }
                if let Some(nb) = pair(params, at, i, j, img) {
                    f(nb);
                }
            }
        });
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
