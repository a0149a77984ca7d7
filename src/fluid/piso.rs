//! [`FluidSolver`]: one PISO time step (PIMPLE with one outer corrector), as icoFoam /
//! demPimpleFoam: momentum predictor, then `nCorrectors` pressure corrections with the
//! OpenFOAM face-flux interpolation (`phiHbyA = S·(HbyA)_f + (1/A)_f ddtCorr`), which couples
//! pressure and velocity on the collocated grid without checkerboarding.

use rayon::prelude::*;

use super::bc::{BoundaryField, FaceKind};
use super::deflation::{laplacian_weights, DeflatedPcg};
use super::fv::{gauss_sum, grad_scalar, FvGeometry};
use super::krylov::{bicgstab, pcg, Preconditioner, SolveStats};
use super::ldu::{LduMatrix, LduTopology, CHUNK};
use super::momentum::{assemble, MomentumInputs};
use super::gradient::{grad_u, linear_upwind_v_correction};
use super::settings::{Convection, FluidSettings, PressureSolver, ViscousForm};
use super::turbulence::{FlowState, RealizableKE, TurbulenceReport};
use super::FluidError;
use crate::math::{Mat3, Vec3};
use crate::mesh::Mesh;

/// What one time step did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StepReport {
    /// Time at the end of the step (s).
    pub time: f64,
    /// Momentum solves, per component (x, y, z; a component normal to an `empty` patch is not solved).
    pub u: [SolveStats; 3],
    /// Pressure solves, in order.
    pub p: Vec<SolveStats>,
    /// Δt times the volume-weighted mean |∂α/∂t + ∇·(αφ)| after the step (OpenFOAM's "sum local").
    pub continuity_error: f64,
    /// Largest Courant number `½ Δt Σ|φ|/V` at the start of the step.
    pub courant_max: f64,
    /// The k and ε solves, when turbulent.
    pub turbulence: Option<TurbulenceReport>,
}

/// The fluid state and everything needed to advance it.
pub struct FluidSolver {
    /// The mesh.
    pub mesh: Mesh,
    geo: FvGeometry,
    topo: LduTopology,
    /// The settings read from the case.
    pub settings: FluidSettings,
    /// Velocity per cell (m/s).
    pub u: Vec<Vec3>,
    /// Velocity boundary conditions and face values.
    pub u_bc: BoundaryField<Vec3>,
    /// Kinematic pressure p/ρ per cell (m²/s²), as icoFoam's and pimpleFoam's `p`.
    pub p: Vec<f64>,
    /// Pressure boundary conditions and face values.
    pub p_bc: BoundaryField<f64>,
    /// Volumetric face flux φ (m³/s) on every face (0 on `empty` faces); out of the owner.
    pub phi: Vec<f64>,
    /// Fluid volume fraction α_f per cell (default 1).
    pub alpha: Vec<f64>,
    alpha_old: Vec<f64>,
    /// Particle drag coefficient K_sl per cell (kg m⁻³ s⁻¹), implicit in momentum.
    pub ksl: Vec<f64>,
    /// Explicit particle source S_exp per cell (N/m³).
    pub sexp: Vec<Vec3>,
    /// The pressure term is -α_f ∇p instead of -∇p ([`FluidSolver::set_alpha_pressure`]).
    alpha_pressure: bool,
    /// The turbulence model (None: laminar).
    pub turbulence: Option<RealizableKE>,
    /// Current time (s).
    pub time: f64,
    /// Time steps taken.
    pub steps: usize,
    solve_dirs: [bool; 3],
    /// The deflated pressure solvers' mesh-only set-up, one per `coarseCells` in use.
    deflation: Vec<DeflatedPcg>,
}

impl FluidSolver {
    /// A solver for `mesh` with the given fields; φ is computed from `u` (`fvc::flux(U)`).
    pub fn new(
        mesh: Mesh,
        settings: FluidSettings,
        u: Vec<Vec3>,
        mut u_bc: BoundaryField<Vec3>,
        p: Vec<f64>,
        mut p_bc: BoundaryField<f64>,
    ) -> Result<Self, FluidError> {
        let n = mesh.n_cells();
        for (what, len) in [("U", u.len()), ("p", p.len())] {
            if len != n {
                return Err(FluidError::Size {
                    what: if what == "U" { "U" } else { "p" },
                    found: len,
                    expected: n,
                });
            }
        }
        let geo = FvGeometry::new(&mesh, settings.sn_grad);
        let topo = LduTopology::new(&mesh);
        u_bc.correct(&u);
        p_bc.correct(&p);
        // An `empty` patch removes the direction of its normal (OpenFOAM's solutionD).
        let mut solve_dirs = [true; 3];
        for (k, kind) in u_bc.kinds.iter().enumerate() {
            if *kind == FaceKind::Empty {
                let f = k + u_bc.n_internal;
                let nrm = mesh.face_areas()[f] / geo.mag_sf[f].max(1e-300);
                for (d, s) in solve_dirs.iter_mut().enumerate() {
                    if nrm[d].abs() > 0.5 {
                        *s = false;
                    }
                }
            }
        }
        if settings.p_ref.0 >= n {
            return Err(FluidError::Case {
                file: "system/fvSolution".into(),
                message: format!("pRefCell {} is not a cell (the mesh has {n})", settings.p_ref.0),
            });
        }
        let time = settings.start_time;
        let mut s = Self {
            mesh,
            geo,
            topo,
            settings,
            u,
            u_bc,
            p,
            p_bc,
            phi: Vec::new(),
            alpha: vec![1.0; n],
            alpha_old: vec![1.0; n],
            ksl: vec![0.0; n],
            sexp: vec![Vec3::zeros(); n],
            alpha_pressure: false,
            turbulence: None,
            time,
            steps: 0,
            solve_dirs,
            deflation: Vec::new(),
        };
        s.phi = s.flux(&s.u, &s.u_bc);
        // Aggregation errors surface at set-up rather than at the first pressure solve.
        for method in [s.settings.p_method, s.settings.p_final_method] {
            s.deflated_pcg(method)?;
        }
        Ok(s)
    }

    /// Turns on the turbulence model and computes its ν_t from the current fields
    /// (pimpleFoam's `turbulence->validate()`).
    pub fn set_turbulence(&mut self, mut model: RealizableKE) {
        let g = self.grad_u(&self.u, &self.u_bc);
        model.correct_nut(&FlowState {
            mesh: &self.mesh,
            geo: &self.geo,
            topo: &self.topo,
            u: &self.u,
            u_bc: &self.u_bc,
            grad_u: &g,
            phi: &self.phi,
            nu: self.settings.nu,
            dt: self.settings.dt,
        });
        self.turbulence = Some(model);
    }

    /// Makes the momentum equation's pressure term -α_f ∇p (`true`, the particles feel the
    /// pressure-gradient force -V_p ∇p and its reaction is this term's (1 - α_f) ∇p part, as
    /// demPimpleFoam with such an engine: docs/coupling.md "Pressure") or -∇p (`false`, the
    /// default). The factor enters the predictor, the pressure equation's face coefficient
    /// (α_f r_AU interpolated) and the cell velocity's correction alike, so the cell velocities
    /// and the fluxes stay consistent (Rhie-Chow) whatever α_f is.
    pub fn set_alpha_pressure(&mut self, on: bool) {
        self.alpha_pressure = on;
    }

    /// ∇p (m/s², kinematic) per cell, Gauss linear (`fvc::grad(p)` with the default scheme).
    pub fn grad_p(&self) -> Vec<Vec3> {
        grad_scalar(&self.mesh, &self.geo, &self.topo, &self.p, &self.p_bc)
    }

    /// The face geometry.
    pub fn geometry(&self) -> &FvGeometry {
        &self.geo
    }

    /// ∇U with the case's `grad(U)` scheme.
    pub fn grad_u(&self, u: &[Vec3], bc: &BoundaryField<Vec3>) -> Vec<Mat3> {
        grad_u(&self.mesh, &self.geo, &self.topo, u, bc, self.settings.grad_u)
    }

    /// `S_f · U_f` on every face (linear interpolation inside, boundary values outside, 0 on empty faces).
    fn flux(&self, u: &[Vec3], bc: &BoundaryField<Vec3>) -> Vec<f64> {
        let uf = self.geo.interpolate(&self.topo, u, bc);
        let sf = self.mesh.face_areas();
        (0..self.mesh.n_faces())
            .into_par_iter()
            .with_min_len(CHUNK)
            .map(|f| {
                if bc.kind(f) == FaceKind::Empty {
                    0.0
                } else {
                    sf[f].dot(&uf[f])
                }
            })
            .collect()
    }

    /// Sets α_f for the next step (the current values become the old level of ∂α/∂t).
    pub fn set_void_fraction(&mut self, alpha: &[f64]) -> Result<(), FluidError> {
        if alpha.len() != self.alpha.len() {
            return Err(FluidError::Size {
                what: "alpha",
                found: alpha.len(),
                expected: self.alpha.len(),
            });
        }
        self.alpha_old.clone_from(&self.alpha);
        self.alpha.copy_from_slice(alpha);
        Ok(())
    }

    /// Sets the particle source for the next steps: K_sl (kg m⁻³ s⁻¹) and S_exp (N/m³) per cell.
    pub fn set_particle_source(&mut self, ksl: &[f64], sexp: &[Vec3]) -> Result<(), FluidError> {
        let n = self.alpha.len();
        if ksl.len() != n {
            return Err(FluidError::Size {
                what: "Ksl",
                found: ksl.len(),
                expected: n,
            });
        }
        if sexp.len() != n {
            return Err(FluidError::Size {
                what: "Sexp",
                found: sexp.len(),
                expected: n,
            });
        }
        if self.settings.rho.is_none() && (ksl.iter().any(|&k| k != 0.0) || sexp.iter().any(|s| s != &Vec3::zeros())) {
            // Ksl and Sexp are divided by rho: a guessed density would scale the particles'
            // momentum exchange silently (1000× for water with rho 1).
            return Err(FluidError::Case {
                file: "constant/transportProperties".into(),
                message: "no `rho` (fluid density, kg/m³, e.g. `rho [1 -3 0 0 0 0 0] 998.2;`): the particle source needs it".into(),
            });
        }
        self.ksl.copy_from_slice(ksl);
        self.sexp.copy_from_slice(sexp);
        Ok(())
    }

    /// Advances one time step of `settings.dt`.
    pub fn step(&mut self) -> Result<StepReport, FluidError> {
        let st = self.settings.clone();
        let (dt, n, ni) = (st.dt, self.mesh.n_cells(), self.geo.n_internal);
        let vol = self.mesh.cell_volumes().to_vec();
        let mut report = StepReport::default();

        // Mixed (inletOutlet) patches follow the flux at the start of the step, as the
        // fvMatrix constructor's updateCoeffs.
        let (phi0, u0) = (self.phi.clone(), self.u.clone());
        self.u_bc.update_mixed(&phi0, &u0, |_, _, _| None);
        let u_old = self.u.clone();
        let u_old_bc = self.u_bc.clone();
        let need_grad = self.geo.corrected() || st.viscous == ViscousForm::Full || st.convection == Convection::LinearUpwindV;
        let grad_u0 = if need_grad { self.grad_u(&u_old, &u_old_bc) } else { Vec::new() };
        let (nu_eff, nu_eff_b) = match &self.turbulence {
            Some(t) => t.nu_eff(st.nu),
            None => (vec![st.nu; n], vec![st.nu; self.mesh.n_faces() - ni]),
        };
        let phi_old = self.phi.clone();
        let alpha_bc = self.u_bc.zero_gradient_like(&self.alpha);
        let alpha_f = self.geo.interpolate(&self.topo, &self.alpha, &alpha_bc);
        let alpha_phi: Vec<f64> = self.phi.iter().zip(&alpha_f).map(|(p, a)| p * a).collect();
        report.courant_max = gauss_abs_sum(&self.mesh, &self.phi)
            .iter()
            .zip(&vol)
            .map(|(s, v)| 0.5 * s / v * dt)
            .fold(0.0, f64::max);

        let conv_corr = if st.convection == Convection::LinearUpwindV {
            linear_upwind_v_correction(&self.mesh, &self.geo, &u_old, &grad_u0, &alpha_phi)
        } else {
            Vec::new()
        };
        let (m, b) = assemble(
            &self.mesh,
            &self.geo,
            &self.topo,
            &MomentumInputs {
                u_old: &u_old,
                u_bc: &u_old_bc,
                alpha_phi: &alpha_phi,
                alpha: &self.alpha,
                alpha_old: &self.alpha_old,
                ksl: &self.ksl,
                sexp: &self.sexp,
                grad_u: &grad_u0,
                nu_eff: &nu_eff,
                nu_eff_b: &nu_eff_b,
                // Without `rho` the particle source is zero (set_particle_source): any value
                // divides it alike.
                rho: st.rho.unwrap_or(1.0),
                dt,
                convection: st.convection,
                bounded: st.bounded_u,
                conv_corr: &conv_corr,
                viscous: st.viscous,
            },
        );

        if st.momentum_predictor {
            let gp = grad_scalar(&self.mesh, &self.geo, &self.topo, &self.p, &self.p_bc);
            for d in 0..3 {
                if !self.solve_dirs[d] {
                    continue;
                }
                let rhs: Vec<f64> = (0..n).map(|c| b[c][d] - self.pressure_factor(c) * gp[c][d] * vol[c]).collect();
                let mut x: Vec<f64> = self.u.iter().map(|u| u[d]).collect();
                report.u[d] = bicgstab(&m, &self.topo, &rhs, &mut x, &st.u_solver);
                for (u, xv) in self.u.iter_mut().zip(&x) {
                    u[d] = *xv;
                }
            }
            self.u_bc.correct(&self.u);
        }

        let r_au: Vec<f64> = vol.iter().zip(&m.diag).map(|(v, d)| v / d).collect();
        let r_au_bc = alpha_bc.zero_gradient_like(&r_au);
        let r_au_f = self.geo.interpolate(&self.topo, &r_au, &r_au_bc);
        // The pressure term's coefficient: r_AU, times α_f with `alpha_pressure`.
        let alpha_scaled = self.alpha_pressure.then(|| {
            let r_aup: Vec<f64> = r_au.iter().zip(&self.alpha).map(|(r, a)| r * a).collect();
            let bc = alpha_bc.zero_gradient_like(&r_aup);
            let f = self.geo.interpolate(&self.topo, &r_aup, &bc);
            (r_aup, f)
        });
        let (r_aup, r_aup_f) = match &alpha_scaled {
            Some((c, f)) => (c.as_slice(), f.as_slice()),
            None => (r_au.as_slice(), r_au_f.as_slice()),
        };
        let has_p_fixed = self.p_bc.any_fixed();
        // ddtCorr of the step: (φ⁰ − S·U⁰_f)/Δt weighted by OpenFOAM's ddtCouplingCoeff, zero on
        // fixed-value velocity patches. It does not change between the corrections.
        let u_old_f = self.flux(&u_old, &u_old_bc);
        let ddt_corr: Vec<f64> = (0..self.mesh.n_faces())
            .map(|f| {
                // ddtCouplingCoeff is zero where U's patch fixes its value (fixesValue()).
                if f >= ni && (self.u_bc.fixes[f - ni] || self.u_bc.kind(f) == FaceKind::Empty) {
                    return 0.0;
                }
                let corr = phi_old[f] - u_old_f[f];
                let coeff = 1.0 - (corr.abs() / (phi_old[f].abs() + 1e-15)).min(1.0);
                coeff * corr / dt
            })
            .collect();

        for corr in 0..st.n_correctors {
            // HbyA = (b − Σ a_n U_n) / a_P, with U's fixed values on its fixed patches.
            let hbya: Vec<Vec3> = (0..n)
                .into_par_iter()
                .with_min_len(CHUNK)
                .map(|c| {
                    let mut h = b[c];
                    let (a0, a1) = (self.topo.offsets[c] as usize, self.topo.offsets[c + 1] as usize);
                    for k in a0..a1 {
                        let f = self.topo.faces[k] as usize;
                        let coef = if self.topo.is_owner[k] { m.upper[f] } else { m.lower[f] };
                        h -= self.u[self.topo.cols[k] as usize] * coef;
                    }
                    h * (r_au[c] / vol[c])
                })
                .collect();
            // constrainHbyA: U's values on patches that are not assignable (fixed for good).
            let mut hbya_bc = self.u_bc.clone();
            for k in 0..hbya_bc.values.len() {
                if !hbya_bc.fixes[k] {
                    hbya_bc.values[k] = hbya[hbya_bc.owners[k] as usize];
                }
            }
            let flux_h = self.flux(&hbya, &hbya_bc);
            let phi_hbya: Vec<f64> = (0..self.mesh.n_faces())
                .map(|f| flux_h[f] + r_au_f[f] * ddt_corr[f])
                .collect();

            for nonorth in 0..=st.n_non_orth {
                let last = corr + 1 == st.n_correctors && nonorth == st.n_non_orth;
                let (pm, pb, corr_flux) = self.pressure_matrix(&alpha_f, r_aup_f, &phi_hbya, has_p_fixed, &vol);
                let controls = if last { st.p_final_solver } else { st.p_solver };
                let method = if last { st.p_final_method } else { st.p_method };
                let stats = match self.deflated_pcg(method)? {
                    None => pcg(&pm, &self.topo, &pb, &mut self.p, &controls, Preconditioner::Dic),
                    Some(k) => self.deflation[k].solve(&pm, &self.topo, &pb, &mut self.p, &controls, Preconditioner::Dic)?,
                };
                report.p.push(stats);
                self.p_bc.correct(&self.p);
                if nonorth == st.n_non_orth {
                    // φ = φ_HbyA − (flux of the pressure equation)/α_f.
                    let own = &self.topo.owner;
                    let nei = &self.topo.neighbour;
                    for f in 0..self.mesh.n_faces() {
                        let g = alpha_f[f] * r_aup_f[f] * self.geo.mag_sf[f] * self.geo.delta_coeffs[f];
                        let pflux = if f < ni {
                            g * (self.p[nei[f] as usize] - self.p[own[f] as usize]) + corr_flux[f]
                        } else {
                            match self.p_bc.kind(f) {
                                FaceKind::Fixed => g * (self.p_bc.value(f) - self.p[self.mesh.owner()[f] as usize]),
                                _ => 0.0,
                            }
                        };
                        self.phi[f] = if self.p_bc.kind(f) == FaceKind::Empty {
                            0.0
                        } else {
                            phi_hbya[f] - pflux / alpha_f[f]
                        };
                    }
                }
            }
            let gp = grad_scalar(&self.mesh, &self.geo, &self.topo, &self.p, &self.p_bc);
            self.u
                .par_iter_mut()
                .enumerate()
                .for_each(|(c, u)| *u = hbya[c] - gp[c] * r_aup[c]);
            self.u_bc.correct(&self.u);
        }

        if self.turbulence.is_some() {
            let g = self.grad_u(&self.u, &self.u_bc);
            let fs = FlowState {
                mesh: &self.mesh,
                geo: &self.geo,
                topo: &self.topo,
                u: &self.u,
                u_bc: &self.u_bc,
                grad_u: &g,
                phi: &self.phi,
                nu: st.nu,
                dt,
            };
            if let Some(t) = self.turbulence.as_mut() {
                report.turbulence = Some(t.correct(&fs));
            }
        }

        // Continuity error of the volume-averaged equation.
        let aphi: Vec<f64> = self.phi.iter().zip(&alpha_f).map(|(p, a)| p * a).collect();
        let div = gauss_sum(&self.mesh, &self.p_bc, |f| aphi[f]);
        let total_v: f64 = vol.iter().sum();
        report.continuity_error = dt
            * (0..n)
                .map(|c| ((self.alpha[c] - self.alpha_old[c]) / dt + div[c]).abs() * vol[c])
                .sum::<f64>()
            / total_v;

        self.time += dt;
        self.steps += 1;
        // The next step's ∂α/∂t is zero unless new α_f is set.
        self.alpha_old.clone_from(&self.alpha);
        report.time = self.time;
        if !self.u.iter().all(|u| u.iter().all(|x| x.is_finite())) || !self.p.iter().all(|x| x.is_finite()) {
            return Err(FluidError::Diverged { time: self.time });
        }
        Ok(report)
    }

    /// The index in `self.deflation` of the set-up for `method` (built at the first call), or
    /// None for plain PCG.
    fn deflated_pcg(&mut self, method: PressureSolver) -> Result<Option<usize>, FluidError> {
        let PressureSolver::DeflatedPcg { coarse_cells } = method else { return Ok(None) };
        if let Some(k) = self.deflation.iter().position(|d| d.coarse_cells() == coarse_cells) {
            return Ok(Some(k));
        }
        self.deflation
            .push(DeflatedPcg::new(&self.topo, &laplacian_weights(&self.geo), coarse_cells)?);
        Ok(Some(self.deflation.len() - 1))
    }

    /// The pressure equation `−∇·(α_f (1/A)_f ∇p) = −∂α/∂t − ∇·(α_f φ_HbyA)` (the negated
    /// Laplacian, positive definite), with the reference level if no patch fixes p; returns the
    /// matrix, the source and the explicit non-orthogonal flux per internal face.
    /// The factor of the pressure term in cell `c`: α_f with `alpha_pressure`, else 1.
    fn pressure_factor(&self, c: usize) -> f64 {
        if self.alpha_pressure {
            self.alpha[c]
        } else {
            1.0
        }
    }

    /// The pressure equation with the face coefficient α_f r_f (`r_au_f`: r_AU, or α_f r_AU
    /// interpolated with `alpha_pressure`).
    fn pressure_matrix(
        &self,
        alpha_f: &[f64],
        r_au_f: &[f64],
        phi_hbya: &[f64],
        has_p_fixed: bool,
        vol: &[f64],
    ) -> (LduMatrix, Vec<f64>, Vec<f64>) {
        let ni = self.geo.n_internal;
        let dt = self.settings.dt;
        let gamma_mag_sf: Vec<f64> = (0..self.mesh.n_faces())
            .map(|f| alpha_f[f] * r_au_f[f] * self.geo.mag_sf[f])
            .collect();
        let corr_flux: Vec<f64> = if self.geo.corrected() {
            let gp = grad_scalar(&self.mesh, &self.geo, &self.topo, &self.p, &self.p_bc);
            (0..ni)
                .into_par_iter()
                .with_min_len(CHUNK)
                .map(|f| {
                    let g = self
                        .geo
                        .interp(f, gp[self.topo.owner[f] as usize], gp[self.topo.neighbour[f] as usize]);
                    gamma_mag_sf[f] * self.geo.corr_vecs[f].dot(&g)
                })
                .collect()
        } else {
            vec![0.0; ni]
        };
        let mut m = LduMatrix::zeros(&self.topo);
        for f in 0..ni {
            let c = -gamma_mag_sf[f] * self.geo.delta_coeffs[f];
            m.upper[f] = c;
            m.lower[f] = c;
        }
        let rows: Vec<(f64, f64)> = (0..self.mesh.n_cells())
            .into_par_iter()
            .with_min_len(CHUNK)
            .map(|c| {
                let mut d = 0.0;
                let mut b = -vol[c] * (self.alpha[c] - self.alpha_old[c]) / dt;
                for &f in self.mesh.cell_faces(c) {
                    let f = f as usize;
                    let own = self.mesh.owner()[f] as usize == c;
                    if f < ni {
                        d -= m.upper[f];
                        if own {
                            b += corr_flux[f] - alpha_f[f] * phi_hbya[f];
                        } else {
                            b -= corr_flux[f] - alpha_f[f] * phi_hbya[f];
                        }
                    } else {
                        match self.p_bc.kind(f) {
                            FaceKind::Empty => {}
                            kind => {
                                b -= alpha_f[f] * phi_hbya[f];
                                if kind == FaceKind::Fixed {
                                    let g = gamma_mag_sf[f] * self.geo.delta_coeffs[f];
                                    d += g;
                                    b += g * self.p_bc.value(f);
                                }
                            }
                        }
                    }
                }
                (d, b)
            })
            .collect();
        m.diag = rows.iter().map(|r| r.0).collect();
        let mut b: Vec<f64> = rows.iter().map(|r| r.1).collect();
        if !has_p_fixed {
            // fvMatrix::setReference: source += diag·p_ref, diag doubled.
            let (c, v) = self.settings.p_ref;
            b[c] += m.diag[c] * v;
            m.diag[c] += m.diag[c];
        }
        (m, b, corr_flux)
    }
}

/// `Σ_f |φ_f|` per cell, all faces.
fn gauss_abs_sum(mesh: &Mesh, phi: &[f64]) -> Vec<f64> {
    (0..mesh.n_cells())
        .map(|c| mesh.cell_faces(c).iter().map(|&f| phi[f as usize].abs()).sum())
        .collect()
}
