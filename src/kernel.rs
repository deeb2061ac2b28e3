//! The SPH kernels in 2D, both with support 2h: the cubic spline of eq 12 (alpha_d =
//! 15 / (7 pi h^2), the paper's) and the Wendland C2 (alpha_d = 7 / (4 pi h^2)), whose
//! Fourier transform is positive so that particles do not pair (a departure from the paper;
//! `numerics.kernel`, docs/method.md).

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// eta^2 / h^2 of the regularised 1 / (r^2 + eta^2) in the Laplacian, dispersion and
/// viscous sums (both paths; shaders/common/walls.wgsl ETA2).
pub const ETA2: f64 = 1e-6;

/// Which kernel a scene uses (`numerics.kernel`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Kernel {
    /// Eq 12, the paper's kernel (the default).
    #[default]
    CubicSpline,
    /// Wendland C2: W = 7 / (4 pi h^2) (1 - q/2)^4 (1 + 2q), q = r / h < 2.
    WendlandC2,
}

impl Kernel {
    /// The id the GPU reads (Params.kernel, shaders/common/types.wgsl).
    pub fn gpu_id(self) -> u32 {
        match self {
            Kernel::CubicSpline => 0,
            Kernel::WendlandC2 => 1,
        }
    }

    /// W(r, h).
    #[inline]
    pub fn w(self, r: f64, h: f64) -> f64 {
        self.w_and_dw_dr(r, h).0
    }

    /// dW/dr (r, h); grad_i W_ij = (x_ij / r) dW/dr.
    #[inline]
    pub fn dw_dr(self, r: f64, h: f64) -> f64 {
        self.w_and_dw_dr(r, h).1
    }

    /// (W, dW/dr) at (r, h), with one division: the pair loops need both.
    #[inline]
    pub fn w_and_dw_dr(self, r: f64, h: f64) -> (f64, f64) {
        let inv_h = 1.0 / h;
        let q = r * inv_h;
        if q >= 2.0 {
            return (0.0, 0.0);
        }
        match self {
            Kernel::CubicSpline => {
                let a = 15.0 / (7.0 * PI) * inv_h * inv_h;
                if q < 1.0 {
                    (
                        a * (2.0 / 3.0 - q * q + 0.5 * q * q * q),
                        a * inv_h * (-2.0 * q + 1.5 * q * q),
                    )
                } else {
                    let t = 2.0 - q;
                    (a * t * t * t / 6.0, -a * inv_h * 0.5 * t * t)
                }
            }
            Kernel::WendlandC2 => {
                let a = 7.0 / (4.0 * PI) * inv_h * inv_h;
                let t = 1.0 - 0.5 * q;
                let t3 = t * t * t;
                (a * t3 * t * (2.0 * q + 1.0), -5.0 * a * inv_h * q * t3)
            }
        }
    }
}

/// Geometric sum g_full = -sum_j V_j r dW/dr / (r^2 + eta^2) over a full lattice of
/// spacings (sx, sy), times h^2 (it scales as 1/h^2). Used by the threshold-free
/// free-surface rule to tell how much of a particle's support is missing. It is sensitive
/// to the lattice (3 % between h = 1.2 dx and 1.15 dx), so it is computed for the lattice
/// each medium is seeded on.
pub fn full_geometric_sum_h2(k: Kernel, sx_over_h: f64, sy_over_h: f64) -> f64 {
    let eta2 = 1e-6;
    lattice_neighbours(sx_over_h, sy_over_h)
        .map(|(_, _, r)| -sx_over_h * sy_over_h * r * k.dw_dr(r, 1.0) / (r * r + eta2))
        .sum()
}

/// The points (x, y, r) of a lattice of spacings (sx, sy) around a particle at its origin
/// (the particle itself left out) that can lie within the support 2 of h = 1.
fn lattice_neighbours(sx: f64, sy: f64) -> impl Iterator<Item = (f64, f64, f64)> {
    let nx = (2.0 / sx).ceil() as i64 + 1;
    let ny = (2.0 / sy).ceil() as i64 + 1;
    (-nx..=nx)
        .flat_map(move |i| (-ny..=ny).map(move |j| (i, j)))
        .filter(|&(i, j)| i != 0 || j != 0)
        .map(move |(i, j)| {
            let (x, y) = (i as f64 * sx, j as f64 * sy);
            (x, y, (x * x + y * y).sqrt())
        })
}

/// The lattice stiffness of the kernel sum, K = the largest eigenvalue over wave vectors q
/// of M(q) = sum_j V_j H_j (1 - cos q.x_j), times h^2: H_j is the Hessian of W at x_j on a
/// square lattice of spacing s (V_j = s^2), so M(q) is the stiffness of sum_j V_j W_ij
/// against the particles' displacement in the mode q. The symmetric pressure gradient's
/// repulsive part 2 (p_i / rho_i) sum_j V_j grad_i W_ij makes it a spring of stiffness
/// 2 (p / rho) K / h^2, integrated explicitly by the correction: the step's gain on it is
/// a = dt^2 s (2 p / rho) K / h^2 (s the drag factor), and above a = 2 a displaced
/// particle overshoots (docs/method.md, "The repulsion's gain"). About 2.32 for the cubic spline and
/// 3.03 for the Wendland C2 at h = 1.2 s; for open water (s = 1, p = rho g H) a = 2 is
/// dt = h / sqrt(K g H), 0.66 h / sqrt(g H) for the cubic spline.
pub fn repulsion_stiffness(k: Kernel, s_over_h: f64) -> f64 {
    let d = 1e-6;
    let terms: Vec<(f64, f64, [f64; 3])> = lattice_neighbours(s_over_h, s_over_h)
        .filter(|&(_, _, r)| r < 2.0)
        .map(|(x, y, r)| {
            let d1 = k.dw_dr(r, 1.0);
            let d2 = (k.dw_dr(r + d, 1.0) - k.dw_dr(r - d, 1.0)) / (2.0 * d);
            let (ex, ey) = (x / r, y / r);
            let v = s_over_h * s_over_h;
            // V (W'' e e^T + W'/r (I - e e^T)): xx, xy, yy
            let t = d1 / r;
            let h = [
                v * (d2 * ex * ex + t * (1.0 - ex * ex)),
                v * (d2 - t) * ex * ey,
                v * (d2 * ey * ey + t * (1.0 - ey * ey)),
            ];
            (x / s_over_h, y / s_over_h, h)
        })
        .collect();
    // q over the quarter Brillouin zone [0, pi]^2 per spacing (the sum is even in q)
    let n = 96;
    let mut best: f64 = 0.0;
    for a in 0..=n {
        for b in 0..=n {
            let (qx, qy) = (PI * a as f64 / n as f64, PI * b as f64 / n as f64);
            let mut m = [0.0; 3];
            for (i, j, h) in &terms {
                let c = 1.0 - (qx * i + qy * j).cos();
                m[0] += c * h[0];
                m[1] += c * h[1];
                m[2] += c * h[2];
            }
            let mean = 0.5 * (m[0] + m[2]);
            let dev = (0.25 * (m[0] - m[2]).powi(2) + m[1] * m[1]).sqrt();
            best = best.max(mean + dev);
        }
    }
    best
}

/// Lattice calibration (a, b) of the tensor pair form a e.D.e - b tr D of anisotropic
/// dispersion. In the continuum a = 4, b = 1 make the SPH operator exact for a diagonal
/// tensor; a square lattice at h = 1.2 dx under-resolves the kernel's fourth moments (the
/// sums of G r^2 e_x^4 and G r^2 e_x^2 e_y^2 read 0.79 and 0.20 against 3/4 and 1/4, with
/// G = -W'/r V), which left the transverse spreading 17 % low at an anisotropy of 2.5. Solving
/// 1/2 sum G r^2 (a e.D.e - b tr D) e_x^2 = D_11 on the seeding lattice gives
/// a = 2 / (S4 - S22), b = a S22 / S2 (about 3.37 and 0.68 at h = 1.2 dx).
pub fn dispersion_calibration(k: Kernel, sx_over_h: f64, sy_over_h: f64) -> [f64; 2] {
    let (mut s2, mut s4, mut s22) = (0.0, 0.0, 0.0);
    for (x, y, r) in lattice_neighbours(sx_over_h, sy_over_h) {
        let g = -k.dw_dr(r, 1.0) / r * sx_over_h * sy_over_h;
        let (ex, ey) = (x / r, y / r);
        // averaged over the two axes, for lattices with sx != sy
        s2 += g * r * r * 0.5 * (ex * ex + ey * ey);
        s4 += g * r * r * 0.5 * (ex.powi(4) + ey.powi(4));
        s22 += g * r * r * ex * ex * ey * ey;
    }
    let a = 2.0 / (s4 - s22);
    [a, a * s22 / s2]
}

#[cfg(test)]
mod tests {
    use super::*;

    const KERNELS: [Kernel; 2] = [Kernel::CubicSpline, Kernel::WendlandC2];

    /// Sum of V W over a square lattice, and of V grad W, at `centre` (in spacings); at
    /// eps = 1 and 0.39 the lattice spacing is dx/sqrt(eps) and h = 1.2 dx/sqrt(eps), so the
    /// ratio is the same, but the absolute scale differs: both must hold.
    fn lattice_sums(k: Kernel, dx0: f64, eps: f64, centre: [f64; 2]) -> (f64, f64, f64) {
        let s = dx0 / eps.sqrt();
        let h = 1.2 * s;
        let (mut sum, mut gx, mut gy) = (0.0, 0.0, 0.0);
        for i in -5i64..=5 {
            for j in -5i64..=5 {
                let (x, y) = ((i as f64 - centre[0]) * s, (j as f64 - centre[1]) * s);
                let r = (x * x + y * y).sqrt();
                sum += s * s * k.w(r, h);
                if r > 0.0 {
                    gx += s * s * k.dw_dr(r, h) * x / r;
                    gy += s * s * k.dw_dr(r, h) * y / r;
                }
            }
        }
        (sum, gx * h, gy * h)
    }

    #[test]
    fn kernel_sum_is_one_and_gradient_sum_zero_on_lattice() {
        for eps in [1.0, 0.39] {
            // an off-lattice centre, so the sum is tested away from symmetry too
            let (sum, gx, gy) = lattice_sums(Kernel::CubicSpline, 0.005, eps, [0.3, -0.1]);
            // 0.5 %: the bound; the cubic spline at h = 1.2 dx reproduces a constant
            // to about 0.1 % on a square lattice, off-centre.
            assert!((sum - 1.0).abs() < 5e-3, "eps {eps}: kernel sum {sum}");
            // The gradient of a constant, made dimensionless by h: lattice symmetry breaks
            // only by the off-centre shift; 1e-2 of the scale 1 of h |grad W| sums.
            assert!(
                gx.abs() < 1e-2 && gy.abs() < 1e-2,
                "eps {eps}: grad sum {gx} {gy}"
            );
            // The Wendland C2 at h = 1.2 dx over-reads a square lattice at its sites by
            // 1.80 % (the figure docs/method.md gives for why its water leaves the square
            // lattice at once): 1.7-1.9 % tells that it is this kernel at this h.
            let (sum, gx, gy) = lattice_sums(Kernel::WendlandC2, 0.005, eps, [0.0, 0.0]);
            assert!((0.017..0.019).contains(&(sum - 1.0)), "eps {eps}: {sum}");
            // on a site the gradient sum vanishes by symmetry, to round-off
            assert!(gx.abs() < 1e-12 && gy.abs() < 1e-12, "{gx} {gy}");
        }
    }

    #[test]
    fn dispersion_calibration_reproduces_a_diagonal_tensor_on_its_lattice() {
        // 1/2 sum_j G r^2 (a e.D.e - b tr D) e_x e_x = D_11 (and e_y e_y: D_22) on the square
        // lattice the calibration was solved on, for each kernel: 1e-12 relative, round-off
        let (d1, d2) = (2.5, 1.0);
        for k in KERNELS {
            let s = 1.0 / 1.2;
            let [a, b] = dispersion_calibration(k, s, s);
            let (mut xx, mut yy) = (0.0, 0.0);
            for (x, y, r) in lattice_neighbours(s, s) {
                let g = -k.dw_dr(r, 1.0) / r * s * s;
                let (ex, ey) = (x / r, y / r);
                let f = 0.5 * g * r * r * (a * (d1 * ex * ex + d2 * ey * ey) - b * (d1 + d2));
                xx += f * ex * ex;
                yy += f * ey * ey;
            }
            assert!((xx - d1).abs() < 1e-12 * d1, "{k:?}: {xx} against {d1}");
            assert!((yy - d2).abs() < 1e-12 * d1, "{k:?}: {yy} against {d2}");
        }
    }

    #[test]
    fn repulsion_stiffness_predicts_the_open_water_step_limit() {
        // Open water at rest blew up at 0.66 h / sqrt(g H) and held at 0.6 (tests/physics.rs,
        // timestep::HARD): the repulsion's gain a = 2 there is dt = h / sqrt(K g H), so the
        // cubic spline's K must put 1 / sqrt(K) in (0.60, 0.66]; it reads 0.657.
        let k = repulsion_stiffness(Kernel::CubicSpline, 1.0 / 1.2);
        let c = 1.0 / k.sqrt();
        assert!((0.60..=0.66).contains(&c), "K {k}, critical factor {c}");
        // the Wendland's largest mode is alternate rows moving apart (q = (0, pi)), 3.03
        let w = repulsion_stiffness(Kernel::WendlandC2, 1.0 / 1.2);
        assert!((3.0..3.06).contains(&w), "{w}");
    }

    #[test]
    fn kernel_integrates_to_one() {
        for k in KERNELS {
            // radial integral of W over the plane, midpoint rule, should be 1 to 1e-6
            let h = 0.7;
            let n = 200_000;
            let dr = 2.0 * h / n as f64;
            let total: f64 = (0..n)
                .map(|m| {
                    let r = (m as f64 + 0.5) * dr;
                    2.0 * PI * r * k.w(r, h) * dr
                })
                .sum();
            assert!((total - 1.0).abs() < 1e-6, "{k:?}: {total}");
        }
    }

    #[test]
    fn derivative_matches_finite_difference() {
        for k in KERNELS {
            let h = 0.01;
            // past the support's edge too, where both must vanish
            for m in 1..45 {
                let r = m as f64 * 0.05 * h;
                let fd = (k.w(r + 1e-9, h) - k.w(r - 1e-9, h)) / 2e-9;
                let d = k.dw_dr(r, h);
                assert!(
                    (fd - d).abs() < 1e-4 * k.w(0.0, h) / h,
                    "{k:?} r/h {} fd {fd} d {d}",
                    r / h
                );
            }
        }
    }
}
