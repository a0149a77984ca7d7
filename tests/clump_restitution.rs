//! Clump impacts against rigid-body mechanics (issue 15 §1): an Ar 2 clump (Table 1's 143
//! spheres) dropped at 1 m/s on a steel floor, and thrown at another at rest, side-on, end-on and
//! on a single edge, with the case's input restitution 0.5 and no friction (so the impulse is
//! normal and the closed forms are exact).
//!
//! References, none of them the program's output:
//! - the single sphere's Newton restitution for the same input: an RK4 integration of the damped
//!   Hertz contact's own ODE with erodem's contact-end rule (`common::hertz::damped_hertz_ode`),
//!   0.5502 for input 0.5 whatever E*, R*, m and speed;
//! - rigid-body impact mechanics (Stronge 2000, Impact Mechanics, §3.1): a frictionless impact
//!   at point p with normal n and Newton restitution e gives the impulse J = (1 + e) m_eff
//!   (-v_p·n), with 1/m_eff = 1/m + (r×n)·I⁻¹(r×n) (plus the other body's), so that
//!   Δv = J n/m and Δω = I⁻¹(r × J n);
//! - n equal Hertz contacts in parallel (an end-on landing: the end layer's spheres all touch at
//!   once) are one Hertz contact of n E*: t_c = 2.8682 (m²/(R (n E*)² v0))^(1/5) (Johnson 1985,
//!   §11.4, with the exact constant).
//!
//! The tolerance: the contact point's restitution within 10 % of the single sphere's.
//! Measured with `clumpDamping group` (the default), against the sphere's 0.5503: wall side-on
//! 0.5517, end-on 0.5502, single edge at 30° and 60° tilt 0.556 and 0.579 (the arm turns during
//! the contact); clump on clump side-on 0.550, end-on 0.528, edge 0.566. With the paper's
//! `perSphere` the wall landings fall to 0.348 side-on and 0.151 end-on, as the damping ratio
//! grows with the square root of the number of touching spheres (Kodam et al. 2010), and an edge
//! at 60° to 0.489 (damped with the clump's mass, not the point's effective mass).

mod clump_sim;
mod common;
use clump_sim::*;
use common::hertz::damped_hertz_ode;
use erodem::contact::material::effective_youngs_modulus;
use erodem::contact::Material;
use erodem::dem::DemRun;
use erodem::math::{vec3, Mat3, Vec3};

const V0: f64 = 1.0;
const PARTICLE: Material = Material { shear_modulus: 1e8, poissons_ratio: 0.25, density: 3000.0 };
const STEEL: Material = Material { shear_modulus: 2.5e10, poissons_ratio: 0.32, density: 7800.0 };

/// The reference restitution: the damped Hertz ODE for input 0.5 (E*, R*, m do not change it).
fn sphere_restitution() -> f64 {
    let e_star = effective_youngs_modulus(&PARTICLE, &STEEL);
    damped_hertz_ode(0.5, e_star, 5e-4, 1.57e-6, V0, 20_000).0
}

/// `body` moved so that its lowest sub-sphere is 1 µm above the floor, falling at V0 (impact
/// in 1 µs).
fn wall_drop(setup: &Setup, body: Placed) -> (DemRun, Impact) {
    let probe = deck(setup, &[body]);
    let mut placed = body.moving(vec3(0.0, 0.0, -V0));
    placed.position.z += 1e-6 - lowest(&probe, 0, &state(&probe, 0));
    let mut run = deck(setup, &[placed]);
    let imp = impact(&mut run, 100_000);
    (run, imp)
}

/// The first deck of `setup`, for its template.
fn probe(setup: &Setup) -> DemRun {
    deck(setup, &[Placed::at(vec3(0.0, 0.0, 0.01), Vec3::z())])
}

/// `axis` at 1 cm height.
fn high(axis: Vec3) -> Placed {
    Placed::at(vec3(0.0, 0.0, 0.01), axis)
}

/// Newton restitution of the material point at `p` (taken in the first contact state) along +z.
fn point_restitution(imp: &Impact, p: &Vec3) -> f64 {
    let (s0, s1, sf) = (&imp.before[0], &imp.after[0], &imp.first[0]);
    let v_in = point_velocity(s0, &carried(sf, s0, p)).z;
    let v_out = point_velocity(s1, &carried(sf, s1, p)).z;
    -v_out / v_in
}

/// No kinetic energy created: neither after the impact nor at any step of it (part of it is
/// stored in the springs meanwhile).
fn no_energy_created(imp: &Impact) -> bool {
    imp.ke_after <= imp.ke_before && imp.ke_max <= imp.ke_before
}

fn mean(points: &[Vec3]) -> Vec3 {
    points.iter().sum::<Vec3>() / points.len() as f64
}

#[test]
fn single_sphere_reference_is_the_damped_hertz_ode() {
    // The harness's sphere against the independent ODE: the engine's velocity Verlet at 1e-7 s
    // (about 290 steps per contact) against RK4 at 20,000: 0.5 %.
    let e_ode = sphere_restitution();
    let (_, imp) = wall_drop(&Setup::frictionless(1.0), high(Vec3::z()));
    let e = imp.after[0].v.z / V0;
    println!("sphere: e = {e:.5}, ODE {e_ode:.5}");
    assert!((e - e_ode).abs() < 5e-3 * e_ode, "sphere e {e} against the ODE's {e_ode}");
    assert!((e_ode - 0.5502).abs() < 1e-3, "ODE e {e_ode}");
}

#[test]
fn wall_landings_rebound_like_a_sphere() {
    let e_ref = sphere_restitution();
    for (name, axis) in [("side-on", Vec3::x()), ("end-on", Vec3::z())] {
        let (_, g) = wall_drop(&Setup::frictionless(2.0), high(axis));
        let (_, p) = wall_drop(&Setup { damping: "perSphere", ..Setup::frictionless(2.0) }, high(axis));
        // The point under the centre (a flat landing has no single contact point).
        let foot = |imp: &Impact| vec3(imp.first[0].x.x, imp.first[0].x.y, 0.0);
        let (eg, ep) = (point_restitution(&g, &foot(&g)), point_restitution(&p, &foot(&p)));
        println!("{name}: group e = {eg:.4} ({} sub-sphere contacts), perSphere e = {ep:.4}; sphere {e_ref:.4}", g.max_contacts);
        assert!((eg - e_ref).abs() < 0.1 * e_ref, "{name}: group e {eg} against the sphere's {e_ref}");
        assert!(no_energy_created(&g) && no_energy_created(&p), "{name}: energy created");
        // The paper's model loses the restitution with the sphere count (Kodam et al. 2010):
        // more than 30 % below the sphere's here.
        assert!(ep < 0.7 * e_ref, "{name}: perSphere e {ep}");
        assert!(g.max_contacts >= 4, "{name}: a flat landing touches with several spheres ({})", g.max_contacts);
    }
}

/// The edge impact's closed form: Δv and Δω of a frictionless impulse at the first contact
/// point with Newton restitution `e`, against the measured ones: the error of Δv relative to
/// the closed form's |Δv|, that of Δω as the velocity it gives at the arm |r|, relative to |Δv|.
fn edge_errors(run: &DemRun, imp: &Impact, e: f64) -> (f64, f64, f64) {
    let p = mean(&imp.first_wall_points);
    let s0 = &imp.before[0];
    let p0 = carried(&imp.first[0], s0, &p);
    let m = run.world.bodies.inertia[0].mass;
    let ii = inverse_inertia(run, 0, s0);
    let (_, j) = frictionless_impulse([1.0 / m, 0.0], [ii, Mat3::zeros()], s0, None, &p0, &Vec3::z(), e);
    let dv = Vec3::z() * (j / m);
    let dw = ii * (p0 - s0.x).cross(&(Vec3::z() * j));
    let s1 = &imp.after[0];
    let ev = (s1.v - s0.v - dv).norm() / dv.norm();
    let ew = (s1.w - s0.w - dw).norm() * (p0 - s0.x).norm() / dv.norm();
    (point_restitution(imp, &p), ev, ew)
}

#[test]
fn single_edge_wall_impact_follows_rigid_body_mechanics() {
    let e_ref = sphere_restitution();
    let setup = Setup::frictionless(2.0);
    for deg in [30.0, 60.0] {
        // Tilted about y, turned so that one rim sphere of the lower end is the lowest point.
        let body = Placed::turned(vec3(0.0, 0.0, 0.01), edge_orientation(&probe(&setup), f64::to_radians(deg), -1.0));
        let (run, g) = wall_drop(&setup, body);
        let (eg, ev, ew) = edge_errors(&run, &g, e_ref);
        let (run_p, p) = wall_drop(&Setup { damping: "perSphere", ..setup }, body);
        let (ep, _, _) = edge_errors(&run_p, &p, e_ref);
        println!("edge {deg}°: group e = {eg:.4}, Δv off by {ev:.3}, Δω off by {ew:.3} ({} contacts); perSphere e = {ep:.4}", g.max_contacts);
        assert_eq!(g.first_wall_points.len(), 1, "a single edge sphere touches first");
        assert!((eg - e_ref).abs() < 0.1 * e_ref, "{deg}°: group e {eg} against {e_ref}");
        // The whole post-impact state from the closed form with the sphere's restitution.
        assert!(ev < 0.1 && ew < 0.1, "{deg}°: Δv {ev}, Δω {ew} off the closed form");
        assert!(no_energy_created(&g) && no_energy_created(&p), "{deg}°: energy created");
    }
}

/// Body 0 thrown at V0 along +x at body 1 at rest (both high above the floor).
fn pair_impact(setup: &Setup, body0: Placed, body1: Placed) -> (DemRun, Impact) {
    let z = 0.02;
    let at = |b: Placed, x: Vec3| Placed { position: x, ..b };
    // Place body 1 far, then bring it to 1 µm from body 0 along x by the spheres' own extent.
    let probe = deck(setup, &[at(body0, vec3(0.0, 0.0, z)), at(body1, vec3(0.01, 0.0, z))]);
    let (s0, s1) = (state(&probe, 0), state(&probe, 1));
    let front = spheres(&probe, 0, &s0).iter().map(|(x, r)| x.x + r).fold(f64::NEG_INFINITY, f64::max);
    // The smallest shift that brings a sphere of body 1 to touch one of body 0 moving along x.
    let mut shift = f64::INFINITY;
    for (y, q) in spheres(&probe, 1, &s1) {
        for (x, r) in spheres(&probe, 0, &s0) {
            let (dy, dz) = (y.y - x.y, y.z - x.z);
            let s2 = (r + q).powi(2) - dy * dy - dz * dz;
            if s2 > 0.0 {
                shift = shift.min(y.x - x.x - s2.sqrt());
            }
        }
    }
    assert!(shift.is_finite() && front.is_finite());
    let x1 = vec3(0.01, 0.0, z) - Vec3::x() * (shift - 1e-6);
    let mut run = deck(setup, &[at(body0, vec3(0.0, 0.0, z)).moving(Vec3::x() * V0), at(body1, x1)]);
    let imp = impact(&mut run, 100_000);
    (run, imp)
}

/// Newton restitution and closed-form errors of a pair impact, at the first contact point.
fn pair_errors(run: &DemRun, imp: &Impact, e: f64) -> (f64, f64, f64) {
    let contacts = pair_contacts(run, 0, &imp.first[0], 1, &imp.first[1]);
    assert!(!contacts.is_empty());
    let p = mean(&contacts.iter().map(|c| c.0).collect::<Vec<_>>());
    let n = mean(&contacts.iter().map(|c| c.1).collect::<Vec<_>>()).normalize();
    let (b0, b1) = (&imp.before[0], &imp.before[1]);
    let (a0, a1) = (&imp.after[0], &imp.after[1]);
    let vrel = |s0: &State, s1: &State, f: &[State]| point_velocity(s0, &carried(&f[0], s0, &p)) - point_velocity(s1, &carried(&f[1], s1, &p));
    let e_meas = -vrel(a0, a1, &imp.first).dot(&n) / vrel(b0, b1, &imp.first).dot(&n);
    let m = run.world.bodies.inertia[0].mass;
    let (i0, i1) = (inverse_inertia(run, 0, b0), inverse_inertia(run, 1, b1));
    let (_, j) = frictionless_impulse([1.0 / m, 1.0 / m], [i0, i1], b0, Some(b1), &p, &n, e);
    // Body 1 (at rest before): Δv = -J n/m, Δω = I⁻¹ (r × -J n).
    let dv = -n * (j / m);
    let dw = i1 * (p - b1.x).cross(&(-n * j));
    let ev = (a1.v - b1.v - dv).norm() / dv.norm();
    let ew = (a1.w - b1.w - dw).norm() * (p - b1.x).norm() / dv.norm();
    (e_meas, ev, ew)
}

#[test]
fn clump_clump_impacts_rebound_like_spheres() {
    let e_ref = sphere_restitution();
    let setup = Setup::frictionless(2.0);
    // Body 0 tilted 45° about y, turned so that one rim sphere of its upper end leads along +x;
    // body 1 the same turned 180° about z: the two rim spheres meet head-on.
    let q0 = edge_orientation(&probe(&setup), std::f64::consts::FRAC_PI_4, 1.0);
    let q1 = erodem::math::Quat::from_axis_angle(&Vec3::z_axis(), std::f64::consts::PI) * q0;
    let cases = [
        // Parallel axes along y, hit broadside.
        ("side-on", high(Vec3::y()), high(Vec3::y())),
        // Coaxial along x, end face on end face.
        ("end-on", high(Vec3::x()), high(Vec3::x())),
        ("edge", Placed::turned(Vec3::zeros(), q0), Placed::turned(Vec3::zeros(), q1)),
    ];
    for (name, b0, b1) in cases {
        let (run, g) = pair_impact(&setup, b0, b1);
        let (eg, ev, ew) = pair_errors(&run, &g, e_ref);
        let (run_p, p) = pair_impact(&Setup { damping: "perSphere", ..setup }, b0, b1);
        let (ep, _, _) = pair_errors(&run_p, &p, e_ref);
        println!("{name}: group e = {eg:.4} (Δv off {ev:.3}, Δω off {ew:.3}, {} contacts), perSphere e = {ep:.4}; sphere {e_ref:.4}", g.max_contacts);
        assert!((eg - e_ref).abs() < 0.1 * e_ref, "{name}: group e {eg} against {e_ref}");
        assert!(no_energy_created(&g) && no_energy_created(&p), "{name}: energy created");
        if name == "edge" {
            // One sphere pair: the whole post-impact state from the closed form.
            assert_eq!(g.max_contacts, 1);
            assert!(ev < 0.1 && ew < 0.1, "{name}: Δv {ev}, Δω {ew} off the closed form");
        }
    }
}

#[test]
fn end_on_landing_is_n_hertz_contacts_in_parallel() {
    // Undamped (e = 1), so the closed forms are exact: the end layer's n spheres touch at once
    // with equal overlaps, one Hertz contact of stiffness n (4/3) E* sqrt(r) with the clump's
    // mass. dt = 2e-8 s: about 870 steps per contact, so the time is resolved to 0.12 %.
    let setup = Setup { restitution: 1.0, dt: 2e-8, ..Setup::frictionless(2.0) };
    let p = probe(&setup);
    let t = &p.world.templates[0].clump;
    let zmin = t.centres.iter().map(|c| c.z).fold(f64::INFINITY, f64::min);
    // The template's principal axes tilt the end layer by about 6e-5 rad: its spheres' heights
    // spread over 30 nm, 0.5 % of the peak overlap (5.6 µm), the next layer 243 µm above.
    let n = t.centres.iter().filter(|c| (c.z - zmin).abs() < 1e-7).count();
    let r = t.radii[0];
    let m = p.world.bodies.inertia[0].mass;
    let (run, imp) = wall_drop(&setup, high(Vec3::z()));
    let e_star = effective_youngs_modulus(&PARTICLE, &STEEL);
    let tc = |k: f64| 2.8682 * (m * m / (r * (k * e_star).powi(2) * V0)).powf(0.2);
    println!("end-on, e = 1: {} contacts (end layer {n}), t_c = {:.5e} s, closed form {:.5e} (one sphere's {:.5e}), v_out {:.6}", imp.max_contacts, imp.contact_time, tc(n as f64), tc(1.0), imp.after[0].v.z);
    assert_eq!(imp.max_contacts, n, "every sphere of the end layer touches");
    // 2.8682 is the closed form's constant to 4 digits, the step adds at most 2 dt (0.25 %), and
    // the 30 nm spread of the heights shortens the contact of the last spheres: 1 %.
    assert!((imp.contact_time - tc(n as f64)).abs() < 1e-2 * tc(n as f64));
    // Undamped: elastic to the integrator's error.
    assert!((imp.after[0].v.z / V0 - 1.0).abs() < 1e-3);
    // The tilt of 6e-5 rad makes the impulse slightly off-centre: the rim's speed from the spin
    // stays below 1 % of the impact speed.
    let w = run.world.bodies.angular_velocity_world(0).norm();
    println!("spin after: {w:.3e} rad/s");
    assert!(w * 0.5e-3 < 1e-2 * V0, "spin {w} rad/s");
}
