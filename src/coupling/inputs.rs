//! Per-particle inputs of the fluid forces: the fluid interpolated to the particle, the
//! particle's shape and its motion. The caller interpolates; this module only computes forces.

use super::error::{finite_vec, positive, unit_fraction, CouplingError};
use crate::math::{Quat, Vec3};
use crate::particles::projected_area::area_equivalent_diameter;
use crate::particles::IdealShape;

/// The fluid at one particle's centre (world frame, SI units).
///
/// Pressure is **dynamic** here (Pa/m). Incompressible OpenFOAM solvers keep p kinematic
/// (p/rho, m²/s²): multiply its gradient by rho, e.g. with [`FluidSample::kinematic_grad_p`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FluidSample {
    /// Fluid velocity u_f (m/s).
    pub u: Vec3,
    /// Dynamic pressure gradient grad p (Pa/m = N/m³). Whether it holds the hydrostatic part
    /// rho_f g decides the buoyancy mode (see `BuoyancyMode`).
    pub grad_p: Vec3,
    /// Vorticity curl u_f (1/s).
    pub curl_u: Vec3,
    /// Material derivative of the fluid velocity Du_f/Dt = du/dt + (u.grad) u (m/s²).
    pub du_dt: Vec3,
    /// Fluid volume fraction alpha_f in (0, 1] (dimensionless).
    pub alpha_f: f64,
    /// Fluid density rho_f (kg/m³).
    pub rho: f64,
    /// Fluid dynamic viscosity mu (Pa s). OpenFOAM's `nu` is kinematic: mu = rho nu.
    pub mu: f64,
}

impl FluidSample {
    /// A still fluid (u = 0, no gradients, alpha_f = 1) of density `rho` (kg/m³) and dynamic
    /// viscosity `mu` (Pa s).
    pub fn still(rho: f64, mu: f64) -> Self {
        Self { u: Vec3::zeros(), grad_p: Vec3::zeros(), curl_u: Vec3::zeros(), du_dt: Vec3::zeros(), alpha_f: 1.0, rho, mu }
    }

    /// Dynamic grad p (Pa/m) from a kinematic one (grad(p/rho), m/s²) and the density (kg/m³).
    pub fn kinematic_grad_p(grad_p_kinematic: Vec3, rho: f64) -> Vec3 {
        grad_p_kinematic * rho
    }

    /// Checks the ranges: rho, mu > 0, alpha_f in (0, 1], every vector finite.
    pub fn check(&self) -> Result<(), CouplingError> {
        positive("fluid density rho (kg/m3)", self.rho)?;
        positive("fluid dynamic viscosity mu (Pa s)", self.mu)?;
        unit_fraction("fluid volume fraction alpha_f", self.alpha_f)?;
        finite_vec("fluid velocity u (m/s)", &self.u)?;
        finite_vec("pressure gradient grad_p (Pa/m)", &self.grad_p)?;
        finite_vec("vorticity curl_u (1/s)", &self.curl_u)?;
        finite_vec("fluid acceleration du_dt (m/s2)", &self.du_dt)
    }
}

/// The shape of one particle as the fluid forces see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParticleShape {
    /// Volume-equivalent diameter d_v = (6 V/pi)^(1/3) (m); used for drag, Re_p and lift.
    pub d_v: f64,
    /// Sphericity phi = (area of the volume-equivalent sphere)/(actual area), in (0, 1].
    pub phi: f64,
    /// Particle volume V_p (m³); used for virtual mass, pressure gradient and buoyancy.
    pub volume: f64,
    /// Diameter of the circle with the particle's projected area normal to the slip velocity
    /// (m), for Ganser's orientation-dependent K1, fixed whatever the orientation; `None` where
    /// not known. Used only when `ideal` is `None` or no orientation is given.
    pub d_n: Option<f64>,
    /// The ideal shape the particle stands for, in its body frame (cylinder axis = body z):
    /// with an orientation ([`crate::coupling::ShapeForces::forces_oriented`]), Ganser's d_n
    /// is computed at every call from its projected area normal to the slip velocity
    /// ([`ParticleShape::projected_diameter`]). `None`: d_n is the fixed `d_n`.
    pub ideal: Option<IdealShape>,
}

impl ParticleShape {
    /// A sphere of diameter `d` (m): d_v = d, phi = 1, V = pi d³/6, d_n = d (any orientation).
    pub fn sphere(d: f64) -> Self {
        Self { d_v: d, phi: 1.0, volume: std::f64::consts::PI * d * d * d / 6.0, d_n: Some(d), ideal: Some(IdealShape::Sphere { diameter: d }) }
    }

    /// Ganser's d_n (m) of a body of this shape at orientation `q` (body to world) for the slip
    /// velocity `w` = u_f - v_p (world frame): the diameter of the circle with the area A of
    /// the ideal shape projected along w, d_n = sqrt(4 A/pi). For the cylinder (diameter d,
    /// length L, axis a = q e_z, cos t = |a·w|/|w|) A = (pi d²/4)|cos t| + d L |sin t|
    /// ([`IdealShape::projected_area`]); for a sphere A = pi d²/4, d_n = d. At w = 0 the
    /// direction is undefined: the orientation average A = S/4 (Cauchy's formula for a convex
    /// body of surface area S) is used. The ideal shape, not the union of the clump's spheres:
    /// the clumps approximate the cylinder, and the union's projected area (its bumps) is not
    /// what Ganser's correlation was fitted with. `None` without `ideal`: the fixed `d_n`.
    pub fn projected_diameter(&self, q: &Quat, w: &Vec3) -> Option<f64> {
        let Some(ideal) = &self.ideal else { return self.d_n };
        // |w|² > 0 (not only a component): a slip so small that its square underflows has no
        // direction to normalise either.
        let area = if w.norm_squared() > 0.0 { ideal.projected_area(&q.inverse_transform_vector(w)) } else { 0.25 * ideal.surface_area() };
        Some(area_equivalent_diameter(area))
    }

    /// Checks the ranges: d_v, volume > 0, phi in (0, 1], d_n and the ideal shape's sizes > 0
    /// when given.
    pub fn check(&self) -> Result<(), CouplingError> {
        positive("volume-equivalent diameter d_v (m)", self.d_v)?;
        unit_fraction("sphericity phi", self.phi)?;
        positive("particle volume (m3)", self.volume)?;
        if let Some(d_n) = self.d_n {
            positive("projected-area diameter d_n (m)", d_n)?;
        }
        match self.ideal {
            Some(IdealShape::Sphere { diameter }) => {
                positive("ideal sphere diameter (m)", diameter)?;
            }
            Some(IdealShape::Cylinder { diameter, length }) => {
                positive("ideal cylinder diameter (m)", diameter)?;
                positive("ideal cylinder length (m)", length)?;
            }
            None => {}
        }
        Ok(())
    }
}

/// The motion and mass of one particle (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParticleState {
    /// Particle mass m_p (kg); for a clump, the clump's mass.
    pub mass: f64,
    /// Velocity of the centre of mass v_p (m/s).
    pub velocity: Vec3,
    /// Angular velocity omega_p (rad/s).
    pub angular_velocity: Vec3,
}

impl ParticleState {
    /// Checks the ranges: mass > 0, vectors finite.
    pub fn check(&self) -> Result<(), CouplingError> {
        positive("particle mass (kg)", self.mass)?;
        finite_vec("particle velocity (m/s)", &self.velocity)?;
        finite_vec("particle angular velocity (rad/s)", &self.angular_velocity)
    }
}
