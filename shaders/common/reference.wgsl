// ---- the hydrostatic reference of a sea face of ghosts (src/scene/reference.rs) ----
// Gravity times a particle's factor under the hydrostatic reference, 1 - rho_ref / rho
// (src/scene/reference.rs, g_scale): the reference's gradient is taken exactly, and the
// stages take p' = p - p_ref.
fn gravity_of(rho: f32) -> vec2<f32> {
    if (P.ref_on != 0u) {
        return P.gravity * (1.0 - P.ref_rho / rho);
    }
    return P.gravity;
}

// The reference's pressure at x (0 without one).
fn p_ref_at(x: vec2<f32>) -> f32 {
    if (P.ref_on == 0u) {
        return 0.0;
    }
    return P.ref_rho * (P.gravity.x * x.x + P.gravity.y * (x.y - P.ref_level));
}

// Whether a particle at x* with smoothing length h lies within its support of a sea face
// of ghosts (src/cpu/divergence.rs, by_sea_face).
fn by_sea_face(x: vec2<f32>, h: f32) -> bool {
    if (P.face == 1u) {
        return abs(x.x - P.domain_min.x) < 2.0 * h;
    }
    if (P.face == 2u) {
        return abs(x.x - P.domain_max.x) < 2.0 * h;
    }
    return false;
}
