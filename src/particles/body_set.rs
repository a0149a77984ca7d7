//! Rigid-body state of all particles in flat arrays (structure of arrays), the layout the
//! contact and integration loops read.

use super::ParticleError;
use crate::math::{Quat, Vec3};

/// Mass and principal moments of inertia of one particle type (a template at a density).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyInertia {
    /// Mass (kg).
    pub mass: f64,
    /// Principal moments of inertia about body x, y, z (kg m²).
    pub principal: Vec3,
    /// 1 / mass (1/kg), 1 / principal (1/(kg m²)) and whether the moments are equal to
    /// round-off: the integrator multiplies instead of dividing (a division costs several
    /// multiplications, and every body needs eight per step).
    inverse_mass: f64,
    inverse_principal: Vec3,
    isotropic: bool,
    /// The body axis about which the body is a symmetric top (the other two moments equal to
    /// round-off), 3 if none or isotropic.
    symmetric_axis: u8,
}

impl BodyInertia {
    /// 1 / mass (1/kg).
    #[inline]
    pub fn inverse_mass(&self) -> f64 {
        self.inverse_mass
    }

    /// 1 / principal moment about each body axis (1/(kg m²)).
    #[inline]
    pub fn inverse_principal(&self) -> Vec3 {
        self.inverse_principal
    }

    /// Whether the principal moments are equal to round-off (a sphere, or a clump with cubic
    /// symmetry): the free rotor is then one rotation about omega.
    #[inline]
    pub fn is_isotropic(&self) -> bool {
        self.isotropic
    }

    /// Body axis k (0, 1, 2) of a symmetric top: the moments about the two other axes are
    /// equal to round-off (1e-12 relative) and differ from the one about k. The free rotor then
    /// has a closed-form flow (`integrator`). `None` for isotropic and asymmetric bodies.
    #[inline]
    pub fn symmetric_axis(&self) -> Option<usize> {
        (self.symmetric_axis < 3).then_some(self.symmetric_axis as usize)
    }

    /// Validated mass properties: all positive and finite.
    pub fn new(mass: f64, principal: Vec3) -> Result<BodyInertia, ParticleError> {
        if mass.is_finite() && mass > 0.0 && principal.iter().all(|v| v.is_finite() && *v > 0.0) {
            let (lo, hi) = (principal.min(), principal.max());
            let isotropic = hi - lo <= 1e-12 * hi;
            let equal = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.max(b);
            let symmetric_axis = match () {
                _ if isotropic => 3,
                _ if equal(principal.y, principal.z) => 0,
                _ if equal(principal.z, principal.x) => 1,
                _ if equal(principal.x, principal.y) => 2,
                _ => 3,
            };
            Ok(BodyInertia { mass, principal, inverse_mass: 1.0 / mass, inverse_principal: principal.map(|v| 1.0 / v), isotropic, symmetric_axis })
        } else {
            Err(ParticleError::Inertia { mass, principal: [principal.x, principal.y, principal.z] })
        }
    }
}

/// The initial state of one body to add.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyInit {
    /// Index into [`BodySet::inertia`].
    pub template: u32,
    /// Centroid position, world frame (m).
    pub position: Vec3,
    /// Orientation, body to world.
    pub orientation: Quat,
    /// Velocity of the centroid, world frame (m/s).
    pub velocity: Vec3,
    /// Angular velocity, world frame (rad/s).
    pub angular_velocity: Vec3,
}

/// All rigid bodies. Index `i` of every array is body `i`; `ids` are stable across removals.
#[derive(Debug, Clone, Default)]
pub struct BodySet {
    /// Mass properties per template id.
    pub inertia: Vec<BodyInertia>,
    /// Stable id of each body (for output), assigned in order of addition.
    pub ids: Vec<u64>,
    /// Template id of each body.
    pub template: Vec<u32>,
    /// Centroid positions, world frame (m).
    pub position: Vec<Vec3>,
    /// Orientations, body to world (unit quaternions).
    pub orientation: Vec<Quat>,
    /// Centroid velocities, world frame (m/s).
    pub velocity: Vec<Vec3>,
    /// Angular velocities in the body frame (rad/s), along the principal axes.
    pub omega_body: Vec<Vec3>,
    /// Total forces, world frame (N); cleared by [`BodySet::clear_forces`].
    pub force: Vec<Vec3>,
    /// Total torques about the centroid, world frame (N m).
    pub torque: Vec<Vec3>,
    next_id: u64,
}

impl BodySet {
    /// An empty set with the given particle types.
    pub fn new(inertia: Vec<BodyInertia>) -> BodySet {
        BodySet { inertia, ..Default::default() }
    }

    /// The id the next added body gets (restarts save it).
    pub fn next_id(&self) -> u64 {
        self.next_id
    }

    /// Sets the id the next added body gets (restoring a saved set).
    pub fn set_next_id(&mut self, id: u64) {
        self.next_id = id;
    }

    /// Number of bodies.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True if there are no bodies.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Adds a body and returns its id. Fails for an unknown template.
    pub fn add(&mut self, b: BodyInit) -> Result<u64, ParticleError> {
        if b.template as usize >= self.inertia.len() {
            return Err(ParticleError::UnknownTemplate { template: b.template, count: self.inertia.len() });
        }
        let id = self.next_id;
        self.next_id += 1;
        self.ids.push(id);
        self.template.push(b.template);
        self.position.push(b.position);
        self.orientation.push(b.orientation);
        self.velocity.push(b.velocity);
        self.omega_body.push(b.orientation.inverse_transform_vector(&b.angular_velocity));
        self.force.push(Vec3::zeros());
        self.torque.push(Vec3::zeros());
        Ok(id)
    }

    /// Removes the bodies at the given indices (any order, duplicates ignored); the others keep
    /// their order and ids.
    pub fn remove(&mut self, indices: &[usize]) {
        let mut drop = vec![false; self.len()];
        for &i in indices {
            if i < drop.len() {
                drop[i] = true;
            }
        }
        fn retain<T>(v: &mut Vec<T>, drop: &[bool]) {
            let mut k = 0;
            v.retain(|_| {
                k += 1;
                !drop[k - 1]
            });
        }
        retain(&mut self.ids, &drop);
        retain(&mut self.template, &drop);
        retain(&mut self.position, &drop);
        retain(&mut self.orientation, &drop);
        retain(&mut self.velocity, &drop);
        retain(&mut self.omega_body, &drop);
        retain(&mut self.force, &drop);
        retain(&mut self.torque, &drop);
    }

    /// Appends body `i` of `other` (same templates) with its id and its whole state (forces
    /// and torques included); ids must stay ascending, which the caller keeps.
    pub fn push_from(&mut self, other: &BodySet, i: usize) {
        self.ids.push(other.ids[i]);
        self.template.push(other.template[i]);
        self.position.push(other.position[i]);
        self.orientation.push(other.orientation[i]);
        self.velocity.push(other.velocity[i]);
        self.omega_body.push(other.omega_body[i]);
        self.force.push(other.force[i]);
        self.torque.push(other.torque[i]);
    }

    /// An empty set with this set's templates and next id.
    pub fn empty_like(&self) -> BodySet {
        BodySet { inertia: self.inertia.clone(), next_id: self.next_id, ..Default::default() }
    }

    /// Merges `other` (same templates, ascending ids none of which this set holds) into this
    /// set, keeping ids ascending; returns, for each of this set's bodies before the merge,
    /// its new index. The next id is kept.
    pub fn merge(&mut self, other: &BodySet) -> Vec<u32> {
        let mut merged = self.empty_like();
        let mut new_index = Vec::with_capacity(self.len());
        let (mut a, mut b) = (0, 0);
        while a < self.len() || b < other.len() {
            if b == other.len() || (a < self.len() && self.ids[a] < other.ids[b]) {
                new_index.push(merged.len() as u32);
                merged.push_from(self, a);
                a += 1;
            } else {
                merged.push_from(other, b);
                b += 1;
            }
        }
        *self = merged;
        new_index
    }

    /// Indices of bodies whose position, orientation, velocity, angular velocity, force or
    /// torque holds a NaN or infinity, in increasing order. The engine removes them and reports.
    pub fn non_finite(&self) -> Vec<usize> {
        let finite = |v: &Vec3| v.iter().all(|x| x.is_finite());
        (0..self.len())
            .filter(|&i| {
                !(finite(&self.position[i])
                    && self.orientation[i].coords.iter().all(|x| x.is_finite())
                    && finite(&self.velocity[i])
                    && finite(&self.omega_body[i])
                    && finite(&self.force[i])
                    && finite(&self.torque[i]))
            })
            .collect()
    }

    /// Sets all forces and torques to zero.
    pub fn clear_forces(&mut self) {
        self.force.iter_mut().for_each(|f| *f = Vec3::zeros());
        self.torque.iter_mut().for_each(|t| *t = Vec3::zeros());
    }

    /// Angular velocity of body `i` in the world frame (rad/s).
    pub fn angular_velocity_world(&self, i: usize) -> Vec3 {
        self.orientation[i] * self.omega_body[i]
    }

    /// Angular momentum of body `i` in the world frame (kg m²/s).
    pub fn angular_momentum_world(&self, i: usize) -> Vec3 {
        let inertia = self.inertia[self.template[i] as usize].principal;
        self.orientation[i] * self.omega_body[i].component_mul(&inertia)
    }

    /// Kinetic energy of body `i`, translation plus rotation (J).
    pub fn kinetic_energy(&self, i: usize) -> f64 {
        let b = self.inertia[self.template[i] as usize];
        let w = self.omega_body[i];
        0.5 * b.mass * self.velocity[i].norm_squared() + 0.5 * w.component_mul(&b.principal).dot(&w)
    }
}
