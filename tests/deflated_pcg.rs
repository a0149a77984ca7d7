//! `deflatedPCG` (coupling-lib/src/deflatedPCG.C), the elbow's transient pressure solver
//! (foam-case/elbow/system/fvSolution.pimple), against OpenFOAM's own PCG.
//!
//! Debian's `pimpleFoam` loads liberodemCoupling.so through controlDict's `libs` and runs the
//! coarse elbow (29,920 cells) from rest, inlet 4 m/s, three steps of 5e-4 s: the first steps
//! of a start from rest have the largest pressure corrections of the run. Once with PCG+DIC,
//! once with deflatedPCG+DIC, every pressure solve to the same normalised residual, the rest
//! of the case as shipped.

mod common;

use common::transient_elbow::{p_entry, set_p_entry, transient_elbow};

use std::path::Path;
use std::process::Command;

/// Steps of 5e-4 s from rest.
const STEPS: usize = 3;

/// The coarse elbow for [`STEPS`] steps of 5e-4 s from rest, loading the coupling library.
fn pimple_elbow(foam: &common::OpenFoam) -> tempfile::TempDir {
    transient_elbow(foam, STEPS, 5e-4, true)
}

/// Rewrites the p entry of fvSolution.pimple (pFinal is `$p` with relTol 0).
fn set_pressure_solver(case: &Path, solver: &str, tolerance: &str, rel_tol: &str, extra: &str) {
    set_p_entry(case, &p_entry(solver, tolerance, rel_tol, extra));
}

/// Largest |a - b| over the values of two internal fields, relative to max |a|.
fn field_difference(a: &Path, b: &Path, name: &str) -> f64 {
    let values = |dir: &Path| -> Vec<f64> {
        let text = std::fs::read_to_string(dir.join(name)).unwrap();
        let body = &text[text.find("internalField").unwrap()..text.find("boundaryField").unwrap()];
        let open = body.find('(').unwrap();
        body[open + 1..].replace(['(', ')', ';'], " ").split_whitespace().filter_map(|t| t.parse().ok()).collect()
    };
    let (va, vb) = (values(a), values(b));
    assert_eq!(va.len(), vb.len(), "{name}: different sizes");
    assert!(va.len() >= 29_920, "{name}: {} values", va.len());
    let scale = va.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    va.iter().zip(&vb).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / scale
}

#[test]
fn deflated_pcg_reaches_pcgs_solution_in_a_fraction_of_the_iterations() {
    let Some(foam) = common::openfoam("deflated_pcg_reaches_pcgs_solution") else { return };
    let pcg = pimple_elbow(&foam);
    let dpcg = pimple_elbow(&foam);
    // Every solve (first corrector and final) to a normalised residual of 1e-12, so that both
    // solvers stop at (almost) the same solution and the comparison checks what they solve,
    // not where a loose tolerance happened to stop them.
    set_pressure_solver(pcg.path(), "PCG", "1e-12", "0", "        maxIter         5000;\n");
    set_pressure_solver(dpcg.path(), "deflatedPCG", "1e-12", "0", "        maxIter         5000;\n        coarseCells     2000;\n");
    let log_pcg = foam.run(pcg.path(), "pimpleFoam", &[]);
    let log_dpcg = foam.run(dpcg.path(), "pimpleFoam", &[]);

    let (a, b) = (common::fields::pressure_solves(&log_pcg), common::fields::pressure_solves(&log_dpcg));
    assert_eq!(a.len(), 2 * STEPS, "two pressure correctors per step:\n{log_pcg}");
    assert_eq!(b.len(), a.len(), "{log_dpcg}");
    assert!(b.iter().all(|s| s.0 == "DICdeflatedPCG"), "the library's solver ran: {b:?}");
    for s in a.iter().chain(&b) {
        assert!(s.2 <= 1e-12, "a solve stopped above its tolerance: {s:?}");
    }
    let (n_pcg, n_dpcg) = (a.iter().map(|s| s.3).sum::<usize>(), b.iter().map(|s| s.3).sum::<usize>());
    eprintln!("pressure iterations over {STEPS} steps: PCG {n_pcg} {:?}, deflatedPCG {n_dpcg} {:?}", a.iter().map(|s| s.3).collect::<Vec<_>>(), b.iter().map(|s| s.3).collect::<Vec<_>>());
    // Iteration counts are deterministic (one process, no timing). Measured 2026-12-15:
    // PCG 2836 (674 from rest, then 423-436 per solve), deflatedPCG 590 (93-109): 4.8x fewer;
    // a third is the claim kept here, clear of round-off changes in the counts.
    assert!(3 * n_dpcg < n_pcg, "deflatedPCG took {n_dpcg} iterations, PCG {n_pcg}");

    // The same equations solved: at a normalised residual of 1e-12 the two solutions agree
    // to about the residual times the conditioning of the pressure matrix. Measured: p 1.1e-10,
    // U 2.7e-11, phi 9e-12 of their largest magnitudes; 1e-8 allows for the conditioning, below
    // the shipped tolerance's own effect (1e-7 stops PCG and deflatedPCG 1.4e-7 apart in p).
    let t = format!("{}", STEPS as f64 * 5e-4);
    for (name, tol) in [("p", 1e-8), ("U", 1e-8), ("phi", 1e-8)] {
        let d = field_difference(&pcg.path().join(&t), &dpcg.path().join(&t), name);
        eprintln!("{name}: deflatedPCG - PCG = {d:.2e} of max |{name}|");
        assert!(d < tol, "{name} differs by {d:e} (relative)");
    }
}

/// mpirun with the environment OpenMPI needs when the tests run as root (CI containers).
fn mpirun(case: &Path, args: &[&str]) -> String {
    let out = Command::new("mpirun")
        .args(["-np", "2", "--oversubscribe"])
        .args(args)
        .arg("-parallel")
        .arg("-case")
        .arg(case)
        .env("WM_PROJECT_DIR", common::WM_PROJECT_DIR)
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .env("OMPI_MCA_btl_vader_single_copy_mechanism", "none")
        .output()
        .expect("mpirun");
    let log = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "mpirun {args:?} failed:\n{log}");
    log
}

#[test]
fn deflated_pcg_in_parallel_says_it_runs_as_plain_pcg_and_gives_pcgs_answer() {
    let Some(foam) = common::openfoam("deflated_pcg_in_parallel") else { return };
    // The coarse matrix would miss the processor interfaces' coefficients (deflatedPCG.H):
    // in parallel the solver must fall back to PCG, say so, and give PCG's result exactly
    // (the fallback is PCG's own iteration, operation by operation).
    let mut runs = Vec::new();
    for solver in ["PCG", "deflatedPCG"] {
        let case = pimple_elbow(&foam);
        set_pressure_solver(case.path(), solver, "1e-7", "0.05", "");
        std::fs::write(
            case.path().join("system/decomposeParDict"),
            "FoamFile { version 2.0; format ascii; class dictionary; object decomposeParDict; }\n\
             numberOfSubdomains 2;\nmethod simple;\nsimpleCoeffs { n (2 1 1); delta 0.001; }\n",
        )
        .unwrap();
        foam.run(case.path(), "decomposePar", &[]);
        let log = mpirun(case.path(), &["pimpleFoam"]);
        foam.run(case.path(), "reconstructPar", &["-latestTime"]);
        runs.push((case, log));
    }
    let (pcg, dpcg) = (&runs[0], &runs[1]);
    assert!(dpcg.1.contains("no deflation (parallel run or coupled interfaces); running as plain PCG"), "{}", dpcg.1);
    let (a, b) = (common::fields::pressure_solves(&pcg.1), common::fields::pressure_solves(&dpcg.1));
    assert_eq!(a.len(), 2 * STEPS, "{}", pcg.1);
    let its = |v: &[(String, f64, f64, usize)]| v.iter().map(|s| (s.1, s.2, s.3)).collect::<Vec<_>>();
    assert_eq!(its(&a), its(&b), "the fallback is not PCG's iteration");
    let t = format!("{}", STEPS as f64 * 5e-4);
    for name in ["p", "U"] {
        let d = field_difference(&pcg.0.path().join(&t), &dpcg.0.path().join(&t), name);
        assert_eq!(d, 0.0, "{name}: the fallback differs from PCG by {d:e}");
    }
}

#[test]
fn deflated_pcg_refuses_a_coarse_space_size_out_of_range_naming_the_key() {
    let Some(foam) = common::openfoam("deflated_pcg_refuses_a_bad_coarse_cells") else { return };
    let case = pimple_elbow(&foam);
    set_pressure_solver(case.path(), "deflatedPCG", "1e-7", "0.05", "        coarseCells     0;\n");
    let (ok, log) = foam.run_logged("pimpleFoam", case.path(), &[]);
    assert!(!ok, "pimpleFoam ran with coarseCells 0:\n{log}");
    assert!(log.contains("deflatedPCG for p: coarseCells 0 is outside 1..100000"), "{log}");
    assert!(log.contains("fvSolution"), "the error names the file:\n{log}");
}
