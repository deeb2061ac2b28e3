//! The per-step work arrays: the predicted state, the pressure system, and the neighbours
//! at x* that the divergence pass stores for the sweeps and the correction.

use super::At;

/// Per-step work arrays (the predicted state and the pressure system).
#[derive(Debug, Clone, Default)]
pub struct Work {
    /// Each particle's factor on gravity under a hydrostatic reference (empty without).
    pub g_scale: Vec<f64>,
    /// The hydrostatic reference's pressure at each particle's predicted position (set by
    /// the pressure pass; empty without a reference).
    pub p_ref: Vec<f64>,
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
    pub usx: Vec<f64>,
    pub usy: Vec<f64>,
    pub eps_s: Vec<f64>,
    pub invk_s: Vec<f64>,
    pub h_s: Vec<f64>,
    /// Full geometric sum times h^2 of the lattice at x* (threshold-free rule).
    pub gfull_s: Vec<f64>,
    /// Semi-implicit drag factor s_i = 1 / (1 + dt lambda_i) (1 with explicit drag).
    pub s: Vec<f64>,
    pub div: Vec<f64>,
    /// Sink term Gamma_i of the pressure equation (eq 9), 1/s.
    pub gamma: Vec<f64>,
    /// Volume rate V_i Gamma_i (m^2/s) a sea boundary's band exchanges through particle i
    /// (positive out of the aquifer).
    pub sea_q: Vec<f64>,
    /// Sea band: Gamma_i = sea_alpha_i (p_i - sea_p_i), implicit in the Jacobi sweeps
    /// (sea_alpha 0 outside the band).
    pub sea_alpha: Vec<f64>,
    pub sea_p: Vec<f64>,
    /// Laplacian diagonal sum_j a_ij with the free-surface fill (a_ij = -A_ij > 0).
    pub a_diag: Vec<f64>,
    /// Kernel sum sum_j V_j W_ij (self included).
    pub ksum: Vec<f64>,
    pub p_next: Vec<f64>,
    /// The neighbours at x* (real and ghost), which the divergence pass finds and the
    /// Jacobi sweeps and the correction reuse (`pairs_of`): one buffer per worker's range
    /// of particles, kept from step to step; particle i's are
    /// pair_chunks[i / chunk_len][span[i].0..span[i].1].
    pub span: Vec<(u32, u32)>,
    pub chunk_len: usize,
    pub pair_chunks: Vec<Vec<Pair>>,
}

impl Work {
    /// Particle j's pressure p against the hydrostatic reference at its predicted
    /// position, where the scene has one (p itself without).
    #[inline]
    pub fn reduced(&self, p: f64, j: usize) -> f64 {
        match self.p_ref.get(j) {
            Some(&r) => p - r,
            None => p,
        }
    }

    /// Particle i's neighbours at x*, as the divergence pass stored them.
    #[inline]
    pub fn pairs_of(&self, i: usize) -> &[Pair] {
        let (a, b) = self.span[i];
        &self.pair_chunks[i / self.chunk_len][a as usize..b as usize]
    }
}

/// One neighbour j of particle i at x*, with what the sweeps and the correction need.
#[derive(Debug, Clone, Copy, Default)]
pub struct Pair {
    pub j: u32,
    /// A ghost across a sea face of ghosts, whose pressure against the reference is 0
    /// (`search::Nb::sea`). It sits in j's padding: the pair stays 56 bytes (as an
    /// Option<f64> it took 72, and the CPU path ran about 10 % slower on scenes without
    /// the face).
    pub sea: bool,
    /// g . (x_j' - x_j) of a ghost (0 for a real neighbour): its pressure is p_j + rho_j this.
    pub g_offset: f64,
    /// The Jacobi coefficient a_ij of eq 28.
    pub a: f64,
    /// dW/dr, r, and x_i - x_j' (the ghost's position for a ghost).
    pub dwdr: f64,
    pub r: f64,
    pub dx: f64,
    pub dy: f64,
}

impl Pair {
    /// The neighbour's pressure (against the reference, where the scene has one), p its
    /// particle's: a wall ghost's continued from p, a sea ghost's the sea's (0 against the
    /// reference).
    #[inline]
    pub fn pressure(&self, p: f64, rho: f64) -> f64 {
        if self.sea {
            0.0
        } else {
            p + rho * self.g_offset
        }
    }
}

impl Work {
    /// The predicted positions, for the stages that take their sums there.
    pub fn at_predicted(&self, dt: f64) -> At<'_> {
        At {
            x: &self.xs,
            y: &self.ys,
            h: &self.h_s,
            fall: Some((&self.s, dt * dt)),
            g_scale: (!self.g_scale.is_empty()).then_some(&self.g_scale[..]),
        }
    }

    pub fn resize(&mut self, n: usize) {
        for v in [
            &mut self.xs,
            &mut self.ys,
            &mut self.usx,
            &mut self.usy,
            &mut self.eps_s,
            &mut self.invk_s,
            &mut self.h_s,
            &mut self.gfull_s,
            &mut self.s,
            &mut self.div,
            &mut self.gamma,
            &mut self.sea_q,
            &mut self.sea_alpha,
            &mut self.sea_p,
            &mut self.a_diag,
            &mut self.ksum,
            &mut self.p_next,
        ] {
            v.resize(n, 0.0);
        }
    }
}
