//! `eisph sweep`: the lens at several recharge rates, its maximum depth against recharge,
//! beside the Dupuit-Ghyben-Herzberg strip-island curve z0 = alpha L sqrt(W / (K (1 + alpha)))
//! (docs/method.md), alpha = rho_f / (rho_s - rho_f), L the recharged half-width (the inflow
//! zone's length, the island centre being a symmetry wall), the same island with the
//! recharge crossing the unrecharged beach between the zone and the shoreline, and that
//! island with Glover's outflow gap at the shoreline.

use crate::case::{Case, Diagnostic, Inflow, Medium, Side};
use crate::error::{Error, Result};
use crate::output::{png, write_atomic};
use crate::run::{Backend, Overrides};
use crate::scene::Scene;
use std::path::Path;

/// The paper's recharge (m/s) and the factors of the sweep (0.25x to 2x).
pub const PAPER_RECHARGE: f64 = 1.33e-5;
pub const FACTORS: [f64; 5] = [0.25, 0.5, 1.0, 1.5, 2.0];

/// What the strip-island curves need from the case: alpha = rho_f / (rho_s - rho_f), K of
/// the island (its first medium) and L the recharged half-width (the first inflow zone's
/// length).
struct Strip {
    alpha: f64,
    k: f64,
    l: f64,
}

/// The island (the case's first medium) and its recharge (the first inflow zone).
fn island(case: &Case) -> Result<(&Medium, &Inflow)> {
    let m = case.media.first().ok_or_else(|| Error::Invalid {
        field: "media".into(),
        reason: "the sweep needs the island as the first medium".into(),
    })?;
    let z = case.inflows.first().ok_or_else(|| Error::Invalid {
        field: "inflows".into(),
        reason: "the sweep needs the recharge as the first inflow zone".into(),
    })?;
    Ok((m, z))
}

fn strip(case: &Case) -> Result<Strip> {
    let (m, z) = island(case)?;
    let g = case.gravity[0].hypot(case.gravity[1]);
    let k = match (m.conductivity_m_s, m.permeability_m2) {
        (Some(k), _) => k,
        (None, Some(kappa)) => kappa * case.fluids.fresh.density * g / case.fluids.fresh.viscosity,
        _ => unreachable!("validated"),
    };
    let (rf, rs) = (case.fluids.fresh.density, case.fluids.salt.density);
    if rs <= rf {
        return Err(Error::Invalid {
            field: "fluids.salt.density".into(),
            reason: "a lens needs salt water denser than fresh".into(),
        });
    }
    let [a, b] = z.segment;
    Ok(Strip {
        alpha: rf / (rs - rf),
        k,
        l: (b[0] - a[0]).hypot(b[1] - a[1]),
    })
}

/// The unrecharged beach b between the recharge zone's seaward end and the shoreline, where
/// the island's outline crosses sea level seaward of the zone (the lens diagnostic has the
/// island centre at the right end of its range, so the sea is on the left). A crossing on a
/// side wall of the domain is a shoreline only where the case's sea lies behind that wall:
/// elsewhere the outline only follows a wall (a mirrored island's symmetry wall meets sea
/// level at the zone's end, and would give a beach of 0). A case without a shoreline, or
/// with its sea on the right, is an error: a beach of 0 would draw the plain curve under the
/// beach curve's name.
fn beach(case: &Case) -> Result<f64> {
    let (m, z) = island(case)?;
    if let Some(s) = case.sea.filter(|s| s.side == Side::Right) {
        return Err(Error::Invalid {
            field: "sea.side".into(),
            reason: format!(
                "is right (sea level {} m): the strip-island curve with the beach takes the sea on the left and the island centre on the right, as the lens diagnostic does",
                s.level_m
            ),
        });
    }
    let sl = case
        .sea
        .map(|s| s.level_m)
        .or_else(|| {
            case.diagnostics.iter().find_map(|d| match d {
                Diagnostic::LensDepth { sea_level_m, .. } => Some(*sea_level_m),
                _ => None,
            })
        })
        .ok_or_else(|| Error::Invalid {
            field: "diagnostics".into(),
            reason: "the strip-island curve with the beach needs a sea level: give the case a sea or a lens_depth diagnostic".into(),
        })?;
    let seaward = z.segment[0][0].min(z.segment[1][0]);
    // the side walls, and whether the sea lies behind each
    let walls = [
        (
            case.domain.min[0],
            case.sea.is_some_and(|s| s.side == Side::Left),
        ),
        (case.domain.max[0], false),
    ];
    // within a millionth of the domain's width of a wall counts as on it
    let tol = 1e-6 * (case.domain.max[0] - case.domain.min[0]);
    let shore = |x: f64| {
        walls
            .iter()
            .all(|&(xw, sea_behind)| sea_behind || (x - xw).abs() > tol)
    };
    crate::geometry::crossings_at_level(&m.polygon, sl)
        .filter(|&x| x <= seaward && shore(x))
        .max_by(f64::total_cmp)
        .map(|x| seaward - x)
        .ok_or_else(|| Error::Invalid {
            field: "media[0].polygon".into(),
            reason: format!(
                "does not cross sea level (y = {sl} m) at or seaward of the recharge zone's end (x <= {seaward} m) other than on a side wall without the sea behind it, so the strip-island curve with the beach has no shoreline (the sweep takes the sea on the left and the island centre on the right, as the lens diagnostic does)"
            ),
        })
}

impl Strip {
    /// The depth z0 = alpha h(0) for recharge w on the half-width L, its water crossing an
    /// unrecharged beach b to the shoreline: the discharge W L is constant over the beach, so
    /// h(0)^2 = W (L^2 + 2 L b) / (K (1 + alpha)); b = 0 is Fetter's strip island.
    fn depth(&self, w: f64, beach: f64) -> f64 {
        let l = self.l;
        self.alpha * (w * (l * l + 2.0 * l * beach) / (self.k * (1.0 + self.alpha))).sqrt()
    }

    /// The beach curve with Glover's (1959) outflow gap: Dupuit flow inland of the shoreline,
    /// but the interface meets the shoreline at the depth Q / (K delta) of Glover's exact
    /// solution for a coastal aquifer discharging Q to the sea (z^2 = 2 Q x / (K delta) +
    /// (Q / (K delta))^2, delta = 1 / alpha), not at 0; Q = W L, so
    /// z0^2 = (the beach curve)^2 + (alpha W L / K)^2.
    fn depth_glover(&self, w: f64, beach: f64) -> f64 {
        let gap = self.alpha * w * self.l / self.k;
        self.depth(w, beach).hypot(gap)
    }
}

/// The strip-island depth (m) for recharge w, from the case's first medium and first inflow,
/// and the half-width L used: z0 = alpha L sqrt(W / (K (1 + alpha))).
pub fn dupuit_depth(case: &Case, w: f64) -> Result<(f64, f64)> {
    let s = strip(case)?;
    Ok((s.depth(w, 0.0), s.l))
}

/// The same island with the water of the recharged half-width crossing the unrecharged beach
/// to the shoreline (the island's outline at sea level), and the beach's width.
pub fn dupuit_depth_with_beach(case: &Case, w: f64) -> Result<(f64, f64)> {
    let (s, b) = (strip(case)?, beach(case)?);
    Ok((s.depth(w, b), b))
}

/// The beach curve with Glover's outflow gap at the shoreline (Strip::depth_glover), and the
/// beach's width.
pub fn dupuit_glover_depth(case: &Case, w: f64) -> Result<(f64, f64)> {
    let (s, b) = (strip(case)?, beach(case)?);
    Ok((s.depth_glover(w, b), b))
}

/// One rate of a sweep: the run's maximum lens depth at its end and the three curves' depths
/// (m) at its recharge.
#[derive(Debug, Clone, Copy)]
pub struct Row {
    pub recharge_m_s: f64,
    pub depth_m: f64,
    pub dupuit_m: f64,
    pub beach_m: f64,
    pub glover_m: f64,
}

/// The given rates, or the paper's recharge times FACTORS.
pub fn rates_or_default(rates: &[f64]) -> Vec<f64> {
    if rates.is_empty() {
        FACTORS.iter().map(|f| f * PAPER_RECHARGE).collect()
    } else {
        rates.to_vec()
    }
}

/// Runs the sweep: one run per rate under `dir/recharge_<rate>`, then `dir/sweep.csv` and
/// `dir/sweep.png`. A rate whose directory already holds a complete run of the same case
/// is read, not run again (unless `force`): an interrupted sweep goes on where it
/// stopped, and rates run apart (`--rates`, one process per core) join one sweep.
/// `announce` hears which rate starts or is reused. Without `summary` the runs are made
/// but no sweep.csv or sweep.png is written (a job of `eisph sweep --jobs`).
#[allow(clippy::too_many_arguments)]
pub fn run(
    path: &Path,
    dir: &Path,
    rates: &[f64],
    ov: Overrides,
    force: bool,
    summary: bool,
    make_backend: &mut dyn FnMut(Scene, f64) -> Result<Box<dyn Backend>>,
    progress: &mut dyn FnMut(crate::run::Progress) -> crate::run::Flow,
    announce: &mut dyn FnMut(&str),
) -> Result<Vec<Row>> {
    let (base, _) = crate::run::prepare(path, ov)?;
    need_lens_depth(&base)?;
    // the curves' inputs, found (or refused) once before any run: a rate changes only the
    // recharge, not the island, its zone or the shoreline
    let (strip, beach) = (strip(&base)?, beach(&base)?);
    let rates = rates_or_default(rates);
    std::fs::create_dir_all(dir).map_err(|e| Error::Io {
        what: format!("cannot create {}", dir.display()),
        source: e,
    })?;
    let mut out = Vec::new();
    for (k, &w) in rates.iter().enumerate() {
        let case = at_rate(&base, w)?;
        let sub = dir.join(format!("recharge_{w:.3e}"));
        let label = format!("recharge {w:.3e} m/s ({} of {})", k + 1, rates.len());
        run_or_reuse(&case, &sub, &label, force, make_backend, progress, announce)?;
        out.push(Row {
            recharge_m_s: w,
            depth_m: final_depth(&sub)?,
            dupuit_m: strip.depth(w, 0.0),
            beach_m: strip.depth(w, beach),
            glover_m: strip.depth_glover(w, beach),
        });
    }
    if !summary {
        return Ok(out);
    }
    write_csv(dir, &out, &strip, beach)?;
    write_png(dir, &rates, &out, &strip, beach)?;
    Ok(out)
}

/// Refuses a case without the lens_depth diagnostic, whose column the sweep reads.
fn need_lens_depth(case: &Case) -> Result<()> {
    if case
        .diagnostics
        .iter()
        .any(|d| matches!(d, Diagnostic::LensDepth { .. }))
    {
        return Ok(());
    }
    Err(Error::Invalid {
        field: "diagnostics".into(),
        reason: "the sweep reads lens_depth_max_m: the case needs a lens_depth diagnostic".into(),
    })
}

/// The case at recharge `w`: every inflow zone's velocity scaled to speed `w`, its direction
/// kept, and the case validated again.
fn at_rate(base: &Case, w: f64) -> Result<Case> {
    let mut case = base.clone();
    for z in &mut case.inflows {
        let v = z.velocity_m_s;
        let speed = v[0].hypot(v[1]);
        z.velocity_m_s = [v[0] / speed * w, v[1] / speed * w];
    }
    case.validate()?;
    Ok(case)
}

/// One rate's run into `sub`, or, unless `force`, the complete run of the same case already
/// there; `announce` hears which, after `label`.
fn run_or_reuse(
    case: &Case,
    sub: &Path,
    label: &str,
    force: bool,
    make_backend: &mut dyn FnMut(Scene, f64) -> Result<Box<dyn Backend>>,
    progress: &mut dyn FnMut(crate::run::Progress) -> crate::run::Flow,
    announce: &mut dyn FnMut(&str),
) -> Result<()> {
    let earlier = (!force).then(|| crate::run::completed(sub, case)).flatten();
    if let Some(backend) = earlier {
        announce(&format!(
            "{label}: reusing the complete run of this case in {} (made on {backend})",
            sub.display()
        ));
        return Ok(());
    }
    let scene = crate::run::settled(case, crate::run::seed(case)?)?;
    let mut backend = make_backend(scene, case.run.end_time_s)?;
    announce(&format!(
        "{label}: running on the {} backend into {}",
        backend.name(),
        sub.display()
    ));
    crate::run::run(case, backend.as_mut(), sub, force, progress)?;
    Ok(())
}

/// The last lens_depth_max_m of the run in `sub` (NaN where its diagnostics.csv has no rows).
fn final_depth(sub: &Path) -> Result<f64> {
    let (header, rows) =
        crate::output::csv::read(&sub.join("diagnostics.csv")).map_err(|e| Error::Io {
            what: format!("cannot read {}", sub.join("diagnostics.csv").display()),
            source: e,
        })?;
    let col = header
        .iter()
        .position(|h| h == "lens_depth_max_m")
        .expect("the lens diagnostic is there");
    Ok(rows.last().map(|r| r[col]).unwrap_or(f64::NAN))
}

/// Writes `dir/sweep.csv`: a comment naming the curves' half-width and beach, then a row per
/// rate.
fn write_csv(dir: &Path, out: &[Row], strip: &Strip, beach: f64) -> Result<()> {
    let half_width = strip.l;
    let mut csv = format!("# Dupuit-Ghyben-Herzberg strip island with half-width L = {half_width:.3} m (the recharge zone's length); the _beach column adds the unrecharged {beach:.3} m between the zone and the shoreline, and the _glover column to that Glover's outflow gap (the interface meets the shoreline at alpha W L / K, not at 0)\nrecharge_m_s,lens_depth_max_m,dupuit_ghyben_herzberg_m,dupuit_ghyben_herzberg_beach_m,dupuit_ghyben_herzberg_beach_glover_m\n");
    for r in out {
        csv.push_str(&format!(
            "{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}\n",
            r.recharge_m_s, r.depth_m, r.dupuit_m, r.beach_m, r.glover_m
        ));
    }
    write_atomic(&dir.join("sweep.csv"), csv.as_bytes())
}

/// Writes `dir/sweep.png`: the runs' depths as markers over the three curves from 0 to the
/// largest rate.
fn write_png(dir: &Path, rates: &[f64], out: &[Row], strip: &Strip, beach: f64) -> Result<()> {
    let half_width = strip.l;
    let wmax = rates.iter().cloned().fold(0.0, f64::max);
    let curve = |f: &dyn Fn(f64) -> f64| -> Vec<(f64, f64)> {
        (0..=40)
            .map(|k| {
                let w = wmax * k as f64 / 40.0;
                (w, f(w))
            })
            .collect()
    };
    png::write_plot(
        &dir.join("sweep.png"),
        "freshwater lens depth against recharge",
        "recharge (m/s)",
        "deepest C = 0.5 below sea level (m)",
        &[
            png::Series {
                label: "eisph",
                points: out.iter().map(|r| (r.recharge_m_s, r.depth_m)).collect(),
                colour: [200, 30, 30],
                markers: true,
            },
            png::Series {
                label: &format!("Dupuit-Ghyben-Herzberg strip island, L = {half_width:.2} m"),
                points: curve(&|w| strip.depth(w, 0.0)),
                colour: [30, 30, 200],
                markers: false,
            },
            png::Series {
                label: &format!("the same with the {beach:.2} m beach"),
                points: curve(&|w| strip.depth(w, beach)),
                colour: [30, 150, 30],
                markers: false,
            },
            png::Series {
                label: "the same with Glover's outflow gap",
                points: curve(&|w| strip.depth_glover(w, beach)),
                colour: [150, 100, 20],
                markers: false,
            },
        ],
    )
}
