//! The scene file: its JSON schema (serde, unknown fields rejected) and its validation.
//!
//! Every field is documented with its unit in `docs/scene-format.md`. Parsing goes through
//! `serde_path_to_error`, so that a wrong type or an unknown field is reported with the
//! path of the field (`numerics.dx_m`) as well as the line and column.

use crate::error::{Error, Result};
use crate::geometry::{point_in_polygon, polygon_self_intersects};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One scene, as read from `cases/*.json`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// A short name, used in output headers.
    pub name: String,
    /// Free text for the reader of the case file.
    #[serde(default)]
    pub description: String,
    pub domain: Domain,
    /// Gravitational acceleration (m/s^2), usually `[0, -9.81]`.
    pub gravity: [f64; 2],
    pub fluids: Fluids,
    /// Porous media. Where media overlap, the first listed wins. Outside every medium the
    /// water is open (porosity 1, no drag).
    #[serde(default)]
    pub media: Vec<Medium>,
    /// Initial water: the particles are seeded in these regions.
    pub water: Vec<WaterRegion>,
    pub walls: Walls,
    #[serde(default)]
    pub inflows: Vec<Inflow>,
    #[serde(default)]
    pub deletions: Vec<Deletion>,
    /// Point sinks (pumping wells), section 2.3 of the paper.
    #[serde(default)]
    pub sinks: Vec<Sink>,
    /// A sea behind one side wall, exchanging water with the aquifer (optional).
    #[serde(default)]
    pub sea: Option<Sea>,
    pub numerics: Numerics,
    pub run: Run,
    #[serde(default)]
    pub outputs: Outputs,
    #[serde(default)]
    pub diagnostics: Vec<Diagnostic>,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    /// Lower-left corner (m).
    pub min: [f64; 2],
    /// Upper-right corner (m).
    pub max: [f64; 2],
}

impl Domain {
    pub fn contains(&self, p: [f64; 2], tol: f64) -> bool {
        p[0] >= self.min[0] - tol
            && p[0] <= self.max[0] + tol
            && p[1] >= self.min[1] - tol
            && p[1] <= self.max[1] + tol
    }
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    /// Density (kg/m^3).
    pub density: f64,
    /// Dynamic viscosity (Pa s).
    pub viscosity: f64,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Fluids {
    pub fresh: Fluid,
    pub salt: Fluid,
    /// Molecular diffusion coefficient D_m of salt in water (m^2/s); in a porous medium the
    /// effective value is D_m eps^(4/3) (eq 33). Default 0.
    #[serde(default)]
    pub molecular_diffusion_m2_s: f64,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum FluidRef {
    Fresh,
    Salt,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Dispersivity {
    /// Longitudinal dispersivity d_l (m).
    pub longitudinal: f64,
    /// Transverse dispersivity d_t (m).
    pub transverse: f64,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Medium {
    pub name: String,
    /// Closed polygon (m), at least 3 vertices, not self-intersecting, inside the domain.
    pub polygon: Vec<[f64; 2]>,
    /// Porosity eps in (0, 1].
    pub porosity: f64,
    /// Hydraulic conductivity K (m/s); give this or `permeability_m2`, not both.
    #[serde(default)]
    pub conductivity_m_s: Option<f64>,
    /// Intrinsic permeability kappa (m^2).
    #[serde(default)]
    pub permeability_m2: Option<f64>,
    /// Which fluid's density and viscosity turn K into kappa = K mu / (rho g). Default fresh.
    #[serde(default = "default_fresh")]
    pub conductivity_fluid: FluidRef,
    /// Dispersivities (m); used by salinity transport.
    #[serde(default)]
    pub dispersivity_m: Option<Dispersivity>,
    /// Width (m) of a linear ramp of porosity, drag and h inside the polygon, from its edges
    /// that face open water. 0 keeps the jump sharp (the paper).
    #[serde(default)]
    pub ramp_width_m: f64,
}

fn default_fresh() -> FluidRef {
    FluidRef::Fresh
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BoxShape {
    pub min: [f64; 2],
    pub max: [f64; 2],
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WaterRegion {
    /// An axis-aligned box (m). Give `box` or `polygon`.
    #[serde(default, rename = "box")]
    pub box_: Option<BoxShape>,
    /// A polygon (m).
    #[serde(default)]
    pub polygon: Option<Vec<[f64; 2]>>,
    /// Relative salinity C in [0, 1] (0 fresh, 1 salt).
    #[serde(default)]
    pub salinity: f64,
    /// Water fills the region only below this level (m). Default: the whole region.
    #[serde(default)]
    pub fill_level_m: Option<f64>,
}

impl WaterRegion {
    /// The region's bounding box (lower-left, upper-right corners); None for a region with
    /// neither shape (refused by validation).
    pub fn bounds(&self) -> Option<([f64; 2], [f64; 2])> {
        match (&self.box_, &self.polygon) {
            (Some(b), _) => Some((b.min, b.max)),
            (_, Some(p)) => {
                let fold = |k: usize, f: fn(f64, f64) -> f64, init: f64| {
                    p.iter().map(|v| v[k]).fold(init, f)
                };
                Some((
                    [
                        fold(0, f64::min, f64::INFINITY),
                        fold(1, f64::min, f64::INFINITY),
                    ],
                    [
                        fold(0, f64::max, f64::NEG_INFINITY),
                        fold(1, f64::max, f64::NEG_INFINITY),
                    ],
                ))
            }
            _ => None,
        }
    }

    /// The water's initial surface: the fill level, or the top of the region below it.
    pub fn surface(&self) -> Option<f64> {
        let (_, hi) = self.bounds()?;
        Some(self.fill_level_m.unwrap_or(hi[1]).min(hi[1]))
    }
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum WallKind {
    NoSlip,
    FreeSlip,
    /// No wall: particles may leave (they are then counted as lost).
    Open,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Walls {
    pub left: WallKind,
    pub right: WallKind,
    pub bottom: WallKind,
    pub top: WallKind,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum InflowPressure {
    /// p = rho |g| (level_m - y), never below 0.
    Hydrostatic { level_m: f64 },
    /// A fixed pressure (Pa).
    Fixed { pa: f64 },
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Inflow {
    #[serde(default)]
    pub name: String,
    /// The face (m) through which inflow particles enter the fluid. The zone of inflow
    /// particles lies upstream of it, `thickness_m` deep.
    pub segment: [[f64; 2]; 2],
    /// Zone depth (m); at least the kernel support 2h.
    pub thickness_m: f64,
    /// Darcy velocity (m/s) of the inflow; it must cross the segment. With
    /// `head_dependent` only its direction counts.
    pub velocity_m_s: [f64; 2],
    /// Relative salinity C in [0, 1] of the water that enters.
    #[serde(default)]
    pub salinity: f64,
    pub pressure: InflowPressure,
    /// The inflow speed follows the head inside the model (eq 15-16 as read in
    /// docs/method.md): q = M (H_b - H_t) / (length thickness), never negative.
    #[serde(default)]
    pub head_dependent: Option<HeadDependent>,
    /// Convert the zone's particles to fluid lane by lane instead of a whole row at once:
    /// the lane k along the segment converts where its particles are a fraction
    /// phi_k in [0, 1) of a row past the face (phi_k from the golden-ratio sequence), so
    /// a slow zone feeds the fluid a particle at a time. Off by default.
    #[serde(default)]
    pub staggered: bool,
}

/// A head-dependent inflow (the Werner et al. 2009 side boundaries).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct HeadDependent {
    /// Conductance M (m^2/s).
    pub conductance_m2_s: f64,
    /// The length (m) of the conductance's denominator.
    pub length_m: f64,
    /// Tank thickness (m).
    pub thickness_m: f64,
    /// Boundary head H_b (m).
    pub boundary_head_m: f64,
    /// Points where the internal head H_t is read: the mean of y + p / (rho_fresh |g|)
    /// there, the pressure interpolated with the kernel.
    pub probes: Vec<[f64; 2]>,
}

impl HeadDependent {
    /// Inflow Darcy speed (m/s) for the internal head h_t.
    pub fn speed(&self, h_t: f64) -> f64 {
        (self.conductance_m2_s * (self.boundary_head_m - h_t) / (self.length_m * self.thickness_m))
            .max(0.0)
    }
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Deletion {
    /// x-range (m) in which the zone acts.
    pub x_range_m: [f64; 2],
    /// Particles above this level (m) are removed.
    pub above_y_m: f64,
    /// Hold the water volume in the x-range at its start: remove the particles above the
    /// level only in a step that begins with more than that volume (by half the smallest
    /// particle's). Without it the zone is one-sided: water that waves lift past the level
    /// goes, and nothing gives it back.
    #[serde(default)]
    pub hold_volume: bool,
}

/// The side wall a sea lies behind.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    Left,
    Right,
}

fn d_one() -> f64 {
    1.0
}
fn d_two() -> f64 {
    2.0
}
fn d_exchange_length() -> f64 {
    4.0
}

/// A sea boundary: the side is an ordinary wall, and the fluid particles of a band along
/// it exchange water with a sea at rest through a head-dependent source term of the
/// pressure equation (docs/method.md, "The sea boundary").
#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Sea {
    pub side: Side,
    /// Sea level (m).
    pub level_m: f64,
    /// Salinity C of the sea water, in [0, 1]; default 1.
    #[serde(default = "d_one")]
    pub salinity: f64,
    /// c, the factor by which the SPH pressure at rest stands above hydrostatic; by default
    /// the one measured for the pressure gradient the band's medium takes (`sea::lattice_factor`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lattice_factor: Option<f64>,
    /// L_c of q = K (h - h_sea) / L_c, in lattice spacings; default 4.
    #[serde(default = "d_exchange_length")]
    pub exchange_length_spacings: f64,
    /// Width of the exchange band along the wall, in smoothing lengths; default 2.
    #[serde(default = "d_two")]
    pub band_width_h: f64,
}

/// How a sink removes the fluid it extracts (section 2.3).
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SinkMethod {
    /// Single particle removal: the particle nearest the sink is deleted each time the
    /// extracted volume reaches its fluid volume.
    Spr,
    /// Mass reduction, particle removal: every step the sink's particles lose Q dt of fluid
    /// volume split by kernel weight; when it adds up to the nearest particle's volume that
    /// particle is deleted and the others get their volume back.
    MrprK,
    /// As `mrpr_k`, the loss split evenly.
    MrprE,
    /// Continuous mass reduction: the loss split evenly, a particle deleted once it holds
    /// less than 1 % of its volume (its residual credited against later removals).
    Cmr,
}

/// A point sink. The rate is the extracted fluid volume per time: per unit thickness in
/// 2D (`rate_m2_s`), or in 3D with the tank's thickness (`rate_m3_s` and `thickness_m`).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Sink {
    #[serde(default)]
    pub name: String,
    /// Sink point (m).
    pub point: [f64; 2],
    pub method: SinkMethod,
    /// Extraction rate per unit thickness (m^2/s) from the start.
    #[serde(default)]
    pub rate_m2_s: Option<f64>,
    /// Extraction rate (m^3/s) from the start; needs `thickness_m`.
    #[serde(default)]
    pub rate_m3_s: Option<f64>,
    /// Thickness (m) of the 3D tank a `rate_m3_s` is divided by.
    #[serde(default)]
    pub thickness_m: Option<f64>,
    /// Later rates, as [time s, rate] in the unit of the rate given: each holds from its
    /// time until the next (times increasing).
    #[serde(default)]
    pub schedule: Vec<[f64; 2]>,
    /// The well's screen around the sink point, where the sand's drag is reduced.
    #[serde(default)]
    pub screen: Option<WellScreen>,
}

/// A well screen: a vertical strip one column of the surrounding medium's lattice wide and
/// `length_m` long, centred on the sink point, whose drag is `drag_factor` times the
/// medium's (the paper's screen has none; docs/validation/well-screen.md, for why a factor).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WellScreen {
    pub length_m: f64,
    pub drag_factor: f64,
}

impl Sink {
    /// The 2D rate (m^2/s) at time t.
    pub fn rate_at(&self, t: f64) -> f64 {
        let scale = match (self.rate_m2_s, self.rate_m3_s, self.thickness_m) {
            (Some(_), _, _) => 1.0,
            (None, Some(_), Some(w)) => 1.0 / w,
            _ => 0.0,
        };
        let mut q = self.rate_m2_s.or(self.rate_m3_s).unwrap_or(0.0);
        for s in &self.schedule {
            if t >= s[0] {
                q = s[1];
            }
        }
        q * scale
    }

    /// The first schedule time after t (infinite when none).
    pub fn next_change(&self, t: f64) -> f64 {
        self.schedule
            .iter()
            .map(|s| s[0])
            .find(|&ts| ts > t)
            .unwrap_or(f64::INFINITY)
    }
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum TimeStep {
    /// A fixed step (s); refused if it is above a stability limit of the scene.
    FixedS(f64),
    /// Adaptive step from the limits below, each a factor on its limit.
    Adaptive(AdaptiveDt),
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AdaptiveDt {
    /// dt <= cfl h / u_max (eq 38; u the intrinsic speed). Default 0.25.
    #[serde(default = "d_cfl")]
    pub cfl: f64,
    /// dt <= viscous h^2 / nu (eq 39). Default 0.125.
    #[serde(default = "d_visc")]
    pub viscous: f64,
    /// Open water: dt <= open_water h / sqrt(g H) (H the water depth). Blows up above about
    /// 0.7 (docs/method.md); at 0.5 water at rest still rang at 2e-4 m/s after 2 s, at 0.3 it
    /// settled to 3e-5 m/s. Default 0.3.
    #[serde(default = "d_open")]
    pub open_water: f64,
    /// Salinity transport: dt <= dispersion h^2 / D_max (the explicit diffusion limit, D_max
    /// the largest dispersion coefficient). Default 0.125.
    #[serde(default = "d_visc")]
    pub dispersion: f64,
    /// Explicit drag: dt <= drag 2 / lambda. Default 0.5.
    #[serde(default = "d_drag")]
    pub drag: f64,
    /// Porous media (semi-implicit drag): dt <= porous eps s^2 / (K H), the explicit limit of
    /// the Boussinesq water-table diffusion. Default 0.5.
    #[serde(default = "d_porous")]
    pub porous: f64,
    /// Upper bound (s). Default 0.05.
    #[serde(default = "d_max")]
    pub max_s: f64,
}

fn d_cfl() -> f64 {
    0.25
}
fn d_visc() -> f64 {
    0.125
}
fn d_open() -> f64 {
    0.3
}
fn d_drag() -> f64 {
    0.5
}
fn d_porous() -> f64 {
    0.5
}
fn d_max() -> f64 {
    0.05
}

impl Default for AdaptiveDt {
    fn default() -> Self {
        AdaptiveDt {
            cfl: d_cfl(),
            viscous: d_visc(),
            dispersion: d_visc(),
            open_water: d_open(),
            drag: d_drag(),
            porous: d_porous(),
            max_s: d_max(),
        }
    }
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Drag {
    /// The paper: stable for dt < 2 / lambda only.
    Explicit,
    /// Consistent semi-implicit drag (docs/method.md); a departure from the paper.
    SemiImplicit,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Default)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum PressureGradient {
    /// Eq 29 where salinity is uniform, the capped repulsion (k = 1) where it varies.
    #[default]
    Auto,
    Symmetric,
    CappedRepulsion(f64),
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum DispersionForm {
    #[default]
    Tensor,
    Harmonic,
}

/// What the Jacobi sweeps do with a negative pressure.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum NegativePressure {
    /// Keep it (the paper; a sink or a draining column may pull the pressure below 0).
    #[default]
    Allow,
    /// p = max(p, 0) after each sweep, as free-surface ISPH codes do: open water that hits
    /// a wall fast (a dam break) pairs its particles under tension and blows up without it.
    Clamp,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum SaltWeight {
    #[default]
    Conservative,
    Paper,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum FreeSurface {
    /// No threshold: missing neighbours count as air at p = 0, the missing fraction taken
    /// from the geometric kernel sum (docs/method.md); a departure from the paper.
    ThresholdFree,
    /// The paper: p = 0 where the kernel sum sum_j V_j W_ij is below this value.
    Threshold(f64),
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Numerics {
    /// Particle spacing dx0 in open water (m); dx0 / sqrt(eps) in porous media.
    pub dx_m: f64,
    /// h = h_factor dx0 / sqrt(eps). Default 1.2 (the paper).
    #[serde(default = "d_hf")]
    pub h_factor: f64,
    pub dt: TimeStep,
    /// Jacobi pressure sweeps per step (the paper: 1).
    #[serde(default = "d_sweeps")]
    pub pressure_sweeps: u32,
    pub drag: Drag,
    pub free_surface: FreeSurface,
    /// Pair weight of the salinity transport: `conservative` (m_j / (rho_j (eps_i + eps_j)/2),
    /// conserves the salt content sum Vp C exactly across porosity jumps; the default) or
    /// `paper` (m_j / (eps_j rho_j), eq 34, conserves sum V C).
    #[serde(default)]
    pub salt_weight: SaltWeight,
    /// The pressure gradient of the correction: `symmetric` (eq 29, the paper),
    /// `{ "capped_repulsion": k }`: the difference form sum_j V_j (p_j - p_i) grad W plus the
    /// symmetric form's repulsion 2 p_i sum_j V_j grad W with p_i capped at k rho |g| dx
    /// (identical to eq 29 where p_i is below the cap, near a free surface; deeper down it
    /// keeps the repulsion that holds particles apart without letting a slight compression
    /// hold back a density-driven flow: with eq 29 a porous lock exchange stalled after
    /// 6 mm), or `auto` (the default): eq 29 where salinity is uniform, and where it varies
    /// or the aquifer is confined (a closed top with the water filling the domain to it)
    /// k = 1 in porous media and eq 29 in open water (where the cap let water at rest ring).
    #[serde(default)]
    pub pressure_gradient: PressureGradient,
    /// Pair form of the anisotropic dispersion: `tensor` (4 e.D.e - tr D, the SPH form that
    /// is exact for a diagonal tensor, clamped at 0 where the anisotropy exceeds 3; the
    /// default) or `harmonic` (the paper's 2 (e_1^2/D_11 + e_2^2/D_22)^-1, which measured
    /// 19 % low longitudinally and 15 % high transversely at D_L/D_T = 2.5).
    #[serde(default)]
    pub dispersion_form: DispersionForm,
    /// Floor on the Lennard-Jones strength V_L, as a fraction of g H. Default 0.05
    /// (docs/method.md: 0.01 to 0.1 keeps particles off the walls).
    #[serde(default = "d_lj")]
    pub wall_force_floor_gh: f64,
    /// Salinity transport every k steps with the step k dt (default 1: every step). The
    /// dispersion limit then applies to k dt; where it is far above the flow's step (a
    /// porous lens: about 200 s against 1e-2 s) k = 10 costs a tenth of the transport.
    #[serde(default = "d_every")]
    pub dispersion_every_steps: u32,
    /// `allow` (default, the paper) or `clamp` (p >= 0 after each Jacobi sweep).
    #[serde(default)]
    pub negative_pressure: NegativePressure,
    /// Fickian particle shifting (a departure from the paper): after the correction each
    /// fluid particle moves by -A h |u/eps| dt grad(sum_j V_j W_ij), A this coefficient
    /// (Lind et al. 2012 use 2), towards emptier parts of its support, so that particles do
    /// not pair or pack over long runs. The shift is proportional to the particle's own
    /// displacement, so water at rest is untouched; particles whose kernel sum is under
    /// 0.95 (the free surface) are not shifted. Default 0: off.
    #[serde(default)]
    pub shifting: f64,
    /// Density relaxation (a departure from the paper): the pressure equation's target
    /// divergence is beta max(C_i - 1, 0) / dt instead of 0, C_i = sum_j V_j W_ij the
    /// kernel sum at x* (1 on the seeding lattice) and beta this coefficient, so that a
    /// particle packed denser than the lattice is pushed apart by a fraction beta of its
    /// excess per step. The divergence form alone lets compression accumulate. Default 0.
    #[serde(default)]
    pub density_relaxation: f64,
    /// `cubic_spline` (eq 12, the paper's; the default) or `wendland_c2` (a departure: the
    /// Wendland C2 kernel, with the same support 2h, does not let particles pair, so that
    /// open water settles and stays at rest; docs/method.md, "Departures from the paper").
    #[serde(default)]
    pub kernel: crate::kernel::Kernel,
    /// Largest gain a of the correction's repulsive part in porous media (a departure from
    /// the paper): the symmetric gradient's repulsion 2 (p_i / rho_i) sum_j V_j grad W is a
    /// spring that the correction integrates explicitly, with gain a = dt^2 s 2 (p / rho)
    /// K / h^2 (s the drag factor, K `kernel::repulsion_stiffness`), and above a = 2 a
    /// displaced particle overshoots: deep porous water near a well screen jittered at
    /// centimetres per second. Where a would pass this value the repulsion's pressure is
    /// capped so that it does not (docs/method.md, "The repulsion's gain"). Default 1.5; `null`
    /// turns the cap off. Open water is untouched (its step limit holds a under 2).
    #[serde(default = "d_rgm")]
    pub repulsion_gain_max: Option<f64>,
}

fn d_hf() -> f64 {
    1.2
}
fn d_rgm() -> Option<f64> {
    Some(1.5)
}
fn d_sweeps() -> u32 {
    1
}
fn d_every() -> u32 {
    1
}
fn d_lj() -> f64 {
    0.05
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Run {
    #[serde(default)]
    pub start_time_s: f64,
    pub end_time_s: f64,
    pub output_every_s: f64,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Outputs {
    /// VTK particle files and a .pvd series. Default true.
    #[serde(default = "d_true")]
    pub vtk: bool,
    /// PNG pictures of pressure and salinity. Default true.
    #[serde(default = "d_true")]
    pub png: bool,
    /// Width of the PNG pictures (px). Default 640.
    #[serde(default = "d_png_w")]
    pub png_width_px: u32,
    /// A checkpoint (checkpoint.json) at each output time, from which `eisph resume`
    /// goes on. Default true.
    #[serde(default = "d_true")]
    pub checkpoint: bool,
}

fn d_true() -> bool {
    true
}
fn d_png_w() -> u32 {
    640
}

impl Default for Outputs {
    fn default() -> Self {
        Outputs {
            vtk: true,
            png: true,
            png_width_px: d_png_w(),
            checkpoint: true,
        }
    }
}

/// Extra diagnostics written as columns of diagnostics.csv.
#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Diagnostic {
    /// Height (m) of the free surface at x: the top of the water column standing on the
    /// lowest fluid particle within one smoothing length of x (particles above a gap of
    /// more than two spacings, such as falling recharge, do not count), plus half a
    /// spacing. Column `water_table_m_x<X>`.
    WaterTable { x_m: f64 },
    /// SPH-interpolated pressure (Pa) at a point. Column `pressure_pa_<X>_<Y>`.
    PressureAt { point: [f64; 2] },
    /// Piezometric head y + p / (rho |g|) (m) at a point, from the SPH-interpolated
    /// pressure: what a piezometer there reads. Column `head_m_<X>_<Y>`.
    Head { point: [f64; 2] },
    /// The farthest x (m) that salt water (C >= 0.5) reaches within one smoothing length of
    /// the level y: the toe of a salt wedge advancing to the right. Column
    /// `salt_max_x_m_y<Y>`.
    SaltMaxX { y_m: f64 },
    /// The smallest x (m) that salt water (C >= 0.5) reaches within one smoothing length of
    /// the level y: the toe of a salt wedge advancing to the left, as from a sea on the
    /// right. Column `salt_min_x_m_y<Y>`.
    SaltMinX { y_m: f64 },
    /// The smallest x (m) of fresh water (C < 0.5) within one smoothing length of the level
    /// y: the toe of fresh water advancing to the left. Column `fresh_min_x_m_y<Y>`.
    FreshMinX { y_m: f64 },
    /// Depth (m) below `sea_level_m` of the top of the salt water (C >= 0.5) within one
    /// smoothing length of x: the fresh-salt interface under a lens. Column
    /// `interface_depth_m_x<X>`.
    InterfaceDepth { x_m: f64, sea_level_m: f64 },
    /// The freshwater lens: depth (m) below `sea_level_m` of the C = 0.5 interface (the top
    /// of the salt water) at the right end of `x_range_m` (the island centre on a symmetry
    /// wall), and its maximum over the range, sampled every smoothing length. Columns
    /// `lens_depth_m` and `lens_depth_max_m`.
    LensDepth {
        sea_level_m: f64,
        x_range_m: [f64; 2],
    },
    /// Upconing under a well: height (m) above `initial_m` of the C = 0.5 contour on the
    /// vertical line x (the salinity interpolated with the kernel, walking up from the
    /// floor). Column `apex_height_m`.
    ApexHeight { x_m: f64, initial_m: f64 },
    /// Mean Darcy velocity (m/s) of the fluid particles inside a box. Columns
    /// `mean_u_m_s_<i>`, `mean_v_m_s_<i>`.
    MeanVelocity { min: [f64; 2], max: [f64; 2] },
    /// An isochlor: the x (m) where the salinity, interpolated with the kernel along the
    /// horizontal line y (so that it does not jump with single particles), first reaches
    /// `level`, walking from the `from` wall (the land side: `left` for a sea on the
    /// right) in steps of a tenth of dx; NaN where the line never reaches it. The toe of a
    /// salt wedge is the isochlor along the floor. Column `isochlor_x_m_c<LEVEL>_y<Y>`.
    Isochlor { y_m: f64, level: f64, from: Side },
}

impl Case {
    /// Reads and validates a case file.
    pub fn load(path: &Path) -> Result<Case> {
        let bytes = std::fs::read(path).map_err(|e| Error::Io {
            what: format!("cannot read case file {}", path.display()),
            source: e,
        })?;
        let text = String::from_utf8(bytes).map_err(|e| {
            // where the first byte that is not UTF-8 stands, as a line and column
            let good = &e.as_bytes()[..e.utf8_error().valid_up_to()];
            let line = 1 + good.iter().filter(|&&b| b == b'\n').count();
            let column = 1 + good.iter().rev().take_while(|&&b| b != b'\n').count();
            Error::Json {
                file: path.display().to_string(),
                field: String::new(),
                line,
                column,
                message: "the file is not UTF-8 text here".into(),
            }
        })?;
        let case = Case::parse(&text, &path.display().to_string())?;
        case.validate()?;
        Ok(case)
    }

    /// Parses JSON text (no validation), naming the field path, line and column on error.
    pub fn parse(text: &str, origin: &str) -> Result<Case> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let case = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            // the path's last segment is `?` where the parser stood between fields (a
            // trailing comma): the field is its parent
            let path = path.strip_suffix(".?").unwrap_or(&path).to_string();
            let mut message = strip_position(&inner.to_string());
            if message == "trailing characters" && !path.is_empty() {
                // serde's word for an array with more values than the field takes
                message = "more values than the field takes (a point is [x, y])".into();
            }
            Error::Json {
                file: origin.to_string(),
                field: if path == "." || path == "?" {
                    String::new()
                } else {
                    path
                },
                line: inner.line(),
                column: inner.column(),
                message: cut(&message),
            }
        })?;
        // text after the scene's closing brace (a second object, junk) is an error, not
        // silently ignored
        de.end().map_err(|e| Error::Json {
            file: origin.to_string(),
            field: String::new(),
            line: e.line(),
            column: e.column(),
            message: "text after the scene's closing brace".into(),
        })?;
        Ok(case)
    }

    /// Checks every physical and geometric constraint; the first violation is returned.
    pub fn validate(&self) -> Result<()> {
        let d = &self.domain;
        finite("domain.min", &d.min)?;
        finite("domain.max", &d.max)?;
        if d.max[0] <= d.min[0] || d.max[1] <= d.min[1] {
            return bad(
                "domain",
                format!("max {:?} must exceed min {:?} in x and y", d.max, d.min),
            );
        }
        finite("gravity", &self.gravity)?;
        // the scene is a vertical section with y up: the free surface, the water table,
        // the hydrostatic start and the sea's head all measure depth along -y
        if self.gravity[0] != 0.0 || self.gravity[1] >= 0.0 {
            return bad(
                "gravity",
                format!(
                    "{:?} must point down the y axis, [0, -g] (y is up in a scene)",
                    self.gravity
                ),
            );
        }
        for (name, f) in [("fresh", &self.fluids.fresh), ("salt", &self.fluids.salt)] {
            positive(&format!("fluids.{name}.density"), f.density)?;
            positive(&format!("fluids.{name}.viscosity"), f.viscosity)?;
            if !(LIQUID_DENSITY.0..=LIQUID_DENSITY.1).contains(&f.density) {
                return bad(
                    &format!("fluids.{name}.density"),
                    format!(
                        "{} kg/m^3 is not a liquid's density ({}-{} kg/m^3)",
                        f.density, LIQUID_DENSITY.0, LIQUID_DENSITY.1
                    ),
                );
            }
        }
        non_negative(
            "fluids.molecular_diffusion_m2_s",
            self.fluids.molecular_diffusion_m2_s,
        )?;
        if self.fluids.salt.density < self.fluids.fresh.density {
            return bad(
                "fluids.salt.density",
                format!(
                    "{} kg/m^3 is below the fresh density {} kg/m^3",
                    self.fluids.salt.density, self.fluids.fresh.density
                ),
            );
        }
        let diag = ((d.max[0] - d.min[0]).powi(2) + (d.max[1] - d.min[1]).powi(2)).sqrt();
        let tol = 1e-9 * diag;
        for (k, m) in self.media.iter().enumerate() {
            let f = format!("media[{k}]");
            check_polygon(&format!("{f}.polygon"), &m.polygon, d, tol)?;
            if !(m.porosity > 0.0 && m.porosity <= 1.0) {
                return bad(
                    &format!("{f}.porosity"),
                    format!("{} is outside (0, 1]", m.porosity),
                );
            }
            // a medium smaller than a quarter of its lattice cell holds no particle's worth
            // of sand: a polygon shrunk to a speck is an error, not an empty medium
            let cell = self.numerics.dx_m * self.numerics.dx_m / m.porosity;
            let area = crate::geometry::polygon_area(&m.polygon).abs();
            if area < 0.25 * cell {
                return bad(
                    &format!("{f}.polygon"),
                    format!(
                        "encloses {area:.3e} m^2, under a quarter of one lattice cell of the \
                         medium ({cell:.3e} m^2): it would hold no particle"
                    ),
                );
            }
            match (m.conductivity_m_s, m.permeability_m2) {
                (Some(_), Some(_)) => {
                    return bad(
                        &f,
                        "give conductivity_m_s or permeability_m2, not both".into(),
                    )
                }
                (None, None) => return bad(&f, "needs conductivity_m_s or permeability_m2".into()),
                (Some(k), None) => positive(&format!("{f}.conductivity_m_s"), k)?,
                (None, Some(k)) => positive(&format!("{f}.permeability_m2"), k)?,
            }
            if let Some(dd) = m.dispersivity_m {
                non_negative(&format!("{f}.dispersivity_m.longitudinal"), dd.longitudinal)?;
                non_negative(&format!("{f}.dispersivity_m.transverse"), dd.transverse)?;
            }
            non_negative(&format!("{f}.ramp_width_m"), m.ramp_width_m)?;
        }
        if self.water.is_empty() {
            return bad("water", "needs at least one region of initial water".into());
        }
        for (k, w) in self.water.iter().enumerate() {
            let f = format!("water[{k}]");
            match (&w.box_, &w.polygon) {
                (Some(b), None) => {
                    finite(&format!("{f}.box.min"), &b.min)?;
                    finite(&format!("{f}.box.max"), &b.max)?;
                    if b.max[0] <= b.min[0] || b.max[1] <= b.min[1] {
                        return bad(&format!("{f}.box"), "max must exceed min in x and y".into());
                    }
                    if !d.contains(b.min, tol) || !d.contains(b.max, tol) {
                        return bad(&format!("{f}.box"), "lies outside the domain".into());
                    }
                }
                (None, Some(p)) => check_polygon(&format!("{f}.polygon"), p, d, tol)?,
                _ => return bad(&f, "give exactly one of box or polygon".into()),
            }
            unit_interval(&format!("{f}.salinity"), w.salinity)?;
            if let Some(l) = w.fill_level_m {
                finite(&format!("{f}.fill_level_m"), &[l])?;
            }
        }
        let n = &self.numerics;
        positive("numerics.dx_m", n.dx_m)?;
        // the seeding's per-column arrays and the grid are sized by the domain in spacings:
        // a domain corner at 1e30 m overflowed an allocation (a panic), at 1e9-1e15 m it
        // aborted the process
        for (axis, k) in [("x", 0), ("y", 1)] {
            let spans = (d.max[k] - d.min[k]) / n.dx_m;
            if spans > MAX_SPANS {
                return bad(
                    "numerics.dx_m",
                    format!(
                        "the domain spans {spans:.3e} spacings of {} m in {axis}; at most \
                         {MAX_SPANS:.0e}: give a larger dx or a smaller domain",
                        n.dx_m
                    ),
                );
            }
        }
        if !(1.0..=2.0).contains(&n.h_factor) {
            return bad(
                "numerics.h_factor",
                format!("{} is outside [1, 2]", n.h_factor),
            );
        }
        match n.dt {
            TimeStep::FixedS(dt) => positive("numerics.dt.fixed_s", dt)?,
            TimeStep::Adaptive(a) => {
                for (name, v) in [
                    ("cfl", a.cfl),
                    ("viscous", a.viscous),
                    ("dispersion", a.dispersion),
                    ("open_water", a.open_water),
                    ("drag", a.drag),
                    ("porous", a.porous),
                    ("max_s", a.max_s),
                ] {
                    positive(&format!("numerics.dt.adaptive.{name}"), v)?;
                }
            }
        }
        if n.pressure_sweeps == 0 || n.pressure_sweeps > 1000 {
            return bad(
                "numerics.pressure_sweeps",
                format!("{} is outside 1..=1000", n.pressure_sweeps),
            );
        }
        if !(0.0..=1.0).contains(&n.density_relaxation) {
            return bad(
                "numerics.density_relaxation",
                format!(
                    "{} is outside 0..=1 (a fraction per step)",
                    n.density_relaxation
                ),
            );
        }
        if !(0.0..=10.0).contains(&n.shifting) {
            return bad(
                "numerics.shifting",
                format!("{} is outside 0..=10 (Lind et al. use 2)", n.shifting),
            );
        }
        if n.dispersion_every_steps == 0 || n.dispersion_every_steps > 10000 {
            return bad(
                "numerics.dispersion_every_steps",
                format!("{} is outside 1..=10000", n.dispersion_every_steps),
            );
        }
        if let PressureGradient::CappedRepulsion(k) = n.pressure_gradient {
            non_negative("numerics.pressure_gradient.capped_repulsion", k)?;
        }
        if let Some(a) = n.repulsion_gain_max {
            if !(a > 0.0 && a <= 4.0) {
                return bad(
                    "numerics.repulsion_gain_max",
                    format!("{a} is outside (0, 4] (the overshoot begins near 2; null turns the cap off)"),
                );
            }
        }
        if let FreeSurface::Threshold(t) = n.free_surface {
            if !(t > 0.0 && t < 1.0) {
                return bad(
                    "numerics.free_surface.threshold",
                    format!("{t} is outside (0, 1)"),
                );
            }
        }
        non_negative("numerics.wall_force_floor_gh", n.wall_force_floor_gh)?;
        let r = &self.run;
        finite("run.start_time_s", &[r.start_time_s])?;
        finite("run.end_time_s", &[r.end_time_s])?;
        if r.end_time_s <= r.start_time_s {
            return bad(
                "run.end_time_s",
                format!(
                    "{} s is not after the start time {} s",
                    r.end_time_s, r.start_time_s
                ),
            );
        }
        positive("run.output_every_s", r.output_every_s)?;
        let outputs = (r.end_time_s - r.start_time_s) / r.output_every_s;
        if outputs > MAX_OUTPUTS {
            return bad(
                "run.output_every_s",
                format!(
                    "{} s gives {outputs:.3e} outputs over {} s; at most {MAX_OUTPUTS:.0e} \
                     (each writes a row and, by default, a VTK file and two pictures): give a \
                     longer interval",
                    r.output_every_s,
                    r.end_time_s - r.start_time_s
                ),
            );
        }
        if let TimeStep::FixedS(dt) = n.dt {
            let steps = (r.end_time_s - r.start_time_s) / dt;
            if steps > MAX_STEPS {
                return bad(
                    "numerics.dt.fixed_s",
                    format!(
                        "{dt} s takes {steps:.3e} steps to {} s; at most {MAX_STEPS:.0e}: give \
                         a longer step or the adaptive one",
                        r.end_time_s
                    ),
                );
            }
        }
        if self.outputs.png_width_px < 16 || self.outputs.png_width_px > 8192 {
            return bad(
                "outputs.png_width_px",
                format!("{} is outside 16..=8192", self.outputs.png_width_px),
            );
        }
        for (k, inf) in self.inflows.iter().enumerate() {
            let f = format!("inflows[{k}]");
            finite(
                &format!("{f}.segment"),
                &[
                    inf.segment[0][0],
                    inf.segment[0][1],
                    inf.segment[1][0],
                    inf.segment[1][1],
                ],
            )?;
            finite(&format!("{f}.velocity_m_s"), &inf.velocity_m_s)?;
            unit_interval(&format!("{f}.salinity"), inf.salinity)?;
            let [a, b] = inf.segment;
            let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
            if len <= 0.0 {
                return bad(&format!("{f}.segment"), "has zero length".into());
            }
            let nrm = [-(b[1] - a[1]) / len, (b[0] - a[0]) / len];
            let vn = inf.velocity_m_s[0] * nrm[0] + inf.velocity_m_s[1] * nrm[1];
            if vn.abs() < 1e-12 {
                return bad(
                    &format!("{f}.velocity_m_s"),
                    "does not cross the segment (it is parallel to it or zero)".into(),
                );
            }
            positive(&format!("{f}.thickness_m"), inf.thickness_m)?;
            let nrm = if vn > 0.0 { nrm } else { [-nrm[0], -nrm[1]] };
            for p in [a, b] {
                let back = [
                    p[0] - nrm[0] * inf.thickness_m,
                    p[1] - nrm[1] * inf.thickness_m,
                ];
                if !d.contains(p, tol) || !d.contains(back, tol) {
                    return bad(&f, "its zone lies outside the domain".into());
                }
            }
            let mid = [
                (a[0] + b[0]) / 2.0 - nrm[0] * inf.thickness_m / 2.0,
                (a[1] + b[1]) / 2.0 - nrm[1] * inf.thickness_m / 2.0,
            ];
            let eps = self.porosity_at(mid);
            let h = n.h_factor * n.dx_m / eps.sqrt();
            if inf.thickness_m < 2.0 * h * (1.0 - 1e-9) {
                return bad(
                    &format!("{f}.thickness_m"),
                    format!(
                        "{} m is thinner than the kernel support 2h = {:.4} m there",
                        inf.thickness_m,
                        2.0 * h
                    ),
                );
            }
            if let Some(hd) = &inf.head_dependent {
                let g = format!("{f}.head_dependent");
                positive(&format!("{g}.conductance_m2_s"), hd.conductance_m2_s)?;
                positive(&format!("{g}.length_m"), hd.length_m)?;
                positive(&format!("{g}.thickness_m"), hd.thickness_m)?;
                finite(&format!("{g}.boundary_head_m"), &[hd.boundary_head_m])?;
                if hd.probes.is_empty() {
                    return bad(&format!("{g}.probes"), "needs at least one point".into());
                }
                for (j, p) in hd.probes.iter().enumerate() {
                    finite(&format!("{g}.probes[{j}]"), p)?;
                    if !d.contains(*p, tol) {
                        return bad(
                            &format!("{g}.probes[{j}]"),
                            "lies outside the domain".into(),
                        );
                    }
                }
            }
            match inf.pressure {
                InflowPressure::Fixed { pa } => finite(&format!("{f}.pressure.fixed.pa"), &[pa])?,
                InflowPressure::Hydrostatic { level_m } => {
                    // a level that makes rho g (level - y) overflow gave the zone p = inf,
                    // and nothing said so; a head of more than 10 km of water is no aquifer's
                    let g = format!("{f}.pressure.hydrostatic.level_m");
                    finite(&g, &[level_m])?;
                    if (level_m - d.min[1]).abs() > MAX_HEAD_M {
                        return bad(
                            &g,
                            format!(
                                "{level_m} m stands more than {MAX_HEAD_M} m from the domain's floor"
                            ),
                        );
                    }
                }
            }
        }
        for (k, del) in self.deletions.iter().enumerate() {
            let f = format!("deletions[{k}]");
            finite(&format!("{f}.x_range_m"), &del.x_range_m)?;
            if del.x_range_m[1] <= del.x_range_m[0] {
                return bad(
                    &format!("{f}.x_range_m"),
                    "must be [low, high] with low < high".into(),
                );
            }
            finite(&format!("{f}.above_y_m"), &[del.above_y_m])?;
            if del.hold_volume && k >= MAX_HELD_DELETIONS {
                return bad(
                    &format!("{f}.hold_volume"),
                    format!(
                        "at most the first {} deletion zones can hold their volume (the GPU path keeps two state words for each)",
                        MAX_HELD_DELETIONS
                    ),
                );
            }
        }
        if let Some(sea) = &self.sea {
            let wall = match sea.side {
                Side::Left => self.walls.left,
                Side::Right => self.walls.right,
            };
            if wall == WallKind::Open {
                return bad(
                    "sea.side",
                    "the sea lies behind a wall: that side must be no_slip or free_slip".into(),
                );
            }
            // under a closed top (a confined aquifer) the sea may stand at or above the top,
            // up to the domain's own height above it; under an open top it must lie inside
            let height = d.max[1] - d.min[1];
            let closed_top = self.walls.top != WallKind::Open;
            if closed_top && sea.level_m >= d.max[1] {
                if sea.level_m > d.max[1] + height {
                    return bad(
                        "sea.level_m",
                        format!(
                            "{} m stands more than the domain's height ({height} m) above \
                             the closed top at {} m",
                            sea.level_m, d.max[1]
                        ),
                    );
                }
            } else if !(sea.level_m > d.min[1] && sea.level_m < d.max[1]) {
                return bad(
                    "sea.level_m",
                    format!(
                        "{} m lies outside the domain (at or above the top only under a \
                         closed top wall)",
                        sea.level_m
                    ),
                );
            }
            unit_interval("sea.salinity", sea.salinity)?;
            if let Some(c) = sea.lattice_factor {
                positive("sea.lattice_factor", c)?;
            } else if self.numerics.kernel != crate::kernel::Kernel::CubicSpline {
                return bad(
                    "sea.lattice_factor",
                    "must be given with numerics.kernel = wendland_c2: the default factors \
                     (1.002 and 1.008) were measured at rest with the cubic spline, and the \
                     Wendland kernel reads the rest pressure differently"
                        .into(),
                );
            }
            positive("sea.exchange_length_spacings", sea.exchange_length_spacings)?;
            positive("sea.band_width_h", sea.band_width_h)?;
        }
        for (k, sk) in self.sinks.iter().enumerate() {
            let f = format!("sinks[{k}]");
            // the name goes into diagnostics.csv's header (sink_<name>_...)
            if !plain_name(&sk.name) {
                return bad(
                    &format!("{f}.name"),
                    format!(
                        "{:?} may hold only letters, digits, '_', '-' and '.' (it names \
                         columns of diagnostics.csv)",
                        cut(&sk.name)
                    ),
                );
            }
            if !sk.name.is_empty() && self.sinks[..k].iter().any(|o| o.name == sk.name) {
                return bad(
                    &format!("{f}.name"),
                    format!("{:?} names an earlier sink too", sk.name),
                );
            }
            finite(&format!("{f}.point"), &sk.point)?;
            if !d.contains(sk.point, tol) {
                return bad(&format!("{f}.point"), "lies outside the domain".into());
            }
            match (sk.rate_m2_s, sk.rate_m3_s, sk.thickness_m) {
                (Some(q), None, None) => non_negative(&format!("{f}.rate_m2_s"), q)?,
                (None, Some(q), Some(w)) => {
                    non_negative(&format!("{f}.rate_m3_s"), q)?;
                    positive(&format!("{f}.thickness_m"), w)?;
                }
                (None, Some(_), None) => {
                    return bad(
                        &format!("{f}.thickness_m"),
                        "is needed with rate_m3_s (the 2D rate is rate_m3_s / thickness_m)".into(),
                    )
                }
                (Some(_), None, Some(_)) => {
                    return bad(
                        &format!("{f}.thickness_m"),
                        "goes with rate_m3_s, not with rate_m2_s".into(),
                    )
                }
                (Some(_), Some(_), _) => {
                    return bad(&f, "give rate_m2_s or rate_m3_s, not both".into())
                }
                (None, None, _) => {
                    return bad(
                        &f,
                        "needs a rate: rate_m2_s, or rate_m3_s with thickness_m".into(),
                    )
                }
            }
            let mut last = f64::NEG_INFINITY;
            for (j, e) in sk.schedule.iter().enumerate() {
                let g = format!("{f}.schedule[{j}]");
                finite(&g, e)?;
                if e[0] <= last {
                    return bad(&g, format!("time {} s does not increase", e[0]));
                }
                non_negative(&format!("{g}[1]"), e[1])?;
                last = e[0];
            }
            if let Some(sc) = &sk.screen {
                let g = format!("{f}.screen");
                positive(&format!("{g}.length_m"), sc.length_m)?;
                let df = sc.drag_factor;
                if !(df > 0.0 && df <= 1.0) {
                    return bad(
                        &format!("{g}.drag_factor"),
                        format!(
                            "{df} is not in (0, 1]: the screen keeps that fraction of the \
                             medium's drag (none at all is not stable at a porous step)"
                        ),
                    );
                }
                let Some(medium) = self
                    .media
                    .iter()
                    .find(|m| point_in_polygon(sk.point, &m.polygon))
                else {
                    return bad(&g, "the sink point is not in a porous medium".into());
                };
                let (lo, hi) = (
                    sk.point[1] - 0.5 * sc.length_m,
                    sk.point[1] + 0.5 * sc.length_m,
                );
                if lo <= d.min[1] || hi >= d.max[1] {
                    return bad(
                        &format!("{g}.length_m"),
                        "reaches outside the domain".into(),
                    );
                }
                // the screen takes the medium's lattice and porosity: it must lie in it
                let first_at = |y: f64| {
                    self.media
                        .iter()
                        .find(|m| point_in_polygon([sk.point[0], y], &m.polygon))
                        .is_some_and(|m| std::ptr::eq(m, medium))
                };
                if !first_at(lo) || !first_at(hi) {
                    return bad(
                        &format!("{g}.length_m"),
                        format!(
                            "reaches outside the medium '{}' the sink lies in",
                            medium.name
                        ),
                    );
                }
                // the porous step's water-table limit leaves the screen out: it must be
                // under water
                let x = sk.point[0];
                let surface = self
                    .water
                    .iter()
                    .filter_map(|w| {
                        let (lo, hi) = w.bounds()?;
                        (x >= lo[0] && x <= hi[0]).then(|| w.surface()).flatten()
                    })
                    .fold(f64::NEG_INFINITY, f64::max);
                if hi >= surface {
                    return bad(
                        &g,
                        format!(
                            "reaches {hi} m, not under the water's initial surface at x = {x} m \
                             ({surface} m; a screen must be submerged)"
                        ),
                    );
                }
            }
        }
        for (k, dg) in self.diagnostics.iter().enumerate() {
            let f = format!("diagnostics[{k}]");
            if let Diagnostic::Isochlor { level, .. } = *dg {
                if !(level > 0.0 && level < 1.0) {
                    return bad(
                        &format!("{f}.level"),
                        format!("{level} is not a salinity strictly between 0 and 1"),
                    );
                }
            }
            match *dg {
                Diagnostic::SaltMaxX { y_m }
                | Diagnostic::SaltMinX { y_m }
                | Diagnostic::FreshMinX { y_m }
                | Diagnostic::Isochlor { y_m, .. } => {
                    if !(y_m >= d.min[1] && y_m <= d.max[1]) {
                        return bad(&format!("{f}.y_m"), "lies outside the domain".into());
                    }
                }
                Diagnostic::InterfaceDepth { x_m, .. }
                | Diagnostic::WaterTable { x_m }
                | Diagnostic::ApexHeight { x_m, .. } => {
                    if !(x_m >= d.min[0] && x_m <= d.max[0]) {
                        return bad(&format!("{f}.x_m"), "lies outside the domain".into());
                    }
                }
                Diagnostic::PressureAt { point } | Diagnostic::Head { point } => {
                    if !d.contains(point, tol) {
                        return bad(&format!("{f}.point"), "lies outside the domain".into());
                    }
                }
                Diagnostic::LensDepth { x_range_m, .. } => {
                    if x_range_m[1] <= x_range_m[0] {
                        return bad(
                            &format!("{f}.x_range_m"),
                            "must be [low, high] with low < high".into(),
                        );
                    }
                }
                Diagnostic::MeanVelocity { min, max } => {
                    if max[0] <= min[0] || max[1] <= min[1] {
                        return bad(&f, "max must exceed min in x and y".into());
                    }
                }
            }
        }
        Ok(())
    }

    /// Porosity of the first medium containing p (1 in open water), ignoring ramps.
    pub fn porosity_at(&self, p: [f64; 2]) -> f64 {
        self.media
            .iter()
            .find(|m| point_in_polygon(p, &m.polygon))
            .map(|m| m.porosity)
            .unwrap_or(1.0)
    }
}

/// At most this many characters of a message that echoes the input: a 200 000-character
/// string was printed whole.
const MESSAGE_MAX: usize = 240;

/// `msg` cut to MESSAGE_MAX characters, saying how much was left out.
fn cut(msg: &str) -> String {
    let n = msg.chars().count();
    if n <= MESSAGE_MAX {
        return msg.to_string();
    }
    let head: String = msg.chars().take(MESSAGE_MAX).collect();
    format!("{head}... ({} more characters)", n - MESSAGE_MAX)
}

fn strip_position(msg: &str) -> String {
    match msg.rfind(" at line ") {
        Some(i) => msg[..i].to_string(),
        None => msg.to_string(),
    }
}

/// Densities (kg/m^3) a scene's fluids may have: from light oils to dense brines; a salt
/// density of 1e30 was accepted and hung its run.
const LIQUID_DENSITY: (f64, f64) = (500.0, 3000.0);
/// Deletion zones that hold their volume a scene may have: the GPU keeps each one's volume
/// in two state words (params::state::DEL_VOLUME).
pub const MAX_HELD_DELETIONS: usize = 8;
/// The largest distance (m) of an inflow's hydrostatic level from the domain's floor.
const MAX_HEAD_M: f64 = 1e4;
/// Spacings a domain may span along either axis.
const MAX_SPANS: f64 = 1e6;
/// Outputs a run may write: 1e-12 s between outputs wrote 7 105 files (1.2 GB) in 60 s.
const MAX_OUTPUTS: f64 = 1e5;
/// Fixed steps a run may take (about a day at 1e5 steps per second).
const MAX_STEPS: f64 = 1e10;

/// Whether a name may go into a file's column or name: letters, digits, `_`, `-`, `.`.
fn plain_name(name: &str) -> bool {
    name.chars()
        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.')
}

fn bad(field: &str, reason: String) -> Result<()> {
    Err(Error::Invalid {
        field: field.to_string(),
        reason,
    })
}

fn finite(field: &str, v: &[f64]) -> Result<()> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        bad(field, format!("{v:?} is not finite"))
    }
}

fn positive(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        bad(field, format!("{v} must be positive"))
    }
}

fn non_negative(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        bad(field, format!("{v} must not be negative"))
    }
}

fn unit_interval(field: &str, v: f64) -> Result<()> {
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        bad(field, format!("{v} is outside [0, 1]"))
    }
}

fn check_polygon(field: &str, p: &[[f64; 2]], d: &Domain, tol: f64) -> Result<()> {
    if p.len() < 3 {
        return bad(
            field,
            format!("has {} vertices; a polygon needs at least 3", p.len()),
        );
    }
    for (i, v) in p.iter().enumerate() {
        finite(&format!("{field}[{i}]"), v)?;
        if !d.contains(*v, tol) {
            return bad(
                &format!("{field}[{i}]"),
                format!(
                    "vertex {v:?} lies outside the domain {:?} to {:?}",
                    d.min, d.max
                ),
            );
        }
    }
    if let Some((a, b)) = polygon_self_intersects(p) {
        return bad(
            field,
            format!("is self-intersecting (edges {a} and {b} cross)"),
        );
    }
    let area = crate::geometry::polygon_area(p).abs();
    if area <= 0.0 {
        return bad(field, "has zero area".into());
    }
    Ok(())
}
