//! Ganser (1993) drag of non-spherical particles (PHYSICS.md, "Fluid forces on a particle").
//!
//! C_D = K2 [24/(Re K1 K2) (1 + 0.1118 (Re K1 K2)^0.6567) + 0.4305/(1 + 3305/(Re K1 K2))],
//! K2 = 10^(1.8148 (-log10 phi)^0.5743), K1 = 3/(d_n/d_v + 2 phi^-0.5) (isometric: d_n = d_v).
//! Ganser G.H., "A rational approach to drag prediction of spherical and nonspherical
//! particles", Powder Technology 77 (1993) 143-152. No wall-correction term.

/// Stokes shape factor K1 (dimensionless) from d_n/d_v and the sphericity `phi`.
///
/// d_n is the diameter of the circle with the particle's projected area normal to the slip
/// velocity; the isometric form is `k1(1.0, phi)` = 3/(1 + 2 phi^-0.5).
pub fn k1(dn_over_dv: f64, phi: f64) -> f64 {
    3.0 / (dn_over_dv + 2.0 / phi.sqrt())
}

/// Newton shape factor K2 (dimensionless) at sphericity `phi` in (0, 1].
pub fn k2(phi: f64) -> f64 {
    // max(0): -log10(1.0) is -0.0, and powf of a negative zero is fine but keep it explicit.
    let x = (-phi.log10()).max(0.0);
    10f64.powf(1.8148 * x.powf(0.5743))
}

/// C_D Re (dimensionless) at Re >= 0 for shape factors `k1`, `k2`; finite at Re = 0 (24/K1).
pub fn cd_re(re: f64, k1: f64, k2: f64) -> f64 {
    cd_re_ln(re, re.ln(), k1, k2, (k1 * k2).ln())
}

/// C_D Re at Re >= 0 given `ln_re` = ln Re (-inf at Re = 0) and `ln_k1k2` = ln(K1 K2): the
/// power r^0.6567 of r = Re K1 K2 is taken as exp(0.6567 (ln Re + ln K1 K2)), ln Re being
/// shared with Di Felice's chi (docs/fluid-forces.md "Cost").
#[inline]
pub fn cd_re_ln(re: f64, ln_re: f64, k1: f64, k2: f64, ln_k1k2: f64) -> f64 {
    let r = re * k1 * k2;
    // K2 [24/(K1 K2) (1 + 0.1118 r^0.6567) + 0.4305 Re r/(r + 3305)], the last term being
    // Re times 0.4305/(1 + 3305/r) written so that it is 0, not 0/0, at Re = 0.
    k2 * (24.0 / (k1 * k2) * (1.0 + 0.1118 * (0.6567 * (ln_re + ln_k1k2)).exp()) + 0.4305 * re * r / (r + 3305.0))
}
