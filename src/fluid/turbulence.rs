//! [`RealizableKE`]: the realizable k-ε model of Shih et al. (1995) as OpenFOAM v1912's
//! `realizableKE` (`src/TurbulenceModels/turbulenceModels/RAS/realizableKE/realizableKE.C`),
//! with the standard wall functions of v1912 (`nutkWallFunction`, `epsilonWallFunction`,
//! `kqRWallFunction`, under `.../derivedFvPatchFields/wallFunctions/`).
//!
//! Per step, after the pressure corrections (pimpleFoam's `turbulence->correct()`):
//! - `S = dev(symm ∇U)`, `S2 = 2|S|²`, `|S| = √S2`, `η = |S| k/ε`, `C1 = max(η/(5 + η), 0.43)`,
//!   `G = ν_t (∇U : dev(∇U + ∇Uᵀ))`;
//! - wall cells: `ε = Σ_w C_μ^0.75 k^1.5/(κ y)`, `G = Σ_w (ν_t,w + ν)|∂U/∂n| C_μ^0.25 √k/(κ y)`
//!   with `w = 1/(wall faces of the cell)`; ε fixed there (`setValues`);
//! - `∂ε/∂t + ∇·(φε) − ∇·((ν + ν_t/σ_ε)∇ε) = C1 |S| ε − C2 ε²/(k + √(νε))`;
//! - `∂k/∂t + ∇·(φk) − ∇·((ν + ν_t/σ_k)∇k) = G − (2/3)(∇·φ) k − ε`;
//! - `ν_t = C_μ k²/ε`, `C_μ = 1/(A0 + A_s U* k/ε)`, `A_s = √6 cos(φ_s)`,
//!   `φ_s = ⅓ acos(√6 W)`, `W = 2√2 ((S·S):S)/(|S| S2)`, `U* = √(S2/2 + |skew ∇U|²)`;
//!   walls: `ν_t = ν (y⁺κ/ln(E y⁺) − 1)` for `y⁺ = C_μ^0.25 y √k/ν > y⁺_lam`, else 0.
//!
//! The k and ε equations carry no α (demPimpleFoam leaves the turbulence model unchanged).

use super::bc::{BcRule, BoundaryField, FaceKind};
use super::fv::FvGeometry;
use super::gradient::{grad_s, GradScheme};
use super::krylov::{bicgstab, SolveStats, SolverControls};
use super::ldu::{LduMatrix, LduTopology};
use crate::math::{Mat3, Vec3};
use crate::mesh::Mesh;

/// Model coefficients (`realizableKECoeffs`), OpenFOAM's defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeCoeffs {
    /// A0 (4.0).
    pub a0: f64,
    /// C2 (1.9).
    pub c2: f64,
    /// σ_k (1.0).
    pub sigma_k: f64,
    /// σ_ε (1.2).
    pub sigma_eps: f64,
}

impl Default for KeCoeffs {
    fn default() -> Self {
        Self {
            a0: 4.0,
            c2: 1.9,
            sigma_k: 1.0,
            sigma_eps: 1.2,
        }
    }
}

/// What one turbulence correction did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TurbulenceReport {
    /// ε solve.
    pub epsilon: SolveStats,
    /// k solve.
    pub k: SolveStats,
}

/// The realizable k-ε state: k (m²/s²), ε (m²/s³), ν_t (m²/s) per cell, their boundary fields.
#[derive(Debug, Clone)]
pub struct RealizableKE {
    /// Turbulent kinetic energy per cell (m²/s²).
    pub k: Vec<f64>,
    /// Its boundary field.
    pub k_bc: BoundaryField<f64>,
    /// Dissipation rate per cell (m²/s³).
    pub epsilon: Vec<f64>,
    /// Its boundary field.
    pub eps_bc: BoundaryField<f64>,
    /// Turbulent viscosity per cell (m²/s).
    pub nut: Vec<f64>,
    /// Its boundary field (wall-function values on walls).
    pub nut_bc: BoundaryField<f64>,
    /// Coefficients.
    pub coeffs: KeCoeffs,
    /// Linear-solver controls of k and ε (`kFinal`, `epsilonFinal` under PIMPLE).
    pub k_solver: SolverControls,
    /// ε's controls.
    pub eps_solver: SolverControls,
    /// Lower bounds (`kMin`, `epsilonMin`; OpenFOAM's default SMALL = 1e-15).
    pub k_min: f64,
    /// `epsilonMin`.
    pub eps_min: f64,
    /// Convection `bounded Gauss upwind` (true) or `Gauss upwind`.
    pub bounded: bool,
    /// Wall faces (mesh ids) of `epsilonWallFunction` patches, their wall distance y (m) and
    /// corner weight (1 / wall faces of the owner cell).
    wall_faces: Vec<(usize, f64, f64)>,
    /// (Cμ, κ, E, y⁺_lam) of the `nutkWallFunction` (one set for all walls).
    log_law: (f64, f64, f64, f64),
    /// Wall distance of each face of a `wall` patch (`nearWallDist`), mesh face id → m.
    y_wall: std::collections::HashMap<usize, f64>,
}

/// `y` of wall face `f`: OpenFOAM's nearWallDist on `wall` patches, else the normal distance
/// of the owner's centre (OpenFOAM would give 0 there: wall functions need `wall` patches).
fn wall_y(mesh: &Mesh, geo: &FvGeometry, y_wall: &std::collections::HashMap<usize, f64>, f: usize) -> f64 {
    y_wall.get(&f).copied().unwrap_or_else(|| {
        let c = mesh.owner()[f] as usize;
        let n = mesh.face_areas()[f] / geo.mag_sf[f].max(1e-300);
        n.dot(&(mesh.face_centres()[f] - mesh.cell_centres()[c])).abs()
    })
}

/// OpenFOAM's `nutWallFunction::yPlusLam`: the intersection of the viscous and log layers.
pub fn y_plus_lam(kappa: f64, e: f64) -> f64 {
    let mut ypl = 11.0;
    for _ in 0..10 {
        ypl = (e * ypl).max(1.0).ln() / kappa;
    }
    ypl
}

fn dev(a: &Mat3) -> Mat3 {
    a - Mat3::identity() * (a.trace() / 3.0)
}
fn symm(a: &Mat3) -> Mat3 {
    (a + a.transpose()) * 0.5
}
fn dcontract(a: &Mat3, b: &Mat3) -> f64 {
    a.component_mul(b).sum()
}

/// `1/(A0 + A_s U* k/ε)` for one gradient (rCmu of realizableKE.C).
fn r_cmu(a0: f64, g: &Mat3, k: f64, eps: f64) -> f64 {
    let s = dev(&symm(g));
    let s2 = 2.0 * s.norm_squared();
    let mag_s = s2.sqrt();
    let w = 2.0 * 2f64.sqrt() * dcontract(&(s * s), &s) / (mag_s * s2 + 1e-15);
    let phis = (1.0 / 3.0) * (6f64.sqrt() * w).clamp(-1.0, 1.0).acos();
    let a_s = 6f64.sqrt() * phis.cos();
    let skew = (g - g.transpose()) * 0.5;
    let us = (s2 / 2.0 + skew.norm_squared()).sqrt();
    1.0 / (a0 + a_s * us * k / eps)
}

/// The gradient on each boundary face as `gaussGrad::correctBoundaryConditions` leaves it: the
/// owner's gradient with its normal part replaced by the patch's snGrad.
pub fn boundary_grad_u(mesh: &Mesh, geo: &FvGeometry, grad: &[Mat3], u: &[Vec3], u_bc: &BoundaryField<Vec3>) -> Vec<Mat3> {
    let ni = geo.n_internal;
    (ni..mesh.n_faces())
        .map(|f| {
            let c = mesh.owner()[f] as usize;
            let g = grad[c];
            let n = mesh.face_areas()[f] / geo.mag_sf[f].max(1e-300);
            let sn = match u_bc.kind(f) {
                FaceKind::Fixed => (u_bc.value(f) - u[c]) * geo.delta_coeffs[f],
                _ => Vec3::zeros(),
            };
            let ng: Vec3 = g.transpose() * n;
            g + n * (sn - ng).transpose()
        })
        .collect()
}

/// Inputs of one correction, the flow at the end of the step.
pub struct FlowState<'a> {
    /// The mesh and its geometry.
    pub mesh: &'a Mesh,
    /// Face geometry.
    pub geo: &'a FvGeometry,
    /// Matrix pattern.
    pub topo: &'a LduTopology,
    /// Velocity (m/s) and its boundary field.
    pub u: &'a [Vec3],
    /// Boundary field of `u`.
    pub u_bc: &'a BoundaryField<Vec3>,
    /// ∇U per cell with the case's `grad(U)` scheme.
    pub grad_u: &'a [Mat3],
    /// Face flux φ (m³/s), every face.
    pub phi: &'a [f64],
    /// Molecular viscosity ν (m²/s).
    pub nu: f64,
    /// Time step (s).
    pub dt: f64,
}

impl RealizableKE {
    /// A model with the given fields; `nut_bc` says which patches are walls with
    /// `nutkWallFunction`, `eps_bc` which carry `epsilonWallFunction`. ν_t is not yet computed
    /// (call [`RealizableKE::correct_nut`], pimpleFoam's `turbulence->validate()`).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        mesh: &Mesh,
        geo: &FvGeometry,
        k: Vec<f64>,
        mut k_bc: BoundaryField<f64>,
        epsilon: Vec<f64>,
        mut eps_bc: BoundaryField<f64>,
        nut_bc: BoundaryField<f64>,
        coeffs: KeCoeffs,
        solvers: (SolverControls, SolverControls),
        bounded: bool,
    ) -> Self {
        let ni = mesh.n_internal_faces();
        let mut log_law = (0.09, 0.41, 9.8, y_plus_lam(0.41, 9.8));
        for p in &nut_bc.patches {
            if let BcRule::NutkWall { cmu, kappa, e } = p.rule {
                log_law = (cmu, kappa, e, y_plus_lam(kappa, e));
            }
        }
        let mut count = vec![0u32; mesh.n_cells()];
        let mut faces = Vec::new();
        for p in &eps_bc.patches {
            if p.rule == BcRule::EpsilonWall {
                for f in p.start..p.start + p.n_faces {
                    count[mesh.owner()[f] as usize] += 1;
                    faces.push(f);
                }
            }
        }
        let y_wall = super::wall_dist::near_wall_dist(mesh);
        let wall_faces = faces
            .into_iter()
            .map(|f| {
                let c = mesh.owner()[f] as usize;
                (f, wall_y(mesh, geo, &y_wall, f), 1.0 / count[c] as f64)
            })
            .collect::<Vec<_>>();
        // epsilonWallFunction's constructor: zero gradient at start-up.
        for &(f, _, _) in &wall_faces {
            eps_bc.values[f - ni] = epsilon[mesh.owner()[f] as usize];
        }
        k_bc.correct(&k);
        let n = k.len();
        Self {
            k,
            k_bc,
            epsilon,
            eps_bc,
            nut: vec![0.0; n],
            nut_bc,
            coeffs,
            k_solver: solvers.0,
            eps_solver: solvers.1,
            k_min: 1e-15,
            eps_min: 1e-15,
            bounded,
            wall_faces,
            log_law,
            y_wall,
        }
    }

    /// ν + ν_t per cell and on every boundary face (m²/s).
    pub fn nu_eff(&self, nu: f64) -> (Vec<f64>, Vec<f64>) {
        (
            self.nut.iter().map(|t| t + nu).collect(),
            self.nut_bc.values.iter().map(|t| t + nu).collect(),
        )
    }

    /// ν_t from the current k, ε and ∇U (`correctNut`): cells and `calculated` patches
    /// `C_μ k²/ε`, `nutkWallFunction` patches the log law.
    pub fn correct_nut(&mut self, s: &FlowState) {
        let a0 = self.coeffs.a0;
        for c in 0..self.nut.len() {
            self.nut[c] = r_cmu(a0, &s.grad_u[c], self.k[c], self.epsilon[c]) * self.k[c].powi(2) / self.epsilon[c];
        }
        let gb = boundary_grad_u(s.mesh, s.geo, s.grad_u, s.u, s.u_bc);
        let ni = s.geo.n_internal;
        let (cmu, kappa, e, ypl) = self.log_law;
        let patches = self.nut_bc.patches.clone();
        for p in &patches {
            for f in p.start..p.start + p.n_faces {
                let b = f - ni;
                let c = self.nut_bc.owners[b] as usize;
                self.nut_bc.values[b] = match p.rule {
                    BcRule::Empty => 0.0,
                    BcRule::NutkWall { .. } => {
                        let y = wall_y(s.mesh, s.geo, &self.y_wall, f);
                        let yp = cmu.powf(0.25) * y * self.k[c].sqrt() / s.nu;
                        if ypl < yp {
                            s.nu * (yp * kappa / (e * yp).ln() - 1.0)
                        } else {
                            0.0
                        }
                    }
                    BcRule::ZeroGradient => self.nut[c],
                    BcRule::Fixed => self.nut_bc.values[b],
                    _ => {
                        let (kb, eb) = (self.k_bc.values[b], self.eps_bc.values[b]);
                        r_cmu(a0, &gb[b], kb, eb) * kb * kb / eb
                    }
                };
            }
        }
    }

    /// Evaluates the inflow conditions of k (intensity) and ε (mixing length) for the flux
    /// `phi` and the velocity boundary values, as their `updateCoeffs` (ε from the current k_b).
    fn update_inlets(&mut self, phi: &[f64], u_bc: &BoundaryField<Vec3>) {
        let ni = self.k_bc.n_internal;
        let ub = &u_bc.values;
        self.k_bc.update_mixed(phi, &self.k, |rule, _, f| match rule {
            BcRule::IntensityInlet { intensity } => Some(1.5 * intensity * intensity * ub[f - ni].norm_squared()),
            _ => None,
        });
        let kb = self.k_bc.values.clone();
        let cmu75 = 0.09f64.powf(0.75);
        self.eps_bc.update_mixed(phi, &self.epsilon, |rule, _, f| match rule {
            BcRule::MixingLengthInlet { length } => Some(cmu75 * kb[f - ni] * kb[f - ni].sqrt() / length),
            _ => None,
        });
    }

    /// One correction of ε, k and ν_t at the end of a step (pimpleFoam's `turbulence->correct()`).
    pub fn correct(&mut self, s: &FlowState) -> TurbulenceReport {
        let (mesh, n, ni) = (s.mesh, self.k.len(), s.geo.n_internal);
        let vol = mesh.cell_volumes();
        let div_u: Vec<f64> = (0..n)
            .map(|c| {
                mesh.cell_faces(c)
                    .iter()
                    .map(|&f| {
                        let f = f as usize;
                        if mesh.owner()[f] as usize == c {
                            s.phi[f]
                        } else {
                            -s.phi[f]
                        }
                    })
                    .sum::<f64>()
                    / vol[c]
            })
            .collect();
        let mut mag_s = vec![0.0; n];
        let mut g = vec![0.0; n];
        for c in 0..n {
            let gu = &s.grad_u[c];
            mag_s[c] = (2.0 * dev(&symm(gu)).norm_squared()).sqrt();
            g[c] = self.nut[c] * dcontract(gu, &dev(&(gu + gu.transpose())));
        }
        let eta: Vec<f64> = (0..n).map(|c| mag_s[c] * self.k[c] / self.epsilon[c]).collect();
        let c1: Vec<f64> = eta.iter().map(|e| (e / (5.0 + e)).max(0.43)).collect();

        // epsilonWallFunction::updateCoeffs: G and ε in the wall cells.
        let (cmu, kappa, _, _) = self.log_law;
        let (cmu25, cmu75) = (cmu.powf(0.25), cmu.powf(0.75));
        let mut g0 = vec![0.0; n];
        let mut e0 = vec![0.0; n];
        let mut wall_cell = vec![false; n];
        for &(f, y, w) in &self.wall_faces {
            let c = mesh.owner()[f] as usize;
            let kc = self.k[c];
            let mag_grad_uw = ((s.u_bc.value(f) - s.u[c]) * s.geo.delta_coeffs[f]).norm();
            e0[c] += w * cmu75 * kc.powf(1.5) / (kappa * y);
            g0[c] += w * (self.nut_bc.value(f) + s.nu) * mag_grad_uw * cmu25 * kc.sqrt() / (kappa * y);
            wall_cell[c] = true;
        }
        for &(f, _, _) in &self.wall_faces {
            let c = mesh.owner()[f] as usize;
            g[c] = g0[c];
            self.epsilon[c] = e0[c];
            self.eps_bc.values[f - ni] = e0[c];
        }
        self.update_inlets(s.phi, s.u_bc);

        // ε equation.
        let eps_old = self.epsilon.clone();
        let d_eps: Vec<f64> = self.nut.iter().map(|t| t / self.coeffs.sigma_eps + s.nu).collect();
        let d_eps_b: Vec<f64> = self.nut_bc.values.iter().map(|t| t / self.coeffs.sigma_eps + s.nu).collect();
        let su: Vec<f64> = (0..n).map(|c| c1[c] * mag_s[c] * self.epsilon[c]).collect();
        let sp: Vec<f64> = (0..n)
            .map(|c| self.coeffs.c2 * self.epsilon[c] / (self.k[c] + (s.nu * self.epsilon[c]).sqrt()))
            .collect();
        let (mut m, mut b) = scalar_transport(s, &self.epsilon, &eps_old, &self.eps_bc, &d_eps, &d_eps_b, &su, &sp, self.bounded);
        set_values(&mut m, &mut b, s.topo, &wall_cell, &self.epsilon);
        let mut x = self.epsilon.clone();
        let eps_stats = bicgstab(&m, s.topo, &b, &mut x, &self.eps_solver);
        self.epsilon = x;
        bound(mesh, &mut self.epsilon, self.eps_min);
        self.eps_bc.correct(&self.epsilon);

        // k equation.
        let k_old = self.k.clone();
        let d_k: Vec<f64> = self.nut.iter().map(|t| t / self.coeffs.sigma_k + s.nu).collect();
        let d_k_b: Vec<f64> = self.nut_bc.values.iter().map(|t| t / self.coeffs.sigma_k + s.nu).collect();
        let mut su = vec![0.0; n];
        let mut sp = vec![0.0; n];
        for c in 0..n {
            let x = 2.0 / 3.0 * div_u[c];
            // −fvm::SuSp(2/3 ∇·U, k): implicit where positive, explicit where negative.
            su[c] = g[c] - x.min(0.0) * self.k[c];
            sp[c] = x.max(0.0) + self.epsilon[c] / self.k[c];
        }
        let (m, b) = scalar_transport(s, &self.k, &k_old, &self.k_bc, &d_k, &d_k_b, &su, &sp, self.bounded);
        let mut x = self.k.clone();
        let k_stats = bicgstab(&m, s.topo, &b, &mut x, &self.k_solver);
        self.k = x;
        bound(mesh, &mut self.k, self.k_min);
        self.k_bc.correct(&self.k);

        self.correct_nut(s);
        TurbulenceReport {
            epsilon: eps_stats,
            k: k_stats,
        }
    }
}

/// `∂ψ/∂t + ∇·(φψ) − ∇·(Γ∇ψ) = su − sp ψ` (Euler, upwind convection, optionally bounded),
/// matrix and source; Γ per cell (`gamma`, linearly interpolated) and per boundary face.
#[allow(clippy::too_many_arguments)]
fn scalar_transport(
    s: &FlowState,
    psi: &[f64],
    psi_old: &[f64],
    bc: &BoundaryField<f64>,
    gamma: &[f64],
    gamma_b: &[f64],
    su: &[f64],
    sp: &[f64],
    bounded: bool,
) -> (LduMatrix, Vec<f64>) {
    let (mesh, geo, topo) = (s.mesh, s.geo, s.topo);
    let ni = geo.n_internal;
    let vol = mesh.cell_volumes();
    let mut m = LduMatrix::zeros(topo);
    let mut b: Vec<f64> = (0..psi.len()).map(|c| vol[c] * (psi_old[c] / s.dt + su[c])).collect();
    m.diag = (0..psi.len()).map(|c| vol[c] * (1.0 / s.dt + sp[c])).collect();
    let grad = if geo.corrected() {
        grad_s(mesh, geo, topo, psi, bc, GradScheme::GaussLinear)
    } else {
        Vec::new()
    };
    for f in 0..ni {
        let (o, nb) = (topo.owner[f] as usize, topo.neighbour[f] as usize);
        let flux = s.phi[f];
        let w = if flux >= 0.0 { 1.0 } else { 0.0 };
        let gms = geo.interp(f, gamma[o], gamma[nb]) * geo.mag_sf[f];
        let lap = gms * geo.delta_coeffs[f];
        let lower = -w * flux - lap;
        let upper = -w * flux + flux - lap;
        m.lower[f] = lower;
        m.upper[f] = upper;
        m.diag[o] -= lower;
        m.diag[nb] -= upper;
        if geo.corrected() {
            let corr = gms * geo.corr_vecs[f].dot(&geo.interp(f, grad[o], grad[nb]));
            b[o] += corr;
            b[nb] -= corr;
        }
        if bounded {
            m.diag[o] -= flux;
            m.diag[nb] += flux;
        }
    }
    for f in ni..mesh.n_faces() {
        let c = mesh.owner()[f] as usize;
        let flux = s.phi[f];
        if bounded {
            m.diag[c] -= flux;
        }
        match bc.kind(f) {
            FaceKind::Fixed => {
                let lap = gamma_b[f - ni] * geo.mag_sf[f] * geo.delta_coeffs[f];
                let v = bc.value(f);
                m.diag[c] += lap;
                b[c] += lap * v - flux * v;
            }
            FaceKind::ZeroGradient => m.diag[c] += flux,
            _ => {}
        }
    }
    (m, b)
}

/// `fvMatrix::setValues`: the rows of `cells` become `x = value`, their couplings moved to the
/// neighbours' sources.
fn set_values(m: &mut LduMatrix, b: &mut [f64], topo: &LduTopology, fixed: &[bool], value: &[f64]) {
    for f in 0..topo.owner.len() {
        let (o, n) = (topo.owner[f] as usize, topo.neighbour[f] as usize);
        if fixed[o] || fixed[n] {
            if fixed[o] && !fixed[n] {
                b[n] -= m.lower[f] * value[o];
            }
            if fixed[n] && !fixed[o] {
                b[o] -= m.upper[f] * value[n];
            }
            m.upper[f] = 0.0;
            m.lower[f] = 0.0;
        }
    }
    for c in 0..b.len() {
        if fixed[c] {
            b[c] = m.diag[c] * value[c];
        }
    }
}

/// OpenFOAM's `bound`: values below `min` replaced by the larger of `min` and the face-average
/// of `max(ψ, min)` around the cell.
fn bound(mesh: &Mesh, psi: &mut [f64], min: f64) {
    if psi.iter().all(|&v| v >= min) {
        return;
    }
    let clipped: Vec<f64> = psi.iter().map(|v| v.max(min)).collect();
    for c in 0..psi.len() {
        if psi[c] < min {
            let (mut s, mut a) = (0.0, 0.0);
            for &f in mesh.cell_faces(c) {
                let f = f as usize;
                let area = mesh.face_areas()[f].norm();
                let v = if f < mesh.n_internal_faces() {
                    let o = mesh.owner()[f] as usize;
                    let other = if o == c { mesh.neighbour()[f] as usize } else { o };
                    0.5 * (clipped[c] + clipped[other])
                } else {
                    clipped[c]
                };
                s += v * area;
                a += area;
            }
            psi[c] = (s / a).max(min);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y⁺_lam is where the viscous (u⁺ = y⁺) and log (u⁺ = ln(E y⁺)/κ) laws meet: checked
    /// against a bisection of y = ln(E y)/κ; OpenFOAM prints 11.53 for κ 0.41, E 9.8.
    #[test]
    fn y_plus_lam_is_the_intersection_of_the_two_laws() {
        let (kappa, e) = (0.41, 9.8);
        let (mut lo, mut hi) = (2.0f64, 100.0f64);
        for _ in 0..200 {
            let m = 0.5 * (lo + hi);
            if (e * m).ln() / kappa > m {
                lo = m;
            } else {
                hi = m;
            }
        }
        // Ten fixed-point iterations from 11 (OpenFOAM's) leave about 1e-6.
        assert!((y_plus_lam(kappa, e) - lo).abs() < 1e-5, "{} vs {lo}", y_plus_lam(kappa, e));
        assert!((y_plus_lam(kappa, e) - 11.53).abs() < 0.005);
    }

    /// In pure shear (∇U with only ∂u/∂y = γ) realizableKE's W is 0, so A_s = √6 cos(π/6) and
    /// U* = γ: C_μ = 1/(A0 + √6 cos(π/6) γ k/ε) (Shih et al. 1995, eq. for C_μ).
    #[test]
    fn cmu_in_simple_shear() {
        let gamma = 3.0;
        let mut g = Mat3::zeros();
        g[(1, 0)] = gamma; // (∇U)_ij = ∂_i U_j: ∂u/∂y
        let (k, eps) = (0.5, 0.7);
        let expected = 1.0 / (4.0 + 6f64.sqrt() * (std::f64::consts::PI / 6.0).cos() * gamma * k / eps);
        assert!((r_cmu(4.0, &g, k, eps) - expected).abs() < 1e-14);
    }
}
