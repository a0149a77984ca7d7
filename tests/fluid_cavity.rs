//! The Rust fluid solver against icoFoam on the lid-driven cavity tutorial (400 cells, Re 10,
//! Δt 0.005 s, 100 steps to 0.5 s), same mesh, same schemes (Euler, Gauss linear, orthogonal
//! Laplacian), same PISO settings (2 correctors).

mod common;

use std::path::Path;

use erodem::fluid::FluidCase;
use erodem::foam::{read_vol_scalar_field, read_vol_vector_field};
use erodem::math::Vec3;

/// Max and RMS of |a − b| over the cells.
fn diff_stats(a: &[f64], b: &[f64]) -> (f64, f64) {
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| (x - y).abs()).collect();
    (
        d.iter().cloned().fold(0.0, f64::max),
        (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt(),
    )
}

fn set_tolerances(case: &Path, tol: f64) {
    let path = case.join("system/fvSolution");
    let text = std::fs::read_to_string(&path).unwrap();
    let text = text
        .replace("tolerance       1e-06;", &format!("tolerance       {tol:e};"))
        .replace("tolerance       1e-05;", &format!("tolerance       {tol:e};"))
        .replace("relTol          0.05;", "relTol          0;");
    std::fs::write(&path, text).unwrap();
}

/// Runs icoFoam and the Rust solver on copies of the cavity; returns (max, rms) differences of
/// |U| components and p at 0.5 s, and the peak |U| and p range of icoFoam's result.
fn compare(tight: Option<f64>) -> Option<([(f64, f64); 3], tempfile::TempDir)> {
    let of = common::openfoam("fluid_cavity")?;
    let ico = of.tutorial("incompressible/icoFoam/cavity/cavity");
    if let Some(t) = tight {
        set_tolerances(ico.path(), t);
    }
    // icoFoam writes 6 digits by default: the comparison needs all of them.
    let cd = ico.path().join("system/controlDict");
    let text = std::fs::read_to_string(&cd)
        .unwrap()
        .replace("writePrecision  6;", "writePrecision  17;");
    std::fs::write(&cd, text).unwrap();
    of.run(ico.path(), "blockMesh", &[]);
    let rust = tempfile::tempdir().unwrap();
    common::copy_tree(ico.path(), rust.path());
    of.run(ico.path(), "icoFoam", &[]);

    let mut case = FluidCase::read(rust.path()).expect("read cavity");
    let steps = case.run(|_| {}).expect("run");
    assert_eq!(steps, 100);
    let u_ref = cell_vectors(&ico.path().join("0.5/U"));
    let p_ref = cell_scalars(&ico.path().join("0.5/p"));
    // Our own written files, so the writer is part of the check.
    let u = cell_vectors(&rust.path().join("0.5/U"));
    let p = cell_scalars(&rust.path().join("0.5/p"));
    let comp = |v: &[Vec3], d: usize| v.iter().map(|x| x[d]).collect::<Vec<f64>>();
    Some((
        [
            diff_stats(&comp(&u, 0), &comp(&u_ref, 0)),
            diff_stats(&comp(&u, 1), &comp(&u_ref, 1)),
            diff_stats(&p, &p_ref),
        ],
        rust,
    ))
}


/// The 400 cell values of a cavity vector field file.
fn cell_vectors(path: &Path) -> Vec<Vec3> {
    read_vol_vector_field(path).unwrap().internal.values(400).unwrap()
}

/// The 400 cell values of a cavity scalar field file.
fn cell_scalars(path: &Path) -> Vec<f64> {
    read_vol_scalar_field(path).unwrap().internal.values(400).unwrap()
}

#[test]
fn cavity_matches_icofoam_with_tight_tolerances() {
    // Both solvers converge every linear solve to a normalised residual of 1e-12, so what is left
    // is the discretisation and the PISO sequence, identical term by term: measured 3e-12 on U
    // and 5e-12 on p (the lid moves at 1 m/s; p spans about 5 m²/s²); asserted 1e-10, which
    // any discretisation difference (a boundary coefficient, the ddtCorr weighting) exceeds by
    // orders of magnitude.
    let Some((d, _)) = compare(Some(1e-12)) else { return };
    eprintln!(
        "tight: Ux max {:.3e} rms {:.3e}; Uy max {:.3e} rms {:.3e}; p max {:.3e} rms {:.3e}",
        d[0].0, d[0].1, d[1].0, d[1].1, d[2].0, d[2].1
    );
    assert!(d[0].0 < 1e-10 && d[1].0 < 1e-10, "U differs from icoFoam's: {d:?}");
    assert!(d[2].0 < 1e-10, "p differs from icoFoam's: {d:?}");
}

#[test]
fn cavity_matches_icofoam_with_tutorial_tolerances() {
    // The tutorial's own tolerances (p 1e-6 with relTol 0.05 on the first corrector, U 1e-5) with
    // different linear solvers (ours: Jacobi PCG / BiCGStab; icoFoam: DIC-PCG / symGaussSeidel):
    // each solve stops at a different point inside the tolerance, so the fields differ by about
    // the solver tolerance times the field scale. Measured 3.1e-7 m/s on U, 1.3e-6 on p (max);
    // asserted 1e-5 on both: the U tolerance is 1e-5 of the normalised residual.
    let Some((d, rust)) = compare(None) else { return };
    eprintln!(
        "tutorial: Ux max {:.3e} rms {:.3e}; Uy max {:.3e} rms {:.3e}; p max {:.3e} rms {:.3e}",
        d[0].0, d[0].1, d[1].0, d[1].1, d[2].0, d[2].1
    );
    assert!(d[0].0 < 1e-5 && d[1].0 < 1e-5, "U differs from icoFoam's: {d:?}");
    assert!(d[2].0 < 1e-5, "p differs from icoFoam's: {d:?}");

    // OpenFOAM reads what we wrote: postProcess computes |U| from our U, and foamDictionary
    // reads our phi (one value per internal face).
    let of = common::openfoam("fluid_cavity").unwrap();
    of.run(rust.path(), "postProcess", &["-func", "mag(U)", "-time", "0.5"]);
    let mag = cell_scalars(&rust.path().join("0.5/mag(U)"));
    let u = cell_vectors(&rust.path().join("0.5/U"));
    for (m, u) in mag.iter().zip(&u) {
        // postProcess writes 17 digits here (the case's writePrecision).
        assert!((m - u.norm()).abs() <= 1e-14, "mag(U) {m} vs |U| {}", u.norm());
    }
    let phi_path = rust.path().join("0.5/phi");
    let out = of.run(
        rust.path(),
        "foamDictionary",
        &[
            "-entry",
            "boundaryField/movingWall/type",
            "-value",
            phi_path.to_str().unwrap(),
        ],
    );
    assert_eq!(out.trim(), "calculated");
    let phi = erodem::foam::read_field::<f64>(&rust.path().join("0.5/phi")).unwrap();
    assert_eq!(phi.internal.values(760).unwrap().len(), 760);
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    // Every parallel loop writes per-cell results or sums fixed chunks in a fixed order, so the
    // fields are bit-for-bit the same with 1 and 2 threads (the cavity mesh of the corpus, no
    // OpenFOAM needed).
    let run = |threads: usize| {
        let dir = common::corpus_cavity();
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut case = FluidCase::read(dir.path()).expect("read cavity");
            for _ in 0..20 {
                case.solver.step().expect("step");
            }
            (case.solver.u.clone(), case.solver.p.clone(), case.solver.phi.clone())
        })
    };
    let (a, b) = (run(1), run(2));
    assert!(
        a.0 == b.0 && a.1 == b.1 && a.2 == b.2,
        "results differ between 1 and 2 threads"
    );
}

#[test]
fn unsupported_boundary_condition_names_the_patch() {
    let dir = tempfile::tempdir().unwrap();
    common::copy_tree(&common::repo_root().join("tests/corpus/cavity-ascii"), dir.path());
    std::fs::write(
        dir.path().join("constant/transportProperties"),
        "FoamFile { version 2.0; format ascii; class dictionary; object transportProperties; }\nnu 0.01;\n",
    )
    .unwrap();
    let u = dir.path().join("0/U");
    let text = std::fs::read_to_string(&u).unwrap();
    let text = text.replacen("type            noSlip;", "type            slip;", 1);
    std::fs::write(&u, text).unwrap();
    let err = FluidCase::read(dir.path())
        .err()
        .expect("slip is not supported")
        .to_string();
    assert!(
        err.contains("0/U") && err.contains("fixedWalls") && err.contains("`slip`") && err.contains("zeroGradient"),
        "{err}"
    );
}
