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
//!
//! The backend itself: `CpuSim` and its walk of a step's passes in `sim`, its sort and
//! neighbour bookkeeping in `sort`, the check after a step in `check`, the stage clock in
//! `clock`; the per-step arrays in `work`, the neighbour search over the grid in `search`
//! and the worker threads in `parallel`.

pub mod correct;
pub mod dispersion;
pub mod divergence;
pub mod flux_zone;
pub mod zones;
pub use crate::grid;
pub mod neighbours;
pub mod predictor;
pub mod pressure;
pub mod sea;
pub mod sea_face;
pub mod settle;
pub mod sink;
pub use crate::limits as timestep;
pub mod walls;

mod check;
mod clock;
mod parallel;
mod search;
mod sim;
mod sort;
mod work;

pub use crate::grid::CELL_MARGIN;
pub use clock::StageClock;
pub use parallel::{
    par_map, par_map_light, par_ranges_with, range_len, set_threads, threads, LIGHT,
};
pub use search::{for_neighbours, pair, scaled_gravity, At, Nb};
pub use sim::CpuSim;
pub use sort::RESORT_SPEED_SLACK;
pub use work::{Pair, Work};
