//! Tuning values of the contact pipeline, with defaults and units.

use super::group_damping::ClumpDamping;

/// Parameters of [`super::ContactSystem`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactParams {
    /// Verlet skin [m]; default 1e-4 m (0.2 sphere radius at d = 1 mm). Lists are rebuilt when
    /// some body has moved more than `skin / 2` since the last build.
    pub skin: f64,
    /// Below this relative angular speed [rad/s] the rolling torque ramps linearly to zero instead
    /// of keeping its full size and flipping sign each step; default 1e-2 rad/s.
    pub rolling_omega_eps: f64,
    /// A wall contact whose feature key changed inherits the history of an old contact of the
    /// same sphere whose normal is within this cosine [-]; default 0.8 (about 37°).
    pub handover_cos: f64,
    /// How the sub-sphere contacts of multi-sphere bodies are damped; default
    /// [`ClumpDamping::Group`] (restitution independent of how many sub-spheres touch).
    pub clump_damping: ClumpDamping,
}

impl Default for ContactParams {
    fn default() -> Self {
        ContactParams { skin: 1e-4, rolling_omega_eps: 1e-2, handover_cos: 0.8, clump_damping: ClumpDamping::Group }
    }
}
