//! Walls on the CPU path: the mirrored ghost images (`crate::walls`) and the Lennard-Jones
//! force of the virtual particles.
//!
//! Virtual particles sit on each wall at spacing dx/2 and only repel (eq 14); they take no
//! part in the SPH sums. Their positions are known in closed form, so they are not stored
//! either.

use crate::case::WallKind;
use crate::scene::{Params, BOTTOM, LEFT, RIGHT, TOP};
pub use crate::walls::{images, Image};

/// Lennard-Jones acceleration (eq 14, c1 = 4, c2 = 2) on a particle at (x, y) from the
/// virtual particles of every closed wall, with strength v_l (m^2/s^2).
pub fn lennard_jones(p: &Params, x: f64, y: f64, v_l: f64) -> (f64, f64) {
    let rc = p.r_c;
    let s = p.wall_spacing;
    let (mut fx, mut fy) = (0.0, 0.0);
    let mut add = |dx: f64, dy: f64| {
        let r2 = dx * dx + dy * dy;
        if r2 > 0.0 && r2 <= rc * rc {
            let q2 = rc * rc / r2;
            let mag = v_l * (q2 * q2 - q2) / r2;
            fx += mag * dx;
            fy += mag * dy;
        }
    };
    let (x0, x1) = (p.domain_min[0], p.domain_max[0]);
    let (y0, y1) = (p.domain_min[1], p.domain_max[1]);
    let nxv = ((x1 - x0) / s).round() as i64;
    let nyv = ((y1 - y0) / s).round() as i64;
    // walls along x (bottom, top): virtual particles at x0 + k s, k = 0..=nxv
    for (wall, yw) in [(BOTTOM, y0), (TOP, y1)] {
        if p.walls[wall] == WallKind::Open || (y - yw).abs() > rc {
            continue;
        }
        let k0 = (((x - rc - x0) / s).floor() as i64).max(0);
        let k1 = (((x + rc - x0) / s).ceil() as i64).min(nxv);
        for k in k0..=k1 {
            add(x - (x0 + k as f64 * s), y - yw);
        }
    }
    for (wall, xw) in [(LEFT, x0), (RIGHT, x1)] {
        // a sea face of ghosts has no wall force: the water passes through it
        let sea = p.sea_wall.is_some_and(|s| s.side == wall);
        if sea || p.walls[wall] == WallKind::Open || (x - xw).abs() > rc {
            continue;
        }
        // corners belong to the bottom and top walls already, where those are closed
        let kb = if p.walls[BOTTOM] == WallKind::Open {
            0
        } else {
            1
        };
        let kt = if p.walls[TOP] == WallKind::Open {
            nyv
        } else {
            nyv - 1
        };
        let k0 = (((y - rc - y0) / s).floor() as i64).max(kb);
        let k1 = (((y + rc - y0) / s).ceil() as i64).min(kt);
        for k in k0..=k1 {
            add(x - xw, y - (y0 + k as f64 * s));
        }
    }
    (fx, fy)
}

/// The Lennard-Jones acceleration `a` on a particle whose intrinsic velocity after this
/// step's other forces would be `w` (and to which the wall adds the intrinsic velocity
/// `dt` a: dt is the step times the drag's factor), limited so that the wall leaves it moving away along
/// the force at most as fast as it approached (w reversed) plus sqrt(lj_floor) (the floor's
/// speed scale): the wall can stop or reverse a particle that runs into it, never launch
/// one. The force is stiff within r_c (it grows like r^-5), and explicit steps of open
/// water at speed (CFL 0.25 h / u) let a particle running into a corner get close enough
/// for one step to fling it at ten times the flow's speed; as V_L is the largest speed
/// squared, that fed on itself (a dam break blew up at its run-up). A force that only holds
/// a particle against what pushes it into the wall is never limited.
#[inline]
pub fn capped_wall_kick(p: &Params, a: (f64, f64), w: (f64, f64), dt: f64) -> (f64, f64) {
    let mag = a.0.hypot(a.1);
    if mag == 0.0 {
        return a;
    }
    // w along the force (away from the wall)
    let wn = (w.0 * a.0 + w.1 * a.1) / mag;
    let limit = ((-wn).max(0.0) + p.lj_floor.sqrt() - wn).max(0.0);
    if mag * dt <= limit {
        a
    } else {
        let k = limit / (mag * dt);
        (a.0 * k, a.1 * k)
    }
}
