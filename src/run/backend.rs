//! The backend a run asks for: the CPU path, the GPU path, or auto's choice between them.

use crate::backend::{Backend, SortState};
use crate::error::{Error, Result};
use crate::scene::Scene;

/// Which path a run takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Choice {
    /// The GPU path on a hardware adapter; the CPU path where the only adapter is a
    /// software rasteriser on the CPU (lavapipe), or where none is found.
    #[default]
    Auto,
    Gpu,
    Cpu,
}

impl std::str::FromStr for Choice {
    type Err = Error;

    fn from_str(s: &str) -> Result<Choice> {
        match s {
            "auto" => Ok(Choice::Auto),
            "gpu" => Ok(Choice::Gpu),
            "cpu" => Ok(Choice::Cpu),
            _ => Err(Error::Invalid {
                field: "backend".into(),
                reason: format!("`{s}` is no backend: auto, gpu or cpu"),
            }),
        }
    }
}

/// The backend for a scene (from a checkpoint, with the CPU path's sort state where it
/// has one); `note` is told why auto chose the path it chose, or what a GPU path on a
/// software rasteriser costs.
pub fn make(
    choice: Choice,
    scene: Scene,
    sort: Option<SortState>,
    end_time: f64,
    note: &mut dyn FnMut(&str),
) -> Result<Box<dyn Backend>> {
    let cpu =
        |scene, sort| -> Box<dyn Backend> { Box::new(crate::cpu::CpuSim::resume(scene, sort)) };
    Ok(match choice {
        Choice::Cpu => cpu(scene, sort),
        Choice::Gpu => {
            let ctx = crate::gpu::GpuContext::new()?;
            if ctx.is_software() {
                note(&format!(
                    "note: {} is a software rasteriser on the CPU; the CPU path is \
                     usually faster here (--backend auto takes it)",
                    ctx.info.name
                ));
            }
            Box::new(crate::gpu::GpuSim::new(ctx, scene, end_time)?)
        }
        Choice::Auto => match crate::gpu::GpuContext::new() {
            Ok(ctx) if ctx.is_software() => {
                note(&format!(
                    "backend: the CPU path, since the only adapter, {}, is a software \
                     rasteriser on the CPU (--backend gpu forces it)",
                    ctx.info.name
                ));
                cpu(scene, sort)
            }
            Ok(ctx) => {
                note(&format!("backend: the GPU path on {}", ctx.describe()));
                Box::new(crate::gpu::GpuSim::new(ctx, scene, end_time)?)
            }
            Err(e) => {
                note(&format!(
                    "backend: the CPU path, since {e} (install a Vulkan driver for the GPU \
                     path; --backend cpu skips the search)"
                ));
                cpu(scene, sort)
            }
        },
    })
}
