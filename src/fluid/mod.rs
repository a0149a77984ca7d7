//! A pure-Rust incompressible finite-volume fluid solver, for comparison runs without OpenFOAM.
//!
//! Transient PISO (PIMPLE with one outer corrector) on a polyMesh, collocated variables, the
//! discretisation of icoFoam / pimpleFoam term by term (`docs/fluid.md`), and the volume-averaged
//! form of demPimpleFoam (α_f in continuity and momentum, the semi-implicit particle source
//! K_sl, S_exp). [`FluidCase`] reads a case's `0/`, `constant/` and `system/` and writes time
//! folders that OpenFOAM reads.

mod bc;
mod case;
pub mod deflation;
mod error;
pub mod fv;
pub mod gradient;
pub mod krylov;
pub mod ldu;
pub mod momentum;
mod piso;
mod settings;
pub mod turbulence;
pub mod wall_dist;

pub use bc::{BcRule, BoundaryField, FaceKind, PatchBc, KNOWN_TYPES};
pub use case::{time_name, FluidCase};
pub use error::FluidError;
pub use piso::{FluidSolver, StepReport};
pub use settings::{Convection, FluidSettings, PressureSolver, TurbulenceSettings, ViscousForm};
pub use turbulence::{KeCoeffs, RealizableKE};
