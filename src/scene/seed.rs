//! Seeding helpers: the lattice ranges, the sea's medium check and the water's surface.

use super::{InflowZone, Particles, FLUID, INFLOW};
use crate::case::{Case, WaterRegion};
use crate::error::{Error, Result};
use crate::geometry::point_in_polygon;
use crate::material::MaterialMap;

pub(super) fn lattice_range(
    lo: f64,
    hi: f64,
    origin: f64,
    s: f64,
) -> std::ops::RangeInclusive<i64> {
    let i0 = ((lo - origin) / s - 0.5).floor() as i64;
    let i1 = ((hi - origin) / s - 0.5).ceil() as i64;
    i0.max(0)..=i1
}

/// A sea boundary exchanges through the porous medium along its wall: open water there
/// (eps = 1, no conductivity) could exchange nothing, so such a scene is refused. The wall's
/// first half spacing is sampled every spacing from the floor to the sea level (or the top).
pub(super) fn check_sea_medium(
    case: &Case,
    sea: &crate::case::Sea,
    materials: &MaterialMap,
) -> Result<()> {
    let d = &case.domain;
    let dx = case.numerics.dx_m;
    let x = match sea.side {
        crate::case::Side::Left => d.min[0] + 0.5 * dx,
        crate::case::Side::Right => d.max[0] - 0.5 * dx,
    };
    let top = sea.level_m.min(d.max[1]);
    let mut y = d.min[1] + 0.5 * dx;
    while y < top {
        if materials.at([x, y]).eps >= 1.0 {
            return Err(Error::Invalid {
                field: "sea.side".into(),
                reason: format!(
                    "the sea's wall has open water beside it at y = {y:.4} m: a sea boundary \
                     exchanges through a porous medium along its wall (model the open sea as \
                     water, or put the medium against the wall)"
                ),
            });
        }
        y += dx;
    }
    Ok(())
}

/// Height of the highest fluid particle per column of width dx, for the initial pressure and
/// the water-table diagnostic.
pub struct Surface {
    x0: f64,
    w: f64,
    top: Vec<f64>,
}

impl Surface {
    pub fn at(&self, x: f64) -> f64 {
        let k = (((x - self.x0) / self.w).floor() as isize).clamp(0, self.top.len() as isize - 1)
            as usize;
        // the highest of the column and its neighbours: columns in porous media are wider
        // than dx, so a column may hold no particle of its own
        let lo = k.saturating_sub(1);
        let hi = (k + 1).min(self.top.len() - 1);
        self.top[lo..=hi]
            .iter()
            .cloned()
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

pub fn surface_heights(p: &Particles, idx: &[usize], xmin: f64, xmax: f64, dx: f64) -> Surface {
    let n = (((xmax - xmin) / dx).ceil() as usize).max(1);
    let mut top = vec![f64::NEG_INFINITY; n];
    for &i in idx {
        let k = (((p.x[i] - xmin) / dx).floor() as isize).clamp(0, n as isize - 1) as usize;
        top[k] = top[k].max(p.y[i]);
    }
    Surface {
        x0: xmin,
        w: dx,
        top,
    }
}

/// The particles of a case: each water region on the lattice of the medium (or open water)
/// at each site, then the inflow zones' particles on lattices along their segments, with
/// porosity, drag and h from the material map; and the next free id.
pub(super) fn particles(
    case: &Case,
    materials: &MaterialMap,
    zones: &[InflowZone],
) -> Result<(Particles, u32)> {
    let mut seeding = Seeding::default();
    let lattices = lattices(case, materials);
    for w in &case.water {
        seeding.water_region(case, materials, zones, &lattices, w);
    }
    for (k, z) in zones.iter().enumerate() {
        seeding.inflow_zone(k, z);
    }
    let (mut parts, next_id) = (seeding.parts, seeding.next_id);
    if !parts.kind.contains(&FLUID) {
        return Err(Error::Empty);
    }
    set_local_material(&mut parts, materials);
    Ok((parts, next_id))
}

/// A seeding lattice: the medium it belongs to (None for open water), its spacings (x, y)
/// and its origin.
struct Lattice {
    medium: Option<usize>,
    spacing: [f64; 2],
    origin: [f64; 2],
}

/// One lattice for open water, aligned to the domain corner, and one per medium, aligned to
/// its bounding box: each lattice's outer rows sit half a spacing inside.
fn lattices(case: &Case, materials: &MaterialMap) -> Vec<Lattice> {
    let open = Lattice {
        medium: None,
        spacing: materials.open_lattice,
        origin: case.domain.min,
    };
    let media = materials.media.iter().enumerate().map(|(k, m)| Lattice {
        medium: Some(k),
        spacing: m.lattice,
        origin: m.origin,
    });
    std::iter::once(open).chain(media).collect()
}

/// The particles seeded so far, the next free id and the lattice sites (lattice, i, j) the
/// water regions have claimed: where they overlap, the first listed claims the site.
#[derive(Default)]
struct Seeding {
    parts: Particles,
    next_id: u32,
    taken: std::collections::HashSet<(usize, i64, i64)>,
}

impl Seeding {
    /// The particles of water region w: on each lattice, the sites inside the region below
    /// its surface and strictly inside the domain whose medium is the lattice's, outside
    /// the inflow zones and not claimed by an earlier region; each with the lattice cell
    /// times eps as its fluid volume (about dx^2 on every lattice).
    fn water_region(
        &mut self,
        case: &Case,
        materials: &MaterialMap,
        zones: &[InflowZone],
        lattices: &[Lattice],
        w: &WaterRegion,
    ) {
        let d = case.domain;
        let (Some((lo, hi)), Some(top)) = (w.bounds(), w.surface()) else {
            unreachable!("validated: a water region has a box or a polygon")
        };
        let rho = case.fluids.density(w.salinity);
        for (lat, l) in lattices.iter().enumerate() {
            let ([sx, sy], o) = (l.spacing, l.origin);
            for i in lattice_range(lo[0], hi[0], o[0], sx) {
                let x = o[0] + (i as f64 + 0.5) * sx;
                if x <= d.min[0] || x >= d.max[0] {
                    continue;
                }
                for j in lattice_range(lo[1], top, o[1], sy) {
                    let y = o[1] + (j as f64 + 0.5) * sy;
                    if y >= top || y <= d.min[1] || y >= d.max[1] {
                        continue;
                    }
                    let p = [x, y];
                    if !in_region(w, p)
                        || materials.medium_index(p) != l.medium
                        || in_inflow_zone(zones, p)
                        || !self.taken.insert((lat, i, j))
                    {
                        continue;
                    }
                    let eps = materials.at(p).eps;
                    let vp = sx * sy * eps;
                    let id = self.take_id();
                    self.parts
                        .push(x, y, [0.0, 0.0], 0.0, w.salinity, rho, vp, FLUID, 0, id);
                }
            }
        }
    }

    /// The inflow particles of zone k, on a lattice aligned with its segment: `cols` along
    /// it, `rows` back from it across the zone's thickness.
    fn inflow_zone(&mut self, k: usize, z: &InflowZone) {
        let (len, t) = z.face();
        let (st, sn) = (len / z.cols as f64, z.thickness / z.rows as f64);
        for r in 0..z.rows {
            for c in 0..z.cols {
                let along = (c as f64 + 0.5) * st;
                let back = (r as f64 + 0.5) * sn;
                let x = z.a[0] + t[0] * along - z.n[0] * back;
                let y = z.a[1] + t[1] * along - z.n[1] * back;
                let id = self.take_id();
                self.parts.push(
                    x, y, z.v, 0.0, z.salinity, z.rho, z.vp, INFLOW, k as u32, id,
                );
            }
        }
    }

    /// The next free id, taken.
    fn take_id(&mut self) -> u32 {
        let id = self.next_id;
        self.next_id += 1;
        id
    }
}

/// Whether p lies in the water region: in its box (lower edges in, upper edges out) or in
/// its polygon.
fn in_region(w: &WaterRegion, p: [f64; 2]) -> bool {
    match (&w.box_, &w.polygon) {
        (Some(b), _) => p[0] >= b.min[0] && p[0] < b.max[0] && p[1] >= b.min[1] && p[1] < b.max[1],
        (_, Some(poly)) => point_in_polygon(p, poly),
        _ => false,
    }
}

/// Whether p lies in an inflow zone: along its segment, and behind it (upstream) by at most
/// its thickness.
fn in_inflow_zone(zones: &[InflowZone], p: [f64; 2]) -> bool {
    zones.iter().any(|z| {
        let (rx, ry) = (p[0] - z.a[0], p[1] - z.a[1]);
        let along = z.along(p);
        let len = z.face().0;
        let normal = rx * z.n[0] + ry * z.n[1];
        along >= 0.0 && along <= len && normal <= 0.0 && normal >= -z.thickness
    })
}

/// Sets each particle's porosity, drag and h from the material map at its position.
fn set_local_material(parts: &mut Particles, materials: &MaterialMap) {
    for i in 0..parts.len() {
        parts.take_medium(i, materials);
    }
}

/// What the initial pressure leaves for the rest of the seeding: the fluid particles, the
/// lowest and highest of them, and whether there is open water and porous medium.
pub(super) struct Seeded {
    pub fluid_idx: Vec<usize>,
    pub ymin: f64,
    pub ymax: f64,
    pub has_open_water: bool,
    pub has_porous: bool,
}

/// Sets the initial pressure: hydrostatic from the water's surface in each column, the
/// density of layered water integrated down the column, and the inflow zones' own.
pub(super) fn initial_pressure(
    parts: &mut Particles,
    case: &Case,
    materials: &MaterialMap,
    zones: &[InflowZone],
) -> Seeded {
    let d = case.domain;
    let dx = case.numerics.dx_m;
    let g_abs = (case.gravity[0].powi(2) + case.gravity[1].powi(2)).sqrt();
    // Water depth and the initial hydrostatic pressure: each particle's pressure from the
    // water above it in its own column (the top of the fluid within one spacing in x).
    let fluid_idx: Vec<usize> = (0..parts.len())
        .filter(|&i| parts.kind[i] == FLUID)
        .collect();
    let ymin = fluid_idx
        .iter()
        .map(|&i| parts.y[i])
        .fold(f64::INFINITY, f64::min);
    let ymax = fluid_idx
        .iter()
        .map(|&i| parts.y[i])
        .fold(f64::NEG_INFINITY, f64::max);
    let has_open_water = fluid_idx.iter().any(|&i| parts.eps[i] >= 1.0);
    let has_porous = fluid_idx.iter().any(|&i| parts.eps[i] < 1.0);
    // p = 0 at the water's geometric surface, half a row spacing above the top row
    // (starting from the threshold-free rule's own Jacobi zero, about 1 spacing up,
    // kicked the top rows harder: the incomplete support there pushes outward too)
    let surface = surface_heights(parts, &fluid_idx, d.min[0], d.max[0], dx);
    for &i in &fluid_idx {
        let half = 0.5 * materials.lattice_at([parts.x[i], parts.y[i]])[1];
        let top = surface.at(parts.x[i]) + half;
        parts.p[i] = parts.rho[i] * g_abs * (top - parts.y[i]).max(0.0);
    }
    // layered water (fresh over salt): each particle above i in its lattice column
    // adds (rho_j - rho_i) g times its row height, so the pressure integrates the
    // density of the column instead of taking i's own all the way up
    if parts.rho.iter().any(|&r| r != parts.rho[0]) {
        let mut columns: std::collections::HashMap<u64, Vec<usize>> = Default::default();
        for &i in &fluid_idx {
            columns.entry(parts.x[i].to_bits()).or_default().push(i);
        }
        for col in columns.values_mut() {
            col.sort_by(|&a, &b| parts.y[b].total_cmp(&parts.y[a]));
            // walking down: sum of rho_j s_j and of s_j over the particles above
            let (mut mass, mut height) = (0.0, 0.0);
            for &i in col.iter() {
                parts.p[i] += g_abs * (mass - parts.rho[i] * height);
                let sy = materials.lattice_at([parts.x[i], parts.y[i]])[1];
                mass += parts.rho[i] * sy;
                height += sy;
            }
        }
    }
    for i in 0..parts.len() {
        if parts.kind[i] == INFLOW {
            let z = &zones[parts.zone[i] as usize];
            parts.p[i] = z.pressure_at(parts.y[i], g_abs, z.start_level());
        }
    }
    Seeded {
        fluid_idx,
        ymin,
        ymax,
        has_open_water,
        has_porous,
    }
}
