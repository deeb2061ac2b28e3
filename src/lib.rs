//! eisph: Explicit Incompressible SPH (EISPH) for fresh and salt groundwater in porous
//! media. A scene (`case::Case`) becomes particles (`scene::Scene`) that a backend advances:
//! the CPU reference path in `cpu`, or the GPU path in `gpu`.

// The particle state is a structure of arrays indexed in parallel by the particle index,
// as the GPU kernels index it by invocation; loops over that index read clearer than zips.
#![allow(clippy::needless_range_loop)]

pub mod backend;
pub mod bench;
pub mod case;
pub mod checkpoint;
pub mod cpu;
pub mod diagnostics;
pub mod error;
pub mod geometry;
pub mod gpu;
pub mod grid;
pub mod kernel;
pub mod limits;
pub mod material;
pub mod output;
pub mod params;
pub mod plot;
pub mod probe;
pub mod run;

pub mod scene;
pub mod sea;
pub mod sweep;
pub mod walls;

pub use case::Case;
pub use error::{Error, Result};
pub use scene::Scene;
