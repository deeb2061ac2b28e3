//! A `Scene` is a validated case turned into particles: fluid particles on a lattice (dx in
//! open water, dx/sqrt(eps) in porous media), inflow zones with their particles, the walls,
//! and the constants every stage needs (`Params`).

use crate::case::{Case, Drag, FreeSurface, InflowPressure, TimeStep, WallKind};
use crate::error::{Error, Result};
use crate::geometry::point_in_polygon;
use crate::material::MaterialMap;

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

/// Particle arrays (structure of arrays). Velocity is the Darcy velocity.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct Particles {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub ux: Vec<f64>,
    pub uy: Vec<f64>,
    pub p: Vec<f64>,
    /// Relative salinity C in [0, 1].
    pub c: Vec<f64>,
    pub rho: Vec<f64>,
    pub m: Vec<f64>,
    /// Fluid volume Vp = m / rho (m^2 in 2D).
    pub vp: Vec<f64>,
    /// Fluid volume the particle was made with (sinks reduce vp and restore it).
    pub vp0: Vec<f64>,
    /// Volume exchanged with a sea boundary since the particle entered its band (m^2;
    /// positive out of the aquifer): which particle leaves or has a neighbour inserted.
    pub sea_acc: Vec<f64>,
    pub eps: Vec<f64>,
    pub inv_kappa: Vec<f64>,
    pub h: Vec<f64>,
    pub kind: Vec<u32>,
    /// Index of the inflow zone of an inflow particle (0 for fluid).
    pub zone: Vec<u32>,
    /// A stable identity, for following particles across the sort.
    pub id: Vec<u32>,
}

impl Particles {
    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// The f64 arrays, named.
    pub fn f64_arrays(&self) -> [(&'static str, &Vec<f64>); 14] {
        [
            ("x", &self.x),
            ("y", &self.y),
            ("ux", &self.ux),
            ("uy", &self.uy),
            ("p", &self.p),
            ("c", &self.c),
            ("rho", &self.rho),
            ("m", &self.m),
            ("vp", &self.vp),
            ("vp0", &self.vp0),
            ("sea_acc", &self.sea_acc),
            ("eps", &self.eps),
            ("inv_kappa", &self.inv_kappa),
            ("h", &self.h),
        ]
    }

    #[allow(clippy::too_many_arguments)]
    pub fn push(
        &mut self,
        x: f64,
        y: f64,
        u: [f64; 2],
        p: f64,
        c: f64,
        rho: f64,
        vp: f64,
        kind: u32,
        zone: u32,
        id: u32,
    ) {
        self.x.push(x);
        self.y.push(y);
        self.ux.push(u[0]);
        self.uy.push(u[1]);
        self.p.push(p);
        self.c.push(c);
        self.rho.push(rho);
        self.m.push(rho * vp);
        self.vp.push(vp);
        self.vp0.push(vp);
        self.sea_acc.push(0.0);
        self.eps.push(1.0);
        self.inv_kappa.push(0.0);
        self.h.push(0.0);
        self.kind.push(kind);
        self.zone.push(zone);
        self.id.push(id);
    }

    /// Reorders every array by `order` (new index k takes old index order[k]).
    pub fn permute(&mut self, order: &[u32]) {
        fn g<T: Copy>(v: &mut Vec<T>, order: &[u32]) {
            let n: Vec<T> = order.iter().map(|&i| v[i as usize]).collect();
            *v = n;
        }
        g(&mut self.x, order);
        g(&mut self.y, order);
        g(&mut self.ux, order);
        g(&mut self.uy, order);
        g(&mut self.p, order);
        g(&mut self.c, order);
        g(&mut self.rho, order);
        g(&mut self.m, order);
        g(&mut self.vp, order);
        g(&mut self.vp0, order);
        g(&mut self.sea_acc, order);
        g(&mut self.eps, order);
        g(&mut self.inv_kappa, order);
        g(&mut self.h, order);
        g(&mut self.kind, order);
        g(&mut self.zone, order);
        g(&mut self.id, order);
    }
}

/// An inflow zone: a strip of inflow particles upstream of `a`-`b`, moving with `v`.
#[derive(Debug, Clone)]
pub struct InflowZone {
    pub a: [f64; 2],
    pub b: [f64; 2],
    /// Unit normal pointing downstream (into the fluid).
    pub n: [f64; 2],
    pub thickness: f64,
    /// Darcy velocity of the inflow.
    pub v: [f64; 2],
    pub salinity: f64,
    pub rho: f64,
    pub pressure: InflowPressure,
    pub cols: usize,
    pub rows: usize,
    /// Fluid volume of one inflow particle.
    pub vp: f64,
    /// Volume rate (m^2/s) = |v . n| length.
    pub rate: f64,
    /// The speed follows the internal head (set every step by cpu::boundary::heads).
    pub head: Option<crate::case::HeadDependent>,
    /// Added to the probes' head reading so that the initial state, at rest at the
    /// boundary head, reads H_b (the SPH reading of a hydrostatic field is off by the
    /// lattice's half-row surface offset and its 1.008 gradient factor: 2 mm in the upconing
    /// tank, against a 2.7 cm drawdown).
    pub head_offset: f64,
    /// Converts lane by lane (`inflows[].staggered`).
    pub staggered: bool,
}

/// The phase in [0, 1) of a staggered zone's lane k: the golden-ratio sequence in 16-bit
/// fixed point, k 40503 mod 2^16 over 2^16, so that both paths compute it exactly and
/// consecutive lanes convert far apart in time.
pub fn lane_phase(k: u32) -> f64 {
    (k.wrapping_mul(40503) & 0xFFFF) as f64 / 65536.0
}

impl InflowZone {
    /// How far past its face (m, along n) a particle at `p` becomes fluid: 0, or in a
    /// staggered zone its lane's phase of a row.
    pub fn conversion_depth(&self, p: [f64; 2]) -> f64 {
        if !self.staggered {
            return 0.0;
        }
        let lane = (self.along(p) / (self.face().0 / self.cols as f64))
            .floor()
            .max(0.0) as u32;
        lane_phase(lane) * self.thickness / self.rows as f64
    }

    /// The face's length (m) and its unit tangent, from `a` to `b`.
    pub fn face(&self) -> (f64, [f64; 2]) {
        let len = (self.b[0] - self.a[0]).hypot(self.b[1] - self.a[1]);
        (
            len,
            [(self.b[0] - self.a[0]) / len, (self.b[1] - self.a[1]) / len],
        )
    }

    /// How far along the face from `a` (m) the point `p` lies.
    pub fn along(&self, p: [f64; 2]) -> f64 {
        ((p[0] - self.a[0]) * (self.b[0] - self.a[0])
            + (p[1] - self.a[1]) * (self.b[1] - self.a[1]))
            / self.face().0
    }

    pub fn pressure_at(&self, y: f64, g_abs: f64) -> f64 {
        match self.pressure {
            InflowPressure::Hydrostatic { level_m } => (self.rho * g_abs * (level_m - y)).max(0.0),
            InflowPressure::Fixed { pa } => pa,
        }
    }
}

/// The seeding lattice's spacings along a zone's segment (tangent `t`) and across it: the
/// lattice's own spacings for a segment along an axis, their geometric mean otherwise.
fn zone_spacings([sx, sy]: [f64; 2], t: [f64; 2]) -> (f64, f64) {
    if t[1].abs() < 1e-9 {
        (sx, sy)
    } else if t[0].abs() < 1e-9 {
        (sy, sx)
    } else {
        let s = (sx * sy).sqrt();
        (s, s)
    }
}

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
}

impl Params {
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
    pub case: Case,
    pub params: Params,
    pub materials: MaterialMap,
    pub particles: Particles,
    pub zones: Vec<InflowZone>,
    pub time: f64,
    pub step: u64,
    pub next_id: u32,
    /// Budgets in f64: volume added by inflow and removed by deletion (m^2).
    pub inflow_volume: f64,
    pub deleted_volume: f64,
    pub deleted_count: u64,
    pub converted_count: u64,
    /// Fluid volume at the start (m^2).
    pub initial_volume: f64,
    /// Per deletion zone that holds its volume (`hold_volume`): the fluid volume in its
    /// x-range at the start and the slack, half the smallest particle volume (m^2).
    pub deletion_hold: Vec<Option<(f64, f64)>>,
    /// Per deletion zone: whether this step may remove particles (set at the step's start).
    pub deletion_open: Vec<bool>,
    /// Time step of the last step (s).
    pub last_dt: f64,
    /// The point sinks and their budgets, in the order of the case's `sinks`.
    pub sinks: Vec<SinkState>,
    /// The sea boundary's budgets (all zero without one).
    pub sea: SeaBudget,
    /// Steps, and their summed dt, since the salinity transport last ran.
    pub disp_steps: u32,
    pub disp_dt: f64,
    /// Fluid particles whose repulsion the gain cap (numerics.repulsion_gain_max) held in
    /// the last step.
    pub gain_capped: u64,
}

/// Volumes per unit thickness (m^2) a sea boundary has exchanged, in f64.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct SeaBudget {
    /// Integral over the band of the outflow q (V Gamma where Gamma > 0) dt.
    pub int_out: f64,
    /// Integral of the inflow (-V Gamma where Gamma < 0) dt.
    pub int_in: f64,
    /// Fluid volume of the particles deleted, and of those inserted.
    pub deleted: f64,
    pub inserted: f64,
    /// Salt (C times volume) that left and that entered.
    pub salt_out: f64,
    pub salt_in: f64,
    pub deleted_count: u64,
    pub inserted_count: u64,
    /// Water displaced in the band and not yet placed as a particle (m^2, negative when
    /// owed to the sea), and its salt: int_in - int_out = inserted - deleted + held.
    pub held: f64,
    pub held_salt: f64,
    /// The fractions of the last step's inflow and outflow that were net exchange, not a
    /// swap: the pressure equation takes only these parts of the band's Gamma (1 before
    /// the first step).
    pub ppe_in: f64,
    pub ppe_out: f64,
}

impl Default for SeaBudget {
    fn default() -> Self {
        SeaBudget {
            int_out: 0.0,
            int_in: 0.0,
            deleted: 0.0,
            inserted: 0.0,
            salt_out: 0.0,
            salt_in: 0.0,
            deleted_count: 0,
            inserted_count: 0,
            held: 0.0,
            held_salt: 0.0,
            ppe_in: 1.0,
            ppe_out: 1.0,
        }
    }
}

/// A point sink's state: its current rate and its budgets, all fluid volumes per unit
/// thickness (m^2) in f64.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct SinkState {
    pub point: [f64; 2],
    pub method: crate::case::SinkMethod,
    /// Rate (m^2/s) of the current step.
    pub rate: f64,
    /// 1 / sum_j V_j W_jk at the predicted positions of the current step (eq 10).
    pub zeta: f64,
    /// Integral of Q dt.
    pub int_q: f64,
    /// Fluid volume extracted (deleted particles and mass reductions, less restorations).
    pub extracted: f64,
    /// Salt extracted, sum of C times the volume.
    pub salt: f64,
    /// SPR and MRPR: volume removed since the last deletion (the trigger of the next).
    pub cycle: f64,
    /// Salinity of the recently extracted water (a running mean over about five particle
    /// volumes; -1 before the first extraction): the well's breakthrough curve.
    pub salinity: f64,
    pub deleted: u64,
}

impl SinkState {
    pub fn new(s: &crate::case::Sink, t: f64) -> SinkState {
        SinkState {
            point: s.point,
            method: s.method,
            rate: s.rate_at(t),
            zeta: 0.0,
            int_q: 0.0,
            extracted: 0.0,
            salt: 0.0,
            cycle: 0.0,
            salinity: -1.0,
            deleted: 0,
        }
    }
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

fn lattice_range(lo: f64, hi: f64, origin: f64, s: f64) -> std::ops::RangeInclusive<i64> {
    let i0 = ((lo - origin) / s - 0.5).floor() as i64;
    let i1 = ((hi - origin) / s - 0.5).ceil() as i64;
    i0.max(0)..=i1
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
        let n = &case.numerics;
        let dx = n.dx_m;
        let g_abs = (case.gravity[0].powi(2) + case.gravity[1].powi(2)).sqrt();
        let d = case.domain;
        Self::check_memory(case, available)?;

        let materials = MaterialMap::from_case(case);
        crate::material::check_screens(case, &materials)?;
        if let Some(sea) = &case.sea {
            check_sea_medium(case, sea, &materials)?;
        }
        let rho_f = case.fluids.fresh.density;
        let rho_s = case.fluids.salt.density;
        let density = |c: f64| rho_f + c * (rho_s - rho_f);

        // Inflow zones first, so that water regions leave their strips empty.
        let mut zones = Vec::new();
        for (k, z) in case.inflows.iter().enumerate() {
            let [a, b] = z.segment;
            let len = (b[0] - a[0]).hypot(b[1] - a[1]);
            let t = [(b[0] - a[0]) / len, (b[1] - a[1]) / len];
            let mut nrm = [-t[1], t[0]];
            if nrm[0] * z.velocity_m_s[0] + nrm[1] * z.velocity_m_s[1] < 0.0 {
                nrm = [-nrm[0], -nrm[1]];
            }
            let mid = [
                (a[0] + b[0]) / 2.0 - nrm[0] * z.thickness_m / 2.0,
                (a[1] + b[1]) / 2.0 - nrm[1] * z.thickness_m / 2.0,
            ];
            let eps = materials.at(mid).eps;
            let (st, sn) = zone_spacings(materials.lattice_at(mid), t);
            let cols = ((len / st).round() as usize).max(1);
            // the columns fit the segment; the rows take the rest of the lattice's area
            let sn = st * sn / (len / cols as f64);
            // whole rows of the medium's lattice, at least the thickness asked for (up to 5 %
            // of a row less): a particle that leaves the zone then has the volume of the
            // fluid particles around it (2.5 rows rounded to 2 made them 25 % larger, and
            // the recharged water packed 5-6 % denser than the lattice, docs/notebook/2026-12-17-oversized-recharge-zone.md)
            let rows = ((z.thickness_m / sn - 0.05).ceil() as usize).max(2);
            // a hundredth of a row past the domain's edge is the case's rounding (the
            // upconing tank's zones ask 49.859 mm of 3 rows of 16.6197 mm)
            let tol = 0.01 * sn;
            let seeded = rows as f64 * sn;
            let inside =
                |p: [f64; 2]| d.contains([p[0] - nrm[0] * seeded, p[1] - nrm[1] * seeded], tol);
            if !inside(a) || !inside(b) {
                return Err(Error::Invalid {
                    field: format!("inflows[{k}].thickness_m"),
                    reason: format!(
                        "is seeded as {rows} whole rows of the medium's {:.2} mm lattice, {:.2} mm, and that zone reaches outside the domain: move the segment or give a thickness that fits",
                        1e3 * sn,
                        1e3 * seeded
                    ),
                });
            }
            let vn = z.velocity_m_s[0] * nrm[0] + z.velocity_m_s[1] * nrm[1];
            zones.push(InflowZone {
                a,
                b,
                n: nrm,
                thickness: seeded,
                v: z.velocity_m_s,
                salinity: z.salinity,
                rho: density(z.salinity),
                pressure: z.pressure,
                cols,
                rows,
                vp: (len / cols as f64) * sn * eps,
                rate: vn * len,
                head: z.head_dependent.clone(),
                head_offset: 0.0,
                staggered: z.staggered,
            });
        }
        for (k, z) in zones.iter().enumerate() {
            let tan_speed = {
                let (_, t) = z.face();
                (z.v[0] * t[0] + z.v[1] * t[1]).abs()
            };
            if tan_speed > 1e-9 * (z.v[0].hypot(z.v[1])) {
                return Err(Error::Invalid {
                    field: format!("inflows[{k}].velocity_m_s"),
                    reason: "must be normal to the segment (an oblique inflow would carry particles out of the zone sideways)".into(),
                });
            }
        }
        let in_zone = |p: [f64; 2]| {
            zones.iter().any(|z| {
                let (rx, ry) = (p[0] - z.a[0], p[1] - z.a[1]);
                let along = z.along(p);
                let len = z.face().0;
                let normal = rx * z.n[0] + ry * z.n[1];
                along >= 0.0 && along <= len && normal <= 0.0 && normal >= -z.thickness
            })
        };

        let mut parts = Particles::default();
        let mut next_id = 0u32;
        // where water regions overlap, the first listed claims the lattice site
        let mut taken: std::collections::HashSet<(usize, i64, i64)> =
            std::collections::HashSet::new();
        // One lattice for open water, aligned to the domain corner, and one per medium,
        // aligned to its bounding box: each lattice's outer rows sit half a spacing inside.
        let mut lattices: Vec<(Option<usize>, [f64; 2], [f64; 2])> =
            vec![(None, materials.open_lattice, d.min)];
        for (k, m) in materials.media.iter().enumerate() {
            lattices.push((Some(k), m.lattice, m.origin));
        }
        for w in &case.water {
            let (Some((lo, hi)), Some(top)) = (w.bounds(), w.surface()) else {
                unreachable!("validated: a water region has a box or a polygon")
            };
            let inside = |p: [f64; 2]| match (&w.box_, &w.polygon) {
                (Some(b), _) => {
                    p[0] >= b.min[0] && p[0] < b.max[0] && p[1] >= b.min[1] && p[1] < b.max[1]
                }
                (_, Some(poly)) => point_in_polygon(p, poly),
                _ => false,
            };
            let rho = density(w.salinity);
            for (lat, &(medium, [sx, sy], o)) in lattices.iter().enumerate() {
                for i in lattice_range(lo[0], hi[0], o[0], sx) {
                    let x = o[0] + (i as f64 + 0.5) * sx;
                    if x <= d.min[0] || x >= d.max[0] {
                        continue;
                    }
                    for j in lattice_range(lo[1], top, o[1], sy) {
                        let y = o[1] + (j as f64 + 0.5) * sy;
                        if y >= top || y <= d.min[1] || y >= d.max[1] {
                            continue;
                        }
                        let p = [x, y];
                        if !inside(p)
                            || materials.medium_index(p) != medium
                            || in_zone(p)
                            || !taken.insert((lat, i, j))
                        {
                            continue;
                        }
                        let eps = materials.at(p).eps;
                        // fluid volume: the lattice cell times eps (about dx^2 on every lattice)
                        parts.push(
                            x,
                            y,
                            [0.0, 0.0],
                            0.0,
                            w.salinity,
                            rho,
                            sx * sy * eps,
                            FLUID,
                            0,
                            next_id,
                        );
                        next_id += 1;
                    }
                }
            }
        }
        // Inflow particles on a lattice aligned with their segment.
        for (k, z) in zones.iter().enumerate() {
            let (len, t) = z.face();
            let (st, sn) = (len / z.cols as f64, z.thickness / z.rows as f64);
            for r in 0..z.rows {
                for c in 0..z.cols {
                    let along = (c as f64 + 0.5) * st;
                    let back = (r as f64 + 0.5) * sn;
                    let x = z.a[0] + t[0] * along - z.n[0] * back;
                    let y = z.a[1] + t[1] * along - z.n[1] * back;
                    parts.push(
                        x, y, z.v, 0.0, z.salinity, z.rho, z.vp, INFLOW, k as u32, next_id,
                    );
                    next_id += 1;
                }
            }
        }
        if !parts.kind.contains(&FLUID) {
            return Err(Error::Empty);
        }
        for i in 0..parts.len() {
            let loc = materials.at([parts.x[i], parts.y[i]]);
            parts.eps[i] = loc.eps;
            parts.inv_kappa[i] = loc.inv_kappa;
            parts.h[i] = materials.h(loc.eps);
        }

        // Water depth and the initial hydrostatic pressure: each particle's pressure from the
        // water above it in its own column (the top of the fluid within one spacing in x).
        let fluid_idx: Vec<usize> = (0..parts.len())
            .filter(|&i| parts.kind[i] == FLUID)
            .collect();
        let ymin = fluid_idx
            .iter()
            .map(|&i| parts.y[i])
            .fold(f64::INFINITY, f64::min);
        let ymax = fluid_idx
            .iter()
            .map(|&i| parts.y[i])
            .fold(f64::NEG_INFINITY, f64::max);
        let has_open_water = fluid_idx.iter().any(|&i| parts.eps[i] >= 1.0);
        let has_porous = fluid_idx.iter().any(|&i| parts.eps[i] < 1.0);
        // p = 0 at the water's geometric surface, half a row spacing above the top row
        // (starting from the threshold-free rule's own Jacobi zero, about 1 spacing up,
        // kicked the top rows harder: the incomplete support there pushes outward too)
        let surface = surface_heights(&parts, &fluid_idx, d.min[0], d.max[0], dx);
        for &i in &fluid_idx {
            let half = 0.5 * materials.lattice_at([parts.x[i], parts.y[i]])[1];
            let top = surface.at(parts.x[i]) + half;
            parts.p[i] = parts.rho[i] * g_abs * (top - parts.y[i]).max(0.0);
        }
        // layered water (fresh over salt): each particle above i in its lattice column
        // adds (rho_j - rho_i) g times its row height, so the pressure integrates the
        // density of the column instead of taking i's own all the way up
        if parts.rho.iter().any(|&r| r != parts.rho[0]) {
            let mut columns: std::collections::HashMap<u64, Vec<usize>> = Default::default();
            for &i in &fluid_idx {
                columns.entry(parts.x[i].to_bits()).or_default().push(i);
            }
            for col in columns.values_mut() {
                col.sort_by(|&a, &b| parts.y[b].total_cmp(&parts.y[a]));
                // walking down: sum of rho_j s_j and of s_j over the particles above
                let (mut mass, mut height) = (0.0, 0.0);
                for &i in col.iter() {
                    parts.p[i] += g_abs * (mass - parts.rho[i] * height);
                    let sy = materials.lattice_at([parts.x[i], parts.y[i]])[1];
                    mass += parts.rho[i] * sy;
                    height += sy;
                }
            }
        }
        for i in 0..parts.len() {
            if parts.kind[i] == INFLOW {
                parts.p[i] = zones[parts.zone[i] as usize].pressure_at(parts.y[i], g_abs);
            }
        }
        let water_depth = (ymax - ymin + dx).max(dx);
        let confined = case.walls.top != crate::case::WallKind::Open
            && fluid_idx.iter().any(|&i| {
                parts.y[i] + materials.lattice_at([parts.x[i], parts.y[i]])[1] > d.max[1]
            });
        let c0 = parts.c.first().copied().unwrap_or(0.0);
        let has_salt = parts.c.iter().any(|&c| c != c0)
            || zones.iter().any(|z| z.salinity != c0)
            || case.sea.is_some_and(|s| s.salinity != c0);
        let h_max = materials.h(materials.min_eps());
        let wall_spacing = dx / 2.0;
        let params = Params {
            dx,
            h_factor: n.h_factor,
            gravity: case.gravity,
            g_abs,
            rho_fresh: rho_f,
            rho_salt: rho_s,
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
            h_max,
            wall_spacing,
            r_c: 0.8 * wall_spacing,
            lj_floor: n.wall_force_floor_gh * g_abs * water_depth,
            water_depth,
            has_open_water,
            has_porous,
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
        };
        let initial_volume = fluid_idx.iter().map(|&i| parts.vp[i]).sum();
        let mut scene = Scene {
            case: case.clone(),
            params,
            materials,
            particles: parts,
            zones,
            time: case.run.start_time_s,
            step: 0,
            next_id,
            inflow_volume: 0.0,
            deleted_volume: 0.0,
            deleted_count: 0,
            converted_count: 0,
            initial_volume,
            deletion_hold: Vec::new(),
            deletion_open: vec![true; case.deletions.len()],
            last_dt: 0.0,
            sinks: case
                .sinks
                .iter()
                .map(|s| SinkState::new(s, case.run.start_time_s))
                .collect(),
            sea: SeaBudget::default(),
            disp_steps: 0,
            disp_dt: 0.0,
            gain_capped: 0,
        };
        let slack = 0.5
            * fluid_idx
                .iter()
                .map(|&i| scene.particles.vp[i])
                .fold(f64::INFINITY, f64::min);
        scene.deletion_hold = case
            .deletions
            .iter()
            .map(|d| d.hold_volume.then(|| (scene.volume_in(d.x_range_m), slack)))
            .collect();
        for k in 0..scene.zones.len() {
            if let Some(hd) = scene.zones[k].head.clone() {
                scene.zones[k].head_offset =
                    hd.boundary_head_m - crate::probe::internal_head(&scene, &hd, 0.0);
            }
        }
        Ok(scene)
    }

    /// Fluid volume Vp of the particles whose x lies in [x0, x1] (m^2), in f64.
    pub fn volume_in(&self, [x0, x1]: [f64; 2]) -> f64 {
        let pt = &self.particles;
        (0..pt.len())
            .filter(|&i| pt.kind[i] == FLUID && pt.x[i] >= x0 && pt.x[i] <= x1)
            .map(|i| pt.vp[i])
            .sum()
    }

    /// What the seeding changed from the case, one line each: inflow zones whose thickness
    /// was rounded up to whole rows of the medium's lattice.
    pub fn notes(&self) -> Vec<String> {
        self.case
            .inflows
            .iter()
            .zip(&self.zones)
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
        self.sinks.iter().map(|s| s.extracted).sum::<f64>() + self.sea.deleted - self.sea.inserted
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

/// A sea boundary exchanges through the porous medium along its wall: open water there
/// (eps = 1, no conductivity) could exchange nothing, so such a scene is refused. The wall's
/// first half spacing is sampled every spacing from the floor to the sea level (or the top).
fn check_sea_medium(case: &Case, sea: &crate::case::Sea, materials: &MaterialMap) -> Result<()> {
    let d = &case.domain;
    let dx = case.numerics.dx_m;
    let x = match sea.side {
        crate::case::Side::Left => d.min[0] + 0.5 * dx,
        crate::case::Side::Right => d.max[0] - 0.5 * dx,
    };
    let top = sea.level_m.min(d.max[1]);
    let mut y = d.min[1] + 0.5 * dx;
    while y < top {
        if materials.at([x, y]).eps >= 1.0 {
            return Err(Error::Invalid {
                field: "sea.side".into(),
                reason: format!(
                    "the sea's wall has open water beside it at y = {y:.4} m: a sea boundary \
                     exchanges through a porous medium along its wall (model the open sea as \
                     water, or put the medium against the wall)"
                ),
            });
        }
        y += dx;
    }
    Ok(())
}

/// Height of the highest fluid particle per column of width dx, for the initial pressure and
/// the water-table diagnostic.
pub struct Surface {
    x0: f64,
    w: f64,
    top: Vec<f64>,
}

impl Surface {
    pub fn at(&self, x: f64) -> f64 {
        let k = (((x - self.x0) / self.w).floor() as isize).clamp(0, self.top.len() as isize - 1)
            as usize;
        // the highest of the column and its neighbours: columns in porous media are wider
        // than dx, so a column may hold no particle of its own
        let lo = k.saturating_sub(1);
        let hi = (k + 1).min(self.top.len() - 1);
        self.top[lo..=hi]
            .iter()
            .cloned()
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

pub fn surface_heights(p: &Particles, idx: &[usize], xmin: f64, xmax: f64, dx: f64) -> Surface {
    let n = (((xmax - xmin) / dx).ceil() as usize).max(1);
    let mut top = vec![f64::NEG_INFINITY; n];
    for &i in idx {
        let k = (((p.x[i] - xmin) / dx).floor() as isize).clamp(0, n as isize - 1) as usize;
        top[k] = top[k].max(p.y[i]);
    }
    Surface {
        x0: xmin,
        w: dx,
        top,
    }
}
