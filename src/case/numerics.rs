//! The numerical method's settings.

use super::checks::{bad, non_negative, positive, MAX_SPANS};
use super::Case;
use crate::error::Result;
use serde::{Deserialize, Serialize};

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
    /// A settling pre-step before t = 0 (a departure from the paper): the scene's water
    /// steps under its own forces with its velocity damped, so that it leaves the seeding
    /// lattice for a packing it keeps before the run starts (docs/method.md, "Settling
    /// before the run"). Absent: the run starts on the seeding lattice.
    #[serde(default)]
    pub settle: Option<Settle>,
}

/// The settling pre-step: the water steps until its largest speed falls under `speed_m_s`
/// (at most `time_s` of scene time), its velocity damped by exp(-dt / damping_s) each step;
/// salt does not move, inflow zones hold still, and no particle enters or leaves. Then the
/// clock is set back to 0 and the water to rest.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Settle {
    /// The longest the water settles (s of scene time). Default 60.
    #[serde(default = "d_settle_time")]
    pub time_s: f64,
    /// The damping's time constant (s). Default 0.2: open water 0.1 m deep settled to
    /// round-off within 10-20 s at 5 mm spacing (docs/method.md).
    #[serde(default = "d_settle_damping")]
    pub damping_s: f64,
    /// The settling ends once the largest intrinsic speed is under this (m/s), after at
    /// least ten damping times. Default 1e-8.
    #[serde(default = "d_settle_speed")]
    pub speed_m_s: f64,
}

fn d_settle_time() -> f64 {
    60.0
}
fn d_settle_damping() -> f64 {
    0.2
}
fn d_settle_speed() -> f64 {
    1e-8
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

impl Case {
    /// The spacing, the smoothing length and the time step.
    pub(super) fn validate_numerics(&self) -> Result<()> {
        let d = &self.domain;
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
        Ok(())
    }

    /// The pressure solver, the transport and the corrections.
    pub(super) fn validate_solver(&self) -> Result<()> {
        let n = &self.numerics;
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
        if let Some(st) = n.settle {
            positive("numerics.settle.time_s", st.time_s)?;
            positive("numerics.settle.damping_s", st.damping_s)?;
            positive("numerics.settle.speed_m_s", st.speed_m_s)?;
            // the damping takes e-folds of its time constant; a settling shorter than ten
            // of them leaves the water moving and only looks settled
            if st.time_s < 10.0 * st.damping_s {
                return bad(
                    "numerics.settle.time_s",
                    format!(
                        "{} s is under ten damping times ({} s): the water would still be \
                         moving when the run starts",
                        st.time_s,
                        10.0 * st.damping_s
                    ),
                );
            }
        }
        Ok(())
    }
}
