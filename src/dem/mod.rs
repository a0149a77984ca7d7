//! The particle engine's run: configuration (`constant/demProperties`), the world state, the
//! step pipeline, fluid-force hooks, injection, outflow, statistics and output.
//!
//! ```text
//! DemWorld (state: bodies, templates, contacts, erosion, injector, statistics)
//!   └─ DemPipeline::step(&mut world, &params, &mut fluid)      (scratch only)
//!        outflow → kick ½ → drift → inject → forces (gravity, fluid, contacts, wear) → kick ½ → non-finite
//! ```
//! `docs/dem.md` describes every step, every demProperties key and every output file.

pub mod build;
pub mod config;
pub mod engine;
pub mod fluid;
pub mod foam_fluid;
pub mod injection;
pub mod outflow;
pub mod output;
pub mod partition;
pub mod restart;
pub mod statistics;
pub mod world;

pub use build::{build_world, build_world_from_mesh, particle_template, DemRun};
pub use config::{CouplingSpec, DemConfig, FluidSpec, ForceUpdate, InitialParticle, InjectionSpec, InjectionVelocity, ParallelFluid, ParallelParticles, ShapeKind};
pub use engine::{BodyTemplate, DemParams, DemPipeline, DemWorld, StepReport};
pub use fluid::{BodyForces, FluidStepSums, NoFluid, UniformFluid};
pub use foam_fluid::{BodyRecord, FluidCells, FoamFluid};
pub use injection::{InjectionError, Injector, InjectorSettings, InjectorState, NewBody};
pub use restart::{read_state, write_gathered_state, write_state, GatheredState, RestartError};
pub use statistics::DemStatistics;

/// Everything that can stop a DEM run. Bodies that leave the mesh or go non-finite do not stop
/// it: they are removed, reported and counted.
#[derive(Debug, thiserror::Error)]
pub enum DemError {
    /// demProperties or another case file (names the file, line and key).
    #[error(transparent)]
    Foam(#[from] crate::foam::FoamError),
    /// The mesh.
    #[error(transparent)]
    Mesh(#[from] crate::mesh::MeshReadError),
    #[error("mesh: {0}")]
    MeshGeometry(#[from] crate::mesh::MeshError),
    /// Particle shape or state.
    #[error("particles: {0}")]
    Particle(#[from] crate::particles::ParticleError),
    /// Materials and interactions.
    #[error("materials: {0}")]
    Material(#[from] crate::contact::MaterialError),
    /// The contact pipeline.
    #[error("contacts: {0}")]
    Contact(#[from] crate::contact::ContactError),
    /// Fluid forces.
    #[error("fluid forces: {0}")]
    Fluid(#[from] crate::coupling::CouplingError),
    /// Injection.
    #[error("injection: {0}")]
    Injection(#[from] InjectionError),
    /// Particles that start overlapping a wall or each other.
    #[error("{0}")]
    Overlap(String),
    /// Anything else wrong with the case (names what to change).
    #[error("{0}")]
    Case(String),
    /// Writing output.
    #[error("cannot write {path}: {source}")]
    Io { path: String, #[source] source: std::io::Error },
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
    /// Restart files (names the file and what is wrong with it).
    #[error(transparent)]
    Restart(#[from] restart::RestartError),
    /// Writing the erosion fields, profiles and summary.
    #[error("erosion output: {0}")]
    ErosionOutput(#[from] crate::erosion::ErosionOutputError),
}
