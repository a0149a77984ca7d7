//! erodem: a CFD-DEM engine that predicts how non-spherical particles erode pipe walls.
//!
//! The modules follow the pipeline of one coupled step: the case is read (`foam`), the mesh
//! answers geometric questions (`mesh`), particles are clumps of spheres (`particles`) that touch
//! each other and the walls (`contact`), the fluid acts on them and they on the fluid
//! (`coupling`), wall contacts wear the wall (`erosion`); `dem` runs the particle step. `fluid` is the pure-Rust fluid solver
//! for comparison runs, `ffi` the C ABI that OpenFOAM's solver calls, `cli` the `erodem` command.

pub mod cli;
pub mod contact;
pub mod coupled;
pub mod coupling;
pub mod dem;
pub mod erosion;
pub mod ffi;
pub mod fluid;
pub mod foam;
pub mod math;
pub mod mesh;
pub mod output;
pub mod particles;
