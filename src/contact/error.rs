//! Errors of the contact pipeline.

use super::material::MaterialError;

/// Errors of the contact pipeline.
#[derive(Debug, thiserror::Error)]
pub enum ContactError {
    /// Material or interaction input is wrong.
    #[error(transparent)]
    Material(#[from] MaterialError),
    /// The arrays of a [`BodyView`] disagree in length.
    #[error("body arrays disagree: {what} has {got} entries, expected {expected}")]
    Shape {
        /// Which array.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The expected length.
        expected: usize,
    },
    /// A body or wall patch refers to a material class that does not exist.
    #[error("{what} {index} uses material class {class}, but only {len} classes are defined")]
    BadClass {
        /// "body" or "wall patch".
        what: &'static str,
        /// Its index.
        index: usize,
        /// The class given.
        class: usize,
        /// Number of classes.
        len: usize,
    },
    /// A body's bounding radius does not hold all its sub-spheres (contacts would be missed).
    #[error("body {body}: bounding radius {given} m is smaller than the {needed} m its sub-spheres need (distance from the centre plus radius)")]
    BoundingRadius {
        /// Body index.
        body: usize,
        /// The radius given [m].
        given: f64,
        /// The radius needed [m].
        needed: f64,
    },
    /// A parameter is out of range.
    #[error("contact parameter {key} = {value} is invalid: {hint}")]
    BadParam {
        /// The field of [`ContactParams`].
        key: &'static str,
        /// Its value.
        value: f64,
        /// What is allowed.
        hint: &'static str,
    },
    /// A restored contact state ([`super::ContactState`]) does not fit the system or its bodies.
    #[error("contact state: {0}")]
    State(String),
}
