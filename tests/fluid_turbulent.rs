//! The Rust fluid's realizable k-ε model and wall functions against OpenFOAM v1912's pimpleFoam
//! (`realizableKE`, `nutkWallFunction`, `epsilonWallFunction`, `kqRWallFunction`,
//! `turbulentIntensityKineticEnergyInlet`, `turbulentMixingLengthDissipationRateInlet`,
//! `inletOutlet`) on a 2D channel (`tests/fluid_turbulent/channel`: 1 m × 0.1 m, 40 × 16 cells,
//! walls top and bottom, U = 1 m/s, ν = 1e-6 m²/s, Re = 1e5 on the height), with the elbow's
//! schemes (`bounded Gauss linearUpwindV grad(U)`, `cellLimited Gauss linear 1`, bounded upwind
//! k and ε), 20 steps of 5 ms, every solve to 1e-13.

mod common;

use std::path::Path;

use erodem::fluid::FluidCase;
use common::fields::rel_max_diff;
use erodem::foam::{read_vol_scalar_field, read_vol_vector_field};

const CELLS: usize = 640;

fn scalars(path: &Path) -> Vec<f64> {
    read_vol_scalar_field(path).unwrap().internal.values(CELLS).unwrap()
}


/// Runs pimpleFoam and the Rust solver on copies of the channel with `schemes` replacing lines
/// of fvSchemes; returns the relative max differences of Ux, Uy, p, k, ε, ν_t at 0.1 s.
fn compare(test: &str, edit: &[(&str, &str)]) -> Option<[f64; 6]> {
    let of = common::openfoam(test)?;
    let foam = of.repo_case("tests/fluid_turbulent/channel");
    let sc = foam.path().join("system/fvSchemes");
    let mut text = std::fs::read_to_string(&sc).unwrap();
    for (from, to) in edit {
        assert!(text.contains(from), "{from} not in fvSchemes");
        text = text.replace(from, to);
    }
    std::fs::write(&sc, text).unwrap();
    of.run(foam.path(), "blockMesh", &[]);
    let rust = tempfile::tempdir().unwrap();
    common::copy_tree(foam.path(), rust.path());
    of.run(foam.path(), "pimpleFoam", &[]);

    let mut case = FluidCase::read(rust.path()).expect("read channel");
    assert_eq!(case.run(|_| {}).expect("run"), 20);
    let (a, b) = (rust.path().join("0.1"), foam.path().join("0.1"));
    let ua = read_vol_vector_field(&a.join("U")).unwrap().internal.values(CELLS).unwrap();
    let ub = read_vol_vector_field(&b.join("U")).unwrap().internal.values(CELLS).unwrap();
    let comp = |v: &[erodem::math::Vec3], d: usize| v.iter().map(|x| x[d]).collect::<Vec<f64>>();
    let mut out = [0.0; 6];
    out[0] = rel_max_diff(&comp(&ua, 0), &comp(&ub, 0));
    out[1] = rel_max_diff(&comp(&ua, 1), &comp(&ub, 1));
    for (k, name) in ["p", "k", "epsilon", "nut"].iter().enumerate() {
        out[k + 2] = rel_max_diff(&scalars(&a.join(name)), &scalars(&b.join(name)));
    }
    println!("{test}: relative max differences Ux {:.2e} Uy {:.2e} p {:.2e} k {:.2e} epsilon {:.2e} nut {:.2e}", out[0], out[1], out[2], out[3], out[4], out[5]);
    Some(out)
}

#[test]
fn realizable_ke_matches_pimplefoam_with_the_elbow_schemes() {
    let Some(d) = compare("fluid_turbulent elbow schemes", &[]) else { return };
    for x in d {
        assert!(x < 1e-6, "{d:?}");
    }
}

/// The shipped elbow (coarse mesh, 29,920 cells, 4 m/s) set up for a pimpleFoam run of
/// `steps` steps of 1e-4 s from rest, every solve to 1e-11 (p, PCG) or 1e-12 (U, k, ε).
fn elbow_case(of: &common::OpenFoam, steps: usize) -> tempfile::TempDir {
    use common::transient_elbow as te;
    let case = te::transient_elbow(of, steps, 1e-4, false);
    // Stock pimpleFoam without the coupling library: PCG for p (pFinal is `$p` there).
    te::set_p_entry(case.path(), &te::p_entry("PCG", "1e-11", "0", "        maxIter         5000;
"));
    te::tighten_u_k_epsilon(case.path());
    case
}

#[test]
fn realizable_ke_matches_pimplefoam_on_the_coarse_elbow() {
    let Some(of) = common::openfoam("fluid_turbulent elbow") else { return };
    let foam = elbow_case(&of, 5);
    let rust = tempfile::tempdir().unwrap();
    common::copy_tree(foam.path(), rust.path());
    of.run(foam.path(), "pimpleFoam", &[]);
    let mut case = FluidCase::read(rust.path()).expect("read elbow");
    assert_eq!(case.run(|_| {}).expect("run"), 5);
    let n = case.solver.mesh.n_cells();
    let d = common::fields::turbulent_field_differences(&rust.path().join("0.0005"), &foam.path().join("0.0005"), n);
    println!("elbow: relative max differences U {:.2e} p {:.2e} k {:.2e} epsilon {:.2e} nut {:.2e}", d[0], d[1], d[2], d[3], d[4]);
    // Measured: U 1.3e-6, p 7.0e-6, k 1.6e-7, ε 1.1e-7, ν_t 3.8e-4. The solves stop at 1e-11/1e-12
    // normalised residuals (different Krylov methods: ours DIC-PCG / Jacobi-BiCGStab, OpenFOAM's
    // DIC-PCG / symGaussSeidel), so the fields agree to about 1e-6. ν_t is worse in the
    // uniform core of the starting flow: there |S| → 0 and realizableKE's W = (S·S):S/(|S|³ + 1e-15)
    // amplifies round-off-level gradient differences (both codes); the largest ν_t differences
    // are in those cells.
    assert!(d[0] < 1e-5 && d[1] < 5e-5 && d[2] < 1e-5 && d[3] < 1e-5, "{d:?}");
    assert!(d[4] < 3e-3, "{d:?}");
}
