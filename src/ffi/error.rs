//! Errors of the C ABI layer and their result codes.

use crate::coupled::EngineError;
use super::sys::erodem_result;

/// Everything a call through the C ABI can fail with; [`FfiError::code`] is what C sees and the
/// Display text is what `erodem_last_error` returns.
#[derive(Debug, thiserror::Error)]
pub enum FfiError {
    /// A required pointer was NULL.
    #[error("{0} is NULL")]
    Null(&'static str),
    /// An array length differs from what the mesh needs.
    #[error("field {field}: expected {}, got {got}", expected(*per_cell, *n_cells))]
    Length { field: &'static str, per_cell: usize, n_cells: usize, got: usize },
    /// The fluid passed a different cell count than the engine was built for.
    #[error("n_cells: the engine was built for {engine} cells (constant/polyMesh of the case), the fluid passed {fluid}")]
    CellCount { engine: usize, fluid: usize },
    /// NaN or infinity in a field.
    #[error("field {field}: non-finite value {value} in cell {cell}{}", component(*per_cell, *index))]
    NonFinite { field: &'static str, cell: usize, index: usize, per_cell: usize, value: f64 },
    /// A scalar argument out of range or a string that is not UTF-8.
    #[error("{0}")]
    Invalid(String),
    /// The engine failed.
    #[error(transparent)]
    Engine(#[from] EngineError),
    /// The engine panicked (a bug), or an earlier panic left it unusable.
    #[error("panic in the particle engine: {0}")]
    Panic(String),
}

fn expected(per_cell: usize, n_cells: usize) -> String {
    if per_cell == 1 {
        format!("{n_cells} values")
    } else {
        format!("{per_cell}*{n_cells} values")
    }
}

fn component(per_cell: usize, index: usize) -> String {
    if per_cell == 3 {
        format!(" (component {})", ["x", "y", "z"][index % 3])
    } else {
        String::new()
    }
}

impl FfiError {
    /// The result code C sees.
    pub fn code(&self) -> erodem_result {
        match self {
            FfiError::Null(_) => erodem_result::ERODEM_ERR_NULL_ARGUMENT,
            FfiError::Length { .. } | FfiError::CellCount { .. } => erodem_result::ERODEM_ERR_LENGTH,
            FfiError::NonFinite { .. } => erodem_result::ERODEM_ERR_NON_FINITE,
            FfiError::Invalid(_) => erodem_result::ERODEM_ERR_INVALID_ARGUMENT,
            FfiError::Panic(_) => erodem_result::ERODEM_ERR_PANIC,
            FfiError::Engine(e) => match e {
                EngineError::Case(_) | EngineError::UnknownEngine { .. } | EngineError::Config(_) => erodem_result::ERODEM_ERR_CASE,
                EngineError::Particle(_) => erodem_result::ERODEM_ERR_PARTICLE,
                EngineError::Io { .. } => erodem_result::ERODEM_ERR_IO,
            },
        }
    }
}
