//! The backend a run asks for with --backend: the CPU path, the GPU path, or auto's choice
//! between them.

use crate::BackendChoice;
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
    let cpu =
        |scene, sort| -> Box<dyn Backend> { Box::new(eisph::cpu::CpuSim::resume(scene, sort)) };
    Ok(match choice.unwrap_or(BackendChoice::Auto) {
        BackendChoice::Cpu => cpu(scene, sort),
        BackendChoice::Gpu => {
            let ctx = eisph::gpu::GpuContext::new()?;
            if ctx.is_software() {
                eprintln!(
                    "note: {} is a software rasteriser on the CPU; the CPU path is \
                     usually faster here (--backend auto takes it)",
                    ctx.info.name
                );
            }
            Box::new(eisph::gpu::GpuSim::new(ctx, scene, end_time)?)
        }
        BackendChoice::Auto => match eisph::gpu::GpuContext::new() {
            Ok(ctx) if ctx.is_software() => {
                eprintln!(
                    "backend: the CPU path, since the only adapter, {}, is a software \
                     rasteriser on the CPU (--backend gpu forces it)",
                    ctx.info.name
                );
                cpu(scene, sort)
            }
            Ok(ctx) => {
                eprintln!("backend: the GPU path on {}", ctx.describe());
                Box::new(eisph::gpu::GpuSim::new(ctx, scene, end_time)?)
            }
            Err(e) => {
                eprintln!(
                    "backend: the CPU path, since {e} (install a Vulkan driver for the GPU \
                     path; --backend cpu skips the search)"
                );
                cpu(scene, sort)
            }
        },
    })
}
