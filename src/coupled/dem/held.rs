//! The per-body coupling state a fluid step holds through its sub-steps with `fluidStep`
//! updates, as a decomposed run's exchange carries it with a migrant (docs/parallel.md, "Held
//! weights and forces"): the serial engine holds it by id on one rank; in a decomposed run a
//! body that migrates mid-step must continue with the state its old owner held, bit for bit.

use crate::coupling::void_fraction::CellWeights;
use crate::dem::partition::HeldWeight;
use crate::math::Vec3;

/// [`super::CoupledDem`]'s held cell weights (`weightUpdate fluidStep`), lent to a
/// [`super::StepHook`] after each sub-step's deposits: the ids are the bodies' at that
/// deposit, ascending, the weights aligned with them (`None`: none held).
pub(in crate::coupled) struct HeldWeights<'a> {
    pub(super) ids: &'a mut Vec<u64>,
    pub(super) weights: &'a mut Vec<Option<CellWeights>>,
    /// The fluid velocity per cell of the current fluid step (undecomposed numbering).
    pub(super) cell_velocity: &'a mut [Vec3],
    /// The cells whose velocity came with a migrant's held weights this fluid step (this
    /// rank does not hold their fields: the deposit's halo check accepts them).
    pub(super) carried: &'a mut Vec<bool>,
    /// The cells whose fields this rank holds (`None`: all).
    pub(super) held_cells: Option<std::sync::Arc<crate::dem::FluidCells>>,
}

impl HeldWeights<'_> {
    /// Body `id`'s held weights with each cell's fluid velocity (`None`: none held).
    pub fn get(&self, id: u64) -> Option<Vec<HeldWeight>> {
        let k = self.ids.binary_search(&id).ok()?;
        let w = self.weights[k].as_ref()?;
        Some(w.cells.iter().map(|&(cell, weight)| HeldWeight { cell, weight, velocity: self.cell_velocity[cell as usize] }).collect())
    }

    /// Body `id` (a migrant just received) continues with `weights`, replacing what this rank
    /// held for it. The velocities of cells this rank does not hold are taken from the record
    /// (the sender held them: they are this fluid step's), and those cells marked carried; a
    /// held cell keeps its own value (the same, or, after the last sub-step's exchange, this
    /// step's where the record's is the last step's: the weights are then the end position's,
    /// within the new owner's halo).
    pub fn put(&mut self, id: u64, weights: Option<Vec<HeldWeight>>) {
        let weights = weights.map(|ws| {
            for w in &ws {
                let c = w.cell as usize;
                if self.held_cells.as_deref().is_some_and(|h| !h.held[c]) {
                    self.cell_velocity[c] = w.velocity;
                    self.carried[c] = true;
                }
            }
            CellWeights { cells: ws.iter().map(|w| (w.cell, w.weight)).collect() }
        });
        match self.ids.binary_search(&id) {
            Ok(k) => self.weights[k] = weights,
            Err(k) => {
                self.ids.insert(k, id);
                self.weights.insert(k, weights);
            }
        }
    }
}
