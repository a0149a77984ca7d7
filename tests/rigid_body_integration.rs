//! Rigid-body integration against closed forms and conservation laws.

use erodem::math::{Quat, Vec3};
use erodem::particles::integrator::{drift, kick, rotational_energy, step};
use erodem::particles::{BodyInertia, BodyInit, BodySet};

fn one_body(inertia: Vec3, omega_world: Vec3, orientation: Quat) -> BodySet {
    let mut b = BodySet::new(vec![BodyInertia::new(2.0, inertia).unwrap()]);
    b.add(BodyInit {
        template: 0,
        position: Vec3::zeros(),
        orientation,
        velocity: Vec3::zeros(),
        angular_velocity: omega_world,
    })
    .unwrap();
    b
}

/// Torque-free asymmetric body, I = (1, 2, 3): |L| in the world frame, L itself and the energy
/// must not drift. NO_SQUISH keeps L exactly (round-off only); the energy error of a symplectic
/// second-order scheme is bounded and of order (omega dt)² = 1e-6 times a small factor. Limit
/// from the issue: 1e-6 relative over 1e5 steps.
fn torque_free(omega_body: Vec3, dt: f64) -> (f64, f64, f64) {
    let q0 = Quat::from_euler_angles(0.3, -0.7, 1.1);
    let mut b = one_body(Vec3::new(1.0, 2.0, 3.0), q0 * omega_body, q0);
    let l0 = b.angular_momentum_world(0);
    let e0 = rotational_energy(&b, 0);
    let (mut max_l, mut max_e) = (0.0f64, 0.0f64);
    for _ in 0..100_000 {
        step(&mut b, dt, |_| {});
        let l = b.angular_momentum_world(0);
        max_l = max_l.max((l - l0).norm() / l0.norm());
        max_e = max_e.max((rotational_energy(&b, 0) / e0 - 1.0).abs());
    }
    let q = b.orientation[0];
    (max_l, max_e, (q.coords.norm() - 1.0).abs())
}

#[test]
fn torque_free_intermediate_axis_keeps_momentum_and_energy() {
    // Near the unstable intermediate axis: the body flips over repeatedly (Dzhanibekov effect),
    // the hardest case for a rotation integrator. 1e5 steps of 1e-3 cover 100 time units, about
    // 16 turns and several flips.
    let (dl, de, dq) = torque_free(Vec3::new(0.01, 1.0, 0.01), 1e-3);
    println!("intermediate axis: max |L - L0|/|L0| = {dl:.2e}, max |E/E0 - 1| = {de:.2e}, |q| - 1 = {dq:.1e}");
    assert!(dl < 1e-6 && de < 1e-6, "dL {dl:e}, dE {de:e}");
    assert!(dq < 1e-12);
}

#[test]
fn torque_free_near_stable_axis_keeps_momentum_and_energy() {
    let (dl, de, _) = torque_free(Vec3::new(0.05, 0.05, 1.0), 1e-3);
    println!("stable axis: max |L - L0|/|L0| = {dl:.2e}, max |E/E0 - 1| = {de:.2e}");
    assert!(dl < 1e-6 && de < 1e-6, "dL {dl:e}, dE {de:e}");
}

#[test]
fn constant_force_gives_the_exact_parabola() {
    // Velocity Verlet integrates a constant acceleration exactly: x = x0 + v0 t + a t²/2;
    // only round-off (relative 1e-12 over 1e4 steps) separates them.
    let mut b = one_body(Vec3::repeat(1.0), Vec3::zeros(), Quat::identity());
    b.velocity[0] = Vec3::new(1.0, -2.0, 3.0);
    let f = Vec3::new(0.5, 1.0, -9.81 * 2.0);
    b.force[0] = f;
    let dt = 1e-3;
    let n = 10_000;
    for _ in 0..n {
        step(&mut b, dt, |b| b.force[0] = f);
    }
    let t = n as f64 * dt;
    let a = f / 2.0;
    let x = Vec3::new(1.0, -2.0, 3.0) * t + a * (0.5 * t * t);
    let v = Vec3::new(1.0, -2.0, 3.0) + a * t;
    assert!((b.position[0] - x).norm() < 1e-10 * x.norm(), "{:?} vs {x:?}", b.position[0]);
    assert!((b.velocity[0] - v).norm() < 1e-10 * v.norm());
}

#[test]
fn constant_torque_on_a_sphere_gives_linear_spin_up() {
    // Isotropic inertia I: omega = T t / I exactly, whatever the body turns through meanwhile.
    let i = 0.4;
    let mut b = one_body(Vec3::repeat(i), Vec3::zeros(), Quat::from_euler_angles(0.2, 0.4, 0.6));
    let torque = Vec3::new(0.3, -0.1, 0.2);
    b.torque[0] = torque;
    let dt = 1e-3;
    for _ in 0..5000 {
        step(&mut b, dt, |b| b.torque[0] = torque);
    }
    let expected = torque * (5000.0 * dt / i);
    let w = b.angular_velocity_world(0);
    assert!((w - expected).norm() < 1e-10 * expected.norm(), "{w:?} vs {expected:?}");
}

#[test]
fn results_are_bit_identical_across_thread_counts() {
    // Per-body updates do not depend on the chunking: 1 and 2 threads must agree bit for bit.
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut b = BodySet::new(vec![BodyInertia::new(1.0, Vec3::new(1.0, 2.0, 3.0)).unwrap()]);
            for k in 0..3000 {
                let x = k as f64;
                b.add(BodyInit {
                    template: 0,
                    position: Vec3::new(x, 0.5 * x, -x),
                    orientation: Quat::from_euler_angles(0.001 * x, 0.002 * x, 0.003 * x),
                    velocity: Vec3::new(x.sin(), x.cos(), 0.1),
                    angular_velocity: Vec3::new((2.0 * x).sin(), 1.0, (3.0 * x).cos()),
                })
                .unwrap();
            }
            for _ in 0..100 {
                kick(&mut b, 5e-4);
                drift(&mut b, 1e-3);
                for (k, t) in b.torque.iter_mut().enumerate() {
                    *t = Vec3::new(0.01 * k as f64, 0.0, 0.0);
                }
                kick(&mut b, 5e-4);
            }
            b
        })
    };
    let (a, c) = (run(1), run(2));
    assert_eq!(a.position, c.position);
    assert_eq!(a.orientation, c.orientation);
    assert_eq!(a.omega_body, c.omega_body);
}

/// Torque-free symmetric top (moments I⊥ = 1.865e-12, I⊥, I_z = 5.89e-13 kg m², the Ar 2 clump
/// of 1 mm), against the closed form (Landau & Lifshitz, Mechanics §33): the world angular
/// momentum L is fixed, the symmetry axis e_z precesses about L at |L|/I⊥ (so
/// e_z(t) = Rot(L/|L|, |L| t / I⊥) e_z(0)), and omega_z is constant. The integrator's
/// symmetric-top flow is exact, so only round-off accumulates, about one 1.1e-16 per step:
/// 1e5 steps of 1e-6 s with omega of 300 rad/s (2.6 precession turns) end 1.2e-11 off in L and
/// energy, so the limit is 1e-10 on those and 1e-9 on the axis (8.6e-11 measured). With a
/// 100 times larger step the exact flow is as good, while the five-rotation splitting (the
/// same top with I_y 1e-9 larger, so it is not symmetric to round-off) is off by its O(dt²)
/// error: 2.9e-5 on the axis and 1.3e-6 in energy measured, limit more than 1e-5 (the exact
/// flow: 4.6e-14).
#[test]
fn torque_free_symmetric_top_precesses_as_the_closed_form() {
    let inertia = Vec3::new(1.865e-12, 1.865e-12, 5.89e-13);
    let q0 = Quat::from_euler_angles(0.4, -0.2, 0.9);
    let omega_body = Vec3::new(120.0, -80.0, 260.0);
    let run = |inertia: Vec3, dt: f64, steps: usize| {
        let mut b = BodySet::new(vec![BodyInertia::new(4.7e-6, inertia).unwrap()]);
        b.add(BodyInit { template: 0, position: Vec3::zeros(), orientation: q0, velocity: Vec3::zeros(), angular_velocity: q0 * omega_body }).unwrap();
        let l0 = b.angular_momentum_world(0);
        let e0 = rotational_energy(&b, 0);
        for _ in 0..steps {
            step(&mut b, dt, |_| {});
        }
        let rate = l0.norm() / inertia.x;
        let precession = nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(l0), rate * dt * steps as f64);
        let axis_err = (b.orientation[0] * Vec3::z() - precession * (q0 * Vec3::z())).norm();
        let l_err = (b.angular_momentum_world(0) - l0).norm() / l0.norm();
        let e_err = (rotational_energy(&b, 0) / e0 - 1.0).abs();
        let wz_err = (b.omega_body[0].z / omega_body.z - 1.0).abs();
        println!("I {inertia:?}, dt {dt:e}: {:.2} precession turns, axis {axis_err:.2e}, L {l_err:.2e}, energy {e_err:.2e}, omega_z {wz_err:.2e}", rate * dt * steps as f64 / std::f64::consts::TAU);
        (b.inertia[0].symmetric_axis(), axis_err, l_err, e_err, wz_err)
    };
    for (dt, steps) in [(1e-6, 100_000), (1e-4, 1_000)] {
        let (axis, axis_err, l_err, e_err, wz_err) = run(inertia, dt, steps);
        assert_eq!(axis, Some(2));
        assert!(axis_err < 1e-9, "dt {dt}: axis off the closed form by {axis_err:e}");
        assert!(l_err < 1e-10 && e_err < 1e-10 && wz_err < 1e-10, "dt {dt}: L {l_err:e}, E {e_err:e}, omega_z {wz_err:e}");
    }
    let (axis, split_err, ..) = run(Vec3::new(inertia.x, inertia.y * (1.0 + 1e-9), inertia.z), 1e-4, 1_000);
    assert_eq!(axis, None);
    assert!(split_err > 1e-5, "the splitting at dt 1e-4 is off by only {split_err:e}");
}
