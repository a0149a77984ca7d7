//! The Rust fluid's `deflatedPCG` (`erodem::fluid::deflation`, the pressure solver of the
//! elbow case's `system/fvSolution.pimple`) on the coarse elbow (29,920 cells, a pipe 35
//! diameters long whose only fixed-value pressure boundary is the outlet): against the Rust
//! DIC-PCG on the same equations, and against pimpleFoam running coupling-lib's C++
//! `deflatedPCG` (`coupling-lib/src/deflatedPCG.C`).

mod common;

use common::transient_elbow as te;

use std::path::Path;

use erodem::fluid::deflation::{laplacian_weights, DeflatedPcg};
use erodem::fluid::fv::{FvGeometry, SnGrad};
use erodem::fluid::krylov::{pcg, Preconditioner, SolveStats, SolverControls};
use erodem::fluid::ldu::{LduMatrix, LduTopology};
use erodem::fluid::{FluidCase, PressureSolver};
use common::fields::rel_max_diff;
use erodem::mesh::Mesh;

/// The shipped p entry of fvSolution.pimple (pFinal is `$p` with relTol 0).
/// The coarse elbow for a transient run from rest of `steps` steps of `dt` (s), with `p_entry`
/// in place of the shipped p solver entry, U/k/ε solved to 1e-12 when `u_tight`, and
/// controlDict loading coupling-lib when `libs`.
fn elbow_case(of: &common::OpenFoam, steps: usize, dt: f64, p_entry: &str, u_tight: bool, libs: bool) -> tempfile::TempDir {
    let case = te::transient_elbow(of, steps, dt, libs);
    te::set_p_entry(case.path(), p_entry);
    if u_tight {
        te::tighten_u_k_epsilon(case.path());
    }
    case
}

/// A p entry: `solver` with DIC, to `tolerance` with relTol 0 (so pFinal is the same).
fn p_entry(solver: &str, tolerance: f64) -> String {
    te::p_entry(solver, &format!("{tolerance:e}"), "0", "        coarseCells     2000;
        maxIter         5000;
")
}

/// The unit-diffusivity pressure Laplacian of the elbow as the PISO builds it (−∇·∇, positive
/// definite: the outlet fixes p), and a reproducible right-hand side scaled by cell volume.
fn elbow_laplacian(mesh: &Mesh) -> (LduTopology, FvGeometry, LduMatrix, Vec<f64>) {
    let topo = LduTopology::new(mesh);
    let geo = FvGeometry::new(mesh, SnGrad::Uncorrected);
    let mut m = LduMatrix::zeros(&topo);
    for f in 0..topo.n_faces() {
        let c = geo.mag_sf[f] * geo.delta_coeffs[f];
        m.upper[f] = -c;
        m.lower[f] = -c;
        m.diag[topo.owner[f] as usize] += c;
        m.diag[topo.neighbour[f] as usize] += c;
    }
    let outlet = &mesh.patches()[mesh.patch_index("outlet").expect("the elbow's outlet patch")];
    for f in outlet.faces() {
        m.diag[mesh.owner()[f] as usize] += geo.mag_sf[f] * geo.delta_coeffs[f];
    }
    let mut rng = common::XorShift(0x5EED_0007);
    let b = mesh.cell_volumes().iter().map(|v| v * rng.signed()).collect();
    (topo, geo, m, b)
}

fn controls(tolerance: f64, max_iter: usize) -> SolverControls {
    SolverControls {
        tolerance,
        rel_tol: 0.0,
        max_iter,
        min_iter: 0,
    }
}

#[test]
fn on_the_elbow_laplacian_deflation_reaches_pcgs_solution_and_stays_at_round_off() {
    let Some(of) = common::openfoam("fluid_deflation laplacian") else { return };
    let case = of.elbow("coarse");
    let mesh = Mesh::read(case.path()).unwrap();
    let (topo, geo, m, b) = elbow_laplacian(&mesh);
    let mut d = DeflatedPcg::new(&topo, &laplacian_weights(&geo), 2000).unwrap();
    let agg = d.aggregates().clone();
    eprintln!(
        "elbow: {} cells → {} aggregates in {} pairwise levels, envelope {} entries",
        topo.n,
        agg.count,
        agg.levels,
        d.envelope_len()
    );
    // Pairwise halving: 29,920 → about 1,870 after four levels.
    assert!(agg.count <= 2000 && agg.count > 1000, "{} aggregates", agg.count);

    let (mut x_pcg, mut x_def) = (vec![0.0; topo.n], vec![0.0; topo.n]);
    let s_pcg = pcg(&m, &topo, &b, &mut x_pcg, &controls(1e-12, 20_000), Preconditioner::Dic);
    let s_def = d.solve(&m, &topo, &b, &mut x_def, &controls(1e-12, 20_000), Preconditioner::Dic).unwrap();
    let diff = rel_max_diff(&x_def, &x_pcg);
    eprintln!("to 1e-12 from 0: PCG {s_pcg:?}\n                  deflated {s_def:?}\n  solutions differ by {diff:.2e} of max |x|");
    assert!(s_pcg.final_residual < 1e-12 && s_def.final_residual < 1e-12);
    // Both stop at a normalised residual of 1e-12; their errors are that times the pressure
    // matrix's conditioning (the pipe's length over its cell size, squared: ~1e5). 1e-8 bounds it.
    // Measured 1.5e-13; iterations PCG 448, deflated 83 (1,856 aggregates).
    assert!(diff < 1e-8, "deflated and PCG solutions differ by {diff:e}");
    assert!(4 * s_def.iterations < s_pcg.iterations, "PCG {s_pcg:?}, deflated {s_def:?}");

    // Past round-off: an unreachable tolerance, three times the iterations 1e-12 took. The
    // projected "DEF" variant diverged here in the C++ (deflatedPCG.C: from 1e-10 to 1.3e4);
    // A-DEF2 must stay at round-off.
    let mut x = vec![0.0; topo.n];
    let n = 3 * s_def.iterations;
    let s_long = d.solve(&m, &topo, &b, &mut x, &controls(0.0, n), Preconditioner::Dic).unwrap();
    // PCG's recurrence residual keeps falling past round-off; the true one, b − A x, stalls
    // at round-off: both must stay below 1e-12.
    let true_residual = pcg(&m, &topo, &b, &mut x.clone(), &controls(f64::MAX, 1), Preconditioner::Dic).initial_residual;
    eprintln!("tolerance 0, {n} iterations: {s_long:?}; true residual {true_residual:.2e}");
    assert_eq!(s_long.iterations, n);
    assert!(s_long.final_residual < 1e-12 && true_residual < 1e-12, "diverged past round-off: {s_long:?}, true {true_residual:e}");
    assert!(rel_max_diff(&x, &x_pcg) < 1e-8);
}

/// Runs a Rust fluid case to its end; returns (fields U, p, φ, every pressure solve).
fn run_rust(dir: &Path) -> (Vec<erodem::math::Vec3>, Vec<f64>, Vec<f64>, Vec<SolveStats>) {
    let mut case = FluidCase::read(dir).expect("read elbow");
    let mut solves = Vec::new();
    case.run(|r| solves.extend(r.p.iter().copied())).expect("run");
    let s = &case.solver;
    (s.u.clone(), s.p.clone(), s.phi.clone(), solves)
}

#[test]
fn the_rust_fluid_from_rest_solves_the_same_steps_with_deflated_pcg_in_fewer_iterations() {
    let Some(of) = common::openfoam("fluid_deflation pisos") else { return };
    // The first steps from rest have the largest pressure corrections of a run (the C++'s PCG
    // took 674 iterations for the first solve). Three steps of the case's 5e-4 s, every
    // pressure solve to 1e-12, the U/k/ε solves as shipped.
    let pcg_case = elbow_case(&of, 3, 5e-4, &p_entry("PCG", 1e-12), false, false);
    let def_case = tempfile::tempdir().unwrap();
    common::copy_tree(pcg_case.path(), def_case.path());
    let fs = def_case.path().join("system/fvSolution.pimple");
    let text = std::fs::read_to_string(&fs).unwrap().replace("solver          PCG;", "solver          deflatedPCG;");
    std::fs::write(&fs, text).unwrap();
    let def1 = tempfile::tempdir().unwrap();
    common::copy_tree(def_case.path(), def1.path());
    let settings = erodem::fluid::FluidSettings::read(def_case.path()).unwrap();
    assert_eq!(settings.p_method, PressureSolver::DeflatedPcg { coarse_cells: 2000 });
    assert_eq!(settings.p_final_method, settings.p_method, "pFinal is `$p`");

    let (u0, p0, _, s0) = run_rust(pcg_case.path());
    let (u1, p1, phi1, s1) = run_rust(def_case.path());
    let its = |s: &[SolveStats]| s.iter().map(|x| x.iterations).collect::<Vec<_>>();
    let (n0, n1) = (its(&s0).iter().sum::<usize>(), its(&s1).iter().sum::<usize>());
    eprintln!("pressure iterations over 3 steps: PCG {n0} {:?}, deflatedPCG {n1} {:?}", its(&s0), its(&s1));
    assert_eq!(s0.len(), 6, "two correctors per step");
    assert_eq!(s1.len(), 6);
    for s in s0.iter().chain(&s1) {
        assert!(s.final_residual < 1e-12 && s.iterations < 5000, "a solve stopped short: {s:?}");
    }
    // Counts are deterministic (fixed-order reductions, serial coarse solve). Measured
    // 2026-12-15: PCG 2584 (422-436 per solve), deflatedPCG 518 (80-93): 5.0x fewer; a
    // quarter is the claim kept here, clear of round-off changes in the counts.
    assert!(4 * n1 < n0, "deflatedPCG {n1}, PCG {n0}");

    let cmp = |v: &[erodem::math::Vec3], d: usize| v.iter().map(|x| x[d]).collect::<Vec<f64>>();
    let du = (0..3).map(|d| rel_max_diff(&cmp(&u1, d), &cmp(&u0, d))).fold(0.0, f64::max);
    let dp = rel_max_diff(&p1, &p0);
    eprintln!("deflatedPCG − PCG after 3 steps: U {du:.2e}, p {dp:.2e} of their largest magnitudes");
    // Measured: U 8.8e-11, p 5.6e-11. Both at a normalised residual of 1e-12: p agrees to about that times the conditioning
    // (tests/deflated_pcg.rs measured 1.1e-10 in OpenFOAM between its PCG and deflatedPCG);
    // U is then within the U solver's own 1e-7 tolerance of it. 1e-8 allows for both.
    assert!(dp < 1e-8 && du < 1e-8, "U {du:e}, p {dp:e}");

    // One thread against two: bit-identical fields.
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let (u2, p2, phi2, s2) = pool.install(|| run_rust(def1.path()));
    assert_eq!(s2, s1, "solver statistics differ with 1 thread");
    assert!(u1 == u2 && p1.iter().zip(&p2).all(|(a, b)| a.to_bits() == b.to_bits()), "U or p differ with 1 thread");
    assert!(phi1.iter().zip(&phi2).all(|(a, b)| a.to_bits() == b.to_bits()), "phi differs with 1 thread");
}

#[test]
fn the_rust_fluid_with_deflated_pcg_matches_pimplefoam_with_the_cpp_deflated_pcg() {
    let Some(of) = common::openfoam("fluid_deflation pimpleFoam") else { return };
    // As tests/fluid_turbulent.rs's elbow comparison (5 steps of 1e-4 s from rest, U/k/ε to
    // 1e-12, p to 1e-11), but with the shipped pressure solver, deflatedPCG, on both sides.
    let foam = elbow_case(&of, 5, 1e-4, &p_entry("deflatedPCG", 1e-11), true, true);
    let rust = tempfile::tempdir().unwrap();
    common::copy_tree(foam.path(), rust.path());
    let log = of.run(foam.path(), "pimpleFoam", &[]);
    let (_, _, _, ours) = run_rust(rust.path());
    let theirs = common::fields::pressure_solves(&log);
    assert_eq!(theirs.len(), 10, "two correctors per step:\n{log}");
    assert!(theirs.iter().all(|s| s.0 == "DICdeflatedPCG"), "the library's solver ran: {theirs:?}");
    let (a, b): (Vec<usize>, Vec<usize>) = (ours.iter().map(|s| s.iterations).collect(), theirs.iter().map(|s| s.3).collect());
    eprintln!("pressure iterations, 5 steps: Rust deflatedPCG {} {a:?}, C++ deflatedPCG {} {b:?}", a.iter().sum::<usize>(), b.iter().sum::<usize>());
    // The aggregates differ (ours pairwise on |S|δ, OpenFOAM's faceAreaPair GAMG levels), so
    // the counts do too; the same method must cost about the same. Measured 2026-12-15: Rust
    // 722 (90 ... 58 per solve), C++ 828 (105 ... 68).
    let (na, nb) = (a.iter().sum::<usize>(), b.iter().sum::<usize>());
    assert!(na < 2 * nb && nb < 2 * na, "Rust {na}, C++ {nb} iterations");
    for s in &ours {
        assert!(s.final_residual < 1e-11, "{s:?}");
    }

    let d = common::fields::turbulent_field_differences(&rust.path().join("0.0005"), &foam.path().join("0.0005"), 29_920);
    eprintln!("elbow, deflatedPCG both sides: relative max differences U {:.2e} p {:.2e} k {:.2e} epsilon {:.2e} nut {:.2e}", d[0], d[1], d[2], d[3], d[4]);
    // The bounds of tests/fluid_turbulent.rs (PCG both sides: U 1.3e-6, p 7.0e-6, k 1.6e-7,
    // ε 1.1e-7, ν_t 3.8e-4, the last in the zero-strain core where realizableKE amplifies
    // round-off): the solves stop at the same normalised residuals, so the solver must not
    // change the agreement.
    assert!(d[0] < 1e-5 && d[1] < 5e-5 && d[2] < 1e-5 && d[3] < 1e-5, "{d:?}");
    assert!(d[4] < 3e-3, "{d:?}");
}

/// The shipped elbow case (not meshed: the settings need no mesh) with the transient
/// fvSolution selected and its p entry replaced by `p`.
fn elbow_settings_case(p: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    common::copy_shipped("foam-case/elbow", dir.path());
    common::write_switch(dir.path(), "pimple");
    let cd = dir.path().join("system/controlDict");
    std::fs::copy(dir.path().join("system/controlDict.pimple"), &cd).unwrap();
    te::set_p_entry(dir.path(), p);
    dir
}

#[test]
fn the_pressure_solver_name_and_coarse_cells_are_read_from_fv_solution() {
    use erodem::fluid::FluidSettings;
    let read = |p: &str| FluidSettings::read(elbow_settings_case(p).path());
    // As shipped: deflatedPCG with 2000 aggregates for p and (through `$p`) pFinal.
    let s = read(te::SHIPPED_P_ENTRY).unwrap();
    assert_eq!(s.p_method, PressureSolver::DeflatedPcg { coarse_cells: 2000 });
    assert_eq!(s.p_final_method, s.p_method);
    assert_eq!((s.p_solver.tolerance, s.p_solver.rel_tol, s.p_final_solver.rel_tol), (1e-7, 0.05, 0.0));
    // Without coarseCells: the C++'s default, 2000.
    let s = read("        solver deflatedPCG;\n        tolerance 1e-7;\n        relTol 0.05;\n").unwrap();
    assert_eq!(s.p_method, PressureSolver::DeflatedPcg { coarse_cells: 2000 });
    let s = read("        solver deflatedPCG; coarseCells 300;\n        tolerance 1e-7;\n        relTol 0.05;\n").unwrap();
    assert_eq!(s.p_method, PressureSolver::DeflatedPcg { coarse_cells: 300 });
    // PCG, GAMG (the steady case's) and any other name: DIC-PCG, as before.
    for name in ["PCG", "GAMG", "PBiCGStab"] {
        let s = read(&format!("        solver {name};\n        tolerance 1e-7;\n        relTol 0.05;\n")).unwrap();
        assert_eq!((s.p_method, s.p_final_method), (PressureSolver::Pcg, PressureSolver::Pcg), "{name}");
    }
    // Out of range: an error naming the file, the key and the range.
    for bad in ["0", "100001", "-5"] {
        let err = read(&format!("        solver deflatedPCG;\n        coarseCells {bad};\n        tolerance 1e-7;\n        relTol 0.05;\n"))
            .err()
            .unwrap_or_else(|| panic!("coarseCells {bad} accepted"))
            .to_string();
        eprintln!("coarseCells {bad}: {err}");
        assert!(err.contains("fvSolution.pimple") && err.contains("coarseCells") && err.contains(&format!("coarseCells {bad} is outside 1..100000")), "{err}");
    }
    let err = read("        solver deflatedPCG;\n        coarseCells many;\n        tolerance 1e-7;\n        relTol 0.05;\n").err().unwrap().to_string();
    assert!(err.contains("fvSolution.pimple") && err.contains("coarseCells"), "{err}");
}
