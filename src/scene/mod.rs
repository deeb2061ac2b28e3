//! A `Scene` is a validated case turned into particles: fluid particles on a lattice (dx in
//! open water, dx/sqrt(eps) in porous media), inflow zones with their particles, the walls,
//! and the constants every stage needs (`Params`).

use crate::case::{Case, Drag, FreeSurface, TimeStep, WallKind};
use crate::error::{Error, Result};
use crate::material::MaterialMap;

mod budget;
mod particles;
pub mod probe;
mod reference;
mod seed;
mod state;
mod zones;

pub use budget::{SeaBudget, SinkState};
pub use particles::Particles;
pub use reference::{Reference, SeaWall};
use seed::check_sea_medium;
pub use seed::{surface_heights, Surface};
pub use state::RunState;
pub use zones::{lane_phase, InflowZone};

/// The repulsion cap k of `pressure_gradient: auto` where salinity varies, in porous
/// media (units of rho |g| dx). k = 1 let a porous lock exchange run at 0.92 and 1.10 of the Darcy estimate
/// (salt and fresh toe); k = 2 slowed the salt toe to 0.58. For water of one salinity eq 29
/// holds rest better: with k = 1 open water at rest rang at 2.4e-3 m/s, with eq 29 at 3e-5.
pub const AUTO_REPULSION_CAP: f64 = 1.0;

pub const FLUID: u32 = 0;
pub const INFLOW: u32 = 1;
pub const DEAD: u32 = 2;

/// Walls in the order left, right, bottom, top.
pub const LEFT: usize = 0;
pub const RIGHT: usize = 1;
pub const BOTTOM: usize = 2;
pub const TOP: usize = 3;

/// Constants of a scene that every stage reads.
#[derive(Debug, Clone)]
pub struct Params {
    pub dx: f64,
    pub h_factor: f64,
    pub gravity: [f64; 2],
    pub g_abs: f64,
    pub rho_fresh: f64,
    pub rho_salt: f64,
    pub mu_fresh: f64,
    pub mu_salt: f64,
    pub domain_min: [f64; 2],
    pub domain_max: [f64; 2],
    pub walls: [WallKind; 4],
    pub dt: TimeStep,
    pub sweeps: u32,
    /// Salinity transport every this many steps (numerics.dispersion_every_steps).
    pub disp_every: u32,
    /// Particle shifting coefficient A (numerics.shifting; 0: off).
    pub shifting: f64,
    /// Density relaxation beta (numerics.density_relaxation; 0: off).
    pub density_relaxation: f64,
    /// numerics.kernel.
    pub kernel: crate::kernel::Kernel,
    pub drag: Drag,
    pub free_surface: FreeSurface,
    /// p = max(p, 0) after each Jacobi sweep (numerics.negative_pressure = clamp).
    pub clamp_negative: bool,
    /// Largest smoothing length anywhere.
    pub h_max: f64,
    /// Spacing of the virtual wall particles (dx/2) and the LJ cut-off r_c = 0.8 of it.
    pub wall_spacing: f64,
    pub r_c: f64,
    /// Floor on V_L (m^2/s^2).
    pub lj_floor: f64,
    /// Water depth H (m) used by the open-water and porous time-step limits.
    pub water_depth: f64,
    /// Whether the scene has open water (eps = 1) or porous particles at the start.
    pub has_open_water: bool,
    pub has_porous: bool,
    /// A confined aquifer: the top wall is closed and the water fills the domain to it
    /// (a fluid particle within one row spacing of the top). It has no water table, and
    /// `auto` takes the capped repulsion in its porous media (eq 29 let the columns of a
    /// confined box slide: docs/notebook/2026-12-22-confined-box.md).
    pub confined: bool,
    /// Whether salinity varies (initial water or inflows of different salinity): only then
    /// does the salinity transport stage run.
    pub has_salt: bool,
    /// Molecular diffusion D_m (m^2/s).
    pub molecular_diffusion: f64,
    pub salt_weight: crate::case::SaltWeight,
    pub dispersion_form: crate::case::DispersionForm,
    /// Cap (Pa per unit density) on the pressure of the correction's repulsive part:
    /// k |g| dx; infinite for the paper's symmetric gradient.
    pub repulsion_cap: f64,
    /// The cap applies to porous particles only (eps < 1), as `auto` chooses: in open water
    /// eq 29 held rest far better.
    pub cap_porous_only: bool,
    /// numerics.repulsion_gain_max / (2 K), K = kernel::repulsion_stiffness at h_factor: a
    /// porous particle's repulsion pressure is capped at rho rep_stab h^2 / (dt^2 s), where
    /// its gain reaches repulsion_gain_max (src/cpu/correct.rs). 0: off.
    pub rep_stab: f64,
    /// A sea face of ghosts (`sea.face = ghosts`): its wall, and the hydrostatic
    /// reference of the sea that the stages take the pressure against.
    pub sea_wall: Option<SeaWall>,
    pub reference: Option<Reference>,
}

impl Params {
    /// The constants of a case's scene, from its seeding: the water's depth, whether it
    /// has open water, porous media, a confined top, varying salinity.
    fn of(
        case: &Case,
        materials: &MaterialMap,
        parts: &Particles,
        zones: &[InflowZone],
        seeded: &seed::Seeded,
    ) -> Params {
        let n = &case.numerics;
        let dx = n.dx_m;
        let g_abs = (case.gravity[0].powi(2) + case.gravity[1].powi(2)).sqrt();
        let d = case.domain;
        let water_depth = (seeded.ymax - seeded.ymin + dx).max(dx);
        let confined = case.walls.top != crate::case::WallKind::Open
            && seeded.fluid_idx.iter().any(|&i| {
                parts.y[i] + materials.lattice_at([parts.x[i], parts.y[i]])[1] > d.max[1]
            });
        let c0 = parts.c.first().copied().unwrap_or(0.0);
        let has_salt = parts.c.iter().any(|&c| c != c0)
            || zones.iter().any(|z| z.salinity != c0)
            || case.sea.is_some_and(|s| s.salinity != c0);
        let wall_spacing = dx / 2.0;
        let sea_face = reference::sea_face(case);
        Params {
            dx,
            h_factor: n.h_factor,
            gravity: case.gravity,
            g_abs,
            rho_fresh: case.fluids.fresh.density,
            rho_salt: case.fluids.salt.density,
            mu_fresh: case.fluids.fresh.viscosity,
            mu_salt: case.fluids.salt.viscosity,
            domain_min: d.min,
            domain_max: d.max,
            walls: [
                case.walls.left,
                case.walls.right,
                case.walls.bottom,
                case.walls.top,
            ],
            dt: n.dt,
            sweeps: n.pressure_sweeps,
            disp_every: n.dispersion_every_steps,
            shifting: n.shifting,
            density_relaxation: n.density_relaxation,
            kernel: n.kernel,
            drag: n.drag,
            free_surface: n.free_surface,
            clamp_negative: n.negative_pressure == crate::case::NegativePressure::Clamp,
            h_max: materials.h(materials.min_eps()),
            wall_spacing,
            r_c: 0.8 * wall_spacing,
            lj_floor: n.wall_force_floor_gh * g_abs * water_depth,
            water_depth,
            has_open_water: seeded.has_open_water,
            has_porous: seeded.has_porous,
            confined,
            has_salt,
            molecular_diffusion: case.fluids.molecular_diffusion_m2_s,
            salt_weight: n.salt_weight,
            dispersion_form: n.dispersion_form,
            repulsion_cap: match n.pressure_gradient {
                crate::case::PressureGradient::Symmetric => f64::INFINITY,
                crate::case::PressureGradient::Auto if !has_salt && !confined => f64::INFINITY,
                crate::case::PressureGradient::Auto => AUTO_REPULSION_CAP * g_abs * dx,
                crate::case::PressureGradient::CappedRepulsion(k) => k * g_abs * dx,
            },
            cap_porous_only: n.pressure_gradient == crate::case::PressureGradient::Auto,
            rep_stab: n.repulsion_gain_max.map_or(0.0, |a| {
                a / (2.0 * crate::kernel::repulsion_stiffness(n.kernel, 1.0 / n.h_factor))
            }),
            sea_wall: sea_face.map(|f| f.0),
            reference: sea_face.map(|f| f.1),
        }
    }

    #[inline]
    pub fn density(&self, c: f64) -> f64 {
        self.rho_fresh + c * (self.rho_salt - self.rho_fresh)
    }
    #[inline]
    pub fn viscosity(&self, c: f64) -> f64 {
        self.mu_fresh + c * (self.mu_salt - self.mu_fresh)
    }
}

#[derive(Debug, Clone)]
pub struct Scene {
    /// The case's name (the pictures' subtitle).
    pub name: String,
    pub params: Params,
    pub materials: MaterialMap,
    pub particles: Particles,
    pub zones: Vec<InflowZone>,
    /// What changes as the scene runs, apart from its particles (the checkpoint's state).
    pub state: RunState,
    /// What the stages read of the case, resolved once: the sea boundary, the deletion
    /// zones, the sinks as the case gives them (their schedules), the diagnostics.
    pub sea_boundary: Option<crate::case::Sea>,
    pub deletions: Vec<crate::case::Deletion>,
    pub sink_specs: Vec<crate::case::Sink>,
    pub diagnostics: Vec<crate::case::Diagnostic>,
    /// Per deletion zone that holds its volume: the fluid volume Vp of each of the start's
    /// particles in its x-range, as the GPU's f32 reduction tests the range, so that a
    /// resumed GPU run takes the uninterrupted run's threshold (empty for other zones).
    pub deletion_start: Vec<Vec<f64>>,
    /// What the seeding changed from the case, one line each (`notes`).
    notes: Vec<String>,
}

/// Bytes per particle the CPU path needs: the state arrays, the step's work arrays and the
/// sort's copies (about 40 f64 in all, rounded up).
pub const BYTES_PER_PARTICLE: u64 = 400;
/// Memory per cell of the neighbour grid: the CPU's cell starts and the GPU's counts,
/// starts and scan (u32 each), with room.
pub const BYTES_PER_CELL: u64 = 16;

/// Memory the machine has available (bytes), from /proc/meminfo; 8 GiB when unknown.
pub fn available_memory() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("MemAvailable:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse::<u64>().ok())
        })
        .map(|kb| kb * 1024)
        .unwrap_or(8 << 30)
}

impl Scene {
    /// Builds the particles of a validated case. Refuses a scene that would not fit in
    /// memory before allocating anything.
    pub fn from_case(case: &Case) -> Result<Scene> {
        Self::from_case_with_memory(case, available_memory())
    }

    /// An upper bound of the particle count, before anything is allocated: the water's
    /// area (and twice the inflow zones') over dx^2 (porous media hold fewer).
    pub fn particle_estimate(case: &Case) -> f64 {
        let dx = case.numerics.dx_m;
        let mut area = 0.0;
        for w in &case.water {
            area += match (&w.box_, &w.polygon) {
                (Some(b), _) => (b.max[0] - b.min[0]) * (b.max[1] - b.min[1]),
                (_, Some(p)) => crate::geometry::polygon_area(p).abs(),
                _ => 0.0,
            };
        }
        for z in &case.inflows {
            let [a, b] = z.segment;
            area += ((b[0] - a[0]).hypot(b[1] - a[1])) * z.thickness_m * 2.0;
        }
        (area / (dx * dx)).ceil()
    }

    /// Refuses a scene whose particle estimate would not fit `available` bytes (or the
    /// GPU's u32 indices), before anything is allocated.
    pub fn check_memory(case: &Case, available: u64) -> Result<()> {
        let estimate = Self::particle_estimate(case);
        // and the neighbour grid, which covers the whole domain whatever the water fills:
        // cells of at least 2 h_max (a bound from above on the count); a domain of 1e6
        // spacings each way with a little water in a corner asked 640 GB of grid
        let n = &case.numerics;
        let eps_min = case.media.iter().map(|m| m.porosity).fold(1.0, f64::min);
        let cell = 2.0 * n.h_factor * n.dx_m / eps_min.sqrt();
        let d = &case.domain;
        let cells = ((d.max[0] - d.min[0]) / cell + 3.0) * ((d.max[1] - d.min[1]) / cell + 3.0);
        let needed = estimate * BYTES_PER_PARTICLE as f64 + cells * BYTES_PER_CELL as f64;
        if estimate > u32::MAX as f64 / 2.0 || needed > 0.8 * available as f64 {
            return Err(Error::TooLarge {
                particles: estimate.min(u64::MAX as f64) as u64,
                cells: cells.min(u64::MAX as f64) as u64,
                needed_gib: needed / (1u64 << 30) as f64,
                available_gib: available as f64 / (1u64 << 30) as f64,
            });
        }
        Ok(())
    }

    pub fn from_case_with_memory(case: &Case, available: u64) -> Result<Scene> {
        Self::check_memory(case, available)?;
        let materials = MaterialMap::from_case(case);
        crate::material::check_screens(case, &materials)?;
        if let Some(sea) = &case.sea {
            check_sea_medium(case, sea, &materials)?;
        }
        let zones = zones::build(case, &materials)?;
        let (mut parts, next_id) = seed::particles(case, &materials, &zones)?;
        let seeded = seed::initial_pressure(&mut parts, case, &materials, &zones);
        let params = Params::of(case, &materials, &parts, &zones, &seeded);
        if let Some(r) = params.reference {
            if !params.confined {
                return Err(Error::Invalid {
                    field: "sea.face".into(),
                    reason: "a sea face of ghosts is a confined aquifer's: the top wall must \
                             be closed and the water fill the domain to it (an open top's \
                             sea takes the band)"
                        .into(),
                });
            }
            let top = case.domain.max[1];
            if r.level < top {
                return Err(Error::Invalid {
                    field: "sea.level_m".into(),
                    reason: format!(
                        "{} m lies under the confined aquifer's top at {top} m: a sea face of \
                         ghosts needs the sea at or above the top",
                        r.level
                    ),
                });
            }
            reference::start_at_sea_level(
                &mut parts,
                &seeded.fluid_idx,
                r.level,
                top,
                params.g_abs,
            );
        }
        let fluid_vp = seeded.fluid_idx.iter().map(|&i| parts.vp[i]);
        let initial_volume = fluid_vp.clone().sum();
        // a held deletion zone may keep the start's volume plus half the smallest particle
        let slack = 0.5 * fluid_vp.fold(f64::INFINITY, f64::min);
        let t0 = case.run.start_time_s;
        let state = RunState {
            time: t0,
            step: 0,
            next_id,
            inflow_volume: 0.0,
            deleted_volume: 0.0,
            deleted_count: 0,
            converted_count: 0,
            initial_volume,
            deletion_hold: case
                .deletions
                .iter()
                .map(|d| {
                    d.hold_volume
                        .then(|| (volume_in(&parts, d.x_range_m), slack))
                })
                .collect(),
            deletion_open: vec![true; case.deletions.len()],
            last_dt: 0.0,
            sinks: case.sinks.iter().map(|s| SinkState::new(s, t0)).collect(),
            sea: SeaBudget::default(),
            disp_steps: 0,
            disp_dt: 0.0,
            gain_capped: 0,
            zone_levels: zones.iter().map(InflowZone::start_level).collect(),
            face_due: Vec::new(),
        };
        let mut scene = Scene {
            name: case.name.clone(),
            params,
            materials,
            deletion_start: case
                .deletions
                .iter()
                .map(|d| match d.hold_volume {
                    true => volumes_in_f32(&parts, d.x_range_m),
                    false => Vec::new(),
                })
                .collect(),
            notes: notes(case, &zones),
            particles: parts,
            zones,
            state,
            sea_boundary: case.sea,
            deletions: case.deletions.clone(),
            sink_specs: case.sinks.clone(),
            diagnostics: case.diagnostics.clone(),
        };
        for k in 0..scene.zones.len() {
            if let Some(hd) = scene.zones[k].head.clone() {
                scene.zones[k].head_offset =
                    hd.boundary_head_m - probe::internal_head(&scene, &hd, 0.0);
            }
        }
        Ok(scene)
    }

    /// Fluid volume Vp of the particles whose x lies in [x0, x1] (m^2), in f64.
    pub fn volume_in(&self, range: [f64; 2]) -> f64 {
        volume_in(&self.particles, range)
    }

    /// What the seeding changed from the case, one line each: inflow zones whose thickness
    /// was rounded up to whole rows of the medium's lattice.
    pub fn notes(&self) -> Vec<String> {
        self.notes.clone()
    }

    /// Adds a line to the notes (what a step before the run, such as the settling, did).
    pub fn add_note(&mut self, note: String) {
        self.notes.push(note);
    }

    /// Number of fluid particles.
    pub fn fluid_count(&self) -> usize {
        self.particles.kind.iter().filter(|&&k| k == FLUID).count()
    }

    /// Salt content sum Vp C of the fluid particles (m^2 of salt water), in f64.
    pub fn salt_volume(&self) -> f64 {
        let p = &self.particles;
        (0..p.len())
            .filter(|&i| p.kind[i] == FLUID)
            .map(|i| p.vp[i] * p.c[i])
            .sum()
    }

    /// Fluid volume extracted by all sinks, less what a sea boundary put in (m^2).
    pub fn extracted_volume(&self) -> f64 {
        self.state.sinks.iter().map(|s| s.extracted).sum::<f64>() + self.state.sea.deleted
            - self.state.sea.inserted
    }

    /// Fluid volume sum Vp of the fluid particles, in f64.
    pub fn fluid_volume(&self) -> f64 {
        let p = &self.particles;
        (0..p.len())
            .filter(|&i| p.kind[i] == FLUID)
            .map(|i| p.vp[i])
            .sum()
    }
}

/// Fluid volume Vp of the particles whose x lies in [x0, x1] (m^2), in f64.
fn volume_in(pt: &Particles, [x0, x1]: [f64; 2]) -> f64 {
    (0..pt.len())
        .filter(|&i| pt.kind[i] == FLUID && pt.x[i] >= x0 && pt.x[i] <= x1)
        .map(|i| pt.vp[i])
        .sum()
}

/// The volumes Vp of the fluid particles whose x lies in [x0, x1], x and the range each
/// rounded to f32 as the GPU's reduction tests them.
fn volumes_in_f32(pt: &Particles, [x0, x1]: [f64; 2]) -> Vec<f64> {
    let (x0, x1) = (x0 as f32, x1 as f32);
    (0..pt.len())
        .filter(|&i| pt.kind[i] == FLUID && (pt.x[i] as f32) >= x0 && (pt.x[i] as f32) <= x1)
        .map(|i| pt.vp[i])
        .collect()
}

/// The inflow zones whose thickness the seeding rounded up to whole rows of the medium's
/// lattice, one line each.
fn notes(case: &Case, zones: &[InflowZone]) -> Vec<String> {
    case.inflows
        .iter()
        .zip(zones)
        .filter(|(c, z)| (z.thickness - c.thickness_m).abs() > 1e-3 * c.thickness_m)
        .map(|(c, z)| {
            format!(
                "note: inflow zone '{}' is {} rows of {:.2} mm, {:.2} mm thick where the case \
                 asks {:.2} mm: whole rows of the medium's lattice, so that its particles \
                 have the volume of the fluid particles around them",
                c.name,
                z.rows,
                1e3 * z.thickness / z.rows as f64,
                1e3 * z.thickness,
                1e3 * c.thickness_m
            )
        })
        .collect()
}
