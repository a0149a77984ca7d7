//! Assembly of the momentum matrix of one time step, the terms of demPimpleFoam's `UEqn.H`
//! (icoFoam's with α = 1, K_sl = 0, S_exp = 0 and the Laplacian viscous form):
//!
//! `∂(αU)/∂t + ∇·(αφ U) − ∇·(αν dev2((∇U)ᵀ)) − ∇·(αν∇U) = −(K_sl/ρ) U + S_exp/ρ`
//!
//! Euler implicit in time; convection `Gauss linear` (or upwind); the Laplacian with the case's
//! surface-normal gradient (non-orthogonal part explicit); the dev2 stress explicit. Each
//! coefficient is built as OpenFOAM's `fvMatrix` builds it (see `docs/fluid.md`).

use rayon::prelude::*;

use super::bc::{BoundaryField, FaceKind};
use super::fv::FvGeometry;
use super::ldu::{LduMatrix, LduTopology, CHUNK};
use super::settings::{Convection, ViscousForm};
use crate::math::{Mat3, Vec3};
use crate::mesh::Mesh;

/// The inputs of one momentum assembly.
pub struct MomentumInputs<'a> {
    /// ∇U of `u_old` with the case's `grad(U)` scheme (cells), when the Laplacian is corrected
    /// or the dev2 stress is on (else may be empty).
    pub grad_u: &'a [Mat3],
    /// Velocity at the start of the step (m/s) and its boundary values.
    pub u_old: &'a [Vec3],
    /// Boundary values of `u_old`.
    pub u_bc: &'a BoundaryField<Vec3>,
    /// `α_f φ` on every face (m³/s).
    pub alpha_phi: &'a [f64],
    /// α at the new and the old time level.
    pub alpha: &'a [f64],
    /// α at the start of the step.
    pub alpha_old: &'a [f64],
    /// K_sl (kg m⁻³ s⁻¹) per cell.
    pub ksl: &'a [f64],
    /// S_exp (N/m³) per cell.
    pub sexp: &'a [Vec3],
    /// Effective viscosity ν + ν_t (m²/s) per cell (ν alone for laminar flow).
    pub nu_eff: &'a [f64],
    /// ν + ν_t on every boundary face (`[f − n_internal]`): the wall function's ν_t on walls.
    pub nu_eff_b: &'a [f64],
    /// Fluid density (kg/m³).
    pub rho: f64,
    /// Time step (s).
    pub dt: f64,
    /// Convection scheme.
    pub convection: Convection,
    /// `bounded Gauss ...`: `− fvm::Sp(fvc::div(αφ), U)` added (removes the continuity error's
    /// contribution to convection, as OpenFOAM's boundedConvectionScheme).
    pub bounded: bool,
    /// Explicit face corrections of higher-order convection (`linearUpwindV`): face value minus
    /// upwind value per internal face (empty for linear/upwind).
    pub conv_corr: &'a [Vec3],
    /// Viscous term form.
    pub viscous: ViscousForm,
}

fn topo_owner(mesh: &Mesh, f: usize) -> usize {
    mesh.owner()[f] as usize
}

/// `dev2(A) = A − (2/3) tr(A) I`.
fn dev2(a: &Mat3) -> Mat3 {
    a - Mat3::identity() * (2.0 / 3.0 * a.trace())
}

/// `S · T` as OpenFOAM's `Sf & T`: `(S·T)_j = S_i T_ij`.
fn s_dot_t(s: &Vec3, t: &Mat3) -> Vec3 {
    t.transpose() * s
}

/// The momentum matrix (same coefficients for every component) and its source (one vector per
/// cell, without the pressure gradient), as `UEqn` before `== −∇p`.
pub fn assemble(mesh: &Mesh, geo: &FvGeometry, topo: &LduTopology, inp: &MomentumInputs) -> (LduMatrix, Vec<Vec3>) {
    let ni = geo.n_internal;
    let nf = mesh.n_faces();
    let sf = mesh.face_areas();
    let alpha_nu: Vec<f64> = inp.alpha.iter().zip(inp.nu_eff).map(|(a, nu)| a * nu).collect();
    let need_grad = geo.corrected() || inp.viscous == ViscousForm::Full;
    let grad_u: &[Mat3] = inp.grad_u;
    assert!(!need_grad || grad_u.len() == mesh.n_cells(), "momentum: grad U not given");

    // Boundary values of grad U, as gaussGrad corrects them: the cell's gradient with its
    // normal part replaced by the patch's snGrad.
    let grad_b = |f: usize| -> Mat3 {
        let c = mesh.owner()[f] as usize;
        let g = grad_u[c];
        let n = sf[f] / geo.mag_sf[f];
        let sn = match inp.u_bc.kind(f) {
            FaceKind::Fixed => (inp.u_bc.value(f) - inp.u_old[c]) * geo.delta_coeffs[f],
            _ => Vec3::zeros(),
        };
        let ng: Vec3 = g.transpose() * n;
        g + n * (sn - ng).transpose()
    };
    let stress = |g: &Mat3, an: f64| -> Mat3 { dev2(&g.transpose()) * an };

    // Internal faces: coefficients and the explicit flux leaving the owner.
    let face: Vec<(f64, f64, Vec3)> = (0..ni)
        .into_par_iter()
        .with_min_len(CHUNK)
        .map(|f| {
            let (o, n) = (topo.owner[f] as usize, topo.neighbour[f] as usize);
            let flux = inp.alpha_phi[f];
            let w = match inp.convection {
                Convection::Linear => geo.weights[f],
                Convection::Upwind | Convection::LinearUpwindV => {
                    if flux >= 0.0 {
                        1.0
                    } else {
                        0.0
                    }
                }
            };
            let gamma_mag_sf = geo.interp(f, alpha_nu[o], alpha_nu[n]) * geo.mag_sf[f];
            let lap = geo.delta_coeffs[f] * gamma_mag_sf;
            let conv_lower = -w * flux;
            let conv_upper = conv_lower + flux;
            let mut explicit = Vec3::zeros();
            if !inp.conv_corr.is_empty() {
                // fvm::div's explicit part: source −= φ_f · correction_f (out of the owner).
                explicit -= inp.conv_corr[f] * flux;
            }
            if need_grad {
                let gf = geo.interp(f, grad_u[o], grad_u[n]);
                if geo.corrected() {
                    // −laplacian: the correction γ|S| k·(∇U)_f goes to the source.
                    explicit += (gf.transpose() * geo.corr_vecs[f]) * gamma_mag_sf;
                }
                if inp.viscous == ViscousForm::Full {
                    let tf = geo.interp(f, stress(&grad_u[o], alpha_nu[o]), stress(&grad_u[n], alpha_nu[n]));
                    explicit += s_dot_t(&sf[f], &tf);
                }
            }
            (conv_upper - lap, conv_lower - lap, explicit)
        })
        .collect();

    // Boundary faces: diagonal and source contributions.
    let bface: Vec<(f64, Vec3)> = (ni..nf)
        .into_par_iter()
        .with_min_len(CHUNK)
        .map(|f| {
            let c = mesh.owner()[f] as usize;
            let flux = inp.alpha_phi[f];
            // α on the boundary is zero-gradient; ν_eff the patch value (wall function on walls).
            let alpha_nu_b = inp.alpha[c] * inp.nu_eff_b[f - ni];
            let gamma_mag_sf = alpha_nu_b * geo.mag_sf[f];
            let mut extra = Vec3::zeros();
            if inp.viscous == ViscousForm::Full && inp.u_bc.kind(f) != FaceKind::Empty {
                extra = s_dot_t(&sf[f], &stress(&grad_b(f), alpha_nu_b));
            }
            match inp.u_bc.kind(f) {
                FaceKind::Fixed => {
                    let ub = inp.u_bc.value(f);
                    let lap = gamma_mag_sf * geo.delta_coeffs[f];
                    (lap, ub * lap - ub * flux + extra)
                }
                FaceKind::ZeroGradient => (flux, extra),
                _ => (0.0, Vec3::zeros()),
            }
        })
        .collect();

    let mut m = LduMatrix::zeros(topo);
    m.upper.par_iter_mut().zip(&face).for_each(|(u, fc)| *u = fc.0);
    m.lower.par_iter_mut().zip(&face).for_each(|(l, fc)| *l = fc.1);
    let rdt = 1.0 / inp.dt;
    let cells: Vec<(f64, Vec3)> = (0..mesh.n_cells())
        .into_par_iter()
        .with_min_len(CHUNK)
        .map(|c| {
            let v = mesh.cell_volumes()[c];
            let mut d = rdt * inp.alpha[c] * v;
            let mut b = inp.u_old[c] * (rdt * inp.alpha_old[c] * v);
            for &f in mesh.cell_faces(c) {
                let f = f as usize;
                if f < ni {
                    if topo.owner[f] as usize == c {
                        d -= face[f].1;
                        b += face[f].2;
                    } else {
                        d -= face[f].0;
                        b -= face[f].2;
                    }
                } else {
                    d += bface[f - ni].0;
                    b += bface[f - ni].1;
                }
            }
            if inp.bounded {
                // − fvm::Sp(Σ_f αφ_f / V, U): the diagonal loses the net outflow.
                for &f in mesh.cell_faces(c) {
                    let f = f as usize;
                    let out = if topo_owner(mesh, f) == c { inp.alpha_phi[f] } else { -inp.alpha_phi[f] };
                    d -= out;
                }
            }
            d += v * inp.ksl[c] / inp.rho;
            b += inp.sexp[c] * (v / inp.rho);
            (d, b)
        })
        .collect();
    m.diag = cells.iter().map(|x| x.0).collect();
    (m, cells.into_iter().map(|x| x.1).collect())
}
