//! Time integration of rigid bodies: velocity Verlet for translation and the NO_SQUISH splitting
//! of Miller et al. (J. Chem. Phys. 116, 8649, 2002) for rotation.
//!
//! One step of length dt is kick(dt/2), drift(dt), new forces, kick(dt/2):
//! - kick: v += F/m h, and the body-frame angular momentum pi += q⁻¹ T h (torque taken to the
//!   body frame with the current orientation);
//! - drift: x += v dt, and the free rotor H = Σ pi_k²/(2 I_k) is split symmetrically into exact
//!   rotations about the principal axes, z(dt/2) y(dt/2) x(dt) y(dt/2) z(dt/2): each turns the
//!   body by θ = pi_k/I_k h about its axis k (q ← q·exp(θ e_k/2)) and turns pi by -θ in the body
//!   frame, so the world angular momentum q·pi is kept exactly and the energy error stays bounded
//!   (symplectic, second order). Quaternions are renormalised after each drift.
//!
//! Bodies are updated independently in parallel chunks; each body's arithmetic does not depend
//! on the chunking, so results are bit-identical for any thread count.

use super::body_set::{BodyInertia, BodySet};
use crate::math::{Mat3, Quat, Vec3};
use rayon::prelude::*;

/// Bodies per parallel work item: large enough that scheduling costs little.
const CHUNK: usize = 512;

/// Half a velocity-Verlet kick of length `h` (s, normally dt/2) from the stored forces and torques.
pub fn kick(bodies: &mut BodySet, h: f64) {
    let BodySet { inertia, template, orientation, velocity, omega_body, force, torque, .. } = bodies;
    let inertia: &[BodyInertia] = inertia;
    velocity
        .par_iter_mut()
        .zip(omega_body.par_iter_mut())
        .zip(force.par_iter().zip(torque.par_iter()))
        .zip(template.par_iter().zip(orientation.par_iter()))
        .with_min_len(CHUNK)
        .for_each(|(((v, w), (f, t)), (&k, q))| {
            let b = &inertia[k as usize];
            *v += f * (h * b.inverse_mass());
            let t_body = q.inverse_transform_vector(t);
            *w += t_body.component_mul(&b.inverse_principal()) * h;
        });
}

/// [`kick`] with the torque taken to the body frame by `rotation[i]`, the body-to-world matrix
/// of body `i`'s current orientation (the caller's, e.g. the one that placed the sub-spheres):
/// `R^T T` costs 15 flops against the quaternion's 30, and the matrix is built once per step.
/// `rotation` must hold one matrix per body (a shorter slice panics, so callers check the
/// length first); bodies without torque skip it (their torque term is zero either way), so
/// their entries may be stale.
///
/// Returns whether every body's state is finite after the kick (position, orientation,
/// velocity, angular velocity, force, torque), checked in the same pass: `false` means some
/// body must be found and removed (`BodySet::non_finite`).
pub fn kick_rotated(bodies: &mut BodySet, h: f64, rotation: &[Mat3]) -> bool {
    kick_checked(bodies, h, |c, k, _| rotation[c * CHUNK + k])
}

/// [`kick_rotated`] with each body's matrix built here from its orientation, the way the
/// caller would have built it (`q.to_rotation_matrix()`, so the results are bit-identical):
/// for single spheres, whose matrix serves only omega and the torque, rebuilding it costs less
/// than storing it between the two passes and reading it back.
/// A body without torque (a sphere in free flight) skips the matrix: its torque term is zero
/// either way (the matrix product would give zeros that differ at most in sign).
pub fn kick_rotating(bodies: &mut BodySet, h: f64) -> bool {
    kick_checked(bodies, h, |_, _, q| q.to_rotation_matrix().into_inner())
}

/// The closing kick of [`kick_rotated`] with `rotation(chunk, index in chunk, orientation)`
/// giving each body's body-to-world matrix, which zero torques skip.
#[inline(always)]
fn kick_checked(bodies: &mut BodySet, h: f64, rotation: impl Fn(usize, usize, &Quat) -> Mat3 + Sync) -> bool {
    let BodySet { inertia, template, position, orientation, velocity, omega_body, force, torque, .. } = bodies;
    let (inertia, template, position, orientation, force, torque) = (&inertia[..], &template[..], &position[..], &orientation[..], &force[..], &torque[..]);
    let finite = |v: &Vec3| v.x.is_finite() && v.y.is_finite() && v.z.is_finite();
    // Chunks of plain slices: the inner loop is one index loop (a zip of many parallel
    // iterators costs a bounds test per array per body).
    velocity
        .par_chunks_mut(CHUNK)
        .zip(omega_body.par_chunks_mut(CHUNK))
        .enumerate()
        .map(|(c, (vs, ws))| {
            let r = c * CHUNK..c * CHUNK + vs.len();
            let (fs, ts, ks, xs, qs) = (&force[r.clone()], &torque[r.clone()], &template[r.clone()], &position[r.clone()], &orientation[r]);
            let mut ok = true;
            for (j, (((v, w), (f, t)), (&k, (x, q)))) in vs.iter_mut().zip(ws.iter_mut()).zip(fs.iter().zip(ts)).zip(ks.iter().zip(xs.iter().zip(qs))).enumerate() {
                let b = &inertia[k as usize];
                *v += f * (h * b.inverse_mass());
                if *t == Vec3::zeros() {
                    // w += 0: nothing to add.
                } else {
                    let t_body = rotation(c, j, q).tr_mul(t);
                    *w += t_body.component_mul(&b.inverse_principal()) * h;
                }
                ok &= finite(v) && finite(w) && finite(f) && finite(t) && finite(x) && q.coords.iter().all(|c| c.is_finite());
            }
            ok
        })
        .reduce(|| true, |a, b| a && b)
}

/// Drift of length `dt` (s): positions with the current velocities, orientations and body-frame
/// angular velocities by the NO_SQUISH free-rotor splitting.
pub fn drift(bodies: &mut BodySet, dt: f64) {
    let BodySet { inertia, template, position, orientation, velocity, omega_body, .. } = bodies;
    let inertia: &[BodyInertia] = inertia;
    position
        .par_iter_mut()
        .zip(orientation.par_iter_mut())
        .zip(velocity.par_iter().zip(omega_body.par_iter_mut()))
        .zip(template.par_iter())
        .with_min_len(CHUNK)
        .for_each(|(((x, q), (v, w)), &k)| drift_one(x, q, v, w, &inertia[k as usize], dt));
}

/// [`kick`] of length `h` followed by [`drift`] of length `dt`, in one pass over the bodies
/// (bit-identical to the two calls: each body's arithmetic is the same, in the same order).
pub fn kick_drift(bodies: &mut BodySet, h: f64, dt: f64) {
    let BodySet { inertia, template, position, orientation, velocity, omega_body, force, torque, .. } = bodies;
    let (inertia, template, force, torque) = (&inertia[..], &template[..], &force[..], &torque[..]);
    // Chunks of plain slices, as in `kick_rotated`.
    position
        .par_chunks_mut(CHUNK)
        .zip(orientation.par_chunks_mut(CHUNK))
        .zip(velocity.par_chunks_mut(CHUNK).zip(omega_body.par_chunks_mut(CHUNK)))
        .enumerate()
        .for_each(|(c, ((xs, qs), (vs, ws)))| {
            let r = c * CHUNK..c * CHUNK + xs.len();
            let (fs, ts, ks) = (&force[r.clone()], &torque[r.clone()], &template[r]);
            for (((x, q), (v, w)), ((f, t), &k)) in xs.iter_mut().zip(qs.iter_mut()).zip(vs.iter_mut().zip(ws.iter_mut())).zip(fs.iter().zip(ts).zip(ks)) {
                let b = &inertia[k as usize];
                *v += f * (h * b.inverse_mass());
                // No torque (a clump in free flight): w += 0, nothing to add.
                if *t != Vec3::zeros() {
                    let t_body = q.inverse_transform_vector(t);
                    *w += t_body.component_mul(&b.inverse_principal()) * h;
                }
                drift_one(x, q, v, w, b, dt);
            }
        });
}

/// The drift of one body (see [`drift`]).
#[inline(always)]
fn drift_one(x: &mut Vec3, q: &mut Quat, v: &Vec3, w: &mut Vec3, b: &BodyInertia, dt: f64) {
    *x += v * dt;
    if b.is_isotropic() {
        // Spheres: the free rotor's exact flow is one rotation about omega, which keeps omega
        // in the body frame; five split rotations would cost 5× and be less exact.
        *q = renormalized(*q * small_rotation(&(*w * dt)));
        return;
    }
    let i = &b.principal;
    let mut pi = w.component_mul(i);
    let mut qq = *q;
    if let Some(k) = b.symmetric_axis() {
        // A symmetric top (moments I⊥, I⊥, I_k): H = |π|²/(2 I⊥) + π_k² (1/I_k - 1/I⊥)/2. |π|²
        // is a Casimir of the rigid body's Poisson bracket, so the two terms commute and the
        // composition of their flows is the exact free flow, not a splitting: the first keeps π
        // fixed in the body frame and turns the body about it by |π| dt / I⊥; the second turns
        // the body about axis k by π_k (1/I_k - 1/I⊥) dt (and π the opposite way). Two
        // rotations instead of the splitting's five.
        let inv_perp = b.inverse_principal()[(k + 1) % 3];
        qq *= small_rotation(&(pi * (inv_perp * dt)));
        let mut rate = Vec3::zeros();
        rate[k] = b.inverse_principal()[k] - inv_perp;
        free_rotation(&mut qq, &mut pi, &rate, k, dt);
        *q = renormalized(qq);
        *w = pi.component_mul(&b.inverse_principal());
        return;
    }
    for (axis, frac) in [(2, 0.5), (1, 0.5), (0, 1.0), (1, 0.5), (2, 0.5)] {
        free_rotation(&mut qq, &mut pi, &b.inverse_principal(), axis, frac * dt);
    }
    *q = renormalized(qq);
    *w = pi.component_mul(&b.inverse_principal());
}

/// `q / |q|`. The product of two unit quaternions has |q|² = 1 + e with e of a few round-offs;
/// then one Newton step for 1/sqrt(1 + e), the factor (3 - |q|²)/2 = 1 - e/2, is exact to
/// 3e²/8 < 4e-17 for |e| < 1e-8, below round-off, and needs no square root or division. Larger
/// drifts (never from the integrator itself) take the exact 1/|q|.
#[inline(always)]
fn renormalized(q: Quat) -> Quat {
    let c = q.into_inner().coords;
    let n2 = c.norm_squared();
    let e = n2 - 1.0;
    let scale = if e.abs() < 1e-8 { 0.5 * (3.0 - n2) } else { 1.0 / n2.sqrt() };
    Quat::new_unchecked(nalgebra::Quaternion::from(c * scale))
}

/// The unit quaternion of the rotation vector `a` (angle |a| [rad] about a/|a|), like
/// `Quat::from_scaled_axis`. For |a| < 0.04 rad (a DEM step turns a body by far less) the half
/// angle's cosine and sin(|a|/2)/|a| come from their Taylor series in |a|², which need no sqrt,
/// sin or cos: the first omitted terms, (|a|/2)^10/10! and (|a|/2)^8/(2·9!), are below 1e-20
/// of the kept ones, so the result equals the trigonometric one to round-off.
#[inline]
fn small_rotation(a: &Vec3) -> Quat {
    let h2 = 0.25 * a.norm_squared();
    if h2 < 4e-4 {
        // cos(h) and sin(h)/(2h), h = |a|/2, to h^8 and h^6.
        let c = 1.0 - h2 * (1.0 / 2.0 - h2 * (1.0 / 24.0 - h2 * (1.0 / 720.0 - h2 * (1.0 / 40320.0))));
        let s = 0.5 * (1.0 - h2 * (1.0 / 6.0 - h2 * (1.0 / 120.0 - h2 * (1.0 / 5040.0))));
        Quat::new_unchecked(nalgebra::Quaternion::new(c, s * a.x, s * a.y, s * a.z))
    } else {
        Quat::from_scaled_axis(*a)
    }
}

/// `(sin x, cos x)`. A DEM step turns a body by far less than 0.02 rad (a clump at 1,000 rad/s
/// and dt = 1e-5 s turns 0.01 rad), and there the Taylor series to x^7 and x^8 are exact to
/// round-off: the first omitted terms, x^9/9! and x^10/10!, are below 1.5e-21 and 3e-24, under
/// 1e-19 of the kept sums (a double's round-off is 1.1e-16). Five of these per clump and step
/// made libm's `sin_cos` 12 % of the dilute deck; larger angles take `sin_cos`.
#[inline(always)]
fn half_angle_sin_cos(x: f64) -> (f64, f64) {
    if x.abs() < 0.02 {
        let x2 = x * x;
        let s = x * (1.0 - x2 * (1.0 / 6.0 - x2 * (1.0 / 120.0 - x2 * (1.0 / 5040.0))));
        let c = 1.0 - x2 * (1.0 / 2.0 - x2 * (1.0 / 24.0 - x2 * (1.0 / 720.0 - x2 * (1.0 / 40320.0))));
        (s, c)
    } else {
        x.sin_cos()
    }
}

/// The exact flow of H_k = pi_k²/(2 I_k) for time `h`: a rotation by θ = pi_k h / I_k about body
/// axis `axis`, carried by the orientation, and the opposite rotation of pi in the body frame.
#[inline]
fn free_rotation(q: &mut Quat, pi: &mut Vec3, inverse_inertia: &Vec3, axis: usize, h: f64) {
    let theta = pi[axis] * inverse_inertia[axis] * h;
    // One sin_cos of the half angle serves both the quaternion and the rotation of pi.
    let (hs, hc) = half_angle_sin_cos(0.5 * theta);
    let (s, c) = (2.0 * hs * hc, hc * hc - hs * hs);
    let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
    let (pa, pb) = (pi[a], pi[b]);
    // Rotation of pi by -θ about the axis (a, b, axis right-handed).
    pi[a] = c * pa + s * pb;
    pi[b] = -s * pa + c * pb;
    let mut e = [0.0; 3];
    e[axis] = hs;
    let dq = Quat::new_unchecked(nalgebra::Quaternion::new(hc, e[0], e[1], e[2]));
    *q *= dq;
}

/// One velocity-Verlet step of length `dt` (s). The forces and torques stored in `bodies` must
/// be those of the current state on entry; `forces` is called after the drift to compute the new
/// ones (it should clear and refill `force` and `torque`).
pub fn step(bodies: &mut BodySet, dt: f64, mut forces: impl FnMut(&mut BodySet)) {
    kick(bodies, 0.5 * dt);
    drift(bodies, dt);
    forces(bodies);
    kick(bodies, 0.5 * dt);
}

/// Rotational kinetic energy (J) of body `i`.
pub fn rotational_energy(bodies: &BodySet, i: usize) -> f64 {
    let w = bodies.omega_body[i];
    let inertia = bodies.inertia[bodies.template[i] as usize].principal;
    0.5 * w.component_mul(&inertia).dot(&w)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::body_set::BodyInit;

    /// The small-angle series against libm's sin_cos over the whole range where it is used
    /// (|x| < 0.02) and across the switch: both are within 2 ulp of the true values (libm's are
    /// within 1 ulp, the series' truncation is below 1e-19 relative), so they agree to 4e-16
    /// relative; sin x and cos x also keep s² + c² = 1 to 4e-16.
    #[test]
    fn half_angle_series_matches_libm() {
        let mut worst: f64 = 0.0;
        for k in -20_000..=20_000 {
            let x = k as f64 * 1.0000001e-6;
            let (s, c) = half_angle_sin_cos(x);
            let (s0, c0) = x.sin_cos();
            if x != 0.0 {
                worst = worst.max(((s - s0) / s0).abs());
            }
            worst = worst.max((c - c0).abs());
            assert!((s * s + c * c - 1.0).abs() < 4e-16, "x = {x}: s² + c² - 1 = {}", s * s + c * c - 1.0);
        }
        assert!(worst < 4e-16, "series vs sin_cos: {worst:e}");
        for x in [0.019999, 0.02, 0.5, -3.0] {
            let ((s, c), (s0, c0)) = (half_angle_sin_cos(x), f64::sin_cos(x));
            assert!((s - s0).abs() < 4e-16 && (c - c0).abs() < 4e-16, "x = {x}");
        }
    }

    /// A torque-free sphere spins about a fixed world axis at constant rate: after n steps its
    /// orientation is exp(omega_world n dt) q0 exactly. The isotropic drift reproduces that to
    /// round-off over 1e5 steps (1e-9 on the quaternion: 1e5 renormalised products).
    #[test]
    fn spinning_sphere_follows_the_exact_rotation() {
        let r = 0.5e-3f64;
        let m = 3000.0 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        let mut bodies = BodySet::new(vec![BodyInertia::new(m, Vec3::repeat(0.4 * m * r * r)).unwrap()]);
        let q0 = Quat::from_euler_angles(0.3, -0.7, 1.1);
        let omega_world = Vec3::new(40.0, -15.0, 90.0);
        bodies.add(BodyInit { template: 0, position: Vec3::zeros(), orientation: q0, velocity: Vec3::zeros(), angular_velocity: omega_world }).unwrap();
        let (dt, n) = (1e-6, 100_000);
        for _ in 0..n {
            step(&mut bodies, dt, |b| b.clear_forces());
        }
        let exact = Quat::from_scaled_axis(omega_world * (dt * n as f64)) * q0;
        let err = bodies.orientation[0].angle_to(&exact);
        assert!(err < 1e-9, "orientation error {err} rad");
        let w = bodies.orientation[0].transform_vector(&bodies.omega_body[0]);
        assert!((w - omega_world).norm() < 1e-9 * omega_world.norm());
    }

    /// The series rotation against nalgebra's trigonometric one, across its range: equal to
    /// a few round-offs (1e-15 on each component of a unit quaternion).
    #[test]
    fn small_rotation_matches_from_scaled_axis() {
        for k in 0..200 {
            let x = k as f64;
            let dir = Vec3::new((0.7 * x).sin(), (1.3 * x).cos(), 0.5 - (0.11 * x).fract()).normalize();
            let angle = 0.0399 * (k as f64 / 199.0).powi(3);
            let a = dir * angle;
            let (got, want) = (small_rotation(&a), Quat::from_scaled_axis(a));
            assert!((got.coords - want.coords).amax() < 1e-15, "angle {angle}: {got:?} vs {want:?}");
        }
    }

    /// The fused kick-drift and the rotation-matrix kick give the calls they replace: the
    /// fused pass bit for bit, the matrix kick to round-off (1e-15 relative).
    #[test]
    fn fused_and_matrix_kicks_match_the_separate_calls() {
        let mut a = BodySet::new(vec![BodyInertia::new(2e-6, Vec3::new(1e-12, 2e-12, 3e-12)).unwrap(), BodyInertia::new(1e-6, Vec3::repeat(1e-13)).unwrap()]);
        for k in 0..50 {
            let x = k as f64;
            a.add(BodyInit {
                template: k % 2,
                position: Vec3::new(x, 0.0, 1.0) * 1e-3,
                orientation: Quat::from_euler_angles(0.1 * x, -0.2 * x, 0.3),
                velocity: Vec3::new(0.1, x.sin(), 0.0),
                angular_velocity: Vec3::new(x.cos(), 20.0, -x) * 10.0,
            })
            .unwrap();
        }
        for (k, (f, t)) in a.force.iter_mut().zip(a.torque.iter_mut()).enumerate() {
            *f = Vec3::new(1.0, -2.0, k as f64) * 1e-5;
            *t = Vec3::new(-(k as f64), 3.0, 1.0) * 1e-9;
        }
        let mut b = a.clone();
        kick(&mut a, 5e-7);
        drift(&mut a, 1e-6);
        kick_drift(&mut b, 5e-7, 1e-6);
        assert_eq!((&a.position, &a.orientation, &a.velocity, &a.omega_body), (&b.position, &b.orientation, &b.velocity, &b.omega_body));
        let rot: Vec<Mat3> = b.orientation.iter().map(|q| q.to_rotation_matrix().into_inner()).collect();
        kick(&mut a, 5e-7);
        let mut c = b.clone();
        assert!(kick_rotated(&mut b, 5e-7, &rot));
        assert!(kick_rotating(&mut c, 5e-7));
        assert_eq!((&b.velocity, &b.omega_body), (&c.velocity, &c.omega_body), "kick_rotating differs from kick_rotated");
        assert_eq!(a.velocity, b.velocity);
        for (wa, wb) in a.omega_body.iter().zip(&b.omega_body) {
            assert!((wa - wb).norm() <= 1e-15 * wa.norm(), "{wa} vs {wb}");
        }
    }
}
