//! The run-time budgets of the sea boundary and the point sinks.

/// Volumes per unit thickness (m^2) a sea boundary has exchanged, in f64.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct SeaBudget {
    /// Integral over the band of the outflow q (V Gamma where Gamma > 0) dt.
    pub int_out: f64,
    /// Integral of the inflow (-V Gamma where Gamma < 0) dt.
    pub int_in: f64,
    /// Fluid volume of the particles deleted, and of those inserted.
    pub deleted: f64,
    pub inserted: f64,
    /// Salt (C times volume) that left and that entered.
    pub salt_out: f64,
    pub salt_in: f64,
    pub deleted_count: u64,
    pub inserted_count: u64,
    /// Water displaced in the band and not yet placed as a particle (m^2, negative when
    /// owed to the sea), and its salt: int_in - int_out = inserted - deleted + held.
    pub held: f64,
    pub held_salt: f64,
    /// The fractions of the last step's inflow and outflow that were net exchange, not a
    /// swap: the pressure equation takes only these parts of the band's Gamma (1 before
    /// the first step).
    pub ppe_in: f64,
    pub ppe_out: f64,
}

impl Default for SeaBudget {
    fn default() -> Self {
        SeaBudget {
            int_out: 0.0,
            int_in: 0.0,
            deleted: 0.0,
            inserted: 0.0,
            salt_out: 0.0,
            salt_in: 0.0,
            deleted_count: 0,
            inserted_count: 0,
            held: 0.0,
            held_salt: 0.0,
            ppe_in: 1.0,
            ppe_out: 1.0,
        }
    }
}

/// A point sink's state: its current rate and its budgets, all fluid volumes per unit
/// thickness (m^2) in f64.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct SinkState {
    /// Rate (m^2/s) of the current step.
    pub rate: f64,
    /// 1 / sum_j V_j W_jk at the predicted positions of the current step (eq 10).
    pub zeta: f64,
    /// Integral of Q dt.
    pub int_q: f64,
    /// Fluid volume extracted (deleted particles and mass reductions, less restorations).
    pub extracted: f64,
    /// Salt extracted, sum of C times the volume.
    pub salt: f64,
    /// SPR and MRPR: volume removed since the last deletion (the trigger of the next).
    pub cycle: f64,
    /// Salinity of the recently extracted water (a running mean over about five particle
    /// volumes; -1 before the first extraction): the well's breakthrough curve.
    pub salinity: f64,
    pub deleted: u64,
}

impl SinkState {
    pub fn new(s: &crate::case::Sink, t: f64) -> SinkState {
        SinkState {
            rate: s.rate_at(t),
            zeta: 0.0,
            int_q: 0.0,
            extracted: 0.0,
            salt: 0.0,
            cycle: 0.0,
            salinity: -1.0,
            deleted: 0,
        }
    }
}
