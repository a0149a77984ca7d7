//! What the solver reads from a case's `system/` and `constant/` dictionaries.

use std::path::Path;

use super::fv::SnGrad;
use super::krylov::SolverControls;
use super::FluidError;
use crate::foam::{read_dictionary, Dictionary, Token};

/// The convection scheme of `div(phi,U)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Convection {
    /// `Gauss linear`: central differencing (second order, as icoFoam's cavity).
    Linear,
    /// `Gauss upwind`: first-order upwind.
    Upwind,
    /// `Gauss linearUpwindV grad(U)`: upwind plus the limited explicit linear extrapolation
    /// from the upwind cell (`gradient::linear_upwind_v_correction`), with the `grad(U)` scheme.
    LinearUpwindV,
}

/// The solver a pressure entry (`solvers { p, pFinal }`) asks for with its `solver` name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PressureSolver {
    /// `PCG`, and `GAMG` or any other name: DIC-PCG ([`super::krylov::pcg`]).
    Pcg,
    /// `deflatedPCG` (coupling-lib's, the elbow case's): DIC-PCG with a deflated coarse space
    /// of at most `coarse_cells` aggregates ([`super::deflation::DeflatedPcg`]).
    DeflatedPcg {
        /// `coarseCells` (default 2000, 1..100000).
        coarse_cells: usize,
    },
}

/// Turbulence settings from `constant/turbulenceProperties`.
#[derive(Debug, Clone, PartialEq)]
pub struct TurbulenceSettings {
    /// realizableKE coefficients.
    pub coeffs: super::turbulence::KeCoeffs,
    /// `div(phi,k)` and `div(phi,epsilon)` are `bounded Gauss upwind` (else `Gauss upwind`).
    pub bounded: bool,
    /// Linear-solver controls of k and ε (`kFinal`/`epsilonFinal` under PIMPLE).
    pub k_solver: SolverControls,
    /// ε's.
    pub eps_solver: SolverControls,
}

/// How the viscous term is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ViscousForm {
    /// `−∇·(ν∇U)` only: icoFoam.
    Laplacian,
    /// `−∇·(α ν dev2((∇U)ᵀ)) − ∇·(α ν ∇U)`: pimpleFoam's laminar `divDevReff`, demPimpleFoam's form.
    Full,
}

/// Settings of the PISO/PIMPLE algorithm and the discretisation.
#[derive(Debug, Clone, PartialEq)]
pub struct FluidSettings {
    /// Kinematic viscosity ν (m²/s), `constant/transportProperties` `nu`.
    pub nu: f64,
    /// Fluid density (kg/m³), `rho` in transportProperties: divides `Ksl` and `Sexp`. `None`
    /// when the file has none: the fluid alone does not need it (p is kinematic, p/rho), and a
    /// particle source is then refused ([`super::FluidSolver::set_particle_source`]), as
    /// demPimpleFoam refuses a transportProperties without `rho`.
    pub rho: Option<f64>,
    /// Time step (s), controlDict `deltaT`.
    pub dt: f64,
    /// Start time (s): controlDict `startTime` (`startFrom latestTime` takes the latest time folder).
    pub start_time: f64,
    /// End time (s), controlDict `endTime`.
    pub end_time: f64,
    /// Write every this many steps (`writeControl timeStep`) ...
    pub write_every_steps: Option<usize>,
    /// ... or every this many seconds (`runTime`, `adjustableRunTime`).
    pub write_every_seconds: Option<f64>,
    /// Significant digits of time folder names (`timePrecision`, default 6).
    pub time_precision: usize,
    /// Pressure corrections per step (`nCorrectors`).
    pub n_correctors: usize,
    /// Non-orthogonal corrections per pressure correction (`nNonOrthogonalCorrectors`).
    pub n_non_orth: usize,
    /// Whether momentum is solved before the pressure corrections (`momentumPredictor`, default yes).
    pub momentum_predictor: bool,
    /// Reference cell and value for a pressure with no fixed-value patch (`pRefCell`, `pRefValue`).
    pub p_ref: (usize, f64),
    /// Linear solver stopping criteria: p, pFinal, U (UFinal under PIMPLE).
    pub p_solver: SolverControls,
    /// Final pressure correction (`pFinal`).
    pub p_final_solver: SolverControls,
    /// The solver named by `p`'s `solver`.
    pub p_method: PressureSolver,
    /// The solver named by `pFinal`'s `solver` (`p`'s without a `pFinal` entry).
    pub p_final_method: PressureSolver,
    /// Momentum (`U`, or `UFinal` for PIMPLE with one outer corrector).
    pub u_solver: SolverControls,
    /// `div(phi,U)`.
    pub convection: Convection,
    /// `div(phi,U)` starts with `bounded`.
    pub bounded_u: bool,
    /// `gradSchemes grad(U)` (or `default`): used by the Laplacian correction, the dev2 stress,
    /// linearUpwindV and the turbulence model, as OpenFOAM's `fvc::grad(U)`.
    pub grad_u: super::gradient::GradScheme,
    /// `RAS realizableKE` (None: laminar).
    pub turbulence: Option<TurbulenceSettings>,
    /// Laplacian surface-normal gradient.
    pub sn_grad: SnGrad,
    /// Viscous term form (Laplacian for a `PISO` dictionary as icoFoam, Full for `PIMPLE`).
    pub viscous: ViscousForm,
}

fn case_err(path: &Path, message: impl Into<String>) -> FluidError {
    FluidError::Case {
        file: path.display().to_string(),
        message: message.into(),
    }
}

fn words(d: &Dictionary, key: &str) -> Option<Vec<String>> {
    let t = d.tokens(key).ok()?;
    Some(
        t.iter()
            .filter_map(|t| if let Token::Word(w) = t { Some(w.clone()) } else { None })
            .collect(),
    )
}

/// The last number of an entry (`nu [0 2 -1 0 0 0 0] 1e-6;` or `nu 1e-6;`).
fn dimensioned(d: &Dictionary, key: &str) -> Result<Option<f64>, FluidError> {
    let Ok(t) = d.tokens(key) else { return Ok(None) };
    match t.last() {
        Some(Token::Scalar(v)) => Ok(Some(*v)),
        Some(Token::Label(v)) => Ok(Some(*v as f64)),
        _ => Err(FluidError::Foam(
            d.entry(key)?.error("expected a number (optionally after dimensions)"),
        )),
    }
}

fn solver_controls(d: &Dictionary, key: &str, path: &Path) -> Result<SolverControls, FluidError> {
    let s = d.sub_dict(key).map_err(|_| {
        case_err(
            path,
            format!("solvers: no `{key}` entry; add one with tolerance and relTol"),
        )
    })?;
    Ok(SolverControls {
        tolerance: s.opt_scalar("tolerance")?.unwrap_or(1e-6),
        rel_tol: s.opt_scalar("relTol")?.unwrap_or(0.0),
        max_iter: s.opt_label("maxIter")?.unwrap_or(1000).max(1) as usize,
        min_iter: s.opt_label("minIter")?.unwrap_or(0).max(0) as usize,
    })
}

/// The `solver` of the pressure entry `key`: `deflatedPCG` with its `coarseCells`, anything
/// else DIC-PCG (the entry's other keys are read by [`solver_controls`]).
fn pressure_solver(d: &Dictionary, key: &str) -> Result<PressureSolver, FluidError> {
    let s = d.sub_dict(key)?;
    if s.opt_word("solver")? != Some("deflatedPCG") {
        return Ok(PressureSolver::Pcg);
    }
    use super::deflation::{DEFAULT_COARSE_CELLS, MAX_COARSE_CELLS};
    let coarse_cells = match s.opt_label("coarseCells")? {
        None => DEFAULT_COARSE_CELLS,
        Some(v) if v >= 1 && v <= MAX_COARSE_CELLS as i64 => v as usize,
        Some(v) => {
            return Err(FluidError::Foam(s.entry("coarseCells")?.error(format!(
                "deflatedPCG for {key}: coarseCells {v} is outside 1..{MAX_COARSE_CELLS} (the largest number of cell aggregates of the deflation space; default {DEFAULT_COARSE_CELLS})"
            ))))
        }
    };
    Ok(PressureSolver::DeflatedPcg { coarse_cells })
}

impl FluidSettings {
    /// Reads `constant/transportProperties`, `system/controlDict`, `system/fvSolution` and
    /// `system/fvSchemes` of `case`.
    pub fn read(case: &Path) -> Result<Self, FluidError> {
        let tp_path = case.join("constant/transportProperties");
        let tp = read_dictionary(&tp_path)?;
        if let Some(m) = tp.opt_word("transportModel")? {
            if m != "Newtonian" {
                return Err(case_err(
                    &tp_path,
                    format!("transportModel `{m}`: only Newtonian is supported"),
                ));
            }
        }
        let nu = dimensioned(&tp, "nu")?.ok_or_else(|| case_err(&tp_path, "no `nu` (kinematic viscosity, m²/s)"))?;
        let rho = dimensioned(&tp, "rho")?;
        if let Some(r) = rho {
            if !(r.is_finite() && r > 0.0) {
                return Err(case_err(&tp_path, format!("rho {r}: the fluid density must be positive (kg/m³)")));
            }
        }

        let cd_path = case.join("system/controlDict");
        let cd = read_dictionary(&cd_path)?;
        let dt = cd.scalar("deltaT")?;
        if dt.is_nan() || dt <= 0.0 {
            return Err(case_err(&cd_path, format!("deltaT {dt} must be positive")));
        }
        let mut start_time = cd.opt_scalar("startTime")?.unwrap_or(0.0);
        if cd.opt_word("startFrom")? == Some("latestTime") {
            if let Some(t) = crate::foam::latest_time(case)? {
                start_time = t.time;
            }
        }
        let end_time = cd.scalar("endTime")?;
        let interval = cd.scalar("writeInterval")?;
        let (write_every_steps, write_every_seconds) = match cd.opt_word("writeControl")?.unwrap_or("timeStep") {
            "timeStep" => (Some(interval.round().max(1.0) as usize), None),
            "runTime" | "adjustableRunTime" => (None, Some(interval)),
            w => {
                return Err(case_err(
                    &cd_path,
                    format!("writeControl `{w}`: use timeStep, runTime or adjustableRunTime"),
                ))
            }
        };
        let time_precision = cd.opt_label("timePrecision")?.unwrap_or(6).clamp(1, 17) as usize;

        let fs_path = case.join("system/fvSolution");
        let fs = read_dictionary(&fs_path)?;
        let (algo, pimple) = match (fs.opt_sub_dict("PIMPLE")?, fs.opt_sub_dict("PISO")?) {
            (Some(d), _) => (d, true),
            (None, Some(d)) => (d, false),
            _ => return Err(case_err(&fs_path, "no PISO or PIMPLE dictionary")),
        };
        if pimple {
            let n_outer = algo.opt_label("nOuterCorrectors")?.unwrap_or(1);
            if n_outer != 1 {
                return Err(case_err(
                    &fs_path,
                    format!("PIMPLE nOuterCorrectors {n_outer}: only 1 (PISO) is supported"),
                ));
            }
        }
        let n_correctors = algo.opt_label("nCorrectors")?.unwrap_or(1).max(1) as usize;
        let n_non_orth = algo.opt_label("nNonOrthogonalCorrectors")?.unwrap_or(0).max(0) as usize;
        let momentum_predictor = algo.opt_bool("momentumPredictor")?.unwrap_or(true);
        let p_ref = (
            algo.opt_label("pRefCell")?.unwrap_or(0).max(0) as usize,
            algo.opt_scalar("pRefValue")?.unwrap_or(0.0),
        );
        let solvers = fs.sub_dict("solvers")?;
        let p_solver = solver_controls(solvers, "p", &fs_path)?;
        let p_method = pressure_solver(solvers, "p")?;
        let (p_final_solver, p_final_method) = if solvers.contains("pFinal") {
            (solver_controls(solvers, "pFinal", &fs_path)?, pressure_solver(solvers, "pFinal")?)
        } else {
            (p_solver, p_method)
        };
        let u_solver = if pimple && solvers.contains("UFinal") {
            solver_controls(solvers, "UFinal", &fs_path)?
        } else {
            solver_controls(solvers, "U", &fs_path)?
        };

        let sc_path = case.join("system/fvSchemes");
        let sc = read_dictionary(&sc_path)?;
        let ddt = sc.sub_dict("ddtSchemes")?;
        let ddt_w = words(ddt, "default").unwrap_or_default();
        if ddt_w.first().map(String::as_str) != Some("Euler") {
            return Err(case_err(
                &sc_path,
                format!("ddtSchemes default `{}`: only Euler is supported", ddt_w.join(" ")),
            ));
        }
        let div = sc.sub_dict("divSchemes")?;
        let conv = words(div, "div(phi,U)")
            .or_else(|| words(div, "default"))
            .unwrap_or_default();
        let cw: Vec<&str> = conv.iter().map(String::as_str).collect();
        let (bounded_u, cw) = match cw.split_first() {
            Some((&"bounded", rest)) => (true, rest.to_vec()),
            _ => (false, cw),
        };
        let convection = match cw[..] {
            ["Gauss", "linear"] => Convection::Linear,
            ["Gauss", "upwind"] => Convection::Upwind,
            ["Gauss", "linearUpwindV", "grad(U)"] => Convection::LinearUpwindV,
            _ => {
                return Err(case_err(
                    &sc_path,
                    format!(
                        "div(phi,U) `{}`: use one of `Gauss linear`, `Gauss upwind`, `Gauss linearUpwindV grad(U)` (each optionally after `bounded`)",
                        conv.join(" ")
                    ),
                ))
            }
        };
        for key in ["div((nuEff*dev2(T(grad(U)))))"] {
            if let Some(w) = words(div, key) {
                if w != ["Gauss", "linear"] {
                    return Err(case_err(&sc_path, format!("{key} `{}`: only `Gauss linear` is supported", w.join(" "))));
                }
            }
        }
        if let Some(interp) = sc.opt_sub_dict("interpolationSchemes")? {
            let w = words(interp, "default").unwrap_or_default();
            if !w.is_empty() && w != ["linear"] {
                return Err(case_err(&sc_path, format!("interpolationSchemes default `{}`: only `linear` is supported", w.join(" "))));
            }
        }
        let grad = sc.sub_dict("gradSchemes")?;
        let gtok = grad
            .tokens("grad(U)")
            .or_else(|_| grad.tokens("default"))
            .map(|t| t.to_vec())
            .unwrap_or_default();
        let gw: Vec<String> = gtok
            .iter()
            .filter_map(|t| if let Token::Word(w) = t { Some(w.clone()) } else { None })
            .collect();
        let gk = gtok.iter().find_map(|t| match t {
            Token::Scalar(v) => Some(*v),
            Token::Label(v) => Some(*v as f64),
            _ => None,
        });
        let grad_u = super::gradient::GradScheme::parse(&gw.iter().map(String::as_str).collect::<Vec<_>>(), gk)
            .ok_or_else(|| {
                case_err(
                    &sc_path,
                    format!(
                        "gradSchemes grad(U) `{}`: use `Gauss linear` or `cellLimited Gauss linear <k in 0..1>`",
                        gw.join(" ")
                    ),
                )
            })?;
        let turbulence = read_turbulence(case, div, solvers, pimple, &sc_path, &fs_path)?;
        let lap = sc.sub_dict("laplacianSchemes")?;
        let lw = words(lap, "default").unwrap_or_default();
        let sn_grad = match lw.iter().map(String::as_str).collect::<Vec<_>>()[..] {
            ["Gauss", "linear", "orthogonal"] => SnGrad::Orthogonal,
            ["Gauss", "linear", "uncorrected"] => SnGrad::Uncorrected,
            ["Gauss", "linear", "corrected"] => SnGrad::Corrected,
            _ => {
                return Err(case_err(
                    &sc_path,
                    format!(
                        "laplacianSchemes default `{}`: use `Gauss linear orthogonal|uncorrected|corrected`",
                        lw.join(" ")
                    ),
                ))
            }
        };
        let viscous = if pimple {
            ViscousForm::Full
        } else {
            ViscousForm::Laplacian
        };
        Ok(Self {
            nu,
            rho,
            dt,
            start_time,
            end_time,
            write_every_steps,
            write_every_seconds,
            time_precision,
            n_correctors,
            n_non_orth,
            momentum_predictor,
            p_ref,
            p_solver,
            p_final_solver,
            p_method,
            p_final_method,
            u_solver,
            convection,
            bounded_u,
            grad_u,
            turbulence,
            sn_grad,
            viscous,
        })
    }
}

/// `constant/turbulenceProperties`: `simulationType laminar` (or no file) gives None; `RAS`
/// with `RASModel realizableKE` the model's settings; anything else is refused.
fn read_turbulence(
    case: &Path,
    div: &Dictionary,
    solvers: &Dictionary,
    pimple: bool,
    sc_path: &Path,
    fs_path: &Path,
) -> Result<Option<TurbulenceSettings>, FluidError> {
    let path = case.join("constant/turbulenceProperties");
    if !path.exists() {
        return Ok(None);
    }
    let d = read_dictionary(&path)?;
    match d.opt_word("simulationType")?.unwrap_or("laminar") {
        "laminar" => return Ok(None),
        "RAS" => {}
        other => return Err(case_err(&path, format!("simulationType `{other}`: use laminar or RAS"))),
    }
    let ras = d.sub_dict("RAS")?;
    let model = ras.word("RASModel")?;
    if model != "realizableKE" {
        return Err(case_err(&path, format!("RASModel `{model}`: only realizableKE is supported")));
    }
    if ras.opt_bool("turbulence")? == Some(false) {
        return Err(case_err(&path, "RAS turbulence off: use simulationType laminar instead"));
    }
    let mut coeffs = super::turbulence::KeCoeffs::default();
    if let Some(c) = ras.opt_sub_dict("realizableKECoeffs")? {
        coeffs.a0 = c.opt_scalar("A0")?.unwrap_or(coeffs.a0);
        coeffs.c2 = c.opt_scalar("C2")?.unwrap_or(coeffs.c2);
        coeffs.sigma_k = c.opt_scalar("sigmak")?.unwrap_or(coeffs.sigma_k);
        coeffs.sigma_eps = c.opt_scalar("sigmaEps")?.unwrap_or(coeffs.sigma_eps);
    }
    let mut bounded = None;
    for key in ["div(phi,k)", "div(phi,epsilon)"] {
        let w = words(div, key).unwrap_or_default();
        let b = match w.iter().map(String::as_str).collect::<Vec<_>>()[..] {
            ["bounded", "Gauss", "upwind"] => true,
            ["Gauss", "upwind"] => false,
            _ => {
                return Err(case_err(
                    sc_path,
                    format!("{key} `{}`: use `bounded Gauss upwind` or `Gauss upwind`", w.join(" ")),
                ))
            }
        };
        if bounded.is_some_and(|x| x != b) {
            return Err(case_err(sc_path, "div(phi,k) and div(phi,epsilon) must both be bounded or neither"));
        }
        bounded = Some(b);
    }
    let controls = |name: &str| {
        let fin = format!("{name}Final");
        if pimple && solvers.contains(&fin) {
            solver_controls(solvers, &fin, fs_path)
        } else {
            solver_controls(solvers, name, fs_path)
        }
    };
    Ok(Some(TurbulenceSettings {
        coeffs,
        bounded: bounded.unwrap_or(false),
        k_solver: controls("k")?,
        eps_solver: controls("epsilon")?,
    }))
}
