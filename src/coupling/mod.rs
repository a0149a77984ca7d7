//! Fluid-particle coupling physics: drag laws, lift, virtual mass, pressure gradient, buoyancy,
//! and back to the fluid: void fraction and momentum source ([`void_fraction`], [`source`]).
//!
//! Per particle: [`fluid_forces`] takes the fluid interpolated to the particle
//! ([`FluidSample`]), the particle's [`ParticleShape`] and [`ParticleState`], and returns the
//! [`FluidForces`] breakdown with the implicit drag coefficient. Formulas and units:
//! `docs/fluid-forces.md` and PHYSICS.md, "Fluid forces on a particle".

pub mod di_felice;
pub mod drag_force;
pub mod drag_law;
pub mod error;
pub mod face_reconstruction;
pub mod fluid_forces;
pub mod force_models;
pub mod ganser;
pub mod haider_levenspiel;
pub mod inputs;
pub mod lift;
pub mod sampling;
pub mod schiller_naumann;
pub mod smoothing;
pub mod source;
pub mod stokes;
pub mod void_fraction;
pub mod voidage;

pub use drag_force::{drag, prepared_drag, Drag, DragShape};
pub use drag_law::{DragLaw, GanserK1, PreparedDrag};
pub use error::CouplingError;
pub use face_reconstruction::{FaceReconstruction, SampledVelocity};
pub use fluid_forces::{fluid_forces, FluidForces, ShapeForces};
pub use force_models::{BuoyancyMode, ForceModels};
pub use inputs::{FluidSample, ParticleShape, ParticleState};
pub use lift::{lift_force, oesterle_dinh_cl, LiftModel};
pub use sampling::{CellField, FluidFields, FluidFieldsInput, SamplingError, SamplingStencil};
pub use stokes::{stokes_number, StokesDiameter};
pub use voidage::{VoidageCorrection, VoidageFactor};
