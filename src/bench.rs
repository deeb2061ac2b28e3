//! `eisph bench`: particle-steps per second and particle interactions per second of both
//! paths on one scene at several resolutions, as a table and a CSV, with the machine and
//! adapter named. Speed is measured here, never asserted in a test.

use crate::cpu::CpuSim;
use crate::error::{Error, Result};
use crate::gpu::{GpuContext, GpuSim};
use crate::run::{prepare, Backend, Overrides};
use crate::scene::Scene;
use std::path::Path;
use std::time::Instant;

/// The CPU model name (from /proc/cpuinfo), for the benchmarks' headers.
pub fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into())
}

/// Neighbour pairs (within 2 h_ij, ghosts included) summed over the fluid particles.
fn pairs(sim: &mut CpuSim) -> u64 {
    sim.sort();
    let s = &sim.scene;
    let pt = &s.particles;
    let mut n = 0u64;
    let at = crate::cpu::At {
        x: &pt.x,
        y: &pt.y,
        h: &pt.h,
        fall: None,
        g_scale: None,
    };
    for i in 0..pt.len() {
        if pt.kind[i] == crate::scene::FLUID {
            crate::cpu::for_neighbours(&s.params, &sim.grid, i, at, |_| n += 1);
        }
    }
    n
}

/// Runs the bench: each spacing of `dxs` (default four from about 2 000 to 200 000
/// particles) timed for `steps` steps on the CPU path (up to `cpu_max` particles, on one
/// thread and on every core) and on the GPU path, printed as a table and written to `csv`.
/// Without an adapter the CPU path alone is measured and written, and the bench ends in an
/// error.
pub fn run(case: &Path, dxs: &[f64], steps: u64, cpu_max: usize, csv: &Path) -> Result<()> {
    let dxs: Vec<f64> = if dxs.is_empty() {
        vec![0.0094, 0.003, 0.0017, 0.00094]
    } else {
        dxs.to_vec()
    };
    let gpu_ctx = GpuContext::new();
    let adapter = match &gpu_ctx {
        Ok(c) => c.describe(),
        Err(e) => format!("none ({e})"),
    };
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    print_header(case, cores, &adapter, steps);
    let mut out = String::from("dx_m,particles,neighbours_per_particle,cpu_particle_steps_per_s,cpu_all_threads_particle_steps_per_s,gpu_particle_steps_per_s,cpu_interactions_per_s,gpu_interactions_per_s,gpu_over_cpu,adapter,cpu\n");
    for &dx in &dxs {
        let m = measure(case, dx, steps, cpu_max, cores)?;
        m.print_row();
        out.push_str(&m.csv_row(&adapter));
    }
    crate::output::write_atomic(csv, out.as_bytes())?;
    println!("\nwritten to {}", csv.display());
    if gpu_ctx.is_err() {
        return Err(Error::Gpu(
            "no adapter: only the CPU path was measured".into(),
        ));
    }
    Ok(())
}

/// Prints what is measured on which machine and adapter, and the table's header.
fn print_header(case: &Path, cores: usize, adapter: &str, steps: u64) {
    println!("eisph bench: {}", case.display());
    println!("machine: {}, {cores} cores", cpu_model());
    println!("adapter: {adapter}");
    println!("CPU path f64 on one thread (cpu) and on {cores} (cpu_all); GPU path f32; {steps} steps per measurement after one warm-up step");
    println!();
    println!(
        "{:>9} {:>10} {:>10} {:>14} {:>14} {:>14} {:>14} {:>14} {:>8}",
        "dx_m",
        "particles",
        "pairs/ptcl",
        "cpu_pstep/s",
        "cpu_all_pst/s",
        "gpu_pstep/s",
        "cpu_inter/s",
        "gpu_inter/s",
        "gpu/cpu"
    );
}

/// One spacing's measurement: particle-steps per second of each path (None where not
/// timed), with what turns them into interactions per second.
struct Measurement {
    dx: f64,
    /// Fluid particles.
    n: usize,
    /// Neighbour pairs per fluid particle.
    per: f64,
    /// Neighbour loops per step.
    loops: u64,
    cpu_rate: Option<f64>,
    cpu_all: Option<f64>,
    gpu_rate: Option<f64>,
}

/// Seeds the scene at `dx` and times it on the CPU path (on one thread, then on `cores`)
/// and on the GPU path.
fn measure(case: &Path, dx: f64, steps: u64, cpu_max: usize, cores: usize) -> Result<Measurement> {
    let (c, scene) = prepare(
        case,
        Overrides {
            end_time_s: None,
            dx_m: Some(dx),
        },
    )?;
    let n = scene.fluid_count();
    // neighbour loops per step: predictor, divergence, each sweep, correction
    let loops = 3 + c.numerics.pressure_sweeps as u64;
    let mut probe = CpuSim::new(scene.clone());
    let pairs_total = pairs(&mut probe);
    let per = pairs_total as f64 / n as f64;
    let cpu_timed = |threads: usize| -> Result<Option<f64>> {
        if n > cpu_max {
            return Ok(None);
        }
        time_cpu(&scene, threads, steps).map(Some)
    };
    let cpu_rate = cpu_timed(1)?;
    let cpu_all = if cores > 1 {
        cpu_timed(cores)?
    } else {
        cpu_rate
    };
    let gpu_rate = match GpuContext::new() {
        Ok(ctx) => Some(time_gpu(ctx, &scene, c.run.end_time_s, steps)?),
        Err(_) => None,
    };
    Ok(Measurement {
        dx,
        n,
        per,
        loops,
        cpu_rate,
        cpu_all,
        gpu_rate,
    })
}

/// Particle-steps per second of the CPU path on `threads` threads, over `steps` steps after
/// one warm-up step.
fn time_cpu(scene: &Scene, threads: usize, steps: u64) -> Result<f64> {
    let n = scene.fluid_count();
    crate::cpu::set_threads(threads);
    let mut sim = CpuSim::new(scene.clone());
    sim.step(f64::INFINITY)?;
    let t0 = Instant::now();
    for _ in 0..steps {
        sim.step(f64::INFINITY)?;
    }
    crate::cpu::set_threads(0);
    Ok(steps as f64 * n as f64 / t0.elapsed().as_secs_f64())
}

/// Particle-steps per second of the GPU path, over `steps` steps after one warm-up step.
fn time_gpu(ctx: GpuContext, scene: &Scene, end_time: f64, steps: u64) -> Result<f64> {
    let n = scene.fluid_count();
    let mut sim = GpuSim::new(ctx, scene.clone(), end_time)?;
    sim.step_n(1)?;
    let t0 = Instant::now();
    sim.step_n(steps)?;
    Ok(steps as f64 * n as f64 / t0.elapsed().as_secs_f64())
}

/// A rate as the table and the CSV show it ("-" where not measured).
fn shown(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.3e}")).unwrap_or_else(|| "-".into())
}

impl Measurement {
    /// Interactions per second: particle-steps per second times pairs per particle and
    /// neighbour loops per step.
    fn inter(&self, v: Option<f64>) -> Option<f64> {
        v.map(|x| x * self.per * self.loops as f64)
    }

    /// The GPU path's speed over the CPU path's on one thread.
    fn ratio(&self) -> String {
        match (self.cpu_rate, self.gpu_rate) {
            (Some(a), Some(b)) => format!("{:.2}", b / a),
            _ => "-".into(),
        }
    }

    /// Prints the table's row.
    fn print_row(&self) {
        println!(
            "{:>9} {:>10} {:>10.1} {:>14} {:>14} {:>14} {:>14} {:>14} {:>8}",
            self.dx,
            self.n,
            self.per,
            shown(self.cpu_rate),
            shown(self.cpu_all),
            shown(self.gpu_rate),
            shown(self.inter(self.cpu_rate)),
            shown(self.inter(self.gpu_rate)),
            self.ratio()
        );
    }

    /// The CSV's row, naming the adapter and the CPU.
    fn csv_row(&self, adapter: &str) -> String {
        let (dx, n, per) = (self.dx, self.n, self.per);
        format!(
            "{dx},{n},{per:.2},{},{},{},{},{},{},\"{adapter}\",\"{}\"\n",
            shown(self.cpu_rate),
            shown(self.cpu_all),
            shown(self.gpu_rate),
            shown(self.inter(self.cpu_rate)),
            shown(self.inter(self.gpu_rate)),
            self.ratio(),
            cpu_model()
        )
    }
}
