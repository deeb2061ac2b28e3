//! Neighbour candidates, built after the sort (the CPU counterpart of
//! shaders/neighbours.wgsl): every real particle and wall ghost within (hb_i + hb_j) times
//! the cell margin of a fluid particle, hb = HB_SLACK h at the build. The predictor (at
//! x^n), the divergence (at x*) and the salinity transport (at x^{n+1}) loop over this list
//! and keep the pairs within 2 h_ij at their own positions, instead of searching the grid
//! three times.
//!
//! The list holds every pair at positions x and smoothing lengths h as long as the
//! particles and their kinds are those of the build, no h has grown past its hb and no
//! particle has moved more than (CELL_MARGIN - 1) of the smallest hb, and of h_max, since
//! the build (two particles closing in, each by that much: a pair within 2 h_ij <= 2 h_max
//! then was within 2 h_max CELL_MARGIN, one grid cell, and within (hb_i + hb_j)
//! CELL_MARGIN at the build): `holds` checks exactly that, and the step rebuilds the list
//! where it fails (`CpuSim::step_with`).

use super::grid::Grid;
use super::walls::{images, Image};
use super::{At, Nb, CELL_MARGIN};
use crate::scene::{Params, DEAD, FLUID};

/// Bits of an entry that hold j; the image code is above them.
const J_MASK: u32 = 0x0fff_ffff;

pub use crate::grid::HB_SLACK;

#[derive(Debug, Clone, Default)]
pub struct Candidates {
    /// Every image a particle of this scene can see (the identity first), so that an
    /// entry's image is a 4-bit code into it.
    table: Vec<Image>,
    chunk_len: usize,
    span: Vec<(u32, u32)>,
    chunks: Vec<Vec<u32>>,
    /// Positions, hb and kinds at the build.
    xb: Vec<f64>,
    yb: Vec<f64>,
    hb: Vec<f64>,
    kind: Vec<u32>,
    /// (CELL_MARGIN - 1) times the smallest hb of a live particle, or h_max where that is
    /// smaller (uniform h: hb = HB_SLACK h_max would let a pair at the build lie just past
    /// the grid's block).
    reach: f64,
}

impl Candidates {
    /// Particle i's candidates: j | image code << 28.
    #[inline]
    fn of(&self, i: usize) -> &[u32] {
        let (a, b) = self.span[i];
        &self.chunks[i / self.chunk_len][a as usize..b as usize]
    }

    /// The most candidates any particle has.
    pub fn max_len(&self) -> usize {
        self.span
            .iter()
            .map(|&(a, b)| (b - a) as usize)
            .max()
            .unwrap_or(0)
    }

    /// Whether the list holds every pair within 2 h_ij at positions x, y and smoothing
    /// lengths h, with `extra` more displacement to come (0 for a check at the positions
    /// themselves).
    pub fn holds(&self, x: &[f64], y: &[f64], h: &[f64], kind: &[u32], extra: f64) -> bool {
        // a particle added, removed or changed in kind (an inflow particle turned fluid has
        // no candidates yet)
        if self.kind != kind {
            return false;
        }
        let mut d2: f64 = 0.0;
        // fluid particles and their neighbours (inflow particles too) move
        for i in 0..x.len() {
            if kind[i] == DEAD {
                continue;
            }
            if h[i] > self.hb[i] {
                return false;
            }
            let (dx, dy) = (x[i] - self.xb[i], y[i] - self.yb[i]);
            d2 = d2.max(dx * dx + dy * dy);
        }
        d2.sqrt() + extra <= self.reach
    }

    /// Rebuilds the list for the particles at x, y with smoothing lengths h, found in
    /// `grid`, which binned them where they were up to `spread` away (0 at the sort: the
    /// 3x3 block around each particle holds every candidate the list needs; a rebuild
    /// within a step searches the cells within the reach plus the spread, so that it
    /// finds every pair however far the particles moved since the sort); only fluid
    /// particles get candidates.
    #[allow(clippy::too_many_arguments)]
    pub fn build(
        &mut self,
        params: &Params,
        grid: &Grid,
        x: &[f64],
        y: &[f64],
        h: &[f64],
        kind: &[u32],
        spread: f64,
    ) {
        let hb: Vec<f64> = h.iter().map(|&v| HB_SLACK * v).collect();
        self.build_hb(params, grid, x, y, hb, kind, spread);
    }

    /// The positions, hb and kinds of the last build: with the grid sorted at those
    /// positions, `build_hb` from them gives this list again, entry for entry (a
    /// checkpoint keeps them so that a resumed run is the run it continues).
    pub fn build_state(&self) -> crate::backend::SortState {
        crate::backend::SortState {
            x: self.xb.clone(),
            y: self.yb.clone(),
            hb: self.hb.clone(),
            kind: self.kind.clone(),
        }
    }

    /// `build` with hb given (HB_SLACK h at the build).
    #[allow(clippy::too_many_arguments)]
    pub fn build_hb(
        &mut self,
        params: &Params,
        grid: &Grid,
        x: &[f64],
        y: &[f64],
        hb: Vec<f64>,
        kind: &[u32],
        spread: f64,
    ) {
        let n = x.len();
        assert!(
            n <= J_MASK as usize,
            "neighbour entries hold at most 2^28 particles"
        );
        if self.table.is_empty() {
            // a point inside, with unlimited reach: every closed wall and corner
            let c = [
                0.5 * (params.domain_min[0] + params.domain_max[0]),
                0.5 * (params.domain_min[1] + params.domain_max[1]),
            ];
            let mut all = [Image::IDENTITY; 9];
            let k = images(params, c[0], c[1], f64::INFINITY, &mut all);
            self.table = all[..k].to_vec();
        }
        self.xb.clear();
        self.xb.extend_from_slice(x);
        self.yb.clear();
        self.yb.extend_from_slice(y);
        self.hb = hb;
        self.kind.clear();
        self.kind.extend_from_slice(kind);
        let hb_min = (0..n)
            .filter(|&i| kind[i] != DEAD)
            .map(|i| self.hb[i])
            .fold(f64::INFINITY, f64::min);
        self.reach = (CELL_MARGIN - 1.0) * hb_min.min(params.h_max);
        let hb = &self.hb;
        let table = &self.table;
        let code = |img: &Image| {
            table
                .iter()
                .position(|t| t == img)
                .expect("every image is in the scene's table") as u32
        };
        let chunk = super::range_len(n);
        let mut bufs = std::mem::take(&mut self.chunks);
        let spans = super::par_ranges_with(n, chunk, &mut bufs, |range, list: &mut Vec<u32>| {
            list.clear();
            let mut spans = Vec::with_capacity(range.len());
            for i in range {
                let before = list.len() as u32;
                if kind[i] == FLUID {
                    let img_code = |img: &Image| code(img) << 28;
                    let entry = |j, c| list.push(j as u32 | c);
                    crate::grid::visit_candidates(
                        params, grid, x, y, hb, i, spread, img_code, entry,
                    );
                }
                spans.push((before, list.len() as u32));
            }
            spans
        });
        self.chunks = bufs;
        self.chunk_len = chunk;
        self.span.clear();
        for s in spans {
            self.span.extend_from_slice(&s);
        }
    }
}

/// Visits every neighbour j of particle i (real particles and wall ghosts) within 2 h_ij
/// (r > 0) at the positions `at`, from the candidates: the same pairs as
/// `super::for_neighbours`, in the order of the search at x^n.
#[inline]
pub fn for_candidates(params: &Params, cand: &Candidates, i: usize, at: At, mut f: impl FnMut(Nb)) {
    for &e in cand.of(i) {
        let j = (e & J_MASK) as usize;
        let img = &cand.table[(e >> 28) as usize];
        if let Some(nb) = super::pair(params, at, i, j, img) {
            f(nb);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Case, Scene};

    /// The shared count (`grid::most_candidates`), which sizes the GPU's list slots, is the
    /// CPU list's longest: for scenes with every kind of wall, an inflow zone, porosity
    /// ramps and a sea, sorted as the step sorts them.
    #[test]
    fn the_shared_count_is_the_cpu_lists_longest() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases");
        for name in [
            "recharge_mound",
            "jump_vertical",
            "sea_rest",
            "dam_break",
            "upconing_box",
        ] {
            let case = Case::load(&dir.join(format!("{name}.json"))).expect("a shipped case");
            let scene = Scene::from_case(&case).expect("it seeds");
            let (p, pt) = (&scene.params, &scene.particles);
            let mut grid = Grid::for_params(p);
            let order = grid.sort(&pt.x, &pt.y, &pt.kind);
            let take = |v: &[f64]| -> Vec<f64> { order.iter().map(|&k| v[k as usize]).collect() };
            let (x, y, h) = (take(&pt.x), take(&pt.y), take(&pt.h));
            let kind: Vec<u32> = order.iter().map(|&k| pt.kind[k as usize]).collect();
            let mut cand = Candidates::default();
            cand.build(p, &grid, &x, &y, &h, &kind, 0.0);
            let shared = crate::grid::most_candidates(p, &grid, &x, &y, &h, &kind);
            assert!(cand.max_len() > 0, "{name}: no candidates");
            assert_eq!(shared, cand.max_len(), "{name}");
        }
    }
}
