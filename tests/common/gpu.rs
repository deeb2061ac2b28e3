//! Helpers shared by the GPU integration tests (tests/gpu_*.rs).

use eisph::cpu::CpuSim;
use eisph::gpu::GpuSim;
use eisph::Scene;

pub fn gpu_and_cpu(case: &eisph::Case, end: f64, ctx: eisph::gpu::GpuContext) -> (GpuSim, CpuSim) {
    let scene = Scene::from_case(case).unwrap();
    let gpu = GpuSim::new(ctx, scene.clone(), end).unwrap();
    (gpu, CpuSim::new(scene))
}

/// Relative-and-absolute closeness, reporting the worst particle.
pub struct Cmp {
    name: &'static str,
    worst: f64,
    at: u32,
}

impl Cmp {
    pub fn new(name: &'static str) -> Cmp {
        Cmp {
            name,
            worst: 0.0,
            at: 0,
        }
    }
    pub fn add(&mut self, id: u32, gpu: f64, cpu: f64, scale: f64) {
        let e = (gpu - cpu).abs() / scale;
        if e > self.worst || e.is_nan() {
            self.worst = if e.is_nan() { f64::INFINITY } else { e };
            self.at = id;
        }
    }
    pub fn check(&self, tol: f64) {
        eprintln!(
            "  {}: worst {:.3e} (particle {})",
            self.name, self.worst, self.at
        );
        assert!(
            self.worst <= tol,
            "{}: {:.3e} at particle {} above {tol:e}",
            self.name,
            self.worst,
            self.at
        );
    }
}
