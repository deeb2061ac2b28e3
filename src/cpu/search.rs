//! The neighbour search over the grid: the positions a stage takes its sums at, one
//! neighbour (a real particle or a wall's ghost), and the visit of all of a particle's.

use super::grid::Grid;
use super::walls::{images, Image};
use crate::scene::Params;

/// Positions at which a stage takes its sums.
#[derive(Clone, Copy)]
pub struct At<'a> {
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub h: &'a [f64],
    /// At predicted positions: the drag factors s and dt^2. Ghosts are then mirrored in the
    /// frame that falls with the predictor's gravity displacement dt^2 s_j g, so water at
    /// rest keeps its lattice against the wall at x* (a plain mirror of x* would bring each
    /// ghost 2 dt^2 g closer and read the wall rows as compressed: a kernel sum of 1.017
    /// and a 2e-2 m/s kick on the first step at dt = 3e-3 s).
    pub fall: Option<(&'a [f64], f64)>,
    /// Each particle's factor on gravity under a hydrostatic reference
    /// (`scene::Reference::g_scale`); None: 1.
    pub g_scale: Option<&'a [f64]>,
}

/// One neighbour of particle i.
#[derive(Clone, Copy)]
pub struct Nb<'a> {
    pub j: usize,
    pub img: &'a Image,
    /// x_i - x_j' (x_j' the ghost position for a ghost).
    pub dx: f64,
    pub dy: f64,
    pub r: f64,
    pub hij: f64,
    /// g . (x_j' - x_j): a ghost's pressure is p_j + rho_j times this (hydrostatic
    /// continuation through the wall); 0 for a real neighbour.
    pub g_offset: f64,
    /// A ghost across a sea face of ghosts: its pressure against the reference is 0 (the
    /// reference is the sea's).
    pub sea: bool,
}

/// Gravity g times a particle's factor under a hydrostatic reference (`At::g_scale`), or g
/// itself where there is none.
#[inline]
pub fn scaled_gravity(g: [f64; 2], k: Option<f64>) -> [f64; 2] {
    match k {
        Some(k) => [k * g[0], k * g[1]],
        None => g,
    }
}

/// The pair of particle i with neighbour j seen through `img` (the identity or a wall's
/// mirror) at the positions `at`, if it lies within 2 h_ij and r > 0.
#[inline]
pub fn pair<'a>(params: &Params, at: At, i: usize, j: usize, img: &'a Image) -> Option<Nb<'a>> {
    let (xs, ys, hs) = (at.x, at.y, at.h);
    // under a hydrostatic reference a ghost continues j's pressure against it, with the
    // gravity j's predictor took
    let g = scaled_gravity(params.gravity, at.g_scale.map(|k| k[j]));
    let mut sea = false;
    let (xj, yj, g_offset) = if img.is_identity() {
        (xs[j], ys[j], 0.0)
    } else {
        let (fx, fy) = match at.fall {
            Some((s, dt2)) => (dt2 * s[j] * g[0], dt2 * s[j] * g[1]),
            None => (0.0, 0.0),
        };
        let (bx, by) = (xs[j] - fx, ys[j] - fy);
        let (mx, my) = img.point(bx, by);
        // the hydrostatic continuation of the ghost's pressure. Of the pressure itself it
        // is never below its particle's own: a ghost above a closed top would otherwise
        // carry a pressure under the top row's, and the top rows' pairs with it a tension
        // that let the columns of a confined box slide
        // (docs/notebook/2026-12-22-confined-box.md). Against a hydrostatic reference it
        // is p' continued with the particle's scaled gravity, g (1 - rho_ref / rho_j),
        // unfloored: p' has no tension, and water lighter than the reference has p'
        // falling with depth, so the floor's ghosts lie under their particles' p'.
        // Floored, a fresh particle on Henry's floor read its ghost (rho_s - rho_f) g 2d
        // (12 Pa at 5 cm spacing) too high, the fresh floor stood 8-10 Pa over the
        // reference's solution for the same salinity, and the salt water's return along
        // the floor ran at 0.6-0.7 of it.
        let off = g[0] * (mx - bx) + g[1] * (my - by);
        let off = if params.reference.is_some() {
            off
        } else {
            off.max(0.0)
        };
        // a sea ghost carries the sea's hydrostatic pressure, which is the reference's:
        // 0 against it at any height (above a closed top too, continued as the reference
        // is)
        sea = img.sea && params.reference.is_some();
        (mx + fx, my + fy, off)
    };
    let (dx, dy) = (xs[i] - xj, ys[i] - yj);
    let hij = 0.5 * (hs[i] + hs[j]);
    let r2 = dx * dx + dy * dy;
    if r2 >= 4.0 * hij * hij {
        return None;
    }
    let r = r2.sqrt();
    // a ghost or a neighbour exactly on top of i has no direction: skip it
    if r < 1e-9 * hij {
        return None;
    }
    Some(Nb {
        j,
        img,
        dx,
        dy,
        r,
        hij,
        g_offset,
        sea,
    })
}

/// Visits every neighbour j of particle i (real particles and wall ghosts) within 2 h_ij
/// (r > 0), at the positions `at`.
#[inline]
pub fn for_neighbours(params: &Params, grid: &Grid, i: usize, at: At, mut f: impl FnMut(Nb)) {
    let (xi, yi, hi) = (at.x[i], at.y[i], at.h[i]);
    let reach = hi + params.h_max;
    let mut imgs = [Image::IDENTITY; 9];
    let n = images(params, xi, yi, reach, &mut imgs);
    for img in &imgs[..n] {
        let (qx, qy) = img.point(xi, yi);
        let ident = img.is_identity();
        grid.for_block(qx, qy, |range| {
            for j in range {
                if ident && j == i {
                    continue;
                }
                if let Some(nb) = pair(params, at, i, j, img) {
                    f(nb);
                }
            }
        });
    }
}
