//! Comparing field files and solver logs of two runs of the same case.

use std::path::Path;

use erodem::foam::{read_vol_scalar_field, read_vol_vector_field};

/// Largest |a - b| relative to the largest |b|.
pub fn rel_max_diff(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max) / scale
}

/// Relative largest differences of U (per component, over max |component| of `reference`), p,
/// k, epsilon and nut between the time folders `ours` and `reference` of an `n`-cell mesh.
pub fn turbulent_field_differences(ours: &Path, reference: &Path, n: usize) -> [f64; 5] {
    let vec_rel = |name: &str| {
        let ua = read_vol_vector_field(&ours.join(name)).unwrap().internal.values(n).unwrap();
        let ub = read_vol_vector_field(&reference.join(name)).unwrap().internal.values(n).unwrap();
        let scale = ub.iter().map(|v| v.amax()).fold(0.0, f64::max);
        ua.iter().zip(&ub).map(|(x, y)| (x - y).amax()).fold(0.0, f64::max) / scale
    };
    let sc_rel = |name: &str| {
        let x = read_vol_scalar_field(&ours.join(name)).unwrap().internal.values(n).unwrap();
        let y = read_vol_scalar_field(&reference.join(name)).unwrap().internal.values(n).unwrap();
        rel_max_diff(&x, &y)
    };
    [vec_rel("U"), sc_rel("p"), sc_rel("k"), sc_rel("epsilon"), sc_rel("nut")]
}

/// Every pressure solve of an OpenFOAM log: (solver, initial residual, final residual,
/// iterations).
pub fn pressure_solves(log: &str) -> Vec<(String, f64, f64, usize)> {
    log.lines()
        .filter_map(|l| {
            let (solver, rest) = l.split_once(":  Solving for p, Initial residual = ")?;
            let (r0, rest) = rest.split_once(", Final residual = ")?;
            let (r1, n) = rest.split_once(", No Iterations ")?;
            Some((solver.trim().to_string(), r0.parse().ok()?, r1.parse().ok()?, n.trim().parse().ok()?))
        })
        .collect()
}
