//! `erodem run CASE --fluid rust [--end-time T] [--threads N]`: the case's transient with the
//! pure-Rust fluid (`erodem::fluid`), coupled to the particle engine of
//! `constant/demProperties` when the case has one (`coupled::select_engine`), writing OpenFOAM time
//! folders at the controlDict write times.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::time::Instant;

use super::CliError;
use crate::coupled::{select_engine, CoupledEngine, CouplingFields, FluidState};
use crate::fluid::{FluidCase, StepReport};
use crate::math::Vec3;

/// Which fluid solver runs the case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FluidKind {
    /// The pure-Rust solver (`docs/fluid.md`).
    Rust,
    /// OpenFOAM's demPimpleFoam: not run from here (see docs/coupling.md).
    Openfoam,
}

/// Arguments of `erodem run`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// OpenFOAM case folder (constant/polyMesh, 0/ or the start time, system/, constant/).
    pub case: PathBuf,
    /// The fluid solver.
    #[arg(long, value_enum)]
    pub fluid: FluidKind,
    /// End time (s); overrides `endTime` of system/controlDict.
    #[arg(long, allow_hyphen_values = true)]
    pub end_time: Option<f64>,
    /// Worker threads (default: rayon's, one per core).
    #[arg(long, allow_hyphen_values = true)]
    pub threads: Option<usize>,
}

/// Interleaves vectors as `[x0, y0, z0, x1, ...]`.
fn flat(v: &[Vec3]) -> Vec<f64> {
    v.iter().flat_map(|x| [x.x, x.y, x.z]).collect()
}

/// Runs the case to its end time.
pub fn run(args: &Args) -> Result<(), CliError> {
    if args.fluid == FluidKind::Openfoam {
        return Err(CliError::new(
            "--fluid openfoam: run OpenFOAM's demPimpleFoam in the case instead (docs/coupling.md); `erodem run` drives the Rust fluid",
        ));
    }
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.threads {
        if n == 0 {
            return Err(CliError::new("--threads must be at least 1"));
        }
        builder = builder.num_threads(n);
    }
    let pool = builder
        .build()
        .map_err(|e| CliError::new(format!("cannot start the worker threads: {e}")))?;
    pool.install(|| run_case(args))
}

fn run_case(args: &Args) -> Result<(), CliError> {
    let ferr = |e: crate::fluid::FluidError| CliError::new(e.to_string());
    let eerr = |e: crate::coupled::EngineError| CliError::new(e.to_string());
    let mut case = FluidCase::read(&args.case).map_err(ferr)?;
    if let Some(t) = args.end_time {
        if !(t.is_finite() && t > case.solver.settings.start_time) {
            return Err(CliError::new(format!(
                "--end-time must be a time after the start time {} s, got {t}",
                case.solver.settings.start_time
            )));
        }
        case.solver.settings.end_time = t;
    }
    let coupled = args.case.join("constant/demProperties").is_file();
    // The particles' drag, buoyancy and momentum source scale with rho: no default (water
    // would be 1000× off with 1), as demPimpleFoam reads it from the same file.
    let rho = match case.solver.settings.rho {
        Some(r) => r,
        None if coupled => {
            return Err(CliError::new(format!(
                "{}: no `rho` (fluid density, kg/m³, e.g. `rho [1 -3 0 0 0 0 0] 998.2;`); the particles of constant/demProperties need it for drag, buoyancy and the momentum source",
                args.case.join("constant/transportProperties").display()
            )))
        }
        None => 1.0,
    };
    let mut engine: Option<Box<dyn CoupledEngine>> = if coupled {
        let mut e = select_engine(&args.case).map_err(eerr)?;
        e.restart(&case.time_name()).map_err(eerr)?;
        // The pressure term demPimpleFoam would use with this engine (docs/coupling.md "Pressure").
        case.solver.set_alpha_pressure(e.alpha_pressure());
        Some(e)
    } else {
        None
    };
    let st = case.solver.settings.clone();
    let n_steps = ((st.end_time - st.start_time) / st.dt - 1e-9).ceil().max(0.0) as usize;
    let n = case.solver.mesh.n_cells();
    eprintln!(
        "erodem run: {} cells, {} steps of {} s to {} s, {} fluid, {}",
        n,
        n_steps,
        st.dt,
        st.end_time,
        if st.turbulence.is_some() { "realizable k-epsilon" } else { "laminar" },
        if engine.is_some() { "particles from constant/demProperties" } else { "no particles (no constant/demProperties)" }
    );
    let tty = std::io::stderr().is_terminal();
    let mut coupling = CouplingFields::new(n);
    let mut u_prev: Option<Vec<Vec3>> = None;
    let mut next_write = st.write_every_seconds.map(|s| st.start_time + s);
    let started = Instant::now();
    let mut fluid_seconds = 0.0;
    for k in 1..=n_steps {
        if let Some(e) = engine.as_mut() {
            let s = &case.solver;
            let grad_u = s.grad_u(&s.u, &s.u_bc);
            let curl: Vec<Vec3> = grad_u
                .iter()
                .map(|g| Vec3::new(g[(1, 2)] - g[(2, 1)], g[(2, 0)] - g[(0, 2)], g[(0, 1)] - g[(1, 0)]))
                .collect();
            // DUDt = (U − U⁰)/Δt + (U·∇)U, zero at the first step (as erodemEngine.C).
            let dudt: Vec<Vec3> = match &u_prev {
                Some(prev) => (0..n)
                    .map(|c| (s.u[c] - prev[c]) / st.dt + grad_u[c].transpose() * s.u[c])
                    .collect(),
                None => vec![Vec3::zeros(); n],
            };
            let (u, p, gp, cu, du) = (flat(&s.u), s.p.clone(), flat(&s.grad_p()), flat(&curl), flat(&dudt));
            let fs = FluidState {
                time: s.time,
                dt: st.dt,
                n_cells: n,
                u: &u,
                p: &p,
                grad_p: &gp,
                curl_u: &cu,
                dudt: &du,
                alpha: &s.alpha,
                rho,
                nu: st.nu,
            };
            e.step(&fs, &mut coupling).map_err(eerr)?;
            let sexp: Vec<Vec3> = coupling.sexp.chunks(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect();
            case.solver.set_void_fraction(&coupling.alpha).map_err(ferr)?;
            case.solver.set_particle_source(&coupling.ksl, &sexp).map_err(ferr)?;
            u_prev = Some(case.solver.u.clone());
        }
        let t0 = Instant::now();
        let r = case.solver.step().map_err(ferr)?;
        fluid_seconds += t0.elapsed().as_secs_f64();
        let write_now = match (st.write_every_steps, next_write) {
            (Some(every), _) => k % every == 0,
            (None, Some(t)) => case.solver.time >= t - 1e-9 * st.dt,
            _ => false,
        } || k == n_steps;
        progress(&r, k, n_steps, started.elapsed().as_secs_f64(), tty, write_now);
        if write_now {
            if let (Some(t), Some(every)) = (next_write, st.write_every_seconds) {
                if case.solver.time >= t - 1e-9 * st.dt {
                    next_write = Some(t + every);
                }
            }
            let dir = case.write().map_err(ferr)?;
            if let Some(e) = engine.as_mut() {
                write_alpha(&case, &dir).map_err(|e| CliError::new(e.to_string()))?;
                e.write(&case.time_name()).map_err(eerr)?;
            }
            if !tty {
                eprintln!("erodem run: wrote {}", dir.display());
            }
        }
    }
    if tty {
        eprintln!();
    }
    let wall = started.elapsed().as_secs_f64();
    let simulated = case.solver.time - st.start_time;
    println!(
        "erodem run: {} steps, {:.3} s wall ({:.4} s per step, fluid {:.4} s per step), {:.1} s wall per simulated second",
        n_steps,
        wall,
        wall / n_steps.max(1) as f64,
        fluid_seconds / n_steps.max(1) as f64,
        if simulated > 0.0 { wall / simulated } else { 0.0 }
    );
    Ok(())
}

/// `alpha` (the void fraction α_f of the step, volScalarField, zeroGradient patches), as
/// demPimpleFoam writes it.
fn write_alpha(case: &FluidCase, dir: &std::path::Path) -> Result<(), crate::foam::FoamError> {
    use crate::foam::{Field, FieldData};
    let s = &case.solver;
    let mut f: Field<f64> = Field::new("volScalarField", "alpha", [0.0; 7], FieldData::Nonuniform(s.alpha.clone()));
    f.header.location = Some(case.time_name());
    for patch in s.mesh.patches() {
        f.add_patch(&patch.name, if patch.kind == "empty" { "empty" } else { "zeroGradient" }, None);
    }
    f.write(&dir.join("alpha"))
}

/// One progress line: on a terminal rewritten in place, else every 10th step and write steps.
fn progress(r: &StepReport, k: usize, n: usize, wall: f64, tty: bool, written: bool) {
    let p_iter: usize = r.p.iter().map(|s| s.iterations).sum();
    let u_iter: usize = r.u.iter().map(|s| s.iterations).sum();
    let turb = match &r.turbulence {
        Some(t) => format!(" k/epsilon {}/{}", t.k.iterations, t.epsilon.iterations),
        None => String::new(),
    };
    let line = format!(
        "t = {:.6} s  step {k}/{n}  Co max {:.3}  iterations p {p_iter} U {u_iter}{turb}  continuity {:.2e}  wall {:.1} s",
        r.time, r.courant_max, r.continuity_error, wall
    );
    if tty {
        eprint!("\r{line}");
        let _ = std::io::stderr().flush();
    } else if k % 10 == 0 || written || k == 1 {
        eprintln!("{line}");
    }
}
