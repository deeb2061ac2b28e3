//! Counting-sort neighbour grid (the CPU twin of grid_count, prefix_sum and grid_scatter).
//!
//! Count: each particle's cell gets an atomic-style increment whose old value is the
//! particle's rank in its cell. Scan: an exclusive prefix sum of the counts gives each
//! cell's start. Scatter: particle i goes to start[cell] + rank. A dead particle's key is
//! one past the last cell, so the sort moves it to the end.

use crate::scene::{Params, DEAD};

/// Cell size margin over 2 h_max: the grid is built at x^n and searched at x*, which has
/// moved by dt |u| / eps, far less than 5 % of a cell in any stable step.
pub const CELL_MARGIN: f64 = 1.05;

#[derive(Debug, Clone)]
pub struct Grid {
    pub origin: [f64; 2],
    pub cell: f64,
    pub nx: usize,
    pub ny: usize,
    /// start[c] .. start[c + 1] are the sorted indices of cell c; len nx * ny + 2 (the
    /// last bucket holds dead particles).
    pub start: Vec<u32>,
}

impl Grid {
    /// The simulation's grid over the domain: cells of 2 h_max times CELL_MARGIN, so that
    /// the 3 x 3 block around a particle holds every neighbour (both paths use it).
    pub fn for_params(p: &Params) -> Grid {
        Grid::new(p.domain_min, p.domain_max, 2.0 * p.h_max * CELL_MARGIN)
    }

    /// A grid over the domain, padded by one cell each side, with cells of at least `cell`.
    pub fn new(min: [f64; 2], max: [f64; 2], cell: f64) -> Grid {
        let origin = [min[0] - cell, min[1] - cell];
        let nx = (((max[0] - min[0]) / cell).ceil() as usize + 2).max(1);
        let ny = (((max[1] - min[1]) / cell).ceil() as usize + 2).max(1);
        Grid {
            origin,
            cell,
            nx,
            ny,
            start: vec![0; nx * ny + 2],
        }
    }

    pub fn cells(&self) -> usize {
        self.nx * self.ny
    }

    /// Cell coordinates of a point, clamped to the grid.
    #[inline]
    pub fn coords(&self, x: f64, y: f64) -> (usize, usize) {
        let cx = ((x - self.origin[0]) / self.cell).floor();
        let cy = ((y - self.origin[1]) / self.cell).floor();
        let cx = if cx.is_nan() {
            0.0
        } else {
            cx.clamp(0.0, (self.nx - 1) as f64)
        };
        let cy = if cy.is_nan() {
            0.0
        } else {
            cy.clamp(0.0, (self.ny - 1) as f64)
        };
        (cx as usize, cy as usize)
    }

    #[inline]
    pub fn key(&self, x: f64, y: f64, kind: u32) -> u32 {
        if kind == DEAD {
            return self.cells() as u32;
        }
        let (cx, cy) = self.coords(x, y);
        (cy * self.nx + cx) as u32
    }

    /// Counting sort by cell: returns the permutation (new k takes old order[k]) and fills
    /// `start`. The order within a cell is the order of the particles before the sort, as a
    /// sequential atomic count gives.
    pub fn sort(&mut self, x: &[f64], y: &[f64], kind: &[u32]) -> Vec<u32> {
        let n = x.len();
        let nb = self.cells() + 1;
        let mut count = vec![0u32; nb];
        let mut key = vec![0u32; n];
        let mut rank = vec![0u32; n];
        for i in 0..n {
            let k = self.key(x[i], y[i], kind[i]);
            key[i] = k;
            rank[i] = count[k as usize];
            count[k as usize] += 1;
        }
        exclusive_scan(&count, &mut self.start);
        let mut order = vec![0u32; n];
        for i in 0..n {
            order[(self.start[key[i] as usize] + rank[i]) as usize] = i as u32;
        }
        order
    }

    /// Number of live (not dead) particles after a sort.
    pub fn live(&self) -> usize {
        self.start[self.cells()] as usize
    }

    /// Calls f(range) for the contiguous index ranges (one per cell row) of the cells that
    /// meet the square of half-width `ext` around the point: every particle binned
    /// within `ext` of it in each coordinate.
    #[inline]
    pub fn for_span(&self, x: f64, y: f64, ext: f64, mut f: impl FnMut(std::ops::Range<usize>)) {
        let (x0, y0) = self.coords(x - ext, y - ext);
        let (x1, y1) = self.coords(x + ext, y + ext);
        for row in y0..=y1 {
            let a = self.start[row * self.nx + x0] as usize;
            let b = self.start[row * self.nx + x1 + 1] as usize;
            f(a..b);
        }
    }

    /// Calls f(range) for the three contiguous index ranges (one per cell row) of the 3x3
    /// block of cells around the point.
    #[inline]
    pub fn for_block(&self, x: f64, y: f64, mut f: impl FnMut(std::ops::Range<usize>)) {
        let (cx, cy) = self.coords(x, y);
        let x0 = cx.saturating_sub(1);
        let x1 = (cx + 1).min(self.nx - 1);
        let y0 = cy.saturating_sub(1);
        let y1 = (cy + 1).min(self.ny - 1);
        for row in y0..=y1 {
            let a = self.start[row * self.nx + x0] as usize;
            let b = self.start[row * self.nx + x1 + 1] as usize;
            f(a..b);
        }
    }
}

/// Exclusive prefix sum: out[0] = 0, out[k+1] = out[k] + v[k]; out has len v.len() + 1.
pub fn exclusive_scan(v: &[u32], out: &mut Vec<u32>) {
    out.clear();
    out.reserve(v.len() + 1);
    let mut s = 0u32;
    out.push(0);
    for &c in v {
        s += c;
        out.push(s);
    }
}

/// hb / h at a list build: a particle's h may grow by this much (entering a porosity ramp)
/// before a neighbour list must be rebuilt.
pub const HB_SLACK: f64 = 1.02;

/// Visits the neighbour candidates of fluid particle i at the positions (x, y), hb = HB_SLACK
/// h at the build, binned in `grid` up to `spread` away (0 at the sort): every real particle
/// and wall ghost within (hb_i + hb_j) CELL_MARGIN, as (j, its image). The CPU path's list
/// (`cpu::neighbours::Candidates`) and the GPU path's list sizing both take these:
/// `per_image` is called once for each image, and `f` with each candidate and that image's
/// value.
#[allow(clippy::too_many_arguments)]
pub fn visit_candidates<T: Copy>(
    params: &Params,
    grid: &Grid,
    x: &[f64],
    y: &[f64],
    hb: &[f64],
    i: usize,
    spread: f64,
    mut per_image: impl FnMut(&crate::walls::Image) -> T,
    mut f: impl FnMut(usize, T),
) {
    let (xi, yi, hi) = (x[i], y[i], hb[i]);
    let mut imgs = [crate::walls::Image::IDENTITY; 9];
    let k = crate::walls::images(params, xi, yi, (hi + params.h_max) * CELL_MARGIN, &mut imgs);
    for img in &imgs[..k] {
        let (qx, qy) = img.point(xi, yi);
        let ident = img.is_identity();
        let v = per_image(img);
        let visit = |r: std::ops::Range<usize>| {
            for j in r {
                if ident && j == i {
                    continue;
                }
                let (dx, dy) = (qx - x[j], qy - y[j]);
                let reach = (hi + hb[j]) * CELL_MARGIN;
                if dx * dx + dy * dy < reach * reach {
                    f(j, v);
                }
            }
        };
        if spread > 0.0 {
            let ext = (hi + HB_SLACK * params.h_max) * CELL_MARGIN + spread;
            grid.for_span(qx, qy, ext, visit);
        } else {
            grid.for_block(qx, qy, visit);
        }
    }
}

/// The most neighbour candidates (`visit_candidates`) a fluid particle has at the
/// positions (x, y) with smoothing lengths h, binned in `grid` there: the CPU path's
/// list's longest, which the GPU path sizes its list slots by.
pub fn most_candidates(
    params: &Params,
    grid: &Grid,
    x: &[f64],
    y: &[f64],
    h: &[f64],
    kind: &[u32],
) -> usize {
    let hb: Vec<f64> = h.iter().map(|&v| HB_SLACK * v).collect();
    (0..x.len())
        .filter(|&i| kind[i] == crate::scene::FLUID)
        .map(|i| {
            let mut count = 0;
            visit_candidates(params, grid, x, y, &hb, i, 0.0, |_| (), |_, ()| count += 1);
            count
        })
        .max()
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64) / ((1u64 << 53) as f64)
    }

    /// The grid finds every pair within the radius, as brute force does, for random
    /// particles including ones on the domain edge and with empty cells.
    #[test]
    fn grid_neighbours_equal_brute_force() {
        let mut seed = 7u64;
        for &(n, radius) in &[(0usize, 0.1), (1, 0.1), (300, 0.05), (2000, 0.03)] {
            let (min, max) = ([0.0, 0.0], [1.0, 0.5]);
            let mut x: Vec<f64> = (0..n).map(|_| lcg(&mut seed)).collect();
            let mut y: Vec<f64> = (0..n).map(|_| 0.5 * lcg(&mut seed)).collect();
            // some on the edges and corners exactly, and a cluster that leaves cells empty
            for k in 0..n.min(8) {
                x[k] = if k % 2 == 0 { 0.0 } else { 1.0 };
                y[k] = if k / 2 % 2 == 0 { 0.0 } else { 0.5 };
            }
            let kind = vec![0u32; n];
            let mut grid = Grid::new(min, max, radius);
            let order = grid.sort(&x, &y, &kind);
            assert_eq!(grid.live(), n);
            let mut seen = vec![false; n];
            for &o in &order {
                assert!(!seen[o as usize]);
                seen[o as usize] = true;
            }
            let sx: Vec<f64> = order.iter().map(|&o| x[o as usize]).collect();
            let sy: Vec<f64> = order.iter().map(|&o| y[o as usize]).collect();
            for i in 0..n {
                let mut found = Vec::new();
                grid.for_block(sx[i], sy[i], |r| {
                    for j in r {
                        if (sx[i] - sx[j]).hypot(sy[i] - sy[j]) < radius {
                            found.push(j);
                        }
                    }
                });
                found.sort();
                let brute: Vec<usize> = (0..n)
                    .filter(|&j| (sx[i] - sx[j]).hypot(sy[i] - sy[j]) < radius)
                    .collect();
                assert_eq!(found, brute, "particle {i}");
            }
        }
    }

    #[test]
    fn dead_particles_sort_to_the_end() {
        let x = vec![0.5, 0.1, 0.9, 0.3];
        let y = vec![0.5, 0.1, 0.9, 0.3];
        let kind = vec![0, DEAD, 0, DEAD];
        let mut grid = Grid::new([0.0, 0.0], [1.0, 1.0], 0.25);
        let order = grid.sort(&x, &y, &kind);
        assert_eq!(grid.live(), 2);
        assert!(order[2..].iter().all(|&o| kind[o as usize] == DEAD));
    }

    #[test]
    fn scan_of_counts() {
        let mut out = Vec::new();
        exclusive_scan(&[3, 0, 2, 5], &mut out);
        assert_eq!(out, vec![0, 3, 3, 5, 10]);
    }
}
