//! The flux-matched inflow zones (`pressure: flux_matched`; docs/method.md, "Inflow
//! zones"): before each step, each such zone's level moves toward the one at which the
//! fluid downstream carries the zone's Darcy velocity, and the zone's particles take the
//! pressure of the water column just downstream of the face under that level.
//!
//! The column: a uniform flux across the face means the same head drop at every height, so
//! the zone's pressure must rise with depth as the fluid's beside it does, by the density
//! of the water there. The zone's particles also take that density (their volume kept)
//! while they are in the zone, so that their wall ghosts continue the column's pressure
//! and not their own water's (at the floor a fresh particle's ghost under a salt column
//! read 12 Pa low and drew the corner's fluid into the zone); they take the zone's water's
//! density back as they cross the face (`zones::run`). A zone of fresh water held fresh-hydrostatic beside salt water
//! drives a density-driven exchange through the face at the start of Henry's problem
//! (the zone lies 245 Pa under the salt at the floor: a Darcy velocity of 5e-3 m/s, 75
//! times the inflow's).

use crate::case::InflowPressure;
use crate::scene::{InflowZone, Scene, FLUID, INFLOW};

/// Moves each flux-matched zone's level and sets its particles' pressures. The level
/// moves by dt / response_s times (q - q_f) reach / K, with q the zone's Darcy velocity
/// and q_f the mean Darcy velocity along n of the fluid particles within their 2h
/// downstream of the face (over its length). An aquifer of conductivity K carries about
/// K dH / reach more per metre dH of level, so the level closes the shortfall in about
/// response_s; a resistance off by a factor only slows or hastens that. A zone with no
/// fluid downstream keeps its level. Before the step, with the last step's dt.
pub fn levels(scene: &mut Scene) {
    let dt = scene.state.last_dt;
    let g_abs = scene.params.g_abs;
    for k in 0..scene.zones.len() {
        let z = &scene.zones[k];
        let InflowPressure::FluxMatched { response_s, .. } = z.pressure else {
            continue;
        };
        let band = Band::read(scene, z);
        if band.count > 0 {
            let shortfall = z.v[0] * z.n[0] + z.v[1] * z.n[1] - band.q_sum / band.count as f64;
            scene.state.zone_levels[k] += dt / response_s * shortfall * z.reach / z.conductivity;
        }
        let level = scene.state.zone_levels[k];
        let pt = &mut scene.particles;
        for i in 0..pt.len() {
            if pt.kind[i] == INFLOW && pt.zone[i] as usize == k {
                pt.p[i] = band.pressure(pt.y[i], level, g_abs);
                pt.set_density_keep_volume(i, band.density_at(pt.y[i]));
            }
        }
    }
}

/// The fluid within 2h downstream of a zone's face: its summed normal Darcy velocity, its
/// particles, and its density in height bins of a lattice spacing (the zone's density
/// where a bin holds none).
struct Band {
    q_sum: f64,
    count: usize,
    y0: f64,
    bin: f64,
    rho: Vec<f64>,
    rho_zone: f64,
}

impl Band {
    fn read(scene: &Scene, z: &InflowZone) -> Band {
        let pt = &scene.particles;
        let (y0, y1) = (scene.params.domain_min[1], scene.params.domain_max[1]);
        let bin = z.thickness / z.rows as f64;
        let bins = ((y1 - y0) / bin).ceil().max(1.0) as usize;
        let (mut mass, mut n) = (vec![0.0; bins], vec![0usize; bins]);
        let (len, _) = z.face();
        let (mut q_sum, mut count) = (0.0, 0);
        for i in 0..pt.len() {
            if pt.kind[i] != FLUID {
                continue;
            }
            let past = z.past([pt.x[i], pt.y[i]]);
            let along = z.along([pt.x[i], pt.y[i]]);
            if past > 0.0 && past <= 2.0 * pt.h[i] && (0.0..=len).contains(&along) {
                q_sum += pt.ux[i] * z.n[0] + pt.uy[i] * z.n[1];
                count += 1;
                let b = (((pt.y[i] - y0) / bin).floor().max(0.0) as usize).min(bins - 1);
                mass[b] += pt.rho[i];
                n[b] += 1;
            }
        }
        let rho = (0..bins)
            .map(|b| match n[b] {
                0 => z.rho,
                c => mass[b] / c as f64,
            })
            .collect();
        Band {
            q_sum,
            count,
            y0,
            bin,
            rho,
            rho_zone: z.rho,
        }
    }

    /// The column's density at height y (the zone's above the domain's bins).
    fn density_at(&self, y: f64) -> f64 {
        let b = ((y - self.y0) / self.bin).floor();
        if b < 0.0 || b >= self.rho.len() as f64 {
            return self.rho_zone;
        }
        self.rho[b as usize]
    }

    /// The pressure at height y under a column from `level`: g times the integral from y
    /// to the level of the bins' density (the zone's above the domain's bins), not below 0.
    fn pressure(&self, y: f64, level: f64, g_abs: f64) -> f64 {
        if y >= level {
            return 0.0;
        }
        let top = self.y0 + self.bin * self.rho.len() as f64;
        let mut p = self.rho_zone * (level - top.max(y)).max(0.0);
        for (b, &r) in self.rho.iter().enumerate() {
            let lo = (self.y0 + b as f64 * self.bin).max(y);
            let hi = (self.y0 + (b + 1) as f64 * self.bin).min(level);
            if hi > lo {
                p += r * (hi - lo);
            }
        }
        g_abs * p.max(0.0)
    }
}
