//! Point sinks (section 2.3, eq 8-11; docs/method.md): the source term Gamma of the pressure
//! equation, and the removal of the extracted fluid.
//!
//! `source` runs after the predictor. For each sink k, 1/zeta_k = sum_j V_j W(x_j* - x_k,
//! h_j*) over the fluid particles at their predicted positions, and Gamma_i = sum_k Q_k
//! zeta_k W(x_i* - x_k, h_i*), so that sum_i V_i Gamma_i = Q_k to round-off. B_i of the
//! Jacobi update is then (div_i + Gamma_i) / dt.
//!
//! `remove` runs after the correction. The candidates (`candidates`) are the fluid particles
//! within one grid cell (2.1 h_max) of the sink, in id order, so that both paths sum and
//! choose over the same sequence although they sort at different steps (ties go to the
//! smallest id):
//! - SPR: the volume Q dt accumulates; when it reaches the fluid volume of the particle
//!   nearest the sink, that particle is deleted.
//! - MRPR_K / MRPR_E: every step the particles within 2h lose Q dt of fluid volume (split by
//!   kernel weight, or evenly); when the accumulated Q dt reaches the nearest particle's
//!   original volume, it is deleted and the other candidates get their volume back (a
//!   particle reduced earlier in the cycle that has since left the candidates' cell keeps
//!   its reduction, booked as extracted; in the slow flows at a well that takes a drift
//!   of 0.1 h_max or more within one cycle).
//! - CMR: every step the particles within 2h lose, evenly, the volume still owed (the
//!   integral of Q dt less what has been extracted, so the 1 % residual a deleted particle
//!   takes with it is credited against later removals); a particle below 1 % of its volume
//!   is deleted.
//!
//! Budgets, per sink, in f64: the integral of Q dt, the extracted volume (deletions plus
//! reductions less restorations) and the extracted salt.

use super::Work;
use crate::case::SinkMethod;
use crate::cpu::grid::Grid;
use crate::kernel::Kernel;
use crate::scene::{Particles, Scene, SinkState, DEAD, FLUID};

/// A particle holding less than this fraction of its volume is deleted (CMR).
pub const CMR_RESIDUAL: f64 = 0.01;
/// CMR deletes no more spent particles in a step than keep the extracted volume within
/// this fraction of a particle above the integral of Q dt.
pub const CMR_OVERSHOOT: f64 = 0.05;
/// Squared distances within this many dx^2 of the nearest count as ties.
pub const TIE: f64 = 1e-3;
/// The breakthrough salinity is a running mean over this many particle volumes.
pub const SALINITY_WINDOW: f64 = 5.0;

/// The fluid particles within one grid cell (2.1 h_max, past every kernel's reach) of p
/// at the positions (x, y), in id order. The grid bins them where the last sort found
/// them, and `spread` bounds how far any has moved since: the search widens the cell block
/// by it, so the set does not depend on when the grid was sorted, and the id order makes
/// the sums and choices over it independent of that too (the two paths sort at different
/// steps). shaders/common/list.wgsl `gather` is the GPU's twin.
pub fn candidates(
    scene: &Scene,
    grid: &Grid,
    x: &[f64],
    y: &[f64],
    p: [f64; 2],
    spread: f64,
) -> Vec<usize> {
    let kind = &scene.particles.kind;
    let reach2 = grid.cell * grid.cell;
    let mut out = Vec::new();
    grid.for_span(p[0], p[1], grid.cell + spread, |range| {
        out.extend(range.filter(|&j| {
            j < kind.len() && kind[j] == FLUID && {
                let (dx, dy) = (x[j] - p[0], y[j] - p[1]);
                dx * dx + dy * dy < reach2
            }
        }));
    });
    let id = &scene.particles.id;
    out.sort_unstable_by_key(|&j| id[j]);
    out
}

/// Sets each sink's rate for this step, its zeta, and w.gamma.
/// `spread` bounds the displacement to x* since the sort (`CpuSim::moved_since_sort`).
pub fn source(scene: &mut Scene, grid: &Grid, w: &mut Work, spread: f64) {
    w.gamma.iter_mut().for_each(|g| *g = 0.0);
    let t = scene.state.time;
    for k in 0..scene.state.sinks.len() {
        let rate = scene.sink_specs[k].rate_at(t);
        let pk = scene.sink_specs[k].point;
        let cand = candidates(scene, grid, &w.xs, &w.ys, pk, spread);
        let pt = &scene.particles;
        let kernel = scene.params.kernel;
        let weight = |j: usize| {
            let r = (w.xs[j] - pk[0]).hypot(w.ys[j] - pk[1]);
            kernel.w(r, w.h_s[j])
        };
        let norm: f64 = cand
            .iter()
            .map(|&j| pt.m[j] / (w.eps_s[j] * pt.rho[j]) * weight(j))
            .sum();
        let zeta = if norm > 0.0 { 1.0 / norm } else { 0.0 };
        for &j in &cand {
            w.gamma[j] += rate * zeta * weight(j);
        }
        let s = &mut scene.state.sinks[k];
        s.rate = rate;
        s.zeta = zeta;
    }
}

/// Books the removal of volume v of salinity c (a restoration when v < 0).
fn book(s: &mut SinkState, v: f64, c: f64, vref: f64) {
    s.extracted += v;
    s.salt += v * c;
    if v > 0.0 {
        if s.salinity < 0.0 {
            s.salinity = c;
        } else {
            let a = (v / (SALINITY_WINDOW * vref)).min(1.0);
            s.salinity += a * (c - s.salinity);
        }
    }
}

/// Removes the extracted fluid (after the correction, at x^{n+1}); `spread` bounds the
/// displacement there since the sort.
pub fn remove(scene: &mut Scene, grid: &Grid, dt: f64, spread: f64) {
    for k in 0..scene.state.sinks.len() {
        let pk = scene.sink_specs[k].point;
        let pt = &scene.particles;
        let cand = candidates(scene, grid, &pt.x, &pt.y, pk, spread);
        let mut s = scene.state.sinks[k].clone();
        let method = scene.sink_specs[k].method;
        let kernel = scene.params.kernel;
        let pt = &mut scene.particles;
        let dv = s.rate * dt;
        s.int_q += dv;
        let tie = TIE * scene.params.dx * scene.params.dx;
        let Some(n) = nearest(pt, &cand, pk, tie) else {
            scene.state.sinks[k] = s;
            continue;
        };
        let support: Vec<usize> = cand
            .iter()
            .copied()
            .filter(|&j| r2(pt, pk, j) < 4.0 * pt.h[j] * pt.h[j])
            .collect();
        let at = Removal {
            pk,
            cand: &cand,
            support: &support,
            nearest: n,
            dv,
            vref: pt.vp0[n],
        };
        match method {
            SinkMethod::Spr => spr(pt, &mut s, &at),
            SinkMethod::MrprK | SinkMethod::MrprE => mrpr(pt, &mut s, &at, kernel, method),
            SinkMethod::Cmr => cmr(pt, &mut s, &at),
        }
        scene.state.sinks[k] = s;
    }
}

/// One sink's removal in a step: its point, its candidates (`candidates`), those within
/// 2 h_j of it, the nearest, the volume Q dt, and the nearest's original volume (the
/// salinity window's reference).
struct Removal<'a> {
    pk: [f64; 2],
    cand: &'a [usize],
    support: &'a [usize],
    nearest: usize,
    dv: f64,
    vref: f64,
}

/// Squared distance of particle j from the sink at pk.
fn r2(pt: &Particles, pk: [f64; 2], j: usize) -> f64 {
    let (dx, dy) = (pt.x[j] - pk[0], pt.y[j] - pk[1]);
    dx * dx + dy * dy
}

/// The candidate nearest the sink at pk: the smallest id among those within `tie` of the
/// smallest squared distance (a sink on a symmetry line has exact ties, which round-off
/// would break at random); None without candidates.
fn nearest(pt: &Particles, cand: &[usize], pk: [f64; 2], tie: f64) -> Option<usize> {
    let best = cand
        .iter()
        .map(|&j| r2(pt, pk, j))
        .fold(f64::INFINITY, f64::min);
    cand.iter()
        .copied()
        .filter(|&j| r2(pt, pk, j) <= best + tie)
        .min_by_key(|&j| pt.id[j])
}

/// Deletes particle j, booking its whole volume.
fn delete(pt: &mut Particles, s: &mut SinkState, j: usize, vref: f64) {
    book(s, pt.vp[j], pt.c[j], vref);
    pt.kind[j] = DEAD;
    s.deleted += 1;
}

/// SPR: Q dt accumulates, and the nearest particle is deleted once it reaches its volume.
fn spr(pt: &mut Particles, s: &mut SinkState, at: &Removal) {
    let n = at.nearest;
    s.cycle += at.dv;
    if s.cycle >= pt.vp[n] {
        s.cycle -= pt.vp[n];
        delete(pt, s, n, at.vref);
    }
}

/// MRPR_K / MRPR_E: the particles within 2h lose Q dt (by kernel weight, or evenly); once
/// the accumulated Q dt reaches the nearest's original volume, it is deleted and the other
/// candidates get their volume back.
fn mrpr(pt: &mut Particles, s: &mut SinkState, at: &Removal, kernel: Kernel, method: SinkMethod) {
    let (support, n, dv, vref) = (at.support, at.nearest, at.dv, at.vref);
    let kw = |r: f64, h: f64| kernel.w(r, h);
    let wsum: f64 = support
        .iter()
        .map(|&j| kw(r2(pt, at.pk, j).sqrt(), pt.h[j]))
        .sum();
    for &j in support {
        let f = if method == SinkMethod::MrprK {
            kw(r2(pt, at.pk, j).sqrt(), pt.h[j]) / wsum
        } else {
            1.0 / support.len() as f64
        };
        let take = (dv * f).min(pt.vp[j] * (1.0 - CMR_RESIDUAL));
        reduce(pt, s, j, take, vref);
    }
    s.cycle += dv;
    if s.cycle >= pt.vp0[n] {
        s.cycle -= pt.vp0[n];
        delete(pt, s, n, vref);
        for &j in at.cand {
            if j != n && pt.vp[j] < pt.vp0[j] {
                let back = pt.vp[j] - pt.vp0[j];
                reduce(pt, s, j, back, vref);
            }
        }
    }
}

/// CMR: the particles within 2h lose, evenly, the volume still owed, and the spent ones
/// are deleted.
fn cmr(pt: &mut Particles, s: &mut SinkState, at: &Removal) {
    let (support, vref) = (at.support, at.vref);
    let owed = s.int_q - s.extracted;
    if owed > 0.0 && !support.is_empty() {
        let each = owed / support.len() as f64;
        for &j in support {
            let take = each.min(pt.vp[j]);
            reduce(pt, s, j, take, vref);
        }
    }
    // delete the spent particles, but no more in one step than keeps the
    // extraction within CMR_OVERSHOOT of a particle ahead of the integral (the
    // even split empties particles together; the rest go in later steps)
    for &j in support {
        if pt.vp[j] < CMR_RESIDUAL * pt.vp0[j]
            && s.extracted + pt.vp[j] - s.int_q <= CMR_OVERSHOOT * pt.vp0[j]
        {
            delete(pt, s, j, vref);
        }
    }
}

/// Takes volume v from particle j (gives it back when v < 0); its mass follows.
fn reduce(pt: &mut Particles, s: &mut SinkState, j: usize, v: f64, vref: f64) {
    pt.vp[j] -= v;
    pt.m[j] = pt.rho[j] * pt.vp[j];
    book(s, v, pt.c[j], vref);
}
