//! The scene as the shaders' structs (crate::params): the GPU parameters, the particles,
//! and the tables of media, inflow and deletion zones, sinks and the sea boundary.

use crate::case::{Drag, FreeSurface, InflowPressure, TimeStep, WallKind};
use crate::grid::Grid;
use crate::limits::{static_limits, Depth};
use crate::params::{self, Deletion, Medium, Particle, Zone};
use crate::scene::Scene;

pub(super) fn to_gpu_sink(
    (s, spec): (&crate::scene::SinkState, &crate::case::Sink),
) -> params::Sink {
    use crate::case::SinkMethod;
    let split = |v: f64| {
        let hi = v as f32;
        [hi, (v - hi as f64) as f32]
    };
    params::Sink {
        pos: [spec.point[0] as f32, spec.point[1] as f32],
        rate: s.rate as f32,
        method: match spec.method {
            SinkMethod::Spr => 0,
            SinkMethod::MrprK => 1,
            SinkMethod::MrprE => 2,
            SinkMethod::Cmr => 3,
        },
        zeta: s.zeta as f32,
        cycle: s.cycle as f32,
        salinity: s.salinity as f32,
        deleted: s.deleted as u32,
        int_q: split(s.int_q),
        extracted: split(s.extracted),
        salt: split(s.salt),
        pad: [0.0; 2],
    }
}

pub(super) fn to_gpu(scene: &Scene, i: usize) -> Particle {
    let pt = &scene.particles;
    Particle {
        pos: [pt.x[i] as f32, pt.y[i] as f32],
        vel: [pt.ux[i] as f32, pt.uy[i] as f32],
        p: pt.p[i] as f32,
        c: pt.c[i] as f32,
        rho: pt.rho[i] as f32,
        m: pt.m[i] as f32,
        vp: pt.vp[i] as f32,
        eps: pt.eps[i] as f32,
        invk: pt.inv_kappa[i] as f32,
        h: pt.h[i] as f32,
        kind: pt.kind[i],
        zone: pt.zone[i],
        id: pt.id[i],
        vp0: pt.vp0[i] as f32,
        sea_acc: pt.sea_acc[i] as f32,
        h_list: 0.0,
    }
}

/// GPU parameters of a scene; `capacity` is the particle pool's size.
pub fn gpu_params(scene: &Scene, grid: &Grid, capacity: usize, vol_unit: f64) -> params::GpuParams {
    // (about 100 lines: one flat struct literal, a line for each of the shaders' parameters)
    let p = &scene.params;
    let wall = |w: WallKind| match w {
        WallKind::NoSlip => 0,
        WallKind::FreeSlip => 1,
        WallKind::Open => 2,
    };
    let (dt_fixed, factors) = match p.dt {
        TimeStep::FixedS(dt) => (dt as f32, crate::case::AdaptiveDt::default()),
        TimeStep::Adaptive(f) => (0.0, f),
    };
    // the depth-free limits, and the coefficients of those that scale with the depth
    let mut dt_static = factors.max_s;
    let (mut open_coef, mut porous_coef, mut lag_coef) = (0.0f64, f64::INFINITY, 0.0f64);
    let lag_width = crate::limits::open_width(p);
    for l in static_limits(p, &scene.materials, &factors, 1.0) {
        match l.depth {
            Depth::InvSqrt => open_coef = l.dt,
            Depth::Lag => lag_coef = crate::limits::open_lag_coef(p, &factors),
            Depth::Inv => porous_coef = porous_coef.min(l.dt),
            Depth::Free => dt_static = dt_static.min(l.dt),
        }
    }
    if !porous_coef.is_finite() {
        porous_coef = 0.0;
    }
    params::GpuParams {
        domain_min: [p.domain_min[0] as f32, p.domain_min[1] as f32],
        domain_max: [p.domain_max[0] as f32, p.domain_max[1] as f32],
        gravity: [p.gravity[0] as f32, p.gravity[1] as f32],
        grid_origin: [grid.origin[0] as f32, grid.origin[1] as f32],
        cell: grid.cell as f32,
        nx: grid.nx as u32,
        ny: grid.ny as u32,
        ncells: grid.cells() as u32,
        h_factor: p.h_factor as f32,
        dx: p.dx as f32,
        h_max: p.h_max as f32,
        g_abs: p.g_abs as f32,
        rho_f: p.rho_fresh as f32,
        rho_s: p.rho_salt as f32,
        mu_f: p.mu_fresh as f32,
        mu_s: p.mu_salt as f32,
        walls: [
            wall(p.walls[0]),
            wall(p.walls[1]),
            wall(p.walls[2]),
            wall(p.walls[3]),
        ],
        wall_spacing: p.wall_spacing as f32,
        r_c: p.r_c as f32,
        lj_floor: p.lj_floor as f32,
        sweeps: p.sweeps,
        drag_semi: (p.drag == Drag::SemiImplicit) as u32,
        fs_mode: match p.free_surface {
            FreeSurface::ThresholdFree => 0,
            FreeSurface::Threshold(_) => 1,
        },
        fs_threshold: match p.free_surface {
            FreeSurface::Threshold(t) => t as f32,
            FreeSurface::ThresholdFree => 0.0,
        },
        n_media: scene.materials.media.len() as u32,
        open_g_full_h2: scene.materials.open_g_full_h2 as f32,
        n_zones: scene.zones.len() as u32,
        n_deletions: scene.deletions.len() as u32,
        capacity: capacity as u32,
        dt_fixed,
        cfl: factors.cfl as f32,
        dt_static: dt_static as f32,
        open_coef: open_coef as f32,
        lag_coef: lag_coef as f32,
        lag_width: lag_width as f32,
        porous_coef: porous_coef as f32,
        water_depth0: p.water_depth as f32,
        vol_unit: vol_unit as f32,
        speed_limit: crate::limits::blowup_speed(p) as f32,
        has_salt: p.has_salt as u32,
        salt_paper_weight: (p.salt_weight == crate::case::SaltWeight::Paper) as u32,
        disp_harmonic: (p.dispersion_form == crate::case::DispersionForm::Harmonic) as u32,
        molecular_diffusion: p.molecular_diffusion as f32,
        open_disp_a: scene.materials.open_disp_ab[0] as f32,
        open_disp_b: scene.materials.open_disp_ab[1] as f32,
        disp_coef: (factors.dispersion * (p.h_factor * p.dx).powi(2) / p.disp_every as f64) as f32,
        disp_every: p.disp_every,
        disp_max: crate::limits::max_dispersivity(&scene.materials) as f32,
        grad_capped: p.repulsion_cap.is_finite() as u32,
        repulsion_cap: if p.repulsion_cap.is_finite() {
            p.repulsion_cap as f32
        } else {
            0.0
        },
        cap_porous_only: p.cap_porous_only as u32,
        n_sinks: scene.state.sinks.len() as u32,
        p_clamp: p.clamp_negative as u32,
        one: 1.0,
        shift_a: p.shifting as f32,
        kernel: p.kernel.gpu_id(),
        density_relaxation: p.density_relaxation as f32,
        rep_stab: p.rep_stab as f32,
        ..sea_params(scene)
    }
}

/// The sea boundary's part of the parameters (zero without one).
fn sea_params(scene: &Scene) -> params::GpuParams {
    let Some(sea) = scene.sea_boundary else {
        return params::GpuParams::default();
    };
    let (sx, sy, vp, columns) = crate::sea::insertion_lattice(scene, &sea);
    let side = match sea.side {
        crate::case::Side::Left => 1,
        crate::case::Side::Right => 2,
    };
    // a face of ghosts: the band's terms off (sea_side 0), the reference on
    let reference = scene.params.sea_wall.and(scene.params.reference);
    let face = if reference.is_some() { side } else { 0 };
    params::GpuParams {
        sea_side: if face == 0 { side } else { 0 },
        face,
        ref_on: reference.is_some() as u32,
        ref_rho: reference.map_or(0.0, |r| r.rho as f32),
        ref_level: reference.map_or(0.0, |r| r.level as f32),
        face_rows: crate::sea::face_rows(&scene.params, sy) as u32,
        sea_level: sea.level_m as f32,
        sea_salinity: sea.salinity as f32,
        sea_rho: scene.params.density(sea.salinity) as f32,
        sea_c: crate::sea::lattice_factor(scene, &sea) as f32,
        sea_lc: sea.exchange_length_spacings as f32,
        sea_band_h: sea.band_width_h as f32,
        sea_surface_ksum: crate::sea::SURFACE_KSUM as f32,
        sea_sx: sx as f32,
        sea_sy: sy as f32,
        sea_vp: vp as f32,
        sea_columns: columns as u32,
        ..Default::default()
    }
}

/// A sum hi + lo of two f32 for an f64.
fn split(v: f64) -> [f32; 2] {
    let hi = v as f32;
    [hi, (v - hi as f64) as f32]
}

pub(super) fn to_gpu_sea(s: &crate::scene::SeaBudget) -> params::SeaHead {
    params::SeaHead {
        int_out: split(s.int_out),
        int_in: split(s.int_in),
        deleted: split(s.deleted),
        inserted: split(s.inserted),
        held: split(s.held),
        held_salt: split(s.held_salt),
        salt_in: split(s.salt_in),
        salt_out: split(s.salt_out),
        ppe: [s.ppe_in as f32, s.ppe_out as f32],
        deleted_count: s.deleted_count as u32,
        inserted_count: s.inserted_count as u32,
    }
}

/// The media and their geometry as the shaders read them.
pub(super) struct MediaTables {
    pub(super) media: Vec<Medium>,
    /// The media's polygon vertices, then the inflow zones' head probes.
    pub(super) verts: Vec<[f32; 2]>,
    /// The media's ramp edges.
    pub(super) edges: Vec<[f32; 4]>,
    /// Where each inflow zone's head probes start in `verts`.
    pub(super) probe_at: Vec<u32>,
}

/// The media, their polygon vertices and ramp edges, and the inflow zones' head probes
/// after the vertices, with the index where each zone's probes start.
pub(super) fn media_tables(scene: &Scene) -> MediaTables {
    // media, polygon vertices and ramp edges
    let mut media = Vec::new();
    let mut verts: Vec<[f32; 2]> = Vec::new();
    let mut edges: Vec<[f32; 4]> = Vec::new();
    for m in &scene.materials.media {
        media.push(Medium {
            bbox: [
                m.bbox[0] as f32,
                m.bbox[1] as f32,
                m.bbox[2] as f32,
                m.bbox[3] as f32,
            ],
            eps: m.eps as f32,
            invk: m.inv_kappa as f32,
            ramp_width: m.ramp_width as f32,
            g_full_h2: m.g_full_h2 as f32,
            vert_start: verts.len() as u32,
            vert_count: m.polygon.len() as u32,
            edge_start: edges.len() as u32,
            edge_count: m.ramp_edges.len() as u32,
            disp_l: m.dispersivity[0] as f32,
            disp_t: m.dispersivity[1] as f32,
            disp_a: m.disp_ab[0] as f32,
            disp_b: m.disp_ab[1] as f32,
        });
        verts.extend(m.polygon.iter().map(|v| [v[0] as f32, v[1] as f32]));
        edges.extend(m.ramp_edges.iter().map(|e| {
            [
                e[0][0] as f32,
                e[0][1] as f32,
                e[1][0] as f32,
                e[1][1] as f32,
            ]
        }));
    }
    // head probes after the polygon vertices
    let mut probe_at = Vec::new();
    for z in &scene.zones {
        probe_at.push(verts.len() as u32);
        if let Some(hd) = &z.head {
            verts.extend(hd.probes.iter().map(|v| [v[0] as f32, v[1] as f32]));
        }
    }
    MediaTables {
        media,
        verts,
        edges,
        probe_at,
    }
}

/// The inflow zones as the shaders' structs; `probe_at` says where each one's head probes
/// start among the vertices.
pub(super) fn zone_table(scene: &Scene, probe_at: &[u32]) -> Vec<Zone> {
    scene
        .zones
        .iter()
        .zip(probe_at)
        .enumerate()
        .map(|(k, (z, &probe_start))| {
            let (len, t) = z.face();
            Zone {
                head_coef: z
                    .head
                    .as_ref()
                    .map(|hd| (hd.conductance_m2_s / (hd.length_m * hd.thickness_m)) as f32)
                    .unwrap_or(0.0),
                head_b: z
                    .head
                    .as_ref()
                    .map(|hd| hd.boundary_head_m as f32)
                    .unwrap_or(0.0),
                head_offset: z.head_offset as f32,
                probe_start,
                probe_count: z
                    .head
                    .as_ref()
                    .map(|hd| hd.probes.len() as u32)
                    .unwrap_or(0),
                row_s: if z.staggered {
                    (z.thickness / z.rows as f64) as f32
                } else {
                    0.0
                },
                t: [t[0] as f32, t[1] as f32],
                lane_w: (len / z.cols as f64) as f32,
                fm_coef: match z.pressure {
                    InflowPressure::FluxMatched { response_s, .. } => {
                        (z.reach / (z.conductivity * response_s)) as f32
                    }
                    _ => 0.0,
                },
                fm_bin: (z.thickness / z.rows as f64) as f32,
                fm_len: len as f32,
                level_lo: match z.pressure {
                    InflowPressure::FluxMatched { .. } => split(scene.state.zone_levels[k])[1],
                    _ => 0.0,
                },
                pad: 0,
                a: [z.a[0] as f32, z.a[1] as f32],
                n: [z.n[0] as f32, z.n[1] as f32],
                v: [z.v[0] as f32, z.v[1] as f32],
                thickness: z.thickness as f32,
                salinity: z.salinity as f32,
                rho: z.rho as f32,
                vp: z.vp as f32,
                p_mode: match z.pressure {
                    InflowPressure::Hydrostatic { .. } => 0,
                    InflowPressure::Fixed { .. } => 1,
                    InflowPressure::FluxMatched { .. } => 2,
                },
                // a flux-matched zone's level now (a resumed run's, not the start's)
                p_value: match z.pressure {
                    InflowPressure::Fixed { pa } => pa as f32,
                    InflowPressure::FluxMatched { .. } => split(scene.state.zone_levels[k])[0],
                    _ => z.start_level() as f32,
                },
            }
        })
        .collect()
}

/// The deletion zones as the shaders' structs, with a held zone's volume threshold in the
/// reduction's units (`vol_unit`).
pub(super) fn deletion_table(scene: &Scene, vol_unit: f64) -> Vec<Deletion> {
    scene
        .deletions
        .iter()
        .enumerate()
        .map(|(k, d)| {
            // the start's volume plus slack in the reduction's units, each particle
            // rounded as the reduction rounds it (f32 vp over f32 vol_unit)
            let t = match scene.state.deletion_hold[k] {
                // the start's volume plus slack in the reduction's units, each particle
                // rounded as the reduction rounds it (f32 vp over f32 vol_unit); the
                // start's particles, not a resumed scene's
                Some((_, slack)) => {
                    let units = |v: f64| ((v as f32) / (vol_unit as f32)).round() as u64;
                    let v0: u64 = scene.deletion_start[k].iter().map(|&v| units(v)).sum();
                    v0 + units(slack)
                }
                None => 0,
            };
            Deletion {
                x0: d.x_range_m[0] as f32,
                x1: d.x_range_m[1] as f32,
                above: d.above_y_m as f32,
                hold: d.hold_volume as u32,
                t_lo: t as u32,
                t_hi: (t >> 32) as u32,
                pad: [0; 2],
            }
        })
        .collect()
}
