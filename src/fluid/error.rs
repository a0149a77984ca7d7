//! [`FluidError`]: what can go wrong setting up or running the Rust fluid solver.

use crate::foam::FoamError;
use crate::mesh::{MeshError, MeshReadError};

/// An error of the fluid solver, naming the file and what to change.
#[derive(Debug, thiserror::Error)]
pub enum FluidError {
    /// A case file could not be read or parsed.
    #[error(transparent)]
    Foam(#[from] FoamError),
    /// The mesh could not be read.
    #[error(transparent)]
    MeshRead(#[from] MeshReadError),
    /// The mesh is invalid.
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// A case file parses but asks for something the solver does not do.
    #[error("{file}: {message}")]
    Case {
        /// The file to change.
        file: String,
        /// What is wrong.
        message: String,
    },
    /// An input array has the wrong length.
    #[error("{what}: {found} values where the mesh has {expected} cells")]
    Size {
        /// Which input.
        what: &'static str,
        /// Its length.
        found: usize,
        /// Cells of the mesh.
        expected: usize,
    },
    /// The deflated pressure solver could not be built or run.
    #[error(transparent)]
    Deflation(#[from] super::deflation::DeflationError),
    /// The solution blew up.
    #[error("the solution is not finite at t = {time} s (time step too large, or a bad boundary condition?)")]
    Diverged {
        /// Simulated time (s).
        time: f64,
    },
}
