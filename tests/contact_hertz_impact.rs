//! Normal impact of a sphere on a flat wall (two triangles): Hertz closed forms with e = 1, and
//! the effective restitution of the Tsuji-type damping under erodem's contact-end rule
//! (contact while delta_n > 0, normal force clamped at >= 0).

mod common;
mod contact_sim;
use contact_sim::*;
use erodem::math::vec3;

const R: f64 = 5e-4;

/// Drops a sphere at speed v0 onto the floor z = 0 (no gravity); returns (contact time,
/// peak overlap, peak normal force, rebound speed / v0).
fn impact(e: f64, v0: f64, steps_per_tc: f64) -> (f64, f64, f64, f64) {
    let t = table(ip(e, 0.0, 0.0), ip(e, 0.0, 0.0));
    let mut s = Spheres::new(vec![vec3(0.0, 0.0, R * 1.0001)], vec![R], floor(-0.01, 0.01, -0.01, 0.01, 0.0, 0), &t);
    s.v[0] = vec3(0.0, 0.0, -v0);
    let (m, es) = (s.m[0], e_star_pw());
    let tc_ref = 2.87 * (m * m / (R * es * es * v0)).powf(0.2);
    let dt = tc_ref / steps_per_tc;
    let (mut t_in, mut t_out) = (None, None);
    let (mut dmax, mut fmax) = (0.0f64, 0.0f64);
    let mut time = 0.0;
    for _ in 0..(10.0 * steps_per_tc) as usize {
        // Contact is active during the force evaluation at the current position.
        let stats = s.step(dt);
        if stats.wall_contacts > 0 {
            if t_in.is_none() {
                t_in = Some(time);
            }
            let ev = s.events()[0];
            dmax = dmax.max(ev.overlap);
            fmax = fmax.max(ev.normal_force);
        } else if t_in.is_some() && t_out.is_none() {
            t_out = Some(time);
            break;
        }
        time += dt;
    }
    let tc = t_out.expect("rebound") - t_in.expect("contact");
    (tc, dmax, fmax, s.v[0].z / v0)
}

#[test]
fn hertz_elastic_impact_matches_closed_forms() {
    // References (Johnson 1985, §11.4): t_c = 2.87 (m*²/(R* E*² v0))^(1/5),
    // delta_max = (15 m* v0² / (16 E* sqrt(R*)))^(2/5), F_max = 4/3 E* sqrt(R*) delta_max^(3/2).
    // Wall: R* = R, m* = m. 2000 steps per contact time.
    let v0 = 1.0;
    let (tc, dmax, fmax, ratio) = impact(1.0, v0, 2000.0);
    let m = PARTICLE.density * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3);
    let es = e_star_pw();
    let tc_ref = 2.87 * (m * m / (R * es * es * v0)).powf(0.2);
    let d_ref = (15.0 * m * v0 * v0 / (16.0 * es * R.sqrt())).powf(0.4);
    let f_ref = 4.0 / 3.0 * es * R.sqrt() * d_ref.powf(1.5);
    println!("t_c {tc:.6e} (ref {tc_ref:.6e}), delta_max {dmax:.6e} (ref {d_ref:.6e}), F_max {fmax:.6e} (ref {f_ref:.6e}), v_out/v0 {ratio:.6}");
    // t_c: 2.87 is 2.8682 rounded (0.06 %), time resolution dt = t_c/2000 (0.05 %): 0.3 %.
    assert!((tc - tc_ref).abs() / tc_ref < 3e-3);
    // Peak sampled at steps of v dt <= delta_max/1000 near the peak, where d(delta)/dt ~ 0: 0.1 %.
    assert!((dmax - d_ref).abs() / d_ref < 1e-3);
    // F ~ delta^1.5: 1.5 × the overlap tolerance.
    assert!((fmax - f_ref).abs() / f_ref < 1.5e-3);
    // Elastic: symplectic Euler with 2000 steps/t_c returns the speed to O(dt/t_c): 0.1 %.
    assert!((ratio - 1.0).abs() < 1e-3);
}

/// High-accuracy reference of the same contact law: RK4 on m x'' = -F(x, x') in physical units
/// with 2e5 steps per contact, contact ending when x = 0 (x = overlap), force clamped >= 0
/// (`common::hertz`).
fn reference_restitution(e: f64, v0: f64) -> f64 {
    let m = PARTICLE.density * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3);
    common::hertz::damped_hertz_ode(e, e_star_pw(), R, m, v0, 200_000).0
}

#[test]
fn effective_restitution_table() {
    // The measured e of the DEM (1000 steps per t_c) must match the RK4 reference of the same
    // law within 0.5 % (time discretisation of the DEM step); it is independent of v0 (Hertz
    // with gamma ~ delta^(1/4) has no velocity scale): 0.5 and 2 m/s agree within 0.5 %.
    println!("| input e | measured e (v0 = 1 m/s) | RK4 reference | v0 = 0.5 m/s | v0 = 2 m/s |");
    println!("|---|---|---|---|---|");
    for k in 1..=9 {
        let e = k as f64 / 10.0;
        let (_, _, _, r1) = impact(e, 1.0, 1000.0);
        let (_, _, _, r05) = impact(e, 0.5, 1000.0);
        let (_, _, _, r2) = impact(e, 2.0, 1000.0);
        let reference = reference_restitution(e, 1.0);
        println!("| {e:.1} | {r1:.4} | {reference:.4} | {r05:.4} | {r2:.4} |");
        assert!((r1 - reference).abs() / reference < 5e-3, "e {e}: {r1} vs {reference}");
        assert!((r05 - r1).abs() / r1 < 5e-3 && (r2 - r1).abs() / r1 < 5e-3);
    }
}
