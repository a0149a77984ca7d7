//! The fluid-force hook of the step pipeline: what the fluid does to the bodies.
//!
//! The pipeline fills `force` with gravity m g and then asks a [`BodyForces`] to add the fluid's
//! share (drag, lift, virtual mass, pressure gradient, buoyancy) and the added mass of the
//! virtual-mass force. [`NoFluid`] adds nothing; [`UniformFluid`] is a steady uniform stream
//! (demProperties `fluid { type uniform; ... }`); the OpenFOAM fields plug in the same way,
//! through an implementation that interpolates the cell fields at each body.

use rayon::prelude::*;

use super::DemError;
use crate::coupling::{CouplingError, FluidForces, FluidSample, ForceModels, ParticleShape, ParticleState, ShapeForces};
use crate::math::Vec3;
use crate::particles::BodySet;

/// Sums of one force evaluation, for the run statistics.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FluidStepSums {
    /// Sum over bodies of |F_drag| (N).
    pub drag_magnitude: f64,
    /// Bodies that got a drag force.
    pub bodies: usize,
}

/// Adds fluid forces to the bodies (one call per DEM step).
pub trait BodyForces: Send {
    /// Adds the fluid forces [N] and torques [N m, about the centre, world frame] on every body
    /// to `force` and `torque` (which already hold gravity), and writes the added mass [kg] of
    /// each body (0 without virtual mass) to `added_mass`. `shapes[k]` is the fluid-force shape
    /// of template `k`.
    fn add_forces(
        &mut self,
        bodies: &BodySet,
        shapes: &[ParticleShape],
        force: &mut [Vec3],
        torque: &mut [Vec3],
        added_mass: &mut [f64],
    ) -> Result<FluidStepSums, DemError>;

    /// Fluid velocity at `p` [m/s] (for `injection { velocity fluid; }`), `None` without a fluid.
    fn velocity_at(&self, p: &Vec3) -> Option<Vec3>;

    /// |F_drag| [N] on body `i` in the last `add_forces` (0 for a body it gave no drag), for
    /// the run statistics' mean drag in the bend.
    fn body_drag(&self, i: usize) -> f64;
}

/// Per template, the force models prepared for its fluid-force shape ([`ShapeForces`]: models
/// and shape checked, drag-law shape constants evaluated), rebuilt only when the models or the
/// shapes handed to `add_forces` change.
#[derive(Debug, Clone, Default)]
pub struct PreparedShapes {
    forces: Vec<ShapeForces>,
}

impl PreparedShapes {
    /// Prepares `models` for every shape of `shapes` unless that is what is held.
    pub fn update(&mut self, models: &ForceModels, shapes: &[ParticleShape]) -> Result<(), CouplingError> {
        let held = self.forces.len() == shapes.len() && self.forces.iter().zip(shapes).all(|(f, s)| f.shape() == s && f.models() == models);
        if !held {
            self.forces = shapes.iter().map(|s| ShapeForces::new(models, s)).collect::<Result<_, _>>()?;
        }
        Ok(())
    }

    /// The prepared forces, by template (after [`Self::update`]).
    pub fn forces(&self) -> &[ShapeForces] {
        &self.forces
    }
}

/// The fluid forces on body `i` of `bodies` in `fluid`, with `prepared[k]` the forces of its
/// template k ([`PreparedShapes::forces`]): the per-body evaluation every fluid hook shares.
/// The body's orientation goes in, so Ganser `projectedArea` sees its current d_n
/// ([`ParticleShape::projected_diameter`]).
#[inline]
pub fn body_fluid_forces(prepared: &[ShapeForces], bodies: &BodySet, i: usize, fluid: &FluidSample) -> Result<FluidForces, CouplingError> {
    let k = bodies.template[i] as usize;
    let state = ParticleState { mass: bodies.inertia[k].mass, velocity: bodies.velocity[i], angular_velocity: bodies.angular_velocity_world(i) };
    prepared[k].forces_oriented(fluid, &state, &bodies.orientation[i])
}

/// No fluid: nothing is added.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoFluid;

impl BodyForces for NoFluid {
    fn add_forces(&mut self, _: &BodySet, _: &[ParticleShape], _: &mut [Vec3], _: &mut [Vec3], added_mass: &mut [f64]) -> Result<FluidStepSums, DemError> {
        added_mass.fill(0.0);
        Ok(FluidStepSums::default())
    }

    fn velocity_at(&self, _: &Vec3) -> Option<Vec3> {
        None
    }

    fn body_drag(&self, _: usize) -> f64 {
        0.0
    }
}

/// A steady uniform fluid: velocity `sample.u`, no gradients, alpha_f = 1, through
/// [`crate::coupling::fluid_forces`] with `models` (gravity must be off: the pipeline adds m g).
#[derive(Debug, Clone)]
pub struct UniformFluid {
    pub sample: FluidSample,
    pub models: ForceModels,
    drag: Vec<f64>,
    prepared: PreparedShapes,
}

impl UniformFluid {
    /// A uniform stream of velocity `u` (m/s), density `rho` (kg/m³), dynamic viscosity `mu`
    /// (Pa s). Gravity is switched off in `models` (the pipeline applies it).
    pub fn new(u: Vec3, rho: f64, mu: f64, models: ForceModels) -> Result<Self, DemError> {
        let sample = FluidSample { u, ..FluidSample::still(rho, mu) };
        sample.check()?;
        let models = ForceModels { gravity: false, ..models };
        models.check()?;
        Ok(Self { sample, models, drag: Vec::new(), prepared: PreparedShapes::default() })
    }
}

impl BodyForces for UniformFluid {
    fn add_forces(
        &mut self,
        bodies: &BodySet,
        shapes: &[ParticleShape],
        force: &mut [Vec3],
        _torque: &mut [Vec3],
        added_mass: &mut [f64],
    ) -> Result<FluidStepSums, DemError> {
        let n = bodies.len();
        self.drag.resize(n, 0.0);
        self.prepared.update(&self.models, shapes)?;
        let (prepared, sample) = (self.prepared.forces(), &self.sample);
        force
            .par_iter_mut()
            .zip(added_mass.par_iter_mut())
            .zip(self.drag.par_iter_mut())
            .enumerate()
            .with_min_len(256)
            .try_for_each(|(i, ((f, ma), drag))| {
                let ff = body_fluid_forces(prepared, bodies, i, sample)?;
                *f += ff.total;
                *ma = ff.added_mass;
                *drag = ff.drag.norm();
                Ok::<(), CouplingError>(())
            })?;
        // Summed in body order: independent of the thread count.
        Ok(FluidStepSums { drag_magnitude: self.drag.iter().sum(), bodies: n })
    }

    fn velocity_at(&self, _: &Vec3) -> Option<Vec3> {
        Some(self.sample.u)
    }

    fn body_drag(&self, i: usize) -> f64 {
        self.drag.get(i).copied().unwrap_or(0.0)
    }
}
