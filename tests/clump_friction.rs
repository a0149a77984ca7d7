//! A clump resting and sliding on a flat wall (issue 15 §2): Table 1's Ar 2 clump under
//! gravity, or gravity tilted by θ (the floor then is a slope of angle θ, downhill along +x),
//! through the real DEM engine at the case's 1e-6 s step.
//!
//! References (mechanics of a rigid body on a Coulomb plane, no program output):
//! - at rest on a flat floor the normal forces carry the weight, sum F_n n_z = m g;
//! - below the friction angle atan(mu) the body stays; above it, lying with its axis along the
//!   slope (so it cannot roll), it slides with a = g (sin θ - mu cos θ);
//! - standing on its end face it tips over its downhill rim once the weight's line leaves the
//!   support, tan θ_tip = rho / H. For the clump the support is the contact points of the end
//!   layer's spheres, directly below their centres: rho is the rim spheres' radial distance and
//!   H the centre of mass's height, the end layer's distance from the centre plus its sphere
//!   radius. Table 1's Ar 2 clump: rho = 0.3543 mm, H = 1.0243 mm, θ_tip = 19.07°, against
//!   26.57° for the ideal cylinder (atan(d/L)): its rounded edges put the support circle inside
//!   the cylinder's, so it tips below the case's particle-wall friction angle (atan 0.4 = 21.8°)
//!   and slides standing on its end only with less friction.

mod clump_sim;
use clump_sim::*;
use erodem::dem::DemRun;
use erodem::math::{vec3, Quat, Vec3};

const G: f64 = 9.81;

/// The case's restitution 0.5 and rolling friction 0.05, friction `mu`.
fn setup(mu: f64, tilt_deg: f64) -> Setup {
    let t = tilt_deg.to_radians();
    Setup { restitution: 0.5, friction: mu, rolling_friction: 0.05, dt: 1e-6, gravity: vec3(t.sin(), 0.0, -t.cos()) * G, ..Setup::frictionless(2.0) }
}

/// `body` with its lowest sphere 0.1 µm above the floor, at rest.
fn placed(setup: &Setup, body: Placed) -> DemRun {
    let probe = deck(setup, &[body]);
    let mut b = body;
    b.position.z += 1e-7 - lowest(&probe, 0, &state(&probe, 0));
    deck(setup, &[b])
}

fn run_for(run: &mut DemRun, seconds: f64) {
    let n = (seconds / run.params.dt).round() as usize;
    for _ in 0..n {
        run.step().expect("step");
    }
}

/// Lying with its axis along x (body z), resting on two lines of spheres. The template's
/// layers hold 12 rim spheres 30° apart, alternate layers turned by 15° (azimuths 17° + 30° k
/// and 2° + 30° k); turned by 5.5° about its axis, the spheres at 7.5° either side of straight
/// down (body +x) carry it: a stable rest. Placed with one line of spheres straight below the
/// centre instead, it balances on that line, an unstable rest that it leaves by rolling
/// sideways: with the rolling friction's low-speed ramp (EDEM type A, regularised below
/// `rolling_omega_eps`), which holds no static torque, that takes seconds of creep at about
/// 2e-6 m/s (measured; docs/contacts.md).
fn lying() -> Placed {
    let q = Quat::from_axis_angle(&Vec3::y_axis(), std::f64::consts::FRAC_PI_2) * Quat::from_axis_angle(&Vec3::z_axis(), 5.5f64.to_radians());
    Placed::turned(vec3(0.0, 0.0, 0.01), q)
}

/// Sum of the wall contacts' normal forces along +z [N].
fn normal_load(run: &DemRun) -> f64 {
    run.world.contacts.wall_events().iter().map(|e| e.normal_force * e.normal.z).sum()
}

/// The end layer's geometry of the template: (rim radius rho, centre height H) [m].
fn end_support(run: &DemRun) -> (f64, f64) {
    let t = &run.world.templates[0].clump;
    let zmin = t.centres.iter().map(|c| c.z).fold(f64::INFINITY, f64::min);
    // The end layer's heights spread by 30 nm (the template's principal axes).
    let layer: Vec<_> = t.centres.iter().zip(&t.radii).filter(|(c, _)| c.z - zmin < 1e-7).collect();
    let rho = layer.iter().map(|(c, _)| c.xy().norm()).fold(0.0, f64::max);
    (rho, -zmin + layer[0].1)
}

/// Standing on its end face (axis +z), turned so that a rim sphere of the lower end points
/// downhill (+x): the body then tips about that one sphere.
fn standing(run: &DemRun) -> Quat {
    let t = &run.world.templates[0].clump;
    let zmin = t.centres.iter().map(|c| c.z).fold(f64::INFINITY, f64::min);
    let rim = t.centres.iter().filter(|c| c.z - zmin < 1e-7).max_by(|a, b| a.xy().norm().total_cmp(&b.xy().norm())).unwrap();
    Quat::from_axis_angle(&Vec3::z_axis(), -rim.y.atan2(rim.x))
}

#[test]
fn resting_clump_carries_its_weight_and_does_not_creep() {
    // Lying on its side, the case's friction: settled after 0.1 s; then the weight is carried
    // to 1e-6 (the damped contact oscillations have decayed by e^-50 or more: the slowest,
    // rocking on the bumps, has a period of about 0.3 ms) and the centre moves less than 1e-9 m
    // in 0.1 s.
    let s = setup(0.4, 0.0);
    let mut run = placed(&s, lying());
    let m = run.world.bodies.inertia[0].mass;
    run_for(&mut run, 0.1);
    let x0 = run.world.bodies.position[0];
    run_for(&mut run, 0.1);
    let drift = (run.world.bodies.position[0] - x0).norm();
    let load = normal_load(&run);
    println!("lying: load / weight - 1 = {:.2e}, drift {drift:.2e} m over 0.1 s, {} wall contacts", load / (m * G) - 1.0, run.world.contacts.wall_events().len());
    assert!((load / (m * G) - 1.0).abs() < 1e-6, "load {load} N, weight {} N", m * G);
    assert!(drift < 1e-9, "crept {drift} m");
}

/// Mean acceleration along the slope [m/s²] of a settled-on body over `t` seconds after `t0`.
fn slide(s: &Setup, body: Placed, t0: f64, t: f64) -> (f64, f64, DemRun) {
    let mut run = placed(s, body);
    run_for(&mut run, t0);
    let (x0, v0) = (run.world.bodies.position[0], run.world.bodies.velocity[0]);
    run_for(&mut run, t);
    let (x1, v1) = (run.world.bodies.position[0], run.world.bodies.velocity[0]);
    ((v1.x - v0.x) / t, (x1 - x0).norm(), run)
}

#[test]
fn lying_clump_holds_below_the_friction_angle_and_slides_above() {
    let mu = 0.4;
    // Below: 15° against the friction angle 21.8°. It settles, then stays within 1e-9 m.
    let (_, moved, _) = slide(&setup(mu, 15.0), lying(), 0.1, 0.1);
    println!("lying at 15°: moved {moved:.2e} m in 0.1 s");
    assert!(moved < 1e-9, "crept {moved} m at 15°");
    // Above: 30°, axis along the slope. The steady acceleration is measured after 0.01 s of
    // start-up (the contacts' first bounces and the tangential springs' loading).
    let th = 30f64.to_radians();
    let (a, _, run) = slide(&setup(mu, 30.0), lying(), 0.01, 0.04);
    let a_ref = G * (th.sin() - mu * th.cos());
    let w = run.world.bodies.angular_velocity_world(0);
    println!("lying at 30°: a = {a:.4} m/s², closed form {a_ref:.4}, omega {w:?}");
    assert!((a - a_ref).abs() < 0.02 * a_ref, "a = {a}, closed form {a_ref}");
}

#[test]
fn standing_clump_slides_or_tips_as_its_support_says() {
    let probe = deck(&setup(0.4, 0.0), &[Placed::at(vec3(0.0, 0.0, 0.01), Vec3::z())]);
    let (rho, h) = end_support(&probe);
    let tip = (rho / h).atan().to_degrees();
    println!("end support: rho {rho:.4e} m, H {h:.4e} m, tipping angle {tip:.2}° (ideal cylinder 26.57°)");
    // The geometry of Table 1's clump, stated in the module doc.
    assert!((tip - 19.07).abs() < 0.05, "tipping angle {tip}°");
    let upright = Placed::turned(vec3(0.0, 0.0, 0.01), standing(&probe));

    // Sliding on its end face needs a friction angle below the tipping angle: mu = 0.2 (11.3°).
    let mu = 0.2;
    let (_, moved, _) = slide(&setup(mu, 8.0), upright, 0.05, 0.1);
    println!("standing, mu 0.2, 8°: moved {moved:.2e} m in 0.1 s");
    assert!(moved < 1e-9, "crept {moved} m at 8°");
    let th = 15f64.to_radians();
    let (a, _, run) = slide(&setup(mu, 15.0), upright, 0.01, 0.04);
    let a_ref = G * (th.sin() - mu * th.cos());
    let axis = run.world.bodies.orientation[0] * Vec3::z();
    println!("standing, mu 0.2, 15°: a = {a:.4} m/s², closed form {a_ref:.4}, axis {axis:?}");
    assert!((a - a_ref).abs() < 0.02 * a_ref, "a = {a}, closed form {a_ref}");
    assert!(axis.z > 0.999, "it slid upright");

    // With mu = 0.8 (38.7°) it cannot slide: it stands 1° below the tipping angle, tips 1° above.
    // Without rolling friction: EDEM type A's torque mu_r F_n |arm| (arm from the clump's centre
    // to the contact, 1.08 mm here) would add mu_r |arm| to rho and raise the angle to about
    // 21.7°, and its low-speed ramp would slow the start of the fall to seconds.
    for (deg, tips) in [(tip - 1.0, false), (tip + 1.0, true)] {
        let mut run = placed(&Setup { rolling_friction: 0.0, ..setup(0.8, deg) }, upright);
        run_for(&mut run, 0.1);
        let axis = run.world.bodies.orientation[0] * Vec3::z();
        let lean = axis.z.acos().to_degrees();
        println!("standing, mu 0.8, {deg:.2}°: leans {lean:.3}° after 0.1 s");
        if tips {
            assert!(lean > 10.0, "did not tip at {deg}°");
        } else {
            assert!(lean < 0.5, "tipped at {deg}°");
        }
    }
}
