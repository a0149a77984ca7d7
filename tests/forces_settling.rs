//! Terminal settling in still water: the particle's equation of motion, integrated with the
//! library's forces (virtual mass on), reaches the velocity solved directly from the force
//! balance (rho_p - rho_f) V g = (1/2) C_D(Re) rho_f (pi d_v²/4) U², for each drag law.

use erodem::coupling::{
    fluid_forces, BuoyancyMode, DragLaw, FluidSample, ForceModels, GanserK1, LiftModel, ParticleShape, ParticleState,
    VoidageCorrection,
};
use erodem::math::{vec3, Vec3};
use std::f64::consts::PI;

const RHO_F: f64 = 998.2;
const MU: f64 = 1.003e-3;
const RHO_P: f64 = 3000.0;
const G: f64 = 9.81;
/// The brief's tolerance; the ODE integrated to steady state is measured far closer (below).
const TOL: f64 = 0.005;

fn models(law: DragLaw) -> ForceModels {
    ForceModels {
        drag: law,
        voidage: VoidageCorrection::DiFelice, // alpha_f = 1: the factor is exactly 1
        lift: LiftModel::RubinowKeller,       // no spin, no vorticity: zero, but exercised
        virtual_mass: true,
        c_vm: 0.5,
        pressure_gradient: true,
        gravity: true,
        buoyancy: BuoyancyMode::Explicit,
        g: vec3(0.0, 0.0, -G),
    }
}

/// Terminal velocity (m/s, > 0 downward) from the force balance, by bisection on
/// C_D(Re) Re² = (4/3) rho_f (rho_p - rho_f) g d_v³ / mu², i.e. on (C_D Re) Re.
fn terminal_by_balance(law: DragLaw, d_v: f64, phi: f64, dn_over_dv: Option<f64>) -> f64 {
    let target = 4.0 / 3.0 * RHO_F * (RHO_P - RHO_F) * G * d_v.powi(3) / (MU * MU);
    let f = |re: f64| law.cd_re(re, phi, dn_over_dv).unwrap() * re - target;
    let (mut lo, mut hi) = (1e-6, 1e5);
    assert!(f(lo) < 0.0 && f(hi) > 0.0);
    for _ in 0..200 {
        let mid = (lo * hi).sqrt();
        if f(mid) > 0.0 {
            hi = mid
        } else {
            lo = mid
        }
    }
    lo * MU / (RHO_F * d_v)
}

/// Releases the particle at rest and integrates (m + m_a) dv/dt = total with RK4 until the
/// acceleration is below 1e-10 g; returns the settling speed (m/s) and the time taken (s).
fn terminal_by_ode(m: &ForceModels, shape: &ParticleShape) -> (f64, f64) {
    let fluid = FluidSample::still(RHO_F, MU);
    let mass = RHO_P * shape.volume;
    let accel = |v: Vec3| {
        let state = ParticleState { mass, velocity: v, angular_velocity: Vec3::zeros() };
        let f = fluid_forces(m, &fluid, shape, &state).unwrap();
        f.total / (mass + f.added_mass)
    };
    let dt = 1e-3;
    let (mut v, mut t) = (Vec3::zeros(), 0.0);
    while t < 20.0 {
        let k1 = accel(v);
        let k2 = accel(v + 0.5 * dt * k1);
        let k3 = accel(v + 0.5 * dt * k2);
        let k4 = accel(v + dt * k3);
        v += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        t += dt;
        if accel(v).norm() < 1e-10 * G {
            break;
        }
    }
    assert!(v.x.abs() < 1e-15 && v.y.abs() < 1e-15, "settles straight down: {v:?}");
    (-v.z, t)
}

#[test]
fn one_mm_sphere_settles_at_the_velocity_of_each_law() {
    let shape = ParticleShape::sphere(1e-3);
    for law in [DragLaw::SchillerNaumann, DragLaw::DiFelice, DragLaw::HaiderLevenspiel, DragLaw::Ganser(GanserK1::Isometric)] {
        let expected = terminal_by_balance(law, 1e-3, 1.0, None);
        let (got, t) = terminal_by_ode(&models(law), &shape);
        let err = (got - expected).abs() / expected;
        eprintln!("{law:>16}: ODE {got:.6} m/s, balance {expected:.6} m/s, rel. diff {err:.1e}, steady after {t:.2} s");
        assert!(err < TOL, "{law}: {got} vs {expected}");
    }
}

#[test]
fn cylinder_settles_faster_end_on_than_broadside_under_oriented_ganser() {
    // Ideal 1 mm cylinder, Ar = 2 (PHYSICS.md: phi = 0.832). Projected area normal to the
    // fall: end-on pi d²/4 (d_n = d), broadside d L (d_n = sqrt(4 d L/pi)).
    let (d, l) = (1e-3, 2e-3);
    let volume = PI * d * d * l / 4.0;
    let d_v = (1.5 * d * d * l).powf(1.0 / 3.0);
    assert!((PI * d_v.powi(3) / 6.0 - volume).abs() < 1e-12 * volume);
    let phi = 0.832;
    let law = DragLaw::Ganser(GanserK1::ProjectedArea);
    let mut speeds = vec![];
    for (name, d_n) in [("end-on", d), ("broadside", (4.0 * d * l / PI).sqrt())] {
        let shape = ParticleShape { d_v, phi, volume, d_n: Some(d_n), ideal: None };
        let expected = terminal_by_balance(law, d_v, phi, Some(d_n / d_v));
        let (got, _) = terminal_by_ode(&models(law), &shape);
        let err = (got - expected).abs() / expected;
        eprintln!("{name:>9}: d_n/d_v = {:.3}, ODE {got:.6} m/s, balance {expected:.6} m/s, rel. diff {err:.1e}", d_n / d_v);
        assert!(err < TOL, "{name}: {got} vs {expected}");
        speeds.push(got);
    }
    // A larger projected area gives a smaller K1, hence more drag: broadside falls slower.
    assert!(speeds[1] < speeds[0], "broadside {} must be slower than end-on {}", speeds[1], speeds[0]);
}
