//! The C ABI that OpenFOAM's coupling library calls (header `coupling-lib/include/erodem.h`).
//!
//! The header is the contract: [`sys`] holds the types bindgen generates from it, [`api`] the
//! `extern "C"` functions, each inside the panic boundary of [`guard`]. Behind the opaque handle
//! sits a [`CoupledEngine`]: today the [`ParticleFree`] engine; the DEM engine plugs in behind
//! the same trait (selected by `engine` in `constant/demProperties`, see [`select_engine`]).
//! Reference for users: `docs/coupling.md`.

pub mod api;
pub mod case;
pub mod dem_engine;
pub mod engine;
mod error;
mod fields;
mod fp;
mod guard;
pub mod particle_free;
pub mod sys;

pub use api::{into_handle, ABI_VERSION};
pub use engine::{select_engine, CoupledEngine, CouplingFields, EngineError, FluidState, ENGINE_NAMES};
pub use error::FfiError;
pub use dem_engine::DemEngine;
pub use particle_free::ParticleFree;
