//! Haider & Levenspiel (1989) drag of non-spherical particles (PHYSICS.md, "Fluid forces").
//!
//! C_D = 24/Re (1 + b1 Re^b2) + b3 Re/(b4 + Re) with b1..b4 functions of the sphericity phi.
//! Haider A., Levenspiel O., "Drag coefficient and terminal velocity of spherical and
//! nonspherical particles", Powder Technology 58 (1989) 63-70.

/// The four coefficients (b1, b2, b3, b4) at sphericity `phi` in (0, 1].
pub fn coefficients(phi: f64) -> [f64; 4] {
    let p2 = phi * phi;
    let p3 = p2 * phi;
    [
        (2.3288 - 6.4581 * phi + 2.4486 * p2).exp(),
        0.0964 + 0.5565 * phi,
        (4.905 - 13.8944 * phi + 18.4222 * p2 - 10.2599 * p3).exp(),
        (1.4681 + 12.2584 * phi - 20.7322 * p2 + 15.8855 * p3).exp(),
    ]
}

/// C_D Re (dimensionless) at Re >= 0 and sphericity `phi`; finite at Re = 0 (24).
pub fn cd_re(re: f64, phi: f64) -> f64 {
    cd_re_ln(re, re.ln(), &coefficients(phi))
}

/// C_D Re at Re >= 0 given `ln_re` = ln Re (-inf at Re = 0) and the [`coefficients`] `b`:
/// Re^b2 is taken as exp(b2 ln Re), ln Re being shared with Di Felice's chi (docs/fluid-forces.md
/// "Cost": within 5e-15 relative of `powf` up to Re = 1e6).
#[inline]
pub fn cd_re_ln(re: f64, ln_re: f64, b: &[f64; 4]) -> f64 {
    let [b1, b2, b3, b4] = *b;
    24.0 * (1.0 + b1 * (b2 * ln_re).exp()) + b3 * re * re / (b4 + re)
}
