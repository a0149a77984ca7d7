//! The coupled engine: what the particles do in one fluid time step of a CFD-DEM run, behind the
//! [`CoupledEngine`] trait that both fluids drive (OpenFOAM's `demPimpleFoam` through the C ABI of
//! `crate::ffi`, and the pure-Rust fluid of `erodem run --fluid rust`).
//!
//! - [`engine`]: the trait, the fluid state handed in and the coupling fields handed back, and
//!   the selection by `engine <name>;` in `constant/demProperties` ([`select_engine`]);
//! - [`dem`]: [`CoupledDem`] (`engine dem;`), the DEM (`crate::dem::DemPipeline`) sub-stepped
//!   through each fluid step: fluid fields sampled at the bodies, deposits of the void fraction
//!   and the momentum source, balances, restart state at write times;
//! - [`particle_free`]: [`ParticleFree`] (`engine particleFree;`), no particles (alpha 1, no
//!   source), for the fluid alone through the same solver;
//! - [`parallel`]: [`parallel::ReplicatedEngine`], the engine of one rank of a parallel run
//!   (the serial engine on the all-gathered fluid fields; docs/parallel.md), and
//!   [`parallel::engine_for_rank`], which picks it or [`decomposed::DecomposedEngine`]
//!   (`parallel { particles decomposed; }`: each rank owns its cells' bodies);
//! - [`case`]: what the engines read of the case (the `engine` entry, mesh size).
//!
//! `crate::ffi` only translates: handles, the panic boundary, length checks, result codes.
//! Reference for users: `docs/coupling.md`.

pub mod case;
pub mod decomposed;
pub mod dem;
pub mod engine;
pub mod multi_rate;
pub mod parallel;
pub mod particle_free;

pub use dem::CoupledDem;
pub use engine::{select_engine, CoupledEngine, CouplingFields, EngineError, FluidState, ENGINE_NAMES};
pub use particle_free::ParticleFree;
