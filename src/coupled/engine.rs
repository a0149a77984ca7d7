//! The engine behind the C handle: the trait every particle engine implements, the data it gets
//! and returns each fluid time step, and the selection by name from `constant/demProperties`.

use std::path::{Path, PathBuf};

use super::case::{self, CaseError};
use super::dem::CoupledDem;
use super::particle_free::ParticleFree;

/// Names accepted by `engine <name>;` in `constant/demProperties`.
pub const ENGINE_NAMES: &[&str] = &["particleFree", "dem"];

/// The fluid state of one coupled step, checked by the FFI layer: every slice has the length
/// its doc states and holds only finite values, `dt > 0`, `rho > 0`, `nu > 0`.
/// Vector fields are cell-major and interleaved (`[x0, y0, z0, x1, ...]`).
#[derive(Debug, Clone, Copy)]
pub struct FluidState<'a> {
    /// Fluid time of these fields [s]; the particles advance to `time + dt`.
    pub time: f64,
    /// Fluid time step [s].
    pub dt: f64,
    /// Cells of the mesh.
    pub n_cells: usize,
    /// Fluid velocity [m/s], `3 n_cells`.
    pub u: &'a [f64],
    /// Kinematic pressure p/rho [m²/s²], `n_cells`.
    pub p: &'a [f64],
    /// Kinematic pressure gradient [m/s²], `3 n_cells`.
    pub grad_p: &'a [f64],
    /// Vorticity curl U [1/s], `3 n_cells`.
    pub curl_u: &'a [f64],
    /// Material derivative of U [m/s²], `3 n_cells`.
    pub dudt: &'a [f64],
    /// Void fraction the fluid step used [-], `n_cells`.
    pub alpha: &'a [f64],
    /// Fluid density [kg/m³].
    pub rho: f64,
    /// Kinematic viscosity [m²/s].
    pub nu: f64,
}

/// The coupling fields an engine returns, sized for the mesh. The FFI layer owns them (scratch
/// reused every step) and copies them to the caller only when the step succeeded and every
/// value is finite. An engine must set every entry.
#[derive(Debug, Clone, PartialEq)]
pub struct CouplingFields {
    /// New void fraction alpha_f [-], `n_cells`.
    pub alpha: Vec<f64>,
    /// Drag coefficient K_sl [kg m⁻³ s⁻¹], `n_cells` (fluid adds `-fvm::Sp(Ksl/rho, U)`).
    pub ksl: Vec<f64>,
    /// Explicit momentum source [N/m³], `3 n_cells` (fluid adds `Sexp/rho`).
    pub sexp: Vec<f64>,
}

impl CouplingFields {
    /// Fields for `n_cells` cells: alpha = 1, no sources.
    pub fn new(n_cells: usize) -> Self {
        Self { alpha: vec![1.0; n_cells], ksl: vec![0.0; n_cells], sexp: vec![0.0; 3 * n_cells] }
    }
}

/// What an engine can report as failed. Each variant maps to one result code of the ABI.
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    /// The case is missing something or is inconsistent (`ERODEM_ERR_CASE`).
    #[error(transparent)]
    Case(#[from] CaseError),
    /// Unknown engine name in demProperties (`ERODEM_ERR_CASE`).
    #[error("{path}: unknown engine `{name}`; valid engines: {valid}")]
    UnknownEngine { path: PathBuf, name: String, valid: String },
    /// demProperties or the mesh cannot build the engine, or a restart is refused
    /// (`ERODEM_ERR_CASE`); the message names the file and key.
    #[error("{0}")]
    Config(String),
    /// The particle state failed (`ERODEM_ERR_PARTICLE`).
    #[error("particles: {0}")]
    Particle(String),
    /// Reading or writing a file failed (`ERODEM_ERR_IO`).
    #[error("{path}: {source}")]
    Io { path: PathBuf, #[source] source: std::io::Error },
}

/// A particle engine driven by the fluid solver, one call per fluid time step.
/// `Send` because OpenFOAM may create and use the handle on any one thread.
pub trait CoupledEngine: Send {
    /// Cells of the mesh the engine was built for.
    fn n_cells(&self) -> usize;
    /// Particles currently in the domain.
    fn n_particles(&self) -> usize;
    /// Simulated time of the particles [s].
    fn time(&self) -> f64;
    /// Whether the fluid's pressure term is -alpha grad p (the particles feel -V_p grad p and
    /// its reaction is not in S_exp) rather than -grad p (docs/coupling.md "Pressure").
    fn alpha_pressure(&self) -> bool;
    /// Wall seconds spent exchanging with the other ranks of a parallel run in the last call
    /// (waiting on them included); 0 for a serial engine.
    fn comm_seconds(&self) -> f64 {
        0.0
    }
    /// This engine's rank and the run's rank count; `(0, 1)` serial.
    fn ranks(&self) -> (usize, usize) {
        (0, 1)
    }
    /// Silences the engine's log lines on stderr (the ranks other than 0 of a parallel run,
    /// whose lines would repeat rank 0's); errors are still returned.
    fn set_quiet(&mut self, _quiet: bool) {}
    /// A checksum of the particle state (ids, positions, velocities, orientations, bit for
    /// bit): equal for engines that followed the same path. 0 for an engine without particles.
    fn state_checksum(&self) -> u64 {
        0
    }
    /// Advances the particles from `fluid.time` to `fluid.time + fluid.dt` and fills `out`
    /// (sized for [`n_cells`](Self::n_cells)) with alpha_f, K_sl and the explicit source.
    fn step(&mut self, fluid: &FluidState<'_>, out: &mut CouplingFields) -> Result<(), EngineError>;
    /// Writes particle state, erosion fields and restart data into time directory `time_name`.
    fn write(&mut self, time_name: &str) -> Result<(), EngineError>;
    /// Before the first step: restores the state written at `time_name` when the time
    /// directory has one, otherwise starts fresh (and says so on stderr).
    fn restart(&mut self, time_name: &str) -> Result<(), EngineError>;
}

/// Builds the engine `constant/demProperties` names (`engine <name>;`, see [`ENGINE_NAMES`])
/// for the case at `case` (for a decomposed run, the processor directory).
pub fn select_engine(case: &Path) -> Result<Box<dyn CoupledEngine>, EngineError> {
    let n_cells = case::cell_count(case)?;
    let name = case::engine_name(case, ENGINE_NAMES)?;
    match name.as_str() {
        "particleFree" => Ok(Box::new(ParticleFree::new(n_cells))),
        "dem" => Ok(Box::new(CoupledDem::new(case, n_cells)?)),
        _ => Err(EngineError::UnknownEngine {
            path: case.join("constant").join("demProperties"),
            name,
            valid: ENGINE_NAMES.join(", "),
        }),
    }
}
