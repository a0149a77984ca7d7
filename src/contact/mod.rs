//! Contact mechanics: Hertz-Mindlin particle-particle and particle-wall contacts, neighbour search.
//!
//! The pipeline ([`ContactSystem::compute`]) reads a [`BodyView`] (bodies = clumps or single
//! spheres, with their sub-spheres in world coordinates), finds contacts through Verlet lists,
//! evaluates the [`kernel`] per sub-sphere contact with its stored history, and adds forces and
//! torques about each body's centre of mass. Wall contacts are reported as
//! [`WallContactEvent`]s for erosion. Formulas and rules: `docs/contacts.md`.

pub mod body_view;
pub mod error;
pub mod events;
pub mod group_damping;
pub mod history;
pub mod kernel;
pub mod material;
pub mod neighbour;
pub mod params;
pub mod state;
pub mod system;
pub mod triangle;
pub mod wall_contact;
pub mod wall_mesh;

pub use history::{HistoryTable, PairKey, WallKey, WallMemory};
pub use kernel::{hertz_mindlin, KernelInput, KernelOutput};
pub use material::{InteractionParams, Material, MaterialError, MaterialTable, PairCoefficients};
pub use params::ContactParams;
pub use body_view::BodyView;
pub use error::ContactError;
pub use events::{StepStats, WallContactEvent};
pub use group_damping::ClumpDamping;
pub use state::ContactState;
pub use system::ContactSystem;
pub use wall_mesh::WallMesh;
