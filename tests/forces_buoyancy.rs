//! Buoyancy is counted once: a neutrally buoyant particle in a hydrostatic field stays at rest
//! in both buoyancy modes, and the wrong combination (explicit buoyancy with a grad p that
//! holds the hydrostatic part) is seen to push it up.

use erodem::coupling::{
    fluid_forces, BuoyancyMode, CouplingError, DragLaw, FluidSample, ForceModels, ParticleShape, ParticleState,
};
use erodem::math::{vec3, Vec3};

const RHO: f64 = 998.2;
const MU: f64 = 1.003e-3;

fn models(buoyancy: BuoyancyMode) -> ForceModels {
    ForceModels { drag: DragLaw::HaiderLevenspiel, buoyancy, ..ForceModels::default() }
}

/// Velocity and displacement (m/s, m) after 1 s from rest, explicit Euler with dt = 1 ms.
fn run(m: &ForceModels, grad_p: Vec3) -> (Vec3, Vec3) {
    let shape = ParticleShape { d_v: 1.442e-3, phi: 0.832, volume: std::f64::consts::PI * 1.442e-3f64.powi(3) / 6.0, d_n: None, ideal: None };
    let mass = RHO * shape.volume; // neutrally buoyant
    let fluid = FluidSample { grad_p, ..FluidSample::still(RHO, MU) };
    let (mut v, mut x) = (Vec3::zeros(), Vec3::zeros());
    for _ in 0..1000 {
        let state = ParticleState { mass, velocity: v, angular_velocity: Vec3::zeros() };
        let f = fluid_forces(m, &fluid, &shape, &state).unwrap();
        v += 1e-3 * f.total / (mass + f.added_mass);
        x += 1e-3 * v;
    }
    (v, x)
}

#[test]
fn neutrally_buoyant_particle_stays_at_rest_in_both_modes() {
    let g = ForceModels::default().g;
    // Hydrostatic field p = p0 + rho g.x: grad p = rho g (Pa/m).
    let hydrostatic = RHO * g;
    // Mode inPressureGradient: grad p holds rho g, buoyancy comes from -V grad p.
    let (v, x) = run(&models(BuoyancyMode::InPressureGradient), hydrostatic);
    // Round-off only: m g and V grad p are the same product rounded in a different order.
    assert!(v.norm() < 1e-12 && x.norm() < 1e-12, "inPressureGradient: v = {v:?}, x = {x:?}");
    // Mode explicit: grad p without the hydrostatic part (p_rgh, or a solver without gravity).
    let (v, x) = run(&models(BuoyancyMode::Explicit), Vec3::zeros());
    assert!(v.norm() < 1e-12 && x.norm() < 1e-12, "explicit: v = {v:?}, x = {x:?}");
    // Counted twice (explicit buoyancy and the hydrostatic grad p): the particle rises.
    let (v, _) = run(&models(BuoyancyMode::Explicit), hydrostatic);
    assert!(v.z > 1e-3, "double buoyancy lifts the particle: {v:?}");
    // Counted never (inPressureGradient with a grad p that lacks it): the particle sinks.
    let (v, _) = run(&models(BuoyancyMode::InPressureGradient), Vec3::zeros());
    assert!(v.z < -1e-3, "missing buoyancy sinks the particle: {v:?}");
}

#[test]
fn each_force_is_what_its_formula_says() {
    // One sample with everything on: each term of the breakdown against its formula.
    let m = ForceModels { drag: DragLaw::SchillerNaumann, ..ForceModels::default() };
    let shape = ParticleShape::sphere(1e-3);
    let mass = 3000.0 * shape.volume;
    let fluid = FluidSample {
        u: vec3(0.3, 0.0, 0.1),
        grad_p: FluidSample::kinematic_grad_p(vec3(-2.0, 0.5, 1.0), RHO), // OpenFOAM's kinematic p
        curl_u: vec3(0.0, 4.0, 0.0),
        du_dt: vec3(1.0, -0.5, 0.0),
        alpha_f: 0.97,
        rho: RHO,
        mu: MU,
    };
    let state = ParticleState { mass, velocity: vec3(0.1, 0.05, 0.0), angular_velocity: vec3(10.0, 0.0, 3.0) };
    let f = fluid_forces(&m, &fluid, &shape, &state).unwrap();
    let v = shape.volume;
    assert!((f.pressure - (-v * RHO * vec3(-2.0, 0.5, 1.0))).norm() < 1e-15);
    assert!((f.virtual_mass - 0.5 * RHO * v * fluid.du_dt).norm() < 1e-15);
    assert!((f.added_mass - 0.5 * RHO * v).abs() < 1e-18);
    assert!((f.buoyancy - (-RHO * v * m.g)).norm() < 1e-15);
    assert!((f.gravity - mass * m.g).norm() < 1e-15);
    let w = fluid.u - state.velocity;
    let omega = 0.5 * fluid.curl_u - state.angular_velocity;
    assert!((f.lift - std::f64::consts::PI / 8.0 * 1e-9 * RHO * omega.cross(&w)).norm() < 1e-15);
    assert!((f.drag - f.drag_coefficient * w).norm() < 1e-15 && f.drag.dot(&w) > 0.0);
    let sum = f.drag + f.lift + f.virtual_mass + f.pressure + f.buoyancy + f.gravity;
    assert!((f.total - sum).norm() < 1e-18 && (f.fluid_part() - (sum - f.gravity)).norm() < 1e-18);
    assert!((f.re_p - RHO * 1e-3 * 0.97 * w.norm() / MU).abs() < 1e-12);
}

#[test]
fn bad_inputs_are_errors_not_nan() {
    let shape = ParticleShape::sphere(1e-3);
    let state = ParticleState { mass: 1e-6, velocity: Vec3::zeros(), angular_velocity: Vec3::zeros() };
    let fluid = FluidSample::still(RHO, MU);
    let m = ForceModels::default();
    let bad_fluids = [
        FluidSample { alpha_f: 0.0, ..fluid },
        FluidSample { alpha_f: 1.01, ..fluid },
        FluidSample { mu: 0.0, ..fluid },
        FluidSample { u: vec3(f64::NAN, 0.0, 0.0), ..fluid },
    ];
    for bad in bad_fluids {
        assert!(matches!(fluid_forces(&m, &bad, &shape, &state), Err(CouplingError::OutOfRange { .. })), "{bad:?}");
    }
    assert!(fluid_forces(&m, &fluid, &ParticleShape { phi: 0.0, ..shape }, &state).is_err());
    assert!(fluid_forces(&m, &fluid, &shape, &ParticleState { mass: -1.0, ..state }).is_err());
    let no_pressure = ForceModels { pressure_gradient: false, buoyancy: BuoyancyMode::InPressureGradient, ..m };
    let err = fluid_forces(&no_pressure, &fluid, &shape, &state).unwrap_err();
    assert!(matches!(err, CouplingError::Inconsistent(_)), "{err}");
    let ganser = ForceModels { drag: DragLaw::Ganser(erodem::coupling::GanserK1::ProjectedArea), ..m };
    let no_dn = ParticleShape { d_n: None, ..shape };
    assert_eq!(fluid_forces(&ganser, &fluid, &no_dn, &state).unwrap_err(), CouplingError::MissingProjectedDiameter);
    assert!(BuoyancyMode::from_name("twice").unwrap_err().to_string().contains("explicit, inPressureGradient, none"));
}
