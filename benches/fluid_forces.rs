//! Cost of the per-particle fluid forces, for each drag law: prints ns per particle, for
//! `fluid_forces` (models and shape checked, drag-law shape constants evaluated at every call)
//! and for `ShapeForces::forces` (prepared once per shape), and Ganser `projectedArea` through
//! `ShapeForces::forces_oriented` (d_n of the ideal cylinder at each body's orientation, as the
//! DEM fluid hooks call it).
//! Run with `cargo bench --bench fluid_forces`. Inputs are from a seeded generator; alpha_f in
//! [0.945, 0.995], so the voidage power is not the trivial alpha_f = 1.

use std::hint::black_box;
use std::time::Instant;

use erodem::coupling::{fluid_forces, DragLaw, FluidSample, ForceModels, GanserK1, LiftModel, ParticleShape, ParticleState, ShapeForces};
use erodem::math::{vec3, Quat, Vec3};
use erodem::particles::IdealShape;

/// A small linear congruential generator: reproducible inputs without a dependency.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

fn main() {
    let n = 200_000;
    let mut rng = Lcg(42);
    let inputs: Vec<(FluidSample, ParticleState)> = (0..n)
        .map(|_| {
            let fluid = FluidSample {
                u: vec3(5.0 + rng.next(), rng.next(), rng.next()),
                grad_p: vec3(rng.next(), rng.next(), rng.next()) * 1e3,
                curl_u: vec3(rng.next(), rng.next(), rng.next()) * 100.0,
                du_dt: vec3(rng.next(), rng.next(), rng.next()),
                alpha_f: 0.97 + 0.05 * rng.next(),
                rho: 998.2,
                mu: 1.003e-3,
            };
            let state = ParticleState {
                mass: 4.7e-6,
                velocity: vec3(5.0 + rng.next(), rng.next(), rng.next()),
                angular_velocity: vec3(rng.next(), rng.next(), rng.next()) * 500.0,
            };
            (fluid, state)
        })
        .collect();
    let shape = ParticleShape { d_v: 1.442e-3, phi: 0.832, volume: 1.571e-9, d_n: Some(1.2e-3), ideal: None };
    let laws = [
        DragLaw::SchillerNaumann,
        DragLaw::DiFelice,
        DragLaw::HaiderLevenspiel,
        DragLaw::Ganser(GanserK1::Isometric),
        DragLaw::Ganser(GanserK1::ProjectedArea),
    ];
    println!("fluid_forces, {n} particles, all forces on (lift Rubinow-Keller unless stated); ns/particle: fluid_forces, ShapeForces::forces");
    for (law, lift) in laws.iter().map(|&l| (l, LiftModel::RubinowKeller)).chain([(DragLaw::HaiderLevenspiel, LiftModel::OesterleDinh)]) {
        let models = ForceModels { drag: law, lift, ..ForceModels::default() };
        let prepared = ShapeForces::new(&models, &shape).expect("valid models and shape");
        let time = |f: &dyn Fn(&FluidSample, &ParticleState) -> erodem::math::Vec3| {
            let mut best = f64::INFINITY;
            for _ in 0..5 {
                let start = Instant::now();
                let mut sum = vec3(0.0, 0.0, 0.0);
                for (fluid, state) in &inputs {
                    sum += f(black_box(fluid), black_box(state));
                }
                black_box(sum);
                best = best.min(start.elapsed().as_secs_f64());
            }
            best / n as f64 * 1e9
        };
        let one_shot = time(&|fluid, state| fluid_forces(&models, fluid, &shape, state).map(|f| f.total).unwrap_or_default());
        let shaped = time(&|fluid, state| prepared.forces(fluid, state).map(|f| f.total).unwrap_or_default());
        println!("  {:<40} {one_shot:6.1} {shaped:6.1}", format!("{law:?} + {lift:?}"));
    }
    // d_n from the ideal Ar 2 cylinder at random orientations, per call.
    let cylinder = ParticleShape { d_n: None, ideal: Some(IdealShape::Cylinder { diameter: 1e-3, length: 2e-3 }), ..shape };
    let models = ForceModels { drag: DragLaw::Ganser(GanserK1::ProjectedArea), ..ForceModels::default() };
    let prepared = ShapeForces::new(&models, &cylinder).expect("valid models and shape");
    let orientations: Vec<Quat> = (0..n).map(|_| Quat::from_scaled_axis(vec3(rng.next(), rng.next(), rng.next()) * 6.0)).collect();
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let start = Instant::now();
        let mut sum = Vec3::zeros();
        for ((fluid, state), q) in inputs.iter().zip(&orientations) {
            sum += prepared.forces_oriented(black_box(fluid), black_box(state), black_box(q)).map(|f| f.total).unwrap_or_default();
        }
        black_box(sum);
        best = best.min(start.elapsed().as_secs_f64());
    }
    println!("  {:<40} {:>6} {:6.1}  (ShapeForces::forces_oriented, ideal cylinder)", "Ganser(ProjectedArea) + RubinowKeller", "-", best / n as f64 * 1e9);
}
