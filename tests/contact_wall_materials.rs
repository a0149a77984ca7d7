//! Particle-wall contacts of two different materials, the case's porcelain sphere on steel
//! (issue 15 §3), against closed forms whose E* and G* are computed here by hand from
//! PHYSICS.md's formulas, not by erodem's functions:
//! - E = 2 G (1 + nu): porcelain (G 1e8 Pa, nu 0.25) 2.5e8 Pa, steel (G 2.5e10 Pa, nu 0.32)
//!   6.6e10 Pa;
//! - 1/E* = (1 - 0.25²)/2.5e8 + (1 - 0.32²)/6.6e10, so E* = 2.6570e8 Pa;
//! - 1/G* = 2 (2 - 0.25)(1 + 0.25)/2.5e8 + 2 (2 - 0.32)(1 + 0.32)/6.6e10, so G* = 5.6925e7 Pa.
//!
//! Normal impact at e = 1: Hertz's contact time and peak force (Johnson 1985, §11.4). At e = 0.5:
//! the Newton restitution of the damped Hertz ODE (`common::hertz`). The tangential stiffness: a
//! sphere resting under gravity at its static overlap, nudged sideways below the Coulomb limit,
//! oscillates as a rolling sphere on a spring: the contact point moves with the effective mass
//! m_t = m / (1 + m R²/I) = 2m/7 against S_t = 8 G* sqrt(R delta_0), so T = 2 pi sqrt(m_t/S_t),
//! with delta_0 from m g = 4/3 E* sqrt(R) delta_0^1.5.

mod common;
mod contact_sim;
use contact_sim::*;
use erodem::math::vec3;

const R: f64 = 5e-4;

fn e_star() -> f64 {
    1.0 / ((1.0 - 0.25f64 * 0.25) / 2.5e8 + (1.0 - 0.32f64 * 0.32) / 6.6e10)
}

fn g_star() -> f64 {
    1.0 / (2.0 * (2.0 - 0.25) * (1.0 + 0.25) / 2.5e8 + 2.0 * (2.0 - 0.32) * (1.0 + 0.32) / 6.6e10)
}

fn mass() -> f64 {
    3000.0 * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3)
}

/// A sphere dropped on the floor at v0 with input restitution e (no gravity, no friction), 2000
/// steps per Hertz contact time: (contact time [s], peak normal force [N], v_out/v0).
fn drop(e: f64, v0: f64) -> (f64, f64, f64) {
    let t = table(ip(e, 0.0, 0.0), ip(e, 0.0, 0.0));
    let mut s = Spheres::new(vec![vec3(0.0, 0.0, R * 1.00001)], vec![R], floor(-0.01, 0.01, -0.01, 0.01, 0.0, 0), &t);
    s.v[0] = vec3(0.0, 0.0, -v0);
    let tc = 2.8682 * (mass().powi(2) / (R * e_star().powi(2) * v0)).powf(0.2);
    let dt = tc / 2000.0;
    let (mut steps, mut fmax, mut began) = (0usize, 0.0f64, false);
    for _ in 0..20_000 {
        let st = s.step(dt);
        if st.wall_contacts > 0 {
            began = true;
            steps += 1;
            fmax = fmax.max(s.events()[0].normal_force);
        } else if began {
            break;
        }
    }
    (steps as f64 * dt, fmax, s.v[0].z / v0)
}

#[test]
fn porcelain_on_steel_impact_matches_hertz_with_hand_computed_moduli() {
    let (es, m, v0) = (e_star(), mass(), 1.0);
    assert!((es / 2.6570e8 - 1.0).abs() < 1e-4, "E* {es}");
    let (tc, fmax, ratio) = drop(1.0, v0);
    let tc_ref = 2.8682 * (m * m / (R * es * es * v0)).powf(0.2);
    let d_ref = (15.0 * m * v0 * v0 / (16.0 * es * R.sqrt())).powf(0.4);
    let f_ref = 4.0 / 3.0 * es * R.sqrt() * d_ref.powf(1.5);
    println!("e = 1: t_c {tc:.5e} s (closed form {tc_ref:.5e}), F_max {fmax:.5e} N ({f_ref:.5e}), v_out/v0 {ratio:.6}");
    // t_c resolved to 1/2000 (and 2.8682 to 4 digits): 0.2 %. F_max sampled near its flat peak:
    // 0.15 %. Symplectic Euler returns the speed to O(dt/t_c).
    assert!((tc - tc_ref).abs() < 2e-3 * tc_ref);
    assert!((fmax - f_ref).abs() < 1.5e-3 * f_ref);
    assert!((ratio - 1.0).abs() < 1e-3);

    let (_, _, e_out) = drop(0.5, v0);
    let (e_ref, _, _) = common::hertz::damped_hertz_ode(0.5, es, R, m, v0, 20_000);
    println!("e = 0.5: measured {e_out:.5}, damped Hertz ODE {e_ref:.5}");
    assert!((e_out - e_ref).abs() < 2e-3 * e_ref);
}

#[test]
fn resting_sphere_oscillates_sideways_with_the_hand_computed_g_star() {
    let (es, gs, m) = (e_star(), g_star(), mass());
    assert!((gs / 5.6925e7 - 1.0).abs() < 1e-4, "G* {gs}");
    let g = 9.81;
    // Static overlap under gravity, placed exactly there at rest: no normal oscillation.
    let d0 = (m * g / (4.0 / 3.0 * es * R.sqrt())).powf(2.0 / 3.0);
    let t = table(ip(1.0, 0.5, 0.0), ip(1.0, 0.5, 0.0));
    let mut s = Spheres::new(vec![vec3(0.0, 0.0, R - d0)], vec![R], floor(-0.01, 0.01, -0.01, 0.01, 0.0, 0), &t);
    s.gravity = vec3(0.0, 0.0, -g);
    // The nudge: 1e-6 m/s sideways, a force amplitude 3e-4 of the Coulomb limit.
    s.v[0] = vec3(1e-6, 0.0, 0.0);
    let s_t = 8.0 * gs * (R * d0).sqrt();
    let period = 2.0 * std::f64::consts::PI * (2.0 * m / 7.0 / s_t).sqrt();
    let dt = period / 4000.0;
    // Upward zero crossings of the tangential force (the spring pulls back: F_t = -S_t u).
    let (mut prev, mut crossings) = (0.0f64, Vec::new());
    let mut time = 0.0;
    for _ in 0..(4.5 * 4000.0) as usize {
        s.step(dt);
        time += dt;
        let ev = s.events();
        assert_eq!(ev.len(), 1, "the sphere stays in contact");
        assert!(!(ev[0].tangential_force.norm() > 0.5 * ev[0].normal_force), "no sliding");
        let f = ev[0].tangential_force.x;
        if prev < 0.0 && f >= 0.0 {
            crossings.push(time - dt * f / (f - prev));
        }
        prev = f;
    }
    let measured = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    let drift = (s.x[0].z - (R - d0)).abs();
    println!("delta_0 {d0:.4e} m, S_t {s_t:.4e} N/m, period {measured:.5e} s (closed form {period:.5e}), normal drift {drift:.2e} m");
    assert!(crossings.len() >= 4);
    // 4000 steps per period, crossings interpolated: 0.1 %; the normal overlap stays at delta_0
    // (it would change S_t as sqrt(delta)).
    assert!((measured - period).abs() < 1e-3 * period, "period {measured} s against {period} s");
    assert!(drift < 1e-3 * d0, "the overlap moved by {drift} m");
}
