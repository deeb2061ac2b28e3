//! The sort and the neighbour bookkeeping of the CPU backend: when a step sorts again,
//! the candidates' rebuild within a step where they no longer hold, and the resume of a
//! checkpoint's last sort.

use super::{timestep, CpuSim};
use crate::scene::{Scene, DEAD};

/// Before a step, `step_with` sorts again when the neighbour candidates would not hold
/// through it (`neighbours::Candidates::holds`) with this step's two displacements (to x*
/// and x^{n+1}) bounded by 2 dt u_max, u_max the largest intrinsic speed now times
/// RESORT_SPEED_SLACK for the step's acceleration. Where that bound fails within the step,
/// the stage at x* or x^{n+1} rebuilds the list from the grid, as the search did before.
pub const RESORT_SPEED_SLACK: f64 = 2.0;

impl CpuSim {
    /// A simulation that goes on from a checkpoint's scene. With the last sort's state
    /// (`sort`, from `sort_state`), the grid and the neighbour candidates are rebuilt as
    /// that sort left them, so that the steps that follow are those the uninterrupted run
    /// takes, bit for bit; without it (or where it does not fit the scene) the first step
    /// sorts, as it would have anyway.
    pub fn resume(scene: Scene, sort: Option<crate::backend::SortState>) -> CpuSim {
        let mut sim = CpuSim::new(scene);
        let Some(st) = sort else {
            return sim;
        };
        let n = sim.scene.particles.len();
        if [st.x.len(), st.y.len(), st.hb.len(), st.kind.len()] != [n; 4] {
            // a particle was added since the sort: the next step sorts (`holds` fails)
            return sim;
        }
        // the particles are in the order that sort left them in, so sorting their
        // positions at that sort again is the identity (the counting sort is stable)
        let order = sim.grid.sort(&st.x, &st.y, &st.kind);
        let identity = order.iter().enumerate().all(|(i, &o)| o as usize == i);
        if !identity || sim.grid.live() != n {
            return sim;
        }
        sim.work.resize(n);
        sim.cand.build_hb(
            &sim.scene.params,
            &sim.grid,
            &st.x,
            &st.y,
            st.hb,
            &st.kind,
            0.0,
        );
        sim.binned = (st.x, st.y);
        sim.must_sort = false;
        sim
    }

    /// The last sort's state for a checkpoint (None where the next step sorts anyway).
    pub fn sort_state(&self) -> Option<crate::backend::SortState> {
        (!self.must_sort).then(|| self.cand.build_state())
    }

    /// Stage 1: sort particles by cell (dead ones drop off the end), and find the
    /// neighbour candidates.
    pub fn sort(&mut self) {
        let pt = &mut self.scene.particles;
        let order = self.grid.sort(&pt.x, &pt.y, &pt.kind);
        pt.permute(&order);
        let live = self.grid.live();
        if live < pt.len() {
            let t = |v: &mut Vec<f64>| v.truncate(live);
            t(&mut pt.x);
            t(&mut pt.y);
            t(&mut pt.ux);
            t(&mut pt.uy);
            t(&mut pt.p);
            t(&mut pt.c);
            t(&mut pt.rho);
            t(&mut pt.m);
            t(&mut pt.vp);
            t(&mut pt.vp0);
            t(&mut pt.sea_acc);
            t(&mut pt.eps);
            t(&mut pt.inv_kappa);
            t(&mut pt.h);
            pt.kind.truncate(live);
            pt.zone.truncate(live);
            pt.id.truncate(live);
        }
        self.work.resize(live);
        let pt = &self.scene.particles;
        self.cand.build(
            &self.scene.params,
            &self.grid,
            &pt.x,
            &pt.y,
            &pt.h,
            &pt.kind,
            0.0,
        );
        self.binned.0.clear();
        self.binned.0.extend_from_slice(&pt.x);
        self.binned.1.clear();
        self.binned.1.extend_from_slice(&pt.y);
        self.sorts += 1;
        self.must_sort = false;
    }

    /// Whether the grid and the candidates would not hold through a step of dt: a
    /// particle was added, removed or changed kind, or a particle would move or an h grow
    /// past what the candidates allow (see RESORT_SPEED_SLACK). In slow porous flow a
    /// sort then lasts many steps.
    pub fn needs_sort(&self, dt: f64) -> bool {
        if self.must_sort {
            return true;
        }
        let pt = &self.scene.particles;
        let extra = 2.0 * dt * RESORT_SPEED_SLACK * timestep::max_speed(&self.scene);
        !self.cand.holds(&pt.x, &pt.y, &pt.h, &pt.kind, extra)
    }

    /// Rebuilds the candidates at the given positions where they no longer hold there
    /// (from the grid of the last sort, which the next step replaces).
    pub(super) fn ensure_candidates(&mut self, at_predicted: bool) {
        let pt = &self.scene.particles;
        let w = &self.work;
        let (x, y, h) = if at_predicted {
            (&w.xs, &w.ys, &w.h_s)
        } else {
            (&pt.x, &pt.y, &pt.h)
        };
        if !self.cand.holds(x, y, h, &pt.kind, 0.0) {
            // (the particles are those of the sort: `holds` fails on any change)
            let spread = self.moved_since_sort(x, y);
            self.cand
                .build(&self.scene.params, &self.grid, x, y, h, &pt.kind, spread);
            self.must_sort = true;
            self.rebuilds += 1;
        }
    }

    /// The largest distance of a live particle at (x, y) from where the last sort binned
    /// it, capped at 4 cells: a particle that moved further has blown up (the check after
    /// the step stops the run), and no search should then cover most of the grid. Particles
    /// added since the sort are not in the grid at all; the next step sorts them in.
    pub(super) fn moved_since_sort(&self, x: &[f64], y: &[f64]) -> f64 {
        let (xg, yg) = &self.binned;
        let kind = &self.scene.particles.kind;
        (0..x.len().min(xg.len()))
            .filter(|&i| kind[i] != DEAD)
            .map(|i| (x[i] - xg[i]).hypot(y[i] - yg[i]))
            .fold(0.0, f64::max)
            .min(4.0 * self.grid.cell)
    }
}
