//! Preconditioned Krylov solvers on an [`LduMatrix`]: conjugate gradients for the symmetric
//! pressure equation (DIC or Jacobi preconditioner; with a deflated coarse space in
//! [`super::deflation`]), BiCGStab for the non-symmetric momentum
//! equation (Jacobi: exactly parallel). All are deterministic.
//!
//! Residuals and convergence are OpenFOAM's (`lduMatrix::solver`): the residual is
//! `Σ|b − A x| / n` with the normalisation `n = Σ(|A x − A x̄| + |b − A x̄|) + 1e-20`, where
//! `x̄` is the mean of `x` and `A x̄` the row sums times it; a solve stops when the residual is
//! below `tolerance`, or below `rel_tol` times the initial residual, or after `max_iter`
//! iterations. So the `tolerance` / `relTol` of a case's `fvSolution` mean the same here.

use rayon::prelude::*;

use super::ldu::{dot, sum, sum_mag, LduMatrix, LduTopology, CHUNK};

/// Stopping criteria of one linear solve (an `fvSolution` `solvers` entry).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverControls {
    /// Absolute normalised residual to reach.
    pub tolerance: f64,
    /// Ratio of final to initial residual to reach (0: off).
    pub rel_tol: f64,
    /// Iteration limit (OpenFOAM's default 1000).
    pub max_iter: usize,
    /// Iterations done even when converged (default 0).
    pub min_iter: usize,
}

impl Default for SolverControls {
    fn default() -> Self {
        Self {
            tolerance: 1e-6,
            rel_tol: 0.0,
            max_iter: 1000,
            min_iter: 0,
        }
    }
}

/// What one solve did, as OpenFOAM's log line reports it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SolveStats {
    /// Normalised residual before the first iteration.
    pub initial_residual: f64,
    /// Normalised residual at the end.
    pub final_residual: f64,
    /// Iterations done.
    pub iterations: usize,
}

impl SolveStats {
    fn converged(&self, c: &SolverControls) -> bool {
        self.final_residual < c.tolerance
            || (c.rel_tol > 1e-20 && self.final_residual < c.rel_tol * self.initial_residual)
    }
}

/// OpenFOAM's residual normalisation factor (see the module comment).
fn norm_factor(m: &LduMatrix, topo: &LduTopology, x: &[f64], b: &[f64], ax: &[f64]) -> f64 {
    let xbar = sum(x) / x.len().max(1) as f64;
    let rs = m.row_sums(topo);
    let parts: Vec<f64> = (0..x.len())
        .into_par_iter()
        .with_min_len(CHUNK)
        .fold_chunks(
            CHUNK,
            || 0.0,
            |s, i| s + (ax[i] - rs[i] * xbar).abs() + (b[i] - rs[i] * xbar).abs(),
        )
        .collect();
    parts.iter().sum::<f64>() + 1e-20
}

pub(super) fn par_zip_apply(out: &mut [f64], f: impl Fn(usize, &mut f64) + Sync) {
    out.par_chunks_mut(CHUNK).enumerate().for_each(|(k, ch)| {
        for (i, v) in ch.iter_mut().enumerate() {
            f(k * CHUNK + i, v);
        }
    });
}

fn setup(m: &LduMatrix, topo: &LduTopology, x: &[f64], b: &[f64]) -> (Vec<f64>, f64, SolveStats, Vec<f64>) {
    let mut ax = vec![0.0; x.len()];
    m.mul(topo, x, &mut ax);
    let nf = norm_factor(m, topo, x, b, &ax);
    let mut r = ax;
    par_zip_apply(&mut r, |i, v| *v = b[i] - *v);
    let res = sum_mag(&r) / nf;
    let rd: Vec<f64> = m.diag.par_iter().map(|d| 1.0 / d).collect();
    (
        r,
        nf,
        SolveStats {
            initial_residual: res,
            final_residual: res,
            iterations: 0,
        },
        rd,
    )
}

/// Preconditioner of [`pcg`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Preconditioner {
    /// Diagonal: exactly parallel, weak on large pure-Neumann problems (closed domains).
    Jacobi,
    /// Diagonal incomplete Cholesky, OpenFOAM's `DIC`: sequential sweeps in face order, about a
    /// third of Jacobi's iterations.
    Dic,
}

/// OpenFOAM's DIC: the reciprocal of the incomplete-Cholesky diagonal (faces in upper-triangular
/// order: owner < neighbour, sorted by owner, as every OpenFOAM mesh).
fn dic_diagonal(m: &LduMatrix, topo: &LduTopology) -> Vec<f64> {
    let mut rd = m.diag.clone();
    for f in 0..topo.n_faces() {
        let (l, u) = (topo.owner[f] as usize, topo.neighbour[f] as usize);
        rd[u] -= m.upper[f] * m.upper[f] / rd[l];
    }
    rd.iter().map(|d| 1.0 / d).collect()
}

/// `w = M⁻¹ r` for DIC: forward and backward sweeps over the faces.
fn dic_apply(m: &LduMatrix, topo: &LduTopology, rd: &[f64], r: &[f64], w: &mut [f64]) {
    for i in 0..w.len() {
        w[i] = rd[i] * r[i];
    }
    for f in 0..topo.n_faces() {
        let (l, u) = (topo.owner[f] as usize, topo.neighbour[f] as usize);
        w[u] -= rd[u] * m.upper[f] * w[l];
    }
    for f in (0..topo.n_faces()).rev() {
        let (l, u) = (topo.owner[f] as usize, topo.neighbour[f] as usize);
        w[l] -= rd[l] * m.upper[f] * w[u];
    }
}

/// Solves `A x = b` for a symmetric positive-definite (or negative-definite) `A` by
/// preconditioned conjugate gradients (OpenFOAM's `PCG`), starting from `x`.
pub fn pcg(
    m: &LduMatrix,
    topo: &LduTopology,
    b: &[f64],
    x: &mut [f64],
    c: &SolverControls,
    pre: Preconditioner,
) -> SolveStats {
    pcg_core(m, topo, b, x, c, pre, None)
}

/// A coarse-space correction `v += Q y` of a two-level preconditioner (`super::deflation`).
pub(super) type CoarseCorrection<'a> = &'a mut dyn FnMut(&mut [f64], &[f64]);

/// [`pcg`], and with `coarse` the A-DEF2 two-level PCG of deflatedPCG.C: `x₀ = x + Q r₀` and
/// `z = M⁻¹ r + Q (r − A M⁻¹ r)` (`super::deflation` explains it). Without `coarse` the
/// operations are exactly [`pcg`]'s.
pub(super) fn pcg_core(
    m: &LduMatrix,
    topo: &LduTopology,
    b: &[f64],
    x: &mut [f64],
    c: &SolverControls,
    pre: Preconditioner,
    mut coarse: Option<CoarseCorrection<'_>>,
) -> SolveStats {
    let n = x.len();
    let (mut r, nf, mut st, rd) = setup(m, topo, x, b);
    // DIC needs OpenFOAM's face order; another order falls back to Jacobi.
    let pre = if topo.upper_triangular {
        pre
    } else {
        Preconditioner::Jacobi
    };
    let rd = if pre == Preconditioner::Dic {
        dic_diagonal(m, topo)
    } else {
        rd
    };
    if c.min_iter == 0 && st.converged(c) {
        return st;
    }
    let (mut p, mut w) = (vec![0.0; n], vec![0.0; n]);
    // The residual of the deflated start, then r − A M⁻¹ r at each iteration.
    let mut t = if coarse.is_some() { vec![0.0; n] } else { Vec::new() };
    if let Some(q) = coarse.as_mut() {
        // x₀ = x + Q r, r = b − A x₀ (then Zᵀ r = 0). The normalisation stays that of the
        // incoming x, as the C++ (and the convergence test, PCG's).
        q(x, &r);
        m.mul(topo, x, &mut t);
        par_zip_apply(&mut r, |i, v| *v = b[i] - t[i]);
    }
    let mut rz_old = 0.0;
    loop {
        match pre {
            Preconditioner::Jacobi => par_zip_apply(&mut w, |i, v| *v = rd[i] * r[i]),
            Preconditioner::Dic => dic_apply(m, topo, &rd, &r, &mut w),
        }
        if let Some(q) = coarse.as_mut() {
            // z = M⁻¹ r + Q (r − A M⁻¹ r): the A-DEF2 preconditioner Pᵀ M⁻¹ + Q.
            m.mul(topo, &w, &mut t);
            par_zip_apply(&mut t, |i, v| *v = r[i] - *v);
            q(&mut w, &t);
        }
        let rz = dot(&w, &r);
        if st.iterations == 0 {
            p.copy_from_slice(&w);
        } else {
            let beta = rz / rz_old;
            par_zip_apply(&mut p, |i, v| *v = w[i] + beta * *v);
        }
        rz_old = rz;
        m.mul(topo, &p, &mut w);
        let wp = dot(&w, &p);
        if wp.abs() / nf < 1e-300 {
            break;
        }
        let alpha = rz / wp;
        par_zip_apply(x, |i, v| *v += alpha * p[i]);
        par_zip_apply(&mut r, |i, v| *v -= alpha * w[i]);
        st.final_residual = sum_mag(&r) / nf;
        st.iterations += 1;
        if (st.iterations >= c.max_iter || st.converged(c)) && st.iterations >= c.min_iter {
            break;
        }
    }
    st
}

/// Solves `A x = b` for a general `A` by Jacobi-preconditioned BiCGStab (OpenFOAM's
/// `PBiCGStab` with `diagonal` preconditioning), starting from `x`.
pub fn bicgstab(m: &LduMatrix, topo: &LduTopology, b: &[f64], x: &mut [f64], c: &SolverControls) -> SolveStats {
    let n = x.len();
    let (mut r, nf, mut st, rd) = setup(m, topo, x, b);
    if c.min_iter == 0 && st.converged(c) {
        return st;
    }
    let r0 = r.clone();
    let (mut p, mut y, mut ay, mut s, mut z, mut t) = (
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
    );
    let (mut rho_old, mut alpha, mut omega): (f64, f64, f64) = (1.0, 0.0, 0.0);
    loop {
        let rho = dot(&r0, &r);
        if rho.abs() < 1e-300 {
            break;
        }
        if st.iterations == 0 {
            p.copy_from_slice(&r);
        } else {
            if omega.abs() < 1e-300 {
                break;
            }
            let beta = (rho / rho_old) * (alpha / omega);
            par_zip_apply(&mut p, |i, v| *v = r[i] + beta * (*v - omega * ay[i]));
        }
        rho_old = rho;
        par_zip_apply(&mut y, |i, v| *v = rd[i] * p[i]);
        m.mul(topo, &y, &mut ay);
        let r0ay = dot(&r0, &ay);
        if r0ay.abs() < 1e-300 {
            break;
        }
        alpha = rho / r0ay;
        par_zip_apply(&mut s, |i, v| *v = r[i] - alpha * ay[i]);
        let sres = sum_mag(&s) / nf;
        if sres < c.tolerance {
            par_zip_apply(x, |i, v| *v += alpha * y[i]);
            st.final_residual = sres;
            st.iterations += 1;
            return st;
        }
        par_zip_apply(&mut z, |i, v| *v = rd[i] * s[i]);
        m.mul(topo, &z, &mut t);
        let tt = dot(&t, &t);
        omega = if tt > 0.0 { dot(&t, &s) / tt } else { 0.0 };
        par_zip_apply(x, |i, v| *v += alpha * y[i] + omega * z[i]);
        par_zip_apply(&mut r, |i, v| *v = s[i] - omega * t[i]);
        st.final_residual = sum_mag(&r) / nf;
        st.iterations += 1;
        if (st.iterations >= c.max_iter || st.converged(c)) && st.iterations >= c.min_iter {
            break;
        }
    }
    st
}
