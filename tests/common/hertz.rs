//! An independent reference for the damped Hertz contact (no erodem code).

/// Independent reference for one Hertz contact with the Tsuji-type damping of PHYSICS.md and
/// erodem's contact-end rule (contact while the overlap is positive, total normal force clamped
/// at >= 0): `m x'' = -max(0, 4/3 E* sqrt(R*) x^1.5 + gamma(x) x')`, `gamma = c sqrt(S_n m)`,
/// `S_n = 2 E* sqrt(R* x)`, `c = -2 sqrt(5/6) ln e / sqrt(ln² e + pi²)`, integrated by classical
/// RK4 with `steps` steps per Hertz contact time from x = 0, x' = v0. Returns (Newton restitution
/// -x'_end / v0, contact time [s], peak total normal force [N]).
pub fn damped_hertz_ode(e: f64, e_star: f64, r_star: f64, m: f64, v0: f64, steps: usize) -> (f64, f64, f64) {
    let beta = e.ln() / (e.ln().powi(2) + std::f64::consts::PI.powi(2)).sqrt();
    let c = -2.0 * (5.0f64 / 6.0).sqrt() * beta;
    let force = |x: f64, xd: f64| {
        if x <= 0.0 {
            return 0.0;
        }
        let a = (r_star * x).sqrt();
        let gamma = c * (2.0 * e_star * a * m).sqrt();
        (4.0 / 3.0 * e_star * a * x + gamma * xd).max(0.0)
    };
    let tc = 2.8682 * (m * m / (r_star * e_star * e_star * v0)).powf(0.2);
    let h = tc / steps as f64;
    let (mut x, mut xd, mut t, mut fmax) = (0.0f64, v0, 0.0, 0.0f64);
    loop {
        let acc = |x: f64, xd: f64| -force(x, xd) / m;
        let (k1x, k1v) = (xd, acc(x, xd));
        let (k2x, k2v) = (xd + 0.5 * h * k1v, acc(x + 0.5 * h * k1x, xd + 0.5 * h * k1v));
        let (k3x, k3v) = (xd + 0.5 * h * k2v, acc(x + 0.5 * h * k2x, xd + 0.5 * h * k2v));
        let (k4x, k4v) = (xd + h * k3v, acc(x + h * k3x, xd + h * k3v));
        let xn = x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        let vn = xd + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        if xn <= 0.0 {
            // The overlap reaches zero inside this step: interpolate the crossing.
            let f = x / (x - xn);
            return (-(xd + f * (vn - xd)) / v0, t + f * h, fmax);
        }
        (x, xd, t) = (xn, vn, t + h);
        fmax = fmax.max(force(x, xd));
        assert!(t < 10.0 * tc, "no rebound");
    }
}
