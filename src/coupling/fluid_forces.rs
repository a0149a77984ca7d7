//! All fluid forces on one particle, as a breakdown (world frame, N).
//!
//! Formulas (PHYSICS.md, "Fluid forces on a particle"), w = u_f - v_p:
//! - drag F_d = K w, see `drag_force` (K = |F_d|/|w|, kg/s);
//! - lift, see `lift` (Omega = ½ curl u_f - omega_p);
//! - virtual mass F_vm = C_vm rho_f V_p (Du_f/Dt - dv_p/dt), split for an implicit integrator:
//!   the explicit part C_vm rho_f V_p Du_f/Dt is in `virtual_mass`, and the part
//!   -C_vm rho_f V_p dv_p/dt moves to the left-hand side as `added_mass`, so the particle obeys
//!   (m_p + added_mass) dv_p/dt = total. Evaluating dv_p/dt explicitly from the previous step
//!   is unstable for light particles (rho_p/rho_f < C_vm); the added-mass form is not.
//! - pressure gradient F_p = -V_p grad p (grad p dynamic, Pa/m);
//! - gravity m_p g and buoyancy -rho_f V_p g, buoyancy counted once (see `BuoyancyMode`).

use super::drag_force::prepared_drag;
use super::drag_law::{DragLaw, GanserK1, PreparedDrag};
use super::error::CouplingError;
use super::force_models::{BuoyancyMode, ForceModels};
use super::inputs::{FluidSample, ParticleShape, ParticleState};
use super::lift::lift_force;
use crate::math::{Quat, Vec3};

/// The fluid forces on one particle (world frame, N) and the coefficients an integrator needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FluidForces {
    /// Drag F_d (N).
    pub drag: Vec3,
    /// Spin lift F_L (N).
    pub lift: Vec3,
    /// Explicit part of the virtual-mass force, C_vm rho_f V_p Du_f/Dt (N); the rest is
    /// `added_mass`.
    pub virtual_mass: Vec3,
    /// Pressure-gradient force -V_p grad p (N); holds the buoyancy in `InPressureGradient` mode.
    pub pressure: Vec3,
    /// Explicit buoyancy -rho_f V_p g (N); zero unless the mode is `Explicit`.
    pub buoyancy: Vec3,
    /// Gravity m_p g (N).
    pub gravity: Vec3,
    /// Sum of all the above (N): the right-hand side of (m_p + added_mass) dv_p/dt = total.
    pub total: Vec3,
    /// Implicit drag coefficient K = |F_d|/|w| (kg/s), finite at w = 0: F_d = K (u_f - v_p).
    pub drag_coefficient: f64,
    /// Added mass C_vm rho_f V_p (kg) to add to m_p in the equation of motion (0 if off).
    pub added_mass: f64,
    /// Particle Reynolds number Re_p = rho_f d_v alpha_f |w| / mu (dimensionless).
    pub re_p: f64,
}

impl FluidForces {
    /// The force the fluid exerts (total minus gravity), N: what the fluid feels the opposite of
    /// (the virtual-mass part -added_mass dv_p/dt is not included).
    pub fn fluid_part(&self) -> Vec3 {
        self.total - self.gravity
    }
}

/// The fluid forces that `models` give on a particle of `shape` and `state` in `fluid`.
///
/// Every input is range-checked first, so that bad data gives an error, not NaN. For many
/// particles of one shape, [`ShapeForces`] checks the models and the shape and evaluates the
/// drag law's shape constants once: the same values, bit for bit.
pub fn fluid_forces(
    models: &ForceModels,
    fluid: &FluidSample,
    shape: &ParticleShape,
    state: &ParticleState,
) -> Result<FluidForces, CouplingError> {
    ShapeForces::new(models, shape)?.forces(fluid, state)
}

/// The force models applied to one particle shape, checked and with the drag law's shape
/// constants evaluated ([`crate::coupling::DragLaw::prepare`]): built once per shape, used for
/// every particle of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShapeForces {
    models: ForceModels,
    shape: ParticleShape,
    drag: PreparedDrag,
    /// Ganser with K1 `projectedArea` and the shape's `ideal` given: K1 follows the body's
    /// orientation in [`Self::forces_oriented`] (d_n from [`ParticleShape::projected_diameter`]).
    oriented_k1: bool,
}

impl ShapeForces {
    /// Checks `models` and `shape` and prepares the drag law for the shape. Ganser
    /// `projectedArea` needs the shape's `d_n` or its `ideal` shape.
    pub fn new(models: &ForceModels, shape: &ParticleShape) -> Result<Self, CouplingError> {
        models.check()?;
        shape.check()?;
        let oriented_k1 = models.drag == DragLaw::Ganser(GanserK1::ProjectedArea) && shape.ideal.is_some();
        let fixed = shape.d_n.map(|d_n| d_n / shape.d_v);
        // With an ideal shape K1 is set per call; d_n/d_v = 1 (the isometric K1) only fills the
        // slot, and `forces` refuses to use it without a fixed d_n.
        let drag = models.drag.prepare(shape.phi, if oriented_k1 { fixed.or(Some(1.0)) } else { fixed })?;
        Ok(Self { models: *models, shape: *shape, drag, oriented_k1 })
    }

    /// The shape these forces are for.
    pub fn shape(&self) -> &ParticleShape {
        &self.shape
    }

    /// The models these forces apply.
    pub fn models(&self) -> &ForceModels {
        &self.models
    }

    /// The fluid forces on a particle of this shape in `state` in `fluid` (both checked), with
    /// the shape's fixed d_n for Ganser `projectedArea` (an error if it has none: use
    /// [`Self::forces_oriented`]).
    pub fn forces(&self, fluid: &FluidSample, state: &ParticleState) -> Result<FluidForces, CouplingError> {
        fluid.check()?;
        state.check()?;
        if self.oriented_k1 && self.shape.d_n.is_none() {
            return Err(CouplingError::MissingProjectedDiameter);
        }
        self.evaluate(fluid, state, &self.drag)
    }

    /// [`Self::forces`] for a body at orientation `q` (body to world): with Ganser
    /// `projectedArea` and an ideal shape, K1 is that of d_n at this orientation and slip
    /// ([`ParticleShape::projected_diameter`]); otherwise the same as `forces`.
    pub fn forces_oriented(&self, fluid: &FluidSample, state: &ParticleState, q: &Quat) -> Result<FluidForces, CouplingError> {
        if !self.oriented_k1 {
            return self.forces(fluid, state);
        }
        fluid.check()?;
        state.check()?;
        let shape = &self.shape;
        let d_n = shape.projected_diameter(q, &(fluid.u - state.velocity)).ok_or(CouplingError::MissingProjectedDiameter)?;
        let drag = self.drag.with_dn_over_dv(shape.phi, d_n / shape.d_v)?;
        self.evaluate(fluid, state, &drag)
    }

    /// The forces with the drag law `drag` prepared for this shape (inputs checked by the caller).
    #[inline]
    fn evaluate(&self, fluid: &FluidSample, state: &ParticleState, drag: &PreparedDrag) -> Result<FluidForces, CouplingError> {
        let (models, shape) = (&self.models, &self.shape);
        let w = fluid.u - state.velocity;
        let d = prepared_drag(drag, models.voidage, shape.d_v, fluid.rho, fluid.mu, fluid.alpha_f, &w)?;

        let omega_rel = 0.5 * fluid.curl_u - state.angular_velocity;
        let lift = lift_force(models.lift, shape.d_v, fluid.rho, fluid.mu, &omega_rel, &w);

        let fluid_mass = fluid.rho * shape.volume;
        let (virtual_mass, added_mass) = if models.virtual_mass {
            let m_a = models.c_vm * fluid_mass;
            (m_a * fluid.du_dt, m_a)
        } else {
            (Vec3::zeros(), 0.0)
        };
        let pressure = if models.pressure_gradient { -shape.volume * fluid.grad_p } else { Vec3::zeros() };
        let buoyancy = match models.buoyancy {
            BuoyancyMode::Explicit => -fluid_mass * models.g,
            BuoyancyMode::InPressureGradient | BuoyancyMode::None => Vec3::zeros(),
        };
        let gravity = if models.gravity { state.mass * models.g } else { Vec3::zeros() };
        let total = d.force + lift + virtual_mass + pressure + buoyancy + gravity;
        Ok(FluidForces {
            drag: d.force,
            lift,
            virtual_mass,
            pressure,
            buoyancy,
            gravity,
            total,
            drag_coefficient: d.k,
            added_mass,
            re_p: d.re,
        })
    }
}
