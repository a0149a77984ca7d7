//! Di Felice (1994) drag and voidage exponent (PHYSICS.md, "Fluid forces on a particle").
//!
//! C_D = (0.63 + 4.8/sqrt(Re_p))², chi = 3.7 - 0.65 exp(-(1.5 - log10 Re_p)²/2). Di Felice R.,
//! "The voidage function for fluid-particle interaction systems", Int. J. Multiphase Flow 20
//! (1994) 153-159.

/// C_D Re (dimensionless) at Re >= 0: (0.63 sqrt(Re) + 4.8)², finite at Re = 0 (23.04).
pub fn cd_re(re: f64) -> f64 {
    let s = 0.63 * re.sqrt() + 4.8;
    s * s
}

/// Di Felice's exponent chi(Re_p) (dimensionless); its limit 3.7 at Re_p -> 0 is returned there.
pub fn chi(re: f64) -> f64 {
    chi_ln(re, re.ln())
}

/// chi(Re_p) given `ln_re` = ln Re_p: log10 Re_p = ln Re_p log10(e), the logarithm the drag
/// laws' powers share (docs/fluid-forces.md "Cost").
#[inline]
pub fn chi_ln(re: f64, ln_re: f64) -> f64 {
    if re > 0.0 {
        let x = 1.5 - ln_re * std::f64::consts::LOG10_E;
        3.7 - 0.65 * (-0.5 * x * x).exp()
    } else {
        3.7
    }
}
