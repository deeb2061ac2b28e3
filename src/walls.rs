//! The mirror images of the walls (shared by both paths' neighbour searches and the list
//! sizing; shaders/common/walls.wgsl has the GPU's twin).
//!
//! Ghosts are not stored. For particle i near a wall, the ghost of a neighbour j is the
//! mirror image M(x_j); since M is an isometry, the ghosts within reach of i are the real
//! particles within reach of M(x_i), found in the same grid. A ghost carries j's m, rho, p,
//! C, eps and h. Its velocity: in the divergence always free-slip (normal component
//! reversed, docs/method.md), in the viscous term as the wall says (no-slip: both components
//! reversed). Corner ghosts are mirrors of wall ghosts (u -> -u between free-slip walls).

use crate::case::WallKind;
use crate::scene::{Params, BOTTOM, LEFT, RIGHT, TOP};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Image {
    /// Mirror x across x = xw.
    pub flip_x: bool,
    pub xw: f64,
    /// Mirror y across y = yw.
    pub flip_y: bool,
    pub yw: f64,
    /// Signs applied to the ghost's velocity components in the viscous term. A no-slip
    /// wall reverses both, a free-slip wall the normal one; a corner ghost is the mirror of
    /// a wall ghost across the other wall, so its signs are the product of the two walls'.
    pub visc_sign: [f64; 2],
    /// Mirrored across a sea face of ghosts (`Params::sea_wall`): the ghost carries the
    /// sea's pressure and its particle's velocity unmirrored, so that the face does not
    /// stop the flow through it.
    pub sea: bool,
}

impl Image {
    pub const IDENTITY: Image = Image {
        flip_x: false,
        xw: 0.0,
        flip_y: false,
        yw: 0.0,
        visc_sign: [1.0, 1.0],
        sea: false,
    };

    #[inline]
    pub fn is_identity(&self) -> bool {
        !self.flip_x && !self.flip_y
    }

    #[inline]
    pub fn point(&self, x: f64, y: f64) -> (f64, f64) {
        (
            if self.flip_x { 2.0 * self.xw - x } else { x },
            if self.flip_y { 2.0 * self.yw - y } else { y },
        )
    }

    /// Ghost velocity in the divergence (free-slip mirror).
    #[inline]
    pub fn vel_free(&self, ux: f64, uy: f64) -> (f64, f64) {
        (
            if self.flip_x && !self.sea { -ux } else { ux },
            if self.flip_y { -uy } else { uy },
        )
    }

    /// Ghost velocity in the viscous term.
    #[inline]
    pub fn vel_visc(&self, ux: f64, uy: f64) -> (f64, f64) {
        (self.visc_sign[0] * ux, self.visc_sign[1] * uy)
    }
}

fn sign_x(w: WallKind) -> [f64; 2] {
    if w == WallKind::NoSlip {
        [-1.0, -1.0]
    } else {
        [-1.0, 1.0]
    }
}

fn sign_y(w: WallKind) -> [f64; 2] {
    if w == WallKind::NoSlip {
        [-1.0, -1.0]
    } else {
        [1.0, -1.0]
    }
}

/// A side wall (LEFT or RIGHT) at x = xw: its x, its ghosts' viscous signs, and whether it
/// is a sea face of ghosts (whose ghosts keep their particle's velocity).
fn side_wall(p: &Params, side: usize, xw: f64) -> (f64, [f64; 2], bool) {
    if p.sea_wall.is_some_and(|s| s.side == side) {
        (xw, [1.0; 2], true)
    } else {
        (xw, sign_x(p.walls[side]), false)
    }
}

/// The images to visit for a particle at (x, y): the identity first, then one per wall
/// within `reach`, then the corners. Returns the count used in `out`.
#[inline]
pub fn images(p: &Params, x: f64, y: f64, reach: f64, out: &mut [Image; 9]) -> usize {
    out[0] = Image::IDENTITY;
    let mut n = 1;
    let w = &p.walls;
    let mut xs: [(f64, [f64; 2], bool); 2] = [(0.0, [1.0; 2], false); 2];
    let mut nx = 0;
    let mut ys: [(f64, [f64; 2]); 2] = [(0.0, [1.0; 2]); 2];
    let mut ny = 0;
    if w[LEFT] != WallKind::Open && x - p.domain_min[0] < reach {
        xs[nx] = side_wall(p, LEFT, p.domain_min[0]);
        nx += 1;
    }
    if w[RIGHT] != WallKind::Open && p.domain_max[0] - x < reach {
        xs[nx] = side_wall(p, RIGHT, p.domain_max[0]);
        nx += 1;
    }
    if w[BOTTOM] != WallKind::Open && y - p.domain_min[1] < reach {
        ys[ny] = (p.domain_min[1], sign_y(w[BOTTOM]));
        ny += 1;
    }
    if w[TOP] != WallKind::Open && p.domain_max[1] - y < reach {
        ys[ny] = (p.domain_max[1], sign_y(w[TOP]));
        ny += 1;
    }
    for &(xw, sg, sea) in &xs[..nx] {
        out[n] = Image {
            flip_x: true,
            xw,
            flip_y: false,
            yw: 0.0,
            visc_sign: sg,
            sea,
        };
        n += 1;
    }
    for &(yw, sg) in &ys[..ny] {
        out[n] = Image {
            flip_x: false,
            xw: 0.0,
            flip_y: true,
            yw,
            visc_sign: sg,
            sea: false,
        };
        n += 1;
    }
    for &(xw, sx, sea) in &xs[..nx] {
        for &(yw, sy) in &ys[..ny] {
            out[n] = Image {
                flip_x: true,
                xw,
                flip_y: true,
                yw,
                visc_sign: [sx[0] * sy[0], sx[1] * sy[1]],
                sea,
            };
            n += 1;
        }
    }
    n
}
