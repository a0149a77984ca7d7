//! The error type of the coupling module: bad model names and bad per-particle inputs.

/// What went wrong in the coupling physics; every message says what to change.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CouplingError {
    /// A drag model name that is not in the table.
    #[error("unknown drag model '{name}'; valid names: {valid}")]
    UnknownDragModel { name: String, valid: String },
    /// A Ganser K1 option name that is not in the table.
    #[error("unknown Ganser K1 option '{name}'; valid names: {valid}")]
    UnknownGanserK1 { name: String, valid: String },
    /// A voidage-correction name that is not in the table.
    #[error("unknown voidage correction '{name}'; valid names: {valid}")]
    UnknownVoidageCorrection { name: String, valid: String },
    /// A lift model name that is not in the table.
    #[error("unknown lift model '{name}'; valid names: {valid}")]
    UnknownLiftModel { name: String, valid: String },
    /// A buoyancy mode name that is not in the table.
    #[error("unknown buoyancy mode '{name}'; valid names: {valid}")]
    UnknownBuoyancyMode { name: String, valid: String },
    /// An input value outside its physical range (or not finite).
    #[error("{quantity} = {value} is out of range: {expected}")]
    OutOfRange { quantity: &'static str, value: f64, expected: &'static str },
    /// The orientation-dependent Ganser K1 was chosen but no d_n was given.
    #[error("Ganser with K1 projectedArea needs d_n (the diameter of the circle of the particle's projected area normal to the slip velocity); give ParticleShape::d_n, or ParticleShape::ideal with the body's orientation (ShapeForces::forces_oriented), or choose K1 isometric")]
    MissingProjectedDiameter,
    /// Two force options that together would count a force wrongly.
    #[error("inconsistent force models: {0}")]
    Inconsistent(&'static str),
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(quantity: &'static str, value: f64) -> Result<f64, CouplingError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(CouplingError::OutOfRange { quantity, value, expected: "a finite value > 0" })
    }
}

/// Checks that `value` is finite and >= 0.
pub(crate) fn non_negative(quantity: &'static str, value: f64) -> Result<f64, CouplingError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(CouplingError::OutOfRange { quantity, value, expected: "a finite value >= 0" })
    }
}

/// Checks that `value` lies in (0, 1] (a sphericity or a fluid volume fraction).
pub(crate) fn unit_fraction(quantity: &'static str, value: f64) -> Result<f64, CouplingError> {
    if value.is_finite() && value > 0.0 && value <= 1.0 {
        Ok(value)
    } else {
        Err(CouplingError::OutOfRange { quantity, value, expected: "a value in (0, 1]" })
    }
}

/// Checks that every component of a vector is finite.
pub(crate) fn finite_vec(quantity: &'static str, v: &crate::math::Vec3) -> Result<(), CouplingError> {
    match v.iter().find(|c| !c.is_finite()) {
        None => Ok(()),
        Some(&c) => Err(CouplingError::OutOfRange { quantity, value: c, expected: "finite components" }),
    }
}
