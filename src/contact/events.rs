//! What a step reports: wall contact events for erosion, counts and the time split.

use crate::math::Vec3;

/// One particle-wall contact of the step, for erosion accounting (Archard `|F_n| |v_t| dt`,
/// energies `|F_n v_n dt|`, `|F_t·v_t dt|`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallContactEvent {
    /// Body index.
    pub body: u32,
    /// Sub-sphere index within the body.
    pub sphere: u32,
    /// Wall triangle index.
    pub triangle: u32,
    /// polyMesh face id of that triangle ([`WallTriangle::face`]).
    pub face: u32,
    /// Wall patch index.
    pub patch: u16,
    /// Contact point on the wall [m].
    pub point: Vec3,
    /// Unit normal from the wall into the particle.
    pub normal: Vec3,
    /// Overlap [m].
    pub overlap: f64,
    /// Total normal force magnitude on the particle (>= 0) [N].
    pub normal_force: f64,
    /// Tangential force on the particle [N].
    pub tangential_force: Vec3,
    /// Normal velocity of the particle's contact point, relative to the wall [m/s] (< 0 approaching).
    pub normal_velocity: f64,
    /// Tangential slip velocity of the particle's contact point (v + omega × r_c) [m/s].
    pub tangential_velocity: Vec3,
    /// True on the first step of this contact's history (no stored or handed-over tangential
    /// displacement): an impact, for impact counts and impact-erosion models.
    pub new_contact: bool,
}

/// Counts and wall-clock time split of one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepStats {
    /// Time spent checking and rebuilding the neighbour lists [s].
    pub neighbour_seconds: f64,
    /// Time spent on particle-particle contacts, including the per-body gather [s].
    pub particle_seconds: f64,
    /// Time spent on particle-wall contacts and the history/event bookkeeping [s].
    pub wall_seconds: f64,
    /// Sub-sphere pair contacts.
    pub particle_contacts: usize,
    /// Sub-sphere wall contacts.
    pub wall_contacts: usize,
    /// Body pairs in contact this step whose sub-sphere contacts all began this step (no
    /// history): new particle-particle collisions, counted per body pair.
    pub new_pair_contacts: usize,
    /// Whether the neighbour lists were rebuilt in full this step.
    pub rebuilt: bool,
    /// Whether the lists were kept but changed this step: bodies added to them, or renumbered
    /// since the last step (`remap_bodies`); see `ContactSystem`'s doc.
    pub lists_updated: bool,
}
