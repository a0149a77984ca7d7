//! `deflatedPCG` (coupling-lib/src/deflatedPCG.C), the elbow's transient pressure solver
//! (foam-case/elbow/system/fvSolution.pimple), against OpenFOAM's own PCG.
//!
//! Debian's `pimpleFoam` loads liberodemCoupling.so through controlDict's `libs` and runs the
//! coarse elbow (29,920 cells) from rest, inlet 4 m/s, three steps of 5e-4 s: the first steps
//! of a start from rest have the largest pressure corrections of the run. Once with PCG+DIC,
//! once with deflatedPCG+DIC, every pressure solve to the same normalised residual, the rest
//! of the case as shipped. In parallel (`mpirun`, decomposePar, reconstructPar): on two ranks
//! with every cell on one, bitwise the serial solver; on 2 and 3 ranks (`method simple`), the
//! coarse matrix is Z^T A Z across the processor interfaces and the result PCG's.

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

/// mpirun of `np` ranks with the environment OpenMPI needs when the tests run as root (CI
/// containers).
fn mpirun(case: &Path, np: usize, args: &[&str]) -> String {
    let out = Command::new("mpirun")
        .args(["-np", &np.to_string(), "--oversubscribe"])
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

/// decomposePar with `dict` (the body of system/decomposeParDict after its header), pimpleFoam
/// on `np` ranks, reconstructPar of the last time; returns pimpleFoam's log.
fn run_decomposed(foam: &common::OpenFoam, case: &Path, np: usize, dict: &str) -> String {
    std::fs::write(
        case.join("system/decomposeParDict"),
        format!("FoamFile {{ version 2.0; format ascii; class dictionary; object decomposeParDict; }}\n{dict}"),
    )
    .unwrap();
    foam.run(case, "decomposePar", &[]);
    let log = mpirun(case, np, &["pimpleFoam"]);
    foam.run(case, "reconstructPar", &["-latestTime"]);
    log
}

/// (solver, initial residual, final residual, iterations) of each pressure solve, without the
/// solver's name.
fn residuals(v: &[(String, f64, f64, usize)]) -> Vec<(f64, f64, usize)> {
    v.iter().map(|s| (s.1, s.2, s.3)).collect()
}

/// The p entry at a normalised residual of 1e-12 (as the serial comparison above).
fn converged(solver: &str) -> String {
    let extra = if solver == "deflatedPCG" { "        maxIter         5000;\n        coarseCells     2000;\n" } else { "        maxIter         5000;\n" };
    p_entry(solver, "1e-12", "0", extra)
}

#[test]
fn deflated_pcg_in_parallel_with_all_cells_on_one_rank_is_bitwise_the_serial_solver() {
    let Some(foam) = common::openfoam("deflated_pcg_in_parallel_on_one_rank") else { return };
    // OpenFOAM refuses `-parallel` on one process ("attempt to run parallel on 1 processor"),
    // so the parallel path on one rank is run as two ranks with every cell on processor0 and
    // none on processor1 (`method manual`): the global numbering, the edge gather, the sums
    // of E and of the coarse vector over the ranks all run, and must change no bit, since
    // every sum is one rank's value plus zeros and processor0's mesh is the serial one.
    let serial = pimple_elbow(&foam);
    let parallel = pimple_elbow(&foam);
    for case in [&serial, &parallel] {
        set_p_entry(case.path(), &converged("deflatedPCG"));
    }
    let log_serial = foam.run(serial.path(), "pimpleFoam", &[]);
    let n_cells = 29_920;
    std::fs::write(
        parallel.path().join("constant/allOnProcessor0"),
        format!("FoamFile {{ version 2.0; format ascii; class labelList; object allOnProcessor0; }}\n{n_cells}\n(\n{})\n", "0\n".repeat(n_cells)),
    )
    .unwrap();
    let log_parallel = run_decomposed(
        &foam,
        parallel.path(),
        2,
        "numberOfSubdomains 2;\nmethod manual;\nmanualCoeffs { dataFile \"allOnProcessor0\"; }\n",
    );
    assert!(
        log_parallel.contains("deflatedPCG for p: coarse space of 1853 aggregates over 2 ranks (per rank 2(1853 0), 0 processor interfaces), deflating in parallel"),
        "{log_parallel}"
    );
    assert!(!log_parallel.contains("no deflation"), "{log_parallel}");
    let (a, b) = (common::fields::pressure_solves(&log_serial), common::fields::pressure_solves(&log_parallel));
    assert_eq!(a.len(), 2 * STEPS, "{log_serial}");
    assert!(b.iter().all(|s| s.0 == "DICdeflatedPCG"), "{b:?}");
    assert_eq!(residuals(&a), residuals(&b), "the parallel path on one rank is not the serial iteration");
    eprintln!(
        "pressure iterations, deflatedPCG serial and on one of two ranks: {} {:?}",
        a.iter().map(|s| s.3).sum::<usize>(),
        a.iter().map(|s| s.3).collect::<Vec<_>>()
    );
    let t = format!("{}", STEPS as f64 * 5e-4);
    for name in ["p", "U", "phi"] {
        let d = field_difference(&serial.path().join(&t), &parallel.path().join(&t), name);
        assert_eq!(d, 0.0, "{name}: the parallel path on one rank differs from the serial one by {d:e}");
    }
}

#[test]
fn deflated_pcg_deflates_across_processors_on_2_and_3_ranks_and_reaches_pcgs_solution() {
    let Some(foam) = common::openfoam("deflated_pcg_deflates_across_processors") else { return };
    let mut table = Vec::new();
    for np in [2usize, 3] {
        let mut runs = Vec::new();
        for solver in ["PCG", "deflatedPCG"] {
            let case = pimple_elbow(&foam);
            set_p_entry(case.path(), &converged(solver));
            if solver == "deflatedPCG" {
                // Debug level 2: each solve checks E c against Z^T (A (Z c)) through
                // lduMatrix::Amul, the processor interfaces included, and prints the difference
                let cd = case.path().join("system/controlDict");
                let text = std::fs::read_to_string(&cd).unwrap();
                std::fs::write(&cd, format!("{text}\nDebugSwitches {{ deflatedPCG 2; }}\n")).unwrap();
            }
            let dict = format!("numberOfSubdomains {np};\nmethod simple;\nsimpleCoeffs {{ n ({np} 1 1); delta 0.001; }}\n");
            let log = run_decomposed(&foam, case.path(), np, &dict);
            runs.push((case, log));
        }
        let (pcg, dpcg) = (&runs[0], &runs[1]);
        let says = format!("over {np} ranks (per rank {np}(");
        assert!(dpcg.1.contains(&says) && dpcg.1.contains("deflating in parallel"), "{}", dpcg.1);
        assert!(!dpcg.1.contains("no deflation"), "fell back to PCG:\n{}", dpcg.1);
        // The coarse matrix is the Galerkin product, interface coefficients included: E c and
        // Z^T A Z c agree to round-off (measured 1.0e-15 to 2.0e-15 of max |E c|; 1e-12 leaves
        // room for summation order; with the interface coefficients left out it was 2.4e-2 to
        // 5.7e-2, and no solve converged in 5000 iterations)
        let galerkin: Vec<f64> = dpcg
            .1
            .lines()
            .filter_map(|l| l.split_once("|E c - Z^T A Z c| / |E c| = ")?.1.split_whitespace().next()?.parse().ok())
            .collect();
        assert_eq!(galerkin.len(), 2 * STEPS, "{}", dpcg.1);
        assert!(galerkin.iter().all(|g| *g < 1e-12), "E is not Z^T A Z: {galerkin:?}");

        let (a, b) = (common::fields::pressure_solves(&pcg.1), common::fields::pressure_solves(&dpcg.1));
        assert_eq!(a.len(), 2 * STEPS, "{}", pcg.1);
        assert_eq!(b.len(), a.len(), "{}", dpcg.1);
        assert!(a.iter().all(|s| s.0 == "DICPCG") && b.iter().all(|s| s.0 == "DICdeflatedPCG"), "{a:?} {b:?}");
        for s in a.iter().chain(&b) {
            assert!(s.2 <= 1e-12, "a solve stopped above its tolerance: {s:?}");
        }
        let (n_pcg, n_dpcg) = (a.iter().map(|s| s.3).sum::<usize>(), b.iter().map(|s| s.3).sum::<usize>());
        // Measured: PCG 3038 / 3332, deflatedPCG 607 / 882 on 2 / 3 ranks (5.0x, 3.8x: DIC is
        // block-local across processors in both, and the coarse space does not mend that); a
        // third is the claim kept here, as in the serial test
        assert!(3 * n_dpcg < n_pcg, "{np} ranks: deflatedPCG took {n_dpcg} iterations, PCG {n_pcg}");
        // The same equations solved: at a normalised residual of 1e-12 both stop within about
        // the residual times the conditioning of the pressure matrix of the same solution, as in
        // the serial comparison (measured on 2 / 3 ranks: p 4.7e-11 / 5.2e-11, U 3.2e-11 /
        // 3.6e-11, phi 8.2e-12 / 1.1e-11 of their maxima); 1e-8 as there
        let t = format!("{}", STEPS as f64 * 5e-4);
        for name in ["p", "U", "phi"] {
            let d = field_difference(&pcg.0.path().join(&t), &dpcg.0.path().join(&t), name);
            eprintln!("{np} ranks, {name}: deflatedPCG - PCG = {d:.2e} of max |{name}|");
            assert!(d < 1e-8, "{np} ranks: {name} differs by {d:e} (relative)");
        }
        table.push(format!(
            "{np} ranks: PCG {n_pcg} {:?}, deflatedPCG {n_dpcg} {:?}",
            a.iter().map(|s| s.3).collect::<Vec<_>>(),
            b.iter().map(|s| s.3).collect::<Vec<_>>()
        ));
    }
    eprintln!("pressure iterations over {STEPS} steps at a normalised residual of 1e-12:\n  {}", table.join("\n  "));
}

#[test]
fn deflated_pcg_without_a_coarse_level_in_parallel_says_it_runs_as_plain_pcg_and_gives_pcgs_answer() {
    let Some(foam) = common::openfoam("deflated_pcg_without_a_coarse_level_in_parallel") else { return };
    // coarseCells 1: no agglomeration level has a single aggregate over both ranks (GAMG stops
    // at about 10 per rank), so every rank must take the fallback together, say so, and give
    // PCG's result exactly (the fallback is PCG's own iteration, operation by operation)
    let mut runs = Vec::new();
    for (solver, extra) in [("PCG", ""), ("deflatedPCG", "        coarseCells     1;\n")] {
        let case = pimple_elbow(&foam);
        set_pressure_solver(case.path(), solver, "1e-7", "0.05", extra);
        let log = run_decomposed(&foam, case.path(), 2, "numberOfSubdomains 2;\nmethod simple;\nsimpleCoeffs { n (2 1 1); delta 0.001; }\n");
        runs.push((case, log));
    }
    let (pcg, dpcg) = (&runs[0], &runs[1]);
    assert!(
        dpcg.1.contains("no deflation (no agglomeration level with at most coarseCells cells); running as plain PCG"),
        "{}",
        dpcg.1
    );
    let (a, b) = (common::fields::pressure_solves(&pcg.1), common::fields::pressure_solves(&dpcg.1));
    assert_eq!(a.len(), 2 * STEPS, "{}", pcg.1);
    assert_eq!(residuals(&a), residuals(&b), "the fallback is not PCG's iteration");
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
