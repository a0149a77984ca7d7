//! The voidage (hindered-drag) correction alpha_f^(2-chi) of Di Felice (1994).
//!
//! PHYSICS.md: Di Felice's law carries it; Haider-Levenspiel and Ganser are single-particle
//! laws, and erodem applies the same Di Felice correction to them (and to Schiller-Naumann) so
//! that every law sees a suspension the same way. [`VoidageCorrection::Off`] removes it for
//! single-particle studies (where alpha_f = 1 and the factor is 1 anyway).

use super::di_felice;
use super::error::CouplingError;

/// Which voidage correction multiplies the single-particle drag.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum VoidageCorrection {
    /// F_d = (1/2) C_D rho_f (pi d_v²/4) alpha_f^(2-chi) |w| w with Di Felice's chi(Re_p),
    /// for every drag law (default). Name `DiFelice`.
    #[default]
    DiFelice,
    /// No correction: F_d = (1/2) C_D rho_f (pi d_v²/4) |w| w. Re_p still carries alpha_f as
    /// PHYSICS.md defines it. Name `off`.
    Off,
}

impl VoidageCorrection {
    /// The names accepted by [`VoidageCorrection::from_name`].
    pub const NAMES: [&'static str; 2] = ["DiFelice", "off"];

    /// The correction named `name`; an unknown name is answered with the list.
    pub fn from_name(name: &str) -> Result<Self, CouplingError> {
        match name {
            "DiFelice" => Ok(Self::DiFelice),
            "off" => Ok(Self::Off),
            _ => Err(CouplingError::UnknownVoidageCorrection { name: name.to_string(), valid: Self::NAMES.join(", ") }),
        }
    }

    /// The voidage factor alpha_f^(2-chi) and chi at `alpha_f` in (0, 1] and Re_p >= 0, or
    /// `None` when the correction is off.
    pub fn factor(self, alpha_f: f64, re: f64) -> Option<VoidageFactor> {
        self.factor_ln(alpha_f, re, re.ln())
    }

    /// [`Self::factor`] given `ln_re` = ln Re_p; alpha_f^(2-chi) is taken as
    /// exp((2-chi) ln alpha_f) (exactly 1 at alpha_f = 1; docs/fluid-forces.md "Cost").
    #[inline]
    pub fn factor_ln(self, alpha_f: f64, re: f64, ln_re: f64) -> Option<VoidageFactor> {
        match self {
            Self::Off => None,
            Self::DiFelice => {
                let chi = di_felice::chi_ln(re, ln_re);
                Some(VoidageFactor { chi, factor: ((2.0 - chi) * alpha_f.ln()).exp() })
            }
        }
    }
}

/// The voidage correction at one particle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VoidageFactor {
    /// Di Felice's exponent chi (dimensionless).
    pub chi: f64,
    /// alpha_f^(2-chi) (dimensionless; >= 1 for alpha_f <= 1 since chi > 2).
    pub factor: f64,
}
