//! Inflow refill and deletion zones, after the correction.
//!
//! An inflow particle that has crossed its zone's face becomes a fluid particle, and a new
//! inflow particle enters exactly one zone thickness behind it, so the zone's lattice is
//! kept. A staggered zone's lanes cross at their own depth past the face (a fraction of a
//! row, `InflowZone::conversion_depth`), so that its particles do not convert a whole row
//! at once. Fluid particles above a deletion zone's level inside its x-range, and those that
//! have left the domain through an open side, are removed (marked dead; the next sort
//! drops them). Both keep f64 budgets of the fluid volume.

pub use crate::probe::internal_head;
use crate::probe::probe_head;
use crate::scene::{Scene, BOTTOM, DEAD, FLUID, INFLOW, LEFT, RIGHT, TOP};

/// Sets the speed of each head-dependent zone from the current heads (before the step).
/// Zones that share their probes (the Werner tank's four) read them once.
pub fn heads(scene: &mut Scene) {
    let mut read: Vec<(Vec<[f64; 2]>, f64)> = Vec::new();
    for k in 0..scene.zones.len() {
        let Some(hd) = scene.zones[k].head.clone() else {
            continue;
        };
        let raw = match read.iter().find(|(p, _)| *p == hd.probes) {
            Some(&(_, h)) => h,
            None => {
                let h = probe_head(scene, &hd.probes);
                read.push((hd.probes.clone(), h));
                h
            }
        };
        let q = hd.speed(scene.zones[k].head_offset + raw);
        let z = &mut scene.zones[k];
        z.v = [z.n[0] * q, z.n[1] * q];
    }
}

/// At the step's start: which deletion zones may remove particles at its end (all but
/// those holding their volume that hold no more than it, `hold_volume`).
pub fn open_deletions(scene: &mut Scene) {
    let open: Vec<bool> = (0..scene.deletions.len())
        .map(|k| match scene.state.deletion_hold[k] {
            Some((v0, slack)) => scene.volume_in(scene.deletions[k].x_range_m) > v0 + slack,
            None => true,
        })
        .collect();
    scene.state.deletion_open = open;
}

pub fn run(scene: &mut Scene, _dt: f64) {
    let g_abs = scene.params.g_abs;
    let n = scene.particles.len();
    for i in 0..n {
        let pt = &mut scene.particles;
        if pt.kind[i] == INFLOW {
            let z = &scene.zones[pt.zone[i] as usize];
            let at = [pt.x[i], pt.y[i]];
            if z.past(at) > z.conversion_depth(at) {
                pt.kind[i] = FLUID;
                // a flux-matched zone's particle leaves the column's density behind
                pt.set_density_keep_volume(i, z.rho);
                scene.state.converted_count += 1;
                scene.state.inflow_volume += pt.vp[i];
                let (nx, ny) = (
                    pt.x[i] - z.n[0] * z.thickness,
                    pt.y[i] - z.n[1] * z.thickness,
                );
                let p = z.pressure_at(ny, g_abs, scene.state.zone_levels[pt.zone[i] as usize]);
                let zone = pt.zone[i];
                let (v, c, rho, vp) = (z.v, z.salinity, z.rho, z.vp);
                pt.push(nx, ny, v, p, c, rho, vp, INFLOW, zone, scene.state.next_id);
                scene.state.next_id += 1;
                pt.take_medium(pt.len() - 1, &scene.materials);
            }
        }
    }
    for i in 0..n {
        let pt = &mut scene.particles;
        if pt.kind[i] == INFLOW {
            // a flux-matched zone's pressure follows its fluid (`flux_zone::levels`)
            let k = pt.zone[i] as usize;
            if !scene.zones[k].flux_matched() {
                pt.p[i] = scene.zones[k].pressure_at(pt.y[i], g_abs, scene.state.zone_levels[k]);
            }
            continue;
        }
        if pt.kind[i] != FLUID {
            continue;
        }
        let (x, y) = (pt.x[i], pt.y[i]);
        let prm = &scene.params;
        use crate::case::WallKind::Open;
        let out_open = (prm.walls[LEFT] == Open && x < prm.domain_min[0])
            || (prm.walls[RIGHT] == Open && x > prm.domain_max[0])
            || (prm.walls[BOTTOM] == Open && y < prm.domain_min[1])
            || (prm.walls[TOP] == Open && y > prm.domain_max[1]);
        if out_open
            || scene
                .deletions
                .iter()
                .zip(&scene.state.deletion_open)
                .any(|(d, &open)| {
                    open && x >= d.x_range_m[0] && x <= d.x_range_m[1] && y > d.above_y_m
                })
        {
            pt.kind[i] = DEAD;
            scene.state.deleted_volume += pt.vp[i];
            scene.state.deleted_count += 1;
        }
    }
}
