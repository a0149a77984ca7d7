//! What a [`super::ContactSystem`] carries from one step to the next, exported for restarts:
//! the contact histories and the Verlet lists with the body positions they were built at (the
//! rebuild decision and the summation order depend on them, so a restored run steps exactly
//! like the one that wrote it).

use super::history::{PairKey, WallKey, WallMemory};
use crate::math::Vec3;

/// The carried-over state of a contact system ([`super::ContactSystem::export_state`],
/// [`super::ContactSystem::import_state`]). Body indices are those of the caller's body arrays.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ContactState {
    /// Particle-particle histories (tangential displacement of i relative to j, m), keys ascending.
    pub pair_history: Vec<(PairKey, Vec3)>,
    /// Particle-wall histories (tangential displacement m, last normal), keys ascending.
    pub wall_history: Vec<(WallKey, WallMemory)>,
    /// Body centres at the last list build (m); empty: the lists are rebuilt at the next step.
    pub built_at: Vec<Vec3>,
    /// Candidate body pairs `(i, j)`, `i < j`, ascending.
    pub pairs: Vec<(u32, u32)>,
    /// Per-body wall candidate lists: row starts (one per body plus one) and triangle indices.
    pub wall_list_start: Vec<u32>,
    pub wall_list_triangles: Vec<u32>,
    /// Full neighbour-list builds so far.
    pub rebuilds: usize,
    /// Incremental list updates so far (`ContactSystem::list_updates`).
    pub list_updates: usize,
    /// Slots of bodies without lists yet (ascending; their `built_at` entries are unused):
    /// they get theirs at the next step.
    pub unbuilt: Vec<u32>,
    /// The lists were renumbered since the last step, which then reports `lists_updated`.
    pub renumbered: bool,
}
