//! The material map: porosity eps, drag coefficient 1/kappa and smoothing length h at any
//! position, from the porous media of a case. Open water has eps = 1 and no drag.
//!
//! A medium may ramp eps, 1/kappa (and so h) linearly from its own values at the edges
//! that face open water to open water `ramp_width_m` outside them (docs/method.md, porosity
//! jumps); edges that lie on the domain boundary do not ramp. The ramp lies outside the
//! polygon, in the open water, so that it is seeded on the fine open-water lattice with h/s
//! from 1.2 to 1.2/sqrt(eps): a ramp inside the polygon, on the coarse porous lattice, left
//! h/s down to 0.75 at the edge, and a half-porous box at rest then moved 11 cm in 2 s
//! (5 mm with the ramp outside).

use crate::case::{Case, FluidRef};
use crate::geometry::{point_in_polygon, polygon_meets_rect, rect_in_polygon, segment_distance};

#[derive(Debug, Clone)]
pub struct Medium {
    pub polygon: Vec<[f64; 2]>,
    pub bbox: [f64; 4],
    pub eps: f64,
    pub inv_kappa: f64,
    pub ramp_width: f64,
    /// Edges (as vertex index pairs) from which the ramp is measured.
    pub ramp_edges: Vec<[[f64; 2]; 2]>,
    /// Longitudinal and transverse dispersivity (m).
    pub dispersivity: [f64; 2],
    /// Seeding lattice spacings (x, y), from `origin`, and the full geometric sum times h^2
    /// on it.
    pub lattice: [f64; 2],
    /// The lattice's origin: the lower-left corner of `bbox`, or of the medium a well
    /// screen lies in.
    pub origin: [f64; 2],
    /// For a sink's well screen (case `sinks[].screen`), that sink's index: the medium it
    /// lies in with less drag, on that medium's lattice, and submerged, so the porous
    /// water-table step limit leaves it out (it has limits of its own, `cpu::timestep`).
    pub screen: Option<usize>,
    /// The screen's factor on the drag of the medium it lies in (1 for a medium).
    pub drag_factor: f64,
    pub g_full_h2: f64,
    /// Lattice calibration of the tensor dispersion form (kernel::dispersion_calibration).
    pub disp_ab: [f64; 2],
    /// The polygon's edges binned by height, for the point-in-polygon test.
    pub bins: EdgeBins,
}

/// A polygon's edges binned by their height range: a point's crossing test needs only the
/// edges of its bin. A medium of 3 000 vertices made every point test 3 000 edges (41 % of
/// its seeding time), where a bin holds a few.
#[derive(Debug, Clone, Default)]
pub struct EdgeBins {
    y0: f64,
    dy: f64,
    /// Per bin, the edges (i, the vertex index; the edge runs from vertex i - 1 to i, as
    /// `point_in_polygon` pairs them) whose height range meets it.
    bins: Vec<Vec<u32>>,
}

impl EdgeBins {
    pub fn new(poly: &[[f64; 2]]) -> EdgeBins {
        let n = poly.len();
        let (y0, y1) = poly
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p[1]), hi.max(p[1]))
            });
        let count = (n / 4).clamp(1, 1024);
        let dy = ((y1 - y0) / count as f64).max(f64::MIN_POSITIVE);
        let mut bins = vec![Vec::new(); count];
        let bin = |y: f64| (((y - y0) / dy).floor().max(0.0) as usize).min(count - 1);
        for i in 0..n {
            let (a, b) = (poly[i], poly[(i + n - 1) % n]);
            for k in bin(a[1].min(b[1]))..=bin(a[1].max(b[1])) {
                bins[k].push(i as u32);
            }
        }
        EdgeBins { y0, dy, bins }
    }

    /// Whether p lies inside `poly` (the polygon these bins were made from): the same
    /// crossing parity as `point_in_polygon`, over the edges of p's bin.
    pub fn contains(&self, poly: &[[f64; 2]], p: [f64; 2]) -> bool {
        if self.bins.is_empty() {
            return point_in_polygon(p, poly);
        }
        let n = poly.len();
        let k = ((p[1] - self.y0) / self.dy).floor();
        if k.is_nan() || k < 0.0 || k as usize > self.bins.len() {
            return false;
        }
        let k = (k as usize).min(self.bins.len() - 1);
        let mut inside = false;
        for &i in &self.bins[k] {
            let i = i as usize;
            let (a, b) = (poly[i], poly[(i + n - 1) % n]);
            if (a[1] > p[1]) != (b[1] > p[1]) {
                let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
                if p[0] < x {
                    inside = !inside;
                }
            }
        }
        inside
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Local {
    pub eps: f64,
    pub inv_kappa: f64,
    /// Full geometric kernel sum times h^2 of the lattice here (threshold-free rule).
    pub g_full_h2: f64,
    /// Longitudinal and transverse dispersivity (m) here (0 in open water).
    pub disp: [f64; 2],
    /// Lattice calibration (a, b) of the tensor dispersion form here.
    pub disp_ab: [f64; 2],
}

#[derive(Debug, Clone)]
pub struct MaterialMap {
    pub media: Vec<Medium>,
    pub h_factor: f64,
    pub dx: f64,
    /// Lattice and full geometric sum of open water.
    pub open_lattice: [f64; 2],
    pub open_g_full_h2: f64,
    pub open_disp_ab: [f64; 2],
}

/// Lattice spacing close to s that fits a whole number of spacings into the length l, so
/// that the first and last rows both sit half a spacing from the walls.
pub fn fitted(s: f64, l: f64) -> f64 {
    // an extent under half a spacing (a medium shrunk to a sliver, a fill level a hair over
    // the floor) keeps the spacing: fitted to it, a 1e-9 m fill level made a lattice of
    // 1e-9 m rows whose calibration sums hung the validation
    if l.is_nan() || l < 0.5 * s {
        return s;
    }
    l / (l / s).round().max(1.0)
}

/// The height a lattice over [lo, hi] is fitted to: the first water region's fill level
/// strictly inside it, else hi. Fitted to the fill level, the lattice's top row of water
/// sits half a spacing under it, so the water's surface is where the case puts it; fitted
/// to hi, a fill level could cut its rows anywhere, and a porous column stood up to half a
/// spacing above or below the open water beside it (2.6 mm above it in
/// cases/jump_vertical.json, which then drained sideways at the surface).
fn fit_top(case: &Case, lo: f64, hi: f64) -> f64 {
    let tol = 1e-9 * (hi - lo).abs().max(1e-12);
    case.water
        .iter()
        .filter_map(|w| w.fill_level_m)
        .find(|&f| f > lo + tol && f < hi - tol)
        .unwrap_or(hi)
}

/// The media with each sink's well screen put first (the first medium containing a point
/// is the one there): a rectangle one column of the medium around the sink point wide and
/// the rows whose centres lie within the screen's length high (at least the row of the
/// point), on that medium's lattice lines, so that the seeding is the same with or without
/// it; the medium's porosity, dispersivity and lattice, its drag times the screen's factor.
fn with_screens(case: &Case, media: Vec<Medium>) -> Vec<Medium> {
    let mut screens = Vec::new();
    for (k, sk) in case.sinks.iter().enumerate() {
        let Some(sc) = &sk.screen else { continue };
        let [x, y] = sk.point;
        let Some(m) = media
            .iter()
            .find(|m| point_in_polygon(sk.point, &m.polygon))
        else {
            continue; // validated: a screen's sink lies in a medium
        };
        let ([sx, sy], o) = (m.lattice, m.origin);
        let col = ((x - o[0]) / sx).floor();
        let (lo, hi) = (y - 0.5 * sc.length_m, y + 0.5 * sc.length_m);
        let mut j0 = ((lo - o[1]) / sy - 0.5).ceil();
        let mut j1 = ((hi - o[1]) / sy - 0.5).floor();
        if j1 < j0 {
            j0 = ((y - o[1]) / sy).floor();
            j1 = j0;
        }
        let bbox = [
            o[0] + col * sx,
            o[1] + j0 * sy,
            o[0] + (col + 1.0) * sx,
            o[1] + (j1 + 1.0) * sy,
        ];
        let polygon = vec![
            [bbox[0], bbox[1]],
            [bbox[2], bbox[1]],
            [bbox[2], bbox[3]],
            [bbox[0], bbox[3]],
        ];
        screens.push(Medium {
            bins: EdgeBins::new(&polygon),
            polygon,
            bbox,
            inv_kappa: m.inv_kappa * sc.drag_factor,
            ramp_width: 0.0,
            ramp_edges: Vec::new(),
            screen: Some(k),
            drag_factor: sc.drag_factor,
            ..m.clone()
        });
    }
    screens.extend(media);
    screens
}

/// Refuses a well screen whose strip (as `with_screens` snapped it) does not lie wholly in
/// the medium its sink is in, or meets a medium listed before that one: the strip takes
/// the medium's lattice and porosity and, put first, would override the other.
pub fn check_screens(case: &Case, map: &MaterialMap) -> crate::error::Result<()> {
    for (k, scr) in map.screens() {
        let sk = &case.sinks[k];
        let field = format!("sinks[{k}].screen");
        let Some(p) = case
            .media
            .iter()
            .position(|m| point_in_polygon(sk.point, &m.polygon))
        else {
            continue; // validated
        };
        let parent = &case.media[p];
        if !rect_in_polygon(scr.bbox, &parent.polygon) {
            return Err(crate::error::Error::Invalid {
                field,
                reason: format!(
                    "its strip x {:.4}-{:.4} m, y {:.4}-{:.4} m (one column of the medium's \
                     lattice) reaches outside the medium '{}' the sink lies in",
                    scr.bbox[0], scr.bbox[2], scr.bbox[1], scr.bbox[3], parent.name
                ),
            });
        }
        if let Some(other) = case.media[..p]
            .iter()
            .find(|m| polygon_meets_rect(&m.polygon, scr.bbox))
        {
            return Err(crate::error::Error::Invalid {
                field,
                reason: format!(
                    "its strip x {:.4}-{:.4} m, y {:.4}-{:.4} m meets the medium '{}', which \
                     is listed before the medium '{}' the sink lies in",
                    scr.bbox[0], scr.bbox[2], scr.bbox[1], scr.bbox[3], other.name, parent.name
                ),
            });
        }
    }
    Ok(())
}

/// A case's medium in the material map: its polygon and bounding box, porosity, drag,
/// dispersivity, ramp edges, and its lattice with the lattice's calibration sums. The
/// lattice is fitted to its own bounding box, so that its outer rows sit half a spacing
/// inside it (at a wall or at a porosity jump alike): fitted to the domain, a medium ending
/// at x = 0.1 m in a 0.2 m box left a gap of a whole spacing at its edge, and the open water
/// moved 5 mm into it; vertically, to its bottom and the fill level where one cuts it
/// (fit_top).
fn medium(case: &Case, m: &crate::case::Medium) -> Medium {
    let bbox = bounding_box(&m.polygon);
    let s = case.numerics.dx_m / m.porosity.sqrt();
    let top = fit_top(case, bbox[1], bbox[3]);
    let lattice = [fitted(s, bbox[2] - bbox[0]), fitted(s, top - bbox[1])];
    let h = case.numerics.h_factor * s;
    let (disp_ab, g_full_h2) = lattice_sums(case, lattice, h);
    Medium {
        disp_ab,
        lattice,
        origin: [bbox[0], bbox[1]],
        screen: None,
        drag_factor: 1.0,
        g_full_h2,
        bins: EdgeBins::new(&m.polygon),
        polygon: m.polygon.clone(),
        bbox,
        eps: m.porosity,
        inv_kappa: 1.0 / permeability(case, m),
        ramp_width: m.ramp_width_m,
        ramp_edges: ramp_edges(case, &m.polygon),
        dispersivity: m
            .dispersivity_m
            .map(|d| [d.longitudinal, d.transverse])
            .unwrap_or([0.0, 0.0]),
    }
}

/// A medium's intrinsic permeability kappa (m^2): given, or from its conductivity K as
/// K mu / (rho g), with the density and viscosity of its `conductivity_fluid`.
fn permeability(case: &Case, m: &crate::case::Medium) -> f64 {
    let g = (case.gravity[0].powi(2) + case.gravity[1].powi(2)).sqrt();
    match (m.permeability_m2, m.conductivity_m_s) {
        (Some(k), _) => k,
        (None, Some(k)) => {
            let f = match m.conductivity_fluid {
                FluidRef::Fresh => case.fluids.fresh,
                FluidRef::Salt => case.fluids.salt,
            };
            k * f.viscosity / (f.density * g)
        }
        (None, None) => unreachable!("validated: a medium has K or kappa"),
    }
}

/// A polygon's edges (each from a vertex to the next) that do not lie on the domain's
/// boundary: those the ramp is measured from.
fn ramp_edges(case: &Case, polygon: &[[f64; 2]]) -> Vec<[[f64; 2]; 2]> {
    let d = case.domain;
    let scale = (d.max[0] - d.min[0]).max(d.max[1] - d.min[1]);
    let on_boundary = |a: [f64; 2], b: [f64; 2]| {
        let tol = 1e-9 * scale;
        let same = |u: f64, v: f64, w: f64| (u - w).abs() < tol && (v - w).abs() < tol;
        same(a[0], b[0], d.min[0])
            || same(a[0], b[0], d.max[0])
            || same(a[1], b[1], d.min[1])
            || same(a[1], b[1], d.max[1])
    };
    let n = polygon.len();
    (0..n)
        .map(|i| [polygon[i], polygon[(i + 1) % n]])
        .filter(|e| !on_boundary(e[0], e[1]))
        .collect()
}

/// A polygon's bounding box [x min, y min, x max, y max].
fn bounding_box(polygon: &[[f64; 2]]) -> [f64; 4] {
    let xs = polygon.iter().map(|p| p[0]);
    let ys = polygon.iter().map(|p| p[1]);
    [
        xs.clone().fold(f64::INFINITY, f64::min),
        ys.clone().fold(f64::INFINITY, f64::min),
        xs.fold(f64::NEG_INFINITY, f64::max),
        ys.fold(f64::NEG_INFINITY, f64::max),
    ]
}

/// A lattice's calibration sums for the case's kernel at smoothing length h: the tensor
/// dispersion form's (a, b) and the full geometric sum times h^2.
fn lattice_sums(case: &Case, lattice: [f64; 2], h: f64) -> ([f64; 2], f64) {
    let k = case.numerics.kernel;
    (
        crate::kernel::dispersion_calibration(k, lattice[0] / h, lattice[1] / h),
        crate::kernel::full_geometric_sum_h2(k, lattice[0] / h, lattice[1] / h),
    )
}

impl MaterialMap {
    /// The well screens, each with the index of its sink.
    pub fn screens(&self) -> impl Iterator<Item = (usize, &Medium)> {
        self.media.iter().filter_map(|m| m.screen.map(|k| (k, m)))
    }

    /// The material map of a case: its media (each sink's well screen first), open water's
    /// lattice fitted to the domain, and each lattice's calibration sums.
    pub fn from_case(case: &Case) -> MaterialMap {
        let media = case.media.iter().map(|m| medium(case, m)).collect();
        let media = with_screens(case, media);
        let d = case.domain;
        let s = case.numerics.dx_m;
        let open_lattice = [
            fitted(s, d.max[0] - d.min[0]),
            fitted(s, fit_top(case, d.min[1], d.max[1]) - d.min[1]),
        ];
        let h = case.numerics.h_factor * s;
        let (open_disp_ab, open_g_full_h2) = lattice_sums(case, open_lattice, h);
        MaterialMap {
            media,
            h_factor: case.numerics.h_factor,
            dx: case.numerics.dx_m,
            open_disp_ab,
            open_lattice,
            open_g_full_h2,
        }
    }

    /// Index of the first medium containing p.
    pub fn medium_index(&self, p: [f64; 2]) -> Option<usize> {
        self.media.iter().position(|m| {
            p[0] >= m.bbox[0]
                && p[0] <= m.bbox[2]
                && p[1] >= m.bbox[1]
                && p[1] <= m.bbox[3]
                && m.bins.contains(&m.polygon, p)
        })
    }

    pub fn at(&self, p: [f64; 2]) -> Local {
        match self.medium_index(p) {
            None => {
                // outside every medium: within a ramp width of a ramp edge, eps and drag
                // ramp from the medium's values at the edge to open water
                let mut best: Option<(f64, &Medium)> = None;
                for m in self.media.iter().filter(|m| m.ramp_width > 0.0) {
                    // only the media and the edges whose box, widened by the ramp, holds p:
                    // each point measured every edge before, and a medium of 3 000 vertices
                    // took seconds to seed
                    let w = m.ramp_width;
                    let near = |lo: [f64; 2], hi: [f64; 2]| {
                        p[0] >= lo[0] - w
                            && p[0] <= hi[0] + w
                            && p[1] >= lo[1] - w
                            && p[1] <= hi[1] + w
                    };
                    if !near([m.bbox[0], m.bbox[1]], [m.bbox[2], m.bbox[3]]) {
                        continue;
                    }
                    let d = m
                        .ramp_edges
                        .iter()
                        .filter(|e| {
                            near(
                                [e[0][0].min(e[1][0]), e[0][1].min(e[1][1])],
                                [e[0][0].max(e[1][0]), e[0][1].max(e[1][1])],
                            )
                        })
                        .map(|e| segment_distance(p, e[0], e[1]))
                        .fold(f64::INFINITY, f64::min);
                    if d < m.ramp_width && best.map(|b| d < b.0).unwrap_or(true) {
                        best = Some((d, m));
                    }
                }
                match best {
                    Some((d, m)) => {
                        let t = 1.0 - d / m.ramp_width;
                        Local {
                            eps: 1.0 + t * (m.eps - 1.0),
                            inv_kappa: t * m.inv_kappa,
                            g_full_h2: self.open_g_full_h2,
                            disp: [t * m.dispersivity[0], t * m.dispersivity[1]],
                            disp_ab: self.open_disp_ab,
                        }
                    }
                    None => Local {
                        eps: 1.0,
                        inv_kappa: 0.0,
                        g_full_h2: self.open_g_full_h2,
                        disp: [0.0, 0.0],
                        disp_ab: self.open_disp_ab,
                    },
                }
            }
            Some(k) => {
                let m = &self.media[k];
                Local {
                    eps: m.eps,
                    inv_kappa: m.inv_kappa,
                    g_full_h2: m.g_full_h2,
                    disp: m.dispersivity,
                    disp_ab: m.disp_ab,
                }
            }
        }
    }

    /// Seeding lattice spacings (x, y) at p.
    pub fn lattice_at(&self, p: [f64; 2]) -> [f64; 2] {
        match self.medium_index(p) {
            None => self.open_lattice,
            Some(k) => self.media[k].lattice,
        }
    }

    /// Smoothing length at porosity eps (eq 13).
    #[inline]
    pub fn h(&self, eps: f64) -> f64 {
        self.h_factor * self.dx / eps.sqrt()
    }

    /// Smallest porosity anywhere (for the largest h and the grid cell size).
    pub fn min_eps(&self) -> f64 {
        self.media.iter().map(|m| m.eps).fold(1.0, f64::min)
    }
}
