// ---- kernel, support 2h: the cubic spline of eq 12 or the Wendland C2 (P.kernel;
// src/kernel.rs) ----
const PI: f32 = 3.14159265358979;

fn kw(r: f32, h: f32) -> f32 {
    let q = r / h;
    if (q >= 2.0) {
        return 0.0;
    }
    if (P.kernel == 1u) {
        let t = 1.0 - 0.5 * q;
        return 7.0 / (4.0 * PI * h * h) * t * t * t * t * (2.0 * q + 1.0);
    }
    let a = 15.0 / (7.0 * PI * h * h);
    if (q < 1.0) {
        return a * (2.0 / 3.0 - q * q + 0.5 * q * q * q);
    }
    let t = 2.0 - q;
    return a * t * t * t / 6.0;
}

fn dw_dr(r: f32, h: f32) -> f32 {
    let q = r / h;
    if (q >= 2.0) {
        return 0.0;
    }
    if (P.kernel == 1u) {
        let t = 1.0 - 0.5 * q;
        return -5.0 * 7.0 / (4.0 * PI * h * h * h) * q * t * t * t;
    }
    let a = 15.0 / (7.0 * PI * h * h * h);
    if (q < 1.0) {
        return a * (-2.0 * q + 1.5 * q * q);
    }
    let t = 2.0 - q;
    return -a * 0.5 * t * t;
}

fn density(c: f32) -> f32 {
    return P.rho_f + c * (P.rho_s - P.rho_f);
}

fn viscosity(c: f32) -> f32 {
    return P.mu_f + c * (P.mu_s - P.mu_f);
}

fn h_of(eps: f32) -> f32 {
    return P.h_factor * P.dx / sqrt(eps);
}
