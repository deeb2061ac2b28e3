//! The field of a picture: particle values interpolated onto the pixels with Shepard's
//! kernel-weighted mean, and the contour of a level on those pixels (marching squares).
//!
//! A pixel reads f = sum f_j V_j W(r_j, h_j) / sum V_j W(r_j, h_j) over the particles j
//! whose support 2 h_j reaches its centre, V_j = Vp_j / eps_j the particle's total volume
//! (so that the sum of V_j W is close to 1 under water, in open water and in a porous
//! medium alike). Where that sum is below `min_sum` (about half of full, so beyond the
//! free surface by half a spacing) the pixel is air: NaN, drawn blank. Particles within
//! 2h of a closed wall are mirrored across it for the sums, so that the water reaches the
//! wall instead of fading half a spacing before it.

use crate::kernel::Kernel;

/// One particle as the interpolation sees it.
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    pub x: f64,
    pub y: f64,
    /// Smoothing length (m): the support is 2h.
    pub h: f64,
    /// Total volume Vp / eps (m^2).
    pub vol: f64,
    pub value: f64,
    /// Drawn faded (an inflow zone's particles): the grid keeps the share of the weight
    /// of such particles at each pixel.
    pub faded: bool,
}

/// A field on pixels: `w` x `h` pixels over the rectangle [x0, x1] x [y0, y1], row 0 at the
/// top (y1), pixel (i, j) centred at (x0 + (i + 1/2) dx, y1 - (j + 1/2) dy). NaN is air.
#[derive(Debug, Clone)]
pub struct Grid {
    pub w: usize,
    pub h: usize,
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
    pub v: Vec<f64>,
    /// The share of each pixel's weight from faded samples (0 to 1).
    pub faded: Vec<f64>,
}

impl Grid {
    /// The pixel size (m) along x and y.
    pub fn pixel(&self) -> [f64; 2] {
        [
            (self.x1 - self.x0) / self.w as f64,
            (self.y1 - self.y0) / self.h as f64,
        ]
    }

    /// The centre of pixel (i, j).
    pub fn centre(&self, i: usize, j: usize) -> [f64; 2] {
        let [dx, dy] = self.pixel();
        [
            self.x0 + (i as f64 + 0.5) * dx,
            self.y1 - (j as f64 + 0.5) * dy,
        ]
    }

    /// The value of pixel (i, j) (NaN for air).
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.v[j * self.w + i]
    }

    /// The value of the pixel holding the point (x, y); None outside the grid.
    pub fn at_point(&self, x: f64, y: f64) -> Option<f64> {
        let [dx, dy] = self.pixel();
        let i = ((x - self.x0) / dx).floor();
        let j = ((self.y1 - y) / dy).floor();
        if i < 0.0 || j < 0.0 || i >= self.w as f64 || j >= self.h as f64 {
            return None;
        }
        Some(self.at(i as usize, j as usize))
    }
}

/// Interpolates `samples` onto a `w` x `h` grid over `rect` = [xmin, ymin, xmax, ymax].
/// `mirror` (left, right, bottom, top) says which sides of `rect` are closed walls across
/// which the particles are mirrored. Pixels with sum V W below `min_sum` are NaN.
pub fn interpolate(
    samples: &[Sample],
    kernel: Kernel,
    rect: [f64; 4],
    w: usize,
    h: usize,
    mirror: [bool; 4],
    min_sum: f64,
) -> Grid {
    let mut grid = Grid {
        w,
        h,
        x0: rect[0],
        y0: rect[1],
        x1: rect[2],
        y1: rect[3],
        v: vec![f64::NAN; w * h],
        faded: vec![0.0; w * h],
    };
    if w == 0 || h == 0 {
        return grid;
    }
    let [px, py] = grid.pixel();
    let mut sum = vec![0.0f64; w * h];
    let mut acc = vec![0.0f64; w * h];
    let mut fade = vec![0.0f64; w * h];
    let mut splat = |x: f64, y: f64, s: &Sample| {
        let r = 2.0 * s.h;
        // pixels whose centre may lie within r: x0 + (i + 1/2) px in [x - r, x + r]
        let i0 = ((x - r - rect[0]) / px - 0.5).ceil().max(0.0);
        let i1 = ((x + r - rect[0]) / px - 0.5).floor().min(w as f64 - 1.0);
        let j0 = ((rect[3] - y - r) / py - 0.5).ceil().max(0.0);
        let j1 = ((rect[3] - y + r) / py - 0.5).floor().min(h as f64 - 1.0);
        if i1 < i0 || j1 < j0 {
            return;
        }
        for j in j0 as usize..=j1 as usize {
            let cy = rect[3] - (j as f64 + 0.5) * py;
            let row = j * w;
            for i in i0 as usize..=i1 as usize {
                let cx = rect[0] + (i as f64 + 0.5) * px;
                let d = (cx - x).hypot(cy - y);
                if d < r {
                    let wv = kernel.w(d, s.h) * s.vol;
                    sum[row + i] += wv;
                    acc[row + i] += wv * s.value;
                    if s.faded {
                        fade[row + i] += wv;
                    }
                }
            }
        }
    };
    for s in samples {
        if !(s.x.is_finite() && s.y.is_finite() && s.h > 0.0 && s.vol > 0.0) {
            continue;
        }
        let r = 2.0 * s.h;
        // the particle and its images across the closed walls within its support
        let xs = [
            Some(s.x),
            (mirror[0] && s.x - rect[0] < r).then(|| 2.0 * rect[0] - s.x),
            (mirror[1] && rect[2] - s.x < r).then(|| 2.0 * rect[2] - s.x),
        ];
        let ys = [
            Some(s.y),
            (mirror[2] && s.y - rect[1] < r).then(|| 2.0 * rect[1] - s.y),
            (mirror[3] && rect[3] - s.y < r).then(|| 2.0 * rect[3] - s.y),
        ];
        for x in xs.iter().flatten() {
            for y in ys.iter().flatten() {
                splat(*x, *y, s);
            }
        }
    }
    for k in 0..w * h {
        if sum[k] >= min_sum && sum[k] > 0.0 {
            grid.v[k] = acc[k] / sum[k];
            grid.faded[k] = fade[k] / sum[k];
        }
    }
    grid
}

/// The contour of `level` on the grid as segments between points in metres: marching
/// squares over the cells between four pixel centres, a cell with an air pixel left out,
/// a saddle decided by the mean of its four corners.
pub fn contour(grid: &Grid, level: f64) -> Vec<[[f64; 2]; 2]> {
    let mut out = Vec::new();
    if grid.w < 2 || grid.h < 2 || !level.is_finite() {
        return out;
    }
    for j in 0..grid.h - 1 {
        for i in 0..grid.w - 1 {
            // corners counter-clockwise from the lower left: (i, j+1), (i+1, j+1),
            // (i+1, j), (i, j)
            let pts = [(i, j + 1), (i + 1, j + 1), (i + 1, j), (i, j)];
            let v = pts.map(|(a, b)| grid.at(a, b));
            if v.iter().any(|x| !x.is_finite()) {
                continue;
            }
            let p = pts.map(|(a, b)| grid.centre(a, b));
            let above = v.map(|x| x >= level);
            let n_above = above.iter().filter(|&&a| a).count();
            if n_above == 0 || n_above == 4 {
                continue;
            }
            // the crossing on edge e, between corner e and corner e + 1
            let cross = |e: usize| -> [f64; 2] {
                let (a, b) = (e, (e + 1) % 4);
                let t = ((level - v[a]) / (v[b] - v[a])).clamp(0.0, 1.0);
                [
                    p[a][0] + t * (p[b][0] - p[a][0]),
                    p[a][1] + t * (p[b][1] - p[a][1]),
                ]
            };
            let edges: Vec<usize> = (0..4).filter(|&e| above[e] != above[(e + 1) % 4]).collect();
            if edges.len() == 2 {
                out.push([cross(edges[0]), cross(edges[1])]);
            } else {
                // a saddle: corners 0 and 2 on one side, 1 and 3 on the other. If the
                // centre is on the side of corner 0, the contour cuts off corners 1 and 3
                // (edges 0-1 with 1-2, and 2-3 with 3-0); otherwise corners 0 and 2.
                let centre_above = v.iter().sum::<f64>() / 4.0 >= level;
                if centre_above == above[0] {
                    out.push([cross(0), cross(1)]);
                    out.push([cross(2), cross(3)]);
                } else {
                    out.push([cross(3), cross(0)]);
                    out.push([cross(1), cross(2)]);
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A block of particles on a lattice of spacing s over [a, b] x [c, d], with h = 1.2 s.
    fn block(s: f64, rect: [f64; 4], value: impl Fn(f64, f64) -> f64) -> Vec<Sample> {
        let nx = ((rect[2] - rect[0]) / s).round() as usize;
        let ny = ((rect[3] - rect[1]) / s).round() as usize;
        let mut out = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                let x = rect[0] + (i as f64 + 0.5) * s;
                let y = rect[1] + (j as f64 + 0.5) * s;
                out.push(Sample {
                    x,
                    y,
                    h: 1.2 * s,
                    vol: s * s,
                    value: value(x, y),
                    faded: false,
                });
            }
        }
        out
    }

    /// Water of uniform pressure over the lower half of a 1 x 1 m box reads that pressure
    /// everywhere inside it, to the walls (mirrored), and is blank (NaN) above it beyond
    /// a spacing from its surface.
    #[test]
    fn uniform_block_reads_its_pressure_and_air_is_blank() {
        let s = 0.02;
        let parts = block(s, [0.0, 0.0, 1.0, 0.5], |_, _| 1234.5);
        for k in [Kernel::CubicSpline, Kernel::WendlandC2] {
            let g = interpolate(
                &parts,
                k,
                [0.0, 0.0, 1.0, 1.0],
                200,
                200,
                [true, true, true, false],
                0.5,
            );
            let mut wet = 0;
            for j in 0..g.h {
                for i in 0..g.w {
                    let [x, y] = g.centre(i, j);
                    let v = g.at(i, j);
                    if y < 0.5 - 0.5 * s {
                        assert!(
                            (v - 1234.5).abs() < 1e-9,
                            "pixel at ({x:.3}, {y:.3}) reads {v}"
                        );
                        wet += 1;
                    } else if y > 0.5 + s {
                        assert!(v.is_nan(), "air at ({x:.3}, {y:.3}) reads {v}");
                    }
                }
            }
            assert!(wet > 200 * 90, "{wet} wet pixels");
            // the corners on the walls are water (the mirror images fill them)
            assert!(g.at(0, g.h - 1).is_finite() && g.at(g.w - 1, g.h - 1).is_finite());
        }
    }

    /// A hydrostatic pressure reads within half a percent of rho g (H - y) inside.
    #[test]
    fn hydrostatic_block_reads_its_gradient() {
        let s = 0.01;
        let p = |y: f64| 1000.0 * 9.81 * (0.4 - y);
        let parts = block(s, [0.0, 0.0, 0.5, 0.4], |_, y| p(y));
        let g = interpolate(
            &parts,
            Kernel::CubicSpline,
            [0.0, 0.0, 0.5, 0.5],
            100,
            100,
            [true, true, true, false],
            0.5,
        );
        for j in 0..g.h {
            for i in 0..g.w {
                let [x, y] = g.centre(i, j);
                if y > 3.0 * s && y < 0.4 - 3.0 * s {
                    let v = g.at(i, j);
                    assert!(
                        (v - p(y)).abs() < 0.005 * p(0.0),
                        "({x:.3}, {y:.3}): {v} against {}",
                        p(y)
                    );
                }
            }
        }
        // the surface: water just below 0.4, air a spacing above
        assert!(g.at_point(0.25, 0.395).unwrap().is_finite());
        assert!(g.at_point(0.25, 0.415).unwrap().is_nan());
    }

    /// The C = 0.5 contour of a step from salt (x < 0.3) to fresh lies on the step, and
    /// a field without the level has no contour.
    #[test]
    fn contour_of_a_step_lies_on_the_step() {
        let s = 0.01;
        let parts = block(
            s,
            [0.0, 0.0, 1.0, 0.4],
            |x, _| if x < 0.3 { 1.0 } else { 0.0 },
        );
        let g = interpolate(
            &parts,
            Kernel::CubicSpline,
            [0.0, 0.0, 1.0, 0.5],
            250,
            125,
            [true, true, true, false],
            0.5,
        );
        let segs = contour(&g, 0.5);
        assert!(!segs.is_empty());
        let mut ymin = f64::INFINITY;
        let mut ymax = f64::NEG_INFINITY;
        for seg in &segs {
            for q in seg {
                assert!(
                    (q[0] - 0.3).abs() < 0.25 * s,
                    "contour point at x = {}",
                    q[0]
                );
                ymin = ymin.min(q[1]);
                ymax = ymax.max(q[1]);
            }
        }
        // it runs from the floor to the water's surface, and not into the air
        assert!(ymin < 0.01 && ymax > 0.39 && ymax < 0.41, "{ymin} {ymax}");
        assert!(contour(&g, 1.5).is_empty());
    }

    /// A diagonal step: the contour follows the line x + y = 0.495 (midway between two
    /// diagonals of the lattice, x + y = 0.49 salt and 0.50 fresh).
    #[test]
    fn contour_of_a_diagonal_step_follows_it() {
        let s = 0.01;
        let parts = block(
            s,
            [0.0, 0.0, 0.5, 0.5],
            |x, y| {
                if x + y < 0.5 {
                    1.0
                } else {
                    0.0
                }
            },
        );
        let g = interpolate(
            &parts,
            Kernel::WendlandC2,
            [0.0, 0.0, 0.5, 0.5],
            100,
            100,
            [true; 4],
            0.5,
        );
        let segs = contour(&g, 0.5);
        assert!(segs.len() > 100, "{} segments", segs.len());
        // away from the walls (whose mirror images bend it to meet them square), within
        // a third of a spacing of the step
        let mut checked = 0;
        for seg in &segs {
            for q in seg {
                if q.iter().all(|&c| c > 2.4 * s && c < 0.5 - 2.4 * s) {
                    let d = (q[0] + q[1] - 0.495).abs() / 2f64.sqrt();
                    assert!(d < s / 3.0, "contour point {q:?} is {d} m off the step");
                    checked += 1;
                }
            }
        }
        assert!(checked > 100, "{checked} points checked");
    }
}
