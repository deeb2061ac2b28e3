//! Inflow zones as the scene holds them.

use crate::case::{Case, InflowPressure};
use crate::error::{Error, Result};
use crate::material::MaterialMap;

/// An inflow zone: a strip of inflow particles upstream of `a`-`b`, moving with `v`.
#[derive(Debug, Clone)]
pub struct InflowZone {
    pub a: [f64; 2],
    pub b: [f64; 2],
    /// Unit normal pointing downstream (into the fluid).
    pub n: [f64; 2],
    pub thickness: f64,
    /// Darcy velocity of the inflow.
    pub v: [f64; 2],
    pub salinity: f64,
    pub rho: f64,
    pub pressure: InflowPressure,
    pub cols: usize,
    pub rows: usize,
    /// Fluid volume of one inflow particle.
    pub vp: f64,
    /// Volume rate (m^2/s) = |v . n| length.
    pub rate: f64,
    /// The speed follows the internal head (set every step by cpu::zones::heads).
    pub head: Option<crate::case::HeadDependent>,
    /// Added to the probes' head reading so that the initial state, at rest at the
    /// boundary head, reads H_b (the SPH reading of a hydrostatic field is off by the
    /// lattice's half-row surface offset and its 1.008 gradient factor: 2 mm in the upconing
    /// tank, against a 2.7 cm drawdown).
    pub head_offset: f64,
    /// Converts lane by lane (`inflows[].staggered`).
    pub staggered: bool,
    /// The hydraulic conductivity K (m/s, of fresh water) of the medium just downstream
    /// of the face (0 in open water), and how far the domain reaches from the face along
    /// n (m): a flux-matched level's gain is reach / K (`cpu::zones::levels`).
    pub conductivity: f64,
    pub reach: f64,
}

/// The phase in [0, 1) of a staggered zone's lane k: the golden-ratio sequence in 16-bit
/// fixed point, k 40503 mod 2^16 over 2^16, so that both paths compute it exactly and
/// consecutive lanes convert far apart in time.
pub fn lane_phase(k: u32) -> f64 {
    (k.wrapping_mul(40503) & 0xFFFF) as f64 / 65536.0
}

impl InflowZone {
    /// How far past its face (m, along n) a particle at `p` becomes fluid: 0, or in a
    /// staggered zone its lane's phase of a row.
    pub fn conversion_depth(&self, p: [f64; 2]) -> f64 {
        if !self.staggered {
            return 0.0;
        }
        let lane = (self.along(p) / (self.face().0 / self.cols as f64))
            .floor()
            .max(0.0) as u32;
        lane_phase(lane) * self.thickness / self.rows as f64
    }

    /// The face's length (m) and its unit tangent, from `a` to `b`.
    pub fn face(&self) -> (f64, [f64; 2]) {
        let len = (self.b[0] - self.a[0]).hypot(self.b[1] - self.a[1]);
        (
            len,
            [(self.b[0] - self.a[0]) / len, (self.b[1] - self.a[1]) / len],
        )
    }

    /// How far past the face (m, along n) the point `p` lies.
    pub fn past(&self, p: [f64; 2]) -> f64 {
        (p[0] - self.a[0]) * self.n[0] + (p[1] - self.a[1]) * self.n[1]
    }

    /// How far along the face from `a` (m) the point `p` lies.
    pub fn along(&self, p: [f64; 2]) -> f64 {
        ((p[0] - self.a[0]) * (self.b[0] - self.a[0])
            + (p[1] - self.a[1]) * (self.b[1] - self.a[1]))
            / self.face().0
    }

    /// The zone's pressure at height y, with `level` its hydrostatic level now
    /// (`RunState::zone_levels`).
    pub fn pressure_at(&self, y: f64, g_abs: f64, level: f64) -> f64 {
        match self.pressure {
            InflowPressure::Hydrostatic { .. } | InflowPressure::FluxMatched { .. } => {
                (self.rho * g_abs * (level - y)).max(0.0)
            }
            InflowPressure::Fixed { pa } => pa,
        }
    }

    /// Whether the zone's level follows its flux (`InflowPressure::FluxMatched`).
    pub fn flux_matched(&self) -> bool {
        matches!(self.pressure, InflowPressure::FluxMatched { .. })
    }

    /// The zone's hydrostatic level at the start (0 for a fixed pressure, which has none).
    pub fn start_level(&self) -> f64 {
        match self.pressure {
            InflowPressure::Hydrostatic { level_m } => level_m,
            InflowPressure::FluxMatched { start_level_m, .. } => start_level_m,
            InflowPressure::Fixed { .. } => 0.0,
        }
    }
}

/// The seeding lattice's spacings along a zone's segment (tangent `t`) and across it: the
/// lattice's own spacings for a segment along an axis, their geometric mean otherwise.
pub(super) fn zone_spacings([sx, sy]: [f64; 2], t: [f64; 2]) -> (f64, f64) {
    if t[1].abs() < 1e-9 {
        (sx, sy)
    } else if t[0].abs() < 1e-9 {
        (sy, sx)
    } else {
        let s = (sx * sy).sqrt();
        (s, s)
    }
}

/// The inflow zones of a case, each rounded to whole rows of its medium's lattice, and
/// refused where a zone reaches outside the domain or its velocity is not normal to it.
pub(super) fn build(case: &Case, materials: &MaterialMap) -> Result<Vec<InflowZone>> {
    let d = case.domain;
    let density = |c: f64| case.fluids.density(c);
    let mut zones = Vec::new();
    for (k, z) in case.inflows.iter().enumerate() {
        let [a, b] = z.segment;
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        let t = [(b[0] - a[0]) / len, (b[1] - a[1]) / len];
        let mut nrm = [-t[1], t[0]];
        if nrm[0] * z.velocity_m_s[0] + nrm[1] * z.velocity_m_s[1] < 0.0 {
            nrm = [-nrm[0], -nrm[1]];
        }
        let mid = [
            (a[0] + b[0]) / 2.0 - nrm[0] * z.thickness_m / 2.0,
            (a[1] + b[1]) / 2.0 - nrm[1] * z.thickness_m / 2.0,
        ];
        let eps = materials.at(mid).eps;
        let (st, sn) = zone_spacings(materials.lattice_at(mid), t);
        let cols = ((len / st).round() as usize).max(1);
        // the columns fit the segment; the rows take the rest of the lattice's area
        let sn = st * sn / (len / cols as f64);
        // whole rows of the medium's lattice, at least the thickness asked for (up to 5 %
        // of a row less): a particle that leaves the zone then has the volume of the
        // fluid particles around it (2.5 rows rounded to 2 made them 25 % larger, and
        // the recharged water packed 5-6 % denser than the lattice, docs/notebook/2026-12-17-oversized-recharge-zone.md)
        let rows = ((z.thickness_m / sn - 0.05).ceil() as usize).max(2);
        // a hundredth of a row past the domain's edge is the case's rounding (the
        // upconing tank's zones ask 49.859 mm of 3 rows of 16.6197 mm)
        let tol = 0.01 * sn;
        let seeded = rows as f64 * sn;
        let inside =
            |p: [f64; 2]| d.contains([p[0] - nrm[0] * seeded, p[1] - nrm[1] * seeded], tol);
        if !inside(a) || !inside(b) {
            return Err(Error::Invalid {
                field: format!("inflows[{k}].thickness_m"),
                reason: format!(
                    "is seeded as {rows} whole rows of the medium's {:.2} mm lattice, {:.2} mm, and that zone reaches outside the domain: move the segment or give a thickness that fits",
                    1e3 * sn,
                    1e3 * seeded
                ),
            });
        }
        let vn = z.velocity_m_s[0] * nrm[0] + z.velocity_m_s[1] * nrm[1];
        let (conductivity, reach) = downstream(case, materials, [a, b], nrm, materials.h(eps));
        if matches!(z.pressure, InflowPressure::FluxMatched { .. }) && conductivity <= 0.0 {
            return Err(Error::Invalid {
                field: format!("inflows[{k}].pressure.flux_matched"),
                reason: "needs a porous medium just downstream of the zone's face (its level's gain is the aquifer's conductance)".into(),
            });
        }
        zones.push(InflowZone {
            a,
            b,
            n: nrm,
            thickness: seeded,
            v: z.velocity_m_s,
            salinity: z.salinity,
            rho: density(z.salinity),
            pressure: z.pressure,
            cols,
            rows,
            vp: (len / cols as f64) * sn * eps,
            rate: vn * len,
            head: z.head_dependent.clone(),
            head_offset: 0.0,
            staggered: z.staggered,
            conductivity,
            reach,
        });
    }
    for (k, z) in zones.iter().enumerate() {
        let tan_speed = {
            let (_, t) = z.face();
            (z.v[0] * t[0] + z.v[1] * t[1]).abs()
        };
        if tan_speed > 1e-9 * (z.v[0].hypot(z.v[1])) {
            return Err(Error::Invalid {
                field: format!("inflows[{k}].velocity_m_s"),
                reason: "must be normal to the segment (an oblique inflow would carry particles out of the zone sideways)".into(),
            });
        }
    }
    Ok(zones)
}

/// The conductivity K (m/s) of the medium a kernel support 2h downstream of the face's
/// middle (0 in open water), and how far the domain reaches from the face along n.
fn downstream(
    case: &Case,
    materials: &MaterialMap,
    [a, b]: [[f64; 2]; 2],
    n: [f64; 2],
    h: f64,
) -> (f64, f64) {
    let d = case.domain;
    let mid = [
        (a[0] + b[0]) / 2.0 + 2.0 * h * n[0],
        (a[1] + b[1]) / 2.0 + 2.0 * h * n[1],
    ];
    let inv_kappa = materials.at(mid).inv_kappa;
    let g = case.gravity[0].hypot(case.gravity[1]);
    let fresh = &case.fluids.fresh;
    let k = if inv_kappa > 0.0 {
        fresh.density * g / (fresh.viscosity * inv_kappa)
    } else {
        0.0
    };
    let reach = [d.min, d.max, [d.min[0], d.max[1]], [d.max[0], d.min[1]]]
        .iter()
        .map(|c| (c[0] - a[0]) * n[0] + (c[1] - a[1]) * n[1])
        .fold(0.0, f64::max);
    (k, reach)
}
