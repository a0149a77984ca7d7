//! Schiller-Naumann (1933) sphere drag, the reference law for spheres.
//!
//! C_D = 24/Re (1 + 0.15 Re^0.687) for Re < 1000, C_D = 0.44 above. Schiller L., Naumann A.,
//! Z. Ver. Dtsch. Ing. 77 (1933) 318-320; the Newton plateau 0.44 as in OpenFOAM's
//! `SchillerNaumann` drag model.

/// Reynolds number above which C_D is held at the Newton value 0.44.
pub const NEWTON_RE: f64 = 1000.0;

/// C_D Re (dimensionless) at Re >= 0; finite at Re = 0 (the Stokes limit 24).
pub fn cd_re(re: f64) -> f64 {
    cd_re_ln(re, re.ln())
}

/// C_D Re at Re >= 0 given `ln_re` = ln Re (-inf at Re = 0): Re^0.687 as exp(0.687 ln Re), ln Re
/// being shared with Di Felice's chi (docs/fluid-forces.md "Cost").
#[inline]
pub fn cd_re_ln(re: f64, ln_re: f64) -> f64 {
    if re < NEWTON_RE {
        24.0 * (1.0 + 0.15 * (0.687 * ln_re).exp())
    } else {
        0.44 * re
    }
}
