//! The columns of diagnostics.csv, group by group, each group's names beside its values so
//! that the header and the row stay in step: the volumes and budgets, the sinks, the sea,
//! the drawdown, then one or two per requested diagnostic.

use super::{
    fluid_near, interface_depth, isochlor, particles_outside, pressure_at, salt_particle_top,
    salt_top, sink_spacing, water_table,
};
use crate::case::Diagnostic;
use crate::scene::{Scene, FLUID};

/// Column names, in order: the fixed ones, then one or two per requested diagnostic.
pub fn header(scene: &Scene) -> Vec<String> {
    let mut h: Vec<String> = BUDGET.iter().map(|s| s.to_string()).collect();
    if gain_cap_on(scene) {
        h.push("gain_capped".into());
    }
    for k in 0..scene.state.sinks.len() {
        let p = sink_prefix(scene, k);
        h.extend(SINK.iter().map(|c| format!("{p}_{c}")));
    }
    if scene.sea_boundary.is_some() {
        h.extend(SEA.iter().map(|c| c.to_string()));
    }
    // after the sea's, as the row has them
    if has_drawdown(scene) {
        h.push("drawdown_m".into());
    }
    for k in flux_matched(scene) {
        h.push(format!("inflow{k}_level_m"));
    }
    for (k, d) in scene.diagnostics.iter().enumerate() {
        h.extend(diagnostic_header(k, d));
    }
    h
}

/// One row of diagnostics.csv: the values of `header`'s columns, in its order.
pub fn row(scene: &Scene) -> Vec<f64> {
    let mut r = budget_row(scene).to_vec();
    if gain_cap_on(scene) {
        r.push(scene.state.gain_capped as f64);
    }
    for k in 0..scene.state.sinks.len() {
        r.extend(sink_row(scene, k));
    }
    if scene.sea_boundary.is_some() {
        r.extend(sea_row(scene));
    }
    if let Some(dd) = drawdown(scene) {
        r.push(dd);
    }
    for k in flux_matched(scene) {
        r.push(scene.state.zone_levels[k]);
    }
    for d in &scene.diagnostics {
        r.extend(diagnostic_row(scene, d));
    }
    r
}

/// The fixed columns: the time, the particles, the volumes and their balance.
const BUDGET: [&str; 11] = [
    "time_s",
    "step",
    "particles",
    "max_speed_m_s",
    "fluid_volume_m2",
    "inflow_volume_m2",
    "deleted_volume_m2",
    "volume_balance_error_m2",
    "particles_outside",
    "dt_s",
    "salt_volume_m2",
];

/// The values of `BUDGET`: the balance error is the fluid volume less the initial volume
/// plus the inflow less the deleted and the extracted.
fn budget_row(scene: &Scene) -> [f64; 11] {
    let s = &scene.state;
    let vol = scene.fluid_volume();
    [
        s.time,
        s.step as f64,
        scene.fluid_count() as f64,
        crate::probe::max_speed(scene),
        vol,
        s.inflow_volume,
        s.deleted_volume,
        vol - (s.initial_volume + s.inflow_volume - s.deleted_volume - scene.extracted_volume()),
        particles_outside(scene) as f64,
        s.last_dt,
        scene.salt_volume(),
    ]
}

/// Whether the scene has the column `gain_capped`: porous media, and the repulsion's gain
/// cap on.
fn gain_cap_on(scene: &Scene) -> bool {
    scene.params.has_porous && scene.params.rep_stab > 0.0
}

/// The columns of each sink, after its prefix (`sink_prefix`).
const SINK: [&str; 8] = [
    "rate_m2_s",
    "integral_q_m2",
    "extracted_m2",
    "salt_m2",
    "salinity",
    "deleted",
    "min_spacing",
    "mean_spacing",
];

/// Column prefix of sink k: `sink_<name>`, or `sink<k>` when it has no name.
pub fn sink_prefix(scene: &Scene, k: usize) -> String {
    match scene.sink_specs[k].name.as_str() {
        "" => format!("sink{k}"),
        n => format!("sink_{n}"),
    }
}

/// The values of `SINK` for sink k: its budget (a salinity not yet measured, negative,
/// reads NaN) and the clumping at its point (`sink_spacing`).
fn sink_row(scene: &Scene, k: usize) -> [f64; 8] {
    let s = &scene.state.sinks[k];
    let salinity = if s.salinity < 0.0 {
        f64::NAN
    } else {
        s.salinity
    };
    let (lo, mean) = sink_spacing(scene, scene.sink_specs[k].point);
    [
        s.rate,
        s.int_q,
        s.extracted,
        s.salt,
        salinity,
        s.deleted as f64,
        lo,
        mean,
    ]
}

/// The sea's columns, where the scene has a sea boundary.
const SEA: [&str; 7] = [
    "sea_out_integral_m2",
    "sea_deleted_m2",
    "sea_in_integral_m2",
    "sea_inserted_m2",
    "sea_held_m2",
    "sea_salt_in_m2",
    "sea_salt_out_m2",
];

/// The values of `SEA`: the sea's exchange budget.
fn sea_row(scene: &Scene) -> [f64; 7] {
    let s = &scene.state.sea;
    [
        s.int_out, s.deleted, s.int_in, s.inserted, s.held, s.salt_in, s.salt_out,
    ]
}

/// Whether the scene has the column `drawdown_m`: a head-dependent inflow zone.
fn has_drawdown(scene: &Scene) -> bool {
    scene.zones.iter().any(|z| z.head.is_some())
}

/// The inflow zones whose level follows their flux, each with a column of its level now.
fn flux_matched(scene: &Scene) -> Vec<usize> {
    (0..scene.zones.len())
        .filter(|&k| scene.zones[k].flux_matched())
        .collect()
}

/// H_b - H_t of the first head-dependent zone (None where there is none).
fn drawdown(scene: &Scene) -> Option<f64> {
    let z = scene.zones.iter().find(|z| z.head.is_some())?;
    let hd = z.head.as_ref().expect("found");
    Some(hd.boundary_head_m - crate::probe::internal_head(scene, hd, z.head_offset))
}

/// The columns of the k-th requested diagnostic d: one, or two for the lens depth, the
/// apex height and the mean velocity.
fn diagnostic_header(k: usize, d: &Diagnostic) -> Vec<String> {
    match d {
        Diagnostic::WaterTable { x_m } => vec![format!("water_table_m_x{x_m}")],
        Diagnostic::PressureAt { point } => {
            vec![format!("pressure_pa_{}_{}", point[0], point[1])]
        }
        Diagnostic::Head { point } => vec![format!("head_m_{}_{}", point[0], point[1])],
        Diagnostic::SaltMaxX { y_m } => vec![format!("salt_max_x_m_y{y_m}")],
        Diagnostic::SaltMinX { y_m } => vec![format!("salt_min_x_m_y{y_m}")],
        Diagnostic::FreshMinX { y_m } => vec![format!("fresh_min_x_m_y{y_m}")],
        Diagnostic::InterfaceDepth { x_m, .. } => vec![format!("interface_depth_m_x{x_m}")],
        Diagnostic::LensDepth { .. } => vec!["lens_depth_m".into(), "lens_depth_max_m".into()],
        Diagnostic::ApexHeight { .. } => {
            vec!["apex_height_m".into(), "apex_particle_m".into()]
        }
        Diagnostic::MeanVelocity { .. } => {
            vec![format!("mean_u_m_s_{k}"), format!("mean_v_m_s_{k}")]
        }
        Diagnostic::Isochlor { y_m, level, .. } => {
            vec![format!("isochlor_x_m_c{level}_y{y_m}")]
        }
        Diagnostic::SeaFaceHead => vec!["sea_face_head_m".into()],
    }
}

/// The values of `diagnostic_header`'s columns for d.
fn diagnostic_row(scene: &Scene, d: &Diagnostic) -> Vec<f64> {
    match *d {
        Diagnostic::WaterTable { x_m } => vec![water_table(scene, x_m)],
        Diagnostic::PressureAt { point } => vec![pressure_at(scene, point)],
        Diagnostic::SaltMaxX { y_m } => vec![extreme_x(scene, y_m, true, f64::max)],
        Diagnostic::SaltMinX { y_m } => vec![extreme_x(scene, y_m, true, f64::min)],
        Diagnostic::FreshMinX { y_m } => vec![extreme_x(scene, y_m, false, f64::min)],
        Diagnostic::InterfaceDepth { x_m, sea_level_m } => {
            vec![interface_depth(scene, x_m, sea_level_m)]
        }
        Diagnostic::LensDepth {
            sea_level_m,
            x_range_m,
        } => lens_depth(scene, sea_level_m, x_range_m).to_vec(),
        Diagnostic::ApexHeight { x_m, initial_m } => vec![
            salt_top(scene, x_m) - initial_m,
            salt_particle_top(scene, x_m) - initial_m,
        ],
        Diagnostic::Head { point } => vec![head(scene, point)],
        Diagnostic::MeanVelocity { min, max } => mean_velocity(scene, min, max).to_vec(),
        Diagnostic::Isochlor { y_m, level, from } => vec![isochlor(scene, y_m, level, from)],
        Diagnostic::SeaFaceHead => vec![crate::diagnostics::sea_face_head(scene)],
    }
}

/// The largest or smallest (`fold`) x of the salt (C >= 0.5, or fresh, C < 0.5, where `salt`
/// is false) fluid particles within one smoothing length of the height y (NaN where there
/// is none).
fn extreme_x(scene: &Scene, y: f64, salt: bool, fold: fn(f64, f64) -> f64) -> f64 {
    let pt = &scene.particles;
    let kind = |i: usize| if salt { pt.c[i] >= 0.5 } else { pt.c[i] < 0.5 };
    fluid_near(scene, |i| (pt.y[i] - y).abs() <= pt.h[i] && kind(i))
        .map(|i| pt.x[i])
        .fold(f64::NAN, fold)
}

/// The lens's depth: the interface depth at the end of the x range, and the largest over
/// the range sampled about every smoothing length.
fn lens_depth(scene: &Scene, sea_level_m: f64, x_range_m: [f64; 2]) -> [f64; 2] {
    let step = scene.params.h_factor * scene.params.dx;
    let n = ((x_range_m[1] - x_range_m[0]) / step).ceil().max(1.0) as usize;
    let max = (0..=n)
        .map(|k| {
            let x = x_range_m[0] + (x_range_m[1] - x_range_m[0]) * k as f64 / n as f64;
            interface_depth(scene, x, sea_level_m)
        })
        .fold(f64::NAN, f64::max);
    [interface_depth(scene, x_range_m[1], sea_level_m), max]
}

/// The fresh-water head at a point: its height plus its pressure over rho_fresh g.
fn head(scene: &Scene, point: [f64; 2]) -> f64 {
    point[1] + pressure_at(scene, point) / (scene.params.rho_fresh * scene.params.g_abs)
}

/// The mean velocity (u, v) of the fluid particles in the box [min, max] (0 where there is
/// none).
fn mean_velocity(scene: &Scene, min: [f64; 2], max: [f64; 2]) -> [f64; 2] {
    let pt = &scene.particles;
    let (mut su, mut sv, mut n) = (0.0, 0.0, 0usize);
    for i in 0..pt.len() {
        if pt.kind[i] == FLUID
            && pt.x[i] >= min[0]
            && pt.x[i] <= max[0]
            && pt.y[i] >= min[1]
            && pt.y[i] <= max[1]
        {
            su += pt.ux[i];
            sv += pt.uy[i];
            n += 1;
        }
    }
    let n = n.max(1) as f64;
    [su / n, sv / n]
}
