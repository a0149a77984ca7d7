//! The bodies as the contact pipeline reads them: flat per-body arrays plus their sub-spheres.

use super::error::ContactError;
use crate::math::{Mat3, Quat, Vec3};

/// Read-only view of the bodies (clumps or single spheres) for one step. Body `i` owns the
/// sub-spheres `sphere_start[i]..sphere_start[i+1]`.
#[derive(Debug, Clone, Copy)]
pub struct BodyView<'a> {
    /// Centre of mass [m]; lever arms are taken from it.
    pub position: &'a [Vec3],
    /// Velocity of the centre of mass [m/s].
    pub velocity: &'a [Vec3],
    /// Angular velocity, world frame [rad/s].
    pub angular_velocity: &'a [Vec3],
    /// Mass [kg] (the clump's, used in m*).
    pub mass: &'a [f64],
    /// Material class of each body (index into the [`MaterialTable`]).
    pub material: &'a [u16],
    /// Radius of a sphere about `position` that holds all the body's sub-spheres [m].
    pub bounding_radius: &'a [f64],
    /// Row starts of the sub-spheres, `len = bodies + 1`.
    pub sphere_start: &'a [u32],
    /// Sub-sphere centres, world frame [m].
    pub sphere_position: &'a [Vec3],
    /// Sub-sphere radii [m].
    pub sphere_radius: &'a [f64],
    /// Per body, the half-axis [m] (world frame) of a capsule that holds all its sub-spheres:
    /// the segment `position[i] ± capsule_axis[i]` widened by `capsule_radius[i]` [m]. Empty
    /// slices: no capsules, the bounding spheres alone filter the pairs. A tighter hull than
    /// the bounding sphere for elongated clumps (a cylinder of aspect ratio 2: 4.5 times less
    /// volume), so fewer near misses reach the sub-sphere tests.
    pub capsule_axis: &'a [Vec3],
    /// Capsule radius [m] per body (see `capsule_axis`).
    pub capsule_radius: &'a [f64],
    /// Per body, 1 / principal moment of inertia about each body axis [1/(kg m²)], for the
    /// effective mass of a contact point off the centre (`group_damping`). Empty: every body
    /// counts as a point mass there (right for single spheres at their centre, whose contact
    /// arms lie along the normal).
    pub inverse_inertia: &'a [Vec3],
    /// Per body, the rotation from body to world frame (with `inverse_inertia`). Empty: body
    /// and world axes coincide for the inertia (isotropic bodies). Read only for the bodies
    /// whose sub-spheres the contacts read.
    pub rotation: &'a [Mat3],
    /// Per body, the orientation the sub-spheres were placed with. Empty: the contact system
    /// keeps no gap bounds between clump pairs and tests their sub-spheres at every step
    /// (`system::pair_gaps`). Read only for the bodies whose sub-spheres the contacts read.
    pub orientation: &'a [Quat],
}

impl BodyView<'_> {
    /// Number of bodies.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True when there is no body.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Checks that all arrays have consistent lengths.
    pub fn check(&self) -> Result<(), ContactError> {
        let n = self.len();
        let shape = |what, got: usize, expected| if got != expected { Err(ContactError::Shape { what, got, expected }) } else { Ok(()) };
        shape("velocity", self.velocity.len(), n)?;
        shape("angular_velocity", self.angular_velocity.len(), n)?;
        shape("mass", self.mass.len(), n)?;
        shape("material", self.material.len(), n)?;
        shape("bounding_radius", self.bounding_radius.len(), n)?;
        shape("sphere_start", self.sphere_start.len(), n + 1)?;
        let ns = *self.sphere_start.last().unwrap_or(&0) as usize;
        shape("sphere_position", self.sphere_position.len(), ns)?;
        shape("sphere_radius", self.sphere_radius.len(), ns)?;
        if !(self.capsule_axis.is_empty() && self.capsule_radius.is_empty()) {
            shape("capsule_axis", self.capsule_axis.len(), n)?;
            shape("capsule_radius", self.capsule_radius.len(), n)?;
        }
        if !self.inverse_inertia.is_empty() {
            shape("inverse_inertia", self.inverse_inertia.len(), n)?;
        }
        if !self.rotation.is_empty() {
            shape("rotation", self.rotation.len(), n)?;
        }
        if !self.orientation.is_empty() {
            shape("orientation", self.orientation.len(), n)?;
        }
        Ok(())
    }

    /// The capsules, if the view has them.
    #[inline]
    pub fn capsules(&self) -> Option<Capsules<'_>> {
        (!self.capsule_axis.is_empty()).then_some(Capsules { axis: self.capsule_axis, radius: self.capsule_radius })
    }

    /// The rotational part of 1/m_eff of body `i` at `point` [m] along the unit `normal`:
    /// `(r×n)^T I^-1 (r×n)` with r the arm from the centre of mass [1/kg]; 0 without
    /// `inverse_inertia`.
    #[inline]
    pub fn rotational_inverse_mass(&self, i: usize, point: &Vec3, normal: &Vec3) -> f64 {
        if self.inverse_inertia.is_empty() {
            return 0.0;
        }
        let u = (point - self.position[i]).cross(normal);
        // Into the body frame, where I^-1 is diagonal.
        let u = if self.rotation.is_empty() { u } else { self.rotation[i].tr_mul(&u) };
        u.component_mul(&u).dot(&self.inverse_inertia[i])
    }

    /// Index range of body `i`'s sub-spheres in the sphere arrays.
    #[inline]
    pub fn spheres(&self, i: usize) -> std::ops::Range<usize> {
        self.sphere_start[i] as usize..self.sphere_start[i + 1] as usize
    }
}

/// Per-body capsules (segment centre = body position, half-axis, radius; see
/// [`BodyView::capsule_axis`]).
#[derive(Debug, Clone, Copy)]
pub struct Capsules<'a> {
    /// Half-axis of each body's capsule [m], world frame.
    pub axis: &'a [Vec3],
    /// Radius of each body's capsule [m].
    pub radius: &'a [f64],
}

/// Relative margin of the hull tests: a pair is dropped only when its hulls are apart by more
/// than this fraction of the reach, far above the tests' round-off (~1e-16).
const HULL_MARGIN: f64 = 1e-9;

/// Whether the sub-spheres of bodies i and j can touch: their bounding spheres overlap and,
/// with capsules, so do their capsules. The pair contacts and
/// `ContactSystem::mark_reachable_bodies` both decide by this function, so a body that is not
/// marked is never read. Conservative: a sub-sphere contact implies both overlaps.
#[inline]
pub fn hulls_overlap(position: &[Vec3], bounding_radius: &[f64], capsules: Option<Capsules>, i: usize, j: usize) -> bool {
    let (xi, xj) = (position[i], position[j]);
    let (rbi, rbj) = (bounding_radius[i], bounding_radius[j]);
    if (xi - xj).norm_squared() >= (rbi + rbj) * (rbi + rbj) {
        return false;
    }
    match capsules {
        Some(c) => {
            let reach = (c.radius[i] + c.radius[j]) * (1.0 + HULL_MARGIN);
            segment_distance2(xi, c.axis[i], xj, c.axis[j]) < reach * reach
        }
        None => true,
    }
}

/// Whether a sphere at `p` [m] of radius `r` [m] reaches into capsule `k` (segment
/// `centre ± axis`, radius `radius`), with the margin of [`hulls_overlap`].
#[inline]
pub fn sphere_in_capsule(p: &Vec3, r: f64, centre: &Vec3, axis: &Vec3, radius: f64) -> bool {
    let reach = (radius + r) * (1.0 + HULL_MARGIN);
    point_segment_distance2(p, centre, axis) < reach * reach
}

/// Squared distance [m²] from `p` to the segment `c ± a`.
#[inline]
pub fn point_segment_distance2(p: &Vec3, c: &Vec3, a: &Vec3) -> f64 {
    let d = p - c;
    let aa = a.norm_squared();
    let t = if aa > 0.0 { (d.dot(a) / aa).clamp(-1.0, 1.0) } else { 0.0 };
    (d - a * t).norm_squared()
}

/// Squared distance [m²] between the segments `c1 ± a1` and `c2 ± a2` (closest points as in
/// Ericson, Real-Time Collision Detection, 2005, §5.1.9, including parallel and degenerate
/// segments).
#[inline]
pub fn segment_distance2(c1: Vec3, a1: Vec3, c2: Vec3, a2: Vec3) -> f64 {
    let (p1, d1) = (c1 - a1, a1 * 2.0);
    let (p2, d2) = (c2 - a2, a2 * 2.0);
    let r = p1 - p2;
    let (a, e, f) = (d1.norm_squared(), d2.norm_squared(), d2.dot(&r));
    let (s, t);
    if a <= 0.0 && e <= 0.0 {
        return r.norm_squared();
    }
    if a <= 0.0 {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(&r);
        if e <= 0.0 {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            // Parallel segments (denom 0): any s; 0 then the clamped t below is exact.
            let s0 = if denom > 0.0 { ((b * f - c * e) / denom).clamp(0.0, 1.0) } else { 0.0 };
            let t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            } else {
                t = t0;
                s = s0;
            }
        }
    }
    ((p1 + d1 * s) - (p2 + d2 * t)).norm_squared()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Segment distance against a brute-force minimum over 2001 × 2001 points of each segment
    /// (resolution 1e-3 of the lengths: the sampled minimum is above the true one by at most
    /// ~(1e-3 L)², so the two agree to 1e-5 L² plus round-off), for random, parallel,
    /// crossing and point-like segments.
    #[test]
    fn segment_distance_matches_brute_force() {
        let mut seed = 12345u64;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let mut cases: Vec<(Vec3, Vec3, Vec3, Vec3)> = (0..40).map(|_| (Vec3::new(rnd(), rnd(), rnd()), Vec3::new(rnd(), rnd(), rnd()) * 0.7, Vec3::new(rnd(), rnd(), rnd()), Vec3::new(rnd(), rnd(), rnd()) * 0.7)).collect();
        let u = Vec3::new(0.3, -0.5, 0.8);
        cases.push((Vec3::zeros(), u, Vec3::new(0.2, 0.1, 0.0), u * 0.5)); // parallel, overlapping spans
        cases.push((Vec3::zeros(), u, Vec3::new(0.1, 0.2, 3.0), -u)); // parallel, apart along the axis
        cases.push((Vec3::zeros(), Vec3::x(), Vec3::zeros(), Vec3::y())); // crossing: distance 0
        cases.push((Vec3::zeros(), Vec3::zeros(), Vec3::new(0.5, 0.5, 0.0), Vec3::x())); // a point
        cases.push((Vec3::new(0.1, 0.0, 0.0), Vec3::zeros(), Vec3::zeros(), Vec3::zeros())); // two points
        for (k, &(c1, a1, c2, a2)) in cases.iter().enumerate() {
            let got = segment_distance2(c1, a1, c2, a2);
            let n = 2000;
            let mut best = f64::INFINITY;
            for i in 0..=n {
                let p = c1 + a1 * (2.0 * i as f64 / n as f64 - 1.0);
                // The exact distance from p to the other segment: minimum over the first only.
                best = best.min(point_segment_distance2(&p, &c2, &a2));
            }
            let scale = 1.0 + (a1.norm() + a2.norm()).powi(2);
            assert!(got <= best + 1e-12 && best - got < 1e-5 * scale, "case {k}: {got} against sampled {best}");
        }
    }

    /// The hull test never drops a pair of spheres that touch: random spheres inside random
    /// capsules, the pair dropped only when no sphere of one touches one of the other.
    #[test]
    fn hull_test_is_conservative() {
        use crate::math::TestRng as Rng;
        let mut rng = Rng(99);
        // The enclosing capsule and sphere as the engine builds them from a template.
        let body = |rng: &mut Rng, c: Vec3| {
            let a = rng.vec() * 1.5;
            let spheres: Vec<(Vec3, f64)> = (0..6).map(|_| (c + a * (2.0 * rng.unit() - 1.0) + rng.vec() * 0.2, 0.1 + 0.3 * rng.unit())).collect();
            let radius = spheres.iter().map(|(p, r)| point_segment_distance2(p, &c, &a).sqrt() + r).fold(0.0, f64::max);
            let bound = spheres.iter().map(|(p, r)| (p - c).norm() + r).fold(0.0, f64::max);
            (a, radius, bound, spheres)
        };
        let (mut dropped, mut touching) = (0, 0);
        for _ in 0..20_000 {
            let (ci, cj) = (Vec3::zeros(), rng.vec() * 3.0);
            let (ai, rci, rbi, si) = body(&mut rng, ci);
            let (aj, rcj, rbj, sj) = body(&mut rng, cj);
            let touch = si.iter().any(|(p, r)| sj.iter().any(|(q, s)| (p - q).norm() < r + s));
            let keep = hulls_overlap(&[ci, cj], &[rbi, rbj], Some(Capsules { axis: &[ai, aj], radius: &[rci, rcj] }), 0, 1);
            assert!(keep || !touch, "a touching pair was dropped");
            touching += touch as usize;
            dropped += !keep as usize;
        }
        // The test exercised both outcomes.
        assert!(touching > 1000 && dropped > 1000, "{touching} touching, {dropped} dropped");
    }
}
