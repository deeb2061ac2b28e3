//! The backend a run asks for with --backend (`eisph::run::backend`), its note on stderr.

use crate::BackendChoice;
use eisph::run::backend::{make, Choice};
use eisph::run::Backend;

/// The backend a run asked for (see `BackendChoice`).
pub fn make_backend(
    choice: Option<BackendChoice>,
    scene: eisph::Scene,
    end_time: f64,
) -> eisph::Result<Box<dyn Backend>> {
    make_resumed(choice, scene, None, end_time)
}

/// `make_backend` for a scene from a checkpoint, with the CPU path's sort state.
pub fn make_resumed(
    choice: Option<BackendChoice>,
    scene: eisph::Scene,
    sort: Option<eisph::checkpoint::SortState>,
    end_time: f64,
) -> eisph::Result<Box<dyn Backend>> {
    let choice = match choice.unwrap_or(BackendChoice::Auto) {
        BackendChoice::Auto => Choice::Auto,
        BackendChoice::Gpu => Choice::Gpu,
        BackendChoice::Cpu => Choice::Cpu,
    };
    make(choice, scene, sort, end_time, &mut |s| eprintln!("{s}"))
}
