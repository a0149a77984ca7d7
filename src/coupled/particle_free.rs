//! The particle-free engine: `engine particleFree;` in `constant/demProperties`.
//!
//! A real configuration, not a stub: a coupled case with no particles, in which demPimpleFoam
//! must solve exactly what pimpleFoam solves (alpha_f = 1, no momentum exchange). It is how a
//! particle-free warm-up runs with the coupled solver, and the reference for the solver test.

use super::engine::{CoupledEngine, CouplingFields, EngineError, FluidState};

/// Engine with no particles: alpha_f = 1, K_sl = 0, S_exp = 0 in every cell.
#[derive(Debug, Clone)]
pub struct ParticleFree {
    n_cells: usize,
    time: f64,
}

impl ParticleFree {
    /// Engine for a mesh of `n_cells` cells, at time 0.
    pub fn new(n_cells: usize) -> Self {
        Self { n_cells, time: 0.0 }
    }
}

impl CoupledEngine for ParticleFree {
    fn n_cells(&self) -> usize {
        self.n_cells
    }

    fn n_particles(&self) -> usize {
        0
    }

    /// Without particles alpha is 1: either term is -grad p.
    fn alpha_pressure(&self) -> bool {
        false
    }

    fn time(&self) -> f64 {
        self.time
    }

    fn step(&mut self, fluid: &FluidState<'_>, out: &mut CouplingFields) -> Result<(), EngineError> {
        out.alpha.fill(1.0);
        out.ksl.fill(0.0);
        out.sexp.fill(0.0);
        self.time = fluid.time + fluid.dt;
        Ok(())
    }

    /// Nothing to write: no particles, no wall contacts, hence no erosion and no restart state.
    fn write(&mut self, _time_name: &str) -> Result<(), EngineError> {
        Ok(())
    }

    /// Nothing to restore: the state is the time alone, which the next step sets.
    fn restart(&mut self, _time_name: &str) -> Result<(), EngineError> {
        Ok(())
    }
}
