//! Drag laws chosen by name (runtime selection as in CFDEM's force-model tables, but typed).
//!
//! Each law gives C_D(Re_p, phi, ...) through C_D Re, which stays finite as Re -> 0, so the drag
//! force can be written in a form that is finite at zero slip (see `drag_force`).

use std::fmt;
use std::str::FromStr;

use super::error::{positive, unit_fraction, CouplingError};
use super::{di_felice, ganser, haider_levenspiel, schiller_naumann};

/// How the Ganser Stokes shape factor K1 is obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GanserK1 {
    /// K1 = 3/(1 + 2 phi^-0.5): orientation-averaged, for isometric particles. Name `isometric`.
    Isometric,
    /// K1 = 3/(d_n/d_v + 2 phi^-0.5) with d_n from the projected area normal to the slip
    /// velocity (orientation dependent). Name `projectedArea`.
    ProjectedArea,
}

impl GanserK1 {
    /// The names accepted by [`GanserK1::from_name`].
    pub const NAMES: [&'static str; 2] = ["isometric", "projectedArea"];

    /// The option named `name` (`isometric` or `projectedArea`).
    pub fn from_name(name: &str) -> Result<Self, CouplingError> {
        match name {
            "isometric" => Ok(Self::Isometric),
            "projectedArea" => Ok(Self::ProjectedArea),
            _ => Err(CouplingError::UnknownGanserK1 { name: name.to_string(), valid: Self::NAMES.join(", ") }),
        }
    }

    /// The option's name, as accepted by [`GanserK1::from_name`].
    pub fn name(self) -> &'static str {
        match self {
            Self::Isometric => "isometric",
            Self::ProjectedArea => "projectedArea",
        }
    }
}

/// A drag law, selected by name with [`DragLaw::from_name`] (or `str::parse`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DragLaw {
    /// No drag. Name `none`.
    None,
    /// Schiller-Naumann sphere drag (reference for spheres). Name `SchillerNaumann`.
    SchillerNaumann,
    /// Di Felice (1994) sphere drag with its voidage exponent chi. Name `DiFelice`.
    DiFelice,
    /// Haider-Levenspiel (1989), sphericity dependent. Name `HaiderLevenspiel`.
    HaiderLevenspiel,
    /// Ganser (1993), sphericity and (optionally) orientation dependent. Name `Ganser`; the name
    /// alone selects the isometric K1.
    Ganser(GanserK1),
}

impl DragLaw {
    /// The names accepted by [`DragLaw::from_name`].
    pub const NAMES: [&'static str; 5] = ["DiFelice", "HaiderLevenspiel", "Ganser", "SchillerNaumann", "none"];

    /// The law named `name` (case-sensitive, as in a dictionary); an unknown name is answered
    /// with the list of valid names. `Ganser` gives the isometric K1; change it with
    /// [`DragLaw::with_ganser_k1`].
    pub fn from_name(name: &str) -> Result<Self, CouplingError> {
        match name {
            "DiFelice" => Ok(Self::DiFelice),
            "HaiderLevenspiel" => Ok(Self::HaiderLevenspiel),
            "Ganser" => Ok(Self::Ganser(GanserK1::Isometric)),
            "SchillerNaumann" => Ok(Self::SchillerNaumann),
            "none" => Ok(Self::None),
            _ => Err(CouplingError::UnknownDragModel { name: name.to_string(), valid: Self::NAMES.join(", ") }),
        }
    }

    /// The same law with the Ganser K1 option set (other laws are returned unchanged).
    pub fn with_ganser_k1(self, k1: GanserK1) -> Self {
        match self {
            Self::Ganser(_) => Self::Ganser(k1),
            other => other,
        }
    }

    /// The law's name, as accepted by [`DragLaw::from_name`].
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::SchillerNaumann => "SchillerNaumann",
            Self::DiFelice => "DiFelice",
            Self::HaiderLevenspiel => "HaiderLevenspiel",
            Self::Ganser(_) => "Ganser",
        }
    }

    /// C_D Re (dimensionless) at particle Reynolds number `re` >= 0, sphericity `phi` in (0, 1]
    /// and, for Ganser with K1 `projectedArea`, `dn_over_dv` = d_n/d_v > 0 (ignored otherwise).
    ///
    /// Finite at Re = 0, where C_D itself is infinite; 0 for `none`.
    pub fn cd_re(self, re: f64, phi: f64, dn_over_dv: Option<f64>) -> Result<f64, CouplingError> {
        check_re(re)?;
        self.prepare(phi, dn_over_dv)?.cd_re(re)
    }

    /// The law with its shape constants (Haider-Levenspiel's b1..b4, Ganser's K1, K2) evaluated
    /// for sphericity `phi` and `dn_over_dv` (see [`DragLaw::cd_re`]), once per particle shape.
    pub fn prepare(self, phi: f64, dn_over_dv: Option<f64>) -> Result<PreparedDrag, CouplingError> {
        unit_fraction("sphericity phi", phi)?;
        Ok(match self {
            Self::None => PreparedDrag::None,
            Self::SchillerNaumann => PreparedDrag::SchillerNaumann,
            Self::DiFelice => PreparedDrag::DiFelice,
            Self::HaiderLevenspiel => PreparedDrag::HaiderLevenspiel(haider_levenspiel::coefficients(phi)),
            Self::Ganser(option) => {
                let (k1, k2) = ganser_shape_factors(option, phi, dn_over_dv)?;
                PreparedDrag::Ganser { k1, k2, ln_k1k2: (k1 * k2).ln() }
            }
        })
    }

    /// C_D (dimensionless) at `re` > 0; see [`DragLaw::cd_re`] for the other arguments.
    pub fn cd(self, re: f64, phi: f64, dn_over_dv: Option<f64>) -> Result<f64, CouplingError> {
        positive("particle Reynolds number (C_D is infinite at Re = 0)", re)?;
        Ok(self.cd_re(re, phi, dn_over_dv)? / re)
    }

    /// Ganser's (K1, K2) for this law, or `None` if the law is not Ganser.
    pub fn ganser_factors(self, phi: f64, dn_over_dv: Option<f64>) -> Result<Option<(f64, f64)>, CouplingError> {
        match self {
            Self::Ganser(option) => ganser_shape_factors(option, phi, dn_over_dv).map(Some),
            _ => Ok(None),
        }
    }
}

/// Rejects a particle Reynolds number that is negative or not finite.
fn check_re(re: f64) -> Result<(), CouplingError> {
    if re.is_finite() && re >= 0.0 {
        Ok(())
    } else {
        Err(CouplingError::OutOfRange { quantity: "particle Reynolds number", value: re, expected: "a finite value >= 0" })
    }
}

/// A [`DragLaw`] for one particle shape: what depends only on the shape computed once
/// ([`DragLaw::prepare`]), so the per-particle evaluation is the Reynolds-number part alone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PreparedDrag {
    /// No drag.
    None,
    /// Schiller-Naumann (no shape constants).
    SchillerNaumann,
    /// Di Felice (no shape constants).
    DiFelice,
    /// Haider-Levenspiel with its coefficients (b1, b2, b3, b4) at the shape's sphericity.
    HaiderLevenspiel([f64; 4]),
    /// Ganser with its shape factors and ln(K1 K2).
    Ganser { k1: f64, k2: f64, ln_k1k2: f64 },
}

impl PreparedDrag {
    /// C_D Re (dimensionless) at `re` >= 0 (checked); 0 for `none`. The same value as
    /// [`DragLaw::cd_re`] with the shape this was prepared for.
    pub fn cd_re(&self, re: f64) -> Result<f64, CouplingError> {
        self.cd_re_ln(re, re.ln())
    }

    /// C_D Re at `re` >= 0 (checked) given `ln_re` = ln Re (-inf at Re = 0), the logarithm the
    /// laws' powers and Di Felice's chi share (docs/fluid-forces.md "Cost").
    #[inline]
    pub fn cd_re_ln(&self, re: f64, ln_re: f64) -> Result<f64, CouplingError> {
        check_re(re)?;
        Ok(match *self {
            Self::None => 0.0,
            Self::SchillerNaumann => schiller_naumann::cd_re_ln(re, ln_re),
            Self::DiFelice => di_felice::cd_re(re),
            Self::HaiderLevenspiel(b) => haider_levenspiel::cd_re_ln(re, ln_re, &b),
            Self::Ganser { k1, k2, ln_k1k2 } => ganser::cd_re_ln(re, ln_re, k1, k2, ln_k1k2),
        })
    }

    /// Whether this is the `none` law (no drag).
    pub fn is_none(&self) -> bool {
        matches!(self, Self::None)
    }

    /// Ganser with K1 = 3/(d_n/d_v + 2 phi^-0.5) for `dn_over_dv` > 0 (checked) at sphericity
    /// `phi` (the one it was prepared with) and its K2 kept: the per-particle K1 of the
    /// orientation-dependent option. Any other law is returned unchanged.
    #[inline]
    pub fn with_dn_over_dv(self, phi: f64, dn_over_dv: f64) -> Result<Self, CouplingError> {
        Ok(match self {
            Self::Ganser { k2, .. } => {
                let k1 = ganser::k1(positive("d_n/d_v", dn_over_dv)?, phi);
                Self::Ganser { k1, k2, ln_k1k2: (k1 * k2).ln() }
            }
            other => other,
        })
    }
}

/// Ganser's (K1, K2) for the K1 `option`; `projectedArea` needs d_n/d_v.
fn ganser_shape_factors(option: GanserK1, phi: f64, dn_over_dv: Option<f64>) -> Result<(f64, f64), CouplingError> {
    unit_fraction("sphericity phi", phi)?;
    let ratio = match option {
        GanserK1::Isometric => 1.0,
        GanserK1::ProjectedArea => positive("d_n/d_v", dn_over_dv.ok_or(CouplingError::MissingProjectedDiameter)?)?,
    };
    Ok((ganser::k1(ratio, phi), ganser::k2(phi)))
}

impl FromStr for DragLaw {
    type Err = CouplingError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::from_name(s)
    }
}

impl fmt::Display for DragLaw {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.name())
    }
}
