//! Damping of clump contacts as one contact per body pair (or per body and the walls), so that a
//! clump's restitution does not depend on how many of its sub-spheres touch at once.
//!
//! # Why (PHYSICS.md, "Clumps touching with several sub-spheres at once")
//! Sub-sphere contacts that act together are springs in parallel: their stiffnesses add,
//! `K = sum S_j`. Damping each with its own `gamma_i = c sqrt(S_i m*)` (the paper's multi-sphere
//! model, [`ClumpDamping::PerSphere`]) gives the group `sum gamma_i = c sqrt(m*) sum sqrt(S_i)`,
//! which for n equal contacts is `sqrt(n)` times the `c sqrt(K m*)` that the combined stiffness
//! needs for the input restitution (Kodam, Bharadwaj, Curtis, Hancock & Wassgren 2010, Chem. Eng.
//! Sci. 65, 5852): an Ar 2 clump landing on its side rebounds with about 0.34 of its speed, on
//! its end with about 0.15, for an input of 0.5.
//!
//! # The group form ([`ClumpDamping::Group`], the default)
//! `gamma_i = c sqrt(m_eff) S_i / sqrt(K_i)`, which sums over a group of parallel contacts to the
//! single-contact form `c sqrt(K m_eff)` of the combined stiffness. Two refinements make it hold
//! for every way a clump can touch:
//! - **Which contacts are "parallel".** Contact i sees the stiffness of the group along its own
//!   normal: `K_i = n_i^T (sum_j S_j n_j n_j^T) n_i = sum_j S_j (n_i·n_j)²`. Parallel normals (a
//!   flat landing) give `sum S_j`; orthogonal ones (a clump in a corner touching two walls) do
//!   not add, and each contact keeps its own single-contact damping.
//! - **Which mass.** A rigid body hit at a point off its centre line recoils with less than its
//!   mass: the effective mass of a point on body i along n is `1/m_eff = 1/m_i + (r×n)^T I_i^-1
//!   (r×n)` (plus the same of body j), with r the arm from the centre of mass (rigid-body impact
//!   mechanics: Stronge 2000, Impact Mechanics, §3.1). Damping a single-edge impact with the
//!   body's mass instead over-damps it by `sqrt(m/m_eff)`. Here r is taken to the group's
//!   centre of stiffness along n_i, `c_i = sum_j S_j (n_i·n_j)² x_j / K_i`: the lone contact
//!   point of an edge impact, the middle of a flat landing (where r×n = 0 and m_eff = m, as a
//!   translating body has).
//!
//! In the kernel this is the effective mass it is handed: `m*_i = m_eff S_i / K_i` gives
//! `c sqrt(S_i m*_i) = c sqrt(m_eff) S_i / sqrt(K_i)`, the tangential damping following by the
//! kernel's fixed ratio `sqrt(S_t/S_n)`. A group of one contact gets `m*_i = m_eff` exactly.
//!
//! `K_i` and `c_i` need every contact of the group before any force, so each group is a small
//! two-pass loop (geometry, then forces); with the tensors `sum S n n^T` and
//! `sum S n n^T (x - x_0)` both passes are O(contacts).

use crate::math::{Mat3, Vec3};

/// How the sub-sphere contacts of a multi-sphere body are damped (`interactions.clumpDamping`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ClumpDamping {
    /// One damping for the group of sub-sphere contacts of a body pair, or of a body and the
    /// walls, set by their combined stiffness and the effective mass at the group's centre of
    /// stiffness (module doc). Name `group`.
    #[default]
    Group,
    /// Each sub-sphere contact damped alone with the bodies' masses, `gamma_i = c sqrt(S_i m*)`:
    /// the paper's multi-sphere model, whose restitution falls with the number of touching
    /// sub-spheres. Name `perSphere`.
    PerSphere,
}

impl ClumpDamping {
    /// The names accepted in `demProperties`.
    pub const NAMES: [&'static str; 2] = ["group", "perSphere"];

    /// The option named `name`, or `None` for an unknown name.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "group" => Some(Self::Group),
            "perSphere" => Some(Self::PerSphere),
            _ => None,
        }
    }

    /// The option's name in `demProperties`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Group => "group",
            Self::PerSphere => "perSphere",
        }
    }
}

/// The stiffness tensors of one group of touching sub-sphere contacts: `sum S_j n_j n_j^T` and,
/// per world axis c, `sum S_j n_j n_j^T (x_j - origin)_c`.
#[derive(Debug, Clone, Copy)]
pub struct StiffnessGroup {
    origin: Vec3,
    k2: Mat3,
    k3: [Mat3; 3],
}

impl StiffnessGroup {
    /// An empty group whose contact points are taken relative to `origin` [m] (a body centre:
    /// the arms are then short, and round-off small).
    pub fn new(origin: Vec3) -> Self {
        StiffnessGroup { origin, k2: Mat3::zeros(), k3: [Mat3::zeros(); 3] }
    }

    /// Adds a contact of normal stiffness `stiffness` S_n [N/m] at `point` [m] with unit
    /// `normal`.
    #[inline]
    pub fn add(&mut self, point: &Vec3, normal: &Vec3, stiffness: f64) {
        let nn = normal * normal.transpose() * stiffness;
        self.k2 += nn;
        let x = point - self.origin;
        for c in 0..3 {
            self.k3[c] += nn * x[c];
        }
    }

    /// For a contact of the group with unit `normal`: the group's stiffness along it, `K_i` [N/m],
    /// and its centre of stiffness along it, `c_i` [m] (module doc).
    #[inline]
    pub fn along(&self, normal: &Vec3) -> (f64, Vec3) {
        let k = normal.dot(&(self.k2 * normal));
        let c = Vec3::new(normal.dot(&(self.k3[0] * normal)), normal.dot(&(self.k3[1] * normal)), normal.dot(&(self.k3[2] * normal)));
        (k, self.origin + c / k)
    }
}

/// The mass the kernel damps contact i of a group with: `m_eff S_i / K_i` (module doc), with
/// `inverse_mass` = 1/m_eff [1/kg] at the group's centre of stiffness. `S_i <= K_i` always
/// (S_i (n_i·n_i)² is one of K_i's terms), so the result never exceeds m_eff.
#[inline]
pub fn damping_mass(inverse_mass: f64, stiffness: f64, group_stiffness: f64) -> f64 {
    (stiffness / group_stiffness).min(1.0) / inverse_mass
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::vec3;

    #[test]
    fn parallel_contacts_add_and_orthogonal_ones_do_not() {
        // Three contacts along +z at x = -1, 0, 2 mm with stiffness 1, 2, 1: K = 4 along z, the
        // centre at (-1 + 0 + 2)/4 mm; a fourth along +x adds nothing along z and vice versa.
        let mut g = StiffnessGroup::new(vec3(0.1, 0.2, 0.3));
        let z = Vec3::z();
        for (x, s) in [(-1e-3, 1.0), (0.0, 2.0), (2e-3, 1.0)] {
            g.add(&vec3(0.1 + x, 0.2, 0.3), &z, s);
        }
        g.add(&vec3(0.5, 0.5, 0.5), &Vec3::x(), 7.0);
        let (k, c) = g.along(&z);
        assert!((k - 4.0).abs() < 1e-15);
        assert!((c - vec3(0.1 + 0.25e-3, 0.2, 0.3)).norm() < 1e-15);
        let (kx, cx) = g.along(&Vec3::x());
        assert!((kx - 7.0).abs() < 1e-15 && (cx - vec3(0.5, 0.5, 0.5)).norm() < 1e-15);
        // At 45° between the two: half of each (cos² 45° = 1/2).
        let d = vec3(1.0, 0.0, 1.0).normalize();
        assert!((g.along(&d).0 - 0.5 * (4.0 + 7.0)).abs() < 1e-14);
    }

    #[test]
    fn group_damping_sums_to_the_single_contact_form() {
        // n equal parallel contacts: sum_i sqrt(S_i m*_i) = sqrt(K m_eff), the damping of one
        // contact of the combined stiffness (PHYSICS.md's group form).
        let (m, s, n) = (2.3e-6, 1.7e4, 9);
        let k = n as f64 * s;
        let sum: f64 = (0..n).map(|_| (s * damping_mass(1.0 / m, s, k)).sqrt()).sum();
        assert!((sum - (k * m).sqrt()).abs() < 1e-12 * sum);
    }

    #[test]
    fn names_round_trip() {
        for n in ClumpDamping::NAMES {
            assert_eq!(ClumpDamping::from_name(n).unwrap().name(), n);
        }
        assert_eq!(ClumpDamping::from_name("sphere"), None);
    }
}
