//! Ganser's orientation-dependent K1 (`fluid.forces.ganserK1 projectedArea`, issue 15 §4):
//! d_n is the diameter of the circle with the area of the ideal shape projected along the slip
//! velocity, at the body's current orientation. References, written out here by hand:
//! - the ideal cylinder (diameter d, length L, axis a, slip s, cos t = |a·s|) projects
//!   A = (pi d²/4)|cos t| + d L |sin t|, d_n = sqrt(4A/pi): end-on (0°) d_n = d, broadside (90°)
//!   d_n = sqrt(4 d L/pi), and at 45° A = (pi d²/4 + d L)/sqrt(2);
//! - a sphere projects pi d²/4 whatever the direction: d_n = d = d_v, so K1 = 3/(1 + 2) = 1, the
//!   isometric form;
//! - Ganser (1993): C_D = K2 [24/(Re K1 K2)(1 + 0.1118 (Re K1 K2)^0.6567) + 0.4305/(1 + 3305/(Re K1 K2))],
//!   K1 = 3/(d_n/d_v + 2 phi^-0.5), K2 = 10^(1.8148 (-log10 phi)^0.5743), F = (1/2) C_D rho (pi d_v²/4) |w| w.

use std::f64::consts::PI;

use erodem::coupling::{DragLaw, FluidSample, ForceModels, GanserK1, ParticleShape, ParticleState, ShapeForces};
use erodem::dem::{build_world_from_mesh, DemConfig};
use erodem::foam::parse_dictionary;
use erodem::math::{vec3, Quat, Vec3};
use erodem::mesh::block::box_mesh;
use erodem::mesh::Mesh;
use erodem::particles::IdealShape;

const D: f64 = 1e-3;
const L: f64 = 2e-3;
const RHO: f64 = 998.2;
const MU: f64 = 1.003e-3;

/// The ideal Ar 2 cylinder as the fluid forces see it: d_v = (1.5 d² L)^(1/3), and
/// phi = pi d_v² / (pi d L + pi d²/2), both by hand.
fn cylinder_shape() -> ParticleShape {
    let d_v = (1.5 * D * D * L).cbrt();
    let phi = PI * d_v * d_v / (PI * D * L + 0.5 * PI * D * D);
    ParticleShape { d_v, phi, volume: PI * D * D * L / 4.0, d_n: None, ideal: Some(IdealShape::Cylinder { diameter: D, length: L }) }
}

/// The closed form of the cylinder's d_n at angle `t` (rad) between axis and slip.
fn cylinder_dn(t: f64) -> f64 {
    let area = PI * D * D / 4.0 * t.cos().abs() + D * L * t.sin().abs();
    (4.0 * area / PI).sqrt()
}

/// Ganser's drag force (N) written out from the paper's formulas (module doc).
fn ganser_force(d_v: f64, phi: f64, d_n: f64, w: Vec3) -> Vec3 {
    let re = RHO * d_v * w.norm() / MU;
    let k1 = 3.0 / (d_n / d_v + 2.0 / phi.sqrt());
    let k2 = 10f64.powf(1.8148 * (-phi.log10()).powf(0.5743));
    let r = re * k1 * k2;
    let cd = k2 * (24.0 / r * (1.0 + 0.1118 * r.powf(0.6567)) + 0.4305 / (1.0 + 3305.0 / r));
    0.5 * cd * RHO * PI * d_v * d_v / 4.0 * w.norm() * w
}

/// A body axis that is no coordinate axis, the orientation taking body z onto it, and a unit
/// vector normal to it.
fn tilted() -> (Vec3, Quat, Vec3) {
    let a = vec3(1.0, 2.0, 2.0) / 3.0;
    let q = Quat::rotation_between(&Vec3::z(), &a).unwrap();
    let b = a.cross(&Vec3::x()).normalize();
    (a, q, b)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// d_n of the ideal cylinder at 0°, 45° and 90° between axis and slip against the closed form
/// (round-off: 1e-13), for slips pointing either way along the axis.
#[test]
fn cylinder_projected_diameter_matches_the_closed_form() {
    let shape = cylinder_shape();
    let (a, q, b) = tilted();
    // 45° written out on its own: A = (pi d²/4 + d L)/sqrt(2).
    let dn45 = (4.0 * (PI * D * D / 4.0 + D * L) / 2f64.sqrt() / PI).sqrt();
    assert!(rel(cylinder_dn(PI / 4.0), dn45) < 1e-15);
    for (deg, expected) in [(0.0, D), (45.0, dn45), (90.0, (4.0 * D * L / PI).sqrt())] {
        let t = f64::to_radians(deg);
        for sign in [1.0, -1.0] {
            let w = 0.37 * sign * (t.cos() * a + t.sin() * b);
            let got = shape.projected_diameter(&q, &w).unwrap();
            assert!(rel(got, expected) < 1e-13, "{deg}°: d_n {got:e} vs {expected:e}");
        }
    }
    // At zero slip the orientation average A = S/4 (Cauchy), S = pi d L + pi d²/2.
    let s = PI * D * L + 0.5 * PI * D * D;
    assert!(rel(shape.projected_diameter(&q, &Vec3::zeros()).unwrap(), (s / PI).sqrt()) < 1e-13);
}

/// A sphere: d_n = d in every direction, and the projectedArea drag equals the isometric one
/// (K1 = 1 either way; 1e-14 for the different order of operations).
#[test]
fn sphere_gives_the_isometric_form() {
    let sphere = ParticleShape::sphere(D);
    let (_, q, _) = tilted();
    for w in [vec3(0.3, 0.0, 0.0), vec3(-0.1, 0.2, 0.05), vec3(0.0, 0.0, -2.0)] {
        assert!(rel(sphere.projected_diameter(&q, &w).unwrap(), D) < 1e-15);
    }
    let fluid = FluidSample { u: vec3(0.2, -0.1, 0.3), ..FluidSample::still(RHO, MU) };
    let state = ParticleState { mass: 3000.0 * PI * D * D * D / 6.0, velocity: Vec3::zeros(), angular_velocity: Vec3::zeros() };
    let oriented = ShapeForces::new(&ForceModels::drag_only(DragLaw::Ganser(GanserK1::ProjectedArea)), &sphere).unwrap();
    let isometric = ShapeForces::new(&ForceModels::drag_only(DragLaw::Ganser(GanserK1::Isometric)), &sphere).unwrap();
    let f = oriented.forces_oriented(&fluid, &state, &q).unwrap().drag;
    let g = isometric.forces_oriented(&fluid, &state, &q).unwrap().drag;
    assert!((f - g).norm() <= 1e-14 * g.norm(), "{f} vs {g}");
}

/// The drag on the cylinder through `ShapeForces::forces_oriented` at 0°, 45° and 90° against
/// Ganser's formula with the closed-form d_n (1e-12: the library shares ln Re among its powers,
/// docs/fluid-forces.md "Cost"). End-on the drag is the smallest: d_n = d < d_v gives the
/// largest K1 and so the smallest viscous term 24/(Re K1)(...), which dominates at Re_p ≈ 72.
#[test]
fn cylinder_drag_follows_its_orientation() {
    let shape = cylinder_shape();
    let (a, q, b) = tilted();
    let forces = ShapeForces::new(&ForceModels::drag_only(DragLaw::Ganser(GanserK1::ProjectedArea)), &shape).unwrap();
    let state = ParticleState { mass: 3000.0 * shape.volume, velocity: Vec3::zeros(), angular_velocity: Vec3::zeros() };
    let mut magnitudes = Vec::new();
    for deg in [0.0, 45.0, 90.0] {
        let t = f64::to_radians(deg);
        let w = 0.05 * (t.cos() * a + t.sin() * b);
        let fluid = FluidSample { u: w, ..FluidSample::still(RHO, MU) };
        let got = forces.forces_oriented(&fluid, &state, &q).unwrap().drag;
        let expected = ganser_force(shape.d_v, shape.phi, cylinder_dn(t), w);
        assert!((got - expected).norm() <= 1e-12 * expected.norm(), "{deg}°: {got} vs {expected}");
        magnitudes.push(got.norm());
    }
    assert!(magnitudes[0] < magnitudes[1] && magnitudes[1] < magnitudes[2], "{magnitudes:?}");
    // Without an orientation the cylinder has no d_n: an error, not a guess.
    let fluid = FluidSample { u: vec3(0.1, 0.0, 0.0), ..FluidSample::still(RHO, MU) };
    assert!(forces.forces(&fluid, &state).is_err());
}

/// Through the DEM: a Table 1 Ar 2 clump at rest in a uniform stream with `ganserK1
/// projectedArea` (this failed at the first step before: the cylinder had no d_n) gets, at
/// its given axis, the drag of the closed-form d_n of the ideal cylinder. The clump's own d_v
/// (its union's volume) enters the formula; phi is the ideal cylinder's (docs/particles.md).
#[test]
fn dem_clump_in_a_stream_gets_the_drag_of_its_orientation() {
    let u = vec3(0.05, 0.0, 0.0);
    for (deg, axis) in [(0.0, "(1 0 0)"), (45.0, "(1 1 0)"), (90.0, "(0 0 1)")] {
        let text = format!(
            "timeStep 1e-6; endTime 1; gravity (0 0 0);
             particles {{ shape cylinder; diameter {D}; aspectRatio 2; density 3000; }}
             fluid {{ type uniform; U ({} {} {}); rho {RHO}; mu {MU};
                     forces {{ drag Ganser; ganserK1 projectedArea; voidage off; lift none; virtualMass no; pressureGradient no; buoyancy none; }} }}
             initialParticles ( {{ position (0 0 0); axis {axis}; }} );",
            u.x, u.y, u.z
        );
        let dict = parse_dictionary(text.as_bytes(), std::path::Path::new("demProperties")).unwrap();
        let config = DemConfig::from_dictionary(&dict).unwrap();
        let mesh = Mesh::new(box_mesh(vec3(-5e-3, -5e-3, -5e-3), vec3(5e-3, 5e-3, 5e-3), [2, 2, 2], "wall")).unwrap();
        let mut run = build_world_from_mesh(mesh, &config).unwrap_or_else(|e| panic!("{deg}°: {e}"));
        let d_v = run.world.templates[0].shape.d_v;
        let phi = cylinder_shape().phi;
        let expected = ganser_force(d_v, phi, cylinder_dn(f64::to_radians(deg)), u);
        let got = run.world.bodies.force[0];
        assert!((got - expected).norm() <= 1e-12 * expected.norm(), "{deg}°: {got} vs {expected}");
        // And it steps.
        run.step().unwrap_or_else(|e| panic!("{deg}°: {e}"));
    }
}
