//! The C ABI that OpenFOAM's coupling library calls (header `coupling-lib/include/erodem.h`).
//!
//! The header is the contract: [`sys`] holds the types bindgen generates from it, [`api`] the
//! `extern "C"` functions, each inside the panic boundary of [`guard`]. This layer only
//! translates (handles, length and finiteness checks, result codes, the panic boundary); behind
//! the opaque handle sits a `crate::coupled::CoupledEngine`, selected by `engine` in
//! `constant/demProperties` (`crate::coupled::select_engine`). Reference for users:
//! `docs/coupling.md`.

pub mod api;
mod error;
mod fields;
mod fp;
mod guard;
pub mod sys;

pub use api::{into_handle, ABI_VERSION};
pub use error::FfiError;
