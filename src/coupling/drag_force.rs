//! The drag force on one particle and its implicit coefficient K = |F_d|/|w|.
//!
//! PHYSICS.md: F_d = (1/2) C_D rho_f (pi d_v²/4) alpha_f^(2-chi) |w| w, w = u_f - v_p,
//! Re_p = rho_f d_v alpha_f |w| / mu. With C_D = (C_D Re)/Re this is
//! F_d = K w,  K = (pi/8) mu d_v (C_D Re) alpha_f^(2-chi) / alpha_f,
//! in which every factor is finite at w = 0 (C_D Re has a finite limit), so no 0/0 arises.

use super::drag_law::{DragLaw, PreparedDrag};
use super::error::CouplingError;
use super::voidage::VoidageCorrection;
use crate::math::Vec3;
use std::f64::consts::PI;

/// Inputs of the drag force that describe the particle's shape.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DragShape {
    /// Volume-equivalent diameter d_v (m).
    pub d_v: f64,
    /// Sphericity phi in (0, 1] (dimensionless).
    pub phi: f64,
    /// d_n/d_v for Ganser's orientation-dependent K1 (dimensionless), if known.
    pub dn_over_dv: Option<f64>,
}

/// The drag on one particle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drag {
    /// Drag force F_d (N, same frame as the slip velocity).
    pub force: Vec3,
    /// Implicit coefficient K = |F_d|/|w| (kg/s), finite at w = 0; F_d = K w.
    pub k: f64,
    /// Particle Reynolds number Re_p = rho_f d_v alpha_f |w| / mu (dimensionless).
    pub re: f64,
    /// C_D Re_p (dimensionless).
    pub cd_re: f64,
    /// Di Felice's chi, when the voidage correction is on.
    pub chi: Option<f64>,
}

/// The drag on a particle of `shape` in fluid of density `rho` (kg/m³), dynamic viscosity `mu`
/// (Pa s) and volume fraction `alpha_f` with slip velocity `w` = u_f - v_p (m/s).
///
/// Inputs are assumed checked (see `fluid_forces`); a `none` law gives zero force and K = 0.
pub fn drag(
    law: DragLaw,
    voidage: VoidageCorrection,
    shape: &DragShape,
    rho: f64,
    mu: f64,
    alpha_f: f64,
    w: &Vec3,
) -> Result<Drag, CouplingError> {
    let prepared = law.prepare(shape.phi, shape.dn_over_dv)?;
    prepared_drag(&prepared, voidage, shape.d_v, rho, mu, alpha_f, w)
}

/// [`drag`] with the law prepared for the shape ([`DragLaw::prepare`]) and its volume-equivalent
/// diameter `d_v` (m): the same value, without the per-call shape constants.
pub fn prepared_drag(
    law: &PreparedDrag,
    voidage: VoidageCorrection,
    d_v: f64,
    rho: f64,
    mu: f64,
    alpha_f: f64,
    w: &Vec3,
) -> Result<Drag, CouplingError> {
    let re = rho * d_v * alpha_f * w.norm() / mu;
    // One logarithm for the law's power of Re and the voidage exponent chi.
    let ln_re = re.ln();
    let cd_re = law.cd_re_ln(re, ln_re)?;
    if law.is_none() {
        return Ok(Drag { force: Vec3::zeros(), k: 0.0, re, cd_re, chi: None });
    }
    let v = voidage.factor_ln(alpha_f, re, ln_re);
    let factor = v.map_or(1.0, |v| v.factor);
    let k = PI / 8.0 * mu * d_v * cd_re * factor / alpha_f;
    Ok(Drag { force: k * w, k, re, cd_re, chi: v.map(|v| v.chi) })
}
