//! Particle-particle collisions with e = 1 and no friction conserve kinetic energy and momentum
//! (head-on and oblique); results are bit-identical for 1 and 2 threads; a clump's sub-sphere
//! contact gives the clump force and torque about its centre of mass.

mod contact_sim;
use contact_sim::*;
use erodem::contact::{BodyView, ContactParams, ContactSystem};
use erodem::math::{vec3, Vec3};

const R: f64 = 5e-4;

fn collide(offset: f64, dt: f64) -> (f64, f64, Vec3, Vec3, Spheres) {
    let t = table(ip(1.0, 0.0, 0.0), ip(1.0, 0.0, 0.0));
    let mut s = Spheres::new(vec![vec3(-1.1e-3, 0.0, 0.0), vec3(1.1e-3, offset, 0.0)], vec![R, R * 0.8], vec![], &t);
    s.v[0] = vec3(1.0, 0.0, 0.0);
    s.v[1] = vec3(-0.5, 0.0, 0.2);
    let e0 = s.kinetic_energy();
    let p0 = s.v[0] * s.m[0] + s.v[1] * s.m[1];
    let mut touched = false;
    for _ in 0..(4e-3 / dt) as usize {
        let st = s.step(dt);
        touched |= st.particle_contacts > 0;
    }
    assert!(touched, "the spheres must collide");
    let p1 = s.v[0] * s.m[0] + s.v[1] * s.m[1];
    (e0, s.kinetic_energy(), p0, p1, s)
}

#[test]
fn elastic_frictionless_collisions_conserve_energy_and_momentum() {
    // Reference: exact conservation. Tolerance on energy 1e-4 relative: symplectic Euler through
    // a contact of ~1e3 steps (dt = 2e-8 s, t_c ~ 2e-5 s) returns the energy to O(dt/t_c).
    // Momentum: pair forces are equal and opposite, so round-off only (1e-12).
    for (name, offset) in [("head-on", 0.0), ("oblique", 5e-4)] {
        let (e0, e1, p0, p1, s) = collide(offset, 2e-8);
        println!("{name}: KE {e0:.9e} -> {e1:.9e} (rel {:.2e}), |dp|/|p| {:.2e}", (e1 - e0) / e0, (p1 - p0).norm() / p0.norm());
        assert!(((e1 - e0) / e0).abs() < 1e-4);
        assert!((p1 - p0).norm() <= 1e-12 * p0.norm());
        // No friction: no spin is produced.
        assert!(s.w[0].norm() < 1e-9 && s.w[1].norm() < 1e-9);
    }
}

/// A random pile of spheres over a floor, run for a few hundred steps.
fn pile(threads: usize) -> (Vec<Vec3>, Vec<Vec3>) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("thread pool");
    pool.install(|| {
        let mut seed: u64 = 7;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut x = Vec::new();
        for i in 0..10 {
            for j in 0..10 {
                for k in 0..12 {
                    x.push(vec3(i as f64 * 9.8e-4 + 3e-5 * rnd(), j as f64 * 9.8e-4 + 3e-5 * rnd(), 6e-4 + k as f64 * 9.8e-4));
                }
            }
        }
        let n = x.len();
        let t = table(ip(0.5, 0.6, 0.05), ip(0.5, 0.4, 0.05));
        let mut s = Spheres::new(x, vec![R; n], floor(-0.01, 0.02, -0.01, 0.02, 0.0, 0), &t);
        s.gravity = vec3(0.0, 0.0, -9.81);
        for k in 0..n {
            s.v[k] = vec3(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5) * 0.1;
        }
        for _ in 0..400 {
            s.step(1e-6);
        }
        (s.x.clone(), s.w.clone())
    })
}

#[test]
fn results_are_bit_identical_for_one_and_two_threads() {
    // Per-contact buffers are accumulated sequentially in list order, so the thread count cannot
    // change a bit.
    let (x1, w1) = pile(1);
    let (x2, w2) = pile(2);
    assert_eq!(x1, x2);
    assert_eq!(w1, w2);
}

#[test]
fn clump_sub_sphere_wall_contact_gives_force_and_torque_about_the_centroid() {
    // A dumbbell body (two spheres at ±0.6 mm along x about its centre) with only the +x sphere
    // touching the floor: the body force is that contact's force, the torque (c - x_cm) × F.
    let t = table(ip(0.5, 0.4, 0.0), ip(0.5, 0.4, 0.0));
    let mut sys = ContactSystem::new(floor(-0.01, 0.01, -0.01, 0.01, 0.0, 5), &[1], &t, ContactParams::default()).expect("system");
    let centre = vec3(0.0, 0.0, 1e-3);
    let sp = [vec3(0.6e-3, 0.0, R - 2e-6), vec3(-0.6e-3, 0.0, 1.4e-3)];
    let view = BodyView {
        position: &[centre],
        velocity: &[vec3(0.01, 0.0, -0.05)],
        angular_velocity: &[vec3(0.0, 3.0, 0.0)],
        mass: &[2e-6],
        material: &[0],
        bounding_radius: &[1.6e-3],
        sphere_start: &[0, 2],
        sphere_position: &sp,
        sphere_radius: &[R, R],
        capsule_axis: &[],
        capsule_radius: &[],
        inverse_inertia: &[],
        rotation: &[],
        orientation: &[],
    };
    let (mut f, mut tq) = (vec![Vec3::zeros()], vec![Vec3::zeros()]);
    let st = sys.compute(&view, 1e-6, &mut f, &mut tq).expect("compute");
    assert_eq!(st.wall_contacts, 1);
    let e = sys.wall_events()[0];
    assert_eq!((e.sphere, e.face), (0, 5));
    let force = e.normal * e.normal_force + e.tangential_force;
    assert!((f[0] - force).norm() <= 1e-15 * force.norm());
    let expect = (e.point - centre).cross(&force);
    assert!((tq[0] - expect).norm() <= 1e-12 * expect.norm());
    // The contact point velocity includes omega × r from the centroid: v + w × (c - x).
    let vc = vec3(0.01, 0.0, -0.05) + vec3(0.0, 3.0, 0.0).cross(&(e.point - centre));
    assert!((e.normal_velocity - vc.dot(&e.normal)).abs() < 1e-15);
}

#[test]
fn clump_clump_sub_sphere_contact_conserves_momentum_and_angular_momentum_rates() {
    // Two dumbbells (two spheres each) whose ends touch obliquely, sliding and spinning, mu = 0.5,
    // no rolling friction: the total force is zero and the total torque about the origin,
    // sum (x_k × F_k + T_k), is zero (equal and opposite forces at one contact point), to round-off.
    // The contact between sphere 1 of body 0 and sphere 0 of body 1 is the only one.
    let t = table(ip(0.5, 0.5, 0.0), ip(0.5, 0.5, 0.0));
    let mut sys = ContactSystem::new(vec![], &[1], &t, ContactParams::default()).expect("system");
    let c0 = vec3(0.0, 0.0, 0.0);
    let c1 = vec3(1.9e-3, 2.0e-4, 1.0e-4);
    let sp = [vec3(-0.5e-3, 0.0, 0.0), vec3(0.5e-3, 0.0, 0.0), c1 + vec3(-0.5e-3, 0.0, 0.0), c1 + vec3(0.5e-3, 0.0, 0.0)];
    let view = BodyView {
        position: &[c0, c1],
        velocity: &[vec3(0.1, 0.02, 0.0), vec3(-0.1, 0.0, 0.03)],
        angular_velocity: &[vec3(0.0, 0.0, 5.0), vec3(2.0, 0.0, 0.0)],
        mass: &[3e-6, 2e-6],
        material: &[0, 0],
        bounding_radius: &[1.0e-3, 1.0e-3],
        sphere_start: &[0, 2, 4],
        sphere_position: &sp,
        sphere_radius: &[R, R, R, R],
        capsule_axis: &[],
        capsule_radius: &[],
        inverse_inertia: &[],
        rotation: &[],
        orientation: &[],
    };
    let (mut f, mut tq) = (vec![Vec3::zeros(); 2], vec![Vec3::zeros(); 2]);
    // Two steps so the tangential spring has history.
    for _ in 0..2 {
        f.iter_mut().for_each(|x| *x = Vec3::zeros());
        tq.iter_mut().for_each(|x| *x = Vec3::zeros());
        let st = sys.compute(&view, 1e-6, &mut f, &mut tq).expect("compute");
        assert_eq!(st.particle_contacts, 1);
    }
    assert!(f[0].norm() > 0.0);
    assert!((f[0] + f[1]).norm() <= 1e-15 * f[0].norm());
    let l_rate = c0.cross(&f[0]) + tq[0] + c1.cross(&f[1]) + tq[1];
    let scale = f[0].norm() * 1e-3;
    assert!(l_rate.norm() <= 1e-12 * scale, "{l_rate:?}");
    // And the tangential part is non-zero (the clumps slide), so the torques are not trivial.
    assert!(tq[0].norm() > 1e-3 * scale);
}

#[test]
fn too_small_bounding_radius_is_reported() {
    // A dumbbell whose bounding radius misses its spheres must be refused with the body named.
    let t = table(ip(0.5, 0.4, 0.0), ip(0.5, 0.4, 0.0));
    let mut sys = ContactSystem::new(vec![], &[1], &t, ContactParams::default()).expect("system");
    let sp = [vec3(-0.6e-3, 0.0, 0.0), vec3(0.6e-3, 0.0, 0.0)];
    let view = BodyView {
        position: &[Vec3::zeros()],
        velocity: &[Vec3::zeros()],
        angular_velocity: &[Vec3::zeros()],
        mass: &[2e-6],
        material: &[0],
        bounding_radius: &[1.0e-3],
        sphere_start: &[0, 2],
        sphere_position: &sp,
        sphere_radius: &[R, R],
        capsule_axis: &[],
        capsule_radius: &[],
        inverse_inertia: &[],
        rotation: &[],
        orientation: &[],
    };
    let (mut f, mut tq) = (vec![Vec3::zeros()], vec![Vec3::zeros()]);
    let err = sys.compute(&view, 1e-6, &mut f, &mut tq).unwrap_err();
    assert!(err.to_string().contains("body 0") && err.to_string().contains("bounding radius"), "{err}");
}
