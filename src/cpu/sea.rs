//! A sea boundary (docs/method.md, "The sea boundary"). The sea's side of the domain is an ordinary
//! wall (virtual and ghost particles). The fluid particles of a band along it, at most
//! `band_width_h` smoothing lengths from the wall and not at the surface (kernel sum at least
//! 0.98), exchange water with the sea through a source term of the pressure equation:
//!
//!   Gamma_i = q_i / band width,  q_i = K_i (h_i - sl) / L_c,
//!   h_i = sl + (p_i - c rho_s g (sl - y_i)) / (c rho_i g) + max(held, 0) / (eps_i band),
//!
//! linear in p_i, so the Jacobi sweeps take it implicitly, and the exchange is booked from
//! the final pressure. h_i is the particle's head against the sea's hydrostatic pressure at
//! its depth (c the factor by which the SPH gradient reads hydrostatic pressure; y_i in the
//! frame that falls with the predictor's gravity step, as the sweeps see it), K_i the
//! conductivity of its medium, L_c `exchange_length_spacings` lattice spacings; `held` is
//! the exchanged water not yet placed as a particle (below). Gamma > 0 drains the aquifer.
//!
//! The particles cannot carry the exchange themselves: the wall's ghosts hold the band's
//! first column against the wall (the symmetric gradient, eq 29, pulls a particle back to
//! where its kernel sum is full), so a source in the band raises its pressure a few pascals
//! and nothing moves. `exchange` realises it after the correction, in three parts:
//! - the swap, what the step's inflow and outflow have in common: sea water mixes into the
//!   inflow particles and the water it displaces leaves. The band's inflow part takes the
//!   sea's salinity; the aquifer's own flow (salt water sinks and runs along the floor)
//!   carries it on, at the speed the aquifer allows;
//! - the net exchange moves the band's water up (net inflow) or down (net outflow) as a
//!   column, particle by particle in height order with upwind salinity, and what passes
//!   the band's top is held;
//! - held water becomes a particle at the lowest free lattice site on top of the band's
//!   columns when a particle's volume is held, and when one is owed, the band particle with
//!   the largest accumulated outflow among the top three rows leaves (the globally largest
//!   leaves holes that the free surface reads as air; the topmost draws the surface down at
//!   the wall).
//!
//! Volume and salt are conserved to round-off: int_in - int_out = inserted - deleted + held,
//! and the aquifer's salt plus held_salt = salt_in - salt_out.

use super::Work;
use crate::case::Sea;
use crate::scene::{Scene, DEAD, FLUID};
pub use crate::sea::{
    from_face, insertion_lattice, inside_face, lattice_factor, LATTICE_FACTOR_CAPPED,
    LATTICE_FACTOR_SYMMETRIC, SURFACE_KSUM,
};

/// At most this many deletions and insertions per step.
const MAX_PER_STEP: usize = 4;

/// Whether band particle i is in the band's top three rows (`top` the band's highest y),
/// where deletions take particles and whose water the held water stands for.
fn in_top_rows(scene: &Scene, i: usize, top: f64) -> bool {
    let pt = &scene.particles;
    pt.y[i] >= top - 2.5 * scene.params.dx / pt.eps[i].sqrt()
}

/// Hydraulic conductivity of particle i's medium from its drag coefficient 1/kappa, with
/// the fresh water's mu and rho (0 in open water).
fn conductivity(scene: &Scene, inv_kappa: f64) -> f64 {
    let p = &scene.params;
    if inv_kappa > 0.0 {
        p.rho_fresh * p.g_abs / (p.mu_fresh * inv_kappa)
    } else {
        0.0
    }
}

/// The sea term of particle i as Gamma_i = alpha (p_i - p_sea): (alpha, p_sea), at its
/// predicted position; (0, 0) outside the band. The Jacobi sweeps take it implicitly (with
/// Gamma from the pressure at the start of the step, its gain K / (L_c band c rho g dt a_i)
/// is far above 1 and the band's pressure rings from step to step).
pub fn coefficients(
    scene: &Scene,
    sea: &Sea,
    w: &Work,
    i: usize,
    ksum: f64,
    dt: f64,
) -> (f64, f64) {
    let pt = &scene.particles;
    let band = sea.band_width_h * w.h_s[i];
    let from_wall = from_face(&scene.params, sea.side, w.xs[i]);
    if pt.kind[i] != FLUID || ksum < SURFACE_KSUM || from_wall >= band {
        return (0.0, 0.0);
    }
    let k = conductivity(scene, w.invk_s[i]);
    if k <= 0.0 {
        return (0.0, 0.0);
    }
    let p = &scene.params;
    let c = lattice_factor(scene, sea);
    let sl = sea.level_m;
    // h_i - sl = (p_i - c rho_s g (sl - y_i)) / (c rho_i g), q = K (h_i - sl) / L_c
    let spacing = p.dx / w.eps_s[i].sqrt();
    let alpha = k / (sea.exchange_length_spacings * spacing * band * c * pt.rho[i] * p.g_abs);
    // the depth in the frame that falls with the predictor's gravity displacement
    // dt^2 s_i g, in which the Jacobi sweeps take the pressure (see `At::fall`)
    let y = w.ys[i] - dt * dt * w.s[i] * p.gravity[1];
    // water held in transit counts as if it already stood in the band: held / (eps band)
    // on the head, so placing it as a particle does not step the heads (without this, a
    // box at rest cycled a particle in and out every 20 s)
    let lift = scene.state.sea.held.max(0.0) / (w.eps_s[i] * band);
    let p_sea = c * p.g_abs * (p.density(sea.salinity) * (sl - y) - pt.rho[i] * lift);
    (alpha, p_sea)
}

/// The band's exchange at the final pressure: each particle's volume rate V_i Gamma_i
/// (after the Jacobi sweeps; shaders/sea.wgsl `flux`).
pub fn flux(scene: &Scene, w: &mut Work) {
    let pt = &scene.particles;
    for i in 0..pt.len() {
        let gamma = w.sea_alpha[i] * (pt.p[i] - w.sea_p[i]);
        w.sea_q[i] = gamma * pt.m[i] / (w.eps_s[i] * pt.rho[i]);
    }
}

/// Exchanges the step's volumes with the sea (see the module's description).
///
/// The band's inflow and outflow in a step have a common part, a swap: sea water mixes
/// into the inflow particles and the water it displaces leaves. The rest, the net
/// exchange, moves the band's water up (net inflow) or down (net outflow) as a column,
/// particle by particle in height order with upwind salinity, and what passes the band's
/// top is held; held water becomes a particle at the lowest free lattice site on top of the
/// band's columns, and a particle of the top rows leaves when one is owed. Volume and salt are conserved:
/// what the aquifer holds plus `held` equals what it started with plus the exchange.
pub fn exchange(scene: &mut Scene, w: &Work, dt: f64) {
    if scene.params.sea_wall.is_some() {
        return super::sea_face::exchange(scene, dt);
    }
    let Some(sea) = scene.sea_boundary else {
        return;
    };
    let band = band_by_height(scene, w);
    if band.is_empty() {
        return;
    }
    let top = scene.particles.y[*band.last().expect("not empty")];
    let shares = net_shares(scene, w, &band);
    let c_above = salinity_above(scene, &sea, &band, top);
    let faces = Faces::new(scene, w, &band, dt, shares, c_above);
    mix(scene, &sea, w, &band, &faces, dt);
    let top_flux = faces.flux[band.len()];
    scene.state.sea.held += top_flux;
    scene.state.sea.held_salt += faces.c(band.len()) * top_flux;
    delete_owed(scene, &band, top);
    insert_held(scene, &sea);
}

/// The band: the fluid particles with an exchange this step, by height (ties by id). The
/// others' accumulated outflow is reset.
fn band_by_height(scene: &mut Scene, w: &Work) -> Vec<usize> {
    let n = scene.particles.len();
    let mut band = Vec::new();
    for i in 0..n {
        let q = w.sea_q.get(i).copied().unwrap_or(0.0);
        if scene.particles.kind[i] == FLUID && q != 0.0 {
            band.push(i);
        } else {
            scene.particles.sea_acc[i] = 0.0;
        }
    }
    let pt = &scene.particles;
    band.sort_by(|&a, &b| pt.y[a].total_cmp(&pt.y[b]).then(pt.id[a].cmp(&pt.id[b])));
    band
}

/// The net parts of the band's inflow and outflow, (net_in, net_out): the fractions of
/// each left after the swap, which takes their common part. Kept in the sea's state.
fn net_shares(scene: &mut Scene, w: &Work, band: &[usize]) -> (f64, f64) {
    let (mut q_in, mut q_out) = (0.0, 0.0);
    for &j in band {
        let q = w.sea_q[j];
        if q < 0.0 {
            q_in -= q;
        } else {
            q_out += q;
        }
    }
    let swap = q_in.min(q_out);
    let net_in = if q_in > 0.0 { 1.0 - swap / q_in } else { 0.0 };
    let net_out = if q_out > 0.0 { 1.0 - swap / q_out } else { 0.0 };
    scene.state.sea.ppe_in = net_in;
    scene.state.sea.ppe_out = net_out;
    (net_in, net_out)
}

/// The salinity of the water above the band's top face: the held water's when there is
/// some, else that of the top rows' water, which the deletions will take.
fn salinity_above(scene: &Scene, sea: &Sea, band: &[usize], top: f64) -> f64 {
    let s = &scene.state.sea;
    let pt = &scene.particles;
    let top_rows = band.iter().filter(|&&i| in_top_rows(scene, i, top));
    let (v, c) = top_rows.fold((0.0, 0.0), |(v, c), &i| {
        (v + pt.vp[i], c + pt.vp[i] * pt.c[i])
    });
    if s.held > 1e-3 * v {
        (s.held_salt / s.held).clamp(0.0, sea.salinity.max(1.0))
    } else {
        c / v
    }
}

/// The net exchange as a column: each band particle's net volume (+ in), the upward flux
/// through each face (face k lies below band[k]; face band.len() is the top) and the
/// salinities it carries, upwind.
struct Faces {
    net: Vec<f64>,
    flux: Vec<f64>,
    /// The band's salinities before the exchange.
    c_old: Vec<f64>,
    /// The salinity above the top face (`salinity_above`).
    c_above: f64,
}

impl Faces {
    /// The faces of the band's column for net shares (net_in, net_out) of the exchange.
    fn new(
        scene: &Scene,
        w: &Work,
        band: &[usize],
        dt: f64,
        (net_in, net_out): (f64, f64),
        c_above: f64,
    ) -> Faces {
        let net: Vec<f64> = band
            .iter()
            .map(|&j| {
                let dv = -w.sea_q[j] * dt;
                dv * if dv > 0.0 { net_in } else { net_out }
            })
            .collect();
        let mut flux = vec![0.0; band.len() + 1];
        for k in 0..band.len() {
            flux[k + 1] = flux[k] + net[k];
        }
        let c_old: Vec<f64> = band.iter().map(|&j| scene.particles.c[j]).collect();
        Faces {
            net,
            flux,
            c_old,
            c_above,
        }
    }

    /// The salinity the flux carries through face k: the water below it when the flux is
    /// upward, else the water above it.
    fn c(&self, k: usize) -> f64 {
        if self.flux[k] > 0.0 {
            self.c_old[k - 1]
        } else if k < self.c_old.len() {
            self.c_old[k]
        } else {
            self.c_above
        }
    }
}

/// Books each band particle's exchange (the swap and the net part) in the sea's budgets,
/// and mixes the salt it and its faces bring into its salinity, density and mass.
fn mix(scene: &mut Scene, sea: &Sea, w: &Work, band: &[usize], faces: &Faces, dt: f64) {
    let (net, c_old) = (&faces.net, &faces.c_old);
    for (k, &j) in band.iter().enumerate() {
        let dv = -w.sea_q[j] * dt;
        let s = &mut scene.state.sea;
        let mut salt = faces.c(k) * faces.flux[k] - faces.c(k + 1) * faces.flux[k + 1];
        if dv > 0.0 {
            // the swap: sea water in, the particle's water out; and the net inflow
            let swapped = dv - net[k];
            s.int_in += dv;
            s.salt_in += sea.salinity * dv;
            s.salt_out += c_old[k] * swapped;
            salt += (sea.salinity - c_old[k]) * swapped + sea.salinity * net[k];
        } else {
            s.int_out -= dv;
            s.salt_out -= c_old[k] * net[k];
            salt += c_old[k] * net[k];
        }
        let pt = &mut scene.particles;
        pt.sea_acc[j] -= dv;
        pt.c[j] = (pt.c[j] + salt / pt.vp[j]).max(0.0);
        pt.rho[j] = scene.params.density(pt.c[j]);
        pt.m[j] = pt.rho[j] * pt.vp[j];
    }
}

/// Deletes the particles owed to the sea (up to MAX_PER_STEP): while the held water is a
/// particle's volume short, among the top three rows of the band, the one with the largest
/// accumulated outflow.
fn delete_owed(scene: &mut Scene, band: &[usize], top: f64) {
    for _ in 0..MAX_PER_STEP {
        let pt = &scene.particles;
        let pick = band
            .iter()
            .copied()
            .filter(|&i| pt.kind[i] == FLUID && in_top_rows(scene, i, top) && pt.sea_acc[i] > 0.0)
            .max_by(|&a, &b| {
                pt.sea_acc[a]
                    .total_cmp(&pt.sea_acc[b])
                    .then(pt.id[b].cmp(&pt.id[a]))
            });
        let Some(j) = pick else { break };
        if -scene.state.sea.held < pt.vp[j] {
            break;
        }
        let pt = &mut scene.particles;
        scene.state.sea.held += pt.vp[j];
        scene.state.sea.held_salt += pt.vp[j] * pt.c[j];
        scene.state.sea.deleted += pt.vp[j];
        scene.state.sea.deleted_count += 1;
        pt.kind[j] = DEAD;
    }
}

/// Places the held water as particles (up to MAX_PER_STEP), one for each particle's
/// volume held: it enters on the surface over the band, at the lowest free lattice site on
/// top of one of the band's columns.
fn insert_held(scene: &mut Scene, sea: &Sea) {
    for _ in 0..MAX_PER_STEP {
        let p = &scene.params;
        let (sx, sy, vp, columns) = insertion_lattice(scene, sea);
        if scene.state.sea.held < vp {
            break;
        }
        let Some((x, y)) = lowest_free_site(scene, sea, sx, sy, columns) else {
            break;
        };
        let c = scene.state.sea.held_salt / scene.state.sea.held;
        let rho = p.density(c);
        let pressure = 0.0;
        let id = scene.state.next_id;
        scene.state.next_id += 1;
        let pt = &mut scene.particles;
        pt.push(x, y, [0.0, 0.0], pressure, c, rho, vp, FLUID, 0, id);
        pt.take_medium(pt.len() - 1, &scene.materials);
        scene.state.sea.held -= vp;
        scene.state.sea.held_salt -= c * vp;
        scene.state.sea.inserted += vp;
        scene.state.sea.inserted_count += 1;
    }
}

/// The lowest free site of the insertion lattice (spacings sx, sy) on top of the band's
/// `columns` columns: one lattice row above the column's highest particle, clear of every
/// particle by 0.75 of a spacing and half a row below the domain's top; None where none is.
fn lowest_free_site(
    scene: &Scene,
    sea: &Sea,
    sx: f64,
    sy: f64,
    columns: usize,
) -> Option<(f64, f64)> {
    let p = &scene.params;
    let pt = &scene.particles;
    let mut site: Option<(f64, f64)> = None;
    for k in 0..columns {
        let d = (k as f64 + 0.5) * sx;
        let x = inside_face(p, sea.side, d);
        let y = (0..pt.len())
            .filter(|&k| pt.kind[k] != DEAD && (pt.x[k] - x).abs() < 0.5 * sx)
            .map(|k| pt.y[k])
            .fold(p.domain_min[1] - 0.5 * sy, f64::max)
            + sy;
        let free = (0..pt.len())
            .all(|k| pt.kind[k] == DEAD || (pt.x[k] - x).hypot(pt.y[k] - y) >= 0.75 * sx.min(sy));
        if free && y < p.domain_max[1] - 0.5 * sy && site.is_none_or(|(_, ys)| y < ys) {
            site = Some((x, y));
        }
    }
    site
}
