//! The DEM engine (`erodem::dem`) against mechanics with known answers: a clump dropped on a
//! plane comes to rest lying flat, a sphere in a uniform stream relaxes to the fluid velocity
//! with the Stokes/Schiller-Naumann time, Archard wear of a sphere sliding to rolling, a
//! non-finite body removed and counted, and thread-count independence.

use erodem::dem::{build_world_from_mesh, DemConfig, DemRun};
use erodem::foam::parse_dictionary;
use erodem::math::{vec3, Vec3};
use erodem::mesh::block::box_mesh;
use erodem::mesh::Mesh;

fn run_in_box(text: &str, min: Vec3, max: Vec3, n: [usize; 3]) -> DemRun {
    let dict = parse_dictionary(text.as_bytes(), std::path::Path::new("demProperties")).expect("dictionary");
    let config = DemConfig::from_dictionary(&dict).expect("config");
    let mesh = Mesh::new(box_mesh(min, max, n, "wall")).expect("mesh");
    build_world_from_mesh(mesh, &config).expect("world")
}

/// An Ar = 2 clump (Table 1's 143 spheres) dropped tilted at 35° from 1 mm above a plane comes to
/// rest lying flat: a cylinder on a plane is stable only on its side (broadside, lowest centre
/// of mass). Reference: the axis horizontal within 3° (the clump's bumps let it rest slightly
/// off level, the spheres reach 5 % past the cylinder's radius), the kinetic energy below 1e-6
/// of the potential energy of the drop.
#[test]
fn clump_comes_to_rest_lying_flat() {
    let tilt = 35f64.to_radians();
    let text = format!(
        "timeStep 1e-6; endTime 1; gravity (0 0 -9.81);
         particles {{ shape cylinder; diameter 1e-3; aspectRatio 2; density 3000; }}
         initialParticles ( {{ position (0 0 2.5e-3); axis ({} 0 {}); }} );",
        tilt.sin(),
        tilt.cos()
    );
    let mut run = run_in_box(&text, vec3(-5e-3, -5e-3, 0.0), vec3(5e-3, 5e-3, 5e-3), [2, 2, 2]);
    let m = run.world.bodies.inertia[0].mass;
    let e_drop = m * 9.81 * 2.5e-3;
    let mut rest_steps = 0;
    for _ in 0..300_000 {
        run.step().unwrap();
        if run.world.kinetic_energy() < 1e-6 * e_drop {
            rest_steps += 1;
            if rest_steps > 2000 {
                break;
            }
        } else {
            rest_steps = 0;
        }
    }
    let w = &run.world;
    let ke = w.kinetic_energy();
    let axis = w.bodies.orientation[0] * Vec3::z();
    let off_level = axis.z.abs().asin().to_degrees();
    eprintln!("t = {:.4} s, KE/E_drop = {:.2e}, axis {:.4?}, {off_level:.3}° off level, z = {:.4e} m", w.time, ke / e_drop, axis, w.bodies.position[0].z);
    assert!(ke < 1e-6 * e_drop, "not at rest: KE/E = {}", ke / e_drop);
    assert!(off_level < 3.0, "axis {off_level}° off horizontal");
    // Lying on its side: the centre is about one radius (0.5 mm, plus the bumps) above the floor.
    assert!(w.bodies.position[0].z < 0.6e-3, "z = {}", w.bodies.position[0].z);
    assert!(w.stats.particle_wall_collisions >= 1);
}

/// A 1 mm sphere (rho 3000) released at rest in a uniform water stream of 1e-4 m/s
/// (Re <= 0.1): Schiller-Naumann drag alone. Reference: dv/dt = (U - v)/tau with
/// tau = tau_Stokes / (1 + 0.15 Re^0.687), tau_Stokes = rho_p d²/(18 mu) = 0.1662 s; Re falls
/// from 0.1 to 0, so the time to reach 1 - 1/e of U lies between tau_Stokes/1.031 and
/// tau_Stokes (plus the step, 1e-4 s); and the velocity against an RK4 integration of the same
/// equation within 2e-4 of U: velocity Verlet evaluates the velocity-dependent drag with the
/// half-kicked velocity, so v lags the exact solution by about (dt/2) dv/dt, at most
/// dt/(2 tau) U = 3e-4 U here (measured 1.1e-4 U).
#[test]
fn sphere_relaxes_to_a_uniform_stream() {
    let u = 1e-4;
    let text = format!(
        "timeStep 1e-4; endTime 2; gravity (0 0 0);
         particles {{ shape sphere; diameter 1e-3; density 3000; }}
         initialParticles ( {{ position (0.5 0.5 0.5); }} );
         fluid {{ type uniform; U ({u} 0 0); rho 998.2; mu 1.003e-3;
                  forces {{ drag SchillerNaumann; voidage off; lift none; virtualMass off; pressureGradient off; buoyancy none; }} }}"
    );
    let mut run = run_in_box(&text, vec3(0.0, 0.0, 0.0), vec3(1.0, 1.0, 1.0), [2, 2, 2]);
    let (rho_p, d, mu, rho_f) = (3000.0, 1e-3, 1.003e-3, 998.2);
    let tau_stokes = rho_p * d * d / (18.0 * mu);
    let m = rho_p * std::f64::consts::PI * d.powi(3) / 6.0;
    // RK4 reference of m dv/dt = 3 pi mu d (1 + 0.15 Re^0.687) (U - v).
    let accel = |v: f64| {
        let w = u - v;
        let re = rho_f * d * w.abs() / mu;
        3.0 * std::f64::consts::PI * mu * d * (1.0 + 0.15 * re.powf(0.687)) * w / m
    };
    let (mut v_ref, h) = (0.0f64, 1e-6);
    let mut t63 = None;
    let mut max_rel: f64 = 0.0;
    for step in 1..=20_000 {
        run.step().unwrap();
        for _ in 0..100 {
            let k1 = accel(v_ref);
            let k2 = accel(v_ref + 0.5 * h * k1);
            let k3 = accel(v_ref + 0.5 * h * k2);
            let k4 = accel(v_ref + h * k3);
            v_ref += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        let v = run.world.bodies.velocity[0].x;
        max_rel = max_rel.max((v - v_ref).abs() / u);
        if t63.is_none() && v >= u * (1.0 - (-1f64).exp()) {
            t63 = Some(step as f64 * 1e-4);
        }
    }
    let t63 = t63.expect("never reached 63 % of U");
    let v_end = run.world.bodies.velocity[0].x;
    eprintln!("t63 = {t63:.5} s (tau_Stokes {tau_stokes:.5} s), v(2 s)/U = {:.8}, max |v - v_RK4|/U = {max_rel:.2e}", v_end / u);
    assert!(t63 >= tau_stokes / 1.031 - 1e-4 && t63 <= tau_stokes + 1e-4, "t63 = {t63}");
    assert!(max_rel < 2e-4, "{max_rel}");
    // After 12 relaxation times the sphere moves with the fluid (e^-12 = 6e-6).
    assert!((v_end - u).abs() < 1e-5 * u, "{v_end}");
    assert!(run.world.stats.drag_samples > 0);
}

/// A sphere placed on the floor with v0 = 0.5 m/s and no spin slides, then rolls at 5/7 v0.
/// Reference (PHYSICS.md): with Coulomb friction mu = 0.4 and no rolling resistance, the
/// friction work is E_t = m v0²/7 and the Archard volume (K/H) m g × slip distance =
/// (K/H) m v0²/(7 mu). Tolerance 1 %: the normal force oscillates while the sphere settles into
/// the floor and the damped Hertz contact carries m g only on average.
#[test]
fn archard_volume_of_a_sphere_sliding_to_rolling() {
    let (v0, mu, k, h) = (0.5, 0.4, 3e-3, 1.275e9);
    let text = format!(
        "timeStep 1e-6; endTime 1;
         particles {{ shape sphere; diameter 1e-3; density 3000; }}
         interactions {{ particleWall {{ restitution 0.5; friction {mu}; rollingFriction 0; }} }}
         erosion {{ wearCoefficient {k}; hardness {h}; }}
         initialParticles ( {{ position (-0.015 0 5e-4); velocity ({v0} 0 0); }} );"
    );
    let mut run = run_in_box(&text, vec3(-0.02, -0.01, 0.0), vec3(0.02, 0.01, 0.01), [8, 4, 2]);
    let m = run.world.bodies.inertia[0].mass;
    for _ in 0..60_000 {
        run.step().unwrap();
    }
    let w = &run.world;
    let q: f64 = w.erosion.archard_volume.iter().sum();
    let et: f64 = w.erosion.tangential_energy.iter().sum();
    let (q_ref, et_ref) = (k / h * m * v0 * v0 / (7.0 * mu), m * v0 * v0 / 7.0);
    let vx = w.bodies.velocity[0].x;
    eprintln!("v/v0 = {:.6} (5/7 = 0.714286), Q = {q:.5e} vs {q_ref:.5e} m3, E_t = {et:.5e} vs {et_ref:.5e} J", vx / v0);
    assert!((vx / v0 - 5.0 / 7.0).abs() < 5e-3 * 5.0 / 7.0);
    assert!((q - q_ref).abs() < 0.01 * q_ref, "Q {q} vs {q_ref}");
    assert!((et - et_ref).abs() < 0.01 * et_ref, "E_t {et} vs {et_ref}");
    // Only the floor (zMin) wears.
    let floor: f64 = w.face_index.patch_ranges().filter(|(p, _)| *p == 4).map(|(_, r)| w.erosion.archard_volume[r].iter().sum::<f64>()).sum();
    assert_eq!(floor, q);
}

/// A body whose state turns NaN is removed with a message and counted; the run goes on.
#[test]
fn non_finite_body_is_removed_and_counted() {
    let text = "timeStep 1e-6; endTime 1; particles { shape sphere; diameter 1e-3; }
        initialParticles ( { position (0 0 3e-3); } { position (2e-3 0 3e-3); } );";
    let mut run = run_in_box(text, vec3(-5e-3, -5e-3, 0.0), vec3(5e-3, 5e-3, 5e-3), [2, 2, 2]);
    run.world.bodies.velocity[0].x = f64::NAN;
    let report = run.step().unwrap();
    assert_eq!(report.removed, 1);
    assert_eq!(run.world.stats.non_finite, 1);
    assert_eq!(run.world.bodies.ids, vec![1]);
    assert!(run.world.messages.iter().any(|m| m.contains("particle 0") && m.contains("non-finite")), "{:?}", run.world.messages);
    for _ in 0..100 {
        run.step().unwrap();
    }
    assert_eq!(run.world.bodies.len(), 1);
}

/// 125 spheres on a jittered lattice falling into a box, 3000 steps (many contacts):
/// bit-identical for a fixed thread count, and 1 against 2 threads equal to round-off
/// (the contact and integration loops sum in a fixed order, so in fact bit-identical too).
#[test]
fn results_do_not_depend_on_the_thread_count() {
    let mut list = String::new();
    for i in 0..5 {
        for j in 0..5 {
            for k in 0..5 {
                let jitter = 5e-5 * (((i * 7 + j * 13 + k * 3) % 11) as f64 / 10.0 - 0.5);
                list.push_str(&format!("{{ position ({} {} {}); velocity (0 0 -0.5); }}\n", -2.4e-3 + 1.2e-3 * i as f64 + jitter, -2.4e-3 + 1.2e-3 * j as f64 - jitter, 0.6e-3 + 1.2e-3 * k as f64));
            }
        }
    }
    let text = format!("timeStep 1e-6; endTime 1; particles {{ shape sphere; diameter 1e-3; }} initialParticles ( {list} );");
    let run_with = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut run = run_in_box(&text, vec3(-3.5e-3, -3.5e-3, 0.0), vec3(3.5e-3, 3.5e-3, 7e-3), [2, 2, 2]);
            for _ in 0..3000 {
                run.step().unwrap();
            }
            (run.world.bodies.position.clone(), run.world.bodies.velocity.clone(), run.world.stats.particle_particle_collisions)
        })
    };
    let a = run_with(2);
    let b = run_with(2);
    let c = run_with(1);
    assert_eq!(a, b, "two runs with 2 threads differ");
    assert!(a.2 > 50, "too few collisions to test anything: {}", a.2);
    let dx = a.0.iter().zip(&c.0).map(|(p, q)| (p - q).norm()).fold(0.0, f64::max);
    eprintln!("collisions {}, max |x(1) - x(2)| = {dx:e} m", a.2);
    assert!(dx < 1e-12, "{dx}");
}

/// The run statistics' mean drag in the bend (`mean_drag_force_bend`, issue 17 §2: the paper's
/// Table 3 is of "particles passing through the elbow") counts exactly the bodies whose centre
/// is between the bend's inlet and outlet planes. Single 1 mm spheres on the committed coarse
/// elbow mesh (its bend found from the `bend` and `inlet` patches), two in the inlet leg at rest,
/// two in the bend at 30° and 60° moving at (1, 0, 0) and (0, 0, 1) m/s, one in the outlet leg
/// at (0.5, 0, 0), in a uniform stream of (2, 0, 0) m/s, Schiller-Naumann drag only, gravity
/// off. Reference: F = C_D rho (pi d²/4) |w|²/2 with Schiller-Naumann's C_D (0.44 from Re 1000)
/// of each body's slip by hand (Re 1000-2200 here); the means
/// over all bodies and over the two in the bend at the start velocities. Tolerance 5e-4: the
/// drag is evaluated during the step, after a kick that changes the slip by up to dt F/m,
/// 2.2e-4 of it for the bodies at 2 m/s slip (F 6.9e-4 N, m 1.57e-6 kg); the drag is
/// quadratic in the slip here, so twice that.
#[test]
fn mean_drag_in_the_bend_counts_the_bodies_in_the_bend() {
    let case = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-case/elbow/fallback/coarse");
    let mesh = Mesh::read(&case).expect("the committed coarse elbow mesh");
    let r = 0.136;
    let at = |deg: f64| {
        let t = deg.to_radians();
        (r * t.sin(), 0.0, r - r * t.cos())
    };
    let (b30, b60) = (at(30.0), at(60.0));
    let bodies = [
        ((-0.1, 0.0, 0.0), (0.0, 0.0, 0.0)),
        ((-0.2, 0.005, 0.0), (0.0, 0.0, 0.0)),
        (b30, (1.0, 0.0, 0.0)),
        (b60, (0.0, 0.0, 1.0)),
        ((r, 0.0, 0.3), (0.5, 0.0, 0.0)),
    ];
    let particles: String = bodies
        .iter()
        .map(|((x, y, z), (u, v, w))| format!("{{ position ({x} {y} {z}); velocity ({u} {v} {w}); }}\n"))
        .collect();
    let text = format!(
        "timeStep 1e-6; endTime 1; gravity (0 0 0);
         particles {{ shape sphere; diameter 1e-3; density 3000; }}
         initialParticles ( {particles} );
         fluid {{ type uniform; U (2 0 0); rho 998.2; mu 1.003e-3;
                  forces {{ drag SchillerNaumann; voidage off; lift none; virtualMass off; pressureGradient off; buoyancy none; }} }}"
    );
    let dict = parse_dictionary(text.as_bytes(), std::path::Path::new("demProperties")).expect("dictionary");
    let config = DemConfig::from_dictionary(&dict).expect("config");
    let mut run = build_world_from_mesh(mesh, &config).expect("world");
    assert!(run.world.bend.is_some(), "the coarse elbow's bend is found from its patches");
    run.step().unwrap();
    let (rho, mu, d) = (998.2, 1.003e-3, 1e-3);
    let drag = |(u, v, w): (f64, f64, f64)| {
        let slip = ((2.0 - u) * (2.0 - u) + v * v + w * w).sqrt();
        let re = rho * d * slip / mu;
        // Schiller-Naumann, C_D = 0.44 from Re 1000 on (Newton's regime).
        let cd = if re < 1000.0 { 24.0 / re * (1.0 + 0.15 * re.powf(0.687)) } else { 0.44 };
        0.5 * rho * cd * std::f64::consts::PI * d * d / 4.0 * slip * slip
    };
    let all = bodies.iter().map(|b| drag(b.1)).sum::<f64>() / bodies.len() as f64;
    let bend = (drag(bodies[2].1) + drag(bodies[3].1)) / 2.0;
    let s = run.world.stats.run_statistics();
    eprintln!("mean drag {:.6e} N (hand {all:.6e}), in the bend {:.6e} N (hand {bend:.6e})", s.mean_drag_force, s.mean_drag_force_bend);
    assert!((s.mean_drag_force / all - 1.0).abs() < 5e-4, "{} vs {all}", s.mean_drag_force);
    assert!((s.mean_drag_force_bend / bend - 1.0).abs() < 5e-4, "{} vs {bend}", s.mean_drag_force_bend);
    // A body counted in the wrong region would move the bend's mean by far more.
    assert!((bend / all - 1.0).abs() > 0.05);
    // The JSON the run writes holds the same figure.
    let json: serde_json::Value = serde_json::from_str(&run.world.stats.to_json()).unwrap();
    assert_eq!(json["mean_drag_force_bend"], s.mean_drag_force_bend);
}
