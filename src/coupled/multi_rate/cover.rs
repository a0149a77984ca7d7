//! Shape-aware clearance of the multi-rate rule (`coupled::multi_rate`, rules 2-5): each
//! template's *cover*, a few balls that hold its sub-spheres, and a bound on how far a body
//! turns over a coarse step, which grows each ball so that it holds its sub-spheres in every
//! orientation the step passes through.
//!
//! A clump's bounding sphere is a poor stand-in for an elongated clump: an Ar 2 clump (1 mm by
//! 2 mm) has a bounding radius of 1.10 mm, and lying on a wall its centre is 0.5 mm from it.
//! Eight balls along its axis (radius 0.53 mm at most) follow its shape; over a fluid step the
//! clump turns by a bounded angle θ, and a point at body offset c moves by at most θ |c| from
//! where the start orientation would put it (chord <= arc), so ball k, grown by θ |c_k|, holds
//! its sub-spheres at every time of the step.

use crate::math::{Mat3, Vec3};
use crate::particles::{BodySet, ClumpTemplate};

/// Most balls per cover: pair tests cost their square.
pub const MAX_BALLS: usize = 8;


/// One ball of a template's cover, in the body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ball {
    /// Centre (m, body frame).
    pub centre: Vec3,
    /// Radius (m): every sub-sphere of its group lies inside.
    pub radius: f64,
}

/// Balls holding every sub-sphere of a template (each sub-sphere inside the ball of its group).
#[derive(Debug, Clone, PartialEq)]
pub struct Cover {
    pub balls: Vec<Ball>,
    /// The ball of each sub-sphere.
    pub group: Vec<u8>,
}

impl Cover {
    /// The cover of `t`: its sub-spheres cut into k equal slabs across its longest body axis
    /// ([`Self::with_balls`]), with the fewest k of 1..=MAX_BALLS whose largest ball is within
    /// 1 % of the smallest largest ball any k gives (slabs that cut the clump's layers of
    /// spheres unevenly give larger balls, so more is not always better). A sphere is its own
    /// cover; the paper's Ar 2 clump gets eight balls of at most 0.534 mm (its bounding radius:
    /// 1.095 mm).
    pub fn of(t: &ClumpTemplate) -> Cover {
        let axis = Self::long_axis(t);
        let largest = |c: &Cover| c.balls.iter().map(|b| b.radius).fold(0.0, f64::max);
        let all: Vec<Cover> = (1..=if t.centres.len() == 1 { 1 } else { MAX_BALLS }).map(|k| Self::with_balls(t, axis, k)).collect();
        let best = all.iter().map(largest).fold(f64::INFINITY, f64::min);
        all.into_iter().find(|c| largest(c) <= best * 1.01).expect("k = 1 at least")
    }

    /// The body axis along which `t`'s centres extend farthest.
    fn long_axis(t: &ClumpTemplate) -> usize {
        let extent = |a: usize| {
            let (lo, hi) = t.centres.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| (lo.min(c[a]), hi.max(c[a])));
            hi - lo
        };
        (0..3).max_by(|&a, &b| extent(a).total_cmp(&extent(b))).unwrap_or(2)
    }

    /// The cover of `t` with its sub-spheres cut into `k` equal slabs of the centres' extent
    /// along body axis `axis`, each slab's ball centred in the box of its spheres with the
    /// radius that holds them all (empty slabs dropped).
    pub fn with_balls(t: &ClumpTemplate, axis: usize, k: usize) -> Cover {
        let n = t.centres.len();
        let (length, lo) = {
            let (lo, hi) = t.centres.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| (lo.min(c[axis]), hi.max(c[axis])));
            (hi - lo, lo)
        };
        let group: Vec<u8> = t.centres.iter().map(|c| if length > 0.0 { (((c[axis] - lo) / length * k as f64) as usize).min(k - 1) as u8 } else { 0 }).collect();
        let mut balls = Vec::with_capacity(k);
        let mut renumber = vec![u8::MAX; k];
        for g in 0..k as u8 {
            let members: Vec<usize> = (0..n).filter(|&j| group[j] == g).collect();
            if members.is_empty() {
                continue;
            }
            let (mut a, mut b) = (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY));
            for &j in &members {
                a = a.inf(&(t.centres[j] - Vec3::repeat(t.radii[j])));
                b = b.sup(&(t.centres[j] + Vec3::repeat(t.radii[j])));
            }
            let centre = if n == 1 { t.centres[0] } else { (a + b) * 0.5 };
            // The hair of (1 + 1e-12) absorbs the round-off of |s - c| + r.
            let radius = members.iter().map(|&j| (t.centres[j] - centre).norm() + t.radii[j]).fold(0.0, f64::max) * (1.0 + 1e-12);
            renumber[g as usize] = balls.len() as u8;
            balls.push(Ball { centre, radius });
        }
        let group = group.iter().map(|&g| renumber[g as usize]).collect();
        Cover { balls, group }
    }
}

/// A bound on the rotation of a body over one velocity-Verlet step from its state, for every
/// step length h (see [`Spin::angle`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Spin {
    /// |pi0_a|, the body-frame angular momentum's components at the start (kg m²/s).
    momentum: Vec3,
    /// |tau_a|, the stored torque's components in the body frame (N m).
    torque: Vec3,
    /// 1 / I_a (1/(kg m²)).
    inverse: Vec3,
    /// Which drift the integrator takes: 3 a sphere's, 0-2 a symmetric top's about that axis,
    /// 4 the asymmetric splitting.
    kind: u8,
}

impl Spin {
    /// Body `i` of `b` at its current state, with its stored torque.
    pub fn of(b: &BodySet, i: usize) -> Spin {
        let inertia = &b.inertia[b.template[i] as usize];
        let momentum = b.omega_body[i].component_mul(&inertia.principal).abs();
        let torque = b.orientation[i].inverse_transform_vector(&b.torque[i]).abs();
        let kind = if inertia.is_isotropic() { 3 } else { inertia.symmetric_axis().map_or(4, |k| k as u8) };
        Spin { momentum, torque, inverse: inertia.inverse_principal(), kind }
    }

    /// An upper bound (rad) of the angle of R(h) R0ᵀ, R(h) the orientation after one step of
    /// length h (`integrator::kick_drift(h/2, h)`, which is what a coarse step of length h and
    /// a fine body's next DEM step do). The kick makes the body-frame angular momentum
    /// pi = pi0 + h/2 tau, so |pi_a| <= |pi0_a| + h/2 |tau_a| and |pi| <= the norm of those.
    /// The drift (`integrator::drift_one`) turns a sphere by |pi| h / I; a symmetric top about
    /// axis k by |pi| h / I⊥ and then by |pi_k| |1/I_k - 1/I⊥| h; an asymmetric body by the
    /// splitting z(h/2) y(h/2) x(h) y(h/2) z(h/2), each by |pi_a| h_a / I_a with pi_a as the
    /// rotations before left it: a rotation by φ about axis a keeps pi_a and turns (pi_b, pi_c),
    /// so |pi_b'| <= min(|pi_b| + min(|φ|, 1) |pi_c|, |(pi_b, pi_c)|), and the bounds are carried
    /// through the five. Angles of composed rotations add at most (the angle is a bi-invariant
    /// distance on SO(3)). Every term grows with h, so the value at H bounds every h <= H. The
    /// factor 1 + 1e-6 and 1e-12 rad cover round-off.
    pub fn angle(&self, h: f64) -> f64 {
        let mut pi = self.momentum + self.torque * (0.5 * h);
        let inv = &self.inverse;
        let angle = match self.kind {
            3 => pi.norm() * inv.max() * h,
            4 => {
                let mut total = 0.0;
                for (a, frac) in [(2, 0.5), (1, 0.5), (0, 1.0), (1, 0.5), (2, 0.5)] {
                    let phi = pi[a] * inv[a] * frac * h;
                    total += phi;
                    let (b, c) = ((a + 1) % 3, (a + 2) % 3);
                    let (s, norm) = (phi.min(1.0), (pi[b] * pi[b] + pi[c] * pi[c]).sqrt());
                    (pi[b], pi[c]) = ((pi[b] + s * pi[c]).min(norm), (pi[c] + s * pi[b]).min(norm));
                }
                total
            }
            k => {
                let k = k as usize;
                let perp = inv[(k + 1) % 3];
                (pi.norm() * perp + pi[k] * (inv[k] - perp).abs()) * h
            }
        };
        angle * (1.0 + 1e-6) + 1e-12
    }

    /// The most a point at unit distance from the centre moves over that rotation: the chord
    /// 2 sin(θ/2) <= min(θ, 2).
    #[inline]
    pub fn chord(&self, h: f64) -> f64 {
        self.angle(h).min(2.0)
    }
}

/// A body's cover balls placed at the start of a step: offset R0 c_k from its centre, the
/// ball's radius and its arm |c_k| (what a rotation by θ moves its centre by, at most θ |c_k|).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placed {
    pub offset: Vec3,
    pub radius: f64,
    pub arm: f64,
}

/// Appends the placed balls of `cover` for a body of orientation `rotation` (body to world).
pub fn place(cover: &Cover, rotation: &Mat3, out: &mut Vec<Placed>) {
    out.extend(cover.balls.iter().map(|b| Placed { offset: rotation * b.centre, radius: b.radius, arm: b.centre.norm() }));
}

/// Whether two sets of balls, at centres `xa` + offsets and `xb` + offsets, with each ball
/// grown by its arm times `chord_a` / `chord_b`, keep apart by more than `margin`.
pub fn balls_apart(xa: &Vec3, a: &[Placed], chord_a: f64, xb: &Vec3, b: &[Placed], chord_b: f64, margin: f64) -> bool {
    a.iter().all(|p| {
        let (c, r) = (xa + p.offset, p.radius + p.arm * chord_a);
        b.iter().all(|q| (c - xb - q.offset).norm() > r + q.radius + q.arm * chord_b + margin)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Quat;
    use crate::particles::{integrator, BodyInertia, BodyInit};
    use proptest::prelude::*;

    /// Every sub-sphere lies inside the ball of its group, for the paper's particles (Ar 1-4)
    /// and an asymmetric sphere union; the Ar 2 clump gets 4 balls no larger than 0.6 of its
    /// bounding radius (what makes the cover worth having).
    #[test]
    fn every_sub_sphere_is_inside_its_ball() {
        let mut templates: Vec<ClumpTemplate> = [1.0, 2.0, 3.0, 4.0].iter().map(|&ar| ClumpTemplate::paper_particle(1e-3, ar).unwrap()).collect();
        let centres = vec![Vec3::new(0.0, 0.0, 0.0), Vec3::new(1e-3, 0.2e-3, 0.0), Vec3::new(-0.4e-3, 0.9e-3, 0.3e-3), Vec3::new(0.1e-3, -0.2e-3, 1.5e-3)];
        let shape = crate::particles::IdealShape::Sphere { diameter: 1e-3 };
        templates.push(ClumpTemplate::from_spheres(shape, centres, vec![0.3e-3, 0.2e-3, 0.4e-3, 0.25e-3]).unwrap());
        for t in &templates {
            let cover = Cover::of(t);
            assert!(!cover.balls.is_empty() && cover.balls.len() <= MAX_BALLS);
            assert_eq!(cover.group.len(), t.len());
            for (j, (c, r)) in t.centres.iter().zip(&t.radii).enumerate() {
                let b = cover.balls[cover.group[j] as usize];
                assert!((c - b.centre).norm() + r <= b.radius, "sphere {j} outside its ball");
            }
            for b in &cover.balls {
                assert!(b.radius <= t.bounding_radius * (1.0 + 1e-9) + b.centre.norm(), "a ball no larger than needed");
            }
        }
        for k in 1..=8 {
            let c = Cover::with_balls(&templates[1], 2, k);
            eprintln!("Ar 2, {k} balls: radii {:?}", c.balls.iter().map(|b| b.radius).collect::<Vec<_>>());
        }
        let ar2 = Cover::of(&templates[1]);
        let largest = ar2.balls.iter().map(|b| b.radius).fold(0.0, f64::max);
        eprintln!("Ar 2: {} balls, largest {:.4e} m, bounding radius {:.4e} m", ar2.balls.len(), largest, templates[1].bounding_radius);
        let mp = &templates[1].mass_properties;
        eprintln!("Ar 2 moments {:?}, symmetric axis {:?}", mp.principal_moments, BodyInertia::new(1.0, mp.principal_moments).unwrap().symmetric_axis());
        assert_eq!(ar2.balls.len(), 8);
        assert!(largest < 0.49 * templates[1].bounding_radius, "largest ball {largest}");
        assert_eq!(Cover::of(&templates[0]).balls, vec![Ball { centre: Vec3::zeros(), radius: 0.5e-3 * (1.0 + 1e-12) }]);
    }

    /// One body of each inertia kind the integrator tells apart: isotropic, symmetric top
    /// (about z, the paper's cylinders), asymmetric.
    fn inertia(kind: usize) -> BodyInertia {
        let m = 2e-6;
        let p = match kind {
            0 => Vec3::repeat(2e-13),
            1 => Vec3::new(4e-13, 4e-13, 1.25e-13),
            _ => Vec3::new(1e-13, 2.5e-13, 3.3e-13),
        };
        BodyInertia::new(m, p).unwrap()
    }

    proptest! {
        /// The bound against the integrator itself: a body of random orientation, angular
        /// velocity (up to 6000 rad/s) and torque (angular accelerations up to about 2e7
        /// rad/s²) takes one step of length h (`kick_drift(h/2, h)`, as a coarse step does) for
        /// 50 lengths h in [0, H], H up to 1 ms (angles up to several rad); the angle between
        /// its start and end orientations is at most `Spin::angle(h)`, which is at most
        /// `Spin::angle(H)`.
        #[test]
        fn rotation_bound_holds_for_the_integrator(kind in 0usize..3, e in (-3.0f64..3.0, -3.0f64..3.0, -3.0f64..3.0),
            w in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0), t in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0), big_h in 1e-6f64..1e-3) {
            let mut b = BodySet::new(vec![inertia(kind)]);
            let q0 = Quat::from_euler_angles(e.0, e.1, e.2);
            b.add(BodyInit { template: 0, position: Vec3::zeros(), orientation: q0, velocity: Vec3::zeros(), angular_velocity: Vec3::new(w.0, w.1, w.2) * 6000.0 }).unwrap();
            b.torque[0] = Vec3::new(t.0, t.1, t.2) * 4e-6;
            let spin = Spin::of(&b, 0);
            for k in 0..=50 {
                let h = big_h * (k as f64 / 50.0);
                let mut s = b.clone();
                integrator::kick_drift(&mut s, 0.5 * h, h);
                let angle = q0.angle_to(&s.orientation[0]);
                prop_assert!(angle <= spin.angle(h), "kind {kind}, h {h}: turned {angle} rad, bound {}", spin.angle(h));
                prop_assert!(spin.angle(h) <= spin.angle(big_h));
            }
        }
    }

    /// The bound is tight where it matters: a cylinder tumbling about a transverse axis
    /// without torque turns by |w| h, and the bound is that to 1e-5, for a symmetric top and for
    /// the paper's Ar 2 clump, whose transverse moments differ by 7e-6 (the asymmetric
    /// splitting); about a skewed axis (w = (400, 200, 100) rad/s, 0.09 rad), within 1.7 times
    /// (the splitting's bound adds the components' turns, here 1.53 times the norm's).
    #[test]
    fn rotation_bound_is_tight_for_a_tumbling_cylinder() {
        let ar2 = ClumpTemplate::paper_particle(1e-3, 2.0).unwrap().mass_properties.principal_moments * 1e3;
        for (inertia, w, within) in [
            (inertia(1), Vec3::new(0.0, 3000.0, 0.0), 1e-5),
            (BodyInertia::new(2e-6, ar2).unwrap(), Vec3::new(0.0, 3000.0, 0.0), 1e-5),
            (BodyInertia::new(2e-6, ar2).unwrap(), Vec3::new(3000.0, 0.0, 0.0), 1e-5),
            (BodyInertia::new(2e-6, ar2).unwrap(), Vec3::new(400.0, 200.0, 100.0), 0.7),
        ] {
            let mut b = BodySet::new(vec![inertia]);
            b.add(BodyInit { template: 0, position: Vec3::zeros(), orientation: Quat::identity(), velocity: Vec3::zeros(), angular_velocity: w }).unwrap();
            let h = 2e-4;
            let mut s = b.clone();
            integrator::kick_drift(&mut s, 0.5 * h, h);
            let (angle, bound) = (Quat::identity().angle_to(&s.orientation[0]), Spin::of(&b, 0).angle(h));
            eprintln!("w {w:?}: turned {angle:.6} rad, bound {bound:.6} rad");
            assert!(bound >= angle && bound <= angle * (1.0 + within), "w {w:?}: turned {angle}, bound {bound}");
        }
    }
}
