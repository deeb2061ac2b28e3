//! Time-step limits (eq 37-39 and the limits docs/method.md adds), shared by both paths.
//!
//! Each limit is a factor times a scale: CFL cfl h/u_max and viscous visc h^2/nu (the
//! paper); open water open_water h/sqrt(g H) (the gravity-wave limit the paper's limits
//! miss: a prototype blew up above about 0.7); explicit drag drag 2/lambda; porous media
//! porous eps s^2/(K H) = porous dx^2/(K H), the explicit limit of Boussinesq water-table
//! diffusion with diffusivity K H / eps at spacing s (prototype: at 8 mm dt = 2e-2 s held,
//! at 4 mm 1e-2 s blew up and 5e-3 s held, so the hard limit lies between 0.54 and 1.08 of
//! this scale; measured here: held at 0.72, failed at 1.08). That is the limit of a free
//! water table: porous boxes at rest with a free surface (dx = 5 mm) held 0.72 and lost
//! their rest state at 0.9 (H = 0.1 m) and 1.08 (H = 0.35 m), while the sea-boundary lens,
//! whose top is the recharge zone at a set pressure and whose only free water table is a
//! 4 cm beach, ran 200 minutes at 1.8.

use crate::case::{AdaptiveDt, Drag, TimeStep};
pub use crate::probe::max_speed;
use crate::scene::{Params, Scene, FLUID};

/// The blow-up thresholds, as factors on each scale, against which a fixed dt is refused.
/// Measured here (tests/physics.rs, dx = 5 mm, H = 0.1 m): open water held at 0.6 and blew
/// up at 0.66; a porous box held at 0.72 and lost its rest state at 1.08.
pub const HARD: AdaptiveDt = AdaptiveDt {
    cfl: 0.5,
    viscous: 0.25,
    dispersion: 0.25,
    open_water: 0.6,
    drag: 1.0,
    porous: 0.9,
    max_s: f64::INFINITY,
};

/// A well screen's limit, dt <= SCREEN_DARCY s / K (s its lattice spacing, K its
/// conductivity): the Darcy speed of a unit gradient may move its water a fraction of a
/// spacing per step. Measured (`cases/sink_box.json` with a 3 cm screen, the sand's
/// spacing 8 mm, K/drag factor as the screen's K): the screen's column of particles kept
/// its axis to round-off at dt K / s = 0.013-0.075 (drag factors 0.12-0.4 at dt = 5e-3 to
/// 2e-2 s) and once at 0.11 (0.05 at 1e-2 s); at 0.11 (0.1 at 2e-2 s and 0.25 at 5e-2 s)
/// and above its sideways offset grew 1.6 times a step, from 1e-17 m to 2e-6 m and to
/// 2e-2 m. In the upconing tank a factor of 0.1 (0.027) ran as the sand does. A fixed
/// step above it is refused, as for the other limits.
pub const SCREEN_DARCY: f64 = 0.075;

/// A well screen's second limit: its semi-implicit drag factor s = 1 / (1 + dt f lambda)
/// at most SCREEN_CONTRAST times the medium's, 1 / (1 + dt lambda) (lambda the medium's
/// drag rate, f the screen's drag factor), which for f < 1 / SCREEN_CONTRAST bounds dt by
/// (SCREEN_CONTRAST - 1) / ((1 - SCREEN_CONTRAST f) lambda). The pressure equation's
/// coefficients are s eps, so this is the jump in them at the screen's edge. Measured in
/// `cases/upconing_werner2009.json` (dt 2.8e-2 s, dt lambda = 65): a factor of 0.1 (a
/// contrast of 8.8) clumped the sink's neighbours to 0.16 of a spacing and blew up at
/// 705 s; 0.25 (3.8) and 0.4 (2.4) ran 1 500 s as the sand does (nearest neighbours 0.52-
/// 0.78 of a spacing). In the sink box, contrasts up to 5.9 kept the column on its axis
/// for 4 s, 6.7 did not.
pub const SCREEN_CONTRAST: f64 = 5.0;

/// A confined aquifer's limit (`Params::confined`): dt <= porous CONFINED n dx^4 / (K H^3),
/// n the Jacobi sweeps per step, K the conductivity, H the depth of the water. A confined
/// aquifer has no water table; what limits it is the pressure's convergence over the water
/// column. Under a strong drag a pressure error e moves the water by dt K grad(e) / g, and
/// the lattice's stiffness at pressure rho g H turns that into a divergence of gain about
/// dt K H / dx^2 (the water table's scale); the step's n sweeps, started from the last
/// step's pressure, take out only a fraction n dx^2 / H^2 of the column's longest error
/// mode. The update is stable while the gain stays under what the sweeps take out. Measured
/// at rest on Henry's aquifer full of sea water (2 m long, eps 0.35), on the largest speed
/// at 1 200 s (docs/notebook/2026-12-24-confined-step-limit.md); settled means under 1e-9
/// m/s and falling, jitter means 1e-5-3e-4 m/s that does not fall:
/// - dx 2.96 cm, H 1 m, K 0.01 m/s, 5 sweeps: settled at 0.05 s (n dx^4 / (K H^3) = 3.8e-4
///   s, so at 130 times it); 7.6e-8 m/s at 0.1 s (260); jitter at 0.2 s (520);
/// - H 0.5 m: settled at 0.1 and 0.2 s (33 and 65 times); H 2 m: falling at 0.0055 and
///   0.011 s (115 and 230 times), jitter at 0.022 and 0.044 s (460 and 920), settled at
///   0.022 s with 20 sweeps (115); H 1 m with 20 sweeps: settled at 0.2 s (130);
/// - dx 2.07 cm: settled at 0.0125 s (136 times), jitter at 0.025 and 0.05 s;
/// - K 1e-3 m/s: settled at 0.5 s (130 times, 12 000 s), jitter at 2 s;
/// - the small confined box (H 0.1 m, dx 5 mm, K 4.5e-3 m/s; docs/notebook/2026-12-22-
///   confined-box.md): settled at 0.14 and 0.18 s (200 and 260 times), jitter at 0.27 s (380).
///
/// So CONFINED = 250: the default factor 0.5 gives 125 times the scale, where each of them
/// settled, and the fixed-step check (`HARD`, 0.9) refuses steps above 225 times it. The
/// limit it replaces, 0.1 s / K (s the lattice spacing), held the small box but let Henry's
/// aquifer jitter at 1-2e-4 m/s, as fast as Henry's flow, at its 0.244 s.
pub const CONFINED: f64 = 250.0;

/// Open water's pressure-lag limit: omega tau <= open_water OPEN_LAG, so 0.2 under the
/// default factor (0.3) and 0.4 under HARD's. The step's n Jacobi sweeps start from the
/// last step's pressure, so the pressure lags the flow. A pressure error of horizontal
/// wavenumber k reaches a depth of about 1/k (k_v = pi / (2 H) in shallow water, H the
/// water depth) and relaxes over about tau = dt / (n h^2 (k^2 + k_v^2)), h the smoothing
/// length. A restoring force that lags by tau feeds a surface wave of frequency
/// omega = sqrt(g k tanh(k H)), which grows once omega tau passes a threshold. In kappa =
/// k H, omega tau = dt sqrt(g) H^(3/2) F(kappa) / (n h^2), with F(kappa) = sqrt(kappa
/// tanh kappa) / (kappa^2 + (pi/2)^2). F is largest, 0.256, at kappa = 1.18; the longest
/// standing wave of water W wide has kappa = pi H / W, so a box narrower than about 2.7 H
/// holds no wave as bad as that (`lag_shape`).
///
/// Measured on the largest speed after the settling, open water 0.1 m deep
/// (docs/validation/open-water-rest.md):
/// - 0.1 m wide (kappa = pi, F = 0.143), dx 5 mm: held at omega tau = 0.14 (5 sweeps, an
///   hour), 0.12 (2 sweeps at half the step) and 0.24 (3 sweeps, 300 s); grew at 0.36 (2
///   sweeps: 1e-9 to 1e-4 m/s in 450 s) and 0.71 (2 sweeps at twice the step);
/// - the same box at dx 2.5 mm: grew at 0.28 (5 sweeps: 2e-8 to 1.6e-4 m/s in 660 s);
/// - 0.4 m wide (F = 0.256), dx 5 mm, 3 sweeps: grew at 0.42 (1e-8 to 4.7e-3 m/s in 60 s);
/// - 0.1 m wide and 0.2 m deep (kappa = 2 pi), 5 sweeps: held at 0.12 (300 s).
///
/// A sweep costs 2.5-4.3 % of a step (the profiles of Henry's problem and of the 2.5 mm
/// box), so more sweeps can cost less than the shorter step: 3 s of the 2.5 mm box took
/// 4 742 steps in 9.9 s at 5 sweeps under this limit, and 3 308 in 6.9 s at 13 sweeps,
/// where the open-water limit sets the step.
pub const OPEN_LAG: f64 = 2.0 / 3.0;

/// Where F (see OPEN_LAG) is largest.
pub const LAG_KAPPA_MAX: f64 = 1.1832;

/// The name of open water's pressure-lag limit.
pub const OPEN_LAG_LIMIT: &str =
    "open water pressure lag (omega tau of its surface waves, tau the sweeps' relaxation time)";

/// The lag limit's numerator: dt <= open_lag_coef / lag_shape(H, W).
pub fn open_lag_coef(p: &Params, f: &AdaptiveDt) -> f64 {
    let h = p.h_factor * p.dx;
    let n = f64::from(p.sweeps.max(1));
    f.open_water * OPEN_LAG * n * h * h / p.g_abs.sqrt()
}

/// Open water's pressure-lag limit on dt for water `depth` deep (see OPEN_LAG).
pub fn open_lag_dt(p: &Params, f: &AdaptiveDt, depth: f64) -> f64 {
    open_lag_coef(p, f) / lag_shape(depth, open_width(p))
}

/// H^(3/2) F(max(pi H / W, LAG_KAPPA_MAX)): the lag limit's dependence on the water's
/// depth H and width W (see OPEN_LAG; the GPU's twin is in shaders/step.wgsl).
pub fn lag_shape(depth: f64, width: f64) -> f64 {
    let k = (std::f64::consts::PI * depth / width).max(LAG_KAPPA_MAX);
    let q = std::f64::consts::FRAC_PI_2;
    depth.powf(1.5) * (k * k.tanh()).sqrt() / (k * k + q * q)
}

/// A note for the run's log where open water's pressure-lag limit sets the adaptive step
/// at the start (the smallest static limit, under the open-water limit's): its step, its
/// share of the open-water limit's, and that more sweeps lift it.
pub fn lag_note(scene: &Scene) -> Option<String> {
    let p = &scene.params;
    let TimeStep::Adaptive(f) = p.dt else {
        return None;
    };
    let limits = static_limits(p, &scene.materials, &f, water_depth(scene));
    let lag = limits.iter().find(|l| l.depth == Depth::Lag)?;
    let open = limits.iter().find(|l| l.depth == Depth::InvSqrt)?;
    let least = limits.iter().map(|l| l.dt).fold(f.max_s, f64::min);
    (lag.dt <= least && lag.dt < open.dt).then(|| {
        format!(
            "note: open water's pressure-lag limit sets the step: {:.3e} s, {:.2} of the \
             open-water limit's; it grows in proportion to the pressure sweeps \
             (numerics.pressure_sweeps, {} now), and a sweep costs a few per cent of a step \
             (docs/method.md, \"The pressure lag of open water\")",
            lag.dt,
            lag.dt / open.dt,
            p.sweeps
        )
    })
}

/// The width a surface wave can span: the domain's (m).
pub fn open_width(p: &Params) -> f64 {
    p.domain_max[0] - p.domain_min[0]
}

/// The name of the confined aquifer's limit.
pub const CONFINED_LIMIT: &str = "confined porous (n dx^4/(K H^3), n the sweeps)";

/// How a static limit scales with the water depth H (the GPU path recomputes the ones
/// that do as the depth changes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Depth {
    /// Does not depend on H.
    Free,
    /// Proportional to 1 / sqrt(H) (open water's gravity waves).
    InvSqrt,
    /// Proportional to 1 / H (a porous water table).
    Inv,
    /// Open water's pressure lag: `open_lag_coef` / `lag_shape`(H, the width).
    Lag,
}

#[derive(Debug, Clone, Copy)]
pub struct Limit {
    pub name: &'static str,
    pub dt: f64,
    pub depth: Depth,
}

/// A run stops as blown up where a particle moves faster than this many times sqrt(g H),
/// the free-fall speed scale of the whole water depth H (both paths; the GPU's through
/// `speed_limit`).
pub const BLOWUP_SPEED_FACTOR: f64 = 10.0;

/// The speed above which a run stops as blown up (m/s).
pub fn blowup_speed(p: &Params) -> f64 {
    BLOWUP_SPEED_FACTOR * (p.g_abs * p.water_depth).sqrt()
}

/// Limits that do not depend on the flow (all but CFL), with the given factors.
pub fn static_limits(
    p: &Params,
    media: &crate::material::MaterialMap,
    f: &AdaptiveDt,
    depth: f64,
) -> Vec<Limit> {
    let mut out = Vec::new();
    let h_min = p.h_factor * p.dx;
    let nu = (p.mu_fresh / p.rho_fresh).max(p.mu_salt / p.rho_salt);
    out.push(Limit {
        name: "viscous (h^2/nu, eq 39)",
        dt: f.viscous * h_min * h_min / nu,
        depth: Depth::Free,
    });
    if p.has_open_water {
        out.push(Limit {
            name: "open water (h/sqrt(g H))",
            dt: f.open_water * h_min / (p.g_abs * depth).sqrt(),
            depth: Depth::InvSqrt,
        });
        out.push(Limit {
            name: OPEN_LAG_LIMIT,
            dt: open_lag_dt(p, f, depth),
            depth: Depth::Lag,
        });
    }
    if p.has_porous {
        let mu_max = p.mu_fresh.max(p.mu_salt);
        let mu_min = p.mu_fresh.min(p.mu_salt);
        let rho_min = p.rho_fresh.min(p.rho_salt);
        let rho_max = p.rho_fresh.max(p.rho_salt);
        for m in &media.media {
            if p.drag == Drag::Explicit {
                let lambda = m.eps * mu_max * m.inv_kappa / rho_min;
                out.push(Limit {
                    name: "explicit drag (2/lambda)",
                    dt: f.drag * 2.0 / lambda,
                    depth: Depth::Free,
                });
            }
            let k = rho_max * p.g_abs / (mu_min * m.inv_kappa);
            // a well screen is submerged: it has no water table, but its lesser drag
            // has a limit of its own
            if m.screen.is_some() {
                out.push(Limit {
                    name: "well screen (0.075 s/K, K and s the screen's)",
                    dt: SCREEN_DARCY * m.lattice[0].min(m.lattice[1]) / k,
                    depth: Depth::Free,
                });
                // s_screen / s_medium = (1 + dt lambda) / (1 + dt f lambda) <= CONTRAST,
                // lambda the medium's drag rate (at its largest), f the screen's factor
                let lambda = m.eps * mu_max * m.inv_kappa / (rho_min * m.drag_factor);
                let excess = lambda * (1.0 - SCREEN_CONTRAST * m.drag_factor);
                if p.drag == Drag::SemiImplicit && excess > 1e-9 * lambda {
                    out.push(Limit {
                        name: "well screen (drag factor contrast s_screen / s_medium <= 5)",
                        dt: (SCREEN_CONTRAST - 1.0) / excess,
                        depth: Depth::Free,
                    });
                }
                continue;
            }
            // a confined aquifer has no water table; the pressure's convergence over its
            // column limits it (`CONFINED`), and its depth does not change
            if p.confined {
                let n = f64::from(p.sweeps.max(1));
                out.push(Limit {
                    name: CONFINED_LIMIT,
                    dt: f.porous * CONFINED * n * p.dx.powi(4) / (k * depth.powi(3)),
                    depth: Depth::Free,
                });
                continue;
            }
            out.push(Limit {
                name: "porous water table (dx^2/(K H))",
                dt: f.porous * p.dx * p.dx / (k * depth),
                depth: Depth::Inv,
            });
        }
    }
    out
}

/// Water depth H for the open-water and porous limits: the vertical extent of the fluid
/// now, never less than at the start (a filling scene tightens its step as it deepens).
pub fn water_depth(scene: &Scene) -> f64 {
    let pt = &scene.particles;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..pt.len() {
        if pt.kind[i] == FLUID {
            lo = lo.min(pt.y[i]);
            hi = hi.max(pt.y[i]);
        }
    }
    (hi - lo + scene.params.dx).max(scene.params.water_depth)
}

/// Largest dispersivity of any medium (m).
pub fn max_dispersivity(media: &crate::material::MaterialMap) -> f64 {
    media
        .media
        .iter()
        .map(|m| m.dispersivity[0].max(m.dispersivity[1]))
        .fold(0.0, f64::max)
}

/// The explicit limit of salinity transport, dispersion h^2 / (D_m + d_max u), u the
/// largest intrinsic speed (at least the Darcy speed), divided by the steps the transport
/// spans (numerics.dispersion_every_steps); None without salt or dispersion.
pub fn dispersion_limit(
    p: &Params,
    media: &crate::material::MaterialMap,
    f: &AdaptiveDt,
    u: f64,
) -> Option<f64> {
    if !p.has_salt {
        return None;
    }
    let d = p.molecular_diffusion + max_dispersivity(media) * u;
    let h = p.h_factor * p.dx;
    (d > 0.0).then(|| f.dispersion * h * h / d / p.disp_every as f64)
}

/// The time step for the next step.
pub fn dt(scene: &Scene) -> f64 {
    let p = &scene.params;
    match p.dt {
        TimeStep::FixedS(dt) => dt,
        TimeStep::Adaptive(f) => {
            let mut dt = f.max_s;
            for l in static_limits(p, &scene.materials, &f, water_depth(scene)) {
                dt = dt.min(l.dt);
            }
            let u = max_speed(scene);
            if u > 0.0 {
                dt = dt.min(f.cfl * p.h_factor * p.dx / u);
            }
            if let Some(l) = dispersion_limit(p, &scene.materials, &f, u) {
                dt = dt.min(l);
            }
            dt
        }
    }
}

/// A fixed dt above a blow-up threshold is refused, naming the limit.
pub fn check_fixed(scene: &Scene) -> crate::error::Result<()> {
    if let TimeStep::FixedS(dt) = scene.params.dt {
        for l in static_limits(
            &scene.params,
            &scene.materials,
            &HARD,
            scene.params.water_depth,
        ) {
            if dt > l.dt {
                return Err(crate::error::Error::Invalid {
                    field: "numerics.dt.fixed_s".into(),
                    reason: format!(
                        "{dt} s is above the {} stability limit of this scene, {:.3e} s; use a smaller step or the adaptive step",
                        l.name, l.dt
                    ),
                });
            }
        }
    }
    Ok(())
}

/// Beyond this many natural steps ahead a target does not shorten the step (landing).
pub const LANDING_SPLIT_MAX: f64 = 1e6;

/// The step that lands on a target `remaining` ahead: the remainder split into as few
/// equal steps as the natural step allows, so that every step of an output interval (of a
/// steady natural step) is the same, and none shorter than half the natural one. Before,
/// the natural step ran until under two were left and those two were split: the two short
/// steps at every output time perturbed the flow beside an inflow zone, whose residual
/// divergence enters the pressure as 1 / dt (the upconing tank's face read 1 cm of head
/// low, and its particles swung at 1e-4 m/s, at the outputs of a run with outputs every
/// minute; with a fixed step the same face was smooth). A short step is not harmless
/// either: the pressure that cancels a sink's Gamma within one step grows like 1 / dt
/// where dt lambda < 1, and the next step's Jacobi sweeps start from it.
pub fn landing(natural: f64, remaining: f64) -> f64 {
    if remaining <= natural {
        return remaining;
    }
    // no target (infinite), or one so far that the split would not change the step (and,
    // on the GPU, whose f32 ratio would lose its integers)
    if remaining.is_nan() || remaining >= LANDING_SPLIT_MAX * natural {
        return natural;
    }
    // a ratio that rounding put just over a whole number is that number of steps
    let n = (remaining / natural * (1.0 - 1e-12)).ceil();
    remaining / n
}

#[cfg(test)]
mod tests {
    use super::{lag_shape, landing};

    /// lag_shape is H^(3/2) times the largest F over the waves the width holds (kappa at
    /// least pi H / W), found here by a scan of kappa.
    #[test]
    fn lag_shape_takes_the_worst_wave_the_width_holds() {
        let f = |k: f64| {
            let q = std::f64::consts::FRAC_PI_2;
            (k * k.tanh()).sqrt() / (k * k + q * q)
        };
        for (depth, width) in [(0.1, 0.1), (0.1, 0.4), (0.3, 1.0), (0.3, 0.08), (1.0, 50.0)] {
            let k0 = std::f64::consts::PI * depth / width;
            let worst = (0..200_000)
                .map(|i| f(k0 + i as f64 * 1e-4))
                .fold(0.0, f64::max);
            let want = depth * f64::sqrt(depth) * worst;
            let got = lag_shape(depth, width);
            assert!(
                (got / want - 1.0).abs() < 1e-6,
                "{depth} {width}: {got} {want}"
            );
        }
    }

    /// The landing steps are equal, sum to the remainder, and are no longer than the natural
    /// step nor shorter than half of it.
    #[test]
    fn landing_splits_the_remainder_evenly() {
        for (natural, remaining) in [(0.028, 60.0), (0.03, 0.031), (0.02, 0.02 * 7.0), (1.0, 2.5)] {
            let (mut left, mut steps) = (remaining, Vec::new());
            while left > 1e-12 * remaining {
                let dt = landing(natural, left);
                steps.push(dt);
                left -= dt;
            }
            let first = steps[0];
            assert!(
                first <= natural * (1.0 + 1e-9) && first >= 0.5 * natural,
                "{natural} {remaining}: {first}"
            );
            assert!(
                steps.iter().all(|&d| (d - first).abs() < 1e-9 * first),
                "{natural} {remaining}: {steps:?}"
            );
            assert!((steps.iter().sum::<f64>() - remaining).abs() < 1e-12 * remaining);
            assert_eq!(
                steps.len() as f64,
                (remaining / natural * (1.0 - 1e-12)).ceil()
            );
        }
        // a remainder within one natural step is one step, and no target or a far one
        // leaves the natural step
        assert_eq!(landing(0.03, 0.01), 0.01);
        assert_eq!(landing(0.03, f64::INFINITY), 0.03);
        assert_eq!(landing(0.03, 1e9), 0.03);
    }
}
