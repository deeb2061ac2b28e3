//! Diagnostics: one row of diagnostics.csv per output time (its columns, group by group,
//! in `columns`), and the measures its columns read.

mod columns;

pub use crate::probe::{interpolate, pressure_at, through_wall};
use crate::scene::{Scene, FLUID};
pub use columns::{header, row, sink_prefix};
use std::collections::HashMap;

/// Clumping at a sink: the smallest and the mean nearest-neighbour distance of the fluid
/// particles within 2h of the sink point, each over the particle's lattice spacing
/// dx / sqrt(eps) (1 on an undisturbed lattice; NaN when none is there).
pub fn sink_spacing(scene: &Scene, c: [f64; 2]) -> (f64, f64) {
    let pt = &scene.particles;
    let fluid: Vec<usize> = (0..pt.len()).filter(|&i| pt.kind[i] == FLUID).collect();
    let (mut lo, mut sum, mut n) = (f64::INFINITY, 0.0, 0usize);
    for &i in &fluid {
        if (pt.x[i] - c[0]).hypot(pt.y[i] - c[1]) >= 2.0 * pt.h[i] {
            continue;
        }
        let near = fluid
            .iter()
            .filter(|&&j| j != i)
            .map(|&j| (pt.x[i] - pt.x[j]).hypot(pt.y[i] - pt.y[j]))
            .fold(f64::INFINITY, f64::min);
        let rel = near / (scene.params.dx / pt.eps[i].sqrt());
        lo = lo.min(rel);
        sum += rel;
        n += 1;
    }
    if n == 0 {
        (f64::NAN, f64::NAN)
    } else {
        (lo, sum / n as f64)
    }
}

/// The closest pair of fluid particles, as a fraction of their mean local spacing
/// (h / h_factor); infinite with fewer than two. Binned on cells of the largest spacing,
/// so that every pair closer than a spacing lies in neighbouring cells.
pub fn closest_pair(scene: &Scene) -> f64 {
    let pt = &scene.particles;
    let hf = scene.params.h_factor;
    let fluid: Vec<usize> = (0..pt.len()).filter(|&i| pt.kind[i] == FLUID).collect();
    let cell = fluid.iter().map(|&i| pt.h[i] / hf).fold(0.0, f64::max);
    if fluid.len() < 2 || cell.is_nan() || cell <= 0.0 {
        return f64::INFINITY;
    }
    let key = |i: usize| {
        (
            (pt.x[i] / cell).floor() as i64,
            (pt.y[i] / cell).floor() as i64,
        )
    };
    let mut bins: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for &i in &fluid {
        bins.entry(key(i)).or_default().push(i);
    }
    let mut best = f64::INFINITY;
    for &i in &fluid {
        let (cx, cy) = key(i);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for &j in bins.get(&(cx + dx, cy + dy)).into_iter().flatten() {
                    if j <= i {
                        continue;
                    }
                    let r = (pt.x[i] - pt.x[j]).hypot(pt.y[i] - pt.y[j]);
                    let spacing = 0.5 * (pt.h[i] + pt.h[j]) / hf;
                    best = best.min(r / spacing);
                }
            }
        }
    }
    best
}

/// Number of fluid particles beyond a closed wall of the domain by more than dx / 4.
pub fn particles_outside(scene: &Scene) -> usize {
    // the same test that stops a run (`through_wall`), so that a run that goes on reads 0
    let pt = &scene.particles;
    (0..pt.len())
        .filter(|&i| pt.kind[i] == FLUID && through_wall(scene, i).is_some())
        .count()
}

/// Free-surface height near x: the top of the contiguous water column within one
/// smoothing length of x, walking up from its lowest particle while the gaps stay under two
/// spacings, plus half a spacing (the lattice's surface lies half a row above the top row).
pub fn water_table(scene: &Scene, x: f64) -> f64 {
    let pt = &scene.particles;
    let mut col: Vec<(f64, f64)> = (0..pt.len())
        .filter(|&i| pt.kind[i] == FLUID && (pt.x[i] - x).abs() <= pt.h[i])
        .map(|i| (pt.y[i], (pt.vp[i] / pt.eps[i]).sqrt()))
        .collect();
    if col.is_empty() {
        return f64::NAN;
    }
    col.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut top = col[0];
    for &(y, s) in &col[1..] {
        if y - top.0 > 2.0 * s.max(top.1) {
            break;
        }
        top = (y, s);
    }
    top.0 + 0.5 * top.1
}

/// Depth below sea level of the top of the salt water (C >= 0.5) within one smoothing
/// length of x (NaN where there is none).
pub fn interface_depth(scene: &Scene, x: f64, sea_level: f64) -> f64 {
    let pt = &scene.particles;
    sea_level
        - fluid_near(scene, |i| (pt.x[i] - x).abs() <= pt.h[i] && pt.c[i] >= 0.5)
            .map(|i| pt.y[i])
            .fold(f64::NAN, f64::max)
}

/// Height of the C = 0.5 contour on the vertical line x: walking up from the floor in steps
/// of dx / 10, the first level where the interpolated salinity falls below 0.5 (NaN if the
/// line starts fresh).
pub fn salt_top(scene: &Scene, x: f64) -> f64 {
    let p = &scene.params;
    let step = 0.1 * p.dx;
    let c = |y: f64| interpolate(scene, [x, y], |i| scene.particles.c[i]);
    let mut y = p.domain_min[1] + 0.5 * p.dx;
    let mut prev = c(y);
    let fresh = |v: f64| v.is_nan() || v < 0.5;
    if fresh(prev) {
        return f64::NAN;
    }
    while y < p.domain_max[1] {
        let next = c(y + step);
        if fresh(next) {
            // linear between the two samples (a gap reads as fresh)
            return if next.is_nan() {
                y
            } else {
                y + step * (prev - 0.5) / (prev - next)
            };
        }
        prev = next;
        y += step;
    }
    y
}

/// The isochlor `level` along the horizontal line y: walking from the `from` wall in
/// steps of dx / 10, the first x where the interpolated salinity reaches the level (linear
/// between the two samples), NaN if it never does. Samples no particle reaches are
/// skipped, so a gap neither starts nor ends the walk, and so are samples whose nearest
/// particle is no fluid particle, or that lie inside an inflow zone: the line runs through
/// the water, not through an inflow zone beside it (Henry's inflow zone of fresh water,
/// where the aquifer's salt water starts, read the 0.5 isochlor at its first sample the
/// fluid's kernel reached, 9 cm inside the zone; and at 3.5 cm a particle of the start's
/// salt water left behind among the zone's particles, at C = 0.28, put the 0.25 isochlor at
/// the zone's far side, x = -0.15 m).
pub fn isochlor(scene: &Scene, y: f64, level: f64, from: crate::case::Side) -> f64 {
    let p = &scene.params;
    let (x0, x1) = (p.domain_min[0], p.domain_max[0]);
    let step = 0.1 * p.dx;
    let n = ((x1 - x0) / step).ceil() as usize;
    let at = |k: usize| match from {
        crate::case::Side::Left => (x0 + k as f64 * step).min(x1),
        crate::case::Side::Right => (x1 - k as f64 * step).max(x0),
    };
    let mut prev: Option<(f64, f64)> = None;
    for k in 0..=n {
        let x = at(k);
        if in_an_inflow_zone(scene, [x, y]) || !nearest_is_fluid(scene, [x, y]) {
            continue;
        }
        let c = interpolate(scene, [x, y], |i| scene.particles.c[i]);
        if c.is_nan() {
            continue;
        }
        if c >= level {
            return match prev {
                Some((xp, cp)) if c > cp => xp + (x - xp) * (level - cp) / (c - cp),
                _ => x,
            };
        }
        prev = Some((x, c));
    }
    f64::NAN
}

/// Whether q lies inside an inflow zone: upstream of its face, along the face, and at most
/// a smoothing length past its far side (where the zone's rows, rounded to whole rows of
/// the lattice, may leave a strip before the wall behind them).
fn in_an_inflow_zone(scene: &Scene, q: [f64; 2]) -> bool {
    let h = scene.params.h_max;
    scene.zones.iter().any(|z| {
        let past = z.past(q);
        past <= 0.0 && past >= -(z.thickness + h) && (0.0..=z.face().0).contains(&z.along(q))
    })
}

/// Whether the particle nearest q (of any kind but removed ones) is a fluid particle.
fn nearest_is_fluid(scene: &Scene, q: [f64; 2]) -> bool {
    let pt = &scene.particles;
    let mut best = (f64::INFINITY, false);
    for i in 0..pt.len() {
        if pt.kind[i] == crate::scene::DEAD {
            continue;
        }
        let r2 = (pt.x[i] - q[0]).powi(2) + (pt.y[i] - q[1]).powi(2);
        if r2 < best.0 {
            best = (r2, pt.kind[i] == FLUID);
        }
    }
    best.1
}

/// Height (m) of the highest fluid particle with C >= 0.5 whose x lies within 0.6 of the
/// lattice's spacing across `x` at mid-depth (the column of particles nearest the
/// line), NaN if there is
/// none. A Lagrangian reading of the upconing apex: it moves with the particles, where
/// `salt_top` interpolates between the top salt row and the fresh row above it and shifts
/// when neighbouring columns do. It starts half a row under the interface.
pub fn salt_particle_top(scene: &Scene, x: f64) -> f64 {
    let pt = &scene.particles;
    let lattice_x = scene.materials.lattice_at([
        x,
        0.5 * (scene.params.domain_min[1] + scene.params.domain_max[1]),
    ])[0];
    let half = 0.6 * lattice_x;
    fluid_near(scene, |i| pt.c[i] >= 0.5 && (pt.x[i] - x).abs() <= half)
        .map(|i| pt.y[i])
        .fold(f64::NAN, f64::max)
}

/// Indices of the fluid particles that satisfy `keep`.
fn fluid_near<'a>(
    scene: &'a Scene,
    keep: impl Fn(usize) -> bool + 'a,
) -> impl Iterator<Item = usize> + 'a {
    let pt = &scene.particles;
    (0..pt.len()).filter(move |&i| pt.kind[i] == FLUID && keep(i))
}

/// Water table at the far wall x = 0 of a box 0 < x < w, depth d, sea at x = w, starting
/// flat eta0 above sea level: the linearised 2D Darcy solution (Laplace's equation for the
/// head, fixed head at the sea wall, no flow at the far wall and the floor, the linearised
/// free surface eps d eta / dt = K d phi / dy), summed over its modes
/// cos(k x) cosh(k y), k = (n + 1/2) pi / w, each decaying at K k tanh(k d) / eps.
pub fn darcy_drainage_far_wall(eta0: f64, t: f64, w: f64, d: f64, k_cond: f64, eps: f64) -> f64 {
    (0..4000)
        .map(|n| {
            let k = (n as f64 + 0.5) * std::f64::consts::PI / w;
            let a = 2.0 * eta0 * if n % 2 == 0 { 1.0 } else { -1.0 }
                / ((n as f64 + 0.5) * std::f64::consts::PI);
            a * (-k_cond * k * (k * d).tanh() / eps * t).exp()
        })
        .sum()
}

/// The water table (m) at the far wall at time t of a drainage box like
/// cases/sea_drainage.json (its first medium filling the box from the domain's floor, the
/// sea on a side wall), starting flat eta0 above sea level: `darcy_drainage_far_wall` with
/// the case's width, sea depth, conductivity and porosity. None for a case without a sea
/// or whose first medium is not given by its conductivity.
pub fn sea_drainage_table(case: &crate::case::Case, eta0: f64, t: f64) -> Option<f64> {
    let sea = case.sea.as_ref()?;
    let m = case.media.first()?;
    let k = m.conductivity_m_s?;
    let w = case.domain.max[0] - case.domain.min[0];
    let d = sea.level_m - case.domain.min[1];
    Some(sea.level_m + darcy_drainage_far_wall(eta0, t, w, d, k, m.porosity))
}

/// The sea face's mean head in sea water (`Diagnostic::SeaFaceHead`); NaN without a sea.
pub fn sea_face_head(scene: &Scene) -> f64 {
    let Some(sea) = scene.sea_boundary else {
        return f64::NAN;
    };
    let p = &scene.params;
    let (sx, sy, _, _) = crate::sea::insertion_lattice(scene, &sea);
    let x = crate::sea::inside_face(p, sea.side, 0.5 * sx);
    let rho_g = p.density(sea.salinity) * p.g_abs;
    let top = sea.level_m.min(p.domain_max[1]);
    let rows = ((top - p.domain_min[1]) / sy).floor().max(1.0) as usize;
    let sum: f64 = (0..rows)
        .map(|k| {
            let y = p.domain_min[1] + (k as f64 + 0.5) * sy;
            (pressure_at(scene, [x, y]) - rho_g * (sea.level_m - y)) / rho_g
        })
        .sum();
    sea.level_m + sum / rows as f64
}
